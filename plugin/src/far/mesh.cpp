// Base cages: an OBJ reader for OpenSubdiv's regression shapes (OBJ plus the
// `t` tags of OpenSubdiv's regression/common/shape_utils) and the bridge to
// Far::TopologyRefinerFactory<Far::TopologyDescriptor>.
#include "osdg2/far/mesh.h"

#include "osdg2/far/resource_limits.h"

#include <filesystem>

#include <opensubdiv/far/primvarRefiner.h>

#include <opensubdiv/far/error.h>
#include <opensubdiv/far/topologyDescriptor.h>
#include <opensubdiv/sdc/options.h>

#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <istream>
#include <mutex>
#include <string_view>
#include <unordered_set>

namespace osdg2::far {

namespace Far = OpenSubdiv::Far;

namespace {

using OpenSubdiv::Far::TopologyDescriptor;
using OpenSubdiv::Far::TopologyRefiner;
using OpenSubdiv::Far::TopologyRefinerFactory;
namespace Sdc = OpenSubdiv::Sdc;

// === Tokens

bool isSpace(char c) { return c == ' ' || c == '\t' || c == '\r' || c == '\f' || c == '\v'; }

std::vector<std::string_view> splitWhitespace(std::string_view line) {
    std::vector<std::string_view> tokens;
    size_t i = 0;
    while (i < line.size()) {
        while (i < line.size() && isSpace(line[i])) ++i;
        size_t begin = i;
        while (i < line.size() && !isSpace(line[i])) ++i;
        if (i > begin) tokens.push_back(line.substr(begin, i - begin));
    }
    return tokens;
}

// Quotes a token for an error message: garbage input must still give a
// one-line, printable message.
std::string quote(std::string_view token) {
    constexpr size_t maxLength = 32;
    std::string out = "'";
    for (size_t i = 0; i < token.size() && i < maxLength; ++i) {
        unsigned char c = static_cast<unsigned char>(token[i]);
        out += (c >= 0x20 && c < 0x7f) ? static_cast<char>(c) : '?';
    }
    if (token.size() > maxLength) out += "...";
    return out + "'";
}

// Whole-token integer; false for empty, trailing garbage or overflow.
bool parseInt(std::string_view token, long long& value) {
    const char* end = token.data() + token.size();
    auto [ptr, ec] = std::from_chars(token.data(), end, value);
    return ec == std::errc() && ptr == end;
}

// Whole-token real in C syntax (from_chars ignores the locale). NaN and inf
// parse here; callers reject them with a specific message. Out-of-range
// values go through strtod, which gives HUGE_VAL for overflow (rejected as
// not finite) and 0 or a denormal for underflow.
bool parseReal(std::string_view token, double& value) {
    if (!token.empty() && token[0] == '+') {
        token.remove_prefix(1);
        if (!token.empty() && (token[0] == '+' || token[0] == '-')) return false;
    }
    const char* end = token.data() + token.size();
    auto [ptr, ec] = std::from_chars(token.data(), end, value);
    if (ec == std::errc::result_out_of_range && ptr == end) {
        value = std::strtod(std::string(token).c_str(), nullptr);
        return true;
    }
    return ec == std::errc() && ptr == end;
}

// === Validation shared by the parser and createTopologyRefiner

// Line numbers of the statements that produced each element, when the mesh
// comes from a file; validateMesh then reports "PATH:LINE:".
struct SourceLines {
    std::vector<int> face, crease, corner, hole;
};

uint64_t edgeKey(int a, int b) {
    if (a > b) std::swap(a, b);
    return (static_cast<uint64_t>(static_cast<uint32_t>(a)) << 32) | static_cast<uint32_t>(b);
}

// Throws InputError for anything in `mesh` that is not a well-formed cage:
// see the contract of createTopologyRefiner below.
void validateMesh(const Mesh& mesh, const SourceLines* lines) {
    auto where = [&](const char* kind, const std::vector<int>* kindLines, size_t i) {
        if (lines && kindLines && i < kindLines->size())
            return mesh.name + ":" + std::to_string((*kindLines)[i]) + ": ";
        return mesh.name + ": " + kind + " " + std::to_string(i) + ": ";
    };
    auto fail = [](const std::string& message) { throw InputError(message); };
    const std::vector<int>* faceLines = lines ? &lines->face : nullptr;
    const std::vector<int>* creaseLines = lines ? &lines->crease : nullptr;
    const std::vector<int>* cornerLines = lines ? &lines->corner : nullptr;
    const std::vector<int>* holeLines = lines ? &lines->hole : nullptr;

    const long long vertexCount = static_cast<long long>(mesh.positions.size());
    const std::string vertexCountText = "(" + std::to_string(vertexCount) + " vertices)";
    if (mesh.faceVertexCounts.empty()) fail(mesh.name + ": no faces");
    if (vertexCount > INT32_MAX) fail(mesh.name + ": too many vertices");
    for (size_t v = 0; v < mesh.positions.size(); ++v)
        if (!mesh.positions[v].allFinite()) fail(mesh.name + ": vertex " + std::to_string(v) + " is not finite");

    long long indexTotal = 0;
    for (int count : mesh.faceVertexCounts) indexTotal += count;
    if (indexTotal != static_cast<long long>(mesh.faceVertexIndices.size()))
        fail(mesh.name + ": faceVertexIndices has " + std::to_string(mesh.faceVertexIndices.size()) +
             " entries, faceVertexCounts sum to " + std::to_string(indexTotal));

    // The edges, only to check the creases against (a hash set of a
    // million-face cage's edges costs more than refining it).
    std::unordered_set<uint64_t> edges;
    const bool needEdges = !mesh.creases.empty();
    std::vector<int> sorted;
    size_t offset = 0;
    for (size_t f = 0; f < mesh.faceVertexCounts.size(); ++f) {
        const int count = mesh.faceVertexCounts[f];
        if (count < 3) fail(where("face", faceLines, f) + "face with " + std::to_string(count) + " vertices (at least 3)");
        const int* face = mesh.faceVertexIndices.data() + offset;
        offset += static_cast<size_t>(count);
        for (int i = 0; i < count; ++i)
            if (face[i] < 0 || face[i] >= vertexCount)
                fail(where("face", faceLines, f) + (lines ? "face index " : "vertex index ") +
                     std::to_string(static_cast<long long>(face[i]) + (lines ? 1 : 0)) + " out of range " +
                     vertexCountText);
        sorted.assign(face, face + count);
        std::sort(sorted.begin(), sorted.end());
        auto repeated = std::adjacent_find(sorted.begin(), sorted.end());
        if (repeated != sorted.end())
            fail(where("face", faceLines, f) + "degenerate face: vertex " + std::to_string(*repeated + (lines ? 1 : 0)) +
                 " appears twice");
        if (needEdges)
            for (int i = 0; i < count; ++i) edges.insert(edgeKey(face[i], face[(i + 1) % count]));
    }

    auto checkSharpness = [&](const std::string& at, float sharpness) {
        if (!std::isfinite(sharpness)) fail(at + "sharpness is not finite");
        if (sharpness < 0.0f) fail(at + "negative sharpness " + std::to_string(sharpness));
    };
    for (size_t c = 0; c < mesh.creases.size(); ++c) {
        const Mesh::Crease& crease = mesh.creases[c];
        const std::string at = where("crease", creaseLines, c);
        for (int v : {crease.vertex0, crease.vertex1})
            if (v < 0 || v >= vertexCount)
                fail(at + "crease vertex " + std::to_string(v) + " out of range " + vertexCountText);
        if (edges.count(edgeKey(crease.vertex0, crease.vertex1)) == 0)
            fail(at + "crease " + std::to_string(crease.vertex0) + "-" + std::to_string(crease.vertex1) +
                 " is not an edge of any face");
        checkSharpness(at, crease.sharpness);
    }
    for (size_t c = 0; c < mesh.corners.size(); ++c) {
        const std::string at = where("corner", cornerLines, c);
        if (mesh.corners[c].vertex < 0 || mesh.corners[c].vertex >= vertexCount)
            fail(at + "corner vertex " + std::to_string(mesh.corners[c].vertex) + " out of range " + vertexCountText);
        checkSharpness(at, mesh.corners[c].sharpness);
    }
    for (size_t h = 0; h < mesh.holes.size(); ++h)
        if (mesh.holes[h] < 0 || mesh.holes[h] >= mesh.faceCount())
            fail(where("hole", holeLines, h) + "hole face " + std::to_string(mesh.holes[h]) + " out of range (" +
                 std::to_string(mesh.faceCount()) + " faces)");
    if (!mesh.faceUvIndices.empty()) {
        if (mesh.faceUvIndices.size() != mesh.faceVertexIndices.size())
            fail(mesh.name + ": faceUvIndices has " + std::to_string(mesh.faceUvIndices.size()) +
                 " entries, faceVertexIndices " + std::to_string(mesh.faceVertexIndices.size()));
        const long long uvCount = static_cast<long long>(mesh.uvs.size());
        for (size_t v = 0; v < mesh.uvs.size(); ++v)
            if (!mesh.uvs[v].allFinite()) fail(mesh.name + ": texture coordinate " + std::to_string(v) + " is not finite");
        size_t corner = 0;
        for (size_t f = 0; f < mesh.faceVertexCounts.size(); ++f)
            for (int i = 0; i < mesh.faceVertexCounts[f]; ++i, ++corner) {
                const int uv = mesh.faceUvIndices[corner];
                if (uv < 0 || uv >= uvCount)
                    fail(where("face", faceLines, f) + "texture index " +
                         std::to_string(static_cast<long long>(uv) + (lines ? 1 : 0)) + " out of range (" +
                         std::to_string(uvCount) + " texture coordinates)");
            }
    }
    const int fvarMode = static_cast<int>(mesh.faceVaryingInterpolation);
    if (fvarMode < 0 || fvarMode > 5) fail(mesh.name + ": invalid face-varying interpolation " + std::to_string(fvarMode));
    const int mode = static_cast<int>(mesh.boundaryInterpolation);
    if (mode < 0 || mode > 2) fail(mesh.name + ": invalid boundary interpolation " + std::to_string(mode));
}

// === OBJ parser

class ObjParser {
public:
    ObjParser(std::istream& in, const std::string& name) : in_(in) { mesh_.name = name; }

