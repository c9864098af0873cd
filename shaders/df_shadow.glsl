#version 330
// Distance-field soft shadows: sphere tracing from a G-buffer point toward
// the light through the scene's distance field, with the cone estimate of
// the penumbra (Quilez; Aaltonen 2018): where a ray of the cone of half-angle
// tan(theta) = `cone` passes a surface at clearance h after t, the light is
// covered by the share smoothstep(-1, 1, h / (t cone)); the visibility is the
// least over the march. A point light traces to its position, a directional
// one to `max_distance`.
//
// With MARCH_DIAGNOSTICS (hybrid's analysis pass, never the timed render) the
// same march also writes how it went, for the distance-field error classes
// (hybrid/compare/field_errors.py): `march` = (how it ended: 0 it reached the
// light or `max_distance`, 1 it entered a surface, 2 it ran out of its STEPS;
// the steps it took; the least field value it sampled, in cells; how far it
// got along the shadow ray from the G-buffer point, in world units),
// `march_point`, the sample that set the visibility (its least h / (t tan)),
// and `march_origin`, the point the march left from, with how far it went
// from there (`march_travel`).
#include "common.glsl"
#include "fullscreen.glsl"

#if defined FRAGMENT_SHADER
#include "scene_volume.glsl"
#ifndef STEPS
#define STEPS 64
#endif
#ifndef DIRECTIONAL
#define DIRECTIONAL 1
#endif
uniform sampler2D positions;
uniform sampler2D normals;
uniform vec3 to_light;
uniform vec3 light_position;
uniform float light_radius;   // point-like lights: 0 (then `cone` is the sun's)
uniform float cone;           // directional: tan of the light's angular radius
uniform float max_distance;
#ifndef MARCH_DIAGNOSTICS
#define MARCH_DIAGNOSTICS 0
#endif
#if MARCH_DIAGNOSTICS
layout(location = 0) out float visibility;
layout(location = 1) out vec4 march;
layout(location = 2) out vec4 march_point;
layout(location = 3) out vec4 march_origin;
#else
out float visibility;
#endif

// The narrowest penumbra, in cells: where the cone is a ray (a point light, sun_angle 0) a clearance
// below it counts as touching. In cells, not world units, so that it scales with the scene (a fixed
// 1e-4 was a tenth of pillars scaled by 1e-4 and blurred every shadow edge: MAE 0.019 -> 0.201).
const float NARROWEST = 1e-3;

void main() {
    ivec2 pixel = ivec2(gl_FragCoord.xy);
    vec4 position = texelFetch(positions, pixel, 0);
    if (position.w < 0.5) {
        visibility = 0.0;
#if MARCH_DIAGNOSTICS
        march = vec4(0.0);
        march_point = vec4(0.0);
        march_origin = vec4(0.0);
#endif
        return;
    }
    vec3 n = texelFetch(normals, pixel, 0).xyz;
    vec3 p = position.xyz + n * (1.5 * cell_size);  // off the surface the field blurs over a cell
#if DIRECTIONAL
    vec3 l = to_light;
    float end = max_distance;
    float tangent = cone;
#else
    vec3 l = normalize(light_position - p);
    float end = length(light_position - p);
    float tangent = light_radius / end;
#endif
    float least = 1.0;
    float t = 0.5 * cell_size;
#if MARCH_DIAGNOSTICS
    int steps = 0;
    float clearance = 3.0e38;
    float darkest = 3.0e38;
    vec3 decided = p + l * t;
#endif
    for (int i = 0; i < STEPS && t < end; ++i) {
        float h = scene_distance(p + l * t);
        least = min(least, h / max(t * tangent, NARROWEST * cell_size));
#if MARCH_DIAGNOSTICS
        steps = i + 1;
        clearance = min(clearance, h);
        float ratio = h / max(t * tangent, NARROWEST * cell_size);
        if (ratio < darkest) {
            darkest = ratio;
            decided = p + l * t;
        }
#endif
        if (least < -1.0) break;
        t += clamp(abs(h), 0.25 * cell_size, 8.0 * cell_size);
    }
    visibility = smoothstep(-1.0, 1.0, least);
#if MARCH_DIAGNOSTICS
    float ended = least < -1.0 ? 1.0 : (t >= end ? 0.0 : 2.0);
    float reach = dot(p + l * t - position.xyz, l);
    march = vec4(ended, float(steps), steps > 0 ? clearance / cell_size : 0.0, reach);
    march_point = vec4(decided, 1.0);
    march_origin = vec4(p, t);
#endif
}
#endif
