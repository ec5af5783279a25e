// Thread safety (README, "Limits and guarantees"): far::PatchTableFactory::Create,
// the per-valence stencil caches (stencil::capStencil, the boundary fans'
// stencil::boundaryCapStencil) and osd::CpuEvaluator from many threads at
// once. Eight threads build tables of six shapes (two of them twice: the
// same table from two threads, sharing the caches as they fill) and evaluate
// them; every result equals the one built alone afterwards, bitwise. Run in
// every build, and under ThreadSanitizer (`bash tools/test.sh --thread`,
// build-tsan/, CTest label tsan), where the negative control shows that a
// plain race in this executable is reported.
#include "built.h"

#include "osdg2/osd/cpu_evaluator.h"
#include "osdg2/stencil/boundary_cap_stencil.h"
#include "osdg2/stencil/cap_stencil.h"

#include <gtest/gtest.h>

#include <atomic>
#include <string>
#include <thread>
#include <vector>

namespace {

using namespace osdg2;

struct Result {
    std::unique_ptr<far::PatchTable> table;
    std::vector<double> points;   // EvalStencils
    std::vector<double> surface;  // EvalPatches at one point per ptex face, position and first derivatives
    std::shared_ptr<const stencil::BoundaryCapStencil> fan;
};

struct Job {
    const char* shape;
    stencil::Variant variant;
    int level;  // 0: automatic
    int boundaryFaces;
};

Result run(const Job& job) {
    Result result;
    const far::Mesh mesh = test::shape(job.shape);
    far::PatchTableOptions options;
    options.variant = job.variant;
    options.isolationLevel = job.level;
    result.table.reset(far::PatchTableFactory::Create(*far::createTopologyRefiner(mesh), options));
    const far::PatchTable& table = *result.table;
    const OpenSubdiv::Osd::BufferDescriptor desc(0, 3, 3), none;
    result.points.resize(3 * static_cast<std::size_t>(table.GetNumControlPoints()));
    EXPECT_TRUE(osd::CpuEvaluator::EvalStencils<double>(mesh.positions.front().data(), desc, result.points.data(), desc,
                                                        table.GetControlPointStencilTable()));
    const far::PatchMap map(table);
    std::vector<OpenSubdiv::Osd::PatchCoord> coords;
    for (int face = 0; face < table.GetNumPtexFaces(); ++face) {
        if (const far::PatchMap::Handle* handle = map.FindPatch(face, 0.3, 0.7)) coords.emplace_back(*handle, 0.3f, 0.7f);
    }
    const int n = static_cast<int>(coords.size());
    result.surface.resize(9 * static_cast<std::size_t>(n));
    double* p = result.surface.data();
    EXPECT_TRUE(osd::CpuEvaluator::EvalPatches<double>(result.points.data(), desc, p, desc, p + 3 * n, desc, p + 6 * n,
                                                       desc, nullptr, none, nullptr, none, nullptr, none, n,
                                                       coords.data(), table));
    result.fan = stencil::boundaryCapStencil(job.boundaryFaces);
    return result;
}

void expectSame(const Result& a, const Result& b, const std::string& what) {
    const far::StencilTable& sa = a.table->GetControlPointStencilTable();
    const far::StencilTable& sb = b.table->GetControlPointStencilTable();
    EXPECT_EQ(sa.indices, sb.indices) << what;
    EXPECT_EQ(sa.weights, sb.weights) << what;
    EXPECT_EQ(a.table->GetNumPatchesTotal(), b.table->GetNumPatchesTotal()) << what;
    EXPECT_EQ(a.points, b.points) << what;
    EXPECT_EQ(a.surface, b.surface) << what;
}

TEST(ThreadSafety, EightThreadsBuildAndEvaluateTablesAtOnce) {
    // Small shapes and one level where the crease depth would multiply the
    // work (ThreadSanitizer runs this 5-15 times slower); valences 3..8 and
    // every variant, so that the cache entries are computed concurrently.
    const std::vector<Job> jobs = {
        {"catmark_cube", stencil::Variant::FairLimit, 0, 3},
        {"catmark_pole8", stencil::Variant::Fair, 0, 4},
        {"catmark_nonquads", stencil::Variant::Loop04, 0, 5},
        {"catmark_toroidal_tet", stencil::Variant::FairLimit, 0, 2},
        {"catmark_pyramid", stencil::Variant::Fair, 3, 3},
        {"catmark_xord_interior", stencil::Variant::FairLimit, 0, 4},
        {"catmark_cube", stencil::Variant::FairLimit, 0, 5},  // the same table as thread 0
        {"catmark_pole8", stencil::Variant::Fair, 0, 2},      // the same table as thread 1
        // (thread t and t + 4 ask for the same boundary fan)
    };
    std::vector<Result> concurrent(jobs.size());
    std::atomic<int> ready{0};
    std::vector<std::thread> threads;
    for (std::size_t t = 0; t < jobs.size(); ++t)
        threads.emplace_back([&, t] {
            ready.fetch_add(1);
            while (ready.load() < static_cast<int>(jobs.size())) std::this_thread::yield();  // start together
            concurrent[t] = run(jobs[t]);
        });
    for (std::thread& thread : threads) thread.join();
    for (std::size_t t = 0; t < jobs.size(); ++t) {
        const std::string what = std::string(jobs[t].shape) + " (thread " + std::to_string(t) + ")";
        ASSERT_TRUE(concurrent[t].table) << what;
        EXPECT_GT(test::countPatches(*concurrent[t].table, far::PatchKind::Biseptic), 0) << what;
        expectSame(concurrent[t], run(jobs[t]), what);
    }
    expectSame(concurrent[0], concurrent[6], "catmark_cube from two threads");
    expectSame(concurrent[1], concurrent[7], "catmark_pole8 from two threads");
    // Each fan size was asked for by two threads: one cached table each.
    for (std::size_t t = 0; t < 4; ++t) {
        ASSERT_TRUE(concurrent[t].fan);
        EXPECT_EQ(concurrent[t].fan->faces, jobs[t].boundaryFaces);
        EXPECT_EQ(concurrent[t].fan.get(), concurrent[t + 4].fan.get()) << "fan of " << jobs[t].boundaryFaces;
    }
}

#if defined(__SANITIZE_THREAD__)
// Negative control: ThreadSanitizer, as this job runs it, reports a plain
// unsynchronized write from two threads (and halts: TSAN_OPTIONS in CTest).
TEST(ThreadSafetyDeathTest, SanitizerReportsAPlainRace) {
    GTEST_FLAG_SET(death_test_style, "threadsafe");
    EXPECT_DEATH(
        {
            static int shared = 0;
            std::thread a([] { for (int i = 0; i < 1000; ++i) shared = shared + 1; });
            std::thread b([] { for (int i = 0; i < 1000; ++i) shared = shared + 1; });
            a.join();
            b.join();
        },
        "data race");
}
#endif

}  // namespace
