/*
 * The decoder: packets in, frames out, in display order.
 *
 * A frame is rebuilt directly from the nodes whose support covers it (the
 * per-frame term lists of order.c), not by running the synthesis cascade
 * over the whole segment. So:
 *  - the decoder holds only the nodes at the frontier: a node is freed as
 *    soon as output has passed its support, and memory stays about
 *    V x (nodes alive), whatever the length of the animation;
 *  - a frame can be rebuilt at any time from what has arrived (missing
 *    nodes count as zero), which is the "play" strategy, and a complete frame
 *    is summed over the same terms in the same order whatever else arrived,
 *    so it is bit-identical in every decode.
 * A node's values are held in blocks of BLOCK_VERTS vertices, and a block
 * that is zero throughout is not held at all: a frame is summed block by
 * block (the block of output stays in cache while every term is added to
 * it) over the blocks that exist, so that the work and the memory follow
 * the coefficients that are nonzero, not V x nodes.
 * Integrating pre-filters (velocity, acceleration) keep a running sum,
 * advanced over complete frames only; a best-effort frame ahead of it sums
 * the best-effort samples from there.
 */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "common/bigbuf.h"
#include "common/bitio.h"
#include "common/packet.h"
#include "entropy/coefcode.h"
#include "entropy/keyframe.h"
#include "entropy/topology.h"
#include "quant/quant.h"
#include "transform/order.h"

/* Vertices per block of node values: 3 KiB of floats, small enough that an
 * output block and the block being added stay in L1. */
#define BLOCK_VERTS 256
#define BLOCK_VALUES (BLOCK_VERTS * 3)
/* Complete frames are summed up to BATCH_FRAMES at a time, block by block,
 * so that a block of a node is fetched from memory once for all the frames
 * of the batch that use it, not once per frame: the sums are bound by
 * memory bandwidth. The batch buffer is kept under BATCH_BYTES. */
#define BATCH_FRAMES 8
#define BATCH_BYTES ((size_t)16 << 20)

/* out (= base, when set) += w * c over one block (see choose_axpy). */
typedef void (*axpy_fn)(float *restrict out, const float *restrict base, const float *restrict c,
                        float w);
static axpy_fn choose_axpy(void);

typedef struct dseg {
    uint32_t index;
    uint64_t start;
    uint32_t n;
    uint32_t levels;      /* of its transform */
    const mw_layout *L;
    float *key;           /* traversal order; NULL until known */
    float ***coef;        /* per node: its blocks of dequantised values (NULL
                             when zero), or NULL when the node is zero so far */
    uint32_t *received;   /* per node: vertices received */
    uint8_t **vmask;      /* per node: received vertex positions (bitmap) */
    uint32_t complete_ptr;/* first entry of L->by_start not yet complete */
    uint32_t freed_below; /* nodes with se < this were released */
    /* integrating pre-filters: p and v after frame acc_pos - 1 */
    uint32_t acc_pos;
    double *acc_p, *acc_v;
} dseg;

typedef struct layout_cache {
    uint32_t n, levels;
    mw_layout L;
} layout_cache;

#define MAX_LAYOUTS 4

/* Chained packets (format version 2): the last level-0 node of recent
 * packets, kept as quantised values so that the packets after them can be
 * decoded. In order one is in use; the rest absorb reordering. */
#define REF_SLOTS 8
#define REF_RES_KEPT 2
typedef struct ref_slot {
    int used;
    uint32_t seg, node;   /* segment index and node index */
    uint64_t stamp;       /* for least-recently-stored eviction */
    int32_t *q;           /* nch values, traversal order */
    uint8_t *mask;        /* vertex positions held */
    double step;          /* Δ of the packet it came in (steps can vary along time) */
    /* The node's spatial residuals over the last range stored, [res_r0,
     * res_r0 + res_nvr) (res_nvr 0: none), as the packet's coder left them:
     * the next packet over that range starts from them (mw_coefblock). */
    int32_t *res;
    uint32_t res_r0, res_nvr;
} ref_slot;

/* Chained packets whose reference has not arrived (yet): kept whole, up to
 * this many, and decoded as soon as it comes, or with the nearest earlier
 * reference when it cannot come any more. */
#define MAX_PENDING 16
#define MAX_PENDING_BYTES (64u << 20)
typedef struct pending_pkt {
    uint8_t *data;
    size_t size;
    int32_t *stand;       /* its reference's stand-in, over its vertices */
    uint32_t seg;
    uint64_t first_frame; /* absolute: the first frame it touches */
} pending_pkt;
/* Segments held at once: output and reception are rarely more than a few
 * apart, and the bound stops a stream from opening segments without end. */
#define MAX_SEGMENTS 64

struct mw_decoder {
    mw_decoder_settings s;
    int have_header;
    mw_header h;
    uint8_t *header_bytes;
    size_t header_size;
    uint32_t *tris;       /* vertex-id triangles for get_info */
    mw_topology topo;
    mw_coeftables *ctab;  /* the coefficient coder's prediction tables */
    float *key0;
    size_t nch;

    dseg **segs;          /* sorted by start */
    size_t nsegs, segs_cap;
    layout_cache layouts[MAX_LAYOUTS];
    unsigned layout_next;

    uint64_t out_pos;
    int out_set;
    uint64_t complete;    /* frames_complete, kept monotone */
    int ended;
    uint64_t end_total;   /* from an END packet, when seen */
    uint64_t mem;         /* bytes of coefficients held */

