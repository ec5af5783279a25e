// osdg2 export (docs/export-format.md, "Shaders"): EvaluatePatch(patch, u, v)
// for the three patch kinds of the export, HLSL (Shader Model 5.1/6; the
// twin of osdg2_patch.glsl). Its three buffers take registers
// OSDG2_PATCHES_REGISTER, OSDG2_PATCH_POINTS_REGISTER and
// OSDG2_CONTROL_POINTS_REGISTER (defaults t0, t1, t2):
//   uint4 osdg2Patches[NP]           (kind | level << 2 | boundary << 8 | transition << 12,
//                                     ptex face, uIndex | vIndex << 16, first patch point)
//   uint  osdg2PatchPoints[NI]       control point index of every patch point
//   float osdg2ControlPoints[3 NC]   xyz of every control point (the stencil shader's output)
//
// The same arithmetic as osdg2_export::Table::evaluate<float> in
// tools/export_reader/osdg2_export_reader.h, in the same order. Bernstein
// values come from power tables and binomials and every loop over a local
// array has constant bounds (unrolled): lavapipe has miscompiled in-place
// de Casteljau loops, and compiles dynamically indexed local arrays slowly.

#ifndef OSDG2_PATCHES_REGISTER
#define OSDG2_PATCHES_REGISTER t0
#endif
#ifndef OSDG2_PATCH_POINTS_REGISTER
#define OSDG2_PATCH_POINTS_REGISTER t1
#endif
#ifndef OSDG2_CONTROL_POINTS_REGISTER
#define OSDG2_CONTROL_POINTS_REGISTER t2
#endif

StructuredBuffer<uint4> osdg2Patches : register(OSDG2_PATCHES_REGISTER);
StructuredBuffer<uint> osdg2PatchPoints : register(OSDG2_PATCH_POINTS_REGISTER);
StructuredBuffer<float> osdg2ControlPoints : register(OSDG2_CONTROL_POINTS_REGISTER);

// Position, derivatives with respect to the ptex face's (u, v), unit normal
// du x dv / |du x dv|, mean and Gaussian curvature with respect to it.
struct Osdg2Sample {
    float3 position, du, dv, normal, duu, duv, dvv;
    float mean, gaussian;
};

// Position relative to the patch's first point, derivatives in (s, t).
struct Osdg2Local {
    float3 position, du, dv, duu, duv, dvv;
};

uint osdg2Kind(uint patchIndex) { return osdg2Patches[patchIndex].x & 3u; }
uint osdg2Level(uint patchIndex) { return (osdg2Patches[patchIndex].x >> 2) & 15u; }
uint osdg2Boundary(uint patchIndex) { return (osdg2Patches[patchIndex].x >> 8) & 15u; }
uint osdg2Transition(uint patchIndex) { return (osdg2Patches[patchIndex].x >> 12) & 15u; }

float3 osdg2Point(uint first, int k) {
    const uint c = 3u * osdg2PatchPoints[first + uint(k)];
    return float3(osdg2ControlPoints[c], osdg2ControlPoints[c + 1u], osdg2ControlPoints[c + 2u]);
}

// C(n, i) for n, i < 8, row n at 8n.
static const float OSDG2_BINOMIAL[64] = {
    1, 0, 0, 0, 0, 0, 0, 0,  1, 1, 0, 0, 0, 0, 0, 0,  1, 2, 1, 0, 0, 0, 0, 0,  1, 3, 3, 1, 0, 0, 0, 0,
    1, 4, 6, 4, 1, 0, 0, 0,  1, 5, 10, 10, 5, 1, 0, 0,  1, 6, 15, 20, 15, 6, 1, 0,  1, 7, 21, 35, 35, 21, 7, 1};

