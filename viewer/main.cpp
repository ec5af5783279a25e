// osdg2-viewer: draws a Catmull-Clark surface with osdg2's biseptic G2 end
// caps (and OpenSubdiv's Gregory end caps beside it) with curvature-revealing
// shading. Headless (--screenshot, --bench) or in a GLFW window.
#include "options.h"
#include "osdg2/far/output_file.h"
#include "renderer.h"
#include "scene.h"

#include "osdg2/osd/adaptive_tessellation.h"
#include "osdg2/osd/tessellation.h"

#define STB_IMAGE_WRITE_IMPLEMENTATION
#include <stb_image_write.h>

#include <sys/resource.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <iostream>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

namespace osdg2::viewer {

namespace {

class UsageError : public std::runtime_error {
public:
    using std::runtime_error::runtime_error;
};

const char* kUsage =
    "usage: osdg2-viewer [MESH.obj] [--shading plain|mean|gauss|kmax|zebra|isophote|patches]\n"
    "                    [--screenshot OUT.png] [--size WxH] [--compare gregory] [--surface g2|gregory]\n"
    "                    [--camera AZ,EL,DIST] [--look-at X,Y,Z | --focus-vertex V] [--fov DEG] [--up y|z]\n"
    "                    [--level N] [--variant V] [--tess N|auto] [--segment-pixels P] [--msaa 1|4]\n"
    "                    [--tessellator cpu|vulkan]\n"
    "                    [--range R] [--stripes K]\n"
    "                    [--stripe-direction X,Y,Z] [--bands N] [--cage] [--markers] [--patch-edges]\n"
    "                    [--no-legend] [--animate] [--frames N] [--list-evs] [--validate]\n"
    "       osdg2-viewer --bench [MESH.obj]\n";

std::vector<double> parseNumbers(const std::string& text, std::size_t count, const std::string& flag) {
    std::vector<double> values;
    std::stringstream stream(text);
    std::string item;
    while (std::getline(stream, item, ',')) {
        char* end = nullptr;
        const double value = std::strtod(item.c_str(), &end);
        if (item.empty() || *end != '\0' || !std::isfinite(value)) throw UsageError(flag + ": bad number '" + item + "'");
        values.push_back(value);
    }
    if (values.size() != count) throw UsageError(flag + ": expected " + std::to_string(count) + " comma-separated numbers");
    return values;
}

int parseInt(const std::string& text, const std::string& flag, int lo, int hi) {
    char* end = nullptr;
    const long value = std::strtol(text.c_str(), &end, 10);
    if (text.empty() || *end != '\0' || value < lo || value > hi)
        throw UsageError(flag + ": expected an integer in " + std::to_string(lo) + ".." + std::to_string(hi));
    return static_cast<int>(value);
}

Options parseOptions(int argc, char** argv) {
    Options options;
    options.scene.samples = 0;  // 0: chosen below
    bool adaptive = false;      // --tess auto
    for (int i = 1; i < argc; ++i) {
        const std::string arg = argv[i];
        const auto value = [&]() -> std::string {
            if (i + 1 >= argc) throw UsageError(arg + " needs a value");
            return argv[++i];
        };
        if (arg == "--help" || arg == "-h") {
            std::cout << kUsage;
            std::exit(0);
        } else if (arg == "--shading") {
            const std::string name = value();
            if (!parseShading(name, options.draw.shading)) throw UsageError("--shading: unknown mode '" + name + "'");
        } else if (arg == "--screenshot") {
            options.screenshot = value();
        } else if (arg == "--size") {
            const std::string size = value();
            const std::size_t x = size.find('x');
            if (x == std::string::npos) throw UsageError("--size: expected WxH");
            options.width = parseInt(size.substr(0, x), "--size", 16, 8192);
            options.height = parseInt(size.substr(x + 1), "--size", 16, 8192);
        } else if (arg == "--compare") {
            const std::string with = value();
            if (with != "gregory") throw UsageError("--compare: only 'gregory' is known");
            options.draw.compare = true;
        } else if (arg == "--surface") {
            const std::string surface = value();
            if (surface == "g2" || surface == "osdg2") options.draw.surface = Surface::G2;
            else if (surface == "gregory") options.draw.surface = Surface::Gregory;
            else throw UsageError("--surface: expected g2 or gregory");
        } else if (arg == "--camera") {
            const std::vector<double> v = parseNumbers(value(), 3, arg);
            if (!(v[2] > 0)) throw UsageError("--camera: the distance must be positive");
            options.camera = Eigen::Vector3d(v[0], v[1], v[2]);
        } else if (arg == "--look-at") {
            const std::vector<double> v = parseNumbers(value(), 3, arg);
            options.lookAt = Eigen::Vector3d(v[0], v[1], v[2]);
        } else if (arg == "--focus-vertex") {
            options.focusVertex = parseInt(value(), arg, 0, 1 << 30);
        } else if (arg == "--fov") {
            options.draw.camera.fovY = parseInt(value(), arg, 5, 120);
        } else if (arg == "--up") {
            const std::string axis = value();
            if (axis != "y" && axis != "z") throw UsageError("--up: expected y or z");
            options.draw.camera.zUp = axis == "z";
        } else if (arg == "--level") {
            options.scene.isolationLevel = parseInt(value(), arg, 0, 10);
        } else if (arg == "--variant") {
            const std::string name = value();
            const std::optional<stencil::Variant> variant = stencil::parseVariant(name);
            if (!variant || *variant == stencil::Variant::Proxy) throw UsageError("--variant: expected fair-limit, fair or loop04");
            options.scene.variant = *variant;
        } else if (arg == "--tess") {
            const std::string level = value();
            if (level == "auto") {
                adaptive = true;
                options.scene.samples = 0;
            } else {
                options.scene.samples = parseInt(level, arg, 2, 64);
                adaptive = false;
            }
        } else if (arg == "--segment-pixels") {
            options.segmentPixels = parseInt(value(), arg, 1, 100);
        } else if (arg == "--msaa") {
            const std::string samples = value();
            if (samples != "1" && samples != "4") throw UsageError("--msaa: expected 1 or 4");
            options.msaa = samples == "1" ? 1 : 4;
        } else if (arg == "--tessellator") {
            const std::string name = value();
            if (name == "cpu") options.scene.tessellator = Tessellator::Cpu;
            else if (name == "vulkan") options.scene.tessellator = Tessellator::Vulkan;
            else throw UsageError("--tessellator: expected cpu or vulkan");
        } else if (arg == "--range") {
            options.draw.range = parseNumbers(value(), 1, arg)[0];
            if (!(options.draw.range > 0)) throw UsageError("--range: must be positive");
            options.rangeGiven = true;
        } else if (arg == "--stripes") {
            options.draw.stripes = parseInt(value(), arg, 1, 1000);
        } else if (arg == "--stripe-direction") {
            const std::vector<double> v = parseNumbers(value(), 3, arg);
            const Eigen::Vector3d d(v[0], v[1], v[2]);
            if (!(d.norm() > 0)) throw UsageError("--stripe-direction: must be nonzero");
            options.draw.stripeDirection = d.normalized();
        } else if (arg == "--bands") {
            options.draw.isophoteBands = parseInt(value(), arg, 1, 1000);
        } else if (arg == "--cage") {
            options.draw.cage = true;
        } else if (arg == "--markers") {
            options.draw.markers = true;
        } else if (arg == "--patch-edges") {
            options.draw.patchEdges = true;
        } else if (arg == "--no-legend") {
            options.draw.legend = false;
        } else if (arg == "--animate") {
            options.animate = true;
        } else if (arg == "--frames") {
            options.frames = parseInt(value(), arg, 1, 1000000);
        } else if (arg == "--bench") {
            options.bench = true;
        } else if (arg == "--list-evs") {
            options.listExtraordinary = true;
        } else if (arg == "--validate") {
            options.validate = true;
        } else if (!arg.empty() && arg[0] == '-') {
            throw UsageError("unknown option " + arg);
        } else if (options.meshPath.empty()) {
            options.meshPath = arg;
        } else {
            throw UsageError("more than one mesh given");
        }
    }
    // Without --tess: the window adapts to the screen; a screenshot (a still)
    // and the statistics take N = 12.
    const bool still = !options.screenshot.empty() || options.listExtraordinary;
    if (options.scene.samples == 0 && !adaptive && still) options.scene.samples = 12;
    return options;
}


// Encoded in memory (stbi_write_png does not check its fwrite), written
// through far::writeFileAtomically: no partial PNG on failure.
void writePng(const std::string& path, int width, int height, const std::vector<std::uint8_t>& rgba) {
    std::vector<std::uint8_t> rgb(static_cast<std::size_t>(width) * height * 3);
    for (std::size_t i = 0, n = static_cast<std::size_t>(width) * height; i < n; ++i)
        for (int c = 0; c < 3; ++c) rgb[3 * i + c] = rgba[4 * i + c];
    std::string png;
    const auto append = [](void* context, void* data, int size) {
        static_cast<std::string*>(context)->append(static_cast<const char*>(data), static_cast<std::size_t>(size));
    };
    if (!stbi_write_png_to_func(append, &png, width, height, 3, rgb.data(), width * 3))
        throw std::runtime_error(path + ": cannot encode the PNG");
    far::writeFileAtomically(path, [&](std::ostream& out) { out.write(png.data(), static_cast<std::streamsize>(png.size())); });
}

void printStatistics(const Scene& scene) {
    const std::array<int, 3> kinds = scene.patchesByKind(Surface::G2);
    std::printf("mesh: %s (%d faces, %zu vertices), isolation level %d, tessellation %s %d, "
                "watertight: %zu vertices, %zu triangles (%s)\n",
                scene.mesh().name.c_str(), scene.mesh().faceCount(), scene.mesh().positions.size(),
                scene.table(Surface::G2).GetIsolationLevel(),
                scene.options().samples > 0 ? "N =" : "adaptive, face segments",
                scene.options().samples > 0 ? scene.options().samples : scene.options().faceSegments,
                scene.surface(Surface::G2).vertices.size(), scene.triangleCount(Surface::G2),
                tessellatorName(scene.tessellator()));
    std::printf("patches: %d (regular %d, biseptic %d, gregory %d)\n", kinds[0] + kinds[1] + kinds[2], kinds[0], kinds[1],
                kinds[2]);
    std::printf("extraordinary vertices:");
    for (const auto& [valence, count] : scene.extraordinaryByValence()) std::printf(" valence %d: %d", valence, count);
    std::printf("\n");
}

int runScreenshot(const Options& options) {
    Renderer renderer({}, false, options.validate, options.msaa ? options.msaa : 4);  // a still: 4x by default
    Scene scene(loadMesh(options), options.scene, computeOn(renderer, options.scene));
    renderer.resize(static_cast<std::uint32_t>(options.width), static_cast<std::uint32_t>(options.height));
    DrawSettings draw = options.draw;
    const double aspect = static_cast<double>(options.width) / (draw.compare ? 2 : 1) / options.height;
    draw.camera = initialCamera(scene, options, aspect);
    if (options.scene.samples == 0)
        scene.setFaceSegments(adaptiveFaceSegments(scene, draw.camera, options.height, options.segmentPixels));
    renderer.upload(scene);
    if (!options.rangeGiven) draw.range = colourRange(scene, draw.shading);
    const std::vector<std::uint8_t> pixels = renderer.renderToPixels(scene, draw);
    writePng(options.screenshot, options.width, options.height, pixels);
    std::printf("osdg2-viewer: wrote %s (%dx%d, %s%s", options.screenshot.c_str(), options.width, options.height,
                shadingName(draw.shading), draw.compare ? ", osdg2 | gregory" : "");
    if (isCurvatureMap(draw.shading)) std::printf(", colour range +-%.4g", draw.range);
    if (scene.options().samples == 0)
        std::printf(", adaptive tessellation S = %d: %zu triangles", scene.options().faceSegments, scene.triangleCount(Surface::G2));
    std::printf(", camera %.1f,%.1f at %.4g from %.4g,%.4g,%.4g, tessellator %s%s%s)\n", draw.camera.azimuth,
                draw.camera.elevation, draw.camera.distance, draw.camera.target.x(), draw.camera.target.y(),
                draw.camera.target.z(), tessellatorName(scene.tessellator()),
                scene.tessellatorDevice().empty() ? "" : " on ", scene.tessellatorDevice().c_str());
    return renderer.validationErrors() > 0 ? 4 : 0;
}

// Frames per second at 1280x720, offscreen, zebra: at the adaptive level
// for this view and at uniform levels, static (the draw alone: nothing is
// re-tessellated or uploaded) and animated (the cage moves: tessellation,
// upload, draw), with the milliseconds of each phase; readback is what a
// screenshot adds to a frame.
struct Phases {
    double tessellate = 0, upload = 0, draw = 0, readback = 0;  // seconds per frame
    double drawCpu = 0;  // the process's CPU seconds per static frame (every thread, lavapipe's too)
};

double cpuSeconds() {
    rusage usage{};
    getrusage(RUSAGE_SELF, &usage);
    return usage.ru_utime.tv_sec + 1e-6 * usage.ru_utime.tv_usec + usage.ru_stime.tv_sec + 1e-6 * usage.ru_stime.tv_usec;
}

template <class F>
double secondsOf(F&& run) {
    const auto start = std::chrono::steady_clock::now();
    run();
    return std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
}

Phases benchLevel(Renderer& renderer, Scene& scene, DrawSettings draw) {
    Phases phases;
    renderer.upload(scene);
    renderer.renderAndWait(scene, draw);  // warm-up
    // Static frames: at least 3, up to 20 or about 2 s.
    int frames = 0;
    double total = 0;
    const double cpu = cpuSeconds();
    while (frames < 3 || (frames < 20 && total < 2.0)) {
        draw.camera.azimuth += 1;
        total += secondsOf([&] { renderer.renderAndWait(scene, draw); });
        ++frames;
    }
    phases.draw = total / frames;
    phases.drawCpu = (cpuSeconds() - cpu) / frames;
    phases.readback = std::max(0.0, secondsOf([&] { renderer.renderToPixels(scene, draw); }) - phases.draw);
    constexpr int kAnimatedFrames = 3;
    for (int f = 0; f < kAnimatedFrames; ++f) {
        const std::vector<Eigen::Vector3d> positions =
            animatedPositions(scene.mesh().positions, scene.center(), scene.radius(), 0.1 * (f + 1));
        phases.tessellate += secondsOf([&] { scene.setBasePositions(positions); }) / kAnimatedFrames;
        phases.upload += secondsOf([&] { renderer.upload(scene); }) / kAnimatedFrames;
        renderer.renderAndWait(scene, draw);
    }
    return phases;
}

int runBench(Options options) {
    if (options.meshPath.empty()) {
        options.meshPath = std::string(OSDG2_SHAPES_DIR) + "/catmark_car.obj";
    }
    const far::Mesh mesh = loadMesh(options);
    Renderer renderer({}, false, false, options.msaa);
    renderer.resize(1280, 720);
    const char* threads = std::getenv("LP_NUM_THREADS");
    std::printf("osdg2-viewer bench: %s, 1280x720, zebra, %dx MSAA, device %s, LP_NUM_THREADS=%s\n", mesh.name.c_str(),
                renderer.msaa(), renderer.deviceName().c_str(), threads ? threads : "(unset)");
    SceneOptions sceneOptions = options.scene;
    sceneOptions.needGregory = false;
    sceneOptions.samples = 0;
    Scene scene(mesh, sceneOptions, computeOn(renderer, sceneOptions));
    std::printf("tessellator: %s%s%s%s\n", tessellatorName(scene.tessellator()),
                scene.tessellatorDevice().empty() ? "" : ", compute device ", scene.tessellatorDevice().c_str(),
                scene.deviceVertices(Surface::G2) ? " (the renderer's; drawn from the compute buffer)" : "");
    DrawSettings draw = options.draw;
    draw.shading = Shading::Zebra;
    draw.camera = initialCamera(scene, options, 1280.0 / 720.0);
    const int automatic = adaptiveFaceSegments(scene, draw.camera, 720, options.segmentPixels);
    std::printf("%-22s %10s %10s %14s %10s %8s %12s %11s %11s %13s\n", "level", "triangles", "vertices", "tessellate ms",
                "upload ms", "draw ms", "draw cpu ms", "readback ms", "static fps", "animated fps");
    for (int level : {0, 4, 8}) {
        char name[64];
        if (level == 0) {
            scene.setFaceSegments(automatic);
            std::snprintf(name, sizeof name, "auto (S = %d, %g px)", automatic, options.segmentPixels);
        } else {
            scene.setSamples(level);
            std::snprintf(name, sizeof name, "N = %d", level);
        }
        const Phases p = benchLevel(renderer, scene, draw);
        std::printf("%-22s %10zu %10zu %14.1f %10.1f %8.1f %12.1f %11.1f %11.1f %13.2f\n", name,
                    scene.triangleCount(Surface::G2), scene.pattern(Surface::G2).vertices.size(), 1e3 * p.tessellate,
                    1e3 * p.upload, 1e3 * p.draw, 1e3 * p.drawCpu, 1e3 * p.readback, 1 / p.draw,
                    1 / (p.tessellate + p.upload + p.draw));
        std::fflush(stdout);
    }
    std::printf("aims (issue 16, default level): static >= 30 fps, animated >= 10 fps\n");
    return 0;
}

}  // namespace

far::Mesh loadMesh(const Options& options) {
    return options.meshPath.empty() ? far::defaultMesh() : far::readObj(options.meshPath);
}

Camera initialCamera(const Scene& scene, const Options& options, double aspect) {
    Camera camera = options.draw.camera;
    camera.target = scene.center();
    const double framed = framingDistance(scene.radius(), camera.fovY, aspect);
    camera.distance = framed;
    if (options.lookAt) camera.target = *options.lookAt;
    if (options.focusVertex >= 0) {
        if (options.focusVertex >= static_cast<int>(scene.mesh().positions.size()))
            throw UsageError("--focus-vertex: the cage has " + std::to_string(scene.mesh().positions.size()) + " vertices");
        Eigen::Vector3d position, normal;
        scene.limitFrame(options.focusVertex, position, normal);
        camera.target = position;
        // Look down the surface normal, tilted a little, from close by.
        // In the orbit's frame (y up, or z up with -y as the azimuth origin).
        const Eigen::Vector3d n = camera.zUp ? Eigen::Vector3d(normal.x(), normal.z(), -normal.y()) : normal;
        camera.azimuth = std::atan2(n.x(), n.z()) * 180 / 3.14159265358979323846 + 10;
        camera.elevation = std::asin(std::clamp(n.y(), -1.0, 1.0)) * 180 / 3.14159265358979323846 + 10;
        camera.distance = 0.25 * framed;
    }
    if (options.camera) {
        camera.azimuth = options.camera->x();
        camera.elevation = options.camera->y();
        camera.distance = options.camera->z() * framed;
    }
    return camera;
}

std::shared_ptr<vk::Context> computeOn(const Renderer& renderer, const SceneOptions& options) {
    if (options.tessellator != Tessellator::Vulkan) return nullptr;
    try {
        return vk::Context::adopt(renderer.externalDevice());
    } catch (const vk::Error& error) {
        std::fprintf(stderr, "osdg2-viewer: compute on the renderer's device failed (%s); using a context of its own\n",
                     error.what());
        return nullptr;
    }
}

int adaptiveFaceSegments(const Scene& scene, const Camera& camera, double viewHeight, double segmentPixels) {
    const double pixelsPerUnit = viewHeight / (2 * camera.distance * std::tan(camera.fovY * 3.14159265358979323846 / 360));
    return osd::faceSegmentsFor(scene.faceSize() * pixelsPerUnit, segmentPixels, 64);
}

double colourRange(const Scene& scene, Shading shading) {
    switch (shading) {
    case Shading::Mean: return scene.defaultRange(0);
    case Shading::Gauss: return scene.defaultRange(1);
    case Shading::KMax: return scene.defaultRange(2);
    default: return 1;
    }
}

}  // namespace osdg2::viewer

int main(int argc, char** argv) {
    using namespace osdg2::viewer;
    try {
        const Options options = parseOptions(argc, argv);
        if (options.listExtraordinary) {
            const Scene scene(loadMesh(options), options.scene);
            printStatistics(scene);
            for (const Scene::ExtraordinaryVertex& ev : scene.extraordinaryVertices()) {
                const Eigen::Vector3d& p = scene.mesh().positions[ev.vertex];
                std::printf("vertex %d valence %d%s at %.6g,%.6g,%.6g\n", ev.vertex, ev.valence, ev.onCrease ? " (crease)" : "",
                            p.x(), p.y(), p.z());
            }
            return 0;
        }
        if (options.bench) return runBench(options);
        if (!options.screenshot.empty()) return runScreenshot(options);
        return runWindow(options);
    } catch (const UsageError& error) {
        std::fprintf(stderr, "osdg2-viewer: %s\n%s", error.what(), kUsage);
        return 2;
    } catch (const osdg2::far::InputError& error) {
        std::fprintf(stderr, "osdg2-viewer: %s\n", error.what());
        return 1;
    } catch (const std::exception& error) {
        std::fprintf(stderr, "osdg2-viewer: %s\n", error.what());
        return 1;
    }
}
