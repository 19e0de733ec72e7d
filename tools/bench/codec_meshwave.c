/* meshwave itself, through its public API: the default profile (effort 0 and
 * 1) and the paper profile. */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "bench.h"

/*
 * The topology's share of the header, read from the header layout that
 * doc/format.md §2.1 specifies (the API does not report it): the varint
 * length and the coded triangles. Returns 0 when the header does not parse.
 */
static uint64_t header_topology_bytes(const uint8_t *p, size_t n)
{
    if (n < 14 || p[0] != MW_PACKET_HEADER || memcmp(p + 1, "meshwave", 8))
        return 0;
    /* type, magic, version, profile, prefilter, order, levels (version 2) */
    size_t at = p[9] >= 2 ? 14 : 13;
    for (int i = 0; i < 6; i++) { /* V, T, total frames, S, fps num, fps den */
        uint64_t v;
        size_t k = bench_varint_get(p + at, n - at, &v);
        if (!k)
            return 0;
        at += k;
    }
    uint64_t len;
    size_t k = bench_varint_get(p + at, n - at, &len);
    if (!k || len > n - at - k)
        return 0;
    return k + len;
}

static void fps_ratio(double fps, uint32_t *num, uint32_t *den)
{
    if (fabs(fps - floor(fps + 0.5)) < 1e-9) {
        *num = (uint32_t)floor(fps + 0.5);
        *den = 1;
    } else {
        *num = (uint32_t)floor(fps * 1000.0 + 0.5);
        *den = 1000;
    }
}

static int settings_for(const bench_config *c, const bench_input *in, mw_encoder_settings *s)
{
    if (c->codec == &bench_codec_meshwave_paper) {
        mw_encoder_paper_settings(s);
        s->keep = c->param;
    } else {
        mw_encoder_default_settings(s);
        s->rmse = c->param;
    }
    s->total_frames = in->anim.num_frames;
    s->packet_bytes = (uint32_t)c->iparam;
    s->segment_frames = c->segment;
    if (c->levels)
        s->levels = c->levels;
    s->uniform_steps = (uint32_t)c->uniform_steps;
    s->threads = c->threads;
    if (c->codec == &bench_codec_meshwave_effort1)
        s->effort = 1;
    fps_ratio(in->fps, &s->fps_num, &s->fps_den);
    return 0;
}

static int drain(mw_encoder *enc, bench_stream *out, char *err, size_t errlen)
{
    for (;;) {
        mw_packet pkt;
        int e = mw_encoder_get_packet(enc, &pkt);
        if (e == MW_EAGAIN || e == MW_EEOF)
            return e;
        if (e < 0) {
            bench_errf(err, errlen, "mw_encoder_get_packet: %s", mw_strerror(e));
            return e;
        }
        if (pkt.type == MW_PACKET_HEADER && out->num_units == 0) {
            uint64_t t = header_topology_bytes(pkt.data, pkt.size);
            out->topology_exact = t > 0;
            out->topology_bytes = t ? t : pkt.size;
        }
        if (bs_append(out, pkt.data, pkt.size) || bs_end_unit(out, pkt.frames_complete)) {
            bench_errf(err, errlen, "out of memory");
            return MW_ENOMEM;
        }
    }
}

static int mw_encode(void *state, const bench_config *c, const bench_input *in,
                     bench_stream *out, char *err, size_t errlen)
{
    const mw_anim *a = &in->anim;
    mw_encoder_settings s;
    settings_for(c, in, &s);
    mw_encoder *enc = NULL;
    int e = mw_encoder_open(&enc, &s, a->num_vertices, a->triangles, a->num_triangles);
    if (e < 0) {
        bench_errf(err, errlen, "mw_encoder_open: %s", mw_strerror(e));
        return e;
    }
    size_t fs = (size_t)a->num_vertices * 3;
    for (uint32_t f = 0; f < a->num_frames; f++) {
        e = mw_encoder_send_frame(enc, a->positions + f * fs);
        if (e < 0) {
            bench_errf(err, errlen, "mw_encoder_send_frame %u: %s", f, mw_strerror(e));
            goto done;
        }
        e = drain(enc, out, err, errlen);
        if (e != MW_EAGAIN && e != MW_EEOF)
            goto done;
    }
    e = mw_encoder_finish(enc);
    if (e < 0) {
        bench_errf(err, errlen, "mw_encoder_finish: %s", mw_strerror(e));
        goto done;
    }
    e = drain(enc, out, err, errlen);
    if (e == MW_EAGAIN) {
        bench_errf(err, errlen, "the encoder wants input after finish");
        e = MW_ESTATE;
    } else if (e == MW_EEOF) {
        e = 0;
    }
done:
    mw_encoder_close(&enc);
    return e;
}

