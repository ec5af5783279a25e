// glTF 2.0 output (tinygltf), the mesh merged and reordered by meshoptimizer
// (Forsyth-style vertex cache optimization, then vertex fetch order).
#include "gltf_output.h"

#include <meshoptimizer.h>
#include <tiny_gltf.h>

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstring>
#include <limits>
#include <stdexcept>

namespace osdg2::cli {

namespace {

// Appends `count` vertex attributes of `components` floats taken at
// `member` of every vertex as one tightly packed buffer view and accessor.
int addAttribute(tinygltf::Model& model, const std::vector<GltfVertex>& vertices, std::size_t offset, int components,
                 bool bounds) {
    std::vector<unsigned char>& data = model.buffers[0].data;
    const std::size_t start = data.size();
    data.resize(start + vertices.size() * components * sizeof(float));
    std::vector<double> low(components, std::numeric_limits<double>::max()), high(components, -std::numeric_limits<double>::max());
    for (std::size_t v = 0; v < vertices.size(); ++v) {
        const float* values = reinterpret_cast<const float*>(reinterpret_cast<const char*>(&vertices[v]) + offset);
        std::memcpy(data.data() + start + v * components * sizeof(float), values, components * sizeof(float));
        for (int c = 0; c < components; ++c) {
            low[c] = std::min(low[c], static_cast<double>(values[c]));
            high[c] = std::max(high[c], static_cast<double>(values[c]));
        }
    }
    tinygltf::BufferView view;
    view.buffer = 0;
    view.byteOffset = start;
    view.byteLength = data.size() - start;
    view.target = TINYGLTF_TARGET_ARRAY_BUFFER;
    model.bufferViews.push_back(view);
    tinygltf::Accessor accessor;
    accessor.bufferView = static_cast<int>(model.bufferViews.size()) - 1;
    accessor.componentType = TINYGLTF_COMPONENT_TYPE_FLOAT;
    accessor.count = vertices.size();
    accessor.type = components == 1 ? TINYGLTF_TYPE_SCALAR : components == 2 ? TINYGLTF_TYPE_VEC2 : TINYGLTF_TYPE_VEC3;
    if (bounds) {
        accessor.minValues = low;
        accessor.maxValues = high;
    }
    model.accessors.push_back(accessor);
    return static_cast<int>(model.accessors.size()) - 1;
}

}  // namespace

GltfStatistics writeGltf(std::ostream& out, std::vector<GltfVertex> vertices, std::vector<std::uint32_t> indices,
                         bool withUvs, bool binary, const std::string& generator) {
    GltfStatistics stats;
    stats.inputVertices = vertices.size();
    for (GltfVertex& v : vertices) {
        if (!(std::isfinite(v.normal[0]) && std::isfinite(v.normal[1]) && std::isfinite(v.normal[2]))) {
            v.normal[0] = v.normal[1] = 0.0f;
            v.normal[2] = 1.0f;
            ++stats.replacedNormals;
        }
        if (!withUvs) v.uv[0] = v.uv[1] = 0.0f;  // so that merging ignores them
    }
    // Bitwise equal vertices (neighbouring patches' shared samples, where
    // float rounding agrees) become one.
    std::vector<unsigned int> remap(vertices.size());
    const std::size_t unique = meshopt_generateVertexRemap(remap.data(), indices.data(), indices.size(), vertices.data(),
                                                           vertices.size(), sizeof(GltfVertex));
    std::vector<GltfVertex> merged(unique);
    meshopt_remapVertexBuffer(merged.data(), vertices.data(), vertices.size(), sizeof(GltfVertex), remap.data());
    meshopt_remapIndexBuffer(indices.data(), indices.data(), indices.size(), remap.data());
    stats.acmrBefore = meshopt_analyzeVertexCache(indices.data(), indices.size(), unique, 16, 0, 0).acmr;
    meshopt_optimizeVertexCache(indices.data(), indices.data(), indices.size(), unique);
    meshopt_optimizeVertexFetch(merged.data(), indices.data(), indices.size(), merged.data(), unique, sizeof(GltfVertex));
    stats.acmrAfter = meshopt_analyzeVertexCache(indices.data(), indices.size(), unique, 16, 0, 0).acmr;
    stats.vertices = unique;
    stats.triangles = indices.size() / 3;

    tinygltf::Model model;
    model.asset.version = "2.0";
    model.asset.generator = generator;
    model.buffers.resize(1);
    tinygltf::Primitive primitive;
    primitive.mode = TINYGLTF_MODE_TRIANGLES;
    primitive.attributes["POSITION"] = addAttribute(model, merged, offsetof(GltfVertex, position), 3, true);
    primitive.attributes["NORMAL"] = addAttribute(model, merged, offsetof(GltfVertex, normal), 3, false);
    if (withUvs) primitive.attributes["TEXCOORD_0"] = addAttribute(model, merged, offsetof(GltfVertex, uv), 2, false);
    primitive.attributes["_MEAN_CURVATURE"] = addAttribute(model, merged, offsetof(GltfVertex, mean), 1, false);
    primitive.attributes["_GAUSSIAN_CURVATURE"] = addAttribute(model, merged, offsetof(GltfVertex, gaussian), 1, false);
    {
        std::vector<unsigned char>& data = model.buffers[0].data;
        const std::size_t start = data.size();
        data.resize(start + indices.size() * sizeof(std::uint32_t));
        std::memcpy(data.data() + start, indices.data(), indices.size() * sizeof(std::uint32_t));
        tinygltf::BufferView view;
        view.buffer = 0;
        view.byteOffset = start;
        view.byteLength = data.size() - start;
        view.target = TINYGLTF_TARGET_ELEMENT_ARRAY_BUFFER;
        model.bufferViews.push_back(view);
        tinygltf::Accessor accessor;
        accessor.bufferView = static_cast<int>(model.bufferViews.size()) - 1;
        accessor.componentType = TINYGLTF_COMPONENT_TYPE_UNSIGNED_INT;
        accessor.count = indices.size();
        accessor.type = TINYGLTF_TYPE_SCALAR;
        model.accessors.push_back(accessor);
        primitive.indices = static_cast<int>(model.accessors.size()) - 1;
    }
    tinygltf::Mesh mesh;
    mesh.name = "limit surface";
    mesh.primitives.push_back(primitive);
    model.meshes.push_back(mesh);
    tinygltf::Node node;
    node.mesh = 0;
    model.nodes.push_back(node);
    tinygltf::Scene scene;
    scene.nodes.push_back(0);
    model.scenes.push_back(scene);
    model.defaultScene = 0;
    tinygltf::TinyGLTF writer;
    if (!writer.WriteGltfSceneToStream(&model, out, !binary, binary))
        throw std::runtime_error("tinygltf could not write the glTF file");
    return stats;
}

}  // namespace osdg2::cli
