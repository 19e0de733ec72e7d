/*
 * The encoder's internals, shared by the files of encode/ and by nothing
 * else. The stages, from frames to packets:
 *
 *   encoder.c     the public API: the frame buffer, the header and END
 *   plan.c        how the buffered frames are cut into segments, and each
 *                 segment's levels and error share (measured on miniatures)
 *   segment.c     one segment at given levels and error: key, transform,
 *                 quantiser, packets
 *   ratecontrol.c the base step that meets the error (or the bit rate)
 *   steps.c       steps that vary along time at the same overall error
 *   quantiser.c   node steps, nearest rounding and the predictive quantiser
 *   packetize.c   nodes into packets, and the KEY packet
 *
 * Arrows go down that list: the planner codes miniatures through
 * segment.c, never through the public API.
 */
#ifndef MW_ENCODER_INTERNAL_H
#define MW_ENCODER_INTERNAL_H

#include <math.h>
#include <stddef.h>
#include <stdint.h>

#include "meshwave/meshwave.h"
#include "common/bitio.h"
#include "entropy/coefcode.h"
#include "entropy/topology.h"
#include "quant/quant.h"
#include "transform/bspline.h"
#include "transform/order.h"

/* Steps along time (steps.c): a node's step is the base times
 * 2^((k - STEP_UNIT) / 2) for its class k, 1/4 .. 4 in half octaves. */
#define STEP_CLASSES 9
#define STEP_UNIT 4
/* The vertices that stand for the whole mesh when the encoder measures
 * bytes (steps along time, the planner's miniatures): every vertex of a
 * mesh of at most ALLOC_VERTICES, else ALLOC_PATCHES runs of the
 * traversal spread over it. */
#define ALLOC_VERTICES 1024
#define ALLOC_PATCHES 8

/* Receives a finished packet: takes b's buffer (and frees it on failure).
 * MW_OK or MW_ENOMEM. */
typedef int (*mw_packet_sink)(void *ctx, mw_bytes *b, const mw_packet *meta);

/* One segment to code: where it sits in the stream and what the planner
 * chose for it. */
typedef struct mw_segment {
    uint32_t index;   /* its number in the stream */
    uint64_t start;   /* its first frame */
    uint32_t frames;
    uint32_t levels;  /* wavelet levels, 1 .. the settings' */
    double target;    /* --rmse mode: the RMS vertex error to aim at */
    double diag;      /* the bounding-box diagonal of what the stream has seen */
    int code_key;     /* send a KEY packet first (every segment but the first,
                         whose key is in the header) */
} mw_segment;

/*
 * The coder of segments for one stream (or one miniature): its settings,
 * the mesh, and the work memory kept from one segment to the next. The
 * fields below "the segment being coded" are valid during
 * mw_segenc_encode only.
 */
typedef struct mw_segenc {
    mw_encoder_settings s;
    const mw_topology *topo;
    mw_coeftables *ctab;   /* the coefficient coder's prediction tables */
    size_t nch;            /* 3 * V */

    mw_coefquant *cq;      /* the predictive quantiser (default profile, effort 1) */
    mw_layout layout;      /* cached for the last segment length and levels */
    uint32_t layout_levels;
    uint8_t *level;        /* per node of the layout, its level */
    uint8_t *nonzero;      /* per node, whether its quantised row is nonzero */
    uint8_t *step_class;   /* per node, its step's multiplier class (steps.c) */
    int32_t *refq;         /* a chained packet's reference, quantised on demand */
    mw_bspline *bspline;   /* cached for its level */

    /* the segment being coded */
    mw_segment seg;
    float *buf;            /* its frames, then coefficient rows (one per node in
                              transmission order), then the rows quantised in
                              place (int32_t) */
    int quantised;         /* buf holds quantised rows */
    float *key;            /* the positions it starts from, as the decoder has them */
    mw_packet_sink sink;
    void *sink_ctx;
    int error;             /* sticky: a failed allocation while coding */
} mw_segenc;

/* ---- segment.c ---- */

/* Copies s (levels: the most a segment may have); the mesh and tables must
 * outlive the coder. MW_OK. */
int mw_segenc_init(mw_segenc *sc, const mw_encoder_settings *s, const mw_topology *t,
                   mw_coeftables *tab);
void mw_segenc_free(mw_segenc *sc);
/* The node rows a segment of n frames at levels takes (at least n are
 * needed for its frames). MW_OK, MW_EINVAL, MW_ENOMEM. */
