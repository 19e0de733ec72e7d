/*
 * Shared pieces of the meshwave command-line tool: messages, option parsing,
 * strict numbers, progress, and the frame sources and sinks every command
 * streams through. The tool uses only the library's public API.
 */
#ifndef MESHWAVE_TOOLS_CLI_H
#define MESHWAVE_TOOLS_CLI_H

#include <stdint.h>
#include <stdio.h>

#include "meshwave/meshio.h"
#include "meshwave/meshwave.h"
#include "meshwave/simulate.h"

#include "import.h"

enum { CLI_OK = 0, CLI_FAIL = 1, CLI_USAGE = 2 };

#if defined(__GNUC__)
#  define CLI_PRINTF(a, b) __attribute__((format(printf, a, b)))
#else
#  define CLI_PRINTF(a, b)
#endif

/* ---- messages (cli_util.c) ---- */

/* "meshwave: <message>" on stderr, one line. */
void cli_error(const char *fmt, ...) CLI_PRINTF(1, 2);
/* "meshwave: warning: <message>" on stderr. */
void cli_warn(const char *fmt, ...) CLI_PRINTF(1, 2);
/* Prints a usage error with a hint to CMD --help; returns CLI_USAGE. cmd may be NULL. */
int cli_usage_error(const char *cmd, const char *fmt, ...) CLI_PRINTF(2, 3);

/* ---- options ---- */

typedef struct cli_opt {
    const char *name; /* long name without "--"; "" = a slot this command lacks */
    char short_name;  /* 0 when none */
    int has_arg;
} cli_opt;

typedef struct cli_args {
    int argc;
    char **argv;
    int i;
    const cli_opt *opts; /* terminated by a NULL name */
    const char *cmd;
    int positional_only; /* after "--" */
    const char **words;  /* where positional words go, in order */
    int max_words, nwords;
    int id;              /* the option cli_next found: its index in opts */
    const char *arg;     /* and its value, or NULL */
    int bad;             /* cli_next printed a usage error */
} cli_args;

/* Positional words go into words[0 .. max_words) in the order given; one
 * more is a usage error. */
void cli_args_init(cli_args *a, int argc, char **argv, const cli_opt *opts, const char *cmd,
                   const char **words, int max_words);
/* Moves to the next option: 1 with a->id and a->arg set, 0 at the end or,
 * with a->bad set, after printing a usage error. Options and positionals
 * may be mixed; "-" is a positional; "--" ends the options; "--name=value"
 * is accepted. */
int cli_next(cli_args *a);

/* Strict number parsing: the whole string, in [min, max]. Return CLI_OK or
 * print a usage error naming the flag and return CLI_USAGE. */
int cli_parse_double(const char *cmd, const char *flag, const char *s, double min,
                     double max, double *out);
/* The same in [min, limit): limit itself is out of range. */
int cli_parse_double_below(const char *cmd, const char *flag, const char *s, double min,
                           double limit, double *out);
int cli_parse_u64(const char *cmd, const char *flag, const char *s, uint64_t min,
                  uint64_t max, uint64_t *out);
int cli_parse_u32(const char *cmd, const char *flag, const char *s, uint32_t min,
                  uint32_t max, uint32_t *out);
/* A frame rate "25", "29.97" or "30000/1001" as a fraction. */
int cli_parse_fps(const char *cmd, const char *flag, const char *s, uint32_t *num,
                  uint32_t *den);

/* --fps for a scene: its sampling rate (a usage error when not a valid rate). */
int cli_parse_scene_fps(const char *cmd, const char *s, import_opts *o);
/* The help lines of --animation, --mesh and --fps for scene inputs. */
#define SCENE_OPTIONS_HELP                                                                 \
    "  --animation NAME|INDEX  a scene's clip to bake (default: the first; 'meshwave info'\n" \
    "                        lists them)\n"                                                 \
    "  --mesh NAME|INDEX     bake that mesh only (default: every mesh of the scene, merged)\n" \
    "  --fps N               a scene's sampling rate (default: its clip's own, from the\n"  \
    "                        spacing of its keys, 10..120; an MD2: 10)\n"

/* The help line of --threads (a .mwv input's decoder; encode: also its encoder). */
#define THREADS_HELP                                                                       \
    "  --threads N           threads decoding a .mwv input, 0 = one per core (default 1);\n" \
    "                        the frames are the same at every count\n"

/* ---- progress on a terminal only ---- */

typedef struct cli_progress {
    int on;
    int shown;
    double last;
    const char *what;
} cli_progress;

