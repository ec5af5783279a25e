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

TEST(SpectralCap, RejectsTheProxyVariant) {
    EXPECT_THROW(spectralCap(5, Variant::Proxy), std::invalid_argument);
    EXPECT_THROW(spectralCap(2), std::invalid_argument);
}

}  // namespace
