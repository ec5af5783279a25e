// Patch evaluation shared by eval_patches.comp and tessellate.comp, on the
// tables of far::PatchTable itself (the ones osd::CpuEvaluator uses):
// regular patches as OpenSubdiv's bicubic B-spline patches with its boundary
// rule, biseptic Bezier patches (64 points) and OpenSubdiv's Gregory basis
// patches (20 points); first and second derivatives, unit normal, curvature.
//
// A tensor-product patch is evaluated in two steps: the column at t (for
// every control index along s, the sums over the control indices along t
// with the t basis), then the combination of the column with the s basis.
// A point is one column and one combination; tessellate.comp takes one
// column per grid column and combines it with every grid row (B_u C B_v^T).
//
// Bernstein values use a power table and binomial coefficients, never an
// in-place de Casteljau loop: lavapipe silently miscompiled two such loops
// (Mesa 22.3). Every path is tested against the CPU evaluator
// (tests/vulkan_test.cpp).
//
// Precision: compiled twice, with OSDG2_DOUBLE (control points and all
// arithmetic in double; needs shaderFloat64) and without (float). Either
// way the control points are (hi, lo) pairs (stencils.comp); a patch's
// position is taken relative to its first control point and its
// derivatives in difference form (sums of differences of neighbouring
// control points with positive weights), the differences of the pairs
// taken before rounding. So the rounding is at the scale of each quantity
// itself: positions of the patch's size, derivatives of their own, and the
// normal components of nearly tangential second derivatives keep their
// digits. The output records are float either way.
//
// Tables, read as texel buffers (llvmpipe fetches texels several times
// faster than it loads storage buffers, one lane at a time):
//   patchInfo[2p]       kind (0 regular, 1 biseptic, 2 Gregory), first texel of the patch's control point
//                       indices (4 per texel), boundary mask (Far::PatchParam::GetBoundary()), transition mask
//   patchInfo[2p+1]     float bits: ptex u0, v0, size, derivative scale 2^depth (d/du = scale d/ds)
//   controlPointIndices far::PatchTable::GetPatchControlPoints(), 4 per texel, each patch from a texel of its own
//   controlPoints       EvalStencils output, float: [2c] = (hi xyz, 0), [2c+1] = (lo xyz, 0); double: 6 doubles
//                       hi xyz, lo xyz in 3 texels of 4 words (x = hi + lo)
//
// Specialization constants: 1, kOrder, the highest derivative computed (0,
// 1, 2; the shaders' outputs decide it, the compiler drops the rest); 4,
// kKind, the one patch kind a pipeline evaluates (0 regular, 1 biseptic, 2
// Gregory). llvmpipe runs both sides of a branch that is not uniform at
// compile time, so a shader with all three kinds cost every point the three
// evaluations; the evaluator sorts points and grids by kind instead.

#ifdef OSDG2_DOUBLE
#extension GL_ARB_gpu_shader_fp64 : require
#define REAL double
#define VEC3 dvec3
#define VEC4 dvec4
#else
#define REAL float
#define VEC3 vec3
#define VEC4 vec4
#endif

layout(constant_id = 1) const int kOrder = 2;
layout(constant_id = 4) const int kKind = 0;

layout(binding = 0) uniform usamplerBuffer patchInfo;
layout(binding = 1) uniform isamplerBuffer controlPointIndices;
#ifdef OSDG2_DOUBLE
layout(binding = 2) uniform usamplerBuffer controlPoints;
#else
layout(binding = 2) uniform samplerBuffer controlPoints;
#endif

// One output record per sample (kRecordVectors vec4, 28 floats): position,
// du, dv, duu, duv, dvv, normal (3 each), H, K, k1, k2, and the second
// fundamental form L, M, N (normal . duu, duv, dvv). Must match vk::PointRecord.
const int kRecordVectors = 7;
// The viewer's vertex (vk::DrawVertex, 3 vec4): position, normal, H, K,
// kMax, patch kind, (s, t).
const int kDrawVectors = 3;

