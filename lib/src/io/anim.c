/*
 * mw_anim, the helpers every reader shares, file-kind dispatch and OBJ
 * sequences. The format readers and writers are in meshio_{pc2,mdd,obj}.c.
 */
#include <ctype.h>
#include <errno.h>
#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "io/meshio_internal.h"

/* ---- errors, limits ------------------------------------------------------ */

int mw_io_fail(mw_io_error *err, int code, const char *fmt, ...)
{
    if (err) {
        va_list ap;
        va_start(ap, fmt);
        vsnprintf(err->message, sizeof err->message, fmt, ap);
        va_end(ap);
        /* One line, whatever a file name held. */
        for (char *c = err->message; *c; c++)
            if (*c == '\n' || *c == '\r')
                *c = ' ';
    }
    return code;
}

const char *mw_io_name(const char *name)
{
    return name ? name : "<memory>";
}

void mw_io_default_limits(mw_io_limits *l)
{
    if (!l)
        return;
    l->max_vertices = 1u << 24;
    l->max_frames = 1u << 24;
    l->max_triangles = 1u << 25;
    l->max_bytes = (uint64_t)16 << 30;
}

void mw_io_limits_resolve(const mw_io_limits *l, mw_io_limits *out)
{
    if (l)
        *out = *l;
    else
        mw_io_default_limits(out);
}

int mw_io_check_counts(const mw_io_limits *l, uint64_t num_vertices, uint64_t num_frames,
                       uint64_t num_triangles, const char *name, mw_io_error *err)
{
    name = mw_io_name(name);
    if (num_vertices > l->max_vertices)
        return mw_io_fail(err, MW_ELIMIT, "%s: %llu vertices exceed the limit of %lu", name,
                          (unsigned long long)num_vertices, (unsigned long)l->max_vertices);
    if (num_frames > l->max_frames)
        return mw_io_fail(err, MW_ELIMIT, "%s: %llu frames exceed the limit of %lu", name,
                          (unsigned long long)num_frames, (unsigned long)l->max_frames);
    if (num_triangles > l->max_triangles)
        return mw_io_fail(err, MW_ELIMIT, "%s: %llu triangles exceed the limit of %lu", name,
                          (unsigned long long)num_triangles, (unsigned long)l->max_triangles);
    /* Both counts are below 2^32 here, so the product cannot overflow. */
    uint64_t values = num_vertices * num_frames;
    if (values > UINT64_MAX / 12 || values * 12 > l->max_bytes)
        return mw_io_fail(err, MW_ELIMIT,
                          "%s: %llu x %llu positions exceed the limit of %llu bytes", name,
                          (unsigned long long)num_vertices, (unsigned long long)num_frames,
                          (unsigned long long)l->max_bytes);
    if (!mw_size_fits(values, 12) || !mw_size_fits(num_triangles, 12))
        return mw_io_fail(err, MW_ELIMIT, "%s: too large for this machine's address space",
                          name);
    return MW_OK;
}

int mw_size_fits(uint64_t count, size_t unit)
{
    return count <= SIZE_MAX / unit;
}

/* ---- mw_anim --------------------------------------------------------------- */

int mw_anim_alloc(mw_anim *a, uint32_t num_vertices, uint32_t num_frames,
                  uint32_t num_triangles)
{
    if (!a)
        return MW_EINVAL;
    memset(a, 0, sizeof *a);
    if (num_vertices == 0 || num_frames == 0)
        return MW_EINVAL;
    uint64_t values = (uint64_t)num_vertices * num_frames; /* < 2^64 */
    if (!mw_size_fits(values, 3 * sizeof(float)) ||
        !mw_size_fits(num_triangles, 3 * sizeof(uint32_t)))
        return MW_EINVAL;
    a->positions = calloc((size_t)values * 3, sizeof(float));
    if (!a->positions)
        return MW_ENOMEM;
    if (num_triangles) {
        a->triangles = calloc((size_t)num_triangles * 3, sizeof(uint32_t));
        if (!a->triangles) {
            free(a->positions);
            a->positions = NULL;
            return MW_ENOMEM;
        }
    }
    a->num_vertices = num_vertices;
    a->num_frames = num_frames;
    a->num_triangles = num_triangles;
    return MW_OK;
}

