/*
 * Endpoint-interpolating cubic B-spline wavelets (lib/src/transform/bspline.c): the
 * matrices against their definitions, computed here independently where
 * possible (Cox-de Boor evaluation, dense Gaussian elimination), and the
 * banded transforms against the dense matrices.
 */
#include "transform/bspline.h"
#include "check.h"

#include <math.h>
#include <stdint.h>
#include <string.h>

/* ------------------------------------------------------------ helpers */

static uint64_t rng_state = 0x9e3779b97f4a7c15ull;

static double urand(void) /* uniform in [-1, 1) */
{
    rng_state ^= rng_state >> 12;
    rng_state ^= rng_state << 25;
    rng_state ^= rng_state >> 27;
    return (double)((rng_state * 0x2545f4914f6cdd1dull) >> 11) * 0x1.0p-52 - 1.0;
}

static size_t nfine(int j) { return ((size_t)1 << j) + 3; }
static size_t ncoarse(int j) { return ((size_t)1 << (j - 1)) + 3; }
static size_t nwav(int j) { return (size_t)1 << (j - 1); }

static double *dalloc(size_t n)
{
    double *p = calloc(n ? n : 1, sizeof(*p));
    if (!p) {
        fprintf(stderr, "out of memory\n");
        exit(1);
    }
    return p;
}

/* Knot l of level j on [0,1]. */
static double tknot(int j, long l)
{
    long v = l - 3, top = 1L << j;
    v = v < 0 ? 0 : v > top ? top : v;
    return ldexp((double)v, -j);
}

/* B-spline l of order k on level j's knots at x in [0,1), by the Cox-de
 * Boor recursion (independent of the library's evaluation). */
static double bspl(int j, long l, int k, double x)
{
    if (k == 1)
        return tknot(j, l) <= x && x < tknot(j, l + 1) ? 1.0 : 0.0;
    double s = 0.0, d1 = tknot(j, l + k - 1) - tknot(j, l), d2 = tknot(j, l + k) - tknot(j, l + 1);
    if (d1 > 0)
        s += (x - tknot(j, l)) / d1 * bspl(j, l, k - 1, x);
    if (d2 > 0)
        s += (tknot(j, l + k) - x) / d2 * bspl(j, l + 1, k - 1, x);
    return s;
}

/* C = A^T B with A: r x a, B: r x b (row-major). */
static void mul_tn(const double *A, const double *B, double *C, size_t r, size_t a, size_t b)
{
    memset(C, 0, a * b * sizeof(*C));
    for (size_t t = 0; t < r; t++)
        for (size_t i = 0; i < a; i++) {
            double x = A[t * a + i];
            if (x != 0.0)
                for (size_t k = 0; k < b; k++)
                    C[i * b + k] += x * B[t * b + k];
        }
}

/* C = A B with A: r x s, B: s x c. */
static void mul_nn(const double *A, const double *B, double *C, size_t r, size_t s, size_t c)
{
    memset(C, 0, r * c * sizeof(*C));
    for (size_t i = 0; i < r; i++)
        for (size_t t = 0; t < s; t++) {
            double x = A[i * s + t];
            if (x != 0.0)
                for (size_t k = 0; k < c; k++)
                    C[i * c + k] += x * B[t * c + k];
        }
}

/* Solves A x = b (n x n, destroyed) by Gaussian elimination with partial
 * pivoting. */
static void dense_solve(double *A, double *b, size_t n)
{
    for (size_t s = 0; s < n; s++) {
        size_t p = s;
        for (size_t r = s + 1; r < n; r++)
            if (fabs(A[r * n + s]) > fabs(A[p * n + s]))
                p = r;
        if (p != s) {
            for (size_t c = 0; c < n; c++) {
                double t = A[s * n + c];
                A[s * n + c] = A[p * n + c];
                A[p * n + c] = t;
            }
            double t = b[s];
            b[s] = b[p];
            b[p] = t;
        }
        for (size_t r = s + 1; r < n; r++) {
            double f = A[r * n + s] / A[s * n + s];
            if (f == 0.0)
                continue;
            for (size_t c = s; c < n; c++)
                A[r * n + c] -= f * A[s * n + c];
            b[r] -= f * b[s];
        }
    }
    for (size_t s = n; s-- > 0;) {
        double acc = b[s];
        for (size_t c = s + 1; c < n; c++)
            acc -= A[s * n + c] * b[c];
        b[s] = acc / A[s * n + s];
    }
}