struct Sample {
    VEC3 position, du, dv, duu, duv, dvv;
};

struct PatchInfo {
    int kind, firstIndexTexel, boundary, transition;
    vec4 range;  // u0, v0, size, derivative scale
};

PatchInfo patchInfoOf(int p) {
    const uvec4 words = texelFetch(patchInfo, 2 * p);
    return PatchInfo(int(words.x), int(words.y), int(words.z), int(words.w),
                     uintBitsToFloat(texelFetch(patchInfo, 2 * p + 1)));
}

#ifdef OSDG2_DOUBLE
double wordsToDouble(uvec2 words) { return packDouble2x32(words); }
void loadPoint(int c, out VEC3 hi, out VEC3 lo) {
    const uvec4 a = texelFetch(controlPoints, 3 * c), b = texelFetch(controlPoints, 3 * c + 1),
                d = texelFetch(controlPoints, 3 * c + 2);
    hi = dvec3(wordsToDouble(a.xy), wordsToDouble(a.zw), wordsToDouble(b.xy));
    lo = dvec3(wordsToDouble(b.zw), wordsToDouble(d.xy), wordsToDouble(d.zw));
}
#else
void loadPoint(int c, out VEC3 hi, out VEC3 lo) {
    hi = texelFetch(controlPoints, 2 * c).xyz;
    lo = texelFetch(controlPoints, 2 * c + 1).xyz;
}
#endif

// C(n, i) for n, i < 8, row n at 8n.
const float kBinomial[64] = float[64](
    1, 0, 0, 0, 0, 0, 0, 0,
    1, 1, 0, 0, 0, 0, 0, 0,
    1, 2, 1, 0, 0, 0, 0, 0,
    1, 3, 3, 1, 0, 0, 0, 0,
    1, 4, 6, 4, 1, 0, 0, 0,
    1, 5, 10, 10, 5, 1, 0, 0,
    1, 6, 15, 20, 15, 6, 1, 0,
    1, 7, 21, 35, 35, 21, 7, 1);

// Bernstein polynomials of degree N, N-1 and N-2 at x, for a constant N:
// B_i^m(x) = C(m,i) x^i (1-x)^(m-i) from power tables (the derivatives are
// taken in difference form, below). Every loop has constant bounds and is
// unrolled, so that no local array is indexed dynamically: llvmpipe turns
// dynamic indexing into per-lane code that takes minutes to compile.
#define OSDG2_BERNSTEIN(NAME, N)                                                                  \
    void NAME(REAL x, out REAL value[N + 1], out REAL lower1[N], out REAL lower2[N - 1]) {        \
        REAL xPower[N + 1], yPower[N + 1];                                                        \
        xPower[0] = 1.0;                                                                          \
        yPower[0] = 1.0;                                                                          \
        [[unroll]] for (int k = 1; k <= N; ++k) {                                                 \
            xPower[k] = xPower[k - 1] * x;                                                        \
            yPower[k] = yPower[k - 1] * (1.0 - x);                                                \
        }                                                                                         \
        [[unroll]] for (int i = 0; i <= N; ++i)                                                   \
            value[i] = REAL(kBinomial[8 * N + i]) * xPower[i] * yPower[N - i];                    \
        [[unroll]] for (int i = 0; i < N; ++i)                                                    \
            lower1[i] = REAL(kBinomial[8 * (N - 1) + i]) * xPower[i] * yPower[N - 1 - i];         \
        [[unroll]] for (int i = 0; i < N - 1; ++i)                                                \
            lower2[i] = REAL(kBinomial[8 * (N - 2) + i]) * xPower[i] * yPower[N - 2 - i];         \
    }
OSDG2_BERNSTEIN(bernstein3, 3)
OSDG2_BERNSTEIN(bernstein7, 7)

