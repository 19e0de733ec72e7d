#ifndef MW_RECORD_H
#define MW_RECORD_H
#include <stddef.h>
#include <stdint.h>
/* CRC-32/ISO-HDLC (polynomial 0xEDB88320 reflected), as zlib computes it. */
uint32_t mw_crc32(const uint8_t *p, size_t n);
#endif
