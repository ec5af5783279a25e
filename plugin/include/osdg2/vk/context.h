// A small Vulkan compute context: the loader opened at run time (no link-time
// dependency, so a machine without libvulkan gets an error instead of a
// failed start), one instance, one physical device, one compute queue, and
// the storage buffers and compute pipelines the evaluator dispatches; or the
// same over a device an application created (Context::adopt: the viewer's
// renderer, so that compute writes the buffers it draws). Synchronous: a
// batch of dispatches is submitted and waited for.
// Thread safety: none within a context. A Context and the evaluators on it
// share one queue and command pool: use them from one thread at a time (or
// lock around them); separate contexts are independent.
#pragma once

#define VK_NO_PROTOTYPES
#include <vulkan/vulkan.h>

#include <cstddef>
#include <cstdint>
#include <map>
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

// === Device selection, shared by Context::create and applications that
// create their own device (the viewer), so that both pick the same one.

struct DeviceCandidate {
    std::string name;
    VkPhysicalDeviceType type = VK_PHYSICAL_DEVICE_TYPE_OTHER;
    bool usable = false;  // has the queue the caller needs
};
// The index of the device to use among `devices` (in
// vkEnumeratePhysicalDevices order): the OSDG2_VK_DEVICE environment variable
// when set (an index, or a case-insensitive substring of the name), else the
// first discrete GPU, else integrated, virtual, CPU (lavapipe), other; only
// usable devices. Throws Unavailable (naming OSDG2_VK_DEVICE when it matches
// no usable device) when there is none. `what` names the queue in the
// message ("compute", "graphics and compute").
int selectDevice(const std::vector<DeviceCandidate>& devices, const char* what);

struct Functions;  // the loaded entry points (context.cpp)
class Context;

// A buffer in host-visible, coherent memory (device-local too where the
// device offers such memory), mapped for its whole life. Usable as a storage
// buffer and as a uniform texel buffer (shaders read tables through texel
// fetches, which llvmpipe gathers several times faster than storage buffer
// loads), and with `extraUsage` (vertex, index buffer) by an application
// sharing the device.
class Buffer {
public:
    Buffer(std::shared_ptr<Context> context, std::size_t bytes, VkBufferUsageFlags extraUsage = 0);
    ~Buffer();
    Buffer(const Buffer&) = delete;
    Buffer& operator=(const Buffer&) = delete;

    std::size_t size() const { return bytes_; }
    void* data() const { return mapped_; }
    VkBuffer handle() const { return buffer_; }
    // Copies `bytes` bytes in or out, from the start of the buffer.
    void upload(const void* source, std::size_t bytes);
    void download(void* target, std::size_t bytes) const;
    // A texel view of the whole buffer in `format` (made once per format).
    // Throws Error when it would hold more than the device's
    // maxTexelBufferElements texels.
    VkBufferView view(VkFormat format) const;

private:
    std::shared_ptr<Context> context_;
    std::size_t bytes_ = 0;
    VkBuffer buffer_ = VK_NULL_HANDLE;
    VkDeviceMemory memory_ = VK_NULL_HANDLE;
    void* mapped_ = nullptr;
    mutable std::map<VkFormat, VkBufferView> views_;
};

// What a shader binding receives: a storage buffer (read or written), or a
// uniform texel buffer (read with texelFetch) in `format`.
// A storage binding may be a range of its buffer (offset a multiple of
// Context::minStorageBufferOffsetAlignment; bytes 0: to the end).
struct Binding {
    const Buffer* buffer = nullptr;
    VkFormat texelFormat = VK_FORMAT_UNDEFINED;  // VK_FORMAT_UNDEFINED: storage buffer
    std::size_t offset = 0, bytes = 0;
    static Binding storage(const Buffer& buffer, std::size_t offset = 0, std::size_t bytes = 0) {
        return {&buffer, VK_FORMAT_UNDEFINED, offset, bytes};
    }
    static Binding texels(const Buffer& buffer, VkFormat format) { return {&buffer, format, 0, 0}; }
};

// A compute pipeline over a fixed list of bindings (storage or texel
// buffers, bindings 0..n-1), up to 64 bytes of push constants, and 32-bit
// specialization constants (constant_id 0..k-1, given in order; the shaders
// take their local size from constant 0).
class Pipeline {
public:
    enum class Kind { Storage, Texel };
    Pipeline(std::shared_ptr<Context> context, const std::uint32_t* spirv, std::size_t spirvBytes,
             std::vector<Kind> bindings, std::vector<std::int32_t> specialization = {});
    // `numBindings` storage buffers, no specialization (the export's shaders).
    Pipeline(std::shared_ptr<Context> context, const std::uint32_t* spirv, std::size_t spirvBytes, int numBindings);
    ~Pipeline();
    Pipeline(const Pipeline&) = delete;
    Pipeline& operator=(const Pipeline&) = delete;

