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
#if defined(__SSE2__) && defined(__GNUC__)
#include <emmintrin.h>
#endif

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

/* An adaptive model of a 16-symbol alphabet (format version 4), which codes
 * a small value in one step where the binary models take several: cum[i]
 * is 32768 times the probability of a symbol below i (cum[0] = 0 and
 * cum[16] = 32768 always), and every symbol keeps a share of at least 1.
 * count: symbols seen (saturating), which sets the adaptation rate. Aligned
 * for the vector loads of the first 16. */
#define MW_SYM_N 16
#define MW_SYM_BITS 15
typedef struct mw_symmodel {
    _Alignas(16) uint16_t cum[MW_SYM_N + 1];
    uint8_t count;
} mw_symmodel;

/* From cum[0..15] (0 first, rising, below 32768) as if count symbols had
 * been seen. */
void mw_symmodel_init_as(mw_symmodel *m, const uint16_t cum[MW_SYM_N], uint8_t count);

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
static inline void mw_rc_encode_symbol(mw_rc_enc *e, mw_symmodel *m, unsigned sym); /* < 16 */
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
static inline unsigned mw_rc_decode_symbol(mw_rc_dec *d, mw_symmodel *m);

/* Estimated cost in 1/256 bit of coding bit with model m, and the update
 * coding it would make (encoder decisions that simulate the coder): inline
 * below. The same for mw_rc_encode_uint: */
static inline uint32_t mw_bitmodel_cost(const mw_bitmodel *m, int bit);
static inline void mw_bitmodel_learn(mw_bitmodel *m, int bit);
uint32_t mw_uintmodel_cost(const mw_uintmodel *m, uint32_t value);
void mw_uintmodel_learn(mw_uintmodel *m, uint32_t value);
static inline uint32_t mw_symmodel_cost(const mw_symmodel *m, unsigned sym);
static inline void mw_symmodel_learn(mw_symmodel *m, unsigned sym);

/* ---- inline: a decision costs a few instructions, and the coefficient
 * coders make one or more per value, so these are in the header ---- */

#define MW_RC_TOP (1u << 24)
#define MW_RC_PROB_BITS 16
/* The fixed adaptation rates a model settles at (rangecoder.c). */
#define MW_RC_FAST_SHIFT 7
#define MW_RC_SLOW_SHIFT 9

#if defined(__GNUC__)
#define MW_RC_LIKELY(x) __builtin_expect(!!(x), 1)
#define MW_RC_UNLIKELY(x) __builtin_expect(!!(x), 0)
#else
#define MW_RC_LIKELY(x) (x)
#define MW_RC_UNLIKELY(x) (x)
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
    /* Only the outcome seen: the distance to move is f >> sf toward 0 for
     * a 1, (2^16 - f) >> sf toward 2^16 for a 0; the bit picks the
     * distance and negates it ((d ^ mask) - mask), with no branch. */
    uint32_t xf = f ^ ((f ^ ((1u << MW_RC_PROB_BITS) - f)) & ~mask);
    uint32_t xs = s ^ ((s ^ ((1u << (MW_RC_PROB_BITS + 8)) - s)) & ~mask);
    f += ((xf >> sf) ^ mask) - mask;
    s += ((xs >> ss) ^ mask) - mask;
    m->fast = (uint16_t)f;
    m->slow = (uint16_t)(s >> 8);
    m->slow_frac = (uint8_t)s;
    m->p0 = (uint16_t)(((f + (s >> 8)) >> 1) | 1);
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

/* The cost in 1/256 bit of an event of probability p / 65536, p in
 * [1, 65535]: whole bits until its top bit is bit 15, then the table for
 * the next seven. */
static inline uint32_t mw_rc_prob_cost(uint32_t p)
{
    uint32_t cost = 0;
    while (p < 1u << (MW_RC_PROB_BITS - 1)) {
        p <<= 1;
        cost += 256;
    }
    return cost + mw_rc_cost_table[(p >> 8) & 127];
}

