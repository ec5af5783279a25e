// The Vulkan evaluator: far::PatchTable's flat tables in storage buffers, one
// compute pipeline per shader (shaders/*.comp, embedded as SPIR-V at build
// time).
#include "osdg2/vk/evaluator.h"

#include "osdg2/far/export_table.h"

#include "eval_patches_f32.spv.h"
#include "eval_patches_f64.spv.h"
#include "local_points_f32.spv.h"
#include "local_points_f64.spv.h"
#include "stencils_f32.spv.h"
#include "stencils_f64.spv.h"
#include "tessellate_f32.spv.h"
#include "tessellate_f64.spv.h"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <stdexcept>

namespace osdg2::vk {

namespace Far = OpenSubdiv::Far;
namespace Osd = OpenSubdiv::Osd;

namespace {

template <class T>
std::unique_ptr<Buffer> upload(const std::shared_ptr<Context>& context, const T* values, std::size_t count,
                               const char* what) {
    const std::size_t bytes = count * sizeof(T);
    if (bytes > context->maxStorageBufferRange())
        throw Error("vulkan: the " + std::string(what) + " table needs " + std::to_string(bytes) +
                    " bytes, over the device's storage buffer range of " +
                    std::to_string(context->maxStorageBufferRange()) + " bytes");
    auto buffer = std::make_unique<Buffer>(context, bytes);
    buffer->upload(values, bytes);
    return buffer;
}

template <class T>
std::unique_ptr<Buffer> upload(const std::shared_ptr<Context>& context, const std::vector<T>& values, const char* what) {
    return upload(context, values.data(), values.size(), what);
}

}  // namespace

// Rows [begin, end) of `stencils`: the span of their entries, offsets from
// its start, every index checked against `indexLimit`.
Evaluator::StencilRows Evaluator::uploadRows(const far::StencilTable& stencils, int begin, int end,
                                             int indexLimit, bool useDouble, const char* what) const {
    StencilRows out;
    out.count = end - begin;
    const std::size_t rows = static_cast<std::size_t>(out.count);
    std::size_t firstEntry = stencils.indices.size(), lastEntry = 0;
    for (int r = begin; r < end; ++r) {
        const std::size_t first = static_cast<std::size_t>(stencils.offsets[r]);
        const std::size_t last = first + static_cast<std::size_t>(stencils.sizes[r]);
        if (stencils.offsets[r] < 0 || stencils.sizes[r] < 0 || last > stencils.indices.size())
            throw std::invalid_argument("vk::Evaluator: " + std::string(what) + " " + std::to_string(r) +
                                        " out of its table");
        firstEntry = std::min(firstEntry, first);
        lastEntry = std::max(lastEntry, last);
    }
    if (lastEntry < firstEntry) firstEntry = lastEntry = 0;
    const std::size_t entries = lastEntry - firstEntry;
    std::vector<int> offsets(rows);
    for (std::size_t r = 0; r < rows; ++r) offsets[r] = stencils.offsets[begin + r] - static_cast<int>(firstEntry);
    for (std::size_t k = firstEntry; k < lastEntry; ++k)
        if (stencils.indices[k] < 0 || stencils.indices[k] >= indexLimit)
            throw std::invalid_argument("vk::Evaluator: " + std::string(what) + " entry on point " +
                                        std::to_string(stencils.indices[k]) + " out of range");
    // Buffers need at least one element.
    const int none = 0;
    out.sizes = rows > 0 ? upload(context_, stencils.sizes.data() + begin, rows, "stencil sizes")
                         : upload(context_, &none, 1, "stencil sizes");
    out.offsets = rows > 0 ? upload(context_, offsets, "stencil offsets") : upload(context_, &none, 1, "stencil offsets");
    out.indices = entries > 0 ? upload(context_, stencils.indices.data() + firstEntry, entries, "stencil indices")
                              : upload(context_, &none, 1, "stencil indices");
    if (useDouble) {
        const double zero = 0.0;
        out.weights = entries > 0 ? upload(context_, stencils.weights.data() + firstEntry, entries, "stencil weights")
                                  : upload(context_, &zero, 1, "stencil weights");
    } else {
        // Float-float weights: hi = float(w), lo = float(w - hi).
        std::vector<float> pairs(std::max<std::size_t>(2 * entries, 2), 0.0f);
        for (std::size_t k = 0; k < entries; ++k) {
            const double w = stencils.weights[firstEntry + k];
            pairs[2 * k] = static_cast<float>(w);
            pairs[2 * k + 1] = static_cast<float>(w - static_cast<double>(pairs[2 * k]));
        }
        out.weights = upload(context_, pairs, "stencil weights");
    }
    return out;
}

namespace {

int kindCode(far::PatchKind kind) {
    switch (kind) {
        case far::PatchKind::Regular: return 0;
        case far::PatchKind::Biseptic: return 1;
        case far::PatchKind::Gregory: return 2;
    }
    return 0;
}

// Bytes per base position on the device, as 4-vectors (one vector load per
// point, which llvmpipe gathers far faster than 3 scalars): (x, y, z, 0) in
// double, or the float-float pair (hi, 0), (lo, 0). Control points are pairs
// (hi, 0), (lo, 0) of REAL 4-vectors.
constexpr std::size_t kBaseBytes = 32;

// Most points or samples per dispatch, also where the device's storage buffer
// range would allow more (GPUs: up to 4 GiB), to keep the host-visible
// scratch buffers at a few hundred MB.
constexpr std::size_t kMaxChunk = std::size_t{1} << 22;

}  // namespace

const char* precisionName(Precision precision) {
    switch (precision) {
        case Precision::Automatic: return "automatic";
        case Precision::Float: return "float";
        case Precision::Double: return "double";
    }
    return "?";
}

Evaluator::Evaluator(std::shared_ptr<Context> context, const far::PatchTable& table, Precision precision)
    : context_(std::move(context)), table_(&table) {
    if (precision == Precision::Double && !context_->supportsFloat64())
        throw Error("vulkan: " + context_->deviceName() + " has no shaderFloat64 (use float precision)");
    precision_ = precision == Precision::Automatic ? (context_->supportsFloat64() ? Precision::Double : Precision::Float)
                                                   : precision;
    const bool useDouble = precision_ == Precision::Double;
    const far::StencilTable& stencils = table.GetControlPointStencilTable();
    numPatches_ = table.GetNumPatchesTotal();
    numControlPoints_ = stencils.GetNumStencils();
    numBaseVertices_ = stencils.numBaseVertices;
    numCopies_ = stencils.numCopies;
    firstLocalPoint_ = stencils.FirstLocalPoint();
    if (numCopies_ < 0 || numCopies_ > firstLocalPoint_ || firstLocalPoint_ < 0)
        throw std::invalid_argument("vk::Evaluator: inconsistent stencil table stages");
    // The rows after the identity ones (copied by the shader) over base
    // vertices, then the local points over the control points before them.
    stages_[0] = uploadRows(stencils, numCopies_, firstLocalPoint_, numBaseVertices_, useDouble, "stencil");
    stages_[1] = uploadRows(stencils, firstLocalPoint_, numControlPoints_, firstLocalPoint_, useDouble, "local point");

    // Per patch: kind, first control point entry, boundary mask; ptex range
    // and the derivative scale of far::PatchTable::EvaluateBasis (2^depth for
    // every kind; exact in float).
    std::vector<int> patchWords(4 * static_cast<std::size_t>(numPatches_), 0);
    std::vector<float> ranges(4 * static_cast<std::size_t>(numPatches_), 0.0f);
    for (int p = 0; p < numPatches_; ++p) {
        const far::PatchTable::Patch& patch = table.GetPatch(p);
        const far::PtexRange range = far::ptexRange(patch.param);
        patchWords[4 * p] = kindCode(patch.kind);
        patchWords[4 * p + 1] = patch.firstControlPoint;
        patchWords[4 * p + 2] = patch.kind == far::PatchKind::Regular ? patch.param.GetBoundary() : 0;
        ranges[4 * p] = static_cast<float>(range.u0);
        ranges[4 * p + 1] = static_cast<float>(range.v0);
        ranges[4 * p + 2] = static_cast<float>(range.size);
        ranges[4 * p + 3] = static_cast<float>(1 << patch.param.GetDepth());
    }
    int numEntries = 0;  // length of GetPatchControlPoints() (the caps' points need not come last)
    for (int p = 0; p < numPatches_; ++p)
        numEntries = std::max(numEntries, table.GetPatch(p).firstControlPoint + table.GetPatch(p).numControlPoints);
    for (int k = 0; k < numEntries; ++k)
        if (table.GetPatchControlPoints()[k] < 0 || table.GetPatchControlPoints()[k] >= numControlPoints_)
            throw std::invalid_argument("vk::Evaluator: control point index " +
                                        std::to_string(table.GetPatchControlPoints()[k]) + " out of range");
    patches_ = upload(context_, patchWords, "patch");
    ranges_ = upload(context_, ranges, "patch range");
    controlPointIndices_ = upload(context_, table.GetPatchControlPoints(), static_cast<std::size_t>(numEntries),
                                  "control point index");
    const std::size_t pointBytes = 8 * (useDouble ? sizeof(double) : sizeof(float));
    for (const auto& [bytes, what] :
         {std::make_pair(pointBytes * static_cast<std::size_t>(numControlPoints_), "control point"),
          std::make_pair(kBaseBytes * static_cast<std::size_t>(numBaseVertices_), "base position")})
        if (bytes > context_->maxStorageBufferRange())
            throw Error("vulkan: the " + std::string(what) + " buffer needs " + std::to_string(bytes) +
                        " bytes, over the device's storage buffer range");
    controlPoints_ = std::make_unique<Buffer>(context_, pointBytes * static_cast<std::size_t>(numControlPoints_));
    basePositions_ = std::make_unique<Buffer>(context_, kBaseBytes * static_cast<std::size_t>(numBaseVertices_));

#define OSDG2_PIPELINE(name) \
    std::make_unique<Pipeline>(context_, useDouble ? name##_f64 : name##_f32, useDouble ? sizeof name##_f64 : sizeof name##_f32, 6)
    stencilPipeline_ = OSDG2_PIPELINE(osdg2_spv_stencils);
    localPointPipeline_ = std::make_unique<Pipeline>(
        context_, useDouble ? osdg2_spv_local_points_f64 : osdg2_spv_local_points_f32,
        useDouble ? sizeof osdg2_spv_local_points_f64 : sizeof osdg2_spv_local_points_f32, 5);
    evalPipeline_ = OSDG2_PIPELINE(osdg2_spv_eval_patches);
    tessellatePipeline_ = OSDG2_PIPELINE(osdg2_spv_tessellate);
#undef OSDG2_PIPELINE
}

Evaluator::~Evaluator() = default;

Buffer& Evaluator::scratch(std::unique_ptr<Buffer>& buffer, std::size_t bytes) {
    if (!buffer || buffer->size() < bytes) {
        buffer.reset();
        buffer = std::make_unique<Buffer>(context_, bytes);
    }
    return *buffer;
}

void Evaluator::requireControlPoints() const {
    if (!haveControlPoints_) throw std::logic_error("vk::Evaluator: EvalStencils must run before evaluation");
}

double Evaluator::EvalStencils(const std::vector<Eigen::Vector3d>& basePositions) {
    if (static_cast<int>(basePositions.size()) != numBaseVertices_)
        throw std::invalid_argument("vk::Evaluator::EvalStencils: " + std::to_string(basePositions.size()) +
                                    " base positions, the table has " + std::to_string(numBaseVertices_));
    if (precision_ == Precision::Double) {
        double* positions = static_cast<double*>(basePositions_->data());
        for (std::size_t b = 0; b < basePositions.size(); ++b) {
            for (int c = 0; c < 3; ++c) positions[4 * b + c] = basePositions[b][c];
            positions[4 * b + 3] = 0.0;
        }
    } else {
        // Float-float pairs x = hi + lo with every hi on one grid of spacing
        // 2^e, |hi| <= 2^22 * 2^e: the difference of two hi is then a
        // multiple of 2^e below 2^23 * 2^e, exact in float, which the stencil
        // shader relies on. lo = x - hi rounded (|lo| <= 2^(e-1)), about 46
        // bits in all.
        double largest = 0.0;
        for (const Eigen::Vector3d& p : basePositions) largest = std::max(largest, p.cwiseAbs().maxCoeff());
        int exponent = 0;
        std::frexp(largest, &exponent);  // largest < 2^exponent
        const double grid = std::ldexp(1.0, exponent - 22);
        float* pairs = static_cast<float*>(basePositions_->data());
        for (std::size_t b = 0; b < basePositions.size(); ++b) {
            for (int c = 0; c < 3; ++c) {
                const double hi = largest > 0.0 ? std::nearbyint(basePositions[b][c] / grid) * grid : 0.0;
                pairs[8 * b + c] = static_cast<float>(hi);
                pairs[8 * b + 4 + c] = static_cast<float>(basePositions[b][c] - hi);
            }
            pairs[8 * b + 3] = pairs[8 * b + 7] = 0.0f;
        }
    }
    // The stencils shader covers the identity rows and the first stage; the
    // local points follow from what it wrote.
    const StencilRows& first = stages_[0];
    double seconds = stencilPipeline_->dispatch({first.sizes.get(), first.offsets.get(), first.indices.get(),
                                                 first.weights.get(), basePositions_.get(), controlPoints_.get()},
                                                firstLocalPoint_, {numCopies_});
    const StencilRows& local = stages_[1];
    if (local.count > 0)
        seconds += localPointPipeline_->dispatch(
            {local.sizes.get(), local.offsets.get(), local.indices.get(), local.weights.get(), controlPoints_.get()},
            local.count, {firstLocalPoint_});
    haveControlPoints_ = true;
    return seconds;
}

double Evaluator::EvalPatches(const Osd::PatchCoord* coords, int numCoords, PointRecord* results) {
    requireControlPoints();
    for (int i = 0; i < numCoords; ++i)
        if (coords[i].handle.patchIndex < 0 || coords[i].handle.patchIndex >= numPatches_)
            throw std::invalid_argument("vk::Evaluator::EvalPatches: patch index " +
                                        std::to_string(coords[i].handle.patchIndex) + " out of range");
    // Chunks that fit the device's storage buffer range.
    const std::size_t recordBytes = sizeof(PointRecord);
    const int chunk = static_cast<int>(std::min<std::size_t>(
        {static_cast<std::size_t>(std::max(numCoords, 1)), context_->maxStorageBufferRange() / recordBytes, kMaxChunk}));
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
                                            controlPoints_.get(), &coordBuffer, &resultBuffer},
                                           count);
        resultBuffer.download(results + begin, recordBytes * count);
    }
    return seconds;
}

