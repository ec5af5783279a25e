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

#include <algorithm>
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

namespace {
void requireTopology(bool kept, const char* call) {
    if (!kept)
        throw std::logic_error(std::string("PatchTable::") + call +
                               " needs the table's topology: build it with Options::keepTopology = true");
}
}  // namespace

const Far::TopologyRefiner& PatchTable::GetRefiner() const {
    requireTopology(refiner_ != nullptr, "GetRefiner");
    return *refiner_;
}

PatchTable::FaceDomain PatchTable::GetFaceDomain(int level, int face) const {
    requireTopology(locator_ != nullptr, "GetFaceDomain");
    return locator_->domain(level, face);
}

int PatchTable::FindPatchOnFace(int level, int face) const {
    requireTopology(locator_ != nullptr, "FindPatchOnFace");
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

// The flat table: the base vertices as identity stencils (so that the table
// alone maps the cage to every control point), then OpenSubdiv's stencils of
// the refined vertices and local points, whose indices already count the base
// vertices first.
// Room is reserved for `extraRows` and `extraEntries` more (the caps), so that
// the table does not move while they are appended.
StencilTable flatten(const Far::StencilTableReal<double>& table, int numBaseVertices, std::size_t extraRows,
                     std::size_t extraEntries) {
    StencilTable flat;
    flat.numBaseVertices = numBaseVertices;
    flat.numCopies = numBaseVertices;
    const std::size_t rows = numBaseVertices + table.GetNumStencils() + extraRows;
    const std::size_t entries = numBaseVertices + table.GetControlIndices().size() + extraEntries;
    flat.sizes.reserve(rows);
    flat.offsets.reserve(rows);
    flat.indices.reserve(entries);
    flat.weights.reserve(entries);
    flat.sizes.assign(numBaseVertices, 1);
    flat.offsets.resize(numBaseVertices);
    for (int v = 0; v < numBaseVertices; ++v) flat.offsets[v] = v;
    flat.indices = flat.offsets;
    flat.weights.assign(numBaseVertices, 1.0);
    flat.sizes.insert(flat.sizes.end(), table.GetSizes().begin(), table.GetSizes().end());
    for (const Far::Index offset : table.GetOffsets()) flat.offsets.push_back(numBaseVertices + offset);
    flat.indices.insert(flat.indices.end(), table.GetControlIndices().begin(), table.GetControlIndices().end());
    // Only as many weights as indices: without control vertices Far leaves
    // theirs at the end of its weight array (measured: numBaseVertices extra).
    const std::size_t count = table.GetControlIndices().size();
    if (table.GetWeights().size() < count) throw std::runtime_error("OpenSubdiv stencil table with fewer weights than indices");
    flat.weights.insert(flat.weights.end(), table.GetWeights().begin(), table.GetWeights().begin() + count);
    return flat;
}

// An independent copy of a refiner's base level with its full topology (every
// relation, local index and tag copied as it is), so that OpenSubdiv skips
// rebuilding edges and orderings from the face-vertices: on a 1M-face cage
// that rebuild costs more than the adaptive refinement itself. The factory's
// specializations follow, outside this namespace.
struct BaseLevelSource {
    const Far::TopologyLevel& level;
};

}  // namespace
}  // namespace osdg2::far

