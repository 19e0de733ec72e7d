/*
 * The paper's experiment: a disc of fabric dropped onto a round table.
 *
 * Model: extended position-based dynamics with small steps (one constraint
 * pass per substep, many substeps), in double precision:
 * - stretch: one distance constraint per mesh edge, inextensible in tension
 *   (zero compliance: as stiff as the substep allows) and soft in compression,
 *   because fabric buckles instead of pushing back. Fully stiff compression
 *   also fights the bending term in the compressed, folded skirt and can keep
 *   it fluttering forever;
 * - bending: one linear "hinge" constraint per interior edge. For a flat rest
 *   state, sum_i K_i x_i over the edge's four vertices vanishes for every
 *   rigid motion and measures the curvature across the edge, so its
 *   compliance comes from a physical bending rigidity and stays consistent
 *   across resolutions;
 * - air drag as velocity damping; contacts with the ground and the cylinder
 *   (flat cap, a rim rounded to 4 mm, side), all grown by a thickness, with
 *   Coulomb friction.
 * Constraints are projected in a fixed colour order (no two of a colour share
 * a vertex), so the Gauss-Seidel sweep is the same on every run, and the
 * processor can overlap consecutive projections. The step is fixed in
 * simulated seconds (a multiple of 1/100 s), so frames sample the same motion
 * at any frame rate. One thread, no randomness: the same arguments give the
 * same floats.
 *
 * The mesh is a disc of concentric rings: ring k of N has 6k vertices on the
 * circle of radius R k / N, a hexagonal lattice bent onto circles, so
 * triangles are close to equilateral and the boundary lies on the circle.
 */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "meshwave/meshwave.h"
#include "sim/sim_internal.h"

#define GRAVITY 9.81
#define AREAL_DENSITY 0.2       /* kg / m^2, a cotton sheet */
#define BENDING_RIGIDITY 4e-6   /* N m: a bending length (D / rho g)^(1/3) of 1.3 cm */
#define COMPRESSION 0.3         /* fraction of a compressed edge's error removed: fabric buckles */
#define AIR_DAMPING 2.0         /* 1 / s, on velocity */
#define FRICTION_STATIC 0.6
#define FRICTION_KINETIC 0.4
#define MAX_RINGS 2400u         /* 1 + 3 N (N + 1) vertices: about 17.3 M */

/* Constraint data is in floats: at 100 k vertices a substep streams through
 * it from memory, so halving its size shortens every substep. Positions stay
 * double. */
typedef struct cloth_edge {
    uint32_t v[2];
    float rest;
    float sa; /* w_a / (w_a + w_b); the other end takes 1 - sa */
} cloth_edge;

typedef struct cloth_hinge {
    uint32_t v[4];
    float k[4]; /* C = sum_i k_i x_i, evaluated as sum_{i>0} k_i (x_i - x_0) */
    float c[4]; /* x_i -= c_i C: w_i k_i / (sum w k^2 + compliance / dt^2) */
} cloth_hinge;

struct mw_cloth {
    uint32_t nv, nt, ne, nh, rings;
    uint32_t *tri;
    double *x, *xp, *v, *w; /* positions, at substep start, velocities; inverse masses */
    cloth_edge *edges;
    cloth_hinge *hinges;
    uint32_t sps;           /* substeps per simulated second */
    double dt, damp, fps;
    uint64_t frame, step;
};

static uint64_t ring_vertices(uint64_t n)
{
    return 1 + 3 * n * (n + 1);
}

/* The ring count whose vertex count is closest to resolution. */
static uint32_t rings_for(uint32_t resolution)
{
    uint32_t n = 2;
    while (n < MAX_RINGS && ring_vertices(n + 1) <= resolution)
        n++;
    if (n < MAX_RINGS) {
        uint64_t lo = ring_vertices(n), hi = ring_vertices(n + 1);
        if (resolution > lo && hi - resolution < resolution - lo)
            n++;
    }
    return n;
}

static uint32_t ring_start(uint32_t k)
{
    return k == 0 ? 0 : 1 + 3 * k * (k - 1);
}

