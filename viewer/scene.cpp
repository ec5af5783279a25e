#include "scene.h"

#include "osdg2/osd/tessellation.h"
#include "osdg2/vk/context.h"
#include "osdg2/vk/evaluator.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <future>
#include <limits>
#include <set>
#include <stdexcept>
#include <utility>

namespace osdg2::viewer {

namespace {

// === Tessellation into the vertex layout

TriangleMesh toTriangleMesh(const far::PatchTable& table, const osd::CpuTessellation& tessellation) {
    TriangleMesh out;
    const osd::TessellationPattern& pattern = *tessellation.pattern;
    out.vertices.resize(tessellation.vertices.size());
    for (std::size_t k = 0; k < out.vertices.size(); ++k) {
        const osd::TessellationSample& where = pattern.vertices[k];
        const osd::LimitSample& sample = tessellation.vertices[k];
        const osd::Curvature& curvature = tessellation.curvature[k];
        Vertex& vertex = out.vertices[k];
        for (int c = 0; c < 3; ++c) {
            vertex.position[c] = static_cast<float>(sample.position[c]);
            vertex.normal[c] = static_cast<float>(curvature.normal[c]);
        }
        // Non-finite curvature (degenerate normals) would poison the
        // interpolation; draw it as zero.
        const double values[3] = {curvature.mean, curvature.gaussian, curvature.kMax};
        for (int c = 0; c < 3; ++c) vertex.curvature[c] = std::isfinite(values[c]) ? static_cast<float>(values[c]) : 0.0f;
        vertex.curvature[3] = static_cast<float>(static_cast<int>(table.GetPatch(where.patch).kind));
        vertex.patchCoord[0] = where.s;
        vertex.patchCoord[1] = where.t;
    }
    out.indices = pattern.indices;
    return out;
}

// The same from the compute shaders' records (float; curvature with respect
// to the normal du x dv, as osd::curvatureOf).
TriangleMesh toTriangleMesh(const far::PatchTable& table, const vk::Tessellation& tessellation) {
    TriangleMesh out;
    const osd::TessellationPattern& pattern = *tessellation.pattern;
    out.vertices.resize(tessellation.vertices.size());
    for (std::size_t k = 0; k < out.vertices.size(); ++k) {
        const osd::TessellationSample& where = pattern.vertices[k];
        const vk::PointRecord& record = tessellation.vertices[k];
        Vertex& vertex = out.vertices[k];
        for (int c = 0; c < 3; ++c) {
            vertex.position[c] = record.position[c];
            vertex.normal[c] = record.normal[c];
        }
        const float values[3] = {record.mean, record.gaussian, record.kMax};
        for (int c = 0; c < 3; ++c) vertex.curvature[c] = std::isfinite(values[c]) ? values[c] : 0.0f;
        vertex.curvature[3] = static_cast<float>(static_cast<int>(table.GetPatch(where.patch).kind));
        vertex.patchCoord[0] = where.s;
        vertex.patchCoord[1] = where.t;
    }
    out.indices = pattern.indices;
    return out;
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

void Scene::initVulkan() {
    try {
        compute_ = sharedComputeContext();
    } catch (const vk::Unavailable& error) {
        static bool noted = false;
        if (!noted) std::fprintf(stderr, "osdg2-viewer: no Vulkan compute (%s); tessellating on the CPU\n", error.what());
        noted = true;
        options_.tessellator = Tessellator::Cpu;
        return;
    }
    evaluators_[0] = std::make_unique<vk::Evaluator>(compute_, *g2_);
    if (gregory_) evaluators_[1] = std::make_unique<vk::Evaluator>(compute_, *gregory_);
}

Scene::Scene(far::Mesh mesh, const SceneOptions& options) : mesh_(std::move(mesh)), options_(options) {
    if (options_.samples < 2 || options_.samples > 64) throw std::invalid_argument("tessellation samples must lie in 2..64");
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
    if (options_.tessellator == Tessellator::Vulkan) initVulkan();
    tessellateAll();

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

    // Nearest osdg2 sample to each extraordinary cage vertex, once: the
    // markers follow these samples through the animation.
    const std::vector<Vertex>& vertices = surfaces_[0].vertices;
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
    buildOverlays();  // markers now that their samples are known
}

const far::PatchTable& Scene::table(Surface surface) const {
    if (surface == Surface::Gregory) {
        if (!gregory_) throw std::logic_error("scene built without the Gregory table");
        return *gregory_;
    }
    return *g2_;
}

// === Tessellation, cage and markers

void Scene::tessellateAll() {
    if (compute_) {
        // Compute shaders: stencils from the (deformed) base positions, then
        // the samples of the tessellation pattern, read back into the vertex arrays.
        for (int s = 0; s < 2; ++s) {
            if (!evaluators_[s]) continue;
            vk::Tessellation tessellation;
            evaluators_[s]->EvalStencils(positions_);
            evaluators_[s]->Tessellate(options_.samples, tessellation);
            surfaces_[s] = toTriangleMesh(table(static_cast<Surface>(s)), tessellation);
            patterns_[s] = tessellation.pattern;
        }
        buildOverlays();
        return;
    }
    // The patterns once per N; the two tables are independent: tessellate them on two threads.
    for (int s = 0; s < 2; ++s)
        if (hasSurface(static_cast<Surface>(s)) && (!patterns_[s] || patterns_[s]->samples != options_.samples))
            patterns_[s] = std::make_shared<const osd::TessellationPattern>(
                osd::tessellationPattern(table(static_cast<Surface>(s)), options_.samples));
    std::future<osd::CpuTessellation> gregory;
    if (gregory_)
        gregory = std::async(std::launch::async, [this] { return osd::tessellate(*gregory_, positions_, patterns_[1]); });
    surfaces_[0] = toTriangleMesh(*g2_, osd::tessellate(*g2_, positions_, patterns_[0]));
    if (gregory_) surfaces_[1] = toTriangleMesh(*gregory_, gregory.get());
    buildOverlays();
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
        const Vertex& v = surfaces_[0].vertices[sample];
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
    if (samples < 2 || samples > 64) throw std::invalid_argument("tessellation samples must lie in 2..64");
    options_.samples = samples;
    // Sample indices change with N: keep each marker's patch and (s, t), and
    // take the nearest sample of that patch in the new pattern.
    std::vector<osd::TessellationSample> markers;
    for (std::uint32_t sample : markerSample_) markers.push_back(patterns_[0]->vertices[sample]);
    markerSample_.clear();  // no markers until they are found again
    tessellateAll();
    markerSample_.assign(markers.size(), 0);
    const osd::TessellationPattern& pattern = *patterns_[0];
    for (std::size_t m = 0; m < markers.size(); ++m) {
        const int patch = markers[m].patch;
        double bestDistance = std::numeric_limits<double>::max();
        for (std::uint32_t k = pattern.patchVertices[patch]; k < pattern.patchVertices[patch + 1]; ++k) {
            const double ds = pattern.vertices[k].s - markers[m].s, dt = pattern.vertices[k].t - markers[m].t;
            if (ds * ds + dt * dt < bestDistance) bestDistance = ds * ds + dt * dt, markerSample_[m] = k;
        }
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