static int pull_frames(mw_decoder *dec, float *xyz, bench_decode *d, uint64_t *next,
                       char *err, size_t errlen)
{
    for (;;) {
        uint64_t frame;
        int e = mw_decoder_get_frame(dec, MW_FRAME_COMPLETE, xyz, &frame);
        if (e == MW_EAGAIN || e == MW_EEOF)
            return e;
        if (e < 0) {
            bench_errf(err, errlen, "mw_decoder_get_frame: %s", mw_strerror(e));
            return e;
        }
        if (frame != *next) {
            bench_errf(err, errlen, "decoder gave frame %llu, expected %llu",
                       (unsigned long long)frame, (unsigned long long)*next);
            return MW_ECORRUPT;
        }
        (*next)++;
        d->fn(d->user, frame, xyz);
    }
}

/* Packets sent between two asks for frames when the decoder has threads. */
#define BATCH_PACKETS 8

static int mw_decode(void *state, const bench_config *c, const bench_input *in,
                     const bench_stream *s, bench_decode *d, char *err, size_t errlen)
{
    mw_decoder_settings ds;
    mw_decoder_default_settings(&ds);
    ds.threads = c->threads;
    mw_decoder *dec = NULL;
    int e = mw_decoder_open(&dec, &ds);
    if (e < 0) {
        bench_errf(err, errlen, "mw_decoder_open: %s", mw_strerror(e));
        return e;
    }
    float *xyz = malloc((size_t)in->anim.num_vertices * 3 * sizeof *xyz);
    if (!xyz) {
        mw_decoder_close(&dec);
        bench_errf(err, errlen, "out of memory");
        return MW_ENOMEM;
    }
    uint64_t next = 0, start = 0;
    for (size_t i = 0; i < s->num_units; i++) {
        e = mw_decoder_send_packet(dec, s->data + start, (size_t)(s->unit_end[i] - start));
        start = s->unit_end[i];
        if (e < 0) {
            bench_errf(err, errlen, "mw_decoder_send_packet %zu: %s", i, mw_strerror(e));
            goto done;
        }
        if (d->check_schedule) {
            uint64_t fc = mw_decoder_frames_complete(dec);
            if (fc < s->unit_frames[i]) /* the encoder promised more */
                d->schedule_mismatch++;
        }
        /* With threads, a few packets at a time, for them to decode side by side. */
        if (c->threads != 1 && !d->check_schedule && (i + 1) % BATCH_PACKETS)
            continue;
        e = pull_frames(dec, xyz, d, &next, err, errlen);
        if (e != MW_EAGAIN && e != MW_EEOF)
            goto done;
    }
    mw_decoder_end(dec);
    e = pull_frames(dec, xyz, d, &next, err, errlen);
    if (e == MW_EAGAIN || e == MW_EEOF)
        e = 0;
done:
    free(xyz);
    mw_decoder_close(&dec);
    return e;
}

const bench_codec bench_codec_meshwave = {
    .name = "meshwave", .family = "meshwave",
    .encode = mw_encode, .decode = mw_decode,
};

/* The default profile with the rate-distortion optimised quantiser. */
const bench_codec bench_codec_meshwave_effort1 = {
    .name = "meshwave-effort1", .family = "meshwave-effort1",
    .encode = mw_encode, .decode = mw_decode,
};

const bench_codec bench_codec_meshwave_paper = {
    .name = "meshwave-paper", .family = "paper",
    .encode = mw_encode, .decode = mw_decode,
};
