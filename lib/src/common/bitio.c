/*
 * Byte and bit readers and writers.
 *
 * Writers grow their buffer and turn an allocation failure into a sticky
 * error flag: later writes are dropped, nothing crashes, and the caller checks
 * the flag once at the end. Readers never touch a byte outside [p, end): past
 * the end they return zeros and set their own sticky flag.
 */
#include "common/bitio.h"

#include <stdlib.h>
#include <string.h>

/* ---- growable byte writer ---- */

void mw_bytes_init(mw_bytes *w)
{
    w->buf = NULL;
    w->size = w->cap = 0;
    w->error = 0;
}

void mw_bytes_free(mw_bytes *w)
{
    free(w->buf);
    mw_bytes_init(w);
}

/* Makes room for n more bytes; 0 on success, -1 (and the flag) otherwise. */
static int bytes_reserve(mw_bytes *w, size_t n)
{
    if (w->error)
        return -1;
    if (n <= w->cap - w->size)
        return 0;
    if (n > SIZE_MAX - w->size) {
        w->error = 1;
        return -1;
    }
    size_t need = w->size + n;
    size_t cap = w->cap ? w->cap : 64;
    while (cap < need)
        cap = cap > SIZE_MAX / 2 ? need : cap * 2;
    uint8_t *buf = realloc(w->buf, cap);
    if (!buf) {
        w->error = 1;
        return -1;
    }
    w->buf = buf;
    w->cap = cap;
    return 0;
}

void mw_bytes_put(mw_bytes *w, const void *data, size_t n)
{
    if (n == 0 || bytes_reserve(w, n))
        return;
    memcpy(w->buf + w->size, data, n);
    w->size += n;
}

void mw_bytes_u8(mw_bytes *w, uint8_t v)
{
    if (w->size < w->cap && !w->error) {
        w->buf[w->size++] = v;
        return;
    }
    mw_bytes_put(w, &v, 1);
}

void mw_bytes_u32le(mw_bytes *w, uint32_t v)
{
    uint8_t b[4] = { (uint8_t)v, (uint8_t)(v >> 8), (uint8_t)(v >> 16), (uint8_t)(v >> 24) };
    mw_bytes_put(w, b, 4);
}

void mw_bytes_f32le(mw_bytes *w, float v)
{
    uint32_t u;
    memcpy(&u, &v, 4);
    mw_bytes_u32le(w, u);
}

void mw_bytes_f64le(mw_bytes *w, double v)
{
    uint64_t u;
    memcpy(&u, &v, 8);
    mw_bytes_u32le(w, (uint32_t)u);
    mw_bytes_u32le(w, (uint32_t)(u >> 32));
}

void mw_bytes_varint(mw_bytes *w, uint64_t v)
{
    uint8_t b[10];
    size_t n = 0;
    while (v >= 0x80) {
        b[n++] = (uint8_t)(v | 0x80);
        v >>= 7;
    }
    b[n++] = (uint8_t)v;
    mw_bytes_put(w, b, n);
}

/* ---- byte reader ---- */

/* NULL data with size 0 is an empty reader; pointing it at a real byte keeps
 * the pointer arithmetic defined. */
static const uint8_t no_data[1];

void mw_reader_init(mw_reader *r, const uint8_t *data, size_t size)
{
    if (!data) {
        data = no_data;
        size = 0;
    }
    r->p = data;
    r->end = data + size;
    r->error = 0;
}

/* Marks a read past the end: the flag, and nothing left to read. */
static void reader_overrun(mw_reader *r)
{
    r->error = 1;
    r->p = r->end;
}

uint8_t mw_read_u8(mw_reader *r)
{
    if (r->p < r->end)
        return *r->p++;
    reader_overrun(r);
    return 0;
}

uint32_t mw_read_u32le(mw_reader *r)
{
    if (mw_reader_left(r) < 4) {
        reader_overrun(r);
        return 0;
    }
    const uint8_t *p = r->p;
    r->p += 4;
    return (uint32_t)p[0] | (uint32_t)p[1] << 8 | (uint32_t)p[2] << 16 | (uint32_t)p[3] << 24;
}

float mw_read_f32le(mw_reader *r)
{
    uint32_t u = mw_read_u32le(r);
    float v;
    memcpy(&v, &u, 4);
    return v;
}

double mw_read_f64le(mw_reader *r)
{
    if (mw_reader_left(r) < 8) {
        reader_overrun(r);
        return 0.0;
    }
    uint64_t lo = mw_read_u32le(r);
    uint64_t u = lo | (uint64_t)mw_read_u32le(r) << 32;
    double v;
    memcpy(&v, &u, 8);
    return v;
}

/* Overlong encodings (redundant 0x80 bytes) are accepted; a tenth byte may
 * only carry bit 63, and nothing may follow it. */
