/*
 * mw_sim: the built-in animations behind one handle. The cloth drape lives
 * in cloth.c; the analytic patterns are here.
 *
 * MW_PATTERN_WAVE: a square grid 1 m across in the xz-plane whose height is a
 * travelling sine wave along x plus a slower, longer one at an angle, with
 * incommensurate periods, so the motion never repeats exactly. The slanted
 * wave's phase splits as sin(a + b) = sin a cos b + cos a sin b with a per
 * column (changes each frame) and b per row (fixed), so a frame costs two
 * sines per column and a few multiplies per vertex.
 */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "meshwave/meshwave.h"
#include "meshwave/simulate.h"
#include "sim/sim_internal.h"

#define WAVE_DEFAULT_SIDE 64u /* 4096 vertices */
#define WAVE_SIZE 1.0         /* m */
#define WAVE_A1 0.04          /* m: the travelling wave along x */
#define WAVE_L1 0.3           /* wavelength, m */
#define WAVE_C1 0.15          /* speed, m/s: a period of 2 s */
#define WAVE_A2 0.025         /* m: the slow wave, across the grid at WAVE_DIR */
#define WAVE_L2 0.83
#define WAVE_C2 0.037         /* a period of about 22.4 s */
#define WAVE_DIR 0.6          /* rad from the x axis */

#define MAX_RESOLUTION (1u << 24)
#define DEFAULT_FPS 25.0
#define MIN_FPS 0.01 /* beyond these a cloth frame would take hours, or none */
#define MAX_FPS 1e6

typedef struct wave {
    uint32_t side;
    uint64_t frame;
    double fps;
    float *x, *z;     /* per column, per row */
    double *sb, *cb;  /* per row: sin, cos of the slanted wave's row phase */
    double *s1, *sa, *ca; /* per column, this frame */
} wave;

struct mw_sim {
    mw_pattern pattern;
    uint32_t num_vertices, num_triangles;
    uint32_t *triangles; /* the wave's; the cloth owns its own */
    mw_cloth *cloth;
    wave wave;
};

static int wave_open(mw_sim *s, uint32_t resolution, double fps)
{
    wave *w = &s->wave;
    uint32_t side = WAVE_DEFAULT_SIDE;
    if (resolution) {
        side = (uint32_t)floor(sqrt((double)resolution) + 0.5);
        if (side < 2)
            side = 2;
    }
    w->side = side;
    w->fps = fps;
    s->num_vertices = side * side;
    s->num_triangles = 2 * (side - 1) * (side - 1);

    s->triangles = mw_sim_alloc_array((size_t)s->num_triangles * 3, sizeof(*s->triangles));
    w->x = mw_sim_alloc_array(side, sizeof(*w->x));
    w->z = mw_sim_alloc_array(side, sizeof(*w->z));
    w->sb = mw_sim_alloc_array(side, sizeof(*w->sb));
    w->cb = mw_sim_alloc_array(side, sizeof(*w->cb));
    w->s1 = mw_sim_alloc_array(side, sizeof(*w->s1));
    w->sa = mw_sim_alloc_array(side, sizeof(*w->sa));
    w->ca = mw_sim_alloc_array(side, sizeof(*w->ca));
    if (!s->triangles || !w->x || !w->z || !w->sb || !w->cb || !w->s1 || !w->sa || !w->ca)
        return MW_ENOMEM;

    const double pi = 3.14159265358979323846;
    const double k2 = 2.0 * pi / WAVE_L2;
    for (uint32_t i = 0; i < side; i++) {
        const double u = -0.5 * WAVE_SIZE + WAVE_SIZE * i / (side - 1);
        w->x[i] = (float)u;
        w->z[i] = (float)u;
        w->sb[i] = sin(k2 * sin(WAVE_DIR) * u);
        w->cb[i] = cos(k2 * sin(WAVE_DIR) * u);
    }

    /* Vertex r * side + c sits at (x[c], y, z[r]); both triangles of a cell
     * are counter-clockwise seen from above (+y). */
    uint32_t *t = s->triangles;
    for (uint32_t r = 0; r + 1 < side; r++) {
        for (uint32_t c = 0; c + 1 < side; c++) {
            const uint32_t v00 = r * side + c, v01 = v00 + 1;
            const uint32_t v10 = v00 + side, v11 = v10 + 1;
            *t++ = v00;
            *t++ = v10;
            *t++ = v01;
            *t++ = v01;
            *t++ = v10;
            *t++ = v11;
        }
    }
    return MW_OK;
}

