// The spectral caps as rows on request, and the two-stage stencil table
// composed into one stage over the base cage.
#include "osdg2/far/patch_table.h"

#include <algorithm>
#include <cstddef>

namespace osdg2::far {

int SpectralCaps::CapOfPoint(int i) const {
    return static_cast<int>(std::upper_bound(pointOffsets.begin(), pointOffsets.end(), i) - pointOffsets.begin()) - 1;
}

// Patch k's point r is sum_c W(r, c) P(rot_k^-1(c)), W the sector-0 weights
// (CapStencil::sectorWeight): the dense form of what SpectralCap sums.
void SpectralCaps::AppendRow(int i, std::vector<int>& rowIndices, std::vector<double>& rowWeights) const {
    const int cap = CapOfPoint(i);
    if (lowPassModes >= 0) return appendLowPassRow(cap, i - pointOffsets[cap], rowIndices, rowWeights);
    const stencil::CapStencil& dense = tables[tableOf[cap]]->dense();
    const int n = dense.valence, k = sources[i] / 64, r = sources[i] % 64;
    const int* ring = ringPoints.data() + ringOffsets[cap];
    for (int column = 0; column < dense.columns(); ++column) {
        const double w = dense.weights(r, column);
        if (w == 0.0) continue;
        const int label = column == 0 ? 0 : 1 + 6 * (((column - 1) / 6 + k) % n) + (column - 1) % 6;
        rowIndices.push_back(ring[label]);
        rowWeights.push_back(w);
    }
}

// A low-pass cap's point: a mode point's row (SpectralCap::lowPassModeRow)
// or a filtered column's (lowPassKernel: column (k, m) = sum_k' f(k - k') (k', m)).
void SpectralCaps::appendLowPassRow(int cap, int local, std::vector<int>& rowIndices,
                                    std::vector<double>& rowWeights) const {
    const stencil::SpectralCap& table = *tables[tableOf[cap]];
    const int n = table.valence(), modePoints = 64 * (2 * stencil::keptModes(n, lowPassModes) + 1);
    const int* ring = ringPoints.data() + ringOffsets[cap];
    std::vector<double> weights(6 * static_cast<std::size_t>(n) + 1, 0.0);
    if (local < modePoints) {
        table.lowPassModeRow(lowPassModes, local, weights.data());
    } else {
        const int k = (local - modePoints) / 6, m = (local - modePoints) % 6;
        const std::vector<double> kernel = stencil::lowPassKernel(n, lowPassModes);
        for (int j = 0; j < n; ++j) weights[1 + 6 * j + m] = kernel[(k - j + n) % n];
    }
    for (std::size_t column = 0; column < weights.size(); ++column) {
        if (weights[column] == 0.0) continue;
        rowIndices.push_back(ring[column]);
        rowWeights.push_back(weights[column]);
    }
}

StencilTable denseCapStencils(const StencilTable& table) {
    StencilTable rows = table;
    rows.caps = SpectralCaps();
    for (int i = 0; i < table.caps.GetNumPoints(); ++i) {
        rows.offsets.push_back(static_cast<int>(rows.indices.size()));
        table.caps.AppendRow(i, rows.indices, rows.weights);
        rows.sizes.push_back(static_cast<int>(rows.indices.size()) - rows.offsets.back());
    }
    rows.numLocalPoints += table.caps.GetNumPoints();
    rows.weightsFloat.assign(rows.weights.begin(), rows.weights.end());
    return rows;
}

// Each local point's row is sum_k w_k S(i_k), S(i) the base-cage stencil of
// control point i. The sums carry their rounding errors along (Knuth's
// two-sum) and add them at the end, so that every composed weight is rounded
// once: summed plainly, the rows of valence-64 caps were off affine
// invariance by 6e-15.
StencilTable baseCageStencils(const StencilTable& twoStage) {
    const StencilTable withRows = twoStage.caps.GetNumPoints() > 0 ? denseCapStencils(twoStage) : StencilTable();
    const StencilTable& table = twoStage.caps.GetNumPoints() > 0 ? withRows : twoStage;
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
