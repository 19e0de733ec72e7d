/*
 * Endpoint-interpolating cubic B-spline wavelets on [0,1]: doc/format.md
 * §3.1 specifies them, doc/codec.md ("The wavelet") says how they are used.
 *
 * Level j: knots 0,0,0,0, 1/2^j, ..., (2^j-1)/2^j, 1,1,1,1; n = 2^j + 3 cubic
 * B-splines phi^j_l. All construction works in units of the level-j knot
 * spacing h = 2^-j, where every knot is an integer.
 *
 * P^j (n x (2^(j-1)+3)) is B-spline refinement: column i holds the level-j
 * B-spline coefficients of phi^(j-1)_i, computed exactly in rational
 * arithmetic as blossoms (Oslo algorithm, the dual-functional form of knot
 * insertion): coefficient l = blossom of phi^(j-1)_i at (t_l+1, t_l+2, t_l+3).
 *
 * Q^j (n x 2^(j-1)) spans the orthogonal complement of V^(j-1) in V^j with
 * minimal support: column k is the null vector of (P^j)^T G^j restricted to a
 * window of consecutive level-j B-splines. Left-half windows start at
 * a_k = max(k, 2k-3) and end at the first b where the window has more
 * unknowns than coarse B-splines overlapping it (the structural count that
 * first allows a null vector); the right half is the mirror image. For j >= 4
 * that gives three boundary columns at each end (windows [0,7], [1,9],
 * [2,11]) and interior columns [2k-3, 2k+7], all translates of one another:
 * the Chui-Wang cubic wavelet. G^j is the exact Gram matrix (4-point
 * Gauss-Legendre on every knot interval integrates the degree-6 products
 * exactly).
 *
 * Normalisation: every wavelet has unit L2 norm on [0,1], (Q^T G Q)_kk = 1,
 * and its entry of largest magnitude is positive. The scaling functions are
 * the plain B-splines (partition of unity), so c^j are control points in
 * signal units. Consequently Q^j = 2^(j/2) x (a level-independent matrix)
 * once j >= 4.
 *
 * [P^j | Q^j] with columns interleaved by their centre is banded (5 sub- and
 * 5 superdiagonals). It is factored once per level, LU without pivoting
 * (Doolittle, row by row). Pivoting is not needed: at every level
 * max|U| / max|A| = 7.6 and max|L| = 3.6, and analysis followed by synthesis
 * returns the input to ~1e-15 (tests check it, and the residual against
 * the dense matrices). Rows of the interleaved matrix are translates of one
 * another away from the ends, and the factor rows there converge to an
 * exactly periodic state: once six consecutive factor rows each equal the
 * row two above bit for bit, every later row up to the right end is the same
 * computation on the same numbers. So only the transient (about 72 rows),
 * one period and the right tail are stored, about 90 factor rows per level
 * whatever its length, so even the deepest levels factor quickly in little
 * memory; a level that never became periodic would simply keep all its rows.
 *
 * Construction uses only IEEE basic operations and sqrt, so the matrices are
 * the same bits on every machine (the build forbids contraction into FMA).
 * Analysis and synthesis do the same operations on every channel whatever
 * the caller's blocking, and mw_bspline_basis sums in synthesis's order.
 */
#include "transform/bspline.h"

#include <math.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>

#if defined(__GNUC__) || defined(__clang__)
#define MW_ALWAYS_INLINE inline __attribute__((always_inline))
#else
#define MW_ALWAYS_INLINE inline
#endif

#define BAND 5              /* sub- and superdiagonals of the interleaved [P|Q] */
#define BW (2 * BAND + 1)
#define MAXEXPL 8           /* explicit (boundary) columns of P or Q per level */
#define MAXLEN 12           /* longest column (Q: 11) */
#define ZONE 16             /* explicit rows at each end once rows are periodic */
#define CB 64               /* channels per block in analysis and synthesis */

/* ---------------------------------------------------------------- knots */

/* Knot l of level j in units of 2^-j (l = 0 .. 2^j + 6). */
static long knot(int j, long l)
{
    long v = l - 3, top = 1L << j;
    return v < 0 ? 0 : v > top ? top : v;
}

/* Knot i of level j-1, in units of the level-j spacing. */
static long cknot(int j, long i) { return 2 * knot(j - 1, i); }

/* ------------------------------------------------- rationals (for P^j) */

typedef struct {
    int64_t n, d;
} rat;

static int64_t gcd64(int64_t a, int64_t b)
{
    a = a < 0 ? -a : a;
    b = b < 0 ? -b : b;
    while (b) {
        int64_t t = a % b;
        a = b;
        b = t;
    }
    return a ? a : 1;
}

static rat rat_make(int64_t n, int64_t d)
{
    if (d < 0) {
        n = -n;
        d = -d;
    }
    int64_t g = gcd64(n, d);
    rat r = { n / g, d / g };
    return r;
}

static rat rat_add(rat a, rat b) { return rat_make(a.n * b.d + b.n * a.d, a.d * b.d); }
static rat rat_mul(rat a, rat b) { return rat_make(a.n * b.n, a.d * b.d); }

/* Coefficient l of phi^(j-1)_i in the level-j basis: the blossom of its
 * polynomial piece on a coarse interval under fine B-spline l, evaluated at
 * fine knots l+1, l+2, l+3 (de Boor's algorithm with distinct arguments). */
