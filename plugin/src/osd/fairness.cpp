// Fairness measurements of issue 6: distance of the caps to the Catmull-Clark
// limit surface (closest point on OpenSubdiv's deeply isolated table), the
// offset of the common point from the limit point, mean |grad H|^2 on the caps
// relative to the surrounding bicubic patches, and Gaussian-curvature
// overshoot beyond the neighbours' range.
#include "osdg2/osd/fairness.h"

#include "osdg2/osd/cpu_evaluator.h"
#include "osdg2/osd/edge_continuity.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <map>

namespace osdg2::osd {

LimitReference::LimitReference(const OpenSubdiv::Far::TopologyRefiner& refiner,
                               const std::vector<Eigen::Vector3d>& basePositions, int isolationLevel) {
    far::PatchTableOptions options;
    options.isolationLevel = isolationLevel;
    options.g2EndCaps = false;
    table_.reset(far::PatchTableFactory::Create(refiner, options));
    map_ = std::make_unique<far::PatchMap>(*table_);
    points_ = controlPoints(*table_, basePositions);
}

Eigen::Vector3d LimitReference::position(int ptexFace, double u, double v) const {
    return evaluate(*table_, points_, map_->FindPatch(ptexFace, u, v)->patchIndex, u, v).position;
}

Eigen::Vector3d LimitReference::closestPoint(const Eigen::Vector3d& point, int ptexFace, double u, double v) const {
    LimitSample sample;
    for (int iteration = 0; iteration < 30; ++iteration) {
        sample = evaluate(*table_, points_, map_->FindPatch(ptexFace, u, v)->patchIndex, u, v);
        Eigen::Matrix<double, 3, 2> jacobian;
        jacobian << sample.du, sample.dv;
        const Eigen::Vector2d step = (jacobian.transpose() * jacobian).ldlt().solve(
            jacobian.transpose() * (point - sample.position));
        const double nu = std::clamp(u + step.x(), 0.0, 1.0), nv = std::clamp(v + step.y(), 0.0, 1.0);
        const bool converged = std::abs(nu - u) + std::abs(nv - v) < 1e-15;
        u = nu;
        v = nv;
        if (converged) break;
    }
    return position(ptexFace, u, v);
}

namespace {

struct Integrals {
    double gradient = 0, area = 0;  // integral of |grad H|^2 dA, and of dA
    double kMin = std::numeric_limits<double>::infinity(), kMax = -std::numeric_limits<double>::infinity();
};

// Midpoint-rule integrals over one patch; grad H by central differences of
// H in the patch parameters, |grad H|^2 = [Hu Hv] I^-1 [Hu Hv]^T.
void integrate(const far::PatchTable& table, int patch, const std::vector<Eigen::Vector3d>& points, Integrals& out) {
    const far::PatchTable::Patch& p = table.GetPatch(patch);
    std::vector<Eigen::Vector3d> local(p.numControlPoints);
    for (int k = 0; k < p.numControlPoints; ++k) local[k] = points[table.GetPatchControlPoints()[p.firstControlPoint + k]];
    double u0 = 0, v0 = 0;
    p.param.Unnormalize(u0, v0);
    const double size = p.param.GetParamFraction();
    const int m = 8;
    const double h = 1e-3 * size, cell = size / m;
    // EvaluateBasis's derivatives are with respect to w, d/dw = r d/du(ptex).
    const double r = size * (1 << p.param.GetDepth());
    auto curvature = [&](double u, double v) {
        return curvatureOf(evaluateForCurvature(table, patch, local.data(), u, v));
    };
    for (int i = 0; i < m; ++i)
        for (int j = 0; j < m; ++j) {
            const double u = u0 + (i + 0.5) * cell, v = v0 + (j + 0.5) * cell;
            const LimitSample s = evaluateForCurvature(table, patch, local.data(), u, v);
            const Curvature c = curvatureOf(s);
            const double hu = r * (curvature(u + h, v).mean - curvature(u - h, v).mean) / (2 * h);
            const double hv = r * (curvature(u, v + h).mean - curvature(u, v - h).mean) / (2 * h);
            Eigen::Matrix2d first;
            first << s.du.dot(s.du), s.du.dot(s.dv), s.du.dot(s.dv), s.dv.dot(s.dv);
            const Eigen::Vector2d gradient(hu, hv);
            const double dA = s.du.cross(s.dv).norm() * (cell / r) * (cell / r);
            out.gradient += gradient.dot(first.inverse() * gradient) * dA;
            out.area += dA;
            out.kMin = std::min(out.kMin, c.gaussian);
            out.kMax = std::max(out.kMax, c.gaussian);
        }
}

struct Pool {
    int vertices = 0, samples = 0;
    double maxDistance = 0, sumSquares = 0, pointOffset = 0, overshoot = 0;
    Integrals caps, neighbours;
};

}  // namespace

FairnessReport measureFairness(const far::PatchTable& capTable, const far::PatchTable& table,
                               const std::vector<Eigen::Vector3d>& basePositions, const LimitReference& reference,
                               const std::string& label) {
    Eigen::AlignedBox3d box;
    for (const Eigen::Vector3d& p : basePositions) box.extend(p);
    const double diagonal = box.diagonal().norm();
    const std::vector<Eigen::Vector3d> points = controlPoints(table, basePositions);
    std::map<std::pair<bool, int>, Pool> pools;  // (fan, sectors)
    static const int cornerU[4] = {0, 1, 1, 0}, cornerV[4] = {0, 0, 1, 1};
    std::vector<far::TwoRing> rings;
    for (const far::VertexCoverage& coverage : capTable.GetCoverage()) {
        if (!coverage.covered) continue;
        // The cyclic 2-ring of an interior vertex, else the fans of a
        // boundary or crease vertex that took caps.
        const OpenSubdiv::Far::TopologyLevel& level = capTable.GetRefiner().GetLevel(coverage.level);
        rings.assign(1, far::TwoRing());
        if (!far::gatherTwoRing(level, coverage.levelVertex, rings[0]).empty() &&
            !far::gatherBoundaryFans(level, coverage.levelVertex, rings).empty())
            continue;
        for (const far::TwoRing& ring : rings) {
            const int firstPatch = capTable.FindPatchOnFace(coverage.level, ring.faces[0]);
            if (firstPatch < 0 || capTable.GetPatch(firstPatch).kind != far::PatchKind::Biseptic) continue;
            Pool& pool = pools[{ring.fan, ring.valence}];
            ++pool.vertices;
            Integrals caps, neighbours;
            for (int k = 0; k < ring.valence; ++k) {
                const int patch = table.FindPatchOnFace(coverage.level, ring.faces[k]);
                const far::PatchTable::FaceDomain d = table.GetFaceDomain(coverage.level, ring.faces[k]);
                for (int i = 0; i <= 8; ++i)
                    for (int j = 0; j <= 8; ++j) {
                        const double u = d.u0 + d.size * i / 8.0, v = d.v0 + d.size * j / 8.0;
                        const Eigen::Vector3d p = evaluate(table, points, patch, u, v).position;
                        const double distance = (p - reference.closestPoint(p, d.ptexFace, u, v)).norm() / diagonal;
                        pool.maxDistance = std::max(pool.maxDistance, distance);
                        pool.sumSquares += distance * distance;
                        ++pool.samples;
                    }
                const int c = ring.corners[k];
                const double u = d.u0 + d.size * cornerU[c], v = d.v0 + d.size * cornerV[c];
                pool.pointOffset = std::max(
                    pool.pointOffset,
                    (evaluate(table, points, patch, u, v).position - reference.position(d.ptexFace, u, v)).norm() / diagonal);
                integrate(table, patch, points, caps);
                for (OpenSubdiv::Far::Index face : ring.around[k])
                    integrate(table, table.FindPatchOnFace(coverage.level, face), points, neighbours);
            }
            const double range = neighbours.kMax - neighbours.kMin;
            const double excess = std::max({0.0, caps.kMax - neighbours.kMax, neighbours.kMin - caps.kMin});
            pool.overshoot = std::max(pool.overshoot, range > 0 ? excess / range : 0.0);
            pool.caps.gradient += caps.gradient;
            pool.caps.area += caps.area;
            pool.neighbours.gradient += neighbours.gradient;
            pool.neighbours.area += neighbours.area;
        }
    }
    FairnessReport report;
    report.label = label;
    report.isolationLevel = table.GetIsolationLevel();
    for (const auto& [key, pool] : pools) {
        FairnessRow row;
        row.fan = key.first;
        row.valence = key.second;
        row.vertices = pool.vertices;
        row.maxDistance = pool.maxDistance;
        row.rmsDistance = std::sqrt(pool.sumSquares / std::max(1, pool.samples));
        row.pointOffset = pool.pointOffset;
        const double capMean = pool.caps.gradient / pool.caps.area;
        const double neighbourMean = pool.neighbours.gradient / pool.neighbours.area;
        row.gradientRatio = neighbourMean > 0 ? capMean / neighbourMean : std::numeric_limits<double>::infinity();
        row.gaussianOvershoot = pool.overshoot;
        report.rows.push_back(row);
    }
    return report;
}

}  // namespace osdg2::osd
