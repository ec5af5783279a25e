// osdg2 export: EvaluatePatch at given points (docs/export-format.md,
// "Shaders"). coords[i] = (patch, ptex u, ptex v as float bits, unused);
// record i = 7 vec4 at results[7i..]: (position, H), (du, K), (dv, 0),
// (normal, 0), (duu, 0), (duv, 0), (dvv, 0).
#version 450
#extension GL_GOOGLE_include_directive : require
#extension GL_EXT_control_flow_attributes : require

layout(local_size_x = 64) in;

#include "osdg2_patch.glsl"

layout(std430, binding = 3) readonly buffer Coords { uvec4 coords[]; };
layout(std430, binding = 4) writeonly buffer Results { vec4 results[]; };

layout(push_constant) uniform Osdg2Dispatch { uint count; uint rowLength; } dispatch;

void main() {
    const uint i = gl_GlobalInvocationID.x + gl_GlobalInvocationID.y * dispatch.rowLength;
    if (i >= dispatch.count) return;
    const uvec4 coord = coords[i];
    const Osdg2Sample r = EvaluatePatch(coord.x, uintBitsToFloat(coord.y), uintBitsToFloat(coord.z));
    results[7u * i] = vec4(r.position, r.mean);
    results[7u * i + 1u] = vec4(r.du, r.gaussian);
    results[7u * i + 2u] = vec4(r.dv, 0.0);
    results[7u * i + 3u] = vec4(r.normal, 0.0);
    results[7u * i + 4u] = vec4(r.duu, 0.0);
    results[7u * i + 5u] = vec4(r.duv, 0.0);
    results[7u * i + 6u] = vec4(r.dvv, 0.0);
}
