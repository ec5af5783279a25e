// Measurement of the boundary caps (boundary_cap_stencil.h) with the
// curvature-tensor comparison of continuity.h: a boundary fan's 3-ring, a
// jittered random generator (one fan, or the two fans of a crease), and the
// continuity report.
#pragma once

#include "osdg2/stencil/boundary_cap_stencil.h"
#include "osdg2/stencil/continuity.h"

#include <Eigen/Dense>

#include <array>
#include <utility>
#include <vector>

namespace osdg2::stencil {

// The 3-ring of a boundary fan with k faces: grid points g^j(i,m),
// i, m = 0..3, of sectors j = 0..k-1, with g^j(0,0) = a00, the sharing rule
// g^j(i,0) = g^(j+1)(0,i), and the boundary rows g^0(0,m) = a^(-1)_m0 and
// g^(k-1)(i,0) (boundary_cap_stencil.h's labels). Its 2-ring part is what the
// boundary stencils take; the rest defines the surrounding bicubic patches.
class BoundaryThreeRing {
public:
    using Sector = std::array<std::array<Eigen::Vector3d, 4>, 4>;  // [i][m], entries i >= 1 used
    // `boundary`: g^0(0,1..3), sector 0's side of the boundary polygon; the
    // other side is sectors[k-1][1..3][0].
    BoundaryThreeRing(int faces, Eigen::Vector3d center, std::array<Eigen::Vector3d, 3> boundary,
                      std::vector<Sector> sectors);
    int faces() const { return faces_; }
    // Any g^j(i,m) with -1 <= i, m <= 3 that the sharing rules reach; beyond the
    // boundary (sector 0, i = -1; sector k-1, m = -1) OpenSubdiv's phantom
    // point 2 g(boundary) - g(interior).
    Eigen::Vector3d point(int sector, int i, int m) const;
    // The 6k+3 2-ring points in the column order of BoundaryCapStencil.
    std::vector<Eigen::Vector3d> twoRing() const;
    // Bicubic Bezier net (16 points, row-major, u along i) of the B-spline patch
    // on face (faceI, faceJ) of sector j ((1,0) across the cap's edge u = 1,
    // (0,1) across v = 1), OpenSubdiv's boundary patch where it touches the boundary.
    std::vector<Eigen::Vector3d> surroundingPatch(int sector, int faceI, int faceJ) const;
    // One side's boundary polygon P0..P3 in curve order (boundaryCurveColumns).
    std::array<Eigen::Vector3d, 4> boundaryPolygon(BoundarySide side) const;

    // The 3-ring as a quad mesh: its distinct points and the 9k faces
    // (i, m = 0..2 of every sector). Faces 0..k-1 are sector j's face at a00,
    // corners a00, a^j_10, a^j_11, a^j_01: their ptex (u, v) runs as patch j's.
    struct Cage {
        std::vector<Eigen::Vector3d> points;
        std::vector<std::array<int, 4>> quads;
    };
    Cage cage() const;

private:
    int faces_;
    Eigen::Vector3d center_;
    std::array<Eigen::Vector3d, 3> boundary_;
    std::vector<Sector> sectors_;
};

// A jittered random boundary 3-ring: a curved base surface over a planar
// half-disc layout with sectors of angle pi/k, every point moved by up to
// `jitter` (scaled with the sector angle). Deterministic in `seed`.
BoundaryThreeRing randomBoundaryThreeRing(int faces, unsigned seed, double jitter = 0.1);

// The two fans of a vertex on an infinitely sharp crease, k1 faces on one
// side and k2 on the other, jittered as above: they share a00 and the crease
// polygon (first's Plus side = second's Minus side and the other way round).
std::pair<BoundaryThreeRing, BoundaryThreeRing> randomCreaseThreeRings(int faces1, int faces2, unsigned seed,
                                                                       double jitter = 0.1);

// The largest gaps (continuity.h's units: curvature gaps relative, angles in
// radians, positions relative to the 2-ring's size). External edges include
// the boundary patches across patch 0's v = 1 and patch k-1's u = 1.
struct BoundaryContinuityReport : ContinuityReport {
    double commonPointOffset = 0;   // |C(0,0) - boundaryLimitPoint| / size
    double boundaryCurveError = 0;  // boundary edges against the uniform cubic B-spline limit curve / size
};

// Compares the k cap patches (degree x degree Bezier nets from
// applyBoundaryCapStencil) with each other across the internal edges, with the
// surrounding bicubic patches across the outer edges and among all k at the
// boundary vertex, at `samples` points per edge; and the boundary edges with
// the cubic B-spline of the boundary polygon, evaluated directly.
BoundaryContinuityReport measureBoundaryCapContinuity(const std::vector<std::vector<Eigen::Vector3d>>& patches,
                                                      int degree, const BoundaryThreeRing& ring,
                                                      int samples = 17);

}  // namespace osdg2::stencil
