// Limit position, derivatives, normal and curvature at patch coordinates:
// coords[i] = (patch index, ptex u, ptex v (as float bits), unused).
#version 450
#extension GL_GOOGLE_include_directive : require
#extension GL_EXT_control_flow_attributes : require

layout(local_size_x = 64) in;

#include "patch_eval.glsl"

layout(std430, binding = 4) readonly buffer Coords { uvec4 coords[]; };
layout(std430, binding = 5) writeonly buffer Results { vec4 results[]; };

layout(push_constant) uniform Push { int numCoords; int rowLength; } push;

void main() {
    const int i = int(gl_GlobalInvocationID.x) + int(gl_GlobalInvocationID.y) * push.rowLength;
    if (i >= push.numCoords) return;
    const uvec4 coord = coords[i];
    const Sample r = evalPatchPtex(int(coord.x), uintBitsToFloat(coord.y), uintBitsToFloat(coord.z));
    OSDG2_WRITE_RECORD(results, kRecordVectors * i, r)
}
