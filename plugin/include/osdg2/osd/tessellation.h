// Uniform tessellation on the CPU (double): every patch sampled on an N x N
// grid of its own (s, t), the reference for vk::VkEvaluator::Tessellate and
// the `--backend cpu` path of `osdg2 tessellate`.
#pragma once

#include "osdg2/far/patch_table.h"
#include "osdg2/osd/cpu_evaluator.h"

#include <Eigen/Dense>

#include <cstdint>
#include <vector>

namespace osdg2::osd {

// Sample (i, j) of the grid, i along the patch's s: s = i/(N-1), exactly 0
// and 1 on the edges (as the shader computes it).
double tessellationParameter(int i, int samples);

// Patch p's vertex i*N+j is vertices[p*N*N + i*N + j] (curvature alike);
// triangles (i,j),(i+1,j),(i+1,j+1) and (i,j),(i+1,j+1),(i,j+1) per grid quad,
// 6 (N-1)^2 indices per patch in patch order: counterclockwise in (s, t), so
// that the triangle normals agree with du x dv.
struct CpuTessellation {
    int samples = 0;
    std::vector<LimitSample> vertices;
    std::vector<Curvature> curvature;
    std::vector<std::uint32_t> indices;
};

// Every patch of `table` from the base positions, each patch evaluated from
// its points relative to its anchor (patchAnchor, patchPointsRelativeTo) so
// that the derivatives of small patches keep their digits. samples must lie
// in 2..1024 (std::invalid_argument otherwise).
CpuTessellation tessellate(const far::PatchTable& table, const std::vector<Eigen::Vector3d>& basePositions,
                           int samples);

// The base vertex a patch's points are taken relative to: the first base
// vertex of its first control point's stencil (the VkEvaluator's anchor, and
// the origin osd::measureEdgeContinuity uses).
Eigen::Vector3d patchAnchor(const far::PatchTable& table, int patch, const std::vector<Eigen::Vector3d>& basePositions);

// The index buffer alone, for numPatches patches of N x N vertices.
std::vector<std::uint32_t> tessellationIndices(int numPatches, int samples);

}  // namespace osdg2::osd
