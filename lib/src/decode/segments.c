#include "decode/segments.h"

#include <stdlib.h>
#include <string.h>

const mw_layout *mw_dec_layout_get(mw_decoder *d, uint32_t n, uint32_t levels)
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

void mw_dec_layouts_free(mw_decoder *d)
{
    for (unsigned i = 0; i < MAX_LAYOUTS; i++) {
        mw_layout_free(&d->layouts[i].L);
        d->layouts[i].n = 0;
    }
}

dseg *mw_dec_segment_find(mw_decoder *d, uint64_t frame)
{
    for (size_t i = 0; i < d->nsegs; i++)
        if (frame >= d->segs[i]->start && frame < d->segs[i]->start + d->segs[i]->n)
            return d->segs[i];
    return NULL;
}

int mw_dec_segment_get(mw_decoder *d, const mw_packet_head *p, dseg **out)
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
    uint64_t total = mw_dec_known_total(d);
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
    const mw_layout *L = mw_dec_layout_get(d, p->seg_frames, levels);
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
        mw_dec_segment_free(d, g);
        return MW_ENOMEM;
    }
    if (d->nsegs == d->segs_cap) {
        size_t cap = d->segs_cap ? d->segs_cap * 2 : 8;
        dseg **ns = realloc(d->segs, cap * sizeof(*ns));
        if (!ns) {
            mw_dec_segment_free(d, g);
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

uint32_t mw_dec_segment_complete(const dseg *g)
{
    if (!g->key || g->key_guessed)
        return 0;
    const mw_layout *L = g->L;
    return g->complete_ptr < L->count ? L->nodes[L->by_start[g->complete_ptr]].s : g->n;
}

void mw_dec_update_complete(mw_decoder *d)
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
        uint32_t c = mw_dec_segment_complete(g);
        cur += c;
        if (c < g->n)
            break;
    }
    if (cur > d->complete)
        d->complete = cur;
}

/* ---- blocks of node values ---- */

/* Node i's list of blocks, created empty if it has none. */
static float **node_blocks(mw_decoder *d, dseg *g, uint32_t i)
{
    if (!g->coef[i]) {
        if (!(g->coef[i] = calloc(d->nblocks, sizeof(*g->coef[i]))))
            return NULL;
        d->mem += d->nblocks * sizeof(*g->coef[i]);
    }
    return g->coef[i];
}

float *mw_dec_node_block(mw_decoder *d, dseg *g, uint32_t i, uint32_t b)
{
    float **blocks = node_blocks(d, g, i);
    if (!blocks)
        return NULL;
    if (!blocks[b]) {
        if (!(blocks[b] = mw_slab_get(&d->blocks)))
            return NULL;
        memset(blocks[b], 0, BLOCK_VALUES * sizeof(float));
        d->mem += BLOCK_VALUES * sizeof(float);
    }
    return blocks[b];
}

int mw_dec_store_values(mw_decoder *d, dseg *g, uint32_t i, const int32_t *q, uint32_t r0,
                        uint32_t nvr, double step)
{
    float **blocks = node_blocks(d, g, i);
    if (!blocks)
        return MW_ENOMEM;
    for (uint32_t r = r0; r < r0 + nvr;) {
        uint32_t b = r / BLOCK_VERTS, end = (b + 1) * BLOCK_VERTS;
        if (end > r0 + nvr)
            end = r0 + nvr;
        const int32_t *src = q ? q + (size_t)(r - r0) * 3 : NULL;
        size_t cnt = (size_t)(end - r) * 3;
        int any = 0;
        for (size_t c = 0; src && c < cnt && !any; c++)
            any = src[c] != 0;
        if (any && !blocks[b] && !mw_dec_node_block(d, g, i, b))
            return MW_ENOMEM;
        /* Written when nonzero, or over values of an earlier copy. */
        if (blocks[b]) {
            float *dst = blocks[b] + (size_t)(r % BLOCK_VERTS) * 3;
            if (src)
                d->dsp.dequant(dst, src, cnt, step);
            else
                memset(dst, 0, cnt * sizeof(float));
        }
        r = end;
    }
    return MW_OK;
}

/* Returns node i's blocks to the pool. */
static void node_release(mw_decoder *d, dseg *g, uint32_t i)
{
    float **blocks = g->coef[i];
    if (!blocks)
        return;
    for (uint32_t b = 0; b < d->nblocks; b++)
        if (blocks[b]) {
            mw_slab_put(&d->blocks, blocks[b]);
            d->mem -= BLOCK_VALUES * sizeof(float);
        }
    d->mem -= d->nblocks * sizeof(*blocks);
    free(blocks);
    g->coef[i] = NULL;
}

void mw_dec_segment_free(mw_decoder *d, dseg *g)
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

void mw_dec_segments_drop(mw_decoder *d)
{
    for (size_t i = 0; i < d->nsegs; i++)
        mw_dec_segment_free(d, d->segs[i]);
    d->nsegs = 0;
}

/* Releases the nodes with freed_below <= se < below. Those below
 * freed_below went at an earlier call or were never stored (nodes.c drops
 * them), so the cost is that of the nodes released, not of the segment. */
static void release_below(mw_decoder *d, dseg *g, uint32_t below)
{
    const mw_layout *L = g->L;
    uint32_t lo = 0, hi = L->count;
    while (lo < hi) {
        uint32_t mid = lo + (hi - lo) / 2;
        if (L->nodes[L->by_end[mid]].se < g->freed_below)
            lo = mid + 1;
        else
            hi = mid;
    }
    for (uint32_t k = lo; k < L->count && L->nodes[L->by_end[k]].se < below; k++)
        node_release(d, g, L->by_end[k]);
}

void mw_dec_release(mw_decoder *d)
{
    size_t keep = 0;
    for (size_t i = 0; i < d->nsegs; i++) {
        dseg *g = d->segs[i];
        if (g->start + g->n <= d->out_pos) {
            mw_dec_segment_free(d, g);
            continue;
        }
        if (d->out_pos > g->start) {
            uint32_t below = (uint32_t)(d->out_pos - g->start);
            if (d->h.prefilter != MW_PREFILTER_POSITION && g->acc_pos < below)
                below = g->acc_pos;
            if (below > g->freed_below) {
                release_below(d, g, below);
                g->freed_below = below;
            }
        }
        d->segs[keep++] = g;
    }
    d->nsegs = keep;
}
