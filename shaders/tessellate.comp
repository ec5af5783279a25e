// Tessellation: the samples of osd::tessellationPattern, samples[3i..3i+2] =
// patch index, s, t (float bits, the patch's own parameters), one record per
// sample. The triangles are the pattern's (built on the CPU once per N).
#version 450
#extension GL_GOOGLE_include_directive : require
#extension GL_EXT_control_flow_attributes : require

layout(local_size_x = 64) in;

#include "patch_eval.glsl"

layout(std430, binding = 4) readonly buffer Samples { uint samples[]; };
layout(std430, binding = 5) writeonly buffer Vertices { vec4 vertices[]; };

layout(push_constant) uniform Push { int count; int rowLength; } push;

void main() {
    const int i = int(gl_GlobalInvocationID.x) + int(gl_GlobalInvocationID.y) * push.rowLength;
    if (i >= push.count) return;
    const int patchIndex = int(samples[3 * i]);
    const Sample r = evalPatchLocal(patchIndex, REAL(uintBitsToFloat(samples[3 * i + 1])),
                                    REAL(uintBitsToFloat(samples[3 * i + 2])));
    OSDG2_WRITE_RECORD(vertices, kRecordVectors * i, r)
}
