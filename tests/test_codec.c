/*
 * Codec round trips with their error bounds: the built-in cloth in both
 * profiles, every order, pre-filter and segmenting; the real sequences of
 * ../shared/data when present; and the encoder's refusal of bad input.
 */
#include <math.h>
#include <stdio.h>

#include "check.h"
#include "common/format.h"
#include "common/packet.h"
#include "entropy/coefcode.h"
#include "entropy/keyframe.h"
#include "entropy/topology.h"
#include "codec_util.h"

static mw_anim cloth;

static mw_metrics roundtrip(const mw_anim *a, const mw_encoder_settings *s, pktlist *pk,
                            float *out, const char *what)
{
    mw_metrics m;
    memset(&m, 0, sizeof(m));
    int err = encode_anim(s, a, pk);
    CHECKF(err == 0, "%s: encode failed: %s", what, mw_strerror(err));
    uint64_t nf = 0;
    err = decode_packets(pk, pk->n, MW_FRAME_COMPLETE, out, a->num_frames, a->num_vertices, &nf);
    CHECKF(err == 0, "%s: decode failed: %s", what, mw_strerror(err));
    CHECKF(nf == a->num_frames, "%s: %llu of %u frames", what, (unsigned long long)nf, a->num_frames);
    m = compare_frames(a, out);
    double bpfv = mw_bpfv(pktlist_bytes(pk, 1), a->num_vertices, a->num_frames);
    printf("%-34s %7zu bytes %6.3f bpfv  KG %.4f%%  rmse/diag %.3g  max/diag %.3g\n", what,
           pktlist_bytes(pk, 1), bpfv, m.kg, m.rmse_diag, m.max_diag);
    return m;
}

static void test_default_cloth(void)
{
    mw_encoder_settings s;
    mw_encoder_default_settings(&s);
    /* One step a segment: the orders and efforts below compare the same
     * quantiser (steps along time are the time order's; test_steps). */
    s.uniform_steps = 1;
    size_t n = (size_t)cloth.num_vertices * 3 * cloth.num_frames;
    float *ref = malloc(n * sizeof(float)), *out = malloc(n * sizeof(float));
    pktlist pk = {0};
    mw_metrics m = roundtrip(&cloth, &s, &pk, ref, "cloth default rmse 1e-4");
    CHECKF(m.rmse_diag <= 1e-4, "rmse/diag %g above the 1e-4 target", m.rmse_diag);
    CHECKF(m.rmse_diag >= 2e-5, "rmse/diag %g: the step is far finer than asked", m.rmse_diag);
    CHECKF(m.max_diag < 2e-3, "max/diag %g", m.max_diag);
    size_t bytes_default = pktlist_bytes(&pk, 1);
    pktlist_free(&pk);

    /* Every order sends the same quantised nodes: identical frames. */
    const mw_order orders[] = {MW_ORDER_DEPTH_FIRST, MW_ORDER_PROGRESSIVE};
    for (int i = 0; i < 2; i++) {
        s.order = orders[i];
        roundtrip(&cloth, &s, &pk, out, i ? "cloth progressive order" : "cloth depth-first order");
        CHECKF(memcmp(ref, out, n * sizeof(float)) == 0, "order %d decodes differently", (int)orders[i]);
        pktlist_free(&pk);
    }
    s.order = MW_ORDER_TIME;

    /* Effort 1 trades error for bits value by value: still within the
     * target, smaller, and alike in every order (its models are per level). */
    s.effort = 1;
    float *rdo = malloc(n * sizeof(float));
    m = roundtrip(&cloth, &s, &pk, rdo, "cloth default rmse 1e-4 effort 1");
    CHECKF(m.rmse_diag <= 1e-4, "effort 1: rmse/diag %g above the 1e-4 target", m.rmse_diag);
    CHECKF(m.max_diag < 2e-3, "effort 1: max/diag %g", m.max_diag);
    size_t bytes_rdo = pktlist_bytes(&pk, 1);
    CHECKF(bytes_rdo < bytes_default * 0.99, "effort 1: %zu bytes, effort 0: %zu", bytes_rdo,
           bytes_default);
    pktlist_free(&pk);
    s.order = MW_ORDER_PROGRESSIVE;
    roundtrip(&cloth, &s, &pk, out, "cloth progressive order effort 1");
    CHECKF(memcmp(rdo, out, n * sizeof(float)) == 0, "effort 1: progressive decodes differently");
    pktlist_free(&pk);
    free(rdo);
    s.order = MW_ORDER_TIME;
    s.effort = 0;

    /* Tighter and looser targets move the error and the size the right way. */
    s.rmse = 1e-5;
    m = roundtrip(&cloth, &s, &pk, out, "cloth default rmse 1e-5");
    CHECK(m.rmse_diag <= 1e-5);
    CHECK(pktlist_bytes(&pk, 1) > bytes_default);
    pktlist_free(&pk);
    s.rmse = 1e-3;
    m = roundtrip(&cloth, &s, &pk, out, "cloth default rmse 1e-3");
    CHECK(m.rmse_diag <= 1e-3);
    CHECK(pktlist_bytes(&pk, 1) < bytes_default);
    pktlist_free(&pk);

    /* A rate target lands near its rate. */
    s.rmse = 0;
    s.bpfv = 2.0;
    roundtrip(&cloth, &s, &pk, out, "cloth default bpfv 2");
    double bpfv = mw_bpfv(pktlist_bytes(&pk, 1), cloth.num_vertices, cloth.num_frames);
    CHECKF(bpfv <= 2.0 * 1.02 && bpfv >= 2.0 * 0.8, "bpfv %g for a target of 2", bpfv);
    pktlist_free(&pk);
    s.bpfv = 0;
    s.rmse = 1e-4;

    /* The other pre-filters. */
    s.prefilter = MW_PREFILTER_VELOCITY;
    m = roundtrip(&cloth, &s, &pk, out, "cloth default velocity");
    CHECKF(m.rmse_diag < 1e-3, "velocity rmse/diag %g", m.rmse_diag);
    pktlist_free(&pk);
    s.prefilter = MW_PREFILTER_ACCELERATION;
    m = roundtrip(&cloth, &s, &pk, out, "cloth default acceleration");
    CHECKF(m.rmse_diag < 1e-2, "acceleration rmse/diag %g", m.rmse_diag);
    pktlist_free(&pk);
    s.prefilter = MW_PREFILTER_POSITION;

    /* Segments: each meets the target, and decoding can start at any
     * segment's key with the same frames as a full decode. */
    s.segment_frames = 64;
    m = roundtrip(&cloth, &s, &pk, ref, "cloth default segment 64");
    CHECKF(m.rmse_diag <= 1e-4, "segmented rmse/diag %g", m.rmse_diag);
    size_t key = 0;
    for (size_t i = 0; i < pk.n; i++)
        if (pk.meta[i].type == MW_PACKET_KEY && pk.meta[i].segment == 3)
            key = i;
    CHECK(key > 0);
    pktlist late = {0};
    pktlist_push(&late, &pk.meta[0]); /* the header */
    for (size_t i = key; i < pk.n; i++)
        pktlist_push(&late, &pk.meta[i]);
    memset(out, 0, n * sizeof(float));
    uint64_t nf;
    CHECK(decode_packets(&late, late.n, MW_FRAME_COMPLETE, out, cloth.num_frames,
                         cloth.num_vertices, &nf) == 0);
    CHECK(nf == cloth.num_frames);
    size_t skip = (size_t)3 * 64 * cloth.num_vertices * 3;
    CHECK(memcmp(ref + skip, out + skip, (n - skip) * sizeof(float)) == 0);
    pktlist_free(&late);
    pktlist_free(&pk);
    free(ref);
    free(out);
}