/* Rank of an r x c matrix (copied), complete pivoting, relative tolerance. */
static size_t rank_of(const double *M, size_t r, size_t c, double tol)
{
    double *A = dalloc(r * c);
    memcpy(A, M, r * c * sizeof(*A));
    size_t rank = 0;
    double big = 0.0;
    for (size_t s = 0; s < r && s < c; s++) {
        size_t pr = s, pc = s;
        for (size_t i = s; i < r; i++)
            for (size_t k = s; k < c; k++)
                if (fabs(A[i * c + k]) > fabs(A[pr * c + pc])) {
                    pr = i;
                    pc = k;
                }
        double piv = fabs(A[pr * c + pc]);
        if (s == 0)
            big = piv;
        if (!(piv > tol * big))
            break;
        for (size_t k = 0; k < c; k++) {
            double t = A[s * c + k];
            A[s * c + k] = A[pr * c + k];
            A[pr * c + k] = t;
        }
        for (size_t i = 0; i < r; i++) {
            double t = A[i * c + s];
            A[i * c + s] = A[i * c + pc];
            A[i * c + pc] = t;
        }
        for (size_t i = s + 1; i < r; i++) {
            double f = A[i * c + s] / A[s * c + s];
            for (size_t k = s; k < c; k++)
                A[i * c + k] -= f * A[s * c + k];
        }
        rank++;
    }
    free(A);
    return rank;
}

/* The interleave-free dense [P^j | Q^j]. */
static double *dense_PQ(int j)
{
    size_t n = nfine(j), nc = ncoarse(j), nw = nwav(j);
    double *P = dalloc(n * nc), *Q = dalloc(n * nw), *A = dalloc(n * n);
    mw_bspline_dense_P(j, P);
    mw_bspline_dense_Q(j, Q);
    for (size_t r = 0; r < n; r++) {
        memcpy(A + r * n, P + r * nc, nc * sizeof(*A));
        memcpy(A + r * n + nc, Q + r * nw, nw * sizeof(*A));
    }
    free(P);
    free(Q);
    return A;
}

static double max_abs(const double *x, size_t n)
{
    double m = 0.0;
    for (size_t i = 0; i < n; i++)
        m = fmax(m, fabs(x[i]));
    return m;
}

/* -------------------------------------------------------------- tests */

static void test_sizes(void)
{
    CHECK(mw_bspline_length(0) == 4);
    CHECK(mw_bspline_length(8) == 259);
    CHECK(mw_bspline_level_for(0) == 0);
    CHECK(mw_bspline_level_for(4) == 0);
    CHECK(mw_bspline_level_for(5) == 1);
    CHECK(mw_bspline_level_for(7) == 2);
    CHECK(mw_bspline_level_for(8) == 3);
    CHECK(mw_bspline_level_for(259) == 8);
    CHECK(mw_bspline_level_for(260) == 9);
    CHECK(mw_bspline_level_for(((size_t)1 << 20) + 3) == 20);
    CHECK(mw_bspline_level_for(((size_t)1 << 20) + 4) == -1);

    mw_bspline *b = (mw_bspline *)&b;
    CHECK(mw_bspline_create(&b, -1, 0) < 0 && b == NULL);
    CHECK(mw_bspline_create(&b, MW_BSPLINE_MAX_LEVEL + 1, 0) < 0 && b == NULL);
    CHECK(mw_bspline_create(NULL, 3, 0) < 0);
    mw_bspline_destroy(&b);
    mw_bspline_destroy(NULL);
    CHECK(mw_bspline_levels(NULL) < 0);
    CHECK(mw_bspline_create(&b, 0, 0) == 0 && mw_bspline_levels(b) == 0);
    double x[4] = { 1, 2, 3, 4 }, s[4];
    mw_bspline_analyze(b, x, 1, 1, s);
    CHECK(x[0] == 1 && x[1] == 2 && x[2] == 3 && x[3] == 4);
    mw_bspline_destroy(&b);
    CHECK(b == NULL);
}

/* Gram: symmetric, row l integrates phi_l = (t_l+4 - t_l)/4, interior
 * diagonal 151/315 h, entries against a fine Simpson rule. */
