/*
 * Error metrics as ../shared/data/README.md defines them, with A the
 * reference and B the test animation, both V vertices over F frames:
 *   KG        = 100 * ||A - B||_F / ||A - E(A)||_F, where E(A) puts every
 *               vertex of frame f at the reference's centroid of frame f;
 *   RMSE/diag = sqrt(sum |a - b|^2 / (V F)) / diag;
 *   max/diag  = max |a - b| / diag;
 * diag being the diagonal of the reference's bounding box over all frames.
 *
 * Every term is a sum over frames (or a min/max), so one accumulator serves
 * both the whole-animation call and the frame-by-frame one: squared errors
 * and the largest error are kept in absolute units, and the diagonal, known
 * only at the end, divides them then. Sums are double with Kahan
 * compensation across frames.
 *
 * When a denominator is 0 (a single point, or a reference that never
 * spreads), the ratio is 0 if the error is 0 and +infinity otherwise.
 */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "meshwave/meshio.h"
#include "meshwave/meshwave.h"

typedef struct ksum {
    double s, c;
} ksum;

static void ksum_add(ksum *k, double x)
{
    double y = x - k->c;
    double t = k->s + y;
    k->c = (t - k->s) - y;
    k->s = t;
}

struct mw_metrics_acc {
    uint32_t num_vertices;
    uint64_t frames;
    ksum err2;    /* sum |a - b|^2 */
    ksum spread2; /* sum |a - centroid_f(A)|^2 */
    double max_err2;
    double lo[3], hi[3];
};

static void acc_init(mw_metrics_acc *acc, uint32_t num_vertices)
{
    memset(acc, 0, sizeof *acc);
    acc->num_vertices = num_vertices;
    for (int k = 0; k < 3; k++) {
        acc->lo[k] = INFINITY;
        acc->hi[k] = -INFINITY;
    }
}

static void acc_frame(mw_metrics_acc *acc, const float *ref, const float *test)
{
    uint32_t n = acc->num_vertices;
    double c[3] = {0, 0, 0};
    for (uint32_t v = 0; v < n; v++)
        for (int k = 0; k < 3; k++) {
            double x = ref[(size_t)v * 3 + k];
            c[k] += x;
            if (x < acc->lo[k])
                acc->lo[k] = x;
            if (x > acc->hi[k])
                acc->hi[k] = x;
        }
    for (int k = 0; k < 3; k++)
        c[k] /= n;
    double err2 = 0, spread2 = 0, max_err2 = acc->max_err2;
    for (uint32_t v = 0; v < n; v++) {
        double e2 = 0, s2 = 0;
        for (int k = 0; k < 3; k++) {
            double a = ref[(size_t)v * 3 + k];
            double d = a - (double)test[(size_t)v * 3 + k];
            double s = a - c[k];
            e2 += d * d;
            s2 += s * s;
        }
        err2 += e2;
        spread2 += s2;
        if (e2 > max_err2)
            max_err2 = e2;
    }
    ksum_add(&acc->err2, err2);
    ksum_add(&acc->spread2, spread2);
    acc->max_err2 = max_err2;
    acc->frames++;
}

static double ratio(double num, double den)
{
    if (num == 0)
        return 0;
    return den > 0 ? num / den : INFINITY;
}

static void acc_result(const mw_metrics_acc *acc, mw_metrics *m)
{
    memset(m, 0, sizeof *m);
    m->vertices = acc->num_vertices;
    m->frames = acc->frames > UINT32_MAX ? UINT32_MAX : (uint32_t)acc->frames;
    if (acc->frames == 0)
        return;
    double d2 = 0;
    for (int k = 0; k < 3; k++) {
        double e = acc->hi[k] - acc->lo[k];
        d2 += e * e;
    }
    m->diag = sqrt(d2);
    double err = sqrt(acc->err2.s);
    double count = (double)acc->num_vertices * (double)acc->frames;
    m->kg = 100.0 * ratio(err, sqrt(acc->spread2.s));
    m->rmse_diag = ratio(sqrt(acc->err2.s / count), m->diag);
    m->max_diag = ratio(sqrt(acc->max_err2), m->diag);
}

int mw_metrics_compute(const mw_anim *reference, const mw_anim *test, mw_metrics *m)
{
    if (!reference || !test || !m || !reference->positions || !test->positions ||
        reference->num_vertices == 0 || reference->num_frames == 0 ||
        reference->num_vertices != test->num_vertices ||
        reference->num_frames != test->num_frames)
        return MW_EINVAL;
    mw_metrics_acc acc;
    acc_init(&acc, reference->num_vertices);
    size_t per_frame = (size_t)reference->num_vertices * 3;
    for (uint32_t f = 0; f < reference->num_frames; f++)
        acc_frame(&acc, reference->positions + f * per_frame, test->positions + f * per_frame);
    acc_result(&acc, m);
    return MW_OK;
}

int mw_metrics_acc_open(mw_metrics_acc **acc, uint32_t num_vertices)
{
    if (!acc)
        return MW_EINVAL;
    *acc = NULL;
    if (num_vertices == 0)
        return MW_EINVAL;
    mw_metrics_acc *a = malloc(sizeof *a);
    if (!a)
        return MW_ENOMEM;
    acc_init(a, num_vertices);
    *acc = a;
    return MW_OK;
}

void mw_metrics_acc_add_frame(mw_metrics_acc *acc, const float *reference, const float *test)
{
    if (!acc || !reference || !test)
        return;
    acc_frame(acc, reference, test);
}

void mw_metrics_acc_result(const mw_metrics_acc *acc, mw_metrics *m)
{
    if (!m)
        return;
    if (!acc) {
        memset(m, 0, sizeof *m);
        return;
    }
    acc_result(acc, m);
}

void mw_metrics_acc_close(mw_metrics_acc **acc)
{
    if (!acc)
        return;
    free(*acc);
    *acc = NULL;
}

double mw_bpfv(uint64_t bytes, uint32_t num_vertices, uint64_t num_frames)
{
    if (num_vertices == 0 || num_frames == 0)
        return 0;
    return (double)bytes * 8.0 / ((double)num_vertices * (double)num_frames);
}
