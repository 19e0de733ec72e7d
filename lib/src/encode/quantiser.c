/*
 * The encoder's quantisers: the step of each node (the base, times its
 * class along time, over its norm), rounding to nearest, and the predictive
 * quantiser of effort 1, which rounds around the coder's own prediction.
 */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "encode/encoder_internal.h"

/* The predictive quantiser keeps the errors of at most this many, and
 * searches its step on the first quarter of the vertices when that is at
 * least this many. */
#define PREDICTIVE_SAMPLE 4000000
#define PREDICTIVE_SEARCH_VERTICES 16384

static double class_multiplier(unsigned k)
{
    return exp2(((int)k - STEP_UNIT) * 0.5);
}

/* The step of a node's packet: the base times its class's multiplier. */
double mw_enc_packet_step(const mw_segenc *sc, double base, uint32_t node)
{
    return sc->s.profile == MW_PROFILE_PAPER ? base : base * class_multiplier(sc->step_class[node]);
}

double mw_enc_node_step(const mw_segenc *sc, double base, uint32_t node)
{
    return sc->s.profile == MW_PROFILE_PAPER ? base
                                            : mw_node_step(mw_enc_packet_step(sc, base, node), sc->layout.norm[node]);
}

/* Quantises the segment's rows in place, each value into the int32_t that
 * takes its float's room, and notes which rows are nonzero. */
void mw_enc_quantize_segment(mw_segenc *sc, double base, double threshold)
{
    for (uint32_t i = 0; i < sc->layout.count; i++) {
        double step = mw_enc_node_step(sc, base, i);
        const float *row = sc->buf + (size_t)i * sc->nch;
        int32_t *q = (int32_t *)sc->buf + (size_t)i * sc->nch;
        int32_t any = 0;
        for (size_t c = 0; c < sc->nch; c++) {
            q[c] = mw_enc_quantize_value(row[c], step, threshold);
            any |= q[c];
        }
        sc->nonzero[i] = any != 0;
    }
    sc->quantised = 1;
}

const int32_t *mw_enc_quantize_node(void *ctx, uint32_t k, int32_t *q)
{
    const mw_enc_qnode *x = ctx;
    const mw_segenc *sc = x->sc;
    double step = mw_enc_node_step(sc, x->base, x->i0 + k);
    const float *row = sc->buf + (size_t)(x->i0 + k) * sc->nch + (size_t)x->r0 * 3;
    for (size_t c = 0; c < (size_t)x->nvr * 3; c++)
        q[c] = mw_enc_quantize_value(row[c], step, x->threshold);
    return q;
}

/* One pass of the predictive quantiser at base over vertex positions
 * 0 .. nvr - 1: the exact RMS vertex error on the channels every
 * stride-th among them (errs: count x those channels, scratch); with store
 * (nvr = V), the rows then hold the quantised values. */
static double predictive_pass(mw_segenc *sc, double base, double lambda, int store,
                              uint32_t nvr, size_t stride, float *errs, int32_t *q)
{
    const mw_layout *L = &sc->layout;
    size_t nch = (size_t)nvr * 3, ns = (nch + stride - 1) / stride;
    for (uint32_t i = 0; i < L->count; i++) {
        double step = mw_enc_node_step(sc, base, i);
        float *row = sc->buf + (size_t)i * sc->nch;
        if (mw_coefquant_node(sc->cq, row, nvr, 1.0 / step, L->nodes[i].level, lambda, q) < 0)
            return INFINITY;
        for (size_t c = 0, k = 0; c < nch; c += stride, k++)
            errs[(size_t)i * ns + k] = (float)(row[c] - (double)q[c] * step);
        if (store) {
            int32_t any = 0;
            for (size_t c = 0; c < sc->nch; c++)
                any |= q[c];
            memcpy(row, q, sc->nch * sizeof(*q));
            sc->nonzero[i] = any != 0;
        }
    }
    return mw_enc_kept_rmse(sc, errs, ns, nch, nvr);
}

