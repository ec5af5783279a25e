// G2 caps at boundary and crease vertices (issue 12, part 2): the interior
// construction of cap_stencil.cpp (Loop 2004, Sections 4-8, and the fair
// variants of issue 6) set up in the spatial domain, since a fan is not cyclic
// and the DFT does not apply.
//
// A boundary fan of k faces is half of an interior valence-2k configuration:
// the bilinear phi of Section 6 takes the sector angle pi/k, psi of Section 8
// is built for C = cos(pi/k). The k patches' control points are linear forms
// over [unknowns | 2-ring]: the three outer rows and columns of every patch
// come from the bicubic nets B^j (equation 2, with OpenSubdiv's phantom points
// 2 boundary - interior where a row or column crosses the boundary)
// reparameterized by psi; the two boundary edges are the degree-elevated
// uniform cubic B-spline of the boundary polygon; the inner points are
// unknowns shared across the internal edges. The G1/G2 conditions of every
// internal edge form one linear system; its SVD null space is fixed by
// minimum fourth-derivative energy (as Fair), for FairLimit with the limit
// tangent plane of Catmull-Clark added as one more condition.
#include "osdg2/stencil/boundary_cap_stencil.h"

#include "cap_construction.h"
#include "osdg2/stencil/bernstein.h"

#include <Eigen/Sparse>

#include <algorithm>
#include <cmath>
#include <map>
#include <mutex>
#include <stdexcept>

namespace osdg2::stencil {

namespace {

using namespace construction;
// The forms and solutions in long double, the solvers in double (cap_construction.h).
using Form = Eigen::Matrix<Real, 1, Eigen::Dynamic>;
using Net = BezierNet<Form>;
using MatrixLong = Eigen::Matrix<Real, Eigen::Dynamic, Eigen::Dynamic>;

// Weights of the degree-elevated uniform cubic (boundaryCurveWeights) in
// RealType: integer numerators and denominator, one rounding.
template <class RealType>
std::array<RealType, 4> curveWeights(int degree, int index) {
    if (degree < 3 || degree > 7 || index < 0 || index > degree)
        throw std::invalid_argument("boundaryCurveWeights: degree " + std::to_string(degree) + ", index " +
                                    std::to_string(index));
    // Bezier points of the uniform cubic segment: 6 b = Q6 P (bsplineToBezier);
    // raised to `degree`: c_i = sum_j C(3,j) C(d-3,i-j) / C(d,i) b_j.
    static const int q6[4][4] = {{1, 4, 1, 0}, {0, 4, 2, 0}, {0, 2, 4, 0}, {0, 1, 4, 1}};
    std::array<RealType, 4> weights{};
    const RealType denominator = static_cast<RealType>(6.0 * binomial(degree, index));
    for (int m = 0; m < 4; ++m) {
        double numerator = 0.0;
        for (int j = 0; j <= 3; ++j) numerator += binomial(3, j) * binomial(degree - 3, index - j) * q6[j][m];
        weights[m] = static_cast<RealType>(numerator) / denominator;
    }
    return weights;
}

// A sector's six 2-ring labels in column order (kA10..kA22), and a00.
constexpr int kLabels[6][2] = {{1, 0}, {2, 0}, {1, 1}, {1, 2}, {2, 1}, {2, 2}};
constexpr int kCenter[2] = {0, 0};

// === The fan's linear forms

// Which inner control points (i, l <= 4) of which patch are unknowns, and the
// size of the forms [unknowns | 2-ring columns].
class FanForms {
public:
    explicit FanForms(int faces) : faces_(faces), index_(faces) {
        for (int j = 0; j < faces; ++j)
            for (int i = 1; i <= 4; ++i)
                for (int l = 0; l <= 4; ++l) {
                    // Patch k-1's edge v = 0 is the boundary curve; the edge
                    // u = 0 of every patch is its predecessor's v = 0 (or the
                    // other boundary curve).
                    const bool boundary = (j == faces - 1 && l == 0);
                    index_[j][i][l] = boundary ? -1 : unknowns_++;
                }
    }
    int faces() const { return faces_; }
    int unknowns() const { return unknowns_; }
    int data() const { return 6 * faces_ + 3; }
    int size() const { return unknowns_ + data(); }
    int unknownIndex(int patch, int i, int l) const { return index_[patch][i][l]; }

