// Tessellation of a pattern (osd::tessellationPattern,
// osd::adaptiveTessellationPattern) in two modes (constant 3, kPoints):
// - grids, one workgroup per grid entry (patch, first vertex, N, first basis
//   entry of N): the patch's N x N samples (s, t) = (x_i, x_j), vertex
//   first + i*N + j;
// - points, one invocation per point entry (patch, s, t as float bits,
//   vertex): the transition midpoints of osd::tessellationPattern and the
//   node corners of the adaptive pattern.
//
// Regular and biseptic grids are tensor products (B_u C B_v^T): each lane
// takes a grid column j, computes the patch's column at t = x_j once
// (patch_eval.glsl: O(d^2) per column) and combines it with the s basis of
// every grid row it owns (O(d) per sample), from basis tables computed once
// per N on the CPU (osd::deviceBasisTable's layout, below). Lanes: C =
// min(N, W) columns at a time, B = W / C row groups, lane l on column
// l % C (+ C, ...) and rows l / C (+ B, ...); so each column is computed
// B times, and llvmpipe (W = its 8-lane subgroup) computes it once. Gregory
// patches (rational blends, not a tensor product) are evaluated point by
// point.
//
// Tables beyond patch_eval.glsl's:
//   items      the grid or point entries (4 words each)
//   basis      per grid parameter x_g (g < N) 22 vec4 entries: 0: (x_g, 0, 0, 0);
//              1 + 3v, 2 + 3v, 3 + 3v: the B-spline value, first and second difference weights of variant v
//              (bit 0: boundary before index 0, bit 1: after index 3); 13..15: Bernstein 3 (value, lower 1,
//              lower 2); 16..21: Bernstein 7 (value 0-3, 4-7; lower 1 0-3, 4-6; lower 2 0-3, 4-5). Float
//              bits, or doubles (2 texels per entry) in the double shaders.
// kDraw (constant 2): 0, vk::PointRecord per vertex; 1, vk::DrawVertex.
// Every entry of a dispatch is of kind kKind (patch_eval.glsl).
#version 450
#extension GL_GOOGLE_include_directive : require
#extension GL_EXT_control_flow_attributes : require

layout(local_size_x_id = 0) in;
layout(constant_id = 2) const int kDraw = 0;
layout(constant_id = 3) const int kPoints = 0;

#include "patch_eval.glsl"

layout(binding = 3) uniform usamplerBuffer items;
layout(binding = 4) uniform usamplerBuffer basis;
layout(std430, binding = 5) writeonly buffer Vertices { vec4 vertices[]; };

// firstItem: this dispatch's first entry; outputBase: the vertex index of
// vertices[0] (chunked dispatches); count: the points (point mode).
layout(push_constant) uniform Push { int groups; int firstItem; int outputBase; int count; } push;

const int kBasisEntries = 22;

#ifdef OSDG2_DOUBLE
VEC4 basisEntry(int e) {
    const uvec4 a = texelFetch(basis, 2 * e), b = texelFetch(basis, 2 * e + 1);
    return dvec4(packDouble2x32(a.xy), packDouble2x32(a.zw), packDouble2x32(b.xy), packDouble2x32(b.zw));
}
#else
VEC4 basisEntry(int e) { return uintBitsToFloat(texelFetch(basis, e)); }
#endif

void bsplineAt(int entry, int variant, out REAL value[4], out REAL first[3], out REAL second[2]) {
    const VEC4 v = basisEntry(entry + 1 + 3 * variant), f = basisEntry(entry + 2 + 3 * variant),
               s = basisEntry(entry + 3 + 3 * variant);
    value = REAL[4](v.x, v.y, v.z, v.w);
    first = REAL[3](f.x, f.y, f.z);
    second = REAL[2](s.x, s.y);
}

void bernstein7At(int entry, out REAL value[8], out REAL lower1[7], out REAL lower2[6]) {
    const VEC4 a = basisEntry(entry + 16), b = basisEntry(entry + 17), c = basisEntry(entry + 18),
               d = basisEntry(entry + 19), e = basisEntry(entry + 20), f = basisEntry(entry + 21);
    value = REAL[8](a.x, a.y, a.z, a.w, b.x, b.y, b.z, b.w);
    lower1 = REAL[7](c.x, c.y, c.z, c.w, d.x, d.y, d.z);
    lower2 = REAL[6](e.x, e.y, e.z, e.w, f.x, f.y);
}

