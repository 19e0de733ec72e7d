/*
 * Byte and bit readers and writers: exact layouts, round trips with fixed
 * seeds, and what the readers do at and past the end of their data.
 */
#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "common/bitio.h"
#include "check.h"

static uint64_t rng_state;

static uint64_t rng(void) /* splitmix64 */
{
    uint64_t z = (rng_state += 0x9E3779B97F4A7C15u);
    z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9u;
    z = (z ^ (z >> 27)) * 0x94D049BB133111EBu;
    return z ^ (z >> 31);
}

static int bytes_equal(const mw_bytes *w, const uint8_t *want, size_t n)
{
    return !w->error && w->size == n && memcmp(w->buf, want, n) == 0;
}

static void test_byte_layout(void)
{
    mw_bytes w;
    mw_bytes_init(&w);
    mw_bytes_u8(&w, 0xAB);
    mw_bytes_u32le(&w, 0x12345678u);
    mw_bytes_f32le(&w, 1.0f);
    mw_bytes_f64le(&w, -2.0);
    mw_bytes_put(&w, "xy", 2);
    mw_bytes_put(&w, NULL, 0);
    static const uint8_t want[] = { 0xAB, 0x78, 0x56, 0x34, 0x12, 0x00, 0x00, 0x80, 0x3F,
                                    0, 0, 0, 0, 0, 0, 0x00, 0xC0, 'x', 'y' };
    CHECK(bytes_equal(&w, want, sizeof want));
    mw_bytes_free(&w);
    CHECK(w.buf == NULL && w.size == 0 && w.cap == 0);
    mw_bytes_free(&w); /* twice is fine */

    /* LEB128, as the format specifies it */
    static const struct {
        uint64_t v;
        uint8_t n, b[10];
    } vs[] = {
        { 0, 1, { 0x00 } },
        { 1, 1, { 0x01 } },
        { 127, 1, { 0x7F } },
        { 128, 2, { 0x80, 0x01 } },
        { 300, 2, { 0xAC, 0x02 } },
        { 16383, 2, { 0xFF, 0x7F } },
        { 16384, 3, { 0x80, 0x80, 0x01 } },
        { 0xFFFFFFFFu, 5, { 0xFF, 0xFF, 0xFF, 0xFF, 0x0F } },
        { UINT64_C(1) << 63, 10, { 0x80, 0x80, 0x80, 0x80, 0x80, 0x80, 0x80, 0x80, 0x80, 0x01 } },
        { UINT64_MAX, 10, { 0xFF, 0xFF, 0xFF, 0xFF, 0xFF, 0xFF, 0xFF, 0xFF, 0xFF, 0x01 } },
    };
    for (size_t i = 0; i < sizeof vs / sizeof vs[0]; i++) {
        mw_bytes_init(&w);
        mw_bytes_varint(&w, vs[i].v);
        CHECKF(bytes_equal(&w, vs[i].b, vs[i].n), "varint %llu", (unsigned long long)vs[i].v);
        mw_reader r;
        mw_reader_init(&r, w.buf, w.size);
        CHECK(mw_read_varint(&r) == vs[i].v && !r.error && mw_reader_left(&r) == 0);
        mw_bytes_free(&w);
    }
}

