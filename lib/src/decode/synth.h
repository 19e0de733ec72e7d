/*
 * Frame synthesis: a frame of a segment summed from the key and the nodes
 * whose support covers it, block by block through the dsp table's loops.
 */
#ifndef MW_DEC_SYNTH_H
#define MW_DEC_SYNTH_H

#include <stdint.h>

#include "decode/decoder_internal.h"

/* Frame t of segment g (whose key is known) in traversal order, in the
 * decoder's frame or batch buffer, valid until the next call; NULL when out
 * of memory. Complete frames come out bit-identical whatever else has
 * arrived. */
const float *mw_dec_synth_frame(mw_decoder *d, dseg *g, uint32_t t);

#endif