static void test_gram(void)
{
    for (int j = 0; j <= 6; j++) {
        size_t n = nfine(j);
        double *G = dalloc(n * n);
        mw_bspline_dense_gram(j, G);
        double total = 0.0;
        for (size_t r = 0; r < n; r++) {
            double row = 0.0;
            for (size_t l = 0; l < n; l++) {
                CHECK(G[r * n + l] == G[l * n + r]);
                row += G[r * n + l];
            }
            total += row;
            double want = (tknot(j, (long)r + 4) - tknot(j, (long)r)) / 4;
            CHECKF(fabs(row - want) < 1e-15, "j=%d row %zu: %.17g vs %.17g", j, r, row, want);
        }
        CHECKF(fabs(total - 1.0) < 1e-14, "j=%d total %.17g", j, total);
        if (j >= 3) {
            double h = ldexp(1.0, -j);
            CHECKF(fabs(G[(n / 2) * n + n / 2] - 151.0 / 315.0 * h) < 1e-15,
                   "j=%d interior diagonal %.17g", j, G[(n / 2) * n + n / 2]);
        }
        if (j <= 3) {
            /* Composite Simpson on each knot interval, 200 panels. */
            for (size_t r = 0; r < n; r++)
                for (size_t l = r; l < n && l <= r + 3; l++) {
                    double s = 0.0;
                    for (long iv = 0; iv < (1L << j); iv++) {
                        double a = ldexp((double)iv, -j), hh = ldexp(1.0, -j) / 200;
                        for (int q = 0; q < 200; q++) {
                            double x0 = a + q * hh, xm = x0 + hh / 2, x1 = x0 + hh;
                            if (x1 >= 1.0)
                                x1 = nextafter(1.0, 0.0);
                            double f0 = bspl(j, (long)r, 4, x0) * bspl(j, (long)l, 4, x0);
                            double fm = bspl(j, (long)r, 4, xm) * bspl(j, (long)l, 4, xm);
                            double f1 = bspl(j, (long)r, 4, x1) * bspl(j, (long)l, 4, x1);
                            s += hh / 6 * (f0 + 4 * fm + f1);
                        }
                    }
                    CHECKF(fabs(s - G[r * n + l]) < 1e-10, "j=%d G[%zu][%zu] %.15g vs %.15g", j,
                           r, l, G[r * n + l], s);
                }
        }
        free(G);
    }
}

/* P: the refinement equation pointwise (Cox-de Boor here), partition of
 * unity, and P^T G^j P = G^(j-1). */
static void test_refinement(void)
{
    for (int j = 1; j <= 7; j++) {
        size_t n = nfine(j), nc = ncoarse(j);
        double *P = dalloc(n * nc);
        mw_bspline_dense_P(j, P);
        for (size_t r = 0; r < n; r++) {
            double s = 0.0;
            for (size_t i = 0; i < nc; i++)
                s += P[r * nc + i];
            CHECKF(fabs(s - 1.0) < 1e-15, "j=%d row %zu sums to %.17g", j, r, s);
        }
        double err = 0.0;
        for (int t = 0; t < 200; t++) {
            double x = 0.5 * (urand() + 1.0);
            for (size_t i = 0; i < nc; i++) {
                double want = bspl(j - 1, (long)i, 4, x), got = 0.0;
                for (size_t l = 0; l < n; l++)
                    if (P[l * nc + i] != 0.0)
                        got += P[l * nc + i] * bspl(j, (long)l, 4, x);
                err = fmax(err, fabs(got - want));
            }
        }
        CHECKF(err < 1e-13, "j=%d refinement equation off by %g", j, err);

        double *G = dalloc(n * n), *Gc = dalloc(nc * nc), *GP = dalloc(n * nc),
               *PGP = dalloc(nc * nc);
        mw_bspline_dense_gram(j, G);
        mw_bspline_dense_gram(j - 1, Gc);
        mul_nn(G, P, GP, n, n, nc);
        mul_tn(P, GP, PGP, n, nc, nc);
        double e2 = 0.0;
        for (size_t i = 0; i < nc * nc; i++)
            e2 = fmax(e2, fabs(PGP[i] - Gc[i]));
        CHECKF(e2 < 1e-15, "j=%d P^T G P differs from coarse Gram by %g", j, e2);
        free(P);
        free(G);
        free(Gc);
        free(GP);
        free(PGP);
    }
}

/* Q: orthogonal to V^(j-1), unit L2 norm, positive largest entry, minimal
 * support, structure (boundary windows, translates, mirror images). */