static rat refine_coef(int j, long i, long l)
{
    long r = l;
    while (r < l + 3 && knot(j, r) == knot(j, r + 1))
        r++;
    long x = knot(j, r); /* [x, x+1) is a nonempty interval under B-spline l */
    long nc = (1L << (j - 1)) + 3;
    long mu = 3;
    while (mu + 1 < nc && cknot(j, mu + 1) <= x)
        mu++;
    rat d[4];
    for (int s = 0; s < 4; s++)
        d[s] = rat_make(mu - 3 + s == i, 1);
    for (int q = 1; q <= 3; q++) {
        long u = knot(j, l + q);
        for (int s = 3; s >= q; s--) {
            long idx = mu - 3 + s;
            long t0 = cknot(j, idx), t1 = cknot(j, idx + 4 - q);
            rat a = rat_make(u - t0, t1 - t0);
            rat b = rat_make(t1 - u, t1 - t0);
            d[s] = rat_add(rat_mul(b, d[s - 1]), rat_mul(a, d[s]));
        }
    }
    return d[3];
}

/* Column i of P^j: writes its nonzero run, returns its length. */
static int refine_column(int j, long i, long *first, double *v)
{
    long nf = (1L << j) + 3;
    int len = 0;
    *first = -1;
    long l0 = 2 * i - 7 < 0 ? 0 : 2 * i - 7, l1 = 2 * i + 5 > nf - 1 ? nf - 1 : 2 * i + 5;
    for (long l = l0; l <= l1; l++) {
        if (knot(j, l + 4) <= cknot(j, i) || knot(j, l) >= cknot(j, i + 4))
            continue; /* supports do not overlap */
        rat c = refine_coef(j, i, l);
        if (c.n == 0 && len == 0)
            continue;
        if (len == 0)
            *first = l;
        v[len++] = (double)c.n / (double)c.d;
    }
    while (len > 0 && v[len - 1] == 0.0)
        len--;
    return len;
}

/* -------------------------------------------------- B-splines and Gram */

/* The four level-j B-splines l = r-3..r nonzero at t_r + u in knot interval
 * r (integer units), Cox-de Boor. Knots are taken relative to t_r, so that
 * accuracy does not depend on where the interval lies. */
static void bspline_values(int j, long r, double u, double N[4])
{
    double left[4], right[4];
    long t0 = knot(j, r);
    N[0] = 1.0;
    for (int d = 1; d <= 3; d++) {
        left[d] = u - (double)(knot(j, r + 1 - d) - t0);
        right[d] = (double)(knot(j, r + d) - t0) - u;
        double saved = 0.0;
        for (int s = 0; s < d; s++) {
            double tmp = N[s] / (right[s + 1] + left[d - s]);
            N[s] = saved + right[s + 1] * tmp;
            saved = left[d - s] * tmp;
        }
        N[d] = saved;
    }
}

/* Integral of phi^j_a phi^j_b in integer units (times 2^-j on [0,1]). */
static double gram_unit(int j, long a, long b)
{
    static const double gx[4] = { -0.86113631159405257522, -0.33998104358485626480,
                                  0.33998104358485626480, 0.86113631159405257522 };
    static const double gw[4] = { 0.34785484513745385737, 0.65214515486254614263,
                                  0.65214515486254614263, 0.34785484513745385737 };
    long lo = a > b ? a : b, hi = (a < b ? a : b) + 3;
    double s = 0.0;
    for (long r = lo; r <= hi; r++) {
        long t0 = knot(j, r), t1 = knot(j, r + 1);
        if (t0 == t1)
            continue;
        double acc = 0.0;
        for (int q = 0; q < 4; q++) {
            double N[4];
            bspline_values(j, r, 0.5 * (1.0 + gx[q]), N);
            acc += gw[q] * (N[a - (r - 3)] * N[b - (r - 3)]);
        }
        s += 0.5 * acc;
    }
    return s;
}

/* ------------------------------------------------------------ columns */

typedef struct {
    size_t first;           /* first nonzero row */
    int len;
    const double *v;
    size_t pos;             /* column position in the interleaved [P|Q] */
} colref;

/* The columns of P^j or Q^j: nl explicit columns at the left, nr at the
 * right, and translates of one stencil (2 rows per column) between. */
typedef struct {
    size_t count, nl, nr;
    size_t first[MAXEXPL], pos[MAXEXPL];
    int len[MAXEXPL];
    double v[MAXEXPL][MAXLEN];
    size_t ifirst, ipos;    /* of column nl */
    int ilen;
    double iv[MAXLEN];
} colset;

static MW_ALWAYS_INLINE colref col_get(const colset *s, size_t c)
{
    colref r;
    size_t e = c < s->nl ? c : c >= s->count - s->nr ? s->nl + (c - (s->count - s->nr)) : SIZE_MAX;
    if (e != SIZE_MAX) {
        r.first = s->first[e];
        r.len = s->len[e];
        r.v = s->v[e];
        r.pos = s->pos[e];
    } else {
        r.first = s->ifirst + 2 * (c - s->nl);
        r.len = s->ilen;
        r.v = s->iv;
        r.pos = s->ipos + 2 * (c - s->nl);
    }
    return r;
}

/* Level-(j-1) B-splines that can overlap level-j B-splines a..b: coarse
 * support [2(i-3), 2(i+1)] at most, fine support [a-3, b+1] at most. */