static void build_disc(mw_cloth *c)
{
    const uint32_t n = c->rings;
    const double pi = 3.14159265358979323846;
    double *x = c->x;

    x[0] = 0.0;
    x[1] = MW_CLOTH_START_Y;
    x[2] = 0.0;
    for (uint32_t k = 1; k <= n; k++) {
        const uint32_t s = ring_start(k), m = 6 * k;
        const double r = MW_CLOTH_RADIUS * k / n;
        for (uint32_t j = 0; j < m; j++) {
            const double a = 2.0 * pi * j / m;
            /* (u, v) = (x, -z) is counter-clockwise seen from above (+y). */
            x[3 * (s + j) + 0] = r * cos(a);
            x[3 * (s + j) + 1] = MW_CLOTH_START_Y;
            x[3 * (s + j) + 2] = -r * sin(a);
        }
    }

    /* Between rings k-1 and k, walk both by angle and always advance the one
     * whose next vertex comes first: 6(k-1) + 6k triangles, 6 N^2 in all. */
    uint32_t *t = c->tri;
    for (uint32_t k = 1; k <= n; k++) {
        const uint32_t sa = ring_start(k - 1), na = k == 1 ? 1 : 6 * (k - 1);
        const uint32_t sb = ring_start(k), nb = 6 * k;
        uint32_t i = 0, j = 0;
        while (i < (k == 1 ? 0 : na) || j < nb) {
            int outer;
            if (k == 1 || i == na)
                outer = 1;
            else if (j == nb)
                outer = 0;
            else /* compare (i + 1) / na with (j + 1) / nb exactly */
                outer = (uint64_t)(j + 1) * na <= (uint64_t)(i + 1) * nb;
            if (outer) {
                *t++ = sa + i % na;
                *t++ = sb + j;
                *t++ = sb + (j + 1) % nb;
                j++;
            } else {
                *t++ = sa + i;
                *t++ = sb + j % nb;
                *t++ = sa + (i + 1) % na;
                i++;
            }
        }
    }
}

static double tri_area_xz(const double *x, uint32_t a, uint32_t b, uint32_t d)
{
    const double ux = x[3 * b] - x[3 * a], uz = x[3 * b + 2] - x[3 * a + 2];
    const double vx = x[3 * d] - x[3 * a], vz = x[3 * d + 2] - x[3 * a + 2];
    return 0.5 * fabs(ux * vz - uz * vx);
}

/* Signed area of the triangle (p, q, r) in the rest plane (u, v) = (x, -z). */
static double sarea(const double *p, const double *q, const double *r)
{
    return 0.5 * ((q[0] - p[0]) * (-(r[2] - p[2])) - (-(q[2] - p[2])) * (r[0] - p[0]));
}

/*
 * The hinge over edge (a, b) with opposite vertices c and d. K spans the null
 * space of [1; u; v] on the four rest points, so sum K_i x_i is zero for any
 * affine image of the flat hinge (rigid motions included); each K_i is, up to
 * sign, the area of the triangle of the other three. Scaled so that bending
 * across the edge with curvature kappa gives |C| = kappa.
 */
static int make_hinge(cloth_hinge *h, const double *x, const double *w, uint32_t a,
                      uint32_t b, uint32_t c, uint32_t d, double dt)
{
    const double *p[4] = { x + 3 * a, x + 3 * b, x + 3 * c, x + 3 * d };
    double k[4];
    k[0] = -sarea(p[1], p[2], p[3]);
    k[1] = sarea(p[0], p[2], p[3]);
    k[2] = -sarea(p[0], p[1], p[3]);
    k[3] = sarea(p[0], p[1], p[2]);

    double eu = p[1][0] - p[0][0], ev = -(p[1][2] - p[0][2]);
    const double el = sqrt(eu * eu + ev * ev);
    if (el <= 0.0)
        return 0;
    eu /= el;
    ev /= el;
    double s = 0.0;
    for (int i = 0; i < 4; i++) {
        const double du = p[i][0] - p[0][0], dv = -(p[i][2] - p[0][2]);
        const double dn = du * -ev + dv * eu; /* distance across the edge */
        s += k[i] * dn * dn;
    }
    s *= 0.5;
    if (!(fabs(s) > 0.0))
        return 0;

    /* Energy 3/2 D A_e C^2 with A_e a third of the two triangles: on a regular
     * lattice the three edge directions then add up to the continuum's
     * D kappa^2 / 2 per unit area for any bending direction. */
    const double area_e = (tri_area_xz(x, a, b, c) + tri_area_xz(x, a, b, d)) / 3.0;
    const double compliance = 1.0 / (3.0 * BENDING_RIGIDITY * area_e);
    const uint32_t vi[4] = { a, b, c, d };
    double den = 0.0;
    for (int i = 0; i < 4; i++) {
        k[i] /= s;
        den += w[vi[i]] * k[i] * k[i];
    }
    den += compliance / (dt * dt);
    for (int i = 0; i < 4; i++) {
        h->v[i] = vi[i];
        h->k[i] = (float)k[i];
        h->c[i] = (float)(w[vi[i]] * k[i] / den);
    }
    return 1;
}

