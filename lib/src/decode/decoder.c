/*
 * The decoder's public API: settings, the header, packets in (KEY and
 * NODES to their segments, chained packets to wait for their reference),
 * frames out in display order. decoder_internal.h describes how frames are
 * rebuilt and which file does what.
 */
#include <stdlib.h>
#include <string.h>

#include "common/bigbuf.h"
#include "common/bitio.h"
#include "common/cores.h"
#include "common/packet.h"
#include "decode/conceal.h"
#include "decode/decoder_internal.h"
#include "decode/nodes.h"
#include "decode/refs.h"
#include "decode/segments.h"
#include "decode/synth.h"
#include "decode/threads.h"
#include "dsp/cpu.h"
#include "dsp/dsp.h"
#include "entropy/coefcode.h"
#include "entropy/keyframe.h"
#include "entropy/topology.h"

void mw_decoder_default_settings(mw_decoder_settings *s)
{
    memset(s, 0, sizeof(*s));
    s->max_vertices = 1u << 22;
    s->max_triangles = 1u << 23;
    s->max_memory = (uint64_t)1 << 30;
    s->threads = 1;
}

int mw_decoder_open(mw_decoder **out, const mw_decoder_settings *s)
{
    *out = NULL;
    if (s && s->threads > MW_THREADS_MAX)
        return MW_EINVAL;
    mw_decoder *d = calloc(1, sizeof(*d));
    if (!d)
        return MW_ENOMEM;
    if (s)
        d->s = *s;
    else
        mw_decoder_default_settings(&d->s);
    d->threads = mw_threads_resolve(d->s.threads);
    mw_slab_init(&d->blocks, BLOCK_VALUES * sizeof(float));
    mw_dsp_init(&d->dsp, mw_cpu_flags() & ~d->s.cpu_flags_off);
    *out = d;
    return MW_OK;
}

static void drop_header(mw_decoder *d)
{
    mw_dec_pool_stop(&d->pool); /* its workers read the topology */
    mw_dec_chain_free(d);
    mw_dec_segments_drop(d);
    mw_slab_drain(&d->blocks);
    mw_dec_layouts_free(d);
    mw_topology_free(&d->topo);
    mw_coeftables_free(&d->ctab);
    free(d->header_bytes);
    free(d->tris);
    free(d->key0);
    free(d->frame);
    free(d->batch);
    d->batch = NULL;
    d->batch_count = 0;
    mw_dec_conceal_free(d);
    free(d->tmp_p);
    free(d->tmp_v);
    d->header_bytes = NULL;
    d->tris = NULL;
    d->key0 = d->frame = NULL;
    d->tmp_p = d->tmp_v = NULL;
    d->have_header = 0;
}

/* Takes the packets queued for the workers, as if each had been taken when
 * it was sent: what follows sees the state it would see without threads. */
static void drain(mw_decoder *d)
{
    if (d->pool)
        mw_dec_pool_drain(d->pool);
}

/* Everything of the stream but its header; the errors owed stay. */
static void reset_stream(mw_decoder *d)
{
    drain(d);
    mw_dec_chain_drop(d);
    mw_dec_segments_drop(d);
    d->batch_count = 0;
    d->out_set = 0;
    d->out_pos = 0;
    d->complete = 0;
    d->ended = 0;
    d->end_total = 0;
    d->nhist = 0;
}

void mw_decoder_reset(mw_decoder *d)
{
    if (!d)
        return;
    reset_stream(d);
    d->nerrs = 0; /* owed for packets the caller has just abandoned */
}

void mw_decoder_close(mw_decoder **pd)
{
    if (!pd || !*pd)
        return;
    mw_decoder *d = *pd;
    drop_header(d);
    free(d->segs);
    mw_slab_drain(&d->blocks);
    free(d);
    *pd = NULL;
}

/* ---- header ---- */

static int take_one(mw_decoder *d, const uint8_t *data, size_t size);

