/*
 * The hot loops behind dsp.h, as checkasm does it: each SIMD twin this CPU
 * can run against the portable C version, on random input from fixed
 * seeds, over many sizes (odd tails too) and alignments, bit for bit; and
 * the C versions against the formulas of dsp.h, computed here one value at
 * a time. Guard values around every output catch a write out of range.
 * Prints which twins ran; a twin the CPU lacks is skipped, and when none
 * can run the test reports SKIP (77).
 */
#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <string.h>

#include "check.h"
#include "dsp/cpu.h"
#include "dsp/dsp.h"
#include "meshwave/meshwave.h"

#define PAD 16      /* guard values on each side of an output */
#define MAXN 4100   /* largest count tried, plus room for offsets */
#define GUARD_F 0x7fa5a5a5u /* a NaN pattern no kernel writes */

static uint64_t rng;

static uint64_t next(void)
{
    /* splitmix64 */
    uint64_t z = (rng += 0x9E3779B97F4A7C15ull);
    z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
    z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
    return z ^ (z >> 31);
}

/* A finite float of either sign over a wide range of magnitudes, with
 * zeros and subnormals now and then. */
static float rand_float(void)
{
    uint64_t r = next();
    switch (r & 15) {
    case 0:
        return 0.0f;
    case 1: {
        uint32_t bits = (uint32_t)(r >> 32) & 0x807FFFFFu; /* subnormal */
        float f;
        memcpy(&f, &bits, sizeof(f));
        return f;
    }
    default:
        return ldexpf((float)((r >> 8) & 0xFFFFFF) / 16777216.0f, (int)((r >> 40) % 60) - 30) *
               ((r >> 63) ? -1.0f : 1.0f);
    }
}

static int32_t rand_q(void)
{
    uint64_t r = next();
    switch (r & 7) {
    case 0:
        return 0;
    case 1:
        return (int32_t)(uint32_t)(r >> 32); /* anywhere in int32 */
    default:
        return (int32_t)((r >> 32) % 2001) - 1000;
    }
}

static double rand_step(void)
{
    uint64_t r = next();
    return ldexp((double)(r >> 11) / 9007199254740992.0 + 0.5, (int)(r % 30) - 20);
}

static void fill_guard(void *p, size_t n)
{
    uint32_t g = GUARD_F;
    for (size_t i = 0; i < n; i++)
        memcpy((char *)p + 4 * i, &g, 4);
}

static int guard_intact(const void *p, size_t n)
{
    uint32_t g = GUARD_F;
    for (size_t i = 0; i < n; i++)
        if (memcmp((const char *)p + 4 * i, &g, 4) != 0)
            return 0;
    return 1;
}

/* Counts that cover empty, short, odd tails, chunk edges and whole blocks. */
static const size_t sizes[] = {0,   1,   2,   3,   5,   7,   8,   9,   15,   16,   17,  31,
                               32,  33,  47,  48,  63,  64,  65,  99,  255,  256,  257, 765,
                               767, 768, 769, 1000, 1023, 1024, 1025, 3 * 997, 4096};
#define NSIZES (sizeof(sizes) / sizeof(sizes[0]))

static float fa[MAXN + 2 * PAD], fb[MAXN + 2 * PAD], fc[MAXN], fbase[MAXN];
static int32_t qa[MAXN];
static double da[MAXN + 2 * PAD], db[MAXN + 2 * PAD], dc[MAXN + 2 * PAD], dd[MAXN + 2 * PAD];

/* Whether out (n values of elem bytes at offset PAD) equals ref with the
 * guards around it intact. A failure clears *ok and is reported, the first
 * of each function only: one broken twin fails every case. */
static void same(int *ok, const char *fn, const char *variant, const void *out, const void *ref,
                 size_t n, size_t elem, size_t seed_case)
{
    const char *o = out, *r = ref;
    int eq = memcmp(o + PAD * elem, r + PAD * elem, n * elem) == 0 &&
             guard_intact(o, PAD * elem / 4) && guard_intact(o + (PAD + n) * elem, PAD * elem / 4);
    if (*ok)
        CHECKF(eq, "%s %s differs from its reference (n %zu, case %zu)", fn, variant, n, seed_case);
    *ok &= eq;
}

/* madd_block of t against madd_block of ref (or, with ref NULL, against
 * the formula), with and without a base, at several alignments. */
static int test_madd(const mw_dsp *t, const mw_dsp *ref, const char *variant)
{
    int ok = 1;
    rng = 1;
    for (size_t cs = 0; cs < 64; cs++) {
        size_t oo = cs % 8, ob = (cs / 8) % 8, oc = (cs * 3) % 8; /* alignments in floats */
        int with_base = cs & 1;
        float w = rand_float();
        for (size_t i = 0; i < MW_DSP_BLOCK; i++) {
            fc[oc + i] = rand_float();
            fbase[ob + i] = rand_float();
        }
        float *out = fa + oo, *want = fb + oo;
        fill_guard(fa, MAXN + 2 * PAD);
        fill_guard(fb, MAXN + 2 * PAD);
        for (size_t i = 0; i < MW_DSP_BLOCK; i++)
            out[PAD + i] = want[PAD + i] = rand_float();
        const float *base = with_base ? fbase + ob : NULL;
        t->madd_block(out + PAD, base, fc + oc, w);
        if (ref) {
            ref->madd_block(want + PAD, base, fc + oc, w);
        } else {
            for (size_t i = 0; i < MW_DSP_BLOCK; i++) {
                float prod = w * fc[oc + i];
                want[PAD + i] = (base ? base[i] : want[PAD + i]) + prod;
            }
        }
        same(&ok, "madd_block", variant, out, want, MW_DSP_BLOCK, sizeof(float), cs);
    }
    return ok;
}