// The uniform cubic B-spline basis at x as Far::PatchTable::EvaluateBasis
// has it (values), and in difference form: first derivative = sum of
// first[k] (P_k+1 - P_k) (the quadratic B-spline basis), second = sum of
// second[k] (P_k+2 - 2 P_k+1 + P_k) (the linear one). OpenSubdiv's boundary
// rule (the missing point beyond a boundary edge is the reflection
// 2 P1 - P2; low: index 0 is missing, high: index 3) folds into them: the
// value weights as Far folds them, the difference next to the missing point
// equals its neighbour, the second difference there vanishes.
// osd::deviceBasisTable computes the same on the CPU for tessellate.comp.
void bspline(REAL x, bool low, bool high, out REAL value[4], out REAL first[3], out REAL second[2]) {
    const REAL x2 = x * x, x3 = x2 * x;
    value[0] = (1.0 - 3.0 * (x - x2) - x3) / 6.0;
    value[1] = (4.0 - 6.0 * x2 + 3.0 * x3) / 6.0;
    value[2] = (1.0 + 3.0 * (x + x2 - x3)) / 6.0;
    value[3] = x3 / 6.0;
    first[0] = 0.5 * (1.0 - x) * (1.0 - x);
    first[1] = 0.5 + x - x2;
    first[2] = 0.5 * x2;
    second[0] = 1.0 - x;
    second[1] = x;
    if (low) {
        value[2] -= value[0];
        value[1] += 2.0 * value[0];
        value[0] = 0.0;
        first[1] += first[0];
        first[0] = 0.0;
        second[0] = 0.0;
    }
    if (high) {
        value[1] -= value[3];
        value[2] += 2.0 * value[3];
        value[3] = 0.0;
        first[1] += first[2];
        first[2] = 0.0;
        second[1] = 0.0;
    }
}

// Differences of pairs, hi and lo parts apart, rounded once: P_b - P_a,
// P_c - 2 P_b + P_a, and P_d - P_c - P_b + P_a. Derivatives are sums of
// these with positive weights (difference form), so that their rounding is
// at the scale of the differences (of the derivatives themselves), not of
// the points: the normal components of nearly tangential second
// derivatives keep their digits in float.
#define OSDG2_D1(H, L, a, b) ((H[b] - H[a]) + (L[b] - L[a]))
#define OSDG2_D2(H, L, a, b, c) (((H[c] - H[b]) - (H[b] - H[a])) + ((L[c] - L[b]) - (L[b] - L[a])))
#define OSDG2_DX(H, L, a, b, c, d) (((H[d] - H[c]) - (H[b] - H[a])) + ((L[d] - L[c]) - (L[b] - L[a])))

// A patch's K control points as pairs H[k] + L[k], from the index texels
// at firstTexel (4 indices each).
#define OSDG2_LOAD(H, L, firstTexel, K)                                   \
    VEC3 H[K], L[K];                                                      \
    [[unroll]] for (int q = 0; q < K / 4; ++q) {                          \
        const ivec4 c = texelFetch(controlPointIndices, (firstTexel) + q); \
        loadPoint(c.x, H[4 * q], L[4 * q]);                               \
        loadPoint(c.y, H[4 * q + 1], L[4 * q + 1]);                       \
        loadPoint(c.z, H[4 * q + 2], L[4 * q + 2]);                       \
        loadPoint(c.w, H[4 * q + 3], L[4 * q + 3]);                       \
    }

