// osdg2 export: the vertices of the watertight N x N tessellation
// (docs/export-format.md, "Watertight tessellation"). One invocation per
// vertex slot, i = patch * osdg2VertexCount(N) + slot; vertex i = 3 vec4 at
// vertices[3i..]: (position, H), (normal, K), (texture u, v, patch s, t).
// Push constants: count (patches * slots), rowLength, samples N, flags
// (bit 0: a UV channel is bound at binding 3: 4 (u, v) corner values per
// patch, bilinear; else the texture coordinates are the ptex (u, v)).
#version 450
#extension GL_GOOGLE_include_directive : require
#extension GL_EXT_control_flow_attributes : require

layout(local_size_x = 64) in;

#include "osdg2_patch.glsl"
#include "osdg2_tessellation.glsl"

layout(std430, binding = 3) readonly buffer UvValues { vec2 uvValues[]; };  // 4 per patch
layout(std430, binding = 4) writeonly buffer Vertices { vec4 vertices[]; };

layout(push_constant) uniform Osdg2Dispatch { uint count; uint rowLength; int samples; uint flags; } dispatch;

void main() {
    const uint i = gl_GlobalInvocationID.x + gl_GlobalInvocationID.y * dispatch.rowLength;
    if (i >= dispatch.count) return;
    const int n = dispatch.samples;
    const uint patchIndex = i / uint(osdg2VertexCount(n));
    const vec2 st = osdg2VertexParameter(n, int(i % uint(osdg2VertexCount(n))));
    const Osdg2Sample r = EvaluatePatchLocal(patchIndex, st.x, st.y);
    vec2 uv;
    if ((dispatch.flags & 1u) != 0u) {
        const uint c = 4u * patchIndex;
        uv = ((1.0 - st.x) * (1.0 - st.y)) * uvValues[c] + (st.x * (1.0 - st.y)) * uvValues[c + 1u] +
             (st.x * st.y) * uvValues[c + 2u] + ((1.0 - st.x) * st.y) * uvValues[c + 3u];
    } else {
        const float size = 1.0 / float(1u << osdg2Level(patchIndex));
        const uint index = osdg2Patches[patchIndex].z;
        uv = vec2(float(index & 0xffffu) + st.x, float(index >> 16) + st.y) * size;
    }
    vertices[3u * i] = vec4(r.position, r.mean);
    vertices[3u * i + 1u] = vec4(r.normal, r.gaussian);
    vertices[3u * i + 2u] = vec4(uv, st);
}
