/*
 * Entropy coding of quantised coefficient nodes (both profiles), and the
 * default profile's coder-aware quantiser.
 */
#ifndef MW_COEFCODE_H
#define MW_COEFCODE_H

#include <stddef.h>
#include <stdint.h>
#include "meshwave/meshwave.h"
#include "common/bitio.h"
#include "entropy/topology.h"
#include "quant/quant.h"

/* Prediction tables derived from the topology alone (the parallelograms
 * across each edge), built once per stream by both sides, with the work
 * memory of the coder (stencils of recent vertex ranges, per-level
 * buffers) kept from packet to packet. One per encoder or decoder: coding
 * changes it, so it is not shared between threads. */
typedef struct mw_coeftables mw_coeftables;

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

#endif
