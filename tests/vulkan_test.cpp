// The Vulkan back end (issue 4) against the CPU evaluator in double: every
// shader is checked here, since lavapipe has silently miscompiled Bernstein
// loops before (Mesa 22.3). Runs on lavapipe (VK_ICD_FILENAMES
// set by CTest); without a device the tests skip and say why, except under
// CI=true, where they fail.
#include "built.h"
#include "run_tool.h"
#include "osdg2/far/export_table.h"
#include "osdg2/far/mesh.h"
#include "osdg2/far/patch_table.h"
#include "osdg2/osd/adaptive_tessellation.h"
#include "osdg2/osd/cpu_evaluator.h"
#include "osdg2/osd/edge_continuity.h"
#include "osdg2/osd/tessellation.h"
#include "osdg2/stencil/continuity.h"
#include "osdg2/stencil/spectral_cap.h"
#include "osdg2/vk/evaluator.h"
#include "watertight.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <map>
#include <random>
#include <set>
#include <sstream>
#include <string>
#include <sys/wait.h>

using namespace osdg2;
namespace Far = OpenSubdiv::Far;
namespace Osd = OpenSubdiv::Osd;

namespace {

bool inCI() {
    const char* ci = std::getenv("CI");
    return ci && std::string(ci) == "true";
}

// The shared context, or null with the reason in `why`.
std::shared_ptr<vk::Context> context(std::string& why) {
    static std::shared_ptr<vk::Context> shared;
    static std::string reason;
    static bool tried = false;
    if (!tried) {
        tried = true;
        // lavapipe unless the caller chose a driver or device (other ICDs may be installed).
        const char* lavapipe = "/usr/share/vulkan/icd.d/lvp_icd.x86_64.json";
        if (!std::getenv("VK_ICD_FILENAMES") && !std::getenv("VK_DRIVER_FILES") && !std::getenv("OSDG2_VK_DEVICE")) {
            if (FILE* file = std::fopen(lavapipe, "r")) {
                std::fclose(file);
                setenv("VK_ICD_FILENAMES", lavapipe, 0);
            }
        }
        try {
            shared = vk::Context::create();
            std::printf("[ vulkan ] %s\n", shared->describe().c_str());
        } catch (const std::exception& error) {
            reason = error.what();
        }
    }
    why = reason;
    return shared;
}

#define REQUIRE_VULKAN(ctx)                                                                     \
    std::string why;                                                                           \
    const std::shared_ptr<vk::Context> ctx = context(why);                                     \
    if (!ctx) {                                                                                \
        if (inCI()) FAIL() << "no Vulkan device under CI=true: " << why;                       \
        GTEST_SKIP() << "skipped, no Vulkan device: " << why;                                  \
    }

using test::Built;
using test::diagonalOf;

Eigen::Vector3d vec(const float v[3]) { return Eigen::Vector3d(v[0], v[1], v[2]); }

// Relative errors of one Vulkan record against the CPU in double: positions
// against the model's bounding-box diagonal D, each derivative against the
// largest derivative of its order at that point, the normal absolutely,
// curvatures against max(|k1|, |k2|, 1/D) (K against its square).
struct Errors {
    static constexpr int kCount = 7;
    double value[kCount] = {0, 0, 0, 0, 0, 0, 0};
    static const char* name(int a) {
        static const char* names[kCount] = {"position", "1st derivatives", "2nd derivatives", "normal",
                                            "H", "K", "k1, k2"};
        return names[a];
    }
    void add(const Errors& other) {
        for (int a = 0; a < kCount; ++a) value[a] = std::max(value[a], other.value[a]);
    }
};

Errors compare(const vk::PointRecord& r, const osd::LimitSample& s, double diagonal) {
    const osd::Curvature c = osd::curvatureOf(s);
    Errors e;
    e.value[0] = (vec(r.position) - s.position).norm() / diagonal;
    const double first = std::max(s.du.norm(), s.dv.norm());
    e.value[1] = std::max((vec(r.du) - s.du).norm(), (vec(r.dv) - s.dv).norm()) / first;
    const double second = std::max({s.duu.norm(), s.duv.norm(), s.dvv.norm(), first * first / diagonal});
    e.value[2] = std::max({(vec(r.duu) - s.duu).norm(), (vec(r.duv) - s.duv).norm(), (vec(r.dvv) - s.dvv).norm()}) /
                 second;
    e.value[3] = (vec(r.normal) - c.normal).norm();
    const double k = std::max({std::abs(c.kMax), std::abs(c.kMin), 1.0 / diagonal});
    e.value[4] = std::abs(r.mean - c.mean) / k;
    e.value[5] = std::abs(r.gaussian - c.gaussian) / (k * k);
    e.value[6] = std::max(std::abs(r.kMax - c.kMax), std::abs(r.kMin - c.kMin)) / k;
    return e;
}

constexpr double kTolerance = 1e-5;
// The float shaders' bounds (README: measured maxima and why): position, 1st
// and 2nd derivatives and normal on every shape; curvature on the shapes
// without nearly flat spots of tiny patches (kFloatCurvatureTolerance: cube,
// pole8, helmet; the car within kFloatCarCurvatureTolerance). On the
// bishop's small flat caps |normal . duu| is down to 1e-6 of |duu|, below
// what a float duu carries: float H there is off by up to a few percent of
// 1/D, not bounded here.
constexpr int kFloatBounded = 4;  // attributes 0..3
constexpr double kFloatTolerance[kFloatBounded] = {2e-7, 5e-6, 1e-5, 1e-5};
constexpr double kFloatCurvatureTolerance = 2e-4;
constexpr double kFloatCarCurvatureTolerance = 2e-3;

// The CPU reference in double: each patch from its points relative to its
// anchor (as the shaders take them), so that the reference itself keeps the
// digits that absolute coordinates lose on small patches (near-flat spots
// of small patches amplify those in H and K).
class Reference {
public:
    Reference(const far::PatchTable& table, const std::vector<Eigen::Vector3d>& basePositions)
        : table_(table), base_(basePositions) {}
    osd::LimitSample operator()(int patch, double u, double v) {
        auto found = points_.find(patch);
        if (found == points_.end()) {
            const Eigen::Vector3d anchor = osd::patchAnchor(table_, patch, base_);
            found = points_.emplace(patch, std::make_pair(anchor, osd::patchPointsRelativeTo(table_, patch, base_, anchor))).first;
        }
        osd::LimitSample sample = osd::evaluatePatch(table_, patch, found->second.second.data(), u, v);
        sample.position += found->second.first;
        return sample;
    }

private:
    const far::PatchTable& table_;
    const std::vector<Eigen::Vector3d>& base_;
    std::map<int, std::pair<Eigen::Vector3d, std::vector<Eigen::Vector3d>>> points_;
};

// === EvalPatches = CPU on OpenSubdiv's shapes, every patch kind

// Patch categories the errors are reported by: regular patches with and
// without OpenSubdiv's boundary rule (Far::PatchParam::GetBoundary() != 0:
// boundaries and infinitely sharp creases), biseptic, Gregory.
enum Category { kRegular, kRegularBoundary, kBiseptic, kGregory, kNumCategories };
const char* categoryName(int c) {
    static const char* names[kNumCategories] = {"regular", "boundary", "biseptic", "gregory"};
    return names[c];
}
int categoryOf(const far::PatchTable& table, int patch) {
    const far::PatchTable::Patch& p = table.GetPatch(patch);
    switch (p.kind) {
        case far::PatchKind::Regular: return p.param.GetBoundary() ? kRegularBoundary : kRegular;
        case far::PatchKind::Biseptic: return kBiseptic;
        case far::PatchKind::Gregory: return kGregory;
        case far::PatchKind::BisepticModes: break;  // low-pass tables: VkEvaluator refuses them
    }
    return kRegular;
}

// Per patch: its corners, edge midpoints and random interior points; plus
// random ptex locations through the patch map.
std::vector<Osd::PatchCoord> testCoords(const far::PatchTable& table, int numRandom) {
    std::mt19937 generator(4);
    std::uniform_real_distribution<double> unit(0.0, 1.0);
    std::vector<Osd::PatchCoord> coords;
    auto add = [&](int patch, double u, double v) {
        Osd::PatchCoord coord;
        coord.handle.patchIndex = patch;
        coord.s = static_cast<float>(u);
        coord.t = static_cast<float>(v);
        coords.push_back(coord);
    };
    for (int p = 0; p < table.GetNumPatchesTotal(); ++p) {
        const far::PtexRange range = far::ptexRange(table.GetPatch(p).param);
        const double st[][2] = {{0, 0}, {1, 0}, {1, 1}, {0, 1}, {0.5, 0}, {1, 0.5}, {0.5, 1}, {0, 0.5},
                                {unit(generator), unit(generator)}, {unit(generator), unit(generator)}};
        for (const auto& q : st) add(p, range.u0 + q[0] * range.size, range.v0 + q[1] * range.size);
    }
    const far::PatchMap map(table);
    for (int i = 0; i < numRandom; ++i) {
        const int face = static_cast<int>(unit(generator) * table.GetNumPtexFaces()) % table.GetNumPtexFaces();
        const double u = unit(generator), v = unit(generator);
        if (const far::PatchMap::Handle* handle = map.FindPatch(face, u, v)) add(handle->patchIndex, u, v);
    }
    return coords;
}

// Evaluates `coords` on the device and returns the largest errors per
// category against the CPU in double (printed, with `label`).
std::array<Errors, kNumCategories> deviceErrors(const std::shared_ptr<vk::Context>& ctx, const Built& built,
                                                 vk::Precision precision, const std::vector<Osd::PatchCoord>& coords,
                                                 const std::string& label, std::array<int, kNumCategories>& counts) {
    const far::PatchTable& table = *built.table;
    const double diagonal = diagonalOf(built.mesh.positions);
    vk::Evaluator evaluator(ctx, table, precision);
    evaluator.EvalStencils(built.mesh.positions);
    std::vector<vk::PointRecord> records(coords.size());
    evaluator.EvalPatches(coords.data(), static_cast<int>(coords.size()), records.data());
    Reference reference(table, built.mesh.positions);
    std::array<Errors, kNumCategories> errors;
    counts.fill(0);
    for (std::size_t i = 0; i < coords.size(); ++i) {
        const int patch = coords[i].handle.patchIndex;
        // The CPU at the same (float) parameters.
        const int category = categoryOf(table, patch);
        errors[category].add(compare(records[i], reference(patch, coords[i].s, coords[i].t), diagonal));
        ++counts[category];
    }
    for (int c = 0; c < kNumCategories; ++c) {
        if (counts[c] == 0) continue;
        std::printf("[ %-14s ] %s %-8s %6d points, max relative error:", label.c_str(),
                    vk::precisionName(evaluator.GetPrecision()), categoryName(c), counts[c]);
        for (int a = 0; a < Errors::kCount; ++a)
            std::printf(" %s %.1e%s", Errors::name(a), errors[c].value[a], a + 1 < Errors::kCount ? "," : "\n");
    }
    return errors;
}

class VulkanEval : public ::testing::TestWithParam<const char*> {};

TEST_P(VulkanEval, MatchesCpuPerPatchKind) {
    REQUIRE_VULKAN(ctx);
    // The bishop at one isolation level, 3: its caps at the decayed creases
    // (level 6) are so anisotropic that double evaluation on the CPU and on
    // the device differ by 1.5e-5 in k1, k2 (README, "precision"), which
    // says nothing about the shaders.
    far::PatchTableOptions options;
    if (std::string(GetParam()) == "catmark_bishop") options.isolationLevel = 3;
    const Built built = test::build(test::shape(GetParam()), test::keepTopology(options));
    std::array<int, kNumCategories> counts;
    const std::array<Errors, kNumCategories> errors =
        deviceErrors(ctx, built, vk::Precision::Double, testCoords(*built.table, 20000), GetParam(), counts);
    for (int c = 0; c < kNumCategories; ++c)
        for (int a = 0; a < Errors::kCount; ++a)
            EXPECT_LE(errors[c].value[a], kTolerance) << categoryName(c) << " " << Errors::name(a);
    EXPECT_GT(counts[kRegular], 0);
    // Every shape here but the helmet has biseptic caps, every one but the
    // cube and pole8 boundary or crease patches.
    const std::string name = GetParam();
    if (name != "catmark_helmet") {
        EXPECT_GT(counts[kBiseptic], 0);
    }
    if (name != "catmark_cube" && name != "catmark_pole8") {
        EXPECT_GT(counts[kRegularBoundary], 0);
    }
}

INSTANTIATE_TEST_SUITE_P(Shapes, VulkanEval,
                         ::testing::Values("catmark_cube", "catmark_car", "catmark_pole8", "catmark_bishop",
                                           "catmark_helmet"));

TEST(VulkanEval, GregoryPatchesMatchCpu) {
    // OpenSubdiv's Gregory end caps everywhere: every extraordinary vertex a Gregory patch.
    REQUIRE_VULKAN(ctx);
    far::PatchTableOptions options;
    options.g2EndCaps = false;
    for (const char* name : {"catmark_cube", "catmark_pole8"}) {
        const Built built = test::build(test::shape(name), test::keepTopology(options));
        const far::PatchTable& table = *built.table;
        const double diagonal = diagonalOf(built.mesh.positions);
        vk::Evaluator evaluator(ctx, table, vk::Precision::Double);
        evaluator.EvalStencils(built.mesh.positions);
        Reference reference(table, built.mesh.positions);
        std::mt19937 generator(5);
        std::uniform_real_distribution<double> unit(0.0, 1.0);
        std::vector<Osd::PatchCoord> coords;
        for (int p = 0; p < table.GetNumPatchesTotal(); ++p) {
            if (table.GetPatch(p).kind != far::PatchKind::Gregory) continue;
            const far::PtexRange range = far::ptexRange(table.GetPatch(p).param);
            for (int k = 0; k < 50; ++k) {
                Osd::PatchCoord coord;
                coord.handle.patchIndex = p;
                coord.s = static_cast<float>(range.u0 + unit(generator) * range.size);
                coord.t = static_cast<float>(range.v0 + unit(generator) * range.size);
                coords.push_back(coord);
            }
        }
        ASSERT_FALSE(coords.empty());
        std::vector<vk::PointRecord> records(coords.size());
        evaluator.EvalPatches(coords.data(), static_cast<int>(coords.size()), records.data());
        Errors e;
        for (std::size_t i = 0; i < coords.size(); ++i)
            e.add(compare(records[i], reference(coords[i].handle.patchIndex, coords[i].s, coords[i].t), diagonal));
        std::printf("[ %-14s ] gregory  %6zu points, max relative error:", name, coords.size());
        for (int a = 0; a < Errors::kCount; ++a) std::printf(" %s %.1e%s", Errors::name(a), e.value[a],
                                                            a + 1 < Errors::kCount ? "," : "\n");
        for (int a = 0; a < Errors::kCount; ++a) EXPECT_LE(e.value[a], kTolerance) << name << " " << Errors::name(a);
    }
}

TEST(VulkanEval, StencilsFollowTheCage) {
    // A moved cage gives the CPU's surface of the moved cage (EvalStencils is per frame).
    REQUIRE_VULKAN(ctx);
    Built built = test::build(test::shape("catmark_pole8"), test::keepTopology());
    const far::PatchTable& table = *built.table;
    vk::Evaluator evaluator(ctx, table, vk::Precision::Double);
    evaluator.EvalStencils(built.mesh.positions);
    for (Eigen::Vector3d& p : built.mesh.positions) p = 2.0 * p + Eigen::Vector3d(10, -3, 1);
    evaluator.EvalStencils(built.mesh.positions);
    Reference reference(table, built.mesh.positions);
    std::vector<Osd::PatchCoord> coords(table.GetNumPatchesTotal());
    for (int p = 0; p < table.GetNumPatchesTotal(); ++p) {
        const far::PtexRange range = far::ptexRange(table.GetPatch(p).param);
        coords[p].handle.patchIndex = p;
        coords[p].s = static_cast<float>(range.u0 + 0.3 * range.size);
        coords[p].t = static_cast<float>(range.v0 + 0.6 * range.size);
    }
    std::vector<vk::PointRecord> records(coords.size());
    evaluator.EvalPatches(coords.data(), static_cast<int>(coords.size()), records.data());
    Errors e;
    for (int p = 0; p < table.GetNumPatchesTotal(); ++p)
        e.add(compare(records[p], reference(p, coords[p].s, coords[p].t), diagonalOf(built.mesh.positions)));
    for (int a = 0; a < Errors::kCount; ++a) EXPECT_LE(e.value[a], kTolerance) << Errors::name(a);
}

// === Both stencil stages on the device

// The CPU's control points in double (osd::CpuEvaluator: stage-1 rows, then
// stage-2 rows, then the spectral caps).
std::vector<Eigen::Vector3d> cpuControlPoints(const far::StencilTable& stencils,
                                              const std::vector<Eigen::Vector3d>& base) {
    std::vector<Eigen::Vector3d> points(stencils.GetNumControlPoints());
    const Osd::BufferDescriptor desc(0, 3, 3);
    EXPECT_TRUE(
        osd::CpuEvaluator::EvalStencils<double>(base.front().data(), desc, points.front().data(), desc, stencils));
    return points;
}

// Largest |device - cpu| / diagonal over the stage-1 rows (refined
// vertices), the stage-2 rows (Gregory and fan points) and the spectral
// caps' points.
struct StageErrors {
    double rows = 0, localRows = 0, caps = 0;
};
StageErrors stageErrors(const far::StencilTable& stencils, const std::vector<Eigen::Vector3d>& device,
                        const std::vector<Eigen::Vector3d>& cpu, double diagonal) {
    StageErrors e;
    for (int c = stencils.numBaseVertices; c < stencils.GetNumControlPoints(); ++c) {
        double& worst = c < stencils.FirstLocalPoint() ? e.rows : c < stencils.GetNumStencils() ? e.localRows : e.caps;
        worst = std::max(worst, (device[c] - cpu[c]).norm() / diagonal);
    }
    return e;
}

// Shapes whose caps have the valences 3, 5..8 (an interior valence-4 vertex
// is regular: no cap), 64 and 360.
constexpr const char* kStageShapes[] = {"catmark_cube",   "catmark_xord_interior", "catmark_bishop", "catmark_car",
                                        "catmark_helmet", "catmark_pole8",         "catmark_pole64", "catmark_pole360"};
constexpr double kStageDoubleTolerance = 1e-12;
// Float pairs summed in double (lavapipe has shaderFloat64): the pair's
// ~46 bits (README: measured maxima).
constexpr double kStageFloatTolerance = 1e-13;

TEST(VulkanStencils, BothStagesMatchTheCpu) {
    // Stage 1 (Far's rows) and stage 2 (rows and spectral caps) against the
    // CPU in double and in float, on caps of valence 3..8 and 64; the
    // negative control is a CPU reference whose caps miss one mode.
    REQUIRE_VULKAN(ctx);
    std::set<int> valences;
    for (const char* name : kStageShapes) {
        SCOPED_TRACE(name);
        const Built built = test::build(test::shape(name));
        const far::StencilTable& stencils = built.table->GetControlPointStencilTable();
        for (const auto& table : stencils.caps.tables) valences.insert(table->valence());
        const double diagonal = diagonalOf(built.mesh.positions);
        const std::vector<Eigen::Vector3d> cpu = cpuControlPoints(stencils, built.mesh.positions);
        for (vk::Precision precision : {vk::Precision::Double, vk::Precision::Float}) {
            vk::Evaluator evaluator(ctx, *built.table, precision);
            evaluator.EvalStencils(built.mesh.positions);
            const std::vector<Eigen::Vector3d> device = evaluator.GetControlPoints();
            ASSERT_EQ(device.size(), cpu.size());
            const StageErrors e = stageErrors(stencils, device, cpu, diagonal);
            const double bound = precision == vk::Precision::Double ? kStageDoubleTolerance : kStageFloatTolerance;
            EXPECT_LE(e.rows, bound) << vk::precisionName(precision);
            EXPECT_LE(e.localRows, bound) << vk::precisionName(precision);
            EXPECT_LE(e.caps, bound) << vk::precisionName(precision);
            std::printf("[ %-21s ] %s: stage-1 rows %.1e, stage-2 rows %.1e, %d caps (%d points) %.1e\n", name,
                        vk::precisionName(precision), e.rows, e.localRows, stencils.caps.GetNumCaps(),
                        stencils.caps.GetNumPoints(), e.caps);
        }
        if (stencils.caps.GetNumCaps() == 0) continue;
        // Negative control: mode 1 of the first valence dropped from the
        // CPU's caps; the device's caps (with every mode) must miss them.
        far::StencilTable dropped = stencils;
        const stencil::SpectralCap& first = *dropped.caps.tables[0];
        stencil::CapModes modes = *stencil::capModes(first.valence(), first.variant());
        modes.modes[1].setZero();
        dropped.caps.tables[0] = std::make_shared<const stencil::SpectralCap>(modes);
        vk::Evaluator evaluator(ctx, *built.table, vk::Precision::Double);
        evaluator.EvalStencils(built.mesh.positions);
        const StageErrors control = stageErrors(stencils, evaluator.GetControlPoints(),
                                                cpuControlPoints(dropped, built.mesh.positions), diagonal);
        EXPECT_LE(control.rows, kStageDoubleTolerance);
        EXPECT_GT(control.caps, 1e3 * kStageFloatTolerance) << "a cap without mode 1 went unnoticed";
    }
    for (int n : {3, 5, 6, 7, 8, 64, 360}) EXPECT_EQ(valences.count(n), 1u) << "no cap of valence " << n;
}

TEST(VulkanEval, FloatPrecisionPath) {
    // The float shaders (for devices without shaderFloat64): float-float
    // control points, patches evaluated relative to their first control
    // point; every patch kind, bounds as measured (README).
    REQUIRE_VULKAN(ctx);
    Errors all;
    for (const char* name : {"catmark_cube", "catmark_pole8", "catmark_car", "catmark_bishop", "catmark_helmet"}) {
        const Built built = test::build(test::shape(name), test::keepTopology());
        std::array<int, kNumCategories> counts;
        const std::array<Errors, kNumCategories> errors =
            deviceErrors(ctx, built, vk::Precision::Float, testCoords(*built.table, 5000), name, counts);
        Errors shape;
        for (const Errors& e : errors) shape.add(e);
        all.add(shape);
        for (int a = 0; a < kFloatBounded; ++a)
            EXPECT_LE(shape.value[a], kFloatTolerance[a]) << name << " " << Errors::name(a);
        const std::string n = name;
        if (n != "catmark_bishop") {
            for (int a = kFloatBounded; a < Errors::kCount; ++a)
                EXPECT_LE(shape.value[a], n == "catmark_car" ? kFloatCarCurvatureTolerance : kFloatCurvatureTolerance)
                    << name << " " << Errors::name(a);
        }
    }
    std::printf("[ float, all    ] max relative error:");
    for (int a = 0; a < Errors::kCount; ++a)
        std::printf(" %s %.1e%s", Errors::name(a), all.value[a], a + 1 < Errors::kCount ? "," : "\n");
}

// === Curvature continuity survives float

// osd::measureEdgeContinuity's edges and samples, evaluated on the device;
// curvature tensors from the Vulkan derivatives. Returns the largest relative
// curvature gap over the edges that touch a patch of `kind`.
double vulkanCurvatureGap(const std::shared_ptr<vk::Context>& ctx, const Built& built, far::PatchKind kind,
                          vk::Precision precision, int* numEdges) {
    const far::PatchTable& table = *built.table;
    constexpr int kSamples = 9;
    std::vector<Osd::PatchCoord> coords;
    auto add = [&](int patch, const Eigen::Vector2d& uv) {
        Osd::PatchCoord coord;
        coord.handle.patchIndex = patch;
        coord.s = static_cast<float>(uv.x());
        coord.t = static_cast<float>(uv.y());
        coords.push_back(coord);
    };
    for (const osd::SharedEdge& edge : osd::sharedEdges(table, kind, kSamples))
        for (int s = 0; s < kSamples; ++s) {
            add(edge.patchA, edge.a[s]);
            add(edge.patchB, edge.b[s]);
        }
    *numEdges = static_cast<int>(coords.size() / (2 * kSamples));
    vk::Evaluator evaluator(ctx, table, precision);
    evaluator.EvalStencils(built.mesh.positions);
    std::vector<vk::PointRecord> records(coords.size());
    evaluator.EvalPatches(coords.data(), static_cast<int>(coords.size()), records.data());
    const double diagonal = diagonalOf(built.mesh.positions);
    // The tensor depends on the second derivatives only through their normal
    // components: the device's L, M, N along its normal (see vk::PointRecord).
    auto tensor = [&](const vk::PointRecord& r) {
        const Eigen::Vector3d normal = vec(r.normal);
        return stencil::curvatureTensor({vec(r.position), vec(r.du), vec(r.dv), r.secondForm[0] * normal,
                                         r.secondForm[1] * normal, r.secondForm[2] * normal});
    };
    double worst = 0.0;
    for (std::size_t edge = 0; edge < coords.size() / (2 * kSamples); ++edge) {
        double scale = 1.0 / diagonal, gap = 0.0;
        for (int s = 0; s < kSamples; ++s) {
            const std::size_t i = edge * 2 * kSamples + 2 * s;
            const stencil::CurvatureTensor ka = tensor(records[i]), kb = tensor(records[i + 1]);
            scale = std::max({scale, ka.tensor.norm(), kb.tensor.norm()});
            gap = std::max(gap, (ka.tensor - kb.tensor).norm());
        }
        worst = std::max(worst, gap / scale);
    }
    return worst;
}

// The curvature gap across biseptic edges from Vulkan output, and the same on
// the Gregory table of the shape (the negative control), printed.
struct DeviceGaps {
    int edges = 0, gregoryEdges = 0;
    double gap = 0, gregory = 0;
};
DeviceGaps deviceGaps(const std::shared_ptr<vk::Context>& ctx, const char* name, vk::Precision precision) {
    DeviceGaps gaps;
    const Built g2 = test::build(test::shape(name), test::keepTopology());
    gaps.gap = vulkanCurvatureGap(ctx, g2, far::PatchKind::Biseptic, precision, &gaps.edges);
    far::PatchTableOptions options;
    options.g2EndCaps = false;
    options.isolationLevel = g2.table->GetIsolationLevel();
    options.secondaryLevel = g2.table->GetSecondaryLevel();
    const Built gregory = test::build(test::shape(name), test::keepTopology(options));
    gaps.gregory = vulkanCurvatureGap(ctx, gregory, far::PatchKind::Gregory, precision, &gaps.gregoryEdges);
    std::printf("[ %-14s ] vulkan %s shaders: %d biseptic edges, curvature gap %.2e | Gregory: %d edges, gap %.3f\n",
                name, vk::precisionName(precision), gaps.edges, gaps.gap, gaps.gregoryEdges, gaps.gregory);
    return gaps;
}

TEST(VulkanContinuity, BisepticEdgesStayG2InFloat) {
    // Float records from the double shaders.
    REQUIRE_VULKAN(ctx);
    for (const char* name : {"catmark_cube", "catmark_pole8", "catmark_car", "catmark_bishop"}) {
        const DeviceGaps gaps = deviceGaps(ctx, name, vk::Precision::Double);
        EXPECT_GT(gaps.edges, 0) << name;
        EXPECT_LE(gaps.gap, 1e-4) << name;
        EXPECT_GT(gaps.gregoryEdges, 0) << name;
        EXPECT_GT(gaps.gregory, 1e-3) << name;
    }
}

TEST(VulkanContinuity, FloatShadersStayG2) {
    // The float shaders: the same 1e-4 on cube, pole8 and car. On the
    // bishop's small flat caps the float curvature carries a few percent of
    // noise (FloatPrecisionPath); the gap stays well below Gregory's there.
    REQUIRE_VULKAN(ctx);
    for (const char* name : {"catmark_cube", "catmark_pole8", "catmark_car", "catmark_bishop"}) {
        const DeviceGaps gaps = deviceGaps(ctx, name, vk::Precision::Float);
        EXPECT_GT(gaps.edges, 0) << name;
        EXPECT_GT(gaps.gregory, 1e-3) << name;
        if (std::string(name) == "catmark_bishop") {
            EXPECT_LE(gaps.gap, 0.25 * gaps.gregory) << name;
        } else {
            EXPECT_LE(gaps.gap, 1e-4) << name;
        }
    }
}

// === Tessellation: the CPU's, and watertight

TEST(VulkanTessellation, MatchesCpuAndIsWatertight) {
    // Closed shapes with T-junctions (tessellation_test has the negative
    // control), and the car (open, with creases) for CPU = Vulkan.
    REQUIRE_VULKAN(ctx);
    for (const char* name : {"catmark_pyramid", "catmark_toroidal_tet", "catmark_lefthanded", "catmark_car"}) {
        // The car at one isolation level (2): at its creases' depth (6) it has
        // eleven times the patches, and tessellating them on lavapipe twice
        // (double, float) would dominate the suite.
        far::PatchTableOptions options;
        if (std::string(name) == "catmark_car") options.isolationLevel = 2;
        const Built built = test::build(test::shape(name), test::keepTopology(options));
        const far::PatchTable& table = *built.table;
        const double diagonal = diagonalOf(built.mesh.positions);
        const bool closed = std::string(name) != "catmark_car";
        for (const vk::Precision precision : {vk::Precision::Double, vk::Precision::Float}) {
            constexpr int kSamples = 5;
            vk::Evaluator evaluator(ctx, table, precision);
            evaluator.EvalStencils(built.mesh.positions);
            vk::Tessellation gpu;
            evaluator.Tessellate(kSamples, gpu);
            const osd::CpuTessellation cpu = osd::tessellate(table, built.mesh.positions, kSamples);
            ASSERT_EQ(gpu.vertices.size(), cpu.vertices.size());
            ASSERT_EQ(gpu.pattern->indices, cpu.pattern->indices) << name;
            Errors e;
            for (std::size_t k = 0; k < cpu.vertices.size(); ++k)
                e.add(compare(gpu.vertices[k], cpu.vertices[k], diagonal));
            if (evaluator.GetPrecision() == vk::Precision::Float) {
                for (int a = 0; a < kFloatBounded; ++a)
                    EXPECT_LE(e.value[a], kFloatTolerance[a]) << name << " " << Errors::name(a);
            } else {
                for (int a = 0; a < Errors::kCount; ++a) EXPECT_LE(e.value[a], kTolerance) << name << " " << Errors::name(a);
            }
            std::printf("[ %-20s ] %s tessellation = CPU, max relative error:", name,
                        vk::precisionName(evaluator.GetPrecision()));
            for (int a = 0; a < Errors::kCount; ++a)
                std::printf(" %s %.1e%s", Errors::name(a), e.value[a], a + 1 < Errors::kCount ? "," : "\n");

            // Welded within 1e-6 of D, every edge of the device's triangles
            // is shared by exactly two of them.
            std::vector<Eigen::Vector3d> positions;
            for (const vk::PointRecord& r : gpu.vertices) positions.push_back(vec(r.position));
            const test::EdgeReport report = test::checkEdges(positions, gpu.pattern->indices, 1e-6 * diagonal);
            std::printf("[ %-20s ] %s, N = %d: %zu vertices, %d triangles, %d welded edges: %d open, %d over-shared, "
                        "%d degenerate; coincident samples within %.1e of D\n",
                        name, vk::precisionName(evaluator.GetPrecision()), kSamples, gpu.vertices.size(),
                        report.triangles, report.edges, report.open, report.overShared, report.degenerate,
                        report.largestWeld / diagonal);
            if (closed) {
                EXPECT_TRUE(report.closedManifold()) << name;
                EXPECT_EQ(report.misoriented, 0) << name;
            }
            EXPECT_EQ(report.overShared, 0) << name;
            EXPECT_EQ(report.degenerate, 0) << name;
        }
    }
}

TEST(VulkanTessellation, ChunkedDispatchesMatchTheCpu) {
    // More records than one storage buffer binding holds on lavapipe (128 MiB
    // = 1.2 M records): the dispatches are split; every chunk must land in place.
    REQUIRE_VULKAN(ctx);
    const Built built = test::build(test::shape("catmark_cube"), test::keepTopology());
    const far::PatchTable& table = *built.table;
    constexpr int kSamples = 120;  // 96 patches x 14400 samples = 1.38 M
    vk::Evaluator evaluator(ctx, table, vk::Precision::Double);
    evaluator.EvalStencils(built.mesh.positions);
    vk::Tessellation gpu;
    evaluator.Tessellate(kSamples, gpu);
    ASSERT_GT(gpu.vertices.size() * sizeof(vk::PointRecord), ctx->maxStorageBufferRange());
    const osd::CpuTessellation cpu = osd::tessellate(table, built.mesh.positions, kSamples);
    ASSERT_EQ(gpu.vertices.size(), cpu.vertices.size());
    const double diagonal = diagonalOf(built.mesh.positions);
    Errors e;
    for (std::size_t k = 0; k < cpu.vertices.size(); ++k) e.add(compare(gpu.vertices[k], cpu.vertices[k], diagonal));
    for (int a = 0; a < Errors::kCount; ++a) EXPECT_LE(e.value[a], kTolerance) << Errors::name(a);
    // EvalPatches likewise: the same samples as patch coordinates.
    std::vector<Osd::PatchCoord> coords(cpu.vertices.size());
    for (std::size_t k = 0; k < coords.size(); ++k) {
        const osd::TessellationSample& sample = cpu.pattern->vertices[k];
        const far::PtexRange range = far::ptexRange(table.GetPatch(sample.patch).param);
        coords[k].handle.patchIndex = sample.patch;
        coords[k].s = static_cast<float>(range.u0 + sample.s * range.size);
        coords[k].t = static_cast<float>(range.v0 + sample.t * range.size);
    }
    std::vector<vk::PointRecord> records(coords.size());
    evaluator.EvalPatches(coords.data(), static_cast<int>(coords.size()), records.data());
    double worst = 0.0;
    for (std::size_t k = 0; k < coords.size(); ++k)
        worst = std::max(worst, (vec(records[k].position) - vec(gpu.vertices[k].position)).norm() / diagonal);
    EXPECT_LE(worst, 1e-6);
}

// A renderer's tessellation (TessellateVertices: draw vertices in a buffer
// of the caller's, nothing read back by the evaluator) against
// osd::tessellatePerPoint on the same pattern: the adaptive pattern (grids and node
// corners) and the uniform one (grids and transition midpoints).
TEST(VulkanTessellation, DrawVerticesMatchTheCpu) {
    REQUIRE_VULKAN(ctx);
    for (const char* name : {"catmark_pyramid", "catmark_toroidal_tet"}) {
        const Built built = test::build(test::shape(name));
        const far::PatchTable& table = *built.table;
        const double diagonal = diagonalOf(built.mesh.positions);
        std::vector<std::shared_ptr<const osd::AdaptiveTessellationPattern>> patterns;
        for (const int faceSegments : {2, 8})
            patterns.push_back(std::make_shared<const osd::AdaptiveTessellationPattern>(
                osd::adaptiveTessellationPattern(table, faceSegments)));
        patterns.push_back(std::make_shared<const osd::AdaptiveTessellationPattern>(osd::uniformPattern(table, 5)));
        // Double on one shape only: each evaluator compiles its pipelines (seconds on lavapipe).
        const bool both = std::string(name) == "catmark_pyramid";
        for (const vk::Precision precision : {vk::Precision::Float, vk::Precision::Double}) {
            if (precision == vk::Precision::Double && !both) continue;
            vk::Evaluator evaluator(ctx, table, precision);
            evaluator.EvalStencils(built.mesh.positions);
            for (const auto& pattern : patterns) {
                const std::size_t count = pattern->pattern.vertices.size();
                vk::Buffer buffer(ctx, count * sizeof(vk::DrawVertex));
                std::memset(buffer.data(), 0xff, buffer.size());  // NaN wherever nothing is written
                evaluator.TessellateVertices(pattern, buffer);
                const auto* vertices = static_cast<const vk::DrawVertex*>(buffer.data());
                const osd::CpuTessellation cpu = osd::tessellatePerPoint(table, built.mesh.positions, osd::patternOf(pattern));
                double position = 0, normal = 0, mean = 0;
                int wrongPlace = 0;
                std::vector<Eigen::Vector3d> positions(count);
                for (std::size_t k = 0; k < count; ++k) {
                    const vk::DrawVertex& v = vertices[k];
                    const osd::TessellationSample& where = pattern->pattern.vertices[k];
                    const osd::Curvature& c = cpu.curvature[k];
                    positions[k] = vec(v.position);
                    position = std::max(position, (positions[k] - cpu.vertices[k].position).norm() / diagonal);
                    normal = std::max(normal, (vec(v.normal) - c.normal).norm());
                    const double scale = std::max({std::abs(c.kMax), std::abs(c.kMin), 1.0 / diagonal});
                    mean = std::max(mean, std::abs(v.mean - c.mean) / scale);
                    if (v.s != where.s || v.t != where.t ||
                        v.patchKind != static_cast<float>(static_cast<int>(table.GetPatch(where.patch).kind)))
                        ++wrongPlace;
                }
                const test::EdgeReport report = test::checkEdges(positions, pattern->pattern.indices, 1e-6 * diagonal);
                std::printf("[ %-20s ] %s, S = %d: %zu draw vertices, max error position %.1e, normal %.1e, H %.1e; "
                            "%d open edges\n",
                            name, vk::precisionName(precision), pattern->faceSegments, count, position, normal, mean,
                            report.open);
                EXPECT_EQ(wrongPlace, 0) << name;
                EXPECT_LE(position, kFloatTolerance[0]) << name;
                EXPECT_LE(normal, kFloatTolerance[3]) << name;
                EXPECT_LE(mean, kFloatCurvatureTolerance) << name;
                EXPECT_TRUE(report.closedManifold()) << name << " S = " << pattern->faceSegments;
            }
        }
    }
}

TEST(VulkanTessellation, ChunkedDrawVerticesLandInPlace) {
    // More draw vertices than one storage binding holds on lavapipe (128 MiB
    // = 2.8 M vertices): TessellateVertices binds ranges of the buffer; every
    // vertex must be written, at its place (its (s, t)), with the CPU's position.
    REQUIRE_VULKAN(ctx);
    const Built built = test::build(test::shape("catmark_cube"));
    const far::PatchTable& table = *built.table;
    const auto pattern = std::make_shared<const osd::AdaptiveTessellationPattern>(osd::uniformPattern(table, 180));
    const std::size_t count = pattern->pattern.vertices.size();  // 96 patches x 32400
    vk::Buffer buffer(ctx, count * sizeof(vk::DrawVertex));
    ASSERT_GT(buffer.size(), ctx->maxStorageBufferRange());
    std::memset(buffer.data(), 0xff, buffer.size());
    vk::Evaluator evaluator(ctx, table, vk::Precision::Float);
    evaluator.EvalStencils(built.mesh.positions);
    evaluator.TessellateVertices(pattern, buffer);
    const auto* vertices = static_cast<const vk::DrawVertex*>(buffer.data());
    const std::vector<Eigen::Vector3d> points = osd::controlPoints(table, built.mesh.positions);
    const double diagonal = diagonalOf(built.mesh.positions);
    int wrong = 0;
    double worst = 0;
    for (std::size_t k = 0; k < count; ++k) {
        const osd::TessellationSample& where = pattern->pattern.vertices[k];
        if (vertices[k].s != where.s || vertices[k].t != where.t || !std::isfinite(vertices[k].position[0])) ++wrong;
        if (k % 997 != 0) continue;
        const far::PtexRange range = far::ptexRange(table.GetPatch(where.patch).param);
        const osd::LimitSample sample =
            osd::evaluate(table, points, where.patch, range.u0 + where.s * range.size, range.v0 + where.t * range.size);
        worst = std::max(worst, (vec(vertices[k].position) - sample.position).norm() / diagonal);
    }
    EXPECT_EQ(wrong, 0);
    EXPECT_LE(worst, kFloatTolerance[0]);
}

// === Command line


TEST(VulkanCli, EvalBackendVulkanMatchesCpu) {
    REQUIRE_VULKAN(ctx);
    const std::string points = ::testing::TempDir() + "vulkan_points.txt";
    {
        FILE* file = std::fopen(points.c_str(), "w");
        ASSERT_TRUE(file);
        std::fprintf(file, "# face u v\n0 0.5 0.5\n3 0.1 0.9\n\n5 1 0\n");
        std::fclose(file);
    }
    const std::string mesh = std::string(OSDG2_MESH_DIR) + "/catmark_cube.obj";
    const test::ToolRun cpuRun = test::runTool("eval " + mesh + " --points " + points);
    const test::ToolRun vkRun = test::runTool("eval " + mesh + " --points " + points + " --backend vulkan");
    const std::string &cpu = cpuRun.output, &gpu = vkRun.output;
    ASSERT_EQ(cpuRun.exitCode, 0) << cpu;
    ASSERT_EQ(vkRun.exitCode, 0) << gpu;
    std::istringstream a(cpu), b(gpu);
    std::string lineA, lineB;
    int lines = 0;
    while (std::getline(a, lineA)) {
        ASSERT_TRUE(std::getline(b, lineB));
        std::istringstream fa(lineA), fb(lineB);
        std::vector<double> x, y;
        for (double value; fa >> value;) x.push_back(value);
        for (double value; fb >> value;) y.push_back(value);
        ASSERT_EQ(x.size(), 23u);
        ASSERT_EQ(y.size(), 23u);
        for (int c = 0; c < 23; ++c) EXPECT_NEAR(x[c], y[c], 1e-4 * (1 + std::abs(x[c]))) << "line " << lines << " field " << c;
        ++lines;
    }
    EXPECT_EQ(lines, 3);
    EXPECT_FALSE(std::getline(b, lineB));
}

TEST(VulkanCli, TessellatePlyAndObj) {
    REQUIRE_VULKAN(ctx);
    const std::string mesh = std::string(OSDG2_MESH_DIR) + "/catmark_pole8.obj";
    std::map<std::string, std::string> files;
    for (const char* backend : {"cpu", "vulkan"})
        for (const char* extension : {"ply", "obj"}) {
            const std::string out = ::testing::TempDir() + "tess_" + backend + "." + extension;
            const test::ToolRun log =
                test::runTool("tessellate " + mesh + " --level 4 --out " + out + " --backend " + backend);
            ASSERT_EQ(log.exitCode, 0) << log.output;
            std::FILE* file = std::fopen(out.c_str(), "rb");
            ASSERT_TRUE(file) << out;
            std::string bytes;
            char buffer[65536];
            for (std::size_t n; (n = std::fread(buffer, 1, sizeof buffer, file)) > 0;) bytes.append(buffer, n);
            std::fclose(file);
            files[std::string(backend) + "." + extension] = bytes;
        }
    // The pattern's counts: 224 patches x 16 grid vertices and 18 triangles,
    // plus 3 vertices and 3 triangles per transition edge.
    const Built built = test::build(test::shape("catmark_pole8"), test::keepTopology());
    const osd::TessellationPattern pattern = osd::tessellationPattern(*built.table, 4);
    const std::size_t numVertices = pattern.vertices.size(), numFaces = pattern.indices.size() / 3;
    EXPECT_GT(numVertices, 224u * 16u);
    const std::string& ply = files["vulkan.ply"];
    EXPECT_NE(ply.find("element vertex " + std::to_string(numVertices) + "\n"), std::string::npos);
    EXPECT_NE(ply.find("element face " + std::to_string(numFaces) + "\n"), std::string::npos);
    EXPECT_NE(ply.find("property float mean_curvature\n"), std::string::npos);
    EXPECT_EQ(files["cpu.ply"].size(), ply.size());
    const std::size_t header = ply.find("end_header\n") + 11;
    EXPECT_EQ(ply.size(), header + numVertices * 40 + numFaces * 13);
    // Same triangles; positions equal to float precision.
    EXPECT_EQ(files["cpu.ply"].substr(header + numVertices * 40), ply.substr(header + numVertices * 40));
    for (std::size_t v = 0; v < numVertices; ++v) {
        float a[3], b[3];
        std::memcpy(a, files["cpu.ply"].data() + header + 40 * v, sizeof a);
        std::memcpy(b, ply.data() + header + 40 * v, sizeof b);
        for (int c = 0; c < 3; ++c) ASSERT_NEAR(a[c], b[c], 1e-6) << "vertex " << v;
    }
    const std::string& obj = files["vulkan.obj"];
    std::size_t faces = 0;
    for (std::size_t at = obj.find("\nf "); at != std::string::npos; at = obj.find("\nf ", at + 1)) ++faces;
    EXPECT_EQ(faces, numFaces);
}

TEST(VulkanCli, NoDeviceExits3WithOneLine) {
    // A loader with no driver: a one-line error, exit 3, no crash.
    const std::string points = ::testing::TempDir() + "vulkan_points1.txt";
    {
        FILE* file = std::fopen(points.c_str(), "w");
        ASSERT_TRUE(file);
        std::fprintf(file, "0 0.5 0.5\n");
        std::fclose(file);
    }
    const test::ToolRun run =
        test::runCommand("VK_ICD_FILENAMES=/nonexistent/icd.json VK_DRIVER_FILES=/nonexistent/icd.json " +
                         std::string(OSDG2_BINARY) + " eval " + OSDG2_MESH_DIR + "/catmark_cube.obj --points " + points +
                         " --backend vulkan");
    const std::string& output = run.output;
    EXPECT_EQ(run.exitCode, 3) << output;
    EXPECT_EQ(std::count(output.begin(), output.end(), '\n'), 1) << output;
    EXPECT_NE(output.find("osdg2 eval: vulkan:"), std::string::npos) << output;
}

}  // namespace
