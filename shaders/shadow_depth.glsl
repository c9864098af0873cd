#version 330
// Shadow-map rendering: the scene from the light, storing the linear depth
// along the light's view axis (world units) in an R32F target, so that the
// lookup compares distances and its bias is in world units for ortho and
// perspective maps alike.
//
// With MOMENTS (a filterable map) it stores instead the moments of the depth
// normalised to the map's depth range, z in [0, 1] (depth_range: near, far):
//   1: VSM  (z, z^2)                                       Donnelly & Lauritzen 2006
//   2: EVSM (e^{c+ z'}, e^{2 c+ z'}, -e^{-c- z'}, e^{-2 c- z'}), z' = 2z - 1   Lauritzen & McCool 2008
//   3: MSM  (z, z^2, z^3, z^4)                             Peters & Klein 2015
#ifndef MOMENTS
#define MOMENTS 0
#endif

#include "light_view.glsl"

#if defined FRAGMENT_SHADER
#include "moments.glsl"
in float v_light_depth;
#if MOMENTS
uniform vec2 depth_range;
uniform vec2 evsm_exponents;
out vec4 out_moments;
#else
out float out_depth;
#endif

void main() {
#if MOMENTS
    out_moments = depth_moments((v_light_depth - depth_range.x) / (depth_range.y - depth_range.x), evsm_exponents);
#else
    out_depth = v_light_depth;
#endif
}
#endif
