/*
 * The encoder: frames in, packets out. encoder_internal.h maps the stages.
 *
 * Frames are buffered until a segment is full (or the input ends), in the
 * vertex traversal order of topology.c. The planner (plan.c) then decides
 * how the buffered frames are coded, in one segment or cut in two, and
 * segment.c codes each: pre-filtered against its key, transformed along
 * time, quantised, cut into packets. The buffer is reused in place for the
 * coefficients and their quantised values, so encoder memory is about
 * V x segment length: the raw frames of a segment (or its node rows, a few
 * more than its frames) plus the coder's work buffers.
 */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "common/bigbuf.h"
#include "common/bitio.h"
#include "common/cores.h"
#include "common/format.h"
#include "common/packet.h"
#include "encode/encoder_internal.h"

typedef struct queued {
    uint8_t *data;
    size_t size;
    mw_packet meta;
} queued;

struct mw_encoder {
    mw_encoder_settings s;
    mw_topology topo;
    mw_coeftables *ctab;   /* the coefficient coder's prediction tables */
    mw_segenc sc;          /* codes the segments */
    size_t nch;            /* 3 * V */
    uint32_t seg_len;      /* frames per segment */
    int plan_segments;     /* measure each segment's levels and cuts (plan.c) */

    float *buf;            /* the buffered frames, then the segment's rows (segment.c) */
    size_t buf_rows;
    uint32_t nbuf;         /* frames buffered */
    float *key;            /* the current segment's key, as the decoder has it */
    uint64_t frames_in;
    uint32_t seg_index;
    uint64_t seg_start;
    float bmin[3], bmax[3];

    mw_enc_pool *pool;     /* threads.c; NULL with threads 1 */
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
    s->threads = 1;
}

void mw_encoder_paper_settings(mw_encoder_settings *s)
{
    mw_encoder_default_settings(s);
    s->profile = MW_PROFILE_PAPER;
    s->prefilter = MW_PREFILTER_VELOCITY;
    s->keep = 0.1;
    s->levels = MW_MAX_LEVELS;
}

