// The batched and threaded CPU evaluators against the scalar reference
// (osd::CpuEvaluator in double): SimdEvaluator to 1e-12 (double) and 1e-6
// (float) of the model size, with a moved control point as the negative
// control;
// OmpEvaluator and TbbEvaluator equal to one thread bit for bit, with a point
// left out as the negative control.
#include "built.h"
#include "osdg2/far/patch_table.h"
#include "osdg2/osd/cpu_evaluator.h"
#include "osdg2/osd/omp_evaluator.h"
#include "osdg2/osd/simd_evaluator.h"
#include "osdg2/osd/tbb_evaluator.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <limits>
#include <map>
#include <random>
#include <string>

using namespace osdg2;

namespace {

namespace Osd = OpenSubdiv::Osd;
using test::Built;

// Bishop: biseptic caps, non-quad faces (sub-face derivative scale); car:
// boundary and crease patches (OpenSubdiv's boundary rule); val2_interior:
// Gregory fallbacks beside biseptic caps.
const char* const kShapes[] = {"catmark_bishop", "catmark_car", "catmark_val2_interior"};

const Built& built(const std::string& name) {
    static std::map<std::string, Built> cache;
    auto found = cache.find(name);
    if (found == cache.end()) found = cache.emplace(name, test::build(test::shape(name))).first;
    return found->second;
}

// Random points, plus the corners and edge midpoints of each patch's domain
// (exactly 0 and 1 in (s, t)), on every biseptic, Gregory and boundary
// patch and on about 8000 of the other regular ones; shuffled so that the
// kinds mix in every batch.
std::vector<Osd::PatchCoord> pointsOn(const far::PatchTable& table, int perPatch) {
    std::mt19937 random(17);
    std::uniform_real_distribution<float> unit(0.0f, 1.0f);
    std::vector<Osd::PatchCoord> coords;
    const int stride = std::max(1, table.GetNumPatchesTotal() / 8000);
    for (int p = 0; p < table.GetNumPatchesTotal(); ++p) {
        const far::PatchTable::Patch& patch = table.GetPatch(p);
        if (patch.kind == far::PatchKind::Regular && !patch.param.GetBoundary() && p % stride != 0) continue;
        const OpenSubdiv::Far::PatchParam& param = patch.param;
        const auto add = [&](float s, float t) {
            float u = s, v = t;
            param.Unnormalize(u, v);
            Osd::PatchCoord coord;
            coord.handle.patchIndex = p;
            coord.s = u;
            coord.t = v;
            coords.push_back(coord);
        };
        for (const float s : {0.0f, 0.5f, 1.0f})
            for (const float t : {0.0f, 0.5f, 1.0f}) add(s, t);
        for (int k = 0; k < perPatch; ++k) add(unit(random), unit(random));
    }
    std::shuffle(coords.begin(), coords.end(), random);
    return coords;
}

template <class REAL>
std::vector<REAL> controlPointsOf(const Built& b) {
    std::vector<REAL> base;
    for (const Eigen::Vector3d& p : b.mesh.positions)
        for (int c = 0; c < 3; ++c) base.push_back(static_cast<REAL>(p[c]));
    std::vector<REAL> points(3 * static_cast<std::size_t>(b.table->GetNumControlPoints()));
    const Osd::BufferDescriptor desc(0, 3, 3);
    osd::CpuEvaluator::EvalStencils<REAL>(base.data(), desc, points.data(), desc, b.table->GetControlPointStencilTable());
    return points;
}

// The six outputs of one evaluation, NaN where nothing was written.
template <class REAL>
struct Outputs {
    std::vector<REAL> values[6];
    explicit Outputs(std::size_t n) {
        for (auto& v : values) v.assign(3 * n, std::numeric_limits<REAL>::quiet_NaN());
    }
};

enum class Asked { Position, First, Second };

template <class Evaluator, class REAL>
bool evaluateWith(const std::vector<REAL>& points, const std::vector<Osd::PatchCoord>& coords,
                  const far::PatchTable& table, Asked asked, Outputs<REAL>& out, int count = -1) {
    const Osd::BufferDescriptor desc(0, 3, 3), none;
    REAL* o[6];
    for (int k = 0; k < 6; ++k) {
        const bool wanted = k == 0 || (k < 3 ? asked != Asked::Position : asked == Asked::Second);
        o[k] = wanted ? out.values[k].data() : nullptr;
    }
    const auto d = [&](int k) { return o[k] ? desc : none; };
    return Evaluator::template EvalPatches<REAL>(points.data(), desc, o[0], d(0), o[1], d(1), o[2], d(2), o[3], d(3),
                                                 o[4], d(4), o[5], d(5),
                                                 count < 0 ? static_cast<int>(coords.size()) : count, coords.data(),
                                                 table);
}

// Largest |a - b| of every output over its scale: the model size (bounding
// box diagonal) times the sum of the absolute basis weights of that output
// at that point (the derivatives' with respect to ptex u, v), the size that
// rounding in either evaluator is relative to. NaN (a point not written)
// counts as infinite.
template <class REAL>
double largestGap(const Outputs<double>& a, const Outputs<REAL>& b, const std::vector<Osd::PatchCoord>& coords,
                  const far::PatchTable& table, double diagonal) {
    double worst = 0;
    double weights[6][64];
    for (std::size_t i = 0; i < coords.size(); ++i) {
        const int patch = coords[i].handle.patchIndex;
        table.EvaluateBasis<double>(patch, coords[i].s, coords[i].t, weights[0], weights[1], weights[2], weights[3],
                                    weights[4], weights[5]);
        for (int k = 0; k < 6; ++k) {
            double sum = 0;
            for (int w = 0; w < table.GetPatch(patch).numControlPoints; ++w) sum += std::abs(weights[k][w]);
            for (int c = 0; c < 3; ++c) {
                const double x = a.values[k][3 * i + c], y = b.values[k][3 * i + c];
                if (std::isnan(x) != std::isnan(y)) return std::numeric_limits<double>::infinity();
                if (!std::isnan(x)) worst = std::max(worst, std::abs(x - y) / (diagonal * sum));
            }
        }
    }
    return worst;
}

template <class REAL>
bool sameBits(const Outputs<REAL>& a, const Outputs<REAL>& b) {
    for (int k = 0; k < 6; ++k)
        if (a.values[k].size() != b.values[k].size() ||
            std::memcmp(a.values[k].data(), b.values[k].data(), a.values[k].size() * sizeof(REAL)) != 0)
            return false;
    return true;
}

// SimdEvaluator in REAL against CpuEvaluator in double on the same control
// points (those of the double stencils, rounded to REAL): the gap is the
// batched evaluation's own rounding.
template <class REAL>
void checkSimdAgainstScalar(double tolerance, double displacement) {
    int allKinds[3] = {0, 0, 0}, allBoundary = 0;
    for (const char* name : kShapes) {
        const Built& b = built(name);
        const far::PatchTable& table = *b.table;
        const double diagonal = test::diagonalOf(b.mesh.positions);
        const std::vector<Osd::PatchCoord> coords = pointsOn(table, 4);
        const std::vector<double> exact = controlPointsOf<double>(b);
        const std::vector<REAL> points(exact.begin(), exact.end());
        const std::vector<double> rounded(points.begin(), points.end());
        int kinds[3] = {0, 0, 0}, boundary = 0;
        for (const Osd::PatchCoord& coord : coords) {
            const far::PatchTable::Patch& patch = table.GetPatch(coord.handle.patchIndex);
            ++kinds[static_cast<int>(patch.kind)];
            if (patch.kind == far::PatchKind::Regular && patch.param.GetBoundary()) ++boundary;
        }
        for (int k = 0; k < 3; ++k) allKinds[k] += kinds[k];
        allBoundary += boundary;
        for (const Asked asked : {Asked::Position, Asked::First, Asked::Second}) {
            Outputs<double> reference(coords.size());
            Outputs<REAL> simd(coords.size());
            ASSERT_TRUE(evaluateWith<osd::CpuEvaluator>(rounded, coords, table, asked, reference));
            ASSERT_TRUE(evaluateWith<osd::SimdEvaluator>(points, coords, table, asked, simd));
            const double gap = largestGap(reference, simd, coords, table, diagonal);
            std::printf("[ %-16s ] %s, %zu points (%d regular, %d of them on boundary patches, %d biseptic, %d "
                        "Gregory), outputs %d: |SIMD - scalar double| <= %.2e of the model size times the weights\n",
                        name, sizeof(REAL) == 4 ? "float" : "double", coords.size(), kinds[0], boundary, kinds[1],
                        kinds[2], 1 + 2 * (asked != Asked::Position) + 3 * (asked == Asked::Second), gap);
            EXPECT_LE(gap, tolerance) << name;
        }

        // Negative control: one control point of the first point's patch
        // moved by `displacement` of the model size must show.
        std::vector<REAL> moved = points;
        const far::PatchTable::Patch& patch = table.GetPatch(coords.front().handle.patchIndex);
        const int index = table.GetPatchControlPoints()[patch.firstControlPoint + 5];
        moved[3 * static_cast<std::size_t>(index)] += static_cast<REAL>(displacement * diagonal);
        Outputs<double> reference(coords.size());
        Outputs<REAL> simd(coords.size());
        ASSERT_TRUE(evaluateWith<osd::CpuEvaluator>(rounded, coords, table, Asked::Second, reference));
        ASSERT_TRUE(evaluateWith<osd::SimdEvaluator>(moved, coords, table, Asked::Second, simd));
        const double controlGap = largestGap(reference, simd, coords, table, diagonal);
        std::printf("[ %-16s ] negative control, a control point moved by %.0e of the model size: %.2e\n", name,
                    displacement, controlGap);
        EXPECT_GT(controlGap, tolerance) << name;
    }
    // Every kind and OpenSubdiv's boundary rule were exercised.
    EXPECT_GT(allKinds[0], 0);
    EXPECT_GT(allKinds[1], 0) << "no biseptic patch";
    EXPECT_GT(allKinds[2], 0) << "no Gregory patch";
    EXPECT_GT(allBoundary, 0) << "no regular boundary patch";
}

}  // namespace

