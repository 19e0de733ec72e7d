/*
 * The entropy coders: the adaptive binary range coder and canonical Huffman.
 * Round trips with fixed seeds, coded size against the entropy, frozen
 * bitstreams, every truncation of a stream, garbage input, and Huffman
 * lengths against independent references. Timings are printed, never tested.
 */
#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "common/bitio.h"
#include "check.h"
#include "entropy/huffman.h"
#include "entropy/rangecoder.h"

static uint64_t rng_state;

static uint64_t rng(void) /* splitmix64 */
{
    uint64_t z = (rng_state += 0x9E3779B97F4A7C15u);
    z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9u;
    z = (z ^ (z >> 27)) * 0x94D049BB133111EBu;
    return z ^ (z >> 31);
}

static double rng_unit(void) { return (double)(rng() >> 11) * (1.0 / 9007199254740992.0); }

static uint32_t fnv1a(const uint8_t *p, size_t n)
{
    uint32_t h = 2166136261u;
    for (size_t i = 0; i < n; i++)
        h = (h ^ p[i]) * 16777619u;
    return h;
}

static double now_ns(void)
{
    struct timespec ts;
    timespec_get(&ts, TIME_UTC);
    return ts.tv_sec * 1e9 + ts.tv_nsec;
}

/* A copy of exactly n bytes, so that ASan sees any read past the end. */
static uint8_t *exact_copy(const uint8_t *p, size_t n)
{
    uint8_t *b = malloc(n ? n : 1);
    if (b && n)
        memcpy(b, p, n);
    return b;
}

/* ======================= range coder ======================= */

static void test_rc_skewed(void)
{
    static const double ps[] = { 0.5, 0.3, 0.1, 0.01, 0.001, 0.0001, 0.9, 0.999 };
    enum { N = 100000 };
    uint8_t *bits = malloc(N);
    CHECK(bits != NULL);
    if (!bits)
        return;
    for (size_t t = 0; t < sizeof ps / sizeof ps[0]; t++) {
        rng_state = 100 + t;
        for (int i = 0; i < N; i++)
            bits[i] = rng_unit() < ps[t];
        mw_rc_enc e;
        mw_rc_enc_init(&e);
        mw_bitmodel m;
        mw_bitmodel_init(&m);
        for (int i = 0; i < N; i++)
            mw_rc_encode_bit(&e, &m, bits[i]);
        CHECK(mw_rc_enc_finish(&e) == 0);
        uint8_t *buf = exact_copy(e.buf, e.size);
        mw_rc_dec d;
        mw_rc_dec_init(&d, buf, e.size);
        mw_bitmodel_init(&m);
        int bad = 0;
        for (int i = 0; i < N; i++)
            bad += mw_rc_decode_bit(&d, &m) != bits[i];
        CHECKF(bad == 0 && !d.error && d.buf == d.end, "p(1) = %g: %d wrong, error %d", ps[t],
               bad, d.error);
        free(buf);
        mw_rc_enc_free(&e);
    }
    free(bits);
}

/* The branching twins of a decision (mw_rc_encode_skewed_bit and
 * mw_rc_decode_skewed_bit, for zero flags) against the branch-free forms:
 * the same bytes, the same bits, the same model after every decision, from
 * a fresh model, a settled one and a zeroed one, mixed at random. */
static void test_rc_skewed_twins(void)
{
    static const double ps[] = { 0.5, 0.05, 0.001, 0.97 };
    enum { N = 20000 };
    for (size_t t = 0; t < sizeof ps / sizeof ps[0]; t++)
        for (int start = 0; start < 3; start++) {
            mw_bitmodel m0, m1;
            mw_bitmodel_init(&m0);
            if (start == 1)
                for (int i = 0; i < 300; i++)
                    mw_bitmodel_learn(&m0, i % 7 == 0);
            if (start == 2)
                memset(&m0, 0, sizeof(m0));
            const mw_bitmodel init = m0;
            m1 = m0;
            mw_rc_enc a, b;
            mw_rc_enc_init(&a);
            mw_rc_enc_init(&b);
            uint8_t *bits = malloc(N), *use_twin = malloc(N);
            CHECK(bits && use_twin);
            if (!bits || !use_twin)
                return;
            rng_state = 500 + t * 3 + (uint64_t)start;
            int same_model = 1;
            for (int i = 0; i < N; i++) {
                bits[i] = rng_unit() < ps[t];
                use_twin[i] = rng_unit() < 0.7;
                mw_rc_encode_bit(&a, &m0, bits[i]);
                if (use_twin[i])
                    mw_rc_encode_skewed_bit(&b, &m1, bits[i]);
                else
                    mw_rc_encode_bit(&b, &m1, bits[i]);
                same_model &= memcmp(&m0, &m1, sizeof(m0)) == 0;
            }
            CHECK(mw_rc_enc_finish(&a) == 0 && mw_rc_enc_finish(&b) == 0);
            CHECKF(same_model && a.size == b.size && memcmp(a.buf, b.buf, a.size) == 0,
                   "p(1) %g, start %d: twin encoders differ (%zu, %zu bytes)", ps[t], start, a.size,
                   b.size);
            mw_rc_dec d;
            mw_rc_dec_init(&d, a.buf, a.size);
            m0 = m1 = init;
            int bad = 0;
            for (int i = 0; i < N; i++) {
                int bit = use_twin[i] ? mw_rc_decode_skewed_bit(&d, &m1) : mw_rc_decode_bit(&d, &m1);
                mw_bitmodel_learn(&m0, bits[i]);
                bad += bit != bits[i] || memcmp(&m0, &m1, sizeof(m0)) != 0;
            }
            CHECKF(bad == 0 && !d.error && d.buf == d.end, "p(1) %g, start %d: %d wrong", ps[t],
                   start, bad);
            mw_rc_enc_free(&a);
            mw_rc_enc_free(&b);
            free(bits);
            free(use_twin);
        }
    /* Integers, of steady and of varying bit lengths: mw_rc_decode_uint
     * and its twin for steady lengths read the same values, models alike. */
    for (int varying = 0; varying < 2; varying++) {
        mw_uintmodel *mu = malloc(3 * sizeof(*mu));
        uint32_t *vals = malloc(N * sizeof(*vals));
        CHECK(mu && vals);
        if (!mu || !vals)
            return;
        mw_uintmodel_init(&mu[0]);
        mw_rc_enc e;
        mw_rc_enc_init(&e);
        rng_state = 900 + (uint64_t)varying;
        for (int i = 0; i < N; i++) {
            int bits = varying ? (int)(rng() % 33) : 9;
            vals[i] = bits == 0 ? 0 : (uint32_t)(rng() >> (64 - bits));
            mw_rc_encode_uint(&e, &mu[0], vals[i]);
        }
        CHECK(mw_rc_enc_finish(&e) == 0);
        mw_uintmodel_init(&mu[1]);
        mw_uintmodel_init(&mu[2]);
        mw_rc_dec d;
        mw_rc_dec_init(&d, e.buf, e.size);
        mw_rc_dec d2 = d;
        int bad = 0;
        for (int i = 0; i < N; i++) {
            uint32_t v = i % 3 ? mw_rc_decode_skewed_uint(&d, &mu[1]) : mw_rc_decode_uint(&d, &mu[1]);
            uint32_t w = mw_rc_decode_uint(&d2, &mu[2]);
            bad += v != vals[i] || w != vals[i];
        }
        CHECKF(bad == 0 && memcmp(&mu[1], &mu[2], sizeof(mu[1])) == 0 && !d.error && d.buf == d.end,
               "integers (varying lengths %d): %d wrong", varying, bad);
        mw_rc_enc_free(&e);
        free(mu);
        free(vals);
    }
}

