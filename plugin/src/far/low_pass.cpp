// The low-pass filter of Loop 2004, Section 11, in the table: each interior
// cap becomes its mode patches (the points SpectralCap::evaluateLowPass
// writes) and its filtered 2-ring, and every regular patch takes the filtered
// points in place of the 2-ring's, so that caps and regular patches meet
// as they do unfiltered.
#include "patch_table_builder.h"

#include <stdexcept>

namespace osdg2::far {

// The cap's points: 64 (2K+1) mode points, then the filtered columns 1..6n.
// Its patches share one index block per orientation of their face (the ptex
// frame of orientCapPatch): the mode points of block b in ptex order.
void PatchTableBuilder::composeModeCap(const Cover& cover, const std::vector<int>& controlPointOf) {
    SpectralCaps& caps = out_.stencils_.caps;
    caps.lowPassModes = options_.lowPassModes;
    const int pointsBefore = caps.GetNumPoints();
    beginSpectralCap(cover, controlPointOf);
    const int n = cover.ring.valence, kept = stencil::keptModes(n, options_.lowPassModes);
    const int modePoints = 64 * (2 * kept + 1);
    const int first = caps.firstPoint + pointsBefore;
    caps.pointOffsets.push_back(pointsBefore + modePoints + 6 * n);
    if (filteredPointOf_.empty()) filteredPointOf_.assign(out_.stencils_.GetNumStencils(), -1);
    for (int column = 1; column <= 6 * n; ++column) {
        int& filtered = filteredPointOf_.at(controlPointOf[column]);
        // Each filtered point belongs to one 2-ring.
        if (filtered >= 0)
            throw LowPassRingsOverlap("lowPassModes: two caps' 2-rings share a point at level " +
                                      std::to_string(cover.level) +
                                      " (extraordinary vertices too close; a deeper isolation level separates them)");
        filtered = first + modePoints + column - 1;
    }
    static const int cornerU[4] = {0, 1, 1, 0}, cornerV[4] = {0, 0, 1, 1};
    int blockOf[4] = {-1, -1, -1, -1};  // face corner of a00 -> index block
    for (int k = 0; k < n; ++k) {
        if (cover.capPatches[k] < 0) continue;
        const int c = cover.ring.corners[k];
        if (blockOf[c] < 0) {
            blockOf[c] = static_cast<int>(out_.controlPointIndices_.size());
            out_.controlPointIndices_.resize(out_.controlPointIndices_.size() + modePoints);
            const int du1 = cornerU[(c + 1) % 4] - cornerU[c], dv1 = cornerV[(c + 1) % 4] - cornerV[c];
            const int du3 = cornerU[(c + 3) % 4] - cornerU[c], dv3 = cornerV[(c + 3) % 4] - cornerV[c];
            for (int b = 0; b < 2 * kept + 1; ++b)
                for (int r = 0; r < 64; ++r) {
                    const int i = r / 8, j = r % 8;
                    const int I = 7 * cornerU[c] + i * du1 + j * du3, J = 7 * cornerV[c] + i * dv1 + j * dv3;
                    out_.controlPointIndices_[blockOf[c] + 64 * b + I * 8 + J] = first + 64 * b + r;
                }
        }
        PatchTable::Patch& patch = out_.patches_[cover.capPatches[k]];
        patch.kind = PatchKind::BisepticModes;
        patch.degree = 7;
        patch.firstControlPoint = blockOf[c];
        patch.numControlPoints = modePoints;
        out_.modePatches_.push_back({cover.capPatches[k], n, k, kept});
        out_.maxControlPoints_ = std::max(out_.maxControlPoints_, modePoints);
    }
}

// Regular patches read the filtered 2-ring points; the mode patches' records sorted.
void PatchTableBuilder::takeFilteredRings() {
    std::sort(out_.modePatches_.begin(), out_.modePatches_.end(),
              [](const PatchTable::ModePatch& a, const PatchTable::ModePatch& b) { return a.patch < b.patch; });
    if (filteredPointOf_.empty()) return;
    for (const PatchTable::Patch& patch : out_.patches_) {
        if (patch.kind != PatchKind::Regular) continue;
        int* indices = out_.controlPointIndices_.data() + patch.firstControlPoint;
        for (int k = 0; k < patch.numControlPoints; ++k)
            if (indices[k] < static_cast<int>(filteredPointOf_.size()) && filteredPointOf_[indices[k]] >= 0)
                indices[k] = filteredPointOf_[indices[k]];
    }
}

}  // namespace osdg2::far
