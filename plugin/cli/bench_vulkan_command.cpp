// osdg2 bench vulkan: the Vulkan back end against the scalar osdg2 CPU
// evaluator (osd::CpuEvaluator, one thread, the reference) and
// Osd::CpuEvaluator with OpenSubdiv's Gregory end caps, in one process on
// the same points: EvalPatches points per second (position + 1st
// derivatives, float, random and sorted by patch; every attribute), the
// stencil update per frame, tessellated vertices per second; on a small
// mesh and on a large one (the input refined uniformly), with the ratios the
// issue's aims name.
#include "command.h"

#include "osdg2/far/mesh.h"
#include "osdg2/far/patch_table.h"
#include "osdg2/osd/cpu_evaluator.h"
#include "osdg2/osd/tessellation.h"
#include "osdg2/vk/evaluator.h"

#include <opensubdiv/far/patchTableFactory.h>
#include <opensubdiv/far/stencilTableFactory.h>
#include <opensubdiv/osd/cpuEvaluator.h>
#include <opensubdiv/osd/cpuPatchTable.h>

#include <sys/resource.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <memory>
#include <random>

namespace osdg2::cli {

namespace {

namespace Far = OpenSubdiv::Far;
namespace Osd = OpenSubdiv::Osd;

// Wall seconds and the process's CPU seconds (every thread: lavapipe's too).
struct Timing {
    double wall = 1e300, cpu = 0;
};

double cpuSeconds() {
    rusage usage{};
    getrusage(RUSAGE_SELF, &usage);
    return usage.ru_utime.tv_sec + 1e-6 * usage.ru_utime.tv_usec + usage.ru_stime.tv_sec + 1e-6 * usage.ru_stime.tv_usec;
}

// The fastest of `repeats` runs of `run`, to see through the noise of a shared machine.
template <class F>
Timing best(int repeats, F&& run) {
    Timing fastest;
    for (int r = 0; r < repeats; ++r) {
        const double cpu = cpuSeconds();
        const auto start = std::chrono::steady_clock::now();
        run();
        const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
        if (wall < fastest.wall) fastest = {wall, cpuSeconds() - cpu};
    }
    return fastest;
}

void row(const char* what, Timing timing, double items, const char* unit) {
    std::printf("  %-62s %9.2f ms (cpu %8.2f ms) %8.2f M %s/s\n", what, 1e3 * timing.wall, 1e3 * timing.cpu,
                items / timing.wall / 1e6, unit);
}

void ratio(const char* what, double value, const char* aim) {
    std::printf("  %-62s %6.2fx   (aim %s)\n", what, value, aim);
}

// Random ptex faces and (u, v), the same for every evaluator; and the same
// points sorted by patch.
struct Points {
    std::vector<Osd::PatchCoord> random, sorted;
};
Points makePoints(const far::PatchTable& table, int numPoints) {
    const far::PatchMap patchMap(table);
    std::mt19937 generator(7);
    std::uniform_real_distribution<double> unit(0.0, 1.0);
    Points points;
    points.random.reserve(numPoints);
    while (static_cast<int>(points.random.size()) < numPoints) {
        const int face = std::min(static_cast<int>(unit(generator) * table.GetNumPtexFaces()), table.GetNumPtexFaces() - 1);
        const float u = static_cast<float>(unit(generator)), v = static_cast<float>(unit(generator));
        const far::PatchMap::Handle* handle = patchMap.FindPatch(face, u, v);
        if (handle) points.random.emplace_back(*handle, u, v);  // the osdg2 patch index is Far's global index
    }
    points.sorted = points.random;
    std::stable_sort(points.sorted.begin(), points.sorted.end(), [](const Osd::PatchCoord& a, const Osd::PatchCoord& b) {
        return a.handle.patchIndex < b.handle.patchIndex;
    });
    return points;
}

// The CPU figures the device is compared with.
struct CpuFigures {
    Timing first, firstSorted, stencils, tessellate;
    std::size_t tessellatedVertices = 0;
};

CpuFigures benchCpu(const far::Mesh& mesh, const far::PatchTable& table, const Points& points, int tessellationLevel,
                    int repeats) {
    CpuFigures figures;
    const int numPoints = static_cast<int>(points.random.size());
    const int numBase = static_cast<int>(mesh.positions.size());
    std::vector<float> base(3 * numBase);
    for (int v = 0; v < numBase; ++v)
        for (int c = 0; c < 3; ++c) base[3 * v + c] = static_cast<float>(mesh.positions[v][c]);
    const Osd::BufferDescriptor desc3(0, 3, 3);
    std::vector<float> controlPoints(3 * static_cast<std::size_t>(table.GetNumControlPoints()));
    figures.stencils = best(repeats, [&] {
        osd::CpuEvaluator::EvalStencils<float>(base.data(), desc3, controlPoints.data(), desc3,
                                               table.GetControlPointStencilTable());
    });
    std::vector<float> out(3 * static_cast<std::size_t>(numPoints) * 6);
    float* o[6];
    for (int k = 0; k < 6; ++k) o[k] = out.data() + 3 * static_cast<std::size_t>(numPoints) * k;
    const auto first = [&](const std::vector<Osd::PatchCoord>& coords) {
        osd::CpuEvaluator::EvalPatches<float>(controlPoints.data(), desc3, o[0], desc3, o[1], desc3, o[2], desc3, nullptr,
                                              desc3, nullptr, desc3, nullptr, desc3, numPoints, coords.data(), table);
    };
    figures.first = best(repeats, [&] { first(points.random); });
    figures.firstSorted = best(repeats, [&] { first(points.sorted); });
    const Timing second = best(repeats, [&] {
        osd::CpuEvaluator::EvalPatches<float>(controlPoints.data(), desc3, o[0], desc3, o[1], desc3, o[2], desc3, o[3],
                                              desc3, o[4], desc3, o[5], desc3, numPoints, points.random.data(), table);
    });

    // OpenSubdiv's own table with Gregory end caps on the same refinement
    // (the table's options: Far's global patch order is the table's), its
    // stencils (refined vertices + local points) after the base vertices.
    Far::PatchTableFactory::Options farOptions(table.GetIsolationLevel());
    farOptions.SetEndCapType(Far::PatchTableFactory::Options::ENDCAP_GREGORY_BASIS);
    farOptions.useInfSharpPatch = true;
    const std::unique_ptr<const Far::PatchTable> farTablePointer(
        Far::PatchTableFactory::Create(table.GetRefiner(), farOptions));
    const Far::PatchTable& farTable = *farTablePointer;
    Far::StencilTableFactory::Options stencilOptions;
    stencilOptions.generateIntermediateLevels = true;
    stencilOptions.generateOffsets = true;
    std::unique_ptr<const Far::StencilTable> vertexStencils(Far::StencilTableFactory::Create(table.GetRefiner(), stencilOptions));
    std::unique_ptr<const Far::StencilTable> osdStencils;
    if (const Far::StencilTable* local = farTable.GetLocalPointStencilTable(); local && local->GetNumStencils() > 0)
        osdStencils.reset(Far::StencilTableFactory::AppendLocalPointStencilTable(table.GetRefiner(), vertexStencils.get(), local));
    else
        osdStencils = std::move(vertexStencils);
    std::vector<float> osdBuffer(3 * (static_cast<std::size_t>(numBase) + osdStencils->GetNumStencils()));
    std::copy(base.begin(), base.end(), osdBuffer.begin());
    const Osd::BufferDescriptor refinedDesc(3 * numBase, 3, 3);
    const Timing osdStencilTime = best(repeats, [&] {
        Osd::CpuEvaluator::EvalStencils(osdBuffer.data(), desc3, osdBuffer.data(), refinedDesc, &osdStencils->GetSizes()[0],
                                        &osdStencils->GetOffsets()[0], &osdStencils->GetControlIndices()[0],
                                        &osdStencils->GetWeights()[0], 0, osdStencils->GetNumStencils());
    });
    std::unique_ptr<Osd::CpuPatchTable> osdPatches(Osd::CpuPatchTable::Create(&farTable));
    const Timing osdFirst = best(repeats, [&] {
        Osd::CpuEvaluator::EvalPatches(osdBuffer.data(), desc3, o[0], desc3, o[1], desc3, o[2], desc3, numPoints,
                                       points.random.data(), osdPatches->GetPatchArrayBuffer(),
                                       osdPatches->GetPatchIndexBuffer(), osdPatches->GetPatchParamBuffer());
    });

    std::printf(" CPU, one thread, float, %d random points:\n", numPoints);
    row("osdg2 osd::CpuEvaluator::EvalPatches, position + 1st (reference)", figures.first, numPoints, "points");
    row("osdg2 osd::CpuEvaluator::EvalPatches, position + 1st, sorted", figures.firstSorted, numPoints, "points");
    row("osdg2 osd::CpuEvaluator::EvalPatches, + 2nd derivatives", second, numPoints, "points");
    row("Osd::CpuEvaluator::EvalPatches (Gregory caps), position + 1st", osdFirst, numPoints, "points");
    row("osdg2 osd::CpuEvaluator::EvalStencils (per frame, reference)", figures.stencils, table.GetNumControlPoints(),
        "points");
    row("Osd::CpuEvaluator::EvalStencils (Gregory caps, per frame)", osdStencilTime, osdStencils->GetNumStencils(), "points");

    auto start = std::chrono::steady_clock::now();
    const auto pattern = std::make_shared<const osd::TessellationPattern>(osd::tessellationPattern(table, tessellationLevel));
    const Timing patternTime{std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count(), 0};
    char label[96];
    std::snprintf(label, sizeof label, "osd::tessellationPattern N = %d (%zu vertices, %zu triangles)", tessellationLevel,
                  pattern->vertices.size(), pattern->indices.size() / 3);
    row(label, patternTime, static_cast<double>(pattern->vertices.size()), "vertices");
    figures.tessellate = best(1, [&] {
        const osd::CpuTessellation cpu = osd::tessellatePerPoint(table, mesh.positions, pattern);
        figures.tessellatedVertices = cpu.vertices.size();
    });
    std::snprintf(label, sizeof label, "osd::tessellatePerPoint N = %d (double, with curvature; reference)",
                  tessellationLevel);
    row(label, figures.tessellate, static_cast<double>(figures.tessellatedVertices), "vertices");
    const Timing products = best(1, [&] { osd::tessellate(table, mesh.positions, pattern); });
    std::snprintf(label, sizeof label, "osd::tessellate N = %d (tensor products, one thread)", tessellationLevel);
    row(label, products, static_cast<double>(figures.tessellatedVertices), "vertices");
    return figures;
}

void benchDevice(const std::shared_ptr<vk::Context>& context, const far::Mesh& mesh, const far::PatchTable& table,
                 vk::Precision precision, const Points& points, int tessellationLevel, int repeats,
                 const CpuFigures& cpu) {
    const int numPoints = static_cast<int>(points.random.size());
    auto start = std::chrono::steady_clock::now();
    vk::Evaluator evaluator(context, table, precision);
    // First use compiles the shaders (llvmpipe: at pipeline creation).
    evaluator.EvalStencils(mesh.positions);
    std::vector<float> out(3 * static_cast<std::size_t>(numPoints) * 3);
    float* position = out.data();
    float* du = position + 3 * static_cast<std::size_t>(numPoints);
    float* dv = du + 3 * static_cast<std::size_t>(numPoints);
    std::vector<vk::PointRecord> records(numPoints);
    evaluator.EvalPatches(points.random.data(), std::min(numPoints, 64), position, du, dv);
    evaluator.EvalPatches(points.random.data(), std::min(numPoints, 64), records.data());
    {
        vk::Tessellation warm;  // builds the pattern and puts its tables on the device
        evaluator.Tessellate(tessellationLevel, warm);
    }
    const double setup = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();

    double stencilDevice = 1e300, firstDevice = 1e300, recordDevice = 1e300, tessellateDevice = 1e300;
    const Timing stencils = best(repeats, [&] { stencilDevice = std::min(stencilDevice, evaluator.EvalStencils(mesh.positions)); });
    const Timing first = best(repeats, [&] {
        firstDevice = std::min(firstDevice, evaluator.EvalPatches(points.random.data(), numPoints, position, du, dv));
    });
    const Timing firstSorted = best(repeats, [&] { evaluator.EvalPatches(points.sorted.data(), numPoints, position, du, dv); });
    const Timing record = best(repeats, [&] {
        recordDevice = std::min(recordDevice, evaluator.EvalPatches(points.random.data(), numPoints, records.data()));
    });
    vk::Tessellation tessellation;
    const Timing tessellate = best(1, [&] {
        tessellateDevice = std::min(tessellateDevice, evaluator.Tessellate(tessellationLevel, tessellation));
    });
    const double vertices = static_cast<double>(tessellation.vertices.size());

    std::printf(" Vulkan, %s on %s (setup incl. shader compile and the tessellation pattern %.2f s):\n",
                vk::precisionName(evaluator.GetPrecision()), context->deviceName().c_str(), setup);
    row("EvalPatches position + 1st, float outputs (with readback)", first, numPoints, "points");
    row("EvalPatches position + 1st, sorted", firstSorted, numPoints, "points");
    row("EvalPatches every attribute (PointRecord, with readback)", record, numPoints, "points");
    std::printf("  %-62s %9.2f ms / %.2f ms (position + 1st / every attribute)\n", "EvalPatches, device time",
                1e3 * firstDevice, 1e3 * recordDevice);
    row("EvalStencils (per frame, both stages, base vertices written in place)", stencils,
        evaluator.GetNumControlPoints(), "points");
    std::printf("  %-62s %9.2f ms\n", "EvalStencils, device time", 1e3 * stencilDevice);
    char label[96];
    std::snprintf(label, sizeof label, "Tessellate N = %d (PointRecord, with readback)", tessellationLevel);
    row(label, tessellate, vertices, "vertices");
    std::printf("  %-62s %9.2f ms\n", "Tessellate, device time", 1e3 * tessellateDevice);
    std::printf(" Vulkan %s / osd::CpuEvaluator (one thread), in this run:\n", vk::precisionName(evaluator.GetPrecision()));
    ratio("EvalPatches position + 1st, random, points/s", cpu.first.wall / first.wall, ">= 1.5x");
    ratio("EvalPatches position + 1st, sorted, points/s", cpu.firstSorted.wall / firstSorted.wall, ">= 1.5x");
    ratio("grid tessellation, vertices/s (Tessellate / osd::tessellatePerPoint)",
          (vertices / tessellate.wall) / (static_cast<double>(cpu.tessellatedVertices) / cpu.tessellate.wall), ">= 1.5x");
    ratio("stencil update time (EvalStencils / CPU EvalStencils)", stencils.wall / cpu.stencils.wall, "<= 2x");
}

void benchMesh(const far::Mesh& mesh, int numPoints, int tessellationLevel, int repeats) {
    auto start = std::chrono::steady_clock::now();
    const auto refiner = far::createTopologyRefiner(mesh);
    far::PatchTableOptions options;
    options.keepTopology = true;  // OpenSubdiv's baseline stencils come from the table's refiner
    const std::unique_ptr<far::PatchTable> table(far::PatchTableFactory::Create(*refiner, options));
    const double buildSeconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    int kinds[3] = {0, 0, 0};
    for (int p = 0; p < table->GetNumPatchesTotal(); ++p) ++kinds[static_cast<int>(table->GetPatch(p).kind)];
    const far::StencilTable& stencils = table->GetControlPointStencilTable();
    std::printf("\n%s: %d faces, %zu vertices; isolation level %d; %d patches (regular %d, biseptic %d, gregory %d); "
                "%d control points (%d copies of base vertices, %d local points, %zu stencil entries); tables built in "
                "%.2f s\n",
                mesh.name.c_str(), mesh.faceCount(), mesh.positions.size(), table->GetIsolationLevel(),
                table->GetNumPatchesTotal(), kinds[0], kinds[1], kinds[2], table->GetNumControlPoints(), stencils.numCopies,
                stencils.numLocalPoints, stencils.indices.size(), buildSeconds);
    const Points points = makePoints(*table, numPoints);
    const CpuFigures cpu = benchCpu(mesh, *table, points, tessellationLevel, repeats);

    std::shared_ptr<vk::Context> context;
    try {
        context = vk::Context::create();
    } catch (const vk::Unavailable& error) {
        std::printf(" Vulkan: skipped (%s)\n", error.what());
        return;
    }
    for (const vk::Precision precision : {vk::Precision::Float, vk::Precision::Double}) {
        if (precision == vk::Precision::Double && !context->supportsFloat64()) continue;
        benchDevice(context, mesh, *table, precision, points, tessellationLevel, repeats, cpu);
    }
}

}  // namespace

int benchVulkan(const std::vector<std::string>& args) {
    std::string meshPath;
    int refine = 5, numPoints = 1000000, tessellationLevel = 8, largeLevel = 4, repeats = 3;
    for (std::size_t i = 0; i < args.size(); ++i) {
        if (args[i] == "--mesh")
            meshPath = optionValue(args, i);
        else if (args[i] == "--refine")
            refine = parseInteger("--refine", optionValue(args, i));
        else if (args[i] == "--points")
            numPoints = parseInteger("--points", optionValue(args, i));
        else if (args[i] == "--level")
            tessellationLevel = parseInteger("--level", optionValue(args, i));
        else if (args[i] == "--large-level")
            largeLevel = parseInteger("--large-level", optionValue(args, i));
        else if (args[i] == "--repeats")
            repeats = parseInteger("--repeats", optionValue(args, i));
        else
            throw UsageError("unknown argument '" + args[i] + "'");
    }
    if (refine < 0 || refine > 6) throw UsageError("--refine must lie in 0..6");
    if (numPoints < 1) throw UsageError("--points must be positive");
    if (tessellationLevel < 2 || tessellationLevel > 64) throw UsageError("--level must lie in 2..64");
    if (largeLevel < 2 || largeLevel > 64) throw UsageError("--large-level must lie in 2..64");
    if (repeats < 1) throw UsageError("--repeats must be positive");
    if (meshPath.empty()) meshPath = std::string(OSDG2_SHAPES_DIR) + "/catmark_bishop.obj";
    const far::Mesh small = far::readObj(meshPath);
    const char* threads = std::getenv("LP_NUM_THREADS");
    std::printf("osdg2 bench vulkan: best of %d runs each; one process, the same points for every evaluator; wall time "
                "and the process's CPU time (every thread); LP_NUM_THREADS=%s\n",
                repeats, threads ? threads : "(unset)");
    try {
        const auto context = vk::Context::create();
        std::printf("device: %s\n", context->describe().c_str());
    } catch (const vk::Unavailable& error) {
        std::printf("device: none (%s)\n", error.what());
    }
    benchMesh(small, std::min(numPoints, 200000), tessellationLevel, repeats);
    if (refine == 0) return 0;
    const auto start = std::chrono::steady_clock::now();
    const far::Mesh large = far::refineUniformly(small, refine);
    std::printf("\n(uniform refinement: %.2f s; tessellation on this mesh at N = %d (--large-level): every vertex is a "
                "%zu-byte record, N = %d would need %.1f GB for the Vulkan records alone)\n",
                std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count(), largeLevel,
                sizeof(vk::PointRecord), tessellationLevel,
                static_cast<double>(large.faceCount()) * tessellationLevel * tessellationLevel * sizeof(vk::PointRecord) / 1e9);
    benchMesh(large, numPoints, largeLevel, repeats);
    return 0;
}

}  // namespace osdg2::cli
