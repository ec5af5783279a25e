// osdg2 export (HLSL, entry point Evaluate; the twin of evaluate.comp):
// EvaluatePatch at given points. coords[i] = (patch, ptex u, ptex v as float
// bits, unused); record i = 7 float4 at results[7i..]: (position, H),
// (du, K), (dv, 0), (normal, 0), (duu, 0), (duv, 0), (dvv, 0).
#include "osdg2_dispatch.hlsli"
#include "osdg2_patch.hlsli"

StructuredBuffer<uint4> coords : register(t3);
RWStructuredBuffer<float4> results : register(u4);

[numthreads(64, 1, 1)]
void Evaluate(uint3 id : SV_DispatchThreadID) {
    const uint i = id.x + id.y * osdg2Dispatch.rowLength;
    if (i >= osdg2Dispatch.count) return;
    const uint4 coord = coords[i];
    const Osdg2Sample r = EvaluatePatch(coord.x, asfloat(coord.y), asfloat(coord.z));
    results[7u * i] = float4(r.position, r.mean);
    results[7u * i + 1u] = float4(r.du, r.gaussian);
    results[7u * i + 2u] = float4(r.dv, 0.0);
    results[7u * i + 3u] = float4(r.normal, 0.0);
    results[7u * i + 4u] = float4(r.duu, 0.0);
    results[7u * i + 5u] = float4(r.duv, 0.0);
    results[7u * i + 6u] = float4(r.dvv, 0.0);
}