TEST(SimdEvaluator, MatchesTheScalarReferenceInDouble) { checkSimdAgainstScalar<double>(1e-12, 1e-10); }

TEST(SimdEvaluator, MatchesTheScalarReferenceInFloat) { checkSimdAgainstScalar<float>(1e-6, 1e-5); }

TEST(SimdEvaluator, OtherLengthsAndBadInput) {
    const Built& b = built("catmark_car");
    const far::PatchTable& table = *b.table;
    std::vector<Osd::PatchCoord> coords = pointsOn(table, 0);
    coords.resize(2000);
    // Four components (x, y, z, w = 1) take the scalar path: identical results.
    const std::vector<double> points3 = controlPointsOf<double>(b);
    std::vector<double> points4;
    for (std::size_t i = 0; i < points3.size(); i += 3) points4.insert(points4.end(), {points3[i], points3[i + 1], points3[i + 2], 1.0});
    const Osd::BufferDescriptor desc4(0, 4, 4), none;
    std::vector<double> reference(4 * coords.size()), simd(4 * coords.size());
    ASSERT_TRUE(osd::CpuEvaluator::EvalPatches<double>(points4.data(), desc4, reference.data(), desc4, nullptr, none,
                                                       nullptr, none, nullptr, none, nullptr, none, nullptr, none,
                                                       static_cast<int>(coords.size()), coords.data(), table));
    ASSERT_TRUE(osd::SimdEvaluator::EvalPatches<double>(points4.data(), desc4, simd.data(), desc4, nullptr, none,
                                                        nullptr, none, nullptr, none, nullptr, none, nullptr, none,
                                                        static_cast<int>(coords.size()), coords.data(), table));
    EXPECT_EQ(reference, simd);
    // Mismatched descriptors and a patch index outside the table.
    const Osd::BufferDescriptor desc3(0, 3, 3);
    EXPECT_FALSE(osd::SimdEvaluator::EvalPatches<double>(points3.data(), desc3, simd.data(), desc4, nullptr, none,
                                                         nullptr, none, nullptr, none, nullptr, none, nullptr, none,
                                                         static_cast<int>(coords.size()), coords.data(), table));
    coords[1000].handle.patchIndex = table.GetNumPatchesTotal();
    for (const bool threaded : {false, true}) {
        const auto eval = threaded ? osd::OmpEvaluator::EvalPatches<double> : osd::SimdEvaluator::EvalPatches<double>;
        EXPECT_FALSE(eval(points3.data(), desc3, simd.data(), desc3, nullptr, none, nullptr, none, nullptr, none,
                          nullptr, none, nullptr, none, static_cast<int>(coords.size()), coords.data(), table));
    }
}

