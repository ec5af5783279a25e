// Resource limits (README, "Limits and guarantees"): every input that could
// run for hours or exhaust memory is refused before the work starts with one
// line that carries the limit; beside each, an input just inside the limit
// that goes through (the control). Large inputs are synthetic: a footprint
// of 20M faces, a sparse 1 TiB file, a budget set with OSDG2_MEMORY_LIMIT.
#include "built.h"
#include "run_tool.h"

#include "osdg2/far/resource_limits.h"

#include <gtest/gtest.h>

#include <chrono>
#include <cmath>
#include <cstdlib>
#include <fstream>
#include <regex>
#include <sstream>

namespace {

using namespace osdg2;
using test::expectOneLineError;
using test::meshPath;
using test::runTool;
using test::ToolRun;

// The tool under a memory budget.
ToolRun runWithBudget(const std::string& budget, const std::string& arguments) {
    return test::runCommand("OSDG2_MEMORY_LIMIT=" + budget + " " + std::string(OSDG2_BINARY) + " " + arguments);
}

// OSDG2_MEMORY_LIMIT for in-process calls, restored afterwards.
class Budget {
public:
    explicit Budget(const char* value) {
        const char* previous = std::getenv("OSDG2_MEMORY_LIMIT");
        if (previous) previous_ = previous;
        had_ = previous != nullptr;
        setenv("OSDG2_MEMORY_LIMIT", value, 1);
    }
    ~Budget() {
        if (had_)
            setenv("OSDG2_MEMORY_LIMIT", previous_.c_str(), 1);
        else
            unsetenv("OSDG2_MEMORY_LIMIT");
    }

private:
    std::string previous_;
    bool had_ = false;
};

// `faces` triangles around vertex 1 (a disk: the centre has valence `faces`).
std::string triangleFan(int faces) {
    std::ostringstream obj;
    obj << "v 0 0 0\n";
    for (int i = 0; i < faces; ++i)
        obj << "v " << std::cos(2 * M_PI * i / faces) << " " << std::sin(2 * M_PI * i / faces) << " 0\n";
    for (int i = 0; i < faces; ++i) obj << "f 1 " << 2 + i << " " << 2 + (i + 1) % faces << "\n";
    return obj.str();
}

// `faces` quads around vertex 1, the rim alternating between radius 1 and 1.2.
std::string quadFan(int faces) {
    std::ostringstream obj;
    obj << "v 0 0 0\n";
    for (int i = 0; i < 2 * faces; ++i) {
        const double r = i % 2 ? 1.2 : 1.0, angle = M_PI * i / faces;
        obj << "v " << r * std::cos(angle) << " " << r * std::sin(angle) << " 0\n";
    }
    for (int i = 0; i < faces; ++i)
        obj << "f 1 " << 2 + 2 * i << " " << 2 + 2 * i + 1 << " " << 2 + (2 * i + 2) % (2 * faces) << "\n";
    return obj.str();
}

std::string readText(const std::string& path) {
    std::ifstream in(path, std::ios::binary);
    std::stringstream text;
    text << in.rdbuf();
    return text.str();
}

// The cube with one crease of the given sharpness on edge 0-1 (both ends
// valence 3, extraordinary).
std::string creasedCube(const std::string& sharpness) {
    return readText(meshPath("catmark_cube")) + "t crease 2/1/0 0 1 " + sharpness + "\n";
}

// === Isolation level: Far stops at 10

TEST(Limits, IsolationLevelStopsAtFarsTen) {
    const std::string cube = meshPath("catmark_cube");
    expectOneLineError(runTool("info " + cube + " --level 20"), 2, "--level 20 is outside 1..10");
    expectOneLineError(runTool("tessellate " + cube + " --isolation 11 --level 2 --out x.obj"), 2, "outside 1..10");
    far::PatchTableOptions deep;
    deep.isolationLevel = 11;
    EXPECT_THROW(test::build(test::shape("catmark_cube"), deep), std::invalid_argument);
    const ToolRun ten = runTool("info " + cube + " --level 10");  // the control: the limit itself
    EXPECT_EQ(ten.exitCode, 0) << ten.output;
    EXPECT_NE(ten.output.find("isolation level: 10"), std::string::npos) << ten.output;

    // The automatic depth follows a semi-sharp crease until it decays, up to
    // Far's 10: sharpness 9.5 takes the cube there (and the caps cover its
    // vertices at that depth). 1e30 (>= 10) is infinitely sharp: no decay,
    // the crease ends are darts on Gregory end caps with the reason, the depth
    // stays at the smooth vertices' 2.
    const auto started = std::chrono::steady_clock::now();
    std::istringstream semiSharpText(creasedCube("9.5"));
    const test::Built semiSharp = test::build(far::parseObj(semiSharpText, "9.5.obj"));
    EXPECT_EQ(semiSharp.table->GetIsolationLevel(), 10);
    EXPECT_EQ(test::countPatches(*semiSharp.table, far::PatchKind::Gregory), 0);
    std::istringstream infiniteText(creasedCube("1e30"));
    const test::Built infinite = test::build(far::parseObj(infiniteText, "1e30.obj"));
    EXPECT_EQ(infinite.table->GetIsolationLevel(), 2);
    int creaseVertices = 0;
    for (const far::VertexCoverage& c : infinite.table->GetCoverage())
        creaseVertices += c.reason == "dart (one infinitely sharp edge ends at the vertex)";
    EXPECT_EQ(creaseVertices, 2);
    std::istringstream tenText(creasedCube("10"));
    const test::Built sharp = test::build(far::parseObj(tenText, "10.obj"));
    EXPECT_EQ(infinite.table->GetControlPointStencilTable().weights, sharp.table->GetControlPointStencilTable().weights);
    const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - started).count();
    std::printf("cube with sharpness 9.5, 1e30, 10: isolation levels %d, %d, %d (%.2f s)\n",
                semiSharp.table->GetIsolationLevel(), infinite.table->GetIsolationLevel(),
                sharp.table->GetIsolationLevel(), seconds);
    // Sharpness beyond a float is refused by the reader.
    expectOneLineError(runTool("info " + test::writeTempFile("huge_sharpness.obj", creasedCube("1e39"))), 1,
                       "value '1e39' is not a finite float");
}

