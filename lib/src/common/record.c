/*
 * The .mwv record framing: 'M' 'W', payload length (u32 LE), payload,
 * CRC-32 (ISO-HDLC, the zlib/PNG one) of the payload (u32 LE). The sync
 * bytes let a parser find records again after damage; the CRC turns a
 * flipped bit into a clean error instead of a plausible wrong packet.
 */
#include <string.h>

#include "meshwave/meshwave.h"
#include "common/record.h"

/* Nibble-at-a-time table: 16 constants instead of a 1 KiB table or a
 * process-wide lazily built one. */
static const uint32_t crc_nibble[16] = {
    0x00000000u, 0x1db71064u, 0x3b6e20c8u, 0x26d930acu, 0x76dc4190u, 0x6b6b51f4u,
    0x4db26158u, 0x5005713cu, 0xedb88320u, 0xf00f9344u, 0xd6d6a3e8u, 0xcb61b38cu,
    0x9b64c2b0u, 0x86d3d2d4u, 0xa00ae278u, 0xbdbdf21cu,
};

uint32_t mw_crc32(const uint8_t *p, size_t n)
{
    uint32_t c = 0xffffffffu;
    for (size_t i = 0; i < n; i++) {
        c ^= p[i];
        c = (c >> 4) ^ crc_nibble[c & 15];
        c = (c >> 4) ^ crc_nibble[c & 15];
    }
    return c ^ 0xffffffffu;
}

static void put_u32le(uint8_t *p, uint32_t v)
{
    p[0] = (uint8_t)v;
    p[1] = (uint8_t)(v >> 8);
    p[2] = (uint8_t)(v >> 16);
    p[3] = (uint8_t)(v >> 24);
}

static uint32_t get_u32le(const uint8_t *p)
{
    return (uint32_t)p[0] | (uint32_t)p[1] << 8 | (uint32_t)p[2] << 16 | (uint32_t)p[3] << 24;
}

void mw_record_write(uint8_t *out, const uint8_t *payload, size_t size)
{
    out[0] = 'M';
    out[1] = 'W';
    put_u32le(out + 2, (uint32_t)size);
    memcpy(out + 6, payload, size);
    put_u32le(out + 6 + size, mw_crc32(payload, size));
}

int mw_record_parse(const uint8_t *buf, size_t len, const uint8_t **payload, size_t *size,
                    size_t *consumed)
{
    *consumed = 0;
    if (len < 1)
        return MW_EAGAIN;
    if (buf[0] != 'M' || (len >= 2 && buf[1] != 'W'))
        return MW_ECORRUPT;
    if (len < 6)
        return MW_EAGAIN;
    uint32_t n = get_u32le(buf + 2);
    if (n == 0 || n > MW_RECORD_MAX_PAYLOAD)
        return MW_ECORRUPT;
    size_t total = (size_t)n + MW_RECORD_OVERHEAD;
    if (len < total) {
        *consumed = total;
        return MW_EAGAIN;
    }
    if (get_u32le(buf + 6 + n) != mw_crc32(buf + 6, n))
        return MW_ECORRUPT;
    *payload = buf + 6;
    *size = n;
    *consumed = total;
    return MW_OK;
}
