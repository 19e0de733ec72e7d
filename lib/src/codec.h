/*
 * Definitions the encoder and the decoder share: how a segment is laid out
 * in nodes, how vertices are ordered, and the syntax of each packet.
 * doc/format.md is the bit-level description of what these produce.
 */
#ifndef MW_CODEC_H
#define MW_CODEC_H

#include <math.h>
#include <stddef.h>
#include <stdint.h>

#include "meshwave/meshwave.h"
#include "bitio.h"
#include "bspline.h"

#define MW_MAGIC "meshwave"
#define MW_MAGIC_LEN 8

/* A segment has at most 2^16 + 3 frames (J <= 16): this bounds the node
 * tables a stream can make a decoder build. Longer animations use segments. */
#define MW_MAX_LEVEL 16
#define MW_MAX_SEGMENT_FRAMES ((1u << MW_MAX_LEVEL) + 3)
#define MW_MAX_TOTAL_FRAMES ((uint64_t)1 << 40)

/* ---- order.c: nodes, their supports and the transmission order ---- */

/* One wavelet coefficient position (a row of the bspline layout) and the
 * frames of its segment that it changes. */
typedef struct mw_node {
    uint32_t row;    /* row in the bspline layout */
    uint32_t s, e;   /* first and last frame (segment-relative) whose positions
                        it changes; with an integrating pre-filter e = n - 1 */
    uint32_t se;     /* last frame whose pre-filtered sample it changes */
    uint32_t level;  /* 0 for c^0, j + 1 for d^j */
} mw_node;

/* One term of a frame's reconstruction: node index and its weight there. */
typedef struct mw_term {
    uint32_t node;
    float weight;
} mw_term;

typedef struct mw_layout {
    uint32_t n;          /* frames in the segment */
    int J;               /* level: 2^J + 3 >= n */
    int j0;              /* coarsest level of the transform */
    uint32_t count;      /* nodes that touch a real frame; only these are sent */
    mw_node *nodes;      /* in transmission order */
    double *norm;        /* L2 norm, over real frames, of each node's effect on
                            the positions (after the inverse pre-filter) */
    uint32_t *frame_start; /* n + 1 offsets into terms, per frame */
    mw_term *terms;      /* per frame, the nodes whose sample weight is nonzero,
                            in row order, so every decode sums alike */
    uint32_t *by_start;  /* node indices sorted by s (ties by index) */
    uint32_t *prev0;     /* per node: the last level-0 node before it in
                            transmission order, MW_NO_NODE if none */
} mw_layout;

#define MW_NO_NODE UINT32_MAX

/* Builds the layout of a segment of n frames (1..MW_MAX_SEGMENT_FRAMES)
 * whose transform has at most `levels` levels (1..MW_MAX_LEVELS): it stops
 * at level j0 = max(0, J - levels). Returns MW_OK, MW_EINVAL, MW_ENOMEM. */
int mw_layout_build(mw_layout *L, uint32_t n, mw_order order, mw_prefilter pf,
                    uint32_t levels);
void mw_layout_free(mw_layout *L);

/* ---- topology.c: vertex traversal and neighbours, topology coding ---- */

typedef struct mw_topology {
    uint32_t nv, nt;
    uint32_t *tris;       /* 3 * nt, vertex ids */
    uint32_t *order;      /* traversal position -> vertex id */
    uint32_t *rank;       /* vertex id -> traversal position */
    uint32_t *nbr_start;  /* nv + 1 offsets into nbr, per traversal position */
    uint32_t *nbr;        /* earlier neighbours of each position, as positions */
} mw_topology;

/* Copies the triangles and derives the traversal (breadth first over the
 * edges, from the lowest unvisited vertex id) and each vertex's neighbours
 * that come earlier in it. MW_EINVAL for an index >= nv, MW_ENOMEM. */
int mw_topology_build(mw_topology *t, uint32_t nv, const uint32_t *tris, uint32_t nt);
void mw_topology_free(mw_topology *t);

/* Range-codes the triangle list into w. */
int mw_topology_write(mw_bytes *w, uint32_t nv, const uint32_t *tris, uint32_t nt);
/* Decodes nt triangles over nv vertices from exactly size bytes into tris
 * (3 * nt, allocated by the caller). MW_ECORRUPT on any inconsistency. */
int mw_topology_read(const uint8_t *data, size_t size, uint32_t nv, uint32_t nt,
                     uint32_t *tris);

/* ---- filter.c: the pre-filters ---- */

/* Writes the pre-filtered signal of nch channels: x[k * xstride + c] for
 * k < n from frames[k * fstride + c] (k < n) and the reference ref[c] (the
 * decoder's key), then pads rows n..m-1 with "at rest" values. */
void mw_prefilter_forward(mw_prefilter pf, const float *frames, size_t fstride,
                          const float *ref, uint32_t n, size_t m, size_t nch,
                          double *x, size_t xstride);

/* ---- quant.c: thresholds and quantisers ---- */

