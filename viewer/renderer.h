// Vulkan rasterization of a Scene into an offscreen image (4x MSAA where the
// device has it, resolved into an RGBA8 image): the headless screenshots and
// the window (which blits that image into its swapchain) share it.
#pragma once

#include "scene.h"

// With prototypes (the renderer links the loader), before context.h, which
// would include it without them.
#include <vulkan/vulkan.h>

#include "osdg2/vk/context.h"

#include <Eigen/Dense>

#include <array>
#include <cstdint>
#include <stdexcept>
#include <string>
#include <vector>

namespace osdg2::viewer {

class VulkanError : public std::runtime_error {
public:
    using std::runtime_error::runtime_error;
};
// Throws VulkanError naming `what` unless result is VK_SUCCESS.
void check(VkResult result, const char* what);

// The numbering of surface.vert's MODE_ constants.
enum class Shading { Plain = 0, Mean = 1, Gauss = 2, KMax = 3, Zebra = 4, Isophote = 5, Patches = 6 };
const char* shadingName(Shading shading);
bool parseShading(const std::string& name, Shading& shading);
bool isCurvatureMap(Shading shading);

// Orbit camera around `target`: azimuth about the up axis (+y: from +z;
// +z: from -y), elevation above the plane normal to it (degrees), distance
// in model units.
struct Camera {
    Eigen::Vector3d target = Eigen::Vector3d::Zero();
    double azimuth = 30, elevation = 20, distance = 1;
    double fovY = 35;  // degrees
    bool zUp = false;  // the orbit's up axis: +y, or +z (--up z)
    Eigen::Vector3d eye() const;
    // Vulkan clip space (depth 0..1) for a viewport drawn with negative
    // height (y up); near/far from `sceneRadius`.
    Eigen::Matrix4f viewProjection(double aspect, double sceneRadius) const;
};
// The distance at which a sphere of `radius` fills a viewport of `aspect`.
double framingDistance(double radius, double fovY, double aspect);

struct DrawSettings {
    Shading shading = Shading::Plain;
    double range = 1;  // colour-map half range (symmetric)
    int stripes = 12;
    Eigen::Vector3d stripeDirection = Eigen::Vector3d(0, 1, 0);
    int isophoteBands = 10;
    bool patchEdges = false;
    bool cage = false, markers = false, legend = true;
    bool compare = false;  // left osdg2, right Gregory
    Surface surface = Surface::G2;  // when not comparing
    Camera camera;
    std::array<float, 3> background{0.18f, 0.19f, 0.22f};
};

// The push constants of viewer/shaders/push_constants.glsl.
struct PushConstants {
    float viewProjection[16];
    float eyeMode[4];
    float params[4];
    float direction[4];
    float colour[4];
};
static_assert(sizeof(PushConstants) == 128, "push constants must match push_constants.glsl");

class Renderer {
public:
    // instanceExtensions: what a window surface needs (empty headless).
    // validation: enable VK_LAYER_KHRONOS_validation when installed (errors
    // are printed and counted in validationErrors()). msaa: samples per
    // pixel, 1 or 4 (4 falls back to 1 where the device lacks it), or 0:
    // automatic, 4 on GPUs and 1 on CPU devices (lavapipe), where 4x
    // multisampling triples the cost of a frame.
    Renderer(const std::vector<const char*>& instanceExtensions, bool wantSwapchain, bool validation, int msaa = 0);
    int msaa() const { return static_cast<int>(samples_); }
    ~Renderer();
    Renderer(const Renderer&) = delete;
    Renderer& operator=(const Renderer&) = delete;

    VkInstance instance() const { return instance_; }
    VkPhysicalDevice physicalDevice() const { return physical_; }
    VkDevice device() const { return device_; }
    VkQueue queue() const { return queue_; }
    std::uint32_t queueFamily() const { return queueFamily_; }
    VkCommandPool commandPool() const { return pool_; }
    // This device for vk::Context::adopt: compute writes the vertex buffers
    // the renderer draws.
    vk::ExternalDevice externalDevice() const;
    std::string deviceName() const;
    int validationErrors() const;

    // (Re)creates the offscreen target.
    void resize(std::uint32_t width, std::uint32_t height);
    std::uint32_t width() const { return width_; }
    std::uint32_t height() const { return height_; }
    // The resolved colour image, in TRANSFER_SRC_OPTIMAL after record().
    VkImage outputImage() const { return resolve_.image ? resolve_.image : colour_.image; }

