// Locates the faces of an adaptively refined refiner in ptex space and finds
// the patch on each (private to the far layer).
#pragma once

#include "osdg2/far/patch_table.h"

#include <opensubdiv/far/patchMap.h>
#include <opensubdiv/far/ptexIndices.h>

#include <cmath>
#include <vector>

namespace osdg2::far {

namespace Far = OpenSubdiv::Far;

using Index = Far::Index;
using PtexDomain = PatchTable::FaceDomain;

// Locates refined faces in ptex space and finds the patch on each. Quad splits
// keep the parent's orientation (child j has the parent's corner j at its
// local index j); each child of a non-quad base face is a ptex face of its own.
class FaceLocator {
public:
    FaceLocator(const Far::TopologyRefiner& refiner, const Far::PatchTable& table)
        : refiner_(refiner), table_(table), ptex_(refiner), map_(table) {
        levelOffsets_.push_back(0);
        for (int level = 0; level <= refiner.GetMaxLevel(); ++level)
            levelOffsets_.push_back(levelOffsets_.back() + refiner.GetLevel(level).GetNumVertices());
    }

    int controlVertex(int level, Index vertex) const { return levelOffsets_[level] + vertex; }
    int numPtexFaces() const { return ptex_.GetNumFaces(); }

    PtexDomain domain(int level, Index face) const {
        if (level == 0) {
            PtexDomain root;
            root.ptexFace = ptex_.GetFaceId(face);
            return root;
        }
        const Far::TopologyLevel& parentLevel = refiner_.GetLevel(level - 1);
        const Index parent = refiner_.GetLevel(level).GetFaceParentFace(face);
        const Far::ConstIndexArray children = parentLevel.GetFaceChildFaces(parent);
        int j = 0;
        while (j < children.size() && children[j] != face) ++j;
        if (level == 1 && parentLevel.GetFaceVertices(parent).size() != 4) {
            PtexDomain sub;  // each child of a non-quad is a ptex face of its own
            sub.ptexFace = ptex_.GetFaceId(parent) + j;
            return sub;
        }
        PtexDomain d = domain(level - 1, parent);
        d.size *= 0.5;
        d.u0 += (j == 1 || j == 2) ? d.size : 0.0;
        d.v0 += (j >= 2) ? d.size : 0.0;
        return d;
    }

    // The patch that covers exactly `face` of `level`, or null.
    const Far::PatchTable::PatchHandle* patchOn(int level, Index face) const {
        const PtexDomain d = domain(level, face);
        const Far::PatchTable::PatchHandle* handle =
            map_.FindPatch(d.ptexFace, d.u0 + 0.5 * d.size, d.v0 + 0.5 * d.size);
        if (!handle) return nullptr;
        const Far::PatchParam param = table_.GetPatchParam(*handle);
        double u = 0.0, v = 0.0;
        param.Unnormalize(u, v);
        const bool exact = param.GetFaceId() == d.ptexFace && std::abs(param.GetParamFraction() - d.size) < 1e-12 &&
                           std::abs(u - d.u0) < 1e-12 && std::abs(v - d.v0) < 1e-12;
        return exact ? handle : nullptr;
    }

    Far::PatchDescriptor::Type typeOf(const Far::PatchTable::PatchHandle& handle) const {
        return table_.GetPatchDescriptor(handle).GetType();
    }

private:
    const Far::TopologyRefiner& refiner_;
    const Far::PatchTable& table_;
    Far::PtexIndices ptex_;
    Far::PatchMap map_;
    std::vector<int> levelOffsets_;
};

}  // namespace osdg2::far