    Mesh parse() {
        std::string line;
        while (std::getline(in_, line)) {
            ++lineNumber_;
            parseLine(line);
        }
        if (in_.bad()) throw InputError(mesh_.name + ":" + std::to_string(lineNumber_) + ": read error");
        if (firstFaceWithoutUvs_ > 0 && anyFaceWithUvs_) {
            mesh_.warnings.push_back(mesh_.name + ":" + std::to_string(firstFaceWithoutUvs_) +
                                     ": face without texture coordinates; the texture coordinates are ignored");
            mesh_.faceUvIndices.clear();
        }
        if (mesh_.faceUvIndices.empty()) mesh_.uvs.clear();
        validateMesh(mesh_, &lines_);
        return std::move(mesh_);
    }

private:
    [[noreturn]] void fail(const std::string& message) const {
        throw InputError(mesh_.name + ":" + std::to_string(lineNumber_) + ": " + message);
    }

    void parseLine(std::string_view line) {
        size_t comment = line.find('#');
        if (comment != std::string_view::npos) line = line.substr(0, comment);
        std::vector<std::string_view> tokens = splitWhitespace(line);
        if (tokens.empty()) return;
        const std::string_view keyword = tokens[0];
        if (keyword == "v") {
            parseVertex(tokens);
        } else if (keyword == "f") {
            parseFace(tokens);
        } else if (keyword == "t") {
            parseTag(tokens);
        } else if (keyword == "vt") {
            parseTextureCoordinate(tokens);
        } else if (keyword == "vn" || keyword == "o" || keyword == "g" || keyword == "s" || keyword == "usemtl" ||
                   keyword == "mtllib") {
            // Normals, grouping and materials do not affect the cage.
        } else {
            fail("unknown statement " + quote(keyword));
        }
    }

