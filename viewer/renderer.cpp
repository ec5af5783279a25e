#include "renderer.h"

#include "osdg2/osd/tessellation.h"
#include "osdg2/vk/context.h"

#include "surface_frag.spv.h"
#include "surface_vert.spv.h"

#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstdio>
#include <cstring>

namespace osdg2::viewer {

namespace {

constexpr VkFormat kColourFormat = VK_FORMAT_R8G8B8A8_UNORM;
constexpr VkFormat kDepthFormat = VK_FORMAT_D32_SFLOAT;
constexpr double kPi = 3.14159265358979323846;

std::atomic<int> validationErrorCount{0};

VKAPI_ATTR VkBool32 VKAPI_CALL onValidationMessage(VkDebugUtilsMessageSeverityFlagBitsEXT severity,
                                                  VkDebugUtilsMessageTypeFlagsEXT,
                                                  const VkDebugUtilsMessengerCallbackDataEXT* data, void*) {
    if (severity >= VK_DEBUG_UTILS_MESSAGE_SEVERITY_ERROR_BIT_EXT) {
        ++validationErrorCount;
        std::fprintf(stderr, "osdg2-viewer: validation: %s\n", data->pMessage);
    }
    return VK_FALSE;
}

bool hasLayer(const char* name) {
    std::uint32_t count = 0;
    vkEnumerateInstanceLayerProperties(&count, nullptr);
    std::vector<VkLayerProperties> layers(count);
    vkEnumerateInstanceLayerProperties(&count, layers.data());
    for (const VkLayerProperties& layer : layers)
        if (std::strcmp(layer.layerName, name) == 0) return true;
    return false;
}

}  // namespace

void check(VkResult result, const char* what) {
    if (result != VK_SUCCESS) throw VulkanError(std::string("Vulkan: ") + what + " failed (VkResult " + std::to_string(result) + ")");
}

// === Shading modes and camera

const char* shadingName(Shading shading) {
    static const char* names[] = {"plain", "mean", "gauss", "kmax", "zebra", "isophote", "patches"};
    return names[static_cast<int>(shading)];
}

bool parseShading(const std::string& name, Shading& shading) {
    for (int s = 0; s <= static_cast<int>(Shading::Patches); ++s)
        if (name == shadingName(static_cast<Shading>(s))) {
            shading = static_cast<Shading>(s);
            return true;
        }
    return false;
}

bool isCurvatureMap(Shading shading) {
    return shading == Shading::Mean || shading == Shading::Gauss || shading == Shading::KMax;
}

Eigen::Vector3d Camera::eye() const {
    const double az = azimuth * kPi / 180, el = elevation * kPi / 180;
    const Eigen::Vector3d yUp(std::cos(el) * std::sin(az), std::sin(el), std::cos(el) * std::cos(az));
    return target + distance * (zUp ? Eigen::Vector3d(yUp.x(), -yUp.z(), yUp.y()) : yUp);
}

Eigen::Matrix4f Camera::viewProjection(double aspect, double sceneRadius) const {
    const Eigen::Vector3d e = eye();
    const Eigen::Vector3d forward = (target - e).normalized();
    Eigen::Vector3d up = zUp ? Eigen::Vector3d(0, 0, 1) : Eigen::Vector3d(0, 1, 0);
    if (std::fabs(forward.dot(up)) > 0.999) up = zUp ? Eigen::Vector3d(0, 1, 0) : Eigen::Vector3d(0, 0, 1);
    const Eigen::Vector3d right = forward.cross(up).normalized();
    const Eigen::Vector3d trueUp = right.cross(forward);
    Eigen::Matrix4d view = Eigen::Matrix4d::Identity();
    view.block<1, 3>(0, 0) = right.transpose();
    view.block<1, 3>(1, 0) = trueUp.transpose();
    view.block<1, 3>(2, 0) = -forward.transpose();
    view(0, 3) = -right.dot(e);
    view(1, 3) = -trueUp.dot(e);
    view(2, 3) = forward.dot(e);
    // Depth range around the scene's bounding sphere (about its target).
    const double farPlane = distance + 3 * sceneRadius;
    const double nearPlane = std::max(farPlane * 1e-4, distance - 3 * sceneRadius);
    const double f = 1 / std::tan(fovY * kPi / 360);
    Eigen::Matrix4d projection = Eigen::Matrix4d::Zero();
    projection(0, 0) = f / aspect;
    projection(1, 1) = f;
    projection(2, 2) = farPlane / (nearPlane - farPlane);
    projection(2, 3) = nearPlane * farPlane / (nearPlane - farPlane);
    projection(3, 2) = -1;
    return (projection * view).cast<float>();
}

double framingDistance(double radius, double fovY, double aspect) {
    const double halfY = fovY * kPi / 360;
    const double halfX = std::atan(std::tan(halfY) * aspect);
    return 1.05 * radius / std::sin(std::min(halfX, halfY));
}

// === Device

Renderer::Renderer(const std::vector<const char*>& instanceExtensions, bool wantSwapchain, bool validation, int msaa) {
    std::vector<const char*> extensions = instanceExtensions;
    std::vector<const char*> layers;
    if (validation) {
        if (hasLayer("VK_LAYER_KHRONOS_validation")) {
            layers.push_back("VK_LAYER_KHRONOS_validation");
            extensions.push_back(VK_EXT_DEBUG_UTILS_EXTENSION_NAME);
        } else {
            std::fprintf(stderr, "osdg2-viewer: VK_LAYER_KHRONOS_validation is not installed; running without validation\n");
            validation = false;
        }
    }
    VkApplicationInfo app{VK_STRUCTURE_TYPE_APPLICATION_INFO};
    app.pApplicationName = "osdg2-viewer";
    app.apiVersion = VK_API_VERSION_1_1;
    VkInstanceCreateInfo instanceInfo{VK_STRUCTURE_TYPE_INSTANCE_CREATE_INFO};
    instanceInfo.pApplicationInfo = &app;
    instanceInfo.enabledExtensionCount = static_cast<std::uint32_t>(extensions.size());
    instanceInfo.ppEnabledExtensionNames = extensions.data();
    instanceInfo.enabledLayerCount = static_cast<std::uint32_t>(layers.size());
    instanceInfo.ppEnabledLayerNames = layers.data();
    check(vkCreateInstance(&instanceInfo, nullptr, &instance_), "vkCreateInstance");
    if (validation) {
        VkDebugUtilsMessengerCreateInfoEXT messengerInfo{VK_STRUCTURE_TYPE_DEBUG_UTILS_MESSENGER_CREATE_INFO_EXT};
        messengerInfo.messageSeverity = VK_DEBUG_UTILS_MESSAGE_SEVERITY_WARNING_BIT_EXT | VK_DEBUG_UTILS_MESSAGE_SEVERITY_ERROR_BIT_EXT;
        messengerInfo.messageType = VK_DEBUG_UTILS_MESSAGE_TYPE_GENERAL_BIT_EXT | VK_DEBUG_UTILS_MESSAGE_TYPE_VALIDATION_BIT_EXT |
                                    VK_DEBUG_UTILS_MESSAGE_TYPE_PERFORMANCE_BIT_EXT;
        messengerInfo.pfnUserCallback = onValidationMessage;
        auto create = reinterpret_cast<PFN_vkCreateDebugUtilsMessengerEXT>(
            vkGetInstanceProcAddr(instance_, "vkCreateDebugUtilsMessengerEXT"));
        if (create) create(instance_, &messengerInfo, nullptr, &messenger_);
    }

    selectPhysicalDevice();

    const float priority = 1;
    VkDeviceQueueCreateInfo queueInfo{VK_STRUCTURE_TYPE_DEVICE_QUEUE_CREATE_INFO};
    queueInfo.queueFamilyIndex = queueFamily_;
    queueInfo.queueCount = 1;
    queueInfo.pQueuePriorities = &priority;
    std::vector<const char*> deviceExtensions;
    if (wantSwapchain) deviceExtensions.push_back(VK_KHR_SWAPCHAIN_EXTENSION_NAME);
    // shaderFloat64 where the device has it: the compute shaders on this
    // device (vk::Context::adopt) need it for their double paths.
    VkPhysicalDeviceFeatures supported{}, enabled{};
    vkGetPhysicalDeviceFeatures(physical_, &supported);
    enabled.shaderFloat64 = supported.shaderFloat64;
    float64_ = supported.shaderFloat64 == VK_TRUE;
    VkDeviceCreateInfo deviceInfo{VK_STRUCTURE_TYPE_DEVICE_CREATE_INFO};
    deviceInfo.pEnabledFeatures = &enabled;
    deviceInfo.queueCreateInfoCount = 1;
    deviceInfo.pQueueCreateInfos = &queueInfo;
    deviceInfo.enabledExtensionCount = static_cast<std::uint32_t>(deviceExtensions.size());
    deviceInfo.ppEnabledExtensionNames = deviceExtensions.data();
    check(vkCreateDevice(physical_, &deviceInfo, nullptr, &device_), "vkCreateDevice");
    vkGetDeviceQueue(device_, queueFamily_, 0, &queue_);

    VkCommandPoolCreateInfo poolInfo{VK_STRUCTURE_TYPE_COMMAND_POOL_CREATE_INFO};
    poolInfo.flags = VK_COMMAND_POOL_CREATE_RESET_COMMAND_BUFFER_BIT;
    poolInfo.queueFamilyIndex = queueFamily_;
    check(vkCreateCommandPool(device_, &poolInfo, nullptr, &pool_), "vkCreateCommandPool");
    VkFenceCreateInfo fenceInfo{VK_STRUCTURE_TYPE_FENCE_CREATE_INFO};
    check(vkCreateFence(device_, &fenceInfo, nullptr, &fence_), "vkCreateFence");

    VkPhysicalDeviceProperties properties;
    vkGetPhysicalDeviceProperties(physical_, &properties);
    const VkSampleCountFlags counts =
        properties.limits.framebufferColorSampleCounts & properties.limits.framebufferDepthSampleCounts;
    if (msaa == 0) msaa = properties.deviceType == VK_PHYSICAL_DEVICE_TYPE_CPU ? 1 : 4;
    samples_ = (msaa == 4 && (counts & VK_SAMPLE_COUNT_4_BIT)) ? VK_SAMPLE_COUNT_4_BIT : VK_SAMPLE_COUNT_1_BIT;
    createPipelines();
}

// vk::selectDevice over the devices with a queue family that has both
// graphics and compute: the same choice (OSDG2_VK_DEVICE, else a discrete
// GPU first) as the compute context's.
void Renderer::selectPhysicalDevice() {
    std::uint32_t count = 0;
    vkEnumeratePhysicalDevices(instance_, &count, nullptr);
    if (count == 0) throw VulkanError("Vulkan: no physical device (set VK_ICD_FILENAMES to lavapipe's ICD?)");
    std::vector<VkPhysicalDevice> devices(count);
    vkEnumeratePhysicalDevices(instance_, &count, devices.data());
    std::vector<vk::DeviceCandidate> candidates(count);
    std::vector<int> families(count, -1);
    for (std::uint32_t d = 0; d < count; ++d) {
        std::uint32_t familyCount = 0;
        vkGetPhysicalDeviceQueueFamilyProperties(devices[d], &familyCount, nullptr);
        std::vector<VkQueueFamilyProperties> properties(familyCount);
        vkGetPhysicalDeviceQueueFamilyProperties(devices[d], &familyCount, properties.data());
        for (std::uint32_t f = 0; f < familyCount && families[d] < 0; ++f)
            if ((properties[f].queueFlags & VK_QUEUE_GRAPHICS_BIT) && (properties[f].queueFlags & VK_QUEUE_COMPUTE_BIT))
                families[d] = static_cast<int>(f);
        VkPhysicalDeviceProperties device;
        vkGetPhysicalDeviceProperties(devices[d], &device);
        candidates[d] = {device.deviceName, device.deviceType, families[d] >= 0};
    }
    try {
        const int chosen = vk::selectDevice(candidates, "graphics and compute");
        physical_ = devices[chosen];
        queueFamily_ = static_cast<std::uint32_t>(families[chosen]);
    } catch (const vk::Unavailable& error) {
        throw VulkanError(error.what());
    }
}

vk::ExternalDevice Renderer::externalDevice() const {
    vk::ExternalDevice device;
    device.getInstanceProcAddr = vkGetInstanceProcAddr;
    device.instance = instance_;
    device.physicalDevice = physical_;
    device.device = device_;
    device.queueFamily = queueFamily_;
    device.queue = queue_;
    device.float64Enabled = float64_;
    return device;
}

Renderer::~Renderer() {
    if (device_) {
        vkDeviceWaitIdle(device_);
        for (GpuMesh& mesh : meshes_) {
            destroyBuffer(mesh.vertices);
            destroyBuffer(mesh.indices);
        }
        destroyBuffer(readback_);
        destroyTarget();
        for (VkPipeline pipeline : {surfacePipeline_, linePipeline_, overlayPipeline_, overlayLinePipeline_})
            vkDestroyPipeline(device_, pipeline, nullptr);
        vkDestroyPipelineLayout(device_, layout_, nullptr);
        vkDestroyRenderPass(device_, renderPass_, nullptr);
        vkDestroyFence(device_, fence_, nullptr);
        vkDestroyCommandPool(device_, pool_, nullptr);
        vkDestroyDevice(device_, nullptr);
    }
    if (messenger_) {
        auto destroy = reinterpret_cast<PFN_vkDestroyDebugUtilsMessengerEXT>(
            vkGetInstanceProcAddr(instance_, "vkDestroyDebugUtilsMessengerEXT"));
        if (destroy) destroy(instance_, messenger_, nullptr);
    }
    if (instance_) vkDestroyInstance(instance_, nullptr);
}

std::string Renderer::deviceName() const {
    VkPhysicalDeviceProperties properties;
    vkGetPhysicalDeviceProperties(physical_, &properties);
    return properties.deviceName;
}

int Renderer::validationErrors() const { return validationErrorCount.load(); }

// === Memory

std::uint32_t Renderer::memoryType(std::uint32_t bits, VkMemoryPropertyFlags flags) const {
    VkPhysicalDeviceMemoryProperties properties;
    vkGetPhysicalDeviceMemoryProperties(physical_, &properties);
    for (std::uint32_t i = 0; i < properties.memoryTypeCount; ++i)
        if ((bits & (1u << i)) && (properties.memoryTypes[i].propertyFlags & flags) == flags) return i;
    throw VulkanError("Vulkan: no suitable memory type");
}

// Host-visible, coherent, persistently mapped: the meshes change every frame
// while the cage animates, and on lavapipe all memory is host memory anyway.
void Renderer::ensureBuffer(Buffer& buffer, VkDeviceSize size, VkBufferUsageFlags usage) {
    size = std::max<VkDeviceSize>(size, 16);
    if (buffer.buffer && buffer.size >= size) return;
    destroyBuffer(buffer);
    VkBufferCreateInfo info{VK_STRUCTURE_TYPE_BUFFER_CREATE_INFO};
    info.size = size;
    info.usage = usage;
    info.sharingMode = VK_SHARING_MODE_EXCLUSIVE;
    check(vkCreateBuffer(device_, &info, nullptr, &buffer.buffer), "vkCreateBuffer");
    VkMemoryRequirements requirements;
    vkGetBufferMemoryRequirements(device_, buffer.buffer, &requirements);
    VkMemoryAllocateInfo allocation{VK_STRUCTURE_TYPE_MEMORY_ALLOCATE_INFO};
    allocation.allocationSize = requirements.size;
    allocation.memoryTypeIndex = memoryType(requirements.memoryTypeBits,
                                            VK_MEMORY_PROPERTY_HOST_VISIBLE_BIT | VK_MEMORY_PROPERTY_HOST_COHERENT_BIT);
    check(vkAllocateMemory(device_, &allocation, nullptr, &buffer.memory), "vkAllocateMemory");
    check(vkBindBufferMemory(device_, buffer.buffer, buffer.memory, 0), "vkBindBufferMemory");
    check(vkMapMemory(device_, buffer.memory, 0, VK_WHOLE_SIZE, 0, &buffer.mapped), "vkMapMemory");
    buffer.size = size;
}

void Renderer::destroyBuffer(Buffer& buffer) {
    if (buffer.buffer) vkDestroyBuffer(device_, buffer.buffer, nullptr);
    if (buffer.memory) vkFreeMemory(device_, buffer.memory, nullptr);
    buffer = Buffer{};
}

void Renderer::uploadMesh(GpuMesh& mesh, const TriangleMesh& data) {
    const VkDeviceSize vertexBytes = data.vertices.size() * sizeof(Vertex);
    const VkDeviceSize indexBytes = data.indices.size() * sizeof(std::uint32_t);
    ensureBuffer(mesh.vertices, vertexBytes, VK_BUFFER_USAGE_VERTEX_BUFFER_BIT);
    ensureBuffer(mesh.indices, indexBytes, VK_BUFFER_USAGE_INDEX_BUFFER_BIT);
    if (vertexBytes) std::memcpy(mesh.vertices.mapped, data.vertices.data(), vertexBytes);
    if (indexBytes) std::memcpy(mesh.indices.mapped, data.indices.data(), indexBytes);
    mesh.indexCount = static_cast<std::uint32_t>(data.indices.size());
}

namespace {

// A 5x7 bitmap font for the legend's numbers: rows top to bottom, bit 4 the
// leftmost column.
const std::uint8_t* glyph(char c) {
    static const std::uint8_t digits[10][7] = {
        {0x0E, 0x11, 0x13, 0x15, 0x19, 0x11, 0x0E}, {0x04, 0x0C, 0x04, 0x04, 0x04, 0x04, 0x0E},
        {0x0E, 0x11, 0x01, 0x02, 0x04, 0x08, 0x1F}, {0x1F, 0x02, 0x04, 0x02, 0x01, 0x11, 0x0E},
        {0x02, 0x06, 0x0A, 0x12, 0x1F, 0x02, 0x02}, {0x1F, 0x10, 0x1E, 0x01, 0x01, 0x11, 0x0E},
        {0x06, 0x08, 0x10, 0x1E, 0x11, 0x11, 0x0E}, {0x1F, 0x01, 0x02, 0x04, 0x08, 0x08, 0x08},
        {0x0E, 0x11, 0x11, 0x0E, 0x11, 0x11, 0x0E}, {0x0E, 0x11, 0x11, 0x0F, 0x01, 0x02, 0x0C}};
    static const std::uint8_t plus[7] = {0x00, 0x04, 0x04, 0x1F, 0x04, 0x04, 0x00};
    static const std::uint8_t minus[7] = {0x00, 0x00, 0x00, 0x1F, 0x00, 0x00, 0x00};
    static const std::uint8_t dot[7] = {0x00, 0x00, 0x00, 0x00, 0x00, 0x0C, 0x0C};
    static const std::uint8_t e[7] = {0x00, 0x00, 0x0E, 0x11, 0x1F, 0x10, 0x0E};
    static const std::uint8_t blank[7] = {};
    if (c >= '0' && c <= '9') return digits[c - '0'];
    switch (c) {
    case '+': return plus;
    case '-': return minus;
    case '.': return dot;
    case 'e': return e;
    default: return blank;
    }
}

// The labels "-R" left of the legend bar and "+R" right of it, as clip-space
// quads (one per glyph pixel, `scale` screen pixels wide) for a view of
// width x height pixels.
TriangleMesh legendText(double range, std::uint32_t width, std::uint32_t height) {
    char number[32];
    std::snprintf(number, sizeof number, "%.3g", range);
    const std::string labels[2] = {std::string("-") + number, std::string("+") + number};
    const int scale = std::max(1, static_cast<int>(std::lround(height / 240.0)));
    const int advance = 6 * scale, gap = 3 * scale;
    // The bar spans clip x -0.4..0.4, y -0.95..-0.89 (Renderer::upload).
    const double barLeft = 0.3 * width, barRight = 0.7 * width, barMiddle = 0.04 * height;
    const int bottom = static_cast<int>(std::lround(barMiddle - 3.5 * scale));
    TriangleMesh out;
    for (int side = 0; side < 2; ++side) {
        const int length = static_cast<int>(labels[side].size());
        int x = side == 0 ? static_cast<int>(std::lround(barLeft)) - gap - length * advance + scale
                          : static_cast<int>(std::lround(barRight)) + gap;
        for (char c : labels[side]) {
            const std::uint8_t* rows = glyph(c);
            for (int row = 0; row < 7; ++row)
                for (int column = 0; column < 5; ++column) {
                    if (!(rows[row] & (0x10 >> column))) continue;
                    const double px = x + column * scale, py = bottom + (6 - row) * scale;
                    const auto corner = [&](double cx, double cy) {
                        Vertex v{};
                        v.position[0] = static_cast<float>(-1 + 2 * cx / width);
                        v.position[1] = static_cast<float>(-1 + 2 * cy / height);
                        return v;
                    };
                    const auto base = static_cast<std::uint32_t>(out.vertices.size());
                    out.vertices.push_back(corner(px, py));
                    out.vertices.push_back(corner(px + scale, py));
                    out.vertices.push_back(corner(px + scale, py + scale));
                    out.vertices.push_back(corner(px, py + scale));
                    for (std::uint32_t k : {0u, 1u, 2u, 0u, 2u, 3u}) out.indices.push_back(base + k);
                }
            x += advance;
        }
    }
    return out;
}

}  // namespace

// The pattern's triangles when the pattern changed; the vertices from the
// host arrays, or the scene's device buffer itself (nothing copied).
void Renderer::uploadSurface(GpuMesh& mesh, const Scene& scene, Surface surface) {
    const std::uint64_t id = scene.patternId(surface);
    if (mesh.patternId != id) {
        const std::vector<std::uint32_t>& indices = scene.pattern(surface).indices;
        const VkDeviceSize indexBytes = indices.size() * sizeof(std::uint32_t);
        ensureBuffer(mesh.indices, indexBytes, VK_BUFFER_USAGE_INDEX_BUFFER_BIT);
        if (indexBytes) std::memcpy(mesh.indices.mapped, indices.data(), indexBytes);
        mesh.indexCount = static_cast<std::uint32_t>(indices.size());
        mesh.patternId = id;
    }
    if (const vk::Buffer* device = scene.deviceVertices(surface)) {
        mesh.external = device->handle();
        return;
    }
    mesh.external = VK_NULL_HANDLE;
    const std::vector<Vertex>& vertices = scene.surface(surface).vertices;
    const VkDeviceSize vertexBytes = vertices.size() * sizeof(Vertex);
    ensureBuffer(mesh.vertices, vertexBytes, VK_BUFFER_USAGE_VERTEX_BUFFER_BIT);
    if (vertexBytes) std::memcpy(mesh.vertices.mapped, vertices.data(), vertexBytes);
}

void Renderer::upload(const Scene& scene) {
    uploadSurface(meshes_[SlotG2], scene, Surface::G2);
    if (scene.hasSurface(Surface::Gregory)) uploadSurface(meshes_[SlotGregory], scene, Surface::Gregory);
    uploadMesh(meshes_[SlotCage], scene.cageLines());
    uploadMesh(meshes_[SlotMarkers], scene.markers());
    if (meshes_[SlotLegend].indexCount > 0) return;  // the legend once

    // The legend: a bar along the bottom in clip space (y up), value -1..1 left
    // to right, with a frame and a tick at zero.
    TriangleMesh bar, lines;
    const float x0 = -0.4f, x1 = 0.4f, y0 = -0.95f, y1 = -0.89f;
    const auto corner = [](float x, float y, float value) {
        Vertex v{};
        v.position[0] = x;
        v.position[1] = y;
        v.curvature[0] = value;
        return v;
    };
    bar.vertices = {corner(x0, y0, -1), corner(x1, y0, 1), corner(x1, y1, 1), corner(x0, y1, -1)};
    bar.indices = {0, 1, 2, 0, 2, 3};
    lines.vertices = {corner(x0, y0, 0), corner(x1, y0, 0), corner(x1, y1, 0), corner(x0, y1, 0),
                      corner(0, y0 - 0.02f, 0), corner(0, y1 + 0.02f, 0)};
    lines.indices = {0, 1, 1, 2, 2, 3, 3, 0, 4, 5};
    uploadMesh(meshes_[SlotLegend], bar);
    uploadMesh(meshes_[SlotLegendLines], lines);
}

// === Target and pipelines

Renderer::Image Renderer::createImage(VkFormat format, VkImageUsageFlags usage, VkSampleCountFlagBits samples,
                                      VkImageAspectFlags aspect) {
    Image image;
    VkImageCreateInfo info{VK_STRUCTURE_TYPE_IMAGE_CREATE_INFO};
    info.imageType = VK_IMAGE_TYPE_2D;
    info.format = format;
    info.extent = {width_, height_, 1};
    info.mipLevels = 1;
    info.arrayLayers = 1;
    info.samples = samples;
    info.tiling = VK_IMAGE_TILING_OPTIMAL;
    info.usage = usage;
    info.initialLayout = VK_IMAGE_LAYOUT_UNDEFINED;
    check(vkCreateImage(device_, &info, nullptr, &image.image), "vkCreateImage");
    VkMemoryRequirements requirements;
    vkGetImageMemoryRequirements(device_, image.image, &requirements);
    VkMemoryAllocateInfo allocation{VK_STRUCTURE_TYPE_MEMORY_ALLOCATE_INFO};
    allocation.allocationSize = requirements.size;
    allocation.memoryTypeIndex = memoryType(requirements.memoryTypeBits, VK_MEMORY_PROPERTY_DEVICE_LOCAL_BIT);
    check(vkAllocateMemory(device_, &allocation, nullptr, &image.memory), "vkAllocateMemory");
    check(vkBindImageMemory(device_, image.image, image.memory, 0), "vkBindImageMemory");
    VkImageViewCreateInfo view{VK_STRUCTURE_TYPE_IMAGE_VIEW_CREATE_INFO};
    view.image = image.image;
    view.viewType = VK_IMAGE_VIEW_TYPE_2D;
    view.format = format;
    view.subresourceRange = {aspect, 0, 1, 0, 1};
    check(vkCreateImageView(device_, &view, nullptr, &image.view), "vkCreateImageView");
    return image;
}

void Renderer::destroyImage(Image& image) {
    if (image.view) vkDestroyImageView(device_, image.view, nullptr);
    if (image.image) vkDestroyImage(device_, image.image, nullptr);
    if (image.memory) vkFreeMemory(device_, image.memory, nullptr);
    image = Image{};
}

void Renderer::destroyTarget() {
    if (framebuffer_) vkDestroyFramebuffer(device_, framebuffer_, nullptr);
    framebuffer_ = VK_NULL_HANDLE;
    destroyImage(colour_);
    destroyImage(depth_);
    destroyImage(resolve_);
}

void Renderer::resize(std::uint32_t width, std::uint32_t height) {
    if (width == 0 || height == 0) throw std::invalid_argument("image size must be positive");
    if (width == width_ && height == height_ && framebuffer_) return;
    vkDeviceWaitIdle(device_);
    destroyTarget();
    width_ = width;
    height_ = height;
    const bool multisampled = samples_ != VK_SAMPLE_COUNT_1_BIT;
    const VkImageUsageFlags output = VK_IMAGE_USAGE_COLOR_ATTACHMENT_BIT | VK_IMAGE_USAGE_TRANSFER_SRC_BIT;
    colour_ = createImage(kColourFormat, multisampled ? VkImageUsageFlags{VK_IMAGE_USAGE_COLOR_ATTACHMENT_BIT} : output, samples_,
                          VK_IMAGE_ASPECT_COLOR_BIT);
    depth_ = createImage(kDepthFormat, VK_IMAGE_USAGE_DEPTH_STENCIL_ATTACHMENT_BIT, samples_, VK_IMAGE_ASPECT_DEPTH_BIT);
    std::vector<VkImageView> views{colour_.view, depth_.view};
    if (multisampled) {
        resolve_ = createImage(kColourFormat, output, VK_SAMPLE_COUNT_1_BIT, VK_IMAGE_ASPECT_COLOR_BIT);
        views.push_back(resolve_.view);
    }
    VkFramebufferCreateInfo info{VK_STRUCTURE_TYPE_FRAMEBUFFER_CREATE_INFO};
    info.renderPass = renderPass_;
    info.attachmentCount = static_cast<std::uint32_t>(views.size());
    info.pAttachments = views.data();
    info.width = width_;
    info.height = height_;
    info.layers = 1;
    check(vkCreateFramebuffer(device_, &info, nullptr, &framebuffer_), "vkCreateFramebuffer");
}

void Renderer::createPipelines() {
    const bool multisampled = samples_ != VK_SAMPLE_COUNT_1_BIT;
    std::vector<VkAttachmentDescription> attachments(multisampled ? 3 : 2);
    attachments[0].format = kColourFormat;
    attachments[0].samples = samples_;
    attachments[0].loadOp = VK_ATTACHMENT_LOAD_OP_CLEAR;
    attachments[0].storeOp = multisampled ? VK_ATTACHMENT_STORE_OP_DONT_CARE : VK_ATTACHMENT_STORE_OP_STORE;
    attachments[0].stencilLoadOp = VK_ATTACHMENT_LOAD_OP_DONT_CARE;
    attachments[0].stencilStoreOp = VK_ATTACHMENT_STORE_OP_DONT_CARE;
    attachments[0].initialLayout = VK_IMAGE_LAYOUT_UNDEFINED;
    attachments[0].finalLayout =
        multisampled ? VK_IMAGE_LAYOUT_COLOR_ATTACHMENT_OPTIMAL : VK_IMAGE_LAYOUT_TRANSFER_SRC_OPTIMAL;
    attachments[1] = attachments[0];
    attachments[1].format = kDepthFormat;
    attachments[1].storeOp = VK_ATTACHMENT_STORE_OP_DONT_CARE;
    attachments[1].finalLayout = VK_IMAGE_LAYOUT_DEPTH_STENCIL_ATTACHMENT_OPTIMAL;
    if (multisampled) {
        attachments[2] = attachments[0];
        attachments[2].samples = VK_SAMPLE_COUNT_1_BIT;
        attachments[2].loadOp = VK_ATTACHMENT_LOAD_OP_DONT_CARE;
        attachments[2].storeOp = VK_ATTACHMENT_STORE_OP_STORE;
        attachments[2].finalLayout = VK_IMAGE_LAYOUT_TRANSFER_SRC_OPTIMAL;
    }
    VkAttachmentReference colourRef{0, VK_IMAGE_LAYOUT_COLOR_ATTACHMENT_OPTIMAL};
    VkAttachmentReference depthRef{1, VK_IMAGE_LAYOUT_DEPTH_STENCIL_ATTACHMENT_OPTIMAL};
    VkAttachmentReference resolveRef{2, VK_IMAGE_LAYOUT_COLOR_ATTACHMENT_OPTIMAL};
    VkSubpassDescription subpass{};
    subpass.pipelineBindPoint = VK_PIPELINE_BIND_POINT_GRAPHICS;
    subpass.colorAttachmentCount = 1;
    subpass.pColorAttachments = &colourRef;
    subpass.pDepthStencilAttachment = &depthRef;
    subpass.pResolveAttachments = multisampled ? &resolveRef : nullptr;
    // The previous frame's transfer (readback or blit) finishes before this
    // frame writes the attachments; the next transfer waits for the writes.
    VkSubpassDependency dependencies[2]{};
    dependencies[0].srcSubpass = VK_SUBPASS_EXTERNAL;
    dependencies[0].dstSubpass = 0;
    dependencies[0].srcStageMask = VK_PIPELINE_STAGE_TRANSFER_BIT | VK_PIPELINE_STAGE_COLOR_ATTACHMENT_OUTPUT_BIT |
                                   VK_PIPELINE_STAGE_LATE_FRAGMENT_TESTS_BIT;
    dependencies[0].srcAccessMask = VK_ACCESS_TRANSFER_READ_BIT | VK_ACCESS_DEPTH_STENCIL_ATTACHMENT_WRITE_BIT;
    dependencies[0].dstStageMask = VK_PIPELINE_STAGE_COLOR_ATTACHMENT_OUTPUT_BIT | VK_PIPELINE_STAGE_EARLY_FRAGMENT_TESTS_BIT;
    dependencies[0].dstAccessMask = VK_ACCESS_COLOR_ATTACHMENT_WRITE_BIT | VK_ACCESS_DEPTH_STENCIL_ATTACHMENT_WRITE_BIT;
    dependencies[1].srcSubpass = 0;
    dependencies[1].dstSubpass = VK_SUBPASS_EXTERNAL;
    dependencies[1].srcStageMask = VK_PIPELINE_STAGE_COLOR_ATTACHMENT_OUTPUT_BIT;
    dependencies[1].srcAccessMask = VK_ACCESS_COLOR_ATTACHMENT_WRITE_BIT;
    dependencies[1].dstStageMask = VK_PIPELINE_STAGE_TRANSFER_BIT;
    dependencies[1].dstAccessMask = VK_ACCESS_TRANSFER_READ_BIT;
    VkRenderPassCreateInfo passInfo{VK_STRUCTURE_TYPE_RENDER_PASS_CREATE_INFO};
    passInfo.attachmentCount = static_cast<std::uint32_t>(attachments.size());
    passInfo.pAttachments = attachments.data();
    passInfo.subpassCount = 1;
    passInfo.pSubpasses = &subpass;
    passInfo.dependencyCount = 2;
    passInfo.pDependencies = dependencies;
    check(vkCreateRenderPass(device_, &passInfo, nullptr, &renderPass_), "vkCreateRenderPass");

    VkPushConstantRange range{VK_SHADER_STAGE_VERTEX_BIT | VK_SHADER_STAGE_FRAGMENT_BIT, 0, sizeof(PushConstants)};
    VkPipelineLayoutCreateInfo layoutInfo{VK_STRUCTURE_TYPE_PIPELINE_LAYOUT_CREATE_INFO};
    layoutInfo.pushConstantRangeCount = 1;
    layoutInfo.pPushConstantRanges = &range;
    check(vkCreatePipelineLayout(device_, &layoutInfo, nullptr, &layout_), "vkCreatePipelineLayout");

    surfacePipeline_ = createPipeline(VK_PRIMITIVE_TOPOLOGY_TRIANGLE_LIST, true);
    linePipeline_ = createPipeline(VK_PRIMITIVE_TOPOLOGY_LINE_LIST, true);
    overlayPipeline_ = createPipeline(VK_PRIMITIVE_TOPOLOGY_TRIANGLE_LIST, false);
    overlayLinePipeline_ = createPipeline(VK_PRIMITIVE_TOPOLOGY_LINE_LIST, false);
}

VkPipeline Renderer::createPipeline(VkPrimitiveTopology topology, bool depthTest) {
    const auto module = [&](const std::uint32_t* code, std::size_t bytes) {
        VkShaderModuleCreateInfo info{VK_STRUCTURE_TYPE_SHADER_MODULE_CREATE_INFO};
        info.codeSize = bytes;
        info.pCode = code;
        VkShaderModule shader;
        check(vkCreateShaderModule(device_, &info, nullptr, &shader), "vkCreateShaderModule");
        return shader;
    };
    VkShaderModule vert = module(osdg2_viewer_surface_vert, sizeof(osdg2_viewer_surface_vert));
    VkShaderModule frag = module(osdg2_viewer_surface_frag, sizeof(osdg2_viewer_surface_frag));
    VkPipelineShaderStageCreateInfo stages[2]{};
    stages[0] = {VK_STRUCTURE_TYPE_PIPELINE_SHADER_STAGE_CREATE_INFO, nullptr, 0, VK_SHADER_STAGE_VERTEX_BIT, vert, "main", nullptr};
    stages[1] = {VK_STRUCTURE_TYPE_PIPELINE_SHADER_STAGE_CREATE_INFO, nullptr, 0, VK_SHADER_STAGE_FRAGMENT_BIT, frag, "main", nullptr};

    VkVertexInputBindingDescription binding{0, sizeof(Vertex), VK_VERTEX_INPUT_RATE_VERTEX};
    VkVertexInputAttributeDescription attributes[4] = {
        {0, 0, VK_FORMAT_R32G32B32_SFLOAT, offsetof(Vertex, position)},
        {1, 0, VK_FORMAT_R32G32B32_SFLOAT, offsetof(Vertex, normal)},
        {2, 0, VK_FORMAT_R32G32B32A32_SFLOAT, offsetof(Vertex, curvature)},
        {3, 0, VK_FORMAT_R32G32_SFLOAT, offsetof(Vertex, patchCoord)},
    };
    VkPipelineVertexInputStateCreateInfo vertexInput{VK_STRUCTURE_TYPE_PIPELINE_VERTEX_INPUT_STATE_CREATE_INFO};
    vertexInput.vertexBindingDescriptionCount = 1;
    vertexInput.pVertexBindingDescriptions = &binding;
    vertexInput.vertexAttributeDescriptionCount = 4;
    vertexInput.pVertexAttributeDescriptions = attributes;
    VkPipelineInputAssemblyStateCreateInfo assembly{VK_STRUCTURE_TYPE_PIPELINE_INPUT_ASSEMBLY_STATE_CREATE_INFO};
    assembly.topology = topology;
    VkPipelineViewportStateCreateInfo viewport{VK_STRUCTURE_TYPE_PIPELINE_VIEWPORT_STATE_CREATE_INFO};
    viewport.viewportCount = 1;
    viewport.scissorCount = 1;
    VkPipelineRasterizationStateCreateInfo raster{VK_STRUCTURE_TYPE_PIPELINE_RASTERIZATION_STATE_CREATE_INFO};
    raster.polygonMode = VK_POLYGON_MODE_FILL;
    raster.cullMode = VK_CULL_MODE_NONE;
    raster.frontFace = VK_FRONT_FACE_COUNTER_CLOCKWISE;
    raster.lineWidth = 1;
    VkPipelineMultisampleStateCreateInfo multisample{VK_STRUCTURE_TYPE_PIPELINE_MULTISAMPLE_STATE_CREATE_INFO};
    multisample.rasterizationSamples = samples_;
    VkPipelineDepthStencilStateCreateInfo depth{VK_STRUCTURE_TYPE_PIPELINE_DEPTH_STENCIL_STATE_CREATE_INFO};
    depth.depthTestEnable = depthTest ? VK_TRUE : VK_FALSE;
    depth.depthWriteEnable = depthTest ? VK_TRUE : VK_FALSE;
    depth.depthCompareOp = VK_COMPARE_OP_LESS_OR_EQUAL;
    VkPipelineColorBlendAttachmentState blendAttachment{};
    blendAttachment.colorWriteMask = VK_COLOR_COMPONENT_R_BIT | VK_COLOR_COMPONENT_G_BIT | VK_COLOR_COMPONENT_B_BIT | VK_COLOR_COMPONENT_A_BIT;
    VkPipelineColorBlendStateCreateInfo blend{VK_STRUCTURE_TYPE_PIPELINE_COLOR_BLEND_STATE_CREATE_INFO};
    blend.attachmentCount = 1;
    blend.pAttachments = &blendAttachment;
    const VkDynamicState dynamicStates[] = {VK_DYNAMIC_STATE_VIEWPORT, VK_DYNAMIC_STATE_SCISSOR};
    VkPipelineDynamicStateCreateInfo dynamic{VK_STRUCTURE_TYPE_PIPELINE_DYNAMIC_STATE_CREATE_INFO};
    dynamic.dynamicStateCount = 2;
    dynamic.pDynamicStates = dynamicStates;

    VkGraphicsPipelineCreateInfo info{VK_STRUCTURE_TYPE_GRAPHICS_PIPELINE_CREATE_INFO};
    info.stageCount = 2;
    info.pStages = stages;
    info.pVertexInputState = &vertexInput;
    info.pInputAssemblyState = &assembly;
    info.pViewportState = &viewport;
    info.pRasterizationState = &raster;
    info.pMultisampleState = &multisample;
    info.pDepthStencilState = &depth;
    info.pColorBlendState = &blend;
    info.pDynamicState = &dynamic;
    info.layout = layout_;
    info.renderPass = renderPass_;
    VkPipeline pipeline;
    check(vkCreateGraphicsPipelines(device_, VK_NULL_HANDLE, 1, &info, nullptr, &pipeline), "vkCreateGraphicsPipelines");
    vkDestroyShaderModule(device_, vert, nullptr);
    vkDestroyShaderModule(device_, frag, nullptr);
    return pipeline;
}

// === Drawing

void Renderer::drawMesh(VkCommandBuffer cmd, VkPipeline pipeline, const GpuMesh& mesh, const PushConstants& constants) {
    if (mesh.indexCount == 0) return;
    vkCmdBindPipeline(cmd, VK_PIPELINE_BIND_POINT_GRAPHICS, pipeline);
    vkCmdPushConstants(cmd, layout_, VK_SHADER_STAGE_VERTEX_BIT | VK_SHADER_STAGE_FRAGMENT_BIT, 0, sizeof(constants), &constants);
    const VkDeviceSize offset = 0;
    const VkBuffer vertices = mesh.external ? mesh.external : mesh.vertices.buffer;
    vkCmdBindVertexBuffers(cmd, 0, 1, &vertices, &offset);
    vkCmdBindIndexBuffer(cmd, mesh.indices.buffer, 0, VK_INDEX_TYPE_UINT32);
    vkCmdDrawIndexed(cmd, mesh.indexCount, 1, 0, 0, 0);
}

void Renderer::record(VkCommandBuffer cmd, const Scene& scene, const DrawSettings& settings) {
    VkClearValue clears[3]{};
    clears[0].color = {{settings.background[0], settings.background[1], settings.background[2], 1.0f}};
    clears[1].depthStencil = {1.0f, 0};
    clears[2] = clears[0];
    VkRenderPassBeginInfo begin{VK_STRUCTURE_TYPE_RENDER_PASS_BEGIN_INFO};
    begin.renderPass = renderPass_;
    begin.framebuffer = framebuffer_;
    begin.renderArea = {{0, 0}, {width_, height_}};
    begin.clearValueCount = samples_ != VK_SAMPLE_COUNT_1_BIT ? 3 : 2;
    begin.pClearValues = clears;
    vkCmdBeginRenderPass(cmd, &begin, VK_SUBPASS_CONTENTS_INLINE);

    const bool compare = settings.compare && scene.hasSurface(Surface::Gregory);
    const int views = compare ? 2 : 1;
    const std::uint32_t viewWidth = width_ / static_cast<std::uint32_t>(views);
    for (int view = 0; view < views; ++view) {
        const std::uint32_t x0 = viewWidth * static_cast<std::uint32_t>(view);
        const std::uint32_t w = view + 1 == views ? width_ - x0 : viewWidth - 2;  // a 2-pixel gap between halves
        // Negative height: y up in clip space, as in OpenGL.
        VkViewport viewport{static_cast<float>(x0), static_cast<float>(height_), static_cast<float>(w),
                            -static_cast<float>(height_), 0.0f, 1.0f};
        VkRect2D scissor{{static_cast<std::int32_t>(x0), 0}, {w, height_}};
        vkCmdSetViewport(cmd, 0, 1, &viewport);
        vkCmdSetScissor(cmd, 0, 1, &scissor);

        PushConstants constants{};
        const Eigen::Matrix4f viewProjection =
            settings.camera.viewProjection(static_cast<double>(w) / height_, scene.radius() + (settings.camera.target - scene.center()).norm());
        std::memcpy(constants.viewProjection, viewProjection.data(), sizeof(constants.viewProjection));  // column-major
        const Eigen::Vector3d eye = settings.camera.eye();
        for (int c = 0; c < 3; ++c) constants.eyeMode[c] = static_cast<float>(eye[c]);
        constants.eyeMode[3] = static_cast<float>(static_cast<int>(settings.shading));
        constants.params[0] = static_cast<float>(settings.range);
        constants.params[1] = static_cast<float>(settings.stripes);
        constants.params[2] = static_cast<float>(settings.isophoteBands);
        constants.params[3] = settings.patchEdges ? 1.0f : 0.0f;
        const Eigen::Vector3d direction = settings.stripeDirection.normalized();
        for (int c = 0; c < 3; ++c) constants.direction[c] = static_cast<float>(direction[c]);

        const Surface surface = compare ? (view == 0 ? Surface::G2 : Surface::Gregory) : settings.surface;
        drawMesh(cmd, surfacePipeline_, meshes_[surface == Surface::G2 ? SlotG2 : SlotGregory], constants);
        constants.eyeMode[3] = 7;  // MODE_FLAT
        constants.params[3] = 0;
        if (settings.cage) {
            constants.colour[0] = 0.1f, constants.colour[1] = 0.9f, constants.colour[2] = 0.9f;
            drawMesh(cmd, linePipeline_, meshes_[SlotCage], constants);
        }
        if (settings.markers) {
            constants.colour[0] = 1.0f, constants.colour[1] = 0.1f, constants.colour[2] = 0.8f;
            drawMesh(cmd, surfacePipeline_, meshes_[SlotMarkers], constants);
        }
        if (settings.legend && isCurvatureMap(settings.shading)) {
            constants.eyeMode[3] = 8;  // MODE_LEGEND
            drawMesh(cmd, overlayPipeline_, meshes_[SlotLegend], constants);
            constants.colour[0] = constants.colour[1] = constants.colour[2] = 0.02f;
            constants.eyeMode[3] = 9;  // MODE_LEGEND_LINES
            drawMesh(cmd, overlayLinePipeline_, meshes_[SlotLegendLines], constants);
            // The numeric range beside the bar, light on the background.
            char key[64];
            std::snprintf(key, sizeof key, "%.3g %u %u", settings.range, w, height_);
            GpuMesh& text = meshes_[view == 0 ? SlotLegendText0 : SlotLegendText1];
            if (legendTextKey_[view] != key) {
                uploadMesh(text, legendText(settings.range, w, height_));
                legendTextKey_[view] = key;
            }
            constants.colour[0] = constants.colour[1] = constants.colour[2] = 0.92f;
            drawMesh(cmd, overlayPipeline_, text, constants);
        }
    }
    vkCmdEndRenderPass(cmd);
}

VkCommandBuffer Renderer::beginOneShot() {
    VkCommandBufferAllocateInfo info{VK_STRUCTURE_TYPE_COMMAND_BUFFER_ALLOCATE_INFO};
    info.commandPool = pool_;
    info.level = VK_COMMAND_BUFFER_LEVEL_PRIMARY;
    info.commandBufferCount = 1;
    VkCommandBuffer cmd;
    check(vkAllocateCommandBuffers(device_, &info, &cmd), "vkAllocateCommandBuffers");
    VkCommandBufferBeginInfo begin{VK_STRUCTURE_TYPE_COMMAND_BUFFER_BEGIN_INFO};
    begin.flags = VK_COMMAND_BUFFER_USAGE_ONE_TIME_SUBMIT_BIT;
    check(vkBeginCommandBuffer(cmd, &begin), "vkBeginCommandBuffer");
    return cmd;
}

void Renderer::endOneShot(VkCommandBuffer cmd) {
    check(vkEndCommandBuffer(cmd), "vkEndCommandBuffer");
    VkSubmitInfo submit{VK_STRUCTURE_TYPE_SUBMIT_INFO};
    submit.commandBufferCount = 1;
    submit.pCommandBuffers = &cmd;
    check(vkResetFences(device_, 1, &fence_), "vkResetFences");
    check(vkQueueSubmit(queue_, 1, &submit, fence_), "vkQueueSubmit");
    check(vkWaitForFences(device_, 1, &fence_, VK_TRUE, UINT64_MAX), "vkWaitForFences");
    vkFreeCommandBuffers(device_, pool_, 1, &cmd);
}

void Renderer::renderAndWait(const Scene& scene, const DrawSettings& settings) {
    VkCommandBuffer cmd = beginOneShot();
    record(cmd, scene, settings);
    endOneShot(cmd);
}

std::vector<std::uint8_t> Renderer::renderToPixels(const Scene& scene, const DrawSettings& settings) {
    const VkDeviceSize bytes = static_cast<VkDeviceSize>(width_) * height_ * 4;
    ensureBuffer(readback_, bytes, VK_BUFFER_USAGE_TRANSFER_DST_BIT);
    VkCommandBuffer cmd = beginOneShot();
    record(cmd, scene, settings);
    VkBufferImageCopy region{};
    region.imageSubresource = {VK_IMAGE_ASPECT_COLOR_BIT, 0, 0, 1};
    region.imageExtent = {width_, height_, 1};
    vkCmdCopyImageToBuffer(cmd, outputImage(), VK_IMAGE_LAYOUT_TRANSFER_SRC_OPTIMAL, readback_.buffer, 1, &region);
    VkMemoryBarrier barrier{VK_STRUCTURE_TYPE_MEMORY_BARRIER};
    barrier.srcAccessMask = VK_ACCESS_TRANSFER_WRITE_BIT;
    barrier.dstAccessMask = VK_ACCESS_HOST_READ_BIT;
    vkCmdPipelineBarrier(cmd, VK_PIPELINE_STAGE_TRANSFER_BIT, VK_PIPELINE_STAGE_HOST_BIT, 0, 1, &barrier, 0, nullptr, 0, nullptr);
    endOneShot(cmd);
    std::vector<std::uint8_t> pixels(bytes);
    std::memcpy(pixels.data(), readback_.mapped, bytes);
    return pixels;
}

}  // namespace osdg2::viewer
