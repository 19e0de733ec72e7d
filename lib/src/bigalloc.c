/* Large buffers on huge pages where the system offers them (bigalloc.h). */
#define _POSIX_C_SOURCE 200809L /* posix_memalign */
#define _DEFAULT_SOURCE         /* madvise */
#include "bigalloc.h"

#include <stdlib.h>
#if defined(__linux__)
#include <sys/mman.h>
#endif

void *mw_big_alloc(size_t size)
{
#if defined(__linux__) && defined(MADV_HUGEPAGE)
    if (size >= MW_HUGE_PAGE) {
        void *p = NULL;
        if (posix_memalign(&p, MW_HUGE_PAGE, size) != 0)
            return NULL;
        madvise(p, size, MADV_HUGEPAGE); /* only a hint: failure is harmless */
        return p;
    }
#endif
    return malloc(size ? size : 1);
}