    float *frame;         /* traversal-order work frame */
    float *last;          /* the last frame handed out, vertex order */
    int have_last;
    double *tmp_p, *tmp_v;
    uint32_t nblocks;     /* blocks of BLOCK_VERTS vertices in a node */
    axpy_fn axpy;         /* the block loop this machine runs best */
    float *batch;         /* batch_frames frames of whole blocks, traversal order */
    uint32_t batch_frames;
    uint64_t batch_first; /* absolute frame of batch[0] */
    uint32_t batch_count; /* frames held; 0: none */
    void *free_blocks;    /* released blocks, linked through their first bytes */
    void *slab;           /* the newest slab blocks are cut from; chained */
    size_t slab_size, slab_used;
    ref_slot refs[REF_SLOTS];
    uint64_t ref_stamp;
    pending_pkt pending[MAX_PENDING];
    unsigned npending;
    size_t pending_bytes;
    int32_t *stand_in;    /* nch values: a lost reference's stand-in */
    int32_t *last0_res;   /* nch values: the coder's residuals of a packet's last level-0 node */
};

void mw_decoder_default_settings(mw_decoder_settings *s)
{
    memset(s, 0, sizeof(*s));
    s->max_vertices = 1u << 22;
    s->max_triangles = 1u << 23;
    s->max_memory = (uint64_t)1 << 30;
}

int mw_decoder_open(mw_decoder **out, const mw_decoder_settings *s)
{
    *out = NULL;
    mw_decoder *d = calloc(1, sizeof(*d));
    if (!d)
        return MW_ENOMEM;
    if (s)
        d->s = *s;
    else
        mw_decoder_default_settings(&d->s);
    d->axpy = choose_axpy();
    *out = d;
    return MW_OK;
}

/* ---- blocks of node values ---- */

/* Blocks are cut from slabs, which grow from SLAB_MIN to SLAB_MAX bytes and
 * are kept until the stream ends: a decoder reaches its peak early and
 * then recycles, and carving blocks from big slabs (on huge pages where the
 * system offers them, bigbuf.h) saves the page faults and the
 * allocator's bookkeeping of one malloc per block. */
#define SLAB_MIN ((size_t)64 << 10)
#define SLAB_MAX MW_HUGE_PAGE
#define SLAB_HEAD 64 /* the chain pointer, padded to a cache line */

static float *block_get(mw_decoder *d)
{
    void *b = d->free_blocks;
    if (b) {
        memcpy(&d->free_blocks, b, sizeof(void *));
        return b;
    }
    const size_t bytes = BLOCK_VALUES * sizeof(float);
    if (!d->slab || d->slab_used + bytes > d->slab_size) {
        size_t size = d->slab ? d->slab_size * 2 : SLAB_MIN;
        size = size > SLAB_MAX ? SLAB_MAX : size;
        void *slab = mw_bigbuf_alloc(size);
        if (!slab)
            return NULL;
        memcpy(slab, &d->slab, sizeof(void *)); /* slabs are chained through their heads */
        d->slab = slab;
        d->slab_size = size;
        d->slab_used = SLAB_HEAD;
    }
    float *blk = (float *)((char *)d->slab + d->slab_used);
    d->slab_used += bytes;
    return blk;
}

static void block_put(mw_decoder *d, float *b)
{
    memcpy(b, &d->free_blocks, sizeof(void *));
    d->free_blocks = b;
}

/* Frees every slab; only when no block is in use. */
static void blocks_drain(mw_decoder *d)
{
    while (d->slab) {
        void *next;
        memcpy(&next, d->slab, sizeof(void *));
        free(d->slab);
        d->slab = next;
    }
    d->free_blocks = NULL;
    d->slab_size = d->slab_used = 0;
}

/* Returns node i's blocks to the pool. */
static void node_release(mw_decoder *d, dseg *g, uint32_t i)
{
    float **blocks = g->coef[i];
    if (!blocks)
        return;
    for (uint32_t b = 0; b < d->nblocks; b++)
        if (blocks[b]) {
            block_put(d, blocks[b]);
            d->mem -= BLOCK_VALUES * sizeof(float);
        }
    d->mem -= d->nblocks * sizeof(*blocks);
    free(blocks);
    g->coef[i] = NULL;
}

static void seg_free(mw_decoder *d, dseg *g)
{
    if (!g)
        return;
    /* Batched frames are the segment's; they go with it. */
    if (d->batch_count && d->batch_first >= g->start && d->batch_first < g->start + g->n)
        d->batch_count = 0;
    if (g->coef)
        for (uint32_t i = 0; i < g->L->count; i++) {
            node_release(d, g, i);
            free(g->vmask[i]);
        }
    free(g->coef);
    free(g->vmask);
    free(g->received);
    if (g->key && g->key != d->key0)
        free(g->key);
    free(g->acc_p);
    free(g->acc_v);
    free(g);
}

static void drop_segments(mw_decoder *d)
{
    for (size_t i = 0; i < d->nsegs; i++)
        seg_free(d, d->segs[i]);
    d->nsegs = 0;
}

/* References and pending packets: they belong to the stream's position. */
static void drop_chain_state(mw_decoder *d)
{
    for (unsigned i = 0; i < d->npending; i++) {
        free(d->pending[i].data);
        free(d->pending[i].stand);
    }
    d->npending = 0;
    d->pending_bytes = 0;
    for (unsigned i = 0; i < REF_SLOTS; i++)
        d->refs[i].used = 0;
}

static void free_chain_state(mw_decoder *d)
{
    drop_chain_state(d);
    for (unsigned i = 0; i < REF_SLOTS; i++) {
        free(d->refs[i].q);
        free(d->refs[i].mask);
        free(d->refs[i].res);
        d->refs[i].q = NULL;
        d->refs[i].mask = NULL;
        d->refs[i].res = NULL;
        d->refs[i].res_nvr = 0;
    }
    free(d->stand_in);
    d->stand_in = NULL;
    free(d->last0_res);
    d->last0_res = NULL;
}

