// Window mode: GLFW window, Vulkan swapchain, Dear ImGui panel. Each frame the
// Renderer draws the scene into its offscreen image, which is blitted into the
// swapchain image; ImGui is drawn on top in a second render pass.
#include "options.h"

#define GLFW_INCLUDE_VULKAN
#include <GLFW/glfw3.h>

#include <backends/imgui_impl_glfw.h>
#include <backends/imgui_impl_vulkan.h>
#include <imgui.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <memory>
#include <string>
#include <vector>

namespace osdg2::viewer {

namespace {

void checkImGui(VkResult result) { check(result, "ImGui Vulkan back end"); }

struct Swapchain {
    VkSwapchainKHR swapchain = VK_NULL_HANDLE;
    VkFormat format = VK_FORMAT_B8G8R8A8_UNORM;
    VkExtent2D extent{};
    std::vector<VkImage> images;
    std::vector<VkImageView> views;
    std::vector<VkFramebuffer> framebuffers;
    std::uint32_t minImageCount = 2;
};

class App {
public:
    explicit App(Options options);
    ~App();
    int run();

private:
    // === Swapchain and ImGui
    void createSwapchain();
    void destroySwapchain();
    void createImGui();
    // === Frame
    void drawPanel(double frameSeconds);
    bool renderFrame();
    void loadScene(const std::string& path);
    void frame();
    // === Input (GLFW callbacks)
    static App& of(GLFWwindow* window) { return *static_cast<App*>(glfwGetWindowUserPointer(window)); }
    static void onKey(GLFWwindow* window, int key, int scancode, int action, int mods);
    static void onScroll(GLFWwindow* window, double dx, double dy);
    static void onDrop(GLFWwindow* window, int count, const char** paths);
    static void onResize(GLFWwindow* window, int width, int height);
    void handleMouse();