static inline uint32_t mw_bitmodel_cost(const mw_bitmodel *m, int bit)
{
    uint32_t p = mw_bitmodel_p0(m);
    if (bit)
        p = (1u << MW_RC_PROB_BITS) - p;
    return mw_rc_prob_cost(p);
}

/* ---- the 16-symbol model ---- */

/* Symbol sym's share of 32768, at least 1. */
static inline uint32_t mw_symmodel_freq(const mw_symmodel *m, unsigned sym)
{
    return (uint32_t)m->cum[sym + 1] - m->cum[sym];
}

static inline uint32_t mw_symmodel_cost(const mw_symmodel *m, unsigned sym)
{
    return mw_rc_prob_cost(mw_symmodel_freq(m, sym) << (MW_RC_PROB_BITS - MW_SYM_BITS));
}

/* Adaptation rates by count (rangecoder.c). */
extern const uint8_t mw_sym_rate[256];

/* Every cum[i] moves a fraction 2^-rate of the way to its target: i for
 * i <= sym, 32768 - (16 - i) above. Neighbouring targets lie at least 1
 * apart, so every share stays at least 1 (with floor rounding the new gap
 * exceeds g (1 - 2^-rate) + 2^-rate - 1 >= 0 for an old gap g >= 1), and
 * no cum leaves [0, 32767]. floor((t - c) / 2^rate) is taken as
 * ((t - c + 32768) >> rate) - (32768 >> rate) in 16 unsigned bits (t - c +
 * 32768 lies in [1, 65535]): the same on every machine, and a loop that
 * compilers turn into a few vector instructions. A fresh model learns at
 * about 1 / (count + 4), then settles at 2^-7. */
static inline void mw_symmodel_learn_portable(mw_symmodel *m, unsigned sym)
{
    unsigned c = m->count, rate = mw_sym_rate[c];
    uint16_t bias = (uint16_t)(32768u >> rate);
    for (unsigned i = 0; i < MW_SYM_N; i++) {
        uint16_t t = (uint16_t)(i > sym ? 32768u - MW_SYM_N + i : i);
        uint16_t x = (uint16_t)(t + 32768u - m->cum[i]);
        m->cum[i] = (uint16_t)(m->cum[i] + (x >> rate) - bias);
    }
    m->count = (uint8_t)(c + (c < 255));
}

/* The number of cum[i] <= v. */
static inline unsigned mw_symmodel_rank_portable(const mw_symmodel *m, uint32_t v)
{
    unsigned n = 0;
    for (unsigned i = 0; i < MW_SYM_N; i++)
        n += m->cum[i] <= v;
    return n;
}

/* The same two, in SSE2 where the compiler has it (every x86-64); test_entropy
 * checks them against the portable ones. */
static inline void mw_symmodel_learn(mw_symmodel *m, unsigned sym)
{
#if defined(__SSE2__) && defined(__GNUC__)
    unsigned c = m->count, rate = mw_sym_rate[c];
    uint16_t bias = (uint16_t)(32768u >> rate);
    /* The same sums in eight 16-bit lanes, two vectors a model (C's
     * promotion to int keeps compilers from finding this alone). */
    const __m128i iota0 = _mm_setr_epi16(0, 1, 2, 3, 4, 5, 6, 7);
    const __m128i iota1 = _mm_setr_epi16(8, 9, 10, 11, 12, 13, 14, 15);
    const __m128i up = _mm_set1_epi16((short)(32768 - MW_SYM_N)), half = _mm_set1_epi16((short)0x8000);
    __m128i s16 = _mm_set1_epi16((short)sym), sh = _mm_cvtsi32_si128((int)rate);
    __m128i vb = _mm_set1_epi16((short)bias);
    __m128i *p = (__m128i *)m->cum;
    __m128i c0 = _mm_load_si128(p), c1 = _mm_load_si128(p + 1);
    __m128i t0 = _mm_add_epi16(iota0, _mm_and_si128(_mm_cmpgt_epi16(iota0, s16), up));
    __m128i t1 = _mm_add_epi16(iota1, _mm_and_si128(_mm_cmpgt_epi16(iota1, s16), up));
    __m128i x0 = _mm_sub_epi16(_mm_add_epi16(t0, half), c0);
    __m128i x1 = _mm_sub_epi16(_mm_add_epi16(t1, half), c1);
    c0 = _mm_sub_epi16(_mm_add_epi16(c0, _mm_srl_epi16(x0, sh)), vb);
    c1 = _mm_sub_epi16(_mm_add_epi16(c1, _mm_srl_epi16(x1, sh)), vb);
    _mm_store_si128(p, c0);
    _mm_store_si128(p + 1, c1);
    m->count = (uint8_t)(c + (c < 255));
#else
    mw_symmodel_learn_portable(m, sym);
#endif
}

