#include "osdg2/osd/cpu_evaluator.h"

#include "evaluator_ranges.h"

#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstdint>
#include <stdexcept>
#include <string>
#include <utility>
#include <type_traits>
#include <unordered_map>
#include <vector>

namespace osdg2::osd {

namespace Osd = OpenSubdiv::Osd;

void requireFits(long long elements, const Osd::BufferDescriptor& desc, int count, const char* what) {
    const long long needed =
        count > 0 ? desc.offset + static_cast<long long>(count - 1) * desc.stride + desc.length : desc.offset;
    if (desc.offset < 0 || desc.stride < desc.length || needed > elements)
        throw std::invalid_argument(std::string(what) + " (offset " + std::to_string(desc.offset) + ", length " +
                                    std::to_string(desc.length) + ", stride " + std::to_string(desc.stride) +
                                    ") does not fit: " + std::to_string(count) + " points need " +
                                    std::to_string(needed) + " values, the buffer holds " + std::to_string(elements));
}

namespace detail {


// The element range [first, last) a buffer region of `count` points spans.
template <class REAL>
std::pair<std::uintptr_t, std::uintptr_t> spanOf(const REAL* base, const Osd::BufferDescriptor& desc, int count) {
    const std::uintptr_t first = reinterpret_cast<std::uintptr_t>(base + desc.offset);
    const std::size_t elements = count > 0 ? static_cast<std::size_t>(count - 1) * desc.stride + desc.length : 0;
    return {first, first + elements * sizeof(REAL)};
}

// A destination in the source's buffer must put each stencil on its own
// control point (that buffer is then the control point buffer); anything
// else would overwrite base vertices or leave points where no patch reads them.
template <class REAL>
void checkStencilLayout(const REAL* src, const Osd::BufferDescriptor& srcDesc, const REAL* dst,
                        const Osd::BufferDescriptor& dstDesc, const far::StencilTable& stencils) {
    if (srcDesc.offset < 0 || dstDesc.offset < 0 || srcDesc.stride < srcDesc.length || dstDesc.stride < dstDesc.length)
        throw std::invalid_argument("EvalStencils: a buffer descriptor has a negative offset or a stride below its length");
    if constexpr (std::is_same_v<REAL, float>)
        if (stencils.weightsFloat.size() != stencils.weights.size())
            throw std::invalid_argument(
                "EvalStencils<float>: the stencil table has no float weights (a double-only table, such as "
                "buildExportTable's): evaluate it in double, or fill its weightsFloat");
    if ((stencils.numLocalPoints > 0 || stencils.caps.GetNumPoints() > 0) && stencils.FirstControlPoint() != 0)
        throw std::invalid_argument("EvalStencils: a two-stage table must start with the base vertices' identity rows");
    const auto [srcFirst, srcLast] = spanOf(src, srcDesc, stencils.numBaseVertices);
    const auto [dstFirst, dstLast] = spanOf(dst, dstDesc, stencils.GetNumControlPoints());
    // One buffer: the same base pointer (OpenSubdiv's calls pass the buffer
    // and put the offsets in the descriptors), or overlapping ranges.
    const bool oneBuffer = src == dst || (dstFirst < srcLast && srcFirst < dstLast);
    if (!oneBuffer) return;
    const int firstPoint = stencils.FirstControlPoint();
    const std::uintptr_t expected =
        srcFirst + static_cast<std::size_t>(firstPoint) * srcDesc.stride * sizeof(REAL);
    if (dstFirst == expected && dstDesc.stride == srcDesc.stride) return;
    // The destination's offset counted from the source buffer's start.
    const long long offsetGiven =
        dstDesc.offset + (static_cast<long long>(reinterpret_cast<std::uintptr_t>(dst)) -
                          static_cast<long long>(reinterpret_cast<std::uintptr_t>(src))) /
                             static_cast<long long>(sizeof(REAL));
    throw std::invalid_argument(
        "EvalStencils: the destination (offset " + std::to_string(offsetGiven) + ", stride " +
        std::to_string(dstDesc.stride) + " in the source buffer) does not fit the table's layout: stencil 0 is control point " +
        std::to_string(firstPoint) +
        (stencils.numCopies > 0 ? " (the table starts with identity rows for the " +
                                      std::to_string(stencils.numCopies) + " base vertices)"
                                : std::string(" (the first point after the base vertices)")) +
        ", so in the source buffer the destination must start at offset " +
        std::to_string(srcDesc.offset + static_cast<long long>(firstPoint) * srcDesc.stride) + " with stride " +
        std::to_string(srcDesc.stride) + "; or write to a separate buffer");
}

template void checkStencilLayout<float>(const float*, const Osd::BufferDescriptor&, const float*,
                                        const Osd::BufferDescriptor&, const far::StencilTable&);
template void checkStencilLayout<double>(const double*, const Osd::BufferDescriptor&, const double*,
                                         const Osd::BufferDescriptor&, const far::StencilTable&);

template <class REAL>
void evaluateStencilRange(const REAL* src, int srcStride, REAL* dst, int dstStride, int length,
                          const far::StencilTable& stencils, int begin, int end) {
    const REAL* weights = nullptr;  // float weights for float buffers
    if constexpr (std::is_same_v<REAL, float>)
        weights = stencils.weightsFloat.data();
    else
        weights = stencils.weights.data();
    const int* sizes = stencils.sizes.data();
    const int* offsets = stencils.offsets.data();
    const int* indices = stencils.indices.data();
    // Identity stencils (the base vertices themselves): a copy, exact; one
    // block copy for packed buffers (on a large cage it is a third of the update).
    // In place (dst == src) they are the base vertices already.
    const int copyEnd = std::min(end, stencils.numCopies);
    if (begin < copyEnd && src != dst) {
        if (srcStride == length && dstStride == length) {
            std::copy(src + static_cast<std::size_t>(begin) * length, src + static_cast<std::size_t>(copyEnd) * length,
                      dst + static_cast<std::size_t>(begin) * length);
        } else {
            for (int s = begin; s < copyEnd; ++s) {
                const REAL* in = src + static_cast<std::size_t>(s) * srcStride;
                REAL* out = dst + static_cast<std::size_t>(s) * dstStride;
                for (int c = 0; c < length; ++c) out[c] = in[c];
            }
        }
    }
    const int firstLocal = stencils.FirstLocalPoint();
    const int sumBegin = std::max(begin, stencils.numCopies), sumEnd = std::min(end, firstLocal);
    if (length == 3) {
        // The general loop's order of summation, in registers: identical results.
        for (int s = sumBegin; s < sumEnd; ++s) {
            REAL x = 0, y = 0, z = 0;
            for (int k = offsets[s], stop = offsets[s] + sizes[s]; k < stop; ++k) {
                const REAL weight = weights[k];
                const REAL* in = src + static_cast<std::size_t>(indices[k]) * srcStride;
                x += weight * in[0];
                y += weight * in[1];
                z += weight * in[2];
            }
            REAL* out = dst + static_cast<std::size_t>(s) * dstStride;
            out[0] = x;
            out[1] = y;
            out[2] = z;
        }
    } else {
        for (int s = sumBegin; s < sumEnd; ++s) {
            REAL* out = dst + static_cast<std::size_t>(s) * dstStride;
            for (int c = 0; c < length; ++c) out[c] = 0;
            for (int k = offsets[s]; k < offsets[s] + sizes[s]; ++k) {
                const REAL weight = weights[k];
                const REAL* in = src + static_cast<std::size_t>(indices[k]) * srcStride;
                for (int c = 0; c < length; ++c) out[c] += weight * in[c];
            }
        }
    }
    // Local points from the control points just written, relative to the
    // row's first one (the rows are affine): the rounding stays at the scale
    // of the cap, so its curvature survives evaluation far from the origin.
    for (int s = std::max(begin, firstLocal); s < end; ++s) {
        REAL* out = dst + static_cast<std::size_t>(s) * dstStride;
        if (sizes[s] == 0) {
            for (int c = 0; c < length; ++c) out[c] = 0;
            continue;
        }
        const REAL* first = dst + static_cast<std::size_t>(indices[offsets[s]]) * dstStride;
        for (int c = 0; c < length; ++c) {
            REAL sum = 0;
            for (int k = offsets[s]; k < offsets[s] + sizes[s]; ++k)
                sum += weights[k] * (dst[static_cast<std::size_t>(indices[k]) * dstStride + c] - first[c]);
            out[c] = first[c] + sum;
        }
    }
}

template void evaluateStencilRange<float>(const float*, int, float*, int, int, const far::StencilTable&, int, int);
template void evaluateStencilRange<double>(const double*, int, double*, int, int, const far::StencilTable&, int, int);

// The interior caps [begin, end) from their 2-rings, written by the stages
// before: per cap and component, the 2-ring gathered, SpectralCap's
// transforms, and the cap's points picked from its n patches.
// Low-pass caps (Section 11): per cap and component, the mode patches and the
// filtered 2-ring, the cap's points in that order.
template <class REAL>
void evaluateLowPassCapRange(REAL* dst, int dstStride, int length, const far::SpectralCaps& caps, int begin,
                             int end) {
    stencil::SpectralCap::Workspace workspace;
    std::vector<REAL> ring, modes, filtered;
    for (int cap = begin; cap < end; ++cap) {
        const stencil::SpectralCap& table = *caps.tables[caps.tableOf[cap]];
        const int* ringPoints = caps.ringPoints.data() + caps.ringOffsets[cap];
        const int columns = caps.ringOffsets[cap + 1] - caps.ringOffsets[cap];
        const int modePoints = 64 * (2 * stencil::keptModes(table.valence(), caps.lowPassModes) + 1);
        ring.resize(columns);
        filtered.resize(columns);
        modes.resize(modePoints);
        REAL* out = dst + static_cast<std::size_t>(caps.firstPoint + caps.pointOffsets[cap]) * dstStride;
        for (int c = 0; c < length; ++c) {
            for (int column = 0; column < columns; ++column)
                ring[column] = dst[static_cast<std::size_t>(ringPoints[column]) * dstStride + c];
            table.evaluateLowPass(ring.data(), 1, caps.lowPassModes, modes.data(), filtered.data(), workspace);
            for (int i = 0; i < modePoints; ++i) out[static_cast<std::size_t>(i) * dstStride + c] = modes[i];
            for (int column = 1; column < columns; ++column)
                out[static_cast<std::size_t>(modePoints + column - 1) * dstStride + c] = filtered[column];
        }
    }
}

template <class REAL>
void evaluateSpectralCapRange(REAL* dst, int dstStride, int length, const far::SpectralCaps& caps, int begin,
                              int end) {
    stencil::SpectralCap::Workspace workspace;
    std::vector<REAL> ring, patches;
    if (caps.lowPassModes >= 0) return evaluateLowPassCapRange(dst, dstStride, length, caps, begin, end);
    for (int cap = begin; cap < end; ++cap) {
        const stencil::SpectralCap& table = *caps.tables[caps.tableOf[cap]];
        const int* ringPoints = caps.ringPoints.data() + caps.ringOffsets[cap];
        const int columns = caps.ringOffsets[cap + 1] - caps.ringOffsets[cap];
        ring.resize(columns);
        patches.resize(64 * static_cast<std::size_t>(table.valence()));
        for (int c = 0; c < length; ++c) {
            for (int column = 0; column < columns; ++column)
                ring[column] = dst[static_cast<std::size_t>(ringPoints[column]) * dstStride + c];
            table.evaluate(ring.data(), 1, patches.data(), workspace);
            for (int i = caps.pointOffsets[cap]; i < caps.pointOffsets[cap + 1]; ++i)
                dst[static_cast<std::size_t>(caps.firstPoint + i) * dstStride + c] = patches[caps.sources[i]];
        }
    }
}

template void evaluateSpectralCapRange<float>(float*, int, int, const far::SpectralCaps&, int, int);
template void evaluateSpectralCapRange<double>(double*, int, int, const far::SpectralCaps&, int, int);

namespace {
// Chunks of rows or points per scheduling step: small enough to balance two
// cores when one is shared, large enough that sorted points stay together.
constexpr std::size_t kGrain = 4096;
}  // namespace

template <class REAL>
bool evalStencilsInParallel(ParallelFor parallelFor, const REAL* src, const Osd::BufferDescriptor& srcDesc, REAL* dst,
                            const Osd::BufferDescriptor& dstDesc, const far::StencilTable& stencils) {
    if (srcDesc.length != dstDesc.length || srcDesc.length <= 0) return false;
    checkStencilLayout(src, srcDesc, dst, dstDesc, stencils);
    // Two stages: the rows over the base cage, then the local points over them.
    const int stages[3] = {0, stencils.FirstLocalPoint(), stencils.GetNumStencils()};
    for (int stage = 0; stage < 2; ++stage) {
        const int first = stages[stage];
        parallelFor(static_cast<std::size_t>(stages[stage + 1] - first), kGrain, [&](std::size_t begin, std::size_t end) {
            evaluateStencilRange<REAL>(src + srcDesc.offset, srcDesc.stride, dst + dstDesc.offset, dstDesc.stride,
                                       srcDesc.length, stencils, first + static_cast<int>(begin),
                                       first + static_cast<int>(end));
        });
    }
    // Then the spectral caps, a cap per task.
    parallelFor(static_cast<std::size_t>(stencils.caps.GetNumCaps()), 1, [&](std::size_t begin, std::size_t end) {
        evaluateSpectralCapRange<REAL>(dst + dstDesc.offset, dstDesc.stride, dstDesc.length, stencils.caps,
                                       static_cast<int>(begin), static_cast<int>(end));
    });
    return true;
}

template <class REAL>
bool evalPatchesInParallel(ParallelFor parallelFor, const REAL* src, const Osd::BufferDescriptor& srcDesc,
                           REAL* const outputs[6], const Osd::BufferDescriptor* const descriptors[6],
                           int numPatchCoords, const Osd::PatchCoord* patchCoords, const far::PatchTable& table) {
    PatchEvaluation<REAL> evaluation;
    if (!preparePatchEvaluation<REAL>(src, srcDesc, outputs, descriptors, numPatchCoords, patchCoords, table,
                                      evaluation))
        return false;
    std::atomic<bool> ok{true};
    parallelFor(static_cast<std::size_t>(numPatchCoords), kGrain, [&](std::size_t begin, std::size_t end) {
        if (!evaluatePatchRange<REAL>(evaluation, static_cast<int>(begin), static_cast<int>(end))) ok = false;
    });
    return ok;
}

#define OSDG2_INSTANTIATE(REAL)                                                                                    \
    template bool evalStencilsInParallel<REAL>(ParallelFor, const REAL*, const Osd::BufferDescriptor&, REAL*,      \
                                               const Osd::BufferDescriptor&, const far::StencilTable&);            \
    template bool evalPatchesInParallel<REAL>(ParallelFor, const REAL*, const Osd::BufferDescriptor&, REAL* const[6], \
                                              const Osd::BufferDescriptor* const[6], int, const Osd::PatchCoord*,  \
                                              const far::PatchTable&);
OSDG2_INSTANTIATE(float)
OSDG2_INSTANTIATE(double)
#undef OSDG2_INSTANTIATE

}  // namespace detail

template <class REAL>
bool CpuEvaluator::EvalStencils(const REAL* src, const Osd::BufferDescriptor& srcDesc, REAL* dst,
                                const Osd::BufferDescriptor& dstDesc, const far::StencilTable& stencils) {
    if (srcDesc.length != dstDesc.length || srcDesc.length <= 0) return false;
    detail::checkStencilLayout(src, srcDesc, dst, dstDesc, stencils);
    detail::evaluateStencilRange<REAL>(src + srcDesc.offset, srcDesc.stride, dst + dstDesc.offset, dstDesc.stride,
                                       srcDesc.length, stencils, 0, stencils.GetNumStencils());
    detail::evaluateSpectralCapRange<REAL>(dst + dstDesc.offset, dstDesc.stride, dstDesc.length, stencils.caps, 0,
                                           stencils.caps.GetNumCaps());
    return true;
}

template <class REAL>
bool CpuEvaluator::EvalPatches(const REAL* src, const Osd::BufferDescriptor& srcDesc, REAL* dst,
                               const Osd::BufferDescriptor& dstDesc, REAL* du, const Osd::BufferDescriptor& duDesc,
                               REAL* dv, const Osd::BufferDescriptor& dvDesc, REAL* duu,
                               const Osd::BufferDescriptor& duuDesc, REAL* duv, const Osd::BufferDescriptor& duvDesc,
                               REAL* dvv, const Osd::BufferDescriptor& dvvDesc, int numPatchCoords,
                               const Osd::PatchCoord* patchCoords, const far::PatchTable& table) {
    const int length = srcDesc.length;
    if (length <= 0 || (dst && dstDesc.length != length)) return false;
    REAL* outputs[6] = {dst, du, dv, duu, duv, dvv};
    const Osd::BufferDescriptor* descriptors[6] = {&dstDesc, &duDesc, &dvDesc, &duuDesc, &duvDesc, &dvvDesc};
    for (int o = 0; o < 6; ++o)
        if (outputs[o] && descriptors[o]->length != length) return false;
    // One weight buffer per call (not per point). Far's EvaluateBasis fills
    // first derivatives only when both are asked for, and second derivatives
    // only all three together, so request the whole group of any output.
    // Mode patches (low-pass tables) take 64 (2K+1) weights per output.
    // (allocated only then: the SIMD evaluator calls this point by point for Gregory patches).
    const int maxPoints = std::max(64, table.GetMaxNumControlPoints());
    REAL fixed[6 * 64] = {};
    std::vector<REAL> large(maxPoints > 64 ? 6 * static_cast<std::size_t>(maxPoints) : 0);
    REAL* weights = maxPoints > 64 ? large.data() : fixed;
    REAL* w[6];
    const bool first = du || dv, second = duu || duv || dvv;
    for (int o = 0; o < 6; ++o)
        w[o] = (o == 0 ? dst != nullptr : o < 3 ? first : second) ? weights + maxPoints * o : nullptr;
    int active[6], numActive = 0;
    for (int o = 0; o < 6; ++o)
        if (outputs[o]) active[numActive++] = o;
    const int* indices = table.GetPatchControlPoints();
    const REAL* source = src + srcDesc.offset;
    for (int i = 0; i < numPatchCoords; ++i) {
        const Osd::PatchCoord& coord = patchCoords[i];
        const int patchIndex = coord.handle.patchIndex;
        if (patchIndex < 0 || patchIndex >= table.GetNumPatchesTotal()) return false;
        // Unsorted points are bound by memory latency: ask for the patch
        // records a few points ahead, and the control point indices of the
        // next point (its record was requested earlier).
        if (i + 8 < numPatchCoords) {
            const int ahead = patchCoords[i + 8].handle.patchIndex;
            if (ahead >= 0 && ahead < table.GetNumPatchesTotal()) __builtin_prefetch(&table.GetPatch(ahead));
        }
        if (i + 2 < numPatchCoords) {
            const int next = patchCoords[i + 2].handle.patchIndex;
            if (next >= 0 && next < table.GetNumPatchesTotal()) {
                const far::PatchTable::Patch& nextPatch = table.GetPatch(next);
                __builtin_prefetch(indices + nextPatch.firstControlPoint);
                __builtin_prefetch(indices + nextPatch.firstControlPoint + nextPatch.numControlPoints - 1);
            }
        }
        const far::PatchTable::Patch& patch = table.GetPatch(patchIndex);
        table.EvaluateBasis<REAL>(patchIndex, static_cast<REAL>(coord.s), static_cast<REAL>(coord.t), w[0], w[1],
                                  w[2], w[3], w[4], w[5]);
        const int* cvs = indices + patch.firstControlPoint;
        if (length == 3) {
            // Every output sums over k in the same order as the general loop
            // below, so both give identical results; this one reads each
            // control point once for all outputs.
            REAL sum[6][3] = {};
            for (int k = 0; k < patch.numControlPoints; ++k) {
                const REAL* in = source + static_cast<std::size_t>(cvs[k]) * srcDesc.stride;
                const REAL x = in[0], y = in[1], z = in[2];
                for (int a = 0; a < numActive; ++a) {
                    const int o = active[a];
                    const REAL weight = w[o][k];
                    sum[o][0] += weight * x;
                    sum[o][1] += weight * y;
                    sum[o][2] += weight * z;
                }
            }
            for (int a = 0; a < numActive; ++a) {
                const int o = active[a];
                REAL* out = outputs[o] + descriptors[o]->offset + static_cast<std::size_t>(i) * descriptors[o]->stride;
                out[0] = sum[o][0];
                out[1] = sum[o][1];
                out[2] = sum[o][2];
            }
            continue;
        }
        for (int a = 0; a < numActive; ++a) {
            const int o = active[a];
            REAL* out = outputs[o] + descriptors[o]->offset + static_cast<std::size_t>(i) * descriptors[o]->stride;
            for (int c = 0; c < length; ++c) out[c] = 0;
            for (int k = 0; k < patch.numControlPoints; ++k) {
                const REAL* in = source + static_cast<std::size_t>(cvs[k]) * srcDesc.stride;
                for (int c = 0; c < length; ++c) out[c] += w[o][k] * in[c];
            }
        }
    }
    return true;
}

template <class REAL>
bool CpuEvaluator::EvalPatchesFaceVarying(const REAL* src, const Osd::BufferDescriptor& srcDesc, REAL* dst,
                                          const Osd::BufferDescriptor& dstDesc, REAL* du,
                                          const Osd::BufferDescriptor& duDesc, REAL* dv,
                                          const Osd::BufferDescriptor& dvDesc, int numPatchCoords,
                                          const Osd::PatchCoord* patchCoords, const far::PatchTable& table,
                                          int fvarChannel) {
    if (fvarChannel < 0 || fvarChannel >= table.GetNumFVarChannels())
        throw std::invalid_argument("EvalPatchesFaceVarying: channel " + std::to_string(fvarChannel) + " of " +
                                    std::to_string(table.GetNumFVarChannels()) +
                                    " (build the table with Options::generateFVarTables)");
    const int length = srcDesc.length;
    REAL* outputs[3] = {dst, du, dv};
    const Osd::BufferDescriptor* descriptors[3] = {&dstDesc, &duDesc, &dvDesc};
    if (length <= 0) return false;
    for (int o = 0; o < 3; ++o)
        if (outputs[o] && descriptors[o]->length != length) return false;
    // Far fills first derivatives only when both are asked for.
    REAL weights[3][20] = {};
    const bool first = du || dv;
    for (int i = 0; i < numPatchCoords; ++i) {
        const Osd::PatchCoord& coord = patchCoords[i];
        if (coord.handle.patchIndex < 0 || coord.handle.patchIndex >= table.GetNumPatchesTotal()) return false;
        const OpenSubdiv::Far::ConstIndexArray values = table.GetPatchFVarValues(coord.handle, fvarChannel);
        if (values.size() > 20) return false;
        table.EvaluateBasisFaceVarying<REAL>(coord.handle, static_cast<REAL>(coord.s), static_cast<REAL>(coord.t),
                                             weights[0], first ? weights[1] : nullptr, first ? weights[2] : nullptr,
                                             nullptr, nullptr, nullptr, fvarChannel);
        for (int o = 0; o < 3; ++o) {
            if (!outputs[o]) continue;
            REAL* out = outputs[o] + descriptors[o]->offset + static_cast<std::size_t>(i) * descriptors[o]->stride;
            for (int c = 0; c < length; ++c) out[c] = 0;
            for (int k = 0; k < values.size(); ++k) {
                const REAL* in = src + srcDesc.offset + static_cast<std::size_t>(values[k]) * srcDesc.stride;
                for (int c = 0; c < length; ++c) out[c] += weights[o][k] * in[c];
            }
        }
    }
    return true;
}

#define OSDG2_INSTANTIATE(REAL)                                                                              \
    template bool CpuEvaluator::EvalStencils<REAL>(const REAL*, const Osd::BufferDescriptor&, REAL*,         \
                                                   const Osd::BufferDescriptor&, const far::StencilTable&); \
    template bool CpuEvaluator::EvalPatches<REAL>(                                                           \
        const REAL*, const Osd::BufferDescriptor&, REAL*, const Osd::BufferDescriptor&, REAL*,               \
        const Osd::BufferDescriptor&, REAL*, const Osd::BufferDescriptor&, REAL*, const Osd::BufferDescriptor&, \
        REAL*, const Osd::BufferDescriptor&, REAL*, const Osd::BufferDescriptor&, int, const Osd::PatchCoord*, \
        const far::PatchTable&);                                                                        \
    template bool CpuEvaluator::EvalPatchesFaceVarying<REAL>(                                                \
        const REAL*, const Osd::BufferDescriptor&, REAL*, const Osd::BufferDescriptor&, REAL*,               \
        const Osd::BufferDescriptor&, REAL*, const Osd::BufferDescriptor&, int, const Osd::PatchCoord*,       \
        const far::PatchTable&, int);
OSDG2_INSTANTIATE(float)
OSDG2_INSTANTIATE(double)
#undef OSDG2_INSTANTIATE

Curvature curvatureValuesOf(const LimitSample& sample) {
    Curvature result;
    const Eigen::Vector3d cross = sample.du.cross(sample.dv);
    result.normal = cross.normalized();
    const double e = sample.du.dot(sample.du), f = sample.du.dot(sample.dv), g = sample.dv.dot(sample.dv);
    const double l = result.normal.dot(sample.duu), m = result.normal.dot(sample.duv), n = result.normal.dot(sample.dvv);
    const double det = e * g - f * f;
    result.gaussian = (l * n - m * m) / det;
    result.mean = (e * n - 2 * f * m + g * l) / (2 * det);
    const double root = std::sqrt(std::max(0.0, result.mean * result.mean - result.gaussian));
    result.kMax = result.mean + root;
    result.kMin = result.mean - root;
    result.directionMax.setZero();
    result.directionMin.setZero();
    return result;
}

Curvature curvatureOf(const LimitSample& sample) {
    Curvature result = curvatureValuesOf(sample);
    const double e = sample.du.dot(sample.du), f = sample.du.dot(sample.dv), g = sample.dv.dot(sample.dv);
    const double l = result.normal.dot(sample.duu), m = result.normal.dot(sample.duv), n = result.normal.dot(sample.dvv);
    // Principal directions: eigenvectors of the shape operator I^-1 II in (du, dv).
    Eigen::Matrix2d first, second;
    first << e, f, f, g;
    second << l, m, m, n;
    Eigen::EigenSolver<Eigen::Matrix2d> solver(first.inverse() * second);
    int maxIndex = solver.eigenvalues()(0).real() >= solver.eigenvalues()(1).real() ? 0 : 1;
    auto direction = [&](int index) {
        const Eigen::Vector2d a = solver.eigenvectors().col(index).real();
        return Eigen::Vector3d((a.x() * sample.du + a.y() * sample.dv).normalized());
    };
    result.directionMax = direction(maxIndex);
    result.directionMin = direction(1 - maxIndex);
    return result;
}

std::vector<Eigen::Vector3d> controlPoints(const far::PatchTable& table,
                                           const std::vector<Eigen::Vector3d>& basePositions) {
    std::vector<Eigen::Vector3d> points(table.GetNumControlPoints());
    const Osd::BufferDescriptor desc(0, 3, 3);
    CpuEvaluator::EvalStencils<double>(basePositions.front().data(), desc, points.front().data(), desc,
                                       table.GetControlPointStencilTable());
    return points;
}

LimitSample evaluatePatch(const far::PatchTable& table, int patch, const Eigen::Vector3d* patchPoints, double u,
                          double v) {
    // Osd::PatchCoord holds float parameters; this path keeps (u, v) in double.
    const far::PatchTable::Patch& p = table.GetPatch(patch);
    double fixed[6 * 64];
    std::vector<double> large;
    if (p.numControlPoints > 64) large.resize(6 * static_cast<std::size_t>(p.numControlPoints));
    double* w = p.numControlPoints > 64 ? large.data() : fixed;
    const int m = std::max(64, p.numControlPoints);
    table.EvaluateBasis<double>(patch, u, v, &w[0], &w[m], &w[2 * m], &w[3 * m], &w[4 * m], &w[5 * m]);
    LimitSample sample;
    Eigen::Vector3d* outputs[6] = {&sample.position, &sample.du, &sample.dv, &sample.duu, &sample.duv, &sample.dvv};
    for (int o = 0; o < 6; ++o) {
        outputs[o]->setZero();
        for (int k = 0; k < p.numControlPoints; ++k) *outputs[o] += w[m * o + k] * patchPoints[k];
    }
    return sample;
}

template <class Real>
void instantiatePatch(const far::PatchTable& table, int patch, const Eigen::Matrix<Real, 3, 1>* points,
                      Eigen::Matrix<Real, 3, 1>* spatial) {
    const far::PatchTable::Patch& p = table.GetPatch(patch);
    if (p.kind != far::PatchKind::BisepticModes) {
        std::copy(points, points + std::min(64, p.numControlPoints), spatial);
        return;
    }
    const int blocks = p.numControlPoints / 64;
    Real phases[2 * (stencil::kMaxValence / 2) + 1];
    table.GetModePhases<Real>(patch, phases);
    for (int r = 0; r < 64; ++r) {
        spatial[r] = points[r];
        for (int b = 1; b < blocks; ++b) spatial[r] += phases[b] * points[64 * b + r];
    }
}
template void instantiatePatch<double>(const far::PatchTable&, int, const Eigen::Vector3d*, Eigen::Vector3d*);
template void instantiatePatch<long double>(const far::PatchTable&, int, const Eigen::Matrix<long double, 3, 1>*,
                                            Eigen::Matrix<long double, 3, 1>*);

LimitSample evaluate(const far::PatchTable& table, const std::vector<Eigen::Vector3d>& points, int patch, double u,
                     double v) {
    const far::PatchTable::Patch& p = table.GetPatch(patch);
    std::vector<Eigen::Vector3d> patchPoints(p.numControlPoints);
    const int* indices = table.GetPatchControlPoints() + p.firstControlPoint;
    for (int k = 0; k < p.numControlPoints; ++k) patchPoints[k] = points[indices[k]];
    return evaluatePatch(table, patch, patchPoints.data(), u, v);
}

template <class Real>
void patchPointsRelativeTo(const far::PatchTable& table, int patch, const std::vector<Eigen::Vector3d>& basePositions,
                           const Eigen::Vector3d& origin, Eigen::Matrix<Real, 3, 1>* points) {
    const far::PatchTable::Patch& p = table.GetPatch(patch);
    const far::StencilTable& stencils = table.GetControlPointStencilTable();
    using PointLong = Eigen::Matrix<long double, 3, 1>;
    const PointLong originLong = origin.cast<long double>();
    // A first-stage point from the base cage; a local point from those.
    auto fromBase = [&](int s) {
        PointLong sum = PointLong::Zero();
        for (int e = stencils.offsets[s]; e < stencils.offsets[s] + stencils.sizes[s]; ++e)
            sum += static_cast<long double>(stencils.weights[e]) *
                   (basePositions[stencils.indices[e]].cast<long double>() - originLong);
        return sum;
    };
    std::vector<int> capIndices;
    std::vector<double> capWeights;
    const int* indices = table.GetPatchControlPoints() + p.firstControlPoint;
    // The local points of a biseptic cap are rows over the few first-stage
    // points of its 2-ring: each of those is summed once (a small open
    // addressing table from stencil index to its sum, for this patch only).
    constexpr int kSlots = 512;
    int keys[kSlots], slots[kSlots];
    std::vector<PointLong> shared;
    std::unordered_map<int, PointLong> large;
    bool anyLocal = false;
    const auto sharedPoint = [&](int index) -> PointLong {
        unsigned h = (static_cast<unsigned>(index) * 2654435761u) >> 23;  // 9 bits: kSlots
        while (keys[h] != -1 && keys[h] != index) h = (h + 1) & (kSlots - 1);
        if (keys[h] == index) return shared[slots[h]];
        if (shared.size() >= kSlots / 2) {
            // A large 2-ring (high valence; a low-pass cap's mode points
            // read all of it): each point still summed once per patch.
            const auto found = large.find(index);
            if (found != large.end()) return found->second;
            return large.emplace(index, fromBase(index)).first->second;
        }
        keys[h] = index;
        slots[h] = static_cast<int>(shared.size());
        shared.push_back(fromBase(index));
        return shared.back();
    };
    for (int k = 0; k < p.numControlPoints; ++k) {
        const int s = indices[k];
        if (s < stencils.FirstLocalPoint()) {
            points[k] = fromBase(s).template cast<Real>();
            continue;
        }
        if (!anyLocal) {
            std::fill(keys, keys + kSlots, -1);
            anyLocal = true;
        }
        // A local point's row, or a spectral cap point's dense row.
        const int* rowIndices = stencils.indices.data();
        const double* rowWeights = stencils.weights.data();
        int begin = 0, end = 0;
        if (s < stencils.GetNumStencils()) {
            begin = stencils.offsets[s];
            end = begin + stencils.sizes[s];
        } else {
            capIndices.clear();
            capWeights.clear();
            stencils.caps.AppendRow(s - stencils.caps.firstPoint, capIndices, capWeights);
            rowIndices = capIndices.data();
            rowWeights = capWeights.data();
            end = static_cast<int>(capIndices.size());
        }
        PointLong sum = PointLong::Zero();
        for (int e = begin; e < end; ++e) sum += static_cast<long double>(rowWeights[e]) * sharedPoint(rowIndices[e]);
        points[k] = sum.template cast<Real>();
    }
}

template <class Real>
std::vector<Eigen::Matrix<Real, 3, 1>> patchPointsRelativeTo(const far::PatchTable& table, int patch,
                                                             const std::vector<Eigen::Vector3d>& basePositions,
                                                             const Eigen::Vector3d& origin) {
    std::vector<Eigen::Matrix<Real, 3, 1>> points(table.GetPatch(patch).numControlPoints);
    patchPointsRelativeTo<Real>(table, patch, basePositions, origin, points.data());
    return points;
}

template void patchPointsRelativeTo<double>(const far::PatchTable&, int, const std::vector<Eigen::Vector3d>&,
                                            const Eigen::Vector3d&, Eigen::Vector3d*);
template std::vector<Eigen::Vector3d> patchPointsRelativeTo<double>(const far::PatchTable&, int,
                                                                    const std::vector<Eigen::Vector3d>&,
                                                                    const Eigen::Vector3d&);
template std::vector<Eigen::Matrix<long double, 3, 1>> patchPointsRelativeTo<long double>(
    const far::PatchTable&, int, const std::vector<Eigen::Vector3d>&, const Eigen::Vector3d&);

}  // namespace osdg2::osd
