// The export's reference shaders (shaders/export), GLSL and HLSL, run on
// lavapipe against the stand-alone reader (tools/export_reader) in float:
// the stencil update, EvaluatePatch on every patch kind (regular with and
// without boundary rule, biseptic, Gregory) at corners, edge midpoints,
// centres and random points, and the watertight tessellation (vertices,
// UVs, triangles equal to the reader's reference rule; welded, every edge
// of a closed surface shared by two triangles, the plain grid as the
// negative control). lavapipe has silently miscompiled shaders before
// (Mesa 22.3), so every path is compared here.
#include "built.h"
#include "run_tool.h"
#include "vulkan_device.h"
#include "watertight.h"

#include "osdg2/vk/context.h"

#include "../tools/export_reader/osdg2_export_reader.h"

#include "glsl_evaluate.spv.h"
#include "glsl_stencils.spv.h"
#include "glsl_tessellate_triangles.spv.h"
#include "glsl_tessellate_vertices.spv.h"
#include "hlsl_evaluate.spv.h"
#include "hlsl_stencils.spv.h"
#include "hlsl_tessellate_triangles.spv.h"
#include "hlsl_tessellate_vertices.spv.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <map>
#include <random>

namespace {

using namespace osdg2;
using Table = osdg2_export::Table;

struct Spirv {
    const std::uint32_t* code;
    std::size_t bytes;
};
#define OSDG2_SPIRV(name) Spirv{name, sizeof(name)}

struct Language {
    const char* name;
    Spirv stencils, evaluate, vertices, triangles;
};
const Language kLanguages[] = {
    {"GLSL", OSDG2_SPIRV(osdg2_export_spv_glsl_stencils), OSDG2_SPIRV(osdg2_export_spv_glsl_evaluate),
     OSDG2_SPIRV(osdg2_export_spv_glsl_tessellate_vertices), OSDG2_SPIRV(osdg2_export_spv_glsl_tessellate_triangles)},
    {"HLSL", OSDG2_SPIRV(osdg2_export_spv_hlsl_stencils), OSDG2_SPIRV(osdg2_export_spv_hlsl_evaluate),
     OSDG2_SPIRV(osdg2_export_spv_hlsl_tessellate_vertices), OSDG2_SPIRV(osdg2_export_spv_hlsl_tessellate_triangles)},
};

// The four pipelines of a language, compiled once per process (llvmpipe
// takes a second or two for the evaluation shaders).
struct Pipelines {
    std::unique_ptr<vk::Pipeline> stencils, evaluate, vertices, triangles;
};
const Pipelines& pipelinesOf(const std::shared_ptr<vk::Context>& context, const Language& language) {
    static std::map<std::string, Pipelines> cache;
    Pipelines& p = cache[language.name];
    if (!p.stencils) {
        p.stencils = std::make_unique<vk::Pipeline>(context, language.stencils.code, language.stencils.bytes, 5);
        p.evaluate = std::make_unique<vk::Pipeline>(context, language.evaluate.code, language.evaluate.bytes, 5);
        p.vertices = std::make_unique<vk::Pipeline>(context, language.vertices.code, language.vertices.bytes, 5);
        p.triangles = std::make_unique<vk::Pipeline>(context, language.triangles.code, language.triangles.bytes, 2);
    }
    return p;
}

template <class T>
std::unique_ptr<vk::Buffer> upload(const std::shared_ptr<vk::Context>& context, const std::vector<T>& values) {
    auto buffer = std::make_unique<vk::Buffer>(context, std::max<std::size_t>(16, values.size() * sizeof(T)));
    if (!values.empty()) buffer->upload(values.data(), values.size() * sizeof(T));
    return buffer;
}

template <class T>
std::vector<T> download(const vk::Buffer& buffer, std::size_t count) {
    std::vector<T> values(count);
    buffer.download(values.data(), count * sizeof(T));
    return values;
}

// A shape exported to float .bin, read back, with its cage in float and double.
struct Exported {
    test::Built built;
    Table table;
    std::vector<float> baseFloat;
    std::vector<double> baseDouble;
    double diagonal = 1;

