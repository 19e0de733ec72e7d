/*
 * Steps along time: a coarser step where the motion is busy and a finer
 * one where it is calm, at the same overall error (the reasoning is below,
 * at step_plan).
 */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "common/bitio.h"
#include "encode/encoder_internal.h"

/* A segment is cut into at most MAX_REGIONS stretches of time. */
#define MAX_REGIONS 64

/*
 * One step for a whole segment is the best trade of bytes for error only
 * when every stretch of it pays the same bytes for the same error. Motion
 * that settles breaks that: once the surface rests, its scaling nodes are
 * predicted from one another for next to nothing whatever the step, so a
 * finer step there costs a few bytes once and lowers the error of every
 * calm frame, which lets the busy frames take a coarser one. A cloth that
 * falls and comes to rest, a character that stops: the same error
 * overall for fewer bytes, and fewer of them at the busy start, where a
 * stream has the least time to send them.
 *
 * The segment is cut into stretches of time (the nodes starting in each)
 * and every stretch gets a class: errors estimated on the rate search's
 * sample, bytes measured by coding each stretch as a packet on some of the
 * vertices (stretch_rates), a change of class charged what restarting the
 * chain there costs, error + lambda x bytes minimised over the stretches
 * by dynamic programming (plan_classes), lambda bisected until the
 * estimated error is the single step's (plan_nearest). A plan that does
 * not promise a few percent stays unused, and a segment with no calm
 * stretch is not measured at all. mw_enc_choose_quantiser then searches the base
 * again on the real error. Time order only: the other orders mix the
 * stretches within packets.
 */
typedef struct step_plan {
    uint32_t regions, width, classes;
    double *d, *r;   /* regions x classes: estimated error, bytes */
    double *change;  /* per region: bytes a change of class costs there */
    uint8_t *path, *from;
} step_plan;

/* The classes that minimise error + lambda (bytes) into p->path; the
 * totals into *d and *r. */
static void plan_classes(step_plan *p, double lambda, double *d, double *r)
{
    const uint32_t K = p->classes;
    double cost[STEP_CLASSES], next[STEP_CLASSES];
    for (uint32_t k = 0; k < K; k++)
        cost[k] = p->d[k] + lambda * p->r[k];
    for (uint32_t g = 1; g < p->regions; g++) {
        for (uint32_t k = 0; k < K; k++) {
            uint32_t best = k;
            double bc = cost[k];
            for (uint32_t j = 0; j < K; j++) {
                double c = cost[j] + (j != k ? lambda * p->change[g] : 0.0);
                if (c < bc) {
                    bc = c;
                    best = j;
                }
            }
            p->from[(size_t)g * K + k] = (uint8_t)best;
            next[k] = bc + p->d[(size_t)g * K + k] + lambda * p->r[(size_t)g * K + k];
        }
        memcpy(cost, next, sizeof(cost));
    }
    uint32_t k = 0;
    for (uint32_t j = 1; j < K; j++)
        if (cost[j] < cost[k])
            k = j;
    *d = *r = 0;
    for (uint32_t g = p->regions; g-- > 0;) {
        p->path[g] = (uint8_t)k;
        *d += p->d[(size_t)g * K + k];
        *r += p->r[(size_t)g * K + k];
        uint32_t prev = g ? p->from[(size_t)g * K + k] : k;
        if (g && prev != k)
            *r += p->change[g];
        k = prev;
    }
}

/* The bytes of every stretch (first: the stretches' first nodes) with
 * class k, each coded as one packet as the stream codes a few dozen nodes
 * together: over all the vertices of a small mesh, else over
 * ALLOC_PATCHES runs of the traversal spread over the mesh (one run sees
 * one patch of the surface, whose motion can be unlike the rest's). At
 * STEP_UNIT also what restarting the chain costs where each stretch
 * begins. */
