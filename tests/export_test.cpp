// `osdg2 export` (format version 2): both stencil formats read back with the
// stand-alone reader (tools/export_reader) reproduce osd::evaluate on every
// patch kind (positions, derivatives, normals, curvature; Gregory
// derivatives against finite differences), in double and in float (car.bin
// within its size aim); the patch map finds every patch; UVs reproduce
// OpenSubdiv's own face-varying evaluation (Bfr); the reader rejects
// malformed files with one clear line. The Bezier JSON's patches evaluate to
// the same surface (boundary patches too).
#include "built.h"
#include "json.h"
#include "run_tool.h"
#include "watertight.h"

#include "osdg2/far/export_table.h"
#include "osdg2/far/face_varying.h"
#include "osdg2/far/mesh.h"
#include "osdg2/osd/cpu_evaluator.h"
#include "osdg2/stencil/bernstein.h"

#include "../tools/export_reader/osdg2_export_reader.h"

#include <opensubdiv/bfr/refinerSurfaceFactory.h>
#include <opensubdiv/bfr/surface.h>
#include <opensubdiv/far/ptexIndices.h>

#include <gtest/gtest.h>

#include "osdg2/osd/tessellation.h"

#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <random>
#include <sstream>

namespace {

using namespace osdg2;
using test::runTool;

using test::meshPath;

std::string readFile(const std::string& path) {
    std::ifstream in(path, std::ios::binary);
    std::stringstream text;
    text << in.rdbuf();
    return text.str();
}

Eigen::Vector3d vec(const osdg2_export::Vec3<double>& v) { return Eigen::Vector3d(v.x, v.y, v.z); }

// The car at isolation level 2, where its semi-sharp creases leave Gregory
// end caps (all three patch kinds in the exports) and where issue 17 measured
// car.bin; at its creases' depth (6) it has eleven times the patches.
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
    test::Built built;
    std::vector<Eigen::Vector3d> points;
    std::vector<double> base;  // xyz interleaved
    double scale = 1;          // bounding box diagonal of the cage

    explicit Reference(const std::string& shape) : built(test::build(test::shape(shape), optionsFor(shape))) {
        points = osd::controlPoints(*built.table, built.mesh.positions);
        for (const auto& p : built.mesh.positions) base.insert(base.end(), {p.x(), p.y(), p.z()});
        scale = test::diagonalOf(built.mesh.positions);
    }
    const far::PatchTable& table() const { return *built.table; }
    // Random ptex (u, v) inside patch p's sub-range (corners now and then).
    std::pair<double, double> randomPoint(int p, std::mt19937& random) const {
        const far::PtexRange range = far::ptexRange(table().GetPatch(p).param);
        std::uniform_real_distribution<double> unit(0.0, 1.0);
        double s = unit(random), t = unit(random);
        if (random() % 8 == 0) s = std::round(s), t = std::round(t);
        return {range.u0 + s * range.size, range.v0 + t * range.size};
    }
};

osdg2_export::Table exportAndRead(const std::string& shape, const std::string& options, const std::string& extension) {
    const std::string path = ::testing::TempDir() + "export_" + shape + extension;
    const test::ToolRun run = runTool("export " + meshPath(shape) + levelArgument(shape) + " --stencils " + path + " " + options);
    EXPECT_EQ(run.exitCode, 0) << run.output;
    return osdg2_export::readFile(path);
}

// Largest errors of the reader against osd::evaluate: position against the
// diagonal, derivatives of each order against the largest of that order at
// the point, the normal absolutely, curvature against max(|k|, 1/D).
struct Worst {
    double position = 0, first = 0, second = 0, normal = 0, curvature = 0;
};