static void test_wavelets(void)
{
    static const double cw[11] = { 1, -124, 1677, -7904, 18482, -24264,
                                   18482, -7904, 1677, -124, 1 };
    for (int j = 1; j <= 8; j++) {
        size_t n = nfine(j), nc = ncoarse(j), nw = nwav(j);
        double *P = dalloc(n * nc), *Q = dalloc(n * nw), *G = dalloc(n * n);
        double *GQ = dalloc(n * nw), *PGQ = dalloc(nc * nw), *QGQ = dalloc(nw * nw);
        double *aP = dalloc(n * nc), *aQ = dalloc(n * nw), *aG = dalloc(n * n);
        double *aGQ = dalloc(n * nw), *bound = dalloc(nc * nw);
        mw_bspline_dense_P(j, P);
        mw_bspline_dense_Q(j, Q);
        mw_bspline_dense_gram(j, G);
        mul_nn(G, Q, GQ, n, n, nw);
        mul_tn(P, GQ, PGQ, n, nc, nw);
        mul_tn(Q, GQ, QGQ, n, nw, nw);
        for (size_t i = 0; i < n * nc; i++)
            aP[i] = fabs(P[i]);
        for (size_t i = 0; i < n * nw; i++)
            aQ[i] = fabs(Q[i]);
        for (size_t i = 0; i < n * n; i++)
            aG[i] = fabs(G[i]);
        mul_nn(aG, aQ, aGQ, n, n, nw);
        mul_tn(aP, aGQ, bound, n, nc, nw);
        /* Each wavelet against the scale of its own products (single
         * entries far out on a tail are tiny sums of tiny terms). */
        double worst = 0.0;
        for (size_t k = 0; k < nw; k++) {
            double e = 0.0, sc = 0.0;
            for (size_t i = 0; i < nc; i++) {
                e = fmax(e, fabs(PGQ[i * nw + k]));
                sc = fmax(sc, bound[i * nw + k]);
            }
            worst = fmax(worst, e / sc);
        }
        CHECKF(worst < 1e-15, "j=%d P^T G Q relative to |P|^T|G||Q|: %g", j, worst);

        for (size_t k = 0; k < nw; k++) {
            CHECKF(fabs(QGQ[k * nw + k] - 1.0) < 1e-13, "j=%d wavelet %zu norm^2 %.17g", j, k,
                   QGQ[k * nw + k]);
            size_t a = n, b = 0, amax = 0;
            for (size_t r = 0; r < n; r++)
                if (Q[r * nw + k] != 0.0) {
                    a = r < a ? r : a;
                    b = r;
                    if (fabs(Q[r * nw + k]) > fabs(Q[amax * nw + k]))
                        amax = r;
                }
            CHECK(Q[amax * nw + k] > 0.0);
            /* Nonzero run without holes, ends clearly nonzero. */
            for (size_t r = a; r <= b; r++)
                CHECK(Q[r * nw + k] != 0.0);
            CHECK(fabs(Q[a * nw + k]) > 1e-8 * Q[amax * nw + k]);
            CHECK(fabs(Q[b * nw + k]) > 1e-8 * Q[amax * nw + k]);

            /* Minimal support: on a..b the constraints P^T G leave exactly a
             * one-dimensional null space; dropping either end leaves none. */
            size_t L = b - a + 1;
            double *PG = dalloc(nc * L);
            for (size_t i = 0; i < nc; i++)
                for (size_t l = 0; l < L; l++) {
                    double s = 0.0;
                    for (size_t r = 0; r < n; r++)
                        s += P[r * nc + i] * G[r * n + a + l];
                    PG[i * L + l] = s;
                }
            CHECKF(rank_of(PG, nc, L, 1e-10) == L - 1, "j=%d wavelet %zu: nullity != 1", j, k);
            double *sub = dalloc(nc * (L - 1));
            for (int end = 0; end < 2; end++) {
                for (size_t i = 0; i < nc; i++)
                    for (size_t l = 0; l + 1 < L; l++)
                        sub[i * (L - 1) + l] = PG[i * L + l + (end == 0)];
                CHECKF(rank_of(sub, nc, L - 1, 1e-10) == L - 1,
                       "j=%d wavelet %zu: a shorter window has a wavelet", j, k);
            }
            free(sub);
            free(PG);

            if (j >= 4) {
                static const size_t la[3] = { 0, 1, 2 }, lb[3] = { 7, 9, 11 };
                size_t wa, wb;
                if (k < 3) {
                    wa = la[k];
                    wb = lb[k];
                } else if (k >= nw - 3) {
                    wa = n - 1 - lb[nw - 1 - k];
                    wb = n - 1 - la[nw - 1 - k];
                } else {
                    wa = 2 * k - 3;
                    wb = 2 * k + 7;
                }
                CHECKF(a == wa && b == wb, "j=%d wavelet %zu on [%zu,%zu], want [%zu,%zu]", j, k,
                       a, b, wa, wb);
            }
        }
        /* Mirror images and translates, exactly. */
        for (size_t k = 0; k < nw; k++)
            for (size_t r = 0; r < n; r++)
                CHECK(Q[r * nw + k] == Q[(n - 1 - r) * nw + (nw - 1 - k)]);
        for (size_t i = 0; i < nc; i++)
            for (size_t r = 0; r < n; r++)
                CHECK(P[r * nc + i] == P[(n - 1 - r) * nc + (nc - 1 - i)]);
        if (j >= 4) {
            for (size_t k = 4; k + 4 < nw; k++)
                for (size_t r = 2; r < n; r++)
                    CHECK(Q[r * nw + k] == Q[(r - 2) * nw + k - 1]);
            for (size_t i = 4; i + 4 < nc; i++)
                for (size_t r = 2; r < n; r++)
                    CHECK(P[r * nc + i] == P[(r - 2) * nc + i - 1]);
            /* The interior wavelet is the Chui-Wang cubic wavelet. */
            size_t k = nw / 2, a = 2 * k - 3;
            double cen = Q[(a + 5) * nw + k], err = 0.0;
            for (int t = 0; t < 11; t++)
                err = fmax(err, fabs(Q[(a + (size_t)t) * nw + k] / cen - cw[t] / cw[5]));
            CHECKF(err < 1e-12, "j=%d interior wavelet vs Chui-Wang: %g", j, err);
        }
        free(P);
        free(Q);
        free(G);
        free(GQ);
        free(PGQ);
        free(QGQ);
        free(aP);
        free(aQ);
        free(aG);
        free(aGQ);
        free(bound);
    }
    /* Normalisation is level-independent up to 2^(j/2). */
    double *Q6 = dalloc(nfine(6) * nwav(6)), *Q7 = dalloc(nfine(7) * nwav(7));
    mw_bspline_dense_Q(6, Q6);
    mw_bspline_dense_Q(7, Q7);
    double err = 0.0;
    for (size_t r = 0; r < 12; r++)
        for (size_t k = 0; k < 4; k++)
            err = fmax(err, fabs(Q7[r * nwav(7) + k] - sqrt(2.0) * Q6[r * nwav(6) + k]));
    CHECKF(err < 1e-12, "Q^7 vs sqrt(2) Q^6: %g", err);
    free(Q6);
    free(Q7);
}

