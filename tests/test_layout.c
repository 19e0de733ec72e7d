/*
 * Segment layouts (lib/src/transform/order.c): each node's norm, which sets
 * its quantiser step and so every decoded bit, against its definition
 * computed here the long way: the node's samples over all n frames,
 * integrated once per order of the pre-filter over all of them, and the
 * sum of squares over all of them. The layout sums only the frames the
 * effect can reach, once per run of translates; the norms must be the same
 * bits.
 *
 * The longest segments are checked too, on a sample of nodes: every
 * level's ends, where the basis changes, and nodes spread between. Their
 * layouts take a fraction of a second each; a layout build that costs
 * frames x nodes takes seconds each, and the dozens here then hit the
 * meson timeout.
 */
#include "transform/bspline.h"
#include "transform/order.h"
#include "check.h"

#include <math.h>
#include <string.h>

/* Node i's norm the long way; w holds mw_bspline_length(J), eff n doubles. */
static double slow_norm(const mw_bspline *b, const mw_layout *L, uint32_t i, mw_prefilter pf,
                        double *w, double *eff)
{
    uint32_t n = L->n;
    size_t f, l;
    mw_bspline_basis(b, L->nodes[i].row, w, &f, &l);
    memset(eff, 0, n * sizeof(*eff));
    for (size_t t = f; t <= l && t < n; t++)
        eff[t] = w[t - f];
    for (int p = 0; p < (int)pf; p++)
        for (uint32_t t = 1; t < n; t++)
            eff[t] += eff[t - 1];
    double e2 = 0;
    for (uint32_t t = 0; t < n; t++)
        e2 += eff[t] * eff[t];
    return sqrt(e2);
}

/* Within `ends` rows of either end of its level, or on the sampling grid;
 * every node when sample is 1. */
static int sampled(const mw_layout *L, uint32_t i, uint32_t sample)
{
    uint32_t row = L->nodes[i].row, lv = L->nodes[i].level, ends = 4;
    uint32_t first = lv ? (1u << (lv - 1)) + 3 : 0;
    uint32_t last = (uint32_t)mw_bspline_length(lv ? (int)lv : L->j0) - 1;
    return sample == 1 || row % sample == 0 || row - first < ends || last - row < ends;
}

static void check_norms(uint32_t n, mw_order order, mw_prefilter pf, uint32_t levels,
                        uint32_t sample)
{
    mw_layout L;
    int r = mw_layout_build(&L, n, order, pf, levels);
    CHECKF(r == MW_OK, "n %u order %d pf %d levels %u: %d\n", n, order, pf, levels, r);
    if (r != MW_OK)
        return;
    mw_bspline *b = NULL;
    CHECK(mw_bspline_create(&b, L.J, L.j0) == 0);
    if (!b) {
        mw_layout_free(&L);
        return;
    }
    double *w = calloc(mw_bspline_length(L.J), sizeof(*w));
    double *eff = calloc(n, sizeof(*eff));
    CHECK(w && eff);
    uint32_t differ = 0, checked = 0;
    for (uint32_t i = 0; w && eff && i < L.count; i++) {
        if (!sampled(&L, i, sample))
            continue;
        double ref = slow_norm(b, &L, i, pf, w, eff);
        differ += memcmp(&ref, &L.norm[i], sizeof(ref)) != 0;
        checked++;
    }
    CHECKF(differ == 0, "n %u order %d pf %d levels %u: %u of %u norms differ\n", n, order,
           pf, levels, differ, checked);
    free(w);
    free(eff);
    mw_bspline_destroy(&b);
    mw_layout_free(&L);
}

int main(void)
{
    /* Lengths at, below and just past a power of two plus 3, one of them
     * long enough that a node's support is a small part of the segment. */
    static const uint32_t lengths[] = {1, 4, 5, 24, 37, 131, 150, 400, 1027, 3000};
    static const uint32_t levels[] = {1, 3, MW_MAX_LEVELS};
    for (size_t a = 0; a < sizeof(lengths) / sizeof(lengths[0]); a++)
        for (int order = MW_ORDER_TIME; order <= MW_ORDER_PROGRESSIVE; order++)
            for (int pf = MW_PREFILTER_POSITION; pf <= MW_PREFILTER_ACCELERATION; pf++)
                for (size_t c = 0; c < sizeof(levels) / sizeof(levels[0]); c++)
                    check_norms(lengths[a], (mw_order)order, (mw_prefilter)pf, levels[c], 1);

    /* The longest segment the format allows at few levels, in every order,
     * and one frame short of it at every level. */
    for (int order = MW_ORDER_TIME; order <= MW_ORDER_PROGRESSIVE; order++)
        for (int pf = MW_PREFILTER_POSITION; pf <= MW_PREFILTER_ACCELERATION; pf++)
            for (uint32_t lv = 1; lv <= 4; lv++)
                check_norms(MW_SEGMENT_FRAMES_MAX, (mw_order)order, (mw_prefilter)pf, lv, 4093);
    for (int pf = MW_PREFILTER_POSITION; pf <= MW_PREFILTER_ACCELERATION; pf++)
        check_norms(MW_SEGMENT_FRAMES_MAX - 1, MW_ORDER_DEPTH_FIRST, (mw_prefilter)pf,
                    MW_MAX_LEVELS, 4093);
    return check_done();
}