int mw_segenc_rows(mw_segenc *sc, uint32_t n, uint32_t levels, size_t *rows);
/* Codes seg from the frames in *buf (seg->frames rows of 3 V, in traversal
 * order; *rows rows allocated, grown with mw_bigbuf_realloc when the
 * segment has more nodes; overwritten). key: the positions the segment
 * starts from, as the decoder has them; with seg->code_key it is coded
 * from the first frame first and replaced by what the decoder will have.
 * Packets go to sink. MW_OK or MW_ENOMEM. */
int mw_segenc_encode(mw_segenc *sc, const mw_segment *seg, float **buf, size_t *rows,
                     float *key, mw_packet_sink sink, void *sink_ctx);

/* The diagonal of a box, and the same at least MW_EXTENT_MIN, the one
 * errors are relative to. */
double mw_enc_box_extent(const float bmin[3], const float bmax[3]);
double mw_enc_box_diag(const float bmin[3], const float bmax[3]);
/* The key's grid step: fine enough that the wavelet does not have to carry
 * its rounding, coarse enough not to spend bits on invisible precision.
 * It follows the setting's error, not a segment's share of it, so that
 * every key of a stream lies on one grid whatever the planner cuts. */
double mw_enc_key_step(const mw_encoder_settings *s, double diag, double base_step);
/* Codes frame0 (traversal order) as a key at the step into w, falling back
 * to exact floats where the grid is too fine for the range; decoded gets
 * what the decoder will rebuild. MW_OK or a negative code. */
int mw_enc_key_write(mw_bytes *w, const mw_topology *t, mw_coeftables *tab, const float *frame0,
                     double step, float *decoded);
/* The header payload of a stream with these settings over the mesh t,
 * whose coded triangles are topology, starting at frame0 (traversal order)
 * in a box of diagonal diag; key gets the decoded key. MW_OK or MW_ENOMEM. */
int mw_enc_header_write(mw_bytes *w, const mw_encoder_settings *s, const mw_topology *t,
                        mw_coeftables *tab, const mw_bytes *topology, const float *frame0,
                        double diag, float *key);

/* ---- plan.c ---- */

/* How the buffered frames are coded: in order, parts[0] then parts[1]. */
typedef struct mw_part_plan {
    uint32_t frames;
    uint32_t levels;       /* wavelet levels */
    double error_scale;    /* the part's RMS error relative to the setting's */
} mw_part_plan;

typedef struct mw_plan {
    uint32_t parts;        /* 1, or 2 when cut where the motion comes to rest */
    mw_part_plan part[2];
} mw_plan;

/* Plans the n buffered frames (traversal order, rows of 3 V) of a stream
 * coded with s over t, whose error is relative to diag. With measure
 * unset, one part at the setting's levels. MW_OK or MW_ENOMEM. */
int mw_enc_plan(const mw_encoder_settings *s, const mw_topology *t, const float *frames,
                uint32_t n, double diag, int measure, mw_plan *plan);

/* ---- encoder.c: one buffer of frames, planned then coded ---- */

/* The frames buffered when a segment was full (or the input ended): what
 * plan.c and segment.c make of them does not depend on the rest of the
 * stream, so that with threads several are coded at once (threads.c). */
typedef struct mw_enc_batch {
    float *buf;           /* n frames, then the coder's rows; owned */
    size_t rows;          /* rows allocated */
    uint32_t n;
    double diag;          /* of the box the stream had seen by then */
    uint64_t start;       /* its first frame */
    uint32_t index;       /* its first segment: known once the batches before are planned */
    float *key;           /* 3 V: the header's key for segment 0, else room for one */
    mw_plan plan;
} mw_enc_batch;

/* Plans b. MW_OK or MW_ENOMEM. */
int mw_enc_batch_plan(const mw_encoder_settings *s, const mw_topology *t, int measure,
                      mw_enc_batch *b);
/* Codes the planned b with sc, packets to sink. MW_OK or MW_ENOMEM. */
int mw_enc_batch_code(const mw_encoder_settings *s, mw_segenc *sc, mw_enc_batch *b,
                      mw_packet_sink sink, void *sink_ctx);

/* ---- threads.c ---- */

/* Batches coded by worker threads (mw_encoder_settings.threads > 1) and
 * by the calling thread while it waits, each with a segment coder of its
 * own; their packets come out in stream order. */
typedef struct mw_enc_pool mw_enc_pool;
/* threads workers; the calling thread codes with sc (the encoder's own).
 * The settings, mesh and sc must outlive the pool. MW_OK or MW_ENOMEM. */
int mw_enc_pool_start(mw_enc_pool **out, const mw_encoder_settings *s, const mw_topology *t,
                      int measure, mw_segenc *sc, unsigned threads);
/* Drops the batches not taken yet, waits for those being coded and stops
 * the workers; takes NULL; clears *pool. */