static void drop_header(mw_decoder *d)
{
    free_chain_state(d);
    drop_segments(d);
    blocks_drain(d);
    for (unsigned i = 0; i < MAX_LAYOUTS; i++) {
        mw_layout_free(&d->layouts[i].L);
        d->layouts[i].n = 0;
    }
    mw_topology_free(&d->topo);
    mw_coeftables_free(&d->ctab);
    free(d->header_bytes);
    free(d->tris);
    free(d->key0);
    free(d->frame);
    free(d->batch);
    d->batch = NULL;
    d->batch_count = 0;
    free(d->last);
    free(d->tmp_p);
    free(d->tmp_v);
    d->header_bytes = NULL;
    d->tris = NULL;
    d->key0 = d->frame = d->last = NULL;
    d->tmp_p = d->tmp_v = NULL;
    d->have_header = 0;
    d->have_last = 0;
}

void mw_decoder_reset(mw_decoder *d)
{
    if (!d)
        return;
    drop_chain_state(d);
    drop_segments(d);
    d->batch_count = 0;
    d->out_set = 0;
    d->out_pos = 0;
    d->complete = 0;
    d->ended = 0;
    d->end_total = 0;
    d->have_last = 0;
}

void mw_decoder_close(mw_decoder **pd)
{
    if (!pd || !*pd)
        return;
    mw_decoder *d = *pd;
    drop_header(d);
    free(d->segs);
    blocks_drain(d);
    free(d);
    *pd = NULL;
}

