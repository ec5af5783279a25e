// Parametrization-independent measurement of G1/G2 continuity for caps built
// from a stencil: the unit normal and the 3x3 curvature tensor
// K = T I^-1 II I^-1 T^T (T = [Pu Pv], I and II the fundamental forms) are
// compared on both sides of every shared edge.
#pragma once

#include "osdg2/stencil/bernstein.h"

#include <Eigen/Dense>

#include <array>
#include <vector>

namespace osdg2::stencil {

// Unit normal Pu x Pv / |Pu x Pv| and curvature tensor of a surface point.
struct CurvatureTensor {
    Eigen::Vector3d normal;
    Eigen::Matrix3d tensor;
};
CurvatureTensor curvatureTensor(const SurfaceDerivatives& derivatives);

// A valence-n 3-ring around an extraordinary vertex: grid points g^k(i,j),
// i, j = 0..3, with g^k(0,0) the vertex and g^k(i,0) = g^(k+1)(0,i). Its 2-ring
// part (i, j <= 2) is what the cap stencils take; the rest defines the
// surrounding bicubic B-spline patches.
class ThreeRing {
public:
    ThreeRing(int valence, Eigen::Vector3d center,
              std::vector<std::array<std::array<Eigen::Vector3d, 4>, 4>> sectors);
    int valence() const { return valence_; }
    // Any grid point g^k(i,j) with -1 <= i, j <= 3 that the sharing rules reach.
    Eigen::Vector3d point(int sector, int i, int j) const;
    // The 6n+1 2-ring points in the column order of CapStencil.
    std::vector<Eigen::Vector3d> twoRing() const;
    // Bicubic Bezier net (16 points, row-major, u along i) of the regular
    // B-spline patch on face (faceI, faceJ) of sector k: (1,0) lies across
    // the cap's edge u = 1, (0,1) across v = 1, (1,1) at its corner.
    std::vector<Eigen::Vector3d> surroundingPatch(int sector, int faceI, int faceJ) const;

private:
    int valence_;
    Eigen::Vector3d center_;
    std::vector<std::array<std::array<Eigen::Vector3d, 4>, 4>> sectors_;  // entries i >= 1 used
};

// A jittered random 3-ring: a curved base surface over a planar layout with
// 2 pi / n sectors, every point moved by up to `jitter` (scaled with the
// sector angle so that high valences stay unfolded). Deterministic in `seed`.
ThreeRing randomThreeRing(int valence, unsigned seed, double jitter = 0.1);

// Largest gaps measured; curvature gaps are relative to the larger of the two
// tensors' Frobenius norms, angles in radians, positions relative to the
// 3-ring's size.
struct ContinuityReport {
    double internalPosition = 0, internalNormalAngle = 0, internalCurvatureGap = 0;
    double externalPosition = 0, externalNormalAngle = 0, externalCurvatureGap = 0;
    double vertexNormalAngle = 0, vertexCurvatureGap = 0;
    double maxNormalAngle() const;
    double maxCurvatureGap() const;
};

// Compares the n cap patches (degree x degree Bezier nets from
// applyCapStencil) with each other across the internal edges, with the
// surrounding bicubic patches across the external edges, and among all n at
// the extraordinary point, at `samples` points per edge.
ContinuityReport measureCapContinuity(const std::vector<std::vector<Eigen::Vector3d>>& patches,
                                      int degree, const ThreeRing& ring, int samples = 17);

}  // namespace osdg2::stencil
