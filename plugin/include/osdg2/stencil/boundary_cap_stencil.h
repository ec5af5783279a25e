// Stencil tables for the G2 caps at Catmull-Clark boundary vertices and at
// vertices on infinitely sharp creases (issue 12, part 2; Loop 2004, Sec. 11,
// leaves it open). A boundary vertex with k faces gets k biseptic patches, one
// per face of its fan, whose control points are a fixed affine combination of
// the fan's 2-ring: one table per k. A crease vertex (two sharp edges) is two
// boundary fans on the crease polygon, one table per side.
//
// The fan (the interior conventions of cap_stencil.h, without wrap-around):
// - a00 is the boundary vertex. Its edge neighbours are e_0 .. e_k, with e_0
//   and e_k on the boundary (or crease) edges. Sector j = 0..k-1 is the face
//   with corners a00, a^j_10 = e_(j+1), a^j_11, a^j_01 = e_j, in the face's
//   vertex order: a^j_10 follows a00 in the face, a^j_01 precedes it.
//   Sector 0 is the face whose a^0_01 = e_0 lies on a boundary edge; sector
//   j+1 is the face whose a^(j+1)_01 is sector j's a^j_10 (sharing rule
//   a^j_i0 = a^(j+1)_0i); the last sector's a^(k-1)_10 = e_k lies on the other
//   boundary edge.
// - a^j_20 continues the grid line a00 -> a^j_10 by one vertex, a^j_21,
//   a^j_12, a^j_22 are the grid points of the faces beyond (as for interior
//   vertices). a^(-1)_10 = e_0 and a^(-1)_20 = a^0_02 (the boundary vertex
//   after e_0, away from a00) are the boundary points of sector 0's side;
//   a^(k-1)_10 = e_k and a^(k-1)_20 those of the other side.
// - Columns (6k+3): a00, a^(-1)_10, a^(-1)_20, then for each sector
//   j = 0..k-1 the six labels (1,0),(2,0),(1,1),(1,2),(2,1),(2,2).
// - Patch j has a00 at (u,v) = (0,0), u toward a^j_10, v toward a^j_01, and
//   C^j(u,0) = C^(j+1)(0,u) for j = 0..k-2 (internal edges). Its edges u = 1
//   and v = 1 meet the bicubic B-spline patches of the faces across them G2
//   (patch 0's v = 1 edge and patch k-1's u = 1 edge meet OpenSubdiv's boundary
//   patches, phantom point = 2 boundary - interior).
// - Boundary edges: BoundarySide::Minus is patch 0's edge u = 0 (C^0(0,v), v
//   from a00 toward e_0), BoundarySide::Plus is patch k-1's edge v = 0
//   (C^(k-1)(u,0), u from a00 toward e_k). Each equals the uniform cubic
//   B-spline of the boundary polygon (the Catmull-Clark limit curve),
//   degree-elevated to 7, with exact weights: both fans of a crease compute
//   it from the same points with the same weights (boundaryCurveColumns).
// - What the G2 joins assume: every face across an outer edge is a regular
//   bicubic B-spline patch of the same level (interior, or a boundary patch
//   along the boundary), i.e. every 2-ring point but a00 is a regular vertex
//   (e_0, e_k and a^(-1)_20, a^(k-1)_20 regular boundary or crease vertices).
// - A crease vertex: the two infinitely sharp edges split its faces into two
//   fans; gather each as above (each starts after one sharp edge and ends at
//   the other), with the crease polygon as its boundary.
#pragma once

#include "osdg2/stencil/cap_stencil.h"

#include <Eigen/Dense>

#include <array>
#include <memory>
#include <string>
#include <vector>

namespace osdg2::stencil {

// Faces k of the fans for which tables are computed. k = 2 is the regular
// boundary vertex (the table reproduces OpenSubdiv's boundary patches);
// k = 1 (a corner) has none. Above kMaxBoundaryFaces, no table.
constexpr int kMinBoundaryFaces = 2;
constexpr int kMaxBoundaryFaces = 64;

// The default for boundary fans (README: the distance to the Catmull-Clark
// limit surface decides it).
constexpr Variant kDefaultBoundaryVariant = Variant::FairLimit;

enum class BoundarySide { Minus, Plus };

struct BoundaryCapStencil {
    int faces = 0;                   // k
    Variant variant = Variant::Fair; // Fair, FairLimit or Proxy (Loop04 is computed as Fair)
    int degree = 0;                  // 7; 3 for Proxy
    // k (degree+1)^2 rows: patch j's control point c_il (i the u index) at
    // row j (degree+1)^2 + i (degree+1) + l; 6k+3 columns in the order above.
    Eigen::MatrixXd weights;

