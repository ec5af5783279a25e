// Continuity of a patch table's limit surface across patch edges, measured
// with the parametrization-independent curvature tensor (stencil/continuity.h).
#pragma once

#include "osdg2/far/patch_table.h"
#include "osdg2/osd/cpu_evaluator.h"

#include <Eigen/Dense>

#include <vector>

namespace osdg2::osd {

struct EdgeGap {
    double position = 0;     // relative to the bounding-box diagonal of the base cage
    double normalAngle = 0;  // radians
    // Per edge, max |K1 - K2|_F over its samples divided by the largest |K|_F
    // on either side along that edge, floored by 1/D (D the base cage's
    // bounding-box diagonal): on flat regions the gap is measured against the
    // curvature of a sphere the size of the model instead of rounding noise.
    double curvature = 0;
    int edges = 0, samples = 0;
    // Infinitely sharp edges are only C0 by definition: counted apart, with
    // the largest position gap across them (relative to D), and not in the
    // normal and curvature gaps above.
    int creaseEdges = 0;
    double creasePosition = 0;
};

// An edge between two patches on refined faces the factory located
// (Patch::levelFace >= 0), sampled at t = s/(samples-1): a[s] on patchA and
// b[s] on patchB (ptex coordinates) are the same point of the edge.
struct SharedEdge {
    int patchA = -1, patchB = -1;
    bool infinitelySharp = false;  // an infinitely sharp crease edge at its level
    std::vector<Eigen::Vector2d> a, b;
};
// Every such edge where at least one side (both sides, with `bothSides`) is
// of `kind`, each once.
std::vector<SharedEdge> sharedEdges(const far::PatchTable& table, far::PatchKind kind, int samplesPerEdge = 9,
                                    bool bothSides = false);

// Compares both sides of every shared edge (sharedEdges) between two patches on refined
// faces the factory located (Patch::levelFace >= 0: the patches at and around
// each examined extraordinary vertex), where at least one side (both sides,
// with `bothSides`) is of `kind`,
// at `samplesPerEdge` points per edge. Gregory second derivatives come from
// finite differences of exact first derivatives (OpenSubdiv's own are
// approximate), one-sided into the patch. Both patches' control points are
// taken relative to a common origin at patch A's first control point
// (patchPointsRelativeTo, in long double), and biseptic and interior regular
// patches are evaluated from them in long double: the measurement sees the
// surface of the table's weights, not the rounding of evaluating it.
EdgeGap measureEdgeContinuity(const far::PatchTable& table, const std::vector<Eigen::Vector3d>& basePositions,
                              far::PatchKind kind, int samplesPerEdge = 9, bool bothSides = false);

// How closely the biseptic patches' edges on boundaries and infinitely sharp
// creases follow the Catmull-Clark limit curve there: the uniform cubic
// B-spline of the boundary (crease) vertices at the patch's level, sampled at
// `samplesPerEdge` points per edge. Distances relative to D; needs the
// table's topology.
struct BoundaryCurveGap {
    int edges = 0;
    double distance = 0;
};
BoundaryCurveGap measureBoundaryCurves(const far::PatchTable& table, const std::vector<Eigen::Vector3d>& basePositions,
                                       int samplesPerEdge = 9);

// A limit sample with the derivatives used for curvature: exact for regular and
// biseptic patches, finite-difference second derivatives for Gregory patches.
LimitSample evaluateForCurvature(const far::PatchTable& table, int patch, const Eigen::Vector3d* patchPoints,
                                 double u, double v);

}  // namespace osdg2::osd
