// The export form of a patch table: regular B-spline patches converted to
// bicubic Bezier (by sampling the basis, which carries OpenSubdiv's boundary
// handling), the points shared between patches, every point a stencil over
// the base cage.
#include "osdg2/far/export_table.h"

#include "osdg2/stencil/bernstein.h"

#include <opensubdiv/far/ptexIndices.h>

#include <cmath>
#include <stdexcept>
#include <string>

namespace osdg2::far {

namespace Far = OpenSubdiv::Far;

PtexRange ptexRange(const Far::PatchParam& param) {
    PtexRange range;
    range.face = param.GetFaceId();
    double u = 0.0, v = 0.0;
    param.Unnormalize(u, v);
    range.u0 = u;
    range.v0 = v;
    range.size = param.GetParamFraction();
    return range;
}

Eigen::MatrixXd bicubicBezierFromBasis(int numPoints,
                                       const std::function<void(double s, double t, double* weights)>& basis) {
    // Rows: samples (a, b) at (s, t) = (a/3, b/3). Bernstein * bezier = sampled basis.
    Eigen::Matrix<double, 16, 16> bernstein;
    Eigen::MatrixXd sampled(16, numPoints);
    std::vector<double> weights(static_cast<std::size_t>(numPoints));
    for (int a = 0; a < 4; ++a)
        for (int b = 0; b < 4; ++b) {
            const int row = a * 4 + b;
            const double s = a / 3.0, t = b / 3.0;
            const stencil::BernsteinValues bs = stencil::evaluateBernstein(3, s), bt = stencil::evaluateBernstein(3, t);
            for (int i = 0; i < 4; ++i)
                for (int j = 0; j < 4; ++j) bernstein(row, i * 4 + j) = bs.value[i] * bt.value[j];
            basis(s, t, weights.data());
            for (int k = 0; k < numPoints; ++k) sampled(row, k) = weights[k];
        }
    Eigen::MatrixXd bezier = bernstein.fullPivLu().solve(sampled);
    for (int r = 0; r < bezier.rows(); ++r)
        for (int c = 0; c < bezier.cols(); ++c)
            if (std::abs(bezier(r, c)) < 1e-14) bezier(r, c) = 0.0;
    return bezier;
}

Eigen::Matrix<double, 16, 16> regularToBezier(const PatchTable& table, int patch) {
    const PatchTable::Patch& p = table.GetPatch(patch);
    if (p.kind != PatchKind::Regular || p.numControlPoints != 16)
        throw std::invalid_argument("regularToBezier: patch " + std::to_string(patch) + " is not regular");
    const PtexRange range = ptexRange(p.param);
    return bicubicBezierFromBasis(16, [&](double s, double t, double* weights) {
        table.EvaluateBasis<double>(patch, range.u0 + s * range.size, range.v0 + t * range.size, weights);
    });
}

namespace {

int levelOf(double size) {
    int level = 0;
    while (level < 31 && std::ldexp(1.0, -level) > size) ++level;
    return level;
}

}  // namespace

ExportTable buildExportTable(const PatchTable& table) {
    if (table.GetLowPassModes() >= 0)
        throw std::invalid_argument("export: a low-pass table's mode patches have no form in the export format");
    ExportTable out;
    // One stage over the base cage, the export format's form.
    const StencilTable source = baseCageStencils(table.GetControlPointStencilTable());
    // The points some patch uses, renumbered in the table's order.
    std::vector<int> renumbered(static_cast<std::size_t>(source.GetNumStencils()), -1);
    for (int p = 0; p < table.GetNumPatchesTotal(); ++p) {
        const PatchTable::Patch& patch = table.GetPatch(p);
        for (int k = 0; k < patch.numControlPoints; ++k)
            renumbered[table.GetPatchControlPoints()[patch.firstControlPoint + k]] = 0;
    }
    out.stencils.numBaseVertices = source.numBaseVertices;
    for (int c = 0; c < source.GetNumStencils(); ++c) {
        if (renumbered[c] < 0) continue;
        renumbered[c] = out.stencils.GetNumStencils();
        out.stencils.offsets.push_back(static_cast<int>(out.stencils.indices.size()));
        out.stencils.sizes.push_back(source.sizes[c]);
        const auto first = static_cast<std::size_t>(source.offsets[c]), last = first + source.sizes[c];
        out.stencils.indices.insert(out.stencils.indices.end(), source.indices.begin() + first, source.indices.begin() + last);
        out.stencils.weights.insert(out.stencils.weights.end(), source.weights.begin() + first, source.weights.begin() + last);
    }
    for (int p = 0; p < table.GetNumPatchesTotal(); ++p) {
        const PatchTable::Patch& patch = table.GetPatch(p);
        ExportPatch exported;
        exported.kind = patch.kind;
        exported.degree = patch.degree;
        exported.range = ptexRange(patch.param);
        exported.level = levelOf(exported.range.size);
        exported.uIndex = static_cast<int>(std::lround(exported.range.u0 / exported.range.size));
        exported.vIndex = static_cast<int>(std::lround(exported.range.v0 / exported.range.size));
        exported.boundary = patch.kind == PatchKind::Regular ? patch.param.GetBoundary() : 0;
        exported.transition = patch.param.GetTransition();
        exported.firstControlPoint = static_cast<int>(out.controlPoints.size());
        exported.numControlPoints = patch.numControlPoints;
        for (int k = 0; k < patch.numControlPoints; ++k)
            out.controlPoints.push_back(renumbered[table.GetPatchControlPoints()[patch.firstControlPoint + k]]);
        out.patches.push_back(exported);
    }
    return out;
}

std::vector<PtexFaceOrigin> ptexFaceOrigins(const Far::TopologyRefiner& refiner) {
    const Far::TopologyLevel& base = refiner.GetLevel(0);
    const Far::PtexIndices ptex(refiner);
    std::vector<PtexFaceOrigin> origins(static_cast<std::size_t>(ptex.GetNumFaces()), PtexFaceOrigin{-1, -1});
    for (int face = 0; face < base.GetNumFaces(); ++face) {
        const int first = ptex.GetFaceId(face), corners = base.GetFaceVertices(face).size();
        if (corners == 4) {
            origins[first] = {face, -1};
        } else {
            for (int corner = 0; corner < corners; ++corner) origins[first + corner] = {face, corner};
        }
    }
    return origins;
}

}  // namespace osdg2::far
