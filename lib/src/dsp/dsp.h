/*
 * The decoder's hot loops behind one table. mw_dsp_init fills it with the
 * portable C versions, then swaps in the SIMD twins that the flags allow.
 * Every twin computes elementwise, with the C version's operations in the
 * C version's order and no fused multiply-add (meson.build passes
 * -ffp-contract=off), so it gives the same bits; tests/test_dsp compares
 * each twin with its C version.
 */
#ifndef MW_DSP_H
#define MW_DSP_H

#include <stddef.h>
#include <stdint.h>

/* Values in a block of madd_block: 256 vertices x 3. A constant count lets
 * the compiler vectorise with no remainder loop. */
#define MW_DSP_BLOCK 768

typedef struct mw_dsp {
    /* out = base + w * c when base is set (the first term of a sum, which
     * saves copying the base first), else out += w * c, over MW_DSP_BLOCK
     * values. */
    void (*madd_block)(float *restrict out, const float *restrict base, const float *restrict c,
                       float w);
    /* out[i] = (float)(q[i] * step) for i < n: dequantisation. */
    void (*dequant)(float *restrict out, const int32_t *restrict q, size_t n, double step);
    /* p[i] += x[i] for i < n: a velocity pre-filter's running sum. */
    void (*integrate1)(double *restrict p, const float *restrict x, size_t n);
    /* v[i] += x[i], then p[i] += v[i], for i < n: an acceleration one's. */
    void (*integrate2)(double *restrict p, double *restrict v, const float *restrict x, size_t n);
} mw_dsp;

/* Fills dsp for the MW_CPU_* features in flags (meshwave.h), which the
 * caller has checked this CPU has (mw_cpu_flags); 0 gives the C versions. */
void mw_dsp_init(mw_dsp *dsp, uint32_t flags);

#endif
