/*
 * Batches of frames coded side by side (mw_encoder_settings.threads > 1).
 * A batch is planned on its own; its first segment's number is the one
 * after the batch before it, known once that one is planned; then it is
 * coded with the segment coder of the thread that took it. Packets are
 * kept with their batch and handed out in stream order, so the stream is
 * the one the calling thread alone would write.
 */
#include <stdlib.h>
#include <string.h>

#include "common/workers.h"
#include "encode/encoder_internal.h"

typedef enum ejob_state { EJOB_QUEUED, EJOB_RUNNING, EJOB_DONE } ejob_state;

typedef struct ejob {
    mw_enc_batch b;
    int err;
    mw_bytes *pk;         /* its packets, in order */
    mw_packet *meta;
    size_t npk, cap;
    /* under the pool's lock: */
    ejob_state state;
    int planned;
    int index_known;      /* b.index is set */
} ejob;

struct mw_enc_pool {
    const mw_encoder_settings *s;
    const mw_topology *t;
    int measure;
    mw_segenc *sc;        /* the calling thread's */
    mw_workers w;
    ejob *jobs;
    unsigned max_jobs;
    uint64_t head, tail, run;
};

static int keep_packet(void *ctx, mw_bytes *b, const mw_packet *meta)
{
    ejob *j = ctx;
    if (j->npk == j->cap) {
        size_t cap = j->cap ? j->cap * 2 : 32;
        mw_bytes *pk = realloc(j->pk, cap * sizeof(*pk));
        if (pk)
            j->pk = pk;
        mw_packet *m = pk ? realloc(j->meta, cap * sizeof(*m)) : NULL;
        if (m)
            j->meta = m;
        if (!pk || !m) {
            mw_bytes_free(b);
            return MW_ENOMEM;
        }
        j->cap = cap;
    }
    j->pk[j->npk] = *b;
    j->meta[j->npk++] = *meta;
    return MW_OK;
}

/* Under the lock: numbers the batches whose predecessor is planned. */
static void number(mw_enc_pool *pl)
{
    for (uint64_t s = pl->head + 1; s < pl->tail; s++) {
        ejob *prev = &pl->jobs[(s - 1) % pl->max_jobs], *j = &pl->jobs[s % pl->max_jobs];
        if (!j->index_known && prev->index_known && prev->planned) {
            j->b.index = prev->b.index + prev->b.plan.parts;
            j->index_known = 1;
        }
    }
}

/* The head batch is collected: under the lock, as the workers' number()
 * reads head. */
static void advance_head(mw_enc_pool *pl)
{
    pthread_mutex_lock(&pl->w.lock);
    pl->head++;
    pthread_mutex_unlock(&pl->w.lock);
}

/* Plans and codes one batch; the lock is held on entry and on return. */
static void run_job(mw_enc_pool *pl, ejob *j, mw_segenc *sc)
{
    j->state = EJOB_RUNNING;
    pthread_mutex_unlock(&pl->w.lock);
    j->err = sc ? mw_enc_batch_plan(pl->s, pl->t, pl->measure, &j->b) : MW_ENOMEM;
    pthread_mutex_lock(&pl->w.lock);
    /* A batch that failed still numbers the ones after it (its error stops
     * the encoder when it is collected). */
    if (j->err < 0)
        j->b.plan.parts = 1;
    j->planned = 1;
    number(pl);
    pthread_cond_broadcast(&pl->w.cond);
    while (!j->index_known)
        pthread_cond_wait(&pl->w.cond, &pl->w.lock);
    pthread_mutex_unlock(&pl->w.lock);
    if (j->err >= 0)
        j->err = mw_enc_batch_code(pl->s, sc, &j->b, keep_packet, j);
    pthread_mutex_lock(&pl->w.lock);
    j->state = EJOB_DONE;
    pthread_cond_broadcast(&pl->w.cond);
}

static void *worker(void *arg)
{
    mw_enc_pool *pl = arg;
    /* Its own tables and coder: coding writes their work memory. Without
     * them its batches fail with MW_ENOMEM. */
    mw_coeftables *tab = NULL;
    mw_segenc sc, *psc = NULL;
    if (mw_coeftables_build(&tab, pl->t) >= 0 && mw_segenc_init(&sc, pl->s, pl->t, tab) >= 0)
        psc = &sc;
    pthread_mutex_lock(&pl->w.lock);
    while (mw_workers_wait(&pl->w, &pl->run, &pl->tail))
        run_job(pl, &pl->jobs[pl->run++ % pl->max_jobs], psc);
    pthread_mutex_unlock(&pl->w.lock);
    if (psc)
        mw_segenc_free(psc);
    mw_coeftables_free(&tab);
    return NULL;
}

