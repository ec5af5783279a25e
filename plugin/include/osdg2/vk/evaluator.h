// Vulkan compute evaluation of a G2 patch table, parallel to
// osd::CpuEvaluator: EvalStencils (base cage -> control points), EvalPatches
// (limit position, derivatives, normal and curvature at patch coordinates)
// and Tessellate (every patch on an N x N grid into one vertex and one index
// buffer). Works on far::buildExportTable's flat tables, so the shaders only
// know bicubic and biseptic Bezier patches and Gregory basis patches. The
// shaders compute in double where the device has shaderFloat64 (the default)
// or in float; the output records are float.
#pragma once

#include "osdg2/far/export_table.h"
#include "osdg2/vk/context.h"

#include <opensubdiv/osd/types.h>

#include <Eigen/Dense>

#include <cstdint>
#include <memory>
#include <vector>

namespace osdg2::vk {

namespace Osd = OpenSubdiv::Osd;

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

// The uniform tessellation: patch p's vertex i*N+j (i along the patch's s) is
// vertices[p*N*N + i*N + j]; two counterclockwise triangles per grid quad,
// 6 (N-1)^2 indices per patch in patch order.
struct Tessellation {
    int samples = 0;  // N
    std::vector<PointRecord> vertices;
    std::vector<std::uint32_t> indices;
};

enum class Precision {
    Automatic,  // double when the device supports shaderFloat64, else float
    Float,      // float arithmetic: fastest; derivatives of small patches lose digits (README)
    Double,     // double arithmetic (throws vk::Error without shaderFloat64)
};
const char* precisionName(Precision precision);  // "automatic", "float", "double"

class VkEvaluator {
public:
    // Uploads the flat tables of `table` (stencils, patches, ranges). Throws
    // std::invalid_argument for a table whose control points are shared
    // between patches of different anchors (buildExportTable gives each patch
    // its own), vk::Error when the device cannot hold it.
    // `table` must be far::buildExportTable(patchTable): the derivative scale
    // of each patch follows patchTable.EvaluateBasis (2^depth for OpenSubdiv's
    // regular and Gregory patches, 1/size for biseptic ones), so that the
    // results equal osd::evaluate's.
    VkEvaluator(std::shared_ptr<Context> context, const far::PatchTable& patchTable, const far::ExportTable& table,
                Precision precision = Precision::Automatic);
    ~VkEvaluator();

    // Control points from base positions (table.stencils.numBaseVertices of
    // them, else std::invalid_argument). Returns the seconds the device took
    // (upload excluded).
    double EvalStencils(const std::vector<Eigen::Vector3d>& basePositions);

    // One record per coordinate: handle.patchIndex the patch (the patch
    // table's index), (s, t) ptex (u, v) of its face as returned by
    // far::PatchMap. Needs EvalStencils first. Throws std::invalid_argument for
    // a patch index out of range. Returns the device seconds.
    double EvalPatches(const Osd::PatchCoord* coords, int numCoords, PointRecord* results);

    // Every patch on an N x N grid, N = samples >= 2. Needs EvalStencils
    // first. Returns the device seconds.
    double Tessellate(int samples, Tessellation& out);

    Precision GetPrecision() const { return precision_; }  // Float or Double
    int GetNumPatches() const { return numPatches_; }
    int GetNumControlPoints() const { return numControlPoints_; }
    Context& GetContext() const { return *context_; }

private:
    void requireControlPoints() const;
    // A scratch buffer of at least `bytes`, reallocated when too small.
    Buffer& scratch(std::unique_ptr<Buffer>& buffer, std::size_t bytes);

    std::shared_ptr<Context> context_;
    Precision precision_ = Precision::Float;
    int numPatches_ = 0, numControlPoints_ = 0, numBaseVertices_ = 0;
    std::vector<int> patchKinds_;
    std::unique_ptr<Pipeline> stencilPipeline_, evalPipeline_, tessellatePipeline_;
    std::unique_ptr<Buffer> sizes_, offsets_, indices_, weights_, anchors_;
    std::unique_ptr<Buffer> patches_, ranges_, controlPointIndices_, controlPoints_, basePositions_;
    std::unique_ptr<Buffer> coords_, results_, vertices_, triangleIndices_;
    bool haveControlPoints_ = false;
};

}  // namespace osdg2::vk