    Form zero() const { return Form::Zero(size()); }
    Form unknown(int index) const {
        Form form = zero();
        form[index] = 1.0;
        return form;
    }
    Form column(int column) const {
        Form form = zero();
        form[unknowns_ + column] = 1.0;
        return form;
    }
    // Control point `index` of one side's boundary curve.
    Form boundaryCurve(BoundarySide side, int degree, int index) const {
        const std::array<int, 4> columns = boundaryCurveColumns(faces_, side);
        const std::array<Real, 4> weights = curveWeights<Real>(degree, index);
        Form form = zero();
        for (int m = 0; m < 4; ++m) form[unknowns_ + columns[m]] += weights[m];
        return form;
    }

private:
    int faces_;
    int unknowns_ = 0;
    std::vector<std::array<std::array<int, 5>, 5>> index_;
};

// Bezier net B^j of the missing bicubic patch of sector j: equation (2)'s
// grid, with OpenSubdiv's phantom rule where a row (sector 0: u = -1) or a
// column (sector k-1: v = -1) would cross the boundary.
BoundaryNet<Form> proxyNet(const FanForms& forms, int sector) {
    const int k = forms.faces();
    BoundaryNet<Form> grid;
    std::array<std::array<bool, 4>, 4> present{};
    for (int r = 0; r < 4; ++r)
        for (int c = 0; c < 4; ++c) {
            grid[r][c] = forms.zero();
            const GridEntry entry = bsplineGridEntry(r - 1, c - 1);
            if (!entry.present) continue;
            const int* label = entry.label == kA00 ? kCenter : kLabels[entry.label - 1];
            const int column = boundaryRingColumn(k, sector + entry.sectorOffset, label[0], label[1]);
            if (column < 0) continue;
            grid[r][c] = forms.column(column);
            present[r][c] = true;
        }
    for (int r = 0; r < 4; ++r)
        for (int c = 0; c < 4; ++c) {
            if (present[r][c] || (r == 0 && c == 0)) continue;  // (-1,-1) does not matter
            if (r == 0 && sector == 0)
                grid[0][c] = 2.0L * grid[1][c] - grid[2][c];
            else if (c == 0 && sector == k - 1)
                grid[r][0] = 2.0L * grid[r][1] - grid[r][2];
            else
                throw std::logic_error("boundary proxy grid: missing point off the boundary");
        }
    return bezierOfGrid(grid);
}

struct FanPatches {
    std::vector<Net> c;         // c[j][i][l]
    double mismatch = 0.0;      // outer rows that two constructions give (corner blocks, shared edges, boundary)
    double truncation = 0.0;    // B o psi above degree 7
};

double distance(const Form& a, const Form& b) { return static_cast<double>((a - b).cwiseAbs().maxCoeff()); }

FanPatches buildFanPatches(const FanForms& forms) {
    const int k = forms.faces();
    const Valence valence(2 * k);
    const auto psi = psiNet(valence);
    FanPatches fan;
    fan.c.resize(k);
    for (int j = 0; j < k; ++j) {
        Net& c = fan.c[j];
        const BoundaryNet<Form> net = proxyNet(forms, j);
        const EdgeRows<Form> edgeV = externalEdgeRows(net, psi);              // c_{i,7-d}
        const EdgeRows<Form> edgeU = externalEdgeRows(transposed(net), psi);  // c_{7-d,i}
        fan.truncation = std::max({fan.truncation, edgeV.truncation, edgeU.truncation});
        for (int d = 0; d < 3; ++d)
            for (int i = 0; i < 8; ++i) {
                c[i][7 - d] = edgeV.rows[d][i];
                if (i < 5) c[7 - d][i] = edgeU.rows[d][i];
            }
        for (int d = 0; d < 3; ++d)
            for (int i = 5; i < 8; ++i) fan.mismatch = std::max(fan.mismatch, distance(edgeU.rows[d][i], c[7 - d][i]));
        for (int i = 1; i <= 4; ++i)
            for (int l = 0; l <= 4; ++l) {
                const int index = forms.unknownIndex(j, i, l);
                if (index >= 0) c[i][l] = forms.unknown(index);
            }
        // Edge u = 0: the Minus boundary curve, or the predecessor's edge v = 0.
        for (int l = 0; l < 8; ++l) {
            const Form edge = j == 0 ? forms.boundaryCurve(BoundarySide::Minus, 7, l) : fan.c[j - 1][l][0];
            if (l >= 5) fan.mismatch = std::max(fan.mismatch, distance(edge, c[0][l]));
            c[0][l] = edge;
        }
        if (j == k - 1)
            for (int i = 1; i < 8; ++i) {
                const Form edge = forms.boundaryCurve(BoundarySide::Plus, 7, i);
                if (i >= 5) fan.mismatch = std::max(fan.mismatch, distance(edge, c[i][0]));
                c[i][0] = edge;
            }
    }
    return fan;
}

// === The spatial system

struct FanSystem {
    MatrixLong rows;  // [unknowns | data]
    std::string names;
};

FanSystem continuityRows(const FanForms& forms, const FanPatches& fan) {
    const int k = forms.faces();
    const Valence valence(2 * k);
    std::vector<Form> rows;
    for (int j = 0; j + 1 < k; ++j) {
        // G = C^j, H(u,v) = C^(j+1)(v,u) along C^j(u,0) = C^(j+1)(0,u).
        const EdgeConditions<Form> edge = edgeConditions(fan.c[j], fan.c[j + 1], 1.0L, valence);
        rows.insert(rows.end(), edge.g1.begin(), edge.g1.end());
        rows.insert(rows.end(), edge.g2.begin(), edge.g2.end());
    }
    FanSystem system;
    system.rows.resize(rows.size(), forms.size());
    for (std::size_t r = 0; r < rows.size(); ++r) system.rows.row(r) = rows[r];
    system.names = "g1_0..7 g2_0..8 on " + std::to_string(k - 1) + " internal edges";
    return system;
}

// c = fromUnknowns * y(used) + fromData * x, per patch (64 rows each).
struct PatchMatrices {
    std::vector<MatrixLong> fromUnknowns, fromData;
    std::vector<std::vector<int>> used;  // the unknowns each patch depends on
};
PatchMatrices patchMatrices(const FanForms& forms, const FanPatches& fan) {
    PatchMatrices m;
    for (const Net& c : fan.c) {
        MatrixLong u(64, forms.unknowns()), d(64, forms.data());
        for (int i = 0; i < 8; ++i)
            for (int l = 0; l < 8; ++l) {
                u.row(i * 8 + l) = c[i][l].head(forms.unknowns());
                d.row(i * 8 + l) = c[i][l].tail(forms.data());
            }
        std::vector<int> used;
        for (int index = 0; index < forms.unknowns(); ++index)
            if (u.col(index).cwiseAbs().maxCoeff() > 0) used.push_back(index);
        m.fromUnknowns.push_back(u(Eigen::all, used));
        m.fromData.push_back(std::move(d));
        m.used.push_back(std::move(used));
    }
    return m;
}

// The energy summed over the patches: y^T H y + 2 y^T G x + const, with H and
// G assembled on each patch's own unknowns only.
struct FanEnergy {
    Eigen::MatrixXd hessian;   // unknowns x unknowns
    Eigen::MatrixXd coupling;  // unknowns x data
};
FanEnergy fanEnergy(const PatchMatrices& m, int unknowns, int data) {
    const Eigen::MatrixXd& energy = fourthDerivativeEnergy();
    FanEnergy result{Eigen::MatrixXd::Zero(unknowns, unknowns), Eigen::MatrixXd::Zero(unknowns, data)};
    for (std::size_t j = 0; j < m.fromUnknowns.size(); ++j) {
        // The energy only picks a point of the solution space: double suffices.
        const Eigen::MatrixXd local = toDouble(m.fromUnknowns[j]);
        result.hessian(m.used[j], m.used[j]) += local.transpose() * energy * local;
        result.coupling(m.used[j], Eigen::all) += local.transpose() * energy * toDouble(m.fromData[j]);
    }
    return result;
}

// The reduced energy Hessian is symmetric positive definite.
double symmetricConditionOf(const Eigen::MatrixXd& matrix) {
    if (matrix.size() == 0) return 1.0;
    const Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> solver(matrix, Eigen::EigenvaluesOnly);
    const Eigen::VectorXd& values = solver.eigenvalues();
    return values(0) > 0 ? values(values.size() - 1) / values(0) : std::numeric_limits<double>::infinity();
}

struct FanSolution {
    std::vector<std::vector<MatrixLong>> points;  // per data block, per patch: 64 x data
    int rows = 0, dropped = 0, rank = 0, freeDofs = 0;
    double residual = 0.0, condition = 0.0;
};

// Fair: every G1/G2 row, eliminated through the SVD null space, the rest by
// minimum fourth-derivative energy; refined in long double (as the interior).
// `rows` = [unknowns | data block 0 | data block 1 ...]: one solve for
// several right-hand sides of the same rows.
FanSolution solveFair(const FanForms& forms, const MatrixLong& rows, const PatchMatrices& m,
                      const FanEnergy& energy) {
    const int unknowns = forms.unknowns(), data = forms.data();
    const int blocks = static_cast<int>((rows.cols() - unknowns) / data);
    const CleanRows<Real> clean = cleanRows(rows, unknowns, blocks * data);
    // BDCSVD: the fan's system grows with k (k = 32: 341 x 636), where
    // JacobiSVD takes ten times as long.
    Eigen::BDCSVD<Eigen::MatrixXd> svd(toDouble(clean.unknownPart), Eigen::ComputeFullV | Eigen::ComputeThinU);
    svd.setThreshold(1e-10);
    const int rank = static_cast<int>(svd.rank());
    const Eigen::MatrixXd particular = svd.solve(-toDouble(clean.dataPart));  // unknowns x (blocks data)
    const Eigen::MatrixXd nullSpace = svd.matrixV().rightCols(unknowns - rank);
    const Eigen::MatrixXd hessian = nullSpace.transpose() * energy.hessian * nullSpace;
    const Eigen::MatrixXd gradient =
        nullSpace.transpose() * (energy.hessian * particular + energy.coupling.replicate(1, blocks));
    Eigen::MatrixXd start = particular;
    if (nullSpace.cols() > 0) start -= nullSpace * hessian.ldlt().solve(gradient);
    const Eigen::SparseMatrix<Real> sparse = clean.unknownPart.sparseView();
    const MatrixLong y = refineSolution(svd, sparse, clean.dataPart, start);

    FanSolution solution;
    for (int b = 0; b < blocks; ++b) {
        std::vector<MatrixLong> points;
        for (std::size_t j = 0; j < m.fromUnknowns.size(); ++j)
            points.push_back(m.fromUnknowns[j] * MatrixLong(y(m.used[j], Eigen::seqN(b * data, data))) +
                             m.fromData[j]);
        solution.points.push_back(std::move(points));
    }
    solution.rows = static_cast<int>(clean.unknownPart.rows());
    solution.dropped = clean.dropped;
    solution.rank = rank;
    solution.freeDofs = unknowns - rank;
    solution.condition = symmetricConditionOf(hessian);
    solution.residual = std::max(clean.inconsistency, relativeResidual(sparse, y, clean.dataPart));
    return solution;
}

// FairLimit's extra row: patch 0's first tangent t_0 = c^0_10 - c00 lies in
// the Catmull-Clark limit tangent plane, t_0 = cos(pi/k) t_-1 + s X with
// t_-1 = c^0_01 - c00 along the boundary and X the cross-boundary limit
// tangent (G1 at every internal edge then puts every t_j in that plane).
Form tangentRow(const FanForms& forms, const FanPatches& fan, Real scale) {
    const int k = forms.faces();
    const Net& c = fan.c[0];
    const BoundaryLimitTangentWeights tangents = boundaryLimitTangentWeights(k);
    Form row = (c[1][0] - c[0][0]) - std::cos(pi() / k) * (c[0][1] - c[0][0]);
    for (int column = 0; column < forms.data(); ++column)
        row[forms.unknowns() + column] -= scale * tangents.across[column];
    return row;
}

// === Tables

void roundRows(BoundaryCapStencil& stencil, const std::vector<MatrixLong>& points) {
    const int k = stencil.faces;
    stencil.weights.resize(64 * k, stencil.columns());
    for (int j = 0; j < k; ++j) stencil.weights.middleRows(64 * j, 64) = points[j].cast<double>();
}

bool isBoundaryCurveRow(int faces, int patch, int i, int l) {
    return (i == 0 && l == 0) || (patch == 0 && i == 0) || (patch == faces - 1 && l == 0);
}

// Boundary-curve rows take their exact weights; every other row sums to 1
// through its a00 weight (as the interior: the solves' 1e-14 of affine error,
// in the null space of the G1/G2 rows, moved onto a00).
void exactRows(BoundaryCapStencil& stencil) {
    const int k = stencil.faces, size = stencil.degree + 1;
    for (int j = 0; j < k; ++j)
        for (int i = 0; i < size; ++i)
            for (int l = 0; l < size; ++l) {
                const int r = stencil.row(j, i, l);
                if (isBoundaryCurveRow(k, j, i, l)) {
                    const BoundarySide side = (j == 0 && i == 0) ? BoundarySide::Minus : BoundarySide::Plus;
                    const std::array<int, 4> columns = boundaryCurveColumns(k, side);
                    const std::array<double, 4> weights = boundaryCurveWeights(stencil.degree, std::max(i, l));
                    stencil.weights.row(r).setZero();
                    for (int m = 0; m < 4; ++m) stencil.weights(r, columns[m]) = weights[m];
                    continue;
                }
                long double others = 0.0L;
                for (int c = 1; c < stencil.columns(); ++c) others += stencil.weights(r, c);
                stencil.weights(r, 0) = static_cast<double>(1.0L - others);
            }
}

BoundaryCapStencil computeBiseptic(int k, Variant variant) {
    BoundaryCapStencil stencil;
    stencil.faces = k;
    stencil.variant = variant;
    stencil.degree = kBisepticDegree;
    const FanForms forms(k);
    const FanPatches fan = buildFanPatches(forms);
    const FanSystem system = continuityRows(forms, fan);
    const PatchMatrices matrices = patchMatrices(forms, fan);
    const FanEnergy energy = fanEnergy(matrices, forms.unknowns(), forms.data());
    FanSolution solution;
    std::vector<MatrixLong> points;
    stencil.constraintSet = system.names;
    if (variant == Variant::Fair) {
        solution = solveFair(forms, system.rows, matrices, energy);
        points = solution.points[0];
    } else {
        // Solved for s = 0 and s = 1 at once; the solution is affine in s, and
        // s minimizes the energy summed over the unit basis of the 2-ring.
        const Form atZero = tangentRow(forms, fan, 0.0L), atOne = tangentRow(forms, fan, 1.0L);
        const int rowCount = static_cast<int>(system.rows.rows());
        MatrixLong rows(rowCount + 1, forms.unknowns() + 2 * forms.data());
        rows << system.rows, system.rows.rightCols(forms.data()),  //
            atZero, atOne.tail(forms.data());
        solution = solveFair(forms, rows, matrices, energy);
        const Eigen::MatrixXd& e = fourthDerivativeEnergy();
        double cross = 0.0, square = 0.0;
        for (int j = 0; j < k; ++j) {
            const Eigen::MatrixXd base = toDouble(solution.points[0][j]);
            const Eigen::MatrixXd slope = toDouble(solution.points[1][j]) - base;
            cross += (slope.transpose() * e * base).trace();
            square += (slope.transpose() * e * slope).trace();
        }
        stencil.tangentScale = -cross / square;
        const Real scale = stencil.tangentScale;
        for (int j = 0; j < k; ++j)
            points.push_back(solution.points[0][j] + scale * (solution.points[1][j] - solution.points[0][j]));
        stencil.constraintSet += ", limit tangent plane";
    }
    stencil.constraintSet += ", min E4 over " + std::to_string(solution.freeDofs) + " dof";
    stencil.unknowns = forms.unknowns();
    stencil.rows = solution.rows;
    stencil.droppedRows = solution.dropped;
    stencil.rank = solution.rank;
    stencil.freeDofs = solution.freeDofs;
    stencil.conditionNumber = solution.condition;
    stencil.residual = std::max({solution.residual, fan.mismatch, fan.truncation});
    roundRows(stencil, points);
    exactRows(stencil);
    return stencil;
}

// The bicubic nets B^j themselves, common corner at the boundary limit point:
// C0 with each other, C2 with the surrounding patches, not G1 inside.
BoundaryCapStencil computeProxy(int k) {
    BoundaryCapStencil stencil;
    stencil.faces = k;
    stencil.variant = Variant::Proxy;
    stencil.degree = 3;
    stencil.constraintSet = "bicubic nets B^j";
    const FanForms forms(k);
    stencil.weights.resize(16 * k, stencil.columns());
    for (int j = 0; j < k; ++j) {
        const BoundaryNet<Form> net = proxyNet(forms, j);
        for (int i = 0; i < 4; ++i)
            for (int l = 0; l < 4; ++l)
                stencil.weights.row(stencil.row(j, i, l)) = toDouble(net[i][l].tail(forms.data()));
    }
    exactRows(stencil);
    return stencil;
}

}  // namespace

int boundaryRingColumn(int faces, int sector, int i, int j) {
    if (i == 0 && j == 0) return 0;
    if (i == 0) return boundaryRingColumn(faces, sector - 1, j, 0);  // a^j_0i = a^(j-1)_i0
    if (i < 0 || i > 2 || j < 0 || j > 2) return -1;
    if (sector == -1) return j == 0 ? i : -1;
    if (sector < 0 || sector >= faces) return -1;
    static const int index[3][3] = {{-1, -1, -1}, {0, 2, 3}, {1, 4, 5}};
    return 3 + 6 * sector + index[i][j];
}

std::array<int, 3> boundaryRingLabel(int faces, int column) {
    (void)faces;
    if (column == 0) return {0, 0, 0};
    if (column <= 2) return {-1, column, 0};
    const int sector = (column - 3) / 6, m = (column - 3) % 6;
    return {sector, kLabels[m][0], kLabels[m][1]};
}

std::array<int, 4> boundaryCurveColumns(int faces, BoundarySide side) {
    const int minus1 = boundaryRingColumn(faces, -1, 1, 0), minus2 = boundaryRingColumn(faces, -1, 2, 0);
    const int plus1 = boundaryRingColumn(faces, faces - 1, 1, 0), plus2 = boundaryRingColumn(faces, faces - 1, 2, 0);
    return side == BoundarySide::Minus ? std::array<int, 4>{plus1, 0, minus1, minus2}
                                       : std::array<int, 4>{minus1, 0, plus1, plus2};
}

std::array<double, 4> boundaryCurveWeights(int degree, int index) { return curveWeights<double>(degree, index); }

Eigen::Vector3d boundaryCurvePoint(int degree, int index, const std::array<Eigen::Vector3d, 4>& polygon) {
    const std::array<double, 4> w = boundaryCurveWeights(degree, index);
    Eigen::Vector3d sum = w[0] * polygon[0] + w[2] * polygon[2];
    sum += w[1] * polygon[1];
    sum += w[3] * polygon[3];
    return sum;
}

BoundaryCapStencil computeBoundaryCapStencil(int faces, Variant variant) {
    if (faces < kMinBoundaryFaces || faces > kMaxBoundaryFaces)
        throw std::invalid_argument("boundary faces " + std::to_string(faces) + " outside " +
                                    std::to_string(kMinBoundaryFaces) + ".." + std::to_string(kMaxBoundaryFaces));
    if (variant == Variant::Proxy) return computeProxy(faces);
    return computeBiseptic(faces, variant == Variant::Loop04 ? Variant::Fair : variant);
}

std::shared_ptr<const BoundaryCapStencil> boundaryCapStencil(int faces, Variant variant) {
    if (variant == Variant::Loop04) variant = Variant::Fair;
    struct Entry {
        std::once_flag once;
        std::shared_ptr<const BoundaryCapStencil> table;
    };
    static std::mutex mutex;
    static std::map<std::pair<int, Variant>, std::shared_ptr<Entry>> cache;
    std::shared_ptr<Entry> entry;
    {
        std::lock_guard<std::mutex> lock(mutex);
        auto& slot = cache[{faces, variant}];
        if (!slot) slot = std::make_shared<Entry>();
        entry = slot;
    }
    // Computed outside the map lock; an exception leaves the flag unset and
    // the next caller retries.
    std::call_once(entry->once, [&] {
        entry->table = std::make_shared<const BoundaryCapStencil>(computeBoundaryCapStencil(faces, variant));
    });
    return entry->table;
}

std::vector<std::vector<Eigen::Vector3d>> applyBoundaryCapStencil(const BoundaryCapStencil& stencil,
                                                                  const std::vector<Eigen::Vector3d>& ring) {
    const int k = stencil.faces, size = stencil.degree + 1;
    std::vector<std::vector<Eigen::Vector3d>> patches(k);
    for (int j = 0; j < k; ++j) {
        patches[j].assign(stencil.pointsPerPatch(), Eigen::Vector3d::Zero());
        for (int i = 0; i < size; ++i)
            for (int l = 0; l < size; ++l) {
                const int r = stencil.row(j, i, l);
                Eigen::Vector3d& point = patches[j][i * size + l];
                std::array<int, 4> curve{-1, -1, -1, -1};
                if (isBoundaryCurveRow(k, j, i, l)) {
                    // The polygon first, as boundaryCurvePoint sums it; the
                    // other columns (zero in the table) add nothing to it.
                    const BoundarySide side = (j == 0 && i == 0) ? BoundarySide::Minus : BoundarySide::Plus;
                    curve = boundaryCurveColumns(k, side);
                    point = stencil.weights(r, curve[0]) * ring[curve[0]] +
                            stencil.weights(r, curve[2]) * ring[curve[2]];
                    point += stencil.weights(r, curve[1]) * ring[curve[1]];
                    point += stencil.weights(r, curve[3]) * ring[curve[3]];
                }
                for (int column = 0; column < stencil.columns(); ++column)
                    if (std::find(curve.begin(), curve.end(), column) == curve.end())
                        point += stencil.weights(r, column) * ring[column];
            }
    }
    return patches;
}

Eigen::Vector3d boundaryLimitPoint(int faces, const std::vector<Eigen::Vector3d>& ring) {
    const std::array<int, 4> c = boundaryCurveColumns(faces, BoundarySide::Minus);
    return boundaryCurvePoint(3, 0, {ring[c[0]], ring[c[1]], ring[c[2]], ring[c[3]]});
}

BoundaryLimitTangentWeights boundaryLimitTangentWeights(int faces) {
    const int k = faces;
    // The 1-ring: a00, e_0..e_k (e_m = a^(m-1)_10), f_0..f_(k-1) (f_j = a^j_11,
    // between e_j and e_(j+1)); Catmull-Clark with the boundary (crease) rules.
    const int size = 2 * k + 2;
    auto edge = [](int m) { return 1 + m; };
    auto face = [k](int j) { return k + 2 + j; };
    Eigen::MatrixXd subdivision = Eigen::MatrixXd::Zero(size, size);
    subdivision(0, 0) = 0.75;
    subdivision(0, edge(0)) = subdivision(0, edge(k)) = 0.125;
    for (int m : {0, k}) subdivision(edge(m), 0) = subdivision(edge(m), edge(m)) = 0.5;
    for (int j = 0; j < k; ++j)
        for (int p : {0, edge(j), edge(j + 1), face(j)}) subdivision(face(j), p) += 0.25;
    for (int m = 1; m < k; ++m) {  // (v + e + f'_(m-1) + f'_m) / 4
        subdivision(edge(m), 0) += 0.25;
        subdivision(edge(m), edge(m)) += 0.25;
        subdivision.row(edge(m)) += 0.25 * (subdivision.row(face(m - 1)) + subdivision.row(face(m)));
    }
    // Vectors symmetric under the reflection e_m <-> e_(k-m), f_j <-> f_(k-1-j)
    // form an invariant subspace; its orthonormal basis reduces the matrix.
    std::vector<Eigen::VectorXd> basis;
    auto add = [&](int a, int b) {
        Eigen::VectorXd v = Eigen::VectorXd::Zero(size);
        v(a) += 1.0;
        v(b) += 1.0;
        basis.push_back(v.normalized());
    };
    add(0, 0);
    for (int m = 0; 2 * m <= k; ++m) add(edge(m), edge(k - m));
    for (int j = 0; 2 * j <= k - 1; ++j) add(face(j), face(k - 1 - j));
    Eigen::MatrixXd b(size, basis.size());
    for (std::size_t i = 0; i < basis.size(); ++i) b.col(i) = basis[i];
    const Eigen::MatrixXd reduced = b.transpose() * subdivision * b;
    Eigen::EigenSolver<Eigen::MatrixXd> solver(reduced.transpose());
    int best = -1;
    for (int i = 0; i < solver.eigenvalues().size(); ++i) {
        const double value = solver.eigenvalues()(i).real();
        if (value < 1.0 - 1e-9 && (best < 0 || value > solver.eigenvalues()(best).real())) best = i;
    }
    Eigen::VectorXd left = b * solver.eigenvectors().col(best).real();
    left.normalize();
    double inward = 0.0;
    for (int m = 1; m < k; ++m) inward += left(edge(m));
    for (int j = 0; j < k; ++j) inward += left(face(j));
    if (inward < 0) left = -left;

    BoundaryLimitTangentWeights result;
    result.acrossEigenvalue = solver.eigenvalues()(best).real();
    result.along = Eigen::VectorXd::Zero(6 * k + 3);
    result.across = Eigen::VectorXd::Zero(6 * k + 3);
    auto edgeColumn = [k](int m) { return boundaryRingColumn(k, m - 1, 1, 0); };
    result.along(edgeColumn(k)) = 0.5;
    result.along(edgeColumn(0)) = -0.5;
    result.across(0) = left(0);
    for (int m = 0; m <= k; ++m) result.across(edgeColumn(m)) = left(edge(m));
    for (int j = 0; j < k; ++j) result.across(boundaryRingColumn(k, j, 1, 1)) = left(face(j));
    return result;
}

Eigen::Vector3d boundaryLimitNormal(int faces, const std::vector<Eigen::Vector3d>& ring) {
    const BoundaryLimitTangentWeights tangents = boundaryLimitTangentWeights(faces);
    Eigen::Vector3d along = Eigen::Vector3d::Zero(), across = Eigen::Vector3d::Zero();
    for (int c = 0; c < 6 * faces + 3; ++c) {
        along += tangents.along(c) * ring[c];
        across += tangents.across(c) * ring[c];
    }
    return along.cross(across).normalized();
}

}  // namespace osdg2::stencil
