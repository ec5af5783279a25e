// The G2 patch table: OpenSubdiv's adaptive patch table with the Gregory end
// caps around smooth interior extraordinary vertices replaced by Loop's
// biseptic G2 caps. Shapes and names follow Far::PatchTable,
// Far::PatchTableFactory and Far::PatchMap so that an OpenSubdiv user swaps it
// in for Gregory end caps.
#pragma once

#include "osdg2/stencil/cap_stencil.h"
#include "osdg2/stencil/spectral_cap.h"

#include <opensubdiv/far/patchMap.h>
#include <opensubdiv/far/patchTable.h>
#include <opensubdiv/far/topologyRefiner.h>

#include <array>
#include <cstddef>
#include <map>
#include <memory>
#include <string>
#include <vector>

namespace osdg2::far {

class FaceLocator;

// BisepticModes: a biseptic cap patch of a low-pass table
// (PatchTableOptions::lowPassModes), given by its cap's mode patches:
// 64 (2K+1) control points, patch k = sum_b phase_b (points 64 b .. 64 b + 63)
// with the phases of PatchTable::GetModePhases (stencil::modePhases).
enum class PatchKind { Regular, Biseptic, Gregory, BisepticModes };
// "regular", "biseptic", "gregory", "biseptic-modes".
const char* patchKindName(PatchKind kind);

// Stage 2's interior caps, evaluated per vertex in the frequency domain
// (stencil::SpectralCap) instead of stored as rows: O(n) numbers per cap
// and per valence, where rows take O(n^2) per cap. Cap c has valence n =
// tables[tableOf[c]]->valence(), its 2-ring is ringPoints[ringOffsets[c] ..
// + 6n+1) (stage-1 control points in CapStencil's column order), and its
// points are numbered firstPoint + pointOffsets[c] .. + pointOffsets[c+1];
// point i is point sources[i] % 64 of the cap's patch sources[i] / 64.
// Neighbouring patches share their common edge points (one number each),
// so they meet bitwise.
//
// With lowPassModes = L >= 0 (the paper's low-pass filter, Section 11) a
// cap's points are instead its K = stencil::keptModes(n, L) mode patches,
// 64 (2K+1) points (SpectralCap::evaluateLowPass's modePoints), then its
// filtered 2-ring, columns 1..6n (6n points), and sources is empty.
struct SpectralCaps {
    int firstPoint = 0;  // the control point of sources[0] (of cap 0's first point)
    int lowPassModes = -1;
    std::vector<std::shared_ptr<const stencil::SpectralCap>> tables;  // one per valence in use
    std::vector<int> tableOf, ringOffsets, ringPoints, pointOffsets, sources;

    int GetNumCaps() const { return static_cast<int>(tableOf.size()); }
    int GetNumPoints() const {
        return lowPassModes < 0 ? static_cast<int>(sources.size()) : pointOffsets.empty() ? 0 : pointOffsets.back();
    }
    // The cap of point i (0 <= i < GetNumPoints()).
    int CapOfPoint(int i) const;
    // Point i as a row over stage-1 control points (the dense weights of
    // its valence's CapStencil, rotated to its patch): appended to indices
    // and weights, zero weights left out.
    void AppendRow(int i, std::vector<int>& indices, std::vector<double>& weights) const;

private:
    void appendLowPassRow(int cap, int local, std::vector<int>& indices, std::vector<double>& weights) const;
};

// Every control point as a stencil, in Far::StencilTable's flat form:
// stencil s has sizes[s] entries starting at offsets[s] in indices and
// weights. Two stages, as Far's vertex and local point stencil tables:
// - stencils below FirstLocalPoint() are over base vertices (indices <
//   numBaseVertices): the base vertices themselves, then the refined
//   vertices (Far's stencils);
// - the last numLocalPoints stencils are local points over the control
//   points below FirstLocalPoint() (the refined vertices at their level): the
//   Gregory points of the end caps that stay (Far's local point stencils)
//   and the points of boundary and crease fans (their cap stencils);
// - then the interior caps' points, caps.GetNumPoints() of them, after the
//   GetNumStencils() rows (SpectralCaps): GetNumControlPoints() in all.
// Evaluate the first stage from the base cage, then the second from the
// first (osd::CpuEvaluator::EvalStencils does both). denseCapStencils()
// writes the caps as rows, baseCageStencils() composes everything into a
// single stage over the base cage (both on request: O(n^2) per cap).
struct StencilTable {
    int numBaseVertices = 0;
    // The first numCopies stencils are the identity (stencil s = base vertex
    // s, weight 1): evaluators may copy them instead of summing. The 20
    // Gregory points of each OpenSubdiv end cap a biseptic cap replaced keep
    // their place in the numbering but no patch uses them: their stencils are
    // empty (value 0).
    int numCopies = 0;
    // Rows of the second stage; 0 for a single-stage table.
    int numLocalPoints = 0;
    std::vector<int> sizes, offsets, indices;
    std::vector<double> weights;
    std::vector<float> weightsFloat;
    SpectralCaps caps;

