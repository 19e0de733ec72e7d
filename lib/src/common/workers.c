#include "common/workers.h"

#include <stdlib.h>

#include "meshwave/meshwave.h"

int mw_workers_start(mw_workers *w, unsigned threads, void *(*fn)(void *), void *arg)
{
    w->n = 0;
    w->quit = 0;
    if (!(w->tid = malloc((threads ? threads : 1) * sizeof(*w->tid))))
        return MW_ENOMEM;
    if (pthread_mutex_init(&w->lock, NULL) != 0) {
        free(w->tid);
        return MW_ENOMEM;
    }
    if (pthread_cond_init(&w->cond, NULL) != 0) {
        pthread_mutex_destroy(&w->lock);
        free(w->tid);
        return MW_ENOMEM;
    }
    while (w->n < threads && pthread_create(&w->tid[w->n], NULL, fn, arg) == 0)
        w->n++;
    if (threads && !w->n) {
        /* Not one: the caller does without. */
        pthread_cond_destroy(&w->cond);
        pthread_mutex_destroy(&w->lock);
        free(w->tid);
        return MW_ENOMEM;
    }
    return MW_OK;
}

int mw_workers_wait(mw_workers *w, const uint64_t *run, const uint64_t *tail)
{
    while (!w->quit && *run == *tail)
        pthread_cond_wait(&w->cond, &w->lock);
    return !w->quit;
}

void mw_workers_stop(mw_workers *w)
{
    pthread_mutex_lock(&w->lock);
    w->quit = 1;
    pthread_cond_broadcast(&w->cond);
    pthread_mutex_unlock(&w->lock);
    for (unsigned i = 0; i < w->n; i++)
        pthread_join(w->tid[i], NULL);
    pthread_cond_destroy(&w->cond);
    pthread_mutex_destroy(&w->lock);
    free(w->tid);
    w->tid = NULL;
    w->n = 0;
}
