#include "decode/conceal.h"

#include <stdlib.h>
#include <string.h>

#include "decode/segments.h"

/* The motion of the last frames output, per frame: (h0 - h1) / (f0 - f1),
 * or none with fewer than two. Writes h0 + (target - f0) of it for each
 * value: the position extrapolated linearly. Every concealed frame is
 * noted (mw_dec_conceal_note), so the step is one frame from the last
 * output, and an outage carries the motion on at its last speed for as
 * long as it lasts; never frozen. A target before the last frame output
 * (a KEY guessed once output has passed the segment's start) takes that
 * frame. */
static void extrapolate(const mw_decoder *d, uint64_t target, float *out_vertex_order)
{
    size_t nch = d->nch;
    if (d->nhist == 0)
        return;
    const float *h0 = d->hist[0], *h1 = d->hist[1];
    double gap = target > d->hist_frame[0] ? (double)(target - d->hist_frame[0]) : 0.0;
    if (d->nhist < 2 || d->hist_frame[0] <= d->hist_frame[1]) {
        memcpy(out_vertex_order, h0, nch * sizeof(float));
        return;
    }
    double k = gap / (double)(d->hist_frame[0] - d->hist_frame[1]);
    for (size_t i = 0; i < nch; i++)
        out_vertex_order[i] = (float)(h0[i] + k * ((double)h0[i] - h1[i]));
}

int mw_dec_conceal_key(mw_decoder *d, dseg *g)
{
    float *key = malloc(d->nch * sizeof(float));
    if (!key)
        return MW_ENOMEM;
    if (d->nhist == 0) {
        /* Nothing output yet: the stream's first positions. */
        memcpy(key, d->key0, d->nch * sizeof(float));
    } else {
        /* The key is the segment's first frame: the frames before it,
         * moved on by their motion. Work frame in vertex order, then to
         * traversal order. */
        extrapolate(d, g->start, d->frame);
        for (uint32_t r = 0; r < d->h.nv; r++)
            memcpy(key + 3 * (size_t)r, d->frame + 3 * (size_t)d->topo.order[r], 3 * sizeof(float));
    }
    g->key = key;
    g->key_guessed = 1;
    d->concealed_keys++;
    return MW_OK;
}

void mw_dec_conceal_key_arrived(mw_decoder *d, dseg *g)
{
    (void)d;
    if (!g->key_guessed)
        return;
    free(g->key);
    g->key = NULL;
    g->key_guessed = 0;
    /* The running sums of an integrating pre-filter start from the key.
     * Nothing else was built on the guess: a segment with a guessed key has
     * no complete frame (mw_dec_segment_complete), so no batch of its
     * frames was summed and the sums never advanced. */
    free(g->acc_p);
    free(g->acc_v);
    g->acc_p = g->acc_v = NULL;
}

static int has_position(const dseg *g, uint32_t node, uint32_t r)
{
    const uint8_t *m = g->vmask[node];
    /* A node output has passed is released: its values are gone. */
    return m && g->L->nodes[node].se >= g->freed_below && (m[r >> 3] >> (r & 7) & 1);
}

static float value_at(const dseg *g, uint32_t node, size_t v)
{
    float **blocks = g->coef[node];
    size_t b = v / BLOCK_VALUES;
    return blocks && blocks[b] ? blocks[b][v % BLOCK_VALUES] : 0.0f;
}

uint32_t mw_dec_conceal_index(const dseg *g, uint32_t i)
{
    const mw_layout *L = g->L;
    uint32_t lo = 0, hi = L->nlevel0, row = L->nodes[i].row;
    while (lo < hi) {
        uint32_t mid = lo + (hi - lo) / 2;
        if (L->nodes[L->level0[mid]].row < row)
            lo = mid + 1;
        else
            hi = mid;
    }
    return lo;
}

/* Rows of level 0 are the scaling coefficients in time order (the
 * layout's level0); their values follow the motion. Node i = level0[at]
 * at position r: linear between
 * the nearest rows below and above that have it, else carried on from the
 * two below (or above), else copied from the one there is. Only the
 * CONCEAL_REACH rows on each side are looked at: beyond, a guess is
 * worth little, and the work per position stays bounded. */
