#include "cap_construction.h"

namespace osdg2::stencil::construction {

ScalarPolynomial toPower(const std::vector<Real>& bernstein) {
    using Vector = Eigen::Matrix<Real, Eigen::Dynamic, 1>;
    const int degree = static_cast<int>(bernstein.size()) - 1;
    const Vector power = bernsteinToPower<Real>(degree) * Eigen::Map<const Vector>(bernstein.data(), degree + 1);
    return ScalarPolynomial(power.data(), power.data() + power.size());
}

ScalarPolynomial operator*(const ScalarPolynomial& a, const ScalarPolynomial& b) {
    ScalarPolynomial product(a.size() + b.size() - 1, 0.0L);
    for (std::size_t i = 0; i < a.size(); ++i)
        for (std::size_t j = 0; j < b.size(); ++j) product[i + j] += a[i] * b[j];
    return product;
}

PsiNet psiNet(const Valence& valence) {
    const Real c = valence.c;
    PsiNet psi;
    psi << 0, 0, 0, 0,                                                      //
        0.25, (5 * c * c * c - 3 * c * c - 15 * c + 18) / (12 * (c - 2) * (2 * c - 3)),
        (c * c + 2 * c - 6) / (12 * (c - 2)), 0.25,                        //
        0.5, (c + 3) / 6, (c * c + 3 * c - 9) / (9 * (c - 2)), 0.5,        //
        0.75, (c + 9) / 12, (c + 9) / 12, 0.75,                             //
        1, 1, 1, 1;
    return psi;
}

GridEntry bsplineGridEntry(int row, int column) {
    static const GridEntry grid[4][4] = {
        {{false, 0, 0}, {true, -2, kA10}, {true, -1, kA11}, {true, -1, kA21}},
        {{true, 1, kA10}, {true, 0, kA00}, {true, -1, kA10}, {true, -1, kA20}},
        {{true, 1, kA11}, {true, 0, kA10}, {true, 0, kA11}, {true, 0, kA12}},
        {{true, 1, kA12}, {true, 0, kA20}, {true, 0, kA21}, {true, 0, kA22}},
    };
    return grid[row + 1][column + 1];
}

const Eigen::MatrixXd& fourthDerivativeEnergy() {
    static const Eigen::MatrixXd energy = [] {
        auto gram = [](int d) {
            Eigen::MatrixXd g(d + 1, d + 1);
            for (int i = 0; i <= d; ++i)
                for (int k = 0; k <= d; ++k)
                    g(i, k) = binomial(d, i) * binomial(d, k) / ((2 * d + 1) * binomial(2 * d, i + k));
            return g;
        };
        // d^4/dt^4 of a degree-7 Bezier curve: 840 * fourth differences, degree 3.
        Eigen::MatrixXd difference = Eigen::MatrixXd::Zero(4, 8);
        for (int i = 0; i < 4; ++i)
            for (int r = 0; r <= 4; ++r)
                difference(i, i + r) = 840.0 * binomial(4, r) * (((4 - r) % 2 == 0) ? 1.0 : -1.0);
        const Eigen::MatrixXd along = difference.transpose() * gram(3) * difference;
        const Eigen::MatrixXd across = gram(7);
        Eigen::MatrixXd k = Eigen::MatrixXd::Zero(64, 64);
        for (int p = 0; p < 8; ++p)
            for (int q = 0; q < 8; ++q)
                for (int j = 0; j < 8; ++j)
                    for (int l = 0; l < 8; ++l)
                        k(p * 8 + j, q * 8 + l) += along(p, q) * across(j, l) + across(p, q) * along(j, l);
        return k;
    }();
    return energy;
}

}  // namespace osdg2::stencil::construction
