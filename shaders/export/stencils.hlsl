// osdg2 export (HLSL, entry point Stencils; the twin of stencils.comp): the
// stencil update, base positions to control points (docs/export-format.md,
// "Shaders"). One thread per control point c:
//   controlPoints[3c..3c+2] = b + sum over k in [stencilOffsets[c], stencilOffsets[c+1])
//                             of stencilWeights[k] * (basePositions[3 stencilIndices[k] ..] - b)
// with b the stencil's first base vertex: the weights sum to 1, and the
// sum relative to b rounds at the scale of the stencil's support.
#include "osdg2_dispatch.hlsli"

StructuredBuffer<uint> stencilOffsets : register(t0);   // NC + 1
StructuredBuffer<uint> stencilIndices : register(t1);   // NW
StructuredBuffer<float> stencilWeights : register(t2);  // NW
StructuredBuffer<float> basePositions : register(t3);   // 3 NB
RWStructuredBuffer<float> controlPoints : register(u4); // 3 NC

[numthreads(64, 1, 1)]
void Stencils(uint3 id : SV_DispatchThreadID) {
    const uint c = id.x + id.y * osdg2Dispatch.rowLength;
    if (c >= osdg2Dispatch.count) return;
    const uint begin = stencilOffsets[c], end = stencilOffsets[c + 1u];
    if (begin == end) {
        controlPoints[3u * c] = 0.0;
        controlPoints[3u * c + 1u] = 0.0;
        controlPoints[3u * c + 2u] = 0.0;
        return;
    }
    // Relative to the stencil's first base vertex (the weights sum to 1).
    const uint o = 3u * stencilIndices[begin];
    const float3 origin = float3(basePositions[o], basePositions[o + 1u], basePositions[o + 2u]);
    float x = 0.0, y = 0.0, z = 0.0;
    for (uint k = begin; k < end; ++k) {
        const float weight = stencilWeights[k];
        const uint b = 3u * stencilIndices[k];
        x += weight * (basePositions[b] - origin.x);
        y += weight * (basePositions[b + 1u] - origin.y);
        z += weight * (basePositions[b + 2u] - origin.z);
    }
    controlPoints[3u * c] = origin.x + x;
    controlPoints[3u * c + 1u] = origin.y + y;
    controlPoints[3u * c + 2u] = origin.z + z;
}
