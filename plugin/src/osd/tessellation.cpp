#include "osdg2/osd/tessellation.h"

#include "osdg2/far/export_table.h"

#include <stdexcept>

namespace osdg2::osd {

double tessellationParameter(int i, int samples) {
    if (i == samples - 1) return 1.0;
    // The shader computes float(i) * (1/(N-1)); the double grid is the exact one.
    return static_cast<double>(i) / (samples - 1);
}

std::vector<std::uint32_t> tessellationIndices(int numPatches, int samples) {
    std::vector<std::uint32_t> indices;
    indices.reserve(6 * static_cast<std::size_t>(samples - 1) * (samples - 1) * numPatches);
    const std::uint32_t n = static_cast<std::uint32_t>(samples);
    for (int p = 0; p < numPatches; ++p) {
        const std::uint32_t base = static_cast<std::uint32_t>(p) * n * n;
        for (std::uint32_t i = 0; i + 1 < n; ++i)
            for (std::uint32_t j = 0; j + 1 < n; ++j) {
                const std::uint32_t v00 = base + i * n + j, v10 = v00 + n, v11 = v00 + n + 1, v01 = v00 + 1;
                indices.insert(indices.end(), {v00, v10, v11, v00, v11, v01});
            }
    }
    return indices;
}

Eigen::Vector3d patchAnchor(const far::PatchTable& table, int patch, const std::vector<Eigen::Vector3d>& basePositions) {
    const far::StencilTable& stencils = table.GetControlPointStencilTable();
    const int first = table.GetPatchControlPoints()[table.GetPatch(patch).firstControlPoint];
    return stencils.sizes[first] > 0 ? basePositions[stencils.indices[stencils.offsets[first]]] : Eigen::Vector3d::Zero();
}

CpuTessellation tessellate(const far::PatchTable& table, const std::vector<Eigen::Vector3d>& basePositions,
                           int samples) {
    if (samples < 2 || samples > 1024) throw std::invalid_argument("tessellate: samples must lie in 2..1024");
    CpuTessellation out;
    out.samples = samples;
    const std::size_t perPatch = static_cast<std::size_t>(samples) * samples;
    out.vertices.resize(perPatch * table.GetNumPatches());
    out.curvature.resize(out.vertices.size());
    for (int p = 0; p < table.GetNumPatches(); ++p) {
        const far::PtexRange range = far::ptexRange(table.GetPatch(p).param);
        const Eigen::Vector3d anchor = patchAnchor(table, p, basePositions);
        const std::vector<Eigen::Vector3d> points = patchPointsRelativeTo(table, p, basePositions, anchor);
        for (int i = 0; i < samples; ++i)
            for (int j = 0; j < samples; ++j) {
                const std::size_t k = perPatch * p + static_cast<std::size_t>(i) * samples + j;
                const double u = range.u0 + tessellationParameter(i, samples) * range.size;
                const double v = range.v0 + tessellationParameter(j, samples) * range.size;
                out.vertices[k] = evaluatePatch(table, p, points.data(), u, v);
                out.vertices[k].position += anchor;
                out.curvature[k] = curvatureOf(out.vertices[k]);
            }
    }
    out.indices = tessellationIndices(table.GetNumPatches(), samples);
    return out;
}

}  // namespace osdg2::osd
