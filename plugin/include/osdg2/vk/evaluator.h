// Vulkan compute evaluation of a G2 patch table, parallel to
// osd::CpuEvaluator and on the same tables: EvalStencils (base cage ->
// control points, GetControlPointStencilTable()), EvalPatches (limit
// position, derivatives, normal and curvature at patch coordinates: regular
// B-spline patches with OpenSubdiv's boundary rule, biseptic Bezier patches,
// Gregory basis patches, over GetPatchControlPoints()) and Tessellate (the
// samples of osd::tessellationPattern, watertight at T-junctions). The
// shaders compute in double where the device has shaderFloat64 (the default)
// or in float; either way control points are (hi, lo) pairs and a patch is
// evaluated relative to its first control point (README: measured bounds).
// The output records are float.
#pragma once

#include "osdg2/far/patch_table.h"
#include "osdg2/osd/tessellation.h"
#include "osdg2/vk/context.h"

#include <opensubdiv/osd/types.h>

#include <Eigen/Dense>

#include <cstdint>
#include <memory>
#include <vector>

namespace osdg2::vk {

// One output sample, the shaders' record layout (shaders/patch_eval.glsl):
// derivatives with respect to the ptex face's (u, v); normal du x dv
// normalized; H, K with respect to that normal; principal curvatures
// kMax >= kMin (osd::curvatureOf's conventions); the second fundamental form
// L, M, N = normal . (duu, duv, dvv) computed before rounding to float. Where
// the second derivatives are large and nearly tangential (distorted
// parametrizations near high-valence vertices), curvature recomputed from the
// float duu, duv, dvv loses its digits; from du, dv, normal and secondForm it
// keeps them (replace duu by L * normal etc.).
struct PointRecord {
    float position[3], du[3], dv[3], duu[3], duv[3], dvv[3], normal[3];
    float mean, gaussian, kMax, kMin;
    float secondForm[3];
};
constexpr int kRecordFloats = 28;
static_assert(sizeof(PointRecord) == kRecordFloats * sizeof(float), "PointRecord must match the shaders' record");

// A tessellation on the device: vertices[k] is the record of
// pattern->vertices[k] (osd::tessellationPattern, the CPU's pattern: the N x N
// grid of every patch plus the midpoints of its transition edges), the
// triangles are pattern->indices.
struct Tessellation {
    std::shared_ptr<const osd::TessellationPattern> pattern;
    std::vector<PointRecord> vertices;
};

enum class Precision {
    Automatic,  // double when the device supports shaderFloat64, else float
    Float,      // float arithmetic: positions, derivatives at float precision; curvature noisy
                // where the second derivatives are nearly tangential (README)
    Double,     // double arithmetic (throws vk::Error without shaderFloat64)
};
const char* precisionName(Precision precision);  // "automatic", "float", "double"

class Evaluator {
public:
    // Uploads the flat tables of `table` as they are (the control point
    // stencil table without its identity rows, the patches' control point
    // indices, kind, boundary mask, ptex range and derivative scale); the
    // same tables osd::CpuEvaluator evaluates. `table` must outlive the
    // evaluator (Tessellate builds its patterns from it). Throws vk::Error
    // when the device cannot hold a table (a buffer over its
    // maxStorageBufferRange, out of memory), std::invalid_argument for a
    // control point index out of range.
    Evaluator(std::shared_ptr<Context> context, const far::PatchTable& table,
              Precision precision = Precision::Automatic);
    ~Evaluator();

    // Control points from base positions (the stencil table's
    // numBaseVertices of them, else std::invalid_argument). Returns the
    // seconds the device took (upload excluded).
    double EvalStencils(const std::vector<Eigen::Vector3d>& basePositions);

    // One record per coordinate: handle.patchIndex the patch (the patch
    // table's index), (s, t) ptex (u, v) of its face as returned by
    // far::PatchMap. Needs EvalStencils first. Throws std::invalid_argument for
    // a patch index out of range. Dispatched in chunks whose buffers fit the
    // device's storage buffer range. Returns the device seconds.
    double EvalPatches(const OpenSubdiv::Osd::PatchCoord* coords, int numCoords, PointRecord* results);

    // Evaluates osd::tessellationPattern(table, samples) (built once per N and
    // kept, with its samples on the device, until another N is asked for),
    // samples = N in 2..1024. Needs EvalStencils first. Returns the device seconds.
    double Tessellate(int samples, Tessellation& out);

    Precision GetPrecision() const { return precision_; }  // Float or Double
    int GetNumPatchesTotal() const { return numPatches_; }
    int GetNumControlPoints() const { return numControlPoints_; }
    Context& GetContext() const { return *context_; }

private:
    void requireControlPoints() const;
    // A scratch buffer of at least `bytes`, reallocated when too small.
    Buffer& scratch(std::unique_ptr<Buffer>& buffer, std::size_t bytes);

    std::shared_ptr<Context> context_;
    const far::PatchTable* table_ = nullptr;
    Precision precision_ = Precision::Float;
    int numPatches_ = 0, numControlPoints_ = 0, numBaseVertices_ = 0, numCopies_ = 0, firstLocalPoint_ = 0;
    std::unique_ptr<Pipeline> stencilPipeline_, localPointPipeline_, evalPipeline_, tessellatePipeline_;
    // The stencil rows of one stage on the device (see uploadRows).
    struct StencilRows {
        int count = 0;
        std::unique_ptr<Buffer> sizes, offsets, indices, weights;
    };
    StencilRows uploadRows(const far::StencilTable& stencils, int begin, int end, int indexLimit, bool useDouble,
                           const char* what) const;
    // The rows over base vertices after the identity ones; the local points.
    StencilRows stages_[2];
    std::unique_ptr<Buffer> patches_, ranges_, controlPointIndices_, controlPoints_, basePositions_;
    std::unique_ptr<Buffer> coords_, results_, vertices_;
    // The pattern of the last Tessellate and its samples in chunks of at most
    // chunkSamples_ (patch, s, t) triples.
    std::shared_ptr<const osd::TessellationPattern> pattern_;
    std::vector<std::unique_ptr<Buffer>> patternSamples_;
    std::size_t chunkSamples_ = 0;
    bool haveControlPoints_ = false;
};

}  // namespace osdg2::vk
