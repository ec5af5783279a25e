// A mesh and its G2 patch table, shared by the test suites that build tables
// from OpenSubdiv's shapes (OSDG2_MESH_DIR).
#pragma once

#include "osdg2/far/mesh.h"
#include "osdg2/far/patch_table.h"

#include <Eigen/Dense>

#include <memory>
#include <string>
#include <utility>
#include <vector>

namespace osdg2::test {

struct Built {
    far::Mesh mesh;
    std::unique_ptr<far::PatchTable> table;
};

inline Built build(far::Mesh mesh, far::PatchTableOptions options = {}) {
    Built built;
    built.mesh = std::move(mesh);
    built.table.reset(far::PatchTableFactory::Create(*far::createTopologyRefiner(built.mesh), options));
    return built;
}

// One of OpenSubdiv's shapes by name ("catmark_cube").
inline far::Mesh shape(const std::string& name) {
    return far::readObj(std::string(OSDG2_MESH_DIR) + "/" + name + ".obj");
}

inline double diagonalOf(const std::vector<Eigen::Vector3d>& positions) {
    Eigen::AlignedBox3d box;
    for (const Eigen::Vector3d& p : positions) box.extend(p);
    return box.diagonal().norm();
}

}  // namespace osdg2::test