static int stretch_rates(mw_segenc *sc, step_plan *p, const uint32_t *first, double base,
                         uint32_t k, mw_bytes *b)
{
    const mw_layout *L = &sc->layout;
    const uint32_t K = p->classes, nv = sc->topo->nv;
    uint32_t patches = nv <= ALLOC_VERTICES ? 1 : ALLOC_PATCHES;
    uint32_t run = nv <= ALLOC_VERTICES ? nv : ALLOC_VERTICES / ALLOC_PATCHES;
    double scale = (double)nv / ((double)run * patches);
    memset(sc->step_class, (int)k, L->count);
    for (uint32_t g = 0; g < p->regions; g++) {
        p->r[(size_t)g * K + k] = 0;
        for (uint32_t j = 0; j < patches && first[g] < first[g + 1]; j++) {
            uint32_t r0 = (uint32_t)((uint64_t)(nv - run) * j / (patches > 1 ? patches - 1 : 1));
            if (mw_enc_code_packet(sc, b, first[g], first[g + 1], r0, run, base, 0.0, 1) < 0)
                return MW_ENOMEM;
            p->r[(size_t)g * K + k] += (double)b->size * scale;
            if (k == STEP_UNIT && g > 0) {
                double chained = (double)b->size;
                if (mw_enc_code_packet(sc, b, first[g], first[g + 1], r0, run, base, 0.0, 0) < 0)
                    return MW_ENOMEM;
                if ((double)b->size > chained)
                    p->change[g] += ((double)b->size - chained) * scale;
            }
        }
    }
    memset(sc->step_class, STEP_UNIT, L->count);
    return MW_OK;
}

/* Bisects lambda to where the plans' error crosses d_one: the plans either
 * side are both optimal there, and the one nearer d_one goes into out.
 * Returns its saving in bytes at d_one, its error difference traded at
 * the slope lambda. */
static double plan_nearest(step_plan *p, double d_one, double r_one, uint8_t *out,
                           uint8_t *other)
{
    double lo = d_one / r_one * 1e-6, hi = d_one / r_one * 1e6;
    double d_lo = 0, r_lo = 0, d_hi = 0, r_hi = 0;
    for (int it = 0; it < 48; it++) {
        double mid = sqrt(lo * hi), d, r;
        plan_classes(p, mid, &d, &r);
        if (d <= d_one) {
            lo = mid;
            d_lo = d;
            r_lo = r;
            memcpy(out, p->path, p->regions);
        } else {
            hi = mid;
            d_hi = d;
            r_hi = r;
            memcpy(other, p->path, p->regions);
        }
    }
    if (!(r_lo > 0) || !(r_hi > 0) || !isfinite(r_lo) || !isfinite(r_hi))
        return 0;
    double lambda = sqrt(lo * hi);
    if (d_hi / d_one < d_one / d_lo) {
        memcpy(out, other, p->regions);
        return r_one - r_hi + (d_one - d_hi) / lambda;
    }
    return r_one - r_lo + (d_one - d_lo) / lambda;
}

/* Sets sc->step_class for the segment at base; the estimated error stays
 * that of base alone. sample: ns channels of every node (mw_enc_choose_quantiser). */
