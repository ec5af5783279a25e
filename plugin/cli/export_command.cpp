// osdg2 export: the patch table for other programs (docs/export-format.md):
// --bezier, every patch's points in space; --stencils, the stencil table from
// the base cage to every shared patch control point plus the patch list, the
// ptex face origins and the UV channels, as JSON or binary (format version 2).
#include "command.h"
#include "surface.h"

#include "osdg2/far/export_table.h"
#include "osdg2/far/face_varying.h"
#include "osdg2/osd/cpu_evaluator.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <iostream>
#include <ostream>
#include <type_traits>

namespace osdg2::cli {

namespace {

std::string jsonString(const std::string& text) {
    std::string quoted = "\"";
    for (const char c : text) {
        if (c == '"' || c == '\\') {
            quoted += '\\';
            quoted += c;
        } else if (static_cast<unsigned char>(c) < 0x20) {
            char escape[8];
            std::snprintf(escape, sizeof escape, "\\u%04x", static_cast<unsigned>(c));
            quoted += escape;
        } else {
            quoted += c;
        }
    }
    return quoted + "\"";
}

std::string degreeJson(const far::ExportPatch& patch) {
    if (patch.degree < 0) return "null";
    return "[" + std::to_string(patch.degree) + "," + std::to_string(patch.degree) + "]";
}

// The fields every patch entry of both JSON exports shares.
std::string patchHeaderJson(const far::ExportPatch& patch) {
    return std::string("{\"face\": ") + std::to_string(patch.range.face) + ", \"u0\": " +
           formatNumber(patch.range.u0) + ", \"v0\": " + formatNumber(patch.range.v0) +
           ", \"size\": " + formatNumber(patch.range.size) + ", \"kind\": \"" + far::patchKindName(patch.kind) +
           "\", \"degree\": " + degreeJson(patch);
}

std::string headerJson(const Surface& surface) {
    return "\"mesh\": " + jsonString(surface.mesh.name) + ", \"variant\": \"" +
           stencil::variantName(surface.table->GetVariant()) +
           "\", \"isolation_level\": " + std::to_string(surface.table->GetIsolationLevel());
}

void writeBezierJson(std::ostream& out, const Surface& surface, const far::ExportTable& exported) {
    std::vector<Eigen::Vector3d> points(exported.stencils.GetNumStencils());
    if (!points.empty()) {
        const OpenSubdiv::Osd::BufferDescriptor desc(0, 3, 3);
        osd::CpuEvaluator::EvalStencils<double>(surface.mesh.positions.front().data(), desc, points.front().data(),
                                                desc, exported.stencils);
    }
    out << "{" << headerJson(surface) << ",\n \"patches\": [";
    std::vector<Eigen::Vector3d> patchPoints;
    for (std::size_t p = 0; p < exported.patches.size(); ++p) {
        const far::ExportPatch& patch = exported.patches[p];
        patchPoints.assign(static_cast<std::size_t>(patch.numControlPoints), Eigen::Vector3d::Zero());
        const int* cvs = exported.controlPoints.data() + patch.firstControlPoint;
        if (patch.kind == far::PatchKind::Regular) {
            // B-spline points (boundary mask folded in) to bicubic Bezier points.
            const Eigen::Matrix<double, 16, 16> bezier = far::regularToBezier(*surface.table, static_cast<int>(p));
            for (int b = 0; b < 16; ++b)
                for (int k = 0; k < 16; ++k) patchPoints[b] += bezier(b, k) * points[cvs[k]];
        } else {
            for (int k = 0; k < patch.numControlPoints; ++k) patchPoints[k] = points[cvs[k]];
        }
        out << (p ? ",\n  " : "\n  ") << patchHeaderJson(patch) << ", \"cv\": [";
        for (int k = 0; k < patch.numControlPoints; ++k) {
            const Eigen::Vector3d& point = patchPoints[k];
            out << (k ? "," : "") << "[" << formatNumber(point.x()) << "," << formatNumber(point.y()) << ","
                << formatNumber(point.z()) << "]";
        }
        out << "]}";
    }
    out << "]}\n";
}

// What the stencil exports store: the table with every stencil's entries in
// increasing base vertex order and its weights as stored (rounded to float
// for --precision float, the rounding error of each row's sum moved onto its
// largest weight so that the stored row sums as the double one does), the
// ptex face origins and the UV channels (4 corner values per patch).
struct StencilExport {
    const far::ExportTable& table;
    bool doublePrecision = false;
    std::vector<int> sizes, indices;
    std::vector<double> weights;
    std::vector<far::PtexFaceOrigin> ptexFaces;
    std::vector<std::vector<Eigen::Vector2d>> uvChannels;
};

StencilExport prepareStencils(const Surface& surface, const far::ExportTable& table, bool doublePrecision) {
    StencilExport out{table, doublePrecision, {}, {}, {}, far::ptexFaceOrigins(*surface.refiner), {}};
    const far::StencilTable& stencils = table.stencils;
    out.sizes = stencils.sizes;
    std::vector<std::pair<int, double>> row;
    for (int s = 0; s < stencils.GetNumStencils(); ++s) {
        row.clear();
        double sum = 0.0;
        for (int k = stencils.offsets[s]; k < stencils.offsets[s] + stencils.sizes[s]; ++k) {
            row.emplace_back(stencils.indices[k], stencils.weights[k]);
            sum += stencils.weights[k];
        }
        std::sort(row.begin(), row.end());
        if (!doublePrecision && !row.empty()) {
            double stored = 0.0;
            std::size_t largest = 0;
            for (std::size_t k = 0; k < row.size(); ++k) {
                row[k].second = static_cast<float>(row[k].second);
                stored += row[k].second;
                if (std::abs(row[k].second) > std::abs(row[largest].second)) largest = k;
            }
            row[largest].second = static_cast<float>(row[largest].second + (sum - stored));
        }
        for (const auto& [index, weight] : row) {
            out.indices.push_back(index);
            out.weights.push_back(weight);
        }
    }
    if (!surface.mesh.faceUvIndices.empty()) {
        try {
            const far::FaceVaryingTable faceVarying(*surface.refiner, *surface.table, {surface.mesh.uvs});
            out.uvChannels.push_back(faceVarying.ExportCorners(0));
            if (!doublePrecision)
                for (Eigen::Vector2d& uv : out.uvChannels.back()) uv = uv.cast<float>().cast<double>();
        } catch (const std::invalid_argument& error) {
            std::cerr << "osdg2 export: " << surface.mesh.name << ": texture coordinates not exported: " << error.what()
                      << "\n";
        }
    }
    return out;
}

template <class T>
void writeArray(std::ostream& out, const std::vector<T>& values, bool doublePrecision = true) {
    out << "[";
    char number[32];
    for (std::size_t i = 0; i < values.size(); ++i) {
        if (i) out << ",";
        if constexpr (std::is_floating_point_v<T>) {
            std::snprintf(number, sizeof number, doublePrecision ? "%.17g" : "%.9g", values[i]);
            out << number;
        } else {
            out << values[i];
        }
    }
    out << "]";
}

void writeStencilJson(std::ostream& out, const Surface& surface, const StencilExport& data) {
    const far::ExportTable& table = data.table;
    out << "{\"format\": \"osdg2-stencils\", \"version\": 2, \"precision\": \""
        << (data.doublePrecision ? "double" : "float") << "\", " << headerJson(surface)
        << ",\n \"base_vertices\": " << table.stencils.numBaseVertices
        << ", \"control_points\": " << table.stencils.GetNumStencils() << ",\n \"stencils\": {\"sizes\": ";
    writeArray(out, data.sizes);
    out << ",\n  \"indices\": ";
    writeArray(out, data.indices);
    out << ",\n  \"weights\": ";
    writeArray(out, data.weights, data.doublePrecision);
    out << "},\n \"patches\": [";
    for (std::size_t p = 0; p < table.patches.size(); ++p) {
        const far::ExportPatch& patch = table.patches[p];
        out << (p ? ",\n  " : "\n  ") << "{\"kind\": \"" << far::patchKindName(patch.kind)
            << "\", \"face\": " << patch.range.face << ", \"level\": " << patch.level
            << ", \"u_index\": " << patch.uIndex << ", \"v_index\": " << patch.vIndex
            << ", \"boundary\": " << patch.boundary << ", \"transition\": " << patch.transition << ", \"cv\": [";
        for (int k = 0; k < patch.numControlPoints; ++k)
            out << (k ? "," : "") << table.controlPoints[patch.firstControlPoint + k];
        out << "]}";
    }
    out << "],\n \"ptex_faces\": [";
    for (std::size_t f = 0; f < data.ptexFaces.size(); ++f)
        out << (f ? "," : "") << "[" << data.ptexFaces[f].baseFace << "," << data.ptexFaces[f].corner << "]";
    out << "],\n \"uv_channels\": [";
    for (std::size_t c = 0; c < data.uvChannels.size(); ++c) {
        std::vector<double> values;
        for (const Eigen::Vector2d& uv : data.uvChannels[c]) values.insert(values.end(), {uv.x(), uv.y()});
        out << (c ? ",\n  " : "\n  ") << "{\"kind\": \"bilinear\", \"values\": ";
        writeArray(out, values, data.doublePrecision);
        out << "}";
    }
    out << "]}\n";
}

// Little-endian regardless of the host (docs/export-format.md).
class BinaryWriter {
public:
    explicit BinaryWriter(std::ostream& out) : out_(out) {}
    void bytes(std::uint64_t value, int count) {
        char buffer[8];
        for (int b = 0; b < count; ++b) buffer[b] = static_cast<char>((value >> (8 * b)) & 0xffu);
        out_.write(buffer, count);
    }
    void u16(std::uint32_t value) { bytes(value, 2); }
    void u32(std::uint32_t value) { bytes(value, 4); }
    void real(double value, bool doublePrecision) {
        if (doublePrecision) {
            std::uint64_t bits;
            std::memcpy(&bits, &value, sizeof bits);
            bytes(bits, 8);
        } else {
            const float single = static_cast<float>(value);
            std::uint32_t bits;
            std::memcpy(&bits, &single, sizeof bits);
            bytes(bits, 4);
        }
    }
    // LEB128: 7 bits per byte, low first.
    void uvarint(std::uint32_t value) {
        while (value >= 0x80u) {
            out_.put(static_cast<char>((value & 0x7fu) | 0x80u));
            value >>= 7;
        }
        out_.put(static_cast<char>(value));
    }

private:
    std::ostream& out_;
};

int kindCode(far::PatchKind kind) {
    switch (kind) {
        case far::PatchKind::Regular: return 0;
        case far::PatchKind::Biseptic: return 1;
        case far::PatchKind::Gregory: return 2;
        case far::PatchKind::BisepticModes: break;  // buildExportTable refuses low-pass tables
    }
    return -1;
}

void writeStencilBinary(std::ostream& out, const StencilExport& data) {
    const far::ExportTable& table = data.table;
    BinaryWriter writer(out);
    out.write("OSDG2STN", 8);
    writer.u32(2);  // version
    writer.u32(data.doublePrecision ? 1u : 0u);
    writer.u32(static_cast<std::uint32_t>(table.stencils.numBaseVertices));
    writer.u32(static_cast<std::uint32_t>(data.sizes.size()));
    writer.u32(static_cast<std::uint32_t>(data.indices.size()));
    writer.u32(static_cast<std::uint32_t>(table.patches.size()));
    writer.u32(static_cast<std::uint32_t>(table.controlPoints.size()));
    writer.u32(static_cast<std::uint32_t>(data.ptexFaces.size()));
    writer.u32(static_cast<std::uint32_t>(data.uvChannels.size()));
    for (int size : data.sizes) writer.uvarint(static_cast<std::uint32_t>(size));
    // Per stencil the base indices ascending: the first, then differences.
    for (std::size_t s = 0, k = 0; s < data.sizes.size(); ++s)
        for (int e = 0, previous = 0; e < data.sizes[s]; ++e, ++k) {
            writer.uvarint(static_cast<std::uint32_t>(data.indices[k] - previous));
            previous = data.indices[k];
        }
    for (double weight : data.weights) writer.real(weight, data.doublePrecision);
    for (const far::ExportPatch& patch : table.patches) {
        writer.u32(static_cast<std::uint32_t>(kindCode(patch.kind) | patch.level << 2 | patch.boundary << 8 |
                                              patch.transition << 12));
        writer.u32(static_cast<std::uint32_t>(patch.range.face));
        writer.u16(static_cast<std::uint32_t>(patch.uIndex));
        writer.u16(static_cast<std::uint32_t>(patch.vIndex));
    }
    // Differences from the previous point, zigzag-coded (small of either sign).
    int previous = 0;
    for (int point : table.controlPoints) {
        const int delta = point - previous;
        previous = point;
        writer.uvarint(delta >= 0 ? 2u * static_cast<std::uint32_t>(delta) : 2u * static_cast<std::uint32_t>(-delta) - 1u);
    }
    for (const far::PtexFaceOrigin& face : data.ptexFaces) {
        writer.u32(static_cast<std::uint32_t>(face.baseFace));
        writer.u32(static_cast<std::uint32_t>(face.corner));
    }
    for (const std::vector<Eigen::Vector2d>& channel : data.uvChannels) {
        writer.u32(0);  // bilinear UV patches
        for (const Eigen::Vector2d& uv : channel) {
            writer.real(uv.x(), data.doublePrecision);
            writer.real(uv.y(), data.doublePrecision);
        }
    }
}

bool endsWith(const std::string& text, const std::string& suffix) {
    return text.size() >= suffix.size() && text.compare(text.size() - suffix.size(), suffix.size(), suffix) == 0;
}

}  // namespace

int runExport(const std::vector<std::string>& args) {
    SurfaceOptions options;
    std::string bezierPath, stencilPath, precision;
    for (std::size_t i = 0; i < args.size(); ++i) {
        if (args[i] == "--bezier")
            bezierPath = optionValue(args, i);
        else if (args[i] == "--stencils")
            stencilPath = optionValue(args, i);
        else if (args[i] == "--precision")
            precision = optionValue(args, i);
        else if (args[i] == "--low-pass")
            throw UsageError("--low-pass: the export format has no mode patches (use info, eval or tessellate)");
        else if (!parseSurfaceOption(args, i, options))
            throw UsageError("unknown argument '" + args[i] + "'");
    }
    if (options.meshPath.empty() && !options.defaultMesh) throw UsageError("MESH.obj (or --default) is required");
    if (bezierPath.empty() && stencilPath.empty()) throw UsageError("--bezier OUT.json or --stencils OUT is required");
    const bool binary = endsWith(stencilPath, ".bin");
    if (!stencilPath.empty() && !binary && !endsWith(stencilPath, ".json"))
        throw UsageError("--stencils: '" + stencilPath + "' must end in .json or .bin");
    if (!precision.empty() && precision != "float" && precision != "double")
        throw UsageError("--precision: unknown precision '" + precision + "' (expected float or double)");
    if (!precision.empty() && stencilPath.empty()) throw UsageError("--precision applies to --stencils only");
    // Float for the binary form (what engines upload), double for JSON.
    const bool doublePrecision = precision.empty() ? !binary : precision == "double";
    const Surface surface = loadSurface(options);
    const far::ExportTable exported = far::buildExportTable(*surface.table);
    if (!bezierPath.empty())
        writeOutput(bezierPath, [&](std::ostream& out) { writeBezierJson(out, surface, exported); });
    if (!stencilPath.empty()) {
        const StencilExport data = prepareStencils(surface, exported, doublePrecision);
        writeOutput(stencilPath, [&](std::ostream& out) {
            if (binary)
                writeStencilBinary(out, data);
            else
                writeStencilJson(out, surface, data);
        });
    }
    return 0;
}

}  // namespace osdg2::cli
