// Per-valence stencil tables for the patches that fill the hole around a
// Catmull-Clark extraordinary vertex (Loop, "Second Order Smoothness over
// Extraordinary Vertices", SGP 2004).
//
// A cap stencil maps the 6n+1 points of a valence-n 2-ring to the Bezier
// control points of the patch of sector 0; sector k uses the same weights with
// the 2-ring's sector indices rotated by k (see sectorWeight()).
//
// 2-ring labels (docs/loop2004-notes.md conventions): column 0 is a00, then for each sector
// k = 0..n-1 the six labels (1,0),(2,0),(1,1),(1,2),(2,1),(2,2), with the
// sharing rule a^k_i0 = a^(k+1)_0i. Patch k has the extraordinary point at
// (u,v) = (0,0), u toward a^k_10, and C^k(u,0) = C^(k+1)(0,u).
#pragma once

#include <Eigen/Dense>

#include <array>
#include <complex>
#include <memory>
#include <optional>
#include <string>
#include <vector>

namespace osdg2::stencil {

// The construction that fixes the control points.
enum class Variant {
    Loop04,     // the paper's degree-reduction rules (Section 9, docs/loop2004-notes.md corrections)
    Fair,       // same G2 constraints, leftover freedom by minimum fourth-derivative energy
    FairLimit,  // Fair, plus the common point and tangent plane of the Catmull-Clark limit
    Proxy,      // the bicubic boundary nets b^k of Section 4 (C2 outside, only C0 inside)
};

// "loop04", "fair", "fair-limit", "proxy".
const char* variantName(Variant variant);
std::optional<Variant> parseVariant(const std::string& name);
// The library default (issue 6): FairLimit.
constexpr Variant kDefaultVariant = Variant::FairLimit;

// Valences for which tables are computed. Above kMaxValence the bridge falls
// back to Gregory patches.
constexpr int kMinValence = 3;
constexpr int kMaxValence = 360;

constexpr int kBisepticDegree = 7;

// Diagnostics of one frequency mode's linear system.
struct ModeDiagnostics {
    int mode = 0;               // l
    int unknowns = 0;           // columns of the system
    int rows = 0;               // constraint rows kept (after dropping vanishing rows)
    int rank = 0;               // numerical rank of the constraint rows
    double conditionNumber = 0; // of the solved system (reduced energy Hessian for fair variants)
    double residual = 0;        // relative residual of the constraints at the solution
    std::string constraintSet;  // the rows used, e.g. "g1_0..4 g2_1..5 h0_6 h0_7 h2_6 h2_7 h0_4 ..."
};

struct CapStencil {
    int valence = 0;
    Variant variant = Variant::Loop04;
    int degree = 0;  // 7 for the biseptic variants, 3 for Proxy
    // (degree+1)^2 rows (control point c_ij at row i*(degree+1)+j, i the u index)
    // by 6*valence+1 columns (2-ring labels in the order above).
    Eigen::MatrixXd weights;
    std::vector<ModeDiagnostics> modes;  // empty for Proxy
    // Fair-limit only: the complex scale s of the tangent condition (mode 1).
    std::complex<double> tangentScale{0.0, 0.0};

    int pointsPerPatch() const { return (degree + 1) * (degree + 1); }
    int columns() const { return 6 * valence + 1; }
    // Weight of 2-ring column `column` in control point `row` of the patch of sector k.
    double sectorWeight(int sector, int row, int column) const;
};

// Column index of 2-ring label (k, i, j); (0,0,0) is a00. Accepts any label
// that the sharing rule maps onto a canonical one ((k,0,i) -> (k-1,i,0)).
// Returns -1 for labels outside the 2-ring.
int ringColumn(int valence, int sector, int i, int j);
// The canonical label [k, i, j] of a column.
std::array<int, 3> ringLabel(int valence, int column);

// Computes a table without caching. Throws std::invalid_argument for a valence
// outside [kMinValence, kMaxValence].
CapStencil computeCapStencil(int valence, Variant variant);

// The mode solutions a biseptic table is made of (Section 3): for each mode
// l = 0..n/2 the 64 x 7 complex matrix M^l from the mode data x^l to the mode
// patch C^l = M^l x^l (row i*8 + j, i the u index). x^l_0 is a00's (mode 0
// only), x^l_m = (1/n) sum_k conj(E)^(k l) a^k_m for the six sector labels
// m = 1..6 in column order, E = e^(2 pi i / n); patch k of the cap is
// c^k = sum_{l=0}^{n-1} E^(k l) C^l with C^(n-l) = conj(C^l). Kept in the
// long double of the solves; CapStencil::weights is their inverse DFT.
struct CapModes {
    int valence = 0;
    Variant variant = Variant::Loop04;
    std::vector<Eigen::Matrix<std::complex<long double>, Eigen::Dynamic, Eigen::Dynamic>> modes;  // l = 0..n/2
    std::vector<ModeDiagnostics> diagnostics;
    std::complex<double> tangentScale{0.0, 0.0};  // as CapStencil::tangentScale
};
// Computes them without caching; std::invalid_argument for a valence outside
// [kMinValence, kMaxValence] and for the Proxy variant (no modes).
CapModes computeCapModes(int valence, Variant variant);
// Cached as capStencil() is; capStencil() of a biseptic variant is made from these.
std::shared_ptr<const CapModes> capModes(int valence, Variant variant = kDefaultVariant);

// The cached table: computed on first use, shared afterwards; safe to call from
// several threads at once.
std::shared_ptr<const CapStencil> capStencil(int valence, Variant variant = kDefaultVariant);

// Applies a stencil to a 2-ring (6n+1 points in column order) and returns the
// n patches' control points, patch k row-major as in CapStencil::weights.
std::vector<std::vector<Eigen::Vector3d>> applyCapStencil(const CapStencil& stencil,
                                                          const std::vector<Eigen::Vector3d>& ring);

// Catmull-Clark limit position of a00 from its 2-ring.
Eigen::Vector3d limitPoint(int valence, const std::vector<Eigen::Vector3d>& ring);

}  // namespace osdg2::stencil
