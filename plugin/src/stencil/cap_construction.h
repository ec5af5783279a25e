// Private machinery shared by the interior caps (cap_stencil.cpp, per
// frequency mode, complex linear forms) and the boundary caps
// (boundary_cap_stencil.cpp, one spatial system, real linear forms): linear
// forms and their polynomials, psi of Section 8, the outer rows from B o psi,
// the G1/G2 edge conditions of Sections 5-6, and the fair solve's linear
// algebra. A Form is an Eigen row vector of coefficients over
// [unknowns | data]; every routine here is generic in it. The forms and
// everything that enters them (C, S, T, psi, the boundary nets, the
// polynomial algebra) are in long double: refineSolution drives the
// solutions to the constraints it is given, and constraints rounded to
// double would leave the weights G2 only to that rounding. The solvers
// themselves run in double.
#pragma once

#include "osdg2/stencil/bernstein.h"

#include <Eigen/Dense>

#include <algorithm>
#include <array>
#include <cmath>
#include <complex>
#include <limits>
#include <type_traits>
#include <vector>

namespace osdg2::stencil::construction {

// === Linear forms and their polynomials

// The construction's precision.
using Real = long double;

// Power-basis coefficients, index = exponent.
template <class Form>
using FormPolynomial = std::vector<Form>;
using ScalarPolynomial = std::vector<Real>;

template <class Form>
Form zeroLike(const Form& form) {
    return Form::Zero(form.cols());
}

template <class Form>
FormPolynomial<Form> toPower(const std::vector<Form>& bernstein) {
    const int degree = static_cast<int>(bernstein.size()) - 1;
    const auto matrix = bernsteinToPower<Real>(degree);
    FormPolynomial<Form> power(bernstein.size(), zeroLike(bernstein.front()));
    for (int k = 0; k <= degree; ++k)
        for (int i = 0; i <= k; ++i) power[k] += matrix(k, i) * bernstein[i];  // lower triangular
    return power;
}

ScalarPolynomial toPower(const std::vector<Real>& bernstein);

// Bernstein coefficients of degree `degree`; the caller guarantees that the
// power coefficients above `degree` vanish (see truncationError()).
template <class Form>
std::vector<Form> toBernstein(const FormPolynomial<Form>& power, int degree) {
    const auto matrix = powerToBernstein<Real>(degree);
    std::vector<Form> bernstein(degree + 1, zeroLike(power.front()));
    for (int i = 0; i <= degree; ++i)
        for (int k = 0; k <= i && k < static_cast<int>(power.size()); ++k)  // lower triangular
            bernstein[i] += matrix(i, k) * power[k];
    return bernstein;
}

template <class Form>
double truncationError(const FormPolynomial<Form>& power, int degree) {
    double error = 0.0;
    for (int k = degree + 1; k < static_cast<int>(power.size()); ++k)
        error = std::max(error, static_cast<double>(power[k].cwiseAbs().maxCoeff()));
    return error;
}

template <class Form>
FormPolynomial<Form> operator*(const ScalarPolynomial& scalar, const FormPolynomial<Form>& form) {
    FormPolynomial<Form> product(scalar.size() + form.size() - 1, zeroLike(form.front()));
    for (std::size_t i = 0; i < scalar.size(); ++i)
        for (std::size_t j = 0; j < form.size(); ++j) product[i + j] += scalar[i] * form[j];
    return product;
}

ScalarPolynomial operator*(const ScalarPolynomial& a, const ScalarPolynomial& b);

template <class Form>
FormPolynomial<Form> operator+(FormPolynomial<Form> a, const FormPolynomial<Form>& b) {
    if (a.size() < b.size()) a.resize(b.size(), zeroLike(b.front()));
    for (std::size_t i = 0; i < b.size(); ++i) a[i] += b[i];
    return a;
}

template <class Form>
FormPolynomial<Form> operator*(Real scale, FormPolynomial<Form> a) {
    for (Form& form : a) form *= scale;
    return a;
}

template <class Form>
FormPolynomial<Form> operator-(const FormPolynomial<Form>& a, const FormPolynomial<Form>& b) {
    return a + (-1.0L) * b;
}

// Power coefficients of a Bezier curve given by `count` coefficients.
template <class Coefficient>
auto curveOf(Coefficient&& coefficient, int count) {
    using Form = std::decay_t<decltype(coefficient(0))>;
    std::vector<Form> bernstein;
    for (int i = 0; i < count; ++i) bernstein.push_back(coefficient(i));
    return toPower(bernstein);
}

// === Geometry of the construction

// The sector of an interior valence-n vertex (Section 6). A boundary fan of k
// faces is half of an interior valence-2k configuration: it takes Valence(2k).
inline Real pi() { return std::acos(-1.0L); }
struct Valence {
    int n;
    Real c, s, t;  // C_n = cos(2 pi/n), S_n = sin(2 pi/n), T_n = tan(pi/n)  (Section 6)
    explicit Valence(int valence)
        : n(valence),
          c(std::cos(2 * pi() / valence)),
          s(std::sin(2 * pi() / valence)),
          t(std::tan(pi() / valence)) {}
};

using PsiNet = Eigen::Matrix<Real, 5, 4>;
// Psi of Section 8: 5 x 4 (degree 4 in u, 3 in v), last row all ones.
PsiNet psiNet(const Valence& valence);

// 2-ring labels of one sector (the interior's mode data, the boundary's sector columns).
enum DataIndex { kA00 = 0, kA10, kA20, kA11, kA12, kA21, kA22, kDataCount };

// One entry of the B-spline grid P^k of the missing bicubic patch (docs/loop2004-notes.md,
// equation (2) restored): rows u = -1..2, columns v = -1..2. `sectorOffset` is
// relative to k; `label` a DataIndex; the corner (-1,-1) does not matter.
struct GridEntry {
    bool present;
    int sectorOffset;
    int label;
};
GridEntry bsplineGridEntry(int row, int column);

template <class Form>
using BoundaryNet = std::array<std::array<Form, 4>, 4>;

// b = Q P Q^T for a B-spline grid of forms (rows u = -1..2, columns v = -1..2).
template <class Form>
BoundaryNet<Form> bezierOfGrid(const BoundaryNet<Form>& grid) {
    const Eigen::Matrix<Real, 4, 4>& q = bsplineToBezier<Real>();
    BoundaryNet<Form> net;
    for (int i = 0; i < 4; ++i)
        for (int j = 0; j < 4; ++j) {
            Form sum = zeroLike(grid[0][0]);
            for (int r = 0; r < 4; ++r)
                for (int c = 0; c < 4; ++c) sum += q(i, r) * q(j, c) * grid[r][c];
            net[i][j] = sum;
        }
    return net;
}

template <class Form>
BoundaryNet<Form> transposed(const BoundaryNet<Form>& net) {
    BoundaryNet<Form> result;
    for (int i = 0; i < 4; ++i)
        for (int j = 0; j < 4; ++j) result[i][j] = net[j][i];
    return result;
}

// The three rows c_i7, c_i6, c_i5 (i = 0..7) along the external edge v = 1,
// from C = B o psi (Section 8, equations (5)-(8), with (6) as corrected in
// docs/loop2004-notes.md). `net[i][j]` is the bicubic boundary net, i the x index.
template <class Form>
struct EdgeRows {
    std::array<std::array<Form, 8>, 3> rows;  // rows[d][i] = c_{i, 7-d}
    double truncation = 0.0;                  // power coefficients above degree 7
};

template <class Form>
EdgeRows<Form> externalEdgeRows(const BoundaryNet<Form>& net, const PsiNet& psi) {
    const FormPolynomial<Form> b = curveOf([&](int i) { return net[i][3]; }, 4);
    const FormPolynomial<Form> bx = curveOf([&](int i) -> Form { return 3.0L * (net[i + 1][3] - net[i][3]); }, 3);
    const FormPolynomial<Form> by = curveOf([&](int i) -> Form { return 3.0L * (net[i][3] - net[i][2]); }, 4);
    const FormPolynomial<Form> bxx = curveOf(
        [&](int i) -> Form { return 6.0L * (net[i + 2][3] - 2.0L * net[i + 1][3] + net[i][3]); }, 2);
    const FormPolynomial<Form> bxy = curveOf(
        [&](int i) -> Form { return 9.0L * (net[i + 1][3] - net[i][3] - net[i + 1][2] + net[i][2]); }, 3);
    const FormPolynomial<Form> byy = curveOf(
        [&](int i) -> Form { return 6.0L * (net[i][3] - 2.0L * net[i][2] + net[i][1]); }, 4);

    std::vector<Real> psixv(5), psixvv(5), psiyv(4), psiyvv(4);
    for (int i = 0; i < 5; ++i) {
        psixv[i] = 3 * (psi(i, 3) - psi(i, 2));
        psixvv[i] = 6 * (psi(i, 3) - 2 * psi(i, 2) + psi(i, 1));
    }
    for (int j = 0; j < 4; ++j) {
        // psi_y(u, v) = psi_x(v, u): its v derivatives at v = 1 run over psi's rows.
        psiyv[j] = 4 * (psi(4, j) - psi(3, j));
        psiyvv[j] = 12 * (psi(4, j) - 2 * psi(3, j) + psi(2, j));
    }
    const ScalarPolynomial xv = toPower(psixv), xvv = toPower(psixvv);
    const ScalarPolynomial yv = toPower(psiyv), yvv = toPower(psiyvv);

    const FormPolynomial<Form> cv = xv * bx + yv * by;
    const FormPolynomial<Form> cvv =
        xvv * bx + yvv * by + (xv * xv) * bxx + 2.0L * ((xv * yv) * bxy) + (yv * yv) * byy;
    EdgeRows<Form> result;
    result.truncation = std::max(truncationError(cv, 7), truncationError(cvv, 7));
    const std::vector<Form> c0 = toBernstein(b, 7), c1 = toBernstein(cv, 7), c2 = toBernstein(cvv, 7);
    for (int i = 0; i < 8; ++i) {
        result.rows[0][i] = c0[i];
        result.rows[1][i] = c0[i] - c1[i] / 7.0L;                            // (7)
        result.rows[2][i] = c0[i] - (12.0L / 42.0L) * c1[i] + c2[i] / 42.0L;  // (8)
    }
    return result;
}

// === The G1/G2 conditions across an internal edge

template <class Form>
using BezierNet = std::array<std::array<Form, 8>, 8>;  // c[i][j], i the u index

// Rows of the conditions along the edge v = 0 of G(u,v) = C(u,v) (net `g`)
// and its neighbour H(u,v) = rotation * D(v,u), D given by its net `h` (the
// interior passes the mode patch itself and E^l, the boundary fan the next
// patch and 1; docs/loop2004-notes.md conventions):
// g1_i, g2_i are the Bezier coefficients of the G1 and G2 conditions
// (Section 5) with the bilinear phi of Section 6; h0_i, h1_i, h2_i the power
// coefficients of G, G^v - H^v and G^vv + H^vv (Section 9).
template <class Form>
struct EdgeConditions {
    std::vector<Form> g1, g2;      // 8 and 9 coefficients
    FormPolynomial<Form> h0, h1, h2;
};

template <class Form>
EdgeConditions<Form> edgeConditions(const BezierNet<Form>& g, const BezierNet<Form>& h,
                                    typename Form::Scalar rotation, const Valence& valence) {
    const auto e = rotation;
    const FormPolynomial<Form> gu = curveOf([&](int i) -> Form { return 7.0L * (g[i + 1][0] - g[i][0]); }, 7);
    const FormPolynomial<Form> gv = curveOf([&](int i) -> Form { return 7.0L * (g[i][1] - g[i][0]); }, 8);
    const FormPolynomial<Form> hv = curveOf([&](int j) -> Form { return (7.0L * e) * (h[1][j] - h[0][j]); }, 8);
    const FormPolynomial<Form> guv = curveOf(
        [&](int i) -> Form { return 49.0L * (g[i + 1][1] - g[i][1] - g[i + 1][0] + g[i][0]); }, 7);
    const FormPolynomial<Form> huv = curveOf(
        [&](int j) -> Form { return (49.0L * e) * (h[1][j + 1] - h[0][j + 1] - h[1][j] + h[0][j]); }, 7);
    const FormPolynomial<Form> gvv =
        curveOf([&](int i) -> Form { return 42.0L * (g[i][2] - 2.0L * g[i][1] + g[i][0]); }, 8);
    const FormPolynomial<Form> hvv =
        curveOf([&](int j) -> Form { return (42.0L * e) * (h[2][j] - 2.0L * h[1][j] + h[0][j]); }, 8);

    // Bilinear phi of Section 6 along v = 0: phi_x^u = 1, phi_x^v = C (1-u),
    // phi_y^v = S (1-u) + T u, phi_y^uv = T - S, phi_y^vv = 0.
    const ScalarPolynomial phixv = {valence.c, -valence.c};
    const ScalarPolynomial phiyv = {valence.s, valence.t - valence.s};
    const Real phiyuv = valence.t - valence.s;

    // (G1): 2 phi_x^v G^u = phi_x^u (G^v + H^v).
    const FormPolynomial<Form> g1 = 2.0L * (phixv * gu) - (gv + hv);
    // (G2): 2 phi_x^v phi_y^v (G^uv - H^uv)
    //       = (2 phi_x^v phi_y^uv - phi_x^u phi_y^vv)(G^v - H^v) + phi_x^u phi_y^v (G^vv - H^vv).
    const FormPolynomial<Form> g2 = 2.0L * ((phixv * phiyv) * (guv - huv)) -
                                    (2.0L * phiyuv) * (phixv * (gv - hv)) - phiyv * (gvv - hvv);
    EdgeConditions<Form> conditions;
    conditions.g1 = toBernstein(g1, 7);
    conditions.g2 = toBernstein(g2, 8);
    conditions.h0 = curveOf([&](int i) { return g[i][0]; }, 8);
    conditions.h1 = gv - hv;
    conditions.h2 = gvv + hvv;
    return conditions;
}

// === Linear algebra

// The double counterpart of a construction scalar (Real or complex), for the solvers.
template <class Scalar>
struct DoubleOf {
    using type = double;
};
template <>
struct DoubleOf<std::complex<Real>> {
    using type = std::complex<double>;
};
template <class Matrix>
auto toDouble(const Matrix& matrix) {
    return matrix.template cast<typename DoubleOf<typename Matrix::Scalar>::type>().eval();
}

// Rows that vanish up to rounding are dropped before the rest are scaled to
// unit length (docs/loop2004-notes.md: otherwise the tangent plane at the centre collapses).
// Each row holds `unknownCount` leading unknown coefficients and `dataCount`
// trailing data coefficients.
template <class Scalar>
struct CleanRows {
    Eigen::Matrix<Scalar, Eigen::Dynamic, Eigen::Dynamic> unknownPart, dataPart;
    double inconsistency = 0.0;  // largest data part of a row with no unknowns
    int dropped = 0;             // rows that vanish on the unknowns
};

template <class Rows>
CleanRows<typename Rows::Scalar> cleanRows(const Rows& rows, int unknownCount, int dataCount) {
    const double scale = static_cast<double>(rows.cwiseAbs().maxCoeff());
    std::vector<int> kept;
    CleanRows<typename Rows::Scalar> clean;
    for (int r = 0; r < rows.rows(); ++r) {
        const double unknownNorm = static_cast<double>(rows.row(r).head(unknownCount).norm());
        const double dataNorm = static_cast<double>(rows.row(r).tail(dataCount).norm());
        if (unknownNorm <= 1e-11 * scale) {
            clean.inconsistency = std::max(clean.inconsistency, dataNorm / scale);
            ++clean.dropped;
            continue;
        }
        kept.push_back(r);
    }
    clean.unknownPart.resize(kept.size(), unknownCount);
    clean.dataPart.resize(kept.size(), dataCount);
    for (std::size_t k = 0; k < kept.size(); ++k) {
        const auto norm = rows.row(kept[k]).head(unknownCount).norm();
        clean.unknownPart.row(k) = rows.row(kept[k]).head(unknownCount) / norm;
        clean.dataPart.row(k) = rows.row(kept[k]).tail(dataCount) / norm;
    }
    return clean;
}

// Iterative refinement of a solution x of the consistent system a x = -data,
// a and data in long double: the residual against those constraints is
// computed in long double, the corrections come from the double SVD of
// their rounding (mixed-precision refinement). The start (the double SVD
// solve and the energy step in its null space) leaves residuals of
// 1e-14..1e-11; three steps take them to the long double rounding of the
// constraints, so that the weights are G2 to that rounding before they are
// rounded to double.
// `a` may be sparse (the boundary fan's rows each touch two patches).
template <class Svd, class AMatrix, class LongMatrix, class Start>
LongMatrix refineSolution(const Svd& svd, const AMatrix& a, const LongMatrix& data, const Start& start) {
    using Long = typename LongMatrix::Scalar;
    using Double = typename Start::Scalar;
    using DoubleMatrix = Eigen::Matrix<Double, Eigen::Dynamic, Eigen::Dynamic>;
    LongMatrix x = start.template cast<Long>();
    for (int step = 0; step < 3; ++step) {
        const LongMatrix residual = a * x + data;
        x -= svd.solve(DoubleMatrix(residual.template cast<Double>())).template cast<Long>();
    }
    return x;
}

template <class AMatrix, class LongMatrix>
double relativeResidual(const AMatrix& a, const LongMatrix& solution, const LongMatrix& data) {
    const double scale = std::max(1.0, static_cast<double>(data.norm()));
    const LongMatrix residual = a * solution + data;
    return static_cast<double>(residual.norm()) / scale;
}

template <class Matrix>
double conditionOf(const Matrix& matrix) {
    if (matrix.size() == 0) return 1.0;
    Eigen::JacobiSVD<Matrix> svd(matrix);
    const auto& sigma = svd.singularValues();
    return sigma(sigma.size() - 1) > 0 ? sigma(0) / sigma(sigma.size() - 1)
                                       : std::numeric_limits<double>::infinity();
}

// 64 x 64 Gram matrix of E = int |d^4P/du^4|^2 + |d^4P/dv^4|^2 over the unit
// square for a biseptic net indexed i*8+j (issue 6).
const Eigen::MatrixXd& fourthDerivativeEnergy();

}  // namespace osdg2::stencil::construction