/* The rate-distortion trade of the predictive quantiser, in squared steps
 * per bit: the slope of D(R) = D0 2^(-2R) at D = step^2 / 12 is
 * (ln 2 / 6) step^2 per bit, the high-rate law of a uniform quantiser
 * (H.264's mode-decision lambda, 0.85 2^((QP - 12) / 3), is 0.13 step^2). */
#define RDO_LAMBDA 0.11552453

/* Requantises the segment with the predictive quantiser, whose trades of
 * error for bits cost some error: searches the base again (the error grows
 * about in proportion to it) until the exact error, from the real quantised
 * values, is just under want, and leaves the rows quantised. On failure
 * *base stays the nearest-rounding one, which meets want. */
void mw_enc_predictive_quantiser(mw_segenc *sc, double *base, double want)
{
    const mw_layout *L = &sc->layout;
    double lambda = RDO_LAMBDA;
    if (!sc->cq && mw_coefquant_create(&sc->cq, sc->topo, sc->ctab) < 0)
        return;
    /* The search runs on the first vertices of the traversal only (each
     * one's earlier neighbours are among them, so it quantises them as a
     * whole pass would, up to what the models learnt elsewhere), aiming
     * at the error those vertices had with nearest rounding scaled like
     * the whole; one pass over every vertex then checks the real error. */
    uint32_t nv = sc->topo->nv;
    uint32_t nsub = nv > 4 * PREDICTIVE_SEARCH_VERTICES
                  ? (nv / 4 > PREDICTIVE_SEARCH_VERTICES ? nv / 4 : PREDICTIVE_SEARCH_VERTICES)
                  : nv;
    size_t stride = mw_enc_exact_stride(sc, PREDICTIVE_SAMPLE);
    size_t ns = (sc->nch + stride - 1) / stride;
    float *errs = malloc(((size_t)L->count * ns + 1) * sizeof(*errs));
    int32_t *q = malloc((sc->nch + 1) * sizeof(*q));
    if (!errs || !q) {
        free(errs);
        free(q);
        return;
    }
    /* A pass rounding to nearest fits the temporal weights. */
    mw_coefquant_start(sc->cq, 1);
    double b = *base, best = 0, fail = INFINITY, target = want;
    double r = predictive_pass(sc, b, 0.0, 0, nsub, stride, errs, q);
    if (nsub < nv) {
        double whole = mw_enc_exact_rmse(sc, b, 0.0);
        if (isfinite(whole) && whole > 0)
            target = want * r / whole;
    }
    mw_coefquant_start(sc->cq, 1);
    for (int it = 0; it < 8 && isfinite(r); it++) {
        mw_coefquant_start(sc->cq, 0);
        r = predictive_pass(sc, b, lambda, 0, nsub, stride, errs, q);
        /* aiming under the check below when searching on part */
        double hi = nsub < nv ? 0.985 : 0.999, lo = nsub < nv ? 0.97 : 0.985;
        if (r <= target * hi) {
            if (b > best)
                best = b;
            if (r >= target * lo)
                break;
        } else if (b < fail) {
            fail = b;
        }
        /* The error is about proportional to the base, but the decisions
         * make it a little rough: stay inside what has been measured. */
        b *= target * (nsub < nv ? 0.978 : 0.993) / r;
        if (best > 0 && isfinite(fail) && (b <= best || b >= fail))
            b = sqrt(best * fail);
    }
    /* On part of the vertices, check on all of them and step down until
     * the real error is under want (else keep rounding to nearest). */
    for (int it = 0; it < 4 && best > 0 && nsub < nv; it++) {
        mw_coefquant_start(sc->cq, 0);
        r = predictive_pass(sc, best, lambda, 0, nv, stride, errs, q);
        /* A sample of the channels: a wider margin than a whole pass's. */
        if (r <= want * 0.99)
            break;
        best = it < 3 && isfinite(r) ? best * want * 0.985 / r : 0;
    }
    if (best > 0) {
        mw_coefquant_start(sc->cq, 0);
        predictive_pass(sc, best, lambda, 1, nv, stride, errs, q);
        sc->quantised = 1;
        *base = best;
    }
    free(errs);
    free(q);
}
