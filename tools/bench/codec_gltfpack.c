/* gltfpack, the route a meshoptimizer user takes to the web: the animation
 * written as glTF by `meshwave convert` (one morph target a frame), then
 * `gltfpack -cc`. The stream is the packed .glb, whole (a viewer plays it
 * once it has all of it). The frames come back through gltfpack_peer.py,
 * which plays gltfpack's output as a glTF viewer would, at the input's frame
 * times, and matches its vertices back to the input's (gltfpack reorders and
 * merges them). Both programs run as child processes, whose CPU time the
 * bench counts: encoding includes the read-back, and decoding only reads
 * the script's frames, which times no decoder (reported n/a). Present only
 * when gltfpack is on the PATH. */
#define _POSIX_C_SOURCE 200809L
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/wait.h>
#include <unistd.h>

#include "bench.h"

#ifndef MWB_SOURCE_ROOT
#define MWB_SOURCE_ROOT "."
#endif
#ifndef MWB_MESHWAVE_CLI
#define MWB_MESHWAVE_CLI "meshwave"
#endif

typedef struct gp_state {
    char dir[64];           /* the files of this configuration */
} gp_state;

int bench_gltfpack_available(void)
{
    const char *path = getenv("PATH");
    char buf[4096];
    while (path && *path) {
        size_t n = strcspn(path, ":");
        if (n > 0 && n + sizeof "/gltfpack" < sizeof buf) {
            memcpy(buf, path, n);
            memcpy(buf + n, "/gltfpack", sizeof "/gltfpack");
            if (access(buf, X_OK) == 0)
                return 1;
        }
        path += n;
        if (*path)
            path++;
    }
    return 0;
}

static int gp_open(void **state, const bench_config *c, const bench_input *in, char *err,
                   size_t errlen)
{
    (void)c;
    (void)in;
    gp_state *g = calloc(1, sizeof *g);
    if (!g) {
        bench_errf(err, errlen, "out of memory");
        return MW_ENOMEM;
    }
    snprintf(g->dir, sizeof g->dir, "/tmp/mwb-gltfpack-XXXXXX");
    if (!mkdtemp(g->dir)) {
        bench_errf(err, errlen, "mkdtemp failed");
        free(g);
        return MW_EIO;
    }
    *state = g;
    return MW_OK;
}

static void gp_close(void *state)
{
    gp_state *g = state;
    static const char *files[] = { "in.pc2", "in.obj", "packed.glb", "played.pc2" };
    char path[128];
    for (size_t i = 0; i < sizeof files / sizeof files[0]; i++) {
        snprintf(path, sizeof path, "%s/%s", g->dir, files[i]);
        unlink(path);
    }
    rmdir(g->dir);
    free(g);
}

/* Runs argv, its output to /dev/null; 0 when it exits 0. */
static int run(char *const argv[])
{
    pid_t pid = fork();
    if (pid < 0)
        return -1;
    if (pid == 0) {
        if (!freopen("/dev/null", "w", stdout) || !freopen("/dev/null", "w", stderr))
            _exit(127);
        execvp(argv[0], argv);
        _exit(127);
    }
    int st;
    if (waitpid(pid, &st, 0) != pid)
        return -1;
    return WIFEXITED(st) && WEXITSTATUS(st) == 0 ? 0 : -1;
}

static int gp_encode(void *state, const bench_config *c, const bench_input *in,
                     bench_stream *out, char *err, size_t errlen)
{
    (void)c;
    gp_state *g = state;
    char pc2[128], packed[128];
    mw_io_error ioe;
    snprintf(pc2, sizeof pc2, "%s/in.pc2", g->dir);
    snprintf(packed, sizeof packed, "%s/packed.glb", g->dir);
    int e = mw_anim_write(&in->anim, pc2, 1, &ioe);
    if (e < 0) {
        bench_errf(err, errlen, "%s", ioe.message);
        return e;
    }
    char *argv[] = { "python3", MWB_SOURCE_ROOT "/tools/bench/gltfpack_peer.py",
                     MWB_MESHWAVE_CLI, pc2, "--keep", g->dir, NULL };
    if (run(argv) < 0) {
        bench_errf(err, errlen, "gltfpack_peer.py failed on %s", in->name);
        return MW_EIO;
    }
    FILE *f = fopen(packed, "rb");
    if (!f) {
        bench_errf(err, errlen, "no %s", packed);
        return MW_EIO;
    }
    char buf[65536];
    size_t n;
    e = MW_OK;
    while ((n = fread(buf, 1, sizeof buf, f)) > 0)
        if (bs_append(out, buf, n)) {
            bench_errf(err, errlen, "out of memory");
            e = MW_ENOMEM;
            break;
        }
    fclose(f);
    if (e == MW_OK && bs_end_unit(out, in->anim.num_frames))
        e = MW_ENOMEM;
    return e;
}

static int gp_decode(void *state, const bench_config *c, const bench_input *in,
                     const bench_stream *s, bench_decode *d, char *err, size_t errlen)
{
    (void)c;
    (void)s;
    gp_state *g = state;
    char played[128];
    mw_anim a;
    mw_io_error ioe;
    snprintf(played, sizeof played, "%s/played.pc2", g->dir);
    memset(&a, 0, sizeof a);
    int e = mw_anim_read(&a, played, NULL, NULL, &ioe);
    if (e < 0) {
        bench_errf(err, errlen, "%s", ioe.message);
        return e;
    }
    if (a.num_vertices != in->anim.num_vertices || a.num_frames != in->anim.num_frames) {
        bench_errf(err, errlen, "gltfpack's frames: %u vertices, %u frames", a.num_vertices,
                   a.num_frames);
        mw_anim_free(&a);
        return MW_EFORMAT;
    }
    for (uint32_t f = 0; f < a.num_frames; f++)
        d->fn(d->user, f, a.positions + (size_t)f * a.num_vertices * 3);
    mw_anim_free(&a);
    return MW_OK;
}

const bench_codec bench_codec_gltfpack = {
    .name = "gltfpack", .family = "gltfpack", .whole_file = 1, .decode_untimed = 1,
    .open = gp_open, .close = gp_close, .encode = gp_encode, .decode = gp_decode,
};
