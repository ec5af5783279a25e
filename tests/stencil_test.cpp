// Properties of the cap stencil tables (issues 2 and 6): G2 by the
// parametrization-independent curvature-tensor test with negative controls,
// exact reproduction of the regular case, affine invariance, rotation, the
// limit conditions of fair-limit, diagnostics and caching.
#include "osdg2/stencil/bernstein.h"
#include "osdg2/stencil/cap_stencil.h"
#include "osdg2/stencil/continuity.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <limits>
#include <regex>
#include <thread>

using namespace osdg2::stencil;

namespace {

const std::vector<int>& testedValences() {
    static const std::vector<int> valences = {3, 4, 5, 6, 7, 8, 9, 10, 11, 12, 13, 14, 15, 16, 24, 32, 64};
    return valences;
}

constexpr double kCurvatureTolerance = 1e-9;
constexpr double kNormalTolerance = 1e-9;
constexpr unsigned kSeeds = 3;

ContinuityReport worstOverSeeds(const CapStencil& table, double jitter = 0.1) {
    ContinuityReport worst;
    for (unsigned seed = 1; seed <= kSeeds; ++seed) {
        const ThreeRing ring = randomThreeRing(table.valence, seed, jitter);
        const ContinuityReport r = measureCapContinuity(applyCapStencil(table, ring.twoRing()), table.degree, ring);
        worst.internalPosition = std::max(worst.internalPosition, r.internalPosition);
        worst.externalPosition = std::max(worst.externalPosition, r.externalPosition);
        worst.internalNormalAngle = std::max(worst.internalNormalAngle, r.internalNormalAngle);
        worst.externalNormalAngle = std::max(worst.externalNormalAngle, r.externalNormalAngle);
        worst.vertexNormalAngle = std::max(worst.vertexNormalAngle, r.vertexNormalAngle);
        worst.internalCurvatureGap = std::max(worst.internalCurvatureGap, r.internalCurvatureGap);
        worst.externalCurvatureGap = std::max(worst.externalCurvatureGap, r.externalCurvatureGap);
        worst.vertexCurvatureGap = std::max(worst.vertexCurvatureGap, r.vertexCurvatureGap);
    }
    return worst;
}

class BisepticVariant : public ::testing::TestWithParam<Variant> {};

// === G2 of the caps, with negative controls

TEST_P(BisepticVariant, IsCurvatureContinuousOnRandomRings) {
    double worstCurvature = 0.0, worstAngle = 0.0;
    for (int n : testedValences()) {
        const CapStencil& table = *capStencil(n, GetParam());
        const ContinuityReport r = worstOverSeeds(table);
        SCOPED_TRACE("valence " + std::to_string(n));
        EXPECT_LE(r.internalPosition, 1e-12);
        EXPECT_LE(r.externalPosition, 1e-12);
        EXPECT_LE(r.internalNormalAngle, kNormalTolerance);
        EXPECT_LE(r.externalNormalAngle, kNormalTolerance);
        EXPECT_LE(r.vertexNormalAngle, kNormalTolerance);
        EXPECT_LE(r.internalCurvatureGap, kCurvatureTolerance);
        EXPECT_LE(r.externalCurvatureGap, kCurvatureTolerance);
        EXPECT_LE(r.vertexCurvatureGap, kCurvatureTolerance);
        std::printf("[ %s n=%2d ] curvature gap internal %.2e external %.2e centre %.2e; normal angle %.2e\n",
                    variantName(GetParam()), n, r.internalCurvatureGap, r.externalCurvatureGap,
                    r.vertexCurvatureGap, r.maxNormalAngle());
        worstCurvature = std::max(worstCurvature, r.maxCurvatureGap());
        worstAngle = std::max(worstAngle, r.maxNormalAngle());
    }
    std::printf("[ %s ] worst over n: curvature gap %.2e, normal angle %.2e rad\n", variantName(GetParam()),
                worstCurvature, worstAngle);
}

TEST_P(BisepticVariant, OnePerturbedWeightFailsTheSameTest) {
    for (int n : testedValences()) {
        CapStencil perturbed = *capStencil(n, GetParam());
        // c_31 lies in the second row along the internal edge v = 0: it
        // enters G^v and G^vv there (Section 5), so G2 must break.
        perturbed.weights(3 * 8 + 1, ringColumn(n, 0, 1, 1)) += 1e-6;
        const ContinuityReport r = worstOverSeeds(perturbed);
        SCOPED_TRACE("valence " + std::to_string(n));
        EXPECT_GT(r.internalCurvatureGap, 10 * kCurvatureTolerance);
    }
}

INSTANTIATE_TEST_SUITE_P(Variants, BisepticVariant,
                         ::testing::Values(Variant::Loop04, Variant::Fair, Variant::FairLimit),
                         [](const auto& parameter) {
                             std::string name = variantName(parameter.param);
                             for (char& c : name)
                                 if (c == '-') c = '_';
                             return name;
                         });

TEST(ProxyPatches, AreC2OutsideButNotG1Inside) {
    for (int n : testedValences()) {
        if (n == 4) continue;  // at n = 4 the proxies are the regular B-spline patches
        const ContinuityReport r = worstOverSeeds(*capStencil(n, Variant::Proxy));
        SCOPED_TRACE("valence " + std::to_string(n));
        EXPECT_LE(r.internalPosition, 1e-12);          // C0 with each other
        EXPECT_GT(r.internalNormalAngle, 1e-4);        // not even G1 on internal edges
        EXPECT_GT(r.internalCurvatureGap, 1e-3);
        EXPECT_LE(r.externalCurvatureGap, kCurvatureTolerance);  // C2 with the network
        EXPECT_LE(r.externalNormalAngle, kNormalTolerance);
    }
}

// === The regular case

TEST(CapStencil, ValenceFourReproducesTheBicubicBSplinePatches) {
    for (Variant variant : {Variant::Loop04, Variant::Fair, Variant::FairLimit, Variant::Proxy}) {
        const CapStencil& table = *capStencil(4, variant);
        for (unsigned seed = 1; seed <= kSeeds; ++seed) {
            const ThreeRing ring = randomThreeRing(4, seed);
            const auto patches = applyCapStencil(table, ring.twoRing());
            for (int k = 0; k < 4; ++k) {
                // At n = 4 the 2-ring is a regular grid around face (0,0).
                std::vector<Eigen::Vector3d> bicubic = ring.surroundingPatch(k, 0, 0);
                for (int degree = 3; degree < table.degree; ++degree) {
                    std::vector<Eigen::Vector3d> raised;
                    const int size = degree + 1;
                    std::vector<std::vector<Eigen::Vector3d>> rows(size);
                    for (int i = 0; i < size; ++i) {
                        std::vector<Eigen::Vector3d> row(bicubic.begin() + i * size, bicubic.begin() + (i + 1) * size);
                        rows[i] = elevateDegree(row);
                    }
                    std::vector<std::vector<Eigen::Vector3d>> columns(size + 1);
                    for (int j = 0; j <= size; ++j) {
                        std::vector<Eigen::Vector3d> column;
                        for (int i = 0; i < size; ++i) column.push_back(rows[i][j]);
                        columns[j] = elevateDegree(column);
                    }
                    for (int i = 0; i <= size; ++i)
                        for (int j = 0; j <= size; ++j) raised.push_back(columns[j][i]);
                    bicubic = raised;
                }
                double error = 0.0;
                for (std::size_t p = 0; p < bicubic.size(); ++p)
                    error = std::max(error, (bicubic[p] - patches[k][p]).norm());
                EXPECT_LE(error, 1e-12) << variantName(variant) << " sector " << k;
            }
        }
    }
}

// === Affine invariance, rotation, diagnostics

TEST(CapStencil, EveryRowSumsToOne) {
    std::vector<int> valences;
    for (int n = kMinValence; n <= 64; ++n) valences.push_back(n);
    valences.push_back(kMaxValence);
    for (Variant variant : {Variant::Loop04, Variant::Fair, Variant::FairLimit, Variant::Proxy}) {
        for (int n : valences) {
            const CapStencil& table = *capStencil(n, variant);
            ASSERT_EQ(table.weights.cols(), 6 * n + 1);
            ASSERT_EQ(table.weights.rows(), table.pointsPerPatch());
            // To the rounding of one weight (the sum taken in long double):
            // row sums off by 1e-14 moved the bishop's caps by 2e-14 and
            // their curvature by 1e-6 of 1/D.
            double error = 0.0;
            for (int row = 0; row < table.weights.rows(); ++row) {
                long double sum = 0.0L;
                for (int column = 0; column < table.weights.cols(); ++column) sum += table.weights(row, column);
                error = std::max(error, static_cast<double>(std::abs(sum - 1.0L)));
            }
            EXPECT_LE(error, 2.5e-16) << variantName(variant) << " n=" << n;
        }
    }
}

TEST(CapStencil, RotatingTheRingLabelsRotatesThePatches) {
    for (int n : {3, 5, 8}) {
        const CapStencil& table = *capStencil(n, Variant::FairLimit);
        const ThreeRing ring = randomThreeRing(n, 7);
        const std::vector<Eigen::Vector3d> points = ring.twoRing();
        std::vector<Eigen::Vector3d> rotated(points.size());
        rotated[0] = points[0];
        for (int k = 0; k < n; ++k)
            for (int m = 0; m < 6; ++m) rotated[1 + 6 * k + m] = points[1 + 6 * ((k + 1) % n) + m];
        const auto original = applyCapStencil(table, points);
        const auto turned = applyCapStencil(table, rotated);
        for (int k = 0; k < n; ++k)
            for (std::size_t p = 0; p < original[k].size(); ++p)
                EXPECT_LE((turned[k][p] - original[(k + 1) % n][p]).norm(), 1e-14);
    }
}

// A mode's system determines its solution. Loop04: the kept rows have full
// column rank. Fair variants: the rows leave a null space (rank + dof =
// unknowns, the constraint set ending "min E4 over K dof") on which the
// energy is positive definite (a finite, bounded condition number), so the
// minimizer is unique. Consistent: the constraints hold at the solution.
bool determined(const ModeDiagnostics& mode, Variant variant) {
    if (!(mode.residual <= 1e-11 && std::isfinite(mode.conditionNumber) && mode.conditionNumber <= 1e5)) return false;
    if (mode.rank <= 0 || mode.rank > mode.rows) return false;
    if (variant == Variant::Loop04) return mode.rank == mode.unknowns;
    std::smatch match;
    static const std::regex dof("min E4 over ([0-9]+) dof$");
    if (!std::regex_search(mode.constraintSet, match, dof)) return false;
    return mode.rank + std::stoi(match[1]) == mode.unknowns;
}

TEST(CapStencil, EveryModeSystemIsFullRankAndConsistent) {
    int modes = 0, controlsCaught = 0;
    for (Variant variant : {Variant::Loop04, Variant::Fair, Variant::FairLimit}) {
        for (int n = kMinValence; n <= 64; ++n) {
            const CapStencil& table = *capStencil(n, variant);
            ASSERT_EQ(static_cast<int>(table.modes.size()), n / 2 + 1);
            for (const ModeDiagnostics& mode : table.modes) {
                SCOPED_TRACE(std::string(variantName(variant)) + " n=" + std::to_string(n) +
                             " l=" + std::to_string(mode.mode) + " " + mode.constraintSet);
                EXPECT_TRUE(determined(mode, variant)) << "rank " << mode.rank << " of " << mode.rows << " rows, "
                                                       << mode.unknowns << " unknowns, residual " << mode.residual
                                                       << ", condition " << mode.conditionNumber;
                ++modes;
                // Negative controls: one dependent row (rank one short), an
                // inconsistent system, a singular energy.
                ModeDiagnostics deficient = mode, inconsistent = mode, singular = mode;
                --deficient.rank;
                inconsistent.residual = 1e-6;
                singular.conditionNumber = std::numeric_limits<double>::infinity();
                controlsCaught += !determined(deficient, variant) && !determined(inconsistent, variant) &&
                                  !determined(singular, variant);
            }
        }
    }
    EXPECT_EQ(controlsCaught, modes);
}

TEST(CapStencil, RejectsValencesOutsideTheRange) {
    EXPECT_THROW(computeCapStencil(2, Variant::Loop04), std::invalid_argument);
    EXPECT_THROW(computeCapStencil(kMaxValence + 1, Variant::FairLimit), std::invalid_argument);
}

TEST(CapStencil, CacheIsSharedAcrossThreads) {
    std::vector<std::shared_ptr<const CapStencil>> seen(4);
    std::vector<std::thread> threads;
    for (int t = 0; t < 4; ++t) threads.emplace_back([t, &seen] { seen[t] = capStencil(23, Variant::Fair); });
    for (auto& thread : threads) thread.join();
    for (int t = 1; t < 4; ++t) EXPECT_EQ(seen[t].get(), seen[0].get());
    EXPECT_EQ(seen[0]->valence, 23);
}

// === fair-limit: the Catmull-Clark limit point and tangent plane

// Limit tangents from the closed-form masks (Halstead, Kass, DeRose 1993),
// independent of the eigenvector code in the library: e_k = a^k_10 and the
// face point between e_k and e_(k+1), a^(k+1)_11.
Eigen::Vector3d limitNormal(int n, const std::vector<Eigen::Vector3d>& ring) {
    const double a = 1.0 + std::cos(2 * M_PI / n) + std::cos(M_PI / n) * std::sqrt(2.0 * (9.0 + std::cos(2 * M_PI / n)));
    Eigen::Vector3d t1 = Eigen::Vector3d::Zero(), t2 = Eigen::Vector3d::Zero();
    for (int k = 0; k < n; ++k) {
        const Eigen::Vector3d& edge = ring[ringColumn(n, k, 1, 0)];
        const Eigen::Vector3d& face = ring[ringColumn(n, k + 1, 1, 1)];
        const double c0 = std::cos(2 * M_PI * k / n), c1 = std::cos(2 * M_PI * (k + 1) / n);
        const double s0 = std::sin(2 * M_PI * k / n), s1 = std::sin(2 * M_PI * (k + 1) / n);
        t1 += a * c0 * edge + (c0 + c1) * face;
        t2 += a * s0 * edge + (s0 + s1) * face;
    }
    return t1.cross(t2).normalized();
}

TEST(FairLimit, CommonPointAndNormalAreTheCatmullClarkLimit) {
    for (int n : testedValences()) {
        const CapStencil& table = *capStencil(n, Variant::FairLimit);
        for (unsigned seed = 1; seed <= kSeeds; ++seed) {
            const ThreeRing ring = randomThreeRing(n, seed);
            const std::vector<Eigen::Vector3d> points = ring.twoRing();
            const auto patches = applyCapStencil(table, points);
            const SurfaceDerivatives corner = evaluateBezierPatch(patches[0], 7, 7, 0.0, 0.0);
            const Eigen::Vector3d normal = curvatureTensor(corner).normal;
            const Eigen::Vector3d expected = limitNormal(n, points);
            const double angle = std::atan2(normal.cross(expected).norm(), std::abs(normal.dot(expected)));
            SCOPED_TRACE("valence " + std::to_string(n));
            EXPECT_LE((corner.position - limitPoint(n, points)).norm(), 1e-12);
            EXPECT_LE(angle, 1e-10);
        }
    }
}

TEST(FairLimit, NegativeControlLoop04MissesTheLimitPoint) {
    for (int n : {3, 5, 6}) {
        const ThreeRing ring = randomThreeRing(n, 1);
        const auto points = ring.twoRing();
        const auto patches = applyCapStencil(*capStencil(n, Variant::Loop04), points);
        EXPECT_GT((patches[0][0] - limitPoint(n, points)).norm(), 1e-6);
    }
}

}  // namespace
