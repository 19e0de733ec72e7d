/*
 * Threads change nothing but the speed: at threads 1, 2, 3 and 0 (one per
 * core) the encoder writes the same packets and the decoder hands out the
 * same frames, in wait and in play mode, from whole and truncated streams,
 * with packets reordered, corrupt or over the memory bound, on the
 * built-in cloth and a real mesh. The decoder is driven as a player that
 * sends a few packets at a time (so that the workers have several to
 * decode side by side), and also one at a time.
 */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "check.h"
#include "codec_util.h"

static const uint32_t thread_counts[] = {2, 3, 0};
#define NCOUNTS (sizeof thread_counts / sizeof thread_counts[0])

/* What a decode gives: the frames by number, whether each came, and the
 * errors the calls returned, in order. */
typedef struct decoded {
    float *frames;
    uint8_t *got;
    uint64_t nframes;
    int errs[64];
    unsigned nerrs;
} decoded;

static void decoded_free(decoded *r)
{
    free(r->frames);
    free(r->got);
    memset(r, 0, sizeof(*r));
}

static void note_err(decoded *r, int e)
{
    if (e < 0 && e != MW_EAGAIN && r->nerrs < 64)
        r->errs[r->nerrs++] = e;
}

/* Sends packets[order[i]] for i < npk, `batch` at a time, asking for
 * frames in mode after each batch, then flushes, ends and asks for the
 * rest. With play the frames asked for before the end are best effort too. */
static void decode_run(const pktlist *l, const size_t *order, size_t npk, size_t batch,
                       mw_frame_mode mode, uint32_t threads, uint64_t max_memory, uint32_t nv,
                       uint64_t max_frames, decoded *r)
{
    memset(r, 0, sizeof(*r));
    r->frames = calloc((size_t)max_frames * nv * 3, sizeof(float));
    r->got = calloc(max_frames, 1);
    float *tmp = malloc((size_t)nv * 3 * sizeof(float));
    mw_decoder_settings s;
    mw_decoder_default_settings(&s);
    s.threads = threads;
    if (max_memory)
        s.max_memory = max_memory;
    mw_decoder *dec = NULL;
    CHECK(r->frames && r->got && tmp && mw_decoder_open(&dec, &s) == MW_OK);
    if (!dec || !tmp || !r->frames || !r->got) {
        free(tmp);
        mw_decoder_close(&dec);
        return;
    }
    for (size_t i = 0; i <= npk; i++) {
        if (i < npk) {
            note_err(r, mw_decoder_send_packet(dec, l->data[order[i]], l->size[order[i]]));
            if ((i + 1) % batch && i + 1 < npk)
                continue;
        } else {
            int e;
            while ((e = mw_decoder_flush(dec)) < 0)
                note_err(r, e);
            mw_decoder_end(dec);
        }
        uint64_t f;
        int e;
        while ((e = mw_decoder_get_frame(dec, mode, tmp, &f)) == MW_OK) {
            if (f < max_frames) {
                memcpy(r->frames + f * nv * 3, tmp, (size_t)nv * 3 * sizeof(float));
                r->got[f] = 1;
            }
            if (f + 1 > r->nframes)
                r->nframes = f + 1;
        }
        if (e != MW_EAGAIN && e != MW_EEOF)
            note_err(r, e);
    }
    CHECK(mw_decoder_flush(dec) == MW_OK); /* nothing left to report */
    free(tmp);
    mw_decoder_close(&dec);
}

/* Errors as a multiset: with threads a packet's error may come with a
 * later call, but every one comes, once. */
static int same_errors(const decoded *a, const decoded *b)
{
    if (a->nerrs != b->nerrs)
        return 0;
    int ca[16] = {0}, cb[16] = {0};
    for (unsigned i = 0; i < a->nerrs; i++) {
        ca[-a->errs[i] & 15]++;
        cb[-b->errs[i] & 15]++;
    }
    return memcmp(ca, cb, sizeof(ca)) == 0;
}

