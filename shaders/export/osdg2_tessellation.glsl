// osdg2 export: the tessellation rule (docs/export-format.md, "Watertight
// tessellation"), as osdg2_export::tessellationVertex and
// tessellationTriangle in tools/export_reader/osdg2_export_reader.h.
// N samples per patch side; per patch osdg2VertexCount(N) vertex slots and
// osdg2TriangleCount(N) triangle slots; unused triangle slots are (0, 0, 0).

int osdg2VertexCount(int n) { return n * n + 4 * (n - 1); }
int osdg2TriangleCount(int n) { return 2 * (n - 1) * (n - 1) + 4 * (n - 1); }

float osdg2GridParameter(int i, int n) { return i == n - 1 ? 1.0 : float(i) / float(n - 1); }

// (s, t) of vertex slot `slot`: grid i*N + j at (i, j)/(N-1), then the
// midpoints (2k+1)/(2(N-1)) of edge e's segments at N*N + e(N-1) + k.
vec2 osdg2VertexParameter(int n, int slot) {
    const int grid = n * n;
    if (slot < grid) return vec2(osdg2GridParameter(slot / n, n), osdg2GridParameter(slot % n, n));
    const int edge = (slot - grid) / (n - 1), k = (slot - grid) % (n - 1);
    const float m = float(2 * k + 1) / float(2 * (n - 1));
    return edge == 0 ? vec2(m, 0.0) : edge == 1 ? vec2(1.0, m) : edge == 2 ? vec2(m, 1.0) : vec2(0.0, m);
}

// Entry `entry` (0..7) of a cell's outline: even entries its corners
// (i, j), (i+1, j), (i+1, j+1), (i, j+1), odd ones the midpoint of side
// (entry-1)/2 (0: t = 0, 1: s = 1, 2: t = 1, 3: s = 0).
uint osdg2OutlineEntry(int entry, int n, int i, int j) {
    const int side = entry / 2;
    if ((entry & 1) == 0) {
        const int di = (side == 1 || side == 2) ? 1 : 0, dj = side >= 2 ? 1 : 0;
        return uint((i + di) * n + j + dj);
    }
    return uint(n * n + side * (n - 1) + ((side & 1) == 0 ? i : j));
}

// Position q of the outline (the midpoints of the split sides only).
uint osdg2OutlineVertex(int q, uint split, int n, int i, int j) {
    uint vertex = 0u;
    int count = 0;
    [[unroll]] for (int entry = 0; entry < 8; ++entry) {
        const bool present = (entry & 1) == 0 || ((split >> uint(entry / 2)) & 1u) != 0u;
        if (present) {
            if (count == q) vertex = osdg2OutlineEntry(entry, n, i, j);
            ++count;
        }
    }
    return vertex;
}

// Vertex slots of triangle slot `slot` of a patch with transition mask
// `transition`: cell (i, j) with its split sides fanned from its first
// midpoint (or corner (i, j)); two fan triangles in the cell's slots
// 2(i(N-1) + j), +1, the others in the slots 2(N-1)^2 + e(N-1) + k of its
// split segments.
uvec3 osdg2TriangleVertices(int n, uint transition, int slot) {
    const int cells = (n - 1) * (n - 1);
    int i, j, fan;
    int edge = -1;
    if (slot < 2 * cells) {
        i = slot / 2 / (n - 1);
        j = (slot / 2) % (n - 1);
        fan = slot % 2;
    } else {
        edge = (slot - 2 * cells) / (n - 1);
        const int k = (slot - 2 * cells) % (n - 1);
        if (((transition >> uint(edge)) & 1u) == 0u) return uvec3(0u);
        i = edge == 1 ? n - 2 : edge == 3 ? 0 : k;
        j = edge == 0 ? 0 : edge == 2 ? n - 2 : k;
    }
    const uint split = (j == 0 ? transition & 1u : 0u) | (i == n - 2 ? transition & 2u : 0u) |
                       (j == n - 2 ? transition & 4u : 0u) | (i == 0 ? transition & 8u : 0u);
    if (edge >= 0) fan = 2 + bitCount(split & ((1u << uint(edge)) - 1u));
    const int size = 4 + bitCount(split);
    // The first midpoint's place in the outline: after the corners of the sides up to its own.
    const int apex = split == 0u ? 0 : findLSB(split) + 1;
    return uvec3(osdg2OutlineVertex(apex, split, n, i, j), osdg2OutlineVertex((apex + fan + 1) % size, split, n, i, j),
                 osdg2OutlineVertex((apex + fan + 2) % size, split, n, i, j));
}
