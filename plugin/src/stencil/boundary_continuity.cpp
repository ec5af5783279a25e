#include "osdg2/stencil/boundary_continuity.h"

#include "curvature_gap.h"

#include <algorithm>
#include <cmath>
#include <map>
#include <random>

namespace osdg2::stencil {

BoundaryThreeRing::BoundaryThreeRing(int faces, Eigen::Vector3d center, std::array<Eigen::Vector3d, 3> boundary,
                                     std::vector<Sector> sectors)
    : faces_(faces), center_(std::move(center)), boundary_(std::move(boundary)), sectors_(std::move(sectors)) {}

Eigen::Vector3d BoundaryThreeRing::point(int sector, int i, int m) const {
    const int k = faces_;
    if (i == 0 && m == 0) return center_;
    if (sector == 0 && i == -1) return 2.0 * point(0, 0, m) - point(0, 1, m);          // phantom row
    if (sector == k - 1 && m == -1) return 2.0 * point(k - 1, i, 0) - point(k - 1, i, 1);  // phantom column
    if (m == -1) return point(sector + 1, 1, i);  // across the edge a^j_i0 = a^(j+1)_0i
    if (i == -1) return point(sector - 1, m, 1);
    if (i == 0) return sector == 0 ? boundary_[m - 1] : point(sector - 1, m, 0);
    return sectors_[sector][i][m];
}

std::vector<Eigen::Vector3d> BoundaryThreeRing::twoRing() const {
    std::vector<Eigen::Vector3d> ring(6 * faces_ + 3);
    for (int column = 0; column < static_cast<int>(ring.size()); ++column) {
        const auto [sector, i, m] = boundaryRingLabel(faces_, column);
        ring[column] = sector < 0 ? point(0, m, i) : point(sector, i, m);
    }
    return ring;
}

std::vector<Eigen::Vector3d> BoundaryThreeRing::surroundingPatch(int sector, int faceI, int faceJ) const {
    const Eigen::Matrix4d& q = bsplineToBezier();
    std::vector<Eigen::Vector3d> net(16, Eigen::Vector3d::Zero());
    for (int i = 0; i < 4; ++i)
        for (int j = 0; j < 4; ++j)
            for (int r = 0; r < 4; ++r)
                for (int c = 0; c < 4; ++c)
                    net[i * 4 + j] += q(i, r) * q(j, c) * point(sector, faceI - 1 + r, faceJ - 1 + c);
    return net;
}

std::array<Eigen::Vector3d, 4> BoundaryThreeRing::boundaryPolygon(BoundarySide side) const {
    const std::vector<Eigen::Vector3d> ring = twoRing();
    const std::array<int, 4> columns = boundaryCurveColumns(faces_, side);
    return {ring[columns[0]], ring[columns[1]], ring[columns[2]], ring[columns[3]]};
}

BoundaryThreeRing::Cage BoundaryThreeRing::cage() const {
    const int k = faces_;
    Cage cage;
    std::map<std::array<int, 3>, int> index;
    // The canonical owner of a grid point: a00, the first boundary row, or the
    // sector whose i >= 1 entry it is.
    auto vertex = [&](int sector, int i, int m) {
        std::array<int, 3> key{sector, i, m};
        if (i == 0 && m == 0) key = {0, 0, 0};
        else if (i == 0 && sector == 0) key = {-1, m, 0};
        else if (i == 0) key = {sector - 1, m, 0};
        const auto found = index.find(key);
        if (found != index.end()) return found->second;
        const int id = static_cast<int>(cage.points.size());
        cage.points.push_back(key[0] < 0 ? point(0, 0, key[1]) : point(key[0], key[1], key[2]));
        index[key] = id;
        return id;
    };
    auto face = [&](int sector, int i, int m) {
        cage.quads.push_back({vertex(sector, i, m), vertex(sector, i + 1, m), vertex(sector, i + 1, m + 1),
                              vertex(sector, i, m + 1)});
    };
    for (int j = 0; j < k; ++j) face(j, 0, 0);
    for (int j = 0; j < k; ++j)
        for (int i = 0; i < 3; ++i)
            for (int m = 0; m < 3; ++m)
                if (i || m) face(j, i, m);
    return cage;
}

namespace {

// Points of one fan over the planar layout: a^j_10 in direction
// startAngle + pi (j+1)/k, g^j(i,m) = (i dir(j) + m dir(j-1)) / 2.
class Layout {
public:
    Layout(unsigned seed, double jitter) : generator_(seed), jitter_(jitter) {}

    Eigen::Vector3d jittered(const Eigen::Vector2d& p, double amount) {
        return Eigen::Vector3d(p.x() + amount * uniform_(generator_), p.y() + amount * uniform_(generator_),
                               lift(p) + amount * uniform_(generator_));
    }
    double amount(int faces) const { return jitter_ * std::min(1.0, 2.0 * std::sin(M_PI / (2.0 * faces))); }

    static Eigen::Vector2d direction(double startAngle, int faces, int j) {
        const double angle = startAngle + M_PI * (j + 1) / faces;
        return Eigen::Vector2d(std::cos(angle), std::sin(angle));
    }

    // `minus` = g^0(0,1..3) and `plus` = g^(k-1)(1..3,0) are given.
    BoundaryThreeRing fan(int faces, double startAngle, const Eigen::Vector3d& center,
                          const std::array<Eigen::Vector3d, 3>& minus, const std::array<Eigen::Vector3d, 3>& plus) {
        std::vector<BoundaryThreeRing::Sector> sectors(faces);
        const double a = amount(faces);
        for (int j = 0; j < faces; ++j)
            for (int i = 1; i <= 3; ++i)
                for (int m = 0; m <= 3; ++m) {
                    if (j == faces - 1 && m == 0) {
                        sectors[j][i][m] = plus[i - 1];
                        continue;
                    }
                    const Eigen::Vector2d p =
                        0.5 * (i * direction(startAngle, faces, j) + m * direction(startAngle, faces, j - 1));
                    sectors[j][i][m] = jittered(p, a);
                }
        return BoundaryThreeRing(faces, center, minus, std::move(sectors));
    }

