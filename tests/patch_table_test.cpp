// The G2 patch table on OpenSubdiv's shapes and on jittered meshes (issue 3):
// G2 across every edge that touches a biseptic patch, with OpenSubdiv's
// Gregory table as the negative control; the regular patches equal
// OpenSubdiv's; closed meshes are watertight; the stencil table feeds
// Osd::CpuEvaluator unchanged.
#include "built.h"

#include "osdg2/far/mesh.h"
#include "osdg2/far/patch_table.h"
#include "osdg2/osd/cpu_evaluator.h"
#include "osdg2/osd/edge_continuity.h"

#include <opensubdiv/far/patchMap.h>
#include <opensubdiv/far/patchTableFactory.h>
#include <opensubdiv/far/stencilTableFactory.h>
#include <opensubdiv/osd/cpuEvaluator.h>

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <map>
#include <random>
#include <set>

using namespace osdg2;
namespace Far = OpenSubdiv::Far;

namespace {

using test::Built;
using test::shape;

// With its topology, for the continuity measurements.
Built buildWithTopology(far::Mesh mesh, far::PatchTableOptions options = {}) {
    return test::build(std::move(mesh), test::keepTopology(options));
}

int count(const far::PatchTable& table, far::PatchKind kind) { return test::countPatches(table, kind); }

// === G2 across every edge touching a biseptic patch

// measureEdgeContinuity evaluates the table's surface in long double: the
// bishop's caps are nearly flat, and double evaluation alone puts 1e-8 of 1/D
// of noise on their curvature (README).
class G2OnShapes : public ::testing::TestWithParam<const char*> {};

TEST_P(G2OnShapes, BisepticEdgesAreG2AndGregoryEdgesAreNot) {
    const char* name = GetParam();
    const Built g2 = buildWithTopology(shape(name));
    ASSERT_GT(count(*g2.table, far::PatchKind::Biseptic), 0);
    const osd::EdgeGap gap = osd::measureEdgeContinuity(*g2.table, g2.mesh.positions, far::PatchKind::Biseptic);
    far::PatchTableOptions gregoryOptions;
    gregoryOptions.g2EndCaps = false;
    gregoryOptions.isolationLevel = g2.table->GetIsolationLevel();
    gregoryOptions.secondaryLevel = g2.table->GetSecondaryLevel();
    const Built gregory = buildWithTopology(shape(name), gregoryOptions);
    ASSERT_EQ(count(*gregory.table, far::PatchKind::Biseptic), 0);
    const osd::EdgeGap baseline =
        osd::measureEdgeContinuity(*gregory.table, gregory.mesh.positions, far::PatchKind::Gregory);
    std::printf("[ %-22s ] level %d, %d biseptic edges: curvature gap %.2e, normal %.2e rad, position %.1e | "
                "Gregory: %d edges, curvature gap %.3f, normal %.1e\n",
                name, g2.table->GetIsolationLevel(), gap.edges, gap.curvature, gap.normalAngle, gap.position,
                baseline.edges, baseline.curvature, baseline.normalAngle);
    EXPECT_GT(gap.edges, 0);
    EXPECT_LE(gap.curvature, 1e-9);
    EXPECT_LE(gap.normalAngle, 1e-9);
    EXPECT_LE(gap.position, 1e-12);
    // The same test on OpenSubdiv's Gregory end caps must fail.
    EXPECT_EQ(baseline.edges, gap.edges);
    EXPECT_GT(baseline.curvature, 1e-3);
}

INSTANTIATE_TEST_SUITE_P(Shapes, G2OnShapes,
                         ::testing::Values("catmark_cube", "catmark_lefthanded", "catmark_righthanded",
                                           "catmark_toroidal_tet", "catmark_pyramid", "catmark_car", "catmark_bishop",
                                           "catmark_rook", "catmark_pawn", "catmark_xord_interior", "catmark_pole8",
                                           "catmark_pole64", "catmark_nonquads", "catmark_cubes_semisharp",
                                           "catmark_chaikin1", "catmark_pyramid_creases2", "catmark_cube_creases1",
                                           "catmark_helmet"),
                         [](const auto& parameter) { return std::string(parameter.param); });

TEST(G2OnJitteredMeshes, RandomCagesStayG2) {
    for (const char* name : {"catmark_cube", "catmark_pole8", "catmark_xord_interior", "catmark_nonquads"})
        for (unsigned seed = 1; seed <= 2; ++seed) {
            const Built g2 = buildWithTopology(test::jittered(shape(name), seed, 0.05));
            const osd::EdgeGap gap = osd::measureEdgeContinuity(*g2.table, g2.mesh.positions, far::PatchKind::Biseptic);
            SCOPED_TRACE(std::string(name) + " seed " + std::to_string(seed));
            std::printf("[ %-22s ] jittered, seed %u: %d biseptic edges, curvature gap %.2e\n", name, seed, gap.edges,
                        gap.curvature);
            EXPECT_GT(gap.edges, 0);
            EXPECT_LE(gap.curvature, 1e-9);
            EXPECT_LE(gap.normalAngle, 1e-9);
        }
}

// Every stencil row sums to 1 (affine invariance) to a few roundings, so that
// the surface of a cage far from the origin is the moved surface.
TEST(PatchTable, EveryStencilRowSumsToOne) {
    for (const char* name : {"catmark_cube", "catmark_car", "catmark_bishop", "catmark_pole64", "catmark_nonquads"}) {
        const Built g2 = test::build(shape(name));
        const far::StencilTable& stencils = g2.table->GetControlPointStencilTable();
        double worst = 0.0;
        for (int s = 0; s < stencils.GetNumStencils(); ++s) {
            if (stencils.sizes[s] == 0) continue;  // the replaced Gregory points
            long double sum = 0.0L;
            for (int e = stencils.offsets[s]; e < stencils.offsets[s] + stencils.sizes[s]; ++e) sum += stencils.weights[e];
            worst = std::max(worst, static_cast<double>(std::abs(sum - 1.0L)));
        }
        EXPECT_LE(worst, 4e-15) << name;
    }
}

// Every cap variant is G2 across every biseptic edge, and the measurement
// reaches them all: as many edges as the same table's Gregory end caps have.
// Negative controls: with the caps disabled there is no biseptic edge to
// measure, and the Gregory edges themselves fail the bound.
TEST(G2OnShapes, EveryVariantIsG2) {
    const auto isG2 = [](const osd::EdgeGap& gap, int edges) {
        return gap.edges > 0 && gap.edges == edges && gap.curvature <= 1e-9 && gap.normalAngle <= 1e-9;
    };
    far::PatchTableOptions disabled;
    disabled.g2EndCaps = false;
    const Built gregory = buildWithTopology(shape("catmark_toroidal_tet"), disabled);
    const osd::EdgeGap gregoryEdges =
        osd::measureEdgeContinuity(*gregory.table, gregory.mesh.positions, far::PatchKind::Gregory);
    ASSERT_GT(gregoryEdges.edges, 0);
    std::set<std::vector<double>> tables;  // the variant reaches the table: three different ones
    for (auto variant : {stencil::Variant::Loop04, stencil::Variant::Fair, stencil::Variant::FairLimit}) {
        far::PatchTableOptions options;
        options.variant = variant;
        options.isolationLevel = gregory.table->GetIsolationLevel();
        options.secondaryLevel = gregory.table->GetSecondaryLevel();
        const Built g2 = buildWithTopology(shape("catmark_toroidal_tet"), options);
        const osd::EdgeGap gap = osd::measureEdgeContinuity(*g2.table, g2.mesh.positions, far::PatchKind::Biseptic);
        std::printf("[ %-10s ] %d biseptic edges (Gregory table: %d), curvature gap %.2e, normal %.2e\n",
                    stencil::variantName(variant), gap.edges, gregoryEdges.edges, gap.curvature, gap.normalAngle);
        EXPECT_TRUE(isG2(gap, gregoryEdges.edges)) << stencil::variantName(variant);
        tables.insert(far::denseCapStencils(g2.table->GetControlPointStencilTable()).weights);
    }
    EXPECT_EQ(tables.size(), 3u);
    const osd::EdgeGap none = osd::measureEdgeContinuity(*gregory.table, gregory.mesh.positions, far::PatchKind::Biseptic);
    EXPECT_EQ(none.edges, 0);
    EXPECT_FALSE(isG2(none, gregoryEdges.edges));
    EXPECT_FALSE(isG2(gregoryEdges, gregoryEdges.edges));
}

// === Away from extraordinary vertices the surface is OpenSubdiv's

TEST(PatchTable, RegularPatchesEqualOpenSubdiv) {
    for (const char* name : {"catmark_cube", "catmark_car", "catmark_pole8", "catmark_nonquads"}) {
        const Built g2 = test::build(shape(name), std::string(name) == "catmark_car" ? test::atLevel(2) : far::PatchTableOptions{});
        // OpenSubdiv on its own: same isolation, its stencils, its evaluation.
        const test::FarReference reference(g2.mesh, g2.mesh.positions, g2.table->GetIsolationLevel(),
                                           g2.table->GetSecondaryLevel());
        const std::vector<Eigen::Vector3d> points = osd::controlPoints(*g2.table, g2.mesh.positions);
        const far::PatchMap map(*g2.table);
        std::mt19937 generator(3);
        std::uniform_real_distribution<double> uniform(0.0, 1.0);
        const double diagonal = test::diagonalOf(g2.mesh.positions);
        double worst = 0.0;
        int compared = 0;
        for (int sample = 0; sample < 4000; ++sample) {
            const int face = std::uniform_int_distribution<int>(0, g2.table->GetNumPtexFaces() - 1)(generator);
            const double u = uniform(generator), v = uniform(generator);
            const far::PatchMap::Handle* found = map.FindPatch(face, u, v);
            const int patch = found ? found->patchIndex : -1;
            if (patch < 0 || g2.table->GetPatch(patch).kind != far::PatchKind::Regular) continue;
            test::FarReference::Sample expected;
            ASSERT_TRUE(reference.evaluateRegular(face, u, v, expected));
            const osd::LimitSample got = osd::evaluate(*g2.table, points, patch, u, v);
            worst = std::max({worst, (got.position - expected.position).norm() / diagonal,
                              (got.du - expected.du).norm() / std::max(1.0, expected.du.norm())});
            ++compared;
        }
        std::printf("[ %s ] %d regular samples, worst difference from OpenSubdiv %.2e\n", name, compared, worst);
        EXPECT_GT(compared, 100);
        EXPECT_LE(worst, 1e-12) << name;
    }
}

// === Watertight

TEST(PatchTable, ClosedMeshesAreWatertight) {
    // The cubes and the Chaikin shape with their semi-sharp creases isolated
    // to level 5 (T-junctions between levels 2 and 5); the car and the
    // bishop at one level (2, 3), which at their creases' depth take
    // ten times the patches.
    for (const char* name : {"catmark_cube", "catmark_car", "catmark_pole8", "catmark_bishop", "catmark_nonquads",
                             "catmark_toroidal_tet", "catmark_cubes_semisharp", "catmark_chaikin1"}) {
        far::PatchTableOptions options;
        if (std::string(name) == "catmark_car") options.isolationLevel = 2;
        if (std::string(name) == "catmark_bishop") options.isolationLevel = 3;
        const Built g2 = test::build(shape(name), options);
        const std::vector<Eigen::Vector3d> points = osd::controlPoints(*g2.table, g2.mesh.positions);
        Eigen::AlignedBox3d box;
        for (const auto& p : g2.mesh.positions) box.extend(p);
        const double cell = 1e-9 * box.diagonal().norm();
        // Every patch's boundary at dyadic parameters k/64: a T-junction
        // between isolation levels up to 5 apart still lands on these.
        std::map<std::array<long long, 3>, std::vector<int>> grid;
        auto key = [&](const Eigen::Vector3d& p) {
            return std::array<long long, 3>{std::llround(p.x() / cell), std::llround(p.y() / cell),
                                            std::llround(p.z() / cell)};
        };
        auto boundaryPoint = [&](int patch, int edge, double t) {
            const far::PatchTable::Patch& p = g2.table->GetPatch(patch);
            double u0 = 0, v0 = 0;
            p.param.Unnormalize(u0, v0);
            const double size = p.param.GetParamFraction();
            const double s[4] = {t, 1.0, 1.0 - t, 0.0}, r[4] = {0.0, t, 1.0, 1.0 - t};
            return osd::evaluate(*g2.table, points, patch, u0 + size * s[edge], v0 + size * r[edge]).position;
        };
        for (int patch = 0; patch < g2.table->GetNumPatchesTotal(); ++patch)
            for (int edge = 0; edge < 4; ++edge)
                for (int k = 0; k <= 64; ++k) {
                    auto& owners = grid[key(boundaryPoint(patch, edge, k / 64.0))];
                    if (owners.empty() || owners.back() != patch) owners.push_back(patch);
                }
        int unmatched = 0;
        int boundaryEdges = 0;
        for (int patch = 0; patch < g2.table->GetNumPatchesTotal(); ++patch)
            for (int edge = 0; edge < 4; ++edge) {
                // Edges on the mesh boundary (PatchParam's boundary bits, edge
                // 0 at v = 0, then counterclockwise) have no neighbour.
                if ((g2.table->GetPatch(patch).param.GetBoundary() >> edge) & 1) {
                    ++boundaryEdges;
                    continue;
                }
                for (double t : {0.25, 0.5, 0.75}) {
                    const Eigen::Vector3d p = boundaryPoint(patch, edge, t);
                    bool found = false;
                    const auto base = key(p);
                    for (long long dx = -1; dx <= 1 && !found; ++dx)
                        for (long long dy = -1; dy <= 1 && !found; ++dy)
                            for (long long dz = -1; dz <= 1 && !found; ++dz) {
                                auto it = grid.find({base[0] + dx, base[1] + dy, base[2] + dz});
                                if (it == grid.end()) continue;
                                for (int owner : it->second) found = found || owner != patch;
                            }
                    unmatched += !found;
                }
            }
        EXPECT_EQ(unmatched, 0) << name;
        if (std::string(name) == "catmark_cube") {
            EXPECT_EQ(boundaryEdges, 0);
        }
    }
}

// === Coverage, stencils, options

TEST(PatchTable, ReportsCoverageAndFallbackReasons) {
    const Built cube = test::build(shape("catmark_cube"));
    EXPECT_EQ(cube.table->GetIsolationLevel(), 2);
    EXPECT_EQ(count(*cube.table, far::PatchKind::Biseptic), 24);
    EXPECT_EQ(count(*cube.table, far::PatchKind::Gregory), 0);
    for (const auto& c : cube.table->GetCoverage()) EXPECT_TRUE(c.covered) << c.reason;

    const Built nonquads = test::build(shape("catmark_nonquads"));
    EXPECT_EQ(nonquads.table->GetIsolationLevel(), 3);  // face centres sit two diagonals away at level 2

    // One isolation level for every feature (2): the car's creases (sharpness
    // 6) are still sharp there, and their vertices fall back with the reason.
    far::PatchTableOptions shallow;
    shallow.isolationLevel = 2;
    const Built car = test::build(shape("catmark_car"), shallow);
    EXPECT_EQ(car.table->GetSecondaryLevel(), 2);
    int covered = 0, creases = 0;
    for (const auto& c : car.table->GetCoverage()) {
        covered += c.covered;
        creases += c.reason.rfind("semi-sharp crease or corner at the vertex", 0) == 0;
        EXPECT_EQ(c.covered, c.reason.empty());
    }
    EXPECT_GT(covered, 0);
    EXPECT_EQ(creases, 72);
    EXPECT_GT(count(*car.table, far::PatchKind::Gregory), 0);
}

// Issue 12, part 1: semi-sharp creases decay by one per level, so past level
// ceil(s) the vertex and its 2-ring are smooth and an interior cap applies.
// Automatic isolation takes the creases' vertices that deep and the smooth
// extraordinary vertices only to the secondary level.
TEST(PatchTable, SemiSharpCreasesAreIsolatedUntilTheyDecay) {
    struct Case {
        const char* name;
        int isolation, secondary;
    };
    for (const Case& c : {Case{"catmark_car", 6, 2}, Case{"catmark_bishop", 6, 3}, Case{"catmark_rook", 8, 3}}) {
        const Built built = test::build(shape(c.name));
        EXPECT_EQ(built.table->GetIsolationLevel(), c.isolation) << c.name;
        EXPECT_EQ(built.table->GetSecondaryLevel(), c.secondary) << c.name;
        int deep = 0;
        for (const auto& coverage : built.table->GetCoverage()) {
            EXPECT_TRUE(coverage.covered) << c.name << ": " << coverage.reason;
            deep += coverage.level == c.isolation;
        }
        EXPECT_GT(deep, 0) << c.name;  // the crease vertices, at the depth where their creases decayed
        EXPECT_EQ(count(*built.table, far::PatchKind::Gregory), 0) << c.name;
    }
    // The negative control: one level short of the decay leaves the crease
    // vertices to Gregory end caps.
    far::PatchTableOptions shortOfDecay;
    shortOfDecay.isolationLevel = 5;
    shortOfDecay.secondaryLevel = 2;
    const Built car = test::build(shape("catmark_car"), shortOfDecay);
    EXPECT_GT(count(*car.table, far::PatchKind::Gregory), 0);
}

// Neighbouring caps share the points of their common edge (and all share the
// centre), so a valence-n cap has 56n + 1 distinct points instead of 64n.
TEST(PatchTable, CapsShareTheirCommonBoundaryPoints) {
    for (const char* name : {"catmark_cube", "catmark_pole8", "catmark_lefthanded"}) {
        const Built built = test::build(shape(name));
        const far::PatchTable& table = *built.table;
        std::set<int> points;
        int expected = 0;
        for (const auto& c : table.GetCoverage())
            if (c.covered) expected += 56 * c.valence + 1;
        for (int p = 0; p < table.GetNumPatchesTotal(); ++p) {
            const far::PatchTable::Patch& patch = table.GetPatch(p);
            if (patch.kind != far::PatchKind::Biseptic) continue;
            points.insert(table.GetPatchControlPoints() + patch.firstControlPoint,
                          table.GetPatchControlPoints() + patch.firstControlPoint + 64);
        }
        EXPECT_GT(expected, 0) << name;
        EXPECT_EQ(static_cast<int>(points.size()), expected) << name;
    }
}

// Without its topology the table is the same (stencils, patches, surface) and
// outlives the caller's refiner; the topology queries say what is missing.
TEST(PatchTable, TablesOnlyWithoutTopologyAreTheSame) {
    const far::Mesh mesh = shape("catmark_car");
    far::PatchTableOptions lean;
    lean.keepTopology = false;
    std::unique_ptr<far::PatchTable> table;
    {
        const auto refiner = far::createTopologyRefiner(mesh);
        table.reset(far::PatchTableFactory::Create(*refiner, lean));
    }  // the caller's refiner is gone; the table must not refer to it
    const Built full = buildWithTopology(mesh);
    const far::StencilTable& a = table->GetControlPointStencilTable();
    const far::StencilTable& b = full.table->GetControlPointStencilTable();
    EXPECT_EQ(a.indices, b.indices);
    EXPECT_EQ(a.weights, b.weights);
    ASSERT_EQ(table->GetNumPatchesTotal(), full.table->GetNumPatchesTotal());
    const std::vector<Eigen::Vector3d> pointsA = osd::controlPoints(*table, mesh.positions);
    const std::vector<Eigen::Vector3d> pointsB = osd::controlPoints(*full.table, mesh.positions);
    for (int p = 0; p < table->GetNumPatchesTotal(); p += 7) {
        EXPECT_EQ(table->GetPatch(p).kind, full.table->GetPatch(p).kind);
        const Far::PatchParam param = table->GetPatch(p).param;
        double u = 0.3, v = 0.6;
        param.Unnormalize(u, v);
        const osd::LimitSample sa = osd::evaluate(*table, pointsA, p, u, v);
        const osd::LimitSample sb = osd::evaluate(*full.table, pointsB, p, u, v);
        EXPECT_EQ(sa.position, sb.position);
        EXPECT_EQ(sa.duu, sb.duu);
    }
    EXPECT_THROW(table->GetRefiner(), std::logic_error);
    EXPECT_THROW(table->GetFaceDomain(1, 0), std::logic_error);
    EXPECT_THROW(table->FindPatchOnFace(1, 0), std::logic_error);
}

TEST(PatchTable, StencilTableFeedsOsdCpuEvaluator) {
    const Built car = test::build(shape("catmark_pole8"));
    const far::StencilTable& stencils = car.table->GetControlPointStencilTable();
    std::vector<float> base;
    for (const auto& p : car.mesh.positions)
        for (int c = 0; c < 3; ++c) base.push_back(static_cast<float>(p[c]));
    std::vector<float> osdOut(3 * stencils.GetNumControlPoints()), ours(3 * stencils.GetNumControlPoints());
    const OpenSubdiv::Osd::BufferDescriptor desc(0, 3, 3);
    // OpenSubdiv's evaluator applies one stage over the base cage: the
    // table composed into that form.
    const far::StencilTable single = far::baseCageStencils(stencils);
    ASSERT_EQ(single.GetNumStencils(), stencils.GetNumControlPoints());
    ASSERT_TRUE(OpenSubdiv::Osd::CpuEvaluator::EvalStencils(base.data(), desc, osdOut.data(), desc, single.sizes.data(),
                                                            single.offsets.data(), single.indices.data(),
                                                            single.weightsFloat.data(), 0, single.GetNumStencils()));
    ASSERT_TRUE(osd::CpuEvaluator::EvalStencils<float>(base.data(), desc, ours.data(), desc, stencils));
    const std::vector<Eigen::Vector3d> exact = osd::controlPoints(*car.table, car.mesh.positions);
    double worst = 0.0;
    for (int s = 0; s < stencils.GetNumControlPoints(); ++s) {
        for (int c = 0; c < 3; ++c) {
            EXPECT_NEAR(osdOut[3 * s + c], ours[3 * s + c], 1e-6);  // float, summed in other orders
            worst = std::max(worst, std::abs(osdOut[3 * s + c] - exact[s][c]));
        }
    }
    EXPECT_LE(worst, 1e-5);
    // Every stencil sums to 1 (affine invariance) but those of the Gregory
    // points of the end caps the biseptic caps replaced: empty, and unused.
    std::vector<char> used(stencils.GetNumControlPoints(), 0);
    for (int p = 0; p < car.table->GetNumPatchesTotal(); ++p) {
        const far::PatchTable::Patch& patch = car.table->GetPatch(p);
        for (int k = 0; k < patch.numControlPoints; ++k)
            used[car.table->GetPatchControlPoints()[patch.firstControlPoint + k]] = 1;
    }
    int empty = 0;
    for (int s = stencils.numCopies; s < stencils.GetNumStencils(); ++s) {
        double sum = 0.0;
        for (int e = stencils.offsets[s]; e < stencils.offsets[s] + stencils.sizes[s]; ++e) sum += stencils.weights[e];
        if (stencils.sizes[s] == 0) {
            ++empty;
            EXPECT_FALSE(used[s]) << s;
        } else {
            EXPECT_NEAR(sum, 1.0, 1e-12) << s;
        }
    }
    EXPECT_EQ(empty, 20 * count(*car.table, far::PatchKind::Biseptic));  // pole8: every end cap replaced
}

// The two stages (the refined vertices from the base cage, then the caps'
// and Gregory points from those, interior caps spectrally) give the control
// points of the single composed stage, and the local points really are read
// from the first stage, each cap point from its own patch.
TEST(PatchTable, TwoStagesEqualTheBaseCageStencils) {
    for (const char* name :
         {"catmark_cube", "catmark_lefthanded", "catmark_toroidal_tet", "catmark_pyramid", "catmark_car",
          "catmark_bishop", "catmark_rook", "catmark_pawn", "catmark_xord_interior", "catmark_pole8", "catmark_pole64",
          "catmark_nonquads", "catmark_cubes_semisharp", "catmark_chaikin1", "catmark_helmet"}) {
        const Built built = test::build(shape(name));
        const far::StencilTable& stencils = built.table->GetControlPointStencilTable();
        ASSERT_GT(stencils.numLocalPoints + stencils.caps.GetNumPoints(), 0) << name;
        const far::StencilTable single = far::baseCageStencils(stencils);
        EXPECT_EQ(single.numLocalPoints, 0);
        std::vector<Eigen::Vector3d> twoStage(stencils.GetNumControlPoints()), oneStage(single.GetNumStencils());
        const OpenSubdiv::Osd::BufferDescriptor desc(0, 3, 3);
        ASSERT_TRUE(osd::CpuEvaluator::EvalStencils<double>(built.mesh.positions.front().data(), desc,
                                                            twoStage.front().data(), desc, stencils));
        ASSERT_TRUE(osd::CpuEvaluator::EvalStencils<double>(built.mesh.positions.front().data(), desc,
                                                            oneStage.front().data(), desc, single));
        Eigen::AlignedBox3d box;
        for (const Eigen::Vector3d& position : built.mesh.positions) box.extend(position);
        const double diagonal = box.diagonal().norm();
        double worst = 0.0;
        for (std::size_t s = 0; s < twoStage.size(); ++s) worst = std::max(worst, (twoStage[s] - oneStage[s]).norm());
        EXPECT_LE(worst, 1e-12 * diagonal) << name;
        // Negative control: the local rows applied to the base cage (one
        // stage, as OpenSubdiv's evaluator would take this table) are wrong.
        far::StencilTable misread = stencils;
        misread.numLocalPoints = 0;
        for (int& index : misread.indices) index %= misread.numBaseVertices;
        for (int& index : misread.caps.ringPoints) index %= misread.numBaseVertices;
        std::vector<Eigen::Vector3d> wrong(stencils.GetNumControlPoints());
        osd::CpuEvaluator::EvalStencils<double>(built.mesh.positions.front().data(), desc, wrong.front().data(), desc,
                                                misread);
        double misreadGap = 0.0;
        for (std::size_t s = 0; s < wrong.size(); ++s) misreadGap = std::max(misreadGap, (wrong[s] - oneStage[s]).norm());
        EXPECT_GT(misreadGap, 1e-3 * diagonal) << name;
        if (stencils.caps.GetNumCaps() == 0) continue;
        // Negative control: each spectral cap point taken from the next patch.
        far::StencilTable turned = stencils;
        for (int cap = 0; cap < turned.caps.GetNumCaps(); ++cap) {
            const int n = turned.caps.tables[turned.caps.tableOf[cap]]->valence();
            for (int i = turned.caps.pointOffsets[cap]; i < turned.caps.pointOffsets[cap + 1]; ++i)
                turned.caps.sources[i] = (turned.caps.sources[i] + 64) % (64 * n);
        }
        osd::CpuEvaluator::EvalStencils<double>(built.mesh.positions.front().data(), desc, wrong.front().data(), desc,
                                                turned);
        double turnedGap = 0.0;
        for (std::size_t s = 0; s < wrong.size(); ++s) turnedGap = std::max(turnedGap, (wrong[s] - oneStage[s]).norm());
        EXPECT_GT(turnedGap, 1e-3 * diagonal) << name;
    }
}

TEST(PatchTable, EvalPatchesFloatMatchesDouble) {
    const Built built = test::build(shape("catmark_cube"));
    const std::vector<Eigen::Vector3d> points = osd::controlPoints(*built.table, built.mesh.positions);
    std::vector<double> src;
    for (const auto& p : points)
        for (int c = 0; c < 3; ++c) src.push_back(p[c]);
    std::vector<float> srcFloat(src.begin(), src.end());
    const far::PatchMap map(*built.table);
    std::vector<OpenSubdiv::Osd::PatchCoord> coords;
    for (int face = 0; face < built.table->GetNumPtexFaces(); ++face)
        for (double u : {0.1, 0.5, 0.93}) {
            OpenSubdiv::Osd::PatchCoord coord;
            coord.handle.patchIndex = map.FindPatch(face, u, 0.37)->patchIndex;
            coord.handle.arrayIndex = coord.handle.vertIndex = 0;
            coord.s = static_cast<float>(u);
            coord.t = 0.37f;
            coords.push_back(coord);
        }
    const int n = static_cast<int>(coords.size());
    std::vector<double> p(3 * n), du(3 * n), duu(3 * n);
    std::vector<float> pf(3 * n), duf(3 * n), duuf(3 * n);
    const OpenSubdiv::Osd::BufferDescriptor desc(0, 3, 3), none;
    ASSERT_TRUE(osd::CpuEvaluator::EvalPatches<double>(src.data(), desc, p.data(), desc, du.data(), desc, nullptr, none,
                                                       duu.data(), desc, nullptr, none, nullptr, none, n, coords.data(),
                                                       *built.table));
    ASSERT_TRUE(osd::CpuEvaluator::EvalPatches<float>(srcFloat.data(), desc, pf.data(), desc, duf.data(), desc, nullptr,
                                                      none, duuf.data(), desc, nullptr, none, nullptr, none, n,
                                                      coords.data(), *built.table));
    for (int i = 0; i < 3 * n; ++i) {
        EXPECT_NEAR(p[i], pf[i], 1e-5);
        EXPECT_NEAR(du[i], duf[i], 1e-4 * std::max(1.0, std::abs(du[i])));
        EXPECT_NEAR(duu[i], duuf[i], 1e-3 * std::max(1.0, std::abs(duu[i])));
    }
    for (int i = 0; i < n; ++i) {
        const osd::LimitSample s = osd::evaluate(*built.table, points, coords[i].handle.patchIndex, coords[i].s, coords[i].t);
        for (int c = 0; c < 3; ++c) {
            EXPECT_NEAR(s.position[c], p[3 * i + c], 1e-14);
        }
    }
}

TEST(PatchTable, RejectsTheProxyVariant) {
    far::PatchTableOptions options;
    options.variant = stencil::Variant::Proxy;
    EXPECT_THROW(test::build(shape("catmark_cube"), options), std::invalid_argument);
}

}  // namespace

