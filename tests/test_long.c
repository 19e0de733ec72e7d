/*
 * Cost of long segments: one triangle over 16 segments of the longest
 * length the format allows, 1M frames in all. Releasing nodes as output
 * passes them must cost what is released, not every node of the segment
 * at every frame: that costs frames x nodes, about 5 s per segment, and
 * the whole then hits the meson timeout (60 s), where it takes about 4 s.
 * Every frame must still decode within the encoder's target; with a packet
 * of each segment lost, every frame must still come.
 */
#include <math.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>

#include "check.h"
#include "codec_util.h"

#define SEGMENTS 16

static int make_triangle(mw_anim *a, uint32_t frames)
{
    memset(a, 0, sizeof(*a));
    if (mw_anim_alloc(a, 3, frames, 1) < 0)
        return -1;
    static const uint32_t tri[3] = {0, 1, 2};
    memcpy(a->triangles, tri, sizeof(tri));
    /* A slow turn with a wobble: smooth, so most fine nodes are zero. */
    for (uint32_t f = 0; f < frames; f++)
        for (uint32_t v = 0; v < 3; v++) {
            float *p = a->positions + 3 * ((size_t)f * 3 + v);
            double t = f / 2000.0 + v * 2.0944;
            p[0] = (float)cos(t);
            p[1] = (float)sin(t);
            p[2] = (float)(0.1 * sin(f / 300.0 + v));
        }
    a->fps = 25;
    return 0;
}

int main(void)
{
    mw_anim a;
    uint32_t frames = SEGMENTS * MW_SEGMENT_FRAMES_MAX;
    CHECK(make_triangle(&a, frames) == 0);
    if (!a.positions)
        return check_done();

    mw_encoder_settings s;
    mw_encoder_default_settings(&s);
    s.segment_frames = MW_SEGMENT_FRAMES_MAX;
    s.levels = 2; /* no level miniatures: the encode stays quick */
    s.uniform_steps = 1;
    pktlist pk = {0};
    int err = encode_anim(&s, &a, &pk);
    CHECKF(err == 0, "encode: %s", mw_strerror(err));

    uint64_t nframes = 0;
    mw_metrics m;
    CHECK(decode_compare(&pk, &a, &nframes, &m) == 0);
    CHECKF(nframes == frames, "%llu frames", (unsigned long long)nframes);
    CHECKF(m.rmse_diag < 2 * s.rmse, "rmse/diag %g", m.rmse_diag);

    /* One NODES packet of each segment lost: every frame after it is
     * incomplete, and concealment (deciding which level-0 nodes to predict)
     * must cost each frame the nodes it starts, not the segment's. Every
     * frame still comes, best effort, and finite. */
    pktlist lossy = {0};
    uint32_t seen[SEGMENTS + 1] = {0};
    for (size_t i = 0; i < pk.n; i++) {
        const mw_packet *p = &pk.meta[i];
        if (p->type == MW_PACKET_NODES && p->segment < SEGMENTS && ++seen[p->segment] == 1)
            continue;
        mw_packet q = *p;
        q.data = pk.data[i];
        q.size = pk.size[i];
        CHECK(pktlist_push(&lossy, &q) == 0);
    }
    CHECK(lossy.n + SEGMENTS == pk.n);
    float *out = calloc((size_t)a.num_vertices * 3 * frames, sizeof(float));
    CHECK(out != NULL);
    if (out) {
        decode_packets(&lossy, lossy.n, MW_FRAME_BEST_EFFORT, out, frames, a.num_vertices,
                       &nframes);
        CHECKF(nframes == frames, "%llu frames with losses", (unsigned long long)nframes);
        size_t bad = 0;
        for (size_t i = 0; i < (size_t)a.num_vertices * 3 * frames; i++)
            bad += !isfinite(out[i]);
        CHECK(bad == 0);
        free(out);
    }
    pktlist_free(&lossy);
    pktlist_free(&pk);
    mw_anim_free(&a);
    return check_done();
}
