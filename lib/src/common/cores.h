/*
 * The thread count of a threads setting: 0 means one per online core, as
 * in vp8enc and dav1d.
 */
#ifndef MW_CORES_H
#define MW_CORES_H

#include <stdint.h>
#include <unistd.h>

#include "meshwave/meshwave.h"

static inline unsigned mw_threads_resolve(uint32_t threads)
{
    if (threads) /* within MW_THREADS_MAX: both settings checks see to it */
        return threads;
    long n = sysconf(_SC_NPROCESSORS_ONLN);
    return n < 1 ? 1 : n > MW_THREADS_MAX ? MW_THREADS_MAX : (unsigned)n;
}

#endif
