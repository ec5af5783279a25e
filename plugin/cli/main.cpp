// osdg2: command-line front end. Each subcommand lives in its own file.
#include "command.h"

#include "osdg2/far/output_file.h"
#include "osdg2/osd/omp_evaluator.h"
#include "osdg2/osd/tbb_evaluator.h"

#include <cerrno>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <iostream>
#include <map>
#include <unistd.h>

namespace osdg2::cli {

int parseInteger(const std::string& option, const std::string& text) {
    errno = 0;
    char* end = nullptr;
    const long value = std::strtol(text.c_str(), &end, 10);
    if (text.empty() || *end != '\0' || errno == ERANGE || value < -2147483647L || value > 2147483647L)
        throw UsageError(option + ": expected an integer, got '" + text + "'");
    return static_cast<int>(value);
}

const std::string& optionValue(const std::vector<std::string>& args, std::size_t& index) {
    if (index + 1 >= args.size()) throw UsageError(args[index] + ": missing value");
    return args[++index];
}

void writeOutput(const std::string& path, const std::function<void(std::ostream&)>& write) {
    if (path == "-") {
        write(std::cout);
        std::cout.flush();
        if (!std::cout) throw std::runtime_error("<stdout>: write failed");
        return;
    }
    far::writeFileAtomically(path, write);
}

int reportNoVulkan(const std::string& what) {
    std::cerr << "osdg2 " << what << ": no Vulkan back end in this build (configured with -DOSDG2_VULKAN=OFF)\n";
    return 3;
}

void setBackendThreads(const std::string& backend, int threads) {
    if (threads < 0 || threads > 256) throw UsageError("--threads must lie in 1..256");
    if (threads == 0) return;
    if (backend == "omp")
        osd::OmpEvaluator::SetNumThreads(threads);
    else if (backend == "tbb")
        osd::TbbEvaluator::SetNumThreads(threads);
    else
        throw UsageError("--threads needs --backend omp or tbb");
}

}  // namespace osdg2::cli

namespace {

const char* kUsage =
    "usage: osdg2 <command> [options]\n"
    "commands:\n"
    "  stencil --valence N [--variant loop04|fair|fair-limit|proxy] [--format json|text]\n"
    "          [--diagnostics] [--out FILE]     per-valence cap stencil table\n"
    "  stencil --boundary-faces K [--variant fair|fair-limit|proxy] [--format json|text]\n"
    "          [--diagnostics] [--out FILE]     boundary / crease fan of K faces (2..64)\n"
    "  bench stencil [--max-valence N]          time to build the stencil tables\n"
    "  bench patches [--mesh FILE | --default] [--levels N] [--points N] [--isolation L] [--repeats R]\n"
    "                [--threads N] [--tessellation-level N] [--low-pass L]\n"
    "                                           G2 patch table vs OpenSubdiv's Gregory end caps on a ~1M-face cage;\n"
    "                                           threaded and SIMD evaluation, grid tessellation\n"
    "  info MESH.obj|--default [--variant V] [--level N] [--low-pass L] [--continuity]\n"
    "                                           cage, extraordinary vertices, caps and fallbacks, patches;\n"
    "                                           --continuity: measured G2 gap beside Gregory's\n"
    "                                           --low-pass L: keep modes |l| <= L of each cap's 2-ring (level >= 3)\n"
    "  export MESH.obj [--bezier OUT.json] [--stencils OUT.json|OUT.bin] [--precision float|double] [--variant V] [--level N]\n"
    "                                           patches as Bezier points, or stencils + patch list\n"
    "  eval MESH.obj --points PTS.txt [--out OUT.txt] [--backend cpu|omp|tbb|vulkan] [--threads N]\n"
    "       [--variant V] [--level N] [--fvar] [--fvar-interpolation MODE] [--low-pass L]\n"
    "                                           limit position, derivatives, normal, H, K per point;\n"
    "                                           --fvar: then u, v (texture coordinates; cpu, omp, tbb)\n"
    "                                           MODE: none|corners-only|corners-plus1|corners-plus2|boundaries|all\n"
    "                                           (OpenSubdiv's FVAR_LINEAR_*; default: the mesh's tag, else all)\n"
    "  tessellate MESH.obj --level N --out OUT.obj|OUT.ply|OUT.glb|OUT.gltf [--backend cpu|omp|tbb|vulkan]\n"
    "             [--threads N] [--variant V] [--isolation N] [--fvar-interpolation MODE] [--low-pass L]\n"
    "                                           N x N grid per patch, watertight at T-junctions; PLY with normals, H, K, k1, k2;\n"
    "                                           UVs (OBJ, PLY, glTF) when the mesh has vt\n"
    "  bench vulkan [--mesh FILE] [--refine N] [--points N] [--level N] [--large-level N] [--repeats R]\n"
    "                                           Vulkan vs CPU evaluators: points/s, stencil update, tessellation\n"
    "  fairness MESH.obj [--variant V|all] [--level N] [--reference-level N]\n"
    "                                           caps vs the Catmull-Clark limit, per valence, and Gregory's\n"
    "(--backend vulkan: exit 3 without a Vulkan device; OSDG2_VK_DEVICE=index|name picks the device)\n";

}  // namespace

int main(int argc, char** argv) {
    using namespace osdg2::cli;
    const std::map<std::string, int (*)(const std::vector<std::string>&)> commands = {
        {"stencil", runStencil},
        {"bench", runBench},
        {"info", runInfo},
        {"export", runExport},
        {"eval", runEval},
        {"tessellate", runTessellate},
        {"fairness", runFairness},
    };
    if (argc < 2 || std::string(argv[1]) == "--help" || std::string(argv[1]) == "-h") {
        std::cout << kUsage;
        return argc < 2 ? 2 : 0;
    }
    const std::string name = argv[1];
    const auto command = commands.find(name);
    if (command == commands.end()) {
        std::cerr << "osdg2: unknown command '" << name << "' (try osdg2 --help)\n";
        return 2;
    }
    try {
        return command->second(std::vector<std::string>(argv + 2, argv + argc));
    } catch (const UsageError& error) {
        std::cerr << "osdg2 " << name << ": " << error.what() << "\n";
        return 2;
    } catch (const std::exception& error) {
        std::cerr << "osdg2 " << name << ": " << error.what() << "\n";
        return 1;
    }
}
