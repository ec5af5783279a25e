// The flat stencil table's first part: the base vertices as identity
// stencils (so that the table alone maps the cage to every control point),
// then OpenSubdiv's stencils of the refined vertices.
#include "patch_table_builder.h"

#include <cmath>
#include <stdexcept>

namespace osdg2::far {

StencilTable flatten(const Far::StencilTableReal<double>& table, int numBaseVertices, std::size_t extraRows,
                     std::size_t extraEntries) {
    StencilTable flat;
    flat.numBaseVertices = numBaseVertices;
    flat.numCopies = numBaseVertices;
    const std::size_t rows = numBaseVertices + table.GetNumStencils() + extraRows;
    const std::size_t entries = numBaseVertices + table.GetControlIndices().size() + extraEntries;
    flat.sizes.reserve(rows);
    flat.offsets.reserve(rows);
    flat.indices.reserve(entries);
    flat.weights.reserve(entries);
    flat.sizes.assign(numBaseVertices, 1);
    flat.offsets.resize(numBaseVertices);
    for (int v = 0; v < numBaseVertices; ++v) flat.offsets[v] = v;
    flat.indices = flat.offsets;
    flat.weights.assign(numBaseVertices, 1.0);
    flat.sizes.insert(flat.sizes.end(), table.GetSizes().begin(), table.GetSizes().end());
    for (const Far::Index offset : table.GetOffsets()) flat.offsets.push_back(numBaseVertices + offset);
    flat.indices.insert(flat.indices.end(), table.GetControlIndices().begin(), table.GetControlIndices().end());
    // Only as many weights as indices: without control vertices Far leaves
    // theirs at the end of its weight array (measured: numBaseVertices extra).
    const std::size_t count = table.GetControlIndices().size();
    if (table.GetWeights().size() < count) throw std::runtime_error("OpenSubdiv stencil table with fewer weights than indices");
    flat.weights.insert(flat.weights.end(), table.GetWeights().begin(), table.GetWeights().begin() + count);
    return flat;
}

void makeRowsAffine(StencilTable& table, int firstRow) {
    for (int row = firstRow; row < table.GetNumStencils(); ++row) {
        const int begin = table.offsets[row], end = begin + table.sizes[row];
        if (begin == end) continue;
        long double sum = 0.0L;
        int largest = begin;
        for (int e = begin; e < end; ++e) {
            sum += table.weights[e];
            if (std::abs(table.weights[e]) > std::abs(table.weights[largest])) largest = e;
        }
        table.weights[largest] += static_cast<double>(1.0L - sum);
    }
}

}  // namespace osdg2::far
