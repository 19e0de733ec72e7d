/*
 * Round-trip fuzz target: the input describes a small animation, which is
 * encoded at one of ten settings and decoded again. Whatever the encoder
 * accepts it must write a stream that its own decoder reads: the target
 * stops (abort) when the encoder succeeded but the decoder rejects a
 * packet, reads another mesh, returns a different number of frames or a
 * position that is not finite.
 *
 * Input: byte 0 vertices - 1 (at most 64), byte 1 frames - 1 (at most 48),
 * byte 2 triangles (at most 96), byte 3 the settings (bits 0-3), whether
 * the header declares the frame count (bit 4) and how positions are read
 * (bit 7), byte 4 a scale, then 3 bytes per triangle (indices modulo the
 * vertex count), then the positions: float32 little-endian, or (bit 7 of
 * byte 3) int8 times 2^(scale - 134), so that one byte takes a smooth
 * motion from 1e-40 to 1e38 across the float range. Bytes past the end
 * read as zero.
 */
#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "meshwave/meshwave.h"

#define MAX_VERTICES 64
#define MAX_FRAMES 48
#define MAX_TRIANGLES 96

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size);

typedef struct input {
    const uint8_t *data;
    size_t size, pos;
} input;

static uint8_t next_byte(input *in)
{
    return in->pos < in->size ? in->data[in->pos++] : (in->pos++, 0);
}

static float next_float(input *in, int small, int scale)
{
    if (small)
        return ldexpf((float)(int8_t)next_byte(in), scale - 134);
    uint32_t u = 0;
    for (int i = 0; i < 4; i++)
        u |= (uint32_t)next_byte(in) << (8 * i);
    float f;
    memcpy(&f, &u, sizeof(f));
    return f;
}

typedef struct packets {
    uint8_t *buf;
    size_t *end; /* end offset of each packet in buf */
    size_t n, cap, bytes, bytes_cap;
} packets;

static int packets_push(packets *p, const mw_packet *pkt)
{
    if (p->n == p->cap) {
        size_t cap = p->cap ? 2 * p->cap : 64;
        size_t *e = realloc(p->end, cap * sizeof(*e));
        if (!e)
            return -1;
        p->end = e;
        p->cap = cap;
    }
    if (p->bytes + pkt->size > p->bytes_cap) {
        size_t cap = 2 * (p->bytes + pkt->size);
        uint8_t *b = realloc(p->buf, cap);
        if (!b)
            return -1;
        p->buf = b;
        p->bytes_cap = cap;
    }
    memcpy(p->buf + p->bytes, pkt->data, pkt->size);
    p->bytes += pkt->size;
    p->end[p->n++] = p->bytes;
    return 0;
}

/* Encodes; 0 when the encoder accepted everything, -1 when it refused. */
static int encode(const mw_encoder_settings *s, uint32_t nv, uint32_t nf, const uint32_t *tris,
                  uint32_t nt, const float *pos, packets *out)
{
    mw_encoder *enc;
    if (mw_encoder_open(&enc, s, nv, tris, nt) < 0)
        return -1;
    int err = 0;
    mw_packet pkt;
    for (uint32_t f = 0; f < nf && err >= 0; f++) {
        err = mw_encoder_send_frame(enc, pos + (size_t)f * nv * 3);
        while (err >= 0 && mw_encoder_get_packet(enc, &pkt) == MW_OK)
            err = packets_push(out, &pkt);
    }
    if (err >= 0)
        err = mw_encoder_finish(enc);
    while (err >= 0 && mw_encoder_get_packet(enc, &pkt) == MW_OK)
        err = packets_push(out, &pkt);
    mw_encoder_close(&enc);
    return err < 0 ? -1 : 0;
}

static void fail(const char *setting, const char *what, int err)
{
    fprintf(stderr, "fuzz_roundtrip: %s: %s (%s)\n", setting, what, mw_strerror(err));
    abort();
}

