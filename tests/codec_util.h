/*
 * Shared by the codec tests: encode an animation held in memory into a list
 * of packets, decode a list of packets back, and make the test animations
 * (the built-in cloth, and the real files when ../shared/data is there).
 */
#ifndef MW_TEST_CODEC_UTIL_H
#define MW_TEST_CODEC_UTIL_H

#include <stdint.h>
#include <stdlib.h>
#include <string.h>

#include "meshwave/meshio.h"
#include "meshwave/meshwave.h"
#include "meshwave/simulate.h"

typedef struct pktlist {
    uint8_t **data;
    size_t *size;
    mw_packet *meta;
    size_t n, cap;
} pktlist;

static inline void pktlist_free(pktlist *l)
{
    for (size_t i = 0; i < l->n; i++)
        free(l->data[i]);
    free(l->data);
    free(l->size);
    free(l->meta);
    memset(l, 0, sizeof(*l));
}

static inline int pktlist_push(pktlist *l, const mw_packet *p)
{
    if (l->n == l->cap) {
        l->cap = l->cap ? l->cap * 2 : 64;
        l->data = realloc(l->data, l->cap * sizeof(*l->data));
        l->size = realloc(l->size, l->cap * sizeof(*l->size));
        l->meta = realloc(l->meta, l->cap * sizeof(*l->meta));
        if (!l->data || !l->size || !l->meta)
            return -1;
    }
    l->data[l->n] = malloc(p->size);
    if (!l->data[l->n])
        return -1;
    memcpy(l->data[l->n], p->data, p->size);
    l->size[l->n] = p->size;
    l->meta[l->n] = *p;
    l->meta[l->n].data = l->data[l->n];
    l->n++;
    return 0;
}

static inline size_t pktlist_bytes(const pktlist *l, int positions_only)
{
    size_t b = 0;
    for (size_t i = 0; i < l->n; i++)
        if (!positions_only || l->meta[i].type != MW_PACKET_HEADER)
            b += l->size[i];
    return b;
}

/* Encodes a whole animation; returns the first error code or 0. */
static inline int encode_anim(const mw_encoder_settings *s, const mw_anim *a, pktlist *out)
{
    mw_encoder *enc;
    mw_encoder_settings st = *s;
    st.total_frames = a->num_frames;
    int err = mw_encoder_open(&enc, &st, a->num_vertices, a->triangles, a->num_triangles);
    if (err < 0)
        return err;
    mw_packet p;
    for (uint32_t f = 0; f < a->num_frames && err >= 0; f++) {
        err = mw_encoder_send_frame(enc, a->positions + (size_t)f * a->num_vertices * 3);
        while (err >= 0 && mw_encoder_get_packet(enc, &p) == MW_OK)
            pktlist_push(out, &p);
    }
    if (err >= 0)
        err = mw_encoder_finish(enc);
    int r;
    while (err >= 0 && (r = mw_encoder_get_packet(enc, &p)) == MW_OK)
        pktlist_push(out, &p);
    mw_encoder_close(&enc);
    return err < 0 ? err : 0;
}

/* Decodes packets [0, npk) then ends the stream; frames go to out
 * (room for max_frames), their count to *nframes. Returns the first
 * send error (<0) or 0. */
static inline int decode_packets_with(const mw_decoder_settings *s, const pktlist *l, size_t npk,
                                      mw_frame_mode mode, float *out, uint64_t max_frames,
                                      uint32_t nv, uint64_t *nframes)
{
    mw_decoder *dec;
    int first_err = 0;
    *nframes = 0;
    if (mw_decoder_open(&dec, s) < 0)
        return -100;
    float *tmp = malloc((size_t)nv * 3 * sizeof(float) + 4);
    for (size_t i = 0; i <= npk; i++) {
        if (i == npk)
            mw_decoder_end(dec);
        else {
            int e = mw_decoder_send_packet(dec, l->data[i], l->size[i]);
            if (e < 0 && !first_err)
                first_err = e;
        }
        /* In wait mode frames go out as soon as they complete; in play mode
         * only at the end, so that they are built from everything. */
        if (mode == MW_FRAME_BEST_EFFORT && i < npk)
            continue;
        uint64_t f;
        while (mw_decoder_get_frame(dec, mode, tmp, &f) == MW_OK) {
            if (f < max_frames && out)
                memcpy(out + f * nv * 3, tmp, (size_t)nv * 3 * sizeof(float));
            if (f + 1 > *nframes)
                *nframes = f + 1;
        }
    }
    free(tmp);
    mw_decoder_close(&dec);
    return first_err;
}

/* decode_packets_with the default settings. */
static inline int decode_packets(const pktlist *l, size_t npk, mw_frame_mode mode, float *out,
                                 uint64_t max_frames, uint32_t nv, uint64_t *nframes)
{
    return decode_packets_with(NULL, l, npk, mode, out, max_frames, nv, nframes);
}

/* The built-in cloth drape, frames frames at the default resolution. */
static inline int make_cloth(mw_anim *a, uint32_t frames, uint32_t resolution)
{
    mw_sim *sim;
    memset(a, 0, sizeof(*a));
    if (mw_sim_open(&sim, MW_PATTERN_CLOTH, resolution, 25) < 0)
        return -1;
    uint32_t nv = mw_sim_num_vertices(sim), nt = mw_sim_num_triangles(sim);
    if (mw_anim_alloc(a, nv, frames, nt) < 0) {
        mw_sim_close(&sim);
        return -1;
    }
    memcpy(a->triangles, mw_sim_triangles(sim), (size_t)nt * 3 * sizeof(uint32_t));
    for (uint32_t f = 0; f < frames; f++)
        mw_sim_next_frame(sim, a->positions + (size_t)f * nv * 3);
    a->fps = 25;
    mw_sim_close(&sim);
    return 0;
}

static inline mw_metrics compare_frames(const mw_anim *ref, const float *test)
{
    mw_anim t = *ref;
    t.positions = (float *)test;
    mw_metrics m;
    memset(&m, 0, sizeof(m));
    mw_metrics_compute(ref, &t, &m);
    return m;
}

/* Decodes every packet in wait mode into the animation's frame count and
 * compares the frames with a; *nframes gets the frames returned, *m the
 * comparison when they are all there. Returns the first send error, 0, or
 * -100 when out of memory. */
static inline int decode_compare(const pktlist *l, const mw_anim *a, uint64_t *nframes,
                                 mw_metrics *m)
{
    memset(m, 0, sizeof(*m));
    *nframes = 0;
    float *out = calloc((size_t)a->num_vertices * 3 * a->num_frames, sizeof(float));
    if (!out)
        return -100;
    int err = decode_packets(l, l->n, MW_FRAME_COMPLETE, out, a->num_frames, a->num_vertices,
                             nframes);
    if (*nframes == a->num_frames)
        *m = compare_frames(a, out);
    free(out);
    return err;
}

#endif
