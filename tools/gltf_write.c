/*
 * An animation as glTF 2.0 (.glb, or .gltf with its buffer inline), played
 * by any viewer: one mesh whose POSITION is frame 0 and one morph target
 * per later frame (its offset from frame 0), driven by a weights animation
 * that brings target f-1 to 1 at frame f with LINEAR interpolation, so
 * between two frames exactly two targets blend. doc/formats.md says why.
 */
#define _POSIX_C_SOURCE 200809L

#include <errno.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "cli.h"
#include "gltf_write.h"

enum { GL_FLOAT = 5126, GL_UNSIGNED_INT = 5125, GL_ARRAY_BUFFER = 34962,
       GL_ELEMENT_ARRAY_BUFFER = 34963 };

#define B64_PREFIX "data:application/octet-stream;base64,"

typedef struct bin {
    FILE *f;      /* the binary chunk, or NULL to count only */
    uint64_t size;
    int err;
    /* .gltf: the bytes go out in base64, three at a time */
    int base64;
    uint8_t tail[3];
    int ntail;
} bin;

static void b64_put(bin *b, const uint8_t *p, int n)
{
    static const char al[] =
        "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
    uint32_t v = (uint32_t)p[0] << 16 | (n > 1 ? (uint32_t)p[1] << 8 : 0) | (n > 2 ? p[2] : 0);
    char o[4] = {al[v >> 18 & 63], al[v >> 12 & 63], n > 1 ? al[v >> 6 & 63] : '=',
                 n > 2 ? al[v & 63] : '='};
    if (fwrite(o, 1, 4, b->f) != 4)
        b->err = 1;
}

static void bin_bytes(bin *b, const uint8_t *p, size_t n)
{
    b->size += n;
    if (!b->f)
        return;
    if (!b->base64) {
        if (fwrite(p, 1, n, b->f) != n)
            b->err = 1;
        return;
    }
    for (size_t i = 0; i < n; i++) {
        b->tail[b->ntail++] = p[i];
        if (b->ntail == 3) {
            b64_put(b, b->tail, 3);
            b->ntail = 0;
        }
    }
}

static void bin_u32(bin *b, uint32_t v)
{
    const uint8_t le[4] = {(uint8_t)v, (uint8_t)(v >> 8), (uint8_t)(v >> 16), (uint8_t)(v >> 24)};
    bin_bytes(b, le, 4);
}

static void bin_f32(bin *b, float x)
{
    uint32_t u;
    memcpy(&u, &x, 4);
    bin_u32(b, u);
}

/* The offsets every view starts at, from the counts alone. */
typedef struct layout {
    uint32_t nv, nt, targets;
    uint64_t indices, base, deltas, times, weights, end;
} layout;

static void plan(layout *l, uint32_t nv, uint32_t nt, uint64_t frames)
{
    l->nv = nv;
    l->nt = nt;
    l->targets = (uint32_t)(frames - 1);
    l->indices = 0;
    l->base = (uint64_t)nt * 12;
    l->deltas = l->base + (uint64_t)nv * 12;
    l->times = l->deltas + (uint64_t)l->targets * nv * 12;
    l->weights = l->times + frames * 4;
    l->end = l->weights + frames * (uint64_t)l->targets * 4;
}

static void minmax(const float *p, size_t nv, float mn[3], float mx[3])
{
    for (int c = 0; c < 3; c++)
        mn[c] = mx[c] = p[c];
    for (size_t v = 1; v < nv; v++)
        for (int c = 0; c < 3; c++) {
            float x = p[3 * v + c];
            mn[c] = x < mn[c] ? x : mn[c];
            mx[c] = x > mx[c] ? x : mx[c];
        }
}

static void json_vec3(FILE *j, const char *key, const float v[3])
{
    fprintf(j, ",\"%s\":[", key);
    for (int c = 0; c < 3; c++) {
        fputs(c ? "," : "", j);
        cli_json_double(j, v[c]);
    }
    fputc(']', j);
}

static void json_position(FILE *j, uint32_t view, uint64_t offset, uint32_t nv,
                          const float mn[3], const float mx[3])
{
    fprintf(j, "{\"bufferView\":%u,\"byteOffset\":%llu,\"componentType\":%d,\"count\":%u,"
               "\"type\":\"VEC3\"", view, (unsigned long long)offset, GL_FLOAT, nv);
    json_vec3(j, "min", mn);
    json_vec3(j, "max", mx);
    fputc('}', j);
}

/* Target f's offsets from frame 0, as float32; out has 3 * nv floats. */
static void delta(const float *pos, uint32_t nv, uint32_t f, float *out)
{
    const float *p = pos + (size_t)f * nv * 3;
    for (size_t i = 0; i < (size_t)nv * 3; i++)
        out[i] = p[i] - pos[i];
}

