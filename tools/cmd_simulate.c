/* meshwave simulate: the built-in animations written to a file. */
#define _POSIX_C_SOURCE 200809L

#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>

#include "cli.h"

static const char simulate_help[] =
    "usage: meshwave simulate cloth|wave -o OUT.pc2 [--frames N] [--resolution N] [--fps N]\n"
    "\n"
    "Writes a built-in animation, with OUT.obj (topology and frame 0) beside a .pc2 or .mdd\n"
    "(an OBJ pattern such as frames/%04d.obj, numbered from 0, works too).\n"
    "  cloth   a 0.36 m disc of fabric draping over a 0.18 m cylinder: by default 469\n"
    "          vertices and 864 triangles (the paper's test)\n"
    "  wave    a travelling sine wave over a square grid\n"
    "\n"
    "  -o, --output FILE   where to write\n"
    "  --frames N          frames to write (default 400)\n"
    "  --resolution N      approximate vertex count, rounded to the pattern's grid\n"
    "                      (default 0: the pattern's default)\n"
    "  --fps N             frame rate of the simulation (default 25)\n"
    "  -h, --help          show this help\n";

enum { O_OUTPUT, O_FRAMES, O_RESOLUTION, O_FPS, O_HELP };

static const cli_opt simulate_opts[] = {
    [O_OUTPUT] = {"output", 'o', 1},
    [O_FRAMES] = {"frames", 0, 1},
    [O_RESOLUTION] = {"resolution", 0, 1},
    [O_FPS] = {"fps", 0, 1},
    [O_HELP] = {"help", 'h', 0},
    {NULL, 0, 0},
};

int cmd_simulate(int argc, char **argv)
{
    const char *cmd = "simulate";
    const char *pattern = NULL, *output = NULL;
    uint32_t frames = 400, resolution = 0;
    double fps = 25.0;
    cli_args a;
    cli_args_init(&a, argc, argv, simulate_opts, cmd, &pattern, 1);
    while (cli_next(&a)) {
        switch (a.id) {
        case O_OUTPUT: output = a.arg; break;
        case O_FRAMES:
            if (cli_parse_u32(cmd, "--frames", a.arg, 1, 1u << 24, &frames) != CLI_OK)
                return CLI_USAGE;
            break;
        case O_RESOLUTION:
            if (cli_parse_u32(cmd, "--resolution", a.arg, 0, 1u << 24, &resolution) != CLI_OK)
                return CLI_USAGE;
            break;
        case O_FPS:
            if (cli_parse_double(cmd, "--fps", a.arg, MW_FPS_MIN, MW_FPS_MAX, &fps) != CLI_OK)
                return CLI_USAGE;
            break;
        case O_HELP: fputs(simulate_help, stdout); return CLI_OK;
        }
    }
    if (a.bad)
        return CLI_USAGE;
    if (!pattern)
        return cli_usage_error(cmd, "missing the pattern (cloth or wave)");
    mw_pattern p;
    if (strcmp(pattern, "cloth") == 0)
        p = MW_PATTERN_CLOTH;
    else if (strcmp(pattern, "wave") == 0)
        p = MW_PATTERN_WAVE;
    else
        return cli_usage_error(cmd, "unknown pattern '%s' (cloth or wave)", pattern);
    if (!output)
        return cli_usage_error(cmd, "missing -o OUT.pc2");
    mw_file_kind kind = cli_kind(output, NULL);
    if (strcmp(output, "-") == 0 || (kind != MW_FILE_PC2 && kind != MW_FILE_MDD &&
                                     kind != MW_FILE_OBJ && kind != MW_FILE_OBJ_SEQUENCE))
        return cli_usage_error(cmd, "the output '%s' must be a .pc2, .mdd, .obj or OBJ pattern",
                               output);
    if (kind == MW_FILE_OBJ_SEQUENCE && !cli_pattern_valid(output))
        return cli_usage_error(cmd, "'%s': an OBJ pattern takes one %%d conversion", output);

    /* Fail before a long simulation when the output cannot be written. */
    char *dir = strdup(output);
    if (!dir) {
        cli_error("%s: %s", output, mw_strerror(MW_ENOMEM));
        return CLI_FAIL;
    }
    char *slash = strrchr(dir, '/');
    const char *d = slash ? (slash == dir ? "/" : (*slash = '\0', dir)) : ".";
    struct stat st;
    if (stat(d, &st) != 0 || !S_ISDIR(st.st_mode)) {
        cli_error("%s: the directory %s does not exist", output, d);
        free(dir);
        return CLI_FAIL;
    }
    free(dir);

    mw_sim *sim = NULL;
    int e = mw_sim_open(&sim, p, resolution, fps);
    if (e != MW_OK) {
        cli_error("simulate %s: %s", pattern, mw_strerror(e));
        return e == MW_EINVAL ? CLI_USAGE : CLI_FAIL;
    }
    /* Frame by frame into a sink: only one frame is held, and the old
     * output stays until the last frame is written. */
    uint32_t nv = mw_sim_num_vertices(sim), nt = mw_sim_num_triangles(sim);
    float *xyz = malloc((size_t)nv * 3 * sizeof(float));
    if (!xyz) {
        cli_error("simulate %s: %s", pattern, mw_strerror(MW_ENOMEM));
        mw_sim_close(&sim);
        return CLI_FAIL;
    }
    sink dst;
    int ok = sink_open(&dst, output, kind, nv, mw_sim_triangles(sim), nt, frames, fps) == CLI_OK;
    cli_progress progress;
    cli_progress_init(&progress, cmd);
    for (uint32_t f = 0; ok && f < frames; f++) {
        mw_sim_next_frame(sim, xyz);
        ok = sink_write(&dst, xyz) == CLI_OK;
        cli_progress_update(&progress, f + 1, frames);
    }
    cli_progress_done(&progress);
    int r = sink_close(&dst, ok);
    free(xyz);
    mw_sim_close(&sim);
    return ok ? r : CLI_FAIL;
}