void compare(const Reference& reference, const osdg2_export::Table& table, const std::vector<double>& points,
             int p, double u, double v, Worst& worst, bool derivatives) {
    const osd::LimitSample expected = osd::evaluate(reference.table(), reference.points, p, u, v);
    const osdg2_export::Sample<double> got = table.evaluate(points, p, u, v);
    worst.position = std::max(worst.position, (vec(got.position) - expected.position).norm() / reference.scale);
    if (!derivatives) return;
    // osd scales by 2^depth, the export by 1/size: the same on quads, twice on sub-faces of non-quads.
    const OpenSubdiv::Far::PatchParam param = reference.table().GetPatch(p).param;
    const double ratio = std::ldexp(1.0, param.GetDepth()) * far::ptexRange(param).size;
    const double first = std::max(expected.du.norm(), expected.dv.norm());
    worst.first = std::max(worst.first, std::max((ratio * vec(got.du) - expected.du).norm(),
                                                 (ratio * vec(got.dv) - expected.dv).norm()) / first);
    const double second = std::max({expected.duu.norm(), expected.duv.norm(), expected.dvv.norm(),
                                    first * first / reference.scale});
    worst.second = std::max(worst.second, std::max({(ratio * ratio * vec(got.duu) - expected.duu).norm(),
                                                    (ratio * ratio * vec(got.duv) - expected.duv).norm(),
                                                    (ratio * ratio * vec(got.dvv) - expected.dvv).norm()}) / second);
    const osd::Curvature c = osd::curvatureOf(expected);
    worst.normal = std::max(worst.normal, (vec(got.normal) - c.normal).norm());
    const double k = std::max({std::abs(c.kMax), std::abs(c.kMin), 1.0 / reference.scale});
    worst.curvature = std::max({worst.curvature, std::abs(got.mean - c.mean) / k, std::abs(got.gaussian - c.gaussian) / (k * k)});
}

// Every patch at 3 random points: positions of every kind, derivatives,
// normals and curvature of regular and biseptic patches (osdg2 and
// OpenSubdiv evaluate Gregory derivatives approximately; their true
// derivatives are checked against finite differences below).
Worst compareEverywhere(const Reference& reference, const osdg2_export::Table& table) {
    const std::vector<double> points = table.controlPoints(reference.base);
    std::mt19937 random(7);
    Worst worst;
    for (int p = 0; p < reference.table().GetNumPatchesTotal(); ++p) {
        const bool derivatives = reference.table().GetPatch(p).kind != far::PatchKind::Gregory;
        for (int sample = 0; sample < 3; ++sample) {
            const auto [u, v] = reference.randomPoint(p, random);
            compare(reference, table, points, p, u, v, worst, derivatives);
        }
    }
    return worst;
}

const char* const kStencilShapes[] = {"catmark_cube", "catmark_car", "catmark_pole8", "catmark_edgecorner",
                                      "catmark_nonquads"};

TEST(ExportCommand, StencilFilesReadBackToTheSameSurface) {
    for (const std::string shape : kStencilShapes) {
        const Reference reference(shape);
        for (const auto& [extension, options] : {std::pair<std::string, std::string>(".json", ""),
                                                 std::pair<std::string, std::string>(".bin", "--precision double")}) {
            SCOPED_TRACE(shape + extension + " " + options);
            const osdg2_export::Table table = exportAndRead(shape, options, extension);
            ASSERT_TRUE(table.doublePrecision);
            ASSERT_EQ(static_cast<int>(table.patches.size()), reference.table().GetNumPatchesTotal());
            EXPECT_EQ(table.numBaseVertices, static_cast<int>(reference.built.mesh.positions.size()));
            for (int p = 0; p < reference.table().GetNumPatchesTotal(); ++p) {
                const far::PatchTable::Patch& patch = reference.table().GetPatch(p);
                ASSERT_EQ(static_cast<int>(table.patches[p].kind), static_cast<int>(patch.kind));
                ASSERT_EQ(table.patches[p].face, patch.param.GetFaceId());
                ASSERT_EQ(table.patches[p].transition, patch.param.GetTransition());
            }
            const Worst worst = compareEverywhere(reference, table);
            std::printf("%s%s: position %.2g, 1st %.2g, 2nd %.2g, normal %.2g, curvature %.2g\n", shape.c_str(),
                        extension.c_str(), worst.position, worst.first, worst.second, worst.normal, worst.curvature);
            EXPECT_LE(worst.position, 1e-12);
            EXPECT_LE(worst.first, 1e-9);
            EXPECT_LE(worst.second, 1e-8);
            EXPECT_LE(worst.normal, 1e-9);
            EXPECT_LE(worst.curvature, 1e-7);
        }
    }
}