void mw_enc_allocate_steps(mw_segenc *sc, double base, const float *sample, size_t ns,
                           int *adapted)
{
    const mw_layout *L = &sc->layout;
    step_plan p = {0};
    p.classes = STEP_CLASSES;
    p.width = 4u << (L->J - L->j0); /* a coarsest scaling function's span */
    if (L->n / p.width >= MAX_REGIONS)
        p.width = (L->n + MAX_REGIONS - 1) / MAX_REGIONS;
    p.regions = (L->n + p.width - 1) / p.width;
    if (p.regions < 2 || !ns)
        return;
    const uint32_t K = p.classes;
    p.d = calloc((size_t)p.regions * K, sizeof(*p.d));
    p.r = calloc((size_t)p.regions * K, sizeof(*p.r));
    p.change = calloc(p.regions, sizeof(*p.change));
    p.path = malloc(p.regions);
    p.from = malloc((size_t)p.regions * K);
    uint8_t *plan = malloc(p.regions), *other = malloc(p.regions);
    uint32_t *first = malloc((p.regions + 1) * sizeof(*first));
    mw_bytes b;
    mw_bytes_init(&b);
    if (!p.d || !p.r || !p.change || !p.path || !p.from || !plan || !other || !first)
        goto done;
    /* The time order sorts the nodes by start: each stretch is a run. */
    for (uint32_t g = 0, i = 0; g <= p.regions; g++) {
        while (i < L->count && L->nodes[i].s / p.width < g)
            i++;
        first[g] = i;
    }
    /* Only motion that comes and goes gains, and what gains is the calm:
     * unless the calmest stretch has under a sixteenth of the busiest's
     * share of nonzero details, the single step stays, unmeasured. */
    double dense_min = INFINITY, dense_max = 0;
    for (uint32_t g = 0; g < p.regions; g++) {
        size_t nonzero = 0, values = 0;
        for (uint32_t i = first[g]; i < first[g + 1]; i++) {
            if (L->nodes[i].level == 0)
                continue;
            double step = mw_enc_node_step(sc, base, i);
            const float *row = sample + (size_t)i * ns;
            for (size_t c = 0; c < ns; c++)
                nonzero += mw_quantize(row[c], step) != 0;
            values += ns;
        }
        if (!values)
            continue;
        double dense = (double)nonzero / (double)values;
        dense_min = dense < dense_min ? dense : dense_min;
        dense_max = dense > dense_max ? dense : dense_max;
    }
    if (!(dense_max > 16 * dense_min))
        goto done;
    /* Every class's error, from the sample, weighted as estimate_sse's. */
    for (uint32_t k = 0; k < K; k++) {
        memset(sc->step_class, (int)k, L->count);
        for (uint32_t i = 0; i < L->count; i++)
            p.d[(size_t)(L->nodes[i].s / p.width) * K + k] +=
                mw_enc_sample_row_sse(sample + (size_t)i * ns, ns, mw_enc_node_step(sc, base, i), 0.0) *
                (L->norm[i] * L->norm[i]);
    }
    memset(sc->step_class, STEP_UNIT, L->count);
    /* The bytes: first at the unit and an octave either way only, the rest
     * of the classes out of reach; the whole range when that already
     * saves. The classes between the measured octaves are interpolated. */
    for (uint32_t g = 0; g < p.regions; g++)
        for (uint32_t k = 0; k < K; k++)
            p.r[(size_t)g * K + k] = INFINITY;
    static const uint32_t near[] = {STEP_UNIT, STEP_UNIT - 2, STEP_UNIT + 2};
    for (int i = 0; i < 3; i++)
        if (stretch_rates(sc, &p, first, base, near[i], &b) < 0)
            goto done;
    double d_one = 0, r_one = 0;
    for (uint32_t g = 0; g < p.regions; g++) {
        d_one += p.d[(size_t)g * K + STEP_UNIT];
        r_one += p.r[(size_t)g * K + STEP_UNIT];
    }
    if (!(d_one > 0) || !(r_one > 0))
        goto done;
    double saving = 0;
    for (int stage = 0; stage < 2; stage++) {
        if (stage == 1 && (stretch_rates(sc, &p, first, base, 0, &b) < 0 ||
                           stretch_rates(sc, &p, first, base, K - 1, &b) < 0))
            goto done;
        for (uint32_t g = 0; g < p.regions; g++)
            for (uint32_t k = 1; k < K; k += 2)
                p.r[(size_t)g * K + k] = 0.5 * (p.r[(size_t)g * K + k - 1] + p.r[(size_t)g * K + k + 1]);
        saving = plan_nearest(&p, d_one, r_one, plan, other);
        /* Worth going on, and worth it at all, only beyond the estimates'
         * noise (the rates come from part of the vertices, the errors from
         * a sample). */
        if (!(saving > (stage ? 0.03 : 0.015) * r_one))
            goto done;
    }
    for (uint32_t i = 0; i < L->count; i++)
        sc->step_class[i] = plan[L->nodes[i].s / p.width];
    *adapted = 1;
done:
    mw_bytes_free(&b);
    free(p.d);
    free(p.r);
    free(p.change);
    free(p.path);
    free(p.from);
    free(plan);
    free(other);
    free(first);
}