void mw_anim_free(mw_anim *a)
{
    if (!a)
        return;
    free(a->positions);
    free(a->triangles);
    memset(a, 0, sizeof *a);
}

/* ---- byte order and point-cache bodies -------------------------------------- */

uint32_t mw_load_u32le(const uint8_t *p)
{
    return (uint32_t)p[0] | (uint32_t)p[1] << 8 | (uint32_t)p[2] << 16 | (uint32_t)p[3] << 24;
}

uint32_t mw_load_u32be(const uint8_t *p)
{
    return (uint32_t)p[3] | (uint32_t)p[2] << 8 | (uint32_t)p[1] << 16 | (uint32_t)p[0] << 24;
}

void mw_store_u32le(uint8_t *p, uint32_t v)
{
    p[0] = (uint8_t)v;
    p[1] = (uint8_t)(v >> 8);
    p[2] = (uint8_t)(v >> 16);
    p[3] = (uint8_t)(v >> 24);
}

void mw_store_u32be(uint8_t *p, uint32_t v)
{
    p[3] = (uint8_t)v;
    p[2] = (uint8_t)(v >> 8);
    p[1] = (uint8_t)(v >> 16);
    p[0] = (uint8_t)(v >> 24);
}

/* Floats travel as their IEEE-754 bit patterns; the host's float byte order
 * is assumed to match its integer byte order, as on every current CPU. */
float mw_load_f32(const uint8_t *p, int big_endian)
{
    uint32_t u = big_endian ? mw_load_u32be(p) : mw_load_u32le(p);
    float f;
    memcpy(&f, &u, sizeof f);
    return f;
}

void mw_store_f32(uint8_t *p, float f, int big_endian)
{
    uint32_t u;
    memcpy(&u, &f, sizeof u);
    if (big_endian)
        mw_store_u32be(p, u);
    else
        mw_store_u32le(p, u);
}

void mw_cache_frame_to_host(const uint8_t *in, float *xyz, uint32_t num_vertices,
                            int big_endian)
{
    /* in and xyz may be the same buffer: each value is read before it is written. */
    size_t n = (size_t)num_vertices * 3;
    for (size_t i = 0; i < n; i++)
        xyz[i] = mw_load_f32(in + 4 * i, big_endian);
}

void mw_cache_frame_from_host(const float *xyz, uint8_t *out, uint32_t num_vertices,
                              int big_endian)
{
    size_t n = (size_t)num_vertices * 3;
    for (size_t i = 0; i < n; i++)
        mw_store_f32(out + 4 * i, xyz[i], big_endian);
}

int mw_cache_read_frames(FILE *f, mw_anim *a, const mw_cache_header *h, const char *path,
                         mw_io_error *err)
{
    int r = mw_anim_alloc(a, h->num_vertices, h->num_frames, 0);
    if (r < 0)
        return mw_io_fail(err, r, "%s: out of memory", path);
    /* Each frame is read into its own slot and converted in place. */
    for (uint32_t fr = 0; fr < h->num_frames && r == MW_OK; fr++) {
        float *xyz = a->positions + (size_t)fr * h->num_vertices * 3;
        if (fread(xyz, 1, h->frame_bytes, f) != h->frame_bytes)
            r = mw_io_fail(err, ferror(f) ? MW_EIO : MW_EFORMAT,
                           "%s: truncated: %lu of %lu frames", path, (unsigned long)fr,
                           (unsigned long)h->num_frames);
        else {
            mw_cache_frame_to_host((const uint8_t *)xyz, xyz, h->num_vertices, h->big_endian);
            r = mw_cache_check_frame(xyz, h->num_vertices, fr, path, err);
        }
    }
    if (r < 0)
        mw_anim_free(a);
    return r;
}

int mw_cache_check_frame(const float *xyz, uint32_t num_vertices, uint32_t frame,
                         const char *name, mw_io_error *err)
{
    for (uint32_t v = 0; v < num_vertices; v++)
        for (int k = 0; k < 3; k++)
            if (!isfinite(xyz[(size_t)v * 3 + k]))
                return mw_io_fail(err, MW_EFORMAT,
                                  "%s: frame %lu vertex %lu: position is not finite",
                                  mw_io_name(name), (unsigned long)frame, (unsigned long)v);
    return MW_OK;
}

