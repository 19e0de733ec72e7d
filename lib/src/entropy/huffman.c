/*
 * Canonical Huffman codes: length-limited optimal lengths, canonical code
 * assignment, the code-length table in the stream, and a table decoder.
 *
 * Code lengths (package-merge). mw_huff_lengths finds lengths that minimise
 * sum(freq * len) subject to len <= max_len, exactly (Larmore and Hirschberg's
 * package-merge). When max_len does not bind this is plain Huffman's optimum.
 * With two or more used symbols the set is complete (Kraft sum exactly 1); a
 * single used symbol gets length 1.
 *
 * Canonical codes. Codes are assigned in order of (length, symbol): the first
 * code of length l is (first(l - 1) + count(l - 1)) << 1, first(1) = 0, and
 * codes of one length are consecutive. They are written MSB first.
 *
 * Validity. A set of lengths is accepted when every length is at most
 * MW_HUFF_MAX_LEN (20), at least one is nonzero, and sum(2^-len) <= 1. A set
 * whose sum is below 1 (incomplete, e.g. a single symbol of length 1) leaves
 * codewords unused; the decoder treats reading one as corrupt data: it sets
 * the reader's error flag, consumes nothing and returns symbol 0.
 *
 * Code-length table (mw_huff_write_lengths / mw_huff_read_lengths), for an
 * alphabet of nsym symbols known to both sides, MSB first:
 *
 *   count   N - 1 in B bits, B = bit length of nsym - 1 (0 bits when nsym = 1).
 *           N is one more than the last symbol with a nonzero length;
 *           symbols N .. nsym - 1 have length 0. N - 1 >= nsym is an error.
 *   then operations until N lengths are defined, with prev = 0 at the start:
 *     0                 one symbol of length prev
 *     10                one symbol of length prev + 1; prev += 1
 *     110               one symbol of length prev - 1; prev -= 1
 *     1110 rrrr         r + 8 symbols (8 .. 23) of length prev
 *     1111 vvvvv        one symbol of length v; prev = v (v <= 20)
 *   Going below 0 or above 20, or a run past N, is an error. The writer
 *   sends runs of 8 or more as 1110 (up to 23 at a time), shorter ones with
 *   0, steps of one with 10 / 110, anything else with 1111.
 *   The lengths read must then be valid as above; the table is not padded.
 */
#include "entropy/huffman.h"

#include <stdlib.h>
#include <string.h>

#define LOOKUP_BITS 10
_Static_assert(sizeof(((mw_huff_decoder *)0)->lookup) / sizeof(uint16_t) == 1u << LOOKUP_BITS,
               "lookup table size");
_Static_assert(MW_HUFF_MAX_LEN <= 24, "mw_bitreader_peek reads at most 24 bits");

/* ---- optimal length-limited lengths ---- */

static int cmp_u64(const void *a, const void *b)
{
    uint64_t x = *(const uint64_t *)a, y = *(const uint64_t *)b;
    return (x > y) - (x < y);
}

