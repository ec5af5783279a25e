// libFuzzer target: the OBJ reader with OpenSubdiv's `t` tags
// (far::parseObj), topology validation (far::createTopologyRefiner) and the
// G2 patch table (far::PatchTableFactory::Create) on what reads, then a few
// limit points. Bad input must come back as far::InputError or
// far::LimitError with a one-line message; anything else escaping, a crash,
// a sanitizer report, a hang or unbounded memory is a finding.
// The memory budget (OSDG2_MEMORY_LIMIT, 64 MiB) bounds every table; the
// harness skips valences above 64 only to keep each input fast (a new
// valence's cap stencil is computed once per process, 0.1-10 s above 64).
#include "osdg2/far/mesh.h"
#include "osdg2/far/patch_table.h"
#include "osdg2/far/resource_limits.h"
#include "osdg2/osd/cpu_evaluator.h"

#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <cstdio>
#include <sstream>
#include <string>

namespace {

using namespace osdg2;

void requireOneLine(const char* message) {
    for (const char* c = message; *c; ++c)
        if (*c == '\n' || *c == '\r') {
            std::fprintf(stderr, "multi-line message: %s\n", message);
            std::abort();
        }
}

int largestValence(const OpenSubdiv::Far::TopologyRefiner& refiner) {
    const OpenSubdiv::Far::TopologyLevel& base = refiner.GetLevel(0);
    int largest = 0;
    for (int v = 0; v < base.GetNumVertices(); ++v) largest = std::max(largest, base.GetVertexEdges(v).size());
    for (int f = 0; f < base.GetNumFaces(); ++f) largest = std::max(largest, base.GetFaceVertices(f).size());
    return largest;
}

}  // namespace

extern "C" int LLVMFuzzerInitialize(int*, char***) {
    setenv("OSDG2_MEMORY_LIMIT", "64M", 1);
    return 0;
}

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
    std::istringstream in(std::string(reinterpret_cast<const char*>(data), size));
    try {
        const far::Mesh mesh = far::parseObj(in, "fuzz.obj");
        const auto refiner = far::createTopologyRefiner(mesh);
        if (largestValence(*refiner) > 64) return 0;
        far::PatchTableOptions options;
        // The first byte picks automatic isolation (most inputs) or a fixed level 1..3.
        if (size > 0 && data[0] % 4 != 0) options.isolationLevel = data[0] % 4;
        const std::unique_ptr<far::PatchTable> table(far::PatchTableFactory::Create(*refiner, options));
        const std::vector<Eigen::Vector3d> points = osd::controlPoints(*table, mesh.positions);
        const far::PatchMap map(*table);
        for (int face = 0; face < table->GetNumPtexFaces() && face < 16; ++face) {
            if (const far::PatchMap::Handle* handle = map.FindPatch(face, 0.25, 0.75))
                (void)osd::curvatureOf(osd::evaluate(*table, points, handle->patchIndex, 0.25, 0.75));
        }
    } catch (const far::InputError& error) {
        requireOneLine(error.what());
    } catch (const far::LimitError& error) {
        requireOneLine(error.what());
    }
    return 0;
}