    const std::vector<Kind>& bindings() const { return kinds_; }

    // For shaders with a local size of 64 over storage buffers: one
    // invocation per item (count items, in rows of workgroups); push
    // constants {count, rowLength, extra...}, rowLength the invocations per
    // row of the dispatch grid. A batch of its own, submitted and waited
    // for; returns the seconds from submit to finish.
    double dispatch(const std::vector<const Buffer*>& buffers, int count, const std::vector<std::int32_t>& extra = {});

private:
    friend class Batch;
    std::shared_ptr<Context> context_;
    std::vector<Kind> kinds_;
    VkShaderModule module_ = VK_NULL_HANDLE;
    VkDescriptorSetLayout setLayout_ = VK_NULL_HANDLE;
    VkPipelineLayout layout_ = VK_NULL_HANDLE;
    VkPipeline pipeline_ = VK_NULL_HANDLE;
};

constexpr int kMaxPushWords = 16;
// Dispatches per batch (descriptor sets of one batch come from one pool).
constexpr int kMaxBatchDispatches = 256;

// Dispatches recorded into the context's command buffer, submitted together
// (one submit and one wait for the whole batch), with a barrier after each
// dispatch so that the next one and the host see its writes. One batch at a
// time per context.
class Batch {
public:
    explicit Batch(Context& context);
    ~Batch();
    Batch(const Batch&) = delete;
    Batch& operator=(const Batch&) = delete;

    // `groups` workgroups (laid out in rows of at most 65535; the shader
    // numbers them gl_WorkGroupID.x + gl_WorkGroupID.y * gl_NumWorkGroups.x
    // and skips those at or past `groups`, which the dispatch passes as its
    // first push constant word, before `push`). bindings match the
    // pipeline's, in order.
    void dispatch(const Pipeline& pipeline, const std::vector<Binding>& bindings, std::int64_t groups,
                  const std::vector<std::int32_t>& push = {});
    // Submits and waits; returns the seconds from submit to completion.
    double submit();

private:
    friend class Pipeline;
    // Records one dispatch of groupsX x rows workgroups with these push words.
    void record(const Pipeline& pipeline, const std::vector<Binding>& bindings, std::int64_t groupsX, std::int64_t rows,
                const std::int32_t (&words)[kMaxPushWords]);
    Context& context_;
    bool recording_ = false;
    int sets_ = 0;
};

// A device created by an application (it keeps owning it): the instance,
// physical device, device and a queue of a family with compute (and
// whatever else the application needs), the loader entry point it uses, and
// whether it enabled shaderFloat64.
struct ExternalDevice {
    PFN_vkGetInstanceProcAddr getInstanceProcAddr = nullptr;
    VkInstance instance = VK_NULL_HANDLE;
    VkPhysicalDevice physicalDevice = VK_NULL_HANDLE;
    VkDevice device = VK_NULL_HANDLE;
    std::uint32_t queueFamily = 0;
    VkQueue queue = VK_NULL_HANDLE;
    bool float64Enabled = false;
};

class Context : public std::enable_shared_from_this<Context> {
public:
    // Opens the loader and picks a device with a compute queue by
    // selectDevice (OSDG2_VK_DEVICE when set). Debug builds (no NDEBUG)
    // enable VK_LAYER_KHRONOS_validation when it is installed. Throws
    // Unavailable when there is no loader or device, Error for other failures.
    static std::shared_ptr<Context> create();
    // Compute on an application's device: its queue is shared (the caller
    // does not submit to it from another thread while a batch runs); the
    // device outlives the context. Throws Error when an entry point is missing.
    static std::shared_ptr<Context> adopt(const ExternalDevice& device);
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
    std::size_t minStorageBufferOffsetAlignment() const {
        return static_cast<std::size_t>(properties_.limits.minStorageBufferOffsetAlignment);
    }
    // Largest texel buffer view (texels).
    std::size_t maxTexelBufferElements() const { return properties_.limits.maxTexelBufferElements; }
    // Invocations the device runs in lockstep (VkPhysicalDeviceSubgroupProperties).
    int subgroupSize() const { return subgroupSize_; }
    // One-line summary: name, type, API version, shaderFloat64, validation.
    std::string describe() const;

private:
    friend class Buffer;
    friend class Pipeline;
    friend class Batch;
    Context() = default;
    void loadDeviceFunctions();
    void readProperties();
    void createCommandObjects();
    std::uint32_t memoryTypeFor(std::uint32_t typeBits) const;

    void* library_ = nullptr;
    bool owned_ = true;  // false: adopted, the application destroys device and instance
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
    VkDescriptorPool descriptorPool_ = VK_NULL_HANDLE;
    std::string deviceName_;
    std::size_t maxStorageBufferRange_ = 0;
    int subgroupSize_ = 1;
    bool validation_ = false;
    bool float64_ = false;
};

}  // namespace osdg2::vk
