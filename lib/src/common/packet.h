/*
 * Packet syntax: the header, the fields that open KEY and NODES packets,
 * and END. doc/format.md is the bit-level description.
 */
#ifndef MW_PACKET_H
#define MW_PACKET_H

#include <stddef.h>
#include <stdint.h>
#include "meshwave/meshwave.h"
#include "common/bitio.h"

typedef struct mw_header {
    int version;
    mw_profile profile;
    mw_prefilter prefilter;
    mw_order order;
    uint32_t levels;  /* wavelet levels per segment, 1..MW_MAX_LEVELS */
    uint32_t nv, nt;
    uint64_t total_frames;
    uint32_t segment_frames;
    uint32_t fps_num, fps_den;
    const uint8_t *topology; size_t topology_size; /* coded triangles */
    const uint8_t *key; size_t key_size;           /* coded key of segment 0 */
} mw_header;

/* The fields that start KEY and NODES packets. */
typedef struct mw_packet_head {
    mw_packet_type type;
    uint32_t segment;
    uint64_t seg_start;
    uint32_t seg_frames;
    /* NODES only: */
    uint32_t first_off, last_off;   /* frames touched, relative to seg_start */
    uint32_t node_first, node_count;
    uint32_t vtx_first, vtx_count;
    float step;
    uint8_t flags;                  /* version 2: MW_NODES_* */
    uint8_t levels;                 /* version 3, KEY and NODES: the segment's wavelet
                                       levels, 1 .. the header's; 0 before (the header's) */
    const uint8_t *body; size_t body_size; /* KEY: the key; NODES: the coefficients */
} mw_packet_head;

/* NODES flags (format version 2): the packet's level-0 nodes continue from
 * the last level-0 node before it in transmission order (doc/format.md §6.1). */
#define MW_NODES_CHAINED 1u

void mw_header_write(mw_bytes *w, const mw_header *h);
/* Parses a header payload; MW_ECORRUPT, MW_EVERSION. Pointers point into data. */
int mw_header_read(const uint8_t *data, size_t size, mw_header *h);

void mw_packet_head_write(mw_bytes *w, const mw_packet_head *p);
/* version: the stream's; 0 reads only the fields every version shares (what
 * places a packet), not where its body starts. */
int mw_packet_head_read(const uint8_t *data, size_t size, int version, mw_packet_head *p);

void mw_end_write(mw_bytes *w, uint64_t total_frames);
int mw_end_read(const uint8_t *data, size_t size, uint64_t *total_frames);

#endif