/*
 * Reorders constraints by colour: a greedy colouring in which no two
 * constraints of one colour share a vertex, then a stable sort by colour.
 * Consecutive projections are then independent, so the processor overlaps
 * them instead of waiting on each, and the Gauss-Seidel sweep stays a fixed
 * order. Past 63 colours (not reached by this mesh) the rest share the last one.
 */
static int color_sort(void *items, uint32_t count, size_t size, uint32_t nv,
                      const uint32_t *(*verts)(const void *item, int *n))
{
    enum { COLORS = 64 };
    uint64_t *used = calloc(nv ? nv : 1, sizeof(*used));
    uint8_t *color = mw_sim_alloc_array(count, 1);
    unsigned char *sorted = mw_sim_alloc_array(count, size);
    uint32_t pos[COLORS + 1] = { 0 };
    int ret = MW_ENOMEM;
    if (!used || !color || !sorted)
        goto done;
    unsigned char *base = items;
    for (uint32_t i = 0; i < count; i++) {
        int n;
        const uint32_t *v = verts(base + i * size, &n);
        uint64_t m = 0;
        for (int j = 0; j < n; j++)
            m |= used[v[j]];
        int k = 0;
        while (k < COLORS - 1 && (m >> k & 1))
            k++;
        color[i] = (uint8_t)k;
        pos[k + 1]++;
        for (int j = 0; j < n; j++)
            used[v[j]] |= (uint64_t)1 << k;
    }
    for (int k = 0; k < COLORS; k++)
        pos[k + 1] += pos[k];
    for (uint32_t i = 0; i < count; i++)
        memcpy(sorted + (size_t)pos[color[i]]++ * size, base + (size_t)i * size, size);
    memcpy(items, sorted, (size_t)count * size);
    ret = MW_OK;
done:
    free(used);
    free(color);
    free(sorted);
    return ret;
}

static const uint32_t *edge_verts(const void *item, int *n)
{
    *n = 2;
    return ((const cloth_edge *)item)->v;
}

static const uint32_t *hinge_verts(const void *item, int *n)
{
    *n = 4;
    return ((const cloth_hinge *)item)->v;
}

/* Edges and hinges from the triangles: half-edges bucketed by their lower
 * vertex (a counting sort, so the order is fixed), paired within a bucket. */
