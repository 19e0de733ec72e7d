/*
 * The pre-filters, applied to each vertex coordinate's trajectory before the
 * wavelet transform (doc/codec.md, "Keys and pre-filters"; the inverse is
 * doc/format.md §7):
 *   position      x(k) = p(k) - r
 *   velocity      x(k) = p(k) - p(k-1)
 *   acceleration  x(k) = p(k) - 2 p(k-1) + p(k-2)
 * with p(-1) = p(-2) = r, the reference the decoder already holds (the
 * segment's key). Subtracting r keeps every signal near zero, so a coarse
 * coefficient does not have to carry the absolute position. The inverse is a
 * running sum, done by the decoder as it hands out frames (decoder.c), with
 * p(k) = p(k-1) + v(k): the paper prints a minus sign there, a typo.
 *
 * Rows n..m-1 pad the signal to the 2^J + 3 samples of the wavelet basis.
 * They shape no real frame, only how compact the coefficients are: position
 * holds the last value, velocity stops (zero), acceleration goes on at the
 * last velocity (zero acceleration, the smoothest continuation).
 */
#include "transform/filter.h"

/* Channels a row is done in at a time: a constant trip count lets the
 * compiler vectorise the loops (any remainder goes one at a time). */
#define RUN 16

static inline void pf_run(mw_prefilter pf, const float *restrict p0, const float *restrict p1,
                          const float *restrict p2, const float *restrict ref,
                          double *restrict row, size_t w)
{
    switch (pf) {
    case MW_PREFILTER_POSITION:
        for (size_t c = 0; c < w; c++)
            row[c] = (double)p0[c] - (double)ref[c];
        break;
    case MW_PREFILTER_VELOCITY:
        for (size_t c = 0; c < w; c++)
            row[c] = (double)p0[c] - (double)p1[c];
        break;
    case MW_PREFILTER_ACCELERATION:
        for (size_t c = 0; c < w; c++)
            row[c] = (double)p0[c] - 2.0 * (double)p1[c] + (double)p2[c];
        break;
    }
}

void mw_prefilter_forward(mw_prefilter pf, const float *frames, size_t fstride,
                          const float *ref, uint32_t n, size_t m, size_t nch,
                          double *x, size_t xstride)
{
    for (uint32_t k = 0; k < n; k++) {
        const float *p0 = frames + (size_t)k * fstride;
        const float *p1 = k >= 1 ? p0 - fstride : ref;
        const float *p2 = k >= 2 ? p0 - 2 * fstride : ref;
        double *row = x + (size_t)k * xstride;
        size_t c = 0;
        for (; c + RUN <= nch; c += RUN)
            pf_run(pf, p0 + c, p1 + c, p2 + c, ref + c, row + c, RUN);
        if (c < nch)
            pf_run(pf, p0 + c, p1 + c, p2 + c, ref + c, row + c, nch - c);
    }
    for (size_t k = n; k < m; k++) {
        double *row = x + k * xstride;
        const double *lastrow = x + (size_t)(n - 1) * xstride;
        for (size_t c = 0; c < nch; c++)
            row[c] = pf == MW_PREFILTER_POSITION ? lastrow[c] : 0.0;
    }
}