static void test_paper_cloth(void)
{
    mw_encoder_settings s;
    mw_encoder_paper_settings(&s);
    size_t n = (size_t)cloth.num_vertices * 3 * cloth.num_frames;
    float *out = malloc(n * sizeof(float));
    pktlist pk = {0};
    mw_metrics m90 = roundtrip(&cloth, &s, &pk, out, "cloth paper keep 10%");
    size_t b90 = pktlist_bytes(&pk, 1);
    /* Huffman spends at least a bit per coefficient, zeros included. */
    CHECK(b90 * 8 >= (size_t)cloth.num_vertices * 3 * cloth.num_frames);
    pktlist_free(&pk);
    s.keep = 0.01;
    mw_metrics m99 = roundtrip(&cloth, &s, &pk, out, "cloth paper keep 1%");
    pktlist_free(&pk);
    CHECKF(m90.kg < m99.kg, "keeping more must be closer: %g vs %g", m90.kg, m99.kg);
    CHECKF(m90.kg < 5.0, "KG at keep 10%% is %g", m90.kg);
    /* Keeping everything with a fine step: only the velocity drift of the
     * published chain (the decoder integrates rounding errors) remains. */
    s.keep = 1.0;
    s.step = 1e-8;
    mw_metrics mall = roundtrip(&cloth, &s, &pk, out, "cloth paper keep all, step 1e-8");
    CHECKF(mall.rmse_diag < 1e-5, "keeping everything finely: %g", mall.rmse_diag);
    pktlist_free(&pk);
    s.keep = 0.1;
    s.step = 0;
    s.prefilter = MW_PREFILTER_POSITION;
    roundtrip(&cloth, &s, &pk, out, "cloth paper keep 10% position");
    pktlist_free(&pk);
    free(out);
}