// === Memory: the table, estimated from the base level

TEST(Limits, TableLargerThanTheMemoryIsRefusedBeforeRefining) {
    // A 20M-face cage, as counts: about 31 GiB, refused under a 16 GiB budget;
    // 1M faces (2 GiB) pass.
    far::TableFootprint huge;
    huge.ptexFaces = 20'000'000;
    huge.isolationLevel = huge.secondaryLevel = 2;
    far::TableFootprint million = huge;
    million.ptexFaces = 1'000'000;
    EXPECT_GT(far::estimatedTableBytes(huge), 16ull << 30);
    {
        const Budget budget("16G");
        EXPECT_EQ(far::availableMemory(), 16ull << 30);
        try {
            far::requireTableResources(huge);
            ADD_FAILURE() << "no LimitError";
        } catch (const far::LimitError& error) {
            const std::string message = error.what();
            std::printf("20M faces: %s\n", message.c_str());
            EXPECT_NE(message.find("20000000 ptex faces at isolation level 2"), std::string::npos) << message;
            EXPECT_NE(message.find("more than the 16 GiB available"), std::string::npos) << message;
            EXPECT_EQ(message.find('\n'), std::string::npos);
        }
        EXPECT_NO_THROW(far::requireTableResources(million));
    }
    // The estimate follows the real tables (README: 0.9-1.8 times the peak):
    // the rook at its crease depth (8) is 426k patches and 0.8 GB.
    const far::Mesh rook = test::shape("catmark_rook");
    const far::TableFootprint rookAt8 = far::tableFootprint(*far::createTopologyRefiner(rook), 8, 3);
    EXPECT_GT(far::estimatedTableBytes(rookAt8), 400ull << 20);
    EXPECT_LT(far::estimatedTableBytes(rookAt8), 2000ull << 20);

    // On the command line: the rook under 200 MiB, one line with both figures;
    // at --level 3 it fits.
    const std::string path = meshPath("catmark_rook");
    const ToolRun refused = runWithBudget("200M", "info " + path);
    expectOneLineError(refused, 1, path + ": a patch table of 865 ptex faces at isolation level 8 needs about ");
    EXPECT_NE(refused.output.find("more than the 200 MiB available"), std::string::npos) << refused.output;
    EXPECT_EQ(runWithBudget("200M", "info " + path + " --level 3").exitCode, 0);

    // The car with every crease at 9.9: the automatic depth reaches Far's 10,
    // which the budget refuses; one level for all (2) fits.
    std::string car = readText(meshPath("catmark_car"));
    car = std::regex_replace(car, std::regex("(t crease 2/1/0 [0-9]+ [0-9]+) [0-9.]+"), "$1 9.9");
    const std::string creased = test::writeTempFile("car_sharpness_9.9.obj", car);
    expectOneLineError(runWithBudget("200M", "info " + creased), 1, "at isolation level 10 needs about");
    EXPECT_EQ(runWithBudget("200M", "info " + creased + " --level 2").exitCode, 0);
}