void writeVertex(int index, Sample r, int kind, float s, float t) {
    if (kDraw != 0) {
        OSDG2_WRITE_DRAW_VERTEX(vertices, kDrawVectors * index, r, kind, s, t)
    } else {
        OSDG2_WRITE_RECORD(vertices, kRecordVectors * index, r)
    }
}

void evaluatePoint() {
    const int i = int(gl_GlobalInvocationID.x + gl_GlobalInvocationID.y * gl_NumWorkGroups.x * gl_WorkGroupSize.x);
    if (i >= push.count) return;
    const uvec4 item = texelFetch(items, push.firstItem + i);
    const int p = int(item.x);
    const float s = uintBitsToFloat(item.y), t = uintBitsToFloat(item.z);
    const PatchInfo info = patchInfoOf(p);
    writeVertex(int(item.w) - push.outputBase, evalPatchLocal(p, info, REAL(s), REAL(t)), info.kind, s, t);
}

void evaluateGrid() {
    const int w = int(gl_WorkGroupID.x + gl_WorkGroupID.y * gl_NumWorkGroups.x);
    if (w >= push.groups) return;
    const uvec4 grid = texelFetch(items, push.firstItem + w);
    const int p = int(grid.x), first = int(grid.y) - push.outputBase, n = int(grid.z), basisBase = int(grid.w);
    const PatchInfo info = patchInfoOf(p);
    const int lane = int(gl_LocalInvocationIndex), lanes = int(gl_WorkGroupSize.x);
    const int columnsAtOnce = min(n, lanes), rowGroups = lanes / columnsAtOnce, rowGroup = lane / columnsAtOnce;

    if (kKind == 2) {
        for (int k = lane; k < n * n; k += lanes) {
            const int i = k / n, j = k - i * n;
            const float s = float(basisEntry(basisBase + kBasisEntries * i).x);
            const float t = float(basisEntry(basisBase + kBasisEntries * j).x);
            writeVertex(first + k, evalPatchLocal(p, info, REAL(s), REAL(t)), info.kind, s, t);
        }
    } else if (kKind == 1 && rowGroup < rowGroups) {
        OSDG2_LOAD(H, L, info.firstIndexTexel, 64)
        for (int j = lane % columnsAtOnce; j < n; j += columnsAtOnce) {
            const int columnEntry = basisBase + kBasisEntries * j;
            REAL bt[8], bt1[7], bt2[6];
            bernstein7At(columnEntry, bt, bt1, bt2);
            Column7 column;
            OSDG2_COLUMN(column, H, L, 7, OSDG2_BEZIER7_INDEX, bt, bt1, bt2)
            const float t = float(basisEntry(columnEntry).x);
            for (int i = rowGroup; i < n; i += rowGroups) {
                const int rowEntry = basisBase + kBasisEntries * i;
                REAL bs[8], bs1[7], bs2[6];
                bernstein7At(rowEntry, bs, bs1, bs2);
                Sample r;
                OSDG2_COMBINE(r, column, 7, bs, bs1, bs2, 7, 42, 49)
                r.position = H[0] + (L[0] + r.position);
                writeVertex(first + i * n + j, finishSample(r, info), info.kind, float(basisEntry(rowEntry).x), t);
            }
        }
    } else if (kKind == 0 && rowGroup < rowGroups) {
        OSDG2_LOAD(H, L, info.firstIndexTexel, 16)
        const int variantOfS = variantS(info.boundary), variantOfT = variantT(info.boundary);
        for (int j = lane % columnsAtOnce; j < n; j += columnsAtOnce) {
            const int columnEntry = basisBase + kBasisEntries * j;
            REAL wt[4], qt[3], lt[2];
            bsplineAt(columnEntry, variantOfT, wt, qt, lt);
            Column3 column;
            OSDG2_COLUMN(column, H, L, 3, OSDG2_REGULAR_INDEX, wt, qt, lt)
            const float t = float(basisEntry(columnEntry).x);
            for (int i = rowGroup; i < n; i += rowGroups) {
                const int rowEntry = basisBase + kBasisEntries * i;
                REAL ws[4], qs[3], ls[2];
                bsplineAt(rowEntry, variantOfS, ws, qs, ls);
                Sample r;
                OSDG2_COMBINE(r, column, 3, ws, qs, ls, 1, 1, 1)
                r.position = H[0] + (L[0] + r.position);
                writeVertex(first + i * n + j, finishSample(r, info), info.kind, float(basisEntry(rowEntry).x), t);
            }
        }
    }

}

void main() {
    if (kPoints != 0)
        evaluatePoint();
    else
        evaluateGrid();
}
