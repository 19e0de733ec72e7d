/*
 * Frame sources: every command reads animations through these, one frame at
 * a time. PC2 and MDD files stream from disk, .mwv streams are decoded as
 * their records arrive, and OBJ inputs (one file or a sequence) are read
 * whole through mw_anim_read.
 */
#define _POSIX_C_SOURCE 200809L
#define _FILE_OFFSET_BITS 64

#include <errno.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>

#include "cli.h"

void source_default_opts(source_opts *o)
{
    memset(o, 0, sizeof *o);
    o->truncate = UINT64_MAX;
    o->threads = 1;
}

/* ---- topology from an OBJ ---- */

/* --topology names the triangles: a file without any (a point cache, an
 * OBJ of points) is a mistake, not a mesh of 0 triangles. */
static int check_topology(const source *s)
{
    if (s->opts.topology && s->num_triangles == 0) {
        cli_error("%s: --topology: no triangles (it needs an .obj with f lines)",
                  s->opts.topology);
        return CLI_FAIL;
    }
    return CLI_OK;
}

static int load_topology(source *s, const char *path, int automatic)
{
    mw_io_error err;
    err.message[0] = '\0';
    int e = mw_anim_read(&s->topo, path, NULL, NULL, &err);
    if (e != MW_OK) {
        cli_error("%s", err.message[0] ? err.message : mw_strerror(e));
        return CLI_FAIL;
    }
    if (s->topo.num_vertices != s->num_vertices) {
        cli_error("%s: %u vertices, but %s has %u%s", path, s->topo.num_vertices, s->name,
                  s->num_vertices, automatic ? " (pass --topology to choose another OBJ)" : "");
        return CLI_FAIL;
    }
    s->num_triangles = s->topo.num_triangles;
    s->triangles = s->topo.triangles;
    return CLI_OK;
}

static int find_topology(source *s)
{
    if (s->opts.topology)
        return load_topology(s, s->opts.topology, 0) == CLI_OK ? check_topology(s) : CLI_FAIL;
    if (!s->opts.auto_topology)
        return CLI_OK;
    s->topo_path = cli_replace_ext(s->path, ".obj");
    if (!s->topo_path) {
        cli_error("%s: %s", s->name, mw_strerror(MW_ENOMEM));
        return CLI_FAIL;
    }
    if (strcmp(s->topo_path, s->path) == 0 || !cli_file_exists(s->topo_path))
        return CLI_OK;
    return load_topology(s, s->topo_path, 1);
}

/* ---- PC2 / MDD, streamed from the file ---- */

/* An MDD stores a time per frame (big-endian float32 after the counts); the
 * library says which rate they give, if any. */
static double mdd_fps(FILE *f, uint32_t frames)
{
    uint8_t *b = malloc((size_t)frames * 4);
    float *t = malloc((size_t)frames * sizeof(float));
    double fps = 0.0;
    if (b && t && fseeko(f, 8, SEEK_SET) == 0 && fread(b, 4, frames, f) == frames) {
        for (uint32_t i = 0; i < frames; i++) {
            const uint8_t *q = b + 4 * (size_t)i;
            uint32_t u = (uint32_t)q[0] << 24 | (uint32_t)q[1] << 16 | (uint32_t)q[2] << 8 | q[3];
            memcpy(&t[i], &u, 4);
        }
        fps = mw_mdd_fps_from_times(t, frames);
    }
    free(b);
    free(t);
    return fps;
}

