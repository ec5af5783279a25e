// Stand-alone reader for `osdg2 export --stencils` files (JSON or binary,
// format version 2, as specified in docs/export-format.md), a reference
// evaluator of the patches (position, derivatives, normal, curvature, UVs),
// an O(1) patch lookup and the reference tessellation rule. Header-only,
// C++17, standard library only: no osdg2, no OpenSubdiv. Copy it into an
// engine as it is, or read it as the executable form of the format document.
// The shaders in shaders/export/ compute what evaluate<float> and
// controlPoints<float> compute here, in the same order of operations.
//
//   osdg2_export::Table table = osdg2_export::readFile("car.bin");
//   std::vector<float> points = table.controlPoints<float>(basePositions);  // xyz per base vertex
//   int patch = table.findPatch(face, u, v);                                 // ptex face, u, v in [0,1]
//   osdg2_export::Sample<float> s = table.evaluate<float>(points, patch, u, v);
//
// Errors: readJson, readBinary and readFile throw std::runtime_error with a
// one-line message ("osdg2_export: binary: ...") for unreadable, truncated,
// inconsistent or unsupported (other version) input. Every count is checked
// against the bytes that remain before anything is allocated, and all size
// arithmetic is done in 64 bits.
#pragma once

#include <array>
#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <iterator>
#include <limits>
#include <stdexcept>
#include <string>
#include <vector>

namespace osdg2_export {

constexpr std::uint32_t kFormatVersion = 2;

// Regular: bicubic B-spline, 16 points in OpenSubdiv's order (point 4i+j, j
// along s, i along t) with its boundary mask. Biseptic: Bezier of bidegree
// 7, 64 points (point 8i+j, i along s). Gregory: OpenSubdiv's 20-point
// Gregory basis patch.
enum class Kind { Regular = 0, Biseptic = 1, Gregory = 2 };

inline int pointsOf(Kind kind) { return kind == Kind::Regular ? 16 : kind == Kind::Biseptic ? 64 : 20; }

struct Patch {
    Kind kind = Kind::Regular;
    int face = 0;                 // ptex face
    int level = 0;                // the patch covers size = 2^-level of the face:
    int uIndex = 0, vIndex = 0;   //   (s, t) -> ptex (u0 + s*size, v0 + t*size), u0 = uIndex*size
    int boundary = 0;             // regular patches: bit e set, edge e is a boundary (0: t=0, 1: s=1, 2: t=1, 3: s=0)
    int transition = 0;           // bit e set: the neighbour across edge e is one level finer
    int firstControlPoint = 0, numControlPoints = 0;  // into Table::patchControlPoints
    double size() const { return std::ldexp(1.0, -level); }
    double u0() const { return uIndex * size(); }
    double v0() const { return vIndex * size(); }
};

// The base face a ptex face lies on, and for a non-quad face the corner
// (its index in the face) of the sub-face; -1 for quads.
struct PtexFace {
    int baseFace = -1, corner = -1;
};

// One face-varying channel (linear interpolation): bilinear on every patch,
// its values at the patch corners (s, t) = (0,0), (1,0), (1,1), (0,1) at
// 4p .. 4p+3.
struct UvChannel {
    std::vector<double> values;  // u, v interleaved: 8 per patch
};

template <class Real>
struct Vec3 {
    Real x = 0, y = 0, z = 0;
};

// Limit quantities at one point; derivatives with respect to the ptex
// face's (u, v); normal = normalize(du x dv); mean and Gaussian curvature
// with respect to that normal.
template <class Real>
struct Sample {
    Vec3<Real> position, du, dv, normal, duu, duv, dvv;
    Real mean = 0, gaussian = 0;
};

// Far::PatchMap's quadtree: per ptex face a tree of quadrants down to the
// patches, so that a lookup takes at most 16 steps, whatever the table's size.
class PatchMap {
public:
    // Throws std::runtime_error when patches overlap.
    void build(const std::vector<Patch>& patches, int numPtexFaces);
    // The patch containing (u, v) in [0,1]^2 of ptex face `face`, or -1.
    int find(int face, double u, double v) const;

private:
    // Entries: -1 empty, >= 0 a patch, <= -2 node -(entry + 2).
    std::vector<std::int32_t> roots_;
    std::vector<std::array<std::int32_t, 4>> nodes_;
};

struct Table {
    bool doublePrecision = false;  // the file stores f64 weights (else f32, held here exactly)
    int numBaseVertices = 0;
    // Stencil c: (stencilIndices[k], weights[k]) for k in [stencilOffsets[c], stencilOffsets[c+1]).
    std::vector<std::uint32_t> stencilOffsets;
    std::vector<std::uint32_t> stencilIndices;
    std::vector<double> weights;
    std::vector<Patch> patches;
    std::vector<std::uint32_t> patchControlPoints;
    std::vector<PtexFace> ptexFaces;
    std::vector<UvChannel> uvChannels;
    PatchMap patchMap;

    int numControlPoints() const { return stencilOffsets.empty() ? 0 : static_cast<int>(stencilOffsets.size() - 1); }

    // Control points (xyz interleaved) from base positions (xyz interleaved,
    // numBaseVertices of them), in Real: point c = b + sum_k weights[k] *
    // (base[index k] - b), k in increasing order, b the stencil's first base
    // vertex (the weights sum to 1), so that the rounding is at the scale of
    // the stencil's support rather than of the coordinates. Throws
    // std::invalid_argument for a wrong size.
    template <class Real>
    std::vector<Real> controlPoints(const std::vector<Real>& basePositions) const;

    // Index of the patch containing ptex coordinates (u, v) of `face`, or -1.
    int findPatch(int face, double u, double v) const { return patchMap.find(face, u, v); }

    // The limit surface of `patch` at ptex (u, v) of its face, or at its own
    // (s, t) (evaluateLocal; derivatives still with respect to ptex u, v),
    // from controlPoints<Real>. Throws std::out_of_range for a bad patch index.
    template <class Real>
    Sample<Real> evaluate(const std::vector<Real>& points, int patch, Real u, Real v) const;
    template <class Real>
    Sample<Real> evaluateLocal(const std::vector<Real>& points, int patch, Real s, Real t) const;

    // UV of channel `channel` at ptex (u, v) of the patch (double).
    std::array<double, 2> evaluateUv(int channel, int patch, double u, double v) const;

