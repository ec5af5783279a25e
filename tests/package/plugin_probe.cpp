// A plugin's entry point, the way a DCC plugin or an engine module calls
// osdg2: the package.plugin test links this object and osdg2's static
// libraries (whole) into a shared object and loads it with dlopen.
#include "osdg2/far/mesh.h"
#include "osdg2/far/patch_table.h"
#include "osdg2/osd/cpu_evaluator.h"

// Limit position and unit normal of the embedded default mesh's G2 surface
// at (ptex face, u, v) into out[6]. Returns the number of biseptic patches of
// the table, or -1 (a hole, or an exception).
extern "C" int osdg2_probe_limit_point(int face, double u, double v, double out[6]) {
    using namespace osdg2;
    try {
        const far::Mesh mesh = far::defaultMesh();
        const std::unique_ptr<far::PatchTable> table(far::PatchTableFactory::Create(*far::createTopologyRefiner(mesh)));
        const far::PatchMap map(*table);  // the handle points into the map
        const far::PatchMap::Handle* handle = map.FindPatch(face, u, v);
        if (!handle) return -1;
        const int patch = handle->patchIndex;
        const osd::LimitSample sample = osd::evaluate(*table, osd::controlPoints(*table, mesh.positions), patch, u, v);
        const Eigen::Vector3d normal = osd::curvatureOf(sample).normal;
        for (int c = 0; c < 3; ++c) {
            out[c] = sample.position[c];
            out[3 + c] = normal[c];
        }
        int biseptic = 0;
        for (int p = 0; p < table->GetNumPatchesTotal(); ++p) biseptic += table->GetPatch(p).kind == far::PatchKind::Biseptic;
        return biseptic;
    } catch (...) {
        return -1;
    }
}
