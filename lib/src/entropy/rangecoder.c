/*
 * Adaptive binary range coder, in the style of LZMA's.
 *
 * Coder. The encoder keeps a 64-bit low (33 bits used: bit 32 is a pending
 * carry) and a 32-bit range, renormalised a byte at a time whenever range
 * drops below 2^24. A byte leaves low only once no carry can reach it: the
 * last byte that might still change is held in cache, followed by
 * cache_size - 1 bytes of 0xFF that a carry would turn into 0x00. LZMA starts
 * with a dummy 0x00 byte pending; we start with nothing pending, so streams
 * do not begin with a byte that is always zero. The flush writes the four
 * bytes of low, so the decoder, which loads four bytes up front and one per
 * renormalisation, reads exactly the bytes written: a valid stream never
 * reads past its end, and reading past the end means the data is short.
 *
 * Decision: with p the 16-bit probability of a 0, bound = (range >> 16) * p;
 * a 0 keeps [low, low + bound), a 1 keeps the rest. p lies in [1, 65535], so
 * both parts are at least range >> 16 >= 256 wide: at most two
 * renormalisation steps follow.
 *
 * Model. Two estimates of P(0), one adapting at rate 2^-FAST_SHIFT and one at
 * 2^-SLOW_SHIFT; the coding probability is their average, forced odd so that
 * it is never 0 (nor 65536). A fresh model first adapts at rate about
 * 1/(n + 2) after n decisions (a running average, which learns a stationary
 * source about as quickly as counting would), then settles at the two fixed
 * rates. The fixed rates are a trade: on a stationary source the excess over
 * the entropy is roughly 0.72 * (2^-FAST / 8 + 2^-SLOW / 2) bits a decision,
 * whatever p, while slower rates follow a changing source less quickly.
 * Measured on 100k bits (40 seeds, flush included), excess over entropy:
 *
 *   shifts   p(1) = 0.5   0.01    0.001   p(1) jumping 0.01 <-> 0.2 every 2000
 *   4, 7     0.95%        9.8%    19%     3.3%
 *   6, 9     0.25%        3.0%    9.0%    5.2%
 *   7, 9     0.18%        2.1%    9.5%    6.2%
 *
 * 7 and 9 keep a stationary p(1) = 0.01 within 3% of its entropy. Slow steps
 * at rate 2^-9 are finer than 16 bits can hold (they stall and bias the
 * estimate of rare events), so slow carries eight more bits in slow_frac.
 *
 * Changing any of this changes the bitstream.
 */
#include "entropy/rangecoder.h"

#include <stdlib.h>
#include <string.h>

#define RC_TOP MW_RC_TOP
#define PROB_BITS MW_RC_PROB_BITS
#define FAST_SHIFT MW_RC_FAST_SHIFT
#define SLOW_SHIFT MW_RC_SLOW_SHIFT

/* Adaptation shifts by count: low nibble fast, high nibble slow. Count n
 * (before the update) uses floor(log2(n + 2)), capped at the fixed rates;
 * count saturates at 255, where slow takes its final rate. */
#define R2(x) x, x
#define R4(x) R2(x), R2(x)
#define R8(x) R4(x), R4(x)
#define R16(x) R8(x), R8(x)
#define R32(x) R16(x), R16(x)
#define R64(x) R32(x), R32(x)
#define R128(x) R64(x), R64(x)
#define RATE(l) (((l) < FAST_SHIFT ? (l) : FAST_SHIFT) | ((l) < SLOW_SHIFT ? (l) : SLOW_SHIFT) << 4)
const uint8_t mw_rc_rate_shift[256] = {
    R2(RATE(1)), R4(RATE(2)), R8(RATE(3)), R16(RATE(4)), R32(RATE(5)), R64(RATE(6)),
    R128(RATE(7)), RATE(8), RATE(15),
};

/* -log2((32768 + 256 i + 128) / 65536) in 1/256 bit: the cost of a
 * probability whose top bit is set, by its next seven bits. */
