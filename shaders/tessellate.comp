// Uniform tessellation: every patch sampled on an N x N grid of its own
// (s, t) = (i, j)/(N-1), i the s index; vertex i*N+j of patch p is vertex
// p*N*N + i*N + j, and each grid quad gives two triangles (counterclockwise
// in (s, t), so their normal agrees with du x dv).
#version 450
#extension GL_GOOGLE_include_directive : require
#extension GL_EXT_control_flow_attributes : require

layout(local_size_x = 64) in;

#include "patch_eval.glsl"

layout(std430, binding = 5) writeonly buffer Vertices { float vertices[]; };
layout(std430, binding = 6) writeonly buffer Indices { uint indices[]; };

// One dispatch covers patches firstPatch.. (count / N^2 of them); records and
// indices are written from the start of the buffers, index values global.
layout(push_constant) uniform Push { int count; int rowLength; int samples; int firstPatch; } push;

void main() {
    const int gid = int(gl_GlobalInvocationID.x) + int(gl_GlobalInvocationID.y) * push.rowLength;
    const int n = push.samples, perPatch = n * n;
    if (gid >= push.count) return;
    const int chunkPatch = gid / perPatch, local = gid - chunkPatch * perPatch;
    const int patchIndex = push.firstPatch + chunkPatch;
    const int i = local / n, j = local - i * n;
    const float step = 1.0 / float(n - 1);
    // Exact 0 and 1 on the patch edges, so that neighbours sample the same points.
    const float s = i == n - 1 ? 1.0 : float(i) * step, t = j == n - 1 ? 1.0 : float(j) * step;
    const Sample r = evalPatchLocal(patchIndex, s, t);
    OSDG2_WRITE_RECORD(vertices, kRecordFloats * gid, r)
    if (i < n - 1 && j < n - 1) {
        const int global = push.firstPatch * perPatch + gid;
        const uint v00 = uint(global), v10 = uint(global + n), v11 = uint(global + n + 1), v01 = uint(global + 1);
        const int q = 6 * (chunkPatch * (n - 1) * (n - 1) + i * (n - 1) + j);
        indices[q] = v00;
        indices[q + 1] = v10;
        indices[q + 2] = v11;
        indices[q + 3] = v00;
        indices[q + 4] = v11;
        indices[q + 5] = v01;
    }
}
