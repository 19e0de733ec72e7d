/*
 * The nodes of a segment (wavelet coefficient positions), the frames each
 * one changes, and the order they are sent in.
 */
#ifndef MW_ORDER_H
#define MW_ORDER_H

#include <stdint.h>
#include "meshwave/meshwave.h"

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
    uint32_t *by_end;    /* node indices sorted by se (ties by index) */
    uint32_t *prev0;     /* per node: the last level-0 node before it in
                            transmission order, MW_NO_NODE if none */
    uint32_t *level0;    /* the level-0 node indices in row order (time order
                            of the scaling coefficients), nlevel0 of them */
    uint32_t nlevel0;
} mw_layout;

#define MW_NO_NODE UINT32_MAX

/* Builds the layout of a segment of n frames (1..MW_MAX_SEGMENT_FRAMES)
 * whose transform has at most `levels` levels (1..MW_MAX_LEVELS): it stops
 * at level j0 = max(0, J - levels). Returns MW_OK, MW_EINVAL, MW_ENOMEM. */
int mw_layout_build(mw_layout *L, uint32_t n, mw_order order, mw_prefilter pf,
                    uint32_t levels);
void mw_layout_free(mw_layout *L);

#endif
