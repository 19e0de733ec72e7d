#include "decode/nodes.h"

#include <stdlib.h>

#include "decode/refs.h"
#include "decode/segments.h"
#include "decode/threads.h"
#include "decode/vmask.h"
#include "quant/quant.h"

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
        int err = mw_dec_ref_store(d, g->index, i, q, ns->keep_res, p->vtx_first, p->vtx_count,
                                   p->step);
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
        int err = mw_dec_store_values(d, g, i, q, p->vtx_first, p->vtx_count, step);
        if (err < 0)
            return err;
    }
    mw_vmask_mark(g->vmask[i], &g->received[i], p->vtx_first, p->vtx_first + p->vtx_count);
    return MW_OK;
}

uint32_t mw_dec_packet_nodes(const mw_decoder *d, const mw_layout *L, const mw_packet_head *p,
                             uint8_t *level, uint32_t *want)
{
    int chaining = d->h.version >= 2 && d->h.profile == MW_PROFILE_DEFAULT;
    uint32_t last0 = MW_NO_NODE;
    for (uint32_t k = 0; k < p->node_count; k++) {
        level[k] = (uint8_t)L->nodes[p->node_first + k].level;
        if (chaining && level[k] == 0)
            last0 = k;
    }
    *want = MW_NO_NODE;
    if (p->flags & MW_NODES_CHAINED && last0 != MW_NO_NODE)
        *want = L->prev0[p->node_first];
    return last0;
}

int mw_dec_take_nodes(mw_decoder *d, dseg *g, const mw_packet_head *p, int conceal,
                      const int32_t *stand)
{
    const mw_layout *L = g->L;
    if ((uint64_t)p->node_first + p->node_count > L->count ||
        (uint64_t)p->vtx_first + p->vtx_count > d->h.nv)
        return MW_ECORRUPT;
    uint8_t *level = malloc((size_t)p->node_count + 1);
    if (!level)
        return MW_ENOMEM;
    uint32_t want, last0 = mw_dec_packet_nodes(d, L, p, level, &want);
    const int32_t *ref = NULL, *ref_res = NULL;
    int guessed = 0, err = MW_OK;
    uint32_t r1 = p->vtx_first + p->vtx_count;
    ref_slot *rs = want != MW_NO_NODE ? mw_dec_ref_find(d, g->index, want, p->vtx_first, r1, 0)
                                      : NULL;
    if (p->flags & MW_NODES_CHAINED) {
        if (want == MW_NO_NODE) {
            err = MW_ECORRUPT;
        } else if (rs) {
            ref = rs->q + (size_t)p->vtx_first * 3;
            if (rs->res_nvr && rs->res_r0 == p->vtx_first && rs->res_nvr == p->vtx_count)
                ref_res = rs->res + (size_t)p->vtx_first * 3;
        } else if (!conceal) {
            err = WAIT_FOR_REF;
        } else if (stand) {
            ref = stand;
            guessed = 1;
        } else if (!d->stand_in && !(d->stand_in = malloc(d->nch * sizeof(*d->stand_in)))) {
            err = MW_ENOMEM;
        } else {
            guessed = 1;
            mw_dec_stand_in(d, g, want, p->vtx_first, r1, p->step, d->stand_in);
            ref = d->stand_in;
        }
    }
    /* The worst case this packet could add: every block of its nodes, and
     * the coder's work memory for one node. */
    uint64_t blocks_touched = ((uint64_t)p->vtx_count + BLOCK_VERTS - 1) / BLOCK_VERTS + 1;
    uint64_t newmem = (uint64_t)p->node_count *
        (blocks_touched * BLOCK_VALUES * sizeof(float) + d->nblocks * sizeof(float *) +
         ((uint64_t)d->h.nv + 7) / 8);
    if (err == MW_OK &&
        d->mem + newmem + (uint64_t)p->vtx_count * 3 * sizeof(int32_t) > d->s.max_memory)
        err = MW_ELIMIT;
    /* A reference's residuals are worth keeping with it only in the
     * default profile (the paper's Huffman coder has no prediction); last0
     * is a node only there. */
    int32_t *keep_res = NULL;
    if (err == MW_OK && last0 != MW_NO_NODE &&
        (d->last0_res || (d->last0_res = malloc(d->nch * sizeof(*d->last0_res)))))
        keep_res = d->last0_res;
    if (err == MW_OK) {
        mw_coefblock blk = {.level = level, .count = p->node_count, .r0 = p->vtx_first,
                            .nvr = p->vtx_count, .version = d->h.version, .ref = ref,
                            .ref_guessed = guessed, .ref_res = ref_res, .last0_res = keep_res};
        node_sink ns = {d, g, p, last0, keep_res};
        err = mw_dec_coef_read(d, p, &blk, store_node, &ns);
    }
    free(level);
    if (err != MW_OK)
        return err;
    while (g->complete_ptr < L->count && g->received[L->by_start[g->complete_ptr]] == d->h.nv)
        g->complete_ptr++;
    return MW_OK;
}