static void coarse_range(int j, long a, long b, long *lo, long *hi)
{
    long nc = (1L << (j - 1)) + 3;
    *lo = (a - 5) / 2 - 1;
    *hi = (b + 7) / 2 + 1;
    if (*lo < 0)
        *lo = 0;
    if (*hi > nc - 1)
        *hi = nc - 1;
}

/* Number of level-(j-1) B-splines whose support overlaps that of level-j
 * B-splines a..b: the orthogonality conditions a wavelet there must meet. */
static long overlap_count(int j, long a, long b)
{
    long cnt = 0, lo, hi;
    coarse_range(j, a, b, &lo, &hi);
    for (long i = lo; i <= hi; i++)
        if (cknot(j, i) < knot(j, b + 4) && cknot(j, i + 4) > knot(j, a))
            cnt++;
    return cnt;
}

/* Null vector of the m x (m+1) matrix M (row stride MAXLEN), by Gaussian
 * elimination with complete pivoting. -1 if M is (numerically) rank
 * deficient, which would make the wavelet not unique. */
static int null_vector(double M[][MAXLEN], int m, double *x)
{
    int perm[MAXLEN];
    for (int c = 0; c <= m; c++)
        perm[c] = c;
    double big = 0.0;
    for (int s = 0; s < m; s++) {
        int pr = s, pc = s;
        for (int r = s; r < m; r++)
            for (int c = s; c <= m; c++)
                if (fabs(M[r][c]) > fabs(M[pr][pc])) {
                    pr = r;
                    pc = c;
                }
        if (s == 0)
            big = fabs(M[pr][pc]);
        if (!(fabs(M[pr][pc]) > 1e-12 * big))
            return -1;
        for (int c = 0; c <= m; c++) {
            double t = M[s][c];
            M[s][c] = M[pr][c];
            M[pr][c] = t;
        }
        for (int r = 0; r < m; r++) {
            double t = M[r][s];
            M[r][s] = M[r][pc];
            M[r][pc] = t;
        }
        int t = perm[s];
        perm[s] = perm[pc];
        perm[pc] = t;
        for (int r = s + 1; r < m; r++) {
            double f = M[r][s] / M[s][s];
            for (int c = s; c <= m; c++)
                M[r][c] -= f * M[s][c];
        }
    }
    double y[MAXLEN];
    y[m] = 1.0;
    for (int s = m - 1; s >= 0; s--) {
        double acc = 0.0;
        for (int c = s + 1; c <= m; c++)
            acc += M[s][c] * y[c];
        y[s] = -acc / M[s][s];
    }
    for (int c = 0; c <= m; c++)
        x[perm[c]] = y[c];
    return 0;
}

/* The minimal-support wavelet of level j starting at B-spline a: fills
 * *b and v[0 .. b-a], normalised. Returns the length, -1 on failure. */
static int wavelet_column(int j, const colset *P, long a, long *b, double *v)
{
    long nf = (1L << j) + 3;
    long e = a;
    while (e < nf && e - a + 1 <= overlap_count(j, a, e))
        e++;
    int L = (int)(e - a + 1);
    if (e >= nf || L > MAXLEN - 1)
        return -1;
    *b = e;

    /* Gram entries of the B-splines under the window and its neighbours. */
    long g0 = a - 3 < 0 ? 0 : a - 3, g1 = e + 3 >= nf ? nf - 1 : e + 3;
    double G[MAXLEN + 6][7];
    for (long r = g0; r <= g1; r++)
        for (int d = -3; d <= 3; d++) {
            long l = r + d;
            G[r - g0][d + 3] = l >= 0 && l < nf ? gram_unit(j, r, l) : 0.0;
        }

    /* M = (P^T G) restricted to the coarse B-splines overlapping the window. */
    double M[MAXLEN][MAXLEN];
    long ilo, ihi;
    coarse_range(j, a, e, &ilo, &ihi);
    int m = 0;
    for (long i = ilo; i <= ihi; i++) {
        if (!(cknot(j, i) < knot(j, e + 4) && cknot(j, i + 4) > knot(j, a)))
            continue;
        colref pc = col_get(P, (size_t)i);
        for (long l = a; l <= e; l++) {
            double s = 0.0;
            for (int t = 0; t < pc.len; t++) {
                long r = (long)pc.first + t;
                if (r - l >= -3 && r - l <= 3 && r >= g0 && r <= g1)
                    s += pc.v[t] * G[r - g0][l - r + 3];
            }
            M[m][l - a] = s;
        }
        m++;
    }
    if (m != L - 1 || null_vector(M, m, v) < 0)
        return -1;

    /* Unit L2 norm on [0,1]: v^T G v = 2^j in integer units. */
    double nrm = 0.0, vmax = 0.0;
    for (int x = 0; x < L; x++) {
        for (int y = 0; y < L; y++)
            if (x - y >= -3 && x - y <= 3)
                nrm += v[x] * v[y] * G[a + x - g0][y - x + 3];
        if (fabs(v[x]) > fabs(vmax))
            vmax = v[x];
    }
    double s = sqrt(ldexp(1.0, j) / nrm);
    if (vmax < 0)
        s = -s;
    for (int x = 0; x < L; x++)
        v[x] *= s;
    return L;
}

