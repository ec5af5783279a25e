// The export form of a patch table: regular B-spline patches converted to
// bicubic Bezier (by sampling the basis, which carries OpenSubdiv's boundary
// handling), every point a stencil over the base cage.
#include "osdg2/far/export_table.h"

#include "osdg2/stencil/bernstein.h"

#include <cmath>
#include <stdexcept>

namespace osdg2::far {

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

Eigen::Matrix<double, 16, 16> regularToBezier(const PatchTable& table, int patch) {
    const PatchTable::Patch& p = table.GetPatch(patch);
    if (p.kind != PatchKind::Regular || p.numControlPoints != 16)
        throw std::invalid_argument("regularToBezier: patch " + std::to_string(patch) + " is not regular");
    const PtexRange range = ptexRange(p.param);
    // Rows: samples (a, b) at (s, t) = (a/3, b/3). Bernstein * bezier = basis * cv.
    Eigen::Matrix<double, 16, 16> bernstein, basis;
    for (int a = 0; a < 4; ++a)
        for (int b = 0; b < 4; ++b) {
            const int row = a * 4 + b;
            const double s = a / 3.0, t = b / 3.0;
            const stencil::BernsteinValues bs = stencil::evaluateBernstein(3, s), bt = stencil::evaluateBernstein(3, t);
            for (int i = 0; i < 4; ++i)
                for (int j = 0; j < 4; ++j) bernstein(row, i * 4 + j) = bs.value[i] * bt.value[j];
            double weights[16];
            table.EvaluateBasis<double>(patch, range.u0 + s * range.size, range.v0 + t * range.size, weights);
            for (int k = 0; k < 16; ++k) basis(row, k) = weights[k];
        }
    Eigen::Matrix<double, 16, 16> bezier = bernstein.fullPivLu().solve(basis);
    for (int r = 0; r < 16; ++r)
        for (int c = 0; c < 16; ++c)
            if (std::abs(bezier(r, c)) < 1e-14) bezier(r, c) = 0.0;
    return bezier;
}

namespace {

// Appends stencil sum_k coefficient[k] * source stencil sources[k].
class StencilComposer {
public:
    StencilComposer(const StencilTable& source, StencilTable& target)
        : source_(source), target_(target), accumulator_(source.numBaseVertices, 0.0),
          used_(source.numBaseVertices, false) {}

    void append(const int* sources, const double* coefficients, int count) {
        for (int k = 0; k < count; ++k) {
            if (coefficients[k] == 0.0) continue;
            const int s = sources[k];
            for (int e = source_.offsets[s]; e < source_.offsets[s] + source_.sizes[s]; ++e) {
                const int base = source_.indices[e];
                if (!used_[base]) {
                    used_[base] = true;
                    touched_.push_back(base);
                }
                accumulator_[base] += coefficients[k] * source_.weights[e];
            }
        }
        target_.offsets.push_back(static_cast<int>(target_.indices.size()));
        int size = 0;
        for (int base : touched_) {
            if (accumulator_[base] != 0.0) {
                target_.indices.push_back(base);
                target_.weights.push_back(accumulator_[base]);
                ++size;
            }
            accumulator_[base] = 0.0;
            used_[base] = false;
        }
        touched_.clear();
        target_.sizes.push_back(size);
    }

    // Copies source stencil s unchanged.
    void copy(int s) {
        target_.offsets.push_back(static_cast<int>(target_.indices.size()));
        target_.sizes.push_back(source_.sizes[s]);
        target_.indices.insert(target_.indices.end(), source_.indices.begin() + source_.offsets[s],
                               source_.indices.begin() + source_.offsets[s] + source_.sizes[s]);
        target_.weights.insert(target_.weights.end(), source_.weights.begin() + source_.offsets[s],
                               source_.weights.begin() + source_.offsets[s] + source_.sizes[s]);
    }

private:
    const StencilTable& source_;
    StencilTable& target_;
    std::vector<double> accumulator_;
    std::vector<char> used_;
    std::vector<int> touched_;
};

}  // namespace

ExportTable buildExportTable(const PatchTable& table) {
    ExportTable out;
    const StencilTable source = baseCageStencils(table.GetControlPointStencilTable());
    out.stencils.numBaseVertices = source.numBaseVertices;
    StencilComposer composer(source, out.stencils);
    for (int p = 0; p < table.GetNumPatches(); ++p) {
        const PatchTable::Patch& patch = table.GetPatch(p);
        const int* cvs = table.GetPatchControlPoints() + patch.firstControlPoint;
        ExportPatch exported;
        exported.kind = patch.kind;
        exported.degree = patch.degree;
        exported.range = ptexRange(patch.param);
        exported.firstControlPoint = static_cast<int>(out.controlPoints.size());
        exported.numControlPoints = patch.numControlPoints;
        if (patch.kind == PatchKind::Regular) {
            const Eigen::Matrix<double, 16, 16> bezier = regularToBezier(table, p);
            for (int b = 0; b < 16; ++b) {
                const Eigen::Matrix<double, 16, 1> row = bezier.row(b).transpose();
                out.controlPoints.push_back(out.stencils.GetNumStencils());
                composer.append(cvs, row.data(), 16);
            }
        } else {
            for (int k = 0; k < patch.numControlPoints; ++k) {
                out.controlPoints.push_back(out.stencils.GetNumStencils());
                composer.copy(cvs[k]);
            }
        }
        out.patches.push_back(exported);
    }
    return out;
}

}  // namespace osdg2::far