/* Analysis then synthesis, and synthesis then analysis, for every J. */
static void test_reconstruction(void)
{
    static const size_t chans[] = { 1, 5, 64, 70 };
    for (int J = 0; J <= 12; J++)
      for (int j0 = 0; j0 <= J; j0 = j0 < J - 2 ? J - 2 : j0 + 1) {
        mw_bspline *b = NULL;
        CHECK(mw_bspline_create(&b, J, j0) == 0);
        if (!b)
            continue;
        size_t m = mw_bspline_length(J);
        for (size_t ci = 0; ci < sizeof(chans) / sizeof(chans[0]); ci++) {
            size_t nch = chans[ci], stride = nch + 3;
            double *x = dalloc(m * stride), *x0 = dalloc(m * stride), *s = dalloc(m * nch);
            for (size_t i = 0; i < m * stride; i++)
                x[i] = i % stride < nch ? urand() : 12345.0;
            memcpy(x0, x, m * stride * sizeof(*x));
            mw_bspline_analyze(b, x, nch, stride, s);
            mw_bspline_synthesize(b, x, nch, stride, s);
            double err = 0.0, pad = 0.0, big = 0.0;
            for (size_t i = 0; i < m * stride; i++) {
                if (i % stride < nch) {
                    err = fmax(err, fabs(x[i] - x0[i]));
                    big = fmax(big, fabs(x0[i]));
                } else {
                    pad = fmax(pad, fabs(x[i] - 12345.0));
                }
            }
            CHECKF(err <= 1e-12 * big, "J=%d j0=%d nch=%zu analyze+synthesize error %g", J, j0,
                   nch, err);
            CHECK(pad == 0.0);

            /* Coefficients -> signal -> coefficients. */
            for (size_t i = 0; i < m * stride; i++)
                x[i] = i % stride < nch ? urand() : 12345.0;
            memcpy(x0, x, m * stride * sizeof(*x));
            mw_bspline_synthesize(b, x, nch, stride, s);
            mw_bspline_analyze(b, x, nch, stride, s);
            err = 0.0;
            for (size_t i = 0; i < m * stride; i++)
                if (i % stride < nch)
                    err = fmax(err, fabs(x[i] - x0[i]));
            CHECKF(err < 1e-12, "J=%d j0=%d nch=%zu synthesize+analyze error %g", J, j0,
                   nch, err);

            /* Each channel's result is the same however channels are
             * blocked: channel 0 alone, bit for bit. */
            if (nch > 1) {
                double *y = dalloc(m), *ys = dalloc(m);
                for (size_t r = 0; r < m; r++)
                    y[r] = x0[r * stride + nch - 1];
                memcpy(x, x0, m * stride * sizeof(*x));
                mw_bspline_analyze(b, x, nch, stride, s);
                mw_bspline_analyze(b, y, 1, 1, ys);
                int same = 1;
                for (size_t r = 0; r < m; r++)
                    same &= y[r] == x[r * stride + nch - 1];
                CHECKF(same, "J=%d j0=%d nch=%zu: blocking changes the result", J, j0, nch);
                free(y);
                free(ys);
            }
            free(x);
            free(x0);
            free(s);
        }
        mw_bspline_destroy(&b);
    }
}

