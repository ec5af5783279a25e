// The OpenSubdiv bridge: adaptive isolation, 2-ring gathering and the patch
// table of regular B-spline, biseptic G2 (Loop 2004) and Gregory fallback
// patches, all control points as stencils over the base cage.
#include "osdg2/far/patch_table.h"

#include "osdg2/stencil/bernstein.h"

#include <opensubdiv/far/patchTableFactory.h>
#include <opensubdiv/far/ptexIndices.h>
#include <opensubdiv/far/stencilTableFactory.h>
#include <opensubdiv/far/topologyDescriptor.h>
#include <opensubdiv/far/topologyRefinerFactory.h>

#include <array>
#include <cmath>
#include <map>
#include <stdexcept>

namespace osdg2::far {

const char* patchKindName(PatchKind kind) {
    switch (kind) {
        case PatchKind::Regular: return "regular";
        case PatchKind::Biseptic: return "biseptic";
        case PatchKind::Gregory: return "gregory";
    }
    return "?";
}

template <class REAL>
void PatchTable::EvaluateBasis(int patch, REAL u, REAL v, REAL wP[], REAL wDu[], REAL wDv[], REAL wDuu[],
                               REAL wDuv[], REAL wDvv[]) const {
    const Patch& p = patches_[patch];
    if (p.kind != PatchKind::Biseptic) {
        farTable_->EvaluateBasis(p.farHandle, u, v, wP, wDu, wDv, wDuu, wDuv, wDvv);
        return;
    }
    double s = u, t = v;
    p.param.Normalize(s, t);
    // Derivative scale as OpenSubdiv's EvaluateBasis: 2^depth, which is
    // 1/size except on the sub-faces of non-quad faces (2/size there), so that
    // all patch kinds of one table share one convention.
    const double scale = static_cast<double>(1 << p.param.GetDepth());
    const stencil::BernsteinValues bu = stencil::evaluateBernstein(7, s);
    const stencil::BernsteinValues bv = stencil::evaluateBernstein(7, t);
    for (int i = 0; i < 8; ++i)
        for (int j = 0; j < 8; ++j) {
            const int k = i * 8 + j;
            if (wP) wP[k] = static_cast<REAL>(bu.value[i] * bv.value[j]);
            if (wDu) wDu[k] = static_cast<REAL>(scale * bu.first[i] * bv.value[j]);
            if (wDv) wDv[k] = static_cast<REAL>(scale * bu.value[i] * bv.first[j]);
            if (wDuu) wDuu[k] = static_cast<REAL>(scale * scale * bu.second[i] * bv.value[j]);
            if (wDuv) wDuv[k] = static_cast<REAL>(scale * scale * bu.first[i] * bv.first[j]);
            if (wDvv) wDvv[k] = static_cast<REAL>(scale * scale * bu.value[i] * bv.second[j]);
        }
}

template void PatchTable::EvaluateBasis<float>(int, float, float, float[], float[], float[], float[], float[],
                                               float[]) const;
template void PatchTable::EvaluateBasis<double>(int, double, double, double[], double[], double[], double[],
                                                double[], double[]) const;

using Index = Far::Index;
using PtexDomain = PatchTable::FaceDomain;

// Locates refined faces in ptex space and finds the patch on each. Quad splits
// keep the parent's orientation (child j has the parent's corner j at its
// local index j); each child of a non-quad base face is a ptex face of its own.
class FaceLocator {
public:
    FaceLocator(const Far::TopologyRefiner& refiner, const Far::PatchTable& table)
        : refiner_(refiner), table_(table), ptex_(refiner), map_(table) {
        levelOffsets_.push_back(0);
        for (int level = 0; level <= refiner.GetMaxLevel(); ++level)
            levelOffsets_.push_back(levelOffsets_.back() + refiner.GetLevel(level).GetNumVertices());
    }

    int controlVertex(int level, Index vertex) const { return levelOffsets_[level] + vertex; }
    int numPtexFaces() const { return ptex_.GetNumFaces(); }

