// Full-screen triangle: the vertex stage of a screen-space pass.
//
// Include this file and write only the fragment stage; draw with
// `vao.render(moderngl.TRIANGLES, vertices=3)` on a VAO without buffers.
// One triangle that covers the viewport (clip-space corners (-1,-1), (3,-1),
// (-1,3)) avoids the diagonal seam and the duplicated fragment work of a quad.
//
// Outputs `v_uv`: texture coordinates, (0, 0) at the bottom-left of the
// viewport and (1, 1) at the top-right, as OpenGL samples textures.

#if defined VERTEX_SHADER
out vec2 v_uv;

void main() {
    // gl_VertexID 0, 1, 2 -> uv (0, 0), (2, 0), (0, 2).
    v_uv = vec2((gl_VertexID << 1) & 2, gl_VertexID & 2);
    gl_Position = vec4(v_uv * 2.0 - 1.0, 0.0, 1.0);
}
#endif