namespace OpenSubdiv {
namespace OPENSUBDIV_VERSION {
namespace Far {

using osdg2::far::BaseLevelSource;

template <>
bool TopologyRefinerFactory<BaseLevelSource>::resizeComponentTopology(TopologyRefiner& refiner,
                                                                      const BaseLevelSource& source) {
    const TopologyLevel& level = source.level;
    setNumBaseVertices(refiner, level.GetNumVertices());
    setNumBaseFaces(refiner, level.GetNumFaces());
    setNumBaseEdges(refiner, level.GetNumEdges());
    for (Index f = 0; f < level.GetNumFaces(); ++f) setNumBaseFaceVertices(refiner, f, level.GetFaceVertices(f).size());
    for (Index e = 0; e < level.GetNumEdges(); ++e) setNumBaseEdgeFaces(refiner, e, level.GetEdgeFaces(e).size());
    for (Index v = 0; v < level.GetNumVertices(); ++v) {
        setNumBaseVertexFaces(refiner, v, level.GetVertexFaces(v).size());
        setNumBaseVertexEdges(refiner, v, level.GetVertexEdges(v).size());
    }
    return true;
}

template <>
bool TopologyRefinerFactory<BaseLevelSource>::assignComponentTopology(TopologyRefiner& refiner,
                                                                      const BaseLevelSource& source) {
    const TopologyLevel& level = source.level;
    auto copy = [](auto from, auto to) { std::copy(from.begin(), from.end(), to.begin()); };
    for (Index f = 0; f < level.GetNumFaces(); ++f) {
        copy(level.GetFaceVertices(f), getBaseFaceVertices(refiner, f));
        copy(level.GetFaceEdges(f), getBaseFaceEdges(refiner, f));
    }
    for (Index e = 0; e < level.GetNumEdges(); ++e) {
        copy(level.GetEdgeVertices(e), getBaseEdgeVertices(refiner, e));
        copy(level.GetEdgeFaces(e), getBaseEdgeFaces(refiner, e));
        copy(level.GetEdgeFaceLocalIndices(e), getBaseEdgeFaceLocalIndices(refiner, e));
        if (level.IsEdgeNonManifold(e)) setBaseEdgeNonManifold(refiner, e, true);
    }
    for (Index v = 0; v < level.GetNumVertices(); ++v) {
        copy(level.GetVertexFaces(v), getBaseVertexFaces(refiner, v));
        copy(level.GetVertexEdges(v), getBaseVertexEdges(refiner, v));
        copy(level.GetVertexFaceLocalIndices(v), getBaseVertexFaceLocalIndices(refiner, v));
        copy(level.GetVertexEdgeLocalIndices(v), getBaseVertexEdgeLocalIndices(refiner, v));
        if (level.IsVertexNonManifold(v)) setBaseVertexNonManifold(refiner, v, true);
    }
    return true;
}

template <>
bool TopologyRefinerFactory<BaseLevelSource>::assignComponentTags(TopologyRefiner& refiner,
                                                                  const BaseLevelSource& source) {
    const TopologyLevel& level = source.level;
    for (Index e = 0; e < level.GetNumEdges(); ++e)
        if (level.GetEdgeSharpness(e) > 0.0f) setBaseEdgeSharpness(refiner, e, level.GetEdgeSharpness(e));
    for (Index v = 0; v < level.GetNumVertices(); ++v)
        if (level.GetVertexSharpness(v) > 0.0f) setBaseVertexSharpness(refiner, v, level.GetVertexSharpness(v));
    for (Index f = 0; f < level.GetNumFaces(); ++f)
        if (level.IsFaceHole(f)) setBaseFaceHole(refiner, f, true);
    return true;
}

template <>
bool TopologyRefinerFactory<BaseLevelSource>::assignFaceVaryingTopology(TopologyRefiner&, const BaseLevelSource&) {
    return true;
}

template <>
void TopologyRefinerFactory<BaseLevelSource>::reportInvalidTopology(TopologyError, const char*,
                                                                    const BaseLevelSource&) {}

}  // namespace Far
}  // namespace OPENSUBDIV_VERSION
}  // namespace OpenSubdiv

