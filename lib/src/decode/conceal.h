/*
 * Concealment: what stands in, when a frame is due, for what was lost.
 * A segment whose KEY is missing starts from the frames output before it,
 * their motion carried on; a scaling (level-0) node missing over some
 * vertices is predicted from the level-0 nodes held beside it; frames of
 * a segment that is missing altogether carry the last motion on. Nothing
 * is frozen. Guesses never make a frame complete, and what arrives later
 * replaces them.
 */
#ifndef MW_DEC_CONCEAL_H
#define MW_DEC_CONCEAL_H

#include <stdint.h>

#include "decode/decoder_internal.h"

/* Gives segment g, whose key has not come, a predicted one. MW_ENOMEM. */
int mw_dec_conceal_key(mw_decoder *d, dseg *g);
/* The real key of g has come: forgets the guess and what was built on it. */
void mw_dec_conceal_key_arrived(mw_decoder *d, dseg *g);
/* Predicts the level-0 nodes of frame t of g (segment-relative) that
 * are missing over some vertices. MW_ENOMEM. */
int mw_dec_conceal_nodes(mw_decoder *d, dseg *g, uint32_t t);
/* Where level-0 node i is in the layout's level0 list. */
uint32_t mw_dec_conceal_index(const dseg *g, uint32_t i);
/* Predicts the values of level-0 node level0[at] at position r (3 floats)
 * from the level-0 nodes of g near it that hold it, with below_only from
 * earlier rows only. 0 when none holds it. */
int mw_dec_conceal_predict(const dseg *g, uint32_t at, uint32_t r, int below_only, float out[3]);
/* Writes frame d->out_pos (vertex order), whose segment is not held, from
 * the last frames output. */
void mw_dec_conceal_frame(mw_decoder *d, float *xyz);
/* Keeps output frame xyz (vertex order) when a prediction may need it:
 * near the end of its segment g (t: segment-relative), or when it was
 * not complete. MW_ENOMEM. */
int mw_dec_conceal_note(mw_decoder *d, const dseg *g, uint32_t t, int complete, const float *xyz);
/* Frees the history. */
void mw_dec_conceal_free(mw_decoder *d);

#endif
