// The tessellation pattern (osd::tessellationPattern) and the CPU
// tessellation: watertight at T-junctions on closed OpenSubdiv shapes that
// have transition edges, with the plain per-patch grid as the negative
// control; the pattern's layout and orientation; samples equal to the
// evaluator's.
#include "built.h"
#include "osdg2/far/export_table.h"
#include "osdg2/far/mesh.h"
#include "osdg2/far/patch_table.h"
#include "osdg2/osd/cpu_evaluator.h"
#include "osdg2/osd/tessellation.h"
#include "watertight.h"

#include <gtest/gtest.h>

#include <cstdio>
#include <string>

using namespace osdg2;

namespace {

using test::Built;
using test::diagonalOf;

Built build(const std::string& name, far::PatchTableOptions options = {}) {
    return test::build(test::shape(name), options);
}

int transitionEdges(const far::PatchTable& table) {
    int edges = 0;
    for (int p = 0; p < table.GetNumPatches(); ++p)
        edges += __builtin_popcount(static_cast<unsigned>(table.GetPatch(p).param.GetTransition()));
    return edges;
}

test::EdgeReport edgesOf(const Built& built, const osd::CpuTessellation& tessellation) {
    std::vector<Eigen::Vector3d> positions;
    for (const osd::LimitSample& sample : tessellation.vertices) positions.push_back(sample.position);
    return test::checkEdges(positions, tessellation.pattern->indices, 1e-6 * diagonalOf(built.mesh.positions));
}

void print(const char* name, const char* what, int samples, const test::EdgeReport& r) {
    std::printf("[ %-24s ] N = %d %-10s %7d welded vertices, %7d triangles, %7d edges: %5d open, %d over-shared, "
                "%d misoriented, %d degenerate\n",
                name, samples, what, r.vertices, r.triangles, r.edges, r.open, r.overShared, r.misoriented, r.degenerate);
}

// Closed shapes (no boundary edges) whose adaptive tables have T-junctions:
// non-quad faces (pyramid), a genus-3 tetrahedron, creases on a torus, many
// extraordinary vertices; with biseptic and Gregory patches among them.
const char* const kClosedShapes[] = {"catmark_pyramid", "catmark_toroidal_tet", "catmark_torus_creases0",
                                     "catmark_lefthanded", "catmark_pyramid_creases2"};

}  // namespace

TEST(TessellationPattern, WatertightAtTransitionEdgesOnClosedShapes) {
    for (const char* name : kClosedShapes) {
        const Built built = build(name);
        const far::PatchTable& table = *built.table;
        ASSERT_GT(transitionEdges(table), 0) << name << " has no T-junctions to test";
        for (const int samples : {2, 3, 5}) {
            const osd::CpuTessellation split = osd::tessellate(table, built.mesh.positions, samples);
            const test::EdgeReport report = edgesOf(built, split);
            print(name, "split", samples, report);
            EXPECT_TRUE(report.closedManifold()) << name << " N = " << samples;
            EXPECT_EQ(report.misoriented, 0) << name << " N = " << samples;

            // Negative control: the plain N x N grid per patch has cracks at
            // the T-junctions, edges of one triangle.
            const auto plain = std::make_shared<const osd::TessellationPattern>(
                osd::tessellationPattern(table, samples, osd::TransitionEdges::Ignore));
            const test::EdgeReport control = edgesOf(built, osd::tessellate(table, built.mesh.positions, plain));
            print(name, "plain grid", samples, control);
            EXPECT_FALSE(control.closedManifold()) << name << " N = " << samples;
            EXPECT_GT(control.open, 0) << name << " N = " << samples;
        }
    }
}

