/* meshwave compare: error metrics between two animations, frame by frame. */
#define _POSIX_C_SOURCE 200809L

#include <errno.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "cli.h"

static const char compare_help[] =
    "usage: meshwave compare REFERENCE TEST [--topology MESH.obj] [--json]\n"
    "\n"
    "Compares two animations with the same vertex and frame counts: .pc2, .mdd, .obj, OBJ\n"
    "patterns, or .mwv streams, which are decoded on the fly (one of them may be '-', a\n"
    ".mwv on stdin). PC2, MDD and .mwv inputs are read a frame at a time, so any length\n"
    "works. Prints the KG error (percent), RMSE / bbox diagonal and max error / diagonal,\n"
    "the diagonal being the reference's over all frames.\n"
    "\n"
    "  --topology MESH.obj   triangles for OBJ inputs (an .obj with faces, checked against\n"
    "                        the vertex count)\n"
    "  --json                one JSON object: kg, rmse_diag, max_diag, diag, vertices,\n"
    "                        frames, and undefined: the list of metrics that are undefined\n"
    "  -h, --help            show this help\n"
    "\n"
    "Exit status 1 when an input holds a NaN or infinite position (the message names the\n"
    "frame, vertex and value), and when a metric is undefined: its denominator is 0 while\n"
    "the error is not (KG when the reference's vertices coincide in every frame, as with\n"
    "one vertex; the others when its bounding box is a point). An undefined metric prints\n"
    "as 'undefined', and in JSON as null with its name in \"undefined\"; it is never a number.\n";

enum { O_TOPOLOGY, O_JSON, O_HELP };

static const cli_opt compare_opts[] = {
    [O_TOPOLOGY] = {"topology", 0, 1},
    [O_JSON] = {"json", 0, 0},
    [O_HELP] = {"help", 'h', 0},
    {NULL, 0, 0},
};

