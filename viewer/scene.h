// What the viewer draws: a base cage, its two patch tables (osdg2's biseptic
// G2 end caps and OpenSubdiv's Gregory end caps at the same level), their
// tessellations (osd::tessellationPattern, watertight) as vertex arrays, the
// cage lines and the extraordinary-vertex markers. The tessellation runs on
// Vulkan compute (vk::Evaluator, its own compute context, separate from the
// renderer's graphics device, read back into these arrays) or on the CPU
// (osd::tessellate), the fallback when there is no Vulkan.
#pragma once

#include "osdg2/far/mesh.h"
#include "osdg2/far/patch_table.h"

#include <Eigen/Dense>

namespace osdg2::vk {
class Context;
class Evaluator;
}  // namespace osdg2::vk
namespace osdg2::osd {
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
    int samples = 8;  // tessellation: samples per patch edge (2..64)
    bool needGregory = true;
    // Vulkan falls back to Cpu (with a one-line note on stderr) when
    // vk::Context::create() throws vk::Unavailable.
    Tessellator tessellator = Tessellator::Vulkan;
};

class Scene {
public:
    // Builds both tables and tessellates. Throws far::InputError for bad meshes.
    Scene(far::Mesh mesh, const SceneOptions& options);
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
    const TriangleMesh& surface(Surface surface) const { return surfaces_[static_cast<int>(surface)]; }

    // Cage edges as a line list (flat colour), and small octahedra on the
    // limit points of the extraordinary vertices (triangle list).
    const TriangleMesh& cageLines() const { return cage_; }
    const TriangleMesh& markers() const { return markers_; }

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

    // Re-tessellates from new base positions (cage animation) or at a new
    // sample count.
    void setBasePositions(const std::vector<Eigen::Vector3d>& positions);
    void setSamples(int samples);
    const std::vector<Eigen::Vector3d>& basePositions() const { return positions_; }

    std::size_t vertexCount() const;

private:
    void tessellateAll();
    void initVulkan();
    void buildOverlays();

    far::Mesh mesh_;
    SceneOptions options_;
    std::vector<Eigen::Vector3d> positions_;
    std::unique_ptr<far::PatchTable> g2_, gregory_;
    std::shared_ptr<vk::Context> compute_;
    std::array<std::unique_ptr<vk::Evaluator>, 2> evaluators_;
    std::array<TriangleMesh, 2> surfaces_;
    // The tessellation pattern of each surface (osd::tessellationPattern): the
    // (patch, s, t) of every vertex.
    std::array<std::shared_ptr<const osd::TessellationPattern>, 2> patterns_;
    TriangleMesh cage_, markers_;
    std::vector<ExtraordinaryVertex> extraordinary_;
    std::vector<std::uint32_t> markerSample_;  // nearest osdg2 sample per extraordinary vertex
    Eigen::Vector3d center_ = Eigen::Vector3d::Zero();
    double radius_ = 1;
};

// A smooth deformation of the cage for the animation toggle: each vertex
// moves along its direction from the centre by a few percent of the radius,
// a travelling wave in time `seconds`.
std::vector<Eigen::Vector3d> animatedPositions(const std::vector<Eigen::Vector3d>& rest, const Eigen::Vector3d& center,
                                               double radius, double seconds);

}  // namespace osdg2::viewer
