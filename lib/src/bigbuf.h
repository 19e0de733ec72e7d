/*
 * Large work buffers, such as a segment's frames. Passes over them stride
 * across many pages, so where the OS offers huge pages they are asked for:
 * that cuts TLB misses and page faults several times over.
 */
#ifndef MW_BIGBUF_H
#define MW_BIGBUF_H

#include <stddef.h>

/* realloc(p, bytes), then the hint. NULL (p untouched) when out of memory. */
void *mw_bigbuf_realloc(void *p, size_t bytes);

#endif
