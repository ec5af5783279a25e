// The viewer's command line (viewer/main.cpp parses it; window.cpp reads it).
#pragma once

#include "renderer.h"
#include "scene.h"

#include <memory>
#include <optional>
#include <string>

namespace osdg2::viewer {

struct Options {
    std::string meshPath;  // empty: the embedded default mesh
    SceneOptions scene;
    DrawSettings draw;
    bool rangeGiven = false;
    std::string screenshot;  // empty: window mode
    int width = 1280, height = 720;
    // Camera: azimuth, elevation (degrees), distance relative to the framed distance.
    std::optional<Eigen::Vector3d> camera;
    std::optional<Eigen::Vector3d> lookAt;
    int focusVertex = -1;
    int frames = 0;  // window: render this many frames and exit
    // Adaptive tessellation (scene.samples = 0): segments of about this many
    // pixels across the ptex faces at the camera's target.
    double segmentPixels = 8;
    int msaa = 0;  // --msaa 1|4; 0: screenshots 4, the window and --bench automatic (Renderer)
    bool animate = false;
    bool bench = false;
    bool listExtraordinary = false;
    bool validate = false;
};

// Loads the mesh and builds the scene (the Gregory table too: compare mode
// and the window's toggle need it).
far::Mesh loadMesh(const Options& options);
// The camera the options ask for, framing the scene by default.
Camera initialCamera(const Scene& scene, const Options& options, double aspect);
// The curvature range: the flag's, or the scene's default for the mode.
double colourRange(const Scene& scene, Shading shading);
// Compute on the renderer's device (vk::Context::adopt), so that the scene
// tessellates into buffers the renderer draws; null for the CPU tessellator
// or when adopting fails (the scene then makes a context of its own).
std::shared_ptr<vk::Context> computeOn(const Renderer& renderer, const SceneOptions& options);
// The adaptive level for a view `viewHeight` pixels high: the power of two
// (2..64) whose segments across a ptex face at the camera's target come
// closest to `segmentPixels`.
int adaptiveFaceSegments(const Scene& scene, const Camera& camera, double viewHeight, double segmentPixels);

int runWindow(Options options);

}  // namespace osdg2::viewer
