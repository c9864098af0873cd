// The vertex stage of a pass that draws the scene from a light: each vertex's
// linear depth along the light's view axis (world units) goes to the fragment
// stage. With WITH_OPACITY, its mesh's opacity goes too (translucent casters).
#if defined VERTEX_SHADER
uniform mat4 light_view;
uniform mat4 light_projection;
in vec3 in_position;
out float v_light_depth;
#ifdef WITH_OPACITY
in float in_opacity;
out float v_opacity;
#endif

void main() {
    vec4 view_position = light_view * vec4(in_position, 1.0);
    v_light_depth = -view_position.z;
#ifdef WITH_OPACITY
    v_opacity = in_opacity;
#endif
    gl_Position = light_projection * view_position;
}
#endif