static int cache_open(source *s)
{
    s->f = fopen(s->path, "rb");
    if (!s->f) {
        cli_error("%s: %s", s->name, strerror(errno));
        return CLI_FAIL;
    }
    size_t cap = 4096, len = 0;
    uint8_t *buf = NULL;
    int e = MW_EAGAIN;
    mw_io_limits lim;
    mw_io_default_limits(&lim);
    /* An MDD header holds a time per frame; read until the parser is satisfied. */
    const size_t max_header = 64 + 4 * (size_t)lim.max_frames;
    for (;;) {
        uint8_t *b = realloc(buf, cap);
        if (!b) {
            free(buf);
            cli_error("%s: %s", s->name, mw_strerror(MW_ENOMEM));
            return CLI_FAIL;
        }
        buf = b;
        len += fread(buf + len, 1, cap - len, s->f);
        if (ferror(s->f)) {
            free(buf);
            cli_error("%s: read error: %s", s->name, strerror(errno));
            return CLI_FAIL;
        }
        if (s->kind == MW_FILE_PC2)
            e = mw_pc2_parse_header(buf, len, &s->header);
        else
            e = mw_mdd_parse_header(buf, len, &s->header);
        if (e != MW_EAGAIN || len < cap || cap >= max_header)
            break;
        cap *= 2;
        if (cap > max_header)
            cap = max_header;
    }
    if (e != MW_OK) {
        /* The memory reader explains what is wrong with the header. */
        mw_io_error err;
        mw_anim tmp;
        err.message[0] = '\0';
        memset(&tmp, 0, sizeof tmp);
        if (s->kind == MW_FILE_PC2)
            mw_pc2_read_memory(&tmp, buf, len, NULL, s->path, &err);
        else
            mw_mdd_read_memory(&tmp, buf, len, NULL, s->path, &err);
        mw_anim_free(&tmp);
        free(buf);
        if (err.message[0])
            cli_error("%s", err.message);
        else if (e == MW_EAGAIN)
            cli_error("%s: truncated %s header", s->name, cli_kind_name(s->kind));
        else
            cli_error("%s: not a %s file (%s)", s->name, s->kind == MW_FILE_PC2 ? "PC2" : "MDD",
                      mw_strerror(e));
        return CLI_FAIL;
    }
    free(buf);
    const mw_cache_header *h = &s->header;
    if (h->num_vertices == 0 || h->num_vertices > lim.max_vertices ||
        h->num_frames > lim.max_frames || h->frame_bytes != (size_t)h->num_vertices * 12) {
        cli_error("%s: unsupported %s header: %u vertices, %u frames", s->name,
                  cli_kind_name(s->kind), h->num_vertices, h->num_frames);
        return CLI_FAIL;
    }
    /* A file too short for its header's frames fails now, before any output. */
    struct stat st;
    if (fstat(fileno(s->f), &st) == 0 && S_ISREG(st.st_mode)) {
        uint64_t size = (uint64_t)st.st_size;
        uint64_t have = size > h->header_bytes ? (size - h->header_bytes) / h->frame_bytes : 0;
        if (size < h->header_bytes || have < h->num_frames) {
            cli_error("%s: truncated: %llu of %u frames", s->name, (unsigned long long)have,
                      h->num_frames);
            return CLI_FAIL;
        }
    }
    /* PC2's sampleRate is a step in frames, not a rate: no fps. */
    s->fps = s->kind == MW_FILE_MDD ? mdd_fps(s->f, h->num_frames) : 0.0;
    if (fseeko(s->f, (off_t)h->header_bytes, SEEK_SET) != 0) {
        cli_error("%s: %s", s->name, strerror(errno));
        return CLI_FAIL;
    }
    s->frame_bytes = malloc(h->frame_bytes);
    if (!s->frame_bytes) {
        cli_error("%s: %s", s->name, mw_strerror(MW_ENOMEM));
        return CLI_FAIL;
    }
    s->num_vertices = h->num_vertices;
    s->num_frames = h->num_frames;
    return find_topology(s);
}

static int cache_next(source *s, float *xyz)
{
    if (s->produced >= s->num_frames)
        return 0;
    size_t got = fread(s->frame_bytes, 1, s->header.frame_bytes, s->f);
    if (got != s->header.frame_bytes) {
        if (ferror(s->f))
            cli_error("%s: read error in frame %llu: %s", s->name,
                      (unsigned long long)s->produced, strerror(errno));
        else
            cli_error("%s: truncated after frame %llu of %llu", s->name,
                      (unsigned long long)s->produced, (unsigned long long)s->num_frames);
        return -1;
    }
    mw_cache_frame_to_host(s->frame_bytes, xyz, s->num_vertices, s->header.big_endian);
    s->produced++;
    return 1;
}

/* ---- OBJ and OBJ sequences, read whole ---- */

/* The counts of a whole animation read into s->anim. */
static void take_anim(source *s)
{
    s->num_vertices = s->anim.num_vertices;
    s->num_frames = s->anim.num_frames;
    s->num_triangles = s->anim.num_triangles;
    s->triangles = s->anim.triangles;
    s->fps = s->anim.fps;
}

static int anim_open(source *s)
{
    mw_io_error err;
    err.message[0] = '\0';
    int e = mw_anim_read(&s->anim, s->path, s->opts.topology, NULL, &err);
    if (e != MW_OK) {
        cli_error("%s", err.message[0] ? err.message : mw_strerror(e));
        return CLI_FAIL;
    }
    take_anim(s);
    return check_topology(s);
}