/* Coded size against the empirical entropy n H(k / n) of the very bits coded:
 * no order-0 model, adaptive or told p in advance, does better on average. */
static double rc_excess(double p1, int n, uint64_t seed)
{
    rng_state = seed;
    mw_rc_enc e;
    mw_rc_enc_init(&e);
    mw_bitmodel m;
    mw_bitmodel_init(&m);
    int k = 0;
    for (int i = 0; i < n; i++) {
        int b = rng_unit() < p1;
        k += b;
        mw_rc_encode_bit(&e, &m, b);
    }
    mw_rc_enc_finish(&e);
    double q = (double)k / n;
    double h = n * (-q * log2(q) - (1 - q) * log2(1 - q));
    double r = e.size * 8.0 / h - 1.0;
    printf("range coder: %d bits, p(1) = %g: %zu bytes, entropy %.0f bytes, +%.2f%%\n", n, p1,
           e.size, h / 8, r * 100);
    mw_rc_enc_free(&e);
    return r;
}

static void test_rc_efficiency(void)
{
    double r = rc_excess(0.01, 100000, 7);
    CHECKF(r < 0.03, "+%.2f%%", r * 100);
    r = rc_excess(0.5, 100000, 8);
    CHECKF(r < 0.01, "+%.2f%%", r * 100);
    r = rc_excess(0.1, 100000, 9); /* printed only: context for the two above */
    CHECK(r < 0.05);
}

/* A reproducible sequence of every kind of operation. */
enum { OP_BIT, OP_BYPASS, OP_UINT };
typedef struct rc_op {
    uint8_t kind, ctx, nbits;
    uint32_t value;
} rc_op;

static rc_op *make_ops(int n, uint64_t seed)
{
    rc_op *ops = malloc((size_t)n * sizeof *ops);
    if (!ops)
        return NULL;
    rng_state = seed;
    for (int i = 0; i < n; i++) {
        uint64_t x = rng();
        rc_op *o = &ops[i];
        o->kind = (uint8_t)(x % 5 < 3 ? OP_BIT : x % 5 == 3 ? OP_BYPASS : OP_UINT);
        o->ctx = (uint8_t)((x >> 8) % 4);
        x = rng();
        if (o->kind == OP_BIT) {
            static const double p[4] = { 0.02, 0.2, 0.5, 0.97 };
            o->value = rng_unit() < p[o->ctx];
        } else if (o->kind == OP_BYPASS) {
            o->nbits = (uint8_t)(1 + x % 32); /* 17 .. 32 go in two steps */
            o->value = (uint32_t)(rng() >> (64 - o->nbits));
        } else {
            int len = (int)(x % 33); /* bit length 0 .. 32 */
            o->value = len ? (uint32_t)(rng() >> (64 - len)) | 1u << (len - 1) : 0;
        }
    }
    return ops;
}

typedef struct rc_models {
    mw_bitmodel bit[4];
    mw_uintmodel uint[4];
} rc_models;

static void models_init(rc_models *m)
{
    for (int i = 0; i < 4; i++) {
        mw_bitmodel_init(&m->bit[i]);
        mw_uintmodel_init(&m->uint[i]);
    }
}

static void encode_ops(mw_rc_enc *e, const rc_op *ops, int n)
{
    static rc_models m;
    models_init(&m);
    mw_rc_enc_init(e);
    for (int i = 0; i < n; i++) {
        const rc_op *o = &ops[i];
        if (o->kind == OP_BIT)
            mw_rc_encode_bit(e, &m.bit[o->ctx], (int)o->value);
        else if (o->kind == OP_BYPASS)
            mw_rc_encode_bypass(e, o->value, o->nbits);
        else
            mw_rc_encode_uint(e, &m.uint[o->ctx], o->value);
    }
    mw_rc_enc_finish(e);
}

/* Decodes ops from buf; returns how many came out right. */
static int decode_ops(mw_rc_dec *d, const uint8_t *buf, size_t size, const rc_op *ops, int n)
{
    static rc_models m;
    models_init(&m);
    mw_rc_dec_init(d, buf, size);
    int good = 0;
    for (int i = 0; i < n; i++) {
        const rc_op *o = &ops[i];
        uint32_t v;
        if (o->kind == OP_BIT)
            v = (uint32_t)mw_rc_decode_bit(d, &m.bit[o->ctx]);
        else if (o->kind == OP_BYPASS)
            v = mw_rc_decode_bypass(d, o->nbits);
        else
            v = mw_rc_decode_uint(d, &m.uint[o->ctx]);
        good += v == o->value;
    }
    return good;
}

static void test_rc_mixed(void)
{
    enum { N = 50000 };
    rc_op *ops = make_ops(N, 11);
    CHECK(ops != NULL);
    if (!ops)
        return;
    mw_rc_enc e;
    encode_ops(&e, ops, N);
    CHECK(!e.error);
    uint8_t *buf = exact_copy(e.buf, e.size);
    mw_rc_dec d;
    int good = decode_ops(&d, buf, e.size, ops, N);
    CHECKF(good == N && !d.error && d.buf == d.end, "%d of %d right", good, N);
    free(buf);
    mw_rc_enc_free(&e);
    free(ops);
}

static void test_rc_uint_range(void)
{
    enum { N = 4000 };
    uint32_t v[N];
    int n = 0;
    v[n++] = 0;
    v[n++] = UINT32_MAX;
    v[n++] = UINT32_MAX - 1;
    for (int k = 0; k < 32; k++) {
        uint32_t p = 1u << k;
        v[n++] = p;
        v[n++] = p - 1;
        v[n++] = p + 1;
        v[n++] = p | (p >> 1);
    }
    rng_state = 12;
    while (n < N) {
        int len = (int)(rng() % 33);
        v[n++] = len ? (uint32_t)(rng() >> (64 - len)) | 1u << (len - 1) : 0;
    }
    mw_rc_enc e;
    mw_rc_enc_init(&e);
    static mw_uintmodel m;
    mw_uintmodel_init(&m);
    for (int i = 0; i < N; i++)
        mw_rc_encode_uint(&e, &m, v[i]);
    CHECK(mw_rc_enc_finish(&e) == 0);
    mw_rc_dec d;
    mw_rc_dec_init(&d, e.buf, e.size);
    mw_uintmodel_init(&m);
    int bad = 0;
    for (int i = 0; i < N; i++) {
        uint32_t got = mw_rc_decode_uint(&d, &m);
        if (got != v[i] && bad++ < 5)
            fprintf(stderr, "uint %u decoded as %u\n", v[i], got);
    }
    CHECK(bad == 0 && !d.error && d.buf == d.end);

    /* small values are cheap: a run of zeros costs well under a bit each */
    mw_rc_enc_free(&e);
    mw_rc_enc_init(&e);
    mw_uintmodel_init(&m);
    for (int i = 0; i < 8000; i++)
        mw_rc_encode_uint(&e, &m, 0);
    mw_rc_enc_finish(&e);
    CHECKF(e.size < 20, "%zu bytes for 8000 zeros", e.size);
    mw_rc_enc_free(&e);
}

/* ---- the 16-symbol model (format version 4) ---- */

