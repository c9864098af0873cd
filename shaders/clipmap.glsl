// The sparse voxel opacity clipmap of hybrid/techniques/cone_tracing/clipmap.py
// (Panteleev 2014; bricks as Crassin et al. 2011): CLIP_LEVELS nested levels of
// CLIP_CELLS^3 cells around the camera, cell clip_cell * 2^l, cut into bricks of
// BRICK^3 cells; the indirection holds a brick's index in the pool (bricks of
// (BRICK + 2)^3 texels, their border included, so trilinear filtering inside a
// brick is the dense level's), or -1 (empty) or -2 (solid).
#ifndef CLIP_LEVELS
#define CLIP_LEVELS 4
#endif
#ifndef CLIP_CELLS
#define CLIP_CELLS 64
#endif
#ifndef BRICK
#define BRICK 8
#endif
#define MAX_CLIP_LEVELS 12
#define BRICKS_PER_SIDE (CLIP_CELLS / BRICK)
uniform sampler3D clip_index;               // (BRICKS_PER_SIDE, BRICKS_PER_SIDE, CLIP_LEVELS * BRICKS_PER_SIDE), nearest
uniform sampler3D clip_pool;                // bricks with their border, trilinear
uniform vec3 clip_origins[MAX_CLIP_LEVELS]; // each level's origin, world units
uniform float clip_cell;                    // the finest level's cell
uniform ivec3 pool_bricks;                  // bricks along each axis of the pool

float clip_size(int level) {
    return clip_cell * exp2(float(level));
}

// Level `level` holds p with its trilinear filter's reach (half a cell) inside it.
bool clip_holds(vec3 p, int level) {
    vec3 u = (p - clip_origins[level]) / clip_size(level);
    return all(greaterThanEqual(u, vec3(0.5))) && all(lessThanEqual(u, vec3(float(CLIP_CELLS) - 0.5)));
}

// The trilinear opacity of level `level` at p (which the level holds).
float clip_level_opacity(vec3 p, int level) {
    vec3 u = (p - clip_origins[level]) / clip_size(level);  // in cells; cell i's centre at i + 0.5
    ivec3 b = clamp(ivec3(floor(u / float(BRICK))), ivec3(0), ivec3(BRICKS_PER_SIDE - 1));
    float k = texelFetch(clip_index, ivec3(b.xy, b.z + level * BRICKS_PER_SIDE), 0).r;
    if (k < -1.5) return 1.0;
    if (k < -0.5) return 0.0;
    int i = int(k + 0.5);
    ivec3 slot = ivec3(i % pool_bricks.x, (i / pool_bricks.x) % pool_bricks.y, i / (pool_bricks.x * pool_bricks.y));
    vec3 texel = vec3(slot * (BRICK + 2)) + 1.0 + (u - vec3(b * BRICK));
    return textureLod(clip_pool, texel / vec3(textureSize(clip_pool, 0)), 0.0).r;
}

// The footprint the clipmap can give at p: `diameter`, or the cell of the finest level that holds p where
// that is wider (far from the camera the cells are coarser: the march lifts and steps by what it reads).
float clip_footprint(vec3 p, float diameter) {
    for (int l = 0; l < CLIP_LEVELS; ++l) {
        if (clip_holds(p, l)) return max(diameter, clip_size(l));
    }
    return max(diameter, clip_size(CLIP_LEVELS - 1));
}

// Opacity a cone of `diameter` sees at p: the level whose cells are that wide, between two levels
// linearly (as a mip chain); a level that does not hold p hands it to the next coarser one.
float clip_opacity(vec3 p, float diameter) {
    float level = clamp(log2(diameter / clip_cell), 0.0, float(CLIP_LEVELS - 1));
    int l0 = int(floor(level));
    float f = level - float(l0);
    while (l0 < CLIP_LEVELS && !clip_holds(p, l0)) {
        l0 += 1;
        f = 0.0;
    }
    if (l0 >= CLIP_LEVELS) return 0.0;
    float a = clip_level_opacity(p, l0);
    if (f > 0.0 && l0 + 1 < CLIP_LEVELS && clip_holds(p, l0 + 1)) a = mix(a, clip_level_opacity(p, l0 + 1), f);
    return a;
}
