/*
 * The planner: how a run of buffered frames is coded. Each segment's
 * levels, and whether it is cut where its motion comes to rest, are chosen
 * by coding miniatures of it (segment.c) and comparing their bytes and how
 * early they stream.
 */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "common/bigbuf.h"
#include "common/bitio.h"
#include "common/packet.h"
#include "entropy/keyframe.h"
#include "encode/encoder_internal.h"

/*
 * Levels per segment. Deep transforms suit motion that is smooth over long
 * spans (a travelling wave); captured motion, whose detail is short-lived,
 * codes smaller with 1 or 2, and every node spanning fewer frames lets
 * frames complete sooner (doc/codec.md has the figures and how to measure
 * them). Rather than guess from the signal, the encoder measures: a
 * miniature of
 * the segment (every vertex of a small mesh, else ALLOC_PATCHES runs of the
 * traversal, the triangles among them) is encoded at each candidate with
 * the same settings (but the time order and the quickest quantiser) and
 * absolute error, and the smallest wins; within LEVELS_TIE of it, the
 * fewest levels.
 */
#define LEVELS_TIE 0.005

/* What the planner looks at: the stream's settings and mesh, and the
 * frames it buffered. */
typedef struct planner {
    const mw_encoder_settings *s;
    const mw_topology *topo;
    const float *frames;  /* n rows of 3 V, traversal order */
    size_t nch;
    double target;        /* the setting's RMS vertex error (--rmse mode) */
    int measure;          /* levels and cuts are measured, not the setting's */
} planner;

typedef struct miniature {
    uint32_t m, nt;
    uint32_t *pos;       /* m traversal positions of the full mesh */
    uint32_t *tris;      /* nt triangles over 0 .. m - 1 */
    mw_topology topo;    /* the miniature's own mesh, traversal and tables */
    mw_coeftables *ctab;
    mw_bytes topology;   /* its coded triangles, as its header would carry them */
    float *rows;         /* frames of the segment being measured, then its nodes */
    size_t nrows;
    float *key;          /* 3m: the key as its decoder would have it */
} miniature;

/* What a viewer receives of a miniature's stream, in time order: after each
 * packet, the bytes so far (not the header's topology, which the cut does
 * not change and a second part does not repeat) and the frames then
 * complete. */
typedef struct mini_schedule {
    size_t n, cap;
    int64_t *end;
    uint64_t *complete;
} mini_schedule;

static void schedule_free(mini_schedule *sc)
{
    free(sc->end);
    free(sc->complete);
    memset(sc, 0, sizeof(*sc));
}

static int schedule_add(mini_schedule *sc, int64_t end, uint64_t complete)
{
    if (sc->n == sc->cap) {
        size_t cap = sc->cap ? 2 * sc->cap : 64;
        int64_t *ne = realloc(sc->end, cap * sizeof(*ne));
        if (ne)
            sc->end = ne;
        uint64_t *nc = realloc(sc->complete, cap * sizeof(*nc));
        if (nc)
            sc->complete = nc;
        if (!ne || !nc)
            return MW_ENOMEM;
        sc->cap = cap;
    }
    sc->end[sc->n] = end;
    sc->complete[sc->n] = complete;
    sc->n++;
    return MW_OK;
}

static void miniature_free(miniature *mi)
{
    free(mi->pos);
    free(mi->tris);
    mw_coeftables_free(&mi->ctab);
    mw_topology_free(&mi->topo);
    mw_bytes_free(&mi->topology);
    free(mi->rows);
    free(mi->key);
    memset(mi, 0, sizeof(*mi));
}

