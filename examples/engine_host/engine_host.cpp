// A minimal engine host for osdg2's export (docs/engines.md): no osdg2, no
// OpenSubdiv, only tools/export_reader/osdg2_export_reader.h. It does what
// an engine does on the GPU with shaders/export, on the CPU with the
// reader's transliteration of those shaders (controlPoints<float> is
// stencils.comp, evaluateLocal<float> is EvaluatePatchLocal, the
// tessellation rule is osdg2_tessellation.glsl; export_shader_test checks
// that the GLSL reproduces them bitwise on lavapipe):
//   1. read the table (osdg2 export MESH.obj --stencils TABLE.bin),
//   2. read the cage positions (the `v` lines of MESH.obj, or an animated pose),
//   3. the stencil update: base positions -> control points,
//   4. per patch, the N x N tessellation with the transition rule:
//      EvaluatePatch at every vertex slot, the triangles of every triangle slot,
//   5. write the triangles as OBJ (v, vt, vn), unused slots dropped.
//
//   engine_host TABLE.bin|TABLE.json MESH.obj N OUT.obj
//
// Errors: one line on stderr, exit 1 (2 for bad arguments).
#include "osdg2_export_reader.h"

#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <iostream>
#include <sstream>
#include <string>
#include <vector>

namespace {

// The `v x y z` lines of an OBJ file, in order, as float.
std::vector<float> readCagePositions(const std::string& path) {
    std::ifstream in(path);
    if (!in) throw std::runtime_error(path + ": cannot open");
    std::vector<float> positions;
    std::string line;
    for (int number = 1; std::getline(in, line); ++number) {
        std::istringstream fields(line);
        std::string keyword;
        if (!(fields >> keyword) || keyword != "v") continue;
        double x, y, z;
        if (!(fields >> x >> y >> z)) throw std::runtime_error(path + ":" + std::to_string(number) + ": bad 'v' line");
        positions.insert(positions.end(), {static_cast<float>(x), static_cast<float>(y), static_cast<float>(z)});
    }
    return positions;
}

struct Mesh {
    std::vector<float> positions, normals, uvs;  // 3, 3, 2 per vertex
    std::vector<std::uint32_t> indices;
};

// Steps 3 and 4 for every patch.
Mesh tessellate(const osdg2_export::Table& table, const std::vector<float>& base, int samples) {
    const std::vector<float> points = table.controlPoints(base);  // stencils.comp
    const int vertexSlots = osdg2_export::tessellationVertexCount(samples);
    const int triangleSlots = osdg2_export::tessellationTriangleCount(samples);
    Mesh mesh;
    std::vector<std::uint32_t> vertexOf(static_cast<std::size_t>(vertexSlots));
    for (int patch = 0; patch < static_cast<int>(table.patches.size()); ++patch) {
        const osdg2_export::Patch& p = table.patches[patch];
        // The slots the triangles use (the midpoints of non-transition edges are not).
        std::fill(vertexOf.begin(), vertexOf.end(), 0xffffffffu);
        std::vector<std::array<std::uint32_t, 3>> triangles;
        for (int slot = 0; slot < triangleSlots; ++slot) {
            const auto t = osdg2_export::tessellationTriangle(samples, static_cast<unsigned>(p.transition), slot);
            if (t[0] == t[1] && t[1] == t[2]) continue;  // unused slot
            triangles.push_back(t);
            for (std::uint32_t corner : t) vertexOf[corner] = 0;
        }
        for (int slot = 0; slot < vertexSlots; ++slot) {
            if (vertexOf[slot] != 0) continue;
            vertexOf[slot] = static_cast<std::uint32_t>(mesh.positions.size() / 3);
            const std::array<float, 2> st = osdg2_export::tessellationVertex(samples, slot);
            const osdg2_export::Sample<float> s = table.evaluateLocal<float>(points, patch, st[0], st[1]);  // EvaluatePatchLocal
            mesh.positions.insert(mesh.positions.end(), {s.position.x, s.position.y, s.position.z});
            mesh.normals.insert(mesh.normals.end(), {s.normal.x, s.normal.y, s.normal.z});
            if (!table.uvChannels.empty()) {
                const std::array<double, 2> uv = table.evaluateUv(0, patch, p.u0() + st[0] * p.size(), p.v0() + st[1] * p.size());
                mesh.uvs.insert(mesh.uvs.end(), {static_cast<float>(uv[0]), static_cast<float>(uv[1])});
            }
        }
        for (const auto& t : triangles)
            for (std::uint32_t corner : t) mesh.indices.push_back(vertexOf[corner]);
    }
    return mesh;
}

// Step 5, through a temporary file renamed into place.
void writeObj(const std::string& path, const Mesh& mesh) {
    const std::string temporary = path + ".tmp";
    {
        std::ofstream out(temporary);
        if (!out) throw std::runtime_error(path + ": cannot write");
        char line[128];
        for (std::size_t v = 0; v < mesh.positions.size(); v += 3) {
            std::snprintf(line, sizeof line, "v %.9g %.9g %.9g\n", mesh.positions[v], mesh.positions[v + 1], mesh.positions[v + 2]);
            out << line;
        }
        for (std::size_t v = 0; v < mesh.uvs.size(); v += 2) {
            std::snprintf(line, sizeof line, "vt %.9g %.9g\n", mesh.uvs[v], mesh.uvs[v + 1]);
            out << line;
        }
        for (std::size_t v = 0; v < mesh.normals.size(); v += 3) {
            std::snprintf(line, sizeof line, "vn %.9g %.9g %.9g\n", mesh.normals[v], mesh.normals[v + 1], mesh.normals[v + 2]);
            out << line;
        }
        const bool uvs = !mesh.uvs.empty();
        for (std::size_t t = 0; t < mesh.indices.size(); t += 3) {
            out << "f";
            for (int c = 0; c < 3; ++c) {
                const unsigned i = mesh.indices[t + c] + 1;
                out << " " << i << (uvs ? "/" + std::to_string(i) + "/" : "//") << i;
            }
            out << "\n";
        }
        if (!out) throw std::runtime_error(path + ": write failed");
    }
    if (std::rename(temporary.c_str(), path.c_str()) != 0) {
        std::remove(temporary.c_str());
        throw std::runtime_error(path + ": cannot rename the temporary file into place");
    }
}

}  // namespace

