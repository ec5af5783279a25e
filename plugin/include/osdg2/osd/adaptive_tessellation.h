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
#include <memory>
#include <vector>

namespace osdg2::osd {

// pattern: every vertex owned by a patch (pattern.patchVertices), so that
// osd::tessellatePerPoint evaluates it as it is; pattern.samples = 0 (one N
// per patch: osd::tessellate's tensor products take uniform patterns only). A patch with
// patchSamples[p] = N >= 2 owns its N x N grid; a patch with 0 owns the node
// corners found on it (none or a few), its node drawn by them. Triangles
// are counterclockwise in (s, t), two per grid cell and per node; vertices
// are per patch (not merged).
struct AdaptiveTessellationPattern {
    int faceSegments = 0;  // S; 0: a uniform pattern (uniformPattern)
    std::vector<std::uint16_t> patchSamples;
    TessellationPattern pattern;
};

// The pattern for S = faceSegments, a power of two in 2..512
// (std::invalid_argument otherwise).
AdaptiveTessellationPattern adaptiveTessellationPattern(const far::PatchTable& table, int faceSegments);

// osd::tessellationPattern(table, samples) in this form (patchSamples all
// N, the transition midpoints after each grid).
AdaptiveTessellationPattern uniformPattern(const far::PatchTable& table, int samples);

// The pattern part, sharing ownership (for osd::tessellatePerPoint).
inline std::shared_ptr<const TessellationPattern> patternOf(std::shared_ptr<const AdaptiveTessellationPattern> adaptive) {
    const TessellationPattern* pattern = &adaptive->pattern;
    return {std::move(adaptive), pattern};
}

// The power of two S in [2, maxFaceSegments] whose segments come closest
// (in ratio) to `segmentPixels` when a depth-0 ptex face spans `facePixels`
// on screen.
int faceSegmentsFor(double facePixels, double segmentPixels, int maxFaceSegments = 512);

}  // namespace osdg2::osd
