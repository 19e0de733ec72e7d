/*
 * A group of worker threads with the lock and condition they share: what
 * the encoder's and the decoder's pools (encode/threads.c,
 * decode/threads.c) have in common.
 */
#ifndef MW_WORKERS_H
#define MW_WORKERS_H

#include <pthread.h>
#include <stdint.h>

typedef struct mw_workers {
    pthread_mutex_t lock;
    pthread_cond_t cond;  /* any change the threads wait for: one is enough for a few */
    pthread_t *tid;
    unsigned n;           /* started */
    int quit;             /* under lock: the workers return */
} mw_workers;

/* Starts up to threads workers running fn(arg); fewer when the system
 * refuses more (the caller's thread then does their work). MW_OK, or
 * MW_ENOMEM with nothing to stop, also when not one would start. */
int mw_workers_start(mw_workers *w, unsigned threads, void *(*fn)(void *), void *arg);
/* With the lock held: waits until a job is queued (*run < *tail, both
 * counting the jobs of the caller's queue) or quit. 1 for a job, 0 to quit. */
int mw_workers_wait(mw_workers *w, const uint64_t *run, const uint64_t *tail);
/* Sets quit, wakes the workers and joins them; frees w's resources. */
void mw_workers_stop(mw_workers *w);

#endif
