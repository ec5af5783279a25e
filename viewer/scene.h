// What the viewer draws: a base cage, its two patch tables (osdg2's biseptic
// G2 end caps and OpenSubdiv's Gregory end caps at the same level), their
// watertight tessellations (osd::adaptiveTessellationPattern, a rate per
// patch depth, or the uniform osd::tessellationPattern), the cage lines and
// the extraordinary-vertex markers. The tessellation runs on Vulkan compute
// (vk::Evaluator::TessellateVertices) or on the CPU (osd::tessellate, the
// fallback when there is no Vulkan). On a compute context adopted from the
// renderer's device the vertices stay in a device buffer the renderer draws
// (no readback); on a context of its own they are read back.
#pragma once

#include "osdg2/far/mesh.h"
#include "osdg2/far/patch_table.h"

#include <Eigen/Dense>

namespace osdg2::vk {
class Buffer;
class Context;
class Evaluator;
}  // namespace osdg2::vk
namespace osdg2::osd {
struct AdaptiveTessellationPattern;
struct TessellationPattern;
}  // namespace osdg2::osd

#include <array>
#include <cstdint>
#include <map>
#include <memory>
#include <string>
#include <vector>

namespace osdg2::viewer {

// The vertex layout of viewer/shaders/surface.vert.
struct Vertex {
    float position[3];
    float normal[3];
    float curvature[4];  // mean H, Gaussian K, kMax, patch kind (0 regular, 1 biseptic, 2 Gregory)
    float patchCoord[2];  // the sample's (s, t) in its patch, for patch-edge lines
};
static_assert(sizeof(Vertex) == 12 * sizeof(float), "Vertex must match surface.vert");

struct TriangleMesh {
    std::vector<Vertex> vertices;
    std::vector<std::uint32_t> indices;
};

enum class Surface { G2 = 0, Gregory = 1 };

// Who tessellates: Vulkan compute shaders (the default) or the CPU.
enum class Tessellator { Cpu, Vulkan };
const char* tessellatorName(Tessellator tessellator);  // "cpu", "vulkan"

struct SceneOptions {
    int isolationLevel = 0;  // 0: automatic
    stencil::Variant variant = stencil::kDefaultVariant;
    // Tessellation: samples per patch edge (2..64, uniform), or 0: adaptive,
    // faceSegments (a power of two, 2..512) segments across a depth-0 ptex face.
    int samples = 8;
    int faceSegments = 4;
    bool needGregory = true;
    // Vulkan falls back to Cpu (with a one-line note on stderr) when
    // vk::Context::create() throws vk::Unavailable.
    Tessellator tessellator = Tessellator::Vulkan;
};

class Scene {
public:
    // Builds both tables and tessellates. Throws far::InputError for bad
    // meshes. compute: a context on the renderer's device (vk::Context::adopt)
    // to tessellate into buffers the renderer draws; null: a compute context
    // of the scene's own (read back), when the tessellator is Vulkan.
    Scene(far::Mesh mesh, const SceneOptions& options, std::shared_ptr<vk::Context> compute = nullptr);
    ~Scene();
    Scene(const Scene&) = delete;
    Scene& operator=(const Scene&) = delete;

    // The tessellator in use (Cpu after a fallback) and, for Vulkan, the
    // compute device's name.
    Tessellator tessellator() const { return options_.tessellator; }
    std::string tessellatorDevice() const;

    const far::Mesh& mesh() const { return mesh_; }
    const SceneOptions& options() const { return options_; }
    const far::PatchTable& table(Surface surface) const;
    bool hasSurface(Surface surface) const { return surface == Surface::G2 || gregory_ != nullptr; }
    // The vertices on the host (indices empty: pattern(surface).indices).
    // With deviceVertices, as of the last change of level (the animation
    // updates only the device buffer).
    const TriangleMesh& surface(Surface surface) const { return surfaces_[static_cast<int>(surface)]; }
    // The tessellation pattern (vertices' (patch, s, t), triangles) and a
    // number that changes whenever it does (a new level or table).
    const osd::TessellationPattern& pattern(Surface surface) const;
    std::uint64_t patternId(Surface surface) const { return patternIds_[static_cast<int>(surface)]; }
    std::size_t triangleCount(Surface surface) const;
    // The vertices on the device (vk::DrawVertex = Vertex), when the scene
    // tessellates on the renderer's device; else null.
    const vk::Buffer* deviceVertices(Surface surface) const { return deviceVertices_[static_cast<int>(surface)].get(); }