// The default binary form: float weights, shared points, car.bin <= 8 MB,
// the surface within 1e-6 of the bounding box.
TEST(ExportCommand, FloatBinaryIsCompactAndKeepsTheSurface) {
    for (const std::string shape : {"catmark_car", "catmark_bishop", "catmark_helmet"}) {
        SCOPED_TRACE(shape);
        const Reference reference(shape);
        const std::string path = ::testing::TempDir() + "export_" + shape + "_float.bin";
        ASSERT_EQ(runTool("export " + meshPath(shape) + levelArgument(shape) + " --stencils " + path).exitCode, 0);
        const osdg2_export::Table table = osdg2_export::readFile(path);
        EXPECT_FALSE(table.doublePrecision);
        // Shared: the table's own points (fewer than 16, 64 or 20 per patch).
        std::size_t perPatch = 0;
        for (const osdg2_export::Patch& patch : table.patches) perPatch += static_cast<std::size_t>(patch.numControlPoints);
        EXPECT_LT(static_cast<std::size_t>(table.numControlPoints()), perPatch / 2);
        EXPECT_LE(table.numControlPoints(), reference.table().GetNumControlPoints());
        const Worst worst = compareEverywhere(reference, table);
        const auto bytes = std::filesystem::file_size(path);
        std::printf("%s.bin (float): %llu bytes, %d control points (%zu per-patch references), position %.2g, 1st %.2g, "
                    "normal %.2g\n", shape.c_str(), static_cast<unsigned long long>(bytes), table.numControlPoints(),
                    perPatch, worst.position, worst.first, worst.normal);
        EXPECT_LE(worst.position, 1e-6);
        if (shape == "catmark_car") {
            EXPECT_LE(bytes, 8000000u);
        }
    }
}

TEST(ExportCommand, PrecisionArgument) {
    const std::string cube = meshPath("catmark_cube"), out = ::testing::TempDir() + "precision.bin";
    const test::ToolRun bad = runTool("export " + cube + " --stencils " + out + " --precision half");
    EXPECT_EQ(bad.exitCode, 2);
    EXPECT_NE(bad.output.find("--precision: unknown precision 'half'"), std::string::npos) << bad.output;
    EXPECT_EQ(runTool("export " + cube + " --bezier " + out + ".json --precision float").exitCode, 2);
    ASSERT_EQ(runTool("export " + cube + " --stencils " + out + " --precision double").exitCode, 0);
    EXPECT_TRUE(osdg2_export::readFile(out).doublePrecision);
    ASSERT_EQ(runTool("export " + cube + " --stencils " + out + ".json --precision float").exitCode, 0);
    EXPECT_FALSE(osdg2_export::readFile(out + ".json").doublePrecision);
}

TEST(ExportCommand, GregoryDerivativesAreTheTrueOnes) {
    // Central differences of the reader's own positions (h = 1e-4 of the
    // patch): the true derivatives agree to O(h^2); OpenSubdiv's
    // approximation (the blends held fixed) is the negative control.
    const Reference reference("catmark_car");
    const osdg2_export::Table table = exportAndRead("catmark_car", "--precision double", ".bin");
    const std::vector<double> points = table.controlPoints(reference.base);
    std::mt19937 random(5);
    std::uniform_real_distribution<double> unit(0.1, 0.9);
    double worstTrue = 0, worstApproximate = 0, worstSecond = 0;
    int gregory = 0;
    for (int p = 0; p < static_cast<int>(table.patches.size()); ++p) {
        if (table.patches[p].kind != osdg2_export::Kind::Gregory) continue;
        ++gregory;
        const double size = table.patches[p].size(), h = 1e-4 * size;
        for (int sample = 0; sample < 4; ++sample) {
            const double u = table.patches[p].u0() + unit(random) * size, v = table.patches[p].v0() + unit(random) * size;
            const auto at = [&](double du, double dv) { return table.evaluate(points, p, u + du, v + dv); };
            const osdg2_export::Sample<double> s = at(0, 0);
            const Eigen::Vector3d du = (vec(at(h, 0).position) - vec(at(-h, 0).position)) / (2 * h);
            const Eigen::Vector3d dv = (vec(at(0, h).position) - vec(at(0, -h).position)) / (2 * h);
            const Eigen::Vector3d duu = (vec(at(h, 0).du) - vec(at(-h, 0).du)) / (2 * h);
            const Eigen::Vector3d duv = (vec(at(0, h).du) - vec(at(0, -h).du)) / (2 * h);
            const double magnitude = std::max(du.norm(), dv.norm());
            worstTrue = std::max({worstTrue, (vec(s.du) - du).norm() / magnitude, (vec(s.dv) - dv).norm() / magnitude});
            worstSecond = std::max({worstSecond, (vec(s.duu) - duu).norm() / std::max(duu.norm(), duv.norm()),
                                    (vec(s.duv) - duv).norm() / std::max(duu.norm(), duv.norm())});
            const osd::LimitSample approximate = osd::evaluate(reference.table(), reference.points, p, u, v);
            worstApproximate = std::max(worstApproximate, (approximate.du - du).norm() / magnitude);
        }
    }
    std::printf("car Gregory patches: %d; true derivatives against differences %.2g (second %.2g), OpenSubdiv's "
                "approximation %.2g\n", gregory, worstTrue, worstSecond, worstApproximate);
    ASSERT_GT(gregory, 0);
    EXPECT_LE(worstTrue, 1e-6);
    EXPECT_LE(worstSecond, 1e-5);
    EXPECT_GT(worstApproximate, 1e-3);
}

