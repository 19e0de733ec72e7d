/*
 * Setup cost on hostile topology: a 10 x 10 grid whose 162 triangles are
 * repeated thousands of times puts every vertex in tens of thousands of
 * triangles. Encoding and decoding it must stay O(n log n) in the triangle
 * count; a quadratic setup step takes minutes here and hits the meson
 * timeout. The stream must still decode to the same mesh and motion.
 */
#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "check.h"
#include "codec_util.h"

#define GRID 10
#define FRAMES 4
/* 1.9 M triangles: a quadratic step takes minutes, a linear one seconds. */
#define COPIES 12000

static void make_dense(mw_anim *a)
{
    uint32_t nv = GRID * GRID, base = 2 * (GRID - 1) * (GRID - 1);
    if (mw_anim_alloc(a, nv, FRAMES, base * COPIES) < 0)
        return;
    for (uint32_t f = 0; f < FRAMES; f++)
        for (uint32_t j = 0; j < GRID; j++)
            for (uint32_t i = 0; i < GRID; i++) {
                float *p = a->positions + 3 * ((size_t)f * nv + j * GRID + i);
                p[0] = (float)i / (GRID - 1);
                p[1] = (float)j / (GRID - 1);
                p[2] = 0.1f * sinf(6.28f * ((float)i / (GRID - 1) + (float)f / 20));
            }
    uint32_t *t = a->triangles;
    for (uint32_t j = 0; j + 1 < GRID; j++)
        for (uint32_t i = 0; i + 1 < GRID; i++) {
            uint32_t v = j * GRID + i;
            uint32_t tri[6] = {v, v + 1, v + GRID, v + 1, v + GRID + 1, v + GRID};
            memcpy(t, tri, sizeof(tri));
            t += 6;
        }
    for (uint32_t c = 1; c < COPIES; c++)
        memcpy(a->triangles + (size_t)c * base * 3, a->triangles, (size_t)base * 3 * sizeof(uint32_t));
}

int main(void)
{
    mw_anim a;
    memset(&a, 0, sizeof(a));
    make_dense(&a);
    CHECK(a.triangles != NULL);
    if (!a.triangles)
        return check_done();

    mw_encoder_settings s;
    mw_encoder_default_settings(&s);
    pktlist pk = {0};
    int err = encode_anim(&s, &a, &pk);
    CHECKF(err == 0, "encode: %s", mw_strerror(err));

    /* The triangles come back as they went in. */
    mw_decoder *dec;
    CHECK(mw_decoder_open(&dec, NULL) == MW_OK);
    mw_stream_info info;
    CHECK(pk.n > 0 && mw_decoder_send_packet(dec, pk.data[0], pk.size[0]) == MW_OK);
    CHECK(mw_decoder_get_info(dec, &info) == MW_OK);
    CHECK(info.num_triangles == a.num_triangles);
    CHECK(info.num_triangles == a.num_triangles &&
          memcmp(info.triangles, a.triangles, (size_t)a.num_triangles * 3 * sizeof(uint32_t)) == 0);
    mw_decoder_close(&dec);

    /* Every frame decodes, within the encoder's error target. */
    uint64_t nframes = 0;
    mw_metrics m;
    CHECK(decode_compare(&pk, &a, &nframes, &m) == 0);
    CHECKF(nframes == FRAMES, "%llu frames", (unsigned long long)nframes);
    CHECKF(m.rmse_diag < 2 * s.rmse, "rmse/diag %g", m.rmse_diag);

    pktlist_free(&pk);
    mw_anim_free(&a);
    return check_done();
}
