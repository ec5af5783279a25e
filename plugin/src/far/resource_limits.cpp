// Resource limits: the memory available, and what a patch table will need,
// estimated from the base level before anything is refined.
#include "osdg2/far/resource_limits.h"

#include "osdg2/stencil/cap_stencil.h"

#include <opensubdiv/sdc/crease.h>

#include <sys/resource.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <fstream>
#include <limits>
#include <sstream>

namespace osdg2::far {

namespace {

constexpr std::uint64_t kUnknown = std::numeric_limits<std::uint64_t>::max();

// "123", "64K", "512M", "16G" (powers of 1024).
std::uint64_t parseBytes(const std::string& text) {
    std::size_t end = 0;
    unsigned long long value = 0;
    try {
        value = std::stoull(text, &end);
    } catch (const std::exception&) {
        end = std::string::npos;
    }
    int shift = 0;
    if (end != std::string::npos && end + 1 == text.size()) {
        const char suffix = static_cast<char>(std::toupper(static_cast<unsigned char>(text[end])));
        shift = suffix == 'K' ? 10 : suffix == 'M' ? 20 : suffix == 'G' ? 30 : -1;
        ++end;
    }
    if (end != text.size() || text.empty() || !std::isdigit(static_cast<unsigned char>(text[0])) || shift < 0 ||
        (shift > 0 && value > (kUnknown >> shift)))
        throw std::invalid_argument("OSDG2_MEMORY_LIMIT: expected bytes, or a number with K, M or G, got '" + text + "'");
    return static_cast<std::uint64_t>(value) << shift;
}

// A "Key: N kB" line of /proc/meminfo, in bytes; kUnknown when absent.
std::uint64_t meminfo(const std::string& key) {
    std::ifstream in("/proc/meminfo");
    std::string name;
    std::uint64_t kilobytes = 0;
    std::string unit;
    while (in >> name >> kilobytes >> unit)
        if (name == key + ":") return kilobytes * 1024;
    return kUnknown;
}

std::uint64_t cgroupRoom() {
    std::ifstream maxFile("/sys/fs/cgroup/memory.max"), currentFile("/sys/fs/cgroup/memory.current");
    std::string max;
    std::uint64_t current = 0;
    if (!(maxFile >> max) || max == "max" || !(currentFile >> current)) return kUnknown;
    const std::uint64_t limit = std::strtoull(max.c_str(), nullptr, 10);
    return limit > current ? limit - current : 0;
}

// "512 KiB", "262 MiB", "40 GiB" (rounded up).
std::string formatBytes(std::uint64_t bytes) {
    const char* units[] = {"bytes", "KiB", "MiB", "GiB", "TiB"};
    int unit = 0;
    long double value = static_cast<long double>(bytes);
    while (value >= 10240.0L && unit < 4) {
        value /= 1024.0L;
        ++unit;
    }
    std::ostringstream text;
    text << static_cast<std::uint64_t>(std::ceil(value)) << " " << units[unit];
    return text.str();
}

// Saturating: the footprints of absurd inputs must not wrap around.
std::uint64_t saturate(long double value) {
    return value >= static_cast<long double>(kUnknown) ? kUnknown : static_cast<std::uint64_t>(value);
}

bool isIrregular(const OpenSubdiv::Far::TopologyLevel& base, OpenSubdiv::Far::Index v) {
    const int valence = base.GetVertexEdges(v).size();
    if (valence == 0) return false;
    const bool regular = base.IsVertexBoundary(v) ? (valence == 3 || valence == 2) : valence == 4;
    return !regular || base.IsVertexNonManifold(v) || base.GetVertexSharpness(v) > 0.0f;
}

}  // namespace

std::uint64_t availableMemory() {
    if (const char* limit = std::getenv("OSDG2_MEMORY_LIMIT"); limit && *limit) return parseBytes(limit);
    std::uint64_t available = kUnknown;
    const std::uint64_t memory = meminfo("MemAvailable"), swap = meminfo("SwapFree");
    if (memory != kUnknown) available = memory + (swap == kUnknown ? 0 : swap);
    for (int resource : {RLIMIT_AS, RLIMIT_DATA}) {
        rlimit limit{};
        if (getrlimit(resource, &limit) == 0 && limit.rlim_cur != RLIM_INFINITY)
            available = std::min<std::uint64_t>(available, limit.rlim_cur);
    }
    return std::min(available, cgroupRoom());
}

void requireMemory(std::uint64_t bytes, const std::string& what, const std::string& remedy) {
    const std::uint64_t available = availableMemory();
    if (bytes <= available) return;
    throw LimitError(what + " needs about " + formatBytes(bytes) + ", more than the " + formatBytes(available) +
                     " available (" + remedy + (remedy.empty() ? "" : "; ") + "OSDG2_MEMORY_LIMIT sets the budget)");
}

TableFootprint tableFootprint(const OpenSubdiv::Far::TopologyRefiner& refiner, int isolationLevel, int secondaryLevel) {
    using OpenSubdiv::Sdc::Crease;
    const OpenSubdiv::Far::TopologyLevel& base = refiner.GetLevel(0);
    TableFootprint footprint;
    footprint.isolationLevel = isolationLevel;
    footprint.secondaryLevel = secondaryLevel;
    auto irregular = [&](std::uint64_t valence) {
        footprint.valenceSum += valence;
        footprint.maxValence = static_cast<int>(std::max<std::uint64_t>(footprint.maxValence, valence));
        if (valence >= static_cast<std::uint64_t>(stencil::kMinValence) &&
            valence <= static_cast<std::uint64_t>(stencil::kMaxValence))
            footprint.capWeights += 64 * valence * (6 * valence + 1);
        footprint.gregoryWeights += 40 * valence * valence;
    };
    for (int f = 0; f < base.GetNumFaces(); ++f) {
        const int size = base.GetFaceVertices(f).size();
        footprint.ptexFaces += size == 4 ? 1 : static_cast<std::uint64_t>(size);
        if (size != 4) irregular(static_cast<std::uint64_t>(size));
    }
    for (int v = 0; v < base.GetNumVertices(); ++v)
        if (isIrregular(base, v)) irregular(static_cast<std::uint64_t>(base.GetVertexEdges(v).size()));
    for (int e = 0; e < base.GetNumEdges(); ++e) {
        const float sharpness = base.GetEdgeSharpness(e);
        if (sharpness <= 0.0f || base.IsEdgeBoundary(e)) continue;
        const int depth = sharpness >= Crease::SHARPNESS_INFINITE
                              ? isolationLevel
                              : std::min(isolationLevel, static_cast<int>(std::ceil(sharpness)));
        footprint.creaseSegments += std::uint64_t{1} << std::clamp(depth, 0, 62);
    }
    return footprint;
}

std::uint64_t estimatedTableBytes(const TableFootprint& footprint) {
    // Patches: one per ptex face, about three per level and edge around each
    // irregular vertex, six per segment of a sharp edge at the depth where
    // it decays; stencil weights: about 40 per patch (the refined vertices),
    // plus the caps' and Gregory points' dense rows. Per patch about 1 KB
    // (Far's table, ours, the refiner); per weight 16 bytes (double, float,
    // index).
    const long double patches = static_cast<long double>(footprint.ptexFaces) +
                                3.0L * std::max(1, footprint.isolationLevel) * footprint.valenceSum +
                                6.0L * footprint.creaseSegments;
    const long double weights = 40.0L * patches + footprint.capWeights + footprint.gregoryWeights;
    return saturate(1024.0L * patches + 16.0L * weights);
}

void requireTableResources(const TableFootprint& footprint) {
    if (footprint.maxValence > kMaxVertexValence)
        throw LimitError("a vertex of valence " + std::to_string(footprint.maxValence) + " (or a face of as many vertices): " +
                         "osdg2 takes at most " + std::to_string(kMaxVertexValence) +
                         " (the end caps' stencils grow with the square of the valence)");
    requireMemory(estimatedTableBytes(footprint),
                  "a patch table of " + std::to_string(footprint.ptexFaces) + " ptex faces at isolation level " +
                      std::to_string(footprint.isolationLevel),
                  "a lower isolation level needs less");
}

}  // namespace osdg2::far
