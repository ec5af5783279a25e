// osdg2 export: the patch table for other programs (docs/export-format.md):
// --bezier, every patch's points in space; --stencils, the stencil table from
// the base cage to every patch point plus the patch list, as JSON or binary.
#include "command.h"
#include "surface.h"

#include "osdg2/far/export_table.h"
#include "osdg2/osd/cpu_evaluator.h"

#include <cstdint>
#include <cstdio>
#include <cstring>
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
        const osd::Osd::BufferDescriptor desc(0, 3, 3);
        osd::CpuEvaluator::EvalStencils<double>(surface.mesh.positions.front().data(), desc, points.front().data(),
                                                desc, exported.stencils);
    }
    out << "{" << headerJson(surface) << ",\n \"patches\": [";
    for (std::size_t p = 0; p < exported.patches.size(); ++p) {
        const far::ExportPatch& patch = exported.patches[p];
        out << (p ? ",\n  " : "\n  ") << patchHeaderJson(patch) << ", \"cv\": [";
        for (int k = 0; k < patch.numControlPoints; ++k) {
            const Eigen::Vector3d& point = points[exported.controlPoints[patch.firstControlPoint + k]];
            out << (k ? "," : "") << "[" << formatNumber(point.x()) << "," << formatNumber(point.y()) << ","
                << formatNumber(point.z()) << "]";
        }
        out << "]}";
    }
    out << "]}\n";
}

template <class T>
void writeArray(std::ostream& out, const std::vector<T>& values) {
    out << "[";
    for (std::size_t i = 0; i < values.size(); ++i) {
        if (i) out << ",";
        if constexpr (std::is_floating_point_v<T>)
            out << formatNumber(values[i]);
        else
            out << values[i];
    }
    out << "]";
}

void writeStencilJson(std::ostream& out, const Surface& surface, const far::ExportTable& exported) {
    const far::StencilTable& stencils = exported.stencils;
    out << "{\"format\": \"osdg2-stencils\", \"version\": 1, " << headerJson(surface)
        << ",\n \"base_vertices\": " << stencils.numBaseVertices
        << ", \"control_points\": " << stencils.GetNumStencils() << ",\n \"stencils\": {\"sizes\": ";
    writeArray(out, stencils.sizes);
    out << ",\n  \"offsets\": ";
    writeArray(out, stencils.offsets);
    out << ",\n  \"indices\": ";
    writeArray(out, stencils.indices);
    out << ",\n  \"weights\": ";
    writeArray(out, stencils.weights);
    out << "},\n \"patches\": [";
    for (std::size_t p = 0; p < exported.patches.size(); ++p) {
        const far::ExportPatch& patch = exported.patches[p];
        out << (p ? ",\n  " : "\n  ") << patchHeaderJson(patch) << ", \"cv\": [";
        for (int k = 0; k < patch.numControlPoints; ++k)
            out << (k ? "," : "") << exported.controlPoints[patch.firstControlPoint + k];
        out << "]}";
    }
    out << "]}\n";
}

// Little-endian regardless of the host (docs/export-format.md).
class BinaryWriter {
public:
    explicit BinaryWriter(std::ostream& out) : out_(out) {}
    void u32(std::uint32_t value) {
        char bytes[4];
        for (int b = 0; b < 4; ++b) bytes[b] = static_cast<char>((value >> (8 * b)) & 0xffu);
        out_.write(bytes, 4);
    }
    void i32(int value) { u32(static_cast<std::uint32_t>(value)); }
    void f64(double value) {
        std::uint64_t bits;
        std::memcpy(&bits, &value, sizeof bits);
        char bytes[8];
        for (int b = 0; b < 8; ++b) bytes[b] = static_cast<char>((bits >> (8 * b)) & 0xffu);
        out_.write(bytes, 8);
    }

private:
    std::ostream& out_;
};

int kindCode(far::PatchKind kind) {
    switch (kind) {
        case far::PatchKind::Regular: return 0;
        case far::PatchKind::Biseptic: return 1;
        case far::PatchKind::Gregory: return 2;
    }
    return -1;
}

void writeStencilBinary(std::ostream& out, const far::ExportTable& exported) {
    const far::StencilTable& stencils = exported.stencils;
    BinaryWriter writer(out);
    out.write("OSDG2STN", 8);
    writer.u32(1);  // version
    writer.u32(static_cast<std::uint32_t>(stencils.numBaseVertices));
    writer.u32(static_cast<std::uint32_t>(stencils.GetNumStencils()));
    writer.u32(static_cast<std::uint32_t>(stencils.indices.size()));
    writer.u32(static_cast<std::uint32_t>(exported.patches.size()));
    writer.u32(static_cast<std::uint32_t>(exported.controlPoints.size()));
    for (int size : stencils.sizes) writer.i32(size);
    for (int offset : stencils.offsets) writer.i32(offset);
    for (int index : stencils.indices) writer.i32(index);
    for (double weight : stencils.weights) writer.f64(weight);
    for (const far::ExportPatch& patch : exported.patches) {
        writer.i32(kindCode(patch.kind));
        writer.i32(patch.degree);
        writer.i32(patch.degree);
        writer.i32(patch.range.face);
        writer.f64(patch.range.u0);
        writer.f64(patch.range.v0);
        writer.f64(patch.range.size);
        writer.i32(patch.firstControlPoint);
        writer.i32(patch.numControlPoints);
    }
    for (int index : exported.controlPoints) writer.i32(index);
}

bool endsWith(const std::string& text, const std::string& suffix) {
    return text.size() >= suffix.size() && text.compare(text.size() - suffix.size(), suffix.size(), suffix) == 0;
}

}  // namespace

int runExport(const std::vector<std::string>& args) {
    SurfaceOptions options;
    std::string bezierPath, stencilPath;
    for (std::size_t i = 0; i < args.size(); ++i) {
        if (args[i] == "--bezier")
            bezierPath = optionValue(args, i);
        else if (args[i] == "--stencils")
            stencilPath = optionValue(args, i);
        else if (!parseSurfaceOption(args, i, options))
            throw UsageError("unknown argument '" + args[i] + "'");
    }
    if (options.meshPath.empty() && !options.defaultMesh) throw UsageError("MESH.obj (or --default) is required");
    if (bezierPath.empty() && stencilPath.empty()) throw UsageError("--bezier OUT.json or --stencils OUT is required");
    const bool binary = endsWith(stencilPath, ".bin");
    if (!stencilPath.empty() && !binary && !endsWith(stencilPath, ".json"))
        throw UsageError("--stencils: '" + stencilPath + "' must end in .json or .bin");
    const Surface surface = loadSurface(options);
    const far::ExportTable exported = far::buildExportTable(*surface.table);
    if (!bezierPath.empty())
        writeOutput(bezierPath, [&](std::ostream& out) { writeBezierJson(out, surface, exported); });
    if (!stencilPath.empty())
        writeOutput(stencilPath, [&](std::ostream& out) {
            if (binary)
                writeStencilBinary(out, exported);
            else
                writeStencilJson(out, surface, exported);
        });
    return 0;
}

}  // namespace osdg2::cli