static int miniature_build(const planner *pl, miniature *mi)
{
    const uint32_t nv = pl->topo->nv;
    uint32_t patches = nv <= ALLOC_VERTICES ? 1 : ALLOC_PATCHES;
    uint32_t run = nv <= ALLOC_VERTICES ? nv : ALLOC_VERTICES / ALLOC_PATCHES;
    memset(mi, 0, sizeof(*mi));
    mw_bytes_init(&mi->topology);
    uint32_t *sub = malloc((size_t)nv * sizeof(*sub)); /* position -> index, or none */
    mi->pos = malloc((size_t)run * patches * sizeof(*mi->pos));
    mi->tris = malloc(((size_t)pl->topo->nt * 3 + 1) * sizeof(*mi->tris));
    mi->key = malloc((size_t)run * patches * 3 * sizeof(*mi->key));
    if (!sub || !mi->pos || !mi->tris || !mi->key) {
        free(sub);
        miniature_free(mi);
        return MW_ENOMEM;
    }
    for (uint32_t p = 0; p < nv; p++)
        sub[p] = UINT32_MAX;
    for (uint32_t j = 0; j < patches; j++) {
        uint32_t r0 = (uint32_t)((uint64_t)(nv - run) * j / (patches > 1 ? patches - 1 : 1));
        for (uint32_t k = 0; k < run; k++)
            if (sub[r0 + k] == UINT32_MAX) {
                sub[r0 + k] = mi->m;
                mi->pos[mi->m++] = r0 + k;
            }
    }
    for (uint32_t t = 0; t < pl->topo->nt; t++) {
        uint32_t a = sub[pl->topo->rank[pl->topo->tris[3 * (size_t)t]]];
        uint32_t b = sub[pl->topo->rank[pl->topo->tris[3 * (size_t)t + 1]]];
        uint32_t c = sub[pl->topo->rank[pl->topo->tris[3 * (size_t)t + 2]]];
        if (a != UINT32_MAX && b != UINT32_MAX && c != UINT32_MAX) {
            mi->tris[3 * (size_t)mi->nt] = a;
            mi->tris[3 * (size_t)mi->nt + 1] = b;
            mi->tris[3 * (size_t)mi->nt + 2] = c;
            mi->nt++;
        }
    }
    free(sub);
    int err = mw_topology_build(&mi->topo, mi->m, mi->tris, mi->nt);
    if (err >= 0)
        err = mw_coeftables_build(&mi->ctab, &mi->topo);
    if (err >= 0 && (mw_topology_write(&mi->topology, mi->m, mi->tris, mi->nt) < 0 ||
                     mi->topology.error))
        err = MW_ENOMEM;
    if (err < 0) {
        miniature_free(mi);
        return err;
    }
    return MW_OK;
}

/* Counts what a miniature's stream sends, and when frames complete. */
typedef struct mini_count {
    int64_t bytes;         /* so far, the header's topology included */
    int64_t topo_bytes;    /* the header's topology */
    mini_schedule *sched;  /* or NULL */
} mini_count;

static int mini_count_add(mini_count *c, size_t size, uint64_t complete)
{
    c->bytes += (int64_t)size;
    return c->sched ? schedule_add(c->sched, c->bytes - c->topo_bytes, complete) : MW_OK;
}

static int mini_count_packet(void *ctx, mw_bytes *b, const mw_packet *meta)
{
    int err = mini_count_add(ctx, b->size, meta->frames_complete);
    mw_bytes_free(b);
    return err;
}

/* Bytes of the miniature of buffered frames [f0, f0 + n) coded with levels
 * at rmse (relative to the miniature's own box; relative_target), not
 * counting the header's topology, and its schedule into sched unless NULL;
 * -1 when it cannot say. It is coded as a stream of its own would be
 * (header, one segment, END), with the quickest quantiser and one step
 * throughout unless along_time: the depths differ by more than the steps
 * change, but how early the stream is heavy depends on the steps along
 * time. */
static int64_t miniature_bytes(const planner *pl, miniature *mi, uint32_t f0, uint32_t n,
                               double rmse, uint32_t levels, int along_time,
                               mini_schedule *sched)
{
    mw_encoder_settings ms = *pl->s;
    ms.levels = levels;
    ms.segment_frames = 0;
    ms.total_frames = n;
    ms.rmse = rmse;
    ms.order = MW_ORDER_TIME; /* every order then picks alike, and so quantises alike */
    ms.effort = 0;
    ms.uniform_steps = along_time ? pl->s->uniform_steps : 1;
    if (mi->nrows < n) {
        float *r = mw_bigbuf_realloc(mi->rows, (size_t)n * mi->m * 3 * sizeof(float));
        if (!r)
            return -1;
        mi->rows = r;
        mi->nrows = n;
    }
    /* Its frames in its own traversal order, and their box: that of the
     * first frame when the header is written, as a stream's would be. */
    float bmin[3] = {INFINITY, INFINITY, INFINITY}, bmax[3] = {-INFINITY, -INFINITY, -INFINITY};
    double first_diag = 0;
    for (uint32_t f = 0; f < n; f++) {
        const float *src = pl->frames + (size_t)(f0 + f) * pl->nch;
        float *row = mi->rows + (size_t)f * mi->m * 3;
        for (uint32_t r = 0; r < mi->m; r++) {
            const float *p = src + 3 * (size_t)mi->pos[mi->topo.order[r]];
            for (int a = 0; a < 3; a++) {
                row[3 * (size_t)r + a] = p[a];
                if (p[a] < bmin[a]) bmin[a] = p[a];
                if (p[a] > bmax[a]) bmax[a] = p[a];
            }
        }
        if (f == 0)
            first_diag = mw_enc_box_diag(bmin, bmax);
    }
    double diag = mw_enc_box_diag(bmin, bmax);
    mini_count count = {0, (int64_t)mi->topology.size, sched};
    mw_bytes b;
    mw_bytes_init(&b);
    int err = mw_enc_header_write(&b, &ms, &mi->topo, mi->ctab, &mi->topology, mi->rows,
                                  first_diag, mi->key);
    if (err >= 0)
        err = mini_count_add(&count, b.size, 0);
    mw_bytes_free(&b);
    mw_segenc sc;
    mw_segenc_init(&sc, &ms, &mi->topo, mi->ctab);
    mw_segment seg = {.index = 0, .start = 0, .frames = n, .levels = levels,
                      .target = ms.rmse * diag, .diag = diag, .code_key = 0};
    if (err >= 0)
        err = mw_segenc_encode(&sc, &seg, &mi->rows, &mi->nrows, mi->key, mini_count_packet, &count);
    mw_segenc_free(&sc);
    if (err >= 0) {
        mw_end_write(&b, n);
        err = b.error ? MW_ENOMEM : mini_count_add(&count, b.size, n);
        mw_bytes_free(&b);
    }
    return err >= 0 ? count.bytes - count.topo_bytes : -1;
}