static void test_byte_round_trip(void)
{
    static const uint64_t edges[] = { 0, 1, 0x7F, 0x80, 0x3FFF, 0x4000, 0x1FFFFF, 0x200000,
                                      0xFFFFFFFFu, UINT64_C(0x100000000),
                                      UINT64_C(0x7FFFFFFFFFFFFFFF), UINT64_C(1) << 63,
                                      UINT64_MAX - 1, UINT64_MAX };
    static const uint32_t fbits[] = { 0x00000000u, 0x80000000u, 0x00000001u, 0x007FFFFFu,
                                      0x7F800000u, 0xFF800000u, 0x7FC00001u, 0x3F800000u };
    static const uint64_t dbits[] = { 0, UINT64_C(0x8000000000000000), 1,
                                      UINT64_C(0x7FF0000000000000), UINT64_C(0x7FF8000000000001),
                                      UINT64_C(0x3FF0000000000000), UINT64_C(0x000FFFFFFFFFFFFF) };
    enum { N = 20000 };
    uint64_t *v = malloc(N * sizeof *v);
    uint8_t *kind = malloc(N);
    CHECK(v && kind);
    if (!v || !kind)
        goto out;
    rng_state = 1;
    for (int i = 0; i < N; i++) {
        kind[i] = (uint8_t)(rng() % 5);
        uint64_t x = rng();
        switch (kind[i]) {
        case 0: v[i] = i < 14 ? edges[i] : x >> (rng() % 64); break; /* varint */
        case 1: v[i] = (uint32_t)x; break;                           /* u32 */
        case 2: v[i] = i < 64 ? fbits[i % 8] : (uint32_t)x; break;   /* f32 bits */
        case 3: v[i] = i < 64 ? dbits[i % 7] : x; break;             /* f64 bits */
        default: v[i] = (uint8_t)x; break;                           /* u8 */
        }
    }
    mw_bytes w;
    mw_bytes_init(&w);
    for (int i = 0; i < N; i++) {
        float f;
        double d;
        uint32_t u = (uint32_t)v[i];
        switch (kind[i]) {
        case 0: mw_bytes_varint(&w, v[i]); break;
        case 1: mw_bytes_u32le(&w, u); break;
        case 2: memcpy(&f, &u, 4); mw_bytes_f32le(&w, f); break;
        case 3: memcpy(&d, &v[i], 8); mw_bytes_f64le(&w, d); break;
        default: mw_bytes_u8(&w, (uint8_t)u); break;
        }
    }
    CHECK(!w.error);
    mw_reader r;
    mw_reader_init(&r, w.buf, w.size);
    int bad = 0;
    for (int i = 0; i < N; i++) {
        uint64_t got = 0;
        float f;
        double d;
        uint32_t u;
        switch (kind[i]) {
        case 0: got = mw_read_varint(&r); break;
        case 1: got = mw_read_u32le(&r); break;
        case 2: f = mw_read_f32le(&r); memcpy(&u, &f, 4); got = u; break;
        case 3: d = mw_read_f64le(&r); memcpy(&got, &d, 8); break;
        default: got = mw_read_u8(&r); break;
        }
        bad += got != v[i];
    }
    CHECKF(bad == 0, "%d of %d values differ", bad, N);
    CHECK(!r.error && mw_reader_left(&r) == 0);
    mw_bytes_free(&w);
out:
    free(v);
    free(kind);
}

static void test_varint_malformed(void)
{
    mw_reader r;
    /* a tenth byte above 1 overflows 64 bits */
    static const uint8_t over[10] = { 0xFF, 0xFF, 0xFF, 0xFF, 0xFF, 0xFF, 0xFF, 0xFF, 0xFF, 0x02 };
    mw_reader_init(&r, over, sizeof over);
    CHECK(mw_read_varint(&r) == 0 && r.error);
    /* eleven bytes */
    static const uint8_t longer[11] = { 0x80, 0x80, 0x80, 0x80, 0x80, 0x80, 0x80, 0x80, 0x80, 0x80, 0x00 };
    mw_reader_init(&r, longer, sizeof longer);
    CHECK(mw_read_varint(&r) == 0 && r.error);
    /* cut short */
    static const uint8_t cut[2] = { 0x80, 0x80 };
    mw_reader_init(&r, cut, sizeof cut);
    CHECK(mw_read_varint(&r) == 0 && r.error);
    /* the error stays */
    static const uint8_t fine[2] = { 0x05, 0x06 };
    mw_reader_init(&r, fine, sizeof fine);
    r.error = 1;
    CHECK(mw_read_varint(&r) == 5 && r.error);
    /* an overlong but in-range encoding is accepted */
    static const uint8_t overlong[3] = { 0x81, 0x80, 0x00 };
    mw_reader_init(&r, overlong, sizeof overlong);
    CHECK(mw_read_varint(&r) == 1 && !r.error && mw_reader_left(&r) == 0);
    /* every prefix of a long varint fails cleanly; exact-size copies let ASan
     * see a read past the end */
    for (size_t n = 0; n < 10; n++) {
        uint8_t *b = malloc(n ? n : 1);
        memset(b, 0xFF, n);
        mw_reader_init(&r, b, n);
        CHECKF(mw_read_varint(&r) == 0 && r.error, "prefix %zu", n);
        free(b);
    }
}