// The column of a tensor-product patch of degree D at one t: for each
// control index i along s, with IDX(i, j) the point of s index i and t
// index j and (bt, bt1, bt2) the t basis (value, first and second
// difference weights):
//   row[i]   = sum_j bt[j] (P(i,j) - P(0,0))       -> position (with bs)
//   rowT[i]  = sum_j bt1[j] D1 along t             -> dv (with bs)
//   rowTT[i] = sum_j bt2[j] D2 along t             -> dvv (with bs)
//   rowS[i]  = sum_j bt[j] D1 along s, i < D       -> du (with bs1)
//   rowST[i] = sum_j bt1[j] DX, i < D              -> duv (with bs1)
//   rowSS[i] = sum_j bt[j] D2 along s, i < D - 1   -> duu (with bs2)
// Terms of orders above kOrder are skipped (and dropped by the compiler).
#define OSDG2_COLUMN_TYPE(NAME, D)                                                     \
    struct NAME {                                                                      \
        VEC3 row[D + 1], rowT[D + 1], rowTT[D + 1], rowS[D], rowST[D], rowSS[D - 1];    \
    };
OSDG2_COLUMN_TYPE(Column3, 3)
OSDG2_COLUMN_TYPE(Column7, 7)

#define OSDG2_COLUMN(COL, H, L, D, IDX, bt, bt1, bt2)                                                          \
    [[unroll]] for (int i = 0; i <= D; ++i) {                                                                  \
        COL.row[i] = VEC3(0);                                                                                  \
        COL.rowT[i] = VEC3(0);                                                                                 \
        COL.rowTT[i] = VEC3(0);                                                                                \
        [[unroll]] for (int j = 0; j <= D; ++j) COL.row[i] += bt[j] * OSDG2_D1(H, L, 0, IDX(i, j));             \
        if (kOrder >= 1)                                                                                       \
            [[unroll]] for (int j = 0; j < D; ++j) COL.rowT[i] += bt1[j] * OSDG2_D1(H, L, IDX(i, j), IDX(i, j + 1)); \
        if (kOrder >= 2)                                                                                       \
            [[unroll]] for (int j = 0; j < D - 1; ++j)                                                         \
                COL.rowTT[i] += bt2[j] * OSDG2_D2(H, L, IDX(i, j), IDX(i, j + 1), IDX(i, j + 2));               \
    }                                                                                                          \
    [[unroll]] for (int i = 0; i < D; ++i) {                                                                   \
        COL.rowS[i] = VEC3(0);                                                                                 \
        COL.rowST[i] = VEC3(0);                                                                                \
        if (kOrder >= 1)                                                                                       \
            [[unroll]] for (int j = 0; j <= D; ++j) COL.rowS[i] += bt[j] * OSDG2_D1(H, L, IDX(i, j), IDX(i + 1, j)); \
        if (kOrder >= 2)                                                                                       \
            [[unroll]] for (int j = 0; j < D; ++j)                                                             \
                COL.rowST[i] += bt1[j] * OSDG2_DX(H, L, IDX(i, j), IDX(i, j + 1), IDX(i + 1, j), IDX(i + 1, j + 1)); \
    }                                                                                                          \
    [[unroll]] for (int i = 0; i < D - 1; ++i) {                                                               \
        COL.rowSS[i] = VEC3(0);                                                                                \
        if (kOrder >= 2)                                                                                       \
            [[unroll]] for (int j = 0; j <= D; ++j)                                                            \
                COL.rowSS[i] += bt[j] * OSDG2_D2(H, L, IDX(i, j), IDX(i + 1, j), IDX(i + 2, j));                \
    }