TEST(TessellationPattern, LayoutAndOrientation) {
    const Built built = build("catmark_pyramid");
    const far::PatchTable& table = *built.table;
    constexpr int kSamples = 4;
    const osd::TessellationPattern pattern = osd::tessellationPattern(table, kSamples);
    ASSERT_EQ(pattern.patchVertices.size(), static_cast<std::size_t>(table.GetNumPatches()) + 1);
    std::size_t triangles = 0;
    for (int p = 0; p < table.GetNumPatches(); ++p) {
        const int edges = __builtin_popcount(static_cast<unsigned>(table.GetPatch(p).param.GetTransition()));
        ASSERT_EQ(pattern.patchVertices[p + 1] - pattern.patchVertices[p],
                  static_cast<std::uint32_t>(kSamples * kSamples + edges * (kSamples - 1)));
        triangles += 2 * (kSamples - 1) * (kSamples - 1) + edges * (kSamples - 1);
        // The grid first, exactly 0 and 1 on the edges.
        const osd::TessellationSample* grid = pattern.vertices.data() + pattern.patchVertices[p];
        EXPECT_EQ(grid[0].s, 0.0f);
        EXPECT_EQ(grid[kSamples * kSamples - 1].s, 1.0f);
        EXPECT_EQ(grid[kSamples * kSamples - 1].t, 1.0f);
        for (std::uint32_t k = pattern.patchVertices[p]; k < pattern.patchVertices[p + 1]; ++k) {
            EXPECT_EQ(pattern.vertices[k].patch, p);
            EXPECT_TRUE(pattern.vertices[k].s >= 0 && pattern.vertices[k].s <= 1);
            EXPECT_TRUE(pattern.vertices[k].t >= 0 && pattern.vertices[k].t <= 1);
        }
    }
    ASSERT_EQ(pattern.indices.size(), 3 * triangles);
    // Every triangle within one patch, counterclockwise in (s, t) with positive area.
    for (std::size_t t = 0; t < pattern.indices.size(); t += 3) {
        const osd::TessellationSample& a = pattern.vertices[pattern.indices[t]];
        const osd::TessellationSample& b = pattern.vertices[pattern.indices[t + 1]];
        const osd::TessellationSample& c = pattern.vertices[pattern.indices[t + 2]];
        ASSERT_EQ(a.patch, b.patch);
        ASSERT_EQ(a.patch, c.patch);
        const double area = (static_cast<double>(b.s) - a.s) * (static_cast<double>(c.t) - a.t) -
                            (static_cast<double>(b.t) - a.t) * (static_cast<double>(c.s) - a.s);
        ASSERT_GT(area, 0.0) << "triangle " << t / 3;
    }
    // The plain grid: N^2 vertices and 2 (N-1)^2 triangles per patch.
    const osd::TessellationPattern plain = osd::tessellationPattern(table, kSamples, osd::TransitionEdges::Ignore);
    EXPECT_EQ(plain.vertices.size(), static_cast<std::size_t>(table.GetNumPatches()) * kSamples * kSamples);
    EXPECT_EQ(plain.indices.size(), static_cast<std::size_t>(table.GetNumPatches()) * 6 * (kSamples - 1) * (kSamples - 1));
    EXPECT_THROW(osd::tessellationPattern(table, 1), std::invalid_argument);
}

TEST(TessellationPattern, SamplesAreTheEvaluatorsLimitPoints) {
    const Built built = build("catmark_toroidal_tet");
    const far::PatchTable& table = *built.table;
    const osd::CpuTessellation tessellation = osd::tessellate(table, built.mesh.positions, 3);
    const std::vector<Eigen::Vector3d> points = osd::controlPoints(table, built.mesh.positions);
    const double diagonal = diagonalOf(built.mesh.positions);
    double worst = 0.0;
    for (std::size_t k = 0; k < tessellation.vertices.size(); ++k) {
        const osd::TessellationSample& where = tessellation.pattern->vertices[k];
        const far::PtexRange range = far::ptexRange(table.GetPatch(where.patch).param);
        const osd::LimitSample sample =
            osd::evaluate(table, points, where.patch, range.u0 + where.s * range.size, range.v0 + where.t * range.size);
        worst = std::max(worst, (sample.position - tessellation.vertices[k].position).norm() / diagonal);
    }
    EXPECT_LE(worst, 1e-12);
}
