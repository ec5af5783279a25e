// `osdg2 stencil`: the JSON round-trips into the same table; bad arguments
// print one line naming the problem and exit 2.
#include "json.h"
#include "run_tool.h"

#include "osdg2/stencil/boundary_cap_stencil.h"
#include "osdg2/stencil/cap_stencil.h"

#include <gtest/gtest.h>

#include <cstdio>
#include <fstream>
#include <sstream>
#include <sys/wait.h>

using namespace osdg2::stencil;
using osdg2::test::Json;

namespace {

using osdg2::test::ToolRun;
using osdg2::test::runTool;

std::string readFile(const std::string& path) {
    std::ifstream in(path);
    std::stringstream text;
    text << in.rdbuf();
    return text.str();
}

TEST(StencilCommand, JsonRoundTripsIntoTheSameTable) {
    for (const auto& [n, variant] : std::vector<std::pair<int, Variant>>{
             {3, Variant::Loop04}, {5, Variant::FairLimit}, {6, Variant::Fair}, {5, Variant::Proxy}}) {
        const std::string path = ::testing::TempDir() + "stencil_" + std::to_string(n) + ".json";
        const ToolRun run = runTool("stencil --valence " + std::to_string(n) + " --variant " + variantName(variant) +
                                " --format json --out " + path);
        ASSERT_EQ(run.exitCode, 0) << run.output;
        const Json json = osdg2::test::parseJson(readFile(path));
        const CapStencil& table = *capStencil(n, variant);
        EXPECT_EQ(json["valence"].number, n);
        EXPECT_EQ(json["variant"].string, variantName(variant));
        ASSERT_EQ(json["columns"].size(), static_cast<std::size_t>(6 * n + 1));
        for (int column = 0; column < table.columns(); ++column) {
            const auto label = ringLabel(n, column);
            for (int c = 0; c < 3; ++c) EXPECT_EQ(json["columns"][column][c].number, label[c]);
            EXPECT_EQ(ringColumn(n, label[0], label[1], label[2]), column);
        }
        const int size = table.degree + 1;
        ASSERT_EQ(json["rows"].size(), static_cast<std::size_t>(n * table.pointsPerPatch()));
        ASSERT_EQ(json["weights"].size(), json["rows"].size());
        double error = 0.0;
        for (std::size_t r = 0; r < json["rows"].size(); ++r) {
            const Json& row = json["rows"][r];
            const int k = static_cast<int>(row[0].number), point = static_cast<int>(row[1].number * size + row[2].number);
            ASSERT_EQ(json["weights"][r].size(), static_cast<std::size_t>(table.columns()));
            for (int column = 0; column < table.columns(); ++column)
                error = std::max(error, std::abs(json["weights"][r][column].number - table.sectorWeight(k, point, column)));
        }
        EXPECT_EQ(error, 0.0) << "JSON must carry the weights exactly (%.17g)";
    }
}

TEST(StencilCommand, DiagnosticsReportEveryMode) {
    const ToolRun run = runTool("stencil --valence 8 --variant loop04 --diagnostics");
    ASSERT_EQ(run.exitCode, 0) << run.output;
    const Json json = osdg2::test::parseJson(run.output);
    const Json& diagnostics = json["diagnostics"];
    EXPECT_EQ(diagnostics["modes"].size(), 5u);
    EXPECT_LE(diagnostics["g2_curvature_gap"].number, 1e-9);
    EXPECT_EQ(diagnostics["modes"][4]["rank"].number, 17);
}

TEST(StencilCommand, BoundaryJsonRoundTripsIntoTheSameTable) {
    for (const auto& [k, variant] :
         std::vector<std::pair<int, Variant>>{{3, Variant::Fair}, {5, Variant::FairLimit}, {4, Variant::Proxy}}) {
        const std::string path = ::testing::TempDir() + "boundary_" + std::to_string(k) + ".json";
        const ToolRun run = runTool("stencil --boundary-faces " + std::to_string(k) + " --variant " +
                                    variantName(variant) + " --out " + path);
        ASSERT_EQ(run.exitCode, 0) << run.output;
        const Json json = osdg2::test::parseJson(readFile(path));
        const BoundaryCapStencil& table = *boundaryCapStencil(k, variant);
        EXPECT_EQ(json["boundary_faces"].number, k);
        EXPECT_EQ(json["variant"].string, variantName(variant));
        EXPECT_EQ(json["degree"].number, table.degree);
        ASSERT_EQ(json["columns"].size(), static_cast<std::size_t>(6 * k + 3));
        for (int column = 0; column < table.columns(); ++column) {
            const auto label = boundaryRingLabel(k, column);
            for (int c = 0; c < 3; ++c) EXPECT_EQ(json["columns"][column][c].number, label[c]);
            EXPECT_EQ(boundaryRingColumn(k, label[0], label[1], label[2]), column);
        }
        const auto minus = boundaryCurveColumns(k, BoundarySide::Minus), plus = boundaryCurveColumns(k, BoundarySide::Plus);
        for (int m = 0; m < 4; ++m) {
            EXPECT_EQ(json["boundary_curves"]["minus"]["polygon"][m].number, minus[m]);
            EXPECT_EQ(json["boundary_curves"]["plus"]["polygon"][m].number, plus[m]);
        }
        EXPECT_EQ(json["boundary_curves"]["plus"]["patch"].number, k - 1);
        const int size = table.degree + 1;
        ASSERT_EQ(json["rows"].size(), static_cast<std::size_t>(table.weights.rows()));
        ASSERT_EQ(json["weights"].size(), json["rows"].size());
        double error = 0.0;
        for (std::size_t r = 0; r < json["rows"].size(); ++r) {
            const Json& row = json["rows"][r];
            const int j = static_cast<int>(row[0].number), i = static_cast<int>(row[1].number),
                      l = static_cast<int>(row[2].number);
            ASSERT_LT(i, size);
            ASSERT_EQ(json["weights"][r].size(), static_cast<std::size_t>(table.columns()));
            for (int column = 0; column < table.columns(); ++column)
                error = std::max(error, std::abs(json["weights"][r][column].number - table.weights(table.row(j, i, l), column)));
        }
        EXPECT_EQ(error, 0.0) << "JSON must carry the weights exactly (%.17g)";
    }
}

TEST(StencilCommand, BoundaryDiagnosticsReportTheSystemAndTheMeasuredGaps) {
    const ToolRun run = runTool("stencil --boundary-faces 6 --diagnostics");
    ASSERT_EQ(run.exitCode, 0) << run.output;
    const Json json = osdg2::test::parseJson(run.output);
    EXPECT_EQ(json["variant"].string, variantName(kDefaultBoundaryVariant));
    const Json& diagnostics = json["diagnostics"];
    EXPECT_LE(diagnostics["g2_curvature_gap"].number, 1e-9);
    EXPECT_LE(diagnostics["boundary_curve_error"].number, 1e-12);
    EXPECT_LE(diagnostics["residual"].number, 1e-12);
    EXPECT_LE(diagnostics["row_sum_error"].number, 2.5e-16);
    EXPECT_EQ(diagnostics["free_dofs"].number, diagnostics["unknowns"].number - diagnostics["rank"].number);
    EXPECT_GE(diagnostics["construction_seconds"].number, 0.0);
    // Negative control: the bicubic nets alone are not G2 inside.
    const ToolRun proxy = runTool("stencil --boundary-faces 6 --variant proxy --diagnostics");
    ASSERT_EQ(proxy.exitCode, 0) << proxy.output;
    EXPECT_GT(osdg2::test::parseJson(proxy.output)["diagnostics"]["g2_curvature_gap"].number, 1e-3);
}

TEST(StencilCommand, BoundaryTextFormatPrintsEveryPatch) {
    const ToolRun run = runTool("stencil --boundary-faces 3 --format text");
    ASSERT_EQ(run.exitCode, 0) << run.output;
    EXPECT_NE(run.output.find("boundary fan of 3 faces, variant fair-limit"), std::string::npos) << run.output;
    EXPECT_NE(run.output.find("\np2 c77 "), std::string::npos);
    const ToolRun diagnostics = runTool("stencil --boundary-faces 3 --format text --diagnostics");
    ASSERT_EQ(diagnostics.exitCode, 0) << diagnostics.output;
    EXPECT_NE(diagnostics.output.find("free dofs"), std::string::npos) << diagnostics.output;
}

TEST(StencilCommand, TextFormatPrintsTheTable) {
    const ToolRun run = runTool("stencil --valence 3 --format text");
    ASSERT_EQ(run.exitCode, 0) << run.output;
    EXPECT_NE(run.output.find("valence 3, variant fair-limit"), std::string::npos) << run.output;
    EXPECT_NE(run.output.find("\nc77 "), std::string::npos);
}

TEST(StencilCommand, BadArgumentsExitTwoWithOneLine) {
    const std::vector<std::pair<std::string, std::string>> cases = {
        {"stencil --valence 2", "--valence 2"},
        {"stencil --valence 361", "--valence 361"},
        {"stencil --valence abc", "'abc'"},
        {"stencil --valence 5x", "'5x'"},
        {"stencil --valence", "--valence: missing value"},
        {"stencil", "--valence N is required"},
        {"stencil --valence 5 --frobnicate", "'--frobnicate'"},
        {"stencil --valence 5 --variant gregory", "'gregory'"},
        {"stencil --valence 5 --format xml", "'xml'"},
        {"stencil --boundary-faces 1", "--boundary-faces 1"},
        {"stencil --boundary-faces 65", "--boundary-faces 65"},
        {"stencil --boundary-faces x", "'x'"},
        {"stencil --boundary-faces", "--boundary-faces: missing value"},
        {"stencil --boundary-faces 4 --valence 4", "exclude each other"},
        {"stencil --boundary-faces 4 --variant loop04", "loop04 has no boundary form"},
        {"nosuchcommand", "'nosuchcommand'"},
    };
    for (const auto& [arguments, expected] : cases) {
        const ToolRun run = runTool(arguments);
        EXPECT_EQ(run.exitCode, 2) << arguments;
        EXPECT_NE(run.output.find(expected), std::string::npos) << arguments << " -> " << run.output;
        EXPECT_EQ(std::count(run.output.begin(), run.output.end(), '\n'), 1) << arguments << " -> " << run.output;
    }
}

// A failed write leaves no file: a read-only folder, a full disk and an
// occupied name (the rename fails) each give one line naming the output,
// exit 1 and nothing in the folder; the control writes the file.
TEST(StencilCommand, FailedWriteLeavesNoFile) {
    const std::string command = std::string(OSDG2_BINARY) + " stencil --valence 5 --out {out}";
    for (const osdg2::test::FailingFolder kind : {osdg2::test::FailingFolder::ReadOnly,
                                                  osdg2::test::FailingFolder::Full,
                                                  osdg2::test::FailingFolder::Occupied})
        osdg2::test::expectCleanFailure(osdg2::test::runWithFailingFolder(kind, command, "table.json"), kind,
                                        "stencil --out, folder kind " + std::to_string(static_cast<int>(kind)));
    const std::string path = ::testing::TempDir() + "stencil_written.json";
    std::remove(path.c_str());
    ASSERT_EQ(runTool("stencil --valence 5 --out " + path).exitCode, 0);
    EXPECT_GT(readFile(path).size(), 8192u);  // larger than the full disk's 8 KiB
    const ToolRun missing = runTool("stencil --valence 5 --out /nonexistent-dir/table.json");
    EXPECT_EQ(missing.exitCode, 1);
    EXPECT_NE(missing.output.find("/nonexistent-dir/table.json"), std::string::npos) << missing.output;
}

}  // namespace
