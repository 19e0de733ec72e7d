/*
 * Frame sinks: PC2 and MDD are written frame by frame (the header is fixed
 * up at the end when the frame count turned out different and the output
 * can seek), OBJ sequences one file per frame, and a single OBJ takes frame 0.
 * glTF holds every frame, so it is kept in memory and written at the end.
 * Every file goes through cli_outputs: nothing replaces an old file before
 * the last frame is in.
 */
#define _POSIX_C_SOURCE 200809L
#define _FILE_OFFSET_BITS 64

#include <errno.h>
#include <stdlib.h>
#include <string.h>
#include <strings.h>
#include <sys/types.h>
#include <unistd.h>

#include "cli.h"
#include "gltf_write.h"

/* glTF: one more frame in memory. */
static int gltf_keep(sink *k, const float *xyz)
{
    size_t n = (size_t)k->num_vertices * 3;
    if (k->written >= GLTF_MAX_FRAMES) {
        cli_error("%s: glTF output takes at most %u frames", k->name, GLTF_MAX_FRAMES);
        return CLI_FAIL;
    }
    if (k->written == k->frames_cap) {
        uint64_t cap = k->frames_cap ? k->frames_cap * 2 : 64;
        float *p = realloc(k->frames, (size_t)cap * n * sizeof(float));
        if (!p) {
            cli_error("%s: %s", k->name, mw_strerror(MW_ENOMEM));
            return CLI_FAIL;
        }
        k->frames = p;
        k->frames_cap = cap;
    }
    memcpy(k->frames + (size_t)k->written * n, xyz, n * sizeof(float));
    k->written++;
    return CLI_OK;
}

static int gltf_finish(sink *k)
{
    FILE *f;
    const char *dot = strrchr(k->path, '.');
    if (cli_outputs_add(&k->out, k->path, NULL, &f) != CLI_OK)
        return CLI_FAIL;
    int r = gltf_write(f, k->name, dot && strcasecmp(dot, ".glb") == 0, k->frames,
                       k->num_vertices, k->written, k->triangles, k->num_triangles, k->fps);
    if (fclose(f) != 0 && r == CLI_OK) {
        cli_error("%s: write error: %s", k->name, strerror(errno));
        r = CLI_FAIL;
    }
    return r;
}

/* Writes one frame with the triangles as an OBJ that replaces target at
 * sink_close. */
static int write_obj(sink *k, const char *target, const float *xyz)
{
    const char *tmp;
    if (cli_outputs_add(&k->out, target, &tmp, NULL) != CLI_OK)
        return CLI_FAIL;
    mw_anim a;
    memset(&a, 0, sizeof a);
    a.num_vertices = k->num_vertices;
    a.num_frames = 1;
    a.num_triangles = k->num_triangles;
    a.positions = (float *)xyz;
    a.triangles = (uint32_t *)k->triangles;
    a.fps = k->fps;
    mw_io_error err;
    err.message[0] = '\0';
    int e = mw_anim_write(&a, tmp, 0, &err);
    if (e != MW_OK) {
        cli_error("%s: %s", target, err.message[0] ? err.message : mw_strerror(e));
        return CLI_FAIL;
    }
    return CLI_OK;
}

/* The header of an MDD: counts then one time per frame. */
static uint8_t *mdd_header(uint32_t num_vertices, uint64_t frames, double fps, size_t *size)
{
    size_t n = 64 + 4 * (size_t)frames;
    uint8_t *h = calloc(1, n);
    if (!h)
        return NULL;
    size_t len = mw_mdd_write_header(h, num_vertices, (uint32_t)frames);
    if (len < 8 + 4 * (size_t)frames) {
        /* The library wrote the counts only: add the times, big-endian floats. */
        double rate = fps > 0 ? fps : 25.0;
        for (uint64_t f = 0; f < frames; f++) {
            float t = (float)((double)f / rate);
            uint32_t u;
            memcpy(&u, &t, 4);
            uint8_t *p = h + len + 4 * f;
            p[0] = (uint8_t)(u >> 24);
            p[1] = (uint8_t)(u >> 16);
            p[2] = (uint8_t)(u >> 8);
            p[3] = (uint8_t)u;
        }
        len += 4 * (size_t)frames;
    }
    *size = len;
    return h;
}

