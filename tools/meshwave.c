/*
 * meshwave: the command-line tool. Each command lives in its own cmd_*.c;
 * this file dispatches and prints the overall usage.
 *
 * Exit codes: 0 success, 1 bad input or I/O failure, 2 usage error.
 */
#define _POSIX_C_SOURCE 200809L

#include <stdio.h>
#include <string.h>

#include "cli.h"

static const char usage[] =
    "usage: meshwave COMMAND [ARGS]\n"
    "\n"
    "  meshwave encode INPUT -o OUT.mwv [--topology MESH.obj] [--fps N] [--rmse R | --bpfv B]\n"
    "                        [--profile paper [--prefilter position|velocity|acceleration] [--tolerance E] [--keep F] [--step S]]\n"
    "                        [--order time|depth-first|progressive] [--segment FRAMES] [--threads N]\n"
    "  meshwave decode IN.mwv -o OUTPUT [--truncate BYTES] [--strategy wait|play] [--threads N]\n"
    "  meshwave info IN.mwv|SCENE [--schedule] [--json]\n"
    "  meshwave compare REFERENCE TEST [--topology MESH.obj] [--json]\n"
    "  meshwave convert INPUT -o OUTPUT [--topology MESH.obj] [--animation A] [--mesh M] [--fps N]\n"
    "  meshwave simulate cloth -o OUT.pc2 [--frames N] [--resolution N]\n"
    "  meshwave simulate wave -o OUT.pc2 [--frames N] [--resolution N]\n"
    "  meshwave --help | --version | COMMAND --help\n"
    "\n"
    "Files are told apart by their extension: .pc2, .mdd (point caches; the triangles come\n"
    "from NAME.obj beside them or --topology), .obj (one frame with its triangles), an OBJ\n"
    "printf pattern such as frames/%04d.obj (a sequence numbered from 0), .mwv (the\n"
    "compressed stream), .glb/.gltf (glTF 2.0, written as morph targets), and scenes read\n"
    "through Assimp (.fbx, .gltf, .dae, .x, .md2, ...: one clip baked to frames).\n"
    "\n"
    "Standard input and output ('-'):\n"
    "  INPUT '-' is a .mwv on stdin, for encode, decode, info, compare and convert.\n"
    "  '-o -' writes the .mwv to stdout for encode, and a PC2 (or --format mdd) for decode\n"
    "  and convert. OBJ outputs and simulate need real files.\n"
    "\n"
    "Outputs replace the old files only when the whole command succeeded.\n"
    "\n"
    "Exit status: 0 success, 1 bad input or I/O failure (compare: also a metric that is\n"
    "undefined), 2 usage error.\n";

typedef struct command {
    const char *name;
    int (*run)(int argc, char **argv);
} command;

static const command commands[] = {
    {"encode", cmd_encode},   {"decode", cmd_decode},   {"info", cmd_info},
    {"compare", cmd_compare}, {"convert", cmd_convert}, {"simulate", cmd_simulate},
};

int main(int argc, char **argv)
{
    if (argc < 2)
        return cli_usage_error(NULL, "missing COMMAND");
    const char *name = argv[1];
    if (strcmp(name, "--help") == 0 || strcmp(name, "-h") == 0 || strcmp(name, "help") == 0) {
        if (argc > 2 && strcmp(name, "help") == 0) {
            /* "meshwave help CMD" is "meshwave CMD --help" */
            for (size_t i = 0; i < sizeof commands / sizeof commands[0]; i++) {
                if (strcmp(argv[2], commands[i].name) == 0) {
                    char help[] = "--help";
                    char *args[] = {help, NULL};
                    return commands[i].run(1, args);
                }
            }
            return cli_usage_error(NULL, "unknown command '%s'", argv[2]);
        }
        fputs(usage, stdout);
        return CLI_OK;
    }
    if (strcmp(name, "--version") == 0 || strcmp(name, "-V") == 0) {
        printf("meshwave %s (stream format %d)\n", mw_version_string(), MW_FORMAT_VERSION);
        return CLI_OK;
    }
    for (size_t i = 0; i < sizeof commands / sizeof commands[0]; i++) {
        if (strcmp(name, commands[i].name) == 0) {
            int r = commands[i].run(argc - 2, argv + 2);
            if (fflush(stdout) != 0 && r == CLI_OK) {
                cli_error("stdout: write error");
                return CLI_FAIL;
            }
            return r;
        }
    }
    if (name[0] == '-')
        return cli_usage_error(NULL, "unknown option '%s'", name);
    return cli_usage_error(NULL, "unknown command '%s'", name);
}
