/*
 * Large work buffers: a segment's frames, a decoder's frames and slabs, the
 * coefficient coder's per-level buffers. Passes over them stride across
 * many pages and a decoder of a 100,000-vertex stream touches hundreds of
 * MiB once, so where the OS offers huge pages (meson detects MADV_HUGEPAGE)
 * they are asked for: that cuts TLB misses and page faults several times
 * over. Elsewhere, and for small sizes, these are malloc and realloc.
 * Free with free().
 */
#ifndef MW_BIGBUF_H
#define MW_BIGBUF_H

#include <stddef.h>

/* The huge page size this aims for (x86-64 and arm64 with 4 KiB pages). */
#define MW_HUGE_PAGE ((size_t)2 << 20)

/* A fresh buffer; of MW_HUGE_PAGE or more, aligned to a huge page. */
void *mw_bigbuf_alloc(size_t bytes);
/* realloc(p, bytes), then the hint. NULL (p untouched) when out of memory. */
void *mw_bigbuf_realloc(void *p, size_t bytes);

#endif
