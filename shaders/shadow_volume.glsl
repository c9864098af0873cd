#version 330
// Stencil shadow volumes (Heidmann 1991; Everitt & Kilgard 2002) without a
// stencil buffer: moderngl exposes no stencil state, so each volume face
// adds its weight to an R32F counter under additive blending (ONE, ONE),
// with depth writes off and the depth test the counting mode needs:
//   z-pass: faces in front of the surface (LESS),   front +1, back -1;
//   z-fail: faces behind or on it (GEQUAL),          front -1, back +1.
// A pixel is lit where its count is 0 (or below: an unmatched exit, see
// CountPass in hybrid/techniques/shadow_volume.py).
//
// One program file, two programs:
//   DEPTH_ONLY 1  the camera's z-fill: the scene's triangles, counter left at 0;
//   DEPTH_ONLY 0  the volume faces.
// Both share this vertex stage, so a light cap (a scene triangle drawn again
// as part of a volume) gets the z-fill's depth bit for bit: GEQUAL then counts
// the cap a surface lies on, and the surface does not shadow itself.
//
// Vertices are homogeneous: w = 1 for points, w = 0 for points at infinity
// (a volume extruded away from the light). The projection has an infinite
// far plane, so the volume's far ends are never clipped.

#ifndef DEPTH_ONLY
#define DEPTH_ONLY 0
#endif

#if defined VERTEX_SHADER
uniform mat4 view;
uniform mat4 projection;
in vec4 in_position;
invariant gl_Position;

void main() {
    gl_Position = projection * (view * in_position);
}

#elif defined FRAGMENT_SHADER
out float count;

#if DEPTH_ONLY
const float NO_COUNT = 0.0;

void main() {
    count = NO_COUNT;
}
#else
// +1 in z-pass, -1 in z-fail; negated again for faces wound inward.
uniform float front_face_weight;

void main() {
    count = gl_FrontFacing ? front_face_weight : -front_face_weight;
}
#endif
#endif
