#version 330
// Depth-aware box blur of a screen-space AO image over one noise tile.
//
// The BLUR_SIZE x BLUR_SIZE box (= the noise tile, so every pixel averages
// all of the tile's rotations and jitters) keeps only neighbours on the same
// surface: covered, with a linear depth within DEPTH_TOLERANCE (relative)
// of the centre's. Sky pixels stay 1.
#include "fullscreen.glsl"

#if defined FRAGMENT_SHADER
#include "common.glsl"
#include "ao_common.glsl"

#ifndef BLUR_SIZE
#define BLUR_SIZE NOISE_SIZE
#endif
#ifndef DEPTH_TOLERANCE
#define DEPTH_TOLERANCE 0.05
#endif

uniform sampler2D ao_raw;
out float ao;

void main() {
    ivec2 pixel = ivec2(gl_FragCoord.xy);
    if (!covered(pixel)) {
        ao = 1.0;
        return;
    }
    float depth = linear_depth(pixel);
    float sum = 0.0;
    float count = 0.0;
    for (int y = -BLUR_SIZE / 2; y < BLUR_SIZE - BLUR_SIZE / 2; ++y) {
        for (int x = -BLUR_SIZE / 2; x < BLUR_SIZE - BLUR_SIZE / 2; ++x) {
            ivec2 at = pixel + ivec2(x, y);
            if (!covered(at) || abs(linear_depth(at) - depth) > DEPTH_TOLERANCE * depth) continue;
            sum += texelFetch(ao_raw, at, 0).r;
            count += 1.0;
        }
    }
    ao = sum / count;  // count >= 1: the centre always counts
}
#endif
