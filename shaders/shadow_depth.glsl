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
//
// With PARABOLOID (a dual-paraboloid map's hemisphere, light_view.glsl) the
// depth is the distance to the light, and texels beyond the paraboloid's
// disk, or covered by a point of the other hemisphere (a triangle whose
// straight edge crosses the disk), are left empty. Which distance:
//   1: where the ray through the texel's centre meets the plane of the
//      triangle drawn there (the plane from the screen derivatives of the
//      view-space position, the ray from the paraboloid coordinates): the
//      exact distance on every texel the triangle covers, written as the
//      window depth too, so the depth test keeps the nearest plane;
//   2: the vertices' distances interpolated linearly over the paraboloid
//      (the paper's; no perspective correction: off inside a triangle, mostly too far).
#ifndef MOMENTS
#define MOMENTS 0
#endif

#include "light_view.glsl"

#if defined FRAGMENT_SHADER
#include "moments.glsl"
in float v_light_depth;
#if MOMENTS || PARABOLOID
uniform vec2 depth_range;
#endif
#if MOMENTS
uniform vec2 evsm_exponents;
out vec4 out_moments;
#else
out float out_depth;
#endif
#if PARABOLOID
in vec3 v_light_position;
in vec2 v_paraboloid;

// The distance this fragment stores; discards the texels the hemisphere does not hold.
float paraboloid_depth() {
#if PARABOLOID == 1
    vec3 plane = cross(dFdx(v_light_position), dFdy(v_light_position));  // before any discard: derivatives need the whole quad
#endif
    float rho2 = dot(v_paraboloid, v_paraboloid);
    if (rho2 > 1.0 || v_light_position.z > 0.0) discard;
#if PARABOLOID == 1
    vec3 ray = vec3(2.0 * v_paraboloid, rho2 - 1.0) / (1.0 + rho2);
    float along = dot(v_light_position, plane) / dot(ray, plane);
    if (!(along > 0.0)) discard;  // the plane is behind this ray (a covered texel it cannot occlude), or degenerate
    along = min(along, depth_range.y);
    gl_FragDepth = (along - depth_range.x) / (depth_range.y - depth_range.x);
    return along;
#else
    return v_light_depth;
#endif
}
#endif

void main() {
#if PARABOLOID
    float light_depth = paraboloid_depth();
#else
    float light_depth = v_light_depth;
#endif
#if MOMENTS
    out_moments = depth_moments((light_depth - depth_range.x) / (depth_range.y - depth_range.x), evsm_exponents);
#else
    out_depth = light_depth;
#endif
}
#endif