const uint8_t mw_rc_cost_table[128] = {
    255, 252, 249, 246, 243, 240, 238, 235, 232, 230, 227, 224, 222, 219, 216, 214,
    211, 209, 206, 204, 201, 199, 196, 194, 191, 189, 187, 184, 182, 179, 177, 175,
    172, 170, 168, 166, 163, 161, 159, 157, 154, 152, 150, 148, 146, 144, 142, 139,
    137, 135, 133, 131, 129, 127, 125, 123, 121, 119, 117, 115, 113, 111, 109, 107,
    105, 103, 101, 100,  98,  96,  94,  92,  90,  88,  87,  85,  83,  81,  79,  78,
     76,  74,  72,  71,  69,  67,  65,  64,  62,  60,  58,  57,  55,  53,  52,  50,
     48,  47,  45,  44,  42,  40,  39,  37,  36,  34,  32,  31,  29,  28,  26,  25,
     23,  22,  20,  18,  17,  15,  14,  12,  11,   9,   8,   7,   5,   4,   2,   1,
};

/* ---- probability models (their arithmetic is inline, in rangecoder.h) ---- */

/* The 16-symbol model's rate by count n: 2^-2 for n < 4, then one step
 * slower at 4, 12, 28, 60 and 124 (about 1 / (n + 4) while it learns), to
 * 2^-7. Measured against the binary decisions of format version 3 on the
 * meshes of ../shared/data and the cloth at three errors (from flat starts),
 * settling at 2^-8 instead cost up to 1.3% more on the cloth and saved up
 * to 0.5% on the meshes. */
#define S4(x) x, x, x, x
#define S8(x) S4(x), S4(x)
#define S16(x) S8(x), S8(x)
#define S32(x) S16(x), S16(x)
#define S64(x) S32(x), S32(x)
const uint8_t mw_sym_rate[256] = {
    S4(2), S8(3), S16(4), S32(5), S64(6), S64(7), S32(7), S16(7), S8(7), S8(7), S4(7),
};

void mw_symmodel_init_as(mw_symmodel *m, const uint16_t cum[MW_SYM_N], uint8_t count)
{
    memcpy(m->cum, cum, MW_SYM_N * sizeof(*cum));
    m->cum[MW_SYM_N] = 1u << MW_SYM_BITS;
    m->count = count;
}

void mw_bitmodel_init(mw_bitmodel *m)
{
    m->fast = 1u << (PROB_BITS - 1);
    m->slow = 1u << (PROB_BITS - 1);
    m->p0 = (1u << (PROB_BITS - 1)) | 1;
    m->slow_frac = 0;
    m->count = 0;
}

void mw_uintmodel_init(mw_uintmodel *m)
{
    for (int i = 0; i <= MW_UINT_MAX_BITS; i++) {
        mw_bitmodel_init(&m->length[i]);
        for (int j = 0; j < 1 << MW_UINT_CTX_MANTISSA; j++)
            mw_bitmodel_init(&m->mantissa[i][j]);
    }
}



/* What mw_rc_encode_uint would cost for value, bypassed bits included. */
uint32_t mw_uintmodel_cost(const mw_uintmodel *m, uint32_t value)
{
    int k = 0;
    while (k < 32 && value >> k)
        k++;
    uint32_t cost = 0;
    for (int i = 0; i < k; i++)
        cost += mw_bitmodel_cost(&m->length[i], 1);
    if (k < MW_UINT_MAX_BITS)
        cost += mw_bitmodel_cost(&m->length[k], 0);
    int rest = k - 1;
    unsigned node = 1;
    for (int i = 0; i < MW_UINT_CTX_MANTISSA && rest > 0; i++) {
        int bit = (value >> --rest) & 1;
        cost += mw_bitmodel_cost(&m->mantissa[k][node], bit);
        node = node * 2 + (unsigned)bit;
    }
    return cost + (rest > 0 ? 256u * (uint32_t)rest : 0);
}

void mw_uintmodel_learn(mw_uintmodel *m, uint32_t value)
{
    int k = 0;
    while (k < 32 && value >> k)
        k++;
    for (int i = 0; i < k; i++)
        mw_bitmodel_learn(&m->length[i], 1);
    if (k < MW_UINT_MAX_BITS)
        mw_bitmodel_learn(&m->length[k], 0);
    int rest = k - 1;
    unsigned node = 1;
    for (int i = 0; i < MW_UINT_CTX_MANTISSA && rest > 0; i++) {
        int bit = (value >> --rest) & 1;
        mw_bitmodel_learn(&m->mantissa[k][node], bit);
        node = node * 2 + (unsigned)bit;
    }
}

/* ---- encoder ---- */

