// osdg2 export (HLSL; the twin of tessellate_vertices.comp and
// tessellate_triangles.comp): the watertight N x N tessellation
// (docs/export-format.md, "Watertight tessellation"), two entry points.
// TessellateVertices: one thread per vertex slot, i = patch *
// osdg2VertexCount(N) + slot; vertex i = 3 float4 at vertices[3i..]:
// (position, H), (normal, K), (texture u, v, patch s, t); flags bit 0: a UV
// channel is bound at t3 (4 (u, v) corner values per patch, bilinear), else
// the texture coordinates are the ptex (u, v).
// TessellateTriangles: one thread per triangle slot, i = patch *
// osdg2TriangleCount(N) + slot; triangle i = indices[3i..3i+2] (vertex
// indices patch * osdg2VertexCount(N) + vertex slot; unused slots repeat
// the patch's first vertex); flags bit 1: ignore the transition flags (the
// plain grid, a negative control for tests). Its buffers: the patches at t0,
// the indices at u1.
#include "osdg2_dispatch.hlsli"

#ifdef OSDG2_TRIANGLES
StructuredBuffer<uint4> osdg2Patches : register(t0);
RWStructuredBuffer<uint> indices : register(u1);
#else
#include "osdg2_patch.hlsli"
StructuredBuffer<float2> uvValues : register(t3);  // 4 per patch
RWStructuredBuffer<float4> vertices : register(u4);
#endif

#include "osdg2_tessellation.hlsli"

#ifdef OSDG2_TRIANGLES
[numthreads(64, 1, 1)]
void TessellateTriangles(uint3 id : SV_DispatchThreadID) {
    const uint i = id.x + id.y * osdg2Dispatch.rowLength;
    if (i >= osdg2Dispatch.count) return;
    const int n = osdg2Dispatch.samples;
    const uint patchIndex = i / uint(osdg2TriangleCount(n));
    const uint transition = (osdg2Dispatch.flags & 2u) != 0u ? 0u : (osdg2Patches[patchIndex].x >> 12) & 15u;
    const uint3 corners = osdg2TriangleVertices(n, transition, int(i % uint(osdg2TriangleCount(n))));
    const uint base = patchIndex * uint(osdg2VertexCount(n));
    indices[3u * i] = base + corners.x;
    indices[3u * i + 1u] = base + corners.y;
    indices[3u * i + 2u] = base + corners.z;
}
#else
[numthreads(64, 1, 1)]
void TessellateVertices(uint3 id : SV_DispatchThreadID) {
    const uint i = id.x + id.y * osdg2Dispatch.rowLength;
    if (i >= osdg2Dispatch.count) return;
    const int n = osdg2Dispatch.samples;
    const uint patchIndex = i / uint(osdg2VertexCount(n));
    const float2 st = osdg2VertexParameter(n, int(i % uint(osdg2VertexCount(n))));
    const Osdg2Sample r = EvaluatePatchLocal(patchIndex, st.x, st.y);
    float2 uv;
    if ((osdg2Dispatch.flags & 1u) != 0u) {
        const uint c = 4u * patchIndex;
        uv = ((1.0 - st.x) * (1.0 - st.y)) * uvValues[c] + (st.x * (1.0 - st.y)) * uvValues[c + 1u] +
             (st.x * st.y) * uvValues[c + 2u] + ((1.0 - st.x) * st.y) * uvValues[c + 3u];
    } else {
        const float size = 1.0 / float(1u << osdg2Level(patchIndex));
        const uint index = osdg2Patches[patchIndex].z;
        uv = float2(float(index & 0xffffu) + st.x, float(index >> 16) + st.y) * size;
    }
    vertices[3u * i] = float4(r.position, r.mean);
    vertices[3u * i + 1u] = float4(r.normal, r.gaussian);
    vertices[3u * i + 2u] = float4(uv, st);
}
#endif