    // Copies the scene's meshes into device buffers (call when the GPU is
    // idle): a surface's triangles only when its pattern changed, its
    // vertices only when the scene has them on the host (else its device
    // buffer is drawn as it is; the scene must outlive the frames drawing it).
    void upload(const Scene& scene);
    // Records the render pass that draws the scene into the offscreen target.
    void record(VkCommandBuffer cmd, const Scene& scene, const DrawSettings& settings);
    // One frame, synchronously: returns width*height RGBA8 pixels, top row first.
    std::vector<std::uint8_t> renderToPixels(const Scene& scene, const DrawSettings& settings);
    // Records, submits and waits (for the benchmark: no readback).
    void renderAndWait(const Scene& scene, const DrawSettings& settings);

    // A one-shot command buffer, submitted and waited for by endOneShot.
    VkCommandBuffer beginOneShot();
    void endOneShot(VkCommandBuffer cmd);

private:
    void selectPhysicalDevice();
    struct Buffer {
        VkBuffer buffer = VK_NULL_HANDLE;
        VkDeviceMemory memory = VK_NULL_HANDLE;
        VkDeviceSize size = 0;
        void* mapped = nullptr;
    };
    struct Image {
        VkImage image = VK_NULL_HANDLE;
        VkDeviceMemory memory = VK_NULL_HANDLE;
        VkImageView view = VK_NULL_HANDLE;
    };
    struct GpuMesh {
        Buffer vertices, indices;
        std::uint32_t indexCount = 0;
        VkBuffer external = VK_NULL_HANDLE;  // a scene's device vertex buffer, drawn in place of `vertices`
        std::uint64_t patternId = 0;         // Scene::patternId of the indices uploaded
    };
    enum Slot { SlotG2, SlotGregory, SlotCage, SlotMarkers, SlotLegend, SlotLegendLines, SlotLegendText0, SlotLegendText1, SlotCount };

    std::uint32_t memoryType(std::uint32_t bits, VkMemoryPropertyFlags flags) const;
    void ensureBuffer(Buffer& buffer, VkDeviceSize size, VkBufferUsageFlags usage);
    void destroyBuffer(Buffer& buffer);
    void uploadMesh(GpuMesh& mesh, const TriangleMesh& data);
    void uploadSurface(GpuMesh& mesh, const Scene& scene, Surface surface);
    Image createImage(VkFormat format, VkImageUsageFlags usage, VkSampleCountFlagBits samples, VkImageAspectFlags aspect);
    void destroyImage(Image& image);
    void destroyTarget();
    void createPipelines();
    VkPipeline createPipeline(VkPrimitiveTopology topology, bool depthTest);
    void drawMesh(VkCommandBuffer cmd, VkPipeline pipeline, const GpuMesh& mesh, const PushConstants& constants);

    VkInstance instance_ = VK_NULL_HANDLE;
    VkDebugUtilsMessengerEXT messenger_ = VK_NULL_HANDLE;
    VkPhysicalDevice physical_ = VK_NULL_HANDLE;
    VkDevice device_ = VK_NULL_HANDLE;
    VkQueue queue_ = VK_NULL_HANDLE;
    std::uint32_t queueFamily_ = 0;
    VkCommandPool pool_ = VK_NULL_HANDLE;
    VkFence fence_ = VK_NULL_HANDLE;
    VkSampleCountFlagBits samples_ = VK_SAMPLE_COUNT_1_BIT;
    bool float64_ = false;

    std::uint32_t width_ = 0, height_ = 0;
    Image colour_, depth_, resolve_;
    VkRenderPass renderPass_ = VK_NULL_HANDLE;
    VkFramebuffer framebuffer_ = VK_NULL_HANDLE;
    VkPipelineLayout layout_ = VK_NULL_HANDLE;
    VkPipeline surfacePipeline_ = VK_NULL_HANDLE, linePipeline_ = VK_NULL_HANDLE, overlayPipeline_ = VK_NULL_HANDLE,
               overlayLinePipeline_ = VK_NULL_HANDLE;
    std::array<GpuMesh, SlotCount> meshes_;
    // The legend's "-R" / "+R" labels per view, rebuilt when this key changes.
    std::array<std::string, 2> legendTextKey_;
    Buffer readback_;
};

}  // namespace osdg2::viewer