static void test_reader_end(void)
{
    static const uint8_t d[6] = { 1, 2, 3, 4, 5, 6 };
    mw_reader r;
    mw_reader_init(&r, d, 3);
    CHECK(mw_read_u32le(&r) == 0 && r.error && mw_reader_left(&r) == 0);
    CHECK(mw_read_u8(&r) == 0 && r.error);

    mw_reader_init(&r, d, 6);
    CHECK(mw_read_u32le(&r) == 0x04030201u && !r.error);
    CHECK(mw_read_f64le(&r) == 0.0 && r.error);

    mw_reader_init(&r, d, 6);
    const uint8_t *p = mw_read_bytes(&r, 4);
    CHECK(p == d && mw_reader_left(&r) == 2 && !r.error);
    CHECK(mw_read_bytes(&r, 0) != NULL && !r.error);
    CHECK(mw_read_bytes(&r, 3) == NULL && r.error && mw_reader_left(&r) == 0);
    CHECK(mw_read_bytes(&r, SIZE_MAX) == NULL);

    mw_reader_init(&r, NULL, 0);
    CHECK(mw_reader_left(&r) == 0 && mw_read_bytes(&r, 0) != NULL && !r.error);
    CHECK(mw_read_u8(&r) == 0 && r.error);
    mw_reader_init(&r, NULL, 0);
    CHECK(mw_read_f32le(&r) == 0.0f && r.error);
}

static void test_writer_failure(void)
{
    mw_bytes w;
    mw_bytes_init(&w);
    mw_bytes_u8(&w, 1);
    /* a size that cannot be allocated sets the sticky flag, and later
     * writes change nothing */
    mw_bytes_put(&w, "", SIZE_MAX);
    CHECK(w.error && w.size == 1);
    mw_bytes_u32le(&w, 7);
    mw_bytes_varint(&w, 300);
    for (int i = 0; i < 1000; i++)
        mw_bytes_u8(&w, 2);
    CHECK(w.error && w.size == 1 && w.buf[0] == 1);
    mw_bytes_free(&w);
    CHECK(!w.error);

    /* growth keeps the bytes */
    mw_bytes_init(&w);
    for (int i = 0; i < 100000; i++)
        mw_bytes_u8(&w, (uint8_t)(i * 7));
    int bad = 0;
    for (int i = 0; i < 100000; i++)
        bad += w.buf[i] != (uint8_t)(i * 7);
    CHECK(!w.error && w.size == 100000 && bad == 0);
    mw_bytes_free(&w);
}

static void test_bit_layout(void)
{
    mw_bitwriter w;
    mw_bitwriter_init(&w);
    mw_bitwriter_put(&w, 1, 1);
    mw_bitwriter_put(&w, 0, 1);
    mw_bitwriter_put(&w, 5, 3);
    mw_bitwriter_put(&w, 0xFFFFFFF0u, 2); /* only the low bits count */
    mw_bitwriter_put(&w, 0, 0);
    mw_bitwriter_put(&w, 0x89ABCDEFu, 32);
    mw_bitwriter_flush(&w);
    mw_bitwriter_flush(&w); /* nothing pending: no byte */
    /* 1 0 101 00 | 1000 1001 1010 1011 1100 1101 1110 1111 | pad */
    static const uint8_t want[] = { 0xA9, 0x13, 0x57, 0x9B, 0xDE };
    CHECK(bytes_equal(&w.out, want, sizeof want));
    mw_bitwriter_free(&w);
}

