/*
 * meshwave-bench: meshwave and its peers on the same animations.
 *
 * Every configuration runs in a forked child, so that its peak memory is its
 * own; the child encodes --runs times, decodes once for the metrics and
 * --runs times for the timings, and hands a bench_result back through a pipe.
 */
#define _DEFAULT_SOURCE
#include <errno.h>
#include <fcntl.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/resource.h>
#include <sys/time.h>
#include <sys/types.h>
#include <sys/wait.h>
#include <unistd.h>
#ifdef __GLIBC__
#include <malloc.h>
#endif

#include "bench.h"
#ifdef MWB_HAVE_ZSTD
#include <zstd.h>
#endif
#ifdef MWB_HAVE_MESHOPT
#include <meshoptimizer.h>
#endif
#ifdef MWB_HAVE_ZFP
#include <zfp.h>
#endif
#ifdef MWB_HAVE_DRACO
#include "draco_shim.h"
#endif

#ifndef MWB_SOURCE_ROOT
#define MWB_SOURCE_ROOT "."
#endif

static const bench_codec *const all_codecs[] = {
    &bench_codec_meshwave,
    &bench_codec_meshwave_effort1,
    &bench_codec_meshwave_paper,
#ifdef MWB_HAVE_ZSTD
    &bench_codec_zstd,
#endif
#if defined(MWB_HAVE_ZSTD) && defined(MWB_HAVE_MESHOPT)
    &bench_codec_meshopt_spatial,
    &bench_codec_meshopt_temporal,
#endif
#ifdef MWB_HAVE_DRACO
    &bench_codec_draco,
#endif
#ifdef MWB_HAVE_ZFP
    &bench_codec_zfp,
#endif
    &bench_codec_gltfpack,
};
#define NUM_CODECS (sizeof all_codecs / sizeof all_codecs[0])

const char *bench_peer_versions(void)
{
    static char buf[256];
    size_t n = 0;
    buf[0] = '\0';
#ifdef MWB_HAVE_ZSTD
    n += (size_t)snprintf(buf + n, sizeof buf - n, "zstd %s", ZSTD_versionString());
#else
    n += (size_t)snprintf(buf + n, sizeof buf - n, "zstd not built");
#endif
#ifdef MWB_HAVE_MESHOPT
    n += (size_t)snprintf(buf + n, sizeof buf - n, ", meshoptimizer %d.%d%s",
                          MESHOPTIMIZER_VERSION / 1000, (MESHOPTIMIZER_VERSION % 1000) / 10,
#ifdef MWB_HAVE_ZSTD
                          ""
#else
                          " (unused: needs zstd)"
#endif
    );
#else
    n += (size_t)snprintf(buf + n, sizeof buf - n, ", meshoptimizer not built");
#endif
#ifdef MWB_HAVE_DRACO
    n += (size_t)snprintf(buf + n, sizeof buf - n, ", draco %s", mwb_draco_version());
#else
    n += (size_t)snprintf(buf + n, sizeof buf - n, ", draco not built");
#endif
#ifdef MWB_HAVE_ZFP
    n += (size_t)snprintf(buf + n, sizeof buf - n, ", zfp %s", ZFP_VERSION_STRING);
#else
    n += (size_t)snprintf(buf + n, sizeof buf - n, ", zfp not built");
#endif
    snprintf(buf + n, sizeof buf - n, ", gltfpack %s",
             bench_gltfpack_available() ? "on the PATH" : "not installed");
    return buf;
}

/* ---- memory ----------------------------------------------------------- */

/* A field of /proc/self/status in KiB; NAN when unavailable. */
static double status_kib(const char *key)
{
    FILE *f = fopen("/proc/self/status", "r");
    if (!f)
        return NAN;
    char line[256];
    double v = NAN;
    size_t kl = strlen(key);
    while (fgets(line, sizeof line, f))
        if (!strncmp(line, key, kl)) {
            v = strtod(line + kl, NULL);
            break;
        }
    fclose(f);
    return v;
}

/* Resets the peak RSS (VmHWM) to the current RSS (Linux >= 4.0). */
static int hwm_reset(void)
{
    int fd = open("/proc/self/clear_refs", O_WRONLY);
    if (fd < 0)
        return -1;
    ssize_t n = write(fd, "5", 1);
    close(fd);
    return n == 1 ? 0 : -1;
}

/* Hands free heap pages back before a phase, so that the phase's RSS growth
 * is its own (reused pages fault in again). malloc's settings stay the
 * default ones, which the codecs' speed depends on. */
static void heap_trim(void)
{
#ifdef __GLIBC__
    malloc_trim(0);
#endif
}

/* ---- one configuration ------------------------------------------------ */

typedef struct frame_ctx {
    const mw_anim *ref;
    mw_metrics_acc *acc;
    uint64_t next;
    int bad;
    float sink;
} frame_ctx;

static void on_frame_metrics(void *user, uint64_t frame, const float *xyz)
{
    frame_ctx *c = user;
    if (frame != c->next || frame >= c->ref->num_frames) {
        c->bad = 1;
        return;
    }
    mw_metrics_acc_add_frame(c->acc, c->ref->positions + frame * c->ref->num_vertices * 3, xyz);
    c->next++;
}

