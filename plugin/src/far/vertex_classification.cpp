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

// Why the vertex cannot take a cap at this level (a feature no depth
// removes, or a semi-sharp one not yet decayed); empty otherwise. Boundaries
// and infinitely sharp creases are the fans' (classifyVertices).
std::string featureAt(const Far::TopologyLevel& level, Index vertex) {
    if (level.IsVertexNonManifold(vertex)) return "non-manifold vertex";
    const float vertexSharpness = level.GetVertexSharpness(vertex);
    if (vertexSharpness >= Sdc::Crease::SHARPNESS_INFINITE) return "corner (sharp vertex)";
    float semiSharp = vertexSharpness;
    for (Index edge : level.GetVertexEdges(vertex)) {
        const float sharpness = level.GetEdgeSharpness(edge);
        if (sharpness < Sdc::Crease::SHARPNESS_INFINITE) semiSharp = std::max(semiSharp, sharpness);
    }
    if (semiSharp > 0.0f)
        return "semi-sharp crease or corner at the vertex (sharpness " + std::to_string(semiSharp) +
               " left at the isolation level)";
    return "";
}

namespace {
// Regular: valence 4 inside with no infinitely sharp edge; or two dividing
// edges (boundary or infinitely sharp) with two faces on each side (a regular
// boundary or crease vertex); or a boundary corner of one face. OpenSubdiv
// orders a manifold vertex's faces and edges around it, face i between edges
// i and i + 1 (a boundary vertex starting at its leading boundary edge).
bool isIrregularBaseVertex(const Far::TopologyLevel& base, Index v) {
    const Far::ConstIndexArray edges = base.GetVertexEdges(v);
    const int valence = edges.size();
    if (valence == 0) return false;
    if (base.IsVertexNonManifold(v)) return true;
    const int faces = base.GetVertexFaces(v).size();
    std::vector<int> dividing;
    for (int e = 0; e < valence; ++e)
        if (base.IsEdgeBoundary(edges[e]) || base.GetEdgeSharpness(edges[e]) >= Sdc::Crease::SHARPNESS_INFINITE)
            dividing.push_back(e);
    if (dividing.empty()) return valence != 4;
    if (dividing.size() != 2) return true;
    if (base.IsVertexBoundary(v)) {
        if (valence == 2) return false;  // a corner
        return !(valence == 3 && faces == 2);
    }
    const int side = dividing[1] - dividing[0];
    return !(side == 2 && valence - side == 2);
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
        // A vertex OpenSubdiv treats as regular (no end cap at it: a regular
        // corner or crease under its infinitely-sharp-patch rule) is no
        // extraordinary vertex.
        if (!hasEndCap(candidate)) continue;
        coverage.reason = featureAt(level, candidate.vertex);
        if (coverage.reason.empty() && candidate.level < secondaryLevel_) {
            coverage.reason = "not isolated to level " + std::to_string(secondaryLevel_);
            ++attempt_.depthFixable;
        }
        std::vector<Cover> covers;
        if (coverage.reason.empty()) {
            const int dividing = countDividingEdges(level, candidate.vertex);
            coverage.reason = dividing == 0 ? interiorCover(candidate, covers)
                                            : fanCovers(candidate, dividing, covers, coverage.note);
        }
        if (coverage.reason.empty() && !options_.g2EndCaps) coverage.reason = "G2 end caps disabled";
        if (!coverage.reason.empty()) {
            out_.coverage_.push_back(coverage);
            continue;
        }
        for (Cover& cover : covers) {
            const std::size_t rows = cover.ring.valence * std::size_t{64};
            newRows_ += rows;
            // Interior caps take no rows (SpectralCaps).
            if (cover.fanCap) newEntries_ += rows * cover.ring.points.size();
            covers_.push_back(std::move(cover));
        }
        coverage.covered = true;
        out_.coverage_.push_back(coverage);
    }
}

bool PatchTableBuilder::hasEndCap(const Candidate& candidate) const {
    const FaceLocator& isolation = *out_.locator_;
    for (Index face : refined_->GetLevel(candidate.level).GetVertexFaces(candidate.vertex)) {
        const auto* patch = isolation.patchOn(candidate.level, face);
        if (patch && isolation.typeOf(*patch) == Far::PatchDescriptor::GREGORY_BASIS) return true;
    }
    return false;
}

