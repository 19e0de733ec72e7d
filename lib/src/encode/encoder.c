/*
 * The encoder: frames in, packets out.
 *
 * Frames are buffered until a segment is full (or the input ends), in the
 * vertex traversal order of topology.c. A segment is then pre-filtered
 * against its key, transformed along time, quantised (with a step that can
 * vary along time, allocate_steps) and cut into packets of a few nodes
 * each. The buffer is reused in place for the coefficients
 * (one row per node, in transmission order), then for their quantised
 * values, which the packets are coded from directly, so encoder memory is
 * about V x segment length: the raw frames of a segment (or its node rows,
 * a few more than its frames) plus the coder's work buffers.
 */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "common/bigbuf.h"
#include "common/bitio.h"
#include "common/format.h"
#include "common/packet.h"
#include "entropy/coefcode.h"
#include "entropy/keyframe.h"
#include "entropy/topology.h"
#include "quant/quant.h"
#include "transform/bspline.h"
#include "transform/filter.h"
#include "transform/order.h"

/* Channels transformed together: enough for the inner loops to vectorise,
 * few enough that the double scratch (block x 2^J rows) stays in cache. */
#define BLOCK_CHANNELS 64
/* Without a packet_bytes setting, a segment is cut into about
 * DEFAULT_PACKETS packets (so that it still streams, and a lost packet
 * costs a small part of it) of DEFAULT_PACKET_MIN to DEFAULT_PACKET_BYTES
 * bytes: large packets let the coefficient coder learn its statistics and
 * predict across nodes. RTP asks for MTU-sized ones. */
#define DEFAULT_PACKET_BYTES 65536
#define DEFAULT_PACKET_MIN 1400
#define DEFAULT_PACKETS 16
/* The rate search estimates the error on at most this many coefficients,
 * and checks it exactly within this many multiply-adds. */
#define RATE_SAMPLE 1000000
#define EXACT_BUDGET 6e7
/* The predictive quantiser keeps the errors of at most this many, and
 * searches its step on the first quarter of the vertices when that is at
 * least this many. */
#define PREDICTIVE_SAMPLE 4000000
#define PREDICTIVE_SEARCH_VERTICES 16384
/* Steps along time (allocate_steps): a node's step is the base times
 * 2^((k - STEP_UNIT) / 2) for its class k, 1/4 .. 4 in half octaves. A
 * segment is cut into at most MAX_REGIONS stretches of time, and their
 * rates are measured on ALLOC_VERTICES vertices in ALLOC_PATCHES runs. */
#define STEP_CLASSES 9
#define STEP_UNIT 4
#define MAX_REGIONS 64
#define ALLOC_VERTICES 1024
#define ALLOC_PATCHES 8

typedef struct queued {
    uint8_t *data;
    size_t size;
    mw_packet meta;
} queued;

struct mw_encoder {
    mw_encoder_settings s;
    mw_topology topo;
    mw_coeftables *ctab;   /* the coefficient coder's prediction tables */
    size_t nch;            /* 3 * V */
    uint32_t seg_len;      /* frames per segment */
    int choose_levels;     /* pick each segment's levels (choose_levels) */
    uint32_t seg_levels;   /* the current segment's */
    double error_scale;    /* the current segment's error, relative to the setting's (choose_cut) */
    uint32_t known_levels; /* the current segment's levels when choose_cut measured them */

    float *buf;            /* frames, then coefficient rows, of the current segment,
                              then the rows quantised in place (int32_t) */
    size_t buf_rows;
    int quantised;         /* buf holds quantised rows */
    uint32_t nbuf;         /* frames buffered */
    float *key;            /* the current segment's key, as the decoder has it */
    float *scratch_frame;
    uint64_t frames_in;
    uint32_t seg_index;
    uint64_t seg_start;
    float bmin[3], bmax[3];

    mw_coefquant *cq;      /* the predictive quantiser (default profile) */
    mw_layout layout;      /* cached for the last segment length and levels */
    uint32_t layout_levels;
    uint8_t *level;        /* per node of the layout, its level */
    uint8_t *nonzero;      /* per node, whether its quantised row is nonzero */
    uint8_t *step_class;   /* per node, its step's multiplier class (allocate_steps) */
    int32_t *refq;         /* a chained packet's reference, quantised on demand */
    mw_bspline *bspline;   /* cached for its level */

    queued *q;
    size_t q_head, q_count, q_cap;
    uint8_t *current;      /* the packet last handed out */
    int finished, ended;
    int error;             /* sticky: a failed allocation while coding */
};

void mw_encoder_default_settings(mw_encoder_settings *s)
{
    memset(s, 0, sizeof(*s));
    s->profile = MW_PROFILE_DEFAULT;
    s->prefilter = MW_PREFILTER_POSITION;
    s->order = MW_ORDER_TIME;
    s->fps_num = 25;
    s->fps_den = 1;
    s->rmse = 1e-4;
    s->tolerance = -1.0;
    s->levels = 0; /* chosen per segment, up to MW_LEVELS_DEFAULT */
}

void mw_encoder_paper_settings(mw_encoder_settings *s)
{
    mw_encoder_default_settings(s);
    s->profile = MW_PROFILE_PAPER;
    s->prefilter = MW_PREFILTER_VELOCITY;
    s->keep = 0.1;
    s->levels = MW_MAX_LEVELS;
}

static int valid_settings(const mw_encoder_settings *s)
{
    if ((unsigned)s->profile > MW_PROFILE_PAPER || (unsigned)s->prefilter > MW_PREFILTER_ACCELERATION ||
        (unsigned)s->order > MW_ORDER_PROGRESSIVE)
        return 0;
    if (s->segment_frames > MW_MAX_SEGMENT_FRAMES || s->total_frames > MW_MAX_TOTAL_FRAMES)
        return 0;
    if (!s->fps_num || !s->fps_den)
        return 0;
    if (!(s->rmse >= 0 && s->rmse < 1) || !(s->bpfv >= 0 && s->bpfv < 1e6) || !isfinite(s->tolerance) ||
        !(s->keep >= 0 && s->keep <= 1) || !(s->step >= 0 && isfinite(s->step)))
        return 0;
    if (s->profile == MW_PROFILE_DEFAULT && s->rmse == 0 && s->bpfv == 0)
        return 0;
    if (s->effort > MW_EFFORT_MAX || s->levels > MW_MAX_LEVELS || s->uniform_steps > 1)
        return 0;
    return 1;
}

void mw_encoder_close(mw_encoder **penc)
{
    if (!penc || !*penc)
        return;
    mw_encoder *e = *penc;
    mw_topology_free(&e->topo);
    mw_coefquant_destroy(&e->cq); /* before the tables whose stencils it uses */
    mw_coeftables_free(&e->ctab);
    free(e->buf);
    free(e->key);
    free(e->scratch_frame);
    mw_layout_free(&e->layout);
    free(e->level);
    free(e->nonzero);
    free(e->step_class);
    free(e->refq);
    mw_bspline_destroy(&e->bspline);
    for (size_t i = 0; i < e->q_count; i++)
        free(e->q[(e->q_head + i) % e->q_cap].data);
    free(e->q);
    free(e->current);
    free(e);
    *penc = NULL;
}

int mw_encoder_open(mw_encoder **out, const mw_encoder_settings *s, uint32_t num_vertices,
                    const uint32_t *triangles, uint32_t num_triangles)
{
    *out = NULL;
    if (!s || !valid_settings(s) || num_vertices == 0 || num_vertices > (1u << 30) ||
        (num_triangles && !triangles))
        return MW_EINVAL;
    mw_encoder *e = calloc(1, sizeof(*e));
    if (!e)
        return MW_ENOMEM;
    e->s = *s;
    if (!e->s.levels) {
        /* The default profile measures what suits each segment when it
         * has an error to aim at (a bit rate leaves nothing to compare). */
        e->choose_levels = e->s.profile == MW_PROFILE_DEFAULT && e->s.bpfv == 0;
        e->s.levels = e->s.profile == MW_PROFILE_PAPER ? MW_MAX_LEVELS : MW_LEVELS_DEFAULT;
    }
    e->seg_levels = e->s.levels;
    e->error_scale = 1.0;
    int err = mw_topology_build(&e->topo, num_vertices, triangles, num_triangles);
    if (err < 0) {
        free(e);
        return err;
    }
    if (mw_coeftables_build(&e->ctab, &e->topo) < 0) {
        mw_encoder_close(&e);
        return MW_ENOMEM;
    }
    e->nch = (size_t)num_vertices * 3;
    e->seg_len = s->segment_frames ? s->segment_frames : MW_MAX_SEGMENT_FRAMES;
    if (s->segment_frames == 0 && s->total_frames && s->total_frames < e->seg_len)
        e->seg_len = (uint32_t)s->total_frames;
    e->key = malloc(e->nch * sizeof(float));
    e->scratch_frame = malloc(e->nch * sizeof(float));
    if (!e->key || !e->scratch_frame) {
        mw_encoder_close(&e);
        return MW_ENOMEM;
    }
    for (int a = 0; a < 3; a++) {
        e->bmin[a] = INFINITY;
        e->bmax[a] = -INFINITY;
    }
    *out = e;
    return MW_OK;
}

/* ---- output queue ---- */

