// Shared pieces of the osdg2 command-line tool: argument errors, number
// parsing, atomic output files.
#pragma once

#include <functional>
#include <ostream>
#include <stdexcept>
#include <string>
#include <vector>

namespace osdg2::cli {

// A bad argument: main() prints "osdg2 <command>: <message>" and exits 2.
class UsageError : public std::runtime_error {
public:
    using std::runtime_error::runtime_error;
};

// Parses a whole decimal integer or throws UsageError naming `option`.
int parseInteger(const std::string& option, const std::string& text);

// The value after option `args[index]`; throws UsageError when missing.
const std::string& optionValue(const std::vector<std::string>& args, std::size_t& index);

// Writes through a temporary file in the same directory and renames it over
// `path`, so that a failure never leaves a half-written output. `path` "-"
// writes to standard output. Throws std::runtime_error naming the path.
void writeOutput(const std::string& path, const std::function<void(std::ostream&)>& write);

// For a Vulkan request in a build configured with -DOSDG2_VULKAN=OFF: prints
// "osdg2 <what>: no Vulkan back end in this build (...)" and returns 3, the
// exit code for a missing Vulkan device.
int reportNoVulkan(const std::string& what);

// The CPU back ends of eval and tessellate: `cpu` (one thread), `omp`
// (osd::OmpEvaluator's threads), `tbb` (osd::TbbEvaluator's). Sets the thread
// count of the chosen back end to `threads` (0: its default). Throws
// UsageError when threads is outside 0..256, or nonzero with another back end.
void setBackendThreads(const std::string& backend, int threads);

int runStencil(const std::vector<std::string>& args);
int runBench(const std::vector<std::string>& args);
int runInfo(const std::vector<std::string>& args);
int runExport(const std::vector<std::string>& args);
int runEval(const std::vector<std::string>& args);
int runTessellate(const std::vector<std::string>& args);
// `osdg2 bench vulkan` (bench_vulkan_command.cpp, Vulkan builds only), routed from runBench.
int benchVulkan(const std::vector<std::string>& args);
int runFairness(const std::vector<std::string>& args);

}  // namespace osdg2::cli