    // The flat patch buffer of docs/export-format.md ("GPU layout"): 4
    // uint32 per patch (kind and flags, ptex face, uIndex | vIndex << 16,
    // first control point index).
    std::vector<std::uint32_t> patchRecords() const;
};

Table readJson(const std::string& text);
Table readBinary(const std::string& bytes);
// Binary if the file starts with the magic "OSDG2STN", JSON otherwise.
Table readFile(const std::string& path);
// The same on bytes in memory.
Table readBuffer(const std::string& bytes);

// === Reference tessellation: the rule of shaders/export/tessellate_*.
//
// N samples per patch side (N >= 2). Vertex slots per patch:
// tessellationVertexCount(N) = N*N + 4(N-1): slot i*N + j at (s, t) =
// (i, j)/(N-1); then for each edge e (0: t = 0, 1: s = 1, 2: t = 1, 3: s = 0)
// the N-1 midpoints (2k+1)/(2(N-1)) of its segments, slot N*N + e(N-1) + k.
// Triangle slots: tessellationTriangleCount(N) = 2(N-1)^2 + 4(N-1): two per
// grid cell (cell (i, j), i along s: slots 2(i(N-1) + j) and +1), then one
// per edge segment (slot 2(N-1)^2 + e(N-1) + k). A cell whose sides lie on
// transition edges (the patch's transition bit e set) gets those sides'
// midpoints; its outline, counterclockwise in (s, t) with the midpoints,
// is fanned from its first midpoint (from its corner (i, j) when it has
// none): the first two fan triangles take the cell's slots, the others the
// slots of its split segments in edge order. Unused slots hold (0, 0, 0).
// So both sides of a transition edge sample it at the finer patch's spacing.
inline int tessellationVertexCount(int samples) { return samples * samples + 4 * (samples - 1); }
inline int tessellationTriangleCount(int samples) { return 2 * (samples - 1) * (samples - 1) + 4 * (samples - 1); }
// (s, t) of vertex slot `slot`; exactly 0 and 1 on the patch edges.
inline std::array<float, 2> tessellationVertex(int samples, int slot);
// Vertex slots of triangle slot `slot` of a patch with transition mask `transition`.
inline std::array<std::uint32_t, 3> tessellationTriangle(int samples, unsigned transition, int slot);

// === Bases (patch-local parameters s, t in [0,1])

namespace detail {

constexpr float kBinomial[8][8] = {{1, 0, 0, 0, 0, 0, 0, 0},   {1, 1, 0, 0, 0, 0, 0, 0},   {1, 2, 1, 0, 0, 0, 0, 0},
                                   {1, 3, 3, 1, 0, 0, 0, 0},   {1, 4, 6, 4, 1, 0, 0, 0},   {1, 5, 10, 10, 5, 1, 0, 0},
                                   {1, 6, 15, 20, 15, 6, 1, 0}, {1, 7, 21, 35, 35, 21, 7, 1}};

// Bernstein polynomials of degree N, N-1 and N-2 at x from power tables:
// B_i^m(x) = C(m,i) x^i (1-x)^(m-i).
template <int N, class Real>
void bernstein(Real x, Real value[N + 1], Real lower1[N], Real lower2[N - 1]) {
    Real xPower[N + 1], yPower[N + 1];
    xPower[0] = 1;
    yPower[0] = 1;
    for (int k = 1; k <= N; ++k) {
        xPower[k] = xPower[k - 1] * x;
        yPower[k] = yPower[k - 1] * (Real(1) - x);
    }
    for (int i = 0; i <= N; ++i) value[i] = Real(kBinomial[N][i]) * xPower[i] * yPower[N - i];
    for (int i = 0; i < N; ++i) lower1[i] = Real(kBinomial[N - 1][i]) * xPower[i] * yPower[N - 1 - i];
    for (int i = 0; i < N - 1; ++i) lower2[i] = Real(kBinomial[N - 2][i]) * xPower[i] * yPower[N - 2 - i];
}

// The uniform cubic B-spline basis (values), and in difference form: first
// derivative = sum first[k] (P_k+1 - P_k), second = sum second[k]
// (P_k+2 - 2 P_k+1 + P_k). OpenSubdiv's boundary rule (the missing point
// beyond a boundary is 2 P1 - P2; low: point 0 missing, high: point 3) is
// folded into them.
template <class Real>
void bspline(Real x, bool low, bool high, Real value[4], Real first[3], Real second[2]) {
    const Real x2 = x * x, x3 = x2 * x;
    value[0] = (Real(1) - Real(3) * (x - x2) - x3) / Real(6);
    value[1] = (Real(4) - Real(6) * x2 + Real(3) * x3) / Real(6);
    value[2] = (Real(1) + Real(3) * (x + x2 - x3)) / Real(6);
    value[3] = x3 / Real(6);
    first[0] = Real(0.5) * (Real(1) - x) * (Real(1) - x);
    first[1] = Real(0.5) + x - x2;
    first[2] = Real(0.5) * x2;
    second[0] = Real(1) - x;
    second[1] = x;
    if (low) {
        value[2] -= value[0];
        value[1] += Real(2) * value[0];
        value[0] = 0;
        first[1] += first[0];
        first[0] = 0;
        second[0] = 0;
    }
    if (high) {
        value[1] -= value[3];
        value[2] += Real(2) * value[3];
        value[3] = 0;
        first[1] += first[2];
        first[2] = 0;
        second[1] = 0;
    }
}

template <class Real>
Vec3<Real> operator+(Vec3<Real> a, Vec3<Real> b) { return {a.x + b.x, a.y + b.y, a.z + b.z}; }
template <class Real>
Vec3<Real> operator-(Vec3<Real> a, Vec3<Real> b) { return {a.x - b.x, a.y - b.y, a.z - b.z}; }
template <class Real>
Vec3<Real> operator*(Real s, Vec3<Real> a) { return {s * a.x, s * a.y, s * a.z}; }
template <class Real>
Vec3<Real>& operator+=(Vec3<Real>& a, Vec3<Real> b) { return a = a + b; }
template <class Real>
Real dot(Vec3<Real> a, Vec3<Real> b) { return a.x * b.x + a.y * b.y + a.z * b.z; }
template <class Real>
Vec3<Real> cross(Vec3<Real> a, Vec3<Real> b) {
    return {a.y * b.z - a.z * b.y, a.z * b.x - a.x * b.z, a.x * b.y - a.y * b.x};
}

// Differences in the form the shaders take them: P_b - P_a,
// (P_c - P_b) - (P_b - P_a), (P_d - P_c) - (P_b - P_a).
template <class Real>
Vec3<Real> d1(const Vec3<Real>* p, int a, int b) { return p[b] - p[a]; }
template <class Real>
Vec3<Real> d2(const Vec3<Real>* p, int a, int b, int c) { return (p[c] - p[b]) - (p[b] - p[a]); }
template <class Real>
Vec3<Real> dx(const Vec3<Real>* p, int a, int b, int c, int d) { return (p[d] - p[c]) - (p[b] - p[a]); }

// Position (relative to point 0) and (s, t) derivatives.
template <class Real>
struct Local {
    Vec3<Real> position, du, dv, duu, duv, dvv;
};

// Tensor-product Bezier patch of bidegree (N, N), point i*(N+1)+j with i the
// s index, in difference form.
template <int N, class Real>
Local<Real> bezier(const Vec3<Real>* p, const Real bs[], const Real bs1[], const Real bs2[], const Real bt[],
                   const Real bt1[], const Real bt2[]) {
    Local<Real> r;
    for (int i = 0; i <= N; ++i) {
        Vec3<Real> row, rowT, rowTT;
        for (int j = 0; j <= N; ++j) row += bt[j] * d1(p, 0, i * (N + 1) + j);
        for (int j = 0; j < N; ++j) rowT += bt1[j] * d1(p, i * (N + 1) + j, i * (N + 1) + j + 1);
        for (int j = 0; j < N - 1; ++j)
            rowTT += bt2[j] * d2(p, i * (N + 1) + j, i * (N + 1) + j + 1, i * (N + 1) + j + 2);
        r.position += bs[i] * row;
        r.dv += bs[i] * rowT;
        r.dvv += bs[i] * rowTT;
    }
    for (int i = 0; i < N; ++i) {
        Vec3<Real> rowS, rowST;
        for (int j = 0; j <= N; ++j) rowS += bt[j] * d1(p, i * (N + 1) + j, (i + 1) * (N + 1) + j);
        for (int j = 0; j < N; ++j)
            rowST += bt1[j] * dx(p, i * (N + 1) + j, i * (N + 1) + j + 1, (i + 1) * (N + 1) + j, (i + 1) * (N + 1) + j + 1);
        r.du += bs1[i] * rowS;
        r.duv += bs1[i] * rowST;
    }
    for (int i = 0; i < N - 1; ++i) {
        Vec3<Real> rowSS;
        for (int j = 0; j <= N; ++j) rowSS += bt[j] * d2(p, i * (N + 1) + j, (i + 1) * (N + 1) + j, (i + 2) * (N + 1) + j);
        r.duu += bs2[i] * rowSS;
    }
    r.du = Real(N) * r.du;
    r.dv = Real(N) * r.dv;
    r.duu = Real(N * (N - 1)) * r.duu;
    r.duv = Real(N * N) * r.duv;
    r.dvv = Real(N * (N - 1)) * r.dvv;
    return r;
}

template <class Real>
Local<Real> biseptic(const Vec3<Real>* p, Real s, Real t) {
    Real bs[8], bs1[7], bs2[6], bt[8], bt1[7], bt2[6];
    bernstein<7>(s, bs, bs1, bs2);
    bernstein<7>(t, bt, bt1, bt2);
    return bezier<7>(p, bs, bs1, bs2, bt, bt1, bt2);
}

// Regular patch: 16 B-spline points 4i+j, j along s, i along t; boundary
// bits 1: t = 0, 2: s = 1, 4: t = 1, 8: s = 0.
template <class Real>
Local<Real> regular(const Vec3<Real>* p, int boundary, Real s, Real t) {
    Real ws[4], qs[3], ls[2], wt[4], qt[3], lt[2];
    bspline(s, (boundary & 8) != 0, (boundary & 2) != 0, ws, qs, ls);
    bspline(t, (boundary & 1) != 0, (boundary & 4) != 0, wt, qt, lt);
    Local<Real> r;
    for (int i = 0; i < 4; ++i) {
        Vec3<Real> row, rowS, rowSS;
        for (int j = 0; j < 4; ++j) row += ws[j] * d1(p, 0, 4 * i + j);
        for (int j = 0; j < 3; ++j) rowS += qs[j] * d1(p, 4 * i + j, 4 * i + j + 1);
        for (int j = 0; j < 2; ++j) rowSS += ls[j] * d2(p, 4 * i + j, 4 * i + j + 1, 4 * i + j + 2);
        r.position += wt[i] * row;
        r.du += wt[i] * rowS;
        r.duu += wt[i] * rowSS;
    }
    for (int i = 0; i < 3; ++i) {
        Vec3<Real> rowT, rowST;
        for (int j = 0; j < 4; ++j) rowT += ws[j] * d1(p, 4 * i + j, 4 * (i + 1) + j);
        for (int j = 0; j < 3; ++j) rowST += qs[j] * dx(p, 4 * i + j, 4 * i + j + 1, 4 * (i + 1) + j, 4 * (i + 1) + j + 1);
        r.dv += qt[i] * rowT;
        r.duv += qt[i] * rowST;
    }
    for (int i = 0; i < 2; ++i) {
        Vec3<Real> rowTT;
        for (int j = 0; j < 4; ++j) rowTT += ws[j] * d2(p, 4 * i + j, 4 * (i + 1) + j, 4 * (i + 2) + j);
        r.dvv += lt[i] * rowTT;
    }
    return r;
}

// The Gregory point standing for each bicubic Bezier point b[4i+j] (i the s
// index); the interior ones (5, 9, 10, 6) are blends, see below.
constexpr int kGregoryBoundary[16] = {0, 2, 16, 15, 1, 0, 0, 17, 7, 0, 0, 11, 5, 6, 12, 10};
// Per corner c: Bezier index of the blended interior point, its face points
// F+ and F-, and the blend weight g = a / (a + b) of F+ (b_c = F- + g (F+ - F-)),
// a and b affine in (s, t): a = a0 + as s + at t, b = b0 + bs s + bt t.
struct GregoryCorner {
    int bezier, plus, minus;
    float a0, as, at, b0, bs, bt;
};
constexpr GregoryCorner kGregoryCorners[4] = {
    {5, 3, 4, 0, 1, 0, 0, 0, 1},       // b11 = (s F0+ + t F0-) / (s + t)
    {9, 8, 9, 0, 0, 1, 1, -1, 0},      // b21 = (t F1+ + (1-s) F1-) / ((1-s) + t)
    {10, 13, 14, 1, -1, 0, 1, 0, -1},  // b22 = ((1-s) F2+ + (1-t) F2-) / ((1-s) + (1-t))
    {6, 18, 19, 1, 0, -1, 0, 1, 0},    // b12 = ((1-t) F3+ + s F3-) / (s + (1-t))
};

// OpenSubdiv's Gregory basis patch with its true derivatives: the bicubic
// Bezier patch of the blended points, plus the derivatives of the blends
// (d/ds g = (as b - a bs) / e^2, e = a + b, and so on). At a corner, where
// e vanishes, g and its derivatives are taken as 0 (OpenSubdiv's weights 0
// and 1 there); the first derivatives are continuous at the corners, the
// second ones depend on the direction of approach.
template <class Real>
Local<Real> gregory(const Vec3<Real>* g, Real s, Real t) {
    Vec3<Real> b[16];
    for (int k = 0; k < 16; ++k) b[k] = g[kGregoryBoundary[k]];
    Real blend[4], blendS[4], blendT[4], blendSS[4], blendST[4], blendTT[4];
    for (int c = 0; c < 4; ++c) {
        const GregoryCorner& k = kGregoryCorners[c];
        const Real as = Real(k.as), at = Real(k.at), bs = Real(k.bs), bt = Real(k.bt);
        const Real a = Real(k.a0) + as * s + at * t, bb = Real(k.b0) + bs * s + bt * t;
        const Real e = a + bb;
        const Real r = e > Real(0) ? Real(1) / e : Real(0);
        const Real r2 = r * r, r3 = r2 * r;
        const Real n = as * bb - a * bs, m = at * bb - a * bt, nt = as * bt - at * bs;
        const Real es = as + bs, et = at + bt;
        blend[c] = a * r;
        blendS[c] = n * r2;
        blendT[c] = m * r2;
        blendSS[c] = Real(-2) * n * es * r3;
        blendST[c] = nt * r2 - Real(2) * n * et * r3;
        blendTT[c] = Real(-2) * m * et * r3;
        b[k.bezier] = g[k.minus] + blend[c] * d1(g, k.minus, k.plus);
    }
    Real bs[4], bs1[3], bs2[2], bt[4], bt1[3], bt2[2];
    bernstein<3>(s, bs, bs1, bs2);
    bernstein<3>(t, bt, bt1, bt2);
    Local<Real> r = bezier<3>(b, bs, bs1, bs2, bt, bt1, bt2);
    // Derivatives of the cubic Bernstein polynomials 1 and 2 (the interior ones).
    const Real dbs[4] = {0, Real(3) * (bs1[0] - bs1[1]), Real(3) * (bs1[1] - bs1[2]), 0};
    const Real dbt[4] = {0, Real(3) * (bt1[0] - bt1[1]), Real(3) * (bt1[1] - bt1[2]), 0};
    for (int c = 0; c < 4; ++c) {
        const GregoryCorner& k = kGregoryCorners[c];
        const int i = k.bezier / 4, j = k.bezier % 4;
        const Real w = bs[i] * bt[j], ws = dbs[i] * bt[j], wt = bs[i] * dbt[j];
        const Vec3<Real> d = d1(g, k.minus, k.plus);
        r.du += (w * blendS[c]) * d;
        r.dv += (w * blendT[c]) * d;
        r.duu += (Real(2) * ws * blendS[c] + w * blendSS[c]) * d;
        r.duv += (ws * blendT[c] + wt * blendS[c] + w * blendST[c]) * d;
        r.dvv += (Real(2) * wt * blendT[c] + w * blendTT[c]) * d;
    }
    return r;
}

}  // namespace detail

// Tensor-product Bezier basis, w[i*(degreeV+1)+j] = B_i^du(s) B_j^dv(t), i
// the s index (double, for UV patches and tests).
inline void bezierBasis(int degreeU, int degreeV, double s, double t, double w[]) {
    auto bernsteinValues = [](int d, double x, double b[]) {
        for (int i = 0; i <= d; ++i) {
            double c = 1.0;
            for (int k = 1; k <= i; ++k) c = c * (d - i + k) / k;
            b[i] = c * std::pow(1.0 - x, d - i) * std::pow(x, i);
        }
    };
    double bs[16], bt[16];
    bernsteinValues(degreeU, s, bs);
    bernsteinValues(degreeV, t, bt);
    for (int i = 0; i <= degreeU; ++i)
        for (int j = 0; j <= degreeV; ++j) w[i * (degreeV + 1) + j] = bs[i] * bt[j];
}

// OpenSubdiv's 20-point Gregory basis weights (positions only): the 12
// boundary points weigh as the bicubic Bezier points they stand for, the
// 8 face points as the blends of the interior ones.
inline void gregoryBasis(double s, double t, double w[20]) {
    double bs[4], bt[4];
    bezierBasis(3, 0, s, 0, bs);
    bezierBasis(3, 0, t, 0, bt);
    for (int k = 0; k < 20; ++k) w[k] = 0;
    for (int k = 0; k < 16; ++k)
        if (k != 5 && k != 6 && k != 9 && k != 10) w[detail::kGregoryBoundary[k]] = bs[k / 4] * bt[k % 4];
    for (const detail::GregoryCorner& c : detail::kGregoryCorners) {
        const double a = c.a0 + c.as * s + c.at * t, b = c.b0 + c.bs * s + c.bt * t;
        const double g = a + b > 0 ? a / (a + b) : 0.0;
        const double weight = bs[c.bezier / 4] * bt[c.bezier % 4];
        w[c.plus] = weight * g;
        w[c.minus] = weight * (1 - g);
    }
}

// === Table

template <class Real>
std::vector<Real> Table::controlPoints(const std::vector<Real>& basePositions) const {
    if (basePositions.size() != 3 * static_cast<std::size_t>(numBaseVertices))
        throw std::invalid_argument("osdg2_export: expected " + std::to_string(numBaseVertices) + " base positions");
    const int count = numControlPoints();
    std::vector<Real> points(3 * static_cast<std::size_t>(count));
    for (int c = 0; c < count; ++c) {
        const std::uint32_t begin = stencilOffsets[c], end = stencilOffsets[c + 1];
        if (begin == end) continue;  // an empty stencil is the point 0
        // Relative to the stencil's first base vertex (the rows are affine).
        const Real* origin = basePositions.data() + 3 * static_cast<std::size_t>(stencilIndices[begin]);
        Real x = 0, y = 0, z = 0;
        for (std::uint32_t k = begin; k < end; ++k) {
            const Real weight = static_cast<Real>(weights[k]);
            const Real* base = basePositions.data() + 3 * static_cast<std::size_t>(stencilIndices[k]);
            x += weight * (base[0] - origin[0]);
            y += weight * (base[1] - origin[1]);
            z += weight * (base[2] - origin[2]);
        }
        points[3 * static_cast<std::size_t>(c)] = origin[0] + x;
        points[3 * static_cast<std::size_t>(c) + 1] = origin[1] + y;
        points[3 * static_cast<std::size_t>(c) + 2] = origin[2] + z;
    }
    return points;
}

template <class Real>
Sample<Real> Table::evaluate(const std::vector<Real>& points, int patch, Real u, Real v) const {
    const Patch& p = patches.at(static_cast<std::size_t>(patch));
    const Real scale = static_cast<Real>(std::ldexp(1.0, p.level));  // 1/size, exact
    return evaluateLocal(points, patch, (u - static_cast<Real>(p.u0())) * scale, (v - static_cast<Real>(p.v0())) * scale);
}

template <class Real>
Sample<Real> Table::evaluateLocal(const std::vector<Real>& points, int patch, Real s, Real t) const {
    using namespace detail;
    const Patch& p = patches.at(static_cast<std::size_t>(patch));
    if (points.size() != 3 * static_cast<std::size_t>(numControlPoints()))
        throw std::invalid_argument("osdg2_export: expected the table's control points");
    Vec3<Real> cv[64];
    for (int k = 0; k < p.numControlPoints; ++k) {
        const Real* point = points.data() + 3 * static_cast<std::size_t>(patchControlPoints[p.firstControlPoint + k]);
        cv[k] = {point[0], point[1], point[2]};
    }
    Local<Real> r = p.kind == Kind::Gregory ? gregory(cv, s, t)
                    : p.kind == Kind::Biseptic ? biseptic(cv, s, t)
                                              : regular(cv, p.boundary, s, t);
    const Real scale = static_cast<Real>(std::ldexp(1.0, p.level));
    Sample<Real> out;
    out.position = cv[0] + r.position;
    out.du = scale * r.du;
    out.dv = scale * r.dv;
    out.duu = (scale * scale) * r.duu;
    out.duv = (scale * scale) * r.duv;
    out.dvv = (scale * scale) * r.dvv;
    const Vec3<Real> n = cross(out.du, out.dv);
    const Real length = std::sqrt(dot(n, n));
    out.normal = (length > Real(0) ? Real(1) / length : Real(0)) * n;
    // Curvature from the fundamental forms (with respect to the normal).
    const Real e = dot(out.du, out.du), f = dot(out.du, out.dv), g = dot(out.dv, out.dv);
    const Real l = dot(out.normal, out.duu), m = dot(out.normal, out.duv), nn = dot(out.normal, out.dvv);
    const Real det = e * g - f * f;
    const Real inverse = det > Real(0) ? Real(1) / det : Real(0);
    out.gaussian = (l * nn - m * m) * inverse;
    out.mean = (e * nn - Real(2) * f * m + g * l) * (Real(0.5) * inverse);
    return out;
}

inline std::array<double, 2> Table::evaluateUv(int channel, int patch, double u, double v) const {
    const UvChannel& c = uvChannels.at(static_cast<std::size_t>(channel));
    const Patch& p = patches.at(static_cast<std::size_t>(patch));
    const double s = (u - p.u0()) / p.size(), t = (v - p.v0()) / p.size();
    const double w[4] = {(1 - s) * (1 - t), s * (1 - t), s * t, (1 - s) * t};
    std::array<double, 2> uv = {0, 0};
    for (std::size_t k = 0; k < 4; ++k) {
        uv[0] += w[k] * c.values[8 * static_cast<std::size_t>(patch) + 2 * k];
        uv[1] += w[k] * c.values[8 * static_cast<std::size_t>(patch) + 2 * k + 1];
    }
    return uv;
}

inline std::vector<std::uint32_t> Table::patchRecords() const {
    std::vector<std::uint32_t> records;
    records.reserve(4 * patches.size());
    for (const Patch& p : patches) {
        records.push_back(static_cast<std::uint32_t>(p.kind) | static_cast<std::uint32_t>(p.level) << 2 |
                          static_cast<std::uint32_t>(p.boundary) << 8 | static_cast<std::uint32_t>(p.transition) << 12);
        records.push_back(static_cast<std::uint32_t>(p.face));
        records.push_back(static_cast<std::uint32_t>(p.uIndex) | static_cast<std::uint32_t>(p.vIndex) << 16);
        records.push_back(static_cast<std::uint32_t>(p.firstControlPoint));
    }
    return records;
}

// === Patch map

namespace detail {
[[noreturn]] inline void fail(const std::string& message) { throw std::runtime_error("osdg2_export: " + message); }
}  // namespace detail

inline void PatchMap::build(const std::vector<Patch>& patches, int numPtexFaces) {
    roots_.assign(static_cast<std::size_t>(numPtexFaces), -1);
    nodes_.clear();
    for (std::size_t p = 0; p < patches.size(); ++p) {
        const Patch& patch = patches[p];
        // The entry being descended through: a root (node < 0) or a node's child.
        std::int64_t node = -1;
        int child = patch.face;
        const auto entry = [&]() -> std::int32_t& {
            return node < 0 ? roots_[static_cast<std::size_t>(child)] : nodes_[static_cast<std::size_t>(node)][child];
        };
        for (int depth = 0; depth < patch.level; ++depth) {
            if (entry() >= 0) detail::fail("patch " + std::to_string(p) + " overlaps patch " + std::to_string(entry()));
            if (entry() == -1) {
                nodes_.push_back({-1, -1, -1, -1});
                entry() = -(static_cast<std::int32_t>(nodes_.size() - 1) + 2);
            }
            node = -static_cast<std::int64_t>(entry()) - 2;
            const int shift = patch.level - 1 - depth;
            child = ((patch.uIndex >> shift) & 1) | (((patch.vIndex >> shift) & 1) << 1);
        }
        if (entry() != -1) detail::fail("patch " + std::to_string(p) + " overlaps another patch");
        entry() = static_cast<std::int32_t>(p);
    }
}

inline int PatchMap::find(int face, double u, double v) const {
    if (face < 0 || static_cast<std::size_t>(face) >= roots_.size() || !(u >= 0 && u <= 1 && v >= 0 && v <= 1))
        return -1;
    std::int32_t entry = roots_[static_cast<std::size_t>(face)];
    for (int depth = 0; depth < 16 && entry <= -2; ++depth) {
        const int qu = u >= 0.5, qv = v >= 0.5;
        u = 2 * u - qu;
        v = 2 * v - qv;
        entry = nodes_[static_cast<std::size_t>(-entry - 2)][qu | (qv << 1)];
    }
    return entry >= 0 ? entry : -1;
}

// === Tessellation rule

inline std::array<float, 2> tessellationVertex(int samples, int slot) {
    const int n = samples, grid = n * n;
    auto gridParameter = [n](int i) { return i == n - 1 ? 1.0f : static_cast<float>(i) / static_cast<float>(n - 1); };
    if (slot < grid) return {gridParameter(slot / n), gridParameter(slot % n)};
    const int edge = (slot - grid) / (n - 1), k = (slot - grid) % (n - 1);
    const float m = static_cast<float>(2 * k + 1) / static_cast<float>(2 * (n - 1));
    switch (edge) {
        case 0: return {m, 0.0f};
        case 1: return {1.0f, m};
        case 2: return {m, 1.0f};
        default: return {0.0f, m};
    }
}

inline std::array<std::uint32_t, 3> tessellationTriangle(int samples, unsigned transition, int slot) {
    const int n = samples, cells = (n - 1) * (n - 1);
    int i, j, fan;
    if (slot < 2 * cells) {
        i = slot / 2 / (n - 1);
        j = slot / 2 % (n - 1);
        fan = slot % 2;
    } else {
        const int edge = (slot - 2 * cells) / (n - 1), k = (slot - 2 * cells) % (n - 1);
        if (!(transition & (1u << edge))) return {0, 0, 0};
        i = edge == 1 ? n - 2 : edge == 3 ? 0 : k;
        j = edge == 0 ? 0 : edge == 2 ? n - 2 : k;
        fan = 2;
        // After the cell's split sides that come before this one.
        const bool before[4] = {j == 0 && (transition & 1u), i == n - 2 && (transition & 2u), j == n - 2 && (transition & 4u),
                                false};
        for (int e = 0; e < edge; ++e) fan += before[e];
    }
    const bool split[4] = {j == 0 && (transition & 1u) != 0, i == n - 2 && (transition & 2u) != 0,
                           j == n - 2 && (transition & 4u) != 0, i == 0 && (transition & 8u) != 0};
    // The outline: corner, midpoint of side 0 (if split), corner, ... counterclockwise.
    const std::uint32_t grid = static_cast<std::uint32_t>(n * n), segments = static_cast<std::uint32_t>(n - 1);
    const std::uint32_t corner[4] = {static_cast<std::uint32_t>(i * n + j), static_cast<std::uint32_t>((i + 1) * n + j),
                                     static_cast<std::uint32_t>((i + 1) * n + j + 1),
                                     static_cast<std::uint32_t>(i * n + j + 1)};
    const std::uint32_t midpoint[4] = {grid + static_cast<std::uint32_t>(i), grid + segments + static_cast<std::uint32_t>(j),
                                       grid + 2 * segments + static_cast<std::uint32_t>(i),
                                       grid + 3 * segments + static_cast<std::uint32_t>(j)};
    std::uint32_t outline[8];
    int size = 0, apex = -1;
    for (int side = 0; side < 4; ++side) {
        outline[size++] = corner[side];
        if (split[side]) {
            if (apex < 0) apex = size;
            outline[size++] = midpoint[side];
        }
    }
    if (apex < 0) apex = 0;
    return {outline[apex], outline[(apex + fan + 1) % size], outline[(apex + fan + 2) % size]};
}

// === Reading

namespace detail {

// Raw fields as read, before the checks that both formats share.
struct RawPatch {
    std::uint32_t flags = 0;  // kind | level << 2 | boundary << 8 | transition << 12
    std::uint32_t face = 0, uIndex = 0, vIndex = 0;
};

// Checks what both formats carry and fills the derived fields: patch
// control point ranges, the patch map. `table` has its stencils, control
// point list, ptex faces and UV channel kinds/values already.
inline void finish(Table& table, const std::vector<RawPatch>& raw) {
    const std::uint64_t numPoints = table.patchControlPoints.size();
    const std::uint32_t numControlPoints = static_cast<std::uint32_t>(table.numControlPoints());
    for (double weight : table.weights)
        if (!std::isfinite(weight)) fail("stencil weight is not finite");
    table.patches.resize(raw.size());
    std::uint64_t next = 0;
    for (std::size_t p = 0; p < raw.size(); ++p) {
        const RawPatch& r = raw[p];
        Patch& patch = table.patches[p];
        const std::string which = "patch " + std::to_string(p) + ": ";
        const std::uint32_t kind = r.flags & 3u;
        if (kind > 2) fail(which + "unknown kind " + std::to_string(kind));
        if (r.flags >> 16) fail(which + "reserved flag bits set");
        patch.kind = static_cast<Kind>(kind);
        patch.level = static_cast<int>((r.flags >> 2) & 15u);
        patch.boundary = static_cast<int>((r.flags >> 8) & 15u);
        patch.transition = static_cast<int>((r.flags >> 12) & 15u);
        if (r.flags & (3u << 6)) fail(which + "reserved flag bits set");
        if (patch.kind != Kind::Regular && patch.boundary != 0) fail(which + "boundary bits on a non-regular patch");
        if (r.face >= table.ptexFaces.size()) fail(which + "ptex face " + std::to_string(r.face) + " out of range");
        if (r.uIndex >> patch.level || r.vIndex >> patch.level) fail(which + "sub-face index outside its level");
        patch.face = static_cast<int>(r.face);
        patch.uIndex = static_cast<int>(r.uIndex);
        patch.vIndex = static_cast<int>(r.vIndex);
        patch.numControlPoints = pointsOf(patch.kind);
        if (next + static_cast<std::uint64_t>(patch.numControlPoints) > numPoints)
            fail(which + "runs past the patch control point list");
        patch.firstControlPoint = static_cast<int>(next);
        next += static_cast<std::uint64_t>(patch.numControlPoints);
    }
    if (next != numPoints) fail("the patch control point list does not match the patches");
    for (std::uint32_t point : table.patchControlPoints)
        if (point >= numControlPoints) fail("patch control point out of range");
    for (std::size_t f = 0; f < table.ptexFaces.size(); ++f)
        if (table.ptexFaces[f].baseFace < 0 || table.ptexFaces[f].corner < -1)
            fail("ptex face " + std::to_string(f) + ": bad base face or corner");
    for (std::size_t c = 0; c < table.uvChannels.size(); ++c) {
        const UvChannel& channel = table.uvChannels[c];
        if (channel.values.size() != 8 * static_cast<std::uint64_t>(raw.size()))
            fail("UV channel " + std::to_string(c) + ": needs 4 (u, v) values per patch");
        for (double x : channel.values)
            if (!std::isfinite(x)) fail("UV channel " + std::to_string(c) + ": value is not finite");
    }
    table.patchMap.build(table.patches, static_cast<int>(table.ptexFaces.size()));
}

// A small pull parser for the JSON form: typed readers for the fields the
// format defines, skipping any other.
class JsonReader {
public:
    explicit JsonReader(const std::string& text) : text_(text) {}

