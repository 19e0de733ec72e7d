/*
 * meshwave-bench: the codec and its peers on the same animations, with the
 * same metrics (mw_metrics_*), the same timers and the same streaming model.
 *
 * A codec here is a pair of functions: encode an animation into a
 * bench_stream (bytes cut into units, each unit telling how many frames a
 * receiver can complete once it holds every unit up to it), and decode a
 * stream back into frames handed to a callback. Everything else (timing,
 * memory, metrics, the stall-free bandwidth, the reports) is shared.
 */
#ifndef MESHWAVE_BENCH_H
#define MESHWAVE_BENCH_H

#include <stddef.h>
#include <stdint.h>
#include <stdio.h>

#include "meshwave/meshio.h"
#include "meshwave/meshwave.h"

/* ---- streams ---------------------------------------------------------- */

typedef struct bench_stream {
    uint8_t *data;
    size_t size, cap;
    size_t num_units, units_cap;
    uint64_t *unit_end;     /* byte offset just past unit i */
    uint64_t *unit_frames;  /* frames complete once units 0..i have arrived */
    uint64_t topology_bytes;/* bytes that code the triangles, not positions */
    int topology_exact;     /* 1 when topology_bytes was measured exactly */
    int topology_spread;    /* 1: topology_bytes are spread evenly over the units
                               (Draco's per-frame connectivity); 0: all in the first */
    double param_extra;     /* codec-specific figure kept with the stream */
} bench_stream;

int bs_reserve(bench_stream *s, size_t extra);
int bs_append(bench_stream *s, const void *data, size_t size);
int bs_end_unit(bench_stream *s, uint64_t frames_complete);
void bs_reset(bench_stream *s);
void bs_free(bench_stream *s);

/* ---- inputs ----------------------------------------------------------- */

typedef struct bench_input {
    char name[64];          /* short name for tables: cow, cloth, wave-100k */
    char source[512];       /* where it came from: a path or a pattern spec */
    mw_anim anim;
    double fps;             /* the file's rate, else 25 */
    double diag;            /* bbox diagonal over all frames */
    float bbox_min[3], bbox_max[3];
    int zstd_level;         /* the level zstd runs at on this input */
} bench_input;

/* ---- configurations and codecs ---------------------------------------- */

struct bench_codec;

typedef struct bench_config {
    const struct bench_codec *codec;
    char setting[64];       /* e.g. "rmse=1e-04", "q=12, zstd 19" */
    double param;           /* the swept value */
    int iparam;             /* a second, integer knob (zstd level, meshwave packet bytes) */
    uint32_t segment;       /* meshwave segment frames; 0 = the whole animation */
    uint32_t levels;        /* meshwave wavelet levels; 0 = the profile's */
    int uniform_steps;      /* meshwave: one quantiser step a segment */
    uint32_t threads;       /* meshwave encoder and decoder threads; 1 = the caller's alone */
} bench_config;

typedef void (*bench_frame_fn)(void *user, uint64_t frame, const float *xyz);

typedef struct bench_decode {
    bench_frame_fn fn;
    void *user;
    int check_schedule;     /* compare the decoder's own frames-complete count */
    uint64_t schedule_mismatch; /* units where it disagreed with the encoder's */
} bench_decode;

typedef struct bench_codec {
    const char *name;       /* curve and table name */
    const char *family;     /* --codecs selector */
    int lossless;
    int whole_file;         /* frames complete only once everything arrived */
    int decode_untimed;     /* decode() only reads back frames made while encoding:
                               its speed is no decoder's, and is reported n/a */
    /* Optional per-configuration state, made before timing starts. */
    int (*open)(void **state, const bench_config *c, const bench_input *in,
                char *err, size_t errlen);
    void (*close)(void *state);
    int (*encode)(void *state, const bench_config *c, const bench_input *in,
                  bench_stream *out, char *err, size_t errlen);
    int (*decode)(void *state, const bench_config *c, const bench_input *in,
                  const bench_stream *s, bench_decode *d, char *err, size_t errlen);
} bench_codec;

/* Codec tables, in report order. Peers that were not built are absent. */
extern const bench_codec bench_codec_meshwave;
extern const bench_codec bench_codec_meshwave_paper;
extern const bench_codec bench_codec_meshwave_effort1;
#ifdef MWB_HAVE_ZSTD
extern const bench_codec bench_codec_zstd;
#endif
#if defined(MWB_HAVE_ZSTD) && defined(MWB_HAVE_MESHOPT)
extern const bench_codec bench_codec_meshopt_spatial;
extern const bench_codec bench_codec_meshopt_temporal;
#endif
#ifdef MWB_HAVE_DRACO
extern const bench_codec bench_codec_draco;
#endif
#ifdef MWB_HAVE_ZFP
extern const bench_codec bench_codec_zfp;
#endif
/* Runs the gltfpack program; its configurations exist only when
 * bench_gltfpack_available() finds it on the PATH. */
