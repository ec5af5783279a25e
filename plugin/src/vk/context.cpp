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
    X(vkCreateDevice)                            \
    X(vkGetDeviceProcAddr)

#define OSDG2_VK_DEVICE_FUNCTIONS(X) \
    X(vkDestroyDevice)               \
    X(vkGetDeviceQueue)              \
    X(vkCreateBuffer)                \
    X(vkDestroyBuffer)               \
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

    int chosen = -1;
    const char* wanted = std::getenv("OSDG2_VK_DEVICE");
    if (wanted && *wanted) {
        const std::string text = wanted;
        const bool isIndex = std::all_of(text.begin(), text.end(), [](unsigned char ch) { return std::isdigit(ch); });
        for (std::size_t d = 0; d < devices.size() && chosen < 0; ++d) {
            VkPhysicalDeviceProperties properties;
            vk.vkGetPhysicalDeviceProperties(devices[d], &properties);
            const bool match = isIndex ? std::to_string(d) == text
                                       : lower(properties.deviceName).find(lower(text)) != std::string::npos;
            if (match && computeQueueFamily(vk, devices[d]) >= 0) chosen = static_cast<int>(d);
        }
        if (chosen < 0)
            throw Unavailable("vulkan: OSDG2_VK_DEVICE=" + text + " matches no device with a compute queue (" +
                              std::to_string(devices.size()) + " devices)");
    } else {
        int bestRank = 1 << 30;
        for (std::size_t d = 0; d < devices.size(); ++d) {
            if (computeQueueFamily(vk, devices[d]) < 0) continue;
            VkPhysicalDeviceProperties properties;
            vk.vkGetPhysicalDeviceProperties(devices[d], &properties);
            if (typeRank(properties.deviceType) < bestRank) {
                bestRank = typeRank(properties.deviceType);
                chosen = static_cast<int>(d);
            }
        }
        if (chosen < 0) throw Unavailable("vulkan: no Vulkan device with a compute queue");
    }
    c.physical_ = devices[chosen];
    vk.vkGetPhysicalDeviceProperties(c.physical_, &c.properties_);
    vk.vkGetPhysicalDeviceMemoryProperties(c.physical_, &c.memory_);
    c.deviceName_ = c.properties_.deviceName;
    c.maxStorageBufferRange_ = c.properties_.limits.maxStorageBufferRange;
    c.queueFamily_ = static_cast<std::uint32_t>(computeQueueFamily(vk, c.physical_));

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
#define OSDG2_VK_LOAD_DEVICE(name)                                                   \
    vk.name = reinterpret_cast<PFN_##name>(vk.vkGetDeviceProcAddr(c.device_, #name)); \
    if (!vk.name) throw Error("vulkan: entry point " #name " missing");
    OSDG2_VK_DEVICE_FUNCTIONS(OSDG2_VK_LOAD_DEVICE)
#undef OSDG2_VK_LOAD_DEVICE
    vk.vkGetDeviceQueue(c.device_, c.queueFamily_, 0, &c.queue_);

    VkCommandPoolCreateInfo poolInfo{};
    poolInfo.sType = VK_STRUCTURE_TYPE_COMMAND_POOL_CREATE_INFO;
    poolInfo.flags = VK_COMMAND_POOL_CREATE_RESET_COMMAND_BUFFER_BIT;
    poolInfo.queueFamilyIndex = c.queueFamily_;
    check(vk.vkCreateCommandPool(c.device_, &poolInfo, nullptr, &c.commandPool_), "vkCreateCommandPool");
    VkCommandBufferAllocateInfo allocateInfo{};
    allocateInfo.sType = VK_STRUCTURE_TYPE_COMMAND_BUFFER_ALLOCATE_INFO;
    allocateInfo.commandPool = c.commandPool_;
    allocateInfo.level = VK_COMMAND_BUFFER_LEVEL_PRIMARY;
    allocateInfo.commandBufferCount = 1;
    check(vk.vkAllocateCommandBuffers(c.device_, &allocateInfo, &c.commandBuffer_), "vkAllocateCommandBuffers");
    VkFenceCreateInfo fenceInfo{};
    fenceInfo.sType = VK_STRUCTURE_TYPE_FENCE_CREATE_INFO;
    check(vk.vkCreateFence(c.device_, &fenceInfo, nullptr, &c.fence_), "vkCreateFence");
    return context;
}

