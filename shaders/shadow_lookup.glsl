#version 330
// Shadow-map lookup for uniform, parallel-split, warped, cube and dual-paraboloid maps.
//
// For every G-buffer point: pick its split (by view depth; a cube map's face
// by the largest component of the direction from the light; a dual-paraboloid
// map's hemisphere by the side of the front's axis it lies on), project into
// that split's tile of the atlas, and compare its light depth (minus the
// bias) with the stored depths under the chosen filter. Writes (visibility,
// texel u, texel v, split); the texel coordinates feed the measured metric d.
//
// Bias and normal offset are in units of the texel's world size at the
// receiver, measured from the split's projection Jacobian, so they scale with
// the map, the split and any warp:
//     depth bias    = texel * (CONSTANT + SLOPE * min(tan(alpha), MAX_SLOPE))
//     normal offset = texel * NORMAL_OFFSET, along the surface normal
//
// With PARABOLOID (dual_paraboloid.py) a split's matrix is its hemisphere's
// rigid view, the texel its paraboloid coordinates q.xy / (|q| - q.z), the
// depth the distance |q| and the texel's world size 2 (|q| - q.z) / map_size
// in closed form (hybrid.raster.light_space.ParaboloidFrustum).
#include "common.glsl"
#include "fullscreen.glsl"

#if defined FRAGMENT_SHADER
#ifndef MAX_SPLITS
#define MAX_SPLITS 8
#endif
#ifndef FILTER
#define FILTER FILTER_NONE
#endif
#define FILTER_NONE 0
#define FILTER_PCF 1
#define FILTER_BILINEAR 2
#define FILTER_POISSON 3
#define FILTER_USER 4
#define FILTER_PCSS 5
#define FILTER_VSM 6
#define FILTER_EVSM 7
#define FILTER_MSM 8
#if FILTER == FILTER_VSM
#define MOMENTS 1
#elif FILTER == FILTER_EVSM
#define MOMENTS 2
#elif FILTER == FILTER_MSM
#define MOMENTS 3
#endif
#ifndef BLOCKER_SAMPLES
#define BLOCKER_SAMPLES 16
#endif
#ifndef MAX_FILTER
#define MAX_FILTER 32.0
#endif
#ifndef KERNEL
#define KERNEL 3
#endif
#ifndef SAMPLES
#define SAMPLES 16
#endif
#ifndef DIRECTIONAL
#define DIRECTIONAL 1
#endif
#ifndef CUBE
#define CUBE 0
#endif
#ifndef PARABOLOID
#define PARABOLOID 0  // nonzero: a dual-paraboloid map (its value says how the depth pass found depths; the lookup is the same)
#endif
// 1: the split is chosen by the depth in camera_view's camera, not the G-buffer's (a camera path
// looks up the maps made for one camera at the points another sees: hybrid.techniques.shadow_maps.camera_path).
#ifndef SPLIT_CAMERA
#define SPLIT_CAMERA 0
#endif
// Stored value of texels no geometry covers: farther than anything (EMPTY_DEPTH of hybrid.techniques.shadow_maps.family).
#ifndef LAYERS
#define LAYERS 0  // a deep shadow map's translucent layers (deep_shadow_map.py); 0: none
#endif
#ifndef EMPTY_DEPTH
#define EMPTY_DEPTH 3.0e38
#endif

uniform sampler2D positions;         // G-buffer: xyz world, w coverage
uniform sampler2D normals;           // G-buffer: xyz unit normal, w linear view depth
uniform sampler2D shadow_atlas;      // R32F linear light depth, nearest (a filterable map: its RGBA32F moments, bilinear)
uniform sampler2DShadow depth_atlas; // the same maps' window depth, hardware compare, bilinear
uniform mat4 light_view;             // rigid light view of split 0 (a user's shader may use it)
uniform mat4 split_view[MAX_SPLITS]; // each split's rigid light view: its map stores -z of this space
uniform mat4 split_matrix[MAX_SPLITS];
uniform vec2 split_tile[MAX_SPLITS]; // texel offset of each split's tile in the atlas
uniform float split_far[MAX_SPLITS]; // view depth where each split ends
uniform int split_count;
uniform float map_size;              // texels per side of one split
uniform vec2 atlas_size;
uniform vec3 to_light;               // directional: unit vector toward the light
uniform vec3 light_position;         // spot / point
uniform float constant_bias;
uniform float slope_bias;
uniform float normal_offset;
uniform float max_slope;
uniform vec2 poisson_disk[SAMPLES];  // unit-disk offsets, seeded on the CPU
uniform uint seed;
uniform float light_size;            // an area light's extent (world units): PCSS's penumbra scale
uniform vec2 split_depth_range[MAX_SPLITS]; // a filterable map's depths (near, far) that its moments normalise
uniform mat4 camera_view;            // SPLIT_CAMERA: the view whose depth picks the split
uniform vec2 evsm_exponents;
uniform float min_variance;
uniform float moment_bias;
#if LAYERS
uniform sampler2D layer_atlas;       // RG32F per translucent layer: its linear light depth, its transmittance
uniform vec2 layer_tile[LAYERS];     // texel offset of each layer's tile
#endif
out vec4 result;