static inline unsigned mw_symmodel_rank(const mw_symmodel *m, uint32_t v)
{
#if defined(__SSE2__) && defined(__GNUC__)
    /* Every cum is below 32768: a v above compares as 32767, and the
     * signed 16-bit compare is exact. */
    __m128i vv = _mm_set1_epi16((short)(v < 32767 ? v : 32767));
    const __m128i *p = (const __m128i *)m->cum;
    __m128i g0 = _mm_cmpgt_epi16(_mm_load_si128(p), vv);
    __m128i g1 = _mm_cmpgt_epi16(_mm_load_si128(p + 1), vv);
    /* cum rises: the lanes above v are the top ones, and the first of
     * them is the count below (a bit scan; 16 when there is none) */
    unsigned above = (unsigned)_mm_movemask_epi8(_mm_packs_epi16(g0, g1));
    return (unsigned)__builtin_ctz(above | 1u << MW_SYM_N);
#else
    return mw_symmodel_rank_portable(m, v);
#endif
}

static inline uint8_t mw_rc_dec_byte(mw_rc_dec *d)
{
    if (d->buf < d->end)
        return *d->buf++;
    d->error = 1;
    return 0;
}

/* Every decision leaves range >= 2^8 and every symbol >= 2^9, so at most
 * two bytes come in. Whether one, two or none is as unpredictable as the
 * data; taken without a branch, a guess the processor gets wrong does not
 * throw away the work of the decisions around it. Near the end of the
 * buffer, the loop (which notices reading past it). */
static inline void mw_rc_dec_normalize(mw_rc_dec *d)
{
    if (MW_RC_LIKELY(d->end - d->buf >= 2)) {
        unsigned n = (d->range < MW_RC_TOP) + (d->range < (MW_RC_TOP >> 8));
        uint64_t next = (uint64_t)d->buf[0] << 8 | d->buf[1];
        /* shifted in 64 bits, then back by 16 - 8n: one shift count */
        unsigned back = 16 - 8 * n;
        d->code = (uint32_t)(((uint64_t)d->code << 16 | next) >> back);
        d->range = (uint32_t)((uint64_t)d->range << 16 >> back);
        d->buf += n;
        return;
    }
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

/* A symbol: with r = range >> 15, symbol s keeps [r cum[s], r cum[s + 1])
 * of the range, the last one everything from r cum[15] on. The decoder
 * finds s as the number of cum[i] <= code / r, less one: one division and
 * a count with no branch, where a search would branch on the data. */
static inline unsigned mw_rc_decode_symbol(mw_rc_dec *d, mw_symmodel *m)
{
    uint32_t r = d->range >> MW_SYM_BITS;
    unsigned s = mw_symmodel_rank(m, d->code / r) - 1;
    uint32_t lo = r * m->cum[s], hi = s + 1 < MW_SYM_N ? r * m->cum[s + 1] : d->range;
    d->code -= lo;
    d->range = hi - lo;
    mw_symmodel_learn(m, s);
    mw_rc_dec_normalize(d);
    return s;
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

static inline void mw_rc_encode_symbol(mw_rc_enc *e, mw_symmodel *m, unsigned sym)
{
    uint32_t r = e->range >> MW_SYM_BITS;
    uint32_t lo = r * m->cum[sym], hi = sym + 1 < MW_SYM_N ? r * m->cum[sym + 1] : e->range;
    e->low += lo;
    e->range = hi - lo;
    mw_symmodel_learn(m, sym);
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
