/* meshwave info: what a .mwv holds, and when its frames become complete. */
#define _POSIX_C_SOURCE 200809L

#include <errno.h>
#include <stdlib.h>
#include <string.h>

#include "cli.h"

static const char info_help[] =
    "usage: meshwave info IN.mwv|SCENE [--schedule] [--json]\n"
    "\n"
    "Prints what a .mwv stream holds ('-' reads it from stdin): vertices, triangles,\n"
    "frames, fps, profile, prefilter, order, segment length, the segments (each one's\n"
    "frames), bytes, bpfv (every byte of the file, topology included) and the packets\n"
    "by type. On a scene (.fbx, .gltf, .dae, .x, .md2... read through Assimp) it lists the\n"
    "clips (name, duration, frames at their own rate, channels) and the meshes (name,\n"
    "vertices, triangles, bones, morph targets).\n"
    "\n"
    "  --schedule   also decode the stream and list, after each record, its end offset in\n"
    "               the file and how many frames are then complete\n"
    "  --json       one JSON object: bytes, vertices, triangles, frames, fps, bpfv,\n"
    "               packets {header, key, nodes, end, total}, segments [{index, start,\n"
    "               frames}, ...], ... and with --schedule\n"
    "               \"schedule\": [{\"end\": BYTES, \"complete\": FRAMES}, ...]\n"
    "  -h, --help   show this help\n";

enum { O_SCHEDULE, O_JSON, O_HELP };

static const cli_opt info_opts[] = {
    [O_SCHEDULE] = {"schedule", 0, 0},
    [O_JSON] = {"json", 0, 0},
    [O_HELP] = {"help", 'h', 0},
    {NULL, 0, 0},
};

typedef struct step {
    uint64_t end;
    uint64_t complete;
} step;

/* A segment as its packets place it (from format version 3 the encoder
 * chooses where they start). */
typedef struct seg_span {
    uint32_t index;
    uint64_t start;
    uint32_t frames;
} seg_span;

/* The segments shown in the text form; JSON lists them all. */
#define SHOW_SEGMENTS 8

/* p, an array of *cap elements of size bytes holding n, with room for one
 * more (doubling; first: the first allocation's count); NULL when out of
 * memory, p then unchanged. */
static void *room_for_one(void *p, size_t *cap, size_t n, size_t size, size_t first)
{
    if (n < *cap)
        return p;
    size_t c = *cap ? *cap * 2 : first;
    void *b = realloc(p, c * size);
    if (b)
        *cap = c;
    return b;
}

static const char *profile_name(mw_profile p)
{
    return p == MW_PROFILE_PAPER ? "paper" : p == MW_PROFILE_DEFAULT ? "default" : "unknown";
}

static const char *prefilter_name(mw_prefilter p)
{
    switch (p) {
    case MW_PREFILTER_POSITION: return "position";
    case MW_PREFILTER_VELOCITY: return "velocity";
    case MW_PREFILTER_ACCELERATION: return "acceleration";
    default: return "unknown";
    }
}

static const char *order_name(mw_order o)
{
    switch (o) {
    case MW_ORDER_TIME: return "time";
    case MW_ORDER_DEPTH_FIRST: return "depth-first";
    case MW_ORDER_PROGRESSIVE: return "progressive";
    default: return "unknown";
    }
}

