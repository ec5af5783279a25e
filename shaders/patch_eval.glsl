// Patch evaluation shared by eval_patches.comp and tessellate.comp, on the
// tables of far::PatchTable itself (the ones osd::CpuEvaluator uses):
// regular patches as OpenSubdiv's bicubic B-spline patches with its boundary
// rule, biseptic Bezier patches (64 points) and OpenSubdiv's Gregory basis
// patches (20 points); first and second derivatives, unit normal, curvature.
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
// Tables (flat):
//   patches[4p..4p+3]       kind (0 regular, 1 biseptic, 2 Gregory), first entry of the patch in
//                           controlPointIndices, boundary mask (Far::PatchParam::GetBoundary()), unused
//   patchRanges[4p..4p+3]   ptex u0, v0, size, derivative scale 2^depth (d/du = scale d/ds)
//   controlPointIndices     far::PatchTable::GetPatchControlPoints()
//   controlPoints           EvalStencils output, [2c] = (hi xyz, 0), [2c+1] = (lo xyz, 0) (x = hi + lo)

#ifdef OSDG2_DOUBLE
#define REAL double
#define VEC3 dvec3
#define VEC4 dvec4
#else
#define REAL float
#define VEC3 vec3
#define VEC4 vec4
#endif

layout(std430, binding = 0) readonly buffer Patches { int patches[]; };
layout(std430, binding = 1) readonly buffer PatchRanges { float patchRanges[]; };
layout(std430, binding = 2) readonly buffer ControlPointIndices { int controlPointIndices[]; };
// 4-vectors: llvmpipe loads one per lane about twice as fast as 3 scalars.
layout(std430, binding = 3) readonly buffer ControlPoints { VEC4 controlPoints[]; };

// One output record per sample (kRecordVectors vec4, 28 floats): position,
// du, dv, duu, duv, dvv, normal (3 each), H, K, k1, k2, and the second
// fundamental form L, M, N (normal . duu, duv, dvv). Must match vk::PointRecord.
const int kRecordVectors = 7;

struct Sample {
    VEC3 position, du, dv, duu, duv, dvv;
};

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

VEC3 pointHi(int c) { return controlPoints[2 * c].xyz; }
VEC3 pointLo(int c) { return controlPoints[2 * c + 1].xyz; }