void cli_progress_init(cli_progress *p, const char *what);
void cli_progress_update(cli_progress *p, uint64_t n, uint64_t total);
void cli_progress_done(cli_progress *p);
double cli_now(void);

/* ---- paths, files, JSON ---- */

/* A malloc'd copy of path with its extension replaced by ext (".obj"). */
char *cli_replace_ext(const char *path, const char *ext);
int cli_file_exists(const char *path);
/* Checks that pattern holds exactly one %d-style conversion (%d, %4d, %04d;
 * %% is a literal %). */
int cli_pattern_valid(const char *pattern);
/* Formats a valid pattern with index; -1 when out is too small. */
int cli_pattern_format(char *out, size_t size, const char *pattern, uint64_t index);
/* Kinds the tool adds to the library's: a scene read through Assimp
 * (import.h), and glTF, read as a scene and written by gltf_write.c. */
#define CLI_FILE_SCENE ((mw_file_kind)0x100)
#define CLI_FILE_GLTF ((mw_file_kind)0x101)
/* 1 for either kind above. */
int cli_kind_is_scene(mw_file_kind kind);
/* The kind named by a path; "-" is MW_FILE_MWV unless hint says otherwise
 * (hint: NULL or "pc2", "mdd", "obj", "mwv"). */
mw_file_kind cli_kind(const char *path, const char *hint);
const char *cli_kind_name(mw_file_kind kind);
/* A display name for a path ("stdin"/"stdout" for "-"). */
const char *cli_display_name(const char *path, int output);

void cli_json_string(FILE *f, const char *s);
void cli_json_double(FILE *f, double v);

/* Frame number of the first file of an OBJ sequence, as the library reads them. */
#define CLI_SEQUENCE_FIRST 0

/* ---- outputs that replace their targets only on success (output.c) ---- */

typedef struct cli_output_file {
    char *path; /* the target */
    char *tmp;  /* the temporary beside it */
} cli_output_file;

/* The files one command writes; zero-initialise. */
typedef struct cli_outputs {
    cli_output_file *files;
    size_t count, cap;
} cli_outputs;

/* Creates a temporary file beside path (same directory and extension, the
 * mode a new file would get) that takes path's place at cli_outputs_finish.
 * *tmp (may be NULL) is its name, owned by o. With f not NULL the file is
 * opened in *f ("w+b"; the caller closes it before finishing), else the
 * caller writes it by name. Prints and returns CLI_FAIL on error. */
int cli_outputs_add(cli_outputs *o, const char *path, const char **tmp, FILE **f);
/* ok: renames every temporary over its target, in the order added; else (or
 * when a rename fails) removes the temporaries left. Frees; CLI_OK only when
 * ok and every rename succeeded (printed otherwise). */
int cli_outputs_finish(cli_outputs *o, int ok);
/* 1 when a and b are the same existing file (device and inode, through
 * symbolic links), whatever their names. */
int cli_same_file(const char *a, const char *b);
/* Refuses (a usage error, CLI_USAGE) an output that is the input under any
 * name; for OBJ patterns, their first files are compared. '-' is never the
 * same as anything. */
int cli_check_not_input(const char *cmd, const char *input, mw_file_kind in_kind,
                        const char *output, mw_file_kind out_kind);

/* ---- .mwv record reader (mwvread.c) ---- */

typedef struct mwv_reader {
    FILE *f;
    const char *name; /* for messages */
    int own;          /* close f at the end */
    uint8_t *buf;
    size_t cap, start, end;
    uint64_t pos;   /* file offset of buf[start] */
    uint64_t limit; /* bytes of the file to use */
    uint64_t taken; /* bytes read from the file so far (<= limit) */
    int eof;        /* no more bytes: end of file or limit */
    int limited;    /* the limit, not the file, ended the input */
    int ioerr;
    uint8_t *header;    /* the first header packet, to tell a repeat from a new stream */
    size_t header_size;
} mwv_reader;

typedef enum mwv_status {
    MWV_RECORD = 0, /* a record: payload valid until the next call */
    MWV_END,        /* no bytes left */
    MWV_CUT,        /* the input ends inside a record */
    MWV_BAD,        /* the bytes at pos are not a valid record */
    MWV_IOERR,      /* reading failed (errno) */
    MWV_NOMEM,
    MWV_NEWSTREAM   /* a header unlike the first: another stream (files cat'ed
                       together) starts at the record just read */
} mwv_status;