static void on_frame_count(void *user, uint64_t frame, const float *xyz)
{
    frame_ctx *c = user;
    if (frame != c->next)
        c->bad = 1;
    c->next++;
    c->sink += xyz[0];
}

static int cmp_double(const void *a, const void *b)
{
    double x = *(const double *)a, y = *(const double *)b;
    return x < y ? -1 : x > y;
}

static double median(double *v, int n)
{
    qsort(v, (size_t)n, sizeof *v, cmp_double);
    return n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}

static void run_config(const bench_input *in, const bench_config *c, const bench_options *o,
                       bench_result *r)
{
    memset(r, 0, sizeof *r);
    const bench_codec *k = c->codec;
    const mw_anim *a = &in->anim;
    const double vf = (double)a->num_vertices * a->num_frames;
    int runs = o->runs;
    /* CPU times, then wall-clock times, of every run. */
    double *te = calloc((size_t)runs * 2, sizeof *te), *td = calloc((size_t)runs * 2, sizeof *td);
    void *state = NULL;
    bench_stream s = { 0 };
    mw_metrics_acc *acc = NULL;
    double peak = 0, base, hwm;
    int mem_ok;
    char *err = r->error;
    size_t errlen = sizeof r->error;
    r->enc_mem_mib = r->dec_mem_mib = NAN;
    if (!te || !td) {
        bench_errf(err, errlen, "out of memory");
        goto out;
    }
    if (k->open && k->open(&state, c, in, err, errlen) < 0)
        goto out;

    heap_trim();
    base = status_kib("VmRSS:");
    hwm = status_kib("VmHWM:");
    if (hwm > peak)
        peak = hwm;
    mem_ok = hwm_reset() == 0;
    for (int i = 0; i < runs; i++) {
        bs_reset(&s);
        double w0 = bench_now(), t0 = bench_cpu_now();
        int e = k->encode(state, c, in, &s, err, errlen);
        te[i] = bench_cpu_now() - t0;
        te[runs + i] = bench_now() - w0;
        if (e < 0) {
            if (!err[0])
                bench_errf(err, errlen, "encode: %s", mw_strerror(e));
            goto out;
        }
        if (i == 0) {
            hwm = status_kib("VmHWM:");
            if (hwm > peak)
                peak = hwm;
            if (mem_ok)
                r->enc_mem_mib = (hwm - base) / 1024.0;
        }
    }
    r->runs = runs;
    r->bytes_total = s.size;
    r->topology_bytes = s.topology_bytes <= s.size ? s.topology_bytes : s.size;
    r->topology_exact = s.topology_exact;
    r->bytes_positions = s.size - r->topology_bytes;
    r->units = s.num_units;
    r->extra = s.param_extra;
    r->bpfv = mw_bpfv(r->bytes_positions, a->num_vertices, a->num_frames);
    r->bpfv_all = mw_bpfv(r->bytes_total, a->num_vertices, a->num_frames);
    bench_schedule(&s, in, o, r);

    /* The metrics pass: decoded frames against the input, one at a time. */
    heap_trim();
    base = status_kib("VmRSS:");
    hwm = status_kib("VmHWM:");
    if (hwm > peak)
        peak = hwm;
    mem_ok = hwm_reset() == 0;
    if (mw_metrics_acc_open(&acc, a->num_vertices) < 0) {
        bench_errf(err, errlen, "mw_metrics_acc_open failed");
        goto out;
    }
    frame_ctx fc = { .ref = a, .acc = acc };
    bench_decode d = { .fn = on_frame_metrics, .user = &fc, .check_schedule = 1 };
    int e = k->decode(state, c, in, &s, &d, err, errlen);
    hwm = status_kib("VmHWM:");
    if (hwm > peak)
        peak = hwm;
    if (mem_ok)
        r->dec_mem_mib = (hwm - base) / 1024.0;
    if (e < 0) {
        if (!err[0])
            bench_errf(err, errlen, "decode: %s", mw_strerror(e));
        goto out;
    }
    if (fc.bad || fc.next != a->num_frames) {
        bench_errf(err, errlen, "decoded %llu frames of %u%s", (unsigned long long)fc.next,
                   a->num_frames, fc.bad ? ", out of order" : "");
        goto out;
    }
    r->frames_decoded = fc.next;
    r->schedule_mismatch = d.schedule_mismatch;
    mw_metrics m;
    mw_metrics_acc_result(acc, &m);
    r->kg = m.kg;
    r->rmse_diag = m.rmse_diag;
    r->max_diag = m.max_diag;

    for (int i = 0; i < runs; i++) {
        frame_ctx cc = { .ref = a };
        bench_decode dd = { .fn = on_frame_count, .user = &cc };
        double w0 = bench_now(), t0 = bench_cpu_now();
        e = k->decode(state, c, in, &s, &dd, err, errlen);
        td[i] = bench_cpu_now() - t0;
        td[runs + i] = bench_now() - w0;
        if (e < 0 || cc.bad || cc.next != a->num_frames) {
            if (!err[0])
                bench_errf(err, errlen, "decode run %d differs", i);
            goto out;
        }
    }
    r->enc_s = median(te, runs);
    r->dec_s = median(td, runs);
    r->enc_wall_s = median(te + runs, runs);
    r->dec_wall_s = median(td + runs, runs);
    /* Threads share the work out: only the wall clock shows what they gain. */
    r->enc_mvfps = vf / (o->threads != 1 ? r->enc_wall_s : r->enc_s) / 1e6;
    r->dec_mvfps = k->decode_untimed ? NAN : vf / (o->threads != 1 ? r->dec_wall_s : r->dec_s) / 1e6;
    r->ok = 1;
out:
    hwm = status_kib("VmHWM:");
    if (hwm > peak)
        peak = hwm;
    r->peak_rss_mib = peak / 1024.0;
    mw_metrics_acc_close(&acc);
    bs_free(&s);
    if (k->close && state)
        k->close(state);
    free(te);
    free(td);
}

