/*
 * Entropy coding of quantised wavelet coefficients, one packet at a time.
 * Every packet starts from fresh statistics, so that it can be decoded
 * without any other packet of its segment: a lost packet costs only its own
 * nodes.
 *
 * Default profile: adaptive binary range coding (doc/format.md 6.1). Each
 * value is predicted in space from the same node's values at earlier
 * vertices (3/4 parallelograms across the vertex's edges, exact on a linear
 * field, 1/4 the mean of its earlier neighbours), and in time from the
 * spatial residual of the same value in the previous node of the same level
 * in this packet, times a per-level weight the packet carries (adjacent
 * coefficients of a level are strongly anticorrelated, rho near -0.8 on
 * real data). The residual is coded as a zero flag, a sign and a magnitude
 * under one of 12 contexts: the bit length of the magnitude expected from
 * the residuals already coded at the neighbours, the previous axis and the
 * previous node. A node that is zero throughout costs one flag.
 *
 * Paper profile: every value, zeros included, is one symbol of a canonical
 * Huffman code whose lengths open the packet, as published.
 */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "common/bigbuf.h"
#include "common/bitio.h"
#include "common/format.h"
#include "common/intmath.h"
#include "entropy/coefcode.h"
#include "entropy/topology.h"
#include "quant/quant.h"
#include "entropy/huffman.h"
#include "entropy/rangecoder.h"

/* ---- default profile ---- */

/* The temporal weight beta of a level is BETA_BITS, in 1/2^BETA_SHIFT,
 * offset by beta_bias(): -32 .. 31 (-1 .. 31/32) in format version 1,
 * -31 .. 32 (up to exactly 1) from version 2 on, where the scaling
 * coefficients of a shallow transform follow the motion and want a weight
 * of 1. Never above 1: an error in a node (a lost reference) then does not
 * grow from node to node. */
#define BETA_SHIFT 5
#define BETA_BITS 6
static int beta_bias(const mw_coefblock *b) { return b->version >= 2 ? 31 : 32; }
#define MAX_LEVELS (MW_MAX_LEVEL + 2)

/* Parallelograms: for the vertex at position p, triples (a, b, c) of
 * earlier positions where (p, a, b) is a triangle and c is the vertex
 * across edge (a, b) from p. a + b - c is exact on a linear field. */
#define MAX_PGRAMS 8

/* Per packet: each vertex's prediction stencil and context neighbours,
 * restricted to the packet's vertex range. */
typedef struct stencils {
    uint32_t r0, nvr;     /* the range it was built for */
    uint32_t *start;      /* nvr + 1 offsets into pos / w */
    uint32_t *pos;        /* packet-relative positions, all < the vertex's */
    int32_t *w;
    uint32_t *cstart;     /* nvr + 1 offsets into cpos */
    uint32_t *cpos;
    uint32_t *crecip;     /* per vertex: 2^16 / (context neighbours), 0 if none */
} stencils;

/* Stencils of the last few vertex ranges: building one costs more than
 * coding a sparse node, and a stream uses the same few ranges throughout
 * (all vertices, or the chunks a large node is split into). */
#define STENCIL_CACHE 8

struct mw_coeftables {
    uint32_t *pg_start;   /* nv + 1 offsets into pg, in triples */
    uint32_t *pg;         /* 3 per triple */
    stencils cache[STENCIL_CACHE];
    unsigned cache_next;
    stencils full;        /* of all vertices */
    uint32_t *lowref;     /* per position: the lowest position its stencil uses */
    /* Work buffers, kept from packet to packet so that coding one does not
     * fault in fresh pages: one residual and activity buffer per level
     * (only the level's previous node is looked back at) plus a spare. */
    int32_t *res[MAX_LEVELS + 1];
    uint16_t *act[MAX_LEVELS + 1];
    int32_t *q;           /* the values of the node being decoded */
    int32_t *qtmp;        /* a node's values, for a block that makes them */
    size_t work_cap;      /* values each of them holds */
};

typedef struct edge_rec {
    uint32_t u, v, opp;   /* u < v, positions */
} edge_rec;

static int cmp_edge(const void *x, const void *y)
{
    const edge_rec *a = x, *b = y;
    if (a->u != b->u) return a->u < b->u ? -1 : 1;
    if (a->v != b->v) return a->v < b->v ? -1 : 1;
    return a->opp < b->opp ? -1 : a->opp > b->opp;
}

/* Sorts edge records by (u, v, opp), as qsort with cmp_edge would: a
 * counting sort on u (there are nv buckets), then a sort of each u's
 * records. Linear on a real mesh, where qsort of the whole was most of the
 * setup; a bucket of more than a few records (a vertex in thousands of
 * triangles, repeated ones in hostile input) takes qsort, so that no input
 * makes it quadratic. The key is the whole record: any sort gives the same
 * order. MW_ENOMEM. */
static int sort_edges(edge_rec *ed, size_t ne, size_t nv)
{
    size_t *start = calloc(nv + 2, sizeof(*start));
    edge_rec *out = malloc((ne + 1) * sizeof(*out));
    if (!start || !out) {
        free(start);
        free(out);
        return MW_ENOMEM;
    }
    for (size_t i = 0; i < ne; i++)
        start[ed[i].u + 2]++;
    for (size_t u = 2; u < nv + 2; u++)
        start[u] += start[u - 1];
    for (size_t i = 0; i < ne; i++)
        out[start[ed[i].u + 1]++] = ed[i];
    /* start[u + 1] is now the end of bucket u, start[u] its beginning. */
    for (size_t u = 0; u < nv; u++) {
        if (start[u + 1] - start[u] > 32) {
            qsort(out + start[u], start[u + 1] - start[u], sizeof(*out), cmp_edge);
            continue;
        }
        for (size_t i = start[u] + 1; i < start[u + 1]; i++) {
            edge_rec x = out[i];
            size_t j = i;
            while (j > start[u] && cmp_edge(&out[j - 1], &x) > 0) {
                out[j] = out[j - 1];
                j--;
            }
            out[j] = x;
        }
    }
    memcpy(ed, out, ne * sizeof(*ed));
    free(out);
    free(start);
    return MW_OK;
}

static void stencils_free(stencils *st);
static void work_release(mw_coeftables *tab);

void mw_coeftables_free(mw_coeftables **tab)
{
    if (!tab || !*tab)
        return;
    for (unsigned i = 0; i < STENCIL_CACHE; i++)
        stencils_free(&(*tab)->cache[i]);
    stencils_free(&(*tab)->full);
    free((*tab)->lowref);
    work_release(*tab);
    free((*tab)->pg_start);
    free((*tab)->pg);
    free(*tab);
    *tab = NULL;
}

