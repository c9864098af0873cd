#version 330
// SSAO: points of a kernel around each surface point, tested against the
// depth buffer. A point is occluded when the surface the camera sees at its
// pixel lies in front of it.
//
// - SPHERE 1: the classic kernel of Crytek (Mittring 2007): points in a
//   sphere around P, no normal. On a plane half of them lie under the
//   surface, so AO = min(1, 2 * unoccluded fraction).
// - SPHERE 0: the normal-oriented hemisphere (Bavoil & Sainz 2008, "Screen
//   space ambient occlusion"; the kernel of many engines since): AO = the
//   unoccluded fraction, with a range check that ignores occluders farther
//   than r in depth from P (no halos from foreground objects).
//
// The kernel (`kernel`, unit radius, tangent space z = normal) is rotated
// about the normal by the pixel's noise. With directions uniform over the
// hemisphere and distances s with P(s > t) = w(t), the expected unoccluded
// fraction is the uniform-weighted AO with falloff w (reference/ambient_occlusion.py).
#include "fullscreen.glsl"

#if defined FRAGMENT_SHADER
#include "common.glsl"
#include "ao_common.glsl"

#ifndef KERNEL_SIZE
#define KERNEL_SIZE 16
#endif
#ifndef SPHERE
#define SPHERE 0
#endif
#ifndef RANGE_CHECK
#define RANGE_CHECK 1
#endif
#ifndef DEPTH_BIAS
#define DEPTH_BIAS 0.02           // a kernel point must be this fraction of r behind a surface to be hidden
#endif

uniform vec3 kernel[KERNEL_SIZE];
out float ao;

// Tangent, bitangent, normal of n (Duff et al. 2017), rotated about n by `turns`.
mat3 rotated_frame(vec3 n, float turns) {
    float s = n.z >= 0.0 ? 1.0 : -1.0;
    float a = -1.0 / (s + n.z);
    float b = n.x * n.y * a;
    vec3 t = vec3(1.0 + s * n.x * n.x * a, s * b, -s * n.x);
    vec3 bt = vec3(b, s + n.y * n.y * a, -n.y);
    vec2 r = direction(turns);
    return mat3(r.x * t + r.y * bt, r.x * bt - r.y * t, n);
}

#if LAYERS > 1
// q lies behind peeled surface s at pixel `at` (as the G-buffer's test below).
bool behind_layer(vec3 q, ivec2 at, int s) {
#if SPHERE
    return layer_depth(at, s) < -q.z - DEPTH_BIAS * radius;
#else
    return dot(layer_view_normal(at, s), q - layer_view_position(at, s)) < -DEPTH_BIAS * radius;
#endif
}

// q lies in front of peeled surface s (a solid's back) at pixel `at`.
bool before_layer(vec3 q, ivec2 at, int s) {
#if SPHERE
    return -q.z < layer_depth(at, s);
#else
    return dot(layer_view_normal(at, s), q - layer_view_position(at, s)) > 0.0;
#endif
}
#endif

// 1 where the surface the camera sees at the pixel of the view-space point
// q hides q. The sphere kernel compares depths, as Crytek's; the hemisphere
// kernel compares with that surface's tangent plane (q behind it), the same
// test at the pixel's centre and free of the depth quantisation that makes
// grazing planes occlude themselves.
//
// LAYERS > 1 (Bavoil & Sainz 2009): the solids along the pixel's ray, each
// from a front to a back (ao_common.glsl), the last one's back unknown; the
// union over them. q is hidden by a solid where it lies behind the solid's
// front and either that front passes the range check (as with one layer: its
// thickness taken as unknown) or q lies before the solid's back (inside it:
// hidden from any point outside, however far the front). Where q lies
// behind a solid whose front fails the range check, the next solid decides:
// an occluder the first layer hides counts. Without the range check one
// layer already hides everything behind the first front: layers change
// nothing.
float occluded(vec3 q, float depth) {
    if (-q.z <= 0.0) return 0.0;  // behind the camera: nothing there hides it
    ivec2 at = ivec2(floor(project(q)));
    if (!covered(at)) return 0.0;
    float surface = linear_depth(at);
#if SPHERE
    bool hidden = surface < -q.z - DEPTH_BIAS * radius;
#else
    bool hidden = dot(view_normal(at), q - view_position(at)) < -DEPTH_BIAS * radius;
#endif
#if LAYERS > 1 && RANGE_CHECK
    for (int back = 1; back < PEELED; back += 2) {
        if (!hidden || abs(depth - surface) < radius) break;  // open before this solid; behind a front within r: hidden
        if (!layer_covered(at, back)) break;                  // its back unknown: one layer's rule (below)
        if (before_layer(q, at, back)) return 1.0;            // inside it, however far its front
        if (!layer_covered(at, back + 1)) return 0.0;         // behind it, and nothing further
        surface = layer_depth(at, back + 1);                  // behind it: the next solid's turn
        hidden = behind_layer(q, at, back + 1);
    }
#endif
#if RANGE_CHECK
    hidden = hidden && abs(depth - surface) < radius;
#endif
    return hidden ? 1.0 : 0.0;
}

void main() {
    ivec2 pixel = ivec2(gl_FragCoord.xy);
    if (!covered(pixel)) {
        ao = 1.0;
        return;
    }
    vec3 p = view_position(pixel);
    float depth = linear_depth(pixel);
    mat3 frame = rotated_frame(view_normal(pixel), pixel_noise(pixel).x);
    float hidden = 0.0;
    for (int i = 0; i < KERNEL_SIZE; ++i) {
        hidden += occluded(p + radius * (frame * kernel[i]), depth);
    }
    float open = 1.0 - hidden / float(KERNEL_SIZE);
#if SPHERE
    ao = min(1.0, 2.0 * open);
#else
    ao = open;
#endif
}
#endif
