// Patch evaluation shared by eval_patches.comp and tessellate.comp, on the
// tables of far::PatchTable itself (the ones osd::CpuEvaluator uses):
// regular patches as OpenSubdiv's bicubic B-spline patches with its boundary
// rule, biseptic Bezier patches (64 points) and OpenSubdiv's Gregory basis
// patches (20 points); first and second derivatives, unit normal, curvature.
//
// Bernstein values use a power table and binomial coefficients, never an
// in-place de Casteljau loop: lavapipe silently miscompiled two such loops
// (../shared/TOOLCHAIN.md). Every path is tested against the CPU evaluator
// (tests/vulkan_test.cpp).
//
// Precision: compiled twice, with OSDG2_DOUBLE (control points and all
// arithmetic in double; needs shaderFloat64) and without (float). Either
// way the control points are (hi, lo) pairs (stencils.comp) and a patch is
// evaluated relative to its first control point, the differences taken
// before rounding, so that the rounding of the sums is at the scale of the
// patch, not of the model. The output records are float either way.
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

// Values, first and second derivatives of B_0^N .. B_N^N at x, for a
// constant N: B_i^m(x) = C(m,i) x^i (1-x)^(m-i) from the power tables, the
// derivatives from the degree N-1 and N-2 values. Every loop has constant
// bounds and is unrolled, so that no local array is indexed dynamically:
// llvmpipe turns dynamic indexing into per-lane code that takes minutes to
// compile.
#define OSDG2_BERNSTEIN(NAME, N)                                                                    \
    void NAME(REAL x, out REAL value[N + 1], out REAL first[N + 1], out REAL second[N + 1]) {        \
        REAL xPower[N + 1], yPower[N + 1];                                                          \
        xPower[0] = 1.0;                                                                            \
        yPower[0] = 1.0;                                                                            \
        [[unroll]] for (int k = 1; k <= N; ++k) {                                                   \
            xPower[k] = xPower[k - 1] * x;                                                          \
            yPower[k] = yPower[k - 1] * (1.0 - x);                                                  \
        }                                                                                           \
        REAL lower1[N + 2], lower2[N + 3]; /* B^{N-1}_{i-1} at [i], B^{N-2}_{i-2} at [i] */        \
        lower1[0] = 0.0;                                                                            \
        lower1[N + 1] = 0.0;                                                                        \
        [[unroll]] for (int i = 1; i <= N; ++i)                                                     \
            lower1[i] = REAL(kBinomial[8 * (N - 1) + i - 1]) * xPower[i - 1] * yPower[N - i];       \
        lower2[0] = 0.0;                                                                            \
        lower2[1] = 0.0;                                                                            \
        lower2[N + 1] = 0.0;                                                                        \
        lower2[N + 2] = 0.0;                                                                        \
        [[unroll]] for (int i = 2; i <= N; ++i)                                                     \
            lower2[i] = REAL(kBinomial[8 * (N - 2) + i - 2]) * xPower[i - 2] * yPower[N - i];       \
        [[unroll]] for (int i = 0; i <= N; ++i) {                                                   \
            value[i] = REAL(kBinomial[8 * N + i]) * xPower[i] * yPower[N - i];                      \
            first[i] = REAL(N) * (lower1[i] - lower1[i + 1]);                                       \
            second[i] = REAL(N * (N - 1)) * (lower2[i] - 2.0 * lower2[i + 1] + lower2[i + 2]);      \
        }                                                                                           \
    }
OSDG2_BERNSTEIN(bernstein3, 3)
OSDG2_BERNSTEIN(bernstein7, 7)

// Control point c relative to control point `origin` (both indices into
// controlPoints, hi + lo pairs): the difference of the pairs, rounded once,
// so that it keeps the precision of the difference, not of the coordinates.
VEC3 pointHi(int c) { return controlPoints[2 * c].xyz; }
VEC3 pointLo(int c) { return controlPoints[2 * c + 1].xyz; }
VEC3 relativePoint(int c, int origin) { return (pointHi(c) - pointHi(origin)) + (pointLo(c) - pointLo(origin)); }
VEC3 originPosition(int origin, VEC3 relative) { return pointHi(origin) + (pointLo(origin) + relative); }
// The patch's control point `entry` (an index into controlPointIndices).
VEC3 controlPoint(int entry, int origin) { return relativePoint(controlPointIndices[entry], origin); }

