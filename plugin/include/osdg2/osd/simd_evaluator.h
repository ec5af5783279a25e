// Batched CPU evaluation of an osdg2::far::PatchTable: the API of
// osd::CpuEvaluator (the scalar reference), with the points evaluated in
// batches of 16 floats' width (8 doubles), the parameters and bases in
// structure-of-arrays form (one lane per point), then each point's tensor
// contraction with x, y, z in the lanes. Compiled for AVX2 + FMA
// (x86-64-v3), AVX-512 (x86-64-v4) and the baseline, picked at run time.
//
// Results equal CpuEvaluator's to rounding (tests/evaluator_test.cpp), and a
// point's result does not depend on the other points of the call, so
// OmpEvaluator and TbbEvaluator, which run this kernel on each thread's
// share, return the same bits.
//
// Thread safety: both functions only read the table and the source buffer;
// concurrent calls with distinct outputs are safe.
#pragma once

#include "osdg2/far/patch_table.h"
#include "osdg2/osd/cpu_evaluator.h"

#include <opensubdiv/osd/bufferDescriptor.h>
#include <opensubdiv/osd/types.h>

namespace osdg2::osd {

class SimdEvaluator {
public:
    // As CpuEvaluator::EvalStencils (the same code: the update is bound by memory, not arithmetic).
    template <class REAL>
    static bool EvalStencils(const REAL* src, const BufferDescriptor& srcDesc, REAL* dst,
                             const BufferDescriptor& dstDesc, const far::StencilTable& stencils);

    // As CpuEvaluator::EvalPatches. Points of regular and biseptic patches
    // are batched (3-component buffers; other lengths and Gregory patches
    // take the scalar path). Returns false on mismatched descriptors or a
    // patch index outside the table (outputs then partly written).
    template <class REAL>
    static bool EvalPatches(const REAL* src, const BufferDescriptor& srcDesc, REAL* dst,
                            const BufferDescriptor& dstDesc, REAL* du, const BufferDescriptor& duDesc,
                            REAL* dv, const BufferDescriptor& dvDesc, REAL* duu,
                            const BufferDescriptor& duuDesc, REAL* duv, const BufferDescriptor& duvDesc,
                            REAL* dvv, const BufferDescriptor& dvvDesc, int numPatchCoords,
                            const PatchCoord* patchCoords, const far::PatchTable& table);
};

}  // namespace osdg2::osd
