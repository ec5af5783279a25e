// The Gregory patches' local points (Far's local point stencils, over the
// refined vertices) composed with the vertex stencils, for the patches that
// stay Gregory. The caps' Gregory points are never referenced and get empty
// stencils: Far's AppendLocalPointStencilTable composes every one, which takes
// minutes at valence 360.
#include "patch_table_builder.h"

namespace osdg2::far {

void PatchTableBuilder::composeLocalPoints() {
    if (numLocalPoints_ == 0) return;
    const Far::StencilTableReal<double>& localPoints = *out_.farTable_->GetLocalPointStencilTable<double>();
    const int firstLocalPoint = refined_->GetNumVerticesTotal();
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
    std::vector<int> support;
    std::vector<double> sums;
    for (int i = 0; i < numLocalPoints_; ++i) {
        stencils.offsets.push_back(static_cast<int>(stencils.indices.size()));
        if (used[i]) {
            const Far::StencilReal<double> local = localPoints.GetStencil(i);
            for (int j = 0; j < local.GetSize(); ++j) {
                const int row = local.GetVertexIndices()[j];
                const double w = local.GetWeights()[j];
                for (int e = stencils.offsets[row]; e < stencils.offsets[row] + stencils.sizes[row]; ++e) {
                    int& slot = supportSlot_[stencils.indices[e]];
                    if (slot < 0) {
                        slot = static_cast<int>(support.size());
                        support.push_back(stencils.indices[e]);
                        sums.push_back(0.0);
                    }
                    sums[slot] += w * stencils.weights[e];
                }
            }
            for (std::size_t k = 0; k < support.size(); ++k) {
                supportSlot_[support[k]] = -1;
                if (sums[k] == 0.0) continue;
                stencils.indices.push_back(support[k]);
                stencils.weights.push_back(sums[k]);
            }
            support.clear();
            sums.clear();
        }
        stencils.sizes.push_back(static_cast<int>(stencils.indices.size()) - stencils.offsets.back());
    }
}

}  // namespace osdg2::far