static void run_forked(const bench_input *in, const bench_config *c, const bench_options *o,
                       bench_result *r)
{
    int fd[2];
    if (!o->fork || pipe(fd)) {
        run_config(in, c, o, r);
        return;
    }
    fflush(NULL);
    pid_t pid = fork();
    if (pid < 0) {
        close(fd[0]);
        close(fd[1]);
        run_config(in, c, o, r);
        return;
    }
    if (pid == 0) {
        close(fd[0]);
        bench_result res;
        run_config(in, c, o, &res);
        const char *p = (const char *)&res;
        size_t left = sizeof res;
        while (left) {
            ssize_t n = write(fd[1], p, left);
            if (n <= 0) {
                if (n < 0 && errno == EINTR)
                    continue;
                _exit(1);
            }
            p += n;
            left -= (size_t)n;
        }
        _exit(0);
    }
    close(fd[1]);
    size_t got = 0;
    while (got < sizeof *r) {
        ssize_t n = read(fd[0], (char *)r + got, sizeof *r - got);
        if (n < 0 && errno == EINTR)
            continue;
        if (n <= 0)
            break;
        got += (size_t)n;
    }
    close(fd[0]);
    int status = 0;
    struct rusage ru;
    memset(&ru, 0, sizeof ru);
    while (wait4(pid, &status, 0, &ru) < 0 && errno == EINTR)
        ;
    if (got != sizeof *r) {
        memset(r, 0, sizeof *r);
        if (WIFSIGNALED(status))
            bench_errf(r->error, sizeof r->error, "the child died of signal %d",
                       WTERMSIG(status));
        else
            bench_errf(r->error, sizeof r->error, "the child exited with %d",
                       WEXITSTATUS(status));
    }
    double maxrss = (double)ru.ru_maxrss / 1024.0; /* KiB on Linux */
    if (maxrss > r->peak_rss_mib)
        r->peak_rss_mib = maxrss;
}

/* ---- options ---------------------------------------------------------- */

static void usage(FILE *f)
{
    fprintf(f,
"usage: meshwave-bench [OPTIONS] [INPUT...]\n"
"\n"
"Runs meshwave and the peer codecs that were built on each INPUT and prints a\n"
"Markdown report. INPUT is a .pc2/.mdd (topology from NAME.obj beside it), an OBJ\n"
"sequence, a NAME in the data directory (NAME.pc2 + NAME.obj), 'cloth' or\n"
"'cloth:FRAMES' (the built-in drape), or 'wave:VERTICES:FRAMES'. Default: cow and\n"
"horse-gallop from the data directory when present, cloth:400 and wave:100000:200.\n"
"\n"
"  --data DIR            the data directory (default $MESHWAVE_DATA, else\n"
"                        ../shared/data beside the source tree)\n"
"  --runs N              timed runs per configuration; the median counts (default 3)\n"
"  --markdown FILE       write the report there instead of stdout\n"
"  --json FILE           write every figure as JSON (tools/bench/plot_rd.py plots it)\n"
"  --codecs LIST         a subset of meshwave,meshwave-effort1,paper,zstd,meshopt,draco,zfp,\n"
"                        gltfpack (when it is on the PATH)\n"
"  --rmse LIST           meshwave default-profile sweep (default\n"
"                        1e-3,7e-4,6e-4,5.5e-4,5e-4,4e-4,3e-4,2.5e-4,2e-4,1.8e-4,1.5e-4,1.2e-4,1e-4,7e-5,5e-5,3e-5,2e-5,1e-5)\n"
"  --keep LIST           meshwave paper-profile sweep (default 0.1,0.01)\n"
"  --q LIST              meshopt quantisation bits (default 8..16)\n"
"  --draco-q LIST        Draco quantisation bits (default 8..16)\n"
"  --zfp-tol LIST        ZFP tolerance / bbox diagonal (default 1e-2,3e-3,1e-3,3e-4,1e-4,3e-5,1e-5)\n"
"  --packet-bytes N      meshwave packet size target (default: the library's)\n"
"  --segment N           meshwave segment length in frames, at least 2 (default: the whole\n"
"                        animation)\n"
"  --levels N            meshwave wavelet levels per segment, 1..16 (default: each\n"
"                        profile's own)\n"
"  --uniform-steps       meshwave: one quantiser step a segment, not varying along time\n"
"  --threads N           meshwave encoder and decoder threads, 0 = one per core (default 1);\n"
"                        other than 1, every codec's speed is from wall-clock time\n"
"  --zstd-level N        zstd level (default 19)\n"
"  --zstd-level-large N  zstd level on inputs above --large-mib of float32 (default 9)\n"
"  --large-mib M         (default 64)\n"
"  --cloth-frames N      frames of the default cloth (400)\n"
"  --wave-vertices N     vertices of the default wave (100000)\n"
"  --wave-frames N       frames of the default wave (200)\n"
"  --startup S           startup delay for the stall-free bandwidth, seconds (1)\n"
"  --bandwidth KBPS      link rate for the time to frame 0, kbit/s (1000)\n"
"  --smoke               a few seconds on tiny inputs; checks the figures, exits 1 if not sane\n"
"  --no-fork             run configurations in this process (peak RSS is then cumulative)\n"
"  -q, --quiet           no progress lines on stderr\n"
"  -h, --help\n");
}