// A smooth interior vertex: the cyclic 2-ring and the interior cap. Faces
// tagged as holes keep their place in the 2-ring (OpenSubdiv's rules around a
// hole are those without it) but get no patch.
std::string PatchTableBuilder::interiorCover(const Candidate& candidate, std::vector<Cover>& covers) {
    const Far::TopologyLevel& level = refined_->GetLevel(candidate.level);
    const int valence = level.GetVertexEdges(candidate.vertex).size();
    if (valence > stencil::kMaxValence) return "valence above " + std::to_string(stencil::kMaxValence);
    if (valence < stencil::kMinValence)
        return "valence " + std::to_string(valence) + " (caps take " + std::to_string(stencil::kMinValence) + ".." +
               std::to_string(stencil::kMaxValence) + ")";
    Cover cover;
    cover.level = candidate.level;
    const Far::ConstIndexArray faces = level.GetVertexFaces(candidate.vertex);
    const bool nextToHole = std::any_of(faces.begin(), faces.end(), [&](Index f) { return level.IsFaceHole(f); });
    if (std::string why = gatherTwoRing(level, candidate.vertex, cover.ring); !why.empty()) {
        // OpenSubdiv refines no deeper inside a hole: its part of the 2-ring
        // is missing at any depth.
        if (nextToHole) return "next to a hole (its part of the 2-ring is not refined)";
        ++attempt_.depthFixable;
        return why;
    }
    if (std::string why = checkCapFaces(cover, {}); !why.empty()) return why;
    cover.cap = stencil::spectralCap(cover.ring.valence, options_.variant);
    covers.push_back(std::move(cover));
    return "";
}

// A boundary vertex, or one on an infinitely sharp crease: one boundary cap
// per fan (boundary_cap_stencil.h).
std::string PatchTableBuilder::fanCovers(const Candidate& candidate, int dividing, std::vector<Cover>& covers,
                                         std::string& note) {
    const Far::TopologyLevel& level = refined_->GetLevel(candidate.level);
    if (dividing == 1) return "dart (one infinitely sharp edge ends at the vertex)";
    if (dividing > 2)
        return "corner (" + std::to_string(dividing) + " boundary or infinitely sharp edges meet at the vertex)";
    if (refined_->GetSchemeOptions().GetVtxBoundaryInterpolation() == Sdc::Options::VTX_BOUNDARY_NONE &&
        level.IsVertexBoundary(candidate.vertex))
        return "boundary interpolation 'none'";
    std::vector<TwoRing> fans;
    if (std::string why = gatherBoundaryFans(level, candidate.vertex, fans); !why.empty()) {
        ++attempt_.depthFixable;
        return why;
    }
    const FaceLocator& isolation = *out_.locator_;
    auto endCaps = [&](const TwoRing& fan) {
        return std::any_of(fan.faces.begin(), fan.faces.end(), [&](Index face) {
            const auto* patch = isolation.patchOn(candidate.level, face);
            return patch && isolation.typeOf(*patch) == Far::PatchDescriptor::GREGORY_BASIS;
        });
    };
    const bool capAny = std::any_of(fans.begin(), fans.end(), [&](const TwoRing& fan) {
        return endCaps(fan) && fan.valence >= stencil::kMinBoundaryFaces;
    });
    for (TwoRing& fan : fans) {
        const int k = fan.valence;
        // A side OpenSubdiv made of regular patches (a regular side of a
        // crease, under its infinitely-sharp-patch rule) keeps them, unless
        // the other side takes a cap: then the regular side's table (k = 2,
        // its boundary patches degree-elevated) replaces them, so that both
        // sides share their crease edges bitwise.
        const bool regularSide = !endCaps(fan);
        if (regularSide && !(capAny && k == 2)) continue;
        // A side of one face would span the half plane of a boundary fan
        // (sector angle pi/k): no cap; the other side can still take one, the
        // crease between them only C0.
        if (k < stencil::kMinBoundaryFaces) {
            note = "a crease side of one face stays Gregory";
            continue;
        }
        if (k > stencil::kMaxBoundaryFaces)
            return "a fan of " + std::to_string(k) + " faces (boundary caps take " +
                   std::to_string(stencil::kMinBoundaryFaces) + ".." + std::to_string(stencil::kMaxBoundaryFaces) + ")";
        for (Index face : fan.faces)
            if (level.IsFaceHole(face)) return "a hole in a boundary or crease fan";
        Cover cover;
        cover.level = candidate.level;
        cover.ring = std::move(fan);
        // Along the fan's two boundary edges the faces across lie on the
        // boundary: OpenSubdiv's boundary patches (phantom rule) there.
        const std::vector<std::pair<int, int>> boundaryFaces = {{0, 1}, {k - 1, 0}};
        if (std::string why = checkCapFaces(cover, boundaryFaces, regularSide); !why.empty()) {
            if (regularSide) continue;  // its regular patches stay (the crease then meets only to rounding)
            return why;
        }
        cover.fanCap = stencil::boundaryCapStencil(k, options_.variant == stencil::Variant::Loop04
                                                          ? stencil::Variant::Fair
                                                          : options_.variant);
        covers.push_back(std::move(cover));
    }
    if (covers.empty()) {
        note.clear();
        return "a crease side of one face (no cap spans it; the other side is regular)";
    }
    return "";
}

