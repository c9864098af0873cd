#version 330
// One deep-shadow-map layer into its tile of the layer atlas: R its depth, G its transmittance.
#include "fullscreen.glsl"

#if defined FRAGMENT_SHADER
uniform sampler2D layer_depth;
uniform sampler2D layer_transmittance;
uniform ivec2 tile;  // the tile's texel offset in the atlas
out vec2 layer;

void main() {
    ivec2 texel = ivec2(gl_FragCoord.xy) - tile;
    layer = vec2(texelFetch(layer_depth, texel, 0).r, texelFetch(layer_transmittance, texel, 0).r);
}
#endif