void mw_encoder_close(mw_encoder **penc)
{
    if (!penc || !*penc)
        return;
    mw_encoder *e = *penc;
    mw_enc_pool_stop(&e->pool); /* its workers use the mesh and e->sc */
    mw_segenc_free(&e->sc); /* before the tables its quantiser uses */
    mw_coeftables_free(&e->ctab);
    mw_topology_free(&e->topo);
    free(e->buf);
    free(e->key);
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
    if (mw_encoder_settings_check(s, NULL) < 0 || num_vertices == 0 || num_vertices > (1u << 30) ||
        (num_triangles && !triangles))
        return MW_EINVAL;
    mw_encoder *e = calloc(1, sizeof(*e));
    if (!e)
        return MW_ENOMEM;
    e->s = *s;
    if (!e->s.levels) {
        /* The default profile measures what suits each segment when it
         * has an error to aim at (a bit rate leaves nothing to compare). */
        e->plan_segments = e->s.profile == MW_PROFILE_DEFAULT && e->s.bpfv == 0;
        e->s.levels = e->s.profile == MW_PROFILE_PAPER ? MW_MAX_LEVELS : MW_LEVELS_DEFAULT;
    }
    int err = mw_topology_build(&e->topo, num_vertices, triangles, num_triangles);
    if (err < 0) {
        free(e);
        return err;
    }
    if (mw_coeftables_build(&e->ctab, &e->topo) < 0) {
        mw_encoder_close(&e);
        return MW_ENOMEM;
    }
    mw_segenc_init(&e->sc, &e->s, &e->topo, e->ctab);
    e->nch = (size_t)num_vertices * 3;
    e->seg_len = s->segment_frames ? s->segment_frames : MW_MAX_SEGMENT_FRAMES;
    if (s->segment_frames == 0 && s->total_frames && s->total_frames < e->seg_len)
        e->seg_len = (uint32_t)s->total_frames;
    e->key = malloc(e->nch * sizeof(float));
    if (!e->key) {
        mw_encoder_close(&e);
        return MW_ENOMEM;
    }
    for (int a = 0; a < 3; a++) {
        e->bmin[a] = INFINITY;
        e->bmax[a] = -INFINITY;
    }
    unsigned threads = mw_threads_resolve(e->s.threads);
    /* Without workers (none could start) it codes as with threads 1: the
     * same packets. */
    if (threads > 1 && mw_enc_pool_start(&e->pool, &e->s, &e->topo, e->plan_segments, &e->sc,
                                         threads - 1) < 0)
        e->pool = NULL;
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

/* The segment coder's sink: packets go to the queue. */
static int queue_packet(void *ctx, mw_bytes *b, const mw_packet *meta)
{
    mw_encoder *e = ctx;
    enqueue(e, b, meta);
    return e->error ? MW_ENOMEM : MW_OK;
}

/* With threads: the packets of the batches coded so far to the queue,
 * waiting until at most keep are left. A batch that failed makes the
 * encoder fail. */
static int collect(mw_encoder *e, unsigned keep)
{
    if (!e->pool)
        return MW_OK;
    int err = mw_enc_pool_collect(e->pool, keep, queue_packet, e, &e->seg_index);
    if (err < 0)
        e->error = 1;
    return err < 0 ? err : e->error ? MW_ENOMEM : MW_OK;
}

int mw_encoder_get_packet(mw_encoder *e, mw_packet *pkt)
{
    if (!e || !pkt)
        return MW_EINVAL;
    free(e->current);
    e->current = NULL;
    if (e->error)
        return MW_ENOMEM;
    int err = collect(e, UINT32_MAX);
    if (err < 0)
        return err;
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

/* ---- segments ---- */

int mw_enc_batch_plan(const mw_encoder_settings *s, const mw_topology *t, int measure,
                      mw_enc_batch *b)
{
    return mw_enc_plan(s, t, b->buf, b->n, b->diag, measure, &b->plan);
}

/* Codes the first part->frames frames of *buf as segment index. */
static int encode_part(const mw_encoder_settings *s, mw_segenc *sc, const mw_enc_batch *b,
                       const mw_part_plan *part, uint32_t index, uint64_t start, float **buf,
                       size_t *rows, mw_packet_sink sink, void *sink_ctx)
{
    mw_segment seg = {.index = index, .start = start, .frames = part->frames,
                      .levels = part->levels, .target = s->rmse * b->diag * part->error_scale,
                      .diag = b->diag, .code_key = index > 0};
    return mw_segenc_encode(sc, &seg, buf, rows, b->key, sink, sink_ctx);
}

/* As one segment, or cut in two. The first part is coded from a copy, so
 * that its coefficient rows, a few more than its frames, cannot overwrite
 * the second part's frames; those then move to the front of the buffer. */
int mw_enc_batch_code(const mw_encoder_settings *s, mw_segenc *sc, mw_enc_batch *b,
                      mw_packet_sink sink, void *sink_ctx)
{
    const mw_plan *plan = &b->plan;
    if (plan->parts == 1)
        return encode_part(s, sc, b, &plan->part[0], b->index, b->start, &b->buf, &b->rows, sink,
                           sink_ctx);
    size_t nch = (size_t)sc->topo->nv * 3;
    uint32_t cut = plan->part[0].frames;
    float *part = mw_bigbuf_alloc((size_t)cut * nch * sizeof(float));
    size_t part_rows = cut;
    if (!part)
        return MW_ENOMEM;
    memcpy(part, b->buf, (size_t)cut * nch * sizeof(float));
    int err = encode_part(s, sc, b, &plan->part[0], b->index, b->start, &part, &part_rows, sink,
                          sink_ctx);
    free(part); /* the segment coder may have grown it */
    if (err < 0)
        return err;
    memmove(b->buf, b->buf + (size_t)cut * nch, (size_t)(b->n - cut) * nch * sizeof(float));
    return encode_part(s, sc, b, &plan->part[1], b->index + 1, b->start + cut, &b->buf, &b->rows,
                       sink, sink_ctx);
}

/* Codes the buffered frames as the planner says, here or, with threads,
 * by the pool (the buffer goes with the batch). */
static int encode_buffered(mw_encoder *e)
{
    /* A box with extent under the one errors are relative to could not
     * meet the error asked for (a box of none is coded exactly). */
    double extent = mw_enc_box_extent(e->bmin, e->bmax);
    if (extent > 0 && extent < MW_EXTENT_MIN)
        return MW_ERANGE;
    mw_enc_batch b = {.buf = e->buf, .rows = e->buf_rows, .n = e->nbuf,
                      .diag = mw_enc_box_diag(e->bmin, e->bmax), .start = e->seg_start,
                      .index = e->seg_index, .key = e->key};
    e->nbuf = 0;
    if (e->pool) {
        int err = collect(e, mw_enc_pool_room(e->pool));
        /* Its own key: a later segment's is written while this one's is read. */
        if (err < 0 || !(b.key = malloc(e->nch * sizeof(float))))
            return err < 0 ? err : MW_ENOMEM;
        memcpy(b.key, e->key, e->nch * sizeof(float));
        e->buf = NULL;
        e->buf_rows = 0;
        e->seg_start += b.n;
        mw_enc_pool_submit(e->pool, &b, e->seg_index);
        return collect(e, UINT32_MAX);
    }
    int err = mw_enc_batch_plan(&e->s, &e->topo, e->plan_segments, &b);
    if (err >= 0)
        err = mw_enc_batch_code(&e->s, &e->sc, &b, queue_packet, e);
    e->buf = b.buf; /* grown, maybe */
    e->buf_rows = b.rows;
    if (err < 0)
        return err;
    e->seg_index = b.index + b.plan.parts;
    e->seg_start += b.n;
    return e->error ? MW_ENOMEM : MW_OK;
}

static void emit_header(mw_encoder *e, const float *frame0)
{
    mw_bytes topo, b;
    mw_bytes_init(&topo);
    mw_bytes_init(&b);
    if (mw_topology_write(&topo, e->topo.nv, e->topo.tris, e->topo.nt) < 0)
        e->error = 1;
    if (mw_enc_header_write(&b, &e->s, &e->topo, e->ctab, &topo, frame0,
                            mw_enc_box_diag(e->bmin, e->bmax), e->key) < 0)
        e->error = 1;
    mw_bytes_free(&topo);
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
        if (!(fabsf(xyz[i]) <= (float)MW_POSITION_MAX))
            return isfinite(xyz[i]) ? MW_ERANGE : MW_EINVAL;
    if (e->nbuf >= e->buf_rows) {
        /* Room for the frames and for the node rows of a full segment,
         * whichever is more: growing it later would copy it (realloc does
         * not always move pages). An animation of unknown length grows. */
        size_t rows = (size_t)e->seg_len;
        if (e->s.total_frames == 0 && e->s.segment_frames == 0) {
            rows = e->buf_rows ? e->buf_rows * 2 : 256;
        } else {
            size_t nodes;
            int err = mw_segenc_rows(&e->sc, e->seg_len, e->s.levels, &nodes);
            if (err < 0)
                return err;
            if (nodes > rows)
                rows = nodes;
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
    if (err >= 0)
        err = collect(e, 0);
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