// Bernstein polynomials of degree N, N-1, N-2 at x: C(m,i) x^i (1-x)^(m-i).
#define OSDG2_BERNSTEIN(NAME, N)                                                                \
    void NAME(float x, out float value[N + 1], out float lower1[N], out float lower2[N - 1]) {  \
        float xPower[N + 1], yPower[N + 1];                                                     \
        xPower[0] = 1.0;                                                                        \
        yPower[0] = 1.0;                                                                        \
        [unroll] for (int k = 1; k <= N; ++k) {                                               \
            xPower[k] = xPower[k - 1] * x;                                                      \
            yPower[k] = yPower[k - 1] * (1.0 - x);                                              \
        }                                                                                       \
        [unroll] for (int i = 0; i <= N; ++i)                                                 \
            value[i] = OSDG2_BINOMIAL[8 * N + i] * xPower[i] * yPower[N - i];                   \
        [unroll] for (int i = 0; i < N; ++i)                                                  \
            lower1[i] = OSDG2_BINOMIAL[8 * (N - 1) + i] * xPower[i] * yPower[N - 1 - i];        \
        [unroll] for (int i = 0; i < N - 1; ++i)                                              \
            lower2[i] = OSDG2_BINOMIAL[8 * (N - 2) + i] * xPower[i] * yPower[N - 2 - i];        \
    }
OSDG2_BERNSTEIN(osdg2Bernstein3, 3)
OSDG2_BERNSTEIN(osdg2Bernstein7, 7)

// Differences: P_b - P_a, (P_c - P_b) - (P_b - P_a), (P_d - P_c) - (P_b - P_a).
#define OSDG2_D1(P, a, b) (P[b] - P[a])
#define OSDG2_D2(P, a, b, c) ((P[c] - P[b]) - (P[b] - P[a]))
#define OSDG2_DX(P, a, b, c, d) ((P[d] - P[c]) - (P[b] - P[a]))

// Tensor-product Bezier patch of bidegree (N, N) on points P (i*(N+1)+j, i
// along s) in difference form; bs, bs1, bs2: Bernstein values of degree N,
// N-1, N-2 at s, bt... at t.
#define OSDG2_BEZIER(P, N, bs, bs1, bs2, bt, bt1, bt2, r)                                            \
    r = (Osdg2Local)0;                            \
    [unroll] for (int i = 0; i <= N; ++i) {                                                        \
        float3 row = float3(0, 0, 0), rowT = float3(0, 0, 0), rowTT = float3(0, 0, 0);                                         \
        [unroll] for (int j = 0; j <= N; ++j) row += bt[j] * OSDG2_D1(P, 0, i * (N + 1) + j);      \
        [unroll] for (int j = 0; j < N; ++j)                                                       \
            rowT += bt1[j] * OSDG2_D1(P, i * (N + 1) + j, i * (N + 1) + j + 1);                      \
        [unroll] for (int j = 0; j < N - 1; ++j)                                                   \
            rowTT += bt2[j] * OSDG2_D2(P, i * (N + 1) + j, i * (N + 1) + j + 1, i * (N + 1) + j + 2); \
        r.position += bs[i] * row;                                                                   \
        r.dv += bs[i] * rowT;                                                                        \
        r.dvv += bs[i] * rowTT;                                                                      \
    }                                                                                                \
    [unroll] for (int i = 0; i < N; ++i) {                                                         \
        float3 rowS = float3(0, 0, 0), rowST = float3(0, 0, 0);                                                        \
        [unroll] for (int j = 0; j <= N; ++j)                                                      \
            rowS += bt[j] * OSDG2_D1(P, i * (N + 1) + j, (i + 1) * (N + 1) + j);                     \
        [unroll] for (int j = 0; j < N; ++j)                                                       \
            rowST += bt1[j] * OSDG2_DX(P, i * (N + 1) + j, i * (N + 1) + j + 1, (i + 1) * (N + 1) + j, \
                                       (i + 1) * (N + 1) + j + 1);                                   \
        r.du += bs1[i] * rowS;                                                                       \
        r.duv += bs1[i] * rowST;                                                                     \
    }                                                                                                \
    [unroll] for (int i = 0; i < N - 1; ++i) {                                                     \
        float3 rowSS = float3(0, 0, 0);                                                                        \
        [unroll] for (int j = 0; j <= N; ++j)                                                      \
            rowSS += bt[j] * OSDG2_D2(P, i * (N + 1) + j, (i + 1) * (N + 1) + j, (i + 2) * (N + 1) + j); \
        r.duu += bs2[i] * rowSS;                                                                     \
    }                                                                                                \
    r.du = float(N) * r.du;                                                                          \
    r.dv = float(N) * r.dv;                                                                          \
    r.duu = float(N * (N - 1)) * r.duu;                                                              \
    r.duv = float(N * N) * r.duv;                                                                    \
    r.dvv = float(N * (N - 1)) * r.dvv;

