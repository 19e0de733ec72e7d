/*
 * MDD point caches (LightWave, Blender), big-endian:
 *   int32 numFrames | int32 numPoints | numFrames x float32 time (seconds) |
 *   numFrames x numPoints x 3 float32.
 * The frame rate is not stored; it is derived from the times when they are
 * evenly spaced, and the writer stores frame f at time f / fps.
 */
#include <float.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "io/meshio_internal.h"

/* The writer's rate when the animation does not know its own. */
#define MDD_DEFAULT_FPS 25.0

static int mdd_parse(const uint8_t *data, size_t size, mw_cache_header *h, const char *name,
                     mw_io_error *err)
{
    name = mw_io_name(name);
    if (size < MW_MDD_COUNT_BYTES)
        return mw_io_fail(err, MW_EAGAIN, "%s: truncated header (%lu of %d bytes)", name,
                          (unsigned long)size, MW_MDD_COUNT_BYTES);
    uint32_t frames = mw_load_u32be(data);
    uint32_t points = mw_load_u32be(data + 4);
    /* The counts are int32: a value past INT32_MAX is negative. */
    if (frames == 0 || frames > INT32_MAX)
        return mw_io_fail(err, MW_EFORMAT, "%s: bad frame count %ld", name,
                          (long)(int32_t)frames);
    if (points == 0 || points > INT32_MAX)
        return mw_io_fail(err, MW_EFORMAT, "%s: bad vertex count %ld", name,
                          (long)(int32_t)points);
    if (!mw_size_fits(points, 12) || !mw_size_fits((uint64_t)frames + 2, 4))
        return mw_io_fail(err, MW_ELIMIT, "%s: counts too large for this machine", name);
    memset(h, 0, sizeof *h);
    h->num_vertices = points;
    h->num_frames = frames;
    h->header_bytes = MW_MDD_COUNT_BYTES + (size_t)frames * 4;
    h->frame_bytes = (size_t)points * 12;
    h->big_endian = 1;
    return MW_OK;
}

int mw_mdd_parse_header(const uint8_t *data, size_t size, mw_cache_header *h)
{
    if (!data || !h)
        return MW_EINVAL;
    return mdd_parse(data, size, h, NULL, NULL);
}

size_t mw_mdd_write_header(uint8_t *out, uint32_t num_vertices, uint32_t num_frames)
{
    /* Only the counts: the num_frames times follow, then the frames. */
    mw_store_u32be(out, num_frames);
    mw_store_u32be(out + 4, num_vertices);
    return MW_MDD_COUNT_BYTES;
}

double mw_mdd_fps_from_times(const float *times, uint32_t num_frames)
{
    if (num_frames < 2)
        return 0;
    double t0 = times[0], t1 = times[num_frames - 1];
    double step = (t1 - t0) / (num_frames - 1);
    if (!isfinite(t0) || !isfinite(t1) || !(step > 0))
        return 0;
    for (uint32_t i = 0; i < num_frames; i++) {
        double t = times[i];
        /* A float time is only good to a few ulps of its magnitude. */
        double tol = 1e-3 * step + 4 * FLT_EPSILON * fabs(t);
        if (!isfinite(t) || fabs(t - (t0 + i * step)) > tol)
            return 0;
    }
    double fps = 1.0 / step;
    if (!(fps >= MW_FPS_MIN && fps <= MW_FPS_MAX))
        return 0; /* no camera runs at 1e30 fps: these times say nothing */
    /* Times are float32: snap to the integer, NTSC (N * 1000/1001) or
     * 1/1000 rate they were very probably written from. */
    double whole = floor(fps + 0.5);
    if (whole > 0 && fabs(fps - whole) <= 1e-5 * fps)
        return whole;
    double ntsc = floor(fps * 1.001 + 0.5);
    if (ntsc > 0 && fabs(fps - ntsc / 1.001) <= 1e-5 * fps)
        return ntsc * 1000.0 / 1001.0;
    double milli = floor(fps * 1000 + 0.5);
    if (milli > 0 && fabs(fps - milli / 1000) <= 1e-6 * fps)
        return milli / 1000;
    return fps;
}

/* Limits first, then whether `size` bytes hold the times and every frame. */
static int mdd_check_size(const mw_cache_header *h, uint64_t size, const mw_io_limits *l,
                          const char *name, mw_io_error *err)
{
    int r = mw_io_check_counts(l, h->num_vertices, h->num_frames, 0, name, err);
    if (r < 0)
        return r;
    if (size < h->header_bytes)
        return mw_io_fail(err, MW_EFORMAT, "%s: truncated: %llu of %lu frame times",
                          mw_io_name(name), (unsigned long long)(size - MW_MDD_COUNT_BYTES) / 4,
                          (unsigned long)h->num_frames);
    uint64_t frames = (size - h->header_bytes) / h->frame_bytes;
    if (frames < h->num_frames)
        return mw_io_fail(err, MW_EFORMAT, "%s: truncated: %llu of %lu frames",
                          mw_io_name(name), (unsigned long long)frames,
                          (unsigned long)h->num_frames);
    return MW_OK;
}

