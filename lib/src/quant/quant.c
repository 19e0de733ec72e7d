/*
 * Thresholds. The quantisers themselves are one line each (quant.h); what
 * needs code is finding the magnitude that keeps a given fraction of the
 * coefficients, the paper's "90% / 99% compression".
 */
#include <math.h>
#include <stdlib.h>

#include "quant/quant.h"

/* Hoare-style selection of the k-th smallest value, in place. */
static float select_kth(float *a, size_t n, size_t k)
{
    size_t lo = 0, hi = n - 1;
    while (lo < hi) {
        float pivot = a[lo + (hi - lo) / 2];
        size_t i = lo, j = hi;
        while (i <= j) {
            while (a[i] < pivot) i++;
            while (a[j] > pivot) j--;
            if (i <= j) {
                float t = a[i]; a[i] = a[j]; a[j] = t;
                i++;
                if (j == 0) break;
                j--;
            }
        }
        if (k <= j) hi = j;
        else if (k >= i) lo = i;
        else return a[k];
    }
    return a[k];
}

double mw_keep_threshold(const float *v, size_t n, double keep)
{
    if (n == 0 || keep >= 1.0)
        return 0.0;
    if (keep <= 0.0)
        return INFINITY;
    float *a = malloc(n * sizeof(*a));
    if (!a)
        return 0.0; /* keeping everything is the safe answer */
    for (size_t i = 0; i < n; i++)
        a[i] = fabsf(v[i]);
    size_t kept = (size_t)ceil(keep * (double)n);
    if (kept < 1) kept = 1;
    float t = select_kth(a, n, n - kept);
    free(a);
    return t;
}
