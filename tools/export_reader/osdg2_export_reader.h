// Stand-alone reader for `osdg2 export --stencils` files (JSON or binary, as
// specified in docs/export-format.md) and a reference evaluator of the
// patches. Header-only, C++17, standard library only: no osdg2, no
// OpenSubdiv. Copy it into an engine as it is, or read it as the executable
// form of the format document.
//
//   osdg2_export::Table table = osdg2_export::readFile("car.bin");
//   std::vector<double> points = table.controlPoints(basePositions);  // xyz per base vertex
//   osdg2_export::Point p = table.evaluate(points, patch, u, v);     // u, v: ptex coordinates
#pragma once

#include <array>
#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <iterator>
#include <stdexcept>
#include <string>
#include <vector>

namespace osdg2_export {

enum class Kind { Regular = 0, Biseptic = 1, Gregory = 2 };

struct Patch {
    Kind kind = Kind::Regular;
    int degreeU = 3, degreeV = 3;  // -1 for Gregory patches
    int face = 0;                  // ptex face
    double u0 = 0, v0 = 0, size = 1;  // patch (s, t) -> ptex (u0 + s*size, v0 + t*size)
    int firstControlPoint = 0, numControlPoints = 0;  // into Table::patchControlPoints
};

using Point = std::array<double, 3>;

struct Table {
    int numBaseVertices = 0;
    // Stencil s: sizes[s] pairs (indices[k], weights[k]), k from offsets[s]; one stencil per control point.
    std::vector<int> sizes, offsets, indices;
    std::vector<double> weights;
    std::vector<Patch> patches;
    std::vector<int> patchControlPoints;

    int numControlPoints() const { return static_cast<int>(sizes.size()); }

    // Control points (xyz interleaved) from base positions (xyz interleaved,
    // numBaseVertices of them).
    std::vector<double> controlPoints(const std::vector<double>& basePositions) const;

    // Index of the patch containing ptex coordinates (u, v) of `face`, or -1.
    // A linear search: engines build their own map.
    int findPatch(int face, double u, double v) const;

