// Resource limits: inputs whose tables would exhaust memory or take hours are
// refused before the work starts, with one line that names the quantity and
// the limit (README, "Limits and guarantees").
#pragma once

#include <opensubdiv/far/topologyRefiner.h>

#include <cstdint>
#include <stdexcept>
#include <string>

namespace osdg2::far {

// A limit exceeded. The message is one line with the limit in it; it does not
// name the mesh (the caller adds it, as the CLI does).
class LimitError : public std::runtime_error {
public:
    using std::runtime_error::runtime_error;
};

// Most faces at a vertex, and vertices in a face (whose centre has that
// valence after one refinement). Above kMaxValence (360) a vertex gets
// OpenSubdiv's Gregory end caps, whose stencils hold about 40 n^2 weights
// built in O(n^3): a 1000-face fan took 56 s and 1.8 GB here, 10,000 faces
// would take a hundred times the memory and a thousand times the time.
constexpr int kMaxVertexValence = 1024;

// The memory osdg2 plans with, in bytes: OSDG2_MEMORY_LIMIT when set (bytes,
// or a number with the suffix K, M or G: powers of 1024), else the least of
// MemAvailable plus free swap (/proc/meminfo), RLIMIT_AS, RLIMIT_DATA and the
// cgroup's memory.max less its current use; UINT64_MAX when none is known.
// Throws std::invalid_argument for a malformed OSDG2_MEMORY_LIMIT.
std::uint64_t availableMemory();

// Throws LimitError "<what> needs about X MiB, more than the Y MiB available
// (<remedy>; OSDG2_MEMORY_LIMIT sets the budget)" when `bytes` exceeds
// availableMemory() (amounts in bytes, KiB, MiB or GiB, whichever reads best).
void requireMemory(std::uint64_t bytes, const std::string& what, const std::string& remedy);

// What drives the size of a patch table, read from the base level before any
// refinement (tableFootprint), or given directly (tests, planning).
struct TableFootprint {
    std::uint64_t ptexFaces = 0;
    int isolationLevel = 0, secondaryLevel = 0;
    std::uint64_t valenceSum = 0;         // over the base level's irregular vertices and non-quad faces
    std::uint64_t capWeights = 0;         // sum of 64 n (6n + 1) over those of valence 3..360 (the caps' rows)
    std::uint64_t gregoryWeights = 0;     // sum of 40 n^2 over all of them (Far's Gregory end caps)
    std::uint64_t creaseSegments = 0;     // sum over sharp interior base edges of 2^(depth isolated along them)
    int maxValence = 0;
};
TableFootprint tableFootprint(const OpenSubdiv::Far::TopologyRefiner& refiner, int isolationLevel, int secondaryLevel);

// An estimate of far::PatchTableFactory::Create's peak memory for the
// footprint: 0.9-1.8 times the peak measured on OpenSubdiv's shapes
// (catmark_car, rook, bishop, helmet, pole360, cubes_infsharp at levels 2..10).
std::uint64_t estimatedTableBytes(const TableFootprint& footprint);

// Throws LimitError for a valence above kMaxVertexValence, and requireMemory's
// for a table larger than the memory available.
void requireTableResources(const TableFootprint& footprint);

}  // namespace osdg2::far
