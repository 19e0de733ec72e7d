#include "decode/synth.h"

#include <stdlib.h>
#include <string.h>

#include "decode/segments.h"

/* For the F frames t .. t + F - 1 (segment-relative): out[f] = base + the
 * pre-filtered sample of frame t + f from the nodes held (3V values in
 * traversal order, out[f] at f * stride; base NULL for zero), block by
 * block (out has room for whole blocks). Each frame's terms are added in
 * the same order for every value, so a sum does not depend on which
 * blocks exist or on F. */
static void add_samples(const mw_decoder *d, const dseg *g, uint32_t t, uint32_t F,
                        const float *base, float *out, size_t stride)
{
    const mw_layout *L = g->L;
    for (uint32_t b = 0; b < d->nblocks; b++) {
        size_t off = (size_t)b * BLOCK_VALUES;
        size_t cnt = d->nch - off < BLOCK_VALUES ? d->nch - off : BLOCK_VALUES;
        for (uint32_t f = 0; f < F; f++) {
            float *o = out + f * stride + off;
            /* A whole block of the key is added with the first term; the
             * key has no room past its last value, so a partial last block
             * (and a zero base) is copied first instead. */
            const float *first = base && cnt == BLOCK_VALUES ? base + off : NULL;
            if (!first) {
                if (base)
                    memcpy(o, base + off, cnt * sizeof(float));
                else
                    memset(o, 0, cnt * sizeof(float));
            }
            for (uint32_t k = L->frame_start[t + f]; k < L->frame_start[t + f + 1]; k++) {
                float **blocks = g->coef[L->terms[k].node];
                if (blocks && blocks[b]) {
                    d->dsp.madd_block(o, first, blocks[b], L->terms[k].weight);
                    first = NULL;
                }
            }
            if (first)
                memcpy(o, first, cnt * sizeof(float));
        }
    }
}

static void add_sample(const mw_decoder *d, const dseg *g, uint32_t t, const float *base,
                       float *out)
{
    add_samples(d, g, t, 1, base, out, 0);
}

/* Integrates one sample into (p, v) for the segment's pre-filter. */
static void integrate(const mw_decoder *d, double *p, double *v, const float *x)
{
    if (d->h.prefilter == MW_PREFILTER_VELOCITY)
        d->dsp.integrate1(p, x, d->nch);
    else
        d->dsp.integrate2(p, v, x, d->nch);
}

const float *mw_dec_synth_frame(mw_decoder *d, dseg *g, uint32_t t)
{
    size_t nch = d->nch;
    if (d->h.prefilter == MW_PREFILTER_POSITION) {
        size_t stride = (size_t)d->nblocks * BLOCK_VALUES;
        uint64_t abs = g->start + t;
        if (d->batch_count && abs >= d->batch_first && abs < d->batch_first + d->batch_count)
            return d->batch + (abs - d->batch_first) * stride;
        uint32_t complete = mw_dec_segment_complete(g);
        if (t >= complete) {
            add_sample(d, g, t, g->key, d->frame);
            return d->frame;
        }
        /* Complete frames never change: sum a batch of them ahead. */
        uint32_t F = complete - t < d->batch_frames ? complete - t : d->batch_frames;
        add_samples(d, g, t, F, g->key, d->batch, stride);
        d->batch_first = abs;
        d->batch_count = F;
        return d->batch;
    }
    if (!g->acc_p) {
        g->acc_p = malloc(nch * sizeof(double));
        g->acc_v = calloc(nch, sizeof(double));
        if (!g->acc_p || !g->acc_v)
            return NULL;
        for (size_t i = 0; i < nch; i++)
            g->acc_p[i] = g->key[i];
    }
    /* Advance the exact running sum over frames that are complete. */
    uint32_t complete = mw_dec_segment_complete(g);
    while (g->acc_pos <= t && g->acc_pos < complete) {
        add_sample(d, g, g->acc_pos, NULL, d->frame);
        integrate(d, g->acc_p, g->acc_v, d->frame);
        g->acc_pos++;
    }
    const double *p = g->acc_p;
    if (g->acc_pos <= t) {
        /* Best effort beyond the complete frames. */
        memcpy(d->tmp_p, g->acc_p, nch * sizeof(double));
        memcpy(d->tmp_v, g->acc_v, nch * sizeof(double));
        for (uint32_t k = g->acc_pos; k <= t; k++) {
            add_sample(d, g, k, NULL, d->frame);
            integrate(d, d->tmp_p, d->tmp_v, d->frame);
        }
        p = d->tmp_p;
    }
    for (size_t i = 0; i < nch; i++)
        d->frame[i] = (float)p[i];
    return d->frame;
}
