/* glTF 2.0 output of an animation (gltf_write.c). */
#ifndef MESHWAVE_TOOLS_GLTF_WRITE_H
#define MESHWAVE_TOOLS_GLTF_WRITE_H

#include <stdint.h>
#include <stdio.h>

/* One morph target per frame after the first, and a weight per target per
 * frame: 4096 frames already take 64 MiB of weights. */
#define GLTF_MAX_FRAMES 4096u

/* Writes frames frames of num_vertices positions (3 floats each, frame
 * after frame) with their triangles (may be 0: points) to out, as a .glb
 * when binary, else a .gltf with its buffer inline. name is for messages.
 * CLI_OK, or CLI_FAIL printed. */
int gltf_write(FILE *out, const char *name, int binary, const float *positions,
               uint32_t num_vertices, uint64_t frames, const uint32_t *triangles,
               uint32_t num_triangles, double fps);

#endif
