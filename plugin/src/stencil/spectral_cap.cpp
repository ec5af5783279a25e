// Spectral evaluation of a cap (Loop 2004, Sections 2, 3 and 11): patch k is
// c^k = sum_{l=0}^{n-1} E^(k l) M^l x^l, x^l_m = (1/n) sum_k conj(E)^(k l) a^k_m,
// E = e^(2 pi i / n), with mode n-l the conjugate of mode l. The transforms
// are Eigen's FFT (kissfft) above kDirectValence and direct sums with one
// phase table below, where the FFT's per-call cost is the larger.
#include "osdg2/stencil/spectral_cap.h"

#include "table_cache.h"

#include <unsupported/Eigen/FFT>

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

namespace osdg2::stencil {

namespace {
constexpr int kLabels = 6;  // sector labels (1,0),(2,0),(1,1),(1,2),(2,1),(2,2)
constexpr int kPoints = 64;
// Up to this valence the transforms are direct sums (measured: the FFT's
// per-call cost is larger than the n^2/2 sums there).
constexpr int kDirectValence = 16;
}  // namespace

struct SpectralCap::Workspace::Fft {
    Fft() {
        fft.SetFlag(Eigen::FFT<double>::HalfSpectrum);
        fft.SetFlag(Eigen::FFT<double>::Unscaled);
    }
    Eigen::FFT<double> fft;
};

SpectralCap::Workspace::Workspace() : fft_(std::make_unique<Fft>()) {}
SpectralCap::Workspace::~Workspace() = default;

void SpectralCap::Workspace::usePhases(int valence) {
    if (phaseValence_ == valence) return;
    cosines_.resize(valence);
    sines_.resize(valence);
    const long double pi = std::acos(-1.0L);
    for (int j = 0; j < valence; ++j) {
        cosines_[j] = static_cast<double>(std::cos(2.0L * pi * j / valence));
        sines_[j] = static_cast<double>(std::sin(2.0L * pi * j / valence));
    }
    phaseValence_ = valence;
}

SpectralCap::SpectralCap(const CapModes& modes) : valence_(modes.valence), variant_(modes.variant) {
    const int modeCount = valence_ / 2 + 1;
    if (valence_ < kMinValence || static_cast<int>(modes.modes.size()) != modeCount)
        throw std::invalid_argument("SpectralCap: " + std::to_string(modes.modes.size()) + " modes for valence " +
                                    std::to_string(valence_));
    modes_.resize(static_cast<std::size_t>(modeCount) * kLabels * kPoints);
    for (int l = 0; l < modeCount; ++l)
        for (int m = 0; m < kLabels; ++m)
            for (int r = 0; r < kPoints; ++r) {
                const std::complex<long double> value = modes.modes[l](r, 1 + m);
                modes_[(static_cast<std::size_t>(l) * kLabels + m) * kPoints + r] =
                    std::complex<double>(static_cast<double>(value.real()), static_cast<double>(value.imag()));
            }
    // The common edges on a pseudo-random ring (values in [-0.5, 0.5)).
    std::vector<double> ring(6 * static_cast<std::size_t>(valence_) + 1), patches(64 * static_cast<std::size_t>(valence_));
    unsigned state = 12345u;
    for (double& value : ring) {
        state = state * 1664525u + 1013904223u;
        value = static_cast<double>(state >> 8) / 16777216.0 - 0.5;
    }
    Workspace workspace;
    evaluate(ring.data(), 1, patches.data(), workspace);
    for (int k = 0; k < valence_; ++k)
        for (int i = 0; i < 8; ++i)
            sharedEdgeGap_ = std::max(sharedEdgeGap_, std::abs(patches[64 * k + 8 * i] -
                                                               patches[64 * ((k + 1) % valence_) + i]));
}

const CapStencil& SpectralCap::dense() const { return *capStencil(valence_, variant_); }

template <class Real>
void SpectralCap::evaluate(const Real* ring, std::ptrdiff_t stride, Real* out, Workspace& workspace) const {
    const int n = valence_, modeCount = n / 2 + 1;
    const bool direct = n <= kDirectValence;
    Workspace& w = workspace;
    if (direct) w.usePhases(n);  // E^j = cos + i sin of 2 pi j / n, j = (k l) mod n
    const double a00 = static_cast<double>(ring[0]);
    // === Forward DFT of the six sector columns, relative to a00: data_[l * 6 + m] = n x^l_m.
    w.data_.resize(static_cast<std::size_t>(modeCount) * kLabels);
    w.sequence_.resize(n);
    w.patches_.resize(static_cast<std::size_t>(modeCount) * kPoints);
    for (int m = 0; m < kLabels; ++m) {
        for (int k = 0; k < n; ++k) w.sequence_[k] = static_cast<double>(ring[stride * (1 + kLabels * k + m)]) - a00;
        if (direct) {
            for (int l = 0; l < modeCount; ++l) {
                double re = 0.0, im = 0.0;
                for (int k = 0; k < n; ++k) {
                    const int j = static_cast<int>((static_cast<long>(k) * l) % n);
                    re += w.sequence_[k] * w.cosines_[j];
                    im -= w.sequence_[k] * w.sines_[j];
                }
                w.data_[l * kLabels + m] = {re, im};
            }
        } else {
            w.fft_->fft.fwd(w.patches_.data(), w.sequence_.data(), n);  // half spectrum, l = 0..n/2
            for (int l = 0; l < modeCount; ++l) w.data_[l * kLabels + m] = w.patches_[l];
        }
    }
    // === Mode patches: n C^l_r = sum_m M^l_rm (n x^l_m).
    const double scale = 1.0 / n;
    for (int l = 0; l < modeCount; ++l) {
        std::complex<double>* patch = w.patches_.data() + static_cast<std::size_t>(l) * kPoints;
        for (int r = 0; r < kPoints; ++r) patch[r] = 0.0;
        for (int m = 0; m < kLabels; ++m) {
            const std::complex<double> x = w.data_[l * kLabels + m] * scale;
            const std::complex<double>* column = modes_.data() + (static_cast<std::size_t>(l) * kLabels + m) * kPoints;
            for (int r = 0; r < kPoints; ++r) patch[r] += column[r] * x;
        }
    }
    // === Inverse DFT of each point layer: c^k_r = sum_l E^(k l) C^l_r, real.
    w.layer_.resize(n);
    for (int r = 0; r < kPoints; ++r) {
        if (direct) {
            // C^0 + 2 Re sum_{0 < l < n/2} C^l E^(k l) + Re C^(n/2) (-1)^k for even n.
            for (int k = 0; k < n; ++k) {
                double sum = w.patches_[r].real();
                for (int l = 1; l < modeCount; ++l) {
                    const std::complex<double> c = w.patches_[static_cast<std::size_t>(l) * kPoints + r];
                    const int j = static_cast<int>((static_cast<long>(k) * l) % n);
                    const double term = c.real() * w.cosines_[j] - c.imag() * w.sines_[j];
                    sum += 2 * l == n ? term : 2.0 * term;
                }
                w.layer_[k] = sum;
            }
        } else {
            for (int l = 0; l < modeCount; ++l) w.data_[l] = w.patches_[static_cast<std::size_t>(l) * kPoints + r];
            w.fft_->fft.inv(w.layer_.data(), w.data_.data(), n);
        }
        for (int k = 0; k < n; ++k) out[kPoints * k + r] = static_cast<Real>(a00 + w.layer_[k]);
    }
}

// === Low-pass filter (Section 11). With real data mode n-l is the conjugate
// of mode l, so each kept pair 0 < l < n/2 counts twice in the real form
// c Re(E^(k l) C^l), c = 2, and mode n/2 (even n) once.
namespace {
double pairWeight(int valence, int l) { return (l == 0 || 2 * l == valence) ? 1.0 : 2.0; }
}  // namespace

int keptModes(int valence, int lowPassModes) { return std::max(0, std::min(lowPassModes, valence / 2)); }

template <class Real>
void modePhases(int valence, int sector, int kept, Real* phases) {
    const long double pi = std::acos(-1.0L);
    phases[0] = 1;
    for (int l = 1; l <= kept; ++l) {
        const long double angle = 2.0L * pi * static_cast<long double>((static_cast<long>(sector) * l) % valence) / valence;
        phases[2 * l - 1] = static_cast<Real>(std::cos(angle));
        phases[2 * l] = static_cast<Real>(std::sin(angle));
    }
}
template void modePhases<float>(int, int, int, float*);
template void modePhases<double>(int, int, int, double*);
template void modePhases<long double>(int, int, int, long double*);

std::vector<double> lowPassKernel(int valence, int lowPassModes) {
    const int kept = keptModes(valence, lowPassModes);
    const long double pi = std::acos(-1.0L);
    std::vector<double> kernel(valence);
    for (int d = 0; d < valence; ++d) {
        long double sum = 1.0L;
        for (int l = 1; l <= kept; ++l)
            sum += pairWeight(valence, l) *
                   std::cos(2.0L * pi * static_cast<long double>((static_cast<long>(d) * l) % valence) / valence);
        kernel[d] = static_cast<double>(sum / valence);
    }
    return kernel;
}

template <class Real>
void SpectralCap::evaluateLowPass(const Real* ring, std::ptrdiff_t stride, int lowPassModes, Real* modePoints,
                                  Real* filteredRing, Workspace& workspace) const {
    const int n = valence_, kept = keptModes(n, lowPassModes);
    Workspace& w = workspace;
    w.usePhases(n);
    const double a00 = static_cast<double>(ring[0]);
    // === Mode data x^l_m = (1/n) sum_k conj(E)^(k l) (a^k_m - a00), l = 0..kept: direct sums.
    w.data_.resize(static_cast<std::size_t>(kept + 1) * kLabels);
    w.sequence_.resize(n);
    for (int m = 0; m < kLabels; ++m) {
        for (int k = 0; k < n; ++k) w.sequence_[k] = static_cast<double>(ring[stride * (1 + kLabels * k + m)]) - a00;
        for (int l = 0; l <= kept; ++l) {
            double re = 0.0, im = 0.0;
            for (int k = 0; k < n; ++k) {
                const int j = static_cast<int>((static_cast<long>(k) * l) % n);
                re += w.sequence_[k] * w.cosines_[j];
                im -= w.sequence_[k] * w.sines_[j];
            }
            w.data_[l * kLabels + m] = std::complex<double>(re, im) / static_cast<double>(n);
        }
    }
    // === The filtered 2-ring: a00 + sum_{l <= kept} c Re(E^(k l) x^l_m).
    filteredRing[0] = ring[0];
    for (int k = 0; k < n; ++k)
        for (int m = 0; m < kLabels; ++m) {
            double sum = 0.0;
            for (int l = 0; l <= kept; ++l) {
                const std::complex<double> x = w.data_[l * kLabels + m];
                const int j = static_cast<int>((static_cast<long>(k) * l) % n);
                sum += pairWeight(n, l) * (x.real() * w.cosines_[j] - x.imag() * w.sines_[j]);
            }
            filteredRing[1 + kLabels * k + m] = static_cast<Real>(a00 + sum);
        }
    // === Mode patches C^l_r = sum_m M^l_rm x^l_m, in the real form of modePhases.
    for (int l = 0; l <= kept; ++l)
        for (int r = 0; r < kPoints; ++r) {
            std::complex<double> c = 0.0;
            for (int m = 0; m < kLabels; ++m)
                c += modes_[(static_cast<std::size_t>(l) * kLabels + m) * kPoints + r] * w.data_[l * kLabels + m];
            const double weight = pairWeight(n, l);
            if (l == 0) {
                modePoints[r] = static_cast<Real>(a00 + c.real());
            } else {
                modePoints[kPoints * (2 * l - 1) + r] = static_cast<Real>(weight * c.real());
                modePoints[kPoints * (2 * l) + r] = static_cast<Real>(-weight * c.imag());
            }
        }
}

template void SpectralCap::evaluateLowPass<float>(const float*, std::ptrdiff_t, int, float*, float*,
                                                  Workspace&) const;
template void SpectralCap::evaluateLowPass<double>(const double*, std::ptrdiff_t, int, double*, double*,
                                                   Workspace&) const;

void SpectralCap::lowPassModeRow(int lowPassModes, int row, double* weights) const {
    const int n = valence_, kept = keptModes(n, lowPassModes);
    if (row < 0 || row >= kPoints * (2 * kept + 1))
        throw std::invalid_argument("lowPassModeRow: row " + std::to_string(row) + " of " +
                                    std::to_string(kPoints * (2 * kept + 1)));
    const int block = row / kPoints, r = row % kPoints, l = (block + 1) / 2;
    const bool sine = block > 0 && block % 2 == 0;
    const long double pi = std::acos(-1.0L);
    const double weight = pairWeight(n, l) / n;
    double sum = 0.0;
    weights[0] = 0.0;
    for (int k = 0; k < n; ++k) {
        // conj(E)^(k l)
        const long double angle = -2.0L * pi * static_cast<long double>((static_cast<long>(k) * l) % n) / n;
        const std::complex<double> phase(static_cast<double>(std::cos(angle)), static_cast<double>(std::sin(angle)));
        for (int m = 0; m < kLabels; ++m) {
            const std::complex<double> c = modes_[(static_cast<std::size_t>(l) * kLabels + m) * kPoints + r] * phase * weight;
            const double w = sine ? -c.imag() : c.real();
            weights[1 + kLabels * k + m] = w;
            sum += w;
        }
    }
    // a00: the rest of mode 0's affine sum (the modes above sum to 0).
    if (block == 0) weights[0] = 1.0 - sum;
}

Eigen::MatrixXd SpectralCap::lowPassModeRows(int lowPassModes) const {
    const int kept = keptModes(valence_, lowPassModes);
    Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor> rows(kPoints * (2 * kept + 1), 6 * valence_ + 1);
    for (int row = 0; row < rows.rows(); ++row) lowPassModeRow(lowPassModes, row, rows.row(row).data());
    return rows;
}

template void SpectralCap::evaluate<float>(const float*, std::ptrdiff_t, float*, Workspace&) const;
template void SpectralCap::evaluate<double>(const double*, std::ptrdiff_t, double*, Workspace&) const;

std::shared_ptr<const SpectralCap> spectralCap(int valence, Variant variant) {
    return detail::cached<SpectralCap>(valence, variant, [&] {
        if (variant == Variant::Proxy) throw std::invalid_argument("the proxy variant has no mode patches");
        return SpectralCap(*capModes(valence, variant));
    });
}

}  // namespace osdg2::stencil
