// Far's form of the stencil tables (no identity rows, one stage over the base
// vertices) for OpenSubdiv's own evaluators: Far's refined-vertex stencils,
// the patch table's local points, and the two composed.
#include "osdg2/far/stencil_table_factory.h"

#include "patch_table_builder.h"

#include <memory>
#include <optional>
#include <stdexcept>
#include <string>

namespace osdg2::far {

namespace {

// Removes the leading identity rows (one entry each).
void dropCopies(StencilTable& table) {
    const int copies = table.numCopies;
    if (copies == 0) return;
    const int entries = table.GetNumStencils() > copies ? table.offsets[copies] : static_cast<int>(table.indices.size());
    table.sizes.erase(table.sizes.begin(), table.sizes.begin() + copies);
    table.offsets.erase(table.offsets.begin(), table.offsets.begin() + copies);
    for (int& offset : table.offsets) offset -= entries;
    table.indices.erase(table.indices.begin(), table.indices.begin() + entries);
    table.weights.erase(table.weights.begin(), table.weights.begin() + entries);
    if (!table.weightsFloat.empty())
        table.weightsFloat.erase(table.weightsFloat.begin(), table.weightsFloat.begin() + entries);
    table.numCopies = 0;
}

// Far's stencils row by row (by their offsets: Far's weight array may hold
// more entries than its rows use).
RefinedStencils rowsOf(const Far::StencilTableReal<double>& farTable) {
    RefinedStencils rows;
    for (int s = 0; s < farTable.GetNumStencils(); ++s) {
        const int size = farTable.GetSizes()[s], offset = farTable.GetOffsets()[s];
        rows.sizes.push_back(size);
        rows.indices.insert(rows.indices.end(), farTable.GetControlIndices().begin() + offset,
                            farTable.GetControlIndices().begin() + offset + size);
        rows.weights.insert(rows.weights.end(), farTable.GetWeights().begin() + offset,
                            farTable.GetWeights().begin() + offset + size);
    }
    return rows;
}

}  // namespace

void StencilTable::requireFarForm(const char* accessor) const {
    if (numCopies != 0 || numLocalPoints != 0 || caps.GetNumPoints() != 0)
        throw std::logic_error(std::string("StencilTable::") + accessor +
                               ": OpenSubdiv's evaluator applies one stage that computes the points after the base "
                               "vertices; this table has " +
                               (numLocalPoints != 0 || caps.GetNumPoints() != 0 ? "two stages" : "identity rows for the base vertices") +
                               ": build Far's form with StencilTableFactory::Create and AppendLocalPointStencilTable");
    if (weightsFloat.size() != weights.size())
        throw std::logic_error(std::string("StencilTable::") + accessor + ": the table has no float weights");
}

const StencilTable* PatchTable::GetLocalPointStencilTable() const {
    if (stencils_.numLocalPoints == 0 && stencils_.caps.GetNumPoints() == 0) return nullptr;
    if (!localPointStencils_) {
        // Far's form has rows only: the spectral caps become rows over their 2-rings.
        std::optional<StencilTable> dense;
        if (stencils_.caps.GetNumPoints() > 0) dense = denseCapStencils(stencils_);
        const StencilTable& rows = dense ? *dense : stencils_;
        auto local = std::make_unique<StencilTable>();
        const int first = rows.FirstLocalPoint();
        local->numBaseVertices = first;
        // Row by row: the rows' entries need not be stored in row order.
        for (int r = first; r < rows.GetNumStencils(); ++r) {
            const auto begin = static_cast<std::size_t>(rows.offsets[r]), end = begin + rows.sizes[r];
            local->sizes.push_back(rows.sizes[r]);
            local->offsets.push_back(static_cast<int>(local->indices.size()));
            local->indices.insert(local->indices.end(), rows.indices.begin() + begin, rows.indices.begin() + end);
            local->weights.insert(local->weights.end(), rows.weights.begin() + begin, rows.weights.begin() + end);
        }
        local->weightsFloat.assign(local->weights.begin(), local->weights.end());
        localPointStencils_ = std::move(local);
    }
    return localPointStencils_.get();
}

const StencilTable* StencilTableFactory::Create(const Far::TopologyRefiner& refiner, Options options) {
    Far::StencilTableFactoryReal<double>::Options inDouble;
    inDouble.interpolationMode = options.interpolationMode;
    inDouble.generateOffsets = true;
    inDouble.generateControlVerts = false;  // flatten writes them
    inDouble.generateIntermediateLevels = options.generateIntermediateLevels;
    inDouble.factorizeIntermediateLevels = options.factorizeIntermediateLevels;
    inDouble.maxLevel = options.maxLevel;
    inDouble.fvarChannel = options.fvarChannel;
    const std::unique_ptr<const Far::StencilTableReal<double>> farTable(
        Far::StencilTableFactoryReal<double>::Create(refiner, inDouble));
    if (!farTable) throw std::runtime_error("StencilTableFactory::Create: OpenSubdiv could not build the stencils");
    auto table = std::make_unique<StencilTable>(flatten(rowsOf(*farTable), refiner.GetLevel(0).GetNumVertices(), 0, 0));
    table->weightsFloat.assign(table->weights.begin(), table->weights.end());
    if (!options.generateControlVerts) dropCopies(*table);
    return table.release();
}

const StencilTable* StencilTableFactory::AppendLocalPointStencilTable(const Far::TopologyRefiner& refiner,
                                                                      const StencilTable* baseStencils,
                                                                      const StencilTable* localPoints,
                                                                      bool factorize) {
    if (!baseStencils) throw std::invalid_argument("AppendLocalPointStencilTable: no base stencils");
    if (!factorize)
        throw std::invalid_argument("AppendLocalPointStencilTable: factorize = false is not supported (local points "
                                    "over refined points are a second stage)");
    const int numBase = refiner.GetLevel(0).GetNumVertices();
    if (baseStencils->numBaseVertices != numBase || baseStencils->numLocalPoints != 0)
        throw std::invalid_argument("AppendLocalPointStencilTable: the base stencils are not over this refiner's " +
                                    std::to_string(numBase) + " base vertices");
    const int computed = baseStencils->FirstControlPoint() + baseStencils->GetNumStencils();
    if (!localPoints) return new StencilTable(*baseStencils);
    if (localPoints->numBaseVertices != computed || computed != refiner.GetNumVerticesTotal())
        throw std::invalid_argument(
            "AppendLocalPointStencilTable: the local points read " + std::to_string(localPoints->numBaseVertices) +
            " points, the base stencils and the base vertices give " + std::to_string(computed) + " and the refiner has " +
            std::to_string(refiner.GetNumVerticesTotal()) +
            ": the refiner is not the patch table's refinement (PatchTable::GetRefinementNote says why), or the "
            "stencils lack intermediate levels");
    // Both stages in one table (identity rows, the base stencils, the local
    // points), composed by baseCageStencils.
    StencilTable twoStage;
    twoStage.numBaseVertices = numBase;
    twoStage.numCopies = numBase;
    auto append = [&twoStage](const StencilTable& rows, int indexShift) {
        const int entryShift = static_cast<int>(twoStage.indices.size()) - (rows.offsets.empty() ? 0 : rows.offsets[0]);
        twoStage.sizes.insert(twoStage.sizes.end(), rows.sizes.begin(), rows.sizes.end());
        for (const int offset : rows.offsets) twoStage.offsets.push_back(offset + entryShift);
        for (const int index : rows.indices) twoStage.indices.push_back(index + indexShift);
        twoStage.weights.insert(twoStage.weights.end(), rows.weights.begin(), rows.weights.end());
    };
    if (baseStencils->FirstControlPoint() != 0) {
        StencilTable identity;
        identity.sizes.assign(numBase, 1);
        for (int v = 0; v < numBase; ++v) identity.offsets.push_back(v);
        identity.indices = identity.offsets;
        identity.weights.assign(numBase, 1.0);
        append(identity, 0);
    }
    append(*baseStencils, 0);
    append(*localPoints, 0);
    twoStage.numLocalPoints = localPoints->GetNumStencils();
    auto composed = std::make_unique<StencilTable>(baseCageStencils(twoStage));
    if (baseStencils->FirstControlPoint() != 0) dropCopies(*composed);
    return composed.release();
}

}  // namespace osdg2::far