    void parseVertex(const std::vector<std::string_view>& tokens) {
        if (tokens.size() != 4 && tokens.size() != 5) fail("'v' expects 3 coordinates (and an optional w)");
        Eigen::Vector3d position;
        for (int i = 0; i < 3; ++i) {
            double value = 0.0;
            if (!parseReal(tokens[static_cast<size_t>(i) + 1], value))
                fail("non-numeric coordinate " + quote(tokens[static_cast<size_t>(i) + 1]));
            if (!std::isfinite(value)) fail("coordinate " + quote(tokens[static_cast<size_t>(i) + 1]) + " is not finite");
            position[i] = value;
        }
        double w = 0.0;
        if (tokens.size() == 5 && !parseReal(tokens[4], w)) fail("non-numeric w " + quote(tokens[4]));
        if (mesh_.positions.size() >= static_cast<size_t>(INT32_MAX)) fail("too many vertices");
        mesh_.positions.push_back(position);
    }

    // `vt u [v [w]]`: (u, v), v = 0 when absent.
    void parseTextureCoordinate(const std::vector<std::string_view>& tokens) {
        if (tokens.size() < 2 || tokens.size() > 4) fail("'vt' expects 1 to 3 coordinates");
        Eigen::Vector2d uv(0.0, 0.0);
        for (size_t i = 1; i < tokens.size(); ++i) {
            double value = 0.0;
            if (!parseReal(tokens[i], value)) fail("non-numeric texture coordinate " + quote(tokens[i]));
            if (!std::isfinite(value)) fail("texture coordinate " + quote(tokens[i]) + " is not finite");
            if (i < 3) uv[static_cast<int>(i) - 1] = value;
        }
        if (mesh_.uvs.size() >= static_cast<size_t>(INT32_MAX)) fail("too many texture coordinates");
        mesh_.uvs.push_back(uv);
    }

