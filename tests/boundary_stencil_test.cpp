// Properties of the boundary and crease cap stencils (issue 12, part 2): G2 by
// the curvature-tensor test with negative controls, the boundary curve (the
// degree-elevated uniform cubic B-spline, bitwise equal on both sides of a
// crease), the regular case k = 2, affine rows, diagnostics, the cache, the
// Catmull-Clark limit tangent plane against OpenSubdiv's, and the distance of
// fair and fair-limit caps to the limit surface.
#include "osdg2/far/mesh.h"
#include "osdg2/osd/fairness.h"
#include "osdg2/stencil/boundary_cap_stencil.h"
#include "osdg2/stencil/boundary_continuity.h"

#include <opensubdiv/far/primvarRefiner.h>

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <thread>

using namespace osdg2;
using namespace osdg2::stencil;

namespace {

constexpr double kCurvatureTolerance = 1e-9;
constexpr double kNormalTolerance = 1e-9;
constexpr unsigned kSeeds = 3;

std::vector<int> testedFaces() { return {3, 4, 5, 6, 7, 8, 12}; }

BoundaryContinuityReport worstOverSeeds(const BoundaryCapStencil& table) {
    BoundaryContinuityReport worst;
    for (unsigned seed = 1; seed <= kSeeds; ++seed) {
        const BoundaryThreeRing ring = randomBoundaryThreeRing(table.faces, seed);
        const BoundaryContinuityReport r =
            measureBoundaryCapContinuity(applyBoundaryCapStencil(table, ring.twoRing()), table.degree, ring);
        worst.internalPosition = std::max(worst.internalPosition, r.internalPosition);
        worst.externalPosition = std::max(worst.externalPosition, r.externalPosition);
        worst.internalNormalAngle = std::max(worst.internalNormalAngle, r.internalNormalAngle);
        worst.externalNormalAngle = std::max(worst.externalNormalAngle, r.externalNormalAngle);
        worst.vertexNormalAngle = std::max(worst.vertexNormalAngle, r.vertexNormalAngle);
        worst.internalCurvatureGap = std::max(worst.internalCurvatureGap, r.internalCurvatureGap);
        worst.externalCurvatureGap = std::max(worst.externalCurvatureGap, r.externalCurvatureGap);
        worst.vertexCurvatureGap = std::max(worst.vertexCurvatureGap, r.vertexCurvatureGap);
        worst.commonPointOffset = std::max(worst.commonPointOffset, r.commonPointOffset);
        worst.boundaryCurveError = std::max(worst.boundaryCurveError, r.boundaryCurveError);
    }
    return worst;
}

std::string nameOf(Variant variant) {
    std::string name = variantName(variant);
    for (char& c : name)
        if (c == '-') c = '_';
    return name;
}

class BoundaryVariant : public ::testing::TestWithParam<Variant> {};

// === G2, with negative controls

TEST_P(BoundaryVariant, IsCurvatureContinuousOnJitteredFans) {
    double worst = 0.0;
    for (int k : testedFaces()) {
        const BoundaryCapStencil& table = *boundaryCapStencil(k, GetParam());
        const BoundaryContinuityReport r = worstOverSeeds(table);
        SCOPED_TRACE("faces " + std::to_string(k));
        EXPECT_LE(r.internalPosition, 1e-12);
        EXPECT_LE(r.externalPosition, 1e-12);
        EXPECT_LE(r.internalNormalAngle, kNormalTolerance);
        EXPECT_LE(r.externalNormalAngle, kNormalTolerance);
        EXPECT_LE(r.vertexNormalAngle, kNormalTolerance);
        EXPECT_LE(r.internalCurvatureGap, kCurvatureTolerance);
        EXPECT_LE(r.externalCurvatureGap, kCurvatureTolerance);
        EXPECT_LE(r.vertexCurvatureGap, kCurvatureTolerance);
        std::printf("[ %s k=%2d ] curvature gap internal %.2e outer %.2e vertex %.2e; normal angle %.2e; "
                    "boundary curve %.1e\n",
                    variantName(GetParam()), k, r.internalCurvatureGap, r.externalCurvatureGap,
                    r.vertexCurvatureGap, r.maxNormalAngle(), r.boundaryCurveError);
        worst = std::max(worst, r.maxCurvatureGap());
    }
    std::printf("[ %s ] worst curvature gap over k: %.2e\n", variantName(GetParam()), worst);
}

TEST_P(BoundaryVariant, OnePerturbedWeightFailsTheSameTest) {
    for (int k : testedFaces()) {
        BoundaryCapStencil perturbed = *boundaryCapStencil(k, GetParam());
        // c_31 of patch 0 lies in the second row along the internal edge
        // C^0(u,0) = C^1(0,u): it enters G^v and G^vv there (Section 5).
        perturbed.weights(perturbed.row(0, 3, 1), boundaryRingColumn(k, 0, 1, 1)) += 1e-6;
        const BoundaryContinuityReport r = worstOverSeeds(perturbed);
        SCOPED_TRACE("faces " + std::to_string(k));
        EXPECT_GT(r.internalCurvatureGap, 10 * kCurvatureTolerance);
    }
}

TEST_P(BoundaryVariant, CommonPointIsTheBoundaryLimitPoint) {
    for (int k : testedFaces()) {
        const BoundaryContinuityReport r = worstOverSeeds(*boundaryCapStencil(k, GetParam()));
        EXPECT_LE(r.commonPointOffset, 1e-15) << "faces " << k;
    }
}

INSTANTIATE_TEST_SUITE_P(Variants, BoundaryVariant, ::testing::Values(Variant::Fair, Variant::FairLimit),
                         [](const auto& parameter) { return nameOf(parameter.param); });

// The bicubic nets B^j alone (with the phantom rule): C2 with the
// surrounding patches, C0 with each other, but not even G1 inside.
TEST(BoundaryProxyNets, AreC2OutsideButNotG1Inside) {
    for (int k : testedFaces()) {
        const BoundaryContinuityReport r = worstOverSeeds(*boundaryCapStencil(k, Variant::Proxy));
        SCOPED_TRACE("faces " + std::to_string(k));
        EXPECT_LE(r.internalPosition, 1e-12);
        EXPECT_GT(r.internalNormalAngle, 1e-4);
        EXPECT_GT(r.internalCurvatureGap, 1e-3);
        EXPECT_LE(r.externalCurvatureGap, kCurvatureTolerance);
        EXPECT_LE(r.externalNormalAngle, kNormalTolerance);
        EXPECT_LE(r.boundaryCurveError, 1e-15);
    }
}

// === The boundary curve

TEST(BoundaryCurve, EdgesAreTheElevatedUniformCubicWithExactWeights) {
    for (Variant variant : {Variant::Fair, Variant::FairLimit}) {
        for (int k = kMinBoundaryFaces; k <= 8; ++k) {
            const BoundaryCapStencil& table = *boundaryCapStencil(k, variant);
            SCOPED_TRACE(std::string(variantName(variant)) + " faces " + std::to_string(k));
            EXPECT_LE(worstOverSeeds(table).boundaryCurveError, 1e-12);
            // Rows of both edges: the rounded rationals on the boundary polygon, nothing else.
            for (BoundarySide side : {BoundarySide::Minus, BoundarySide::Plus}) {
                const std::array<int, 4> columns = boundaryCurveColumns(k, side);
                for (int index = 0; index < 8; ++index) {
                    const int row = side == BoundarySide::Minus ? table.row(0, 0, index) : table.row(k - 1, index, 0);
                    const std::array<double, 4> weights = boundaryCurveWeights(7, index);
                    int others = 0;
                    for (int c = 0; c < table.columns(); ++c)
                        if (std::find(columns.begin(), columns.end(), c) == columns.end() && table.weights(row, c) != 0.0)
                            ++others;
                    for (int m = 0; m < 4; ++m) EXPECT_EQ(table.weights(row, columns[m]), weights[m]) << "index " << index;
                    EXPECT_EQ(others, 0) << "index " << index;
                }
            }
        }
    }
    // Negative control: one weight of a boundary row moved.
    BoundaryCapStencil perturbed = *boundaryCapStencil(5, Variant::FairLimit);
    perturbed.weights(perturbed.row(0, 0, 3), boundaryRingColumn(5, 0, 1, 1)) += 1e-6;
    EXPECT_GT(worstOverSeeds(perturbed).boundaryCurveError, 1e-9);
}

TEST(BoundaryCurve, WeightsAreTheElevatedCubicsRationals) {
    // 6 C(7,i) c_i = sum_j C(3,j) C(4,i-j) (Q6 P)_j: spot values from the definition.
    const std::array<double, 4> first = boundaryCurveWeights(7, 0), last = boundaryCurveWeights(7, 7);
    EXPECT_EQ(first[0], 1.0 / 6.0);
    EXPECT_EQ(first[1], 4.0 / 6.0);
    EXPECT_EQ(first[2], 1.0 / 6.0);
    EXPECT_EQ(first[3], 0.0);
    EXPECT_EQ(last[1], 1.0 / 6.0);
    EXPECT_EQ(last[3], 1.0 / 6.0);
    const std::array<double, 4> second = boundaryCurveWeights(7, 1);  // (3 b1 + 4 b0)/7
    EXPECT_EQ(second[0], 4.0 / 42.0);
    EXPECT_EQ(second[1], 28.0 / 42.0);
    EXPECT_EQ(second[2], 10.0 / 42.0);
    for (int degree = 3; degree <= 7; ++degree)
        for (int index = 0; index <= degree; ++index) {
            const std::array<double, 4> w = boundaryCurveWeights(degree, index);
            EXPECT_LE(std::abs(static_cast<double>(static_cast<long double>(w[0]) + w[1] + w[2] + w[3] - 1.0L)),
                      2.5e-16);
        }
}

bool sameBits(const Eigen::Vector3d& a, const Eigen::Vector3d& b) {
    return std::memcmp(a.data(), b.data(), sizeof(double) * 3) == 0;
}

const std::vector<std::pair<int, int>>& creasePairs() {
    static const std::vector<std::pair<int, int>> pairs = {{2, 2}, {2, 3}, {3, 3}, {4, 5}, {3, 6}, {2, 8}};
    return pairs;
}

TEST(BoundaryCurve, BothSidesOfACreaseShareItBitwise) {
    for (const auto& [k1, k2] : creasePairs()) {
        for (unsigned seed = 1; seed <= kSeeds; ++seed) {
            const auto [first, second] = randomCreaseThreeRings(k1, k2, seed);
            const BoundaryCapStencil &a = *boundaryCapStencil(k1), &b = *boundaryCapStencil(k2);
            const auto capsA = applyBoundaryCapStencil(a, first.twoRing());
            const auto capsB = applyBoundaryCapStencil(b, second.twoRing());
            SCOPED_TRACE("crease " + std::to_string(k1) + "|" + std::to_string(k2) + " seed " + std::to_string(seed));
            // first's Plus edge (patch k1-1, v = 0) is second's Minus edge (patch 0, u = 0), and vice versa.
            for (int i = 0; i < 8; ++i) {
                EXPECT_TRUE(sameBits(capsA[k1 - 1][i * 8], capsB[0][i])) << "index " << i;
                EXPECT_TRUE(sameBits(capsA[0][i], capsB[k2 - 1][i * 8])) << "index " << i;
            }
            // Negative control: rows one ulp apart (the solve's rows reproduce
            // the cubic only to rounding) no longer meet bitwise.
            BoundaryCapStencil nudged = a;
            const int column = boundaryCurveColumns(k1, BoundarySide::Plus)[2];
            for (int i = 1; i < 8; ++i) {
                double& w = nudged.weights(nudged.row(k1 - 1, i, 0), column);
                w = std::nextafter(w, 1.0);
            }
            const auto nudgedA = applyBoundaryCapStencil(nudged, first.twoRing());
            int differing = 0;
            for (int i = 1; i < 8; ++i) differing += !sameBits(nudgedA[k1 - 1][i * 8], capsB[0][i]);
            EXPECT_GT(differing, 0);
            // Hence no crack: the evaluated edges coincide to evaluation rounding.
            double gap = 0.0, size = 0.0;
            for (const Eigen::Vector3d& p : first.twoRing()) size = std::max(size, (p - first.twoRing()[0]).norm());
            for (int s = 0; s <= 16; ++s) {
                const double t = s / 16.0;
                gap = std::max(gap, (evaluateBezierPatch(capsA[k1 - 1], 7, 7, t, 0).position -
                                     evaluateBezierPatch(capsB[0], 7, 7, 0, t).position).norm());
                gap = std::max(gap, (evaluateBezierPatch(capsA[0], 7, 7, 0, t).position -
                                     evaluateBezierPatch(capsB[k2 - 1], 7, 7, t, 0).position).norm());
            }
            EXPECT_LE(gap / size, 1e-15);
            // Each side stays G2 with its own stencil.
            const auto gapA = measureBoundaryCapContinuity(capsA, 7, first);
            const auto gapB = measureBoundaryCapContinuity(capsB, 7, second);
            EXPECT_LE(std::max(gapA.maxCurvatureGap(), gapB.maxCurvatureGap()), kCurvatureTolerance);
            if (seed == 1)
                std::printf("[ crease %d|%d ] curvature gap per side %.2e %.2e; C0 gap across %.1e\n", k1, k2,
                            gapA.maxCurvatureGap(), gapB.maxCurvatureGap(), gap / size);
        }
    }
}

// Negative control: the same weights summed in column order (a00, then the
// sector columns) give different bits on the two sides somewhere.
TEST(BoundaryCurve, ColumnOrderSumsDifferAcrossACrease) {
    int differing = 0, compared = 0;
    for (const auto& [k1, k2] : creasePairs()) {
        for (unsigned seed = 1; seed <= 20; ++seed) {
            const auto [first, second] = randomCreaseThreeRings(k1, k2, seed);
            const BoundaryCapStencil &a = *boundaryCapStencil(k1), &b = *boundaryCapStencil(k2);
            const auto ringA = first.twoRing(), ringB = second.twoRing();
            auto plainSum = [](const BoundaryCapStencil& table, const std::vector<Eigen::Vector3d>& ring, int row) {
                Eigen::Vector3d sum = Eigen::Vector3d::Zero();
                for (int c = 0; c < table.columns(); ++c) sum += table.weights(row, c) * ring[c];
                return sum;
            };
            for (int i = 0; i < 8; ++i) {
                ++compared;
                if (!sameBits(plainSum(a, ringA, a.row(k1 - 1, i, 0)), plainSum(b, ringB, b.row(0, 0, i)))) ++differing;
            }
        }
    }
    std::printf("column-order sums: %d of %d shared crease points differ in their bits\n", differing, compared);
    EXPECT_GT(differing, 0);
}

// === The regular case

// Bicubic Bezier net of B-spline grid points given by `point(i, j)`, i, j = -1..2, raised to degree 7.
template <class Point>
std::vector<Eigen::Vector3d> raisedBicubic(Point&& point, int degree) {
    const Eigen::Matrix4d& q = bsplineToBezier();
    std::vector<Eigen::Vector3d> net(16, Eigen::Vector3d::Zero());
    for (int i = 0; i < 4; ++i)
        for (int j = 0; j < 4; ++j)
            for (int r = 0; r < 4; ++r)
                for (int c = 0; c < 4; ++c) net[i * 4 + j] += q(i, r) * q(j, c) * point(r - 1, c - 1);
    for (int d = 3; d < degree; ++d) {
        const int size = d + 1;
        std::vector<std::vector<Eigen::Vector3d>> rows(size), columns(size + 1);
        for (int i = 0; i < size; ++i)
            rows[i] = elevateDegree(std::vector<Eigen::Vector3d>(net.begin() + i * size, net.begin() + (i + 1) * size));
        for (int j = 0; j <= size; ++j) {
            std::vector<Eigen::Vector3d> column;
            for (int i = 0; i < size; ++i) column.push_back(rows[i][j]);
            columns[j] = elevateDegree(column);
        }
        net.clear();
        for (int i = 0; i <= size; ++i)
            for (int j = 0; j <= size; ++j) net.push_back(columns[j][i]);
    }
    return net;
}

double largestDifference(const std::vector<Eigen::Vector3d>& a, const std::vector<Eigen::Vector3d>& b) {
    double error = 0.0;
    for (std::size_t p = 0; p < a.size(); ++p) error = std::max(error, (a[p] - b[p]).norm());
    return error;
}

TEST(BoundaryCapStencil, TwoFacesReproduceOpenSubdivsBoundaryPatches) {
    for (Variant variant : {Variant::Fair, Variant::FairLimit, Variant::Proxy}) {
        const BoundaryCapStencil& table = *boundaryCapStencil(2, variant);
        double error = 0.0, clamped = 0.0;
        for (unsigned seed = 1; seed <= kSeeds; ++seed) {
            const BoundaryThreeRing ring = randomBoundaryThreeRing(2, seed);
            const auto patches = applyBoundaryCapStencil(table, ring.twoRing());
            for (int j = 0; j < 2; ++j) {
                // The boundary patch of face (0,0): phantom row (sector 0) or column (sector 1).
                const auto regular = raisedBicubic([&](int r, int c) { return ring.point(j, r, c); }, table.degree);
                error = std::max(error, largestDifference(regular, patches[j]));
                // Negative control: the same patch with the boundary row
                // clamped (P_-1 = P_0) instead of reflected.
                const auto wrong = raisedBicubic(
                    [&](int r, int c) {
                        if (j == 0 && r == -1) r = 0;
                        if (j == 1 && c == -1) c = 0;
                        return ring.point(j, r, c);
                    },
                    table.degree);
                clamped = std::max(clamped, largestDifference(wrong, patches[j]));
            }
        }
        EXPECT_LE(error, 1e-13) << variantName(variant);
        EXPECT_GT(clamped, 1e-3) << variantName(variant);
        std::printf("[ %s k=2 ] largest control point difference to the boundary patches %.1e (clamped rule %.1e)\n",
                    variantName(variant), error, clamped);
    }
}

// === Affine rows, diagnostics, range, cache

TEST(BoundaryCapStencil, EveryRowSumsToOne) {
    std::vector<int> faces;
    for (int k = kMinBoundaryFaces; k <= 12; ++k) faces.push_back(k);
    faces.push_back(16);
    for (Variant variant : {Variant::Fair, Variant::FairLimit, Variant::Proxy}) {
        for (int k : faces) {
            const BoundaryCapStencil& table = *boundaryCapStencil(k, variant);
            ASSERT_EQ(table.weights.cols(), 6 * k + 3);
            ASSERT_EQ(table.weights.rows(), k * table.pointsPerPatch());
            double error = 0.0;
            for (int row = 0; row < table.weights.rows(); ++row) {
                long double sum = 0.0L;
                for (int column = 0; column < table.weights.cols(); ++column) sum += table.weights(row, column);
                error = std::max(error, static_cast<double>(std::abs(sum - 1.0L)));
            }
            EXPECT_LE(error, 2.5e-16) << variantName(variant) << " k=" << k;
        }
    }
}

TEST(BoundaryCapStencil, SystemIsConsistentWithTwoDependentRows) {
    for (Variant variant : {Variant::Fair, Variant::FairLimit}) {
        for (int k = kMinBoundaryFaces; k <= 12; ++k) {
            const BoundaryCapStencil& table = *boundaryCapStencil(k, variant);
            SCOPED_TRACE(std::string(variantName(variant)) + " k=" + std::to_string(k) + ": " + table.constraintSet);
            EXPECT_EQ(table.unknowns, 20 * k - 4);
            EXPECT_EQ(table.freeDofs, table.unknowns - table.rank);
            // g1_0 along the fan forces t_(k-1) = -t_(-1), g1_1 with g2_0 the
            // same of the second derivatives: data conditions the boundary
            // curve meets, so two rows depend on the others (one at k = 2).
            EXPECT_EQ(table.rows - table.rank, k >= 3 ? 2 : 1);
            // g1_5, g1_6, g1_7, g2_6, g2_7, g2_8 of every internal edge vanish
            // on the unknowns (psi of Section 8 at work); at k = 2 two more.
            EXPECT_EQ(table.droppedRows, k >= 3 ? 6 * (k - 1) : 8);
            EXPECT_LE(table.residual, 1e-13);
            EXPECT_LE(table.conditionNumber, 1e4);
        }
    }
}

TEST(BoundaryCapStencil, RejectsFacesOutsideTheRangeAndLoop04IsFair) {
    EXPECT_THROW(computeBoundaryCapStencil(1, Variant::Fair), std::invalid_argument);
    EXPECT_THROW(computeBoundaryCapStencil(kMaxBoundaryFaces + 1, Variant::FairLimit), std::invalid_argument);
    EXPECT_EQ(boundaryCapStencil(5, Variant::Loop04).get(), boundaryCapStencil(5, Variant::Fair).get());
    EXPECT_EQ(boundaryCapStencil(5, Variant::Loop04)->variant, Variant::Fair);
}

TEST(BoundaryCapStencil, CacheIsSharedAcrossThreads) {
    std::vector<std::shared_ptr<const BoundaryCapStencil>> seen(4);
    std::vector<std::thread> threads;
    for (int t = 0; t < 4; ++t)
        threads.emplace_back([t, &seen] { seen[t] = boundaryCapStencil(11, Variant::FairLimit); });
    for (auto& thread : threads) thread.join();
    for (int t = 1; t < 4; ++t) EXPECT_EQ(seen[t].get(), seen[0].get());
    EXPECT_EQ(seen[0]->faces, 11);
    // The cached table is the computed one.
    EXPECT_EQ((seen[0]->weights - computeBoundaryCapStencil(11, Variant::FairLimit).weights).norm(), 0.0);
}

// === The Catmull-Clark limit at the boundary vertex, against OpenSubdiv

struct CageVertex {
    Eigen::Vector3d p = Eigen::Vector3d::Zero();
    void Clear(void* = nullptr) { p.setZero(); }
    void AddWithWeight(const CageVertex& other, double weight) { p += weight * other.p; }
};

far::Mesh meshOf(const BoundaryThreeRing& ring) {
    const BoundaryThreeRing::Cage cage = ring.cage();
    far::Mesh mesh;
    mesh.name = "boundary fan";
    mesh.positions = cage.points;
    for (const auto& quad : cage.quads) {
        mesh.faceVertexCounts.push_back(4);
        mesh.faceVertexIndices.insert(mesh.faceVertexIndices.end(), quad.begin(), quad.end());
    }
    return mesh;
}

// OpenSubdiv's limit position and normal (Far::PrimvarRefiner::Limit, its
// limit masks) at a00's descendant after `levels` uniform refinements (a00
// is the cage's vertex 0 and stays first: vertices from vertices come first).
struct OpenSubdivLimit {
    Eigen::Vector3d position, normal;
};
OpenSubdivLimit openSubdivLimit(const BoundaryThreeRing& ring, int levels) {
    const far::Mesh mesh = meshOf(ring);
    const auto refiner = far::createTopologyRefiner(mesh);
    if (levels > 0) {
        OpenSubdiv::Far::TopologyRefiner::UniformOptions options(levels);
        options.fullTopologyInLastLevel = true;
        refiner->RefineUniform(options);
    }
    const OpenSubdiv::Far::PrimvarRefinerReal<double> primvar(*refiner);
    std::vector<CageVertex> points(mesh.positions.size());
    for (std::size_t v = 0; v < points.size(); ++v) points[v].p = mesh.positions[v];
    for (int level = 1; level <= levels; ++level) {
        std::vector<CageVertex> refined(refiner->GetLevel(level).GetNumVertices());
        primvar.Interpolate(level, points, refined);
        points = std::move(refined);
    }
    std::vector<CageVertex> position(points.size()), tangent1(points.size()), tangent2(points.size());
    primvar.Limit(points, position, tangent1, tangent2);
    return {position[0].p, tangent1[0].p.cross(tangent2[0].p).normalized()};
}

double angleBetween(const Eigen::Vector3d& a, const Eigen::Vector3d& b) {
    return std::atan2(a.cross(b).norm(), a.dot(b));
}

// OpenSubdiv's boundary tangent masks for k >= 3 faces are Biermann et al.'s
// formulas, not the eigenvectors of its own subdivision matrix, so its normal
// from the cage differs from the exact one; applied after L refinements, it
// converges to it (by about 0.45 per level).
TEST(BoundaryLimit, PointIsOpenSubdivsAndOpenSubdivsNormalConvergesToOurs) {
    constexpr int kLevels = 5;
    for (int k = kMinBoundaryFaces; k <= 8; ++k) {
        for (unsigned seed = 1; seed <= 2; ++seed) {
            const BoundaryThreeRing ring = randomBoundaryThreeRing(k, seed);
            const std::vector<Eigen::Vector3d> points = ring.twoRing();
            const OpenSubdivLimit cage = openSubdivLimit(ring, 0), refined = openSubdivLimit(ring, kLevels);
            const Eigen::Vector3d normal = boundaryLimitNormal(k, points);
            SCOPED_TRACE("faces " + std::to_string(k) + " seed " + std::to_string(seed));
            EXPECT_LE((boundaryLimitPoint(k, points) - cage.position).norm(), 1e-14);
            EXPECT_LE((boundaryLimitPoint(k, points) - refined.position).norm(), 1e-14);
            const double before = angleBetween(normal, cage.normal), after = angleBetween(normal, refined.normal);
            if (k == 2) {
                EXPECT_LE(std::max(before, after), 1e-12);  // regular: the B-spline's tangents
            } else {
                EXPECT_LE(after, before / 20);
            }
            // Negative control: the cross tangent taken as the mean of the inner edge points.
            Eigen::Vector3d mean = Eigen::Vector3d::Zero();
            for (int j = 0; j + 1 < k; ++j) mean += points[boundaryRingColumn(k, j, 1, 0)] / (k - 1);
            const Eigen::Vector3d along =
                points[boundaryRingColumn(k, k - 1, 1, 0)] - points[boundaryRingColumn(k, -1, 1, 0)];
            EXPECT_GT(angleBetween(along.cross(mean - points[0]).normalized(), refined.normal), 1e-3);
            if (seed == 1)
                std::printf("[ k=%d ] normal angle to OpenSubdiv's limit masks: on the cage %.2e, after %d "
                            "levels %.2e\n",
                            k, before, kLevels, after);
        }
    }
}

TEST(BoundaryLimit, FairLimitCapsTakeTheLimitTangentPlaneAndFairDoesNot) {
    for (int k : testedFaces()) {
        double fairLimitAngle = 0.0, fairAngle = 0.0;
        for (unsigned seed = 1; seed <= kSeeds; ++seed) {
            const BoundaryThreeRing ring = randomBoundaryThreeRing(k, seed);
            const Eigen::Vector3d expected = boundaryLimitNormal(k, ring.twoRing());
            auto capNormal = [&](Variant variant) {
                const auto patches = applyBoundaryCapStencil(*boundaryCapStencil(k, variant), ring.twoRing());
                return curvatureTensor(evaluateBezierPatch(patches[0], 7, 7, 0.0, 0.0)).normal;
            };
            fairLimitAngle = std::max(fairLimitAngle, angleBetween(capNormal(Variant::FairLimit), expected));
            fairAngle = std::max(fairAngle, angleBetween(capNormal(Variant::Fair), expected));
        }
        EXPECT_LE(fairLimitAngle, 1e-12) << "faces " << k;
        EXPECT_GT(fairAngle, 1e-3) << "faces " << k;
    }
}

// === Distance to the Catmull-Clark limit surface: fair vs fair-limit

struct Distance {
    double max = 0.0, rms = 0.0;
};
Distance limitDistance(const BoundaryCapStencil& table, const BoundaryThreeRing& ring) {
    const far::Mesh mesh = meshOf(ring);
    const auto refiner = far::createTopologyRefiner(mesh);
    const osd::LimitReference reference(*refiner, mesh.positions);
    Eigen::AlignedBox3d box;
    for (const Eigen::Vector3d& p : mesh.positions) box.extend(p);
    const auto patches = applyBoundaryCapStencil(table, ring.twoRing());
    Distance d;
    int samples = 0;
    for (int j = 0; j < table.faces; ++j)
        for (int s = 0; s <= 8; ++s)
            for (int t = 0; t <= 8; ++t) {
                const double u = s / 8.0, v = t / 8.0;
                const Eigen::Vector3d p = evaluateBezierPatch(patches[j], table.degree, table.degree, u, v).position;
                // The closest point may lie on a neighbouring face (the
                // internal edges need not run over the limit surface's).
                double distance = (reference.closestPoint(p, j, u, v) - p).norm();
                if (j > 0) distance = std::min(distance, (reference.closestPoint(p, j - 1, v, 0.0) - p).norm());
                if (j + 1 < table.faces)
                    distance = std::min(distance, (reference.closestPoint(p, j + 1, 0.0, u) - p).norm());
                distance /= box.diagonal().norm();
                d.max = std::max(d.max, distance);
                d.rms += distance * distance;
                ++samples;
            }
    d.rms = std::sqrt(d.rms / samples);
    return d;
}

TEST(BoundaryLimit, DefaultVariantIsTheCloserToTheLimitSurface) {
    const Variant other = kDefaultBoundaryVariant == Variant::FairLimit ? Variant::Fair : Variant::FairLimit;
    for (int k = 3; k <= 8; ++k) {
        Distance best, worse;
        for (unsigned seed = 1; seed <= kSeeds; ++seed) {
            const BoundaryThreeRing ring = randomBoundaryThreeRing(k, seed);
            const Distance a = limitDistance(*boundaryCapStencil(k, kDefaultBoundaryVariant), ring);
            const Distance b = limitDistance(*boundaryCapStencil(k, other), ring);
            best.max = std::max(best.max, a.max);
            best.rms = std::max(best.rms, a.rms);
            worse.max = std::max(worse.max, b.max);
            worse.rms = std::max(worse.rms, b.rms);
        }
        std::printf("[ k=%d ] distance to the limit surface / bounding-box diagonal: %s max %.2e rms %.2e, "
                    "%s max %.2e rms %.2e\n",
                    k, variantName(kDefaultBoundaryVariant), best.max, best.rms, variantName(other), worse.max,
                    worse.rms);
        EXPECT_LT(best.max, worse.max) << "faces " << k;
        EXPECT_LT(best.rms, worse.rms) << "faces " << k;
    }
}

}  // namespace