#define CONCEAL_REACH 4
int mw_dec_conceal_predict(const dseg *g, uint32_t at, uint32_t r, int below_only, float out[3])
{
    const mw_layout *L = g->L;
    const uint32_t *l0 = L->level0, n0 = L->nlevel0;
    uint32_t i = l0[at], row = L->nodes[i].row;
    int32_t lo[2] = {-1, -1}, hi[2] = {-1, -1};
    for (uint32_t k = at, n = 0; k-- > 0 && n < CONCEAL_REACH && lo[1] < 0; n++) {
        if (!has_position(g, l0[k], r))
            continue;
        lo[lo[0] < 0 ? 0 : 1] = (int32_t)l0[k];
    }
    for (uint32_t k = at + 1, n = 0; !below_only && k < n0 && n < CONCEAL_REACH && hi[1] < 0;
         k++, n++) {
        if (!has_position(g, l0[k], r))
            continue;
        hi[hi[0] < 0 ? 0 : 1] = (int32_t)l0[k];
    }
    int32_t a = lo[0] >= 0 ? lo[0] : hi[0];
    int32_t b = lo[0] >= 0 ? (hi[0] >= 0 ? hi[0] : lo[1]) : hi[1];
    if (a < 0)
        return 0;
    double ra = L->nodes[a].row, rb = b >= 0 ? L->nodes[b].row : ra;
    double w = rb != ra ? ((double)row - ra) / (rb - ra) : 0.0;
    for (size_t c = 0; c < 3; c++) {
        size_t v = (size_t)r * 3 + c;
        double va = value_at(g, (uint32_t)a, v);
        double vb = b >= 0 ? value_at(g, (uint32_t)b, v) : va;
        out[c] = (float)(va + w * (vb - va));
    }
    return 1;
}

/* Fills the positions node i lacks, within the caller's memory bound. */
static int predict_node(mw_decoder *d, dseg *g, uint32_t i)
{
    uint32_t at = mw_dec_conceal_index(g, i);
    uint64_t most = BLOCK_VALUES * sizeof(float) + (uint64_t)d->nblocks * sizeof(float *);
    for (uint32_t r = 0; r < d->h.nv; r++) {
        float v[3];
        if (has_position(g, i, r) || !mw_dec_conceal_predict(g, at, r, 0, v))
            continue; /* held, or nobody has it: it stays zero */
        float **blocks = g->coef[i];
        if ((!blocks || !blocks[r / BLOCK_VERTS]) && d->mem + most > d->s.max_memory)
            continue; /* no room for a guess */
        float *dst = mw_dec_node_block(d, g, i, r / BLOCK_VERTS);
        if (!dst)
            return MW_ENOMEM;
        memcpy(dst + (size_t)(r % BLOCK_VERTS) * 3, v, sizeof(v));
    }
    return MW_OK;
}

/* Each node is decided once, at the first frame of its support asked for
 * while it is incomplete: a cursor over the nodes by first frame, from
 * where the last call stopped (or the first incomplete one), so that a
 * frame costs the nodes it starts, not the segment's. */
int mw_dec_conceal_nodes(mw_decoder *d, dseg *g, uint32_t t)
{
    const mw_layout *L = g->L;
    int err = MW_OK;
    if (g->conceal_ptr < g->complete_ptr)
        g->conceal_ptr = g->complete_ptr;
    for (; g->conceal_ptr < L->count && err == MW_OK; g->conceal_ptr++) {
        uint32_t i = L->by_start[g->conceal_ptr];
        const mw_node *nd = &L->nodes[i];
        if (nd->s > t)
            break;
        if (nd->level != 0 || nd->se < g->freed_below || g->received[i] == d->h.nv)
            continue;
        d->concealed_nodes++;
        err = predict_node(d, g, i);
    }
    return err;
}

void mw_dec_conceal_frame(mw_decoder *d, float *xyz)
{
    if (d->nhist == 0) {
        for (uint32_t r = 0; r < d->h.nv; r++)
            memcpy(xyz + 3 * (size_t)d->topo.order[r], d->key0 + 3 * (size_t)r, 3 * sizeof(float));
        return;
    }
    extrapolate(d, d->out_pos, xyz);
    d->concealed_frames++;
}

int mw_dec_conceal_note(mw_decoder *d, const dseg *g, uint32_t t, int complete, const float *xyz)
{
    if (complete && g && t + 2 < g->n)
        return MW_OK; /* a prediction needs only the last two frames of a segment */
    if (d->nhist && d->hist_frame[0] == d->out_pos)
        return MW_OK;
    for (int k = 0; k < 2; k++)
        if (!d->hist[k] && !(d->hist[k] = malloc(d->nch * sizeof(float))))
            return MW_ENOMEM;
    float *old = d->hist[1];
    d->hist[1] = d->hist[0];
    d->hist_frame[1] = d->hist_frame[0];
    d->hist[0] = old;
    d->hist_frame[0] = d->out_pos;
    memcpy(d->hist[0], xyz, d->nch * sizeof(float));
    if (d->nhist < 2)
        d->nhist++;
    return MW_OK;
}

void mw_dec_conceal_free(mw_decoder *d)
{
    for (int k = 0; k < 2; k++) {
        free(d->hist[k]);
        d->hist[k] = NULL;
    }
    d->nhist = 0;
}