/* A fresh model with every symbol at 1/16. */
static void symmodel_flat(mw_symmodel *m)
{
    uint16_t cum[MW_SYM_N];
    for (unsigned i = 0; i < MW_SYM_N; i++)
        cum[i] = (uint16_t)(2048 * i);
    mw_symmodel_init_as(m, cum, 0);
}

static int shares_valid(const mw_symmodel *m)
{
    if (m->cum[0] != 0)
        return 0;
    for (unsigned i = 0; i < MW_SYM_N; i++)
        if (mw_symmodel_freq(m, i) < 1 || mw_symmodel_freq(m, i) > 32768)
            return 0;
    return 1;
}

/* Symbols drawn from a distribution that changes halfway, mixed with
 * binary decisions and raw bits as the coefficient coder mixes them, come
 * back exactly, and the decoder reads exactly the bytes written. */
static void test_symbols_roundtrip(void)
{
    enum { N = 60000 };
    static unsigned sym[N], bit[N], raw[N];
    for (int pattern = 0; pattern < 3; pattern++) {
        rng_state = 100 + (uint64_t)pattern;
        for (int i = 0; i < N; i++) {
            double u = rng_unit();
            if (pattern == 0) /* uniform */
                sym[i] = (unsigned)(rng() % MW_SYM_N);
            else if (pattern == 1) /* geometric, then reversed */
                sym[i] = i < N / 2 ? (unsigned)(-log2(1 - u * 0.99998)) % MW_SYM_N
                                   : MW_SYM_N - 1 - (unsigned)(-log2(1 - u * 0.99998)) % MW_SYM_N;
            else /* one symbol throughout, then every other one in turn */
                sym[i] = i < N - 64 ? 3 : (unsigned)i % MW_SYM_N;
            bit[i] = rng_unit() < 0.2;
            raw[i] = (unsigned)(rng() & 7);
        }
        mw_symmodel ms[2];
        mw_bitmodel mb;
        symmodel_flat(&ms[0]);
        symmodel_flat(&ms[1]);
        mw_bitmodel_init(&mb);
        mw_rc_enc e;
        mw_rc_enc_init(&e);
        int valid = 1;
        for (int i = 0; i < N; i++) {
            mw_rc_encode_symbol(&e, &ms[i & 1], sym[i]);
            valid &= shares_valid(&ms[i & 1]);
            if (i % 3 == 0)
                mw_rc_encode_bit(&e, &mb, (int)bit[i]);
            if (i % 5 == 0)
                mw_rc_encode_bypass(&e, raw[i], 3);
        }
        CHECK(mw_rc_enc_finish(&e) == 0);
        CHECKF(valid, "pattern %d: a symbol's share left [1, 32768]", pattern);
        symmodel_flat(&ms[0]);
        symmodel_flat(&ms[1]);
        mw_bitmodel_init(&mb);
        uint8_t *buf = exact_copy(e.buf, e.size);
        mw_rc_dec d;
        mw_rc_dec_init(&d, buf, e.size);
        int bad = 0;
        for (int i = 0; i < N; i++) {
            bad += mw_rc_decode_symbol(&d, &ms[i & 1]) != sym[i];
            if (i % 3 == 0)
                bad += mw_rc_decode_bit(&d, &mb) != (int)bit[i];
            if (i % 5 == 0)
                bad += mw_rc_decode_bypass(&d, 3) != raw[i];
        }
        CHECKF(bad == 0 && !d.error && d.buf == d.end, "pattern %d: %d wrong, error %d", pattern,
               bad, d.error);
        /* Nearly one symbol: the bytes are the raw bits (3 every fifth
         * symbol) and the decisions (under a bit each), and a few hundred
         * bytes at most for all the symbols, not the 4 bits each of a
         * flat model. */
        if (pattern == 2)
            CHECKF(e.size * 8 < 3 * (size_t)(N / 5) + N / 3 + 2000, "%zu bytes", e.size);
        free(buf);
        mw_rc_enc_free(&e);
    }
}

/* The model's arithmetic against values worked out by hand from
 * doc/format.md, and the SSE2 forms against the portable ones. */
static void test_symmodel_arithmetic(void)
{
    mw_symmodel m;
    symmodel_flat(&m);
    CHECK(m.cum[1] == 2048 && m.cum[15] == 30720 && mw_symmodel_freq(&m, 15) == 2048);
    CHECK(abs((int)mw_symmodel_cost(&m, 0) - 4 * 256) <= 2); /* 4 bits, in 1/256 */
    /* symbol 0 at count 0 (rate 2): cum[1] = 2048 + floor((32753 - 2048) / 4) */
    mw_symmodel_learn(&m, 0);
    CHECK(m.cum[0] == 0 && m.cum[1] == 2048 + 7676 && m.cum[15] == 30720 + 511 && m.count == 1);
    /* symbol 15: cum[i] moves toward i, e.g. cum[15] = 31231 + floor((15 - 31231) / 4) */
    mw_symmodel_learn(&m, 15);
    CHECK(m.cum[15] == 31231 - 7804 && m.cum[1] == 9724 - 2431);
    /* the rate slows from 2^-2 to 2^-7 as the model learns */
    CHECK(mw_sym_rate[0] == 2 && mw_sym_rate[3] == 2 && mw_sym_rate[4] == 3 &&
          mw_sym_rate[123] == 6 && mw_sym_rate[124] == 7 && mw_sym_rate[255] == 7);
    rng_state = 77;
    int differ = 0;
    for (int t = 0; t < 20000; t++) {
        mw_symmodel a, b;
        symmodel_flat(&a);
        for (int k = (int)(rng() % 300); k > 0; k--)
            mw_symmodel_learn_portable(&a, (unsigned)(rng() % MW_SYM_N));
        b = a;
        unsigned sym = (unsigned)(rng() % MW_SYM_N);
        mw_symmodel_learn(&a, sym);
        mw_symmodel_learn_portable(&b, sym);
        differ += memcmp(a.cum, b.cum, sizeof(a.cum)) != 0 || a.count != b.count;
        uint32_t v = (uint32_t)(rng() % 40000);
        differ += mw_symmodel_rank(&a, v) != mw_symmodel_rank_portable(&a, v);
        differ += mw_symmodel_rank(&a, a.cum[sym]) != mw_symmodel_rank_portable(&a, a.cum[sym]);
    }
    CHECKF(differ == 0, "%d differences between the vector and portable forms", differ);
}

static void test_rc_golden(void)
{
    /* Frozen: a change here is a bitstream format change. */
    enum { N = 3000 };
    rc_op *ops = make_ops(N, 13);
    if (!ops)
        return;
    mw_rc_enc e;
    encode_ops(&e, ops, N);
    uint32_t h = fnv1a(e.buf, e.size);
    CHECKF(e.size == 3099 && h == 0x38ebf5c8u, "size %zu, hash 0x%08x", e.size, h);
    /* an empty stream is the four bytes of the flush */
    mw_rc_enc_free(&e);
    mw_rc_enc_init(&e);
    mw_rc_enc_finish(&e);
    CHECK(e.size == 4 && e.buf && fnv1a(e.buf, 4) == fnv1a((const uint8_t[4]){ 0, 0, 0, 0 }, 4));
    mw_rc_enc_free(&e);
    /* by hand: one 1 at p(0) = 32769/65536 leaves low = 65535 * 32769, and
     * the flush writes its four bytes */
    mw_bitmodel m;
    mw_bitmodel_init(&m);
    mw_rc_enc_init(&e);
    mw_rc_encode_bit(&e, &m, 1);
    mw_rc_enc_finish(&e);
    static const uint8_t one[4] = { 0x80, 0x00, 0x7F, 0xFF };
    CHECK(e.size == 4 && memcmp(e.buf, one, 4) == 0);
    mw_rc_enc_free(&e);
    free(ops);
}

