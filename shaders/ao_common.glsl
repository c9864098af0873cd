// What the screen-space ambient-occlusion programs (SSAO, HBAO, GTAO and
// their blur) share: the G-buffer in view space, projection to pixels, and
// the per-pixel noise tile.
//
// The G-buffer holds world positions (w = coverage) and world normals facing
// the eye (w = linear view depth); the techniques work in view space (the
// camera at the origin looking down -z, OpenGL's convention). Pixels are
// GL window coordinates (origin bottom-left), as texelFetch addresses them.

#ifndef NOISE_SIZE
#define NOISE_SIZE 4              // the noise tile is NOISE_SIZE x NOISE_SIZE pixels
#endif
#ifndef MAX_RADIUS_FRACTION
#define MAX_RADIUS_FRACTION 0.25  // the kernel's screen radius is clamped to this fraction of the height
#endif
#ifndef LAYERS
#define LAYERS 1                  // solids along each view ray: 1 the G-buffer alone; more, depth-peeled behind it
#endif

uniform sampler2D positions;      // G-buffer: xyz world position, w coverage
uniform sampler2D normals;        // G-buffer: xyz unit normal toward the eye, w linear depth
uniform sampler2D noise;          // NOISE_SIZE^2 tile: r rotation, g jitter, both fractions in [0, 1)
uniform mat4 view;
uniform mat4 projection;
uniform vec2 viewport;            // W, H in pixels
uniform float radius;             // AO radius r, world units
uniform float pixels_per_unit;    // H / (2 tan(fov/2)): a length L at depth z spans L * pixels_per_unit / z pixels

#if LAYERS > 1
// Multi-layer AO (Bavoil & Sainz 2009): the surfaces behind the G-buffer's,
// depth-peeled (hybrid.raster.depth_peeling). Surface s = 1 .. PEELED at a
// pixel: odd s the back of the solid whose front is surface s - 1 (0 the
// G-buffer's), even s the front of the next solid. The last solid's back is
// not peeled.
#define PEELED (2 * LAYERS - 2)
uniform sampler2DArray layer_positions;  // array layer s - 1: xyz world position, w coverage
uniform sampler2DArray layer_normals;    // array layer s - 1: xyz unit normal toward the eye, w linear depth

// Surface s exists at a pixel that holds a surface (where the G-buffer's does not, no peeled one does).
bool layer_covered(ivec2 pixel, int s) {
    return texelFetch(layer_positions, ivec3(pixel, s - 1), 0).w > 0.5;
}

vec3 layer_view_position(ivec2 pixel, int s) {
    return (view * vec4(texelFetch(layer_positions, ivec3(pixel, s - 1), 0).xyz, 1.0)).xyz;
}

vec3 layer_view_normal(ivec2 pixel, int s) {
    return normalize(mat3(view) * texelFetch(layer_normals, ivec3(pixel, s - 1), 0).xyz);
}

float layer_depth(ivec2 pixel, int s) {
    return texelFetch(layer_normals, ivec3(pixel, s - 1), 0).w;
}
#endif

bool inside(ivec2 pixel) {
    return all(greaterThanEqual(pixel, ivec2(0))) && all(lessThan(pixel, ivec2(viewport)));
}

// A pixel on screen that holds a surface.
bool covered(ivec2 pixel) {
    return inside(pixel) && texelFetch(positions, pixel, 0).w > 0.5;
}

vec3 view_position(ivec2 pixel) {
    return (view * vec4(texelFetch(positions, pixel, 0).xyz, 1.0)).xyz;
}

vec3 view_normal(ivec2 pixel) {
    return normalize(mat3(view) * texelFetch(normals, pixel, 0).xyz);
}

float linear_depth(ivec2 pixel) {
    return texelFetch(normals, pixel, 0).w;
}

// Window coordinates (in pixels) of a view-space point in front of the camera.
vec2 project(vec3 view_point) {
    vec4 clip = projection * vec4(view_point, 1.0);
    return (clip.xy / clip.w * 0.5 + 0.5) * viewport;
}

// The kernel radius r in pixels at linear depth z, clamped.
float screen_radius(float depth) {
    return min(radius * pixels_per_unit / depth, MAX_RADIUS_FRACTION * viewport.y);
}

// The kernel radius of a horizon search at this pixel, in pixels: 0 for sky,
// and below 1 where the kernel falls within the pixel (nothing to sample).
float horizon_radius(ivec2 pixel) {
    return covered(pixel) ? screen_radius(linear_depth(pixel)) : 0.0;
}

// (rotation, jitter) of this pixel: one of the NOISE_SIZE^2 strata of the tile.
vec2 pixel_noise(ivec2 pixel) {
    return texelFetch(noise, pixel % NOISE_SIZE, 0).rg;
}

// A screen direction rotated by `turns` of a full circle.
vec2 direction(float turns) {
    float angle = 2.0 * PI * turns;
    return vec2(cos(angle), sin(angle));
}

// Where the view ray through the centre of pixel `at` meets the plane of
// normal n through p; false where it does not meet it in front of the camera.
// Horizon methods compare a depth sample with this point, the sample the
// plane itself would give there, so that a plane never occludes itself
// although a sample's pixel lies off the exact screen line.
bool tangent_plane_point(vec3 p, vec3 n, ivec2 at, out vec3 point) {
    vec2 ndc = (vec2(at) + 0.5) / viewport * 2.0 - 1.0;
    vec3 ray = vec3(ndc.x / projection[0][0], ndc.y / projection[1][1], -1.0);
    float facing = dot(n, ray);
    point = facing < 0.0 ? ray * (dot(n, p) / facing) : p;
    return facing < 0.0;
}
