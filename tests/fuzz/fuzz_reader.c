/*
 * Fuzz target for the mesh readers: the input is a whole file, read once
 * with the memory reader and once through mw_anim_read from a temporary
 * file. Built once per format, with FUZZ_FORMAT 'p' (PC2), 'm' (MDD) or
 * 'o' (OBJ). Besides memory errors it stops (abort) on a broken promise:
 * a failure without a message, an animation that breaks its own counts,
 * a header parser that disagrees with the reader, or a file reader that
 * disagrees with the memory reader.
 */
#define _DEFAULT_SOURCE /* mkstemps */
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "meshwave/meshio.h"
#include "meshwave/meshwave.h"

#if FUZZ_FORMAT == 'p'
#define SUFFIX ".pc2"
#elif FUZZ_FORMAT == 'm'
#define SUFFIX ".mdd"
#elif FUZZ_FORMAT == 'o'
#define SUFFIX ".obj"
#else
#error "FUZZ_FORMAT must be 'p', 'm' or 'o'"
#endif

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size);

static void fail(const char *what)
{
    fprintf(stderr, "fuzz_reader (%s): %s\n", SUFFIX, what);
    abort();
}

static int read_memory(mw_anim *a, const uint8_t *data, size_t size,
                       const mw_io_limits *l, mw_io_error *err)
{
#if FUZZ_FORMAT == 'p'
    return mw_pc2_read_memory(a, data, size, l, "input", err);
#elif FUZZ_FORMAT == 'm'
    return mw_mdd_read_memory(a, data, size, l, "input", err);
#else
    return mw_obj_read_memory(a, (const char *)data, size, l, "input", err);
#endif
}

/* The promises of a successful read. */
static void check_anim(const mw_anim *a, const uint8_t *data, size_t size)
{
    if (!a->num_vertices || !a->num_frames || !a->positions)
        fail("read succeeded with an empty animation");
    for (size_t i = 0; i < (size_t)a->num_triangles * 3; i++)
        if (a->triangles[i] >= a->num_vertices)
            fail("triangle index out of range");
#if FUZZ_FORMAT == 'o'
    (void)data;
    (void)size;
#else
    /* The streaming parsers (the plugin's) see the same header and frame 0. */
    mw_cache_header h;
#if FUZZ_FORMAT == 'p'
    int r = mw_pc2_parse_header(data, size, &h);
#else
    int r = mw_mdd_parse_header(data, size, &h);
#endif
    if (r != MW_OK || h.num_vertices != a->num_vertices || h.num_frames != a->num_frames ||
        h.header_bytes + h.frame_bytes > size)
        fail("header parser disagrees with the reader");
    float *xyz = malloc((size_t)a->num_vertices * 3 * sizeof(float));
    if (!xyz)
        return;
    mw_cache_frame_to_host(data + h.header_bytes, xyz, a->num_vertices, h.big_endian);
    if (memcmp(xyz, a->positions, (size_t)a->num_vertices * 3 * sizeof(float)) != 0)
        fail("frame 0 differs between the reader and mw_cache_frame_to_host");
    free(xyz);
#endif
}

/* One temporary file per process, rewritten for every input. */
static char tmp_path[4096];
static int tmp_fd = -1;

static void remove_tmp(void)
{
    unlink(tmp_path);
}

static int write_tmp(const uint8_t *data, size_t size)
{
    if (tmp_fd < 0) {
        const char *dir = getenv("TMPDIR");
        snprintf(tmp_path, sizeof(tmp_path), "%s/mw-fuzz-XXXXXX" SUFFIX, dir ? dir : "/tmp");
        tmp_fd = mkstemps(tmp_path, (int)strlen(SUFFIX));
        if (tmp_fd < 0)
            return -1;
        atexit(remove_tmp);
    }
    if (ftruncate(tmp_fd, 0) != 0 || pwrite(tmp_fd, data, size, 0) != (ssize_t)size)
        return -1;
    return 0;
}

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    /* Small limits keep each run fast; the readers must honour them. */
    mw_io_limits l;
    mw_io_default_limits(&l);
    l.max_vertices = 1u << 14;
    l.max_frames = 1u << 12;
    l.max_triangles = 1u << 16;
    l.max_bytes = 16u << 20;

    mw_anim a, b;
    mw_io_error err;
    int r = read_memory(&a, data, size, &l, &err);
    if (r < 0 && !err.message[0])
        fail("memory reader failed without a message");
    if (r < 0 && (a.positions || a.triangles))
        fail("memory reader failed but left data in the animation");
    if (r == MW_OK)
        check_anim(&a, data, size);

    if (write_tmp(data, size) == 0) {
        int rf = mw_anim_read(&b, tmp_path, NULL, &l, &err);
        if (rf < 0 && !err.message[0])
            fail("file reader failed without a message");
        if ((rf == MW_OK) != (r == MW_OK))
            fail("file reader and memory reader disagree on success");
        if (rf == MW_OK &&
            (b.num_vertices != a.num_vertices || b.num_frames != a.num_frames ||
             b.num_triangles != a.num_triangles ||
             memcmp(b.positions, a.positions,
                    (size_t)a.num_vertices * a.num_frames * 3 * sizeof(float)) != 0 ||
             (a.num_triangles &&
              memcmp(b.triangles, a.triangles, (size_t)a.num_triangles * 3 * sizeof(uint32_t)))))
            fail("file reader and memory reader read different animations");
        mw_anim_free(&b);
    }
    mw_anim_free(&a);
    return 0;
}
