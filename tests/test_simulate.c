/*
 * The built-in animations (simulate.h): the cloth drape must look like the
 * paper's experiment (a disc of fabric that falls onto a round table, never
 * goes through it and comes to rest draped over it), be deterministic and
 * scale; the wave must be cheap, deterministic and bounded.
 */
#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "check.h"
#include "meshwave/meshwave.h"
#include "meshwave/simulate.h"
#include "sim/sim_internal.h"

/* A vertex is inside the table when it is this far within its surface. */
#define INSIDE_MARGIN 0.0005
/* At rest: no vertex moves faster than this over the last second (m/s). */
#define REST_SPEED 0.001

static float *frame_alloc(const mw_sim *s)
{
    return calloc((size_t)mw_sim_num_vertices(s) * 3, sizeof(float));
}

static int cmp_u64(const void *a, const void *b)
{
    const uint64_t x = *(const uint64_t *)a, y = *(const uint64_t *)b;
    return x < y ? -1 : x > y;
}

/* Every index in range, no degenerate triangle, every undirected edge in one
 * or two triangles and every directed edge in at most one (consistent
 * orientation). Returns the number of boundary edges, or -1. */
static long check_topology(const mw_sim *s)
{
    const uint32_t nv = mw_sim_num_vertices(s), nt = mw_sim_num_triangles(s);
    const uint32_t *t = mw_sim_triangles(s);
    CHECK(t != NULL);
    if (!t)
        return -1;
    int bad_index = 0, degenerate = 0;
    for (size_t i = 0; i < (size_t)nt; i++) {
        for (int k = 0; k < 3; k++)
            bad_index += t[3 * i + k] >= nv;
        degenerate += t[3 * i] == t[3 * i + 1] || t[3 * i + 1] == t[3 * i + 2] ||
                      t[3 * i] == t[3 * i + 2];
    }
    CHECKF(bad_index == 0, "%d indices out of range", bad_index);
    CHECKF(degenerate == 0, "%d degenerate triangles", degenerate);
    if (bad_index)
        return -1;

    /* Directed edges sorted by (from, to); an undirected edge is used by its
     * two directions. */
    const size_t ne = (size_t)nt * 3;
    uint64_t *e = malloc(ne * sizeof(*e));
    CHECK(e != NULL);
    if (!e)
        return -1;
    for (size_t i = 0; i < (size_t)nt; i++)
        for (int k = 0; k < 3; k++)
            e[3 * i + k] = (uint64_t)t[3 * i + k] << 32 | t[3 * i + (k + 1) % 3];
    qsort(e, ne, sizeof(*e), cmp_u64);
    size_t dup = 0, boundary = 0;
    for (size_t i = 1; i < ne; i++)
        dup += e[i] == e[i - 1];
    for (size_t i = 0; i < ne; i++) {
        const uint64_t rev = (e[i] & 0xffffffffu) << 32 | e[i] >> 32;
        size_t lo = 0, hi = ne;
        while (lo < hi) {
            const size_t mid = lo + (hi - lo) / 2;
            if (e[mid] < rev)
                lo = mid + 1;
            else
                hi = mid;
        }
        boundary += !(lo < ne && e[lo] == rev);
    }
    free(e);
    CHECKF(dup == 0, "%zu directed edges repeated: not manifold or not oriented", dup);
    return (long)boundary;
}

/* Triangles counter-clockwise seen from above: their normals point up. */
static void check_facing_up(const mw_sim *s, const float *p)
{
    const uint32_t *t = mw_sim_triangles(s);
    uint32_t down = 0;
    for (uint32_t i = 0; i < mw_sim_num_triangles(s); i++) {
        const float *a = p + 3 * (size_t)t[3 * i], *b = p + 3 * (size_t)t[3 * i + 1];
        const float *c = p + 3 * (size_t)t[3 * i + 2];
        const double ux = b[0] - a[0], uz = b[2] - a[2], vx = c[0] - a[0], vz = c[2] - a[2];
        down += !(uz * vx - ux * vz > 0.0);
    }
    CHECKF(down == 0, "%u triangles do not face up", down);
}