    PtexDomain domain(int level, Index face) const {
        if (level == 0) {
            PtexDomain root;
            root.ptexFace = ptex_.GetFaceId(face);
            return root;
        }
        const Far::TopologyLevel& parentLevel = refiner_.GetLevel(level - 1);
        const Index parent = refiner_.GetLevel(level).GetFaceParentFace(face);
        const Far::ConstIndexArray children = parentLevel.GetFaceChildFaces(parent);
        int j = 0;
        while (j < children.size() && children[j] != face) ++j;
        if (level == 1 && parentLevel.GetFaceVertices(parent).size() != 4) {
            PtexDomain sub;  // each child of a non-quad is a ptex face of its own
            sub.ptexFace = ptex_.GetFaceId(parent) + j;
            return sub;
        }
        PtexDomain d = domain(level - 1, parent);
        d.size *= 0.5;
        d.u0 += (j == 1 || j == 2) ? d.size : 0.0;
        d.v0 += (j >= 2) ? d.size : 0.0;
        return d;
    }

    // The patch that covers exactly `face` of `level`, or null.
    const Far::PatchTable::PatchHandle* patchOn(int level, Index face) const {
        const PtexDomain d = domain(level, face);
        const Far::PatchTable::PatchHandle* handle =
            map_.FindPatch(d.ptexFace, d.u0 + 0.5 * d.size, d.v0 + 0.5 * d.size);
        if (!handle) return nullptr;
        const Far::PatchParam param = table_.GetPatchParam(*handle);
        double u = 0.0, v = 0.0;
        param.Unnormalize(u, v);
        const bool exact = param.GetFaceId() == d.ptexFace && std::abs(param.GetParamFraction() - d.size) < 1e-12 &&
                           std::abs(u - d.u0) < 1e-12 && std::abs(v - d.v0) < 1e-12;
        return exact ? handle : nullptr;
    }

