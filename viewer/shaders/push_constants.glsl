// Push constants shared by surface.vert and surface.frag (128 bytes, the
// guaranteed minimum); the C++ side is viewer/renderer.h's PushConstants.
layout(push_constant) uniform PushConstants {
    mat4 viewProjection;
    vec4 eyeMode;    // eye position, shading mode
    vec4 params;     // colour-map range, stripe count, isophote bands, patch-edge lines (0/1)
    vec4 direction;  // stripe / light direction (unit), unused
    vec4 colour;     // flat colour (cage, markers)
} pc;

const int MODE_PLAIN = 0;
const int MODE_MEAN = 1;
const int MODE_GAUSS = 2;
const int MODE_KMAX = 3;
const int MODE_ZEBRA = 4;
const int MODE_ISOPHOTE = 5;
const int MODE_PATCHES = 6;
const int MODE_FLAT = 7;    // pc.colour
const int MODE_LEGEND = 8;  // inPosition is in clip space, curvature.x in [-1, 1]
const int MODE_LEGEND_LINES = 9;  // inPosition is in clip space, pc.colour