static int build_constraints(mw_cloth *c)
{
    const uint32_t nv = c->nv, nt = c->nt;
    const size_t nhe = (size_t)nt * 3;
    uint32_t *start = mw_sim_alloc_array((size_t)nv + 1, sizeof(*start));
    uint32_t *he = mw_sim_alloc_array(nhe, sizeof(*he)); /* 3 * triangle + corner */
    uint32_t *mate = mw_sim_alloc_array(nhe, sizeof(*mate));
    int ret = MW_ENOMEM;
    if (!start || !he || !mate)
        goto done;

    memset(start, 0, ((size_t)nv + 1) * sizeof(*start));
    for (size_t e = 0; e < nhe; e++) {
        const uint32_t a = c->tri[e], b = c->tri[e - e % 3 + (e + 1) % 3];
        start[(a < b ? a : b) + 1]++;
    }
    for (uint32_t i = 0; i < nv; i++)
        start[i + 1] += start[i];
    for (size_t e = 0; e < nhe; e++) {
        const uint32_t a = c->tri[e], b = c->tri[e - e % 3 + (e + 1) % 3];
        he[start[a < b ? a : b]++] = (uint32_t)e;
    }
    for (uint32_t i = nv; i > 0; i--)
        start[i] = start[i - 1];
    start[0] = 0;

    size_t ne = 0, nh = 0;
    for (size_t e = 0; e < nhe; e++)
        mate[e] = UINT32_MAX;
    for (uint32_t vtx = 0; vtx < nv; vtx++) {
        for (uint32_t i = start[vtx]; i < start[vtx + 1]; i++) {
            const uint32_t e = he[i];
            const uint32_t b = c->tri[e - e % 3 + (e + 1) % 3] ^ c->tri[e] ^ vtx;
            for (uint32_t j = start[vtx]; j < i; j++) {
                const uint32_t f = he[j];
                const uint32_t fb = c->tri[f - f % 3 + (f + 1) % 3] ^ c->tri[f] ^ vtx;
                if (fb == b && mate[f] == UINT32_MAX) {
                    mate[f] = e;
                    mate[e] = f;
                    break;
                }
            }
            if (mate[e] == UINT32_MAX)
                ne++;
            else
                nh++;
        }
    }

    c->edges = mw_sim_alloc_array(ne, sizeof(*c->edges));
    c->hinges = mw_sim_alloc_array(nh, sizeof(*c->hinges));
    if (!c->edges || !c->hinges)
        goto done;

    const double *x = c->x, *w = c->w;
    uint32_t ie = 0, ih = 0;
    for (uint32_t vtx = 0; vtx < nv; vtx++) {
        for (uint32_t i = start[vtx]; i < start[vtx + 1]; i++) {
            const uint32_t e = he[i], f = mate[e];
            if (f != UINT32_MAX && f < e)
                continue; /* the pair's first half-edge made it */
            const uint32_t a = c->tri[e], b = c->tri[e - e % 3 + (e + 1) % 3];
            cloth_edge *ed = &c->edges[ie++];
            const double dx = x[3 * b] - x[3 * a], dz = x[3 * b + 2] - x[3 * a + 2];
            ed->v[0] = a;
            ed->v[1] = b;
            ed->rest = (float)sqrt(dx * dx + dz * dz);
            ed->sa = (float)(w[a] / (w[a] + w[b]));
            if (f != UINT32_MAX) {
                const uint32_t oc = c->tri[e - e % 3 + (e + 2) % 3];
                const uint32_t od = c->tri[f - f % 3 + (f + 2) % 3];
                ih += (uint32_t)make_hinge(&c->hinges[ih], x, w, a, b, oc, od, c->dt);
            }
        }
    }
    c->ne = ie;
    c->nh = ih;
    ret = color_sort(c->edges, c->ne, sizeof(*c->edges), nv, edge_verts);
    if (ret == MW_OK)
        ret = color_sort(c->hinges, c->nh, sizeof(*c->hinges), nv, hinge_verts);
done:
    free(start);
    free(he);
    free(mate);
    return ret;
}

/*
 * The default physics rate. One pass gives an inextensible edge a stiffness
 * of about m / dt^2, so a skirt of n edges of length h hanging under its own
 * weight stretches by roughly g dt^2 n^2 / 2: keeping that fixed needs
 * dt ~ h, a per-frame cost growing as V^1.5. dt ~ h^0.75 (cost ~ V^1.375) is
 * the compromise: 1000 steps/s at the default 12 rings, 7700 at 100 k
 * vertices, where the hanging part stretches a little more
 * (tests/test_simulate.c bounds the strain at 469 and 5000 vertices).
 */
static uint32_t default_steps_per_second(uint32_t rings)
{
    double sps = 1000.0;
    if (rings > 12)
        sps *= pow((double)rings / 12.0, 0.75);
    return (uint32_t)ceil(sps / 100.0) * 100;
}

int mw_cloth_open(mw_cloth **out, uint32_t resolution, double fps,
                  uint32_t steps_per_second)
{
    if (!out)
        return MW_EINVAL;
    *out = NULL;
    if (resolution > (1u << 24) || !(fps > 0.0) || !isfinite(fps) ||
        steps_per_second > 10000000)
        return MW_EINVAL;
    if (resolution == 0)
        resolution = MW_CLOTH_DEFAULT_RESOLUTION;

    mw_cloth *c = calloc(1, sizeof(*c));
    if (!c)
        return MW_ENOMEM;
    c->rings = rings_for(resolution);
    c->nv = (uint32_t)ring_vertices(c->rings);
    c->nt = 6 * c->rings * c->rings;
    c->sps = steps_per_second ? (steps_per_second + 99) / 100 * 100
                              : default_steps_per_second(c->rings);
    c->dt = 1.0 / c->sps;
    c->damp = exp(-AIR_DAMPING * c->dt);
    c->fps = fps;

    const size_t n3 = (size_t)c->nv * 3;
    c->tri = mw_sim_alloc_array((size_t)c->nt * 3, sizeof(*c->tri));
    c->x = mw_sim_alloc_array(n3, sizeof(double));
    c->xp = mw_sim_alloc_array(n3, sizeof(double));
    c->v = calloc(n3, sizeof(double));
    c->w = calloc(c->nv, sizeof(double));
    if (!c->tri || !c->x || !c->xp || !c->v || !c->w) {
        mw_cloth_close(c);
        return MW_ENOMEM;
    }
    build_disc(c);

    /* Lumped masses: a third of each adjacent triangle. */
    for (uint32_t t = 0; t < c->nt; t++) {
        const uint32_t *v = c->tri + 3 * t;
        const double m = AREAL_DENSITY * tri_area_xz(c->x, v[0], v[1], v[2]) / 3.0;
        for (int i = 0; i < 3; i++)
            c->w[v[i]] += m;
    }
    for (uint32_t i = 0; i < c->nv; i++)
        c->w[i] = 1.0 / c->w[i];

    int ret = build_constraints(c);
    if (ret < 0) {
        mw_cloth_close(c);
        return ret;
    }

    memcpy(c->xp, c->x, n3 * sizeof(double));
    *out = c;
    return MW_OK;
}

