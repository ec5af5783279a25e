// The Vulkan evaluator: far::PatchTable's flat tables in texel and storage
// buffers, one compute pipeline per shader variant (shaders/*.comp, embedded
// as SPIR-V at build time, specialized at pipeline creation).
#include "osdg2/vk/evaluator.h"

#include "osdg2/far/export_table.h"

#include "eval_patches_f32.spv.h"
#include "eval_patches_f64.spv.h"
#include "stencils_f32.spv.h"
#include "stencils_f32d.spv.h"
#include "stencils_f64.spv.h"
#include "spectral_caps_f32.spv.h"
#include "spectral_caps_f32d.spv.h"
#include "spectral_caps_f64.spv.h"
#include "tessellate_f32.spv.h"
#include "tessellate_f64.spv.h"

#include <algorithm>
#include <cmath>
#include <complex>
#include <cstring>
#include <map>
#include <numeric>
#include <stdexcept>

namespace osdg2::vk {

namespace Far = OpenSubdiv::Far;
namespace Osd = OpenSubdiv::Osd;

namespace {

using Kind = Pipeline::Kind;

// Invocations per workgroup of the point kernels (eval_patches, the
// stencils, tessellate's points).
constexpr int kLocalSize = 64;

// Most points or samples per dispatch, also where the device's limits would
// allow more (GPUs: up to 4 GiB), to keep the host-visible scratch buffers
// at a few hundred MB.
constexpr std::size_t kMaxChunk = std::size_t{1} << 22;

// vk::Error when `bytes` exceed the device's storage buffer range.
void requireStorageRange(const Context& context, std::size_t bytes, const std::string& what) {
    if (bytes > context.maxStorageBufferRange())
        throw Error("vulkan: " + what + " need " + std::to_string(bytes) +
                    " bytes, over the device's storage buffer range of " +
                    std::to_string(context.maxStorageBufferRange()) + " bytes");
}

template <class T>
std::unique_ptr<Buffer> upload(const std::shared_ptr<Context>& context, const std::vector<T>& values) {
    auto buffer = std::make_unique<Buffer>(context, std::max<std::size_t>(values.size() * sizeof(T), 16));
    buffer->upload(values.data(), values.size() * sizeof(T));
    return buffer;
}

std::uint32_t floatBits(float value) {
    std::uint32_t bits;
    std::memcpy(&bits, &value, sizeof bits);
    return bits;
}

int kindCode(far::PatchKind kind) {
    switch (kind) {
        case far::PatchKind::Regular: return 0;
        case far::PatchKind::Biseptic: return 1;
        case far::PatchKind::Gregory: return 2;
        case far::PatchKind::BisepticModes: break;  // refused by the constructor
    }
    return 0;
}

std::int64_t groupsFor(std::size_t invocations, int localSize) {
    return static_cast<std::int64_t>((invocations + localSize - 1) / localSize);
}

// === Basis tables of tessellate.comp (its header: 22 entries of 4 values
// per grid parameter), in double; the shaders' bspline() and bernstein*()
// computed the same way.

constexpr int kBasisEntries = 22;

void bsplineBasis(double x, bool low, bool high, double value[4], double first[3], double second[2]) {
    const double x2 = x * x, x3 = x2 * x;
    value[0] = (1.0 - 3.0 * (x - x2) - x3) / 6.0;
    value[1] = (4.0 - 6.0 * x2 + 3.0 * x3) / 6.0;
    value[2] = (1.0 + 3.0 * (x + x2 - x3)) / 6.0;
    value[3] = x3 / 6.0;
    first[0] = 0.5 * (1.0 - x) * (1.0 - x);
    first[1] = 0.5 + x - x2;
    first[2] = 0.5 * x2;
    second[0] = 1.0 - x;
    second[1] = x;
    if (low) {
        value[2] -= value[0];
        value[1] += 2.0 * value[0];
        value[0] = 0.0;
        first[1] += first[0];
        first[0] = 0.0;
        second[0] = 0.0;
    }
    if (high) {
        value[1] -= value[3];
        value[2] += 2.0 * value[3];
        value[3] = 0.0;
        first[1] += first[2];
        first[2] = 0.0;
        second[1] = 0.0;
    }
}

// Bernstein polynomials of degree m at x, into out[0..m].
void bernstein(int m, double x, double* out) {
    double binomial = 1.0;
    for (int i = 0; i <= m; ++i) {
        out[i] = binomial * std::pow(x, i) * std::pow(1.0 - x, m - i);
        binomial = binomial * (m - i) / (i + 1);
    }
}

// The 22 entries (88 values) of grid parameter x.
void basisEntries(float parameter, double* out) {
    std::fill(out, out + 4 * kBasisEntries, 0.0);
    const double x = parameter;
    out[0] = x;
    for (int variant = 0; variant < 4; ++variant) {
        double* entry = out + 4 * (1 + 3 * variant);
        bsplineBasis(x, (variant & 1) != 0, (variant & 2) != 0, entry, entry + 4, entry + 8);
    }
    bernstein(3, x, out + 4 * 13);
    bernstein(2, x, out + 4 * 14);
    bernstein(1, x, out + 4 * 15);
    bernstein(7, x, out + 4 * 16);
    bernstein(6, x, out + 4 * 18);
    bernstein(5, x, out + 4 * 20);
}

float gridParameter(int i, int samples) { return static_cast<float>(static_cast<double>(i) / (samples - 1)); }

}  // namespace

const char* precisionName(Precision precision) {
    switch (precision) {
        case Precision::Automatic: return "automatic";
        case Precision::Float: return "float";
        case Precision::Double: return "double";
    }
    return "?";
}

// === Tables

// One stage of the stencil table on the device (stencils.comp's slices).
struct Evaluator::StencilStage {
    int rows = 0, slices = 0, outputBase = 0;
    std::unique_ptr<Buffer> sliceInfo, entries;
};

// The spectral caps on the device (spectral_caps.comp's tables): items
// [firstItem[p], + numItems[p]) of `items` are pass p's.
struct Evaluator::SpectralPass {
    int firstItem[3] = {0, 0, 0}, numItems[3] = {0, 0, 0};
    std::unique_ptr<Buffer> caps, ringPoints, modes, phases, items, modeData, modePatches;
};

// The device form of a pattern: grid entries (patch, first vertex, N,
// first basis entry), point entries (patch, s, t, vertex), the bases, and
// chunks of whole patches whose vertices fit one output buffer.
struct Evaluator::DevicePattern {
    std::size_t numVertices = 0;
    std::unique_ptr<Buffer> grids[3], points[3], basis;  // per patch kind
    struct Chunk {
        std::size_t firstVertex = 0, numVertices = 0;
        int firstGrid[3] = {0, 0, 0}, numGrids[3] = {0, 0, 0}, firstPoint[3] = {0, 0, 0}, numPoints[3] = {0, 0, 0};
    };
    std::vector<Chunk> chunks;
};

namespace {

// Rows [begin, end) of `stencils` in slices of `width` rows, entries
// interleaved (stencils.comp), every index checked against `indexLimit`.
template <class Stage>
void buildSlices(const far::StencilTable& stencils, int begin, int end, int indexLimit, int width, bool useDouble,
                 const std::shared_ptr<Context>& context, const char* what, Stage& stage) {
    stage.rows = end - begin;
    stage.slices = (stage.rows + width - 1) / width;
    std::vector<std::uint32_t> slices(4 * static_cast<std::size_t>(std::max(stage.slices, 1)), 0);
    // Per entry (index, weight as a float pair or a double, 0).
    std::vector<std::uint32_t> entries;
    for (int s = 0; s < stage.slices; ++s) {
        const int first = begin + s * width, rows = std::min(width, end - first);
        int sliceWidth = 1;
        for (int r = first; r < first + rows; ++r) {
            if (stencils.offsets[r] < 0 || stencils.sizes[r] < 0 ||
                static_cast<std::size_t>(stencils.offsets[r]) + stencils.sizes[r] > stencils.indices.size())
                throw std::invalid_argument("vk::Evaluator: " + std::string(what) + " " + std::to_string(r) +
                                            " out of its table");
            sliceWidth = std::max(sliceWidth, stencils.sizes[r]);
        }
        const std::size_t firstEntry = entries.size() / 4;
        slices[4 * s] = static_cast<std::uint32_t>(firstEntry);
        slices[4 * s + 1] = static_cast<std::uint32_t>(sliceWidth);
        slices[4 * s + 2] = static_cast<std::uint32_t>(first - begin);
        slices[4 * s + 3] = static_cast<std::uint32_t>(rows);
        entries.resize(4 * (firstEntry + static_cast<std::size_t>(sliceWidth) * width), 0);
        for (int l = 0; l < rows; ++l) {
            const int r = first + l, size = stencils.sizes[r], offset = stencils.offsets[r];
            for (int k = 0; k < sliceWidth; ++k) {
                std::uint32_t* entry = entries.data() + 4 * (firstEntry + static_cast<std::size_t>(k) * width + l);
                if (size == 0) {
                    entry[0] = static_cast<std::uint32_t>(-1);  // an empty row: written as 0
                    continue;
                }
                // Padding: weight 0 on the row's first point.
                const int index = stencils.indices[offset + (k < size ? k : 0)];
                const double weight = k < size ? stencils.weights[offset + k] : 0.0;
                if (index < 0 || index >= indexLimit)
                    throw std::invalid_argument("vk::Evaluator: " + std::string(what) + " entry on point " +
                                                std::to_string(index) + " out of range");
                entry[0] = static_cast<std::uint32_t>(index);
                if (useDouble) {
                    std::memcpy(entry + 1, &weight, sizeof weight);
                } else {
                    // Float-float weights: hi = float(w), lo = float(w - hi).
                    const float hi = static_cast<float>(weight);
                    entry[1] = floatBits(hi);
                    entry[2] = floatBits(static_cast<float>(weight - static_cast<double>(hi)));
                }
            }
        }
    }
    if (entries.empty()) entries.assign(4, static_cast<std::uint32_t>(-1));
    stage.sliceInfo = upload(context, slices);
    stage.entries = upload(context, entries);
    stage.sliceInfo->view(VK_FORMAT_R32G32B32A32_UINT);  // limits checked here, not at the first dispatch
    stage.entries->view(VK_FORMAT_R32G32B32A32_UINT);
}

// spectral_caps.comp's tables of `caps` (reals as double or float), every
// ring point checked to precede the caps' points and every cap point to
// lie in its cap's patches.
template <class Real, class Pass>
void buildSpectralPass(const far::SpectralCaps& caps, const std::shared_ptr<Context>& context, Pass& pass) {
    constexpr int kLabels = 6, kPoints = 64;
    std::vector<std::uint32_t> capWords, tableModes, tablePhases;
    std::vector<Real> modes, phases;
    // Per valence in use: its mode matrices and phase table, once.
    for (const auto& table : caps.tables) {
        const int n = table->valence();
        tableModes.push_back(static_cast<std::uint32_t>(modes.size() / 2));
        for (const std::complex<double>& value : table->modeMatrices()) {
            modes.push_back(static_cast<Real>(value.real()));
            modes.push_back(static_cast<Real>(value.imag()));
        }
        tablePhases.push_back(static_cast<std::uint32_t>(phases.size() / 2));
        const long double pi = std::acos(-1.0L);
        for (int j = 0; j < n; ++j) {
            phases.push_back(static_cast<Real>(std::cos(2.0L * pi * j / n)));
            phases.push_back(static_cast<Real>(std::sin(2.0L * pi * j / n)));
        }
    }
    std::vector<std::uint32_t> items[3];
    std::size_t modeData = 0, modePatches = 0;
    for (int cap = 0; cap < caps.GetNumCaps(); ++cap) {
        const int table = caps.tableOf[cap], n = caps.tables[table]->valence(), modeCount = n / 2 + 1;
        const int ring = caps.ringOffsets[cap];
        if (caps.ringOffsets[cap + 1] - ring != 6 * n + 1)
            throw std::invalid_argument("vk::Evaluator: cap " + std::to_string(cap) + " has a 2-ring of " +
                                        std::to_string(caps.ringOffsets[cap + 1] - ring) + " points");
        for (int c = ring; c < ring + 6 * n + 1; ++c)
            if (caps.ringPoints[c] < 0 || caps.ringPoints[c] >= caps.firstPoint)
                throw std::invalid_argument("vk::Evaluator: cap " + std::to_string(cap) + " 2-ring point " +
                                            std::to_string(caps.ringPoints[c]) + " out of range");
        capWords.insert(capWords.end(),
                        {static_cast<std::uint32_t>(n), tableModes[table], tablePhases[table],
                         static_cast<std::uint32_t>(ring), static_cast<std::uint32_t>(modeData),
                         static_cast<std::uint32_t>(modePatches), 0u, 0u});
        const std::uint32_t c = static_cast<std::uint32_t>(cap);
        for (int l = 0; l < modeCount; ++l) {
            for (int m = 0; m < kLabels; ++m)
                items[0].insert(items[0].end(), {c, static_cast<std::uint32_t>(l), static_cast<std::uint32_t>(m), 0u});
            for (int r = 0; r < kPoints; ++r)
                items[1].insert(items[1].end(), {c, static_cast<std::uint32_t>(l), static_cast<std::uint32_t>(r), 0u});
        }
        for (int i = caps.pointOffsets[cap]; i < caps.pointOffsets[cap + 1]; ++i) {
            const int source = caps.sources[i];
            if (source < 0 || source >= kPoints * n)
                throw std::invalid_argument("vk::Evaluator: cap point " + std::to_string(i) + " from patch point " +
                                            std::to_string(source) + " of a valence-" + std::to_string(n) + " cap");
            items[2].insert(items[2].end(), {c, static_cast<std::uint32_t>(source / kPoints),
                                             static_cast<std::uint32_t>(source % kPoints),
                                             static_cast<std::uint32_t>(caps.firstPoint + i)});
        }
        modeData += static_cast<std::size_t>(modeCount) * kLabels;
        modePatches += static_cast<std::size_t>(modeCount) * kPoints;
    }
    requireStorageRange(*context, 6 * sizeof(Real) * modePatches, "the caps' mode patches");
    requireStorageRange(*context, sizeof(Real) * modes.size(), "the caps' mode matrices");
    std::vector<std::uint32_t> allItems;
    for (int p = 0; p < 3; ++p) {
        pass.firstItem[p] = static_cast<int>(allItems.size() / 4);
        pass.numItems[p] = static_cast<int>(items[p].size() / 4);
        allItems.insert(allItems.end(), items[p].begin(), items[p].end());
    }
    pass.caps = upload(context, capWords);
    pass.ringPoints = upload(context, caps.ringPoints);
    pass.modes = upload(context, modes);
    pass.phases = upload(context, phases);
    pass.items = upload(context, allItems);
    pass.modeData = std::make_unique<Buffer>(context, std::max<std::size_t>(6 * sizeof(Real) * modeData, 16));
    pass.modePatches = std::make_unique<Buffer>(context, std::max<std::size_t>(6 * sizeof(Real) * modePatches, 16));
}

}  // namespace

Evaluator::Evaluator(std::shared_ptr<Context> context, const far::PatchTable& table, Precision precision)
    : context_(std::move(context)), table_(&table) {
    if (precision == Precision::Double && !context_->supportsFloat64())
        throw Error("vulkan: " + context_->deviceName() + " has no shaderFloat64 (use float precision)");
    // Mode patches (Section 11) are instantiated on the CPU only.
    if (table.GetLowPassModes() >= 0)
        throw std::invalid_argument("vk::Evaluator: a low-pass table (lowPassModes " +
                                    std::to_string(table.GetLowPassModes()) +
                                    ") has mode patches, which the shaders do not evaluate; use the CPU evaluators");
    precision_ = precision == Precision::Double ? Precision::Double : Precision::Float;
    const bool useDouble = precision_ == Precision::Double;
    accumulateDouble_ = !useDouble && context_->supportsFloat64();
    // Stage 1's and stage 2's rows in slices (stencils.comp), then the
    // interior caps in the frequency domain (spectral_caps.comp).
    const far::StencilTable& stencils = table.GetControlPointStencilTable();
    numPatches_ = table.GetNumPatchesTotal();
    numControlPoints_ = stencils.GetNumControlPoints();
    numBaseVertices_ = stencils.numBaseVertices;
    firstLocalPoint_ = stencils.FirstLocalPoint();
    if (stencils.numCopies != numBaseVertices_ || firstLocalPoint_ < numBaseVertices_)
        throw std::invalid_argument("vk::Evaluator: the stencil table's identity rows are not its base vertices");
    // Slices as wide as the device's subgroup (llvmpipe 8, GPUs 32 or 64).
    sliceWidth_ = std::clamp(context_->subgroupSize(), 1, kLocalSize);
    for (auto& stage : stages_) stage = std::make_unique<StencilStage>();
    buildSlices(stencils, numBaseVertices_, firstLocalPoint_, numBaseVertices_, sliceWidth_, useDouble, context_,
                "stencil", *stages_[0]);
    stages_[0]->outputBase = numBaseVertices_;
    buildSlices(stencils, firstLocalPoint_, stencils.GetNumStencils(), firstLocalPoint_, sliceWidth_, useDouble,
                context_, "local point", *stages_[1]);
    stages_[1]->outputBase = firstLocalPoint_;
    if (stencils.caps.GetNumPoints() > 0 && stencils.caps.firstPoint != stencils.GetNumStencils())
        throw std::invalid_argument("vk::Evaluator: the caps' points do not follow the stencil rows");
    const bool spectralDouble = useDouble || accumulateDouble_;
    spectral_ = std::make_unique<SpectralPass>();
    if (spectralDouble)
        buildSpectralPass<double>(stencils.caps, context_, *spectral_);
    else
        buildSpectralPass<float>(stencils.caps, context_, *spectral_);

    // Per patch: kind, first index texel, boundary mask, transition mask;
    // ptex range and the derivative scale of far::PatchTable::EvaluateBasis
    // (2^depth for every kind; exact in float). Each patch's control point
    // indices from a texel of their own (4 per texel).
    std::vector<std::uint32_t> info(8 * static_cast<std::size_t>(numPatches_), 0);
    std::vector<int> indices;
    patchKinds_.assign(numPatches_, 0);
    for (int p = 0; p < numPatches_; ++p) {
        const far::PatchTable::Patch& patch = table.GetPatch(p);
        const far::PtexRange range = far::ptexRange(patch.param);
        info[8 * p] = static_cast<std::uint32_t>(kindCode(patch.kind));
        patchKinds_[p] = static_cast<std::uint8_t>(kindCode(patch.kind));
        info[8 * p + 1] = static_cast<std::uint32_t>(indices.size() / 4);
        info[8 * p + 2] = patch.kind == far::PatchKind::Regular ? patch.param.GetBoundary() : 0;
        info[8 * p + 3] = patch.param.GetTransition();
        info[8 * p + 4] = floatBits(static_cast<float>(range.u0));
        info[8 * p + 5] = floatBits(static_cast<float>(range.v0));
        info[8 * p + 6] = floatBits(static_cast<float>(range.size));
        info[8 * p + 7] = floatBits(static_cast<float>(1 << patch.param.GetDepth()));
        const int expected = patch.kind == far::PatchKind::Regular ? 16 : patch.kind == far::PatchKind::Biseptic ? 64 : 20;
        if (patch.numControlPoints != expected)
            throw std::invalid_argument("vk::Evaluator: patch " + std::to_string(p) + " has " +
                                        std::to_string(patch.numControlPoints) + " control points");
        for (int k = 0; k < patch.numControlPoints; ++k) {
            const int c = table.GetPatchControlPoints()[patch.firstControlPoint + k];
            if (c < 0 || c >= numControlPoints_)
                throw std::invalid_argument("vk::Evaluator: control point index " + std::to_string(c) + " out of range");
            indices.push_back(c);
        }
    }
    patchInfo_ = upload(context_, info);
    controlPointIndices_ = upload(context_, indices);
    patchInfo_->view(VK_FORMAT_R32G32B32A32_UINT);
    controlPointIndices_->view(VK_FORMAT_R32G32B32A32_SINT);
    const std::size_t pointBytes = useDouble ? 48 : 32;
    const std::size_t controlPointBytes = pointBytes * static_cast<std::size_t>(numControlPoints_);
    if (controlPointBytes > context_->maxStorageBufferRange())
        throw Error("vulkan: the control point buffer needs " + std::to_string(controlPointBytes) +
                    " bytes, over the device's storage buffer range of " +
                    std::to_string(context_->maxStorageBufferRange()) + " bytes");
    controlPoints_ = std::make_unique<Buffer>(context_, controlPointBytes);
    controlPoints_->view(useDouble ? VK_FORMAT_R32G32B32A32_UINT : VK_FORMAT_R32G32B32A32_SFLOAT);

    const std::uint32_t* spirv = useDouble ? osdg2_spv_stencils_f64
                                 : accumulateDouble_ ? osdg2_spv_stencils_f32d
                                                     : osdg2_spv_stencils_f32;
    const std::size_t bytes = useDouble ? sizeof osdg2_spv_stencils_f64
                              : accumulateDouble_ ? sizeof osdg2_spv_stencils_f32d
                                                  : sizeof osdg2_spv_stencils_f32;
    stencilPipeline_ = std::make_unique<Pipeline>(
        context_, spirv, bytes, std::vector<Kind>{Kind::Texel, Kind::Texel, Kind::Texel, Kind::Storage},
        std::vector<std::int32_t>{kLocalSize});
    const std::uint32_t* spectralSpirv = useDouble ? osdg2_spv_spectral_caps_f64
                                         : accumulateDouble_ ? osdg2_spv_spectral_caps_f32d
                                                             : osdg2_spv_spectral_caps_f32;
    const std::size_t spectralBytes = useDouble ? sizeof osdg2_spv_spectral_caps_f64
                                      : accumulateDouble_ ? sizeof osdg2_spv_spectral_caps_f32d
                                                          : sizeof osdg2_spv_spectral_caps_f32;
    for (int pass = 0; pass < 3; ++pass)
        spectralPipelines_[pass] = std::make_unique<Pipeline>(context_, spectralSpirv, spectralBytes,
                                                              std::vector<Kind>(8, Kind::Storage),
                                                              std::vector<std::int32_t>{kLocalSize, pass});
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

const Pipeline& Evaluator::evalPipeline(int order, bool record, int kind) {
    std::unique_ptr<Pipeline>& pipeline = evalPipelines_[order][record ? 1 : 0][kind];
    if (!pipeline) {
        const bool useDouble = precision_ == Precision::Double;
        pipeline = std::make_unique<Pipeline>(
            context_, useDouble ? osdg2_spv_eval_patches_f64 : osdg2_spv_eval_patches_f32,
            useDouble ? sizeof osdg2_spv_eval_patches_f64 : sizeof osdg2_spv_eval_patches_f32,
            std::vector<Kind>{Kind::Texel, Kind::Texel, Kind::Texel, Kind::Texel, Kind::Storage},
            std::vector<std::int32_t>{kLocalSize, order, record ? 1 : 0, 0, kind});
    }
    return *pipeline;
}

const Pipeline& Evaluator::tessellatePipeline(bool points, bool draw, int kind) {
    std::unique_ptr<Pipeline>& pipeline = tessellatePipelines_[points ? 1 : 0][draw ? 1 : 0][kind];
    if (!pipeline) {
        const bool useDouble = precision_ == Precision::Double;
        // Grids: one subgroup per patch (llvmpipe's 8 lanes compute each
        // column once; see tessellate.comp).
        const int lanes = points ? kLocalSize : std::clamp(context_->subgroupSize(), 8, 64);
        pipeline = std::make_unique<Pipeline>(
            context_, useDouble ? osdg2_spv_tessellate_f64 : osdg2_spv_tessellate_f32,
            useDouble ? sizeof osdg2_spv_tessellate_f64 : sizeof osdg2_spv_tessellate_f32,
            std::vector<Kind>{Kind::Texel, Kind::Texel, Kind::Texel, Kind::Texel, Kind::Texel, Kind::Storage},
            std::vector<std::int32_t>{lanes, 2, draw ? 1 : 0, points ? 1 : 0, kind});
    }
    return *pipeline;
}

// === Stencils

double Evaluator::EvalStencils(const std::vector<Eigen::Vector3d>& basePositions) {
    if (static_cast<int>(basePositions.size()) != numBaseVertices_)
        throw std::invalid_argument("vk::Evaluator::EvalStencils: " + std::to_string(basePositions.size()) +
                                    " base positions, the table has " + std::to_string(numBaseVertices_));
    // The identity rows: the base vertices written in place, as pairs.
    if (precision_ == Precision::Double) {
        double* points = static_cast<double*>(controlPoints_->data());
        for (std::size_t b = 0; b < basePositions.size(); ++b)
            for (int c = 0; c < 3; ++c) {
                points[6 * b + c] = basePositions[b][c];
                points[6 * b + 3 + c] = 0.0;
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
        // Rounding to the grid as (x + C) - C with C = 1.5 * 2^(e + 30): x + C
        // lies in C's binade, whose spacing is the grid 2^(e - 22), so the sum
        // rounds x to the nearest grid point (ties to even, as nearbyint), in
        // two additions instead of a division and a call.
        const double round = 1.5 * std::ldexp(1.0, exponent + 30);
        float* pairs = static_cast<float*>(controlPoints_->data());
        for (std::size_t b = 0; b < basePositions.size(); ++b) {
            const Eigen::Vector3d& x = basePositions[b];
            float* pair = pairs + 8 * b;
            for (int c = 0; c < 3; ++c) {
                const double hi = largest > 0.0 ? (x[c] + round) - round : 0.0;
                pair[c] = static_cast<float>(hi);
                pair[4 + c] = static_cast<float>(x[c] - hi);
            }
            pair[3] = pair[7] = 0.0f;
        }
    }
    const bool useDouble = precision_ == Precision::Double;
    const VkFormat pointFormat = useDouble ? VK_FORMAT_R32G32B32A32_UINT : VK_FORMAT_R32G32B32A32_SFLOAT;
    Batch batch(*context_);
    for (const auto& stage : stages_) {
        if (stage->rows == 0) continue;
        batch.dispatch(*stencilPipeline_,
                       {Binding::texels(*stage->sliceInfo, VK_FORMAT_R32G32B32A32_UINT),
                        Binding::texels(*stage->entries, VK_FORMAT_R32G32B32A32_UINT),
                        Binding::texels(*controlPoints_, pointFormat), Binding::storage(*controlPoints_)},
                       groupsFor(static_cast<std::size_t>(stage->slices) * sliceWidth_, kLocalSize),
                       {stage->slices, stage->outputBase, sliceWidth_});
    }
    const SpectralPass& spectral = *spectral_;
    for (int pass = 0; pass < 3; ++pass) {
        if (spectral.numItems[pass] == 0) continue;
        batch.dispatch(*spectralPipelines_[pass],
                       {Binding::storage(*spectral.caps), Binding::storage(*spectral.ringPoints),
                        Binding::storage(*spectral.modes), Binding::storage(*spectral.phases),
                        Binding::storage(*spectral.items), Binding::storage(*spectral.modeData),
                        Binding::storage(*spectral.modePatches), Binding::storage(*controlPoints_)},
                       groupsFor(static_cast<std::size_t>(spectral.numItems[pass]), kLocalSize),
                       {spectral.firstItem[pass], spectral.numItems[pass]});
    }
    const double seconds = batch.submit();
    haveControlPoints_ = true;
    return seconds;
}

std::vector<Eigen::Vector3d> Evaluator::GetControlPoints() const {
    requireControlPoints();
    std::vector<Eigen::Vector3d> points(static_cast<std::size_t>(numControlPoints_));
    if (precision_ == Precision::Double) {
        std::vector<double> pairs(6 * points.size());
        controlPoints_->download(pairs.data(), pairs.size() * sizeof(double));
        for (std::size_t c = 0; c < points.size(); ++c)
            for (int k = 0; k < 3; ++k) points[c][k] = pairs[6 * c + k] + pairs[6 * c + 3 + k];
    } else {
        std::vector<float> pairs(8 * points.size());
        controlPoints_->download(pairs.data(), pairs.size() * sizeof(float));
        for (std::size_t c = 0; c < points.size(); ++c)
            for (int k = 0; k < 3; ++k)
                points[c][k] = static_cast<double>(pairs[8 * c + k]) + static_cast<double>(pairs[8 * c + 4 + k]);
    }
    return points;
}

// === EvalPatches

double Evaluator::evalPatches(const Osd::PatchCoord* coords, int numCoords, int order, bool record,
                                const std::function<void(int begin, int count, const float* vectors)>& consume) {
    requireControlPoints();
    for (int i = 0; i < numCoords; ++i)
        if (coords[i].handle.patchIndex < 0 || coords[i].handle.patchIndex >= numPatches_)
            throw std::invalid_argument("vk::Evaluator::EvalPatches: patch index " +
                                        std::to_string(coords[i].handle.patchIndex) + " out of range");
    if (numCoords <= 0) return 0.0;
    const std::size_t vectorsPerPoint = record ? 7 : order == 0 ? 1 : order == 1 ? 3 : 6;
    const std::size_t outBytes = 16 * vectorsPerPoint;
    const int chunk = static_cast<int>(std::min<std::size_t>({static_cast<std::size_t>(numCoords),
                                                              context_->maxStorageBufferRange() / outBytes,
                                                              context_->maxTexelBufferElements(), kMaxChunk}));
    Buffer& coordBuffer = scratch(coords_, 16 * static_cast<std::size_t>(chunk));
    Buffer& resultBuffer = scratch(results_, outBytes * chunk);
    const VkFormat pointFormat = precision_ == Precision::Double ? VK_FORMAT_R32G32B32A32_UINT : VK_FORMAT_R32G32B32A32_SFLOAT;
    double seconds = 0.0;
    for (int begin = 0; begin < numCoords; begin += chunk) {
        const int count = std::min(chunk, numCoords - begin);
        // The chunk's points grouped by patch kind (a counting sort), each
        // with its output index: one pipeline per kind.
        int counts[3] = {0, 0, 0};
        for (int i = 0; i < count; ++i) ++counts[patchKinds_[coords[begin + i].handle.patchIndex]];
        int next[3] = {0, counts[0], counts[0] + counts[1]};
        const int firsts[3] = {next[0], next[1], next[2]};
        std::uint32_t* words = static_cast<std::uint32_t*>(coordBuffer.data());
        for (int i = 0; i < count; ++i) {
            const Osd::PatchCoord& coord = coords[begin + i];
            std::uint32_t* word = words + 4 * next[patchKinds_[coord.handle.patchIndex]]++;
            word[0] = static_cast<std::uint32_t>(coord.handle.patchIndex);
            word[1] = floatBits(coord.s);
            word[2] = floatBits(coord.t);
            word[3] = static_cast<std::uint32_t>(i);
        }
        Batch batch(*context_);
        for (int kind = 0; kind < 3; ++kind)
            if (counts[kind] > 0)
                batch.dispatch(evalPipeline(order, record, kind),
                               {Binding::texels(*patchInfo_, VK_FORMAT_R32G32B32A32_UINT),
                                Binding::texels(*controlPointIndices_, VK_FORMAT_R32G32B32A32_SINT),
                                Binding::texels(*controlPoints_, pointFormat),
                                Binding::texels(coordBuffer, VK_FORMAT_R32G32B32A32_UINT), Binding::storage(resultBuffer)},
                               groupsFor(static_cast<std::size_t>(counts[kind]), kLocalSize), {firsts[kind], counts[kind]});
        seconds += batch.submit();
        consume(begin, count, static_cast<const float*>(resultBuffer.data()));
    }
    return seconds;
}

double Evaluator::EvalPatches(const Osd::PatchCoord* coords, int numCoords, PointRecord* results) {
    return evalPatches(coords, numCoords, 2, true, [&](int begin, int count, const float* vectors) {
        std::memcpy(results + begin, vectors, sizeof(PointRecord) * static_cast<std::size_t>(count));
    });
}

double Evaluator::EvalPatches(const Osd::PatchCoord* coords, int numCoords, float* position, float* du, float* dv,
                                float* duu, float* duv, float* dvv) {
    if (!position) throw std::invalid_argument("Evaluator::EvalPatches: no position output");
    const int order = (duu || duv || dvv) ? 2 : (du || dv) ? 1 : 0;
    const int vectors = order == 0 ? 1 : order == 1 ? 3 : 6;
    float* outputs[6] = {position, du, dv, duu, duv, dvv};
    return evalPatches(coords, numCoords, order, false, [&](int begin, int count, const float* data) {
        for (int a = 0; a < vectors; ++a) {
            float* out = outputs[a];
            if (!out) continue;
            out += 3 * static_cast<std::size_t>(begin);
            for (int i = 0; i < count; ++i) std::memcpy(out + 3 * i, data + 4 * (static_cast<std::size_t>(vectors) * i + a), 12);
        }
    });
}

// === Tessellation

std::unique_ptr<Evaluator::DevicePattern> Evaluator::devicePattern(
    const std::vector<osd::TessellationSample>& vertices, const std::vector<std::uint32_t>& patchVertices,
    const std::function<int(int patch)>& gridSamples, std::size_t chunkVertices) {
    if (patchVertices.size() != static_cast<std::size_t>(numPatches_) + 1 || patchVertices.back() > vertices.size())
        throw std::invalid_argument("vk::Evaluator: the pattern is not the table's");
    auto out = std::make_unique<DevicePattern>();
    out->numVertices = vertices.size();
    std::vector<std::uint32_t> grids[3], points[3];  // per kind, 4 words per entry
    std::map<int, std::uint32_t> basisOf;             // N -> first basis entry
    std::vector<double> basis;
    DevicePattern::Chunk chunk;
    const auto closeChunk = [&](std::size_t endVertex) {
        chunk.numVertices = endVertex - chunk.firstVertex;
        for (int kind = 0; kind < 3; ++kind) {
            chunk.numGrids[kind] = static_cast<int>(grids[kind].size() / 4) - chunk.firstGrid[kind];
            chunk.numPoints[kind] = static_cast<int>(points[kind].size() / 4) - chunk.firstPoint[kind];
        }
        if (chunk.numVertices > 0) out->chunks.push_back(chunk);
        chunk = DevicePattern::Chunk{};
        chunk.firstVertex = endVertex;
        for (int kind = 0; kind < 3; ++kind) {
            chunk.firstGrid[kind] = static_cast<int>(grids[kind].size() / 4);
            chunk.firstPoint[kind] = static_cast<int>(points[kind].size() / 4);
        }
    };
    const auto addPoint = [&](std::size_t k) {
        const osd::TessellationSample& sample = vertices[k];
        if (sample.patch < 0 || sample.patch >= numPatches_)
            throw std::invalid_argument("vk::Evaluator: a pattern sample on patch " + std::to_string(sample.patch));
        points[patchKinds_[sample.patch]].insert(points[patchKinds_[sample.patch]].end(),
                                                  {static_cast<std::uint32_t>(sample.patch), floatBits(sample.s),
                                                   floatBits(sample.t), static_cast<std::uint32_t>(k)});
    };
    for (int p = 0; p < numPatches_; ++p) {
        const std::size_t begin = patchVertices[p], end = patchVertices[p + 1];
        if (end < begin) throw std::invalid_argument("vk::Evaluator: the pattern's vertex offsets decrease");
        if (end - begin > chunkVertices)
            throw Error("vulkan: one patch's " + std::to_string(end - begin) + " samples exceed an output buffer");
        if (end - chunk.firstVertex > chunkVertices) closeChunk(begin);
        const int n = gridSamples(p);
        std::size_t k = begin;
        if (n >= 2) {
            if (static_cast<std::size_t>(n) * n > end - begin)
                throw std::invalid_argument("vk::Evaluator: patch " + std::to_string(p) + " has fewer samples than its grid");
            auto found = basisOf.find(n);
            if (found == basisOf.end()) {
                found = basisOf.emplace(n, static_cast<std::uint32_t>(basis.size() / 4)).first;
                basis.resize(basis.size() + 4 * kBasisEntries * static_cast<std::size_t>(n));
                for (int g = 0; g < n; ++g)
                    basisEntries(gridParameter(g, n), basis.data() + basis.size() - 4 * kBasisEntries * (n - g));
            }
            grids[patchKinds_[p]].insert(grids[patchKinds_[p]].end(),
                                         {static_cast<std::uint32_t>(p), static_cast<std::uint32_t>(begin),
                                          static_cast<std::uint32_t>(n), found->second});
            k += static_cast<std::size_t>(n) * n;
        }
        for (; k < end; ++k) addPoint(k);
    }
    // Vertices after the patches' (none in the patterns of osd).
    for (std::size_t k = patchVertices.back(); k < vertices.size(); ++k) {
        if (k + 1 - chunk.firstVertex > chunkVertices) closeChunk(k);
        addPoint(k);
    }
    closeChunk(vertices.size());

    for (int kind = 0; kind < 3; ++kind) {
        if (grids[kind].empty()) grids[kind].assign(4, 0);
        if (points[kind].empty()) points[kind].assign(4, 0);
        out->grids[kind] = upload(context_, grids[kind]);
        out->points[kind] = upload(context_, points[kind]);
        out->grids[kind]->view(VK_FORMAT_R32G32B32A32_UINT);
        out->points[kind]->view(VK_FORMAT_R32G32B32A32_UINT);
    }
    if (basis.empty()) basis.assign(4, 0.0);
    if (precision_ == Precision::Double) {
        out->basis = upload(context_, basis);
    } else {
        std::vector<float> values(basis.begin(), basis.end());
        out->basis = upload(context_, values);
    }
    out->basis->view(VK_FORMAT_R32G32B32A32_UINT);
    return out;
}

std::size_t Evaluator::bindingStep(std::size_t vertexBytes) const {
    const std::size_t align = std::max<std::size_t>(context_->minStorageBufferOffsetAlignment(), 1);
    return std::lcm(vertexBytes, align) / vertexBytes;
}

void Evaluator::dispatchPattern(const DevicePattern& pattern, bool draw, Buffer& out, std::size_t bufferFirstVertex,
                                  std::size_t chunk, Batch& batch) {
    const DevicePattern::Chunk& c = pattern.chunks[chunk];
    const VkFormat pointFormat = precision_ == Precision::Double ? VK_FORMAT_R32G32B32A32_UINT : VK_FORMAT_R32G32B32A32_SFLOAT;
    // The output is bound from an aligned vertex at or before the chunk's
    // first; the shader counts vertex indices from there.
    const std::size_t vertexBytes = draw ? sizeof(DrawVertex) : sizeof(PointRecord), step = bindingStep(vertexBytes);
    const std::size_t base = bufferFirstVertex + (c.firstVertex - bufferFirstVertex) / step * step;
    const Binding output = Binding::storage(out, (base - bufferFirstVertex) * vertexBytes,
                                            (c.firstVertex + c.numVertices - base) * vertexBytes);
    const auto bindings = [&](const Buffer& items) {
        return std::vector<Binding>{Binding::texels(*patchInfo_, VK_FORMAT_R32G32B32A32_UINT),
                                    Binding::texels(*controlPointIndices_, VK_FORMAT_R32G32B32A32_SINT),
                                    Binding::texels(*controlPoints_, pointFormat),
                                    Binding::texels(items, VK_FORMAT_R32G32B32A32_UINT),
                                    Binding::texels(*pattern.basis, VK_FORMAT_R32G32B32A32_UINT), output};
    };
    const int outputBase = static_cast<int>(base);
    for (int kind = 0; kind < 3; ++kind) {
        if (c.numGrids[kind] > 0)
            batch.dispatch(tessellatePipeline(false, draw, kind), bindings(*pattern.grids[kind]), c.numGrids[kind],
                           {c.firstGrid[kind], outputBase, 0});
        if (c.numPoints[kind] > 0)
            batch.dispatch(tessellatePipeline(true, draw, kind), bindings(*pattern.points[kind]),
                           groupsFor(static_cast<std::size_t>(c.numPoints[kind]), kLocalSize),
                           {c.firstPoint[kind], outputBase, c.numPoints[kind]});
    }
}

double Evaluator::Tessellate(int samples, Tessellation& out) {
    requireControlPoints();
    if (samples < 2 || samples > 1024) throw std::invalid_argument("Evaluator::Tessellate: samples must lie in 2..1024");
    const std::size_t chunkVertices =
        std::max<std::size_t>(1, std::min(context_->maxStorageBufferRange() / sizeof(PointRecord), kMaxChunk));
    if (!pattern_ || pattern_->samples != samples) {
        devicePattern_.reset();
        pattern_.reset();
        auto pattern = std::make_shared<const osd::TessellationPattern>(osd::tessellationPattern(*table_, samples));
        devicePattern_ = devicePattern(pattern->vertices, pattern->patchVertices, [samples](int) { return samples; },
                                       chunkVertices);
        pattern_ = std::move(pattern);
    }
    out.pattern = pattern_;
    out.vertices.resize(devicePattern_->numVertices);
    Buffer& vertexBuffer =
        scratch(vertices_, sizeof(PointRecord) * std::min(chunkVertices, std::max<std::size_t>(out.vertices.size(), 1)));
    double seconds = 0.0;
    for (std::size_t c = 0; c < devicePattern_->chunks.size(); ++c) {
        Batch batch(*context_);
        dispatchPattern(*devicePattern_, false, vertexBuffer, devicePattern_->chunks[c].firstVertex, c, batch);
        seconds += batch.submit();
        const DevicePattern::Chunk& chunk = devicePattern_->chunks[c];
        vertexBuffer.download(out.vertices.data() + chunk.firstVertex, chunk.numVertices * sizeof(PointRecord));
    }
    return seconds;
}

double Evaluator::TessellateVertices(std::shared_ptr<const osd::AdaptiveTessellationPattern> pattern, Buffer& vertices) {
    requireControlPoints();
    if (!pattern) throw std::invalid_argument("Evaluator::TessellateVertices: no pattern");
    const std::size_t bytes = pattern->pattern.vertices.size() * sizeof(DrawVertex);
    if (vertices.size() < bytes)
        throw std::invalid_argument("Evaluator::TessellateVertices: the vertex buffer holds " +
                                    std::to_string(vertices.size()) + " bytes, the pattern needs " + std::to_string(bytes));
    // Chunks of whole patches, each bound as one storage range (from an
    // aligned vertex up to bindingStep before its first).
    const std::size_t step = bindingStep(sizeof(DrawVertex));
    const std::size_t chunkVertices = context_->maxStorageBufferRange() / sizeof(DrawVertex) > step
                                          ? context_->maxStorageBufferRange() / sizeof(DrawVertex) - step
                                          : 1;
    if (drawPattern_ != pattern) {
        drawDevicePattern_.reset();
        drawPattern_.reset();
        if (pattern->patchSamples.size() != static_cast<std::size_t>(numPatches_))
            throw std::invalid_argument("Evaluator::TessellateVertices: the pattern is not the table's");
        drawDevicePattern_ = devicePattern(pattern->pattern.vertices, pattern->pattern.patchVertices,
                                           [&](int p) { return static_cast<int>(pattern->patchSamples[p]); },
                                           chunkVertices);
        drawPattern_ = std::move(pattern);
    }
    Batch batch(*context_);
    for (std::size_t c = 0; c < drawDevicePattern_->chunks.size(); ++c)
        dispatchPattern(*drawDevicePattern_, true, vertices, 0, c, batch);
    return batch.submit();
}

}  // namespace osdg2::vk