    // Cage edges as a line list (flat colour), and small octahedra on the
    // limit points of the extraordinary vertices (triangle list).
    const TriangleMesh& cageLines() const { return cage_; }
    const TriangleMesh& markers() const { return markers_; }

    // The 90th percentile of the cage's edge lengths: about the size of the
    // larger depth-0 ptex faces (the adaptive level's segments are at most
    // its target on all but the largest tenth).
    double faceSize() const { return faceSize_; }
    // Bounding sphere of the (rest) limit surface.
    Eigen::Vector3d center() const { return center_; }
    double radius() const { return radius_; }

    // Interior base vertices of valence != 4, with their valence.
    struct ExtraordinaryVertex {
        int vertex, valence;
        bool onCrease;
    };
    const std::vector<ExtraordinaryVertex>& extraordinaryVertices() const { return extraordinary_; }
    // The tessellated osdg2 vertex nearest to base vertex `vertex`'s limit
    // point (the nearest sample to the cage vertex): position and unit normal
    // pointing away from the cage's centre.
    void limitFrame(int vertex, Eigen::Vector3d& position, Eigen::Vector3d& normal) const;

    // Patches by kind of one table: regular, biseptic, Gregory.
    std::array<int, 3> patchesByKind(Surface surface) const;
    std::map<int, int> extraordinaryByValence() const;

    // A symmetric colour-map range for curvature component c (0 mean, 1
    // Gaussian, 2 kMax) of the osdg2 surface: the 95th percentile of |value|.
    double defaultRange(int component) const;

    // Re-tessellates from new base positions (cage animation), at a new
    // uniform sample count, or adaptively at a new face segment count.
    void setBasePositions(const std::vector<Eigen::Vector3d>& positions);
    void setSamples(int samples);
    void setFaceSegments(int faceSegments);
    const std::vector<Eigen::Vector3d>& basePositions() const { return positions_; }

    std::size_t vertexCount() const;

private:
    void tessellateAll();
    void initVulkan(std::shared_ptr<vk::Context> compute);
    void buildPatterns();
    void readBackVertices();
    void relocateMarkers();
    void buildOverlays();
    Vertex vertexAt(std::uint32_t k) const;  // of the osdg2 surface, from the device buffer when there is one

    far::Mesh mesh_;
    SceneOptions options_;
    std::vector<Eigen::Vector3d> positions_;
    std::unique_ptr<far::PatchTable> g2_, gregory_;
    std::shared_ptr<vk::Context> compute_;
    std::array<std::unique_ptr<vk::Evaluator>, 2> evaluators_;
    std::array<TriangleMesh, 2> surfaces_;
    // The tessellation pattern of each surface: the (patch, s, t) of every vertex.
    std::array<std::shared_ptr<const osd::AdaptiveTessellationPattern>, 2> patterns_;
    std::array<std::uint64_t, 2> patternIds_{0, 0};
    bool drawFromDevice_ = false;
    std::array<std::unique_ptr<vk::Buffer>, 2> deviceVertices_;
    TriangleMesh cage_, markers_;
    std::vector<ExtraordinaryVertex> extraordinary_;
    std::vector<std::uint32_t> markerSample_;  // nearest osdg2 sample per extraordinary vertex
    Eigen::Vector3d center_ = Eigen::Vector3d::Zero();
    double radius_ = 1;
    double faceSize_ = 1;
};

// A smooth deformation of the cage for the animation toggle: each vertex
// moves along its direction from the centre by a few percent of the radius,
// a travelling wave in time `seconds`.
std::vector<Eigen::Vector3d> animatedPositions(const std::vector<Eigen::Vector3d>& rest, const Eigen::Vector3d& center,
                                               double radius, double seconds);

}  // namespace osdg2::viewer
