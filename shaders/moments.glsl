// Filterable shadow maps: the moments a map stores (depth_moments) and the
// visibility a receiver reads from their filtered average (moment_visibility).
// MOMENTS selects the kind: 1 VSM, 2 EVSM, 3 MSM (shadow_depth.glsl cites them).
// Depths z are normalised to the map's depth range, [0, 1].

vec4 depth_moments(float z, vec2 exponents) {
#if MOMENTS == 1
    return vec4(z, z * z, 0.0, 0.0);
#elif MOMENTS == 2
    float warped = 2.0 * z - 1.0;
    float positive = exp(exponents.x * warped);
    float negative = -exp(-exponents.y * warped);
    return vec4(positive, positive * positive, negative, negative * negative);
#else
    float z2 = z * z;
    return vec4(z, z2, z2 * z, z2 * z2);
#endif
}

// Chebyshev's one-tailed bound P(depth >= t) <= var / (var + (t - mean)^2): the lit share.
float chebyshev(vec2 moments, float t, float min_variance) {
    if (t <= moments.x) return 1.0;
    float variance = max(moments.y - moments.x * moments.x, min_variance);
    float d = t - moments.x;
    return variance / (variance + d * d);
}

// Hamburger 4MSM (Peters & Klein 2015, algorithm 3): the shadow intensity of depth t
// from moments b, biased toward (0.5, 0.5, 0.5, 0.5) by moment_bias (the paper's
// guard against a singular system where the filter saw one depth).
float msm_shadow(vec4 b, float t, float moment_bias) {
    b = mix(b, vec4(0.5), moment_bias);
    // Solve the 3x3 Hankel system [1 b1 b2; b1 b2 b3; b2 b3 b4] c = (1, t, t^2) by Cholesky.
    float d22 = b.y - b.x * b.x;
    float l32_d22 = b.z - b.x * b.y;
    float l32 = l32_d22 / d22;
    float d33 = (b.w - b.y * b.y) - l32 * l32_d22;
    vec3 c = vec3(1.0, t - b.x, 0.0);
    c.z = (t * t - b.y - l32 * c.y) / d33;
    c.y = c.y / d22 - l32 * c.z;
    c.x = 1.0 - dot(c.yz, b.xy);
    // The other two support points: the roots of c.z z^2 + c.y z + c.x.
    float p = c.y / c.z;
    float q = c.x / c.z;
    float r = sqrt(max(0.25 * p * p - q, 0.0));
    float z2 = -0.5 * p - r;
    float z3 = -0.5 * p + r;
    if (t <= z2) return 0.0;
    if (t <= z3) return clamp((t * z3 - b.x * (t + z3) + b.y) / ((z3 - z2) * (t - z2)), 0.0, 1.0);
    return clamp(1.0 - (z2 * z3 - b.x * (z2 + z3) + b.y) / ((t - z2) * (t - z3)), 0.0, 1.0);
}

float moment_visibility(vec4 m, float z, vec2 exponents, float min_variance, float moment_bias) {
#if MOMENTS == 1
    return chebyshev(m.xy, z, min_variance);
#elif MOMENTS == 2
    // Each warp carries the variance floor through its derivative: Var f(z) ~ f'(z)^2 Var z.
    float warped = 2.0 * z - 1.0;
    float positive = exp(exponents.x * warped);
    float negative = -exp(-exponents.y * warped);
    float slope_positive = 2.0 * exponents.x * positive;
    float slope_negative = 2.0 * exponents.y * negative;  // negative: squared by hand (GLSL's pow is undefined below 0)
    float floor_positive = min_variance * slope_positive * slope_positive;
    float floor_negative = min_variance * slope_negative * slope_negative;
    return min(chebyshev(m.xy, positive, floor_positive), chebyshev(m.zw, negative, floor_negative));
#else
    return 1.0 - msm_shadow(m, z, moment_bias);
#endif
}
