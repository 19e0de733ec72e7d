/*
 * The decoder's state, shared by the files of decode/:
 *  decoder.c   the public API, the header, packets in and frames out;
 *  segments.c  the segments held, their nodes' blocks, and their release;
 *  nodes.c     a NODES packet into its segment's nodes;
 *  refs.c      chained packets: reference nodes, stand-ins, packets waiting;
 *  vmask.c     bitmaps of the vertex positions received;
 *  synth.c     a frame summed from the nodes that cover it;
 *  threads.c   packets decoded ahead by worker threads;
 *  conceal.c   predictions for lost keys, scaling nodes and segments.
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
#ifndef MW_DECODER_INTERNAL_H
#define MW_DECODER_INTERNAL_H

#include <stddef.h>
#include <stdint.h>

#include "common/packet.h"
#include "common/slab.h"
#include "dsp/dsp.h"
#include "entropy/coefcode.h"
#include "entropy/topology.h"
#include "meshwave/meshwave.h"
#include "transform/order.h"

/* Vertices per block of node values: 3 KiB of floats, small enough that an
 * output block and the block being added stay in L1. */
#define BLOCK_VERTS 256
#define BLOCK_VALUES (BLOCK_VERTS * 3)
_Static_assert(BLOCK_VALUES == MW_DSP_BLOCK, "the block loop's count is a block");
/* Complete frames are summed up to BATCH_FRAMES at a time, block by block,
 * so that a block of a node is fetched from memory once for all the frames
 * of the batch that use it, not once per frame: the sums are bound by
 * memory bandwidth. The batch buffer is kept under BATCH_BYTES. */
#define BATCH_FRAMES 8
#define BATCH_BYTES ((size_t)16 << 20)

/* Errors kept for reporting; a stream that fails more often between two
 * calls loses the latest (each call reports one). */
#define MW_DEC_MAX_ERRORS 64

typedef struct dseg {
    uint32_t index;
    uint64_t start;
    uint32_t n;
    uint32_t levels;      /* of its transform */
    const mw_layout *L;
    float *key;           /* traversal order; NULL until known */
    int key_guessed;      /* key is a prediction (conceal.c), not the KEY's */
    float ***coef;        /* per node: its blocks of dequantised values (NULL
                             when zero), or NULL when the node is zero so far */
    uint32_t *received;   /* per node: vertices received */
    uint8_t **vmask;      /* per node: received vertex positions (bitmap) */
    uint32_t complete_ptr;/* first entry of L->by_start not yet complete */
    uint32_t conceal_ptr; /* first entry of L->by_start not yet decided by
                             mw_dec_conceal_nodes */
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

/* What decoding a chained packet answers when its reference is not held
 * and it may wait for it. */
#define WAIT_FOR_REF 1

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
    double *tmp_p, *tmp_v;
    uint32_t nblocks;     /* blocks of BLOCK_VERTS vertices in a node */
    mw_dsp dsp;           /* the hot loops this machine runs best */
    float *batch;         /* batch_frames frames of whole blocks, traversal order */
    uint32_t batch_frames;
    uint64_t batch_first; /* absolute frame of batch[0] */
    uint32_t batch_count; /* frames held; 0: none */
    mw_slab blocks;       /* where the nodes' blocks come from */
    ref_slot refs[REF_SLOTS];
    uint64_t ref_stamp;
    pending_pkt pending[MAX_PENDING];
    unsigned npending;
    size_t pending_bytes;
    int32_t *stand_in;    /* nch values: a lost reference's stand-in */
    int32_t *last0_res;   /* nch values: the coder's residuals of a packet's last level-0 node */
    unsigned threads;     /* workers for a stream (s.threads resolved); 1: none */
    struct mw_dec_pool *pool; /* threads.h; NULL without workers */
    /* Errors of packets taken in the background that no call has returned
     * yet, oldest first (threads.c). Here rather than in the pool: a new
     * header replaces the pool, and these are still owed to the caller. */
    int errs[MW_DEC_MAX_ERRORS];
    unsigned nerrs;
    /* conceal.c: the last frames output that a prediction may start from
     * (vertex order, hist[0] the latest), and what was predicted. */
    float *hist[2];
    uint64_t hist_frame[2];
    unsigned nhist;
    uint64_t concealed_keys, concealed_nodes, concealed_frames;
};

/* The stream's frame count as far as known: an END packet has the truth (a
 * live encoder may stop short of what its header announced), else the
 * header's, else 0. */
static inline uint64_t mw_dec_known_total(const mw_decoder *d)
{
    return d->end_total ? d->end_total : d->h.total_frames;
}

#endif
