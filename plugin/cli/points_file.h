// The points file of `osdg2 eval`: lines `face u v` (ptex face, u and v in
// [0,1]); blank lines and `#` comments skipped.
#pragma once

#include <istream>
#include <string>
#include <vector>

namespace osdg2::cli {

struct EvalPoint {
    int face;
    double u, v;
    int line;  // in the points file
};

// Parses the points of `in`; every problem is a std::runtime_error
// "NAME:LINE: message" on one line (tokens quoted, unprintable bytes as '?',
// long ones cut), `numPtexFaces` bounding the face index. Reentrant.
std::vector<EvalPoint> parsePoints(std::istream& in, const std::string& name, int numPtexFaces);
// The same from a file; "PATH: cannot open points file" when it cannot be read.
std::vector<EvalPoint> readPoints(const std::string& path, int numPtexFaces);

}  // namespace osdg2::cli
