// Stencil rows over far::PatchTable::GetControlPointStencilTable(), one
// stage per dispatch: control point outputBase + r = sum_k w_k P[i_k] over
// row r, reading the control points written before it (the base vertices,
// which EvalStencils writes in place: the identity rows are copied, not
// multiplied; for the local points, the first stage's rows too) and writing
// its own, in the same buffer.
//
// Rows come in slices of S (the device's subgroup size) consecutive rows,
// entries interleaved: entry k of the slice's row l at firstEntry + k*S + l,
// every row padded to the slice's widest with weight-0 entries on its first
// point, so that the S lanes of a subgroup read S consecutive indices and
// weights (one coalesced load on a GPU, texel fetches of one cache line on
// llvmpipe). An empty row (the replaced Gregory points) has index -1 in its
// first entry and is written as 0, as the reader does.
//
// Control points are pairs (hi, lo), x = hi + lo, so that the difference of
// two nearby control points (patch_eval.glsl evaluates a patch relative to
// its first one) keeps the precision of the difference instead of that of
// the coordinates. Each row is summed relative to its first point (the rows
// are affine), so that its rounding is at the scale of the row's points.
// Three arithmetics:
// - OSDG2_DOUBLE: double pairs, the sum in double, first + sum renormalized
//   by two-sum;
// - OSDG2_ACCUMULATE_DOUBLE (float pairs, devices with shaderFloat64): the
//   pairs and the float-float weights are exact in double, the sum taken in
//   double and rounded to a float pair once;
// - neither (float only): float-float weights, Dekker's two-product and
//   Knuth's two-sum (not fma, which lavapipe does not fuse), about 44 bits.
//   `precise` stops the compiler from contracting or reassociating the
//   compensation away.
//
// Tables: slices[s] = (first entry, width, first row, rows); entries[e] =
// (index, weight, 0): the weight as a float pair (hi, lo) or a double (2
// words), one texel fetch per entry; controlPointsIn: the texel view of
// controlPoints (float: [2c] = (hi, 0), [2c+1] = (lo, 0); double: 6 doubles
// hi xyz, lo xyz in 3 texels).
#version 450

#if defined(OSDG2_DOUBLE) || defined(OSDG2_ACCUMULATE_DOUBLE)
#extension GL_ARB_gpu_shader_fp64 : require
#endif

layout(local_size_x_id = 0) in;

layout(binding = 0) uniform usamplerBuffer slices;
layout(binding = 1) uniform usamplerBuffer entries;
#ifdef OSDG2_DOUBLE
layout(binding = 2) uniform usamplerBuffer controlPointsIn;
layout(std430, binding = 3) writeonly buffer ControlPoints { double controlPoints[]; };
#else
layout(binding = 2) uniform samplerBuffer controlPointsIn;
layout(std430, binding = 3) writeonly buffer ControlPoints { vec4 controlPoints[]; };
#endif

layout(push_constant) uniform Push { int groups; int numSlices; int outputBase; int sliceWidth; } push;

#ifdef OSDG2_DOUBLE
double wordsToDouble(uvec2 words) { return packDouble2x32(words); }
void load(int c, out dvec3 hi, out dvec3 lo) {
    const uvec4 a = texelFetch(controlPointsIn, 3 * c), b = texelFetch(controlPointsIn, 3 * c + 1),
                d = texelFetch(controlPointsIn, 3 * c + 2);
    hi = dvec3(wordsToDouble(a.xy), wordsToDouble(a.zw), wordsToDouble(b.xy));
    lo = dvec3(wordsToDouble(b.zw), wordsToDouble(d.xy), wordsToDouble(d.zw));
}
void store(int c, dvec3 hi, dvec3 lo) {
    for (int k = 0; k < 3; ++k) {
        controlPoints[6 * c + k] = hi[k];
        controlPoints[6 * c + 3 + k] = lo[k];
    }
}
#else
void load(int c, out vec3 hi, out vec3 lo) {
    hi = texelFetch(controlPointsIn, 2 * c).xyz;
    lo = texelFetch(controlPointsIn, 2 * c + 1).xyz;
}
void store(int c, vec3 hi, vec3 lo) {
    controlPoints[2 * c] = vec4(hi, 0.0);
    controlPoints[2 * c + 1] = vec4(lo, 0.0);
}
#endif

void main() {
    const int g = int(gl_GlobalInvocationID.x + gl_GlobalInvocationID.y * gl_NumWorkGroups.x * gl_WorkGroupSize.x);
    const int slice = g / push.sliceWidth, lane = g - slice * push.sliceWidth;
    if (slice >= push.numSlices) return;
    const uvec4 info = texelFetch(slices, slice);
    if (lane >= int(info.w)) return;
    const int firstEntry = int(info.x) + lane, width = int(info.y), step = push.sliceWidth;
    const int c = push.outputBase + int(info.z) + lane;
    const int first = int(texelFetch(entries, firstEntry).x);
#ifdef OSDG2_DOUBLE
    if (first < 0) {
        store(c, dvec3(0), dvec3(0));
        return;
    }
    dvec3 firstHi, firstLo;
    load(first, firstHi, firstLo);
    dvec3 sum = dvec3(0);
    for (int k = 0; k < width; ++k) {
        const int e = firstEntry + k * step;
        const uvec4 entry = texelFetch(entries, e);
        dvec3 hi, lo;
        load(int(entry.x), hi, lo);
        sum += wordsToDouble(entry.yz) * ((hi - firstHi) + (lo - firstLo));
    }
    precise const dvec3 high = firstHi + sum;
    precise const dvec3 virtualSum = high - firstHi;
    precise const dvec3 low = ((firstHi - (high - virtualSum)) + (sum - virtualSum)) + firstLo;
    precise const dvec3 resultHi = high + low;
    precise const dvec3 resultLo = low - (resultHi - high);
    store(c, resultHi, resultLo);
#else
    if (first < 0) {
        store(c, vec3(0), vec3(0));
        return;
    }
    vec3 firstHi, firstLo;
    load(first, firstHi, firstLo);
#ifdef OSDG2_ACCUMULATE_DOUBLE
    dvec3 sum = dvec3(0);
    for (int k = 0; k < width; ++k) {
        const int e = firstEntry + k * step;
        const uvec4 entry = texelFetch(entries, e);
        vec3 hi, lo;
        load(int(entry.x), hi, lo);
        const vec2 w = uintBitsToFloat(entry.yz);
        sum += (double(w.x) + double(w.y)) * ((dvec3(hi) - dvec3(firstHi)) + (dvec3(lo) - dvec3(firstLo)));
    }
    const dvec3 result = (dvec3(firstHi) + dvec3(firstLo)) + sum;
    const vec3 resultHi = vec3(result);
    store(c, resultHi, vec3(result - dvec3(resultHi)));
#else
    precise vec3 sumHi = vec3(0), sumLo = vec3(0);
    for (int k = 0; k < width; ++k) {
        const int e = firstEntry + k * step;
        const uvec4 entry = texelFetch(entries, e);
        vec3 hi, lo;
        load(int(entry.x), hi, lo);
        const vec2 w = uintBitsToFloat(entry.yz);
        const float weightHi = w.x, weightLo = w.y;
        // Nearby points: hi - firstHi is exact (Sterbenz; base positions
        // share one grid, vk::Evaluator::EvalStencils) or nearly so.
        precise const vec3 xHi = hi - firstHi;
        precise const vec3 xLo = lo - firstLo;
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
#endif
}