static void check_same(const decoded *ref, const decoded *t, uint32_t nv, const char *what,
                       uint32_t threads)
{
    CHECKF(ref->nframes == t->nframes, "%s threads %u: %llu frames, threads 1 %llu", what,
           threads, (unsigned long long)t->nframes, (unsigned long long)ref->nframes);
    uint64_t n = ref->nframes < t->nframes ? ref->nframes : t->nframes;
    CHECKF(memcmp(ref->got, t->got, n) == 0, "%s threads %u: other frames came", what, threads);
    uint64_t bad = n;
    for (uint64_t f = 0; f < n && bad == n; f++)
        if (memcmp(ref->frames + f * nv * 3, t->frames + f * nv * 3, (size_t)nv * 3 * sizeof(float)))
            bad = f;
    CHECKF(bad == n, "%s threads %u: frame %llu differs", what, threads, (unsigned long long)bad);
    CHECKF(same_errors(ref, t), "%s threads %u: %u errors, threads 1 %u", what, threads,
           t->nerrs, ref->nerrs);
}

/* One decode scenario at every thread count against threads 1. */
static void decode_all(const pktlist *l, const size_t *order, size_t npk, size_t batch,
                       mw_frame_mode mode, uint64_t max_memory, const mw_anim *a,
                       const char *what, decoded *ref_out)
{
    decoded ref;
    decode_run(l, order, npk, batch, mode, 1, max_memory, a->num_vertices, a->num_frames, &ref);
    for (size_t c = 0; c < NCOUNTS; c++) {
        decoded t;
        decode_run(l, order, npk, batch, mode, thread_counts[c], max_memory, a->num_vertices,
                   a->num_frames, &t);
        check_same(&ref, &t, a->num_vertices, what, thread_counts[c]);
        decoded_free(&t);
    }
    if (ref_out)
        *ref_out = ref;
    else
        decoded_free(&ref);
}

static int same_packets(const pktlist *a, const pktlist *b)
{
    if (a->n != b->n)
        return 0;
    for (size_t i = 0; i < a->n; i++)
        if (a->size[i] != b->size[i] || memcmp(a->data[i], b->data[i], a->size[i]) ||
            memcmp(&a->meta[i].frames_complete, &b->meta[i].frames_complete, sizeof(uint64_t)))
            return 0;
    return 1;
}

static size_t first_nodes(const pktlist *l, size_t from)
{
    for (size_t i = from; i < l->n; i++)
        if (l->meta[i].type == MW_PACKET_NODES)
            return i;
    return l->n;
}

