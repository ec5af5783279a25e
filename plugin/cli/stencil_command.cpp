// osdg2 stencil: prints one valence's cap stencil table (issue 2's JSON form),
// or one boundary fan's (issue 12: --boundary-faces K).
#include "command.h"

#include "osdg2/stencil/boundary_cap_stencil.h"
#include "osdg2/stencil/boundary_continuity.h"
#include "osdg2/stencil/cap_stencil.h"
#include "osdg2/stencil/continuity.h"

#include <chrono>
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
// Of the stored weights (an interior table's sector 0, a boundary table's
// every patch).
Summary summarize(const Eigen::MatrixXd& weights) {
    Summary summary;
    summary.minimumWeight = weights.minCoeff();
    // Summed in long double, so that the figure is the weights' and not the summation's.
    for (int r = 0; r < weights.rows(); ++r) {
        long double sum = 0.0L;
        for (int c = 0; c < weights.cols(); ++c) sum += weights(r, c);
        summary.rowSumError = std::max(summary.rowSumError, static_cast<double>(std::abs(sum - 1.0L)));
    }
    // Weights below 1e-14 in magnitude are rounding.
    for (int r = 0; r < weights.rows(); ++r)
        for (int c = 0; c < weights.cols(); ++c)
            if (weights(r, c) < -1e-14) ++summary.negativeWeights;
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
        const Summary summary = summarize(table.weights);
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
        const Summary summary = summarize(table.weights);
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

// === Boundary fans (--boundary-faces K)

using stencil::BoundaryCapStencil;

// Measured on 3 jittered random boundary fans (boundary_continuity.h).
stencil::BoundaryContinuityReport measuredBoundaryGap(const BoundaryCapStencil& table) {
    stencil::BoundaryContinuityReport worst;
    for (unsigned seed = 1; seed <= 3; ++seed) {
        const stencil::BoundaryThreeRing ring = stencil::randomBoundaryThreeRing(table.faces, seed);
        const auto report = stencil::measureBoundaryCapContinuity(
            stencil::applyBoundaryCapStencil(table, ring.twoRing()), table.degree, ring);
        worst.internalNormalAngle = std::max(worst.internalNormalAngle, report.internalNormalAngle);
        worst.internalCurvatureGap = std::max(worst.internalCurvatureGap, report.internalCurvatureGap);
        worst.externalNormalAngle = std::max(worst.externalNormalAngle, report.externalNormalAngle);
        worst.externalCurvatureGap = std::max(worst.externalCurvatureGap, report.externalCurvatureGap);
        worst.vertexNormalAngle = std::max(worst.vertexNormalAngle, report.vertexNormalAngle);
        worst.vertexCurvatureGap = std::max(worst.vertexCurvatureGap, report.vertexCurvatureGap);
        worst.commonPointOffset = std::max(worst.commonPointOffset, report.commonPointOffset);
        worst.boundaryCurveError = std::max(worst.boundaryCurveError, report.boundaryCurveError);
    }
    return worst;
}

struct BoundaryTable {
    std::shared_ptr<const BoundaryCapStencil> table;
    double seconds = -1.0;  // construction time, measured with --diagnostics
};

void writeBoundaryJson(std::ostream& out, const BoundaryTable& built, bool diagnostics) {
    const BoundaryCapStencil& table = *built.table;
    const int k = table.faces, size = table.degree + 1;
    out << "{\"boundary_faces\": " << k << ", \"variant\": \"" << stencil::variantName(table.variant)
        << "\", \"degree\": " << table.degree << ",\n \"columns\": [";
    for (int column = 0; column < table.columns(); ++column) {
        const auto label = stencil::boundaryRingLabel(k, column);
        out << (column ? "," : "") << "[" << label[0] << "," << label[1] << "," << label[2] << "]";
    }
    out << "],\n \"boundary_curves\": {";
    for (const auto side : {stencil::BoundarySide::Minus, stencil::BoundarySide::Plus}) {
        const bool minus = side == stencil::BoundarySide::Minus;
        const auto polygon = stencil::boundaryCurveColumns(k, side);
        out << (minus ? "\"minus\": {\"patch\": 0, \"edge\": \"u=0\"" : ", \"plus\": {\"patch\": ")
            << (minus ? "" : std::to_string(k - 1) + ", \"edge\": \"v=0\"") << ", \"polygon\": [" << polygon[0]
            << "," << polygon[1] << "," << polygon[2] << "," << polygon[3] << "]}";
    }
    out << "},\n \"rows\": [";
    for (int j = 0; j < k; ++j)
        for (int point = 0; point < table.pointsPerPatch(); ++point)
            out << (j || point ? "," : "") << "[" << j << "," << point / size << "," << point % size << "]";
    out << "],\n \"weights\": [\n";
    for (int row = 0; row < table.weights.rows(); ++row) {
        out << (row ? ",\n  [" : "  [");
        for (int column = 0; column < table.columns(); ++column)
            out << (column ? "," : "") << number(table.weights(row, column));
        out << "]";
    }
    out << "]";
    if (diagnostics) {
        const Summary summary = summarize(table.weights);
        const auto gap = measuredBoundaryGap(table);
        out << ",\n \"diagnostics\": {\"row_sum_error\": " << number(summary.rowSumError)
            << ", \"minimum_weight\": " << number(summary.minimumWeight)
            << ", \"negative_weights\": " << summary.negativeWeights
            << ", \"g2_curvature_gap\": " << number(gap.maxCurvatureGap())
            << ", \"internal_curvature_gap\": " << number(gap.internalCurvatureGap)
            << ", \"outer_curvature_gap\": " << number(gap.externalCurvatureGap)
            << ", \"vertex_curvature_gap\": " << number(gap.vertexCurvatureGap)
            << ", \"g1_normal_angle\": " << number(gap.maxNormalAngle())
            << ", \"boundary_curve_error\": " << number(gap.boundaryCurveError)
            << ", \"common_point_offset\": " << number(gap.commonPointOffset) << ",\n  \"unknowns\": "
            << table.unknowns << ", \"rows\": " << table.rows << ", \"dropped_rows\": " << table.droppedRows
            << ", \"rank\": " << table.rank << ", \"free_dofs\": " << table.freeDofs
            << ", \"residual\": " << number(table.residual) << ", \"condition\": " << number(table.conditionNumber)
            << ", \"tangent_scale\": " << number(table.tangentScale)
            << ", \"construction_seconds\": " << number(built.seconds) << ", \"constraints\": \""
            << table.constraintSet << "\"}";
    }
    out << "}\n";
}

void writeBoundaryText(std::ostream& out, const BoundaryTable& built, bool diagnostics) {
    const BoundaryCapStencil& table = *built.table;
    const int k = table.faces, size = table.degree + 1;
    out << "boundary fan of " << k << " faces, variant " << stencil::variantName(table.variant) << ", bidegree "
        << table.degree << ", " << table.pointsPerPatch() << " control points per patch, " << table.columns()
        << " 2-ring points\n";
    if (diagnostics) {
        const Summary summary = summarize(table.weights);
        const auto gap = measuredBoundaryGap(table);
        out << std::setprecision(3) << "row sums: max |sum - 1| = " << summary.rowSumError << "\n"
            << "weights: minimum " << summary.minimumWeight << ", " << summary.negativeWeights << " negative\n"
            << "measured on 3 jittered random fans (relative curvature-tensor gap, normal angle in rad):\n"
            << "  internal edges   " << gap.internalCurvatureGap << "  " << gap.internalNormalAngle << "\n"
            << "  outer edges      " << gap.externalCurvatureGap << "  " << gap.externalNormalAngle << "\n"
            << "  boundary vertex  " << gap.vertexCurvatureGap << "  " << gap.vertexNormalAngle << "\n"
            << "boundary edges vs the uniform cubic B-spline: " << gap.boundaryCurveError
            << " of the 2-ring's size; common point vs the limit point: " << gap.commonPointOffset << "\n"
            << "system: " << table.unknowns << " unknowns, " << table.rows << " rows (" << table.droppedRows
            << " dropped), rank " << table.rank << ", " << table.freeDofs << " free dofs, residual "
            << table.residual << ", condition " << table.conditionNumber << "\n"
            << "constraints: " << table.constraintSet << "\n";
        if (table.variant == stencil::Variant::FairLimit)
            out << "tangent scale: " << table.tangentScale << "\n";
        out << "construction: " << built.seconds << " s\n";
        return;
    }
    out << "patch j, control point c_il (i the u index); columns:";
    for (int column = 0; column < table.columns(); ++column) {
        const auto label = stencil::boundaryRingLabel(k, column);
        out << " " << label[0] << ":" << label[1] << label[2];
    }
    out << "\n" << std::setprecision(17);
    for (int row = 0; row < table.weights.rows(); ++row) {
        const int j = row / table.pointsPerPatch(), point = row % table.pointsPerPatch();
        out << "p" << j << " c" << point / size << point % size;
        for (int column = 0; column < table.columns(); ++column) out << " " << table.weights(row, column);
        out << "\n";
    }
}

BoundaryTable buildBoundaryTable(int faces, stencil::Variant variant, bool timed) {
    BoundaryTable built;
    if (!timed) {
        built.table = stencil::boundaryCapStencil(faces, variant);
        return built;
    }
    const auto start = std::chrono::steady_clock::now();
    built.table = std::make_shared<const BoundaryCapStencil>(stencil::computeBoundaryCapStencil(faces, variant));
    built.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    return built;
}

}  // namespace

