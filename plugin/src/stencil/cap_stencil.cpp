// Biseptic G2 caps: Charles Loop, "Second Order Smoothness over Extraordinary
// Vertices", Eurographics SGP 2004, with the corrections recorded in
// docs/loop2004-notes.md; and the fair variants of issue 6.
//
// Everything is built numerically from the definitions. Per frequency mode l
// (Section 3) the mode patch is a complex biseptic net c_ij whose entries are
// linear forms over 21 unknowns and the 7 mode components of the 2-ring. The
// three outer rows and columns come from the boundary nets b-hat (Section 4)
// reparameterized by psi (Section 8); the G1/G2 conditions of Section 5 with
// the bilinear phi of Section 6 are expanded by exact polynomial algebra; the
// leftover freedom is removed by the degree rules of Section 9 (Loop04) or by
// minimizing a fourth-derivative energy (Fair, FairLimit). The mode solutions
// are combined by the inverse DFT into the spatial stencil of sector 0.
#include "osdg2/stencil/cap_stencil.h"

#include "cap_construction.h"
#include "osdg2/stencil/bernstein.h"
#include "table_cache.h"

#include <cmath>
#include <map>
#include <mutex>
#include <sstream>
#include <stdexcept>

namespace osdg2::stencil {

namespace {

using namespace construction;
// The linear forms, the mode solutions and their inverse DFT are in long
// double (cap_construction.h); the solvers in double.
using Complex = std::complex<Real>;
using ComplexDouble = std::complex<double>;
using MatrixLong = Eigen::Matrix<Complex, Eigen::Dynamic, Eigen::Dynamic>;

// === Linear forms over [unknowns | mode data]

// Unknown control points of a mode patch (Section 9): 17 solved by the
// constraint system, then the four centre points.
constexpr std::array<std::array<int, 2>, 21> kUnknownPoints = {{
    {0, 0}, {1, 0}, {2, 0}, {3, 0}, {4, 0},  //
    {1, 1}, {2, 1}, {3, 1}, {4, 1},          //
    {1, 2}, {2, 2}, {3, 2}, {4, 2},          //
    {1, 3}, {1, 4}, {2, 3}, {2, 4},          //
    {3, 3}, {4, 3}, {3, 4}, {4, 4},          //
}};
constexpr int kCoreUnknowns = 17;
constexpr int kUnknowns = 21;
constexpr int kFormSize = kUnknowns + kDataCount;

using Form = Eigen::Matrix<Complex, 1, kFormSize>;
using BoundaryNet = construction::BoundaryNet<Form>;

Form zeroForm() { return Form::Zero(); }
Form unknownForm(int index) {
    Form form = Form::Zero();
    form[index] = 1.0;
    return form;
}
Form dataForm(int index, Complex scale = 1.0L) {
    Form form = Form::Zero();
    form[kUnknowns + index] = scale;
    return form;
}

// === Geometry of the construction

// b-hat^l = Q P-hat^l Q^T: a^(k+s) becomes E^(s l) times the mode component.
BoundaryNet modeBoundaryNet(Complex rotation, bool modeZero) {
    BoundaryNet grid;
    for (int r = 0; r < 4; ++r)
        for (int c = 0; c < 4; ++c) {
            const GridEntry entry = bsplineGridEntry(r - 1, c - 1);
            // a00 has a mode-0 component only.
            const bool vanishes = !entry.present || (entry.label == kA00 && !modeZero);
            grid[r][c] = vanishes ? zeroForm() : dataForm(entry.label, std::pow(rotation, entry.sectorOffset));
        }
    return bezierOfGrid(grid);
}

// === The mode patch and its constraints

struct ModePatch {
    BezierNet<Form> c;                     // c[i][j], i the u index
    double boundaryMismatch = 0.0;         // the two external edges' shared corner block
    double boundaryTruncation = 0.0;
};

Complex modeRotation(int n, int l) { return std::polar(1.0L, 2 * pi() * l / n); }

ModePatch buildModePatch(const Valence& valence, int l) {
    const Complex rotation = modeRotation(valence.n, l);
    ModePatch patch;
    for (int u = 0; u < kUnknowns; ++u) {
        const auto [i, j] = kUnknownPoints[u];
        patch.c[i][j] = unknownForm(u);
    }
    // C0 across the internal edge: C(u,0) = E^l C(0,u), so c_0i = conj(E^l) c_i0.
    for (int i = 1; i <= 4; ++i) patch.c[0][i] = std::conj(rotation) * patch.c[i][0];

    const BoundaryNet net = modeBoundaryNet(rotation, l == 0);
    const auto psi = psiNet(valence);
    const EdgeRows<Form> edgeV = externalEdgeRows(net, psi);              // c_{i,7-d}
    const EdgeRows<Form> edgeU = externalEdgeRows(transposed(net), psi);  // c_{7-d,i} by symmetry of psi
    patch.boundaryTruncation = std::max(edgeV.truncation, edgeU.truncation);
    for (int d = 0; d < 3; ++d)
        for (int i = 0; i < 8; ++i) {
            patch.c[i][7 - d] = edgeV.rows[d][i];
            if (i < 5) patch.c[7 - d][i] = edgeU.rows[d][i];
        }
    for (int d = 0; d < 3; ++d)
        for (int i = 5; i < 8; ++i)
            patch.boundaryMismatch = std::max(
                patch.boundaryMismatch,
                static_cast<double>((edgeU.rows[d][i] - patch.c[7 - d][i]).cwiseAbs().maxCoeff()));
    return patch;
}

// Named constraint rows of a mode patch: g1_i, g2_i (Bezier coefficients of the
// G1 and G2 conditions, Section 5), h0_i, h1_i, h2_i (power coefficients of
// G, G^v - H^v, G^vv + H^vv, Section 9), and single points.
struct Constraints {
    std::map<std::string, Form> rows;
};

Constraints buildConstraints(const ModePatch& patch, const Valence& valence, Complex rotation) {
    const auto& c = patch.c;
    const Complex e = rotation;
    // G(u,v) = C(u,v), H(u,v) = E^l C(v,u) along v = 0 (docs/loop2004-notes.md conventions).
    const EdgeConditions<Form> edge = edgeConditions(c, c, e, valence);
    const std::vector<Form>& g1Bezier = edge.g1;
    const std::vector<Form>& g2Bezier = edge.g2;
    const FormPolynomial<Form>& h0 = edge.h0;
    const FormPolynomial<Form>& h1 = edge.h1;
    const FormPolynomial<Form>& h2 = edge.h2;

    Constraints constraints;
    for (int i = 0; i <= 7; ++i) constraints.rows["g1_" + std::to_string(i)] = g1Bezier[i];
    for (int i = 0; i <= 8; ++i) constraints.rows["g2_" + std::to_string(i)] = g2Bezier[i];
    for (int i = 0; i <= 7; ++i) {
        constraints.rows["h0_" + std::to_string(i)] = h0[i];
        constraints.rows["h1_" + std::to_string(i)] = h1[i];
        constraints.rows["h2_" + std::to_string(i)] = h2[i];
    }
    constraints.rows["c00"] = c[0][0];
    constraints.rows["c10"] = c[1][0];
    constraints.rows["c20"] = c[2][0];
    // C(0,0) = E^l C(0,0): the common point lives in mode 0 only.
    constraints.rows["C0"] = (1.0L - e) * c[0][0];
    return constraints;
}

const std::vector<std::string>& continuityRowNames() {
    static const std::vector<std::string> names = [] {
        std::vector<std::string> list = {"C0"};
        for (int i = 0; i <= 7; ++i) list.push_back("g1_" + std::to_string(i));
        for (int i = 0; i <= 8; ++i) list.push_back("g2_" + std::to_string(i));
        return list;
    }();
    return names;
}

// Section 9's constraint table with the corrections of docs/loop2004-notes.md.
std::vector<std::string> loopConstraintSet(int n, int l) {
    std::vector<std::string> set = {"C0"};
    const bool halfTurn = (n % 2 == 0) && (2 * l == n) && n >= 6;
    for (int i = 0; i <= 4; ++i) {
        std::string g1 = "g1_" + std::to_string(i);
        if (i == 1 && halfTurn) g1 = (n == 6) ? "h1_6" : "g2_0";  // 7(1+E^l) c11 vanishes
        set.push_back(g1);
        std::string g2 = "g2_" + std::to_string(i + 1);
        // n = 3, l = 0: g2_1 is a multiple of (1 + 2 C_n) and vanishes identically.
        if (i == 0 && n == 3 && l == 0) g2 = "h1_7";
        set.push_back(g2);
    }
    for (const char* name : {"h0_6", "h0_7", "h2_6", "h2_7"}) set.push_back(name);
    if (l == 0) {
        for (const char* name : {"h0_4", "h0_5", "h2_5"}) set.push_back(name);
    } else if (l == 1) {
        set.push_back(n == 3 ? "h0_4" : "g2_0");  // n = 3: g2_0 depends on g1_0, g1_1
        for (const char* name : {"h0_5", "h2_5"}) set.push_back(name);
    } else if (l == 2) {
        for (const char* name : {"h0_5", "h1_7", "c00"}) set.push_back(name);
    } else {
        for (const char* name : {"h1_7", "c10", "c20"}) set.push_back(name);
    }
    if (n == 4) {  // G2 reduces to C2: two more rows pick the bicubic patch
        if (l <= 1) {
            set.push_back("h1_7");
            set.push_back("h1_6");
        } else {
            set.push_back("h1_6");
            set.push_back("h1_5");
        }
    }
    return set;
}

std::string joinNames(const std::vector<std::string>& names) {
    std::string joined;
    for (const std::string& name : names) joined += (joined.empty() ? "" : " ") + name;
    return joined;
}

// === Linear algebra

using RowMatrix = Eigen::Matrix<Complex, Eigen::Dynamic, kFormSize>;

RowMatrix stackRows(const Constraints& constraints, const std::vector<std::string>& names,
                    const std::vector<Form>& extraRows = {}) {
    RowMatrix rows(names.size() + extraRows.size(), kFormSize);
    int r = 0;
    for (const std::string& name : names) rows.row(r++) = constraints.rows.at(name);
    for (const Form& extra : extraRows) rows.row(r++) = extra;
    return rows;
}

// The mode patch as two matrices: c = pointsFromUnknowns * y + pointsFromData * x.
void patchMatrices(const ModePatch& patch, MatrixLong& fromUnknowns, MatrixLong& fromData) {
    fromUnknowns.resize(64, kUnknowns);
    fromData.resize(64, kDataCount);
    for (int i = 0; i < 8; ++i)
        for (int j = 0; j < 8; ++j) {
            fromUnknowns.row(i * 8 + j) = patch.c[i][j].head(kUnknowns);
            fromData.row(i * 8 + j) = patch.c[i][j].tail(kDataCount);
        }
}

// Solution of one mode: the 64 x 7 matrix from mode data to the mode patch.
struct ModeSolution {
    MatrixLong points;  // 64 x kDataCount
    ModeDiagnostics diagnostics;
};

// Loop04: the square (or consistent overdetermined) system of Section 9, then
// the centre points by degree minimization and averaging.
ModeSolution solveLoop04(const ModePatch& patch, const Constraints& constraints, int n, int l) {
    const std::vector<std::string> names = loopConstraintSet(n, l);
    const CleanRows clean = cleanRows(stackRows(constraints, names), kCoreUnknowns, kDataCount);
    const MatrixLong a = clean.unknownPart.leftCols(kCoreUnknowns);
    Eigen::JacobiSVD<Eigen::MatrixXcd> svd(toDouble(a), Eigen::ComputeThinU | Eigen::ComputeThinV);
    svd.setThreshold(1e-10);
    const Eigen::MatrixXcd start = svd.solve(-toDouble(clean.dataPart));
    const MatrixLong core = refineSolution(svd, a, clean.dataPart, start);  // 17 x 7

    MatrixLong fromUnknowns, fromData;
    patchMatrices(patch, fromUnknowns, fromData);
    MatrixLong unknowns = MatrixLong::Zero(kUnknowns, kDataCount);
    unknowns.topRows(kCoreUnknowns) = core;
    MatrixLong points = fromUnknowns * unknowns + fromData;  // centres still zero

    // Centre points (Section 9): give the curves c_3., c_4., c_.3, c_.4 degree 5
    // by cancelling their t^7 and t^6 power coefficients, then average.
    const auto power = bernsteinToPower<Real>(7);
    Eigen::Matrix<Real, 2, 2> leading;
    leading << power(7, 3), power(7, 4), power(6, 3), power(6, 4);
    const MatrixLong inverse = leading.inverse().cast<Complex>();
    auto reduce = [&](auto&& index) {  // index(j) -> point row of the curve's j-th coefficient
        MatrixLong rhs = MatrixLong::Zero(2, kDataCount);
        for (int j = 0; j < 8; ++j) {
            if (j == 3 || j == 4) continue;
            rhs.row(0) -= power(7, j) * points.row(index(j));
            rhs.row(1) -= power(6, j) * points.row(index(j));
        }
        return MatrixLong(inverse * rhs);
    };
    const MatrixLong row3 = reduce([](int j) { return 3 * 8 + j; });
    const MatrixLong row4 = reduce([](int j) { return 4 * 8 + j; });
    const MatrixLong column3 = reduce([](int i) { return i * 8 + 3; });
    const MatrixLong column4 = reduce([](int i) { return i * 8 + 4; });
    const Real half = 0.5L;
    points.row(3 * 8 + 3) = half * (row3.row(0) + column3.row(0));
    points.row(3 * 8 + 4) = half * (row3.row(1) + column4.row(0));
    points.row(4 * 8 + 3) = half * (row4.row(0) + column3.row(1));
    points.row(4 * 8 + 4) = half * (row4.row(1) + column4.row(1));

    ModeSolution solution;
    solution.points = points;
    auto& diagnostics = solution.diagnostics;
    diagnostics.mode = l;
    diagnostics.unknowns = kCoreUnknowns;
    diagnostics.rows = static_cast<int>(a.rows());
    diagnostics.rank = static_cast<int>(svd.rank());
    const auto& sigma = svd.singularValues();
    diagnostics.conditionNumber = sigma(sigma.size() - 1) > 0 ? sigma(0) / sigma(sigma.size() - 1)
                                                              : std::numeric_limits<double>::infinity();
    diagnostics.residual = std::max(clean.inconsistency, relativeResidual(a, core, clean.dataPart));
    diagnostics.constraintSet = joinNames(names);
    return solution;
}

// Fair and FairLimit: keep every C0/G1/G2 row, eliminate them through the SVD
// null space (the G2 rows are redundant, so a KKT matrix of all of them is
// singular), then minimize the fourth-derivative energy over what is left.
ModeSolution solveFair(const ModePatch& patch, const Constraints& constraints, int l,
                       const std::vector<Form>& extraRows, const std::string& extraNames) {
    const CleanRows clean =
        cleanRows(stackRows(constraints, continuityRowNames(), extraRows), kUnknowns, kDataCount);
    Eigen::JacobiSVD<Eigen::MatrixXcd> svd(toDouble(clean.unknownPart), Eigen::ComputeFullV | Eigen::ComputeThinU);
    svd.setThreshold(1e-10);
    const int rank = static_cast<int>(svd.rank());
    const Eigen::MatrixXcd particular = svd.solve(-toDouble(clean.dataPart));  // 21 x 7
    const Eigen::MatrixXcd nullSpace = svd.matrixV().rightCols(kUnknowns - rank);

    MatrixLong fromUnknowns, fromData;
    patchMatrices(patch, fromUnknowns, fromData);
    // The energy only picks a point of the solution space: double suffices.
    const Eigen::MatrixXcd fromUnknownsDouble = toDouble(fromUnknowns);
    const Eigen::MatrixXcd& energy = fourthDerivativeEnergy().cast<ComplexDouble>();
    const Eigen::MatrixXcd basis = fromUnknownsDouble * nullSpace;
    const Eigen::MatrixXcd hessian = basis.adjoint() * energy * basis;
    const Eigen::MatrixXcd gradient =
        basis.adjoint() * energy * (fromUnknownsDouble * particular + toDouble(fromData));
    Eigen::MatrixXcd start = particular;
    if (nullSpace.cols() > 0) start -= nullSpace * hessian.ldlt().solve(gradient);
    const MatrixLong unknowns = refineSolution(svd, clean.unknownPart, clean.dataPart, start);

    ModeSolution solution;
    solution.points = fromUnknowns * unknowns + fromData;
    auto& diagnostics = solution.diagnostics;
    diagnostics.mode = l;
    diagnostics.unknowns = kUnknowns;
    diagnostics.rows = static_cast<int>(clean.unknownPart.rows());
    diagnostics.rank = rank;
    diagnostics.conditionNumber = conditionOf(hessian);
    diagnostics.residual =
        std::max(clean.inconsistency, relativeResidual(clean.unknownPart, unknowns, clean.dataPart));
    diagnostics.constraintSet = "C0 g1_0..7 g2_0..8" + extraNames + ", min E4 over " +
                                std::to_string(nullSpace.cols()) + " dof";
    return solution;
}

// Left eigenvector of the Catmull-Clark subdivision matrix restricted to mode 1
// of the 1-ring (edge points e, face points f; f_k lies between e_k and
// e_(k-1)): the functional whose value is the limit tangent coefficient.
Eigen::Matrix<Complex, 2, 1> limitTangentFunctional(Complex rotation) {
    // f'_k = (v + e_k + e_(k-1) + f_k)/4, e'_k = (v + e_k + f'_k + f'_(k+1))/4.
    using Matrix2 = Eigen::Matrix<Complex, 2, 2>;
    Matrix2 subdivision;
    const Complex onePlus = 1.0L + rotation;
    subdivision << 0.25L + std::norm(onePlus) / 16.0L, onePlus / 16.0L,  //
        std::conj(onePlus) / 4.0L, 0.25L;
    Eigen::ComplexEigenSolver<Matrix2> solver(subdivision.transpose());
    const int dominant = std::abs(solver.eigenvalues()(0)) > std::abs(solver.eigenvalues()(1)) ? 0 : 1;
    Eigen::Matrix<Complex, 2, 1> functional = solver.eigenvectors().col(dominant);
    return functional / functional(0);
}

MatrixLong solveMode(int n, int l, Variant variant, ModeDiagnostics& diagnostics, ComplexDouble& tangentScale) {
    const Valence valence(n);
    const Complex rotation = modeRotation(n, l);
    const ModePatch patch = buildModePatch(valence, l);
    const Constraints constraints = buildConstraints(patch, valence, rotation);
    ModeSolution solution;
    if (variant == Variant::Loop04) {
        solution = solveLoop04(patch, constraints, n, l);
    } else if (variant == Variant::Fair || l > 1) {
        solution = solveFair(patch, constraints, l, {}, "");
    } else if (l == 0) {
        // Common point = Catmull-Clark limit point (n a00 + 4 e-hat + f-hat)/(n+5) in mode 0.
        const Real size = n + 5.0L;
        const Form limit = constraints.rows.at("c00") - dataForm(kA00, n / size) - dataForm(kA10, 4 / size) -
                           dataForm(kA11, 1 / size);
        solution = solveFair(patch, constraints, l, {limit}, " limit");
    } else {
        // Tangent coefficient = s * (limit tangent functional); s chosen per
        // valence to minimize the energy summed over a unit basis of mode data.
        const Eigen::Matrix<Complex, 2, 1> functional = limitTangentFunctional(rotation);
        auto solveFor = [&](Complex scale) {
            const Form tangent = constraints.rows.at("c10") - dataForm(kA10, scale * functional(0)) -
                                 dataForm(kA11, scale * functional(1));
            return solveFair(patch, constraints, l, {tangent}, " tangent");
        };
        const ModeSolution atZero = solveFor(0.0L), atOne = solveFor(1.0L);
        const Eigen::MatrixXcd& energy = fourthDerivativeEnergy().cast<ComplexDouble>();
        const Eigen::MatrixXcd base = toDouble(atZero.points.rightCols(kDataCount - 1));
        const Eigen::MatrixXcd slope = toDouble(atOne.points.rightCols(kDataCount - 1)) - base;
        tangentScale = -(slope.adjoint() * energy * base).trace() / (slope.adjoint() * energy * slope).trace();
        solution = solveFor(Complex(tangentScale));
    }
    diagnostics = solution.diagnostics;
    diagnostics.residual = std::max({diagnostics.residual, patch.boundaryMismatch, patch.boundaryTruncation});
    return solution.points;
}

// === Spatial stencils

CapModes solveModes(int n, Variant variant) {
    CapModes solved;
    solved.valence = n;
    solved.variant = variant;
    for (int l = 0; l <= n / 2; ++l) {
        ModeDiagnostics diagnostics;
        solved.modes.push_back(solveMode(n, l, variant, diagnostics, solved.tangentScale));
        solved.diagnostics.push_back(diagnostics);
    }
    return solved;
}

CapStencil stencilFromModes(const CapModes& solved) {
    const int n = solved.valence;
    const std::vector<MatrixLong>& modes = solved.modes;
    const int modeCount = static_cast<int>(modes.size());
    CapStencil stencil;
    stencil.valence = n;
    stencil.variant = solved.variant;
    stencil.degree = kBisepticDegree;
    stencil.modes = solved.diagnostics;
    stencil.tangentScale = solved.tangentScale;
    // Inverse DFT (Section 2) with mode n-l the conjugate of mode l:
    // c^0_ij = sum_l M^l x^l, x^l_m = (1/n) sum_k conj(E)^(k l) a^k_m.
    // Summed in long double, rounded once. Phases by (k l) mod n from one table.
    std::vector<Complex> phases(n);
    for (int j = 0; j < n; ++j) phases[j] = std::polar(1.0L, -2 * pi() * j / n);
    using VectorLong = Eigen::Matrix<long double, Eigen::Dynamic, 1>;
    stencil.weights = Eigen::MatrixXd::Zero(64, 6 * n + 1);
    stencil.weights.col(0) = modes[0].col(kA00).real().cast<double>();
    for (int k = 0; k < n; ++k) {
        for (int m = 1; m < kDataCount; ++m) {
            VectorLong column = VectorLong::Zero(64);
            for (int l = 0; l < n; ++l) {
                const bool mirrored = l >= modeCount;
                const Complex phase = phases[(static_cast<long>(k) * l) % n];
                if (mirrored)
                    column += (modes[n - l].col(m).conjugate() * phase).real();
                else
                    column += (modes[l].col(m) * phase).real();
            }
            stencil.weights.col(1 + 6 * k + (m - 1)) = (column / static_cast<long double>(n)).cast<double>();
        }
    }
    // Affine invariance to the last bit: every row sums to 1 through its a00
    // weight. The solves leave row sums 1 +- 1e-14 (for the fair variants the
    // energy minimum's error, which lies in the null space of the G1/G2 rows:
    // G2-consistent, and so is moving it onto a00); left in, a cage 1 away
    // from the origin moved the bishop's caps by 2e-14 and their curvature by
    // 1e-6 of 1/D.
    for (int r = 0; r < 64; ++r) {
        long double others = 0.0L;
        for (int c = 1; c < 6 * n + 1; ++c) others += stencil.weights(r, c);
        stencil.weights(r, 0) = static_cast<double>(1.0L - others);
    }
    return stencil;
}

// Section 4: the bicubic nets b^k = Q P^k Q^T, with the missing corner b_00 at
// the Catmull-Clark limit point so that the n proxy patches meet with C0.
CapStencil computeProxy(int n) {
    CapStencil stencil;
    stencil.valence = n;
    stencil.variant = Variant::Proxy;
    stencil.degree = 3;
    static const int labels[kDataCount][2] = {{0, 0}, {1, 0}, {2, 0}, {1, 1}, {1, 2}, {2, 1}, {2, 2}};
    Eigen::MatrixXd grid[4][4];
    for (int r = 0; r < 4; ++r)
        for (int c = 0; c < 4; ++c) {
            grid[r][c] = Eigen::MatrixXd::Zero(1, 6 * n + 1);
            const GridEntry entry = bsplineGridEntry(r - 1, c - 1);
            if (!entry.present) continue;
            grid[r][c](0, ringColumn(n, entry.sectorOffset, labels[entry.label][0], labels[entry.label][1])) = 1.0;
        }
    const Eigen::Matrix4d& q = bsplineToBezier();
    stencil.weights = Eigen::MatrixXd::Zero(16, 6 * n + 1);
    for (int i = 0; i < 4; ++i)
        for (int j = 0; j < 4; ++j)
            for (int r = 0; r < 4; ++r)
                for (int c = 0; c < 4; ++c) stencil.weights.row(i * 4 + j) += q(i, r) * q(j, c) * grid[r][c];
    stencil.weights.row(0).setZero();
    stencil.weights(0, 0) = n / (n + 5.0);
    for (int k = 0; k < n; ++k) {
        stencil.weights(0, ringColumn(n, k, 1, 0)) += 4.0 / (n * (n + 5.0));
        stencil.weights(0, ringColumn(n, k, 1, 1)) += 1.0 / (n * (n + 5.0));
    }
    return stencil;
}

}  // namespace

const char* variantName(Variant variant) {
    switch (variant) {
        case Variant::Loop04: return "loop04";
        case Variant::Fair: return "fair";
        case Variant::FairLimit: return "fair-limit";
        case Variant::Proxy: return "proxy";
    }
    return "?";
}

std::optional<Variant> parseVariant(const std::string& name) {
    for (Variant variant : {Variant::Loop04, Variant::Fair, Variant::FairLimit, Variant::Proxy})
        if (name == variantName(variant)) return variant;
    return std::nullopt;
}

int ringColumn(int valence, int sector, int i, int j) {
    sector = ((sector % valence) + valence) % valence;
    if (i == 0 && j == 0) return 0;
    if (i == 0) return ringColumn(valence, sector - 1, j, 0);  // a^k_0j = a^(k-1)_j0
    static const int index[3][3] = {{-1, -1, -1}, {0, 2, 3}, {1, 4, 5}};
    if (i < 0 || i > 2 || j < 0 || j > 2) return -1;
    return 1 + 6 * sector + index[i][j];
}

std::array<int, 3> ringLabel(int valence, int column) {
    (void)valence;
    if (column == 0) return {0, 0, 0};
    static const int labels[6][2] = {{1, 0}, {2, 0}, {1, 1}, {1, 2}, {2, 1}, {2, 2}};
    const int sector = (column - 1) / 6, m = (column - 1) % 6;
    return {sector, labels[m][0], labels[m][1]};
}

double CapStencil::sectorWeight(int sector, int row, int column) const {
    if (column == 0) return weights(row, 0);
    const int labelSector = (column - 1) / 6;
    const int rotated = ((labelSector - sector) % valence + valence) % valence;
    return weights(row, 1 + 6 * rotated + (column - 1) % 6);
}

CapStencil computeCapStencil(int valence, Variant variant) {
    if (valence < kMinValence || valence > kMaxValence)
        throw std::invalid_argument("valence " + std::to_string(valence) + " outside " +
                                    std::to_string(kMinValence) + ".." + std::to_string(kMaxValence));
    return variant == Variant::Proxy ? computeProxy(valence) : stencilFromModes(computeCapModes(valence, variant));
}

CapModes computeCapModes(int valence, Variant variant) {
    if (valence < kMinValence || valence > kMaxValence)
        throw std::invalid_argument("valence " + std::to_string(valence) + " outside " +
                                    std::to_string(kMinValence) + ".." + std::to_string(kMaxValence));
    if (variant == Variant::Proxy) throw std::invalid_argument("the proxy variant has no mode patches");
    return solveModes(valence, variant);
}

std::shared_ptr<const CapModes> capModes(int valence, Variant variant) {
    return detail::cached<CapModes>(valence, variant, [&] { return computeCapModes(valence, variant); });
}

std::shared_ptr<const CapStencil> capStencil(int valence, Variant variant) {
    return detail::cached<CapStencil>(valence, variant, [&] {
        return variant == Variant::Proxy ? computeCapStencil(valence, variant)
                                         : stencilFromModes(*capModes(valence, variant));
    });
}

std::vector<std::vector<Eigen::Vector3d>> applyCapStencil(const CapStencil& stencil,
                                                          const std::vector<Eigen::Vector3d>& ring) {
    const int n = stencil.valence;
    std::vector<std::vector<Eigen::Vector3d>> patches(n);
    for (int k = 0; k < n; ++k) {
        patches[k].assign(stencil.pointsPerPatch(), Eigen::Vector3d::Zero());
        for (int row = 0; row < stencil.pointsPerPatch(); ++row)
            for (int column = 0; column < stencil.columns(); ++column)
                patches[k][row] += stencil.sectorWeight(k, row, column) * ring[column];
    }
    return patches;
}

Eigen::Vector3d limitPoint(int valence, const std::vector<Eigen::Vector3d>& ring) {
    const int n = valence;
    Eigen::Vector3d sum = n * n * ring[0];
    for (int k = 0; k < n; ++k) sum += 4.0 * ring[ringColumn(n, k, 1, 0)] + ring[ringColumn(n, k, 1, 1)];
    return sum / (n * (n + 5.0));
}

}  // namespace osdg2::stencil
