#include "decode/threads.h"

#include <stdlib.h>
#include <string.h>

#include "common/packet.h"
#include "common/workers.h"
#include "decode/refs.h"
#include "decode/nodes.h"
#include "decode/segments.h"
#include "entropy/coefcode.h"

/* Packets queued at once: two a thread, enough to keep each busy while the
 * packets before are taken, and at most REF_SLOTS, so that a reference
 * stored by a queued packet is still held when the packet chained to it is
 * taken (a guess the taking checks anyway). */
#define MAX_JOBS REF_SLOTS
#define JOBS_PER_THREAD 2

typedef enum job_state { JOB_QUEUED, JOB_RUNNING, JOB_DONE } job_state;

/* A job's buffers, kept from one packet to the next that uses its slot:
 * allocating a node's worth of pages for every packet costs page faults. */
typedef struct job_bufs {
    uint8_t *data, *level, *nz;
    int32_t *ref, *ref_res, *q, *res;
    size_t data_cap, level_cap, nz_cap, ref_cap, ref_res_cap, q_cap, res_cap;
} job_bufs;

typedef struct job {
    struct mw_dec_pool *pool;
    job_bufs bufs;
    uint8_t *data;        /* a copy of the packet */
    size_t size;
    int ahead;            /* a worker decodes its nodes ahead */
    /* ahead only: */
    mw_packet_head p;     /* pointing into data */
    uint8_t *level;       /* per node */
    uint32_t last0;       /* k of its last level-0 node, MW_NO_NODE */
    size_t vals;          /* 3 * vtx_count */
    struct job *dep;      /* the job whose last level-0 node is its reference */
    int32_t *ref;         /* its reference (vals), or NULL when not chained: in
                             dep's values, or a copy of the one held */
    int32_t *ref_res;     /* that reference's residuals, or NULL */
    int32_t *q;           /* node_count * vals decoded values */
    uint8_t *nz;          /* per node: nonzero */
    int32_t *res;         /* its last level-0 node's residuals, or NULL */
    uint32_t done;        /* nodes decoded */
    int err;              /* what mw_coef_read answered */
    int valid;            /* decoded with the reference it names (not a failed dep) */
    /* under the pool's lock: */
    job_state state;
    int ref_ready;        /* its last level-0 node is decoded */
    unsigned readers;     /* jobs not taken yet whose reference is in its buffers
                             (the calling thread's, not under the lock) */
} job;

struct mw_dec_pool {
    mw_decoder *d;
    mw_dec_take_fn take;
    mw_workers w;
    job jobs[MAX_JOBS];
    uint64_t head, tail;  /* queued: [head, tail), job s at jobs[s % pl->max_jobs] */
    uint64_t run;         /* the next one a worker takes */
    job *current;         /* the one being taken */
    size_t job_bytes;     /* most bytes of values one job may hold */
    unsigned max_jobs;    /* queued at once */
};

/* ---- workers ---- */

static int job_sink(void *opaque, uint32_t k, const int32_t *q)
{
    job *j = opaque;
    int32_t *dst = j->q + (size_t)k * j->vals;
    if (q)
        memcpy(dst, q, j->vals * sizeof(*q));
    else
        memset(dst, 0, j->vals * sizeof(*dst));
    j->nz[k] = q != NULL;
    j->done = k + 1;
    if (k == j->last0) {
        pthread_mutex_lock(&j->pool->w.lock);
        j->ref_ready = 1;
        pthread_cond_broadcast(&j->pool->w.cond);
        pthread_mutex_unlock(&j->pool->w.lock);
    }
    return MW_OK;
}

/* Points at the reference in the job before it, once that has decoded it
 * (its slot is not reused before this job is taken). */
static int take_dep_ref(mw_dec_pool *pl, job *j)
{
    job *o = j->dep;
    pthread_mutex_lock(&pl->w.lock);
    while (!o->ref_ready && o->state != JOB_DONE)
        pthread_cond_wait(&pl->w.cond, &pl->w.lock);
    int ok = o->ref_ready;
    pthread_mutex_unlock(&pl->w.lock);
    if (ok) {
        j->ref = o->q + (size_t)o->last0 * o->vals + (size_t)(j->p.vtx_first - o->p.vtx_first) * 3;
        if (o->p.vtx_first == j->p.vtx_first && o->p.vtx_count == j->p.vtx_count)
            j->ref_res = o->res;
    }
    return ok;
}

