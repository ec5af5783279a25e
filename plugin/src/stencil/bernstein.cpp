#include "osdg2/stencil/bernstein.h"

#include <cassert>

namespace osdg2::stencil {

double binomial(int n, int k) {
    if (k < 0 || k > n || n < 0) return 0.0;
    double result = 1.0;
    for (int i = 1; i <= k; ++i) result = result * (n - k + i) / i;
    return result;
}

template <class Real>
BernsteinValuesOf<Real> evaluateBernstein(int degree, Real t) {
    // Power table + binomial formulation: a straight evaluation without
    // in-place recurrences (the shaders use the same form, see TOOLCHAIN.md).
    using Vector = Eigen::Matrix<Real, Eigen::Dynamic, 1>;
    BernsteinValuesOf<Real> values;
    values.value = Vector::Zero(degree + 1);
    values.first = Vector::Zero(degree + 1);
    values.second = Vector::Zero(degree + 1);
    auto basis = [](int d, int i, Real s) {
        if (i < 0 || i > d) return Real(0);
        Real term = static_cast<Real>(binomial(d, i));  // an integer, exact
        for (int k = 0; k < i; ++k) term *= s;
        for (int k = 0; k < d - i; ++k) term *= (1 - s);
        return term;
    };
    for (int i = 0; i <= degree; ++i) {
        values.value[i] = basis(degree, i, t);
        if (degree >= 1)
            values.first[i] = degree * (basis(degree - 1, i - 1, t) - basis(degree - 1, i, t));
        if (degree >= 2)
            values.second[i] = degree * (degree - 1) *
                               (basis(degree - 2, i - 2, t) - 2 * basis(degree - 2, i - 1, t) +
                                basis(degree - 2, i, t));
    }
    return values;
}

template BernsteinValuesOf<double> evaluateBernstein<double>(int, double);
template BernsteinValuesOf<long double> evaluateBernstein<long double>(int, long double);

template <class Real>
Eigen::Matrix<Real, Eigen::Dynamic, Eigen::Dynamic> bernsteinToPower(int degree) {
    // B_i^d(t) = sum_k C(d,i) C(d-i,k-i) (-1)^(k-i) t^k: integers, exact.
    using Matrix = Eigen::Matrix<Real, Eigen::Dynamic, Eigen::Dynamic>;
    Matrix matrix = Matrix::Zero(degree + 1, degree + 1);
    for (int i = 0; i <= degree; ++i)
        for (int k = i; k <= degree; ++k)
            matrix(k, i) = static_cast<Real>(binomial(degree, i) * binomial(degree - i, k - i) *
                                             (((k - i) % 2 == 0) ? 1.0 : -1.0));
    return matrix;
}

template <class Real>
Eigen::Matrix<Real, Eigen::Dynamic, Eigen::Dynamic> powerToBernstein(int degree) {
    // t^k = sum_{i>=k} C(i,k)/C(d,k) B_i^d(t); the quotient rounded in Real.
    using Matrix = Eigen::Matrix<Real, Eigen::Dynamic, Eigen::Dynamic>;
    Matrix matrix = Matrix::Zero(degree + 1, degree + 1);
    for (int k = 0; k <= degree; ++k)
        for (int i = k; i <= degree; ++i)
            matrix(i, k) = static_cast<Real>(binomial(i, k)) / static_cast<Real>(binomial(degree, k));
    return matrix;
}

template Eigen::MatrixXd bernsteinToPower<double>(int);
template Eigen::Matrix<long double, Eigen::Dynamic, Eigen::Dynamic> bernsteinToPower<long double>(int);
template Eigen::MatrixXd powerToBernstein<double>(int);
template Eigen::Matrix<long double, Eigen::Dynamic, Eigen::Dynamic> powerToBernstein<long double>(int);

SurfaceDerivatives evaluateBezierPatch(const std::vector<Eigen::Vector3d>& points, int degreeU,
                                       int degreeV, double u, double v) {
    assert(static_cast<int>(points.size()) == (degreeU + 1) * (degreeV + 1));
    const BernsteinValues bu = evaluateBernstein(degreeU, u);
    const BernsteinValues bv = evaluateBernstein(degreeV, v);
    SurfaceDerivatives result;
    result.position.setZero();
    result.du.setZero();
    result.dv.setZero();
    result.duu.setZero();
    result.duv.setZero();
    result.dvv.setZero();
    for (int i = 0; i <= degreeU; ++i) {
        for (int j = 0; j <= degreeV; ++j) {
            const Eigen::Vector3d& p = points[i * (degreeV + 1) + j];
            result.position += bu.value[i] * bv.value[j] * p;
            result.du += bu.first[i] * bv.value[j] * p;
            result.dv += bu.value[i] * bv.first[j] * p;
            result.duu += bu.second[i] * bv.value[j] * p;
            result.duv += bu.first[i] * bv.first[j] * p;
            result.dvv += bu.value[i] * bv.second[j] * p;
        }
    }
    return result;
}

template <class Real>
const Eigen::Matrix<Real, 4, 4>& bsplineToBezier() {
    using Matrix = Eigen::Matrix<Real, 4, 4>;
    static const Matrix q = (Matrix() << 1, 4, 1, 0,  //
                             0, 4, 2, 0,               //
                             0, 2, 4, 0,               //
                             0, 1, 4, 1)
                                .finished() /
                            Real(6);
    return q;
}

template const Eigen::Matrix<double, 4, 4>& bsplineToBezier<double>();
template const Eigen::Matrix<long double, 4, 4>& bsplineToBezier<long double>();

}  // namespace osdg2::stencil
