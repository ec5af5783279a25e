// limit_points: limit positions and normals of osdg2's G2 surface at ptex
// points, the way an OpenSubdiv program evaluates a patch table.
//   limit_points MESH.obj POINTS.txt
// POINTS: `face u v` lines as for `osdg2 eval` (# comments, blank lines).
// Prints `px py pz nx ny nz` per point: columns 1-3 and 19-21 of `osdg2 eval`.
#include <osdg2/far/mesh.h>
#include <osdg2/far/patch_table.h>
#include <osdg2/osd/cpu_evaluator.h>

#include <cstdio>
#include <fstream>
#include <iostream>
#include <sstream>

namespace Osd = OpenSubdiv::Osd;

int main(int argc, char** argv) {
    if (argc != 3) {
        std::cerr << "usage: limit_points MESH.obj POINTS.txt\n";
        return 2;
    }
    try {
        // Cage -> Far::TopologyRefiner -> G2 patch table (biseptic end caps).
        const osdg2::far::Mesh mesh = osdg2::far::readObj(argv[1]);
        const auto refiner = osdg2::far::createTopologyRefiner(mesh);
        const std::unique_ptr<osdg2::far::PatchTable> table(osdg2::far::PatchTableFactory::Create(*refiner));

        // Every control point of the table from the cage's positions.
        const Osd::BufferDescriptor xyz(0, 3, 3);
        std::vector<double> cage, controlPoints(3 * table->GetNumControlPoints());
        for (const Eigen::Vector3d& p : mesh.positions) cage.insert(cage.end(), {p.x(), p.y(), p.z()});
        osdg2::osd::CpuEvaluator::EvalStencils(cage.data(), xyz, controlPoints.data(), xyz,
                                               table->GetControlPointStencilTable());

        // (ptex face, u, v) -> patch coordinates (float s, t, as in OpenSubdiv).
        const osdg2::far::PatchMap patchMap(*table);
        std::vector<Osd::PatchCoord> coords;
        std::ifstream in(argv[2]);
        if (!in) throw std::runtime_error(std::string(argv[2]) + ": cannot open points file");
        std::string line;
        for (int number = 1; std::getline(in, line); ++number) {
            std::istringstream fields(line.substr(0, line.find('#')));
            int face;
            double u, v;
            if (!(fields >> face)) continue;
            const osdg2::far::PatchMap::Handle* handle =
                fields >> u >> v ? patchMap.FindPatch(face, u, v) : nullptr;
            if (!handle) throw std::runtime_error(std::string(argv[2]) + ":" + std::to_string(number) + ": no patch");
            coords.emplace_back(*handle, static_cast<float>(u), static_cast<float>(v));
        }

        // Limit positions and first derivatives; the normal is du x dv.
        const int n = static_cast<int>(coords.size());
        std::vector<double> position(3 * n), du(3 * n), dv(3 * n);
        const Osd::BufferDescriptor none;
        osdg2::osd::CpuEvaluator::EvalPatches<double>(controlPoints.data(), xyz, position.data(), xyz, du.data(), xyz,
                                              dv.data(), xyz, nullptr, none, nullptr, none, nullptr, none, n,
                                              coords.data(), *table);
        for (int k = 0; k < n; ++k) {
            const Eigen::Vector3d normal =
                Eigen::Vector3d(&du[3 * k]).cross(Eigen::Vector3d(&dv[3 * k])).normalized();
            std::printf("%.17g %.17g %.17g %.17g %.17g %.17g\n", position[3 * k], position[3 * k + 1],
                        position[3 * k + 2], normal.x(), normal.y(), normal.z());
        }
    } catch (const std::exception& error) {
        std::cerr << "limit_points: " << error.what() << "\n";
        return 1;
    }
    return 0;
}
