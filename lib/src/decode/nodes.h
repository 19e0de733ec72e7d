/*
 * A NODES packet into its segment: node by node as the coefficient coder
 * finishes them, against its reference when it is chained.
 */
#ifndef MW_DEC_NODES_H
#define MW_DEC_NODES_H

#include <stdint.h>

#include "decode/decoder_internal.h"

/* Decodes NODES packet p into segment g. A chained packet needs its
 * reference: without it, WAIT_FOR_REF, or with conceal a stand-in (stand:
 * the one made when the packet began to wait, else one made now).
 * MW_ECORRUPT, MW_ELIMIT (max_memory), MW_ENOMEM. */
int mw_dec_take_nodes(mw_decoder *d, dseg *g, const mw_packet_head *p, int conceal,
                      const int32_t *stand);

/* What NODES packet p (its nodes within L) asks of its reference: writes
 * each node's level into level (p->node_count), and returns the index in
 * the packet of its last level-0 node, MW_NO_NODE when it has none or the
 * stream does not chain packets; *want is the node a chained packet's
 * reference is, MW_NO_NODE when it cannot be (the packet is corrupt), or
 * MW_NO_NODE for a packet that is not chained. threads.c plans with it. */
uint32_t mw_dec_packet_nodes(const mw_decoder *d, const mw_layout *L, const mw_packet_head *p,
                             uint8_t *level, uint32_t *want);

#endif
