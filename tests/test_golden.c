/*
 * Frozen golden streams: a small deterministic animation encoded with fixed
 * settings must give exactly the bytes stored in tests/golden/, and the stored
 * streams must decode to exactly the stored frames. Either failing means the
 * bitstream or the decoder changed. tests/golden/v1, v2 and v3 keep the
 * streams of format versions 1 to 3, which the decoder must still read. When that is intended (a new format
 * version), regenerate them deliberately with
 *     MESHWAVE_UPDATE_GOLDEN=1 meson test -C build golden
 * and commit the new files with the change that explains them.
 *
 * The input uses only additions and multiplications of small exact values,
 * no libm, so it is the same on every IEEE-754 machine. The records' CRC is
 * frozen too, by the standard check value.
 */
#include <stdio.h>

#include "check.h"
#include "codec_util.h"

#define GV 48  /* a 8 x 6 grid */
#define GF 37

static void make_input(mw_anim *a)
{
    mw_anim_alloc(a, GV, GF, 2 * 7 * 5);
    uint32_t t = 0;
    for (uint32_t y = 0; y < 5; y++)
        for (uint32_t x = 0; x < 7; x++) {
            uint32_t v = y * 8 + x;
            uint32_t tri[6] = {v, v + 1, v + 8, v + 1, v + 9, v + 8};
            memcpy(a->triangles + 6 * t++, tri, sizeof(tri));
        }
    for (uint32_t f = 0; f < GF; f++) {
        double s = (double)f / (GF - 1);
        for (uint32_t v = 0; v < GV; v++) {
            double x = (double)(v % 8) / 7, y = (double)(v / 8) / 5;
            float *p = a->positions + ((size_t)f * GV + v) * 3;
            /* a sheet that bends over time: cubic in time, quadratic in space */
            p[0] = (float)(x + 0.1 * s * y);
            p[1] = (float)(y - 0.05 * s * s);
            p[2] = (float)(0.3 * s * (x - 0.5) * (x - 0.5) - 0.2 * s * s * s * y * (1 - y));
        }
    }
}

static int read_file(const char *path, uint8_t **data, size_t *size)
{
    FILE *f = fopen(path, "rb");
    if (!f)
        return -1;
    fseek(f, 0, SEEK_END);
    long n = ftell(f);
    fseek(f, 0, SEEK_SET);
    *data = malloc(n > 0 ? (size_t)n : 1);
    *size = fread(*data, 1, (size_t)(n > 0 ? n : 0), f);
    fclose(f);
    return 0;
}

static void write_file(const char *path, const void *data, size_t size)
{
    FILE *f = fopen(path, "wb");
    if (!f || fwrite(data, 1, size, f) != size || fclose(f) != 0)
        fprintf(stderr, "cannot write %s\n", path);
}

/* The frozen stream at mwv, decoded by us, must give the frozen frames. */
static void check_frozen_decode(const char *name, const char *mwv, const char *frames,
                                const mw_anim *a)
{
    uint8_t *gold = NULL, *gframes = NULL;
    size_t gsize = 0, fsize = 0;
    CHECKF(read_file(mwv, &gold, &gsize) == 0, "%s: missing (regenerate as the header says)", mwv);
    CHECKF(read_file(frames, &gframes, &fsize) == 0, "%s: missing", frames);
    if (gold) {
        pktlist frozen = {0};
        size_t at = 0;
        while (at < gsize) {
            const uint8_t *payload;
            size_t n, used;
            if (mw_record_parse(gold + at, gsize - at, &payload, &n, &used) != MW_OK)
                break;
            mw_packet p = {0};
            p.data = payload;
            p.size = n;
            pktlist_push(&frozen, &p);
            at += used;
        }
        CHECK(at == gsize);
        size_t nvals = (size_t)a->num_vertices * 3 * a->num_frames;
        float *out = calloc(nvals, sizeof(float));
        uint64_t nf = 0;
        CHECK(decode_packets(&frozen, frozen.n, MW_FRAME_COMPLETE, out, a->num_frames,
                             a->num_vertices, &nf) == 0);
        CHECK(nf == a->num_frames);
        CHECKF(gframes && fsize == nvals * sizeof(float) &&
                   memcmp(gframes, out, fsize) == 0,
               "%s: the frozen stream no longer decodes to the frozen frames", name);
        free(out);
        pktlist_free(&frozen);
    }
    free(gold);
    free(gframes);
}

