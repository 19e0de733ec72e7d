/*
 * Bitmaps of vertex positions received (bit r of byte r / 8), kept per
 * node and per reference slot.
 */
#ifndef MW_DEC_VMASK_H
#define MW_DEC_VMASK_H

#include <stdint.h>

/* Marks positions [r0, r1) received, adding to *received those that were not. */
void mw_vmask_mark(uint8_t *mask, uint32_t *received, uint32_t r0, uint32_t r1);
/* Whether every position of [r0, r1) is marked. */
int mw_vmask_covers(const uint8_t *mask, uint32_t r0, uint32_t r1);

#endif
