#include "osdg2/stencil/continuity.h"

#include "curvature_gap.h"
#include "osdg2/stencil/cap_stencil.h"

#include <algorithm>
#include <cmath>
#include <random>

namespace osdg2::stencil {

CurvatureTensor curvatureTensor(const SurfaceDerivatives& d) {
    Eigen::Matrix<double, 3, 2> tangent;
    tangent << d.du, d.dv;
    const Eigen::Vector3d normal = d.du.cross(d.dv).normalized();
    const Eigen::Matrix2d first = tangent.transpose() * tangent;
    Eigen::Matrix2d second;
    second << normal.dot(d.duu), normal.dot(d.duv), normal.dot(d.duv), normal.dot(d.dvv);
    const Eigen::Matrix2d inverse = first.inverse();
    return {normal, tangent * inverse * second * inverse * tangent.transpose()};
}

ThreeRing::ThreeRing(int valence, Eigen::Vector3d center,
                     std::vector<std::array<std::array<Eigen::Vector3d, 4>, 4>> sectors)
    : valence_(valence), center_(std::move(center)), sectors_(std::move(sectors)) {}

Eigen::Vector3d ThreeRing::point(int sector, int i, int j) const {
    const int n = valence_;
    sector = ((sector % n) + n) % n;
    if (i == 0 && j == 0) return center_;
    if (j == -1) return point(sector + 1, 1, i);  // across the edge a^k_i0 = a^(k+1)_0i
    if (i == -1) return point(sector - 1, j, 1);
    if (i == 0) return point(sector - 1, j, 0);
    return sectors_[sector][i][j];
}

std::vector<Eigen::Vector3d> ThreeRing::twoRing() const {
    std::vector<Eigen::Vector3d> ring(6 * valence_ + 1);
    for (int column = 0; column < static_cast<int>(ring.size()); ++column) {
        const auto [k, i, j] = ringLabel(valence_, column);
        ring[column] = point(k, i, j);
    }
    return ring;
}

std::vector<Eigen::Vector3d> ThreeRing::surroundingPatch(int sector, int faceI, int faceJ) const {
    // The face's B-spline grid spans indices face-1 .. face+2 in each direction.
    Eigen::Matrix4d q = bsplineToBezier();
    std::vector<Eigen::Vector3d> net(16, Eigen::Vector3d::Zero());
    for (int i = 0; i < 4; ++i)
        for (int j = 0; j < 4; ++j)
            for (int r = 0; r < 4; ++r)
                for (int c = 0; c < 4; ++c)
                    net[i * 4 + j] += q(i, r) * q(j, c) * point(sector, faceI - 1 + r, faceJ - 1 + c);
    return net;
}

ThreeRing randomThreeRing(int valence, unsigned seed, double jitter) {
    std::mt19937 generator(seed);
    std::uniform_real_distribution<double> uniform(-1.0, 1.0);
    const double amount = jitter * std::min(1.0, 2.0 * std::sin(M_PI / valence));
    auto direction = [&](int k) {
        const double angle = 2.0 * M_PI * k / valence;
        return Eigen::Vector2d(std::cos(angle), std::sin(angle));
    };
    // A curved base without symmetry, so that every frequency mode is excited.
    auto lift = [](const Eigen::Vector2d& p) {
        return 0.25 * p.x() * p.x() - 0.1 * p.x() * p.y() + 0.15 * p.y() * p.y() +
               0.03 * p.x() * p.x() * p.x() - 0.02 * p.y() * p.y() * p.y();
    };
    auto jittered = [&](const Eigen::Vector2d& p) {
        return Eigen::Vector3d(p.x() + amount * uniform(generator), p.y() + amount * uniform(generator),
                               lift(p) + amount * uniform(generator));
    };
    const Eigen::Vector3d center = jittered(Eigen::Vector2d::Zero());
    std::vector<std::array<std::array<Eigen::Vector3d, 4>, 4>> sectors(valence);
    for (int k = 0; k < valence; ++k)
        for (int i = 1; i <= 3; ++i)
            for (int j = 0; j <= 3; ++j)
                sectors[k][i][j] = jittered(0.5 * (i * direction(k) + j * direction(k - 1)));
    return ThreeRing(valence, center, std::move(sectors));
}

double ContinuityReport::maxNormalAngle() const {
    return std::max({internalNormalAngle, externalNormalAngle, vertexNormalAngle});
}
double ContinuityReport::maxCurvatureGap() const {
    return std::max({internalCurvatureGap, externalCurvatureGap, vertexCurvatureGap});
}

namespace measurement {

Gap compare(const SurfaceDerivatives& a, const SurfaceDerivatives& b, double size) {
    const CurvatureTensor ka = curvatureTensor(a), kb = curvatureTensor(b);
    const double scale = std::max(ka.tensor.norm(), kb.tensor.norm());
    return {(a.position - b.position).norm() / size,
            std::atan2(ka.normal.cross(kb.normal).norm(), ka.normal.dot(kb.normal)),
            scale > 0 ? (ka.tensor - kb.tensor).norm() / scale : 0.0};
}

void record(const Gap& gap, double& position, double& angle, double& curvature) {
    position = std::max(position, gap.position);
    angle = std::max(angle, gap.angle);
    curvature = std::max(curvature, gap.curvature);
}

}  // namespace measurement

ContinuityReport measureCapContinuity(const std::vector<std::vector<Eigen::Vector3d>>& patches,
                                      int degree, const ThreeRing& ring, int samples) {
    using measurement::compare;
    using measurement::record;
    const int n = ring.valence();
    double size = 0.0;
    for (const Eigen::Vector3d& p : ring.twoRing()) size = std::max(size, (p - ring.point(0, 0, 0)).norm());
    ContinuityReport report;
    auto cap = [&](int k, double u, double v) {
        return evaluateBezierPatch(patches[((k % n) + n) % n], degree, degree, u, v);
    };
    const SurfaceDerivatives vertex0 = cap(0, 0.0, 0.0);
    for (int k = 0; k < n; ++k) {
        const std::vector<Eigen::Vector3d> acrossU = ring.surroundingPatch(k, 1, 0);
        const std::vector<Eigen::Vector3d> acrossV = ring.surroundingPatch(k, 0, 1);
        for (int s = 0; s < samples; ++s) {
            const double t = static_cast<double>(s) / (samples - 1);
            record(compare(cap(k, t, 0.0), cap(k + 1, 0.0, t), size), report.internalPosition,
                   report.internalNormalAngle, report.internalCurvatureGap);
            record(compare(cap(k, 1.0, t), evaluateBezierPatch(acrossU, 3, 3, 0.0, t), size),
                   report.externalPosition, report.externalNormalAngle, report.externalCurvatureGap);
            record(compare(cap(k, t, 1.0), evaluateBezierPatch(acrossV, 3, 3, t, 0.0), size),
                   report.externalPosition, report.externalNormalAngle, report.externalCurvatureGap);
        }
        double ignored = 0.0;
        record(compare(vertex0, cap(k, 0.0, 0.0), size), ignored, report.vertexNormalAngle,
               report.vertexCurvatureGap);
    }
    return report;
}

}  // namespace osdg2::stencil
