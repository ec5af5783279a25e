// Uniform tessellation of a patch table: one sample pattern (patch, s, t)
// with its triangles for every back end (tessellationPattern), evaluated on
// the CPU in double here (tessellate, tessellateVertices: each patch's grid
// by tensor products; tessellatePerPoint: every vertex on its own, the
// reference) and on the device by vk::Evaluator::Tessellate, and by
// `osdg2 tessellate`.
//
// Watertight at T-junctions: where a patch borders patches one level finer
// (Far::PatchParam::GetTransition(), one bit per edge), the coarse patch
// also samples the N-1 midpoints of that edge, so that both sides meet at the
// same points of the limit surface and no triangle edge ends inside another.
#pragma once

#include "osdg2/far/patch_table.h"
#include "osdg2/osd/cpu_evaluator.h"

#include <Eigen/Dense>

#include <cstdint>
#include <memory>
#include <vector>

namespace osdg2::osd {

// One sample: a patch of the table and (s, t) in [0,1]^2 of the patch itself
// (ptex u = u0 + s * size, as far::ptexRange). Float, so that every back end
// evaluates exactly the same parameters.
struct TessellationSample {
    int patch;
    float s, t;
};

// The pattern for N samples per patch edge. Patch p owns vertices
// [patchVertices[p], patchVertices[p+1]): first its N x N grid, vertex
// i*N + j at (s, t) = (i, j)/(N-1) (exactly 0 and 1 on the edges), then, for
// each transition edge in Far's edge order (0: t = 0, 1: s = 1, 2: t = 1,
// 3: s = 0), the N-1 midpoints (2k+1)/(2(N-1)) between its grid samples, in
// the order of increasing s or t. Triangles are counterclockwise in (s, t)
// (their normals agree with du x dv): two per grid quad, and a quad with
// midpoints on its sides is fanned from its first midpoint (3 triangles with
// one midpoint, 4 with two). Vertices are per patch (not merged); samples of
// neighbouring patches at the same point carry the same position up to
// rounding.
struct TessellationPattern {
    int samples = 0;  // N
    std::vector<TessellationSample> vertices;
    std::vector<std::uint32_t> patchVertices;  // GetNumPatchesTotal() + 1 offsets
    std::vector<std::uint32_t> indices;        // 3 per triangle
};

enum class TransitionEdges {
    Split,   // midpoints on transition edges: watertight
    Ignore,  // the plain N x N grid on every patch: cracks at T-junctions (a negative control for tests)
};

// The pattern of `table` for N = samples per patch edge, 2..1024
// (std::invalid_argument otherwise, or when the mesh would need more than
// 2^32 vertices). With a patch range [firstPatch, endPatch) (endPatch -1:
// the last patch), the patches outside it get no vertices and no triangles
// (patchVertices[p] == patchVertices[p+1]), so that a large table can be
// tessellated a range at a time; the range must lie in the table
// (std::invalid_argument).
TessellationPattern tessellationPattern(const far::PatchTable& table, int samples,
                                        TransitionEdges transitions = TransitionEdges::Split, int firstPatch = 0,
                                        int endPatch = -1);

// Limit samples of a pattern, one per pattern vertex (curvature alike).
struct CpuTessellation {
    std::shared_ptr<const TessellationPattern> pattern;
    std::vector<LimitSample> vertices;
    std::vector<Curvature> curvature;
};

// Which threads evaluate a tessellation: the caller's, OpenMP's
// (OmpEvaluator::SetNumThreads) or oneTBB's (TbbEvaluator::SetNumThreads).
// Patches are split among them; the results do not depend on the choice.
enum class CpuThreads { Serial, Omp, Tbb };

// Evaluates `pattern` (made for `table`) from the base positions in double,
// each patch from its points relative to its anchor (patchAnchor,
// patchPointsRelativeTo) so that the derivatives of small patches keep their
// digits. A regular or biseptic patch's N x N grid is two small matrix
// products per quantity, B_u C B_v^T, with the basis matrices of the
// pattern's parameters computed once per call (the boundary rule of regular
// patches applied to C); its transition midpoints and Gregory patches are
// evaluated point by point. Equal to tessellatePerPoint to rounding
// (tests/tessellation_test.cpp). The reference for vk::Evaluator::Tessellate.
// Throws std::invalid_argument when the pattern is not the table's.
CpuTessellation tessellate(const far::PatchTable& table, const std::vector<Eigen::Vector3d>& basePositions,
                           std::shared_ptr<const TessellationPattern> pattern, CpuThreads threads = CpuThreads::Serial);
// The same with tessellationPattern(table, samples).
CpuTessellation tessellate(const far::PatchTable& table, const std::vector<Eigen::Vector3d>& basePositions,
                           int samples, CpuThreads threads = CpuThreads::Serial);

// Today's reference: every pattern vertex evaluated on its own
// (evaluatePatch, then curvatureOf), serially. Same contract as tessellate.
CpuTessellation tessellatePerPoint(const far::PatchTable& table, const std::vector<Eigen::Vector3d>& basePositions,
                                   std::shared_ptr<const TessellationPattern> pattern);

// What tessellateVertices computes: positions and unit normals, or also the
// mean and Gaussian curvature and the principal curvatures k1 >= k2 (with
// respect to that normal).
enum class VertexAttributes { PositionNormal, Curvature };

// Float vertex attributes of a pattern, as a renderer uploads them: one entry
// per pattern vertex, in the pattern's order.
struct TessellationVertices {
    std::vector<float> positions;  // x, y, z per vertex
    std::vector<float> normals;    // unit du x dv per vertex
    std::vector<float> curvature;  // H, K, k1, k2 per vertex (VertexAttributes::Curvature), else empty
};

// tessellate's evaluation (tensor products in double, the same values)
// stored as float, with no derivatives or principal directions kept.
TessellationVertices tessellateVertices(const far::PatchTable& table, const std::vector<Eigen::Vector3d>& basePositions,
                                        const TessellationPattern& pattern,
                                        VertexAttributes attributes = VertexAttributes::PositionNormal,
                                        CpuThreads threads = CpuThreads::Serial);

// The base vertex a patch's points are taken relative to: the first base
// vertex of its first control point's stencil (osd::measureEdgeContinuity
// starts its origin from it).
Eigen::Vector3d patchAnchor(const far::PatchTable& table, int patch, const std::vector<Eigen::Vector3d>& basePositions);

}  // namespace osdg2::osd
