#version 330
// Voxel cone-traced AO (Crassin et al. 2011): CONES cones over the hemisphere
// of the normal, each marching through the opacity pyramid with a footprint
// that widens with distance (diameter 2 t tan(aperture)), accumulating
// opacity front to back (a += (1 - a) * sample) until the AO radius, each
// sample lifted off the surface by its whole footprint (trilinear filtering of
// a mip level reaches a texel, the footprint, either side of the sample). The
// cone directions are a fixed cosine-distributed set turned per pixel by the
// noise tile, so AO = 1 - the mean of the cones' opacities estimates the
// cosine-weighted AO within the radius. With CLIPMAP 1 the opacity comes from
// the sparse clipmap around the camera (clipmap.glsl) instead of the dense
// pyramid, the march the same with the clipmap's finest cell as its cell.
#include "common.glsl"
#include "fullscreen.glsl"

#if defined FRAGMENT_SHADER
#include "ao_common.glsl"
#include "scene_volume.glsl"
#include "clipmap.glsl"
#ifndef CLIPMAP
#define CLIPMAP 0
#endif
#ifndef STEP_CORRECTION
#define STEP_CORRECTION 0
#endif
#if CLIPMAP
#define FINEST_CELL clip_cell
#define CONE_OPACITY clip_opacity
#else
#define FINEST_CELL cell_size
#define CONE_OPACITY cone_opacity
#endif
#ifndef CONES
#define CONES 6
#endif
uniform vec3 cone_directions[CONES];  // tangent space, z along the normal
uniform float aperture;              // tan of each cone's half angle
uniform float lift;                  // each sample lifted off the surface by a finest cell and `lift` footprints
out float ao;

void main() {
    ivec2 pixel = ivec2(gl_FragCoord.xy);
    if (!covered(pixel)) {
        ao = 1.0;
        return;
    }
    vec3 p = texelFetch(positions, pixel, 0).xyz;
    vec3 n = texelFetch(normals, pixel, 0).xyz;
    vec3 helper = abs(n.y) < 0.99 ? vec3(0.0, 1.0, 0.0) : vec3(1.0, 0.0, 0.0);
    float turn = 2.0 * PI * pixel_noise(pixel).x;
    vec3 t0 = normalize(cross(helper, n));
    vec3 b0 = cross(n, t0);
    vec3 t = cos(turn) * t0 + sin(turn) * b0;
    vec3 b = cross(n, t);
    float hidden = 0.0;
    for (int c = 0; c < CONES; ++c) {
        vec3 d = normalize(t * cone_directions[c].x + b * cone_directions[c].y + n * cone_directions[c].z);
        float alpha = 0.0;
        float along = FINEST_CELL;  // start a cell out: a surface is not its own occluder
        while (along < radius && alpha < 0.99) {
            float diameter = max(2.0 * along * aperture, FINEST_CELL);
#if CLIPMAP
            diameter = clip_footprint(p + d * along, diameter);
#endif
            // lifted off the surface by the footprint, the reach of the level's trilinear filter: a wide sample must
            // not see the surface it starts on (lifted by half, self-occlusion grew as the cells shrank: error 0.087 at 48, 0.116 at 96)
#if STEP_CORRECTION
            // a sample of a footprint's opacity stands for half a footprint of the cone: its opacity over that length
            // (1 - (1 - a)^(step / footprint), Crassin et al. 2011), so an occluder two overlapping steps sample counts once
            float sampled = CONE_OPACITY(p + n * (FINEST_CELL + lift * diameter) + d * along, diameter);
            alpha += (1.0 - alpha) * (1.0 - sqrt(max(1.0 - sampled, 0.0)));
#else
            alpha += (1.0 - alpha) * CONE_OPACITY(p + n * (FINEST_CELL + lift * diameter) + d * along, diameter);
#endif
            along += 0.5 * diameter;
        }
        hidden += alpha;
    }
    ao = 1.0 - hidden / float(CONES);
}
#endif
