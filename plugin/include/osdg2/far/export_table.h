// The patch table in the form the exports carry (docs/export-format.md):
// every patch as Bezier or Gregory points, each point a stencil over the base
// cage, plus the ptex sub-range each patch covers.
#pragma once

#include "osdg2/far/patch_table.h"

#include <Eigen/Dense>

#include <vector>

namespace osdg2::far {

// The ptex face and (u, v) sub-range of a patch: the patch's own parameters
// (s, t) in [0,1]^2 map to ptex (u0 + s*size, v0 + t*size).
struct PtexRange {
    int face = -1;
    double u0 = 0, v0 = 0, size = 1;
};
PtexRange ptexRange(const Far::PatchParam& param);

// The bicubic Bezier points of regular (B-spline) patch `patch` as
// combinations of its 16 control points: bezier[b] = sum_k M(b, k) cv[k],
// b = i*4 + j with i the u index, in the patch's own (s, t). Computed by
// sampling PatchTable::EvaluateBasis on a 4 x 4 grid of (s, t) and solving the
// Bernstein system, so boundary and crease patches (OpenSubdiv's boundary
// masks) convert exactly. Entries below 1e-14 in magnitude are round-off and
// are set to zero. Throws std::invalid_argument for a non-regular patch.
Eigen::Matrix<double, 16, 16> regularToBezier(const PatchTable& table, int patch);

// Every patch of a PatchTable with its own control points, in the table's
// patch order: regular patches as bicubic Bezier (regularToBezier composed into
// the stencils), biseptic as their 64 Bezier points, Gregory as OpenSubdiv's
// 20 Gregory basis points. Patch p's points are stencils
// controlPoints[firstControlPoint .. + numControlPoints) of `stencils`.
struct ExportPatch {
    PatchKind kind;
    int degree;  // 3, 7, or -1 (Gregory basis)
    PtexRange range;
    int firstControlPoint, numControlPoints;
};
struct ExportTable {
    StencilTable stencils;  // base cage -> every exported point (weightsFloat left empty)
    std::vector<int> controlPoints;
    std::vector<ExportPatch> patches;
};
ExportTable buildExportTable(const PatchTable& table);

}  // namespace osdg2::far