int mw_huff_lengths(const uint32_t *freq, int nsym, int max_len, uint8_t *lengths)
{
    if (!freq || !lengths || nsym < 1 || nsym > MW_HUFF_MAX_SYMBOLS || max_len < 1 ||
        max_len > MW_HUFF_MAX_LEN)
        return -1;
    int n = 0;
    for (int i = 0; i < nsym; i++)
        n += freq[i] != 0;
    if (n > 1 << max_len)
        return -1;
    memset(lengths, 0, (size_t)nsym);
    if (n == 0)
        return 0;

    /* used symbols by increasing frequency, ties by symbol */
    uint64_t key[MW_HUFF_MAX_SYMBOLS];
    n = 0;
    for (int i = 0; i < nsym; i++)
        if (freq[i])
            key[n++] = (uint64_t)freq[i] << 16 | (uint64_t)i;
    qsort(key, (size_t)n, sizeof key[0], cmp_u64);
    if (n == 1) {
        lengths[key[0] & 0xFFFF] = 1;
        return 0;
    }

    /* Package-merge, from the deepest level up. Level max_len holds the
     * leaves; each level above merges the leaves with the pairs (packages)
     * of the level below, a leaf before a package of equal weight. Only
     * which items are leaves needs keeping. A level has at most 2n - 1
     * items. */
    enum { MAXI = 2 * MW_HUFF_MAX_SYMBOLS };
    uint8_t is_leaf[MW_HUFF_MAX_LEN][MAXI];
    int nitems[MW_HUFF_MAX_LEN];
    uint64_t wa[MAXI], wb[MAXI];
    uint64_t *below = wa, *cur = wb;
    for (int i = 0; i < n; i++) {
        below[i] = key[i] >> 16;
        is_leaf[max_len - 1][i] = 1;
    }
    nitems[max_len - 1] = n;
    for (int lev = max_len - 2; lev >= 0; lev--) {
        int npack = nitems[lev + 1] / 2, li = 0, pi = 0, k = 0;
        while (li < n || pi < npack) {
            uint64_t wl = li < n ? key[li] >> 16 : UINT64_MAX;
            uint64_t wp = pi < npack ? below[2 * pi] + below[2 * pi + 1] : UINT64_MAX;
            if (li < n && wl <= wp) {
                cur[k] = wl;
                is_leaf[lev][k++] = 1;
                li++;
            } else {
                cur[k] = wp;
                is_leaf[lev][k++] = 0;
                pi++;
            }
        }
        nitems[lev] = k;
        uint64_t *t = below;
        below = cur;
        cur = t;
    }

    /* The 2n - 2 lightest items of the top level make the code. Going down,
     * the leaves among the first m items of a level are its lightest leaves,
     * each one bit deeper; its p packages expand to the first 2p items of
     * the level below. */
    int m = 2 * n - 2;
    for (int lev = 0; lev < max_len && m > 0; lev++) {
        if (m > nitems[lev])
            return -1; /* not reached: n <= 2^max_len guarantees the items */
        int leaves = 0;
        for (int i = 0; i < m; i++)
            leaves += is_leaf[lev][i];
        for (int i = 0; i < leaves; i++)
            lengths[key[i] & 0xFFFF]++;
        m = 2 * (m - leaves);
    }
    return 0;
}

/* ---- validation and canonical codes ---- */

/* Counts lengths into count[0 .. MW_HUFF_MAX_LEN]; 0 for a valid set. */
static int count_lengths(const uint8_t *lengths, int nsym, uint32_t *count)
{
    if (!lengths || nsym < 1 || nsym > MW_HUFF_MAX_SYMBOLS)
        return -1;
    memset(count, 0, (MW_HUFF_MAX_LEN + 1) * sizeof *count);
    for (int i = 0; i < nsym; i++) {
        if (lengths[i] > MW_HUFF_MAX_LEN)
            return -1;
        count[lengths[i]]++;
    }
    uint32_t kraft = 0; /* in units of 2^-MW_HUFF_MAX_LEN; at most 512 * 2^19 */
    for (int l = 1; l <= MW_HUFF_MAX_LEN; l++)
        kraft += count[l] << (MW_HUFF_MAX_LEN - l);
    if (count[0] == (uint32_t)nsym || kraft > 1u << MW_HUFF_MAX_LEN)
        return -1;
    return 0;
}

/* first[l] = the first canonical code of length l. */
static void first_codes(const uint32_t *count, uint32_t *first)
{
    uint32_t code = 0;
    first[0] = 0;
    for (int l = 1; l <= MW_HUFF_MAX_LEN; l++) {
        code = (code + (l > 1 ? count[l - 1] : 0)) << 1;
        first[l] = code;
    }
}

int mw_huff_encoder_init(mw_huff_encoder *e, const uint8_t *lengths, int nsym)
{
    uint32_t count[MW_HUFF_MAX_LEN + 1], next[MW_HUFF_MAX_LEN + 1];
    if (count_lengths(lengths, nsym, count))
        return -1;
    first_codes(count, next);
    memset(e, 0, sizeof *e);
    e->nsym = nsym;
    for (int i = 0; i < nsym; i++) {
        e->len[i] = lengths[i];
        if (lengths[i])
            e->code[i] = next[lengths[i]]++;
    }
    return 0;
}

int mw_huff_decoder_init(mw_huff_decoder *d, const uint8_t *lengths, int nsym)
{
    uint32_t count[MW_HUFF_MAX_LEN + 1];
    if (count_lengths(lengths, nsym, count))
        return -1;
    memset(d, 0, sizeof *d);
    d->nsym = nsym;
    first_codes(count, d->first_code);
    uint32_t index = 0;
    for (int l = 1; l <= MW_HUFF_MAX_LEN; l++) {
        d->count[l] = count[l];
        d->first_index[l] = index;
        index += count[l];
    }
    uint32_t next[MW_HUFF_MAX_LEN + 1];
    memcpy(next, d->first_index, sizeof next);
    for (int i = 0; i < nsym; i++)
        if (lengths[i])
            d->sorted[next[lengths[i]]++] = (uint16_t)i;
    /* every code of up to LOOKUP_BITS bits fills the entries it prefixes */
    for (int l = 1; l <= LOOKUP_BITS; l++) {
        for (uint32_t j = 0; j < d->count[l]; j++) {
            uint32_t code = d->first_code[l] + j, span = 1u << (LOOKUP_BITS - l);
            uint16_t sym = d->sorted[d->first_index[l] + j];
            for (uint32_t k = 0; k < span; k++) {
                d->lookup[code * span + k] = sym;
                d->lookup_len[code * span + k] = (uint8_t)l;
            }
        }
    }
    return 0;
}