    // Limit position of `patch` at ptex coordinates (u, v) of its face.
    Point evaluate(const std::vector<double>& points, int patch, double u, double v) const;
};

// Throw std::runtime_error naming the problem for unreadable or malformed files.
Table readJson(const std::string& text);
Table readBinary(const std::string& bytes);
// Binary if the file starts with the magic "OSDG2STN", JSON otherwise.
Table readFile(const std::string& path);

// === Bases (patch-local parameters s, t in [0,1])

// Tensor-product Bezier basis, w[i*(degreeV+1)+j] = B_i^du(s) B_j^dv(t), i the u index.
inline void bezierBasis(int degreeU, int degreeV, double s, double t, double w[]) {
    auto bernstein = [](int d, double x, double b[]) {
        // B_i^d(x) = C(d,i) (1-x)^(d-i) x^i.
        for (int i = 0; i <= d; ++i) {
            double c = 1.0;
            for (int k = 1; k <= i; ++k) c = c * (d - i + k) / k;
            b[i] = c * std::pow(1.0 - x, d - i) * std::pow(x, i);
        }
    };
    double bs[16], bt[16];
    bernstein(degreeU, s, bs);
    bernstein(degreeV, t, bt);
    for (int i = 0; i <= degreeU; ++i)
        for (int j = 0; j <= degreeV; ++j) w[i * (degreeV + 1) + j] = bs[i] * bt[j];
}

// OpenSubdiv's 20-point Gregory basis (Far::PatchDescriptor::GREGORY_BASIS):
// five points per corner, corners (0,0), (1,0), (1,1), (0,1), each group
// P, E+, E-, F+, F-. The 12 boundary points weigh as the bicubic Bezier points
// they stand for; the 4 interior Bezier points are rational blends of a face
// point pair, e.g. at corner 0: F = (s F0+ + t F0-) / (s + t).
inline void gregoryBasis(double s, double t, double w[20]) {
    static const int boundary[12] = {0, 1, 7, 5, 2, 6, 16, 12, 15, 17, 11, 10};
    static const int boundaryS[12] = {0, 1, 2, 3, 0, 3, 0, 3, 0, 1, 2, 3};
    static const int boundaryT[12] = {0, 0, 0, 0, 1, 1, 2, 2, 3, 3, 3, 3};
    static const int interior[8] = {3, 4, 8, 9, 13, 14, 18, 19};
    static const int interiorS[8] = {1, 1, 2, 2, 2, 2, 1, 1};
    static const int interiorT[8] = {1, 1, 1, 1, 2, 2, 2, 2};
    const double bs[4] = {(1 - s) * (1 - s) * (1 - s), 3 * s * (1 - s) * (1 - s), 3 * s * s * (1 - s), s * s * s};
    const double bt[4] = {(1 - t) * (1 - t) * (1 - t), 3 * t * (1 - t) * (1 - t), 3 * t * t * (1 - t), t * t * t};
    const double sc = 1 - s, tc = 1 - t;
    auto inverse = [](double d) { return d <= 0 ? 1.0 : 1.0 / d; };  // at a corner either blend will do
    const double d0 = inverse(s + t), d1 = inverse(sc + t), d2 = inverse(sc + tc), d3 = inverse(s + tc);
    const double g[8] = {s * d0, 1 - s * d0, t * d1, 1 - t * d1, sc * d2, 1 - sc * d2, tc * d3, 1 - tc * d3};
    for (int i = 0; i < 12; ++i) w[boundary[i]] = bs[boundaryS[i]] * bt[boundaryT[i]];
    for (int i = 0; i < 8; ++i) w[interior[i]] = bs[interiorS[i]] * bt[interiorT[i]] * g[i];
}

// === Table

inline std::vector<double> Table::controlPoints(const std::vector<double>& basePositions) const {
    if (basePositions.size() != 3 * static_cast<std::size_t>(numBaseVertices))
        throw std::invalid_argument("osdg2_export: expected " + std::to_string(numBaseVertices) + " base positions");
    std::vector<double> points(3 * sizes.size(), 0.0);
    for (std::size_t s = 0; s < sizes.size(); ++s)
        for (int k = offsets[s]; k < offsets[s] + sizes[s]; ++k)
            for (int c = 0; c < 3; ++c) points[3 * s + c] += weights[k] * basePositions[3 * indices[k] + c];
    return points;
}

inline int Table::findPatch(int face, double u, double v) const {
    for (std::size_t p = 0; p < patches.size(); ++p) {
        const Patch& patch = patches[p];
        if (patch.face == face && u >= patch.u0 && u <= patch.u0 + patch.size && v >= patch.v0 &&
            v <= patch.v0 + patch.size)
            return static_cast<int>(p);
    }
    return -1;
}

inline Point Table::evaluate(const std::vector<double>& points, int patch, double u, double v) const {
    const Patch& p = patches.at(patch);
    const double s = (u - p.u0) / p.size, t = (v - p.v0) / p.size;
    double w[256];
    if (p.kind == Kind::Gregory)
        gregoryBasis(s, t, w);
    else
        bezierBasis(p.degreeU, p.degreeV, s, t, w);
    Point result = {0, 0, 0};
    for (int k = 0; k < p.numControlPoints; ++k) {
        const int point = patchControlPoints[p.firstControlPoint + k];
        for (int c = 0; c < 3; ++c) result[c] += w[k] * points[3 * static_cast<std::size_t>(point) + c];
    }
    return result;
}

// === Validation shared by both formats

namespace detail {

inline void fail(const std::string& message) { throw std::runtime_error("osdg2_export: " + message); }

inline void validate(const Table& table) {
    const std::size_t stencils = table.sizes.size();
    if (table.offsets.size() != stencils) fail("sizes and offsets differ in length");
    if (table.weights.size() != table.indices.size()) fail("indices and weights differ in length");
    for (std::size_t s = 0; s < stencils; ++s)
        if (table.sizes[s] < 0 || table.offsets[s] < 0 ||
            static_cast<std::size_t>(table.offsets[s]) + table.sizes[s] > table.indices.size())
            fail("stencil " + std::to_string(s) + " runs outside the weights");
    for (int index : table.indices)
        if (index < 0 || index >= table.numBaseVertices) fail("stencil index outside the base vertices");
    for (int point : table.patchControlPoints)
        if (point < 0 || static_cast<std::size_t>(point) >= stencils) fail("patch control point out of range");
    for (const Patch& patch : table.patches) {
        const int expected = patch.kind == Kind::Gregory ? 20 : (patch.degreeU + 1) * (patch.degreeV + 1);
        if (patch.kind != Kind::Gregory && (patch.degreeU < 1 || patch.degreeU > 15 || patch.degreeV < 1 ||
                                            patch.degreeV > 15 || expected > 256))
            fail("patch degree out of range");
        if (patch.numControlPoints != expected || patch.firstControlPoint < 0 ||
            static_cast<std::size_t>(patch.firstControlPoint) + patch.numControlPoints >
                table.patchControlPoints.size())
            fail("patch control points do not match its kind");
        if (!(patch.size > 0)) fail("patch size must be positive");
    }
}

// A small pull parser for the JSON form: typed readers for the fields the
// format defines, skipping any other.
class JsonReader {
public:
    explicit JsonReader(const std::string& text) : text_(text) {}

