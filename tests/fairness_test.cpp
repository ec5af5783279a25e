// Issue 6: fair-limit caps sit closer to the Catmull-Clark limit surface and
// vary less in curvature than the paper's degree rules (loop04), measured on
// OpenSubdiv's shapes against OpenSubdiv's deeply isolated limit surface.
#include "osdg2/far/mesh.h"
#include "osdg2/far/patch_table.h"
#include "osdg2/osd/fairness.h"

#include <gtest/gtest.h>

#include <cstdio>

using namespace osdg2;

namespace {

struct Comparison {
    osd::FairnessReport loop04, fairLimit, gregory;
};

Comparison compare(const std::string& name) {
    const far::Mesh mesh = far::readObj(std::string(OSDG2_MESH_DIR) + "/" + name + ".obj");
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

TEST(Fairness, HighValenceIsReportedNotAsserted) {
    for (const char* name : {"catmark_pole8", "catmark_pole64"}) {
        const Comparison c = compare(name);
        EXPECT_FALSE(c.fairLimit.rows.empty()) << name;
    }
}

}  // namespace