    // Rows (Far's meaning); the control points are GetNumControlPoints().
    int GetNumStencils() const { return static_cast<int>(sizes.size()); }
    int GetNumControlPoints() const { return GetNumStencils() + caps.GetNumPoints(); }
    int FirstLocalPoint() const { return GetNumStencils() - numLocalPoints; }
    // The control point stencil 0 computes: 0 when the table starts with the
    // base vertices' identity rows, numBaseVertices for a Far-shaped table
    // (Far::StencilTableFactory's default: the rows after the base vertices).
    int FirstControlPoint() const { return numBaseVertices - numCopies; }

    // Far::StencilTable's accessors (float weights), for OpenSubdiv's own
    // Osd::CpuEvaluator::EvalStencils(src, srcDesc, dst, dstDesc, &table).
    // That evaluator applies one stage of stencils that computes the points
    // after the base vertices, so these throw std::logic_error for a table
    // of another form (identity rows or two stages: the patch table's own;
    // StencilTableFactory's tables have Far's form) or without float weights.
    const std::vector<int>& GetSizes() const { return requireFarForm("GetSizes"), sizes; }
    const std::vector<int>& GetOffsets() const { return requireFarForm("GetOffsets"), offsets; }
    const std::vector<int>& GetControlIndices() const { return requireFarForm("GetControlIndices"), indices; }
    const std::vector<float>& GetWeights() const { return requireFarForm("GetWeights"), weightsFloat; }

private:
    void requireFarForm(const char* accessor) const;
};

// The same control points with the interior caps as second-stage rows over
// their 2-rings (caps empty, numLocalPoints grown by their points): the
// form of Far's local point stencils, for evaluators that apply rows only.
StencilTable denseCapStencils(const StencilTable& table);

// The same control points as one stage over the base cage (numLocalPoints =
// 0, no caps): each local point's stencil composed with the stencils it
// refers to, summed with compensation (two-sum) so that every weight is
// rounded once. This is the form of Far's single stencil table, for
// consumers that apply stencils to the base cage only.
StencilTable baseCageStencils(const StencilTable& table);

struct PatchTableOptions {
    PatchTableOptions() = default;
    // Far::PatchTableFactory::Options(maxIsolation): one isolation depth for
    // every feature (isolationLevel = maxIsolation, secondaryLevel 0).
    explicit PatchTableOptions(int maxIsolation) : isolationLevel(maxIsolation) {}

    // Far's end-cap selection: biseptic G2 caps (osdg2's; in a port, the one
    // option to change), or OpenSubdiv's Gregory basis end caps everywhere.
    // The same setting as g2EndCaps.
    enum EndCapType { ENDCAP_G2, ENDCAP_GREGORY_BASIS };
    void SetEndCapType(EndCapType type) { g2EndCaps = type == ENDCAP_G2; }
    EndCapType GetEndCapType() const { return g2EndCaps ? ENDCAP_G2 : ENDCAP_GREGORY_BASIS; }

