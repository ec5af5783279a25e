// Shared by the mesh commands (info, export, eval): the options that choose
// how a mesh becomes a patch table, and loading it.
#pragma once

#include "osdg2/far/mesh.h"
#include "osdg2/far/patch_table.h"

#include <memory>
#include <string>
#include <vector>

namespace osdg2::cli {

struct SurfaceOptions {
    std::string meshPath;      // the positional argument
    bool defaultMesh = false;  // --default: far::defaultMesh() instead of a file
    far::PatchTableOptions table;
};

// Consumes args[index] (and its value) when it is --variant V, --level N,
// --low-pass L, --default, or the mesh path (the first argument not starting with "--").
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
// table. Throws UsageError when no mesh was given or --low-pass comes with a
// --level below PatchTableOptions::kMinLowPassLevel, far::InputError (exit 1) for a bad file, std::runtime_error when
// OpenSubdiv cannot build the table.
Surface loadSurface(const SurfaceOptions& options);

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
