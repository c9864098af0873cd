// hybrid: shadow
// name: tent_pcf
// description: a tent-weighted PCF over WIDTH x WIDTH texels (the user-shader example)
// option: width int 3 filter width in texels (odd)

float user_visibility(vec2 tile, vec2 texel, float depth, vec3 p, vec3 n, vec3 l) {
    float total = 0.0;
    float weights = 0.0;
    float half_width = 0.5 * float(WIDTH - 1);
    for (int i = 0; i < WIDTH; ++i) {
        for (int j = 0; j < WIDTH; ++j) {
            vec2 offset = vec2(i, j) - half_width;
            float w = (half_width + 1.0 - abs(offset.x)) * (half_width + 1.0 - abs(offset.y));
            total += w * compare(tile, texel + offset, depth);
            weights += w;
        }
    }
    return total / weights;
}