static void test_rc_truncation(void)
{
    enum { N = 400 };
    rc_op *ops = make_ops(N, 14);
    if (!ops)
        return;
    mw_rc_enc e;
    encode_ops(&e, ops, N);
    CHECK(e.size > 100);
    int missed = 0;
    /* A valid stream is read to its last byte and not beyond, so decoding
     * any shorter prefix must run past its end, and say so. */
    for (size_t n = 0; n < e.size; n++) {
        uint8_t *buf = exact_copy(e.buf, n);
        mw_rc_dec d;
        decode_ops(&d, buf, n, ops, N);
        missed += !d.error;
        free(buf);
    }
    CHECKF(missed == 0, "%d of %zu prefixes decoded without an error", missed, e.size);
    mw_rc_dec d;
    uint8_t *buf = exact_copy(e.buf, e.size);
    CHECK(decode_ops(&d, buf, e.size, ops, N) == N && !d.error);
    free(buf);
    mw_rc_enc_free(&e);
    free(ops);
}

static void test_rc_garbage(void)
{
    enum { N = 2000 };
    rc_op *ops = make_ops(N, 15);
    if (!ops)
        return;
    rng_state = 16;
    int errors = 0;
    for (int t = 0; t < 300; t++) {
        size_t n = (size_t)(rng() % 200);
        uint8_t *buf = malloc(n ? n : 1);
        for (size_t i = 0; i < n; i++)
            buf[i] = (uint8_t)(t < 100 ? 0xFF : t < 120 ? 0x00 : rng());
        mw_rc_dec d;
        decode_ops(&d, buf, n, ops, N);
        errors += d.error;
        free(buf);
    }
    /* every buffer was too short for 2000 operations of this mix */
    CHECKF(errors == 300, "%d of 300 short garbage buffers flagged", errors);

    /* whatever the data, a bypass read of n bits gives n bits */
    int wide = 0;
    for (int t = 0; t < 200; t++) {
        uint8_t buf[64];
        for (size_t i = 0; i < sizeof buf; i++)
            buf[i] = (uint8_t)(t & 1 ? 0xFF : rng());
        mw_rc_dec g;
        mw_rc_dec_init(&g, buf, sizeof buf);
        for (int i = 0; i < 40; i++) {
            int nb = 1 + (int)(rng() % 31);
            wide += mw_rc_decode_bypass(&g, nb) >> nb != 0;
        }
    }
    CHECKF(wide == 0, "%d bypass reads out of range", wide);
    mw_rc_dec d;
    mw_rc_dec_init(&d, NULL, 0);
    mw_bitmodel m;
    mw_bitmodel_init(&m);
    mw_rc_decode_bit(&d, &m);
    CHECK(d.error);

    /* a zeroed model is still a valid one: nothing divides by zero or hangs */
    mw_bitmodel z;
    memset(&z, 0, sizeof z);
    mw_rc_enc e;
    mw_rc_enc_init(&e);
    for (int i = 0; i < 100; i++)
        mw_rc_encode_bit(&e, &z, i & 1);
    mw_rc_enc_finish(&e);
    memset(&z, 0, sizeof z);
    mw_rc_dec_init(&d, e.buf, e.size);
    int bad = 0;
    for (int i = 0; i < 100; i++)
        bad += mw_rc_decode_bit(&d, &z) != (i & 1);
    CHECK(bad == 0 && !d.error);
    mw_rc_enc_free(&e);
    free(ops);
}

static void test_rc_model(void)
{
    mw_bitmodel m;
    mw_bitmodel_init(&m);
    CHECK(abs((int)mw_bitmodel_cost(&m, 0) - 256) <= 1 &&
          abs((int)mw_bitmodel_cost(&m, 1) - 256) <= 1);
    /* the estimate never reaches 0 or 1, however long the run */
    mw_rc_enc e;
    mw_rc_enc_init(&e);
    for (int i = 0; i < 200000; i++)
        mw_rc_encode_bit(&e, &m, 0);
    uint32_t c1 = mw_bitmodel_cost(&m, 1), c0 = mw_bitmodel_cost(&m, 0);
    CHECKF(c1 >= 8 * 256 && c1 <= 16 * 256 && c0 >= 1 && c0 < 4, "cost(1) %u, cost(0) %u", c1, c0);
    for (int i = 0; i < 200000; i++)
        mw_rc_encode_bit(&e, &m, 1);
    c1 = mw_bitmodel_cost(&m, 1);
    c0 = mw_bitmodel_cost(&m, 0);
    CHECKF(c0 >= 8 * 256 && c0 <= 16 * 256 && c1 >= 1 && c1 < 4, "cost(1) %u, cost(0) %u", c1, c0);
    CHECK(mw_rc_enc_finish(&e) == 0 && e.size < 400);
    mw_rc_enc_free(&e);

    /* the cost table against -log2 for every probability a model can give */
    int worst = 0;
    for (uint32_t p = 1; p < 65536; p += 2) {
        m.fast = m.slow = m.p0 = (uint16_t)p;
        m.slow_frac = 0;
        for (int bit = 0; bit < 2; bit++) {
            double want = -256.0 * log2((bit ? 65536.0 - p : (double)p) / 65536.0);
            int err = abs((int)mw_bitmodel_cost(&m, bit) - (int)lround(want));
            if (err > worst)
                worst = err;
        }
    }
    CHECKF(worst <= 2, "cost off by %d/256 bit", worst);

    /* a fresh model learns quickly: 300 bits at p(1) = 0.03, averaged over
     * many runs, cost within 15% of their information content */
    rng_state = 17;
    double cost = 0, info = 0;
    for (int r = 0; r < 500; r++) {
        mw_bitmodel_init(&m);
        for (int i = 0; i < 300; i++) {
            int b = rng_unit() < 0.03;
            cost += mw_bitmodel_cost(&m, b) / 256.0;
            info += -log2(b ? 0.03 : 0.97);
            mw_rc_enc_init(&e);
            mw_rc_encode_bit(&e, &m, b); /* the update only */
            mw_rc_enc_free(&e);
        }
    }
    printf("range coder: fresh models, 300 bits at p(1) = 0.03: +%.1f%% over information\n",
           (cost / info - 1) * 100);
    CHECKF(cost < info * 1.15, "+%.1f%%", (cost / info - 1) * 100);
}