    // A 1-based OBJ index of `what` ("face" or "texture"): positive ones are
    // range-checked once the whole file is read (validateMesh); negative
    // ones are relative to the `count` read so far, as OBJ defines them.
    int objIndex(std::string_view text, long long index, long long count, const char* what, const char* things) {
        if (index == 0) fail(std::string(what) + " index 0 (OBJ indices start at 1)");
        if (index > INT32_MAX) fail(std::string(what) + " index " + quote(text) + " out of range");
        if (index > 0) return static_cast<int>(index - 1);
        if (index < -count)
            fail("relative " + std::string(what) + " index " + quote(text) + " out of range (" + std::to_string(count) +
                 " " + things + " so far)");
        return static_cast<int>(count + index);
    }

    // Forms v, v/vt, v//vn, v/vt/vn; v and vt are used (uv is -1 without vt).
    int parseFaceIndex(std::string_view token, int& uv) {
        std::string_view parts[3];
        int partCount = 0;
        size_t begin = 0;
        while (true) {
            size_t slash = token.find('/', begin);
            if (partCount == 3) fail("malformed face vertex " + quote(token));
            parts[partCount++] = token.substr(begin, slash == std::string_view::npos ? slash : slash - begin);
            if (slash == std::string_view::npos) break;
            begin = slash + 1;
        }
        long long ignored = 0, texture = 0;
        const bool hasTexture = partCount >= 2 && !parts[1].empty();
        const bool textureOk = !hasTexture ? (partCount < 2 || partCount == 3) : parseInt(parts[1], texture);
        const bool normalOk = partCount < 3 || parseInt(parts[2], ignored);
        long long index = 0;
        if (!parseInt(parts[0], index) || !textureOk || !normalOk) fail("malformed face vertex " + quote(token));
        uv = hasTexture ? objIndex(parts[1], texture, static_cast<long long>(mesh_.uvs.size()), "texture",
                                   "texture coordinates")
                        : -1;
        return objIndex(parts[0], index, static_cast<long long>(mesh_.positions.size()), "face", "vertices");
    }

    void parseFace(const std::vector<std::string_view>& tokens) {
        const size_t count = tokens.size() - 1;
        if (count < 3) fail("face with " + std::to_string(count) + " vertices (at least 3)");
        if (count > static_cast<size_t>(INT32_MAX)) fail("face too large");
        bool allUvs = true;
        for (size_t i = 1; i < tokens.size(); ++i) {
            int uv = -1;
            mesh_.faceVertexIndices.push_back(parseFaceIndex(tokens[i], uv));
            faceUvs_.push_back(uv);
            allUvs = allUvs && uv >= 0;
        }
        // The channel holds while every face has texture indices on every corner.
        anyFaceWithUvs_ = anyFaceWithUvs_ || allUvs;
        if (allUvs && firstFaceWithoutUvs_ == 0) {
            mesh_.faceUvIndices.insert(mesh_.faceUvIndices.end(), faceUvs_.begin(), faceUvs_.end());
        } else if (firstFaceWithoutUvs_ == 0) {
            firstFaceWithoutUvs_ = lineNumber_;
        }
        faceUvs_.clear();
        mesh_.faceVertexCounts.push_back(static_cast<int>(count));
        lines_.face.push_back(lineNumber_);
    }

