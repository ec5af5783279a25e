// Watertightness of a triangle mesh whose vertices are not merged: weld the
// vertices within a tolerance, then every triangle edge of a closed surface
// must be shared by exactly two triangles (tessellation_test, vulkan_test).
#pragma once

#include <Eigen/Dense>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <map>
#include <unordered_map>
#include <vector>

namespace osdg2::test {

struct EdgeReport {
    int vertices = 0;        // after welding
    int triangles = 0;
    int degenerate = 0;      // triangles with two corners welded together
    int edges = 0;           // distinct welded edges
    int open = 0;            // edges of one triangle: cracks (or the boundary of an open surface)
    int overShared = 0;      // edges of three or more triangles
    int misoriented = 0;     // edges of two triangles that run along it the same way
    double largestWeld = 0;  // largest distance of a vertex from the representative it was welded to
    bool closedManifold() const { return degenerate == 0 && open == 0 && overShared == 0 && edges > 0; }
};

// Welds vertices closer than `tolerance` (greedily: each vertex joins the
// first earlier representative within the tolerance, searched in the 27
// neighbouring cells of a grid of that spacing) and counts the triangles on
// each welded edge.
inline EdgeReport checkEdges(const std::vector<Eigen::Vector3d>& positions, const std::vector<std::uint32_t>& indices,
                             double tolerance) {
    struct CellHash {
        std::size_t operator()(const std::array<long long, 3>& c) const {
            return static_cast<std::size_t>(c[0] * 73856093LL ^ c[1] * 19349663LL ^ c[2] * 83492791LL);
        }
    };
    std::unordered_map<std::array<long long, 3>, std::vector<int>, CellHash> cells;
    std::vector<Eigen::Vector3d> representatives;
    std::vector<int> welded(positions.size());
    EdgeReport report;
    for (std::size_t v = 0; v < positions.size(); ++v) {
        std::array<long long, 3> cell;
        for (int c = 0; c < 3; ++c) cell[c] = static_cast<long long>(std::floor(positions[v][c] / tolerance));
        int found = -1;
        for (int dx = -1; dx <= 1 && found < 0; ++dx)
            for (int dy = -1; dy <= 1 && found < 0; ++dy)
                for (int dz = -1; dz <= 1 && found < 0; ++dz) {
                    const auto near = cells.find({cell[0] + dx, cell[1] + dy, cell[2] + dz});
                    if (near == cells.end()) continue;
                    for (int r : near->second)
                        if ((representatives[r] - positions[v]).norm() <= tolerance) {
                            found = r;
                            report.largestWeld = std::max(report.largestWeld, (representatives[r] - positions[v]).norm());
                            break;
                        }
                }
        if (found < 0) {
            found = static_cast<int>(representatives.size());
            representatives.push_back(positions[v]);
            cells[cell].push_back(found);
        }
        welded[v] = found;
    }
    report.vertices = static_cast<int>(representatives.size());
    report.triangles = static_cast<int>(indices.size() / 3);
    std::map<std::pair<int, int>, std::pair<int, int>> edges;  // triangles along (low, high), along (high, low)
    for (std::size_t t = 0; t + 2 < indices.size(); t += 3) {
        const int a = welded[indices[t]], b = welded[indices[t + 1]], c = welded[indices[t + 2]];
        if (a == b || b == c || c == a) {
            ++report.degenerate;
            continue;
        }
        for (const auto& [x, y] : {std::make_pair(a, b), std::make_pair(b, c), std::make_pair(c, a)})
            x < y ? ++edges[{x, y}].first : ++edges[{y, x}].second;
    }
    report.edges = static_cast<int>(edges.size());
    for (const auto& [edge, count] : edges) {
        const int total = count.first + count.second;
        if (total == 1) ++report.open;
        if (total > 2) ++report.overShared;
        if (total == 2 && count.first != 1) ++report.misoriented;
    }
    return report;
}

}  // namespace osdg2::test
