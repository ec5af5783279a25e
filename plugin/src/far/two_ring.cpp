// The 2-rings of extraordinary vertices in the stencils' labels: the cyclic
// one of an interior vertex (CapStencil) and the fans of a boundary or crease
// vertex (BoundaryCapStencil).
#include "osdg2/far/patch_table.h"

#include <opensubdiv/sdc/crease.h>

#include <map>

namespace osdg2::far {

namespace Far = OpenSubdiv::Far;

namespace {

using Index = Far::Index;

int indexIn(const Far::ConstIndexArray& array, Index value) {
    for (int i = 0; i < array.size(); ++i)
        if (array[i] == value) return i;
    return -1;
}

Index otherFace(const Far::TopologyLevel& level, Index v0, Index v1, Index face) {
    const Index edge = level.FindEdge(v0, v1);
    if (edge == Far::INDEX_INVALID) return Far::INDEX_INVALID;
    const Far::ConstIndexArray faces = level.GetEdgeFaces(edge);
    if (faces.size() != 2) return Far::INDEX_INVALID;
    return faces[0] == face ? faces[1] : faces[0];
}

// The faces at the vertex: F_(k+1) is the face whose a01 is F_k's a10
// (sharing rule a^k_10 = a^(k+1)_01), keyed here by that a01.
struct VertexFaces {
    Far::ConstIndexArray faces;
    Far::ConstLocalIndexArray corners;
    std::map<Index, int> byPrevious;
};
std::string vertexFaces(const Far::TopologyLevel& level, Index vertex, VertexFaces& out) {
    out.faces = level.GetVertexFaces(vertex);
    out.corners = level.GetVertexFaceLocalIndices(vertex);
    for (int f = 0; f < out.faces.size(); ++f) {
        const Far::ConstIndexArray fv = level.GetFaceVertices(out.faces[f]);
        if (fv.size() != 4) return "a face at the vertex is not a quad";
        out.byPrevious[fv[(out.corners[f] + 3) % 4]] = f;
    }
    return "";
}

// Sector k of a 2-ring on face `face` with a00 at corner `c`: the six labels
// (1,0),(2,0),(1,1),(1,2),(2,1),(2,2) written to `labels`, the faces across
// u = 1, across v = 1 and at the corner (1,1) appended to the ring, and a^k_02
// (the next sector's a20, or a fan's a^(-1)_20) returned in `a02`.
std::string gatherSector(const Far::TopologyLevel& level, Index face, int c, Index* labels, Index& a02, TwoRing& ring) {
    const Far::ConstIndexArray fv = level.GetFaceVertices(face);
    const Index a10 = fv[(c + 1) % 4], a11 = fv[(c + 2) % 4], a01 = fv[(c + 3) % 4];
    const Index g = otherFace(level, a10, a11, face), h = otherFace(level, a11, a01, face);
    if (g == Far::INDEX_INVALID || h == Far::INDEX_INVALID) return "2-ring incomplete at the isolation level";
    const Far::ConstIndexArray gv = level.GetFaceVertices(g), hv = level.GetFaceVertices(h);
    if (gv.size() != 4 || hv.size() != 4) return "2-ring has a non-quad face";
    const int p = indexIn(gv, a11), q = indexIn(hv, a01);
    if (gv[(p + 1) % 4] != a10 || hv[(q + 1) % 4] != a11) return "2-ring orientation is inconsistent";
    const Index a20 = gv[(p + 2) % 4], a21 = gv[(p + 3) % 4], a12 = hv[(q + 2) % 4];
    const Index d = otherFace(level, a11, a21, g);
    if (d == Far::INDEX_INVALID) return "2-ring incomplete at the isolation level";
    const Far::ConstIndexArray dv = level.GetFaceVertices(d);
    const int r = indexIn(dv, a11);
    if (dv.size() != 4 || dv[(r + 1) % 4] != a21 || dv[(r + 3) % 4] != a12) return "2-ring is not a quad grid";
    const Index six[6] = {a10, a20, a11, a12, a21, dv[(r + 2) % 4]};
    std::copy(six, six + 6, labels);
    a02 = hv[(q + 3) % 4];
    ring.faces.push_back(face);
    ring.corners.push_back(c);
    ring.around.push_back({g, h, d});
    return "";
}

bool divides(const Far::TopologyLevel& level, Index edge) {
    return level.IsEdgeBoundary(edge) || level.GetEdgeSharpness(edge) >= OpenSubdiv::Sdc::Crease::SHARPNESS_INFINITE;
}

}  // namespace

std::string gatherTwoRing(const Far::TopologyLevel& level, Index vertex, TwoRing& ring) {
    VertexFaces around;
    if (std::string why = vertexFaces(level, vertex, around); !why.empty()) return why;
    const int n = around.faces.size();
    ring = TwoRing();
    ring.valence = n;
    ring.points.assign(6 * n + 1, Far::INDEX_INVALID);
    ring.points[0] = vertex;
    std::vector<Index> a02(n);
    int f = 0;
    for (int k = 0; k < n; ++k) {
        if (std::string why = gatherSector(level, around.faces[f], around.corners[f], &ring.points[1 + 6 * k], a02[k], ring);
            !why.empty())
            return why;
        const auto next = around.byPrevious.find(ring.points[1 + 6 * k]);
        if (next == around.byPrevious.end()) return "faces around the vertex do not close";
        f = next->second;
        if (k + 1 < n && f == 0) return "faces around the vertex do not close";
    }
    if (f != 0) return "faces around the vertex do not close";
    for (int k = 0; k < n; ++k)  // a^k_20 = a^(k+1)_02 closes the second ring
        if (a02[(k + 1) % n] != ring.points[1 + 6 * k + 1]) return "2-ring is not a quad grid";
    return "";
}

int countDividingEdges(const Far::TopologyLevel& level, Index vertex) {
    int count = 0;
    for (Index edge : level.GetVertexEdges(vertex)) count += divides(level, edge);
    return count;
}

std::string gatherBoundaryFans(const Far::TopologyLevel& level, Index vertex, std::vector<TwoRing>& fans) {
    fans.clear();
    VertexFaces around;
    if (std::string why = vertexFaces(level, vertex, around); !why.empty()) return why;
    // A fan starts at every face whose edge a00 - a01 divides.
    for (int start = 0; start < around.faces.size(); ++start) {
        const Far::ConstIndexArray sv = level.GetFaceVertices(around.faces[start]);
        if (!divides(level, level.FindEdge(vertex, sv[(around.corners[start] + 3) % 4]))) continue;
        TwoRing fan;
        fan.fan = true;
        fan.points = {vertex, sv[(around.corners[start] + 3) % 4], Far::INDEX_INVALID};
        int f = start;
        for (int k = 0;; ++k) {
            if (k == around.faces.size()) return "the fan does not end at a boundary or crease edge";
            fan.points.resize(3 + 6 * (k + 1), Far::INDEX_INVALID);
            Index a02 = Far::INDEX_INVALID;
            if (std::string why =
                    gatherSector(level, around.faces[f], around.corners[f], &fan.points[3 + 6 * k], a02, fan);
                !why.empty())
                return why;
            if (k == 0) {
                fan.points[2] = a02;  // a^(-1)_20: the boundary point after e_0
            } else if (a02 != fan.points[3 + 6 * (k - 1) + 1]) {
                return "2-ring is not a quad grid";  // a^(k-1)_20 = a^k_02
            }
            const Index a10 = fan.points[3 + 6 * k];
            if (divides(level, level.FindEdge(vertex, a10))) break;
            const auto next = around.byPrevious.find(a10);
            if (next == around.byPrevious.end()) return "faces around the vertex do not close";
            f = next->second;
        }
        fan.valence = static_cast<int>(fan.faces.size());
        fans.push_back(std::move(fan));
    }
    if (fans.empty()) return "no boundary or crease edge at the vertex";
    return "";
}

}  // namespace osdg2::far