    void expect(char c) {
        space();
        if (position_ >= text_.size() || text_[position_] != c) fail(std::string("JSON: expected '") + c + "'" + where());
        ++position_;
    }
    bool peek(char c) {
        space();
        return position_ < text_.size() && text_[position_] == c;
    }
    bool consume(char c) {
        if (!peek(c)) return false;
        ++position_;
        return true;
    }
    bool consumeWord(const char* word) {
        space();
        const std::size_t length = std::strlen(word);
        if (text_.compare(position_, length, word) != 0) return false;
        position_ += length;
        return true;
    }
    std::string string() {
        expect('"');
        std::string value;
        while (position_ < text_.size() && text_[position_] != '"') {
            char c = text_[position_++];
            if (c == '\\') {
                if (position_ >= text_.size()) break;
                c = text_[position_++];
                if (c == 'u') {  // \u00XX only: the writer escapes control characters this way
                    if (position_ + 4 > text_.size()) fail("JSON: bad escape" + where());
                    c = static_cast<char>(std::strtol(text_.substr(position_, 4).c_str(), nullptr, 16));
                    position_ += 4;
                } else if (c == 'n') {
                    c = '\n';
                } else if (c == 't') {
                    c = '\t';
                }
            }
            value += c;
        }
        expect('"');
        return value;
    }
    double number() {
        space();
        const char* start = text_.c_str() + position_;
        char* end = nullptr;
        const double value = std::strtod(start, &end);
        if (end == start) fail("JSON: expected a number" + where());
        position_ += static_cast<std::size_t>(end - start);
        return value;
    }
    // An integer in [low, high].
    std::int64_t integer(std::int64_t low, std::int64_t high) {
        const double value = number();
        if (!(value == std::floor(value) && value >= static_cast<double>(low) && value <= static_cast<double>(high)))
            fail("JSON: expected an integer in " + std::to_string(low) + ".." + std::to_string(high) + where());
        return static_cast<std::int64_t>(value);
    }
    std::uint32_t index() { return static_cast<std::uint32_t>(integer(0, 0xffffffffLL)); }
    template <class Read>
    void array(Read read) {
        expect('[');
        if (consume(']')) return;
        do read();
        while (consume(','));
        expect(']');
    }
    // Calls field(key) for every key of an object; field reads the value.
    template <class Field>
    void object(Field field) {
        expect('{');
        if (consume('}')) return;
        do {
            const std::string key = string();
            expect(':');
            field(key);
        } while (consume(','));
        expect('}');
    }
    void skip(int depth = 0) {
        if (depth > 64) fail("JSON: nested too deeply" + where());
        space();
        if (peek('{')) {
            object([&](const std::string&) { skip(depth + 1); });
        } else if (peek('[')) {
            array([&] { skip(depth + 1); });
        } else if (peek('"')) {
            string();
        } else if (!consumeWord("null") && !consumeWord("true") && !consumeWord("false")) {
            number();
        }
    }
    void end() {
        space();
        if (position_ != text_.size()) fail("JSON: trailing characters" + where());
    }

private:
    void space() {
        while (position_ < text_.size() && (text_[position_] == ' ' || text_[position_] == '\n' ||
                                            text_[position_] == '\r' || text_[position_] == '\t'))
            ++position_;
    }
    std::string where() const { return " at byte " + std::to_string(position_); }
    const std::string& text_;
    std::size_t position_ = 0;
};

// Little-endian fields from a byte string; every read checks the bytes left.
class BinaryReader {
public:
    explicit BinaryReader(const std::string& bytes) : bytes_(bytes) {}
    std::uint8_t u8() {
        need(1);
        return static_cast<std::uint8_t>(bytes_[position_++]);
    }
    std::uint16_t u16() {
        need(2);
        const std::uint16_t value = static_cast<std::uint16_t>(static_cast<unsigned char>(bytes_[position_]) |
                                                               static_cast<unsigned char>(bytes_[position_ + 1]) << 8);
        position_ += 2;
        return value;
    }
    std::uint32_t u32() {
        need(4);
        std::uint32_t value = 0;
        for (int b = 0; b < 4; ++b)
            value |= static_cast<std::uint32_t>(static_cast<unsigned char>(bytes_[position_ + b])) << (8 * b);
        position_ += 4;
        return value;
    }
    std::int32_t i32() {
        const std::uint32_t bits = u32();
        std::int32_t value;
        std::memcpy(&value, &bits, sizeof value);
        return value;
    }
    double f64() {
        need(8);
        std::uint64_t bits = 0;
        for (int b = 0; b < 8; ++b)
            bits |= static_cast<std::uint64_t>(static_cast<unsigned char>(bytes_[position_ + b])) << (8 * b);
        position_ += 8;
        double value;
        std::memcpy(&value, &bits, sizeof value);
        return value;
    }
    double f32() {
        const std::uint32_t bits = u32();
        float value;
        std::memcpy(&value, &bits, sizeof value);
        return value;
    }
    // LEB128: 7 bits per byte, low first, high bit set on all bytes but the last.
    std::uint32_t uvarint() {
        std::uint32_t value = 0;
        for (int shift = 0; shift < 35; shift += 7) {
            const std::uint8_t byte = u8();
            if (shift == 28 && (byte & 0x70u)) fail("binary: variable-length integer over 32 bits");
            value |= static_cast<std::uint32_t>(byte & 0x7fu) << shift;
            if (!(byte & 0x80u)) return value;
        }
        fail("binary: variable-length integer over 5 bytes");
    }
    std::string raw(std::size_t count) {
        need(count);
        position_ += count;
        return bytes_.substr(position_ - count, count);
    }
    // Guards against counts that claim more data than the file holds.
    void need(std::uint64_t count) const {
        if (count > bytes_.size() - position_) fail("binary: file is truncated");
    }
    std::size_t left() const { return bytes_.size() - position_; }

private:
    const std::string& bytes_;
    std::size_t position_ = 0;
};

inline void checkVersion(std::int64_t version, const char* form) {
    if (version != kFormatVersion)
        fail(std::string(form) + ": unsupported format version " + std::to_string(version) + " (this reader reads version " +
             std::to_string(kFormatVersion) + "; export the file again with this osdg2)");
}

}  // namespace detail

inline Table readJson(const std::string& text) {
    Table table;
    detail::JsonReader json(text);
    bool haveFormat = false, haveVersion = false;
    std::int64_t declaredPoints = -1;
    std::vector<std::uint32_t> sizes;
    std::vector<detail::RawPatch> raw;
    const auto kindOf = [](const std::string& name) {
        if (name == "regular") return Kind::Regular;
        if (name == "biseptic") return Kind::Biseptic;
        if (name == "gregory") return Kind::Gregory;
        detail::fail("JSON: unknown patch kind '" + name + "'");
    };
    json.object([&](const std::string& key) {
        if (key == "format") {
            if (json.string() != "osdg2-stencils") detail::fail("JSON: format is not osdg2-stencils");
            haveFormat = true;
        } else if (key == "version") {
            detail::checkVersion(json.integer(0, 0xffffffffLL), "JSON");
            haveVersion = true;
        } else if (key == "precision") {
            const std::string precision = json.string();
            if (precision != "float" && precision != "double") detail::fail("JSON: precision must be float or double");
            table.doublePrecision = precision == "double";
        } else if (key == "base_vertices") {
            table.numBaseVertices = static_cast<int>(json.integer(0, 0x7fffffff));
        } else if (key == "control_points") {
            declaredPoints = json.integer(0, 0x7fffffff);
        } else if (key == "stencils") {
            json.object([&](const std::string& field) {
                if (field == "sizes")
                    json.array([&] { sizes.push_back(json.index()); });
                else if (field == "indices")
                    json.array([&] { table.stencilIndices.push_back(json.index()); });
                else if (field == "weights")
                    json.array([&] { table.weights.push_back(json.number()); });
                else
                    json.skip();
            });
        } else if (key == "patches") {
            json.array([&] {
                detail::RawPatch patch;
                std::uint32_t kind = 0, level = 0, boundary = 0, transition = 0;
                json.object([&](const std::string& field) {
                    if (field == "kind") kind = static_cast<std::uint32_t>(kindOf(json.string()));
                    else if (field == "face") patch.face = json.index();
                    else if (field == "level") level = static_cast<std::uint32_t>(json.integer(0, 15));
                    else if (field == "u_index") patch.uIndex = static_cast<std::uint32_t>(json.integer(0, 65535));
                    else if (field == "v_index") patch.vIndex = static_cast<std::uint32_t>(json.integer(0, 65535));
                    else if (field == "boundary") boundary = static_cast<std::uint32_t>(json.integer(0, 15));
                    else if (field == "transition") transition = static_cast<std::uint32_t>(json.integer(0, 15));
                    else if (field == "cv") json.array([&] { table.patchControlPoints.push_back(json.index()); });
                    else json.skip();
                });
                patch.flags = kind | level << 2 | boundary << 8 | transition << 12;
                raw.push_back(patch);
            });
        } else if (key == "ptex_faces") {
            json.array([&] {
                PtexFace face;
                json.expect('[');
                face.baseFace = static_cast<int>(json.integer(0, 0x7fffffff));
                json.expect(',');
                face.corner = static_cast<int>(json.integer(-1, 0x7fffffff));
                json.expect(']');
                table.ptexFaces.push_back(face);
            });
        } else if (key == "uv_channels") {
            json.array([&] {
                if (table.uvChannels.size() >= 64) detail::fail("JSON: more than 64 UV channels");
                UvChannel channel;
                json.object([&](const std::string& field) {
                    if (field == "kind") {
                        if (json.string() != "bilinear") detail::fail("JSON: unknown UV channel kind");
                    } else if (field == "values")
                        json.array([&] { channel.values.push_back(json.number()); });
                    else
                        json.skip();
                });
                table.uvChannels.push_back(std::move(channel));
            });
        } else {
            json.skip();
        }
    });
    json.end();
    if (!haveFormat) detail::fail("JSON: no \"format\": \"osdg2-stencils\"");
    if (!haveVersion) detail::fail("JSON: no \"version\"");
    if (declaredPoints != static_cast<std::int64_t>(sizes.size())) detail::fail("JSON: control_points does not match the stencil sizes");
    if (table.weights.size() != table.stencilIndices.size()) detail::fail("JSON: indices and weights differ in length");
    table.stencilOffsets.resize(sizes.size() + 1);
    std::uint64_t offset = 0;
    for (std::size_t c = 0; c < sizes.size(); ++c) {
        table.stencilOffsets[c] = static_cast<std::uint32_t>(offset);
        offset += sizes[c];
        if (offset > table.stencilIndices.size()) detail::fail("JSON: stencil " + std::to_string(c) + " runs past the weights");
    }
    if (offset != table.stencilIndices.size()) detail::fail("JSON: stencil sizes do not add up to the weights");
    table.stencilOffsets[sizes.size()] = static_cast<std::uint32_t>(offset);
    for (std::uint32_t index : table.stencilIndices)
        if (index >= static_cast<std::uint32_t>(table.numBaseVertices)) detail::fail("JSON: stencil index outside the base vertices");
    detail::finish(table, raw);
    return table;
}

inline Table readBinary(const std::string& bytes) {
    Table table;
    detail::BinaryReader in(bytes);
    if (in.left() < 8 || in.raw(8) != "OSDG2STN") detail::fail("binary: bad magic");
    detail::checkVersion(in.u32(), "binary");
    const std::uint32_t flags = in.u32();
    if (flags & ~1u) detail::fail("binary: unknown flags");
    table.doublePrecision = (flags & 1u) != 0;
    const std::uint64_t realBytes = table.doublePrecision ? 8 : 4;
    const std::uint32_t numBase = in.u32(), numControl = in.u32(), numEntries = in.u32(), numPatches = in.u32(),
                        numPoints = in.u32(), numPtex = in.u32(), numChannels = in.u32();
    if (numBase > 0x7fffffffu || numControl > 0x7fffffffu || numEntries > 0x7fffffffu || numPatches > 0x7fffffffu ||
        numPoints > 0x7fffffffu || numPtex > 0x7fffffffu)
        detail::fail("binary: a count exceeds 2^31 - 1");
    if (numChannels > 64) detail::fail("binary: more than 64 UV channels");
    // The least every section takes (variable-length integers take a byte at
    // least), before anything is allocated.
    in.need(static_cast<std::uint64_t>(numControl) + numEntries * (1 + realBytes) + 12ull * numPatches + numPoints +
            8ull * numPtex + (4ull + 8ull * realBytes * numPatches) * numChannels);
    table.numBaseVertices = static_cast<int>(numBase);

    // Stencils: sizes, then per stencil its base indices ascending, delta-coded.
    table.stencilOffsets.resize(static_cast<std::size_t>(numControl) + 1);
    std::uint64_t offset = 0;
    for (std::uint32_t c = 0; c < numControl; ++c) {
        table.stencilOffsets[c] = static_cast<std::uint32_t>(offset);
        offset += in.uvarint();
        if (offset > numEntries) detail::fail("binary: stencil " + std::to_string(c) + " runs past the weights");
    }
    if (offset != numEntries) detail::fail("binary: stencil sizes do not add up to the entries");
    table.stencilOffsets[numControl] = numEntries;
    table.stencilIndices.resize(numEntries);
    for (std::uint32_t c = 0; c < numControl; ++c) {
        std::uint64_t index = 0;
        for (std::uint32_t k = table.stencilOffsets[c]; k < table.stencilOffsets[c + 1]; ++k) {
            const std::uint32_t delta = in.uvarint();
            if (k > table.stencilOffsets[c] && delta == 0) detail::fail("binary: stencil " + std::to_string(c) + " repeats a base vertex");
            index += delta;
            if (index >= numBase) detail::fail("binary: stencil " + std::to_string(c) + " index outside the base vertices");
            table.stencilIndices[k] = static_cast<std::uint32_t>(index);
        }
    }
    table.weights.resize(numEntries);
    for (double& weight : table.weights) weight = table.doublePrecision ? in.f64() : in.f32();

    std::vector<detail::RawPatch> raw(numPatches);
    for (detail::RawPatch& patch : raw) {
        patch.flags = in.u32();
        patch.face = in.u32();
        patch.uIndex = in.u16();
        patch.vIndex = in.u16();
    }
    // Patch control points: differences from the previous one, zigzag-coded.
    table.patchControlPoints.resize(numPoints);
    std::int64_t previous = 0;
    for (std::uint32_t& point : table.patchControlPoints) {
        const std::uint32_t zigzag = in.uvarint();
        const std::int64_t delta = (zigzag & 1u) ? -static_cast<std::int64_t>(zigzag >> 1) - 1 : static_cast<std::int64_t>(zigzag >> 1);
        previous += delta;
        if (previous < 0 || previous >= static_cast<std::int64_t>(numControl)) detail::fail("binary: patch control point out of range");
        point = static_cast<std::uint32_t>(previous);
    }
    table.ptexFaces.resize(numPtex);
    for (PtexFace& face : table.ptexFaces) {
        const std::uint32_t baseFace = in.u32();
        const std::int32_t corner = in.i32();
        if (baseFace > 0x7fffffffu) detail::fail("binary: base face out of range");
        face.baseFace = static_cast<int>(baseFace);
        face.corner = corner;
    }
    table.uvChannels.resize(numChannels);
    for (UvChannel& channel : table.uvChannels) {
        if (in.u32() != 0) detail::fail("binary: unknown UV channel kind");
        channel.values.resize(8 * static_cast<std::size_t>(numPatches));
        for (double& value : channel.values) value = table.doublePrecision ? in.f64() : in.f32();
    }
    if (in.left() != 0) detail::fail("binary: trailing bytes");
    detail::finish(table, raw);
    return table;
}

inline Table readBuffer(const std::string& bytes) {
    return bytes.compare(0, 8, "OSDG2STN") == 0 ? readBinary(bytes) : readJson(bytes);
}

inline Table readFile(const std::string& path) {
    std::ifstream in(path, std::ios::binary);
    if (!in) detail::fail(path + ": cannot open");
    const std::string bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    return readBuffer(bytes);
}

}  // namespace osdg2_export
