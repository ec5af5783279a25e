#include "osdg2/osd/low_pass.h"

#include "osdg2/far/export_table.h"
#include "osdg2/osd/cpu_evaluator.h"

#include <algorithm>
#include <stdexcept>

namespace osdg2::osd {

namespace {

// The filtered table's patches that read a filtered point (a cap point).
std::vector<char> patchesTakingFilteredPoints(const far::PatchTable& table) {
    const int firstCapPoint = table.GetControlPointStencilTable().caps.firstPoint;
    std::vector<char> affected(table.GetNumPatchesTotal(), 0);
    for (int p = 0; p < table.GetNumPatchesTotal(); ++p) {
        const far::PatchTable::Patch& patch = table.GetPatch(p);
        const int* indices = table.GetPatchControlPoints() + patch.firstControlPoint;
        affected[p] = patch.kind == far::PatchKind::BisepticModes ||
                      std::any_of(indices, indices + patch.numControlPoints,
                                  [&](int index) { return index >= firstCapPoint; });
    }
    return affected;
}

}  // namespace

LowPassDisplacement measureLowPassDisplacement(const far::PatchTable& filtered, const far::PatchTable& unfiltered,
                                               const std::vector<Eigen::Vector3d>& basePositions,
                                               int samplesPerEdge) {
    if (filtered.GetLowPassModes() < 0) throw std::invalid_argument("measureLowPassDisplacement: not a low-pass table");
    if (filtered.GetNumPatchesTotal() != unfiltered.GetNumPatchesTotal())
        throw std::invalid_argument("measureLowPassDisplacement: the tables' patches differ (other isolation levels?)");
    Eigen::AlignedBox3d box;
    for (const Eigen::Vector3d& p : basePositions) box.extend(p);
    const double diagonal = std::max(box.diagonal().norm(), 1e-300);
    const std::vector<Eigen::Vector3d> pointsF = controlPoints(filtered, basePositions);
    const std::vector<Eigen::Vector3d> pointsU = controlPoints(unfiltered, basePositions);
    const std::vector<char> affected = patchesTakingFilteredPoints(filtered);
    const far::PatchMap map(filtered);
    LowPassDisplacement result;
    const int n = std::max(samplesPerEdge, 2);
    for (int p = 0; p < filtered.GetNumPatchesTotal(); ++p) {
        if (!affected[p]) continue;
        ++result.patches;
        const far::PtexRange range = far::ptexRange(filtered.GetPatch(p).param);
        auto displacement = [&](double u, double v) {
            return (evaluate(filtered, pointsF, p, u, v).position - evaluate(unfiltered, pointsU, p, u, v).position)
                       .norm() /
                   diagonal;
        };
        for (int i = 0; i < n; ++i)
            for (int j = 0; j < n; ++j) {
                const double s = static_cast<double>(i) / (n - 1), t = static_cast<double>(j) / (n - 1);
                const double u = range.u0 + s * range.size, v = range.v0 + t * range.size;
                const double moved = displacement(u, v);
                result.largest = std::max(result.largest, moved);
                ++result.samples;
                // An edge sample: is the patch across it one the filter left?
                const bool edgeU = i == 0 || i == n - 1, edgeV = j == 0 || j == n - 1;
                if (!edgeU && !edgeV) continue;
                const double step = 1e-3 * range.size;
                const double du = edgeU ? (i == 0 ? -step : step) : 0.0, dv = edgeV ? (j == 0 ? -step : step) : 0.0;
                const double uo = u + du, vo = v + dv;
                if (uo <= 0.0 || uo >= 1.0 || vo <= 0.0 || vo >= 1.0) continue;
                const far::PatchMap::Handle* across = map.FindPatch(range.face, uo, vo);
                if (!across || affected[across->patchIndex]) continue;
                ++result.boundarySamples;
                result.boundary = std::max(result.boundary, moved);
            }
    }
    return result;
}

}  // namespace osdg2::osd