/* A scene, baked whole by the importer into the same mw_anim. */
static int scene_open(source *s)
{
    if (s->opts.topology) {
        cli_error("%s: --topology: a scene holds its own triangles", s->name);
        return CLI_FAIL;
    }
    if (import_bake(&s->anim, s->path, &s->opts.scene) != CLI_OK)
        return CLI_FAIL;
    take_anim(s);
    return CLI_OK;
}

static int anim_next(source *s, float *xyz)
{
    if (s->produced >= s->anim.num_frames)
        return 0;
    size_t n = (size_t)s->num_vertices * 3;
    memcpy(xyz, s->anim.positions + (size_t)s->produced * n, n * sizeof(float));
    s->produced++;
    return 1;
}

/* ---- .mwv, decoded as it is read ---- */

/* Records read at once when the decoder has threads. */
#define PUMP_AHEAD 16

static void stream_warn(source *s, const char *what, uint64_t at, const char *why)
{
    s->warned++;
    if (s->warned == 1)
        cli_warn("%s: %s at byte %llu: %s; going on (--strategy play)", s->name, what,
                 (unsigned long long)at, why);
}

/* A packet the decoder rejected: an error with wait, a warning with play.
 * With threads, the decoder reports it when it has taken it, which may be
 * a few records after it. 1 when going on, -1 on an error (printed). */
static int packet_error(source *s, uint64_t at, int e)
{
    const char *where = s->opts.threads == 1 ? "packet at byte" : "packet at or before byte";
    if (!s->opts.play) {
        cli_error("%s: %s %llu: %s", s->name, where, (unsigned long long)at, mw_strerror(e));
        return -1;
    }
    stream_warn(s, s->opts.threads == 1 ? "packet" : "packet at or before", at, mw_strerror(e));
    return 1;
}

/* At the end of the input: what the decoder's threads found last. */
static int mwv_flush(source *s)
{
    int e = mw_decoder_flush(s->dec);
    return e < 0 && packet_error(s, s->rd.pos, e) < 0 ? -1 : 0;
}

/* Feeds the next record to the decoder: 1 when one was read, 0 at the end of
 * the input, -1 on an error (printed). */
static int mwv_pump(source *s)
{
    for (;;) {
        const uint8_t *payload;
        size_t size;
        uint64_t end;
        uint64_t at = s->rd.pos;
        mwv_status st = mwv_next(&s->rd, &payload, &size, &end);
        switch (st) {
        case MWV_RECORD: {
            int e = mw_decoder_send_packet(s->dec, payload, size);
            /* play: each packet taken before the next frame is asked for,
             * so that a loss is seen at the same frame whatever the threads */
            if (e >= 0 && s->opts.play)
                e = mw_decoder_flush(s->dec);
            mw_packet_info pi;
            if (s->have_info && mw_packet_probe(payload, size, &pi) == MW_OK &&
                pi.type != MW_PACKET_HEADER) {
                /* Nothing sent later changes frames before this point: in time
                 * order, nodes come sorted by their first frame; in any order,
                 * segments come one after the other. */
                uint64_t settled = s->info.order == MW_ORDER_TIME ? pi.first_frame
                                                                  : pi.segment_start;
                if (pi.type == MW_PACKET_END)
                    settled = 0;
                if (settled > s->settled)
                    s->settled = settled;
            }
            if (e == MW_OK || e == MW_EAGAIN)
                return 1;
            return packet_error(s, at, e);
        }
        case MWV_NEWSTREAM:
            cli_error("%s: a second stream starts at byte %llu; one file holds one stream",
                      s->name, (unsigned long long)at);
            return -1;
        case MWV_BAD:
            if (!s->opts.play || at == 0) {
                if (at == 0)
                    cli_error("%s: not a meshwave stream (no valid record at byte 0)", s->name);
                else
                    cli_error("%s: corrupt record at byte %llu (bad framing or checksum)",
                              s->name, (unsigned long long)at);
                return -1;
            }
            stream_warn(s, "corrupt record", at, "bad framing or checksum");
            mwv_skip_bad(&s->rd);
            continue;
        case MWV_CUT:
            s->cut = 1;
            if (!s->rd.limited) {
                if (!s->opts.play) {
                    cli_error("%s: truncated: the record at byte %llu is cut short", s->name,
                              (unsigned long long)at);
                    return -1;
                }
                stream_warn(s, "truncated record", at, "cut short");
            }
            s->bytes = s->rd.pos;
            return mwv_flush(s);
        case MWV_END:
            s->bytes = s->rd.pos;
            return mwv_flush(s);
        case MWV_NOMEM:
            cli_error("%s: %s", s->name, mw_strerror(MW_ENOMEM));
            return -1;
        case MWV_IOERR:
        default:
            cli_error("%s: read error: %s", s->name, strerror(errno));
            return -1;
        }
    }
}

