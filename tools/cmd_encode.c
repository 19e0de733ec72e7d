/* meshwave encode: an animation to a .mwv stream, packet by packet. */
#define _POSIX_C_SOURCE 200809L
#define _FILE_OFFSET_BITS 64

#include <errno.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "cli.h"

static const char encode_help[] =
    "usage: meshwave encode INPUT -o OUT.mwv [--topology MESH.obj] [--fps N] [--rmse R | --bpfv B]\n"
    "                       [--profile paper [--prefilter position|velocity|acceleration] [--tolerance E] [--keep F] [--step S]]\n"
    "                       [--order time|depth-first|progressive] [--segment FRAMES] [--effort 0|1]\n"
    "                       [--levels N] [--uniform-steps] [--threads N]\n"
    "\n"
    "Compresses an animation (.pc2, .mdd, an OBJ pattern such as frames/%04d.obj, a .mwv,\n"
    "which is decoded first, or a scene such as .fbx, .gltf, .dae, .x or .md2, whose clip is\n"
    "baked through Assimp; '-' reads a .mwv from stdin) into a .mwv stream.\n"
    "'-o -' writes the stream to stdout.\n"
    "\n"
    "  -o, --output FILE     the .mwv to write, or '-' for stdout\n"
    "  --topology MESH.obj   the triangles (default: NAME.obj beside NAME.pc2/NAME.mdd, if any)\n"
    "  --fps N               frame rate: 25, 29.97 or 30000/1001 (default: the file's, else 25)\n"
    "  --rmse R              target RMS error / bbox diagonal, 1e-12 <= R < 1 (default\n"
    "                        profile: 1e-4)\n"
    "  --bpfv B              target bits per vertex per frame instead of --rmse\n"
    "  --effort N            0: round coefficients to nearest (default, fastest); 1: trade\n"
    "                        error for bits value by value (about 5% smaller at the same\n"
    "                        --rmse, half the encoding speed)\n"
    "  --profile NAME        default (range coding, prediction) or paper (threshold,\n"
    "                        uniform quantiser, Huffman: the published chain)\n"
    "  --order NAME          time (frames complete in order; default), depth-first (the\n"
    "                        paper's), progressive (coarse to fine over each segment)\n"
    "  --segment FRAMES      frames per independent tree, 2..65539 (0 = one tree; default).\n"
    "                        Without --levels, a tree may also be cut where the motion\n"
    "                        comes to rest, which codes it smaller\n"
    "  --levels N            wavelet levels per segment, 1..16 (default profile: chosen\n"
    "                        per segment from 1..3 by measuring; paper: 16 = all). A node\n"
    "                        spans about 2^(N+2) frames: fewer levels make frames complete\n"
    "                        sooner after their bytes arrive\n"
    "  --uniform-steps       one quantiser step for a whole segment (default: coarser where\n"
    "                        the motion is busy, finer where it is calm, at the same\n"
    "                        overall error; time order, --rmse mode)\n"
    "  --packet-bytes N      aim for packets of about N bytes (default: about 16 a\n"
    "                        segment, between 1400 bytes and 64 KiB)\n"
    "  --threads N           threads coding segments side by side (and decoding a .mwv\n"
    "                        input), 0 = one per core (default 1); the stream is the same\n"
    "                        at every count. A single segment is coded by one thread\n"
    "  --animation NAME|INDEX  a scene's clip (default: the first; 'meshwave info' lists them)\n"
    "  --mesh NAME|INDEX     a scene's mesh to bake (default: every mesh, merged)\n"
    "                        (--fps also sets a scene's sampling rate; default: its clip's\n"
    "                        own, from the spacing of its keys, 10..120; an MD2: 10)\n"
    "  -v, --verbose         print the summary line even when stderr is not a terminal\n"
    "  -h, --help            show this help\n"
    "\n"
    "The paper profile's knobs (accepted with either profile):\n"
    "  --prefilter NAME      position, velocity (the paper's) or acceleration\n"
    "  --tolerance E         drop coefficients with |c| < E\n"
    "  --keep F              keep this fraction of the coefficients, 0 < F <= 1 (paper: 0.1)\n"
    "  --step S              quantiser step (default: derived from the threshold)\n"
    "\n"
    "At the end a summary (bytes, bpfv counting every byte of the file including the\n"
    "topology, time) goes to stderr when it is a terminal or with -v. OUT.mwv is replaced\n"
    "only when the whole stream is written: after a failure the old one is left as it was.\n"
    "A NaN or infinite position is an error naming its frame, vertex and value. An MDD\n"
    "whose frame times give no rate is encoded at 25 fps with a warning (--fps sets one).\n";

