// Stand-in for a user's shadow function: hybrid/techniques/user_shader.py puts the
// user's file in its place (this one is included only when FILTER == FILTER_USER).
float user_visibility(vec2 tile, vec2 texel, float depth, vec3 p, vec3 n, vec3 l) {
    return compare(tile, texel, depth);
}