static void bench_rc(void)
{
    enum { N = 4000000, CTX = 16 };
    uint8_t *bits = malloc(N), *ctx = malloc(N);
    if (!bits || !ctx)
        goto out;
    rng_state = 18;
    for (int i = 0; i < N; i++) {
        ctx[i] = (uint8_t)(rng() % CTX);
        bits[i] = rng_unit() < 0.02 + 0.03 * ctx[i];
    }
    mw_bitmodel m[CTX];
    for (int i = 0; i < CTX; i++)
        mw_bitmodel_init(&m[i]);
    mw_rc_enc e;
    mw_rc_enc_init(&e);
    double t0 = now_ns();
    for (int i = 0; i < N; i++)
        mw_rc_encode_bit(&e, &m[ctx[i]], bits[i]);
    mw_rc_enc_finish(&e);
    double t1 = now_ns();
    for (int i = 0; i < CTX; i++)
        mw_bitmodel_init(&m[i]);
    mw_rc_dec d;
    mw_rc_dec_init(&d, e.buf, e.size);
    unsigned bad = 0;
    double t2 = now_ns();
    for (int i = 0; i < N; i++)
        bad += (unsigned)(mw_rc_decode_bit(&d, &m[ctx[i]]) ^ bits[i]);
    double t3 = now_ns();
    CHECK(bad == 0 && !d.error);
    printf("range coder speed (not a test): encode %.2f ns, decode %.2f ns a decision "
           "(%d decisions, %d contexts, %.3f bits each)\n",
           (t1 - t0) / N, (t3 - t2) / N, N, CTX, e.size * 8.0 / N);
    mw_rc_enc_free(&e);
out:
    free(bits);
    free(ctx);
}

/* ======================= Huffman ======================= */

static uint64_t cost_of(const uint32_t *freq, const uint8_t *len, int n)
{
    uint64_t c = 0;
    for (int i = 0; i < n; i++)
        c += (uint64_t)freq[i] * len[i];
    return c;
}

/* Kraft sum in units of 2^-MW_HUFF_MAX_LEN; max length in *maxl. */
static uint64_t kraft_of(const uint8_t *len, int n, int *maxl)
{
    uint64_t k = 0;
    *maxl = 0;
    for (int i = 0; i < n; i++) {
        if (len[i] > *maxl)
            *maxl = len[i];
        if (len[i] && len[i] <= MW_HUFF_MAX_LEN)
            k += (uint64_t)1 << (MW_HUFF_MAX_LEN - len[i]);
    }
    return k;
}

/* Reference 1: textbook Huffman without a limit, by repeatedly joining the
 * two lightest roots (quadratic, plain). Depths go to len; returns the cost. */
static uint64_t ref_huffman(const uint32_t *freq, int n, uint8_t *len)
{
    enum { M = 2 * MW_HUFF_MAX_SYMBOLS };
    uint64_t w[M];
    int parent[M], alive[M], nodes = 0, used = 0;
    if (n < 1 || n > MW_HUFF_MAX_SYMBOLS)
        return 0;
    for (int i = 0; i < n; i++) {
        w[nodes] = freq[i];
        parent[nodes] = -1;
        alive[nodes] = freq[i] != 0;
        used += alive[nodes];
        nodes++;
    }
    memset(len, 0, (size_t)n);
    if (used == 1) {
        for (int i = 0; i < n; i++)
            len[i] = freq[i] ? 1 : 0;
        return cost_of(freq, len, n);
    }
    for (int roots = used; roots > 1; roots--) {
        int a = -1, b = -1;
        for (int i = 0; i < nodes; i++) {
            if (!alive[i])
                continue;
            if (a < 0 || w[i] < w[a]) {
                b = a;
                a = i;
            } else if (b < 0 || w[i] < w[b]) {
                b = i;
            }
        }
        w[nodes] = w[a] + w[b];
        parent[nodes] = -1;
        alive[nodes] = 1;
        parent[a] = parent[b] = nodes;
        alive[a] = alive[b] = 0;
        nodes++;
    }
    for (int i = 0; i < n; i++) {
        if (!freq[i])
            continue;
        int d = 0;
        for (int j = i; parent[j] >= 0; j = parent[j])
            d++;
        len[i] = (uint8_t)(d > 255 ? 255 : d);
    }
    return cost_of(freq, len, n);
}

/* Reference 2: the exact optimum under a length limit L <= 12, by dynamic
 * programming over the Kraft budget in units of 2^-L (any lengths whose
 * Kraft sum is at most 1 form a prefix code). */
static uint64_t ref_limited(const uint32_t *freq, int n, int L)
{
    int budget = 1 << L;
    uint64_t *best = malloc((size_t)(budget + 1) * sizeof *best);
    uint64_t *next = malloc((size_t)(budget + 1) * sizeof *next);
    const uint64_t inf = UINT64_MAX / 2;
    for (int u = 0; u <= budget; u++)
        best[u] = u == 0 ? 0 : inf; /* best[u]: symbols so far using exactly u */
    for (int i = 0; i < n; i++) {
        if (!freq[i])
            continue;
        for (int u = 0; u <= budget; u++)
            next[u] = inf;
        for (int u = 0; u <= budget; u++) {
            if (best[u] >= inf)
                continue;
            for (int l = 1; l <= L; l++) {
                int v = u + (1 << (L - l));
                if (v <= budget && best[u] + (uint64_t)freq[i] * l < next[v])
                    next[v] = best[u] + (uint64_t)freq[i] * l;
            }
        }
        uint64_t *t = best;
        best = next;
        next = t;
    }
    uint64_t r = inf;
    for (int u = 0; u <= budget; u++)
        if (best[u] < r)
            r = best[u];
    free(best);
    free(next);
    return r;
}

static void test_huff_known(void)
{
    uint8_t len[8];
    static const uint32_t f1[4] = { 1, 1, 2, 4 };
    CHECK(mw_huff_lengths(f1, 4, 20, len) == 0 && len[0] == 3 && len[1] == 3 && len[2] == 2 &&
          len[3] == 1);
    /* the same with a limit of 2: all four get two bits */
    CHECK(mw_huff_lengths(f1, 4, 2, len) == 0 && len[0] == 2 && len[1] == 2 && len[2] == 2 &&
          len[3] == 2);
    static const uint32_t f2[3] = { 0, 9, 0 };
    CHECK(mw_huff_lengths(f2, 3, 20, len) == 0 && len[0] == 0 && len[1] == 1 && len[2] == 0);
    static const uint32_t f3[5] = { 7, 0, 0, 1, 0 };
    CHECK(mw_huff_lengths(f3, 5, 1, len) == 0 && len[0] == 1 && len[3] == 1 && len[1] == 0);
    static const uint32_t f4[2] = { 0, 0 };
    memset(len, 9, sizeof len);
    CHECK(mw_huff_lengths(f4, 2, 20, len) == 0 && len[0] == 0 && len[1] == 0);
    static const uint32_t f5[1] = { 3 };
    CHECK(mw_huff_lengths(f5, 1, 1, len) == 0 && len[0] == 1);
    /* bad arguments */
    static const uint32_t f6[5] = { 1, 1, 1, 1, 1 };
    CHECK(mw_huff_lengths(f6, 5, 2, len) == -1);
    CHECK(mw_huff_lengths(f6, 0, 20, len) == -1);
    CHECK(mw_huff_lengths(f6, MW_HUFF_MAX_SYMBOLS + 1, 20, len) == -1);
    CHECK(mw_huff_lengths(f6, 5, 0, len) == -1);
    CHECK(mw_huff_lengths(f6, 5, MW_HUFF_MAX_LEN + 1, len) == -1);
    CHECK(mw_huff_lengths(NULL, 5, 20, len) == -1);
    CHECK(mw_huff_lengths(f6, 5, 20, NULL) == -1);
    /* large frequencies do not overflow: 2 2 2 2 beats 1 2 3 3 by one */
    static const uint32_t f7[4] = { UINT32_MAX, UINT32_MAX, UINT32_MAX, 1 };
    CHECK(mw_huff_lengths(f7, 4, 20, len) == 0 && len[0] == 2 && len[1] == 2 && len[2] == 2 &&
          len[3] == 2);
    static const uint32_t f8[4] = { UINT32_MAX, UINT32_MAX / 2, UINT32_MAX / 4, 1 };
    CHECK(mw_huff_lengths(f8, 4, 20, len) == 0 && len[0] == 1 && len[1] == 2 && len[2] == 3 &&
          len[3] == 3);
}

