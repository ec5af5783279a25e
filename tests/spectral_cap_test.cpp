// The spectral stage 2 (issue 15): a cap evaluated in the frequency domain
// (stencil::SpectralCap) equals the dense per-valence stencil on the same
// 2-ring, at every valence 3..64 and at 360, with a control that the
// comparison tells the patches apart.
#include "osdg2/stencil/cap_stencil.h"
#include "osdg2/stencil/continuity.h"
#include "osdg2/stencil/spectral_cap.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <vector>

using namespace osdg2::stencil;

namespace {

struct Gaps {
    double same = 0.0;     // spectral patch k against dense patch k
    double shifted = 0.0;  // spectral patch k against dense patch k + 1 (the control)
    double extent = 0.0;   // of the 2-ring about a00
};

// Both evaluations of one jittered 2-ring placed far from the origin.
Gaps compare(int n, Variant variant, unsigned seed) {
    const std::vector<Eigen::Vector3d> ring = [&] {
        std::vector<Eigen::Vector3d> points = randomThreeRing(n, seed, 0.1).twoRing();
        for (Eigen::Vector3d& p : points) p += Eigen::Vector3d(100.0, -50.0, 25.0);
        return points;
    }();
    const std::vector<std::vector<Eigen::Vector3d>> dense = applyCapStencil(*capStencil(n, variant), ring);
    const SpectralCap& spectral = *spectralCap(n, variant);
    SpectralCap::Workspace workspace;
    std::vector<double> out(64 * static_cast<std::size_t>(n));
    Gaps gaps;
    for (const Eigen::Vector3d& p : ring) gaps.extent = std::max(gaps.extent, (p - ring[0]).norm());
    for (int c = 0; c < 3; ++c) {
        spectral.evaluate(ring.front().data() + c, 3, out.data(), workspace);
        for (int k = 0; k < n; ++k)
            for (int r = 0; r < 64; ++r) {
                const double value = out[64 * k + r];
                gaps.same = std::max(gaps.same, std::abs(value - dense[k][r][c]));
                gaps.shifted = std::max(gaps.shifted, std::abs(value - dense[(k + 1) % n][r][c]));
            }
    }
    return gaps;
}

TEST(SpectralCap, EqualsTheDenseStencilAtEveryValence) {
    std::vector<int> valences;
    for (int n = 3; n <= 64; ++n) valences.push_back(n);
    valences.push_back(360);
    double worst = 0.0;
    for (int n : valences) {
        const Gaps gaps = compare(n, kDefaultVariant, 7);
        SCOPED_TRACE("valence " + std::to_string(n));
        // The dense weights are rounded once from long double, the spectral
        // sums in double: a few roundings of the cap's extent.
        EXPECT_LE(gaps.same, 1e-12 * gaps.extent);
        // Negative control: the neighbouring patch is another patch.
        EXPECT_GT(gaps.shifted, 1e-3 * gaps.extent);
        worst = std::max(worst, gaps.same / gaps.extent);
    }
    std::printf("spectral vs dense caps, valences 3..64 and 360: worst %.2e of the 2-ring's extent\n", worst);
}

TEST(SpectralCap, EqualsTheDenseStencilForEveryVariant) {
    for (Variant variant : {Variant::Loop04, Variant::Fair, Variant::FairLimit})
        for (int n : {3, 5, 6, 16, 17, 24}) {
            const Gaps gaps = compare(n, variant, 3);
            EXPECT_LE(gaps.same, 1e-12 * gaps.extent) << variantName(variant) << " valence " << n;
        }
}

TEST(SpectralCap, TranslatesExactly) {
    // Relative to a00: the same ring moved by a power of two gives the moved points.
    const int n = 24;
    std::vector<Eigen::Vector3d> ring = randomThreeRing(n, 5, 0.1).twoRing();
    const SpectralCap& spectral = *spectralCap(n);
    SpectralCap::Workspace workspace;
    std::vector<double> a(64 * n), b(64 * n);
    spectral.evaluate(ring.front().data(), 3, a.data(), workspace);
    for (Eigen::Vector3d& p : ring) p.x() += 1024.0;
    spectral.evaluate(ring.front().data(), 3, b.data(), workspace);
    double worst = 0.0;
    for (int i = 0; i < 64 * n; ++i) worst = std::max(worst, std::abs((b[i] - 1024.0) - a[i]));
    EXPECT_LE(worst, 1e-12);
}

// === Low-pass filter (Section 11)

struct LowPass {
    std::vector<double> modes, filtered;  // per component, 3 interleaved: [3 * i + c]
    int kept = 0;
};

LowPass lowPass(const SpectralCap& spectral, const std::vector<Eigen::Vector3d>& ring, int modes) {
    const int n = spectral.valence();
    LowPass out;
    out.kept = keptModes(n, modes);
    const std::size_t points = 64 * static_cast<std::size_t>(2 * out.kept + 1);
    out.modes.resize(3 * points);
    out.filtered.resize(3 * ring.size());
    SpectralCap::Workspace workspace;
    std::vector<double> m(points), f(ring.size());
    for (int c = 0; c < 3; ++c) {
        spectral.evaluateLowPass(ring.front().data() + c, 3, modes, m.data(), f.data(), workspace);
        for (std::size_t i = 0; i < points; ++i) out.modes[3 * i + c] = m[i];
        for (std::size_t i = 0; i < ring.size(); ++i) out.filtered[3 * i + c] = f[i];
    }
    return out;
}

// Patch k's points instantiated from the mode patches (modePhases).
std::vector<Eigen::Vector3d> instantiate(const LowPass& low, int n, int k) {
    std::vector<double> phases(2 * low.kept + 1);
    modePhases(n, k, low.kept, phases.data());
    std::vector<Eigen::Vector3d> patch(64, Eigen::Vector3d::Zero());
    for (std::size_t b = 0; b < phases.size(); ++b)
        for (int r = 0; r < 64; ++r)
            for (int c = 0; c < 3; ++c) patch[r][c] += phases[b] * low.modes[3 * (64 * b + r) + c];
    return patch;
}

std::vector<Eigen::Vector3d> farRing(int n, unsigned seed) {
    std::vector<Eigen::Vector3d> points = randomThreeRing(n, seed, 0.3).twoRing();
    for (Eigen::Vector3d& p : points) p += Eigen::Vector3d(100.0, -50.0, 25.0);
    return points;
}

double extentOf(const std::vector<Eigen::Vector3d>& ring) {
    double extent = 0.0;
    for (const Eigen::Vector3d& p : ring) extent = std::max(extent, (p - ring[0]).norm());
    return extent;
}

TEST(SpectralCapLowPass, KeepingEveryModeIsTheUnfilteredCap) {
    for (int n : {3, 4, 5, 6, 7, 8, 64}) {
        SCOPED_TRACE("valence " + std::to_string(n));
        const std::vector<Eigen::Vector3d> ring = farRing(n, 11);
        const double extent = extentOf(ring);
        const std::vector<std::vector<Eigen::Vector3d>> dense = applyCapStencil(*capStencil(n), ring);
        const SpectralCap& spectral = *spectralCap(n);
        const LowPass all = lowPass(spectral, ring, n / 2);
        double patchGap = 0.0, ringGap = 0.0;
        for (int k = 0; k < n; ++k) {
            const std::vector<Eigen::Vector3d> patch = instantiate(all, n, k);
            for (int r = 0; r < 64; ++r) patchGap = std::max(patchGap, (patch[r] - dense[k][r]).norm());
        }
        for (std::size_t i = 0; i < ring.size(); ++i)
            ringGap = std::max(ringGap, (Eigen::Vector3d(&all.filtered[3 * i]) - ring[i]).norm());
        EXPECT_LE(patchGap, 1e-12 * extent);
        EXPECT_LE(ringGap, 1e-12 * extent);
        // Negative control: one mode fewer moves the ring and the cap.
        const LowPass fewer = lowPass(spectral, ring, n / 2 - 1);
        double moved = 0.0;
        for (std::size_t i = 0; i < ring.size(); ++i)
            moved = std::max(moved, (Eigen::Vector3d(&fewer.filtered[3 * i]) - ring[i]).norm());
        EXPECT_GT(moved, 1e-3 * extent);
    }
}

TEST(SpectralCapLowPass, ModePatchesAreTheCapOfTheFilteredRing) {
    for (int n : {6, 9, 64, 360}) {
        SCOPED_TRACE("valence " + std::to_string(n));
        const std::vector<Eigen::Vector3d> ring = farRing(n, 13);
        const double extent = extentOf(ring);
        const SpectralCap& spectral = *spectralCap(n);
        const LowPass low = lowPass(spectral, ring, 2);
        EXPECT_EQ(low.modes.size(), 3u * 64 * 5);  // 64 (2L + 1) points, whatever n
        std::vector<Eigen::Vector3d> filtered(ring.size());
        for (std::size_t i = 0; i < ring.size(); ++i) filtered[i] = Eigen::Vector3d(&low.filtered[3 * i]);
        const std::vector<std::vector<Eigen::Vector3d>> ofFiltered = applyCapStencil(*capStencil(n), filtered);
        const std::vector<std::vector<Eigen::Vector3d>> ofRing = applyCapStencil(*capStencil(n), ring);
        double gap = 0.0, control = 0.0;
        for (int k = 0; k < n; ++k) {
            const std::vector<Eigen::Vector3d> patch = instantiate(low, n, k);
            for (int r = 0; r < 64; ++r) {
                gap = std::max(gap, (patch[r] - ofFiltered[k][r]).norm());
                control = std::max(control, (patch[r] - ofRing[k][r]).norm());
            }
        }
        EXPECT_LE(gap, 1e-12 * extent);
        // Negative control: the unfiltered ring's cap is another surface.
        EXPECT_GT(control, 1e-3 * extent);
        // The rows give the same points.
        const Eigen::MatrixXd rows = spectral.lowPassModeRows(2);
        double rowGap = 0.0;
        for (int i = 0; i < rows.rows(); ++i) {
            Eigen::Vector3d sum = Eigen::Vector3d::Zero();
            for (int column = 0; column < rows.cols(); ++column) sum += rows(i, column) * (ring[column] - ring[0]);
            if (i < 64) sum += ring[0];
            rowGap = std::max(rowGap, (sum - Eigen::Vector3d(&low.modes[3 * i])).norm());
        }
        EXPECT_LE(rowGap, 1e-12 * extent);
        // And the kernel gives the filtered ring.
        const std::vector<double> kernel = lowPassKernel(n, 2);
        double kernelGap = 0.0;
        for (int k = 0; k < n; ++k)
            for (int m = 0; m < 6; ++m) {
                Eigen::Vector3d sum = Eigen::Vector3d::Zero();
                for (int j = 0; j < n; ++j) sum += kernel[(k - j + n) % n] * ring[1 + 6 * j + m];
                kernelGap = std::max(kernelGap, (sum - filtered[1 + 6 * k + m]).norm());
            }
        EXPECT_LE(kernelGap, 1e-11 * extent);
    }
}

TEST(SpectralCap, RejectsTheProxyVariant) {
    EXPECT_THROW(spectralCap(5, Variant::Proxy), std::invalid_argument);
    EXPECT_THROW(spectralCap(2), std::invalid_argument);
}

}  // namespace
