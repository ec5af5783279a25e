// osdg2 info: what the patch table of a mesh holds: cage size, extraordinary
// vertices, which got biseptic G2 caps and why the others fell back to
// Gregory end caps, patches by kind. With --continuity, the measured
// continuity across the patch edges at the examined extraordinary vertices,
// for the G2 caps and for OpenSubdiv's Gregory end caps side by side.
#include "command.h"
#include "surface.h"

#include "osdg2/osd/cpu_evaluator.h"
#include "osdg2/osd/edge_continuity.h"

#include <algorithm>
#include <chrono>

#include <cstdio>
#include <iostream>
#include <map>

namespace osdg2::cli {

namespace {

std::string formatGap(double value) {
    char buffer[32];
    std::snprintf(buffer, sizeof buffer, "%.3e", value);
    return buffer;
}

// The curvature-tensor test (osd::measureEdgeContinuity) on the biseptic
// patches of `surface` and on the Gregory patches of the same mesh built with
// OpenSubdiv's end caps everywhere.
void writeContinuity(std::ostream& out, const Surface& surface, const SurfaceOptions& options) {
    SurfaceOptions gregoryOptions = options;
    gregoryOptions.table.g2EndCaps = false;
    gregoryOptions.table.lowPassModes = -1;
    gregoryOptions.table.isolationLevel = surface.table->GetIsolationLevel();
    gregoryOptions.table.secondaryLevel = surface.table->GetSecondaryLevel();
    const auto refiner = far::createTopologyRefiner(surface.mesh);
    const std::unique_ptr<far::PatchTable> gregory(far::PatchTableFactory::Create(*refiner, gregoryOptions.table));
    const far::PatchKind capKind =
        surface.table->GetLowPassModes() >= 0 ? far::PatchKind::BisepticModes : far::PatchKind::Biseptic;
    const osd::EdgeGap g2 = osd::measureEdgeContinuity(*surface.table, surface.mesh.positions, capKind);
    const osd::EdgeGap gregoryGap =
        osd::measureEdgeContinuity(*gregory, surface.mesh.positions, far::PatchKind::Gregory);
    char line[160];
    out << "continuity across patch edges at the extraordinary vertices (curvature-tensor test):\n";
    std::snprintf(line, sizeof line, "  %-34s %16s %16s\n", "", "G2 caps", "Gregory caps");
    out << line;
    auto row = [&](const char* name, const std::string& a, const std::string& b) {
        std::snprintf(line, sizeof line, "  %-34s %16s %16s\n", name, a.c_str(), b.c_str());
        out << line;
    };
    row("edges measured", std::to_string(g2.edges), std::to_string(gregoryGap.edges));
    row("samples", std::to_string(g2.samples), std::to_string(gregoryGap.samples));
    row("position gap (of bbox diagonal)", formatGap(g2.position), formatGap(gregoryGap.position));
    row("normal angle gap (radians)", formatGap(g2.normalAngle), formatGap(gregoryGap.normalAngle));
    row("curvature gap (relative, G2 test)", formatGap(g2.curvature), formatGap(gregoryGap.curvature));
    if (g2.creaseEdges + gregoryGap.creaseEdges > 0) {
        row("crease edges (C0 only, not above)", std::to_string(g2.creaseEdges), std::to_string(gregoryGap.creaseEdges));
        row("position gap across creases", formatGap(g2.creasePosition), formatGap(gregoryGap.creasePosition));
    }
    const osd::BoundaryCurveGap curves = osd::measureBoundaryCurves(*surface.table, surface.mesh.positions);
    if (curves.edges > 0) {
        row("cap edges on boundaries and creases", std::to_string(curves.edges), "");
        row("distance to the limit curve", formatGap(curves.distance), "");
    }
}

// Construction and update time, and the table's memory part by part.
void writeCost(std::ostream& out, const Surface& surface) {
    const far::PatchTable& table = *surface.table;
    const std::vector<Eigen::Vector3d>& base = surface.mesh.positions;
    std::vector<Eigen::Vector3d> points(table.GetNumControlPoints());
    double update = 1e30;
    if (!base.empty() && !points.empty())
        for (int repeat = 0; repeat < 3; ++repeat) {
            const auto start = std::chrono::steady_clock::now();
            const osd::BufferDescriptor desc(0, 3, 3);
            osd::CpuEvaluator::EvalStencils<double>(base.front().data(), desc, points.front().data(), desc,
                                                    table.GetControlPointStencilTable());
            update = std::min(update, std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count());
        }
    char line[400];
    std::snprintf(line, sizeof line, "construction: %.3f s (PatchTableFactory::Create)\n", surface.buildSeconds);
    out << line;
    std::snprintf(line, sizeof line, "stencil update: %.3f ms (EvalStencils, double, best of 3)\n",
                  points.empty() ? 0.0 : 1e3 * update);
    out << line;
    const far::TableMemory memory = far::measureMemory(table);
    std::snprintf(line, sizeof line,
                  "memory: %.2f MB (base copies %.2f, stage-1 stencils %.2f, local point rows %.2f, spectral caps "
                  "%.3f + per valence %.3f, control point indices %.2f, patch records %.2f, OpenSubdiv table %.2f, "
                  "double weights %.2f)\n",
                  1e-6 * memory.total(), 1e-6 * memory.baseCopies, 1e-6 * memory.stage1Stencils,
                  1e-6 * memory.localPointRows, 1e-6 * memory.capTables, 1e-6 * memory.capValenceTables,
                  1e-6 * memory.controlPoints, 1e-6 * memory.patchArrays, 1e-6 * memory.farTable,
                  1e-6 * memory.doubleWeights);
    out << line;
}

}  // namespace

int runInfo(const std::vector<std::string>& args) {
    SurfaceOptions options;
    bool continuity = false;
    for (std::size_t i = 0; i < args.size(); ++i) {
        if (args[i] == "--continuity")
            continuity = true;
        else if (!parseSurfaceOption(args, i, options))
            throw UsageError("unknown argument '" + args[i] + "'");
    }
    options.table.keepTopology = continuity;  // the continuity test walks the refined faces
    const Surface surface = loadSurface(options);
    const far::Mesh& mesh = surface.mesh;
    const far::PatchTable& table = *surface.table;

    int quads = 0;
    for (int count : mesh.faceVertexCounts) quads += count == 4;
    std::map<int, int> byValence;
    std::map<std::string, int> fallbacks, notes;
    int covered = 0;
    for (const far::VertexCoverage& vertex : table.GetCoverage()) {
        ++byValence[vertex.valence];
        if (vertex.covered)
            ++covered;
        else
            ++fallbacks[vertex.reason];
        if (!vertex.note.empty()) ++notes[vertex.note];
    }
    std::map<far::PatchKind, int> byKind;
    for (int p = 0; p < table.GetNumPatchesTotal(); ++p) ++byKind[table.GetPatch(p).kind];

    writeOutput("-", [&](std::ostream& out) {
        for (const std::string& warning : mesh.warnings) out << "warning: " << warning << "\n";
        out << "mesh: " << mesh.name << "\n"
            << "faces: " << mesh.faceCount() << " (" << quads << " quads, " << mesh.faceCount() - quads
            << " other)\n"
            << "vertices: " << mesh.positions.size() << "\n"
            << "ptex faces: " << table.GetNumPtexFaces() << "\n"
            << "isolation level: " << table.GetIsolationLevel()
            << (table.GetSecondaryLevel() != table.GetIsolationLevel()
                    ? " (smooth extraordinary vertices: " + std::to_string(table.GetSecondaryLevel()) + ")"
                    : std::string())
            << "\n"
            << "variant: " << stencil::variantName(table.GetVariant()) << "\n"
            << "extraordinary vertices: " << table.GetCoverage().size();
        const char* separator = " (";
        for (const auto& [valence, count] : byValence) {
            out << separator << "valence " << valence << ": " << count;
            separator = ", ";
        }
        out << (byValence.empty() ? "" : ")") << "\n"
            << "covered (biseptic G2 caps): " << covered << "\n";
        for (const auto& [note, count] : notes) out << "  in part, " << note << ": " << count << "\n";
        out
            << "fallback (Gregory end caps): " << table.GetCoverage().size() - covered << "\n";
        for (const auto& [reason, count] : fallbacks) out << "  " << reason << ": " << count << "\n";
        out << "patches: " << table.GetNumPatchesTotal();
        separator = " (";
        for (far::PatchKind kind : {far::PatchKind::Regular, far::PatchKind::Biseptic, far::PatchKind::Gregory,
                                    far::PatchKind::BisepticModes}) {
            if (kind == far::PatchKind::BisepticModes && byKind[kind] == 0) continue;
            out << separator << far::patchKindName(kind) << " " << byKind[kind];
            separator = ", ";
        }
        out << ")\n"
            << "control points: " << table.GetNumControlPoints() << "\n";
        writeCost(out, surface);
        if (options.table.lowPassModes >= 0)
            out << lowPassReport(*surface.refiner, mesh.positions, options.table);
        if (continuity) writeContinuity(out, surface, options);
    });
    return 0;
}

}  // namespace osdg2::cli