static int take_header(mw_decoder *d, const uint8_t *data, size_t size)
{
    if (d->have_header && size == d->header_size && memcmp(data, d->header_bytes, size) == 0)
        return MW_OK; /* a repeat, as RTP sends it */
    mw_header h;
    int err = mw_header_read(data, size, &h);
    if (err < 0)
        return err;
    if (h.nv > d->s.max_vertices || h.nt > d->s.max_triangles)
        return MW_ELIMIT;
    /* A different header starts a new stream. */
    drop_header(d);
    reset_stream(d); /* what the old stream's packets failed is still owed */
    d->header_bytes = malloc(size);
    d->tris = malloc(((size_t)h.nt * 3 + 1) * sizeof(*d->tris));
    d->nch = (size_t)h.nv * 3;
    d->nblocks = (h.nv + BLOCK_VERTS - 1) / BLOCK_VERTS;
    d->key0 = malloc(d->nch * sizeof(float));
    size_t frame_bytes = (size_t)d->nblocks * BLOCK_VALUES * sizeof(float);
    d->frame = mw_bigbuf_alloc(frame_bytes);
    d->batch_frames = BATCH_BYTES / frame_bytes;
    d->batch_frames = d->batch_frames > BATCH_FRAMES ? BATCH_FRAMES
                    : d->batch_frames < 1 ? 1 : d->batch_frames;
    d->batch = mw_bigbuf_alloc(frame_bytes * d->batch_frames);
    if (!d->header_bytes || !d->tris || !d->key0 || !d->frame || !d->batch) {
        drop_header(d);
        return MW_ENOMEM;
    }
    memcpy(d->header_bytes, data, size);
    d->header_size = size;
    if ((err = mw_header_read(d->header_bytes, size, &d->h)) < 0 ||
        (err = mw_topology_read(d->h.topology, d->h.topology_size, h.nv, h.nt, d->tris)) < 0 ||
        (err = mw_topology_build(&d->topo, h.nv, d->tris, h.nt)) < 0) {
        drop_header(d);
        return err == MW_EINVAL ? MW_ECORRUPT : err;
    }
    /* The workers build their tables while this thread builds its own and
     * reads the key. Without workers (none would start) it decodes as with
     * threads 1. */
    if (d->threads > 1 && mw_dec_pool_start(&d->pool, d, d->threads - 1, take_one) < 0)
        d->pool = NULL;
    if ((err = mw_coeftables_build(&d->ctab, &d->topo)) < 0) {
        drop_header(d);
        return err;
    }
    mw_reader r;
    mw_reader_init(&r, d->h.key, d->h.key_size);
    if ((err = mw_key_read(&r, &d->topo, d->ctab, d->h.version, d->key0)) < 0) {
        drop_header(d);
        return err;
    }
    if (d->h.prefilter != MW_PREFILTER_POSITION) {
        d->tmp_p = malloc(d->nch * sizeof(double));
        d->tmp_v = malloc(d->nch * sizeof(double));
        if (!d->tmp_p || !d->tmp_v) {
            drop_header(d);
            return MW_ENOMEM;
        }
    }
    d->have_header = 1;
    return MW_OK;
}

int mw_decoder_get_info(mw_decoder *d, mw_stream_info *info)
{
    if (!d || !info)
        return MW_EINVAL;
    if (!d->have_header)
        return MW_EAGAIN;
    drain(d); /* an END queued has the frame count */
    memset(info, 0, sizeof(*info));
    info->format_version = d->h.version;
    info->profile = d->h.profile;
    info->prefilter = d->h.prefilter;
    info->order = d->h.order;
    info->num_vertices = d->h.nv;
    info->num_triangles = d->h.nt;
    info->triangles = d->tris;
    info->total_frames = mw_dec_known_total(d);
    info->segment_frames = d->h.segment_frames;
    info->fps_num = d->h.fps_num;
    info->fps_den = d->h.fps_den;
    info->levels = d->h.levels;
    info->concealed_keys = d->concealed_keys;
    info->concealed_nodes = d->concealed_nodes;
    info->concealed_frames = d->concealed_frames;
    return MW_OK;
}

/* A KEY or NODES packet. WAIT_FOR_REF for a chained packet that must wait
 * (never with conceal). */