static void run_input(const mw_anim *a, const mw_encoder_settings *base, const char *what)
{
    mw_encoder_settings s = *base;
    s.threads = 1;
    pktlist ref = {0};
    CHECKF(encode_anim(&s, a, &ref) == 0 && ref.n > 3, "%s: encode", what);
    for (size_t c = 0; c < NCOUNTS; c++) {
        pktlist t = {0};
        s.threads = thread_counts[c];
        CHECKF(encode_anim(&s, a, &t) == 0, "%s threads %u: encode", what, thread_counts[c]);
        CHECKF(same_packets(&ref, &t), "%s threads %u: other packets (%zu, threads 1 %zu)", what,
               thread_counts[c], t.n, ref.n);
        pktlist_free(&t);
    }

    size_t n = ref.n;
    size_t *order = malloc(n * sizeof(*order));
    for (size_t i = 0; i < n; i++)
        order[i] = i;
    char w[160];

    /* Whole stream, wait: a few packets at a time and one at a time. The
     * frames are the animation's, not just alike. */
    decoded whole;
    snprintf(w, sizeof w, "%s wait", what);
    decode_all(&ref, order, n, 5, MW_FRAME_COMPLETE, 0, a, w, &whole);
    CHECKF(whole.nframes == a->num_frames && whole.nerrs == 0, "%s: %llu frames, %u errors", w,
           (unsigned long long)whole.nframes, whole.nerrs);
    if (whole.nframes == a->num_frames) {
        mw_metrics m = compare_frames(a, whole.frames);
        CHECKF(m.rmse_diag < 1e-2, "%s: rmse/diag %g", w, m.rmse_diag);
    }
    decoded_free(&whole);
    snprintf(w, sizeof w, "%s wait one at a time", what);
    decode_all(&ref, order, n, 1, MW_FRAME_COMPLETE, 0, a, w, NULL);

    /* Play, truncated: half of the packets, then the end. */
    snprintf(w, sizeof w, "%s play truncated", what);
    decode_all(&ref, order, n / 2, 4, MW_FRAME_BEST_EFFORT, 0, a, w, NULL);
    snprintf(w, sizeof w, "%s wait truncated", what);
    decode_all(&ref, order, n / 2, 3, MW_FRAME_COMPLETE, 0, a, w, NULL);

    /* Reordered: a chained packet before its reference, which it waits for. */
    size_t k = first_nodes(&ref, 0), k2 = first_nodes(&ref, k + 1);
    if (k2 < n) {
        order[k] = k2;
        order[k2] = k;
        snprintf(w, sizeof w, "%s reordered", what);
        decode_all(&ref, order, n, 4, MW_FRAME_COMPLETE, 0, a, w, NULL);
        snprintf(w, sizeof w, "%s reordered play", what);
        decode_all(&ref, order, n, 4, MW_FRAME_BEST_EFFORT, 0, a, w, NULL);
        order[k] = k;
        order[k2] = k2;
    }

    /* Corrupt: the middle of a NODES packet's coefficients garbled. */
    size_t kc = first_nodes(&ref, n / 3);
    if (kc < n && ref.size[kc] > 64) {
        uint8_t *save = malloc(ref.size[kc]);
        memcpy(save, ref.data[kc], ref.size[kc]);
        for (size_t i = ref.size[kc] / 2; i < ref.size[kc]; i++)
            ref.data[kc][i] = (uint8_t)(0xA5 ^ (i * 37));
        decoded c;
        snprintf(w, sizeof w, "%s corrupt play", what);
        decode_all(&ref, order, n, 4, MW_FRAME_BEST_EFFORT, 0, a, w, &c);
        decoded_free(&c);
        snprintf(w, sizeof w, "%s corrupt wait", what);
        decode_all(&ref, order, n, 4, MW_FRAME_COMPLETE, 0, a, w, NULL);
        memcpy(ref.data[kc], save, ref.size[kc]);
        free(save);
    }

    /* A memory bound that refuses some packets (MW_ELIMIT). */
    snprintf(w, sizeof w, "%s memory bound", what);
    decode_all(&ref, order, n, 4, MW_FRAME_BEST_EFFORT, (uint64_t)a->num_vertices * 3 * 4 * 6, a,
               w, NULL);
    free(order);
    pktlist_free(&ref);
}

/* An encoder closed while batches are queued and being coded drops them:
 * no leak and no hang (the sanitizer build checks). */
static void close_early(const mw_anim *a)
{
    mw_encoder_settings s;
    mw_encoder_default_settings(&s);
    s.segment_frames = 8;
    s.threads = 3;
    mw_encoder *enc = NULL;
    CHECK(mw_encoder_open(&enc, &s, a->num_vertices, a->triangles, a->num_triangles) == MW_OK);
    for (uint32_t f = 0; enc && f < a->num_frames; f++)
        CHECK(mw_encoder_send_frame(enc, a->positions + (size_t)f * a->num_vertices * 3) >= 0);
    mw_encoder_close(&enc);
    CHECK(enc == NULL);
}

/* Errors owed across a reset and a new header, at 2 threads: the errors of
 * packets sent before a reset go with them (a packet sent after it
 * answers for itself alone, as with 1 thread), and those sent before a new
 * header are still reported (they were, at their send, with 1 thread). */
