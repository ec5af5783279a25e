// Face-varying data (texture coordinates) on the patches of a PatchTable,
// from OpenSubdiv's own face-varying patch tables (Far::PatchTable's
// generateFVarTables), until the patch table carries them itself.
#pragma once

#include "osdg2/far/patch_table.h"

#include <Eigen/Dense>

#include <memory>
#include <vector>

namespace osdg2::far {

// Channel `channel`'s values at every point the table's face-varying patches
// index (osd::CpuEvaluator::EvalPatchesFaceVarying's source): `base`, the
// base level's values, refined through every level of `refiner`
// (Far::PrimvarRefiner), then the table's face-varying local points.
// `refiner` is refined as the table was (the caller's refinement that
// Create used, or RefineAdaptive with the table's options and depths);
// `channel` is both the refiner's and the table's (all channels taken).
// Throws std::invalid_argument when `base` or the refinement does not match
// the channel.
std::vector<Eigen::Vector2d> refineFaceVaryingValues(const OpenSubdiv::Far::TopologyRefiner& refiner,
                                                     const PatchTable& table, int channel,
                                                     const std::vector<Eigen::Vector2d>& base);

class FaceVaryingTable {
public:
    // Far's face-varying patch table for `base`, whose face-varying channels
    // carry the topology (createTopologyRefiner of a mesh with texture
    // coordinates), refined as PatchTableFactory refines for `table`: the
    // same isolation level, end caps and adaptive options (face-varying
    // features not isolated), so that its patches are `table`'s one for one
    // (checked: std::logic_error otherwise). values[c]: channel c's base
    // values. Linear channels only (Sdc FVAR_LINEAR_ALL, OpenSubdiv's
    // default): std::invalid_argument for others, and when the channels do
    // not match `values`.
    FaceVaryingTable(const OpenSubdiv::Far::TopologyRefiner& base, const PatchTable& table,
                     const std::vector<std::vector<Eigen::Vector2d>>& values);
    ~FaceVaryingTable();

    int GetNumChannels() const { return static_cast<int>(values_.size()); }
    // Channel value of `patch` at ptex (u, v) of its face, as
    // Far::PatchTable::EvaluateBasisFaceVarying gives it.
    Eigen::Vector2d Evaluate(int channel, int patch, double u, double v) const;
    // The channel in the export form: per patch its values at the corners
    // (s, t) = (0,0), (1,0), (1,1), (0,1). A linear channel is bilinear on
    // every patch, so they define it exactly.
    std::vector<Eigen::Vector2d> ExportCorners(int channel) const;

private:
    const PatchTable& table_;
    std::unique_ptr<const OpenSubdiv::Far::PatchTable> farTable_;
    std::vector<std::vector<Eigen::Vector2d>> values_;  // per channel: refined values of every level, then local points
};

}  // namespace osdg2::far