    Far::PatchDescriptor::Type typeOf(const Far::PatchTable::PatchHandle& handle) const {
        return table_.GetPatchDescriptor(handle).GetType();
    }

private:
    const Far::TopologyRefiner& refiner_;
    const Far::PatchTable& table_;
    Far::PtexIndices ptex_;
    Far::PatchMap map_;
    std::vector<int> levelOffsets_;
};

PatchTable::FaceDomain PatchTable::GetFaceDomain(int level, int face) const { return locator_->domain(level, face); }

int PatchTable::FindPatchOnFace(int level, int face) const {
    const Far::PatchTable::PatchHandle* handle = locator_->patchOn(level, face);
    return handle ? handle->patchIndex : -1;
}

namespace {

using GatheredRing = TwoRing;

int indexIn(const Far::ConstIndexArray& array, Index value) {
    for (int i = 0; i < array.size(); ++i)
        if (array[i] == value) return i;
    return -1;
}

Index otherFace(const Far::TopologyLevel& level, Index v0, Index v1, Index face) {
    const Index edge = level.FindEdge(v0, v1);
    if (edge == Far::INDEX_INVALID) return Far::INDEX_INVALID;
    const Far::ConstIndexArray faces = level.GetEdgeFaces(edge);
    if (faces.size() != 2) return Far::INDEX_INVALID;
    return faces[0] == face ? faces[1] : faces[0];
}

}  // namespace

std::string gatherTwoRing(const Far::TopologyLevel& level, Index vertex, GatheredRing& ring) {
    const Far::ConstIndexArray vertexFaces = level.GetVertexFaces(vertex);
    const Far::ConstLocalIndexArray locals = level.GetVertexFaceLocalIndices(vertex);
    const int n = vertexFaces.size();
    ring = GatheredRing();
    ring.valence = n;
    ring.points.assign(6 * n + 1, Far::INDEX_INVALID);
    ring.points[0] = vertex;
    // F_(k+1) is the face whose a01 is F_k's a10 (sharing rule a^k_10 = a^(k+1)_01).
    std::map<Index, int> byPrevious;
    for (int f = 0; f < n; ++f) {
        const Far::ConstIndexArray fv = level.GetFaceVertices(vertexFaces[f]);
        if (fv.size() != 4) return "a face at the vertex is not a quad";
        byPrevious[fv[(locals[f] + 3) % 4]] = f;
    }
    int f = 0;
    for (int k = 0; k < n; ++k) {
        const Index face = vertexFaces[f];
        const int c = locals[f];
        const Far::ConstIndexArray fv = level.GetFaceVertices(face);
        const Index a10 = fv[(c + 1) % 4], a11 = fv[(c + 2) % 4], a01 = fv[(c + 3) % 4];
        const Index g = otherFace(level, a10, a11, face), h = otherFace(level, a11, a01, face);
        if (g == Far::INDEX_INVALID || h == Far::INDEX_INVALID) return "2-ring incomplete at the isolation level";
        const Far::ConstIndexArray gv = level.GetFaceVertices(g), hv = level.GetFaceVertices(h);
        if (gv.size() != 4 || hv.size() != 4) return "2-ring has a non-quad face";
        const int p = indexIn(gv, a11), q = indexIn(hv, a01);
        if (gv[(p + 1) % 4] != a10 || hv[(q + 1) % 4] != a11) return "2-ring orientation is inconsistent";
        const Index a20 = gv[(p + 2) % 4], a21 = gv[(p + 3) % 4], a12 = hv[(q + 2) % 4];
        const Index d = otherFace(level, a11, a21, g);
        if (d == Far::INDEX_INVALID) return "2-ring incomplete at the isolation level";
        const Far::ConstIndexArray dv = level.GetFaceVertices(d);
        const int r = indexIn(dv, a11);
        if (dv.size() != 4 || dv[(r + 1) % 4] != a21 || dv[(r + 3) % 4] != a12) return "2-ring is not a quad grid";
        const Index labels[6] = {a10, a20, a11, a12, a21, dv[(r + 2) % 4]};
        for (int m = 0; m < 6; ++m) ring.points[1 + 6 * k + m] = labels[m];
        ring.faces.push_back(face);
        ring.corners.push_back(c);
        ring.around.push_back({g, h, d});
        const auto next = byPrevious.find(a10);
        if (next == byPrevious.end()) return "faces around the vertex do not close";
        f = next->second;
        if (k + 1 < n && f == 0) return "faces around the vertex do not close";
    }
    if (f != 0) return "faces around the vertex do not close";
    for (int k = 0; k < n; ++k) {  // a^k_20 = a^(k+1)_02 closes the second ring
        const Far::ConstIndexArray hv = level.GetFaceVertices(ring.around[(k + 1) % n][1]);
        const Index a01 = ring.points[1 + 6 * k];
        if (hv[(indexIn(hv, a01) + 3) % 4] != ring.points[1 + 6 * k + 1]) return "2-ring is not a quad grid";
    }
    return "";
}

namespace {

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

struct Candidate {
    int level;
    Index vertex;
};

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

StencilTable flatten(const Far::StencilTableReal<double>& table, int numBaseVertices) {
    StencilTable flat;
    flat.numBaseVertices = numBaseVertices;
    flat.sizes = table.GetSizes();
    flat.offsets = table.GetOffsets();
    flat.indices = table.GetControlIndices();
    flat.weights = table.GetWeights();
    while (flat.numCopies < flat.GetNumStencils() && flat.numCopies < numBaseVertices) {
        const int s = flat.numCopies;
        if (flat.sizes[s] != 1 || flat.indices[flat.offsets[s]] != s || flat.weights[flat.offsets[s]] != 1.0) break;
        ++flat.numCopies;
    }
    return flat;
}

// An independent copy of the refiner's base level: TopologyRefinerFactory's
// copy constructor shares the base level with its source, which would tie the
// table's lifetime to the caller's refiner.
std::unique_ptr<Far::TopologyRefiner> copyBaseLevel(const Far::TopologyRefiner& source) {
    const Far::TopologyLevel& base = source.GetLevel(0);
    std::vector<int> counts, indices, creasePairs, cornerVertices, holes;
    std::vector<float> creaseWeights, cornerWeights;
    for (Index f = 0; f < base.GetNumFaces(); ++f) {
        const Far::ConstIndexArray fv = base.GetFaceVertices(f);
        counts.push_back(fv.size());
        indices.insert(indices.end(), fv.begin(), fv.end());
        if (base.IsFaceHole(f)) holes.push_back(f);
    }
    for (Index e = 0; e < base.GetNumEdges(); ++e) {
        if (base.GetEdgeSharpness(e) <= 0.0f) continue;
        const Far::ConstIndexArray ev = base.GetEdgeVertices(e);
        creasePairs.push_back(ev[0]);
        creasePairs.push_back(ev[1]);
        creaseWeights.push_back(base.GetEdgeSharpness(e));
    }
    for (Index v = 0; v < base.GetNumVertices(); ++v) {
        if (base.GetVertexSharpness(v) <= 0.0f) continue;
        cornerVertices.push_back(v);
        cornerWeights.push_back(base.GetVertexSharpness(v));
    }
    Far::TopologyDescriptor descriptor;
    descriptor.numVertices = base.GetNumVertices();
    descriptor.numFaces = base.GetNumFaces();
    descriptor.numVertsPerFace = counts.data();
    descriptor.vertIndicesPerFace = indices.data();
    descriptor.numCreases = static_cast<int>(creaseWeights.size());
    descriptor.creaseVertexIndexPairs = creasePairs.data();
    descriptor.creaseWeights = creaseWeights.data();
    descriptor.numCorners = static_cast<int>(cornerWeights.size());
    descriptor.cornerVertexIndices = cornerVertices.data();
    descriptor.cornerWeights = cornerWeights.data();
    descriptor.numHoles = static_cast<int>(holes.size());
    descriptor.holeIndices = holes.data();
    using Factory = Far::TopologyRefinerFactory<Far::TopologyDescriptor>;
    std::unique_ptr<Far::TopologyRefiner> copy(
        Factory::Create(descriptor, Factory::Options(source.GetSchemeType(), source.GetSchemeOptions())));
    if (!copy) throw std::runtime_error("OpenSubdiv could not copy the base level");
    return copy;
}

struct Attempt {
    std::unique_ptr<PatchTable> table;
    int depthFixable = 0;  // fallbacks that more isolation could remove
};

}  // namespace

struct PatchTableBuilder {
    static Attempt build(const Far::TopologyRefiner& source, int isolationLevel, const PatchTableOptions& options);
};

Attempt PatchTableBuilder::build(const Far::TopologyRefiner& source, int isolationLevel,
                                 const PatchTableOptions& options) {
    Attempt attempt;
    auto table = std::make_unique<PatchTable>();
    PatchTable& out = *table;
    out.refiner_ = copyBaseLevel(source);
    Far::PatchTableFactory::Options patchOptions(isolationLevel);
    patchOptions.SetEndCapType(Far::PatchTableFactory::Options::ENDCAP_GREGORY_BASIS);
    patchOptions.shareEndCapPatchPoints = false;
    patchOptions.generateVaryingTables = false;
    patchOptions.SetPatchPrecision<double>();
    out.refiner_->RefineAdaptive(patchOptions.GetRefineAdaptiveOptions());
    out.farTable_.reset(Far::PatchTableFactory::Create(*out.refiner_, patchOptions));
    if (!out.farTable_) throw std::runtime_error("OpenSubdiv could not build a patch table");
    out.isolationLevel_ = isolationLevel;
    out.variant_ = options.variant;

    const Far::TopologyRefiner& refiner = *out.refiner_;
    const int numBase = refiner.GetLevel(0).GetNumVertices();
    {
        Far::StencilTableFactoryReal<double>::Options stencilOptions;
        stencilOptions.generateIntermediateLevels = true;
        stencilOptions.generateControlVerts = true;
        stencilOptions.generateOffsets = true;
        std::unique_ptr<const Far::StencilTableReal<double>> vertices(
            Far::StencilTableFactoryReal<double>::Create(refiner, stencilOptions));
        const Far::StencilTableReal<double>* local = out.farTable_->GetLocalPointStencilTable<double>();
        if (local && local->GetNumStencils() > 0) {
            std::unique_ptr<const Far::StencilTableReal<double>> combined(
                Far::StencilTableFactoryReal<double>::AppendLocalPointStencilTable(refiner, vertices.get(), local));
            out.stencils_ = flatten(*combined, numBase);
        } else {
            out.stencils_ = flatten(*vertices, numBase);
        }
    }
    const Far::PatchTable& farTable = *out.farTable_;
    out.locator_ = std::make_shared<const FaceLocator>(refiner, farTable);
    const FaceLocator& isolation = *out.locator_;
    out.numPtexFaces_ = isolation.numPtexFaces();

    // Patches in OpenSubdiv's global order.
    for (int array = 0, global = 0; array < farTable.GetNumPatchArrays(); ++array) {
        const Far::PatchDescriptor descriptor = farTable.GetPatchArrayDescriptor(array);
        PatchKind kind;
        int degree;
        if (descriptor.GetType() == Far::PatchDescriptor::REGULAR) {
            kind = PatchKind::Regular;
            degree = 3;
        } else if (descriptor.GetType() == Far::PatchDescriptor::GREGORY_BASIS) {
            kind = PatchKind::Gregory;
            degree = -1;
        } else {
            throw std::runtime_error("unexpected OpenSubdiv patch type " + std::to_string(descriptor.GetType()));
        }
        for (int p = 0; p < farTable.GetNumPatches(array); ++p, ++global) {
            PatchTable::Patch patch;
            patch.kind = kind;
            patch.degree = degree;
            patch.param = farTable.GetPatchParam(array, p);
            patch.farHandle.arrayIndex = array;
            patch.farHandle.patchIndex = global;
            patch.farHandle.vertIndex = p * descriptor.GetNumControlVertices();
            const Far::ConstIndexArray cvs = farTable.GetPatchVertices(array, p);
            patch.firstControlPoint = static_cast<int>(out.controlPointIndices_.size());
            patch.numControlPoints = cvs.size();
            out.controlPointIndices_.insert(out.controlPointIndices_.end(), cvs.begin(), cvs.end());
            out.patches_.push_back(patch);
        }
    }

    // Extraordinary vertices: cover, or record why not.
    std::vector<double> accumulator(numBase, 0.0);
    std::vector<int> touched;
    for (const Candidate& candidate : extraordinaryVertices(refiner)) {
        const Far::TopologyLevel& level = refiner.GetLevel(candidate.level);
        VertexCoverage coverage;
        coverage.level = candidate.level;
        coverage.levelVertex = candidate.vertex;
        coverage.valence = level.GetVertexEdges(candidate.vertex).size();
        coverage.reason = featureAt(level, candidate.vertex);
        GatheredRing ring;
        if (coverage.reason.empty() && coverage.valence > stencil::kMaxValence)
            coverage.reason = "valence above " + std::to_string(stencil::kMaxValence);
        if (coverage.reason.empty() && candidate.level != isolationLevel) {
            coverage.reason = "not isolated to level " + std::to_string(isolationLevel);
            ++attempt.depthFixable;
        }
        if (coverage.reason.empty()) {
            coverage.reason = gatherTwoRing(level, candidate.vertex, ring);
            if (!coverage.reason.empty()) ++attempt.depthFixable;
        }
        std::vector<int> capPatches;
        if (coverage.reason.empty()) {
            for (int k = 0; k < ring.valence && coverage.reason.empty(); ++k) {
                const auto* cap = isolation.patchOn(candidate.level, ring.faces[k]);
                if (!cap || isolation.typeOf(*cap) != Far::PatchDescriptor::GREGORY_BASIS) {
                    coverage.reason = "no Gregory end cap on a face at the vertex";
                    break;
                }
                capPatches.push_back(cap->patchIndex);
                out.patches_[cap->patchIndex].level = candidate.level;
                out.patches_[cap->patchIndex].levelFace = ring.faces[k];
                for (Index face : ring.around[k]) {
                    const auto* around = isolation.patchOn(candidate.level, face);
                    if (around) {
                        out.patches_[around->patchIndex].level = candidate.level;
                        out.patches_[around->patchIndex].levelFace = face;
                    }
                    if (!around || isolation.typeOf(*around) != Far::PatchDescriptor::REGULAR ||
                        farTable.GetPatchParam(*around).GetBoundary() != 0) {
                        coverage.reason = "2-ring not regular at level " + std::to_string(candidate.level) +
                                          " (another feature within two rings)";
                        ++attempt.depthFixable;
                        break;
                    }
                }
            }
        }
        if (coverage.reason.empty() && !options.g2EndCaps) coverage.reason = "G2 end caps disabled";
        if (!coverage.reason.empty()) {
            out.coverage_.push_back(coverage);
            continue;
        }
        // Cover: compose the cap stencil with the level's vertex stencils.
        const stencil::CapStencil& cap = *stencil::capStencil(ring.valence, options.variant);
        static const int cornerU[4] = {0, 1, 1, 0}, cornerV[4] = {0, 0, 1, 1};
        for (int k = 0; k < ring.valence; ++k) {
            PatchTable::Patch& patch = out.patches_[capPatches[k]];
            patch.kind = PatchKind::Biseptic;
            patch.degree = 7;
            patch.firstControlPoint = static_cast<int>(out.controlPointIndices_.size());
            patch.numControlPoints = 64;
            const int firstStencil = out.stencils_.GetNumStencils();
            out.controlPointIndices_.resize(out.controlPointIndices_.size() + 64);
            std::vector<std::vector<std::pair<int, double>>> rows(64);
            const int c = ring.corners[k];
            for (int row = 0; row < 64; ++row) {
                for (int column = 0; column < cap.columns(); ++column) {
                    const double w = cap.sectorWeight(k, row, column);
                    if (w == 0.0) continue;
                    const int cv = isolation.controlVertex(candidate.level, ring.points[column]);
                    const StencilTable& s = out.stencils_;
                    for (int e = s.offsets[cv]; e < s.offsets[cv] + s.sizes[cv]; ++e) {
                        if (accumulator[s.indices[e]] == 0.0) touched.push_back(s.indices[e]);
                        accumulator[s.indices[e]] += w * s.weights[e];
                    }
                }
                for (int base : touched) {
                    rows[row].push_back({base, accumulator[base]});
                    accumulator[base] = 0.0;
                }
                touched.clear();
                // Cap (u,v) = (i/7, j/7) -> the face's ptex frame, EV at corner c.
                const int i = row / 8, j = row % 8;
                const int du1 = cornerU[(c + 1) % 4] - cornerU[c], dv1 = cornerV[(c + 1) % 4] - cornerV[c];
                const int du3 = cornerU[(c + 3) % 4] - cornerU[c], dv3 = cornerV[(c + 3) % 4] - cornerV[c];
                const int I = 7 * cornerU[c] + i * du1 + j * du3, J = 7 * cornerV[c] + i * dv1 + j * dv3;
                out.controlPointIndices_[patch.firstControlPoint + I * 8 + J] = firstStencil + row;
            }
            for (const auto& row : rows) {
                out.stencils_.offsets.push_back(static_cast<int>(out.stencils_.indices.size()));
                out.stencils_.sizes.push_back(static_cast<int>(row.size()));
                for (const auto& [base, weight] : row) {
                    out.stencils_.indices.push_back(base);
                    out.stencils_.weights.push_back(weight);
                }
            }
        }
        coverage.covered = true;
        out.coverage_.push_back(coverage);
    }
    out.stencils_.weightsFloat.assign(out.stencils_.weights.begin(), out.stencils_.weights.end());
    attempt.table = std::move(table);
    return attempt;
}

std::unique_ptr<PatchTable> PatchTableFactory::Create(const Far::TopologyRefiner& refiner, Options options) {
    if (options.variant == stencil::Variant::Proxy)
        throw std::invalid_argument("the patch table takes biseptic caps only (variant proxy is a stencil-level output)");
    if (options.isolationLevel > 0) return PatchTableBuilder::build(refiner, options.isolationLevel, options).table;
    Attempt best;
    for (int level = 2; level <= Options::kMaxAutomaticLevel; ++level) {
        best = PatchTableBuilder::build(refiner, level, options);
        if (best.depthFixable == 0 || !options.g2EndCaps) break;
    }
    return std::move(best.table);
}

}  // namespace osdg2::far
