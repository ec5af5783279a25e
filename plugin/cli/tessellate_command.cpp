// osdg2 tessellate: every patch sampled on an N x N grid of its own (s, t),
// plus the midpoints of its edges to finer neighbours (osd::tessellationPattern,
// watertight), evaluated by osd::tessellateVertices on the CPU (one thread,
// or OpenMP or oneTBB threads: the same values) or vk::Evaluator::Tessellate
// on Vulkan, written as OBJ (positions, UVs, normals), binary PLY (positions,
// normals, H, K, k1, k2, UVs) or glTF 2.0 (.glb/.gltf: positions, normals, UVs,
// _MEAN_CURVATURE, _GAUSSIAN_CURVATURE).
#include "command.h"
#include "surface.h"

#include "gltf_output.h"

#include "osdg2/far/export_table.h"
#include "osdg2/far/resource_limits.h"
#include "osdg2/osd/cpu_evaluator.h"
#include "osdg2/osd/tessellation.h"
#if OSDG2_VULKAN
#include "osdg2/vk/evaluator.h"
#endif

#include <cstdint>
#include <iostream>
#include <memory>

namespace osdg2::cli {

namespace {

// One output vertex: position, normal, H, K, k1, k2 (float, as PLY stores
// them), then the texture coordinates.
struct OutputVertex {
    float values[10];
    float uv[2];
};

// Before any sample is evaluated: about 400 bytes per vertex (the pattern,
// the double samples and their curvature, the output vertex, two triangles,
// the UVs' patch coordinates and values).
void requireTessellationMemory(const Surface& surface, int samples) {
    const std::uint64_t perPatch = static_cast<std::uint64_t>(samples) * samples + 4 * static_cast<std::uint64_t>(samples - 1);
    const std::uint64_t vertices = perPatch * static_cast<std::uint64_t>(surface.table->GetNumPatchesTotal());
    try {
        far::requireMemory(400 * vertices,
                           "tessellating " + std::to_string(surface.table->GetNumPatchesTotal()) + " patches at --level " +
                               std::to_string(samples) + " (" + std::to_string(vertices) + " vertices)",
                           "a lower --level needs less");
    } catch (const far::LimitError& error) {
        throw far::InputError(surface.mesh.name + ": " + error.what());
    }
}

bool endsWith(const std::string& text, const std::string& suffix) {
    return text.size() >= suffix.size() && text.compare(text.size() - suffix.size(), suffix.size(), suffix) == 0;
}

void writeObj(std::ostream& out, const std::vector<OutputVertex>& vertices, const std::vector<std::uint32_t>& indices,
              bool withUvs) {
    char line[160];
    for (const OutputVertex& v : vertices) {
        std::snprintf(line, sizeof line, "v %.9g %.9g %.9g\n", v.values[0], v.values[1], v.values[2]);
        out << line;
    }
    if (withUvs)
        for (const OutputVertex& v : vertices) {
            std::snprintf(line, sizeof line, "vt %.9g %.9g\n", v.uv[0], v.uv[1]);
            out << line;
        }
    for (const OutputVertex& v : vertices) {
        std::snprintf(line, sizeof line, "vn %.9g %.9g %.9g\n", v.values[3], v.values[4], v.values[5]);
        out << line;
    }
    for (std::size_t t = 0; t + 2 < indices.size(); t += 3) {
        const unsigned a = indices[t] + 1, b = indices[t + 1] + 1, c = indices[t + 2] + 1;
        if (withUvs)
            std::snprintf(line, sizeof line, "f %u/%u/%u %u/%u/%u %u/%u/%u\n", a, a, a, b, b, b, c, c, c);
        else
            std::snprintf(line, sizeof line, "f %u//%u %u//%u %u//%u\n", a, a, b, b, c, c);
        out << line;
    }
}

// Binary little-endian PLY (the format's byte order is declared; x86 and ARM
// hosts write it natively).
void writePly(std::ostream& out, const std::vector<OutputVertex>& vertices, const std::vector<std::uint32_t>& indices,
              bool withUvs) {
    out << "ply\nformat binary_little_endian 1.0\ncomment osdg2 tessellate: limit surface, curvature w.r.t. the normal\n"
        << "element vertex " << vertices.size() << "\n"
        << "property float x\nproperty float y\nproperty float z\n"
        << "property float nx\nproperty float ny\nproperty float nz\n"
        << "property float mean_curvature\nproperty float gaussian_curvature\n"
        << "property float k1\nproperty float k2\n"
        << (withUvs ? "property float texture_u\nproperty float texture_v\n" : "") << "element face " << indices.size() / 3 << "\n"
        << "property list uchar uint vertex_indices\nend_header\n";
    for (const OutputVertex& v : vertices) {
        out.write(reinterpret_cast<const char*>(v.values), sizeof v.values);
        if (withUvs) out.write(reinterpret_cast<const char*>(v.uv), sizeof v.uv);
    }
    for (std::size_t t = 0; t + 2 < indices.size(); t += 3) {
        const unsigned char three = 3;
        out.write(reinterpret_cast<const char*>(&three), 1);
        out.write(reinterpret_cast<const char*>(&indices[t]), 3 * sizeof(std::uint32_t));
    }
}

// The texture coordinates of every sample, when the mesh has them:
// EvalPatchesFaceVarying at the samples' patches and ptex (u, v).
bool addTextureCoordinates(const Surface& surface, const std::vector<osd::TessellationSample>& samples,
                           std::vector<OutputVertex>& vertices) {
    if (surface.table->GetNumFVarChannels() == 0) return false;
    const std::vector<Eigen::Vector2d> values = faceVaryingValues(surface);
    std::vector<OpenSubdiv::Osd::PatchCoord> coords(samples.size());
    for (std::size_t k = 0; k < samples.size(); ++k) {
        const far::PtexRange range = far::ptexRange(surface.table->GetPatch(samples[k].patch).param);
        coords[k].handle.patchIndex = samples[k].patch;
        coords[k].s = static_cast<float>(range.u0 + samples[k].s * range.size);
        coords[k].t = static_cast<float>(range.v0 + samples[k].t * range.size);
    }
    std::vector<Eigen::Vector2d> uvs(samples.size());
    const OpenSubdiv::Osd::BufferDescriptor desc(0, 2, 2);
    if (!samples.empty() &&
        !osd::CpuEvaluator::EvalPatchesFaceVarying<double>(values[0].data(), desc, uvs[0].data(), desc,
                                                           static_cast<int>(coords.size()), coords.data(),
                                                           *surface.table))
        throw std::logic_error("tessellate: the face-varying evaluation refused the samples");
    for (std::size_t k = 0; k < samples.size(); ++k) {
        vertices[k].uv[0] = static_cast<float>(uvs[k].x());
        vertices[k].uv[1] = static_cast<float>(uvs[k].y());
    }
    return true;
}
#if OSDG2_VULKAN
// vk::Evaluator::Tessellate; 3 (after one line) without a Vulkan device, else 0.
int tessellateOnVulkan(const Surface& surface, int samples, std::vector<OutputVertex>& vertices,
                       std::vector<std::uint32_t>& indices, std::vector<osd::TessellationSample>& tessellationSamples) {
    const far::PatchTable& table = *surface.table;
    vk::Tessellation tessellation;
    try {
        vk::Evaluator evaluator(vk::Context::create(), table);
        evaluator.EvalStencils(surface.mesh.positions);
        evaluator.Tessellate(samples, tessellation);
    } catch (const vk::Unavailable& error) {
        std::cerr << "osdg2 tessellate: " << error.what() << "\n";
        return 3;
    }
    vertices.resize(tessellation.vertices.size());
    for (std::size_t k = 0; k < vertices.size(); ++k) {
        const vk::PointRecord& r = tessellation.vertices[k];
        vertices[k] = {{r.position[0], r.position[1], r.position[2], r.normal[0], r.normal[1], r.normal[2], r.mean,
                        r.gaussian, r.kMax, r.kMin}, {0, 0}};
    }
    indices = tessellation.pattern->indices;
    tessellationSamples = tessellation.pattern->vertices;
    return 0;
}
#else
int tessellateOnVulkan(const Surface&, int, std::vector<OutputVertex>&, std::vector<std::uint32_t>&,
                       std::vector<osd::TessellationSample>&) {
    return reportNoVulkan("tessellate: --backend vulkan");
}
#endif

}  // namespace

int runTessellate(const std::vector<std::string>& args) {
    SurfaceOptions options;
    std::string output, backend = "cpu";
    int samples = 0, threads = 0;
    for (std::size_t i = 0; i < args.size(); ++i) {
        if (args[i] == "--threads") {
            threads = parseInteger("--threads", optionValue(args, i));
            if (threads < 1) throw UsageError("--threads must lie in 1..256");
        } else if (args[i] == "--level") {
            samples = parseInteger("--level", optionValue(args, i));
            if (samples < 2 || samples > 1024) throw UsageError("--level " + std::to_string(samples) + " is outside 2..1024");
        } else if (args[i] == "--isolation") {
            std::vector<std::string> alias = {"--level", optionValue(args, i)};
            std::size_t index = 0;
            parseSurfaceOption(alias, index, options);
        } else if (args[i] == "--out") {
            output = optionValue(args, i);
        } else if (args[i] == "--backend") {
            backend = optionValue(args, i);
        } else if (!parseSurfaceOption(args, i, options)) {
            throw UsageError("unknown argument '" + args[i] + "'");
        }
    }
    if (backend != "cpu" && backend != "omp" && backend != "tbb" && backend != "vulkan")
        throw UsageError("--backend: unknown backend '" + backend + "' (expected cpu, omp, tbb or vulkan)");
    setBackendThreads(backend, threads);
    if (options.meshPath.empty()) throw UsageError("MESH.obj is required");
    if (samples == 0) throw UsageError("--level N (samples per patch side) is required");
    if (output.empty()) throw UsageError("--out OUT.obj|OUT.ply|OUT.glb|OUT.gltf is required");
    const bool ply = endsWith(output, ".ply"), glb = endsWith(output, ".glb"), gltf = endsWith(output, ".gltf");
    if (!ply && !glb && !gltf && !endsWith(output, ".obj"))
        throw UsageError("--out: expected a .obj, .ply, .glb or .gltf file, got '" + output + "'");

    options.table.generateFVarTables = true;  // the UVs, when the mesh has them
    const Surface surface = loadSurface(options);
    const far::PatchTable& table = *surface.table;
    requireTessellationMemory(surface, samples);
    std::vector<OutputVertex> vertices;
    std::vector<std::uint32_t> indices;
    std::vector<osd::TessellationSample> tessellationSamples;
    if (backend == "vulkan") {
        const int status = tessellateOnVulkan(surface, samples, vertices, indices, tessellationSamples);
        if (status != 0) return status;
    } else {
        const osd::TessellationPattern pattern = osd::tessellationPattern(table, samples);
        const osd::CpuThreads threading = backend == "omp"   ? osd::CpuThreads::Omp
                                          : backend == "tbb" ? osd::CpuThreads::Tbb
                                                             : osd::CpuThreads::Serial;
        const osd::TessellationVertices tessellation = osd::tessellateVertices(
            table, surface.mesh.positions, pattern, osd::VertexAttributes::Curvature, threading);
        vertices.resize(pattern.vertices.size());
        for (std::size_t k = 0; k < vertices.size(); ++k) {
            const float* p = &tessellation.positions[3 * k];
            const float* n = &tessellation.normals[3 * k];
            const float* c = &tessellation.curvature[4 * k];
            vertices[k] = {{p[0], p[1], p[2], n[0], n[1], n[2], c[0], c[1], c[2], c[3]}, {0, 0}};
        }
        indices = pattern.indices;
        tessellationSamples = pattern.vertices;
    }
    const bool withUvs = addTextureCoordinates(surface, tessellationSamples, vertices);
    if (glb || gltf) {
        std::vector<GltfVertex> gltfVertices(vertices.size());
        for (std::size_t k = 0; k < vertices.size(); ++k) {
            const float* v = vertices[k].values;
            gltfVertices[k] = {{v[0], v[1], v[2]}, {v[3], v[4], v[5]}, {vertices[k].uv[0], vertices[k].uv[1]}, v[6], v[7]};
        }
        GltfStatistics stats;
        writeOutput(output, [&](std::ostream& out) {
            stats = writeGltf(out, std::move(gltfVertices), indices, withUvs, glb, "osdg2 tessellate");
        });
        std::cerr << "osdg2 tessellate: " << table.GetNumPatchesTotal() << " patches, " << stats.inputVertices
                  << " vertices (" << stats.vertices << " after merging equal ones), " << stats.triangles
                  << " triangles, vertex cache miss ratio " << stats.acmrBefore << " -> " << stats.acmrAfter
                  << (withUvs ? ", UVs" : "") << " -> " << output << "\n";
        return 0;
    }
    writeOutput(output, [&](std::ostream& out) {
        if (ply)
            writePly(out, vertices, indices, withUvs);
        else
            writeObj(out, vertices, indices, withUvs);
    });
    std::cerr << "osdg2 tessellate: " << table.GetNumPatchesTotal() << " patches, " << vertices.size() << " vertices, "
              << indices.size() / 3 << " triangles" << (withUvs ? ", UVs" : "") << " -> " << output << "\n";
    return 0;
}

}  // namespace osdg2::cli
