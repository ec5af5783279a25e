// Tests of the OBJ reader and the TopologyRefiner bridge against OpenSubdiv's
// regression shapes (OSDG2_MESH_DIR) and small hand-written inputs.
#include "built.h"

#include "osdg2/far/mesh.h"
#include "osdg2/far/patch_table.h"
#include "osdg2/osd/cpu_evaluator.h"

#include <gtest/gtest.h>

#include <opensubdiv/far/topologyLevel.h>

#include <algorithm>
#include <filesystem>
#include <limits>
#include <iostream>
#include <map>
#include <random>
#include <set>
#include <sstream>

namespace {

using osdg2::far::BoundaryInterpolation;
using osdg2::far::InputError;
using osdg2::far::Mesh;
using OpenSubdiv::Far::TopologyLevel;
using OpenSubdiv::Far::TopologyRefiner;

using osdg2::test::meshPath;

Mesh parse(const std::string& text, const std::string& name = "bad.obj") {
    std::istringstream in(text);
    return osdg2::far::parseObj(in, name);
}

// The message of the InputError that parsing `text` throws ("" if none).
std::string parseError(const std::string& text, const std::string& name = "bad.obj") {
    try {
        parse(text, name);
    } catch (const InputError& error) {
        return error.what();
    }
    return "";
}

void refineUniform(TopologyRefiner& refiner, int level) {
    refiner.RefineUniform(TopologyRefiner::UniformOptions(level));
}

int valence(const TopologyLevel& level, int vertex) { return level.GetVertexEdges(vertex).size(); }

const char* cubeText =
    "v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nv 0 0 1\nv 1 0 1\nv 1 1 1\nv 0 1 1\n"
    "f 1 4 3 2\nf 5 6 7 8\nf 1 2 6 5\nf 2 3 7 6\nf 3 4 8 7\nf 4 1 5 8\n";

// === Regression shapes

// Shapes that must throw, and why: each has faces that repeat a vertex
// (e.g. "f 4 3 5 5"), which osdg2 rejects as degenerate.
const std::set<std::string> expectedToThrow = {
    "catmark_nonman_edges",
    "catmark_nonman_quadpole8",
    "catmark_nonman_quadpole64",
    "catmark_nonman_quadpole360",
};

// Every patch of `table` at two points, where it is regular, against
// OpenSubdiv's own evaluation of the same cage (relative to the diagonal),
// and the same points on the next ptex face (the negative control).
struct Surfaces {
    int compared = 0;
    double worst = 0, worstOnWrongFace = 0;
    bool finite = true;
};

Surfaces compareRegularPatches(const osdg2::far::PatchTable& table, const std::vector<Eigen::Vector3d>& points,
                               const osdg2::test::FarReference& reference, double diagonal) {
    Surfaces result;
    for (int p = 0; p < table.GetNumPatchesTotal(); ++p) {
        for (const auto& [s, t] : {std::pair{0.5, 0.5}, std::pair{0.2, 0.7}}) {
            double u = s, v = t;
            table.GetPatch(p).param.Unnormalize(u, v);
            const auto sample = osdg2::osd::evaluate(table, points, p, u, v);
            result.finite = result.finite && sample.position.allFinite() && sample.du.allFinite() && sample.dvv.allFinite();
            if (table.GetPatch(p).kind != osdg2::far::PatchKind::Regular) continue;
            const int face = table.GetPatch(p).param.GetFaceId();
            osdg2::test::FarReference::Sample expected, other;
            if (!reference.evaluateRegular(face, u, v, expected)) continue;
            result.worst = std::max(result.worst, (sample.position - expected.position).norm() / diagonal);
            ++result.compared;
            if (reference.evaluateRegular((face + 1) % table.GetNumPtexFaces(), u, v, other))
                result.worstOnWrongFace = std::max(result.worstOnWrongFace, (sample.position - other.position).norm() / diagonal);
        }
    }
    return result;
}

TEST(MeshShapes, EveryShapeRefinesOrThrowsNamingTheFile) {
    std::vector<std::filesystem::path> files;
    for (const auto& entry : std::filesystem::directory_iterator(OSDG2_MESH_DIR))
        if (entry.path().extension() == ".obj") files.push_back(entry.path());
    std::sort(files.begin(), files.end());
    ASSERT_EQ(files.size(), 87u);  // the 87 catmark_* regression shapes

    std::set<std::string> thrown;
    int compared = 0;
    for (const auto& file : files) {
        const std::string path = file.string();
        SCOPED_TRACE(path);
        try {
            Mesh mesh = osdg2::far::readObj(path);
            EXPECT_EQ(mesh.name, path);
            auto refiner = osdg2::far::createTopologyRefiner(mesh);
            ASSERT_TRUE(refiner);
            refineUniform(*refiner, 2);
            EXPECT_EQ(refiner->GetNumLevels(), 3);
            EXPECT_GT(refiner->GetLevel(2).GetNumFaces(), refiner->GetLevel(0).GetNumFaces());
            // The G2 patch table builds on every shape that reads (fallbacks
            // where the caps do not apply; one isolation level, 2, as this is
            // about reading) and its regular patches are OpenSubdiv's surface.
            const std::unique_ptr<osdg2::far::PatchTable> table(osdg2::far::PatchTableFactory::Create(
                *osdg2::far::createTopologyRefiner(mesh), osdg2::test::atLevel(2)));
            ASSERT_GT(table->GetNumPatchesTotal(), 0);
            const auto points = osdg2::osd::controlPoints(*table, mesh.positions);
            const osdg2::test::FarReference reference(mesh, mesh.positions, 2, 2);
            const double diagonal = osdg2::test::diagonalOf(mesh.positions);
            const Surfaces surfaces = compareRegularPatches(*table, points, reference, diagonal);
            EXPECT_GT(surfaces.compared, 0);
            EXPECT_LE(surfaces.worst, 1e-12);
            EXPECT_TRUE(surfaces.finite);
            // Negative control: the neighbouring ptex face's surface is not it.
            if (table->GetNumPtexFaces() > 1) {
                EXPECT_GT(surfaces.worstOnWrongFace, 1e-6) << surfaces.compared;
            }
            ++compared;
        } catch (const InputError& error) {
            const std::string message = error.what();
            EXPECT_EQ(message.rfind(path + ":", 0), 0u) << message;
            EXPECT_EQ(message.find('\n'), std::string::npos);
            thrown.insert(file.stem().string());
            std::cout << "[ throws   ] " << message << "\n";
        }
    }
    EXPECT_EQ(thrown, expectedToThrow);
    EXPECT_EQ(compared + static_cast<int>(thrown.size()), 87);
}

TEST(MeshShapes, CubeHasEightValenceThreeVertices) {
    Mesh mesh = osdg2::far::readObj(meshPath("catmark_cube"));
    EXPECT_EQ(mesh.positions.size(), 8u);
    EXPECT_EQ(mesh.faceCount(), 6);
    auto refiner = osdg2::far::createTopologyRefiner(mesh);
    const TopologyLevel& level = refiner->GetLevel(0);
    EXPECT_EQ(level.GetNumVertices(), 8);
    EXPECT_EQ(level.GetNumFaces(), 6);
    EXPECT_EQ(level.GetNumEdges(), 12);
    for (int v = 0; v < 8; ++v) EXPECT_EQ(valence(level, v), 3) << v;
}

TEST(MeshShapes, Pole360HasValence360Vertex) {
    auto refiner = osdg2::far::createTopologyRefiner(osdg2::far::readObj(meshPath("catmark_pole360")));
    const TopologyLevel& level = refiner->GetLevel(0);
    int maxValence = 0;
    for (int v = 0; v < level.GetNumVertices(); ++v) maxValence = std::max(maxValence, valence(level, v));
    EXPECT_EQ(maxValence, 360);
}

TEST(MeshShapes, HoleTest1HasHoles) {
    Mesh mesh = osdg2::far::readObj(meshPath("catmark_hole_test1"));
    ASSERT_FALSE(mesh.holes.empty());
    auto refiner = osdg2::far::createTopologyRefiner(mesh);
    const TopologyLevel& level = refiner->GetLevel(0);
    int holeCount = 0;
    for (int f = 0; f < level.GetNumFaces(); ++f) holeCount += level.IsFaceHole(f) ? 1 : 0;
    EXPECT_EQ(holeCount, static_cast<int>(std::set<int>(mesh.holes.begin(), mesh.holes.end()).size()));
    for (int face : mesh.holes) EXPECT_TRUE(level.IsFaceHole(face));
}

TEST(MeshShapes, CubeCreases0HasSharpnessTwoCreases) {
    Mesh mesh = osdg2::far::readObj(meshPath("catmark_cube_creases0"));
    ASSERT_EQ(mesh.creases.size(), 2u);
    EXPECT_EQ(mesh.creases[0].vertex0, 0);
    EXPECT_EQ(mesh.creases[0].vertex1, 1);
    EXPECT_EQ(mesh.creases[1].vertex0, 1);
    EXPECT_EQ(mesh.creases[1].vertex1, 3);
    EXPECT_EQ(mesh.boundaryInterpolation, BoundaryInterpolation::EdgeAndCorner);
    auto refiner = osdg2::far::createTopologyRefiner(mesh);
    const TopologyLevel& level = refiner->GetLevel(0);
    int sharpEdges = 0;
    for (int e = 0; e < level.GetNumEdges(); ++e)
        if (level.GetEdgeSharpness(e) > 0.0f) ++sharpEdges;
    EXPECT_EQ(sharpEdges, 2);
    EXPECT_FLOAT_EQ(level.GetEdgeSharpness(level.FindEdge(0, 1)), 2.0f);
    EXPECT_FLOAT_EQ(level.GetEdgeSharpness(level.FindEdge(1, 3)), 2.0f);
}

TEST(MeshShapes, TagsSetRefinerOptions) {
    Mesh chaikin = osdg2::far::readObj(meshPath("catmark_chaikin1"));
    EXPECT_TRUE(chaikin.chaikinCreases);
    EXPECT_EQ(osdg2::far::createTopologyRefiner(chaikin)->GetSchemeOptions().GetCreasingMethod(),
              OpenSubdiv::Sdc::Options::CREASE_CHAIKIN);

    Mesh none = osdg2::far::readObj(meshPath("catmark_edgenone"));
    EXPECT_EQ(none.boundaryInterpolation, BoundaryInterpolation::None);
    EXPECT_EQ(osdg2::far::createTopologyRefiner(none)->GetSchemeOptions().GetVtxBoundaryInterpolation(),
              OpenSubdiv::Sdc::Options::VTX_BOUNDARY_NONE);

    Mesh corners = osdg2::far::readObj(meshPath("catmark_cube_corner4"));
    ASSERT_FALSE(corners.corners.empty());
    auto refiner = osdg2::far::createTopologyRefiner(corners);
    for (const Mesh::Corner& corner : corners.corners)
        EXPECT_FLOAT_EQ(refiner->GetLevel(0).GetVertexSharpness(corner.vertex), corner.sharpness);
}

TEST(MeshShapes, HierarchicalEditsWarnOncePerKind) {
    Mesh mesh = osdg2::far::readObj(meshPath("catmark_square_hedit3"));  // vertexedit x2, edgeedit
    ASSERT_EQ(mesh.warnings.size(), 2u);
    EXPECT_NE(mesh.warnings[0].find("vertexedit"), std::string::npos);
    EXPECT_NE(mesh.warnings[1].find("edgeedit"), std::string::npos);
    EXPECT_EQ(mesh.warnings[0].rfind(meshPath("catmark_square_hedit3") + ":", 0), 0u);
}

TEST(MeshShapes, NonManifoldShapesPassThrough) {
    for (const char* shape : {"catmark_nonman_bareverts", "catmark_nonman_verts", "catmark_nonman_edge100",
                              "catmark_val2_nonman", "catmark_fan"}) {
        SCOPED_TRACE(shape);
        auto refiner = osdg2::far::createTopologyRefiner(osdg2::far::readObj(meshPath(shape)));
        refineUniform(*refiner, 2);
        refiner = osdg2::far::createTopologyRefiner(osdg2::far::readObj(meshPath(shape)));
        refiner->RefineAdaptive(TopologyRefiner::AdaptiveOptions(3));
    }
}

TEST(MeshShapes, MissingFileNamesPath) {
    const std::string path = meshPath("no_such_shape");
    try {
        osdg2::far::readObj(path);
        FAIL() << "no exception";
    } catch (const InputError& error) {
        EXPECT_EQ(std::string(error.what()), path + ": cannot open file");
    }
}

// === Parsing

TEST(MeshParse, ParsesAllFaceForms) {
    Mesh mesh = parse(
        "# comment\n\nmtllib x.mtl\no thing\ng group\ns 1\nusemtl red\n"
        "v 0 0 0\nv 1 0 0 1.0\nv 1 1 0\nv 0 1 0   # trailing comment\n"
        "vt 0 0\nvn 0 0 1\n"
        "f 1 2 3\nf 1/1 3/1 4/1\nf 1//1 2//1 4//1\nf 2/1/1 3/1/1 4/1/1\n",
        "forms.obj");
    EXPECT_EQ(mesh.name, "forms.obj");
    EXPECT_EQ(mesh.positions.size(), 4u);
    EXPECT_EQ(mesh.faceCount(), 4);
    EXPECT_EQ(mesh.faceVertexIndices, (std::vector<int>{0, 1, 2, 0, 2, 3, 0, 1, 3, 1, 2, 3}));
    EXPECT_EQ(mesh.positions[1], Eigen::Vector3d(1, 0, 0));
    // The first face has no texture indices: the channel is dropped, with a warning naming it.
    EXPECT_TRUE(mesh.faceUvIndices.empty());
    ASSERT_EQ(mesh.warnings.size(), 1u);
    EXPECT_EQ(mesh.warnings[0], "forms.obj:14: face without texture coordinates; the texture coordinates are ignored");
}

TEST(MeshParse, TextureCoordinatesBecomeAFaceVaryingChannel) {
    Mesh mesh = parse("v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nvt 0 0\nvt 1 0\nvt 1 1 0\nvt 0.5\n"
                      "f 1/1 2/2 3/3 4/-1\nt facevaryinginterpolateboundary 1/0/0 0\n");
    ASSERT_EQ(mesh.uvs.size(), 4u);
    EXPECT_EQ(mesh.uvs[3], Eigen::Vector2d(0.5, 0));
    EXPECT_EQ(mesh.faceUvIndices, (std::vector<int>{0, 1, 2, 3}));
    EXPECT_EQ(mesh.faceVaryingInterpolation, osdg2::far::FaceVaryingInterpolation::None);
    auto refiner = osdg2::far::createTopologyRefiner(mesh);
    ASSERT_EQ(refiner->GetNumFVarChannels(), 1);
    EXPECT_EQ(refiner->GetLevel(0).GetNumFVarValues(0), 4);
    // Without texture indices there is no channel.
    EXPECT_EQ(osdg2::far::createTopologyRefiner(parse("v 0 0 0\nv 1 0 0\nv 1 1 0\nvt 0 0\nf 1 2 3\n"))->GetNumFVarChannels(), 0);
}

TEST(MeshParse, NegativeIndicesAreRelative) {
    Mesh mesh = parse("v 0 0 0\nv 1 0 0\nv 1 1 0\nf -3 -2 -1\nv 0 1 0\nvt 0 0\nf -4/-1 -2 -1\n");
    EXPECT_EQ(mesh.faceVertexIndices, (std::vector<int>{0, 1, 2, 0, 2, 3}));
}

TEST(MeshParse, CrlfParses) {
    std::string text = cubeText;
    std::string crlf;
    for (char c : text) crlf += (c == '\n') ? std::string("\r\n") : std::string(1, c);
    crlf += "t crease 2/1/0 0 1 3\r\nt interpolateboundary 1/0/0 2\r\n";
    Mesh mesh = parse(crlf);
    EXPECT_EQ(mesh.positions.size(), 8u);
    EXPECT_EQ(mesh.faceCount(), 6);
    ASSERT_EQ(mesh.creases.size(), 1u);
    EXPECT_FLOAT_EQ(mesh.creases[0].sharpness, 3.0f);
    EXPECT_EQ(mesh.boundaryInterpolation, BoundaryInterpolation::EdgeAndCorner);
}

TEST(MeshParse, PolygonsAndTags) {
    Mesh mesh = parse(std::string(cubeText) +
                      "t crease 4/2/0 0 1 1 2 1.5 2.5\nt corner 2/1/0 4 5 10\nt hole 1/0/0 5\n"
                      "t creasemethod 0/0/1 chaikin\nt interpolateboundary 1/0/0 0\n"
                      "t smoothtriangles 0/0/1 catmark\nt facevaryinginterpolateboundary 1/0/0 1\n");
    ASSERT_EQ(mesh.creases.size(), 2u);
    EXPECT_FLOAT_EQ(mesh.creases[1].sharpness, 2.5f);
    ASSERT_EQ(mesh.corners.size(), 2u);
    EXPECT_EQ(mesh.corners[1].vertex, 5);
    EXPECT_EQ(mesh.holes, std::vector<int>{5});
    EXPECT_TRUE(mesh.chaikinCreases);
    EXPECT_EQ(mesh.boundaryInterpolation, BoundaryInterpolation::None);
    EXPECT_EQ(mesh.faceVaryingInterpolation, osdg2::far::FaceVaryingInterpolation::CornersOnly);
    EXPECT_EQ(mesh.warnings.size(), 1u);  // smoothtriangles
    auto refiner = osdg2::far::createTopologyRefiner(mesh);
    EXPECT_TRUE(refiner->GetLevel(0).IsFaceHole(5));

    Mesh hexagon = parse("v 0 0 0\nv 1 0 0\nv 2 1 0\nv 1 2 0\nv 0 2 0\nv -1 1 0\nf 1 2 3 4 5 6\n");
    EXPECT_EQ(hexagon.faceVertexCounts, std::vector<int>{6});
    refineUniform(*osdg2::far::createTopologyRefiner(hexagon), 2);
}

TEST(MeshParse, MalformedInputsNameFileAndLine) {
    const std::string quad = "v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\n";  // lines 1-4
    const std::vector<std::pair<std::string, std::string>> cases = {
        {"v 0 0 0\nv 1 x 0\n", "bad.obj:2: non-numeric coordinate 'x'"},
        {"v 0 0 0\nv 1 0 0\nv nan 0 0\n", "bad.obj:3: coordinate 'nan' is not finite"},
        {"v 0 0 0\nv inf 0 0\n", "bad.obj:2: coordinate 'inf' is not finite"},
        {"v 0 0 1e999\n", "bad.obj:1: coordinate '1e999' is not finite"},
        {"v 0 0\n", "bad.obj:1: 'v' expects 3 coordinates"},
        {"v 1 2 3 4 5\n", "bad.obj:1: 'v' expects 3 coordinates"},
        {quad + "f 1 2 3 9\n", "bad.obj:5: face index 9 out of range (4 vertices)"},
        {quad + "f 1 2 0\n", "bad.obj:5: face index 0"},
        {quad + "f -1 -2 -5\n", "bad.obj:5: relative face index '-5' out of range"},
        {quad + "\nf 1 2\n", "bad.obj:6: face with 2 vertices"},
        {quad + "f 1 2 3 1\n", "bad.obj:5: degenerate face: vertex 1 appears twice"},
        {quad + "f 1 2 99999999999999999999\n", "bad.obj:5: malformed face vertex"},
        {quad + "f 1 2 3/x\n", "bad.obj:5: malformed face vertex '3/x'"},
        {quad + "f 1 2 3/1/1/1\n", "bad.obj:5: malformed face vertex"},
        {quad + "f 1 2 3//\n", "bad.obj:5: malformed face vertex"},
        {quad + "f 1 2 3 4\nt crease 2/1/0 0 1\n", "bad.obj:6: tag 'crease' declares 2/1/0 values but has 2"},
        {quad + "f 1 2 3 4\nt crease 2/1/0 0 1 1 1\n", "bad.obj:6: tag 'crease' declares 2/1/0 values but has 4"},
        {quad + "f 1 2 3 4\nt crease 2/1 0 1 1\n", "bad.obj:6: malformed tag counts '2/1'"},
        {quad + "f 1 2 3 4\nt crease 1/1/0 0 1\n", "bad.obj:6: tag 'crease' expects 2N/1/0"},
        {quad + "f 1 2 3 4\nt crease 2/1/0 0 x 1\n", "bad.obj:6: tag 'crease': bad integer 'x'"},
        {quad + "f 1 2 3 4\nt crease 2/1/0 0 1 -1\n", "bad.obj:6: negative sharpness"},
        {quad + "f 1 2 3 4\nt crease 2/1/0 0 2 1\n", "bad.obj:6: crease 0-2 is not an edge of any face"},
        {quad + "f 1 2 3 4\nt crease 2/1/0 0 4 1\n", "bad.obj:6: crease vertex 4 out of range (4 vertices)"},
        {quad + "f 1 2 3 4\nt corner 1/1/0 7 1\n", "bad.obj:6: corner vertex 7 out of range"},
        {quad + "f 1 2 3 4\nt corner 1/1/0 1 -2\n", "bad.obj:6: negative sharpness"},
        {quad + "f 1 2 3 4\nt hole 1/0/0 1\n", "bad.obj:6: hole face 1 out of range (1 faces)"},
        {quad + "f 1 2 3 4\nt interpolateboundary 1/0/0 3\n", "bad.obj:6: interpolateboundary mode 3"},
        {quad + "f 1 2 3 4\nt creasemethod 0/0/1 fancy\n", "bad.obj:6: creasemethod 'fancy'"},
        {quad + "f 1 2 3 4\nt wibble 0/0/0\n", "bad.obj:6: unknown tag 'wibble'"},
        {quad + "f 1 2 3 4\nt crease 99999999999999999/99999999999999999/99999999999999999\n",
         "bad.obj:6: tag 'crease' declares"},
        {quad + "f 1 2 3 4\nt crease 2/1/0 0 1 1e39\n", "bad.obj:6: tag 'crease': value '1e39' is not a finite float"},
        {quad + "f 1 2 3 4\nt\n", "bad.obj:6: malformed tag"},
        {quad + "l 1 2\n", "bad.obj:5: unknown statement 'l'"},
        {"", "bad.obj: no faces"},
        {quad, "bad.obj: no faces"},
    };
    for (const auto& [text, expected] : cases) {
        SCOPED_TRACE(text);
        const std::string message = parseError(text);
        EXPECT_EQ(message.rfind(expected, 0), 0u) << "got: " << message << "\nexpected: " << expected;
        EXPECT_EQ(message.find('\n'), std::string::npos);
    }
}

TEST(MeshParse, GarbageNeverCrashes) {
    std::mt19937 random(12345);
    std::uniform_int_distribution<int> byte(0, 255);
    for (int trial = 0; trial < 200; ++trial) {
        std::string text(static_cast<size_t>(random() % 2000), '\0');
        for (char& c : text) c = static_cast<char>(byte(random));
        if (trial % 2 == 0) text = std::string(cubeText) + text;  // garbage after a valid prefix
        try {
            Mesh mesh = parse(text);
            osdg2::far::createTopologyRefiner(mesh);
        } catch (const InputError& error) {
            EXPECT_EQ(std::string(error.what()).rfind("bad.obj:", 0), 0u);
            EXPECT_EQ(std::string(error.what()).find('\n'), std::string::npos);
        }
    }
    // Very long lines and huge numbers.
    const std::string longNumber(100000, '9');
    EXPECT_NE(parseError("v " + longNumber + " 0 0\n"), "");
    EXPECT_NE(parseError(std::string(cubeText) + "f 1 2 " + longNumber + "\n"), "");
    std::string longFace = "v 0 0 0\nv 1 0 0\nf";
    for (int i = 0; i < 100000; ++i) longFace += " 1";
    EXPECT_NE(parseError(longFace + "\n").find("degenerate face"), std::string::npos);
    std::string longComment = std::string(cubeText) + "#" + std::string(1000000, 'x') + "\n";
    EXPECT_EQ(parse(longComment).faceCount(), 6);
}

// === Refiner

TEST(MeshRefiner, RejectsBadHandBuiltMeshes) {
    Mesh mesh = parse(cubeText, "hand");
    mesh.faceVertexIndices[0] = 8;
    EXPECT_THROW(osdg2::far::createTopologyRefiner(mesh), InputError);
    mesh = parse(cubeText, "hand");
    mesh.faceVertexCounts.pop_back();
    EXPECT_THROW(osdg2::far::createTopologyRefiner(mesh), InputError);
    mesh = parse(cubeText, "hand");
    mesh.corners.push_back({0, -1.0f});
    EXPECT_THROW(osdg2::far::createTopologyRefiner(mesh), InputError);
    mesh = parse(cubeText, "hand");
    mesh.positions[2].x() = std::numeric_limits<double>::quiet_NaN();
    try {
        osdg2::far::createTopologyRefiner(mesh);
        FAIL() << "no exception";
    } catch (const InputError& error) {
        EXPECT_EQ(std::string(error.what()), "hand: vertex 2 is not finite");
    }
}

TEST(MeshRefiner, FaceAboveOpenSubdivLimitIsAnInputError) {
    // One face of 70000 vertices (> Far::VALENCE_LIMIT): OpenSubdiv reports a
    // Far::Error, which must become an InputError naming the mesh. (A vertex of
    // valence 70000 fails the same way but takes seconds in OpenSubdiv.)
    const int size = 70000;
    Mesh mesh;
    mesh.name = "bigface";
    for (int i = 0; i < size; ++i) mesh.positions.emplace_back(i, i % 2, 0);
    mesh.faceVertexCounts.push_back(size);
    for (int i = 0; i < size; ++i) mesh.faceVertexIndices.push_back(i);
    try {
        osdg2::far::createTopologyRefiner(mesh);
        FAIL() << "no exception";
    } catch (const InputError& error) {
        EXPECT_EQ(std::string(error.what()).rfind("bigface: OpenSubdiv: ", 0), 0u) << error.what();
    }
}

// Random small meshes whose edges are shared by any number of faces in any
// orientation: OpenSubdiv must refine them (uniformly and adaptively) or we
// must throw InputError; ASan/UBSan builds check that nothing else happens.
TEST(MeshRefiner, RandomNonManifoldTopologyPassesThrough) {
    std::mt19937 random(2024);
    int refined = 0;
    for (int trial = 0; trial < 300; ++trial) {
        Mesh mesh;
        mesh.name = "random";
        const int vertexCount = 4 + static_cast<int>(random() % 8);
        for (int v = 0; v < vertexCount; ++v)
            mesh.positions.emplace_back(random() % 7, random() % 7, random() % 7);
        const int faceCount = 1 + static_cast<int>(random() % 12);
        for (int f = 0; f < faceCount; ++f) {
            std::vector<int> vertices(static_cast<size_t>(vertexCount));
            for (int v = 0; v < vertexCount; ++v) vertices[static_cast<size_t>(v)] = v;
            std::shuffle(vertices.begin(), vertices.end(), random);
            const int size = std::min(vertexCount, 3 + static_cast<int>(random() % 3));
            mesh.faceVertexCounts.push_back(size);
            mesh.faceVertexIndices.insert(mesh.faceVertexIndices.end(), vertices.begin(), vertices.begin() + size);
        }
        if (random() % 3 == 0) mesh.holes.push_back(static_cast<int>(random() % static_cast<unsigned>(faceCount)));
        if (random() % 3 == 0) mesh.corners.push_back({mesh.faceVertexIndices[0], 2.0f});
        if (random() % 2 == 0) mesh.creases.push_back({mesh.faceVertexIndices[0], mesh.faceVertexIndices[1], 1.5f});
        mesh.boundaryInterpolation = static_cast<BoundaryInterpolation>(random() % 3);
        try {
            refineUniform(*osdg2::far::createTopologyRefiner(mesh), 2);
            osdg2::far::createTopologyRefiner(mesh)->RefineAdaptive(TopologyRefiner::AdaptiveOptions(3));
            ++refined;
        } catch (const InputError& error) {
            ADD_FAILURE() << "trial " << trial << ": " << error.what();
        }
    }
    EXPECT_EQ(refined, 300);
}

// === Default mesh

TEST(MeshDefault, IsClosedManifoldWithValencesThreeAndFive) {
    Mesh mesh = osdg2::far::defaultMesh();
    EXPECT_EQ(mesh.name, "<embedded default>");
    auto refiner = osdg2::far::createTopologyRefiner(mesh);
    const TopologyLevel& level = refiner->GetLevel(0);
    for (int e = 0; e < level.GetNumEdges(); ++e) {
        EXPECT_EQ(level.GetEdgeFaces(e).size(), 2) << e;
        EXPECT_FALSE(level.IsEdgeNonManifold(e)) << e;
    }
    std::map<int, int> valenceCounts;
    for (int v = 0; v < level.GetNumVertices(); ++v) {
        EXPECT_FALSE(level.IsVertexNonManifold(v));
        EXPECT_FALSE(level.IsVertexBoundary(v));
        ++valenceCounts[valence(level, v)];
    }
    EXPECT_EQ(valenceCounts, (std::map<int, int>{{3, 10}, {4, 10}, {5, 2}}));
    for (int count : mesh.faceVertexCounts) EXPECT_EQ(count, 4);
    refineUniform(*refiner, 2);
    EXPECT_EQ(refiner->GetLevel(2).GetNumFaces(), 20 * 16);
}

}  // namespace