int mw_cache_body_to_host(mw_anim *a, const uint8_t *body, int big_endian, const char *name,
                          mw_io_error *err)
{
    size_t frame_bytes = (size_t)a->num_vertices * 12;
    for (uint32_t f = 0; f < a->num_frames; f++) {
        float *xyz = a->positions + (size_t)f * a->num_vertices * 3;
        mw_cache_frame_to_host(body + (size_t)f * frame_bytes, xyz, a->num_vertices,
                               big_endian);
        int r = mw_cache_check_frame(xyz, a->num_vertices, f, name, err);
        if (r < 0)
            return r;
    }
    return MW_OK;
}

/* ---- files ------------------------------------------------------------------ */

static const char *errno_text(int e)
{
    return e ? strerror(e) : "unknown error";
}

long mw_io_seekable_size(FILE *f)
{
    long end = -1;
    if (fseek(f, 0, SEEK_END) == 0)
        end = ftell(f);
    if (end < 0 || fseek(f, 0, SEEK_SET) != 0)
        return -1;
    return end;
}

int mw_io_read_whole(const char *path, uint64_t max_bytes, uint8_t **data, size_t *size,
                     mw_io_error *err)
{
    *data = NULL;
    *size = 0;
    errno = 0;
    FILE *f = fopen(path, "rb");
    if (!f)
        return mw_io_fail(err, MW_EIO, "%s: %s", path, errno_text(errno));
    size_t cap = 1 << 16, len = 0;
    /* The size, when the file can tell it, saves the regrowth; never beyond
     * the limit, so that a huge file fails the limit without being
     * allocated for first. */
    long end = mw_io_seekable_size(f);
    if (end < 0)
        rewind(f);
    else if ((uint64_t)end < max_bytes && (unsigned long)end < SIZE_MAX - 1)
        cap = (size_t)end + 1;
    else if (max_bytes < SIZE_MAX - 1)
        cap = (size_t)max_bytes + 1;
    uint8_t *buf = malloc(cap);
    if (!buf) {
        fclose(f);
        return mw_io_fail(err, MW_ENOMEM, "%s: out of memory", path);
    }
    for (;;) {
        size_t got = fread(buf + len, 1, cap - 1 - len, f);
        len += got;
        if ((uint64_t)len > max_bytes) {
            free(buf);
            fclose(f);
            return mw_io_fail(err, MW_ELIMIT, "%s: larger than the limit of %llu bytes", path,
                              (unsigned long long)max_bytes);
        }
        if (len + 1 < cap) {
            if (got == 0 || feof(f) || ferror(f))
                break;
            continue;
        }
        /* Full: grow only if the file goes on. */
        int c = fgetc(f);
        if (c == EOF)
            break;
        if (cap > SIZE_MAX / 2) {
            free(buf);
            fclose(f);
            return mw_io_fail(err, MW_ELIMIT, "%s: too large", path);
        }
        uint8_t *nb = realloc(buf, cap * 2);
        if (!nb) {
            free(buf);
            fclose(f);
            return mw_io_fail(err, MW_ENOMEM, "%s: out of memory", path);
        }
        buf = nb;
        cap *= 2;
        buf[len++] = (uint8_t)c;
    }
    int e = errno;
    if (ferror(f)) {
        free(buf);
        fclose(f);
        return mw_io_fail(err, MW_EIO, "%s: %s", path, errno_text(e));
    }
    fclose(f);
    buf[len] = 0;
    *data = buf;
    *size = len;
    return MW_OK;
}

int mw_io_open_read(FILE **f, const char *path, mw_io_error *err)
{
    errno = 0;
    *f = fopen(path, "rb");
    if (!*f)
        return mw_io_fail(err, MW_EIO, "%s: %s", path, errno_text(errno));
    return MW_OK;
}

int mw_io_open_write(FILE **f, const char *path, mw_io_error *err)
{
    errno = 0;
    *f = fopen(path, "wb");
    if (!*f)
        return mw_io_fail(err, MW_EIO, "%s: %s", path, errno_text(errno));
    return MW_OK;
}

