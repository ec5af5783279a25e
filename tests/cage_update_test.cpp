// Deforming cages: moving the base vertices and applying the control point
// stencil table gives the control points and the limit surface of the moved
// cage. The reference takes the moved positions through code that is not the
// table's: OpenSubdiv's own refinement stencils and patch evaluation on the
// regular part, and the per-valence cap stencils (stencil::applyCapStencil)
// on the 2-rings of OpenSubdiv's refined vertices for the caps. A table
// rebuilt from the moved mesh is the same table (construction reads topology
// only). Negative control: one moved vertex left out of the update.
#include "built.h"

#include "osdg2/osd/cpu_evaluator.h"
#include "osdg2/stencil/cap_stencil.h"

#include <gtest/gtest.h>

#include <cstdio>
#include <random>
#include <string>

namespace {

using namespace osdg2;

// Largest differences of a table's control points (`points`, evaluated from
// some base positions) from the reference built from the moved cage, each
// relative to the model's size.
struct Discrepancy {
    double refined = 0;  // the refined vertices (the first stage)
    double caps = 0;     // the biseptic caps' points
    double surface = 0;  // position and first derivatives on regular patches
    int caps_compared = 0, samples = 0;
};

// The largest distance between patch `patch`'s 64 points and the cap
// stencil's 8 x 8 net, over the 8 ways of laying one grid onto the other
// (the ptex frame of the face may be rotated or mirrored against the
// sector's).
double capDistance(const std::vector<Eigen::Vector3d>& points, const int* indices, const std::vector<Eigen::Vector3d>& net) {
    double best = std::numeric_limits<double>::infinity();
    for (int transform = 0; transform < 8; ++transform) {
        double worst = 0;
        for (int i = 0; i < 8; ++i)
            for (int j = 0; j < 8; ++j) {
                int a = (transform & 1) ? 7 - i : i, b = (transform & 2) ? 7 - j : j;
                if (transform & 4) std::swap(a, b);
                worst = std::max(worst, (points[indices[a * 8 + b]] - net[i * 8 + j]).norm());
            }
        best = std::min(best, worst);
    }
    return best;
}

Discrepancy compareWithReference(const far::PatchTable& table, const std::vector<Eigen::Vector3d>& points,
                                 const test::FarReference& reference, double size) {
    Discrepancy d;
    // The first stage: Far's own stencils of every refined vertex.
    const OpenSubdiv::Far::TopologyRefiner& refiner = reference.refiner();
    for (int level = 0, index = 0; level < refiner.GetNumLevels(); ++level)
        for (int v = 0; v < refiner.GetLevel(level).GetNumVertices(); ++v, ++index)
            d.refined = std::max(d.refined, (points[index] - reference.vertex(level, v)).norm() / size);
    // The caps: the cap stencil applied to the 2-ring of Far's refined vertices.
    const far::StencilTable& stencils = table.GetControlPointStencilTable();
    EXPECT_EQ(stencils.FirstLocalPoint(), refiner.GetNumVerticesTotal());
    for (const far::VertexCoverage& coverage : table.GetCoverage()) {
        if (!coverage.covered) continue;
        far::TwoRing ring;
        EXPECT_EQ(far::gatherTwoRing(refiner.GetLevel(coverage.level), coverage.levelVertex, ring), "");
        std::vector<Eigen::Vector3d> ringPoints;
        for (OpenSubdiv::Far::Index point : ring.points) ringPoints.push_back(reference.vertex(coverage.level, point));
        const auto nets = stencil::applyCapStencil(*stencil::capStencil(ring.valence, table.GetVariant()), ringPoints);
        for (int sector = 0; sector < ring.valence; ++sector)
            for (int p = 0; p < table.GetNumPatchesTotal(); ++p) {
                const far::PatchTable::Patch& patch = table.GetPatch(p);
                if (patch.kind != far::PatchKind::Biseptic || patch.level != coverage.level ||
                    patch.levelFace != ring.faces[sector])
                    continue;
                d.caps = std::max(d.caps, capDistance(points, table.GetPatchControlPoints() + patch.firstControlPoint,
                                                      nets[sector]) / size);
                ++d.caps_compared;
            }
    }
    // The surface: every regular patch at two points, against Far's evaluation.
    for (int p = 0; p < table.GetNumPatchesTotal(); ++p) {
        if (table.GetPatch(p).kind != far::PatchKind::Regular) continue;
        for (const auto& [s, t] : {std::pair{0.3, 0.6}, std::pair{0.9, 0.05}}) {
            double u = s, v = t;
            table.GetPatch(p).param.Unnormalize(u, v);
            test::FarReference::Sample expected;
            if (!reference.evaluateRegular(table.GetPatch(p).param.GetFaceId(), u, v, expected)) continue;
            const osd::LimitSample got = osd::evaluate(table, points, p, u, v);
            d.surface = std::max({d.surface, (got.position - expected.position).norm() / size,
                                  (got.du - expected.du).norm() / std::max(size, expected.du.norm()),
                                  (got.dv - expected.dv).norm() / std::max(size, expected.dv.norm())});
            ++d.samples;
        }
    }
    return d;
}

std::vector<Eigen::Vector3d> update(const far::PatchTable& table, const std::vector<Eigen::Vector3d>& base) {
    std::vector<Eigen::Vector3d> points(table.GetNumControlPoints());
    const OpenSubdiv::Osd::BufferDescriptor desc(0, 3, 3);
    EXPECT_TRUE(osd::CpuEvaluator::EvalStencils<double>(base.front().data(), desc, points.front().data(), desc,
                                                        table.GetControlPointStencilTable()));
    return points;
}

class CageUpdate : public ::testing::TestWithParam<const char*> {};

TEST_P(CageUpdate, StencilsOnMovedVerticesGiveTheMovedSurface) {
    // The car at one level (2): caps and Gregory end caps side by side, and
    // a twentieth of the patches of its creases' full depth.
    const std::string name = GetParam();
    const test::Built original =
        test::build(test::shape(name), name == "catmark_car" ? test::atLevel(2) : far::PatchTableOptions{});
    const far::PatchTable& table = *original.table;
    ASSERT_GT(test::countPatches(table, far::PatchKind::Biseptic), 0) << "the shape should exercise the G2 caps";

    // Every base vertex moved by up to 5 % of the model's size.
    const double size = test::diagonalOf(original.mesh.positions);
    const far::Mesh moved = test::jittered(original.mesh, 12345, 0.05 * size);
    const test::FarReference reference(original.mesh, moved.positions, table.GetIsolationLevel(),
                                       table.GetSecondaryLevel());

    const Discrepancy d = compareWithReference(table, update(table, moved.positions), reference, size);
    std::printf("[ %s ] moved cage: refined vertices %.1e, %d cap patches %.1e, %d regular samples %.1e\n",
                name.c_str(), d.refined, d.caps_compared, d.caps, d.samples, d.surface);
    EXPECT_EQ(d.caps_compared, test::countPatches(table, far::PatchKind::Biseptic));
    EXPECT_GT(d.samples, 100);
    EXPECT_LE(d.refined, 1e-14);
    EXPECT_LE(d.caps, 1e-13);
    EXPECT_LE(d.surface, 1e-13);

    // Negative control: the update misses one moved vertex (an extraordinary
    // one, under caps and regular patches), which the comparison must see.
    std::vector<Eigen::Vector3d> stale = moved.positions;
    const auto refiner = far::createTopologyRefiner(original.mesh);
    int vertex = 0;
    while (refiner->GetLevel(0).GetVertexEdges(vertex).size() == 4) ++vertex;
    stale[vertex] = original.mesh.positions[vertex];
    const double offset = (moved.positions[vertex] - original.mesh.positions[vertex]).norm() / size;
    const Discrepancy missed = compareWithReference(table, update(table, stale), reference, size);
    std::printf("[ %s ] vertex %d not moved (%.1e): refined vertices %.1e, caps %.1e, surface %.1e\n", name.c_str(),
                vertex, offset, missed.refined, missed.caps, missed.surface);
    EXPECT_GT(missed.refined, 0.1 * offset);
    EXPECT_GT(missed.caps, 1e-3 * offset);
    EXPECT_GT(missed.surface, 1e-3 * offset);

    // Rebuilt from the moved mesh, the table is the same: construction reads
    // the topology alone.
    const test::Built rebuilt =
        test::build(moved, name == "catmark_car" ? test::atLevel(2) : far::PatchTableOptions{});
    const far::StencilTable& s0 = table.GetControlPointStencilTable();
    const far::StencilTable& s1 = rebuilt.table->GetControlPointStencilTable();
    EXPECT_EQ(s0.sizes, s1.sizes);
    EXPECT_EQ(s0.indices, s1.indices);
    EXPECT_EQ(s0.weights, s1.weights);
}

INSTANTIATE_TEST_SUITE_P(Shapes, CageUpdate, ::testing::Values("catmark_car", "catmark_pole8", "catmark_nonquads"));

}  // namespace