/* Explicit column dst of a colset as the mirror image (x -> 1-x) of src. */
static void mirror_column(colset *s, size_t dst, size_t src, size_t nrows)
{
    s->len[dst] = s->len[src];
    s->first[dst] = nrows - s->first[src] - (size_t)s->len[src];
    for (int t = 0; t < s->len[src]; t++)
        s->v[dst][t] = s->v[src][s->len[src] - 1 - t];
}

typedef struct {
    int j;
    size_t n, nc, nw;       /* fine B-splines, coarse B-splines, wavelets */
    colset P, Q;
    size_t zl, zr;          /* interleave zones at each end with a table */
    size_t prow[16];        /* layout row of the column at position p < zl */
} levcols;

static size_t mirror_row(const levcols *c, size_t row)
{
    return row < c->nc ? c->nc - 1 - row : c->n + c->nc - 1 - row;
}

/* Layout row (c^(j-1)_i -> i, d^(j-1)_k -> nc + k) of position p. */
static MW_ALWAYS_INLINE size_t pos_row(const levcols *c, size_t p)
{
    if (p < c->zl)
        return c->prow[p];
    if (p >= c->n - c->zr)
        return mirror_row(c, c->prow[c->n - 1 - p]);
    return p & 1 ? (p + 1) / 2 : c->nc + (p - 2) / 2;
}

/* P^j and Q^j for level j >= 1, with the interleaving order. */
static int build_columns(int j, levcols *c)
{
    memset(c, 0, sizeof(*c));
    c->j = j;
    c->n = ((size_t)1 << j) + 3;
    c->nc = ((size_t)1 << (j - 1)) + 3;
    c->nw = (size_t)1 << (j - 1);
    colset *P = &c->P, *Q = &c->Q;
    P->count = c->nc;
    Q->count = c->nw;
    long fst;
    if (j <= 3) {
        /* Small levels: every column explicit. */
        P->nl = P->count;
        for (size_t i = 0; i < P->count; i++) {
            P->len[i] = refine_column(j, (long)i, &fst, P->v[i]);
            P->first[i] = (size_t)fst;
        }
        Q->nl = Q->count;
        size_t half = (Q->count + 1) / 2;
        for (size_t k = 0; k < half; k++) {
            long b;
            int len = wavelet_column(j, P, (long)k, &b, Q->v[k]);
            if (len < 0)
                return -1;
            Q->len[k] = len;
            Q->first[k] = k;
        }
        if (Q->count & 1) { /* j = 1: the one wavelet is symmetric */
            size_t k = Q->count / 2;
            for (int t = 0; t < Q->len[k] / 2; t++) {
                double m = 0.5 * (Q->v[k][t] + Q->v[k][Q->len[k] - 1 - t]);
                Q->v[k][t] = Q->v[k][Q->len[k] - 1 - t] = m;
            }
        }
        for (size_t k = half; k < Q->count; k++)
            mirror_column(Q, k, Q->count - 1 - k, c->n);
        /* Interleave by centre (first + last), P before Q on a tie. */
        size_t key[MAXEXPL * 2], who[MAXEXPL * 2], cnt = 0;
        for (size_t i = 0; i < P->count; i++) {
            key[cnt] = 4 * (2 * P->first[i] + (size_t)P->len[i] - 1);
            who[cnt++] = i;
        }
        for (size_t k = 0; k < Q->count; k++) {
            key[cnt] = 4 * (2 * Q->first[k] + (size_t)Q->len[k] - 1) + 1;
            who[cnt++] = c->nc + k;
        }
        for (size_t s = 1; s < cnt; s++)
            for (size_t t = s; t > 0 && key[t - 1] > key[t]; t--) {
                size_t tk = key[t], tw = who[t];
                key[t] = key[t - 1];
                who[t] = who[t - 1];
                key[t - 1] = tk;
                who[t - 1] = tw;
            }
        for (size_t p = 0; p < cnt; p++) {
            c->prow[p] = who[p];
            if (who[p] < c->nc)
                P->pos[who[p]] = p;
            else
                Q->pos[who[p] - c->nc] = p;
        }
        c->zl = c->n;
        c->zr = 0;
        return 0;
    }

    /* j >= 4: P columns 0..3 and Q columns 0..2 explicit at the left, their
     * mirror images at the right, translates of P column 3 and Q column 3
     * between. */
    P->nl = P->nr = 4;
    for (size_t i = 0; i < 4; i++) {
        P->len[i] = refine_column(j, (long)i, &fst, P->v[i]);
        P->first[i] = (size_t)fst;
    }
    for (size_t i = 0; i < 4; i++)
        mirror_column(P, 4 + i, 3 - i, c->n);
    P->ilen = P->len[3];
    memcpy(P->iv, P->v[3], sizeof(P->iv));
    P->ifirst = P->first[3] + 2;

    Q->nl = Q->nr = 3;
    for (size_t k = 0; k < 4; k++) {
        long a = (long)k > 2 * (long)k - 3 ? (long)k : 2 * (long)k - 3, b;
        double *dst = k < 3 ? Q->v[k] : Q->iv;
        int len = wavelet_column(j, P, a, &b, dst);
        if (len < 0)
            return -1;
        if (k < 3) {
            Q->len[k] = len;
            Q->first[k] = (size_t)a;
        } else {
            Q->ilen = len;
            Q->ifirst = (size_t)a;
        }
    }
    /* The interior wavelet is symmetric; make it exactly so. */
    for (int t = 0; t < Q->ilen / 2; t++) {
        double m = 0.5 * (Q->iv[t] + Q->iv[Q->ilen - 1 - t]);
        Q->iv[t] = Q->iv[Q->ilen - 1 - t] = m;
    }
    for (size_t k = 0; k < 3; k++)
        mirror_column(Q, 3 + k, 2 - k, c->n);

    /* Positions: left P0 P1 P2 Q0 P3 Q1 Q2, then P_i at 2i-1 and Q_k at
     * 2k+2 (each column's centre row), mirrored at the right. */
    static const size_t ppos[4] = { 0, 1, 2, 4 }, qpos[3] = { 3, 5, 6 };
    for (size_t i = 0; i < 4; i++) {
        P->pos[i] = ppos[i];
        P->pos[4 + i] = c->n - 1 - ppos[3 - i];
        c->prow[ppos[i]] = i;
    }
    for (size_t k = 0; k < 3; k++) {
        Q->pos[k] = qpos[k];
        Q->pos[3 + k] = c->n - 1 - qpos[2 - k];
        c->prow[qpos[k]] = c->nc + k;
    }
    P->ipos = 7;
    Q->ipos = 8;
    c->zl = c->zr = 7;
    return 0;
}