// The reader's patch map finds, for every point, the patch whose ptex
// sub-range holds it, and the same square as OpenSubdiv's Far::PatchMap on
// the table exported. The negative control: the same checks reject the
// neighbouring patch index, so a map that is off by one fails them.
TEST(ExportReader, PatchMapFindsEveryPatch) {
    const osdg2_export::Table table = exportAndRead("catmark_nonquads", "", ".bin");
    const Reference reference("catmark_nonquads");
    const far::PatchMap farMap(reference.table());
    const int count = static_cast<int>(table.patches.size());
    ASSERT_EQ(count, reference.table().GetNumPatchesTotal());
    const auto holds = [&](int q, int face, double u, double v) {
        if (q < 0 || q >= count) return false;
        const osdg2_export::Patch& patch = table.patches[q];
        return patch.face == face && u >= patch.u0() && u <= patch.u0() + patch.size() && v >= patch.v0() &&
               v <= patch.v0() + patch.size();
    };
    const auto sameSquareAsFar = [&](int q, int face, double u, double v) {
        const far::PatchMap::Handle* farPatch = farMap.FindPatch(face, u, v);
        if (q < 0 || q >= count || !farPatch) return false;
        const far::PtexRange range = far::ptexRange(reference.table().GetPatchParam(*farPatch));
        const osdg2_export::Patch& patch = table.patches[q];
        return patch.face == face && patch.u0() == range.u0 && patch.v0() == range.v0 && patch.size() == range.size;
    };
    std::mt19937 random(3);
    std::uniform_real_distribution<double> unit(0.001, 0.999);
    int wrongAccepted = 0, corners = 0;
    for (int p = 0; p < count; ++p) {
        const osdg2_export::Patch& patch = table.patches[p];
        for (int sample = 0; sample < 4; ++sample) {
            const double u = patch.u0() + unit(random) * patch.size(), v = patch.v0() + unit(random) * patch.size();
            const int found = table.findPatch(patch.face, u, v);
            ASSERT_EQ(found, p) << "face " << patch.face << " (" << u << ", " << v << ")";
            EXPECT_TRUE(holds(found, patch.face, u, v));
            EXPECT_TRUE(sameSquareAsFar(found, patch.face, u, v)) << p;
            wrongAccepted += holds((p + 1) % count, patch.face, u, v) || sameSquareAsFar((p + 1) % count, patch.face, u, v);
        }
        // A corner belongs to one of the patches that meet there.
        const int corner = table.findPatch(patch.face, patch.u0(), patch.v0());
        EXPECT_TRUE(holds(corner, patch.face, patch.u0(), patch.v0())) << p << " -> " << corner;
        corners += holds(corner, patch.face, patch.u0(), patch.v0());
    }
    EXPECT_EQ(corners, count);
    EXPECT_EQ(wrongAccepted, 0);
    EXPECT_EQ(table.findPatch(-1, 0.5, 0.5), -1);
    EXPECT_EQ(table.findPatch(static_cast<int>(table.ptexFaces.size()), 0.5, 0.5), -1);
    EXPECT_EQ(table.findPatch(0, 1.5, 0.5), -1);
}

TEST(ExportCommand, PtexFacesMapToBaseFacesAndCorners) {
    const test::Built built = test::build(test::shape("catmark_nonquads"));
    const osdg2_export::Table table = exportAndRead("catmark_nonquads", "", ".json");
    const auto refiner = far::createTopologyRefiner(built.mesh);
    const OpenSubdiv::Far::PtexIndices ptex(*refiner);
    ASSERT_EQ(static_cast<int>(table.ptexFaces.size()), ptex.GetNumFaces());
    int subFaces = 0;
    for (int face = 0; face < built.mesh.faceCount(); ++face) {
        const int corners = built.mesh.faceVertexCounts[face];
        for (int k = 0; k < (corners == 4 ? 1 : corners); ++k) {
            const osdg2_export::PtexFace& origin = table.ptexFaces[ptex.GetFaceId(face) + k];
            EXPECT_EQ(origin.baseFace, face);
            EXPECT_EQ(origin.corner, corners == 4 ? -1 : k);
            subFaces += corners != 4;
        }
    }
    EXPECT_GT(subFaces, 0) << "catmark_nonquads has non-quad faces";
}

