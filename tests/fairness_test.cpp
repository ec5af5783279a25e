// Issue 6: fair-limit caps sit closer to the Catmull-Clark limit surface and
// vary less in curvature than the paper's degree rules (loop04), measured on
// OpenSubdiv's shapes against OpenSubdiv's deeply isolated limit surface.
#include "built.h"

#include "osdg2/far/mesh.h"
#include "osdg2/far/patch_table.h"
#include "osdg2/osd/fairness.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <map>

using namespace osdg2;

namespace {

struct Comparison {
    osd::FairnessReport loop04, fairLimit, gregory;
};

Comparison compare(const std::string& name) {
    const far::Mesh mesh = test::shape(name);
    const auto refiner = far::createTopologyRefiner(mesh);
    far::PatchTableOptions options;
    options.variant = stencil::Variant::FairLimit;
    options.keepTopology = true;  // measureFairness walks the refined faces
    const std::unique_ptr<far::PatchTable> fairLimit(far::PatchTableFactory::Create(*refiner, options));
    options.variant = stencil::Variant::Loop04;
    options.isolationLevel = fairLimit->GetIsolationLevel();
    options.secondaryLevel = fairLimit->GetSecondaryLevel();
    const std::unique_ptr<far::PatchTable> loop04(far::PatchTableFactory::Create(*refiner, options));
    options.g2EndCaps = false;
    const std::unique_ptr<far::PatchTable> gregory(far::PatchTableFactory::Create(*refiner, options));
    const osd::LimitReference reference(*refiner, mesh.positions);
    Comparison c;
    c.fairLimit = osd::measureFairness(*fairLimit, *fairLimit, mesh.positions, reference, "fair-limit");
    c.loop04 = osd::measureFairness(*fairLimit, *loop04, mesh.positions, reference, "loop04");
    c.gregory = osd::measureFairness(*fairLimit, *gregory, mesh.positions, reference, "gregory");
    for (std::size_t r = 0; r < c.fairLimit.rows.size(); ++r) {
        const auto &f = c.fairLimit.rows[r], &l = c.loop04.rows[r], &g = c.gregory.rows[r];
        std::printf("[ %s n=%d, %d vertices ] max distance %.2e vs %.2e (gregory %.2e); rms %.2e vs %.2e; "
                    "point offset %.1e vs %.1e; |grad H|^2 ratio %.3g vs %.3g (gregory %.3g); K overshoot %.3g vs "
                    "%.3g (gregory %.3g)\n",
                    name.c_str(), f.valence, f.vertices, f.maxDistance, l.maxDistance, g.maxDistance, f.rmsDistance,
                    l.rmsDistance, f.pointOffset, l.pointOffset, f.gradientRatio, l.gradientRatio, g.gradientRatio,
                    f.gaussianOvershoot, l.gaussianOvershoot, g.gaussianOvershoot);
    }
    return c;
}

TEST(Fairness, FairLimitBeatsLoop04OnDistanceAndCurvatureVariation) {
    for (const char* name : {"catmark_cube", "catmark_lefthanded", "catmark_toroidal_tet"}) {
        const Comparison c = compare(name);
        ASSERT_FALSE(c.fairLimit.rows.empty()) << name;
        ASSERT_EQ(c.fairLimit.rows.size(), c.loop04.rows.size());
        for (std::size_t r = 0; r < c.fairLimit.rows.size(); ++r) {
            const auto &f = c.fairLimit.rows[r], &l = c.loop04.rows[r];
            SCOPED_TRACE(std::string(name) + " valence " + std::to_string(f.valence));
            EXPECT_LT(f.maxDistance, l.maxDistance);
            EXPECT_LT(f.rmsDistance, l.rmsDistance);
            EXPECT_LT(f.gradientRatio, l.gradientRatio);
            EXPECT_LE(f.pointOffset, 1e-12);  // the common point is the limit point
            EXPECT_GT(l.pointOffset, 1e-7);   // the paper's is not
        }
    }
}

// The high-valence vertex (8, 64) gets its own row, counted as the table
// covers it, and its caps lie on the limit surface (to 1e-5 of the diagonal;
// measured 7e-7 and 1.3e-6) with the limit point as their common point.
// Negative control: the same caps on a cage whose pole moved by 1e-3 of the
// diagonal, measured against the unmoved limit, fail it.
TEST(Fairness, HighValenceCapsAreMeasuredOnTheLimitSurface) {
    const auto onTheLimit = [](const osd::FairnessRow& row) {
        return row.vertices == 1 && row.maxDistance <= 1e-5 && row.rmsDistance <= row.maxDistance &&
               row.pointOffset <= 1e-12 && std::isfinite(row.gradientRatio) && std::isfinite(row.gaussianOvershoot);
    };
    for (const auto& [name, valence] : {std::pair{"catmark_pole8", 8}, std::pair{"catmark_pole64", 64}}) {
        SCOPED_TRACE(name);
        const far::Mesh mesh = test::shape(name);
        const auto refiner = far::createTopologyRefiner(mesh);
        const std::unique_ptr<far::PatchTable> table(far::PatchTableFactory::Create(*refiner, test::keepTopology()));
        std::map<int, int> covered;
        for (const far::VertexCoverage& c : table->GetCoverage()) covered[c.valence] += c.covered;
        const osd::LimitReference reference(*refiner, mesh.positions);
        const osd::FairnessReport report = osd::measureFairness(*table, *table, mesh.positions, reference, "fair-limit");
        std::map<int, int> reported;
        for (const osd::FairnessRow& row : report.rows) reported[row.valence] = row.vertices;
        EXPECT_EQ(reported, covered);
        ASSERT_EQ(report.rows.back().valence, valence);
        const osd::FairnessRow& pole = report.rows.back();
        std::printf("[ %s n=%d ] max distance %.2e, rms %.2e, point offset %.1e\n", name, valence, pole.maxDistance,
                    pole.rmsDistance, pole.pointOffset);
        EXPECT_TRUE(onTheLimit(pole));

        std::vector<Eigen::Vector3d> moved = mesh.positions;
        int poleVertex = 0;
        while (refiner->GetLevel(0).GetVertexEdges(poleVertex).size() != valence) ++poleVertex;
        moved[poleVertex] += 1e-3 * test::diagonalOf(mesh.positions) * Eigen::Vector3d(0.6, 0.0, 0.8);
        const osd::FairnessReport perturbed = osd::measureFairness(*table, *table, moved, reference, "moved pole");
        ASSERT_EQ(perturbed.rows.back().valence, valence);
        std::printf("[ %s n=%d, pole moved ] max distance %.2e, point offset %.1e\n", name, valence,
                    perturbed.rows.back().maxDistance, perturbed.rows.back().pointOffset);
        EXPECT_FALSE(onTheLimit(perturbed.rows.back()));
    }
}

}  // namespace