static int take_packet(mw_decoder *d, const uint8_t *data, size_t size, int conceal,
                       const int32_t *stand)
{
    mw_packet_head p;
    int err = mw_packet_head_read(data, size, d->h.version, &p);
    if (err < 0)
        return err;
    dseg *g;
    if ((err = mw_dec_segment_get(d, &p, &g)) < 0)
        return err == MW_EAGAIN ? MW_OK : err;
    if (!d->out_set) {
        d->out_set = 1;
        d->out_pos = g->start;
    }
    if (p.type == MW_PACKET_KEY) {
        if (p.segment != 0 && (!g->key || g->key_guessed)) {
            float *key = malloc(d->nch * sizeof(float));
            mw_reader r;
            mw_reader_init(&r, p.body, p.body_size);
            if (!key)
                return MW_ENOMEM;
            if ((err = mw_key_read(&r, &d->topo, d->ctab, d->h.version, key)) < 0) {
                free(key);
                return err; /* a guess made for the lost KEY stays */
            }
            mw_dec_conceal_key_arrived(d, g);
            g->key = key;
        }
        return MW_OK;
    }
    return mw_dec_take_nodes(d, g, &p, conceal, stand);
}

/* Decodes the waiting packets whose references have come, until none has. */
static void pending_retry(mw_decoder *d)
{
    int progress = 1;
    while (progress) {
        progress = 0;
        for (unsigned i = 0; i < d->npending;) {
            if (take_packet(d, d->pending[i].data, d->pending[i].size, 0, NULL) == WAIT_FOR_REF) {
                i++;
                continue;
            }
            mw_dec_pending_remove(d, i); /* decoded, or dropped as a late or bad one */
            progress = 1;
        }
    }
}

/* Decodes with stand-in references the waiting packets that touch frames
 * up to `upto`, earliest first: their references are not coming in time. */
static void pending_conceal(mw_decoder *d, uint64_t upto)
{
    for (;;) {
        unsigned pick = d->npending;
        for (unsigned i = 0; i < d->npending; i++)
            if (d->pending[i].first_frame <= upto &&
                (pick == d->npending || d->pending[i].first_frame < d->pending[pick].first_frame))
                pick = i;
        if (pick == d->npending)
            return;
        take_packet(d, d->pending[pick].data, d->pending[pick].size, 1, d->pending[pick].stand);
        mw_dec_pending_remove(d, pick);
        pending_retry(d);
    }
}

/* Keeps a chained packet until its reference comes; when the list is full
 * the earliest waiting packets give up. */
static int pending_add(mw_decoder *d, const uint8_t *data, size_t size)
{
    mw_packet_head p;
    if (mw_packet_head_read(data, size, d->h.version, &p) < 0)
        return MW_ECORRUPT;
    /* A quarter of the caller's memory bound at most, and 64 MiB. */
    size_t cap = d->s.max_memory / 4 < MAX_PENDING_BYTES ? (size_t)(d->s.max_memory / 4)
                                                         : MAX_PENDING_BYTES;
    if (size > cap / 2) /* too big to keep: decode it as it is */
        return take_packet(d, data, size, 1, NULL);
    while (d->npending && (d->npending == MAX_PENDING || d->pending_bytes + size > cap)) {
        unsigned first = 0;
        for (unsigned i = 1; i < d->npending; i++)
            if (d->pending[i].first_frame < d->pending[first].first_frame)
                first = i;
        pending_conceal(d, d->pending[first].first_frame);
    }
    return mw_dec_pending_keep(d, data, size, &p);
}

/* A packet after the header, as it is sent or, with workers, in its turn. */
static int take_one(mw_decoder *d, const uint8_t *data, size_t size)
{
    if (data[0] == MW_PACKET_END) {
        uint64_t total;
        if (mw_end_read(data, size, &total) < 0 ||
            (d->h.total_frames && total > d->h.total_frames))
            return MW_ECORRUPT;
        d->end_total = total;
        return MW_OK;
    }
    int err = take_packet(d, data, size, 0, NULL);
    if (err == WAIT_FOR_REF)
        err = pending_add(d, data, size);
    else if (err == MW_OK && d->npending)
        pending_retry(d);
    if (err < 0)
        return err;
    mw_dec_update_complete(d);
    return MW_OK;
}

int mw_decoder_send_packet(mw_decoder *d, const uint8_t *data, size_t size)
{
    if (!d || (!data && size))
        return MW_EINVAL;
    if (size == 0)
        return MW_ECORRUPT;
    if (data[0] == MW_PACKET_HEADER)
        return take_header(d, data, size);
    if (!d->have_header)
        return MW_EAGAIN;
    if (d->pool)
        return mw_dec_pool_send(d->pool, data, size);
    return take_one(d, data, size);
}

int mw_decoder_flush(mw_decoder *d)
{
    if (!d)
        return MW_EINVAL;
    if (d->pool)
        mw_dec_pool_drain(d->pool);
    return mw_dec_report(d);
}

