/*
 * Endpoint-interpolating cubic B-spline wavelets on the interval [0,1]
 * (Stollnitz, DeRose & Salesin, "Wavelets for Computer Graphics", 1996).
 *
 * Level j has 2^j + 3 scaling functions and 2^j wavelets. A signal of
 * m = 2^J + 3 samples is taken as the level-J scaling coefficients c^J.
 * Analysis turns it, in place, into the coefficient layout used everywhere in
 * the codec ("rows"):
 *
 *   row 0..3                     c^0        (4 rows)
 *   row 4                        d^0        (1 row)
 *   row 5..6                     d^1        (2 rows)
 *   row 4 + 2^j - 1 ...          d^j        (2^j rows)
 *   ... up to row m - 1          d^(J-1)
 *
 * Every row holds nch channels (one per vertex coordinate) of doubles at
 * x[row * stride + ch], so that one pass filters many vertices at once.
 */
#ifndef MW_BSPLINE_H
#define MW_BSPLINE_H

#include <stddef.h>

#define MW_BSPLINE_MAX_LEVEL 20

typedef struct mw_bspline mw_bspline;

/* Samples a level-J signal has. */
static inline size_t mw_bspline_length(int J) { return ((size_t)1 << J) + 3; }

/* The smallest J (0..MW_BSPLINE_MAX_LEVEL) with 2^J + 3 >= n; -1 if none. */
int mw_bspline_level_for(size_t n);

/* Precomputes the matrices and banded factorisations for levels j0+1..J:
 * analysis stops at level j0 (0 <= j0 <= J), whose 2^j0 + 3 scaling
 * coefficients then take rows 0 .. 2^j0 + 2 (the rows c^0 and d^0 .. d^(j0-1)
 * have with j0 = 0). 0 on success, -1 for levels out of range or no memory. */
int mw_bspline_create(mw_bspline **out, int J, int j0);
void mw_bspline_destroy(mw_bspline **b);
int mw_bspline_levels(const mw_bspline *b);
int mw_bspline_coarsest(const mw_bspline *b);

/* In-place analysis and synthesis of mw_bspline_length(J) rows. scratch holds
 * at least mw_bspline_length(J) * nch doubles. Exact up to rounding. */
void mw_bspline_analyze(const mw_bspline *b, double *x, size_t nch, size_t stride,
                        double *scratch);
void mw_bspline_synthesize(const mw_bspline *b, double *x, size_t nch, size_t stride,
                           double *scratch);

/* The finest-level samples one coefficient row contributes to: writes the
 * weights of samples first..last into out[0 .. last-first] (out holds at least
 * mw_bspline_length(J) doubles). Costs O(support). */
void mw_bspline_basis(const mw_bspline *b, size_t row, double *out, size_t *first,
                      size_t *last);

/* Dense matrices for tests, row-major. P^j: (2^j+3) x (2^(j-1)+3); Q^j:
 * (2^j+3) x 2^(j-1); the Gram matrix of level-j scaling functions under the
 * L2 inner product on [0,1]: (2^j+3) x (2^j+3). j >= 1 (Gram: j >= 0). */
void mw_bspline_dense_P(int j, double *out);
void mw_bspline_dense_Q(int j, double *out);
void mw_bspline_dense_gram(int j, double *out);

#endif
