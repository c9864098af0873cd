#version 330
// GTAO: ground-truth ambient occlusion (Jimenez, Wu, Pesce & Jarabo 2016).
//
// SLICES planes through the eye and P, each containing the view vector v;
// in each, the two horizons h1 < 0 < h2 (angles from v) are found by STEPS
// depth-buffer samples per side within the radius r, clamped to the
// hemisphere of the normal projected into the slice (angle gamma from v,
// length |n_p|). The cosine-weighted visibility of the slice is integrated
// in closed form,
//
//     a = |n_p| / 4 * sum over i of (cos(gamma) + 2 h_i sin(gamma) - cos(2 h_i - gamma)),
//
// and AO is the mean of a over slices: the cosine-weighted AO within r.
// As in hbao.glsl, a sample's angle is taken relative to the tangent plane
// toward its own pixel, so that a plane never occludes itself.
#include "fullscreen.glsl"

#if defined FRAGMENT_SHADER
#include "common.glsl"
#include "ao_common.glsl"

#ifndef SLICES
#define SLICES 4
#endif
#ifndef STEPS
#define STEPS 6                   // samples per side of a slice
#endif

out float ao;

float angle_from(vec3 d, vec3 v) {
    return acos(clamp(dot(normalize(d), v), -1.0, 1.0));
}

// The cosine of the horizon to the sample point `sample_point` (view space),
// measured from the tangent plane in the sample's own direction
// (ao_common.glsl: `plane` is the plane's angle toward the sample's pixel),
// or `best` where it is higher or the sample lies beyond r.
float higher_horizon(vec3 sample_point, vec3 p, vec3 v, float tangent, float plane, float best) {
    vec3 d = sample_point - p;
    float len = length(d);
    if (len >= radius || len == 0.0) return best;
    return max(best, cos(clamp(angle_from(d, v) + tangent - plane, 0.0, PI)));
}

// Cosine of the highest horizon (angle from v) along screen direction dir,
// starting at the tangent plane's angle `tangent` (in [0, pi]) on that side.
// With LAYERS > 1 every surface peeled at a sample's pixel is a sample point
// too (Bavoil & Sainz 2009): the horizon is the highest over the layers.
float horizon_cos(ivec2 pixel, vec3 p, vec3 n, vec3 v, vec2 dir, float step_px, float jitter, float tangent) {
    float best = cos(tangent);
    for (int s = 0; s < STEPS; ++s) {
        float distance_px = 1.0 + (float(s) + jitter) * step_px;
        ivec2 at = ivec2(floor(vec2(pixel) + 0.5 + dir * distance_px));
        if (!covered(at) || at == pixel) continue;
        vec3 on_plane;
        float plane = tangent_plane_point(p, n, at, on_plane) ? angle_from(on_plane - p, v) : tangent;
        best = higher_horizon(view_position(at), p, v, tangent, plane, best);
#if LAYERS > 1
        for (int i = 1; i <= PEELED && layer_covered(at, i); ++i) {
            best = higher_horizon(layer_view_position(at, i), p, v, tangent, plane, best);
        }
#endif
    }
    return best;
}

// The closed-form cosine-weighted integral over one side, from gamma to horizon h.
float arc(float h, float gamma) {
    return cos(gamma) + 2.0 * h * sin(gamma) - cos(2.0 * h - gamma);
}

float slice_visibility(ivec2 pixel, vec3 p, vec3 n, vec3 v, vec2 dir, float step_px, float jitter) {
    vec3 along = vec3(dir, 0.0);
    vec3 ortho = along - dot(along, v) * v;             // the slice's direction, orthogonal to v
    vec3 axis = normalize(cross(ortho, v));             // the slice plane's normal
    vec3 n_p = n - axis * dot(n, axis);                 // the normal projected into the slice
    float n_len = length(n_p);
    if (n_len < 1e-6) return 0.0;
    float gamma = sign(dot(ortho, n_p)) * acos(clamp(dot(n_p, v) / n_len, -1.0, 1.0));
    float cos_plus = horizon_cos(pixel, p, n, v, dir, step_px, jitter, gamma + 0.5 * PI);
    float cos_minus = horizon_cos(pixel, p, n, v, -dir, step_px, jitter, 0.5 * PI - gamma);
    float h_plus = gamma + min(acos(clamp(cos_plus, -1.0, 1.0)) - gamma, 0.5 * PI);
    float h_minus = gamma + max(-acos(clamp(cos_minus, -1.0, 1.0)) - gamma, -0.5 * PI);
    return 0.25 * n_len * (arc(h_minus, gamma) + arc(h_plus, gamma));
}

void main() {
    ivec2 pixel = ivec2(gl_FragCoord.xy);
    float r_px = horizon_radius(pixel);
    if (r_px < 1.0) {
        ao = 1.0;
        return;
    }
    vec3 p = view_position(pixel);
    vec3 n = view_normal(pixel);
    vec3 v = normalize(-p);
    vec2 rnd = pixel_noise(pixel);
    float step_px = (r_px - 1.0) / float(STEPS);
    float visibility = 0.0;
    for (int i = 0; i < SLICES; ++i) {
        vec2 dir = direction(0.5 * (float(i) + rnd.x) / float(SLICES));  // slices cover half a turn
        visibility += slice_visibility(pixel, p, n, v, dir, step_px, rnd.y);
    }
    ao = clamp(visibility / float(SLICES), 0.0, 1.0);
}
#endif
