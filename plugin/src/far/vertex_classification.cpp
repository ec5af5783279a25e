// Which vertices the builder examines for caps, and the features that rule a
// cap out whatever the isolation depth.
#include "patch_table_builder.h"

#include <opensubdiv/far/patchTable.h>

namespace osdg2::far {

using Index = Far::Index;

// Why the vertex cannot take a cap regardless of depth; empty if smooth interior.
std::string featureAt(const Far::TopologyLevel& level, Index vertex) {
    if (level.IsVertexNonManifold(vertex)) return "non-manifold vertex";
    if (level.IsVertexBoundary(vertex)) return "boundary vertex";
    if (level.GetVertexSharpness(vertex) > 0.0f) return "corner (sharp vertex)";
    for (Index edge : level.GetVertexEdges(vertex))
        if (level.GetEdgeSharpness(edge) > 0.0f) return "crease at the vertex";
    for (Index face : level.GetVertexFaces(vertex))
        if (level.IsFaceHole(face)) return "next to a hole";
    return "";
}

// Extraordinary vertices only come from base vertices and from the centres of
// non-quad base faces; follow each to the deepest level it was refined to.
std::vector<Candidate> extraordinaryVertices(const Far::TopologyRefiner& refiner) {
    std::vector<Candidate> candidates;
    const int maxLevel = refiner.GetMaxLevel();
    auto descend = [&](int level, Index vertex) {
        while (level < maxLevel) {
            const Index child = refiner.GetLevel(level).GetVertexChildVertex(vertex);
            if (child == Far::INDEX_INVALID) break;
            vertex = child;
            ++level;
        }
        candidates.push_back({level, vertex});
    };
    const Far::TopologyLevel& base = refiner.GetLevel(0);
    for (Index v = 0; v < base.GetNumVertices(); ++v) {
        const int valence = base.GetVertexEdges(v).size();
        if (valence == 0) continue;
        const bool regular = base.IsVertexBoundary(v) ? (valence == 3 || valence == 2) : valence == 4;
        if (!regular || base.IsVertexNonManifold(v)) descend(0, v);
    }
    if (maxLevel >= 1)
        for (Index f = 0; f < base.GetNumFaces(); ++f) {
            if (base.GetFaceVertices(f).size() == 4 || base.IsFaceHole(f)) continue;
            const Index centre = base.GetFaceChildVertex(f);
            if (centre != Far::INDEX_INVALID) descend(1, centre);
        }
    return candidates;
}

// Cover, or record why not. First every vertex's coverage and, for those
// covered, the support of its 2-ring in the base cage, so that the table
// grows once; the caps are composed afterwards.
void PatchTableBuilder::classifyVertices() {
    const Far::TopologyRefiner& refiner = *refined_;
    for (const Candidate& candidate : extraordinaryVertices(refiner)) {
        const Far::TopologyLevel& level = refiner.GetLevel(candidate.level);
        VertexCoverage coverage;
        coverage.level = candidate.level;
        coverage.levelVertex = candidate.vertex;
        coverage.valence = level.GetVertexEdges(candidate.vertex).size();
        coverage.reason = featureAt(level, candidate.vertex);
        TwoRing ring;
        if (coverage.reason.empty() && coverage.valence > stencil::kMaxValence)
            coverage.reason = "valence above " + std::to_string(stencil::kMaxValence);
        if (coverage.reason.empty() && coverage.valence < stencil::kMinValence)
            coverage.reason = "valence " + std::to_string(coverage.valence) + " (caps take " +
                              std::to_string(stencil::kMinValence) + ".." + std::to_string(stencil::kMaxValence) + ")";
        if (coverage.reason.empty() && candidate.level != isolationLevel_) {
            coverage.reason = "not isolated to level " + std::to_string(isolationLevel_);
            ++attempt_.depthFixable;
        }
        if (coverage.reason.empty()) {
            coverage.reason = gatherTwoRing(level, candidate.vertex, ring);
            if (!coverage.reason.empty()) ++attempt_.depthFixable;
        }
        Cover cover;
        if (coverage.reason.empty()) coverage.reason = checkCapFaces(candidate, ring, cover.capPatches);
        if (coverage.reason.empty() && !options_.g2EndCaps) coverage.reason = "G2 end caps disabled";
        if (!coverage.reason.empty()) {
            out_.coverage_.push_back(coverage);
            continue;
        }
        cover.cap = stencil::capStencil(ring.valence, options_.variant);
        cover.level = candidate.level;
        cover.ring = std::move(ring);
        gatherSupport(cover);
        newRows_ += 64 * static_cast<std::size_t>(cover.ring.valence);
        newEntries_ += 64 * static_cast<std::size_t>(cover.ring.valence) * cover.support.size();
        covers_.push_back(std::move(cover));
        coverage.covered = true;
        out_.coverage_.push_back(coverage);
    }
}

// The patches a cap replaces: a Gregory end cap on every face at the vertex
// and regular interior B-spline patches on the faces around them, so that
// the cap's outer rows meet what is there. Records the faces' patches for
// the measurements; returns why not, or an empty string.
std::string PatchTableBuilder::checkCapFaces(const Candidate& candidate, const TwoRing& ring,
                                             std::vector<int>& capPatches) {
    const FaceLocator& isolation = *out_.locator_;
    const Far::PatchTable& farTable = *out_.farTable_;
    for (int k = 0; k < ring.valence; ++k) {
        const auto* cap = isolation.patchOn(candidate.level, ring.faces[k]);
        if (!cap || isolation.typeOf(*cap) != Far::PatchDescriptor::GREGORY_BASIS)
            return "no Gregory end cap on a face at the vertex";
        capPatches.push_back(cap->patchIndex);
        out_.patches_[cap->patchIndex].level = candidate.level;
        out_.patches_[cap->patchIndex].levelFace = ring.faces[k];
        for (Index face : ring.around[k]) {
            const auto* around = isolation.patchOn(candidate.level, face);
            if (around) {
                out_.patches_[around->patchIndex].level = candidate.level;
                out_.patches_[around->patchIndex].levelFace = face;
            }
            if (!around || isolation.typeOf(*around) != Far::PatchDescriptor::REGULAR ||
                farTable.GetPatchParam(*around).GetBoundary() != 0) {
                ++attempt_.depthFixable;
                return "2-ring not regular at level " + std::to_string(candidate.level) +
                       " (another feature within two rings)";
            }
        }
    }
    return "";
}

// The base-cage stencils of the 2-ring's columns over one compact support.
void PatchTableBuilder::gatherSupport(Cover& cover) {
    const StencilTable& levelStencils = out_.stencils_;
    const FaceLocator& isolation = *out_.locator_;
    cover.columnStart.assign(cover.cap->columns() + 1, 0);
    for (int column = 0; column < cover.cap->columns(); ++column) {
        const int cv = isolation.controlVertex(cover.level, cover.ring.points[column]);
        for (int e = levelStencils.offsets[cv]; e < levelStencils.offsets[cv] + levelStencils.sizes[cv]; ++e) {
            int& slot = supportSlot_[levelStencils.indices[e]];
            if (slot < 0) {
                slot = static_cast<int>(cover.support.size());
                cover.support.push_back(levelStencils.indices[e]);
            }
            cover.columnSlot.push_back(slot);
            cover.columnWeight.push_back(levelStencils.weights[e]);
        }
        cover.columnStart[column + 1] = static_cast<int>(cover.columnSlot.size());
    }
    for (int base : cover.support) supportSlot_[base] = -1;
}

}  // namespace osdg2::far
