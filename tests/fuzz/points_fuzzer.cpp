// libFuzzer target: the points file of `osdg2 eval` (plugin/cli/points_file.cpp)
// on arbitrary bytes, against catmark_cube's 6 ptex faces; what reads is
// evaluated as eval does (patch lookup, limit sample, curvature). Bad input
// must be one std::runtime_error line "fuzz.pts:LINE: ..."; anything else is
// a finding.
#include "points_file.h"

#include "osdg2/far/mesh.h"
#include "osdg2/far/patch_table.h"
#include "osdg2/osd/cpu_evaluator.h"

#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <sstream>
#include <stdexcept>
#include <string>

namespace {

using namespace osdg2;

struct Cube {
    far::Mesh mesh = far::readObj(OSDG2_FUZZ_CUBE);
    std::unique_ptr<far::PatchTable> table{far::PatchTableFactory::Create(*far::createTopologyRefiner(mesh))};
    std::vector<Eigen::Vector3d> points = osd::controlPoints(*table, mesh.positions);
    far::PatchMap map{*table};
};

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
    static const Cube cube;
    std::istringstream in(std::string(reinterpret_cast<const char*>(data), size));
    std::vector<cli::EvalPoint> points;
    try {
        points = cli::parsePoints(in, "fuzz.pts", cube.table->GetNumPtexFaces());
    } catch (const std::runtime_error& error) {
        const std::string message = error.what();
        if (message.find('\n') != std::string::npos || message.rfind("fuzz.pts:", 0) != 0) {
            std::fprintf(stderr, "bad message: %s\n", message.c_str());
            std::abort();
        }
        return 0;
    }
    for (const cli::EvalPoint& point : points) {
        const far::PatchMap::Handle* handle = cube.map.FindPatch(point.face, point.u, point.v);
        if (!handle) std::abort();  // every (u, v) in [0,1] of a cube face lies on a patch
        (void)osd::curvatureOf(osd::evaluate(*cube.table, cube.points, handle->patchIndex, point.u, point.v));
    }
    return 0;
}