/* ---- frames ---- */

/* The queries below see every packet sent, taken: they drain the workers'
 * queue first, which changes the decoder but not what it answers. */
uint64_t mw_decoder_frames_complete(const mw_decoder *cd)
{
    mw_decoder *d = (mw_decoder *)cd;
    if (!d)
        return 0;
    drain(d);
    return d->complete;
}

uint64_t mw_decoder_frames_known(const mw_decoder *cd)
{
    mw_decoder *d = (mw_decoder *)cd;
    if (!d || !d->have_header)
        return 0;
    drain(d);
    uint64_t total = mw_dec_known_total(d);
    if (total)
        return total;
    uint64_t known = 0;
    for (size_t i = 0; i < d->nsegs; i++)
        if (d->segs[i]->start + d->segs[i]->n > known)
            known = d->segs[i]->start + d->segs[i]->n;
    return known > d->complete ? known : d->complete;
}

int mw_decoder_get_frame(mw_decoder *d, mw_frame_mode mode, float *xyz, uint64_t *frame)
{
    if (!d || !xyz)
        return MW_EINVAL;
    if (!d->have_header)
        return MW_EAGAIN;
    drain(d);
    uint64_t total = mw_dec_known_total(d);
    if (!d->out_set)
        return d->ended ? MW_EEOF : MW_EAGAIN;
    if (total && d->out_pos >= total)
        return MW_EEOF;
    /* Playing on: what waits for a reference and is due now gives up. */
    if (mode == MW_FRAME_BEST_EFFORT && d->npending) {
        pending_conceal(d, d->out_pos);
        mw_dec_update_complete(d);
    }
    dseg *g = mw_dec_segment_find(d, d->out_pos);
    uint32_t t = g ? (uint32_t)(d->out_pos - g->start) : 0;
    int complete = g && g->key && t < mw_dec_segment_complete(g);
    if (mode == MW_FRAME_COMPLETE && !complete)
        return d->ended ? MW_EEOF : MW_EAGAIN;
    /* Best effort: a frame known to exist is always produced. */
    if (!complete && !g && d->out_pos >= mw_decoder_frames_known(d))
        return d->ended ? MW_EEOF : MW_EAGAIN;
    /* Best effort: what is lost and due now is predicted. */
    if (!complete && g) {
        int err = g->key ? MW_OK : mw_dec_conceal_key(d, g);
        if (err < 0 || (err = mw_dec_conceal_nodes(d, g, t)) < 0)
            return err;
    }
    if (g) {
        const float *fr = mw_dec_synth_frame(d, g, t);
        if (!fr)
            return MW_ENOMEM;
        for (uint32_t r = 0; r < d->h.nv; r++) {
            uint32_t v = d->topo.order[r];
            memcpy(xyz + 3 * (size_t)v, fr + 3 * (size_t)r, 3 * sizeof(float));
        }
    } else {
        /* Nothing of this segment: the last motion carried on. */
        mw_dec_conceal_frame(d, xyz);
    }
    if (mw_dec_conceal_note(d, g, t, complete, xyz) < 0)
        return MW_ENOMEM;
    if (frame)
        *frame = d->out_pos;
    d->out_pos++;
    mw_dec_release(d);
    mw_dec_update_complete(d);
    return MW_OK;
}

int mw_decoder_seek(mw_decoder *d, uint64_t frame)
{
    if (!d)
        return MW_EINVAL;
    drain(d);
    if (d->out_set && frame < d->out_pos) {
        dseg *g = mw_dec_segment_find(d, frame);
        if (!g || frame - g->start < g->freed_below ||
            (d->h.prefilter != MW_PREFILTER_POSITION && frame - g->start + 1 < g->acc_pos))
            return MW_EINVAL;
    }
    if (frame != d->out_pos)
        d->nhist = 0; /* the frames before are not the ones output */
    d->out_pos = frame;
    d->out_set = 1;
    mw_dec_release(d);
    return MW_OK;
}

void mw_decoder_end(mw_decoder *d)
{
    if (!d)
        return;
    drain(d);
    d->ended = 1;
    /* What still waits for a reference will not get it. */
    if (d->npending) {
        pending_conceal(d, UINT64_MAX);
        mw_dec_update_complete(d);
    }
}