uint64_t mw_read_varint(mw_reader *r)
{
    uint64_t v = 0;
    for (int i = 0; i < 10; i++) {
        if (r->p >= r->end) {
            reader_overrun(r);
            return 0;
        }
        uint8_t b = *r->p++;
        if (i == 9 && b > 1) {
            r->error = 1;
            return 0;
        }
        v |= (uint64_t)(b & 0x7f) << (7 * i);
        if (!(b & 0x80))
            return v;
    }
    return 0; /* not reached: the tenth byte either ends the varint or fails */
}

const uint8_t *mw_read_bytes(mw_reader *r, size_t n)
{
    if (n > mw_reader_left(r)) {
        reader_overrun(r);
        return NULL;
    }
    const uint8_t *p = r->p;
    r->p += n;
    return p;
}

/* ---- MSB-first bit writer ---- */

/* acc holds nacc < 8 pending bits in its low end between calls. */
void mw_bitwriter_init(mw_bitwriter *w)
{
    mw_bytes_init(&w->out);
    w->acc = 0;
    w->nacc = 0;
}

void mw_bitwriter_put(mw_bitwriter *w, uint32_t value, int nbits)
{
    if (nbits <= 0)
        return;
    if (nbits > 32)
        nbits = 32;
    w->acc = w->acc << nbits | (value & (uint32_t)(0xffffffffu >> (32 - nbits)));
    w->nacc += nbits;
    if (w->nacc < 8)
        return;
    uint8_t b[5];
    int n = 0;
    while (w->nacc >= 8) {
        w->nacc -= 8;
        b[n++] = (uint8_t)(w->acc >> w->nacc);
    }
    w->acc &= (1u << w->nacc) - 1;
    mw_bytes_put(&w->out, b, (size_t)n);
}

void mw_bitwriter_flush(mw_bitwriter *w)
{
    if (w->nacc > 0)
        mw_bitwriter_put(w, 0, 8 - w->nacc);
}

void mw_bitwriter_free(mw_bitwriter *w)
{
    mw_bytes_free(&w->out);
    w->acc = 0;
    w->nacc = 0;
}

/* ---- MSB-first bit reader ----
 *
 * acc holds the next bits of the stream left-aligned: bit 63 is the next one.
 * nacc of them are valid; the bits below are either later stream bits (a bulk
 * refill loads whole words) or zeros, never garbage, so peeking past nacc at
 * the end of the data yields zeros. */

void mw_bitreader_init(mw_bitreader *r, const uint8_t *data, size_t size)
{
    if (!data) {
        data = no_data;
        size = 0;
    }
    r->p = data;
    r->end = data + size;
    r->acc = 0;
    r->nacc = 0;
    r->error = 0;
}

/* Tops acc up to at least 57 valid bits, or to all that is left. */
static void bitreader_refill(mw_bitreader *r)
{
    if (r->end - r->p >= 8) {
        const uint8_t *p = r->p;
        uint64_t v = (uint64_t)p[0] << 56 | (uint64_t)p[1] << 48 | (uint64_t)p[2] << 40 |
                     (uint64_t)p[3] << 32 | (uint64_t)p[4] << 24 | (uint64_t)p[5] << 16 |
                     (uint64_t)p[6] << 8 | (uint64_t)p[7];
        /* the bits of v that land below nacc are the same stream bits acc
         * may already hold there, so OR-ing them in is harmless */
        r->acc |= v >> r->nacc;
        int bytes = (63 - r->nacc) >> 3;
        r->p += bytes;
        r->nacc += bytes * 8;
        return;
    }
    while (r->nacc <= 56 && r->p < r->end) {
        r->acc |= (uint64_t)*r->p++ << (56 - r->nacc);
        r->nacc += 8;
    }
}

uint32_t mw_bitreader_peek(mw_bitreader *r, int nbits)
{
    if (nbits <= 0)
        return 0;
    if (nbits > 32)
        nbits = 32;
    if (r->nacc < nbits)
        bitreader_refill(r);
    return (uint32_t)(r->acc >> (64 - nbits));
}

void mw_bitreader_skip(mw_bitreader *r, int nbits)
{
    if (nbits <= 0)
        return;
    if (nbits > 32)
        nbits = 32;
    if (r->nacc < nbits) {
        bitreader_refill(r);
        if (r->nacc < nbits) { /* only zeros are left, and they are not data */
            r->error = 1;
            r->acc = 0;
            r->nacc = 0;
            return;
        }
    }
    r->acc <<= nbits;
    r->nacc -= nbits;
}

uint32_t mw_bitreader_get(mw_bitreader *r, int nbits)
{
    uint32_t v = mw_bitreader_peek(r, nbits);
    mw_bitreader_skip(r, nbits);
    return v;
}
