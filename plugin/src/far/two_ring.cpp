// The 2-ring of an extraordinary vertex in CapStencil's labels.
#include "osdg2/far/patch_table.h"

#include <map>

namespace osdg2::far {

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

}  // namespace

std::string gatherTwoRing(const Far::TopologyLevel& level, Index vertex, TwoRing& ring) {
    const Far::ConstIndexArray vertexFaces = level.GetVertexFaces(vertex);
    const Far::ConstLocalIndexArray locals = level.GetVertexFaceLocalIndices(vertex);
    const int n = vertexFaces.size();
    ring = TwoRing();
    ring.valence = n;
    ring.points.assign(6 * n + 1, Far::INDEX_INVALID);
    ring.points[0] = vertex;
    // F_(k+1) is the face whose a01 is F_k's a10 (sharing rule a^k_10 = a^(k+1)_01).
    std::map<Index, int> byPrevious;
    for (int f = 0; f < n; ++f) {
        const Far::ConstIndexArray fv = level.GetFaceVertices(vertexFaces[f]);
        if (fv.size() != 4) return "a face at the vertex is not a quad";
        byPrevious[fv[(locals[f] + 3) % 4]] = f;
    }
    int f = 0;
    for (int k = 0; k < n; ++k) {
        const Index face = vertexFaces[f];
        const int c = locals[f];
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
        const Index labels[6] = {a10, a20, a11, a12, a21, dv[(r + 2) % 4]};
        for (int m = 0; m < 6; ++m) ring.points[1 + 6 * k + m] = labels[m];
        ring.faces.push_back(face);
        ring.corners.push_back(c);
        ring.around.push_back({g, h, d});
        const auto next = byPrevious.find(a10);
        if (next == byPrevious.end()) return "faces around the vertex do not close";
        f = next->second;
        if (k + 1 < n && f == 0) return "faces around the vertex do not close";
    }
    if (f != 0) return "faces around the vertex do not close";
    for (int k = 0; k < n; ++k) {  // a^k_20 = a^(k+1)_02 closes the second ring
        const Far::ConstIndexArray hv = level.GetFaceVertices(ring.around[(k + 1) % n][1]);
        const Index a01 = ring.points[1 + 6 * k];
        if (hv[(indexIn(hv, a01) + 3) % 4] != ring.points[1 + 6 * k + 1]) return "2-ring is not a quad grid";
    }
    return "";
}

}  // namespace osdg2::far
