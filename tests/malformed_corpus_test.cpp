// The corpus of malformed inputs in tests/data/malformed: every file makes
// `osdg2 info` (OBJ files) or `osdg2 eval` (PTS files, on a good cage) exit 1
// with exactly one line of output that names the file and, where the file has
// lines, the offending line ("file:line: message").
#include "run_tool.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <set>
#include <string>
#include <sys/wait.h>

namespace {

using osdg2::test::ToolRun;
using osdg2::test::runTool;

const std::string kCorpus = std::string(OSDG2_TEST_DATA_DIR) + "/malformed/";

struct Case {
    const char* file;      // in tests/data/malformed
    const char* expected;  // after "<path>" in the one line of output
};

// "<file>:<line>: <message>"; the files without lines report the file alone.
const Case kCases[] = {
    {"non_numeric_coordinate.obj", ":6: non-numeric coordinate 'abc'"},
    {"nan_coordinate.obj", ":6: coordinate 'nan' is not finite"},
    {"inf_coordinate.obj", ":6: coordinate 'inf' is not finite"},
    {"index_out_of_range.obj", ":6: face index 9 out of range (4 vertices)"},
    {"index_zero.obj", ":6: face index 0 (OBJ indices start at 1)"},
    {"negative_index_out_of_range.obj", ":6: relative face index '-7' out of range"},
    {"two_vertex_face.obj", ":7: face with 2 vertices (at least 3)"},
    {"repeated_vertex.obj", ":6: degenerate face: vertex 2 appears twice"},
    {"malformed_face_vertex.obj", ":6: malformed face vertex '2/x'"},
    {"bad_tag_counts_form.obj", ":7: malformed tag counts '2/1'"},
    {"bad_tag_counts_mismatch.obj", ":7: tag 'crease' declares 2/1/0 values but has 2"},
    {"bad_tag_value.obj", ":7: tag 'crease': bad number 'sharp'"},
    {"crease_not_an_edge.obj", ":7: crease 0-2 is not an edge of any face"},
    {"hole_out_of_range.obj", ":7: hole face 5 out of range (1 faces)"},
    {"unknown_statement.obj", ":7: unknown statement 'bogus'"},
    {"truncated_line.obj", ":6: 'v' expects 3 coordinates"},
    {"binary_garbage.obj", ":1: unknown statement '?ELF"},
    {"empty.obj", ": no faces"},
    {"no_faces.obj", ": no faces"},
    {"texture_coordinate_non_numeric.obj", ":6: non-numeric texture coordinate 'x'"},
    {"texture_coordinate_nan.obj", ":5: texture coordinate 'nan' is not finite"},
    {"texture_coordinate_too_many.obj", ":5: 'vt' expects 1 to 3 coordinates"},
    {"texture_index_out_of_range.obj", ":8: texture index 9 out of range (3 texture coordinates)"},
    {"texture_index_zero.obj", ":6: texture index 0 (OBJ indices start at 1)"},
    {"relative_texture_index_out_of_range.obj", ":6: relative texture index '-2' out of range (1 texture coordinates so far)"},
    {"pts_missing_field.pts", ":3: expected 'face u v', got 2 fields"},
    {"pts_extra_field.pts", ":1: expected 'face u v', got 4 fields"},
    {"pts_non_integer_face.pts", ":2: face 'x' is not an integer"},
    {"pts_face_out_of_range.pts", ":3: face 999 out of range (6 ptex faces)"},
    {"pts_negative_face.pts", ":1: face -1 out of range (6 ptex faces)"},
    {"pts_u_out_of_range.pts", ":2: u = 1.5 is outside [0,1]"},
    {"pts_nan.pts", ":1: v = nan is outside [0,1]"},
    {"pts_bad_number.pts", ":1: v '0.5z' is not a number"},
};

bool isPoints(const std::string& file) { return file.size() > 4 && file.compare(file.size() - 4, 4, ".pts") == 0; }

class MalformedCorpus : public ::testing::TestWithParam<Case> {};

TEST_P(MalformedCorpus, OneLineNamingFileAndLineAndExitOne) {
    const Case& c = GetParam();
    const std::string path = kCorpus + c.file;
    ASSERT_TRUE(std::filesystem::exists(path)) << path;
    const std::string cube = std::string(OSDG2_MESH_DIR) + "/catmark_cube.obj";
    const ToolRun run = isPoints(c.file) ? runTool("eval '" + cube + "' --points '" + path + "'")
                                         : runTool("info '" + path + "'");
    EXPECT_EQ(run.exitCode, 1) << run.output;
    EXPECT_EQ(std::count(run.output.begin(), run.output.end(), '\n'), 1) << run.output;
    EXPECT_EQ(run.output.back(), '\n') << run.output;
    EXPECT_NE(run.output.find(path + c.expected), std::string::npos)
        << "expected '" << path << c.expected << "' in: " << run.output;
}

INSTANTIATE_TEST_SUITE_P(Files, MalformedCorpus, ::testing::ValuesIn(kCases),
                         [](const ::testing::TestParamInfo<Case>& testInfo) {
                             std::string name = testInfo.param.file;
                             std::replace(name.begin(), name.end(), '.', '_');
                             return name;
                         });

// Every file of the corpus has a row in the table (and the other way round).
TEST(MalformedCorpusTable, CoversEveryFile) {
    std::set<std::string> files, rows;
    for (const auto& entry : std::filesystem::directory_iterator(kCorpus)) files.insert(entry.path().filename().string());
    for (const Case& c : kCases) rows.insert(c.file);
    EXPECT_EQ(files, rows);
}

}  // namespace
