// The tests' one fixture for meshes and tables: OpenSubdiv's shapes
// (OSDG2_MESH_DIR) by name, a mesh with its G2 patch table, and OpenSubdiv's
// own table and stencils on the same cage as the independent reference.
#pragma once

#include "osdg2/far/mesh.h"
#include "osdg2/far/patch_table.h"

#include <opensubdiv/far/patchMap.h>
#include <opensubdiv/far/patchTableFactory.h>
#include <opensubdiv/far/stencilTableFactory.h>

#include <Eigen/Dense>

#include <memory>
#include <random>
#include <string>
#include <utility>
#include <vector>

namespace osdg2::test {

// The path of one of OpenSubdiv's shapes by name ("catmark_cube").
inline std::string meshPath(const std::string& name) { return std::string(OSDG2_MESH_DIR) + "/" + name + ".obj"; }

inline far::Mesh shape(const std::string& name) { return far::readObj(meshPath(name)); }

struct Built {
    far::Mesh mesh;
    std::unique_ptr<far::PatchTable> table;
};

inline Built build(far::Mesh mesh, far::PatchTableOptions options = {}) {
    Built built;
    built.mesh = std::move(mesh);
    built.table.reset(far::PatchTableFactory::Create(*far::createTopologyRefiner(built.mesh), options));
    return built;
}

// `options` with keepTopology set: for what walks the refined faces
// (measureEdgeContinuity, measureFairness, osd::sharedEdges).
inline far::PatchTableOptions keepTopology(far::PatchTableOptions options = {}) {
    options.keepTopology = true;
    return options;
}

// One isolation level for every feature.
inline far::PatchTableOptions atLevel(int level, far::PatchTableOptions options = {}) {
    options.isolationLevel = level;
    return options;
}

inline double diagonalOf(const std::vector<Eigen::Vector3d>& positions) {
    Eigen::AlignedBox3d box;
    for (const Eigen::Vector3d& p : positions) box.extend(p);
    return box.diagonal().norm();
}

inline int countPatches(const far::PatchTable& table, far::PatchKind kind) {
    int total = 0;
    for (int p = 0; p < table.GetNumPatchesTotal(); ++p) total += table.GetPatch(p).kind == kind;
    return total;
}

// Every base vertex moved by up to `amount` in each coordinate.
inline far::Mesh jittered(far::Mesh mesh, unsigned seed, double amount) {
    std::mt19937 generator(seed);
    std::uniform_real_distribution<double> uniform(-amount, amount);
    for (Eigen::Vector3d& p : mesh.positions) p += Eigen::Vector3d(uniform(generator), uniform(generator), uniform(generator));
    mesh.name += " (jittered)";
    return mesh;
}

// OpenSubdiv on its own, from the mesh: the cage refined adaptively at the
// given depths (as far::PatchTableFactory does, so that level vertex and face
// numbers agree with the G2 table's), Far's patch table with Gregory end caps,
// Far's vertex stencils applied to `positions`, Far's evaluation. Nothing of
// osdg2 but the OBJ reader: the reference for the regular patches.
namespace Far = OpenSubdiv::Far;

class FarReference {
public:
    FarReference(const far::Mesh& mesh, const std::vector<Eigen::Vector3d>& positions, int isolationLevel,
                 int secondaryLevel) {
        refiner_ = far::createTopologyRefiner(mesh);
        Far::PatchTableFactory::Options options(isolationLevel);
        options.SetEndCapType(Far::PatchTableFactory::Options::ENDCAP_GREGORY_BASIS);
        options.SetPatchPrecision<double>();
        options.useInfSharpPatch = true;  // as far::PatchTableFactory: infinitely sharp creases as boundaries
        Far::TopologyRefiner::AdaptiveOptions adaptive = options.GetRefineAdaptiveOptions();
        adaptive.SetSecondaryLevel(secondaryLevel);
        refiner_->RefineAdaptive(adaptive);
        table_.reset(Far::PatchTableFactory::Create(*refiner_, options));
        Far::StencilTableFactoryReal<double>::Options stencilOptions;
        stencilOptions.generateIntermediateLevels = true;
        stencilOptions.generateControlVerts = true;
        const std::unique_ptr<const Far::StencilTableReal<double>> stencils(
            Far::StencilTableFactoryReal<double>::Create(*refiner_, stencilOptions));
        vertices_.resize(stencils->GetNumStencils());
        for (int s = 0; s < stencils->GetNumStencils(); ++s) {
            vertices_[s].setZero();
            for (int e = stencils->GetOffsets()[s]; e < stencils->GetOffsets()[s] + stencils->GetSizes()[s]; ++e)
                vertices_[s] += stencils->GetWeights()[e] * positions[stencils->GetControlIndices()[e]];
        }
        levelOffsets_.push_back(0);
        for (int level = 0; level < refiner_->GetNumLevels(); ++level)
            levelOffsets_.push_back(levelOffsets_.back() + refiner_->GetLevel(level).GetNumVertices());
        map_ = std::make_unique<Far::PatchMap>(*table_);
    }

    const Far::TopologyRefiner& refiner() const { return *refiner_; }
    // Vertex `vertex` of refinement level `level`, from Far's stencils.
    const Eigen::Vector3d& vertex(int level, int vertex) const { return vertices_[levelOffsets_[level] + vertex]; }

    struct Sample {
        Eigen::Vector3d position, du, dv;
    };
    // The limit surface at ptex (u, v) of `face` where Far's patch there is a
    // regular B-spline patch; false elsewhere.
    bool evaluateRegular(int face, double u, double v, Sample& sample) const {
        const Far::PatchTable::PatchHandle* handle = map_->FindPatch(face, u, v);
        if (!handle) return false;
        if (table_->GetPatchDescriptor(*handle).GetType() != Far::PatchDescriptor::REGULAR) return false;
        double w[16], wu[16], wv[16];
        table_->EvaluateBasis(*handle, u, v, w, wu, wv);
        const Far::ConstIndexArray cvs = table_->GetPatchVertices(*handle);
        sample.position.setZero();
        sample.du.setZero();
        sample.dv.setZero();
        for (int k = 0; k < 16; ++k) {
            sample.position += w[k] * vertices_[cvs[k]];
            sample.du += wu[k] * vertices_[cvs[k]];
            sample.dv += wv[k] * vertices_[cvs[k]];
        }
        return true;
    }

private:
    std::unique_ptr<Far::TopologyRefiner> refiner_;
    std::unique_ptr<const Far::PatchTable> table_;
    std::unique_ptr<Far::PatchMap> map_;
    std::vector<Eigen::Vector3d> vertices_;  // base, then every refined level
    std::vector<int> levelOffsets_;
};

}  // namespace osdg2::test