/* A huge level: the periodic factor storage still reconstructs. */
static void test_large(void)
{
    mw_bspline *b = NULL;
    int J = MW_BSPLINE_MAX_LEVEL;
    CHECK(mw_bspline_create(&b, J, 0) == 0);
    if (!b)
        return;
    size_t m = mw_bspline_length(J);
    double *x = dalloc(m), *x0 = dalloc(m), *s = dalloc(m);
    for (size_t i = 0; i < m; i++)
        x[i] = urand();
    memcpy(x0, x, m * sizeof(*x));
    mw_bspline_analyze(b, x, 1, 1, s);
    mw_bspline_synthesize(b, x, 1, 1, s);
    double err = 0.0;
    for (size_t i = 0; i < m; i++)
        err = fmax(err, fabs(x[i] - x0[i]));
    CHECKF(err < 1e-12, "J=%d reconstruction error %g", J, err);

    /* A finest wavelet in the middle has the interior stencil (11 taps). */
    size_t f, l;
    mw_bspline_basis(b, m - 1 - (m - mw_bspline_length(J - 1)) / 2, s, &f, &l);
    CHECK(l - f + 1 == 11);
    free(x);
    free(x0);
    free(s);
    mw_bspline_destroy(&b);
}

/* The dense pyramid: solve [P|Q] y = c per level with Gaussian elimination. */
static void dense_analyze(int J, double *x)
{
    for (int j = J; j >= 1; j--) {
        size_t n = nfine(j);
        double *A = dense_PQ(j);
        dense_solve(A, x, n);
        free(A);
    }
}

static void dense_synthesize(int J, double *x)
{
    for (int j = 1; j <= J; j++) {
        size_t n = nfine(j);
        double *A = dense_PQ(j), *y = dalloc(n);
        mul_nn(A, x, y, n, n, 1);
        memcpy(x, y, n * sizeof(*x));
        free(A);
        free(y);
    }
}

static void test_dense(void)
{
    for (int J = 1; J <= 7; J++) {
        mw_bspline *b = NULL;
        CHECK(mw_bspline_create(&b, J, 0) == 0);
        if (!b)
            continue;
        size_t m = mw_bspline_length(J);
        double *x = dalloc(m), *y = dalloc(m), *s = dalloc(m);
        for (size_t i = 0; i < m; i++)
            x[i] = y[i] = urand();
        mw_bspline_analyze(b, x, 1, 1, s);
        dense_analyze(J, y);
        double err = 0.0;
        for (size_t i = 0; i < m; i++)
            err = fmax(err, fabs(x[i] - y[i]));
        CHECKF(err < 1e-12, "J=%d banded vs dense analysis: %g", J, err);

        /* The library's coefficients, synthesised densely, give c^J back:
         * a residual check of the banded factorisation. */
        for (size_t i = 0; i < m; i++)
            y[i] = urand();
        memcpy(s, y, m * sizeof(*s));
        mw_bspline_analyze(b, y, 1, 1, x);
        dense_synthesize(J, y);
        err = 0.0;
        for (size_t i = 0; i < m; i++)
            err = fmax(err, fabs(y[i] - s[i]));
        CHECKF(err < 1e-13, "J=%d residual of banded analysis: %g", J, err);

        /* And the banded synthesis against the dense one. */
        for (size_t i = 0; i < m; i++)
            x[i] = y[i] = urand();
        mw_bspline_synthesize(b, x, 1, 1, s);
        dense_synthesize(J, y);
        err = 0.0;
        for (size_t i = 0; i < m; i++)
            err = fmax(err, fabs(x[i] - y[i]));
        CHECKF(err < 1e-13, "J=%d banded vs dense synthesis: %g", J, err);
        free(x);
        free(y);
        free(s);
        mw_bspline_destroy(&b);
    }
}

/* The blossom of a cubic a0 + a1 x + a2 x^2 + a3 x^3. */
static double blossom(const double a[4], double u, double v, double w)
{
    return a[0] + a[1] * (u + v + w) / 3 + a[2] * (u * v + u * w + v * w) / 3 + a[3] * u * v * w;
}