    // `t name ints/floats/strings values...`, the format of OpenSubdiv's
    // shape_utils: the three counts must match the number of values.
    void parseTag(const std::vector<std::string_view>& tokens) {
        if (tokens.size() < 3) fail("malformed tag: expected 't name ints/floats/strings values...'");
        const std::string_view tagName = tokens[1];
        long long counts[3] = {0, 0, 0};
        {
            std::string_view text = tokens[2];
            for (int i = 0; i < 3; ++i) {
                size_t slash = text.find('/');
                std::string_view part = (i < 2) ? text.substr(0, slash) : text;
                if ((i < 2 && slash == std::string_view::npos) || !parseInt(part, counts[i]) || counts[i] < 0)
                    fail("malformed tag counts " + quote(tokens[2]) + " (expected ints/floats/strings)");
                if (i < 2) text.remove_prefix(slash + 1);
            }
        }
        const long long valueCount = (counts[0] > INT32_MAX || counts[1] > INT32_MAX || counts[2] > INT32_MAX)
                                         ? -1  // summing could overflow; it cannot match anyway
                                         : counts[0] + counts[1] + counts[2];
        if (valueCount != static_cast<long long>(tokens.size()) - 3)
            fail("tag " + quote(tagName) + " declares " + std::to_string(counts[0]) + "/" + std::to_string(counts[1]) +
                 "/" + std::to_string(counts[2]) + " values but has " + std::to_string(tokens.size() - 3));

        std::vector<int> ints;
        std::vector<float> floats;
        std::vector<std::string_view> strings;
        size_t next = 3;
        for (long long i = 0; i < counts[0]; ++i, ++next) {
            long long value = 0;
            if (!parseInt(tokens[next], value) || value < INT32_MIN || value > INT32_MAX)
                fail("tag " + quote(tagName) + ": bad integer " + quote(tokens[next]));
            ints.push_back(static_cast<int>(value));
        }
        for (long long i = 0; i < counts[1]; ++i, ++next) {
            double value = 0.0;
            if (!parseReal(tokens[next], value)) fail("tag " + quote(tagName) + ": bad number " + quote(tokens[next]));
            if (!std::isfinite(value) || std::fabs(value) > 3.0e38)
                fail("tag " + quote(tagName) + ": value " + quote(tokens[next]) + " is not a finite float");
            floats.push_back(static_cast<float>(value));
        }
        for (long long i = 0; i < counts[2]; ++i, ++next) strings.push_back(tokens[next]);

        auto expect = [&](bool ok, const char* form) {
            if (!ok) fail("tag " + quote(tagName) + " expects " + form);
        };
        if (tagName == "crease") {
            // Pairs of vertex indices; one sharpness for all pairs or one per pair.
            expect(ints.size() >= 2 && ints.size() % 2 == 0 && strings.empty() &&
                       (floats.size() == 1 || floats.size() == ints.size() / 2),
                   "2N/1/0 or 2N/N/0 (vertex pairs, sharpness)");
            for (size_t i = 0; i < ints.size(); i += 2) {
                // Sharpness and indices are checked by validateMesh, with this line.
                float sharpness = floats.size() == 1 ? floats[0] : floats[i / 2];
                mesh_.creases.push_back({ints[i], ints[i + 1], sharpness});
                lines_.crease.push_back(lineNumber_);
            }
        } else if (tagName == "corner") {
            expect(!ints.empty() && strings.empty() && (floats.size() == 1 || floats.size() == ints.size()),
                   "N/1/0 or N/N/0 (vertices, sharpness)");
            for (size_t i = 0; i < ints.size(); ++i) {
                float sharpness = floats.size() == 1 ? floats[0] : floats[i];
                mesh_.corners.push_back({ints[i], sharpness});
                lines_.corner.push_back(lineNumber_);
            }
        } else if (tagName == "hole") {
            expect(!ints.empty() && floats.empty() && strings.empty(), "N/0/0 (face indices)");
            for (int face : ints) {
                mesh_.holes.push_back(face);
                lines_.hole.push_back(lineNumber_);
            }
        } else if (tagName == "interpolateboundary") {
            expect(ints.size() == 1 && floats.empty() && strings.empty(), "1/0/0 (mode)");
            if (ints[0] < 0 || ints[0] > 2)
                fail("interpolateboundary mode " + std::to_string(ints[0]) +
                     " (0 none, 1 edge-only, 2 edge-and-corner)");
            mesh_.boundaryInterpolation = static_cast<BoundaryInterpolation>(ints[0]);
        } else if (tagName == "creasemethod") {
            expect(ints.empty() && floats.empty() && strings.size() == 1, "0/0/1 (normal or chaikin)");
            if (strings[0] == "chaikin") {
                mesh_.chaikinCreases = true;
            } else if (strings[0] == "normal") {
                mesh_.chaikinCreases = false;
            } else {
                fail("creasemethod " + quote(strings[0]) + " (expected normal or chaikin)");
            }
        } else if (tagName == "facevaryinginterpolateboundary") {
            expect(ints.size() == 1 && floats.empty() && strings.empty(), "1/0/0 (mode)");
            if (ints[0] < 0 || ints[0] > 5)
                fail("facevaryinginterpolateboundary mode " + std::to_string(ints[0]) + " (0 to 5)");
            mesh_.faceVaryingInterpolation = static_cast<FaceVaryingInterpolation>(ints[0]);
        } else if (tagName == "smoothtriangles" || tagName == "vertexedit" || tagName == "edgeedit" || tagName == "faceedit") {
            warnOnce(std::string(tagName));
        } else {
            fail("unknown tag " + quote(tagName));
        }
    }

