/*
 * Animated scenes (FBX, glTF, Collada, .x, MD2, ...) read through Assimp,
 * baked to per-frame positions of one topology: import_assimp.c, or
 * import_none.c in a build without Assimp, whose functions say so.
 */
#ifndef MESHWAVE_TOOLS_IMPORT_H
#define MESHWAVE_TOOLS_IMPORT_H

#include "meshwave/meshio.h"

typedef struct import_opts {
    const char *animation; /* --animation NAME|INDEX, or NULL for the first clip */
    const char *mesh;      /* --mesh NAME|INDEX, or NULL to merge every mesh */
    double fps;            /* sampling rate; 0 = the clip's own */
} import_opts;

/* 1 when the build reads scenes. */
int import_available(void);
/* 1 when path names a scene the importer reads (by extension; never .obj,
 * which the library's own reader keeps). Without Assimp: a list of the
 * common ones, so that the tool can say what is missing. */
int import_claims(const char *path);
/* Bakes the chosen clip into a (positions, triangles, fps). Prints and
 * returns CLI_FAIL on any error, a left zeroed. */
int import_bake(mw_anim *a, const char *path, const import_opts *o);
/* meshwave info on a scene: its clips, meshes, vertex counts and durations. */
int import_info(const char *path, int json);

#endif