int mw_io_write(FILE *f, const void *data, size_t size, const char *path, mw_io_error *err)
{
    errno = 0;
    if (size && fwrite(data, 1, size, f) != size)
        return mw_io_fail(err, MW_EIO, "%s: %s", path, errno_text(errno));
    return MW_OK;
}

int mw_io_close_written(FILE *f, const char *path, mw_io_error *err)
{
    errno = 0;
    int bad = fflush(f) != 0 || ferror(f);
    int e = errno;
    if (fclose(f) != 0 && !bad) {
        bad = 1;
        e = errno;
    }
    if (bad)
        return mw_io_fail(err, MW_EIO, "%s: %s", path, errno_text(e));
    return MW_OK;
}

/* ---- file kinds and sequence patterns ---------------------------------------- */

static int ext_is(const char *ext, const char *want)
{
    for (; *ext && *want; ext++, want++)
        if (tolower((unsigned char)*ext) != *want)
            return 0;
    return *ext == 0 && *want == 0;
}

static const char *path_extension(const char *path)
{
    const char *base = path;
    for (const char *c = path; *c; c++)
        if (*c == '/' || *c == '\\')
            base = c + 1;
    const char *dot = strrchr(base, '.');
    return dot ? dot + 1 : NULL;
}

/* Whether path holds something printf would take as an integer conversion,
 * loosely (flags, width, precision and length modifiers allowed); the strict
 * check comes when the sequence is read or written. */
static int has_int_conversion(const char *path)
{
    for (const char *c = path; *c; c++) {
        if (*c != '%')
            continue;
        if (c[1] == '%') {
            c++;
            continue;
        }
        const char *s = c + 1;
        while (*s && strchr("-+ #0", *s))
            s++;
        while (isdigit((unsigned char)*s))
            s++;
        if (*s == '.') {
            s++;
            while (isdigit((unsigned char)*s))
                s++;
        }
        while (*s && strchr("hlLqjzt", *s))
            s++;
        if (*s == 'd' || *s == 'i' || *s == 'u')
            return 1;
    }
    return 0;
}

mw_file_kind mw_file_kind_from_path(const char *path)
{
    if (!path)
        return MW_FILE_UNKNOWN;
    const char *ext = path_extension(path);
    if (!ext)
        return MW_FILE_UNKNOWN;
    if (ext_is(ext, "pc2"))
        return MW_FILE_PC2;
    if (ext_is(ext, "mdd"))
        return MW_FILE_MDD;
    if (ext_is(ext, "mwv"))
        return MW_FILE_MWV;
    if (ext_is(ext, "obj"))
        return has_int_conversion(path) ? MW_FILE_OBJ_SEQUENCE : MW_FILE_OBJ;
    return MW_FILE_UNKNOWN;
}

/* A sequence pattern split around its one conversion. The pattern itself
 * never reaches printf: names are built from the parts with our own format. */
typedef struct seq_pattern {
    char *prefix, *suffix; /* with %% already turned into % */
    int zero_pad;
    int width;
    size_t name_cap;
    char *name;            /* the last name built */
} seq_pattern;

static void seq_free(seq_pattern *p)
{
    free(p->prefix);
    free(p->suffix);
    free(p->name);
    memset(p, 0, sizeof *p);
}

/* Accepts literal text, %% and exactly one %d, %i or %u with an optional 0
 * flag and width (%04d). Anything else is MW_EINVAL. */
