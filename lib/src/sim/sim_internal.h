/*
 * Internals of the built-in animations (simulate.h): the cloth drape that
 * patterns.c dispatches to, and the scene it runs in. Tests include this to
 * check the scene; nothing here is installed.
 */
#ifndef MW_SIM_INTERNAL_H
#define MW_SIM_INTERNAL_H

#include <stdint.h>

/* The cloth scene, in metres; y is up and the ground is y = 0. */
#define MW_CLOTH_RADIUS 0.18         /* the disc of fabric, 0.36 m across */
#define MW_CLOTH_CYL_RADIUS 0.09     /* the cylinder, 0.18 m across, axis x = z = 0 */
#define MW_CLOTH_CYL_TOP 0.20        /* its top cap; it stands on the ground */
#define MW_CLOTH_RIM 0.004           /* the cap's edge is rounded with this radius */
#define MW_CLOTH_THICKNESS 0.002     /* collision margin around cylinder and ground */
#define MW_CLOTH_DROP 0.02           /* frame 0 is this far above the margin */
#define MW_CLOTH_START_Y (MW_CLOTH_CYL_TOP + MW_CLOTH_THICKNESS + MW_CLOTH_DROP)
#define MW_CLOTH_DEFAULT_RESOLUTION 441u

typedef struct mw_cloth mw_cloth;

/* resolution: approximate vertex count, 0 for the default, at most 1 << 24;
 * fps > 0. steps_per_second 0 picks the physics rate from the resolution
 * (tests may force one; it is rounded up to a multiple of 100). MW_OK,
 * MW_EINVAL, MW_ENOMEM; *out is NULL on failure. */
int mw_cloth_open(mw_cloth **out, uint32_t resolution, double fps,
                  uint32_t steps_per_second);
void mw_cloth_close(mw_cloth *c);

uint32_t mw_cloth_num_vertices(const mw_cloth *c);
uint32_t mw_cloth_num_triangles(const mw_cloth *c);
const uint32_t *mw_cloth_triangles(const mw_cloth *c);
/* The physics rate in use, steps per simulated second. */
uint32_t mw_cloth_steps_per_second(const mw_cloth *c);

/* Writes the next frame as 3 * num_vertices floats and advances. */
void mw_cloth_next_frame(mw_cloth *c, float *xyz);

#endif
