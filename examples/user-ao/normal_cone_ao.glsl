// hybrid: ao
// name: cone_ao
// description: occlusion from depth samples on a ring around each pixel, inside a cone about the normal
// definition: cosine,none
// option: taps int 12 depth samples per pixel

float user_ao(ivec2 pixel) {
    vec3 p = view_position(pixel);
    vec3 n = view_normal(pixel);
    float reach = screen_radius(linear_depth(pixel));
    float hidden = 0.0;
    for (int k = 0; k < TAPS; ++k) {
        float angle = 6.2831853 * (float(k) + pixel_noise(pixel).x) / float(TAPS);
        ivec2 at = pixel + ivec2(reach * (0.5 + 0.5 * pixel_noise(pixel).y) * vec2(cos(angle), sin(angle)));
        if (!covered(at)) continue;
        vec3 v = view_position(at) - p;
        float d = length(v);
        if (d > radius || d < 1e-4) continue;
        hidden += max(dot(n, v / d), 0.0);
    }
    return 1.0 - hidden / float(TAPS);
}
