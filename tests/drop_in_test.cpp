// The OpenSubdiv program's calls on osdg2's tables (issue 13): each use that
// used to compile and return wrong numbers now throws std::invalid_argument,
// fails to compile, or gives the right result.
#include "built.h"
#include "run_tool.h"

#include "osdg2/far/export_table.h"
#include "osdg2/far/face_varying.h"
#include "osdg2/far/stencil_table_factory.h"
#include "osdg2/osd/cpu_evaluator.h"
#include "osdg2/osd/tessellation.h"

#include <opensubdiv/far/patchMap.h>
#include <opensubdiv/far/patchTableFactory.h>
#include <opensubdiv/far/primvarRefiner.h>
#include <opensubdiv/osd/cpuEvaluator.h>
#include <opensubdiv/osd/cpuVertexBuffer.h>

#include <gtest/gtest.h>

#include <cstring>
#include <fstream>
#include <random>
#include <sstream>
#include <stdexcept>
#include <string>
#include <tuple>
#include <type_traits>
#include <vector>

namespace osdg2 {
namespace {

using test::build;
using test::Built;
using test::shape;
namespace Osd = OpenSubdiv::Osd;

// Whether T has an accessible GetFarPatchTable() (access is checked during substitution).
template <class T, class = void>
struct HasFarPatchTable : std::false_type {};
template <class T>
struct HasFarPatchTable<T, std::void_t<decltype(std::declval<const T&>().GetFarPatchTable())>> : std::true_type {};
struct PublicFarPatchTable {
    int GetFarPatchTable() const { return 0; }
};

TEST(DropIn, FarPatchTableIsNotPublic) {
    // Its Gregory patches at the caps index points with empty stencils, so
    // Osd::CpuPatchTable::Create(&table->GetFarPatchTable()) must not compile.
    EXPECT_FALSE(HasFarPatchTable<far::PatchTable>::value);
    EXPECT_TRUE(HasFarPatchTable<PublicFarPatchTable>::value);  // control: the detector sees a public one
}

std::vector<double> flatPositions(const far::Mesh& mesh) {
    std::vector<double> out;
    for (const Eigen::Vector3d& p : mesh.positions) out.insert(out.end(), p.data(), p.data() + 3);
    return out;
}

// The separate-buffer result every other layout is compared with.
std::vector<double> separateBufferPoints(const Built& built) {
    const far::StencilTable& stencils = built.table->GetControlPointStencilTable();
    const std::vector<double> base = flatPositions(built.mesh);
    std::vector<double> points(3 * static_cast<std::size_t>(stencils.GetNumControlPoints()));
    const Osd::BufferDescriptor desc(0, 3, 3);
    EXPECT_TRUE(osd::CpuEvaluator::EvalStencils<double>(base.data(), desc, points.data(), desc, stencils));
    return points;
}

TEST(DropIn, DestinationInTheSourceBufferMustFitTheTable) {
    const Built built = build(shape("catmark_car"));
    const far::StencilTable& stencils = built.table->GetControlPointStencilTable();
    const int numBase = static_cast<int>(built.mesh.positions.size());
    ASSERT_EQ(stencils.FirstControlPoint(), 0);  // starts with the base vertices' identity rows
    const std::vector<double> expected = separateBufferPoints(built);

    // OpenSubdiv's usual layout: base vertices, then the stencils' output at
    // numBase * 3 in the same buffer. This table's stencil 0 is base vertex 0,
    // so that layout would move every point by numBase: refused.
    std::vector<double> buffer(3 * (static_cast<std::size_t>(numBase) + stencils.GetNumControlPoints()));
    const std::vector<double> base = flatPositions(built.mesh);
    std::copy(base.begin(), base.end(), buffer.begin());
    const Osd::BufferDescriptor srcDesc(0, 3, 3), osdDstDesc(3 * numBase, 3, 3);
    try {
        osd::CpuEvaluator::EvalStencils<double>(buffer.data(), srcDesc, buffer.data(), osdDstDesc, stencils);
        ADD_FAILURE() << "OpenSubdiv's destination offset on a table with identity rows was accepted";
    } catch (const std::invalid_argument& error) {
        EXPECT_NE(std::string(error.what()).find("does not fit the table's layout"), std::string::npos) << error.what();
        EXPECT_NE(std::string(error.what()).find("offset 0"), std::string::npos) << error.what();
    }
    // Another offset inside the buffer, and another stride, too.
    EXPECT_THROW(osd::CpuEvaluator::EvalStencils<double>(buffer.data(), srcDesc, buffer.data(),
                                                         Osd::BufferDescriptor(3, 3, 3), stencils),
                 std::invalid_argument);
    EXPECT_THROW(osd::CpuEvaluator::EvalStencils<double>(buffer.data(), Osd::BufferDescriptor(0, 3, 4), buffer.data(),
                                                         Osd::BufferDescriptor(0, 3, 3), stencils),
                 std::invalid_argument);

    // In place (destination = source, the identity rows left as they are):
    // supported, and identical to separate buffers.
    std::vector<double> inPlace(expected.size());
    std::copy(base.begin(), base.end(), inPlace.begin());
    ASSERT_TRUE(osd::CpuEvaluator::EvalStencils<double>(inPlace.data(), srcDesc, inPlace.data(), srcDesc, stencils));
    EXPECT_EQ(inPlace, expected);
}

TEST(DropIn, BufferDestinationMustHoldEveryStencil) {
    const Built built = build(shape("catmark_pole8"));
    const far::StencilTable& stencils = built.table->GetControlPointStencilTable();
    const int numBase = static_cast<int>(built.mesh.positions.size());
    std::vector<float> base;
    for (const Eigen::Vector3d& p : built.mesh.positions)
        for (int c = 0; c < 3; ++c) base.push_back(static_cast<float>(p[c]));
    std::unique_ptr<Osd::CpuVertexBuffer> source(Osd::CpuVertexBuffer::Create(3, numBase));
    source->UpdateData(base.data(), 0, numBase);
    // As many points as OpenSubdiv's program allocates (base vertices plus
    // its refined and local points: this table's count), written at
    // OpenSubdiv's offset: the last numBase stencils would fall off the end.
    std::unique_ptr<Osd::CpuVertexBuffer> osdSized(Osd::CpuVertexBuffer::Create(3, stencils.GetNumControlPoints()));
    const Osd::BufferDescriptor desc(0, 3, 3), osdDstDesc(3 * numBase, 3, 3);
    try {
        osd::CpuEvaluator::EvalStencils(source.get(), desc, osdSized.get(), osdDstDesc, &stencils);
        ADD_FAILURE() << "a destination too small for the table was accepted";
    } catch (const std::invalid_argument& error) {
        EXPECT_NE(std::string(error.what()).find("destination"), std::string::npos) << error.what();
        EXPECT_NE(std::string(error.what()).find("does not fit"), std::string::npos) << error.what();
    }
    // A source without every base vertex.
    std::unique_ptr<Osd::CpuVertexBuffer> shortSource(Osd::CpuVertexBuffer::Create(3, numBase - 1));
    EXPECT_THROW(osd::CpuEvaluator::EvalStencils(shortSource.get(), desc, osdSized.get(), desc, &stencils),
                 std::invalid_argument);
    // At offset 0 it fits, and gives the raw-pointer result.
    ASSERT_TRUE(osd::CpuEvaluator::EvalStencils(source.get(), desc, osdSized.get(), desc, &stencils));
    std::vector<float> expected(3 * static_cast<std::size_t>(stencils.GetNumControlPoints()));
    ASSERT_TRUE(osd::CpuEvaluator::EvalStencils<float>(base.data(), desc, expected.data(), desc, stencils));
    EXPECT_TRUE(std::equal(expected.begin(), expected.end(), osdSized->BindCpuBuffer()));
}

TEST(DropIn, FloatEvaluationOfADoubleOnlyTableThrows) {
    const Built built = build(shape("catmark_cube"));
    const far::ExportTable exported = far::buildExportTable(*built.table);
    ASSERT_TRUE(exported.stencils.weightsFloat.empty());  // the trap: the export keeps double weights only
    const int count = exported.stencils.GetNumStencils();
    std::vector<float> baseFloat;
    for (const Eigen::Vector3d& p : built.mesh.positions)
        for (int c = 0; c < 3; ++c) baseFloat.push_back(static_cast<float>(p[c]));
    std::vector<float> outFloat(3 * static_cast<std::size_t>(count));
    const Osd::BufferDescriptor desc(0, 3, 3);
    try {
        osd::CpuEvaluator::EvalStencils<float>(baseFloat.data(), desc, outFloat.data(), desc, exported.stencils);
        ADD_FAILURE() << "float evaluation of a double-only table was accepted";
    } catch (const std::invalid_argument& error) {
        EXPECT_NE(std::string(error.what()).find("no float weights"), std::string::npos) << error.what();
    }
    // The same table in double works, and so does float once weightsFloat is filled.
    const std::vector<double> base = flatPositions(built.mesh);
    std::vector<double> outDouble(3 * static_cast<std::size_t>(count));
    ASSERT_TRUE(osd::CpuEvaluator::EvalStencils<double>(base.data(), desc, outDouble.data(), desc, exported.stencils));
    far::StencilTable withFloat = exported.stencils;
    withFloat.weightsFloat.assign(withFloat.weights.begin(), withFloat.weights.end());
    ASSERT_TRUE(osd::CpuEvaluator::EvalStencils<float>(baseFloat.data(), desc, outFloat.data(), desc, withFloat));
    for (std::size_t k = 0; k < outDouble.size(); ++k) EXPECT_NEAR(outFloat[k], outDouble[k], 1e-5);
}

// The OpenSubdiv program's stencil steps on the G2 table: refine with the
// options' adaptive refinement, Create on that refiner, Far's stencils of the
// refiner plus the table's local points, OpenSubdiv's own EvalStencils into
// one buffer after the base vertices.
TEST(DropIn, OpenSubdivsEvalStencilsComputesTheTablesPoints) {
    const far::Mesh mesh = shape("catmark_car");
    const int numBase = static_cast<int>(mesh.positions.size());
    const std::unique_ptr<OpenSubdiv::Far::TopologyRefiner> refiner = far::createTopologyRefiner(mesh);
    far::PatchTableFactory::Options options(3);
    options.SetEndCapType(far::PatchTableFactory::Options::ENDCAP_G2);
    refiner->RefineAdaptive(options.GetRefineAdaptiveOptions());
    const std::unique_ptr<far::PatchTable> table(far::PatchTableFactory::Create(*refiner, options));
    EXPECT_EQ(table->GetRefinementNote(), "");  // the caller's refinement, used as it is

    far::StencilTableFactory::Options stencilOptions;
    stencilOptions.generateIntermediateLevels = true;
    stencilOptions.generateOffsets = true;
    const std::unique_ptr<const far::StencilTable> vertexStencils(far::StencilTableFactory::Create(*refiner, stencilOptions));
    ASSERT_NE(table->GetLocalPointStencilTable(), nullptr);
    const std::unique_ptr<const far::StencilTable> stencils(far::StencilTableFactory::AppendLocalPointStencilTable(
        *refiner, vertexStencils.get(), table->GetLocalPointStencilTable()));
    ASSERT_EQ(numBase + stencils->GetNumStencils(), table->GetNumControlPoints());

    std::vector<float> base;
    for (const Eigen::Vector3d& p : mesh.positions)
        for (int c = 0; c < 3; ++c) base.push_back(static_cast<float>(p[c]));
    std::unique_ptr<Osd::CpuVertexBuffer> buffer(Osd::CpuVertexBuffer::Create(3, numBase + stencils->GetNumStencils()));
    buffer->UpdateData(base.data(), 0, numBase);
    const Osd::BufferDescriptor srcDesc(0, 3, 3), dstDesc(3 * numBase, 3, 3);
    ASSERT_TRUE(Osd::CpuEvaluator::EvalStencils(buffer.get(), srcDesc, buffer.get(), dstDesc, stencils.get()));
    // osdg2's evaluator takes the same call and gives the same points.
    std::unique_ptr<Osd::CpuVertexBuffer> ours(Osd::CpuVertexBuffer::Create(3, numBase + stencils->GetNumStencils()));
    ours->UpdateData(base.data(), 0, numBase);
    ASSERT_TRUE(osd::CpuEvaluator::EvalStencils(ours.get(), srcDesc, ours.get(), dstDesc, stencils.get()));

    const std::vector<Eigen::Vector3d> exact = osd::controlPoints(*table, mesh.positions);
    const double diagonal = test::diagonalOf(mesh.positions);
    double worst = 0.0, worstOurs = 0.0;
    for (int point = 0; point < table->GetNumControlPoints(); ++point)
        for (int c = 0; c < 3; ++c) {
            worst = std::max(worst, std::abs(buffer->BindCpuBuffer()[3 * point + c] - exact[point][c]));
            worstOurs = std::max(worstOurs, std::abs(ours->BindCpuBuffer()[3 * point + c] - exact[point][c]));
        }
    EXPECT_LE(worst, 1e-6 * diagonal);  // float
    EXPECT_LE(worstOurs, 1e-6 * diagonal);

    // Control: the table's own stencils (identity rows, two stages) are not
    // Far's form, and OpenSubdiv's evaluator cannot get them.
    EXPECT_THROW(table->GetControlPointStencilTable().GetWeights(), std::logic_error);
}

// Patch coordinates in a buffer, as Osd's buffer forms take them.
struct PatchCoordBuffer {
    std::vector<Osd::PatchCoord> coords;
    Osd::PatchCoord* BindCpuBuffer() { return coords.data(); }
};

TEST(DropIn, EvalPatchesBufferFormsMatchTheRawForm) {
    const Built built = build(shape("catmark_car"));
    const far::PatchTable& table = *built.table;
    const int numPoints = table.GetNumControlPoints();
    std::vector<float> base;
    for (const Eigen::Vector3d& p : built.mesh.positions)
        for (int c = 0; c < 3; ++c) base.push_back(static_cast<float>(p[c]));
    std::unique_ptr<Osd::CpuVertexBuffer> source(Osd::CpuVertexBuffer::Create(3, static_cast<int>(built.mesh.positions.size())));
    source->UpdateData(base.data(), 0, static_cast<int>(built.mesh.positions.size()));
    std::unique_ptr<Osd::CpuVertexBuffer> points(Osd::CpuVertexBuffer::Create(3, numPoints));
    const Osd::BufferDescriptor desc(0, 3, 3);
    ASSERT_TRUE(osd::CpuEvaluator::EvalStencils(source.get(), desc, points.get(), desc, &table.GetControlPointStencilTable()));

    const far::PatchMap map(table);
    PatchCoordBuffer coords;
    for (int face = 0; face < table.GetNumPtexFaces(); face += 7)
        if (const far::PatchMap::Handle* handle = map.FindPatch(face, 0.3, 0.8)) coords.coords.emplace_back(*handle, 0.3f, 0.8f);
    const int n = static_cast<int>(coords.coords.size());
    std::vector<std::unique_ptr<Osd::CpuVertexBuffer>> out;
    for (int o = 0; o < 6; ++o) out.emplace_back(Osd::CpuVertexBuffer::Create(3, n));
    std::vector<float> raw(6 * 3 * static_cast<std::size_t>(n));
    float* r[6];
    for (int o = 0; o < 6; ++o) r[o] = raw.data() + 3 * static_cast<std::size_t>(n) * o;
    ASSERT_TRUE(osd::CpuEvaluator::EvalPatches<float>(points->BindCpuBuffer(), desc, r[0], desc, r[1], desc, r[2], desc,
                                                      r[3], desc, r[4], desc, r[5], desc, n, coords.coords.data(), table));
    auto same = [&](int o) { return std::equal(r[o], r[o] + 3 * n, out[o]->BindCpuBuffer()); };
    ASSERT_TRUE(osd::CpuEvaluator::EvalPatches(points.get(), desc, out[0].get(), desc, n, &coords, &table));
    EXPECT_TRUE(same(0));
    for (int o = 0; o < 6; ++o) std::fill(out[o]->BindCpuBuffer(), out[o]->BindCpuBuffer() + 3 * n, 0.0f);
    ASSERT_TRUE(osd::CpuEvaluator::EvalPatches(points.get(), desc, out[0].get(), desc, out[1].get(), desc, out[2].get(),
                                               desc, n, &coords, &table));
    EXPECT_TRUE(same(0) && same(1) && same(2));
    ASSERT_TRUE(osd::CpuEvaluator::EvalPatches(points.get(), desc, out[0].get(), desc, out[1].get(), desc, out[2].get(),
                                               desc, out[3].get(), desc, out[4].get(), desc, out[5].get(), desc, n,
                                               &coords, &table));
    for (int o = 0; o < 6; ++o) EXPECT_TRUE(same(o)) << "output " << o;
    // The raw short forms without typed nulls.
    std::vector<float> positionOnly(3 * static_cast<std::size_t>(n));
    ASSERT_TRUE(osd::CpuEvaluator::EvalPatches(points->BindCpuBuffer(), desc, positionOnly.data(), desc, n,
                                               coords.coords.data(), table));
    EXPECT_TRUE(std::equal(positionOnly.begin(), positionOnly.end(), r[0]));

    // Loud: an output one point short, and a source without every control point.
    std::unique_ptr<Osd::CpuVertexBuffer> shortOut(Osd::CpuVertexBuffer::Create(3, n - 1));
    EXPECT_THROW(osd::CpuEvaluator::EvalPatches(points.get(), desc, shortOut.get(), desc, n, &coords, &table),
                 std::invalid_argument);
    EXPECT_THROW(osd::CpuEvaluator::EvalPatches(source.get(), desc, out[0].get(), desc, n, &coords, &table),
                 std::invalid_argument);
}

TEST(DropIn, CreateSaysWhyItRefinesAgain) {
    const far::Mesh mesh = shape("catmark_pole8");
    far::PatchTableFactory::Options options(3);
    const std::unique_ptr<OpenSubdiv::Far::TopologyRefiner> unrefined = far::createTopologyRefiner(mesh);
    const std::unique_ptr<far::PatchTable> fromBase(far::PatchTableFactory::Create(*unrefined, options));
    EXPECT_NE(fromBase->GetRefinementNote().find("base level only"), std::string::npos);

    // Refined to level 2, asked for 3: a copy is refined, and the refiner's
    // own stencils cannot be combined with the table's local points.
    const std::unique_ptr<OpenSubdiv::Far::TopologyRefiner> refiner = far::createTopologyRefiner(mesh);
    refiner->RefineAdaptive(far::PatchTableFactory::Options(2).GetRefineAdaptiveOptions());
    const std::unique_ptr<far::PatchTable> table(far::PatchTableFactory::Create(*refiner, options));
    EXPECT_NE(table->GetRefinementNote().find("differ"), std::string::npos) << table->GetRefinementNote();
    EXPECT_EQ(table->GetNumControlPoints(), fromBase->GetNumControlPoints());
    far::StencilTableFactory::Options stencilOptions;
    const std::unique_ptr<const far::StencilTable> vertexStencils(far::StencilTableFactory::Create(*refiner, stencilOptions));
    EXPECT_THROW((void)far::StencilTableFactory::AppendLocalPointStencilTable(*refiner, vertexStencils.get(),
                                                                              table->GetLocalPointStencilTable()),
                 std::invalid_argument);
    // Automatic isolation takes the refiner's level 2 as it is.
    const std::unique_ptr<far::PatchTable> automatic(far::PatchTableFactory::Create(*refiner, {}));
    EXPECT_EQ(automatic->GetRefinementNote(), "");
    EXPECT_EQ(automatic->GetIsolationLevel(), 2);
    EXPECT_THROW(far::PatchTableFactory::Options().GetRefineAdaptiveOptions(), std::logic_error);
    far::PatchTableFactory::Options noInfSharp(3);
    noInfSharp.useInfSharpPatch = false;
    EXPECT_THROW((void)far::PatchTableFactory::Create(*unrefined, noInfSharp), std::invalid_argument);
}

struct UV {
    double u = 0, v = 0;
    void Clear(void* = nullptr) { u = v = 0; }
    void AddWithWeight(const UV& source, double weight) {
        u += weight * source.u;
        v += weight * source.v;
    }
};

// The texture coordinates of every refinement level, as an OpenSubdiv
// program refines them.
std::vector<UV> refinedUVs(const OpenSubdiv::Far::TopologyRefiner& refiner, const far::Mesh& mesh) {
    std::vector<UV> all(refiner.GetNumFVarValuesTotal(0));
    for (std::size_t k = 0; k < mesh.uvs.size(); ++k) all[k] = {mesh.uvs[k].x(), mesh.uvs[k].y()};
    const OpenSubdiv::Far::PrimvarRefinerReal<double> primvar(refiner);
    UV* source = all.data();
    for (int level = 1; level < refiner.GetNumLevels(); ++level) {
        UV* destination = source + refiner.GetLevel(level - 1).GetNumFVarValues(0);
        primvar.InterpolateFaceVarying(level, source, destination, 0);
        source = destination;
    }
    return all;
}

// Face-varying values at the same random points of two tables on one
// refiner: ours (EvalPatchesFaceVarying on the G2 table, its values from
// far::refineFaceVaryingValues) and OpenSubdiv's own (Far::PatchTableFactory
// with the same options, Far's basis and local point stencils), and ours at
// each point's neighbouring patch (a control).
struct FaceVaryingRun {
    std::vector<double> ours, theirs, shifted;
    int biseptic = 0;  // G2 cap patches in our table
};

FaceVaryingRun compareFaceVarying(const far::Mesh& mesh, bool legacyLinear) {
    namespace Far = OpenSubdiv::Far;
    FaceVaryingRun run;
    const std::unique_ptr<Far::TopologyRefiner> refiner = far::createTopologyRefiner(mesh);
    far::PatchTableFactory::Options options(3);
    options.generateFVarTables = true;
    options.generateFVarLegacyLinearPatches = legacyLinear;
    Far::PatchTableFactory::Options farOptions(3);
    farOptions.SetEndCapType(Far::PatchTableFactory::Options::ENDCAP_GREGORY_BASIS);
    farOptions.useInfSharpPatch = true;
    farOptions.generateFVarTables = true;
    farOptions.generateFVarLegacyLinearPatches = legacyLinear;
    farOptions.SetFVarPatchPrecision<double>();
    farOptions.shareEndCapPatchPoints = false;  // as the G2 table's Far table (one set of points per patch)
    // Far's own choice of face-varying isolation is ours.
    EXPECT_EQ(options.GetRefineAdaptiveOptions().considerFVarChannels,
              farOptions.GetRefineAdaptiveOptions().considerFVarChannels);
    refiner->RefineAdaptive(options.GetRefineAdaptiveOptions());
    const std::unique_ptr<far::PatchTable> table(far::PatchTableFactory::Create(*refiner, options));
    EXPECT_EQ(table->GetRefinementNote(), "");
    EXPECT_EQ(table->GetNumFVarChannels(), 1);
    for (int p = 0; p < table->GetNumPatchesTotal(); ++p) run.biseptic += table->GetPatch(p).kind == far::PatchKind::Biseptic;
    const std::unique_ptr<const Far::PatchTable> farTable(Far::PatchTableFactory::Create(*refiner, farOptions));
    const Far::PatchMap farMap(*farTable);
    const far::PatchMap map(*table);

    std::vector<UV> theirValues = refinedUVs(*refiner, mesh);
    theirValues.resize(theirValues.size() + farTable->GetNumLocalPointsFaceVarying());
    if (const Far::StencilTableReal<double>* local = farTable->GetLocalPointFaceVaryingStencilTable<double>())
        local->UpdateValues(theirValues.data(), theirValues.data() + refiner->GetNumFVarValuesTotal(0));
    const std::vector<Eigen::Vector2d> ourValues = far::refineFaceVaryingValues(*refiner, *table, 0, mesh.uvs);

    std::mt19937 random(5);
    std::uniform_real_distribution<float> unit(0.0f, 1.0f);
    std::vector<Osd::PatchCoord> coords;
    while (coords.size() < 2000) {
        const int face = static_cast<int>(unit(random) * (table->GetNumPtexFaces() - 1));
        const float u = unit(random), v = unit(random);
        const Far::PatchTable::PatchHandle* farHandle = farMap.FindPatch(face, u, v);
        const far::PatchMap::Handle* handle = map.FindPatch(face, u, v);
        if (!farHandle || !handle) continue;
        coords.emplace_back(*handle, u, v);
        double w[20];
        farTable->EvaluateBasisFaceVarying<double>(*farHandle, u, v, w);
        const Far::ConstIndexArray values = farTable->GetPatchFVarValues(*farHandle);
        UV sum;
        for (int k = 0; k < values.size(); ++k) sum.AddWithWeight(theirValues[values[k]], w[k]);
        run.theirs.push_back(sum.u);
        run.theirs.push_back(sum.v);
    }
    const Osd::BufferDescriptor desc(0, 2, 2);
    run.ours.resize(run.theirs.size());
    EXPECT_TRUE(osd::CpuEvaluator::EvalPatchesFaceVarying<double>(ourValues[0].data(), desc, run.ours.data(), desc,
                                                                  static_cast<int>(coords.size()), coords.data(),
                                                                  *table));
    for (Osd::PatchCoord& coord : coords)
        coord.handle.patchIndex = (coord.handle.patchIndex + 1) % table->GetNumPatchesTotal();
    run.shifted.resize(run.theirs.size());
    EXPECT_TRUE(osd::CpuEvaluator::EvalPatchesFaceVarying<double>(ourValues[0].data(), desc, run.shifted.data(), desc,
                                                                  static_cast<int>(coords.size()), coords.data(),
                                                                  *table));
    return run;
}

double largestDifference(const std::vector<double>& a, const std::vector<double>& b) {
    double worst = 0;
    for (std::size_t k = 0; k < a.size(); ++k) worst = std::max(worst, std::abs(a[k] - b[k]));
    return worst;
}

// The UVs at the G2 table's patch handles are OpenSubdiv's own face-varying
// evaluation (its table with Gregory end caps on the same refiner) bit for
// bit: the caps replace the vertex channel only.
TEST(DropIn, FaceVaryingIsOpenSubdivsOwn) {
    for (const char* name : {"catmark_car", "catmark_cube", "catmark_bishop"}) {
        SCOPED_TRACE(name);
        const far::Mesh mesh = shape(name);
        ASSERT_FALSE(mesh.uvs.empty());
        const FaceVaryingRun run = compareFaceVarying(mesh, true);
        EXPECT_EQ(run.ours, run.theirs);
        EXPECT_NE(run.shifted, run.theirs);  // control: the patch's neighbour in the table gives other UVs
    }
}

// Every Sdc face-varying mode, with Far's smooth face-varying patches
// (generateFVarLegacyLinearPatches = false, face-varying features isolated
// as Far isolates them): the same bits as OpenSubdiv's evaluation. Controls:
// the neighbouring patch, and the modes themselves (smooth `none` is not
// linear `all`, nor Far's legacy bilinear patches of the same mode).
TEST(DropIn, EveryFaceVaryingModeIsOpenSubdivsOwn) {
    using Mode = far::FaceVaryingInterpolation;
    for (const char* name : {"catmark_car", "catmark_fvar_bound1", "catmark_bishop"}) {
        SCOPED_TRACE(name);
        far::Mesh mesh = shape(name);
        ASSERT_FALSE(mesh.uvs.empty());
        std::vector<std::vector<double>> byMode;
        for (const Mode mode : {Mode::None, Mode::CornersOnly, Mode::CornersPlus1, Mode::CornersPlus2,
                                Mode::Boundaries, Mode::All}) {
            SCOPED_TRACE(static_cast<int>(mode));
            mesh.faceVaryingInterpolation = mode;
            const FaceVaryingRun run = compareFaceVarying(mesh, false);
            EXPECT_EQ(run.ours, run.theirs);
            EXPECT_NE(run.shifted, run.theirs);
            // The caps are still there on the face-varying isolation (fvar_bound1 has no extraordinary vertex).
            if (std::string(name) != "catmark_fvar_bound1") {
                EXPECT_GT(run.biseptic, 0);
            }
            byMode.push_back(run.ours);
        }
        mesh.faceVaryingInterpolation = Mode::None;
        const FaceVaryingRun legacy = compareFaceVarying(mesh, true);
        EXPECT_EQ(legacy.ours, legacy.theirs);
        std::printf("%s: smooth (none) vs linear (all) UVs differ by up to %.3g, vs legacy bilinear by %.3g\n", name,
                    largestDifference(byMode.front(), byMode.back()), largestDifference(byMode.front(), legacy.ours));
        EXPECT_GT(largestDifference(byMode.front(), byMode.back()), 1e-3);
        EXPECT_GT(largestDifference(byMode.front(), legacy.ours), 1e-3);
    }
}

TEST(DropIn, FaceVaryingRefusesWhatItCannotEvaluate) {
    far::Mesh mesh = shape("catmark_cube");
    far::PatchTableFactory::Options options(2);
    const std::unique_ptr<far::PatchTable> withoutFVar(far::PatchTableFactory::Create(*far::createTopologyRefiner(mesh), options));
    std::vector<double> uv(8), out(2);
    const Osd::PatchCoord coord(far::PatchTable::PatchHandle{0, 0, 0}, 0.5f, 0.5f);
    EXPECT_THROW(osd::CpuEvaluator::EvalPatchesFaceVarying<double>(uv.data(), Osd::BufferDescriptor(0, 2, 2), out.data(),
                                                                   Osd::BufferDescriptor(0, 2, 2), 1, &coord,
                                                                   *withoutFVar),
                 std::invalid_argument);
    options.generateFVarTables = true;
    far::PatchTableFactory::Options keeping = options;
    keeping.keepTopology = true;  // its copy of the base level has no face-varying channels
    EXPECT_THROW((void)far::PatchTableFactory::Create(*far::createTopologyRefiner(mesh), keeping), std::invalid_argument);
    // The values need the refiner refined as the table was (its local points
    // take the refined values): an unrefined refiner is refused.
    mesh.faceVaryingInterpolation = far::FaceVaryingInterpolation::None;
    options.generateFVarLegacyLinearPatches = false;
    const std::unique_ptr<OpenSubdiv::Far::TopologyRefiner> unrefined = far::createTopologyRefiner(mesh);
    const std::unique_ptr<far::PatchTable> smooth(far::PatchTableFactory::Create(*unrefined, options));
    ASSERT_GT(smooth->GetNumLocalPointsFaceVarying(), 0);
    EXPECT_THROW((void)far::refineFaceVaryingValues(*unrefined, *smooth, 0, mesh.uvs), std::invalid_argument);
    unrefined->RefineAdaptive(options.GetRefineAdaptiveOptions());
    EXPECT_NO_THROW((void)far::refineFaceVaryingValues(*unrefined, *smooth, 0, mesh.uvs));
    // A refinement without face-varying isolation is not used for smooth
    // face-varying patches, and Create says why.
    const std::unique_ptr<OpenSubdiv::Far::TopologyRefiner> vertexOnly = far::createTopologyRefiner(mesh);
    far::PatchTableFactory::Options linear = options;
    linear.generateFVarLegacyLinearPatches = true;
    vertexOnly->RefineAdaptive(linear.GetRefineAdaptiveOptions());
    const std::unique_ptr<far::PatchTable> refinedAgain(far::PatchTableFactory::Create(*vertexOnly, options));
    EXPECT_NE(refinedAgain->GetRefinementNote().find("considerFVarChannels"), std::string::npos)
        << refinedAgain->GetRefinementNote();
    EXPECT_EQ(std::unique_ptr<far::PatchTable>(far::PatchTableFactory::Create(*vertexOnly, linear))->GetRefinementNote(),
              "");
}

// One output line of examples/osd_port's programs.
struct PortPoint {
    int face = 0, size = 0;
    double u = 0, v = 0, values[11] = {};  // P, Du, Dv, UV
};

std::vector<PortPoint> runPort(const std::string& program, const std::string& mesh, int points) {
    const test::ToolRun run = test::runCommand(program + " " + mesh + " " + std::to_string(points));
    EXPECT_EQ(run.exitCode, 0) << run.output;
    std::vector<PortPoint> out;
    std::istringstream lines(run.output);
    for (std::string line; std::getline(lines, line);) {
        std::istringstream fields(line);
        PortPoint point;
        fields >> point.face >> point.u >> point.v >> point.size;
        for (double& value : point.values) fields >> value;
        EXPECT_TRUE(static_cast<bool>(fields)) << line;
        out.push_back(point);
    }
    return out;
}

// The OpenSubdiv program and its port (only includes, namespaces and the
// end-cap option changed) at the same random points: positions equal off
// the caps, UVs equal everywhere, positions on the caps differ (G2 there).
TEST(DropIn, OsdPortAgreesWithTheOpenSubdivProgram) {
    const std::string mesh = std::string(OSDG2_MESH_DIR) + "/catmark_car.obj";
    const std::vector<PortPoint> theirs = runPort(OSD_PORT_OPENSUBDIV, mesh, 20000);
    const std::vector<PortPoint> ours = runPort(OSD_PORT_OSDG2, mesh, 20000);
    ASSERT_EQ(theirs.size(), 20000u);
    ASSERT_EQ(ours.size(), theirs.size());
    double offCaps = 0, derivatives = 0, uv = 0, onCaps = 0;
    int numOnCaps = 0;
    for (std::size_t i = 0; i < ours.size(); ++i) {
        ASSERT_EQ(ours[i].face, theirs[i].face);
        ASSERT_EQ(ours[i].u, theirs[i].u);
        ASSERT_EQ(ours[i].v, theirs[i].v);
        double position = 0;
        for (int c = 0; c < 3; ++c) position = std::max(position, std::abs(ours[i].values[c] - theirs[i].values[c]));
        for (int c = 9; c < 11; ++c) uv = std::max(uv, std::abs(ours[i].values[c] - theirs[i].values[c]));
        if (ours[i].size == 16 && theirs[i].size == 16) {
            offCaps = std::max(offCaps, position);
            for (int c = 3; c < 9; ++c)
                derivatives = std::max(derivatives, std::abs(ours[i].values[c] - theirs[i].values[c]));
        } else if (ours[i].size == 64) {
            onCaps = std::max(onCaps, position);
            ++numOnCaps;
        }
    }
    std::printf("osd_port on the car, %zu points (%d on G2 caps): off the caps position %.2e, Du/Dv %.2e; "
                "UV everywhere %.2e; on the caps position %.2e\n",
                ours.size(), numOnCaps, offCaps, derivatives, uv, onCaps);
    EXPECT_LE(offCaps, 1e-6);
    EXPECT_LE(uv, 1e-6);
    EXPECT_GT(numOnCaps, 0);
    EXPECT_GT(onCaps, 1e-4);  // control: the port evaluates G2 caps where OpenSubdiv has Gregory patches
}

// `osdg2 eval --fvar` appends u, v: far::FaceVaryingTable's values (its
// own refinement of the channel) at the same points.
TEST(DropIn, EvalFvarAppendsTheTextureCoordinates) {
    const std::string mesh = std::string(OSDG2_MESH_DIR) + "/catmark_car.obj";
    const std::string pointsPath = ::testing::TempDir() + "drop_in_fvar_points.txt";
    {
        std::ofstream points(pointsPath);
        for (int face = 0; face < 1500; face += 13) points << face << " 0.25 0.75\n" << face << " 0.5 0.125\n";
    }
    const test::ToolRun run = test::runTool("eval " + mesh + " --points " + pointsPath + " --fvar");
    ASSERT_EQ(run.exitCode, 0) << run.output;
    const Built built = build(shape("catmark_car"));
    const far::FaceVaryingTable uvs(*far::createTopologyRefiner(built.mesh), *built.table, {built.mesh.uvs});
    const far::PatchMap map(*built.table);
    std::istringstream lines(run.output);
    std::ifstream pointsIn(pointsPath);
    std::string line;
    int count = 0;
    double worst = 0;
    for (int face; pointsIn >> face;) {
        double u, v;
        pointsIn >> u >> v;
        ASSERT_TRUE(static_cast<bool>(std::getline(lines, line)));
        std::istringstream fields(line);
        std::vector<double> values;
        for (double value; fields >> value;) values.push_back(value);
        ASSERT_EQ(values.size(), 25u) << line;  // 23 columns, then u v
        const far::PatchMap::Handle* handle = map.FindPatch(face, u, v);
        ASSERT_NE(handle, nullptr);
        const Eigen::Vector2d expected = uvs.Evaluate(0, handle->patchIndex, u, v);
        worst = std::max({worst, std::abs(values[23] - expected.x()), std::abs(values[24] - expected.y())});
        ++count;
    }
    EXPECT_GT(count, 100);
    EXPECT_LE(worst, 1e-12);
    // Without --fvar the lines keep their 23 columns; a mesh without texture
    // coordinates, and the vulkan back end, are refused.
    const test::ToolRun plain = test::runTool("eval " + mesh + " --points " + pointsPath);
    ASSERT_EQ(plain.exitCode, 0);
    std::istringstream first(plain.output.substr(0, plain.output.find('\n')));
    int columns = 0;
    for (double value; first >> value;) ++columns;
    EXPECT_EQ(columns, 23);
    const std::string onePoint = ::testing::TempDir() + "drop_in_fvar_point.txt";
    std::ofstream(onePoint) << "0 0.5 0.5\n";
    const test::ToolRun noUV = test::runTool("eval " + std::string(OSDG2_MESH_DIR) + "/catmark_pole8.obj --points " +
                                             onePoint + " --fvar");
    EXPECT_EQ(noUV.exitCode, 1) << noUV.output;
    EXPECT_NE(noUV.output.find("no texture coordinates"), std::string::npos) << noUV.output;
    EXPECT_EQ(test::runTool("eval " + mesh + " --points " + pointsPath + " --fvar --backend vulkan").exitCode, 2);
    test::expectOneLineError(test::runTool("eval " + mesh + " --points " + pointsPath + " --fvar --fvar-interpolation smooth"),
                             2, "--fvar-interpolation: unknown mode 'smooth'");
}


// The UVs at the tessellation's samples of a shape (N per patch edge):
// EvalPatchesFaceVarying on the table the CLI builds (Far's smooth
// face-varying patches except for mode all); `transposed` evaluates each
// sample at (t, s) of its patch instead (a control).
std::vector<Eigen::Vector2d> sampleUVs(far::Mesh mesh, far::FaceVaryingInterpolation mode, int isolation, int samples,
                                       bool transposed = false) {
    mesh.faceVaryingInterpolation = mode;
    far::PatchTableOptions options(isolation);
    options.generateFVarTables = true;
    options.generateFVarLegacyLinearPatches = mode == far::FaceVaryingInterpolation::All;
    const Built built = build(mesh, options);
    const far::PatchTable& table = *built.table;
    far::PatchTableOptions depths(table.GetIsolationLevel());
    depths.secondaryLevel = table.GetSecondaryLevel();
    depths.generateFVarTables = true;
    depths.generateFVarLegacyLinearPatches = options.generateFVarLegacyLinearPatches;
    const std::unique_ptr<OpenSubdiv::Far::TopologyRefiner> refiner = far::createTopologyRefiner(built.mesh);
    refiner->RefineAdaptive(depths.GetRefineAdaptiveOptions());
    const std::vector<Eigen::Vector2d> values = far::refineFaceVaryingValues(*refiner, table, 0, built.mesh.uvs);
    const osd::TessellationPattern pattern = osd::tessellationPattern(table, samples);
    std::vector<Osd::PatchCoord> coords(pattern.vertices.size());
    for (std::size_t k = 0; k < coords.size(); ++k) {
        const far::PtexRange range = far::ptexRange(table.GetPatch(pattern.vertices[k].patch).param);
        const float s = transposed ? pattern.vertices[k].t : pattern.vertices[k].s;
        const float t = transposed ? pattern.vertices[k].s : pattern.vertices[k].t;
        coords[k].handle.patchIndex = pattern.vertices[k].patch;
        coords[k].s = static_cast<float>(range.u0 + s * range.size);
        coords[k].t = static_cast<float>(range.v0 + t * range.size);
    }
    std::vector<Eigen::Vector2d> uvs(coords.size());
    const Osd::BufferDescriptor desc(0, 2, 2);
    EXPECT_TRUE(osd::CpuEvaluator::EvalPatchesFaceVarying<double>(values[0].data(), desc, uvs[0].data(), desc,
                                                                  static_cast<int>(coords.size()), coords.data(),
                                                                  table));
    return uvs;
}

// The `vt` lines of an OBJ and its number of `v` lines.
std::vector<Eigen::Vector2d> objUVs(const std::string& path, int& numVertices) {
    std::ifstream in(path);
    std::vector<Eigen::Vector2d> uvs;
    numVertices = 0;
    for (std::string line; std::getline(in, line);) {
        if (line.rfind("v ", 0) == 0) ++numVertices;
        if (line.rfind("vt ", 0) != 0) continue;
        std::istringstream fields(line.substr(3));
        double u, v;
        fields >> u >> v;
        uvs.emplace_back(u, v);
    }
    return uvs;
}

// A binary PLY's header and, with texture_u/texture_v after the ten floats
// osdg2 writes, its UVs.
std::vector<Eigen::Vector2d> plyUVs(const std::string& path, std::string& header) {
    std::ifstream in(path, std::ios::binary);
    header.clear();
    int numVertices = 0;
    for (std::string line; std::getline(in, line) && line != "end_header";) {
        header += line + "\n";
        if (line.rfind("element vertex ", 0) == 0) numVertices = std::stoi(line.substr(15));
    }
    std::vector<Eigen::Vector2d> uvs;
    if (header.find("property float texture_u\nproperty float texture_v\n") == std::string::npos) return uvs;
    for (int k = 0; k < numVertices; ++k) {
        float record[12];
        in.read(reinterpret_cast<char*>(record), sizeof record);
        uvs.emplace_back(record[10], record[11]);
    }
    return uvs;
}

double largestDifference(const std::vector<Eigen::Vector2d>& a, const std::vector<Eigen::Vector2d>& b) {
    double worst = 0;
    for (std::size_t k = 0; k < std::min(a.size(), b.size()); ++k) worst = std::max(worst, (a[k] - b[k]).cwiseAbs().maxCoeff());
    return worst;
}

// `osdg2 tessellate` writes the UVs of a shape with `vt` into OBJ and PLY:
// EvalPatchesFaceVarying's at the samples (to float), in the mode asked for
// (smooth UVs isolate the seams: more patches, so more samples). Controls:
// the samples at (t, s) of their patches give other UVs; a shape without `vt`
// writes none.
TEST(DropIn, TessellateWritesTheFaceVaryingUVs) {
    const far::Mesh car = shape("catmark_car");
    std::size_t numSamples[2] = {};
    for (const far::FaceVaryingInterpolation mode : {far::FaceVaryingInterpolation::All, far::FaceVaryingInterpolation::None}) {
        const std::string name = mode == far::FaceVaryingInterpolation::All ? "all" : "none";
        SCOPED_TRACE(name);
        const std::vector<Eigen::Vector2d> expected = sampleUVs(car, mode, 2, 2);
        const std::vector<Eigen::Vector2d> transposed = sampleUVs(car, mode, 2, 2, true);
        const std::string obj = ::testing::TempDir() + "drop_in_car_" + name + ".obj";
        const std::string ply = ::testing::TempDir() + "drop_in_car_" + name + ".ply";
        for (const std::string& out : {obj, ply}) {
            const test::ToolRun run = test::runTool("tessellate " + test::meshPath("catmark_car") +
                                                    " --isolation 2 --level 2 --fvar-interpolation " + name + " --out " + out);
            ASSERT_EQ(run.exitCode, 0) << run.output;
            EXPECT_NE(run.output.find(", UVs"), std::string::npos) << run.output;
        }
        int numVertices = 0;
        const std::vector<Eigen::Vector2d> fromObj = objUVs(obj, numVertices);
        std::string header;
        const std::vector<Eigen::Vector2d> fromPly = plyUVs(ply, header);
        ASSERT_EQ(fromObj.size(), expected.size());
        ASSERT_EQ(static_cast<int>(fromObj.size()), numVertices);
        ASSERT_EQ(fromPly.size(), expected.size()) << header;
        numSamples[mode == far::FaceVaryingInterpolation::None] = expected.size();
        std::printf("tessellate car --isolation 2 --level 2 (%s): %zu UVs, OBJ %.2e and PLY %.2e from "
                    "EvalPatchesFaceVarying; at (t, s) %.3g\n",
                    name.c_str(), fromObj.size(), largestDifference(fromObj, expected),
                    largestDifference(fromPly, expected), largestDifference(fromObj, transposed));
        EXPECT_LE(largestDifference(fromObj, expected), 1e-6);
        EXPECT_LE(largestDifference(fromPly, expected), 1e-6);
        EXPECT_GT(largestDifference(fromObj, transposed), 1e-3);
    }
    EXPECT_GT(numSamples[1], numSamples[0]);
    const std::string noUV = ::testing::TempDir() + "drop_in_pole8.obj";
    const std::string noUVPly = ::testing::TempDir() + "drop_in_pole8.ply";
    for (const std::string& out : {noUV, noUVPly})
        ASSERT_EQ(test::runTool("tessellate " + test::meshPath("catmark_pole8") + " --level 2 --out " + out).exitCode, 0);
    int numVertices = 0;
    EXPECT_TRUE(objUVs(noUV, numVertices).empty());
    EXPECT_GT(numVertices, 0);
    std::string header;
    EXPECT_TRUE(plyUVs(noUVPly, header).empty());
    EXPECT_EQ(header.find("texture_u"), std::string::npos) << header;
    EXPECT_NE(header.find("element vertex"), std::string::npos) << header;
}

}  // namespace
}  // namespace osdg2
