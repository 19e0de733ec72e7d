/*
 * The one place that knows about the OS's huge pages (meson detects
 * MADV_HUGEPAGE). Without it, big buffers are plain malloc and realloc.
 */
#ifdef MW_HAVE_MADV_HUGEPAGE
#define _POSIX_C_SOURCE 200809L /* posix_memalign */
#define _DEFAULT_SOURCE         /* madvise */
#include <stdint.h>
#include <sys/mman.h>
#endif
#include <stdlib.h>

#include "common/bigbuf.h"

/* Smaller reallocated buffers are not worth the advice. */
#define BIG_BYTES ((size_t)8 << 20)

void *mw_bigbuf_alloc(size_t bytes)
{
#ifdef MW_HAVE_MADV_HUGEPAGE
    if (bytes >= MW_HUGE_PAGE) {
        void *p = NULL;
        if (posix_memalign(&p, MW_HUGE_PAGE, bytes) != 0)
            return NULL;
        (void)madvise(p, bytes, MADV_HUGEPAGE); /* a refusal is harmless */
        return p;
    }
#endif
    return malloc(bytes ? bytes : 1);
}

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