#ifdef MOMENTS
#include "moments.glsl"
#endif

vec3 direction_to_light(vec3 p) {
#if DIRECTIONAL
    return to_light;
#else
    return normalize(light_position - p);
#endif
}

// World size of one texel at p, on the plane perpendicular to the light ray.
float texel_world_size(mat4 m, vec3 p, vec3 l) {
#if PARABOLOID
    // One texel spans 2 (1 + s) / map_size radians (s: the cosine to the axis), at distance |q|.
    vec3 q = (m * vec4(p, 1.0)).xyz;
    return 2.0 * (length(q) - q.z) / map_size;
#else
    vec4 clip = m * vec4(p, 1.0);
    vec3 helper = abs(l.y) > 0.9 ? vec3(1.0, 0.0, 0.0) : vec3(0.0, 1.0, 0.0);
    vec3 e1 = normalize(cross(l, helper));
    vec3 e2 = cross(l, e1);
    vec3 w_row = vec3(m[0][3], m[1][3], m[2][3]);
    vec3 row_x = (vec3(m[0][0], m[1][0], m[2][0]) * clip.w - clip.x * w_row) / (clip.w * clip.w);
    vec3 row_y = (vec3(m[0][1], m[1][1], m[2][1]) * clip.w - clip.y * w_row) / (clip.w * clip.w);
    mat2 jacobian = mat2(dot(row_x, e1), dot(row_y, e1), dot(row_x, e2), dot(row_y, e2)) * (0.5 * map_size);
    return inversesqrt(abs(determinant(jacobian)));
#endif
}

vec2 texel_of(mat4 m, vec3 p) {
#if PARABOLOID
    vec3 q = (m * vec4(p, 1.0)).xyz;
    return (q.xy / max(length(q) - q.z, 1e-30) * 0.5 + 0.5) * map_size;
#else
    vec4 clip = m * vec4(p, 1.0);
    return (clip.xy / clip.w * 0.5 + 0.5) * map_size;
#endif
}

// 1 where the receiver at `depth` is in front of the occluder in the split's texel
// (with LAYERS, times the transmittance of every translucent layer in front of it).
float compare(vec2 tile, vec2 texel, float depth) {
    ivec2 index = clamp(ivec2(floor(texel)), ivec2(0), ivec2(map_size) - 1);
    bool inside = all(greaterThanEqual(texel, vec2(0.0))) && all(lessThan(texel, vec2(map_size)));
    float occluder = inside ? texelFetch(shadow_atlas, ivec2(tile) + index, 0).r : EMPTY_DEPTH;
    float lit = depth <= occluder ? 1.0 : 0.0;
#if LAYERS
    for (int k = 0; k < LAYERS; ++k) {
        vec2 layer = inside ? texelFetch(layer_atlas, ivec2(layer_tile[k]) + index, 0).rg : vec2(EMPTY_DEPTH, 1.0);
        lit *= depth > layer.r ? layer.g : 1.0;
    }
#endif
    return lit;
}

#if FILTER == FILTER_USER
// A user's technique (hybrid/techniques/user_shader.py): its file defines
// float user_visibility(vec2 tile, vec2 texel, float depth, vec3 p, vec3 n, vec3 l).
#include "user_shadow.glsl"
#endif

uint hash(uint x) {  // PCG output permutation: a fixed, seedable per-pixel random number
    uint state = x * 747796405u + 2891336453u;
    uint word = ((state >> ((state >> 28u) + 4u)) ^ state) * 277803737u;
    return (word >> 22u) ^ word;
}