// Biseptic Bezier patch: 64 points 8i+j, i along s.
Osdg2Local osdg2Biseptic(uint first, float s, float t) {
    float3 P[64];
    [unroll] for (int k = 0; k < 64; ++k) P[k] = osdg2Point(first, k);
    float bs[8], bs1[7], bs2[6], bt[8], bt1[7], bt2[6];
    osdg2Bernstein7(s, bs, bs1, bs2);
    osdg2Bernstein7(t, bt, bt1, bt2);
    Osdg2Local r;
    OSDG2_BEZIER(P, 7, bs, bs1, bs2, bt, bt1, bt2, r)
    return r;
}

// The uniform cubic B-spline basis (values) and in difference form (first:
// weights of P_k+1 - P_k, second: of P_k+2 - 2 P_k+1 + P_k), OpenSubdiv's
// boundary rule folded in (low: point 0 missing, replaced by 2 P1 - P2;
// high: point 3).
void osdg2BSpline(float x, bool low, bool high, out float value[4], out float first[3], out float second[2]) {
    const float x2 = x * x, x3 = x2 * x;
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

// Regular patch: 16 B-spline points 4i+j, j along s, i along t; boundary
// bits 1: t = 0, 2: s = 1, 4: t = 1, 8: s = 0.
Osdg2Local osdg2Regular(uint first, uint boundary, float s, float t) {
    float3 P[16];
    [unroll] for (int k = 0; k < 16; ++k) P[k] = osdg2Point(first, k);
    float ws[4], qs[3], ls[2], wt[4], qt[3], lt[2];
    osdg2BSpline(s, (boundary & 8u) != 0u, (boundary & 2u) != 0u, ws, qs, ls);
    osdg2BSpline(t, (boundary & 1u) != 0u, (boundary & 4u) != 0u, wt, qt, lt);
    Osdg2Local r = (Osdg2Local)0;
    [unroll] for (int i = 0; i < 4; ++i) {
        float3 row = float3(0, 0, 0), rowS = float3(0, 0, 0), rowSS = float3(0, 0, 0);
        [unroll] for (int j = 0; j < 4; ++j) row += ws[j] * OSDG2_D1(P, 0, 4 * i + j);
        [unroll] for (int j = 0; j < 3; ++j) rowS += qs[j] * OSDG2_D1(P, 4 * i + j, 4 * i + j + 1);
        [unroll] for (int j = 0; j < 2; ++j) rowSS += ls[j] * OSDG2_D2(P, 4 * i + j, 4 * i + j + 1, 4 * i + j + 2);
        r.position += wt[i] * row;
        r.du += wt[i] * rowS;
        r.duu += wt[i] * rowSS;
    }
    [unroll] for (int i = 0; i < 3; ++i) {
        float3 rowT = float3(0, 0, 0), rowST = float3(0, 0, 0);
        [unroll] for (int j = 0; j < 4; ++j) rowT += ws[j] * OSDG2_D1(P, 4 * i + j, 4 * (i + 1) + j);
        [unroll] for (int j = 0; j < 3; ++j)
            rowST += qs[j] * OSDG2_DX(P, 4 * i + j, 4 * i + j + 1, 4 * (i + 1) + j, 4 * (i + 1) + j + 1);
        r.dv += qt[i] * rowT;
        r.duv += qt[i] * rowST;
    }
    [unroll] for (int i = 0; i < 2; ++i) {
        float3 rowTT = float3(0, 0, 0);
        [unroll] for (int j = 0; j < 4; ++j) rowTT += ws[j] * OSDG2_D2(P, 4 * i + j, 4 * (i + 1) + j, 4 * (i + 2) + j);
        r.dvv += lt[i] * rowTT;
    }
    return r;
}

// The blend weight g = a / (a + b) of a Gregory face point pair and its
// derivatives, a and b affine in (s, t) (a = a0 + as s + at t, ...);
// g and its derivatives are 0 where a + b vanishes (the patch corner).
void osdg2Blend(float a0, float as, float at, float b0, float bs, float bt, float s, float t, out float g,
                out float gs, out float gt, out float gss, out float gst, out float gtt) {
    const float a = a0 + as * s + at * t, b = b0 + bs * s + bt * t;
    const float e = a + b;
    const float r = e > 0.0 ? 1.0 / e : 0.0;
    const float r2 = r * r, r3 = r2 * r;
    const float n = as * b - a * bs, m = at * b - a * bt, nt = as * bt - at * bs;
    const float es = as + bs, et = at + bt;
    g = a * r;
    gs = n * r2;
    gt = m * r2;
    gss = -2.0 * n * es * r3;
    gst = nt * r2 - 2.0 * n * et * r3;
    gtt = -2.0 * m * et * r3;
}

// The blend terms of one interior point (Bernstein indices i, j; d = F+ - F-).
#define OSDG2_BLEND_TERMS(i, j, g, gs, gt, gss, gst, gtt, d)           \
    {                                                                  \
        const float w = bs[i] * bt[j], ws = dbs[i] * bt[j], wt = bs[i] * dbt[j]; \
        r.du += (w * gs) * d;                                          \
        r.dv += (w * gt) * d;                                          \
        r.duu += (2.0 * ws * gs + w * gss) * d;                        \
        r.duv += (ws * gt + wt * gs + w * gst) * d;                    \
        r.dvv += (2.0 * wt * gt + w * gtt) * d;                        \
    }

// OpenSubdiv's Gregory basis patch (20 points, five per corner P, E+, E-,
// F+, F-) with its true derivatives: the bicubic Bezier patch of the blended
// points plus the derivatives of the blends.
Osdg2Local osdg2Gregory(uint first, float s, float t) {
    float3 G[20];
    [unroll] for (int k = 0; k < 20; ++k) G[k] = osdg2Point(first, k);
    float3 b[16];
    b[0] = G[0]; b[1] = G[2]; b[2] = G[16]; b[3] = G[15];
    b[4] = G[1]; b[7] = G[17];
    b[8] = G[7]; b[11] = G[11];
    b[12] = G[5]; b[13] = G[6]; b[14] = G[12]; b[15] = G[10];
    float g0, g0s, g0t, g0ss, g0st, g0tt, g1, g1s, g1t, g1ss, g1st, g1tt;
    float g2, g2s, g2t, g2ss, g2st, g2tt, g3, g3s, g3t, g3ss, g3st, g3tt;
    osdg2Blend(0.0, 1.0, 0.0, 0.0, 0.0, 1.0, s, t, g0, g0s, g0t, g0ss, g0st, g0tt);    // b11: (s F0+ + t F0-) / (s + t)
    osdg2Blend(0.0, 0.0, 1.0, 1.0, -1.0, 0.0, s, t, g1, g1s, g1t, g1ss, g1st, g1tt);   // b21: (t F1+ + (1-s) F1-)
    osdg2Blend(1.0, -1.0, 0.0, 1.0, 0.0, -1.0, s, t, g2, g2s, g2t, g2ss, g2st, g2tt);  // b22: ((1-s) F2+ + (1-t) F2-)
    osdg2Blend(1.0, 0.0, -1.0, 0.0, 1.0, 0.0, s, t, g3, g3s, g3t, g3ss, g3st, g3tt);   // b12: ((1-t) F3+ + s F3-)
    const float3 d0 = OSDG2_D1(G, 4, 3), d1 = OSDG2_D1(G, 9, 8), d2 = OSDG2_D1(G, 14, 13), d3 = OSDG2_D1(G, 19, 18);
    b[5] = G[4] + g0 * d0;
    b[9] = G[9] + g1 * d1;
    b[10] = G[14] + g2 * d2;
    b[6] = G[19] + g3 * d3;
    float bs[4], bs1[3], bs2[2], bt[4], bt1[3], bt2[2];
    osdg2Bernstein3(s, bs, bs1, bs2);
    osdg2Bernstein3(t, bt, bt1, bt2);
    Osdg2Local r;
    OSDG2_BEZIER(b, 3, bs, bs1, bs2, bt, bt1, bt2, r)
    const float dbs[4] = {0.0, 3.0 * (bs1[0] - bs1[1]), 3.0 * (bs1[1] - bs1[2]), 0.0};
    const float dbt[4] = {0.0, 3.0 * (bt1[0] - bt1[1]), 3.0 * (bt1[1] - bt1[2]), 0.0};
    OSDG2_BLEND_TERMS(1, 1, g0, g0s, g0t, g0ss, g0st, g0tt, d0)
    OSDG2_BLEND_TERMS(2, 1, g1, g1s, g1t, g1ss, g1st, g1tt, d1)
    OSDG2_BLEND_TERMS(2, 2, g2, g2s, g2t, g2ss, g2st, g2tt, d2)
    OSDG2_BLEND_TERMS(1, 2, g3, g3s, g3t, g3ss, g3st, g3tt, d3)
    return r;
}

// Patch `patch` at its own (s, t) in [0,1]^2; derivatives with respect to
// the ptex face's (u, v) (the (s, t) ones times 2^level).
Osdg2Sample EvaluatePatchLocal(uint patchIndex, float s, float t) {
    const uint kind = osdg2Kind(patchIndex), first = osdg2Patches[patchIndex].w;
    Osdg2Local r;
    if (kind == 2u)
        r = osdg2Gregory(first, s, t);
    else if (kind == 1u)
        r = osdg2Biseptic(first, s, t);
    else
        r = osdg2Regular(first, osdg2Boundary(patchIndex), s, t);
    const float scale = float(1u << osdg2Level(patchIndex));
    Osdg2Sample o;
    o.position = osdg2Point(first, 0) + r.position;
    o.du = scale * r.du;
    o.dv = scale * r.dv;
    o.duu = (scale * scale) * r.duu;
    o.duv = (scale * scale) * r.duv;
    o.dvv = (scale * scale) * r.dvv;
    const float3 n = cross(o.du, o.dv);
    const float len = sqrt(dot(n, n));
    o.normal = (len > 0.0 ? 1.0 / len : 0.0) * n;
    const float e = dot(o.du, o.du), f = dot(o.du, o.dv), g = dot(o.dv, o.dv);
    const float l = dot(o.normal, o.duu), m = dot(o.normal, o.duv), nn = dot(o.normal, o.dvv);
    const float det = e * g - f * f;
    const float inverse = det > 0.0 ? 1.0 / det : 0.0;
    o.gaussian = (l * nn - m * m) * inverse;
    o.mean = (e * nn - 2.0 * f * m + g * l) * (0.5 * inverse);
    return o;
}

// Patch `patch` at ptex (u, v) of its face (the patch covers
// [u0, u0 + 2^-level] x [v0, v0 + 2^-level], u0 = uIndex 2^-level).
Osdg2Sample EvaluatePatch(uint patchIndex, float u, float v) {
    const float scale = float(1u << osdg2Level(patchIndex));
    const uint uv = osdg2Patches[patchIndex].z;
    const float u0 = float(uv & 0xffffu) / scale, v0 = float(uv >> 16) / scale;
    return EvaluatePatchLocal(patchIndex, (u - u0) * scale, (v - v0) * scale);
}
