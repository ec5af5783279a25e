// A minimal OBJ reader for the two example programs (not part of the port):
// v, vt and f with v/vt indices; every face must carry texture coordinates.
#pragma once

#include <fstream>
#include <sstream>
#include <string>
#include <vector>

struct ObjMesh {
    std::vector<float> positions, uvs;  // xyz..., uv...
    std::vector<int> faceVertexCounts, faceVertexIndices, faceUvIndices;
};

// Returns an empty string on success, else "FILE:LINE: problem".
inline std::string readObj(const std::string& path, ObjMesh& mesh) {
    std::ifstream in(path);
    if (!in) return path + ": cannot open";
    std::string line;
    for (int number = 1; std::getline(in, line); ++number) {
        std::istringstream fields(line);
        std::string tag;
        fields >> tag;
        const std::string where = path + ":" + std::to_string(number) + ": ";
        if (tag == "v" || tag == "vt") {
            std::vector<float>& out = tag == "v" ? mesh.positions : mesh.uvs;
            const int count = tag == "v" ? 3 : 2;
            for (int c = 0; c < count; ++c) {
                float value;
                if (!(fields >> value)) return where + "bad " + tag;
                out.push_back(value);
            }
        } else if (tag == "f") {
            int count = 0;
            for (std::string corner; fields >> corner; ++count) {
                const std::size_t slash = corner.find('/');
                if (slash == std::string::npos) return where + "face corner without a texture coordinate";
                mesh.faceVertexIndices.push_back(std::stoi(corner.substr(0, slash)) - 1);
                mesh.faceUvIndices.push_back(std::stoi(corner.substr(slash + 1)) - 1);
            }
            if (count < 3) return where + "face with fewer than 3 corners";
            mesh.faceVertexCounts.push_back(count);
        }
    }
    if (mesh.faceVertexCounts.empty()) return path + ": no faces";
    return "";
}
