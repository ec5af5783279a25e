// The patch table in the form the exports carry (docs/export-format.md):
// every patch as Bezier or Gregory points, the points shared between patches
// and each a stencil over the base cage, plus the ptex sub-range each patch
// covers and its transition edges.
#pragma once

#include "osdg2/far/patch_table.h"

#include <Eigen/Dense>

#include <functional>
#include <vector>

namespace osdg2::far {

// The ptex face and (u, v) sub-range of a patch: the patch's own parameters
// (s, t) in [0,1]^2 map to ptex (u0 + s*size, v0 + t*size).
struct PtexRange {
    int face = -1;
    double u0 = 0, v0 = 0, size = 1;
};
PtexRange ptexRange(const OpenSubdiv::Far::PatchParam& param);

// The bicubic Bezier points of a bicubic patch given by its basis:
// bezier[b] = sum_k M(b, k) cv[k], b = i*4 + j with i the s index, from
// basis(s, t, weights) (numPoints weights at the patch's own (s, t)) sampled
// on a 4 x 4 grid and the Bernstein system solved. Exact for any basis that
// spans bicubic polynomials (B-splines with boundary masks, bilinear).
// Entries below 1e-14 in magnitude are round-off and are set to zero.
Eigen::MatrixXd bicubicBezierFromBasis(int numPoints,
                                       const std::function<void(double s, double t, double* weights)>& basis);

// regularToBezier: that conversion for regular (B-spline) patch `patch` of
// `table` through PatchTable::EvaluateBasis, so that boundary and crease
// patches (OpenSubdiv's boundary masks) convert exactly. Throws
// std::invalid_argument for a non-regular patch.
Eigen::Matrix<double, 16, 16> regularToBezier(const PatchTable& table, int patch);

// Every patch of a PatchTable in the table's patch order, with the table's
// own shared control points: regular patches as their 16 bicubic B-spline
// points (Far's order) with Far's boundary mask, biseptic as their 64 Bezier
// points, Gregory as OpenSubdiv's 20 Gregory basis points. Patch p's points
// are stencils controlPoints[firstControlPoint .. + numControlPoints) of
// `stencils`: the table's control points that some patch uses, in the
// table's order (the empty stencils of replaced Gregory points dropped), so
// neighbouring patches share their B-spline points and neighbouring caps
// their edge points as in the table.
struct ExportPatch {
    PatchKind kind;
    int degree;  // 3, 7, or -1 (Gregory basis)
    PtexRange range;
    int level;       // size = 2^-level, u0 = uIndex * size, v0 = vIndex * size
    int uIndex, vIndex;
    int boundary;    // Far::PatchParam::GetBoundary(): regular patches, bit e set: edge e is a boundary
    int transition;  // Far::PatchParam::GetTransition(): bit e set: the neighbour across edge e is one level finer
    int firstControlPoint, numControlPoints;
};
struct ExportTable {
    StencilTable stencils;  // base cage -> every exported point (weightsFloat left empty)
    std::vector<int> controlPoints;
    std::vector<ExportPatch> patches;
};
// Throws std::invalid_argument for a low-pass table (PatchTableOptions::lowPassModes).
ExportTable buildExportTable(const PatchTable& table);

// Where ptex face f comes from: base face baseFace, and for a non-quad face
// the corner (its vertex index) the ptex sub-face lies at; -1 for quads.
struct PtexFaceOrigin {
    int baseFace, corner;
};
std::vector<PtexFaceOrigin> ptexFaceOrigins(const OpenSubdiv::Far::TopologyRefiner& refiner);

}  // namespace osdg2::far
