// How far the low-pass filter (far::PatchTableOptions::lowPassModes, Loop
// 2004 Section 11) moves a surface: a low-pass table against the unfiltered
// table of the same mesh and isolation levels.
#pragma once

#include "osdg2/far/patch_table.h"

#include <Eigen/Dense>

#include <vector>

namespace osdg2::osd {

struct LowPassDisplacement {
    // The patches that take filtered points (the mode patches and the regular
    // patches on the filtered 2-rings); every other patch is the same in both.
    int patches = 0, samples = 0;
    // Largest |filtered - unfiltered| over their samples (a samplesPerEdge
    // grid each), relative to the base cage's bounding-box diagonal.
    double largest = 0;
    // The same on those patches' edges where a patch that takes no filtered
    // point lies across (found through far::PatchMap within the ptex face):
    // there the neighbour did not move, so this is the gap the filter opens.
    int boundarySamples = 0;
    double boundary = 0;
};

// Throws std::invalid_argument when `filtered` is not a low-pass table or the
// two tables' patches differ in number.
LowPassDisplacement measureLowPassDisplacement(const far::PatchTable& filtered, const far::PatchTable& unfiltered,
                                               const std::vector<Eigen::Vector3d>& basePositions,
                                               int samplesPerEdge = 9);

}  // namespace osdg2::osd