int mw_coeftables_build(mw_coeftables **out, const mw_topology *t)
{
    *out = NULL;
    mw_coeftables *tab = calloc(1, sizeof(*tab));
    size_t ne = 0, nv = t->nv;
    edge_rec *ed = malloc(((size_t)t->nt * 3 + 1) * sizeof(*ed));
    uint32_t *cnt = calloc(nv + 1, sizeof(*cnt));
    if (!tab || !ed || !cnt)
        goto fail;
    tab->pg_start = calloc(nv + 1, sizeof(*tab->pg_start));
    tab->pg = malloc((nv * MAX_PGRAMS * 3 + 1) * sizeof(*tab->pg));
    if (!tab->pg_start || !tab->pg)
        goto fail;
    for (size_t i = 0; i < t->nt; i++) {
        uint32_t p[3];
        for (int c = 0; c < 3; c++)
            p[c] = t->rank[t->tris[3 * i + c]];
        if (p[0] == p[1] || p[1] == p[2] || p[0] == p[2])
            continue;
        for (int c = 0; c < 3; c++) {
            uint32_t a = p[(c + 1) % 3], b = p[(c + 2) % 3];
            ed[ne].u = a < b ? a : b;
            ed[ne].v = a < b ? b : a;
            ed[ne].opp = p[c];
            ne++;
        }
    }
    if (sort_edges(ed, ne, nv) < 0)
        goto fail;
    /* Two passes over the pairs of triangles sharing an edge: count, then
     * fill, keeping the first MAX_PGRAMS of each vertex in this order. */
    for (int pass = 0; pass < 2; pass++) {
        memset(cnt, 0, nv * sizeof(*cnt));
        for (size_t g = 0; g < ne;) {
            size_t h = g + 1;
            while (h < ne && ed[h].u == ed[g].u && ed[h].v == ed[g].v)
                h++;
            /* a non-manifold fan: only its first few triangles */
            size_t lim = h - g > 4 ? g + 4 : h;
            for (size_t i = g; i < lim; i++)
                for (size_t j = g; j < lim; j++) {
                    uint32_t p = ed[i].opp, c = ed[j].opp;
                    if (i == j || c == p || ed[g].v >= p || c >= p || cnt[p] >= MAX_PGRAMS)
                        continue;
                    if (pass) {
                        uint32_t *d = tab->pg + 3 * ((size_t)tab->pg_start[p] + cnt[p]);
                        d[0] = ed[g].u;
                        d[1] = ed[g].v;
                        d[2] = c;
                    }
                    cnt[p]++;
                }
            g = h;
        }
        if (!pass)
            for (size_t p = 0; p < nv; p++)
                tab->pg_start[p + 1] = tab->pg_start[p] + cnt[p];
    }
    /* The lowest position each vertex's stencil can reach: a vertex range
     * that starts at or below it sees the whole stencil (stencils_build). */
    if (!(tab->lowref = malloc((nv + 1) * sizeof(*tab->lowref))))
        goto fail;
    for (size_t p = 0; p < nv; p++) {
        uint32_t low = (uint32_t)p;
        for (uint32_t i = t->nbr_start[p]; i < t->nbr_start[p + 1]; i++)
            low = t->nbr[i] < low ? t->nbr[i] : low;
        for (uint32_t i = 3 * tab->pg_start[p]; i < 3 * tab->pg_start[p + 1]; i++)
            low = tab->pg[i] < low ? tab->pg[i] : low;
        tab->lowref[p] = low;
    }
    free(ed);
    free(cnt);
    *out = tab;
    return MW_OK;
fail:
    free(ed);
    free(cnt);
    mw_coeftables_free(&tab);
    return MW_ENOMEM;
}

/* Fixed-point weights of the spatial prediction: ONE is a weight of 1. */
#define W_SHIFT 16
#define W_ONE (1 << W_SHIFT)
/* mw_topology keeps at most 12 earlier neighbours a vertex */
#define MAX_NBRS 12
#define MAX_STENCIL (MAX_NBRS + 3 * MAX_PGRAMS)
/* Magnitude contexts: the bit length of the expected residual magnitude. */
#define MAG_CTX 12

/* floor(v / 2^s + 1/2) for |v| < 2^61 (the coders' sums stay below
 * 2^47), without relying on >> of negatives: offset by 2^62, a multiple of
 * 2^s, shift unsigned, take the offset back. No branch on the sign, which
 * the data decides. */
static inline int64_t round_shift(int64_t v, int s)
{
    const uint64_t off = (uint64_t)1 << 62;
    return (int64_t)(((uint64_t)v + off + ((uint64_t)1 << (s - 1))) >> s) - (int64_t)(off >> s);
}

static void stencils_free(stencils *st)
{
    free(st->start);
    free(st->pos);
    free(st->w);
    free(st->cstart);
    free(st->cpos);
    free(st->crecip);
    memset(st, 0, sizeof(*st));
}

/* Shrinks an array built at its worst-case size to what it holds. */
static void *trim(void *p, size_t bytes)
{
    void *q = realloc(p, bytes ? bytes : 1);
    return q ? q : p;
}

/* Builds the stencils of vertex range [r0, r0 + nvr). With full (the
 * stencils of every vertex), a vertex whose stencil lies wholly inside the
 * range (lowref >= r0) copies its entries from there, shifted: the same
 * entries its own computation would give, for a fraction of the work. */
static int stencils_build(stencils *st, const mw_topology *t, const mw_coeftables *tab,
                          uint32_t r0, uint32_t nvr, const stencils *full)
{
    memset(st, 0, sizeof(*st));
    st->start = malloc(((size_t)nvr + 1) * sizeof(*st->start));
    st->pos = malloc(((size_t)nvr * MAX_STENCIL + 1) * sizeof(*st->pos));
    st->w = malloc(((size_t)nvr * MAX_STENCIL + 1) * sizeof(*st->w));
    st->cstart = malloc(((size_t)nvr + 1) * sizeof(*st->cstart));
    st->cpos = malloc(((size_t)nvr * MAX_NBRS + 1) * sizeof(*st->cpos));
    st->crecip = malloc(((size_t)nvr + 1) * sizeof(*st->crecip));
    if (!st->start || !st->pos || !st->w || !st->cstart || !st->cpos || !st->crecip) {
        stencils_free(st);
        return MW_ENOMEM;
    }
    size_t n = 0, nc = 0;
    for (uint32_t r = 0; r < nvr; r++) {
        uint32_t p = r0 + r;
        st->start[r] = (uint32_t)n;
        st->cstart[r] = (uint32_t)nc;
        if (full && tab->lowref[p] >= r0) {
            for (uint32_t i = full->start[p]; i < full->start[p + 1]; i++) {
                st->pos[n] = full->pos[i] - r0;
                st->w[n++] = full->w[i];
            }
            for (uint32_t i = full->cstart[p]; i < full->cstart[p + 1]; i++)
                st->cpos[nc++] = full->cpos[i] - r0;
            st->crecip[r] = full->crecip[p];
            continue;
        }
        uint32_t nm = 0, np = 0;
        for (uint32_t i = t->nbr_start[p]; i < t->nbr_start[p + 1]; i++)
            if (t->nbr[i] >= r0 && nc - st->cstart[r] < MAX_NBRS) {
                st->cpos[nc++] = t->nbr[i] - r0;
                nm++;
            }
        for (uint32_t i = tab->pg_start[p]; i < tab->pg_start[p + 1]; i++) {
            const uint32_t *g = tab->pg + 3 * (size_t)i;
            np += g[0] >= r0 && g[1] >= r0 && g[2] >= r0;
        }
        st->crecip[r] = nm ? W_ONE / nm : 0;
        /* 3/4 parallelograms, 1/4 neighbour mean, when both exist. */
        int32_t wm = 0, wp = 0;
        if (nm && np) {
            wm = (int32_t)((W_ONE / 4 + nm / 2) / nm);
            wp = (int32_t)((3 * W_ONE / 4 + np / 2) / np);
        } else if (nm) {
            wm = (int32_t)((W_ONE + nm / 2) / nm);
        } else if (np) {
            wp = (int32_t)((W_ONE + np / 2) / np);
        }
        for (uint32_t i = st->cstart[r]; i < nc; i++) {
            st->pos[n] = st->cpos[i];
            st->w[n++] = wm;
        }
        for (uint32_t i = tab->pg_start[p]; i < tab->pg_start[p + 1]; i++) {
            const uint32_t *g = tab->pg + 3 * (size_t)i;
            if (g[0] < r0 || g[1] < r0 || g[2] < r0)
                continue;
            for (int c = 0; c < 3; c++) {
                uint32_t q = g[c] - r0;
                size_t k = st->start[r];
                while (k < n && st->pos[k] != q)
                    k++;
                if (k == n) {
                    st->pos[n] = q;
                    st->w[n++] = 0;
                }
                st->w[k] += c < 2 ? wp : -wp;
            }
        }
    }
    st->start[nvr] = (uint32_t)n;
    st->cstart[nvr] = (uint32_t)nc;
    st->pos = trim(st->pos, n * sizeof(*st->pos));
    st->w = trim(st->w, n * sizeof(*st->w));
    st->cpos = trim(st->cpos, nc * sizeof(*st->cpos));
    st->r0 = r0;
    st->nvr = nvr;
    return MW_OK;
}

