/*
 * The segments a decoder holds (sorted by start, at most MAX_SEGMENTS),
 * their layouts, their nodes' blocks of values, and their release as
 * output passes them.
 */
#ifndef MW_DEC_SEGMENTS_H
#define MW_DEC_SEGMENTS_H

#include <stdint.h>

#include "decode/decoder_internal.h"

/* The segment a packet names, created on first sight. MW_ECORRUPT for a
 * packet that contradicts what is known (overlap, wrong start), MW_EAGAIN
 * for one that output has passed, MW_ELIMIT, MW_ENOMEM. */
int mw_dec_segment_get(mw_decoder *d, const mw_packet_head *p, dseg **out);
/* The segment held that covers absolute frame, or NULL. */
dseg *mw_dec_segment_find(mw_decoder *d, uint64_t frame);
/* Frames of g, from its start, that are complete (0 until its key came). */
uint32_t mw_dec_segment_complete(const dseg *g);
void mw_dec_segment_free(mw_decoder *d, dseg *g);
void mw_dec_segments_drop(mw_decoder *d);
/* The layout of segments of n frames and that many levels, from the cache
 * (built into it, evicting one no held segment uses), or NULL when it
 * cannot be built or every cached one is in use. */
const mw_layout *mw_dec_layout_get(mw_decoder *d, uint32_t n, uint32_t levels);
/* Frees the cached layouts; only when no segment is held. */
void mw_dec_layouts_free(mw_decoder *d);
/* Advances d->complete over the segments that follow one another. */
void mw_dec_update_complete(mw_decoder *d);
/* Frees the segments and nodes that output at d->out_pos no longer needs. */
void mw_dec_release(mw_decoder *d);

/* Stores node i's dequantised values q (vertex positions r0 .. r0 + nvr;
 * NULL for zeros) in its blocks, creating those that the values make
 * nonzero. MW_ENOMEM. */
int mw_dec_store_values(mw_decoder *d, dseg *g, uint32_t i, const int32_t *q, uint32_t r0,
                        uint32_t nvr, double step);
/* Block b of node i, created as zeros if it is not held; NULL: no memory. */
float *mw_dec_node_block(mw_decoder *d, dseg *g, uint32_t i, uint32_t b);

#endif
