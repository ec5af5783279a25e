// The points file of `osdg2 eval` (points_file.h); fuzzed by
// tests/fuzz/points_fuzzer.cpp.
#include "points_file.h"

#include <cerrno>
#include <climits>
#include <cstdlib>
#include <fstream>
#include <sstream>
#include <stdexcept>

namespace osdg2::cli {

namespace {

// A token in a message: printable (other bytes as '?'), at most 32 characters.
std::string shown(const std::string& token) {
    constexpr std::size_t maxLength = 32;
    std::string out;
    for (std::size_t i = 0; i < token.size() && i < maxLength; ++i) {
        const unsigned char c = static_cast<unsigned char>(token[i]);
        out += (c >= 0x20 && c < 0x7f) ? static_cast<char>(c) : '?';
    }
    return token.size() > maxLength ? out + "..." : out;
}

std::string quote(const std::string& token) { return "'" + shown(token) + "'"; }

}  // namespace

std::vector<EvalPoint> parsePoints(std::istream& in, const std::string& name, int numPtexFaces) {
    std::vector<EvalPoint> points;
    std::string line;
    for (long long number = 1; std::getline(in, line); ++number) {
        const auto fail = [&](const std::string& message) {
            throw std::runtime_error(name + ":" + std::to_string(number) + ": " + message);
        };
        if (number > INT_MAX) fail("more than " + std::to_string(INT_MAX) + " lines");
        line = line.substr(0, line.find('#'));
        std::istringstream fields(line);
        std::vector<std::string> tokens;
        for (std::string token; fields >> token;) tokens.push_back(token);
        if (tokens.empty()) continue;
        if (tokens.size() != 3) fail("expected 'face u v', got " + std::to_string(tokens.size()) + " fields");
        errno = 0;
        char* end = nullptr;
        const long face = std::strtol(tokens[0].c_str(), &end, 10);
        if (*end != '\0' || errno == ERANGE) fail("face " + quote(tokens[0]) + " is not an integer");
        if (face < 0 || face >= numPtexFaces)
            fail("face " + shown(tokens[0]) + " out of range (" + std::to_string(numPtexFaces) + " ptex faces)");
        double uv[2];
        for (int c = 0; c < 2; ++c) {
            const char* coordinate = c == 0 ? "u" : "v";
            errno = 0;
            uv[c] = std::strtod(tokens[1 + c].c_str(), &end);
            if (*end != '\0' || errno == ERANGE) fail(std::string(coordinate) + " " + quote(tokens[1 + c]) + " is not a number");
            if (!(uv[c] >= 0.0 && uv[c] <= 1.0))
                fail(std::string(coordinate) + " = " + shown(tokens[1 + c]) + " is outside [0,1]");
        }
        points.push_back({static_cast<int>(face), uv[0], uv[1], static_cast<int>(number)});
    }
    if (in.bad()) throw std::runtime_error(name + ": read error");
    return points;
}

std::vector<EvalPoint> readPoints(const std::string& path, int numPtexFaces) {
    std::ifstream in(path, std::ios::binary);
    if (!in) throw std::runtime_error(path + ": cannot open points file");
    return parsePoints(in, path, numPtexFaces);
}

}  // namespace osdg2::cli