/* The threshold that keeps the fraction keep of the values (by magnitude):
 * values with |v| >= it are kept. Sorts a copy of a sample; O(n). */
double mw_keep_threshold(const float *v, size_t n, double keep);
/* |quantised value| <= this (MW_COEF_MAX of coefcode.c below). */
#define MW_QUANT_MAX 268435455.0
/* c / step rounded half away from zero, clamped to +-MW_QUANT_MAX. Written
 * without branches, so that loops of it vectorise: truncation is symmetric
 * (the sign can go on last), and clamping |q| + 1/2 to MW_QUANT_MAX + 1/2
 * truncates to the same as clamping |q| first (rounding is monotone). */
static inline int32_t mw_quantize(double c, double step)
{
    double q = c / step, h = fabs(q) + 0.5;
    h = h > MW_QUANT_MAX + 0.5 ? MW_QUANT_MAX + 0.5 : h;
    return (int32_t)copysign(h, q);
}

/* Per-node quantiser step of the default profile: base / norm, so that every
 * node's quantisation error costs the same in position space. */
static inline double mw_node_step(double base, double norm)
{
    return norm > 1e-30 ? base / norm : base;
}

/* Rounded mean of cnt integers summing to sum (cnt > 0): floor(sum/cnt + 1/2),
 * exact in integers so that encoder and decoder always agree. */
static inline int64_t mw_round_mean(int64_t sum, int64_t cnt)
{
    int64_t num = 2 * sum + cnt, den = 2 * cnt;
    int64_t q = num / den;
    return (num % den != 0 && (num < 0)) ? q - 1 : q;
}

static inline uint32_t mw_zigzag(int64_t v)
{
    return (uint32_t)(v < 0 ? ((uint64_t)(-v) << 1) - 1 : (uint64_t)v << 1);
}

static inline int64_t mw_unzigzag(uint32_t u)
{
    return (u & 1) ? -(int64_t)(((uint64_t)u + 1) >> 1) : (int64_t)(u >> 1);
}

/* ---- keyframe.c: the positions a segment starts from ---- */

typedef struct mw_coeftables mw_coeftables;

/* Codes 3 * nv positions given in traversal order. step == 0 writes raw
 * float32; otherwise positions are quantised on a grid of that step and
 * predicted from earlier neighbours, by the coefficient coder with tab's
 * stencils (the current format) or, with tab NULL, as format version 1
 * did. decoded receives what the decoder will rebuild. MW_EINVAL when step
 * is too small for the positions' range. */
int mw_key_write(mw_bytes *w, const mw_topology *t, mw_coeftables *tab, const float *pos,
                 double step, float *decoded);
/* Reads a key written by mw_key_write into a stream of format version. MW_ECORRUPT
 * on a bad one. */
int mw_key_read(mw_reader *r, const mw_topology *t, mw_coeftables *tab, int version, float *pos);

/* ---- coefcode.c: coefficient nodes ---- */

/* Coefficients are bounded so that predictions and residuals stay far
 * inside 32 bits; the quantiser clamps to this. */
#define MW_COEF_MAX ((1 << 28) - 1)

/* Prediction tables derived from the topology alone (the parallelograms
 * across each edge), built once per stream by both sides, with the work
 * memory of the coder (stencils of recent vertex ranges, per-level
 * buffers) kept from packet to packet. One per encoder or decoder: coding
 * changes it, so it is not shared between threads. (Declared above, for
 * the keys.) */

/* MW_OK or MW_ENOMEM; safe on any triangle list mw_topology_build took. */
int mw_coeftables_build(mw_coeftables **out, const mw_topology *t);
void mw_coeftables_free(mw_coeftables **tab); /* takes NULL; clears *tab */

/* Quantised coefficients of one packet: count nodes, each of 3 * nvr values
 * (vertex positions r0 .. r0 + nvr in traversal order, x y z interleaved),
 * with each node's level (0 for c^0, j + 1 for d^j). Node k's values are at
 * q + k * stride (stride 0: 3 * nvr, one after the other), or, when values
 * is set, what values(ctx, k, tmp) returns: tmp (room for 3 * nvr, filled
 * by it) or values it keeps; the writer asks for a node more than once.
 * nonzero, if not NULL, says per node whether any of its values is
 * nonzero, so that the writer need not scan them. */
typedef struct mw_coefblock {
    const int32_t *q;      /* each |q| <= MW_COEF_MAX */
    const uint8_t *level;  /* count */
    uint32_t count;
    uint32_t r0, nvr;
    size_t stride;
    const uint8_t *nonzero;
    const int32_t *(*values)(void *ctx, uint32_t k, int32_t *tmp);
    void *ctx;
    int version;           /* the stream's format version (the coding differs a little) */
    const int32_t *ref;    /* default profile: the level-0 reference of a chained
                              packet, 3 * nvr values over the packet's vertices, or NULL */
    int ref_guessed;       /* ref is a stand-in for a lost one: values out of range
                              are clamped, not corrupt */
    /* Reading only, both optional: ref's spatial residuals over this vertex
     * range (the coder would otherwise compute them from ref), and where to
     * put those of the block's last level-0 node (or zeros if it is zero),
     * written before the sink receives that node. A chained packet's
     * reference is the previous packet's last level-0 node: kept with it,
     * they spare the next packet one node of spatial prediction. */
    const int32_t *ref_res;
    int32_t *last0_res;
} mw_coefblock;

