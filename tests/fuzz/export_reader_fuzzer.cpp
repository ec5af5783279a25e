// libFuzzer target: the stand-alone export reader (tools/export_reader) on
// arbitrary bytes, both formats (binary when the bytes start with the magic,
// JSON otherwise). A file either reads or throws std::runtime_error; what
// reads is used as an engine would: patch lookups, control points and
// evaluation of a few patches, the tessellation rule.
#include "../../tools/export_reader/osdg2_export_reader.h"

#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
    const std::string bytes(reinterpret_cast<const char*>(data), size);
    osdg2_export::Table table;
    try {
        table = osdg2_export::readBuffer(bytes);
    } catch (const std::runtime_error&) {
        return 0;
    }
    // Bounded work on what was read.
    for (int face = 0; face < static_cast<int>(table.ptexFaces.size()) && face < 64; ++face)
        for (double u : {0.0, 0.3, 1.0}) (void)table.findPatch(face, u, 1.0 - u);
    if (table.numBaseVertices > 100000) return 0;
    std::vector<float> base(3 * static_cast<std::size_t>(table.numBaseVertices));
    for (std::size_t k = 0; k < base.size(); ++k) base[k] = static_cast<float>(k % 7) - 3.0f;
    const std::vector<float> points = table.controlPoints(base);
    for (int p = 0; p < static_cast<int>(table.patches.size()) && p < 16; ++p) {
        (void)table.evaluateLocal<float>(points, p, 0.0f, 0.0f);
        (void)table.evaluateLocal<float>(points, p, 0.25f, 1.0f);
        for (std::size_t c = 0; c < table.uvChannels.size(); ++c)
            (void)table.evaluateUv(static_cast<int>(c), p, table.patches[p].u0(), table.patches[p].v0());
        for (int slot = 0; slot < osdg2_export::tessellationTriangleCount(3); ++slot)
            (void)osdg2_export::tessellationTriangle(3, static_cast<unsigned>(table.patches[p].transition), slot);
    }
    return 0;
}
