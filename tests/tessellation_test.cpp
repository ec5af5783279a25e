// The tessellation pattern (osd::tessellationPattern) and the CPU
// tessellation: watertight at T-junctions on closed OpenSubdiv shapes that
// have transition edges, with the plain per-patch grid as the negative
// control; the pattern's layout and orientation; samples equal to the
// evaluator's. The renderers' adaptive pattern (a rate per patch depth):
// watertight without midpoints, where one rate for every depth cracks.
#include "built.h"
#include "osdg2/far/export_table.h"
#include "osdg2/far/mesh.h"
#include "osdg2/far/patch_table.h"
#include "osdg2/osd/adaptive_tessellation.h"
#include "osdg2/osd/cpu_evaluator.h"
#include "osdg2/osd/tessellation.h"
#include "watertight.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <string>

using namespace osdg2;

namespace {

using test::Built;
using test::diagonalOf;

int transitionEdges(const far::PatchTable& table) {
    int edges = 0;
    for (int p = 0; p < table.GetNumPatchesTotal(); ++p)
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
        const Built built = test::build(test::shape(name));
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
    const Built built = test::build(test::shape("catmark_pyramid"));
    const far::PatchTable& table = *built.table;
    constexpr int kSamples = 4;
    const osd::TessellationPattern pattern = osd::tessellationPattern(table, kSamples);
    ASSERT_EQ(pattern.patchVertices.size(), static_cast<std::size_t>(table.GetNumPatchesTotal()) + 1);
    std::size_t triangles = 0;
    for (int p = 0; p < table.GetNumPatchesTotal(); ++p) {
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
    EXPECT_EQ(plain.vertices.size(), static_cast<std::size_t>(table.GetNumPatchesTotal()) * kSamples * kSamples);
    EXPECT_EQ(plain.indices.size(), static_cast<std::size_t>(table.GetNumPatchesTotal()) * 6 * (kSamples - 1) * (kSamples - 1));
    EXPECT_THROW(osd::tessellationPattern(table, 1), std::invalid_argument);
}

TEST(TessellationPattern, SamplesAreTheEvaluatorsLimitPoints) {
    const Built built = test::build(test::shape("catmark_toroidal_tet"));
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

namespace {

// Largest gap between two tessellations of one pattern: positions over the
// model size, derivatives over the model size times 2^depth per order (with
// respect to ptex u, v), normals as vectors, H and K over the largest |H|, |K|.
struct TessellationGap {
    double position = 0, derivatives = 0, normal = 0, curvature = 0;
};
TessellationGap gapOf(const far::PatchTable& table, const osd::CpuTessellation& a, const osd::CpuTessellation& b,
                      double diagonal) {
    TessellationGap gap;
    double largestH = 0, largestK = 0;
    for (const osd::Curvature& c : a.curvature) {
        largestH = std::max(largestH, std::abs(c.mean));
        largestK = std::max(largestK, std::abs(c.gaussian));
    }
    for (std::size_t k = 0; k < a.vertices.size(); ++k) {
        const osd::LimitSample &x = a.vertices[k], &y = b.vertices[k];
        const double scale = std::pow(2.0, table.GetPatch(a.pattern->vertices[k].patch).param.GetDepth());
        gap.position = std::max(gap.position, (x.position - y.position).norm() / diagonal);
        gap.derivatives = std::max({gap.derivatives, (x.du - y.du).norm() / (diagonal * scale),
                                    (x.dv - y.dv).norm() / (diagonal * scale),
                                    (x.duu - y.duu).norm() / (diagonal * scale * scale),
                                    (x.duv - y.duv).norm() / (diagonal * scale * scale),
                                    (x.dvv - y.dvv).norm() / (diagonal * scale * scale)});
        gap.normal = std::max(gap.normal, (a.curvature[k].normal - b.curvature[k].normal).norm());
        gap.curvature = std::max({gap.curvature, std::abs(a.curvature[k].mean - b.curvature[k].mean) / largestH,
                                  std::abs(a.curvature[k].gaussian - b.curvature[k].gaussian) / largestK});
    }
    return gap;
}

}  // namespace

// Tensor-product grids (osd::tessellate, tessellateVertices) against every
// vertex evaluated on its own (tessellatePerPoint), with (N = 2, 4) and
// without (N = 4) transition midpoints, on shapes with boundary, biseptic and Gregory
// patches; threads give the same bits. Negative control: a base vertex moved
// by 1e-9 of the model size must show at these tolerances.
TEST(TessellationPattern, TensorProductGridsEqualPerPointEvaluation) {
    for (const char* name : {"catmark_val2_interior", "catmark_pyramid", "catmark_xord_boundary"}) {
        const Built built = test::build(test::shape(name));
        const far::PatchTable& table = *built.table;
        const double diagonal = diagonalOf(built.mesh.positions);
        for (const int samples : {2, 4}) {
            for (const auto transitions : {osd::TransitionEdges::Split, osd::TransitionEdges::Ignore}) {
                if (samples == 2 && transitions == osd::TransitionEdges::Ignore) continue;
                const auto pattern = std::make_shared<const osd::TessellationPattern>(
                    osd::tessellationPattern(table, samples, transitions));
                const osd::CpuTessellation reference = osd::tessellatePerPoint(table, built.mesh.positions, pattern);
                const osd::CpuTessellation grid = osd::tessellate(table, built.mesh.positions, pattern);
                const TessellationGap gap = gapOf(table, reference, grid, diagonal);
                std::printf("[ %-24s ] N = %d %-6s grid - per point: positions %.1e, derivatives %.1e, normals %.1e, "
                            "H and K %.1e\n",
                            name, samples, transitions == osd::TransitionEdges::Split ? "split" : "plain",
                            gap.position, gap.derivatives, gap.normal, gap.curvature);
                EXPECT_LE(gap.position, 1e-12) << name;
                EXPECT_LE(gap.derivatives, 1e-12) << name;
                EXPECT_LE(gap.normal, 1e-10) << name;
                EXPECT_LE(gap.curvature, 1e-8) << name;

                // The float attributes: tessellate's values rounded once (the
                // normal up to the rounding of its normalization).
                const osd::TessellationVertices vertices = osd::tessellateVertices(
                    table, built.mesh.positions, *pattern, osd::VertexAttributes::Curvature);
                ASSERT_EQ(vertices.positions.size(), 3 * grid.vertices.size());
                ASSERT_EQ(vertices.curvature.size(), 4 * grid.vertices.size());
                for (std::size_t k = 0; k < grid.vertices.size(); ++k) {
                    for (int c = 0; c < 3; ++c) {
                        ASSERT_EQ(vertices.positions[3 * k + c], static_cast<float>(grid.vertices[k].position[c]));
                        ASSERT_NEAR(vertices.normals[3 * k + c], grid.curvature[k].normal[c], 2e-7);
                    }
                    // Undefined (NaN) alike where du x dv vanishes (valence-2 vertices).
                    const auto same = [](float a, double b) {
                        return (std::isnan(a) && std::isnan(b)) || a == static_cast<float>(b);
                    };
                    ASSERT_TRUE(same(vertices.curvature[4 * k], grid.curvature[k].mean)) << k;
                    ASSERT_TRUE(same(vertices.curvature[4 * k + 3], grid.curvature[k].kMin)) << k;
                }
                for (const osd::CpuThreads threads : {osd::CpuThreads::Omp, osd::CpuThreads::Tbb}) {
                    const osd::TessellationVertices threaded = osd::tessellateVertices(
                        table, built.mesh.positions, *pattern, osd::VertexAttributes::PositionNormal, threads);
                    EXPECT_EQ(threaded.positions, vertices.positions);
                    EXPECT_EQ(threaded.normals, vertices.normals);
                    EXPECT_TRUE(threaded.curvature.empty());
                }
            }
        }
        // Negative control.
        std::vector<Eigen::Vector3d> moved = built.mesh.positions;
        moved[moved.size() / 2].x() += 1e-9 * diagonal;
        const auto pattern = std::make_shared<const osd::TessellationPattern>(osd::tessellationPattern(table, 3));
        const TessellationGap control = gapOf(table, osd::tessellatePerPoint(table, built.mesh.positions, pattern),
                                              osd::tessellate(table, moved, pattern), diagonal);
        std::printf("[ %-24s ] negative control, a base vertex moved by 1e-9: positions %.1e\n", name,
                    control.position);
        EXPECT_GT(control.position, 1e-12) << name;
    }
}

// A pattern over a range of patches: the others get no vertices, and the
// range's vertices equal those of the whole pattern.
TEST(TessellationPattern, PatchRanges) {
    const Built built = test::build(test::shape("catmark_pyramid"));
    const far::PatchTable& table = *built.table;
    const osd::TessellationPattern whole = osd::tessellationPattern(table, 4);
    const int first = 10, end = 50;
    const osd::TessellationPattern part = osd::tessellationPattern(table, 4, osd::TransitionEdges::Split, first, end);
    const std::uint32_t offset = whole.patchVertices[first];
    ASSERT_EQ(part.vertices.size(), whole.patchVertices[end] - offset);
    for (int p = 0; p <= table.GetNumPatchesTotal(); ++p) {
        const int clamped = std::min(std::max(p, first), end);
        EXPECT_EQ(part.patchVertices[p], whole.patchVertices[clamped] - offset);
    }
    for (std::size_t k = 0; k < part.vertices.size(); ++k) {
        EXPECT_EQ(part.vertices[k].patch, whole.vertices[offset + k].patch);
        EXPECT_EQ(part.vertices[k].s, whole.vertices[offset + k].s);
        EXPECT_EQ(part.vertices[k].t, whole.vertices[offset + k].t);
    }
    const osd::TessellationVertices a = osd::tessellateVertices(table, built.mesh.positions, whole);
    const osd::TessellationVertices b = osd::tessellateVertices(table, built.mesh.positions, part);
    EXPECT_TRUE(std::equal(b.positions.begin(), b.positions.end(), a.positions.begin() + 3 * offset));
    EXPECT_THROW(osd::tessellationPattern(table, 4, osd::TransitionEdges::Split, 5, table.GetNumPatchesTotal() + 1),
                 std::invalid_argument);
}

// === The adaptive pattern (osd::adaptiveTessellationPattern)

TEST(AdaptiveTessellationPattern, WatertightOnClosedShapes) {
    // S = 2 puts the deepest patches into depth-1 nodes; 8 gives most
    // patches a grid of their own.
    for (const char* name : kClosedShapes) {
        const Built built = test::build(test::shape(name));
        const far::PatchTable& table = *built.table;
        for (const int faceSegments : {2, 8}) {
            const auto adaptive =
                std::make_shared<const osd::AdaptiveTessellationPattern>(osd::adaptiveTessellationPattern(table, faceSegments));
            int nodePatches = 0;
            for (int p = 0; p < table.GetNumPatchesTotal(); ++p) {
                const int depth = table.GetPatch(p).param.GetDepth();
                const int samples = adaptive->patchSamples[p];
                if (samples == 0) {
                    ++nodePatches;
                    EXPECT_GT(1 << depth, faceSegments) << name;
                } else {
                    EXPECT_EQ(samples, (faceSegments >> depth) + 1) << name;
                }
                for (std::uint32_t k = adaptive->pattern.patchVertices[p]; k < adaptive->pattern.patchVertices[p + 1]; ++k)
                    EXPECT_EQ(adaptive->pattern.vertices[k].patch, p) << name;
            }
            if (faceSegments == 2) {
                EXPECT_GT(nodePatches, 0) << name << ": no patch below the node depth";
            }
            const test::EdgeReport report =
                edgesOf(built, osd::tessellatePerPoint(table, built.mesh.positions, osd::patternOf(adaptive)));
            print(name, "adaptive", faceSegments, report);
            EXPECT_TRUE(report.closedManifold()) << name << " S = " << faceSegments;
            EXPECT_EQ(report.misoriented, 0) << name << " S = " << faceSegments;

            // Negative control: one rate for every depth (S + 1 samples per
            // patch edge, no midpoints) cracks where depths meet.
            const auto oneRate = std::make_shared<const osd::TessellationPattern>(
                osd::tessellationPattern(table, faceSegments + 1, osd::TransitionEdges::Ignore));
            const test::EdgeReport control = edgesOf(built, osd::tessellate(table, built.mesh.positions, oneRate));
            EXPECT_GT(control.open, 0) << name << " S = " << faceSegments;
        }
    }
    EXPECT_THROW(osd::adaptiveTessellationPattern(*test::build(test::shape("catmark_cube")).table, 6), std::invalid_argument);
}

TEST(AdaptiveTessellationPattern, FaceSegmentsForScreenSize) {
    EXPECT_EQ(osd::faceSegmentsFor(64, 8), 8);
    EXPECT_EQ(osd::faceSegmentsFor(100, 8), 16);  // 12.5 wanted: 16 is nearer in ratio than 8
    EXPECT_EQ(osd::faceSegmentsFor(1, 8), 2);
    EXPECT_EQ(osd::faceSegmentsFor(1e9, 1, 64), 64);
    EXPECT_EQ(osd::faceSegmentsFor(0, 8), 2);
}
