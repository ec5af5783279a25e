// osdg2 bench vulkan: the Vulkan back end against the osdg2 CPU evaluator and
// Osd::CpuEvaluator with OpenSubdiv's Gregory end caps, in one process on the
// same random points: points per second (position + 1st derivatives, and
// with 2nd derivatives), stencil update per frame, tessellated vertices per
// second; on a small mesh and on a large one (the input refined uniformly).
#include "command.h"

#include "osdg2/far/mesh.h"
#include "osdg2/far/patch_table.h"
#include "osdg2/osd/cpu_evaluator.h"
#include "osdg2/osd/tessellation.h"
#include "osdg2/vk/evaluator.h"

#include <opensubdiv/far/patchMap.h>
#include <opensubdiv/far/patchTableFactory.h>
#include <opensubdiv/far/stencilTableFactory.h>
#include <opensubdiv/far/topologyDescriptor.h>
#include <opensubdiv/far/topologyRefinerFactory.h>
#include <opensubdiv/osd/cpuEvaluator.h>
#include <opensubdiv/osd/cpuPatchTable.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <iostream>
#include <memory>
#include <random>

namespace osdg2::cli {

namespace {

namespace Far = OpenSubdiv::Far;
namespace Osd = OpenSubdiv::Osd;

double secondsSince(std::chrono::steady_clock::time_point start) {
    return std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
}

// Best of `repeats` runs of `run` (seconds), to see through the noise of a shared machine.
template <class F>
double best(int repeats, F&& run) {
    double fastest = 1e300;
    for (int r = 0; r < repeats; ++r) {
        const auto start = std::chrono::steady_clock::now();
        run();
        fastest = std::min(fastest, secondsSince(start));
    }
    return fastest;
}

void row(const char* what, double seconds, double items, const char* unit) {
    std::printf("  %-58s %9.2f ms  %8.2f M %s/s\n", what, 1e3 * seconds, items / seconds / 1e6, unit);
}

void benchMesh(const far::Mesh& mesh, int numPoints, int tessellationLevel, int repeats) {
    auto start = std::chrono::steady_clock::now();
    const auto refiner = far::createTopologyRefiner(mesh);
    far::PatchTableOptions options;
    options.keepTopology = true;  // OpenSubdiv's baseline stencils come from the table's refiner
    const std::unique_ptr<far::PatchTable> table(far::PatchTableFactory::Create(*refiner, options));
    const double buildSeconds = secondsSince(start);
    int kinds[3] = {0, 0, 0};
    for (int p = 0; p < table->GetNumPatchesTotal(); ++p) ++kinds[static_cast<int>(table->GetPatch(p).kind)];
    const far::StencilTable& stencils = table->GetControlPointStencilTable();
    std::printf("\n%s: %d faces, %zu vertices; isolation level %d; %d patches (regular %d, biseptic %d, gregory %d); "
                "%d control points (%d copies of base vertices, %zu stencil entries); tables built in %.2f s\n",
                mesh.name.c_str(), mesh.faceCount(), mesh.positions.size(), table->GetIsolationLevel(),
                table->GetNumPatchesTotal(), kinds[0], kinds[1], kinds[2], table->GetNumControlPoints(), stencils.numCopies,
                stencils.indices.size(), buildSeconds);

    // The same random points for everybody: random ptex faces and (u, v).
    // OpenSubdiv's own table with Gregory end caps on the same refinement
    // (the table's options: Far's global patch order is the table's).
    Far::PatchTableFactory::Options farOptions(table->GetIsolationLevel());
    farOptions.SetEndCapType(Far::PatchTableFactory::Options::ENDCAP_GREGORY_BASIS);
    farOptions.useInfSharpPatch = true;
    const std::unique_ptr<const Far::PatchTable> farTablePointer(Far::PatchTableFactory::Create(table->GetRefiner(), farOptions));
    const Far::PatchTable& farTable = *farTablePointer;
    const Far::PatchMap farMap(farTable);
    std::mt19937 generator(7);
    std::uniform_real_distribution<double> unit(0.0, 1.0);
    std::vector<Osd::PatchCoord> coords, farCoords;
    coords.reserve(numPoints);
    while (static_cast<int>(coords.size()) < numPoints) {
        const int face = std::min(static_cast<int>(unit(generator) * table->GetNumPtexFaces()), table->GetNumPtexFaces() - 1);
        const float u = static_cast<float>(unit(generator)), v = static_cast<float>(unit(generator));
        const Far::PatchMap::Handle* handle = farMap.FindPatch(face, u, v);
        if (!handle) continue;
        farCoords.emplace_back(*handle, u, v);
        Osd::PatchCoord coord(*handle, u, v);  // the osdg2 patch index is Far's global index
        coords.push_back(coord);
    }

    // osdg2 CPU evaluator, float.
    const int numBase = static_cast<int>(mesh.positions.size());
    std::vector<float> base(3 * numBase);
    for (int v = 0; v < numBase; ++v)
        for (int c = 0; c < 3; ++c) base[3 * v + c] = static_cast<float>(mesh.positions[v][c]);
    const Osd::BufferDescriptor desc3(0, 3, 3);
    std::vector<float> controlPoints(3 * static_cast<std::size_t>(table->GetNumControlPoints()));
    const double osdg2Stencils = best(repeats, [&] {
        osd::CpuEvaluator::EvalStencils<float>(base.data(), desc3, controlPoints.data(), desc3,
                                               table->GetControlPointStencilTable());
    });
    std::vector<float> out(3 * static_cast<std::size_t>(numPoints) * 6);
    float* o[6];
    for (int k = 0; k < 6; ++k) o[k] = out.data() + 3 * static_cast<std::size_t>(numPoints) * k;
    const double osdg2First = best(repeats, [&] {
        osd::CpuEvaluator::EvalPatches<float>(controlPoints.data(), desc3, o[0], desc3, o[1], desc3, o[2], desc3, nullptr,
                                              desc3, nullptr, desc3, nullptr, desc3, numPoints, coords.data(), *table);
    });
    const double osdg2Second = best(repeats, [&] {
        osd::CpuEvaluator::EvalPatches<float>(controlPoints.data(), desc3, o[0], desc3, o[1], desc3, o[2], desc3, o[3],
                                              desc3, o[4], desc3, o[5], desc3, numPoints, coords.data(), *table);
    });

    // OpenSubdiv with Gregory end caps: the Far table osdg2's extends, its
    // stencils (refined vertices + local points) after the base vertices.
    Far::StencilTableFactory::Options stencilOptions;
    stencilOptions.generateIntermediateLevels = true;
    stencilOptions.generateOffsets = true;
    std::unique_ptr<const Far::StencilTable> vertexStencils(
        Far::StencilTableFactory::Create(table->GetRefiner(), stencilOptions));
    std::unique_ptr<const Far::StencilTable> osdStencils;
    if (const Far::StencilTable* local = farTable.GetLocalPointStencilTable(); local && local->GetNumStencils() > 0)
        osdStencils.reset(Far::StencilTableFactory::AppendLocalPointStencilTable(table->GetRefiner(),
                                                                                 vertexStencils.get(), local));
    else
        osdStencils = std::move(vertexStencils);
    std::vector<float> osdBuffer(3 * (static_cast<std::size_t>(numBase) + osdStencils->GetNumStencils()));
    std::copy(base.begin(), base.end(), osdBuffer.begin());
    const Osd::BufferDescriptor refinedDesc(3 * numBase, 3, 3);
    const double osdStencilSeconds = best(repeats, [&] {
        Osd::CpuEvaluator::EvalStencils(osdBuffer.data(), desc3, osdBuffer.data(), refinedDesc,
                                        &osdStencils->GetSizes()[0], &osdStencils->GetOffsets()[0],
                                        &osdStencils->GetControlIndices()[0], &osdStencils->GetWeights()[0], 0,
                                        osdStencils->GetNumStencils());
    });
    std::unique_ptr<Osd::CpuPatchTable> osdPatches(Osd::CpuPatchTable::Create(&farTable));
    const double osdFirst = best(repeats, [&] {
        Osd::CpuEvaluator::EvalPatches(osdBuffer.data(), desc3, o[0], desc3, o[1], desc3, o[2], desc3, numPoints,
                                       farCoords.data(), osdPatches->GetPatchArrayBuffer(),
                                       osdPatches->GetPatchIndexBuffer(), osdPatches->GetPatchParamBuffer());
    });
    const double osdSecond = best(repeats, [&] {
        Osd::CpuEvaluator::EvalPatches(osdBuffer.data(), desc3, o[0], desc3, o[1], desc3, o[2], desc3, o[3], desc3, o[4],
                                       desc3, o[5], desc3, numPoints, farCoords.data(),
                                       osdPatches->GetPatchArrayBuffer(), osdPatches->GetPatchIndexBuffer(),
                                       osdPatches->GetPatchParamBuffer());
    });

    std::printf(" CPU, one thread, float, %d random points:\n", numPoints);
    row("osdg2 CpuEvaluator::EvalPatches, position + 1st", osdg2First, numPoints, "points");
    row("osdg2 CpuEvaluator::EvalPatches, + 2nd derivatives", osdg2Second, numPoints, "points");
    row("Osd::CpuEvaluator::EvalPatches (Gregory caps), position + 1st", osdFirst, numPoints, "points");
    row("Osd::CpuEvaluator::EvalPatches (Gregory caps), + 2nd", osdSecond, numPoints, "points");
    row("osdg2 CpuEvaluator::EvalStencils (per frame)", osdg2Stencils, table->GetNumControlPoints(), "points");
    row("Osd::CpuEvaluator::EvalStencils (Gregory caps, per frame)", osdStencilSeconds, osdStencils->GetNumStencils(),
        "points");
    start = std::chrono::steady_clock::now();
    const auto pattern = std::make_shared<const osd::TessellationPattern>(osd::tessellationPattern(*table, tessellationLevel));
    const double patternSeconds = secondsSince(start);
    char label[96];
    std::snprintf(label, sizeof label, "osd::tessellationPattern N = %d (%zu vertices, %zu triangles)", tessellationLevel,
                  pattern->vertices.size(), pattern->indices.size() / 3);
    row(label, patternSeconds, static_cast<double>(pattern->vertices.size()), "vertices");
    {
        start = std::chrono::steady_clock::now();
        const osd::CpuTessellation cpuTessellation = osd::tessellate(*table, mesh.positions, pattern);
        const double cpuTessellate = secondsSince(start);
        std::snprintf(label, sizeof label, "osd::tessellate N = %d (double, with curvature)", tessellationLevel);
        row(label, cpuTessellate, static_cast<double>(cpuTessellation.vertices.size()), "vertices");
    }

    std::shared_ptr<vk::Context> context;
    try {
        context = vk::Context::create();
    } catch (const vk::Unavailable& error) {
        std::printf(" Vulkan: skipped (%s)\n", error.what());
        return;
    }
    for (const vk::Precision precision : {vk::Precision::Float, vk::Precision::Double}) {
        if (precision == vk::Precision::Double && !context->supportsFloat64()) continue;
        start = std::chrono::steady_clock::now();
        vk::Evaluator evaluator(context, *table, precision);
        evaluator.EvalStencils(mesh.positions);  // first use compiles the shaders (llvmpipe: at first dispatch)
        std::vector<vk::PointRecord> records(numPoints);
        evaluator.EvalPatches(coords.data(), std::min(numPoints, 64), records.data());
        {
            vk::Tessellation warm;  // builds the pattern and puts its samples on the device
            evaluator.Tessellate(tessellationLevel, warm);
        }
        const double setup = secondsSince(start);
        double device = 1e300, stencilDevice = 1e300, tessellateDevice = 1e300;
        const double stencilWall = best(repeats, [&] {
            stencilDevice = std::min(stencilDevice, evaluator.EvalStencils(mesh.positions));
        });
        const double evalWall = best(repeats, [&] {
            device = std::min(device, evaluator.EvalPatches(coords.data(), numPoints, records.data()));
        });
        vk::Tessellation tessellation;
        const double tessellateWall = best(1, [&] {
            tessellateDevice = std::min(tessellateDevice, evaluator.Tessellate(tessellationLevel, tessellation));
        });
        std::printf(" Vulkan, %s on %s (every attribute: position, 1st and 2nd derivatives, normal, curvature;"
                    " setup incl. shader compile and the tessellation pattern %.2f s):\n",
                    vk::precisionName(evaluator.GetPrecision()), context->deviceName().c_str(), setup);
        row("EvalPatches, device time", device, numPoints, "points");
        row("EvalPatches, with upload and readback", evalWall, numPoints, "points");
        row("EvalStencils (per frame), device time", stencilDevice, evaluator.GetNumControlPoints(), "points");
        row("EvalStencils (per frame), with the base upload", stencilWall, evaluator.GetNumControlPoints(), "points");
        std::snprintf(label, sizeof label, "Tessellate N = %d, device time", tessellationLevel);
        row(label, tessellateDevice, static_cast<double>(tessellation.vertices.size()), "vertices");
        std::snprintf(label, sizeof label, "Tessellate N = %d, with readback (pattern cached)", tessellationLevel);
        row(label, tessellateWall, static_cast<double>(tessellation.vertices.size()), "vertices");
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
    if (meshPath.empty()) {
        meshPath = std::string(OSDG2_SHAPES_DIR) + "/catmark_bishop.obj";
    }
    const far::Mesh small = far::readObj(meshPath);
    std::printf("osdg2 bench vulkan: best of %d runs each; one process, the same points for every evaluator\n", repeats);
    benchMesh(small, std::min(numPoints, 200000), tessellationLevel, repeats);
    if (refine == 0) return 0;
    const auto start = std::chrono::steady_clock::now();
    const far::Mesh large = far::refineUniformly(small, refine);
    std::printf("\n(uniform refinement: %.2f s; tessellation on this mesh at N = %d (--large-level): every vertex is a "
                "%zu-byte record, N = %d would need %.1f GB for the Vulkan records alone)\n",
                secondsSince(start), largeLevel, sizeof(vk::PointRecord), tessellationLevel,
                static_cast<double>(large.faceCount()) * tessellationLevel * tessellationLevel * sizeof(vk::PointRecord) / 1e9);
    benchMesh(large, numPoints, largeLevel, repeats);
    return 0;
}

}  // namespace osdg2::cli
