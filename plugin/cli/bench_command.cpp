// osdg2 bench: benchmark programs (not tests). `bench stencil` times the
// construction of the per-valence cap stencil tables; `bench patches` compares
// the G2 patch table with OpenSubdiv's Gregory end caps on a large cage
// (construction, EvalPatches, stencil update, memory; EvalPatches on threads
// and in SIMD batches against Osd::OmpEvaluator with the machine's bounds;
// CPU grid tessellation against the per-point path), in one process on the
// same input, and prints the ratios.
#include "command.h"
#include "surface.h"

#include "osdg2/far/mesh.h"
#include "osdg2/far/patch_table.h"
#include "osdg2/osd/cpu_evaluator.h"
#include "osdg2/osd/omp_evaluator.h"
#include "osdg2/osd/simd_evaluator.h"
#include "osdg2/osd/tbb_evaluator.h"
#include "osdg2/osd/tessellation.h"
#include "osdg2/stencil/cap_stencil.h"

#include <opensubdiv/far/patchMap.h>
#include <opensubdiv/far/patchTableFactory.h>
#include <opensubdiv/far/stencilTableFactory.h>
#include <opensubdiv/far/topologyDescriptor.h>
#include <opensubdiv/far/topologyRefinerFactory.h>
#include <opensubdiv/osd/cpuEvaluator.h>
#include <opensubdiv/osd/cpuPatchTable.h>
#include <opensubdiv/osd/ompEvaluator.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <functional>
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
        const far::PatchMap::Handle* patch = osdg2Map.FindPatch(f, u, v);
        if (!handle || !patch) continue;  // a hole
        points.openSubdiv.emplace_back(*handle, u, v);
        points.osdg2.emplace_back(*patch, u, v);
    }
    return points;
}

void sortByPatch(std::vector<Osd::PatchCoord>& coords) {
    std::stable_sort(coords.begin(), coords.end(), [](const Osd::PatchCoord& a, const Osd::PatchCoord& b) {
        return a.handle.patchIndex < b.handle.patchIndex;
    });
}