static void decode_check(const char *setting, const packets *p, uint32_t nv, uint32_t nf,
                         const uint32_t *tris, uint32_t nt)
{
    mw_decoder *dec;
    if (mw_decoder_open(&dec, NULL) < 0)
        return;
    float *xyz = malloc((size_t)nv * 3 * sizeof(float));
    uint64_t frames = 0, f;
    int r = MW_OK;
    for (size_t i = 0; i < p->n && xyz; i++) {
        size_t b = i ? p->end[i - 1] : 0;
        r = mw_decoder_send_packet(dec, p->buf + b, p->end[i] - b);
        if (r < 0)
            fail(setting, "the decoder rejects a packet the encoder wrote", r);
        mw_stream_info info;
        if (i == 0 && (mw_decoder_get_info(dec, &info) != MW_OK || info.num_vertices != nv ||
                       info.num_triangles != nt ||
                       (nt && memcmp(info.triangles, tris, (size_t)nt * 3 * sizeof(*tris)))))
            fail(setting, "the header describes another mesh", 0);
        while ((r = mw_decoder_get_frame(dec, MW_FRAME_COMPLETE, xyz, &f)) == MW_OK) {
            if (f != frames)
                fail(setting, "frames out of order", 0);
            for (size_t k = 0; k < (size_t)nv * 3; k++)
                if (!isfinite(xyz[k]))
                    fail(setting, "a decoded position is not finite", 0);
            frames++;
        }
    }
    if (xyz && r != MW_EEOF)
        fail(setting, "the stream does not end after its last frame", r);
    if (xyz && frames != nf)
        fail(setting, "the decoder returns another number of frames", 0);
    free(xyz);
    mw_decoder_close(&dec);
}

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    input in = {data, size, 0};
    uint32_t nv = next_byte(&in) % MAX_VERTICES + 1;
    uint32_t nf = next_byte(&in) % MAX_FRAMES + 1;
    uint32_t nt = next_byte(&in) % (MAX_TRIANGLES + 1);
    uint8_t mode = next_byte(&in);
    int scale = next_byte(&in);
    uint32_t tris[3 * MAX_TRIANGLES];
    for (size_t i = 0; i < (size_t)nt * 3; i++)
        tris[i] = next_byte(&in) % nv;
    float *pos = malloc((size_t)nv * nf * 3 * sizeof(float));
    if (!pos)
        return 0;
    for (size_t i = 0; i < (size_t)nv * nf * 3; i++)
        pos[i] = next_float(&in, mode & 0x80, scale);

    /* One encode per input, at the settings the low bits of byte 3 pick:
     * three per input made each run three times slower. */
    mw_encoder_settings s;
    const char *name;
    mw_encoder_default_settings(&s);
    switch (mode & 15) {
    case 1: mw_encoder_paper_settings(&s); name = "paper"; break;
    case 2: s.effort = 1; name = "effort 1"; break;
    case 3: s.segment_frames = 8; name = "segment 8"; break;
    case 4: s.levels = 1; name = "levels 1"; break;
    case 5: s.order = MW_ORDER_PROGRESSIVE; name = "progressive"; break;
    case 6: s.bpfv = 4; name = "bpfv 4"; break;
    case 7: s.rmse = 1e-2; s.uniform_steps = 1; name = "rmse 1e-2 uniform"; break;
    case 8: s.order = MW_ORDER_DEPTH_FIRST; s.levels = MW_MAX_LEVELS; name = "depth-first 16"; break;
    case 9: s.prefilter = MW_PREFILTER_VELOCITY; s.packet_bytes = 64; name = "velocity, 64-byte packets"; break;
    default: name = "default"; break;
    }
    /* Bit 4 declares the frame count in the header; otherwise it is unknown. */
    s.total_frames = mode & 16 ? nf : 0;
    packets p = {0};
    if (encode(&s, nv, nf, tris, nt, pos, &p) == 0)
        decode_check(name, &p, nv, nf, tris, nt);
    free(p.buf);
    free(p.end);
    free(pos);
    return 0;
}
