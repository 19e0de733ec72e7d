/*
 * Constants of the bitstream that every stage obeys: the magic and the
 * bounds a stream may claim. doc/format.md is the bit-level description.
 */
#ifndef MW_FORMAT_H
#define MW_FORMAT_H

#include <stdint.h>

#define MW_MAGIC "meshwave"
#define MW_MAGIC_LEN 8

/* A segment has at most 2^16 + 3 frames (J <= 16): this bounds the node
 * tables a stream can make a decoder build. Longer animations use segments. */
#define MW_MAX_LEVEL 16
#define MW_MAX_SEGMENT_FRAMES ((1u << MW_MAX_LEVEL) + 3)
#define MW_MAX_TOTAL_FRAMES ((uint64_t)1 << 40)

#endif