/* The stencils of vertex range [r0, r0 + nvr), from the cache or built
 * into it (replacing the oldest entry). NULL when out of memory. */
static const stencils *get_stencils(mw_coeftables *tab, const mw_topology *t, uint32_t r0,
                                    uint32_t nvr)
{
    /* The whole range is kept apart: parts are built from it. */
    if (!tab->full.start && stencils_build(&tab->full, t, tab, 0, t->nv, NULL) < 0)
        return NULL;
    if (r0 == 0 && nvr == t->nv)
        return &tab->full;
    for (unsigned i = 0; i < STENCIL_CACHE; i++)
        if (tab->cache[i].start && tab->cache[i].r0 == r0 && tab->cache[i].nvr == nvr)
            return &tab->cache[i];
    /* The parts held cover at most two meshes' worth of vertices: room for
     * the chunks a stream splits its nodes into, and a bound on what
     * packets naming ranges at random can make a decoder hold. The oldest
     * go first. */
    uint64_t held = nvr;
    for (unsigned i = 0; i < STENCIL_CACHE; i++)
        held += tab->cache[i].start ? tab->cache[i].nvr : 0;
    for (unsigned n = 0; n < STENCIL_CACHE && held > 2 * (uint64_t)t->nv; n++) {
        stencils *old = &tab->cache[(tab->cache_next + n) % STENCIL_CACHE];
        held -= old->start ? old->nvr : 0;
        stencils_free(old);
    }
    stencils *st = &tab->cache[tab->cache_next];
    tab->cache_next = (tab->cache_next + 1) % STENCIL_CACHE;
    stencils_free(st);
    return stencils_build(st, t, tab, r0, nvr, &tab->full) < 0 ? NULL : st;
}

/* Makes every work buffer hold at least per values. */
static int work_reserve(mw_coeftables *tab, size_t per)
{
    if (per <= tab->work_cap)
        return MW_OK;
    free(tab->q);
    free(tab->qtmp);
    tab->q = mw_bigbuf_alloc(per * sizeof(*tab->q));
    tab->qtmp = mw_bigbuf_alloc(per * sizeof(*tab->qtmp));
    if (!tab->q || !tab->qtmp) {
        tab->work_cap = 0;
        return MW_ENOMEM;
    }
    for (int l = 0; l <= MAX_LEVELS; l++) {
        free(tab->res[l]);
        free(tab->act[l]);
        tab->res[l] = mw_bigbuf_alloc(per * sizeof(*tab->res[l]));
        tab->act[l] = mw_bigbuf_alloc(per * sizeof(*tab->act[l]));
        if (!tab->res[l] || !tab->act[l]) {
            tab->work_cap = 0;
            return MW_ENOMEM;
        }
    }
    tab->work_cap = per;
    return MW_OK;
}

static void work_release(mw_coeftables *tab)
{
    free(tab->q);
    free(tab->qtmp);
    tab->q = tab->qtmp = NULL;
    for (int l = 0; l <= MAX_LEVELS; l++) {
        free(tab->res[l]);
        free(tab->act[l]);
        tab->res[l] = NULL;
        tab->act[l] = NULL;
    }
    tab->work_cap = 0;
}

/* What each level last saw as a coder walks a packet: the buffer with the
 * previous node's residuals and activities, or none when that node was zero
 * throughout (which predicts and conditions exactly as zero buffers
 * would), and whether there was a previous node at all (a level's weight is
 * sent at its first nonzero node that has one). Buffers come from the
 * tables' pool: one per level in use plus the one being filled. */
typedef struct level_track {
    mw_coeftables *tab;
    int cur[MAX_LEVELS];
    int seen[MAX_LEVELS];
    int free_list[MAX_LEVELS + 1];
    int nfree;
} level_track;

static void track_init(level_track *tr, mw_coeftables *tab)
{
    tr->tab = tab;
    for (int l = 0; l < MAX_LEVELS; l++) {
        tr->cur[l] = -1;
        tr->seen[l] = 0;
    }
    tr->nfree = MAX_LEVELS + 1;
    for (int i = 0; i <= MAX_LEVELS; i++)
        tr->free_list[i] = i;
}

/* Node of level l, zero throughout or not: returns the buffer index to fill
 * (-1 for a zero node) after noting the previous node's (*prev, -1 if none
 * or zero) and whether one existed (*had). Call track_done after use. */
static int track_begin(level_track *tr, int l, int nonzero, int *prev, int *had)
{
    *prev = tr->cur[l];
    *had = tr->seen[l];
    return nonzero ? tr->free_list[--tr->nfree] : -1;
}

/* The node just coded (buffer slot, or -1) becomes its level's previous. */
static void track_done(level_track *tr, int l, int slot)
{
    if (tr->cur[l] >= 0)
        tr->free_list[tr->nfree++] = tr->cur[l];
    tr->cur[l] = slot;
    tr->seen[l] = 1;
}

/* Versions 1 to 3 code a residual as binary decisions (zero, sign[sctx],
 * then |e| - 1 with mag[ctx]); version 4 as one symbol of sym[ctx][sctx]
 * (residual_symbol), so that a value costs one step of the coder, not
 * three or more with a branch on the data between them. */
typedef struct coef_models {
    mw_bitmodel node_nonzero;
    mw_bitmodel zero[MAG_CTX];
    mw_bitmodel sign[4];
    mw_uintmodel mag[MAG_CTX];
    mw_symmodel sym[MAG_CTX][4];
    mw_uintmodel escape;
} coef_models;

/* Version 4's symbol models start from what a context's residuals look
 * like rather than from a flat guess, as if they had seen SYM_PRIOR_COUNT
 * symbols: a packet of a few hundred values (RTP's, a small mesh's) then
 * does not pay for learning 15 probabilities in each of 48 models. The
 * rows, cumulative frequencies by magnitude context (the sign contexts
 * start alike), are those of the residuals of cow, horse-gallop, crane and
 * elephant-gallop (../shared/data) at --rmse 1e-3, 1e-4 and 1e-5, the two
 * signs averaged. Measured at those three errors on the draped cloth,
 * which they do not include, starting from them makes its streams 2.1% to
 * 2.3% smaller than a flat start; the meshes' 0.04% to 0.27%.
 * doc/format.md lists the same table. */
#define SYM_PRIOR_COUNT 28
static const uint16_t sym_prior[MAG_CTX][MW_SYM_N] = {
    {0, 27528, 30023, 32517, 32621, 32725, 32737, 32750, 32754, 32758, 32760, 32761, 32762, 32763, 32764, 32765},
    {0, 19068, 25058, 31048, 31720, 32392, 32509, 32626, 32662, 32698, 32712, 32727, 32734, 32741, 32746, 32750},
    {0, 13181, 20263, 27346, 29146, 30946, 31451, 31957, 32149, 32342, 32428, 32514, 32559, 32603, 32629, 32654},
    {0, 6849, 12407, 17964, 21259, 24553, 26312, 28071, 29003, 29934, 30440, 30946, 31240, 31534, 31716, 31897},
    {0, 3278, 6389, 9500, 12192, 14885, 17079, 19274, 20973, 22673, 23945, 25218, 26150, 27082, 27751, 28420},
    {0, 1611, 4726, 7841, 10656, 13471, 15811, 18151, 20018, 21885, 23307, 24729, 25771, 26813, 27558, 28303},
    {0, 813, 3975, 7137, 10036, 12934, 15398, 17862, 19856, 21851, 23370, 24889, 25976, 27064, 27835, 28605},
    {0, 435, 3714, 6993, 10035, 13076, 15695, 18314, 20411, 22508, 24070, 25633, 26713, 27793, 28528, 29263},
    {0, 234, 3712, 7189, 10419, 13649, 16359, 19068, 21196, 23325, 24846, 26366, 27400, 28434, 29110, 29786},
    {0, 146, 3881, 7616, 10939, 14262, 17009, 19757, 21919, 24082, 25551, 27020, 27943, 28866, 29460, 30055},
    {0, 150, 4149, 8149, 11488, 14827, 17529, 20231, 22212, 24193, 25539, 26886, 27815, 28744, 29348, 29951},
    {0, 205, 5169, 10134, 13266, 16398, 18847, 21295, 23069, 24844, 26048, 27253, 28079, 28906, 29480, 30055},
};

