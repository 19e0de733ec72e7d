/*
 * The scalar quantiser: steps, rounding, and the thresholds that keep a
 * fraction of the coefficients. The coder-aware quantiser of the default
 * profile, which prices bits with the coder's models, is mw_coefquant in
 * entropy/coefcode.h.
 */
#ifndef MW_QUANT_H
#define MW_QUANT_H

#include <math.h>
#include <stddef.h>
#include <stdint.h>

/* The threshold that keeps the fraction keep of the values (by magnitude):
 * values with |v| >= it are kept. Sorts a copy of a sample; O(n). */
double mw_keep_threshold(const float *v, size_t n, double keep);
/* Coefficients are bounded so that predictions and residuals stay far
 * inside 32 bits; the quantiser clamps to this, and a decoder rejects more. */
#define MW_COEF_MAX ((1 << 28) - 1)
/* The same bound as a double, for the quantiser's branch-free clamp. */
#define MW_QUANT_MAX 268435455.0
/* c / step rounded half away from zero, clamped to +-MW_QUANT_MAX. Written
 * without branches, so that loops of it vectorise: truncation is symmetric
 * (the sign can go on last), and clamping |q| + 1/2 to MW_QUANT_MAX + 1/2
 * truncates to the same as clamping |q| first (rounding is monotone). */
static inline int32_t mw_quantize(double c, double step)
{
    double q = c / step, h = fabs(q) + 0.5;
    h = h > MW_QUANT_MAX + 0.5 ? MW_QUANT_MAX + 0.5 : h;
    return (int32_t)copysign(h, q);
}

/* Per-node quantiser step of the default profile: base / norm, so that every
 * node's quantisation error costs the same in position space. */
static inline double mw_node_step(double base, double norm)
{
    return norm > 1e-30 ? base / norm : base;
}

#endif
