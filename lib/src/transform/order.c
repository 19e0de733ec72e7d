/*
 * The nodes of a segment: which wavelet rows are sent, which frames each one
 * changes, and the order they go out in. Encoder and decoder both derive
 * this from (frame count, order, pre-filter) alone, so it is never sent.
 */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "common/format.h"
#include "transform/bspline.h"
#include "transform/order.h"

static uint32_t row_level(uint32_t row, int j0)
{
    if (row < mw_bspline_length(j0))
        return 0;
    uint32_t d = row - 4 + 1, j = 0; /* d^j occupies rows 4 + 2^j - 1 ... */
    while (d >> (j + 1))
        j++;
    return j + 1;
}

/* Rows of the depth-first (paper) order: c^0, then a preorder walk of the
 * binary tree of details, d^j_k having children d^(j+1)_(2k) and _(2k+1). */
static void depth_first(int J, uint32_t j, uint32_t k, uint32_t *out, uint32_t *n)
{
    if ((int)j >= J)
        return;
    out[(*n)++] = 4 + ((1u << j) - 1) + k;
    depth_first(J, j + 1, 2 * k, out, n);
    depth_first(J, j + 1, 2 * k + 1, out, n);
}

static int cmp_time(const void *a, const void *b)
{
    const mw_node *x = (const mw_node *)a, *y = (const mw_node *)b;
    if (x->s != y->s) return x->s < y->s ? -1 : 1;
    if (x->level != y->level) return x->level < y->level ? -1 : 1;
    return x->row < y->row ? -1 : x->row > y->row;
}

static int cmp_u64(const void *a, const void *b)
{
    uint64_t x = *(const uint64_t *)a, y = *(const uint64_t *)b;
    return x < y ? -1 : x > y;
}

/* Frames of node i's sum of squares, for a basis of wl samples. */
static size_t summed_frames(const mw_layout *L, mw_prefilter pf, size_t wl, uint32_t i)
{
    size_t k = L->n - L->nodes[i].s;
    return pf == MW_PREFILTER_POSITION && wl < k ? wl : k;
}

/* The norms of a run of nodes whose basis is the same samples w[0 .. wl-1]
 * from each one's first frame s. A node's effect on positions is its
 * samples integrated once per order of the pre-filter; it is zero before s
 * and, without a pre-filter, after the support too, and zeros add exactly
 * nothing, so its sum of squares runs over frames s .. last only. From s
 * on, every node of the run sees the same terms in the same order, only
 * cut at its own last frame: one running sum over the longest gives every
 * node's norm in the same bits as its own sum, and a long segment costs
 * frames x runs rather than frames x nodes. eff holds n doubles. */
static void run_norms(mw_layout *L, mw_prefilter pf, const double *w, size_t wl,
                      const uint32_t *run, uint32_t nrun, double *eff)
{
    size_t most = 0;
    for (uint32_t r = 0; r < nrun; r++) {
        size_t k = summed_frames(L, pf, wl, run[r]);
        most = k > most ? k : most;
    }
    for (size_t t = 0; t < most; t++)
        eff[t] = t < wl ? w[t] : 0.0;
    for (int p = 0; p < (int)pf; p++)
        for (size_t t = 1; t < most; t++)
            eff[t] += eff[t - 1];
    /* Each eff[t] becomes the sum of squares through frame s + t. */
    double e2 = 0;
    for (size_t t = 0; t < most; t++) {
        e2 += eff[t] * eff[t];
        eff[t] = e2;
    }
    for (uint32_t r = 0; r < nrun; r++)
        L->norm[run[r]] = sqrt(eff[summed_frames(L, pf, wl, run[r]) - 1]);
}

void mw_layout_free(mw_layout *L)
{
    if (!L)
        return;
    free(L->nodes);
    free(L->norm);
    free(L->frame_start);
    free(L->terms);
    free(L->by_start);
    free(L->by_end);
    free(L->prev0);
    free(L->level0);
    memset(L, 0, sizeof(*L));
}