static void test_errors(void)
{
    mw_sim *s = (mw_sim *)&s;
    CHECK(mw_sim_open(&s, (mw_pattern)7, 0, 0) == MW_EINVAL);
    CHECK(s == NULL);
    CHECK(mw_sim_open(&s, (mw_pattern)-1, 0, 0) == MW_EINVAL);
    CHECK(mw_sim_open(&s, MW_PATTERN_CLOTH, (1u << 24) + 1, 0) == MW_EINVAL);
    CHECK(mw_sim_open(&s, MW_PATTERN_WAVE, UINT32_MAX, 0) == MW_EINVAL);
    CHECK(mw_sim_open(&s, MW_PATTERN_CLOTH, 0, -25.0) == MW_EINVAL);
    CHECK(mw_sim_open(&s, MW_PATTERN_WAVE, 0, NAN) == MW_EINVAL);
    CHECK(mw_sim_open(&s, MW_PATTERN_WAVE, 0, INFINITY) == MW_EINVAL);
    CHECK(mw_sim_open(NULL, MW_PATTERN_WAVE, 0, 0) == MW_EINVAL);
    CHECK(s == NULL);
    mw_sim_close(NULL);
    mw_sim_close(&s);
    CHECK(mw_sim_num_vertices(NULL) == 0 && mw_sim_triangles(NULL) == NULL);
    mw_sim_next_frame(NULL, NULL);

    CHECK(mw_sim_open(&s, MW_PATTERN_WAVE, 3, 0) == MW_OK);
    CHECK(mw_sim_num_vertices(s) == 4 && mw_sim_num_triangles(s) == 2);
    mw_sim_close(&s);
    CHECK(s == NULL);
}

static void test_cloth_rest_state(void)
{
    mw_sim *s = NULL;
    CHECK(mw_sim_open(&s, MW_PATTERN_CLOTH, 0, 0) == MW_OK);
    if (!s)
        return;
    const uint32_t nv = mw_sim_num_vertices(s), nt = mw_sim_num_triangles(s);
    CHECKF(nt >= 700 && nt <= 900, "%u triangles", nt);
    CHECKF(nv >= 380 && nv <= 500, "%u vertices", nv);
    const long boundary = check_topology(s);
    /* One disc: Euler characteristic 1, one boundary loop of the outer ring. */
    const long edges = (3L * nt + boundary) / 2;
    CHECKF((long)nv - edges + (long)nt == 1, "V - E + F = %ld", (long)nv - edges + (long)nt);
    CHECKF(boundary > 0, "no boundary");

    float *p = frame_alloc(s);
    mw_sim_next_frame(s, p);
    double cx = 0.0, cz = 0.0, ymin = 1e9, ymax = -1e9;
    for (uint32_t i = 0; i < nv; i++) {
        cx += p[3 * i];
        cz += p[3 * i + 2];
        ymin = fmin(ymin, p[3 * i + 1]);
        ymax = fmax(ymax, p[3 * i + 1]);
    }
    cx /= nv;
    cz /= nv;
    double rmax = 0.0;
    for (uint32_t i = 0; i < nv; i++)
        rmax = fmax(rmax, hypot(p[3 * i] - cx, p[3 * i + 2] - cz));
    CHECKF(fabs(2.0 * rmax - 0.36) <= 0.36 * 0.03, "diameter %.4f", 2.0 * rmax);
    CHECKF(hypot(cx, cz) < 0.002, "centre (%.4f, %.4f) not over the cylinder", cx, cz);
    CHECKF(ymax == ymin, "frame 0 not flat: y in [%.6f, %.6f]", ymin, ymax);
    CHECKF(ymin > MW_CLOTH_CYL_TOP && ymin < MW_CLOTH_CYL_TOP + 0.1,
           "starts at %.4f, cap at %.2f", ymin, MW_CLOTH_CYL_TOP);
    /* A good disc: the boundary vertices lie on the circle. */
    uint32_t far = 0;
    for (uint32_t i = 0; i < nv; i++)
        far += hypot(p[3 * i] - cx, p[3 * i + 2] - cz) > 0.9 * rmax;
    CHECKF(far >= 40, "only %u vertices near the rim", far);
    check_facing_up(s, p);

    /* Frame 1 (0.04 s) is still in free fall: the disc falls flat, as
     * g t^2 / 2, without bending or spreading. */
    float *p1 = frame_alloc(s);
    mw_sim_next_frame(s, p1);
    double dy_min = 1e9, dy_max = -1e9, spread = 0.0;
    for (uint32_t i = 0; i < nv; i++) {
        const double dy = p1[3 * i + 1] - p[3 * i + 1];
        dy_min = fmin(dy_min, dy);
        dy_max = fmax(dy_max, dy);
        spread = fmax(spread, fabs(p1[3 * i] - p[3 * i]) + fabs(p1[3 * i + 2] - p[3 * i + 2]));
    }
    const double expect = -0.5 * 9.81 * 0.04 * 0.04;
    CHECKF(dy_max - dy_min < 1e-6, "the falling disc bends: dy in [%.7f, %.7f]", dy_min, dy_max);
    CHECKF(fabs(dy_min - expect) < 0.05 * -expect, "fell %.5f m in 0.04 s, free fall %.5f",
           dy_min, expect);
    CHECKF(spread < 1e-6, "the falling disc moves sideways by %.2e", spread);
    free(p1);
    free(p);
    mw_sim_close(&s);
}

