// The two-stage stencil table composed into one stage over the base cage.
#include "osdg2/far/patch_table.h"

#include <cstddef>

namespace osdg2::far {

// Each local point's row is sum_k w_k S(i_k), S(i) the base-cage stencil of
// control point i. The sums carry their rounding errors along (Knuth's
// two-sum) and add them at the end, so that every composed weight is rounded
// once: summed plainly, the rows of valence-64 caps were off affine
// invariance by 6e-15.
StencilTable baseCageStencils(const StencilTable& table) {
    StencilTable flat;
    flat.numBaseVertices = table.numBaseVertices;
    flat.numCopies = table.numCopies;
    const int first = table.FirstLocalPoint();
    const std::size_t firstEntries = first < table.GetNumStencils()
                                         ? static_cast<std::size_t>(table.offsets[first])
                                         : table.indices.size();
    flat.sizes.assign(table.sizes.begin(), table.sizes.begin() + first);
    flat.offsets.assign(table.offsets.begin(), table.offsets.begin() + first);
    flat.indices.assign(table.indices.begin(), table.indices.begin() + firstEntries);
    flat.weights.assign(table.weights.begin(), table.weights.begin() + firstEntries);
    std::vector<int> slotOf(table.numBaseVertices, -1), support;
    std::vector<double> sums, errors;
    for (int row = first; row < table.GetNumStencils(); ++row) {
        flat.offsets.push_back(static_cast<int>(flat.indices.size()));
        for (int k = table.offsets[row]; k < table.offsets[row] + table.sizes[row]; ++k) {
            const int point = table.indices[k];
            const double w = table.weights[k];
            for (int e = table.offsets[point]; e < table.offsets[point] + table.sizes[point]; ++e) {
                int& slot = slotOf[table.indices[e]];
                if (slot < 0) {
                    slot = static_cast<int>(support.size());
                    support.push_back(table.indices[e]);
                    sums.push_back(0.0);
                    errors.push_back(0.0);
                }
                const double term = w * table.weights[e], total = sums[slot] + term, back = total - sums[slot];
                errors[slot] += (sums[slot] - (total - back)) + (term - back);
                sums[slot] = total;
            }
        }
        for (std::size_t slot = 0; slot < support.size(); ++slot) {
            slotOf[support[slot]] = -1;
            const double weight = sums[slot] + errors[slot];
            if (weight == 0.0) continue;
            flat.indices.push_back(support[slot]);
            flat.weights.push_back(weight);
        }
        support.clear();
        sums.clear();
        errors.clear();
        flat.sizes.push_back(static_cast<int>(flat.indices.size()) - flat.offsets.back());
    }
    flat.weightsFloat.assign(flat.weights.begin(), flat.weights.end());
    return flat;
}

}  // namespace osdg2::far
