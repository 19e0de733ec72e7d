/*
 * Bit and byte readers and writers. Writers grow their buffer; readers never
 * read outside theirs: past the end they return zeros and set a sticky
 * error flag, checked once per unit by the caller.
 */
#ifndef MW_BITIO_H
#define MW_BITIO_H

#include <stddef.h>
#include <stdint.h>

typedef struct mw_bytes {
    uint8_t *buf;   /* owned */
    size_t size, cap;
    int error;      /* sticky: an allocation failed */
} mw_bytes;

void mw_bytes_init(mw_bytes *w);
void mw_bytes_free(mw_bytes *w);
void mw_bytes_put(mw_bytes *w, const void *data, size_t n);
void mw_bytes_u8(mw_bytes *w, uint8_t v);
void mw_bytes_u32le(mw_bytes *w, uint32_t v);
void mw_bytes_f32le(mw_bytes *w, float v);
void mw_bytes_f64le(mw_bytes *w, double v);
/* LEB128: 7 bits a byte, low first, high bit set on all but the last. */
void mw_bytes_varint(mw_bytes *w, uint64_t v);

typedef struct mw_reader {
    const uint8_t *p, *end;
    int error;      /* sticky: read past the end or a malformed varint */
} mw_reader;

void mw_reader_init(mw_reader *r, const uint8_t *data, size_t size);
uint8_t mw_read_u8(mw_reader *r);
uint32_t mw_read_u32le(mw_reader *r);
float mw_read_f32le(mw_reader *r);
double mw_read_f64le(mw_reader *r);
/* At most 10 bytes; a longer or overflowing one sets the error flag. */
uint64_t mw_read_varint(mw_reader *r);
/* Returns a pointer to the next n bytes and skips them, or NULL (and the flag). */
const uint8_t *mw_read_bytes(mw_reader *r, size_t n);
static inline size_t mw_reader_left(const mw_reader *r) { return (size_t)(r->end - r->p); }

/* MSB-first bit writer and reader, for the paper profile's Huffman codes. */
typedef struct mw_bitwriter {
    mw_bytes out;
    uint64_t acc;
    int nacc;
} mw_bitwriter;

void mw_bitwriter_init(mw_bitwriter *w);
void mw_bitwriter_put(mw_bitwriter *w, uint32_t value, int nbits); /* nbits <= 32 */
/* Pads to a byte with zeros; the bytes are w->out.buf[0..size). */
void mw_bitwriter_flush(mw_bitwriter *w);
void mw_bitwriter_free(mw_bitwriter *w);

typedef struct mw_bitreader {
    const uint8_t *p, *end;
    uint64_t acc;
    int nacc;
    int error;      /* sticky: read past the end */
} mw_bitreader;

void mw_bitreader_init(mw_bitreader *r, const uint8_t *data, size_t size);
uint32_t mw_bitreader_get(mw_bitreader *r, int nbits); /* nbits <= 32 */
uint32_t mw_bitreader_peek(mw_bitreader *r, int nbits); /* nbits <= 24 */
void mw_bitreader_skip(mw_bitreader *r, int nbits);

#endif
