// osdg2 stencil: prints one valence's cap stencil table (issue 2's JSON form).
#include "command.h"

#include "osdg2/stencil/cap_stencil.h"
#include "osdg2/stencil/continuity.h"

#include <cstdio>
#include <iomanip>
#include <ostream>

namespace osdg2::cli {

namespace {

using stencil::CapStencil;

std::string number(double value) {
    char buffer[32];
    std::snprintf(buffer, sizeof buffer, "%.17g", value);
    return buffer;
}

// Measured G2 gap of the table on jittered random 3-rings (continuity.h).
stencil::ContinuityReport measuredGap(const CapStencil& table) {
    stencil::ContinuityReport worst;
    for (unsigned seed = 1; seed <= 3; ++seed) {
        const stencil::ThreeRing ring = stencil::randomThreeRing(table.valence, seed);
        const auto report = stencil::measureCapContinuity(stencil::applyCapStencil(table, ring.twoRing()),
                                                          table.degree, ring);
        worst.internalNormalAngle = std::max(worst.internalNormalAngle, report.internalNormalAngle);
        worst.internalCurvatureGap = std::max(worst.internalCurvatureGap, report.internalCurvatureGap);
        worst.externalNormalAngle = std::max(worst.externalNormalAngle, report.externalNormalAngle);
        worst.externalCurvatureGap = std::max(worst.externalCurvatureGap, report.externalCurvatureGap);
        worst.vertexNormalAngle = std::max(worst.vertexNormalAngle, report.vertexNormalAngle);
        worst.vertexCurvatureGap = std::max(worst.vertexCurvatureGap, report.vertexCurvatureGap);
    }
    return worst;
}

struct Summary {
    double rowSumError = 0.0, minimumWeight = 0.0;
    int negativeWeights = 0;
};
Summary summarize(const CapStencil& table) {
    Summary summary;
    summary.minimumWeight = table.weights.minCoeff();
    // Summed in long double, so that the figure is the weights' and not the summation's.
    for (int r = 0; r < table.weights.rows(); ++r) {
        long double sum = 0.0L;
        for (int c = 0; c < table.weights.cols(); ++c) sum += table.weights(r, c);
        summary.rowSumError = std::max(summary.rowSumError, static_cast<double>(std::abs(sum - 1.0L)));
    }
    // Counted in sector 0's stencil; weights below 1e-14 in magnitude are rounding.
    for (int r = 0; r < table.weights.rows(); ++r)
        for (int c = 0; c < table.weights.cols(); ++c)
            if (table.weights(r, c) < -1e-14) ++summary.negativeWeights;
    return summary;
}

void writeJson(std::ostream& out, const CapStencil& table, bool diagnostics) {
    const int n = table.valence, size = table.degree + 1;
    out << "{\"valence\": " << n << ", \"variant\": \"" << stencil::variantName(table.variant)
        << "\", \"degree\": " << table.degree << ",\n \"columns\": [";
    for (int column = 0; column < table.columns(); ++column) {
        const auto label = stencil::ringLabel(n, column);
        out << (column ? "," : "") << "[" << label[0] << "," << label[1] << "," << label[2] << "]";
    }
    out << "],\n \"rows\": [";
    for (int k = 0; k < n; ++k)
        for (int row = 0; row < table.pointsPerPatch(); ++row)
            out << (k || row ? "," : "") << "[" << k << "," << row / size << "," << row % size << "]";
    out << "],\n \"weights\": [\n";
    for (int k = 0; k < n; ++k)
        for (int row = 0; row < table.pointsPerPatch(); ++row) {
            out << ((k || row) ? ",\n  [" : "  [");
            for (int column = 0; column < table.columns(); ++column)
                out << (column ? "," : "") << number(table.sectorWeight(k, row, column));
            out << "]";
        }
    out << "]";
    if (diagnostics) {
        const Summary summary = summarize(table);
        const auto gap = measuredGap(table);
        out << ",\n \"diagnostics\": {\"row_sum_error\": " << number(summary.rowSumError)
            << ", \"minimum_weight\": " << number(summary.minimumWeight)
            << ", \"negative_weights\": " << summary.negativeWeights
            << ", \"g2_curvature_gap\": " << number(gap.maxCurvatureGap())
            << ", \"g1_normal_angle\": " << number(gap.maxNormalAngle()) << ", \"modes\": [";
        for (std::size_t m = 0; m < table.modes.size(); ++m) {
            const auto& mode = table.modes[m];
            out << (m ? ",\n   " : "\n   ") << "{\"mode\": " << mode.mode << ", \"unknowns\": " << mode.unknowns
                << ", \"rows\": " << mode.rows << ", \"rank\": " << mode.rank
                << ", \"condition\": " << number(mode.conditionNumber)
                << ", \"residual\": " << number(mode.residual) << ", \"constraints\": \""
                << mode.constraintSet << "\"}";
        }
        out << "]}";
    }
    out << "}\n";
}

void writeText(std::ostream& out, const CapStencil& table, bool diagnostics) {
    const int n = table.valence, size = table.degree + 1;
    out << "valence " << n << ", variant " << stencil::variantName(table.variant) << ", bidegree "
        << table.degree << ", " << table.pointsPerPatch() << " control points per patch, " << table.columns()
        << " 2-ring points\n";
    if (diagnostics) {
        const Summary summary = summarize(table);
        const auto gap = measuredGap(table);
        out << std::setprecision(3) << "row sums: max |sum - 1| = " << summary.rowSumError << "\n"
            << "weights: minimum " << summary.minimumWeight << ", " << summary.negativeWeights
            << " negative (sector 0)\n"
            << "measured on 3 jittered random 3-rings (relative curvature-tensor gap, normal angle in rad):\n"
            << "  internal edges   " << gap.internalCurvatureGap << "  " << gap.internalNormalAngle << "\n"
            << "  external edges   " << gap.externalCurvatureGap << "  " << gap.externalNormalAngle << "\n"
            << "  centre point     " << gap.vertexCurvatureGap << "  " << gap.vertexNormalAngle << "\n";
        if (!table.modes.empty()) {
            out << "mode  unknowns  rows  rank  condition   residual   constraints\n";
            for (const auto& mode : table.modes)
                out << std::setw(4) << mode.mode << std::setw(10) << mode.unknowns << std::setw(6) << mode.rows
                    << std::setw(6) << mode.rank << std::setw(11) << mode.conditionNumber << std::setw(11)
                    << mode.residual << "   " << mode.constraintSet << "\n";
        }
        if (table.variant == stencil::Variant::FairLimit)
            out << "tangent scale (mode 1): " << table.tangentScale.real() << " + " << table.tangentScale.imag()
                << "i\n";
        return;
    }
    out << "sector 0 weights (sector k: rotate the 2-ring sector indices by k); columns:";
    for (int column = 0; column < table.columns(); ++column) {
        const auto label = stencil::ringLabel(n, column);
        out << " " << label[0] << ":" << label[1] << label[2];
    }
    out << "\n" << std::setprecision(17);
    for (int row = 0; row < table.pointsPerPatch(); ++row) {
        out << "c" << row / size << row % size;
        for (int column = 0; column < table.columns(); ++column) out << " " << table.weights(row, column);
        out << "\n";
    }
}

}  // namespace

int runStencil(const std::vector<std::string>& args) {
    int valence = 0;
    bool haveValence = false, diagnostics = false;
    stencil::Variant variant = stencil::kDefaultVariant;
    std::string format = "json", output = "-";
    for (std::size_t i = 0; i < args.size(); ++i) {
        const std::string& arg = args[i];
        if (arg == "--valence") {
            valence = parseInteger("--valence", optionValue(args, i));
            haveValence = true;
        } else if (arg == "--variant") {
            const std::string& name = optionValue(args, i);
            const auto parsed = stencil::parseVariant(name);
            if (!parsed)
                throw UsageError("--variant: unknown variant '" + name + "' (expected loop04, fair, fair-limit or proxy)");
            variant = *parsed;
        } else if (arg == "--format") {
            format = optionValue(args, i);
            if (format != "json" && format != "text")
                throw UsageError("--format: unknown format '" + format + "' (expected json or text)");
        } else if (arg == "--diagnostics") {
            diagnostics = true;
        } else if (arg == "--out") {
            output = optionValue(args, i);
        } else {
            throw UsageError("unknown argument '" + arg + "'");
        }
    }
    if (!haveValence) throw UsageError("--valence N is required");
    if (valence < stencil::kMinValence || valence > stencil::kMaxValence)
        throw UsageError("--valence " + std::to_string(valence) + " is outside the supported range " +
                         std::to_string(stencil::kMinValence) + ".." + std::to_string(stencil::kMaxValence));
    const auto table = stencil::capStencil(valence, variant);
    writeOutput(output, [&](std::ostream& out) {
        if (format == "json")
            writeJson(out, *table, diagnostics);
        else
            writeText(out, *table, diagnostics);
    });
    return 0;
}

}  // namespace osdg2::cli
