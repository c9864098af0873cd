#version 330
// G-buffer: per pixel the float32 world position, the geometric normal facing
// the eye, the linear view depth and the triangle index. The truth passes are
// evaluated at exactly these points (docs/design.md, "Truth conventions",
// *Where truth is evaluated*).
//
// PEEL 1: a further layer behind the previous one (depth peeling, Everitt
// 2001; hybrid.raster.depth_peeling), written as the G-buffer is. With
// `facing` -1 it keeps the nearest surface facing away from the eye (by its
// winding's normal) more than depth_peeling.glsl's tolerance behind the
// previous layer: the back of the solid whose front that layer is. With
// `facing` 1 it keeps the nearest surface facing the eye no nearer than that
// tolerance in front of the previous layer (a back): the front of the next
// solid, which may touch the one before (a box resting on the floor). Where
// the previous layer holds no surface, neither does this one.

#ifndef PEEL
#define PEEL 0
#endif

#if defined VERTEX_SHADER
uniform mat4 view;
uniform mat4 projection;
in vec3 in_position;
in vec3 in_normal;
out vec3 v_position;
out vec3 v_normal;
out float v_depth;

void main() {
    vec4 view_position = view * vec4(in_position, 1.0);
    v_position = in_position;
    v_normal = in_normal;
    v_depth = -view_position.z;
    gl_Position = projection * view_position;
}

#elif defined FRAGMENT_SHADER
uniform vec3 eye;
in vec3 v_position;
in vec3 v_normal;
in float v_depth;
layout(location = 0) out vec4 out_position;  // xyz world position, w = 1 where covered
layout(location = 1) out vec4 out_normal;    // xyz unit normal toward the eye, w linear depth
layout(location = 2) out float out_triangle; // index of the triangle (exact in float32 below 2^24)

#if PEEL
#include "depth_peeling.glsl"  // just_behind: the one-surface tolerance
uniform sampler2D previous_positions;  // the previous layer: w coverage
uniform sampler2D previous_normals;    // w its linear depth
uniform int facing;                    // -1: the back of the previous layer's solid; 1: the front of the next

bool peeled() {
    ivec2 pixel = ivec2(gl_FragCoord.xy);
    if (texelFetch(previous_positions, pixel, 0).w < 0.5) return false;
    float previous = texelFetch(previous_normals, pixel, 0).w;
    bool toward_eye = dot(normalize(v_normal), eye - v_position) >= 0.0;
    if (facing < 0) return !toward_eye && v_depth > just_behind(previous);
    return toward_eye && just_behind(v_depth) > previous;
}
#endif

void main() {
#if PEEL
    if (!peeled()) discard;
#endif
    vec3 normal = normalize(v_normal);
    if (dot(normal, eye - v_position) < 0.0) normal = -normal;
    out_position = vec4(v_position, 1.0);
    out_normal = vec4(normal, v_depth);
    out_triangle = float(gl_PrimitiveID);
}
#endif