static int seq_parse(seq_pattern *p, const char *pattern, mw_io_error *err)
{
    memset(p, 0, sizeof *p);
    size_t n = strlen(pattern);
    p->prefix = malloc(n + 1);
    p->suffix = malloc(n + 1);
    if (!p->prefix || !p->suffix) {
        seq_free(p);
        return mw_io_fail(err, MW_ENOMEM, "%s: out of memory", pattern);
    }
    char *out = p->prefix;
    int conversions = 0;
    for (const char *c = pattern; *c; c++) {
        if (*c != '%') {
            *out++ = *c;
            continue;
        }
        if (c[1] == '%') {
            *out++ = '%';
            c++;
            continue;
        }
        const char *s = c + 1;
        int zero = 0, width = 0;
        if (*s == '0') {
            zero = 1;
            s++;
        }
        while (isdigit((unsigned char)*s)) {
            width = width * 10 + (*s - '0');
            if (width > 32)
                break;
            s++;
        }
        if (width > 32 || !(*s == 'd' || *s == 'i' || *s == 'u') || conversions) {
            seq_free(p);
            return mw_io_fail(err, MW_EINVAL,
                              "%s: a sequence pattern takes exactly one %%d, %%i or %%u "
                              "conversion (with an optional 0 flag and width), and %%%% "
                              "for a literal %%", pattern);
        }
        conversions = 1;
        p->zero_pad = zero;
        p->width = width;
        *out = 0;
        out = p->suffix;
        c = s;
    }
    *out = 0;
    if (!conversions) {
        seq_free(p);
        return mw_io_fail(err, MW_EINVAL, "%s: not a sequence pattern (no %%d)", pattern);
    }
    p->name_cap = strlen(p->prefix) + strlen(p->suffix) + 64;
    p->name = malloc(p->name_cap);
    if (!p->name) {
        seq_free(p);
        return mw_io_fail(err, MW_ENOMEM, "%s: out of memory", pattern);
    }
    return MW_OK;
}

static const char *seq_name(seq_pattern *p, unsigned long index)
{
    if (p->zero_pad)
        snprintf(p->name, p->name_cap, "%s%0*lu%s", p->prefix, p->width, index, p->suffix);
    else
        snprintf(p->name, p->name_cap, "%s%*lu%s", p->prefix, p->width, index, p->suffix);
    return p->name;
}

/* 1 when the file can be opened, 0 when it does not exist, MW_EIO otherwise. */
static int file_exists(const char *path, mw_io_error *err)
{
    errno = 0;
    FILE *f = fopen(path, "rb");
    if (f) {
        fclose(f);
        return 1;
    }
    if (errno != ENOENT && errno != 0)
        return mw_io_fail(err, MW_EIO, "%s: %s", path, errno_text(errno));
    return 0;
}

static int read_obj_file(mw_anim *a, const char *path, const mw_io_limits *l,
                         mw_io_error *err)
{
    uint8_t *text;
    size_t size;
    int r = mw_io_read_whole(path, l->max_bytes, &text, &size, err);
    if (r < 0)
        return r;
    r = mw_obj_read_memory(a, (const char *)text, size, l, path, err);
    free(text);
    return r;
}

/* After a sequence ends at a missing file, this many further indices are
 * probed, so that a hole in the middle is an error rather than a silent
 * truncation. */
#define SEQ_GAP_PROBE 16

