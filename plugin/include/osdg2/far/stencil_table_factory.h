// Far::StencilTableFactory's two calls of an OpenSubdiv program, for osdg2's
// patch table: the refined vertices' stencils, and the local points
// (PatchTable::GetLocalPointStencilTable) appended in Far's form, so that
// OpenSubdiv's Osd::CpuEvaluator::EvalStencils evaluates every control point
// of the G2 table unchanged (destination after the base vertices).
#pragma once

#include "osdg2/far/patch_table.h"

#include <opensubdiv/far/stencilTableFactory.h>

namespace osdg2::far {

class StencilTableFactory {
public:
    using Options = OpenSubdiv::Far::StencilTableFactory::Options;
    // Far's stencils of `refiner`'s refined vertices over its base vertices
    // (computed in double, kept with float weights too), in Far's form:
    // generateControlVerts adds the base vertices' identity rows. The caller
    // owns the table. Refine `refiner` with the patch table's
    // Options::GetRefineAdaptiveOptions() so that its points are the table's.
    [[nodiscard]] static const StencilTable* Create(const OpenSubdiv::Far::TopologyRefiner& refiner,
                                                    Options options = Options());
    // `baseStencils` followed by `localPoints`' stencils composed over the
    // base vertices (factorized, as Far's default), each weight rounded once.
    // The caller owns the result. Throws std::invalid_argument when the
    // local points do not read exactly the points `baseStencils` computes
    // (a refiner other than the patch table's refinement: see
    // PatchTable::GetRefinementNote; or stencils without intermediate
    // levels), and for factorize = false.
    [[nodiscard]] static const StencilTable* AppendLocalPointStencilTable(
        const OpenSubdiv::Far::TopologyRefiner& refiner, const StencilTable* baseStencils,
        const StencilTable* localPoints, bool factorize = true);
};

}  // namespace osdg2::far