void mw_cloth_close(mw_cloth *c)
{
    if (!c)
        return;
    free(c->tri);
    free(c->x);
    free(c->xp);
    free(c->v);
    free(c->w);
    free(c->edges);
    free(c->hinges);
    free(c);
}

uint32_t mw_cloth_num_vertices(const mw_cloth *c)
{
    return c->nv;
}

uint32_t mw_cloth_num_triangles(const mw_cloth *c)
{
    return c->nt;
}

const uint32_t *mw_cloth_triangles(const mw_cloth *c)
{
    return c->tri;
}

uint32_t mw_cloth_steps_per_second(const mw_cloth *c)
{
    return c->sps;
}

/* Removes the tangential part of the substep's motion (static friction) or
 * shortens it (kinetic), given the contact normal n and penetration depth. */
static void friction(double *p, const double *q, const double *n, double depth)
{
    double d[3] = { p[0] - q[0], p[1] - q[1], p[2] - q[2] };
    const double dn = d[0] * n[0] + d[1] * n[1] + d[2] * n[2];
    for (int i = 0; i < 3; i++)
        d[i] -= dn * n[i];
    const double dl = sqrt(d[0] * d[0] + d[1] * d[1] + d[2] * d[2]);
    double f = 1.0;
    if (dl > FRICTION_STATIC * depth && dl > 0.0)
        f = FRICTION_KINETIC * depth / dl;
    for (int i = 0; i < 3; i++)
        p[i] -= f * d[i];
}

/* Puts p back outside the ground and the cylinder with its rounded rim, both
 * grown by the thickness: the nearest surface point, found in the (radius, y)
 * half-plane. q is where p started the substep, always outside; it decides
 * only for a point that got deep inside. */
static void collide(double *p, const double *q)
{
    const double t = MW_CLOTH_THICKNESS;
    const double top = MW_CLOTH_CYL_TOP + t, rad = MW_CLOTH_CYL_RADIUS + t;
    const double rc = MW_CLOTH_CYL_RADIUS - MW_CLOTH_RIM, yc = MW_CLOTH_CYL_TOP - MW_CLOTH_RIM;
    const double rr = MW_CLOTH_RIM + t; /* the rim's radius, grown */

    if (p[1] < t) {
        const double n[3] = { 0.0, 1.0, 0.0 };
        const double depth = t - p[1];
        p[1] = t;
        friction(p, q, n, depth);
    }
    if (p[1] >= top)
        return;
    const double r2 = p[0] * p[0] + p[2] * p[2];
    if (r2 >= rad * rad)
        return;
    const double r = sqrt(r2);
    int face; /* 0 cap, 1 side, 2 rim */
    if (r > rc && p[1] > yc) {
        const double dr = r - rc, dy = p[1] - yc;
        if (dr * dr + dy * dy >= rr * rr)
            return;
        face = 2;
    } else if (p[1] > yc) {
        face = 0;
    } else if (r > rc) {
        face = 1;
    } else {
        const int above = q[1] >= top;
        const int beside = q[0] * q[0] + q[2] * q[2] >= rad * rad;
        if (above != beside)
            face = beside;
        else
            face = top - p[1] > rad - r;
    }
    if (face == 1 && !(r > 0.0))
        face = 0;

    if (face == 0) {
        const double n[3] = { 0.0, 1.0, 0.0 };
        const double depth = top - p[1];
        p[1] = top;
        friction(p, q, n, depth);
    } else if (face == 1) {
        const double n[3] = { p[0] / r, 0.0, p[2] / r };
        const double depth = rad - r;
        p[0] = n[0] * rad;
        p[2] = n[2] * rad;
        friction(p, q, n, depth);
    } else {
        const double dr = r - rc, dy = p[1] - yc;
        const double d = sqrt(dr * dr + dy * dy);
        double n[3] = { 0.0, 1.0, 0.0 };
        if (d > 0.0) {
            n[0] = dr / d * p[0] / r;
            n[1] = dy / d;
            n[2] = dr / d * p[2] / r;
        }
        const double nr = d > 0.0 ? dr / d : 0.0;
        const double rn = rc + rr * nr;
        p[0] = r > 0.0 ? p[0] / r * rn : p[0];
        p[2] = r > 0.0 ? p[2] / r * rn : p[2];
        p[1] = yc + rr * n[1];
        friction(p, q, n, rr - d);
    }
}