    // The refinement the table is built on, as Far's GetRefineAdaptiveOptions:
    // refine with it before Create and Create uses that refinement (so Far's
    // StencilTableFactory on the same refiner matches the table's points).
    // Throws std::logic_error for automatic isolation (isolationLevel 0),
    // whose depth depends on the mesh.
    OpenSubdiv::Far::TopologyRefiner::AdaptiveOptions GetRefineAdaptiveOptions() const;

    // Two isolation depths, as Far::TopologyRefiner::AdaptiveOptions'
    // isolationLevel and secondaryLevel: sharp and semi-sharp features are
    // isolated to isolationLevel, smooth extraordinary vertices to
    // secondaryLevel, so that the patch count grows only near creases.
    // isolationLevel 0: automatic, the larger of secondaryLevel and the level
    // at which every semi-sharp crease or corner at an extraordinary vertex
    // has decayed to smooth (ceil of its sharpness; at most kMaxIsolationLevel).
    int isolationLevel = 0;
    // 0: with isolationLevel 0, automatic: the smallest level >= 2 at which
    // every smooth interior extraordinary vertex has a regular 2-ring (at most
    // kMaxAutomaticLevel); with isolationLevel set, equal to it (one depth
    // for all features, Far's default).
    int secondaryLevel = 0;
    stencil::Variant variant = stencil::kDefaultVariant;
    // false: keep OpenSubdiv's Gregory end caps everywhere (the baseline).
    bool g2EndCaps = true;
    // false (the default): like Far::PatchTable, the table keeps no topology;
    // construction refines a copy that shares the caller's base level (as
    // Far::TopologyRefinerFactory's copy does) and drops it. true: the table
    // keeps its own adaptively refined copy of the base level (an independent
    // copy costs about a third of the construction and as much memory as the
    // refiner) for GetRefiner, GetFaceDomain and FindPatchOnFace, and what
    // uses them: osd::sharedEdges, measureEdgeContinuity, measureFairness.
    // Without it those calls throw std::logic_error.
    bool keepTopology = false;
    // Far's option: regular patches along infinitely sharp creases, as along
    // boundaries. Only true is supported (each side of such a crease is
    // capped as a boundary fan): false throws std::invalid_argument.
    bool useInfSharpPatch = true;
    // Far's face-varying options: OpenSubdiv's face-varying patches of the
    // refiner's channels (all, or numFVarChannels of fvarChannelIndices) in
    // the table, at the vertex patches' handles (PatchTable's
    // GetPatchFVarValues, EvaluateBasisFaceVarying), for every Sdc
    // FVarLinearInterpolation mode, as Far builds them:
    // generateFVarLegacyLinearPatches true (Far's default): bilinear patches
    // whatever the mode; false: patches that follow each channel's mode,
    // with face-varying features isolated in the refinement
    // (GetRefineAdaptiveOptions' considerFVarChannels, as Far's), which
    // refines the vertex patches near UV seams deeper too. Create throws
    // std::invalid_argument for generateFVarTables together with
    // keepTopology (the kept copy has no face-varying channels).
    bool generateFVarTables = false;
    bool generateFVarLegacyLinearPatches = true;
    int numFVarChannels = -1;
    const int* fvarChannelIndices = nullptr;
    // -1: off. L >= 0: the paper's low-pass filter (Section 11) at every
    // interior cap: the modes |l| > L of its level's 2-ring are removed, both
    // for the cap and for the regular patches that share the 2-ring (which
    // then take the filtered points), and the cap is stored as its mode
    // patches (PatchKind::BisepticModes): 64 (2L+1) points instead of 56n+1.
    // Needs the caps' 2-rings isolated by kMinLowPassLevel refinement steps
    // and disjoint (automatic levels start there and go deeper until they
    // are; a non-quad face next to an extraordinary vertex needs one more):
    // Create throws std::invalid_argument for a smaller explicit level or
    // one at which two caps' 2-rings share a point.
    int lowPassModes = -1;
    static constexpr int kMinLowPassLevel = 3;
    static constexpr int kMaxAutomaticLevel = 5;
    static constexpr int kMaxIsolationLevel = 10;  // Far's limit
};

// Why an extraordinary vertex did or did not get a biseptic cap.
struct VertexCoverage {
    int level = 0;        // refinement level at which it was examined
    int levelVertex = 0;  // its index in that level
    int valence = 0;
    bool covered = false;
    std::string reason;  // empty when covered
    // Covered in part: the faces that stay Gregory and why (a crease's side
    // of one face; its other side has a cap). Empty otherwise.
    std::string note;
};

struct TableMemory;

class PatchTable {
public:
    // OpenSubdiv's handle: patchIndex is the patch's index in this table
    // (GetPatch), arrayIndex and vertIndex those of the OpenSubdiv patch it
    // takes the place of.
    using PatchHandle = OpenSubdiv::Far::PatchTable::PatchHandle;
    using PatchParam = OpenSubdiv::Far::PatchParam;
    using PatchParamTable = OpenSubdiv::Far::PatchParamTable;
    struct Patch {
        PatchKind kind;
        int degree;  // 3 (regular, B-spline basis), 7 (biseptic, Bezier), -1 (Gregory basis)
        int firstControlPoint;  // into GetPatchControlPoints()
        int numControlPoints;   // 16, 64 or 20
        PatchParam param;        // ptex face and sub-domain, as in Far::PatchTable
        PatchHandle farHandle;   // the OpenSubdiv patch it takes the place of
        // The refined face the patch covers, for the patches on and around the
        // extraordinary vertices the factory examined; -1 elsewhere.
        int level = -1, levelFace = -1;
    };