// The column combined with the s basis (bs, bs1, bs2); derivatives scaled by
// SCALE1 (first), SCALE2 (second along one direction), SCALEX (mixed): the
// Bernstein difference weights need D, D (D - 1) and D^2, the B-spline ones 1.
#define OSDG2_COMBINE(r, COL, D, bs, bs1, bs2, SCALE1, SCALE2, SCALEX)                    \
    r = Sample(VEC3(0), VEC3(0), VEC3(0), VEC3(0), VEC3(0), VEC3(0));                      \
    [[unroll]] for (int i = 0; i <= D; ++i) {                                             \
        r.position += bs[i] * COL.row[i];                                                 \
        if (kOrder >= 1) r.dv += bs[i] * COL.rowT[i];                                     \
        if (kOrder >= 2) r.dvv += bs[i] * COL.rowTT[i];                                   \
    }                                                                                     \
    [[unroll]] for (int i = 0; i < D; ++i) {                                              \
        if (kOrder >= 1) r.du += bs1[i] * COL.rowS[i];                                    \
        if (kOrder >= 2) r.duv += bs1[i] * COL.rowST[i];                                  \
    }                                                                                     \
    [[unroll]] for (int i = 0; i < D - 1; ++i)                                            \
        if (kOrder >= 2) r.duu += bs2[i] * COL.rowSS[i];                                  \
    r.du *= REAL(SCALE1);                                                                 \
    r.dv *= REAL(SCALE1);                                                                 \
    r.duu *= REAL(SCALE2);                                                                \
    r.duv *= REAL(SCALEX);                                                                \
    r.dvv *= REAL(SCALE2);

// Bezier nets: point i*(D+1)+j, i the s index. Regular patches: Far's
// order 4j+i, i along s (j along t).
#define OSDG2_BEZIER3_INDEX(i, j) ((i) * 4 + (j))
#define OSDG2_BEZIER7_INDEX(i, j) ((i) * 8 + (j))
#define OSDG2_REGULAR_INDEX(i, j) ((j) * 4 + (i))

// The regular patch's B-spline basis variant of one direction: bit 0 the
// point before the low end missing, bit 1 beyond the high end. Far's
// boundary mask: 1: t = 0, 2: s = 1, 4: t = 1, 8: s = 0.
int variantS(int boundary) { return ((boundary & 8) != 0 ? 1 : 0) | ((boundary & 2) != 0 ? 2 : 0); }
int variantT(int boundary) { return ((boundary & 1) != 0 ? 1 : 0) | ((boundary & 4) != 0 ? 2 : 0); }

Sample evalBiseptic(int firstTexel, REAL s, REAL t) {
    OSDG2_LOAD(H, L, firstTexel, 64)
    REAL bs[8], bs1[7], bs2[6], bt[8], bt1[7], bt2[6];
    bernstein7(s, bs, bs1, bs2);
    bernstein7(t, bt, bt1, bt2);
    Column7 column;
    OSDG2_COLUMN(column, H, L, 7, OSDG2_BEZIER7_INDEX, bt, bt1, bt2)
    Sample r;
    OSDG2_COMBINE(r, column, 7, bs, bs1, bs2, 7, 42, 49)
    r.position = H[0] + (L[0] + r.position);
    return r;
}

// Regular patch: 16 B-spline control points 4j+i, i along s, j along t (Far's
// order), with the boundary rule of Far's mask.
Sample evalRegular(int firstTexel, int boundary, REAL s, REAL t) {
    OSDG2_LOAD(H, L, firstTexel, 16)
    REAL ws[4], qs[3], ls[2], wt[4], qt[3], lt[2];
    bspline(s, (boundary & 8) != 0, (boundary & 2) != 0, ws, qs, ls);
    bspline(t, (boundary & 1) != 0, (boundary & 4) != 0, wt, qt, lt);
    Column3 column;
    OSDG2_COLUMN(column, H, L, 3, OSDG2_REGULAR_INDEX, wt, qt, lt)
    Sample r;
    OSDG2_COMBINE(r, column, 3, ws, qs, ls, 1, 1, 1)
    r.position = H[0] + (L[0] + r.position);
    return r;
}