typedef struct drape_stats {
    uint32_t inside, below_ground, not_finite;
    double rest_speed;      /* max over the last 25 frames */
    double end_ymin;
    double cap_dev;         /* max |y - cap height| over vertices above the cap */
    double strain_mean, strain_max;
    double moved;           /* max displacement from frame 0 to the last */
} drape_stats;

/* Runs frames frames and measures what the tests check. */
static void run_cloth(uint32_t resolution, double fps, uint32_t frames, drape_stats *st)
{
    memset(st, 0, sizeof(*st));
    mw_sim *s = NULL;
    CHECK(mw_sim_open(&s, MW_PATTERN_CLOTH, resolution, fps) == MW_OK);
    if (!s)
        return;
    const uint32_t nv = mw_sim_num_vertices(s);
    float *p = frame_alloc(s), *q = frame_alloc(s), *p0 = frame_alloc(s);
    const double rest_from = frames - 25;
    for (uint32_t f = 0; f < frames; f++) {
        mw_sim_next_frame(s, p);
        if (f == 0)
            memcpy(p0, p, (size_t)nv * 3 * sizeof(float));
        for (uint32_t i = 0; i < nv; i++) {
            const double x = p[3 * i], y = p[3 * i + 1], z = p[3 * i + 2];
            if (!isfinite(x) || !isfinite(y) || !isfinite(z)) {
                st->not_finite++;
                continue;
            }
            st->inside += hypot(x, z) < MW_CLOTH_CYL_RADIUS - INSIDE_MARGIN &&
                          y < MW_CLOTH_CYL_TOP - INSIDE_MARGIN;
            st->below_ground += y < 0.0;
            if (f > 0 && f >= rest_from) {
                const double d = sqrt(pow(x - q[3 * i], 2) + pow(y - q[3 * i + 1], 2) +
                                      pow(z - q[3 * i + 2], 2));
                st->rest_speed = fmax(st->rest_speed, d * (fps ? fps : 25.0));
            }
        }
        float *t = p;
        p = q;
        q = t;
    }
    /* q holds the last frame. */
    st->end_ymin = 1e9;
    for (uint32_t i = 0; i < nv; i++) {
        const double x = q[3 * i], y = q[3 * i + 1], z = q[3 * i + 2];
        st->end_ymin = fmin(st->end_ymin, y);
        if (hypot(x, z) < MW_CLOTH_CYL_RADIUS - MW_CLOTH_RIM - 0.001)
            st->cap_dev = fmax(st->cap_dev, fabs(y - MW_CLOTH_CYL_TOP - MW_CLOTH_THICKNESS));
        st->moved = fmax(st->moved, fabs(y - p0[3 * i + 1]));
    }
    const uint32_t *t = mw_sim_triangles(s), nt = mw_sim_num_triangles(s);
    double sum = 0.0;
    for (uint32_t i = 0; i < nt; i++) {
        for (int k = 0; k < 3; k++) {
            const uint32_t a = t[3 * i + k], b = t[3 * i + (k + 1) % 3];
            double l0 = 0.0, l = 0.0;
            for (int c = 0; c < 3; c++) {
                l0 += pow(p0[3 * a + c] - p0[3 * b + c], 2);
                l += pow(q[3 * a + c] - q[3 * b + c], 2);
            }
            const double strain = sqrt(l / l0) - 1.0;
            sum += strain;
            st->strain_max = fmax(st->strain_max, strain);
        }
    }
    st->strain_mean = sum / (3.0 * nt);
    free(p);
    free(q);
    free(p0);
    mw_sim_close(&s);
}