    void expect(char c) {
        space();
        if (position_ >= text_.size() || text_[position_] != c) fail(std::string("JSON: expected '") + c + "'" + where());
        ++position_;
    }
    bool peek(char c) {
        space();
        return position_ < text_.size() && text_[position_] == c;
    }
    bool consume(char c) {
        if (!peek(c)) return false;
        ++position_;
        return true;
    }
    bool consumeWord(const char* word) {
        space();
        const std::size_t length = std::strlen(word);
        if (text_.compare(position_, length, word) != 0) return false;
        position_ += length;
        return true;
    }
    std::string string() {
        expect('"');
        std::string value;
        while (position_ < text_.size() && text_[position_] != '"') {
            char c = text_[position_++];
            if (c == '\\') {
                if (position_ >= text_.size()) break;
                c = text_[position_++];
                if (c == 'u') {  // \u00XX only: the writer escapes control characters this way
                    if (position_ + 4 > text_.size()) fail("JSON: bad escape" + where());
                    c = static_cast<char>(std::strtol(text_.substr(position_, 4).c_str(), nullptr, 16));
                    position_ += 4;
                } else if (c == 'n') {
                    c = '\n';
                } else if (c == 't') {
                    c = '\t';
                }
            }
            value += c;
        }
        expect('"');
        return value;
    }
    double number() {
        space();
        const char* start = text_.c_str() + position_;
        char* end = nullptr;
        const double value = std::strtod(start, &end);
        if (end == start) fail("JSON: expected a number" + where());
        position_ += static_cast<std::size_t>(end - start);
        return value;
    }
    int integer() {
        const double value = number();
        if (value != std::floor(value) || std::abs(value) > 2147483647.0) fail("JSON: expected an integer" + where());
        return static_cast<int>(value);
    }
    template <class T, class Read>
    std::vector<T> array(Read read) {
        std::vector<T> values;
        expect('[');
        if (consume(']')) return values;
        do values.push_back(read());
        while (consume(','));
        expect(']');
        return values;
    }
    std::vector<int> integers() { return array<int>([&] { return integer(); }); }
    std::vector<double> numbers() { return array<double>([&] { return number(); }); }
    // Calls field(key) for every key of an object; field reads the value.
    template <class Field>
    void object(Field field) {
        expect('{');
        if (consume('}')) return;
        do {
            const std::string key = string();
            expect(':');
            field(key);
        } while (consume(','));
        expect('}');
    }
    void skip() {
        space();
        if (peek('{')) {
            object([&](const std::string&) { skip(); });
        } else if (peek('[')) {
            expect('[');
            if (consume(']')) return;
            do skip();
            while (consume(','));
            expect(']');
        } else if (peek('"')) {
            string();
        } else if (!consumeWord("null") && !consumeWord("true") && !consumeWord("false")) {
            number();
        }
    }
    void end() {
        space();
        if (position_ != text_.size()) fail("JSON: trailing characters" + where());
    }

private:
    void space() {
        while (position_ < text_.size() && (text_[position_] == ' ' || text_[position_] == '\n' ||
                                            text_[position_] == '\r' || text_[position_] == '\t'))
            ++position_;
    }
    std::string where() const { return " at byte " + std::to_string(position_); }
    const std::string& text_;
    std::size_t position_ = 0;
};

// Little-endian fields from a byte string.
class BinaryReader {
public:
    explicit BinaryReader(const std::string& bytes) : bytes_(bytes) {}
    std::uint32_t u32() {
        need(4);
        std::uint32_t value = 0;
        for (int b = 0; b < 4; ++b)
            value |= static_cast<std::uint32_t>(static_cast<unsigned char>(bytes_[position_ + b])) << (8 * b);
        position_ += 4;
        return value;
    }
    int i32() { return static_cast<int>(static_cast<std::int32_t>(u32())); }
    double f64() {
        need(8);
        std::uint64_t bits = 0;
        for (int b = 0; b < 8; ++b)
            bits |= static_cast<std::uint64_t>(static_cast<unsigned char>(bytes_[position_ + b])) << (8 * b);
        position_ += 8;
        double value;
        std::memcpy(&value, &bits, sizeof value);
        return value;
    }
    std::string raw(std::size_t count) {
        need(count);
        position_ += count;
        return bytes_.substr(position_ - count, count);
    }
    // Guards against counts that claim more data than the file holds.
    void need(std::size_t count) const {
        if (count > bytes_.size() - position_) fail("binary: file is truncated");
    }
    std::size_t left() const { return bytes_.size() - position_; }

private:
    const std::string& bytes_;
    std::size_t position_ = 0;
};

}  // namespace detail

inline Table readJson(const std::string& text) {
    Table table;
    detail::JsonReader json(text);
    bool haveFormat = false;
    json.object([&](const std::string& key) {
        if (key == "format") {
            if (json.string() != "osdg2-stencils") detail::fail("JSON: format is not osdg2-stencils");
            haveFormat = true;
        } else if (key == "version") {
            if (json.integer() != 1) detail::fail("JSON: unsupported version");
        } else if (key == "base_vertices") {
            table.numBaseVertices = json.integer();
        } else if (key == "stencils") {
            json.object([&](const std::string& field) {
                if (field == "sizes") table.sizes = json.integers();
                else if (field == "offsets") table.offsets = json.integers();
                else if (field == "indices") table.indices = json.integers();
                else if (field == "weights") table.weights = json.numbers();
                else json.skip();
            });
        } else if (key == "patches") {
            table.patches = json.array<Patch>([&] {
                Patch patch;
                std::vector<int> points;
                json.object([&](const std::string& field) {
                    if (field == "kind") {
                        const std::string kind = json.string();
                        if (kind == "regular") patch.kind = Kind::Regular;
                        else if (kind == "biseptic") patch.kind = Kind::Biseptic;
                        else if (kind == "gregory") patch.kind = Kind::Gregory;
                        else detail::fail("JSON: unknown patch kind '" + kind + "'");
                    } else if (field == "degree") {
                        if (json.consumeWord("null")) {
                            patch.degreeU = patch.degreeV = -1;
                        } else {
                            const std::vector<int> degree = json.integers();
                            if (degree.size() != 2) detail::fail("JSON: degree must be [du,dv] or null");
                            patch.degreeU = degree[0];
                            patch.degreeV = degree[1];
                        }
                    } else if (field == "face") {
                        patch.face = json.integer();
                    } else if (field == "u0") {
                        patch.u0 = json.number();
                    } else if (field == "v0") {
                        patch.v0 = json.number();
                    } else if (field == "size") {
                        patch.size = json.number();
                    } else if (field == "cv") {
                        points = json.integers();
                    } else {
                        json.skip();
                    }
                });
                patch.firstControlPoint = static_cast<int>(table.patchControlPoints.size());
                patch.numControlPoints = static_cast<int>(points.size());
                table.patchControlPoints.insert(table.patchControlPoints.end(), points.begin(), points.end());
                return patch;
            });
        } else {
            json.skip();
        }
    });
    json.end();
    if (!haveFormat) detail::fail("JSON: no \"format\": \"osdg2-stencils\"");
    detail::validate(table);
    return table;
}

inline Table readBinary(const std::string& bytes) {
    Table table;
    detail::BinaryReader in(bytes);
    if (in.left() < 8 || in.raw(8) != "OSDG2STN") detail::fail("binary: bad magic");
    if (in.u32() != 1) detail::fail("binary: unsupported version");
    table.numBaseVertices = static_cast<int>(in.u32());
    const std::uint32_t stencils = in.u32(), entries = in.u32(), patches = in.u32(), points = in.u32();
    in.need(8ull * stencils + 12ull * entries + 48ull * patches + 4ull * points);
    table.sizes.resize(stencils);
    table.offsets.resize(stencils);
    table.indices.resize(entries);
    table.weights.resize(entries);
    for (int& size : table.sizes) size = in.i32();
    for (int& offset : table.offsets) offset = in.i32();
    for (int& index : table.indices) index = in.i32();
    for (double& weight : table.weights) weight = in.f64();
    table.patches.resize(patches);
    for (Patch& patch : table.patches) {
        const int kind = in.i32();
        if (kind < 0 || kind > 2) detail::fail("binary: unknown patch kind " + std::to_string(kind));
        patch.kind = static_cast<Kind>(kind);
        patch.degreeU = in.i32();
        patch.degreeV = in.i32();
        patch.face = in.i32();
        patch.u0 = in.f64();
        patch.v0 = in.f64();
        patch.size = in.f64();
        patch.firstControlPoint = in.i32();
        patch.numControlPoints = in.i32();
    }
    table.patchControlPoints.resize(points);
    for (int& point : table.patchControlPoints) point = in.i32();
    if (in.left() != 0) detail::fail("binary: trailing bytes");
    detail::validate(table);
    return table;
}

inline Table readFile(const std::string& path) {
    std::ifstream in(path, std::ios::binary);
    if (!in) detail::fail(path + ": cannot open");
    const std::string bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    return bytes.compare(0, 8, "OSDG2STN") == 0 ? readBinary(bytes) : readJson(bytes);
}

}  // namespace osdg2_export