static void enqueue(mw_encoder *e, mw_bytes *b, const mw_packet *meta)
{
    if (b->error || e->error) {
        e->error = 1;
        mw_bytes_free(b);
        return;
    }
    if (e->q_count == e->q_cap) {
        size_t cap = e->q_cap ? e->q_cap * 2 : 64;
        queued *q = malloc(cap * sizeof(*q));
        if (!q) {
            e->error = 1;
            mw_bytes_free(b);
            return;
        }
        for (size_t i = 0; i < e->q_count; i++)
            q[i] = e->q[(e->q_head + i) % e->q_cap];
        free(e->q);
        e->q = q;
        e->q_cap = cap;
        e->q_head = 0;
    }
    queued *slot = &e->q[(e->q_head + e->q_count) % e->q_cap];
    slot->data = b->buf;
    slot->size = b->size;
    slot->meta = *meta;
    e->q_count++;
}

int mw_encoder_get_packet(mw_encoder *e, mw_packet *pkt)
{
    if (!e || !pkt)
        return MW_EINVAL;
    free(e->current);
    e->current = NULL;
    if (e->error)
        return MW_ENOMEM;
    if (!e->q_count)
        return e->ended ? MW_EEOF : MW_EAGAIN;
    queued *slot = &e->q[e->q_head];
    e->q_head = (e->q_head + 1) % e->q_cap;
    e->q_count--;
    e->current = slot->data;
    *pkt = slot->meta;
    pkt->data = slot->data;
    pkt->size = slot->size;
    return MW_OK;
}

/* ---- rate control ---- */

static double bbox_diag(const mw_encoder *e)
{
    double d2 = 0;
    for (int a = 0; a < 3; a++) {
        double d = (double)e->bmax[a] - e->bmin[a];
        d2 += d > 0 ? d * d : 0;
    }
    double d = sqrt(d2);
    return d > 1e-12 ? d : 1e-12;
}

/* The RMS vertex error the current segment aims at (--rmse mode). */
static double segment_target(const mw_encoder *e)
{
    return e->s.rmse * bbox_diag(e) * e->error_scale;
}

/* The key's grid step: fine enough that the wavelet does not have to carry
 * its rounding, coarse enough not to spend bits on invisible precision. */
static double key_step(const mw_encoder *e, double base_step)
{
    if (e->s.profile == MW_PROFILE_PAPER)
        return 0.0; /* the paper sends p(0) exactly */
    if (base_step > 0)
        return base_step;
    double diag = bbox_diag(e);
    return e->s.rmse > 0 ? e->s.rmse * diag : diag / 4096.0;
}

static double class_multiplier(unsigned k)
{
    return exp2(((int)k - STEP_UNIT) * 0.5);
}

/* The step of a node's packet: the base times its class's multiplier. */
static double packet_step(const mw_encoder *e, double base, uint32_t node)
{
    return e->s.profile == MW_PROFILE_PAPER ? base : base * class_multiplier(e->step_class[node]);
}

static double node_step(const mw_encoder *e, double base, uint32_t node)
{
    return e->s.profile == MW_PROFILE_PAPER ? base
                                            : mw_node_step(packet_step(e, base, node), e->layout.norm[node]);
}

static int32_t quantize_value(const mw_encoder *e, double c, double step, double threshold)
{
    if (fabs(c) < threshold)
        return 0;
    return mw_quantize(c, step);
}

/* Values sample_row_sse quantises at a time: a constant trip count lets
 * the compiler vectorise it. */
#define SSE_RUN 32

/* The squared rounding errors of a node's ns sampled coefficients at step. */
static double sample_row_sse(const mw_encoder *e, const float *row, size_t ns, double step,
                             double threshold)
{
    double s = 0;
    size_t c = 0;
    for (; c + SSE_RUN <= ns; c += SSE_RUN) {
        double e2[SSE_RUN];
        for (int k = 0; k < SSE_RUN; k++) {
            double v = row[c + k], err = v - quantize_value(e, v, step, threshold) * step;
            e2[k] = err * err;
        }
        for (int k = 0; k < SSE_RUN; k++) /* in order: the sum of one at a time */
            s += e2[k];
    }
    for (; c < ns; c++) {
        double v = row[c], err = v - quantize_value(e, v, step, threshold) * step;
        s += err * err;
    }
    return s;
}

/* Estimated squared position error summed over the sampled coefficients
 * (ns of every node, node after node), weighted by each node's energy in
 * position space; cross terms between nodes are ignored (they average out
 * for independent rounding errors). */