namespace {
// Stage 1 is Far's: the refined vertices' rows equal Far::StencilTableFactory's
// stencils (intermediate levels) on the table's own refiner, entry by entry.
TEST(PatchTable, StageOneRowsAreFarsStencils) {
    for (const char* name : {"catmark_cube", "catmark_car", "catmark_pole64", "catmark_cubes_semisharp", "catmark_helmet"}) {
        const Built built = test::build(shape(name), test::keepTopology());
        const far::StencilTable& stencils = built.table->GetControlPointStencilTable();
        Far::StencilTableFactoryReal<double>::Options stencilOptions;
        stencilOptions.generateIntermediateLevels = true;
        stencilOptions.generateControlVerts = false;
        stencilOptions.generateOffsets = true;
        const std::unique_ptr<const Far::StencilTableReal<double>> farStencils(
            Far::StencilTableFactoryReal<double>::Create(built.table->GetRefiner(), stencilOptions));
        ASSERT_EQ(stencils.numCopies + farStencils->GetNumStencils(), stencils.FirstLocalPoint()) << name;
        double worst = 0.0, shifted = 0.0;
        int mismatchedSupports = 0;
        for (int s = 0; s < farStencils->GetNumStencils(); ++s) {
            const int row = stencils.numCopies + s;
            auto value = [&](int r, const Eigen::Vector3d* positions) {
                Eigen::Vector3d sum = Eigen::Vector3d::Zero();
                for (int e = stencils.offsets[r]; e < stencils.offsets[r] + stencils.sizes[r]; ++e)
                    sum += stencils.weights[e] * positions[stencils.indices[e]];
                return sum;
            };
            const Far::StencilReal<double> farStencil = farStencils->GetStencil(s);
            if (farStencil.GetSize() != stencils.sizes[row]) ++mismatchedSupports;
            Eigen::Vector3d farValue = Eigen::Vector3d::Zero();
            for (int e = 0; e < farStencil.GetSize(); ++e)
                farValue += farStencil.GetWeights()[e] * built.mesh.positions[farStencil.GetVertexIndices()[e]];
            worst = std::max(worst, (value(row, built.mesh.positions.data()) - farValue).norm());
            if (s + 1 < farStencils->GetNumStencils())
                shifted = std::max(shifted, (value(row + 1, built.mesh.positions.data()) - farValue).norm());
        }
        Eigen::AlignedBox3d box;
        for (const Eigen::Vector3d& position : built.mesh.positions) box.extend(position);
        const double diagonal = box.diagonal().norm();
        EXPECT_EQ(mismatchedSupports, 0) << name;
        EXPECT_LE(worst, 1e-14 * diagonal) << name;
        EXPECT_GT(shifted, 1e-3 * diagonal) << name;  // control: the next vertex's row is another point
    }
}
}  // namespace
