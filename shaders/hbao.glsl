#version 330
// HBAO: horizon-based ambient occlusion (Bavoil, Sainz & Dimitrov 2008).
//
// DIRECTIONS screen directions, rotated per pixel; along each, STEPS samples
// (jittered per pixel) of the depth buffer out to the radius r. Angles are
// elevations above the view-space xy plane. The horizon starts at the
// tangent t of the surface in the sample's plane (plus ANGLE_BIAS) and
// rises with each sample S above it; each rise adds W(|S - P|) times
// (sin h_new - sin h_old), with W(d) = 1 - d^2 / r^2. AO = 1 - the mean over
// directions. Without attenuation that sum is the solid-angle fraction of
// the hemisphere under the horizon: the uniform weighting; with it, the
// uniform weighting with the quadratic falloff. A sample's elevation is
// taken relative to the tangent plane toward its own pixel
// (tangent_plane_point), so that pixel snapping never makes a plane occlude
// itself (which an angle bias alone hides only in part at grazing views).
#include "fullscreen.glsl"

#if defined FRAGMENT_SHADER
#include "common.glsl"
#include "ao_common.glsl"

#ifndef DIRECTIONS
#define DIRECTIONS 8
#endif
#ifndef STEPS
#define STEPS 6
#endif
#ifndef ANGLE_BIAS
#define ANGLE_BIAS 0.05           // radians added to the tangent angle (hides tessellation)
#endif

out float ao;

float attenuation(float distance_squared) {
    return 1.0 - distance_squared / (radius * radius);
}

// The unit tangent of the surface (normal n at p) in the plane through the
// eye that projects onto the screen line along dir, pointing along dir.
vec3 slice_tangent(vec3 p, vec3 n, vec2 dir) {
    vec3 plane_normal = cross(p, vec3(dir, 0.0));
    vec3 t = normalize(cross(plane_normal, n));
    vec2 ahead = project(p + 1e-3 * (-p.z) * t) - project(p);
    return dot(ahead, dir) < 0.0 ? -t : t;
}

float elevation(vec3 v) {
    return asin(clamp(v.z / length(v), -1.0, 1.0));
}

// Raise the horizon to the sample point `sample_point` (view space) where it
// lies within r and above it: the attenuated rise adds to `occlusion`.
// `plane - tangent` is the tangent's change of elevation toward the sample's
// pixel: the sample's pixel is off the exact screen line, and the tangent's
// elevation changes with direction, so the sample's elevation is shifted by
// it, and a plane never occludes itself.
void raise_horizon(vec3 sample_point, vec3 p, float tangent, float plane, inout float horizon, inout float sin_horizon, inout float occlusion) {
    vec3 d = sample_point - p;
    float d2 = dot(d, d);
    if (d2 >= radius * radius) return;
    float h = min(elevation(d) + tangent - plane, 0.5 * PI);
    if (h > horizon) {
        float sin_h = sin(h);
        occlusion += attenuation(d2) * (sin_h - sin_horizon);
        horizon = h;
        sin_horizon = sin_h;
    }
}

// Attenuated occlusion along one screen direction. With LAYERS > 1 every
// surface peeled at a sample's pixel is a sample point too (Bavoil & Sainz
// 2009): the horizon is the highest over the layers.
float direction_occlusion(ivec2 pixel, vec3 p, vec3 n, vec2 dir, float step_px, float jitter) {
    float tangent = elevation(slice_tangent(p, n, dir));
    float horizon = tangent + ANGLE_BIAS;
    float sin_horizon = sin(horizon);
    float occlusion = 0.0;
    for (int s = 0; s < STEPS; ++s) {
        float distance_px = 1.0 + (float(s) + jitter) * step_px;
        ivec2 at = ivec2(floor(vec2(pixel) + 0.5 + dir * distance_px));
        if (!covered(at) || at == pixel) continue;
        vec3 on_plane;
        float plane = tangent_plane_point(p, n, at, on_plane) ? elevation(on_plane - p) : tangent;
        raise_horizon(view_position(at), p, tangent, plane, horizon, sin_horizon, occlusion);
#if LAYERS > 1
        for (int i = 1; i <= PEELED && layer_covered(at, i); ++i) {
            raise_horizon(layer_view_position(at, i), p, tangent, plane, horizon, sin_horizon, occlusion);
        }
#endif
    }
    return occlusion;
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
    vec2 rnd = pixel_noise(pixel);
    float step_px = (r_px - 1.0) / float(STEPS);
    float occlusion = 0.0;
    for (int i = 0; i < DIRECTIONS; ++i) {
        vec2 dir = direction((float(i) + rnd.x) / float(DIRECTIONS));
        occlusion += direction_occlusion(pixel, p, n, dir, step_px, rnd.y);
    }
    ao = clamp(1.0 - occlusion / float(DIRECTIONS), 0.0, 1.0);
}
#endif
