// `osdg2 export`: both stencil formats read back with the stand-alone reader
// (tools/export_reader) reproduce osd::evaluate on every patch kind, and the
// Bezier JSON's patches evaluate to the same surface (boundary patches too).
#include "json.h"

#include "osdg2/far/export_table.h"
#include "osdg2/far/mesh.h"
#include "osdg2/osd/cpu_evaluator.h"
#include "osdg2/stencil/bernstein.h"

#include "../tools/export_reader/osdg2_export_reader.h"

#include <gtest/gtest.h>

#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <random>
#include <sstream>
#include <sys/wait.h>

namespace {

using namespace osdg2;

std::string meshPath(const std::string& shape) { return std::string(OSDG2_MESH_DIR) + "/" + shape + ".obj"; }

int runTool(const std::string& arguments) {
    const std::string command = std::string(OSDG2_BINARY) + " " + arguments;
    const int status = std::system(command.c_str());
    return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

std::string readFile(const std::string& path) {
    std::ifstream in(path, std::ios::binary);
    std::stringstream text;
    text << in.rdbuf();
    return text.str();
}

// The car at isolation level 2, where its semi-sharp creases leave Gregory
// end caps, so that the exports carry all three patch kinds.
far::PatchTableOptions optionsFor(const std::string& shape) {
    far::PatchTableOptions options;
    if (shape == "catmark_car") options.isolationLevel = 2;
    return options;
}
std::string levelArgument(const std::string& shape) {
    const int level = optionsFor(shape).isolationLevel;
    return level > 0 ? " --level " + std::to_string(level) : "";
}

struct Reference {
    far::Mesh mesh;
    std::unique_ptr<far::PatchTable> table;
    std::vector<Eigen::Vector3d> points;
    double scale = 1;  // bounding box diagonal of the cage

    explicit Reference(const std::string& shape) : mesh(far::readObj(meshPath(shape))) {
        table = far::PatchTableFactory::Create(*far::createTopologyRefiner(mesh), optionsFor(shape));
        points = osd::controlPoints(*table, mesh.positions);
        Eigen::AlignedBox3d box;
        for (const auto& p : mesh.positions) box.extend(p);
        scale = box.diagonal().norm();
    }
    // Random ptex (u, v) inside patch p's sub-range (corners included now and then).
    std::pair<double, double> randomPoint(int p, std::mt19937& random) const {
        const far::PtexRange range = far::ptexRange(table->GetPatch(p).param);
        std::uniform_real_distribution<double> unit(0.0, 1.0);
        double s = unit(random), t = unit(random);
        if (random() % 8 == 0) s = std::round(s), t = std::round(t);
        return {range.u0 + s * range.size, range.v0 + t * range.size};
    }
};

const char* const kStencilShapes[] = {"catmark_cube", "catmark_car", "catmark_pole8"};

TEST(ExportCommand, StencilFilesReadBackToTheSameSurface) {
    for (const std::string shape : kStencilShapes) {
        const Reference reference(shape);
        std::vector<double> base;
        for (const auto& p : reference.mesh.positions) base.insert(base.end(), {p.x(), p.y(), p.z()});
        for (const std::string extension : {".json", ".bin"}) {
            SCOPED_TRACE(shape + extension);
            const std::string path = ::testing::TempDir() + "export_" + shape + extension;
            ASSERT_EQ(runTool("export " + meshPath(shape) + levelArgument(shape) + " --stencils " + path), 0);
            const osdg2_export::Table table = osdg2_export::readFile(path);
            ASSERT_EQ(static_cast<int>(table.patches.size()), reference.table->GetNumPatches());
            EXPECT_EQ(table.numBaseVertices, static_cast<int>(reference.mesh.positions.size()));
            const std::vector<double> points = table.controlPoints(base);
            std::mt19937 random(7);
            int kinds[3] = {0, 0, 0};
            double worst = 0;
            for (int p = 0; p < reference.table->GetNumPatches(); ++p) {
                const far::PatchTable::Patch& patch = reference.table->GetPatch(p);
                ASSERT_EQ(static_cast<int>(table.patches[p].kind), static_cast<int>(patch.kind));
                ASSERT_EQ(table.patches[p].face, patch.param.GetFaceId());
                ++kinds[static_cast<int>(patch.kind)];
                for (int sample = 0; sample < 3; ++sample) {
                    const auto [u, v] = reference.randomPoint(p, random);
                    EXPECT_EQ(table.findPatch(table.patches[p].face, u, v) >= 0, true);
                    const Eigen::Vector3d expected = osd::evaluate(*reference.table, reference.points, p, u, v).position;
                    const osdg2_export::Point got = table.evaluate(points, p, u, v);
                    worst = std::max(worst, (Eigen::Vector3d(got[0], got[1], got[2]) - expected).norm());
                }
            }
            EXPECT_LE(worst, 1e-12 * reference.scale) << "worst position error " << worst;
            std::printf("%s%s: worst position error %.3g (bounding box %.3g)\n", shape.c_str(), extension.c_str(),
                        worst, reference.scale);
            EXPECT_GT(kinds[0], 0);
            if (shape == "catmark_car") {
                EXPECT_GT(kinds[1], 0) << "car has biseptic patches";
                EXPECT_GT(kinds[2], 0) << "car has Gregory patches";
            }
        }
    }
}

TEST(ExportCommand, BezierJsonEvaluatesToTheSameSurface) {
    // edgecorner and cube_creases1: boundary and crease patches (boundary masks).
    for (const std::string shape :
         {"catmark_cube", "catmark_car", "catmark_pole8", "catmark_edgecorner", "catmark_cube_creases1"}) {
        SCOPED_TRACE(shape);
        const Reference reference(shape);
        const std::string path = ::testing::TempDir() + "bezier_" + shape + ".json";
        ASSERT_EQ(runTool("export " + meshPath(shape) + levelArgument(shape) + " --bezier " + path), 0);
        const test::Json json = test::parseJson(readFile(path));
        const test::Json& patches = json["patches"];
        ASSERT_EQ(static_cast<int>(patches.size()), reference.table->GetNumPatches());
        std::mt19937 random(11);
        double worst = 0;
        for (int p = 0; p < reference.table->GetNumPatches(); ++p) {
            const test::Json& entry = patches[p];
            const far::PatchTable::Patch& patch = reference.table->GetPatch(p);
            ASSERT_EQ(entry["kind"].string, far::patchKindName(patch.kind));
            ASSERT_EQ(entry["face"].number, patch.param.GetFaceId());
            std::vector<Eigen::Vector3d> cv;
            for (const test::Json& point : entry["cv"].array)
                cv.emplace_back(point[0].number, point[1].number, point[2].number);
            for (int sample = 0; sample < 3; ++sample) {
                const auto [u, v] = reference.randomPoint(p, random);
                const double s = (u - entry["u0"].number) / entry["size"].number;
                const double t = (v - entry["v0"].number) / entry["size"].number;
                Eigen::Vector3d got = Eigen::Vector3d::Zero();
                if (patch.kind == far::PatchKind::Gregory) {
                    ASSERT_EQ(entry["degree"].type, test::Json::Type::Null);
                    ASSERT_EQ(cv.size(), 20u);
                    double w[20];
                    osdg2_export::gregoryBasis(s, t, w);
                    for (int k = 0; k < 20; ++k) got += w[k] * cv[k];
                } else {
                    const int du = static_cast<int>(entry["degree"][0].number);
                    const int dv = static_cast<int>(entry["degree"][1].number);
                    ASSERT_EQ(du, patch.degree);
                    ASSERT_EQ(cv.size(), static_cast<std::size_t>((du + 1) * (dv + 1)));
                    got = stencil::evaluateBezierPatch(cv, du, dv, s, t).position;
                }
                const Eigen::Vector3d expected = osd::evaluate(*reference.table, reference.points, p, u, v).position;
                worst = std::max(worst, (got - expected).norm());
            }
        }
        EXPECT_LE(worst, 1e-12 * reference.scale) << "worst position error " << worst;
        std::printf("%s bezier: worst position error %.3g (bounding box %.3g)\n", shape.c_str(), worst,
                    reference.scale);
    }
}

TEST(ExportTable, RegularToBezierReproducesBoundaryPatches) {
    const Reference reference("catmark_edgecorner");
    int boundary = 0;
    for (int p = 0; p < reference.table->GetNumPatches(); ++p) {
        const far::PatchTable::Patch& patch = reference.table->GetPatch(p);
        if (patch.kind != far::PatchKind::Regular) continue;
        boundary += patch.param.GetBoundary() != 0;
        const Eigen::Matrix<double, 16, 16> bezier = far::regularToBezier(*reference.table, p);
        std::vector<Eigen::Vector3d> cv(16, Eigen::Vector3d::Zero());
        const int* indices = reference.table->GetPatchControlPoints() + patch.firstControlPoint;
        for (int b = 0; b < 16; ++b)
            for (int k = 0; k < 16; ++k) cv[b] += bezier(b, k) * reference.points[indices[k]];
        const far::PtexRange range = far::ptexRange(patch.param);
        for (double s : {0.0, 0.3, 1.0})
            for (double t : {0.0, 0.7, 1.0}) {
                const auto expected = osd::evaluate(*reference.table, reference.points, p, range.u0 + s * range.size,
                                                    range.v0 + t * range.size);
                const auto got = stencil::evaluateBezierPatch(cv, 3, 3, s, t);
                EXPECT_LE((got.position - expected.position).norm(), 1e-12 * reference.scale);
                // Derivatives in the patch's own (s, t) are the ptex ones times the sub-range size.
                EXPECT_LE((got.du - range.size * expected.du).norm(), 1e-10 * reference.scale);
                EXPECT_LE((got.dv - range.size * expected.dv).norm(), 1e-10 * reference.scale);
            }
    }
    EXPECT_GT(boundary, 0) << "catmark_edgecorner should have boundary patches";
}

TEST(ExportReader, RejectsMalformedFiles) {
    EXPECT_THROW(osdg2_export::readBinary("OSDG2STN"), std::runtime_error);
    EXPECT_THROW(osdg2_export::readBinary("NOTMAGIC\x01\0\0\0"), std::runtime_error);
    EXPECT_THROW(osdg2_export::readJson("{\"format\": \"osdg2-stencils\", \"version\": 1"), std::runtime_error);
    EXPECT_THROW(osdg2_export::readJson("{\"version\": 1}"), std::runtime_error);
    EXPECT_THROW(osdg2_export::readJson("{\"format\": \"osdg2-stencils\", \"version\": 1, \"base_vertices\": 1, "
                                        "\"stencils\": {\"sizes\": [1], \"offsets\": [0], \"indices\": [3], "
                                        "\"weights\": [1]}, \"patches\": []}"),
                 std::runtime_error);
}

}  // namespace