    int GetNumPatchesTotal() const { return static_cast<int>(patches_.size()); }
    const Patch& GetPatch(int patch) const { return patches_[patch]; }
    // Far::PatchTable's: one PatchParam per patch in patch order; a patch's
    // PatchParam and control point indices by handle (handle.patchIndex).
    const PatchParamTable& GetPatchParamTable() const;
    PatchParam GetPatchParam(const PatchHandle& handle) const { return patches_[handle.patchIndex].param; }
    OpenSubdiv::Far::ConstIndexArray GetPatchVertices(const PatchHandle& handle) const {
        const Patch& patch = patches_[handle.patchIndex];
        return {controlPointIndices_.data() + patch.firstControlPoint, patch.numControlPoints};
    }
    // The number of control point indices of all patches.
    int GetNumControlVerticesTotal() const { return static_cast<int>(controlPointIndices_.size()); }
    // Control point indices of patch p: GetPatchControlPoints() + GetPatch(p).firstControlPoint.
    const int* GetPatchControlPoints() const { return controlPointIndices_.data(); }
    int GetNumControlPoints() const { return stencils_.GetNumControlPoints(); }
    // Base cage -> every control point (refined vertices, Gregory points, biseptic points).
    const StencilTable& GetControlPointStencilTable() const { return stencils_; }
    // Far::PatchTable's: the second stage in Far's form, over the points
    // below GetControlPointStencilTable().FirstLocalPoint() (the refined
    // vertices, base vertices first): stencil s computes control point
    // FirstLocalPoint() + s (Gregory points and biseptic caps' points). For
    // StencilTableFactory::AppendLocalPointStencilTable. Null when there are
    // none. Built on first use (not thread-safe with a concurrent first call).
    const StencilTable* GetLocalPointStencilTable() const;
    // The most control points of one patch (64 (2K+1) for BisepticModes patches, else <= 64).
    int GetMaxNumControlPoints() const { return maxControlPoints_; }
    // -1, or the table's PatchTableOptions::lowPassModes.
    int GetLowPassModes() const { return stencils_.caps.lowPassModes; }
    // For a BisepticModes patch: its valence, sector and kept modes K, and
    // the 2K+1 phases of its mode points (stencil::modePhases). Throws
    // std::invalid_argument for another patch.
    struct ModePatch {
        int patch = -1, valence = 0, sector = 0, keptModes = 0;
    };
    const ModePatch& GetModePatch(int patch) const;
    template <class REAL>
    void GetModePhases(int patch, REAL phases[]) const;