    Options options_;
    GLFWwindow* window_ = nullptr;
    std::unique_ptr<Renderer> renderer_;
    std::shared_ptr<vk::Context> compute_;  // on the renderer's device (null: CPU, or the scene's own)
    std::unique_ptr<Scene> scene_;
    VkSurfaceKHR surface_ = VK_NULL_HANDLE;
    Swapchain swapchain_;
    VkRenderPass imguiPass_ = VK_NULL_HANDLE;
    VkDescriptorPool imguiPool_ = VK_NULL_HANDLE;
    VkCommandBuffer cmd_ = VK_NULL_HANDLE;
    VkSemaphore acquired_ = VK_NULL_HANDLE, rendered_ = VK_NULL_HANDLE;
    VkFence inFlight_ = VK_NULL_HANDLE;
    bool imguiReady_ = false;
    bool resized_ = false;
    bool uploadNeeded_ = true;
    std::string pendingDrop_, status_;
    DrawSettings draw_;
    bool autoRange_ = true;
    int samples_ = 0;  // 0: adaptive (Options::segmentPixels)
    double animationTime_ = 0;
    double lastX_ = 0, lastY_ = 0;
    double averageFrame_ = 0;
};

App::App(Options options) : options_(std::move(options)) {
    if (!glfwInit()) throw std::runtime_error("GLFW: cannot initialize (no display? try xvfb-run)");
    if (!glfwVulkanSupported()) throw std::runtime_error("GLFW: Vulkan is not supported here");
    glfwWindowHint(GLFW_CLIENT_API, GLFW_NO_API);
    window_ = glfwCreateWindow(options_.width, options_.height, "osdg2-viewer", nullptr, nullptr);
    if (!window_) throw std::runtime_error("GLFW: cannot create a window");
    glfwSetWindowUserPointer(window_, this);
    // Ours first: ImGui's back end chains to the callbacks installed before it.
    glfwSetKeyCallback(window_, onKey);
    glfwSetScrollCallback(window_, onScroll);
    glfwSetDropCallback(window_, onDrop);
    glfwSetFramebufferSizeCallback(window_, onResize);

    std::uint32_t count = 0;
    const char** required = glfwGetRequiredInstanceExtensions(&count);
    renderer_ = std::make_unique<Renderer>(std::vector<const char*>(required, required + count), true, options_.validate,
                                           options_.msaa);
    check(glfwCreateWindowSurface(renderer_->instance(), window_, nullptr, &surface_), "glfwCreateWindowSurface");
    VkBool32 present = VK_FALSE;
    vkGetPhysicalDeviceSurfaceSupportKHR(renderer_->physicalDevice(), renderer_->queueFamily(), surface_, &present);
    if (!present) throw std::runtime_error("Vulkan: the graphics queue cannot present to the window");

    VkDevice device = renderer_->device();
    VkSemaphoreCreateInfo semaphoreInfo{VK_STRUCTURE_TYPE_SEMAPHORE_CREATE_INFO};
    check(vkCreateSemaphore(device, &semaphoreInfo, nullptr, &acquired_), "vkCreateSemaphore");
    check(vkCreateSemaphore(device, &semaphoreInfo, nullptr, &rendered_), "vkCreateSemaphore");
    VkFenceCreateInfo fenceInfo{VK_STRUCTURE_TYPE_FENCE_CREATE_INFO};
    fenceInfo.flags = VK_FENCE_CREATE_SIGNALED_BIT;
    check(vkCreateFence(device, &fenceInfo, nullptr, &inFlight_), "vkCreateFence");
    VkCommandBufferAllocateInfo allocate{VK_STRUCTURE_TYPE_COMMAND_BUFFER_ALLOCATE_INFO};
    allocate.commandPool = renderer_->commandPool();
    allocate.level = VK_COMMAND_BUFFER_LEVEL_PRIMARY;
    allocate.commandBufferCount = 1;
    check(vkAllocateCommandBuffers(device, &allocate, &cmd_), "vkAllocateCommandBuffers");

    draw_ = options_.draw;
    samples_ = options_.scene.samples;
    autoRange_ = !options_.rangeGiven;
    compute_ = computeOn(*renderer_, options_.scene);
    scene_ = std::make_unique<Scene>(loadMesh(options_), options_.scene, compute_);
    createSwapchain();
    createImGui();
    draw_.camera = initialCamera(*scene_, options_, static_cast<double>(swapchain_.extent.width) /
                                                        (draw_.compare ? 2 : 1) / swapchain_.extent.height);
}

App::~App() {
    if (renderer_) {
        VkDevice device = renderer_->device();
        vkDeviceWaitIdle(device);
        if (imguiReady_) {
            ImGui_ImplVulkan_Shutdown();
            ImGui_ImplGlfw_Shutdown();
            ImGui::DestroyContext();
        }
        destroySwapchain();
        if (imguiPass_) vkDestroyRenderPass(device, imguiPass_, nullptr);
        if (imguiPool_) vkDestroyDescriptorPool(device, imguiPool_, nullptr);
        if (cmd_) vkFreeCommandBuffers(device, renderer_->commandPool(), 1, &cmd_);
        vkDestroySemaphore(device, acquired_, nullptr);
        vkDestroySemaphore(device, rendered_, nullptr);
        vkDestroyFence(device, inFlight_, nullptr);
        if (surface_) vkDestroySurfaceKHR(renderer_->instance(), surface_, nullptr);
        scene_.reset();  // its device buffers and compute context before the device
        compute_.reset();
        renderer_.reset();
    }
    if (window_) glfwDestroyWindow(window_);
    glfwTerminate();
}

// === Swapchain and ImGui

void App::createSwapchain() {
    VkPhysicalDevice physical = renderer_->physicalDevice();
    VkDevice device = renderer_->device();
    VkSurfaceCapabilitiesKHR capabilities;
    check(vkGetPhysicalDeviceSurfaceCapabilitiesKHR(physical, surface_, &capabilities), "vkGetPhysicalDeviceSurfaceCapabilitiesKHR");
    std::uint32_t count = 0;
    vkGetPhysicalDeviceSurfaceFormatsKHR(physical, surface_, &count, nullptr);
    std::vector<VkSurfaceFormatKHR> formats(count);
    vkGetPhysicalDeviceSurfaceFormatsKHR(physical, surface_, &count, formats.data());
    // UNORM: the offscreen image holds display values already (as the PNGs).
    VkSurfaceFormatKHR chosen = formats.at(0);
    for (const VkSurfaceFormatKHR& format : formats)
        if (format.format == VK_FORMAT_B8G8R8A8_UNORM || format.format == VK_FORMAT_R8G8B8A8_UNORM) chosen = format;
    int width = 0, height = 0;
    glfwGetFramebufferSize(window_, &width, &height);
    VkExtent2D extent = capabilities.currentExtent;
    if (extent.width == UINT32_MAX)
        extent = {std::clamp(static_cast<std::uint32_t>(width), capabilities.minImageExtent.width, capabilities.maxImageExtent.width),
                  std::clamp(static_cast<std::uint32_t>(height), capabilities.minImageExtent.height, capabilities.maxImageExtent.height)};
    swapchain_.format = chosen.format;
    swapchain_.extent = extent;
    swapchain_.minImageCount = std::max(2u, capabilities.minImageCount);
    std::uint32_t imageCount = capabilities.minImageCount + 1;
    if (capabilities.maxImageCount > 0) imageCount = std::min(imageCount, capabilities.maxImageCount);

    VkSwapchainCreateInfoKHR info{VK_STRUCTURE_TYPE_SWAPCHAIN_CREATE_INFO_KHR};
    info.surface = surface_;
    info.minImageCount = imageCount;
    info.imageFormat = chosen.format;
    info.imageColorSpace = chosen.colorSpace;
    info.imageExtent = extent;
    info.imageArrayLayers = 1;
    info.imageUsage = VK_IMAGE_USAGE_COLOR_ATTACHMENT_BIT | VK_IMAGE_USAGE_TRANSFER_DST_BIT;
    info.imageSharingMode = VK_SHARING_MODE_EXCLUSIVE;
    info.preTransform = capabilities.currentTransform;
    info.compositeAlpha = VK_COMPOSITE_ALPHA_OPAQUE_BIT_KHR;
    info.presentMode = VK_PRESENT_MODE_FIFO_KHR;
    info.clipped = VK_TRUE;
    check(vkCreateSwapchainKHR(device, &info, nullptr, &swapchain_.swapchain), "vkCreateSwapchainKHR");
    vkGetSwapchainImagesKHR(device, swapchain_.swapchain, &count, nullptr);
    swapchain_.images.resize(count);
    vkGetSwapchainImagesKHR(device, swapchain_.swapchain, &count, swapchain_.images.data());

    if (!imguiPass_) {
        VkAttachmentDescription attachment{};
        attachment.format = swapchain_.format;
        attachment.samples = VK_SAMPLE_COUNT_1_BIT;
        attachment.loadOp = VK_ATTACHMENT_LOAD_OP_LOAD;
        attachment.storeOp = VK_ATTACHMENT_STORE_OP_STORE;
        attachment.stencilLoadOp = VK_ATTACHMENT_LOAD_OP_DONT_CARE;
        attachment.stencilStoreOp = VK_ATTACHMENT_STORE_OP_DONT_CARE;
        attachment.initialLayout = VK_IMAGE_LAYOUT_COLOR_ATTACHMENT_OPTIMAL;
        attachment.finalLayout = VK_IMAGE_LAYOUT_PRESENT_SRC_KHR;
        VkAttachmentReference reference{0, VK_IMAGE_LAYOUT_COLOR_ATTACHMENT_OPTIMAL};
        VkSubpassDescription subpass{};
        subpass.pipelineBindPoint = VK_PIPELINE_BIND_POINT_GRAPHICS;
        subpass.colorAttachmentCount = 1;
        subpass.pColorAttachments = &reference;
        VkRenderPassCreateInfo passInfo{VK_STRUCTURE_TYPE_RENDER_PASS_CREATE_INFO};
        passInfo.attachmentCount = 1;
        passInfo.pAttachments = &attachment;
        passInfo.subpassCount = 1;
        passInfo.pSubpasses = &subpass;
        check(vkCreateRenderPass(device, &passInfo, nullptr, &imguiPass_), "vkCreateRenderPass");
    }
    for (VkImage image : swapchain_.images) {
        VkImageViewCreateInfo view{VK_STRUCTURE_TYPE_IMAGE_VIEW_CREATE_INFO};
        view.image = image;
        view.viewType = VK_IMAGE_VIEW_TYPE_2D;
        view.format = swapchain_.format;
        view.subresourceRange = {VK_IMAGE_ASPECT_COLOR_BIT, 0, 1, 0, 1};
        VkImageView imageView;
        check(vkCreateImageView(device, &view, nullptr, &imageView), "vkCreateImageView");
        swapchain_.views.push_back(imageView);
        VkFramebufferCreateInfo framebuffer{VK_STRUCTURE_TYPE_FRAMEBUFFER_CREATE_INFO};
        framebuffer.renderPass = imguiPass_;
        framebuffer.attachmentCount = 1;
        framebuffer.pAttachments = &imageView;
        framebuffer.width = extent.width;
        framebuffer.height = extent.height;
        framebuffer.layers = 1;
        VkFramebuffer handle;
        check(vkCreateFramebuffer(device, &framebuffer, nullptr, &handle), "vkCreateFramebuffer");
        swapchain_.framebuffers.push_back(handle);
    }
    renderer_->resize(extent.width, extent.height);
}

void App::destroySwapchain() {
    VkDevice device = renderer_->device();
    for (VkFramebuffer framebuffer : swapchain_.framebuffers) vkDestroyFramebuffer(device, framebuffer, nullptr);
    for (VkImageView view : swapchain_.views) vkDestroyImageView(device, view, nullptr);
    if (swapchain_.swapchain) vkDestroySwapchainKHR(device, swapchain_.swapchain, nullptr);
    swapchain_ = Swapchain{};
}

void App::createImGui() {
    VkDescriptorPoolSize sizes[] = {{VK_DESCRIPTOR_TYPE_COMBINED_IMAGE_SAMPLER, 16}};
    VkDescriptorPoolCreateInfo poolInfo{VK_STRUCTURE_TYPE_DESCRIPTOR_POOL_CREATE_INFO};
    poolInfo.flags = VK_DESCRIPTOR_POOL_CREATE_FREE_DESCRIPTOR_SET_BIT;
    poolInfo.maxSets = 16;
    poolInfo.poolSizeCount = 1;
    poolInfo.pPoolSizes = sizes;
    check(vkCreateDescriptorPool(renderer_->device(), &poolInfo, nullptr, &imguiPool_), "vkCreateDescriptorPool");

    IMGUI_CHECKVERSION();
    ImGui::CreateContext();
    ImGui::GetIO().IniFilename = nullptr;  // no imgui.ini beside the user's files
    ImGui::StyleColorsDark();
    ImGui_ImplGlfw_InitForVulkan(window_, true);
    ImGui_ImplVulkan_InitInfo info{};
    info.Instance = renderer_->instance();
    info.PhysicalDevice = renderer_->physicalDevice();
    info.Device = renderer_->device();
    info.QueueFamily = renderer_->queueFamily();
    info.Queue = renderer_->queue();
    info.DescriptorPool = imguiPool_;
    info.MinImageCount = swapchain_.minImageCount;
    info.ImageCount = static_cast<std::uint32_t>(swapchain_.images.size());
    info.MSAASamples = VK_SAMPLE_COUNT_1_BIT;
    info.CheckVkResultFn = checkImGui;
    ImGui_ImplVulkan_Init(&info, imguiPass_);
    VkCommandBuffer cmd = renderer_->beginOneShot();
    ImGui_ImplVulkan_CreateFontsTexture(cmd);
    renderer_->endOneShot(cmd);
    ImGui_ImplVulkan_DestroyFontUploadObjects();
    imguiReady_ = true;
}

// === Input

void App::onKey(GLFWwindow* window, int key, int, int action, int mods) {
    if (action == GLFW_RELEASE || ImGui::GetIO().WantCaptureKeyboard) return;
    App& app = of(window);
    Camera& camera = app.draw_.camera;
    const double step = (mods & GLFW_MOD_SHIFT) ? 15 : 5;
    switch (key) {
    case GLFW_KEY_ESCAPE:
    case GLFW_KEY_Q: glfwSetWindowShouldClose(window, GLFW_TRUE); break;
    case GLFW_KEY_LEFT: camera.azimuth -= step; break;
    case GLFW_KEY_RIGHT: camera.azimuth += step; break;
    case GLFW_KEY_UP: camera.elevation = std::min(89.0, camera.elevation + step); break;
    case GLFW_KEY_DOWN: camera.elevation = std::max(-89.0, camera.elevation - step); break;
    case GLFW_KEY_EQUAL:
    case GLFW_KEY_KP_ADD:
    case GLFW_KEY_PAGE_UP: camera.distance *= 0.9; break;
    case GLFW_KEY_MINUS:
    case GLFW_KEY_KP_SUBTRACT:
    case GLFW_KEY_PAGE_DOWN: camera.distance /= 0.9; break;
    case GLFW_KEY_F: {
        Options framing = app.options_;
        framing.camera.reset();
        framing.lookAt.reset();
        framing.focusVertex = -1;
        framing.draw.camera = camera;
        const Camera framed = initialCamera(*app.scene_, framing, static_cast<double>(app.swapchain_.extent.width) /
                                                                      (app.draw_.compare ? 2 : 1) / app.swapchain_.extent.height);
        camera.target = framed.target;
        camera.distance = framed.distance;
        break;
    }
    case GLFW_KEY_1: case GLFW_KEY_2: case GLFW_KEY_3: case GLFW_KEY_4: case GLFW_KEY_5: case GLFW_KEY_6: case GLFW_KEY_7:
        app.draw_.shading = static_cast<Shading>(key - GLFW_KEY_1);
        break;
    case GLFW_KEY_C: app.draw_.compare = !app.draw_.compare; break;
    case GLFW_KEY_G: app.draw_.surface = app.draw_.surface == Surface::G2 ? Surface::Gregory : Surface::G2; break;
    case GLFW_KEY_M: app.draw_.markers = !app.draw_.markers; break;
    case GLFW_KEY_K: app.draw_.cage = !app.draw_.cage; break;
    case GLFW_KEY_E: app.draw_.patchEdges = !app.draw_.patchEdges; break;
    case GLFW_KEY_A: app.options_.animate = !app.options_.animate; break;
    // From adaptive, the brackets start at the uniform N = 8.
    case GLFW_KEY_LEFT_BRACKET: app.samples_ = app.samples_ == 0 ? 8 : std::max(2, app.samples_ - 1); break;
    case GLFW_KEY_RIGHT_BRACKET: app.samples_ = app.samples_ == 0 ? 8 : std::min(64, app.samples_ + 1); break;
    case GLFW_KEY_T: app.samples_ = app.samples_ == 0 ? 8 : 0; break;
    default: break;
    }
}

void App::onScroll(GLFWwindow* window, double, double dy) {
    if (ImGui::GetIO().WantCaptureMouse) return;
    of(window).draw_.camera.distance *= std::pow(0.9, dy);
}

void App::onDrop(GLFWwindow* window, int count, const char** paths) {
    if (count > 0) of(window).pendingDrop_ = paths[0];
}

void App::onResize(GLFWwindow* window, int, int) { of(window).resized_ = true; }

// Left drag orbits, right or middle drag (or shift + left) pans.
void App::handleMouse() {
    double x, y;
    glfwGetCursorPos(window_, &x, &y);
    const double dx = x - lastX_, dy = y - lastY_;
    lastX_ = x;
    lastY_ = y;
    if (ImGui::GetIO().WantCaptureMouse) return;
    Camera& camera = draw_.camera;
    const bool left = glfwGetMouseButton(window_, GLFW_MOUSE_BUTTON_LEFT) == GLFW_PRESS;
    const bool pan = glfwGetMouseButton(window_, GLFW_MOUSE_BUTTON_RIGHT) == GLFW_PRESS ||
                     glfwGetMouseButton(window_, GLFW_MOUSE_BUTTON_MIDDLE) == GLFW_PRESS ||
                     (left && glfwGetKey(window_, GLFW_KEY_LEFT_SHIFT) == GLFW_PRESS);
    if (pan) {
        const Eigen::Vector3d forward = (camera.target - camera.eye()).normalized();
        const Eigen::Vector3d up = camera.zUp ? Eigen::Vector3d(0, 0, 1) : Eigen::Vector3d(0, 1, 0);
        const Eigen::Vector3d right = forward.cross(up).normalized(), trueUp = right.cross(forward);
        const double scale = camera.distance * 0.0015;
        camera.target += scale * (-dx * right + dy * trueUp);
    } else if (left) {
        camera.azimuth -= 0.3 * dx;
        camera.elevation = std::clamp(camera.elevation + 0.3 * dy, -89.0, 89.0);
    }
}

// === Frame

void App::loadScene(const std::string& path) {
    try {
        Options loading = options_;
        loading.meshPath = path;
        loading.scene.samples = samples_;
        auto scene = std::make_unique<Scene>(loadMesh(loading), loading.scene, compute_);
        vkDeviceWaitIdle(renderer_->device());
        scene_ = std::move(scene);
        options_.meshPath = path;
        loading.draw.camera = draw_.camera;
        loading.camera.reset();
        loading.focusVertex = -1;
        loading.lookAt.reset();
        draw_.camera = initialCamera(*scene_, loading, static_cast<double>(swapchain_.extent.width) /
                                                          (draw_.compare ? 2 : 1) / swapchain_.extent.height);
        uploadNeeded_ = true;
        status_ = "loaded " + path;
    } catch (const std::exception& error) {
        status_ = error.what();
    }
}

void App::drawPanel(double frameSeconds) {
    ImGui::SetNextWindowPos(ImVec2(10, 10), ImGuiCond_FirstUseEver);
    ImGui::SetNextWindowSize(ImVec2(300, 0), ImGuiCond_FirstUseEver);
    ImGui::Begin("osdg2-viewer");
    ImGui::Text("frame %.1f ms (%.1f fps)", 1000 * frameSeconds, frameSeconds > 0 ? 1 / frameSeconds : 0.0);
    ImGui::TextWrapped("%s", scene_->mesh().name.c_str());
    const char* modes[] = {"plain", "mean curvature", "Gaussian curvature", "max principal", "zebra", "isophotes", "patch kinds"};
    int mode = static_cast<int>(draw_.shading);
    if (ImGui::Combo("shading (1-7)", &mode, modes, 7)) draw_.shading = static_cast<Shading>(mode);
    if (isCurvatureMap(draw_.shading)) {
        ImGui::Checkbox("automatic range", &autoRange_);
        float range = static_cast<float>(draw_.range);
        if (ImGui::DragFloat("range +-", &range, range * 0.01f, 1e-6f, 1e6f, "%.4g")) {
            draw_.range = std::max(1e-9f, range);
            autoRange_ = false;
        }
        ImGui::Text("legend: blue -%.3g, white 0, red +%.3g", draw_.range, draw_.range);
    }
    if (draw_.shading == Shading::Zebra) {
        ImGui::SliderInt("stripes", &draw_.stripes, 1, 100);
        float direction[3] = {static_cast<float>(draw_.stripeDirection.x()), static_cast<float>(draw_.stripeDirection.y()),
                              static_cast<float>(draw_.stripeDirection.z())};
        if (ImGui::SliderFloat3("direction", direction, -1, 1)) {
            const Eigen::Vector3d d(direction[0], direction[1], direction[2]);
            if (d.norm() > 1e-3) draw_.stripeDirection = d.normalized();
        }
    }
    if (draw_.shading == Shading::Isophote) ImGui::SliderInt("bands", &draw_.isophoteBands, 1, 100);
    ImGui::Checkbox("split view: osdg2 | Gregory (C)", &draw_.compare);
    if (!draw_.compare) {
        int surface = static_cast<int>(draw_.surface);
        ImGui::RadioButton("osdg2 G2 caps", &surface, 0);
        ImGui::SameLine();
        ImGui::RadioButton("Gregory (G)", &surface, 1);
        draw_.surface = static_cast<Surface>(surface);
    }
    ImGui::Checkbox("cage (K)", &draw_.cage);
    ImGui::SameLine();
    ImGui::Checkbox("EV markers (M)", &draw_.markers);
    ImGui::Checkbox("patch edges (E)", &draw_.patchEdges);
    ImGui::SameLine();
    ImGui::Checkbox("animate cage (A)", &options_.animate);
    bool adaptive = samples_ == 0;
    if (ImGui::Checkbox("adapt tessellation to the screen (T)", &adaptive)) samples_ = adaptive ? 0 : 8;
    if (adaptive) {
        ImGui::Text("face segments %d (about %g px each)", scene_->options().faceSegments, options_.segmentPixels);
    } else {
        ImGui::SliderInt("samples per patch edge ([ ])", &samples_, 2, 64);
    }
    if (ImGui::Button("frame (F)")) onKey(window_, GLFW_KEY_F, 0, GLFW_PRESS, 0);
    ImGui::Separator();
    const std::array<int, 3> g2 = scene_->patchesByKind(Surface::G2);
    ImGui::Text("isolation level %d, %zu vertices drawn", scene_->table(Surface::G2).GetIsolationLevel(),
                scene_->surface(Surface::G2).vertices.size());
    if (scene_->tessellator() == Tessellator::Vulkan)
        ImGui::TextWrapped("tessellation: Vulkan compute on %s", scene_->tessellatorDevice().c_str());
    else
        ImGui::Text("tessellation: CPU");
    ImGui::Text("osdg2 patches: %d regular, %d biseptic, %d Gregory", g2[0], g2[1], g2[2]);
    if (scene_->hasSurface(Surface::Gregory)) {
        const std::array<int, 3> gregory = scene_->patchesByKind(Surface::Gregory);
        ImGui::Text("OpenSubdiv patches: %d regular, %d Gregory", gregory[0], gregory[2]);
    }
    std::string valences = "EVs by valence:";
    for (const auto& [valence, count] : scene_->extraordinaryByValence())
        valences += " " + std::to_string(valence) + ": " + std::to_string(count);
    ImGui::TextWrapped("%s", valences.c_str());
    ImGui::TextWrapped("drag: orbit, right/middle drag: pan, wheel: zoom, drop an OBJ to open it");
    if (!status_.empty()) ImGui::TextWrapped("%s", status_.c_str());
    ImGui::End();
}

// Returns false when the swapchain is out of date (recreate and retry).
bool App::renderFrame() {
    VkDevice device = renderer_->device();
    std::uint32_t index = 0;
    const VkResult acquire = vkAcquireNextImageKHR(device, swapchain_.swapchain, UINT64_MAX, acquired_, VK_NULL_HANDLE, &index);
    if (acquire == VK_ERROR_OUT_OF_DATE_KHR) return false;
    if (acquire != VK_SUBOPTIMAL_KHR) check(acquire, "vkAcquireNextImageKHR");

    check(vkResetCommandBuffer(cmd_, 0), "vkResetCommandBuffer");
    VkCommandBufferBeginInfo begin{VK_STRUCTURE_TYPE_COMMAND_BUFFER_BEGIN_INFO};
    begin.flags = VK_COMMAND_BUFFER_USAGE_ONE_TIME_SUBMIT_BIT;
    check(vkBeginCommandBuffer(cmd_, &begin), "vkBeginCommandBuffer");
    renderer_->record(cmd_, *scene_, draw_);

    VkImageMemoryBarrier barrier{VK_STRUCTURE_TYPE_IMAGE_MEMORY_BARRIER};
    barrier.srcQueueFamilyIndex = barrier.dstQueueFamilyIndex = VK_QUEUE_FAMILY_IGNORED;
    barrier.image = swapchain_.images[index];
    barrier.subresourceRange = {VK_IMAGE_ASPECT_COLOR_BIT, 0, 1, 0, 1};
    barrier.oldLayout = VK_IMAGE_LAYOUT_UNDEFINED;
    barrier.newLayout = VK_IMAGE_LAYOUT_TRANSFER_DST_OPTIMAL;
    barrier.dstAccessMask = VK_ACCESS_TRANSFER_WRITE_BIT;
    vkCmdPipelineBarrier(cmd_, VK_PIPELINE_STAGE_TRANSFER_BIT, VK_PIPELINE_STAGE_TRANSFER_BIT, 0, 0, nullptr, 0, nullptr, 1, &barrier);
    VkImageBlit blit{};
    blit.srcSubresource = blit.dstSubresource = {VK_IMAGE_ASPECT_COLOR_BIT, 0, 0, 1};
    blit.srcOffsets[1] = {static_cast<std::int32_t>(renderer_->width()), static_cast<std::int32_t>(renderer_->height()), 1};
    blit.dstOffsets[1] = {static_cast<std::int32_t>(swapchain_.extent.width), static_cast<std::int32_t>(swapchain_.extent.height), 1};
    vkCmdBlitImage(cmd_, renderer_->outputImage(), VK_IMAGE_LAYOUT_TRANSFER_SRC_OPTIMAL, swapchain_.images[index],
                   VK_IMAGE_LAYOUT_TRANSFER_DST_OPTIMAL, 1, &blit, VK_FILTER_NEAREST);
    barrier.oldLayout = VK_IMAGE_LAYOUT_TRANSFER_DST_OPTIMAL;
    barrier.newLayout = VK_IMAGE_LAYOUT_COLOR_ATTACHMENT_OPTIMAL;
    barrier.srcAccessMask = VK_ACCESS_TRANSFER_WRITE_BIT;
    barrier.dstAccessMask = VK_ACCESS_COLOR_ATTACHMENT_READ_BIT | VK_ACCESS_COLOR_ATTACHMENT_WRITE_BIT;
    vkCmdPipelineBarrier(cmd_, VK_PIPELINE_STAGE_TRANSFER_BIT, VK_PIPELINE_STAGE_COLOR_ATTACHMENT_OUTPUT_BIT, 0, 0, nullptr, 0,
                         nullptr, 1, &barrier);

    VkRenderPassBeginInfo pass{VK_STRUCTURE_TYPE_RENDER_PASS_BEGIN_INFO};
    pass.renderPass = imguiPass_;
    pass.framebuffer = swapchain_.framebuffers[index];
    pass.renderArea = {{0, 0}, swapchain_.extent};
    vkCmdBeginRenderPass(cmd_, &pass, VK_SUBPASS_CONTENTS_INLINE);
    ImGui_ImplVulkan_RenderDrawData(ImGui::GetDrawData(), cmd_);
    vkCmdEndRenderPass(cmd_);
    check(vkEndCommandBuffer(cmd_), "vkEndCommandBuffer");

    const VkPipelineStageFlags waitStage = VK_PIPELINE_STAGE_TRANSFER_BIT;
    VkSubmitInfo submit{VK_STRUCTURE_TYPE_SUBMIT_INFO};
    submit.waitSemaphoreCount = 1;
    submit.pWaitSemaphores = &acquired_;
    submit.pWaitDstStageMask = &waitStage;
    submit.commandBufferCount = 1;
    submit.pCommandBuffers = &cmd_;
    submit.signalSemaphoreCount = 1;
    submit.pSignalSemaphores = &rendered_;
    check(vkResetFences(device, 1, &inFlight_), "vkResetFences");
    check(vkQueueSubmit(renderer_->queue(), 1, &submit, inFlight_), "vkQueueSubmit");
    VkPresentInfoKHR present{VK_STRUCTURE_TYPE_PRESENT_INFO_KHR};
    present.waitSemaphoreCount = 1;
    present.pWaitSemaphores = &rendered_;
    present.swapchainCount = 1;
    present.pSwapchains = &swapchain_.swapchain;
    present.pImageIndices = &index;
    const VkResult presented = vkQueuePresentKHR(renderer_->queue(), &present);
    if (presented == VK_ERROR_OUT_OF_DATE_KHR || presented == VK_SUBOPTIMAL_KHR) resized_ = true;
    else check(presented, "vkQueuePresentKHR");
    return true;
}

void App::frame() {
    VkDevice device = renderer_->device();
    // One frame in flight: the buffers below are rewritten only after the
    // previous frame's commands finished.
    check(vkWaitForFences(device, 1, &inFlight_, VK_TRUE, UINT64_MAX), "vkWaitForFences");
    if (!pendingDrop_.empty()) {
        const std::string path = pendingDrop_;
        pendingDrop_.clear();
        loadScene(path);
    }
    if (resized_) {
        int width = 0, height = 0;
        glfwGetFramebufferSize(window_, &width, &height);
        while ((width == 0 || height == 0) && !glfwWindowShouldClose(window_)) {  // minimized
            glfwWaitEvents();
            glfwGetFramebufferSize(window_, &width, &height);
        }
        vkDeviceWaitIdle(device);
        destroySwapchain();
        createSwapchain();
        resized_ = false;
    }
    // The level: uniform N, or adapted to the view (a new pattern only when
    // the power of two changes, not every frame).
    if (samples_ > 0 && samples_ != scene_->options().samples) {
        scene_->setSamples(samples_);
        uploadNeeded_ = true;
    }
    if (samples_ == 0) {
        const int faceSegments = adaptiveFaceSegments(*scene_, draw_.camera, swapchain_.extent.height, options_.segmentPixels);
        if (scene_->options().samples != 0 || faceSegments != scene_->options().faceSegments) {
            scene_->setFaceSegments(faceSegments);
            uploadNeeded_ = true;
        }
    }
    if (options_.animate) {
        animationTime_ += 1.0 / 30;
        scene_->setBasePositions(animatedPositions(scene_->mesh().positions, scene_->center(), scene_->radius(), animationTime_));
        uploadNeeded_ = true;
    }
    if (uploadNeeded_) {
        renderer_->upload(*scene_);
        uploadNeeded_ = false;
    }
    if (autoRange_) draw_.range = colourRange(*scene_, draw_.shading);

    ImGui_ImplVulkan_NewFrame();
    ImGui_ImplGlfw_NewFrame();
    ImGui::NewFrame();
    drawPanel(averageFrame_);
    ImGui::Render();
    if (!renderFrame()) resized_ = true;
}

int App::run() {
    using Clock = std::chrono::steady_clock;
    glfwGetCursorPos(window_, &lastX_, &lastY_);
    int frames = 0;
    double total = 0;
    auto last = Clock::now();
    while (!glfwWindowShouldClose(window_)) {
        glfwPollEvents();
        handleMouse();
        frame();
        const auto now = Clock::now();
        const double seconds = std::chrono::duration<double>(now - last).count();
        last = now;
        averageFrame_ = frames == 0 ? seconds : 0.9 * averageFrame_ + 0.1 * seconds;
        total += seconds;
        ++frames;
        if (options_.frames > 0 && frames >= options_.frames) break;
    }
    vkDeviceWaitIdle(renderer_->device());
    std::printf("osdg2-viewer: %d frames, average frame time %.2f ms (%s, %ux%u)\n", frames, 1000 * total / std::max(1, frames),
                renderer_->deviceName().c_str(), swapchain_.extent.width, swapchain_.extent.height);
    return renderer_->validationErrors() > 0 ? 4 : 0;
}

}  // namespace

int runWindow(Options options) {
    App app(std::move(options));
    return app.run();
}

}  // namespace osdg2::viewer
