// G2 caps at boundary and infinitely-sharp-crease vertices in the patch table
// (issue 12, part 2): on OpenSubdiv's shapes and on jittered fans of our own
// (k = 3..8 faces on a boundary, (k1, k2) faces on the two sides of a
// crease), G2 across every cap edge and outer edge, the boundary and crease
// edges on the Catmull-Clark limit curve, the two sides of a crease bitwise
// equal; OpenSubdiv's Gregory end caps on the same tables as the negative
// control.
#include "built.h"

#include "osdg2/osd/edge_continuity.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <map>
#include <random>
#include <set>

namespace {

using namespace osdg2;
using test::Built;

Built withTopology(far::Mesh mesh, far::PatchTableOptions options = {}) {
    options.keepTopology = true;
    return test::build(std::move(mesh), options);
}

int countKind(const far::PatchTable& table, far::PatchKind kind) {
    int total = 0;
    for (int p = 0; p < table.GetNumPatchesTotal(); ++p) total += table.GetPatch(p).kind == kind;
    return total;
}

// A disk of quads around one vertex: `sides` = {k} is a half disk (a boundary
// vertex with k faces), {k1, k2} a full disk whose two halves meet along an
// infinitely sharp crease through the centre. Each face of the centre is a
// 3 x 3 grid of quads, on a curved surface, every vertex but the centre
// moved by up to `jitter` of the grid spacing.
far::Mesh fan(const std::vector<int>& sides, unsigned seed, double jitter = 0.15) {
    far::Mesh mesh;
    mesh.name = "fan";
    std::map<std::array<long long, 2>, int> index;  // (sector ray, grid) keys -> vertex
    std::mt19937 generator(seed);
    std::uniform_real_distribution<double> uniform(-jitter, jitter);
    std::vector<double> angles;  // the rays between sectors, counter-clockwise
    for (std::size_t half = 0; half < sides.size(); ++half)
        for (int j = 0; j < sides[half]; ++j) angles.push_back(M_PI * (half + static_cast<double>(j) / sides[half]));
    const int sectors = static_cast<int>(angles.size());
    const bool closed = sides.size() == 2;
    if (!closed) angles.push_back(M_PI);
    auto direction = [&](int ray) {
        const double a = angles[ray % angles.size()];
        return Eigen::Vector2d(std::cos(a), std::sin(a));
    };
    // Grid point (i, l) of sector j: i along ray j + 1, l along ray j.
    auto vertex = [&](int j, int i, int l) {
        const int rayU = closed ? (j + 1) % sectors : j + 1, rayV = j;
        std::array<long long, 2> key = {1000 + j, 10 * i + l};
        if (i == 0 && l == 0) {
            key = {-1, 0};
        } else if (l == 0) {
            key = {rayU, i};
        } else if (i == 0) {
            key = {rayV, l};
        }
        const auto found = index.find(key);
        if (found != index.end()) return found->second;
        const Eigen::Vector2d planar = i * direction(rayU) + l * direction(rayV);
        Eigen::Vector3d p(planar.x(), planar.y(), 0.08 * planar.squaredNorm() + 0.05 * planar.x() * planar.y());
        if (i + l > 0) p += Eigen::Vector3d(uniform(generator), uniform(generator), uniform(generator)) * 0.5;
        mesh.positions.push_back(p);
        index[key] = static_cast<int>(mesh.positions.size()) - 1;
        return index[key];
    };
    for (int j = 0; j < sectors; ++j)
        for (int i = 0; i < 3; ++i)
            for (int l = 0; l < 3; ++l) {
                mesh.faceVertexCounts.push_back(4);
                for (const auto& [a, b] : {std::pair{i, l}, std::pair{i + 1, l}, std::pair{i + 1, l + 1}, std::pair{i, l + 1}})
                    mesh.faceVertexIndices.push_back(vertex(j, a, b));
            }
    if (closed)  // the crease: the two rays at 0 and pi
        for (int ray : {0, sides[0]})
            for (int t = 0; t < 3; ++t) {
                const int j = ray, i0 = t, i1 = t + 1;  // along ray `ray` = sector ray's l axis
                mesh.creases.push_back({vertex(j, 0, i0), vertex(j, 0, i1), 10.0f});
            }
    return mesh;
}

struct CapReport {
    osd::EdgeGap g2, gregory;
    osd::BoundaryCurveGap curves;
    int biseptic = 0;
};

CapReport measure(const far::Mesh& mesh) {
    CapReport report;
    const Built caps = withTopology(mesh);
    report.biseptic = countKind(*caps.table, far::PatchKind::Biseptic);
    report.g2 = osd::measureEdgeContinuity(*caps.table, caps.mesh.positions, far::PatchKind::Biseptic);
    report.curves = osd::measureBoundaryCurves(*caps.table, caps.mesh.positions);
    far::PatchTableOptions gregoryOptions;
    gregoryOptions.g2EndCaps = false;
    gregoryOptions.isolationLevel = caps.table->GetIsolationLevel();
    gregoryOptions.secondaryLevel = caps.table->GetSecondaryLevel();
    const Built gregory = withTopology(mesh, gregoryOptions);
    report.gregory = osd::measureEdgeContinuity(*gregory.table, gregory.mesh.positions, far::PatchKind::Gregory);
    for (const far::VertexCoverage& coverage : caps.table->GetCoverage())
        EXPECT_TRUE(coverage.covered) << coverage.reason;
    return report;
}

void expectG2(const CapReport& report, const std::string& what) {
    SCOPED_TRACE(what);
    std::printf("[ %-16s ] %d biseptic patches, %d edges: curvature gap %.2e, normal %.2e | crease edges %d, "
                "gap %.1e | limit curve: %d edges, %.1e | Gregory: curvature gap %.3f\n",
                what.c_str(), report.biseptic, report.g2.edges, report.g2.curvature, report.g2.normalAngle,
                report.g2.creaseEdges, report.g2.creasePosition, report.curves.edges, report.curves.distance,
                report.gregory.curvature);
    EXPECT_GT(report.biseptic, 0);
    EXPECT_GT(report.g2.edges, 0);
    EXPECT_LE(report.g2.curvature, 1e-9);
    EXPECT_LE(report.g2.normalAngle, 1e-9);
    EXPECT_LE(report.g2.position, 1e-12);
    EXPECT_GT(report.curves.edges, 0);
    EXPECT_LE(report.curves.distance, 1e-12);
    // The negative control: the same test on OpenSubdiv's Gregory end caps
    // (fewer edges where a crease's regular side keeps its patches there).
    EXPECT_GT(report.gregory.edges, 0);
    EXPECT_GT(report.gregory.curvature, 1e-3);
}

TEST(BoundaryCaps, JitteredBoundaryFansAreG2OnTheLimitCurve) {
    for (int k = 3; k <= 8; ++k)
        for (unsigned seed : {1u, 2u}) expectG2(measure(fan({k}, seed)), "k " + std::to_string(k) + " seed " + std::to_string(seed));
}

TEST(BoundaryCaps, JitteredCreasesAreG2PerSideAndBitwiseAcross) {
    for (const auto& [k1, k2] : {std::pair{2, 3}, std::pair{3, 3}, std::pair{4, 5}, std::pair{3, 6}, std::pair{2, 8}}) {
        const std::string what = "crease " + std::to_string(k1) + "," + std::to_string(k2);
        const CapReport report = measure(fan({k1, k2}, 7));
        expectG2(report, what);
        // Both sides' caps share their crease edges' stencils: the same bits.
        EXPECT_EQ(report.g2.creaseEdges, 2) << what;  // the centre's two crease edges, cap against cap
        EXPECT_EQ(report.g2.creasePosition, 0.0) << what;
    }
}

// The shapes issue 12 names: no fallback but for what the caps do not cover
// (sharp corners, corners of three or more sharp edges, darts, crease sides of
// one face, non-manifold vertices, valence 2, vertices next to holes), and G2
// wherever there are caps.
TEST(BoundaryCaps, OpenSubdivShapesFallBackOnlyWhereNoCapApplies) {
    const std::set<std::string> uncovered = {
        "corner (sharp vertex)", "dart (one infinitely sharp edge ends at the vertex)",
        "a crease side of one face (no cap spans it; the other side is regular)", "non-manifold vertex",
        "valence 2 (caps take 3..360)", "next to a hole (its part of the 2-ring is not refined)"};
    for (const char* name : {"catmark_helmet", "catmark_xord_boundary", "catmark_cube_creases2", "catmark_cubes_infsharp",
                             "catmark_inf_crease0", "catmark_inf_crease1", "catmark_val2_interior",
                             "catmark_hole_test1", "catmark_gregory_test7"}) {
        SCOPED_TRACE(name);
        const Built caps = withTopology(test::shape(name));
        for (const far::VertexCoverage& coverage : caps.table->GetCoverage()) {
            if (!coverage.covered && coverage.reason.rfind("corner (", 0) != 0) {
                EXPECT_TRUE(uncovered.count(coverage.reason)) << coverage.reason;
            }
        }
        const osd::EdgeGap gap = osd::measureEdgeContinuity(*caps.table, caps.mesh.positions, far::PatchKind::Biseptic);
        const osd::BoundaryCurveGap curves = osd::measureBoundaryCurves(*caps.table, caps.mesh.positions);
        std::printf("[ %-22s ] %d biseptic edges, curvature gap %.2e | crease edges %d, gap %.1e | limit curve %d "
                    "edges, %.1e\n",
                    name, gap.edges, gap.curvature, gap.creaseEdges, gap.creasePosition, curves.edges, curves.distance);
        EXPECT_LE(gap.curvature, 1e-9);
        EXPECT_LE(gap.normalAngle, 1e-9);
        EXPECT_LE(curves.distance, 1e-12);
    }
    // helmet and xord_boundary: every vertex covered (issue 12's table: all
    // eight and all four fell back before).
    for (const char* name : {"catmark_helmet", "catmark_xord_boundary"}) {
        const Built caps = withTopology(test::shape(name));
        for (const far::VertexCoverage& coverage : caps.table->GetCoverage()) EXPECT_TRUE(coverage.covered) << name;
        EXPECT_EQ(countKind(*caps.table, far::PatchKind::Gregory), 0) << name;
    }
}

}  // namespace