/* ------------------------------------------------- per-level operators */

/* Stored rows: [0, nl) as they are, then one period of two rows standing
 * for every row up to n - nr, then the last nr rows. */
typedef struct {
    size_t n, nl, nr;
} rowmap;

static MW_ALWAYS_INLINE size_t rowmap_idx(const rowmap *m, size_t r)
{
    if (r < m->nl)
        return r;
    if (r >= m->n - m->nr)
        return m->nl + 2 + (r - (m->n - m->nr));
    return m->nl + ((r - m->nl) & 1);
}

typedef struct {            /* nonzeros of one row of the interleaved [P|Q] */
    int cnt;
    signed char off[BW];    /* column position - row */
    double v[BW];
} arow;

typedef struct {            /* row k of the LU factors */
    double l[BAND];         /* L(k, k-BAND+t) */
    double u[BAND + 1];     /* U(k, k+t) */
    double inv;             /* 1 / U(k, k) */
} lurow;

typedef struct {
    levcols c;
    rowmap amap, lumap;
    arow *a;
    lurow *lu;
} level;

struct mw_bspline {
    int J;
    int j0; /* coarsest level: analysis stops there */
    level lev[MW_BSPLINE_MAX_LEVEL + 1];
};

/* Row r of the interleaved [P|Q], sparse, by ascending column position. */
static int build_arow(const levcols *c, size_t r, arow *out)
{
    out->cnt = 0;
    long lo = (long)r / 2 - 6, hi = (long)r / 2 + 6;
    for (int which = 0; which < 2; which++) {
        const colset *s = which ? &c->Q : &c->P;
        for (long i = lo < 0 ? 0 : lo; i <= hi && i < (long)s->count; i++) {
            colref cr = col_get(s, (size_t)i);
            if (r < cr.first || r >= cr.first + (size_t)cr.len)
                continue;
            long off = (long)cr.pos - (long)r;
            if (off < -BAND || off > BAND || out->cnt >= BW)
                return -1;
            int t = out->cnt++;
            while (t > 0 && out->off[t - 1] > off) {
                out->off[t] = out->off[t - 1];
                out->v[t] = out->v[t - 1];
                t--;
            }
            out->off[t] = (signed char)off;
            out->v[t] = cr.v[r - cr.first];
        }
    }
    return 0;
}

/* Every column lies within the band and is seen by build_arow's window. */
static int check_band(const levcols *c)
{
    for (int which = 0; which < 2; which++) {
        const colset *s = which ? &c->Q : &c->P;
        size_t ncheck = s->nl + s->nr + 1;
        for (size_t e = 0; e < ncheck && e < s->count; e++) {
            size_t i = e < s->nl ? e : e == s->nl + s->nr ? s->nl : s->count - s->nr + (e - s->nl);
            if (i >= s->count)
                continue;
            colref cr = col_get(s, i);
            for (int t = 0; t < cr.len; t++) {
                long r = (long)cr.first + t;
                if (labs((long)cr.pos - r) > BAND || labs((long)i - r / 2) > 5)
                    return -1;
            }
        }
    }
    /* Column first rows must rise by at least one (mw_bspline_basis works
     * in place on that). */
    for (size_t i = 1; i < c->P.count; i++)
        if (col_get(&c->P, i).first <= col_get(&c->P, i - 1).first)
            return -1;
    return 0;
}

/* The dense band of row r: a[t] = A(r, r - BAND + t). */
static void arow_dense(const level *L, size_t r, double a[BW])
{
    const arow *ar = &L->a[rowmap_idx(&L->amap, r)];
    for (int t = 0; t < BW; t++)
        a[t] = 0.0;
    for (int t = 0; t < ar->cnt; t++)
        a[ar->off[t] + BAND] = ar->v[t];
}

