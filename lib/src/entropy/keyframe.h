/*
 * Keys: the positions a segment starts from.
 */
#ifndef MW_KEYFRAME_H
#define MW_KEYFRAME_H

#include "common/bitio.h"
#include "entropy/coefcode.h"
#include "entropy/topology.h"

/* Codes 3 * nv positions given in traversal order. step == 0 writes raw
 * float32; otherwise positions are quantised on a grid of that step and
 * predicted from earlier neighbours, by the coefficient coder with tab's
 * stencils (the current format) or, with tab NULL, as format version 1
 * did. decoded receives what the decoder will rebuild. MW_EINVAL when step
 * is too small for the positions' range. */
int mw_key_write(mw_bytes *w, const mw_topology *t, mw_coeftables *tab, const float *pos,
                 double step, float *decoded);
/* Reads a key written by mw_key_write into a stream of format version. MW_ECORRUPT
 * on a bad one. */
int mw_key_read(mw_reader *r, const mw_topology *t, mw_coeftables *tab, int version, float *pos);

#endif
