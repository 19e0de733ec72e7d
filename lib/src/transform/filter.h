/*
 * The pre-filters applied to each trajectory before the transform.
 */
#ifndef MW_FILTER_H
#define MW_FILTER_H

#include <stddef.h>
#include <stdint.h>
#include "meshwave/meshwave.h"

/* Writes the pre-filtered signal of nch channels: x[k * xstride + c] for
 * k < n from frames[k * fstride + c] (k < n) and the reference ref[c] (the
 * decoder's key), then pads rows n..m-1 with "at rest" values. */
void mw_prefilter_forward(mw_prefilter pf, const float *frames, size_t fstride,
                          const float *ref, uint32_t n, size_t m, size_t nch,
                          double *x, size_t xstride);

#endif
