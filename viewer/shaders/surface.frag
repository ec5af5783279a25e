#version 450
#extension GL_GOOGLE_include_directive : require
// Surface shading from the per-vertex normal and curvature: see
// push_constants.glsl for the modes.
layout(location = 0) in vec3 worldPosition;
layout(location = 1) in vec3 worldNormal;
layout(location = 2) in vec4 curvature;
layout(location = 3) in vec2 patchCoord;

#include "push_constants.glsl"

layout(location = 0) out vec4 outColour;

// Diverging blue - white - red map ("cool to warm", Moreland 2009) at t in [-1, 1].
vec3 diverging(float t) {
    t = clamp(t, -1.0, 1.0);
    vec3 cold = vec3(0.230, 0.299, 0.754), white = vec3(0.865, 0.865, 0.865), warm = vec3(0.706, 0.016, 0.150);
    return t < 0.0 ? mix(white, cold, -t) : mix(white, warm, t);
}

// Antialiased square wave of a phase: 1 on one half of each period, 0 on the other.
float bands(float phase) {
    float wave = sin(6.28318531 * phase);
    float width = max(fwidth(wave), 1e-4);
    return smoothstep(-width, width, wave);
}

void main() {
    int mode = int(pc.eyeMode.w);
    if (mode == MODE_FLAT || mode == MODE_LEGEND_LINES) {
        outColour = vec4(pc.colour.rgb, 1.0);
        return;
    }
    if (mode == MODE_LEGEND) {
        outColour = vec4(diverging(curvature.x), 1.0);
        return;
    }
    vec3 view = normalize(pc.eyeMode.xyz - worldPosition);
    vec3 normal = normalize(worldNormal);
    if (dot(normal, view) < 0.0) normal = -normal;  // two-sided
    // Headlight slightly above the eye, plus ambient.
    float diffuse = max(dot(normal, view), 0.0);
    vec3 halfway = normalize(view + vec3(0.0, 0.3, 0.0));
    float specular = pow(max(dot(normal, halfway), 0.0), 48.0);
    float lit = 0.25 + 0.75 * diffuse;

    vec3 colour;
    float range = max(pc.params.x, 1e-30);
    if (mode == MODE_MEAN) {
        colour = diverging(curvature.x / range) * (0.55 + 0.45 * diffuse);
    } else if (mode == MODE_GAUSS) {
        colour = diverging(curvature.y / range) * (0.55 + 0.45 * diffuse);
    } else if (mode == MODE_KMAX) {
        colour = diverging(curvature.z / range) * (0.55 + 0.45 * diffuse);
    } else if (mode == MODE_ZEBRA) {
        // Reflection lines: the surface mirrors an environment of parallel
        // light tubes along pc.direction; the stripe phase is the angle of the
        // reflected view ray around that axis. A G1 surface kinks the stripes,
        // a G2 surface keeps them smooth.
        vec3 reflected = reflect(-view, normal);
        vec3 axis = pc.direction.xyz;
        vec3 e1 = normalize(cross(axis, abs(axis.x) < 0.9 ? vec3(1.0, 0.0, 0.0) : vec3(0.0, 1.0, 0.0)));
        vec3 e2 = cross(axis, e1);
        float angle = atan(dot(reflected, e2), dot(reflected, e1)) / 3.14159265;
        float stripe = bands(0.5 * angle * pc.params.y);
        colour = mix(vec3(0.06), vec3(0.97), stripe) * (0.8 + 0.2 * diffuse);
    } else if (mode == MODE_ISOPHOTE) {
        float intensity = dot(normal, pc.direction.xyz);
        float band = bands((intensity * 0.5 + 0.5) * pc.params.z);
        colour = mix(vec3(0.15, 0.18, 0.35), vec3(0.95, 0.85, 0.45), band) * (0.5 + 0.5 * max(intensity, 0.0));
    } else if (mode == MODE_PATCHES) {
        int kind = int(curvature.w + 0.5);
        vec3 base = kind == 0 ? vec3(0.55, 0.62, 0.72) : kind == 1 ? vec3(0.95, 0.55, 0.15) : vec3(0.25, 0.75, 0.35);
        colour = base * lit + vec3(0.25) * specular;
    } else {
        colour = vec3(0.78, 0.76, 0.72) * lit + vec3(0.35) * specular;
    }
    if (pc.params.w > 0.5) {  // patch edges
        vec2 edge = min(patchCoord, 1.0 - patchCoord) / max(fwidth(patchCoord), vec2(1e-6));
        colour *= mix(0.35, 1.0, smoothstep(0.5, 1.5, min(edge.x, edge.y)));
    }
    outColour = vec4(colour, 1.0);
}
