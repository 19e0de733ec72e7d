/*
 * Rate control: the base step at which a segment meets its error (an
 * estimate on a sample, bisected, then checked exactly by synthesising the
 * error as the decoder would), or its bit rate (bisected on the real coded
 * size), or the paper profile's threshold and step.
 */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "encode/encoder_internal.h"

/* The rate search estimates the error on at most this many coefficients,
 * and checks it exactly within this many multiply-adds. */
#define RATE_SAMPLE 1000000
#define EXACT_BUDGET 6e7

/* Values sample_row_sse quantises at a time: a constant trip count lets
 * the compiler vectorise it. */
#define SSE_RUN 32

/* The squared rounding errors of a node's ns sampled coefficients at step. */
double mw_enc_sample_row_sse(const float *row, size_t ns, double step, double threshold)
{
    double s = 0;
    size_t c = 0;
    for (; c + SSE_RUN <= ns; c += SSE_RUN) {
        double e2[SSE_RUN];
        for (int k = 0; k < SSE_RUN; k++) {
            double v = row[c + k], err = v - mw_enc_quantize_value(v, step, threshold) * step;
            e2[k] = err * err;
        }
        for (int k = 0; k < SSE_RUN; k++) /* in order: the sum of one at a time */
            s += e2[k];
    }
    for (; c < ns; c++) {
        double v = row[c], err = v - mw_enc_quantize_value(v, step, threshold) * step;
        s += err * err;
    }
    return s;
}

/* Estimated squared position error summed over the sampled coefficients
 * (ns of every node, node after node), weighted by each node's energy in
 * position space; cross terms between nodes are ignored (they average out
 * for independent rounding errors). */
static double estimate_sse(const mw_segenc *sc, const float *sample, size_t ns, double base,
                           double threshold)
{
    double sse = 0;
    const mw_layout *L = &sc->layout;
    for (uint32_t i = 0; i < L->count; i++)
        sse += mw_enc_sample_row_sse(sample + (size_t)i * ns, ns, mw_enc_node_step(sc, base, i), threshold) *
               (L->norm[i] * L->norm[i]);
    return sse;
}

/* Sampled channels exact_rmse synthesises together: the frame sums run
 * across them with a constant trip count, so they vectorise. */
#define EXACT_BLOCK 8

/* Squared position error summed over the frames of nb <= EXACT_BLOCK
 * channels whose coefficients are off by err (count x EXACT_BLOCK, node by
 * node), through the inverse pre-filter; sq is scratch of n x EXACT_BLOCK.
 * The squares are added channel by channel, frame by frame. */
static double block_sse(const mw_segenc *sc, const double *err, size_t nb, double *sq)
{
    const mw_layout *L = &sc->layout;
    uint32_t n = L->n;
    double p[EXACT_BLOCK] = {0}, vel[EXACT_BLOCK] = {0}, sse = 0;
    for (uint32_t t = 0; t < n; t++) {
        double x[EXACT_BLOCK] = {0};
        for (uint32_t k = L->frame_start[t]; k < L->frame_start[t + 1]; k++) {
            const double *er = err + (size_t)L->terms[k].node * EXACT_BLOCK;
            double w = L->terms[k].weight;
            for (int b = 0; b < EXACT_BLOCK; b++)
                x[b] += w * er[b];
        }
        if (sc->s.prefilter == MW_PREFILTER_POSITION)
            for (int b = 0; b < EXACT_BLOCK; b++)
                p[b] = x[b];
        else if (sc->s.prefilter == MW_PREFILTER_VELOCITY)
            for (int b = 0; b < EXACT_BLOCK; b++)
                p[b] += x[b];
        else
            for (int b = 0; b < EXACT_BLOCK; b++)
                p[b] += (vel[b] += x[b]);
        for (int b = 0; b < EXACT_BLOCK; b++)
            sq[(size_t)b * n + t] = p[b] * p[b];
    }
    for (size_t b = 0; b < nb; b++)
        for (uint32_t t = 0; t < n; t++)
            sse += sq[b * n + t];
    return sse;
}

/* Channels sampled by the exact checks: every stride-th, within the budget;
 * no more than a few million coefficients kept for the predictive passes. */