int mw_huff_get(mw_bitreader *r, const mw_huff_decoder *d)
{
    uint32_t bits = mw_bitreader_peek(r, LOOKUP_BITS);
    int len = d->lookup_len[bits];
    if (len) {
        mw_bitreader_skip(r, len);
        return d->lookup[bits];
    }
    /* no code of up to LOOKUP_BITS bits prefixes these bits: a longer code,
     * or an unused codeword of an incomplete set */
    bits = mw_bitreader_peek(r, MW_HUFF_MAX_LEN);
    for (int l = LOOKUP_BITS + 1; l <= MW_HUFF_MAX_LEN; l++) {
        uint32_t off = (bits >> (MW_HUFF_MAX_LEN - l)) - d->first_code[l];
        if (off < d->count[l]) {
            mw_bitreader_skip(r, l);
            return d->sorted[d->first_index[l] + off];
        }
    }
    r->error = 1;
    return 0;
}

/* ---- the code-length table ---- */

static int count_bits(int nsym)
{
    int b = 0;
    while (b < 31 && (nsym - 1) >> b)
        b++;
    return b;
}

void mw_huff_write_lengths(mw_bitwriter *w, const uint8_t *lengths, int nsym)
{
    if (!lengths || nsym < 1 || nsym > MW_HUFF_MAX_SYMBOLS)
        return;
    int n = nsym;
    while (n > 1 && lengths[n - 1] == 0)
        n--;
    mw_bitwriter_put(w, (uint32_t)(n - 1), count_bits(nsym));
    int prev = 0;
    for (int i = 0; i < n;) {
        int len = lengths[i];
        if (len == prev) {
            int run = 1;
            while (i + run < n && lengths[i + run] == prev && run < 23)
                run++;
            if (run >= 8) {
                mw_bitwriter_put(w, 0xE, 4);
                mw_bitwriter_put(w, (uint32_t)(run - 8), 4);
                i += run;
            } else {
                mw_bitwriter_put(w, 0, 1);
                i++;
            }
            continue;
        }
        if (len == prev + 1)
            mw_bitwriter_put(w, 0x2, 2);
        else if (len == prev - 1)
            mw_bitwriter_put(w, 0x6, 3);
        else
            mw_bitwriter_put(w, 0xF << 5 | (uint32_t)(len & 31), 9);
        prev = len;
        i++;
    }
}

static int read_lengths(mw_bitreader *r, uint8_t *lengths, int nsym)
{
    int n = (int)mw_bitreader_get(r, count_bits(nsym)) + 1;
    if (n > nsym)
        return -1;
    int prev = 0;
    for (int i = 0; i < n && !r->error;) {
        if (!mw_bitreader_get(r, 1)) {
            lengths[i++] = (uint8_t)prev;
        } else if (!mw_bitreader_get(r, 1)) {
            if (++prev > MW_HUFF_MAX_LEN)
                return -1;
            lengths[i++] = (uint8_t)prev;
        } else if (!mw_bitreader_get(r, 1)) {
            if (--prev < 0)
                return -1;
            lengths[i++] = (uint8_t)prev;
        } else if (!mw_bitreader_get(r, 1)) {
            int run = (int)mw_bitreader_get(r, 4) + 8;
            if (run > n - i)
                return -1;
            memset(lengths + i, prev, (size_t)run);
            i += run;
        } else {
            prev = (int)mw_bitreader_get(r, 5);
            if (prev > MW_HUFF_MAX_LEN)
                return -1;
            lengths[i++] = (uint8_t)prev;
        }
    }
    if (r->error)
        return -1;
    memset(lengths + n, 0, (size_t)(nsym - n));
    uint32_t count[MW_HUFF_MAX_LEN + 1];
    return count_lengths(lengths, nsym, count);
}

int mw_huff_read_lengths(mw_bitreader *r, uint8_t *lengths, int nsym)
{
    if (!lengths || nsym < 1 || nsym > MW_HUFF_MAX_SYMBOLS)
        return -1;
    if (read_lengths(r, lengths, nsym)) {
        memset(lengths, 0, (size_t)nsym);
        return -1;
    }
    return 0;
}