static int mwv_open_source(source *s)
{
    if (mwv_open(&s->rd, s->path, s->opts.truncate) != CLI_OK)
        return CLI_FAIL;
    mw_decoder_settings ds;
    mw_decoder_default_settings(&ds);
    ds.threads = s->opts.threads;
    int e = mw_decoder_open(&s->dec, &ds);
    if (e != MW_OK) {
        cli_error("%s: %s", s->name, mw_strerror(e));
        return CLI_FAIL;
    }
    while (mw_decoder_get_info(s->dec, &s->info) != MW_OK) {
        int p = mwv_pump(s);
        if (p < 0)
            return CLI_FAIL;
        if (p == 0) {
            if (s->rd.pos == 0 && !s->cut)
                cli_error("%s: empty file", s->name);
            else if (s->rd.limited)
                cli_error("%s: no stream header in the first %llu bytes", s->name,
                          (unsigned long long)s->opts.truncate);
            else
                cli_error("%s: no stream header", s->name);
            return CLI_FAIL;
        }
    }
    s->have_info = 1;
    s->num_vertices = s->info.num_vertices;
    s->num_triangles = s->info.num_triangles;
    s->triangles = s->info.triangles;
    s->num_frames = s->info.total_frames;
    s->fps = s->info.fps_den ? (double)s->info.fps_num / s->info.fps_den : 0.0;
    if (s->num_vertices == 0) {
        cli_error("%s: the stream has no vertices", s->name);
        return CLI_FAIL;
    }
    s->last = malloc((size_t)s->num_vertices * 3 * sizeof(float));
    s->pend = malloc((size_t)s->num_vertices * 3 * sizeof(float));
    if (!s->last || !s->pend) {
        cli_error("%s: %s", s->name, mw_strerror(MW_ENOMEM));
        return CLI_FAIL;
    }
    return CLI_OK;
}

static int mwv_next_frame(source *s, float *xyz)
{
    size_t n = (size_t)s->num_vertices * 3;
    if (s->have_pend) {
        if (s->produced < s->pend_frame) {
            memcpy(xyz, s->last, n * sizeof(float));
        } else {
            memcpy(xyz, s->pend, n * sizeof(float));
            memcpy(s->last, xyz, n * sizeof(float));
            s->have_pend = 0;
        }
        s->produced++;
        return 1;
    }
    for (;;) {
        uint64_t frame = 0;
        int e;
        if (!s->ended) {
            e = mw_decoder_get_frame(s->dec, MW_FRAME_COMPLETE, xyz, &frame);
            /* play, after a loss: frames that can no longer improve go out
             * best effort now, so that the decoder need not hold the rest of
             * the stream behind a frame that will never be complete. */
            if (e == MW_EAGAIN && s->opts.play && s->warned && s->produced < s->settled)
                e = mw_decoder_get_frame(s->dec, MW_FRAME_BEST_EFFORT, xyz, &frame);
        } else if (s->opts.play) {
            e = mw_decoder_get_frame(s->dec, MW_FRAME_BEST_EFFORT, xyz, &frame);
        } else {
            /* wait: only frames that were complete when the input ended */
            if (s->produced >= s->complete_at_end)
                return 0;
            e = mw_decoder_get_frame(s->dec, MW_FRAME_COMPLETE, xyz, &frame);
        }
        if (e == MW_OK) {
            if (frame < s->produced)
                continue; /* already handed out */
            if (frame > s->produced) {
                /* A hole in the frame numbers: repeat the previous frame so that
                 * the output stays aligned with the stream's frame numbers. */
                if (!s->warned)
                    cli_warn("%s: frames %llu-%llu are missing; repeating the previous frame",
                             s->name, (unsigned long long)s->produced,
                             (unsigned long long)(frame - 1));
                s->warned++;
                memcpy(s->pend, xyz, n * sizeof(float));
                s->pend_frame = frame;
                s->have_pend = 1;
                if (!s->have_last) {
                    memcpy(s->last, xyz, n * sizeof(float));
                    s->have_last = 1;
                }
                memcpy(xyz, s->last, n * sizeof(float));
                s->produced++;
                return 1;
            }
            memcpy(s->last, xyz, n * sizeof(float));
            s->have_last = 1;
            s->produced++;
            return 1;
        }
        if (e == MW_EEOF) {
            /* Every frame is out; read the rest so that a damaged tail
             * (the END record, say) is still reported. */
            int p = 1;
            while (!s->ended && (p = mwv_pump(s)) > 0) {
            }
            if (p < 0)
                return -1;
            if (!s->ended) {
                s->complete_at_end = mw_decoder_frames_complete(s->dec);
                mw_decoder_end(s->dec);
                s->ended = 1;
            }
            return 0;
        }
        if (e != MW_EAGAIN) {
            cli_error("%s: frame %llu: %s", s->name, (unsigned long long)s->produced,
                      mw_strerror(e));
            return -1;
        }
        if (s->ended)
            return 0;
        /* With threads, several records at a time, for the threads to decode
         * side by side (wait only: its frames do not depend on when they are
         * asked for). */
        unsigned ahead = s->opts.threads != 1 && !s->opts.play ? PUMP_AHEAD : 1;
        int p = 1;
        for (unsigned i = 0; i < ahead && p > 0; i++)
            p = mwv_pump(s);
        if (p < 0)
            return -1;
        if (p == 0) {
            s->complete_at_end = mw_decoder_frames_complete(s->dec);
            mw_decoder_end(s->dec);
            s->ended = 1;
        }
    }
}

