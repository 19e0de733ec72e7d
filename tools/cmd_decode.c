/* meshwave decode and meshwave convert: frames from a source to a sink. */
#define _POSIX_C_SOURCE 200809L

#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "cli.h"

static const char decode_help[] =
    "usage: meshwave decode IN.mwv -o OUTPUT [--truncate BYTES] [--strategy wait|play]\n"
    "                       [--threads N]\n"
    "\n"
    "Decodes a .mwv stream ('-' reads it from stdin) frame by frame into OUTPUT: a .pc2 or\n"
    ".mdd (NAME.obj with the topology and frame 0 is written beside it), an OBJ pattern\n"
    "such as frames/%04d.obj (one file per frame, numbered from 0), one .obj (frame 0), or\n"
    "glTF 2.0 (.glb or .gltf: one morph target per frame, played by any glTF viewer).\n"
    "'-o -' writes a PC2 to stdout (--format mdd for MDD; no topology file then).\n"
    "\n"
    "  -o, --output FILE     where the frames go\n"
    "  --format pc2|mdd      the format of '-o -' (default pc2)\n"
    "  --truncate BYTES      use only the first BYTES bytes of the stream, as if the rest\n"
    "                        had not arrived yet (a record cut by BYTES is dropped)\n"
    "  --strategy wait       write only the frames that are complete (default)\n"
    "  --strategy play       write every frame of the stream, best effort: what is missing\n"
    "                        counts as zero. A corrupt record or a rejected packet is\n"
    "                        skipped with one warning instead of failing\n"
    THREADS_HELP
    "  -v, --verbose         print what was written on stderr\n"
    "  -h, --help            show this help\n"
    "\n"
    "With wait, a corrupt record, a packet the decoder rejects or a stream that ends early\n"
    "is an error (exit 1). Outputs (with NAME.obj, and every file of a sequence) replace\n"
    "the old files only when the whole decode succeeded: after a failure those stay as\n"
    "they were.\n";

static const char convert_help[] =
    "usage: meshwave convert INPUT -o OUTPUT [--topology MESH.obj]\n"
    "                        [--animation NAME|INDEX] [--mesh NAME|INDEX] [--fps N]\n"
    "                        [--threads N]\n"
    "\n"
    "Converts between .pc2, .mdd, OBJ sequences (a pattern such as frames/%04d.obj, numbered\n"
    "from 0), a single .obj (frame 0 only) and glTF 2.0 (.glb or .gltf, written as one\n"
    "morph target per frame); a .mwv INPUT is decoded ('-' reads one from stdin), and a\n"
    "scene (.fbx, .gltf, .glb, .dae, .x, .md2, .ms3d, .b3d... read through Assimp) is baked\n"
    "to one position per vertex per frame. A .pc2 or .mdd OUTPUT gets NAME.obj with the\n"
    "topology beside it when the input has triangles. '-o -' writes a PC2 to stdout\n"
    "(--format mdd for MDD).\n"
    "To write a .mwv, use 'meshwave encode'. Outputs replace the old files only when the\n"
    "whole conversion succeeded; an OUTPUT that is the INPUT under any name is refused.\n"
    "\n"
    "  -o, --output FILE     where the frames go\n"
    "  --topology MESH.obj   the triangles (default: NAME.obj beside a NAME.pc2/NAME.mdd input)\n"
    "  --format pc2|mdd      the format of '-o -' (default pc2)\n"
    SCENE_OPTIONS_HELP
    THREADS_HELP
    "  -v, --verbose         print what was written on stderr\n"
    "  -h, --help            show this help\n";

enum { O_OUTPUT, O_TRUNCATE, O_STRATEGY, O_FORMAT, O_TOPOLOGY, O_ANIMATION, O_MESH, O_FPS,
       O_THREADS, O_VERBOSE, O_HELP };

/* One index space for both commands; an empty name is an option the command lacks. */
static const cli_opt decode_opts[] = {
    [O_OUTPUT] = {"output", 'o', 1},     [O_TRUNCATE] = {"truncate", 0, 1},
    [O_STRATEGY] = {"strategy", 0, 1},   [O_FORMAT] = {"format", 0, 1},
    [O_TOPOLOGY] = {"", 0, 1},           [O_ANIMATION] = {"", 0, 1},
    [O_MESH] = {"", 0, 1},               [O_FPS] = {"", 0, 1},
    [O_THREADS] = {"threads", 0, 1},
    [O_VERBOSE] = {"verbose", 'v', 0},   [O_HELP] = {"help", 'h', 0},
    {NULL, 0, 0},
};