static int parse_doubles(const char *s, double *out, int max)
{
    int n = 0;
    char *buf = strdup(s), *save = NULL;
    if (!buf)
        return -1;
    for (char *t = strtok_r(buf, ",", &save); t; t = strtok_r(NULL, ",", &save)) {
        char *end;
        errno = 0;
        double v = strtod(t, &end);
        if (errno || *end || !(v > 0) || !isfinite(v) || n == max) {
            free(buf);
            return -1;
        }
        out[n++] = v;
    }
    free(buf);
    return n ? n : -1;
}

/* "8..16" or "8,10,12". */
static int parse_ints(const char *s, int *out, int max, int lo, int hi)
{
    int n = 0;
    char *buf = strdup(s), *save = NULL;
    if (!buf)
        return -1;
    for (char *t = strtok_r(buf, ",", &save); t; t = strtok_r(NULL, ",", &save)) {
        char *end;
        long a = strtol(t, &end, 10), b = a;
        if (end[0] == '.' && end[1] == '.')
            b = strtol(end + 2, &end, 10);
        if (*end || a < lo || b > hi || a > b) {
            free(buf);
            return -1;
        }
        for (long v = a; v <= b; v++) {
            if (n == max) {
                free(buf);
                return -1;
            }
            out[n++] = (int)v;
        }
    }
    free(buf);
    return n ? n : -1;
}

static int parse_uint(const char *s, long lo, long hi, long *out)
{
    char *end;
    errno = 0;
    long v = strtol(s, &end, 10);
    if (errno || *end || !*s || v < lo || v > hi)
        return -1;
    *out = v;
    return 0;
}

static int codec_selected(const bench_options *o, const bench_codec *k)
{
    if (!o->codecs)
        return 1;
    size_t fl = strlen(k->family);
    for (const char *p = o->codecs; *p;) {
        size_t n = strcspn(p, ",");
        if (n == fl && !strncmp(p, k->family, n))
            return 1;
        p += n;
        if (*p)
            p++;
    }
    return 0;
}

static int check_codecs(const char *list)
{
    static const char *known[] = { "meshwave", "meshwave-effort1", "paper", "zstd",
                                   "meshopt", "draco", "zfp", "gltfpack" };
    for (const char *p = list; *p;) {
        size_t n = strcspn(p, ",");
        int ok = 0;
        for (size_t i = 0; i < sizeof known / sizeof known[0]; i++)
            if (strlen(known[i]) == n && !strncmp(p, known[i], n))
                ok = 1;
        if (!ok)
            return -1;
        p += n;
        if (*p)
            p++;
    }
    return 0;
}

/* ---- configurations --------------------------------------------------- */

