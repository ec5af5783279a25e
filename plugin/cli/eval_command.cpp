// osdg2 eval: limit position, first and second derivatives (with respect to
// the ptex face's u and v), normal, mean and Gaussian curvature at points
// given as `face u v` lines; in double on one thread (cpu), on OpenMP or
// oneTBB threads (omp, tbb), or on the Vulkan device. --fvar appends the
// texture coordinates (OpenSubdiv's face-varying patches at the same handle).
#include "command.h"
#include "points_file.h"
#include "surface.h"

#include "osdg2/osd/cpu_evaluator.h"
#include "osdg2/osd/omp_evaluator.h"
#include "osdg2/osd/tbb_evaluator.h"
#if OSDG2_VULKAN
#include "osdg2/vk/evaluator.h"
#endif


#include <cerrno>
#include <cmath>
#include <cstdlib>
#include <fstream>
#include <iostream>
#include <sstream>

namespace osdg2::cli {

namespace {

namespace Osd = OpenSubdiv::Osd;

#if OSDG2_VULKAN
// The points on the Vulkan device, from the patch table's own tables (float
// records); exit 3 without a device.
int evalOnVulkan(const Surface& surface, const std::vector<EvalPoint>& points, const std::vector<int>& patches,
                 const std::string& output) {
    const far::PatchTable& table = *surface.table;
    std::vector<vk::PointRecord> records(points.size());
    try {
        vk::Evaluator evaluator(vk::Context::create(), table);
        std::vector<Osd::PatchCoord> coords(points.size());
        for (std::size_t p = 0; p < points.size(); ++p) {
            coords[p].handle.patchIndex = patches[p];
            coords[p].s = static_cast<float>(points[p].u);
            coords[p].t = static_cast<float>(points[p].v);
        }
        evaluator.EvalStencils(surface.mesh.positions);
        evaluator.EvalPatches(coords.data(), static_cast<int>(coords.size()), records.data());
    } catch (const vk::Unavailable& error) {
        std::cerr << "osdg2 eval: " << error.what() << "\n";
        return 3;
    }
    writeOutput(output, [&](std::ostream& out) {
        std::string line;
        for (const vk::PointRecord& record : records) {
            line.clear();
            for (const float* vector : {record.position, record.du, record.dv, record.duu, record.duv, record.dvv,
                                        record.normal})
                for (int c = 0; c < 3; ++c) line += formatNumber(vector[c]) + " ";
            line += formatNumber(record.mean) + " " + formatNumber(record.gaussian) + "\n";
            out << line;
        }
    });
    return 0;
}
#else
int evalOnVulkan(const Surface&, const std::vector<EvalPoint>&, const std::vector<int>&, const std::string&) {
    return reportNoVulkan("eval: --backend vulkan");
}
#endif

// One line of the output: position, du, dv, duu, duv, dvv, normal, H, K.
std::string formatLine(const osd::LimitSample& sample) {
    const osd::Curvature curvature = osd::curvatureOf(sample);
    std::string line;
    for (const Eigen::Vector3d* vector :
         {&sample.position, &sample.du, &sample.dv, &sample.duu, &sample.duv, &sample.dvv, &curvature.normal})
        for (int c = 0; c < 3; ++c) line += formatNumber((*vector)[c]) + " ";
    line += formatNumber(curvature.mean) + " " + formatNumber(curvature.gaussian) + "\n";
    return line;
}

// The omp and tbb back ends: OmpEvaluator / TbbEvaluator in double, (u, v)
// rounded to float as Osd::PatchCoord holds them.
template <class Evaluator>
std::vector<osd::LimitSample> evaluateThreaded(const far::PatchTable& table,
                                               const std::vector<Eigen::Vector3d>& basePositions,
                                               const std::vector<Osd::PatchCoord>& coords) {
    const Osd::BufferDescriptor desc(0, 3, 3);
    std::vector<Eigen::Vector3d> points(table.GetNumControlPoints());
    Evaluator::template EvalStencils<double>(basePositions.front().data(), desc, points.front().data(), desc,
                                             table.GetControlPointStencilTable());
    std::vector<double> outputs[6];
    for (auto& output : outputs) output.resize(3 * coords.size());
    if (!Evaluator::template EvalPatches<double>(
            points.front().data(), desc, outputs[0].data(), desc, outputs[1].data(), desc, outputs[2].data(), desc,
            outputs[3].data(), desc, outputs[4].data(), desc, outputs[5].data(), desc, static_cast<int>(coords.size()),
            coords.data(), table))
        throw std::logic_error("eval: the evaluator refused the points");
    std::vector<osd::LimitSample> samples(coords.size());
    for (std::size_t p = 0; p < coords.size(); ++p) {
        Eigen::Vector3d* vectors[6] = {&samples[p].position, &samples[p].du, &samples[p].dv,
                                       &samples[p].duu, &samples[p].duv, &samples[p].dvv};
        for (int o = 0; o < 6; ++o) *vectors[o] = Eigen::Vector3d(outputs[o].data() + 3 * p);
    }
    return samples;
}

// The texture coordinates at the points (--fvar): EvalPatchesFaceVarying at
// the points' handles.
std::vector<Eigen::Vector2d> evaluateUVs(const Surface& surface, const std::vector<Osd::PatchCoord>& coords) {
    const far::PatchTable& table = *surface.table;
    if (table.GetNumFVarChannels() == 0)
        throw std::runtime_error(surface.mesh.name + ": --fvar: the mesh has no texture coordinates (vt, f v/vt)");
    const std::vector<Eigen::Vector2d> uvs = faceVaryingValues(surface);
    std::vector<Eigen::Vector2d> out(coords.size());
    const Osd::BufferDescriptor desc(0, 2, 2);
    if (!osd::CpuEvaluator::EvalPatchesFaceVarying<double>(uvs[0].data(), desc, out[0].data(), desc,
                                                           static_cast<int>(coords.size()), coords.data(), table))
        throw std::logic_error("eval: the face-varying evaluation refused the points");
    return out;
}

// A formatted line with the UV appended before its newline.
std::string withUV(std::string line, const Eigen::Vector2d& uv) {
    line.pop_back();
    return line + " " + formatNumber(uv.x()) + " " + formatNumber(uv.y()) + "\n";
}

}  // namespace

int runEval(const std::vector<std::string>& args) {
    SurfaceOptions options;
    std::string pointsPath, output = "-", backend = "cpu";
    int threads = 0;
    bool fvar = false;
    for (std::size_t i = 0; i < args.size(); ++i) {
        if (args[i] == "--fvar") {
            fvar = true;
        } else if (args[i] == "--threads") {
            threads = parseInteger("--threads", optionValue(args, i));
            if (threads < 1) throw UsageError("--threads must lie in 1..256");
        } else if (args[i] == "--points")
            pointsPath = optionValue(args, i);
        else if (args[i] == "--out")
            output = optionValue(args, i);
        else if (args[i] == "--backend")
            backend = optionValue(args, i);
        else if (!parseSurfaceOption(args, i, options))
            throw UsageError("unknown argument '" + args[i] + "'");
    }
    if (backend != "cpu" && backend != "omp" && backend != "tbb" && backend != "vulkan")
        throw UsageError("--backend: unknown backend '" + backend + "' (expected cpu, omp, tbb or vulkan)");
    setBackendThreads(backend, threads);
    if (options.meshPath.empty() && !options.defaultMesh) throw UsageError("MESH.obj (or --default) is required");
    if (pointsPath.empty()) throw UsageError("--points PTS.txt is required");
    if (fvar && backend == "vulkan") throw UsageError("--fvar: back ends cpu, omp and tbb (not yet vulkan)");
    options.table.generateFVarTables = fvar;
    const Surface surface = loadSurface(options);
    const far::PatchTable& table = *surface.table;
    const std::vector<EvalPoint> points = readPoints(pointsPath, table.GetNumPtexFaces());
    const far::PatchMap map(table);
    std::vector<int> patches(points.size());
    for (std::size_t p = 0; p < points.size(); ++p) {
        const far::PatchMap::Handle* handle = map.FindPatch(points[p].face, points[p].u, points[p].v);
        patches[p] = handle ? handle->patchIndex : -1;
        if (!handle)
            throw std::runtime_error(pointsPath + ":" + std::to_string(points[p].line) + ": no patch on ptex face " +
                                     std::to_string(points[p].face) + " (a hole)");
    }
    if (backend == "vulkan") return evalOnVulkan(surface, points, patches, output);
    std::vector<Osd::PatchCoord> coords(points.size());
    for (std::size_t p = 0; p < points.size(); ++p) {
        coords[p].handle.patchIndex = patches[p];
        coords[p].s = static_cast<float>(points[p].u);
        coords[p].t = static_cast<float>(points[p].v);
    }
    const std::vector<Eigen::Vector2d> uvs = fvar ? evaluateUVs(surface, coords) : std::vector<Eigen::Vector2d>();
    const auto line = [&](const osd::LimitSample& sample, std::size_t p) {
        return fvar ? withUV(formatLine(sample), uvs[p]) : formatLine(sample);
    };
    if (backend == "omp" || backend == "tbb") {
        const std::vector<osd::LimitSample> samples =
            backend == "omp" ? evaluateThreaded<osd::OmpEvaluator>(table, surface.mesh.positions, coords)
                             : evaluateThreaded<osd::TbbEvaluator>(table, surface.mesh.positions, coords);
        writeOutput(output, [&](std::ostream& out) {
            for (std::size_t p = 0; p < samples.size(); ++p) out << line(samples[p], p);
        });
        return 0;
    }
    const std::vector<Eigen::Vector3d> controlPoints = osd::controlPoints(table, surface.mesh.positions);
    writeOutput(output, [&](std::ostream& out) {
        for (std::size_t p = 0; p < points.size(); ++p)
            out << line(osd::evaluate(table, controlPoints, patches[p], points[p].u, points[p].v), p);
    });
    return 0;
}

}  // namespace osdg2::cli