Context::~Context() {
    if (functions_) {
        const Functions& vk = *functions_;
        if (device_) {
            if (fence_) vk.vkDestroyFence(device_, fence_, nullptr);
            if (commandPool_) vk.vkDestroyCommandPool(device_, commandPool_, nullptr);
            vk.vkDestroyDevice(device_, nullptr);
        }
        if (instance_ && vk.vkDestroyInstance) vk.vkDestroyInstance(instance_, nullptr);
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
           (float64_ ? ", shaderFloat64" : "") + (validation_ ? ", validation on)" : ")");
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

Buffer::Buffer(std::shared_ptr<Context> context, std::size_t bytes)
    : context_(std::move(context)), bytes_(std::max<std::size_t>(bytes, 16)) {
    const Functions& vk = *context_->functions_;
    if (bytes_ > context_->maxStorageBufferRange_)
        throw Error("vulkan: a buffer of " + std::to_string(bytes_) + " bytes exceeds the device's storage buffer range (" +
                    std::to_string(context_->maxStorageBufferRange_) + " bytes)");
    VkBufferCreateInfo info{};
    info.sType = VK_STRUCTURE_TYPE_BUFFER_CREATE_INFO;
    info.size = bytes_;
    info.usage = VK_BUFFER_USAGE_STORAGE_BUFFER_BIT;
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
        check(allocated, "vkAllocateMemory");
    }
    check(vk.vkBindBufferMemory(context_->device_, buffer_, memory_, 0), "vkBindBufferMemory");
    check(vk.vkMapMemory(context_->device_, memory_, 0, VK_WHOLE_SIZE, 0, &mapped_), "vkMapMemory");
}

Buffer::~Buffer() {
    const Functions& vk = *context_->functions_;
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

// === Pipeline

Pipeline::Pipeline(std::shared_ptr<Context> context, const std::uint32_t* spirv, std::size_t spirvBytes,
                   int numBindings)
    : context_(std::move(context)), numBindings_(numBindings) {
    const Functions& vk = *context_->functions_;
    const VkDevice device = context_->device_;
    VkShaderModuleCreateInfo moduleInfo{};
    moduleInfo.sType = VK_STRUCTURE_TYPE_SHADER_MODULE_CREATE_INFO;
    moduleInfo.codeSize = spirvBytes;
    moduleInfo.pCode = spirv;
    check(vk.vkCreateShaderModule(device, &moduleInfo, nullptr, &module_), "vkCreateShaderModule");

    std::vector<VkDescriptorSetLayoutBinding> bindings(numBindings);
    for (int b = 0; b < numBindings; ++b) {
        bindings[b] = {};
        bindings[b].binding = static_cast<std::uint32_t>(b);
        bindings[b].descriptorType = VK_DESCRIPTOR_TYPE_STORAGE_BUFFER;
        bindings[b].descriptorCount = 1;
        bindings[b].stageFlags = VK_SHADER_STAGE_COMPUTE_BIT;
    }
    VkDescriptorSetLayoutCreateInfo setInfo{};
    setInfo.sType = VK_STRUCTURE_TYPE_DESCRIPTOR_SET_LAYOUT_CREATE_INFO;
    setInfo.bindingCount = static_cast<std::uint32_t>(numBindings);
    setInfo.pBindings = bindings.data();
    check(vk.vkCreateDescriptorSetLayout(device, &setInfo, nullptr, &setLayout_), "vkCreateDescriptorSetLayout");

    VkPushConstantRange push{};
    push.stageFlags = VK_SHADER_STAGE_COMPUTE_BIT;
    push.size = 32;
    VkPipelineLayoutCreateInfo layoutInfo{};
    layoutInfo.sType = VK_STRUCTURE_TYPE_PIPELINE_LAYOUT_CREATE_INFO;
    layoutInfo.setLayoutCount = 1;
    layoutInfo.pSetLayouts = &setLayout_;
    layoutInfo.pushConstantRangeCount = 1;
    layoutInfo.pPushConstantRanges = &push;
    check(vk.vkCreatePipelineLayout(device, &layoutInfo, nullptr, &layout_), "vkCreatePipelineLayout");

    VkComputePipelineCreateInfo pipelineInfo{};
    pipelineInfo.sType = VK_STRUCTURE_TYPE_COMPUTE_PIPELINE_CREATE_INFO;
    pipelineInfo.stage.sType = VK_STRUCTURE_TYPE_PIPELINE_SHADER_STAGE_CREATE_INFO;
    pipelineInfo.stage.stage = VK_SHADER_STAGE_COMPUTE_BIT;
    pipelineInfo.stage.module = module_;
    pipelineInfo.stage.pName = "main";
    pipelineInfo.layout = layout_;
    check(vk.vkCreateComputePipelines(device, VK_NULL_HANDLE, 1, &pipelineInfo, nullptr, &pipeline_),
          "vkCreateComputePipelines");

    VkDescriptorPoolSize poolSize{VK_DESCRIPTOR_TYPE_STORAGE_BUFFER, static_cast<std::uint32_t>(numBindings)};
    VkDescriptorPoolCreateInfo poolInfo{};
    poolInfo.sType = VK_STRUCTURE_TYPE_DESCRIPTOR_POOL_CREATE_INFO;
    poolInfo.maxSets = 1;
    poolInfo.poolSizeCount = 1;
    poolInfo.pPoolSizes = &poolSize;
    check(vk.vkCreateDescriptorPool(device, &poolInfo, nullptr, &pool_), "vkCreateDescriptorPool");
    VkDescriptorSetAllocateInfo allocateInfo{};
    allocateInfo.sType = VK_STRUCTURE_TYPE_DESCRIPTOR_SET_ALLOCATE_INFO;
    allocateInfo.descriptorPool = pool_;
    allocateInfo.descriptorSetCount = 1;
    allocateInfo.pSetLayouts = &setLayout_;
    check(vk.vkAllocateDescriptorSets(device, &allocateInfo, &set_), "vkAllocateDescriptorSets");
}

Pipeline::~Pipeline() {
    const Functions& vk = *context_->functions_;
    const VkDevice device = context_->device_;
    if (pool_) vk.vkDestroyDescriptorPool(device, pool_, nullptr);
    if (pipeline_) vk.vkDestroyPipeline(device, pipeline_, nullptr);
    if (layout_) vk.vkDestroyPipelineLayout(device, layout_, nullptr);
    if (setLayout_) vk.vkDestroyDescriptorSetLayout(device, setLayout_, nullptr);
    if (module_) vk.vkDestroyShaderModule(device, module_, nullptr);
}

double Pipeline::dispatch(const std::vector<const Buffer*>& buffers, int count, const std::vector<std::int32_t>& extra) {
    if (static_cast<int>(buffers.size()) != numBindings_) throw Error("vulkan: dispatch with the wrong number of buffers");
    if (count <= 0) return 0.0;
    if (extra.size() > 6) throw Error("vulkan: too many push constants");
    const Functions& vk = *context_->functions_;
    const VkDevice device = context_->device_;
    std::vector<VkDescriptorBufferInfo> infos(buffers.size());
    std::vector<VkWriteDescriptorSet> writes(buffers.size());
    for (std::size_t b = 0; b < buffers.size(); ++b) {
        infos[b] = {buffers[b]->handle(), 0, VK_WHOLE_SIZE};
        writes[b] = {};
        writes[b].sType = VK_STRUCTURE_TYPE_WRITE_DESCRIPTOR_SET;
        writes[b].dstSet = set_;
        writes[b].dstBinding = static_cast<std::uint32_t>(b);
        writes[b].descriptorCount = 1;
        writes[b].descriptorType = VK_DESCRIPTOR_TYPE_STORAGE_BUFFER;
        writes[b].pBufferInfo = &infos[b];
    }
    vk.vkUpdateDescriptorSets(device, static_cast<std::uint32_t>(writes.size()), writes.data(), 0, nullptr);

    constexpr std::int64_t kLocalSize = 64, kMaxGroupsPerRow = 65535;
    const std::int64_t groups = (count + kLocalSize - 1) / kLocalSize;
    const std::int64_t groupsX = std::min(groups, kMaxGroupsPerRow);
    const std::int64_t groupsY = (groups + groupsX - 1) / groupsX;
    std::int32_t push[8] = {count, static_cast<std::int32_t>(groupsX * kLocalSize), 0, 0, 0, 0, 0, 0};
    for (std::size_t e = 0; e < extra.size(); ++e) push[2 + e] = extra[e];

    const VkCommandBuffer commands = context_->commandBuffer_;
    check(vk.vkResetCommandBuffer(commands, 0), "vkResetCommandBuffer");
    VkCommandBufferBeginInfo begin{};
    begin.sType = VK_STRUCTURE_TYPE_COMMAND_BUFFER_BEGIN_INFO;
    begin.flags = VK_COMMAND_BUFFER_USAGE_ONE_TIME_SUBMIT_BIT;
    check(vk.vkBeginCommandBuffer(commands, &begin), "vkBeginCommandBuffer");
    vk.vkCmdBindPipeline(commands, VK_PIPELINE_BIND_POINT_COMPUTE, pipeline_);
    vk.vkCmdBindDescriptorSets(commands, VK_PIPELINE_BIND_POINT_COMPUTE, layout_, 0, 1, &set_, 0, nullptr);
    vk.vkCmdPushConstants(commands, layout_, VK_SHADER_STAGE_COMPUTE_BIT, 0, sizeof push, push);
    vk.vkCmdDispatch(commands, static_cast<std::uint32_t>(groupsX), static_cast<std::uint32_t>(groupsY), 1);
    // Shader writes visible to the host reads that follow the fence (and to the next dispatch).
    VkMemoryBarrier barrier{};
    barrier.sType = VK_STRUCTURE_TYPE_MEMORY_BARRIER;
    barrier.srcAccessMask = VK_ACCESS_SHADER_WRITE_BIT;
    barrier.dstAccessMask = VK_ACCESS_HOST_READ_BIT | VK_ACCESS_SHADER_READ_BIT;
    vk.vkCmdPipelineBarrier(commands, VK_PIPELINE_STAGE_COMPUTE_SHADER_BIT,
                            VK_PIPELINE_STAGE_HOST_BIT | VK_PIPELINE_STAGE_COMPUTE_SHADER_BIT, 0, 1, &barrier, 0,
                            nullptr, 0, nullptr);
    check(vk.vkEndCommandBuffer(commands), "vkEndCommandBuffer");

    VkSubmitInfo submit{};
    submit.sType = VK_STRUCTURE_TYPE_SUBMIT_INFO;
    submit.commandBufferCount = 1;
    submit.pCommandBuffers = &commands;
    const auto start = std::chrono::steady_clock::now();
    check(vk.vkQueueSubmit(context_->queue_, 1, &submit, context_->fence_), "vkQueueSubmit");
    check(vk.vkWaitForFences(device, 1, &context_->fence_, VK_TRUE, UINT64_MAX), "vkWaitForFences");
    const auto stop = std::chrono::steady_clock::now();
    check(vk.vkResetFences(device, 1, &context_->fence_), "vkResetFences");
    return std::chrono::duration<double>(stop - start).count();
}

}  // namespace osdg2::vk
