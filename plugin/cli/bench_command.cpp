// osdg2 bench: benchmark programs (not tests). `bench stencil` times the
// construction of the per-valence cap stencil tables; `bench patches` compares
// the G2 patch table with OpenSubdiv's Gregory end caps on a large cage
// (construction, EvalPatches, stencil update, memory), in one process on the
// same input, and prints the ratios.
#include "command.h"

#include "osdg2/far/mesh.h"
#include "osdg2/far/patch_table.h"
#include "osdg2/osd/cpu_evaluator.h"
#include "osdg2/stencil/cap_stencil.h"

#include <opensubdiv/far/patchMap.h>
#include <opensubdiv/far/patchTableFactory.h>
#include <opensubdiv/far/stencilTableFactory.h>
#include <opensubdiv/far/topologyDescriptor.h>
#include <opensubdiv/far/topologyRefinerFactory.h>
#include <opensubdiv/osd/cpuEvaluator.h>
#include <opensubdiv/osd/cpuPatchTable.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <map>
#include <memory>
#include <random>
#include <string>

namespace osdg2::cli {

namespace {

namespace Far = OpenSubdiv::Far;
namespace Osd = OpenSubdiv::Osd;

double secondsToBuild(int valence, stencil::Variant variant) {
    const auto start = std::chrono::steady_clock::now();
    const stencil::CapStencil table = stencil::computeCapStencil(valence, variant);
    const auto stop = std::chrono::steady_clock::now();
    if (table.weights.rows() == 0) std::printf("(empty table)\n");  // keeps the build observable
    return std::chrono::duration<double>(stop - start).count();
}

int benchStencil(const std::vector<std::string>& args) {
    int maxValence = 64;
    for (std::size_t i = 0; i < args.size(); ++i) {
        if (args[i] == "--max-valence") {
            maxValence = parseInteger("--max-valence", optionValue(args, i));
            if (maxValence < stencil::kMinValence || maxValence > stencil::kMaxValence)
                throw UsageError("--max-valence must lie in 3..360");
        } else {
            throw UsageError("unknown argument '" + args[i] + "'");
        }
    }
    const stencil::Variant variants[] = {stencil::Variant::Loop04, stencil::Variant::Fair,
                                         stencil::Variant::FairLimit, stencil::Variant::Proxy};
    std::printf("cap stencil table construction, uncached, one thread (milliseconds)\n");
    std::printf("%8s", "valence");
    for (auto variant : variants) std::printf("%12s", stencil::variantName(variant));
    std::printf("\n");
    double totals[4] = {0, 0, 0, 0};
    auto row = [&](int n, bool print) {
        if (print) std::printf("%8d", n);
        for (int v = 0; v < 4; ++v) {
            const double seconds = secondsToBuild(n, variants[v]);
            totals[v] += seconds;
            if (print) std::printf("%12.3f", 1e3 * seconds);
        }
        if (print) std::printf("\n");
    };
    for (int n = stencil::kMinValence; n <= maxValence; ++n)
        row(n, n <= 8 || n % 8 == 0 || n == maxValence);
    std::printf("%8s", "3..max");
    for (int v = 0; v < 4; ++v) std::printf("%12.3f", 1e3 * totals[v]);
    std::printf("   (all valences 3..%d, total)\n", maxValence);
    for (double& total : totals) total = 0;
    row(stencil::kMaxValence, true);
    return 0;
}

// ---------------------------------------------------------------------------
// === bench patches: osdg2's G2 patch table against OpenSubdiv's Gregory end
// caps on one large cage, in one process, on the same input.

using Clock = std::chrono::steady_clock;

double secondsSince(Clock::time_point start) { return std::chrono::duration<double>(Clock::now() - start).count(); }

// The best of `repeats` alternating runs of `first` and `second`, so that
// both see the same state of the machine (and of the allocator).
template <class First, class Second>
std::pair<double, double> bestOfAlternating(int repeats, First&& first, Second&& second) {
    std::pair<double, double> best(1e300, 1e300);
    for (int r = 0; r < repeats; ++r) {
        auto start = Clock::now();
        first();
        best.first = std::min(best.first, secondsSince(start));
        start = Clock::now();
        second();
        best.second = std::min(best.second, secondsSince(start));
    }
    return best;
}

// OpenSubdiv's pipeline for a deforming cage with Gregory end caps (float, its
// default options otherwise): adaptive refinement, patch table, vertex
// stencils with the end caps' local points appended.
struct OpenSubdivTables {
    std::unique_ptr<Far::TopologyRefiner> refiner;
    std::unique_ptr<const Far::PatchTable> patchTable;
    std::unique_ptr<const Far::StencilTable> stencils;  // refined vertices and local points, after the base vertices
};

OpenSubdivTables buildOpenSubdiv(const Far::TopologyRefiner& base, int isolationLevel) {
    OpenSubdivTables tables;
    tables.refiner.reset(Far::TopologyRefinerFactory<Far::TopologyDescriptor>::Create(base));
    Far::PatchTableFactory::Options options(isolationLevel);
    options.SetEndCapType(Far::PatchTableFactory::Options::ENDCAP_GREGORY_BASIS);
    options.generateVaryingTables = false;
    tables.refiner->RefineAdaptive(options.GetRefineAdaptiveOptions());
    tables.patchTable.reset(Far::PatchTableFactory::Create(*tables.refiner, options));
    Far::StencilTableFactory::Options stencilOptions;
    stencilOptions.generateIntermediateLevels = true;
    stencilOptions.generateOffsets = true;
    std::unique_ptr<const Far::StencilTable> vertices(Far::StencilTableFactory::Create(*tables.refiner, stencilOptions));
    const Far::StencilTable* local = tables.patchTable->GetLocalPointStencilTable();
    if (local && local->GetNumStencils() > 0)
        tables.stencils.reset(
            Far::StencilTableFactory::AppendLocalPointStencilTable(*tables.refiner, vertices.get(), local));
    else
        tables.stencils = std::move(vertices);
    return tables;
}

template <class T>
std::size_t bytesOf(const std::vector<T>& values) {
    return values.size() * sizeof(T);
}

// Random points, as (ptex face, u, v), and as PatchCoords of each table.
struct PointSet {
    std::vector<Osd::PatchCoord> openSubdiv, osdg2;
};

PointSet randomPoints(int count, int numPtexFaces, const Far::PatchTable& openSubdivTable,
                      const far::PatchTable& osdg2Table) {
    std::mt19937 random(20240601);
    std::uniform_int_distribution<int> face(0, numPtexFaces - 1);
    std::uniform_real_distribution<float> parameter(0.0f, 1.0f);
    const Far::PatchMap openSubdivMap(openSubdivTable);
    const far::PatchMap osdg2Map(osdg2Table);
    PointSet points;
    points.openSubdiv.reserve(count);
    points.osdg2.reserve(count);
    while (static_cast<int>(points.osdg2.size()) < count) {
        const int f = face(random);
        const float u = parameter(random), v = parameter(random);
        const Far::PatchTable::PatchHandle* handle = openSubdivMap.FindPatch(f, u, v);
        const int patch = osdg2Map.FindPatch(f, u, v);
        if (!handle || patch < 0) continue;  // a hole
        points.openSubdiv.emplace_back(*handle, u, v);
        Far::PatchTable::PatchHandle own;
        own.arrayIndex = 0;
        own.patchIndex = patch;
        own.vertIndex = 0;
        points.osdg2.emplace_back(own, u, v);
    }
    return points;
}

void sortByPatch(std::vector<Osd::PatchCoord>& coords) {
    std::stable_sort(coords.begin(), coords.end(), [](const Osd::PatchCoord& a, const Osd::PatchCoord& b) {
        return a.handle.patchIndex < b.handle.patchIndex;
    });
}

struct Row {
    std::string name, unit;
    double openSubdiv, osdg2;
    bool higherIsBetter;
};

void printRows(const std::vector<Row>& rows) {
    std::printf("\n%-46s %14s %14s %9s\n", "", "OpenSubdiv", "osdg2", "ratio");
    for (const Row& row : rows) {
        const double ratio = row.openSubdiv != 0 ? row.osdg2 / row.openSubdiv : 0.0;
        std::printf("%-46s %14.4g %14.4g %8.2fx  %s\n", (row.name + " (" + row.unit + ")").c_str(), row.openSubdiv,
                    row.osdg2, ratio, row.higherIsBetter ? "(higher is better)" : "");
    }
    std::printf("ratio = osdg2 / OpenSubdiv\n");
}

int benchPatches(const std::vector<std::string>& args) {
    std::string meshPath;
    bool embedded = false;
    int levels = 5, isolation = 2, numPoints = 1000000, repeats = 3;
    for (std::size_t i = 0; i < args.size(); ++i) {
        if (args[i] == "--mesh") {
            meshPath = optionValue(args, i);
        } else if (args[i] == "--default") {
            embedded = true;
        } else if (args[i] == "--levels") {
            levels = parseInteger("--levels", optionValue(args, i));
            if (levels < 0 || levels > 8) throw UsageError("--levels must lie in 0..8");
        } else if (args[i] == "--isolation") {
            isolation = parseInteger("--isolation", optionValue(args, i));
            if (isolation < 1 || isolation > 10) throw UsageError("--isolation must lie in 1..10");
        } else if (args[i] == "--points") {
            numPoints = parseInteger("--points", optionValue(args, i));
            if (numPoints < 1) throw UsageError("--points must be positive");
        } else if (args[i] == "--repeats") {
            repeats = parseInteger("--repeats", optionValue(args, i));
            if (repeats < 1) throw UsageError("--repeats must be positive");
        } else {
            throw UsageError("unknown argument '" + args[i] + "'");
        }
    }
    if (embedded && !meshPath.empty()) throw UsageError("--mesh and --default exclude each other");
    if (!embedded && meshPath.empty()) {
        meshPath = std::string(OSDG2_SHAPES_DIR) + "/catmark_bishop.obj";
    }

    // === Input
    auto start = Clock::now();
    const far::Mesh input = embedded ? far::defaultMesh() : far::readObj(meshPath);
    const far::Mesh cage = far::refineUniformly(input, levels);
    const auto baseRefiner = far::createTopologyRefiner(cage);
    const Far::TopologyLevel& baseLevel = baseRefiner->GetLevel(0);
    std::map<int, int> evByValence;
    for (int v = 0; v < baseLevel.GetNumVertices(); ++v) {
        const int valence = baseLevel.GetVertexEdges(v).size();
        if (!baseLevel.IsVertexBoundary(v) && valence != 4) ++evByValence[valence];
    }
    int numEVs = 0;
    for (const auto& entry : evByValence) numEVs += entry.second;
    std::printf("input: %s, %d faces, refined uniformly %d times with Far into a base cage (creases dropped): %.2f s\n",
                input.name.c_str(), input.faceCount(), levels, secondsSince(start));
    std::printf("cage: %d faces, %zu vertices, %d interior extraordinary vertices", cage.faceCount(),
                cage.positions.size(), numEVs);
    const char* separator = " (";
    for (const auto& [valence, count] : evByValence) {
        std::printf("%svalence %d: %d", separator, valence, count);
        separator = ", ";
    }
    std::printf("%s\n", evByValence.empty() ? "" : ")");
    std::printf("timings: best of %d runs, one thread, float unless noted\n", repeats);

    // === (a) Construction, fixed isolation level and osdg2's automatic one
    std::vector<Row> rows;
    OpenSubdivTables osd;
    std::unique_ptr<far::PatchTable> g2;
    // Like Far::PatchTable, the evaluation tables only (no topology kept: the default).
    far::PatchTableOptions g2Options;
    g2Options.isolationLevel = isolation;
    const auto build = bestOfAlternating(
        repeats, [&] { osd = buildOpenSubdiv(*baseRefiner, isolation); },
        [&] { g2 = far::PatchTableFactory::Create(*baseRefiner, g2Options); });
    rows.push_back({"construction, level " + std::to_string(isolation), "s", build.first, build.second, false});
    {
        far::PatchTableOptions keeping = g2Options;
        keeping.keepTopology = true;
        const auto kept = bestOfAlternating(
            repeats, [&] { buildOpenSubdiv(*baseRefiner, isolation); },
            [&] { far::PatchTableFactory::Create(*baseRefiner, keeping); });
        rows.push_back({"construction, level " + std::to_string(isolation) + ", keepTopology", "s", kept.first,
                        kept.second, false});
    }
    {
        // The level osdg2 picks by itself, and OpenSubdiv at that level.
        int level = far::PatchTableFactory::Create(*baseRefiner)->GetIsolationLevel();
        const auto automatic = bestOfAlternating(
            repeats, [&] { buildOpenSubdiv(*baseRefiner, level); },
            [&] { level = far::PatchTableFactory::Create(*baseRefiner)->GetIsolationLevel(); });
        rows.push_back({"construction, osdg2 automatic (level " + std::to_string(level) + ")", "s", automatic.first,
                        automatic.second, false});
    }

    {
        // What a user pays from the mesh: the base refiner from the cage's
        // topology (the same call for both), then the tables.
        const auto fromMesh = bestOfAlternating(
            repeats, [&] { buildOpenSubdiv(*far::createTopologyRefiner(cage), isolation); },
            [&] { far::PatchTableFactory::Create(*far::createTopologyRefiner(cage), g2Options); });
        rows.push_back({"construction from the mesh (refiner + tables)", "s", fromMesh.first, fromMesh.second, false});
    }

    // Counts of the table at the fixed level.
    int covered = 0;
    std::map<std::string, int> fallbacks;
    for (const far::VertexCoverage& vertex : g2->GetCoverage()) {
        if (vertex.covered)
            ++covered;
        else
            ++fallbacks[vertex.reason];
    }
    std::map<far::PatchKind, int> byKind;
    for (int p = 0; p < g2->GetNumPatches(); ++p) ++byKind[g2->GetPatch(p).kind];
    std::printf("osdg2 at level %d: %zu extraordinary vertices examined, %d covered (biseptic), %zu fell back",
                isolation, g2->GetCoverage().size(), covered, g2->GetCoverage().size() - covered);
    separator = " (";
    for (const auto& [reason, count] : fallbacks) {
        std::printf("%s%s: %d", separator, reason.c_str(), count);
        separator = "; ";
    }
    std::printf("%s\n", fallbacks.empty() ? "" : ")");
    std::printf("patches: %d (regular %d, biseptic %d, gregory %d); OpenSubdiv: %d\n", g2->GetNumPatches(),
                byKind[far::PatchKind::Regular], byKind[far::PatchKind::Biseptic], byKind[far::PatchKind::Gregory],
                osd.patchTable->GetNumPatchesTotal());

    // === (c) Stencil update: new cage positions -> every control point
    const int numBase = static_cast<int>(cage.positions.size());
    std::vector<float> basePositions(3 * static_cast<std::size_t>(numBase));
    for (int v = 0; v < numBase; ++v)
        for (int c = 0; c < 3; ++c) basePositions[3 * v + c] = static_cast<float>(cage.positions[v][c]);
    const Far::StencilTable& osdStencils = *osd.stencils;
    const int osdPoints = numBase + osdStencils.GetNumStencils();
    std::vector<float> osdBuffer(3 * static_cast<std::size_t>(osdPoints));
    const Osd::BufferDescriptor baseDesc(0, 3, 3), refinedDesc(3 * numBase, 3, 3);
    // A deforming cage is copied into the vertex buffer, then the stencils fill the rest.
    const far::StencilTable& g2Stencils = g2->GetControlPointStencilTable();
    std::vector<float> g2Buffer(3 * static_cast<std::size_t>(g2->GetNumControlPoints()));
    const auto update = bestOfAlternating(
        3 * repeats,
        [&] {
            std::copy(basePositions.begin(), basePositions.end(), osdBuffer.begin());
            Osd::CpuEvaluator::EvalStencils(osdBuffer.data(), baseDesc, osdBuffer.data(), refinedDesc,
                                            &osdStencils.GetSizes()[0], &osdStencils.GetOffsets()[0],
                                            &osdStencils.GetControlIndices()[0], &osdStencils.GetWeights()[0], 0,
                                            osdStencils.GetNumStencils());
        },
        [&] {
            osd::CpuEvaluator::EvalStencils<float>(basePositions.data(), baseDesc, g2Buffer.data(), baseDesc,
                                                   g2Stencils);
        });
    rows.push_back({"stencil update (EvalStencils)", "ms", 1e3 * update.first, 1e3 * update.second, false});
    std::printf("stencils: OpenSubdiv %d (+ %d base vertices copied), %zu weights; osdg2 %d (base vertices "
                "included), %zu weights\n",
                osdStencils.GetNumStencils(), numBase, osdStencils.GetWeights().size(), g2Stencils.GetNumStencils(),
                g2Stencils.weights.size());

    // === (b) EvalPatches on the same random points
    const std::unique_ptr<Osd::CpuPatchTable> osdPatches(Osd::CpuPatchTable::Create(osd.patchTable.get()));
    PointSet points = randomPoints(numPoints, g2->GetNumPtexFaces(), *osd.patchTable, *g2);
    const std::size_t n = points.osdg2.size();
    std::vector<float> outputs[2][6];
    for (auto& implementation : outputs)
        for (auto& output : implementation) output.resize(3 * n);
    auto evalOpenSubdiv = [&](bool second) {
        float* o[6];
        for (int k = 0; k < 6; ++k) o[k] = outputs[0][k].data();
        if (second)
            Osd::CpuEvaluator::EvalPatches(osdBuffer.data(), baseDesc, o[0], baseDesc, o[1], baseDesc, o[2], baseDesc,
                                           o[3], baseDesc, o[4], baseDesc, o[5], baseDesc, static_cast<int>(n),
                                           points.openSubdiv.data(), osdPatches->GetPatchArrayBuffer(),
                                           osdPatches->GetPatchIndexBuffer(), osdPatches->GetPatchParamBuffer());
        else
            Osd::CpuEvaluator::EvalPatches(osdBuffer.data(), baseDesc, o[0], baseDesc, o[1], baseDesc, o[2], baseDesc,
                                           static_cast<int>(n), points.openSubdiv.data(),
                                           osdPatches->GetPatchArrayBuffer(), osdPatches->GetPatchIndexBuffer(),
                                           osdPatches->GetPatchParamBuffer());
    };
    auto evalOsdg2 = [&](bool second) {
        float* o[6];
        for (int k = 0; k < 6; ++k) o[k] = outputs[1][k].data();
        const Osd::BufferDescriptor none;
        osd::CpuEvaluator::EvalPatches<float>(g2Buffer.data(), baseDesc, o[0], baseDesc, o[1], baseDesc, o[2],
                                              baseDesc, second ? o[3] : nullptr, second ? baseDesc : none,
                                              second ? o[4] : nullptr, second ? baseDesc : none,
                                              second ? o[5] : nullptr, second ? baseDesc : none, static_cast<int>(n),
                                              points.osdg2.data(), *g2);
    };
    // Sanity: the two surfaces agree on regular patches (float rounding).
    evalOpenSubdiv(true);
    evalOsdg2(true);
    double regularGap = 0, scale = 0;
    for (std::size_t i = 0; i < n; ++i) {
        if (g2->GetPatch(points.osdg2[i].handle.patchIndex).kind != far::PatchKind::Regular) continue;
        for (int c = 0; c < 3; ++c) {
            regularGap = std::max(regularGap, static_cast<double>(std::abs(outputs[0][0][3 * i + c] - outputs[1][0][3 * i + c])));
            scale = std::max(scale, static_cast<double>(std::abs(outputs[0][0][3 * i + c])));
        }
    }
    std::printf("%zu random points; on regular patches max |P_osdg2 - P_OpenSubdiv| = %.3g (coordinates up to %.3g)\n",
                n, regularGap, scale);
    for (bool sorted : {false, true}) {
        if (sorted) {
            sortByPatch(points.openSubdiv);
            sortByPatch(points.osdg2);
        }
        for (bool second : {false, true}) {
            const auto time = bestOfAlternating(
                repeats, [&] { evalOpenSubdiv(second); }, [&] { evalOsdg2(second); });
            rows.push_back({std::string("EvalPatches ") + (second ? "P+D1+D2" : "P+D1") +
                                (sorted ? ", sorted by patch" : ", unsorted"),
                            "Mpoints/s", 1e-6 * n / time.first, 1e-6 * n / time.second, true});
        }
    }

    // === (d) Memory of the tables used for evaluation
    const Far::StencilTable& s = osdStencils;
    const std::size_t osdStencilBytes =
        bytesOf(s.GetSizes()) + bytesOf(s.GetOffsets()) + bytesOf(s.GetControlIndices()) + bytesOf(s.GetWeights());
    const std::size_t osdPatchBytes = osdPatches->GetNumPatchArrays() * sizeof(Osd::PatchArray) +
                                      osdPatches->GetPatchIndexSize() * sizeof(int) +
                                      osdPatches->GetPatchParamSize() * sizeof(Osd::PatchParam);
    const std::size_t g2StencilBytes = bytesOf(g2Stencils.sizes) + bytesOf(g2Stencils.offsets) +
                                       bytesOf(g2Stencils.indices) + bytesOf(g2Stencils.weightsFloat);
    const Far::PatchTable& embeddedFar = g2->GetFarPatchTable();
    int g2IndexCount = 0;  // the biseptic points are appended last
    for (int p = 0; p < g2->GetNumPatches(); ++p)
        g2IndexCount = std::max(g2IndexCount, g2->GetPatch(p).firstControlPoint + g2->GetPatch(p).numControlPoints);
    const std::size_t g2PatchBytes =
        static_cast<std::size_t>(g2->GetNumPatches()) * sizeof(far::PatchTable::Patch) +
        static_cast<std::size_t>(g2IndexCount) * sizeof(int) +
        static_cast<std::size_t>(embeddedFar.GetPatchControlVerticesTable().size()) * sizeof(Far::Index) +
        embeddedFar.GetPatchParamTable().size() * sizeof(Far::PatchParam);
    rows.push_back({"memory: stencil table (float weights)", "MB", 1e-6 * osdStencilBytes, 1e-6 * g2StencilBytes, false});
    rows.push_back({"memory: patch tables", "MB", 1e-6 * osdPatchBytes, 1e-6 * g2PatchBytes, false});
    rows.push_back({"memory: total", "MB", 1e-6 * (osdStencilBytes + osdPatchBytes),
                    1e-6 * (g2StencilBytes + g2PatchBytes), false});
    printRows(rows);
    std::printf("osdg2 also keeps double weights (%.1f MB).\n",
                1e-6 * bytesOf(g2Stencils.weights));
    return 0;
}

}  // namespace

int runBench(const std::vector<std::string>& args) {
    if (args.empty()) throw UsageError("which benchmark? (stencil or patches)");
    const std::vector<std::string> rest(args.begin() + 1, args.end());
    if (args[0] == "stencil") return benchStencil(rest);
    if (args[0] == "patches") return benchPatches(rest);
#if OSDG2_VULKAN
    if (args[0] == "vulkan") return benchVulkan(rest);
#else
    if (args[0] == "vulkan") return reportNoVulkan("bench vulkan");
#endif
    throw UsageError("unknown benchmark '" + args[0] + "' (expected stencil or patches)");
}

}  // namespace osdg2::cli
