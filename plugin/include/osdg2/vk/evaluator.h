// Vulkan compute evaluation of a G2 patch table, parallel to
// osd::CpuEvaluator and on the same tables: EvalStencils (base cage ->
// control points, GetControlPointStencilTable(), both stages), EvalPatches
// (limit position, derivatives, normal and curvature at patch coordinates:
// regular B-spline patches with OpenSubdiv's boundary rule, biseptic Bezier
// patches, Gregory basis patches, over GetPatchControlPoints()) and
// Tessellate (the samples of a tessellation pattern; grids by tensor
// products, one workgroup per patch). Control points are (hi, lo) pairs and
// a patch is evaluated relative to its first control point (README:
// measured bounds). The outputs are float.
#pragma once

#include "osdg2/far/patch_table.h"
#include "osdg2/osd/adaptive_tessellation.h"
#include "osdg2/osd/tessellation.h"
#include "osdg2/vk/context.h"

#include <opensubdiv/osd/types.h>

#include <Eigen/Dense>

#include <cstdint>
#include <functional>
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

// A vertex as a renderer draws it (TessellateVertices): position, unit
// normal, mean and Gaussian curvature, kMax (0 where not finite), the patch
// kind (0 regular, 1 biseptic, 2 Gregory) and the sample's (s, t) in its patch.
struct DrawVertex {
    float position[3], normal[3];
    float mean, gaussian, kMax, patchKind;
    float s, t;
};
static_assert(sizeof(DrawVertex) == 12 * sizeof(float), "DrawVertex must match the shaders' vertex");

// A tessellation on the device: vertices[k] is the record of
// pattern->vertices[k] (osd::tessellationPattern, the CPU's pattern: the N x N
// grid of every patch plus the midpoints of its transition edges), the
// triangles are pattern->indices.
struct Tessellation {
    std::shared_ptr<const osd::TessellationPattern> pattern;
    std::vector<PointRecord> vertices;
};

enum class Precision {
    Automatic,  // Float
    Float,      // float evaluation from float (hi, lo) control points; the stencils summed in double where the
                // device has shaderFloat64, else in float-float; curvature noisy where the second derivatives
                // are nearly tangential (README)
    Double,     // double arithmetic throughout (throws vk::Error without shaderFloat64): the precision tests'
};
const char* precisionName(Precision precision);  // "automatic", "float", "double"

class Evaluator {
public:
    // Uploads the flat tables of `table` (the control point stencil table's
    // two stages of rows without its identity rows, in slices of the
    // device's subgroup size; its spectral caps: per cap its 2-ring, per
    // valence in use the mode matrices and phases; the patches' control
    // point indices, kind, boundary mask, ptex range and derivative scale);
    // the same tables osd::CpuEvaluator evaluates. `table` must outlive the evaluator
    // (Tessellate builds its patterns from it). Throws vk::Error when the
    // device cannot hold a table (over its maxTexelBufferElements or
    // maxStorageBufferRange, out of memory), std::invalid_argument for an
    // index out of range, a table whose identity rows are not its base
    // vertices, or a low-pass table (far::PatchTableOptions::lowPassModes:
    // its mode patches are evaluated on the CPU only).
    Evaluator(std::shared_ptr<Context> context, const far::PatchTable& table,
              Precision precision = Precision::Automatic);
    ~Evaluator();

    // Control points from base positions (the stencil table's
    // numBaseVertices of them, else std::invalid_argument): the base
    // vertices are written in place (the identity rows), then on the device
    // in one submission: stage 1's rows, stage 2's rows, the spectral caps
    // (shaders/spectral_caps.comp: forward DFT, mode patches, inverse DFT).
    // Returns the seconds the device took (the host's writing of the base
    // vertices excluded).
    double EvalStencils(const std::vector<Eigen::Vector3d>& basePositions);

    // The GetNumControlPoints() control points EvalStencils wrote, read
    // back (hi + lo in double). Needs EvalStencils first.
    std::vector<Eigen::Vector3d> GetControlPoints() const;

    // One record per coordinate: handle.patchIndex the patch (the patch
    // table's index), (s, t) ptex (u, v) of its face as returned by
    // far::PatchMap. Needs EvalStencils first. Throws std::invalid_argument for
    // a patch index out of range. Dispatched in chunks whose buffers fit the
    // device's limits. Returns the device seconds.
    double EvalPatches(const OpenSubdiv::Osd::PatchCoord* coords, int numCoords, PointRecord* results);

