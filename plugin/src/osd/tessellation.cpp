#include "osdg2/osd/tessellation.h"

#include "osdg2/far/export_table.h"

#include <stdexcept>

namespace osdg2::osd {

namespace {

// Grid parameter i/(N-1) and midpoint parameter (2k+1)/(2(N-1)), rounded
// once from double: exactly 0 and 1 at the ends.
float gridParameter(int i, int samples) { return static_cast<float>(static_cast<double>(i) / (samples - 1)); }
float midParameter(int k, int samples) { return static_cast<float>((2.0 * k + 1.0) / (2.0 * (samples - 1))); }

}  // namespace

TessellationPattern tessellationPattern(const far::PatchTable& table, int samples, TransitionEdges transitions) {
    if (samples < 2 || samples > 1024) throw std::invalid_argument("tessellation: samples must lie in 2..1024");
    const int n = samples, numPatches = table.GetNumPatches();
    const std::size_t grid = static_cast<std::size_t>(n) * n;
    TessellationPattern out;
    out.samples = n;
    out.patchVertices.resize(static_cast<std::size_t>(numPatches) + 1, 0);
    std::vector<int> masks(numPatches, 0);
    std::size_t total = 0, triangles = 0;
    for (int p = 0; p < numPatches; ++p) {
        masks[p] = transitions == TransitionEdges::Split ? table.GetPatch(p).param.GetTransition() : 0;
        const int edges = __builtin_popcount(static_cast<unsigned>(masks[p]));
        out.patchVertices[p] = static_cast<std::uint32_t>(total);
        total += grid + static_cast<std::size_t>(edges) * (n - 1);
        // Every midpoint adds one triangle to the quad it splits.
        triangles += 2 * static_cast<std::size_t>(n - 1) * (n - 1) + static_cast<std::size_t>(edges) * (n - 1);
        if (total > 0xffffffffu) throw std::invalid_argument("tessellation: more than 2^32 vertices");
    }
    out.patchVertices[numPatches] = static_cast<std::uint32_t>(total);
    out.vertices.resize(total);
    out.indices.reserve(3 * triangles);

    for (int p = 0; p < numPatches; ++p) {
        const std::uint32_t base = out.patchVertices[p];
        TessellationSample* vertex = out.vertices.data() + base;
        for (int i = 0; i < n; ++i)
            for (int j = 0; j < n; ++j) *vertex++ = {p, gridParameter(i, n), gridParameter(j, n)};
        // First midpoint of each edge, or none.
        std::uint32_t midpoint[4] = {0, 0, 0, 0};
        bool split[4] = {false, false, false, false};
        std::uint32_t next = base + static_cast<std::uint32_t>(grid);
        for (int edge = 0; edge < 4; ++edge) {
            if (!(masks[p] & (1 << edge))) continue;
            split[edge] = true;
            midpoint[edge] = next;
            next += static_cast<std::uint32_t>(n - 1);
            for (int k = 0; k + 1 < n; ++k) {
                const float m = midParameter(k, n);
                switch (edge) {
                    case 0: *vertex++ = {p, m, 0.0f}; break;
                    case 1: *vertex++ = {p, 1.0f, m}; break;
                    case 2: *vertex++ = {p, m, 1.0f}; break;
                    default: *vertex++ = {p, 0.0f, m}; break;
                }
            }
        }
        const auto gridVertex = [&](int i, int j) { return base + static_cast<std::uint32_t>(i * n + j); };
        for (int i = 0; i + 1 < n; ++i)
            for (int j = 0; j + 1 < n; ++j) {
                // The quad's outline, counterclockwise in (s, t), with the
                // midpoints of the sides that lie on split patch edges.
                std::uint32_t polygon[8];
                int size = 0, apex = -1;
                const auto side = [&](bool onEdge, std::uint32_t mid) {
                    if (!onEdge) return;
                    if (apex < 0) apex = size;
                    polygon[size++] = mid;
                };
                polygon[size++] = gridVertex(i, j);
                side(j == 0 && split[0], midpoint[0] + static_cast<std::uint32_t>(i));
                polygon[size++] = gridVertex(i + 1, j);
                side(i + 1 == n - 1 && split[1], midpoint[1] + static_cast<std::uint32_t>(j));
                polygon[size++] = gridVertex(i + 1, j + 1);
                side(j + 1 == n - 1 && split[2], midpoint[2] + static_cast<std::uint32_t>(i));
                polygon[size++] = gridVertex(i, j + 1);
                side(i == 0 && split[3], midpoint[3] + static_cast<std::uint32_t>(j));
                if (apex < 0) {
                    out.indices.insert(out.indices.end(), {polygon[0], polygon[1], polygon[2], polygon[0], polygon[2],
                                                           polygon[3]});
                    continue;
                }
                // Fan from a midpoint: the polygon is convex and no fan
                // triangle has the midpoint's own side as an edge, so none is
                // degenerate.
                for (int k = 1; k + 1 < size; ++k)
                    out.indices.insert(out.indices.end(), {polygon[apex], polygon[(apex + k) % size],
                                                           polygon[(apex + k + 1) % size]});
            }
    }
    return out;
}

Eigen::Vector3d patchAnchor(const far::PatchTable& table, int patch, const std::vector<Eigen::Vector3d>& basePositions) {
    const far::StencilTable& stencils = table.GetControlPointStencilTable();
    int point = table.GetPatchControlPoints()[table.GetPatch(patch).firstControlPoint];
    while (stencils.sizes[point] > 0 && point >= stencils.numCopies) point = stencils.indices[stencils.offsets[point]];
    return point < stencils.numCopies ? basePositions[point] : Eigen::Vector3d::Zero();
}

CpuTessellation tessellate(const far::PatchTable& table, const std::vector<Eigen::Vector3d>& basePositions,
                           std::shared_ptr<const TessellationPattern> pattern) {
    if (!pattern || pattern->patchVertices.size() != static_cast<std::size_t>(table.GetNumPatches()) + 1)
        throw std::invalid_argument("tessellate: the pattern is not the table's");
    CpuTessellation out;
    out.vertices.resize(pattern->vertices.size());
    out.curvature.resize(pattern->vertices.size());
    for (int p = 0; p < table.GetNumPatches(); ++p) {
        const far::PtexRange range = far::ptexRange(table.GetPatch(p).param);
        const Eigen::Vector3d anchor = patchAnchor(table, p, basePositions);
        const std::vector<Eigen::Vector3d> points = patchPointsRelativeTo(table, p, basePositions, anchor);
        for (std::uint32_t k = pattern->patchVertices[p]; k < pattern->patchVertices[p + 1]; ++k) {
            const TessellationSample& sample = pattern->vertices[k];
            // Exact in double: size is a power of two and u0 a multiple of it.
            const double u = range.u0 + static_cast<double>(sample.s) * range.size;
            const double v = range.v0 + static_cast<double>(sample.t) * range.size;
            out.vertices[k] = evaluatePatch(table, p, points.data(), u, v);
            out.vertices[k].position += anchor;
            out.curvature[k] = curvatureOf(out.vertices[k]);
        }
    }
    out.pattern = std::move(pattern);
    return out;
}

CpuTessellation tessellate(const far::PatchTable& table, const std::vector<Eigen::Vector3d>& basePositions,
                           int samples) {
    return tessellate(table, basePositions, std::make_shared<const TessellationPattern>(tessellationPattern(table, samples)));
}

}  // namespace osdg2::osd