static void job_decode(mw_dec_pool *pl, job *j, mw_coeftables *tab)
{
    const mw_decoder *d = pl->d;
    /* Without tables nothing is decoded ahead: the taking decodes it. */
    j->valid = tab && (!j->dep || take_dep_ref(pl, j));
    if (!j->valid)
        return;
    mw_coefblock blk = {.level = j->level, .count = j->p.node_count, .r0 = j->p.vtx_first,
                        .nvr = j->p.vtx_count, .version = d->h.version, .ref = j->ref,
                        .ref_res = j->ref_res, .last0_res = j->res};
    j->err = mw_coef_read(j->p.body, j->p.body_size, d->h.profile, &d->topo, tab, &blk, job_sink,
                          j);
}

/* Runs the next queued job; the lock is held on entry and on return. */
static void run_next(mw_dec_pool *pl, mw_coeftables *tab)
{
    job *j = &pl->jobs[pl->run++ % pl->max_jobs];
    j->state = JOB_RUNNING;
    pthread_mutex_unlock(&pl->w.lock);
    if (j->ahead)
        job_decode(pl, j, tab);
    pthread_mutex_lock(&pl->w.lock);
    j->state = JOB_DONE;
    pthread_cond_broadcast(&pl->w.cond);
}

static void *worker(void *arg)
{
    mw_dec_pool *pl = arg;
    /* Its own tables: coding writes their work memory. Without them (no
     * memory) its jobs are decoded when they are taken. */
    mw_coeftables *tab = NULL;
    if (mw_coeftables_build(&tab, &pl->d->topo) < 0)
        tab = NULL;
    pthread_mutex_lock(&pl->w.lock);
    while (mw_workers_wait(&pl->w, &pl->run, &pl->tail))
        run_next(pl, tab);
    pthread_mutex_unlock(&pl->w.lock);
    mw_coeftables_free(&tab);
    return NULL;
}

/* ---- planning a job (the calling thread) ---- */

/* *buf with room for n bytes, grown as needed; NULL when it cannot be. */
static void *room(void *pbuf, size_t *cap, size_t n)
{
    void **buf = pbuf;
    if (n > *cap) {
        void *nb = malloc(n);
        if (!nb)
            return NULL;
        free(*buf);
        *buf = nb;
        *cap = n;
    }
    return *buf;
}
#define ROOM(j, field, n) (j->field = room(&j->bufs.field, &j->bufs.field##_cap, \
                                           (n) * sizeof(*j->bufs.field)))

/* Empties a job's slot for the next packet; its buffers stay. */
static void job_clear(job *j)
{
    mw_dec_pool *pl = j->pool;
    job_bufs b = j->bufs;
    memset(j, 0, sizeof(*j));
    j->pool = pl;
    j->bufs = b;
}

static void job_free(job *j)
{
    free(j->bufs.data);
    free(j->bufs.level);
    free(j->bufs.nz);
    free(j->bufs.ref);
    free(j->bufs.ref_res);
    free(j->bufs.q);
    free(j->bufs.res);
    memset(&j->bufs, 0, sizeof(j->bufs));
}

/* The reference a chained packet will be taken with, as far as it can be
 * told now: the last level-0 node of the latest queued packet that has it
 * (dep), else the one held. 0 when neither covers its vertices. */
static int plan_ref(mw_dec_pool *pl, job *j, uint32_t want)
{
    mw_decoder *d = pl->d;
    uint32_t r0 = j->p.vtx_first, r1 = r0 + j->p.vtx_count;
    for (uint64_t s = pl->tail; s-- > pl->head;) {
        job *o = &pl->jobs[s % pl->max_jobs];
        if (!o->ahead || o->p.segment != j->p.segment || o->last0 == MW_NO_NODE ||
            o->p.node_first + o->last0 != want)
            continue;
        if (r0 < o->p.vtx_first || r1 > o->p.vtx_first + o->p.vtx_count)
            return 0;
        j->dep = o;
        return 1;
    }
    ref_slot *rs = mw_dec_ref_find(d, j->p.segment, want, r0, r1, 0);
    if (!rs || !ROOM(j, ref, j->vals))
        return 0;
    memcpy(j->ref, rs->q + (size_t)r0 * 3, j->vals * sizeof(*j->ref));
    if (rs->res_nvr && rs->res_r0 == r0 && rs->res_nvr == j->p.vtx_count) {
        if (!ROOM(j, ref_res, j->vals))
            return 0;
        memcpy(j->ref_res, rs->res + (size_t)r0 * 3, j->vals * sizeof(*j->ref_res));
    }
    return 1;
}

