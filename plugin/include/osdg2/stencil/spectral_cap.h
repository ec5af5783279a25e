// A valence-n cap evaluated in the frequency domain (Loop 2004, Sections 2, 3
// and 11): the DFT of the 2-ring's six sector columns gives the mode data
// x^l, the mode matrices give the mode patches C^l = M^l x^l, and the inverse
// DFT of the 64 point layers gives the n patches. Per vertex O(n log n)
// (an FFT above a small valence, a direct DFT below), from O(n) numbers per
// valence (the n/2 + 1 matrices M^l), where the dense stencil takes
// O(n^2) of both.
#pragma once

#include "osdg2/stencil/cap_stencil.h"

#include <complex>
#include <cstddef>
#include <memory>
#include <vector>

namespace osdg2::stencil {

class SpectralCap {
public:
    // Scratch space of evaluate(), reused across calls (not thread-safe: one per thread).
    class Workspace;

    // From the mode solutions of one valence and variant; std::invalid_argument
    // when they are incomplete.
    explicit SpectralCap(const CapModes& modes);

    int valence() const { return valence_; }
    Variant variant() const { return variant_; }
    // The dense sector-0 stencil (64 x (6n+1), capStencil()), for rows on
    // request and long double reference sums: computed on first use (O(n^2)).
    const CapStencil& dense() const;
    // Largest |patch k point (i,0) - patch k+1 point (0,i)| on a fixed
    // pseudo-random 2-ring of unit extent: the patches' common edges, which
    // the construction makes equal (Section 5), so that they may share points.
    double sharedEdgeGap() const { return sharedEdgeGap_; }
    // Bytes of the mode matrices evaluate() reads.
    std::size_t modeBytes() const { return modes_.size() * sizeof(std::complex<double>); }
    // The mode matrices M^l without their a00 column, for evaluators of
    // other back ends: entry [(l * 6 + m) * 64 + r], l = 0..n/2, m the six
    // sector labels, r the point.
    const std::vector<std::complex<double>>& modeMatrices() const { return modes_; }

    // The n patches' 64 control points of one scalar component: ring[stride * c]
    // is 2-ring column c (6n+1 columns, CapStencil's order); out[64 k + r]
    // receives point r of patch k. Relative to a00 (column 0): translating
    // the ring translates every point exactly, and the rounding is at the
    // scale of the cap. Summed in double for either Real.
    template <class Real>
    void evaluate(const Real* ring, std::ptrdiff_t stride, Real* out, Workspace& workspace) const;

    // === Low-pass filter (Section 11): modes |l| <= L of the 2-ring kept.
    // The mode patches and the filtered 2-ring of one scalar component, for
    // L >= 0 (keptModes(n, L) = min(L, n/2) modes above 0):
    // - modePoints[64 b + r], b = 0 .. 2 keptModes, are the real mode-patch
    //   points of modePhases(): patch k's point r is sum_b phase_b modePoints[64 b + r],
    //   the cap of the filtered 2-ring (evaluate() on filteredRing);
    // - filteredRing[c], c = 0 .. 6n: the 2-ring with its six sector columns'
    //   modes |l| > L removed (a00 unchanged).
    // Relative to a00 as evaluate(); O(n L) per call.
    template <class Real>
    void evaluateLowPass(const Real* ring, std::ptrdiff_t stride, int lowPassModes, Real* modePoints,
                         Real* filteredRing, Workspace& workspace) const;
    // The same as rows over the unfiltered 2-ring (6n+1 columns): row 64 b + r
    // gives modePoints[64 b + r]; rows of b > 0 sum to 0 (vectors). O(n L).
    Eigen::MatrixXd lowPassModeRows(int lowPassModes) const;
    // One of those rows into weights[0 .. 6n]; std::invalid_argument for a row out of range.
    void lowPassModeRow(int lowPassModes, int row, double* weights) const;

private:
    int valence_ = 0;
    Variant variant_ = kDefaultVariant;
    double sharedEdgeGap_ = 0.0;
    // M^l without the a00 column (it vanishes relative to a00): entry
    // [(l * 6 + m) * 64 + r], l = 0..n/2, m the six sector labels.
    std::vector<std::complex<double>> modes_;
};

class SpectralCap::Workspace {
public:
    Workspace();
    ~Workspace();
    Workspace(const Workspace&) = delete;
    Workspace& operator=(const Workspace&) = delete;

private:
    friend class SpectralCap;
    // cosines_ and sines_ of 2 pi j / n, j = 0..n-1, for the direct sums;
    // kept while the valence stays the same.
    void usePhases(int valence);
    struct Fft;
    std::unique_ptr<Fft> fft_;
    std::vector<double> sequence_, layer_, cosines_, sines_;
    std::vector<std::complex<double>> data_, patches_;
    int phaseValence_ = 0;
};

// Modes above 0 that a low-pass filter of L >= 0 keeps at valence n: min(L, n/2).
int keptModes(int valence, int lowPassModes);
// The phases of patch `sector` for modePoints: phases[0] = 1, then for
// l = 1 .. keptModes cos and sin of 2 pi sector l / n (2 keptModes + 1 values).
template <class Real>
void modePhases(int valence, int sector, int keptModes, Real* phases);
// The filter's weight of 2-ring column (k', m) in the filtered column (k, m),
// d = (k - k') mod n: (1/n) sum_{|l| <= L} cos(2 pi d l / n), over l = -n/2+1 .. n/2.
std::vector<double> lowPassKernel(int valence, int lowPassModes);

// The cached evaluator of a biseptic variant (capModes() and capStencil()
// shared); std::invalid_argument for Proxy or a valence outside
// [kMinValence, kMaxValence].
std::shared_ptr<const SpectralCap> spectralCap(int valence, Variant variant = kDefaultVariant);

}  // namespace osdg2::stencil