// Tensor-product Bezier patch of bidegree (N, N), points row-major
// i*(N+1)+j (i the s index); derivatives in (s, t).
#define OSDG2_BEZIER(NAME, BERNSTEIN, N)                                      \
    Sample NAME(int first, int origin, REAL s, REAL t) {                      \
        REAL bs[N + 1], ds[N + 1], dds[N + 1], bt[N + 1], dt[N + 1], ddt[N + 1]; \
        BERNSTEIN(s, bs, ds, dds);                                            \
        BERNSTEIN(t, bt, dt, ddt);                                            \
        Sample r = Sample(VEC3(0), VEC3(0), VEC3(0), VEC3(0), VEC3(0), VEC3(0)); \
        [[unroll]] for (int i = 0; i <= N; ++i) {                             \
            /* the row's sums against bt, dt, ddt, then the s factors */     \
            VEC3 row = VEC3(0), rowT = VEC3(0), rowTT = VEC3(0);              \
            [[unroll]] for (int j = 0; j <= N; ++j) {                         \
                const VEC3 c = controlPoint(first + i * (N + 1) + j, origin); \
                row += bt[j] * c;                                             \
                rowT += dt[j] * c;                                            \
                rowTT += ddt[j] * c;                                          \
            }                                                                 \
            r.position += bs[i] * row;                                        \
            r.du += ds[i] * row;                                              \
            r.dv += bs[i] * rowT;                                             \
            r.duu += dds[i] * row;                                            \
            r.duv += ds[i] * rowT;                                            \
            r.dvv += bs[i] * rowTT;                                           \
        }                                                                     \
        return r;                                                             \
    }
OSDG2_BEZIER(evalBiseptic, bernstein7, 7)

// The uniform cubic B-spline basis at x (values, first and second
// derivatives), as Far::PatchTable::EvaluateBasis computes it.
void bspline(REAL x, out REAL value[4], out REAL first[4], out REAL second[4]) {
    const REAL x2 = x * x, x3 = x2 * x;
    value[0] = (1.0 - 3.0 * (x - x2) - x3) / 6.0;
    value[1] = (4.0 - 6.0 * x2 + 3.0 * x3) / 6.0;
    value[2] = (1.0 + 3.0 * (x + x2 - x3)) / 6.0;
    value[3] = x3 / 6.0;
    first[0] = -0.5 * x2 + x - 0.5;
    first[1] = 1.5 * x2 - 2.0 * x;
    first[2] = -1.5 * x2 + x + 0.5;
    first[3] = 0.5 * x2;
    second[0] = 1.0 - x;
    second[1] = 3.0 * x - 2.0;
    second[2] = 1.0 - 3.0 * x;
    second[3] = x;
}

// OpenSubdiv's boundary rule for regular patches: beyond a boundary edge the
// missing row of points is the reflection 2 P1 - P2, folded into the weights
// of one direction (low: the row at index 0 is missing, high: index 3).
void foldBoundary(bool low, bool high, inout REAL w[4]) {
    if (low) {
        w[2] -= w[0];
        w[1] += 2.0 * w[0];
        w[0] = 0.0;
    }
    if (high) {
        w[1] -= w[3];
        w[2] += 2.0 * w[3];
        w[3] = 0.0;
    }
}

// Regular patch: 16 B-spline control points 4i+j, j along s, i along t (Far's
// order), boundary mask bits 1: t = 0, 2: s = 1, 4: t = 1, 8: s = 0.
Sample evalRegular(int first, int origin, int boundary, REAL s, REAL t) {
    REAL ws[4], ds[4], dds[4], wt[4], dt[4], ddt[4];
    bspline(s, ws, ds, dds);
    bspline(t, wt, dt, ddt);
    if (boundary != 0) {
        const bool s0 = (boundary & 8) != 0, s1 = (boundary & 2) != 0;
        const bool t0 = (boundary & 1) != 0, t1 = (boundary & 4) != 0;
        foldBoundary(s0, s1, ws);
        foldBoundary(s0, s1, ds);
        foldBoundary(s0, s1, dds);
        foldBoundary(t0, t1, wt);
        foldBoundary(t0, t1, dt);
        foldBoundary(t0, t1, ddt);
    }
    Sample r = Sample(VEC3(0), VEC3(0), VEC3(0), VEC3(0), VEC3(0), VEC3(0));
    [[unroll]] for (int i = 0; i < 4; ++i) {
        VEC3 row = VEC3(0), rowS = VEC3(0), rowSS = VEC3(0);
        [[unroll]] for (int j = 0; j < 4; ++j) {
            const VEC3 c = controlPoint(first + 4 * i + j, origin);
            row += ws[j] * c;
            rowS += ds[j] * c;
            rowSS += dds[j] * c;
        }
        r.position += wt[i] * row;
        r.du += wt[i] * rowS;
        r.dv += dt[i] * row;
        r.duu += wt[i] * rowSS;
        r.duv += dt[i] * rowS;
        r.dvv += ddt[i] * row;
    }
    return r;
}