// OpenSubdiv's Gregory basis patch (docs/export-format.md): the bicubic
// Bezier patch whose interior points are the rational blends of the face
// points at (s, t). Derivatives as Far::PatchTable::EvaluateBasis computes
// them: the blends held fixed, only the Bernstein factors differentiated.
Sample evalGregory(int firstTexel, REAL s, REAL t) {
    OSDG2_LOAD(G, GL, firstTexel, 20)
    // Gregory point of each Bezier point b[i][j] at 4i+j (i the s index);
    // the interior ones are blended below.
    VEC3 H[16], L[16];
    const int boundary[16] = int[16](0, 2, 16, 15, 1, 0, 0, 17, 7, 0, 0, 11, 5, 6, 12, 10);
    [[unroll]] for (int k = 0; k < 16; ++k) {
        H[k] = G[boundary[k]];
        L[k] = GL[boundary[k]];
    }
    // The first face point's weight of each corner, the second's 1 minus it
    // (as OpenSubdiv blends them): at the corner itself, where the
    // denominator vanishes and 1 stands for its inverse, the weights are then
    // 0 and 1, as in Far::PatchTable::EvaluateBasis. As pairs: the second
    // face point plus the weight times the difference to the first.
    const REAL e0 = s + t, e1 = (1.0 - s) + t, e2 = (1.0 - s) + (1.0 - t), e3 = s + (1.0 - t);
    const REAL g0 = s * (e0 <= 0.0 ? 1.0 : 1.0 / e0);
    const REAL g1 = t * (e1 <= 0.0 ? 1.0 : 1.0 / e1);
    const REAL g2 = (1.0 - s) * (e2 <= 0.0 ? 1.0 : 1.0 / e2);
    const REAL g3 = (1.0 - t) * (e3 <= 0.0 ? 1.0 : 1.0 / e3);
    H[5] = G[4];  // b11
    L[5] = GL[4] + g0 * OSDG2_D1(G, GL, 4, 3);
    H[9] = G[9];  // b21
    L[9] = GL[9] + g1 * OSDG2_D1(G, GL, 9, 8);
    H[10] = G[14];  // b22
    L[10] = GL[14] + g2 * OSDG2_D1(G, GL, 14, 13);
    H[6] = G[19];  // b12
    L[6] = GL[19] + g3 * OSDG2_D1(G, GL, 19, 18);
    REAL bs[4], bs1[3], bs2[2], bt[4], bt1[3], bt2[2];
    bernstein3(s, bs, bs1, bs2);
    bernstein3(t, bt, bt1, bt2);
    Column3 column;
    OSDG2_COLUMN(column, H, L, 3, OSDG2_BEZIER3_INDEX, bt, bt1, bt2)
    Sample r;
    OSDG2_COMBINE(r, column, 3, bs, bs1, bs2, 3, 6, 9)
    r.position = H[0] + (L[0] + r.position);
    return r;
}

// The derivatives with respect to the ptex face's (u, v): the (s, t) ones
// times the patch's derivative scale (2^depth, as
// Far::PatchTable::EvaluateBasis for every kind). (The eval functions add
// the first control point to the position, in pair form.)
Sample finishSample(Sample r, PatchInfo info) {
    const REAL scale = REAL(info.range.w);
    r.du *= scale;
    r.dv *= scale;
    r.duu *= scale * scale;
    r.duv *= scale * scale;
    r.dvv *= scale * scale;
    return r;
}

// Patch p (of kind kKind) at its own (s, t) in [0,1]^2.
Sample evalPatchLocal(int p, PatchInfo info, REAL s, REAL t) {
    Sample r;
    if (kKind == 2)
        r = evalGregory(info.firstIndexTexel, s, t);
    else if (kKind == 1)
        r = evalBiseptic(info.firstIndexTexel, s, t);
    else
        r = evalRegular(info.firstIndexTexel, info.boundary, s, t);
    return finishSample(r, info);
}

// Patch p at ptex (u, v) of its face (exact: size is a power of two).
Sample evalPatchPtex(int p, float u, float v) {
    const PatchInfo info = patchInfoOf(p);
    const REAL size = REAL(info.range.z);
    return evalPatchLocal(p, info, (REAL(u) - REAL(info.range.x)) / size, (REAL(v) - REAL(info.range.y)) / size);
}