static void test_real_data(void)
{
    const char *dir = check_data_dir();
    const char *names[] = {"cow", "horse-gallop"};
    for (int i = 0; i < 2; i++) {
        char pc2[1024], obj[1024];
        snprintf(pc2, sizeof(pc2), "%s/%s.pc2", dir ? dir : ".", names[i]);
        snprintf(obj, sizeof(obj), "%s/%s.obj", dir ? dir : ".", names[i]);
        mw_anim a;
        mw_io_error ioe;
        if (!dir || mw_anim_read(&a, pc2, obj, NULL, &ioe) < 0) {
            printf("skipping %s: %s\n", names[i], dir ? ioe.message : "MESHWAVE_DATA not set");
            continue;
        }
        mw_encoder_settings s;
        mw_encoder_default_settings(&s);
        float *out = malloc((size_t)a.num_vertices * 3 * a.num_frames * sizeof(float));
        pktlist pk = {0};
        char what[64];
        snprintf(what, sizeof(what), "%s default", names[i]);
        mw_metrics m = roundtrip(&a, &s, &pk, out, what);
        CHECKF(m.rmse_diag <= 1e-4, "%s rmse/diag %g", names[i], m.rmse_diag);
        CHECKF(m.max_diag < 2e-3, "%s max/diag %g", names[i], m.max_diag);
        pktlist_free(&pk);
        mw_encoder_paper_settings(&s);
        snprintf(what, sizeof(what), "%s paper keep 10%%", names[i]);
        roundtrip(&a, &s, &pk, out, what);
        pktlist_free(&pk);
        free(out);
        mw_anim_free(&a);
    }
}

static void test_bad_input(void)
{
    mw_encoder_settings s;
    mw_encoder_default_settings(&s);
    mw_encoder *enc = NULL;
    uint32_t tri[3] = {0, 1, 5};
    CHECK(mw_encoder_open(&enc, &s, 3, tri, 1) == MW_EINVAL && enc == NULL);
    s.rmse = -1;
    CHECK(mw_encoder_open(&enc, &s, 3, NULL, 0) == MW_EINVAL);
    mw_encoder_default_settings(&s);
    s.effort = MW_EFFORT_MAX + 1;
    CHECK(mw_encoder_open(&enc, &s, 3, NULL, 0) == MW_EINVAL);
    mw_encoder_default_settings(&s);
    s.total_frames = 3;
    tri[2] = 2;
    CHECK(mw_encoder_open(&enc, &s, 3, tri, 1) == MW_OK);
    float f[9] = {0, 0, 0, 1, 0, 0, 0, 1, 0};
    CHECK(mw_encoder_send_frame(enc, f) == MW_OK);
    f[4] = NAN;
    CHECK(mw_encoder_send_frame(enc, f) == MW_EINVAL);
    f[4] = INFINITY;
    CHECK(mw_encoder_send_frame(enc, f) == MW_EINVAL);
    f[4] = 0;
    CHECK(mw_encoder_send_frame(enc, f) == MW_OK);
    CHECK(mw_encoder_send_frame(enc, f) == MW_OK);
    /* total_frames said 3: a fourth frame is refused. */
    CHECK(mw_encoder_send_frame(enc, f) == MW_EINVAL);
    CHECK(mw_encoder_finish(enc) == MW_OK);
    CHECK(mw_encoder_send_frame(enc, f) == MW_ESTATE);
    mw_encoder_close(&enc);
    CHECK(enc == NULL);

    /* A source that stops before the frames its header announced: the END
     * packet has the real count and the decoder believes it. */
    mw_anim a;
    CHECK(make_cloth(&a, 30, 60) == 0);
    s.total_frames = 50;
    CHECK(mw_encoder_open(&enc, &s, a.num_vertices, a.triangles, a.num_triangles) == MW_OK);
    pktlist pk = {0};
    mw_packet p;
    for (uint32_t k = 0; k < a.num_frames; k++) {
        CHECK(mw_encoder_send_frame(enc, a.positions + (size_t)k * a.num_vertices * 3) == MW_OK);
        while (mw_encoder_get_packet(enc, &p) == MW_OK)
            pktlist_push(&pk, &p);
    }
    CHECK(mw_encoder_finish(enc) == MW_OK);
    while (mw_encoder_get_packet(enc, &p) == MW_OK)
        pktlist_push(&pk, &p);
    mw_encoder_close(&enc);
    float *out = malloc((size_t)a.num_vertices * 3 * 50 * sizeof(float));
    uint64_t nf = 0;
    CHECK(decode_packets(&pk, pk.n, MW_FRAME_BEST_EFFORT, out, 50, a.num_vertices, &nf) == 0);
    CHECKF(nf == 30, "stream stopped at 30 frames, decoder gave %llu", (unsigned long long)nf);
    mw_metrics m = compare_frames(&a, out);
    CHECK(m.rmse_diag <= 1e-4);
    free(out);
    pktlist_free(&pk);
    mw_anim_free(&a);
    mw_encoder_close(&enc);
    mw_encoder_close(NULL);
}

/* Tiny animations: one and two frames, a single vertex, no triangles. */
static void test_small(void)
{
    mw_encoder_settings s;
    mw_encoder_default_settings(&s);
    for (uint32_t frames = 1; frames <= 6; frames++) {
        mw_anim a;
        CHECK(mw_anim_alloc(&a, 1, frames, 0) == 0);
        for (uint32_t k = 0; k < frames; k++) {
            a.positions[3 * k] = (float)k * 0.5f;
            a.positions[3 * k + 1] = 1.0f - (float)(k * k) * 0.01f;
            a.positions[3 * k + 2] = 2.0f;
        }
        pktlist pk = {0};
        float out[18];
        char what[64];
        snprintf(what, sizeof(what), "1 vertex, %u frames", frames);
        mw_metrics m = roundtrip(&a, &s, &pk, out, what);
        CHECKF(m.rmse_diag <= 1e-4 || frames == 1, "%u frames: rmse/diag %g", frames, m.rmse_diag);
        pktlist_free(&pk);
        mw_anim_free(&a);
    }
}