/* The diagonal of the miniature's own box over frames [f0, f0 + n). */
static double miniature_diag(const planner *pl, const miniature *mi, uint32_t f0, uint32_t n)
{
    float lo[3] = {INFINITY, INFINITY, INFINITY}, hi[3] = {-INFINITY, -INFINITY, -INFINITY};
    for (uint32_t f = f0; f < f0 + n; f++)
        for (uint32_t j = 0; j < mi->m; j++)
            for (int a = 0; a < 3; a++) {
                float v = pl->frames[(size_t)f * pl->nch + 3 * (size_t)mi->pos[j] + a];
                lo[a] = v < lo[a] ? v : lo[a];
                hi[a] = v > hi[a] ? v : hi[a];
            }
    double d2 = 0;
    for (int a = 0; a < 3; a++)
        d2 += (double)(hi[a] - lo[a]) * (hi[a] - lo[a]);
    return sqrt(d2);
}

/* The miniature's target at an RMS vertex error of abs_err, relative to
 * the diagonal of its box (miniature_diag); 0 when nothing moves or has
 * extent, and there is nothing to compare. */
static double relative_target(double abs_err, double diag)
{
    return diag > 0 && abs_err / diag < 0.5 ? abs_err / diag : 0.0;
}

/* The fewest bytes of frames [f0, f0 + n) at the relative target rel
 * (relative_target) over the levels the setting allows, into *bytes, with
 * those levels into *levels (0 when the miniature cannot say) and their
 * schedule into sched unless NULL. */
static void miniature_best(const planner *pl, miniature *mi, uint32_t f0, uint32_t n,
                           double rel, int along_time, int64_t *bytes, uint32_t *levels,
                           mini_schedule *sched)
{
    int64_t b[MW_MAX_LEVELS + 1], best = -1;
    mini_schedule sc[MW_MAX_LEVELS + 1];
    memset(sc, 0, sizeof(sc));
    *levels = 0;
    *bytes = -1;
    if (rel <= 0)
        return;
    uint32_t l;
    for (l = 1; l <= pl->s->levels; l++) {
        b[l] = miniature_bytes(pl, mi, f0, n, rel, l, along_time, sched ? &sc[l] : NULL);
        if (b[l] < 0)
            break;
        if (best < 0 || b[l] < best)
            best = b[l];
    }
    for (uint32_t k = 1; l > pl->s->levels && k <= pl->s->levels; k++)
        if ((double)b[k] <= (double)best * (1 + LEVELS_TIE)) {
            *levels = k;
            *bytes = b[k];
            if (sched) {
                *sched = sc[k];
                memset(&sc[k], 0, sizeof(sc[k]));
            }
            break;
        }
    for (uint32_t k = 1; k <= pl->s->levels; k++)
        schedule_free(&sc[k]);
}

/* The levels of the n buffered frames coded whole, measured on the
 * miniature (the setting's when not measured, or when it cannot say). */
