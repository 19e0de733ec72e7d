/*
 * Helpers shared by anim.c and the meshio_*.c readers and writers. Never
 * installed: nothing here is part of the ABI.
 */
#ifndef MW_MESHIO_INTERNAL_H
#define MW_MESHIO_INTERNAL_H

#include <stdarg.h>
#include <stdint.h>
#include <stdio.h>

#include "meshwave/meshio.h"
#include "meshwave/meshwave.h"

#define MW_PC2_HEADER_BYTES 32
#define MW_MDD_COUNT_BYTES 8

/* Formats one line into err (when not NULL) and returns code, so that a
 * failure is reported as `return mw_io_fail(err, MW_EFORMAT, "%s: ...", name)`. */
#if defined(__GNUC__)
__attribute__((format(printf, 3, 4)))
#endif
int mw_io_fail(mw_io_error *err, int code, const char *fmt, ...);

/* The name a reader puts in its messages: name, or "<memory>" when NULL. */
const char *mw_io_name(const char *name);

/* Whether count items of unit bytes fit in a size_t. */
int mw_size_fits(uint64_t count, size_t unit);

/* *out = *l, or the defaults when l is NULL. */
void mw_io_limits_resolve(const mw_io_limits *l, mw_io_limits *out);

/* MW_OK when an animation of these counts fits the limits and the host's
 * size_t; MW_ELIMIT (with a message naming name) otherwise. */
int mw_io_check_counts(const mw_io_limits *l, uint64_t num_vertices, uint64_t num_frames,
                       uint64_t num_triangles, const char *name, mw_io_error *err);

/* Byte order, independent of the host's. */
uint32_t mw_load_u32le(const uint8_t *p);
uint32_t mw_load_u32be(const uint8_t *p);
void mw_store_u32le(uint8_t *p, uint32_t v);
void mw_store_u32be(uint8_t *p, uint32_t v);
float mw_load_f32(const uint8_t *p, int big_endian);
void mw_store_f32(uint8_t *p, float f, int big_endian);

/* Converts a whole cache body (num_frames frames at body) into a->positions,
 * which must be allocated, rejecting NaN and infinity with the frame and
 * vertex named. */
int mw_cache_body_to_host(mw_anim *a, const uint8_t *body, int big_endian, const char *name,
                          mw_io_error *err);

/* Checks one converted frame for NaN and infinity. */
/* Allocates a (positions only) and reads h's frames from f, converting each
 * to host order and rejecting non-finite values; frees a on failure. Shared
 * by the PC2 and MDD file readers, which differ only in their headers. */
int mw_cache_read_frames(FILE *f, mw_anim *a, const mw_cache_header *h, const char *path,
                         mw_io_error *err);

int mw_cache_check_frame(const float *xyz, uint32_t num_vertices, uint32_t frame,
                         const char *name, mw_io_error *err);

/* Reads a whole file into a malloc'd buffer (*size bytes, plus a NUL the size
 * does not count). MW_EIO with strerror, MW_ENOMEM, or MW_ELIMIT when the file
 * is larger than max_bytes. */
/* The size of a seekable file, left positioned at its start; -1 when it
 * cannot seek (a pipe), whose bytes must then be read as they come. */
long mw_io_seekable_size(FILE *f);

int mw_io_read_whole(const char *path, uint64_t max_bytes, uint8_t **data, size_t *size,
                     mw_io_error *err);

/* File readers and writers behind mw_anim_read / mw_anim_write. The readers
 * take a zeroed animation and leave it zeroed on failure. */
int mw_pc2_read_file(mw_anim *a, const char *path, const mw_io_limits *l, mw_io_error *err);
int mw_mdd_read_file(mw_anim *a, const char *path, const mw_io_limits *l, mw_io_error *err);
int mw_pc2_write_file(const mw_anim *a, const char *path, mw_io_error *err);
int mw_mdd_write_file(const mw_anim *a, const char *path, mw_io_error *err);
/* Writes frame `frame` of a with its triangles. */
int mw_obj_write_file(const mw_anim *a, uint32_t frame, const char *path, mw_io_error *err);

/* Closes f after a write, reporting MW_EIO naming path if the stream saw an
 * error or fclose fails. */
int mw_io_close_written(FILE *f, const char *path, mw_io_error *err);

/* fwrite that reports MW_EIO naming path. */
int mw_io_write(FILE *f, const void *data, size_t size, const char *path, mw_io_error *err);

/* fopen for reading, reporting MW_EIO naming path. */
int mw_io_open_read(FILE **f, const char *path, mw_io_error *err);

/* fopen for writing, reporting MW_EIO naming path. */
int mw_io_open_write(FILE **f, const char *path, mw_io_error *err);

#endif