// === Memory: the cage, from the file's size

TEST(Limits, CageLargerThanTheMemoryIsRefusedBeforeReading) {
    // A sparse 1 TiB file: nothing is read.
    const std::string path = ::testing::TempDir() + "one_tebibyte.obj";
    {
        std::ofstream(path) << "";
    }
    ASSERT_EQ(truncate(path.c_str(), 1ll << 40), 0);
    const auto started = std::chrono::steady_clock::now();
    const ToolRun run = runTool("info " + path);
    const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - started).count();
    std::remove(path.c_str());
    expectOneLineError(run, 1, path + ": reading 1099511627776 bytes of OBJ needs about 2048 GiB, more than the ");
    EXPECT_LT(seconds, 5.0) << run.output;
    // The cube's 0.5 KiB read under 2 KiB, not under 512 bytes.
    expectOneLineError(runWithBudget("512", "info " + meshPath("catmark_cube")), 1, "more than the 512 bytes available");
    EXPECT_EQ(runWithBudget("2K", "info " + meshPath("catmark_cube") + " --level 2").exitCode, 1);  // the table: 2 KiB is not enough
    EXPECT_EQ(runWithBudget("64M", "info " + meshPath("catmark_cube")).exitCode, 0);
    expectOneLineError(runWithBudget("lots", "info " + meshPath("catmark_cube")), 1,
                       "OSDG2_MEMORY_LIMIT: expected bytes, or a number with K, M or G, got 'lots'");
}

// === Valence: Gregory end caps grow with its square

TEST(Limits, HugeValenceIsRefusedAndHighValenceFallsBackWithAReason) {
    // A 10,000-face fan: refused at once, the limit in the message.
    const std::string fan = test::writeTempFile("fan10000.obj", triangleFan(10000));
    const auto started = std::chrono::steady_clock::now();
    const ToolRun run = runTool("info " + fan);
    const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - started).count();
    expectOneLineError(run, 1, fan + ": a vertex of valence 10000 (or a face of as many vertices): osdg2 takes at most 1024");
    EXPECT_LT(seconds, 5.0);
    // A face of 1025 vertices: its centre would have that valence.
    std::ostringstream polygon;
    for (int i = 0; i < 1025; ++i) polygon << "v " << std::cos(2 * M_PI * i / 1025) << " " << std::sin(2 * M_PI * i / 1025) << " 0\n";
    polygon << "f";
    for (int i = 1; i <= 1025; ++i) polygon << " " << i;
    expectOneLineError(runTool("info " + test::writeTempFile("polygon1025.obj", polygon.str() + "\n")), 1,
                       "valence 1025");
    // The control: valence 361 builds, that vertex on Gregory end caps with
    // the reason.
    const ToolRun above = runTool("info " + test::writeTempFile("fan361.obj", quadFan(361)));
    EXPECT_EQ(above.exitCode, 0) << above.output;
    EXPECT_NE(above.output.find("valence above 360: 1"), std::string::npos) << above.output;
}

// === Tessellation: patches x N^2 vertices

TEST(Limits, TessellationLargerThanTheMemoryIsRefused) {
    const std::string cube = meshPath("catmark_cube");
    const std::string out = ::testing::TempDir() + "limits_tessellation.obj";
    std::filesystem::remove(out);
    expectOneLineError(runWithBudget("1G", "tessellate " + cube + " --level 1024 --out " + out), 1,
                       "tessellating 96 patches at --level 1024 (101056128 vertices) needs about");
    EXPECT_FALSE(std::filesystem::exists(out));
    EXPECT_EQ(runWithBudget("1G", "tessellate " + cube + " --level 8 --out " + out).exitCode, 0);
    EXPECT_TRUE(std::filesystem::exists(out));
    expectOneLineError(runTool("tessellate " + cube + " --level 1025 --out " + out), 2, "--level 1025 is outside 2..1024");
}

}  // namespace
