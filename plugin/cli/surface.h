// Shared by the mesh commands (info, export, eval): the options that choose
// how a mesh becomes a patch table, and loading it.
#pragma once

#include "osdg2/far/mesh.h"
#include "osdg2/far/patch_table.h"

#include <memory>
#include <optional>
#include <string>
#include <vector>

namespace osdg2::cli {

struct SurfaceOptions {
    std::string meshPath;      // the positional argument
    bool defaultMesh = false;  // --default: far::defaultMesh() instead of a file
    far::PatchTableOptions table;
    // --fvar-interpolation: the texture coordinates' Sdc mode, instead of
    // the mesh's own (`t facevaryinginterpolateboundary`, else all).
    std::optional<far::FaceVaryingInterpolation> faceVarying;
};

// Consumes args[index] (and its value) when it is --variant V, --level N,
// --fvar-interpolation MODE, --low-pass L, --default, or the mesh path (the first argument not starting with "--").
// Returns false for anything else. Throws UsageError for bad values (the proxy
// variant included: the patch table takes biseptic caps only), a second mesh
// path, or a mesh path together with --default.
bool parseSurfaceOption(const std::vector<std::string>& args, std::size_t& index, SurfaceOptions& options);

struct Surface {
    far::Mesh mesh;
    std::unique_ptr<OpenSubdiv::Far::TopologyRefiner> refiner;  // the base cage (unrefined), its UVs as channel 0
    std::unique_ptr<far::PatchTable> table;
    double buildSeconds = 0;  // far::PatchTableFactory::Create
};

// Reads the OBJ (or takes the embedded default mesh) and builds the patch
// table. With table.generateFVarTables, the face-varying patches follow the
// channel's mode (Far's generateFVarLegacyLinearPatches = false, except for
// mode all, whose patches are bilinear either way, so that positions do not
// change with the UVs asked for). Throws UsageError when no mesh was given or
// --low-pass comes with a --level below PatchTableOptions::kMinLowPassLevel,
// far::InputError (exit 1) for a bad file, std::runtime_error when
// OpenSubdiv cannot build the table.
Surface loadSurface(const SurfaceOptions& options);

// The mesh's texture coordinates at every point the table's face-varying
// patches index (a table built with generateFVarTables), for
// EvalPatchesFaceVarying: surface.refiner refined as the table's copy was
// (its depths and face-varying isolation; once per surface), the UVs refined
// through its levels, then the local points. Throws std::runtime_error
// naming the mesh when it has no texture coordinates.
std::vector<Eigen::Vector2d> faceVaryingValues(const Surface& surface);

// The mode's name as the CLI takes it (OpenSubdiv's FVAR_LINEAR_* names):
// none, corners-only, corners-plus1, corners-plus2, boundaries, all.
const char* faceVaryingName(far::FaceVaryingInterpolation mode);

// The low-pass filter's cost and effect (options.lowPassModes >= 0): the
// caps' storage beside the unfiltered table's at the same levels, the G2 test
// across the mode patches' edges (osd::measureEdgeContinuity), and the
// surface's displacement from the unfiltered one (osd::measureLowPassDisplacement).
// Builds both tables (the filtered one with its topology); lines of text.
std::string lowPassReport(const OpenSubdiv::Far::TopologyRefiner& base, const std::vector<Eigen::Vector3d>& positions,
                          const far::PatchTableOptions& options);

// "%.17g": round-trips a double exactly.
std::string formatNumber(double value);

}  // namespace osdg2::cli