static void models_init(coef_models *m, int version)
{
    mw_bitmodel_init(&m->node_nonzero);
    if (version >= 4) {
        for (int i = 0; i < MAG_CTX; i++)
            for (int j = 0; j < 4; j++)
                mw_symmodel_init_as(&m->sym[i][j], sym_prior[i], SYM_PRIOR_COUNT);
        mw_uintmodel_init(&m->escape);
        return;
    }
    for (int i = 0; i < MAG_CTX; i++) {
        mw_bitmodel_init(&m->zero[i]);
        mw_uintmodel_init(&m->mag[i]);
    }
    for (int i = 0; i < 4; i++)
        mw_bitmodel_init(&m->sign[i]);
}

/* Version 4's symbol of residual e under magnitude context ctx: 0 for
 * e = 0; else, with k = max(0, ctx - 4) low bits of |e| - 1 sent raw (the
 * higher contexts expect magnitudes whose low bits are noise) and
 * u = (|e| - 1) >> k, 1 + 2u + (e < 0) while u < 7, and the escape 15
 * above, followed by the sign as one raw bit and u - 7 with the escape's
 * integer model. Measured on the four meshes of ../shared/data and the
 * cloth, this costs within 1.3% of version 3's binary decisions. */
#define SYM_ESCAPE 15
#define SYM_DIRECT 7  /* values of u with a symbol of their own */
#define RAW_FROM_CTX 4

static inline unsigned residual_raw_bits(int ctx)
{
    return ctx > RAW_FROM_CTX ? (unsigned)(ctx - RAW_FROM_CTX) : 0;
}

/* e's symbol; *u is (|e| - 1) >> k when e != 0. */
static inline unsigned residual_symbol(int64_t e, int ctx, uint64_t *u)
{
    if (!e)
        return 0;
    uint64_t mag = (uint64_t)(e < 0 ? -e : e);
    *u = (mag - 1) >> residual_raw_bits(ctx);
    return *u < SYM_DIRECT ? 1 + 2 * (unsigned)*u + (e < 0) : SYM_ESCAPE;
}

static void put_residual4(mw_rc_enc *rc, coef_models *m, int ctx, int sctx, int64_t e)
{
    uint64_t u = 0;
    unsigned sym = residual_symbol(e, ctx, &u), k = residual_raw_bits(ctx);
    mw_rc_encode_symbol(rc, &m->sym[ctx][sctx], sym);
    if (!sym)
        return;
    if (sym == SYM_ESCAPE) {
        mw_rc_encode_bypass(rc, e < 0, 1);
        mw_rc_encode_uint(rc, &m->escape, (uint32_t)(u - SYM_DIRECT));
    }
    if (k) {
        uint64_t mag = (uint64_t)(e < 0 ? -e : e);
        mw_rc_encode_bypass(rc, (uint32_t)((mag - 1) & ((1u << k) - 1)), (int)k);
    }
}

/* The cost in 1/256 bit of coding e as put_residual4 does, and the update
 * coding it makes (the quantiser's pricing). */
static uint32_t residual_cost4(const coef_models *m, int ctx, int sctx, int64_t e)
{
    uint64_t u = 0;
    unsigned sym = residual_symbol(e, ctx, &u);
    uint32_t cost = mw_symmodel_cost(&m->sym[ctx][sctx], sym);
    if (sym)
        cost += 256 * residual_raw_bits(ctx);
    if (sym == SYM_ESCAPE)
        cost += 256 + mw_uintmodel_cost(&m->escape, (uint32_t)(u - SYM_DIRECT));
    return cost;
}

static void learn_residual4(coef_models *m, int ctx, int sctx, int64_t e)
{
    uint64_t u = 0;
    unsigned sym = residual_symbol(e, ctx, &u);
    mw_symmodel_learn(&m->sym[ctx][sctx], sym);
    if (sym == SYM_ESCAPE)
        mw_uintmodel_learn(&m->escape, (uint32_t)(u - SYM_DIRECT));
}

/* The sign's model: after the temporal prediction T's sign (a residual
 * tends to share it), except for level 0 from format version 2 on, whose
 * sign has a model of its own. A level-0 value's T comes from another
 * packet's node when the packet is chained; were the model chosen by it,
 * a decoder standing in for a lost reference would choose other models
 * than the encoder did and read the rest of the packet as noise. This way
 * it reads every value's residual right and only level 0 is off. */
static inline int sign_ctx(int version, int level, int64_t tp)
{
    if (version >= 2 && level == 0)
        return 3;
    return tp < 0 ? 0 : tp == 0 ? 1 : 2;
}

/* The spatial predictions of vertex r's three values from the node's
 * values q (earlier vertices only). */
static inline void spatial3(const stencils *st, const int32_t *q, uint32_t r, int64_t out[3])
{
    int64_t s0 = 0, s1 = 0, s2 = 0;
    for (uint32_t i = st->start[r]; i < st->start[r + 1]; i++) {
        const int32_t *v = q + 3 * (size_t)st->pos[i];
        int64_t w = st->w[i];
        s0 += w * v[0];
        s1 += w * v[1];
        s2 += w * v[2];
    }
    out[0] = round_shift(s0, W_SHIFT);
    out[1] = round_shift(s1, W_SHIFT);
    out[2] = round_shift(s2, W_SHIFT);
}

/* The neighbour part of the contexts of vertex r: twice the mean of
 * min(|e|, 2^16) over its earlier neighbours, per axis (act: this node's). */
static inline void nbr_activity(const stencils *st, const uint16_t *act, uint32_t r, uint32_t out[3])
{
    uint32_t s0 = 0, s1 = 0, s2 = 0;
    for (uint32_t i = st->cstart[r]; i < st->cstart[r + 1]; i++) {
        const uint16_t *v = act + 3 * (size_t)st->cpos[i];
        s0 += v[0];
        s1 += v[1];
        s2 += v[2];
    }
    uint64_t k = st->crecip[r];
    out[0] = (uint32_t)(((uint64_t)s0 * k) >> (W_SHIFT - 1));
    out[1] = (uint32_t)(((uint64_t)s1 * k) >> (W_SHIFT - 1));
    out[2] = (uint32_t)(((uint64_t)s2 * k) >> (W_SHIFT - 1));
}

/* Context of value (r, axis): the bit length, capped, of an estimate of
 * |e|: the neighbour activity, plus |e| of the same vertex's previous axis,
 * plus |e| of the same value in the level's previous node (pact, or NULL). */
#if MAG_CTX != 12
#error "context() caps the bit length at 11"
#endif
static inline int context_of(uint32_t est)
{
#if defined(__GNUC__)
    /* the bit length by a bit scan: 32 - clz, less one for est = 0 */
    unsigned len = 32u - (unsigned)__builtin_clz(est | 1) - (est == 0);
    return len < MAG_CTX - 1 ? (int)len : MAG_CTX - 1;
#else
    /* Bit lengths of 0..31; est >= 2^10 has 11 or more bits. */
    static const uint8_t len32[32] = {0, 1, 2, 2, 3, 3, 3, 3, 4, 4, 4, 4, 4, 4, 4, 4,
                                      5, 5, 5, 5, 5, 5, 5, 5, 5, 5, 5, 5, 5, 5, 5, 5};
    return est >= 1024 ? MAG_CTX - 1 : est >= 32 ? 5 + len32[est >> 5] : len32[est];
#endif
}