static int test_dequant(const mw_dsp *t, const mw_dsp *ref, const char *variant)
{
    int ok = 1;
    rng = 2;
    for (size_t s = 0; s < NSIZES; s++)
        for (size_t off = 0; off < 4; off++) {
            size_t n = sizes[s];
            double step = rand_step();
            for (size_t i = 0; i < n; i++)
                qa[off + i] = rand_q();
            fill_guard(fa, MAXN + 2 * PAD);
            fill_guard(fb, MAXN + 2 * PAD);
            t->dequant(fa + off + PAD, qa + off, n, step);
            if (ref)
                ref->dequant(fb + off + PAD, qa + off, n, step);
            else
                for (size_t i = 0; i < n; i++)
                    fb[off + PAD + i] = (float)((double)qa[off + i] * step);
            same(&ok, "dequant", variant, fa + off, fb + off, n, sizeof(float), s * 4 + off);
        }
    return ok;
}

/* integrate1 (order 1) or integrate2 (order 2). */
static int test_integrate(const mw_dsp *t, const mw_dsp *ref, const char *variant, int order)
{
    int ok = 1;
    const char *fn = order == 1 ? "integrate1" : "integrate2";
    rng = 3 + (uint64_t)order;
    for (size_t s = 0; s < NSIZES; s++)
        for (size_t off = 0; off < 4; off++) {
            size_t n = sizes[s];
            fill_guard(da, 2 * (MAXN + 2 * PAD));
            fill_guard(db, 2 * (MAXN + 2 * PAD));
            fill_guard(dc, 2 * (MAXN + 2 * PAD));
            fill_guard(dd, 2 * (MAXN + 2 * PAD));
            for (size_t i = 0; i < n; i++) {
                fc[off + i] = rand_float();
                da[off + PAD + i] = db[off + PAD + i] = rand_float() * 1e3;
                dc[off + PAD + i] = dd[off + PAD + i] = rand_float();
            }
            double *p = da + off + PAD, *pw = db + off + PAD;
            double *v = dc + off + PAD, *vw = dd + off + PAD;
            const float *x = fc + off;
            if (order == 1)
                t->integrate1(p, x, n);
            else
                t->integrate2(p, v, x, n);
            if (ref && order == 1)
                ref->integrate1(pw, x, n);
            else if (ref)
                ref->integrate2(pw, vw, x, n);
            for (size_t i = 0; !ref && i < n; i++) {
                if (order == 2) {
                    vw[i] += x[i];
                    pw[i] += vw[i];
                } else {
                    pw[i] += x[i];
                }
            }
            same(&ok, fn, variant, da + off, db + off, n, sizeof(double), s * 4 + off);
            same(&ok, fn, variant, dc + off, dd + off, n, sizeof(double), s * 4 + off);
        }
    return ok;
}

/* Every function of t whose pointer differs from ref's (its own twin);
 * with ref NULL, every function against the formulas. */
static void test_table(const mw_dsp *t, const mw_dsp *ref, const char *variant)
{
    struct {
        const char *name;
        int differs;
    } fns[] = {
        {"madd_block", !ref || t->madd_block != ref->madd_block},
        {"dequant", !ref || t->dequant != ref->dequant},
        {"integrate1", !ref || t->integrate1 != ref->integrate1},
        {"integrate2", !ref || t->integrate2 != ref->integrate2},
    };
    for (size_t f = 0; f < sizeof(fns) / sizeof(fns[0]); f++) {
        if (!fns[f].differs) {
            printf("  %-10s %-7s no twin: the C version stays\n", fns[f].name, variant);
            continue;
        }
        int ok = f == 0   ? test_madd(t, ref, variant)
               : f == 1 ? test_dequant(t, ref, variant)
                        : test_integrate(t, ref, variant, (int)f - 1);
        printf("  %-10s %-7s %s\n", fns[f].name, variant, ok ? "ok" : "FAILED");
    }
}

int main(void)
{
    static const struct {
        const char *name;
        uint32_t flag;
    } variants[] = {{"avx2", MW_CPU_AVX2}, {"avx512", MW_CPU_AVX512}};
    uint32_t have = mw_cpu_flags();
    mw_dsp c;
    mw_dsp_init(&c, 0);
    printf("C versions against the formulas:\n");
    test_table(&c, NULL, "c");
    unsigned ran = 0;
    for (size_t v = 0; v < sizeof(variants) / sizeof(variants[0]); v++) {
        if (!(have & variants[v].flag)) {
            printf("%s: SKIP, this CPU lacks it\n", variants[v].name);
            continue;
        }
        printf("%s against the C versions:\n", variants[v].name);
        mw_dsp t;
        mw_dsp_init(&t, variants[v].flag);
        test_table(&t, &c, variants[v].name);
        ran++;
    }
    /* All the CPU has, as a decoder opened with cpu_flags_off 0 gets it. */
    mw_dsp all;
    mw_dsp_init(&all, have);
    printf("all this CPU has:\n");
    test_table(&all, &c, "all");
    int rc = check_done();
    if (!rc && !ran) {
        printf("SKIP: this CPU runs none of the twins\n");
        return 77;
    }
    return rc;
}