    // The depths the table was built with (secondary <= isolation).
    int GetIsolationLevel() const { return isolationLevel_; }
    int GetSecondaryLevel() const { return secondaryLevel_; }
    // Empty when the table's refinement is the caller's adaptive refinement
    // (used as it is, or with keepTopology copied and refined alike);
    // otherwise why Create refined a copy of its base level differently.
    const std::string& GetRefinementNote() const { return refinementNote_; }
    stencil::Variant GetVariant() const { return variant_; }
    const std::vector<VertexCoverage>& GetCoverage() const { return coverage_; }
    int GetNumPtexFaces() const { return numPtexFaces_; }

    // Basis weights at ptex coordinates (u, v) of the patch's face: position,
    // first and second derivatives with respect to the ptex face's u and v.
    // Each non-null array receives GetPatch(patch).numControlPoints values.
    // Gregory second derivatives are OpenSubdiv's (approximate unless it was
    // built with true Gregory derivatives).
    template <class REAL>
    void EvaluateBasis(int patch, REAL u, REAL v, REAL wP[], REAL wDu[] = nullptr, REAL wDv[] = nullptr,
                       REAL wDuu[] = nullptr, REAL wDuv[] = nullptr, REAL wDvv[] = nullptr) const;
    // The same by handle, as Far::PatchTable::EvaluateBasis.
    template <class REAL>
    void EvaluateBasis(const PatchHandle& handle, REAL u, REAL v, REAL wP[], REAL wDu[] = nullptr,
                       REAL wDv[] = nullptr, REAL wDuu[] = nullptr, REAL wDuv[] = nullptr,
                       REAL wDvv[] = nullptr) const {
        EvaluateBasis<REAL>(handle.patchIndex, u, v, wP, wDu, wDv, wDuu, wDuv, wDvv);
    }

    // Ptex face and sub-domain of a face of the adaptively refined refiner;
    // quad splits keep the parent's orientation, so the face's vertex order is
    // the ptex frame (vertex 0 at (u0,v0), vertex 1 at (u0+size,v0), vertex 3
    // at (u0,v0+size)).
    struct FaceDomain {
        int ptexFace = -1;
        double u0 = 0, v0 = 0, size = 1;
    };
    FaceDomain GetFaceDomain(int level, int face) const;
    // The patch covering exactly that face, or -1.
    int FindPatchOnFace(int level, int face) const;

    // Far::PatchTable's face-varying calls (Options::generateFVarTables; 0
    // channels without): the patch's values of a channel, indices into that
    // channel's values of every refinement level (Far::PrimvarRefiner's
    // InterpolateFaceVarying order), and their basis weights at ptex (u, v)
    // of the patch's face; `channel` counts the table's channels.
    int GetNumFVarChannels() const;
    OpenSubdiv::Far::ConstIndexArray GetPatchFVarValues(const PatchHandle& handle, int channel = 0) const;
    template <class REAL>
    void EvaluateBasisFaceVarying(const PatchHandle& handle, REAL u, REAL v, REAL wP[], REAL wDu[] = nullptr,
                                  REAL wDv[] = nullptr, REAL wDuu[] = nullptr, REAL wDuv[] = nullptr,
                                  REAL wDvv[] = nullptr, int channel = 0) const;
    // Far's face-varying local points (the Gregory patches of non-linear
    // channels): their number, appended after the refined values, and the
    // stencils that compute them from those (UpdateValues(values, values +
    // numRefined)); null when there are none.
    int GetNumLocalPointsFaceVarying(int channel = 0) const;
    const OpenSubdiv::Far::StencilTableReal<double>* GetLocalPointFaceVaryingStencilTable(int channel = 0) const;

