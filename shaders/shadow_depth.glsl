#version 330
// Shadow-map rendering: the scene from the light, storing the linear depth
// along the light's view axis (world units) in an R32F target, so that the
// lookup compares distances and its bias is in world units for ortho and
// perspective maps alike.

#if defined VERTEX_SHADER
uniform mat4 light_view;
uniform mat4 light_projection;
in vec3 in_position;
out float v_light_depth;

void main() {
    vec4 view_position = light_view * vec4(in_position, 1.0);
    v_light_depth = -view_position.z;
    gl_Position = light_projection * view_position;
}

#elif defined FRAGMENT_SHADER
in float v_light_depth;
out float out_depth;

void main() {
    out_depth = v_light_depth;
}
#endif
