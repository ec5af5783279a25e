// The flat stencil table's first part: the base vertices as identity
// stencils (so that the table alone maps the cage to every control point),
// then the refined vertices' stencils, summed through Far::PrimvarRefiner.
#include "patch_table_builder.h"

#include <opensubdiv/far/primvarRefiner.h>

#include <cmath>
#include <stdexcept>

namespace osdg2::far {

namespace {

// Far::PrimvarRefiner's interface over stencils: a refined vertex's stencil
// is summed while it is open (PrimvarRefiner clears a vertex, then adds all
// of its sources before the next one), through a dense slot per base vertex,
// so that a vertex over k base vertices costs O(k) per source and not O(k)
// per entry: Far's StencilTableFactory searches its stencil for each entry,
// which at a valence-360 vertex was seconds.
class StencilSums {
public:
    struct Vertex {
        StencilSums* sums;
        int id;
        void Clear() { sums->open(id); }
        void AddWithWeight(const Vertex& source, double weight) { sums->add(source.id, weight); }
    };
    // Vertex `vertex` of one level: ids from `first` on.
    struct Level {
        StencilSums* sums;
        int first;
        Vertex operator[](int vertex) const { return {sums, first + vertex}; }
    };

    StencilSums(int numBase, int numVertices)
        : numBase_(numBase), start_(numVertices, 0), size_(numVertices, 0), slot_(numBase, -1) {}

    void open(int id) {
        close();
        open_ = id;
    }
    // The open stencil += weight * source's; zero weights add nothing, as in Far.
    void add(int source, double weight) {
        if (weight == 0.0) return;
        if (source < numBase_) {
            accumulate(source, weight);
            return;
        }
        for (std::size_t e = start_[source], end = e + size_[source]; e < end; ++e)
            accumulate(indices_[e], weight * weights_[e]);
    }
    void close() {
        if (open_ < 0) return;
        start_[open_] = indices_.size();
        size_[open_] = support_.size();
        for (std::size_t k = 0; k < support_.size(); ++k) {
            indices_.push_back(support_[k]);
            weights_.push_back(sums_[k]);
            slot_[support_[k]] = -1;
        }
        support_.clear();
        sums_.clear();
        open_ = -1;
    }
    // Rows numBase.. in id order, as Far's table with intermediate levels.
    void write(std::vector<int>& sizes, std::vector<int>& indices, std::vector<double>& weights) const {
        for (std::size_t id = numBase_; id < start_.size(); ++id) {
            sizes.push_back(static_cast<int>(size_[id]));
            indices.insert(indices.end(), indices_.begin() + start_[id], indices_.begin() + start_[id] + size_[id]);
            weights.insert(weights.end(), weights_.begin() + start_[id], weights_.begin() + start_[id] + size_[id]);
        }
    }

private:
    void accumulate(int base, double weight) {
        int& slot = slot_[base];
        if (slot < 0) {
            slot = static_cast<int>(support_.size());
            support_.push_back(base);
            sums_.push_back(0.0);
        }
        sums_[slot] += weight;
    }

    int numBase_;
    std::vector<std::size_t> start_, size_;
    std::vector<int> indices_;
    std::vector<double> weights_;
    std::vector<int> slot_, support_;
    std::vector<double> sums_;
    int open_ = -1;
};

}  // namespace

RefinedStencils refinedVertexStencils(const Far::TopologyRefiner& refiner) {
    const int numBase = refiner.GetLevel(0).GetNumVertices();
    StencilSums sums(numBase, refiner.GetNumVerticesTotal());
    const Far::PrimvarRefinerReal<double> primvarRefiner(refiner);
    int first = 0;
    for (int level = 1; level <= refiner.GetMaxLevel(); ++level) {
        const StencilSums::Level source{&sums, first};
        first += refiner.GetLevel(level - 1).GetNumVertices();
        StencilSums::Level destination{&sums, first};
        primvarRefiner.Interpolate(level, source, destination);
        sums.close();
    }
    RefinedStencils out;
    sums.write(out.sizes, out.indices, out.weights);
    return out;
}

StencilTable flatten(const RefinedStencils& refined, int numBaseVertices, std::size_t extraRows,
                     std::size_t extraEntries) {
    StencilTable flat;
    flat.numBaseVertices = numBaseVertices;
    flat.numCopies = numBaseVertices;
    const std::size_t rows = numBaseVertices + refined.sizes.size() + extraRows;
    const std::size_t entries = numBaseVertices + refined.indices.size() + extraEntries;
    flat.sizes.reserve(rows);
    flat.offsets.reserve(rows);
    flat.indices.reserve(entries);
    flat.weights.reserve(entries);
    flat.sizes.assign(numBaseVertices, 1);
    flat.offsets.resize(numBaseVertices);
    for (int v = 0; v < numBaseVertices; ++v) flat.offsets[v] = v;
    flat.indices = flat.offsets;
    flat.weights.assign(numBaseVertices, 1.0);
    int offset = numBaseVertices;
    for (const int size : refined.sizes) {
        flat.sizes.push_back(size);
        flat.offsets.push_back(offset);
        offset += size;
    }
    flat.indices.insert(flat.indices.end(), refined.indices.begin(), refined.indices.end());
    flat.weights.insert(flat.weights.end(), refined.weights.begin(), refined.weights.end());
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