static double fps_from_time_bytes(const uint8_t *p, uint32_t num_frames)
{
    float *times = malloc((size_t)num_frames * sizeof(float));
    if (!times)
        return 0; /* the rate is a nicety: no rate rather than no file */
    for (uint32_t i = 0; i < num_frames; i++)
        times[i] = mw_load_f32(p + 4 * (size_t)i, 1);
    double fps = mw_mdd_fps_from_times(times, num_frames);
    free(times);
    return fps;
}

int mw_mdd_read_memory(mw_anim *a, const uint8_t *data, size_t size,
                       const mw_io_limits *limits, const char *name, mw_io_error *err)
{
    if (err)
        err->message[0] = 0;
    if (!a || (!data && size))
        return mw_io_fail(err, MW_EINVAL, "%s: no animation or data", mw_io_name(name));
    memset(a, 0, sizeof *a);
    mw_io_limits l;
    mw_io_limits_resolve(limits, &l);
    mw_cache_header h;
    int r = mdd_parse(data ? data : (const uint8_t *)"", size, &h, name, err);
    if (r == MW_EAGAIN)
        r = MW_EFORMAT;
    if (r < 0)
        return r;
    r = mdd_check_size(&h, size, &l, name, err);
    if (r < 0)
        return r;
    r = mw_anim_alloc(a, h.num_vertices, h.num_frames, 0);
    if (r < 0)
        return mw_io_fail(err, r, "%s: out of memory", mw_io_name(name));
    r = mw_cache_body_to_host(a, data + h.header_bytes, 1, name, err);
    if (r < 0) {
        mw_anim_free(a);
        return r;
    }
    a->fps = fps_from_time_bytes(data + MW_MDD_COUNT_BYTES, h.num_frames);
    return MW_OK;
}

int mw_mdd_read_file(mw_anim *a, const char *path, const mw_io_limits *l, mw_io_error *err)
{
    FILE *f;
    int r = mw_io_open_read(&f, path, err);
    if (r < 0)
        return r;
    long end = mw_io_seekable_size(f);
    if (end < 0) {
        /* Not seekable: read it all (bounded by the limits) and parse that. */
        fclose(f);
        uint8_t *data;
        size_t size;
        uint64_t extra = MW_MDD_COUNT_BYTES + (uint64_t)l->max_frames * 4;
        uint64_t cap = l->max_bytes > UINT64_MAX - extra ? UINT64_MAX : l->max_bytes + extra;
        r = mw_io_read_whole(path, cap, &data, &size, err);
        if (r < 0)
            return r;
        r = mw_mdd_read_memory(a, data, size, l, path, err);
        free(data);
        return r;
    }
    uint8_t head[MW_MDD_COUNT_BYTES];
    size_t got = fread(head, 1, sizeof head, f);
    mw_cache_header h;
    r = mdd_parse(head, got, &h, path, err);
    if (r == MW_EAGAIN)
        r = MW_EFORMAT;
    if (r == MW_OK)
        r = mdd_check_size(&h, (uint64_t)end, l, path, err);
    uint8_t *times = NULL;
    if (r == MW_OK) {
        size_t tb = (size_t)h.num_frames * 4;
        times = malloc(tb);
        if (!times)
            r = mw_io_fail(err, MW_ENOMEM, "%s: out of memory", path);
        else if (fread(times, 1, tb, f) != tb)
            r = mw_io_fail(err, ferror(f) ? MW_EIO : MW_EFORMAT,
                           "%s: truncated in the frame times", path);
    }
    if (r == MW_OK) {
        h.big_endian = 1;
        r = mw_cache_read_frames(f, a, &h, path, err);
        if (r == MW_OK)
            a->fps = fps_from_time_bytes(times, h.num_frames);
    }
    free(times);
    fclose(f);
    return r;
}

int mw_mdd_write_file(const mw_anim *a, const char *path, mw_io_error *err)
{
    size_t frame_bytes = (size_t)a->num_vertices * 12;
    size_t cap = frame_bytes > 4096 ? frame_bytes : 4096;
    uint8_t *buf = malloc(cap);
    if (!buf)
        return mw_io_fail(err, MW_ENOMEM, "%s: out of memory", path);
    FILE *f;
    int r = mw_io_open_write(&f, path, err);
    if (r < 0) {
        free(buf);
        return r;
    }
    size_t n = mw_mdd_write_header(buf, a->num_vertices, a->num_frames);
    r = mw_io_write(f, buf, n, path, err);
    double fps = a->fps > 0 && isfinite(a->fps) ? a->fps : MDD_DEFAULT_FPS;
    /* Times in batches of cap / 4. */
    for (uint32_t fr = 0; fr < a->num_frames && r == MW_OK;) {
        size_t k = 0;
        for (; k < cap / 4 && fr < a->num_frames; k++, fr++)
            mw_store_f32(buf + 4 * k, (float)(fr / fps), 1);
        r = mw_io_write(f, buf, 4 * k, path, err);
    }
    for (uint32_t fr = 0; fr < a->num_frames && r == MW_OK; fr++) {
        mw_cache_frame_from_host(a->positions + (size_t)fr * a->num_vertices * 3, buf,
                                 a->num_vertices, 1);
        r = mw_io_write(f, buf, frame_bytes, path, err);
    }
    free(buf);
    if (r < 0) {
        fclose(f);
        return r;
    }
    return mw_io_close_written(f, path, err);
}
