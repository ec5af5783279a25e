// Fairness of the caps around extraordinary vertices (issue 6): how far they
// lie from the Catmull-Clark limit surface, and how much their curvature
// varies compared with the bicubic patches around them.
#pragma once

#include "osdg2/far/mesh.h"
#include "osdg2/far/patch_table.h"

#include <string>
#include <vector>

namespace osdg2::osd {

// Figures for the caps of one valence, pooled over the mesh's vertices of that
// valence. Distances are relative to the base cage's bounding-box diagonal.
struct FairnessRow {
    bool fan = false;  // a boundary or crease fan of `valence` faces
    int valence = 0;
    int vertices = 0;
    double maxDistance = 0;       // cap samples to the closest limit-surface point
    double rmsDistance = 0;
    double pointOffset = 0;       // largest |cap(EV) - limit point|
    double gradientRatio = 0;     // mean |grad H|^2 on the caps / on the surrounding bicubic patches
    double gaussianOvershoot = 0; // largest excess of the caps' K beyond the neighbours' K range, in units of that range
};

struct FairnessReport {
    std::string label;  // the variant, or "gregory"
    int isolationLevel = 0;
    std::vector<FairnessRow> rows;  // interior vertices by increasing valence, then fans by faces
};

// The limit surface to compare against: OpenSubdiv's adaptive table at a deep
// isolation level, where its Gregory end caps are 2^-level of a base face.
class LimitReference {
public:
    LimitReference(const OpenSubdiv::Far::TopologyRefiner& refiner, const std::vector<Eigen::Vector3d>& basePositions,
                   int isolationLevel = 8);
    // Closest point on the limit surface to `point`, starting from ptex
    // coordinates (face, u, v) (Gauss-Newton within the ptex face).
    Eigen::Vector3d closestPoint(const Eigen::Vector3d& point, int ptexFace, double u, double v) const;
    Eigen::Vector3d position(int ptexFace, double u, double v) const;

private:
    std::unique_ptr<far::PatchTable> table_;
    std::unique_ptr<far::PatchMap> map_;
    std::vector<Eigen::Vector3d> points_;
};

// Measures the covered extraordinary vertices of `capTable` (built from the
// same refiner) on `table`, which is either that table or one built with the
// same isolation level and other options (another variant, or Gregory end
// caps): both are examined on the same caps.
FairnessReport measureFairness(const far::PatchTable& capTable, const far::PatchTable& table,
                               const std::vector<Eigen::Vector3d>& basePositions, const LimitReference& reference,
                               const std::string& label);

}  // namespace osdg2::osd