int cmd_compare(int argc, char **argv)
{
    const char *cmd = "compare";
    const char *paths[2] = {NULL, NULL}, *topology = NULL;
    int json = 0;
    cli_args a;
    cli_args_init(&a, argc, argv, compare_opts, cmd, paths, 2);
    while (cli_next(&a)) {
        switch (a.id) {
        case O_TOPOLOGY: topology = a.arg; break;
        case O_JSON: json = 1; break;
        case O_HELP: fputs(compare_help, stdout); return CLI_OK;
        }
    }
    if (a.bad)
        return CLI_USAGE;
    if (!paths[1])
        return cli_usage_error(cmd, "needs REFERENCE and TEST");
    if (strcmp(paths[0], "-") == 0 && strcmp(paths[1], "-") == 0)
        return cli_usage_error(cmd, "only one input can be stdin");
    for (int i = 0; i < 2; i++)
        if (cli_kind(paths[i], NULL) == MW_FILE_UNKNOWN)
            return cli_usage_error(cmd, "cannot tell the format of '%s' from its name",
                                   paths[i]);

    source_opts so;
    source_default_opts(&so);
    so.topology = topology;
    source ref, test;
    int status = CLI_FAIL, opened = 0;
    float *x = NULL, *y = NULL;
    mw_metrics_acc *acc = NULL;
    if (source_open(&ref, paths[0], &so) != CLI_OK) {
        source_close(&ref);
        return CLI_FAIL;
    }
    opened = 1;
    if (source_open(&test, paths[1], &so) != CLI_OK)
        goto done;
    if (ref.num_vertices != test.num_vertices ||
        (ref.num_frames && test.num_frames && ref.num_frames != test.num_frames)) {
        cli_error("%s has %u vertices x %llu frames but %s has %u x %llu", ref.name,
                  ref.num_vertices, (unsigned long long)ref.num_frames, test.name,
                  test.num_vertices, (unsigned long long)test.num_frames);
        goto done;
    }
    size_t n = (size_t)ref.num_vertices * 3;
    x = malloc(n * sizeof(float));
    y = malloc(n * sizeof(float));
    int e = (x && y) ? mw_metrics_acc_open(&acc, ref.num_vertices) : MW_ENOMEM;
    if (e != MW_OK) {
        cli_error("%s: %s", ref.name, mw_strerror(e));
        goto done;
    }
    cli_progress progress;
    cli_progress_init(&progress, cmd);
    for (;;) {
        int r1 = source_next(&ref, x);
        if (r1 < 0)
            break;
        int r2 = source_next(&test, y);
        if (r2 < 0)
            break;
        if (r1 != r2) {
            cli_progress_done(&progress);
            const source *shorter = r1 ? &test : &ref, *longer = r1 ? &ref : &test;
            cli_error("%s ends after %llu frames but %s has more", shorter->name,
                      (unsigned long long)shorter->produced, longer->name);
            goto done;
        }
        if (r1 == 0) {
            cli_progress_done(&progress);
            if (source_finish(&ref) != CLI_OK || source_finish(&test) != CLI_OK)
                goto done;
            status = CLI_OK;
            break;
        }
        mw_metrics_acc_add_frame(acc, x, y);
        cli_progress_update(&progress, ref.produced, ref.num_frames);
    }
    cli_progress_done(&progress);
    if (status != CLI_OK)
        goto done;
    if (ref.produced == 0) {
        cli_error("%s: no frames", ref.name);
        status = CLI_FAIL;
        goto done;
    }

    mw_metrics m;
    mw_metrics_acc_result(acc, &m);
    /* The inputs are finite (source_next checks), so a metric is infinite
     * only when its denominator is 0 while the error is not: a ratio with
     * no meaning, printed as undefined, never as a number. */
    const struct {
        const char *name, *label, *unit;
        double v;
    } rows[] = {
        {"kg", "kg", " %", m.kg},
        {"rmse_diag", "rmse/diag", "", m.rmse_diag},
        {"max_diag", "max/diag", "", m.max_diag},
    };
    enum { NROWS = sizeof rows / sizeof rows[0] };
    int undefined = 0;
    if (json) {
        printf("{");
        for (int i = 0; i < NROWS; i++) {
            printf("\"%s\": ", rows[i].name);
            cli_json_double(stdout, rows[i].v);
            printf(", ");
        }
        printf("\"diag\": ");
        cli_json_double(stdout, m.diag);
        printf(", \"vertices\": %u, \"frames\": %llu, \"undefined\": [", ref.num_vertices,
               (unsigned long long)ref.produced);
        for (int i = 0; i < NROWS; i++)
            if (!isfinite(rows[i].v))
                printf("%s\"%s\"", undefined++ ? ", " : "", rows[i].name);
        printf("]}\n");
    } else {
        printf("vertices    %u\n", ref.num_vertices);
        printf("frames      %llu\n", (unsigned long long)ref.produced);
        printf("diag        %.6g\n", m.diag);
        for (int i = 0; i < NROWS; i++) {
            if (isfinite(rows[i].v)) {
                printf("%-11s %.6g%s\n", rows[i].label, rows[i].v, rows[i].unit);
            } else {
                printf("%-11s undefined\n", rows[i].label);
                undefined++;
            }
        }
    }
    if (!isfinite(m.kg))
        cli_error("kg is undefined: the reference's vertices coincide in every frame (a "
                  "single vertex, say) and %s differs from it", test.name);
    if (!isfinite(m.rmse_diag) || !isfinite(m.max_diag))
        cli_error("rmse/diag and max/diag are undefined: the reference's bounding box is a "
                  "point (diagonal 0) and %s differs from it", test.name);
    if (undefined)
        status = CLI_FAIL;
    if (fflush(stdout) != 0) {
        cli_error("stdout: write error: %s", strerror(errno));
        status = CLI_FAIL;
    }

done:
    mw_metrics_acc_close(&acc);
    free(x);
    free(y);
    if (opened)
        source_close(&test);
    source_close(&ref);
    return status;
}