/* Whether a worker can decode the queued packet ahead, and what with. Any
 * doubt leaves it to be decoded when it is taken. */
static int plan_job(mw_dec_pool *pl, job *j)
{
    mw_decoder *d = pl->d;
    if (j->data[0] != MW_PACKET_NODES ||
        mw_packet_head_read(j->data, j->size, d->h.version, &j->p) < 0)
        return 0;
    uint32_t levels = j->p.levels ? j->p.levels : d->h.levels;
    if (levels > d->h.levels || (d->h.segment_frames && j->p.seg_frames > d->h.segment_frames))
        return 0;
    /* The decoder's own cache (this is its thread): the layout is used
     * only while planning, and the taking needs the same one. */
    const mw_layout *L = mw_dec_layout_get(d, j->p.seg_frames, levels);
    if (!L || (uint64_t)j->p.node_first + j->p.node_count > L->count ||
        (uint64_t)j->p.vtx_first + j->p.vtx_count > d->h.nv || !j->p.node_count)
        return 0;
    j->vals = (size_t)j->p.vtx_count * 3;
    if ((uint64_t)j->p.node_count * j->vals * sizeof(int32_t) > pl->job_bytes ||
        !ROOM(j, level, j->p.node_count))
        return 0;
    /* What the taking will ask of the reference (nodes.c). */
    uint32_t want;
    j->last0 = mw_dec_packet_nodes(d, L, &j->p, j->level, &want);
    if (j->p.flags & MW_NODES_CHAINED && (want == MW_NO_NODE || !plan_ref(pl, j, want)))
        return 0;
    return ROOM(j, nz, j->p.node_count) && ROOM(j, q, (size_t)j->p.node_count * j->vals) &&
           (j->last0 == MW_NO_NODE || ROOM(j, res, j->vals));
}

/* ---- taking, in order (the calling thread) ---- */

static void keep_error(mw_dec_pool *pl, int err)
{
    mw_decoder *d = pl->d;
    if (err < 0 && d->nerrs < MW_DEC_MAX_ERRORS)
        d->errs[d->nerrs++] = err;
}

/* Waiting for the packet to take, the calling thread decodes the next
 * queued one itself, with the decoder's own tables: it is one of the
 * threads. */
static void take_head(mw_dec_pool *pl)
{
    job *j = &pl->jobs[pl->head % pl->max_jobs];
    pthread_mutex_lock(&pl->w.lock);
    while (j->state != JOB_DONE) {
        if (pl->run < pl->tail)
            run_next(pl, pl->d->ctab);
        else
            pthread_cond_wait(&pl->w.cond, &pl->w.lock);
    }
    pthread_mutex_unlock(&pl->w.lock);
    pl->current = j;
    int err = pl->take(pl->d, j->data, j->size);
    pl->current = NULL;
    keep_error(pl, err);
    /* Its slot keeps what it decoded until it is reused: later jobs may
     * still be reading their reference there. */
    if (j->dep)
        j->dep->readers--;
    pl->head++;
}

static int head_ready(mw_dec_pool *pl)
{
    job *j = &pl->jobs[pl->head % pl->max_jobs];
    pthread_mutex_lock(&pl->w.lock);
    int ready = j->state == JOB_DONE;
    pthread_mutex_unlock(&pl->w.lock);
    return ready;
}

int mw_dec_report(mw_decoder *d)
{
    if (!d->nerrs)
        return MW_OK;
    int err = d->errs[0];
    memmove(d->errs, d->errs + 1, --d->nerrs * sizeof(*d->errs));
    return err;
}

void mw_dec_pool_drain(mw_dec_pool *pl)
{
    while (pl->head < pl->tail)
        take_head(pl);
}

