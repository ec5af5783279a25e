// The interior caps of far::StencilTable::caps in the frequency domain (Loop
// 2004, Sections 2, 3 and 11; stencil::SpectralCap on the CPU), after both
// stencil stages, in three dispatches (constant PASS), each over a flat item
// list:
// - PASS 0, item (cap, l, m): the DFT of sector column m relative to a00,
//   X^l_m = sum_k conj(E)^(k l) (a^k_m - a00), E = e^(2 pi i / n);
// - PASS 1, item (cap, l, r): the mode patch point C^l_r = (1/n) sum_m
//   M^l_rm X^l_m with the valence's mode matrices (shared by its caps);
// - PASS 2, item (cap, k, r, output): point r of patch k, the inverse DFT of
//   layer r, a00 + C^0_r + 2 Re sum_{0<l<n/2} E^(k l) C^l_r (+ Re C^(n/2)_r
//   (-1)^k for even n), written to control point `output`; only the points
//   the patches use are items.
// Modes l = 0..n/2 only: mode n-l is the conjugate of mode l (a real ring).
// The DFTs are direct sums over a per-valence phase table (cos, sin of
// 2 pi j / n, j = k l mod n): O(n^2) per cap, in parallel over its items.
//
// Arithmetic: OSDG2_DOUBLE (double pairs) and OSDG2_ACCUMULATE_DOUBLE (float
// pairs, devices with shaderFloat64) in double, relative to a00 as the CPU;
// neither: float relative to a00, the result renormalized onto a00's pair
// (rounding at the scale of the cap, not of the coordinates).
//
// Tables (storage buffers): caps[2c] = (n, first mode entry, first phase,
// first ring point), caps[2c+1] = (first mode datum, first mode patch point,
// 0, 0); ringPoints: control point of each 2-ring column (6n+1 per cap,
// CapStencil's order); modes: (re, im) of M^l_rm at [(l * 6 + m) * 64 + r]
// from the valence's first entry; phases: (cos, sin); items: uvec4 as above;
// modeData and modePatches: scratch, 6 reals (re xyz, im xyz) per entry.
#version 450

#if defined(OSDG2_DOUBLE) || defined(OSDG2_ACCUMULATE_DOUBLE)
#extension GL_ARB_gpu_shader_fp64 : require
#define REAL double
#define REAL3 dvec3
#else
#define REAL float
#define REAL3 vec3
#endif

layout(local_size_x_id = 0) in;
layout(constant_id = 1) const int PASS = 0;

layout(std430, binding = 0) readonly buffer Caps { uvec4 caps[]; };
layout(std430, binding = 1) readonly buffer RingPoints { int ringPoints[]; };
layout(std430, binding = 2) readonly buffer Modes { REAL modes[]; };
layout(std430, binding = 3) readonly buffer Phases { REAL phases[]; };
layout(std430, binding = 4) readonly buffer Items { uvec4 items[]; };
layout(std430, binding = 5) buffer ModeData { REAL modeData[]; };
layout(std430, binding = 6) buffer ModePatches { REAL modePatches[]; };
#ifdef OSDG2_DOUBLE
layout(std430, binding = 7) buffer ControlPoints { double controlPoints[]; };
#else
layout(std430, binding = 7) buffer ControlPoints { vec4 controlPoints[]; };
#endif

layout(push_constant) uniform Push { int groups; int firstItem; int numItems; } push;

#ifdef OSDG2_DOUBLE
void load(int c, out dvec3 hi, out dvec3 lo) {
    hi = dvec3(controlPoints[6 * c], controlPoints[6 * c + 1], controlPoints[6 * c + 2]);
    lo = dvec3(controlPoints[6 * c + 3], controlPoints[6 * c + 4], controlPoints[6 * c + 5]);
}
void store(int c, dvec3 hi, dvec3 lo) {
    for (int k = 0; k < 3; ++k) {
        controlPoints[6 * c + k] = hi[k];
        controlPoints[6 * c + 3 + k] = lo[k];
    }
}
#else
void load(int c, out vec3 hi, out vec3 lo) {
    hi = controlPoints[2 * c].xyz;
    lo = controlPoints[2 * c + 1].xyz;
}
void store(int c, vec3 hi, vec3 lo) {
    controlPoints[2 * c] = vec4(hi, 0.0);
    controlPoints[2 * c + 1] = vec4(lo, 0.0);
}
#endif

// Control point c relative to a00 = (hi0, lo0).
#ifdef OSDG2_DOUBLE
REAL3 relative(int c, dvec3 hi0, dvec3 lo0) {
    dvec3 hi, lo;
    load(c, hi, lo);
    return (hi - hi0) + (lo - lo0);
}
#else
REAL3 relative(int c, vec3 hi0, vec3 lo0) {
    vec3 hi, lo;
    load(c, hi, lo);
#ifdef OSDG2_ACCUMULATE_DOUBLE
    return (dvec3(hi) - dvec3(hi0)) + (dvec3(lo) - dvec3(lo0));
#else
    precise const vec3 difference = (hi - hi0) + (lo - lo0);
    return difference;
#endif
}
#endif