double Evaluator::Tessellate(int samples, Tessellation& out) {
    requireControlPoints();
    if (samples < 2 || samples > 1024) throw std::invalid_argument("vk::Evaluator::Tessellate: samples must lie in 2..1024");
    if (!pattern_ || pattern_->samples != samples) {
        // A new N: the pattern on the CPU, its samples on the device in
        // chunks whose records and samples fit the storage buffer range.
        patternSamples_.clear();
        pattern_.reset();
        auto pattern = std::make_shared<const osd::TessellationPattern>(osd::tessellationPattern(*table_, samples));
        chunkSamples_ = std::max<std::size_t>(1, std::min(context_->maxStorageBufferRange() / sizeof(PointRecord), kMaxChunk));
        const std::size_t total = pattern->vertices.size();
        for (std::size_t begin = 0; begin < total; begin += chunkSamples_) {
            const std::size_t count = std::min(chunkSamples_, total - begin);
            static_assert(sizeof(osd::TessellationSample) == 3 * sizeof(std::uint32_t), "(patch, s, t) triples");
            patternSamples_.push_back(std::make_unique<Buffer>(context_, count * sizeof(osd::TessellationSample)));
            patternSamples_.back()->upload(pattern->vertices.data() + begin, count * sizeof(osd::TessellationSample));
        }
        pattern_ = std::move(pattern);
    }
    const std::size_t total = pattern_->vertices.size();
    out.pattern = pattern_;
    out.vertices.resize(total);
    Buffer& vertexBuffer = scratch(vertices_, sizeof(PointRecord) * std::min(chunkSamples_, std::max<std::size_t>(total, 1)));
    double seconds = 0.0;
    for (std::size_t chunk = 0; chunk < patternSamples_.size(); ++chunk) {
        const std::size_t begin = chunk * chunkSamples_, count = std::min(chunkSamples_, total - begin);
        seconds += tessellatePipeline_->dispatch({patches_.get(), ranges_.get(), controlPointIndices_.get(),
                                                  controlPoints_.get(), patternSamples_[chunk].get(), &vertexBuffer},
                                                 static_cast<int>(count));
        vertexBuffer.download(out.vertices.data() + begin, count * sizeof(PointRecord));
    }
    return seconds;
}

}  // namespace osdg2::vk