// The patches a cap replaces: a Gregory end cap on every face of the cover
// (none on a hole; with `replaceRegular`, a regular patch of the same level)
// and regular B-spline patches on the faces around them, so
// that the cap's outer rows meet what is there: interior ones but for the
// (sector, around index) pairs in `boundaryFaces`, which must be boundary
// patches. Records the faces' patches for the measurements; returns why not,
// or an empty string.
std::string PatchTableBuilder::checkCapFaces(Cover& cover, const std::vector<std::pair<int, int>>& boundaryFaces,
                                             bool replaceRegular) {
    const FaceLocator& isolation = *out_.locator_;
    const Far::PatchTable& farTable = *out_.farTable_;
    const Far::TopologyLevel& level = refined_->GetLevel(cover.level);
    const TwoRing& ring = cover.ring;
    const Far::PatchDescriptor::Type replaced =
        replaceRegular ? Far::PatchDescriptor::REGULAR : Far::PatchDescriptor::GREGORY_BASIS;
    auto endCapOn = [&](Index face) {
        const auto* cap = isolation.patchOn(cover.level, face);
        return cap && isolation.typeOf(*cap) == replaced ? cap : nullptr;
    };
    std::string why;
    for (int k = 0; k < ring.valence && why.empty(); ++k) {
        if (level.IsFaceHole(ring.faces[k])) {
            cover.capPatches.push_back(-1);
            continue;
        }
        const auto* cap = endCapOn(ring.faces[k]);
        if (!cap) {
            why = "no Gregory end cap on a face at the vertex";
            continue;
        }
        cover.capPatches.push_back(cap->patchIndex);
        out_.patches_[cap->patchIndex].level = cover.level;
        out_.patches_[cap->patchIndex].levelFace = ring.faces[k];
        for (int a = 0; a < 3 && why.empty(); ++a) {
            const Index face = ring.around[k][a];
            if (level.IsFaceHole(face)) continue;
            const auto* around = isolation.patchOn(cover.level, face);
            if (around) {
                out_.patches_[around->patchIndex].level = cover.level;
                out_.patches_[around->patchIndex].levelFace = face;
            }
            const bool boundary =
                std::find(boundaryFaces.begin(), boundaryFaces.end(), std::make_pair(k, a)) != boundaryFaces.end();
            if (!around || isolation.typeOf(*around) != Far::PatchDescriptor::REGULAR ||
                (farTable.GetPatchParam(*around).GetBoundary() != 0) != boundary) {
                ++attempt_.depthFixable;
                why = "2-ring not regular at level " + std::to_string(cover.level) + " (another feature within two rings)";
            }
        }
    }
    return why;
}

}  // namespace osdg2::far