/* Doolittle row k, from A's row and the factor rows above (through lumap). */
static int factor_row(const level *L, size_t k, lurow *out)
{
    size_t n = L->c.n;
    double a[BW];
    arow_dense(L, k, a);
    memset(out, 0, sizeof(*out));
    for (int t = 0; t < BAND; t++) {
        long p = (long)k - BAND + t;
        if (p < 0)
            continue;
        double s = a[t];
        for (long q = p - BAND > (long)k - BAND ? p - BAND : (long)k - BAND; q < p; q++) {
            if (q < 0)
                continue;
            const lurow *uq = &L->lu[rowmap_idx(&L->lumap, (size_t)q)];
            s -= out->l[q - ((long)k - BAND)] * uq->u[p - q];
        }
        out->l[t] = s / L->lu[rowmap_idx(&L->lumap, (size_t)p)].u[0];
    }
    for (int t = 0; t <= BAND; t++) {
        size_t p = k + (size_t)t;
        if (p >= n)
            break;
        double s = a[BAND + t];
        for (long q = (long)k - BAND + t; q < (long)k; q++) {
            if (q < 0)
                continue;
            const lurow *uq = &L->lu[rowmap_idx(&L->lumap, (size_t)q)];
            s -= out->l[q - ((long)k - BAND)] * uq->u[(long)p - q];
        }
        out->u[t] = s;
    }
    if (!(fabs(out->u[0]) > 0.0) || !isfinite(out->u[0]))
        return -1;
    out->inv = 1.0 / out->u[0];
    return 0;
}

static int build_level(int j, level *L)
{
    if (build_columns(j, &L->c) < 0 || check_band(&L->c) < 0)
        return -1;
    size_t n = L->c.n;

    /* A: explicit for small levels; ends and one period otherwise. */
    if (n >= 4 * ZONE) {
        L->amap.n = n;
        L->amap.nl = L->amap.nr = ZONE;
    } else {
        L->amap.n = L->amap.nl = n;
        L->amap.nr = 0;
    }
    size_t na = L->amap.nl + (L->amap.nr ? 2 + L->amap.nr : 0);
    L->a = malloc(na * sizeof(*L->a));
    if (!L->a)
        return -1;
    for (size_t s = 0; s < na; s++) {
        size_t r = s < L->amap.nl + 2 || !L->amap.nr ? s : n - L->amap.nr + (s - L->amap.nl - 2);
        if (build_arow(&L->c, r, &L->a[s]) < 0)
            return -1;
    }

    /* LU, stopping once the factor rows have become periodic. */
    size_t cap = n < 256 ? n : 256, cnt = 0;
    L->lu = malloc(cap * sizeof(*L->lu));
    if (!L->lu)
        return -1;
    L->lumap.n = L->lumap.nl = n;
    L->lumap.nr = 0;
    int run = 0;
    size_t k = 0;
    for (; k < n; k++) {
        if (cnt == cap) {
            cap = 2 * cap < n ? 2 * cap : n;
            lurow *t = realloc(L->lu, cap * sizeof(*t));
            if (!t)
                return -1;
            L->lu = t;
        }
        if (factor_row(L, k, &L->lu[cnt]) < 0)
            return -1;
        cnt++;
        int periodic_a = L->amap.nr && k >= L->amap.nl + 2 && k < n - L->amap.nr;
        if (periodic_a && memcmp(&L->lu[k], &L->lu[k - 2], sizeof(lurow)) == 0)
            run++;
        else
            run = 0;
        if (run > BAND)
            break;
    }
    if (k < n) {
        /* Rows k-1, k repeat until A stops being periodic at n - nr. */
        L->lumap.nl = k - 1;
        L->lumap.nr = L->amap.nr;
        size_t total = L->lumap.nl + 2 + L->lumap.nr;
        lurow *t = realloc(L->lu, total * sizeof(*t));
        if (!t)
            return -1;
        L->lu = t;
        cnt = L->lumap.nl + 2;
        for (size_t r = n - L->lumap.nr; r < n; r++)
            if (factor_row(L, r, &L->lu[cnt++]) < 0)
                return -1;
    }
    return 0;
}

/* --------------------------------------------------------------- API */

int mw_bspline_level_for(size_t n)
{
    for (int J = 0; J <= MW_BSPLINE_MAX_LEVEL; J++)
        if (mw_bspline_length(J) >= n)
            return J;
    return -1;
}

int mw_bspline_create(mw_bspline **out, int J, int j0)
{
    if (!out)
        return -1;
    *out = NULL;
    if (J < 0 || J > MW_BSPLINE_MAX_LEVEL || j0 < 0 || j0 > J)
        return -1;
    mw_bspline *b = calloc(1, sizeof(*b));
    if (!b)
        return -1;
    b->J = J;
    b->j0 = j0;
    for (int j = j0 + 1; j <= J; j++)
        if (build_level(j, &b->lev[j]) < 0) {
            mw_bspline_destroy(&b);
            return -1;
        }
    *out = b;
    return 0;
}

void mw_bspline_destroy(mw_bspline **pb)
{
    if (!pb || !*pb)
        return;
    mw_bspline *b = *pb;
    for (int j = 1; j <= MW_BSPLINE_MAX_LEVEL; j++) {
        free(b->lev[j].a);
        free(b->lev[j].lu);
    }
    free(b);
    *pb = NULL;
}

int mw_bspline_levels(const mw_bspline *b) { return b ? b->J : -1; }

int mw_bspline_coarsest(const mw_bspline *b) { return b ? b->j0 : -1; }

/* ----------------------------------------------------- block kernels */

