/*
 * Vertex traversal and neighbours, and the coding of the triangle list.
 */
#ifndef MW_TOPOLOGY_H
#define MW_TOPOLOGY_H

#include <stddef.h>
#include <stdint.h>
#include "meshwave/meshwave.h"
#include "common/bitio.h"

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

#endif