enum {
    O_OUTPUT, O_TOPOLOGY, O_FPS, O_RMSE, O_BPFV, O_PROFILE, O_PREFILTER, O_TOLERANCE,
    O_KEEP, O_STEP, O_ORDER, O_SEGMENT, O_PACKET, O_EFFORT, O_LEVELS, O_UNIFORM, O_VERBOSE,
    O_ANIMATION, O_MESH, O_THREADS, O_HELP
};

static const cli_opt encode_opts[] = {
    [O_OUTPUT] = {"output", 'o', 1},   [O_TOPOLOGY] = {"topology", 0, 1},
    [O_FPS] = {"fps", 0, 1},           [O_RMSE] = {"rmse", 0, 1},
    [O_BPFV] = {"bpfv", 0, 1},         [O_PROFILE] = {"profile", 0, 1},
    [O_PREFILTER] = {"prefilter", 0, 1}, [O_TOLERANCE] = {"tolerance", 0, 1},
    [O_KEEP] = {"keep", 0, 1},         [O_STEP] = {"step", 0, 1},
    [O_ORDER] = {"order", 0, 1},       [O_SEGMENT] = {"segment", 0, 1},
    [O_PACKET] = {"packet-bytes", 0, 1}, [O_EFFORT] = {"effort", 0, 1},
    [O_LEVELS] = {"levels", 0, 1},     [O_UNIFORM] = {"uniform-steps", 0, 0},
    [O_VERBOSE] = {"verbose", 'v', 0}, [O_ANIMATION] = {"animation", 0, 1},
    [O_MESH] = {"mesh", 0, 1},         [O_THREADS] = {"threads", 0, 1},
    [O_HELP] = {"help", 'h', 0},       {NULL, 0, 0},
};

typedef struct writer {
    FILE *f;
    const char *name;
    uint8_t *buf;
    size_t cap;
    uint64_t bytes;
    uint64_t packets;
} writer;

static int write_packet(writer *w, const mw_packet *pkt)
{
    size_t need = pkt->size + MW_RECORD_OVERHEAD;
    if (pkt->size > MW_RECORD_MAX_PAYLOAD) {
        cli_error("%s: a packet of %zu bytes is too large for a record", w->name, pkt->size);
        return CLI_FAIL;
    }
    if (need > w->cap) {
        size_t cap = w->cap ? w->cap : 4096;
        while (cap < need)
            cap *= 2;
        uint8_t *b = realloc(w->buf, cap);
        if (!b) {
            cli_error("%s: %s", w->name, mw_strerror(MW_ENOMEM));
            return CLI_FAIL;
        }
        w->buf = b;
        w->cap = cap;
    }
    mw_record_write(w->buf, pkt->data, pkt->size);
    if (fwrite(w->buf, 1, need, w->f) != need) {
        cli_error("%s: write error: %s", w->name, strerror(errno));
        return CLI_FAIL;
    }
    w->bytes += need;
    w->packets++;
    return CLI_OK;
}

/* Writes every packet the encoder has ready. */
/* Says why the encoder refused a frame, naming the first coordinate
 * beyond what it codes when that is the reason. */
static void report_frame_error(const source *src, uint64_t frame, const float *xyz, int err)
{
    static const char axis[] = "xyz";
    for (size_t i = 0; err == MW_ERANGE && i < (size_t)src->num_vertices * 3; i++)
        if (fabsf(xyz[i]) > (float)MW_POSITION_MAX) {
            cli_error("%s: frame %llu, vertex %zu: %c = %g is beyond the +-%g that meshwave "
                      "codes", src->name, (unsigned long long)frame, i / 3, axis[i % 3],
                      (double)xyz[i], MW_POSITION_MAX);
            return;
        }
    if (err == MW_ERANGE)
        cli_error("%s: frame %llu: the animation is under %g across: scale it up to encode "
                  "it", src->name, (unsigned long long)frame, MW_EXTENT_MIN);
    else
        cli_error("%s: frame %llu: %s", src->name, (unsigned long long)frame, mw_strerror(err));
}