static const cli_opt convert_opts[] = {
    [O_OUTPUT] = {"output", 'o', 1},     [O_TRUNCATE] = {"", 0, 1},
    [O_STRATEGY] = {"", 0, 1}, [O_FORMAT] = {"format", 0, 1},
    [O_TOPOLOGY] = {"topology", 0, 1},   [O_ANIMATION] = {"animation", 0, 1},
    [O_MESH] = {"mesh", 0, 1},           [O_FPS] = {"fps", 0, 1},
    [O_THREADS] = {"threads", 0, 1},
    [O_VERBOSE] = {"verbose", 'v', 0},   [O_HELP] = {"help", 'h', 0},
    {NULL, 0, 0},
};

/* Reads every frame of input and writes it to output. */
static int transcode(const char *cmd, const char *input, const char *output,
                     mw_file_kind out_kind, const source_opts *so, int verbose)
{
    source src;
    sink dst;
    int status = CLI_FAIL, sink_opened = 0;
    float *xyz = NULL;
    if (source_open(&src, input, so) != CLI_OK)
        goto done;
    xyz = malloc((size_t)src.num_vertices * 3 * sizeof(float));
    if (!xyz) {
        cli_error("%s: %s", src.name, mw_strerror(MW_ENOMEM));
        goto done;
    }
    if (sink_open(&dst, output, out_kind, src.num_vertices, src.triangles, src.num_triangles,
                  src.num_frames, src.fps) != CLI_OK) {
        sink_close(&dst, 0);
        goto done;
    }
    sink_opened = 1;
    /* convert a.pc2 -o a.mdd: a.obj beside the output is the input's own
     * topology file (or, for convert a.obj -o a.pc2, the input itself);
     * leave it as it is. */
    const char *topo_in = so->topology ? so->topology : src.topo_path;
    if ((out_kind == MW_FILE_PC2 || out_kind == MW_FILE_MDD) && strcmp(output, "-") != 0) {
        char *beside = cli_replace_ext(output, ".obj");
        if (beside && ((topo_in && cli_same_file(beside, topo_in)) ||
                       (strcmp(input, "-") != 0 && cli_same_file(beside, input))))
            dst.keep_topology = 1;
        free(beside);
    }

    cli_progress progress;
    cli_progress_init(&progress, cmd);
    int r;
    int stopped = 0;
    while ((r = source_next(&src, xyz)) == 1) {
        if (sink_write(&dst, xyz) != CLI_OK)
            break;
        cli_progress_update(&progress, src.produced, src.num_frames);
        if (out_kind == MW_FILE_OBJ) {
            stopped = 1; /* one OBJ holds frame 0: no need to read on */
            break;
        }
    }
    cli_progress_done(&progress);
    if (r < 0 || dst.failed)
        goto done;
    if (!stopped && source_finish(&src) != CLI_OK)
        goto done;
    if (dst.written == 0) {
        if (so->truncate != UINT64_MAX && !so->play)
            cli_error("%s: no frame is complete in the first %llu bytes (--strategy play "
                      "writes them best effort)", src.name, (unsigned long long)so->truncate);
        else
            cli_error("%s: no frames to write", src.name);
        goto done;
    }
    status = CLI_OK;

done:
    if (sink_opened) {
        if (sink_close(&dst, status == CLI_OK) != CLI_OK)
            status = CLI_FAIL;
        if (status == CLI_OK && verbose)
            fprintf(stderr, "%s: %s: %llu frames of %u vertices\n", cmd, dst.name,
                    (unsigned long long)dst.written, src.num_vertices);
    }
    free(xyz);
    source_close(&src);
    return status;
}

