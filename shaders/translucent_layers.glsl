#version 330
// Depth peeling of the translucent casters from the light (C. Everitt,
// "Interactive Order-Independent Transparency", NVIDIA 2001), one layer of a
// deep shadow map at a time (Lokovic & Veach 2000). Depths are linear light
// depths, as the opaque map's (shadow_depth.glsl); only surfaces in front of
// the opaque casters count, since the opaque map already darkens what lies
// behind them.
//
// MODE 0: the nearest surface behind the previous layer (drawn with MIN
//         blending into a target cleared to EMPTY_DEPTH).
// MODE 1: the product of 1 - opacity over the layer's surfaces (multiplicative
//         blending into a target cleared to 1): those at the layer's depth, or,
//         for the last layer, every surface behind the previous one.
#ifndef MODE
#define MODE 0
#endif

#define WITH_OPACITY
#include "light_view.glsl"

#if defined FRAGMENT_SHADER
#include "depth_peeling.glsl"  // just_behind: the one-surface tolerance
uniform sampler2D opaque;    // R: the opaque casters' linear depth (the family's map)
uniform sampler2D previous;  // R: the previous layer's depth
uniform sampler2D current;   // R: this layer's depth (MODE 1)
uniform int layer;           // 0: no previous layer
uniform int last;            // 1: the last layer, which keeps every surface behind the previous one
in float v_light_depth;
in float v_opacity;
out float value;

void main() {
    ivec2 texel = ivec2(gl_FragCoord.xy);
    float depth = v_light_depth;
    bool behind_previous = layer == 0 || depth > just_behind(texelFetch(previous, texel, 0).r);
    if (!behind_previous || depth > texelFetch(opaque, texel, 0).r) discard;
#if MODE == 0
    value = depth;
#else
    if (last == 0 && depth > just_behind(texelFetch(current, texel, 0).r)) discard;
    value = 1.0 - v_opacity;
#endif
}
#endif