    // The boundary (crease) line: a00 and three points each way along angle
    // `startAngle` (minus) and startAngle + pi (plus).
    void line(double startAngle, double amount, Eigen::Vector3d& center, std::array<Eigen::Vector3d, 3>& minus,
              std::array<Eigen::Vector3d, 3>& plus) {
        const Eigen::Vector2d d(std::cos(startAngle), std::sin(startAngle));
        center = jittered(Eigen::Vector2d::Zero(), amount);
        for (int m = 1; m <= 3; ++m) minus[m - 1] = jittered(0.5 * m * d, amount);
        for (int m = 1; m <= 3; ++m) plus[m - 1] = jittered(-0.5 * m * d, amount);
    }

private:
    // A curved base without symmetry, so that every direction is excited.
    static double lift(const Eigen::Vector2d& p) {
        return 0.25 * p.x() * p.x() - 0.1 * p.x() * p.y() + 0.15 * p.y() * p.y() + 0.03 * p.x() * p.x() * p.x() -
               0.02 * p.y() * p.y() * p.y();
    }
    std::mt19937 generator_;
    std::uniform_real_distribution<double> uniform_{-1.0, 1.0};
    double jitter_;
};

}  // namespace

BoundaryThreeRing randomBoundaryThreeRing(int faces, unsigned seed, double jitter) {
    Layout layout(seed, jitter);
    Eigen::Vector3d center;
    std::array<Eigen::Vector3d, 3> minus, plus;
    layout.line(0.0, layout.amount(faces), center, minus, plus);
    return layout.fan(faces, 0.0, center, minus, plus);
}

std::pair<BoundaryThreeRing, BoundaryThreeRing> randomCreaseThreeRings(int faces1, int faces2, unsigned seed,
                                                                       double jitter) {
    Layout layout(seed, jitter);
    Eigen::Vector3d center;
    std::array<Eigen::Vector3d, 3> minus, plus;
    layout.line(0.0, layout.amount(std::max(faces1, faces2)), center, minus, plus);
    BoundaryThreeRing first = layout.fan(faces1, 0.0, center, minus, plus);
    BoundaryThreeRing second = layout.fan(faces2, M_PI, center, plus, minus);
    return {std::move(first), std::move(second)};
}

BoundaryContinuityReport measureBoundaryCapContinuity(const std::vector<std::vector<Eigen::Vector3d>>& patches,
                                                      int degree, const BoundaryThreeRing& ring, int samples) {
    using measurement::compare;
    using measurement::record;
    const int k = ring.faces();
    const std::vector<Eigen::Vector3d> twoRing = ring.twoRing();
    double size = 0.0;
    for (const Eigen::Vector3d& p : twoRing) size = std::max(size, (p - twoRing[0]).norm());
    BoundaryContinuityReport report;
    auto cap = [&](int j, double u, double v) { return evaluateBezierPatch(patches[j], degree, degree, u, v); };
    const SurfaceDerivatives vertex0 = cap(0, 0.0, 0.0);
    for (int j = 0; j < k; ++j) {
        const std::vector<Eigen::Vector3d> acrossU = ring.surroundingPatch(j, 1, 0);
        const std::vector<Eigen::Vector3d> acrossV = ring.surroundingPatch(j, 0, 1);
        for (int s = 0; s < samples; ++s) {
            const double t = static_cast<double>(s) / (samples - 1);
            if (j + 1 < k)
                record(compare(cap(j, t, 0.0), cap(j + 1, 0.0, t), size), report.internalPosition,
                       report.internalNormalAngle, report.internalCurvatureGap);
            record(compare(cap(j, 1.0, t), evaluateBezierPatch(acrossU, 3, 3, 0.0, t), size),
                   report.externalPosition, report.externalNormalAngle, report.externalCurvatureGap);
            record(compare(cap(j, t, 1.0), evaluateBezierPatch(acrossV, 3, 3, t, 0.0), size),
                   report.externalPosition, report.externalNormalAngle, report.externalCurvatureGap);
        }
        double ignored = 0.0;
        record(compare(vertex0, cap(j, 0.0, 0.0), size), ignored, report.vertexNormalAngle,
               report.vertexCurvatureGap);
        report.commonPointOffset = std::max(
            report.commonPointOffset, (cap(j, 0.0, 0.0).position - boundaryLimitPoint(k, twoRing)).norm() / size);
    }
    // The limit curve: the uniform cubic B-spline segment, evaluated from its basis.
    for (BoundarySide side : {BoundarySide::Minus, BoundarySide::Plus}) {
        const std::array<Eigen::Vector3d, 4> p = ring.boundaryPolygon(side);
        for (int s = 0; s < samples; ++s) {
            const double t = static_cast<double>(s) / (samples - 1), w = 1.0 - t;
            const Eigen::Vector3d curve = (w * w * w * p[0] + (3 * t * t * t - 6 * t * t + 4) * p[1] +
                                           (-3 * t * t * t + 3 * t * t + 3 * t + 1) * p[2] + t * t * t * p[3]) /
                                          6.0;
            const Eigen::Vector3d edge =
                side == BoundarySide::Minus ? cap(0, 0.0, t).position : cap(k - 1, t, 0.0).position;
            report.boundaryCurveError = std::max(report.boundaryCurveError, (edge - curve).norm() / size);
        }
    }
    return report;
}

}  // namespace osdg2::stencil
