/*
 * Packets of one segment: the KEY packet, and the nodes cut into NODES
 * packets near a target size (doc/format.md describes their syntax).
 */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "common/bitio.h"
#include "common/packet.h"
#include "encode/encoder_internal.h"

/* Without a packet_bytes setting, a segment is cut into about
 * DEFAULT_PACKETS packets (so that it still streams, and a lost packet
 * costs a small part of it) of DEFAULT_PACKET_MIN to DEFAULT_PACKET_BYTES
 * bytes: large packets let the coefficient coder learn its statistics and
 * predict across nodes. RTP asks for MTU-sized ones. */
#define DEFAULT_PACKET_BYTES 65536
#define DEFAULT_PACKET_MIN 1400
#define DEFAULT_PACKETS 16

/* Hands a packet to the segment's sink; a failure there is sticky. */
static void send(mw_segenc *sc, mw_bytes *b, const mw_packet *meta)
{
    if (b->error || sc->error) {
        sc->error = 1;
        mw_bytes_free(b);
        return;
    }
    if (sc->sink(sc->sink_ctx, b, meta) < 0)
        sc->error = 1;
}

void mw_enc_emit_key(mw_segenc *sc, const float *frame0)
{
    mw_bytes b;
    mw_bytes_init(&b);
    mw_packet_head h = {0};
    h.type = MW_PACKET_KEY;
    h.segment = sc->seg.index;
    h.seg_start = sc->seg.start;
    h.seg_frames = sc->seg.frames;
    h.levels = (uint8_t)sc->seg.levels;
    mw_packet_head_write(&b, &h);
    if (mw_enc_key_write(&b, sc->topo, sc->ctab, frame0, mw_enc_key_step(&sc->s, sc->seg.diag, 0.0),
                         sc->key) < 0)
        sc->error = 1;
    mw_packet meta = {0};
    meta.type = MW_PACKET_KEY;
    meta.segment = sc->seg.index;
    meta.first_frame = sc->seg.start;
    meta.last_frame = sc->seg.start + sc->seg.frames - 1;
    meta.frames_complete = sc->seg.start;
    meta.sync = 1;
    send(sc, &b, &meta);
}

/* Codes nodes [i0, i1) over vertex positions [r0, r0 + nvr) into b (head +
 * body): from the rows quantised in place, else quantising them as the
 * coder asks for them. */
int mw_enc_code_packet(mw_segenc *sc, mw_bytes *b, uint32_t i0, uint32_t i1, uint32_t r0,
                       uint32_t nvr, double base, double threshold, int may_chain)
{
    const mw_layout *L = &sc->layout;
    uint32_t first = UINT32_MAX, last = 0;
    mw_enc_qnode qx = {sc, i0, r0, nvr, base, threshold};
    mw_coefblock blk = {.level = sc->level + i0, .count = i1 - i0, .r0 = r0, .nvr = nvr,
                        .values = mw_enc_quantize_node, .ctx = &qx};
    if (sc->quantised) {
        blk.q = (const int32_t *)sc->buf + (size_t)i0 * sc->nch + (size_t)r0 * 3;
        blk.stride = sc->nch;
        blk.nonzero = nvr == sc->topo->nv ? sc->nonzero + i0 : NULL;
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
    int chained = may_chain && sc->s.profile == MW_PROFILE_DEFAULT && has0 && ref != MW_NO_NODE &&
                  sc->step_class[ref] == sc->step_class[i0];
    if (chained && sc->quantised) {
        blk.ref = (const int32_t *)sc->buf + (size_t)ref * sc->nch + (size_t)r0 * 3;
    } else if (chained) {
        if (!sc->refq && !(sc->refq = malloc(sc->nch * sizeof(*sc->refq))))
            return MW_ENOMEM;
        mw_enc_qnode rx = {sc, ref, r0, nvr, base, threshold};
        blk.ref = mw_enc_quantize_node(&rx, 0, sc->refq);
    }
    mw_packet_head h = {0};
    h.type = MW_PACKET_NODES;
    h.segment = sc->seg.index;
    h.seg_start = sc->seg.start;
    h.seg_frames = L->n;
    h.first_off = first;
    h.last_off = last;
    h.node_first = i0;
    h.node_count = i1 - i0;
    h.vtx_first = r0;
    h.vtx_count = nvr;
    h.step = (float)mw_enc_packet_step(sc, base, i0);
    h.flags = chained ? MW_NODES_CHAINED : 0;
    h.levels = (uint8_t)sc->seg.levels;
    b->size = 0;
    mw_packet_head_write(b, &h);
    return mw_coef_write(b, sc->s.profile, sc->topo, sc->ctab, &blk);
}

/* Cuts the segment's nodes into packets near the target size and queues
 * them; with only_size, just returns the bytes it would take. Runs of
 * nodes are grouped by the sizes the nodes take alone (an overestimate:
 * a run shares its statistics), and a node bigger than two packets alone is
 * split into vertex ranges, so that a lost packet costs a part of a node. */
int64_t mw_enc_packetize(mw_segenc *sc, double base, double threshold, int only_size)
{
    const mw_layout *L = &sc->layout;
    size_t target = sc->s.packet_bytes;
    uint32_t nv = sc->topo->nv;
    mw_bytes b;
    mw_bytes_init(&b);
    int64_t total = 0;
    size_t *alone = malloc((L->count ? L->count : 1) * sizeof(*alone));
    uint8_t *sent = calloc(L->count ? L->count : 1, 1);
    if (!alone || !sent)
        total = -1;
    for (uint32_t i = 0; i < L->count && total >= 0; i++) {
        if (mw_enc_code_packet(sc, &b, i, i + 1, 0, nv, base, threshold, 1) < 0)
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
                   sc->step_class[j] == sc->step_class[i]) /* one step a packet */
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
            if (mw_enc_code_packet(sc, &b, i, j, r0, r1 - r0, base, threshold, 1) < 0) {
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
            meta.segment = sc->seg.index;
            meta.first_frame = sc->seg.start + first;
            meta.last_frame = sc->seg.start + last;
            meta.frames_complete = sc->seg.start +
                (complete_ptr < L->count ? L->nodes[L->by_start[complete_ptr]].s : L->n);
            mw_bytes copy;
            mw_bytes_init(&copy);
            mw_bytes_put(&copy, b.buf, b.size);
            send(sc, &copy, &meta);
        }
        i = j;
    }
    mw_bytes_free(&b);
    free(alone);
    free(sent);
    return total;
}
