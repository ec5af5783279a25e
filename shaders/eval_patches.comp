// Limit position, derivatives, normal and curvature at patch coordinates:
// coords[4i..4i+3] = patch index, ptex u, ptex v (as float bits), unused.
#version 450
#extension GL_GOOGLE_include_directive : require
#extension GL_EXT_control_flow_attributes : require

layout(local_size_x = 64) in;

#include "patch_eval.glsl"

layout(std430, binding = 4) readonly buffer Coords { uint coords[]; };
layout(std430, binding = 5) writeonly buffer Results { float results[]; };

layout(push_constant) uniform Push { int numCoords; int rowLength; } push;

void main() {
    const int i = int(gl_GlobalInvocationID.x) + int(gl_GlobalInvocationID.y) * push.rowLength;
    if (i >= push.numCoords) return;
    const int patchIndex = int(coords[4 * i]);
    const Sample r = evalPatchPtex(patchIndex, uintBitsToFloat(coords[4 * i + 1]), uintBitsToFloat(coords[4 * i + 2]));
    OSDG2_WRITE_RECORD(results, kRecordFloats * i, r)
}