static void random_freqs(uint32_t *freq, int n, int style)
{
    for (int i = 0; i < n; i++) {
        switch (style) {
        case 0: freq[i] = (uint32_t)(rng() % 1000) + 1; break;             /* flat */
        case 1: freq[i] = (uint32_t)(1e6 * pow(0.8, i)) + 1; break;         /* geometric */
        case 2: freq[i] = rng() % 3 ? 0 : (uint32_t)(rng() % 100000) + 1; break; /* sparse */
        default: { /* wide range */
            int shift = 33 + (int)(rng() % 31);
            freq[i] = (uint32_t)(rng() >> shift) + 1;
            break;
        }
        }
    }
}

static void test_huff_optimal(void)
{
    static const int sizes[] = { 2, 3, 5, 8, 17, 60, 100, 300, 512 };
    uint32_t freq[MW_HUFF_MAX_SYMBOLS];
    uint8_t len[MW_HUFF_MAX_SYMBOLS], ref[MW_HUFF_MAX_SYMBOLS];
    rng_state = 20;
    int compared = 0, limited = 0;
    for (size_t s = 0; s < sizeof sizes / sizeof sizes[0]; s++) {
        for (int style = 0; style < 4; style++) {
            for (int rep = 0; rep < 3; rep++) {
                int n = sizes[s];
                random_freqs(freq, n, style);
                uint64_t rc = ref_huffman(freq, n, ref);
                int rmax, maxl;
                kraft_of(ref, n, &rmax);
                CHECK(mw_huff_lengths(freq, n, MW_HUFF_MAX_LEN, len) == 0);
                uint64_t k = kraft_of(len, n, &maxl);
                CHECK(k <= 1u << MW_HUFF_MAX_LEN && maxl <= MW_HUFF_MAX_LEN);
                if (rmax <= MW_HUFF_MAX_LEN) {
                    CHECKF(cost_of(freq, len, n) == rc, "n %d style %d: %llu, Huffman %llu", n,
                           style, (unsigned long long)cost_of(freq, len, n),
                           (unsigned long long)rc);
                    compared++;
                }
                /* a limit that binds, against the exact optimum */
                int used = 0;
                for (int i = 0; i < n; i++)
                    used += freq[i] != 0;
                int lmin = 1;
                while ((1 << lmin) < used)
                    lmin++;
                for (int L = lmin; L <= 12 && L < rmax && n <= 100; L++) {
                    CHECK(mw_huff_lengths(freq, n, L, len) == 0);
                    k = kraft_of(len, n, &maxl);
                    uint64_t want = ref_limited(freq, n, L);
                    CHECKF(k <= 1u << MW_HUFF_MAX_LEN && maxl <= L && cost_of(freq, len, n) == want,
                           "n %d style %d L %d: cost %llu, optimum %llu, max %d", n, style, L,
                           (unsigned long long)cost_of(freq, len, n), (unsigned long long)want,
                           maxl);
                    limited++;
                }
            }
        }
    }
    CHECK(compared >= 80 && limited >= 30);
    printf("huffman: %d sets equal plain Huffman, %d limited sets equal the exact optimum\n",
           compared, limited);
}

static void test_huff_fibonacci(void)
{
    /* Fibonacci frequencies make the deepest Huffman tree: depth n - 1. */
    enum { N = 45 };
    uint32_t freq[N];
    uint8_t len[N];
    freq[0] = freq[1] = 1;
    for (int i = 2; i < N; i++)
        freq[i] = freq[i - 1] + freq[i - 2];
    uint64_t prev = UINT64_MAX;
    for (int L = 6; L <= MW_HUFF_MAX_LEN; L++) {
        int maxl;
        CHECK(mw_huff_lengths(freq, N, L, len) == 0);
        uint64_t k = kraft_of(len, N, &maxl);
        uint64_t c = cost_of(freq, len, N);
        CHECKF(maxl <= L && k == 1u << MW_HUFF_MAX_LEN, "L %d: max %d, Kraft %llu", L, maxl,
               (unsigned long long)k);
        CHECK(c <= prev); /* a looser limit never costs more */
        prev = c;
        if (L <= 10) {
            uint64_t want = ref_limited(freq, N, L);
            CHECKF(c == want, "L %d: %llu, optimum %llu", L, (unsigned long long)c,
                   (unsigned long long)want);
        }
    }
    /* in reverse order the same lengths, mirrored */
    uint32_t rfreq[N];
    uint8_t rlen[N];
    for (int i = 0; i < N; i++)
        rfreq[i] = freq[N - 1 - i];
    mw_huff_lengths(freq, N, 12, len);
    mw_huff_lengths(rfreq, N, 12, rlen);
    CHECK(cost_of(freq, len, N) == cost_of(rfreq, rlen, N));
}

/* Encodes syms with lengths, decodes from an exact-size copy. Returns the
 * number decoded right; *err the reader's flag, *extra the bits left over. */
static int huff_round_trip(const uint8_t *lengths, int nsym, const uint16_t *syms, int n,
                           int *err, int *extra, double *ns)
{
    mw_huff_encoder enc;
    static mw_huff_decoder dec;
    if (mw_huff_encoder_init(&enc, lengths, nsym) || mw_huff_decoder_init(&dec, lengths, nsym))
        return -1;
    mw_bitwriter w;
    mw_bitwriter_init(&w);
    uint64_t bits = 0;
    for (int i = 0; i < n; i++) {
        mw_huff_put(&w, &enc, syms[i]);
        bits += enc.len[syms[i]];
    }
    mw_bitwriter_flush(&w);
    uint8_t *buf = exact_copy(w.out.buf, w.out.size);
    mw_bitreader r;
    mw_bitreader_init(&r, buf, w.out.size);
    int good = 0;
    double t0 = now_ns();
    for (int i = 0; i < n; i++)
        good += mw_huff_get(&r, &dec) == syms[i];
    if (ns)
        *ns = (now_ns() - t0) / n;
    *err = r.error;
    *extra = (int)(w.out.size * 8 - bits);
    free(buf);
    mw_bitwriter_free(&w);
    return good;
}

