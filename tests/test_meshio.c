/*
 * meshio: PC2, MDD, OBJ and OBJ sequences. Round trips through files in the
 * build directory, files built byte by byte here (not by the library's
 * writers), every kind of malformed input we reject, and the real data in
 * MESHWAVE_DATA when it is there.
 */
#define _POSIX_C_SOURCE 200809L
#include <errno.h>
#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/resource.h>
#include <sys/stat.h>
#include <unistd.h>

#include "check.h"
#include "meshwave/meshio.h"
#include "meshwave/meshwave.h"

#define TMP "meshio-tmp"

/* ---- helpers ------------------------------------------------------------- */

static uint32_t rng_state;

static uint32_t rng(void)
{
    rng_state = rng_state * 1664525u + 1013904223u;
    return rng_state >> 8;
}

/* A small animation whose floats cover signs, magnitudes and odd bit patterns. */
static void synth(mw_anim *a, uint32_t nv, uint32_t nf, uint32_t nt, uint32_t seed)
{
    int r = mw_anim_alloc(a, nv, nf, nt);
    if (r != MW_OK) {
        fprintf(stderr, "mw_anim_alloc failed: %d\n", r);
        exit(1);
    }
    rng_state = seed;
    for (size_t i = 0; i < (size_t)nv * nf * 3; i++) {
        float x = ((float)rng() / (float)(1u << 24) - 0.5f) * 10.0f;
        switch (i % 11) {
        case 3: x *= 1e-20f; break;
        case 7: x *= 1e12f; break;
        case 9: x = (float)(1.0 / 3.0) * (float)(i + 1); break;
        default: break;
        }
        a->positions[i] = x;
    }
    if (nf > 1 && nv > 0)
        a->positions[(size_t)nv * 3] = -0.0f;
    for (uint32_t t = 0; t < nt; t++)
        for (int k = 0; k < 3; k++)
            a->triangles[t * 3 + k] = (t + (uint32_t)k) % nv;
}

static int same_bits(const mw_anim *a, const mw_anim *b)
{
    return a->num_vertices == b->num_vertices && a->num_frames == b->num_frames &&
           a->positions && b->positions &&
           memcmp(a->positions, b->positions,
                  (size_t)a->num_vertices * a->num_frames * 3 * sizeof(float)) == 0;
}

/* Equal up to the rounding of %.9g, which for a float should be none. */
static int close_floats(const mw_anim *a, const mw_anim *b)
{
    if (a->num_vertices != b->num_vertices || a->num_frames != b->num_frames)
        return 0;
    for (size_t i = 0; i < (size_t)a->num_vertices * a->num_frames * 3; i++) {
        double x = a->positions[i], y = b->positions[i];
        if (fabs(x - y) > 1.2e-7 * fabs(x))
            return 0;
    }
    return 1;
}

static int same_triangles(const mw_anim *a, const mw_anim *b)
{
    if (a->num_triangles != b->num_triangles)
        return 0;
    if (a->num_triangles == 0)
        return 1;
    return a->triangles && b->triangles &&
           memcmp(a->triangles, b->triangles, (size_t)a->num_triangles * 12) == 0;
}

static uint8_t *slurp(const char *path, size_t *size)
{
    FILE *f = fopen(path, "rb");
    *size = 0;
    if (!f)
        return NULL;
    size_t cap = 1 << 16, len = 0;
    uint8_t *buf = malloc(cap);
    size_t got;
    while (buf && (got = fread(buf + len, 1, cap - len, f)) > 0) {
        len += got;
        if (len == cap)
            buf = realloc(buf, cap *= 2);
    }
    fclose(f);
    *size = len;
    return buf;
}

static int spit(const char *path, const void *data, size_t size)
{
    FILE *f = fopen(path, "wb");
    if (!f)
        return 0;
    int ok = fwrite(data, 1, size, f) == size;
    return fclose(f) == 0 && ok;
}

static int has(const mw_io_error *e, const char *s)
{
    return strstr(e->message, s) != NULL;
}