static int write_header(sink *k, uint64_t frames)
{
    uint8_t small[64];
    uint8_t *h = small;
    size_t len;
    if (k->kind == MW_FILE_PC2) {
        len = mw_pc2_write_header(small, k->num_vertices, (uint32_t)frames, 0.0f, 1.0f);
    } else {
        h = mdd_header(k->num_vertices, frames, k->fps, &len);
        if (!h) {
            cli_error("%s: %s", k->name, mw_strerror(MW_ENOMEM));
            return CLI_FAIL;
        }
    }
    size_t put = fwrite(h, 1, len, k->f);
    if (h != small)
        free(h);
    if (put != len) {
        cli_error("%s: write error: %s", k->name, strerror(errno));
        return CLI_FAIL;
    }
    k->data_start = len;
    return CLI_OK;
}

int sink_open(sink *k, const char *path, mw_file_kind kind, uint32_t num_vertices,
              const uint32_t *triangles, uint32_t num_triangles, uint64_t frames, double fps)
{
    memset(k, 0, sizeof *k);
    k->kind = kind;
    k->path = path;
    k->name = cli_display_name(path, 1);
    k->num_vertices = num_vertices;
    k->triangles = triangles;
    k->num_triangles = triangles ? num_triangles : 0;
    k->fps = fps;
    if (frames > UINT32_MAX) {
        cli_error("%s: %llu frames do not fit in a %s file", k->name,
                  (unsigned long long)frames, cli_kind_name(kind));
        return CLI_FAIL;
    }
    if (kind == MW_FILE_OBJ || kind == MW_FILE_OBJ_SEQUENCE || kind == CLI_FILE_GLTF)
        return CLI_OK;
    if (kind != MW_FILE_PC2 && kind != MW_FILE_MDD) {
        cli_error("%s: cannot write %s here", k->name, cli_kind_name(kind));
        return CLI_FAIL;
    }
    if (strcmp(path, "-") == 0) {
        k->f = stdout;
        k->is_stdout = 1;
    } else if (cli_outputs_add(&k->out, path, NULL, &k->f) != CLI_OK) {
        return CLI_FAIL; /* opened "w+b": read back when the header grows */
    }
    k->seekable = fseeko(k->f, 0, SEEK_CUR) == 0 && ftello(k->f) == 0;
    k->buf = malloc((size_t)num_vertices * 12);
    if (!k->buf) {
        cli_error("%s: %s", k->name, mw_strerror(MW_ENOMEM));
        return CLI_FAIL;
    }
    k->declared = frames;
    return write_header(k, frames);
}

int sink_write(sink *k, const float *xyz)
{
    if (k->failed)
        return CLI_FAIL;
    if (k->kind == CLI_FILE_GLTF) {
        k->failed = gltf_keep(k, xyz) != CLI_OK;
        return k->failed ? CLI_FAIL : CLI_OK;
    }
    if (k->kind == MW_FILE_OBJ || k->kind == MW_FILE_OBJ_SEQUENCE) {
        char name[4096];
        const char *out = k->path;
        if (k->kind == MW_FILE_OBJ_SEQUENCE) {
            if (cli_pattern_format(name, sizeof name, k->path,
                                   k->written + CLI_SEQUENCE_FIRST) != 0) {
                cli_error("%s: bad OBJ file pattern", k->path);
                k->failed = 1;
                return CLI_FAIL;
            }
            out = name;
        } else if (k->written > 0) {
            k->written++; /* one OBJ holds frame 0 only */
            return CLI_OK;
        }
        if (write_obj(k, out, xyz) != CLI_OK) {
            k->failed = 1;
            return CLI_FAIL;
        }
        k->written++;
        return CLI_OK;
    }
    if (k->written == 0 && k->num_triangles > 0 && !k->is_stdout && !k->keep_topology) {
        char *obj = cli_replace_ext(k->path, ".obj");
        int r = obj ? write_obj(k, obj, xyz) : CLI_FAIL;
        if (!obj)
            cli_error("%s: %s", k->name, mw_strerror(MW_ENOMEM));
        free(obj);
        if (r != CLI_OK) {
            k->failed = 1;
            return CLI_FAIL;
        }
    }
    if (k->written >= UINT32_MAX) {
        cli_error("%s: too many frames for a %s file", k->name, cli_kind_name(k->kind));
        k->failed = 1;
        return CLI_FAIL;
    }
    size_t n = (size_t)k->num_vertices * 12;
    mw_cache_frame_from_host(xyz, k->buf, k->num_vertices, k->kind == MW_FILE_MDD);
    if (fwrite(k->buf, 1, n, k->f) != n) {
        cli_error("%s: write error: %s", k->name, strerror(errno));
        k->failed = 1;
        return CLI_FAIL;
    }
    k->written++;
    return CLI_OK;
}

