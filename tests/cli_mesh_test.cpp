// The mesh commands of `osdg2` (info, eval, export): what they print, and
// bad input everywhere: one line and exit 2 for bad arguments, 1 for bad
// input files, never a crash or a half-written output.
#include "built.h"
#include "run_tool.h"

#include "osdg2/far/mesh.h"
#include "osdg2/osd/cpu_evaluator.h"
#include "osdg2/osd/tessellation.h"

#include <gtest/gtest.h>

#include <cstdlib>

#include <cmath>
#include <cstdio>
#include <cstring>
#include <map>
#include <filesystem>
#include <fstream>
#include <random>
#include <regex>
#include <sstream>
#include <sys/wait.h>

namespace {

using namespace osdg2;

using osdg2::test::ToolRun;
using osdg2::test::runTool;

using test::expectOneLineError;
using test::lineCount;
using test::meshPath;

std::string writeTemp(const std::string& name, const std::string& text) { return test::writeTempFile(name, text); }

int countAfter(const std::string& text, const std::string& label) {
    std::smatch match;
    if (!std::regex_search(text, match, std::regex(label + " ([0-9]+)"))) return -1;
    return std::stoi(match[1]);
}

TEST(InfoCommand, CarListsBisepticAndGregoryPatches) {
    // At level 2 the car's semi-sharp creases have not decayed: Gregory end caps there.
    const ToolRun run = runTool("info " + meshPath("catmark_car") + " --level 2");
    ASSERT_EQ(run.exitCode, 0) << run.output;
    EXPECT_GT(countAfter(run.output, "biseptic"), 0) << run.output;
    EXPECT_GT(countAfter(run.output, "gregory"), 0) << run.output;
    EXPECT_GT(countAfter(run.output, "regular"), 0) << run.output;
    for (const char* field : {"faces: 1575", "vertices: 1642", "ptex faces: 1575", "isolation level: ",
                              "extraordinary vertices: ", "covered (biseptic G2 caps): ", "fallback (Gregory end caps): "})
        EXPECT_NE(run.output.find(field), std::string::npos) << field << " in\n" << run.output;
}

TEST(InfoCommand, OptionsChangeTheTable) {
    const ToolRun run = runTool("info " + meshPath("catmark_cube") + " --variant loop04 --level 3");
    ASSERT_EQ(run.exitCode, 0) << run.output;
    EXPECT_NE(run.output.find("isolation level: 3"), std::string::npos) << run.output;
    EXPECT_NE(run.output.find("variant: loop04"), std::string::npos) << run.output;
}

TEST(InfoCommand, EveryNonManifoldShapeSucceedsOrFailsCleanly) {
    int shapes = 0;
    for (const auto& entry : std::filesystem::directory_iterator(OSDG2_MESH_DIR)) {
        const std::string name = entry.path().filename().string();
        if (name.rfind("catmark_nonman_", 0) != 0 || entry.path().extension() != ".obj") continue;
        ++shapes;
        const ToolRun run = runTool("info " + entry.path().string());
        SCOPED_TRACE(name);
        ASSERT_NE(run.exitCode, -1) << "killed by a signal";
        if (run.exitCode == 0) {
            EXPECT_NE(run.output.find("patches: "), std::string::npos) << run.output;
        } else {
            expectOneLineError(run, 1, name);
        }
    }
    EXPECT_GE(shapes, 7);
}

TEST(MeshCommands, BadInputFilesExitOneWithOneLine) {
    expectOneLineError(runTool("info /nonexistent/mesh.obj"), 1, "/nonexistent/mesh.obj");
    const std::string malformed = writeTemp("malformed.obj", "v 0 0 0\nv 1 0 0\nv 1 1 0\nf 1 2 9\n");
    expectOneLineError(runTool("info " + malformed), 1, "malformed.obj:4:");
    expectOneLineError(runTool("eval " + malformed + " --points x.txt"), 1, "malformed.obj:4:");
    expectOneLineError(runTool("export " + malformed + " --bezier x.json"), 1, "malformed.obj:4:");
    const std::string notANumber = writeTemp("nan.obj", "v 0 0 nan\nv 1 0 0\nv 1 1 0\nf 1 2 3\n");
    expectOneLineError(runTool("info " + notANumber), 1, "nan.obj:1:");
    expectOneLineError(runTool("eval " + meshPath("catmark_cube") + " --points /nonexistent/p.txt"), 1,
                       "/nonexistent/p.txt");
}

TEST(MeshCommands, BadArgumentsExitTwoWithOneLine) {
    const std::string cube = meshPath("catmark_cube");
    expectOneLineError(runTool("info"), 2, "MESH.obj");
    expectOneLineError(runTool("info " + cube + " --level 0"), 2, "--level");
    expectOneLineError(runTool("info " + cube + " --level x"), 2, "--level");
    expectOneLineError(runTool("info " + cube + " --variant nope"), 2, "--variant");
    expectOneLineError(runTool("info " + cube + " --variant proxy"), 2, "--variant proxy is not supported");
    expectOneLineError(runTool("info " + cube + " --frobnicate"), 2, "--frobnicate");
    expectOneLineError(runTool("info " + cube + " " + cube), 2, "one mesh");
    expectOneLineError(runTool("eval " + cube), 2, "--points");
    expectOneLineError(runTool("eval " + cube + " --points p.txt --backend metal"), 2, "--backend");
    expectOneLineError(runTool("export " + cube), 2, "--bezier");
    expectOneLineError(runTool("export " + cube + " --stencils out.txt"), 2, ".json or .bin");
    expectOneLineError(runTool("export " + cube + " --bezier"), 2, "missing value");
}

TEST(EvalCommand, VulkanBackendWithoutDeviceExits3) {
    // A loader that finds no driver: one line, exit 3 (tests/vulkan_test.cpp covers the device).
    const std::string points = writeTemp("one.txt", "0 0.5 0.5\n");
    const char* saved = std::getenv("VK_ICD_FILENAMES");
    const std::string previous = saved ? saved : "";
    setenv("VK_ICD_FILENAMES", "/nonexistent/osdg2_icd.json", 1);
    setenv("VK_DRIVER_FILES", "/nonexistent/osdg2_icd.json", 1);
    const auto result = runTool("eval " + meshPath("catmark_cube") + " --points " + points + " --backend vulkan");
    if (saved)
        setenv("VK_ICD_FILENAMES", previous.c_str(), 1);
    else
        unsetenv("VK_ICD_FILENAMES");
    unsetenv("VK_DRIVER_FILES");
    expectOneLineError(result, 3, "vulkan: no Vulkan");
}

TEST(EvalCommand, BadPointsNameFileAndLineAndWriteNothing) {
    const std::string cube = meshPath("catmark_cube");
    const std::string out = ::testing::TempDir() + "never_written.txt";
    const std::pair<std::string, std::string> cases[] = {
        {"0 0.5\n", ":1: expected 'face u v'"},
        {"# fine\n0 0.5 0.5\n\n0 0.5 0.5 1\n", ":4: expected 'face u v'"},
        {"x 0.5 0.5\n", ":1: face 'x' is not an integer"},
        {"0.5 0.5 0.5\n", ":1: face '0.5' is not an integer"},
        {"6 0.5 0.5\n", ":1: face 6 out of range"},
        {"-1 0.5 0.5\n", ":1: face -1 out of range"},
        {"0 1.5 0.5\n", ":1: u = 1.5 is outside [0,1]"},
        {"0 0.5 -0.1\n", ":1: v = -0.1 is outside [0,1]"},
        {"0 nan 0.5\n", ":1: u = nan is outside [0,1]"},
        {"0 0.5 inf\n", ":1: v = inf is outside [0,1]"},
        {"0 0.5 0.5x\n", ":1: v '0.5x' is not a number"},
    };
    int index = 0;
    for (const auto& [text, message] : cases) {
        std::filesystem::remove(out);
        const std::string points = writeTemp("bad_points_" + std::to_string(index++) + ".txt", text);
        expectOneLineError(runTool("eval " + cube + " --points " + points + " --out " + out), 1, points + message);
        EXPECT_FALSE(std::filesystem::exists(out)) << text;
    }
}

// Every writer of the tool, failing three ways: a read-only folder, a full
// disk (an 8 KiB tmpfs: each output is larger), and a folder where the
// output's name is taken (the rename fails). Each exits 1 with one line
// naming the output and leaves no file and no temporary behind.
TEST(Writers, FailCleanlyAndLeaveNoFile) {
    std::ostringstream points;
    for (int p = 0; p < 200; ++p) points << p % 6 << " 0.25 0.75\n";
    const std::string pointsPath = writeTemp("writer_points.txt", points.str());
    const std::string cube = meshPath("catmark_cube");
    const std::pair<std::string, std::string> writers[] = {
        {"eval " + cube + " --points " + pointsPath + " --out {out}", "points.txt"},
        {"export " + cube + " --bezier {out}", "bezier.json"},
        {"export " + cube + " --stencils {out}", "stencils.json"},
        {"export " + cube + " --stencils {out}", "stencils.bin"},
        {"tessellate " + cube + " --level 8 --out {out}", "surface.obj"},
        {"tessellate " + cube + " --level 8 --out {out}", "surface.ply"},
        {"tessellate " + cube + " --level 8 --out {out}", "surface.glb"},
        {"tessellate " + cube + " --level 8 --out {out}", "surface.gltf"},
    };
    for (const auto& [command, file] : writers)
        for (const test::FailingFolder kind :
             {test::FailingFolder::ReadOnly, test::FailingFolder::Full, test::FailingFolder::Occupied}) {
            const test::FailedWrite write = test::runWithFailingFolder(kind, std::string(OSDG2_BINARY) + " " + command, file);
            test::expectCleanFailure(write, kind, command + " (" + file + ", folder kind " + std::to_string(static_cast<int>(kind)) + ")");
        }
    // The control: into an ordinary folder, each writes its file and nothing else.
    for (const auto& [command, file] : writers) {
        const std::string folder = ::testing::TempDir() + "writers_ok_" + std::to_string(::getpid());
        std::filesystem::remove_all(folder);
        std::filesystem::create_directories(folder);
        std::string line = command;
        line.replace(line.find("{out}"), 5, folder + "/" + file);
        EXPECT_EQ(test::runTool(line).exitCode, 0) << line;
        std::vector<std::string> names;
        for (const auto& entry : std::filesystem::directory_iterator(folder)) names.push_back(entry.path().filename());
        EXPECT_EQ(names, std::vector<std::string>{file}) << line;
        EXPECT_GT(std::filesystem::file_size(folder + "/" + file), 8192u) << line << ": the full disk must cut it short";
    }
}

// Every CPU back end against the library: cpu in double at the given (u, v);
// omp and tbb (OmpEvaluator, TbbEvaluator in double) at (u, v) rounded to
// float, as Osd::PatchCoord holds them (at the unrounded (u, v) they miss by
// 6e-8 to 3e-6, far beyond the tolerances).
TEST(EvalCommand, OneLinePerPointMatchingTheLibrary) {
    for (const std::string backend : {"cpu", "omp", "tbb"})
    for (const std::string shape : {"catmark_car", "catmark_pole8", "catmark_edgecorner"}) {
        SCOPED_TRACE(shape + " " + backend);
        const bool threaded = backend != "cpu";
        const far::Mesh mesh = far::readObj(meshPath(shape));
        const std::unique_ptr<far::PatchTable> table(far::PatchTableFactory::Create(*far::createTopologyRefiner(mesh)));
        const auto controlPoints = osd::controlPoints(*table, mesh.positions);
        const far::PatchMap map(*table);
        std::mt19937 random(3);
        std::uniform_real_distribution<double> unit(0.0, 1.0);
        std::vector<std::array<double, 3>> points;
        std::ostringstream text;
        text << "# face u v\n";
        for (int p = 0; p < 300; ++p) {
            const int face = static_cast<int>(random() % table->GetNumPtexFaces());
            double u = unit(random), v = unit(random);
            if (p % 10 == 0) u = std::round(u);  // on patch and face edges
            points.push_back({static_cast<double>(face), u, v});
            char line[96];
            std::snprintf(line, sizeof line, "%d %.17g %.17g%s\n", face, u, v, p % 7 == 0 ? "  # comment" : "");
            text << line << (p % 13 == 0 ? "\n" : "");
        }
        const std::string pointsPath = writeTemp("points_" + shape + ".txt", text.str());
        const std::string out = ::testing::TempDir() + "eval_" + shape + ".txt";
        const ToolRun run = runTool("eval " + meshPath(shape) + " --points " + pointsPath + " --out " + out +
                                    " --backend " + backend + (threaded ? " --threads 2" : ""));
        ASSERT_EQ(run.exitCode, 0) << run.output;
        std::ifstream in(out);
        std::string line;
        std::size_t count = 0;
        double worst = 0, worstCurvature = 0;  // position, derivatives, normal; H and K
        while (std::getline(in, line)) {
            ASSERT_LT(count, points.size());
            std::istringstream fields(line);
            std::vector<double> values;
            for (double value; fields >> value;) values.push_back(value);
            ASSERT_EQ(values.size(), 23u) << line;
            const auto& [face, u, v] = points[count];
            const far::PatchMap::Handle* handle = map.FindPatch(static_cast<int>(face), u, v);
            ASSERT_NE(handle, nullptr);
            const int patch = handle->patchIndex;
            const double atU = threaded ? static_cast<float>(u) : u, atV = threaded ? static_cast<float>(v) : v;
            const osd::LimitSample sample = osd::evaluate(*table, controlPoints, patch, atU, atV);
            const osd::Curvature curvature = osd::curvatureOf(sample);
            std::vector<double> expected;
            for (const Eigen::Vector3d* vector :
                 {&sample.position, &sample.du, &sample.dv, &sample.duu, &sample.duv, &sample.dvv, &curvature.normal})
                expected.insert(expected.end(), vector->data(), vector->data() + 3);
            expected.push_back(curvature.mean);
            expected.push_back(curvature.gaussian);
            for (std::size_t c = 0; c < expected.size(); ++c) {
                const double gap = std::abs(values[c] - expected[c]) / std::max(1.0, std::abs(expected[c]));
                (c < 21 ? worst : worstCurvature) = std::max(c < 21 ? worst : worstCurvature, gap);
            }
            ++count;
        }
        EXPECT_EQ(count, points.size());
        EXPECT_LE(worst, threaded ? 1e-10 : 1e-12);
        // H and K from the batched double evaluation (points relative to each
        // patch's first) differ from the scalar reference (absolute points) by
        // the latter's rounding, amplified in the normal part of the second
        // derivatives on deep patches.
        EXPECT_LE(worstCurvature, threaded ? 1e-8 : 1e-12);
    }
}

// tessellate on one thread and on OpenMP and oneTBB threads: the same file,
// its positions those of osd::tessellate rounded to float.
TEST(TessellateCommand, CpuBackendsWriteTheSameFile) {
    const std::string mesh = meshPath("catmark_val2_interior");
    std::map<std::string, std::string> files;
    for (const std::string backend : {"cpu", "omp", "tbb"}) {
        const std::string out = ::testing::TempDir() + "tessellate_" + backend + ".ply";
        const ToolRun run = runTool("tessellate " + mesh + " --level 3 --out " + out + " --backend " + backend +
                                    (backend == "cpu" ? "" : " --threads 2"));
        ASSERT_EQ(run.exitCode, 0) << run.output;
        std::ifstream in(out, std::ios::binary);
        files[backend] = std::string(std::istreambuf_iterator<char>(in), {});
    }
    EXPECT_EQ(files["cpu"], files["omp"]);
    EXPECT_EQ(files["cpu"], files["tbb"]);
    const far::Mesh cage = far::readObj(mesh);
    const std::unique_ptr<far::PatchTable> table(far::PatchTableFactory::Create(*far::createTopologyRefiner(cage)));
    const osd::CpuTessellation reference = osd::tessellate(*table, cage.positions, 3);
    const std::string& ply = files["cpu"];
    const std::size_t header = ply.find("end_header\n") + 11;
    // Ten floats per vertex, then the UVs (the shape has `vt`).
    const std::size_t stride = ply.substr(0, header).find("texture_u") != std::string::npos ? 48 : 40;
    ASSERT_GE(ply.size(), header + stride * reference.vertices.size());
    for (std::size_t k = 0; k < reference.vertices.size(); ++k) {
        float position[3];
        std::memcpy(position, ply.data() + header + stride * k, sizeof position);
        for (int c = 0; c < 3; ++c)
            ASSERT_EQ(position[c], static_cast<float>(reference.vertices[k].position[c])) << "vertex " << k;
    }
    expectOneLineError(runTool("tessellate " + mesh + " --level 3 --out x.ply --threads 2"), 2, "--threads");
    expectOneLineError(runTool("eval " + mesh + " --points p.txt --backend omp --threads 0"), 2, "--threads");
}

TEST(ExportCommand, WritesBothFormatsAtomically) {
    const std::string base = ::testing::TempDir() + "cube_export";
    const ToolRun run = runTool("export " + meshPath("catmark_cube") + " --bezier " + base + ".json --stencils " +
                                base + ".bin");
    ASSERT_EQ(run.exitCode, 0) << run.output;
    EXPECT_TRUE(std::filesystem::exists(base + ".json"));
    EXPECT_TRUE(std::filesystem::exists(base + ".bin"));
    for (const auto& entry : std::filesystem::directory_iterator(::testing::TempDir()))
        EXPECT_EQ(entry.path().filename().string().find("cube_export.bin.tmp"), std::string::npos);
}

}  // namespace