static int write_json(FILE *j, const layout *l, const float *pos, uint64_t frames, double fps,
                      const char *uri, float *scratch)
{
    fputs("{\"asset\":{\"version\":\"2.0\",\"generator\":\"meshwave\"},\"scene\":0,"
          "\"scenes\":[{\"nodes\":[0]}],\"nodes\":[{\"mesh\":0,\"name\":\"meshwave\"}],", j);
    /* buffer views: indices, base, deltas, times, weights */
    fprintf(j, "\"buffers\":[{\"byteLength\":%llu", (unsigned long long)l->end);
    if (uri) {
        fputs(",\"uri\":\"", j);
        fputs(uri, j);
        fputc('"', j);
    }
    /* views: indices (when there are triangles), base, deltas, times, weights */
    uint32_t vb = l->nt ? 1 : 0, ab = vb;
    fputs("}],\"bufferViews\":[", j);
    if (l->nt)
        fprintf(j, "{\"buffer\":0,\"byteOffset\":%llu,\"byteLength\":%llu,\"target\":%d},",
                (unsigned long long)l->indices, (unsigned long long)(l->base - l->indices),
                GL_ELEMENT_ARRAY_BUFFER);
    fprintf(j, "{\"buffer\":0,\"byteOffset\":%llu,\"byteLength\":%llu,\"target\":%d}",
            (unsigned long long)l->base, (unsigned long long)(l->deltas - l->base),
            GL_ARRAY_BUFFER);
    if (l->targets) {
        /* Every target's accessor shares this view, which then needs a stride. */
        fprintf(j, ",{\"buffer\":0,\"byteOffset\":%llu,\"byteLength\":%llu,\"byteStride\":12,"
                   "\"target\":%d}", (unsigned long long)l->deltas, (unsigned long long)(l->times - l->deltas),
                GL_ARRAY_BUFFER);
        fprintf(j, ",{\"buffer\":0,\"byteOffset\":%llu,\"byteLength\":%llu}",
                (unsigned long long)l->times, (unsigned long long)(l->weights - l->times));
        fprintf(j, ",{\"buffer\":0,\"byteOffset\":%llu,\"byteLength\":%llu}",
                (unsigned long long)l->weights, (unsigned long long)(l->end - l->weights));
    }
    /* accessors in the same order, one per target */
    fputs("],\"accessors\":[", j);
    if (l->nt)
        fprintf(j, "{\"bufferView\":0,\"componentType\":%d,\"count\":%llu,"
                   "\"type\":\"SCALAR\"},", GL_UNSIGNED_INT, (unsigned long long)l->nt * 3);
    float mn[3], mx[3];
    minmax(pos, l->nv, mn, mx);
    json_position(j, vb, 0, l->nv, mn, mx);
    for (uint32_t t = 0; t < l->targets; t++) {
        delta(pos, l->nv, t + 1, scratch);
        minmax(scratch, l->nv, mn, mx);
        fputc(',', j);
        json_position(j, vb + 1, (uint64_t)t * l->nv * 12, l->nv, mn, mx);
    }
    double rate = fps > 0 ? fps : 25.0;
    if (l->targets) {
        fprintf(j, ",{\"bufferView\":%u,\"componentType\":%d,\"count\":%llu,"
                   "\"type\":\"SCALAR\",\"min\":[0],\"max\":[", vb + 2, GL_FLOAT,
                (unsigned long long)frames);
        cli_json_double(j, (float)((double)(frames - 1) / rate));
        fprintf(j, "]},{\"bufferView\":%u,\"componentType\":%d,\"count\":%llu,"
                   "\"type\":\"SCALAR\"}", vb + 3, GL_FLOAT,
                (unsigned long long)(frames * l->targets));
    }
    fprintf(j, "],\"meshes\":[{\"name\":\"meshwave\",\"primitives\":[{\"attributes\":"
          "{\"POSITION\":%u}", ab);
    if (l->nt)
        fputs(",\"indices\":0,\"mode\":4", j);
    else
        fputs(",\"mode\":0", j);
    if (l->targets) {
        fputs(",\"targets\":[", j);
        for (uint32_t t = 0; t < l->targets; t++)
            fprintf(j, "%s{\"POSITION\":%u}", t ? "," : "", ab + 1 + t);
        fputs("]}],\"weights\":[", j);
        for (uint32_t t = 0; t < l->targets; t++)
            fputs(t ? ",0" : "0", j);
        fprintf(j, "]}],\"animations\":[{\"name\":\"meshwave\",\"samplers\":[{\"input\":%u,"
                   "\"output\":%u,\"interpolation\":\"LINEAR\"}],\"channels\":[{\"sampler\":0,"
                   "\"target\":{\"node\":0,\"path\":\"weights\"}}]}]}",
                ab + 1 + l->targets, ab + 2 + l->targets);
    } else {
        fputs("}]}]}", j);
    }
    return ferror(j) ? -1 : 0;
}

