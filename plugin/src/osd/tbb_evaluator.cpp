// oneTBB back end: the single-threaded range functions of the CPU evaluators
// (evaluator_ranges.h) over chunks of stencil rows or points.
#include "osdg2/osd/tbb_evaluator.h"

#include "evaluator_ranges.h"

#include <tbb/blocked_range.h>
#include <tbb/global_control.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <atomic>
#include <memory>
#include <mutex>

namespace osdg2::osd {

namespace {

std::mutex limitMutex;
std::unique_ptr<tbb::global_control> limit;

// Chunks of rows or points per scheduling step: small enough to balance two
// cores when one is shared, large enough that sorted points stay together.
constexpr std::size_t kGrain = 4096;

}  // namespace

namespace detail {

void tbbParallelFor(std::size_t count, std::size_t grain, const std::function<void(std::size_t, std::size_t)>& body) {
    if (count <= grain || TbbEvaluator::GetNumThreads() <= 1) {
        if (count > 0) body(0, count);
        return;
    }
    // simple_partitioner: ranges of at most `grain`, as the OpenMP chunks.
    tbb::parallel_for(
        tbb::blocked_range<std::size_t>(0, count, grain),
        [&](const tbb::blocked_range<std::size_t>& range) { body(range.begin(), range.end()); },
        tbb::simple_partitioner());
}

}  // namespace detail

void TbbEvaluator::SetNumThreads(int numThreads) {
    const std::lock_guard<std::mutex> lock(limitMutex);
    limit.reset();
    if (numThreads > 0)
        limit = std::make_unique<tbb::global_control>(tbb::global_control::max_allowed_parallelism,
                                                      static_cast<std::size_t>(numThreads));
}

int TbbEvaluator::GetNumThreads() {
    return static_cast<int>(tbb::global_control::active_value(tbb::global_control::max_allowed_parallelism));
}

template <class REAL>
bool TbbEvaluator::EvalStencils(const REAL* src, const Osd::BufferDescriptor& srcDesc, REAL* dst,
                                const Osd::BufferDescriptor& dstDesc, const far::StencilTable& stencils) {
    if (srcDesc.length != dstDesc.length || srcDesc.length <= 0) return false;
    detail::checkStencilLayout(src, srcDesc, dst, dstDesc, stencils);
    // Two stages: the rows over the base cage, then the local points over them.
    const int stages[3] = {0, stencils.FirstLocalPoint(), stencils.GetNumStencils()};
    for (int stage = 0; stage < 2; ++stage) {
        const int first = stages[stage];
        detail::tbbParallelFor(static_cast<std::size_t>(stages[stage + 1] - first), kGrain,
                           [&](std::size_t begin, std::size_t end) {
                               detail::evaluateStencilRange<REAL>(
                                   src + srcDesc.offset, srcDesc.stride, dst + dstDesc.offset, dstDesc.stride,
                                   srcDesc.length, stencils, first + static_cast<int>(begin),
                                   first + static_cast<int>(end));
                           });
    }
    return true;
}

template <class REAL>
bool TbbEvaluator::EvalPatches(const REAL* src, const Osd::BufferDescriptor& srcDesc, REAL* dst,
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
    std::atomic<bool> ok{true};
    detail::tbbParallelFor(static_cast<std::size_t>(numPatchCoords), kGrain, [&](std::size_t begin, std::size_t end) {
        if (!detail::evaluatePatchRange<REAL>(evaluation, static_cast<int>(begin), static_cast<int>(end))) ok = false;
    });
    return ok;
}

#define OSDG2_INSTANTIATE(REAL)                                                                                \
    template bool TbbEvaluator::EvalStencils<REAL>(const REAL*, const Osd::BufferDescriptor&, REAL*,           \
                                                   const Osd::BufferDescriptor&, const far::StencilTable&);    \
    template bool TbbEvaluator::EvalPatches<REAL>(                                                             \
        const REAL*, const Osd::BufferDescriptor&, REAL*, const Osd::BufferDescriptor&, REAL*,                 \
        const Osd::BufferDescriptor&, REAL*, const Osd::BufferDescriptor&, REAL*, const Osd::BufferDescriptor&, \
        REAL*, const Osd::BufferDescriptor&, REAL*, const Osd::BufferDescriptor&, int, const Osd::PatchCoord*, \
        const far::PatchTable&);
OSDG2_INSTANTIATE(float)
OSDG2_INSTANTIATE(double)
#undef OSDG2_INSTANTIATE

}  // namespace osdg2::osd
