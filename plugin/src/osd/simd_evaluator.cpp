// Batched patch evaluation: points of one patch kind are gathered into
// batches of kLanes; the patch parameters and the 1D bases in u and v are
// loops over the lanes (one point per lane), which the compiler turns into
// vector instructions; the separable contraction R_a = sum_b B_b(v) C_ab,
// P = sum_a B_a(u) R_a and the derivatives from the same rows then run point
// by point with the coordinates in the lanes.
#include "osdg2/osd/simd_evaluator.h"

#include "osdg2/osd/cpu_evaluator.h"
#include "evaluator_ranges.h"

#include <algorithm>
#include <cstddef>
#include <cstdint>
#include <type_traits>

// One clone per instruction set, chosen when the library is loaded; the
// kernels below are inlined into each (flatten). Not under ThreadSanitizer:
// GCC instruments the clones' resolver, which the dynamic loader runs before
// the sanitizer's runtime exists, so the program would crash at load.
#if defined(__x86_64__) && defined(__GNUC__) && !defined(__clang__) && !defined(__SANITIZE_THREAD__)
#define OSDG2_VECTOR_CLONES __attribute__((target_clones("arch=x86-64-v4", "arch=x86-64-v3", "default"), flatten))
#else
#define OSDG2_VECTOR_CLONES
#endif

