// Limit position, derivatives, normal and curvature at patch coordinates of
// one patch kind (kKind): coords[firstCoord + i] = (patch index, ptex u,
// ptex v (as float bits), output index).
// kRecord (constant 2): 1, one vk::PointRecord per point (every attribute,
// kOrder 2); 0, the attributes up to kOrder as vec4 each (position; du, dv;
// duu, duv, dvv), point-major.
#version 450
#extension GL_GOOGLE_include_directive : require
#extension GL_EXT_control_flow_attributes : require

layout(local_size_x_id = 0) in;
layout(constant_id = 2) const int kRecord = 1;

#include "patch_eval.glsl"

layout(binding = 3) uniform usamplerBuffer coords;
layout(std430, binding = 4) writeonly buffer Results { vec4 results[]; };

layout(push_constant) uniform Push { int groups; int firstCoord; int count; } push;

void main() {
    const int i = int(gl_GlobalInvocationID.x + gl_GlobalInvocationID.y * gl_NumWorkGroups.x * gl_WorkGroupSize.x);
    if (i >= push.count) return;
    const uvec4 coord = texelFetch(coords, push.firstCoord + i);
    const Sample r = evalPatchPtex(int(coord.x), uintBitsToFloat(coord.y), uintBitsToFloat(coord.z));
    const int o = int(coord.w);
    if (kRecord != 0) {
        OSDG2_WRITE_RECORD(results, kRecordVectors * o, r)
    } else {
        const int vectors = kOrder == 0 ? 1 : kOrder == 1 ? 3 : 6;
        results[vectors * o] = vec4(vec3(r.position), 0.0);
        if (kOrder >= 1) {
            results[vectors * o + 1] = vec4(vec3(r.du), 0.0);
            results[vectors * o + 2] = vec4(vec3(r.dv), 0.0);
        }
        if (kOrder >= 2) {
            results[vectors * o + 3] = vec4(vec3(r.duu), 0.0);
            results[vectors * o + 4] = vec4(vec3(r.duv), 0.0);
            results[vectors * o + 5] = vec4(vec3(r.dvv), 0.0);
        }
    }
}