static size_t make_configs(const bench_input *in, const bench_options *o, bench_config *out,
                           size_t max)
{
    size_t n = 0;
    for (size_t ci = 0; ci < NUM_CODECS; ci++) {
        const bench_codec *k = all_codecs[ci];
        if (!codec_selected(o, k))
            continue;
#define ADD(param_, iparam_, ...)                                                    \
    do {                                                                             \
        if (n < max) {                                                               \
            out[n].codec = k;                                                        \
            out[n].param = (param_);                                                 \
            out[n].iparam = (iparam_);                                               \
            snprintf(out[n].setting, sizeof out[n].setting, __VA_ARGS__);            \
            n++;                                                                     \
        }                                                                            \
    } while (0)
        if (k == &bench_codec_meshwave || k == &bench_codec_meshwave_effort1 ||
            k == &bench_codec_meshwave_paper) {
            int paper = k == &bench_codec_meshwave_paper;
            int count = paper ? o->n_keep : o->n_rmse;
            for (int i = 0; i < count; i++) {
                char extra[64] = "";
                if (o->packet_bytes)
                    snprintf(extra, sizeof extra, ", %u B packets", o->packet_bytes);
                if (o->segment)
                    snprintf(extra + strlen(extra), sizeof extra - strlen(extra),
                             ", segments of %u", o->segment);
                if (o->levels)
                    snprintf(extra + strlen(extra), sizeof extra - strlen(extra),
                             ", %u levels", o->levels);
                if (o->uniform_steps && !paper)
                    snprintf(extra + strlen(extra), sizeof extra - strlen(extra),
                             ", uniform steps");
                if (o->threads != 1)
                    snprintf(extra + strlen(extra), sizeof extra - strlen(extra),
                             ", %u threads", o->threads);
                size_t before = n;
                if (paper)
                    ADD(o->keep[i], (int)o->packet_bytes, "keep=%g, velocity%s", o->keep[i],
                        extra);
                else
                    ADD(o->rmse[i], (int)o->packet_bytes, "rmse=%g%s", o->rmse[i], extra);
                if (n > before) {
                    out[n - 1].threads = o->threads;
                    out[n - 1].segment = o->segment;
                    out[n - 1].levels = o->levels;
                    out[n - 1].uniform_steps = o->uniform_steps;
                }
            }
        } else if (!strcmp(k->family, "zstd")) {
            ADD(0, in->zstd_level, "level %d", in->zstd_level);
        } else if (!strcmp(k->family, "meshopt")) {
            for (int i = 0; i < o->n_q; i++)
                ADD(o->q[i], in->zstd_level, "q=%d, zstd %d", o->q[i], in->zstd_level);
        } else if (!strcmp(k->family, "draco")) {
            for (int i = 0; i < o->n_draco_q; i++)
                ADD(o->draco_q[i], 0, "q=%d", o->draco_q[i]);
        } else if (!strcmp(k->family, "zfp")) {
            for (int i = 0; i < o->n_zfp_tol; i++)
                ADD(o->zfp_tol[i], 0, "tol=%g·diag", o->zfp_tol[i]);
        } else if (!strcmp(k->family, "gltfpack") && bench_gltfpack_available()) {
            ADD(0, 0, "-cc, of meshwave's .glb");
        }
#undef ADD
    }
    return n;
}

/* How tight a configuration is: higher means a smaller error is expected. */
static double tightness(const bench_config *c)
{
    const char *f = c->codec->family;
    if (!strcmp(f, "meshwave") || !strcmp(f, "meshwave-effort1") || !strcmp(f, "zfp"))
        return -c->param;
    return c->param; /* paper: keep; meshopt, draco: bits */
}

/* ---- smoke checks ----------------------------------------------------- */

static int smoke_check(const bench_report *rep)
{
    int bad = 0;
    for (size_t i = 0; i < rep->num_rows; i++) {
        const bench_row *row = &rep->rows[i];
        const bench_result *r = &row->result;
        const char *who = row->config.codec->name;
#define FAIL(...)                                                                    \
    do {                                                                             \
        fprintf(stderr, "smoke: %s %s %s: ", row->input->name, who, row->config.setting); \
        fprintf(stderr, __VA_ARGS__);                                                \
        fprintf(stderr, "\n");                                                       \
        bad++;                                                                       \
    } while (0)
        if (!r->ok) {
            FAIL("failed: %s", r->error);
            continue;
        }
        if (!r->bytes_total || !isfinite(r->bpfv) || !(r->bpfv >= 0) || !(r->bpfv_all >= r->bpfv))
            FAIL("bad size: %llu bytes, %g bpfv", (unsigned long long)r->bytes_total, r->bpfv);
        if (!isfinite(r->kg) || !isfinite(r->rmse_diag) || !isfinite(r->max_diag) ||
            r->kg < 0 || r->rmse_diag < 0 || r->max_diag < r->rmse_diag * 0.999)
            FAIL("bad metrics: KG %g, rmse %g, max %g", r->kg, r->rmse_diag, r->max_diag);
        if (row->config.codec->lossless && (r->kg != 0 || r->max_diag != 0))
            FAIL("lossless but KG %g, max %g", r->kg, r->max_diag);
        if (!row->config.codec->lossless && !(r->kg < 100))
            FAIL("KG %g%% is no better than the centroids", r->kg);
        if (!(r->enc_mvfps > 0) || !isfinite(r->enc_mvfps) ||
            (!row->config.codec->decode_untimed && !(r->dec_mvfps > 0 && isfinite(r->dec_mvfps))))
            FAIL("bad speed: %g / %g", r->enc_mvfps, r->dec_mvfps);
        if (!(r->stallfree_kbps > 0) || !isfinite(r->stallfree_kbps))
            FAIL("bad stall-free rate %g", r->stallfree_kbps);
        if (!r->first_frame_bytes || r->first_frame_bytes > r->bytes_total)
            FAIL("frame 0 after %llu bytes of %llu", (unsigned long long)r->first_frame_bytes,
                 (unsigned long long)r->bytes_total);
        if (r->frames_decoded != row->input->anim.num_frames)
            FAIL("%llu frames decoded", (unsigned long long)r->frames_decoded);
        if (r->schedule_mismatch)
            FAIL("the decoder's frames-complete count disagreed with the encoder's on %llu packets",
                 (unsigned long long)r->schedule_mismatch);
        if (!(r->peak_rss_mib > 0))
            FAIL("no peak RSS");
        /* Tighter settings of the same codec must give a smaller KG error. */
        for (size_t j = 0; j < rep->num_rows; j++) {
            const bench_row *o = &rep->rows[j];
            if (o->input != row->input || o->config.codec != row->config.codec || !o->result.ok)
                continue;
            if (tightness(&o->config) > tightness(&row->config) && !(o->result.kg < r->kg))
                FAIL("KG %g at %s is not below KG %g here", o->result.kg, o->config.setting,
                     r->kg);
        }
#undef FAIL
    }
    return bad;
}

