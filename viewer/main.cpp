// osdg2-viewer: draws a Catmull-Clark surface with osdg2's biseptic G2 end
// caps (and OpenSubdiv's Gregory end caps beside it) with curvature-revealing
// shading. Headless (--screenshot, --bench) or in a GLFW window.
#include "options.h"
#include "osdg2/far/output_file.h"
#include "renderer.h"
#include "scene.h"

#define STB_IMAGE_WRITE_IMPLEMENTATION
#include <stb_image_write.h>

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
    "                    [--level N] [--variant V] [--tess N] [--tessellator cpu|vulkan] [--range R] [--stripes K]\n"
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
            options.scene.samples = parseInt(value(), arg, 2, 64);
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
    if (options.scene.samples == 0) options.scene.samples = options.bench ? 8 : 12;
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
    std::printf("mesh: %s (%d faces, %zu vertices), isolation level %d, tessellation N = %d per patch edge, "
                "watertight: %zu vertices, %zu triangles (%s)\n",
                scene.mesh().name.c_str(), scene.mesh().faceCount(), scene.mesh().positions.size(),
                scene.table(Surface::G2).GetIsolationLevel(), scene.options().samples,
                scene.surface(Surface::G2).vertices.size(), scene.surface(Surface::G2).indices.size() / 3,
                tessellatorName(scene.tessellator()));
    std::printf("patches: %d (regular %d, biseptic %d, gregory %d)\n", kinds[0] + kinds[1] + kinds[2], kinds[0], kinds[1],
                kinds[2]);
    std::printf("extraordinary vertices:");
    for (const auto& [valence, count] : scene.extraordinaryByValence()) std::printf(" valence %d: %d", valence, count);
    std::printf("\n");
}

int runScreenshot(const Options& options) {
    const Scene scene(loadMesh(options), options.scene);
    Renderer renderer({}, false, options.validate);
    renderer.resize(static_cast<std::uint32_t>(options.width), static_cast<std::uint32_t>(options.height));
    renderer.upload(scene);
    DrawSettings draw = options.draw;
    const double aspect = static_cast<double>(options.width) / (draw.compare ? 2 : 1) / options.height;
    draw.camera = initialCamera(scene, options, aspect);
    if (!options.rangeGiven) draw.range = colourRange(scene, draw.shading);
    const std::vector<std::uint8_t> pixels = renderer.renderToPixels(scene, draw);
    writePng(options.screenshot, options.width, options.height, pixels);
    std::printf("osdg2-viewer: wrote %s (%dx%d, %s%s", options.screenshot.c_str(), options.width, options.height,
                shadingName(draw.shading), draw.compare ? ", osdg2 | gregory" : "");
    if (isCurvatureMap(draw.shading)) std::printf(", colour range +-%.4g", draw.range);
    std::printf(", camera %.1f,%.1f at %.4g from %.4g,%.4g,%.4g, tessellator %s%s%s)\n", draw.camera.azimuth,
                draw.camera.elevation, draw.camera.distance, draw.camera.target.x(), draw.camera.target.y(),
                draw.camera.target.z(), tessellatorName(scene.tessellator()),
                scene.tessellatorDevice().empty() ? "" : " on ", scene.tessellatorDevice().c_str());
    return renderer.validationErrors() > 0 ? 4 : 0;
}

// Frames per second at 1280x720, offscreen, at a few tessellation levels,
// without and with cage animation (re-tessellation, Vulkan compute or CPU, +
// upload per frame).
int runBench(Options options) {
    if (options.meshPath.empty()) {
        options.meshPath = std::string(OSDG2_SHAPES_DIR) + "/catmark_car.obj";
    }
    using Clock = std::chrono::steady_clock;
    const far::Mesh mesh = loadMesh(options);
    Renderer renderer({}, false, false);
    renderer.resize(1280, 720);
    std::printf("osdg2-viewer bench: %s, 1280x720, zebra, device %s\n", mesh.name.c_str(), renderer.deviceName().c_str());
    std::printf("%8s %10s %12s %14s %16s\n", "samples", "triangles", "static fps", "animated fps", "tessellate ms");
    for (int samples : {4, 8, 16}) {
        SceneOptions sceneOptions = options.scene;
        sceneOptions.samples = samples;
        sceneOptions.needGregory = false;
        Scene scene(mesh, sceneOptions);
        if (samples == 4)
            std::printf("tessellator: %s%s%s\n", tessellatorName(scene.tessellator()),
                        scene.tessellatorDevice().empty() ? "" : ", compute device ", scene.tessellatorDevice().c_str());
        renderer.upload(scene);
        DrawSettings draw = options.draw;
        draw.shading = Shading::Zebra;
        draw.camera = initialCamera(scene, options, 1280.0 / 720.0);
        renderer.renderAndWait(scene, draw);  // warm-up
        const int staticFrames = 20;
        auto start = Clock::now();
        for (int f = 0; f < staticFrames; ++f) {
            draw.camera.azimuth += 1;
            renderer.renderAndWait(scene, draw);
        }
        const double staticSeconds = std::chrono::duration<double>(Clock::now() - start).count() / staticFrames;
        const int animatedFrames = 5;
        double tessellateSeconds = 0;
        start = Clock::now();
        for (int f = 0; f < animatedFrames; ++f) {
            const auto t0 = Clock::now();
            scene.setBasePositions(animatedPositions(mesh.positions, scene.center(), scene.radius(), 0.1 * f));
            tessellateSeconds += std::chrono::duration<double>(Clock::now() - t0).count();
            renderer.upload(scene);
            renderer.renderAndWait(scene, draw);
        }
        const double animatedSeconds = std::chrono::duration<double>(Clock::now() - start).count() / animatedFrames;
        std::printf("%8d %10zu %12.1f %14.2f %16.1f\n", samples, scene.surface(Surface::G2).indices.size() / 3,
                    1 / staticSeconds, 1 / animatedSeconds, 1000 * tessellateSeconds / animatedFrames);
        std::fflush(stdout);
    }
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