/* Bytes a receiver needs before the first `frames` frames are complete. */
static size_t bytes_until(const pktlist *pk, uint64_t frames)
{
    size_t b = 0;
    for (size_t i = 0; i < pk->n; i++) {
        b += pk->size[i];
        if (pk->meta[i].frames_complete >= frames)
            return b;
    }
    return b;
}

/* The lowest rate, in bytes a second, at which the packets after the
 * header arrive in time to play every frame at 25 frames a second from 1 s
 * after the first of them (doc/bench.md's stall-free bandwidth; the
 * header, the same for the streams compared, not counted). */
static double stall_free_rate(const pktlist *pk)
{
    double worst = 0, bytes = 0;
    uint64_t done = 0;
    for (size_t i = 0; i < pk->n; i++) {
        if (pk->meta[i].type == MW_PACKET_HEADER)
            continue;
        bytes += (double)pk->size[i];
        if (pk->meta[i].frames_complete > done) {
            double r = bytes / (1.0 + (double)done / 25.0);
            worst = r > worst ? r : worst;
            done = pk->meta[i].frames_complete;
        }
    }
    return worst;
}

/* The number of wavelet levels: every depth decodes within the target and
 * says it in the header; a shallow transform completes early frames after
 * fewer bytes than the full one; and the setting is range-checked. */
static void test_levels(void)
{
    size_t n = (size_t)cloth.num_vertices * 3 * cloth.num_frames;
    float *out = malloc(n * sizeof(float));
    static const uint32_t depths[] = {1, 2, 4, MW_MAX_LEVELS};
    size_t early[4] = {0};
    for (int i = 0; i < 4; i++) {
        mw_encoder_settings s;
        mw_encoder_default_settings(&s);
        s.levels = depths[i];
        char what[64];
        snprintf(what, sizeof(what), "cloth default %u levels", depths[i]);
        pktlist pk = {0};
        mw_metrics m = roundtrip(&cloth, &s, &pk, out, what);
        CHECKF(m.rmse_diag <= 1e-4, "%u levels: rmse/diag %g", depths[i], m.rmse_diag);
        early[i] = bytes_until(&pk, 25);
        mw_decoder *dec;
        mw_stream_info info;
        CHECK(mw_decoder_open(&dec, NULL) == MW_OK);
        CHECK(mw_decoder_send_packet(dec, pk.data[0], pk.size[0]) == MW_OK);
        CHECK(mw_decoder_get_info(dec, &info) == MW_OK && info.levels == depths[i] &&
              info.format_version == MW_FORMAT_VERSION);
        mw_decoder_close(&dec);
        pktlist_free(&pk);
    }
    CHECKF(early[1] < early[3], "frame 25 needs %zu bytes with 2 levels, %zu with all", early[1],
           early[3]);
    mw_encoder_settings s;
    mw_encoder_default_settings(&s);
    CHECK(s.levels == 0); /* chosen per segment: test_levels_choice */
    mw_encoder_paper_settings(&s);
    CHECK(s.levels == MW_MAX_LEVELS);
    s.levels = MW_MAX_LEVELS + 1;
    mw_encoder *enc = NULL;
    CHECK(mw_encoder_open(&enc, &s, cloth.num_vertices, cloth.triangles, cloth.num_triangles) ==
          MW_EINVAL);
    free(out);
}

/* Steps along time. The cloth's motion is over within its first second:
 * by default the time order gives its busy start a coarser step than its
 * calm rest, within the same error target and in fewer bytes than one
 * step, fewer of them before frame 25 too. A chained packet's prediction
 * is in quantised units, so no packet whose step differs from the one
 * before it is chained. With uniform_steps every packet has one step. */
