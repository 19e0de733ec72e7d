/*
 * The bodies of the hot loops, written once: dsp.c wraps them as the C
 * versions, x86.c as their AVX2 and AVX-512 twins, where the compiler
 * vectorises the same source for the wider target. Include only there.
 */
#ifndef MW_KERNELS_TMPL_H
#define MW_KERNELS_TMPL_H

#include <stddef.h>
#include <stdint.h>

#include "dsp/dsp.h"

/* Inlined into each wrapper, so that it is vectorised for the wrapper's target. */
#if defined(__GNUC__)
#define MW_KERNEL static inline __attribute__((always_inline))
#else
#define MW_KERNEL static inline
#endif

MW_KERNEL void madd_block_body(float *restrict out, const float *restrict base,
                               const float *restrict c, float w)
{
    if (base)
        for (size_t i = 0; i < MW_DSP_BLOCK; i++)
            out[i] = base[i] + w * c[i];
    else
        for (size_t i = 0; i < MW_DSP_BLOCK; i++)
            out[i] += w * c[i];
}

/* The loops of any count run in chunks of CHUNK with a constant count,
 * then a tail: -O2's cheap vectorisation takes only loops of known count. */
#define CHUNK 16

MW_KERNEL void dequant_body(float *restrict out, const int32_t *restrict q, size_t n, double step)
{
    size_t i = 0;
    for (; i + CHUNK <= n; i += CHUNK)
        for (size_t j = 0; j < CHUNK; j++)
            out[i + j] = (float)(q[i + j] * step);
    for (; i < n; i++)
        out[i] = (float)(q[i] * step);
}

MW_KERNEL void integrate1_body(double *restrict p, const float *restrict x, size_t n)
{
    size_t i = 0;
    for (; i + CHUNK <= n; i += CHUNK)
        for (size_t j = 0; j < CHUNK; j++)
            p[i + j] += x[i + j];
    for (; i < n; i++)
        p[i] += x[i];
}

MW_KERNEL void integrate2_body(double *restrict p, double *restrict v, const float *restrict x,
                               size_t n)
{
    size_t i = 0;
    for (; i + CHUNK <= n; i += CHUNK)
        for (size_t j = 0; j < CHUNK; j++) {
            v[i + j] += x[i + j];
            p[i + j] += v[i + j];
        }
    for (; i < n; i++) {
        v[i] += x[i];
        p[i] += v[i];
    }
}

/* Defines the four kernels, suffixed sfx, each with attribute attr. */
#define MW_DEFINE_KERNELS(sfx, attr)                                                          \
    attr static void madd_block_##sfx(float *restrict out, const float *restrict base,       \
                                      const float *restrict c, float w)                      \
    {                                                                                         \
        madd_block_body(out, base, c, w);                                                     \
    }                                                                                         \
    attr static void dequant_##sfx(float *restrict out, const int32_t *restrict q, size_t n, \
                                   double step)                                              \
    {                                                                                         \
        dequant_body(out, q, n, step);                                                        \
    }                                                                                         \
    attr static void integrate1_##sfx(double *restrict p, const float *restrict x, size_t n) \
    {                                                                                         \
        integrate1_body(p, x, n);                                                             \
    }                                                                                         \
    attr static void integrate2_##sfx(double *restrict p, double *restrict v,                \
                                      const float *restrict x, size_t n)                     \
    {                                                                                         \
        integrate2_body(p, v, x, n);                                                          \
    }                                                                                         \
    static const mw_dsp kernels_##sfx = {.madd_block = madd_block_##sfx,                      \
                                         .dequant = dequant_##sfx,                            \
                                         .integrate1 = integrate1_##sfx,                      \
                                         .integrate2 = integrate2_##sfx}

#endif