static int drain(mw_encoder *enc, writer *w, int final)
{
    for (;;) {
        mw_packet pkt;
        int e = mw_encoder_get_packet(enc, &pkt);
        if (e == MW_OK) {
            if (write_packet(w, &pkt) != CLI_OK)
                return CLI_FAIL;
            continue;
        }
        if (e == MW_EEOF || (e == MW_EAGAIN && !final))
            return CLI_OK;
        cli_error("%s: encoder: %s", w->name, mw_strerror(e));
        return CLI_FAIL;
    }
}

static int parse_enum(const char *cmd, const char *flag, const char *s,
                      const char *const *names, int count, int *out)
{
    for (int i = 0; i < count; i++) {
        if (strcmp(s, names[i]) == 0) {
            *out = i;
            return CLI_OK;
        }
    }
    return cli_usage_error(cmd, "%s: unknown value '%s'", flag, s);
}

static void fps_fraction(double fps, uint32_t *num, uint32_t *den)
{
    double r = nearbyint(fps);
    if (fabs(fps - r) < 1e-9 && r >= 1 && r <= 1e6) {
        *num = (uint32_t)r;
        *den = 1;
        return;
    }
    uint64_t a = (uint64_t)llround(fps * 1000.0), b = 1000;
    while (a % 2 == 0 && b % 2 == 0) {
        a /= 2;
        b /= 2;
    }
    while (a % 5 == 0 && b % 5 == 0) {
        a /= 5;
        b /= 5;
    }
    *num = a ? (uint32_t)a : 25;
    *den = a ? (uint32_t)b : 1;
}

/* The flag that sets a field of mw_encoder_settings, for messages. */
static const char *option_name(const char *field)
{
    static const char *const names[][2] = {
        {"profile", "--profile"},     {"prefilter", "--prefilter"}, {"order", "--order"},
        {"segment_frames", "--segment"}, {"total_frames", "the input's frame count"},
        {"fps_num", "--fps"},         {"fps_den", "--fps"},         {"rmse", "--rmse"},
        {"bpfv", "--bpfv"},           {"tolerance", "--tolerance"}, {"keep", "--keep"},
        {"step", "--step"},           {"effort", "--effort"},       {"levels", "--levels"},
        {"uniform_steps", "--uniform-steps"},
    };
    for (size_t i = 0; i < sizeof names / sizeof names[0]; i++)
        if (strcmp(field, names[i][0]) == 0)
            return names[i][1];
    return field;
}

