// osdg2-viewer end to end: headless screenshots on lavapipe (size, coverage,
// modes differ, split view), golden images, and the window path under
// xvfb-run. Regenerate the golden images with
//   OSDG2_UPDATE_GOLDEN=1 build/bin/viewer_test --gtest_filter='*Golden*'
#include "run_tool.h"

#include <gtest/gtest.h>

#define STB_IMAGE_IMPLEMENTATION
#include <stb_image.h>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <string>
#include <vector>

namespace {

const std::string kViewer = OSDG2_VIEWER_BINARY;
const std::string kMeshDir = OSDG2_MESH_DIR;
// The bishop at one isolation level (3): the tests here are about drawing,
// and its creases' full depth (level 6) takes eight times the patches.
const std::string kGoldenDir = OSDG2_GOLDEN_DIR;

using osdg2::test::ToolRun;

// Runs a shell command with lavapipe selected (unless the caller chose a
// driver), stderr folded into the output.
ToolRun run(const std::string& command) {
    if (!std::getenv("VK_ICD_FILENAMES") && !std::getenv("VK_DRIVER_FILES"))
        setenv("VK_ICD_FILENAMES", "/usr/share/vulkan/icd.d/lvp_icd.x86_64.json", 1);
    // In the ASan build the viewer would report the allocations of the Vulkan
    // driver, which the loader unloads at vkDestroyInstance, so they cannot be
    // attributed or suppressed: leak checking is off for the viewer process
    // (address errors still abort it); this test process keeps it.
    static const bool leakCheckOff = [] {
        const char* options = std::getenv("ASAN_OPTIONS");
        setenv("OSDG2_VIEWER_ASAN_OPTIONS", ((options ? std::string(options) + ":" : "") + "detect_leaks=0").c_str(), 1);
        return true;
    }();
    (void)leakCheckOff;
    return osdg2::test::runCommand("ASAN_OPTIONS=\"$OSDG2_VIEWER_ASAN_OPTIONS\" " + command);
}

struct Image {
    int width = 0, height = 0;
    std::vector<unsigned char> rgb;
    const unsigned char* at(int x, int y) const { return &rgb[3 * (static_cast<std::size_t>(y) * width + x)]; }
};

Image readPng(const std::string& path) {
    Image image;
    int channels = 0;
    unsigned char* data = stbi_load(path.c_str(), &image.width, &image.height, &channels, 3);
    if (!data) return image;
    image.rgb.assign(data, data + static_cast<std::size_t>(image.width) * image.height * 3);
    stbi_image_free(data);
    return image;
}

std::string temporaryPath(const std::string& name) {
    return (std::filesystem::temp_directory_path() / ("osdg2_viewer_test_" + std::to_string(::getpid()) + "_" + name)).string();
}

// Renders `args` into a PNG of the given size and reads it back; the
// viewer's output in `log` when asked, `environment` before the command.
Image screenshot(const std::string& args, const std::string& name, int width = 160, int height = 120,
                 std::string* log = nullptr, const std::string& environment = "") {
    const std::string path = temporaryPath(name + ".png");
    const ToolRun result = run(environment + kViewer + " " + args + " --screenshot " + path + " --size " +
                               std::to_string(width) + "x" + std::to_string(height));
    EXPECT_EQ(result.exitCode, 0) << result.output;
    if (log) *log = result.output;
    Image image = readPng(path);
    std::filesystem::remove(path);
    return image;
}

// At most this share of the pixels may be off by more than 16/255 (golden
// images, and pictures that should be the same).
constexpr double kGoldenTolerance = 0.01;

// The golden-image measure: the share of pixels whose largest channel
// differs by more than 16/255, comparing a(x, y) with b(x + dx, y + dy) where
// both exist (dx, dy: the one-pixel-shift negative control).
double shareOfPixelsOff(const Image& a, const Image& b, int dx = 0, int dy = 0) {
    if (a.width != b.width || a.height != b.height || a.rgb.empty()) return 1.0;
    std::size_t off = 0, compared = 0;
    for (int y = std::max(0, -dy); y < a.height - std::max(0, dy); ++y)
        for (int x = std::max(0, -dx); x < a.width - std::max(0, dx); ++x) {
            int largest = 0;
            for (int c = 0; c < 3; ++c) largest = std::max(largest, std::abs(int(a.at(x, y)[c]) - int(b.at(x + dx, y + dy)[c])));
            off += largest > 16;
            ++compared;
        }
    return static_cast<double>(off) / static_cast<double>(compared);
}

// Mean absolute difference per channel (0..255) over a region of columns.
double meanAbsDifference(const Image& a, const Image& b, int x0 = 0, int x1 = -1) {
    if (a.width != b.width || a.height != b.height || a.rgb.empty()) return 255;
    if (x1 < 0) x1 = a.width;
    double sum = 0;
    for (int y = 0; y < a.height; ++y)
        for (int x = x0; x < x1; ++x)
            for (int c = 0; c < 3; ++c) sum += std::abs(int(a.at(x, y)[c]) - int(b.at(x, y)[c]));
    return sum / (3.0 * a.height * (x1 - x0));
}

// Share of pixels that differ from the corner pixel (the background).
double coverage(const Image& image) {
    const unsigned char* background = image.at(0, 0);
    std::size_t covered = 0;
    for (int y = 0; y < image.height; ++y)
        for (int x = 0; x < image.width; ++x) {
            const unsigned char* p = image.at(x, y);
            if (std::abs(p[0] - background[0]) + std::abs(p[1] - background[1]) + std::abs(p[2] - background[2]) > 6) ++covered;
        }
    return static_cast<double>(covered) / (static_cast<double>(image.width) * image.height);
}

// === Headless screenshots

TEST(ViewerScreenshot, HasTheRequestedSize) {
    const Image image = screenshot("--shading plain", "size", 203, 117);
    EXPECT_EQ(image.width, 203);
    EXPECT_EQ(image.height, 117);
}

TEST(ViewerScreenshot, ModelCoversAPlausibleShare) {
    for (const std::string& mesh : {std::string(), kMeshDir + "/catmark_bishop.obj --level 3 --up z", kMeshDir + "/catmark_torus.obj"}) {
        const Image image = screenshot(mesh + " --shading plain", "coverage");
        const double share = coverage(image);
        EXPECT_GT(share, 0.08) << mesh;
        EXPECT_LT(share, 0.9) << mesh;
    }
}

TEST(ViewerScreenshot, ShadingModesDiffer) {
    const std::vector<std::string> modes = {"plain", "mean", "gauss", "kmax", "zebra", "isophote", "patches"};
    std::vector<Image> images;
    for (const std::string& mode : modes) images.push_back(screenshot("--shading " + mode, mode));
    for (std::size_t a = 0; a < modes.size(); ++a)
        for (std::size_t b = a + 1; b < modes.size(); ++b)
            EXPECT_GT(meanAbsDifference(images[a], images[b]), 1.0) << modes[a] << " vs " << modes[b];
}

TEST(ViewerScreenshot, CompareShowsBothSurfaces) {
    // Split view, one camera: left osdg2, right Gregory. In patch colours the
    // halves differ where the caps differ (biseptic vs Gregory).
    const Image image = screenshot("--shading patches --compare gregory", "compare", 320, 120);
    ASSERT_EQ(image.width, 320);
    Image left, right;
    left.width = right.width = 160;
    left.height = right.height = 120;
    for (int y = 0; y < 120; ++y)
        for (int x = 0; x < 160; ++x)
            for (int c = 0; c < 3; ++c) {
                left.rgb.push_back(image.at(x, y)[c]);
                right.rgb.push_back(image.at(x + 160, y)[c]);
            }
    EXPECT_GT(coverage(left), 0.08);
    EXPECT_GT(coverage(right), 0.08);
    EXPECT_GT(meanAbsDifference(left, right), 0.5);
}

TEST(ViewerScreenshot, OverlaysAndFocusChangeTheImage) {
    const Image plain = screenshot("--shading plain", "plain");
    const Image overlays = screenshot("--shading plain --cage --markers", "overlays");
    EXPECT_GT(meanAbsDifference(plain, overlays), 0.5);
    const Image focused = screenshot("--shading plain --focus-vertex 0", "focused");
    EXPECT_GT(coverage(focused), 0.5);  // close up: the surface fills most of the view
}

// The viewer says which tessellator drew the picture; "vulkan" only when the
// compute context opened (otherwise it notes the fallback and draws with the CPU).
bool tessellatedOnVulkan(const std::string& log) {
    return log.find("tessellator vulkan on ") != std::string::npos &&
           log.find("tessellating on the CPU") == std::string::npos;
}

TEST(ViewerScreenshot, CpuAndVulkanTessellatorsAgree) {
    // One tessellation pattern (watertight at the bishop's T-junctions),
    // evaluated by osd::tessellate or the compute shaders: the same picture,
    // and the Vulkan one really from the compute shaders.
    const std::string args = kMeshDir + "/catmark_bishop.obj --level 3 --up z --shading mean --range 8 --tess 6";
    std::string cpuLog, vulkanLog;
    const Image cpu = screenshot(args + " --tessellator cpu", "tessellator_cpu", 160, 120, &cpuLog);
    const Image vulkan = screenshot(args + " --tessellator vulkan", "tessellator_vulkan", 160, 120, &vulkanLog);
    EXPECT_GT(coverage(cpu), 0.08);
    EXPECT_TRUE(tessellatedOnVulkan(vulkanLog)) << vulkanLog;
    // Negative control: the CPU tessellator's picture fails the check. (The
    // renderer and the compute context share one device selection, so a
    // missing compute device can no longer be forced while the renderer runs.)
    EXPECT_FALSE(tessellatedOnVulkan(cpuLog)) << cpuLog;
    EXPECT_LE(shareOfPixelsOff(cpu, vulkan), kGoldenTolerance);
}

// The screenshot is written whole or not at all: a read-only folder, a full
// disk, an occupied name each give one line naming the PNG and exit 1, and
// leave nothing behind.
TEST(ViewerScreenshot, FailedWriteLeavesNoFile) {
    if (!std::getenv("VK_ICD_FILENAMES") && !std::getenv("VK_DRIVER_FILES"))
        setenv("VK_ICD_FILENAMES", "/usr/share/vulkan/icd.d/lvp_icd.x86_64.json", 1);
    const std::string command = "ASAN_OPTIONS=detect_leaks=0 " + kViewer + " --shading zebra --size 320x240 --screenshot {out}";
    for (const osdg2::test::FailingFolder kind :
         {osdg2::test::FailingFolder::ReadOnly, osdg2::test::FailingFolder::Full, osdg2::test::FailingFolder::Occupied})
        osdg2::test::expectCleanFailure(osdg2::test::runWithFailingFolder(kind, command, "shot.png"), kind,
                                        "screenshot, folder kind " + std::to_string(static_cast<int>(kind)));
    const std::string path = temporaryPath("written.png");
    EXPECT_EQ(run(kViewer + " --shading zebra --size 320x240 --screenshot " + path).exitCode, 0);
    EXPECT_GT(std::filesystem::file_size(path), 8192u);  // larger than the full disk
    std::filesystem::remove(path);
}

TEST(ViewerScreenshot, BadArgumentsExit2) {
    EXPECT_EQ(run(kViewer + " --shading nope --screenshot /dev/null").exitCode, 2);
    EXPECT_EQ(run(kViewer + " --size 10 --screenshot /dev/null").exitCode, 2);
    EXPECT_EQ(run(kViewer + " --camera 1,2 --screenshot /dev/null").exitCode, 2);
    EXPECT_EQ(run(kViewer + " /nonexistent.obj --screenshot /tmp/x.png").exitCode, 1);
}

TEST(ViewerScreenshot, AdaptiveTessellationAndTheDeviceVariable) {
    // --tess auto: the level for the view's size (here segments of about
    // 4 px), drawn from the compute buffer: close to a fine uniform picture
    // (the bishop at 400x300); with 16 px segments (a coarser level) farther.
    const std::string args = kMeshDir + "/catmark_bishop.obj --level 3 --up z --shading mean --range 8";
    const Image adaptive = screenshot(args + " --tess auto --segment-pixels 4", "tess_auto", 400, 300);
    const Image fine = screenshot(args + " --tess 12", "tess_12", 400, 300);
    const Image coarse = screenshot(args + " --tess auto --segment-pixels 16", "tess_auto_16", 400, 300);
    EXPECT_GT(coverage(adaptive), 0.08);
    const double adaptiveDifference = meanAbsDifference(adaptive, fine), coarseDifference = meanAbsDifference(coarse, fine);
    std::printf("mean absolute difference from --tess 12: --tess auto %.2f, with 16 px segments %.2f\n",
                adaptiveDifference, coarseDifference);
    EXPECT_LT(adaptiveDifference, 1.5);
    EXPECT_GT(coarseDifference, 1.5 * adaptiveDifference);
    // The renderer picks its device by OSDG2_VK_DEVICE, as vk::Context does:
    // the name of the only device works, a name that matches none fails in one line.
    const ToolRun named = run("OSDG2_VK_DEVICE=llvmpipe " + kViewer + " --size 64x48 --screenshot " + temporaryPath("named.png"));
    EXPECT_EQ(named.exitCode, 0) << named.output;
    const ToolRun none = run("OSDG2_VK_DEVICE=no-such-device " + kViewer + " --size 64x48 --screenshot " + temporaryPath("none.png"));
    EXPECT_EQ(none.exitCode, 1) << none.output;
    EXPECT_NE(none.output.find("OSDG2_VK_DEVICE=no-such-device matches no device"), std::string::npos) << none.output;
}

// === Golden images (160x120, tests/golden)

struct Golden {
    const char* name;
    std::string args;
};

TEST(ViewerGolden, MatchWithinTolerance) {
    const std::vector<Golden> goldens = {
        {"default_zebra", "--shading zebra"},
        {"default_mean", "--shading mean --range 2"},
        {"bishop_patches", kMeshDir + "/catmark_bishop.obj --level 3 --up z --shading patches --patch-edges"},
        {"default_compare_isophote", "--shading isophote --compare gregory"},
    };
    const bool update = std::getenv("OSDG2_UPDATE_GOLDEN") != nullptr;
    for (const Golden& golden : goldens) {
        const std::string path = kGoldenDir + "/" + golden.name + ".png";
        if (update) {
            const ToolRun result = run(kViewer + " " + golden.args + " --screenshot " + path + " --size 160x120");
            EXPECT_EQ(result.exitCode, 0) << result.output;
            std::printf("updated %s\n", path.c_str());
            continue;
        }
        const Image expected = readPng(path);
        ASSERT_FALSE(expected.rgb.empty()) << "missing " << path << " (OSDG2_UPDATE_GOLDEN=1 regenerates it)";
        const Image actual = screenshot(golden.args, golden.name);
        // Rasterization details (driver, LLVM version) move a few edge
        // pixels; a camera moved by one pixel moves every edge and stripe.
        const double share = shareOfPixelsOff(expected, actual);
        const double shifted[4] = {shareOfPixelsOff(expected, actual, 1, 0), shareOfPixelsOff(expected, actual, -1, 0),
                                   shareOfPixelsOff(expected, actual, 0, 1), shareOfPixelsOff(expected, actual, 0, -1)};
        std::printf("[ %-24s ] pixels off by more than 16/255: %.4f; shifted by one pixel: %.4f %.4f %.4f %.4f\n",
                    golden.name, share, shifted[0], shifted[1], shifted[2], shifted[3]);
        EXPECT_LE(share, kGoldenTolerance) << golden.name;
        for (double control : shifted) EXPECT_GT(control, kGoldenTolerance) << golden.name << ": one pixel shift";
    }
}

// === Window (xvfb-run)

TEST(ViewerWindow, OpensRendersAndClosesUnderXvfb) {
    const bool ci = std::getenv("CI") && std::string(std::getenv("CI")) == "true";
    if (run("command -v xvfb-run").exitCode != 0) {
        if (ci) FAIL() << "xvfb-run is missing and CI=true";
        GTEST_SKIP() << "xvfb-run is not installed (apt-get install xvfb xauth)";
    }
    const ToolRun result =
        run("xvfb-run -a -s '-screen 0 1280x1024x24' " + kViewer + " --frames 8 --size 640x480 --shading zebra --compare gregory");
    EXPECT_EQ(result.exitCode, 0) << result.output;
    EXPECT_NE(result.output.find("average frame time"), std::string::npos) << result.output;
    const ToolRun animated = run("xvfb-run -a -s '-screen 0 1280x1024x24' " + kViewer + " --frames 4 --animate --tess 4");
    EXPECT_EQ(animated.exitCode, 0) << animated.output;
}

// Both paths under VK_LAYER_KHRONOS_validation: exit 4 and an
// "osdg2-viewer: validation:" line on any validation message.
TEST(ViewerValidation, NoValidationErrorsOffscreenAndInAWindow) {
    const bool ci = std::getenv("CI") && std::string(std::getenv("CI")) == "true";
    const ToolRun offscreen = run(kViewer + " --validate --shading zebra --compare gregory --cage --markers"
                                 " --size 320x200 --screenshot " + ::testing::TempDir() + "validated.png");
    if (offscreen.output.find("is not installed") != std::string::npos) {
        if (ci) FAIL() << "VK_LAYER_KHRONOS_validation is missing and CI=true: " << offscreen.output;
        GTEST_SKIP() << "VK_LAYER_KHRONOS_validation is not installed (apt-get install vulkan-validationlayers)";
    }
    EXPECT_EQ(offscreen.exitCode, 0) << offscreen.output;
    EXPECT_EQ(offscreen.output.find("validation:"), std::string::npos) << offscreen.output;
    if (run("command -v xvfb-run").exitCode != 0) {
        if (ci) FAIL() << "xvfb-run is missing and CI=true";
        GTEST_SKIP() << "xvfb-run is not installed (apt-get install xvfb xauth)";
    }
    const ToolRun window = run("xvfb-run -a -s '-screen 0 1280x1024x24' " + kViewer + " --validate --frames 4 --size 640x480");
    EXPECT_EQ(window.exitCode, 0) << window.output;
    EXPECT_EQ(window.output.find("validation:"), std::string::npos) << window.output;
}

}  // namespace
