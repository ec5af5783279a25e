// The Vulkan evaluator: flat tables in storage buffers, one compute pipeline
// per shader (shaders/*.comp, embedded as SPIR-V at build time).
#include "osdg2/vk/evaluator.h"

#include "eval_patches_f32.spv.h"
#include "eval_patches_f64.spv.h"
#include "stencils_f32.spv.h"
#include "stencils_f64.spv.h"
#include "tessellate_f32.spv.h"
#include "tessellate_f64.spv.h"

#include <algorithm>
#include <cstring>
#include <stdexcept>

namespace osdg2::vk {

namespace Far = OpenSubdiv::Far;

namespace {

template <class T>
std::unique_ptr<Buffer> upload(const std::shared_ptr<Context>& context, const std::vector<T>& values) {
    auto buffer = std::make_unique<Buffer>(context, values.size() * sizeof(T));
    buffer->upload(values.data(), values.size() * sizeof(T));
    return buffer;
}

int kindCode(far::PatchKind kind) {
    switch (kind) {
        case far::PatchKind::Regular: return 0;
        case far::PatchKind::Biseptic: return 1;
        case far::PatchKind::Gregory: return 2;
    }
    return 0;
}

}  // namespace

const char* precisionName(Precision precision) {
    switch (precision) {
        case Precision::Automatic: return "automatic";
        case Precision::Float: return "float";
        case Precision::Double: return "double";
    }
    return "?";
}

VkEvaluator::VkEvaluator(std::shared_ptr<Context> context, const far::PatchTable& patchTable,
                         const far::ExportTable& table, Precision precision)
    : context_(std::move(context)) {
    if (precision == Precision::Double && !context_->supportsFloat64())
        throw Error("vulkan: " + context_->deviceName() + " has no shaderFloat64 (use float precision)");
    precision_ = precision == Precision::Automatic ? (context_->supportsFloat64() ? Precision::Double : Precision::Float)
                                                   : precision;
    const bool useDouble = precision_ == Precision::Double;
    if (static_cast<int>(table.patches.size()) != patchTable.GetNumPatches())
        throw std::invalid_argument("VkEvaluator: the export table is not the patch table's");
    const far::StencilTable& stencils = table.stencils;
    numPatches_ = static_cast<int>(table.patches.size());
    numControlPoints_ = stencils.GetNumStencils();
    numBaseVertices_ = stencils.numBaseVertices;

    // Anchor of each patch: the first base vertex of its first point's
    // stencil, as osd::measureEdgeContinuity picks its origin.
    std::vector<int> patchWords(4 * static_cast<std::size_t>(numPatches_), 0);
    std::vector<float> ranges(4 * static_cast<std::size_t>(numPatches_), 0.0f);
    std::vector<int> anchors(numControlPoints_, -1);
    for (int p = 0; p < numPatches_; ++p) {
        const far::ExportPatch& patch = table.patches[p];
        const int firstPoint = table.controlPoints[patch.firstControlPoint];
        const int anchor = stencils.sizes[firstPoint] > 0 ? stencils.indices[stencils.offsets[firstPoint]] : 0;
        patchWords[4 * p] = kindCode(patch.kind);
        patchWords[4 * p + 1] = patch.firstControlPoint;
        patchWords[4 * p + 2] = anchor;
        ranges[4 * p] = static_cast<float>(patch.range.u0);
        ranges[4 * p + 1] = static_cast<float>(patch.range.v0);
        ranges[4 * p + 2] = static_cast<float>(patch.range.size);
        // Derivatives as far::PatchTable::EvaluateBasis (OpenSubdiv's
        // convention for every kind): scaled by 2^depth, which on the
        // sub-faces of a non-quad face is twice 1/size. Exact in float.
        const Far::PatchParam& param = patchTable.GetPatch(p).param;
        ranges[4 * p + 3] = static_cast<float>(1 << param.GetDepth());
        patchKinds_.push_back(patchWords[4 * p]);
        for (int k = 0; k < patch.numControlPoints; ++k) {
            const int c = table.controlPoints[patch.firstControlPoint + k];
            if (anchors[c] >= 0 && anchors[c] != anchor)
                throw std::invalid_argument("VkEvaluator: control point " + std::to_string(c) +
                                            " is shared by patches with different anchors");
            anchors[c] = anchor;
        }
    }
    for (int& anchor : anchors) anchor = std::max(anchor, 0);  // points no patch uses

    sizes_ = upload(context_, stencils.sizes);
    offsets_ = upload(context_, stencils.offsets);
    indices_ = upload(context_, stencils.indices);
    weights_ = useDouble ? upload(context_, stencils.weights)
                         : upload(context_, std::vector<float>(stencils.weights.begin(), stencils.weights.end()));
    anchors_ = upload(context_, anchors);
    patches_ = upload(context_, patchWords);
    ranges_ = upload(context_, ranges);
    controlPointIndices_ = upload(context_, table.controlPoints);
    // Double: 3 doubles per point; float: 3 floats per control point and a
    // float-float pair (6 floats) per base vertex. 24 bytes per base vertex both ways.
    const std::size_t real = useDouble ? sizeof(double) : sizeof(float);
    controlPoints_ = std::make_unique<Buffer>(context_, 3 * real * static_cast<std::size_t>(numControlPoints_));
    basePositions_ = std::make_unique<Buffer>(context_, 24 * static_cast<std::size_t>(numBaseVertices_));

#define OSDG2_PIPELINE(name) \
    std::make_unique<Pipeline>(context_, useDouble ? name##_f64 : name##_f32, useDouble ? sizeof name##_f64 : sizeof name##_f32, 7)
    stencilPipeline_ = OSDG2_PIPELINE(osdg2_spv_stencils);
    evalPipeline_ = OSDG2_PIPELINE(osdg2_spv_eval_patches);
    tessellatePipeline_ = OSDG2_PIPELINE(osdg2_spv_tessellate);
#undef OSDG2_PIPELINE
}

VkEvaluator::~VkEvaluator() = default;

Buffer& VkEvaluator::scratch(std::unique_ptr<Buffer>& buffer, std::size_t bytes) {
    if (!buffer || buffer->size() < bytes) {
        buffer.reset();
        buffer = std::make_unique<Buffer>(context_, bytes);
    }
    return *buffer;
}

void VkEvaluator::requireControlPoints() const {
    if (!haveControlPoints_) throw std::logic_error("VkEvaluator: EvalStencils must run before evaluation");
}

double VkEvaluator::EvalStencils(const std::vector<Eigen::Vector3d>& basePositions) {
    if (static_cast<int>(basePositions.size()) != numBaseVertices_)
        throw std::invalid_argument("VkEvaluator::EvalStencils: " + std::to_string(basePositions.size()) +
                                    " base positions, the table has " + std::to_string(numBaseVertices_));
    if (precision_ == Precision::Double) {
        double* positions = static_cast<double*>(basePositions_->data());
        for (std::size_t b = 0; b < basePositions.size(); ++b)
            for (int c = 0; c < 3; ++c) positions[3 * b + c] = basePositions[b][c];
    } else {
        // Float-float: x = hi + lo to about 48 bits, so that base - anchor in
        // the shader is exact at the patch's scale.
        float* pairs = static_cast<float*>(basePositions_->data());
        for (std::size_t b = 0; b < basePositions.size(); ++b)
            for (int c = 0; c < 3; ++c) {
                const float hi = static_cast<float>(basePositions[b][c]);
                pairs[6 * b + c] = hi;
                pairs[6 * b + 3 + c] = static_cast<float>(basePositions[b][c] - static_cast<double>(hi));
            }
    }
    const double seconds = stencilPipeline_->dispatch(
        {sizes_.get(), offsets_.get(), indices_.get(), weights_.get(), anchors_.get(), basePositions_.get(),
         controlPoints_.get()},
        numControlPoints_);
    haveControlPoints_ = true;
    return seconds;
}

double VkEvaluator::EvalPatches(const Osd::PatchCoord* coords, int numCoords, PointRecord* results) {
    requireControlPoints();
    for (int i = 0; i < numCoords; ++i)
        if (coords[i].handle.patchIndex < 0 || coords[i].handle.patchIndex >= numPatches_)
            throw std::invalid_argument("VkEvaluator::EvalPatches: patch index " +
                                        std::to_string(coords[i].handle.patchIndex) + " out of range");
    // Chunks that fit the device's storage buffer range.
    const std::size_t recordBytes = sizeof(PointRecord);
    const int chunk = static_cast<int>(
        std::min<std::size_t>(std::max(numCoords, 1), context_->maxStorageBufferRange() / recordBytes));
    Buffer& coordBuffer = scratch(coords_, 16 * static_cast<std::size_t>(chunk));
    Buffer& resultBuffer = scratch(results_, recordBytes * chunk);
    double seconds = 0.0;
    for (int begin = 0; begin < numCoords; begin += chunk) {
        const int count = std::min(chunk, numCoords - begin);
        std::uint32_t* words = static_cast<std::uint32_t*>(coordBuffer.data());
        for (int i = 0; i < count; ++i) {
            const Osd::PatchCoord& coord = coords[begin + i];
            words[4 * i] = static_cast<std::uint32_t>(coord.handle.patchIndex);
            std::memcpy(&words[4 * i + 1], &coord.s, sizeof(float));
            std::memcpy(&words[4 * i + 2], &coord.t, sizeof(float));
            words[4 * i + 3] = 0;
        }
        seconds += evalPipeline_->dispatch({patches_.get(), ranges_.get(), controlPointIndices_.get(),
                                            controlPoints_.get(), basePositions_.get(), &coordBuffer, &resultBuffer},
                                           count);
        resultBuffer.download(results + begin, recordBytes * count);
    }
    return seconds;
}

double VkEvaluator::Tessellate(int samples, Tessellation& out) {
    requireControlPoints();
    if (samples < 2 || samples > 1024) throw std::invalid_argument("VkEvaluator::Tessellate: samples must lie in 2..1024");
    const std::size_t perPatch = static_cast<std::size_t>(samples) * samples;
    const std::size_t indicesPerPatch = 6 * static_cast<std::size_t>(samples - 1) * (samples - 1);
    const std::size_t total = perPatch * numPatches_;
    if (total > 0xffffffffu) throw std::invalid_argument("VkEvaluator::Tessellate: more than 2^32 vertices");
    out.samples = samples;
    out.vertices.resize(total);
    out.indices.resize(indicesPerPatch * numPatches_);
    const std::size_t range = context_->maxStorageBufferRange();
    const int chunk = static_cast<int>(std::max<std::size_t>(
        1, std::min({static_cast<std::size_t>(std::max(numPatches_, 1)), range / (perPatch * sizeof(PointRecord)),
                     range / (indicesPerPatch * sizeof(std::uint32_t)), (std::size_t{1} << 30) / perPatch})));
    Buffer& vertexBuffer = scratch(vertices_, perPatch * sizeof(PointRecord) * chunk);
    Buffer& indexBuffer = scratch(triangleIndices_, indicesPerPatch * sizeof(std::uint32_t) * chunk);
    double seconds = 0.0;
    for (int first = 0; first < numPatches_; first += chunk) {
        const int count = std::min(chunk, numPatches_ - first);
        seconds += tessellatePipeline_->dispatch({patches_.get(), ranges_.get(), controlPointIndices_.get(),
                                                  controlPoints_.get(), basePositions_.get(), &vertexBuffer,
                                                  &indexBuffer},
                                                 static_cast<int>(perPatch * count), {samples, first});
        vertexBuffer.download(out.vertices.data() + perPatch * first, perPatch * count * sizeof(PointRecord));
        indexBuffer.download(out.indices.data() + indicesPerPatch * first,
                             indicesPerPatch * count * sizeof(std::uint32_t));
    }
    return seconds;
}

}  // namespace osdg2::vk
