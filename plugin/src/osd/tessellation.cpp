#include "osdg2/osd/tessellation.h"

#include "evaluator_ranges.h"
#include "osdg2/far/export_table.h"
#include "osdg2/stencil/bernstein.h"

#include <algorithm>
#include <cmath>
#include <functional>
#include <stdexcept>

namespace osdg2::osd {

namespace {

// Grid parameter i/(N-1) and midpoint parameter (2k+1)/(2(N-1)), rounded
// once from double: exactly 0 and 1 at the ends.
float gridParameter(int i, int samples) { return static_cast<float>(static_cast<double>(i) / (samples - 1)); }
float midParameter(int k, int samples) { return static_cast<float>((2.0 * k + 1.0) / (2.0 * (samples - 1))); }

}  // namespace

TessellationPattern tessellationPattern(const far::PatchTable& table, int samples, TransitionEdges transitions,
                                        int firstPatch, int endPatch) {
    if (samples < 2 || samples > 1024) throw std::invalid_argument("tessellation: samples must lie in 2..1024");
    const int n = samples, numPatches = table.GetNumPatchesTotal();
    if (endPatch < 0) endPatch = numPatches;
    if (firstPatch < 0 || firstPatch > endPatch || endPatch > numPatches)
        throw std::invalid_argument("tessellation: the patch range is not within the table");
    const auto inRange = [&](int p) { return p >= firstPatch && p < endPatch; };
    const std::size_t grid = static_cast<std::size_t>(n) * n;
    TessellationPattern out;
    out.samples = n;
    out.patchVertices.resize(static_cast<std::size_t>(numPatches) + 1, 0);
    std::vector<int> masks(numPatches, 0);
    std::size_t total = 0, triangles = 0;
    for (int p = 0; p < numPatches; ++p) {
        out.patchVertices[p] = static_cast<std::uint32_t>(total);
        if (!inRange(p)) continue;
        masks[p] = transitions == TransitionEdges::Split ? table.GetPatch(p).param.GetTransition() : 0;
        const int edges = __builtin_popcount(static_cast<unsigned>(masks[p]));
        total += grid + static_cast<std::size_t>(edges) * (n - 1);
        // Every midpoint adds one triangle to the quad it splits.
        triangles += 2 * static_cast<std::size_t>(n - 1) * (n - 1) + static_cast<std::size_t>(edges) * (n - 1);
        if (total > 0xffffffffu) throw std::invalid_argument("tessellation: more than 2^32 vertices");
    }
    out.patchVertices[numPatches] = static_cast<std::uint32_t>(total);
    out.vertices.resize(total);
    out.indices.reserve(3 * triangles);

    for (int p = firstPatch; p < endPatch; ++p) {
        const std::uint32_t base = out.patchVertices[p];
        TessellationSample* vertex = out.vertices.data() + base;
        for (int i = 0; i < n; ++i)
            for (int j = 0; j < n; ++j) *vertex++ = {p, gridParameter(i, n), gridParameter(j, n)};
        // First midpoint of each edge, or none.
        std::uint32_t midpoint[4] = {0, 0, 0, 0};
        bool split[4] = {false, false, false, false};
        std::uint32_t next = base + static_cast<std::uint32_t>(grid);
        for (int edge = 0; edge < 4; ++edge) {
            if (!(masks[p] & (1 << edge))) continue;
            split[edge] = true;
            midpoint[edge] = next;
            next += static_cast<std::uint32_t>(n - 1);
            for (int k = 0; k + 1 < n; ++k) {
                const float m = midParameter(k, n);
                switch (edge) {
                    case 0: *vertex++ = {p, m, 0.0f}; break;
                    case 1: *vertex++ = {p, 1.0f, m}; break;
                    case 2: *vertex++ = {p, m, 1.0f}; break;
                    default: *vertex++ = {p, 0.0f, m}; break;
                }
            }
        }
        const auto gridVertex = [&](int i, int j) { return base + static_cast<std::uint32_t>(i * n + j); };
        for (int i = 0; i + 1 < n; ++i)
            for (int j = 0; j + 1 < n; ++j) {
                // The quad's outline, counterclockwise in (s, t), with the
                // midpoints of the sides that lie on split patch edges.
                std::uint32_t polygon[8];
                int size = 0, apex = -1;
                const auto side = [&](bool onEdge, std::uint32_t mid) {
                    if (!onEdge) return;
                    if (apex < 0) apex = size;
                    polygon[size++] = mid;
                };
                polygon[size++] = gridVertex(i, j);
                side(j == 0 && split[0], midpoint[0] + static_cast<std::uint32_t>(i));
                polygon[size++] = gridVertex(i + 1, j);
                side(i + 1 == n - 1 && split[1], midpoint[1] + static_cast<std::uint32_t>(j));
                polygon[size++] = gridVertex(i + 1, j + 1);
                side(j + 1 == n - 1 && split[2], midpoint[2] + static_cast<std::uint32_t>(i));
                polygon[size++] = gridVertex(i, j + 1);
                side(i == 0 && split[3], midpoint[3] + static_cast<std::uint32_t>(j));
                if (apex < 0) {
                    out.indices.insert(out.indices.end(), {polygon[0], polygon[1], polygon[2], polygon[0], polygon[2],
                                                           polygon[3]});
                    continue;
                }
                // Fan from a midpoint: the polygon is convex and no fan
                // triangle has the midpoint's own side as an edge, so none is
                // degenerate.
                for (int k = 1; k + 1 < size; ++k)
                    out.indices.insert(out.indices.end(), {polygon[apex], polygon[(apex + k) % size],
                                                           polygon[(apex + k + 1) % size]});
            }
    }
    return out;
}

Eigen::Vector3d patchAnchor(const far::PatchTable& table, int patch, const std::vector<Eigen::Vector3d>& basePositions) {
    const far::StencilTable& stencils = table.GetControlPointStencilTable();
    int point = table.GetPatchControlPoints()[table.GetPatch(patch).firstControlPoint];
    if (point >= stencils.GetNumStencils()) {  // a spectral cap's point: its a00
        const int cap = stencils.caps.CapOfPoint(point - stencils.caps.firstPoint);
        point = stencils.caps.ringPoints[stencils.caps.ringOffsets[cap]];
    }
    while (stencils.sizes[point] > 0 && point >= stencils.numCopies) point = stencils.indices[stencils.offsets[point]];
    return point < stencils.numCopies ? basePositions[point] : Eigen::Vector3d::Zero();
}


// ---------------------------------------------------------------------------
// === Evaluation: per patch, the quantities of all its samples in one block

namespace {

#if defined(__x86_64__) && defined(__GNUC__) && !defined(__clang__)
#define OSDG2_VECTOR_CLONES __attribute__((target_clones("arch=x86-64-v4", "arch=x86-64-v3", "default"), flatten))
#else
#define OSDG2_VECTOR_CLONES
#endif

// Eight samples of a grid row, a GCC vector type: every grid loop below is
// vector arithmetic on rows padded to a multiple of eight samples. Aligned
// explicitly: the type's default alignment follows the file's baseline
// target (16 bytes), while the AVX-512 clone assumes 64.
constexpr int kRowLanes = 8;
typedef double Row __attribute__((vector_size(kRowLanes * sizeof(double)), aligned(kRowLanes * sizeof(double))));
// Rows in a std::vector (which ignores a typedef's alignment).
struct alignas(kRowLanes * sizeof(double)) Rows {
    Row row;
};
using RowVector = std::vector<Rows>;

// Position, du, dv, duu, duv, dvv.
constexpr int kQuantities = 6;

// One patch's samples, structure of arrays: quantity q, coordinate c at
// at(q, c); grid sample (i, j) at i * rowStride + j (rows padded), then the
// samples evaluated on their own (transition midpoints) from extra().
// Positions relative to the patch's anchor, derivatives with respect to
// ptex u and v.
struct SampleBlock {
    int samples = 0, chunks = 0, rowStride = 0;
    std::size_t capacity = 0;  // doubles per quantity and coordinate, a multiple of kRowLanes
    RowVector storage;
    SampleBlock(int n, std::size_t extra)
        : samples(n), chunks((n + kRowLanes - 1) / kRowLanes), rowStride(chunks * kRowLanes) {
        capacity = (static_cast<std::size_t>(n) * rowStride + extra + kRowLanes - 1) / kRowLanes * kRowLanes;
        storage.resize(kQuantities * 3 * capacity / kRowLanes);
    }
    double* at(int quantity, int coordinate) {
        return reinterpret_cast<double*>(storage.data()) + (3 * quantity + coordinate) * capacity;
    }
    const double* at(int quantity, int coordinate) const {
        return reinterpret_cast<const double*>(storage.data()) + (3 * quantity + coordinate) * capacity;
    }
    std::size_t extra() const { return static_cast<std::size_t>(samples) * rowStride; }
    // The block index of the patch's pattern vertex k (grid first, then the rest).
    std::size_t indexOf(std::size_t k) const {
        const std::size_t grid = static_cast<std::size_t>(samples) * samples;
        return k < grid ? k / samples * rowStride + k % samples : extra() + (k - grid);
    }
};

// The 1D basis of one patch kind at the pattern's grid parameters:
// Bernstein of degree 7 (biseptic), or the uniform cubic B-spline basis,
// Q^T times the cubic Bernstein basis with Q = stencil::bsplineToBezier()
// (regular). As scalars [k][i] (basis function k at parameter i) for the u
// side, and as rows [k][chunk] padded with zeros for the v side.
struct GridBasis {
    int size = 0, samples = 0, chunks = 0;
    std::vector<double> value, first, second;
    RowVector valueRows, firstRows, secondRows;
};

GridBasis gridBasis(int degree, bool bspline, int samples) {
    GridBasis basis;
    basis.size = degree + 1;
    basis.samples = samples;
    basis.chunks = (samples + kRowLanes - 1) / kRowLanes;
    const std::size_t entries = static_cast<std::size_t>(basis.size) * samples;
    basis.value.assign(entries, 0.0);
    basis.first.assign(entries, 0.0);
    basis.second.assign(entries, 0.0);
    for (int i = 0; i < samples; ++i) {
        const stencil::BernsteinValues b = stencil::evaluateBernstein(degree, static_cast<double>(gridParameter(i, samples)));
        Eigen::VectorXd value = b.value, first = b.first, second = b.second;
        if (bspline) {
            const Eigen::Matrix4d q = stencil::bsplineToBezier<double>().transpose();
            value = q * b.value;
            first = q * b.first;
            second = q * b.second;
        }
        for (int k = 0; k < basis.size; ++k) {
            basis.value[static_cast<std::size_t>(k) * samples + i] = value[k];
            basis.first[static_cast<std::size_t>(k) * samples + i] = first[k];
            basis.second[static_cast<std::size_t>(k) * samples + i] = second[k];
        }
    }
    basis.valueRows.assign(static_cast<std::size_t>(basis.size) * basis.chunks, Rows{});
    basis.firstRows = basis.secondRows = basis.valueRows;
    for (int k = 0; k < basis.size; ++k)
        for (int i = 0; i < samples; ++i) {
            const std::size_t row = static_cast<std::size_t>(k) * basis.chunks + i / kRowLanes;
            basis.valueRows[row].row[i % kRowLanes] = basis.value[static_cast<std::size_t>(k) * samples + i];
            basis.firstRows[row].row[i % kRowLanes] = basis.first[static_cast<std::size_t>(k) * samples + i];
            basis.secondRows[row].row[i % kRowLanes] = basis.second[static_cast<std::size_t>(k) * samples + i];
        }
    return basis;
}

// The grid of one patch: with C the SIZE x SIZE control points of one
// coordinate (a the u index), T = C B_v (and C B_v', C B_v''), then
// P = B_u^T T, du = B_u'^T T, dv = B_u^T T', duu = B_u''^T T,
// duv = B_u'^T T', dvv = B_u^T T'' at grid sample (i, j); derivatives times
// `scale` (2^depth) per order. `scratch` holds 3 SIZE chunks rows.
template <int SIZE, bool SECOND>
inline void evaluateGridOf(const GridBasis& basis, const double* points, double scale, Row* scratch,
                           SampleBlock& block) {
    const int n = basis.samples, chunks = basis.chunks;
    Row* t0 = scratch;
    Row* t1 = t0 + SIZE * chunks;
    Row* t2 = t1 + SIZE * chunks;
    const Row zero = {};
    for (int c = 0; c < 3; ++c) {
        for (int a = 0; a < SIZE; ++a)
            for (int chunk = 0; chunk < chunks; ++chunk) {
                Row r0 = zero, r1 = zero, r2 = zero;
                for (int b = 0; b < SIZE; ++b) {
                    const double point = points[(c * SIZE + a) * SIZE + b];
                    r0 += point * basis.valueRows[b * chunks + chunk].row;
                    r1 += point * basis.firstRows[b * chunks + chunk].row;
                    if constexpr (SECOND) r2 += point * basis.secondRows[b * chunks + chunk].row;
                }
                t0[a * chunks + chunk] = r0;
                t1[a * chunks + chunk] = r1;
                if constexpr (SECOND) t2[a * chunks + chunk] = r2;
            }
        Row* out[kQuantities];
        for (int q = 0; q < kQuantities; ++q) out[q] = reinterpret_cast<Row*>(block.at(q, c));
        for (int i = 0; i < n; ++i)
            for (int chunk = 0; chunk < chunks; ++chunk) {
                Row p = zero, du = zero, dv = zero, duu = zero, duv = zero, dvv = zero;
                for (int a = 0; a < SIZE; ++a) {
                    const double value = basis.value[a * n + i], first = basis.first[a * n + i];
                    p += value * t0[a * chunks + chunk];
                    du += first * t0[a * chunks + chunk];
                    dv += value * t1[a * chunks + chunk];
                    if constexpr (SECOND) {
                        duu += basis.second[a * n + i] * t0[a * chunks + chunk];
                        duv += first * t1[a * chunks + chunk];
                        dvv += value * t2[a * chunks + chunk];
                    }
                }
                const int row = i * chunks + chunk;
                out[0][row] = p;
                out[1][row] = scale * du;
                out[2][row] = scale * dv;
                if constexpr (SECOND) {
                    out[3][row] = scale * scale * duu;
                    out[4][row] = scale * scale * duv;
                    out[5][row] = scale * scale * dvv;
                }
            }
    }
}

OSDG2_VECTOR_CLONES void evaluateGrid(const GridBasis& basis, const double* points, bool second, double scale,
                                      Row* scratch, SampleBlock& block) {
    if (basis.size == 4)
        second ? evaluateGridOf<4, true>(basis, points, scale, scratch, block)
               : evaluateGridOf<4, false>(basis, points, scale, scratch, block);
    else
        second ? evaluateGridOf<8, true>(basis, points, scale, scratch, block)
               : evaluateGridOf<8, false>(basis, points, scale, scratch, block);
}

// The patch's control points, relative to its anchor, as [c][a][b] with a the
// u index. Regular patches: Far's order is 4 * (t index) + (s index), and
// OpenSubdiv's boundary rule (the point beyond a boundary edge is the
// reflection 2 P1 - P2) is applied to the points, which equals folding it
// into the weights as Far does (the rule is linear and acts on one index).
void canonicalPoints(const far::PatchTable::Patch& patch, const Eigen::Vector3d* relative, double* points) {
    const int size = patch.kind == far::PatchKind::Regular ? 4 : 8;
    const auto at = [&](int c, int a, int b) -> double& { return points[(c * size + a) * size + b]; };
    for (int k = 0; k < size * size; ++k) {
        const int a = size == 4 ? k % 4 : k / 8, b = size == 4 ? k / 4 : k % 8;
        for (int c = 0; c < 3; ++c) at(c, a, b) = relative[k][c];
    }
    if (size != 4) return;
    const int boundary = patch.param.GetBoundary();
    if (!boundary) return;
    for (int c = 0; c < 3; ++c)
        for (int k = 0; k < 4; ++k) {
            if (boundary & 1) at(c, k, 0) = 2 * at(c, k, 1) - at(c, k, 2);  // t = 0
            if (boundary & 4) at(c, k, 3) = 2 * at(c, k, 2) - at(c, k, 1);  // t = 1
        }
    for (int c = 0; c < 3; ++c)
        for (int k = 0; k < 4; ++k) {
            if (boundary & 8) at(c, 0, k) = 2 * at(c, 1, k) - at(c, 2, k);  // s = 0
            if (boundary & 2) at(c, 3, k) = 2 * at(c, 2, k) - at(c, 1, k);  // s = 1
        }
}

// What every patch of one evaluation shares.
struct GridEvaluator {
    const far::PatchTable& table;
    const std::vector<Eigen::Vector3d>& basePositions;
    const TessellationPattern& pattern;
    bool second;
    const GridBasis& bspline;
    const GridBasis& bernstein;
};

// The patch's samples into `block` (positions relative to its anchor, which
// is returned): its grid by tensor products, its transition midpoints (and
// every sample of a Gregory patch) one by one.
Eigen::Vector3d evaluatePatchSamples(const GridEvaluator& grid, int patch, SampleBlock& block,
                                     RowVector& scratch) {
    const far::PatchTable& table = grid.table;
    const far::PatchTable::Patch& p = table.GetPatch(patch);
    const Eigen::Vector3d anchor = patchAnchor(table, patch, grid.basePositions);
    // A mode patch (low-pass table): its mode points, and the 64 Bezier points they instantiate for the grid.
    Eigen::Vector3d fixed[64], spatial[64];
    std::vector<Eigen::Vector3d> modes(p.kind == far::PatchKind::BisepticModes ? p.numControlPoints : 0);
    Eigen::Vector3d* relative = modes.empty() ? fixed : modes.data();
    patchPointsRelativeTo<double>(table, patch, grid.basePositions, anchor, relative);
    if (!modes.empty()) instantiatePatch<double>(table, patch, relative, spatial);
    const std::uint32_t first = grid.pattern.patchVertices[patch];
    const std::uint32_t count = grid.pattern.patchVertices[patch + 1] - first;
    const std::uint32_t n = static_cast<std::uint32_t>(grid.pattern.samples);
    std::uint32_t alone = 0;  // the pattern vertices from here on are evaluated on their own
    if (p.kind != far::PatchKind::Gregory) {
        double points[3 * 64];
        canonicalPoints(p, modes.empty() ? relative : spatial, points);
        evaluateGrid(p.kind == far::PatchKind::Regular ? grid.bspline : grid.bernstein, points, grid.second,
                     static_cast<double>(1 << p.param.GetDepth()), &scratch.data()->row, block);
        alone = n * n;
    }
    const far::PtexRange range = far::ptexRange(p.param);
    for (std::uint32_t k = alone; k < count; ++k) {
        const TessellationSample& sample = grid.pattern.vertices[first + k];
        // Exact in double: size is a power of two and u0 a multiple of it.
        const double u = range.u0 + static_cast<double>(sample.s) * range.size;
        const double v = range.v0 + static_cast<double>(sample.t) * range.size;
        const LimitSample limit = evaluatePatch(table, patch, relative, u, v);
        const Eigen::Vector3d* values[kQuantities] = {&limit.position, &limit.du, &limit.dv,
                                                       &limit.duu, &limit.duv, &limit.dvv};
        const std::size_t index = block.indexOf(k);
        for (int q = 0; q < kQuantities; ++q)
            for (int c = 0; c < 3; ++c) block.at(q, c)[index] = (*values[q])[c];
    }
    return anchor;
}

LimitSample limitSampleOf(const SampleBlock& block, std::size_t index, const Eigen::Vector3d& anchor) {
    LimitSample sample;
    Eigen::Vector3d* values[kQuantities] = {&sample.position, &sample.du, &sample.dv,
                                            &sample.duu, &sample.duv, &sample.dvv};
    for (int q = 0; q < kQuantities; ++q)
        for (int c = 0; c < 3; ++c) (*values[q])[c] = block.at(q, c)[index];
    sample.position += anchor;
    return sample;
}

// Positions (anchor added) and unit normals du x dv / |du x dv| of the block
// indices [begin, begin + count), as float triples.
OSDG2_VECTOR_CLONES void writePositionsNormals(const SampleBlock& block, std::size_t begin, std::size_t count,
                                               const double anchor[3], float* positions, float* normals) {
    const double *x = block.at(0, 0) + begin, *y = block.at(0, 1) + begin, *z = block.at(0, 2) + begin;
    const double *ux = block.at(1, 0) + begin, *uy = block.at(1, 1) + begin, *uz = block.at(1, 2) + begin;
    const double *vx = block.at(2, 0) + begin, *vy = block.at(2, 1) + begin, *vz = block.at(2, 2) + begin;
    for (std::size_t k = 0; k < count; ++k) {
        positions[3 * k] = static_cast<float>(x[k] + anchor[0]);
        positions[3 * k + 1] = static_cast<float>(y[k] + anchor[1]);
        positions[3 * k + 2] = static_cast<float>(z[k] + anchor[2]);
        const double nx = uy[k] * vz[k] - uz[k] * vy[k];
        const double ny = uz[k] * vx[k] - ux[k] * vz[k];
        const double nz = ux[k] * vy[k] - uy[k] * vx[k];
        // A degenerate normal (du x dv = 0, as at a valence-2 vertex) stays
        // zero, as curvatureOf's.
        const double squared = nx * nx + ny * ny + nz * nz;
        const double inverse = squared > 0 ? 1 / std::sqrt(squared) : 0;
        normals[3 * k] = static_cast<float>(nx * inverse);
        normals[3 * k + 1] = static_cast<float>(ny * inverse);
        normals[3 * k + 2] = static_cast<float>(nz * inverse);
    }
}

// The patches [first, end) that have vertices (all, or the pattern's range:
// outside it patchVertices is 0 before and the total after, so the span is
// found by bisection), and the most vertices any of them has.
struct PatchSpan {
    std::size_t first = 0, end = 0;
    std::uint32_t largest = 0;
};

// The pattern must be the table's: within the span, each patch with no
// vertices, its plain grid, or its grid and the midpoints of its transition
// edges, and nothing outside the span. Throws std::invalid_argument.
PatchSpan checkPattern(const far::PatchTable& table, const TessellationPattern& pattern) {
    const auto bad = [] { throw std::invalid_argument("tessellate: the pattern is not the table's"); };
    const std::size_t numPatches = static_cast<std::size_t>(table.GetNumPatchesTotal());
    const std::vector<std::uint32_t>& offsets = pattern.patchVertices;
    if (pattern.samples < 2 || pattern.samples > 1024 || offsets.size() != numPatches + 1 || offsets.front() != 0 ||
        offsets.back() != pattern.vertices.size())
        bad();
    PatchSpan span;
    span.first = static_cast<std::size_t>(std::upper_bound(offsets.begin(), offsets.end(), 0u) - offsets.begin());
    if (span.first > numPatches) return span;  // no vertices at all
    span.first -= 1;
    span.end = static_cast<std::size_t>(std::lower_bound(offsets.begin(), offsets.end(), offsets.back()) - offsets.begin());
    // Within the span the offsets must rise from 0 to the total (checked
    // below), so that every vertex written lies in the pattern.
    if (span.end <= span.first || offsets[span.first] != 0 || offsets[span.end] != offsets.back()) bad();
    const std::uint32_t n = static_cast<std::uint32_t>(pattern.samples);
    for (std::size_t p = span.first; p < span.end; ++p) {
        if (offsets[p + 1] < offsets[p]) bad();
        const std::uint32_t count = offsets[p + 1] - offsets[p];
        span.largest = std::max(span.largest, count);
        if (count == 0) continue;
        const std::uint32_t edges =
            __builtin_popcount(static_cast<unsigned>(table.GetPatch(static_cast<int>(p)).param.GetTransition()));
        if (count != n * n && count != n * n + edges * (n - 1)) bad();
    }
    return span;
}

// Runs body(first, end) over patches [firstPatch, endPatch) on the chosen threads.
void forEachPatchRange(std::size_t firstPatch, std::size_t endPatch, CpuThreads threads,
                       const std::function<void(std::size_t, std::size_t)>& body) {
    constexpr std::size_t kPatchesPerTask = 256;
    const auto shifted = [&](std::size_t begin, std::size_t end) { body(firstPatch + begin, firstPatch + end); };
    const std::size_t count = endPatch - firstPatch;
    switch (threads) {
        case CpuThreads::Serial: body(firstPatch, endPatch); break;
        case CpuThreads::Omp: detail::ompParallelFor(count, kPatchesPerTask, shifted); break;
        case CpuThreads::Tbb: detail::tbbParallelFor(count, kPatchesPerTask, shifted); break;
    }
}

// Evaluates every patch of the pattern and hands its block to
// write(patch, block, anchor), on the chosen threads.
template <class Write>
void evaluatePattern(const far::PatchTable& table, const std::vector<Eigen::Vector3d>& basePositions,
                     const TessellationPattern& pattern, bool second, CpuThreads threads, Write&& write) {
    const PatchSpan span = checkPattern(table, pattern);
    if (span.end == 0) return;
    const GridBasis bspline = gridBasis(3, true, pattern.samples);
    const GridBasis bernstein = gridBasis(7, false, pattern.samples);
    const GridEvaluator grid{table, basePositions, pattern, second, bspline, bernstein};
    forEachPatchRange(span.first, span.end, threads, [&](std::size_t begin, std::size_t end) {
        // Room for a Gregory patch's vertices, all evaluated on their own.
        SampleBlock block(pattern.samples, span.largest);
        RowVector scratch(3 * 8 * static_cast<std::size_t>(bspline.chunks));
        for (std::size_t p = begin; p < end; ++p) {
            if (pattern.patchVertices[p + 1] == pattern.patchVertices[p]) continue;
            const Eigen::Vector3d anchor = evaluatePatchSamples(grid, static_cast<int>(p), block, scratch);
            write(static_cast<int>(p), block, anchor);
        }
    });
}

}  // namespace

CpuTessellation tessellate(const far::PatchTable& table, const std::vector<Eigen::Vector3d>& basePositions,
                           std::shared_ptr<const TessellationPattern> pattern, CpuThreads threads) {
    if (!pattern) throw std::invalid_argument("tessellate: the pattern is not the table's");
    CpuTessellation out;
    out.vertices.resize(pattern->vertices.size());
    out.curvature.resize(pattern->vertices.size());
    evaluatePattern(table, basePositions, *pattern, true, threads,
                    [&](int p, const SampleBlock& block, const Eigen::Vector3d& anchor) {
                        const std::uint32_t first = pattern->patchVertices[p];
                        for (std::uint32_t k = 0; k < pattern->patchVertices[p + 1] - first; ++k) {
                            out.vertices[first + k] = limitSampleOf(block, block.indexOf(k), anchor);
                            out.curvature[first + k] = curvatureOf(out.vertices[first + k]);
                        }
                    });
    out.pattern = std::move(pattern);
    return out;
}

CpuTessellation tessellate(const far::PatchTable& table, const std::vector<Eigen::Vector3d>& basePositions,
                           int samples, CpuThreads threads) {
    return tessellate(table, basePositions,
                      std::make_shared<const TessellationPattern>(tessellationPattern(table, samples)), threads);
}

TessellationVertices tessellateVertices(const far::PatchTable& table, const std::vector<Eigen::Vector3d>& basePositions,
                                        const TessellationPattern& pattern, VertexAttributes attributes,
                                        CpuThreads threads) {
    const bool curvature = attributes == VertexAttributes::Curvature;
    TessellationVertices out;
    out.positions.resize(3 * pattern.vertices.size());
    out.normals.resize(3 * pattern.vertices.size());
    if (curvature) out.curvature.resize(4 * pattern.vertices.size());
    const std::size_t n = static_cast<std::size_t>(pattern.samples);
    evaluatePattern(table, basePositions, pattern, curvature, threads,
                    [&](int p, const SampleBlock& block, const Eigen::Vector3d& anchor) {
                        const std::size_t first = pattern.patchVertices[p];
                        const std::size_t count = pattern.patchVertices[p + 1] - first;
                        float* position = out.positions.data() + 3 * first;
                        float* normal = out.normals.data() + 3 * first;
                        // Grid rows, then the vertices after them (as SampleBlock::indexOf).
                        for (std::size_t i = 0; i < n; ++i)
                            writePositionsNormals(block, i * block.rowStride, n, anchor.data(), position + 3 * i * n,
                                                  normal + 3 * i * n);
                        writePositionsNormals(block, block.extra(), count - n * n, anchor.data(), position + 3 * n * n,
                                              normal + 3 * n * n);
                        if (!curvature) return;
                        float* values = out.curvature.data() + 4 * first;
                        for (std::size_t k = 0; k < count; ++k) {
                            const Curvature c = curvatureValuesOf(limitSampleOf(block, block.indexOf(k), anchor));
                            values[4 * k] = static_cast<float>(c.mean);
                            values[4 * k + 1] = static_cast<float>(c.gaussian);
                            values[4 * k + 2] = static_cast<float>(c.kMax);
                            values[4 * k + 3] = static_cast<float>(c.kMin);
                        }
                    });
    return out;
}

CpuTessellation tessellatePerPoint(const far::PatchTable& table, const std::vector<Eigen::Vector3d>& basePositions,
                                   std::shared_ptr<const TessellationPattern> pattern) {
    if (!pattern || pattern->patchVertices.size() != static_cast<std::size_t>(table.GetNumPatchesTotal()) + 1)
        throw std::invalid_argument("tessellate: the pattern is not the table's");
    CpuTessellation out;
    out.vertices.resize(pattern->vertices.size());
    out.curvature.resize(pattern->vertices.size());
    for (int p = 0; p < table.GetNumPatchesTotal(); ++p) {
        if (pattern->patchVertices[p + 1] == pattern->patchVertices[p]) continue;
        const far::PtexRange range = far::ptexRange(table.GetPatch(p).param);
        const Eigen::Vector3d anchor = patchAnchor(table, p, basePositions);
        const std::vector<Eigen::Vector3d> points = patchPointsRelativeTo(table, p, basePositions, anchor);
        for (std::uint32_t k = pattern->patchVertices[p]; k < pattern->patchVertices[p + 1]; ++k) {
            const TessellationSample& sample = pattern->vertices[k];
            // Exact in double: size is a power of two and u0 a multiple of it.
            const double u = range.u0 + static_cast<double>(sample.s) * range.size;
            const double v = range.v0 + static_cast<double>(sample.t) * range.size;
            out.vertices[k] = evaluatePatch(table, p, points.data(), u, v);
            out.vertices[k].position += anchor;
            out.curvature[k] = curvatureOf(out.vertices[k]);
        }
    }
    out.pattern = std::move(pattern);
    return out;
}

}  // namespace osdg2::osd