static void test_cloth_drape(void)
{
    drape_stats st;
    run_cloth(0, 0, 400, &st);
    CHECKF(st.not_finite == 0, "%u non-finite coordinates", st.not_finite);
    CHECKF(st.inside == 0, "%u vertex-frames inside the cylinder", st.inside);
    CHECKF(st.below_ground == 0, "%u vertex-frames below the ground", st.below_ground);
    CHECKF(st.rest_speed < REST_SPEED, "still moving at %.5f m/s in the last second",
           st.rest_speed);
    /* The overhang (0.09 m of radius) hangs down the side. */
    CHECKF(st.end_ymin < MW_CLOTH_CYL_TOP - 0.07, "lowest vertex at %.4f", st.end_ymin);
    CHECKF(st.end_ymin > MW_CLOTH_CYL_TOP - 0.1, "hangs too low (%.4f): stretched",
           st.end_ymin);
    /* What lies on the cap lies flat on it, one thickness up. */
    CHECKF(st.cap_dev < 0.0005, "cap vertices off the cap by %.5f m", st.cap_dev);
    /* Fabric, not rubber. */
    CHECKF(fabs(st.strain_mean) < 0.01, "mean edge strain %.4f", st.strain_mean);
    CHECKF(st.strain_max < 0.1, "max edge strain %.4f", st.strain_max);
    printf("cloth: rest speed %.2e m/s, lowest %.4f m, strain mean %.4f max %.4f\n",
           st.rest_speed, st.end_ymin, st.strain_mean, st.strain_max);
}

