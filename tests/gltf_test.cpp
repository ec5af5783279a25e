// `osdg2 tessellate --out OUT.glb|OUT.gltf`: the file passes Khronos's glTF
// validator (npm package gltf-validator, installed into the build folder on
// first use; where npm or node cannot run, tinygltf's loader stands in and
// the test says so), a truncated copy fails it (the negative control), and
// the content is the CPU tessellation's: every vertex a sample with its
// curvature, the triangles of a closed shape watertight after welding.
#include "built.h"
#include "run_tool.h"
#include "watertight.h"

#include "osdg2/osd/tessellation.h"

#include <tiny_gltf.h>

#include <gtest/gtest.h>

#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <set>
#include <regex>

namespace {

using namespace osdg2;

using test::meshPath;

// Khronos's validator, installed on first use; empty with the reason when it cannot run.
struct Validator {
    bool available = false;
    std::string why;
};
const Validator& validator() {
    static const Validator found = [] {
        Validator v;
        const std::string dir = OSDG2_GLTF_VALIDATOR_DIR;
        if (!std::filesystem::exists(dir + "/node_modules/gltf-validator/package.json")) {
            std::filesystem::create_directories(dir);
            const test::ToolRun install = test::runCommand("cd '" + dir + "' && npm install --no-audit --no-fund --no-save "
                                                "gltf-validator@2.0.0-dev.3.10");
            if (install.exitCode != 0) {
                v.why = "npm install gltf-validator failed: " + install.output.substr(0, install.output.find('\n'));
                return v;
            }
        }
        v.available = true;
        return v;
    }();
    return found;
}

struct Report {
    int errors = -1, warnings = -1, infos = -1;
    std::string line;
};

Report validate(const std::string& path) {
    const test::ToolRun run = test::runCommand("NODE_PATH='" + std::string(OSDG2_GLTF_VALIDATOR_DIR) + "/node_modules' node '" +
                                    OSDG2_GLTF_VALIDATE_JS + "' '" + path + "'");
    Report report;
    report.line = run.output;
    std::smatch match;
    for (const auto& [key, field] : {std::pair<const char*, int*>("errors", &report.errors),
                                     std::pair<const char*, int*>("warnings", &report.warnings),
                                     std::pair<const char*, int*>("infos", &report.infos)})
        if (std::regex_search(run.output, match, std::regex(std::string("\"") + key + "\":([0-9]+)")))
            *field = std::stoi(match[1]);
    return report;
}

bool loadWithTinygltf(const std::string& path, tinygltf::Model& model, std::string& error) {
    tinygltf::TinyGLTF loader;
    std::string warning;
    const bool binary = path.size() > 4 && path.compare(path.size() - 4, 4, ".glb") == 0;
    return binary ? loader.LoadBinaryFromFile(&model, &error, &warning, path)
                  : loader.LoadASCIIFromFile(&model, &error, &warning, path);
}

// Passes the validator (or, without it, tinygltf's loader).
void expectValid(const std::string& path) {
    if (validator().available) {
        const Report report = validate(path);
        std::printf("[ glTF validator ] %s: %s", path.c_str(), report.line.c_str());
        EXPECT_EQ(report.errors, 0) << report.line;
        EXPECT_EQ(report.warnings, 0) << report.line;
    } else {
        std::printf("[ tinygltf loader, not the validator: %s ] %s\n", validator().why.c_str(), path.c_str());
        tinygltf::Model model;
        std::string error;
        EXPECT_TRUE(loadWithTinygltf(path, model, error)) << error;
    }
}

template <class T>
std::vector<T> attribute(const tinygltf::Model& model, int accessorIndex, int components) {
    const tinygltf::Accessor& accessor = model.accessors.at(accessorIndex);
    const tinygltf::BufferView& view = model.bufferViews.at(accessor.bufferView);
    const unsigned char* data = model.buffers.at(view.buffer).data.data() + view.byteOffset + accessor.byteOffset;
    std::vector<T> values(accessor.count * components);
    std::memcpy(values.data(), data, values.size() * sizeof(T));
    return values;
}

TEST(GltfOutput, ValidatesAndCarriesTheTessellation) {
    // toroidal_tet: closed, with T-junctions and UVs; car: open, with UVs.
    for (const std::string shape : {"catmark_toroidal_tet", "catmark_car"}) {
        SCOPED_TRACE(shape);
        // The car at isolation level 2 (its creases' depth, 6, is eleven times the patches).
        far::PatchTableOptions options;
        if (shape == "catmark_car") options.isolationLevel = 2;
        const std::string isolation = options.isolationLevel > 0 ? " --isolation 2" : "";
        const test::Built built = test::build(test::shape(shape), options);
        constexpr int kSamples = 3;
        for (const std::string extension : {".glb", ".gltf"}) {
            const std::string path = ::testing::TempDir() + "tessellate_" + shape + extension;
            const test::ToolRun run = test::runTool("tessellate " + meshPath(shape) + isolation + " --level " +
                                                    std::to_string(kSamples) + " --out " + path);
            ASSERT_EQ(run.exitCode, 0) << run.output;
            expectValid(path);
            tinygltf::Model model;
            std::string error;
            ASSERT_TRUE(loadWithTinygltf(path, model, error)) << error;
            ASSERT_EQ(model.meshes.size(), 1u);
            const tinygltf::Primitive& primitive = model.meshes[0].primitives.at(0);
            for (const char* name : {"POSITION", "NORMAL", "TEXCOORD_0", "_MEAN_CURVATURE", "_GAUSSIAN_CURVATURE"})
                ASSERT_EQ(primitive.attributes.count(name), 1u) << name;
            const std::vector<float> positions = attribute<float>(model, primitive.attributes.at("POSITION"), 3);
            const std::vector<float> mean = attribute<float>(model, primitive.attributes.at("_MEAN_CURVATURE"), 1);
            const std::vector<float> gaussian = attribute<float>(model, primitive.attributes.at("_GAUSSIAN_CURVATURE"), 1);
            const std::vector<std::uint32_t> indices = attribute<std::uint32_t>(model, primitive.indices, 1);
            // Every vertex is a sample of the CPU tessellation, with its curvature (float).
            const osd::CpuTessellation cpu = osd::tessellate(*built.table, built.mesh.positions, kSamples);
            std::set<std::array<float, 5>> samples;  // position, H, K
            for (std::size_t k = 0; k < cpu.vertices.size(); ++k) {
                const Eigen::Vector3d& p = cpu.vertices[k].position;
                samples.insert({static_cast<float>(p.x()), static_cast<float>(p.y()), static_cast<float>(p.z()),
                                static_cast<float>(cpu.curvature[k].mean), static_cast<float>(cpu.curvature[k].gaussian)});
            }
            std::size_t unmatched = 0;
            for (std::size_t v = 0; v < mean.size(); ++v)
                unmatched += samples.count({positions[3 * v], positions[3 * v + 1], positions[3 * v + 2], mean[v], gaussian[v]}) == 0;
            EXPECT_EQ(unmatched, 0u);
            EXPECT_EQ(indices.size(), cpu.pattern->indices.size());
            if (shape == "catmark_toroidal_tet") {
                std::vector<Eigen::Vector3d> welded;
                for (std::size_t k = 0; k < positions.size(); k += 3)
                    welded.emplace_back(positions[k], positions[k + 1], positions[k + 2]);
                const test::EdgeReport report =
                    test::checkEdges(welded, indices, 1e-6 * test::diagonalOf(built.mesh.positions));
                EXPECT_TRUE(report.closedManifold()) << report.open << " open edges";
                EXPECT_EQ(report.misoriented, 0);
            }
        }
    }
}

TEST(GltfOutput, TruncatedFileFailsValidation) {
    const std::string path = ::testing::TempDir() + "tessellate_cube.glb";
    ASSERT_EQ(test::runTool("tessellate " + meshPath("catmark_cube") + " --level 2 --out " + path).exitCode, 0);
    const auto size = std::filesystem::file_size(path);
    std::filesystem::resize_file(path, size - 100);
    if (validator().available) {
        const Report report = validate(path);
        std::printf("[ glTF validator ] truncated: %s", report.line.c_str());
        EXPECT_GT(report.errors, 0) << report.line;
    } else {
        tinygltf::Model model;
        std::string error;
        EXPECT_FALSE(loadWithTinygltf(path, model, error));
    }
}

TEST(GltfOutput, BadOutputPathLeavesNoFile) {
    const std::string path = ::testing::TempDir() + "no-such-folder/out.glb";
    const test::ToolRun run = test::runTool("tessellate " + meshPath("catmark_cube") + " --level 2 --out " + path);
    EXPECT_NE(run.exitCode, 0);
    EXPECT_FALSE(std::filesystem::exists(path));
    EXPECT_EQ(test::runTool("tessellate " + meshPath("catmark_cube") + " --level 2 --out x.gltz").exitCode, 2);
}

}  // namespace
