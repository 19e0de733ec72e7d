/*
 * Concealment in best-effort decoding: the cloth carried across the scene
 * (three times its size over its frames, so that a frozen frame is far
 * off), decoded with its packets lost on purpose. A lost KEY starts its
 * segment from the frames before it, a lost segment carries the motion
 * on, and the decoder counts both in its info; no frame stands still.
 */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>

#include "check.h"
#include "codec_util.h"

#define FRAMES 100
#define SEGMENT 25

/* Frames of out (whole animation) that equal the one before them. */
static unsigned frozen(const mw_anim *a, const float *out)
{
    size_t nvals = (size_t)a->num_vertices * 3;
    unsigned count = 0;
    for (uint32_t f = 1; f < a->num_frames; f++)
        count += memcmp(out + f * nvals, out + (f - 1) * nvals, nvals * sizeof(float)) == 0;
    return count;
}

/* Decodes pk without the packets drop says, best effort; returns the
 * metrics, the info's counters and the frames out. */
static mw_metrics decode_lossy(const pktlist *pk, const int *drop, const mw_anim *a, float *out,
                               mw_stream_info *info, uint64_t *frames)
{
    mw_decoder *dec;
    size_t nvals = (size_t)a->num_vertices * 3;
    float *tmp = malloc(nvals * sizeof(float));
    uint64_t f;
    *frames = 0;
    CHECK(mw_decoder_open(&dec, NULL) == MW_OK);
    for (size_t i = 0; i < pk->n; i++)
        if (!drop[i])
            CHECK(mw_decoder_send_packet(dec, pk->data[i], pk->size[i]) == MW_OK);
    mw_decoder_end(dec);
    while (mw_decoder_get_frame(dec, MW_FRAME_BEST_EFFORT, tmp, &f) == MW_OK) {
        if (f < a->num_frames)
            memcpy(out + f * nvals, tmp, nvals * sizeof(float));
        (*frames)++;
    }
    CHECK(mw_decoder_get_info(dec, info) == MW_OK);
    mw_decoder_close(&dec);
    free(tmp);
    return compare_frames(a, out);
}

int main(void)
{
    mw_anim a;
    if (make_cloth(&a, FRAMES, 0) < 0)
        return 1;
    float lo = a.positions[0], hi = a.positions[0];
    for (uint32_t v = 0; v < a.num_vertices; v++) {
        lo = a.positions[3 * v] < lo ? a.positions[3 * v] : lo;
        hi = a.positions[3 * v] > hi ? a.positions[3 * v] : hi;
    }
    for (uint32_t f = 0; f < FRAMES; f++)
        for (uint32_t v = 0; v < a.num_vertices; v++)
            a.positions[((size_t)f * a.num_vertices + v) * 3] += 3.0f * (hi - lo) * f / (FRAMES - 1);

    mw_encoder_settings s;
    mw_encoder_default_settings(&s);
    s.segment_frames = SEGMENT;
    s.packet_bytes = 1000;
    pktlist pk = {0};
    CHECK(encode_anim(&s, &a, &pk) == 0);
    float *out = malloc((size_t)a.num_vertices * 3 * FRAMES * sizeof(float));
    int *drop = calloc(pk.n, sizeof(*drop));
    mw_stream_info info;
    uint64_t frames;

    mw_metrics m = decode_lossy(&pk, drop, &a, out, &info, &frames);
    CHECK(frames == FRAMES && info.concealed_keys == 0 && info.concealed_nodes == 0 &&
          info.concealed_frames == 0);
    double kg0 = m.kg;

    /* The KEY of segment 2. */
    size_t keys = 0;
    for (size_t i = 0; i < pk.n; i++)
        if (pk.meta[i].type == MW_PACKET_KEY && pk.meta[i].segment == 2) {
            drop[i] = 1;
            keys++;
        }
    CHECK(keys == 1);
    m = decode_lossy(&pk, drop, &a, out, &info, &frames);
    printf("KEY of segment 2 lost: KG %.3f %% (none lost: %.3f %%), %u keys concealed, %u frozen\n",
           m.kg, kg0, info.concealed_keys, frozen(&a, out));
    CHECK(frames == FRAMES);
    CHECK(info.concealed_keys == 1);
    CHECK(frozen(&a, out) == 0);
    /* Held, the segment is off by up to its whole travel (KG about 25 %). */
    CHECKF(m.kg < 2.0, "KG %g", m.kg);

    /* All of segment 3 as well: its frames carry the motion on. */
    for (size_t i = 0; i < pk.n; i++)
        if (pk.meta[i].type != MW_PACKET_HEADER && pk.meta[i].type != MW_PACKET_END &&
            pk.meta[i].segment == 3)
            drop[i] = 1;
    m = decode_lossy(&pk, drop, &a, out, &info, &frames);
    printf("and all of segment 3: KG %.3f %%, %u frames concealed, %u frozen\n", m.kg,
           info.concealed_frames, frozen(&a, out));
    CHECK(frames == FRAMES);
    CHECK(info.concealed_frames == SEGMENT);
    CHECK(frozen(&a, out) == 0);
    CHECKF(m.kg < 5.0, "KG %g", m.kg);

    free(drop);
    free(out);
    pktlist_free(&pk);
    mw_anim_free(&a);
    return check_done();
}