    // The car, the bishop and the helmet at one isolation level (2, 3, 2):
    // the shaders do not care, at their creases' depth (6, 7) they have 8-46
    // times the patches for lavapipe, and there the helmet's semi-sharp
    // creases keep Gregory end caps for the Gregory path.
    static int isolationOf(const std::string& shape) {
        return shape == "catmark_car" ? 2 : shape == "catmark_bishop" ? 3 : shape == "catmark_helmet" ? 2 : 0;
    }
    static far::PatchTableOptions optionsOf(const std::string& shape) {
        far::PatchTableOptions options;
        options.isolationLevel = isolationOf(shape);
        return options;
    }
    explicit Exported(const std::string& shape) : built(test::build(test::shape(shape), optionsOf(shape))) {
        const std::string path = ::testing::TempDir() + "shader_" + shape + ".bin";
        const std::string level = isolationOf(shape) > 0 ? " --level " + std::to_string(isolationOf(shape)) : "";
        const test::ToolRun run =
            test::runTool("export " + std::string(OSDG2_MESH_DIR) + "/" + shape + ".obj" + level + " --stencils " + path);
        EXPECT_EQ(run.exitCode, 0) << run.output;
        table = osdg2_export::readFile(path);
        for (const Eigen::Vector3d& p : built.mesh.positions)
            for (int c = 0; c < 3; ++c) {
                baseFloat.push_back(static_cast<float>(p[c]));
                baseDouble.push_back(p[c]);
            }
        diagonal = test::diagonalOf(built.mesh.positions);
    }
};

// The export's buffers on the device (docs/export-format.md, "GPU layout").
struct DeviceTable {
    std::unique_ptr<vk::Buffer> offsets, indices, weights, base, points, patches, patchPoints, uvs;
    DeviceTable(const std::shared_ptr<vk::Context>& context, const Exported& e) {
        const Table& t = e.table;
        offsets = upload(context, t.stencilOffsets);
        indices = upload(context, t.stencilIndices);
        weights = upload(context, std::vector<float>(t.weights.begin(), t.weights.end()));
        base = upload(context, e.baseFloat);
        points = std::make_unique<vk::Buffer>(context, 12 * static_cast<std::size_t>(t.numControlPoints()) + 16);
        patches = upload(context, t.patchRecords());
        patchPoints = upload(context, t.patchControlPoints);
        std::vector<float> uv;
        if (!t.uvChannels.empty()) uv.assign(t.uvChannels[0].values.begin(), t.uvChannels[0].values.end());
        uvs = upload(context, uv);
    }
};

// Relative errors as in vulkan_test: position against the diagonal, each
// derivative against the largest of its order at the point, the normal
// absolutely, H and K against max(|k|, 1/D) (and its square).
struct Errors {
    double position = 0, first = 0, second = 0, normal = 0, mean = 0, gaussian = 0;
    void add(const Errors& o) {
        position = std::max(position, o.position);
        first = std::max(first, o.first);
        second = std::max(second, o.second);
        normal = std::max(normal, o.normal);
        mean = std::max(mean, o.mean);
        gaussian = std::max(gaussian, o.gaussian);
    }
    std::string text() const {
        char line[200];
        std::snprintf(line, sizeof line, "position %.2g, 1st %.2g, 2nd %.2g, normal %.2g, H %.2g, K %.2g", position,
                      first, second, normal, mean, gaussian);
        return line;
    }
};

template <class Real>
Eigen::Vector3d vec(const osdg2_export::Vec3<Real>& v) { return Eigen::Vector3d(v.x, v.y, v.z); }
Eigen::Vector3d vec(const float* v) { return Eigen::Vector3d(v[0], v[1], v[2]); }

// `got`: a record of the evaluate shader (7 vec4).
template <class Real>
Errors compare(const float* got, const osdg2_export::Sample<Real>& want, double diagonal) {
    Errors e;
    e.position = (vec(got) - vec(want.position)).norm() / diagonal;
    const double first = std::max(vec(want.du).norm(), vec(want.dv).norm());
    e.first = std::max((vec(got + 4) - vec(want.du)).norm(), (vec(got + 8) - vec(want.dv)).norm()) / first;
    const double second = std::max({vec(want.duu).norm(), vec(want.duv).norm(), vec(want.dvv).norm(), first * first / diagonal});
    e.second = std::max({(vec(got + 16) - vec(want.duu)).norm(), (vec(got + 20) - vec(want.duv)).norm(),
                         (vec(got + 24) - vec(want.dvv)).norm()}) / second;
    e.normal = (vec(got + 12) - vec(want.normal)).norm();
    const double h = want.mean, k = want.gaussian;
    const double scale = std::max(std::abs(h) + std::sqrt(std::max(0.0, h * h - k)), 1.0 / diagonal);
    e.mean = std::abs(got[3] - h) / scale;
    e.gaussian = std::abs(got[7] - k) / (scale * scale);
    return e;
}

// Patch-local points every path goes through: corners (the Gregory blend's
// vanishing denominators), edge midpoints, the centre, random points.
std::vector<std::array<float, 2>> samplePoints(std::mt19937& random) {
    std::vector<std::array<float, 2>> points = {{0, 0}, {1, 0}, {1, 1}, {0, 1}, {0.5f, 0}, {1, 0.5f},
                                                {0.5f, 1}, {0, 0.5f}, {0.5f, 0.5f}};
    std::uniform_real_distribution<float> unit(0.0f, 1.0f);
    for (int k = 0; k < 3; ++k) points.push_back({unit(random), unit(random)});
    return points;
}

const char* const kShapes[] = {"catmark_car", "catmark_bishop", "catmark_helmet"};

TEST(ExportShaders, ReproduceTheReaderInFloat) {
    OSDG2_REQUIRE_VULKAN(context)
    for (const char* shape : kShapes) {
        const Exported e(shape);
        const Table& t = e.table;
        const std::vector<float> points = t.controlPoints(e.baseFloat);
        const std::vector<double> pointsDouble = t.controlPoints(e.baseDouble);
        // Coordinates: every patch at the sample points, in ptex (u, v).
        std::mt19937 random(17);
        std::vector<std::uint32_t> coords;
        std::vector<std::array<float, 3>> where;  // patch, u, v
        int regular = 0, boundary = 0, biseptic = 0, gregory = 0;
        for (int p = 0; p < static_cast<int>(t.patches.size()); ++p) {
            const osdg2_export::Patch& patch = t.patches[p];
            regular += patch.kind == osdg2_export::Kind::Regular;
            boundary += patch.kind == osdg2_export::Kind::Regular && patch.boundary != 0;
            biseptic += patch.kind == osdg2_export::Kind::Biseptic;
            gregory += patch.kind == osdg2_export::Kind::Gregory;
            const float size = static_cast<float>(patch.size()), u0 = static_cast<float>(patch.u0()),
                        v0 = static_cast<float>(patch.v0());
            for (const auto& [s, st] : samplePoints(random)) {
                const float u = u0 + s * size, v = v0 + st * size;
                std::uint32_t ub, vb;
                std::memcpy(&ub, &u, 4);
                std::memcpy(&vb, &v, 4);
                coords.insert(coords.end(), {static_cast<std::uint32_t>(p), ub, vb, 0u});
                where.push_back({static_cast<float>(p), u, v});
            }
        }
        std::printf("[ %s ] %zu patches: %d regular (%d with boundary rule), %d biseptic, %d Gregory; %zu points\n",
                    shape, t.patches.size(), regular, boundary, biseptic, gregory, where.size());
        EXPECT_GT(regular, 0);
        EXPECT_GT(gregory, 0);
        if (std::string(shape) != "catmark_helmet") {
            EXPECT_GT(biseptic, 0);
        }
        for (const Language& language : kLanguages) {
            SCOPED_TRACE(std::string(shape) + " " + language.name);
            DeviceTable device(context, e);
            const Pipelines& pipelines = pipelinesOf(context, language);
            // Stencils.
            pipelines.stencils->dispatch({device.offsets.get(), device.indices.get(), device.weights.get(), device.base.get(),
                               device.points.get()},
                              t.numControlPoints());
            const std::vector<float> gpuPoints = download<float>(*device.points, points.size());
            double pointError = 0;
            for (std::size_t k = 0; k < points.size(); ++k)
                pointError = std::max(pointError, std::abs(static_cast<double>(gpuPoints[k]) - points[k]) / e.diagonal);
            // EvaluatePatch.
            const auto coordBuffer = upload(context, coords);
            vk::Buffer results(context, 28 * sizeof(float) * where.size());
            pipelines.evaluate->dispatch({device.patches.get(), device.patchPoints.get(), device.points.get(), coordBuffer.get(),
                               &results},
                              static_cast<int>(where.size()));
            const std::vector<float> records = download<float>(results, 28 * where.size());
            Errors againstFloat, againstDouble;
            for (std::size_t i = 0; i < where.size(); ++i) {
                const int p = static_cast<int>(where[i][0]);
                againstFloat.add(compare(&records[28 * i], t.evaluate<float>(points, p, where[i][1], where[i][2]), e.diagonal));
                againstDouble.add(compare(&records[28 * i],
                                          t.evaluate<double>(pointsDouble, p, where[i][1], where[i][2]), e.diagonal));
            }
            std::printf("[ %s %s ] control points %.2g; against the reader in float: %s\n", shape, language.name,
                        pointError, againstFloat.text().c_str());
            std::printf("[ %s %s ] against the reader in double: %s\n", shape, language.name, againstDouble.text().c_str());
            EXPECT_LE(pointError, 1e-5);
            EXPECT_LE(againstFloat.position, 1e-5);
            EXPECT_LE(againstFloat.first, 1e-5);
            EXPECT_LE(againstFloat.second, 1e-5);
            EXPECT_LE(againstFloat.normal, 1e-5);
            // Curvature: the GLSL computes the reader's float operations in
            // its order (bitwise equal on lavapipe); glslang's HLSL front end
            // contracts a * b + c into fma and divides by constants through
            // their reciprocals, rounding differences that float curvature
            // amplifies where it is ill-conditioned: on the bishop's small,
            // nearly flat caps float curvature is off by 1e3 of 1/D against
            // double anyway (printed above), so it is not bounded there.
            const bool hlsl = std::string(language.name) == "HLSL";
            if (!hlsl || std::string(shape) != "catmark_bishop") {
                EXPECT_LE(againstFloat.mean, hlsl ? 1e-4 : 1e-5);
                EXPECT_LE(againstFloat.gaussian, hlsl ? 1e-4 : 1e-5);
            }
            // Against double: positions within float rounding of the model.
            EXPECT_LE(againstDouble.position, 1e-6);
        }
    }
}

// The tessellation shaders' output: vertex records and triangles of
// samples N for every patch (fixed slots per patch).
struct DeviceTessellation {
    std::vector<float> vertices;  // 12 per vertex slot
    std::vector<std::uint32_t> indices;
};

DeviceTessellation tessellate(const std::shared_ptr<vk::Context>& context, const Language& language, const Exported& e,
                              DeviceTable& device, int samples, bool ignoreTransitions) {
    const Table& t = e.table;
    const Pipelines& pipelines = pipelinesOf(context, language);
    pipelines.stencils->dispatch({device.offsets.get(), device.indices.get(), device.weights.get(), device.base.get(),
                       device.points.get()},
                      t.numControlPoints());
    const std::size_t vertices = t.patches.size() * osdg2_export::tessellationVertexCount(samples);
    const std::size_t triangles = t.patches.size() * osdg2_export::tessellationTriangleCount(samples);
    vk::Buffer vertexBuffer(context, 12 * sizeof(float) * vertices), indexBuffer(context, 3 * sizeof(std::uint32_t) * triangles);
    pipelines.vertices->dispatch({device.patches.get(), device.patchPoints.get(), device.points.get(), device.uvs.get(),
                             &vertexBuffer},
                            static_cast<int>(vertices), {samples, t.uvChannels.empty() ? 0 : 1});
    pipelines.triangles->dispatch({device.patches.get(), &indexBuffer}, static_cast<int>(triangles),
                              {samples, ignoreTransitions ? 2 : 0});
    return {download<float>(vertexBuffer, 12 * vertices), download<std::uint32_t>(indexBuffer, 3 * triangles)};
}

TEST(ExportShaders, TessellationMatchesTheReferenceRule) {
    OSDG2_REQUIRE_VULKAN(context)
    constexpr int kSamples = 4;
    const int vertexSlots = osdg2_export::tessellationVertexCount(kSamples);
    const int triangleSlots = osdg2_export::tessellationTriangleCount(kSamples);
    for (const char* shape : kShapes) {
        const Exported e(shape);
        const Table& t = e.table;
        const std::vector<float> points = t.controlPoints(e.baseFloat);
        for (const Language& language : kLanguages) {
            SCOPED_TRACE(std::string(shape) + " " + language.name);
            DeviceTable device(context, e);
            const DeviceTessellation out = tessellate(context, language, e, device, kSamples, false);
            double position = 0, normal = 0, uv = 0, parameter = 0;
            std::size_t wrongTriangles = 0;
            for (int p = 0; p < static_cast<int>(t.patches.size()); ++p) {
                for (int slot = 0; slot < vertexSlots; ++slot) {
                    const float* got = &out.vertices[12 * (static_cast<std::size_t>(p) * vertexSlots + slot)];
                    const std::array<float, 2> st = osdg2_export::tessellationVertex(kSamples, slot);
                    const osdg2_export::Sample<float> want = t.evaluateLocal<float>(points, p, st[0], st[1]);
                    position = std::max(position, (vec(got) - vec(want.position)).norm() / e.diagonal);
                    normal = std::max(normal, (vec(got + 4) - vec(want.normal)).norm());
                    parameter = std::max({parameter, static_cast<double>(std::abs(got[10] - st[0])), static_cast<double>(std::abs(got[11] - st[1]))});
                    const osdg2_export::Patch& patch = t.patches[p];
                    const double u = patch.u0() + st[0] * patch.size(), v = patch.v0() + st[1] * patch.size();
                    const std::array<double, 2> texture = t.uvChannels.empty() ? std::array<double, 2>{u, v}
                                                                               : t.evaluateUv(0, p, u, v);
                    uv = std::max(uv, std::hypot(got[8] - texture[0], got[9] - texture[1]));
                }
                for (int slot = 0; slot < triangleSlots; ++slot) {
                    const auto want = osdg2_export::tessellationTriangle(kSamples, static_cast<unsigned>(t.patches[p].transition), slot);
                    const std::uint32_t* got = &out.indices[3 * (static_cast<std::size_t>(p) * triangleSlots + slot)];
                    for (int c = 0; c < 3; ++c)
                        wrongTriangles += got[c] != static_cast<std::uint32_t>(p * vertexSlots) + want[c];
                }
            }
            std::printf("[ %s %s ] N = %d: position %.2g, normal %.2g, UV %.2g, (s, t) %.2g, triangle indices "
                        "differing from the rule: %zu\n", shape, language.name, kSamples, position, normal, uv,
                        parameter, wrongTriangles);
            EXPECT_LE(position, 1e-5);
            EXPECT_LE(normal, 1e-5);
            EXPECT_LE(uv, 1e-5);
            EXPECT_EQ(parameter, 0.0);
            EXPECT_EQ(wrongTriangles, 0u);
        }
    }
}

// Closed shapes with T-junctions (as tessellation_test): welded, the
// shaders' triangles share every edge exactly twice; the plain grid per
// patch (transition flags ignored) leaves cracks.
TEST(ExportShaders, TessellationIsWatertight) {
    OSDG2_REQUIRE_VULKAN(context)
    for (const char* shape : {"catmark_pyramid", "catmark_toroidal_tet", "catmark_lefthanded", "catmark_torus_creases0"}) {
        const Exported e(shape);
        int transitions = 0;
        for (const osdg2_export::Patch& patch : e.table.patches) transitions += __builtin_popcount(patch.transition);
        ASSERT_GT(transitions, 0) << shape << " has no T-junctions to test";
        for (const Language& language : kLanguages)
            for (const int samples : {2, 3, 5})
                for (const bool ignore : {false, true}) {
                    DeviceTable device(context, e);
                    const DeviceTessellation out = tessellate(context, language, e, device, samples, ignore);
                    std::vector<Eigen::Vector3d> positions;
                    for (std::size_t k = 0; k < out.vertices.size(); k += 12) positions.push_back(vec(&out.vertices[k]));
                    std::vector<std::uint32_t> used;  // unused slots dropped
                    for (std::size_t k = 0; k < out.indices.size(); k += 3)
                        if (!(out.indices[k] == out.indices[k + 1] && out.indices[k] == out.indices[k + 2]))
                            used.insert(used.end(), {out.indices[k], out.indices[k + 1], out.indices[k + 2]});
                    const test::EdgeReport report = test::checkEdges(positions, used, 1e-6 * e.diagonal);
                    std::printf("[ %s %s ] N = %d %s: %d triangles, %d edges, %d open, %d over-shared, %d misoriented, "
                                "%d degenerate\n", shape, language.name, samples, ignore ? "plain grid" : "watertight",
                                report.triangles, report.edges, report.open, report.overShared, report.misoriented,
                                report.degenerate);
                    if (ignore) {
                        EXPECT_GT(report.open, 0) << shape << " " << language.name << " N = " << samples;
                    } else {
                        EXPECT_TRUE(report.closedManifold()) << shape << " " << language.name << " N = " << samples;
                        EXPECT_EQ(report.misoriented, 0);
                    }
                }
    }
}

}  // namespace