/* Waits until the head batch is coded, coding the next queued one
 * meanwhile. */
static void wait_head(mw_enc_pool *pl)
{
    ejob *j = &pl->jobs[pl->head % pl->max_jobs];
    pthread_mutex_lock(&pl->w.lock);
    while (j->state != EJOB_DONE) {
        if (pl->run < pl->tail)
            run_job(pl, &pl->jobs[pl->run++ % pl->max_jobs], pl->sc);
        else
            pthread_cond_wait(&pl->w.cond, &pl->w.lock);
    }
    pthread_mutex_unlock(&pl->w.lock);
}

static void job_release(ejob *j, size_t from)
{
    for (size_t i = from; i < j->npk; i++)
        mw_bytes_free(&j->pk[i]);
    free(j->pk);
    free(j->meta);
    free(j->b.buf);
    free(j->b.key);
    memset(j, 0, sizeof(*j));
}

int mw_enc_pool_collect(mw_enc_pool *pl, unsigned keep, mw_packet_sink sink, void *sink_ctx,
                        uint32_t *next_index)
{
    int err = MW_OK;
    while (pl->head < pl->tail) {
        ejob *j = &pl->jobs[pl->head % pl->max_jobs];
        if (pl->tail - pl->head > keep) {
            wait_head(pl);
        } else {
            pthread_mutex_lock(&pl->w.lock);
            int done = j->state == EJOB_DONE;
            pthread_mutex_unlock(&pl->w.lock);
            if (!done)
                break;
        }
        size_t i = 0;
        if (j->err < 0 && err >= 0)
            err = j->err;
        for (; err >= 0 && i < j->npk; i++)
            err = sink(sink_ctx, &j->pk[i], &j->meta[i]); /* takes the buffer */
        *next_index = j->b.index + j->b.plan.parts;
        job_release(j, i);
        advance_head(pl);
    }
    return err;
}

unsigned mw_enc_pool_room(const mw_enc_pool *pl)
{
    return pl->max_jobs - 1;
}

void mw_enc_pool_submit(mw_enc_pool *pl, const mw_enc_batch *b, uint32_t index)
{
    ejob *j = &pl->jobs[pl->tail % pl->max_jobs];
    j->b = *b;
    pthread_mutex_lock(&pl->w.lock);
    j->state = EJOB_QUEUED;
    if (pl->head == pl->tail) {
        j->b.index = index;
        j->index_known = 1;
    }
    pl->tail++;
    number(pl);
    pthread_cond_broadcast(&pl->w.cond);
    pthread_mutex_unlock(&pl->w.lock);
}

void mw_enc_pool_stop(mw_enc_pool **ppl)
{
    if (!ppl || !*ppl)
        return;
    mw_enc_pool *pl = *ppl;
    /* The batches no thread has taken are dropped (nothing will collect
     * them); those being coded finish. */
    pthread_mutex_lock(&pl->w.lock);
    while (pl->run < pl->tail)
        pl->jobs[pl->run++ % pl->max_jobs].state = EJOB_DONE;
    pthread_mutex_unlock(&pl->w.lock);
    while (pl->head < pl->tail) {
        wait_head(pl);
        job_release(&pl->jobs[pl->head % pl->max_jobs], 0);
        advance_head(pl);
    }
    mw_workers_stop(&pl->w);
    free(pl->jobs);
    free(pl);
    *ppl = NULL;
}

int mw_enc_pool_start(mw_enc_pool **out, const mw_encoder_settings *s, const mw_topology *t,
                      int measure, mw_segenc *sc, unsigned threads)
{
    *out = NULL;
    mw_enc_pool *pl = calloc(1, sizeof(*pl));
    if (!pl)
        return MW_ENOMEM;
    pl->s = s;
    pl->t = t;
    pl->measure = measure;
    pl->sc = sc;
    pl->max_jobs = threads + 1; /* one a thread: each holds a segment's frames */
    pl->jobs = calloc(pl->max_jobs, sizeof(*pl->jobs));
    if (!pl->jobs || mw_workers_start(&pl->w, threads, worker, pl) < 0) {
        free(pl->jobs);
        free(pl);
        return MW_ENOMEM;
    }
    *out = pl;
    return MW_OK;
}
