// The scene approximations of hybrid/techniques/cone_tracing/scene_volume.py:
// a signed distance field and a voxel opacity pyramid over the scene's grid.
uniform sampler3D distance_field;  // R32F signed distance at cell centres, trilinear
uniform sampler3D opacity_pyramid; // R32F opacity with mips, trilinear
uniform vec3 volume_origin;
uniform vec3 volume_extent;
uniform float cell_size;

vec3 volume_uvw(vec3 p) {
    return (p - volume_origin) / volume_extent;
}

// Signed distance at p; outside the grid, at least the distance to the grid's box.
float scene_distance(vec3 p) {
    vec3 uvw = volume_uvw(p);
    vec3 outside = max(max(-uvw, uvw - 1.0), 0.0) * volume_extent;
    return texture(distance_field, clamp(uvw, 0.0, 1.0)).r + length(outside);
}

// Opacity a cone of `diameter` sees at p: the pyramid's level whose cells are that wide.
float cone_opacity(vec3 p, float diameter) {
    float level = max(log2(diameter / cell_size), 0.0);
    vec3 uvw = volume_uvw(p);
    if (any(lessThan(uvw, vec3(0.0))) || any(greaterThan(uvw, vec3(1.0)))) return 0.0;
    return textureLod(opacity_pyramid, uvw, level).r;
}