    // The adaptively refined refiner (needs Options::keepTopology).
    const OpenSubdiv::Far::TopologyRefiner& GetRefiner() const;

private:
    friend class PatchTableBuilder;
    friend class PatchMap;
    friend class FaceVaryingTable;
    friend TableMemory measureMemory(const PatchTable& table);  // counts the Far table's arrays
    // The OpenSubdiv table (Gregory end caps) this one extends; its global
    // patch indices equal this table's. Not public: its Gregory patches at
    // the caps index points whose stencils are empty here, so
    // Osd::CpuPatchTable over it with this table's control points would
    // evaluate wrong surfaces there.
    const OpenSubdiv::Far::PatchTable& GetFarPatchTable() const { return *farTable_; }
    // Adaptively refined copy of the caller's base level, or null.
    std::unique_ptr<OpenSubdiv::Far::TopologyRefiner> refiner_;
    std::unique_ptr<const OpenSubdiv::Far::PatchTable> farTable_;
    std::shared_ptr<const FaceLocator> locator_;
    std::vector<Patch> patches_;
    std::vector<int> controlPointIndices_;
    StencilTable stencils_;
    mutable std::unique_ptr<StencilTable> localPointStencils_;  // GetLocalPointStencilTable's, once asked for
    std::vector<VertexCoverage> coverage_;
    int isolationLevel_ = 0;
    int secondaryLevel_ = 0;
    int numPtexFaces_ = 0;
    std::string refinementNote_;
    int maxControlPoints_ = 64;
    std::vector<ModePatch> modePatches_;  // sorted by patch
    stencil::Variant variant_ = stencil::kDefaultVariant;
};

class PatchTableFactory {
public:
    using Options = PatchTableOptions;
    // Builds the table on `refiner` as the caller refined it adaptively
    // (RefineAdaptive with options.GetRefineAdaptiveOptions(), or with
    // isolationLevel 0 any adaptive refinement with useInfSharpPatch,
    // without single-crease patches, and isolating face-varying features
    // exactly when the options' face-varying patches need it), as Far's
    // factory does. Otherwise (a base level only, other depths or flags, or
    // keepTopology, which needs a copy of its own) it refines a copy of the
    // base level and says why in GetRefinementNote(). The table does not
    // refer to `refiner` afterwards. The caller owns the table (delete it,
    // or hold it in a std::unique_ptr), as Far::PatchTableFactory::Create's.
    // Throws std::invalid_argument for the Proxy variant and for
    // useInfSharpPatch = false, std::runtime_error when OpenSubdiv cannot
    // build a patch table, far::LimitError (before refining) for a valence
    // above kMaxVertexValence or a table larger than the memory available
    // (resource_limits.h).
    // Thread safety: safe to call from many threads at once, on the same or
    // different refiners (the refiner is only read; the per-valence stencil
    // caches are shared and locked). A PatchTable is immutable once built:
    // any number of threads may read and evaluate one.
    [[nodiscard]] static PatchTable* Create(const OpenSubdiv::Far::TopologyRefiner& refiner,
                                            Options options = Options());
};

// The 2-ring of a vertex at one refinement level in CapStencil's labels (or,
// for a fan, BoundaryCapStencil's), with the face each sector's cap patch
// lies on and the faces around it.
struct TwoRing {
    int valence = 0;  // sectors: n around an interior vertex, k in a fan
    bool fan = false;  // a boundary or crease fan
    std::vector<OpenSubdiv::Far::Index> points;               // 6n+1 (fan: 6k+3) level vertices in column order
    std::vector<OpenSubdiv::Far::Index> faces;                // F_k = [a00, a^k_10, a^k_11, a^k_01]
    std::vector<int> corners;                     // local index of a00 in F_k
    std::vector<std::array<OpenSubdiv::Far::Index, 3>> around;  // faces across u = 1, across v = 1, at the corner (1,1)
};
// Gathers it, or returns why it cannot (non-quad faces, incomplete or
// non-grid 2-ring); an empty string on success.
std::string gatherTwoRing(const OpenSubdiv::Far::TopologyLevel& level, OpenSubdiv::Far::Index vertex, TwoRing& ring);
// The edges at the vertex that split its faces into fans: boundary edges and
// infinitely sharp ones.
int countDividingEdges(const OpenSubdiv::Far::TopologyLevel& level, OpenSubdiv::Far::Index vertex);
// The fans of a vertex with dividing edges (boundary_cap_stencil.h's layout:
// each starts after a dividing edge and ends at the next), or why not.
std::string gatherBoundaryFans(const OpenSubdiv::Far::TopologyLevel& level, OpenSubdiv::Far::Index vertex,
                               std::vector<TwoRing>& fans);

// Bytes of a table's parts (vectors' sizes, not capacities). The stencil
// parts count sizes, offsets, indices and float weights; the double weights
// are doubleWeights.
struct TableMemory {
    std::size_t baseCopies = 0;        // identity rows of the base vertices
    std::size_t stage1Stencils = 0;    // the refined vertices' rows (Far's stencils)
    std::size_t localPointRows = 0;    // second-stage rows: Gregory points, boundary and crease fans
    std::size_t capTables = 0;         // spectral caps, per vertex: 2-ring and point sources
    std::size_t capValenceTables = 0;  // per valence in use: the mode matrices (shared by tables, cached)
    std::size_t controlPoints = 0;     // GetPatchControlPoints()
    std::size_t patchArrays = 0;       // the per-patch records (GetPatch)
    // The OpenSubdiv table kept for basis evaluation and PatchMap: its control
    // vertex and patch parameter arrays and its local point stencils.
    std::size_t farTable = 0;
    std::size_t doubleWeights = 0;
    std::size_t total() const {
        return baseCopies + stage1Stencils + localPointRows + capTables + capValenceTables + controlPoints +
               patchArrays + farTable + doubleWeights;
    }
};
TableMemory measureMemory(const PatchTable& table);

// What the interior caps store, by valence: the points stage 2 writes for
// them (spatial: the 56n+1 distinct points of the n patches; low-pass: the
// 64 (2K+1) mode-patch points, and apart the 6n filtered 2-ring points the
// regular patches take) and the index blocks of their patches (a low-pass
// cap's patches share theirs). Bytes of points at 3 doubles (a position).
struct CapStorage {
    struct Part {
        int caps = 0;
        std::size_t capPoints = 0, filteredRingPoints = 0, patchIndexBytes = 0;
        std::size_t bytes() const { return capPoints * 3 * sizeof(double) + patchIndexBytes; }
    };
    std::map<int, Part> byValence;
    Part total() const;
};
CapStorage measureCapStorage(const PatchTable& table);

// Far::PatchMap over a PatchTable: the patch containing ptex coordinates.
class PatchMap {
public:
    using Handle = PatchTable::PatchHandle;
    explicit PatchMap(const PatchTable& table) : map_(table.GetFarPatchTable()) {}
    // The handle of the patch containing (u, v) of ptex face `ptexFace`, or
    // null (a hole, a face out of range, u or v outside [0, 1]).
    // handle->patchIndex is the table's patch index (OpenSubdiv's global
    // index); the handle goes into Osd::PatchCoord as OpenSubdiv's does.
    const Handle* FindPatch(int ptexFace, double u, double v) const {
        if (!(u >= 0.0 && u <= 1.0 && v >= 0.0 && v <= 1.0)) return nullptr;
        return map_.FindPatch(ptexFace, u, v);
    }

private:
    OpenSubdiv::Far::PatchMap map_;
};

}  // namespace osdg2::far
