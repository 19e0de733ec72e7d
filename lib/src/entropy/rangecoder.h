/*
 * An adaptive binary range coder (the default profile's entropy coder).
 *
 * Each binary decision is coded with a probability model that adapts as it
 * goes, so a decision that is nearly always 0 (a zero coefficient) costs a
 * small fraction of a bit. The decoder never reads outside its buffer:
 * reading past the end yields zeros and sets a sticky error flag, which the
 * caller checks once per packet.
 */
#ifndef MW_RANGECODER_H
#define MW_RANGECODER_H

#include <stddef.h>
#include <stdint.h>

/* Probability that the next bit is 0, adapted at two rates and averaged.
 * slow_frac and count are internal: eight more bits of slow (its steps are
 * too fine for 16), and the decisions seen so far (saturating), which let a
 * fresh model learn at rate 1/n before settling on its two fixed rates. */
typedef struct mw_bitmodel {
    uint16_t fast, slow;
    uint16_t p0;       /* ((fast + slow) >> 1) | 1, kept by mw_bitmodel_update */
    uint8_t slow_frac;
    uint8_t count;
} mw_bitmodel;

void mw_bitmodel_init(mw_bitmodel *m); /* p = 1/2 */

/* An adaptive model for unsigned integers: Elias-gamma style, the bit length
 * in unary with one adaptive model per position, then the mantissa bits, the
 * top MW_UINT_CTX_MANTISSA of them adaptive per length, the rest bypassed. */
#define MW_UINT_MAX_BITS 32
#define MW_UINT_CTX_MANTISSA 2
typedef struct mw_uintmodel {
    mw_bitmodel length[MW_UINT_MAX_BITS + 1];
    mw_bitmodel mantissa[MW_UINT_MAX_BITS + 1][1 << MW_UINT_CTX_MANTISSA];
} mw_uintmodel;

void mw_uintmodel_init(mw_uintmodel *m);

typedef struct mw_rc_enc {
    uint8_t *buf;      /* grows as needed; owned */
    size_t size, cap;
    uint64_t low;
    uint32_t range;
    uint8_t cache;
    uint64_t cache_size;
    int error;         /* sticky: an allocation failed */
} mw_rc_enc;

void mw_rc_enc_init(mw_rc_enc *e);
static inline void mw_rc_encode_bit(mw_rc_enc *e, mw_bitmodel *m, int bit);
void mw_rc_encode_bypass(mw_rc_enc *e, uint32_t value, int nbits); /* nbits <= 16 */
void mw_rc_encode_uint(mw_rc_enc *e, mw_uintmodel *m, uint32_t value);
/* Flushes; returns 0, or -1 if an allocation failed. The bytes are e->buf[0..size). */
int mw_rc_enc_finish(mw_rc_enc *e);
void mw_rc_enc_free(mw_rc_enc *e);

typedef struct mw_rc_dec {
    const uint8_t *buf, *end;
    uint32_t range, code;
    int error;         /* sticky: read past the end */
} mw_rc_dec;

void mw_rc_dec_init(mw_rc_dec *d, const uint8_t *buf, size_t size);
static inline int mw_rc_decode_bit(mw_rc_dec *d, mw_bitmodel *m);
static inline uint32_t mw_rc_decode_bypass(mw_rc_dec *d, int nbits);
static inline uint32_t mw_rc_decode_uint(mw_rc_dec *d, mw_uintmodel *m);

/* Estimated cost in 1/256 bit of coding bit with model m, and the update
 * coding it would make (encoder decisions that simulate the coder): inline
 * below. The same for mw_rc_encode_uint: */
static inline uint32_t mw_bitmodel_cost(const mw_bitmodel *m, int bit);
static inline void mw_bitmodel_learn(mw_bitmodel *m, int bit);
uint32_t mw_uintmodel_cost(const mw_uintmodel *m, uint32_t value);
void mw_uintmodel_learn(mw_uintmodel *m, uint32_t value);

/* ---- inline: a decision costs a few instructions, and the coefficient
 * coders make one or more per value, so these are in the header ---- */

#define MW_RC_TOP (1u << 24)
#define MW_RC_PROB_BITS 16
/* The fixed adaptation rates a model settles at (rangecoder.c). */
#define MW_RC_FAST_SHIFT 7
#define MW_RC_SLOW_SHIFT 9

#if defined(__GNUC__)
#define MW_RC_LIKELY(x) __builtin_expect(!!(x), 1)
#else
#define MW_RC_LIKELY(x) (x)
#endif

/* Adaptation shifts by count (rangecoder.c explains). */
extern const uint8_t mw_rc_rate_shift[256];

/* P(0) in [1, 65535] out of 65536, whatever the model holds. */
static inline uint32_t mw_bitmodel_p0(const mw_bitmodel *m)
{
    return (uint32_t)m->p0 | 1; /* odd already, unless the model was zeroed */
}

