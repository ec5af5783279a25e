// Which vertices the builder examines for caps, and the features that rule a
// cap out whatever the isolation depth.
#include "patch_table_builder.h"

#include <opensubdiv/far/patchTable.h>
#include <opensubdiv/sdc/crease.h>

namespace Sdc = OpenSubdiv::Sdc;

#include <algorithm>
#include <cmath>

namespace osdg2::far {

using Index = Far::Index;

// Why the vertex cannot take a cap regardless of depth; empty if smooth interior.
std::string featureAt(const Far::TopologyLevel& level, Index vertex) {
    if (level.IsVertexNonManifold(vertex)) return "non-manifold vertex";
    if (level.IsVertexBoundary(vertex)) return "boundary vertex";
    const float vertexSharpness = level.GetVertexSharpness(vertex);
    if (vertexSharpness >= Sdc::Crease::SHARPNESS_INFINITE) return "corner (sharp vertex)";
    for (Index edge : level.GetVertexEdges(vertex))
        if (level.GetEdgeSharpness(edge) >= Sdc::Crease::SHARPNESS_INFINITE) return "infinitely sharp crease at the vertex";
    float semiSharp = vertexSharpness;
    for (Index edge : level.GetVertexEdges(vertex)) semiSharp = std::max(semiSharp, level.GetEdgeSharpness(edge));
    if (semiSharp > 0.0f)
        return "semi-sharp crease or corner at the vertex (sharpness " + std::to_string(semiSharp) +
               " left at the isolation level)";
    for (Index face : level.GetVertexFaces(vertex))
        if (level.IsFaceHole(face)) return "next to a hole";
    return "";
}

namespace {
// Valence other than 4 inside, 3 (two faces) or 2 (a corner) on the boundary,
// or non-manifold; isolated vertices do not count.
bool isIrregularBaseVertex(const Far::TopologyLevel& base, Index v) {
    const int valence = base.GetVertexEdges(v).size();
    if (valence == 0) return false;
    const bool regular = base.IsVertexBoundary(v) ? (valence == 3 || valence == 2) : valence == 4;
    return !regular || base.IsVertexNonManifold(v);
}
}  // namespace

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
    for (Index v = 0; v < base.GetNumVertices(); ++v)
        if (isIrregularBaseVertex(base, v)) descend(0, v);
    if (maxLevel >= 1)
        for (Index f = 0; f < base.GetNumFaces(); ++f) {
            if (base.GetFaceVertices(f).size() == 4 || base.IsFaceHole(f)) continue;
            const Index centre = base.GetFaceChildVertex(f);
            if (centre != Far::INDEX_INVALID) descend(1, centre);
        }
    return candidates;
}

int semiSharpDecayLevel(const Far::TopologyRefiner& refiner) {
    const Far::TopologyLevel& base = refiner.GetLevel(0);
    float sharpest = 0.0f;
    auto consider = [&](float sharpness) {
        if (sharpness < Sdc::Crease::SHARPNESS_INFINITE) sharpest = std::max(sharpest, sharpness);
    };
    for (Index v = 0; v < base.GetNumVertices(); ++v) {
        if (!isIrregularBaseVertex(base, v)) continue;
        consider(base.GetVertexSharpness(v));
        for (Index edge : base.GetVertexEdges(v)) consider(base.GetEdgeSharpness(edge));
    }
    return static_cast<int>(std::ceil(sharpest));
}

// Cover, or record why not: every vertex's coverage first, so that the table
// grows once; the caps are written afterwards.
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
        if (coverage.reason.empty() && candidate.level < secondaryLevel_) {
            coverage.reason = "not isolated to level " + std::to_string(secondaryLevel_);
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
        newRows_ += 64 * static_cast<std::size_t>(ring.valence);
        newEntries_ += 64 * static_cast<std::size_t>(ring.valence) * ring.points.size();
        cover.ring = std::move(ring);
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

}  // namespace osdg2::far