static void test_steps(void)
{
    size_t n = (size_t)cloth.num_vertices * 3 * cloth.num_frames;
    float *out = malloc(n * sizeof(float));
    size_t bytes[2], early[2];
    for (int uniform = 1; uniform >= 0; uniform--) {
        mw_encoder_settings s;
        mw_encoder_default_settings(&s);
        s.rmse = 5e-4;
        s.uniform_steps = (uint32_t)uniform;
        s.levels = MW_LEVELS_DEFAULT; /* one segment: steps within it (test_cuts cuts) */
        pktlist pk = {0};
        mw_metrics m = roundtrip(&cloth, &s, &pk, out,
                                 uniform ? "cloth rmse 5e-4, uniform steps" : "cloth rmse 5e-4");
        CHECKF(m.rmse_diag <= 5e-4, "uniform %d: rmse/diag %g", uniform, m.rmse_diag);
        bytes[uniform] = pktlist_bytes(&pk, 1);
        early[uniform] = bytes_until(&pk, 25);
        float first = 0, prev = 0, late = 0;
        int changes = 0;
        for (size_t i = 0; i < pk.n; i++) {
            if (pk.meta[i].type != MW_PACKET_NODES)
                continue;
            mw_packet_head h;
            CHECK(mw_packet_head_read(pk.data[i], pk.size[i], MW_FORMAT_VERSION, &h) == MW_OK);
            if (prev > 0 && h.step != prev) {
                changes++;
                CHECKF(!(h.flags & MW_NODES_CHAINED), "packet %zu chained across a step change", i);
            }
            if (first == 0)
                first = h.step;
            if (h.seg_start + h.first_off >= 200 && late == 0)
                late = h.step;
            prev = h.step;
        }
        if (uniform) {
            CHECKF(changes == 0, "uniform steps: %d changes", changes);
        } else {
            CHECKF(changes >= 1 && first > late, "%d changes; first step %g, at frame 200 %g",
                   changes, first, late);
        }
        pktlist_free(&pk);
    }
    CHECKF(bytes[0] < bytes[1] * 0.95, "steps along time: %zu bytes, one step: %zu", bytes[0],
           bytes[1]);
    CHECKF(early[0] < early[1], "frame 25 after %zu bytes, with one step %zu", early[0], early[1]);
    mw_encoder_settings s;
    mw_encoder_default_settings(&s);
    CHECK(s.uniform_steps == 0);
    s.uniform_steps = 2;
    mw_encoder *enc = NULL;
    CHECK(mw_encoder_open(&enc, &s, cloth.num_vertices, cloth.triangles, cloth.num_triangles) ==
          MW_EINVAL);
    free(out);
}

/* Keys in traversal order of frame f of a (the encoder's layout). */
static float *traversal_frame(const mw_anim *a, const mw_topology *t, uint32_t f)
{
    float *pos = malloc((size_t)t->nv * 3 * sizeof(*pos));
    for (uint32_t r = 0; pos && r < t->nv; r++)
        memcpy(pos + 3 * (size_t)r, a->positions + ((size_t)f * a->num_vertices + t->order[r]) * 3,
               3 * sizeof(*pos));
    return pos;
}

/* Node keys (one coefficient-coder node, from format version 3) against
 * version 1's grid coding: the same positions, fewer bytes on a draped
 * cloth; a node key is corrupt in a stream older than version 3; a grid too fine for the coefficient
 * coder falls back to the old coding; every truncation is corrupt. */
static void test_keys(void)
{
    mw_topology t = {0};
    mw_coeftables *tab = NULL;
    CHECK(mw_topology_build(&t, cloth.num_vertices, cloth.triangles, cloth.num_triangles) == MW_OK);
    CHECK(mw_coeftables_build(&tab, &t) == MW_OK);
    size_t n = (size_t)t.nv * 3;
    float *pos = traversal_frame(&cloth, &t, 60); /* draped: curved */
    float *dec_node = malloc(n * sizeof(float)), *dec_grid = malloc(n * sizeof(float));
    float *back = malloc(n * sizeof(float));
    CHECK(pos && dec_node && dec_grid && back);
    if (!pos || !dec_node || !dec_grid || !back || !tab)
        goto out;
    double step = 1e-4 * 0.5;
    mw_bytes node, grid;
    mw_bytes_init(&node);
    mw_bytes_init(&grid);
    CHECK(mw_key_write(&node, &t, tab, pos, step, dec_node) == MW_OK);
    CHECK(mw_key_write(&grid, &t, NULL, pos, step, dec_grid) == MW_OK);
    CHECK(node.size > 0 && node.buf[0] == 2 && grid.buf[0] == 1);
    CHECK(memcmp(dec_node, dec_grid, n * sizeof(float)) == 0);
    printf("key of the draped cloth (%u vertices): node %zu bytes, grid %zu bytes\n", t.nv,
           node.size, grid.size);
    CHECKF(node.size * 20 < grid.size * 19, "node key %zu bytes, grid key %zu", node.size, grid.size);
    {
        /* The flat disc it starts as, where parallelograms are exact. */
        float *flat = traversal_frame(&cloth, &t, 0);
        mw_bytes fn, fg;
        mw_bytes_init(&fn);
        mw_bytes_init(&fg);
        CHECK(flat && mw_key_write(&fn, &t, tab, flat, step, back) == MW_OK &&
              mw_key_write(&fg, &t, NULL, flat, step, back) == MW_OK);
        printf("key of the flat cloth: node %zu bytes, grid %zu bytes\n", fn.size, fg.size);
        CHECKF(fn.size * 5 < fg.size * 4, "node key %zu bytes, grid key %zu", fn.size, fg.size);
        mw_bytes_free(&fn);
        mw_bytes_free(&fg);
        free(flat);
    }
    for (int version = 1; version <= MW_FORMAT_VERSION; version++) {
        mw_reader r;
        mw_reader_init(&r, node.buf, node.size);
        int err = mw_key_read(&r, &t, tab, version, back);
        /* Version 3 codes a node's values otherwise (binary decisions, not
         * version 4's symbols): read as one, the key is noise or corrupt. */
        if (version == MW_FORMAT_VERSION)
            CHECK(err == MW_OK && memcmp(back, dec_node, n * sizeof(float)) == 0);
        else if (version < 3)
            CHECKF(err == MW_ECORRUPT, "version %d: %d", version, err);
        mw_reader_init(&r, grid.buf, grid.size);
        CHECK(mw_key_read(&r, &t, tab, version, back) == MW_OK &&
              memcmp(back, dec_grid, n * sizeof(float)) == 0);
    }
    /* Every shorter key is corrupt, never a crash (the reader's bounds). */
    size_t bad = 0;
    for (size_t len = 0; len < node.size; len++) {
        mw_reader r;
        mw_reader_init(&r, node.buf, len);
        bad += mw_key_read(&r, &t, tab, MW_FORMAT_VERSION, back) == MW_ECORRUPT;
    }
    CHECKF(bad == node.size, "%zu of %zu truncations corrupt", bad, node.size);
    /* A grid of more than 2^28 steps across: the old coding, still exact. */
    double extent = 0;
    for (int a = 0; a < 3; a++) {
        float lo = INFINITY, hi = -INFINITY;
        for (size_t i = a; i < n; i += 3) {
            lo = pos[i] < lo ? pos[i] : lo;
            hi = pos[i] > hi ? pos[i] : hi;
        }
        extent = hi - lo > extent ? hi - lo : extent;
    }
    double fine = extent / (double)(3u << 27); /* 1.5 x 2^28 steps on the widest axis */
    node.size = 0;
    CHECK(mw_key_write(&node, &t, tab, pos, fine, dec_node) == MW_OK && node.buf[0] == 1);
    mw_reader r;
    mw_reader_init(&r, node.buf, node.size);
    CHECK(mw_key_read(&r, &t, tab, MW_FORMAT_VERSION, back) == MW_OK &&
          memcmp(back, dec_node, n * sizeof(float)) == 0);
    mw_bytes_free(&node);
    mw_bytes_free(&grid);
out:
    free(pos);
    free(dec_node);
    free(dec_grid);
    free(back);
    mw_coeftables_free(&tab);
    mw_topology_free(&t);
}