/* Same arguments, same bytes; a different frame rate samples the same motion. */
static void test_cloth_determinism(void)
{
    mw_sim *a = NULL, *b = NULL, *c = NULL, *d = NULL;
    CHECK(mw_sim_open(&a, MW_PATTERN_CLOTH, 0, 25) == MW_OK);
    CHECK(mw_sim_open(&b, MW_PATTERN_CLOTH, 0, 0) == MW_OK);
    CHECK(mw_sim_open(&c, MW_PATTERN_CLOTH, 0, 60) == MW_OK);
    CHECK(mw_sim_open(&d, MW_PATTERN_CLOTH, 0, 7.5) == MW_OK);
    if (!a || !b || !c || !d)
        goto done;
    const uint32_t nv = mw_sim_num_vertices(a);
    CHECK(mw_sim_num_vertices(c) == nv && mw_sim_num_vertices(d) == nv);
    CHECK(memcmp(mw_sim_triangles(a), mw_sim_triangles(c),
                 mw_sim_num_triangles(a) * 3 * sizeof(uint32_t)) == 0);
    float *pa = frame_alloc(a), *pb = frame_alloc(a), *pc = frame_alloc(a), *pd = frame_alloc(a);
    uint32_t differ = 0, fc = 0, fd = 0;
    double fps_diff = 0.0, drift = 0.0;
    /* 4 s: the fall, the drape and the first settling, at 25, 60 and 7.5 fps.
     * Every 0.4 s is a frame of all three. */
    for (uint32_t f = 0; f <= 100; f++) {
        mw_sim_next_frame(a, pa);
        mw_sim_next_frame(b, pb);
        differ += memcmp(pa, pb, (size_t)nv * 3 * sizeof(float)) != 0;
        if (f % 10)
            continue;
        for (; fc <= f * 60 / 25; fc++)
            mw_sim_next_frame(c, pc);
        for (; fd <= f * 3 / 10; fd++)
            mw_sim_next_frame(d, pd);
        for (uint32_t i = 0; i < 3 * nv; i++) {
            fps_diff = fmax(fps_diff, fabs(pa[i] - pc[i]));
            fps_diff = fmax(fps_diff, fabs(pa[i] - pd[i]));
        }
        if (f == 100) /* it did move: the comparison is not of still frames */
            for (uint32_t i = 1; i < 3 * nv; i += 3)
                drift = fmax(drift, MW_CLOTH_START_Y - pa[i]);
    }
    CHECKF(differ == 0, "%u frames differ between identical generators", differ);
    CHECKF(fps_diff < 1e-4, "25, 60 and 7.5 fps differ by %.2e m at the same time", fps_diff);
    CHECKF(drift > 0.05, "the cloth fell only %.4f m", drift);
    free(pa);
    free(pb);
    free(pc);
    free(pd);
done:
    mw_sim_close(&a);
    mw_sim_close(&b);
    mw_sim_close(&c);
    mw_sim_close(&d);
}

static void test_cloth_resolution(void)
{
    const uint32_t want[] = { 50, 1000, 5000 };
    for (size_t k = 0; k < sizeof(want) / sizeof(want[0]); k++) {
        mw_sim *s = NULL;
        CHECK(mw_sim_open(&s, MW_PATTERN_CLOTH, want[k], 0) == MW_OK);
        if (!s)
            continue;
        const uint32_t nv = mw_sim_num_vertices(s), nt = mw_sim_num_triangles(s);
        const double tol = want[k] < 1000 ? 0.25 : 0.1;
        CHECKF(fabs((double)nv - want[k]) <= tol * want[k], "resolution %u: %u vertices",
               want[k], nv);
        CHECKF(nt > nv && nt < 2 * nv, "resolution %u: %u triangles", want[k], nt);
        check_topology(s);
        mw_sim_close(&s);
    }
    /* A fine cloth stays out of the cylinder too, and does not explode. */
    drape_stats st;
    run_cloth(5000, 25, 100, &st);
    CHECKF(st.not_finite == 0, "5000: %u non-finite coordinates", st.not_finite);
    CHECKF(st.inside == 0, "5000: %u vertex-frames inside the cylinder", st.inside);
    CHECKF(st.below_ground == 0, "5000: %u vertex-frames below ground", st.below_ground);
    CHECKF(st.end_ymin < MW_CLOTH_CYL_TOP - 0.07 && st.end_ymin > MW_CLOTH_CYL_TOP - 0.1,
           "5000: lowest vertex at %.4f", st.end_ymin);
    CHECKF(st.strain_max < 0.25, "5000: max edge strain %.4f", st.strain_max);
    CHECKF(st.rest_speed < 0.05, "5000: still moving at %.4f m/s after 3 s", st.rest_speed);
    printf("cloth 5000: lowest %.4f m, strain mean %.4f max %.4f\n", st.end_ymin,
           st.strain_mean, st.strain_max);
    run_cloth(50, 25, 100, &st);
    CHECKF(st.not_finite == 0 && st.inside == 0, "50: %u non-finite, %u inside",
           st.not_finite, st.inside);
}