void main() {
    ivec2 pixel = ivec2(gl_FragCoord.xy);
    vec4 position = texelFetch(positions, pixel, 0);
    if (position.w < 0.5) {
        result = vec4(0.0);
        return;
    }
    vec4 normal_depth = texelFetch(normals, pixel, 0);
    vec3 p = position.xyz;
    vec3 n = normal_depth.xyz;

    int split = 0;
#if PARABOLOID
    // The front hemisphere (0) where p lies on the -z side of its view, the back (1) elsewhere.
    split = -(split_view[0] * vec4(p, 1.0)).z >= 0.0 ? 0 : 1;
#elif CUBE
    // The face of the direction's largest component, in the order +x, -x, +y, -y, +z, -z.
    vec3 from_light = p - light_position;
    vec3 a = abs(from_light);
    split = a.x >= a.y && a.x >= a.z ? (from_light.x >= 0.0 ? 0 : 1) : a.y >= a.z ? (from_light.y >= 0.0 ? 2 : 3) : (from_light.z >= 0.0 ? 4 : 5);
#else
#if SPLIT_CAMERA
    float view_depth = -(camera_view * vec4(p, 1.0)).z;
#else
    float view_depth = normal_depth.w;
#endif
    for (int i = 0; i < split_count - 1; ++i) {
        if (view_depth > split_far[i]) split = i + 1;
    }
#endif
    mat4 m = split_matrix[split];
    vec2 tile = split_tile[split];
    vec3 l = direction_to_light(p);
    float texel_size = texel_world_size(m, p, l);

    float cos_alpha = dot(n, l);
    float tan_alpha = sqrt(max(1.0 - cos_alpha * cos_alpha, 0.0)) / max(cos_alpha, 1.0 / max_slope);
    float bias = texel_size * (constant_bias + slope_bias * min(tan_alpha, max_slope));
    vec3 lookup = p + n * (normal_offset * texel_size);
    vec2 texel = texel_of(m, lookup);
#if PARABOLOID
    float depth = length((split_view[split] * vec4(lookup, 1.0)).xyz) - bias;  // what a paraboloid's texel holds: the distance
#else
    float depth = -(split_view[split] * vec4(lookup, 1.0)).z - bias;
#endif

    float visibility = 0.0;
#if FILTER == FILTER_NONE
    visibility = compare(tile, texel, depth);
#elif FILTER == FILTER_PCF
    for (int i = 0; i < KERNEL; ++i) {
        for (int j = 0; j < KERNEL; ++j) {
            vec2 offset = vec2(i, j) - 0.5 * float(KERNEL - 1);
            visibility += compare(tile, texel + offset, depth);
        }
    }
    visibility /= float(KERNEL * KERNEL);
#elif FILTER == FILTER_BILINEAR
#if PARABOLOID
    float window_depth = (depth - split_depth_range[split].x) / (split_depth_range[split].y - split_depth_range[split].x);  // as the depth pass wrote it
#else
    vec4 clip = m * vec4(lookup + l * bias, 1.0);  // the biased point, moved toward the light
    float window_depth = clip.z / clip.w * 0.5 + 0.5;
#endif
    vec2 uv = (tile + clamp(texel, vec2(0.5), vec2(map_size - 0.5))) / atlas_size;
    visibility = texture(depth_atlas, vec3(uv, window_depth));
#elif FILTER == FILTER_POISSON
    float angle = 2.0 * PI * float(hash(uint(pixel.x) + 65536u * uint(pixel.y) + hash(seed))) / 4294967296.0;
    mat2 rotation = mat2(cos(angle), sin(angle), -sin(angle), cos(angle));
    for (int k = 0; k < SAMPLES; ++k) {
        visibility += compare(tile, texel + rotation * poisson_disk[k] * (0.5 * float(KERNEL)), depth);
    }
    visibility /= float(SAMPLES);
#elif FILTER == FILTER_PCSS
    // Percentage-closer soft shadows (Fernando 2005). The light's extent seen
    // from the receiver, over its texel size, bounds where blockers can be; their
    // mean linear depth gives the penumbra by similar triangles,
    // w = light_size (receiver - blocker) / blocker, filtered by a Poisson PCF of that width.
    // A tap `r` texels away compares against the receiver's own plane there
    // (depth lowered by r * texel * tan(alpha)), or a tilted receiver would be its own blocker.
    float angle = 2.0 * PI * float(hash(uint(pixel.x) + 65536u * uint(pixel.y) + hash(seed))) / 4294967296.0;
    mat2 rotation = mat2(cos(angle), sin(angle), -sin(angle), cos(angle));
    float tilt = texel_size * min(tan_alpha, max_slope);
    float search = min(0.5 * light_size / texel_size, MAX_FILTER);
    float blockers = 0.0;
    float blocker_depth = 0.0;
    for (int k = 0; k < BLOCKER_SAMPLES; ++k) {
        vec2 offset = rotation * poisson_disk[k % SAMPLES] * search;
        vec2 at = texel + offset;
        ivec2 index = clamp(ivec2(floor(at)), ivec2(0), ivec2(map_size) - 1);
        float occluder = texelFetch(shadow_atlas, ivec2(tile) + index, 0).r;
        if (occluder < depth - length(offset) * tilt) {
            blockers += 1.0;
            blocker_depth += occluder;
        }
    }
    if (blockers == 0.0) {
        visibility = 1.0;
    } else {
        blocker_depth /= blockers;
        float penumbra = light_size * (depth - blocker_depth) / max(blocker_depth, 1e-6) / texel_size;
        float filter_radius = clamp(0.5 * penumbra, 0.5, MAX_FILTER);
        for (int k = 0; k < SAMPLES; ++k) {
            vec2 offset = rotation * poisson_disk[k] * filter_radius;
            visibility += compare(tile, texel + offset, depth - length(offset) * tilt);
        }
        visibility /= float(SAMPLES);
    }
#elif FILTER == FILTER_USER
    visibility = clamp(user_visibility(tile, texel, depth, lookup, n, l), 0.0, 1.0);
#elif defined MOMENTS
    // The moments, blurred when the map was made, filtered bilinearly here (what makes the map filterable).
    vec2 uv = (tile + clamp(texel, vec2(0.5), vec2(map_size - 0.5))) / atlas_size;
    vec2 range = split_depth_range[split];
    visibility = clamp(moment_visibility(texture(shadow_atlas, uv), (depth - range.x) / (range.y - range.x), evsm_exponents, min_variance, moment_bias), 0.0, 1.0);
#endif
    result = vec4(visibility, texel_of(m, p), float(split));
}
#endif