static void test_polynomials(void)
{
    for (int J = 1; J <= 10; J++) {
        mw_bspline *b = NULL;
        CHECK(mw_bspline_create(&b, J, 0) == 0);
        if (!b)
            continue;
        size_t m = mw_bspline_length(J);
        double *x = dalloc(m), *s = dalloc(m);

        /* V^0 refined to level J: zero details, c^0 back. */
        double c0[4];
        for (int i = 0; i < 4; i++)
            x[i] = c0[i] = urand();
        mw_bspline_synthesize(b, x, 1, 1, s);
        mw_bspline_analyze(b, x, 1, 1, s);
        double e0 = 0.0, ed = max_abs(x + 4, m - 4);
        for (int i = 0; i < 4; i++)
            e0 = fmax(e0, fabs(x[i] - c0[i]));
        CHECKF(e0 < 1e-13 && ed < 1e-13, "J=%d V^0 signal: c^0 off %g, details %g", J, e0, ed);

        /* A cubic's exact B-spline coefficients (blossoms at t_l+1..t_l+3):
         * zero details, and c^0 its Bezier control points. */
        double a[4] = { 0.3, -1.2, 2.5, 0.7 };
        for (size_t l = 0; l < m; l++)
            x[l] = blossom(a, tknot(J, (long)l + 1), tknot(J, (long)l + 2), tknot(J, (long)l + 3));
        mw_bspline_analyze(b, x, 1, 1, s);
        double bez[4] = { blossom(a, 0, 0, 0), blossom(a, 0, 0, 1), blossom(a, 0, 1, 1),
                          blossom(a, 1, 1, 1) };
        e0 = 0.0;
        for (int i = 0; i < 4; i++)
            e0 = fmax(e0, fabs(x[i] - bez[i]));
        ed = max_abs(x + 4, m - 4);
        CHECKF(e0 < 1e-12 && ed < 1e-12, "J=%d cubic: c^0 off %g, details %g", J, e0, ed);

        /* Samples at the Greville abscissae (t_l+1 + t_l+2 + t_l+3)/3 are the
         * exact coefficients only up to degree 1: a line analyses exactly... */
        for (size_t l = 0; l < m; l++) {
            double g = (tknot(J, (long)l + 1) + tknot(J, (long)l + 2) + tknot(J, (long)l + 3)) / 3;
            x[l] = 0.25 - 1.5 * g;
        }
        mw_bspline_analyze(b, x, 1, 1, s);
        e0 = 0.0;
        for (int i = 0; i < 4; i++)
            e0 = fmax(e0, fabs(x[i] - (0.25 - 1.5 * i / 3.0)));
        ed = max_abs(x + 4, m - 4);
        CHECKF(e0 < 1e-13 && ed < 1e-13, "J=%d line at Greville: c^0 off %g, details %g", J, e0,
               ed);

        /* ...a quadratic or cubic does not: its samples are the
         * coefficients of a spline that is not the polynomial (for J >= 2;
         * at J = 1 the finest details are those of V^1 itself). */
        if (J >= 2) {
            for (size_t l = 0; l < m; l++) {
                double g =
                    (tknot(J, (long)l + 1) + tknot(J, (long)l + 2) + tknot(J, (long)l + 3)) / 3;
                x[l] = g * g * g;
            }
            mw_bspline_analyze(b, x, 1, 1, s);
            CHECKF(max_abs(x + 4, m - 4) > 1e-10, "J=%d cubic at Greville: details %g", J,
                   max_abs(x + 4, m - 4));
        }
        free(x);
        free(s);
        mw_bspline_destroy(&b);
    }
}

/* Stopping the analysis at level j0 leaves the details it computed exactly
 * as the full analysis has them (the same operations in the same order) and
 * the level-j0 scaling coefficients in rows 0 .. 2^j0 + 2; synthesis from
 * there gives the signal back. */