// The same permutation for both tables' points.
void shufflePoints(PointSet& points) {
    std::vector<std::size_t> order(points.osdg2.size());
    for (std::size_t i = 0; i < order.size(); ++i) order[i] = i;
    std::shuffle(order.begin(), order.end(), std::mt19937(20240602));
    PointSet shuffled;
    for (const std::size_t i : order) {
        shuffled.openSubdiv.push_back(points.openSubdiv[i]);
        shuffled.osdg2.push_back(points.osdg2[i]);
    }
    points = std::move(shuffled);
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

struct PatchBenchOptions {
    std::string meshPath;
    bool embedded = false;
    int levels = 5, isolation = 2, numPoints = 1000000, repeats = 3, threads = 2, tessellationLevel = 8;
    int lowPassModes = -1;
};

PatchBenchOptions parsePatchBenchOptions(const std::vector<std::string>& args) {
    PatchBenchOptions o;
    for (std::size_t i = 0; i < args.size(); ++i) {
        if (args[i] == "--mesh") {
            o.meshPath = optionValue(args, i);
        } else if (args[i] == "--default") {
            o.embedded = true;
        } else if (args[i] == "--levels") {
            o.levels = parseInteger("--levels", optionValue(args, i));
            if (o.levels < 0 || o.levels > 8) throw UsageError("--levels must lie in 0..8");
        } else if (args[i] == "--isolation") {
            o.isolation = parseInteger("--isolation", optionValue(args, i));
            if (o.isolation < 1 || o.isolation > 10) throw UsageError("--isolation must lie in 1..10");
        } else if (args[i] == "--points") {
            o.numPoints = parseInteger("--points", optionValue(args, i));
            if (o.numPoints < 1) throw UsageError("--points must be positive");
        } else if (args[i] == "--repeats") {
            o.repeats = parseInteger("--repeats", optionValue(args, i));
            if (o.repeats < 1) throw UsageError("--repeats must be positive");
        } else if (args[i] == "--threads") {
            o.threads = parseInteger("--threads", optionValue(args, i));
            if (o.threads < 1 || o.threads > 256) throw UsageError("--threads must lie in 1..256");
        } else if (args[i] == "--low-pass") {
            o.lowPassModes = parseInteger("--low-pass", optionValue(args, i));
            if (o.lowPassModes < 0 || o.lowPassModes > stencil::kMaxValence / 2)
                throw UsageError("--low-pass must lie in 0.." + std::to_string(stencil::kMaxValence / 2));
        } else if (args[i] == "--tessellation-level") {
            o.tessellationLevel = parseInteger("--tessellation-level", optionValue(args, i));
            if (o.tessellationLevel < 2 || o.tessellationLevel > 64)
                throw UsageError("--tessellation-level must lie in 2..64");
        } else {
            throw UsageError("unknown argument '" + args[i] + "'");
        }
    }
    if (o.embedded && !o.meshPath.empty()) throw UsageError("--mesh and --default exclude each other");
    if (o.lowPassModes >= 0 && o.isolation < far::PatchTableOptions::kMinLowPassLevel)
        throw UsageError("--low-pass needs --isolation " + std::to_string(far::PatchTableOptions::kMinLowPassLevel) +
                         " or more (the filtered 2-rings must be isolated), --isolation " +
                         std::to_string(o.isolation) + " given");
    if (!o.embedded && o.meshPath.empty()) o.meshPath = std::string(OSDG2_SHAPES_DIR) + "/catmark_bishop.obj";
    return o;
}

// Everything the steps of `bench patches` share.
struct PatchBench {
    PatchBenchOptions options;
    far::Mesh cage;
    std::unique_ptr<Far::TopologyRefiner> baseRefiner;
    OpenSubdivTables osd;
    std::unique_ptr<far::PatchTable> g2;  // at options.isolation, no topology kept
    std::vector<float> basePositions;     // the cage, float
    std::vector<float> osdBuffer, g2Buffer;  // every control point after the stencil update
    std::vector<Row> rows;
};

// === Input: the mesh refined uniformly with Far into a large base cage.
void loadCage(PatchBench& bench) {
    const PatchBenchOptions& o = bench.options;
    const auto start = Clock::now();
    const far::Mesh input = o.embedded ? far::defaultMesh() : far::readObj(o.meshPath);
    bench.cage = far::refineUniformly(input, o.levels);
    bench.baseRefiner = far::createTopologyRefiner(bench.cage);
    const Far::TopologyLevel& baseLevel = bench.baseRefiner->GetLevel(0);
    std::map<int, int> evByValence;
    for (int v = 0; v < baseLevel.GetNumVertices(); ++v) {
        const int valence = baseLevel.GetVertexEdges(v).size();
        if (!baseLevel.IsVertexBoundary(v) && valence != 4) ++evByValence[valence];
    }
    int numEVs = 0;
    for (const auto& entry : evByValence) numEVs += entry.second;
    std::printf("input: %s, %d faces, refined uniformly %d times with Far into a base cage (creases dropped): %.2f s\n",
                input.name.c_str(), input.faceCount(), o.levels, secondsSince(start));
    std::printf("cage: %d faces, %zu vertices, %d interior extraordinary vertices", bench.cage.faceCount(),
                bench.cage.positions.size(), numEVs);
    const char* separator = " (";
    for (const auto& [valence, count] : evByValence) {
        std::printf("%svalence %d: %d", separator, valence, count);
        separator = ", ";
    }
    std::printf("%s\n", evByValence.empty() ? "" : ")");
    std::printf("timings: best of %d runs, one thread, float unless noted\n", o.repeats);
    bench.basePositions.resize(3 * bench.cage.positions.size());
    for (std::size_t v = 0; v < bench.cage.positions.size(); ++v)
        for (int c = 0; c < 3; ++c) bench.basePositions[3 * v + c] = static_cast<float>(bench.cage.positions[v][c]);
}

// === (a) Construction, fixed isolation level and osdg2's automatic one
void benchConstruction(PatchBench& bench) {
    const int isolation = bench.options.isolation, repeats = bench.options.repeats;
    const Far::TopologyRefiner& baseRefiner = *bench.baseRefiner;
    // Like Far::PatchTable, the evaluation tables only (no topology kept: the default).
    far::PatchTableOptions g2Options;
    g2Options.isolationLevel = isolation;
    g2Options.lowPassModes = bench.options.lowPassModes;
    const auto build = bestOfAlternating(
        repeats, [&] { bench.osd = buildOpenSubdiv(baseRefiner, isolation); },
        [&] { bench.g2.reset(far::PatchTableFactory::Create(baseRefiner, g2Options)); });
    bench.rows.push_back({"construction, level " + std::to_string(isolation), "s", build.first, build.second, false});
    {
        far::PatchTableOptions keeping = g2Options;
        keeping.keepTopology = true;
        const auto kept = bestOfAlternating(
            repeats, [&] { buildOpenSubdiv(baseRefiner, isolation); },
            [&] { std::unique_ptr<far::PatchTable>(far::PatchTableFactory::Create(baseRefiner, keeping)); });
        bench.rows.push_back({"construction, level " + std::to_string(isolation) + ", keepTopology", "s", kept.first,
                              kept.second, false});
    }
    {
        // The level osdg2 picks by itself, and OpenSubdiv at that level.
        far::PatchTableOptions automaticOptions;
        automaticOptions.lowPassModes = bench.options.lowPassModes;
        int level = std::unique_ptr<far::PatchTable>(far::PatchTableFactory::Create(baseRefiner, automaticOptions))
                        ->GetIsolationLevel();
        const auto automatic = bestOfAlternating(
            repeats, [&] { buildOpenSubdiv(baseRefiner, level); },
            [&] {
                level = std::unique_ptr<far::PatchTable>(far::PatchTableFactory::Create(baseRefiner, automaticOptions))
                            ->GetIsolationLevel();
            });
        bench.rows.push_back({"construction, osdg2 automatic (level " + std::to_string(level) + ")", "s",
                              automatic.first, automatic.second, false});
    }
    {
        // What a user pays from the mesh: the base refiner from the cage's
        // topology (the same call for both), then the tables.
        const auto fromMesh = bestOfAlternating(
            repeats, [&] { buildOpenSubdiv(*far::createTopologyRefiner(bench.cage), isolation); },
            [&] { std::unique_ptr<far::PatchTable>(far::PatchTableFactory::Create(*far::createTopologyRefiner(bench.cage), g2Options)); });
        bench.rows.push_back(
            {"construction from the mesh (refiner + tables)", "s", fromMesh.first, fromMesh.second, false});
    }

    // Counts of the table at the fixed level.
    const far::PatchTable& g2 = *bench.g2;
    int covered = 0;
    std::map<std::string, int> fallbacks;
    for (const far::VertexCoverage& vertex : g2.GetCoverage()) {
        if (vertex.covered)
            ++covered;
        else
            ++fallbacks[vertex.reason];
    }
    std::map<far::PatchKind, int> byKind;
    for (int p = 0; p < g2.GetNumPatchesTotal(); ++p) ++byKind[g2.GetPatch(p).kind];
    std::printf("osdg2 at level %d: %zu extraordinary vertices examined, %d covered (biseptic), %zu fell back",
                isolation, g2.GetCoverage().size(), covered, g2.GetCoverage().size() - covered);
    const char* separator = " (";
    for (const auto& [reason, count] : fallbacks) {
        std::printf("%s%s: %d", separator, reason.c_str(), count);
        separator = "; ";
    }
    std::printf("%s\n", fallbacks.empty() ? "" : ")");
    std::printf("patches: %d (regular %d, biseptic %d, gregory %d, biseptic-modes %d); OpenSubdiv: %d\n",
                g2.GetNumPatchesTotal(), byKind[far::PatchKind::Regular], byKind[far::PatchKind::Biseptic],
                byKind[far::PatchKind::Gregory], byKind[far::PatchKind::BisepticModes],
                bench.osd.patchTable->GetNumPatchesTotal());
    if (bench.options.lowPassModes >= 0) std::printf("%s", lowPassReport(baseRefiner, bench.cage.positions, g2Options).c_str());
}

// === (c) Stencil update: new cage positions -> every control point
void benchStencilUpdate(PatchBench& bench) {
    const int numBase = static_cast<int>(bench.cage.positions.size());
    const Far::StencilTable& osdStencils = *bench.osd.stencils;
    const int osdPoints = numBase + osdStencils.GetNumStencils();
    bench.osdBuffer.assign(3 * static_cast<std::size_t>(osdPoints), 0.0f);
    const Osd::BufferDescriptor baseDesc(0, 3, 3), refinedDesc(3 * numBase, 3, 3);
    // A deforming cage is copied into the vertex buffer, then the stencils fill the rest.
    const far::StencilTable& g2Stencils = bench.g2->GetControlPointStencilTable();
    bench.g2Buffer.assign(3 * static_cast<std::size_t>(bench.g2->GetNumControlPoints()), 0.0f);
    const auto update = bestOfAlternating(
        3 * bench.options.repeats,
        [&] {
            std::copy(bench.basePositions.begin(), bench.basePositions.end(), bench.osdBuffer.begin());
            Osd::CpuEvaluator::EvalStencils(bench.osdBuffer.data(), baseDesc, bench.osdBuffer.data(), refinedDesc,
                                            &osdStencils.GetSizes()[0], &osdStencils.GetOffsets()[0],
                                            &osdStencils.GetControlIndices()[0], &osdStencils.GetWeights()[0], 0,
                                            osdStencils.GetNumStencils());
        },
        [&] {
            osd::CpuEvaluator::EvalStencils<float>(bench.basePositions.data(), baseDesc, bench.g2Buffer.data(), baseDesc,
                                                   g2Stencils);
        });
    bench.rows.push_back({"stencil update (EvalStencils)", "ms", 1e3 * update.first, 1e3 * update.second, false});
    std::printf("stencils: OpenSubdiv %d (+ %d base vertices copied), %zu weights; osdg2 %d rows (base vertices "
                "included), %zu weights, and %d points of %d spectral caps\n",
                osdStencils.GetNumStencils(), numBase, osdStencils.GetWeights().size(), g2Stencils.GetNumStencils(),
                g2Stencils.weights.size(), g2Stencils.caps.GetNumPoints(), g2Stencils.caps.GetNumCaps());
}

// The two evaluators' outputs (P, du, dv, duu, duv, dvv), 3 floats per point.
struct EvaluationOutputs {
    std::vector<float> values[6];
    explicit EvaluationOutputs(std::size_t n) {
        for (auto& output : values) output.resize(3 * n);
    }
    float* operator[](int k) { return values[k].data(); }
};

// One EvalPatches call of OpenSubdiv (CPU or OpenMP back end) on its table.
void evalOpenSubdiv(PatchBench& bench, const Osd::CpuPatchTable& patches, const std::vector<Osd::PatchCoord>& coords,
                    EvaluationOutputs& o, bool second, bool openMP) {
    const Osd::BufferDescriptor d(0, 3, 3);
    const int n = static_cast<int>(coords.size());
    if (openMP && second)
        Osd::OmpEvaluator::EvalPatches(bench.osdBuffer.data(), d, o[0], d, o[1], d, o[2], d, o[3], d, o[4], d, o[5], d,
                                       n, coords.data(), patches.GetPatchArrayBuffer(), patches.GetPatchIndexBuffer(),
                                       patches.GetPatchParamBuffer());
    else if (openMP)
        Osd::OmpEvaluator::EvalPatches(bench.osdBuffer.data(), d, o[0], d, o[1], d, o[2], d, n, coords.data(),
                                       patches.GetPatchArrayBuffer(), patches.GetPatchIndexBuffer(),
                                       patches.GetPatchParamBuffer());
    else if (second)
        Osd::CpuEvaluator::EvalPatches(bench.osdBuffer.data(), d, o[0], d, o[1], d, o[2], d, o[3], d, o[4], d, o[5], d,
                                       n, coords.data(), patches.GetPatchArrayBuffer(), patches.GetPatchIndexBuffer(),
                                       patches.GetPatchParamBuffer());
    else
        Osd::CpuEvaluator::EvalPatches(bench.osdBuffer.data(), d, o[0], d, o[1], d, o[2], d, n, coords.data(),
                                       patches.GetPatchArrayBuffer(), patches.GetPatchIndexBuffer(),
                                       patches.GetPatchParamBuffer());
}

// One EvalPatches call of an osdg2 evaluator (P + D1, or with D2).
template <class Evaluator>
void evalOsdg2(PatchBench& bench, const std::vector<Osd::PatchCoord>& coords, EvaluationOutputs& o, bool second) {
    const Osd::BufferDescriptor d(0, 3, 3), none;
    Evaluator::template EvalPatches<float>(bench.g2Buffer.data(), d, o[0], d, o[1], d, o[2], d,
                                           second ? o[3] : nullptr, second ? d : none, second ? o[4] : nullptr,
                                           second ? d : none, second ? o[5] : nullptr, second ? d : none,
                                           static_cast<int>(coords.size()), coords.data(), *bench.g2);
}

// === (b) EvalPatches on the same random points, then sorted by patch, one
// thread: OpenSubdiv's CpuEvaluator against osdg2's scalar CpuEvaluator.
void benchEvalPatches(PatchBench& bench, const Osd::CpuPatchTable& osdPatches, PointSet& points) {
    const std::size_t n = points.osdg2.size();
    EvaluationOutputs outputs[2] = {EvaluationOutputs(n), EvaluationOutputs(n)};
    // Sanity: the two surfaces agree on regular patches (float rounding).
    evalOpenSubdiv(bench, osdPatches, points.openSubdiv, outputs[0], true, false);
    evalOsdg2<osd::CpuEvaluator>(bench, points.osdg2, outputs[1], true);
    double regularGap = 0, scale = 0;
    for (std::size_t i = 0; i < n; ++i) {
        if (bench.g2->GetPatch(points.osdg2[i].handle.patchIndex).kind != far::PatchKind::Regular) continue;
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
                bench.options.repeats, [&] { evalOpenSubdiv(bench, osdPatches, points.openSubdiv, outputs[0], second, false); },
                [&] { evalOsdg2<osd::CpuEvaluator>(bench, points.osdg2, outputs[1], second); });
            bench.rows.push_back({std::string("EvalPatches ") + (second ? "P+D1+D2" : "P+D1") +
                                      (sorted ? ", sorted by patch" : ", unsorted"),
                                  "Mpoints/s", 1e-6 * n / time.first, 1e-6 * n / time.second, true});
        }
    }
}