static int choose_levels(const planner *pl, uint32_t n, uint32_t *levels)
{
    *levels = pl->s->levels;
    if (!pl->measure || n < 8 || pl->s->levels < 2)
        return MW_OK;
    miniature mi;
    int err = miniature_build(pl, &mi);
    if (err < 0)
        return err;
    int64_t bytes;
    uint32_t best;
    double rel = relative_target(pl->target, miniature_diag(pl, &mi, 0, n));
    miniature_best(pl, &mi, 0, n, rel, 0, &bytes, &best, NULL);
    if (best)
        *levels = best;
    miniature_free(&mi);
    return MW_OK;
}

/*
 * Segments of the encoder's choosing. Motion that comes to rest (a cloth
 * that falls and settles, a character that stops) codes smaller as two
 * segments: the busy start alone, at a coarser error and its own levels,
 * and the calm rest, at a finer one, which is cheap there (doc/codec.md
 * measures it on the cloth). A cut is considered at the
 * first of CUT_MIN, 2 CUT_MIN, 4 CUT_MIN ... frames where the rest of the
 * segment moves, on average per frame, at most 1/CUT_CALM of what its
 * start does, and at twice that; each is measured on the miniature with
 * the squared error shared as in cut_shares, and is a candidate if it
 * promises CUT_GAIN. The total squared error stays the segment's: the
 * overall error is what the setting asks.
 *
 * Which candidate, or the whole, is then a matter of streaming as well as
 * of size: the first frames of a segment wait for nodes that reach well
 * past them, so where a cut falls decides how early the stream is heavy.
 * Of the choices within CUT_STREAM_BAND of the smallest, the one whose
 * miniature plays in time order at the lowest rate without a wait, after
 * STREAM_STARTUP seconds of buffering, wins: the smallest and the easiest
 * to stream are not always the same cut (doc/codec.md).
 */
#define CUT_CALM 16
#define CUT_GAIN 0.03
#define CUT_MIN 16
#define CUT_STREAM_BAND 0.05
#define STREAM_STARTUP 1.0
static const double cut_shares[] = {0.3, 0.5, 0.7};
#define NSHARES (sizeof(cut_shares) / sizeof(cut_shares[0]))

/* The lowest rate, in bytes a second, at which a viewer receiving part a
 * and then part b (frames from offset on; NULL: none) plays them at fps,
 * starting STREAM_STARTUP seconds after the first byte, without a wait:
 * frame k is due at STREAM_STARTUP + k / fps. */
static double stall_free_rate(const mini_schedule *a, const mini_schedule *b, uint32_t offset,
                              double fps)
{
    double worst = 0;
    uint64_t done = 0; /* frames complete so far */
    for (int part = 0; part < 2; part++) {
        const mini_schedule *sc = part ? b : a;
        if (!sc || !sc->n)
            continue;
        int64_t base = part && a->n ? a->end[a->n - 1] : 0;
        uint64_t first = part ? offset : 0;
        for (size_t i = 0; i < sc->n; i++) {
            uint64_t c = first + sc->complete[i];
            if (c <= done)
                continue;
            /* frames done .. c - 1 complete here; the first of them is due first */
            double r = (double)(base + sc->end[i]) / (STREAM_STARTUP + (double)done / fps);
            worst = r > worst ? r : worst;
            done = c;
        }
    }
    return worst;
}

typedef struct cut_choice {
    int64_t bytes;     /* the miniature's */
    double rate;       /* its stall-free rate */
    uint32_t cut;      /* 0: the whole */
    double scale_a, scale_b;
    uint32_t levels[2];
} cut_choice;

/* Cuts the n buffered frames in two where that pays (plan: one part of
 * them on entry); otherwise the whole's levels when measured, else 0. */
