/*
 * A pool of equal blocks cut from big slabs. Slabs grow from 64 KiB to
 * MW_HUGE_PAGE and are kept until the pool is drained: a user that reaches
 * its peak early and then recycles saves the page faults and the
 * allocator's bookkeeping of one malloc per block, and big slabs get huge
 * pages where the system offers them (bigbuf.h).
 */
#ifndef MW_SLAB_H
#define MW_SLAB_H

#include <stddef.h>

typedef struct mw_slab {
    size_t block_bytes;
    void *free_blocks;    /* released blocks, linked through their first bytes */
    void *slab;           /* the newest slab blocks are cut from; chained */
    size_t slab_size, slab_used;
} mw_slab;

/* An empty pool of blocks of block_bytes (a multiple of 64 keeps every
 * block on a cache line). Nothing is allocated until the first get. */
void mw_slab_init(mw_slab *s, size_t block_bytes);
/* A block, uninitialised; NULL when out of memory. */
void *mw_slab_get(mw_slab *s);
/* Gives block b (from this pool) back for reuse. */
void mw_slab_put(mw_slab *s, void *b);
/* Frees every slab; only when no block is in use. The pool stays usable. */
void mw_slab_drain(mw_slab *s);

#endif