void mw_rc_enc_init(mw_rc_enc *e)
{
    e->buf = NULL;
    e->size = e->cap = 0;
    e->low = 0;
    e->range = 0xFFFFFFFFu;
    e->cache = 0;
    e->cache_size = 0;
    e->error = 0;
}

void mw_rc_enc_free(mw_rc_enc *e)
{
    free(e->buf);
    mw_rc_enc_init(e);
}

static void enc_grow_put(mw_rc_enc *e, uint8_t b)
{
    if (e->error)
        return;
    size_t cap = e->cap ? e->cap * 2 : 256;
    if (cap < e->cap) {
        e->error = 1;
        return;
    }
    uint8_t *buf = realloc(e->buf, cap);
    if (!buf) {
        e->error = 1;
        return;
    }
    e->buf = buf;
    e->cap = cap;
    e->buf[e->size++] = b;
}

static inline void enc_put(mw_rc_enc *e, uint8_t b)
{
    if (e->size < e->cap)
        e->buf[e->size++] = b;
    else
        enc_grow_put(e, b);
}

void mw_rc_enc_shift_low(mw_rc_enc *e)
{
    if ((uint32_t)e->low < 0xFF000000u || (e->low >> 32) != 0) {
        uint8_t carry = (uint8_t)(e->low >> 32);
        if (e->cache_size) {
            enc_put(e, (uint8_t)(e->cache + carry));
            while (--e->cache_size)
                enc_put(e, (uint8_t)(0xFF + carry));
        }
        e->cache = (uint8_t)(e->low >> 24);
    } else if (e->cache_size == 0) {
        /* the first byte is 0xFF: it is the one a carry could still reach */
        e->cache = 0xFF;
    }
    e->cache_size++;
    e->low = (e->low & 0x00FFFFFFu) << 8;
}


/* Up to 16 equiprobable bits: range >= 2^24, so range >> 16 >= 256 is left. */
static void enc_bypass16(mw_rc_enc *e, uint32_t value, int nbits)
{
    e->range >>= nbits;
    e->low += (uint64_t)(value & ((1u << nbits) - 1)) * e->range;
    mw_rc_enc_normalize(e);
}

void mw_rc_encode_bypass(mw_rc_enc *e, uint32_t value, int nbits)
{
    if (nbits > 32)
        nbits = 32;
    while (nbits > 16) {
        nbits -= 16;
        enc_bypass16(e, value >> nbits, 16);
    }
    if (nbits > 0)
        enc_bypass16(e, value, nbits);
}

/* k = bit length of v (0 for v = 0): k ones and, below 32, a zero, each with
 * the model of its position; then the k - 1 bits of v below its leading one,
 * the first MW_UINT_CTX_MANTISSA of them as a binary tree of models for this
 * k, the rest bypassed. */
void mw_rc_encode_uint(mw_rc_enc *e, mw_uintmodel *m, uint32_t value)
{
    int k = 0;
    while (k < 32 && value >> k)
        k++;
    for (int i = 0; i < k; i++)
        mw_rc_encode_bit(e, &m->length[i], 1);
    if (k < MW_UINT_MAX_BITS)
        mw_rc_encode_bit(e, &m->length[k], 0);
    int rest = k - 1;
    unsigned node = 1;
    for (int i = 0; i < MW_UINT_CTX_MANTISSA && rest > 0; i++) {
        int bit = (value >> --rest) & 1;
        mw_rc_encode_bit(e, &m->mantissa[k][node], bit);
        node = node * 2 + (unsigned)bit;
    }
    if (rest > 0)
        mw_rc_encode_bypass(e, value & ((1u << rest) - 1), rest);
}

int mw_rc_enc_finish(mw_rc_enc *e)
{
    for (int i = 0; i < 5; i++)
        mw_rc_enc_shift_low(e);
    return e->error ? -1 : 0;
}

/* ---- decoder ---- */

void mw_rc_dec_init(mw_rc_dec *d, const uint8_t *buf, size_t size)
{
    static const uint8_t no_data[1];
    if (!buf) {
        buf = no_data;
        size = 0;
    }
    d->buf = buf;
    d->end = buf + size;
    d->range = 0xFFFFFFFFu;
    d->code = 0;
    d->error = 0;
    for (int i = 0; i < 4; i++)
        d->code = d->code << 8 | mw_rc_dec_byte(d);
}