/* One channel block of w channels: X rows at stride xs, B is n_J x w. Each
 * channel sees the same operations in the same order whatever w is, so
 * results do not depend on how the caller blocks its channels. */
static MW_ALWAYS_INLINE void analyze_block(const mw_bspline *b, double *X, size_t xs,
                                           double *restrict B, size_t w)
{
    for (int j = b->J; j > b->j0; j--) {
        const level *L = &b->lev[j];
        size_t n = L->c.n;
        for (size_t k = 0; k < n; k++) {
            const lurow *f = &L->lu[rowmap_idx(&L->lumap, k)];
            double *restrict y = B + k * w;
            const double *restrict x = X + k * xs;
            if (k >= BAND) {
                const double *restrict y5 = y - 5 * w, *restrict y4 = y - 4 * w;
                const double *restrict y3 = y - 3 * w, *restrict y2 = y - 2 * w;
                const double *restrict y1 = y - w;
                double l0 = f->l[0], l1 = f->l[1], l2 = f->l[2], l3 = f->l[3], l4 = f->l[4];
                for (size_t c = 0; c < w; c++)
                    y[c] = x[c] - l0 * y5[c] - l1 * y4[c] - l2 * y3[c] - l3 * y2[c] -
                           l4 * y1[c];
            } else {
                for (size_t c = 0; c < w; c++)
                    y[c] = x[c];
                for (int t = BAND - (int)k; t < BAND; t++) {
                    const double *restrict yp = B + (k - BAND + (size_t)t) * w;
                    double l = f->l[t];
                    for (size_t c = 0; c < w; c++)
                        y[c] = y[c] - l * yp[c];
                }
            }
        }
        for (size_t k = n; k-- > 0;) {
            const lurow *f = &L->lu[rowmap_idx(&L->lumap, k)];
            double *restrict y = B + k * w;
            double *restrict x = X + pos_row(&L->c, k) * xs;
            double inv = f->inv;
            if (k + BAND < n) {
                const double *restrict y1 = y + w, *restrict y2 = y + 2 * w;
                const double *restrict y3 = y + 3 * w, *restrict y4 = y + 4 * w;
                const double *restrict y5 = y + 5 * w;
                double u1 = f->u[1], u2 = f->u[2], u3 = f->u[3], u4 = f->u[4], u5 = f->u[5];
                for (size_t c = 0; c < w; c++) {
                    double v = (y[c] - u5 * y5[c] - u4 * y4[c] - u3 * y3[c] - u2 * y2[c] -
                                u1 * y1[c]) *
                               inv;
                    y[c] = v;
                    x[c] = v;
                }
            } else {
                for (size_t t = n - 1 - k; t >= 1; t--) {
                    const double *restrict yp = y + t * w;
                    double u = f->u[t];
                    for (size_t c = 0; c < w; c++)
                        y[c] = y[c] - u * yp[c];
                }
                for (size_t c = 0; c < w; c++) {
                    double v = y[c] * inv;
                    y[c] = v;
                    x[c] = v;
                }
            }
        }
    }
}

static MW_ALWAYS_INLINE void synthesize_block(const mw_bspline *b, double *X, size_t xs,
                                              double *restrict B, size_t w)
{
    for (int j = b->j0 + 1; j <= b->J; j++) {
        const level *L = &b->lev[j];
        size_t n = L->c.n;
        for (size_t p = 0; p < n; p++) {
            const double *restrict x = X + pos_row(&L->c, p) * xs;
            double *restrict y = B + p * w;
            for (size_t c = 0; c < w; c++)
                y[c] = x[c];
        }
        for (size_t r = 0; r < n; r++) {
            const arow *ar = &L->a[rowmap_idx(&L->amap, r)];
            double *restrict x = X + r * xs;
            const double *y[BW];
            for (int t = 0; t < ar->cnt; t++)
                y[t] = B + (size_t)((long)r + ar->off[t]) * w;
            /* Terms in order, up to four per pass: the same sums, left to
             * right, as one term at a time (mw_bspline_basis relies on it). */
            int t = 0;
            for (size_t c = 0; c < w; c++)
                x[c] = 0.0;
            for (; t + 4 <= ar->cnt; t += 4) {
                const double *restrict ya = y[t], *restrict yb = y[t + 1];
                const double *restrict yc = y[t + 2], *restrict yd = y[t + 3];
                double va = ar->v[t], vb = ar->v[t + 1], vc = ar->v[t + 2], vd = ar->v[t + 3];
                for (size_t c = 0; c < w; c++)
                    x[c] = x[c] + va * ya[c] + vb * yb[c] + vc * yc[c] + vd * yd[c];
            }
            for (; t + 2 <= ar->cnt; t += 2) {
                const double *restrict ya = y[t], *restrict yb = y[t + 1];
                double va = ar->v[t], vb = ar->v[t + 1];
                for (size_t c = 0; c < w; c++)
                    x[c] = x[c] + va * ya[c] + vb * yb[c];
            }
            if (t < ar->cnt) {
                const double *restrict ya = y[t];
                double va = ar->v[t];
                for (size_t c = 0; c < w; c++)
                    x[c] = x[c] + va * ya[c];
            }
        }
    }
}

static void analyze_fixed(const mw_bspline *b, double *X, size_t xs, double *B)
{
    analyze_block(b, X, xs, B, CB);
}

