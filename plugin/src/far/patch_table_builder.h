// The patch table's construction in named steps (private to the far layer),
// after OpenSubdiv's builder context: refine, take Far's table and vertex
// stencils, classify the extraordinary vertices, take Far's local points of
// the Gregory patches that stay, write the caps' stencils over their 2-rings.
#pragma once

#include "face_locator.h"
#include "osdg2/far/patch_table.h"
#include "osdg2/stencil/boundary_cap_stencil.h"

#include <opensubdiv/far/patchTableFactory.h>
#include <opensubdiv/far/stencilTable.h>

#include <array>
#include <map>
#include <stdexcept>
#include <memory>
#include <tuple>
#include <string>
#include <vector>

namespace osdg2::far {

namespace Far = OpenSubdiv::Far;

// === Steps used by the builder, each in its own file

// patch_table_builder.cpp: the options of Far's table that the caps replace
// patches of (Gregory basis end caps, not shared, double precision); the
// face-varying tables (face_varying.cpp) are built with the same.
Far::PatchTableFactory::Options farPatchOptions(int isolationLevel);
// The same with the face-varying tables `options` asks for.
Far::PatchTableFactory::Options farPatchOptions(int isolationLevel, const PatchTableOptions& options);
// Whether the refinement isolates face-varying features for `options`
// (Far's non-legacy face-varying patches).
bool isolatesFaceVarying(const PatchTableOptions& options);
// The adaptive refinement the builder uses at these depths.
Far::TopologyRefiner::AdaptiveOptions adaptiveOptionsFor(int isolationLevel, int secondaryLevel, bool faceVarying);

// base_level.cpp: a copy of `source`'s base level to refine adaptively: an
// independent copy (the table keeps it), or one sharing the base level with
// `source` (construction only). Throws std::runtime_error if OpenSubdiv fails.
std::unique_ptr<Far::TopologyRefiner> refinerToRefine(const Far::TopologyRefiner& source, bool independent);

// vertex_classification.cpp: a vertex that may be extraordinary, at the
// deepest level it was refined to.
struct Candidate {
    int level;
    Far::Index vertex;
};
// Base vertices that are not regular, and the centres of non-quad base faces.
std::vector<Candidate> extraordinaryVertices(const Far::TopologyRefiner& refiner);
// Why the vertex cannot take a cap at this level; empty if smooth interior.
std::string featureAt(const Far::TopologyLevel& level, Far::Index vertex);
// The level at which every semi-sharp edge and vertex sharpness at an
// extraordinary vertex of the base level has decayed to 0 (sharpness drops by
// at least one per level, under both of Sdc's creasing methods); 0 if none.
int semiSharpDecayLevel(const Far::TopologyRefiner& refiner);

// vertex_stencils.cpp: every refined vertex (levels 1.. in order, as
// Far::StencilTableFactory with generateIntermediateLevels) as a stencil
// over the base vertices, by Far::PrimvarRefiner's rules and order of
// summation: Far's weights, in time linear in each stencil's size.
struct RefinedStencils {
    std::vector<int> sizes, indices;
    std::vector<double> weights;
};
RefinedStencils refinedVertexStencils(const Far::TopologyRefiner& refiner);
// The base vertices as identity stencils, then those, with room reserved
// for `extraRows` and `extraEntries` more so that the table does not move
// while they are appended.
StencilTable flatten(const RefinedStencils& refined, int numBaseVertices, std::size_t extraRows,
                     std::size_t extraEntries);

// Makes every non-empty row from `firstRow` on affine to the rounding of its
// largest weight, which takes the row's residual 1 - sum (summed in long
// double). Far's stencils of deep levels are off by a few 1e-15 after the
// level-by-level composition; on caps a thousandth of the model's size that
// residual times the model's extent was the largest curvature error.
void makeRowsAffine(StencilTable& table, int firstRow);

// A vertex's cap, or one fan's at a boundary or crease vertex: its stencil,
// 2-ring and the patches it replaces.
struct Cover {
    std::shared_ptr<const stencil::SpectralCap> cap;             // interior vertex
    std::shared_ptr<const stencil::BoundaryCapStencil> fanCap;  // boundary or crease fan
    TwoRing ring;
    int level = 0;
    std::vector<int> capPatches;  // patch of sector k; -1 on a face tagged as a hole
};

// low_pass.cpp: two caps' 2-rings share a point at the caps' level, so the
// low-pass filter cannot be applied to each alone (a deeper level separates them).
struct LowPassRingsOverlap : std::invalid_argument {
    using std::invalid_argument::invalid_argument;
};

// The result of one construction at a fixed isolation level.
struct Attempt {
    std::unique_ptr<PatchTable> table;
    int depthFixable = 0;  // fallbacks that more isolation could remove
};

class PatchTableBuilder {
public:
    // Builds at isolation depths (isolationLevel, secondaryLevel), as
    // PatchTableOptions describes them.
    // `source` is used as it is when `refinedAlready` (its adaptive
    // refinement has these depths), else a copy of its base level is
    // refined; `note` says why (PatchTable::GetRefinementNote).
    static Attempt build(const Far::TopologyRefiner& source, int isolationLevel, int secondaryLevel,
                         const PatchTableOptions& options, bool refinedAlready = false, std::string note = "");

private:
    PatchTableBuilder(const PatchTableOptions& options, int isolationLevel, int secondaryLevel);

    // patch_table_builder.cpp
    void refine(const Far::TopologyRefiner& source, bool refinedAlready);
    void takeVertexStencils();
    void takeFarPatches();
    // vertex_classification.cpp: coverage of every candidate, covers_ for those covered.
    void classifyVertices();
    std::string interiorCover(const Candidate& candidate, std::vector<Cover>& covers);
    std::string fanCovers(const Candidate& candidate, int dividing, std::vector<Cover>& covers, std::string& note);
    std::string checkCapFaces(Cover& cover, const std::vector<std::pair<int, int>>& boundaryFaces,
                              bool replaceRegular = false);
    bool hasEndCap(const Candidate& candidate) const;
    // local_points.cpp: Far's local points of the Gregory patches that stay.
    void takeLocalPoints();
    // cap_composition.cpp
    void reserveCapRows();
    void composeCap(const Cover& cover);
    // low_pass.cpp: an interior cap of a low-pass table (its mode patches and
    // filtered 2-ring), then the regular patches moved onto the filtered points.
    void composeModeCap(const Cover& cover, const std::vector<int>& controlPointOf);
    void takeFilteredRings();
    void beginSpectralCap(const Cover& cover, const std::vector<int>& controlPointOf);
    void orientCapPatch(const Cover& cover, int sector, const std::vector<int>& stencilOf);

    const PatchTableOptions& options_;
    const int isolationLevel_, secondaryLevel_;
    Attempt attempt_;
    PatchTable& out_;
    std::unique_ptr<Far::TopologyRefiner> ownRefiner_;  // the copy refined here, if any
    const Far::TopologyRefiner* refined_ = nullptr;     // it, or the caller's refiner
    int numLocalPoints_ = 0;
    std::size_t numGregory_ = 0;
    std::vector<Cover> covers_;
    std::size_t newRows_ = 0, newEntries_ = 0;  // cap rows and entries to reserve
    // (level, vertex, boundary neighbour) -> the 8 stencils of a fan's
    // boundary edge from the vertex outward, for the other fan of a crease.
    std::map<std::tuple<int, Far::Index, Far::Index>, std::array<int, 8>> creaseEdgePoints_;
    // Low-pass tables: stage-1 control point -> its filtered point, or -1.
    std::vector<int> filteredPointOf_;
};

}  // namespace osdg2::far