namespace osdg2::far {
namespace {

// A refiner to refine adaptively: an independent copy of the base level when
// the table keeps it (TopologyRefinerFactory's copy constructor shares the
// base level with its source, which would tie the table's lifetime to the
// caller's refiner), else that shared copy, used during construction only
// (refinement leaves the shared base level as it is).
std::unique_ptr<Far::TopologyRefiner> refinerToRefine(const Far::TopologyRefiner& source, bool independent) {
    std::unique_ptr<Far::TopologyRefiner> copy;
    if (independent) {
        using Factory = Far::TopologyRefinerFactory<BaseLevelSource>;
        copy.reset(Factory::Create(BaseLevelSource{source.GetLevel(0)},
                                   Factory::Options(source.GetSchemeType(), source.GetSchemeOptions())));
    } else {
        copy.reset(Far::TopologyRefinerFactory<Far::TopologyDescriptor>::Create(source));
    }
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
    std::unique_ptr<Far::TopologyRefiner> refined = refinerToRefine(source, options.keepTopology);
    Far::PatchTableFactory::Options patchOptions(isolationLevel);
    patchOptions.SetEndCapType(Far::PatchTableFactory::Options::ENDCAP_GREGORY_BASIS);
    patchOptions.shareEndCapPatchPoints = false;
    patchOptions.generateVaryingTables = false;
    patchOptions.SetPatchPrecision<double>();
    refined->RefineAdaptive(patchOptions.GetRefineAdaptiveOptions());
    out.farTable_.reset(Far::PatchTableFactory::Create(*refined, patchOptions));
    if (!out.farTable_) throw std::runtime_error("OpenSubdiv could not build a patch table");
    out.isolationLevel_ = isolationLevel;
    out.variant_ = options.variant;

    const Far::TopologyRefiner& refiner = *refined;
    const int numBase = refiner.GetLevel(0).GetNumVertices();
    // Every Gregory patch may become a biseptic one: 64 more control points,
    // each a stencil of (typically) a few dozen base vertices. Only reserved
    // (address space); the pages are touched as the caps are written.
    std::size_t numGregory = 0;
    for (int array = 0; array < out.farTable_->GetNumPatchArrays(); ++array)
        if (out.farTable_->GetPatchArrayDescriptor(array).GetType() == Far::PatchDescriptor::GREGORY_BASIS)
            numGregory += out.farTable_->GetNumPatches(array);
    const Far::StencilTableReal<double>* localPoints = out.farTable_->GetLocalPointStencilTable<double>();
    const int numLocalPoints = localPoints ? localPoints->GetNumStencils() : 0;
    const std::size_t capRows = 64 * numGregory, capEntries = 96 * capRows;
    {
        // The refined vertices now; the Gregory patches' local points once
        // the coverage is known (below).
        Far::StencilTableFactoryReal<double>::Options stencilOptions;
        stencilOptions.generateIntermediateLevels = true;
        stencilOptions.generateControlVerts = false;  // flatten adds them as identity rows
        stencilOptions.generateOffsets = true;
        std::unique_ptr<const Far::StencilTableReal<double>> vertices(
            Far::StencilTableFactoryReal<double>::Create(refiner, stencilOptions));
        const std::size_t localEntries = 20 * static_cast<std::size_t>(numLocalPoints);
        out.stencils_ = flatten(*vertices, numBase, numLocalPoints + capRows, localEntries + capEntries);
    }
    const Far::PatchTable& farTable = *out.farTable_;
    out.locator_ = std::make_shared<const FaceLocator>(refiner, farTable);
    const FaceLocator& isolation = *out.locator_;
    out.numPtexFaces_ = isolation.numPtexFaces();

    // Patches in OpenSubdiv's global order; the control point indices start
    // as Far's (one block, arrays in order), the biseptic ones are appended.
    const std::vector<Far::Index>& farVertices = farTable.GetPatchControlVerticesTable();
    out.controlPointIndices_.reserve(farVertices.size() + capRows);
    out.controlPointIndices_.assign(farVertices.begin(), farVertices.end());
    out.patches_.reserve(farTable.GetNumPatchesTotal());
    for (int array = 0, global = 0; array < farTable.GetNumPatchArrays(); ++array) {
        const Far::PatchDescriptor descriptor = farTable.GetPatchArrayDescriptor(array);
        PatchTable::Patch patch;
        if (descriptor.GetType() == Far::PatchDescriptor::REGULAR) {
            patch.kind = PatchKind::Regular;
            patch.degree = 3;
        } else if (descriptor.GetType() == Far::PatchDescriptor::GREGORY_BASIS) {
            patch.kind = PatchKind::Gregory;
            patch.degree = -1;
        } else {
            throw std::runtime_error("unexpected OpenSubdiv patch type " + std::to_string(descriptor.GetType()));
        }
        patch.numControlPoints = descriptor.GetNumControlVertices();
        patch.farHandle.arrayIndex = array;
        const int arrayStart = farTable.GetNumPatches(array) > 0
                                   ? static_cast<int>(farTable.GetPatchArrayVertices(array).begin() - farVertices.data())
                                   : 0;
        for (int p = 0; p < farTable.GetNumPatches(array); ++p, ++global) {
            patch.param = farTable.GetPatchParam(array, p);
            patch.farHandle.patchIndex = global;
            patch.farHandle.vertIndex = p * patch.numControlPoints;
            patch.firstControlPoint = arrayStart + patch.farHandle.vertIndex;
            out.patches_.push_back(patch);
        }
    }

    // Extraordinary vertices: cover, or record why not. First every vertex's
    // coverage and, for those covered, the support of its 2-ring in the base
    // cage, so that the table grows once; then the caps are composed.
    struct Cover {
        std::shared_ptr<const stencil::CapStencil> cap;
        TwoRing ring;
        std::vector<int> capPatches;
        std::vector<int> support;           // base vertices, in order of first appearance
        std::vector<int> columnStart;       // 2-ring column c's entries: [columnStart[c], columnStart[c+1])
        std::vector<int> columnSlot;        // entry -> slot in support
        std::vector<double> columnWeight;   // entry -> weight of that base vertex
    };
    std::vector<Cover> covers;
    std::vector<int> supportSlot(numBase, -1);  // base vertex -> slot in the current support, -1 elsewhere
    std::size_t newRows = 0, newEntries = 0;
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
        if (coverage.reason.empty() && coverage.valence < stencil::kMinValence)
            coverage.reason = "valence " + std::to_string(coverage.valence) + " (caps take " +
                              std::to_string(stencil::kMinValence) + ".." + std::to_string(stencil::kMaxValence) + ")";
        if (coverage.reason.empty() && candidate.level != isolationLevel) {
            coverage.reason = "not isolated to level " + std::to_string(isolationLevel);
            ++attempt.depthFixable;
        }
        if (coverage.reason.empty()) {
            coverage.reason = gatherTwoRing(level, candidate.vertex, ring);
            if (!coverage.reason.empty()) ++attempt.depthFixable;
        }
        Cover cover;
        std::vector<int>& capPatches = cover.capPatches;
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
        cover.cap = stencil::capStencil(ring.valence, options.variant);
        const StencilTable& levelStencils = out.stencils_;
        cover.columnStart.assign(cover.cap->columns() + 1, 0);
        for (int column = 0; column < cover.cap->columns(); ++column) {
            const int cv = isolation.controlVertex(candidate.level, ring.points[column]);
            for (int e = levelStencils.offsets[cv]; e < levelStencils.offsets[cv] + levelStencils.sizes[cv]; ++e) {
                int& slot = supportSlot[levelStencils.indices[e]];
                if (slot < 0) {
                    slot = static_cast<int>(cover.support.size());
                    cover.support.push_back(levelStencils.indices[e]);
                }
                cover.columnSlot.push_back(slot);
                cover.columnWeight.push_back(levelStencils.weights[e]);
            }
            cover.columnStart[column + 1] = static_cast<int>(cover.columnSlot.size());
        }
        for (int base : cover.support) supportSlot[base] = -1;
        newRows += 64 * static_cast<std::size_t>(ring.valence);
        newEntries += 64 * static_cast<std::size_t>(ring.valence) * cover.support.size();
        cover.ring = std::move(ring);
        covers.push_back(std::move(cover));
        coverage.covered = true;
        out.coverage_.push_back(coverage);
    }
    // The Gregory patches' local points (Far's local point stencils, over the
    // refined vertices) composed with the vertex stencils, for the patches
    // that stay Gregory. The caps' Gregory points are never referenced and
    // get empty stencils: Far's AppendLocalPointStencilTable composes every
    // one, which takes minutes at valence 360.
    if (numLocalPoints > 0) {
        const int firstLocalPoint = refiner.GetNumVerticesTotal();
        std::vector<char> replaced(out.patches_.size(), 0), used(numLocalPoints, 0);
        for (const Cover& cover : covers)
            for (int p : cover.capPatches) replaced[p] = 1;
        for (std::size_t p = 0; p < out.patches_.size(); ++p) {
            const PatchTable::Patch& patch = out.patches_[p];
            if (patch.kind != PatchKind::Gregory || replaced[p]) continue;
            for (int k = 0; k < patch.numControlPoints; ++k) {
                const int cv = out.controlPointIndices_[patch.firstControlPoint + k];
                if (cv >= firstLocalPoint) used[cv - firstLocalPoint] = 1;
            }
        }
        StencilTable& stencils = out.stencils_;
        std::vector<int> support;
        std::vector<double> sums;
        for (int i = 0; i < numLocalPoints; ++i) {
            stencils.offsets.push_back(static_cast<int>(stencils.indices.size()));
            if (used[i]) {
                const Far::StencilReal<double> local = localPoints->GetStencil(i);
                for (int j = 0; j < local.GetSize(); ++j) {
                    const int row = local.GetVertexIndices()[j];
                    const double w = local.GetWeights()[j];
                    for (int e = stencils.offsets[row]; e < stencils.offsets[row] + stencils.sizes[row]; ++e) {
                        int& slot = supportSlot[stencils.indices[e]];
                        if (slot < 0) {
                            slot = static_cast<int>(support.size());
                            support.push_back(stencils.indices[e]);
                            sums.push_back(0.0);
                        }
                        sums[slot] += w * stencils.weights[e];
                    }
                }
                for (std::size_t k = 0; k < support.size(); ++k) {
                    supportSlot[support[k]] = -1;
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
    {
        StencilTable& stencils = out.stencils_;
        stencils.sizes.reserve(stencils.sizes.size() + newRows);
        stencils.offsets.reserve(stencils.offsets.size() + newRows);
        stencils.indices.reserve(stencils.indices.size() + newEntries);
        stencils.weights.reserve(stencils.weights.size() + newEntries);
        out.controlPointIndices_.reserve(out.controlPointIndices_.size() + newRows);
    }

    // Compose each cap stencil with the level's vertex stencils. Row r of
    // sector k is sum_c W(r, c) S(rot_k^-1(c)), W the sector-0 weights
    // (CapStencil::sectorWeight) and S(c) the base stencil of 2-ring column
    // c; summed for eight rows at a time, rows contiguous. The sums carry
    // their rounding errors along (Knuth's two-sum) and add them at the end:
    // summed plainly, the rows of valence-64 caps were off affine invariance
    // by 6e-15 (long double sums cost a fifth of the construction).
    static const int cornerU[4] = {0, 1, 1, 0}, cornerV[4] = {0, 0, 1, 1};
    std::vector<double> sums;  // slot -> 8 sums, then their 8 rounding errors
    for (const Cover& cover : covers) {
        const stencil::CapStencil& cap = *cover.cap;
        const TwoRing& ring = cover.ring;
        const int n = ring.valence;
        // Neighbouring sectors share their common boundary: C^k(u,0) =
        // C^(k+1)(0,u), point (i,0) of patch k is point (0,i) of patch k+1
        // (CapStencil's convention), and the centre is common to all. Those
        // points get one stencil, so the caps meet exactly (bitwise) and the
        // update does not compute them twice. Checked on the weights first.
        double sharingGap = 0.0;
        for (int i = 0; i < 8; ++i)
            for (int column = 0; column < cap.columns(); ++column)
                sharingGap = std::max(sharingGap,
                                      std::abs(cap.sectorWeight(0, i * 8, column) - cap.sectorWeight(1, i, column)));
        const bool shareEdges = sharingGap <= 1e-12;
        std::vector<int> stencilOf(64 * static_cast<std::size_t>(n), -1);  // (sector, point) -> stencil
        const std::size_t m = cover.support.size();
        for (int k = 0; k < n; ++k) {
            PatchTable::Patch& patch = out.patches_[cover.capPatches[k]];
            patch.kind = PatchKind::Biseptic;
            patch.degree = 7;
            patch.firstControlPoint = static_cast<int>(out.controlPointIndices_.size());
            patch.numControlPoints = 64;
            out.controlPointIndices_.resize(out.controlPointIndices_.size() + 64);
            if (shareEdges && k > 0)
                for (int i = 0; i < 8; ++i) stencilOf[64 * k + i] = stencilOf[64 * (k - 1) + i * 8];
            if (shareEdges && k == n - 1 && k > 0)
                for (int i = 1; i < 8; ++i) stencilOf[64 * k + i * 8] = stencilOf[i];
            // Eight rows at a time, so that the sums stay in cache for large supports.
            constexpr int kBlock = 8;
            for (int r0 = 0; r0 < 64; r0 += kBlock) {
                sums.assign(2 * kBlock * m, 0.0);
                for (int column = 0; column < cap.columns(); ++column) {
                    const int label = column == 0 ? 0 : 1 + 6 * (((column - 1) / 6 + k) % n) + (column - 1) % 6;
                    // A local copy of the weights and sums beside their errors
                    // in one block: no aliasing, so the eight lanes vectorize.
                    double w[kBlock];
                    std::copy_n(cap.weights.col(column).data() + r0, kBlock, w);
                    for (int e = cover.columnStart[label]; e < cover.columnStart[label + 1]; ++e) {
                        double* block = &sums[2 * kBlock * static_cast<std::size_t>(cover.columnSlot[e])];
                        const double scale = cover.columnWeight[e];
                        for (int r = 0; r < kBlock; ++r) {
                            const double term = scale * w[r], total = block[r] + term, back = total - block[r];
                            block[kBlock + r] += (block[r] - (total - back)) + (term - back);
                            block[r] = total;
                        }
                    }
                }
                for (int r = r0; r < r0 + kBlock; ++r) {
                    int& stencilIndex = stencilOf[64 * k + r];
                    if (stencilIndex >= 0) continue;
                    StencilTable& stencils = out.stencils_;
                    stencilIndex = stencils.GetNumStencils();
                    stencils.offsets.push_back(static_cast<int>(stencils.indices.size()));
                    for (std::size_t slot = 0; slot < m; ++slot) {
                        const double* block = &sums[2 * kBlock * slot];
                        const double weight = block[r - r0] + block[kBlock + r - r0];
                        if (weight == 0.0) continue;
                        stencils.indices.push_back(cover.support[slot]);
                        stencils.weights.push_back(weight);
                    }
                    stencils.sizes.push_back(static_cast<int>(stencils.indices.size()) - stencils.offsets.back());
                }
            }
            const int c = ring.corners[k];
            for (int r = 0; r < 64; ++r) {
                const int stencilIndex = stencilOf[64 * k + r];
                // Cap (u,v) = (i/7, j/7) -> the face's ptex frame, EV at corner c.
                const int i = r / 8, j = r % 8;
                const int du1 = cornerU[(c + 1) % 4] - cornerU[c], dv1 = cornerV[(c + 1) % 4] - cornerV[c];
                const int du3 = cornerU[(c + 3) % 4] - cornerU[c], dv3 = cornerV[(c + 3) % 4] - cornerV[c];
                const int I = 7 * cornerU[c] + i * du1 + j * du3, J = 7 * cornerV[c] + i * dv1 + j * dv3;
                out.controlPointIndices_[patch.firstControlPoint + I * 8 + J] = stencilIndex;
            }
        }
    }
    out.stencils_.weightsFloat.assign(out.stencils_.weights.begin(), out.stencils_.weights.end());
    if (options.keepTopology)
        out.refiner_ = std::move(refined);
    else
        out.locator_.reset();  // it refers to the refiner, which goes now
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
