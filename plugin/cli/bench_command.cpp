// osdg2 bench: benchmark programs (not tests). `bench stencil` times the
// construction of the per-valence cap stencil tables.
#include "command.h"

#include "osdg2/stencil/cap_stencil.h"

#include <chrono>
#include <cstdio>

namespace osdg2::cli {

namespace {

double secondsToBuild(int valence, stencil::Variant variant) {
    const auto start = std::chrono::steady_clock::now();
    const stencil::CapStencil table = stencil::computeCapStencil(valence, variant);
    const auto stop = std::chrono::steady_clock::now();
    if (table.weights.rows() == 0) std::printf("(empty table)\n");  // keeps the build observable
    return std::chrono::duration<double>(stop - start).count();
}

int benchStencil(const std::vector<std::string>& args) {
    int maxValence = 64;
    for (std::size_t i = 0; i < args.size(); ++i) {
        if (args[i] == "--max-valence") {
            maxValence = parseInteger("--max-valence", optionValue(args, i));
            if (maxValence < stencil::kMinValence || maxValence > stencil::kMaxValence)
                throw UsageError("--max-valence must lie in 3..360");
        } else {
            throw UsageError("unknown argument '" + args[i] + "'");
        }
    }
    const stencil::Variant variants[] = {stencil::Variant::Loop04, stencil::Variant::Fair,
                                         stencil::Variant::FairLimit, stencil::Variant::Proxy};
    std::printf("cap stencil table construction, uncached, one thread (milliseconds)\n");
    std::printf("%8s", "valence");
    for (auto variant : variants) std::printf("%12s", stencil::variantName(variant));
    std::printf("\n");
    double totals[4] = {0, 0, 0, 0};
    auto row = [&](int n, bool print) {
        if (print) std::printf("%8d", n);
        for (int v = 0; v < 4; ++v) {
            const double seconds = secondsToBuild(n, variants[v]);
            totals[v] += seconds;
            if (print) std::printf("%12.3f", 1e3 * seconds);
        }
        if (print) std::printf("\n");
    };
    for (int n = stencil::kMinValence; n <= maxValence; ++n)
        row(n, n <= 8 || n % 8 == 0 || n == maxValence);
    std::printf("%8s", "3..max");
    for (int v = 0; v < 4; ++v) std::printf("%12.3f", 1e3 * totals[v]);
    std::printf("   (all valences 3..%d, total)\n", maxValence);
    for (double& total : totals) total = 0;
    row(stencil::kMaxValence, true);
    return 0;
}

}  // namespace

int runBench(const std::vector<std::string>& args) {
    if (args.empty()) throw UsageError("which benchmark? (stencil)");
    const std::vector<std::string> rest(args.begin() + 1, args.end());
    if (args[0] == "stencil") return benchStencil(rest);
    throw UsageError("unknown benchmark '" + args[0] + "' (expected stencil)");
}

}  // namespace osdg2::cli