// A patch's K control points as pairs H[k] + L[k], from controlPointIndices[first..].
#define OSDG2_LOAD(H, L, first, K)                          \
    VEC3 H[K], L[K];                                        \
    [[unroll]] for (int k = 0; k < K; ++k) {                \
        const int c = controlPointIndices[(first) + k];     \
        H[k] = pointHi(c);                                  \
        L[k] = pointLo(c);                                  \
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

// Tensor-product Bezier patch of bidegree (N, N) on pairs H, L, point
// i*(N+1)+j with i the s index; bs, bs1, bs2 the Bernstein values of degree
// N, N-1, N-2 at s, bt... at t. Position relative to point 0; derivatives
// in (s, t).
#define OSDG2_BEZIER(H, L, N, bs, bs1, bs2, bt, bt1, bt2, r)                                      \
    r = Sample(VEC3(0), VEC3(0), VEC3(0), VEC3(0), VEC3(0), VEC3(0));                              \
    [[unroll]] for (int i = 0; i <= N; ++i) {                                                     \
        VEC3 row = VEC3(0), rowT = VEC3(0), rowTT = VEC3(0);                                       \
        [[unroll]] for (int j = 0; j <= N; ++j) row += bt[j] * OSDG2_D1(H, L, 0, i * (N + 1) + j); \
        [[unroll]] for (int j = 0; j < N; ++j)                                                    \
            rowT += bt1[j] * OSDG2_D1(H, L, i * (N + 1) + j, i * (N + 1) + j + 1);                \
        [[unroll]] for (int j = 0; j < N - 1; ++j)                                                \
            rowTT += bt2[j] * OSDG2_D2(H, L, i * (N + 1) + j, i * (N + 1) + j + 1, i * (N + 1) + j + 2); \
        r.position += bs[i] * row;                                                                \
        r.dv += bs[i] * rowT;                                                                     \
        r.dvv += bs[i] * rowTT;                                                                   \
    }                                                                                             \
    [[unroll]] for (int i = 0; i < N; ++i) {                                                      \
        VEC3 rowS = VEC3(0), rowST = VEC3(0);                                                     \
        [[unroll]] for (int j = 0; j <= N; ++j)                                                   \
            rowS += bt[j] * OSDG2_D1(H, L, i * (N + 1) + j, (i + 1) * (N + 1) + j);               \
        [[unroll]] for (int j = 0; j < N; ++j)                                                    \
            rowST += bt1[j] * OSDG2_DX(H, L, i * (N + 1) + j, i * (N + 1) + j + 1, (i + 1) * (N + 1) + j, \
                                       (i + 1) * (N + 1) + j + 1);                                 \
        r.du += bs1[i] * rowS;                                                                    \
        r.duv += bs1[i] * rowST;                                                                  \
    }                                                                                             \
    [[unroll]] for (int i = 0; i < N - 1; ++i) {                                                  \
        VEC3 rowSS = VEC3(0);                                                                     \
        [[unroll]] for (int j = 0; j <= N; ++j)                                                   \
            rowSS += bt[j] * OSDG2_D2(H, L, i * (N + 1) + j, (i + 1) * (N + 1) + j, (i + 2) * (N + 1) + j); \
        r.duu += bs2[i] * rowSS;                                                                  \
    }                                                                                             \
    r.du *= REAL(N);                                                                              \
    r.dv *= REAL(N);                                                                              \
    r.duu *= REAL(N * (N - 1));                                                                   \
    r.duv *= REAL(N * N);                                                                         \
    r.dvv *= REAL(N * (N - 1));

Sample evalBiseptic(int first, REAL s, REAL t) {
    OSDG2_LOAD(H, L, first, 64)
    REAL bs[8], bs1[7], bs2[6], bt[8], bt1[7], bt2[6];
    bernstein7(s, bs, bs1, bs2);
    bernstein7(t, bt, bt1, bt2);
    Sample r;
    OSDG2_BEZIER(H, L, 7, bs, bs1, bs2, bt, bt1, bt2, r)
    return r;
}

// The uniform cubic B-spline basis at x as Far::PatchTable::EvaluateBasis
// has it (values), and in difference form: first derivative = sum of
// first[k] (P_k+1 - P_k) (the quadratic B-spline basis), second = sum of
// second[k] (P_k+2 - 2 P_k+1 + P_k) (the linear one). OpenSubdiv's boundary
// rule (the missing point beyond a boundary edge is the reflection
// 2 P1 - P2; low: index 0 is missing, high: index 3) folds into them: the
// value weights as Far folds them, the difference next to the missing point
// equals its neighbour, the second difference there vanishes.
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

// Regular patch: 16 B-spline control points 4i+j, j along s, i along t (Far's
// order), boundary mask bits 1: t = 0, 2: s = 1, 4: t = 1, 8: s = 0.
Sample evalRegular(int first, int boundary, REAL s, REAL t) {
    OSDG2_LOAD(H, L, first, 16)
    REAL ws[4], qs[3], ls[2], wt[4], qt[3], lt[2];
    bspline(s, (boundary & 8) != 0, (boundary & 2) != 0, ws, qs, ls);
    bspline(t, (boundary & 1) != 0, (boundary & 4) != 0, wt, qt, lt);
    Sample r = Sample(VEC3(0), VEC3(0), VEC3(0), VEC3(0), VEC3(0), VEC3(0));
    [[unroll]] for (int i = 0; i < 4; ++i) {
        VEC3 row = VEC3(0), rowS = VEC3(0), rowSS = VEC3(0);
        [[unroll]] for (int j = 0; j < 4; ++j) row += ws[j] * OSDG2_D1(H, L, 0, 4 * i + j);
        [[unroll]] for (int j = 0; j < 3; ++j) rowS += qs[j] * OSDG2_D1(H, L, 4 * i + j, 4 * i + j + 1);
        [[unroll]] for (int j = 0; j < 2; ++j) rowSS += ls[j] * OSDG2_D2(H, L, 4 * i + j, 4 * i + j + 1, 4 * i + j + 2);
        r.position += wt[i] * row;
        r.du += wt[i] * rowS;
        r.duu += wt[i] * rowSS;
    }
    [[unroll]] for (int i = 0; i < 3; ++i) {
        VEC3 rowT = VEC3(0), rowST = VEC3(0);
        [[unroll]] for (int j = 0; j < 4; ++j) rowT += ws[j] * OSDG2_D1(H, L, 4 * i + j, 4 * (i + 1) + j);
        [[unroll]] for (int j = 0; j < 3; ++j)
            rowST += qs[j] * OSDG2_DX(H, L, 4 * i + j, 4 * i + j + 1, 4 * (i + 1) + j, 4 * (i + 1) + j + 1);
        r.dv += qt[i] * rowT;
        r.duv += qt[i] * rowST;
    }
    [[unroll]] for (int i = 0; i < 2; ++i) {
        VEC3 rowTT = VEC3(0);
        [[unroll]] for (int j = 0; j < 4; ++j)
            rowTT += ws[j] * OSDG2_D2(H, L, 4 * i + j, 4 * (i + 1) + j, 4 * (i + 2) + j);
        r.dvv += lt[i] * rowTT;
    }
    return r;
}

// OpenSubdiv's Gregory basis patch (docs/export-format.md): the bicubic
// Bezier patch whose interior points are the rational blends of the face
// points at (s, t). Derivatives as Far::PatchTable::EvaluateBasis computes
// them: the blends held fixed, only the Bernstein factors differentiated.
Sample evalGregory(int first, REAL s, REAL t) {
    OSDG2_LOAD(G, GL, first, 20)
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
    Sample r;
    OSDG2_BEZIER(H, L, 3, bs, bs1, bs2, bt, bt1, bt2, r)
    return r;
}

// Patch p at its own (s, t) in [0,1]^2; position in space, derivatives with
// respect to the ptex face's (u, v): the (s, t) ones times the patch's
// derivative scale (2^depth, as Far::PatchTable::EvaluateBasis for every kind).
Sample evalPatchLocal(int p, REAL s, REAL t) {
    const int kind = patches[4 * p], first = patches[4 * p + 1], boundary = patches[4 * p + 2];
    Sample r;
    if (kind == 2)
        r = evalGregory(first, s, t);
    else if (kind == 1)
        r = evalBiseptic(first, s, t);
    else
        r = evalRegular(first, boundary, s, t);
    // Position: relative to the first control point, added in pair form.
    const int origin = controlPointIndices[first];
    r.position = pointHi(origin) + (pointLo(origin) + r.position);
    const REAL scale = REAL(patchRanges[4 * p + 3]);
    r.du *= scale;
    r.dv *= scale;
    r.duu *= scale * scale;
    r.duv *= scale * scale;
    r.dvv *= scale * scale;
    return r;
}

// Patch p at ptex (u, v) of its face (exact: size is a power of two).
Sample evalPatchPtex(int p, float u, float v) {
    const REAL size = REAL(patchRanges[4 * p + 2]);
    return evalPatchLocal(p, (REAL(u) - REAL(patchRanges[4 * p])) / size, (REAL(v) - REAL(patchRanges[4 * p + 1])) / size);
}

// Writes the record of sample r at out[base..]: the normal is du x dv
// normalized, the curvatures those of osd::curvatureOf (H, K with respect to
// that normal, k1 >= k2). The shape operator is taken in the orthonormal frame
// (du/|du|, normal x du/|du|), where it is symmetric, so that k1 - k2 comes
// from a hypot instead of sqrt(H^2 - K), which loses half the float digits at
// umbilics.
#define OSDG2_WRITE_RECORD(out, base, r)                                                      \
    {                                                                                         \
        const VEC3 normal = normalize(cross(r.du, r.dv));                                     \
        const REAL duLength = length(r.du);                                                   \
        const VEC3 t1 = r.du / duLength, t2 = cross(normal, t1);                              \
        const REAL a11 = duLength, a12 = dot(r.dv, t1), a22 = dot(r.dv, t2);                  \
        const REAL l = dot(normal, r.duu), m = dot(normal, r.duv), n = dot(normal, r.dvv);    \
        /* M = A^-T II A^-1 with A = [a11 a12; 0 a22] (du, dv in the frame). */               \
        const REAL i11 = 1.0 / a11, i12 = -a12 / (a11 * a22), i22 = 1.0 / a22;                \
        const REAL m00 = i11 * i11 * l;                                                       \
        const REAL m01 = i11 * (i12 * l + i22 * m);                                           \
        const REAL m11 = i12 * i12 * l + 2.0 * i12 * i22 * m + i22 * i22 * n;                 \
        const REAL mean = 0.5 * (m00 + m11);                                                  \
        const REAL halfGap = 0.5 * (m00 - m11);                                               \
        const REAL radius = sqrt(halfGap * halfGap + m01 * m01);                              \
        const REAL kMax = mean + radius, kMin = mean - radius;                                \
        const vec3 p = vec3(r.position), du = vec3(r.du), dv = vec3(r.dv);                    \
        const vec3 duu = vec3(r.duu), duv = vec3(r.duv), dvv = vec3(r.dvv), nn = vec3(normal); \
        /* 7 vec4 stores: llvmpipe writes a vector per lane far faster than 4 scalars */      \
        out[base] = vec4(p, du.x);                                                            \
        out[base + 1] = vec4(du.yz, dv.xy);                                                   \
        out[base + 2] = vec4(dv.z, duu);                                                      \
        out[base + 3] = vec4(duv, dvv.x);                                                     \
        out[base + 4] = vec4(dvv.yz, nn.xy);                                                  \
        out[base + 5] = vec4(nn.z, float(mean), float(kMax * kMin), float(kMax));             \
        out[base + 6] = vec4(float(kMin), float(l), float(m), float(n));                      \
    }
