// osdg2 fairness: how far the caps lie from the Catmull-Clark limit surface
// and how much their curvature varies, per extraordinary-vertex valence, for
// osdg2's variants and OpenSubdiv's Gregory end caps side by side (issue 6).
#include "command.h"
#include "surface.h"

#include "osdg2/osd/fairness.h"

#include <cstdio>

namespace osdg2::cli {

namespace Far = OpenSubdiv::Far;

int runFairness(const std::vector<std::string>& args) {
    SurfaceOptions options;
    bool all = false;
    int referenceLevel = 8;
    for (std::size_t i = 0; i < args.size(); ++i) {
        if (args[i] == "--variant" && i + 1 < args.size() && args[i + 1] == "all") {
            all = true;
            ++i;
        } else if (args[i] == "--reference-level") {
            referenceLevel = parseInteger("--reference-level", optionValue(args, i));
            if (referenceLevel < 2 || referenceLevel > 10) throw UsageError("--reference-level must lie in 2..10");
        } else if (args[i] == "--low-pass") {
            throw UsageError("--low-pass: fairness measures spatial biseptic caps only (use info)");
        } else if (!parseSurfaceOption(args, i, options)) {
            throw UsageError("unknown argument '" + args[i] + "'");
        }
    }
    if (all) options.table.variant = stencil::Variant::FairLimit;
    options.table.keepTopology = true;  // measureFairness walks the refined faces
    Surface surface = loadSurface(options);
    const far::PatchTable& caps = *surface.table;
    const std::unique_ptr<Far::TopologyRefiner> base = far::createTopologyRefiner(surface.mesh);
    const osd::LimitReference reference(*base, surface.mesh.positions, referenceLevel);

    std::vector<stencil::Variant> variants = {options.table.variant};
    if (all) variants = {stencil::Variant::Loop04, stencil::Variant::Fair, stencil::Variant::FairLimit};
    std::vector<osd::FairnessReport> reports;
    for (stencil::Variant variant : variants) {
        far::PatchTableOptions tableOptions;
        tableOptions.variant = variant;
        tableOptions.keepTopology = true;
        tableOptions.isolationLevel = caps.GetIsolationLevel();
        tableOptions.secondaryLevel = caps.GetSecondaryLevel();
        const std::unique_ptr<far::PatchTable> table(
            variant == caps.GetVariant() ? nullptr : far::PatchTableFactory::Create(*base, tableOptions));
        reports.push_back(osd::measureFairness(caps, table ? *table : caps, surface.mesh.positions, reference,
                                               stencil::variantName(variant)));
    }
    far::PatchTableOptions gregoryOptions;
    gregoryOptions.g2EndCaps = false;
    gregoryOptions.keepTopology = true;
    gregoryOptions.isolationLevel = caps.GetIsolationLevel();
    gregoryOptions.secondaryLevel = caps.GetSecondaryLevel();
    const std::unique_ptr<far::PatchTable> gregory(far::PatchTableFactory::Create(*base, gregoryOptions));
    reports.push_back(osd::measureFairness(caps, *gregory, surface.mesh.positions, reference, "gregory"));

    std::printf("fairness of %s: isolation level %d, limit surface from OpenSubdiv isolated to level %d;\n"
                "distances relative to the bounding-box diagonal\n",
                surface.mesh.name.c_str(), caps.GetIsolationLevel(), referenceLevel);
    if (reports.front().rows.empty()) {
        std::printf("no extraordinary vertex is covered by a G2 cap\n");
        return 0;
    }
    for (std::size_t r = 0; r < reports.front().rows.size(); ++r) {
        const osd::FairnessRow& first = reports.front().rows[r];
        if (first.fan)
            std::printf("\nboundary or crease fan of %d faces (%d fans)%*s", first.valence, first.vertices, 6, "");
        else
            std::printf("\nvalence %d (%d vertices)%*s", first.valence, first.vertices, 6, "");
        for (const auto& report : reports) std::printf("%14s", report.label.c_str());
        std::printf("\n");
        auto line = [&](const char* name, double osd::FairnessRow::*field) {
            std::printf("  %-30s", name);
            for (const auto& report : reports) std::printf("%14.3g", report.rows[r].*field);
            std::printf("\n");
        };
        line("max distance to limit surface", &osd::FairnessRow::maxDistance);
        line("rms distance to limit surface", &osd::FairnessRow::rmsDistance);
        line("common point - limit point", &osd::FairnessRow::pointOffset);
        line("|grad H|^2 caps / neighbours", &osd::FairnessRow::gradientRatio);
        line("K overshoot (x neighbours)", &osd::FairnessRow::gaussianOvershoot);
    }
    return 0;
}

}  // namespace osdg2::cli