static void test_huff_round_trip(void)
{
    enum { N = 100000, NSYM = 300 };
    uint32_t freq[NSYM];
    uint8_t len[NSYM];
    uint16_t *syms = malloc(N * sizeof *syms);
    if (!syms)
        return;
    /* a steep distribution, so that codes run past the decoder's 10-bit
     * first level */
    double cdf[NSYM], total = 0;
    for (int i = 0; i < NSYM; i++) {
        total += pow(0.6, i < 40 ? i : 40) * (i % 7 == 3 ? 0 : 1);
        cdf[i] = total;
    }
    rng_state = 21;
    for (int i = 0; i < N; i++) {
        double u = rng_unit() * total;
        int s = 0;
        while (s < NSYM - 1 && cdf[s] <= u)
            s++;
        syms[i] = (uint16_t)s;
    }
    memset(freq, 0, sizeof freq);
    for (int i = 0; i < N; i++)
        freq[syms[i]]++;
    static const int limits[] = { 20, 15, 11, 10, 9 };
    for (size_t t = 0; t < sizeof limits / sizeof limits[0]; t++) {
        int err = 0, extra = 0, maxl = 0;
        double ns = 0;
        CHECK(mw_huff_lengths(freq, NSYM, limits[t], len) == 0);
        kraft_of(len, NSYM, &maxl);
        int good = huff_round_trip(len, NSYM, syms, N, &err, &extra, &ns);
        CHECKF(good == N && !err && extra >= 0 && extra < 8, "limit %d: %d right, error %d",
               limits[t], good, err);
        if (t == 0) {
            CHECKF(maxl > 10, "longest code %d: the second level is not tested", maxl);
            printf("huffman decode (not a test): %.2f ns a symbol, codes up to %d bits\n", ns, maxl);
        }
    }
    /* canonical order: by length, then by symbol, consecutive */
    mw_huff_lengths(freq, NSYM, 20, len);
    mw_huff_encoder enc;
    CHECK(mw_huff_encoder_init(&enc, len, NSYM) == 0);
    int bad = 0, prev = -1;
    for (int l = 1; l <= MW_HUFF_MAX_LEN; l++)
        for (int s = 0; s < NSYM; s++)
            if (len[s] == l) {
                uint32_t left = enc.code[s] << (MW_HUFF_MAX_LEN - l);
                if (prev >= 0 && left <= (uint32_t)prev)
                    bad++;
                prev = (int)left;
            }
    CHECK(bad == 0);
    free(syms);
}

static void test_huff_single_and_incomplete(void)
{
    /* one symbol: one bit each, the other codeword is an error */
    static const uint8_t one[4] = { 0, 0, 1, 0 };
    uint16_t syms[1000];
    for (int i = 0; i < 1000; i++)
        syms[i] = 2;
    int err, extra;
    CHECK(huff_round_trip(one, 4, syms, 1000, &err, &extra, NULL) == 1000 && !err);
    static mw_huff_decoder dec;
    CHECK(mw_huff_decoder_init(&dec, one, 4) == 0);
    static const uint8_t ones[1] = { 0x7F };
    mw_bitreader r;
    mw_bitreader_init(&r, ones, 1);
    CHECK(mw_huff_get(&r, &dec) == 2 && !r.error);
    CHECK(mw_huff_get(&r, &dec) == 0 && r.error);

    /* nsym = 1 works too */
    static const uint8_t solo[1] = { 1 };
    CHECK(huff_round_trip(solo, 1, syms, 0, &err, &extra, NULL) == 0 && !err);
    memset(syms, 0, sizeof syms);
    CHECK(huff_round_trip(solo, 1, syms, 1000, &err, &extra, NULL) == 1000 && !err);

    /* incomplete: 0, 10 used, 11 not; 11 on a long code too */
    static const uint8_t inc[3] = { 1, 2, 0 };
    CHECK(mw_huff_decoder_init(&dec, inc, 3) == 0);
    static const uint8_t b1[1] = { 0x2C }; /* 0 0 10 11 00 */
    mw_bitreader_init(&r, b1, 1);
    CHECK(mw_huff_get(&r, &dec) == 0 && mw_huff_get(&r, &dec) == 0 &&
          mw_huff_get(&r, &dec) == 1 && !r.error);
    CHECK(mw_huff_get(&r, &dec) == 0 && r.error);
    /* an incomplete set with 20-bit codes: 1, then 19 more, unused tail */
    uint8_t deep[21];
    for (int i = 0; i < 20; i++)
        deep[i] = (uint8_t)(i + 1);
    deep[20] = 0; /* Kraft 1 - 2^-20 */
    CHECK(mw_huff_decoder_init(&dec, deep, 21) == 0);
    static const uint8_t allones[4] = { 0xFF, 0xFF, 0xFF, 0xFF };
    mw_bitreader_init(&r, allones, 4);
    CHECK(mw_huff_get(&r, &dec) == 0 && r.error);
    static const uint8_t b2[3] = { 0xFF, 0xFF, 0xE0 }; /* 19 ones, a zero: symbol 19 */
    mw_bitreader_init(&r, b2, 3);
    CHECK(mw_huff_get(&r, &dec) == 19 && !r.error);
}

static void test_huff_reject(void)
{
    static mw_huff_decoder dec;
    mw_huff_encoder enc;
    static const uint8_t over[3] = { 1, 1, 1 };
    CHECK(mw_huff_decoder_init(&dec, over, 3) == -1 && mw_huff_encoder_init(&enc, over, 3) == -1);
    static const uint8_t over2[6] = { 2, 2, 2, 3, 3, 3 }; /* 3/4 + 3/8 */
    CHECK(mw_huff_decoder_init(&dec, over2, 6) == -1);
    static const uint8_t empty[4] = { 0, 0, 0, 0 };
    CHECK(mw_huff_decoder_init(&dec, empty, 4) == -1 && mw_huff_encoder_init(&enc, empty, 4) == -1);
    static const uint8_t toolong[2] = { 1, MW_HUFF_MAX_LEN + 1 };
    CHECK(mw_huff_decoder_init(&dec, toolong, 2) == -1);
    CHECK(mw_huff_decoder_init(&dec, over, 0) == -1);
    CHECK(mw_huff_decoder_init(&dec, over, MW_HUFF_MAX_SYMBOLS + 1) == -1);
    static const uint8_t full[4] = { 2, 2, 2, 2 };
    CHECK(mw_huff_decoder_init(&dec, full, 4) == 0);

    /* tables in the stream: written fine, rejected on reading */
    uint8_t got[8];
    mw_bitwriter w;
    mw_bitwriter_init(&w);
    mw_huff_write_lengths(&w, over, 3);
    mw_huff_write_lengths(&w, empty, 4);
    mw_bitwriter_flush(&w);
    mw_bitreader r;
    mw_bitreader_init(&r, w.out.buf, w.out.size);
    memset(got, 7, sizeof got);
    CHECK(mw_huff_read_lengths(&r, got, 3) == -1 && got[0] == 0 && got[2] == 0);
    mw_bitwriter_free(&w);

    /* hand-made bad tables: nsym 3 takes two bits of count */
    static const struct {
        uint8_t bytes[3];
        const char *what;
    } bad[] = {
        { { 0xC0 }, "count 4 > nsym 3: 11" },
        { { 0x70 }, "below 0: 01 110" },
        { { 0x7E, 0xA0 }, "length 21: 01 1111 10101" },
        { { 0x78, 0x00 }, "run past N: 01 1110 0000" },
        { { 0x40 }, "all zero: 01 0 0" },
    };
    for (size_t i = 0; i < sizeof bad / sizeof bad[0]; i++) {
        mw_bitreader_init(&r, bad[i].bytes, sizeof bad[i].bytes);
        CHECKF(mw_huff_read_lengths(&r, got, 3) == -1, "%s", bad[i].what);
    }
    /* a good hand-made one, to show the bad ones fail for their reason */
    static const uint8_t ok[2] = { 0xA6, 0x00 }; /* N - 1 = 2 "10", "10" "0" "110": 1 1 0 */
    mw_bitreader_init(&r, ok, 2);
    CHECK(mw_huff_read_lengths(&r, got, 3) == 0 && got[0] == 1 && got[1] == 1 && got[2] == 0 &&
          !r.error);
    /* a cut table is an error */
    mw_bitreader_init(&r, ok, 0);
    CHECK(mw_huff_read_lengths(&r, got, 3) == -1);
    CHECK(mw_huff_read_lengths(&r, got, 0) == -1);
}