// Floating-point multiply-adds of one P + D1 point per patch kind (the
// issue's counts: the separable contraction, 2 (d+1)^2 3 + 3 (d+1) 3, and the
// 1D bases; Gregory: 20 points times 3 outputs times 3 coordinates and its
// rational basis).
double fmasPerPoint(far::PatchKind kind) {
    switch (kind) {
        case far::PatchKind::Regular: return 150;
        case far::PatchKind::Biseptic: return 460;
        case far::PatchKind::Gregory: return 280;
        // 64 (2K+1) weights times 3 outputs and coordinates, over the biseptic basis (K = 2).
        case far::PatchKind::BisepticModes: return 460 + 320 * 9;
    }
    return 0;
}

const char* vectorClone() {
#if defined(__x86_64__) && defined(__GNUC__)
    if (__builtin_cpu_supports("x86-64-v4")) return "x86-64-v4 (AVX-512)";
    if (__builtin_cpu_supports("x86-64-v3")) return "x86-64-v3 (AVX2 + FMA)";
    return "x86-64 baseline (SSE2)";
#else
    return "the build's target";
#endif
}

// === (e) EvalPatches P + D1 (float) on threads and in batches: osdg2's
// scalar reference, SimdEvaluator, OmpEvaluator and TbbEvaluator against
// Osd::CpuEvaluator and Osd::OmpEvaluator, on the same points sorted and
// random, with the machine's bounds.
void benchThreadedEvalPatches(PatchBench& bench, const Osd::CpuPatchTable& osdPatches, PointSet& points) {
    const int threads = bench.options.threads, repeats = bench.options.repeats;
    const std::size_t n = points.osdg2.size();
    osd::OmpEvaluator::SetNumThreads(threads);
    osd::TbbEvaluator::SetNumThreads(threads);
    Osd::OmpEvaluator::SetNumThreads(threads);
    EvaluationOutputs outputs(n);
    struct Variant {
        std::string name;
        std::function<void(const PointSet&)> run;
        double mps[2] = {0, 0};  // sorted, random
    };
    const std::string onThreads = " (" + std::to_string(threads) + " threads)";
    std::vector<Variant> variants = {
        {"Osd::CpuEvaluator (1 thread)", [&](const PointSet& p) { evalOpenSubdiv(bench, osdPatches, p.openSubdiv, outputs, false, false); }},
        {"Osd::OmpEvaluator" + onThreads, [&](const PointSet& p) { evalOpenSubdiv(bench, osdPatches, p.openSubdiv, outputs, false, true); }},
        {"osdg2 CpuEvaluator, scalar (1 thread, the reference)", [&](const PointSet& p) { evalOsdg2<osd::CpuEvaluator>(bench, p.osdg2, outputs, false); }},
        {"osdg2 SimdEvaluator (1 thread)", [&](const PointSet& p) { evalOsdg2<osd::SimdEvaluator>(bench, p.osdg2, outputs, false); }},
        {"osdg2 OmpEvaluator" + onThreads, [&](const PointSet& p) { evalOsdg2<osd::OmpEvaluator>(bench, p.osdg2, outputs, false); }},
        {"osdg2 TbbEvaluator" + onThreads, [&](const PointSet& p) { evalOsdg2<osd::TbbEvaluator>(bench, p.osdg2, outputs, false); }},
    };
    PointSet random = points;
    shufflePoints(random);
    for (int order = 0; order < 2; ++order) {
        const PointSet& set = order == 0 ? points : random;
        // Rounds over all variants, so that each sees the same states of the machine.
        for (int r = 0; r < repeats; ++r)
            for (Variant& variant : variants) {
                const auto start = Clock::now();
                variant.run(set);
                variant.mps[order] = std::max(variant.mps[order], 1e-6 * n / secondsSince(start));
            }
    }
    osd::OmpEvaluator::SetNumThreads(0);
    osd::TbbEvaluator::SetNumThreads(0);

    std::printf("\nEvalPatches P+D1, float, %zu points, sorted by patch and in random order (M points/s, best of %d;"
                " SIMD clone: %s)\n", n, repeats, vectorClone());
    std::printf("  %-58s %10s %10s\n", "", "sorted", "random");
    for (const Variant& variant : variants)
        std::printf("  %-58s %10.2f %10.2f\n", variant.name.c_str(), variant.mps[0], variant.mps[1]);
    const auto ratio = [&](int a, int b, const char* what, const char* aims) {
        std::printf("  %-58s %9.2fx %9.2fx  %s\n", what, variants[a].mps[0] / variants[b].mps[0],
                    variants[a].mps[1] / variants[b].mps[1], aims);
    };
    std::printf("ratios (this run):\n");
    ratio(4, 1, "osdg2 OmpEvaluator / Osd::OmpEvaluator", "(aims: >= 3x sorted, >= 2x random)");
    ratio(5, 1, "osdg2 TbbEvaluator / Osd::OmpEvaluator", "");
    ratio(3, 2, "osdg2 SimdEvaluator / osdg2 scalar CpuEvaluator", "");
    ratio(3, 0, "osdg2 SimdEvaluator / Osd::CpuEvaluator", "");
    ratio(4, 3, "osdg2 OmpEvaluator / SimdEvaluator (thread scaling)", "");

    // The compute bound of this patch mix: the nominal 2 cores with
    // two 8-wide float FMA units at 3 GHz (96 G FMA/s).
    std::map<far::PatchKind, std::size_t> byKind;
    double fmas = 0;
    for (const Osd::PatchCoord& coord : points.osdg2) {
        const far::PatchKind kind = bench.g2->GetPatch(coord.handle.patchIndex).kind;
        ++byKind[kind];
        fmas += fmasPerPoint(kind);
    }
    fmas /= static_cast<double>(n);
    const double peak = 2 * 2 * 8 * 3.0e9, bound = peak / fmas / 1e6, randomBound = 20;
    const double best = std::max(variants[4].mps[0], variants[5].mps[0]);
    const double bestRandom = std::max(variants[4].mps[1], variants[5].mps[1]);
    std::printf("bounds: the points lie on %zu regular, %zu biseptic, %zu Gregory patches: %.1f FMAs per P+D1 point "
                "(bicubic %.0f, biseptic %.0f, Gregory %.0f);\n",
                byKind[far::PatchKind::Regular], byKind[far::PatchKind::Biseptic], byKind[far::PatchKind::Gregory],
                fmas, fmasPerPoint(far::PatchKind::Regular), fmasPerPoint(far::PatchKind::Biseptic),
                fmasPerPoint(far::PatchKind::Gregory));
    std::printf("  2 cores x 2 FMA units x 8 float lanes x 3 GHz = 96 G FMA/s (nominal) -> compute bound %.0f M points/s; "
                "osdg2 best threaded sorted %.1f M/s = %.1f%% of it (aim: sorted >= 40 M/s: %s)\n",
                bound, best, 100 * best / bound, best >= 40 ? "met" : "missed");
    std::printf("  random access (control points gathered from DRAM) bound ~%.0f M points/s: osdg2 best threaded random "
                "%.1f M/s = %.0f%% of it\n",
                randomBound, bestRandom, 100 * bestRandom / randomBound);
}