int main(int argc, char** argv) {
    if (argc != 5) {
        std::cerr << "usage: engine_host TABLE.bin|TABLE.json MESH.obj N OUT.obj\n";
        return 2;
    }
    char* end = nullptr;
    const long samples = std::strtol(argv[3], &end, 10);
    if (*end != '\0' || samples < 2 || samples > 256) {
        std::cerr << "engine_host: N must be an integer in 2..256, got '" << argv[3] << "'\n";
        return 2;
    }
    try {
        const osdg2_export::Table table = osdg2_export::readFile(argv[1]);
        const std::vector<float> base = readCagePositions(argv[2]);
        if (base.size() != 3 * static_cast<std::size_t>(table.numBaseVertices))
            throw std::runtime_error(std::string(argv[2]) + ": " + std::to_string(base.size() / 3) + " vertices, the table has " +
                                     std::to_string(table.numBaseVertices));
        const Mesh mesh = tessellate(table, base, static_cast<int>(samples));
        writeObj(argv[4], mesh);
        std::cerr << "engine_host: " << table.patches.size() << " patches, " << mesh.positions.size() / 3 << " vertices, "
                  << mesh.indices.size() / 3 << " triangles -> " << argv[4] << "\n";
    } catch (const std::exception& error) {
        std::cerr << "engine_host: " << error.what() << "\n";
        return 1;
    }
    return 0;
}