int mw_coef_write(mw_bytes *w, mw_profile profile, const mw_topology *t, mw_coeftables *tab,
                  const mw_coefblock *b);
/* Receives node k of a packet as it is decoded: its 3 * nvr values, or
 * NULL when they are zero throughout. The values are valid during the call
 * only. A negative return stops decoding and is returned. */
typedef int (*mw_coef_sink)(void *opaque, uint32_t k, const int32_t *q);
/* Decodes a packet's nodes one at a time into sink (b->q is not used), so
 * that the decoder never holds more than one node's quantised values.
 * Safe on untrusted data: MW_ECORRUPT on a bad payload, MW_ENOMEM. */
int mw_coef_read(const uint8_t *data, size_t size, mw_profile profile, const mw_topology *t,
                 mw_coeftables *tab, const mw_coefblock *b, mw_coef_sink sink, void *opaque);

/* Encoder side, default profile: a quantiser that rounds each value around
 * the coder's own prediction, to nearest or one step toward it when that
 * lowers error + lambda x bits (the bits priced by models adapting as the
 * coder's do), over the whole vertex range. Nodes go in transmission order
 * after mw_coefquant_start; with refit, it takes the temporal weights fitted
 * over the passes since the last refit (zero before any), else it keeps
 * them, so that two passes alike quantise alike. */
typedef struct mw_coefquant mw_coefquant;
/* Uses tab's stencils of the whole range: tab must outlive it. */
int mw_coefquant_create(mw_coefquant **out, const mw_topology *t, mw_coeftables *tab);
void mw_coefquant_destroy(mw_coefquant **cq); /* takes NULL; clears *cq */
void mw_coefquant_start(mw_coefquant *cq, int refit);
/* x: the node's coefficients of vertex positions 0 .. nvr - 1 (nvr <= V;
 * fewer make a cheaper estimate, every vertex's earlier neighbours being
 * among them), quantised with step 1 / inv_step into q (3 nvr, each |q| <=
 * MW_COEF_MAX); lambda in squared steps per bit, 0 rounds to nearest.
 * MW_OK or MW_ENOMEM. */
int mw_coefquant_node(mw_coefquant *cq, const float *x, uint32_t nvr, double inv_step,
                      unsigned level, double lambda, int32_t *q);

/* ---- packet.c: packet syntax ---- */

typedef struct mw_header {
    int version;
    mw_profile profile;
    mw_prefilter prefilter;
    mw_order order;
    uint32_t levels;  /* wavelet levels per segment, 1..MW_MAX_LEVELS */
    uint32_t nv, nt;
    uint64_t total_frames;
    uint32_t segment_frames;
    uint32_t fps_num, fps_den;
    const uint8_t *topology; size_t topology_size; /* coded triangles */
    const uint8_t *key; size_t key_size;           /* coded key of segment 0 */
} mw_header;

/* The fields that start KEY and NODES packets. */
typedef struct mw_packet_head {
    mw_packet_type type;
    uint32_t segment;
    uint64_t seg_start;
    uint32_t seg_frames;
    /* NODES only: */
    uint32_t first_off, last_off;   /* frames touched, relative to seg_start */
    uint32_t node_first, node_count;
    uint32_t vtx_first, vtx_count;
    float step;
    uint8_t flags;                  /* version 2: MW_NODES_* */
    uint8_t levels;                 /* version 3, KEY and NODES: the segment's wavelet
                                       levels, 1 .. the header's; 0 before (the header's) */
    const uint8_t *body; size_t body_size; /* KEY: the key; NODES: the coefficients */
} mw_packet_head;

/* NODES flags (format version 2): the packet's level-0 nodes continue from
 * the last level-0 node before it in transmission order (doc/format.md §6.1). */
#define MW_NODES_CHAINED 1u

void mw_header_write(mw_bytes *w, const mw_header *h);
/* Parses a header payload; MW_ECORRUPT, MW_EVERSION. Pointers point into data. */
int mw_header_read(const uint8_t *data, size_t size, mw_header *h);

void mw_packet_head_write(mw_bytes *w, const mw_packet_head *p);
/* version: the stream's; 0 reads only the fields every version shares (what
 * places a packet), not where its body starts. */
int mw_packet_head_read(const uint8_t *data, size_t size, int version, mw_packet_head *p);

void mw_end_write(mw_bytes *w, uint64_t total_frames);
int mw_end_read(const uint8_t *data, size_t size, uint64_t *total_frames);

#endif