static int read_sequence(mw_anim *a, const char *pattern, const mw_io_limits *l,
                         mw_io_error *err)
{
    seq_pattern p;
    int r = seq_parse(&p, pattern, err);
    if (r < 0)
        return r;
    unsigned long first = 0;
    r = file_exists(seq_name(&p, 0), err);
    if (r == 0) {
        first = 1;
        r = file_exists(seq_name(&p, 1), err);
        if (r == 0)
            r = mw_io_fail(err, MW_EIO, "%s: no frame 0 or 1 (%s): %s", pattern,
                           seq_name(&p, 1), errno_text(ENOENT));
    }
    if (r < 0) {
        seq_free(&p);
        return r;
    }

    mw_anim frame = {0};
    r = read_obj_file(a, seq_name(&p, first), l, err);
    if (r < 0) {
        seq_free(&p);
        return r;
    }
    size_t per_frame = (size_t)a->num_vertices * 3;
    uint32_t cap = 1;
    for (unsigned long index = first + 1;; index++) {
        const char *name = seq_name(&p, index);
        r = file_exists(name, err);
        if (r < 0)
            goto fail;
        if (r == 0) {
            char *missing = malloc(strlen(name) + 1);
            if (!missing) {
                r = mw_io_fail(err, MW_ENOMEM, "%s: out of memory", pattern);
                goto fail;
            }
            strcpy(missing, name);
            for (unsigned long k = index + 1; k <= index + SEQ_GAP_PROBE; k++) {
                r = file_exists(seq_name(&p, k), err);
                if (r != 0)
                    break;
            }
            if (r > 0)
                r = mw_io_fail(err, MW_EIO, "%s: %s, but the sequence goes on at %s", missing,
                               errno_text(ENOENT), p.name);
            free(missing);
            if (r < 0)
                goto fail;
            break;
        }
        if (a->num_frames >= l->max_frames) {
            r = mw_io_fail(err, MW_ELIMIT, "%s: more than the limit of %lu frames", pattern,
                           (unsigned long)l->max_frames);
            goto fail;
        }
        r = mw_io_check_counts(l, a->num_vertices, (uint64_t)a->num_frames + 1,
                               a->num_triangles, pattern, err);
        if (r < 0)
            goto fail;
        r = read_obj_file(&frame, name, l, err);
        if (r < 0)
            goto fail;
        if (frame.num_vertices != a->num_vertices) {
            r = mw_io_fail(err, MW_EFORMAT, "%s: %lu vertices, but the sequence's first "
                           "frame has %lu", name, (unsigned long)frame.num_vertices,
                           (unsigned long)a->num_vertices);
            goto fail;
        }
        if (frame.num_triangles != a->num_triangles ||
            (a->num_triangles &&
             memcmp(frame.triangles, a->triangles,
                    (size_t)a->num_triangles * 3 * sizeof(uint32_t)) != 0)) {
            r = mw_io_fail(err, MW_EFORMAT, "%s: the faces differ from the sequence's first "
                           "frame", name);
            goto fail;
        }
        if (a->num_frames == cap) {
            uint32_t ncap = cap > l->max_frames / 2 ? l->max_frames : cap * 2;
            float *np = realloc(a->positions, (size_t)ncap * per_frame * sizeof(float));
            if (!np) {
                r = mw_io_fail(err, MW_ENOMEM, "%s: out of memory", pattern);
                goto fail;
            }
            a->positions = np;
            cap = ncap;
        }
        memcpy(a->positions + (size_t)a->num_frames * per_frame, frame.positions,
               per_frame * sizeof(float));
        a->num_frames++;
        mw_anim_free(&frame);
    }
    if (cap > a->num_frames) {
        float *np = realloc(a->positions, (size_t)a->num_frames * per_frame * sizeof(float));
        if (np)
            a->positions = np;
    }
    seq_free(&p);
    return MW_OK;
fail:
    mw_anim_free(&frame);
    mw_anim_free(a);
    seq_free(&p);
    return r;
}

static int write_sequence(const mw_anim *a, const char *pattern, mw_io_error *err)
{
    seq_pattern p;
    int r = seq_parse(&p, pattern, err);
    if (r < 0)
        return r;
    /* Frames are numbered from 0, as multifilesrc and multifilesink count. */
    for (uint32_t f = 0; f < a->num_frames && r == MW_OK; f++)
        r = mw_obj_write_file(a, f, seq_name(&p, f), err);
    seq_free(&p);
    return r;
}

/* ---- dispatch -------------------------------------------------------------- */

static int apply_topology(mw_anim *a, const char *path, const char *topology,
                          const mw_io_limits *l, mw_io_error *err)
{
    mw_anim t = {0};
    int r = read_obj_file(&t, topology, l, err);
    if (r < 0)
        return r;
    if (t.num_vertices != a->num_vertices) {
        r = mw_io_fail(err, MW_EFORMAT, "%s: topology has %lu vertices, but %s has %lu",
                       topology, (unsigned long)t.num_vertices, path,
                       (unsigned long)a->num_vertices);
        mw_anim_free(&t);
        return r;
    }
    free(a->triangles);
    a->triangles = t.triangles;
    a->num_triangles = t.num_triangles;
    t.triangles = NULL;
    mw_anim_free(&t);
    return MW_OK;
}

