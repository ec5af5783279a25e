// Face-varying values for the patch table's own face-varying patches
// (refineFaceVaryingValues), and FaceVaryingTable: the linear channels on a
// second adaptive refinement of the base level with the table's options,
// for tables built without them (export). Both refine the channel values
// through every level (Far::PrimvarRefiner) and complete them by Far's
// local point stencils. Smooth face-varying patches need the refinement to
// isolate face-varying features (AdaptiveOptions::considerFVarChannels),
// which changes the vertex patches, so FaceVaryingTable, whose patches must
// be the table's one for one, takes linear channels only; the table itself
// takes every mode (PatchTableOptions::generateFVarLegacyLinearPatches).
#include "osdg2/far/face_varying.h"

#include "osdg2/far/export_table.h"
#include "patch_table_builder.h"

#include <opensubdiv/far/patchTableFactory.h>
#include <opensubdiv/far/primvarRefiner.h>
#include <opensubdiv/far/topologyDescriptor.h>

#include <algorithm>
#include <stdexcept>
#include <string>
#include <utility>

namespace osdg2::far {

namespace {

struct Value {
    double u = 0, v = 0;
    void Clear(void* = nullptr) { u = v = 0; }
    void AddWithWeight(const Value& source, double weight) {
        u += weight * source.u;
        v += weight * source.v;
    }
};

}  // namespace

std::vector<Eigen::Vector2d> refineFaceVaryingValues(const Far::TopologyRefiner& refiner, const PatchTable& table,
                                                     int channel, const std::vector<Eigen::Vector2d>& base) {
    if (channel < 0 || channel >= refiner.GetNumFVarChannels() || channel >= table.GetNumFVarChannels())
        throw std::invalid_argument("face-varying: channel " + std::to_string(channel) + " of " +
                                    std::to_string(table.GetNumFVarChannels()));
    if (static_cast<int>(base.size()) != refiner.GetLevel(0).GetNumFVarValues(channel))
        throw std::invalid_argument("face-varying: channel " + std::to_string(channel) + " has " +
                                    std::to_string(refiner.GetLevel(0).GetNumFVarValues(channel)) +
                                    " base values, given " + std::to_string(base.size()));
    // Far's face-varying patches index the refined values of every level,
    // then the local points: a refiner refined less deeply than the table's
    // leaves indices beyond the values.
    const int refined = refiner.GetNumFVarValuesTotal(channel);
    const Far::StencilTableReal<double>* local = table.GetLocalPointFaceVaryingStencilTable(channel);
    const int numLocal = local ? local->GetNumStencils() : 0;
    int largest = -1;
    for (int p = 0; p < table.GetNumPatchesTotal(); ++p)
        for (const Far::Index index : table.GetPatchFVarValues(PatchTable::PatchHandle{0, p, 0}, channel))
            largest = std::max(largest, index);
    if (largest >= refined + numLocal)
        throw std::invalid_argument("face-varying: the refiner is not refined as the table was (the patches index "
                                    "value " + std::to_string(largest) + " of " + std::to_string(refined) +
                                    " refined values and " + std::to_string(numLocal) + " local points)");
    std::vector<Value> all(static_cast<std::size_t>(refined + numLocal));
    for (std::size_t k = 0; k < base.size(); ++k) all[k] = {base[k].x(), base[k].y()};
    const Far::PrimvarRefinerReal<double> primvar(refiner);
    Value* source = all.data();
    for (int level = 1; level < refiner.GetNumLevels(); ++level) {
        Value* destination = source + refiner.GetLevel(level - 1).GetNumFVarValues(channel);
        primvar.InterpolateFaceVarying(level, source, destination, channel);
        source = destination;
    }
    if (local) local->UpdateValues(all.data(), all.data() + refined);
    std::vector<Eigen::Vector2d> out(all.size());
    for (std::size_t k = 0; k < all.size(); ++k) out[k] = Eigen::Vector2d(all[k].u, all[k].v);
    return out;
}

FaceVaryingTable::FaceVaryingTable(const Far::TopologyRefiner& base, const PatchTable& table,
                                   const std::vector<std::vector<Eigen::Vector2d>>& values)
    : table_(table) {
    if (static_cast<int>(values.size()) != base.GetNumFVarChannels())
        throw std::invalid_argument("face-varying: " + std::to_string(values.size()) + " value arrays for " +
                                    std::to_string(base.GetNumFVarChannels()) + " channels");
    for (int c = 0; c < base.GetNumFVarChannels(); ++c)
        if (static_cast<int>(values[c].size()) != base.GetLevel(0).GetNumFVarValues(c))
            throw std::invalid_argument("face-varying: channel " + std::to_string(c) + " has " +
                                        std::to_string(base.GetLevel(0).GetNumFVarValues(c)) + " values, given " +
                                        std::to_string(values[c].size()));
    for (int c = 0; c < base.GetNumFVarChannels(); ++c)
        if (base.GetFVarLinearInterpolation(c) != OpenSubdiv::Sdc::Options::FVAR_LINEAR_ALL)
            throw std::invalid_argument(
                "face-varying: only linear interpolation (facevaryinginterpolateboundary 5, the default) is supported: "
                "the patch table does not isolate face-varying features");
    // The copy shares the base level, face-varying channels included.
    std::unique_ptr<Far::TopologyRefiner> refiner(Far::TopologyRefinerFactory<Far::TopologyDescriptor>::Create(base));
    if (!refiner) throw std::runtime_error("face-varying: OpenSubdiv could not copy the base level");
    // The patch table's options, plus the face-varying tables.
    Far::PatchTableFactory::Options options = farPatchOptions(table.GetIsolationLevel());
    Far::TopologyRefiner::AdaptiveOptions adaptive = options.GetRefineAdaptiveOptions();
    adaptive.SetSecondaryLevel(table.GetSecondaryLevel());
    options.generateFVarTables = true;
    options.generateFVarLegacyLinearPatches = true;  // linear channels only (above)
    options.SetFVarPatchPrecision<double>();
    refiner->RefineAdaptive(adaptive);
    farTable_.reset(Far::PatchTableFactory::Create(*refiner, options));
    if (!farTable_) throw std::runtime_error("face-varying: OpenSubdiv could not build a patch table");
    const Far::PatchTable& mine = *farTable_;
    const Far::PatchTable& theirs = table.GetFarPatchTable();
    bool same = mine.GetNumPatchesTotal() == theirs.GetNumPatchesTotal() &&
                mine.GetNumPatchArrays() == theirs.GetNumPatchArrays();
    for (int p = 0; same && p < table.GetNumPatchesTotal(); ++p) {
        const Far::PatchTable::PatchHandle& handle = table.GetPatch(p).farHandle;
        const Far::PatchParam a = mine.GetPatchParam(handle), b = theirs.GetPatchParam(handle);
        same = a.GetFaceId() == b.GetFaceId() && a.GetU() == b.GetU() && a.GetV() == b.GetV() &&
               a.GetDepth() == b.GetDepth() && a.NonQuadRoot() == b.NonQuadRoot();
    }
    if (!same) throw std::logic_error("face-varying: OpenSubdiv's face-varying table does not match the patch table");

    for (int c = 0; c < base.GetNumFVarChannels(); ++c) {
        const int refined = refiner->GetNumFVarValuesTotal(c);
        const int local = mine.GetNumLocalPointsFaceVarying(c);
        std::vector<Value> all(static_cast<std::size_t>(refined + local));
        for (std::size_t k = 0; k < values[c].size(); ++k) all[k] = {values[c][k].x(), values[c][k].y()};
        const Far::PrimvarRefinerReal<double> primvar(*refiner);
        Value* source = all.data();
        for (int level = 1; level < refiner->GetNumLevels(); ++level) {
            Value* destination = source + refiner->GetLevel(level - 1).GetNumFVarValues(c);
            primvar.InterpolateFaceVarying(level, source, destination, c);
            source = destination;
        }
        if (local > 0) mine.GetLocalPointFaceVaryingStencilTable<double>(c)->UpdateValues(all.data(), all.data() + refined);
        std::vector<Eigen::Vector2d> channel(all.size());
        for (std::size_t k = 0; k < all.size(); ++k) channel[k] = Eigen::Vector2d(all[k].u, all[k].v);
        values_.push_back(std::move(channel));
    }
}

FaceVaryingTable::~FaceVaryingTable() = default;

Eigen::Vector2d FaceVaryingTable::Evaluate(int channel, int patch, double u, double v) const {
    const Far::PatchTable::PatchHandle& handle = table_.GetPatch(patch).farHandle;
    const Far::ConstIndexArray points = farTable_->GetPatchFVarValues(handle, channel);
    double weights[20];
    farTable_->EvaluateBasisFaceVarying<double>(handle, u, v, weights, nullptr, nullptr, nullptr, nullptr, nullptr,
                                                channel);
    Eigen::Vector2d value = Eigen::Vector2d::Zero();
    for (int k = 0; k < points.size(); ++k) value += weights[k] * values_[channel][points[k]];
    return value;
}

std::vector<Eigen::Vector2d> FaceVaryingTable::ExportCorners(int channel) const {
    std::vector<Eigen::Vector2d> out;
    out.reserve(4 * static_cast<std::size_t>(table_.GetNumPatchesTotal()));
    for (int p = 0; p < table_.GetNumPatchesTotal(); ++p) {
        const PtexRange range = ptexRange(table_.GetPatch(p).param);
        for (const auto& [s, t] : {std::pair(0.0, 0.0), std::pair(1.0, 0.0), std::pair(1.0, 1.0), std::pair(0.0, 1.0)})
            out.push_back(Evaluate(channel, p, range.u0 + s * range.size, range.v0 + t * range.size));
    }
    return out;
}

}  // namespace osdg2::far