int mw_layout_build(mw_layout *L, uint32_t n, mw_order order, mw_prefilter pf,
                    uint32_t levels)
{
    memset(L, 0, sizeof(*L));
    if (n < 1 || n > MW_MAX_SEGMENT_FRAMES || (unsigned)pf > MW_PREFILTER_ACCELERATION ||
        (unsigned)order > MW_ORDER_PROGRESSIVE || levels < 1 || levels > MW_MAX_LEVELS)
        return MW_EINVAL;
    int J = mw_bspline_level_for(n);
    if (J < 0 || J > MW_MAX_LEVEL)
        return MW_EINVAL;
    int j0 = J > (int)levels ? J - (int)levels : 0;
    size_t m = mw_bspline_length(J);
    mw_bspline *b = NULL;
    if (mw_bspline_create(&b, J, j0) < 0)
        return MW_ENOMEM;

    int err = MW_ENOMEM;
    uint32_t *rows = malloc(m * sizeof(*rows));
    double *w = malloc(m * sizeof(*w));
    double *eff = malloc(n * sizeof(*eff));
    uint32_t *fill = malloc((size_t)n * sizeof(*fill));
    uint64_t *keys = malloc(m * sizeof(*keys));
    double *wrun = malloc(m * sizeof(*wrun));
    uint32_t *run = malloc(m * sizeof(*run));
    L->nodes = malloc(m * sizeof(*L->nodes));
    L->norm = malloc(m * sizeof(*L->norm));
    L->frame_start = calloc((size_t)n + 1, sizeof(*L->frame_start));
    L->by_start = malloc(m * sizeof(*L->by_start));
    L->by_end = malloc(m * sizeof(*L->by_end));
    L->prev0 = malloc(m * sizeof(*L->prev0));
    L->level0 = malloc(m * sizeof(*L->level0));
    if (!rows || !w || !eff || !fill || !keys || !wrun || !run || !L->nodes || !L->norm ||
        !L->frame_start || !L->by_start || !L->by_end || !L->prev0 || !L->level0)
        goto fail;
    L->n = n;
    L->J = J;
    L->j0 = j0;

    /* Rows in transmission order, before dropping those past the end. */
    uint32_t nrows = 0;
    if (order == MW_ORDER_DEPTH_FIRST) {
        for (uint32_t r = 0; r < mw_bspline_length(j0); r++)
            rows[nrows++] = r;
        for (uint32_t k = 0; k < (1u << j0); k++)
            depth_first(J, (uint32_t)j0, k, rows, &nrows);
    } else {
        for (uint32_t r = 0; r < m; r++)
            rows[nrows++] = r;
    }

    /* Supports; a node whose support starts past the last real frame only
     * shapes the padding, so it is not sent at all. */
    size_t nterms = 0;
    uint32_t count = 0;
    for (uint32_t i = 0; i < nrows; i++) {
        size_t f, l;
        mw_bspline_basis(b, rows[i], w, &f, &l);
        if (f >= n)
            continue;
        if (l >= n)
            l = n - 1;
        mw_node *nd = &L->nodes[count];
        nd->row = rows[i];
        nd->level = row_level(rows[i], j0);
        nd->s = (uint32_t)f;
        nd->se = (uint32_t)l;
        nd->e = pf == MW_PREFILTER_POSITION ? (uint32_t)l : n - 1;
        for (size_t t = f; t <= l; t++)
            if (w[t - f] != 0.0) {
                L->frame_start[t + 1]++;
                nterms++;
            }
        count++;
    }
    L->count = count;
    if (order == MW_ORDER_TIME)
        qsort(L->nodes, count, sizeof(*L->nodes), cmp_time);

    for (uint32_t t = 0; t < n; t++)
        L->frame_start[t + 1] += L->frame_start[t];
    L->terms = malloc((nterms ? nterms : 1) * sizeof(*L->terms));
    if (!L->terms)
        goto fail;
    for (uint32_t t = 0; t < n; t++)
        fill[t] = L->frame_start[t];

    /* Terms go in row order, whatever the transmission order, so that every
     * order sums a frame alike and decodes to the same floats. Row order
     * also puts a level's translates side by side: runs of them share one
     * basis, bit for bit, and so one sum (run_norms). */
    for (uint32_t i = 0; i < count; i++)
        keys[i] = (uint64_t)L->nodes[i].row << 32 | i;
    qsort(keys, count, sizeof(*keys), cmp_u64);
    size_t run_len = 0;
    uint32_t nrun = 0;
    for (uint32_t ki = 0; ki < count; ki++) {
        uint32_t i = (uint32_t)keys[ki];
        size_t f, l;
        if (L->nodes[i].level == 0)
            L->level0[L->nlevel0++] = i;
        mw_bspline_basis(b, L->nodes[i].row, w, &f, &l);
        for (size_t t = f; t <= l && t < n; t++)
            if (w[t - f] != 0.0) {
                L->terms[fill[t]].node = i;
                L->terms[fill[t]].weight = (float)w[t - f];
                fill[t]++;
            }
        size_t len = l - f + 1;
        if (nrun && (len != run_len || memcmp(w, wrun, len * sizeof(*w)) != 0)) {
            run_norms(L, pf, wrun, run_len, run, nrun, eff);
            nrun = 0;
        }
        if (!nrun) {
            memcpy(wrun, w, len * sizeof(*w));
            run_len = len;
        }
        run[nrun++] = i;
    }
    if (nrun)
        run_norms(L, pf, wrun, run_len, run, nrun, eff);

    /* (frame, index) packed in one key: no comparator state needed. */
    for (uint32_t i = 0; i < count; i++)
        keys[i] = (uint64_t)L->nodes[i].s << 32 | i;
    qsort(keys, count, sizeof(*keys), cmp_u64);
    for (uint32_t i = 0; i < count; i++)
        L->by_start[i] = (uint32_t)keys[i];
    for (uint32_t i = 0; i < count; i++)
        keys[i] = (uint64_t)L->nodes[i].se << 32 | i;
    qsort(keys, count, sizeof(*keys), cmp_u64);
    for (uint32_t i = 0; i < count; i++)
        L->by_end[i] = (uint32_t)keys[i];
    uint32_t last0 = MW_NO_NODE;
    for (uint32_t i = 0; i < count; i++) {
        L->prev0[i] = last0;
        if (L->nodes[i].level == 0)
            last0 = i;
    }
    err = MW_OK;
fail:
    free(rows);
    free(w);
    free(eff);
    free(fill);
    free(keys);
    free(wrun);
    free(run);
    mw_bspline_destroy(&b);
    if (err != MW_OK)
        mw_layout_free(L);
    return err;
}
