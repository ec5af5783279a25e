// The patch table's construction: the order of the steps, and the steps that
// take OpenSubdiv's own results (adaptive refinement, Far's patch table with
// Gregory end caps, Far's vertex stencils).
#include "patch_table_builder.h"

#include <opensubdiv/far/patchTableFactory.h>
#include <opensubdiv/far/stencilTableFactory.h>

#include <stdexcept>

namespace osdg2::far {

PatchTableBuilder::PatchTableBuilder(const PatchTableOptions& options, int isolationLevel, int secondaryLevel)
    : options_(options),
      isolationLevel_(isolationLevel),
      secondaryLevel_(secondaryLevel),
      attempt_{std::make_unique<PatchTable>(), 0},
      out_(*attempt_.table) {}

Attempt PatchTableBuilder::build(const Far::TopologyRefiner& source, int isolationLevel, int secondaryLevel,
                                 const PatchTableOptions& options, bool refinedAlready, std::string note) {
    PatchTableBuilder builder(options, isolationLevel, secondaryLevel);
    builder.out_.refinementNote_ = std::move(note);
    builder.refine(source, refinedAlready);
    builder.takeVertexStencils();
    builder.takeFarPatches();
    builder.classifyVertices();
    builder.takeLocalPoints();
    builder.reserveCapRows();
    // Fans first: their rows end the row part, the interior caps' points follow it.
    for (const Cover& cover : builder.covers_)
        if (cover.fanCap) builder.composeCap(cover);
    for (const Cover& cover : builder.covers_)
        if (!cover.fanCap) builder.composeCap(cover);
    if (options.lowPassModes >= 0) builder.takeFilteredRings();
    PatchTable& out = builder.out_;
    out.stencils_.numLocalPoints = out.stencils_.GetNumStencils() - builder.refined_->GetNumVerticesTotal();
    makeRowsAffine(out.stencils_, out.stencils_.numCopies);
    out.stencils_.weightsFloat.assign(out.stencils_.weights.begin(), out.stencils_.weights.end());
    if (options.keepTopology)
        out.refiner_ = std::move(builder.ownRefiner_);
    else
        out.locator_.reset();  // it refers to the refiner, which goes now
    return std::move(builder.attempt_);
}

Far::PatchTableFactory::Options farPatchOptions(int isolationLevel) {
    Far::PatchTableFactory::Options patchOptions(isolationLevel);
    patchOptions.SetEndCapType(Far::PatchTableFactory::Options::ENDCAP_GREGORY_BASIS);
    patchOptions.shareEndCapPatchPoints = false;
    patchOptions.generateVaryingTables = false;
    patchOptions.SetPatchPrecision<double>();
    // Regular patches along infinitely sharp creases take OpenSubdiv's
    // boundary rule, as along boundaries, instead of isolation to the
    // deepest level: each side of a crease is a boundary fan for the caps.
    patchOptions.useInfSharpPatch = true;
    return patchOptions;
}

Far::PatchTableFactory::Options farPatchOptions(int isolationLevel, const PatchTableOptions& options) {
    Far::PatchTableFactory::Options patchOptions = farPatchOptions(isolationLevel);
    if (options.generateFVarTables) {
        patchOptions.generateFVarTables = true;
        patchOptions.numFVarChannels = options.numFVarChannels;
        patchOptions.fvarChannelIndices = options.fvarChannelIndices;
        patchOptions.generateFVarLegacyLinearPatches = options.generateFVarLegacyLinearPatches;
        patchOptions.SetFVarPatchPrecision<double>();
    }
    return patchOptions;
}

// Adaptive refinement and Far's table with Gregory end caps, the baseline
// that the caps then replace patch by patch.
// Face-varying features are isolated when the table takes Far's
// non-legacy face-varying patches, as Far's GetRefineAdaptiveOptions does.
bool isolatesFaceVarying(const PatchTableOptions& options) {
    return options.generateFVarTables && !options.generateFVarLegacyLinearPatches;
}

Far::TopologyRefiner::AdaptiveOptions adaptiveOptionsFor(int isolationLevel, int secondaryLevel, bool faceVarying) {
    Far::TopologyRefiner::AdaptiveOptions adaptiveOptions = farPatchOptions(isolationLevel).GetRefineAdaptiveOptions();
    adaptiveOptions.SetSecondaryLevel(secondaryLevel);
    adaptiveOptions.considerFVarChannels = faceVarying;
    return adaptiveOptions;
}

void PatchTableBuilder::refine(const Far::TopologyRefiner& source, bool refinedAlready) {
    const Far::PatchTableFactory::Options patchOptions = farPatchOptions(isolationLevel_, options_);
    if (refinedAlready && !options_.keepTopology) {
        refined_ = &source;
    } else {
        ownRefiner_ = refinerToRefine(source, options_.keepTopology);
        ownRefiner_->RefineAdaptive(adaptiveOptionsFor(isolationLevel_, secondaryLevel_, isolatesFaceVarying(options_)));
        refined_ = ownRefiner_.get();
    }
    out_.farTable_.reset(Far::PatchTableFactory::Create(*refined_, patchOptions));
    if (!out_.farTable_) throw std::runtime_error("OpenSubdiv could not build a patch table");
    out_.isolationLevel_ = isolationLevel_;
    out_.secondaryLevel_ = secondaryLevel_;
    out_.variant_ = options_.variant;
    for (int array = 0; array < out_.farTable_->GetNumPatchArrays(); ++array)
        if (out_.farTable_->GetPatchArrayDescriptor(array).GetType() == Far::PatchDescriptor::GREGORY_BASIS)
            numGregory_ += out_.farTable_->GetNumPatches(array);
    const Far::StencilTableReal<double>* localPoints = out_.farTable_->GetLocalPointStencilTable<double>();
    numLocalPoints_ = localPoints ? localPoints->GetNumStencils() : 0;
    out_.locator_ = std::make_shared<const FaceLocator>(*refined_, *out_.farTable_);
    out_.numPtexFaces_ = out_.locator_->numPtexFaces();
}

// The refined vertices' stencils now; the Gregory patches' local points once
// the coverage is known. Every Gregory patch may become a biseptic one: 64
// more control points each, a stencil of its 2-ring (6n+1 points, 25 at
// valence 4). Only reserved (address space); the pages are touched as the
// caps are written.
void PatchTableBuilder::takeVertexStencils() {
    const RefinedStencils vertices = refinedVertexStencils(*refined_);
    const std::size_t capRows = 64 * numGregory_, capEntries = 25 * capRows;
    const std::size_t localEntries = 20 * static_cast<std::size_t>(numLocalPoints_);
    const int numBase = refined_->GetLevel(0).GetNumVertices();
    out_.stencils_ = flatten(vertices, numBase, numLocalPoints_ + capRows, localEntries + capEntries);
}

// Patches in OpenSubdiv's global order; the control point indices start as
// Far's (one block, arrays in order), the biseptic ones are appended.
void PatchTableBuilder::takeFarPatches() {
    const Far::PatchTable& farTable = *out_.farTable_;
    const std::vector<Far::Index>& farVertices = farTable.GetPatchControlVerticesTable();
    out_.controlPointIndices_.reserve(farVertices.size() + 64 * numGregory_);
    out_.controlPointIndices_.assign(farVertices.begin(), farVertices.end());
    out_.patches_.reserve(farTable.GetNumPatchesTotal());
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
            out_.patches_.push_back(patch);
        }
    }
}

}  // namespace osdg2::far
