/*
 * The one place that knows about the OS's huge pages (meson detects
 * MADV_HUGEPAGE). Without it, a big buffer is plain realloc.
 */
#ifdef MW_HAVE_MADV_HUGEPAGE
#define _DEFAULT_SOURCE
#include <stdint.h>
#include <sys/mman.h>
#endif
#include <stdlib.h>

#include "bigbuf.h"

/* Smaller buffers are not worth rounding up to huge pages. */
#define BIG_BYTES ((size_t)8 << 20)

void *mw_bigbuf_realloc(void *p, size_t bytes)
{
    void *q = realloc(p, bytes);
#ifdef MW_HAVE_MADV_HUGEPAGE
    if (q && bytes >= BIG_BYTES) {
        /* The whole pages inside the block; a refusal is harmless. */
        uintptr_t a = ((uintptr_t)q + 4095) & ~(uintptr_t)4095;
        uintptr_t z = ((uintptr_t)q + bytes) & ~(uintptr_t)4095;
        if (z > a)
            (void)madvise((void *)a, z - a, MADV_HUGEPAGE);
    }
#endif
    return q;
}
