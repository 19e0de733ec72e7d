/*
 * Draco, one frame at a time: the mesh with positions only, quantised to q
 * bits (Draco quantises on each frame's own bounding box), edgebreaker
 * connectivity, at Draco's speed 3 (what draco_encoder's default level 7
 * means). Each frame is a varint length then Draco's bytes. Every frame
 * carries the connectivity again; its share is estimated from a frame whose
 * vertices all sit at one point and kept apart like meshwave's topology.
 */
#include <stdlib.h>

#include "bench.h"
#include "draco_shim.h"

#define DRACO_SPEED 3

typedef struct dr_state {
    mwb_draco *d;
    long constant_frame; /* bytes of a frame with every vertex at one point; -1 unknown */
} dr_state;

/* Setup, not timed: the coder, its vertex order and the connectivity estimate. */
static int dr_open(void **state, const bench_config *c, const bench_input *in,
                   char *err, size_t errlen)
{
    const mw_anim *a = &in->anim;
    dr_state *st = calloc(1, sizeof *st);
    if (!st) {
        bench_errf(err, errlen, "out of memory");
        return MW_ENOMEM;
    }
    if (mwb_draco_open(&st->d, a->num_vertices, a->triangles, a->num_triangles, (int)c->param,
                       DRACO_SPEED, a->positions, err, errlen)) {
        free(st);
        return MW_EINVAL;
    }
    st->constant_frame = mwb_draco_constant_frame_bytes(st->d);
    *state = st;
    return 0;
}

static void dr_close(void *state)
{
    dr_state *st = state;
    mwb_draco_close(st->d);
    free(st);
}

static int dr_encode(void *state, const bench_config *c, const bench_input *in,
                     bench_stream *out, char *err, size_t errlen)
{
    const mw_anim *a = &in->anim;
    const dr_state *st = state;
    mwb_draco *d = st->d;
    for (uint32_t f = 0; f < a->num_frames; f++) {
        const uint8_t *data;
        size_t size;
        if (mwb_draco_encode(d, a->positions + (size_t)f * a->num_vertices * 3, &data, &size)) {
            bench_errf(err, errlen, "draco: encoding frame %u failed", f);
            return MW_EINVAL;
        }
        uint8_t len[10];
        size_t n = bench_varint_put(len, size);
        if (bs_append(out, len, n) || bs_append(out, data, size) || bs_end_unit(out, f + 1)) {
            bench_errf(err, errlen, "out of memory");
            return MW_ENOMEM;
        }
    }
    long k = st->constant_frame;
    if (k > 0) {
        uint8_t len[10];
        out->topology_bytes = (uint64_t)(k + (long)bench_varint_put(len, (uint64_t)k)) * a->num_frames;
        out->param_extra = (double)k;
        out->topology_spread = 1;
    }
    out->topology_exact = 0;
    return 0;
}

static int dr_decode(void *state, const bench_config *c, const bench_input *in,
                     const bench_stream *s, bench_decode *dd, char *err, size_t errlen)
{
    mwb_draco *d = ((const dr_state *)state)->d;
    float *xyz = malloc((size_t)in->anim.num_vertices * 3 * sizeof *xyz);
    if (!xyz) {
        bench_errf(err, errlen, "out of memory");
        return MW_ENOMEM;
    }
    int e = 0;
    size_t at = 0;
    for (uint64_t f = 0; at < s->size; f++) {
        uint64_t len;
        size_t n = bench_varint_get(s->data + at, s->size - at, &len);
        if (!n || len > s->size - at - n) {
            bench_errf(err, errlen, "draco: bad frame length at frame %llu", (unsigned long long)f);
            e = MW_ECORRUPT;
            break;
        }
        at += n;
        if (mwb_draco_decode(d, s->data + at, (size_t)len, xyz)) {
            bench_errf(err, errlen, "draco: decoding frame %llu failed", (unsigned long long)f);
            e = MW_ECORRUPT;
            break;
        }
        at += len;
        dd->fn(dd->user, f, xyz);
    }
    free(xyz);
    return e;
}

const bench_codec bench_codec_draco = {
    .name = "draco", .family = "draco",
    .open = dr_open, .close = dr_close,
    .encode = dr_encode, .decode = dr_decode,
};