// UVs of the export against OpenSubdiv's Bfr, which evaluates face-varying
// data on the base faces independently of any patch table.
TEST(ExportCommand, UvsReproduceOpenSubdivsFaceVaryingEvaluation) {
    for (const std::string shape : {"catmark_lefthanded", "catmark_car", "catmark_nonquads", "catmark_fvar_bound0"}) {
        SCOPED_TRACE(shape);
        const test::Built built = test::build(test::shape(shape), optionsFor(shape));
        ASSERT_FALSE(built.mesh.faceUvIndices.empty());
        const osdg2_export::Table table = exportAndRead(shape, "--precision double", ".bin");
        ASSERT_EQ(table.uvChannels.size(), 1u);
        const auto refiner = far::createTopologyRefiner(built.mesh);
        const OpenSubdiv::Bfr::RefinerSurfaceFactory<> factory(*refiner);
        std::vector<double> uvs;
        for (const Eigen::Vector2d& uv : built.mesh.uvs) uvs.insert(uvs.end(), {uv.x(), uv.y()});
        std::mt19937 random(9);
        std::uniform_real_distribution<double> unit(0.0, 1.0);
        double worst = 0, control = 0;
        for (int p = 0; p < static_cast<int>(table.patches.size()); ++p) {
            const osdg2_export::Patch& patch = table.patches[p];
            const osdg2_export::PtexFace origin = table.ptexFaces[patch.face];
            OpenSubdiv::Bfr::Surface<double> surface;
            ASSERT_TRUE(factory.InitFaceVaryingSurface(origin.baseFace, &surface, 0));
            std::vector<double> patchPoints(2 * static_cast<std::size_t>(surface.GetNumPatchPoints()));
            surface.PreparePatchPoints(uvs.data(), 2, patchPoints.data(), 2);
            for (int sample = 0; sample < 2; ++sample) {
                const double s = unit(random), t = unit(random);
                const double ptex[2] = {patch.u0() + s * patch.size(), patch.v0() + t * patch.size()};
                double faceUv[2] = {ptex[0], ptex[1]};
                if (origin.corner >= 0)
                    surface.GetParameterization().ConvertNormalizedSubFaceToCoord(origin.corner, ptex, faceUv);
                double expected[2];
                surface.Evaluate(faceUv, patchPoints.data(), 2, expected);
                const std::array<double, 2> got = table.evaluateUv(0, p, ptex[0], ptex[1]);
                worst = std::max(worst, std::hypot(got[0] - expected[0], got[1] - expected[1]));
                // Negative control: the patch evaluated with its parameters swapped.
                const std::array<double, 2> swapped =
                    table.evaluateUv(0, p, patch.u0() + t * patch.size(), patch.v0() + s * patch.size());
                control = std::max(control, std::hypot(swapped[0] - expected[0], swapped[1] - expected[1]));
            }
        }
        std::printf("%s: UV error against Bfr %.2g (swapped parameters: %.2g)\n", shape.c_str(), worst, control);
        EXPECT_LE(worst, 1e-12);
        EXPECT_GT(control, 1e-3);
    }
}

TEST(ExportCommand, SmoothFaceVaryingInterpolationIsNotExported) {
    // catmark_cubes_infsharp asks for smooth UVs (facevaryinginterpolateboundary 1).
    const std::string path = ::testing::TempDir() + "export_cubes_infsharp.bin";
    const test::ToolRun run = runTool("export " + meshPath("catmark_cubes_infsharp") + " --stencils " + path);
    ASSERT_EQ(run.exitCode, 0) << run.output;
    EXPECT_NE(run.output.find("texture coordinates not exported"), std::string::npos) << run.output;
    EXPECT_TRUE(osdg2_export::readFile(path).uvChannels.empty());
}