/* ---- dispatch ---- */

int source_open(source *s, const char *path, const source_opts *o)
{
    memset(s, 0, sizeof *s);
    s->path = path;
    s->name = cli_display_name(path, 0);
    s->opts = *o;
    s->kind = cli_kind(path, NULL);
    if (o->topology && cli_kind(o->topology, NULL) != MW_FILE_OBJ) {
        cli_error("%s: --topology takes an .obj mesh with faces", o->topology);
        return CLI_FAIL;
    }
    switch (s->kind) {
    case MW_FILE_PC2:
    case MW_FILE_MDD:
        return cache_open(s);
    case MW_FILE_OBJ:
    case MW_FILE_OBJ_SEQUENCE:
        return anim_open(s);
    case MW_FILE_MWV:
        return mwv_open_source(s);
    default:
        if (cli_kind_is_scene(s->kind))
            return scene_open(s);
        cli_error("%s: unknown file type (expected .pc2, .mdd, .obj, an OBJ pattern, .mwv or "
                  "a scene such as .fbx, .gltf, .dae, .md2)", s->name);
        return CLI_FAIL;
    }
}

/* Every command refuses a non-finite position, naming where it is: the
 * encoder cannot code one and a metric over one means nothing. */
static int check_finite(const source *s, const float *xyz)
{
    static const char axis[] = "xyz";
    for (size_t i = 0; i < (size_t)s->num_vertices * 3; i++) {
        if (!isfinite(xyz[i])) {
            cli_error("%s: frame %llu, vertex %zu: %c = %g is not a finite position", s->name,
                      (unsigned long long)(s->produced - 1), i / 3, axis[i % 3],
                      (double)xyz[i]);
            return -1;
        }
    }
    return 1;
}

int source_next(source *s, float *xyz)
{
    int r;
    switch (s->kind) {
    case MW_FILE_PC2:
    case MW_FILE_MDD:
        r = cache_next(s, xyz);
        break;
    case MW_FILE_OBJ:
    case MW_FILE_OBJ_SEQUENCE:
        r = anim_next(s, xyz);
        break;
    case MW_FILE_MWV:
        r = mwv_next_frame(s, xyz);
        break;
    default:
        if (!cli_kind_is_scene(s->kind))
            return -1;
        r = anim_next(s, xyz);
        break;
    }
    return r == 1 ? check_finite(s, xyz) : r;
}

int source_finish(source *s)
{
    if (s->kind != MW_FILE_MWV)
        return CLI_OK;
    if (s->warned > 1)
        cli_warn("%s: %d problems in the stream were skipped", s->name, s->warned);
    if (!s->opts.play && s->opts.truncate == UINT64_MAX && s->num_frames &&
        s->produced < s->num_frames) {
        cli_error("%s: the stream ends early: %llu of %llu frames are complete", s->name,
                  (unsigned long long)s->produced, (unsigned long long)s->num_frames);
        return CLI_FAIL;
    }
    return CLI_OK;
}

void source_close(source *s)
{
    if (s->f)
        fclose(s->f);
    s->f = NULL;
    free(s->frame_bytes);
    s->frame_bytes = NULL;
    mw_anim_free(&s->anim);
    mw_anim_free(&s->topo);
    free(s->topo_path);
    s->topo_path = NULL;
    if (s->kind == MW_FILE_MWV) {
        mw_decoder_close(&s->dec);
        mwv_close(&s->rd);
    }
    free(s->last);
    free(s->pend);
    s->last = s->pend = NULL;
}
