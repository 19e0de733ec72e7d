/*
 * Packets decoded ahead by worker threads (mw_decoder_settings.threads > 1).
 *
 * Every packet after the header goes into a queue in the order it was
 * sent, and is taken from there in that order by the calling thread, with
 * the same code as without threads, so that the decoder's state after each
 * packet is exactly what it would be. Meanwhile the workers decode the
 * coefficients of the queued NODES packets ahead (the entropy decoding is
 * most of the time), each with its own mw_coeftables, into buffers of their
 * own: a chained packet takes its reference from the job of the packet
 * before it as soon as that one has decoded the node. When a packet is
 * taken, mw_dec_coef_read hands the decoded nodes over instead of decoding
 * them, but only if the worker decoded with exactly what the taking asks
 * for (the same nodes, range and reference); otherwise it decodes then.
 */
#ifndef MW_DEC_THREADS_H
#define MW_DEC_THREADS_H

#include <stddef.h>
#include <stdint.h>

#include "decode/decoder_internal.h"

typedef struct mw_dec_pool mw_dec_pool;
/* Takes one packet (not a header) as mw_decoder_send_packet does without
 * threads; decoder.c. */
typedef int (*mw_dec_take_fn)(mw_decoder *d, const uint8_t *data, size_t size);

/* Starts `threads` workers for the stream whose header d holds (their
 * tables are built from d->topo); the calling thread is one more. MW_OK or
 * MW_ENOMEM. */
int mw_dec_pool_start(mw_dec_pool **out, mw_decoder *d, unsigned threads, mw_dec_take_fn take);
/* Takes the queued packets (their errors stay in the decoder, for the
 * next report), then stops the workers; takes NULL; clears *pool. */
void mw_dec_pool_stop(mw_dec_pool **pool);

/* Queues a packet (copied) and takes the queued ones that are ready. MW_OK
 * or the first error of a packet taken and not reported yet. When it cannot
 * be queued, it is taken now, after the ones before it. */
int mw_dec_pool_send(mw_dec_pool *pool, const uint8_t *data, size_t size);
/* Takes every queued packet; their errors wait for the next report. */
void mw_dec_pool_drain(mw_dec_pool *pool);
/* The oldest error of a packet taken in the background that no call has
 * returned yet (d->errs), or MW_OK; forgets it. */
int mw_dec_report(mw_decoder *d);

/* What nodes.c calls instead of mw_coef_read: the nodes a worker decoded
 * for this packet, when it decoded them with exactly b, else mw_coef_read. */
int mw_dec_coef_read(mw_decoder *d, const mw_packet_head *p, const mw_coefblock *b,
                     mw_coef_sink sink, void *opaque);

#endif
