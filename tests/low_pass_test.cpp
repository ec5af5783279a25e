// The low-pass option (issue 15, Loop 2004 Section 11) on whole tables:
// keeping every mode is the unfiltered surface, L = 2 stays G2 and moves the
// surface, the caps' storage does not grow with the valence, and an
// isolation level below the paper's three steps is refused. Each next to its
// control.
#include "built.h"
#include "run_tool.h"

#include "osdg2/osd/cpu_evaluator.h"
#include "osdg2/osd/edge_continuity.h"
#include "osdg2/osd/low_pass.h"

#include <gtest/gtest.h>

#include <cstdio>
#include <memory>

using namespace osdg2;

namespace {

far::PatchTableOptions lowPass(int modes, far::PatchTableOptions options = {}) {
    options.lowPassModes = modes;
    return options;
}

// The unfiltered table at the filtered one's levels.
std::unique_ptr<far::PatchTable> unfilteredLike(const test::Built& filtered) {
    far::PatchTableOptions options;
    options.isolationLevel = filtered.table->GetIsolationLevel();
    options.secondaryLevel = filtered.table->GetSecondaryLevel();
    return std::unique_ptr<far::PatchTable>(
        far::PatchTableFactory::Create(*far::createTopologyRefiner(filtered.mesh), options));
}

// A jittered pole: its 2-rings carry every mode (the shape's own are nearly
// rotationally symmetric, modes 0 and 1 only).
far::Mesh jitteredPole() { return test::jittered(test::shape("catmark_pole64"), 5, 0.02); }

TEST(LowPass, KeepingEveryModeIsTheUnfilteredSurface) {
    // L = n/2 at the valence-64 pole keeps every mode there (and at the valence-3 centres).
    const test::Built all = test::build(jitteredPole(), lowPass(32));
    const auto unfiltered = unfilteredLike(all);
    EXPECT_GT(test::countPatches(*all.table, far::PatchKind::BisepticModes), 0);
    const osd::LowPassDisplacement same = osd::measureLowPassDisplacement(*all.table, *unfiltered, all.mesh.positions, 5);
    EXPECT_GT(same.patches, 0);
    EXPECT_LE(same.largest, 1e-12);
    // Negative control: one mode fewer at the pole moves the surface.
    const test::Built fewer = test::build(jitteredPole(), lowPass(31));
    const osd::LowPassDisplacement moved =
        osd::measureLowPassDisplacement(*fewer.table, *unfilteredLike(fewer), fewer.mesh.positions, 5);
    EXPECT_GT(moved.largest, 1e-9);
    std::printf("jittered pole64: L = 32 moves the surface by %.2e, L = 31 by %.2e of the diagonal\n", same.largest,
                moved.largest);
}

TEST(LowPass, TwoModesStayG2AndMoveThePole) {
    const test::Built built = test::build(jitteredPole(), test::keepTopology(lowPass(2)));
    const osd::EdgeGap g2 = osd::measureEdgeContinuity(*built.table, built.mesh.positions, far::PatchKind::BisepticModes);
    EXPECT_GT(g2.edges, 64);
    EXPECT_LE(g2.curvature, 1e-9);
    EXPECT_LE(g2.position, 1e-12);
    // Control: the displacement is not zero, so the G2 test above saw a moved surface.
    const osd::LowPassDisplacement moved =
        osd::measureLowPassDisplacement(*built.table, *unfilteredLike(built), built.mesh.positions, 5);
    EXPECT_GT(moved.largest, 1e-6);
    // Measured, not asserted small: the filtered level-L patches meet the
    // coarser unfiltered ones with a gap of the order of the displacement.
    std::printf("jittered pole64, L = 2: G2 gap %.2e over %d edges, displacement %.2e, gap to the coarser patches %.2e\n",
                g2.curvature, g2.edges, moved.largest, moved.boundary);
}

TEST(LowPass, UnfilteredCapsWouldNotMeetTheFilteredPatches) {
    // Negative control for the G2 test on mode patches: the same table's caps
    // evaluated from the unfiltered table's points do not meet the filtered
    // regular patches (the filter must reach both).
    const test::Built built = test::build(jitteredPole(), test::keepTopology(lowPass(2)));
    const auto unfiltered = unfilteredLike(built);
    const std::vector<Eigen::Vector3d> points = osd::controlPoints(*built.table, built.mesh.positions);
    const std::vector<Eigen::Vector3d> reference = osd::controlPoints(*unfiltered, built.mesh.positions);
    double worst = 0.0;
    for (const osd::SharedEdge& edge : osd::sharedEdges(*built.table, far::PatchKind::BisepticModes)) {
        const far::PatchKind kindB = built.table->GetPatch(edge.patchB).kind;
        const far::PatchKind kindA = built.table->GetPatch(edge.patchA).kind;
        if (kindA == kindB) continue;  // a cap against a regular patch
        const int cap = kindA == far::PatchKind::BisepticModes ? edge.patchA : edge.patchB;
        const int regular = cap == edge.patchA ? edge.patchB : edge.patchA;
        const auto& capSide = cap == edge.patchA ? edge.a : edge.b;
        const auto& regularSide = cap == edge.patchA ? edge.b : edge.a;
        for (std::size_t s = 0; s < capSide.size(); ++s) {
            const Eigen::Vector3d unfilteredCap =
                osd::evaluate(*unfiltered, reference, cap, capSide[s].x(), capSide[s].y()).position;
            const Eigen::Vector3d filteredRegular =
                osd::evaluate(*built.table, points, regular, regularSide[s].x(), regularSide[s].y()).position;
            worst = std::max(worst, (unfilteredCap - filteredRegular).norm() / test::diagonalOf(built.mesh.positions));
        }
    }
    EXPECT_GT(worst, 1e-7);
}

TEST(LowPass, CapStorageDoesNotGrowWithTheValence) {
    const test::Built pole64 = test::build(test::shape("catmark_pole64"), lowPass(2));
    const test::Built pole360 = test::build(test::shape("catmark_pole360"), lowPass(2));
    const far::CapStorage small = far::measureCapStorage(*pole64.table), large = far::measureCapStorage(*pole360.table);
    ASSERT_EQ(small.byValence.count(64), 1u);
    ASSERT_EQ(large.byValence.count(360), 1u);
    const far::CapStorage::Part& cap64 = small.byValence.at(64);
    const far::CapStorage::Part& cap360 = large.byValence.at(360);
    EXPECT_EQ(cap360.capPoints, 64u * 5);
    EXPECT_LE(cap360.bytes(), 2 * cap64.bytes());
    // Control: unfiltered, the valence-360 cap is far more than twice the valence-64 one.
    const far::CapStorage full64 = far::measureCapStorage(*unfilteredLike(pole64));
    const far::CapStorage full360 = far::measureCapStorage(*unfilteredLike(pole360));
    EXPECT_GT(full360.byValence.at(360).bytes(), 2 * full64.byValence.at(64).bytes());
    std::printf("cap storage, L = 2: valence 64 %zu bytes, valence 360 %zu bytes (unfiltered %zu and %zu)\n",
                cap64.bytes(), cap360.bytes(), full64.byValence.at(64).bytes(), full360.byValence.at(360).bytes());
}

TEST(LowPass, IsolationBelowThreeLevelsIsRefused) {
    const far::Mesh cube = test::shape("catmark_cube");
    EXPECT_THROW(test::build(cube, test::atLevel(2, lowPass(2))), std::invalid_argument);
    // Control: three levels on the cube (valence-3 vertices one edge apart) are enough.
    EXPECT_NO_THROW(test::build(cube, test::atLevel(3, lowPass(2))));
    // The pole's valence-3 triangle centres lie one diagonal from it after the
    // first step: their 2-rings touch at level 3, so that level is refused too.
    EXPECT_THROW(test::build(test::shape("catmark_pole64"), test::atLevel(3, lowPass(2))), std::invalid_argument);
    test::expectOneLineError(test::runTool("info " + test::meshPath("catmark_cube") + " --low-pass 2 --level 2"), 2,
                             "--low-pass");
    EXPECT_EQ(test::runTool("info " + test::meshPath("catmark_cube") + " --low-pass 2 --level 3").exitCode, 0);
    test::expectOneLineError(test::runTool("export " + test::meshPath("catmark_cube") + " --low-pass 2 --bezier x.json"),
                             2, "--low-pass");
}

}  // namespace
