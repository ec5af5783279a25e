// The second stage of far::PatchTable::GetControlPointStencilTable(): local
// point c = firstLocal + r (the caps' points and the Gregory points that
// stay) is sum_k weights[k] * controlPoints[indices[k]], k over row r,
// [offsets[r], offsets[r] + sizes[r]), from control points the stencils
// shader has written (indices below firstLocal). Runs after it, in place.
//
// Control points are (hi, lo) pairs, x = hi + lo. Each sum is taken relative
// to the row's first control point (the rows are affine): the differences of
// nearby points keep their digits, so a cap's curvature does not depend on
// where it lies. Double (OSDG2_DOUBLE): the difference of pairs, the sum in
// double, first + sum renormalized by two-sum. Float: weights as float-float
// pairs and Dekker's two-product with Knuth's two-sum, as in stencils.comp.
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
layout(std430, binding = 3) readonly buffer Weights { REAL weights[]; };  // double; float: hi, lo per weight
layout(std430, binding = 4) buffer ControlPoints { VEC4 controlPoints[]; };  // (hi xyz, 0), (lo xyz, 0)

layout(push_constant) uniform Push { int numLocal; int rowLength; int firstLocal; } push;

VEC3 hi(int c) { return controlPoints[2 * c].xyz; }
VEC3 lo(int c) { return controlPoints[2 * c + 1].xyz; }
void store(int c, VEC3 high, VEC3 low) {
    controlPoints[2 * c] = VEC4(high, 0.0);
    controlPoints[2 * c + 1] = VEC4(low, 0.0);
}

void main() {
    const int row = int(gl_GlobalInvocationID.x) + int(gl_GlobalInvocationID.y) * push.rowLength;
    if (row >= push.numLocal) return;
    const int c = push.firstLocal + row;
    const int begin = offsets[row], end = begin + sizes[row];
    if (begin == end) {
        store(c, VEC3(0), VEC3(0));
        return;
    }
    const int first = indices[begin];
    const VEC3 firstHi = hi(first), firstLo = lo(first);
#ifdef OSDG2_DOUBLE
    VEC3 sum = VEC3(0);
    for (int k = begin; k < end; ++k) {
        const int b = indices[k];
        sum += weights[k] * ((hi(b) - firstHi) + (lo(b) - firstLo));
    }
    precise const VEC3 high = firstHi + sum;
    precise const VEC3 virtualSum = high - firstHi;
    precise const VEC3 low = ((firstHi - (high - virtualSum)) + (sum - virtualSum)) + firstLo;
    precise const VEC3 resultHi = high + low;
    precise const VEC3 resultLo = low - (resultHi - high);
    store(c, resultHi, resultLo);
#else
    precise vec3 sumHi = vec3(0), sumLo = vec3(0);
    for (int k = begin; k < end; ++k) {
        const int b = indices[k];
        const float weightHi = weights[2 * k], weightLo = weights[2 * k + 1];
        // Nearby points: hi(b) - firstHi is exact (Sterbenz) or nearly so.
        precise const vec3 xHi = hi(b) - firstHi;
        precise const vec3 xLo = lo(b) - firstLo;
        precise const vec3 product = weightHi * xHi;
        precise const float weightSplit = 4097.0 * weightHi;
        precise const float weightHiHi = weightSplit - (weightSplit - weightHi);
        precise const float weightHiLo = weightHi - weightHiHi;
        precise const vec3 xSplit = 4097.0 * xHi;
        precise const vec3 xHiHi = xSplit - (xSplit - xHi);
        precise const vec3 xHiLo = xHi - xHiHi;
        precise const vec3 productError =
            ((weightHiHi * xHiHi - product) + weightHiHi * xHiLo + weightHiLo * xHiHi) + weightHiLo * xHiLo;
        precise const vec3 sum = sumHi + product;
        precise const vec3 virtualProduct = sum - sumHi;
        precise const vec3 sumError = (sumHi - (sum - virtualProduct)) + (product - virtualProduct);
        sumHi = sum;
        sumLo += sumError + productError + (weightHi * xLo + weightLo * xHi);
    }
    precise const vec3 high = firstHi + sumHi;
    precise const vec3 virtualSum = high - firstHi;
    precise const vec3 highError = (firstHi - (high - virtualSum)) + (sumHi - virtualSum);
    precise const vec3 low = highError + (firstLo + sumLo);
    precise const vec3 resultHi = high + low;
    precise const vec3 resultLo = low - (resultHi - high);
    store(c, resultHi, resultLo);
#endif
}
