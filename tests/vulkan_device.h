// The Vulkan device for the tests that run shaders: lavapipe unless the
// caller chose a driver or device (VK_ICD_FILENAMES, VK_DRIVER_FILES,
// OSDG2_VK_DEVICE), one vk::Context per process. Without a device the
// tests skip and print why, except under CI=true, where they fail.
#pragma once

#include "osdg2/vk/context.h"

#include <cstdio>
#include <cstdlib>
#include <memory>
#include <string>

namespace osdg2::test {

inline bool inCI() {
    const char* ci = std::getenv("CI");
    return ci && std::string(ci) == "true";
}

// The shared context, or null with the reason in `why`.
inline std::shared_ptr<vk::Context> vulkanContext(std::string& why) {
    static std::shared_ptr<vk::Context> shared;
    static std::string reason;
    static bool tried = false;
    if (!tried) {
        tried = true;
        const char* lavapipe = "/usr/share/vulkan/icd.d/lvp_icd.x86_64.json";
        if (!std::getenv("VK_ICD_FILENAMES") && !std::getenv("VK_DRIVER_FILES") && !std::getenv("OSDG2_VK_DEVICE")) {
            if (FILE* file = std::fopen(lavapipe, "r")) {
                std::fclose(file);
                setenv("VK_ICD_FILENAMES", lavapipe, 0);
            }
        }
        try {
            shared = vk::Context::create();
            std::printf("[ vulkan ] %s\n", shared->describe().c_str());
        } catch (const std::exception& error) {
            reason = error.what();
        }
    }
    why = reason;
    return shared;
}

}  // namespace osdg2::test

#define OSDG2_REQUIRE_VULKAN(ctx)                                                              \
    std::string vulkanWhy;                                                                     \
    const std::shared_ptr<osdg2::vk::Context> ctx = osdg2::test::vulkanContext(vulkanWhy);     \
    if (!ctx) {                                                                                \
        if (osdg2::test::inCI()) FAIL() << "no Vulkan device under CI=true: " << vulkanWhy;    \
        GTEST_SKIP() << "skipped, no Vulkan device: " << vulkanWhy;                            \
    }
