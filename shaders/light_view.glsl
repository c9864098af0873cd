// The vertex stage of a pass that draws the scene from a light: each vertex's
// linear depth along the light's view axis (world units) goes to the fragment
// stage. With WITH_OPACITY, its mesh's opacity goes too (translucent casters).
//
// With PARABOLOID (a dual-paraboloid map's hemisphere, Brabec, Annen & Seidel
// 2002; hybrid/techniques/shadow_maps/dual_paraboloid.py) the vertex lands at
// the paraboloid coordinates of its direction q / |q| in the light's view
// (whose -z is the hemisphere's axis), (x, y) / (1 + s) = q.xy / (|q| - q.z),
// with its distance |q| over depth_range as the window depth. Per vertex:
// the rasteriser joins the vertices by straight edges, where the paraboloid
// images of a triangle's edges are arcs; that is the method's known error,
// which grows with the angle a triangle spans from the light. The fragment
// stage gets the view-space position (its hemisphere, its plane) and the
// paraboloid coordinates (the texel's ray) as well.
#ifndef PARABOLOID
#define PARABOLOID 0
#endif
#if defined VERTEX_SHADER
uniform mat4 light_view;
uniform mat4 light_projection;
in vec3 in_position;
out float v_light_depth;
#ifdef WITH_OPACITY
in float in_opacity;
out float v_opacity;
#endif
#if PARABOLOID
uniform vec2 depth_range;  // (0, far): the distances the map holds
out vec3 v_light_position;
out vec2 v_paraboloid;
#endif

void main() {
    vec4 view_position = light_view * vec4(in_position, 1.0);
    v_light_depth = -view_position.z;
#ifdef WITH_OPACITY
    v_opacity = in_opacity;
#endif
#if PARABOLOID
    float to_light = length(view_position.xyz);
    v_light_depth = to_light;
    v_light_position = view_position.xyz;
    // Directly behind the axis the paraboloid diverges: clamp, the clipper takes such far vertices.
    v_paraboloid = view_position.xy / max(to_light - view_position.z, 1e-6 * to_light);
    gl_Position = vec4(v_paraboloid, 2.0 * (to_light - depth_range.x) / (depth_range.y - depth_range.x) - 1.0, 1.0);
#else
    gl_Position = light_projection * view_position;
#endif
}
#endif