int cmd_encode(int argc, char **argv)
{
    const char *cmd = "encode";
    const char *input = NULL, *output = NULL, *topology = NULL;
    source_opts so;
    source_default_opts(&so);
    const char *profile = NULL, *prefilter = NULL, *order = NULL;
    const char *rmse = NULL, *bpfv = NULL, *tolerance = NULL, *keep = NULL, *step = NULL;
    const char *segment = NULL, *packet = NULL, *fps = NULL, *effort = NULL;
    const char *levels = NULL;
    int verbose = 0, uniform = 0;
    cli_args a;
    cli_args_init(&a, argc, argv, encode_opts, cmd, &input, 1);
    while (cli_next(&a)) {
        switch (a.id) {
        case O_OUTPUT: output = a.arg; break;
        case O_TOPOLOGY: topology = a.arg; break;
        case O_FPS: fps = a.arg; break;
        case O_ANIMATION: so.scene.animation = a.arg; break;
        case O_MESH: so.scene.mesh = a.arg; break;
        case O_RMSE: rmse = a.arg; break;
        case O_BPFV: bpfv = a.arg; break;
        case O_PROFILE: profile = a.arg; break;
        case O_PREFILTER: prefilter = a.arg; break;
        case O_TOLERANCE: tolerance = a.arg; break;
        case O_KEEP: keep = a.arg; break;
        case O_STEP: step = a.arg; break;
        case O_ORDER: order = a.arg; break;
        case O_SEGMENT: segment = a.arg; break;
        case O_PACKET: packet = a.arg; break;
        case O_EFFORT: effort = a.arg; break;
        case O_LEVELS: levels = a.arg; break;
        case O_UNIFORM: uniform = 1; break;
        case O_THREADS:
            if (cli_parse_u32(cmd, "--threads", a.arg, 0, MW_THREADS_MAX, &so.threads) != CLI_OK)
                return CLI_USAGE;
            break;
        case O_VERBOSE: verbose = 1; break;
        case O_HELP: fputs(encode_help, stdout); return CLI_OK;
        }
    }
    if (a.bad)
        return CLI_USAGE;
    if (!input)
        return cli_usage_error(cmd, "missing INPUT");
    if (!output)
        return cli_usage_error(cmd, "missing -o OUT.mwv");
    if (rmse && bpfv)
        return cli_usage_error(cmd, "--rmse and --bpfv exclude each other");
    if (strcmp(output, "-") != 0 && cli_kind(output, NULL) != MW_FILE_MWV)
        return cli_usage_error(cmd, "the output '%s' must be a .mwv file or '-'", output);
    if (cli_kind(input, NULL) == MW_FILE_UNKNOWN)
        return cli_usage_error(cmd, "cannot tell the format of '%s' from its name", input);
    if (cli_check_not_input(cmd, input, cli_kind(input, NULL), output, MW_FILE_MWV) != CLI_OK)
        return CLI_USAGE;

    /* Settings: the profile's defaults, then the flags. */
    static const char *const profiles[] = {"default", "paper"};
    static const char *const prefilters[] = {"position", "velocity", "acceleration"};
    static const char *const orders[] = {"time", "depth-first", "progressive"};
    int v;
    mw_encoder_settings s;
    if (profile && parse_enum(cmd, "--profile", profile, profiles, 2, &v) != CLI_OK)
        return CLI_USAGE;
    if (profile && v == 1)
        mw_encoder_paper_settings(&s);
    else
        mw_encoder_default_settings(&s);
    if (prefilter) {
        if (parse_enum(cmd, "--prefilter", prefilter, prefilters, 3, &v) != CLI_OK)
            return CLI_USAGE;
        s.prefilter = (mw_prefilter)v;
    }
    if (order) {
        if (parse_enum(cmd, "--order", order, orders, 3, &v) != CLI_OK)
            return CLI_USAGE;
        s.order = (mw_order)v;
    }
    if (rmse) {
        if (cli_parse_double_below(cmd, "--rmse", rmse, 1e-12, MW_RMSE_MAX, &s.rmse) != CLI_OK)
            return CLI_USAGE;
        s.bpfv = 0.0;
    }
    if (bpfv && cli_parse_double(cmd, "--bpfv", bpfv, 1e-6, 1024.0, &s.bpfv) != CLI_OK)
        return CLI_USAGE;
    if (tolerance &&
        cli_parse_double(cmd, "--tolerance", tolerance, 0.0, 1e30, &s.tolerance) != CLI_OK)
        return CLI_USAGE;
    if (keep && cli_parse_double(cmd, "--keep", keep, 1e-9, MW_KEEP_MAX, &s.keep) != CLI_OK)
        return CLI_USAGE;
    if (step && cli_parse_double(cmd, "--step", step, 1e-30, 1e30, &s.step) != CLI_OK)
        return CLI_USAGE;
    if (segment &&
        cli_parse_u32(cmd, "--segment", segment, 0, MW_SEGMENT_FRAMES_MAX,
                      &s.segment_frames) != CLI_OK)
        return CLI_USAGE;
    if (segment && s.segment_frames == 1)
        return cli_usage_error(cmd, "--segment: a segment needs at least 2 frames");
    if (packet &&
        cli_parse_u32(cmd, "--packet-bytes", packet, 64, MW_RECORD_MAX_PAYLOAD,
                      &s.packet_bytes) != CLI_OK)
        return CLI_USAGE;
    if (effort && cli_parse_u32(cmd, "--effort", effort, 0, MW_EFFORT_MAX, &s.effort) != CLI_OK)
        return CLI_USAGE;
    if (levels && cli_parse_u32(cmd, "--levels", levels, 1, MW_MAX_LEVELS, &s.levels) != CLI_OK)
        return CLI_USAGE;
    s.uniform_steps = (uint32_t)uniform;
    s.threads = so.threads;
    uint32_t fps_num = 0, fps_den = 0;
    if (fps && cli_parse_fps(cmd, "--fps", fps, &fps_num, &fps_den) != CLI_OK)
        return CLI_USAGE;
    if (strcmp(output, "-") == 0 && isatty(STDOUT_FILENO))
        return cli_usage_error(cmd, "refusing to write a binary stream to a terminal");

    double t0 = cli_now();
    if (fps)
        so.scene.fps = (double)fps_num / fps_den;
    so.topology = topology;
    so.auto_topology = 1;
    source src;
    if (source_open(&src, input, &so) != CLI_OK) {
        source_close(&src);
        return CLI_FAIL;
    }
    s.total_frames = src.num_frames;
    if (fps) {
        s.fps_num = fps_num;
        s.fps_den = fps_den;
    } else if (src.fps > 0) {
        fps_fraction(src.fps, &s.fps_num, &s.fps_den);
    } else {
        if (src.kind == MW_FILE_MDD && src.num_frames >= 2)
            cli_warn("%s: the frame times give no rate between %g and %g fps (not evenly "
                     "spaced, or too close); encoding at 25 fps (--fps sets it)", src.name,
                     MW_FPS_MIN, MW_FPS_MAX);
        s.fps_num = 25;
        s.fps_den = 1;
    }

    const char *field;
    if (mw_encoder_settings_check(&s, &field) != MW_OK) {
        /* The flags are parsed within the library's bounds, so this is a
         * value that came from the input, such as its frame count. */
        cli_error("%s: cannot encode: the setting %s (%s) is out of range (see "
                  "'meshwave encode --help')", src.name, option_name(field), field);
        source_close(&src);
        return CLI_FAIL;
    }

    int status = CLI_FAIL;
    mw_encoder *enc = NULL;
    float *xyz = NULL;
    writer w = {0};
    cli_outputs outs = {0};
    w.name = cli_display_name(output, 1);
    int to_stdout = strcmp(output, "-") == 0;
    int e = mw_encoder_open(&enc, &s, src.num_vertices, src.triangles, src.num_triangles);
    if (e != MW_OK) {
        cli_error("%s: cannot encode: %s", src.name, mw_strerror(e));
        goto done;
    }
    xyz = malloc((size_t)src.num_vertices * 3 * sizeof(float));
    if (!xyz) {
        cli_error("%s: %s", src.name, mw_strerror(MW_ENOMEM));
        goto done;
    }
    if (to_stdout)
        w.f = stdout;
    else if (cli_outputs_add(&outs, output, NULL, &w.f) != CLI_OK)
        goto done;

    cli_progress progress;
    cli_progress_init(&progress, cmd);
    uint64_t frames = 0;
    int r;
    while ((r = source_next(&src, xyz)) == 1) {
        e = mw_encoder_send_frame(enc, xyz);
        if (e != MW_OK) {
            cli_progress_done(&progress);
            report_frame_error(&src, frames, xyz, e);
            goto done;
        }
        frames++;
        if (drain(enc, &w, 0) != CLI_OK) {
            cli_progress_done(&progress);
            goto done;
        }
        cli_progress_update(&progress, frames, src.num_frames);
    }
    cli_progress_done(&progress);
    if (r < 0 || source_finish(&src) != CLI_OK)
        goto done;
    e = mw_encoder_finish(enc);
    if (e != MW_OK) {
        if (frames < 2)
            cli_error("%s: %llu frame%s: the encoder needs at least 2", src.name,
                      (unsigned long long)frames, frames == 1 ? "" : "s");
        else if (e == MW_ERANGE)
            report_frame_error(&src, frames - 1, xyz, e);
        else
            cli_error("%s: cannot finish the stream: %s", src.name, mw_strerror(e));
        goto done;
    }
    if (drain(enc, &w, 1) != CLI_OK)
        goto done;
    if (fflush(w.f) != 0) {
        cli_error("%s: write error: %s", w.name, strerror(errno));
        goto done;
    }
    status = CLI_OK;

done:
    if (w.f && !to_stdout && fclose(w.f) != 0 && status == CLI_OK) {
        cli_error("%s: write error: %s", w.name, strerror(errno));
        status = CLI_FAIL;
    }
    if (cli_outputs_finish(&outs, status == CLI_OK) != CLI_OK)
        status = CLI_FAIL; /* the old OUT.mwv stays unless this one is whole */
    if (status == CLI_OK && (verbose || isatty(STDERR_FILENO))) {
        double dt = cli_now() - t0;
        fprintf(stderr,
                "encode: %s: %llu bytes, %.4g bpfv, %u vertices x %llu frames, %llu packets, "
                "%.2f s\n",
                w.name, (unsigned long long)w.bytes,
                mw_bpfv(w.bytes, src.num_vertices, src.produced), src.num_vertices,
                (unsigned long long)src.produced, (unsigned long long)w.packets, dt);
    }
    free(w.buf);
    free(xyz);
    mw_encoder_close(&enc);
    source_close(&src);
    return status;
}