static void golden_paths(const char *dir, const char *name, char *mwv, char *frames, size_t len)
{
    const char *src = getenv("MESHWAVE_SOURCE");
    snprintf(mwv, len, "%s/tests/golden/%s%s.mwv", src ? src : "..", dir, name);
    snprintf(frames, len, "%s/tests/golden/%s%s.f32", src ? src : "..", dir, name);
}

static void golden_case(const char *name, const mw_encoder_settings *s, const mw_anim *a,
                        int update)
{
    char mwv[1024], frames[1024];
    golden_paths("", name, mwv, frames, sizeof(mwv));

    pktlist pk = {0};
    CHECK(encode_anim(s, a, &pk) == 0);
    size_t len = 0;
    for (size_t i = 0; i < pk.n; i++)
        len += pk.size[i] + MW_RECORD_OVERHEAD;
    uint8_t *file = malloc(len);
    size_t pos = 0;
    for (size_t i = 0; i < pk.n; i++) {
        mw_record_write(file + pos, pk.data[i], pk.size[i]);
        pos += pk.size[i] + MW_RECORD_OVERHEAD;
    }
    if (update) {
        size_t nvals = (size_t)a->num_vertices * 3 * a->num_frames;
        float *out = calloc(nvals, sizeof(float));
        uint64_t nf;
        CHECK(decode_packets(&pk, pk.n, MW_FRAME_COMPLETE, out, a->num_frames, a->num_vertices, &nf) == 0);
        write_file(mwv, file, len);
        write_file(frames, out, nvals * sizeof(float));
        printf("%s: wrote %s and %s\n", name, mwv, frames);
        free(out);
    }
    uint8_t *gold = NULL;
    size_t gsize = 0;
    if (read_file(mwv, &gold, &gsize) == 0)
        CHECKF(gsize == len && memcmp(gold, file, len) == 0,
               "%s: the encoder no longer writes the frozen stream (%zu bytes now, %zu frozen)",
               name, len, gsize);
    /* Decode the frozen stream itself, not ours. */
    check_frozen_decode(name, mwv, frames, a);
    free(gold);
    free(file);
    pktlist_free(&pk);
}

/* Streams of an earlier format version, frozen when it was current (same
 * input and settings as today's cases): never regenerated, they must still
 * decode bit for bit. */
/* CRC-32/ISO-HDLC of "123456789" is 0xCBF43926 (the catalogue's check
 * value); records carry it, RTP names headers by it. */
static void check_crc32(void)
{
    CHECK(mw_crc32((const uint8_t *)"123456789", 9) == 0xCBF43926u);
    CHECK(mw_crc32(NULL, 0) == 0);
    uint8_t rec[3 + MW_RECORD_OVERHEAD];
    mw_record_write(rec, (const uint8_t *)"abc", 3);
    CHECK(rec[9] == 0xC2 && rec[10] == 0x41 && rec[11] == 0x24 && rec[12] == 0x35);
}

static void old_version_case(const char *dir, const char *name, int version, const mw_anim *a)
{
    char mwv[1024], frames[1024];
    golden_paths(dir, name, mwv, frames, sizeof(mwv));
    uint8_t *gold = NULL;
    size_t gsize = 0;
    if (read_file(mwv, &gold, &gsize) == 0 && gsize > MW_RECORD_OVERHEAD + 9)
        CHECKF(gold[6 + 9] == version, "%s: not a version %d stream", mwv, version);
    free(gold);
    check_frozen_decode(name, mwv, frames, a);
}

int main(void)
{
    int update = getenv("MESHWAVE_UPDATE_GOLDEN") && *getenv("MESHWAVE_UPDATE_GOLDEN") == '1';
    mw_anim a;
    check_crc32();
    make_input(&a);
    mw_encoder_settings s;
    mw_encoder_default_settings(&s);
    s.packet_bytes = 256;
    golden_case("default", &s, &a, update);
    s.segment_frames = 16;
    s.order = MW_ORDER_PROGRESSIVE;
    golden_case("default-segments-progressive", &s, &a, update);
    mw_encoder_default_settings(&s);
    s.packet_bytes = 256;
    s.effort = 1;
    golden_case("default-effort1", &s, &a, update);
    mw_encoder_paper_settings(&s);
    s.packet_bytes = 256;
    golden_case("paper", &s, &a, update);
    static const char *const old[] = {"default", "default-segments-progressive",
                                       "default-effort1", "paper"};
    for (size_t i = 0; i < sizeof(old) / sizeof(old[0]); i++) {
        old_version_case("v1/", old[i], 1, &a);
        old_version_case("v2/", old[i], 2, &a);
        old_version_case("v3/", old[i], 3, &a);
    }
    mw_anim_free(&a);
    return check_done();
}