int runStencil(const std::vector<std::string>& args) {
    int valence = 0, faces = 0;
    bool haveValence = false, haveFaces = false, haveVariant = false, diagnostics = false;
    stencil::Variant variant = stencil::kDefaultVariant;
    std::string format = "json", output = "-";
    for (std::size_t i = 0; i < args.size(); ++i) {
        const std::string& arg = args[i];
        if (arg == "--valence") {
            valence = parseInteger("--valence", optionValue(args, i));
            haveValence = true;
        } else if (arg == "--boundary-faces") {
            faces = parseInteger("--boundary-faces", optionValue(args, i));
            haveFaces = true;
        } else if (arg == "--variant") {
            const std::string& name = optionValue(args, i);
            const auto parsed = stencil::parseVariant(name);
            if (!parsed)
                throw UsageError("--variant: unknown variant '" + name + "' (expected loop04, fair, fair-limit or proxy)");
            variant = *parsed;
            haveVariant = true;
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
    if (haveValence && haveFaces) throw UsageError("--valence N and --boundary-faces K exclude each other");
    if (haveFaces) {
        if (faces < stencil::kMinBoundaryFaces || faces > stencil::kMaxBoundaryFaces)
            throw UsageError("--boundary-faces " + std::to_string(faces) + " is outside the supported range " +
                             std::to_string(stencil::kMinBoundaryFaces) + ".." +
                             std::to_string(stencil::kMaxBoundaryFaces));
        if (!haveVariant) variant = stencil::kDefaultBoundaryVariant;
        if (variant == stencil::Variant::Loop04)
            throw UsageError("--variant loop04 has no boundary form (expected fair, fair-limit or proxy)");
        const BoundaryTable table = buildBoundaryTable(faces, variant, diagnostics);
        writeOutput(output, [&](std::ostream& out) {
            if (format == "json")
                writeBoundaryJson(out, table, diagnostics);
            else
                writeBoundaryText(out, table, diagnostics);
        });
        return 0;
    }
    if (!haveValence) throw UsageError("--valence N is required (or --boundary-faces K)");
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