/* ---- main ------------------------------------------------------------- */

static void join_args(char *buf, size_t size, int argc, char **argv)
{
    size_t n = 0;
    buf[0] = '\0';
    for (int i = 0; i < argc && n + 1 < size; i++) {
        const char *a = i == 0 ? "meshwave-bench" : argv[i];
        int quote = a[strcspn(a, " \t'\"")] != '\0';
        n += (size_t)snprintf(buf + n, size - n, quote ? "%s'%s'" : "%s%s", i ? " " : "", a);
    }
}

static void progress(const bench_input *in, const bench_config *c, const bench_result *r)
{
    if (!r->ok) {
        fprintf(stderr, "%-14s %-22s %-18s FAILED: %s\n", in->name, c->codec->name, c->setting,
                r->error);
        return;
    }
    fprintf(stderr, "%-14s %-22s %-18s %8.4f bpfv  KG %-9.4g enc %7.3g dec %7.3g MVF/s  %7.1f MiB\n",
            in->name, c->codec->name, c->setting, r->bpfv, r->kg, r->enc_mvfps, r->dec_mvfps,
            r->peak_rss_mib);
}

int main(int argc, char **argv)
{
    bench_options o;
    memset(&o, 0, sizeof o);
    o.runs = 3;
    o.threads = 1;
    o.fork = 1;
    o.verbose = 1;
    o.startup_s = 1.0;
    o.bandwidth_kbps = 1000.0;
    o.zstd_level = 19;
    o.zstd_level_large = 9;
    o.large_mib = 64;
    o.cloth_frames = 400;
    o.wave_vertices = 100000;
    o.wave_frames = 200;
    static const double d_rmse[] = { 1e-3, 7e-4, 6e-4, 5.5e-4, 5e-4, 4e-4, 3e-4, 2.5e-4, 2e-4,
                                     1.8e-4, 1.5e-4, 1.2e-4, 1e-4, 7e-5, 5e-5, 3e-5, 2e-5, 1e-5 };
    static const double d_keep[] = { 0.1, 0.01 };
    static const double d_tol[] = { 1e-2, 3e-3, 1e-3, 3e-4, 1e-4, 3e-5, 1e-5 };
    int set_rmse = 0, set_keep = 0, set_q = 0, set_dq = 0, set_tol = 0, set_runs = 0, set_zl = 0;
    const char *inputs[64];
    int num_inputs = 0;

    for (int i = 1; i < argc; i++) {
        const char *a = argv[i];
        const char *v = i + 1 < argc ? argv[i + 1] : NULL;
        long n;
#define NEED_VALUE()                                                                 \
    do {                                                                             \
        if (!v) {                                                                    \
            fprintf(stderr, "meshwave-bench: %s needs a value\n", a);                \
            return 2;                                                                \
        }                                                                            \
        i++;                                                                         \
    } while (0)
#define BAD_VALUE()                                                                  \
    do {                                                                             \
        fprintf(stderr, "meshwave-bench: bad value for %s: '%s'\n", a, v);           \
        return 2;                                                                    \
    } while (0)
        if (!strcmp(a, "-h") || !strcmp(a, "--help")) {
            usage(stdout);
            return 0;
        } else if (!strcmp(a, "--smoke")) {
            o.smoke = 1;
        } else if (!strcmp(a, "--no-fork")) {
            o.fork = 0;
        } else if (!strcmp(a, "-q") || !strcmp(a, "--quiet")) {
            o.verbose = 0;
        } else if (!strcmp(a, "--data")) {
            NEED_VALUE();
            o.data_dir = v;
        } else if (!strcmp(a, "--markdown")) {
            NEED_VALUE();
            o.markdown = v;
        } else if (!strcmp(a, "--json")) {
            NEED_VALUE();
            o.json = v;
        } else if (!strcmp(a, "--codecs")) {
            NEED_VALUE();
            if (check_codecs(v))
                BAD_VALUE();
            o.codecs = v;
        } else if (!strcmp(a, "--runs")) {
            NEED_VALUE();
            if (parse_uint(v, 1, 1000, &n))
                BAD_VALUE();
            o.runs = (int)n;
            set_runs = 1;
        } else if (!strcmp(a, "--rmse")) {
            NEED_VALUE();
            if ((o.n_rmse = parse_doubles(v, o.rmse, 32)) < 0)
                BAD_VALUE();
            set_rmse = 1;
        } else if (!strcmp(a, "--keep")) {
            NEED_VALUE();
            if ((o.n_keep = parse_doubles(v, o.keep, 32)) < 0)
                BAD_VALUE();
            for (int k = 0; k < o.n_keep; k++)
                if (o.keep[k] > 1)
                    BAD_VALUE();
            set_keep = 1;
        } else if (!strcmp(a, "--q")) {
            NEED_VALUE();
            if ((o.n_q = parse_ints(v, o.q, 32, 1, 16)) < 0)
                BAD_VALUE();
            set_q = 1;
        } else if (!strcmp(a, "--draco-q")) {
            NEED_VALUE();
            if ((o.n_draco_q = parse_ints(v, o.draco_q, 32, 1, 24)) < 0)
                BAD_VALUE();
            set_dq = 1;
        } else if (!strcmp(a, "--zfp-tol")) {
            NEED_VALUE();
            if ((o.n_zfp_tol = parse_doubles(v, o.zfp_tol, 32)) < 0)
                BAD_VALUE();
            set_tol = 1;
        } else if (!strcmp(a, "--zstd-level")) {
            NEED_VALUE();
            if (parse_uint(v, 1, 22, &n))
                BAD_VALUE();
            o.zstd_level = (int)n;
            set_zl = 1;
        } else if (!strcmp(a, "--zstd-level-large")) {
            NEED_VALUE();
            if (parse_uint(v, 1, 22, &n))
                BAD_VALUE();
            o.zstd_level_large = (int)n;
        } else if (!strcmp(a, "--large-mib")) {
            NEED_VALUE();
            if (parse_uint(v, 1, 1L << 30, &n))
                BAD_VALUE();
            o.large_mib = (double)n;
        } else if (!strcmp(a, "--cloth-frames")) {
            NEED_VALUE();
            if (parse_uint(v, 2, 1L << 24, &n))
                BAD_VALUE();
            o.cloth_frames = (uint32_t)n;
        } else if (!strcmp(a, "--wave-vertices")) {
            NEED_VALUE();
            if (parse_uint(v, 4, 1L << 24, &n))
                BAD_VALUE();
            o.wave_vertices = (uint32_t)n;
        } else if (!strcmp(a, "--wave-frames")) {
            NEED_VALUE();
            if (parse_uint(v, 2, 1L << 24, &n))
                BAD_VALUE();
            o.wave_frames = (uint32_t)n;
        } else if (!strcmp(a, "--packet-bytes")) {
            NEED_VALUE();
            if (parse_uint(v, 64, 1L << 26, &n))
                BAD_VALUE();
            o.packet_bytes = (uint32_t)n;
        } else if (!strcmp(a, "--segment")) {
            NEED_VALUE();
            if (parse_uint(v, 2, 65539, &n))
                BAD_VALUE();
            o.segment = (uint32_t)n;
        } else if (!strcmp(a, "--levels")) {
            NEED_VALUE();
            if (parse_uint(v, 1, MW_MAX_LEVELS, &n))
                BAD_VALUE();
            o.levels = (uint32_t)n;
        } else if (!strcmp(a, "--uniform-steps")) {
            o.uniform_steps = 1;
        } else if (!strcmp(a, "--threads")) {
            NEED_VALUE();
            if (parse_uint(v, 0, MW_THREADS_MAX, &n))
                BAD_VALUE();
            o.threads = (uint32_t)n;
        } else if (!strcmp(a, "--startup")) {
            NEED_VALUE();
            char *end;
            o.startup_s = strtod(v, &end);
            if (*end || !(o.startup_s > 0) || !isfinite(o.startup_s))
                BAD_VALUE();
        } else if (!strcmp(a, "--bandwidth")) {
            NEED_VALUE();
            char *end;
            o.bandwidth_kbps = strtod(v, &end);
            if (*end || !(o.bandwidth_kbps > 0) || !isfinite(o.bandwidth_kbps))
                BAD_VALUE();
        } else if (a[0] == '-' && a[1]) {
            fprintf(stderr, "meshwave-bench: unknown option %s (try --help)\n", a);
            return 2;
        } else {
            if (num_inputs == 64) {
                fprintf(stderr, "meshwave-bench: too many inputs\n");
                return 2;
            }
            inputs[num_inputs++] = a;
        }
#undef NEED_VALUE
#undef BAD_VALUE
    }

    if (o.smoke) {
        /* Tiny inputs, one run, two points per sweep: seconds, not minutes. */
        static const double s_rmse[] = { 1e-3, 1e-4 }, s_keep[] = { 0.1 }, s_tol[] = { 1e-3, 1e-4 };
        static const int s_q[] = { 10, 14 };
        if (!set_rmse)
            memcpy(o.rmse, s_rmse, sizeof s_rmse), o.n_rmse = 2;
        if (!set_keep)
            memcpy(o.keep, s_keep, sizeof s_keep), o.n_keep = 1;
        if (!set_q)
            memcpy(o.q, s_q, sizeof s_q), o.n_q = 2;
        if (!set_dq)
            memcpy(o.draco_q, s_q, sizeof s_q), o.n_draco_q = 2;
        if (!set_tol)
            memcpy(o.zfp_tol, s_tol, sizeof s_tol), o.n_zfp_tol = 2;
        if (!set_runs)
            o.runs = 1;
        if (!set_zl)
            o.zstd_level = 3;
        if (!num_inputs) {
            inputs[num_inputs++] = "cloth:40";
            inputs[num_inputs++] = "wave:2000:40";
        }
    }
    if (!o.n_rmse)
        memcpy(o.rmse, d_rmse, sizeof d_rmse), o.n_rmse = (int)(sizeof d_rmse / sizeof d_rmse[0]);
    if (!o.n_keep)
        memcpy(o.keep, d_keep, sizeof d_keep), o.n_keep = 2;
    if (!o.n_q)
        o.n_q = parse_ints("8..16", o.q, 32, 1, 16);
    if (!o.n_draco_q)
        o.n_draco_q = parse_ints("8..16", o.draco_q, 32, 1, 24);
    if (!o.n_zfp_tol)
        memcpy(o.zfp_tol, d_tol, sizeof d_tol), o.n_zfp_tol = (int)(sizeof d_tol / sizeof d_tol[0]);

    static char data_default[1024];
    if (!o.data_dir) {
        const char *env = getenv("MESHWAVE_DATA");
        if (env && *env) {
            o.data_dir = env;
        } else {
            snprintf(data_default, sizeof data_default, "%s/../shared/data", MWB_SOURCE_ROOT);
            o.data_dir = data_default;
        }
    }
    static char default_paths[2][1100];
    if (!num_inputs) {
        static const char *names[] = { "cow", "horse-gallop" };
        for (int k = 0; k < 2; k++) {
            snprintf(default_paths[k], sizeof default_paths[k], "%s/%s.pc2", o.data_dir, names[k]);
            if (access(default_paths[k], R_OK) == 0)
                inputs[num_inputs++] = default_paths[k];
            else if (o.verbose)
                fprintf(stderr, "meshwave-bench: %s not found, skipped\n", default_paths[k]);
        }
        inputs[num_inputs++] = "cloth";
        inputs[num_inputs++] = "wave";
    }

    char command[2048];
    join_args(command, sizeof command, argc, argv);
    if (o.verbose)
        fprintf(stderr, "meshwave-bench: meshwave %s; peers: %s; %d run%s\n",
                mw_version_string(), bench_peer_versions(), o.runs, o.runs == 1 ? "" : "s");

    bench_report rep = { 0 };
    rep.inputs = calloc((size_t)num_inputs, sizeof *rep.inputs);
    int status = 0;
    if (!rep.inputs)
        return 1;
    for (int ii = 0; ii < num_inputs; ii++) {
        bench_input *in = calloc(1, sizeof *in);
        char err[600] = "";
        if (!in || bench_input_load(in, inputs[ii], &o, err, sizeof err) < 0) {
            fprintf(stderr, "meshwave-bench: %s: %s\n", inputs[ii], err[0] ? err : "out of memory");
            free(in);
            status = 1;
            continue;
        }
        if (o.verbose)
            fprintf(stderr, "%s: %u vertices, %u triangles, %u frames, diag %g\n", in->name,
                    in->anim.num_vertices, in->anim.num_triangles, in->anim.num_frames, in->diag);
        rep.inputs[rep.num_inputs++] = in;
        bench_config configs[256];
        size_t nc = make_configs(in, &o, configs, 256);
        for (size_t c = 0; c < nc; c++) {
            if (rep.num_rows == rep.cap) {
                size_t cap = rep.cap ? rep.cap * 2 : 64;
                bench_row *rows = realloc(rep.rows, cap * sizeof *rows);
                if (!rows)
                    return 1;
                rep.rows = rows;
                rep.cap = cap;
            }
            bench_row *row = &rep.rows[rep.num_rows++];
            row->input = in;
            row->config = configs[c];
            run_forked(in, &configs[c], &o, &row->result);
            if (o.verbose)
                progress(in, &configs[c], &row->result);
        }
    }

    FILE *md = stdout;
    if (o.markdown && !(md = fopen(o.markdown, "w"))) {
        fprintf(stderr, "meshwave-bench: %s: %s\n", o.markdown, strerror(errno));
        return 1;
    }
    bench_write_markdown(md, &rep, &o, command);
    if (md != stdout && fclose(md)) {
        fprintf(stderr, "meshwave-bench: %s: write failed\n", o.markdown);
        status = 1;
    }
    if (o.json) {
        FILE *jf = fopen(o.json, "w");
        if (!jf || bench_write_json(jf, &rep, &o, command) || fclose(jf)) {
            fprintf(stderr, "meshwave-bench: %s: write failed\n", o.json);
            status = 1;
        }
    }
    if (o.smoke) {
        int bad = smoke_check(&rep);
        if (rep.num_inputs == 0 || rep.num_rows == 0)
            bad++;
        fprintf(stderr, "meshwave-bench --smoke: %zu configurations on %zu inputs, %d problem%s\n",
                rep.num_rows, rep.num_inputs, bad, bad == 1 ? "" : "s");
        if (bad)
            status = 1;
    }
    for (size_t i = 0; i < rep.num_inputs; i++) {
        bench_input_free(rep.inputs[i]);
        free(rep.inputs[i]);
    }
    free(rep.inputs);
    free(rep.rows);
    return status;
}
