// Depth peeling's one-surface tolerance (C. Everitt, "Interactive
// Order-Independent Transparency", NVIDIA 2001), the one home of it for every
// peeling program: translucent_layers.glsl (a deep shadow map's layers, from
// the light) and gbuffer.glsl's PEEL mode (the further G-buffer layers of
// multi-layer screen-space AO, from the camera).
uniform float scene_size;    // the scene's bounding-box diagonal, world units (hybrid.raster.depth_peeling.scene_size)

// Depths within float32 noise of each other are one surface. A depth's noise is a share of the coordinates it
// comes from: of the depth, or near 0 of the scene's own size. A floor of 1 world unit instead merged both
// faces of each pane of translucent-panes scaled by 1e-4 (5e-6 apart, under its 1e-5).
float just_behind(float depth) {
    return depth + 1e-5 * max(abs(depth), scene_size);
}
