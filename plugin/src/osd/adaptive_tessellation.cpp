#include "osdg2/osd/adaptive_tessellation.h"

#include "osdg2/far/export_table.h"

#include <array>
#include <cmath>
#include <map>
#include <stdexcept>
#include <tuple>

namespace osdg2::osd {

namespace {

float gridParameter(int i, int samples) { return static_cast<float>(static_cast<double>(i) / (samples - 1)); }

// A quadtree node of depth k of one ptex face: per corner, the patch inside
// the node that has it as a corner, and that patch's (s, t) there.
struct Node {
    std::array<TessellationSample, 4> corners{};
    std::array<bool, 4> found{false, false, false, false};
    std::array<std::uint32_t, 4> vertex{};  // the corners' vertex indices, once emitted
};
using NodeKey = std::tuple<int, long, long>;  // ptex face, node column, node row

// The node of depth k holding patch `p` (deeper than k); records the node's
// corners that are corners of p.
NodeKey visitDeepPatch(const far::PtexRange& range, int depth, int k, int p, std::map<NodeKey, Node>& nodes) {
    const double nodeSize = std::ldexp(range.size, depth - k);
    const long iu = static_cast<long>(std::floor(range.u0 / nodeSize));
    const long iv = static_cast<long>(std::floor(range.v0 / nodeSize));
    const NodeKey key{range.face, iu, iv};
    Node& node = nodes[key];
    // Corners (0,0), (1,0), (1,1), (0,1) of the node; every value here is a
    // dyadic rational, so the comparisons are exact.
    const double u0 = static_cast<double>(iu) * nodeSize, v0 = static_cast<double>(iv) * nodeSize;
    const double cornerU[4] = {u0, u0 + nodeSize, u0 + nodeSize, u0};
    const double cornerV[4] = {v0, v0, v0 + nodeSize, v0 + nodeSize};
    for (int c = 0; c < 4; ++c) {
        if (node.found[c]) continue;
        const double s = (cornerU[c] - range.u0) / range.size, t = (cornerV[c] - range.v0) / range.size;
        if ((s == 0.0 || s == 1.0) && (t == 0.0 || t == 1.0)) {
            node.corners[c] = {p, static_cast<float>(s), static_cast<float>(t)};
            node.found[c] = true;
        }
    }
    return key;
}

void addGrid(int p, int n, TessellationPattern& out) {
    const auto base = static_cast<std::uint32_t>(out.vertices.size());
    for (int i = 0; i < n; ++i)
        for (int j = 0; j < n; ++j) out.vertices.push_back({p, gridParameter(i, n), gridParameter(j, n)});
    // Two triangles per cell, counterclockwise in (s, t).
    for (int i = 0; i + 1 < n; ++i)
        for (int j = 0; j + 1 < n; ++j) {
            const std::uint32_t a = base + static_cast<std::uint32_t>(i * n + j), b = a + static_cast<std::uint32_t>(n),
                                c = b + 1, d = a + 1;
            out.indices.insert(out.indices.end(), {a, b, c, a, c, d});
        }
}

}  // namespace

AdaptiveTessellationPattern adaptiveTessellationPattern(const far::PatchTable& table, int faceSegments) {
    if (faceSegments < 2 || faceSegments > 512 || (faceSegments & (faceSegments - 1)) != 0)
        throw std::invalid_argument("adaptive tessellation: the face segments must be a power of two in 2..512");
    int k = 0;
    while ((1 << k) < faceSegments) ++k;
    const int numPatches = table.GetNumPatchesTotal();
    AdaptiveTessellationPattern out;
    out.faceSegments = faceSegments;
    out.patchSamples.assign(numPatches, 0);

    // Step 1: each patch's rate, the nodes of the deep patches and their corners.
    std::map<NodeKey, Node> nodes;
    std::vector<NodeKey> nodeOf(numPatches);
    std::size_t total = 0;
    for (int p = 0; p < numPatches; ++p) {
        const OpenSubdiv::Far::PatchParam& param = table.GetPatch(p).param;
        const int depth = param.GetDepth();
        if (depth > k) {
            nodeOf[p] = visitDeepPatch(far::ptexRange(param), depth, k, p, nodes);
            continue;
        }
        const int n = (faceSegments >> depth) + 1;
        out.patchSamples[p] = static_cast<std::uint16_t>(n);
        total += static_cast<std::size_t>(n) * n;
    }
    if (total + 4 * nodes.size() > 0xffffffffu) throw std::invalid_argument("adaptive tessellation: more than 2^32 vertices");
    for (const auto& [key, node] : nodes)
        for (int c = 0; c < 4; ++c)
            if (!node.found[c])
                throw std::logic_error("adaptive tessellation: a node corner of ptex face " +
                                       std::to_string(std::get<0>(key)) + " lies on no patch corner");

    // Step 2: the vertices in patch order: a grid, or the node corners found on the patch.
    TessellationPattern& pattern = out.pattern;
    pattern.vertices.reserve(total + 4 * nodes.size());
    pattern.patchVertices.assign(static_cast<std::size_t>(numPatches) + 1, 0);
    for (int p = 0; p < numPatches; ++p) {
        pattern.patchVertices[p] = static_cast<std::uint32_t>(pattern.vertices.size());
        if (out.patchSamples[p] != 0) {
            addGrid(p, out.patchSamples[p], pattern);
            continue;
        }
        Node& node = nodes[nodeOf[p]];
        for (int c = 0; c < 4; ++c)
            if (node.corners[c].patch == p) {
                node.vertex[c] = static_cast<std::uint32_t>(pattern.vertices.size());
                pattern.vertices.push_back(node.corners[c]);
            }
    }
    pattern.patchVertices[numPatches] = static_cast<std::uint32_t>(pattern.vertices.size());
    // Step 3: two triangles per node.
    for (const auto& [key, node] : nodes) {
        const std::array<std::uint32_t, 4>& v = node.vertex;
        pattern.indices.insert(pattern.indices.end(), {v[0], v[1], v[2], v[0], v[2], v[3]});
    }
    return out;
}

AdaptiveTessellationPattern uniformPattern(const far::PatchTable& table, int samples) {
    AdaptiveTessellationPattern out;
    out.pattern = tessellationPattern(table, samples);
    out.patchSamples.assign(table.GetNumPatchesTotal(), static_cast<std::uint16_t>(samples));
    return out;
}

int faceSegmentsFor(double facePixels, double segmentPixels, int maxFaceSegments) {
    if (!(facePixels > 0) || !(segmentPixels > 0)) return 2;
    // The power of two nearest to facePixels / segmentPixels in ratio.
    const double wanted = facePixels / segmentPixels;
    int segments = 2;
    while (segments * 2 <= maxFaceSegments &&
           std::fabs(std::log2(segments * 2.0 / wanted)) < std::fabs(std::log2(segments / wanted)))
        segments *= 2;
    return segments;
}

}  // namespace osdg2::osd