void mw_enc_pool_stop(mw_enc_pool **pool);
/* The batches that may be queued when one more is submitted. */
unsigned mw_enc_pool_room(const mw_enc_pool *pool);
/* Queues b (taken over: the caller forgets its buffer and key), its first
 * segment numbered index when no batch is queued (else after theirs). At
 * most mw_enc_pool_room batches may be queued. */
void mw_enc_pool_submit(mw_enc_pool *pool, const mw_enc_batch *b, uint32_t index);
/* Hands the packets of the coded batches at the head of the queue to sink,
 * in order, and sets *next_index past their segments, waiting (and
 * coding) until at most keep batches are queued. MW_OK, or the first
 * error of a batch (the packets after it are dropped). */
int mw_enc_pool_collect(mw_enc_pool *pool, unsigned keep, mw_packet_sink sink, void *sink_ctx,
                        uint32_t *next_index);

/* ---- quantiser.c ---- */

/* The step of a node's packet: the base times its class's multiplier. */
double mw_enc_packet_step(const mw_segenc *sc, double base, uint32_t node);
/* The step of the node's values: the packet's over the node's norm. */
double mw_enc_node_step(const mw_segenc *sc, double base, uint32_t node);

/* Rounding to nearest, below threshold to zero. Inline: the error
 * estimates run it over millions of values in loops that vectorise. */
static inline int32_t mw_enc_quantize_value(double c, double step, double threshold)
{
    if (fabs(c) < threshold)
        return 0;
    return mw_quantize(c, step);
}

/* Quantises the segment's rows in place and notes which rows are nonzero. */
void mw_enc_quantize_segment(mw_segenc *sc, double base, double threshold);
/* Node k of a run starting at node i0, over positions [r0, r0 + nvr),
 * quantised into q (a mw_coefblock.values callback; ctx: mw_enc_qnode). */
typedef struct mw_enc_qnode {
    const mw_segenc *sc;
    uint32_t i0, r0, nvr;
    double base, threshold;
} mw_enc_qnode;
const int32_t *mw_enc_quantize_node(void *ctx, uint32_t k, int32_t *q);
/* Requantises the segment with the predictive quantiser at the error want
 * and leaves the rows quantised; *base becomes its base. On failure *base
 * stays the nearest-rounding one, which meets want. */
void mw_enc_predictive_quantiser(mw_segenc *sc, double *base, double want);

/* ---- ratecontrol.c ---- */

/* Chooses the segment's quantiser (base step, threshold), and its steps
 * along time where they pay (steps.c). */
void mw_enc_choose_quantiser(mw_segenc *sc, double *base, double *threshold);
/* The squared rounding errors of a node's ns sampled coefficients. */
double mw_enc_sample_row_sse(const float *row, size_t ns, double step, double threshold);
/* The exact RMS vertex error that quantising with base would give, on a
 * sample of the channels. */
double mw_enc_exact_rmse(const mw_segenc *sc, double base, double threshold);
/* Channels sampled by the exact checks: every stride-th, within the
 * budget; no more than max_values coefficients kept (0: no bound). */
size_t mw_enc_exact_stride(const mw_segenc *sc, size_t max_values);
/* The RMS vertex error of ns channels, sampled from nch of nvr vertices,
 * whose coefficient errors are errs (count x ns, node by node). INFINITY
 * when out of memory. */
double mw_enc_kept_rmse(const mw_segenc *sc, const float *errs, size_t ns, size_t nch,
                        uint32_t nvr);

/* ---- steps.c ---- */

/* Sets sc->step_class for the segment at base where steps that vary along
 * time promise fewer bytes at the same estimated error (*adapted then 1).
 * sample: ns channels of every node (ratecontrol.c). */
void mw_enc_allocate_steps(mw_segenc *sc, double base, const float *sample, size_t ns,
                           int *adapted);

/* ---- packetize.c ---- */

/* Codes nodes [i0, i1) over positions [r0, r0 + nvr) into b (head + body):
 * from the rows quantised in place, else quantising them as the coder asks
 * for them; may_chain lets the level-0 nodes continue from the last one
 * before. MW_OK or MW_ENOMEM. */
int mw_enc_code_packet(mw_segenc *sc, mw_bytes *b, uint32_t i0, uint32_t i1, uint32_t r0,
                       uint32_t nvr, double base, double threshold, int may_chain);
/* Cuts the segment's nodes into packets near the target size and sends
 * them; with only_size, just returns the bytes they would take. -1 when
 * out of memory. */
int64_t mw_enc_packetize(mw_segenc *sc, double base, double threshold, int only_size);
/* Codes frame0 as the segment's KEY packet and sends it; sc->key gets what
 * the decoder will have. */
void mw_enc_emit_key(mw_segenc *sc, const float *frame0);

#endif