size_t mw_enc_exact_stride(const mw_segenc *sc, size_t max_values)
{
    const mw_layout *L = &sc->layout;
    double per_channel = (double)L->count + (double)L->frame_start[L->n];
    size_t want_channels = (size_t)(EXACT_BUDGET / per_channel) + 1;
    if (max_values && L->count && want_channels > max_values / L->count)
        want_channels = max_values / L->count + 1;
    size_t stride = sc->nch > want_channels ? (sc->nch + want_channels - 1) / want_channels : 1;
    if (stride > 1 && stride % 3 == 0)
        stride++;
    return stride;
}

/* Fills err (count x EXACT_BLOCK, node by node) with the coefficient errors
 * of sampled channels k0 .. k0 + nb - 1, zeros past nb. */
typedef void (*error_fill)(const mw_segenc *sc, const void *ctx, size_t k0, size_t nb,
                           double *err);

/* The RMS vertex error of ns sampled channels, EXACT_BLOCK at a time
 * through block_sse, scaled to the nch channels of nvr vertices they stand
 * for. INFINITY when out of memory. */
static double sampled_rmse(const mw_segenc *sc, size_t ns, size_t nch, uint32_t nvr,
                           error_fill fill, const void *ctx)
{
    const mw_layout *L = &sc->layout;
    double *err = malloc(((size_t)L->count + 1) * EXACT_BLOCK * sizeof(*err));
    double *sq = malloc((size_t)L->n * EXACT_BLOCK * sizeof(*sq));
    if (!err || !sq) {
        free(err);
        free(sq);
        return INFINITY;
    }
    double sse = 0;
    for (size_t k0 = 0; k0 < ns; k0 += EXACT_BLOCK) {
        size_t nb = ns - k0 < EXACT_BLOCK ? ns - k0 : EXACT_BLOCK;
        fill(sc, ctx, k0, nb, err);
        sse += block_sse(sc, err, nb, sq);
    }
    free(err);
    free(sq);
    /* Scale the sample to all the channels, then per vertex and frame. */
    double total = sse * (double)nch / (double)ns;
    return sqrt(total / ((double)nvr * L->n));
}

typedef struct rounding_ctx {
    size_t stride;
    double base, threshold;
} rounding_ctx;

/* The rounding errors of every stride-th channel of the rows, quantised
 * with base. */
static void fill_rounding(const mw_segenc *sc, const void *ctx, size_t k0, size_t nb, double *err)
{
    const rounding_ctx *x = ctx;
    const mw_layout *L = &sc->layout;
    for (uint32_t i = 0; i < L->count; i++) {
        const float *row = sc->buf + (size_t)i * sc->nch + k0 * x->stride;
        double step = mw_enc_node_step(sc, x->base, i), *er = err + (size_t)i * EXACT_BLOCK;
        for (size_t b = 0; b < nb; b++) {
            double v = row[b * x->stride];
            er[b] = v - mw_enc_quantize_value(v, step, x->threshold) * step;
        }
        for (size_t b = nb; b < EXACT_BLOCK; b++)
            er[b] = 0;
    }
}

/* The exact RMS vertex error that quantising with base would give, on a
 * sample of the channels: each channel's error signal is synthesised frame
 * by frame from its coefficients' rounding errors, through the inverse
 * pre-filter, as the decoder would. Channels go EXACT_BLOCK at a time, and
 * the squares are summed channel by channel, frame by frame, as if one at
 * a time. */
double mw_enc_exact_rmse(const mw_segenc *sc, double base, double threshold)
{
    /* All channels when that is cheap, else a sample within a fixed budget. */
    rounding_ctx x = {mw_enc_exact_stride(sc, 0), base, threshold};
    size_t sampled = (sc->nch + x.stride - 1) / x.stride;
    return sampled_rmse(sc, sampled, sc->nch, sc->topo->nv, fill_rounding, &x);
}

typedef struct kept_ctx {
    const float *errs; /* count x ns */
    size_t ns;
} kept_ctx;