static inline int context(uint32_t nbr, const uint16_t *act, const uint16_t *pact, size_t i, int axis)
{
    uint32_t est = nbr;
    if (axis)
        est += act[i - 1];
    if (pact)
        est += pact[i];
    return context_of(est);
}

/* Activities are min(|e|, 2^16) in doc/format.md; they are held as 16 bits,
 * capped at 2^16 - 1, which gives the same contexts: any term of an
 * estimate that reaches the cap makes it at least 1024 (the neighbour part
 * of one capped neighbour among at most 12 is (65535 * (65536 / 12)) >> 15
 * = 10922), which is context 11 either way. Residuals are held as 32 bits:
 * |q| < 2^28 and the spatial weights sum to less than 3.5 in magnitude, so
 * |q - prediction| < 2^31. Half the memory traffic of the coders' loops. */
#define ACT_MAX 65535u

static int level_of(const mw_coefblock *b, uint32_t k)
{
    return b->level[k] < MAX_LEVELS ? b->level[k] : MAX_LEVELS - 1;
}

/* Node k's values (tmp: room for one node, if the block makes them). */
static const int32_t *node_values(const mw_coefblock *b, uint32_t k, size_t stride, int32_t *tmp)
{
    return b->values ? b->values(b->ctx, k, tmp) : b->q + k * stride;
}

static int node_any(const int32_t *q, size_t per)
{
    for (size_t i = 0; i < per; i++)
        if (q[i])
            return 1;
    return 0;
}

/* Spatial residuals of the nvr vertices of node values q. */
static void spatial_residuals(const stencils *st, const int32_t *q, uint32_t nvr, int32_t *res)
{
    for (uint32_t r = 0; r < nvr; r++) {
        int64_t sp[3];
        spatial3(st, q, r, sp);
        for (int a = 0; a < 3; a++)
            res[3 * (size_t)r + a] = (int32_t)(q[3 * (size_t)r + a] - sp[a]);
    }
}

/* Level 0 of a chained packet starts from its reference: the spatial
 * residuals of the reference's values over this packet's vertex range, as
 * if it were the level's previous node in the packet. It predicts but does
 * not condition: its activities count as zero. */
static void track_seed_ref(level_track *tr, const stencils *st, const mw_coefblock *b)
{
    if (!b->ref)
        return;
    tr->seen[0] = 1;
    if (!node_any(b->ref, (size_t)b->nvr * 3))
        return; /* a zero reference predicts as no reference but counts as one */
    int slot = tr->free_list[--tr->nfree];
    if (b->ref_res && !b->ref_guessed)
        memcpy(tr->tab->res[slot], b->ref_res, (size_t)b->nvr * 3 * sizeof(*b->ref_res));
    else
        spatial_residuals(st, b->ref, b->nvr, tr->tab->res[slot]);
    memset(tr->tab->act[slot], 0, (size_t)b->nvr * 3 * sizeof(*tr->tab->act[slot]));
    tr->cur[0] = slot;
}

static int rc_write(mw_bytes *w, const mw_topology *t, mw_coeftables *tab, const mw_coefblock *b)
{
    size_t per = (size_t)b->nvr * 3, stride = b->stride ? b->stride : per;
    const stencils *st = get_stencils(tab, t, b->r0, b->nvr);
    if (!st || work_reserve(tab, per) < 0)
        return MW_ENOMEM;
    uint8_t *any = malloc(b->count + 1);
    if (!any)
        return MW_ENOMEM;
    /* The last node of each level: its residuals are wanted in the first
     * pass only to pair with a previous node (no later one looks back). */
    uint32_t last[MAX_LEVELS];
    for (int l = 0; l < MAX_LEVELS; l++)
        last[l] = UINT32_MAX;
    for (uint32_t k = 0; k < b->count; k++) {
        any[k] = b->nonzero ? b->nonzero[k] != 0
                            : (uint8_t)node_any(node_values(b, k, stride, tab->qtmp), per);
        last[level_of(b, k)] = k;
    }
    /* First pass: each level's temporal weight, by least squares over the
     * packet's pairs of consecutive nonzero nodes of that level. The
     * residuals are computed again while coding rather than kept for every
     * node: the packet's memory stays a few nodes' worth. */
    int beta[MAX_LEVELS], beta_sent[MAX_LEVELS];
    double sxy[MAX_LEVELS] = {0}, sxx[MAX_LEVELS] = {0};
    level_track tr;
    track_init(&tr, tab);
    track_seed_ref(&tr, st, b);
    for (uint32_t k = 0; k < b->count; k++) {
        int l = level_of(b, k), prev, had;
        int slot = track_begin(&tr, l, any[k], &prev, &had);
        if (slot >= 0 && (k != last[l] || prev >= 0))
            spatial_residuals(st, node_values(b, k, stride, tab->qtmp), b->nvr, tab->res[slot]);
        /* A zero node after a nonzero one still counts its pair (the fit
         * is pulled toward 0, as it should be). */
        if (prev >= 0) {
            const int32_t *pres = tab->res[prev], *res = slot >= 0 ? tab->res[slot] : NULL;
            for (size_t i = 0; i < per; i++) {
                if (res)
                    sxy[l] += (double)res[i] * (double)pres[i];
                sxx[l] += (double)pres[i] * (double)pres[i];
            }
        }
        track_done(&tr, l, slot);
    }
    const int bias = beta_bias(b), bmax = (1 << BETA_BITS) - 1 - bias;
    for (int l = 0; l < MAX_LEVELS; l++) {
        double bq = sxx[l] > 0 ? floor(sxy[l] / sxx[l] * (1 << BETA_SHIFT) + 0.5) : 0;
        beta[l] = bq < -bias ? -bias : bq > bmax ? bmax : (int)bq;
        beta_sent[l] = 0;
    }
    coef_models m;
    models_init(&m, b->version);
    mw_rc_enc rc;
    mw_rc_enc_init(&rc);
    track_init(&tr, tab);
    track_seed_ref(&tr, st, b);
    for (uint32_t k = 0; k < b->count; k++) {
        int l = level_of(b, k), prev, had;
        int slot = track_begin(&tr, l, any[k], &prev, &had);
        mw_rc_encode_bit(&rc, &m.node_nonzero, any[k]);
        if (slot < 0) {
            track_done(&tr, l, slot);
            continue;
        }
        if (had && !beta_sent[l]) {
            mw_rc_encode_bypass(&rc, (uint32_t)(beta[l] + bias), BETA_BITS);
            beta_sent[l] = 1;
        }
        int32_t *res = tab->res[slot];
        uint16_t *act = tab->act[slot];
        spatial_residuals(st, node_values(b, k, stride, tab->qtmp), b->nvr, res);
        const int32_t *pres = prev >= 0 ? tab->res[prev] : NULL;
        const uint16_t *pact = prev >= 0 ? tab->act[prev] : NULL;
        for (uint32_t r = 0; r < b->nvr; r++) {
            uint32_t na[3];
            nbr_activity(st, act, r, na);
            for (int a = 0; a < 3; a++) {
                size_t i = 3 * (size_t)r + a;
                int64_t tp = pres ? round_shift((int64_t)beta[l] * pres[i], BETA_SHIFT) : 0;
                int64_t e = res[i] - tp;
                int ctx = context(na[a], act, pact, i, a);
                uint64_t mag = (uint64_t)(e < 0 ? -e : e);
                act[i] = (uint16_t)(mag < ACT_MAX ? mag : ACT_MAX);
                if (b->version >= 4) {
                    put_residual4(&rc, &m, ctx, sign_ctx(b->version, l, tp), e);
                    continue;
                }
                mw_rc_encode_skewed_bit(&rc, &m.zero[ctx], e != 0);
                if (!e)
                    continue;
                mw_rc_encode_bit(&rc, &m.sign[sign_ctx(b->version, l, tp)], e < 0);
                mw_rc_encode_uint(&rc, &m.mag[ctx], (uint32_t)(mag - 1));
            }
        }
        track_done(&tr, l, slot);
    }
    free(any);
    int err = mw_rc_enc_finish(&rc) < 0 ? MW_ENOMEM : MW_OK;
    if (err == MW_OK)
        mw_bytes_put(w, rc.buf, rc.size);
    mw_rc_enc_free(&rc);
    return err ? err : (w->error ? MW_ENOMEM : MW_OK);
}