extern const bench_codec bench_codec_gltfpack;
int bench_gltfpack_available(void);

/* Peer library versions, for the report; "" when the peer was not built. */
const char *bench_peer_versions(void);

/* ---- results ---------------------------------------------------------- */

/* One configuration on one input. Fixed size: it crosses a pipe. */
typedef struct bench_result {
    int ok;
    char error[200];
    uint64_t bytes_total;       /* every byte the codec produced */
    uint64_t bytes_positions;   /* bytes_total minus the topology */
    uint64_t topology_bytes;
    int topology_exact;
    uint64_t units;             /* packets or frames */
    uint64_t frames_decoded;
    double bpfv, bpfv_all;
    double kg, rmse_diag, max_diag;
    double enc_s, dec_s;        /* CPU seconds (user + system), medians over the runs */
    double enc_wall_s, dec_wall_s; /* wall-clock seconds, medians */
    double enc_mvfps, dec_mvfps;
    int runs;
    double peak_rss_mib;        /* the child process, from wait4 */
    double enc_mem_mib, dec_mem_mib; /* growth above the phase's starting RSS */
    uint64_t first_frame_bytes; /* bytes before frame 0 is complete */
    double first_frame_ms;      /* the same at --bandwidth */
    double stallfree_kbps;      /* lowest rate that never stalls after the startup delay,
                                   counting positions only (as the size does) */
    double stallfree_all_kbps;  /* the same counting every byte, topology included */
    uint64_t stallfree_frame;   /* the frame that sets it (the tightest deadline) */
    uint64_t stallfree_bytes;   /* bytes needed before that frame is complete */
    uint64_t schedule_mismatch;
    double extra;               /* codec-specific (draco: connectivity bytes/frame) */
} bench_result;

typedef struct bench_options {
    const char *data_dir;
    int runs;
    int smoke;
    int fork;
    int verbose;
    double startup_s;           /* 1 s */
    double bandwidth_kbps;      /* for the time to first frame */
    int zstd_level, zstd_level_large;
    double large_mib;           /* raw float32 size above which zstd_level_large is used */
    uint32_t cloth_frames, wave_vertices, wave_frames;
    uint32_t packet_bytes;      /* meshwave packet_bytes; 0 = the library's default */
    uint32_t segment;           /* meshwave segment frames; 0 = the whole animation */
    uint32_t levels;            /* meshwave wavelet levels; 0 = the profile's */
    int uniform_steps;          /* meshwave: one quantiser step a segment */
    uint32_t threads;           /* meshwave threads (1); other than 1, speeds are wall-clock */
    const char *codecs;         /* NULL: all */
    double rmse[32]; int n_rmse;
    double keep[32]; int n_keep;
    int q[32]; int n_q;
    int draco_q[32]; int n_draco_q;
    double zfp_tol[32]; int n_zfp_tol;
    const char *markdown, *json;
} bench_options;

/* Computes the schedule figures of r from the stream's units. */
void bench_schedule(const bench_stream *s, const bench_input *in, const bench_options *o,
                    bench_result *r);

/* ---- inputs ----------------------------------------------------------- */

/* Loads "cloth", "cloth:N", "wave:V:F", a NAME in the data dir or a file path. */
int bench_input_load(bench_input *in, const char *spec, const bench_options *o,
                     char *err, size_t errlen);
void bench_input_free(bench_input *in);

/* ---- reports ---------------------------------------------------------- */

typedef struct bench_row {
    const bench_input *input;
    bench_config config;
    bench_result result;
} bench_row;

typedef struct bench_report {
    bench_row *rows;
    size_t num_rows, cap;
    bench_input **inputs;
    size_t num_inputs;
} bench_report;

void bench_write_markdown(FILE *f, const bench_report *rep, const bench_options *o,
                          const char *command);
int bench_write_json(FILE *f, const bench_report *rep, const bench_options *o,
                     const char *command);
void bench_machine(char *buf, size_t size);

/* ---- small helpers ---------------------------------------------------- */

double bench_now(void);     /* wall clock, seconds */
double bench_cpu_now(void); /* CPU seconds of this process and of the children
                               it has waited for (a peer that runs programs) */
void bench_errf(char *err, size_t errlen, const char *fmt, ...)
#if defined(__GNUC__)
    __attribute__((format(printf, 3, 4)))
#endif
    ;
size_t bench_varint_put(uint8_t *out, uint64_t v);
/* Reads a varint; 0 when malformed or past end, else the bytes used. */
size_t bench_varint_get(const uint8_t *in, size_t len, uint64_t *v);

#endif