static void test_coarsest(void)
{
    mw_bspline *b = NULL;
    CHECK(mw_bspline_create(&b, 3, 4) < 0 && b == NULL);
    CHECK(mw_bspline_create(&b, 3, -1) < 0 && b == NULL);
    for (int J = 1; J <= 9; J++) {
        size_t m = mw_bspline_length(J);
        mw_bspline *full = NULL;
        CHECK(mw_bspline_create(&full, J, 0) == 0);
        double *x = dalloc(m), *y = dalloc(m), *s = dalloc(m);
        for (int j0 = 1; j0 <= J && full; j0++) {
            CHECK(mw_bspline_create(&b, J, j0) == 0 && mw_bspline_coarsest(b) == j0);
            if (!b)
                continue;
            for (size_t i = 0; i < m; i++)
                x[i] = y[i] = urand();
            mw_bspline_analyze(full, x, 1, 1, s);
            mw_bspline_analyze(b, y, 1, 1, s);
            size_t nc = mw_bspline_length(j0);
            int same = 1;
            for (size_t r = nc; r < m; r++)
                same &= x[r] == y[r];
            CHECKF(same, "J=%d j0=%d: details differ from the full analysis", J, j0);
            /* The scaling rows, analysed on from level j0 to 0, are the
             * full analysis's coarse rows. */
            mw_bspline *rest = NULL;
            CHECK(mw_bspline_create(&rest, j0, 0) == 0);
            if (rest) {
                mw_bspline_analyze(rest, y, 1, 1, s);
                double err = 0.0;
                for (size_t r = 0; r < nc; r++)
                    err = fmax(err, fabs(x[r] - y[r]));
                CHECKF(err < 1e-12, "J=%d j0=%d: coarse rows off by %g", J, j0, err);
                mw_bspline_destroy(&rest);
            }
            mw_bspline_destroy(&b);
        }
        free(x);
        free(y);
        free(s);
        mw_bspline_destroy(&full);
    }
}

/* mw_bspline_basis against full synthesis of a unit coefficient. */
static void check_basis(int J, int j0, size_t row)
{
    static mw_bspline *b;
    static int bJ = -1, bj0 = -1;
    if (bJ != J || bj0 != j0) {
        mw_bspline_destroy(&b);
        bJ = bj0 = -1;
        if (mw_bspline_create(&b, J, j0) < 0)
            return;
        bJ = J;
        bj0 = j0;
    }
    if (row == SIZE_MAX) { /* cleanup */
        mw_bspline_destroy(&b);
        bJ = bj0 = -1;
        return;
    }
    size_t m = mw_bspline_length(J), f = 0, l = 0;
    double *x = dalloc(m), *s = dalloc(m), *w = dalloc(m);
    x[row] = 1.0;
    mw_bspline_synthesize(b, x, 1, 1, s);
    mw_bspline_basis(b, row, w, &f, &l);
    CHECKF(f <= l && l < m, "J=%d j0=%d row %zu: range [%zu,%zu]", J, j0, row, f, l);
    if (f <= l && l < m) {
        int same = 1;
        for (size_t r = 0; r < m; r++)
            same &= r < f || r > l ? x[r] == 0.0 : x[r] == w[r - f];
        CHECKF(same, "J=%d j0=%d row %zu: weights differ from synthesis", J, j0, row);
        CHECKF(w[0] != 0.0 && w[l - f] != 0.0, "J=%d j0=%d row %zu: range not tight", J, j0, row);
    }
    free(x);
    free(s);
    free(w);
}

static void test_basis(void)
{
    for (int J = 0; J <= 7; J++)
        for (int j0 = 0; j0 <= J; j0++)
            for (size_t row = 0; row < mw_bspline_length(J); row++)
                check_basis(J, j0, row);
    for (int j0 = 0; j0 <= 12; j0 += 5) {
        for (int t = 0; t < 40; t++)
            check_basis(12, j0, (size_t)((urand() + 1.0) * 0.5 * (double)mw_bspline_length(12)));
        static const size_t rows[] = { 0, 1, 2, 3, 4, 5, 6, 7, 10, 20, 4098 };
        for (size_t i = 0; i < sizeof(rows) / sizeof(rows[0]); i++)
            check_basis(12, j0, rows[i]);
    }
    check_basis(12, 0, SIZE_MAX);

    /* Out of range: empty. */
    mw_bspline *b = NULL;
    double w[8];
    size_t f = 0, l = 0;
    CHECK(mw_bspline_create(&b, 2, 0) == 0);
    mw_bspline_basis(b, 7, w, &f, &l);
    CHECK(f > l);
    /* A c^0 coefficient's weights at J = 0: itself. */
    mw_bspline_destroy(&b);
    CHECK(mw_bspline_create(&b, 0, 0) == 0);
    mw_bspline_basis(b, 2, w, &f, &l);
    CHECK(f == 2 && l == 2 && w[0] == 1.0);
    mw_bspline_destroy(&b);
}

int main(void)
{
    test_sizes();
    test_gram();
    test_refinement();
    test_wavelets();
    test_reconstruction();
    test_large();
    test_dense();
    test_polynomials();
    test_coarsest();
    test_basis();
    return check_done();
}
