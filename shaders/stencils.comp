// Stencil application: control point c = sum_k weights[k] * (base[indices[k]]
// - base[anchors[c]]), k over the stencil's [offsets[c], offsets[c]+sizes[c]),
// i.e. Far::StencilTable's flat form (far::buildExportTable), taken relative
// to the anchor base vertex of the control point's patch. By affine
// invariance the patch is the same; the float result keeps the precision of
// the patch's size instead of the model's (osd::patchPointsRelativeTo does
// the same in double). Compiled with OSDG2_DOUBLE (double weights, base
// positions and control points) and without: then base positions arrive as
// float-float pairs (hi, lo), so that base - anchor is exact to float at the
// patch's scale.
#version 450

#ifdef OSDG2_DOUBLE
#define REAL double
#define VEC3 dvec3
#else
#define REAL float
#define VEC3 vec3
#endif

layout(local_size_x = 64) in;

layout(std430, binding = 0) readonly buffer Sizes { int sizes[]; };
layout(std430, binding = 1) readonly buffer Offsets { int offsets[]; };
layout(std430, binding = 2) readonly buffer Indices { int indices[]; };
layout(std430, binding = 3) readonly buffer Weights { REAL weights[]; };
layout(std430, binding = 4) readonly buffer Anchors { int anchors[]; };
#ifdef OSDG2_DOUBLE
layout(std430, binding = 5) readonly buffer BasePositions { double basePositions[]; };  // xyz
#else
layout(std430, binding = 5) readonly buffer BasePositions { float basePositions[]; };  // hi xyz, lo xyz
#endif
layout(std430, binding = 6) writeonly buffer ControlPoints { REAL controlPoints[]; };

layout(push_constant) uniform Push { int numStencils; int rowLength; } push;

#ifdef OSDG2_DOUBLE
VEC3 base(int b) { return VEC3(basePositions[3 * b], basePositions[3 * b + 1], basePositions[3 * b + 2]); }
#else
vec3 hi(int b) { return vec3(basePositions[6 * b], basePositions[6 * b + 1], basePositions[6 * b + 2]); }
vec3 lo(int b) { return vec3(basePositions[6 * b + 3], basePositions[6 * b + 4], basePositions[6 * b + 5]); }
#endif

void main() {
    const int c = int(gl_GlobalInvocationID.x) + int(gl_GlobalInvocationID.y) * push.rowLength;
    if (c >= push.numStencils) return;
    const int anchor = anchors[c];
    VEC3 sum = VEC3(0);
    const int begin = offsets[c], end = begin + sizes[c];
#ifdef OSDG2_DOUBLE
    const VEC3 anchorPosition = base(anchor);
    for (int k = begin; k < end; ++k) sum += weights[k] * (base(indices[k]) - anchorPosition);
#else
    const vec3 anchorHi = hi(anchor), anchorLo = lo(anchor);
    for (int k = begin; k < end; ++k) {
        const int b = indices[k];
        sum += weights[k] * ((hi(b) - anchorHi) + (lo(b) - anchorLo));
    }
#endif
    controlPoints[3 * c] = sum.x;
    controlPoints[3 * c + 1] = sum.y;
    controlPoints[3 * c + 2] = sum.z;
}
