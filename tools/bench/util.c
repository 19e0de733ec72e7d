/* Streams, the playback schedule, timers and small helpers. */
#define _POSIX_C_SOURCE 200809L
#include <math.h>
#include <stdarg.h>
#include <stdlib.h>
#include <string.h>
#include <sys/resource.h>
#include <time.h>

#include "bench.h"

int bs_reserve(bench_stream *s, size_t extra)
{
    if (extra > SIZE_MAX - s->size)
        return -1;
    size_t need = s->size + extra;
    if (need <= s->cap)
        return 0;
    size_t cap = s->cap ? s->cap : 4096;
    while (cap < need)
        cap = cap > SIZE_MAX / 2 ? need : cap * 2;
    uint8_t *d = realloc(s->data, cap);
    if (!d)
        return -1;
    s->data = d;
    s->cap = cap;
    return 0;
}

int bs_append(bench_stream *s, const void *data, size_t size)
{
    if (bs_reserve(s, size))
        return -1;
    memcpy(s->data + s->size, data, size);
    s->size += size;
    return 0;
}

int bs_end_unit(bench_stream *s, uint64_t frames_complete)
{
    if (s->num_units == s->units_cap) {
        size_t cap = s->units_cap ? s->units_cap * 2 : 256;
        uint64_t *e = realloc(s->unit_end, cap * sizeof *e);
        if (!e)
            return -1;
        s->unit_end = e;
        uint64_t *f = realloc(s->unit_frames, cap * sizeof *f);
        if (!f)
            return -1;
        s->unit_frames = f;
        s->units_cap = cap;
    }
    s->unit_end[s->num_units] = s->size;
    s->unit_frames[s->num_units] = frames_complete;
    s->num_units++;
    return 0;
}

void bs_reset(bench_stream *s)
{
    s->size = 0;
    s->num_units = 0;
    s->topology_bytes = 0;
    s->topology_exact = 0;
    s->topology_spread = 0;
    s->param_extra = 0;
}

void bs_free(bench_stream *s)
{
    free(s->data);
    free(s->unit_end);
    free(s->unit_frames);
    memset(s, 0, sizeof *s);
}

/* Bytes of unit 0 .. i that code the topology rather than positions. */
static uint64_t topology_before(const bench_stream *s, size_t i)
{
    if (s->topology_spread)
        return s->num_units ? s->topology_bytes * (i + 1) / s->num_units : 0;
    return s->topology_bytes < s->unit_end[i] ? s->topology_bytes : s->unit_end[i];
}

/* The lowest rate that never stalls, counting every byte or positions
 * only; *frame and *bytes say where it binds. */
static double stallfree(const bench_stream *s, uint64_t frames, double fps, double startup,
                        int positions_only, uint64_t *frame, uint64_t *bytes)
{
    uint64_t done = 0;
    double rate = 0;
    for (size_t i = 0; i < s->num_units && done < frames; i++) {
        uint64_t f = s->unit_frames[i];
        if (f > frames)
            f = frames;
        if (f <= done)
            continue;
        uint64_t need = s->unit_end[i] - (positions_only ? topology_before(s, i) : 0);
        double t = startup + (double)done / fps;
        if ((double)need / t > rate) {
            rate = (double)need / t;
            *frame = done;
            *bytes = need;
        }
        done = f;
    }
    /* Some frames never complete by the schedule: no rate is enough. */
    return done < frames ? INFINITY : rate * 8.0 / 1000.0;
}

/*
 * Bytes arrive at a constant rate B from t = 0; frame k is shown at
 * startup + k / fps and needs every byte up to the unit that completes it.
 * The lowest B that never stalls is max_k need(k) / (startup + k / fps).
 * Within the frames one unit completes, the earliest is the binding one.
 * The target figure counts positions only, as the size does: a per-frame
 * peer's stream holds no topology, and meshwave's header holds all of it.
 */
void bench_schedule(const bench_stream *s, const bench_input *in, const bench_options *o,
                    bench_result *r)
{
    uint64_t frames = in->anim.num_frames;
    double fps = in->fps > 0 ? in->fps : 25.0;
    uint64_t f_all = 0, b_all = 0;
    r->stallfree_frame = r->stallfree_bytes = 0;
    r->stallfree_kbps = stallfree(s, frames, fps, o->startup_s, 1, &r->stallfree_frame,
                                  &r->stallfree_bytes);
    r->stallfree_all_kbps = stallfree(s, frames, fps, o->startup_s, 0, &f_all, &b_all);
    r->first_frame_bytes = s->size;
    for (size_t i = 0; i < s->num_units; i++)
        if (s->unit_frames[i] > 0) {
            r->first_frame_bytes = s->unit_end[i];
            break;
        }
    r->first_frame_ms = (double)r->first_frame_bytes * 8.0 / (o->bandwidth_kbps * 1000.0) * 1000.0;
}

double bench_now(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec + (double)ts.tv_nsec * 1e-9;
}

double bench_cpu_now(void)
{
    struct timespec ts;
    struct rusage ru;
    clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &ts);
    double t = (double)ts.tv_sec + (double)ts.tv_nsec * 1e-9;
    if (getrusage(RUSAGE_CHILDREN, &ru) == 0)
        t += (double)(ru.ru_utime.tv_sec + ru.ru_stime.tv_sec) +
             (double)(ru.ru_utime.tv_usec + ru.ru_stime.tv_usec) * 1e-6;
    return t;
}

void bench_errf(char *err, size_t errlen, const char *fmt, ...)
{
    if (!err || !errlen)
        return;
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(err, errlen, fmt, ap);
    va_end(ap);
}

size_t bench_varint_put(uint8_t *out, uint64_t v)
{
    size_t n = 0;
    while (v >= 0x80) {
        out[n++] = (uint8_t)(v | 0x80);
        v >>= 7;
    }
    out[n++] = (uint8_t)v;
    return n;
}

size_t bench_varint_get(const uint8_t *in, size_t len, uint64_t *v)
{
    uint64_t x = 0;
    for (size_t i = 0; i < len && i < 10; i++) {
        uint64_t b = in[i] & 0x7f;
        if (i == 9 && b > 1)
            return 0;
        x |= b << (7 * i);
        if (!(in[i] & 0x80)) {
            *v = x;
            return i + 1;
        }
    }
    return 0;
}
