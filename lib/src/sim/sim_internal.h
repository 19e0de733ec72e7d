/*
 * Internals of the built-in animations (simulate.h): the cloth drape that
 * patterns.c dispatches to. Tests include this to check the cloth; nothing
 * here is installed.
 */
#ifndef MW_SIM_INTERNAL_H
#define MW_SIM_INTERNAL_H

#include <stdint.h>
#include <stdlib.h>

#include "meshwave/simulate.h"

/* The scene's sizes (MW_CLOTH_RADIUS, ...) are public, in simulate.h. */
#define MW_CLOTH_DEFAULT_RESOLUTION 441u

/* malloc of n elements (at least one, so that NULL means failure), NULL
 * when the size overflows. */
static inline void *mw_sim_alloc_array(size_t n, size_t size)
{
    if (n == 0)
        n = 1;
    if (n > SIZE_MAX / size)
        return NULL;
    return malloc(n * size);
}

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