/* Inlined into each of its calls, so that the version's coding and
 * has_prev are constants there and each case is a loop of its own. */
#if defined(__GNUC__)
#define ALWAYS_INLINE inline __attribute__((always_inline))
#else
#define ALWAYS_INLINE inline
#endif

/* One residual e of a node in versions 1 to 3: the zero flag, then the
 * sign and |e| - 1; *mag = |e|. */
static ALWAYS_INLINE int64_t read_e3(mw_rc_dec *rc, coef_models *m, int ctx, int sctx,
                                     uint64_t *mag)
{
    *mag = 0;
    if (!mw_rc_decode_skewed_bit(rc, &m->zero[ctx]))
        return 0;
    int neg = mw_rc_decode_bit(rc, &m->sign[sctx]);
    *mag = (uint64_t)mw_rc_decode_uint(rc, &m->mag[ctx]) + 1;
    return neg ? -(int64_t)*mag : (int64_t)*mag;
}

/* The same in version 4: one symbol. Its magnitude and sign come from the
 * symbol without a branch; only escapes and the raw low bits of the high
 * contexts (a few values in a hundred) take the slow path. */
static ALWAYS_INLINE int64_t read_e4(mw_rc_dec *rc, coef_models *m, int ctx, int sctx,
                                     uint64_t *mag)
{
    unsigned sym = mw_rc_decode_symbol(rc, &m->sym[ctx][sctx]);
    /* symbol 1 + 2u + neg: |e| = u + 1 when no bits are raw; neg is -1
     * for the even symbols 2 .. 14 (bits of 0x5554) */
    *mag = (sym + 1) >> 1;
    int64_t neg = -(int64_t)((0x5554u >> sym) & 1);
    if (MW_RC_UNLIKELY(sym == SYM_ESCAPE || (sym && ctx > RAW_FROM_CTX))) {
        unsigned k = residual_raw_bits(ctx);
        uint64_t u = (sym - 1) >> 1;
        if (sym == SYM_ESCAPE) {
            neg = -(int64_t)mw_rc_decode_bypass(rc, 1);
            u = SYM_DIRECT + (uint64_t)mw_rc_decode_uint(rc, &m->escape);
        }
        *mag = (u << k) + (k ? mw_rc_decode_bypass(rc, (int)k) : 0) + 1;
    }
    return ((int64_t)*mag ^ neg) - neg; /* negated when neg is -1 */
}

/* rc_read's first pass over a node: every value's residual from the coder,
 * stored as res = tp + e (the temporal prediction plus the residual, which
 * is v - s: what the level's next node predicts from), and min(|e|,
 * ACT_MAX) into act. None of it needs the node's values, only the
 * contexts, so the coder runs here alone, in a short loop. sign_fixed is
 * the sign's context when it does not follow tp (sign_ctx), else -1.
 * symbols: the stream is version 4 (read_e4), else read_e3. */
static ALWAYS_INLINE int read_residuals(mw_rc_dec *rc, coef_models *m, const stencils *st,
                                        uint32_t nvr, int symbols, int has_prev, int beta,
                                        int sign_fixed, const int32_t *pres,
                                        const uint16_t *pact, int32_t *res, uint16_t *act)
{
    for (uint32_t r = 0; r < nvr; r++) {
        uint32_t na[3];
        nbr_activity(st, act, r, na);
        uint32_t prev_axis = 0; /* act of the vertex's previous axis */
        for (int a = 0; a < 3; a++) {
            size_t i = 3 * (size_t)r + a;
            int64_t tp = has_prev ? round_shift((int64_t)beta * pres[i], BETA_SHIFT) : 0;
            int ctx = context_of(na[a] + prev_axis + (has_prev ? pact[i] : 0u));
            int sctx = sign_fixed >= 0 ? sign_fixed : tp < 0 ? 0 : tp == 0 ? 1 : 2;
            uint64_t mag;
            int64_t e = symbols ? read_e4(rc, m, ctx, sctx, &mag) : read_e3(rc, m, ctx, sctx, &mag);
            /* |tp| <= |pres[i]| < 2^31 (|beta| <= 1) and |e| < 2^40: the
             * sum is exact. Saturated, a value no encoder wrote is still
             * out of range in the second pass (|s| < 2^30 there). */
            int64_t te = tp + e;
            if (MW_RC_UNLIKELY((uint64_t)(te + INT32_MAX) > 2 * (uint64_t)INT32_MAX))
                te = te > 0 ? INT32_MAX : -INT32_MAX;
            res[i] = (int32_t)te;
            uint32_t am = mag < ACT_MAX ? (uint32_t)mag : ACT_MAX;
            act[i] = (uint16_t)am;
            prev_axis = am;
        }
        /* A damaged packet is noticed here at the latest, not after
         * decoding millions of zeros from nothing. */
        if (rc->error)
            return MW_ECORRUPT;
    }
    return MW_OK;
}

/* rc_read's second pass: the values, v = s + res with s the spatial
 * prediction from the node's earlier vertices. A value out of range is
 * corruption, unless the packet's reference is a stand-in: then it is off
 * only by the stand-in's error and is kept in range. */
static int add_spatial(const stencils *st, uint32_t nvr, int ref_guessed, int32_t *res, int32_t *q)
{
    for (uint32_t r = 0; r < nvr; r++) {
        int64_t sp[3];
        spatial3(st, q, r, sp);
        for (int a = 0; a < 3; a++) {
            size_t i = 3 * (size_t)r + a;
            int64_t v = sp[a] + res[i];
            if (v > MW_COEF_MAX || v < -MW_COEF_MAX) {
                if (!ref_guessed)
                    return MW_ECORRUPT;
                v = v > 0 ? MW_COEF_MAX : -MW_COEF_MAX;
                res[i] = (int32_t)(v - sp[a]);
            }
            q[i] = (int32_t)v;
        }
    }
    return MW_OK;
}

