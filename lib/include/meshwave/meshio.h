/*
 * Animations in memory, the point-cache and mesh files they come in, and the
 * error metrics every figure in this project is computed with.
 */
#ifndef MESHWAVE_MESHIO_H
#define MESHWAVE_MESHIO_H

#include <stddef.h>
#include <stdint.h>

#include "meshwave/export.h"

#ifdef __cplusplus
extern "C" {
#endif

/* A fixed-topology animation: positions[(f * num_vertices + v) * 3 + axis]. */
typedef struct mw_anim {
    uint32_t num_vertices;
    uint32_t num_frames;
    uint32_t num_triangles;
    float *positions;     /* 3 * num_vertices * num_frames, owned */
    uint32_t *triangles;  /* 3 * num_triangles, 0-based, owned; NULL if none */
    double fps;           /* 0 when the file does not say */
} mw_anim;

/* Allocates an animation with zeroed positions and triangles; MW_ENOMEM,
 * MW_EINVAL when a count is 0 (frames or vertices) or the size overflows. */
MW_API int mw_anim_alloc(mw_anim *a, uint32_t num_vertices, uint32_t num_frames,
                         uint32_t num_triangles);

/* Frees what the animation owns and zeroes it; takes a zeroed animation. */
MW_API void mw_anim_free(mw_anim *a);

/* Messages: every reader and writer fills err (when not NULL) with one line
 * naming the file and the problem, e.g. "cow.pc2: truncated after frame 12". */
typedef struct mw_io_error {
    char message[512];
} mw_io_error;

/* Limits that keep a hostile file from causing a huge allocation. */
typedef struct mw_io_limits {
    uint32_t max_vertices;   /* default 1 << 24 */
    uint32_t max_frames;     /* default 1 << 24 */
    uint32_t max_triangles;  /* default 1 << 25 */
    uint64_t max_bytes;      /* positions held in memory; default 16 GiB */
} mw_io_limits;

MW_API void mw_io_default_limits(mw_io_limits *l);

typedef enum mw_file_kind {
    MW_FILE_UNKNOWN = 0,
    MW_FILE_PC2,
    MW_FILE_MDD,
    MW_FILE_OBJ,          /* one OBJ file: a single frame plus topology */
    MW_FILE_OBJ_SEQUENCE, /* a printf pattern such as frames/%04d.obj */
    MW_FILE_MWV
} mw_file_kind;

/* The kind a path names, from its extension ("%d"-style patterns ending in .obj
 * are sequences). */
MW_API mw_file_kind mw_file_kind_from_path(const char *path);

/*
 * Reads an animation from a PC2, MDD, OBJ or OBJ sequence. topology (may be
 * NULL) names an OBJ whose faces become the triangles, and whose vertex count
 * must match; OBJ inputs carry their own faces. limits may be NULL for the
 * defaults. Returns MW_OK, MW_EIO, MW_EFORMAT, MW_ELIMIT or MW_ENOMEM.
 */
MW_API int mw_anim_read(mw_anim *a, const char *path, const char *topology,
                        const mw_io_limits *limits, mw_io_error *err);

/* Writes an animation as PC2, MDD, OBJ sequence (a pattern) or, for a .obj
 * path, frame 0 only. For a .pc2 or .mdd path with triangles, the topology is
 * written beside it with the extension replaced by .obj when write_topology. */
MW_API int mw_anim_write(const mw_anim *a, const char *path, int write_topology,
                         mw_io_error *err);

/* The format readers on memory, for parsers that already hold the bytes.
 * PC2 and MDD leave triangles NULL. */
MW_API int mw_pc2_read_memory(mw_anim *a, const uint8_t *data, size_t size,
                              const mw_io_limits *limits, const char *name,
                              mw_io_error *err);
MW_API int mw_mdd_read_memory(mw_anim *a, const uint8_t *data, size_t size,
                              const mw_io_limits *limits, const char *name,
                              mw_io_error *err);
/* One OBJ: v lines become frame 0, f lines (triangulated as fans, negative
 * and v/vt/vn indices accepted) the triangles. */
MW_API int mw_obj_read_memory(mw_anim *a, const char *text, size_t size,
                              const mw_io_limits *limits, const char *name,
                              mw_io_error *err);

/* The frame rates a file's times are believed to give; a rate outside is
 * taken as "the file does not say". The tool's --fps takes the same range. */
#define MW_FPS_MIN 1e-3
#define MW_FPS_MAX 1e6

/* The frame rate MDD frame times (seconds) give: 1 / step, snapped to the
 * whole, NTSC (N * 1000/1001) or 1/1000 rate float32 times were probably
 * written from, when they are evenly spaced and increasing. 0 when they are
 * not, or when the rate is outside [MW_FPS_MIN, MW_FPS_MAX] (times 1e-30 s
 * apart). For streaming readers that hold the times themselves. */
MW_API double mw_mdd_fps_from_times(const float *times, uint32_t num_frames);

/* Header fields of a PC2 or MDD, for streaming parsers. */
typedef struct mw_cache_header {
    uint32_t num_vertices;
    uint32_t num_frames;
    size_t header_bytes;      /* where frame 0 starts */
    size_t frame_bytes;       /* bytes per frame */
    float start_frame, sample_rate; /* PC2 only */
    int big_endian;           /* MDD */
} mw_cache_header;

/* Parses a PC2 (or MDD) header from the first bytes of a file; MW_EAGAIN when
 * more bytes are needed, MW_EFORMAT when it is not one. */
MW_API int mw_pc2_parse_header(const uint8_t *data, size_t size, mw_cache_header *h);
MW_API int mw_mdd_parse_header(const uint8_t *data, size_t size, mw_cache_header *h);

/* Serialises a PC2 or MDD header into out (at least 32 bytes); returns its size. */
MW_API size_t mw_pc2_write_header(uint8_t *out, uint32_t num_vertices, uint32_t num_frames,
                                  float start_frame, float sample_rate);
MW_API size_t mw_mdd_write_header(uint8_t *out, uint32_t num_vertices, uint32_t num_frames);

/* Converts one frame between host floats and the file's byte order. */
MW_API void mw_cache_frame_to_host(const uint8_t *in, float *xyz, uint32_t num_vertices,
                                   int big_endian);
MW_API void mw_cache_frame_from_host(const float *xyz, uint8_t *out, uint32_t num_vertices,
                                     int big_endian);

/* Error metrics, as ../shared/data/README.md defines them. */
typedef struct mw_metrics {
    double kg;          /* Karni-Gotsman error, percent */
    double rmse_diag;   /* RMS vertex error / bbox diagonal over all frames */
    double max_diag;    /* largest vertex error / that diagonal */
    double diag;        /* the reference's bbox diagonal */
    uint32_t vertices, frames;
} mw_metrics;

/* Compares test against reference frame by frame. They must have the same
 * counts: MW_EINVAL otherwise. */
MW_API int mw_metrics_compute(const mw_anim *reference, const mw_anim *test,
                              mw_metrics *m);

/* The same, accumulated a frame at a time, so that animations that do not
 * fit in memory can be compared. add_frame takes one frame of each. */
typedef struct mw_metrics_acc mw_metrics_acc;
MW_API int mw_metrics_acc_open(mw_metrics_acc **acc, uint32_t num_vertices);
MW_API void mw_metrics_acc_add_frame(mw_metrics_acc *acc, const float *reference,
                                     const float *test);
MW_API void mw_metrics_acc_result(const mw_metrics_acc *acc, mw_metrics *m);
MW_API void mw_metrics_acc_close(mw_metrics_acc **acc);

/* Bits per vertex per frame of a stream of bytes. */
MW_API double mw_bpfv(uint64_t bytes, uint32_t num_vertices, uint64_t num_frames);

#ifdef __cplusplus
}
#endif

#endif