/* Both estimates move toward the bit seen by a fraction of the distance,
 * rounded toward the old value: they stay in [1, 65535] (slow in
 * [1, 2^24 - 1] with its fraction) once there, and even a zeroed model
 * cannot overflow. mask is all ones for a 1 and zero for a 0: the bit is as
 * unpredictable as the data, so nothing here branches on it. */
static inline void mw_bitmodel_adapt(mw_bitmodel *m, uint32_t mask, unsigned sf, unsigned ss)
{
    uint32_t f = m->fast;
    uint32_t s = (uint32_t)m->slow << 8 | m->slow_frac;
    uint32_t f0 = f + (((1u << MW_RC_PROB_BITS) - f) >> sf), f1 = f - (f >> sf);
    uint32_t s0 = s + (((1u << (MW_RC_PROB_BITS + 8)) - s) >> ss), s1 = s - (s >> ss);
    /* Both outcomes' next P(0), computed before the bit is known, so that
     * the bit only selects (and a decision reads its P(0) in one load). */
    uint32_t p0 = ((f0 + (s0 >> 8)) >> 1) | 1, p1 = ((f1 + (s1 >> 8)) >> 1) | 1;
    f = f0 ^ ((f0 ^ f1) & mask);
    s = s0 ^ ((s0 ^ s1) & mask);
    m->fast = (uint16_t)f;
    m->slow = (uint16_t)(s >> 8);
    m->slow_frac = (uint8_t)s;
    m->p0 = (uint16_t)(p0 ^ ((p0 ^ p1) & mask));
}

static inline void mw_bitmodel_update(mw_bitmodel *m, uint32_t mask)
{
    unsigned c = m->count;
    /* A settled model (most decisions): constant shifts. */
    if (MW_RC_LIKELY(c == 255)) {
        mw_bitmodel_adapt(m, mask, MW_RC_FAST_SHIFT, MW_RC_SLOW_SHIFT);
        return;
    }
    mw_bitmodel_adapt(m, mask, mw_rc_rate_shift[c] & 15, mw_rc_rate_shift[c] >> 4);
    m->count = (uint8_t)(c + 1);
}

static inline void mw_bitmodel_learn(mw_bitmodel *m, int bit)
{
    mw_bitmodel_update(m, bit ? ~0u : 0u);
}

/* -log2((32768 + 256 i + 128) / 65536) in 1/256 bit (rangecoder.c). */
extern const uint8_t mw_rc_cost_table[128];

static inline uint32_t mw_bitmodel_cost(const mw_bitmodel *m, int bit)
{
    uint32_t p = mw_bitmodel_p0(m);
    if (bit)
        p = (1u << MW_RC_PROB_BITS) - p;
    /* p in [1, 65535]: whole bits until its top bit is bit 15, then the
     * table for the next seven. */
    uint32_t cost = 0;
    while (p < 1u << (MW_RC_PROB_BITS - 1)) {
        p <<= 1;
        cost += 256;
    }
    return cost + mw_rc_cost_table[(p >> 8) & 127];
}

static inline uint8_t mw_rc_dec_byte(mw_rc_dec *d)
{
    if (d->buf < d->end)
        return *d->buf++;
    d->error = 1;
    return 0;
}

static inline void mw_rc_dec_normalize(mw_rc_dec *d)
{
    while (d->range < MW_RC_TOP) {
        d->range <<= 8;
        d->code = d->code << 8 | mw_rc_dec_byte(d);
    }
}

static inline int mw_rc_decode_bit(mw_rc_dec *d, mw_bitmodel *m)
{
    uint32_t bound = (d->range >> MW_RC_PROB_BITS) * mw_bitmodel_p0(m);
    uint32_t mask = 0u - (uint32_t)(d->code >= bound);
    d->code -= bound & mask;
    d->range = bound ^ ((bound ^ (d->range - bound)) & mask);
    mw_bitmodel_update(m, mask);
    mw_rc_dec_normalize(d);
    return (int)(mask & 1);
}

/* On data no encoder wrote, code may reach range; every step below stays
 * defined and bounded then, it only decodes garbage. */

static inline uint32_t mw_rc_dec_bypass16(mw_rc_dec *d, int nbits)
{
    d->range >>= nbits;
    uint32_t v = d->code / d->range;
    if (v >> nbits) /* only on data no encoder wrote */
        v = (1u << nbits) - 1;
    d->code -= v * d->range;
    mw_rc_dec_normalize(d);
    return v;
}

static inline uint32_t mw_rc_decode_bypass(mw_rc_dec *d, int nbits)
{
    uint32_t v = 0;
    if (nbits > 32)
        nbits = 32;
    while (nbits > 16) {
        nbits -= 16;
        v = v << 16 | mw_rc_dec_bypass16(d, 16);
    }
    if (nbits > 0)
        v = v << nbits | mw_rc_dec_bypass16(d, nbits);
    return v;
}