static int rc_read(const uint8_t *data, size_t size, const mw_topology *t, mw_coeftables *tab,
                   const mw_coefblock *b, mw_coef_sink sink, void *opaque)
{
    size_t per = (size_t)b->nvr * 3;
    const stencils *st = get_stencils(tab, t, b->r0, b->nvr);
    if (!st || work_reserve(tab, per) < 0)
        return MW_ENOMEM;
    int32_t *q = tab->q;
    coef_models m;
    models_init(&m, b->version);
    mw_rc_dec rc_init;
    mw_rc_dec_init(&rc_init, data, size);
    /* A copy whose address no out-of-line call sees: the compiler can keep
     * the coder's state in registers through the loops. */
    mw_rc_dec rc = rc_init;
    int beta[MAX_LEVELS], beta_sent[MAX_LEVELS];
    const int bias = beta_bias(b);
    for (int l = 0; l < MAX_LEVELS; l++)
        beta[l] = beta_sent[l] = 0;
    level_track tr;
    track_init(&tr, tab);
    track_seed_ref(&tr, st, b);
    uint32_t last0 = UINT32_MAX;
    for (uint32_t k = 0; b->last0_res && k < b->count; k++)
        if (level_of(b, k) == 0)
            last0 = k;
    int err = MW_OK;
    for (uint32_t k = 0; k < b->count && err == MW_OK; k++) {
        int l = level_of(b, k), prev, had;
        int any = mw_rc_decode_bit(&rc, &m.node_nonzero);
        int slot = track_begin(&tr, l, any, &prev, &had);
        if (slot < 0) {
            track_done(&tr, l, slot);
            if (k == last0)
                memset(b->last0_res, 0, per * sizeof(*b->last0_res));
            err = sink(opaque, k, NULL);
            continue;
        }
        if (had && !beta_sent[l]) {
            beta[l] = (int)mw_rc_decode_bypass(&rc, BETA_BITS) - bias;
            beta_sent[l] = 1;
        }
        int32_t *res = tab->res[slot];
        uint16_t *act = tab->act[slot];
        int sign_fixed = sign_ctx(b->version, l, 0) == 3 ? 3 : -1;
        /* Two passes over the node: the coder alone, in a loop of its
         * own, then the spatial prediction, in a loop with no branch the
         * data decides. */
        const int32_t *pres = prev >= 0 ? tab->res[prev] : NULL;
        const uint16_t *pact = prev >= 0 ? tab->act[prev] : NULL;
        if (b->version >= 4 && prev >= 0)
            err = read_residuals(&rc, &m, st, b->nvr, 1, 1, beta[l], sign_fixed, pres, pact, res, act);
        else if (b->version >= 4)
            err = read_residuals(&rc, &m, st, b->nvr, 1, 0, 0, sign_fixed, NULL, NULL, res, act);
        else if (prev >= 0)
            err = read_residuals(&rc, &m, st, b->nvr, 0, 1, beta[l], sign_fixed, pres, pact, res, act);
        else
            err = read_residuals(&rc, &m, st, b->nvr, 0, 0, 0, sign_fixed, NULL, NULL, res, act);
        if (err == MW_OK)
            err = add_spatial(st, b->nvr, b->ref_guessed, res, q);
        if (err == MW_OK && k == last0)
            memcpy(b->last0_res, res, per * sizeof(*res));
        track_done(&tr, l, slot);
        if (err == MW_OK)
            err = sink(opaque, k, q);
    }
    if (err == MW_OK && rc.error)
        err = MW_ECORRUPT;
    return err;
}

/* ---- default profile, encoder side: the quantiser that knows the coder ---- */

/* Quantises each node as rc_write will code it: value (r, axis) becomes
 * pred + e, pred the coder's own prediction (spatial from the node's earlier
 * vertices, temporal from the level's previous node) and e the residual
 * x - pred rounded to nearest, or one step toward zero when that lowers
 * error + lambda x bits (and leaves q no further from x than zero). The
 * bits are priced by models that adapt as the coder's do, under the coder's
 * contexts (but per level). Predictions and models run over the whole
 * vertex range and segment, level 0 from node to node as chained packets
 * do; packets that cut a level's run elsewhere predict and price a little
 * differently, which only costs a little of the gain. */
struct mw_coefquant {
    const stencils *st;   /* the whole range's, which the tables keep */
    size_t per;
    int32_t *res[MAX_LEVELS], *spare_res;   /* the level's previous node's residuals */
    uint16_t *act[MAX_LEVELS], *spare_act;  /* and its min(|e|, ACT_MAX) */
    int have[MAX_LEVELS];
    int zero[MAX_LEVELS];      /* the level's previous node is zero throughout */
    double energy[MAX_LEVELS]; /* sum of its residuals squared */
    int beta[MAX_LEVELS];
    double sxy[MAX_LEVELS], sxx[MAX_LEVELS];
    /* One set of models per level: a level's decisions then depend on that
     * level's nodes alone, which every order sends in the same order, so
     * that every order quantises alike. */
    coef_models m[MAX_LEVELS];
};

int mw_coefquant_create(mw_coefquant **out, const mw_topology *t, mw_coeftables *tab)
{
    *out = NULL;
    mw_coefquant *cq = calloc(1, sizeof(*cq));
    if (!cq)
        return MW_ENOMEM;
    if (!(cq->st = get_stencils(tab, t, 0, t->nv))) {
        free(cq);
        return MW_ENOMEM;
    }
    cq->per = (size_t)t->nv * 3;
    *out = cq;
    return MW_OK;
}

void mw_coefquant_destroy(mw_coefquant **pcq)
{
    if (!pcq || !*pcq)
        return;
    mw_coefquant *cq = *pcq;
    for (int l = 0; l < MAX_LEVELS; l++) {
        free(cq->res[l]);
        free(cq->act[l]);
    }
    free(cq->spare_res);
    free(cq->spare_act);
    free(cq);
    *pcq = NULL;
}

void mw_coefquant_start(mw_coefquant *cq, int refit)
{
    for (int l = 0; l < MAX_LEVELS; l++) {
        models_init(&cq->m[l], MW_FORMAT_VERSION);
        cq->have[l] = 0;
        cq->zero[l] = 0;
        if (!refit)
            continue;
        /* The range the encoder writes (format version 2). */
        double bq = cq->sxx[l] > 0 ? floor(cq->sxy[l] / cq->sxx[l] * (1 << BETA_SHIFT) + 0.5) : 0;
        cq->beta[l] = bq < -31 ? -31 : bq > 32 ? 32 : (int)bq;
        cq->sxy[l] = cq->sxx[l] = 0;
    }
}

