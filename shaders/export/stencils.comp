// osdg2 export: the stencil update, base positions to control points
// (docs/export-format.md, "Shaders"). One invocation per control point c:
//   controlPoints[3c..3c+2] = b + sum over k in [stencilOffsets[c], stencilOffsets[c+1])
//                             of stencilWeights[k] * (basePositions[3 stencilIndices[k] ..] - b)
// with b the stencil's first base vertex: the weights sum to 1, and the
// sum relative to b rounds at the scale of the stencil's support.
// Push constants: count (control points), rowLength (invocations per row of
// the dispatch grid: c = x + y * rowLength).
#version 450

layout(local_size_x = 64) in;

layout(std430, binding = 0) readonly buffer StencilOffsets { uint stencilOffsets[]; };  // NC + 1
layout(std430, binding = 1) readonly buffer StencilIndices { uint stencilIndices[]; };  // NW
layout(std430, binding = 2) readonly buffer StencilWeights { float stencilWeights[]; };  // NW
layout(std430, binding = 3) readonly buffer BasePositions { float basePositions[]; };   // 3 NB
layout(std430, binding = 4) writeonly buffer ControlPoints { float controlPoints[]; };  // 3 NC

layout(push_constant) uniform Osdg2Dispatch { uint count; uint rowLength; } dispatch;

void main() {
    const uint c = gl_GlobalInvocationID.x + gl_GlobalInvocationID.y * dispatch.rowLength;
    if (c >= dispatch.count) return;
    const uint begin = stencilOffsets[c], end = stencilOffsets[c + 1u];
    if (begin == end) {
        controlPoints[3u * c] = 0.0;
        controlPoints[3u * c + 1u] = 0.0;
        controlPoints[3u * c + 2u] = 0.0;
        return;
    }
    // Relative to the stencil's first base vertex (the weights sum to 1).
    const uint o = 3u * stencilIndices[begin];
    const vec3 origin = vec3(basePositions[o], basePositions[o + 1u], basePositions[o + 2u]);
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