// The record of sample r (vk::PointRecord) as 7 vec4: the normal is du x dv
// normalized, the curvatures those of osd::curvatureOf (H, K with respect to
// that normal, k1 >= k2). The shape operator is taken in the orthonormal
// frame (du/|du|, normal x du/|du|), where it is symmetric, so that k1 - k2
// comes from a hypot instead of sqrt(H^2 - K), which loses half the float
// digits at umbilics.
struct Geometry {
    VEC3 normal;
    REAL mean, kMax, kMin, l, m, n;
};
Geometry geometryOf(Sample r) {
    Geometry g;
    g.normal = normalize(cross(r.du, r.dv));
    const REAL duLength = length(r.du);
    const VEC3 t1 = r.du / duLength, t2 = cross(g.normal, t1);
    const REAL a11 = duLength, a12 = dot(r.dv, t1), a22 = dot(r.dv, t2);
    g.l = dot(g.normal, r.duu);
    g.m = dot(g.normal, r.duv);
    g.n = dot(g.normal, r.dvv);
    // M = A^-T II A^-1 with A = [a11 a12; 0 a22] (du, dv in the frame).
    const REAL i11 = 1.0 / a11, i12 = -a12 / (a11 * a22), i22 = 1.0 / a22;
    const REAL m00 = i11 * i11 * g.l;
    const REAL m01 = i11 * (i12 * g.l + i22 * g.m);
    const REAL m11 = i12 * i12 * g.l + 2.0 * i12 * i22 * g.m + i22 * i22 * g.n;
    g.mean = 0.5 * (m00 + m11);
    const REAL halfGap = 0.5 * (m00 - m11);
    const REAL radius = sqrt(halfGap * halfGap + m01 * m01);
    g.kMax = g.mean + radius;
    g.kMin = g.mean - radius;
    return g;
}

// Vector stores: llvmpipe writes a vec4 per lane far faster than 4 scalars.
#define OSDG2_WRITE_RECORD(out, base, r)                                                            \
    {                                                                                               \
        const Geometry g = geometryOf(r);                                                           \
        const vec3 p = vec3(r.position), du = vec3(r.du), dv = vec3(r.dv);                          \
        const vec3 duu = vec3(r.duu), duv = vec3(r.duv), dvv = vec3(r.dvv), nn = vec3(g.normal);     \
        out[base] = vec4(p, du.x);                                                                  \
        out[base + 1] = vec4(du.yz, dv.xy);                                                         \
        out[base + 2] = vec4(dv.z, duu);                                                            \
        out[base + 3] = vec4(duv, dvv.x);                                                           \
        out[base + 4] = vec4(dvv.yz, nn.xy);                                                        \
        out[base + 5] = vec4(nn.z, float(g.mean), float(g.kMax * g.kMin), float(g.kMax));           \
        out[base + 6] = vec4(float(g.kMin), float(g.l), float(g.m), float(g.n));                    \
    }

float finiteOrZero(float x) { return isnan(x) || isinf(x) ? 0.0 : x; }

// vk::DrawVertex: (position, normal.x), (normal.yz, H, K), (kMax, kind, s, t);
// non-finite curvature (degenerate normals) is written as 0.
#define OSDG2_WRITE_DRAW_VERTEX(out, base, r, kind, s, t)                                            \
    {                                                                                               \
        const Geometry g = geometryOf(r);                                                           \
        const vec3 nn = vec3(g.normal);                                                             \
        const vec3 curvature = vec3(finiteOrZero(float(g.mean)), finiteOrZero(float(g.kMax * g.kMin)),   \
                                    finiteOrZero(float(g.kMax)));                                   \
        out[base] = vec4(vec3(r.position), nn.x);                                                   \
        out[base + 1] = vec4(nn.yz, curvature.xy);                                                  \
        out[base + 2] = vec4(curvature.z, float(kind), float(s), float(t));                         \
    }
