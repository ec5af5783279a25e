#include "scene.h"

#include "osdg2/osd/adaptive_tessellation.h"
#include "osdg2/osd/tessellation.h"
#include "osdg2/vk/context.h"
#include "osdg2/vk/evaluator.h"

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstdio>
#include <cstring>
#include <future>
#include <limits>
#include <set>
#include <stdexcept>
#include <utility>

namespace osdg2::viewer {

namespace {

// === Tessellation into the vertex layout

// The vertices of a CPU tessellation (the pattern's triangles stay in the pattern).
std::vector<Vertex> toVertices(const far::PatchTable& table, const osd::CpuTessellation& tessellation) {
    const osd::TessellationPattern& pattern = *tessellation.pattern;
    std::vector<Vertex> out(tessellation.vertices.size());
    for (std::size_t k = 0; k < out.size(); ++k) {
        const osd::TessellationSample& where = pattern.vertices[k];
        const osd::LimitSample& sample = tessellation.vertices[k];
        const osd::Curvature& curvature = tessellation.curvature[k];
        Vertex& vertex = out[k];
        for (int c = 0; c < 3; ++c) {
            vertex.position[c] = static_cast<float>(sample.position[c]);
            vertex.normal[c] = static_cast<float>(curvature.normal[c]);
        }
        // Non-finite curvature (degenerate normals) would poison the
        // interpolation; draw it as zero (as the compute shaders do).
        const double values[3] = {curvature.mean, curvature.gaussian, curvature.kMax};
        for (int c = 0; c < 3; ++c) vertex.curvature[c] = std::isfinite(values[c]) ? static_cast<float>(values[c]) : 0.0f;
        vertex.curvature[3] = static_cast<float>(static_cast<int>(table.GetPatch(where.patch).kind));
        vertex.patchCoord[0] = where.s;
        vertex.patchCoord[1] = where.t;
    }
    return out;
}

// The compute shaders write vk::DrawVertex; the renderer reads Vertex.
static_assert(sizeof(vk::DrawVertex) == sizeof(Vertex) && offsetof(vk::DrawVertex, normal) == offsetof(Vertex, normal) &&
                  offsetof(vk::DrawVertex, mean) == offsetof(Vertex, curvature) &&
                  offsetof(vk::DrawVertex, s) == offsetof(Vertex, patchCoord),
              "vk::DrawVertex must match Vertex");

std::uint64_t nextPatternId() {
    static std::uint64_t last = 0;
    return ++last;
}

void checkLevel(int samples, int faceSegments) {
    if (samples != 0 && (samples < 2 || samples > 64)) throw std::invalid_argument("tessellation samples must lie in 2..64");
    if (samples == 0 && (faceSegments < 2 || faceSegments > 512 || (faceSegments & (faceSegments - 1)) != 0))
        throw std::invalid_argument("adaptive tessellation: face segments must be a power of two in 2..512");
}

// One compute context for every scene alive at a time (the window's reload
// builds the new scene before dropping the old one).
std::shared_ptr<vk::Context> sharedComputeContext() {
    static std::weak_ptr<vk::Context> cache;
    std::shared_ptr<vk::Context> context = cache.lock();
    if (!context) {
        context = vk::Context::create();
        cache = context;
    }
    return context;
}

Vertex flatVertex(const Eigen::Vector3d& position) {
    Vertex vertex{};
    for (int c = 0; c < 3; ++c) vertex.position[c] = static_cast<float>(position[c]);
    vertex.normal[2] = 1;
    return vertex;
}

}  // namespace

// === Construction

const char* tessellatorName(Tessellator tessellator) { return tessellator == Tessellator::Cpu ? "cpu" : "vulkan"; }

Scene::~Scene() = default;

std::string Scene::tessellatorDevice() const { return compute_ ? compute_->deviceName() : std::string(); }

void Scene::initVulkan(std::shared_ptr<vk::Context> compute) {
    drawFromDevice_ = compute != nullptr;
    try {
        compute_ = compute ? std::move(compute) : sharedComputeContext();
    } catch (const vk::Unavailable& error) {
        static bool noted = false;
        if (!noted) std::fprintf(stderr, "osdg2-viewer: no Vulkan compute (%s); tessellating on the CPU\n", error.what());
        noted = true;
        options_.tessellator = Tessellator::Cpu;
        drawFromDevice_ = false;
        return;
    }
    evaluators_[0] = std::make_unique<vk::Evaluator>(compute_, *g2_, vk::Precision::Float);
    if (gregory_) evaluators_[1] = std::make_unique<vk::Evaluator>(compute_, *gregory_, vk::Precision::Float);
}

Scene::Scene(far::Mesh mesh, const SceneOptions& options, std::shared_ptr<vk::Context> compute)
    : mesh_(std::move(mesh)), options_(options) {
    checkLevel(options_.samples, options_.faceSegments);
    positions_ = mesh_.positions;
    std::unique_ptr<OpenSubdiv::Far::TopologyRefiner> refiner = far::createTopologyRefiner(mesh_);

    far::PatchTableOptions tableOptions;
    tableOptions.isolationLevel = options_.isolationLevel;
    tableOptions.variant = options_.variant;
    g2_.reset(far::PatchTableFactory::Create(*refiner, tableOptions));
    if (options_.needGregory) {
        // The same isolation level, so that the two differ only in the caps.
        tableOptions.isolationLevel = g2_->GetIsolationLevel();
        tableOptions.secondaryLevel = g2_->GetSecondaryLevel();
        tableOptions.g2EndCaps = false;
        gregory_.reset(far::PatchTableFactory::Create(*refiner, tableOptions));
    }

    const OpenSubdiv::Far::TopologyLevel& base = refiner->GetLevel(0);
    for (int v = 0; v < base.GetNumVertices(); ++v) {
        const int valence = base.GetVertexEdges(v).size();
        if (base.IsVertexBoundary(v) || valence == 4 || base.GetVertexFaces(v).size() == 0) continue;
        bool onCrease = base.GetVertexSharpness(v) > 0;
        for (OpenSubdiv::Far::Index e : base.GetVertexEdges(v)) onCrease = onCrease || base.GetEdgeSharpness(e) > 0;
        extraordinary_.push_back({v, valence, onCrease});
    }
    if (options_.tessellator == Tessellator::Vulkan) initVulkan(std::move(compute));
    buildPatterns();
    tessellateAll();
    if (drawFromDevice_) readBackVertices();

    // Bounding sphere of the limit surface (the cage is larger): what the
    // camera frames.
    Eigen::Vector3d lo = Eigen::Vector3d::Constant(std::numeric_limits<double>::max()), hi = -lo;
    for (const Vertex& v : surfaces_[0].vertices) {
        const Eigen::Vector3d p(v.position[0], v.position[1], v.position[2]);
        lo = lo.cwiseMin(p);
        hi = hi.cwiseMax(p);
    }
    center_ = 0.5 * (lo + hi);
    radius_ = 0;
    for (const Vertex& v : surfaces_[0].vertices)
        radius_ = std::max(radius_, (Eigen::Vector3d(v.position[0], v.position[1], v.position[2]) - center_).norm());
    if (!(radius_ > 0)) radius_ = 1;
    std::vector<double> edgeLengths;
    for (std::size_t e = 0; e + 1 < cage_.indices.size(); e += 2)
        edgeLengths.push_back((positions_[cage_.indices[e]] - positions_[cage_.indices[e + 1]]).norm());
    if (!edgeLengths.empty()) {
        const auto k = static_cast<std::ptrdiff_t>(edgeLengths.size() * 9 / 10);
        std::nth_element(edgeLengths.begin(), edgeLengths.begin() + k, edgeLengths.end());
        faceSize_ = edgeLengths[k];
    }

    // Nearest osdg2 sample to each extraordinary cage vertex, once per
    // pattern: the markers follow these samples through the animation.
    relocateMarkers();
}

const far::PatchTable& Scene::table(Surface surface) const {
    if (surface == Surface::Gregory) {
        if (!gregory_) throw std::logic_error("scene built without the Gregory table");
        return *gregory_;
    }
    return *g2_;
}

// === Tessellation, cage and markers

const osd::TessellationPattern& Scene::pattern(Surface surface) const {
    if (!hasSurface(surface)) throw std::logic_error("scene built without the Gregory table");
    return patterns_[static_cast<int>(surface)]->pattern;
}

std::size_t Scene::triangleCount(Surface surface) const { return pattern(surface).indices.size() / 3; }

// The patterns of both surfaces at the current level, and their device buffers.
void Scene::buildPatterns() {
    for (int s = 0; s < 2; ++s) {
        if (!hasSurface(static_cast<Surface>(s))) continue;
        const far::PatchTable& t = table(static_cast<Surface>(s));
        patterns_[s] = std::make_shared<const osd::AdaptiveTessellationPattern>(
            options_.samples > 0 ? osd::uniformPattern(t, options_.samples)
                                 : osd::adaptiveTessellationPattern(t, options_.faceSegments));
        patternIds_[s] = nextPatternId();
        if (compute_) {
            deviceVertices_[s].reset();
            deviceVertices_[s] = std::make_unique<vk::Buffer>(
                compute_, patterns_[s]->pattern.vertices.size() * sizeof(vk::DrawVertex), VK_BUFFER_USAGE_VERTEX_BUFFER_BIT);
        }
    }
}

void Scene::tessellateAll() {
    if (compute_) {
        // Compute shaders: stencils from the (deformed) base positions, then
        // the pattern's vertices into the device buffers.
        for (int s = 0; s < 2; ++s) {
            if (!evaluators_[s]) continue;
            evaluators_[s]->EvalStencils(positions_);
            evaluators_[s]->TessellateVertices(patterns_[s], *deviceVertices_[s]);
        }
        if (!drawFromDevice_) readBackVertices();
        buildOverlays();
        return;
    }
    // Uniform patterns by tensor products, adaptive ones point by point. The
    // two tables are independent: tessellate them on two threads.
    const auto evaluate = [this](const far::PatchTable& t, const std::shared_ptr<const osd::AdaptiveTessellationPattern>& p) {
        return p->faceSegments == 0 ? osd::tessellate(t, positions_, osd::patternOf(p))
                                    : osd::tessellatePerPoint(t, positions_, osd::patternOf(p));
    };
    std::future<osd::CpuTessellation> gregory;
    if (gregory_) gregory = std::async(std::launch::async, [&] { return evaluate(*gregory_, patterns_[1]); });
    surfaces_[0].vertices = toVertices(*g2_, evaluate(*g2_, patterns_[0]));
    if (gregory_) surfaces_[1].vertices = toVertices(*gregory_, gregory.get());
    buildOverlays();
}

// The device buffers into the host arrays (mapped memory, after the batch's fence).
void Scene::readBackVertices() {
    for (int s = 0; s < 2; ++s) {
        if (!deviceVertices_[s]) continue;
        const std::size_t count = patterns_[s]->pattern.vertices.size();
        surfaces_[s].vertices.resize(count);
        std::memcpy(surfaces_[s].vertices.data(), deviceVertices_[s]->data(), count * sizeof(Vertex));
    }
}

Vertex Scene::vertexAt(std::uint32_t k) const {
    if (drawFromDevice_) return static_cast<const Vertex*>(deviceVertices_[0]->data())[k];
    return surfaces_[0].vertices[k];
}

void Scene::buildOverlays() {
    cage_.vertices.clear();
    cage_.indices.clear();
    std::set<std::pair<int, int>> edges;
    int offset = 0;
    for (int f = 0; f < mesh_.faceCount(); ++f) {
        const int count = mesh_.faceVertexCounts[f];
        for (int k = 0; k < count; ++k) {
            int a = mesh_.faceVertexIndices[offset + k], b = mesh_.faceVertexIndices[offset + (k + 1) % count];
            if (a > b) std::swap(a, b);
            edges.insert({a, b});
        }
        offset += count;
    }
    for (const Eigen::Vector3d& p : positions_) cage_.vertices.push_back(flatVertex(p));
    for (const auto& [a, b] : edges) {
        cage_.indices.push_back(static_cast<std::uint32_t>(a));
        cage_.indices.push_back(static_cast<std::uint32_t>(b));
    }

    markers_.vertices.clear();
    markers_.indices.clear();
    const double size = 0.012 * radius_;
    static const int faces[8][3] = {{0, 2, 4}, {2, 1, 4}, {1, 3, 4}, {3, 0, 4}, {2, 0, 5}, {1, 2, 5}, {3, 1, 5}, {0, 3, 5}};
    for (std::uint32_t sample : markerSample_) {
        const Vertex v = vertexAt(sample);
        const Eigen::Vector3d c(v.position[0], v.position[1], v.position[2]);
        const auto base = static_cast<std::uint32_t>(markers_.vertices.size());
        for (int axis = 0; axis < 3; ++axis)
            for (double sign : {1.0, -1.0}) markers_.vertices.push_back(flatVertex(c + sign * size * Eigen::Vector3d::Unit(axis)));
        for (const auto& face : faces)
            for (int k : face) markers_.indices.push_back(base + static_cast<std::uint32_t>(k));
    }
}

void Scene::setBasePositions(const std::vector<Eigen::Vector3d>& positions) {
    if (positions.size() != positions_.size()) throw std::invalid_argument("setBasePositions: wrong vertex count");
    positions_ = positions;
    tessellateAll();
}

void Scene::setSamples(int samples) {
    checkLevel(samples, options_.faceSegments);
    if (samples == options_.samples) return;
    options_.samples = samples;
    buildPatterns();
    tessellateAll();
    if (drawFromDevice_) readBackVertices();
    relocateMarkers();
}

void Scene::setFaceSegments(int faceSegments) {
    checkLevel(0, faceSegments);
    if (options_.samples == 0 && faceSegments == options_.faceSegments) return;
    options_.samples = 0;
    options_.faceSegments = faceSegments;
    buildPatterns();
    tessellateAll();
    if (drawFromDevice_) readBackVertices();
    relocateMarkers();
}

// Sample indices change with the pattern: each marker moves to the new
// sample nearest to its cage vertex, as at construction.
void Scene::relocateMarkers() {
    const std::vector<Vertex>& vertices = surfaces_[0].vertices;
    markerSample_.clear();
    for (const ExtraordinaryVertex& ev : extraordinary_) {
        const Eigen::Vector3d p = positions_[ev.vertex];
        std::uint32_t best = 0;
        double bestDistance = std::numeric_limits<double>::max();
        for (std::size_t k = 0; k < vertices.size(); ++k) {
            const Eigen::Vector3d q(vertices[k].position[0], vertices[k].position[1], vertices[k].position[2]);
            const double d = (q - p).squaredNorm();
            if (d < bestDistance) bestDistance = d, best = static_cast<std::uint32_t>(k);
        }
        markerSample_.push_back(best);
    }
    buildOverlays();
}

// === Queries

void Scene::limitFrame(int vertex, Eigen::Vector3d& position, Eigen::Vector3d& normal) const {
    const Eigen::Vector3d p = positions_.at(vertex);
    const std::vector<Vertex>& vertices = surfaces_[0].vertices;
    std::size_t best = 0;
    double bestDistance = std::numeric_limits<double>::max();
    for (std::size_t k = 0; k < vertices.size(); ++k) {
        const double d = (Eigen::Vector3d(vertices[k].position[0], vertices[k].position[1], vertices[k].position[2]) - p)
                             .squaredNorm();
        if (d < bestDistance) bestDistance = d, best = k;
    }
    const Vertex& v = vertices[best];
    position = Eigen::Vector3d(v.position[0], v.position[1], v.position[2]);
    normal = Eigen::Vector3d(v.normal[0], v.normal[1], v.normal[2]).normalized();
    if (normal.dot(position - center_) < 0) normal = -normal;
}

std::array<int, 3> Scene::patchesByKind(Surface surface) const {
    std::array<int, 3> counts{0, 0, 0};
    const far::PatchTable& t = table(surface);
    for (int p = 0; p < t.GetNumPatchesTotal(); ++p) ++counts[static_cast<int>(t.GetPatch(p).kind)];
    return counts;
}

std::map<int, int> Scene::extraordinaryByValence() const {
    std::map<int, int> counts;
    for (const ExtraordinaryVertex& ev : extraordinary_) ++counts[ev.valence];
    return counts;
}

double Scene::defaultRange(int component) const {
    const std::vector<Vertex>& vertices = surfaces_[0].vertices;
    std::vector<float> magnitudes;
    magnitudes.reserve(vertices.size());
    for (const Vertex& v : vertices) magnitudes.push_back(std::fabs(v.curvature[component]));
    if (magnitudes.empty()) return 1;
    const std::size_t k = magnitudes.size() * 95 / 100;
    std::nth_element(magnitudes.begin(), magnitudes.begin() + static_cast<std::ptrdiff_t>(k), magnitudes.end());
    const double range = magnitudes[k];
    return range > 0 ? range : 1;
}

std::size_t Scene::vertexCount() const { return surfaces_[0].vertices.size() + surfaces_[1].vertices.size(); }

std::vector<Eigen::Vector3d> animatedPositions(const std::vector<Eigen::Vector3d>& rest, const Eigen::Vector3d& center,
                                               double radius, double seconds) {
    std::vector<Eigen::Vector3d> out(rest.size());
    for (std::size_t i = 0; i < rest.size(); ++i) {
        const Eigen::Vector3d offset = rest[i] - center;
        const double wave = std::sin(2.0 * seconds + 4.0 * offset.y() / radius + 3.0 * offset.x() / radius);
        out[i] = rest[i] + 0.04 * wave * offset;
    }
    return out;
}

}  // namespace osdg2::viewer