static void analyze_var(const mw_bspline *b, double *X, size_t xs, double *B, size_t w)
{
    analyze_block(b, X, xs, B, w);
}

static void synthesize_fixed(const mw_bspline *b, double *X, size_t xs, double *B)
{
    synthesize_block(b, X, xs, B, CB);
}

static void synthesize_var(const mw_bspline *b, double *X, size_t xs, double *B, size_t w)
{
    synthesize_block(b, X, xs, B, w);
}

void mw_bspline_analyze(const mw_bspline *b, double *x, size_t nch, size_t stride,
                        double *scratch)
{
    if (!b || b->J == b->j0 || nch == 0)
        return;
    size_t c0 = 0;
    for (; c0 + CB <= nch; c0 += CB)
        analyze_fixed(b, x + c0, stride, scratch);
    if (c0 < nch)
        analyze_var(b, x + c0, stride, scratch, nch - c0);
}

void mw_bspline_synthesize(const mw_bspline *b, double *x, size_t nch, size_t stride,
                           double *scratch)
{
    if (!b || b->J == b->j0 || nch == 0)
        return;
    size_t c0 = 0;
    for (; c0 + CB <= nch; c0 += CB)
        synthesize_fixed(b, x + c0, stride, scratch);
    if (c0 < nch)
        synthesize_var(b, x + c0, stride, scratch, nch - c0);
}

/* ---------------------------------------------------------------- basis */

/* Synthesis of one unit coefficient over the rows it can reach, level by
 * level through P, in place (P's first rows rise by at least one per
 * column, so writing row q downwards never clobbers a value still to be
 * read). The sums run in the same order as mw_bspline_synthesize, so the
 * weights are bit for bit the samples full synthesis gives. An out-of-range
 * row gives the empty range first = 1, last = 0. */
void mw_bspline_basis(const mw_bspline *b, size_t row, double *out, size_t *first,
                      size_t *last)
{
    *first = 1;
    *last = 0;
    if (!b || row >= mw_bspline_length(b->J))
        return;
    int lo;
    size_t s, len;
    if (row < mw_bspline_length(b->j0)) {
        lo = b->j0;
        s = row;
        len = 1;
        out[0] = 1.0;
    } else {
        lo = b->j0 + 1;
        while (mw_bspline_length(lo) <= row)
            lo++;
        const levcols *c = &b->lev[lo].c;
        colref q = col_get(&c->Q, row - mw_bspline_length(lo - 1));
        s = q.first;
        len = (size_t)q.len;
        memcpy(out, q.v, len * sizeof(*out));
    }
    for (int j = lo + 1; j <= b->J; j++) {
        const colset *P = &b->lev[j].c.P;
        size_t e = s + len - 1;
        colref cs = col_get(P, s), ce = col_get(P, e);
        size_t ns = cs.first, ne = ce.first + (size_t)ce.len - 1;
        for (size_t r = ne + 1; r-- > ns;) {
            long i0 = (long)r / 2 - 6, i1 = (long)r / 2 + 6;
            if (i0 < (long)s)
                i0 = (long)s;
            if (i1 > (long)e)
                i1 = (long)e;
            double acc = 0.0;
            for (long i = i0; i <= i1; i++) {
                colref pc = col_get(P, (size_t)i);
                if (r >= pc.first && r < pc.first + (size_t)pc.len)
                    acc = acc + pc.v[r - pc.first] * out[(size_t)i - s];
            }
            out[r - ns] = acc;
        }
        s = ns;
        len = ne - ns + 1;
    }
    size_t a = 0;
    while (a < len && out[a] == 0.0)
        a++;
    while (len > a && out[len - 1] == 0.0)
        len--;
    if (a == len)
        return; /* cannot happen: every basis function is nonzero */
    if (a)
        memmove(out, out + a, (len - a) * sizeof(*out));
    *first = s + a;
    *last = s + len - 1;
}

/* --------------------------------------------------------- dense (tests) */

void mw_bspline_dense_P(int j, double *out)
{
    levcols c;
    if (j < 1 || j > MW_BSPLINE_MAX_LEVEL || build_columns(j, &c) < 0)
        return;
    memset(out, 0, c.n * c.nc * sizeof(*out));
    for (size_t i = 0; i < c.nc; i++) {
        colref cr = col_get(&c.P, i);
        for (int t = 0; t < cr.len; t++)
            out[(cr.first + (size_t)t) * c.nc + i] = cr.v[t];
    }
}

void mw_bspline_dense_Q(int j, double *out)
{
    levcols c;
    if (j < 1 || j > MW_BSPLINE_MAX_LEVEL || build_columns(j, &c) < 0)
        return;
    memset(out, 0, c.n * c.nw * sizeof(*out));
    for (size_t k = 0; k < c.nw; k++) {
        colref cr = col_get(&c.Q, k);
        for (int t = 0; t < cr.len; t++)
            out[(cr.first + (size_t)t) * c.nw + k] = cr.v[t];
    }
}

void mw_bspline_dense_gram(int j, double *out)
{
    if (j < 0 || j > MW_BSPLINE_MAX_LEVEL)
        return;
    long n = (1L << j) + 3;
    double h = ldexp(1.0, -j);
    for (long r = 0; r < n; r++)
        for (long l = 0; l < n; l++)
            out[r * n + l] = labs(r - l) <= 3 ? h * gram_unit(j, r, l) : 0.0;
}
