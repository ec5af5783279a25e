// Tessellation at a per-patch rate, for renderers: the finer a patch (the
// deeper its isolation, the smaller it is), the fewer samples it gets, so
// that segments have about one length on screen; watertight without
// T-junction midpoints.
//
// Rule: for S = faceSegments = 2^k (segments across a ptex face at depth 0),
// a patch of depth d <= k gets an N x N grid with N = (S >> d) + 1 (vertex
// i*N + j at (s, t) = (i, j)/(N-1), as osd::tessellationPattern); patches
// deeper than k are drawn as one quad per quadtree node of depth k (the
// node's four corners, each a corner sample of a patch inside it). Across an
// edge the two sides then sample the same points: patches of one depth have
// one rate; a patch of depth d < k next to depth d+1 (a transition edge) has
// exactly twice the finer side's segments, which meet its own grid points;
// a node of depth k meets depth-k patches and other nodes corner to corner
// (Far's adaptive patches differ by at most one level across an edge, so a
// node, whose patches are deeper than k, only borders depth >= k).
#pragma once

#include "osdg2/far/patch_table.h"
#include "osdg2/osd/tessellation.h"

#include <cstdint>
#include <vector>

namespace osdg2::osd {

// patchSamples[p]: N of patch p's grid, or 0 for a patch drawn by its node.
// Patch p owns vertices [patchVertices[p], patchVertices[p+1]) (its grid);
// the nodes' corners follow from patchVertices[GetNumPatches()], four per
// node (corners (0,0), (1,0), (1,1), (0,1) of the node). Triangles are
// counterclockwise in (s, t), two per grid cell and per node; vertices are
// per patch (not merged).
struct AdaptiveTessellationPattern {
    int faceSegments = 0;  // S
    std::vector<std::uint16_t> patchSamples;
    std::vector<TessellationSample> vertices;
    std::vector<std::uint32_t> patchVertices;  // GetNumPatches() + 1 offsets
    std::vector<std::uint32_t> indices;        // 3 per triangle
};

// The pattern for S = faceSegments, a power of two in 2..512
// (std::invalid_argument otherwise).
AdaptiveTessellationPattern adaptiveTessellationPattern(const far::PatchTable& table, int faceSegments);

// The power of two S in [2, maxFaceSegments] whose segments come closest
// (in ratio) to `segmentPixels` when a depth-0 ptex face spans `facePixels`
// on screen.
int faceSegmentsFor(double facePixels, double segmentPixels, int maxFaceSegments = 512);

}  // namespace osdg2::osd
