// Loads a plugin shared object built by the package.plugin test and prints
// its limit point: `px py pz nx ny nz` (as limit_points), then the number of
// biseptic patches on stderr.
//   plugin_loader PLUGIN.so FACE U V
#include <dlfcn.h>

#include <cstdio>
#include <cstdlib>

int main(int argc, char** argv) {
    if (argc != 5) {
        std::fprintf(stderr, "usage: plugin_loader PLUGIN.so FACE U V\n");
        return 2;
    }
    void* plugin = dlopen(argv[1], RTLD_NOW | RTLD_LOCAL);
    if (!plugin) {
        std::fprintf(stderr, "plugin_loader: %s\n", dlerror());
        return 1;
    }
    using Probe = int (*)(int, double, double, double*);
    const auto probe = reinterpret_cast<Probe>(dlsym(plugin, "osdg2_probe_limit_point"));
    if (!probe) {
        std::fprintf(stderr, "plugin_loader: %s\n", dlerror());
        return 1;
    }
    double out[6];
    const int biseptic = probe(std::atoi(argv[2]), std::atof(argv[3]), std::atof(argv[4]), out);
    if (biseptic < 0) {
        std::fprintf(stderr, "plugin_loader: the probe failed\n");
        return 1;
    }
    std::printf("%.17g %.17g %.17g %.17g %.17g %.17g\n", out[0], out[1], out[2], out[3], out[4], out[5]);
    std::fprintf(stderr, "plugin_loader: %d biseptic patches\n", biseptic);
    dlclose(plugin);
    return 0;
}
