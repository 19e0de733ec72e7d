/*
 * POINTCACHE2 (.pc2), as Blender and 3ds Max write it, little-endian:
 *   char magic[12] "POINTCACHE2\0" | int32 version = 1 | int32 numPoints |
 *   float startFrame | float sampleRate | int32 numSamples |
 *   numSamples x numPoints x 3 float32.
 *
 * Frame rate: sampleRate is the interval between samples, in frames
 * (Blender's exporter writes its sampling step there, usually 1.0), not
 * frames per second. Nothing in the file gives a rate in seconds, so the
 * reader sets fps = 0 (unknown) and the writer writes startFrame 0 and
 * sampleRate 1 (one sample per frame).
 */
#include <stdlib.h>
#include <string.h>

#include "io/meshio_internal.h"

static const uint8_t pc2_magic[12] = {'P', 'O', 'I', 'N', 'T', 'C', 'A', 'C', 'H', 'E', '2', 0};

/* The header check behind mw_pc2_parse_header, with a message. */
static int pc2_parse(const uint8_t *data, size_t size, mw_cache_header *h, const char *name,
                     mw_io_error *err)
{
    name = mw_io_name(name);
    size_t have = size < sizeof pc2_magic ? size : sizeof pc2_magic;
    if (memcmp(data, pc2_magic, have) != 0)
        return mw_io_fail(err, MW_EFORMAT, "%s: not a PC2 file (no POINTCACHE2 magic)", name);
    if (size < MW_PC2_HEADER_BYTES)
        return mw_io_fail(err, MW_EAGAIN, "%s: truncated header (%lu of %d bytes)", name,
                          (unsigned long)size, MW_PC2_HEADER_BYTES);
    uint32_t version = mw_load_u32le(data + 12);
    uint32_t points = mw_load_u32le(data + 16);
    uint32_t samples = mw_load_u32le(data + 28);
    if (version != 1)
        return mw_io_fail(err, MW_EFORMAT, "%s: PC2 version %lu (only 1 is known)", name,
                          (unsigned long)version);
    /* The counts are int32: a value past INT32_MAX is negative. */
    if (points == 0 || points > INT32_MAX)
        return mw_io_fail(err, MW_EFORMAT, "%s: bad vertex count %ld", name,
                          (long)(int32_t)points);
    if (samples == 0 || samples > INT32_MAX)
        return mw_io_fail(err, MW_EFORMAT, "%s: bad frame count %ld", name,
                          (long)(int32_t)samples);
    if (!mw_size_fits(points, 12))
        return mw_io_fail(err, MW_ELIMIT, "%s: %lu vertices are too many for this machine",
                          name, (unsigned long)points);
    memset(h, 0, sizeof *h);
    h->num_vertices = points;
    h->num_frames = samples;
    h->header_bytes = MW_PC2_HEADER_BYTES;
    h->frame_bytes = (size_t)points * 12;
    h->start_frame = mw_load_f32(data + 20, 0);
    h->sample_rate = mw_load_f32(data + 24, 0);
    h->big_endian = 0;
    return MW_OK;
}

int mw_pc2_parse_header(const uint8_t *data, size_t size, mw_cache_header *h)
{
    if (!data || !h)
        return MW_EINVAL;
    return pc2_parse(data, size, h, NULL, NULL);
}

size_t mw_pc2_write_header(uint8_t *out, uint32_t num_vertices, uint32_t num_frames,
                           float start_frame, float sample_rate)
{
    memcpy(out, pc2_magic, sizeof pc2_magic);
    mw_store_u32le(out + 12, 1);
    mw_store_u32le(out + 16, num_vertices);
    mw_store_f32(out + 20, start_frame, 0);
    mw_store_f32(out + 24, sample_rate, 0);
    mw_store_u32le(out + 28, num_frames);
    return MW_PC2_HEADER_BYTES;
}

/* Limits first, then whether `size` bytes hold every frame the header
 * promises; both before anything is allocated. */
static int pc2_check_size(const mw_cache_header *h, uint64_t size, const mw_io_limits *l,
                          const char *name, mw_io_error *err)
{
    int r = mw_io_check_counts(l, h->num_vertices, h->num_frames, 0, name, err);
    if (r < 0)
        return r;
    uint64_t frames = (size - h->header_bytes) / h->frame_bytes;
    if (frames < h->num_frames)
        return mw_io_fail(err, MW_EFORMAT, "%s: truncated: %llu of %lu frames",
                          mw_io_name(name), (unsigned long long)frames,
                          (unsigned long)h->num_frames);
    return MW_OK;
}

int mw_pc2_read_memory(mw_anim *a, const uint8_t *data, size_t size,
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
    int r = pc2_parse(data ? data : (const uint8_t *)"", size, &h, name, err);
    if (r == MW_EAGAIN)
        r = MW_EFORMAT; /* the whole file is here: a short header is a truncation */
    if (r < 0)
        return r;
    r = pc2_check_size(&h, size, &l, name, err);
    if (r < 0)
        return r;
    r = mw_anim_alloc(a, h.num_vertices, h.num_frames, 0);
    if (r < 0)
        return mw_io_fail(err, r, "%s: out of memory", mw_io_name(name));
    r = mw_cache_body_to_host(a, data + h.header_bytes, 0, name, err);
    if (r < 0)
        mw_anim_free(a);
    return r;
}

int mw_pc2_read_file(mw_anim *a, const char *path, const mw_io_limits *l, mw_io_error *err)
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
        uint64_t cap = l->max_bytes > UINT64_MAX - MW_PC2_HEADER_BYTES
                           ? UINT64_MAX : l->max_bytes + MW_PC2_HEADER_BYTES;
        r = mw_io_read_whole(path, cap, &data, &size, err);
        if (r < 0)
            return r;
        r = mw_pc2_read_memory(a, data, size, l, path, err);
        free(data);
        return r;
    }
    uint8_t head[MW_PC2_HEADER_BYTES];
    size_t got = fread(head, 1, sizeof head, f);
    mw_cache_header h;
    r = pc2_parse(head, got, &h, path, err);
    if (r == MW_EAGAIN)
        r = MW_EFORMAT;
    if (r == MW_OK)
        r = pc2_check_size(&h, (uint64_t)end, l, path, err);
    if (r == MW_OK) {
        h.big_endian = 0;
        r = mw_cache_read_frames(f, a, &h, path, err);
    }
    fclose(f);
    return r;
}

int mw_pc2_write_file(const mw_anim *a, const char *path, mw_io_error *err)
{
    size_t frame_bytes = (size_t)a->num_vertices * 12;
    uint8_t *buf = malloc(frame_bytes > MW_PC2_HEADER_BYTES ? frame_bytes : MW_PC2_HEADER_BYTES);
    if (!buf)
        return mw_io_fail(err, MW_ENOMEM, "%s: out of memory", path);
    FILE *f;
    int r = mw_io_open_write(&f, path, err);
    if (r < 0) {
        free(buf);
        return r;
    }
    size_t n = mw_pc2_write_header(buf, a->num_vertices, a->num_frames, 0.0f, 1.0f);
    r = mw_io_write(f, buf, n, path, err);
    for (uint32_t fr = 0; fr < a->num_frames && r == MW_OK; fr++) {
        mw_cache_frame_from_host(a->positions + (size_t)fr * a->num_vertices * 3, buf,
                                 a->num_vertices, 0);
        r = mw_io_write(f, buf, frame_bytes, path, err);
    }
    free(buf);
    if (r < 0) {
        fclose(f);
        return r;
    }
    return mw_io_close_written(f, path, err);
}