static int output_kind(const char *cmd, const char *output, const char *format,
                       mw_file_kind *kind)
{
    int to_stdout = strcmp(output, "-") == 0;
    if (format && !to_stdout)
        return cli_usage_error(cmd, "--format applies to '-o -' only");
    if (to_stdout) {
        *kind = cli_kind(output, format ? format : "pc2");
        if (*kind != MW_FILE_PC2 && *kind != MW_FILE_MDD)
            return cli_usage_error(cmd, "--format: stdout takes pc2 or mdd");
        if (isatty(STDOUT_FILENO))
            return cli_usage_error(cmd, "refusing to write binary frames to a terminal");
        return CLI_OK;
    }
    *kind = cli_kind(output, NULL);
    switch (*kind) {
    case MW_FILE_PC2:
    case MW_FILE_MDD:
    case MW_FILE_OBJ:
        return CLI_OK;
    case MW_FILE_OBJ_SEQUENCE:
        if (!cli_pattern_valid(output))
            return cli_usage_error(cmd, "'%s': an OBJ pattern takes one %%d conversion "
                                   "(such as %%04d)", output);
        return CLI_OK;
    case MW_FILE_MWV:
        return cli_usage_error(cmd, "'%s': use 'meshwave encode' to write a .mwv", output);
    default:
        if (*kind == CLI_FILE_GLTF)
            return CLI_OK;
        if (*kind == CLI_FILE_SCENE)
            return cli_usage_error(cmd, "'%s': scenes go out as glTF only (.glb or .gltf)",
                                   output);
        return cli_usage_error(cmd, "cannot tell the format of '%s' from its name", output);
    }
}

static int run(int argc, char **argv, int is_decode)
{
    const char *cmd = is_decode ? "decode" : "convert";
    const char *input = NULL, *output = NULL, *format = NULL, *topology = NULL;
    int verbose = 0;
    source_opts so;
    source_default_opts(&so);
    cli_args a;
    cli_args_init(&a, argc, argv, is_decode ? decode_opts : convert_opts, cmd, &input, 1);
    while (cli_next(&a)) {
        switch (a.id) {
        case O_OUTPUT: output = a.arg; break;
        case O_FORMAT: format = a.arg; break;
        case O_TOPOLOGY: topology = a.arg; break;
        case O_ANIMATION: so.scene.animation = a.arg; break;
        case O_MESH: so.scene.mesh = a.arg; break;
        case O_FPS:
            if (cli_parse_scene_fps(cmd, a.arg, &so.scene) != CLI_OK)
                return CLI_USAGE;
            break;
        case O_TRUNCATE:
            if (cli_parse_u64(cmd, "--truncate", a.arg, 0, UINT64_MAX - 1, &so.truncate) != CLI_OK)
                return CLI_USAGE;
            break;
        case O_STRATEGY:
            if (strcmp(a.arg, "wait") == 0)
                so.play = 0;
            else if (strcmp(a.arg, "play") == 0)
                so.play = 1;
            else
                return cli_usage_error(cmd, "--strategy: unknown value '%s' (wait or play)", a.arg);
            break;
        case O_THREADS:
            if (cli_parse_u32(cmd, "--threads", a.arg, 0, MW_THREADS_MAX, &so.threads) != CLI_OK)
                return CLI_USAGE;
            break;
        case O_VERBOSE: verbose = 1; break;
        case O_HELP: fputs(is_decode ? decode_help : convert_help, stdout); return CLI_OK;
        }
    }
    if (a.bad)
        return CLI_USAGE;
    if (!input)
        return cli_usage_error(cmd, is_decode ? "missing IN.mwv" : "missing INPUT");
    if (!output)
        return cli_usage_error(cmd, "missing -o OUTPUT");
    mw_file_kind in_kind = cli_kind(input, NULL);
    if (is_decode && in_kind != MW_FILE_MWV)
        return cli_usage_error(cmd, "'%s' is not a .mwv (use 'meshwave convert')", input);
    if (in_kind == MW_FILE_UNKNOWN)
        return cli_usage_error(cmd, "cannot tell the format of '%s' from its name", input);
    mw_file_kind out_kind = MW_FILE_UNKNOWN;
    if (output_kind(cmd, output, format, &out_kind) != CLI_OK)
        return CLI_USAGE;
    if (cli_check_not_input(cmd, input, in_kind, output, out_kind) != CLI_OK)
        return CLI_USAGE;
    so.topology = topology;
    so.auto_topology = !is_decode;
    return transcode(cmd, input, output, out_kind, &so, verbose);
}

int cmd_decode(int argc, char **argv)
{
    return run(argc, argv, 1);
}

int cmd_convert(int argc, char **argv)
{
    return run(argc, argv, 0);
}