static void errors_across_reset_and_header(const mw_anim *a)
{
    mw_encoder_settings s;
    mw_encoder_default_settings(&s);
    s.segment_frames = 30;
    s.packet_bytes = 1400;
    pktlist l = {0}, other = {0};
    CHECK(encode_anim(&s, a, &l) == 0);
    s.segment_frames = 20; /* another stream: another header */
    CHECK(encode_anim(&s, a, &other) == 0 && other.n > 0);
    size_t bad = first_nodes(&l, 1), next = first_nodes(&l, bad + 1);
    CHECK(bad < l.n && next < l.n);
    if (bad >= l.n || next >= l.n || !other.n) {
        pktlist_free(&l);
        pktlist_free(&other);
        return;
    }
    size_t cut = l.size[bad] / 3; /* a truncated NODES packet: MW_ECORRUPT */
    for (int header = 0; header < 2; header++) {
        mw_decoder_settings ds;
        mw_decoder_default_settings(&ds);
        ds.threads = 2;
        mw_decoder *d = NULL;
        CHECK(mw_decoder_open(&d, &ds) == MW_OK);
        if (!d)
            break;
        int errs = 0, e;
        for (size_t i = 0; i < bad; i++)
            errs += mw_decoder_send_packet(d, l.data[i], l.size[i]) < 0;
        errs += mw_decoder_send_packet(d, l.data[bad], cut) < 0;
        if (!header) {
            mw_decoder_reset(d);
            e = mw_decoder_send_packet(d, l.data[next], l.size[next]);
            CHECKF(e == MW_OK, "after a reset, a whole packet answered %d", e);
            e = mw_decoder_flush(d);
            CHECKF(e == MW_OK, "after a reset, flush answered %d", e);
        } else {
            errs += mw_decoder_send_packet(d, other.data[0], other.size[0]) < 0;
            while ((e = mw_decoder_flush(d)) < 0)
                errs++;
            CHECKF(errs == 1, "%d errors reported across a new header, not 1", errs);
        }
        mw_decoder_close(&d);
    }
    pktlist_free(&l);
    pktlist_free(&other);
}

int main(void)
{
    mw_anim cloth;
    CHECK(make_cloth(&cloth, 120, 0) == 0);
    mw_encoder_settings s;
    mw_encoder_default_settings(&s);
    run_input(&cloth, &s, "cloth");
    s.segment_frames = 30; /* four segments: coded side by side */
    s.packet_bytes = 1400; /* nodes split into vertex ranges */
    run_input(&cloth, &s, "cloth segment 30 small packets");
    mw_encoder_paper_settings(&s);
    s.segment_frames = 50;
    run_input(&cloth, &s, "cloth paper segment 50");
    mw_anim_free(&cloth);
    CHECK(make_cloth(&cloth, 48, 0) == 0);
    mw_encoder_default_settings(&s);
    s.segment_frames = 16;
    s.effort = 1;
    run_input(&cloth, &s, "cloth 48 frames segment 16 effort 1");
    close_early(&cloth);
    errors_across_reset_and_header(&cloth);
    mw_anim_free(&cloth);

    const char *dir = check_data_dir();
    char pc2[1024], obj[1024];
    snprintf(pc2, sizeof pc2, "%s/cow.pc2", dir ? dir : ".");
    snprintf(obj, sizeof obj, "%s/cow.obj", dir ? dir : ".");
    mw_anim cow;
    mw_io_error ioe;
    if (dir && mw_anim_read(&cow, pc2, obj, NULL, &ioe) == 0) {
        mw_encoder_default_settings(&s);
        s.segment_frames = 60; /* several segments, and the planner's cuts */
        run_input(&cow, &s, "cow segment 60");
        mw_anim_free(&cow);
    } else {
        printf("skipping cow: %s\n", dir ? ioe.message : "MESHWAVE_DATA not set");
    }
    return check_done();
}
