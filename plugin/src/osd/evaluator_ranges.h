// Internal: the evaluators' work over a range of stencil rows or points, so
// that the threaded evaluators run the single-threaded code on each thread's
// share. EvalPatches ranges go through the batched (structure-of-arrays)
// kernel of simd_evaluator.cpp; a point's result does not depend on which
// range or batch it falls in.
#pragma once

#include "osdg2/far/patch_table.h"

#include <opensubdiv/osd/bufferDescriptor.h>
#include <opensubdiv/osd/types.h>

#include <cstddef>
#include <functional>

namespace osdg2::osd {
namespace Osd = OpenSubdiv::Osd;
}  // namespace osdg2::osd

namespace osdg2::osd::detail {

// CpuEvaluator::EvalStencils' checks (cpu_evaluator.h): throws
// std::invalid_argument for float buffers on a table without float weights
// and for a destination in the source's buffer off the table's layout.
template <class REAL>
void checkStencilLayout(const REAL* src, const Osd::BufferDescriptor& srcDesc, const REAL* dst,
                        const Osd::BufferDescriptor& dstDesc, const far::StencilTable& stencils);

// CpuEvaluator::EvalStencils on rows [begin, end) (offsets applied to src and
// dst). Local point rows (from StencilTable::FirstLocalPoint()) read the
// control points below it from dst: those must be written first.
template <class REAL>
void evaluateStencilRange(const REAL* src, int srcStride, REAL* dst, int dstStride, int length,
                          const far::StencilTable& stencils, int begin, int end);

// The spectral caps [begin, end) of stencils.caps (far::SpectralCaps), from
// their 2-rings in dst (offset applied): after both row stages.
template <class REAL>
void evaluateSpectralCapRange(REAL* dst, int dstStride, int length, const far::SpectralCaps& caps, int begin,
                              int end);

template <class REAL>
struct PatchEvaluation {
    const REAL* source = nullptr;  // srcDesc.offset applied
    int sourceStride = 0, length = 0;
    REAL* outputs[6] = {};  // P, du, dv, duu, duv, dvv; descriptor offsets applied; null: not asked for
    int strides[6] = {};
    const Osd::PatchCoord* coords = nullptr;
    int numCoords = 0;
    const far::PatchTable* table = nullptr;
};

// Checks the descriptors as CpuEvaluator::EvalPatches does; false on a mismatch.
template <class REAL>
bool preparePatchEvaluation(const REAL* src, const Osd::BufferDescriptor& srcDesc, REAL* const outputs[6],
                            const Osd::BufferDescriptor* const descriptors[6], int numPatchCoords,
                            const Osd::PatchCoord* patchCoords, const far::PatchTable& table,
                            PatchEvaluation<REAL>& evaluation);

// Evaluates points [begin, end); false when one of them names no patch of the
// table (the points before it in its batch may be written).
template <class REAL>
bool evaluatePatchRange(const PatchEvaluation<REAL>& evaluation, int begin, int end);

// Runs body(begin, end) over [0, count) in chunks of about `grain` on
// OpenMP's threads (omp_evaluator.cpp) or oneTBB's (tbb_evaluator.cpp), with
// the counts set by OmpEvaluator::SetNumThreads / TbbEvaluator::SetNumThreads.
void ompParallelFor(std::size_t count, std::size_t grain, const std::function<void(std::size_t, std::size_t)>& body);
void tbbParallelFor(std::size_t count, std::size_t grain, const std::function<void(std::size_t, std::size_t)>& body);
using ParallelFor = decltype(&ompParallelFor);

// The threaded evaluators' EvalStencils and EvalPatches: the ranges above in
// chunks on `parallelFor`'s threads (both row stages, then a cap per task).
template <class REAL>
bool evalStencilsInParallel(ParallelFor parallelFor, const REAL* src, const Osd::BufferDescriptor& srcDesc, REAL* dst,
                            const Osd::BufferDescriptor& dstDesc, const far::StencilTable& stencils);
template <class REAL>
bool evalPatchesInParallel(ParallelFor parallelFor, const REAL* src, const Osd::BufferDescriptor& srcDesc,
                           REAL* const outputs[6], const Osd::BufferDescriptor* const descriptors[6],
                           int numPatchCoords, const Osd::PatchCoord* patchCoords, const far::PatchTable& table);

}  // namespace osdg2::osd::detail
