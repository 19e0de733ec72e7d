/*
 * Built-in animations: the paper's cloth drape and cheap analytic patterns.
 * The command-line tool, the tests and the GStreamer test source all take
 * their data from here, so they all see the same frames.
 */
#ifndef MESHWAVE_SIMULATE_H
#define MESHWAVE_SIMULATE_H

#include <stdint.h>

#include "meshwave/export.h"

#ifdef __cplusplus
extern "C" {
#endif

typedef enum mw_pattern {
    MW_PATTERN_CLOTH = 0, /* a 0.36 m disc of fabric draping over a 0.18 m cylinder */
    MW_PATTERN_WAVE = 1   /* a travelling sine wave over a square grid */
} mw_pattern;

/* The cloth scene, in metres: y is up, the ground is y = 0, and the
 * cylinder's axis is x = z = 0. A renderer that draws the scene (meshrender
 * grid=cylinder) takes its sizes from here. */
#define MW_CLOTH_RADIUS 0.18         /* the disc of fabric, 0.36 m across */
#define MW_CLOTH_CYL_RADIUS 0.09     /* the cylinder, 0.18 m across */
#define MW_CLOTH_CYL_TOP 0.20        /* its top cap; it stands on the ground */
#define MW_CLOTH_RIM 0.004           /* the cap's edge is rounded with this radius */
#define MW_CLOTH_THICKNESS 0.002     /* the fabric keeps this far from cylinder and ground */
#define MW_CLOTH_DROP 0.02           /* frame 0 is this far above the margin */
#define MW_CLOTH_START_Y (MW_CLOTH_CYL_TOP + MW_CLOTH_THICKNESS + MW_CLOTH_DROP)

typedef struct mw_sim mw_sim;

/*
 * Creates a generator. resolution is the approximate vertex count (cloth:
 * 441 asked by default, which the disc's grid makes 469 vertices and 864
 * triangles; 0 takes the default); it is
 * rounded to what the pattern's grid can make. Frames are produced at fps
 * (25 for the cloth when 0). Deterministic: the same arguments give the same
 * floats on the same platform. MW_EINVAL, MW_ENOMEM.
 * fps must be 0 or within [0.01, 1e6]; resolution at most 1 << 24.
 * The cloth scene is the MW_CLOTH_* constants above. Its physics rate grows
 * with the resolution, so the cost per frame grows a little faster than the
 * vertex count (about 1 ms at the default, 1.5 s at 100 k vertices).
 */
MW_API int mw_sim_open(mw_sim **out, mw_pattern pattern, uint32_t resolution, double fps);

MW_API uint32_t mw_sim_num_vertices(const mw_sim *sim);
MW_API uint32_t mw_sim_num_triangles(const mw_sim *sim);
/* 3 * num_triangles indices, owned by the generator. */
MW_API const uint32_t *mw_sim_triangles(const mw_sim *sim);

/* Writes the next frame (3 * num_vertices floats) and advances. Frame 0 is the
 * rest state. Never fails once opened. */
MW_API void mw_sim_next_frame(mw_sim *sim, float *xyz);

MW_API void mw_sim_close(mw_sim **sim);

#ifdef __cplusplus
}
#endif

#endif
