/*
 * What the encoder takes and what it refuses. Whatever it takes, its own
 * decoder must read back within the error asked for; what it cannot code
 * it refuses with a code that says why, never with a stream that decodes
 * to garbage or that its decoder rejects.
 */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>

#include "check.h"
#include "codec_util.h"

#define N 10 /* a grid of N x N vertices */

/* A small wave over a grid, scaled by scale and moved by offset; with
 * alternate, every other vertex of every frame is flipped about the
 * origin instead (the worst a transform along time can meet). */
static void make_grid(mw_anim *a, uint32_t frames, double scale, double offset, int alternate)
{
    CHECK(mw_anim_alloc(a, N * N, frames, 2 * (N - 1) * (N - 1)) == MW_OK);
    for (uint32_t f = 0; f < frames; f++)
        for (uint32_t j = 0; j < N; j++)
            for (uint32_t i = 0; i < N; i++) {
                uint32_t v = j * N + i;
                float *p = a->positions + ((size_t)f * N * N + v) * 3;
                double x = (double)i / (N - 1), z = (double)j / (N - 1);
                double y = 0.1 * sin(6.28 * (x + f / 20.0));
                double sign = alternate && (v + f) % 2 ? -1 : 1;
                p[0] = (float)(sign * x * scale + offset);
                p[1] = (float)(sign * y * scale + offset);
                p[2] = (float)(sign * z * scale + offset);
            }
    uint32_t t = 0;
    for (uint32_t j = 0; j + 1 < N; j++)
        for (uint32_t i = 0; i + 1 < N; i++, t += 2) {
            uint32_t v = j * N + i;
            uint32_t *tr = a->triangles + 3 * (size_t)t;
            tr[0] = v, tr[1] = v + 1, tr[2] = v + N;
            tr[3] = v + 1, tr[4] = v + N + 1, tr[5] = v + N;
        }
}

/* Encodes a at rmse and returns the encoder's code; when it succeeds, the
 * stream must decode, every frame, within twice the error asked for. */
static int round_trip(const mw_anim *a, double rmse, const char *what)
{
    mw_encoder_settings s;
    mw_encoder_default_settings(&s);
    s.rmse = rmse;
    pktlist pk = {0};
    int err = encode_anim(&s, a, &pk);
    if (err == 0) {
        size_t n = (size_t)a->num_vertices * 3 * a->num_frames;
        float *out = calloc(n, sizeof(float));
        uint64_t nf = 0;
        int derr = decode_packets(&pk, pk.n, MW_FRAME_COMPLETE, out, a->num_frames,
                                  a->num_vertices, &nf);
        CHECKF(derr == 0, "%s: the decoder rejects what the encoder wrote (%s)", what,
               mw_strerror(derr));
        CHECKF(nf == a->num_frames, "%s: %llu of %u frames", what, (unsigned long long)nf,
               a->num_frames);
        if (derr == 0 && nf == a->num_frames) {
            mw_metrics m = compare_frames(a, out);
            CHECKF(m.rmse_diag <= 2 * rmse, "%s: rmse/diag %g against %g asked", what,
                   m.rmse_diag, rmse);
        }
        free(out);
    }
    pktlist_free(&pk);
    return err;
}

int main(void)
{
    mw_anim a;

    /* Huge finite positions: beyond MW_POSITION_MAX they are refused. */
    make_grid(&a, 20, 1.7e38, 0, 1);
    CHECK(round_trip(&a, 1e-4, "+-1.7e38 alternating") == MW_ERANGE);
    mw_anim_free(&a);
    make_grid(&a, 20, 1.7e38, 0, 0);
    CHECK(round_trip(&a, 1e-4, "a 1.7e38 wave") == MW_ERANGE);
    mw_anim_free(&a);
    /* Within it, even the worst motion codes and decodes. */
    make_grid(&a, 20, 0.9e30, 0, 1);
    CHECK(round_trip(&a, 1e-4, "+-0.9e30 alternating") == 0);
    mw_anim_free(&a);
    make_grid(&a, 20, 1.0, 0.9e30, 0);
    CHECK(round_trip(&a, 1e-4, "a wave far from the origin") == 0);
    mw_anim_free(&a);

    /* Tiny: a box under MW_EXTENT_MIN cannot meet a relative error. */
    make_grid(&a, 20, 1e-40, 0, 0);
    CHECK(round_trip(&a, 1e-4, "a 1e-40 wave (subnormal floats)") == MW_ERANGE);
    mw_anim_free(&a);
    make_grid(&a, 20, 1e-14, 0, 0);
    CHECK(round_trip(&a, 1e-4, "a 1e-14 wave") == MW_ERANGE);
    mw_anim_free(&a);
    /* At and above it, the error holds. */
    make_grid(&a, 20, 1e-9, 0, 0);
    CHECK(round_trip(&a, 1e-4, "a 1e-9 wave") == 0);
    mw_anim_free(&a);
    make_grid(&a, 20, 1e-11, 0, 0);
    CHECK(round_trip(&a, 1e-4, "a 1e-11 wave") == 0);
    mw_anim_free(&a);
    /* A box of no extent (every vertex still, at one point) is exact. */
    make_grid(&a, 20, 0, 1.5, 0);
    CHECK(round_trip(&a, 1e-4, "a point") == 0);
    mw_anim_free(&a);

    /* NaN and Inf are invalid input, whatever the frame. */
    make_grid(&a, 40, 1, 0, 0);
    a.positions[(30 * N * N + 7) * 3] = NAN;
    CHECK(round_trip(&a, 1e-4, "a NaN at frame 30") == MW_EINVAL);
    a.positions[(30 * N * N + 7) * 3] = INFINITY;
    CHECK(round_trip(&a, 1e-4, "an Inf at frame 30") == MW_EINVAL);
    mw_anim_free(&a);

    CHECK(mw_strerror(MW_ERANGE)[0] != 'u'); /* not "unknown error" */
    return check_done();
}