// === (f) CPU grid tessellation: tensor products (position + normal, float
// out) against today's per-point osd::tessellate (tessellatePerPoint: every
// vertex on its own, with derivatives and curvature), in ranges of patches
// (the whole large cage at once would take gigabytes; the per-point path,
// 15 GB of records, runs on a sample of ranges).
void benchTessellation(PatchBench& bench) {
    const far::PatchTable& table = *bench.g2;
    const int n = bench.options.tessellationLevel, repeats = bench.options.repeats;
    const int numPatches = table.GetNumPatchesTotal();
    constexpr int kRange = 16384;
    const std::vector<Eigen::Vector3d>& base = bench.cage.positions;
    osd::OmpEvaluator::SetNumThreads(bench.options.threads);
    const auto grid = [&](const osd::TessellationPattern& pattern, osd::CpuThreads threads) {
        return osd::tessellateVertices(table, base, pattern, osd::VertexAttributes::PositionNormal, threads);
    };
    // The whole table, range by range (the patterns are built outside the timing).
    double serialSeconds = 0, threadedSeconds = 0, vertices = 0;
    for (int first = 0; first < numPatches; first += kRange) {
        const osd::TessellationPattern pattern = osd::tessellationPattern(
            table, n, osd::TransitionEdges::Split, first, std::min(numPatches, first + kRange));
        vertices += static_cast<double>(pattern.vertices.size());
        const auto time = bestOfAlternating(
            repeats, [&] { grid(pattern, osd::CpuThreads::Serial); }, [&] { grid(pattern, osd::CpuThreads::Omp); });
        serialSeconds += time.first;
        threadedSeconds += time.second;
    }
    // Sixteen ranges of 2048 patches spread evenly over the table (the last
    // holds the biseptic caps and the isolated patches around them): the
    // per-point reference, osd::tessellate and the grid on the same patterns.
    constexpr int kSamples = 16, kSampleRange = 2048;
    double referenceSeconds = 0, fullSeconds = 0, sampleGridSeconds = 0, sampleVertices = 0;
    for (int k = 0; k < kSamples; ++k) {
        const int first = std::max(0, static_cast<int>(static_cast<long long>(numPatches - kSampleRange) * k /
                                                       (kSamples - 1)));
        const auto pattern = std::make_shared<const osd::TessellationPattern>(osd::tessellationPattern(
            table, n, osd::TransitionEdges::Split, first, std::min(numPatches, first + kSampleRange)));
        sampleVertices += static_cast<double>(pattern->vertices.size());
        auto start = Clock::now();
        osd::tessellatePerPoint(table, base, pattern);
        referenceSeconds += secondsSince(start);
        start = Clock::now();
        osd::tessellate(table, base, pattern);
        fullSeconds += secondsSince(start);
        const auto time = bestOfAlternating(
            repeats, [&] { grid(*pattern, osd::CpuThreads::Serial); }, [&] { grid(*pattern, osd::CpuThreads::Omp); });
        sampleGridSeconds += time.first;
    }
    osd::OmpEvaluator::SetNumThreads(0);
    const double referenceRate = 1e-6 * sampleVertices / referenceSeconds;
    const double sampleRate = 1e-6 * sampleVertices / sampleGridSeconds;
    std::printf("\nCPU tessellation, N = %d (double evaluation), M vertices/s:\n", n);
    std::printf("  %-78s %8.2f\n", "grid by tensor products, position + normal (float out), all patches, 1 thread",
                1e-6 * vertices / serialSeconds);
    std::printf("  %-78s %8.2f\n",
                ("grid by tensor products, position + normal, all patches, " + std::to_string(bench.options.threads) +
                 " threads (OpenMP)").c_str(),
                1e-6 * vertices / threadedSeconds);
    std::printf("  on %d ranges of %d patches spread over the table (%.2f M vertices):\n", kSamples, kSampleRange,
                1e-6 * sampleVertices);
    std::printf("  %-78s %8.2f\n", "  today's per-point osd::tessellate (tessellatePerPoint; derivatives, curvature), 1 thread",
                referenceRate);
    std::printf("  %-78s %8.2f\n", "  osd::tessellate by tensor products (derivatives, curvature), 1 thread",
                1e-6 * sampleVertices / fullSeconds);
    std::printf("  %-78s %8.2f\n", "  grid by tensor products, position + normal, 1 thread", sampleRate);
    std::printf("ratios (this run): grid P+N / per-point osd::tessellate: %.1fx on the same ranges, 1 thread; all patches: "
                "%.1fx (1 thread), %.1fx (%d threads) (aim >= 20x); osd::tessellate now / before: %.1fx\n",
                sampleRate / referenceRate, 1e-6 * vertices / serialSeconds / referenceRate,
                1e-6 * vertices / threadedSeconds / referenceRate, bench.options.threads,
                referenceSeconds / fullSeconds);
}