    // One warning line per ignored tag kind, naming its first occurrence.
    void warnOnce(const std::string& tagName) {
        if (std::find(warnedTags_.begin(), warnedTags_.end(), tagName) != warnedTags_.end()) return;
        warnedTags_.push_back(tagName);
        const bool edit = tagName == "vertexedit" || tagName == "edgeedit" || tagName == "faceedit";
        mesh_.warnings.push_back(mesh_.name + ":" + std::to_string(lineNumber_) + ": tag '" + tagName + "' ignored (" +
                                 (edit ? "hierarchical edits are not supported" : "not supported by osdg2") + ")");
    }

    std::istream& in_;
    Mesh mesh_;
    SourceLines lines_;
    std::vector<std::string> warnedTags_;
    std::vector<int> faceUvs_;      // the current face's texture indices
    int firstFaceWithoutUvs_ = 0;  // line of the first face without texture indices, 0 while none
    bool anyFaceWithUvs_ = false;
    int lineNumber_ = 0;
};

// === OpenSubdiv diagnostics

// Far reports through process-wide callbacks. Ours append to the capture of
// the current thread while createTopologyRefiner runs and print otherwise,
// as OpenSubdiv's defaults do. Throwing from the callback would unwind
// through OpenSubdiv and leak the half-built refiner, so we collect instead.
// They are installed once (Far's setters write a global unguarded, so
// installing them on every call raced between threads).
thread_local std::vector<std::string>* activeCapture = nullptr;

void onFarError(OpenSubdiv::Far::ErrorType, const char* message) {
    if (activeCapture) {
        activeCapture->emplace_back(message);
    } else {
        std::fprintf(stderr, "OpenSubdiv error: %s\n", message);
    }
}

void onFarWarning(const char* message) {
    if (activeCapture) {
        activeCapture->emplace_back(message);
    } else {
        std::fprintf(stderr, "OpenSubdiv warning: %s\n", message);
    }
}

class FarMessageCapture {
public:
    FarMessageCapture() : previous_(activeCapture) {
        static std::once_flag installed;
        std::call_once(installed, [] {
            OpenSubdiv::Far::SetErrorCallback(onFarError);
            OpenSubdiv::Far::SetWarningCallback(onFarWarning);
        });
        activeCapture = &messages;
    }
    ~FarMessageCapture() { activeCapture = previous_; }
    FarMessageCapture(const FarMessageCapture&) = delete;
    FarMessageCapture& operator=(const FarMessageCapture&) = delete;