/* ---- header ---- */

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
    mw_decoder_reset(d);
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
    d->last = malloc(d->nch * sizeof(float));
    if (!d->header_bytes || !d->tris || !d->key0 || !d->frame || !d->batch || !d->last) {
        drop_header(d);
        return MW_ENOMEM;
    }
    memcpy(d->header_bytes, data, size);
    d->header_size = size;
    if ((err = mw_header_read(d->header_bytes, size, &d->h)) < 0 ||
        (err = mw_topology_read(d->h.topology, d->h.topology_size, h.nv, h.nt, d->tris)) < 0 ||
        (err = mw_topology_build(&d->topo, h.nv, d->tris, h.nt)) < 0 ||
        (err = mw_coeftables_build(&d->ctab, &d->topo)) < 0) {
        drop_header(d);
        return err == MW_EINVAL ? MW_ECORRUPT : err;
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

/* The stream's frame count as far as known: an END packet has the truth (a
 * live encoder may stop short of what its header announced), else the
 * header's, else 0. */
static uint64_t known_total(const mw_decoder *d)
{
    return d->end_total ? d->end_total : d->h.total_frames;
}

int mw_decoder_get_info(mw_decoder *d, mw_stream_info *info)
{
    if (!d || !info)
        return MW_EINVAL;
    if (!d->have_header)
        return MW_EAGAIN;
    memset(info, 0, sizeof(*info));
    info->format_version = d->h.version;
    info->profile = d->h.profile;
    info->prefilter = d->h.prefilter;
    info->order = d->h.order;
    info->num_vertices = d->h.nv;
    info->num_triangles = d->h.nt;
    info->triangles = d->tris;
    info->total_frames = known_total(d);
    info->segment_frames = d->h.segment_frames;
    info->fps_num = d->h.fps_num;
    info->fps_den = d->h.fps_den;
    info->levels = d->h.levels;
    return MW_OK;
}

/* ---- segments ---- */

static const mw_layout *get_layout(mw_decoder *d, uint32_t n, uint32_t levels)
{
    for (unsigned i = 0; i < MAX_LAYOUTS; i++)
        if (d->layouts[i].n == n && d->layouts[i].levels == levels)
            return &d->layouts[i].L;
    layout_cache *c = &d->layouts[d->layout_next];
    /* Evict only a layout no live segment uses. */
    for (unsigned tries = 0; tries < MAX_LAYOUTS; tries++) {
        int used = 0;
        for (size_t i = 0; i < d->nsegs; i++)
            used |= c->n && d->segs[i]->L == &c->L;
        if (!used)
            break;
        d->layout_next = (d->layout_next + 1) % MAX_LAYOUTS;
        c = &d->layouts[d->layout_next];
    }
    for (size_t i = 0; i < d->nsegs; i++)
        if (c->n && d->segs[i]->L == &c->L)
            return NULL;
    mw_layout_free(&c->L);
    c->n = 0;
    if (mw_layout_build(&c->L, n, d->h.order, d->h.prefilter, levels) < 0)
        return NULL;
    c->n = n;
    c->levels = levels;
    d->layout_next = (d->layout_next + 1) % MAX_LAYOUTS;
    return &c->L;
}

static dseg *find_segment(mw_decoder *d, uint64_t frame)
{
    for (size_t i = 0; i < d->nsegs; i++)
        if (frame >= d->segs[i]->start && frame < d->segs[i]->start + d->segs[i]->n)
            return d->segs[i];
    return NULL;
}

/* The segment a packet names, created on first sight. A packet that
 * contradicts what is known (overlap, wrong start) is corrupt. */
static int get_segment(mw_decoder *d, const mw_packet_head *p, dseg **out)
{
    *out = NULL;
    uint64_t end = p->seg_start + p->seg_frames;
    if (d->h.segment_frames && p->seg_frames > d->h.segment_frames)
        return MW_ECORRUPT;
    if (d->h.version >= 3) {
        /* Segments name their start; segment 0 alone starts at frame 0. */
        if ((p->segment == 0) != (p->seg_start == 0))
            return MW_ECORRUPT;
    } else if (d->h.segment_frames ? p->seg_start != (uint64_t)p->segment * d->h.segment_frames
                                   : (p->segment != 0 || p->seg_start != 0)) {
        return MW_ECORRUPT;
    }
    uint64_t total = known_total(d);
    if (total && end > total)
        return MW_ECORRUPT;
    /* Version 3 packets carry their segment's levels, at most the header's. */
    uint32_t levels = p->levels ? p->levels : d->h.levels;
    if (levels > d->h.levels)
        return MW_ECORRUPT;
    size_t pos = 0;
    for (; pos < d->nsegs; pos++) {
        dseg *g = d->segs[pos];
        if (g->index == p->segment) {
            if (g->start != p->seg_start || g->n != p->seg_frames || g->levels != levels)
                return MW_ECORRUPT;
            *out = g;
            return MW_OK;
        }
        /* Segments follow one another in index order, without gaps
         * between consecutive indices. */
        if (g->start >= end) {
            if (g->index < p->segment || (g->index == p->segment + 1 && g->start != end))
                return MW_ECORRUPT;
            break;
        }
        if (g->start + g->n > p->seg_start || g->index > p->segment ||
            (g->index + 1 == p->segment && g->start + g->n != p->seg_start))
            return MW_ECORRUPT;
    }
    /* Late: output has already passed it. */
    if (d->out_set && end <= d->out_pos)
        return MW_EAGAIN;
    if (d->nsegs >= MAX_SEGMENTS)
        return MW_ELIMIT;
    const mw_layout *L = get_layout(d, p->seg_frames, levels);
    if (!L)
        return MW_ENOMEM;
    dseg *g = calloc(1, sizeof(*g));
    if (!g)
        return MW_ENOMEM;
    g->index = p->segment;
    g->start = p->seg_start;
    g->n = p->seg_frames;
    g->levels = levels;
    g->L = L;
    g->coef = calloc(L->count, sizeof(*g->coef));
    g->vmask = calloc(L->count, sizeof(*g->vmask));
    g->received = calloc(L->count, sizeof(*g->received));
    if (p->segment == 0)
        g->key = d->key0;
    if (!g->coef || !g->vmask || !g->received) {
        seg_free(d, g);
        return MW_ENOMEM;
    }
    if (d->nsegs == d->segs_cap) {
        size_t cap = d->segs_cap ? d->segs_cap * 2 : 8;
        dseg **ns = realloc(d->segs, cap * sizeof(*ns));
        if (!ns) {
            seg_free(d, g);
            return MW_ENOMEM;
        }
        d->segs = ns;
        d->segs_cap = cap;
    }
    memmove(d->segs + pos + 1, d->segs + pos, (d->nsegs - pos) * sizeof(*d->segs));
    d->segs[pos] = g;
    d->nsegs++;
    *out = g;
    return MW_OK;
}

static uint32_t seg_complete(const dseg *g)
{
    if (!g->key)
        return 0;
    const mw_layout *L = g->L;
    return g->complete_ptr < L->count ? L->nodes[L->by_start[g->complete_ptr]].s : g->n;
}

static void update_complete(mw_decoder *d)
{
    if (!d->nsegs)
        return;
    uint64_t cur = d->segs[0]->start;
    if (d->out_set && d->out_pos < cur)
        return; /* a gap before the first segment held */
    for (size_t i = 0; i < d->nsegs; i++) {
        dseg *g = d->segs[i];
        if (g->start != cur)
            break;
        uint32_t c = seg_complete(g);
        cur += c;
        if (c < g->n)
            break;
    }
    if (cur > d->complete)
        d->complete = cur;
}

/* Stores node i's dequantised values q (vertex positions r0 .. r0 + nvr;
 * NULL for zeros) in its blocks, creating those that the values make
 * nonzero. */
static int store_values(mw_decoder *d, dseg *g, uint32_t i, const int32_t *q, uint32_t r0,
                        uint32_t nvr, double step)
{
    if (!g->coef[i]) {
        if (!(g->coef[i] = calloc(d->nblocks, sizeof(*g->coef[i]))))
            return MW_ENOMEM;
        d->mem += d->nblocks * sizeof(*g->coef[i]);
    }
    float **blocks = g->coef[i];
    for (uint32_t r = r0; r < r0 + nvr;) {
        uint32_t b = r / BLOCK_VERTS, end = (b + 1) * BLOCK_VERTS;
        if (end > r0 + nvr)
            end = r0 + nvr;
        const int32_t *src = q ? q + (size_t)(r - r0) * 3 : NULL;
        size_t cnt = (size_t)(end - r) * 3;
        int any = 0;
        for (size_t c = 0; src && c < cnt && !any; c++)
            any = src[c] != 0;
        if (any && !blocks[b]) {
            if (!(blocks[b] = block_get(d)))
                return MW_ENOMEM;
            memset(blocks[b], 0, BLOCK_VALUES * sizeof(float));
            d->mem += BLOCK_VALUES * sizeof(float);
        }
        /* Written when nonzero, or over values of an earlier copy. */
        if (blocks[b]) {
            float *dst = blocks[b] + (size_t)(r % BLOCK_VERTS) * 3;
            if (src)
                for (size_t c = 0; c < cnt; c++)
                    dst[c] = (float)(src[c] * step);
            else
                memset(dst, 0, cnt * sizeof(float));
        }
        r = end;
    }
    return MW_OK;
}

/* Marks vertex positions [r0, r1) received in a node's bitmap, counting
 * those that were not: bit by bit at the ends, a byte at a time between. */
static void mark_received(uint8_t *mask, uint32_t *received, uint32_t r0, uint32_t r1)
{
    uint32_t r = r0;
    for (; r < r1 && (r & 7); r++)
        if (!(mask[r >> 3] & (1u << (r & 7)))) {
            mask[r >> 3] |= (uint8_t)(1u << (r & 7));
            (*received)++;
        }
    for (; r + 8 <= r1; r += 8) {
        uint8_t m = mask[r >> 3];
        if (m != 0xFF) {
            unsigned set = 0;
            for (uint8_t x = m; x; x &= (uint8_t)(x - 1))
                set++;
            *received += 8 - set;
            mask[r >> 3] = 0xFF;
        }
    }
    for (; r < r1; r++)
        if (!(mask[r >> 3] & (1u << (r & 7)))) {
            mask[r >> 3] |= (uint8_t)(1u << (r & 7));
            (*received)++;
        }
}

/* ---- chained packets: references and packets waiting for theirs ---- */

static int mask_covers(const uint8_t *mask, uint32_t r0, uint32_t r1)
{
    for (uint32_t r = r0; r < r1; r++)
        if (!(mask[r >> 3] & (1u << (r & 7))))
            return 0;
    return 1;
}

/* The held reference: node of segment seg over positions [r0, r1). With
 * nearest, the latest held node before it instead (a stand-in for a
 * reference that was lost). NULL if none. */
static ref_slot *ref_find(mw_decoder *d, uint32_t seg, uint32_t node, uint32_t r0, uint32_t r1,
                          int nearest)
{
    ref_slot *best = NULL;
    for (unsigned i = 0; i < REF_SLOTS; i++) {
        ref_slot *s = &d->refs[i];
        if (!s->used || s->seg != seg || !mask_covers(s->mask, r0, r1))
            continue;
        if (s->node == node)
            return s;
        if (nearest && s->node < node && (!best || s->node > best->node))
            best = s;
    }
    return best;
}

/* Keeps node's values over [r0, r0 + nvr) (NULL: zeros) as a reference,
 * in its slot or in the one stored least recently, with their spatial
 * residuals res over that range unless NULL. */
static int ref_store(mw_decoder *d, uint32_t seg, uint32_t node, const int32_t *q,
                     const int32_t *res, uint32_t r0, uint32_t nvr, double step)
{
    ref_slot *s = NULL, *old = NULL;
    for (unsigned i = 0; i < REF_SLOTS && !s; i++) {
        ref_slot *t = &d->refs[i];
        if (t->used && t->seg == seg && t->node == node)
            s = t;
        else if (!old || !t->used || (old->used && t->stamp < old->stamp))
            old = t;
    }
    if (!s) {
        s = old;
        if (!s->q) {
            s->q = malloc(d->nch * sizeof(*s->q));
            s->mask = malloc(((size_t)d->h.nv + 7) / 8);
            if (!s->q || !s->mask) {
                free(s->q);
                free(s->mask);
                s->q = NULL;
                s->mask = NULL;
                return MW_ENOMEM;
            }
        }
        memset(s->mask, 0, ((size_t)d->h.nv + 7) / 8);
        s->used = 1;
        s->seg = seg;
        s->node = node;
    }
    s->stamp = ++d->ref_stamp;
    s->step = step;
    if (q)
        memcpy(s->q + (size_t)r0 * 3, q, (size_t)nvr * 3 * sizeof(*q));
    else
        memset(s->q + (size_t)r0 * 3, 0, (size_t)nvr * 3 * sizeof(*q));
    uint32_t dummy = 0;
    mark_received(s->mask, &dummy, r0, r0 + nvr);
    s->res_nvr = 0;
    if (res && !s->res) {
        /* The next packet is what wants them: only the REF_RES_KEPT slots
         * stored last keep residuals, the oldest giving its buffer up. */
        ref_slot *oldest = NULL;
        unsigned held = 0;
        for (unsigned i = 0; i < REF_SLOTS; i++) {
            ref_slot *t = &d->refs[i];
            if (t == s || !t->res)
                continue;
            held++;
            if (!oldest || t->stamp < oldest->stamp)
                oldest = t;
        }
        if (held >= REF_RES_KEPT) {
            s->res = oldest->res;
            oldest->res = NULL;
            oldest->res_nvr = 0;
        } else {
            s->res = malloc(d->nch * sizeof(*s->res));
        }
    }
    if (res && s->res) {
        memcpy(s->res + (size_t)r0 * 3, res, (size_t)nvr * 3 * sizeof(*res));
        s->res_r0 = r0;
        s->res_nvr = nvr;
    }
    return MW_OK;
}

/* What take_nodes' sink needs to store the nodes of one packet. */
typedef struct node_sink {
    mw_decoder *d;
    dseg *g;
    const mw_packet_head *p;
    uint32_t keep_ref;    /* k of the node to keep as a reference, or MW_NO_NODE */
    const int32_t *keep_res; /* its spatial residuals (mw_coefblock.last0_res), or NULL */
} node_sink;

static int store_node(void *opaque, uint32_t k, const int32_t *q)
{
    node_sink *ns = opaque;
    mw_decoder *d = ns->d;
    dseg *g = ns->g;
    const mw_packet_head *p = ns->p;
    const mw_layout *L = g->L;
    uint32_t i = p->node_first + k;
    /* Kept even when output has passed the node: the chain goes on. */
    if (k == ns->keep_ref) {
        int err = ref_store(d, g->index, i, q, ns->keep_res, p->vtx_first, p->vtx_count, p->step);
        if (err < 0)
            return err;
    }
    if (L->nodes[i].se < g->freed_below) {
        g->received[i] = d->h.nv; /* output is already past it */
        return MW_OK;
    }
    if (!g->vmask[i] && !(g->vmask[i] = calloc(((size_t)d->h.nv + 7) / 8, 1)))
        return MW_ENOMEM;
    /* Zeros are not stored: a node that is zero so far costs only its
     * bitmap, and most fine nodes of smooth motion are zero throughout.
     * A missing node and a zero one sum alike (both are skipped). A zero
     * copy of a range already held as nonzero rewrites it. */
    if (q || g->coef[i]) {
        double step = d->h.profile == MW_PROFILE_PAPER ? p->step : mw_node_step(p->step, L->norm[i]);
        int err = store_values(d, g, i, q, p->vtx_first, p->vtx_count, step);
        if (err < 0)
            return err;
    }
    mark_received(g->vmask[i], &g->received[i], p->vtx_first, p->vtx_first + p->vtx_count);
    return MW_OK;
}

/* What stands in for reference node want of segment g over positions
 * [r0, r1) when it is lost: the latest earlier reference held, rescaled
 * to want's quantiser step, or zeros if there is none. Node steps differ
 * by their norms (§6 of doc/format.md) and by their packets' Δ, which can
 * change along time: step is the waiting packet's Δ, which our encoder
 * gives a chained packet's reference too. The difference, about the
 * motion between the two, then runs on through the chained packets to the
 * end of the segment. */
static void stand_in(mw_decoder *d, const dseg *g, uint32_t want, uint32_t r0, uint32_t r1,
                     double step, int32_t *out)
{
    size_t cnt = (size_t)(r1 - r0) * 3;
    ref_slot *a = ref_find(d, g->index, want, r0, r1, 1);
    if (!a) {
        memset(out, 0, cnt * sizeof(*out));
        return;
    }
    const int32_t *q = a->q + (size_t)r0 * 3;
    double k = g->L->norm[a->node] > 0 ? g->L->norm[want] / g->L->norm[a->node] : 1.0;
    /* Both steps are finite and positive (packet.c), but a corrupt pair can
     * overflow their ratio, and 0 x inf would reach the integer cast. */
    double ratio = a->step / step;
    if (d->h.profile == MW_PROFILE_DEFAULT && isfinite(ratio) && ratio > 0)
        k *= ratio;
    for (size_t i = 0; i < cnt; i++) {
        double v = floor((double)q[i] * k + 0.5);
        out[i] = (int32_t)(v > MW_COEF_MAX ? MW_COEF_MAX : v < -MW_COEF_MAX ? -MW_COEF_MAX : v);
    }
}

/* take_nodes' answer for a chained packet whose reference is not held. */
#define WAIT_FOR_REF 1

/* Decodes a NODES packet into its segment. A chained packet needs its
 * reference: without it, WAIT_FOR_REF, or with conceal a stand-in (stand:
 * the one made when the packet began to wait, else one made now). */
static int take_nodes(mw_decoder *d, dseg *g, const mw_packet_head *p, int conceal,
                      const int32_t *stand)
{
    const mw_layout *L = g->L;
    if ((uint64_t)p->node_first + p->node_count > L->count ||
        (uint64_t)p->vtx_first + p->vtx_count > d->h.nv)
        return MW_ECORRUPT;
    int chaining = d->h.version >= 2 && d->h.profile == MW_PROFILE_DEFAULT;
    uint32_t last0 = MW_NO_NODE;
    for (uint32_t k = 0; chaining && k < p->node_count; k++)
        if (L->nodes[p->node_first + k].level == 0)
            last0 = k;
    const int32_t *ref = NULL, *ref_res = NULL;
    int guessed = 0;
    if (p->flags & MW_NODES_CHAINED) {
        uint32_t want = L->prev0[p->node_first];
        if (!chaining || last0 == MW_NO_NODE || want == MW_NO_NODE)
            return MW_ECORRUPT;
        uint32_t r1 = p->vtx_first + p->vtx_count;
        ref_slot *rs = ref_find(d, g->index, want, p->vtx_first, r1, 0);
        if (!rs && !conceal)
            return WAIT_FOR_REF;
        if (rs) {
            ref = rs->q + (size_t)p->vtx_first * 3;
            if (rs->res_nvr && rs->res_r0 == p->vtx_first && rs->res_nvr == p->vtx_count)
                ref_res = rs->res + (size_t)p->vtx_first * 3;
        } else if (stand) {
            ref = stand;
            guessed = 1;
        } else {
            guessed = 1;
            if (!d->stand_in && !(d->stand_in = malloc(d->nch * sizeof(*d->stand_in))))
                return MW_ENOMEM;
            stand_in(d, g, want, p->vtx_first, r1, p->step, d->stand_in);
            ref = d->stand_in;
        }
    }
    /* The worst case this packet could add: every block of its nodes, and
     * the coder's work memory for one node. */
    uint64_t blocks_touched = ((uint64_t)p->vtx_count + BLOCK_VERTS - 1) / BLOCK_VERTS + 1;
    uint64_t newmem = (uint64_t)p->node_count *
        (blocks_touched * BLOCK_VALUES * sizeof(float) + d->nblocks * sizeof(float *) +
         ((uint64_t)d->h.nv + 7) / 8);
    if (d->mem + newmem + (uint64_t)p->vtx_count * 3 * sizeof(int32_t) > d->s.max_memory)
        return MW_ELIMIT;
    uint8_t *level = malloc((size_t)p->node_count + 1);
    if (!level)
        return MW_ENOMEM;
    for (uint32_t k = 0; k < p->node_count; k++)
        level[k] = (uint8_t)L->nodes[p->node_first + k].level;
    /* A reference's residuals are worth keeping with it only in the
     * default profile (the paper's Huffman coder has no prediction). */
    int32_t *keep_res = NULL;
    if (chaining && last0 != MW_NO_NODE &&
        (d->last0_res || (d->last0_res = malloc(d->nch * sizeof(*d->last0_res)))))
        keep_res = d->last0_res;
    mw_coefblock blk = {.level = level, .count = p->node_count, .r0 = p->vtx_first,
                        .nvr = p->vtx_count, .version = d->h.version, .ref = ref,
                        .ref_guessed = guessed, .ref_res = ref_res, .last0_res = keep_res};
    node_sink ns = {d, g, p, last0, keep_res};
    int err = mw_coef_read(p->body, p->body_size, d->h.profile, &d->topo, d->ctab, &blk,
                           store_node, &ns);
    free(level);
    if (err < 0)
        return err;
    while (g->complete_ptr < L->count && g->received[L->by_start[g->complete_ptr]] == d->h.nv)
        g->complete_ptr++;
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
    if ((err = get_segment(d, &p, &g)) < 0)
        return err == MW_EAGAIN ? MW_OK : err;
    if (!d->out_set) {
        d->out_set = 1;
        d->out_pos = g->start;
    }
    if (p.type == MW_PACKET_KEY) {
        if (p.segment != 0 && !g->key) {
            float *key = malloc(d->nch * sizeof(float));
            mw_reader r;
            mw_reader_init(&r, p.body, p.body_size);
            if (!key)
                return MW_ENOMEM;
            if ((err = mw_key_read(&r, &d->topo, d->ctab, d->h.version, key)) < 0) {
                free(key);
                return err;
            }
            g->key = key;
        }
        return MW_OK;
    }
    return take_nodes(d, g, &p, conceal, stand);
}

static void pending_remove(mw_decoder *d, unsigned i)
{
    d->pending_bytes -= d->pending[i].size;
    free(d->pending[i].data);
    free(d->pending[i].stand);
    memmove(d->pending + i, d->pending + i + 1, (d->npending - i - 1) * sizeof(*d->pending));
    d->npending--;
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
            pending_remove(d, i); /* decoded, or dropped as a late or bad one */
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
        pending_remove(d, pick);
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
    /* The stand-in is made now, from the references held now: by the time
     * the packet gives up waiting, later packets may have replaced them. */
    dseg *g = NULL;
    for (size_t i = 0; i < d->nsegs && !g; i++)
        if (d->segs[i]->index == p.segment)
            g = d->segs[i];
    if (!g || (uint64_t)p.node_first >= g->L->count)
        return MW_OK; /* its segment is gone: it is late */
    uint8_t *copy = malloc(size);
    int32_t *stand = malloc(((size_t)p.vtx_count * 3 + 1) * sizeof(*stand));
    if (!copy || !stand) {
        free(copy);
        free(stand);
        return MW_ENOMEM;
    }
    memcpy(copy, data, size);
    stand_in(d, g, g->L->prev0[p.node_first], p.vtx_first, p.vtx_first + p.vtx_count, p.step,
             stand);
    pending_pkt *w = &d->pending[d->npending++];
    w->stand = stand;
    w->data = copy;
    w->size = size;
    w->seg = p.segment;
    w->first_frame = p.seg_start + p.first_off;
    d->pending_bytes += size;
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
    update_complete(d);
    return MW_OK;
}

/* ---- frames ---- */

uint64_t mw_decoder_frames_complete(const mw_decoder *d)
{
    return d ? d->complete : 0;
}

uint64_t mw_decoder_frames_known(const mw_decoder *d)
{
    if (!d || !d->have_header)
        return 0;
    uint64_t total = known_total(d);
    if (total)
        return total;
    uint64_t known = 0;
    for (size_t i = 0; i < d->nsegs; i++)
        if (d->segs[i]->start + d->segs[i]->n > known)
            known = d->segs[i]->start + d->segs[i]->n;
    return known > d->complete ? known : d->complete;
}

/* out += w * c over a block, or out = base + w * c when base is set (the
 * first term of a sum, which saves copying the key first): the decoder's
 * hot loop. A constant count and restrict let the compiler vectorise it,
 * even at -O2, with no alias checks and no remainder loop. The portable
 * version uses what the target baseline has (SSE2 on x86-64); on x86-64 an
 * AVX2 or AVX-512 twin of the same loop is picked at run time. All
 * multiply, round, then add, round (no fused multiply-add: neither target
 * enables FMA), so they agree to the bit, which tests/test_stream checks by
 * decoding with MESHWAVE_SIMD=0 too. */
#define BLOCK_MADD_BODY                                                              \
    {                                                                                \
        if (base)                                                                    \
            for (size_t i = 0; i < BLOCK_VALUES; i++)                                \
                out[i] = base[i] + w * c[i];                                         \
        else                                                                         \
            for (size_t i = 0; i < BLOCK_VALUES; i++)                                \
                out[i] += w * c[i];                                                  \
    }

static void axpy_block_portable(float *restrict out, const float *restrict base,
                                const float *restrict c, float w)
BLOCK_MADD_BODY

#if defined(__GNUC__) && defined(__x86_64__)
#define HAVE_AVX2_TWIN 1
__attribute__((target("avx2"))) static void axpy_block_avx2(float *restrict out,
                                                            const float *restrict base,
                                                            const float *restrict c, float w)
BLOCK_MADD_BODY

__attribute__((target("avx512f"))) static void axpy_block_avx512(float *restrict out,
                                                                const float *restrict base,
                                                                const float *restrict c, float w)
BLOCK_MADD_BODY
#endif

/* MESHWAVE_SIMD=0 in the environment forces the portable loop. */
static axpy_fn choose_axpy(void)
{
    const char *env = getenv("MESHWAVE_SIMD");
    if (env && !strcmp(env, "0"))
        return axpy_block_portable;
#ifdef HAVE_AVX2_TWIN
    __builtin_cpu_init();
    if (__builtin_cpu_supports("avx512f"))
        return axpy_block_avx512;
    if (__builtin_cpu_supports("avx2"))
        return axpy_block_avx2;
#endif
    return axpy_block_portable;
}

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
                    d->axpy(o, first, blocks[b], L->terms[k].weight);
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
static void integrate(mw_prefilter pf, double *p, double *v, const float *x, size_t nch)
{
    if (pf == MW_PREFILTER_VELOCITY) {
        for (size_t i = 0; i < nch; i++)
            p[i] += x[i];
    } else {
        for (size_t i = 0; i < nch; i++) {
            v[i] += x[i];
            p[i] += v[i];
        }
    }
}

/* Frame t of segment g in traversal order, or NULL when out of memory. */
static const float *build_frame(mw_decoder *d, dseg *g, uint32_t t)
{
    size_t nch = d->nch;
    if (d->h.prefilter == MW_PREFILTER_POSITION) {
        size_t stride = (size_t)d->nblocks * BLOCK_VALUES;
        uint64_t abs = g->start + t;
        if (d->batch_count && abs >= d->batch_first && abs < d->batch_first + d->batch_count)
            return d->batch + (abs - d->batch_first) * stride;
        uint32_t complete = seg_complete(g);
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
    mw_prefilter pf = d->h.prefilter;
    if (!g->acc_p) {
        g->acc_p = malloc(nch * sizeof(double));
        g->acc_v = calloc(nch, sizeof(double));
        if (!g->acc_p || !g->acc_v)
            return NULL;
        for (size_t i = 0; i < nch; i++)
            g->acc_p[i] = g->key[i];
    }
    /* Advance the exact running sum over frames that are complete. */
    uint32_t complete = seg_complete(g);
    while (g->acc_pos <= t && g->acc_pos < complete) {
        add_sample(d, g, g->acc_pos, NULL, d->frame);
        integrate(pf, g->acc_p, g->acc_v, d->frame, nch);
        g->acc_pos++;
    }
    const double *p = g->acc_p;
    if (g->acc_pos <= t) {
        /* Best effort beyond the complete frames. */
        memcpy(d->tmp_p, g->acc_p, nch * sizeof(double));
        memcpy(d->tmp_v, g->acc_v, nch * sizeof(double));
        for (uint32_t k = g->acc_pos; k <= t; k++) {
            add_sample(d, g, k, NULL, d->frame);
            integrate(pf, d->tmp_p, d->tmp_v, d->frame, nch);
        }
        p = d->tmp_p;
    }
    for (size_t i = 0; i < nch; i++)
        d->frame[i] = (float)p[i];
    return d->frame;
}

/* Frees what output at frame pos no longer needs. */
static void release(mw_decoder *d)
{
    size_t keep = 0;
    for (size_t i = 0; i < d->nsegs; i++) {
        dseg *g = d->segs[i];
        if (g->start + g->n <= d->out_pos) {
            seg_free(d, g);
            continue;
        }
        if (d->out_pos > g->start) {
            uint32_t below = (uint32_t)(d->out_pos - g->start);
            if (d->h.prefilter != MW_PREFILTER_POSITION && g->acc_pos < below)
                below = g->acc_pos;
            if (below > g->freed_below) {
                for (uint32_t k = 0; k < g->L->count; k++)
                    if (g->L->nodes[k].se < below)
                        node_release(d, g, k);
                g->freed_below = below;
            }
        }
        d->segs[keep++] = g;
    }
    d->nsegs = keep;
}

int mw_decoder_get_frame(mw_decoder *d, mw_frame_mode mode, float *xyz, uint64_t *frame)
{
    if (!d || !xyz)
        return MW_EINVAL;
    if (!d->have_header)
        return MW_EAGAIN;
    uint64_t total = known_total(d);
    if (!d->out_set)
        return d->ended ? MW_EEOF : MW_EAGAIN;
    if (total && d->out_pos >= total)
        return MW_EEOF;
    /* Playing on: what waits for a reference and is due now gives up. */
    if (mode == MW_FRAME_BEST_EFFORT && d->npending) {
        pending_conceal(d, d->out_pos);
        update_complete(d);
    }
    dseg *g = find_segment(d, d->out_pos);
    uint32_t t = g ? (uint32_t)(d->out_pos - g->start) : 0;
    int complete = g && g->key && t < seg_complete(g);
    if (mode == MW_FRAME_COMPLETE && !complete)
        return d->ended ? MW_EEOF : MW_EAGAIN;
    /* Best effort: a frame known to exist is always produced. */
    if (!complete && !g && d->out_pos >= mw_decoder_frames_known(d))
        return d->ended ? MW_EEOF : MW_EAGAIN;
    if (g && g->key) {
        const float *fr = build_frame(d, g, t);
        if (!fr)
            return MW_ENOMEM;
        for (uint32_t r = 0; r < d->h.nv; r++) {
            uint32_t v = d->topo.order[r];
            memcpy(xyz + 3 * (size_t)v, fr + 3 * (size_t)r, 3 * sizeof(float));
        }
    } else if (d->have_last) {
        /* Nothing of this segment yet: hold the last frame. */
        memcpy(xyz, d->last, d->nch * sizeof(float));
    } else {
        for (uint32_t r = 0; r < d->h.nv; r++)
            memcpy(xyz + 3 * (size_t)d->topo.order[r], d->key0 + 3 * (size_t)r, 3 * sizeof(float));
    }
    /* Keep a copy to hold only when the next frame may need it: when its
     * segment or that segment's key has not arrived yet. (A segment, once
     * here, stays until output passes it; after a seek into a gap the
     * hold falls back to the first key.) */
    dseg *next = find_segment(d, d->out_pos + 1);
    if (next && next->key) {
        d->have_last = 0;
    } else {
        memcpy(d->last, xyz, d->nch * sizeof(float));
        d->have_last = 1;
    }
    if (frame)
        *frame = d->out_pos;
    d->out_pos++;
    release(d);
    update_complete(d);
    return MW_OK;
}

int mw_decoder_seek(mw_decoder *d, uint64_t frame)
{
    if (!d)
        return MW_EINVAL;
    if (d->out_set && frame < d->out_pos) {
        dseg *g = find_segment(d, frame);
        if (!g || frame - g->start < g->freed_below ||
            (d->h.prefilter != MW_PREFILTER_POSITION && frame - g->start + 1 < g->acc_pos))
            return MW_EINVAL;
    }
    d->out_pos = frame;
    d->out_set = 1;
    release(d);
    return MW_OK;
}

void mw_decoder_end(mw_decoder *d)
{
    if (!d)
        return;
    d->ended = 1;
    /* What still waits for a reference will not get it. */
    if (d->npending) {
        pending_conceal(d, UINT64_MAX);
        update_complete(d);
    }
}
