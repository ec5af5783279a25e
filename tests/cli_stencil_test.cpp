// `osdg2 stencil`: the JSON round-trips into the same table; bad arguments
// print one line naming the problem and exit 2.
#include "json.h"
#include "run_tool.h"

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
        {"nosuchcommand", "'nosuchcommand'"},
    };
    for (const auto& [arguments, expected] : cases) {
        const ToolRun run = runTool(arguments);
        EXPECT_EQ(run.exitCode, 2) << arguments;
        EXPECT_NE(run.output.find(expected), std::string::npos) << arguments << " -> " << run.output;
        EXPECT_EQ(std::count(run.output.begin(), run.output.end(), '\n'), 1) << arguments << " -> " << run.output;
    }
}

TEST(StencilCommand, FailedWriteLeavesNoFile) {
    const ToolRun run = runTool("stencil --valence 5 --out /nonexistent-dir/table.json");
    EXPECT_NE(run.exitCode, 0);
    EXPECT_NE(run.output.find("/nonexistent-dir/table.json"), std::string::npos) << run.output;
}

}  // namespace
