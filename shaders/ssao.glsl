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

// 1 where the surface the camera sees at the pixel of the view-space point
// q hides q. The sphere kernel compares depths, as Crytek's; the hemisphere
// kernel compares with that surface's tangent plane (q behind it), the same
// test at the pixel's centre and free of the depth quantisation that makes
// grazing planes occlude themselves.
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