    // Osd::CpuEvaluator's form: 3 floats per point in each non-null output;
    // only the derivatives asked for are computed (position only, up to the
    // first, up to the second). `position` must not be null. Same contract
    // otherwise.
    double EvalPatches(const OpenSubdiv::Osd::PatchCoord* coords, int numCoords, float* position, float* du = nullptr,
                       float* dv = nullptr, float* duu = nullptr, float* duv = nullptr, float* dvv = nullptr);

    // Evaluates osd::tessellationPattern(table, samples) (built once per N and
    // kept, with its device tables, until another N is asked for), samples =
    // N in 2..1024. Needs EvalStencils first. Returns the device seconds.
    double Tessellate(int samples, Tessellation& out);

    // A renderer's tessellation: every vertex of `pattern` (made for this
    // table; its device tables kept until another pattern is given) as a
    // DrawVertex in `vertices`, on the device, nothing read back. `vertices`
    // needs pattern->pattern.vertices.size() * sizeof(DrawVertex) bytes (else
    // std::invalid_argument); dispatched in chunks bound as ranges within the
    // device's storage buffer range. Needs EvalStencils first. Returns the
    // device seconds.
    double TessellateVertices(std::shared_ptr<const osd::AdaptiveTessellationPattern> pattern, Buffer& vertices);

    Precision GetPrecision() const { return precision_; }  // Float or Double
    int GetNumPatchesTotal() const { return numPatches_; }
    int GetNumControlPoints() const { return numControlPoints_; }
    Context& GetContext() const { return *context_; }

private:
    struct StencilStage;
    struct SpectralPass;
    struct DevicePattern;
    void requireControlPoints() const;
    // A scratch buffer of at least `bytes`, reallocated when too small.
    Buffer& scratch(std::unique_ptr<Buffer>& buffer, std::size_t bytes);
    // kind: 0 regular, 1 biseptic, 2 Gregory (one pipeline per kind).
    const Pipeline& evalPipeline(int order, bool record, int kind);
    const Pipeline& tessellatePipeline(bool points, bool draw, int kind);
    double evalPatches(const OpenSubdiv::Osd::PatchCoord* coords, int numCoords, int order, bool record,
                       const std::function<void(int begin, int count, const float* vectors)>& consume);
    // The device tables of a pattern (grids, points, bases) and its chunks.
    std::unique_ptr<DevicePattern> devicePattern(const std::vector<osd::TessellationSample>& vertices,
                                                 const std::vector<std::uint32_t>& patchVertices,
                                                 const std::function<int(int patch)>& gridSamples,
                                                 std::size_t chunkVertices);
    // Records chunk `chunk` of `pattern` into `out`, whose first element is
    // vertex bufferFirstVertex.
    void dispatchPattern(const DevicePattern& pattern, bool draw, Buffer& out, std::size_t bufferFirstVertex,
                         std::size_t chunk, Batch& batch);
    // The vertices between aligned storage binding offsets.
    std::size_t bindingStep(std::size_t vertexBytes) const;

    std::shared_ptr<Context> context_;
    const far::PatchTable* table_ = nullptr;
    Precision precision_ = Precision::Float;
    bool accumulateDouble_ = false;  // float precision, stencils summed in double
    int numPatches_ = 0, numControlPoints_ = 0, numBaseVertices_ = 0, firstLocalPoint_ = 0, sliceWidth_ = 1;
    std::unique_ptr<StencilStage> stages_[2];
    std::unique_ptr<Pipeline> stencilPipeline_;
    std::unique_ptr<SpectralPass> spectral_;
    std::unique_ptr<Pipeline> spectralPipelines_[3];  // per pass of spectral_caps.comp
    std::unique_ptr<Pipeline> evalPipelines_[3][2][3], tessellatePipelines_[2][2][3];
    std::vector<std::uint8_t> patchKinds_;
    std::unique_ptr<Buffer> patchInfo_, controlPointIndices_, controlPoints_;
    std::unique_ptr<Buffer> coords_, results_, vertices_;
    // The pattern of the last Tessellate and its device form.
    std::shared_ptr<const osd::TessellationPattern> pattern_;
    std::unique_ptr<DevicePattern> devicePattern_;
    // The pattern of the last TessellateVertices and its device form.
    std::shared_ptr<const osd::AdaptiveTessellationPattern> drawPattern_;
    std::unique_ptr<DevicePattern> drawDevicePattern_;
    bool haveControlPoints_ = false;
};

}  // namespace osdg2::vk