template <class REAL>
void checkThreads() {
    const Built& b = built("catmark_bishop");
    const far::PatchTable& table = *b.table;
    const std::vector<Osd::PatchCoord> coords = pointsOn(table, 8);
    const std::vector<REAL> points = controlPointsOf<REAL>(b);
    Outputs<REAL> one(coords.size());
    ASSERT_TRUE(evaluateWith<osd::SimdEvaluator>(points, coords, table, Asked::Second, one));
    for (const int threads : {2, 3}) {
        osd::OmpEvaluator::SetNumThreads(threads);
        osd::TbbEvaluator::SetNumThreads(threads);
        ASSERT_EQ(osd::OmpEvaluator::GetNumThreads(), threads);
        ASSERT_EQ(osd::TbbEvaluator::GetNumThreads(), threads);
        Outputs<REAL> omp(coords.size()), tbb(coords.size());
        ASSERT_TRUE(evaluateWith<osd::OmpEvaluator>(points, coords, table, Asked::Second, omp));
        ASSERT_TRUE(evaluateWith<osd::TbbEvaluator>(points, coords, table, Asked::Second, tbb));
        EXPECT_TRUE(sameBits(one, omp)) << threads << " OpenMP threads";
        EXPECT_TRUE(sameBits(one, tbb)) << threads << " oneTBB threads";

        // Stencils: each row as CpuEvaluator sums it.
        std::vector<REAL> base;
        for (const Eigen::Vector3d& p : b.mesh.positions)
            for (int c = 0; c < 3; ++c) base.push_back(static_cast<REAL>(p[c]));
        const Osd::BufferDescriptor desc(0, 3, 3);
        const far::StencilTable& stencils = table.GetControlPointStencilTable();
        std::vector<REAL> serial(points.size()), ompPoints(points.size()), tbbPoints(points.size());
        ASSERT_TRUE(osd::CpuEvaluator::EvalStencils<REAL>(base.data(), desc, serial.data(), desc, stencils));
        ASSERT_TRUE(osd::OmpEvaluator::EvalStencils<REAL>(base.data(), desc, ompPoints.data(), desc, stencils));
        ASSERT_TRUE(osd::TbbEvaluator::EvalStencils<REAL>(base.data(), desc, tbbPoints.data(), desc, stencils));
        EXPECT_EQ(serial, ompPoints);
        EXPECT_EQ(serial, tbbPoints);

        // Negative control: the same comparison sees a point left out.
        Outputs<REAL> partial(coords.size());
        ASSERT_TRUE(evaluateWith<osd::OmpEvaluator>(points, coords, table, Asked::Second, partial,
                                                    static_cast<int>(coords.size()) - 1));
        EXPECT_FALSE(sameBits(one, partial));
    }
    osd::OmpEvaluator::SetNumThreads(0);
    osd::TbbEvaluator::SetNumThreads(0);
    std::printf("%zu points, %s: OpenMP and oneTBB with 2 and 3 threads equal one thread bit for bit\n", coords.size(),
                sizeof(REAL) == 4 ? "float" : "double");
}

TEST(ThreadedEvaluators, EqualOneThreadBitForBitInFloat) { checkThreads<float>(); }

TEST(ThreadedEvaluators, EqualOneThreadBitForBitInDouble) { checkThreads<double>(); }
