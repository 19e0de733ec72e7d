/*
 * Allocation of large work buffers (a frame, a node's values, the
 * coefficient coder's per-level buffers). On Linux, buffers of a huge page
 * or more are aligned to one and advised to use huge pages: a decoder of a
 * 100,000-vertex stream touches hundreds of MiB once, and faulting that in
 * 4 KiB at a time cost as much as decoding a third of it (measured in
 * doc/results.md). Elsewhere, and for smaller sizes, this is malloc.
 * Free with free().
 */
#ifndef MW_BIGALLOC_H
#define MW_BIGALLOC_H

#include <stddef.h>

#define MW_HUGE_PAGE ((size_t)2 << 20)

void *mw_big_alloc(size_t size);

#endif
