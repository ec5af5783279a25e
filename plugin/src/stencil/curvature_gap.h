// Private to the continuity measurements (continuity.cpp,
// boundary_continuity.cpp): the gaps between two surface points and their
// running maxima.
#pragma once

#include "osdg2/stencil/continuity.h"

namespace osdg2::stencil::measurement {

struct Gap {
    double position, angle, curvature;
};

// Position gap relative to `size`, normal angle in radians, curvature-tensor
// gap relative to the larger tensor's Frobenius norm.
Gap compare(const SurfaceDerivatives& a, const SurfaceDerivatives& b, double size);

void record(const Gap& gap, double& position, double& angle, double& curvature);

}  // namespace osdg2::stencil::measurement
