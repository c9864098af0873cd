#version 330
// Shadow-map lookup: for every G-buffer point, project into the map, fetch
// the nearest texel's stored depth and compare with the point's own light
// depth minus the bias. Writes (visibility, texel u, texel v, inside map);
// the texel coordinates feed the measured sampling-error metric d.
//
// Bias (in units of the texel's world size at the receiver, so it scales with
// the map): CONSTANT_BIAS + SLOPE_BIAS * min(tan(alpha), MAX_SLOPE).
#include "fullscreen.glsl"

#if defined FRAGMENT_SHADER
#ifndef ORTHOGRAPHIC
#define ORTHOGRAPHIC 1
#endif

uniform sampler2D positions;   // G-buffer: xyz world, w coverage
uniform sampler2D normals;     // G-buffer: xyz unit normal
uniform sampler2D shadow_map;  // R32F linear light depth, nearest filtering
uniform mat4 light_view;
uniform mat4 light_projection;
uniform float map_size;
uniform vec3 to_light;         // directional: unit vector toward the light
uniform vec3 light_position;   // spot: the light's position
uniform float texel_size;      // ortho: world width of one texel
uniform float texel_angle;     // perspective: 2 tan(fov/2) / R
uniform float constant_bias;
uniform float slope_bias;
uniform float max_slope;
out vec4 result;

float texel_world_size(vec3 view_position) {
#if ORTHOGRAPHIC
    return texel_size;
#else
    float distance_to_light = length(view_position);
    float cos_off_axis = -view_position.z / distance_to_light;
    return texel_angle * pow(cos_off_axis, 1.5) * distance_to_light;
#endif
}

void main() {
    ivec2 pixel = ivec2(gl_FragCoord.xy);
    vec4 position = texelFetch(positions, pixel, 0);
    if (position.w < 0.5) {
        result = vec4(0.0);
        return;
    }
    vec3 normal = texelFetch(normals, pixel, 0).xyz;
#if ORTHOGRAPHIC
    vec3 light_dir = to_light;
#else
    vec3 light_dir = normalize(light_position - position.xyz);
#endif
    vec4 view_position = light_view * vec4(position.xyz, 1.0);
    vec4 clip = light_projection * view_position;
    vec2 texel = (clip.xy / clip.w * 0.5 + 0.5) * map_size;

    float cos_alpha = dot(normal, light_dir);
    float tan_alpha = sqrt(max(1.0 - cos_alpha * cos_alpha, 0.0)) / max(cos_alpha, 1.0 / max_slope);
    float bias = texel_world_size(view_position.xyz) * (constant_bias + slope_bias * min(tan_alpha, max_slope));

    ivec2 index = ivec2(floor(texel));
    bool inside = all(greaterThanEqual(index, ivec2(0))) && all(lessThan(index, ivec2(map_size)));
    float occluder_depth = inside ? texelFetch(shadow_map, index, 0).r : 3.0e38;
    float visibility = (-view_position.z - bias <= occluder_depth) ? 1.0 : 0.0;
    result = vec4(visibility, texel, inside ? 1.0 : 0.0);
}
#endif
