#version 330
// Distance-field soft shadows: sphere tracing from a G-buffer point toward
// the light through the scene's distance field, with the cone estimate of
// the penumbra (Quilez; Aaltonen 2018): where a ray of the cone of half-angle
// tan(theta) = `cone` passes a surface at clearance h after t, the light is
// covered by the share smoothstep(-1, 1, h / (t cone)); the visibility is the
// least over the march. A point light traces to its position, a directional
// one to `max_distance`.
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
out float visibility;

// The narrowest penumbra, in cells: where the cone is a ray (a point light, sun_angle 0) a clearance
// below it counts as touching. In cells, not world units, so that it scales with the scene (a fixed
// 1e-4 was a tenth of pillars scaled by 1e-4 and blurred every shadow edge: MAE 0.019 -> 0.201).
const float NARROWEST = 1e-3;

void main() {
    ivec2 pixel = ivec2(gl_FragCoord.xy);
    vec4 position = texelFetch(positions, pixel, 0);
    if (position.w < 0.5) {
        visibility = 0.0;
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
    for (int i = 0; i < STEPS && t < end; ++i) {
        float h = scene_distance(p + l * t);
        least = min(least, h / max(t * tangent, NARROWEST * cell_size));
        if (least < -1.0) break;
        t += clamp(abs(h), 0.25 * cell_size, 8.0 * cell_size);
    }
    visibility = smoothstep(-1.0, 1.0, least);
}
#endif
