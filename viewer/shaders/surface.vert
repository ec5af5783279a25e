#version 450
#extension GL_GOOGLE_include_directive : require
// One vertex layout for everything the viewer draws: the tessellated surface
// (position, normal, curvature, patch kind, patch (s,t)), the cage lines, the
// extraordinary-vertex markers and the legend bar (position in clip space).
layout(location = 0) in vec3 inPosition;
layout(location = 1) in vec3 inNormal;
layout(location = 2) in vec4 inCurvature;  // mean H, Gaussian K, kMax, patch kind
layout(location = 3) in vec2 inPatchCoord;

#include "push_constants.glsl"

layout(location = 0) out vec3 worldPosition;
layout(location = 1) out vec3 worldNormal;
layout(location = 2) out vec4 curvature;
layout(location = 3) out vec2 patchCoord;

void main() {
    worldPosition = inPosition;
    worldNormal = inNormal;
    curvature = inCurvature;
    patchCoord = inPatchCoord;
    if (int(pc.eyeMode.w) >= MODE_LEGEND)
        gl_Position = vec4(inPosition.xy, 0.0, 1.0);
    else
        gl_Position = pc.viewProjection * vec4(inPosition, 1.0);
}