static int choose_cut(const planner *pl, uint32_t n, mw_plan *plan)
{
    if (!pl->measure || n < 4 * CUT_MIN)
        return MW_OK;
    miniature mi;
    int err = miniature_build(pl, &mi);
    if (err < 0)
        return err;
    /* The motion of each frame: squared displacement from the one before. */
    double *energy = calloc(n, sizeof(*energy));
    if (!energy) {
        miniature_free(&mi);
        return MW_ENOMEM;
    }
    for (uint32_t f = 1; f < n; f++) {
        const float *a = pl->frames + (size_t)(f - 1) * pl->nch, *b = pl->frames + (size_t)f * pl->nch;
        for (uint32_t j = 0; j < mi.m; j++)
            for (int k = 0; k < 3; k++) {
                double d = (double)b[3 * (size_t)mi.pos[j] + k] - a[3 * (size_t)mi.pos[j] + k];
                energy[f] += d * d;
            }
    }
    uint32_t c = 0;
    for (uint32_t cand = CUT_MIN; cand <= n / 2 && !c; cand *= 2) {
        double before = 0, after = 0;
        for (uint32_t f = 1; f < cand; f++)
            before += energy[f];
        for (uint32_t f = cand; f < n; f++)
            after += energy[f];
        if (after / (n - cand) * CUT_CALM <= before / (cand - 1))
            c = cand;
    }
    free(energy);
    if (!c) {
        miniature_free(&mi);
        return MW_OK;
    }
    double want = pl->target, fps = (double)pl->s->fps_num / pl->s->fps_den;
    cut_choice opt[1 + 2 * NSHARES];
    size_t nopt = 0;
    mini_schedule sw = {0};
    int64_t whole;
    uint32_t lw;
    miniature_best(pl, &mi, 0, n, relative_target(want, miniature_diag(pl, &mi, 0, n)), 1, &whole,
                   &lw, &sw);
    plan->part[0].levels = lw; /* measured: no need to measure again */
    if (whole > 0)
        opt[nopt++] = (cut_choice){whole, stall_free_rate(&sw, NULL, 0, fps), 0, 1.0, 1.0, {lw, 0}};
    schedule_free(&sw);
    for (uint32_t cand = c; nopt && cand <= 2 * c && cand <= n / 2; cand *= 2) {
        /* Each part's levels are measured at the middle share, and kept at
         * the others: the error moves them less than the frames do. */
        uint32_t la = 0, lb = 0;
        double da = miniature_diag(pl, &mi, 0, cand), db = miniature_diag(pl, &mi, cand, n - cand);
        for (size_t k = 0; k < NSHARES; k++) {
            size_t i = (k + NSHARES / 2) % NSHARES; /* the middle share first */
            double sa = sqrt(cut_shares[i] * n / cand), sb = sqrt((1 - cut_shares[i]) * n / (n - cand));
            double ra = relative_target(want * sa, da), rb = relative_target(want * sb, db);
            mini_schedule pa = {0}, pb = {0};
            int64_t ba = -1, bb = -1;
            if (k == 0) {
                miniature_best(pl, &mi, 0, cand, ra, 1, &ba, &la, &pa);
                miniature_best(pl, &mi, cand, n - cand, rb, 1, &bb, &lb, &pb);
            } else if (la && lb && ra > 0 && rb > 0) {
                ba = miniature_bytes(pl, &mi, 0, cand, ra, la, 1, &pa);
                bb = miniature_bytes(pl, &mi, cand, n - cand, rb, lb, 1, &pb);
            }
            if (la && lb && ba >= 0 && bb >= 0 && (double)(ba + bb) < (double)whole * (1 - CUT_GAIN))
                opt[nopt++] = (cut_choice){ba + bb, stall_free_rate(&pa, &pb, cand, fps), cand,
                                           sa, sb, {la, lb}};
            schedule_free(&pa);
            schedule_free(&pb);
        }
    }
    miniature_free(&mi);
    if (nopt < 2)
        return MW_OK;
    int64_t smallest = opt[0].bytes;
    for (size_t i = 1; i < nopt; i++)
        smallest = opt[i].bytes < smallest ? opt[i].bytes : smallest;
    const cut_choice *pick = NULL;
    for (size_t i = 0; i < nopt; i++) {
        const cut_choice *o = &opt[i];
        if ((double)o->bytes > (double)smallest * (1 + CUT_STREAM_BAND))
            continue;
        if (!pick || o->rate < pick->rate || (o->rate == pick->rate && o->bytes < pick->bytes))
            pick = o;
    }
    if (pick->cut) {
        plan->parts = 2;
        plan->part[0] = (mw_part_plan){pick->cut, pick->levels[0], pick->scale_a};
        plan->part[1] = (mw_part_plan){n - pick->cut, pick->levels[1], pick->scale_b};
    }
    return MW_OK;
}

int mw_enc_plan(const mw_encoder_settings *s, const mw_topology *t, const float *frames,
                uint32_t n, double diag, int measure, mw_plan *plan)
{
    planner pl = {s, t, frames, (size_t)t->nv * 3, s->rmse * diag, measure};
    plan->parts = 1;
    plan->part[0] = (mw_part_plan){n, 0, 1.0};
    plan->part[1] = (mw_part_plan){0, 0, 1.0};
    int err = choose_cut(&pl, n, plan);
    if (err < 0 || plan->parts == 2 || plan->part[0].levels)
        return err;
    return choose_levels(&pl, n, &plan->part[0].levels);
}
