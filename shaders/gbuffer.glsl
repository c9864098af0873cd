#version 330
// G-buffer: per pixel the float32 world position, the geometric normal facing
// the eye, the linear view depth and the triangle index. The truth passes are
// evaluated at exactly these points (docs/design.md, "Truth conventions",
// *Where truth is evaluated*).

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

void main() {
    vec3 normal = normalize(v_normal);
    if (dot(normal, eye - v_position) < 0.0) normal = -normal;
    out_position = vec4(v_position, 1.0);
    out_normal = vec4(normal, v_depth);
    out_triangle = float(gl_PrimitiveID);
}
#endif
