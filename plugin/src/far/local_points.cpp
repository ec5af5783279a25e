// The Gregory patches' local points: Far's local point stencils over the
// refined vertices, as they are, for the patches that stay Gregory. The
// Gregory points of the end caps a biseptic cap replaced are never referenced
// and keep their numbers with empty stencils.
#include "patch_table_builder.h"

#include <stdexcept>

namespace osdg2::far {

void PatchTableBuilder::takeLocalPoints() {
    if (numLocalPoints_ == 0) return;
    const Far::StencilTableReal<double>& localPoints = *out_.farTable_->GetLocalPointStencilTable<double>();
    const int firstLocalPoint = refined_->GetNumVerticesTotal();
    if (firstLocalPoint != out_.stencils_.GetNumStencils())
        throw std::runtime_error("OpenSubdiv's local points do not follow its refined vertices");
    std::vector<char> replaced(out_.patches_.size(), 0), used(numLocalPoints_, 0);
    for (const Cover& cover : covers_)
        for (int p : cover.capPatches) replaced[p] = 1;
    for (std::size_t p = 0; p < out_.patches_.size(); ++p) {
        const PatchTable::Patch& patch = out_.patches_[p];
        if (patch.kind != PatchKind::Gregory || replaced[p]) continue;
        for (int k = 0; k < patch.numControlPoints; ++k) {
            const int cv = out_.controlPointIndices_[patch.firstControlPoint + k];
            if (cv >= firstLocalPoint) used[cv - firstLocalPoint] = 1;
        }
    }
    StencilTable& stencils = out_.stencils_;
    for (int i = 0; i < numLocalPoints_; ++i) {
        stencils.offsets.push_back(static_cast<int>(stencils.indices.size()));
        if (used[i]) {
            const Far::StencilReal<double> local = localPoints.GetStencil(i);
            for (int j = 0; j < local.GetSize(); ++j) {
                if (local.GetVertexIndices()[j] >= firstLocalPoint)
                    throw std::runtime_error("OpenSubdiv local point stencil over another local point");
                stencils.indices.push_back(local.GetVertexIndices()[j]);
                stencils.weights.push_back(local.GetWeights()[j]);
            }
        }
        stencils.sizes.push_back(static_cast<int>(stencils.indices.size()) - stencils.offsets.back());
    }
}

}  // namespace osdg2::far