// OpenSubdiv's Gregory basis patch (docs/export-format.md): the bicubic
// Bezier patch whose interior points are the rational blends of the face
// points at (s, t). Derivatives as Far::PatchTable::EvaluateBasis computes
// them: the blends held fixed, only the Bernstein factors differentiated.
Sample evalGregory(int first, int origin, REAL s, REAL t) {
    // Gregory point of each Bezier point b[i][j] at 4i+j (boundary), and the
    // two face points of each interior one.
    const int boundary[16] = int[16](0, 2, 16, 15, 1, -1, -1, 17, 7, -1, -1, 11, 5, 6, 12, 10);
    VEC3 b[16];
    [[unroll]] for (int k = 0; k < 16; ++k) b[k] = boundary[k] >= 0 ? controlPoint(first + boundary[k], origin) : VEC3(0);
    // The first face point's weight of each corner, the second's 1 minus it
    // (as OpenSubdiv blends them): at the corner itself, where the
    // denominator vanishes and 1 stands for its inverse, the weights are then
    // 0 and 1, as in Far::PatchTable::EvaluateBasis.
    const REAL e0 = s + t, e1 = (1.0 - s) + t, e2 = (1.0 - s) + (1.0 - t), e3 = s + (1.0 - t);
    const REAL g0 = s * (e0 <= 0.0 ? 1.0 : 1.0 / e0);
    const REAL g1 = t * (e1 <= 0.0 ? 1.0 : 1.0 / e1);
    const REAL g2 = (1.0 - s) * (e2 <= 0.0 ? 1.0 : 1.0 / e2);
    const REAL g3 = (1.0 - t) * (e3 <= 0.0 ? 1.0 : 1.0 / e3);
    b[5] = g0 * controlPoint(first + 3, origin) + (1.0 - g0) * controlPoint(first + 4, origin);     // b11
    b[9] = g1 * controlPoint(first + 8, origin) + (1.0 - g1) * controlPoint(first + 9, origin);     // b21
    b[10] = g2 * controlPoint(first + 13, origin) + (1.0 - g2) * controlPoint(first + 14, origin);  // b22
    b[6] = g3 * controlPoint(first + 18, origin) + (1.0 - g3) * controlPoint(first + 19, origin);   // b12
    REAL bs[4], ds[4], dds[4], bt[4], dt[4], ddt[4];
    bernstein3(s, bs, ds, dds);
    bernstein3(t, bt, dt, ddt);
    Sample r = Sample(VEC3(0), VEC3(0), VEC3(0), VEC3(0), VEC3(0), VEC3(0));
    [[unroll]] for (int i = 0; i < 4; ++i) {
        VEC3 row = VEC3(0), rowT = VEC3(0), rowTT = VEC3(0);
        [[unroll]] for (int j = 0; j < 4; ++j) {
            row += bt[j] * b[4 * i + j];
            rowT += dt[j] * b[4 * i + j];
            rowTT += ddt[j] * b[4 * i + j];
        }
        r.position += bs[i] * row;
        r.du += ds[i] * row;
        r.dv += bs[i] * rowT;
        r.duu += dds[i] * row;
        r.duv += ds[i] * rowT;
        r.dvv += bs[i] * rowTT;
    }
    return r;
}

// Patch p at its own (s, t) in [0,1]^2; position in space, derivatives with
// respect to the ptex face's (u, v): the (s, t) ones times the patch's
// derivative scale (2^depth, as Far::PatchTable::EvaluateBasis for every kind).
Sample evalPatchLocal(int p, REAL s, REAL t) {
    const int kind = patches[4 * p], first = patches[4 * p + 1], boundary = patches[4 * p + 2];
    const int origin = controlPointIndices[first];
    Sample r;
    if (kind == 2)
        r = evalGregory(first, origin, s, t);
    else if (kind == 1)
        r = evalBiseptic(first, origin, s, t);
    else
        r = evalRegular(first, origin, boundary, s, t);
    const REAL scale = REAL(patchRanges[4 * p + 3]);
    r.position = originPosition(origin, r.position);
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
