// Deforming cages: moving the base vertices and applying the control point
// stencil table gives the same control points and the same limit surface as
// rebuilding the patch table from a mesh with the moved positions.
#include "osdg2/far/mesh.h"
#include "osdg2/far/patch_table.h"
#include "osdg2/osd/cpu_evaluator.h"

#include <gtest/gtest.h>

#include <random>
#include <string>

namespace {

using namespace osdg2;

struct Built {
    far::Mesh mesh;
    std::unique_ptr<far::PatchTable> table;
};

Built build(far::Mesh mesh) {
    Built built;
    built.mesh = std::move(mesh);
    built.table.reset(far::PatchTableFactory::Create(*far::createTopologyRefiner(built.mesh)));
    return built;
}

double diagonal(const std::vector<Eigen::Vector3d>& positions) {
    Eigen::Vector3d lo = positions.front(), hi = positions.front();
    for (const auto& p : positions) {
        lo = lo.cwiseMin(p);
        hi = hi.cwiseMax(p);
    }
    return (hi - lo).norm();
}

class CageUpdate : public ::testing::TestWithParam<const char*> {};

TEST_P(CageUpdate, StencilsOnMovedVerticesEqualRebuilding) {
    const Built original = build(far::readObj(std::string(OSDG2_MESH_DIR) + "/" + GetParam() + ".obj"));
    ASSERT_TRUE(original.table);
    int biseptic = 0;
    for (int p = 0; p < original.table->GetNumPatchesTotal(); ++p)
        biseptic += original.table->GetPatch(p).kind == far::PatchKind::Biseptic;
    ASSERT_GT(biseptic, 0) << "the shape should exercise the G2 caps";

    // Move every base vertex by up to 5 % of the model's size.
    far::Mesh moved = original.mesh;
    const double size = diagonal(moved.positions);
    std::mt19937 random(12345);
    std::uniform_real_distribution<double> offset(-0.05 * size, 0.05 * size);
    for (auto& p : moved.positions) p += Eigen::Vector3d(offset(random), offset(random), offset(random));

    const std::vector<Eigen::Vector3d> updated = osd::controlPoints(*original.table, moved.positions);
    const Built rebuilt = build(moved);
    const std::vector<Eigen::Vector3d> fresh = osd::controlPoints(*rebuilt.table, moved.positions);
    ASSERT_EQ(rebuilt.table->GetNumControlPoints(), original.table->GetNumControlPoints());
    ASSERT_EQ(rebuilt.table->GetNumPatchesTotal(), original.table->GetNumPatchesTotal());
    ASSERT_EQ(updated.size(), fresh.size());
    double worst = 0;
    for (std::size_t i = 0; i < updated.size(); ++i) worst = std::max(worst, (updated[i] - fresh[i]).norm());
    EXPECT_LE(worst, 1e-12 * std::max(1.0, size)) << GetParam();

    // The limit surface at random points, position and derivatives.
    const far::PatchMap originalMap(*original.table), rebuiltMap(*rebuilt.table);
    std::uniform_int_distribution<int> face(0, original.table->GetNumPtexFaces() - 1);
    std::uniform_real_distribution<double> parameter(0.0, 1.0);
    int onBiseptic = 0;
    for (int sample = 0; sample < 2000; ++sample) {
        const int f = face(random);
        const double u = parameter(random), v = parameter(random);
        const far::PatchMap::Handle* originalHandle = originalMap.FindPatch(f, u, v);
        const far::PatchMap::Handle* rebuiltHandle = rebuiltMap.FindPatch(f, u, v);
        ASSERT_TRUE(originalHandle && rebuiltHandle);
        const int patch = originalHandle->patchIndex;
        ASSERT_EQ(rebuiltHandle->patchIndex, patch);
        onBiseptic += original.table->GetPatch(patch).kind == far::PatchKind::Biseptic;
        const osd::LimitSample a = osd::evaluate(*original.table, updated, patch, u, v);
        const osd::LimitSample b = osd::evaluate(*rebuilt.table, fresh, patch, u, v);
        const std::pair<const Eigen::Vector3d*, const Eigen::Vector3d*> pairs[] = {
            {&a.position, &b.position}, {&a.du, &b.du},   {&a.dv, &b.dv},
            {&a.duu, &b.duu},           {&a.duv, &b.duv}, {&a.dvv, &b.dvv}};
        for (const auto& [x, y] : pairs)
            EXPECT_LE((*x - *y).norm(), 1e-12 * std::max(1.0, x->norm())) << "face " << f << " (" << u << ", " << v << ")";
    }
    EXPECT_GT(onBiseptic, 0) << "some random points should land on biseptic patches";

    // And the table does not depend on the positions at all.
    const far::StencilTable& s0 = original.table->GetControlPointStencilTable();
    const far::StencilTable& s1 = rebuilt.table->GetControlPointStencilTable();
    EXPECT_EQ(s0.sizes, s1.sizes);
    EXPECT_EQ(s0.indices, s1.indices);
    EXPECT_EQ(s0.weights, s1.weights);
}

INSTANTIATE_TEST_SUITE_P(Shapes, CageUpdate, ::testing::Values("catmark_car", "catmark_pole8"));

}  // namespace