int mw_coefquant_node(mw_coefquant *cq, const float *x, uint32_t nvr, double inv_step,
                      unsigned level, double lambda, int32_t *q)
{
    size_t per = (size_t)nvr * 3 < cq->per ? (size_t)nvr * 3 : cq->per;
    int l = level < MAX_LEVELS ? (int)level : MAX_LEVELS - 1;
    if (!cq->spare_res && !(cq->spare_res = malloc((cq->per + 1) * sizeof(*cq->spare_res))))
        return MW_ENOMEM;
    if (!cq->spare_act && !(cq->spare_act = malloc((cq->per + 1) * sizeof(*cq->spare_act))))
        return MW_ENOMEM;
    /* A node whose every value rounds to zero stays zero (nothing to
     * predict from, and no value may move further from its coefficient
     * than zero): the coder sends it as one flag, so it neither costs the
     * per-value work here nor teaches the models anything. As a previous
     * node it predicts like zeros; the temporal fit still counts the pair
     * (rc_write does). Most fine nodes of smooth motion are such. */
    int any = 0;
    for (size_t i0 = 0; i0 < per && !any; i0 += 64) {
        size_t i1 = per - i0 < 64 ? per : i0 + 64;
        for (size_t i = i0; i < i1; i++)
            any |= fabs((double)x[i] * inv_step) >= 0.5;
    }
    if (!any) {
        memset(q, 0, per * sizeof(*q));
        if (cq->have[l] && !cq->zero[l])
            cq->sxx[l] += cq->energy[l];
        cq->have[l] = 1;
        cq->zero[l] = 1;
        return MW_OK;
    }
    int32_t *res = cq->spare_res;
    uint16_t *act = cq->spare_act;
    int prev_nonzero = cq->have[l] && !cq->zero[l];
    const int32_t *pres = prev_nonzero ? cq->res[l] : NULL;
    const uint16_t *pact = prev_nonzero ? cq->act[l] : NULL;
    coef_models *m = &cq->m[l];
    int beta = cq->beta[l];
    double lam = lambda / 256.0;
    for (uint32_t r = 0; r < per / 3; r++) {
        int64_t sp[3];
        uint32_t na[3];
        spatial3(cq->st, q, r, sp);
        nbr_activity(cq->st, act, r, na);
        for (int a = 0; a < 3; a++) {
            size_t i = 3 * (size_t)r + a;
            int64_t tp = pres ? round_shift((int64_t)beta * pres[i], BETA_SHIFT) : 0;
            int64_t pred = sp[a] + tp;
            double v = x[i] * inv_step;
            if (v > MW_COEF_MAX) v = MW_COEF_MAX;
            if (v < -MW_COEF_MAX) v = -MW_COEF_MAX;
            double u = v - (double)pred, au = fabs(u);
            int neg = u < 0;
            /* au >= 0: truncation is floor, without a call into libm */
            uint64_t mag = (uint64_t)(au + 0.5);
            int ctx = context(na[a], act, pact, i, a);
            int sctx = sign_ctx(MW_FORMAT_VERSION, l, tp);
            if (lam > 0 && mag > 0) {
                double d0 = (au - (double)mag) * (au - (double)mag);
                double d1 = (au - (double)(mag - 1)) * (au - (double)(mag - 1));
                int64_t e0 = neg ? -(int64_t)mag : (int64_t)mag, e1 = neg ? e0 + 1 : e0 - 1;
                double j0 = d0 + lam * residual_cost4(m, ctx, sctx, e0);
                double j1 = d1 + lam * residual_cost4(m, ctx, sctx, e1);
                /* Never further from v than zero is: sending a value
                 * must not do worse than leaving it out, as rounding to
                 * nearest never does. */
                double q1 = (double)pred + (neg ? -(double)(mag - 1) : (double)(mag - 1));
                if (j1 < j0 && fabs(v - q1) <= fabs(v))
                    mag--;
            }
            int64_t qv = pred + (neg ? -(int64_t)mag : (int64_t)mag);
            if (qv > MW_COEF_MAX) qv = MW_COEF_MAX;
            if (qv < -MW_COEF_MAX) qv = -MW_COEF_MAX;
            int64_t e = qv - pred;
            uint64_t em = (uint64_t)(e < 0 ? -e : e);
            learn_residual4(m, ctx, sctx, e);
            act[i] = (uint16_t)(em < ACT_MAX ? em : ACT_MAX);
            q[i] = (int32_t)qv;
            res[i] = (int32_t)(qv - sp[a]);
        }
    }
    double energy = 0;
    for (size_t i = 0; i < per; i++)
        energy += (double)res[i] * (double)res[i];
    if (pres) {
        for (size_t i = 0; i < per; i++)
            cq->sxy[l] += (double)res[i] * (double)pres[i];
        cq->sxx[l] += cq->energy[l];
    }
    cq->spare_res = cq->res[l];
    cq->spare_act = cq->act[l];
    cq->res[l] = res;
    cq->act[l] = act;
    cq->have[l] = 1;
    cq->zero[l] = 0;
    cq->energy[l] = energy;
    return MW_OK;
}

/* ---- paper profile ---- */

#define HUFF_SYMBOLS 256
#define HUFF_ESCAPE 255

static uint32_t huff_symbol(int32_t v, uint32_t *escaped)
{
    uint32_t z = mw_zigzag(v);
    *escaped = z;
    return z < HUFF_ESCAPE ? z : HUFF_ESCAPE;
}

static int huff_write(mw_bytes *w, const mw_coefblock *b)
{
    size_t per = (size_t)b->nvr * 3, stride = b->stride ? b->stride : per;
    uint32_t freq[HUFF_SYMBOLS] = {0}, z;
    int32_t *tmp = b->values ? malloc((per ? per : 1) * sizeof(*tmp)) : NULL;
    if (b->values && !tmp)
        return MW_ENOMEM;
    for (uint32_t k = 0; k < b->count; k++) {
        const int32_t *q = node_values(b, k, stride, tmp);
        for (size_t i = 0; i < per; i++)
            freq[huff_symbol(q[i], &z)]++;
    }
    uint8_t len[HUFF_SYMBOLS];
    mw_huff_encoder *enc = malloc(sizeof(*enc));
    if (!enc) {
        free(tmp);
        return MW_ENOMEM;
    }
    if (mw_huff_lengths(freq, HUFF_SYMBOLS, MW_HUFF_MAX_LEN, len) < 0 ||
        mw_huff_encoder_init(enc, len, HUFF_SYMBOLS) < 0) {
        free(enc);
        free(tmp);
        return MW_EINVAL;
    }
    mw_bitwriter bw;
    mw_bitwriter_init(&bw);
    mw_huff_write_lengths(&bw, len, HUFF_SYMBOLS);
    for (uint32_t k = 0; k < b->count; k++) {
        const int32_t *q = node_values(b, k, stride, tmp);
        for (size_t i = 0; i < per; i++) {
            uint32_t s = huff_symbol(q[i], &z);
            mw_huff_put(&bw, enc, (int)s);
            if (s == HUFF_ESCAPE)
                mw_bitwriter_put(&bw, z, 32);
        }
    }
    mw_bitwriter_flush(&bw);
    mw_bytes_put(w, bw.out.buf, bw.out.size);
    int err = bw.out.error || w->error ? MW_ENOMEM : MW_OK;
    mw_bitwriter_free(&bw);
    free(enc);
    free(tmp);
    return err;
}

static int huff_read(const uint8_t *data, size_t size, mw_coeftables *tab, const mw_coefblock *b,
                     mw_coef_sink sink, void *opaque)
{
    size_t per = (size_t)b->nvr * 3, total = per * b->count;
    mw_bitreader br;
    mw_bitreader_init(&br, data, size);
    uint8_t len[HUFF_SYMBOLS];
    if (mw_huff_read_lengths(&br, len, HUFF_SYMBOLS) < 0)
        return MW_ECORRUPT;
    /* Every symbol takes at least one bit: a packet claiming more values
     * than it has bits is corrupt, found before decoding any of them. */
    if (total > size * 8)
        return MW_ECORRUPT;
    if (work_reserve(tab, per) < 0)
        return MW_ENOMEM;
    mw_huff_decoder *dec = malloc(sizeof(*dec));
    if (!dec)
        return MW_ENOMEM;
    int err = MW_OK;
    if (mw_huff_decoder_init(dec, len, HUFF_SYMBOLS) < 0)
        err = MW_ECORRUPT;
    int32_t *q = tab->q;
    for (uint32_t k = 0; k < b->count && err == MW_OK; k++) {
        int any = 0;
        for (size_t i = 0; i < per && err == MW_OK; i++) {
            uint32_t s = (uint32_t)mw_huff_get(&br, dec), z = s;
            if (s == HUFF_ESCAPE)
                z = mw_bitreader_get(&br, 32);
            int64_t v = mw_unzigzag(z);
            if (br.error || v > MW_COEF_MAX || v < -MW_COEF_MAX)
                err = MW_ECORRUPT;
            q[i] = (int32_t)v;
            any |= v != 0;
        }
        if (err == MW_OK)
            err = sink(opaque, k, any ? q : NULL);
    }
    free(dec);
    return err;
}

int mw_coef_write(mw_bytes *w, mw_profile profile, const mw_topology *t, mw_coeftables *tab,
                  const mw_coefblock *b)
{
    return profile == MW_PROFILE_PAPER ? huff_write(w, b) : rc_write(w, t, tab, b);
}

int mw_coef_read(const uint8_t *data, size_t size, mw_profile profile, const mw_topology *t,
                 mw_coeftables *tab, const mw_coefblock *b, mw_coef_sink sink, void *opaque)
{
    if ((uint64_t)b->r0 + b->nvr > t->nv)
        return MW_ECORRUPT;
    return profile == MW_PROFILE_PAPER ? huff_read(data, size, tab, b, sink, opaque)
                                       : rc_read(data, size, t, tab, b, sink, opaque);
}
