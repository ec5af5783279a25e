// osdg2 info: what the patch table of a mesh holds: cage size, extraordinary
// vertices, which got biseptic G2 caps and why the others fell back to
// Gregory end caps, patches by kind.
#include "command.h"
#include "surface.h"

#include <iostream>
#include <map>

namespace osdg2::cli {

int runInfo(const std::vector<std::string>& args) {
    SurfaceOptions options;
    for (std::size_t i = 0; i < args.size(); ++i)
        if (!parseSurfaceOption(args, i, options)) throw UsageError("unknown argument '" + args[i] + "'");
    const Surface surface = loadSurface(options);
    const far::Mesh& mesh = surface.mesh;
    const far::PatchTable& table = *surface.table;

    int quads = 0;
    for (int count : mesh.faceVertexCounts) quads += count == 4;
    std::map<int, int> byValence;
    std::map<std::string, int> fallbacks;
    int covered = 0;
    for (const far::VertexCoverage& vertex : table.GetCoverage()) {
        ++byValence[vertex.valence];
        if (vertex.covered)
            ++covered;
        else
            ++fallbacks[vertex.reason];
    }
    std::map<far::PatchKind, int> byKind;
    for (int p = 0; p < table.GetNumPatches(); ++p) ++byKind[table.GetPatch(p).kind];

    writeOutput("-", [&](std::ostream& out) {
        for (const std::string& warning : mesh.warnings) out << "warning: " << warning << "\n";
        out << "mesh: " << mesh.name << "\n"
            << "faces: " << mesh.faceCount() << " (" << quads << " quads, " << mesh.faceCount() - quads
            << " other)\n"
            << "vertices: " << mesh.positions.size() << "\n"
            << "ptex faces: " << table.GetNumPtexFaces() << "\n"
            << "isolation level: " << table.GetIsolationLevel() << "\n"
            << "variant: " << stencil::variantName(table.GetVariant()) << "\n"
            << "extraordinary vertices: " << table.GetCoverage().size();
        const char* separator = " (";
        for (const auto& [valence, count] : byValence) {
            out << separator << "valence " << valence << ": " << count;
            separator = ", ";
        }
        out << (byValence.empty() ? "" : ")") << "\n"
            << "covered (biseptic G2 caps): " << covered << "\n"
            << "fallback (Gregory end caps): " << table.GetCoverage().size() - covered << "\n";
        for (const auto& [reason, count] : fallbacks) out << "  " << reason << ": " << count << "\n";
        out << "patches: " << table.GetNumPatches();
        separator = " (";
        for (far::PatchKind kind : {far::PatchKind::Regular, far::PatchKind::Biseptic, far::PatchKind::Gregory}) {
            out << separator << far::patchKindName(kind) << " " << byKind[kind];
            separator = ", ";
        }
        out << ")\n"
            << "control points: " << table.GetNumControlPoints() << "\n";
    });
    return 0;
}

}  // namespace osdg2::cli