static void test_huff_tables(void)
{
    /* Frozen layout, derived by hand from the scheme in huffman.c:
     * nsym 8, lengths 2 2 3 3 3 4 4 0: N - 1 = 6 in 3 bits "110",
     * "1111 00010", "0", "10", "0", "0", "10", "0", padded. */
    static const uint8_t lens[8] = { 2, 2, 3, 3, 3, 4, 4, 0 };
    static const uint8_t want[3] = { 0xDE, 0x24, 0x40 };
    mw_bitwriter w;
    mw_bitwriter_init(&w);
    mw_huff_write_lengths(&w, lens, 8);
    mw_bitwriter_flush(&w);
    CHECK(w.out.size == 3 && memcmp(w.out.buf, want, 3) == 0);
    mw_bitwriter_free(&w);

    /* round trips: each table is followed by a sentinel that must come out */
    uint8_t len[MW_HUFF_MAX_SYMBOLS], got[MW_HUFF_MAX_SYMBOLS];
    uint32_t freq[MW_HUFF_MAX_SYMBOLS];
    static const int sizes[] = { 1, 2, 3, 7, 64, 100, 257, 511, 512 };
    rng_state = 22;
    int tables = 0, bad = 0;
    size_t total_bits = 0;
    mw_bitwriter_init(&w);
    uint8_t all[40][MW_HUFF_MAX_SYMBOLS];
    int nsyms[40];
    for (int t = 0; t < 40; t++) {
        int n = sizes[t % 9];
        random_freqs(freq, n, t % 4);
        if (t % 5 == 4) /* long runs of unused symbols, and a used last one */
            for (int i = 0; i < n; i++)
                freq[i] = i % 50 < 30 && i != n - 1 ? 0 : freq[i] + 1;
        if (mw_huff_lengths(freq, n, t % 3 ? 20 : 12, len)) {
            bad++;
            continue;
        }
        size_t before = w.out.size * 8 + (size_t)w.nacc;
        mw_huff_write_lengths(&w, len, n);
        total_bits += w.out.size * 8 + (size_t)w.nacc - before;
        mw_bitwriter_put(&w, 0x1ABC, 13);
        memcpy(all[t], len, (size_t)n);
        nsyms[t] = n;
        tables++;
    }
    mw_bitwriter_flush(&w);
    mw_bitreader r;
    mw_bitreader_init(&r, w.out.buf, w.out.size);
    for (int t = 0; t < tables; t++) {
        int n = nsyms[t];
        int ok = mw_huff_read_lengths(&r, got, n) == 0 && memcmp(got, all[t], (size_t)n) == 0 &&
                 mw_bitreader_get(&r, 13) == 0x1ABC;
        CHECKF(ok, "table %d (nsym %d)", t, n);
    }
    CHECK(bad == 0 && tables == 40 && !r.error);
    printf("huffman: 40 length tables in %zu bytes\n", total_bits / 8);
    mw_bitwriter_free(&w);

    /* runs of every length, up to past 23, and jumps both ways */
    static const int runs[] = { 1, 7, 8, 9, 22, 23, 24, 31, 46, 47, 100 };
    for (size_t i = 0; i < sizeof runs / sizeof runs[0]; i++) {
        int n = 0;
        memset(len, 0, sizeof len);
        len[n++] = 1;
        for (int k = 0; k < runs[i] && n < 400; k++)
            len[n++] = 0;
        for (int k = 0; k < runs[i] && n < 400; k++)
            len[n++] = 9;
        len[n++] = 20;
        len[n++] = 19;
        len[n++] = 3;
        mw_bitwriter_init(&w);
        mw_huff_write_lengths(&w, len, 400);
        mw_bitwriter_flush(&w);
        mw_bitreader_init(&r, w.out.buf, w.out.size);
        memset(got, 0xEE, sizeof got);
        int rc = mw_huff_read_lengths(&r, got, 400);
        CHECKF(rc == 0 && memcmp(got, len, 400) == 0, "runs of %d", runs[i]);
        mw_bitwriter_free(&w);
    }
}

static void test_huff_hostile(void)
{
    static mw_huff_decoder dec;
    uint8_t len[MW_HUFF_MAX_SYMBOLS];
    rng_state = 23;
    int accepted = 0;
    for (int t = 0; t < 3000; t++) {
        size_t n = (size_t)(rng() % 300);
        uint8_t *buf = malloc(n ? n : 1);
        for (size_t i = 0; i < n; i++)
            buf[i] = (uint8_t)(t % 3 ? rng() : rng() | rng());
        int nsym = (int)(rng() % MW_HUFF_MAX_SYMBOLS) + 1;
        mw_bitreader r;
        mw_bitreader_init(&r, buf, n);
        if (mw_huff_read_lengths(&r, len, nsym) == 0) {
            accepted++;
            CHECK(mw_huff_decoder_init(&dec, len, nsym) == 0);
            for (int i = 0; i < 3000 && !r.error; i++) {
                int s = mw_huff_get(&r, &dec);
                if (s < 0 || s >= nsym || (!r.error && len[s] == 0)) {
                    CHECKF(0, "decoded symbol %d of %d", s, nsym);
                    break;
                }
            }
        }
        free(buf);
    }
    printf("huffman: %d of 3000 garbage tables were valid ones\n", accepted);

    /* garbage codes for a valid decoder: every prefix of a real stream */
    enum { N = 300, NSYM = 40 };
    uint32_t freq[NSYM];
    uint16_t syms[N];
    for (int i = 0; i < NSYM; i++)
        freq[i] = (uint32_t)(1000 * pow(0.75, i)) + 1;
    mw_huff_lengths(freq, NSYM, 14, len);
    for (int i = 0; i < N; i++)
        syms[i] = (uint16_t)(rng() % 3 ? rng() % 4 : rng() % NSYM);
    mw_huff_encoder enc;
    mw_huff_encoder_init(&enc, len, NSYM);
    mw_huff_decoder_init(&dec, len, NSYM);
    mw_bitwriter w;
    mw_bitwriter_init(&w);
    for (int i = 0; i < N; i++)
        mw_huff_put(&w, &enc, syms[i]);
    mw_bitwriter_flush(&w);
    int missed = 0;
    for (size_t n = 0; n < w.out.size; n++) {
        uint8_t *buf = exact_copy(w.out.buf, n);
        mw_bitreader r;
        mw_bitreader_init(&r, buf, n);
        for (int i = 0; i < N; i++)
            mw_huff_get(&r, &dec);
        missed += !r.error;
        free(buf);
    }
    CHECKF(missed == 0, "%d of %zu prefixes decoded without an error", missed, w.out.size);
    mw_bitwriter_free(&w);
}

int main(void)
{
    test_rc_skewed();
    test_rc_skewed_twins();
    test_rc_efficiency();
    test_rc_mixed();
    test_rc_uint_range();
    test_rc_golden();
    test_symbols_roundtrip();
    test_symmodel_arithmetic();
    test_rc_truncation();
    test_rc_garbage();
    test_rc_model();
    test_huff_known();
    test_huff_optimal();
    test_huff_fibonacci();
    test_huff_round_trip();
    test_huff_single_and_incomplete();
    test_huff_reject();
    test_huff_tables();
    test_huff_hostile();
    bench_rc();
    return check_done();
}