/* The levels every NODES and KEY packet of pk names (format version 3),
 * or -1 if they differ within a segment or a head does not parse. */
static int stream_levels(const pktlist *pk, int *per_segment, int nseg)
{
    for (int i = 0; i < nseg; i++)
        per_segment[i] = 0;
    for (size_t i = 0; i < pk->n; i++) {
        if (pk->meta[i].type != MW_PACKET_NODES && pk->meta[i].type != MW_PACKET_KEY)
            continue;
        mw_packet_head h;
        if (mw_packet_head_read(pk->data[i], pk->size[i], MW_FORMAT_VERSION, &h) < 0 ||
            (int)h.segment >= nseg)
            return -1;
        if (per_segment[h.segment] && per_segment[h.segment] != h.levels)
            return -1;
        per_segment[h.segment] = h.levels;
    }
    return per_segment[0];
}

/* Levels chosen per segment: near the smallest of the fixed choices, deep
 * on the cloth (smooth over long spans) and shallow on cow (captured
 * motion, its detail short-lived; when ../shared/data is there), the same
 * in every packet of a segment; a packet naming more levels than the
 * header, or other levels than its segment's, is corrupt. */
static void test_levels_choice(void)
{
    const char *dir = check_data_dir();
    char pc2[1024], obj[1024];
    snprintf(pc2, sizeof(pc2), "%s/cow.pc2", dir ? dir : ".");
    snprintf(obj, sizeof(obj), "%s/cow.obj", dir ? dir : ".");
    mw_anim cow;
    mw_io_error ioe;
    int have_cow = dir && mw_anim_read(&cow, pc2, obj, NULL, &ioe) == MW_OK;
    if (!have_cow)
        printf("levels chosen: skipping cow: %s\n", dir ? ioe.message : "MESHWAVE_DATA not set");
    const mw_anim *inputs[2] = {&cloth, &cow};
    const char *names[2] = {"cloth", "cow"};
    int chosen[2] = {0, 0};
    for (int i = 0; i < 1 + have_cow; i++) {
        const mw_anim *a = inputs[i];
        size_t n = (size_t)a->num_vertices * 3 * a->num_frames;
        float *out = malloc(n * sizeof(float));
        mw_encoder_settings s;
        mw_encoder_default_settings(&s);
        s.rmse = 3e-4;
        size_t best = SIZE_MAX;
        char what[64];
        for (uint32_t l = 1; l <= MW_LEVELS_DEFAULT; l++) {
            pktlist pk = {0};
            s.levels = l;
            snprintf(what, sizeof(what), "%s, %u levels", names[i], l);
            roundtrip(a, &s, &pk, out, what);
            size_t b = pktlist_bytes(&pk, 1);
            best = b < best ? b : best;
            int seg[1];
            CHECKF(stream_levels(&pk, seg, 1) == (int)l, "%s", what);
            pktlist_free(&pk);
        }
        pktlist pk = {0};
        s.levels = 0;
        snprintf(what, sizeof(what), "%s, levels chosen", names[i]);
        mw_metrics m = roundtrip(a, &s, &pk, out, what);
        size_t b = pktlist_bytes(&pk, 1);
        CHECKF(m.rmse_diag <= 3e-4, "%s: rmse/diag %g", what, m.rmse_diag);
        CHECKF(b <= best * 1.03, "%s: %zu bytes, the best fixed choice %zu", what, b, best);
        /* The cloth is cut (test_cuts): its last segment, the calm rest,
         * is the long one whose depth shows. */
        int seg[4] = {0, 0, 0, 0};
        CHECKF(stream_levels(&pk, seg, 4) > 0, "%s: levels differ within a segment", what);
        for (int k = 0; k < 4; k++)
            if (seg[k])
                chosen[i] = seg[k];
        printf("%s: levels of segments 0-3: %d %d %d %d\n", what, seg[0], seg[1], seg[2], seg[3]);
        pktlist_free(&pk);
        free(out);
    }
    printf("levels chosen: cloth %d, cow %d\n", chosen[0], chosen[1]);
    CHECK(chosen[0] == 3);
    CHECK(!have_cow || (chosen[1] >= 1 && chosen[1] < chosen[0]));
    if (have_cow)
        mw_anim_free(&cow);

    /* Segments choose alone, and every packet of one names the same. */
    mw_encoder_settings s;
    mw_encoder_default_settings(&s);
    s.rmse = 3e-4;
    s.segment_frames = 100;
    pktlist pk = {0};
    CHECK(encode_anim(&s, &cloth, &pk) == 0);
    /* (the busy first 100 frames may be cut in two where they settle) */
    int seg[8], nseg = 0;
    CHECK(stream_levels(&pk, seg, 8) > 0);
    for (int i = 0; i < 8 && seg[i]; i++, nseg++)
        CHECK(seg[i] >= 1 && seg[i] <= MW_LEVELS_DEFAULT);
    CHECKF(nseg >= 4 && nseg <= 8, "%d segments", nseg);

    /* Corrupt levels: above the header's, or unlike the segment's. */
    size_t nodes = 0;
    while (nodes < pk.n && pk.meta[nodes].type != MW_PACKET_NODES)
        nodes++;
    size_t second = nodes + 1;
    while (second < pk.n && (pk.meta[second].type != MW_PACKET_NODES || pk.meta[second].segment != 0))
        second++;
    CHECK(second < pk.n);
    if (second < pk.n) {
        for (int variant = 0; variant < 2; variant++) {
            mw_decoder_settings ds;
            mw_decoder_default_settings(&ds);
            mw_decoder *dec = NULL;
            CHECK(mw_decoder_open(&dec, &ds) == MW_OK);
            CHECK(mw_decoder_send_packet(dec, pk.data[0], pk.size[0]) == MW_OK);
            CHECK(mw_decoder_send_packet(dec, pk.data[nodes], pk.size[nodes]) == MW_OK);
            mw_packet_head h;
            CHECK(mw_packet_head_read(pk.data[second], pk.size[second], MW_FORMAT_VERSION, &h) == 0);
            uint8_t *copy = malloc(pk.size[second]);
            memcpy(copy, pk.data[second], pk.size[second]);
            size_t at = (size_t)(h.body - pk.data[second]) - 1; /* D_k ends the head */
            CHECK(copy[at] == h.levels);
            copy[at] = variant ? MW_LEVELS_DEFAULT + 1 : (uint8_t)(h.levels % MW_LEVELS_DEFAULT + 1);
            CHECKF(mw_decoder_send_packet(dec, copy, pk.size[second]) == MW_ECORRUPT,
                   "levels %u in a segment of %u", copy[at], h.levels);
            free(copy);
            mw_decoder_close(&dec);
        }
    }
    pktlist_free(&pk);
}