namespace osdg2::osd {

namespace detail {

namespace {

// Lanes per batch: 512 bits (16 floats, 8 doubles), one AVX-512 register in
// the x86-64-v4 clone and two AVX2 registers in the v3 one, so that the
// per-batch steps (parameters, bases) are shared by more points. The lanes
// of a batch are a GCC vector type, so every step below is vector arithmetic
// whatever the instruction set of the clone.
constexpr int kVectorBytes = 64;
template <class REAL>
constexpr int kLanes = kVectorBytes / sizeof(REAL);
// Aligned explicitly: the type's default alignment follows the file's
// baseline target (16 bytes), while the clones assume the full width.
template <class REAL>
struct VectorOf {
    typedef REAL type __attribute__((vector_size(kVectorBytes), aligned(kVectorBytes)));
};
template <class REAL>
using Lanes = typename VectorOf<REAL>::type;
template <class REAL>
struct IntVectorOf {
    typedef int type __attribute__((vector_size(kLanes<REAL> * sizeof(int)), aligned(kLanes<REAL> * sizeof(int))));
};
template <class REAL>
using IntLanes = typename IntVectorOf<REAL>::type;

// Values and first and second derivatives of the D basis functions of one
// direction, one lane per point.
template <class REAL, int D>
struct Basis {
    Lanes<REAL> value[D], first[D], second[D];
};

// OpenSubdiv's boundary rule on one direction's B-spline weights: the point
// missing beyond a boundary edge is the reflection 2 P1 - P2 (low: index 0
// missing, high: index 3), folded into the weights as Far folds them.
// low and high are 0 or 1 per lane.
template <class REAL>
inline void foldBoundary(Lanes<REAL> (&w)[4], Lanes<REAL> low, Lanes<REAL> high) {
    w[2] -= low * w[0];
    w[1] += 2 * low * w[0];
    w[0] -= low * w[0];
    w[1] -= high * w[3];
    w[2] += 2 * high * w[3];
    w[3] -= high * w[3];
}

// The uniform cubic B-spline basis (Far's EvaluateBasis for regular patches).
template <class REAL, bool FIRST, bool SECOND>
inline void bsplineBasis(Lanes<REAL> t, Lanes<REAL> low, Lanes<REAL> high, Basis<REAL, 4>& b) {
    const REAL sixth = REAL(1) / REAL(6);
    const Lanes<REAL> t2 = t * t, t3 = t2 * t;
    b.value[0] = sixth * (1 - 3 * (t - t2) - t3);
    b.value[1] = sixth * (4 - 6 * t2 + 3 * t3);
    b.value[2] = sixth * (1 + 3 * (t + t2 - t3));
    b.value[3] = sixth * t3;
    foldBoundary<REAL>(b.value, low, high);
    if constexpr (FIRST) {
        b.first[0] = REAL(-0.5) * t2 + t - REAL(0.5);
        b.first[1] = REAL(1.5) * t2 - 2 * t;
        b.first[2] = REAL(-1.5) * t2 + t + REAL(0.5);
        b.first[3] = REAL(0.5) * t2;
        foldBoundary<REAL>(b.first, low, high);
    }
    if constexpr (SECOND) {
        b.second[0] = 1 - t;
        b.second[1] = 3 * t - 2;
        b.second[2] = 1 - 3 * t;
        b.second[3] = t;
        foldBoundary<REAL>(b.second, low, high);
    }
}

// Bernstein polynomials of degree 7 (biseptic patches, Loop 2004 Section 2):
// B_i(t) = C(7,i) t^i (1-t)^(7-i); B_i' = 7 (B^6_(i-1) - B^6_i),
// B_i'' = 42 (B^5_(i-2) - 2 B^5_(i-1) + B^5_i), zero outside the index range.
template <class REAL, bool FIRST, bool SECOND>
inline void bernsteinBasis(Lanes<REAL> t, Basis<REAL, 8>& b) {
    static constexpr REAL binomial7[8] = {1, 7, 21, 35, 35, 21, 7, 1};
    static constexpr REAL binomial6[7] = {1, 6, 15, 20, 15, 6, 1};
    static constexpr REAL binomial5[6] = {1, 5, 10, 10, 5, 1};
    Lanes<REAL> power[8], complement[8];
    power[0] = t * 0 + 1;
    complement[0] = power[0];
    for (int k = 1; k < 8; ++k) {
        power[k] = power[k - 1] * t;
        complement[k] = complement[k - 1] * (1 - t);
    }
    for (int i = 0; i < 8; ++i) b.value[i] = binomial7[i] * power[i] * complement[7 - i];
    const Lanes<REAL> zero = t * 0;
    if constexpr (FIRST) {
        Lanes<REAL> lower[9];  // B^6_(i-1) at [i], zero at [0] and [8]
        lower[0] = lower[8] = zero;
        for (int i = 0; i < 7; ++i) lower[i + 1] = binomial6[i] * power[i] * complement[6 - i];
        for (int i = 0; i < 8; ++i) b.first[i] = 7 * (lower[i] - lower[i + 1]);
    }
    if constexpr (SECOND) {
        Lanes<REAL> lower[10];  // B^5_(i-2) at [i], zero at [0], [1], [8], [9]
        lower[0] = lower[1] = lower[8] = lower[9] = zero;
        for (int i = 0; i < 6; ++i) lower[i + 2] = binomial5[i] * power[i] * complement[5 - i];
        for (int i = 0; i < 8; ++i) b.second[i] = 42 * (lower[i] - 2 * lower[i + 1] + lower[i + 2]);
    }
}

// One point's x, y, z in the first three lanes of four: the contraction
// runs on these, one control point per load. The fourth lane is whatever
// follows z in the buffer and is never stored.
template <class REAL>
struct QuadOf {
    typedef REAL type __attribute__((vector_size(4 * sizeof(REAL)), aligned(4 * sizeof(REAL))));
};
template <class REAL>
using Quad = typename QuadOf<REAL>::type;

// A batch of up to kLanes points of one patch kind (D = 4: regular, B-spline
// basis; D = 8: biseptic, Bernstein basis). The parameters and 1D bases are
// computed across the batch (one lane per point); the contraction with the
// control points then runs point by point with x, y, z in the lanes, since
// each point has its own control points (gathering them into lanes across
// points cost more than the arithmetic).
template <class REAL, int D, bool FIRST, bool SECOND>
void evaluateBatch(const PatchEvaluation<REAL>& e, const int* points, int count) {
    constexpr int W = kLanes<REAL>;
    constexpr bool kBspline = D == 4;
    using V = Lanes<REAL>;
    const int* indices = e.table->GetPatchControlPoints();
    // The patch parameters per lane: the point's (s, t) and its patch's
    // Far::PatchParam bits gathered point by point, then unpacked (as
    // PatchParam's accessors do), Normalize and the derivative scale 2^depth
    // as vector arithmetic (powers of two: exact).
    REAL sOf[W], tOf[W];
    int bitsOf[W];
    const int* cvs[W];
    for (int l = 0; l < W; ++l) {
        // Unused lanes repeat the last point; they are not stored.
        const Osd::PatchCoord& coord = e.coords[points[std::min(l, count - 1)]];
        const far::PatchTable::Patch& patch = e.table->GetPatch(coord.handle.patchIndex);
        sOf[l] = static_cast<REAL>(coord.s);
        tOf[l] = static_cast<REAL>(coord.t);
        bitsOf[l] = static_cast<int>(patch.param.field1);
        cvs[l] = indices + patch.firstControlPoint;
    }
    V s, t;
    IntLanes<REAL> bits;
    __builtin_memcpy(&s, sOf, sizeof s);
    __builtin_memcpy(&t, tOf, sizeof t);
    __builtin_memcpy(&bits, bitsOf, sizeof bits);
    const IntLanes<REAL> depth = bits & 15, fraction = depth - ((bits >> 4) & 1);
    const IntLanes<REAL> boundary = kBspline ? (bits >> 7) & 31 : bits * 0;
    const IntLanes<REAL> u0 = (bits >> 22) & 1023, v0 = (bits >> 12) & 1023;
    const IntLanes<REAL> one = depth * 0 + 1;
    const V fractionInverse = __builtin_convertvector(one << fraction, V);
    s = s * fractionInverse - __builtin_convertvector(u0, V);
    t = t * fractionInverse - __builtin_convertvector(v0, V);
    const V scale = __builtin_convertvector(one << depth, V);
    const V lowV = __builtin_convertvector(boundary & 1, V), highU = __builtin_convertvector((boundary >> 1) & 1, V);
    const V highV = __builtin_convertvector((boundary >> 2) & 1, V), lowU = __builtin_convertvector((boundary >> 3) & 1, V);
    Basis<REAL, D> bu{}, bv{};
    if constexpr (kBspline) {
        bsplineBasis<REAL, FIRST, SECOND>(s, lowU, highU, bu);
        bsplineBasis<REAL, FIRST, SECOND>(t, lowV, highV, bv);
    } else {
        bernsteinBasis<REAL, FIRST, SECOND>(s, bu);
        bernsteinBasis<REAL, FIRST, SECOND>(t, bv);
    }
    // Derivatives with respect to ptex u, v: the weights times 2^depth (exact).
    for (int a = 0; a < D; ++a) {
        if constexpr (FIRST) {
            bu.first[a] *= scale;
            bv.first[a] *= scale;
        }
        if constexpr (SECOND) {
            bu.second[a] *= scale * scale;
            bv.second[a] *= scale * scale;
        }
    }

    // The addresses of the batch's control points, in a loop the compiler
    // vectorizes (index times stride; the buffer's last point, which has
    // nothing after it to load as the fourth lane, redirected to a copy), so
    // that each control point then costs one load of its address.
    const std::size_t lastPoint = static_cast<std::size_t>(e.table->GetNumControlPoints()) - 1;
    const REAL* const last = e.source + lastPoint * e.sourceStride;
    const REAL lastCopy[4] = {last[0], last[1], last[2], 0};
    const std::uintptr_t source = reinterpret_cast<std::uintptr_t>(e.source);
    const std::uintptr_t copy = reinterpret_cast<std::uintptr_t>(lastCopy);
    const std::uintptr_t pointBytes = static_cast<std::uintptr_t>(e.sourceStride) * sizeof(REAL);
    std::uintptr_t addresses[W][D * D];
    for (int l = 0; l < count; ++l)
        for (int k = 0; k < D * D; ++k) {
            const std::size_t index = static_cast<std::size_t>(cvs[l][k]);
            addresses[l][k] = index == lastPoint ? copy : source + index * pointBytes;
        }
    // The later points' control points are asked for now, while the first
    // ones are evaluated; one in four (a row's neighbours tend to share a
    // cache line) keeps the prefetches few.
    for (int l = 1; l < count; ++l)
        for (int k = 0; k < D * D; k += 4) __builtin_prefetch(reinterpret_cast<const void*>(addresses[l][k]));

    // Point by point, the separable contraction: rows[j][a] =
    // sum_b B^(j)_b(v) C_ab (j: the order of the v derivative), then the
    // outputs from the rows with the u weights. Control points are taken
    // relative to the patch's first one (the weights sum to 1, the
    // derivatives' to 0): the rounding is at the scale of the patch, not of
    // its place in the model.
    constexpr int kRows = SECOND ? 3 : FIRST ? 2 : 1;
    using Q = Quad<REAL>;
    for (int l = 0; l < count; ++l) {
        Q origin;
        __builtin_memcpy(&origin, reinterpret_cast<const REAL*>(addresses[l][0]), sizeof origin);
        Q rows[kRows][D] = {};
#pragma GCC unroll 8
        for (int a = 0; a < D; ++a)
#pragma GCC unroll 8
            for (int b = 0; b < D; ++b) {
                // Far orders a B-spline patch's 16 points 4 * (t index) +
                // (s index), the biseptic patches 8 * (u index) + (v index).
                Q c;
                __builtin_memcpy(&c, reinterpret_cast<const REAL*>(addresses[l][kBspline ? 4 * b + a : 8 * a + b]),
                                 sizeof c);
                c -= origin;
                rows[0][a] += bv.value[b][l] * c;
                if constexpr (FIRST) rows[1][a] += bv.first[b][l] * c;
                if constexpr (SECOND) rows[2][a] += bv.second[b][l] * c;
            }
        Q position = {}, du = {}, dv = {}, duu = {}, duv = {}, dvv = {};
        for (int a = 0; a < D; ++a) {
            position += bu.value[a][l] * rows[0][a];
            if constexpr (FIRST) {
                du += bu.first[a][l] * rows[0][a];
                dv += bu.value[a][l] * rows[1][a];
            }
            if constexpr (SECOND) {
                duu += bu.second[a][l] * rows[0][a];
                duv += bu.first[a][l] * rows[1][a];
                dvv += bu.value[a][l] * rows[2][a];
            }
        }
        position += origin;  // last: one rounding at the model's scale
        const std::size_t point = static_cast<std::size_t>(points[l]);
        const auto store = [&](int o, const Q& value) {
            if (e.outputs[o]) __builtin_memcpy(e.outputs[o] + point * e.strides[o], &value, 3 * sizeof(REAL));
        };
        store(0, position);
        if constexpr (FIRST) {
            store(1, du);
            store(2, dv);
        }
        if constexpr (SECOND) {
            store(3, duu);
            store(4, duv);
            store(5, dvv);
        }
    }
}

// Points [begin, end) in batches per patch kind; Gregory patches one by one
// on the scalar path.
template <class REAL, bool FIRST, bool SECOND>
bool evaluateBatches(const PatchEvaluation<REAL>& e, int begin, int end) {
    constexpr int W = kLanes<REAL>;
    const far::PatchTable& table = *e.table;
    const int numPatches = table.GetNumPatchesTotal();
    const int* indices = table.GetPatchControlPoints();
    int regular[W], biseptic[W], numRegular = 0, numBiseptic = 0;
    const auto patchOf = [&](int i) { return e.coords[i].handle.patchIndex; };
    for (int i = begin; i < end; ++i) {
        // Points wait on memory, sorted ones too: ask for the patch record
        // 32 points ahead and its control point indices 16 ahead (the
        // record arrived).
        if (i + 32 < end && static_cast<unsigned>(patchOf(i + 32)) < static_cast<unsigned>(numPatches))
            __builtin_prefetch(&table.GetPatch(patchOf(i + 32)));
        if (i + 16 < end && static_cast<unsigned>(patchOf(i + 16)) < static_cast<unsigned>(numPatches)) {
            const far::PatchTable::Patch& ahead = table.GetPatch(patchOf(i + 16));
            __builtin_prefetch(indices + ahead.firstControlPoint);
            __builtin_prefetch(indices + ahead.firstControlPoint + ahead.numControlPoints - 1);
        }
        const int patch = patchOf(i);
        if (patch < 0 || patch >= numPatches) return false;
        switch (table.GetPatch(patch).kind) {
            case far::PatchKind::Regular:
                regular[numRegular++] = i;
                if (numRegular == W) {
                    evaluateBatch<REAL, 4, FIRST, SECOND>(e, regular, W);
                    numRegular = 0;
                }
                break;
            case far::PatchKind::Biseptic:
                biseptic[numBiseptic++] = i;
                if (numBiseptic == W) {
                    evaluateBatch<REAL, 8, FIRST, SECOND>(e, biseptic, W);
                    numBiseptic = 0;
                }
                break;
            case far::PatchKind::Gregory:
            case far::PatchKind::BisepticModes: {
                REAL* outputs[6];
                for (int o = 0; o < 6; ++o)
                    outputs[o] = e.outputs[o] ? e.outputs[o] + static_cast<std::size_t>(i) * e.strides[o] : nullptr;
                const Osd::BufferDescriptor source(0, 3, e.sourceStride);
                Osd::BufferDescriptor d[6];
                for (int o = 0; o < 6; ++o) d[o] = Osd::BufferDescriptor(0, 3, e.strides[o]);
                CpuEvaluator::EvalPatches<REAL>(e.source, source, outputs[0], d[0], outputs[1], d[1], outputs[2], d[2],
                                                outputs[3], d[3], outputs[4], d[4], outputs[5], d[5], 1, e.coords + i,
                                                table);
                break;
            }
        }
    }
    if (numRegular > 0) evaluateBatch<REAL, 4, FIRST, SECOND>(e, regular, numRegular);
    if (numBiseptic > 0) evaluateBatch<REAL, 8, FIRST, SECOND>(e, biseptic, numBiseptic);
    return true;
}

// Second derivatives need the first ones' rows (duv), so they come together.
template <class REAL>
bool evaluateRangeOf(const PatchEvaluation<REAL>& e, int begin, int end) {
    const bool first = e.outputs[1] || e.outputs[2], second = e.outputs[3] || e.outputs[4] || e.outputs[5];
    if (second) return evaluateBatches<REAL, true, true>(e, begin, end);
    return first ? evaluateBatches<REAL, true, false>(e, begin, end) : evaluateBatches<REAL, false, false>(e, begin, end);
}

OSDG2_VECTOR_CLONES bool evaluateRangeFloat(const PatchEvaluation<float>& e, int begin, int end) {
    return evaluateRangeOf<float>(e, begin, end);
}
OSDG2_VECTOR_CLONES bool evaluateRangeDouble(const PatchEvaluation<double>& e, int begin, int end) {
    return evaluateRangeOf<double>(e, begin, end);
}

}  // namespace

template <class REAL>
bool preparePatchEvaluation(const REAL* src, const Osd::BufferDescriptor& srcDesc, REAL* const outputs[6],
                            const Osd::BufferDescriptor* const descriptors[6], int numPatchCoords,
                            const Osd::PatchCoord* patchCoords, const far::PatchTable& table,
                            PatchEvaluation<REAL>& e) {
    const int length = srcDesc.length;
    if (length <= 0 || numPatchCoords < 0) return false;
    for (int o = 0; o < 6; ++o)
        if (outputs[o] && descriptors[o]->length != length) return false;
    e.source = src + srcDesc.offset;
    e.sourceStride = srcDesc.stride;
    e.length = length;
    for (int o = 0; o < 6; ++o) {
        e.outputs[o] = outputs[o] ? outputs[o] + descriptors[o]->offset : nullptr;
        e.strides[o] = descriptors[o]->stride;
    }
    e.coords = patchCoords;
    e.numCoords = numPatchCoords;
    e.table = &table;
    return true;
}

template <class REAL>
bool evaluatePatchRange(const PatchEvaluation<REAL>& e, int begin, int end) {
    if (begin >= end) return true;
    if (e.length != 3) {
        // Any other length: the scalar path on the range.
        REAL* outputs[6];
        Osd::BufferDescriptor d[6];
        for (int o = 0; o < 6; ++o) {
            outputs[o] = e.outputs[o] ? e.outputs[o] + static_cast<std::size_t>(begin) * e.strides[o] : nullptr;
            d[o] = Osd::BufferDescriptor(0, e.length, e.strides[o]);
        }
        return CpuEvaluator::EvalPatches<REAL>(e.source, Osd::BufferDescriptor(0, e.length, e.sourceStride),
                                               outputs[0], d[0], outputs[1], d[1], outputs[2], d[2], outputs[3], d[3],
                                               outputs[4], d[4], outputs[5], d[5], end - begin, e.coords + begin,
                                               *e.table);
    }
    if constexpr (std::is_same_v<REAL, float>)
        return evaluateRangeFloat(e, begin, end);
    else
        return evaluateRangeDouble(e, begin, end);
}

#define OSDG2_INSTANTIATE(REAL)                                                                                  \
    template bool preparePatchEvaluation<REAL>(const REAL*, const Osd::BufferDescriptor&, REAL* const[6],        \
                                               const Osd::BufferDescriptor* const[6], int, const Osd::PatchCoord*, \
                                               const far::PatchTable&, PatchEvaluation<REAL>&);                  \
    template bool evaluatePatchRange<REAL>(const PatchEvaluation<REAL>&, int, int);
OSDG2_INSTANTIATE(float)
OSDG2_INSTANTIATE(double)
#undef OSDG2_INSTANTIATE

}  // namespace detail

template <class REAL>
bool SimdEvaluator::EvalStencils(const REAL* src, const Osd::BufferDescriptor& srcDesc, REAL* dst,
                                 const Osd::BufferDescriptor& dstDesc, const far::StencilTable& stencils) {
    return CpuEvaluator::EvalStencils<REAL>(src, srcDesc, dst, dstDesc, stencils);
}

template <class REAL>
bool SimdEvaluator::EvalPatches(const REAL* src, const Osd::BufferDescriptor& srcDesc, REAL* dst,
                                const Osd::BufferDescriptor& dstDesc, REAL* du, const Osd::BufferDescriptor& duDesc,
                                REAL* dv, const Osd::BufferDescriptor& dvDesc, REAL* duu,
                                const Osd::BufferDescriptor& duuDesc, REAL* duv, const Osd::BufferDescriptor& duvDesc,
                                REAL* dvv, const Osd::BufferDescriptor& dvvDesc, int numPatchCoords,
                                const Osd::PatchCoord* patchCoords, const far::PatchTable& table) {
    REAL* const outputs[6] = {dst, du, dv, duu, duv, dvv};
    const Osd::BufferDescriptor* const descriptors[6] = {&dstDesc, &duDesc, &dvDesc, &duuDesc, &duvDesc, &dvvDesc};
    detail::PatchEvaluation<REAL> evaluation;
    if (!detail::preparePatchEvaluation<REAL>(src, srcDesc, outputs, descriptors, numPatchCoords, patchCoords, table,
                                              evaluation))
        return false;
    return detail::evaluatePatchRange<REAL>(evaluation, 0, numPatchCoords);
}

#define OSDG2_INSTANTIATE(REAL)                                                                                \
    template bool SimdEvaluator::EvalStencils<REAL>(const REAL*, const Osd::BufferDescriptor&, REAL*,          \
                                                    const Osd::BufferDescriptor&, const far::StencilTable&);   \
    template bool SimdEvaluator::EvalPatches<REAL>(                                                            \
        const REAL*, const Osd::BufferDescriptor&, REAL*, const Osd::BufferDescriptor&, REAL*,                 \
        const Osd::BufferDescriptor&, REAL*, const Osd::BufferDescriptor&, REAL*, const Osd::BufferDescriptor&, \
        REAL*, const Osd::BufferDescriptor&, REAL*, const Osd::BufferDescriptor&, int, const Osd::PatchCoord*, \
        const far::PatchTable&);
OSDG2_INSTANTIATE(float)
OSDG2_INSTANTIATE(double)
#undef OSDG2_INSTANTIATE

}  // namespace osdg2::osd