/* Opens path ("-" = stdin); uses at most limit bytes. Prints and returns CLI_FAIL on error. */
int mwv_open(mwv_reader *r, const char *path, uint64_t limit);
/* Next record; *record_end is the file offset right after it. */
mwv_status mwv_next(mwv_reader *r, const uint8_t **payload, size_t *size,
                    uint64_t *record_end);
/* After MWV_BAD: skips the broken record, or scans to the next "MW". */
void mwv_skip_bad(mwv_reader *r);
void mwv_close(mwv_reader *r);

/* ---- frame sources (source.c) ---- */

typedef struct source_opts {
    const char *topology;  /* --topology, or NULL */
    int auto_topology;     /* else take NAME.obj beside a NAME.pc2 / NAME.mdd when it exists */
    uint64_t truncate;     /* .mwv: use only this many bytes; UINT64_MAX = all */
    int play;              /* .mwv: best effort (the "play" strategy) instead of "wait" */
    uint32_t threads;      /* .mwv: the decoder's threads (--threads); 1 by default */
    import_opts scene;     /* a scene: the clip, the mesh and the rate */
} source_opts;

void source_default_opts(source_opts *o);

typedef struct source {
    mw_file_kind kind;
    const char *path;
    const char *name;        /* display name */
    uint32_t num_vertices;
    uint32_t num_triangles;
    const uint32_t *triangles;
    uint64_t num_frames;     /* 0 = unknown until the end */
    double fps;              /* 0 = the file does not say */
    uint64_t produced;       /* frames handed out */

    /* internals */
    source_opts opts;
    FILE *f;
    mw_cache_header header;
    uint8_t *frame_bytes;
    mw_anim anim;            /* whole animation (OBJ, OBJ sequence) */
    mw_anim topo;            /* topology read from an OBJ */
    char *topo_path;
    mwv_reader rd;
    mw_decoder *dec;
    mw_stream_info info;
    int have_info;
    int ended;               /* mw_decoder_end called */
    uint64_t complete_at_end;
    int warned;
    uint64_t settled;        /* frames before this one get no more data */
    int cut;                 /* input ended inside a record */
    uint64_t bytes;          /* .mwv bytes used */
    float *last;             /* previous frame, to fill gaps */
    int have_last;
    float *pend;             /* a frame that came after a gap */
    uint64_t pend_frame;
    int have_pend;
} source;

/* Opens any readable animation. Prints a message and returns CLI_FAIL on error. */
int source_open(source *s, const char *path, const source_opts *o);
/* Writes the next frame: 1, 0 at the end, -1 on error (printed). */
int source_next(source *s, float *xyz);
/* Checks after the last frame (e.g. a stream that ended early); CLI_OK or CLI_FAIL. */
int source_finish(source *s);
void source_close(source *s);

/* ---- frame sinks (sink.c) ---- */

typedef struct sink {
    mw_file_kind kind;
    const char *path;
    const char *name;
    FILE *f;
    int is_stdout;
    cli_outputs out;     /* every file written, renamed into place at the end */
    int keep_topology;   /* NAME.obj beside is the input's own topology: leave it */
    int seekable;
    uint32_t num_vertices, num_triangles;
    const uint32_t *triangles;
    uint64_t declared;   /* frames in the header written */
    uint64_t written;
    double fps;
    uint8_t *buf;
    uint64_t data_start; /* where frame 0 starts in the file */
    float *frames;       /* glTF: every frame, written at the end */
    uint64_t frames_cap;
    int failed;
} sink;

/* Opens an output of the given kind for frames of num_vertices vertices.
 * frames is the expected count (0 = unknown); triangles may be NULL. */
int sink_open(sink *k, const char *path, mw_file_kind kind, uint32_t num_vertices,
              const uint32_t *triangles, uint32_t num_triangles, uint64_t frames, double fps);
/* Writes one frame; CLI_OK or CLI_FAIL (printed). */
int sink_write(sink *k, const float *xyz);
/* Fixes the header if the count changed, closes, and only then puts every
 * file written (the point cache, NAME.obj beside it, each OBJ of a
 * sequence) in place of the old ones; CLI_OK or CLI_FAIL. With ok == 0 it
 * removes what it wrote and leaves every old file as it was. */
int sink_close(sink *k, int ok);

/* ---- commands ---- */

int cmd_encode(int argc, char **argv);
int cmd_decode(int argc, char **argv);
int cmd_info(int argc, char **argv);
int cmd_compare(int argc, char **argv);
int cmd_convert(int argc, char **argv);
int cmd_simulate(int argc, char **argv);

#endif
