#include "surface.h"

#include "command.h"

#include "osdg2/far/face_varying.h"
#include "osdg2/far/resource_limits.h"
#include "osdg2/osd/edge_continuity.h"
#include "osdg2/osd/low_pass.h"

#include <chrono>
#include <cstdio>

namespace osdg2::cli {

namespace {

constexpr far::FaceVaryingInterpolation kFaceVaryingModes[] = {
    far::FaceVaryingInterpolation::None,         far::FaceVaryingInterpolation::CornersOnly,
    far::FaceVaryingInterpolation::CornersPlus1, far::FaceVaryingInterpolation::CornersPlus2,
    far::FaceVaryingInterpolation::Boundaries,   far::FaceVaryingInterpolation::All};

}  // namespace

const char* faceVaryingName(far::FaceVaryingInterpolation mode) {
    switch (mode) {
        case far::FaceVaryingInterpolation::None: return "none";
        case far::FaceVaryingInterpolation::CornersOnly: return "corners-only";
        case far::FaceVaryingInterpolation::CornersPlus1: return "corners-plus1";
        case far::FaceVaryingInterpolation::CornersPlus2: return "corners-plus2";
        case far::FaceVaryingInterpolation::Boundaries: return "boundaries";
        case far::FaceVaryingInterpolation::All: return "all";
    }
    return "?";
}

bool parseSurfaceOption(const std::vector<std::string>& args, std::size_t& index, SurfaceOptions& options) {
    const std::string& arg = args[index];
    if (arg == "--variant") {
        const std::string& name = optionValue(args, index);
        const auto parsed = stencil::parseVariant(name);
        if (!parsed)
            throw UsageError("--variant: unknown variant '" + name + "' (expected loop04, fair or fair-limit)");
        // far::PatchTableFactory builds 64-point biseptic caps; the degree-3
        // proxy tables do not fit them (yet).
        if (*parsed == stencil::Variant::Proxy)
            throw UsageError("--variant proxy is not supported by the patch table (use loop04, fair or fair-limit)");
        options.table.variant = *parsed;
        return true;
    }
    if (arg == "--level") {
        const int level = parseInteger("--level", optionValue(args, index));
        // OpenSubdiv's adaptive refinement stops at level 10.
        if (level < 1 || level > 10) throw UsageError("--level " + std::to_string(level) + " is outside 1..10");
        options.table.isolationLevel = level;
        return true;
    }
    if (arg == "--fvar-interpolation") {
        const std::string& name = optionValue(args, index);
        for (const far::FaceVaryingInterpolation mode : kFaceVaryingModes)
            if (name == faceVaryingName(mode)) {
                options.faceVarying = mode;
                return true;
            }
        throw UsageError("--fvar-interpolation: unknown mode '" + name +
                         "' (expected none, corners-only, corners-plus1, corners-plus2, boundaries or all)");
    }
    if (arg == "--low-pass") {
        const int modes = parseInteger("--low-pass", optionValue(args, index));
        if (modes < 0 || modes > stencil::kMaxValence / 2)
            throw UsageError("--low-pass " + std::to_string(modes) + " is outside 0.." +
                             std::to_string(stencil::kMaxValence / 2));
        options.table.lowPassModes = modes;
        return true;
    }
    if (arg == "--default") {
        if (!options.meshPath.empty()) throw UsageError("--default: a mesh file was given too (one mesh only)");
        options.defaultMesh = true;
        return true;
    }
    if (arg.empty() || arg.compare(0, 2, "--") == 0) return false;
    if (!options.meshPath.empty() || options.defaultMesh)
        throw UsageError("unexpected argument '" + arg + "' (one mesh only)");
    options.meshPath = arg;
    return true;
}

// Far's bilinear patches for mode all (the same as its smooth ones there,
// without isolating face-varying features), its smooth ones otherwise.
bool legacyLinearPatches(const far::Mesh& mesh) {
    return mesh.faceVaryingInterpolation == far::FaceVaryingInterpolation::All;
}

Surface loadSurface(const SurfaceOptions& options) {
    if (options.meshPath.empty() && !options.defaultMesh) throw UsageError("MESH.obj (or --default) is required");
    const int minimumLevel = far::PatchTableOptions::kMinLowPassLevel;
    if (options.table.lowPassModes >= 0 && options.table.isolationLevel > 0 &&
        options.table.isolationLevel < minimumLevel)
        throw UsageError("--low-pass needs an isolation level of " + std::to_string(minimumLevel) +
                         " or more (the filtered 2-rings must be isolated), " +
                         std::to_string(options.table.isolationLevel) + " given");
    Surface surface;
    surface.mesh = options.defaultMesh ? far::defaultMesh() : far::readObj(options.meshPath);
    if (options.faceVarying) surface.mesh.faceVaryingInterpolation = *options.faceVarying;
    surface.refiner = far::createTopologyRefiner(surface.mesh);
    far::PatchTableOptions tableOptions = options.table;
    tableOptions.generateFVarLegacyLinearPatches = legacyLinearPatches(surface.mesh);
    const auto start = std::chrono::steady_clock::now();
    try {
        surface.table.reset(far::PatchTableFactory::Create(*surface.refiner, tableOptions));
    } catch (const far::LimitError& error) {
        throw far::InputError(surface.mesh.name + ": " + error.what());
    }
    surface.buildSeconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    if (!surface.table) throw std::runtime_error(surface.mesh.name + ": could not build a patch table");
    return surface;
}

std::vector<Eigen::Vector2d> faceVaryingValues(const Surface& surface) {
    const far::PatchTable& table = *surface.table;
    if (table.GetNumFVarChannels() == 0)
        throw std::runtime_error(surface.mesh.name + ": the mesh has no texture coordinates (vt, f v/vt)");
    far::PatchTableOptions depths(table.GetIsolationLevel());
    depths.secondaryLevel = table.GetSecondaryLevel();
    depths.generateFVarTables = true;
    depths.generateFVarLegacyLinearPatches = legacyLinearPatches(surface.mesh);
    OpenSubdiv::Far::TopologyRefiner& refiner = *surface.refiner;
    if (refiner.GetMaxLevel() == 0) refiner.RefineAdaptive(depths.GetRefineAdaptiveOptions());
    return far::refineFaceVaryingValues(refiner, table, 0, surface.mesh.uvs);
}

std::string lowPassReport(const OpenSubdiv::Far::TopologyRefiner& base, const std::vector<Eigen::Vector3d>& positions,
                          const far::PatchTableOptions& options) {
    far::PatchTableOptions filteredOptions = options;
    filteredOptions.keepTopology = true;  // the G2 test walks the refined faces
    const std::unique_ptr<far::PatchTable> filtered(far::PatchTableFactory::Create(base, filteredOptions));
    far::PatchTableOptions unfilteredOptions = options;
    unfilteredOptions.lowPassModes = -1;
    unfilteredOptions.isolationLevel = filtered->GetIsolationLevel();
    unfilteredOptions.secondaryLevel = filtered->GetSecondaryLevel();
    const std::unique_ptr<far::PatchTable> unfiltered(far::PatchTableFactory::Create(base, unfilteredOptions));
    const far::CapStorage lowByValence = far::measureCapStorage(*filtered);
    const far::CapStorage fullByValence = far::measureCapStorage(*unfiltered);
    const far::CapStorage::Part low = lowByValence.total(), full = fullByValence.total();
    const osd::EdgeGap g2 = osd::measureEdgeContinuity(*filtered, positions, far::PatchKind::BisepticModes);
    const osd::LowPassDisplacement moved = osd::measureLowPassDisplacement(*filtered, *unfiltered, positions);
    const double perCap = low.caps > 0 ? static_cast<double>(low.bytes()) / low.caps : 0.0;
    const double perCapFull = full.caps > 0 ? static_cast<double>(full.bytes()) / full.caps : 0.0;
    char text[1600];
    std::snprintf(
        text, sizeof text,
        "low-pass filter: modes |l| <= %d kept, caps at level %d\n"
        "  cap storage: %d caps, %zu mode-patch points (3 doubles) + index blocks = %zu bytes (%.0f per cap); "
        "unfiltered: %zu points, %zu bytes (%.0f per cap)\n"
        "  filtered 2-ring points: %zu (6n per cap, beside the 2-rings' own points)\n"
        "  G2 across the mode patches' edges: curvature gap %.3e, position %.3e, normal %.3e rad (%d edges)\n"
        "  displacement from the unfiltered surface: %.3e of the bbox diagonal (largest over %d samples of the %d "
        "patches that take filtered points)\n"
        "  gap where those patches meet unfiltered ones: %.3e of the bbox diagonal (%d edge samples)\n",
        filtered->GetLowPassModes(), filtered->GetSecondaryLevel(), low.caps, low.capPoints, low.bytes(), perCap,
        full.capPoints, full.bytes(), perCapFull, low.filteredRingPoints, g2.curvature, g2.position, g2.normalAngle,
        g2.edges, moved.largest, moved.samples, moved.patches, moved.boundary, moved.boundarySamples);
    std::string report = text;
    for (const auto& [valence, part] : lowByValence.byValence) {
        const auto unfilteredPart = fullByValence.byValence.find(valence);
        const double unfilteredBytes = unfilteredPart == fullByValence.byValence.end()
                                           ? 0.0
                                           : static_cast<double>(unfilteredPart->second.bytes()) / unfilteredPart->second.caps;
        std::snprintf(text, sizeof text,
                      "  cap storage per valence-%d cap: %.0f bytes (%zu mode-patch points, %zu index bytes); "
                      "unfiltered %.0f bytes\n",
                      valence, static_cast<double>(part.bytes()) / part.caps, part.capPoints / part.caps,
                      part.patchIndexBytes / part.caps, unfilteredBytes);
        report += text;
    }
    return report;
}

std::string formatNumber(double value) {
    char buffer[32];
    std::snprintf(buffer, sizeof buffer, "%.17g", value);
    return buffer;
}

}  // namespace osdg2::cli
