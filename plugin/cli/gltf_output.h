// glTF 2.0 output of `osdg2 tessellate` (tinygltf): one mesh, one triangle
// primitive with POSITION, NORMAL, TEXCOORD_0 (when the mesh has UVs) and the
// custom attributes _MEAN_CURVATURE and _GAUSSIAN_CURVATURE, vertices
// merged where bitwise equal and ordered for the vertex cache and vertex
// fetch (meshoptimizer).
#pragma once

#include <cstdint>
#include <ostream>
#include <string>
#include <vector>

namespace osdg2::cli {

struct GltfVertex {
    float position[3], normal[3], uv[2], mean, gaussian;
};

struct GltfStatistics {
    std::size_t inputVertices = 0, vertices = 0, triangles = 0, replacedNormals = 0;
    double acmrBefore = 0, acmrAfter = 0;  // average cache miss ratio (meshopt_analyzeVertexCache, cache of 16)
};

// Writes binary glTF (.glb) when `binary`, else glTF JSON with the buffer
// embedded as a data URI. `withUvs` false leaves out TEXCOORD_0. Normals
// that are not finite (degenerate points) are written as (0, 0, 1) and
// counted. Throws std::runtime_error when tinygltf cannot write.
GltfStatistics writeGltf(std::ostream& out, std::vector<GltfVertex> vertices, std::vector<std::uint32_t> indices,
                         bool withUvs, bool binary, const std::string& generator);

}  // namespace osdg2::cli