/* The same decision, for bits that are nearly always the same (zero
 * flags): it branches on the bit, which the branch predictor then gets
 * right, and adapts only the outcome taken, half the arithmetic of the
 * branch-free form. The model ends as mw_rc_decode_bit leaves it. */
static inline void mw_bitmodel_adapt_to(mw_bitmodel *m, int bit, unsigned sf, unsigned ss)
{
    uint32_t f = m->fast;
    uint32_t s = (uint32_t)m->slow << 8 | m->slow_frac;
    if (bit) {
        f -= f >> sf;
        s -= s >> ss;
    } else {
        f += ((1u << MW_RC_PROB_BITS) - f) >> sf;
        s += ((1u << (MW_RC_PROB_BITS + 8)) - s) >> ss;
    }
    m->fast = (uint16_t)f;
    m->slow = (uint16_t)(s >> 8);
    m->slow_frac = (uint8_t)s;
    m->p0 = (uint16_t)(((f + (s >> 8)) >> 1) | 1);
}

/* mw_bitmodel_update for a known bit, branching on it. */
static inline void mw_bitmodel_update_to(mw_bitmodel *m, int bit)
{
    unsigned c = m->count;
    if (MW_RC_LIKELY(c == 255)) {
        mw_bitmodel_adapt_to(m, bit, MW_RC_FAST_SHIFT, MW_RC_SLOW_SHIFT);
        return;
    }
    mw_bitmodel_adapt_to(m, bit, mw_rc_rate_shift[c] & 15, mw_rc_rate_shift[c] >> 4);
    m->count = (uint8_t)(c + 1);
}

static inline int mw_rc_decode_skewed_bit(mw_rc_dec *d, mw_bitmodel *m)
{
    uint32_t bound = (d->range >> MW_RC_PROB_BITS) * mw_bitmodel_p0(m);
    int bit = d->code >= bound;
    if (bit) {
        d->code -= bound;
        d->range -= bound;
    } else {
        d->range = bound;
    }
    mw_bitmodel_update_to(m, bit);
    mw_rc_dec_normalize(d);
    return bit;
}

/* An unsigned integer (mw_rc_encode_uint). With skewed_length, the
 * length's unary bits are decoded by the branching twin: for values whose
 * bit length hardly varies (a mesh's index deltas) each of those bits is
 * nearly always the same. The same value and models either way. */
static inline uint32_t mw_rc_decode_uint_as(mw_rc_dec *d, mw_uintmodel *m, int skewed_length)
{
    int k = 0;
    while (k < MW_UINT_MAX_BITS && (skewed_length ? mw_rc_decode_skewed_bit(d, &m->length[k])
                                                  : mw_rc_decode_bit(d, &m->length[k])))
        k++;
    if (k == 0)
        return 0;
    uint32_t v = 1;
    int rest = k - 1;
    unsigned node = 1;
    for (int i = 0; i < MW_UINT_CTX_MANTISSA && rest > 0; i++, rest--) {
        int bit = mw_rc_decode_bit(d, &m->mantissa[k][node]);
        node = node * 2 + (unsigned)bit;
        v = v << 1 | (uint32_t)bit;
    }
    if (rest > 0)
        v = v << rest | mw_rc_decode_bypass(d, rest);
    return v;
}

static inline uint32_t mw_rc_decode_uint(mw_rc_dec *d, mw_uintmodel *m)
{
    return mw_rc_decode_uint_as(d, m, 0);
}

static inline uint32_t mw_rc_decode_skewed_uint(mw_rc_dec *d, mw_uintmodel *m)
{
    return mw_rc_decode_uint_as(d, m, 1);
}

/* The encoder's step: enc_shift_low is out of line (rare: once a byte). */
void mw_rc_enc_shift_low(mw_rc_enc *e);

static inline void mw_rc_enc_normalize(mw_rc_enc *e)
{
    while (e->range < MW_RC_TOP) {
        e->range <<= 8;
        mw_rc_enc_shift_low(e);
    }
}

static inline void mw_rc_encode_bit(mw_rc_enc *e, mw_bitmodel *m, int bit)
{
    uint32_t bound = (e->range >> MW_RC_PROB_BITS) * mw_bitmodel_p0(m);
    uint32_t mask = 0u - (uint32_t)(bit != 0);
    e->low += bound & mask;
    e->range = bound ^ ((bound ^ (e->range - bound)) & mask);
    mw_bitmodel_update(m, mask);
    mw_rc_enc_normalize(e);
}


/* mw_rc_decode_skewed_bit's twin: the same as mw_rc_encode_bit, branching
 * on the bit. */
static inline void mw_rc_encode_skewed_bit(mw_rc_enc *e, mw_bitmodel *m, int bit)
{
    uint32_t bound = (e->range >> MW_RC_PROB_BITS) * mw_bitmodel_p0(m);
    if (bit) {
        e->low += bound;
        e->range -= bound;
    } else {
        e->range = bound;
    }
    mw_bitmodel_update_to(m, bit);
    mw_rc_enc_normalize(e);
}

#endif