void loadComplex(bool patches, uint entry, out REAL3 re, out REAL3 im) {
    const uint w = 6u * entry;
    if (patches) {
        re = REAL3(modePatches[w], modePatches[w + 1], modePatches[w + 2]);
        im = REAL3(modePatches[w + 3], modePatches[w + 4], modePatches[w + 5]);
    } else {
        re = REAL3(modeData[w], modeData[w + 1], modeData[w + 2]);
        im = REAL3(modeData[w + 3], modeData[w + 4], modeData[w + 5]);
    }
}

void main() {
    const int g = int(gl_GlobalInvocationID.x + gl_GlobalInvocationID.y * gl_NumWorkGroups.x * gl_WorkGroupSize.x);
    if (g >= push.numItems) return;
    const uvec4 item = items[push.firstItem + g];
    const uvec4 cap = caps[2 * item.x], capScratch = caps[2 * item.x + 1];
    const int n = int(cap.x);
    const uint phase = cap.z, ring = cap.w;
#ifdef OSDG2_DOUBLE
    dvec3 hi0, lo0;
#else
    vec3 hi0, lo0;
#endif
    load(ringPoints[ring], hi0, lo0);
    const int modeCount = n / 2 + 1;

    if (PASS == 0) {
        const int l = int(item.y), m = int(item.z);
        REAL3 re = REAL3(0), im = REAL3(0);
        for (int k = 0; k < n; ++k) {
            const REAL3 a = relative(ringPoints[ring + 1 + 6 * k + m], hi0, lo0);
            const uint j = phase + uint((k * l) % n);
            re += a * phases[2 * j];
            im -= a * phases[2 * j + 1];
        }
        const uint w = 6u * (capScratch.x + uint(l * 6 + m));
        for (int c = 0; c < 3; ++c) {
            modeData[w + c] = re[c];
            modeData[w + 3 + c] = im[c];
        }
    } else if (PASS == 1) {
        const int l = int(item.y), r = int(item.z);
        REAL3 re = REAL3(0), im = REAL3(0);
        for (int m = 0; m < 6; ++m) {
            REAL3 xRe, xIm;
            loadComplex(false, capScratch.x + uint(l * 6 + m), xRe, xIm);
            const uint e = 2u * (cap.y + uint((l * 6 + m) * 64 + r));
            const REAL mRe = modes[e], mIm = modes[e + 1];
            re += mRe * xRe - mIm * xIm;
            im += mRe * xIm + mIm * xRe;
        }
        const REAL scale = REAL(1) / REAL(n);
        const uint w = 6u * (capScratch.y + uint(l * 64 + r));
        for (int c = 0; c < 3; ++c) {
            modePatches[w + c] = scale * re[c];
            modePatches[w + 3 + c] = scale * im[c];
        }
    } else {
        const int k = int(item.y), r = int(item.z), point = int(item.w);
        REAL3 re, im;
        loadComplex(true, capScratch.y + uint(r), re, im);
        REAL3 sum = re;
        for (int l = 1; l < modeCount; ++l) {
            loadComplex(true, capScratch.y + uint(l * 64 + r), re, im);
            const uint j = phase + uint((k * l) % n);
            const REAL3 term = re * phases[2 * j] - im * phases[2 * j + 1];
            sum += 2 * l == n ? term : REAL(2) * term;
        }
#ifdef OSDG2_DOUBLE
        precise const dvec3 high = hi0 + sum;
        precise const dvec3 virtualSum = high - hi0;
        precise const dvec3 low = ((hi0 - (high - virtualSum)) + (sum - virtualSum)) + lo0;
        precise const dvec3 resultHi = high + low;
        precise const dvec3 resultLo = low - (resultHi - high);
        store(point, resultHi, resultLo);
#elif defined(OSDG2_ACCUMULATE_DOUBLE)
        const dvec3 result = (dvec3(hi0) + dvec3(lo0)) + sum;
        const vec3 resultHi = vec3(result);
        store(point, resultHi, vec3(result - dvec3(resultHi)));
#else
        precise const vec3 high = hi0 + sum;
        precise const vec3 virtualSum = high - hi0;
        precise const vec3 low = ((hi0 - (high - virtualSum)) + (sum - virtualSum)) + lo0;
        precise const vec3 resultHi = high + low;
        precise const vec3 resultLo = low - (resultHi - high);
        store(point, resultHi, resultLo);
#endif
    }
}
