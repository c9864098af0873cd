#version 330
// Distance-field AO (Evans 2006, as engines use it): a few samples of the
// scene's distance field along the normal. A sample at distance d_i that
// finds the nearest surface at s_i < d_i is occluded by (d_i - s_i) / d_i;
// AO = 1 - the mean over the STEPS samples, d_i = radius * i / STEPS.
#include "common.glsl"
#include "fullscreen.glsl"

#if defined FRAGMENT_SHADER
#include "ao_common.glsl"
#include "scene_volume.glsl"
#ifndef STEPS
#define STEPS 6
#endif
out float ao;

void main() {
    ivec2 pixel = ivec2(gl_FragCoord.xy);
    if (!covered(pixel)) {
        ao = 1.0;
        return;
    }
    vec3 p = texelFetch(positions, pixel, 0).xyz;
    vec3 n = texelFetch(normals, pixel, 0).xyz;
    float occlusion = 0.0;
    for (int i = 1; i <= STEPS; ++i) {
        float d = radius * float(i) / float(STEPS);
        occlusion += clamp((d - scene_distance(p + n * d)) / d, 0.0, 1.0);
    }
    ao = 1.0 - occlusion / float(STEPS);
}
#endif