    std::vector<std::string> messages;

private:
    std::vector<std::string>* previous_;
};

// OpenSubdiv messages may span lines; InputError messages must not.
std::string oneLine(std::string text) {
    for (char& c : text)
        if (c == '\n' || c == '\r') c = ' ';
    return text;
}

}  // namespace

// === Reading

Mesh readObj(const std::string& path) {
    std::ifstream file(path, std::ios::binary);
    if (!file) throw InputError(path + ": cannot open file");
    // The cage takes up to about twice the text's size (doubles and ints for
    // digits, vectors grown by doubling).
    std::error_code error;
    const std::uintmax_t size = std::filesystem::file_size(path, error);
    if (!error) {
        try {
            requireMemory(2 * static_cast<std::uint64_t>(size), "reading " + std::to_string(size) + " bytes of OBJ", "");
        } catch (const LimitError& limit) {
            throw InputError(path + ": " + limit.what());
        }
    }
    return parseObj(file, path);
}

Mesh parseObj(std::istream& in, const std::string& name) { return ObjParser(in, name).parse(); }

// === Refiner

// Contract. Builds a Catmark refiner from `mesh` (boundary interpolation and
// crease method from the mesh, creases/corners/holes as tags). Before calling
// OpenSubdiv it throws InputError "NAME: ..." for: no faces, a face with fewer
// than 3 vertices, a vertex index out of range, a face that repeats a vertex
// (degenerate edges), non-finite positions, a crease that is not an edge of
// any face or has a vertex out of range, negative or non-finite sharpness, a
// hole face out of range.
//
// Non-manifold topology is passed through to OpenSubdiv 3.5, which supports
// it (its regression shapes catmark_nonman_* and catmark_val2_nonman refine):
//   - an edge shared by more than two faces,
//   - an edge used twice in the same direction (inconsistently oriented
//     neighbours, duplicated faces), which OpenSubdiv tags non-manifold,
//   - a vertex whose faces form several fans (bow-tie vertices),
//   - unused vertices: they stay isolated vertices of every level.
// None of these is rejected here; OpenSubdiv treats them as sharp/boundary
// features. Only what OpenSubdiv itself refuses becomes an error: any
// Far::Error or Far::Warning raised while the factory runs (a face with more
// than Far::VALENCE_LIMIT vertices, a vertex of higher valence), and a null
// refiner, throw
// InputError "NAME: OpenSubdiv: <its message>".
std::unique_ptr<TopologyRefiner> createTopologyRefiner(const Mesh& mesh) {
    validateMesh(mesh, nullptr);

    Sdc::Options options;
    switch (mesh.boundaryInterpolation) {
    case BoundaryInterpolation::None: options.SetVtxBoundaryInterpolation(Sdc::Options::VTX_BOUNDARY_NONE); break;
    case BoundaryInterpolation::EdgeOnly:
        options.SetVtxBoundaryInterpolation(Sdc::Options::VTX_BOUNDARY_EDGE_ONLY);
        break;
    case BoundaryInterpolation::EdgeAndCorner:
        options.SetVtxBoundaryInterpolation(Sdc::Options::VTX_BOUNDARY_EDGE_AND_CORNER);
        break;
    }
    options.SetCreasingMethod(mesh.chaikinCreases ? Sdc::Options::CREASE_CHAIKIN : Sdc::Options::CREASE_UNIFORM);
    options.SetFVarLinearInterpolation(
        static_cast<Sdc::Options::FVarLinearInterpolation>(static_cast<int>(mesh.faceVaryingInterpolation)));

    std::vector<int> creaseVertexPairs, cornerVertices;
    std::vector<float> creaseWeights, cornerWeights;
    for (const Mesh::Crease& crease : mesh.creases) {
        creaseVertexPairs.push_back(crease.vertex0);
        creaseVertexPairs.push_back(crease.vertex1);
        creaseWeights.push_back(crease.sharpness);
    }
    for (const Mesh::Corner& corner : mesh.corners) {
        cornerVertices.push_back(corner.vertex);
        cornerWeights.push_back(corner.sharpness);
    }

    TopologyDescriptor descriptor;
    descriptor.numVertices = static_cast<int>(mesh.positions.size());
    descriptor.numFaces = mesh.faceCount();
    descriptor.numVertsPerFace = mesh.faceVertexCounts.data();
    descriptor.vertIndicesPerFace = mesh.faceVertexIndices.data();
    descriptor.numCreases = static_cast<int>(mesh.creases.size());
    descriptor.creaseVertexIndexPairs = creaseVertexPairs.data();
    descriptor.creaseWeights = creaseWeights.data();
    descriptor.numCorners = static_cast<int>(mesh.corners.size());
    descriptor.cornerVertexIndices = cornerVertices.data();
    descriptor.cornerWeights = cornerWeights.data();
    descriptor.numHoles = static_cast<int>(mesh.holes.size());
    descriptor.holeIndices = mesh.holes.data();
    TopologyDescriptor::FVarChannel uvChannel;
    if (!mesh.faceUvIndices.empty()) {
        uvChannel.numValues = static_cast<int>(mesh.uvs.size());
        uvChannel.valueIndices = mesh.faceUvIndices.data();
        descriptor.numFVarChannels = 1;
        descriptor.fvarChannels = &uvChannel;
    }

    using Factory = TopologyRefinerFactory<TopologyDescriptor>;
    Factory::Options factoryOptions(Sdc::SCHEME_CATMARK, options);
    factoryOptions.validateFullTopology = true;

    std::unique_ptr<TopologyRefiner> refiner;
    std::vector<std::string> messages;
    {
        FarMessageCapture capture;
        refiner.reset(Factory::Create(descriptor, factoryOptions));
        messages = std::move(capture.messages);
    }
    if (!messages.empty()) throw InputError(mesh.name + ": OpenSubdiv: " + oneLine(messages.front()));
    if (!refiner) throw InputError(mesh.name + ": OpenSubdiv could not build the topology");
    return refiner;
}

// === Default mesh

// A decagonal prism whose caps are fans of five quads: closed, manifold, all
// quads, with extraordinary vertices of valence 5 (the two cap centres) and
// 3 (the ten ring vertices not joined to a centre); the other ten have
// valence 4. 22 vertices, 20 faces.
Mesh defaultMesh() {
    constexpr int ringSize = 10;
    constexpr double pi = 3.14159265358979323846;
    Mesh mesh;
    mesh.name = "<embedded default>";
    // 0..9: top ring (z = +1), 10..19: bottom ring (z = -1), 20/21: centres.
    for (double z : {1.0, -1.0})
        for (int i = 0; i < ringSize; ++i) {
            const double angle = 2.0 * pi * i / ringSize;
            mesh.positions.emplace_back(std::cos(angle), std::sin(angle), z);
        }
    const int topCentre = 2 * ringSize, bottomCentre = 2 * ringSize + 1;
    mesh.positions.emplace_back(0.0, 0.0, 1.0);
    mesh.positions.emplace_back(0.0, 0.0, -1.0);

    // Counter-clockwise seen from outside.
    auto addQuad = [&](int a, int b, int c, int d) {
        mesh.faceVertexCounts.push_back(4);
        mesh.faceVertexIndices.insert(mesh.faceVertexIndices.end(), {a, b, c, d});
    };
    auto top = [](int i) { return i % ringSize; };
    auto bottom = [](int i) { return ringSize + i % ringSize; };
    for (int k = 0; k < ringSize; k += 2) {
        addQuad(topCentre, top(k), top(k + 1), top(k + 2));
        addQuad(bottomCentre, bottom(k + 2), bottom(k + 1), bottom(k));
    }
    for (int i = 0; i < ringSize; ++i) addQuad(bottom(i), bottom(i + 1), top(i + 1), top(i));
    return mesh;
}


namespace {
struct RefinedPoint {
    double p[3];
    void Clear(void* = nullptr) { p[0] = p[1] = p[2] = 0.0; }
    void AddWithWeight(const RefinedPoint& source, double weight) {
        for (int c = 0; c < 3; ++c) p[c] += weight * source.p[c];
    }
};
}  // namespace

Mesh refineUniformly(const Mesh& mesh, int levels) {
    if (levels == 0) return mesh;
    const auto refiner = createTopologyRefiner(mesh);
    refiner->RefineUniform(OpenSubdiv::Far::TopologyRefiner::UniformOptions(levels));
    std::vector<RefinedPoint> points(refiner->GetNumVerticesTotal());
    for (std::size_t v = 0; v < mesh.positions.size(); ++v)
        for (int c = 0; c < 3; ++c) points[v].p[c] = mesh.positions[v][c];
    const OpenSubdiv::Far::PrimvarRefinerReal<double> primvar(*refiner);
    RefinedPoint* source = points.data();
    for (int level = 1; level <= levels; ++level) {
        RefinedPoint* destination = source + refiner->GetLevel(level - 1).GetNumVertices();
        primvar.Interpolate(level, source, destination);
        source = destination;
    }
    const OpenSubdiv::Far::TopologyLevel& last = refiner->GetLevel(levels);
    Mesh cage;
    cage.name = mesh.name + " refined uniformly " + std::to_string(levels) + "x";
    cage.boundaryInterpolation = mesh.boundaryInterpolation;
    cage.positions.resize(last.GetNumVertices());
    for (int v = 0; v < last.GetNumVertices(); ++v)
        cage.positions[v] = Eigen::Vector3d(source[v].p[0], source[v].p[1], source[v].p[2]);
    cage.faceVertexCounts.reserve(last.GetNumFaces());
    for (int f = 0; f < last.GetNumFaces(); ++f) {
        const OpenSubdiv::Far::ConstIndexArray vertices = last.GetFaceVertices(f);
        cage.faceVertexCounts.push_back(vertices.size());
        cage.faceVertexIndices.insert(cage.faceVertexIndices.end(), vertices.begin(), vertices.end());
    }
    return cage;
}

}  // namespace osdg2::far
