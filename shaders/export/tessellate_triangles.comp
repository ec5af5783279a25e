// osdg2 export: the triangles of the watertight N x N tessellation
// (docs/export-format.md, "Watertight tessellation"). One invocation per
// triangle slot, i = patch * osdg2TriangleCount(N) + slot; triangle i =
// indices[3i..3i+2], vertex indices patch * osdg2VertexCount(N) + vertex
// slot; unused slots repeat the patch's first vertex (no area, nothing drawn).
// Push constants: count (patches * slots), rowLength, samples N, flags (bit
// 1: ignore the transition flags, the plain grid with cracks at
// T-junctions: a negative control for tests).
#version 450
#extension GL_EXT_control_flow_attributes : require
#extension GL_GOOGLE_include_directive : require

layout(local_size_x = 64) in;

layout(std430, binding = 0) readonly buffer Osdg2PatchBuffer { uvec4 osdg2Patches[]; };
layout(std430, binding = 1) writeonly buffer Indices { uint indices[]; };

#include "osdg2_tessellation.glsl"

layout(push_constant) uniform Osdg2Dispatch { uint count; uint rowLength; int samples; uint flags; } dispatch;

void main() {
    const uint i = gl_GlobalInvocationID.x + gl_GlobalInvocationID.y * dispatch.rowLength;
    if (i >= dispatch.count) return;
    const int n = dispatch.samples;
    const uint patchIndex = i / uint(osdg2TriangleCount(n));
    const uint transition = (dispatch.flags & 2u) != 0u ? 0u : (osdg2Patches[patchIndex].x >> 12) & 15u;
    const uvec3 triangle = osdg2TriangleVertices(n, transition, int(i % uint(osdg2TriangleCount(n))));
    const uint base = patchIndex * uint(osdg2VertexCount(n));
    indices[3u * i] = base + triangle.x;
    indices[3u * i + 1u] = base + triangle.y;
    indices[3u * i + 2u] = base + triangle.z;
}
