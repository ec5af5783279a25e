// The caps' control points over their 2-rings: fans as local point rows
// (BoundaryCapStencil), interior caps as spectral caps (SpectralCap, per
// valence); and each patch's points placed in its ptex frame.
#include "patch_table_builder.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <tuple>

namespace osdg2::far {

void PatchTableBuilder::reserveCapRows() {
    StencilTable& stencils = out_.stencils_;
    stencils.sizes.reserve(stencils.sizes.size() + newRows_);
    stencils.offsets.reserve(stencils.offsets.size() + newRows_);
    stencils.indices.reserve(stencils.indices.size() + newEntries_);
    stencils.weights.reserve(stencils.weights.size() + newEntries_);
    out_.controlPointIndices_.reserve(out_.controlPointIndices_.size() + newRows_);
}

// Row r of sector k is sum_c W(r, c) P(rot_k^-1(c)), W the sector-0 weights
// (CapStencil::sectorWeight) and P(c) the refined vertex of 2-ring column c
// at the cap's level; a fan's rows are its table's, patch by patch. Each is a
// local point over the refined vertices, as Far's end cap points are.
void PatchTableBuilder::composeCap(const Cover& cover) {
    const TwoRing& ring = cover.ring;
    const int n = ring.valence, columns = static_cast<int>(ring.points.size());
    const FaceLocator& isolation = *out_.locator_;
    // A fan's weight of 2-ring column `column` in point r of patch k.
    auto weight = [&](int k, int r, int column) {
        return cover.fanCap->weights(64 * k + r, column);
    };
    // Neighbouring sectors share their common boundary: C^k(u,0) =
    // C^(k+1)(0,u), point (i,0) of patch k is point (0,i) of patch k+1, and
    // the centre is common to all. Those points get one stencil, so the caps
    // meet exactly (bitwise) and the update does not compute them twice.
    // Checked on the weights first.
    double sharingGap = cover.fanCap ? 0.0 : cover.cap->sharedEdgeGap();
    for (int k = 0; cover.fanCap && k + 1 < n; ++k)
        for (int i = 0; i < 8; ++i)
            for (int column = 0; column < columns; ++column)
                sharingGap = std::max(sharingGap, std::abs(weight(k, i * 8, column) - weight(k + 1, i, column)));
    const bool shareEdges = sharingGap <= 1e-12;
    std::vector<int> stencilOf(64 * static_cast<std::size_t>(n), -1);  // (sector, point) -> stencil
    std::vector<int> controlPointOf(columns);                           // 2-ring column -> refined vertex
    for (int column = 0; column < columns; ++column)
        controlPointOf[column] = isolation.controlVertex(cover.level, ring.points[column]);
    // A fan's boundary edges, from a00 outward: patch 0's points (0, l)
    // toward e_0, patch k-1's points (i, 0) toward e_k. Both fans of a crease
    // take one set of stencils for their common edge, so that they meet
    // bitwise (the rows are equal, their order of summation need not be).
    struct Side {
        Index end;
        int sector, step;
    };
    std::vector<Side> sides;
    if (cover.fanCap) sides = {{ring.points[1], 0, 1}, {ring.points[3 + 6 * (n - 1)], n - 1, 8}};
    for (const Side& side : sides) {
        const auto shared = creaseEdgePoints_.find({cover.level, ring.points[0], side.end});
        if (shared == creaseEdgePoints_.end()) continue;
        for (int p = 0; p < 8; ++p) stencilOf[64 * side.sector + p * side.step] = shared->second[p];
    }
    StencilTable& stencils = out_.stencils_;
    if (!cover.fanCap && options_.lowPassModes >= 0) return composeModeCap(cover, controlPointOf);
    if (!cover.fanCap) beginSpectralCap(cover, controlPointOf);
    for (int k = 0; k < n; ++k) {
        if (shareEdges && k > 0)
            for (int i = 0; i < 8; ++i) stencilOf[64 * k + i] = stencilOf[64 * (k - 1) + i * 8];
        if (shareEdges && !cover.fanCap && k == n - 1 && k > 0)
            for (int i = 1; i < 8; ++i) stencilOf[64 * k + i * 8] = stencilOf[i];
        for (int r = 0; r < 64; ++r) {
            int& stencilIndex = stencilOf[64 * k + r];
            if (stencilIndex >= 0) continue;
            if (!cover.fanCap) {
                stencilIndex = stencils.caps.firstPoint + stencils.caps.GetNumPoints();
                stencils.caps.sources.push_back(64 * k + r);
                continue;
            }
            stencilIndex = stencils.GetNumStencils();
            stencils.offsets.push_back(static_cast<int>(stencils.indices.size()));
            for (int column = 0; column < columns; ++column) {
                const double w = cover.fanCap->weights(64 * k + r, column);
                if (w == 0.0) continue;
                stencils.indices.push_back(controlPointOf[column]);
                stencils.weights.push_back(w);
            }
            stencils.sizes.push_back(static_cast<int>(stencils.indices.size()) - stencils.offsets.back());
        }
        if (cover.capPatches[k] >= 0) orientCapPatch(cover, k, stencilOf);
    }
    if (!cover.fanCap) stencils.caps.pointOffsets.push_back(stencils.caps.GetNumPoints());
    for (const Side& side : sides) {
        std::array<int, 8> points;
        for (int p = 0; p < 8; ++p) points[p] = stencilOf[64 * side.sector + p * side.step];
        creaseEdgePoints_.emplace(std::make_tuple(cover.level, ring.points[0], side.end), points);
    }
}

// An interior cap's table and 2-ring; its points follow every row (the
// fans are composed first).
void PatchTableBuilder::beginSpectralCap(const Cover& cover, const std::vector<int>& controlPointOf) {
    SpectralCaps& caps = out_.stencils_.caps;
    if (caps.GetNumCaps() == 0) {
        caps.firstPoint = out_.stencils_.GetNumStencils();
        caps.pointOffsets.assign(1, 0);
        caps.ringOffsets.assign(1, 0);
    }
    const int valence = cover.ring.valence;
    int table = 0;
    while (table < static_cast<int>(caps.tables.size()) && caps.tables[table]->valence() != valence) ++table;
    if (table == static_cast<int>(caps.tables.size())) caps.tables.push_back(cover.cap);
    caps.tableOf.push_back(table);
    caps.ringPoints.insert(caps.ringPoints.end(), controlPointOf.begin(), controlPointOf.end());
    caps.ringOffsets.push_back(static_cast<int>(caps.ringPoints.size()));
}

// The biseptic patch of sector k takes the place of its Gregory end cap; cap
// point (i, j) at (u, v) = (i/7, j/7) goes to the face's ptex frame, with the
// extraordinary vertex at the face's corner c.
void PatchTableBuilder::orientCapPatch(const Cover& cover, int sector, const std::vector<int>& stencilOf) {
    static const int cornerU[4] = {0, 1, 1, 0}, cornerV[4] = {0, 0, 1, 1};
    PatchTable::Patch& patch = out_.patches_[cover.capPatches[sector]];
    patch.kind = PatchKind::Biseptic;
    patch.degree = 7;
    patch.firstControlPoint = static_cast<int>(out_.controlPointIndices_.size());
    patch.numControlPoints = 64;
    out_.controlPointIndices_.resize(out_.controlPointIndices_.size() + 64);
    const int c = cover.ring.corners[sector];
    const int du1 = cornerU[(c + 1) % 4] - cornerU[c], dv1 = cornerV[(c + 1) % 4] - cornerV[c];
    const int du3 = cornerU[(c + 3) % 4] - cornerU[c], dv3 = cornerV[(c + 3) % 4] - cornerV[c];
    for (int r = 0; r < 64; ++r) {
        const int i = r / 8, j = r % 8;
        const int I = 7 * cornerU[c] + i * du1 + j * du3, J = 7 * cornerV[c] + i * dv1 + j * dv3;
        out_.controlPointIndices_[patch.firstControlPoint + I * 8 + J] = stencilOf[64 * sector + r];
    }
}

}  // namespace osdg2::far