int cmd_info(int argc, char **argv)
{
    const char *cmd = "info";
    const char *input = NULL;
    int schedule = 0, json = 0;
    cli_args a;
    cli_args_init(&a, argc, argv, info_opts, cmd, &input, 1);
    while (cli_next(&a)) {
        switch (a.id) {
        case O_SCHEDULE: schedule = 1; break;
        case O_JSON: json = 1; break;
        case O_HELP: fputs(info_help, stdout); return CLI_OK;
        }
    }
    if (a.bad)
        return CLI_USAGE;
    if (!input)
        return cli_usage_error(cmd, "missing IN.mwv");
    if (cli_kind_is_scene(cli_kind(input, NULL)))
        return import_info(input, json);
    if (cli_kind(input, NULL) != MW_FILE_MWV)
        return cli_usage_error(cmd, "'%s' is neither a .mwv nor a scene", input);

    int status = CLI_FAIL;
    mwv_reader rd;
    mw_decoder *dec = NULL;
    mw_stream_info info;
    int have_info = 0;
    float *scratch = NULL;
    step *steps = NULL;
    size_t nsteps = 0, capsteps = 0;
    seg_span *segs = NULL;
    size_t nsegs = 0, capsegs = 0;
    uint64_t counts[4] = {0, 0, 0, 0}, packets = 0, last_frame_end = 0;
    if (mwv_open(&rd, input, UINT64_MAX) != CLI_OK)
        return CLI_FAIL;
    mw_decoder_settings ds;
    mw_decoder_default_settings(&ds);
    int e = mw_decoder_open(&dec, &ds);
    if (e != MW_OK) {
        cli_error("%s: %s", rd.name, mw_strerror(e));
        goto done;
    }
    for (;;) {
        const uint8_t *payload;
        size_t size;
        uint64_t end, at = rd.pos;
        mwv_status st = mwv_next(&rd, &payload, &size, &end);
        if (st == MWV_END)
            break;
        if (st == MWV_BAD) {
            if (at == 0)
                cli_error("%s: not a meshwave stream (no valid record at byte 0)", rd.name);
            else
                cli_error("%s: corrupt record at byte %llu (bad framing or checksum)", rd.name,
                          (unsigned long long)at);
            goto done;
        }
        if (st == MWV_NEWSTREAM) {
            cli_error("%s: a second stream starts at byte %llu; one file holds one stream",
                      rd.name, (unsigned long long)at);
            goto done;
        }
        if (st == MWV_CUT) {
            cli_error("%s: truncated: the record at byte %llu is cut short", rd.name,
                      (unsigned long long)at);
            goto done;
        }
        if (st != MWV_RECORD) {
            cli_error("%s: %s", rd.name,
                      st == MWV_NOMEM ? mw_strerror(MW_ENOMEM) : strerror(errno));
            goto done;
        }
        mw_packet_info pi;
        e = mw_packet_probe(payload, size, &pi);
        if (e != MW_OK) {
            cli_error("%s: packet at byte %llu: %s", rd.name, (unsigned long long)at,
                      mw_strerror(e));
            goto done;
        }
        packets++;
        if ((unsigned)pi.type < 4)
            counts[pi.type]++;
        if (pi.type != MW_PACKET_HEADER && pi.last_frame + 1 > last_frame_end)
            last_frame_end = pi.last_frame + 1;
        if ((pi.type == MW_PACKET_KEY || pi.type == MW_PACKET_NODES) &&
            (!nsegs || segs[nsegs - 1].index != pi.segment)) {
            /* A stream sends a segment's packets together: a new index
             * is a new segment (a repeat of an earlier one is listed again). */
            seg_span *b = room_for_one(segs, &capsegs, nsegs, sizeof *segs, 16);
            if (!b) {
                cli_error("%s: %s", rd.name, mw_strerror(MW_ENOMEM));
                goto done;
            }
            segs = b;
            segs[nsegs].index = pi.segment;
            segs[nsegs].start = pi.segment_start;
            segs[nsegs].frames = pi.segment_frames;
            nsegs++;
        }
        /* The header always goes to the decoder; the rest only for the schedule. */
        if (!have_info || schedule) {
            e = mw_decoder_send_packet(dec, payload, size);
            if (e != MW_OK && e != MW_EAGAIN) {
                cli_error("%s: packet at byte %llu: %s", rd.name, (unsigned long long)at,
                          mw_strerror(e));
                goto done;
            }
            if (!have_info && mw_decoder_get_info(dec, &info) == MW_OK) {
                have_info = 1;
                if (schedule) {
                    scratch = malloc((size_t)info.num_vertices * 3 * sizeof(float) + 1);
                    if (!scratch) {
                        cli_error("%s: %s", rd.name, mw_strerror(MW_ENOMEM));
                        goto done;
                    }
                }
            }
        }
        if (schedule) {
            /* Take the frames out, as a player would, so the decoder can let go. */
            if (scratch) {
                uint64_t fno;
                while (mw_decoder_get_frame(dec, MW_FRAME_COMPLETE, scratch, &fno) == MW_OK) {
                }
            }
            step *b = room_for_one(steps, &capsteps, nsteps, sizeof *steps, 256);
            if (!b) {
                cli_error("%s: %s", rd.name, mw_strerror(MW_ENOMEM));
                goto done;
            }
            steps = b;
            steps[nsteps].end = end;
            steps[nsteps].complete = mw_decoder_frames_complete(dec);
            nsteps++;
        }
    }
    if (!have_info) {
        cli_error("%s: %s", rd.name, rd.pos ? "no stream header" : "empty file");
        goto done;
    }

    uint64_t bytes = rd.pos;
    uint64_t frames = info.total_frames ? info.total_frames : last_frame_end;
    double bpfv = frames ? mw_bpfv(bytes, info.num_vertices, frames) : 0.0;
    double fps = info.fps_den ? (double)info.fps_num / info.fps_den : 0.0;
    if (json) {
        printf("{\"file\": ");
        cli_json_string(stdout, rd.name);
        printf(", \"format_version\": %d, \"profile\": \"%s\", \"prefilter\": \"%s\", "
               "\"order\": \"%s\"",
               info.format_version, profile_name(info.profile),
               prefilter_name(info.prefilter), order_name(info.order));
        printf(", \"vertices\": %u, \"triangles\": %u, \"frames\": %llu, \"live\": %s",
               info.num_vertices, info.num_triangles, (unsigned long long)frames,
               info.total_frames ? "false" : "true");
        printf(", \"fps\": ");
        cli_json_double(stdout, fps);
        printf(", \"fps_num\": %u, \"fps_den\": %u, \"segment_frames\": %u, \"levels\": %u",
               info.fps_num, info.fps_den, info.segment_frames, info.levels);
        printf(", \"bytes\": %llu, \"bpfv\": ", (unsigned long long)bytes);
        cli_json_double(stdout, bpfv);
        printf(", \"packets\": {\"header\": %llu, \"key\": %llu, \"nodes\": %llu, "
               "\"end\": %llu, \"total\": %llu}",
               (unsigned long long)counts[0], (unsigned long long)counts[1],
               (unsigned long long)counts[2], (unsigned long long)counts[3],
               (unsigned long long)packets);
        printf(", \"segments\": [");
        for (size_t i = 0; i < nsegs; i++)
            printf("%s{\"index\": %u, \"start\": %llu, \"frames\": %u}", i ? ", " : "",
                   segs[i].index, (unsigned long long)segs[i].start, segs[i].frames);
        printf("]");
        if (schedule) {
            printf(", \"schedule\": [");
            for (size_t i = 0; i < nsteps; i++)
                printf("%s{\"end\": %llu, \"complete\": %llu}", i ? ", " : "",
                       (unsigned long long)steps[i].end, (unsigned long long)steps[i].complete);
            printf("]");
        }
        printf("}\n");
    } else {
        printf("file        %s\n", rd.name);
        printf("format      %d\n", info.format_version);
        printf("vertices    %u\n", info.num_vertices);
        printf("triangles   %u\n", info.num_triangles);
        printf("frames      %llu%s\n", (unsigned long long)frames,
               info.total_frames ? "" : " (live stream: counted from its packets)");
        printf("fps         %g (%u/%u)\n", fps, info.fps_num, info.fps_den);
        printf("profile     %s\n", profile_name(info.profile));
        printf("prefilter   %s\n", prefilter_name(info.prefilter));
        printf("order       %s\n", order_name(info.order));
        /* From format version 3 segments may be shorter than the header's
         * length (cut where the motion settles) and levels vary: the
         * header gives the bounds, the KEY packets count the cuts. */
        int v3 = info.format_version >= 3;
        printf("levels      %s%u\n", v3 ? "at most " : "", info.levels);
        if (info.segment_frames)
            printf("segment     %s%u frames\n", v3 ? "at most " : "", info.segment_frames);
        else
            printf("segment     %s\n", v3 ? "no fixed length" : "whole animation");
        printf("segments    %zu", nsegs);
        for (size_t i = 0; i < nsegs && i < SHOW_SEGMENTS; i++)
            printf("%s%llu-%llu", i ? ", " : " (frames ", (unsigned long long)segs[i].start,
                   (unsigned long long)(segs[i].start + segs[i].frames - 1));
        printf("%s\n", nsegs > SHOW_SEGMENTS ? ", ...)" : nsegs ? ")" : "");
        printf("bytes       %llu\n", (unsigned long long)bytes);
        printf("bpfv        %.4f\n", bpfv);
        printf("packets     %llu (header %llu, key %llu, nodes %llu, end %llu)\n",
               (unsigned long long)packets, (unsigned long long)counts[0],
               (unsigned long long)counts[1], (unsigned long long)counts[2],
               (unsigned long long)counts[3]);
        if (schedule) {
            printf("\n%8s %14s %10s\n", "record", "end (bytes)", "complete");
            for (size_t i = 0; i < nsteps; i++)
                printf("%8zu %14llu %10llu\n", i, (unsigned long long)steps[i].end,
                       (unsigned long long)steps[i].complete);
        }
    }
    if (fflush(stdout) != 0) {
        cli_error("stdout: write error: %s", strerror(errno));
        goto done;
    }
    status = CLI_OK;

done:
    free(steps);
    free(segs);
    free(scratch);
    mw_decoder_close(&dec);
    mwv_close(&rd);
    return status;
}
