#include "common/slab.h"

#include <stdlib.h>
#include <string.h>

#include "common/bigbuf.h"

#define SLAB_MIN ((size_t)64 << 10)
#define SLAB_MAX MW_HUGE_PAGE
#define SLAB_HEAD 64 /* the chain pointer, padded to a cache line */

void mw_slab_init(mw_slab *s, size_t block_bytes)
{
    memset(s, 0, sizeof(*s));
    s->block_bytes = block_bytes;
}

void *mw_slab_get(mw_slab *s)
{
    void *b = s->free_blocks;
    if (b) {
        memcpy(&s->free_blocks, b, sizeof(void *));
        return b;
    }
    if (!s->slab || s->slab_used + s->block_bytes > s->slab_size) {
        size_t size = s->slab ? s->slab_size * 2 : SLAB_MIN;
        size = size > SLAB_MAX ? SLAB_MAX : size;
        if (size < SLAB_HEAD + s->block_bytes)
            size = SLAB_HEAD + s->block_bytes;
        void *slab = mw_bigbuf_alloc(size);
        if (!slab)
            return NULL;
        memcpy(slab, &s->slab, sizeof(void *)); /* slabs are chained through their heads */
        s->slab = slab;
        s->slab_size = size;
        s->slab_used = SLAB_HEAD;
    }
    void *blk = (char *)s->slab + s->slab_used;
    s->slab_used += s->block_bytes;
    return blk;
}

void mw_slab_put(mw_slab *s, void *b)
{
    memcpy(b, &s->free_blocks, sizeof(void *));
    s->free_blocks = b;
}

void mw_slab_drain(mw_slab *s)
{
    while (s->slab) {
        void *next;
        memcpy(&next, s->slab, sizeof(void *));
        free(s->slab);
        s->slab = next;
    }
    s->free_blocks = NULL;
    s->slab_size = s->slab_used = 0;
}
