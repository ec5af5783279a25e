// The patch table of regular B-spline, biseptic G2 (Loop 2004) and Gregory
// fallback patches, all control points as stencils over the base cage: its
// accessors, basis evaluation and the factory's choice of isolation level.
// The construction itself is PatchTableBuilder's (patch_table_builder.h).
#include "osdg2/far/patch_table.h"

#include "osdg2/far/resource_limits.h"
#include "osdg2/stencil/bernstein.h"
#include "patch_table_builder.h"

#include <algorithm>
#include <stdexcept>
#include <string>

namespace osdg2::far {

const char* patchKindName(PatchKind kind) {
    switch (kind) {
        case PatchKind::Regular: return "regular";
        case PatchKind::Biseptic: return "biseptic";
        case PatchKind::Gregory: return "gregory";
        case PatchKind::BisepticModes: return "biseptic-modes";
    }
    return "?";
}

template <class REAL>
void PatchTable::EvaluateBasis(int patch, REAL u, REAL v, REAL wP[], REAL wDu[], REAL wDv[], REAL wDuu[],
                               REAL wDuv[], REAL wDvv[]) const {
    const Patch& p = patches_[patch];
    if (p.kind != PatchKind::Biseptic && p.kind != PatchKind::BisepticModes) {
        farTable_->EvaluateBasis(p.farHandle, u, v, wP, wDu, wDv, wDuu, wDuv, wDvv);
        return;
    }
    double s = u, t = v;
    p.param.Normalize(s, t);
    // Derivative scale as OpenSubdiv's EvaluateBasis: 2^depth, which is
    // 1/size except on the sub-faces of non-quad faces (2/size there), so that
    // all patch kinds of one table share one convention.
    const double scale = static_cast<double>(1 << p.param.GetDepth());
    const stencil::BernsteinValues bu = stencil::evaluateBernstein(7, s);
    const stencil::BernsteinValues bv = stencil::evaluateBernstein(7, t);
    for (int i = 0; i < 8; ++i)
        for (int j = 0; j < 8; ++j) {
            const int k = i * 8 + j;
            if (wP) wP[k] = static_cast<REAL>(bu.value[i] * bv.value[j]);
            if (wDu) wDu[k] = static_cast<REAL>(scale * bu.first[i] * bv.value[j]);
            if (wDv) wDv[k] = static_cast<REAL>(scale * bu.value[i] * bv.first[j]);
            if (wDuu) wDuu[k] = static_cast<REAL>(scale * scale * bu.second[i] * bv.value[j]);
            if (wDuv) wDuv[k] = static_cast<REAL>(scale * scale * bu.first[i] * bv.first[j]);
            if (wDvv) wDvv[k] = static_cast<REAL>(scale * scale * bu.value[i] * bv.second[j]);
        }
    if (p.kind == PatchKind::Biseptic) return;
    // Mode patches: block b's weights are the Bernstein weights times phase b
    // (P_k = sum_b phase_b C_b), written from the last block down so that
    // block 0 is overwritten last.
    const ModePatch& mode = GetModePatch(patch);
    REAL phases[2 * (stencil::kMaxValence / 2) + 1];
    stencil::modePhases(mode.valence, mode.sector, mode.keptModes, phases);
    for (REAL* w : {wP, wDu, wDv, wDuu, wDuv, wDvv}) {
        if (!w) continue;
        for (int b = 2 * mode.keptModes; b >= 0; --b)
            for (int k = 0; k < 64; ++k) w[64 * b + k] = phases[b] * w[k];
    }
}

const PatchTable::ModePatch& PatchTable::GetModePatch(int patch) const {
    const auto found = std::lower_bound(modePatches_.begin(), modePatches_.end(), patch,
                                        [](const ModePatch& m, int p) { return m.patch < p; });
    if (found == modePatches_.end() || found->patch != patch)
        throw std::invalid_argument("patch " + std::to_string(patch) + " is not a mode patch (biseptic-modes)");
    return *found;
}

template <class REAL>
void PatchTable::GetModePhases(int patch, REAL phases[]) const {
    const ModePatch& mode = GetModePatch(patch);
    stencil::modePhases(mode.valence, mode.sector, mode.keptModes, phases);
}
template void PatchTable::GetModePhases<float>(int, float[]) const;
template void PatchTable::GetModePhases<double>(int, double[]) const;
template void PatchTable::GetModePhases<long double>(int, long double[]) const;

template void PatchTable::EvaluateBasis<float>(int, float, float, float[], float[], float[], float[], float[],
                                               float[]) const;
template void PatchTable::EvaluateBasis<double>(int, double, double, double[], double[], double[], double[],
                                                double[], double[]) const;

int PatchTable::GetNumFVarChannels() const { return farTable_->GetNumFVarChannels(); }

Far::ConstIndexArray PatchTable::GetPatchFVarValues(const PatchHandle& handle, int channel) const {
    return farTable_->GetPatchFVarValues(patches_[handle.patchIndex].farHandle, channel);
}

// The face-varying patches are Far's own at the same handle: the caps
// replace the vertex channel only.
template <class REAL>
void PatchTable::EvaluateBasisFaceVarying(const PatchHandle& handle, REAL u, REAL v, REAL wP[], REAL wDu[],
                                          REAL wDv[], REAL wDuu[], REAL wDuv[], REAL wDvv[], int channel) const {
    farTable_->EvaluateBasisFaceVarying(patches_[handle.patchIndex].farHandle, u, v, wP, wDu, wDv, wDuu, wDuv, wDvv,
                                        channel);
}

int PatchTable::GetNumLocalPointsFaceVarying(int channel) const { return farTable_->GetNumLocalPointsFaceVarying(channel); }

const Far::StencilTableReal<double>* PatchTable::GetLocalPointFaceVaryingStencilTable(int channel) const {
    return farTable_->GetLocalPointFaceVaryingStencilTable<double>(channel);
}

template void PatchTable::EvaluateBasisFaceVarying<float>(const PatchHandle&, float, float, float[], float[], float[],
                                                          float[], float[], float[], int) const;
template void PatchTable::EvaluateBasisFaceVarying<double>(const PatchHandle&, double, double, double[], double[],
                                                           double[], double[], double[], double[], int) const;

const PatchTable::PatchParamTable& PatchTable::GetPatchParamTable() const {
    // The caps take the place of Far's patches one for one: the same order and parameters.
    return farTable_->GetPatchParamTable();
}

namespace {
void requireTopology(bool kept, const char* call) {
    if (!kept)
        throw std::logic_error(std::string("PatchTable::") + call +
                               " needs the table's topology: build it with Options::keepTopology = true");
}
}  // namespace

const Far::TopologyRefiner& PatchTable::GetRefiner() const {
    requireTopology(refiner_ != nullptr, "GetRefiner");
    return *refiner_;
}

PatchTable::FaceDomain PatchTable::GetFaceDomain(int level, int face) const {
    requireTopology(locator_ != nullptr, "GetFaceDomain");
    return locator_->domain(level, face);
}

int PatchTable::FindPatchOnFace(int level, int face) const {
    requireTopology(locator_ != nullptr, "FindPatchOnFace");
    const Far::PatchTable::PatchHandle* handle = locator_->patchOn(level, face);
    return handle ? handle->patchIndex : -1;
}

Far::TopologyRefiner::AdaptiveOptions PatchTableOptions::GetRefineAdaptiveOptions() const {
    if (isolationLevel <= 0)
        throw std::logic_error(
            "PatchTableOptions::GetRefineAdaptiveOptions: automatic isolation (isolationLevel 0) depends on the mesh: "
            "set Options(maxIsolation), or pass the unrefined refiner to Create");
    const int secondary = secondaryLevel > 0 ? std::min(secondaryLevel, isolationLevel) : isolationLevel;
    return adaptiveOptionsFor(isolationLevel, secondary, isolatesFaceVarying(*this));
}

namespace {

// Why the caller's refinement cannot be used at (isolation, secondary), or
// an empty string.
std::string refinementMismatch(const Far::TopologyRefiner& refiner, int isolation, int secondary,
                               bool faceVarying) {
    if (refiner.GetMaxLevel() == 0) return "the refiner holds its base level only";
    if (refiner.IsUniform()) return "the refiner was refined uniformly, not adaptively";
    const Far::TopologyRefiner::AdaptiveOptions given = refiner.GetAdaptiveOptions();
    const Far::TopologyRefiner::AdaptiveOptions wanted = adaptiveOptionsFor(isolation, secondary, faceVarying);
    const int givenSecondary = std::min<int>(given.secondaryLevel, given.isolationLevel);
    if (static_cast<int>(given.isolationLevel) != isolation || givenSecondary != secondary)
        return "the refiner's isolation levels (" + std::to_string(given.isolationLevel) + ", secondary " +
               std::to_string(givenSecondary) + ") differ from the options' (" + std::to_string(isolation) +
               ", secondary " + std::to_string(secondary) + ")";
    if (given.useInfSharpPatch != wanted.useInfSharpPatch)
        return "the refiner was refined without useInfSharpPatch (the caps need OpenSubdiv's boundary patches along "
               "infinitely sharp creases)";
    if (given.useSingleCreasePatch) return "the refiner was refined with useSingleCreasePatch (not supported)";
    if (given.considerFVarChannels != wanted.considerFVarChannels)
        return given.considerFVarChannels
                   ? "the refiner isolated face-varying features (considerFVarChannels) that the options do not ask for"
                   : "the options' face-varying patches (generateFVarLegacyLinearPatches = false) need the refiner to "
                     "isolate face-varying features (considerFVarChannels)";
    return "";
}

}  // namespace

PatchTable* PatchTableFactory::Create(const Far::TopologyRefiner& refiner, Options options) {
    if (!options.useInfSharpPatch)
        throw std::invalid_argument(
            "PatchTableFactory::Create: useInfSharpPatch = false is not supported (each side of an infinitely sharp "
            "crease is capped as a boundary fan, on OpenSubdiv's boundary patches)");
    if (options.generateFVarTables && options.keepTopology && refiner.GetNumFVarChannels() > 0)
        throw std::invalid_argument(
            "PatchTableFactory::Create: generateFVarTables with keepTopology is not supported (the kept copy of the "
            "base level has no face-varying channels)");
    if (options.variant == stencil::Variant::Proxy)
        throw std::invalid_argument("the patch table takes biseptic caps only (variant proxy is a stencil-level output)");
    if (options.isolationLevel < 0 || options.isolationLevel > Options::kMaxIsolationLevel ||
        options.secondaryLevel < 0 || options.secondaryLevel > Options::kMaxIsolationLevel)
        throw std::invalid_argument("isolation levels lie in 0 (automatic).." +
                                    std::to_string(Options::kMaxIsolationLevel));
    // Section 11: filter on 2-rings that refinement has isolated (the
    // paper's three steps), so that no two caps' 2-rings share a point.
    const int minimumLevel = options.lowPassModes >= 0 ? Options::kMinLowPassLevel : 0;
    const int explicitLevel = options.isolationLevel > 0
                                  ? (options.secondaryLevel > 0 ? std::min(options.secondaryLevel, options.isolationLevel)
                                                                : options.isolationLevel)
                                  : options.secondaryLevel;
    if (explicitLevel > 0 && explicitLevel < minimumLevel)
        throw std::invalid_argument("lowPassModes needs the extraordinary vertices isolated to level " +
                                    std::to_string(minimumLevel) + " at least (secondary level " +
                                    std::to_string(explicitLevel) + " given)");
    // Every attempt is checked against the limits before it refines anything.
    auto build = [&](int isolation, int secondary, bool asRefined, const std::string& note) {
        requireTableResources(tableFootprint(refiner, isolation, secondary));
        return PatchTableBuilder::build(refiner, isolation, secondary, options, asRefined, note);
    };
    // The caller's adaptive refinement, as Far's factory takes it: at the
    // options' depths, or at its own for automatic isolation.
    const bool adaptive = refiner.GetMaxLevel() > 0 && !refiner.IsUniform();
    if (options.isolationLevel > 0 || adaptive) {
        int isolation = options.isolationLevel, secondary = 0;
        if (isolation > 0) {
            secondary = options.secondaryLevel > 0 ? std::min(options.secondaryLevel, isolation) : isolation;
        } else {
            isolation = refiner.GetAdaptiveOptions().isolationLevel;
            secondary = std::min<int>(refiner.GetAdaptiveOptions().secondaryLevel, isolation);
        }
        if (secondary < minimumLevel)
            throw std::invalid_argument("lowPassModes needs the extraordinary vertices isolated to level " +
                                        std::to_string(minimumLevel) + " at least (the refiner's secondary level " +
                                        std::to_string(secondary) + ")");
        const std::string mismatch = refinementMismatch(refiner, isolation, secondary, isolatesFaceVarying(options));
        const std::string note =
            mismatch.empty() || !adaptive ? mismatch
                                          : mismatch + ": a copy of its base level was refined as the options ask, so "
                                                       "stencils from the refiner itself do not match the table";
        return build(isolation, secondary, mismatch.empty(), note).table.release();
    }
    const int decayLevel = std::min(semiSharpDecayLevel(refiner), static_cast<int>(Options::kMaxIsolationLevel));
    auto depthsFor = [&](int secondary) { return std::max(secondary, decayLevel); };
    const std::string note = "the refiner holds its base level only";
    if (options.secondaryLevel > 0)
        return build(depthsFor(options.secondaryLevel), options.secondaryLevel, false, note).table.release();
    Attempt best;
    for (int secondary = std::max(2, minimumLevel); secondary <= Options::kMaxAutomaticLevel; ++secondary) {
        // The low-pass filter's 2-rings may need more levels to come apart
        // (a non-quad face next to an extraordinary vertex: one more).
        try {
            best = build(depthsFor(secondary), secondary, false, note);
        } catch (const LowPassRingsOverlap&) {
            if (secondary == Options::kMaxAutomaticLevel) throw;
            continue;
        }
        if (best.depthFixable == 0 || !options.g2EndCaps) break;
    }
    return best.table.release();
}

}  // namespace osdg2::far