    // Diagnostics of the spatial system (biseptic variants).
    int unknowns = 0;       // control points solved for (the rest are outer rows, boundary curve)
    int rows = 0;           // constraint rows kept
    int droppedRows = 0;    // rows that vanish on the unknowns (their data part is in residual)
    int rank = 0;           // numerical rank of the kept rows
    int freeDofs = 0;       // unknowns - rank, fixed by minimum fourth-derivative energy
    double residual = 0;    // relative constraint residual, dropped rows' data, outer-row mismatches
    double conditionNumber = 0;  // of the reduced energy Hessian
    double tangentScale = 0;     // FairLimit: c^0_10 - c00 = cos(pi/k) (c^0_01 - c00) + s X, X = across (below)
    std::string constraintSet;

    int pointsPerPatch() const { return (degree + 1) * (degree + 1); }
    int columns() const { return 6 * faces + 3; }
    int row(int patch, int i, int l) const { return patch * pointsPerPatch() + i * (degree + 1) + l; }
};

// Column of 2-ring label (sector, i, j): (0,0,0) is a00, (-1,1,0) and
// (-1,2,0) the boundary points of sector 0's side; the sharing rule maps
// (j,0,i) to (j-1,i,0). Returns -1 for labels outside the fan's 2-ring.
int boundaryRingColumn(int faces, int sector, int i, int j);
// The canonical label [sector, i, j] of a column.
std::array<int, 3> boundaryRingLabel(int faces, int column);

// The boundary polygon of one side as columns P0..P3 in curve order: the
// cubic segment runs from near P1 = a00 toward P2 (Minus: a^(k-1)_10, a00,
// a^(-1)_10, a^(-1)_20; Plus: a^(-1)_10, a00, a^(k-1)_10, a^(k-1)_20).
std::array<int, 4> boundaryCurveColumns(int faces, BoundarySide side);
// Weights on P0..P3 of control point `index` (0..degree) of the uniform cubic
// B-spline segment between P1 and P2 in Bezier form raised to `degree` (3..7):
// the rationals rounded once each. Index 0 (the limit point) is (1, 4, 1, 0)/6.
std::array<double, 4> boundaryCurveWeights(int degree, int index);
// That control point, summed as ((w0 P0 + w2 P2) + w1 P1) + w3 P3: the same
// bits on both sides of a crease (the polygon comes in the same order on
// both; index 0's symmetric weights make it independent of the direction).
Eigen::Vector3d boundaryCurvePoint(int degree, int index, const std::array<Eigen::Vector3d, 4>& polygon);

// Computes a table without caching. Throws std::invalid_argument for faces
// outside [kMinBoundaryFaces, kMaxBoundaryFaces]. Variant::Loop04 has no
// boundary form and is computed as Fair (the table says Fair).
BoundaryCapStencil computeBoundaryCapStencil(int faces, Variant variant);

// The cached table: computed on first use, shared afterwards; safe to call
// from several threads at once. Loop04 and Fair share one table.
std::shared_ptr<const BoundaryCapStencil> boundaryCapStencil(int faces,
                                                             Variant variant = kDefaultBoundaryVariant);

// Applies a table to a fan's 2-ring (6k+3 points in column order) and returns
// the k patches' control points, patch j row-major as in the weights. The
// boundary-edge points are summed as boundaryCurvePoint does.
std::vector<std::vector<Eigen::Vector3d>> applyBoundaryCapStencil(const BoundaryCapStencil& stencil,
                                                                  const std::vector<Eigen::Vector3d>& ring);

// Catmull-Clark limit position of a boundary vertex: (e_0 + 4 a00 + e_k)/6.
Eigen::Vector3d boundaryLimitPoint(int faces, const std::vector<Eigen::Vector3d>& ring);

// Catmull-Clark limit tangents at a boundary vertex with k faces, as weights
// over the 6k+3 columns (only a00, e_0..e_k and the faces' a^j_11 are
// non-zero): `along` = (e_k - e_0)/2, the limit curve's derivative;
// `across` = the left eigenvector of the boundary subdivision matrix for its
// largest eigenvalue below 1 on vectors symmetric under the fan's reflection,
// unit norm, sign toward the fan's interior. along x across has the direction
// of the caps' normal C_u x C_v.
struct BoundaryLimitTangentWeights {
    Eigen::VectorXd along, across;
    double acrossEigenvalue = 0;
};
BoundaryLimitTangentWeights boundaryLimitTangentWeights(int faces);
// Unit normal of the limit surface at the boundary vertex (along x across).
Eigen::Vector3d boundaryLimitNormal(int faces, const std::vector<Eigen::Vector3d>& ring);

}  // namespace osdg2::stencil