TEST(ExportCommand, BezierJsonEvaluatesToTheSameSurface) {
    // edgecorner and cube_creases1: boundary and crease patches (boundary masks).
    for (const std::string shape :
         {"catmark_cube", "catmark_car", "catmark_pole8", "catmark_edgecorner", "catmark_cube_creases1"}) {
        SCOPED_TRACE(shape);
        const Reference reference(shape);
        const std::string path = ::testing::TempDir() + "bezier_" + shape + ".json";
        ASSERT_EQ(runTool("export " + meshPath(shape) + levelArgument(shape) + " --bezier " + path).exitCode, 0);
        const test::Json json = test::parseJson(readFile(path));
        const test::Json& patches = json["patches"];
        ASSERT_EQ(static_cast<int>(patches.size()), reference.table().GetNumPatchesTotal());
        std::mt19937 random(11);
        double worst = 0;
        for (int p = 0; p < reference.table().GetNumPatchesTotal(); ++p) {
            const test::Json& entry = patches[p];
            const far::PatchTable::Patch& patch = reference.table().GetPatch(p);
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
                const Eigen::Vector3d expected = osd::evaluate(reference.table(), reference.points, p, u, v).position;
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
    for (int p = 0; p < reference.table().GetNumPatchesTotal(); ++p) {
        const far::PatchTable::Patch& patch = reference.table().GetPatch(p);
        if (patch.kind != far::PatchKind::Regular) continue;
        boundary += patch.param.GetBoundary() != 0;
        const Eigen::Matrix<double, 16, 16> bezier = far::regularToBezier(reference.table(), p);
        std::vector<Eigen::Vector3d> cv(16, Eigen::Vector3d::Zero());
        const int* indices = reference.table().GetPatchControlPoints() + patch.firstControlPoint;
        for (int b = 0; b < 16; ++b)
            for (int k = 0; k < 16; ++k) cv[b] += bezier(b, k) * reference.points[indices[k]];
        const far::PtexRange range = far::ptexRange(patch.param);
        for (double s : {0.0, 0.3, 1.0})
            for (double t : {0.0, 0.7, 1.0}) {
                const auto expected = osd::evaluate(reference.table(), reference.points, p, range.u0 + s * range.size,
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

// The reference tessellation rule of the reader (the shaders' rule, and the
// engine host's): on closed shapes with T-junctions, welded, every edge is
// shared by two consistently oriented triangles; without the transition
// flags (the plain grid) there are cracks.
TEST(ExportReader, ReferenceTessellationIsWatertight) {
    for (const std::string shape : {"catmark_pyramid", "catmark_toroidal_tet", "catmark_lefthanded"}) {
        const Reference reference(shape);
        const osdg2_export::Table table = exportAndRead(shape, "", ".bin");
        const std::vector<double> points = table.controlPoints(reference.base);
        for (const int samples : {2, 3, 5})
            for (const bool ignore : {false, true}) {
                const int vertexSlots = osdg2_export::tessellationVertexCount(samples);
                std::vector<Eigen::Vector3d> positions;
                std::vector<std::uint32_t> indices;
                for (int p = 0; p < static_cast<int>(table.patches.size()); ++p) {
                    for (int slot = 0; slot < vertexSlots; ++slot) {
                        const std::array<float, 2> st = osdg2_export::tessellationVertex(samples, slot);
                        positions.push_back(vec(table.evaluateLocal<double>(points, p, st[0], st[1]).position));
                    }
                    const unsigned transition = ignore ? 0u : static_cast<unsigned>(table.patches[p].transition);
                    for (int slot = 0; slot < osdg2_export::tessellationTriangleCount(samples); ++slot) {
                        const auto triangle = osdg2_export::tessellationTriangle(samples, transition, slot);
                        if (triangle[0] == triangle[1] && triangle[1] == triangle[2]) continue;  // unused slot
                        for (std::uint32_t corner : triangle) indices.push_back(static_cast<std::uint32_t>(p * vertexSlots) + corner);
                    }
                }
                const test::EdgeReport report = test::checkEdges(positions, indices, 1e-6 * reference.scale);
                SCOPED_TRACE(shape + " N = " + std::to_string(samples) + (ignore ? " plain grid" : ""));
                if (ignore) {
                    EXPECT_GT(report.open, 0);
                } else {
                    EXPECT_TRUE(report.closedManifold()) << report.open << " open, " << report.overShared << " over-shared";
                    EXPECT_EQ(report.misoriented, 0);
                }
            }
    }
}

// examples/engine_host (the reader alone, the shaders' code path on the CPU)
// writes osdg2's own tessellation: the vertices of osd::tessellationPattern
// in its order, evaluated to float rounding of the model, and the same
// triangles per patch; on a closed shape watertight.
TEST(EngineHost, WritesOsdg2sTessellation) {
    for (const std::string shape : {"catmark_car", "catmark_pyramid"}) {
        SCOPED_TRACE(shape);
        const Reference reference(shape);
        const std::string table = ::testing::TempDir() + "host_" + shape + ".bin", out = ::testing::TempDir() + "host_" + shape + ".obj";
        ASSERT_EQ(runTool("export " + meshPath(shape) + levelArgument(shape) + " --stencils " + table).exitCode, 0);
        constexpr int kSamples = 4;
        const test::ToolRun run = test::runCommand(std::string(OSDG2_ENGINE_HOST) + " " + table + " " + meshPath(shape) + " " +
                                                            std::to_string(kSamples) + " " + out);
        ASSERT_EQ(run.exitCode, 0) << run.output;
        std::vector<Eigen::Vector3d> positions;
        std::vector<std::uint32_t> indices;
        std::ifstream in(out);
        std::string line;
        while (std::getline(in, line)) {
            std::istringstream fields(line);
            std::string keyword;
            fields >> keyword;
            if (keyword == "v") {
                double x, y, z;
                fields >> x >> y >> z;
                positions.emplace_back(x, y, z);
            } else if (keyword == "f") {
                std::string corner;
                while (fields >> corner) indices.push_back(static_cast<std::uint32_t>(std::stoul(corner)) - 1);
            }
        }
        const osd::CpuTessellation cpu = osd::tessellate(reference.table(), reference.built.mesh.positions, kSamples);
        ASSERT_EQ(positions.size(), cpu.vertices.size());
        double worst = 0;
        for (std::size_t k = 0; k < positions.size(); ++k)
            worst = std::max(worst, (positions[k] - cpu.vertices[k].position).norm() / reference.scale);
        std::printf("%s: engine host N = %d: %zu vertices, %zu triangles, position against osd::tessellate %.2g\n",
                    shape.c_str(), kSamples, positions.size(), indices.size() / 3, worst);
        EXPECT_LE(worst, 1e-6);
        // The same triangles (each rotated to start at its smallest index).
        const auto canonical = [](std::vector<std::uint32_t> list) {
            std::vector<std::array<std::uint32_t, 3>> triangles;
            for (std::size_t t = 0; t + 2 < list.size(); t += 3) {
                std::array<std::uint32_t, 3> tri = {list[t], list[t + 1], list[t + 2]};
                std::rotate(tri.begin(), std::min_element(tri.begin(), tri.end()), tri.end());
                triangles.push_back(tri);
            }
            std::sort(triangles.begin(), triangles.end());
            return triangles;
        };
        EXPECT_EQ(canonical(indices), canonical(cpu.pattern->indices));
        if (shape == "catmark_pyramid") {
            const test::EdgeReport report = test::checkEdges(positions, indices, 1e-6 * reference.scale);
            EXPECT_TRUE(report.closedManifold());
        }
    }
    EXPECT_EQ(test::runCommand(std::string(OSDG2_ENGINE_HOST) + " x.bin y.obj 1 out.obj").exitCode, 2);
    EXPECT_EQ(test::runCommand(std::string(OSDG2_ENGINE_HOST) + " /no/such.bin " + meshPath("catmark_cube") + " 3 " +
                                     ::testing::TempDir() + "never.obj").exitCode, 1);
}

// === Malformed files: one clear line each (std::runtime_error), never a crash.

std::string errorOf(const std::string& bytes) {
    try {
        osdg2_export::readBuffer(bytes);
    } catch (const std::runtime_error& error) {
        return error.what();
    }
    return "";
}

// A small valid binary file to corrupt.
std::string cubeBinary() {
    static const std::string bytes = [] {
        const std::string path = ::testing::TempDir() + "export_cube_small.bin";
        EXPECT_EQ(runTool("export " + meshPath("catmark_cube") + " --stencils " + path).exitCode, 0);
        return readFile(path);
    }();
    return bytes;
}

void setU32(std::string& bytes, std::size_t offset, std::uint32_t value) {
    for (int b = 0; b < 4; ++b) bytes[offset + b] = static_cast<char>((value >> (8 * b)) & 0xffu);
}

TEST(ExportReader, RejectsMalformedFiles) {
    const std::string good = cubeBinary();
    ASSERT_EQ(errorOf(good), "");
    EXPECT_EQ(errorOf("OSDG2STN"), "osdg2_export: binary: file is truncated");
    EXPECT_NE(errorOf("NOTMAGIC\x02\0\0\0").find("JSON"), std::string::npos);
    // Version 1 files (and any other) say which version this reader reads.
    std::string old = good;
    setU32(old, 8, 1);
    EXPECT_EQ(errorOf(old), "osdg2_export: binary: unsupported format version 1 (this reader reads version 2; "
                            "export the file again with this osdg2)");
    EXPECT_NE(errorOf("{\"format\": \"osdg2-stencils\", \"version\": 1}").find("unsupported format version 1"),
              std::string::npos);
    // Counts that claim more than the file holds, up to 2^32 - 1: checked
    // before allocating (the base vertex count, at 16, bounds indices only).
    for (std::size_t field = 16; field < 44; field += 4) {
        std::string huge = good;
        setU32(huge, field, 0xffffffffu);
        EXPECT_NE(errorOf(huge), "") << "field at " << field;
        if (field == 16) continue;
        setU32(huge, field, 0x7fffffffu);
        EXPECT_NE(errorOf(huge), "") << "field at " << field;
    }
    EXPECT_EQ(errorOf(good.substr(0, good.size() - 1)), "osdg2_export: binary: file is truncated");
    EXPECT_EQ(errorOf(good + "x"), "osdg2_export: binary: trailing bytes");
    std::string flags = good;
    setU32(flags, 12, 2);
    EXPECT_EQ(errorOf(flags), "osdg2_export: binary: unknown flags");
    // JSON: structure, numbers, nesting.
    EXPECT_NE(errorOf("{\"format\": \"osdg2-stencils\", \"version\": 2"), "");
    EXPECT_EQ(errorOf("{\"version\": 2}"), "osdg2_export: JSON: no \"format\": \"osdg2-stencils\"");
    EXPECT_NE(errorOf("{\"format\": \"osdg2-stencils\", \"version\": 2, \"base_vertices\": 1, \"control_points\": 1, "
                      "\"stencils\": {\"sizes\": [1], \"indices\": [3], \"weights\": [1]}, \"patches\": []}")
                  .find("outside the base vertices"),
              std::string::npos);
    EXPECT_NE(errorOf("{\"x\": " + std::string(100000, '[')).find("nested too deeply"), std::string::npos);
    EXPECT_NE(errorOf("{\"format\": \"osdg2-stencils\", \"version\": 2, \"base_vertices\": 1e300}"), "");
}

// The fuzzer's seed corpus and every input that once broke the reader
// (tests/fuzz): each reads or throws std::runtime_error (under ASan and
// UBSan in the sanitizer build).
TEST(ExportReader, FuzzCorpusAndRegressionsReadOrFailCleanly) {
    int files = 0, read = 0;
    for (const char* folder : {"/corpus/export_reader", "/regressions/export_reader"})
        for (const auto& entry : std::filesystem::directory_iterator(std::string(OSDG2_FUZZ_DIR) + folder)) {
            ++files;
            SCOPED_TRACE(entry.path().string());
            try {
                const osdg2_export::Table table = osdg2_export::readBuffer(readFile(entry.path().string()));
                ++read;
                for (int p = 0; p < static_cast<int>(table.patches.size()); ++p)
                    EXPECT_EQ(table.findPatch(table.patches[p].face, table.patches[p].u0() + 0.5 * table.patches[p].size(),
                                              table.patches[p].v0() + 0.5 * table.patches[p].size()), p);
            } catch (const std::runtime_error& error) {
                EXPECT_EQ(std::string(error.what()).find('\n'), std::string::npos);
            }
        }
    EXPECT_GT(files, 10);
    EXPECT_GT(read, 5);
}

TEST(ExportReader, RejectsInconsistentTables) {
    // Two patches on the same square of a face, a patch outside its level,
    // a control point index past the table: JSON built by hand.
    const std::string head =
        "{\"format\": \"osdg2-stencils\", \"version\": 2, \"base_vertices\": 1, \"control_points\": 1, "
        "\"stencils\": {\"sizes\": [1], \"indices\": [0], \"weights\": [1]}, \"ptex_faces\": [[0,-1]], \"patches\": [";
    const std::string cv = "\"cv\": [0,0,0,0,0,0,0,0,0,0,0,0,0,0,0,0]";
    const std::string patch = "{\"kind\": \"regular\", \"face\": 0, \"level\": 1, \"u_index\": 1, \"v_index\": 0, " + cv + "}";
    EXPECT_EQ(errorOf(head + patch + "]}"), "");
    EXPECT_NE(errorOf(head + patch + "," + patch + "]}").find("overlaps"), std::string::npos);
    EXPECT_NE(errorOf(head + "{\"kind\": \"regular\", \"face\": 0, \"level\": 1, \"u_index\": 2, " + cv + "}]}")
                  .find("outside its level"),
              std::string::npos);
    EXPECT_NE(errorOf(head + "{\"kind\": \"regular\", \"face\": 1, " + cv + "}]}").find("ptex face 1 out of range"),
              std::string::npos);
    EXPECT_NE(errorOf(head + "{\"kind\": \"biseptic\", \"face\": 0, " + cv + "}]}").find("control point list"),
              std::string::npos);
    EXPECT_NE(errorOf(head + "{\"kind\": \"regular\", \"face\": 0, \"cv\": [0,0,0,0,0,0,0,0,0,0,0,0,0,0,0,1]}]}")
                  .find("out of range"),
              std::string::npos);
}

}  // namespace
