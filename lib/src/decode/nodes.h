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

#endif
