// Stand-in for a user's AO function: hybrid/techniques/user_shader.py puts the user's file in its place.
float user_ao(ivec2 pixel) {
    return 1.0;
}