/* Errors kept by predictive_pass, ns of every node. */
static void fill_kept(const mw_segenc *sc, const void *ctx, size_t k0, size_t nb, double *err)
{
    const kept_ctx *x = ctx;
    for (uint32_t i = 0; i < sc->layout.count; i++)
        for (size_t b = 0; b < EXACT_BLOCK; b++)
            err[(size_t)i * EXACT_BLOCK + b] = b < nb ? x->errs[(size_t)i * x->ns + k0 + b] : 0;
}

double mw_enc_kept_rmse(const mw_segenc *sc, const float *errs, size_t ns, size_t nch,
                        uint32_t nvr)
{
    kept_ctx x = {errs, ns};
    return sampled_rmse(sc, ns, nch, nvr, fill_kept, &x);
}

void mw_enc_choose_quantiser(mw_segenc *sc, double *base, double *threshold)
{
    const mw_layout *L = &sc->layout;
    size_t total = (size_t)L->count * sc->nch;
    double diag = sc->seg.diag;
    *threshold = 0.0;
    if (sc->s.profile == MW_PROFILE_PAPER) {
        if (sc->s.tolerance >= 0)
            *threshold = sc->s.tolerance;
        else if (sc->s.keep > 0 && sc->s.keep < 1)
            *threshold = mw_keep_threshold(sc->buf, total, sc->s.keep);
        if (sc->s.step > 0)
            *base = sc->s.step;
        else
            *base = *threshold > 0 ? *threshold / 2 : diag * 1e-5;
        return;
    }
    if (sc->s.bpfv > 0) {
        /* Bisect the step on the real coded size. */
        double target = sc->s.bpfv * sc->topo->nv * L->n / 8.0;
        double lo = diag * 1e-9, hi = diag;
        for (int it = 0; it < 24; it++) {
            double mid = sqrt(lo * hi);
            int64_t bytes = mw_enc_packetize(sc, mid, 0.0, 1);
            if (bytes < 0) break;
            if ((double)bytes > target) lo = mid; else hi = mid;
        }
        *base = hi;
        return;
    }
    /* Bisect the step on the estimated RMS error / diagonal. */
    /* A stride that is not a multiple of 3 samples every axis alike. */
    size_t cstride = total > RATE_SAMPLE ? (total + RATE_SAMPLE - 1) / RATE_SAMPLE : 1;
    if (cstride > 1 && cstride % 3 == 0)
        cstride++;
    double want = sc->seg.target;
    double lo = want * 0.5, hi = want * 4096;
    /* The sample, gathered once: the bisection reads it 30 times. */
    size_t ns = (sc->nch + cstride - 1) / cstride, cnt = ns * L->count;
    float *sample = malloc((cnt ? cnt : 1) * sizeof(*sample));
    if (!sample) {
        sc->error = 1;
        *base = hi;
        return;
    }
    for (uint32_t i = 0; i < L->count; i++)
        for (size_t j = 0; j < ns; j++)
            sample[(size_t)i * ns + j] = sc->buf[(size_t)i * sc->nch + j * cstride];
    for (int it = 0; it < 30; it++) {
        double mid = sqrt(lo * hi);
        double sse = estimate_sse(sc, sample, ns, mid, 0.0);
        /* sse sums squared coordinate errors over the sample; one vertex
         * has three coordinates and the segment n frames. */
        double frac = cnt ? (double)cnt / (double)total : 1;
        double mse_vertex = sse / frac / ((double)sc->topo->nv * L->n);
        if (sqrt(mse_vertex) > want) hi = mid; else lo = mid;
    }
    int adapted = 0;
    if (!sc->s.uniform_steps && sc->s.order == MW_ORDER_TIME)
        mw_enc_allocate_steps(sc, lo, sample, ns, &adapted);
    free(sample);
    /* The estimate ignores cross terms between overlapping basis functions;
     * check the real error and step down until the target holds (and, for
     * steps that vary, whose estimate was only near, up while well under). */
    for (int it = 0; it < 12; it++) {
        /* A hair under the target: the decoder sums in float. */
        double r = mw_enc_exact_rmse(sc, lo, 0.0);
        if (r <= want * 0.999 && (!adapted || r >= want * 0.97 || it == 11))
            break;
        lo *= (r > want * 0.999 ? 0.98 : 0.99) * want / r;
    }
    *base = lo;
    if (sc->s.effort >= 1)
        mw_enc_predictive_quantiser(sc, base, want);
}
