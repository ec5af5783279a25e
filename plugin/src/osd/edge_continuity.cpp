#include "osdg2/osd/edge_continuity.h"

#include "osdg2/osd/tessellation.h"
#include "osdg2/stencil/bernstein.h"
#include "osdg2/stencil/continuity.h"

#include <opensubdiv/sdc/crease.h>

#include <algorithm>
#include <cmath>

namespace osdg2::osd {

namespace Far = OpenSubdiv::Far;

namespace {

using PointLong = Eigen::Matrix<long double, 3, 1>;

// Position and derivatives of a biseptic or interior regular patch (its
// B-spline net in Bezier form) summed in long double from points in long
// double, as LimitSample: false for the other patches. On the bishop's small,
// nearly flat caps the normal part of the second derivatives is 1e-7 of
// their size, and double evaluation alone (even from points rounded to double
// near the patch, errors of 2e-19) moves their curvature by 1e-8 of 1/D.
bool evaluateInLongDouble(const far::PatchTable& table, int patch, const std::vector<PointLong>& points, double u,
                          double v, LimitSample& sample) {
    const far::PatchTable::Patch& p = table.GetPatch(patch);
    int degree = 0;
    std::vector<PointLong> net;
    if (p.kind == far::PatchKind::Biseptic) {
        degree = 7;
        net = points;
    } else if (p.kind == far::PatchKind::BisepticModes) {
        degree = 7;
        net.resize(64);
        instantiatePatch<long double>(table, patch, points.data(), net.data());
    } else if (p.kind == far::PatchKind::Regular && p.param.GetBoundary() == 0) {
        // Far's regular patch: point 4 * row + column, the column along u.
        degree = 3;
        net.assign(16, PointLong::Zero());
        const Eigen::Matrix<long double, 4, 4>& q = stencil::bsplineToBezier<long double>();
        for (int i = 0; i < 4; ++i)
            for (int j = 0; j < 4; ++j)
                for (int r = 0; r < 4; ++r)
                    for (int c = 0; c < 4; ++c) net[i * 4 + j] += q(i, r) * q(j, c) * points[4 * c + r];
    } else {
        return false;
    }
    double s = u, t = v;
    p.param.Normalize(s, t);
    // EvaluateBasis's derivative scale (far::PatchTable::EvaluateBasis).
    const long double scale = static_cast<long double>(1 << p.param.GetDepth());
    const auto bu = stencil::evaluateBernstein<long double>(degree, s);
    const auto bv = stencil::evaluateBernstein<long double>(degree, t);
    PointLong sums[6];
    for (PointLong& sum : sums) sum.setZero();
    for (int i = 0; i <= degree; ++i)
        for (int j = 0; j <= degree; ++j) {
            const PointLong& point = net[i * (degree + 1) + j];
            sums[0] += bu.value[i] * bv.value[j] * point;
            sums[1] += scale * bu.first[i] * bv.value[j] * point;
            sums[2] += scale * bu.value[i] * bv.first[j] * point;
            sums[3] += scale * scale * bu.second[i] * bv.value[j] * point;
            sums[4] += scale * scale * bu.first[i] * bv.first[j] * point;
            sums[5] += scale * scale * bu.value[i] * bv.second[j] * point;
        }
    Eigen::Vector3d* outputs[6] = {&sample.position, &sample.du, &sample.dv, &sample.duu, &sample.duv, &sample.dvv};
    for (int o = 0; o < 6; ++o) *outputs[o] = sums[o].cast<double>();
    return true;
}

}  // namespace

LimitSample evaluateForCurvature(const far::PatchTable& table, int patch, const Eigen::Vector3d* points, double u,
                                 double v) {
    LimitSample sample = evaluatePatch(table, patch, points, u, v);
    if (table.GetPatch(patch).kind != far::PatchKind::Gregory) return sample;
    const far::PatchTable::Patch& p = table.GetPatch(patch);
    double u0 = 0, v0 = 0;
    p.param.Unnormalize(u0, v0);
    const double size = p.param.GetParamFraction(), h = 1e-5 * size;
    // Step into the patch so that both samples lie on it.
    const double su = (u + h <= u0 + size) ? h : -h, sv = (v + h <= v0 + size) ? h : -h;
    const LimitSample atU = evaluatePatch(table, patch, points, u + su, v);
    const LimitSample atV = evaluatePatch(table, patch, points, u, v + sv);
    // Steps are in ptex units; the derivatives are with respect to
    // EvaluateBasis's parameters, d/dw = r d/du with r = size * 2^depth.
    const double r = size * (1 << p.param.GetDepth());
    sample.duu = r * (atU.du - sample.du) / su;
    sample.duv = 0.5 * r * ((atU.dv - sample.dv) / su + (atV.du - sample.du) / sv);
    sample.dvv = r * (atV.dv - sample.dv) / sv;
    return sample;
}

std::vector<SharedEdge> sharedEdges(const far::PatchTable& table, far::PatchKind kind, int samplesPerEdge,
                                    bool bothSides) {
    std::vector<SharedEdge> edges;
    const Far::TopologyRefiner& refiner = table.GetRefiner();
    static const int cornerU[4] = {0, 1, 1, 0}, cornerV[4] = {0, 0, 1, 1};
    for (int patch = 0; patch < table.GetNumPatchesTotal(); ++patch) {
        const far::PatchTable::Patch& a = table.GetPatch(patch);
        if (a.levelFace < 0) continue;
        const Far::TopologyLevel& level = refiner.GetLevel(a.level);
        const Far::ConstIndexArray faceVertices = level.GetFaceVertices(a.levelFace);
        const far::PatchTable::FaceDomain da = table.GetFaceDomain(a.level, a.levelFace);
        for (int e = 0; e < 4; ++e) {
            const Far::Index v0 = faceVertices[e], v1 = faceVertices[(e + 1) % 4];
            const Far::Index levelEdge = level.FindEdge(v0, v1);
            const Far::ConstIndexArray edgeFaces = level.GetEdgeFaces(levelEdge);
            if (edgeFaces.size() != 2) continue;
            const Far::Index other = edgeFaces[0] == a.levelFace ? edgeFaces[1] : edgeFaces[0];
            const int neighbour = table.FindPatchOnFace(a.level, other);
            if (neighbour < 0) continue;
            const far::PatchTable::Patch& b = table.GetPatch(neighbour);
            if (bothSides ? (a.kind != kind || b.kind != kind) : (a.kind != kind && b.kind != kind)) continue;
            if (b.levelFace >= 0 && neighbour < patch) continue;  // each edge once
            const Far::ConstIndexArray otherVertices = level.GetFaceVertices(other);
            int c0 = 0, c1 = 0;
            for (int i = 0; i < 4; ++i) {
                if (otherVertices[i] == v0) c0 = i;
                if (otherVertices[i] == v1) c1 = i;
            }
            const far::PatchTable::FaceDomain db = table.GetFaceDomain(a.level, other);
            SharedEdge shared;
            shared.patchA = patch;
            shared.patchB = neighbour;
            shared.infinitelySharp = level.GetEdgeSharpness(levelEdge) >= OpenSubdiv::Sdc::Crease::SHARPNESS_INFINITE;
            const int e1 = (e + 1) % 4;
            for (int s = 0; s < samplesPerEdge; ++s) {
                const double t = static_cast<double>(s) / (samplesPerEdge - 1);
                shared.a.emplace_back(da.u0 + da.size * (cornerU[e] + t * (cornerU[e1] - cornerU[e])),
                                      da.v0 + da.size * (cornerV[e] + t * (cornerV[e1] - cornerV[e])));
                shared.b.emplace_back(db.u0 + db.size * (cornerU[c0] + t * (cornerU[c1] - cornerU[c0])),
                                      db.v0 + db.size * (cornerV[c0] + t * (cornerV[c1] - cornerV[c0])));
            }
            edges.push_back(std::move(shared));
        }
    }
    return edges;
}

EdgeGap measureEdgeContinuity(const far::PatchTable& table, const std::vector<Eigen::Vector3d>& basePositions,
                              far::PatchKind kind, int samplesPerEdge, bool bothSides) {
    EdgeGap gap;
    Eigen::AlignedBox3d box;
    for (const Eigen::Vector3d& p : basePositions) box.extend(p);
    const double diagonal = std::max(box.diagonal().norm(), 1e-300);
    for (const SharedEdge& edge : sharedEdges(table, kind, samplesPerEdge, bothSides)) {
        // The origin is patch A's first control point (taken relative to its
        // anchor first), so that both sides' points are small numbers and
        // keep the patches' digits.
        const Eigen::Vector3d anchor = patchAnchor(table, edge.patchA, basePositions);
        const Eigen::Vector3d origin = anchor + patchPointsRelativeTo(table, edge.patchA, basePositions, anchor)[0];
        const std::vector<PointLong> pointsA =
            patchPointsRelativeTo<long double>(table, edge.patchA, basePositions, origin);
        const std::vector<PointLong> pointsB =
            patchPointsRelativeTo<long double>(table, edge.patchB, basePositions, origin);
        // Biseptic and interior regular patches in long double; the others
        // (Gregory, boundary) from their points rounded to double.
        auto rounded = [](const std::vector<PointLong>& points) {
            std::vector<Eigen::Vector3d> doubles(points.size());
            for (std::size_t k = 0; k < points.size(); ++k) doubles[k] = points[k].cast<double>();
            return doubles;
        };
        const std::vector<Eigen::Vector3d> roundedA = rounded(pointsA), roundedB = rounded(pointsB);
        auto sampleOf = [&](int patch, const std::vector<PointLong>& points, const std::vector<Eigen::Vector3d>& doubles,
                            const Eigen::Vector2d& uv) {
            LimitSample sample;
            if (evaluateInLongDouble(table, patch, points, uv.x(), uv.y(), sample)) return sample;
            return evaluateForCurvature(table, patch, doubles.data(), uv.x(), uv.y());
        };
        if (edge.infinitelySharp) {
            ++gap.creaseEdges;
            for (std::size_t s = 0; s < edge.a.size(); ++s) {
                const LimitSample sa = sampleOf(edge.patchA, pointsA, roundedA, edge.a[s]);
                const LimitSample sb = sampleOf(edge.patchB, pointsB, roundedB, edge.b[s]);
                gap.creasePosition = std::max(gap.creasePosition, (sa.position - sb.position).norm() / diagonal);
            }
            continue;
        }
        ++gap.edges;
        // The gap is relative to the curvature along this edge (both sides,
        // every sample), floored by 1/D on flat regions.
        double edgeScale = 1.0 / diagonal, edgeGap = 0.0;
        for (std::size_t s = 0; s < edge.a.size(); ++s) {
            const LimitSample sa = sampleOf(edge.patchA, pointsA, roundedA, edge.a[s]);
            const LimitSample sb = sampleOf(edge.patchB, pointsB, roundedB, edge.b[s]);
            const auto ka = stencil::curvatureTensor({sa.position, sa.du, sa.dv, sa.duu, sa.duv, sa.dvv});
            const auto kb = stencil::curvatureTensor({sb.position, sb.du, sb.dv, sb.duu, sb.duv, sb.dvv});
            edgeScale = std::max({edgeScale, ka.tensor.norm(), kb.tensor.norm()});
            edgeGap = std::max(edgeGap, (ka.tensor - kb.tensor).norm());
            gap.position = std::max(gap.position, (sa.position - sb.position).norm() / diagonal);
            gap.normalAngle = std::max(gap.normalAngle, std::atan2(ka.normal.cross(kb.normal).norm(),
                                                                   ka.normal.dot(kb.normal)));
            ++gap.samples;
        }
        gap.curvature = std::max(gap.curvature, edgeGap / edgeScale);
    }
    return gap;
}

BoundaryCurveGap measureBoundaryCurves(const far::PatchTable& table, const std::vector<Eigen::Vector3d>& basePositions,
                                       int samplesPerEdge) {
    BoundaryCurveGap gap;
    const Far::TopologyRefiner& refiner = table.GetRefiner();
    std::vector<int> levelOffsets{0};  // control point of level vertex v: levelOffsets[level] + v
    for (int level = 0; level <= refiner.GetMaxLevel(); ++level)
        levelOffsets.push_back(levelOffsets.back() + refiner.GetLevel(level).GetNumVertices());
    const std::vector<Eigen::Vector3d> points = controlPoints(table, basePositions);
    Eigen::AlignedBox3d box;
    for (const Eigen::Vector3d& p : basePositions) box.extend(p);
    const double diagonal = std::max(box.diagonal().norm(), 1e-300);
    static const int cornerU[4] = {0, 1, 1, 0}, cornerV[4] = {0, 0, 1, 1};
    for (int patch = 0; patch < table.GetNumPatchesTotal(); ++patch) {
        const far::PatchTable::Patch& p = table.GetPatch(patch);
        if (p.levelFace < 0 || p.kind != far::PatchKind::Biseptic) continue;
        const Far::TopologyLevel& level = refiner.GetLevel(p.level);
        auto dividing = [&](Far::Index edge) {
            return level.IsEdgeBoundary(edge) ||
                   level.GetEdgeSharpness(edge) >= OpenSubdiv::Sdc::Crease::SHARPNESS_INFINITE;
        };
        // The neighbour of `vertex` along its other dividing edge than the one to `from`.
        auto along = [&](Far::Index vertex, Far::Index from) {
            for (Far::Index edge : level.GetVertexEdges(vertex)) {
                if (!dividing(edge)) continue;
                const Far::ConstIndexArray ends = level.GetEdgeVertices(edge);
                const Far::Index other = ends[0] == vertex ? ends[1] : ends[0];
                if (other != from) return other;
            }
            return Far::INDEX_INVALID;
        };
        const Far::ConstIndexArray faceVertices = level.GetFaceVertices(p.levelFace);
        const far::PatchTable::FaceDomain domain = table.GetFaceDomain(p.level, p.levelFace);
        for (int e = 0; e < 4; ++e) {
            const Far::Index v0 = faceVertices[e], v1 = faceVertices[(e + 1) % 4];
            if (!dividing(level.FindEdge(v0, v1))) continue;
            const Far::Index before = along(v0, v1), after = along(v1, v0);
            if (before == Far::INDEX_INVALID || after == Far::INDEX_INVALID) continue;
            const Eigen::Vector3d polygon[4] = {points[levelOffsets[p.level] + before], points[levelOffsets[p.level] + v0],
                                                points[levelOffsets[p.level] + v1], points[levelOffsets[p.level] + after]};
            ++gap.edges;
            const int e1 = (e + 1) % 4;
            for (int s = 0; s < samplesPerEdge; ++s) {
                const double t = static_cast<double>(s) / (samplesPerEdge - 1), t2 = t * t, t3 = t2 * t;
                const Eigen::Vector3d curve = ((1 - t) * (1 - t) * (1 - t) * polygon[0] +
                                               (3 * t3 - 6 * t2 + 4) * polygon[1] +
                                               (-3 * t3 + 3 * t2 + 3 * t + 1) * polygon[2] + t3 * polygon[3]) /
                                              6.0;
                const double u = domain.u0 + domain.size * (cornerU[e] + t * (cornerU[e1] - cornerU[e]));
                const double v = domain.v0 + domain.size * (cornerV[e] + t * (cornerV[e1] - cornerV[e]));
                gap.distance = std::max(gap.distance, (evaluate(table, points, patch, u, v).position - curve).norm() / diagonal);
            }
        }
    }
    return gap;
}

}  // namespace osdg2::osd
