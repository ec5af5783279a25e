// Bernstein polynomials and tensor-product Bezier patches: the one CPU
// evaluator that every table in osdg2 is checked with.
//
// Convention (Loop 2004, Section 2, with the exponent misprint corrected as in
// docs/loop2004-notes.md): B_i^d(t) = C(d,i) (1-t)^(d-i) t^i.
#pragma once

#include <Eigen/Dense>

#include <array>
#include <vector>

namespace osdg2::stencil {

// Binomial coefficient C(n, k) as a double; 0 outside 0 <= k <= n.
double binomial(int n, int k);

// Values of B_0^d(t) .. B_d^d(t) and their first and second derivatives.
// Each output vector has d+1 entries; d >= 0. Real is double, or long double
// for the continuity measurement (osd::measureEdgeContinuity).
template <class Real>
struct BernsteinValuesOf {
    Eigen::Matrix<Real, Eigen::Dynamic, 1> value, first, second;
};
using BernsteinValues = BernsteinValuesOf<double>;
template <class Real>
BernsteinValuesOf<Real> evaluateBernstein(int degree, Real t);

// (d+1) x (d+1) matrix taking Bernstein coefficients to power-basis
// coefficients: p = bernsteinToPower(d) * b, p_k multiplies t^k. Real is
// double, or long double for the cap construction (cap_construction.h).
template <class Real = double>
Eigen::Matrix<Real, Eigen::Dynamic, Eigen::Dynamic> bernsteinToPower(int degree);
// Inverse of bernsteinToPower(d).
template <class Real = double>
Eigen::Matrix<Real, Eigen::Dynamic, Eigen::Dynamic> powerToBernstein(int degree);

// Position and derivatives of a surface at one parameter point.
struct SurfaceDerivatives {
    Eigen::Vector3d position, du, dv, duu, duv, dvv;
};

// Evaluates the tensor-product Bezier patch of bidegree (degreeU, degreeV)
// whose control points are given row-major: points[i*(degreeV+1)+j], i the u
// index. points.size() must be (degreeU+1)*(degreeV+1).
SurfaceDerivatives evaluateBezierPatch(const std::vector<Eigen::Vector3d>& points, int degreeU,
                                       int degreeV, double u, double v);

// Raises a Bezier curve's coefficients (any scalar or vector type with +, *
// by double) from degree d to degree d+1 (Farin, Section 5.1).
template <class Point>
std::vector<Point> elevateDegree(const std::vector<Point>& coefficients) {
    const int degree = static_cast<int>(coefficients.size()) - 1;
    std::vector<Point> raised(coefficients.size() + 1, coefficients.front() * 0.0);
    raised.front() = coefficients.front();
    raised.back() = coefficients.back();
    for (int i = 1; i <= degree; ++i) {
        const double alpha = static_cast<double>(i) / (degree + 1);
        raised[i] = coefficients[i - 1] * alpha + coefficients[i] * (1.0 - alpha);
    }
    return raised;
}

// Cubic B-spline to Bezier conversion for one uniform span (docs/loop2004-notes.md, eq. 2):
// b = Q P Q^T for a 4 x 4 B-spline control grid P.
template <class Real = double>
const Eigen::Matrix<Real, 4, 4>& bsplineToBezier();

}  // namespace osdg2::stencil
