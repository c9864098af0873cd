#version 330
// A user's screen-space AO (hybrid/techniques/user_shader.py): the G-buffer in
// view space and the helpers of ao_common.glsl, and the user's file defining
// float user_ao(ivec2 pixel) for every covered pixel (1 = open).
#include "common.glsl"
#include "fullscreen.glsl"

#if defined FRAGMENT_SHADER
#include "ao_common.glsl"
#include "user_ao_body.glsl"
out float ao;

void main() {
    ivec2 pixel = ivec2(gl_FragCoord.xy);
    ao = covered(pixel) ? clamp(user_ao(pixel), 0.0, 1.0) : 1.0;
}
#endif
