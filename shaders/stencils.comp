// Stencil application over far::PatchTable::GetControlPointStencilTable():
// control point c is base vertex c for the first numCopies stencils (the
// table's identity rows, copied), else sum_k weights[k] * base[indices[k]],
// k over row r = c - numCopies, [offsets[r], offsets[r] + sizes[r]): the flat
// rows after the identity ones (vk::Evaluator uploads only those).
//
// Every control point is written as a pair (hi, lo), x = hi + lo, so that
// the difference of two nearby control points (patch_eval.glsl evaluates a
// patch relative to its first one) keeps the precision of the difference
// instead of that of the coordinates: on small, nearly flat patches (the
// bishop's caps) the rounding of absolute coordinates alone moves the
// curvature by 1e-5 in double. Each sum is taken relative to the row's first
// base vertex.
//
// Double (OSDG2_DOUBLE): the sum in double, hi + lo = first + sum by
// two-sum. Float: base positions arrive as float-float pairs with hi on a
// common grid (so that differences of hi are exact, see
// Evaluator::EvalStencils), weights as float-float pairs, and the sum is
// taken with error-free transformations (Knuth's two-sum, Dekker's
// two-product: not fma, which lavapipe does not fuse): about 44 bits.
// `precise` stops the compiler from contracting or reassociating the
// compensation away.
#version 450

#ifdef OSDG2_DOUBLE
#define REAL double
#define VEC3 dvec3
#define VEC4 dvec4
#else
#define REAL float
#define VEC3 vec3
#define VEC4 vec4
#endif

layout(local_size_x = 64) in;

layout(std430, binding = 0) readonly buffer Sizes { int sizes[]; };
layout(std430, binding = 1) readonly buffer Offsets { int offsets[]; };
layout(std430, binding = 2) readonly buffer Indices { int indices[]; };
layout(std430, binding = 3) readonly buffer Weights { REAL weights[]; };              // double; float: hi, lo per weight
// 4-vectors: llvmpipe loads one per lane far faster than 3 scalars.
layout(std430, binding = 4) readonly buffer BasePositions { VEC4 basePositions[]; };  // double (xyz, 0); float (hi xyz, 0), (lo xyz, 0)
layout(std430, binding = 5) writeonly buffer ControlPoints { VEC4 controlPoints[]; };  // (hi xyz, 0), (lo xyz, 0)

layout(push_constant) uniform Push { int numStencils; int rowLength; int numCopies; } push;

#ifdef OSDG2_DOUBLE
VEC3 base(int b) { return basePositions[b].xyz; }
#else
vec3 hi(int b) { return basePositions[2 * b].xyz; }
vec3 lo(int b) { return basePositions[2 * b + 1].xyz; }
#endif
void store(int c, VEC3 high, VEC3 low) {
    controlPoints[2 * c] = VEC4(high, 0.0);
    controlPoints[2 * c + 1] = VEC4(low, 0.0);
}

void main() {
    const int c = int(gl_GlobalInvocationID.x) + int(gl_GlobalInvocationID.y) * push.rowLength;
    if (c >= push.numStencils) return;
    if (c < push.numCopies) {
#ifdef OSDG2_DOUBLE
        store(c, base(c), VEC3(0));
#else
        store(c, hi(c), lo(c));
#endif
        return;
    }
    const int row = c - push.numCopies;
    const int begin = offsets[row], end = begin + sizes[row];
    if (begin == end) {
        store(c, VEC3(0), VEC3(0));
        return;
    }
    const int first = indices[begin];
#ifdef OSDG2_DOUBLE
    // Relative to the first base vertex; then first + sum as a pair (two-sum).
    const VEC3 firstPosition = base(first);
    VEC3 sum = VEC3(0);
    for (int k = begin; k < end; ++k) sum += weights[k] * (base(indices[k]) - firstPosition);
    precise const VEC3 high = firstPosition + sum;
    precise const VEC3 virtualSum = high - firstPosition;
    precise const VEC3 low = (firstPosition - (high - virtualSum)) + (sum - virtualSum);
    store(c, high, low);
#else
    const vec3 firstHi = hi(first), firstLo = lo(first);
    precise vec3 sumHi = vec3(0), sumLo = vec3(0);
    for (int k = begin; k < end; ++k) {
        const int b = indices[k];
        const float weightHi = weights[2 * k], weightLo = weights[2 * k + 1];
        precise const vec3 xHi = hi(b) - firstHi;  // exact: both on the grid
        precise const vec3 xLo = lo(b) - firstLo;
        // Dekker's exact product weightHi * xHi = product + productError,
        // from both factors split into 12-bit halves (Veltkamp).
        precise const vec3 product = weightHi * xHi;
        precise const float weightSplit = 4097.0 * weightHi;
        precise const float weightHiHi = weightSplit - (weightSplit - weightHi);
        precise const float weightHiLo = weightHi - weightHiHi;
        precise const vec3 xSplit = 4097.0 * xHi;
        precise const vec3 xHiHi = xSplit - (xSplit - xHi);
        precise const vec3 xHiLo = xHi - xHiHi;
        precise const vec3 productError =
            ((weightHiHi * xHiHi - product) + weightHiHi * xHiLo + weightHiLo * xHiHi) + weightHiLo * xHiLo;
        precise const vec3 sum = sumHi + product;  // Knuth's two-sum
        precise const vec3 virtualProduct = sum - sumHi;
        precise const vec3 sumError = (sumHi - (sum - virtualProduct)) + (product - virtualProduct);
        sumHi = sum;
        sumLo += sumError + productError + (weightHi * xLo + weightLo * xHi);
    }
    // first + (sumHi + sumLo), renormalized to a pair.
    precise const vec3 high = firstHi + sumHi;
    precise const vec3 virtualSum = high - firstHi;
    precise const vec3 highError = (firstHi - (high - virtualSum)) + (sumHi - virtualSum);
    precise const vec3 low = highError + (firstLo + sumLo);
    precise const vec3 resultHi = high + low;
    precise const vec3 resultLo = low - (resultHi - high);
    store(c, resultHi, resultLo);
#endif
}