/* The first frame of segment k in pk, or -1. */
static int64_t segment_start(const pktlist *pk, uint32_t k)
{
    for (size_t i = 0; i < pk->n; i++)
        if ((pk->meta[i].type == MW_PACKET_NODES || pk->meta[i].type == MW_PACKET_KEY) &&
            pk->meta[i].segment == k) {
            mw_packet_head h;
            if (mw_packet_head_read(pk->data[i], pk->size[i], MW_FORMAT_VERSION, &h) < 0)
                return -1;
            return (int64_t)h.seg_start;
        }
    return -1;
}

/* Segments of the encoder's choosing: the cloth, which settles, is cut
 * after its busy start into a smaller stream at the same overall error
 * whose first frames need fewer bytes; cow, whose motion goes on, is not
 * cut; a segment that does not start where the one before ends is
 * corrupt. */
static void test_cuts(void)
{
    size_t n = (size_t)cloth.num_vertices * 3 * cloth.num_frames;
    float *out = malloc(n * sizeof(float));
    mw_encoder_settings s;
    mw_encoder_default_settings(&s);
    s.rmse = 5.5e-4;
    pktlist cut = {0}, one = {0};
    mw_metrics m = roundtrip(&cloth, &s, &cut, out, "cloth rmse 5.5e-4, cut");
    CHECKF(m.rmse_diag <= 5.5e-4, "rmse/diag %g", m.rmse_diag);
    int64_t c = segment_start(&cut, 1);
    printf("the cloth is cut at frame %lld\n", (long long)c);
    CHECKF(c >= 16 && c <= 200 && segment_start(&cut, 2) < 0, "cut at %lld", (long long)c);
    s.levels = MW_LEVELS_DEFAULT; /* a number of levels: no choice, no cut */
    roundtrip(&cloth, &s, &one, out, "cloth rmse 5.5e-4, 3 levels");
    CHECK(segment_start(&one, 1) < 0);
    size_t bc = pktlist_bytes(&cut, 1), bo = pktlist_bytes(&one, 1);
    CHECKF(bc < bo * 0.95, "cut %zu bytes, whole %zu", bc, bo);
    /* Bytes until frame 11 is complete (where the whole stream's rate binds). */
    size_t early_cut = 0, early_one = 0;
    for (size_t i = 0; i < cut.n && cut.meta[i].frames_complete <= 11; i++)
        early_cut += cut.size[i];
    for (size_t i = 0; i < one.n && one.meta[i].frames_complete <= 11; i++)
        early_one += one.size[i];
    CHECKF(early_cut < early_one, "frame 11 after %zu bytes cut, %zu whole", early_cut, early_one);

    /* Segment 1 starting anywhere but where segment 0 ends is corrupt. */
    size_t key = 0;
    while (key < cut.n && cut.meta[key].type != MW_PACKET_KEY)
        key++;
    CHECK(key < cut.n);
    for (int variant = 0; variant < 3 && key < cut.n; variant++) {
        mw_packet_head h;
        CHECK(mw_packet_head_read(cut.data[key], cut.size[key], MW_FORMAT_VERSION, &h) == MW_OK);
        h.seg_start = variant == 0 ? h.seg_start + 1 : variant == 1 ? h.seg_start - 1 : 0;
        mw_bytes b;
        mw_bytes_init(&b);
        mw_packet_head_write(&b, &h);
        mw_bytes_put(&b, h.body, h.body_size);
        mw_decoder_settings ds;
        mw_decoder_default_settings(&ds);
        mw_decoder *dec = NULL;
        CHECK(mw_decoder_open(&dec, &ds) == MW_OK);
        for (size_t i = 0; i < key; i++)
            CHECK(mw_decoder_send_packet(dec, cut.data[i], cut.size[i]) == MW_OK);
        CHECKF(mw_decoder_send_packet(dec, b.buf, b.size) == MW_ECORRUPT, "segment 1 at %llu",
               (unsigned long long)h.seg_start);
        mw_decoder_close(&dec);
        mw_bytes_free(&b);
    }
    pktlist_free(&cut);
    pktlist_free(&one);

    /* Where the cut falls is chosen for streaming too: at a fine error as
     * at a coarse one, the stream plays from a 1 s buffer at a rate well
     * below the one-segment stream's (at rmse 1.5e-4 a cut at the first
     * calm frame, 16, would stream at 0.95 of it). */
    for (int i = 0; i < 2; i++) {
        mw_encoder_default_settings(&s);
        s.rmse = i ? 1.5e-4 : 5.5e-4;
        CHECK(encode_anim(&s, &cloth, &cut) == 0);
        s.levels = MW_LEVELS_DEFAULT;
        CHECK(encode_anim(&s, &cloth, &one) == 0);
        double rc = stall_free_rate(&cut), ro = stall_free_rate(&one);
        printf("cloth rmse %g: stall-free %.1f kbit/s cut at %lld, %.1f one segment\n", s.rmse,
               rc * 8e-3, (long long)segment_start(&cut, 1), ro * 8e-3);
        CHECKF(rc < 0.85 * ro, "rmse %g: stall-free %.0f B/s cut, %.0f whole", s.rmse, rc, ro);
        CHECK(pktlist_bytes(&cut, 1) < pktlist_bytes(&one, 1));
        pktlist_free(&cut);
        pktlist_free(&one);
    }
    free(out);

    const char *dir = check_data_dir();
    char pc2[1024], obj[1024];
    snprintf(pc2, sizeof(pc2), "%s/cow.pc2", dir ? dir : ".");
    snprintf(obj, sizeof(obj), "%s/cow.obj", dir ? dir : ".");
    mw_anim cow;
    if (dir && mw_anim_read(&cow, pc2, obj, NULL, NULL) == MW_OK) {
        mw_encoder_default_settings(&s);
        s.rmse = 3e-4;
        pktlist pk = {0};
        CHECK(encode_anim(&s, &cow, &pk) == 0);
        CHECK(segment_start(&pk, 0) == 0 && segment_start(&pk, 1) < 0);
        pktlist_free(&pk);
        mw_anim_free(&cow);
    }
}

int main(void)
{
    if (make_cloth(&cloth, 400, 0) < 0) {
        fprintf(stderr, "cannot make the cloth\n");
        return 1;
    }
    test_bad_input();
    test_small();
    test_default_cloth();
    test_paper_cloth();
    test_levels();
    test_steps();
    test_keys();
    test_levels_choice();
    test_cuts();
    test_real_data();
    mw_anim_free(&cloth);
    return check_done();
}
