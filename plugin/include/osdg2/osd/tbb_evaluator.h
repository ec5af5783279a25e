// oneTBB evaluation of an osdg2::far::PatchTable in Osd::TbbEvaluator's
// shape: osd::CpuEvaluator's API, the stencil rows and the points split among
// oneTBB's worker threads (libtbb). Each range of points goes through
// SimdEvaluator's batched kernel, each range of stencil rows through
// CpuEvaluator's loop, so the results equal SimdEvaluator::EvalPatches and
// CpuEvaluator::EvalStencils bit for bit, whatever the number of threads.
//
// Thread safety: EvalStencils and EvalPatches only read the table and the
// source buffer; concurrent calls with distinct outputs are safe (their tasks
// share oneTBB's workers). SetNumThreads is process-wide (a
// tbb::global_control: the smallest limit alive in the process wins).
#pragma once

#include "osdg2/far/patch_table.h"
#include "osdg2/osd/cpu_evaluator.h"

#include <opensubdiv/osd/bufferDescriptor.h>
#include <opensubdiv/osd/types.h>

namespace osdg2::osd {

class TbbEvaluator {
public:
    // As CpuEvaluator::EvalStencils.
    template <class REAL>
    static bool EvalStencils(const REAL* src, const BufferDescriptor& srcDesc, REAL* dst,
                             const BufferDescriptor& dstDesc, const far::StencilTable& stencils);

    // As SimdEvaluator::EvalPatches (false on mismatched descriptors or a
    // patch index outside the table; outputs then partly written).
    template <class REAL>
    static bool EvalPatches(const REAL* src, const BufferDescriptor& srcDesc, REAL* dst,
                            const BufferDescriptor& dstDesc, REAL* du, const BufferDescriptor& duDesc,
                            REAL* dv, const BufferDescriptor& dvDesc, REAL* duu,
                            const BufferDescriptor& duuDesc, REAL* duv, const BufferDescriptor& duvDesc,
                            REAL* dvv, const BufferDescriptor& dvvDesc, int numPatchCoords,
                            const PatchCoord* patchCoords, const far::PatchTable& table);

    // Threads of the following calls (the calling thread included);
    // numThreads <= 0 restores oneTBB's default (one thread per core).
    static void SetNumThreads(int numThreads);
    // The threads a call started now would use.
    static int GetNumThreads();
};

}  // namespace osdg2::osd