static void test_bit_round_trip(void)
{
    enum { N = 200000 };
    uint32_t *v = malloc(N * sizeof *v);
    uint8_t *nb = malloc(N);
    CHECK(v && nb);
    if (!v || !nb)
        goto out;
    rng_state = 2;
    for (int i = 0; i < N; i++) {
        nb[i] = (uint8_t)(i < 64 ? (uint64_t)i % 32 + 1 : rng() % 32 + 1);
        v[i] = (uint32_t)rng() & (uint32_t)(0xFFFFFFFFu >> (32 - nb[i]));
    }
    mw_bitwriter w;
    mw_bitwriter_init(&w);
    uint64_t total = 0;
    for (int i = 0; i < N; i++) {
        mw_bitwriter_put(&w, v[i], nb[i]);
        total += nb[i];
    }
    mw_bitwriter_flush(&w);
    CHECK(!w.out.error && w.out.size == (total + 7) / 8);

    /* an exact-size copy, so that ASan sees any read past the end */
    uint8_t *buf = malloc(w.out.size);
    memcpy(buf, w.out.buf, w.out.size);
    mw_bitreader r;
    mw_bitreader_init(&r, buf, w.out.size);
    int bad = 0;
    for (int i = 0; i < N; i++) {
        /* mix peek + skip with get */
        if (i % 3 == 0 && nb[i] <= 24) {
            bad += mw_bitreader_peek(&r, nb[i]) != v[i];
            mw_bitreader_skip(&r, nb[i]);
        } else {
            bad += mw_bitreader_get(&r, nb[i]) != v[i];
        }
    }
    CHECKF(bad == 0, "%d of %d values differ", bad, N);
    CHECK(!r.error);
    /* the padding reads as zeros, and the flag is set only past it */
    int pad = (int)((8 - total % 8) % 8);
    CHECK(mw_bitreader_get(&r, pad) == 0 && !r.error);
    CHECK(mw_bitreader_peek(&r, 24) == 0 && !r.error);
    CHECK(mw_bitreader_get(&r, 1) == 0 && r.error);
    free(buf);
    mw_bitwriter_free(&w);
out:
    free(v);
    free(nb);
}

static void test_bit_end(void)
{
    static const uint8_t d[3] = { 0xFF, 0x00, 0xA5 };
    mw_bitreader r;
    mw_bitreader_init(&r, d, 3);
    /* peek looks past the end without an error: zeros */
    CHECK(mw_bitreader_peek(&r, 24) == 0xFF00A5u && !r.error);
    mw_bitreader_skip(&r, 20);
    CHECK(mw_bitreader_peek(&r, 8) == 0x50 && !r.error);
    CHECK(mw_bitreader_get(&r, 4) == 0x5 && !r.error);
    CHECK(mw_bitreader_get(&r, 1) == 0 && r.error);
    CHECK(mw_bitreader_get(&r, 32) == 0 && r.error);

    /* asking for more than is left returns what is there, zero-filled */
    mw_bitreader_init(&r, d, 3);
    CHECK(mw_bitreader_get(&r, 32) == 0xFF00A500u && r.error);

    /* every prefix of a stream reads its bits and then zeros */
    uint8_t src[13];
    rng_state = 3;
    for (int i = 0; i < 13; i++)
        src[i] = (uint8_t)rng();
    for (size_t n = 0; n <= 13; n++) {
        uint8_t *b = malloc(n ? n : 1);
        memcpy(b, src, n);
        mw_bitreader_init(&r, b, n);
        int bad = 0;
        for (size_t i = 0; i < 13 * 8; i += 7) {
            uint32_t got = mw_bitreader_get(&r, 7);
            uint32_t want = 0;
            for (size_t k = i; k < i + 7; k++)
                want = want << 1 | (k < n * 8 ? (src[k / 8] >> (7 - k % 8)) & 1u : 0u);
            bad += got != want;
            bad += (i + 7 > n * 8) != (r.error != 0);
        }
        CHECKF(bad == 0, "prefix %zu", n);
        free(b);
    }
    mw_bitreader_init(&r, NULL, 0);
    CHECK(mw_bitreader_peek(&r, 10) == 0 && !r.error);
    CHECK(mw_bitreader_get(&r, 0) == 0 && !r.error);
    mw_bitreader_skip(&r, 1);
    CHECK(r.error);
}

int main(void)
{
    test_byte_layout();
    test_byte_round_trip();
    test_varint_malformed();
    test_reader_end();
    test_writer_failure();
    test_bit_layout();
    test_bit_round_trip();
    test_bit_end();
    return check_done();
}