static void test_wave(void)
{
    mw_sim *a = NULL, *b = NULL, *c = NULL;
    CHECK(mw_sim_open(&a, MW_PATTERN_WAVE, 0, 0) == MW_OK);
    CHECK(mw_sim_open(&b, MW_PATTERN_WAVE, 0, 25) == MW_OK);
    CHECK(mw_sim_open(&c, MW_PATTERN_WAVE, 10000, 50) == MW_OK);
    if (!a || !b || !c)
        goto done;
    CHECK(mw_sim_num_vertices(a) == 4096);
    CHECK(mw_sim_num_triangles(a) == 2 * 63 * 63);
    CHECK(mw_sim_num_vertices(c) == 10000);
    CHECK(mw_sim_num_triangles(c) == 2 * 99 * 99);
    CHECK(check_topology(a) == 4 * 63);
    CHECK(check_topology(c) == 4 * 99);

    const uint32_t nv = 4096;
    float *pa = frame_alloc(a), *pb = frame_alloc(a), *p0 = frame_alloc(a);
    float *pc = frame_alloc(c), *pc0 = frame_alloc(c);
    uint32_t differ = 0, out = 0;
    double ymax = 0.0, change = 0.0, period = 0.0, fps_diff = 0.0;
    for (uint32_t f = 0; f <= 50; f++) { /* 2 s: one period of the fast wave */
        mw_sim_next_frame(a, pa);
        mw_sim_next_frame(b, pb);
        differ += memcmp(pa, pb, nv * 3 * sizeof(float)) != 0;
        if (f == 0) {
            memcpy(p0, pa, nv * 3 * sizeof(float));
            check_facing_up(a, pa);
        }
        for (uint32_t i = 0; i < nv; i++) {
            out += !(fabsf(pa[3 * i]) <= 0.5f && fabsf(pa[3 * i + 2]) <= 0.5f);
            out += !isfinite(pa[3 * i + 1]);
            ymax = fmax(ymax, fabs(pa[3 * i + 1]));
            if (f == 5)
                change = fmax(change, fabs(pa[3 * i + 1] - p0[3 * i + 1]));
            if (f == 50)
                period = fmax(period, fabs(pa[3 * i + 1] - p0[3 * i + 1]));
        }
        /* 100 x 100 at 50 fps: frame 2f at the time of frame f. */
        for (uint32_t k = f ? 0 : 1; k < 2; k++)
            mw_sim_next_frame(c, pc);
        if (f == 0)
            memcpy(pc0, pc, 10000 * 3 * sizeof(float));
        if (f == 10) {
            /* Same surface on both grids: compare where the vertices meet,
             * at x = z = -0.5 (first corner) and x = z = 0.5 (last corner). */
            fps_diff = fmax(fps_diff, fabs(pc[1 + 0] - pa[1 + 0]));
            fps_diff = fmax(fps_diff, fabs(pc[3 * 9999 + 1] - pa[3 * 4095 + 1]));
        }
    }
    CHECKF(differ == 0, "%u wave frames differ between identical generators", differ);
    CHECKF(out == 0, "%u wave coordinates out of bounds", out);
    CHECKF(ymax > 0.02 && ymax < 0.07, "wave amplitude %.4f", ymax);
    CHECKF(change > 0.01, "wave barely moves: %.4f m in 0.2 s", change);
    CHECKF(period > 0.005, "wave repeats after one period (%.5f m)", period);
    CHECKF(fps_diff < 1e-6, "wave at 25 and 50 fps differs by %.2e", fps_diff);
    free(pa);
    free(pb);
    free(p0);
    free(pc);
    free(pc0);
done:
    mw_sim_close(&a);
    mw_sim_close(&b);
    mw_sim_close(&c);
}

int main(void)
{
    test_errors();
    test_cloth_rest_state();
    test_cloth_drape();
    test_cloth_determinism();
    test_cloth_resolution();
    test_wave();
    return check_done();
}