/* Moves both ends of an edge towards its rest length; a compressed edge goes
 * only part of the way. */
static inline void project_edge(double *restrict x, const cloth_edge *ed)
{
    double *pa = x + 3 * (size_t)ed->v[0], *pb = x + 3 * (size_t)ed->v[1];
    const double ax = pa[0], ay = pa[1], az = pa[2];
    const double bx = pb[0], by = pb[1], bz = pb[2];
    const double dx = bx - ax, dy = by - ay, dz = bz - az;
    const double l2 = dx * dx + dy * dy + dz * dz;
    const double len = sqrt(l2);
    if (!(len > 1e-12))
        return;
    double s = (len - ed->rest) / len;
    if (s < 0.0)
        s *= COMPRESSION;
    const double sa = ed->sa * s, sb = (1.0 - ed->sa) * s;
    pa[0] = ax + sa * dx;
    pa[1] = ay + sa * dy;
    pa[2] = az + sa * dz;
    pb[0] = bx - sb * dx;
    pb[1] = by - sb * dy;
    pb[2] = bz - sb * dz;
}

static void substep(mw_cloth *c)
{
    const uint32_t nv = c->nv;
    const double dt = c->dt, damp = c->damp, gdt = GRAVITY * dt;
    double *restrict x = c->x, *restrict xp = c->xp, *restrict v = c->v;

    for (size_t i = 0; i < (size_t)nv * 3; i += 3) {
        v[i + 1] -= gdt;
        for (int a = 0; a < 3; a++) {
            v[i + a] *= damp;
            xp[i + a] = x[i + a];
            x[i + a] += v[i + a] * dt;
        }
    }

    for (uint32_t e = 0; e < c->ne; e++)
        project_edge(x, &c->edges[e]);

    for (uint32_t h = 0; h < c->nh; h++) {
        const cloth_hinge *hg = &c->hinges[h];
        double q[4][3];
        for (int i = 0; i < 4; i++) {
            const double *p = x + 3 * (size_t)hg->v[i];
            q[i][0] = p[0];
            q[i][1] = p[1];
            q[i][2] = p[2];
        }
        /* Relative to q[0]: exactly zero for a translation, whatever the
         * rounding of k. */
        double cx = 0.0, cy = 0.0, cz = 0.0;
        for (int i = 1; i < 4; i++) {
            cx += hg->k[i] * (q[i][0] - q[0][0]);
            cy += hg->k[i] * (q[i][1] - q[0][1]);
            cz += hg->k[i] * (q[i][2] - q[0][2]);
        }
        for (int i = 0; i < 4; i++) {
            double *p = x + 3 * (size_t)hg->v[i];
            p[0] = q[i][0] - hg->c[i] * cx;
            p[1] = q[i][1] - hg->c[i] * cy;
            p[2] = q[i][2] - hg->c[i] * cz;
        }
    }

    const double inv_dt = 1.0 / dt;
    for (size_t i = 0; i < (size_t)nv * 3; i += 3) {
        collide(x + i, xp + i);
        for (int a = 0; a < 3; a++)
            v[i + a] = (x[i + a] - xp[i + a]) * inv_dt;
    }
    c->step++;
}

void mw_cloth_next_frame(mw_cloth *c, float *xyz)
{
    /* Frame f shows the state at the substep nearest to f / fps seconds.
     * Interpolating between substeps could put a point inside the cylinder. */
    const double t = (double)c->frame * c->sps / c->fps + 0.5;
    const uint64_t target = t < 1.8e19 ? (uint64_t)t : UINT64_MAX;
    while (c->step < target)
        substep(c);
    for (size_t i = 0; i < (size_t)c->nv * 3; i++)
        xyz[i] = (float)c->x[i];
    c->frame++;
}
