// The Vulkan context: loader opened with dlopen, entry points fetched through
// vkGetInstanceProcAddr / vkGetDeviceProcAddr, synchronous compute dispatch.
#include "osdg2/vk/context.h"

#include <dlfcn.h>

#include <algorithm>
#include <cctype>
#include <chrono>
#include <cstdlib>
#include <cstring>

namespace osdg2::vk {

#define OSDG2_VK_INSTANCE_FUNCTIONS(X)          \
    X(vkDestroyInstance)                         \
    X(vkEnumeratePhysicalDevices)                \
    X(vkGetPhysicalDeviceProperties)             \
    X(vkGetPhysicalDeviceQueueFamilyProperties)  \
    X(vkGetPhysicalDeviceMemoryProperties)       \
    X(vkGetPhysicalDeviceFeatures)               \
    X(vkGetPhysicalDeviceProperties2)            \
    X(vkCreateDevice)                            \
    X(vkGetDeviceProcAddr)

#define OSDG2_VK_DEVICE_FUNCTIONS(X) \
    X(vkDestroyDevice)               \
    X(vkGetDeviceQueue)              \
    X(vkCreateBuffer)                \
    X(vkDestroyBuffer)               \
    X(vkCreateBufferView)            \
    X(vkDestroyBufferView)           \
    X(vkGetBufferMemoryRequirements) \
    X(vkAllocateMemory)              \
    X(vkFreeMemory)                  \
    X(vkBindBufferMemory)            \
    X(vkMapMemory)                   \
    X(vkUnmapMemory)                 \
    X(vkCreateShaderModule)          \
    X(vkDestroyShaderModule)         \
    X(vkCreateDescriptorSetLayout)   \
    X(vkDestroyDescriptorSetLayout)  \
    X(vkCreatePipelineLayout)        \
    X(vkDestroyPipelineLayout)       \
    X(vkCreateComputePipelines)      \
    X(vkDestroyPipeline)             \
    X(vkCreateDescriptorPool)        \
    X(vkDestroyDescriptorPool)       \
    X(vkResetDescriptorPool)         \
    X(vkAllocateDescriptorSets)      \
    X(vkUpdateDescriptorSets)        \
    X(vkCreateCommandPool)           \
    X(vkDestroyCommandPool)          \
    X(vkAllocateCommandBuffers)      \
    X(vkResetCommandBuffer)          \
    X(vkBeginCommandBuffer)          \
    X(vkEndCommandBuffer)            \
    X(vkCmdBindPipeline)             \
    X(vkCmdBindDescriptorSets)       \
    X(vkCmdPushConstants)            \
    X(vkCmdDispatch)                 \
    X(vkCmdPipelineBarrier)          \
    X(vkQueueSubmit)                 \
    X(vkCreateFence)                 \
    X(vkDestroyFence)                \
    X(vkWaitForFences)               \
    X(vkResetFences)

struct Functions {
    PFN_vkGetInstanceProcAddr vkGetInstanceProcAddr = nullptr;
    PFN_vkCreateInstance vkCreateInstance = nullptr;
    PFN_vkEnumerateInstanceLayerProperties vkEnumerateInstanceLayerProperties = nullptr;
#define OSDG2_VK_DECLARE(name) PFN_##name name = nullptr;
    OSDG2_VK_INSTANCE_FUNCTIONS(OSDG2_VK_DECLARE)
    OSDG2_VK_DEVICE_FUNCTIONS(OSDG2_VK_DECLARE)
#undef OSDG2_VK_DECLARE
};

namespace {

const char* resultName(VkResult result) {
    switch (result) {
        case VK_SUCCESS: return "VK_SUCCESS";
        case VK_ERROR_OUT_OF_HOST_MEMORY: return "VK_ERROR_OUT_OF_HOST_MEMORY";
        case VK_ERROR_OUT_OF_DEVICE_MEMORY: return "VK_ERROR_OUT_OF_DEVICE_MEMORY";
        case VK_ERROR_INITIALIZATION_FAILED: return "VK_ERROR_INITIALIZATION_FAILED";
        case VK_ERROR_DEVICE_LOST: return "VK_ERROR_DEVICE_LOST";
        case VK_ERROR_LAYER_NOT_PRESENT: return "VK_ERROR_LAYER_NOT_PRESENT";
        case VK_ERROR_EXTENSION_NOT_PRESENT: return "VK_ERROR_EXTENSION_NOT_PRESENT";
        case VK_ERROR_INCOMPATIBLE_DRIVER: return "VK_ERROR_INCOMPATIBLE_DRIVER";
        case VK_TIMEOUT: return "VK_TIMEOUT";
        default: return "VkResult error";
    }
}

void check(VkResult result, const char* call) {
    if (result != VK_SUCCESS)
        throw Error(std::string("vulkan: ") + call + " failed (" + resultName(result) + " " +
                    std::to_string(static_cast<int>(result)) + ")");
}

std::string lower(std::string text) {
    std::transform(text.begin(), text.end(), text.begin(), [](unsigned char c) { return std::tolower(c); });
    return text;
}

int typeRank(VkPhysicalDeviceType type) {
    switch (type) {
        case VK_PHYSICAL_DEVICE_TYPE_DISCRETE_GPU: return 0;
        case VK_PHYSICAL_DEVICE_TYPE_INTEGRATED_GPU: return 1;
        case VK_PHYSICAL_DEVICE_TYPE_VIRTUAL_GPU: return 2;
        case VK_PHYSICAL_DEVICE_TYPE_CPU: return 3;
        default: return 4;
    }
}

// The first queue family with compute, or -1.
int computeQueueFamily(const Functions& vk, VkPhysicalDevice device) {
    std::uint32_t count = 0;
    vk.vkGetPhysicalDeviceQueueFamilyProperties(device, &count, nullptr);
    std::vector<VkQueueFamilyProperties> families(count);
    vk.vkGetPhysicalDeviceQueueFamilyProperties(device, &count, families.data());
    for (std::uint32_t f = 0; f < count; ++f)
        if (families[f].queueFlags & VK_QUEUE_COMPUTE_BIT) return static_cast<int>(f);
    return -1;
}

}  // namespace

// === Device selection

int selectDevice(const std::vector<DeviceCandidate>& devices, const char* what) {
    const char* wanted = std::getenv("OSDG2_VK_DEVICE");
    if (wanted && *wanted) {
        const std::string text = wanted;
        const bool isIndex = std::all_of(text.begin(), text.end(), [](unsigned char ch) { return std::isdigit(ch); });
        for (std::size_t d = 0; d < devices.size(); ++d) {
            const bool match = isIndex ? std::to_string(d) == text
                                       : lower(devices[d].name).find(lower(text)) != std::string::npos;
            if (match && devices[d].usable) return static_cast<int>(d);
        }
        throw Unavailable("vulkan: OSDG2_VK_DEVICE=" + text + " matches no device with a " + what + " queue (" +
                          std::to_string(devices.size()) + " devices)");
    }
    int chosen = -1, bestRank = 1 << 30;
    for (std::size_t d = 0; d < devices.size(); ++d)
        if (devices[d].usable && typeRank(devices[d].type) < bestRank) {
            bestRank = typeRank(devices[d].type);
            chosen = static_cast<int>(d);
        }
    if (chosen < 0) throw Unavailable(std::string("vulkan: no Vulkan device with a ") + what + " queue");
    return chosen;
}

// === Context

std::shared_ptr<Context> Context::create() {
    std::shared_ptr<Context> context(new Context());
    Context& c = *context;
    c.library_ = dlopen("libvulkan.so.1", RTLD_NOW | RTLD_LOCAL);
    if (!c.library_) c.library_ = dlopen("libvulkan.so", RTLD_NOW | RTLD_LOCAL);
    if (!c.library_)
        throw Unavailable("vulkan: no Vulkan loader (libvulkan.so.1 not found; install libvulkan1 and a driver, "
                          "e.g. mesa-vulkan-drivers)");
    c.functions_ = std::make_unique<Functions>();
    Functions& vk = *c.functions_;
    vk.vkGetInstanceProcAddr = reinterpret_cast<PFN_vkGetInstanceProcAddr>(dlsym(c.library_, "vkGetInstanceProcAddr"));
    if (!vk.vkGetInstanceProcAddr) throw Unavailable("vulkan: the loader has no vkGetInstanceProcAddr");
    vk.vkCreateInstance =
        reinterpret_cast<PFN_vkCreateInstance>(vk.vkGetInstanceProcAddr(VK_NULL_HANDLE, "vkCreateInstance"));
    vk.vkEnumerateInstanceLayerProperties = reinterpret_cast<PFN_vkEnumerateInstanceLayerProperties>(
        vk.vkGetInstanceProcAddr(VK_NULL_HANDLE, "vkEnumerateInstanceLayerProperties"));
    if (!vk.vkCreateInstance || !vk.vkEnumerateInstanceLayerProperties)
        throw Unavailable("vulkan: the loader lacks vkCreateInstance");

    std::vector<const char*> layers;
#ifndef NDEBUG
    {
        std::uint32_t count = 0;
        vk.vkEnumerateInstanceLayerProperties(&count, nullptr);
        std::vector<VkLayerProperties> available(count);
        vk.vkEnumerateInstanceLayerProperties(&count, available.data());
        for (const VkLayerProperties& layer : available)
            if (std::strcmp(layer.layerName, "VK_LAYER_KHRONOS_validation") == 0) layers.push_back("VK_LAYER_KHRONOS_validation");
        c.validation_ = !layers.empty();
    }
#endif
    VkApplicationInfo application{};
    application.sType = VK_STRUCTURE_TYPE_APPLICATION_INFO;
    application.pApplicationName = "osdg2";
    application.pEngineName = "osdg2";
    application.apiVersion = VK_API_VERSION_1_1;
    VkInstanceCreateInfo instanceInfo{};
    instanceInfo.sType = VK_STRUCTURE_TYPE_INSTANCE_CREATE_INFO;
    instanceInfo.pApplicationInfo = &application;
    instanceInfo.enabledLayerCount = static_cast<std::uint32_t>(layers.size());
    instanceInfo.ppEnabledLayerNames = layers.data();
    const VkResult created = vk.vkCreateInstance(&instanceInfo, nullptr, &c.instance_);
    if (created == VK_ERROR_INCOMPATIBLE_DRIVER || created == VK_ERROR_INITIALIZATION_FAILED)
        throw Unavailable(std::string("vulkan: no Vulkan driver (vkCreateInstance: ") + resultName(created) + ")");
    check(created, "vkCreateInstance");
#define OSDG2_VK_LOAD_INSTANCE(name)                                                                   \
    vk.name = reinterpret_cast<PFN_##name>(vk.vkGetInstanceProcAddr(c.instance_, #name));               \
    if (!vk.name) throw Error("vulkan: entry point " #name " missing");
    OSDG2_VK_INSTANCE_FUNCTIONS(OSDG2_VK_LOAD_INSTANCE)
#undef OSDG2_VK_LOAD_INSTANCE

    std::uint32_t count = 0;
    vk.vkEnumeratePhysicalDevices(c.instance_, &count, nullptr);
    std::vector<VkPhysicalDevice> devices(count);
    if (count) vk.vkEnumeratePhysicalDevices(c.instance_, &count, devices.data());
    devices.resize(count);
    if (devices.empty()) throw Unavailable("vulkan: no Vulkan device found (no driver reports a physical device)");
    std::vector<DeviceCandidate> candidates(devices.size());
    for (std::size_t d = 0; d < devices.size(); ++d) {
        VkPhysicalDeviceProperties properties;
        vk.vkGetPhysicalDeviceProperties(devices[d], &properties);
        candidates[d] = {properties.deviceName, properties.deviceType, computeQueueFamily(vk, devices[d]) >= 0};
    }
    c.physical_ = devices[selectDevice(candidates, "compute")];
    c.queueFamily_ = static_cast<std::uint32_t>(computeQueueFamily(vk, c.physical_));
    c.readProperties();

    const float priority = 1.0f;
    VkDeviceQueueCreateInfo queueInfo{};
    queueInfo.sType = VK_STRUCTURE_TYPE_DEVICE_QUEUE_CREATE_INFO;
    queueInfo.queueFamilyIndex = c.queueFamily_;
    queueInfo.queueCount = 1;
    queueInfo.pQueuePriorities = &priority;
    VkPhysicalDeviceFeatures supported{}, enabled{};
    vk.vkGetPhysicalDeviceFeatures(c.physical_, &supported);
    c.float64_ = supported.shaderFloat64 == VK_TRUE;
    enabled.shaderFloat64 = supported.shaderFloat64;
    VkDeviceCreateInfo deviceInfo{};
    deviceInfo.pEnabledFeatures = &enabled;
    deviceInfo.sType = VK_STRUCTURE_TYPE_DEVICE_CREATE_INFO;
    deviceInfo.queueCreateInfoCount = 1;
    deviceInfo.pQueueCreateInfos = &queueInfo;
    check(vk.vkCreateDevice(c.physical_, &deviceInfo, nullptr, &c.device_), "vkCreateDevice");
    c.loadDeviceFunctions();
    vk.vkGetDeviceQueue(c.device_, c.queueFamily_, 0, &c.queue_);
    c.createCommandObjects();
    return context;
}

std::shared_ptr<Context> Context::adopt(const ExternalDevice& device) {
    if (!device.getInstanceProcAddr || !device.instance || !device.physicalDevice || !device.device || !device.queue)
        throw Error("vulkan: Context::adopt needs the loader entry point, instance, physical device, device and queue");
    std::shared_ptr<Context> context(new Context());
    Context& c = *context;
    c.owned_ = false;
    c.functions_ = std::make_unique<Functions>();
    Functions& vk = *c.functions_;
    vk.vkGetInstanceProcAddr = device.getInstanceProcAddr;
    c.instance_ = device.instance;
#define OSDG2_VK_LOAD_INSTANCE(name)                                                                   \
    vk.name = reinterpret_cast<PFN_##name>(vk.vkGetInstanceProcAddr(c.instance_, #name));               \
    if (!vk.name) throw Error("vulkan: entry point " #name " missing");
    OSDG2_VK_INSTANCE_FUNCTIONS(OSDG2_VK_LOAD_INSTANCE)
#undef OSDG2_VK_LOAD_INSTANCE
    c.physical_ = device.physicalDevice;
    c.device_ = device.device;
    c.queue_ = device.queue;
    c.queueFamily_ = device.queueFamily;
    c.float64_ = device.float64Enabled;
    c.readProperties();
    c.loadDeviceFunctions();
    c.createCommandObjects();
    return context;
}

void Context::loadDeviceFunctions() {
    Functions& vk = *functions_;
#define OSDG2_VK_LOAD_DEVICE(name)                                                   \
    vk.name = reinterpret_cast<PFN_##name>(vk.vkGetDeviceProcAddr(device_, #name)); \
    if (!vk.name) throw Error("vulkan: entry point " #name " missing");
    OSDG2_VK_DEVICE_FUNCTIONS(OSDG2_VK_LOAD_DEVICE)
#undef OSDG2_VK_LOAD_DEVICE
}

void Context::readProperties() {
    const Functions& vk = *functions_;
    VkPhysicalDeviceSubgroupProperties subgroup{};
    subgroup.sType = VK_STRUCTURE_TYPE_PHYSICAL_DEVICE_SUBGROUP_PROPERTIES;
    VkPhysicalDeviceProperties2 properties{};
    properties.sType = VK_STRUCTURE_TYPE_PHYSICAL_DEVICE_PROPERTIES_2;
    properties.pNext = &subgroup;
    vk.vkGetPhysicalDeviceProperties2(physical_, &properties);
    properties_ = properties.properties;
    vk.vkGetPhysicalDeviceMemoryProperties(physical_, &memory_);
    deviceName_ = properties_.deviceName;
    maxStorageBufferRange_ = properties_.limits.maxStorageBufferRange;
    subgroupSize_ = std::max<int>(1, static_cast<int>(subgroup.subgroupSize));
}

void Context::createCommandObjects() {
    const Functions& vk = *functions_;
    VkCommandPoolCreateInfo poolInfo{};
    poolInfo.sType = VK_STRUCTURE_TYPE_COMMAND_POOL_CREATE_INFO;
    poolInfo.flags = VK_COMMAND_POOL_CREATE_RESET_COMMAND_BUFFER_BIT;
    poolInfo.queueFamilyIndex = queueFamily_;
    check(vk.vkCreateCommandPool(device_, &poolInfo, nullptr, &commandPool_), "vkCreateCommandPool");
    VkCommandBufferAllocateInfo allocateInfo{};
    allocateInfo.sType = VK_STRUCTURE_TYPE_COMMAND_BUFFER_ALLOCATE_INFO;
    allocateInfo.commandPool = commandPool_;
    allocateInfo.level = VK_COMMAND_BUFFER_LEVEL_PRIMARY;
    allocateInfo.commandBufferCount = 1;
    check(vk.vkAllocateCommandBuffers(device_, &allocateInfo, &commandBuffer_), "vkAllocateCommandBuffers");
    VkFenceCreateInfo fenceInfo{};
    fenceInfo.sType = VK_STRUCTURE_TYPE_FENCE_CREATE_INFO;
    check(vk.vkCreateFence(device_, &fenceInfo, nullptr, &fence_), "vkCreateFence");
    // The descriptor sets of one batch, reset when the next begins.
    const VkDescriptorPoolSize sizes[] = {{VK_DESCRIPTOR_TYPE_STORAGE_BUFFER, 8 * kMaxBatchDispatches},
                                          {VK_DESCRIPTOR_TYPE_UNIFORM_TEXEL_BUFFER, 16 * kMaxBatchDispatches}};
    VkDescriptorPoolCreateInfo descriptorInfo{};
    descriptorInfo.sType = VK_STRUCTURE_TYPE_DESCRIPTOR_POOL_CREATE_INFO;
    descriptorInfo.maxSets = kMaxBatchDispatches;
    descriptorInfo.poolSizeCount = 2;
    descriptorInfo.pPoolSizes = sizes;
    check(vk.vkCreateDescriptorPool(device_, &descriptorInfo, nullptr, &descriptorPool_), "vkCreateDescriptorPool");
}

Context::~Context() {
    if (functions_) {
        const Functions& vk = *functions_;
        if (device_) {
            if (descriptorPool_) vk.vkDestroyDescriptorPool(device_, descriptorPool_, nullptr);
            if (fence_) vk.vkDestroyFence(device_, fence_, nullptr);
            if (commandPool_) vk.vkDestroyCommandPool(device_, commandPool_, nullptr);
            if (owned_) vk.vkDestroyDevice(device_, nullptr);
        }
        if (owned_ && instance_ && vk.vkDestroyInstance) vk.vkDestroyInstance(instance_, nullptr);
    }
    if (library_) dlclose(library_);
}

const char* Context::deviceType() const {
    switch (properties_.deviceType) {
        case VK_PHYSICAL_DEVICE_TYPE_DISCRETE_GPU: return "discrete GPU";
        case VK_PHYSICAL_DEVICE_TYPE_INTEGRATED_GPU: return "integrated GPU";
        case VK_PHYSICAL_DEVICE_TYPE_VIRTUAL_GPU: return "virtual GPU";
        case VK_PHYSICAL_DEVICE_TYPE_CPU: return "CPU";
        default: return "other";
    }
}

std::string Context::describe() const {
    const std::uint32_t v = properties_.apiVersion;
    return deviceName_ + " (" + deviceType() + ", Vulkan " + std::to_string(VK_API_VERSION_MAJOR(v)) + "." +
           std::to_string(VK_API_VERSION_MINOR(v)) + "." + std::to_string(VK_API_VERSION_PATCH(v)) +
           ", subgroup " + std::to_string(subgroupSize_) + (float64_ ? ", shaderFloat64" : "") +
           (validation_ ? ", validation on)" : ")");
}

std::uint32_t Context::memoryTypeFor(std::uint32_t typeBits) const {
    const VkMemoryPropertyFlags hostVisible = VK_MEMORY_PROPERTY_HOST_VISIBLE_BIT | VK_MEMORY_PROPERTY_HOST_COHERENT_BIT;
    // Device-local and mappable (resizable BAR, unified memory, lavapipe) first.
    for (const VkMemoryPropertyFlags wanted : {hostVisible | VK_MEMORY_PROPERTY_DEVICE_LOCAL_BIT, hostVisible})
        for (std::uint32_t t = 0; t < memory_.memoryTypeCount; ++t)
            if ((typeBits & (1u << t)) && (memory_.memoryTypes[t].propertyFlags & wanted) == wanted) return t;
    throw Error("vulkan: no host-visible coherent memory type for a storage buffer");
}

// === Buffer

Buffer::Buffer(std::shared_ptr<Context> context, std::size_t bytes, VkBufferUsageFlags extraUsage)
    : context_(std::move(context)), bytes_(std::max<std::size_t>(bytes, 16)) {
    const Functions& vk = *context_->functions_;
    VkBufferCreateInfo info{};
    info.sType = VK_STRUCTURE_TYPE_BUFFER_CREATE_INFO;
    info.size = bytes_;
    info.usage = VK_BUFFER_USAGE_STORAGE_BUFFER_BIT | VK_BUFFER_USAGE_UNIFORM_TEXEL_BUFFER_BIT | extraUsage;
    info.sharingMode = VK_SHARING_MODE_EXCLUSIVE;
    check(vk.vkCreateBuffer(context_->device_, &info, nullptr, &buffer_), "vkCreateBuffer");
    VkMemoryRequirements requirements;
    vk.vkGetBufferMemoryRequirements(context_->device_, buffer_, &requirements);
    VkMemoryAllocateInfo allocate{};
    allocate.sType = VK_STRUCTURE_TYPE_MEMORY_ALLOCATE_INFO;
    allocate.allocationSize = requirements.size;
    allocate.memoryTypeIndex = context_->memoryTypeFor(requirements.memoryTypeBits);
    const VkResult allocated = vk.vkAllocateMemory(context_->device_, &allocate, nullptr, &memory_);
    if (allocated != VK_SUCCESS) {
        vk.vkDestroyBuffer(context_->device_, buffer_, nullptr);
        buffer_ = VK_NULL_HANDLE;
        check(allocated, "vkAllocateMemory");
    }
    check(vk.vkBindBufferMemory(context_->device_, buffer_, memory_, 0), "vkBindBufferMemory");
    check(vk.vkMapMemory(context_->device_, memory_, 0, VK_WHOLE_SIZE, 0, &mapped_), "vkMapMemory");
}

Buffer::~Buffer() {
    const Functions& vk = *context_->functions_;
    for (const auto& [format, view] : views_) vk.vkDestroyBufferView(context_->device_, view, nullptr);
    if (mapped_) vk.vkUnmapMemory(context_->device_, memory_);
    if (buffer_) vk.vkDestroyBuffer(context_->device_, buffer_, nullptr);
    if (memory_) vk.vkFreeMemory(context_->device_, memory_, nullptr);
}

void Buffer::upload(const void* source, std::size_t bytes) {
    if (bytes > bytes_) throw Error("vulkan: upload larger than its buffer");
    if (bytes) std::memcpy(mapped_, source, bytes);
}

void Buffer::download(void* target, std::size_t bytes) const {
    if (bytes > bytes_) throw Error("vulkan: download larger than its buffer");
    if (bytes) std::memcpy(target, mapped_, bytes);
}

VkBufferView Buffer::view(VkFormat format) const {
    const auto found = views_.find(format);
    if (found != views_.end()) return found->second;
    std::size_t texelBytes = 16;
    switch (format) {
        case VK_FORMAT_R32_SFLOAT:
        case VK_FORMAT_R32_SINT:
        case VK_FORMAT_R32_UINT: texelBytes = 4; break;
        case VK_FORMAT_R32G32_SFLOAT:
        case VK_FORMAT_R32G32_SINT:
        case VK_FORMAT_R32G32_UINT: texelBytes = 8; break;
        default: break;
    }
    const std::size_t texels = bytes_ / texelBytes;
    if (texels > context_->maxTexelBufferElements())
        throw Error("vulkan: a table of " + std::to_string(texels) + " texels exceeds the device's maxTexelBufferElements (" +
                    std::to_string(context_->maxTexelBufferElements()) + ")");
    const Functions& vk = *context_->functions_;
    VkBufferViewCreateInfo info{};
    info.sType = VK_STRUCTURE_TYPE_BUFFER_VIEW_CREATE_INFO;
    info.buffer = buffer_;
    info.format = format;
    info.offset = 0;
    info.range = texels * texelBytes;
    VkBufferView view = VK_NULL_HANDLE;
    check(vk.vkCreateBufferView(context_->device_, &info, nullptr, &view), "vkCreateBufferView");
    views_.emplace(format, view);
    return view;
}

// === Pipeline

Pipeline::Pipeline(std::shared_ptr<Context> context, const std::uint32_t* spirv, std::size_t spirvBytes,
                   std::vector<Kind> bindings, std::vector<std::int32_t> specialization)
    : context_(std::move(context)), kinds_(std::move(bindings)) {
    const Functions& vk = *context_->functions_;
    const VkDevice device = context_->device_;
    VkShaderModuleCreateInfo moduleInfo{};
    moduleInfo.sType = VK_STRUCTURE_TYPE_SHADER_MODULE_CREATE_INFO;
    moduleInfo.codeSize = spirvBytes;
    moduleInfo.pCode = spirv;
    check(vk.vkCreateShaderModule(device, &moduleInfo, nullptr, &module_), "vkCreateShaderModule");

    std::vector<VkDescriptorSetLayoutBinding> layoutBindings(kinds_.size());
    for (std::size_t b = 0; b < kinds_.size(); ++b) {
        layoutBindings[b] = {};
        layoutBindings[b].binding = static_cast<std::uint32_t>(b);
        layoutBindings[b].descriptorType =
            kinds_[b] == Kind::Storage ? VK_DESCRIPTOR_TYPE_STORAGE_BUFFER : VK_DESCRIPTOR_TYPE_UNIFORM_TEXEL_BUFFER;
        layoutBindings[b].descriptorCount = 1;
        layoutBindings[b].stageFlags = VK_SHADER_STAGE_COMPUTE_BIT;
    }
    VkDescriptorSetLayoutCreateInfo setInfo{};
    setInfo.sType = VK_STRUCTURE_TYPE_DESCRIPTOR_SET_LAYOUT_CREATE_INFO;
    setInfo.bindingCount = static_cast<std::uint32_t>(layoutBindings.size());
    setInfo.pBindings = layoutBindings.data();
    check(vk.vkCreateDescriptorSetLayout(device, &setInfo, nullptr, &setLayout_), "vkCreateDescriptorSetLayout");

    VkPushConstantRange push{};
    push.stageFlags = VK_SHADER_STAGE_COMPUTE_BIT;
    push.size = 4 * kMaxPushWords;
    VkPipelineLayoutCreateInfo layoutInfo{};
    layoutInfo.sType = VK_STRUCTURE_TYPE_PIPELINE_LAYOUT_CREATE_INFO;
    layoutInfo.setLayoutCount = 1;
    layoutInfo.pSetLayouts = &setLayout_;
    layoutInfo.pushConstantRangeCount = 1;
    layoutInfo.pPushConstantRanges = &push;
    check(vk.vkCreatePipelineLayout(device, &layoutInfo, nullptr, &layout_), "vkCreatePipelineLayout");

    std::vector<VkSpecializationMapEntry> entries(specialization.size());
    for (std::size_t k = 0; k < specialization.size(); ++k)
        entries[k] = {static_cast<std::uint32_t>(k), static_cast<std::uint32_t>(4 * k), 4};
    VkSpecializationInfo specializationInfo{};
    specializationInfo.mapEntryCount = static_cast<std::uint32_t>(entries.size());
    specializationInfo.pMapEntries = entries.data();
    specializationInfo.dataSize = 4 * specialization.size();
    specializationInfo.pData = specialization.data();
    VkComputePipelineCreateInfo pipelineInfo{};
    pipelineInfo.sType = VK_STRUCTURE_TYPE_COMPUTE_PIPELINE_CREATE_INFO;
    pipelineInfo.stage.sType = VK_STRUCTURE_TYPE_PIPELINE_SHADER_STAGE_CREATE_INFO;
    pipelineInfo.stage.stage = VK_SHADER_STAGE_COMPUTE_BIT;
    pipelineInfo.stage.module = module_;
    pipelineInfo.stage.pName = "main";
    pipelineInfo.stage.pSpecializationInfo = specialization.empty() ? nullptr : &specializationInfo;
    pipelineInfo.layout = layout_;
    check(vk.vkCreateComputePipelines(device, VK_NULL_HANDLE, 1, &pipelineInfo, nullptr, &pipeline_),
          "vkCreateComputePipelines");
}

namespace {
std::vector<Pipeline::Kind> storageBindings(int count) {
    if (count < 0) throw Error("vulkan: a pipeline with a negative number of bindings");
    return std::vector<Pipeline::Kind>(static_cast<std::size_t>(count), Pipeline::Kind::Storage);
}
}  // namespace

Pipeline::Pipeline(std::shared_ptr<Context> context, const std::uint32_t* spirv, std::size_t spirvBytes, int numBindings)
    : Pipeline(std::move(context), spirv, spirvBytes, storageBindings(numBindings)) {}

double Pipeline::dispatch(const std::vector<const Buffer*>& buffers, int count, const std::vector<std::int32_t>& extra) {
    if (buffers.size() != kinds_.size()) throw Error("vulkan: dispatch with the wrong number of buffers");
    if (count <= 0) return 0.0;
    if (extra.size() + 2 > static_cast<std::size_t>(kMaxPushWords)) throw Error("vulkan: too many push constants");
    std::vector<Binding> bindings;
    for (const Buffer* buffer : buffers) {
        if (!buffer) throw Error("vulkan: dispatch with a null buffer");
        bindings.push_back(Binding::storage(*buffer));
    }
    constexpr std::int64_t kLocalSize = 64, kMaxGroupsPerRow = 65535;
    const std::int64_t groups = (count + kLocalSize - 1) / kLocalSize;
    const std::int64_t rows = (groups + kMaxGroupsPerRow - 1) / kMaxGroupsPerRow;
    const std::int64_t groupsX = (groups + rows - 1) / rows;
    std::int32_t words[kMaxPushWords] = {};
    words[0] = count;
    words[1] = static_cast<std::int32_t>(groupsX * kLocalSize);
    for (std::size_t e = 0; e < extra.size(); ++e) words[2 + e] = extra[e];
    Batch batch(*context_);
    batch.record(*this, bindings, groupsX, rows, words);
    return batch.submit();
}

Pipeline::~Pipeline() {
    const Functions& vk = *context_->functions_;
    const VkDevice device = context_->device_;
    if (pipeline_) vk.vkDestroyPipeline(device, pipeline_, nullptr);
    if (layout_) vk.vkDestroyPipelineLayout(device, layout_, nullptr);
    if (setLayout_) vk.vkDestroyDescriptorSetLayout(device, setLayout_, nullptr);
    if (module_) vk.vkDestroyShaderModule(device, module_, nullptr);
}

// === Batch

Batch::Batch(Context& context) : context_(context) {}

Batch::~Batch() {
    // An exception between dispatch and submit: leave the command buffer
    // ready for the next batch.
    if (recording_) {
        const Functions& vk = *context_.functions_;
        vk.vkEndCommandBuffer(context_.commandBuffer_);
        vk.vkResetCommandBuffer(context_.commandBuffer_, 0);
    }
}

void Batch::dispatch(const Pipeline& pipeline, const std::vector<Binding>& bindings, std::int64_t groups,
                     const std::vector<std::int32_t>& push) {
    if (push.size() + 1 > static_cast<std::size_t>(kMaxPushWords)) throw Error("vulkan: too many push constants");
    if (groups <= 0) return;
    // Rows of at most 65535 workgroups, as even as possible: a last row of
    // idle workgroups costs about as much on llvmpipe as working ones.
    constexpr std::int64_t kMaxGroupsPerRow = 65535;
    const std::int64_t rows = (groups + kMaxGroupsPerRow - 1) / kMaxGroupsPerRow;
    const std::int64_t groupsX = (groups + rows - 1) / rows;
    std::int32_t words[kMaxPushWords] = {};
    words[0] = static_cast<std::int32_t>(groups);
    for (std::size_t e = 0; e < push.size(); ++e) words[1 + e] = push[e];
    record(pipeline, bindings, groupsX, rows, words);
}

void Batch::record(const Pipeline& pipeline, const std::vector<Binding>& bindings, std::int64_t groupsX,
                   std::int64_t rows, const std::int32_t (&words)[kMaxPushWords]) {
    if (bindings.size() != pipeline.kinds_.size()) throw Error("vulkan: dispatch with the wrong number of buffers");
    if (rows > 65535) throw Error("vulkan: dispatch too large");
    if (sets_ >= kMaxBatchDispatches) throw Error("vulkan: too many dispatches in one batch");
    const Functions& vk = *context_.functions_;
    const VkDevice device = context_.device_;
    const VkCommandBuffer commands = context_.commandBuffer_;
    if (!recording_) {
        check(vk.vkResetDescriptorPool(device, context_.descriptorPool_, 0), "vkResetDescriptorPool");
        check(vk.vkResetCommandBuffer(commands, 0), "vkResetCommandBuffer");
        VkCommandBufferBeginInfo begin{};
        begin.sType = VK_STRUCTURE_TYPE_COMMAND_BUFFER_BEGIN_INFO;
        begin.flags = VK_COMMAND_BUFFER_USAGE_ONE_TIME_SUBMIT_BIT;
        check(vk.vkBeginCommandBuffer(commands, &begin), "vkBeginCommandBuffer");
        recording_ = true;
    }
    VkDescriptorSetAllocateInfo allocateInfo{};
    allocateInfo.sType = VK_STRUCTURE_TYPE_DESCRIPTOR_SET_ALLOCATE_INFO;
    allocateInfo.descriptorPool = context_.descriptorPool_;
    allocateInfo.descriptorSetCount = 1;
    allocateInfo.pSetLayouts = &pipeline.setLayout_;
    VkDescriptorSet set = VK_NULL_HANDLE;
    check(vk.vkAllocateDescriptorSets(device, &allocateInfo, &set), "vkAllocateDescriptorSets");
    ++sets_;
    std::vector<VkDescriptorBufferInfo> infos(bindings.size());
    std::vector<VkBufferView> views(bindings.size());
    std::vector<VkWriteDescriptorSet> writes(bindings.size());
    for (std::size_t b = 0; b < bindings.size(); ++b) {
        const bool texel = pipeline.kinds_[b] == Pipeline::Kind::Texel;
        if (!bindings[b].buffer || texel != (bindings[b].texelFormat != VK_FORMAT_UNDEFINED))
            throw Error("vulkan: binding " + std::to_string(b) + " does not match the pipeline");
        writes[b] = {};
        writes[b].sType = VK_STRUCTURE_TYPE_WRITE_DESCRIPTOR_SET;
        writes[b].dstSet = set;
        writes[b].dstBinding = static_cast<std::uint32_t>(b);
        writes[b].descriptorCount = 1;
        if (texel) {
            views[b] = bindings[b].buffer->view(bindings[b].texelFormat);
            writes[b].descriptorType = VK_DESCRIPTOR_TYPE_UNIFORM_TEXEL_BUFFER;
            writes[b].pTexelBufferView = &views[b];
        } else {
            const std::size_t size = bindings[b].buffer->size(), offset = bindings[b].offset;
            if (offset >= size || offset % std::max<std::size_t>(context_.minStorageBufferOffsetAlignment(), 1) != 0)
                throw Error("vulkan: storage binding offset " + std::to_string(offset) + " not aligned or out of its buffer");
            const std::size_t bytes = bindings[b].bytes ? std::min(bindings[b].bytes, size - offset) : size - offset;
            if (bytes > context_.maxStorageBufferRange_)
                throw Error("vulkan: a storage buffer of " + std::to_string(bytes) +
                            " bytes exceeds the device's storage buffer range (" +
                            std::to_string(context_.maxStorageBufferRange_) + " bytes)");
            infos[b] = {bindings[b].buffer->handle(), offset, bytes};
            writes[b].descriptorType = VK_DESCRIPTOR_TYPE_STORAGE_BUFFER;
            writes[b].pBufferInfo = &infos[b];
        }
    }
    vk.vkUpdateDescriptorSets(device, static_cast<std::uint32_t>(writes.size()), writes.data(), 0, nullptr);
    vk.vkCmdBindPipeline(commands, VK_PIPELINE_BIND_POINT_COMPUTE, pipeline.pipeline_);
    vk.vkCmdBindDescriptorSets(commands, VK_PIPELINE_BIND_POINT_COMPUTE, pipeline.layout_, 0, 1, &set, 0, nullptr);
    vk.vkCmdPushConstants(commands, pipeline.layout_, VK_SHADER_STAGE_COMPUTE_BIT, 0, sizeof words, words);
    vk.vkCmdDispatch(commands, static_cast<std::uint32_t>(groupsX), static_cast<std::uint32_t>(rows), 1);
    // Shader writes visible to the next dispatch and to the host reads that
    // follow the fence (and, on an adopted device, to vertex input).
    VkMemoryBarrier barrier{};
    barrier.sType = VK_STRUCTURE_TYPE_MEMORY_BARRIER;
    barrier.srcAccessMask = VK_ACCESS_SHADER_WRITE_BIT;
    barrier.dstAccessMask = VK_ACCESS_HOST_READ_BIT | VK_ACCESS_SHADER_READ_BIT | VK_ACCESS_VERTEX_ATTRIBUTE_READ_BIT;
    vk.vkCmdPipelineBarrier(commands, VK_PIPELINE_STAGE_COMPUTE_SHADER_BIT,
                            VK_PIPELINE_STAGE_HOST_BIT | VK_PIPELINE_STAGE_COMPUTE_SHADER_BIT |
                                VK_PIPELINE_STAGE_VERTEX_INPUT_BIT,
                            0, 1, &barrier, 0, nullptr, 0, nullptr);
}

double Batch::submit() {
    if (!recording_) return 0.0;
    const Functions& vk = *context_.functions_;
    const VkDevice device = context_.device_;
    const VkCommandBuffer commands = context_.commandBuffer_;
    recording_ = false;
    sets_ = 0;
    check(vk.vkEndCommandBuffer(commands), "vkEndCommandBuffer");
    VkSubmitInfo submit{};
    submit.sType = VK_STRUCTURE_TYPE_SUBMIT_INFO;
    submit.commandBufferCount = 1;
    submit.pCommandBuffers = &commands;
    const auto start = std::chrono::steady_clock::now();
    check(vk.vkQueueSubmit(context_.queue_, 1, &submit, context_.fence_), "vkQueueSubmit");
    check(vk.vkWaitForFences(device, 1, &context_.fence_, VK_TRUE, UINT64_MAX), "vkWaitForFences");
    const auto stop = std::chrono::steady_clock::now();
    check(vk.vkResetFences(device, 1, &context_.fence_), "vkResetFences");
    return std::chrono::duration<double>(stop - start).count();
}

}  // namespace osdg2::vk