static void wave_close(wave *w)
{
    free(w->x);
    free(w->z);
    free(w->sb);
    free(w->cb);
    free(w->s1);
    free(w->sa);
    free(w->ca);
}

static void wave_next_frame(wave *w, float *xyz)
{
    const double pi = 3.14159265358979323846;
    const double t = (double)w->frame / w->fps;
    const double k1 = 2.0 * pi / WAVE_L1, k2 = 2.0 * pi / WAVE_L2;
    const uint32_t side = w->side;

    for (uint32_t c = 0; c < side; c++) {
        const double u = w->x[c];
        const double a = k2 * (cos(WAVE_DIR) * u - WAVE_C2 * t);
        w->s1[c] = WAVE_A1 * sin(k1 * (u - WAVE_C1 * t));
        w->sa[c] = WAVE_A2 * sin(a);
        w->ca[c] = WAVE_A2 * cos(a);
    }
    for (uint32_t r = 0; r < side; r++) {
        const double sb = w->sb[r], cb = w->cb[r];
        const float z = w->z[r];
        float *p = xyz + (size_t)r * side * 3;
        for (uint32_t c = 0; c < side; c++) {
            p[3 * c + 0] = w->x[c];
            p[3 * c + 1] = (float)(w->s1[c] + w->sa[c] * cb + w->ca[c] * sb);
            p[3 * c + 2] = z;
        }
    }
    w->frame++;
}

int mw_sim_open(mw_sim **out, mw_pattern pattern, uint32_t resolution, double fps)
{
    if (!out)
        return MW_EINVAL;
    *out = NULL;
    if (resolution > MAX_RESOLUTION)
        return MW_EINVAL;
    if (fps == 0.0)
        fps = DEFAULT_FPS;
    if (!(fps >= MIN_FPS && fps <= MAX_FPS))
        return MW_EINVAL;
    if (pattern != MW_PATTERN_CLOTH && pattern != MW_PATTERN_WAVE)
        return MW_EINVAL;

    mw_sim *s = calloc(1, sizeof(*s));
    if (!s)
        return MW_ENOMEM;
    s->pattern = pattern;
    int ret;
    if (pattern == MW_PATTERN_CLOTH) {
        ret = mw_cloth_open(&s->cloth, resolution, fps, 0);
        if (ret == MW_OK) {
            s->num_vertices = mw_cloth_num_vertices(s->cloth);
            s->num_triangles = mw_cloth_num_triangles(s->cloth);
        }
    } else {
        ret = wave_open(s, resolution, fps);
    }
    if (ret != MW_OK) {
        mw_sim_close(&s);
        return ret;
    }
    *out = s;
    return MW_OK;
}

uint32_t mw_sim_num_vertices(const mw_sim *sim)
{
    return sim ? sim->num_vertices : 0;
}

uint32_t mw_sim_num_triangles(const mw_sim *sim)
{
    return sim ? sim->num_triangles : 0;
}

const uint32_t *mw_sim_triangles(const mw_sim *sim)
{
    if (!sim)
        return NULL;
    return sim->cloth ? mw_cloth_triangles(sim->cloth) : sim->triangles;
}

void mw_sim_next_frame(mw_sim *sim, float *xyz)
{
    if (!sim || !xyz)
        return;
    if (sim->cloth)
        mw_cloth_next_frame(sim->cloth, xyz);
    else
        wave_next_frame(&sim->wave, xyz);
}

void mw_sim_close(mw_sim **sim)
{
    if (!sim || !*sim)
        return;
    mw_sim *s = *sim;
    mw_cloth_close(s->cloth);
    wave_close(&s->wave);
    free(s->triangles);
    free(s);
    *sim = NULL;
}
