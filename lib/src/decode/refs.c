#include "decode/refs.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "decode/conceal.h"
#include "decode/vmask.h"
#include "quant/quant.h"

ref_slot *mw_dec_ref_find(mw_decoder *d, uint32_t seg, uint32_t node, uint32_t r0, uint32_t r1,
                          int nearest)
{
    ref_slot *best = NULL;
    for (unsigned i = 0; i < REF_SLOTS; i++) {
        ref_slot *s = &d->refs[i];
        if (!s->used || s->seg != seg || !mw_vmask_covers(s->mask, r0, r1))
            continue;
        if (s->node == node)
            return s;
        if (nearest && s->node < node && (!best || s->node > best->node))
            best = s;
    }
    return best;
}

int mw_dec_ref_store(mw_decoder *d, uint32_t seg, uint32_t node, const int32_t *q,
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
    mw_vmask_mark(s->mask, &dummy, r0, r0 + nvr);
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

/* A guessed coefficient, rounded and within the coder's range. */
static int32_t clamp_coef(double x)
{
    double v = floor(x + 0.5);
    if (!(v == v))
        return 0;
    return (int32_t)(v > MW_COEF_MAX ? MW_COEF_MAX : v < -MW_COEF_MAX ? -MW_COEF_MAX : v);
}

/* The stand-in, where the segment still holds earlier level-0 nodes at a
 * position, is their motion carried on to want (conceal.c: the scaling
 * nodes follow the motion); elsewhere the latest earlier reference held,
 * rescaled to want's quantiser step, or zeros if there is none. Node steps
 * differ by their norms (§6 of doc/format.md) and by their packets' Δ,
 * which can change along time: step is the waiting packet's Δ, which our
 * encoder gives a chained packet's reference too. What the guess misses
 * then runs on through the chained packets to the end of the segment. */
void mw_dec_stand_in(mw_decoder *d, const dseg *g, uint32_t want, uint32_t r0, uint32_t r1,
                     double step, int32_t *out)
{
    size_t cnt = (size_t)(r1 - r0) * 3;
    ref_slot *a = mw_dec_ref_find(d, g->index, want, r0, r1, 1);
    if (!a) {
        memset(out, 0, cnt * sizeof(*out));
    } else {
        const int32_t *q = a->q + (size_t)r0 * 3;
        double k = g->L->norm[a->node] > 0 ? g->L->norm[want] / g->L->norm[a->node] : 1.0;
        /* Both steps are finite and positive (packet.c), but a corrupt pair
         * can overflow their ratio, and 0 x inf would reach the integer cast. */
        double ratio = a->step / step;
        if (d->h.profile == MW_PROFILE_DEFAULT && isfinite(ratio) && ratio > 0)
            k *= ratio;
        for (size_t i = 0; i < cnt; i++)
            out[i] = clamp_coef((double)q[i] * k);
    }
    double wstep = mw_node_step(step, g->L->norm[want]);
    int usable = wstep > 0 && isfinite(wstep);
    uint32_t at = mw_dec_conceal_index(g, want);
    for (uint32_t r = r0; usable && at < g->L->nlevel0 && g->L->level0[at] == want && r < r1; r++) {
        float v[3];
        if (mw_dec_conceal_predict(g, at, r, 1, v))
            for (int c = 0; c < 3; c++)
                out[(size_t)(r - r0) * 3 + c] = clamp_coef(v[c] / wstep);
    }
}

int mw_dec_pending_keep(mw_decoder *d, const uint8_t *data, size_t size, const mw_packet_head *p)
{
    /* The stand-in is made now, from the references held now: by the time
     * the packet gives up waiting, later packets may have replaced them. */
    dseg *g = NULL;
    for (size_t i = 0; i < d->nsegs && !g; i++)
        if (d->segs[i]->index == p->segment)
            g = d->segs[i];
    if (!g || (uint64_t)p->node_first >= g->L->count)
        return MW_OK; /* its segment is gone: it is late */
    uint8_t *copy = malloc(size);
    int32_t *stand = malloc(((size_t)p->vtx_count * 3 + 1) * sizeof(*stand));
    if (!copy || !stand) {
        free(copy);
        free(stand);
        return MW_ENOMEM;
    }
    memcpy(copy, data, size);
    mw_dec_stand_in(d, g, g->L->prev0[p->node_first], p->vtx_first, p->vtx_first + p->vtx_count,
                    p->step, stand);
    pending_pkt *w = &d->pending[d->npending++];
    w->stand = stand;
    w->data = copy;
    w->size = size;
    w->seg = p->segment;
    w->first_frame = p->seg_start + p->first_off;
    d->pending_bytes += size;
    return MW_OK;
}

void mw_dec_pending_remove(mw_decoder *d, unsigned i)
{
    d->pending_bytes -= d->pending[i].size;
    free(d->pending[i].data);
    free(d->pending[i].stand);
    memmove(d->pending + i, d->pending + i + 1, (d->npending - i - 1) * sizeof(*d->pending));
    d->npending--;
}

void mw_dec_chain_drop(mw_decoder *d)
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

void mw_dec_chain_free(mw_decoder *d)
{
    mw_dec_chain_drop(d);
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
