/*
 * Exact integer helpers that encoder and decoder must compute alike.
 */
#ifndef MW_INTMATH_H
#define MW_INTMATH_H

#include <stdint.h>

/* Rounded mean of cnt integers summing to sum (cnt > 0): floor(sum/cnt + 1/2),
 * exact in integers so that encoder and decoder always agree. */
static inline int64_t mw_round_mean(int64_t sum, int64_t cnt)
{
    int64_t num = 2 * sum + cnt, den = 2 * cnt;
    int64_t q = num / den;
    return (num % den != 0 && (num < 0)) ? q - 1 : q;
}

static inline uint32_t mw_zigzag(int64_t v)
{
    return (uint32_t)(v < 0 ? ((uint64_t)(-v) << 1) - 1 : (uint64_t)v << 1);
}

static inline int64_t mw_unzigzag(uint32_t u)
{
    return (u & 1) ? -(int64_t)(((uint64_t)u + 1) >> 1) : (int64_t)(u >> 1);
}

#endif