// === (d) Memory of the tables used for evaluation
void benchMemory(PatchBench& bench, const Osd::CpuPatchTable& osdPatches) {
    const Far::StencilTable& s = *bench.osd.stencils;
    const far::PatchTable& g2 = *bench.g2;
    const std::size_t osdStencilBytes =
        bytesOf(s.GetSizes()) + bytesOf(s.GetOffsets()) + bytesOf(s.GetControlIndices()) + bytesOf(s.GetWeights());
    const std::size_t osdPatchBytes = osdPatches.GetNumPatchArrays() * sizeof(Osd::PatchArray) +
                                      osdPatches.GetPatchIndexSize() * sizeof(int) +
                                      osdPatches.GetPatchParamSize() * sizeof(Osd::PatchParam);
    // osdg2's parts (far::measureMemory): the stencils in float as
    // OpenSubdiv's, the patch tables with the OpenSubdiv table it keeps.
    const far::TableMemory g2Memory = far::measureMemory(g2);
    const std::size_t g2StencilBytes = g2Memory.baseCopies + g2Memory.stage1Stencils + g2Memory.localPointRows +
                                       g2Memory.capTables + g2Memory.capValenceTables;
    const std::size_t g2PatchBytes = g2Memory.controlPoints + g2Memory.patchArrays + g2Memory.farTable;
    bench.rows.push_back({"memory: stencil table (float weights)", "MB", 1e-6 * osdStencilBytes, 1e-6 * g2StencilBytes, false});
    bench.rows.push_back({"memory: patch tables", "MB", 1e-6 * osdPatchBytes, 1e-6 * g2PatchBytes, false});
    bench.rows.push_back({"memory: total", "MB", 1e-6 * (osdStencilBytes + osdPatchBytes),
                          1e-6 * (g2StencilBytes + g2PatchBytes), false});
}