static double estimate_sse(const mw_encoder *e, const float *sample, size_t ns, double base,
                           double threshold)
{
    double sse = 0;
    const mw_layout *L = &e->layout;
    for (uint32_t i = 0; i < L->count; i++)
        sse += sample_row_sse(e, sample + (size_t)i * ns, ns, node_step(e, base, i), threshold) *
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
static double block_sse(const mw_encoder *e, const double *err, size_t nb, double *sq)
{
    const mw_layout *L = &e->layout;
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
        if (e->s.prefilter == MW_PREFILTER_POSITION)
            for (int b = 0; b < EXACT_BLOCK; b++)
                p[b] = x[b];
        else if (e->s.prefilter == MW_PREFILTER_VELOCITY)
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
static size_t exact_stride(const mw_encoder *e, size_t max_values)
{
    const mw_layout *L = &e->layout;
    double per_channel = (double)L->count + (double)L->frame_start[L->n];
    size_t want_channels = (size_t)(EXACT_BUDGET / per_channel) + 1;
    if (max_values && L->count && want_channels > max_values / L->count)
        want_channels = max_values / L->count + 1;
    size_t stride = e->nch > want_channels ? (e->nch + want_channels - 1) / want_channels : 1;
    if (stride > 1 && stride % 3 == 0)
        stride++;
    return stride;
}

/* Fills err (count x EXACT_BLOCK, node by node) with the coefficient errors
 * of sampled channels k0 .. k0 + nb - 1, zeros past nb. */
typedef void (*error_fill)(const mw_encoder *e, const void *ctx, size_t k0, size_t nb,
                           double *err);

/* The RMS vertex error of ns sampled channels, EXACT_BLOCK at a time
 * through block_sse, scaled to the nch channels of nvr vertices they stand
 * for. INFINITY when out of memory. */
static double sampled_rmse(const mw_encoder *e, size_t ns, size_t nch, uint32_t nvr,
                           error_fill fill, const void *ctx)
{
    const mw_layout *L = &e->layout;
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
        fill(e, ctx, k0, nb, err);
        sse += block_sse(e, err, nb, sq);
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
static void fill_rounding(const mw_encoder *e, const void *ctx, size_t k0, size_t nb, double *err)
{
    const rounding_ctx *x = ctx;
    const mw_layout *L = &e->layout;
    for (uint32_t i = 0; i < L->count; i++) {
        const float *row = e->buf + (size_t)i * e->nch + k0 * x->stride;
        double step = node_step(e, x->base, i), *er = err + (size_t)i * EXACT_BLOCK;
        for (size_t b = 0; b < nb; b++) {
            double v = row[b * x->stride];
            er[b] = v - quantize_value(e, v, step, x->threshold) * step;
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
static double exact_rmse(const mw_encoder *e, double base, double threshold)
{
    /* All channels when that is cheap, else a sample within a fixed budget. */
    rounding_ctx x = {exact_stride(e, 0), base, threshold};
    size_t sampled = (e->nch + x.stride - 1) / x.stride;
    return sampled_rmse(e, sampled, e->nch, e->topo.nv, fill_rounding, &x);
}

typedef struct kept_ctx {
    const float *errs; /* count x ns */
    size_t ns;
} kept_ctx;

/* Errors kept by predictive_pass, ns of every node. */
static void fill_kept(const mw_encoder *e, const void *ctx, size_t k0, size_t nb, double *err)
{
    const kept_ctx *x = ctx;
    for (uint32_t i = 0; i < e->layout.count; i++)
        for (size_t b = 0; b < EXACT_BLOCK; b++)
            err[(size_t)i * EXACT_BLOCK + b] = b < nb ? x->errs[(size_t)i * x->ns + k0 + b] : 0;
}

/* One pass of the predictive quantiser at base over vertex positions
 * 0 .. nvr - 1: the exact RMS vertex error on the channels every
 * stride-th among them (errs: count x those channels, scratch); with store
 * (nvr = V), the rows then hold the quantised values. */
static double predictive_pass(mw_encoder *e, double base, double lambda, int store,
                              uint32_t nvr, size_t stride, float *errs, int32_t *q)
{
    const mw_layout *L = &e->layout;
    size_t nch = (size_t)nvr * 3, ns = (nch + stride - 1) / stride;
    for (uint32_t i = 0; i < L->count; i++) {
        double step = node_step(e, base, i);
        float *row = e->buf + (size_t)i * e->nch;
        if (mw_coefquant_node(e->cq, row, nvr, 1.0 / step, L->nodes[i].level, lambda, q) < 0)
            return INFINITY;
        for (size_t c = 0, k = 0; c < nch; c += stride, k++)
            errs[(size_t)i * ns + k] = (float)(row[c] - (double)q[c] * step);
        if (store) {
            int32_t any = 0;
            for (size_t c = 0; c < e->nch; c++)
                any |= q[c];
            memcpy(row, q, e->nch * sizeof(*q));
            e->nonzero[i] = any != 0;
        }
    }
    kept_ctx x = {errs, ns};
    return sampled_rmse(e, ns, nch, nvr, fill_kept, &x);
}

/* ---- packets of one segment ---- */

static void emit_key(mw_encoder *e, const float *frame0, double step)
{
    mw_bytes b;
    mw_bytes_init(&b);
    mw_packet_head h = {0};
    h.type = MW_PACKET_KEY;
    h.segment = e->seg_index;
    h.seg_start = e->seg_start;
    h.seg_frames = e->nbuf;
    h.levels = (uint8_t)e->seg_levels;
    mw_packet_head_write(&b, &h);
    int err = mw_key_write(&b, &e->topo, e->ctab, frame0, key_step(e, step), e->key);
    if (err == MW_EINVAL) { /* grid too fine for this range: send it exactly */
        b.size = 0;
        mw_packet_head_write(&b, &h);
        err = mw_key_write(&b, &e->topo, e->ctab, frame0, 0.0, e->key);
    }
    if (err < 0)
        e->error = 1;
    mw_packet meta = {0};
    meta.type = MW_PACKET_KEY;
    meta.segment = e->seg_index;
    meta.first_frame = e->seg_start;
    meta.last_frame = e->seg_start + e->nbuf - 1;
    meta.frames_complete = e->seg_start;
    meta.sync = 1;
    enqueue(e, &b, &meta);
}

/* A packet's nodes quantised on demand, one at a time (the rate search
 * codes with many quantisers before it picks one). */
typedef struct quantize_ctx {
    const mw_encoder *e;
    uint32_t i0, r0, nvr;
    double base, threshold;
} quantize_ctx;

static const int32_t *quantize_node(void *ctx, uint32_t k, int32_t *q)
{
    const quantize_ctx *x = ctx;
    const mw_encoder *e = x->e;
    double step = node_step(e, x->base, x->i0 + k);
    const float *row = e->buf + (size_t)(x->i0 + k) * e->nch + (size_t)x->r0 * 3;
    for (size_t c = 0; c < (size_t)x->nvr * 3; c++)
        q[c] = quantize_value(e, row[c], step, x->threshold);
    return q;
}

/* Codes nodes [i0, i1) over vertex positions [r0, r0 + nvr) into b (head +
 * body): from the rows quantised in place, else quantising them as the
 * coder asks for them. */
static int code_packet(mw_encoder *e, mw_bytes *b, uint32_t i0, uint32_t i1, uint32_t r0,
                       uint32_t nvr, double base, double threshold, int may_chain)
{
    const mw_layout *L = &e->layout;
    uint32_t first = UINT32_MAX, last = 0;
    quantize_ctx qx = {e, i0, r0, nvr, base, threshold};
    mw_coefblock blk = {.level = e->level + i0, .count = i1 - i0, .r0 = r0, .nvr = nvr,
                        .values = quantize_node, .ctx = &qx};
    if (e->quantised) {
        blk.q = (const int32_t *)e->buf + (size_t)i0 * e->nch + (size_t)r0 * 3;
        blk.stride = e->nch;
        blk.nonzero = nvr == e->topo.nv ? e->nonzero + i0 : NULL;
        blk.values = NULL;
    }
    blk.version = MW_FORMAT_VERSION;
    int has0 = 0;
    for (uint32_t i = i0; i < i1; i++) {
        if (L->nodes[i].s < first) first = L->nodes[i].s;
        if (L->nodes[i].e > last) last = L->nodes[i].e;
        has0 |= L->nodes[i].level == 0;
    }
    /* The scaling coefficients follow the motion from one to the next: a
     * packet's first one is predicted from the last one before the packet
     * rather than coded afresh, which would cost about a key each packet.
     * The prediction is in quantised units, so only from a reference coded
     * with the same step: where the step changes, the chain starts again. */
    uint32_t ref = L->prev0[i0];
    int chained = may_chain && e->s.profile == MW_PROFILE_DEFAULT && has0 && ref != MW_NO_NODE &&
                  e->step_class[ref] == e->step_class[i0];
    if (chained && e->quantised) {
        blk.ref = (const int32_t *)e->buf + (size_t)ref * e->nch + (size_t)r0 * 3;
    } else if (chained) {
        if (!e->refq && !(e->refq = malloc(e->nch * sizeof(*e->refq))))
            return MW_ENOMEM;
        quantize_ctx rx = {e, ref, r0, nvr, base, threshold};
        blk.ref = quantize_node(&rx, 0, e->refq);
    }
    mw_packet_head h = {0};
    h.type = MW_PACKET_NODES;
    h.segment = e->seg_index;
    h.seg_start = e->seg_start;
    h.seg_frames = L->n;
    h.first_off = first;
    h.last_off = last;
    h.node_first = i0;
    h.node_count = i1 - i0;
    h.vtx_first = r0;
    h.vtx_count = nvr;
    h.step = (float)packet_step(e, base, i0);
    h.flags = chained ? MW_NODES_CHAINED : 0;
    h.levels = (uint8_t)e->seg_levels;
    b->size = 0;
    mw_packet_head_write(b, &h);
    return mw_coef_write(b, e->s.profile, &e->topo, e->ctab, &blk);
}

/* Quantises the segment's rows in place, each value into the int32_t that
 * takes its float's room, and notes which rows are nonzero. */
static void quantize_segment(mw_encoder *e, double base, double threshold)
{
    for (uint32_t i = 0; i < e->layout.count; i++) {
        double step = node_step(e, base, i);
        const float *row = e->buf + (size_t)i * e->nch;
        int32_t *q = (int32_t *)e->buf + (size_t)i * e->nch;
        int32_t any = 0;
        for (size_t c = 0; c < e->nch; c++) {
            q[c] = quantize_value(e, row[c], step, threshold);
            any |= q[c];
        }
        e->nonzero[i] = any != 0;
    }
    e->quantised = 1;
}

/* Cuts the segment's nodes into packets near the target size and queues
 * them; with only_size, just returns the bytes it would take. Runs of
 * nodes are grouped by the sizes the nodes take alone (an overestimate:
 * a run shares its statistics), and a node bigger than two packets alone is
 * split into vertex ranges, so that a lost packet costs a part of a node. */
static int64_t packetize(mw_encoder *e, double base, double threshold, int only_size)
{
    const mw_layout *L = &e->layout;
    size_t target = e->s.packet_bytes;
    uint32_t nv = e->topo.nv;
    mw_bytes b;
    mw_bytes_init(&b);
    int64_t total = 0;
    size_t *alone = malloc((L->count ? L->count : 1) * sizeof(*alone));
    uint8_t *sent = calloc(L->count ? L->count : 1, 1);
    if (!alone || !sent)
        total = -1;
    for (uint32_t i = 0; i < L->count && total >= 0; i++) {
        if (code_packet(e, &b, i, i + 1, 0, nv, base, threshold, 1) < 0)
            total = -1;
        alone[i] = b.size;
    }
    if (!target) {
        size_t sum = 0;
        for (uint32_t i = 0; i < L->count && total >= 0; i++)
            sum += alone[i];
        target = sum / DEFAULT_PACKETS;
        target = target < DEFAULT_PACKET_MIN ? DEFAULT_PACKET_MIN
               : target > DEFAULT_PACKET_BYTES ? DEFAULT_PACKET_BYTES : target;
    }
    uint32_t complete_ptr = 0, i = 0;
    while (i < L->count && total >= 0) {
        uint32_t j = i + 1, nchunks = 1;
        if (alone[i] > 2 * target && nv > 1) {
            nchunks = (uint32_t)((alone[i] + target - 1) / target);
            if (nchunks > nv)
                nchunks = nv;
        } else {
            size_t est = alone[i];
            while (j < L->count && alone[j] <= 2 * target && est + alone[j] <= target &&
                   e->step_class[j] == e->step_class[i]) /* one step a packet */
                est += alone[j++];
        }
        uint32_t first = UINT32_MAX, last = 0;
        for (uint32_t k = i; k < j; k++) {
            if (L->nodes[k].s < first) first = L->nodes[k].s;
            if (L->nodes[k].e > last) last = L->nodes[k].e;
        }
        for (uint32_t c = 0; c < nchunks && total >= 0; c++) {
            uint32_t r0 = (uint32_t)((uint64_t)nv * c / nchunks);
            uint32_t r1 = (uint32_t)((uint64_t)nv * (c + 1) / nchunks);
            if (code_packet(e, &b, i, j, r0, r1 - r0, base, threshold, 1) < 0) {
                total = -1;
                break;
            }
            total += (int64_t)b.size;
            if (only_size)
                continue;
            if (c == nchunks - 1)
                memset(sent + i, 1, j - i);
            while (complete_ptr < L->count && sent[L->by_start[complete_ptr]])
                complete_ptr++;
            mw_packet meta = {0};
            meta.type = MW_PACKET_NODES;
            meta.segment = e->seg_index;
            meta.first_frame = e->seg_start + first;
            meta.last_frame = e->seg_start + last;
            meta.frames_complete = e->seg_start +
                (complete_ptr < L->count ? L->nodes[L->by_start[complete_ptr]].s : L->n);
            mw_bytes copy;
            mw_bytes_init(&copy);
            mw_bytes_put(&copy, b.buf, b.size);
            enqueue(e, &copy, &meta);
        }
        i = j;
    }
    mw_bytes_free(&b);
    free(alone);
    free(sent);
    return total;
}

/* Transforms the buffered frames in place into coefficient rows, one per
 * node in transmission order. */
static int transform_segment(mw_encoder *e)
{
    const mw_layout *L = &e->layout;
    size_t m = mw_bspline_length(L->J);
    double *x = malloc(m * BLOCK_CHANNELS * sizeof(*x));
    double *scratch = malloc(m * BLOCK_CHANNELS * sizeof(*scratch));
    if (!x || !scratch) {
        free(x);
        free(scratch);
        return MW_ENOMEM;
    }
    for (size_t c0 = 0; c0 < e->nch; c0 += BLOCK_CHANNELS) {
        size_t nb = e->nch - c0 < BLOCK_CHANNELS ? e->nch - c0 : BLOCK_CHANNELS;
        mw_prefilter_forward(e->s.prefilter, e->buf + c0, e->nch, e->key + c0, L->n, m, nb,
                             x, BLOCK_CHANNELS);
        mw_bspline_analyze(e->bspline, x, nb, BLOCK_CHANNELS, scratch);
        for (uint32_t i = 0; i < L->count; i++) {
            const double *src = x + (size_t)L->nodes[i].row * BLOCK_CHANNELS;
            float *dst = e->buf + (size_t)i * e->nch + c0;
            if (nb == BLOCK_CHANNELS) /* a constant trip count: vectorised */
                for (size_t c = 0; c < BLOCK_CHANNELS; c++)
                    dst[c] = (float)src[c];
            else
                for (size_t c = 0; c < nb; c++)
                    dst[c] = (float)src[c];
        }
    }
    free(x);
    free(scratch);
    return MW_OK;
}

static int prepare_layout(mw_encoder *e, uint32_t n, uint32_t levels)
{
    if (e->layout.n == n && e->layout_levels == levels && e->layout.nodes)
        return MW_OK;
    mw_layout_free(&e->layout);
    free(e->level);
    free(e->nonzero);
    free(e->step_class);
    e->level = e->nonzero = e->step_class = NULL;
    int err = mw_layout_build(&e->layout, n, e->s.order, e->s.prefilter, levels);
    if (err < 0)
        return err;
    e->layout_levels = levels;
    uint32_t cnt = e->layout.count ? e->layout.count : 1;
    e->level = malloc(cnt);
    e->nonzero = malloc(cnt);
    e->step_class = malloc(cnt);
    if (!e->level || !e->nonzero || !e->step_class) {
        mw_layout_free(&e->layout);
        return MW_ENOMEM;
    }
    for (uint32_t i = 0; i < e->layout.count; i++)
        e->level[i] = (uint8_t)e->layout.nodes[i].level;
    memset(e->step_class, STEP_UNIT, cnt);
    if (!e->bspline || mw_bspline_levels(e->bspline) != e->layout.J ||
        mw_bspline_coarsest(e->bspline) != e->layout.j0) {
        mw_bspline_destroy(&e->bspline);
        if (mw_bspline_create(&e->bspline, e->layout.J, e->layout.j0) < 0)
            return MW_ENOMEM;
    }
    return MW_OK;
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
static void predictive_quantiser(mw_encoder *e, double *base, double want)
{
    const mw_layout *L = &e->layout;
    double lambda = RDO_LAMBDA;
    if (!e->cq && mw_coefquant_create(&e->cq, &e->topo, e->ctab) < 0)
        return;
    /* The search runs on the first vertices of the traversal only (each
     * one's earlier neighbours are among them, so it quantises them as a
     * whole pass would, up to what the models learnt elsewhere), aiming
     * at the error those vertices had with nearest rounding scaled like
     * the whole; one pass over every vertex then checks the real error. */
    uint32_t nv = e->topo.nv;
    uint32_t nsub = nv > 4 * PREDICTIVE_SEARCH_VERTICES
                  ? (nv / 4 > PREDICTIVE_SEARCH_VERTICES ? nv / 4 : PREDICTIVE_SEARCH_VERTICES)
                  : nv;
    size_t stride = exact_stride(e, PREDICTIVE_SAMPLE);
    size_t ns = (e->nch + stride - 1) / stride;
    float *errs = malloc(((size_t)L->count * ns + 1) * sizeof(*errs));
    int32_t *q = malloc((e->nch + 1) * sizeof(*q));
    if (!errs || !q) {
        free(errs);
        free(q);
        return;
    }
    /* A pass rounding to nearest fits the temporal weights. */
    mw_coefquant_start(e->cq, 1);
    double b = *base, best = 0, fail = INFINITY, target = want;
    double r = predictive_pass(e, b, 0.0, 0, nsub, stride, errs, q);
    if (nsub < nv) {
        double whole = exact_rmse(e, b, 0.0);
        if (isfinite(whole) && whole > 0)
            target = want * r / whole;
    }
    mw_coefquant_start(e->cq, 1);
    for (int it = 0; it < 8 && isfinite(r); it++) {
        mw_coefquant_start(e->cq, 0);
        r = predictive_pass(e, b, lambda, 0, nsub, stride, errs, q);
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
        mw_coefquant_start(e->cq, 0);
        r = predictive_pass(e, best, lambda, 0, nv, stride, errs, q);
        /* A sample of the channels: a wider margin than a whole pass's. */
        if (r <= want * 0.99)
            break;
        best = it < 3 && isfinite(r) ? best * want * 0.985 / r : 0;
    }
    if (best > 0) {
        mw_coefquant_start(e->cq, 0);
        predictive_pass(e, best, lambda, 1, nv, stride, errs, q);
        e->quantised = 1;
        *base = best;
    }
    free(errs);
    free(q);
}

/* ---- steps along time ---- */

/*
 * One step for a whole segment is the best trade of bytes for error only
 * when every stretch of it pays the same bytes for the same error. Motion
 * that settles breaks that: once the surface rests, its scaling nodes are
 * predicted from one another for next to nothing whatever the step, so a
 * finer step there costs a few bytes once and lowers the error of every
 * calm frame, which lets the busy frames take a coarser one. A cloth that
 * falls and comes to rest, a character that stops: the same error
 * overall for fewer bytes, and fewer of them at the busy start, where a
 * stream has the least time to send them.
 *
 * The segment is cut into stretches of time (the nodes starting in each)
 * and every stretch gets a class: errors estimated on the rate search's
 * sample, bytes measured by coding each stretch as a packet on some of the
 * vertices (stretch_rates), a change of class charged what restarting the
 * chain there costs, error + lambda x bytes minimised over the stretches
 * by dynamic programming (plan_classes), lambda bisected until the
 * estimated error is the single step's (plan_nearest). A plan that does
 * not promise a few percent stays unused, and a segment with no calm
 * stretch is not measured at all. choose_quantiser then searches the base
 * again on the real error. Time order only: the other orders mix the
 * stretches within packets.
 */
typedef struct step_plan {
    uint32_t regions, width, classes;
    double *d, *r;   /* regions x classes: estimated error, bytes */
    double *change;  /* per region: bytes a change of class costs there */
    uint8_t *path, *from;
} step_plan;

/* The classes that minimise error + lambda (bytes) into p->path; the
 * totals into *d and *r. */
static void plan_classes(step_plan *p, double lambda, double *d, double *r)
{
    const uint32_t K = p->classes;
    double cost[STEP_CLASSES], next[STEP_CLASSES];
    for (uint32_t k = 0; k < K; k++)
        cost[k] = p->d[k] + lambda * p->r[k];
    for (uint32_t g = 1; g < p->regions; g++) {
        for (uint32_t k = 0; k < K; k++) {
            uint32_t best = k;
            double bc = cost[k];
            for (uint32_t j = 0; j < K; j++) {
                double c = cost[j] + (j != k ? lambda * p->change[g] : 0.0);
                if (c < bc) {
                    bc = c;
                    best = j;
                }
            }
            p->from[(size_t)g * K + k] = (uint8_t)best;
            next[k] = bc + p->d[(size_t)g * K + k] + lambda * p->r[(size_t)g * K + k];
        }
        memcpy(cost, next, sizeof(cost));
    }
    uint32_t k = 0;
    for (uint32_t j = 1; j < K; j++)
        if (cost[j] < cost[k])
            k = j;
    *d = *r = 0;
    for (uint32_t g = p->regions; g-- > 0;) {
        p->path[g] = (uint8_t)k;
        *d += p->d[(size_t)g * K + k];
        *r += p->r[(size_t)g * K + k];
        uint32_t prev = g ? p->from[(size_t)g * K + k] : k;
        if (g && prev != k)
            *r += p->change[g];
        k = prev;
    }
}

/* The bytes of every stretch (first: the stretches' first nodes) with
 * class k, each coded as one packet as the stream codes a few dozen nodes
 * together: over all the vertices of a small mesh, else over
 * ALLOC_PATCHES runs of the traversal spread over the mesh (one run sees
 * one patch of the surface, whose motion can be unlike the rest's). At
 * STEP_UNIT also what restarting the chain costs where each stretch
 * begins. */
static int stretch_rates(mw_encoder *e, step_plan *p, const uint32_t *first, double base,
                         uint32_t k, mw_bytes *b)
{
    const mw_layout *L = &e->layout;
    const uint32_t K = p->classes, nv = e->topo.nv;
    uint32_t patches = nv <= ALLOC_VERTICES ? 1 : ALLOC_PATCHES;
    uint32_t run = nv <= ALLOC_VERTICES ? nv : ALLOC_VERTICES / ALLOC_PATCHES;
    double scale = (double)nv / ((double)run * patches);
    memset(e->step_class, (int)k, L->count);
    for (uint32_t g = 0; g < p->regions; g++) {
        p->r[(size_t)g * K + k] = 0;
        for (uint32_t j = 0; j < patches && first[g] < first[g + 1]; j++) {
            uint32_t r0 = (uint32_t)((uint64_t)(nv - run) * j / (patches > 1 ? patches - 1 : 1));
            if (code_packet(e, b, first[g], first[g + 1], r0, run, base, 0.0, 1) < 0)
                return MW_ENOMEM;
            p->r[(size_t)g * K + k] += (double)b->size * scale;
            if (k == STEP_UNIT && g > 0) {
                double chained = (double)b->size;
                if (code_packet(e, b, first[g], first[g + 1], r0, run, base, 0.0, 0) < 0)
                    return MW_ENOMEM;
                if ((double)b->size > chained)
                    p->change[g] += ((double)b->size - chained) * scale;
            }
        }
    }
    memset(e->step_class, STEP_UNIT, L->count);
    return MW_OK;
}

/* Bisects lambda to where the plans' error crosses d_one: the plans either
 * side are both optimal there, and the one nearer d_one goes into out.
 * Returns its saving in bytes at d_one, its error difference traded at
 * the slope lambda. */
static double plan_nearest(step_plan *p, double d_one, double r_one, uint8_t *out,
                           uint8_t *other)
{
    double lo = d_one / r_one * 1e-6, hi = d_one / r_one * 1e6;
    double d_lo = 0, r_lo = 0, d_hi = 0, r_hi = 0;
    for (int it = 0; it < 48; it++) {
        double mid = sqrt(lo * hi), d, r;
        plan_classes(p, mid, &d, &r);
        if (d <= d_one) {
            lo = mid;
            d_lo = d;
            r_lo = r;
            memcpy(out, p->path, p->regions);
        } else {
            hi = mid;
            d_hi = d;
            r_hi = r;
            memcpy(other, p->path, p->regions);
        }
    }
    if (!(r_lo > 0) || !(r_hi > 0) || !isfinite(r_lo) || !isfinite(r_hi))
        return 0;
    double lambda = sqrt(lo * hi);
    if (d_hi / d_one < d_one / d_lo) {
        memcpy(out, other, p->regions);
        return r_one - r_hi + (d_one - d_hi) / lambda;
    }
    return r_one - r_lo + (d_one - d_lo) / lambda;
}

/* Sets e->step_class for the segment at base; the estimated error stays
 * that of base alone. sample: ns channels of every node (choose_quantiser). */
static void allocate_steps(mw_encoder *e, double base, const float *sample, size_t ns,
                           int *adapted)
{
    const mw_layout *L = &e->layout;
    step_plan p = {0};
    p.classes = STEP_CLASSES;
    p.width = 4u << (L->J - L->j0); /* a coarsest scaling function's span */
    if (L->n / p.width >= MAX_REGIONS)
        p.width = (L->n + MAX_REGIONS - 1) / MAX_REGIONS;
    p.regions = (L->n + p.width - 1) / p.width;
    if (p.regions < 2 || !ns)
        return;
    const uint32_t K = p.classes;
    p.d = calloc((size_t)p.regions * K, sizeof(*p.d));
    p.r = calloc((size_t)p.regions * K, sizeof(*p.r));
    p.change = calloc(p.regions, sizeof(*p.change));
    p.path = malloc(p.regions);
    p.from = malloc((size_t)p.regions * K);
    uint8_t *plan = malloc(p.regions), *other = malloc(p.regions);
    uint32_t *first = malloc((p.regions + 1) * sizeof(*first));
    mw_bytes b;
    mw_bytes_init(&b);
    if (!p.d || !p.r || !p.change || !p.path || !p.from || !plan || !other || !first)
        goto done;
    /* The time order sorts the nodes by start: each stretch is a run. */
    for (uint32_t g = 0, i = 0; g <= p.regions; g++) {
        while (i < L->count && L->nodes[i].s / p.width < g)
            i++;
        first[g] = i;
    }
    /* Only motion that comes and goes gains, and what gains is the calm:
     * unless the calmest stretch has under a sixteenth of the busiest's
     * share of nonzero details, the single step stays, unmeasured. */
    double dense_min = INFINITY, dense_max = 0;
    for (uint32_t g = 0; g < p.regions; g++) {
        size_t nonzero = 0, values = 0;
        for (uint32_t i = first[g]; i < first[g + 1]; i++) {
            if (L->nodes[i].level == 0)
                continue;
            double step = node_step(e, base, i);
            const float *row = sample + (size_t)i * ns;
            for (size_t c = 0; c < ns; c++)
                nonzero += mw_quantize(row[c], step) != 0;
            values += ns;
        }
        if (!values)
            continue;
        double dense = (double)nonzero / (double)values;
        dense_min = dense < dense_min ? dense : dense_min;
        dense_max = dense > dense_max ? dense : dense_max;
    }
    if (!(dense_max > 16 * dense_min))
        goto done;
    /* Every class's error, from the sample, weighted as estimate_sse's. */
    for (uint32_t k = 0; k < K; k++) {
        memset(e->step_class, (int)k, L->count);
        for (uint32_t i = 0; i < L->count; i++)
            p.d[(size_t)(L->nodes[i].s / p.width) * K + k] +=
                sample_row_sse(e, sample + (size_t)i * ns, ns, node_step(e, base, i), 0.0) *
                (L->norm[i] * L->norm[i]);
    }
    memset(e->step_class, STEP_UNIT, L->count);
    /* The bytes: first at the unit and an octave either way only, the rest
     * of the classes out of reach; the whole range when that already
     * saves. The classes between the measured octaves are interpolated. */
    for (uint32_t g = 0; g < p.regions; g++)
        for (uint32_t k = 0; k < K; k++)
            p.r[(size_t)g * K + k] = INFINITY;
    static const uint32_t near[] = {STEP_UNIT, STEP_UNIT - 2, STEP_UNIT + 2};
    for (int i = 0; i < 3; i++)
        if (stretch_rates(e, &p, first, base, near[i], &b) < 0)
            goto done;
    double d_one = 0, r_one = 0;
    for (uint32_t g = 0; g < p.regions; g++) {
        d_one += p.d[(size_t)g * K + STEP_UNIT];
        r_one += p.r[(size_t)g * K + STEP_UNIT];
    }
    if (!(d_one > 0) || !(r_one > 0))
        goto done;
    double saving = 0;
    for (int stage = 0; stage < 2; stage++) {
        if (stage == 1 && (stretch_rates(e, &p, first, base, 0, &b) < 0 ||
                           stretch_rates(e, &p, first, base, K - 1, &b) < 0))
            goto done;
        for (uint32_t g = 0; g < p.regions; g++)
            for (uint32_t k = 1; k < K; k += 2)
                p.r[(size_t)g * K + k] = 0.5 * (p.r[(size_t)g * K + k - 1] + p.r[(size_t)g * K + k + 1]);
        saving = plan_nearest(&p, d_one, r_one, plan, other);
        /* Worth going on, and worth it at all, only beyond the estimates'
         * noise (the rates come from part of the vertices, the errors from
         * a sample). */
        if (!(saving > (stage ? 0.03 : 0.015) * r_one))
            goto done;
    }
    for (uint32_t i = 0; i < L->count; i++)
        e->step_class[i] = plan[L->nodes[i].s / p.width];
    *adapted = 1;
done:
    mw_bytes_free(&b);
    free(p.d);
    free(p.r);
    free(p.change);
    free(p.path);
    free(p.from);
    free(plan);
    free(other);
    free(first);
}

/* Chooses the quantiser (base step, threshold) for the segment. */
static void choose_quantiser(mw_encoder *e, double *base, double *threshold)
{
    const mw_layout *L = &e->layout;
    size_t total = (size_t)L->count * e->nch;
    double diag = bbox_diag(e);
    *threshold = 0.0;
    if (e->s.profile == MW_PROFILE_PAPER) {
        if (e->s.tolerance >= 0)
            *threshold = e->s.tolerance;
        else if (e->s.keep > 0 && e->s.keep < 1)
            *threshold = mw_keep_threshold(e->buf, total, e->s.keep);
        if (e->s.step > 0)
            *base = e->s.step;
        else
            *base = *threshold > 0 ? *threshold / 2 : diag * 1e-5;
        return;
    }
    if (e->s.bpfv > 0) {
        /* Bisect the step on the real coded size. */
        double target = e->s.bpfv * e->topo.nv * L->n / 8.0;
        double lo = diag * 1e-9, hi = diag;
        for (int it = 0; it < 24; it++) {
            double mid = sqrt(lo * hi);
            int64_t bytes = packetize(e, mid, 0.0, 1);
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
    double want = segment_target(e);
    double lo = want * 0.5, hi = want * 4096;
    /* The sample, gathered once: the bisection reads it 30 times. */
    size_t ns = (e->nch + cstride - 1) / cstride, cnt = ns * L->count;
    float *sample = malloc((cnt ? cnt : 1) * sizeof(*sample));
    if (!sample) {
        e->error = 1;
        *base = hi;
        return;
    }
    for (uint32_t i = 0; i < L->count; i++)
        for (size_t j = 0; j < ns; j++)
            sample[(size_t)i * ns + j] = e->buf[(size_t)i * e->nch + j * cstride];
    for (int it = 0; it < 30; it++) {
        double mid = sqrt(lo * hi);
        double sse = estimate_sse(e, sample, ns, mid, 0.0);
        /* sse sums squared coordinate errors over the sample; one vertex
         * has three coordinates and the segment n frames. */
        double frac = cnt ? (double)cnt / (double)total : 1;
        double mse_vertex = sse / frac / ((double)e->topo.nv * L->n);
        if (sqrt(mse_vertex) > want) hi = mid; else lo = mid;
    }
    int adapted = 0;
    if (!e->s.uniform_steps && e->s.order == MW_ORDER_TIME)
        allocate_steps(e, lo, sample, ns, &adapted);
    free(sample);
    /* The estimate ignores cross terms between overlapping basis functions;
     * check the real error and step down until the target holds (and, for
     * steps that vary, whose estimate was only near, up while well under). */
    for (int it = 0; it < 12; it++) {
        /* A hair under the target: the decoder sums in float. */
        double r = exact_rmse(e, lo, 0.0);
        if (r <= want * 0.999 && (!adapted || r >= want * 0.97 || it == 11))
            break;
        lo *= (r > want * 0.999 ? 0.98 : 0.99) * want / r;
    }
    *base = lo;
    if (e->s.effort >= 1)
        predictive_quantiser(e, base, want);
}

/*
 * Levels per segment. Deep transforms suit motion that is smooth over long
 * spans (a travelling wave: 3 levels take 0.28 bpfv where 2 take 0.50 at
 * the same error); captured motion, whose detail is short-lived, codes
 * smaller with 1 or 2 (cow 10% smaller with 1 than with 3), and every node
 * spanning fewer frames lets frames complete sooner. Rather than guess from
 * the signal, the encoder measures: a miniature of
 * the segment (every vertex of a small mesh, else ALLOC_PATCHES runs of the
 * traversal, the triangles among them) is encoded at each candidate with
 * the same settings (but the time order and the quickest quantiser) and
 * absolute error, and the smallest wins; within LEVELS_TIE of it, the
 * fewest levels.
 */
#define LEVELS_TIE 0.005

typedef struct miniature {
    uint32_t m, nt;
    uint32_t *pos;   /* m traversal positions of the full mesh */
    uint32_t *tris;  /* nt triangles over 0 .. m - 1 */
    float *frame;    /* 3m, scratch */
    int64_t topo_bytes; /* of its header's topology */
} miniature;

/* What a viewer receives of a miniature's stream, in time order: after each
 * packet, the bytes so far (not the header's topology, which the cut does
 * not change and a second part does not repeat) and the frames then
 * complete. */
typedef struct mini_schedule {
    size_t n, cap;
    int64_t *end;
    uint64_t *complete;
} mini_schedule;

static void schedule_free(mini_schedule *sc)
{
    free(sc->end);
    free(sc->complete);
    memset(sc, 0, sizeof(*sc));
}

static int schedule_add(mini_schedule *sc, int64_t end, uint64_t complete)
{
    if (sc->n == sc->cap) {
        size_t cap = sc->cap ? 2 * sc->cap : 64;
        int64_t *ne = realloc(sc->end, cap * sizeof(*ne));
        if (ne)
            sc->end = ne;
        uint64_t *nc = realloc(sc->complete, cap * sizeof(*nc));
        if (nc)
            sc->complete = nc;
        if (!ne || !nc)
            return MW_ENOMEM;
        sc->cap = cap;
    }
    sc->end[sc->n] = end;
    sc->complete[sc->n] = complete;
    sc->n++;
    return MW_OK;
}

static void miniature_free(miniature *mi)
{
    free(mi->pos);
    free(mi->tris);
    free(mi->frame);
    memset(mi, 0, sizeof(*mi));
}

static int miniature_build(const mw_encoder *e, miniature *mi)
{
    const uint32_t nv = e->topo.nv;
    uint32_t patches = nv <= ALLOC_VERTICES ? 1 : ALLOC_PATCHES;
    uint32_t run = nv <= ALLOC_VERTICES ? nv : ALLOC_VERTICES / ALLOC_PATCHES;
    memset(mi, 0, sizeof(*mi));
    uint32_t *sub = malloc((size_t)nv * sizeof(*sub)); /* position -> index, or none */
    mi->pos = malloc((size_t)run * patches * sizeof(*mi->pos));
    mi->tris = malloc(((size_t)e->topo.nt * 3 + 1) * sizeof(*mi->tris));
    mi->frame = malloc((size_t)run * patches * 3 * sizeof(*mi->frame));
    if (!sub || !mi->pos || !mi->tris || !mi->frame) {
        free(sub);
        miniature_free(mi);
        return MW_ENOMEM;
    }
    for (uint32_t p = 0; p < nv; p++)
        sub[p] = UINT32_MAX;
    for (uint32_t j = 0; j < patches; j++) {
        uint32_t r0 = (uint32_t)((uint64_t)(nv - run) * j / (patches > 1 ? patches - 1 : 1));
        for (uint32_t k = 0; k < run; k++)
            if (sub[r0 + k] == UINT32_MAX) {
                sub[r0 + k] = mi->m;
                mi->pos[mi->m++] = r0 + k;
            }
    }
    for (uint32_t t = 0; t < e->topo.nt; t++) {
        uint32_t a = sub[e->topo.rank[e->topo.tris[3 * (size_t)t]]];
        uint32_t b = sub[e->topo.rank[e->topo.tris[3 * (size_t)t + 1]]];
        uint32_t c = sub[e->topo.rank[e->topo.tris[3 * (size_t)t + 2]]];
        if (a != UINT32_MAX && b != UINT32_MAX && c != UINT32_MAX) {
            mi->tris[3 * (size_t)mi->nt] = a;
            mi->tris[3 * (size_t)mi->nt + 1] = b;
            mi->tris[3 * (size_t)mi->nt + 2] = c;
            mi->nt++;
        }
    }
    free(sub);
    mw_bytes topo;
    mw_bytes_init(&topo);
    int err = mw_topology_write(&topo, mi->m, mi->tris, mi->nt) < 0 || topo.error;
    mi->topo_bytes = (int64_t)topo.size;
    mw_bytes_free(&topo);
    if (err) {
        miniature_free(mi);
        return MW_ENOMEM;
    }
    return MW_OK;
}

/* Bytes of the miniature of buffered frames [f0, f0 + n) coded with levels
 * at rmse (relative to the miniature's own box; relative_target), not
 * counting the header's topology, and its schedule into sched unless NULL;
 * -1 when it cannot say. The quickest quantiser, one step throughout,
 * unless along_time: the depths differ by more than the steps change, but
 * how early the stream is heavy depends on the steps along time. */
static int64_t miniature_bytes(const mw_encoder *e, miniature *mi, uint32_t f0, uint32_t n,
                               double rmse, uint32_t levels, int along_time,
                               mini_schedule *sched)
{
    mw_encoder_settings ms = e->s;
    ms.levels = levels;
    ms.segment_frames = 0;
    ms.total_frames = n;
    ms.rmse = rmse;
    ms.order = MW_ORDER_TIME; /* every order then picks alike, and so quantises alike */
    ms.effort = 0;
    ms.uniform_steps = along_time ? e->s.uniform_steps : 1;
    mw_encoder *me = NULL;
    if (mw_encoder_open(&me, &ms, mi->m, mi->tris, mi->nt) < 0)
        return -1;
    int64_t bytes = 0;
    int err = MW_OK;
    for (uint32_t f = f0; f < f0 + n && err == MW_OK; f++) {
        const float *row = e->buf + (size_t)f * e->nch;
        for (uint32_t j = 0; j < mi->m; j++)
            memcpy(mi->frame + 3 * (size_t)j, row + 3 * (size_t)mi->pos[j], 3 * sizeof(float));
        err = mw_encoder_send_frame(me, mi->frame);
    }
    if (err == MW_OK)
        err = mw_encoder_finish(me);
    mw_packet pk;
    while (err == MW_OK && (err = mw_encoder_get_packet(me, &pk)) == MW_OK) {
        bytes += (int64_t)pk.size;
        if (sched)
            err = schedule_add(sched, bytes - mi->topo_bytes, pk.frames_complete);
    }
    mw_encoder_close(&me);
    return err == MW_EEOF ? bytes - mi->topo_bytes : -1;
}

/* The diagonal of the miniature's own box over frames [f0, f0 + n). */
static double miniature_diag(const mw_encoder *e, const miniature *mi, uint32_t f0, uint32_t n)
{
    float lo[3] = {INFINITY, INFINITY, INFINITY}, hi[3] = {-INFINITY, -INFINITY, -INFINITY};
    for (uint32_t f = f0; f < f0 + n; f++)
        for (uint32_t j = 0; j < mi->m; j++)
            for (int a = 0; a < 3; a++) {
                float v = e->buf[(size_t)f * e->nch + 3 * (size_t)mi->pos[j] + a];
                lo[a] = v < lo[a] ? v : lo[a];
                hi[a] = v > hi[a] ? v : hi[a];
            }
    double d2 = 0;
    for (int a = 0; a < 3; a++)
        d2 += (double)(hi[a] - lo[a]) * (hi[a] - lo[a]);
    return sqrt(d2);
}

/* The miniature's target at an RMS vertex error of abs_err, relative to
 * the diagonal of its box (miniature_diag); 0 when nothing moves or has
 * extent, and there is nothing to compare. */
static double relative_target(double abs_err, double diag)
{
    return diag > 0 && abs_err / diag < 0.5 ? abs_err / diag : 0.0;
}

/* The fewest bytes of frames [f0, f0 + n) at the relative target rel
 * (relative_target) over the levels the setting allows, into *bytes, with
 * those levels into *levels (0 when the miniature cannot say) and their
 * schedule into sched unless NULL. */
static void miniature_best(const mw_encoder *e, miniature *mi, uint32_t f0, uint32_t n,
                           double rel, int along_time, int64_t *bytes, uint32_t *levels,
                           mini_schedule *sched)
{
    int64_t b[MW_MAX_LEVELS + 1], best = -1;
    mini_schedule sc[MW_MAX_LEVELS + 1];
    memset(sc, 0, sizeof(sc));
    *levels = 0;
    *bytes = -1;
    if (rel <= 0)
        return;
    uint32_t l;
    for (l = 1; l <= e->s.levels; l++) {
        b[l] = miniature_bytes(e, mi, f0, n, rel, l, along_time, sched ? &sc[l] : NULL);
        if (b[l] < 0)
            break;
        if (best < 0 || b[l] < best)
            best = b[l];
    }
    for (uint32_t k = 1; l > e->s.levels && k <= e->s.levels; k++)
        if ((double)b[k] <= (double)best * (1 + LEVELS_TIE)) {
            *levels = k;
            *bytes = b[k];
            if (sched) {
                *sched = sc[k];
                memset(&sc[k], 0, sizeof(sc[k]));
            }
            break;
        }
    for (uint32_t k = 1; k <= e->s.levels; k++)
        schedule_free(&sc[k]);
}

/* Picks the levels of the segment's n buffered frames into *levels (the
 * setting's, unless choose_levels). */
static int choose_levels(mw_encoder *e, uint32_t n, uint32_t *levels)
{
    *levels = e->known_levels ? e->known_levels : e->s.levels;
    if (!e->choose_levels || e->known_levels || n < 8 || e->s.levels < 2)
        return MW_OK;
    miniature mi;
    if (miniature_build(e, &mi) < 0)
        return MW_ENOMEM;
    int64_t bytes;
    uint32_t best;
    double rel = relative_target(segment_target(e), miniature_diag(e, &mi, 0, n));
    miniature_best(e, &mi, 0, n, rel, 0, &bytes, &best, NULL);
    if (best)
        *levels = best;
    miniature_free(&mi);
    return MW_OK;
}

/*
 * Segments of the encoder's choosing. Motion that comes to rest (a cloth
 * that falls and settles, a character that stops) codes smaller as two
 * segments: the busy start alone, at a coarser error and its own levels,
 * and the calm rest, at a finer one, which is cheap there. The cloth cut
 * by hand at frame 32, half the squared error on each side: 12% smaller
 * at the same overall error (doc/results.md). A cut is considered at the
 * first of CUT_MIN, 2 CUT_MIN, 4 CUT_MIN ... frames where the rest of the
 * segment moves, on average per frame, at most 1/CUT_CALM of what its
 * start does, and at twice that; each is measured on the miniature with
 * the squared error shared as in cut_shares, and is a candidate if it
 * promises CUT_GAIN. The total squared error stays the segment's: the
 * overall error is what the setting asks.
 *
 * Which candidate, or the whole, is then a matter of streaming as well as
 * of size: the first frames of a segment wait for nodes that reach well
 * past them, so where a cut falls decides how early the stream is heavy.
 * Of the choices within CUT_STREAM_BAND of the smallest, the one whose
 * miniature plays in time order at the lowest rate without a wait, after
 * STREAM_STARTUP seconds of buffering, wins. On the cloth at rmse 1.5e-4
 * the cut at 32 is both 3% smaller and 17% easier to stream than at 16;
 * at 5.5e-4, 16 streams 11% easier at 2.5% more bytes (doc/codec.md).
 */
#define CUT_CALM 16
#define CUT_GAIN 0.03
#define CUT_MIN 16
#define CUT_STREAM_BAND 0.05
#define STREAM_STARTUP 1.0
static const double cut_shares[] = {0.3, 0.5, 0.7};
#define NSHARES (sizeof(cut_shares) / sizeof(cut_shares[0]))

/* The lowest rate, in bytes a second, at which a viewer receiving part a
 * and then part b (frames from offset on; NULL: none) plays them at fps,
 * starting STREAM_STARTUP seconds after the first byte, without a wait:
 * frame k is due at STREAM_STARTUP + k / fps. */
static double stall_free_rate(const mini_schedule *a, const mini_schedule *b, uint32_t offset,
                              double fps)
{
    double worst = 0;
    uint64_t done = 0; /* frames complete so far */
    for (int part = 0; part < 2; part++) {
        const mini_schedule *sc = part ? b : a;
        if (!sc || !sc->n)
            continue;
        int64_t base = part && a->n ? a->end[a->n - 1] : 0;
        uint64_t first = part ? offset : 0;
        for (size_t i = 0; i < sc->n; i++) {
            uint64_t c = first + sc->complete[i];
            if (c <= done)
                continue;
            /* frames done .. c - 1 complete here; the first of them is due first */
            double r = (double)(base + sc->end[i]) / (STREAM_STARTUP + (double)done / fps);
            worst = r > worst ? r : worst;
            done = c;
        }
    }
    return worst;
}

typedef struct cut_choice {
    int64_t bytes;     /* the miniature's */
    double rate;       /* its stall-free rate */
    uint32_t cut;      /* 0: the whole */
    double scale_a, scale_b;
    uint32_t levels[2];
} cut_choice;

/* A cut of the n buffered frames into *cut (0: none) with the error
 * scales and levels of the two parts. */
static int choose_cut(mw_encoder *e, uint32_t n, uint32_t *cut, double *scale_a,
                      double *scale_b, uint32_t levels[2])
{
    *cut = 0;
    *scale_a = *scale_b = 1.0;
    levels[0] = levels[1] = 0;
    if (!e->choose_levels || n < 4 * CUT_MIN)
        return MW_OK;
    miniature mi;
    if (miniature_build(e, &mi) < 0)
        return MW_ENOMEM;
    /* The motion of each frame: squared displacement from the one before. */
    double *energy = calloc(n, sizeof(*energy));
    if (!energy) {
        miniature_free(&mi);
        return MW_ENOMEM;
    }
    for (uint32_t f = 1; f < n; f++) {
        const float *a = e->buf + (size_t)(f - 1) * e->nch, *b = e->buf + (size_t)f * e->nch;
        for (uint32_t j = 0; j < mi.m; j++)
            for (int k = 0; k < 3; k++) {
                double d = (double)b[3 * (size_t)mi.pos[j] + k] - a[3 * (size_t)mi.pos[j] + k];
                energy[f] += d * d;
            }
    }
    uint32_t c = 0;
    for (uint32_t cand = CUT_MIN; cand <= n / 2 && !c; cand *= 2) {
        double before = 0, after = 0;
        for (uint32_t f = 1; f < cand; f++)
            before += energy[f];
        for (uint32_t f = cand; f < n; f++)
            after += energy[f];
        if (after / (n - cand) * CUT_CALM <= before / (cand - 1))
            c = cand;
    }
    free(energy);
    if (!c) {
        miniature_free(&mi);
        return MW_OK;
    }
    double want = segment_target(e), fps = (double)e->s.fps_num / e->s.fps_den;
    cut_choice opt[1 + 2 * NSHARES];
    size_t nopt = 0;
    mini_schedule sw = {0};
    int64_t whole;
    uint32_t lw;
    miniature_best(e, &mi, 0, n, relative_target(want, miniature_diag(e, &mi, 0, n)), 1, &whole,
                   &lw, &sw);
    levels[0] = lw; /* measured: no need to measure again */
    if (whole > 0)
        opt[nopt++] = (cut_choice){whole, stall_free_rate(&sw, NULL, 0, fps), 0, 1.0, 1.0, {lw, 0}};
    schedule_free(&sw);
    for (uint32_t cand = c; nopt && cand <= 2 * c && cand <= n / 2; cand *= 2) {
        /* Each part's levels are measured at the middle share, and kept at
         * the others: the error moves them less than the frames do. */
        uint32_t la = 0, lb = 0;
        double da = miniature_diag(e, &mi, 0, cand), db = miniature_diag(e, &mi, cand, n - cand);
        for (size_t k = 0; k < NSHARES; k++) {
            size_t i = (k + NSHARES / 2) % NSHARES; /* the middle share first */
            double sa = sqrt(cut_shares[i] * n / cand), sb = sqrt((1 - cut_shares[i]) * n / (n - cand));
            double ra = relative_target(want * sa, da), rb = relative_target(want * sb, db);
            mini_schedule pa = {0}, pb = {0};
            int64_t ba = -1, bb = -1;
            if (k == 0) {
                miniature_best(e, &mi, 0, cand, ra, 1, &ba, &la, &pa);
                miniature_best(e, &mi, cand, n - cand, rb, 1, &bb, &lb, &pb);
            } else if (la && lb && ra > 0 && rb > 0) {
                ba = miniature_bytes(e, &mi, 0, cand, ra, la, 1, &pa);
                bb = miniature_bytes(e, &mi, cand, n - cand, rb, lb, 1, &pb);
            }
            if (la && lb && ba >= 0 && bb >= 0 && (double)(ba + bb) < (double)whole * (1 - CUT_GAIN))
                opt[nopt++] = (cut_choice){ba + bb, stall_free_rate(&pa, &pb, cand, fps), cand,
                                           sa, sb, {la, lb}};
            schedule_free(&pa);
            schedule_free(&pb);
        }
    }
    miniature_free(&mi);
    if (nopt < 2)
        return MW_OK;
    int64_t smallest = opt[0].bytes;
    for (size_t i = 1; i < nopt; i++)
        smallest = opt[i].bytes < smallest ? opt[i].bytes : smallest;
    const cut_choice *pick = NULL;
    for (size_t i = 0; i < nopt; i++) {
        const cut_choice *o = &opt[i];
        if ((double)o->bytes > (double)smallest * (1 + CUT_STREAM_BAND))
            continue;
        if (!pick || o->rate < pick->rate || (o->rate == pick->rate && o->bytes < pick->bytes))
            pick = o;
    }
    if (pick->cut) {
        *cut = pick->cut;
        *scale_a = pick->scale_a;
        *scale_b = pick->scale_b;
        levels[0] = pick->levels[0];
        levels[1] = pick->levels[1];
    }
    return MW_OK;
}

static int encode_segment(mw_encoder *e)
{
    uint32_t n = e->nbuf;
    int err = choose_levels(e, n, &e->seg_levels);
    if (err < 0 || (err = prepare_layout(e, n, e->seg_levels)) < 0)
        return err;
    memset(e->step_class, STEP_UNIT, e->layout.count);
    if (e->layout.count > e->buf_rows) {
        float *nb = mw_bigbuf_realloc(e->buf, (size_t)e->layout.count * e->nch * sizeof(float));
        if (!nb)
            return MW_ENOMEM;
        e->buf = nb;
        e->buf_rows = e->layout.count;
    }
    /* Segments after the first start from their own key, coded here against
     * nothing, so that decoding can begin at any segment. */
    double base = 0.0, threshold = 0.0;
    if (e->seg_index > 0)
        emit_key(e, e->buf, 0.0);
    if ((err = transform_segment(e)) < 0)
        return err;
    choose_quantiser(e, &base, &threshold);
    /* The predictive quantiser leaves the rows quantised; otherwise (the
     * paper profile, or it could not run) they are quantised here. */
    if (!e->quantised)
        quantize_segment(e, base, threshold);
    int64_t bytes = packetize(e, base, threshold, 0);
    e->quantised = 0;
    if (bytes < 0)
        return MW_ENOMEM;
    e->seg_index++;
    e->seg_start += n;
    e->nbuf = 0;
    return e->error ? MW_ENOMEM : MW_OK;
}

/* Codes the buffered frames: as one segment, or cut in two (choose_cut).
 * The first part is coded from a copy, so that its coefficient rows, a
 * few more than its frames, cannot overwrite the second part's frames;
 * those then move to the front of the buffer. */
static int encode_buffered(mw_encoder *e)
{
    uint32_t n = e->nbuf, cut, levels[2];
    double sa, sb;
    int err = choose_cut(e, n, &cut, &sa, &sb, levels);
    if (err < 0)
        return err;
    e->known_levels = levels[0];
    if (!cut) {
        err = encode_segment(e);
        e->known_levels = 0;
        return err;
    }
    float *all = e->buf, *part = mw_bigbuf_alloc((size_t)cut * e->nch * sizeof(float));
    size_t all_rows = e->buf_rows;
    if (!part)
        return MW_ENOMEM;
    memcpy(part, all, (size_t)cut * e->nch * sizeof(float));
    e->buf = part;
    e->buf_rows = cut;
    e->nbuf = cut;
    e->error_scale = sa;
    err = encode_segment(e);
    free(e->buf); /* encode_segment may have grown it */
    e->buf = all;
    e->buf_rows = all_rows;
    if (err == MW_OK) {
        memmove(all, all + (size_t)cut * e->nch, (size_t)(n - cut) * e->nch * sizeof(float));
        e->nbuf = n - cut;
        e->error_scale = sb;
        e->known_levels = levels[1];
        err = encode_segment(e);
    }
    e->error_scale = 1.0;
    e->known_levels = 0;
    return err;
}

static void emit_header(mw_encoder *e, const float *frame0)
{
    mw_bytes topo, key, b;
    mw_bytes_init(&topo);
    mw_bytes_init(&key);
    mw_bytes_init(&b);
    if (mw_topology_write(&topo, e->topo.nv, e->topo.tris, e->topo.nt) < 0)
        e->error = 1;
    int kerr = mw_key_write(&key, &e->topo, e->ctab, frame0, key_step(e, 0.0), e->key);
    if (kerr == MW_EINVAL) { /* grid too fine for this range: send it exactly */
        key.size = 0;
        kerr = mw_key_write(&key, &e->topo, e->ctab, frame0, 0.0, e->key);
    }
    if (kerr < 0)
        e->error = 1;
    mw_header h = {0};
    h.profile = e->s.profile;
    h.prefilter = e->s.prefilter;
    h.order = e->s.order;
    h.levels = e->s.levels;
    h.nv = e->topo.nv;
    h.nt = e->topo.nt;
    h.total_frames = e->s.total_frames;
    /* Whole-animation mode still cuts at the longest segment the format
     * allows; the header says so when that can happen. */
    h.segment_frames = e->s.segment_frames;
    if (!h.segment_frames && (!e->s.total_frames || e->s.total_frames > MW_MAX_SEGMENT_FRAMES))
        h.segment_frames = MW_MAX_SEGMENT_FRAMES;
    h.fps_num = e->s.fps_num;
    h.fps_den = e->s.fps_den;
    h.topology = topo.buf;
    h.topology_size = topo.size;
    h.key = key.buf;
    h.key_size = key.size;
    mw_header_write(&b, &h);
    if (topo.error || key.error)
        e->error = 1;
    mw_bytes_free(&topo);
    mw_bytes_free(&key);
    mw_packet meta = {0};
    meta.type = MW_PACKET_HEADER;
    meta.last_frame = e->s.total_frames ? e->s.total_frames - 1 : 0;
    meta.sync = 1;
    enqueue(e, &b, &meta);
}

int mw_encoder_send_frame(mw_encoder *e, const float *xyz)
{
    if (!e || !xyz)
        return MW_EINVAL;
    if (e->finished)
        return MW_ESTATE;
    if (e->error)
        return MW_ENOMEM;
    if (e->s.total_frames && e->frames_in >= e->s.total_frames)
        return MW_EINVAL;
    for (size_t i = 0; i < e->nch; i++)
        if (!isfinite(xyz[i]))
            return MW_EINVAL;
    if (e->nbuf >= e->buf_rows) {
        /* Room for the frames and for the node rows of a full segment,
         * whichever is more: growing it later would copy it (realloc does
         * not always move pages). An animation of unknown length grows. */
        size_t rows = (size_t)e->seg_len;
        if (e->s.total_frames == 0 && e->s.segment_frames == 0) {
            rows = e->buf_rows ? e->buf_rows * 2 : 256;
        } else {
            int err = prepare_layout(e, e->seg_len, e->s.levels);
            if (err < 0)
                return err;
            if (e->layout.count > rows)
                rows = e->layout.count;
        }
        float *nb = mw_bigbuf_realloc(e->buf, rows * e->nch * sizeof(float));
        if (!nb)
            return MW_ENOMEM;
        e->buf = nb;
        e->buf_rows = rows;
    }
    float *row = e->buf + (size_t)e->nbuf * e->nch;
    for (uint32_t r = 0; r < e->topo.nv; r++) {
        uint32_t v = e->topo.order[r];
        for (int a = 0; a < 3; a++) {
            float p = xyz[3 * (size_t)v + a];
            row[3 * (size_t)r + a] = p;
            if (p < e->bmin[a]) e->bmin[a] = p;
            if (p > e->bmax[a]) e->bmax[a] = p;
        }
    }
    if (e->frames_in == 0)
        emit_header(e, row);
    e->nbuf++;
    e->frames_in++;
    if (e->nbuf == e->seg_len)
        return encode_buffered(e);
    return e->error ? MW_ENOMEM : MW_OK;
}

int mw_encoder_finish(mw_encoder *e)
{
    if (!e)
        return MW_EINVAL;
    if (e->finished)
        return MW_ESTATE;
    e->finished = 1;
    /* Fewer frames than total_frames announced is allowed (a live source
     * stopped early): the END packet carries the real count. */
    if (e->frames_in == 0)
        return MW_EINVAL;
    int err = MW_OK;
    if (e->nbuf)
        err = encode_buffered(e);
    if (err < 0)
        return err;
    mw_bytes b;
    mw_bytes_init(&b);
    mw_end_write(&b, e->frames_in);
    mw_packet meta = {0};
    meta.type = MW_PACKET_END;
    meta.segment = e->seg_index;
    meta.first_frame = meta.last_frame = e->frames_in - 1;
    meta.frames_complete = e->frames_in;
    enqueue(e, &b, &meta);
    e->ended = 1;
    free(e->buf);
    e->buf = NULL;
    e->buf_rows = 0;
    return e->error ? MW_ENOMEM : MW_OK;
}