int mw_dec_pool_send(mw_dec_pool *pl, const uint8_t *data, size_t size)
{
    while (pl->head < pl->tail && head_ready(pl))
        take_head(pl);
    /* The slot must be free, and no job queued may still read its buffers. */
    job *j = &pl->jobs[pl->tail % pl->max_jobs];
    while (pl->tail - pl->head == pl->max_jobs || j->readers)
        take_head(pl);
    job_clear(j);
    if (!ROOM(j, data, size)) {
        /* Not queued: taken now, in its turn. */
        mw_dec_pool_drain(pl);
        keep_error(pl, pl->take(pl->d, data, size));
        return mw_dec_report(pl->d);
    }
    memcpy(j->data, data, size);
    j->size = size;
    j->ahead = plan_job(pl, j);
    if (!j->ahead)
        j->dep = NULL;
    if (j->dep)
        j->dep->readers++; /* the calling thread's alone, as head and tail are */
    pthread_mutex_lock(&pl->w.lock);
    j->state = JOB_QUEUED;
    pl->tail++;
    pthread_cond_broadcast(&pl->w.cond);
    pthread_mutex_unlock(&pl->w.lock);
    return mw_dec_report(pl->d);
}

int mw_dec_coef_read(mw_decoder *d, const mw_packet_head *p, const mw_coefblock *b,
                     mw_coef_sink sink, void *opaque)
{
    job *j = d->pool ? d->pool->current : NULL;
    size_t n = (size_t)b->nvr * 3 * sizeof(int32_t);
    /* The worker's nodes stand only if it decoded this very packet as the
     * taking asks: same nodes and range, same reference and residuals. */
    int same = j && j->ahead && j->valid && p->body == j->p.body && b->count == j->p.node_count &&
               b->r0 == j->p.vtx_first && b->nvr == j->p.vtx_count && b->version == d->h.version &&
               !b->ref_guessed && memcmp(b->level, j->level, b->count) == 0 &&
               !b->ref == !j->ref && (!b->ref || memcmp(b->ref, j->ref, n) == 0) &&
               !b->ref_res == !j->ref_res && (!b->ref_res || memcmp(b->ref_res, j->ref_res, n) == 0) &&
               (!b->last0_res || j->res);
    if (!same)
        return mw_coef_read(p->body, p->body_size, d->h.profile, &d->topo, d->ctab, b, sink,
                            opaque);
    for (uint32_t k = 0; k < j->done; k++) {
        if (k == j->last0 && b->last0_res)
            memcpy(b->last0_res, j->res, n);
        int err = sink(opaque, k, j->nz[k] ? j->q + (size_t)k * j->vals : NULL);
        if (err < 0)
            return err;
    }
    return j->err;
}

/* ---- start, stop ---- */

void mw_dec_pool_stop(mw_dec_pool **ppl)
{
    if (!ppl || !*ppl)
        return;
    mw_dec_pool *pl = *ppl;
    mw_dec_pool_drain(pl);
    mw_workers_stop(&pl->w);
    for (unsigned i = 0; i < MAX_JOBS; i++)
        job_free(&pl->jobs[i]);
    free(pl);
    *ppl = NULL;
}

int mw_dec_pool_start(mw_dec_pool **out, mw_decoder *d, unsigned threads, mw_dec_take_fn take)
{
    *out = NULL;
    mw_dec_pool *pl = calloc(1, sizeof(*pl));
    if (!pl)
        return MW_ENOMEM;
    pl->d = d;
    pl->take = take;
    for (unsigned i = 0; i < MAX_JOBS; i++)
        pl->jobs[i].pool = pl;
    /* The values queued stay within a quarter of the caller's bound. */
    pl->job_bytes = (size_t)(d->s.max_memory / 4 / MAX_JOBS);
    pl->max_jobs = (threads + 1) * JOBS_PER_THREAD < MAX_JOBS ? (threads + 1) * JOBS_PER_THREAD
                                                              : MAX_JOBS;
    if (mw_workers_start(&pl->w, threads, worker, pl) < 0) {
        free(pl);
        return MW_ENOMEM;
    }
    *out = pl;
    return MW_OK;
}