/* Moves len bytes inside f from offset from to offset to, overlapping or not. */
static int move_bytes(FILE *f, uint64_t from, uint64_t to, uint64_t len)
{
    enum { CHUNK = 1 << 20 };
    uint8_t *b = malloc(CHUNK);
    if (!b)
        return -1;
    int ok = 1;
    uint64_t done = 0;
    while (ok && done < len) {
        uint64_t n = len - done < CHUNK ? len - done : CHUNK;
        /* Forward when moving down, backward when moving up. */
        uint64_t off = to < from ? done : len - done - n;
        ok = fseeko(f, (off_t)(from + off), SEEK_SET) == 0 && fread(b, 1, n, f) == n &&
             fseeko(f, (off_t)(to + off), SEEK_SET) == 0 && fwrite(b, 1, n, f) == n;
        done += n;
    }
    free(b);
    return ok ? 0 : -1;
}

int sink_close(sink *k, int ok)
{
    int r = CLI_OK;
    if (ok && !k->failed && k->kind == CLI_FILE_GLTF)
        r = gltf_finish(k);
    free(k->frames);
    k->frames = NULL;
    if (ok && !k->failed && k->f && k->written != k->declared) {
        uint64_t old_start = k->data_start;
        if (!k->seekable) {
            cli_error("%s: the %s header says %llu frames but %llu were written, and the "
                      "output cannot seek to fix it", k->name, cli_kind_name(k->kind),
                      (unsigned long long)k->declared, (unsigned long long)k->written);
            r = CLI_FAIL;
        } else if (fflush(k->f) != 0 || fseeko(k->f, 0, SEEK_SET) != 0) {
            cli_error("%s: %s", k->name, strerror(errno));
            r = CLI_FAIL;
        } else {
            uint64_t data = k->written * (uint64_t)k->num_vertices * 12;
            size_t new_start;
            if (k->kind == MW_FILE_PC2) {
                uint8_t h[64];
                new_start = mw_pc2_write_header(h, k->num_vertices, (uint32_t)k->written,
                                                0.0f, 1.0f);
            } else {
                uint8_t *h = mdd_header(k->num_vertices, k->written, k->fps, &new_start);
                free(h);
            }
            if (new_start != old_start && move_bytes(k->f, old_start, new_start, data) != 0) {
                cli_error("%s: cannot rewrite the header: %s", k->name, strerror(errno));
                r = CLI_FAIL;
            } else if (fseeko(k->f, 0, SEEK_SET) != 0 || write_header(k, k->written) != CLI_OK) {
                r = CLI_FAIL;
            } else if (new_start < old_start &&
                       (fflush(k->f) != 0 ||
                        ftruncate(fileno(k->f), (off_t)(new_start + data)) != 0)) {
                cli_error("%s: %s", k->name, strerror(errno));
                r = CLI_FAIL;
            }
        }
    }
    if (k->f) {
        if (k->is_stdout) {
            if (fflush(k->f) != 0 && ok && r == CLI_OK) {
                cli_error("%s: write error: %s", k->name, strerror(errno));
                r = CLI_FAIL;
            }
        } else if (fclose(k->f) != 0 && ok && r == CLI_OK) {
            cli_error("%s: write error: %s", k->name, strerror(errno));
            r = CLI_FAIL;
        }
    }
    k->f = NULL;
    free(k->buf);
    k->buf = NULL;
    if (cli_outputs_finish(&k->out, ok && !k->failed && r == CLI_OK) != CLI_OK)
        r = CLI_FAIL;
    return k->failed ? CLI_FAIL : r;
}
