// What a patch table holds, part by part (osdg2 info, bench patches).
#include "osdg2/far/patch_table.h"

#include <algorithm>
#include <set>

namespace osdg2::far {

namespace Far = OpenSubdiv::Far;

namespace {

template <class T>
std::size_t bytesOf(const std::vector<T>& values) {
    return values.size() * sizeof(T);
}

// Rows [begin, end): their sizes, offsets, indices and float weights.
std::size_t rowBytes(const StencilTable& table, int begin, int end) {
    if (begin >= end) return 0;
    const std::size_t first = table.offsets[begin];
    const std::size_t last = table.offsets[end - 1] + static_cast<std::size_t>(table.sizes[end - 1]);
    return static_cast<std::size_t>(end - begin) * 2 * sizeof(int) + (last - first) * (sizeof(int) + sizeof(float));
}

}  // namespace

TableMemory measureMemory(const PatchTable& table) {
    TableMemory memory;
    const StencilTable& stencils = table.GetControlPointStencilTable();
    memory.baseCopies = rowBytes(stencils, 0, stencils.numCopies);
    memory.stage1Stencils = rowBytes(stencils, stencils.numCopies, stencils.FirstLocalPoint());
    memory.localPointRows = rowBytes(stencils, stencils.FirstLocalPoint(), stencils.GetNumStencils());
    memory.doubleWeights = bytesOf(stencils.weights);
    const SpectralCaps& caps = stencils.caps;
    memory.capTables = bytesOf(caps.tableOf) + bytesOf(caps.ringOffsets) + bytesOf(caps.ringPoints) +
                       bytesOf(caps.pointOffsets) + bytesOf(caps.sources) +
                       caps.tables.size() * sizeof(caps.tables.front());
    for (const auto& valence : caps.tables)
        memory.capValenceTables += valence->modeBytes();
    int entries = 0;
    for (int p = 0; p < table.GetNumPatchesTotal(); ++p)
        entries = std::max(entries, table.GetPatch(p).firstControlPoint + table.GetPatch(p).numControlPoints);
    memory.controlPoints = static_cast<std::size_t>(entries) * sizeof(int);
    memory.patchArrays = static_cast<std::size_t>(table.GetNumPatchesTotal()) * sizeof(PatchTable::Patch);
    const Far::PatchTable& farTable = table.GetFarPatchTable();
    memory.farTable = farTable.GetPatchControlVerticesTable().size() * sizeof(Far::Index) +
                      farTable.GetPatchParamTable().size() * sizeof(Far::PatchParam);
    if (const Far::StencilTableReal<double>* local = farTable.GetLocalPointStencilTable<double>())
        memory.farTable += bytesOf(local->GetSizes()) + bytesOf(local->GetOffsets()) +
                           bytesOf(local->GetControlIndices()) + bytesOf(local->GetWeights());
    return memory;
}

CapStorage::Part CapStorage::total() const {
    Part sum;
    for (const auto& [valence, part] : byValence) {
        sum.caps += part.caps;
        sum.capPoints += part.capPoints;
        sum.filteredRingPoints += part.filteredRingPoints;
        sum.patchIndexBytes += part.patchIndexBytes;
    }
    return sum;
}

CapStorage measureCapStorage(const PatchTable& table) {
    const SpectralCaps& caps = table.GetControlPointStencilTable().caps;
    CapStorage storage;
    const auto valenceOf = [&](int cap) { return caps.tables[caps.tableOf[cap]]->valence(); };
    for (int cap = 0; cap < caps.GetNumCaps(); ++cap) {
        CapStorage::Part& part = storage.byValence[valenceOf(cap)];
        const std::size_t points = caps.pointOffsets[cap + 1] - caps.pointOffsets[cap];
        const std::size_t ring = caps.lowPassModes >= 0 ? caps.ringOffsets[cap + 1] - caps.ringOffsets[cap] - 1 : 0;
        ++part.caps;
        part.capPoints += points - ring;
        part.filteredRingPoints += ring;
    }
    // The interior caps' patches (their first point is a cap point), each index block once.
    std::set<int> blocks;
    for (int p = 0; p < table.GetNumPatchesTotal(); ++p) {
        const PatchTable::Patch& patch = table.GetPatch(p);
        if (patch.kind != PatchKind::Biseptic && patch.kind != PatchKind::BisepticModes) continue;
        const int first = table.GetPatchControlPoints()[patch.firstControlPoint] - caps.firstPoint;
        if (caps.GetNumCaps() == 0 || first < 0 || first >= caps.GetNumPoints()) continue;  // a fan's patch
        if (!blocks.insert(patch.firstControlPoint).second) continue;
        storage.byValence[valenceOf(caps.CapOfPoint(first))].patchIndexBytes +=
            static_cast<std::size_t>(patch.numControlPoints) * sizeof(int);
    }
    return storage;
}

}  // namespace osdg2::far
