/*
 * Chained packets (format version 2 on): the reference nodes they are
 * decoded against, the stand-in for a reference that was lost, and the
 * packets that wait for theirs.
 */
#ifndef MW_DEC_REFS_H
#define MW_DEC_REFS_H

#include <stddef.h>
#include <stdint.h>

#include "decode/decoder_internal.h"

/* The held reference: node of segment seg over positions [r0, r1). With
 * nearest, the latest held node before it instead (a stand-in for a
 * reference that was lost). NULL if none. */
ref_slot *mw_dec_ref_find(mw_decoder *d, uint32_t seg, uint32_t node, uint32_t r0, uint32_t r1,
                          int nearest);
/* Keeps node's values over [r0, r0 + nvr) (NULL: zeros) as a reference,
 * in its slot or in the one stored least recently, with their spatial
 * residuals res over that range unless NULL. MW_ENOMEM. */
int mw_dec_ref_store(mw_decoder *d, uint32_t seg, uint32_t node, const int32_t *q,
                     const int32_t *res, uint32_t r0, uint32_t nvr, double step);
/* Writes to out (3 (r1 - r0) values) what stands in for reference node
 * want of segment g over positions [r0, r1) when it is lost; step is the
 * waiting packet's Δ. */
void mw_dec_stand_in(mw_decoder *d, const dseg *g, uint32_t want, uint32_t r0, uint32_t r1,
                     double step, int32_t *out);

/* Keeps a copy of chained packet data (head p) with its reference's
 * stand-in made now, unless its segment is gone. The caller has made
 * room. MW_ENOMEM. */
int mw_dec_pending_keep(mw_decoder *d, const uint8_t *data, size_t size, const mw_packet_head *p);
/* Forgets waiting packet i. */
void mw_dec_pending_remove(mw_decoder *d, unsigned i);

/* Forgets the references and the waiting packets: they belong to the
 * stream's position. */
void mw_dec_chain_drop(mw_decoder *d);
/* Also frees the buffers they are kept in. */
void mw_dec_chain_free(mw_decoder *d);

#endif
