#version 330
// The blur pre-filter of a filterable shadow map: one axis of a box of
// KERNEL texels over the moments, within each map's tile of the atlas (a
// tap beyond its tile is clamped to the tile's edge, so maps never mix).
#include "fullscreen.glsl"

#if defined FRAGMENT_SHADER
#ifndef KERNEL
#define KERNEL 3
#endif
uniform sampler2D moments;
uniform ivec2 axis;      // (1, 0) or (0, 1)
uniform float map_size;  // texels per side of one tile
out vec4 blurred;

void main() {
    ivec2 texel = ivec2(gl_FragCoord.xy);
    ivec2 tile = (texel / int(map_size)) * int(map_size);
    ivec2 last = tile + ivec2(int(map_size) - 1);
    vec4 sum = vec4(0.0);
    for (int i = 0; i < KERNEL; ++i) {
        ivec2 at = clamp(texel + axis * (i - KERNEL / 2), tile, last);
        sum += texelFetch(moments, at, 0);
    }
    blurred = sum / float(KERNEL);
}
#endif
