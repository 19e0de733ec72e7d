/*
 * Reads the records of a .mwv file from a FILE* through a buffer that grows
 * only as far as the largest record, so that memory stays bounded however
 * long the file is.
 */
#define _POSIX_C_SOURCE 200809L
#define _FILE_OFFSET_BITS 64

#include <errno.h>
#include <stdlib.h>
#include <string.h>

#include "cli.h"

#define MWV_CHUNK (64 * 1024)

int mwv_open(mwv_reader *r, const char *path, uint64_t limit)
{
    memset(r, 0, sizeof *r);
    r->name = cli_display_name(path, 0);
    r->limit = limit;
    if (strcmp(path, "-") == 0) {
        r->f = stdin;
        r->own = 0;
    } else {
        r->f = fopen(path, "rb");
        if (!r->f) {
            cli_error("%s: %s", path, strerror(errno));
            return CLI_FAIL;
        }
        r->own = 1;
    }
    r->cap = 2 * MWV_CHUNK;
    r->buf = malloc(r->cap);
    if (!r->buf) {
        cli_error("%s: %s", r->name, mw_strerror(MW_ENOMEM));
        mwv_close(r);
        return CLI_FAIL;
    }
    return CLI_OK;
}

void mwv_close(mwv_reader *r)
{
    if (r->own && r->f)
        fclose(r->f);
    r->f = NULL;
    free(r->buf);
    r->buf = NULL;
    free(r->header);
    r->header = NULL;
}

/* Reads up to one more chunk; returns the bytes added, 0 at the end, -1 on error. */
static long fill(mwv_reader *r)
{
    if (r->eof)
        return 0;
    if (r->start > 0 && (r->end == r->cap || r->start >= r->cap / 2)) {
        memmove(r->buf, r->buf + r->start, r->end - r->start);
        r->end -= r->start;
        r->start = 0;
    }
    if (r->end == r->cap) {
        size_t cap = r->cap * 2;
        if (cap > (size_t)MW_RECORD_MAX_PAYLOAD + MW_RECORD_OVERHEAD + MWV_CHUNK)
            cap = (size_t)MW_RECORD_MAX_PAYLOAD + MW_RECORD_OVERHEAD + MWV_CHUNK;
        if (cap <= r->cap)
            return -2;
        uint8_t *b = realloc(r->buf, cap);
        if (!b)
            return -2;
        r->buf = b;
        r->cap = cap;
    }
    size_t want = r->cap - r->end;
    if (want > MWV_CHUNK)
        want = MWV_CHUNK;
    if ((uint64_t)want > r->limit - r->taken)
        want = (size_t)(r->limit - r->taken);
    if (want == 0) {
        r->eof = 1;
        r->limited = 1;
        return 0;
    }
    size_t got = fread(r->buf + r->end, 1, want, r->f);
    r->end += got;
    r->taken += got;
    if (got < want) {
        if (ferror(r->f)) {
            r->ioerr = 1;
            return -1;
        }
        r->eof = 1;
    }
    return (long)got;
}

mwv_status mwv_next(mwv_reader *r, const uint8_t **payload, size_t *size,
                    uint64_t *record_end)
{
    for (;;) {
        size_t avail = r->end - r->start;
        if (avail > 0) {
            size_t consumed = 0;
            int e = mw_record_parse(r->buf + r->start, avail, payload, size, &consumed);
            if (e == MW_OK) {
                r->start += consumed;
                r->pos += consumed;
                *record_end = r->pos;
                /* Its frames would not follow this stream's, and may be of
                 * another size: one file holds one stream. */
                if (*size && (*payload)[0] == MW_PACKET_HEADER) {
                    if (r->header && (*size != r->header_size ||
                                      memcmp(*payload, r->header, *size) != 0))
                        return MWV_NEWSTREAM;
                    if (!r->header) {
                        if (!(r->header = malloc(*size)))
                            return MWV_NOMEM;
                        memcpy(r->header, *payload, *size);
                        r->header_size = *size;
                    }
                }
                return MWV_RECORD;
            }
            if (e != MW_EAGAIN)
                return MWV_BAD;
        }
        long got = fill(r);
        if (got == -1)
            return MWV_IOERR;
        if (got == -2)
            return MWV_NOMEM;
        if (got == 0 && r->eof && r->end - r->start == avail)
            return avail ? MWV_CUT : MWV_END;
    }
}

static uint32_t read_le32(const uint8_t *p)
{
    return (uint32_t)p[0] | (uint32_t)p[1] << 8 | (uint32_t)p[2] << 16 | (uint32_t)p[3] << 24;
}

void mwv_skip_bad(mwv_reader *r)
{
    const uint8_t *p = r->buf + r->start;
    size_t avail = r->end - r->start;
    /* A whole record whose checksum failed: skip it as framed. */
    if (avail >= 6 && p[0] == 'M' && p[1] == 'W') {
        uint64_t len = read_le32(p + 2);
        if (len <= MW_RECORD_MAX_PAYLOAD && len + MW_RECORD_OVERHEAD <= avail) {
            r->start += (size_t)len + MW_RECORD_OVERHEAD;
            r->pos += len + MW_RECORD_OVERHEAD;
            return;
        }
    }
    /* Otherwise resynchronise on the next "MW". */
    size_t k = 1;
    while (k < avail && !(p[k] == 'M' && (k + 1 == avail || p[k + 1] == 'W')))
        k++;
    r->start += k;
    r->pos += k;
}