static void write_bin(bin *b, const layout *l, const float *pos, uint64_t frames,
                      const uint32_t *tri, double fps, float *scratch)
{
    for (size_t i = 0; i < (size_t)l->nt * 3; i++)
        bin_u32(b, tri[i]);
    for (size_t i = 0; i < (size_t)l->nv * 3; i++)
        bin_f32(b, pos[i]);
    for (uint32_t t = 0; t < l->targets; t++) {
        delta(pos, l->nv, t + 1, scratch);
        for (size_t i = 0; i < (size_t)l->nv * 3; i++)
            bin_f32(b, scratch[i]);
    }
    if (!l->targets)
        return;
    double rate = fps > 0 ? fps : 25.0;
    for (uint64_t f = 0; f < frames; f++)
        bin_f32(b, (float)((double)f / rate));
    /* Frame f: target f-1 at 1, every other at 0 (frame 0 is the base). */
    for (uint64_t f = 0; f < frames; f++)
        for (uint32_t t = 0; t < l->targets; t++)
            bin_f32(b, f >= 1 && t == f - 1 ? 1.0f : 0.0f);
}

int gltf_write(FILE *out, const char *name, int binary, const float *positions,
               uint32_t num_vertices, uint64_t frames, const uint32_t *triangles,
               uint32_t num_triangles, double fps)
{
    layout l;
    if (frames == 0 || frames > GLTF_MAX_FRAMES) {
        cli_error("%s: glTF output takes 1 to %u frames (one morph target each), not %llu",
                  name, GLTF_MAX_FRAMES, (unsigned long long)frames);
        return CLI_FAIL;
    }
    plan(&l, num_vertices, num_triangles, frames);
    if (l.end > UINT32_MAX - 64) {
        cli_error("%s: %llu bytes do not fit in one glTF buffer (at most 4 GiB)", name,
                  (unsigned long long)l.end);
        return CLI_FAIL;
    }
    float *scratch = malloc((size_t)num_vertices * 3 * sizeof(float));
    char *js = NULL;
    size_t js_len = 0;
    FILE *j = scratch ? open_memstream(&js, &js_len) : NULL;
    int ok = j != NULL;
    if (ok) {
        char *uri = NULL;
        if (!binary) {
            /* The whole buffer, inline: base64 of l.end bytes. */
            size_t ulen = strlen(B64_PREFIX) + (size_t)(l.end + 2) / 3 * 4 + 1;
            uri = malloc(ulen);
            FILE *u = uri ? fmemopen(uri, ulen, "w") : NULL;
            ok = u != NULL;
            if (ok) {
                fputs(B64_PREFIX, u);
                bin b = {.f = u, .base64 = 1};
                write_bin(&b, &l, positions, frames, triangles, fps, scratch);
                if (b.ntail)
                    b64_put(&b, b.tail, b.ntail);
                fputc('\0', u);
                ok = !b.err && fclose(u) == 0;
            }
        }
        ok = ok && write_json(j, &l, positions, frames, fps, binary ? NULL : uri, scratch) == 0;
        ok = fclose(j) == 0 && ok;
        free(uri);
    }
    if (!ok) {
        cli_error("%s: %s", name, mw_strerror(MW_ENOMEM));
        free(js);
        free(scratch);
        return CLI_FAIL;
    }
    bin o = {.f = out};
    if (binary) {
        /* GLB: header, JSON chunk padded with spaces, BIN chunk padded with zeros. */
        uint32_t jpad = (uint32_t)((4 - js_len % 4) % 4);
        uint32_t jlen = (uint32_t)js_len + jpad;
        uint32_t blen = (uint32_t)((l.end + 3) / 4 * 4);
        bin_u32(&o, 0x46546C67); /* "glTF" */
        bin_u32(&o, 2);
        bin_u32(&o, 12 + 8 + jlen + 8 + blen);
        bin_u32(&o, jlen);
        bin_u32(&o, 0x4E4F534A); /* "JSON" */
        bin_bytes(&o, (const uint8_t *)js, js_len);
        bin_bytes(&o, (const uint8_t *)"   ", jpad);
        bin_u32(&o, blen);
        bin_u32(&o, 0x004E4942); /* "BIN\0" */
        write_bin(&o, &l, positions, frames, triangles, fps, scratch);
        bin_bytes(&o, (const uint8_t *)"\0\0\0", (size_t)(blen - l.end));
    } else {
        bin_bytes(&o, (const uint8_t *)js, js_len);
        bin_bytes(&o, (const uint8_t *)"\n", 1);
    }
    free(js);
    free(scratch);
    if (o.err) {
        cli_error("%s: write error: %s", name, strerror(errno));
        return CLI_FAIL;
    }
    return CLI_OK;
}