// Where the memory goes, part by part (far::measureMemory) beside OpenSubdiv's.
void printMemoryParts(const PatchBench& bench, const Osd::CpuPatchTable& osdPatches) {
    const far::TableMemory memory = far::measureMemory(*bench.g2);
    const Far::StencilTable& s = *bench.osd.stencils;
    const std::size_t osdStencilBytes =
        bytesOf(s.GetSizes()) + bytesOf(s.GetOffsets()) + bytesOf(s.GetControlIndices()) + bytesOf(s.GetWeights());
    std::printf("osdg2 also keeps double weights (%.1f MB).\n", 1e-6 * memory.doubleWeights);
    std::printf("memory by part (MB): OpenSubdiv: stencils %.2f, patch index buffer %.2f, patch params %.2f; osdg2: "
                "base copies %.2f, stage-1 stencils %.2f, local point rows %.2f, spectral caps %.3f + per valence "
                "%.3f, control point indices %.2f, patch records %.2f, OpenSubdiv table kept %.2f\n",
                1e-6 * osdStencilBytes, 1e-6 * osdPatches.GetPatchIndexSize() * sizeof(int),
                1e-6 * osdPatches.GetPatchParamSize() * sizeof(Osd::PatchParam), 1e-6 * memory.baseCopies,
                1e-6 * memory.stage1Stencils, 1e-6 * memory.localPointRows, 1e-6 * memory.capTables,
                1e-6 * memory.capValenceTables, 1e-6 * memory.controlPoints, 1e-6 * memory.patchArrays,
                1e-6 * memory.farTable);
}

int benchPatches(const std::vector<std::string>& args) {
    PatchBench bench;
    bench.options = parsePatchBenchOptions(args);
    loadCage(bench);
    benchConstruction(bench);
    benchStencilUpdate(bench);
    const std::unique_ptr<Osd::CpuPatchTable> osdPatches(Osd::CpuPatchTable::Create(bench.osd.patchTable.get()));
    PointSet points = randomPoints(bench.options.numPoints, bench.g2->GetNumPtexFaces(), *bench.osd.patchTable, *bench.g2);
    benchEvalPatches(bench, *osdPatches, points);
    benchMemory(bench, *osdPatches);
    printRows(bench.rows);
    printMemoryParts(bench, *osdPatches);
    benchThreadedEvalPatches(bench, *osdPatches, points);  // the points are sorted by now
    benchTessellation(bench);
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
