// A small Vulkan compute context: the loader opened at run time (no link-time
// dependency, so a machine without libvulkan gets an error instead of a
// failed start), one instance, one physical device, one compute queue, and
// the storage buffers and compute pipelines the evaluator dispatches.
// Synchronous: every dispatch is submitted and waited for.
// Thread safety: none within a context. A Context and the VkEvaluators on it
// share one queue and command pool: use them from one thread at a time (or
// lock around them); separate contexts are independent.
#pragma once

#define VK_NO_PROTOTYPES
#include <vulkan/vulkan.h>

#include <cstddef>
#include <cstdint>
#include <memory>
#include <stdexcept>
#include <string>
#include <vector>

namespace osdg2::vk {

// No Vulkan at all: no loader library, no instance, no physical device with
// a compute queue. The message is one line saying what is missing. The
// command line exits 3 on it.
class Unavailable : public std::runtime_error {
public:
    using std::runtime_error::runtime_error;
};

// Any other Vulkan failure (out of memory, a buffer over the device's storage
// buffer range, ...): "vulkan: <call> failed (<VkResult>)" and the like.
class Error : public std::runtime_error {
public:
    using std::runtime_error::runtime_error;
};

struct Functions;  // the loaded entry points (context.cpp)
class Context;

// A storage buffer in host-visible, coherent memory (device-local too where
// the device offers such memory), mapped for its whole life.
class Buffer {
public:
    Buffer(std::shared_ptr<Context> context, std::size_t bytes);
    ~Buffer();
    Buffer(const Buffer&) = delete;
    Buffer& operator=(const Buffer&) = delete;

    std::size_t size() const { return bytes_; }
    void* data() const { return mapped_; }
    VkBuffer handle() const { return buffer_; }
    // Copies `bytes` bytes in or out, from the start of the buffer.
    void upload(const void* source, std::size_t bytes);
    void download(void* target, std::size_t bytes) const;

private:
    std::shared_ptr<Context> context_;
    std::size_t bytes_ = 0;
    VkBuffer buffer_ = VK_NULL_HANDLE;
    VkDeviceMemory memory_ = VK_NULL_HANDLE;
    void* mapped_ = nullptr;
};

// A compute pipeline over `numBindings` storage buffers (bindings 0..n-1) and
// up to 32 bytes of push constants; its local size is 64 in x.
class Pipeline {
public:
    Pipeline(std::shared_ptr<Context> context, const std::uint32_t* spirv, std::size_t spirvBytes, int numBindings);
    ~Pipeline();
    Pipeline(const Pipeline&) = delete;
    Pipeline& operator=(const Pipeline&) = delete;

    // Runs one invocation per item (count items, 64 per workgroup, rows of at
    // most 65535 workgroups); push constants are {count, rowLength, extra...}
    // where rowLength is the number of invocations per row of the dispatch
    // grid. Waits for completion; returns the seconds from submit to finish.
    double dispatch(const std::vector<const Buffer*>& buffers, int count, const std::vector<std::int32_t>& extra = {});

private:
    std::shared_ptr<Context> context_;
    int numBindings_;
    VkShaderModule module_ = VK_NULL_HANDLE;
    VkDescriptorSetLayout setLayout_ = VK_NULL_HANDLE;
    VkPipelineLayout layout_ = VK_NULL_HANDLE;
    VkPipeline pipeline_ = VK_NULL_HANDLE;
    VkDescriptorPool pool_ = VK_NULL_HANDLE;
    VkDescriptorSet set_ = VK_NULL_HANDLE;
};

class Context : public std::enable_shared_from_this<Context> {
public:
    // Opens the loader and picks a device: the OSDG2_VK_DEVICE environment
    // variable when set (an index into the physical devices, or a substring
    // of the device name, case-insensitive), else the first discrete GPU, else
    // an integrated GPU, else any device with a compute queue (lavapipe).
    // Debug builds (no NDEBUG) enable VK_LAYER_KHRONOS_validation when it is
    // installed. Throws Unavailable when there is no loader or device, Error
    // for other failures.
    static std::shared_ptr<Context> create();
    ~Context();
    Context(const Context&) = delete;
    Context& operator=(const Context&) = delete;

    const std::string& deviceName() const { return deviceName_; }
    // "discrete GPU", "integrated GPU", "CPU", ...
    const char* deviceType() const;
    bool validationEnabled() const { return validation_; }
    // Whether shaders may use double (shaderFloat64, enabled when supported).
    bool supportsFloat64() const { return float64_; }
    // Largest storage buffer binding the device allows (bytes).
    std::size_t maxStorageBufferRange() const { return maxStorageBufferRange_; }
    // One-line summary: name, type, API version, shaderFloat64, validation.
    std::string describe() const;

private:
    friend class Buffer;
    friend class Pipeline;
    Context() = default;
    std::uint32_t memoryTypeFor(std::uint32_t typeBits) const;

    void* library_ = nullptr;
    std::unique_ptr<Functions> functions_;
    VkInstance instance_ = VK_NULL_HANDLE;
    VkPhysicalDevice physical_ = VK_NULL_HANDLE;
    VkPhysicalDeviceProperties properties_{};
    VkPhysicalDeviceMemoryProperties memory_{};
    VkDevice device_ = VK_NULL_HANDLE;
    VkQueue queue_ = VK_NULL_HANDLE;
    std::uint32_t queueFamily_ = 0;
    VkCommandPool commandPool_ = VK_NULL_HANDLE;
    VkCommandBuffer commandBuffer_ = VK_NULL_HANDLE;
    VkFence fence_ = VK_NULL_HANDLE;
    std::string deviceName_;
    std::size_t maxStorageBufferRange_ = 0;
    bool validation_ = false;
    bool float64_ = false;
};

}  // namespace osdg2::vk