int mw_anim_read(mw_anim *a, const char *path, const char *topology,
                 const mw_io_limits *limits, mw_io_error *err)
{
    if (err)
        err->message[0] = 0;
    if (!a || !path)
        return mw_io_fail(err, MW_EINVAL, "mw_anim_read: no animation or path");
    memset(a, 0, sizeof *a);
    mw_io_limits l;
    mw_io_limits_resolve(limits, &l);
    int r;
    switch (mw_file_kind_from_path(path)) {
    case MW_FILE_PC2:
        r = mw_pc2_read_file(a, path, &l, err);
        break;
    case MW_FILE_MDD:
        r = mw_mdd_read_file(a, path, &l, err);
        break;
    case MW_FILE_OBJ:
        r = read_obj_file(a, path, &l, err);
        break;
    case MW_FILE_OBJ_SEQUENCE:
        r = read_sequence(a, path, &l, err);
        break;
    case MW_FILE_MWV:
        return mw_io_fail(err, MW_EINVAL, "%s: a .mwv stream is read with the decoder", path);
    default:
        return mw_io_fail(err, MW_EINVAL,
                          "%s: unknown file kind (expected .pc2, .mdd, .obj or a %%d.obj "
                          "pattern)", path);
    }
    if (r == MW_OK && topology) {
        r = apply_topology(a, path, topology, &l, err);
        if (r < 0)
            mw_anim_free(a);
    }
    return r;
}

/* path with its extension replaced by .obj. */
static char *topology_path(const char *path)
{
    const char *ext = path_extension(path);
    size_t stem = ext ? (size_t)(ext - path) : strlen(path) + 1;
    char *t = malloc(stem + 4);
    if (!t)
        return NULL;
    memcpy(t, path, stem - 1);
    memcpy(t + stem - 1, ".obj", 5);
    return t;
}

static int check_writable(const mw_anim *a, const char *path, mw_io_error *err)
{
    if (!a || !path || !a->positions || a->num_vertices == 0 || a->num_frames == 0)
        return mw_io_fail(err, MW_EINVAL, "%s: nothing to write", path ? path : "mw_anim_write");
    if (a->num_vertices > INT32_MAX || a->num_frames > INT32_MAX)
        return mw_io_fail(err, MW_EINVAL, "%s: counts too large for the format", path);
    if (a->num_triangles && !a->triangles)
        return mw_io_fail(err, MW_EINVAL, "%s: triangle count without triangles", path);
    for (uint64_t i = 0; i < (uint64_t)a->num_triangles * 3; i++)
        if (a->triangles[i] >= a->num_vertices)
            return mw_io_fail(err, MW_EINVAL, "%s: triangle %llu names vertex %lu of %lu",
                              path, (unsigned long long)(i / 3), (unsigned long)a->triangles[i],
                              (unsigned long)a->num_vertices);
    for (uint32_t f = 0; f < a->num_frames; f++) {
        const float *xyz = a->positions + (size_t)f * a->num_vertices * 3;
        if (mw_cache_check_frame(xyz, a->num_vertices, f, path, err) < 0)
            return MW_EINVAL;
    }
    return MW_OK;
}

int mw_anim_write(const mw_anim *a, const char *path, int write_topology, mw_io_error *err)
{
    if (err)
        err->message[0] = 0;
    int r = check_writable(a, path, err);
    if (r < 0)
        return r;
    mw_file_kind kind = mw_file_kind_from_path(path);
    switch (kind) {
    case MW_FILE_PC2:
        r = mw_pc2_write_file(a, path, err);
        break;
    case MW_FILE_MDD:
        r = mw_mdd_write_file(a, path, err);
        break;
    case MW_FILE_OBJ:
        return mw_obj_write_file(a, 0, path, err);
    case MW_FILE_OBJ_SEQUENCE:
        return write_sequence(a, path, err);
    case MW_FILE_MWV:
        return mw_io_fail(err, MW_EINVAL, "%s: a .mwv stream is written by the encoder", path);
    default:
        return mw_io_fail(err, MW_EINVAL,
                          "%s: unknown file kind (expected .pc2, .mdd, .obj or a %%d.obj "
                          "pattern)", path);
    }
    if (r == MW_OK && write_topology && a->num_triangles) {
        char *tpath = topology_path(path);
        if (!tpath)
            return mw_io_fail(err, MW_ENOMEM, "%s: out of memory", path);
        r = mw_obj_write_file(a, 0, tpath, err);
        free(tpath);
    }
    return r;
}
