/*
 * Canonical Huffman codes (the paper profile's entropy coder), length-limited,
 * with their code-length tables sent in the stream.
 */
#ifndef MW_HUFFMAN_H
#define MW_HUFFMAN_H

#include <stdint.h>

#include "common/bitio.h"

#define MW_HUFF_MAX_SYMBOLS 512
#define MW_HUFF_MAX_LEN 20

/* Optimal code lengths no longer than max_len for the given frequencies
 * (symbols with frequency 0 get length 0). A single used symbol gets length 1.
 * Returns 0, or -1 for bad arguments. */
int mw_huff_lengths(const uint32_t *freq, int nsym, int max_len, uint8_t *lengths);

typedef struct mw_huff_encoder {
    uint32_t code[MW_HUFF_MAX_SYMBOLS];
    uint8_t len[MW_HUFF_MAX_SYMBOLS];
    int nsym;
} mw_huff_encoder;

/* Canonical codes from lengths: shorter codes first, then by symbol. */
int mw_huff_encoder_init(mw_huff_encoder *e, const uint8_t *lengths, int nsym);
static inline void mw_huff_put(mw_bitwriter *w, const mw_huff_encoder *e, int sym)
{
    mw_bitwriter_put(w, e->code[sym], e->len[sym]);
}

/* Writes the lengths compactly (see doc/format.md) and reads them back; the
 * reader validates them: an over-subscribed or empty set is an error (-1). */
void mw_huff_write_lengths(mw_bitwriter *w, const uint8_t *lengths, int nsym);
int mw_huff_read_lengths(mw_bitreader *r, uint8_t *lengths, int nsym);

typedef struct mw_huff_decoder {
    /* first-level lookup on MW_HUFF_LOOKUP_BITS bits, then canonical search */
    uint16_t lookup[1 << 10];
    uint8_t lookup_len[1 << 10];
    uint32_t first_code[MW_HUFF_MAX_LEN + 2];
    uint32_t first_index[MW_HUFF_MAX_LEN + 2];
    uint32_t count[MW_HUFF_MAX_LEN + 2];
    uint16_t sorted[MW_HUFF_MAX_SYMBOLS];
    int nsym;
} mw_huff_decoder;

/* Builds a decoder; -1 when the lengths do not form a valid prefix code. */
int mw_huff_decoder_init(mw_huff_decoder *d, const uint8_t *lengths, int nsym);
/* Decodes one symbol; on a bad code or end of data sets r->error and returns 0. */
int mw_huff_get(mw_bitreader *r, const mw_huff_decoder *d);

#endif
