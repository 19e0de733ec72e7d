#include "decode/vmask.h"

/* Bit by bit at the ends, a byte at a time between. */
void mw_vmask_mark(uint8_t *mask, uint32_t *received, uint32_t r0, uint32_t r1)
{
    uint32_t r = r0;
    for (; r < r1 && (r & 7); r++)
        if (!(mask[r >> 3] & (1u << (r & 7)))) {
            mask[r >> 3] |= (uint8_t)(1u << (r & 7));
            (*received)++;
        }
    for (; r + 8 <= r1; r += 8) {
        uint8_t m = mask[r >> 3];
        if (m != 0xFF) {
            unsigned set = 0;
            for (uint8_t x = m; x; x &= (uint8_t)(x - 1))
                set++;
            *received += 8 - set;
            mask[r >> 3] = 0xFF;
        }
    }
    for (; r < r1; r++)
        if (!(mask[r >> 3] & (1u << (r & 7)))) {
            mask[r >> 3] |= (uint8_t)(1u << (r & 7));
            (*received)++;
        }
}

/* As mw_vmask_mark: a byte at a time between the ends. */
int mw_vmask_covers(const uint8_t *mask, uint32_t r0, uint32_t r1)
{
    uint32_t r = r0;
    for (; r < r1 && (r & 7); r++)
        if (!(mask[r >> 3] & (1u << (r & 7))))
            return 0;
    for (; r + 8 <= r1; r += 8)
        if (mask[r >> 3] != 0xFF)
            return 0;
    for (; r < r1; r++)
        if (!(mask[r >> 3] & (1u << (r & 7))))
            return 0;
    return 1;
}