#define CHECK_ERR(call, code, e, needle)                                                  \
    do {                                                                                  \
        int r_ = (call);                                                                  \
        CHECKF(r_ == (code), "%s returned %d, want %d (%s)", #call, r_, code, (e).message); \
        CHECKF(has(&(e), needle), "message '%s' lacks '%s'", (e).message, needle);        \
    } while (0)

static void put_u32(uint8_t *p, uint32_t v, int be)
{
    for (int i = 0; i < 4; i++)
        p[be ? 3 - i : i] = (uint8_t)(v >> (8 * i));
}

static void put_f32(uint8_t *p, float f, int be)
{
    uint32_t u;
    memcpy(&u, &f, 4);
    put_u32(p, u, be);
}

/* PC2 bytes built here, independently of the library's writer. */
static size_t build_pc2(uint8_t *out, uint32_t nv, uint32_t nf, const float *pos)
{
    memcpy(out, "POINTCACHE2", 12);
    put_u32(out + 12, 1, 0);
    put_u32(out + 16, nv, 0);
    put_f32(out + 20, 0.0f, 0);
    put_f32(out + 24, 1.0f, 0);
    put_u32(out + 28, nf, 0);
    for (size_t i = 0; pos && i < (size_t)nv * nf * 3; i++)
        put_f32(out + 32 + 4 * i, pos[i], 0);
    return 32 + (size_t)nv * nf * 12;
}

static size_t build_mdd(uint8_t *out, uint32_t nv, uint32_t nf, const float *times,
                        const float *pos)
{
    put_u32(out, nf, 1);
    put_u32(out + 4, nv, 1);
    for (uint32_t f = 0; times && f < nf; f++)
        put_f32(out + 8 + 4 * f, times[f], 1);
    size_t body = 8 + (size_t)nf * 4;
    for (size_t i = 0; pos && i < (size_t)nv * nf * 3; i++)
        put_f32(out + body + 4 * i, pos[i], 1);
    return body + (size_t)nv * nf * 12;
}

static void remove_sequence(const char *prefix, const char *suffix, int width)
{
    char name[256];
    for (int i = 0; i < 40; i++) {
        snprintf(name, sizeof name, "%s%0*d%s", prefix, width, i, suffix);
        remove(name);
    }
}

/* ---- mw_anim, kinds, headers ---------------------------------------------- */

static void test_alloc(void)
{
    mw_anim a;
    CHECK(mw_anim_alloc(&a, 0, 3, 0) == MW_EINVAL);
    CHECK(a.positions == NULL);
    CHECK(mw_anim_alloc(&a, 3, 0, 0) == MW_EINVAL);
    /* 2^31 x 2^31 x 12 bytes overflows any size_t: refused, not attempted. */
    CHECK(mw_anim_alloc(&a, 1u << 31, 1u << 31, 0) == MW_EINVAL);
    CHECK(mw_anim_alloc(NULL, 1, 1, 0) == MW_EINVAL);
    CHECK(mw_anim_alloc(&a, 3, 2, 1) == MW_OK);
    CHECK(a.num_vertices == 3 && a.num_frames == 2 && a.num_triangles == 1);
    CHECK(a.positions && a.triangles && a.fps == 0);
    int zero = 1;
    for (int i = 0; i < 18; i++)
        zero &= a.positions[i] == 0.0f;
    for (int i = 0; i < 3; i++)
        zero &= a.triangles[i] == 0;
    CHECK(zero);
    mw_anim_free(&a);
    CHECK(a.positions == NULL && a.triangles == NULL && a.num_vertices == 0);
    mw_anim_free(&a); /* a zeroed animation */
    mw_anim_free(NULL);
    CHECK(mw_anim_alloc(&a, 2, 2, 0) == MW_OK);
    CHECK(a.triangles == NULL);
    mw_anim_free(&a);

    mw_io_limits l;
    mw_io_default_limits(&l);
    CHECK(l.max_vertices == 1u << 24 && l.max_frames == 1u << 24);
    CHECK(l.max_triangles == 1u << 25 && l.max_bytes == (uint64_t)16 << 30);
}

static void test_kinds(void)
{
    static const struct {
        const char *path;
        mw_file_kind kind;
    } cases[] = {
        {"cow.pc2", MW_FILE_PC2},
        {"dir/COW.PC2", MW_FILE_PC2},
        {"a.Mdd", MW_FILE_MDD},
        {"a.obj", MW_FILE_OBJ},
        {"A.OBJ", MW_FILE_OBJ},
        {"frames/%04d.obj", MW_FILE_OBJ_SEQUENCE},
        {"f%d.OBJ", MW_FILE_OBJ_SEQUENCE},
        {"f_%u.obj", MW_FILE_OBJ_SEQUENCE},
        {"100%%_%03i.obj", MW_FILE_OBJ_SEQUENCE},
        {"50%off.obj", MW_FILE_OBJ},
        {"100%%.obj", MW_FILE_OBJ},
        {"f%04d.pc2", MW_FILE_PC2},
        {"out.mwv", MW_FILE_MWV},
        {"a.txt", MW_FILE_UNKNOWN},
        {"noext", MW_FILE_UNKNOWN},
        {"dir.pc2/file", MW_FILE_UNKNOWN},
        {"pc2", MW_FILE_UNKNOWN},
        {"a.pc2x", MW_FILE_UNKNOWN},
        {"", MW_FILE_UNKNOWN},
    };
    for (size_t i = 0; i < sizeof cases / sizeof cases[0]; i++)
        CHECKF(mw_file_kind_from_path(cases[i].path) == cases[i].kind, "%s: kind %d, want %d",
               cases[i].path, (int)mw_file_kind_from_path(cases[i].path), (int)cases[i].kind);
    CHECK(mw_file_kind_from_path(NULL) == MW_FILE_UNKNOWN);
}

static void test_headers(void)
{
    /* A PC2 header frozen byte by byte. */
    static const uint8_t pc2_golden[32] = {
        'P', 'O', 'I', 'N', 'T', 'C', 'A', 'C', 'H', 'E', '2', 0,
        1, 0, 0, 0,             /* version */
        0x58, 0x0b, 0, 0,       /* 2904 points */
        0, 0, 0x80, 0x3f,       /* startFrame 1.0 */
        0, 0, 0, 0x3f,          /* sampleRate 0.5 */
        0xcc, 0, 0, 0,          /* 204 samples */
    };
    uint8_t buf[64];
    memset(buf, 0xee, sizeof buf);
    CHECK(mw_pc2_write_header(buf, 2904, 204, 1.0f, 0.5f) == 32);
    CHECK(memcmp(buf, pc2_golden, 32) == 0);
    CHECK(buf[32] == 0xee);
    mw_cache_header h;
    memset(&h, 0x55, sizeof h);
    CHECK(mw_pc2_parse_header(pc2_golden, 32, &h) == MW_OK);
    CHECK(h.num_vertices == 2904 && h.num_frames == 204);
    CHECK(h.header_bytes == 32 && h.frame_bytes == 2904 * 12);
    CHECK(h.start_frame == 1.0f && h.sample_rate == 0.5f && h.big_endian == 0);
    for (size_t n = 0; n < 32; n++)
        CHECKF(mw_pc2_parse_header(pc2_golden, n, &h) == MW_EAGAIN, "pc2 header of %zu bytes",
               n);
    memcpy(buf, pc2_golden, 32);
    buf[3] = 'X';
    CHECK(mw_pc2_parse_header(buf, 4, &h) == MW_EFORMAT); /* the magic fails early */
    CHECK(mw_pc2_parse_header(buf, 32, &h) == MW_EFORMAT);
    memcpy(buf, pc2_golden, 32);
    buf[12] = 2;
    CHECK(mw_pc2_parse_header(buf, 32, &h) == MW_EFORMAT);
    memcpy(buf, pc2_golden, 32);
    put_u32(buf + 16, 0, 0);
    CHECK(mw_pc2_parse_header(buf, 32, &h) == MW_EFORMAT);
    put_u32(buf + 16, 0x80000000u, 0);
    CHECK(mw_pc2_parse_header(buf, 32, &h) == MW_EFORMAT);
    put_u32(buf + 16, 5, 0);
    put_u32(buf + 28, 0xffffffffu, 0);
    CHECK(mw_pc2_parse_header(buf, 32, &h) == MW_EFORMAT);

    /* MDD: the counts, big-endian; the times are the caller's. */
    static const uint8_t mdd_golden[8] = {0, 0, 0, 0xcc, 0, 0, 0x0b, 0x58};
    memset(buf, 0xee, sizeof buf);
    CHECK(mw_mdd_write_header(buf, 2904, 204) == 8);
    CHECK(memcmp(buf, mdd_golden, 8) == 0);
    memset(&h, 0x55, sizeof h);
    CHECK(mw_mdd_parse_header(mdd_golden, 8, &h) == MW_OK);
    CHECK(h.num_vertices == 2904 && h.num_frames == 204 && h.big_endian == 1);
    CHECK(h.header_bytes == 8 + 204 * 4 && h.frame_bytes == 2904 * 12);
    for (size_t n = 0; n < 8; n++)
        CHECK(mw_mdd_parse_header(mdd_golden, n, &h) == MW_EAGAIN);
    put_u32(buf, 0, 1);
    CHECK(mw_mdd_parse_header(buf, 8, &h) == MW_EFORMAT);
    put_u32(buf, 3, 1);
    put_u32(buf + 4, 0xfffffffeu, 1); /* -2 */
    CHECK(mw_mdd_parse_header(buf, 8, &h) == MW_EFORMAT);

    /* Frame conversion against bytes written out by hand. */
    static const float xyz[6] = {1.0f, -2.5f, 0.0f, 3.0e-39f, 65504.0f, -0.0f};
    static const uint8_t le[24] = {0, 0, 0x80, 0x3f, 0, 0, 0x20, 0xc0, 0, 0, 0, 0,
                                   0xc8, 0xaa, 0x20, 0x00, 0, 0xe0, 0x7f, 0x47, 0, 0, 0, 0x80};
    uint8_t be[24], out[24];
    for (int i = 0; i < 24; i++)
        be[i] = le[(i / 4) * 4 + 3 - i % 4];
    float back[6];
    mw_cache_frame_from_host(xyz, out, 2, 0);
    CHECK(memcmp(out, le, 24) == 0);
    mw_cache_frame_from_host(xyz, out, 2, 1);
    CHECK(memcmp(out, be, 24) == 0);
    mw_cache_frame_to_host(le, back, 2, 0);
    CHECK(memcmp(back, xyz, sizeof xyz) == 0);
    mw_cache_frame_to_host(be, back, 2, 1);
    CHECK(memcmp(back, xyz, sizeof xyz) == 0);
    /* In place, as the file readers do. */
    float inplace[6];
    memcpy(inplace, be, 24);
    mw_cache_frame_to_host((const uint8_t *)inplace, inplace, 2, 1);
    CHECK(memcmp(inplace, xyz, sizeof xyz) == 0);
}

/* ---- round trips ------------------------------------------------------------ */

static void test_pc2_roundtrip(void)
{
    mw_anim a, b, c;
    synth(&a, 7, 5, 4, 1);
    mw_io_error e = {{0}};
    CHECK(mw_anim_write(&a, TMP "/rt.pc2", 1, &e) == MW_OK);
    size_t size;
    uint8_t *bytes = slurp(TMP "/rt.pc2", &size);
    CHECK(bytes && size == 32 + 7 * 5 * 12);
    /* The file, byte for byte, is what the format says. */
    uint8_t *want = malloc(32 + 7 * 5 * 12);
    build_pc2(want, 7, 5, a.positions);
    CHECK(bytes && memcmp(bytes, want, size) == 0);
    free(want);

    CHECK(mw_anim_read(&b, TMP "/rt.pc2", NULL, NULL, &e) == MW_OK);
    CHECK(same_bits(&a, &b));
    CHECK(b.num_triangles == 0 && b.triangles == NULL);
    CHECK(b.fps == 0);
    mw_anim_free(&b);

    CHECK(mw_pc2_read_memory(&c, bytes, size, NULL, "rt", &e) == MW_OK);
    CHECK(same_bits(&a, &c));
    mw_anim_free(&c);
    free(bytes);

    /* The topology written beside it comes back as the triangles. */
    CHECKF(mw_anim_read(&b, TMP "/rt.pc2", TMP "/rt.obj", NULL, &e) == MW_OK, "%s", e.message);
    CHECK(same_bits(&a, &b));
    CHECK(same_triangles(&a, &b));
    mw_anim_free(&b);

    /* Without write_topology nothing is written beside it. */
    remove(TMP "/rt2.obj");
    CHECK(mw_anim_write(&a, TMP "/rt2.pc2", 0, &e) == MW_OK);
    FILE *f = fopen(TMP "/rt2.obj", "rb");
    CHECK(f == NULL);
    if (f)
        fclose(f);
    mw_anim_free(&a);
}

static void test_mdd_roundtrip(void)
{
    static const double rates[] = {0, 25, 30, 12.5, 60, 30000.0 / 1001.0, 24000.0 / 1001.0};
    for (size_t i = 0; i < sizeof rates / sizeof rates[0]; i++) {
        mw_anim a, b;
        synth(&a, 6, 9, 3, 100 + (uint32_t)i);
        a.fps = rates[i];
        mw_io_error e = {{0}};
        CHECK(mw_anim_write(&a, TMP "/rt.mdd", 1, &e) == MW_OK);
        size_t size;
        uint8_t *bytes = slurp(TMP "/rt.mdd", &size);
        CHECK(bytes && size == 8 + 9 * 4 + 6 * 9 * 12);
        double fps = rates[i] ? rates[i] : 25.0;
        float times[9];
        for (int f = 0; f < 9; f++)
            times[f] = (float)(f / fps);
        uint8_t *want = malloc(8 + 9 * 4 + 6 * 9 * 12);
        build_mdd(want, 6, 9, times, a.positions);
        CHECKF(bytes && memcmp(bytes, want, size) == 0, "mdd bytes at %g fps", rates[i]);
        free(want);
        free(bytes);
        CHECK(mw_anim_read(&b, TMP "/rt.mdd", TMP "/rt.obj", NULL, &e) == MW_OK);
        CHECK(same_bits(&a, &b));
        CHECK(same_triangles(&a, &b));
        CHECKF(fabs(b.fps - fps) <= 1e-9 * fps, "fps %.12g, want %.12g", b.fps, fps);
        mw_anim_free(&a);
        mw_anim_free(&b);
    }
    /* One frame has no spacing to derive a rate from. */
    mw_anim a, b;
    synth(&a, 4, 1, 0, 7);
    mw_io_error e;
    CHECK(mw_anim_write(&a, TMP "/one.mdd", 0, &e) == MW_OK);
    CHECK(mw_anim_read(&b, TMP "/one.mdd", NULL, NULL, &e) == MW_OK);
    CHECK(same_bits(&a, &b) && b.fps == 0);
    mw_anim_free(&a);
    mw_anim_free(&b);
}

static void test_cross_format(void)
{
    mw_anim a, b, c;
    synth(&a, 11, 6, 0, 42);
    mw_io_error e;
    CHECK(mw_anim_write(&a, TMP "/x1.pc2", 0, &e) == MW_OK);
    CHECK(mw_anim_read(&b, TMP "/x1.pc2", NULL, NULL, &e) == MW_OK);
    CHECK(mw_anim_write(&b, TMP "/x2.mdd", 0, &e) == MW_OK);
    mw_anim_free(&b);
    CHECK(mw_anim_read(&b, TMP "/x2.mdd", NULL, NULL, &e) == MW_OK);
    CHECK(b.fps == 25);
    CHECK(mw_anim_write(&b, TMP "/x3.pc2", 0, &e) == MW_OK);
    CHECK(mw_anim_read(&c, TMP "/x3.pc2", NULL, NULL, &e) == MW_OK);
    CHECK(same_bits(&a, &c));
    size_t s1, s3;
    uint8_t *f1 = slurp(TMP "/x1.pc2", &s1), *f3 = slurp(TMP "/x3.pc2", &s3);
    CHECK(f1 && f3 && s1 == s3 && memcmp(f1, f3, s1) == 0);
    free(f1);
    free(f3);
    mw_anim_free(&a);
    mw_anim_free(&b);
    mw_anim_free(&c);
}

static void test_obj_roundtrip(void)
{
    mw_anim a, b;
    synth(&a, 9, 3, 7, 5);
    mw_io_error e;
    CHECK(mw_anim_write(&a, TMP "/rt1.obj", 0, &e) == MW_OK);
    CHECK(mw_anim_read(&b, TMP "/rt1.obj", NULL, NULL, &e) == MW_OK);
    CHECK(b.num_frames == 1 && b.num_vertices == 9);
    a.num_frames = 1; /* an OBJ holds frame 0 */
    CHECK(close_floats(&a, &b));
    CHECK(same_triangles(&a, &b));
    mw_anim_free(&a);
    mw_anim_free(&b);
}

static void test_sequence(void)
{
    mw_anim a, b;
    mw_io_error e;
    synth(&a, 4, 5, 2, 9);

    /* Plain round trip, frames from 0. */
    remove_sequence(TMP "/seq_", ".obj", 3);
    CHECK(mw_anim_write(&a, TMP "/seq_%03d.obj", 0, &e) == MW_OK);
    FILE *f = fopen(TMP "/seq_004.obj", "rb");
    CHECK(f != NULL);
    if (f)
        fclose(f);
    f = fopen(TMP "/seq_005.obj", "rb");
    CHECK(f == NULL);
    if (f)
        fclose(f);
    CHECKF(mw_anim_read(&b, TMP "/seq_%03d.obj", NULL, NULL, &e) == MW_OK, "%s", e.message);
    CHECK(b.num_frames == 5);
    CHECK(close_floats(&a, &b));
    CHECK(same_triangles(&a, &b));
    mw_anim_free(&b);

    /* A sequence that starts at 1. */
    remove_sequence(TMP "/s1_", ".obj", 0);
    CHECK(mw_anim_write(&a, TMP "/s1_%d.obj", 0, &e) == MW_OK);
    CHECK(remove(TMP "/s1_0.obj") == 0);
    CHECK(mw_anim_read(&b, TMP "/s1_%d.obj", NULL, NULL, &e) == MW_OK);
    CHECK(b.num_frames == 4);
    if (b.num_frames == 4) {
        mw_anim tail = a;
        tail.positions += 4 * 3;
        tail.num_frames = 4;
        CHECK(close_floats(&tail, &b));
    }
    mw_anim_free(&b);

    /* Neither 0 nor 1. */
    CHECK(remove(TMP "/s1_1.obj") == 0);
    CHECK_ERR(mw_anim_read(&b, TMP "/s1_%d.obj", NULL, NULL, &e), MW_EIO, e, "s1_");

    /* A hole in the middle. */
    remove_sequence(TMP "/gap_", ".obj", 2);
    CHECK(mw_anim_write(&a, TMP "/gap_%02d.obj", 0, &e) == MW_OK);
    CHECK(remove(TMP "/gap_02.obj") == 0);
    CHECK_ERR(mw_anim_read(&b, TMP "/gap_%02d.obj", NULL, NULL, &e), MW_EIO, e, "gap_02.obj");
    CHECK(b.positions == NULL);

    /* A frame whose faces changed. */
    remove_sequence(TMP "/chg_", ".obj", 0);
    CHECK(mw_anim_write(&a, TMP "/chg_%d.obj", 0, &e) == MW_OK);
    mw_anim other;
    synth(&other, 4, 1, 2, 9);
    other.triangles[4] = 3;
    CHECK(mw_anim_write(&other, TMP "/chg_2.obj", 0, &e) == MW_OK);
    CHECK_ERR(mw_anim_read(&b, TMP "/chg_%d.obj", NULL, NULL, &e), MW_EFORMAT, e, "chg_2.obj");
    mw_anim_free(&other);
    /* ... or lost a face. */
    synth(&other, 4, 1, 1, 9);
    CHECK(mw_anim_write(&other, TMP "/chg_2.obj", 0, &e) == MW_OK);
    CHECK_ERR(mw_anim_read(&b, TMP "/chg_%d.obj", NULL, NULL, &e), MW_EFORMAT, e, "chg_2.obj");
    mw_anim_free(&other);

    /* A frame with another vertex count. */
    remove_sequence(TMP "/vc_", ".obj", 0);
    CHECK(mw_anim_write(&a, TMP "/vc_%d.obj", 0, &e) == MW_OK);
    synth(&other, 3, 1, 2, 9);
    CHECK(mw_anim_write(&other, TMP "/vc_3.obj", 0, &e) == MW_OK);
    CHECK_ERR(mw_anim_read(&b, TMP "/vc_%d.obj", NULL, NULL, &e), MW_EFORMAT, e, "vc_3.obj");
    mw_anim_free(&other);

    /* Patterns that are not one integer conversion never reach printf. */
    static const char *bad[] = {TMP "/b_%d_%d.obj", TMP "/b_%s%d.obj", TMP "/b_%n%d.obj",
                                TMP "/b_%-3d.obj", TMP "/b_%ld.obj", TMP "/b_%.3d.obj"};
    for (size_t i = 0; i < sizeof bad / sizeof bad[0]; i++) {
        CHECKF(mw_file_kind_from_path(bad[i]) == MW_FILE_OBJ_SEQUENCE, "%s", bad[i]);
        CHECK_ERR(mw_anim_read(&b, bad[i], NULL, NULL, &e), MW_EINVAL, e, bad[i]);
        CHECK_ERR(mw_anim_write(&a, bad[i], 0, &e), MW_EINVAL, e, bad[i]);
    }

    /* %% is a literal percent sign. */
    remove(TMP "/lit_%_0.obj");
    CHECK(mw_anim_write(&a, TMP "/lit_%%_%d.obj", 0, &e) == MW_OK);
    f = fopen(TMP "/lit_%_0.obj", "rb");
    CHECK(f != NULL);
    if (f)
        fclose(f);
    CHECK(mw_anim_read(&b, TMP "/lit_%%_%d.obj", NULL, NULL, &e) == MW_OK);
    CHECK(b.num_frames == 5);
    mw_anim_free(&b);
    remove_sequence(TMP "/lit_%_", ".obj", 0);
    mw_anim_free(&a);
}

/* ---- OBJ parsing -------------------------------------------------------------- */

static void test_obj_parse(void)
{
    static const char text[] =
        "# a comment\n"
        "mtllib x.mtl\n"
        "o thing\n"
        "v 0 0 0\n"
        "v 1.5 -2.5e1 .25 1.0\n"         /* with w */
        "v\t1\t1\t0   # trailing comment\n"
        "v 0 1 0 0.5 0.5 0.5\r\n"       /* with colours, CRLF */
        "vt 0 0\n"
        "vn 0 0 1\n"
        "\n"
        "   \n"
        "g grp\n"
        "usemtl m\n"
        "s off\n"
        "f 1/1/1 2/1/1 3/1/1\n"
        "f 1//1 3//1 4//1\n"
        "f -4 -2 -1\n"
        "f 1 2 3 4\r\n"                  /* a quad: two triangles */
        "\tf\t1/1\t2/1\t4/1 \n"
        "v 5 5 5\n"
        "f 1 2 3 4 5"                    /* a pentagon, no final newline */;
    static const uint32_t want[] = {0, 1, 2, 0, 2, 3, 0, 2, 3, 0, 1, 2, 0, 2, 3,
                                    0, 1, 3, 0, 1, 2, 0, 2, 3, 0, 3, 4};
    static const float pos[] = {0, 0, 0, 1.5f, -25, 0.25f, 1, 1, 0, 0, 1, 0, 5, 5, 5};
    mw_anim a;
    mw_io_error e;
    CHECKF(mw_obj_read_memory(&a, text, strlen(text), NULL, "mem.obj", &e) == MW_OK, "%s",
           e.message);
    CHECK(a.num_vertices == 5 && a.num_frames == 1);
    CHECK(a.num_triangles == sizeof want / sizeof want[0] / 3);
    if (a.num_triangles == sizeof want / sizeof want[0] / 3)
        CHECK(memcmp(a.triangles, want, sizeof want) == 0);
    if (a.num_vertices == 5)
        CHECK(memcmp(a.positions, pos, sizeof pos) == 0);
    mw_anim_free(&a);

    /* Text that is not NUL-terminated: only size bytes count. */
    static const char cut[] = "v 1 2 3\nv 4 5 6\nv 7 8 9\nf 1 2 3\nv garbage";
    CHECK(mw_obj_read_memory(&a, cut, strlen(cut) - 10, NULL, "cut", &e) == MW_OK);
    CHECK(a.num_vertices == 3 && a.num_triangles == 1 && a.positions[8] == 9.0f);
    mw_anim_free(&a);

    /* A UTF-8 byte order mark. */
    static const char bom[] = "\xef\xbb\xbfv 1 2 3\nv 4 5 6\nv 7 8 9\nf 3 2 1\n";
    CHECK(mw_obj_read_memory(&a, bom, strlen(bom), NULL, "bom", &e) == MW_OK);
    CHECK(a.num_vertices == 3 && a.num_triangles == 1 && a.triangles[0] == 2);
    mw_anim_free(&a);

    /* Vertices only: no triangles. */
    CHECK(mw_obj_read_memory(&a, "v 1 2 3\n", 8, NULL, "pts", &e) == MW_OK);
    CHECK(a.num_vertices == 1 && a.num_triangles == 0 && a.triangles == NULL);
    mw_anim_free(&a);
}

static void test_obj_errors(void)
{
    static const struct {
        const char *text;
        int code;
        const char *needle;
    } cases[] = {
        {"v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 4\n", MW_EFORMAT, "line 4"},
        {"v 0 0 0\nv 1 0 0\nv 0 1 0\nf 0 1 2\n", MW_EFORMAT, "line 4"},
        {"v 0 0 0\nv 1 0 0\nv 0 1 0\nf -1 -2 -4\n", MW_EFORMAT, "line 4"},
        {"v 0 0 0\nv 1 0 0\nf -1 -2 -3\nv 0 1 0\n", MW_EFORMAT, "line 3"},
        {"v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 99999999999999999999\n", MW_EFORMAT, "line 4"},
        {"v 1.0 abc 2\n", MW_EFORMAT, "line 1"},
        {"v 0 0 0\nv 1.0 2.0x 3\n", MW_EFORMAT, "line 2"},
        {"v nan 0 0\n", MW_EFORMAT, "line 1"},
        {"v 0 inf 0\n", MW_EFORMAT, "line 1"},
        {"v 1e50 0 0\n", MW_EFORMAT, "line 1"},
        {"v 1,5 0 0\n", MW_EFORMAT, "line 1"},
        {"v 1 2\n", MW_EFORMAT, "line 1"},
        {"v 0 0 0\nv 1 0 0\nf 1 2\n", MW_EFORMAT, "line 3"},
        {"v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1/ 2 3\n", MW_EFORMAT, "line 4"},
        {"v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1/a 2 3\n", MW_EFORMAT, "line 4"},
        {"v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1/1/ 2 3\n", MW_EFORMAT, "line 4"},
        {"v 0 0 0\nv 1 0 0\nv 0 1 0\nf a 2 3\n", MW_EFORMAT, "line 4"},
        {"v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1.5 2 3\n", MW_EFORMAT, "line 4"},
        {"", MW_EFORMAT, "no vertices"},
        {"# nothing\n\n", MW_EFORMAT, "no vertices"},
        {"f 1 2 3\n", MW_EFORMAT, "mem.obj"},
        {"v 0 0 0\n\x01\x02\x03\n", MW_EFORMAT, "line 2"},
        {"v 0 0 0\n3 4 5\n", MW_EFORMAT, "line 2"},
    };
    for (size_t i = 0; i < sizeof cases / sizeof cases[0]; i++) {
        mw_anim a;
        mw_io_error e = {{0}};
        int r = mw_obj_read_memory(&a, cases[i].text, strlen(cases[i].text), NULL, "mem.obj",
                                   &e);
        CHECKF(r == cases[i].code, "case %zu: %d, want %d (%s)", i, r, cases[i].code,
               e.message);
        CHECKF(has(&e, cases[i].needle) && has(&e, "mem.obj"), "case %zu: message '%s'", i,
               e.message);
        CHECK(a.positions == NULL);
    }
    /* A NUL inside the text. */
    mw_anim a;
    mw_io_error e;
    static const char nul[] = "v 0 0 0\nv 1\0 0 0\n";
    CHECK_ERR(mw_obj_read_memory(&a, nul, sizeof nul - 1, NULL, "nul.obj", &e), MW_EFORMAT, e,
              "nul.obj");
    /* Limits. */
    mw_io_limits l;
    mw_io_default_limits(&l);
    l.max_vertices = 2;
    static const char tri[] = "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\nf 3 2 1\n";
    CHECK_ERR(mw_obj_read_memory(&a, tri, strlen(tri), &l, "lim.obj", &e), MW_ELIMIT, e,
              "lim.obj");
    mw_io_default_limits(&l);
    l.max_triangles = 1;
    CHECK_ERR(mw_obj_read_memory(&a, tri, strlen(tri), &l, "lim.obj", &e), MW_ELIMIT, e,
              "lim.obj");
    /* Through a file: the message names the file. */
    CHECK(spit(TMP "/bad.obj", cases[0].text, strlen(cases[0].text)));
    CHECK_ERR(mw_anim_read(&a, TMP "/bad.obj", NULL, NULL, &e), MW_EFORMAT, e, "bad.obj");
    remove(TMP "/missing.obj");
    CHECK_ERR(mw_anim_read(&a, TMP "/missing.obj", NULL, NULL, &e), MW_EIO, e, "missing.obj");
}

/* ---- malformed point caches -------------------------------------------------- */

enum { CV = 3, CF = 4 };

static void cache_positions(float *pos)
{
    for (int i = 0; i < CV * CF * 3; i++)
        pos[i] = (float)i * 0.25f - 3.0f;
}

/* Reads bytes both from memory and from a file, expecting the same result. */
static void expect_both(const uint8_t *data, size_t size, int mdd, const mw_io_limits *l,
                        int code, const char *needle, const char *what)
{
    mw_anim a;
    mw_io_error e = {{0}};
    const char *path = mdd ? TMP "/bad.mdd" : TMP "/bad.pc2";
    int r = mdd ? mw_mdd_read_memory(&a, data, size, l, "mem", &e)
                : mw_pc2_read_memory(&a, data, size, l, "mem", &e);
    CHECKF(r == code, "%s (memory, %zu bytes): %d, want %d (%s)", what, size, r, code,
           e.message);
    CHECKF(code == MW_OK || (has(&e, needle) && has(&e, "mem")),
           "%s (memory): message '%s' lacks '%s'", what, e.message, needle);
    if (r == MW_OK)
        mw_anim_free(&a);
    else
        CHECK(a.positions == NULL);
    CHECK(spit(path, data, size));
    r = mw_anim_read(&a, path, NULL, l, &e);
    CHECKF(r == code, "%s (file, %zu bytes): %d, want %d (%s)", what, size, r, code, e.message);
    CHECKF(code == MW_OK || (has(&e, needle) && has(&e, path)),
           "%s (file): message '%s' lacks '%s'", what, e.message, needle);
    if (r == MW_OK)
        mw_anim_free(&a);
}

static void test_pc2_malformed(void)
{
    float pos[CV * CF * 3];
    cache_positions(pos);
    uint8_t good[32 + CV * CF * 12 + 16];
    size_t full = build_pc2(good, CV, CF, pos);
    memset(good + full, 0x7f, 16);

    /* The good file reads, with exactly these floats. */
    mw_anim a;
    mw_io_error e;
    CHECK(mw_pc2_read_memory(&a, good, full, NULL, "good", &e) == MW_OK);
    CHECK(a.num_vertices == CV && a.num_frames == CF && a.positions &&
          memcmp(a.positions, pos, sizeof pos) == 0);
    mw_anim_free(&a);

    /* Every truncation that matters: inside the magic, the counts, frame 0,
     * between frames, one byte short. */
    const size_t cuts[] = {0, 1, 11, 12, 15, 16, 20, 27, 31, 32, 33, 32 + 35, 32 + 36,
                           32 + 36 + 5, 32 + 72, full - 12, full - 1};
    for (size_t i = 0; i < sizeof cuts / sizeof cuts[0]; i++) {
        char needle[64];
        if (cuts[i] < 32)
            snprintf(needle, sizeof needle, "truncated header");
        else
            snprintf(needle, sizeof needle, "truncated: %zu of %d frames",
                     (cuts[i] - 32) / (CV * 12), CF);
        expect_both(good, cuts[i], 0, NULL, MW_EFORMAT, needle, "pc2 truncation");
    }
    /* Trailing bytes: the frames the header says. */
    expect_both(good, full + 7, 0, NULL, MW_OK, "", "pc2 trailing bytes");
    CHECK(mw_pc2_read_memory(&a, good, full + 16, NULL, "trail", &e) == MW_OK);
    CHECK(a.num_frames == CF && memcmp(a.positions, pos, sizeof pos) == 0);
    mw_anim_free(&a);

    uint8_t bad[sizeof good];
    memcpy(bad, good, full);
    bad[10] = '3';
    expect_both(bad, full, 0, NULL, MW_EFORMAT, "magic", "pc2 magic");
    memcpy(bad, "POINTCACHE2 ", 12); /* the NUL is part of the magic */
    expect_both(bad, full, 0, NULL, MW_EFORMAT, "magic", "pc2 magic NUL");
    memcpy(bad, good, full);
    put_u32(bad + 12, 2, 0);
    expect_both(bad, full, 0, NULL, MW_EFORMAT, "version", "pc2 version");

    static const struct {
        uint32_t nv, nf;
        int code;
    } counts[] = {
        {0, CF, MW_EFORMAT},
        {CV, 0, MW_EFORMAT},
        {0xffffffffu, CF, MW_EFORMAT},       /* -1 */
        {0x80000000u, 1, MW_EFORMAT},        /* 2^31 vertices */
        {CV, 0x80000000u, MW_EFORMAT},
        {(1u << 24) + 1, 1, MW_ELIMIT},      /* past max_vertices */
        {1, (1u << 24) + 1, MW_ELIMIT},      /* past max_frames */
        {1u << 20, 1u << 14, MW_ELIMIT},     /* 192 GiB of positions */
        {0x7fffffffu, 0x7fffffffu, MW_ELIMIT},
    };
    for (size_t i = 0; i < sizeof counts / sizeof counts[0]; i++) {
        memcpy(bad, good, full);
        put_u32(bad + 16, counts[i].nv, 0);
        put_u32(bad + 28, counts[i].nf, 0);
        expect_both(bad, full, 0, NULL, counts[i].code, "", "pc2 counts");
    }
    mw_io_limits l;
    mw_io_default_limits(&l);
    l.max_vertices = CV - 1;
    expect_both(good, full, 0, &l, MW_ELIMIT, "limit", "pc2 max_vertices");
    mw_io_default_limits(&l);
    l.max_frames = CF - 1;
    expect_both(good, full, 0, &l, MW_ELIMIT, "limit", "pc2 max_frames");
    mw_io_default_limits(&l);
    l.max_bytes = CV * CF * 12 - 1;
    expect_both(good, full, 0, &l, MW_ELIMIT, "limit", "pc2 max_bytes");
    l.max_bytes = CV * CF * 12;
    expect_both(good, full, 0, &l, MW_OK, "", "pc2 max_bytes exact");

    /* Non-finite positions, with the frame and vertex named. */
    float p2[CV * CF * 3];
    memcpy(p2, pos, sizeof pos);
    p2[(2 * CV + 1) * 3 + 2] = NAN;
    build_pc2(bad, CV, CF, p2);
    expect_both(bad, full, 0, NULL, MW_EFORMAT, "frame 2 vertex 1", "pc2 NaN");
    memcpy(p2, pos, sizeof pos);
    p2[(0 * CV + 2) * 3 + 0] = -INFINITY;
    build_pc2(bad, CV, CF, p2);
    expect_both(bad, full, 0, NULL, MW_EFORMAT, "frame 0 vertex 2", "pc2 infinity");
}

static void test_mdd_malformed(void)
{
    float pos[CV * CF * 3];
    cache_positions(pos);
    const float times[CF] = {0.0f, 0.04f, 0.08f, 0.12f};
    uint8_t good[8 + CF * 4 + CV * CF * 12 + 16];
    size_t full = build_mdd(good, CV, CF, times, pos);
    memset(good + full, 0x7f, 16);

    mw_anim a;
    mw_io_error e;
    CHECK(mw_mdd_read_memory(&a, good, full, NULL, "good", &e) == MW_OK);
    CHECK(a.num_vertices == CV && a.num_frames == CF && a.positions &&
          memcmp(a.positions, pos, sizeof pos) == 0);
    CHECK(a.fps == 25);
    mw_anim_free(&a);

    const size_t body = 8 + CF * 4;
    const size_t cuts[] = {0, 3, 4, 7, 8, 9, body - 1, body, body + 1, body + 35, body + 36,
                           full - 1};
    for (size_t i = 0; i < sizeof cuts / sizeof cuts[0]; i++) {
        char needle[64];
        if (cuts[i] < 8)
            snprintf(needle, sizeof needle, "truncated header");
        else if (cuts[i] < body)
            snprintf(needle, sizeof needle, "truncated: %zu of %d frame times",
                     (cuts[i] - 8) / 4, CF);
        else
            snprintf(needle, sizeof needle, "truncated: %zu of %d frames",
                     (cuts[i] - body) / (CV * 12), CF);
        expect_both(good, cuts[i], 1, NULL, MW_EFORMAT, needle, "mdd truncation");
    }
    expect_both(good, full + 5, 1, NULL, MW_OK, "", "mdd trailing bytes");

    uint8_t bad[sizeof good];
    static const struct {
        uint32_t nf, nv;
        int code;
    } counts[] = {
        {0, CV, MW_EFORMAT},
        {CF, 0, MW_EFORMAT},
        {0xfffffffbu, CV, MW_EFORMAT},
        {CF, 0x80000000u, MW_EFORMAT},
        {1, (1u << 24) + 1, MW_ELIMIT},
        {(1u << 24) + 1, 1, MW_ELIMIT},
        {1u << 14, 1u << 20, MW_ELIMIT},
    };
    for (size_t i = 0; i < sizeof counts / sizeof counts[0]; i++) {
        memcpy(bad, good, full);
        put_u32(bad, counts[i].nf, 1);
        put_u32(bad + 4, counts[i].nv, 1);
        expect_both(bad, full, 1, NULL, counts[i].code, "", "mdd counts");
    }
    mw_io_limits l;
    mw_io_default_limits(&l);
    l.max_frames = CF - 1;
    expect_both(good, full, 1, &l, MW_ELIMIT, "limit", "mdd max_frames");

    float p2[CV * CF * 3];
    memcpy(p2, pos, sizeof pos);
    p2[(3 * CV + 0) * 3 + 1] = NAN;
    build_mdd(bad, CV, CF, times, p2);
    expect_both(bad, full, 1, NULL, MW_EFORMAT, "frame 3 vertex 0", "mdd NaN");

    /* Uneven or non-increasing times: no rate. */
    const float uneven[CF] = {0.0f, 0.04f, 0.1f, 0.12f};
    build_mdd(bad, CV, CF, uneven, pos);
    CHECK(mw_mdd_read_memory(&a, bad, full, NULL, "uneven", &e) == MW_OK);
    CHECK(a.fps == 0);
    mw_anim_free(&a);
    const float still[CF] = {1.0f, 1.0f, 1.0f, 1.0f};
    build_mdd(bad, CV, CF, still, pos);
    CHECK(mw_mdd_read_memory(&a, bad, full, NULL, "still", &e) == MW_OK);
    CHECK(a.fps == 0);
    mw_anim_free(&a);
    /* Times 1e-30 s apart are even but give no believable rate. */
    const float tiny[CF] = {0.0f, 1e-30f, 2e-30f, 3e-30f};
    build_mdd(bad, CV, CF, tiny, pos);
    CHECK(mw_mdd_read_memory(&a, bad, full, NULL, "tiny", &e) == MW_OK);
    CHECKF(a.fps == 0, "times 1e-30 s apart: fps %g", a.fps);
    mw_anim_free(&a);
    CHECK(mw_mdd_fps_from_times(tiny, CF) == 0);
    const float slow[CF] = {0.0f, 2000.0f, 4000.0f, 6000.0f};
    CHECK(mw_mdd_fps_from_times(slow, CF) == 0); /* 1 / 2000 fps < MW_FPS_MIN */
    /* Times from 1 / fps (Blender starts at its first frame number). */
    const float late[CF] = {1.0f / 30, 2.0f / 30, 3.0f / 30, 4.0f / 30};
    build_mdd(bad, CV, CF, late, pos);
    CHECK(mw_mdd_read_memory(&a, bad, full, NULL, "late", &e) == MW_OK);
    CHECK(a.fps == 30);
    mw_anim_free(&a);
}

/* A header that claims 12 GiB of positions, under the 16 GiB default, in a
 * file of a few bytes: the reader must see the truncation before it
 * allocates. With the address space capped at 2 GiB, a reader that
 * allocated first would fail with MW_ENOMEM instead. */
static void test_no_huge_allocation(void)
{
    struct rlimit old;
    if (getrlimit(RLIMIT_AS, &old) != 0)
        return;
    struct rlimit cap = old;
    cap.rlim_cur = (rlim_t)2 << 30;
    if (old.rlim_cur != RLIM_INFINITY && old.rlim_cur < cap.rlim_cur)
        cap.rlim_cur = old.rlim_cur;
    if (setrlimit(RLIMIT_AS, &cap) != 0)
        return;
    uint8_t pc2[32 + 12], mdd[8 + 4 + 12];
    build_pc2(pc2, 1u << 20, 1u << 10, NULL);
    memset(pc2 + 32, 0, 12);
    build_mdd(mdd, 1u << 20, 1u << 10, NULL, NULL);
    memset(mdd + 8, 0, sizeof mdd - 8);
    expect_both(pc2, sizeof pc2, 0, NULL, MW_EFORMAT, "truncated: 0 of 1024 frames",
                "pc2 huge header");
    expect_both(mdd, sizeof mdd, 1, NULL, MW_EFORMAT, "truncated", "mdd huge header");
    setrlimit(RLIMIT_AS, &old);
}

/* ---- topology, write errors ------------------------------------------------ */

static void test_topology(void)
{
    mw_anim a, b, t;
    mw_io_error e;
    synth(&a, 5, 3, 0, 77);
    CHECK(mw_anim_write(&a, TMP "/topo.pc2", 1, &e) == MW_OK); /* no triangles: no OBJ */
    synth(&t, 4, 1, 2, 78);
    CHECK(mw_anim_write(&t, TMP "/topo4.obj", 0, &e) == MW_OK);
    CHECK_ERR(mw_anim_read(&b, TMP "/topo.pc2", TMP "/topo4.obj", NULL, &e), MW_EFORMAT, e,
              "topo4.obj");
    CHECKF(has(&e, "4 vertices") && has(&e, "has 5") && has(&e, "topo.pc2"), "%s", e.message);
    CHECK(b.positions == NULL);
    mw_anim_free(&t);
    /* The same through MDD and with an OBJ input whose faces get replaced. */
    CHECK(mw_anim_write(&a, TMP "/topo.mdd", 0, &e) == MW_OK);
    CHECK_ERR(mw_anim_read(&b, TMP "/topo.mdd", TMP "/topo4.obj", NULL, &e), MW_EFORMAT, e,
              "4 vertices");
    synth(&t, 5, 1, 3, 79);
    CHECK(mw_anim_write(&t, TMP "/topo5.obj", 0, &e) == MW_OK);
    CHECK(mw_anim_read(&b, TMP "/topo.mdd", TMP "/topo5.obj", NULL, &e) == MW_OK);
    CHECK(same_bits(&a, &b) && same_triangles(&t, &b));
    mw_anim_free(&b);
    remove(TMP "/nothere.obj");
    CHECK_ERR(mw_anim_read(&b, TMP "/topo.pc2", TMP "/nothere.obj", NULL, &e), MW_EIO, e,
              "nothere.obj");
    mw_anim_free(&t);
    mw_anim_free(&a);
}

static void test_write_errors(void)
{
    mw_anim a, b;
    mw_io_error e;
    synth(&a, 5, 3, 2, 3);
    static const char *paths[] = {TMP "/no/such/dir/x.pc2", TMP "/no/such/dir/x.mdd",
                                  TMP "/no/such/dir/x.obj", TMP "/no/such/dir/x%d.obj"};
    for (size_t i = 0; i < sizeof paths / sizeof paths[0]; i++)
        CHECK_ERR(mw_anim_write(&a, paths[i], 0, &e), MW_EIO, e, "no/such/dir/x");
    CHECK_ERR(mw_anim_write(&a, TMP "/x.txt", 0, &e), MW_EINVAL, e, "x.txt");
    CHECK_ERR(mw_anim_read(&b, TMP "/x.txt", NULL, NULL, &e), MW_EINVAL, e, "x.txt");
    a.positions[4] = NAN;
    CHECK_ERR(mw_anim_write(&a, TMP "/nan.pc2", 0, &e), MW_EINVAL, e, "frame 0 vertex 1");
    a.positions[4] = 0;
    a.triangles[2] = 5;
    CHECK_ERR(mw_anim_write(&a, TMP "/badtri.obj", 0, &e), MW_EINVAL, e, "badtri.obj");
    a.triangles[2] = 2;
    /* A full disk: every write and the close are checked. */
    FILE *probe = fopen("/dev/full", "wb");
    if (probe) {
        fclose(probe);
        static const char *full[] = {TMP "/full.pc2", TMP "/full.mdd", TMP "/full.obj"};
        for (size_t i = 0; i < 3; i++) {
            remove(full[i]);
            if (symlink("/dev/full", full[i]) != 0)
                continue;
            CHECK_ERR(mw_anim_write(&a, full[i], 0, &e), MW_EIO, e, full[i]);
            CHECKF(has(&e, strerror(ENOSPC)), "%s", e.message);
            remove(full[i]);
        }
    }
    mw_anim_free(&a);
}

/* ---- the real data ------------------------------------------------------------ */

static double bbox_diagonal(const mw_anim *a)
{
    double lo[3] = {INFINITY, INFINITY, INFINITY}, hi[3] = {-INFINITY, -INFINITY, -INFINITY};
    for (size_t i = 0; i < (size_t)a->num_vertices * a->num_frames; i++)
        for (int k = 0; k < 3; k++) {
            double x = a->positions[i * 3 + k];
            lo[k] = x < lo[k] ? x : lo[k];
            hi[k] = x > hi[k] ? x : hi[k];
        }
    return sqrt((hi[0] - lo[0]) * (hi[0] - lo[0]) + (hi[1] - lo[1]) * (hi[1] - lo[1]) +
                (hi[2] - lo[2]) * (hi[2] - lo[2]));
}

/* Returns 1 when the files were there and tested. */
static int test_real(const char *dir, const char *stem, uint32_t nv, uint32_t nt, uint32_t nf,
                     double diag)
{
    char pc2[1024], obj[1024];
    snprintf(pc2, sizeof pc2, "%s/%s.pc2", dir, stem);
    snprintf(obj, sizeof obj, "%s/%s.obj", dir, stem);
    FILE *f1 = fopen(pc2, "rb"), *f2 = fopen(obj, "rb");
    int present = f1 && f2;
    if (f1)
        fclose(f1);
    if (f2)
        fclose(f2);
    if (!present) {
        printf("skipping %s: %s or %s missing\n", stem, pc2, obj);
        return 0;
    }
    mw_anim a, o, m;
    mw_io_error e;
    CHECKF(mw_anim_read(&a, pc2, obj, NULL, &e) == MW_OK, "%s", e.message);
    CHECKF(a.num_vertices == nv && a.num_triangles == nt && a.num_frames == nf,
           "%s: %u vertices, %u triangles, %u frames", stem, a.num_vertices, a.num_triangles,
           a.num_frames);
    CHECK(a.fps == 0);
    double d = bbox_diagonal(&a);
    CHECKF(fabs(d - diag) < 1e-4, "%s: diagonal %.6f, README says %.4f", stem, d, diag);
    mw_metrics mm;
    CHECK(mw_metrics_compute(&a, &a, &mm) == MW_OK);
    CHECKF(fabs(mm.diag - diag) < 1e-4, "%s: metrics diagonal %.6f", stem, mm.diag);

    /* The OBJ is frame 0, to float rounding. */
    CHECK(mw_anim_read(&o, obj, NULL, NULL, &e) == MW_OK);
    CHECK(o.num_vertices == nv && o.num_triangles == nt);
    double worst = 0;
    for (size_t i = 0; o.num_vertices == nv && i < (size_t)nv * 3; i++) {
        double dd = fabs((double)o.positions[i] - a.positions[i]);
        worst = dd > worst ? dd : worst;
    }
    CHECKF(worst < 1e-6, "%s: OBJ differs from frame 0 by %g", stem, worst);
    CHECK(same_triangles(&a, &o));
    mw_anim_free(&o);

    /* The streaming helpers on the same bytes give the same floats. */
    size_t size;
    uint8_t *bytes = slurp(pc2, &size);
    mw_cache_header h;
    CHECK(bytes && mw_pc2_parse_header(bytes, size, &h) == MW_OK);
    if (bytes && h.num_vertices == nv && h.num_frames == nf &&
        size >= h.header_bytes + (size_t)nf * h.frame_bytes) {
        CHECK(h.sample_rate == 1.0f && h.start_frame == 0.0f);
        float *frame = malloc(h.frame_bytes);
        int same = 1;
        for (uint32_t fr = 0; fr < nf; fr++) {
            mw_cache_frame_to_host(bytes + h.header_bytes + fr * h.frame_bytes, frame, nv, 0);
            same &= memcmp(frame, a.positions + (size_t)fr * nv * 3, h.frame_bytes) == 0;
        }
        CHECK(same);
        free(frame);
        CHECK(mw_pc2_read_memory(&m, bytes, size, NULL, stem, &e) == MW_OK);
        CHECK(same_bits(&a, &m));
        mw_anim_free(&m);
    }
    free(bytes);
    mw_anim_free(&a);
    return 1;
}

int main(void)
{
    if (mkdir(TMP, 0777) != 0 && errno != EEXIST) {
        fprintf(stderr, "cannot create %s: %s\n", TMP, strerror(errno));
        return 1;
    }
    test_alloc();
    test_kinds();
    test_headers();
    test_pc2_roundtrip();
    test_mdd_roundtrip();
    test_cross_format();
    test_obj_roundtrip();
    test_sequence();
    test_obj_parse();
    test_obj_errors();
    test_pc2_malformed();
    test_mdd_malformed();
    test_topology();
    test_write_errors();
    test_no_huge_allocation();

    const char *dir = check_data_dir();
    if (dir) {
        test_real(dir, "cow", 2904, 5804, 204, 6.3015);
        test_real(dir, "horse-gallop", 8431, 16843, 48, 2.7081);
    } else {
        printf("MESHWAVE_DATA not set: skipping the real data\n");
    }
    return check_done();
}
