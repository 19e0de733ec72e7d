/*
 * Progressive decoding: for every prefix of a time-ordered stream, the
 * complete frames equal the full decode bit for bit, the complete count
 * never decreases and agrees with what the encoder promised, and the
 * best-effort ("play") frames exist for every frame and converge to the
 * full decode. Also: memory is released as output moves on, reset and seek,
 * and the decoder's vectorised loops agree to the bit with the portable ones.
 */
#include <stdlib.h>
#include <math.h>
#include <stdio.h>

#include "check.h"
#include "codec_util.h"

static void check_prefixes(const mw_anim *a, const mw_encoder_settings *s, const char *what)
{
    pktlist pk = {0};
    CHECK(encode_anim(s, a, &pk) == 0);
    size_t nvals = (size_t)a->num_vertices * 3, n = nvals * a->num_frames;
    float *full = malloc(n * sizeof(float)), *part = malloc(n * sizeof(float));
    float *frame = malloc(nvals * sizeof(float));
    uint64_t nf;
    CHECK(decode_packets(&pk, pk.n, MW_FRAME_COMPLETE, full, a->num_frames, a->num_vertices, &nf) == 0);
    CHECK(nf == a->num_frames);

    /* One decoder fed packet by packet, output pulled as frames complete. */
    mw_decoder *dec;
    CHECK(mw_decoder_open(&dec, NULL) == MW_OK);
    uint64_t prev = 0, next = 0;
    int mismatch = 0, promise = 0;
    for (size_t i = 0; i < pk.n; i++) {
        CHECK(mw_decoder_send_packet(dec, pk.data[i], pk.size[i]) == MW_OK);
        uint64_t c = mw_decoder_frames_complete(dec);
        CHECKF(c >= prev, "%s: complete went from %llu to %llu", what,
               (unsigned long long)prev, (unsigned long long)c);
        if (c != pk.meta[i].frames_complete && pk.meta[i].type != MW_PACKET_HEADER)
            promise++;
        prev = c;
        uint64_t f;
        while (mw_decoder_get_frame(dec, MW_FRAME_COMPLETE, frame, &f) == MW_OK) {
            CHECK(f == next);
            CHECK(f < c);
            if (memcmp(frame, full + f * nvals, nvals * sizeof(float)) != 0)
                mismatch++;
            next = f + 1;
        }
    }
    CHECKF(promise == 0, "%s: %d packets where the decoder's count differs from the encoder's", what, promise);
    CHECKF(mismatch == 0, "%s: %d complete frames differ from the full decode", what, mismatch);
    CHECKF(next == a->num_frames, "%s: %llu frames out", what, (unsigned long long)next);
    CHECK(mw_decoder_get_frame(dec, MW_FRAME_COMPLETE, frame, NULL) == MW_EEOF);
    mw_decoder_close(&dec);

    /* Every prefix decoded alone: wait gives exactly the complete frames,
     * bit for bit; play gives every frame, and only finite values. */
    double prev_err = INFINITY;
    int bad_play = 0;
    for (size_t k = 1; k <= pk.n; k++) {
        CHECK(decode_packets(&pk, k, MW_FRAME_COMPLETE, part, a->num_frames, a->num_vertices, &nf) == 0);
        uint64_t expect = k >= 1 ? pk.meta[k - 1].frames_complete : 0;
        CHECKF(nf == expect, "%s: prefix %zu gave %llu complete frames, expected %llu", what, k,
               (unsigned long long)nf, (unsigned long long)expect);
        if (nf && memcmp(part, full, nf * nvals * sizeof(float)) != 0)
            mismatch++;
        if (k % 7 == 0 || k == pk.n) {
            CHECK(decode_packets(&pk, k, MW_FRAME_BEST_EFFORT, part, a->num_frames, a->num_vertices, &nf) == 0);
            CHECKF(nf == a->num_frames, "%s: play gave %llu frames at prefix %zu", what, (unsigned long long)nf, k);
            for (size_t i = 0; i < n; i++)
                if (!isfinite(part[i])) {
                    bad_play++;
                    break;
                }
            mw_metrics m = compare_frames(a, part);
            if (k == pk.n)
                CHECKF(m.rmse_diag <= prev_err * 1.0001, "%s: play error grew at the end", what);
            prev_err = m.rmse_diag;
        }
    }
    CHECK(mismatch == 0);
    CHECK(bad_play == 0);
    free(full);
    free(part);
    free(frame);
    pktlist_free(&pk);
}

static void check_reset_and_seek(const mw_anim *a)
{
    mw_encoder_settings s;
    mw_encoder_default_settings(&s);
    s.segment_frames = 50;
    pktlist pk = {0};
    CHECK(encode_anim(&s, a, &pk) == 0);
    size_t nvals = (size_t)a->num_vertices * 3;
    float *frame = malloc(nvals * sizeof(float)), *ref = malloc(nvals * a->num_frames * sizeof(float));
    uint64_t nf;
    CHECK(decode_packets(&pk, pk.n, MW_FRAME_COMPLETE, ref, a->num_frames, a->num_vertices, &nf) == 0);

    mw_decoder *dec;
    CHECK(mw_decoder_open(&dec, NULL) == MW_OK);
    CHECK(mw_decoder_get_frame(dec, MW_FRAME_BEST_EFFORT, frame, NULL) == MW_EAGAIN);
    CHECK(mw_decoder_send_packet(dec, pk.data[0], pk.size[0]) == MW_OK);
    mw_stream_info info;
    CHECK(mw_decoder_get_info(dec, &info) == MW_OK);
    CHECK(info.num_vertices == a->num_vertices && info.num_triangles == a->num_triangles);
    CHECK(info.total_frames == a->num_frames && info.segment_frames == 50);
    CHECK(memcmp(info.triangles, a->triangles, (size_t)a->num_triangles * 12) == 0);

    /* A flushing seek: reset, then packets from the key of segment 2. */
    mw_decoder_reset(dec);
    size_t key = 0;
    for (size_t i = 0; i < pk.n; i++)
        if (pk.meta[i].type == MW_PACKET_KEY && pk.meta[i].segment == 2)
            key = i;
    for (size_t i = key; i < pk.n; i++)
        CHECK(mw_decoder_send_packet(dec, pk.data[i], pk.size[i]) == MW_OK);
    uint64_t f = 0;
    CHECK(mw_decoder_get_frame(dec, MW_FRAME_COMPLETE, frame, &f) == MW_OK);
    CHECK(f == 100);
    CHECK(memcmp(frame, ref + 100 * nvals, nvals * sizeof(float)) == 0);
    /* Forward seek inside held data. */
    CHECK(mw_decoder_seek(dec, 112) == MW_OK);
    CHECK(mw_decoder_get_frame(dec, MW_FRAME_COMPLETE, frame, &f) == MW_OK);
    CHECK(f == 112 && memcmp(frame, ref + 112 * nvals, nvals * sizeof(float)) == 0);
    /* Back to released data is refused. */
    CHECK(mw_decoder_seek(dec, 101) == MW_EINVAL);
    mw_decoder_close(&dec);
    free(frame);
    free(ref);
    pktlist_free(&pk);
}

/* The decoder picks its loops at open from what the CPU has, less
 * cpu_flags_off. Every choice must give the same bits: the portable loops
 * alone, and each twin alone (on a machine without a twin this compares
 * the portable loops with themselves; tests/test_dsp says which ran), for
 * a stream of encoder settings s. The cloth at this size spans several
 * 256-vertex blocks and ends in a partial one. */
static void check_simd_twin(const mw_anim *a, const mw_encoder_settings *s)
{
    static const uint32_t offs[] = {MW_CPU_ALL, MW_CPU_ALL & ~MW_CPU_AVX2,
                                    MW_CPU_ALL & ~MW_CPU_AVX512};
    pktlist pk = {0};
    CHECK(encode_anim(s, a, &pk) == 0);
    size_t n = (size_t)a->num_vertices * 3 * a->num_frames;
    float *fast = malloc(n * sizeof(float)), *other = malloc(n * sizeof(float));
    uint64_t nf_fast = 0, nf_other = 0;
    CHECK(decode_packets(&pk, pk.n, MW_FRAME_COMPLETE, fast, a->num_frames, a->num_vertices,
                         &nf_fast) == 0);
    CHECK(nf_fast == a->num_frames);
    for (size_t i = 0; i < sizeof(offs) / sizeof(offs[0]); i++) {
        mw_decoder_settings ds;
        mw_decoder_default_settings(&ds);
        ds.cpu_flags_off = offs[i];
        memset(other, 0, n * sizeof(float));
        CHECK(decode_packets_with(&ds, &pk, pk.n, MW_FRAME_COMPLETE, other, a->num_frames,
                                  a->num_vertices, &nf_other) == 0);
        CHECK(nf_other == a->num_frames);
        CHECKF(memcmp(fast, other, n * sizeof(float)) == 0,
               "the decode with cpu_flags_off 0x%08x differs from the default one",
               (unsigned)offs[i]);
    }
    free(fast);
    free(other);
    pktlist_free(&pk);
}

/* A packet's flags byte (format version 2), found by walking its head. */
static uint8_t *nodes_flags(uint8_t *p, size_t size)
{
    size_t at = 1;
    for (int f = 0; f < 9; f++) { /* segment .. vertex count: nine varints */
        while (at < size && (p[at] & 0x80))
            at++;
        at++;
    }
    at += 4; /* the step */
    return at < size ? p + at : NULL;
}

/* Decodes every packet but `lost`, playing on (best effort), into out and
 * measures it against the original. */
static mw_metrics decode_without(const pktlist *pk, size_t lost, const mw_anim *a, float *out)
{
    pktlist drop = {0};
    for (size_t i = 0; i < pk->n; i++)
        if (i != lost)
            pktlist_push(&drop, &pk->meta[i]);
    uint64_t nf = 0;
    CHECK(decode_packets(&drop, drop.n, MW_FRAME_BEST_EFFORT, out, a->num_frames, a->num_vertices,
                         &nf) == 0);
    CHECK(nf == a->num_frames);
    pktlist_free(&drop);
    return compare_frames(a, out);
}

/* Chained packets (each one's scaling nodes predicted from the last one
 * before it): in any arrival order the decoder waits for references and
 * gives the same frames bit for bit; a lost one costs only approximate
 * frames, to the end of its segment; a flag that cannot hold is corrupt. */
static void check_chains(const mw_anim *a)
{
    mw_encoder_settings s;
    mw_encoder_default_settings(&s);
    s.packet_bytes = 300;
    s.segment_frames = 40;
    pktlist pk = {0};
    CHECK(encode_anim(&s, a, &pk) == 0);
    size_t nvals = (size_t)a->num_vertices * 3, n = nvals * a->num_frames;
    float *ref = malloc(n * sizeof(float)), *out = malloc(n * sizeof(float));
    uint64_t nf;
    CHECK(decode_packets(&pk, pk.n, MW_FRAME_COMPLETE, ref, a->num_frames, a->num_vertices, &nf) == 0);
    CHECK(nf == a->num_frames);
    size_t chained = 0, first_nodes = pk.n;
    for (size_t i = 0; i < pk.n; i++)
        if (pk.meta[i].type == MW_PACKET_NODES) {
            uint8_t *f = nodes_flags(pk.data[i], pk.size[i]);
            chained += f && (*f & 1);
            if (first_nodes == pk.n)
                first_nodes = i;
        }
    CHECKF(chained >= 4, "only %zu chained packets", chained);

    /* Each run of 6 packets after the header reversed: every chained one
     * but the run's first arrives before its reference. */
    pktlist rev = {0};
    pktlist_push(&rev, &pk.meta[0]);
    for (size_t i = 1; i < pk.n; i += 6) {
        size_t e = i + 6 < pk.n ? i + 6 : pk.n;
        for (size_t j = e; j-- > i;)
            pktlist_push(&rev, &pk.meta[j]);
    }
    memset(out, 0, n * sizeof(float));
    CHECK(decode_packets(&rev, rev.n, MW_FRAME_COMPLETE, out, a->num_frames, a->num_vertices, &nf) == 0);
    CHECK(nf == a->num_frames);
    CHECKF(memcmp(out, ref, n * sizeof(float)) == 0, "reordered chained packets decode differently");
    pktlist_free(&rev);

    /* A lost packet with scaling nodes, each of segment 0's in turn: every
     * frame still comes (best effort), finite and near; the segments after
     * its own are exact. The worst is early in the drape, where the only
     * earlier reference is the one at frame 0 (measured at 3 levels: worst
     * 0.057, mean 0.026 of the diagonal over the clip; a broken stand-in
     * gives several times that). */
    size_t later = (size_t)s.segment_frames * nvals, tried = 0;
    double worst = 0, sum = 0;
    int finite = 1, exact_after = 1;
    for (size_t lost = first_nodes; lost < pk.n && pk.meta[lost].segment == 0; lost++) {
        uint8_t *lf = nodes_flags(pk.data[lost], pk.size[lost]);
        if (!lf || !(*lf & 1))
            continue;
        mw_metrics m = decode_without(&pk, lost, a, out);
        for (size_t i = 0; i < n; i++)
            finite &= isfinite(out[i]) != 0;
        worst = m.rmse_diag > worst ? m.rmse_diag : worst;
        sum += m.rmse_diag;
        tried++;
        exact_after &= memcmp(out + later, ref + later, (n - later) * sizeof(float)) == 0;
    }
    CHECKF(tried >= 3, "segment 0 has %zu chained packets", tried);
    CHECK(finite);
    CHECKF(exact_after, "a loss in segment 0 changed later segments");
    CHECKF(worst < 0.1 && sum / (double)(tried ? tried : 1) < 0.04,
           "one lost chained packet: rmse/diag worst %g, mean %g over %zu", worst,
           sum / (double)(tried ? tried : 1), tried);
    printf("one lost chained packet of segment 0 (%zu tried): rmse/diag worst %.3g, mean %.3g\n",
           tried, worst, sum / (double)(tried ? tried : 1));

    /* The first NODES packet of a segment has no reference: chained, it is
     * corrupt, and so is a flag bit the format does not define. */
    uint8_t *f = nodes_flags(pk.data[first_nodes], pk.size[first_nodes]);
    CHECKF(f && *f == 0, "the first NODES packet is chained or has no flags byte");
    mw_decoder *dec;
    CHECK(mw_decoder_open(&dec, NULL) == MW_OK);
    CHECK(mw_decoder_send_packet(dec, pk.data[0], pk.size[0]) == MW_OK);
    if (f) {
        uint8_t keep = *f;
        *f = 1;
        CHECK(mw_decoder_send_packet(dec, pk.data[first_nodes], pk.size[first_nodes]) == MW_ECORRUPT);
        *f = 4;
        CHECK(mw_decoder_send_packet(dec, pk.data[first_nodes], pk.size[first_nodes]) == MW_ECORRUPT);
        *f = keep;
        CHECK(mw_decoder_send_packet(dec, pk.data[first_nodes], pk.size[first_nodes]) == MW_OK);
    }
    mw_decoder_close(&dec);
    free(ref);
    free(out);
    pktlist_free(&pk);
}

/* A chain restarts where the step changes along time (the cloth's busy
 * start is coarser than its rest): losing the packets around the change,
 * one at a time, the chained packets after it get a stand-in from before
 * the change, whose integers are in the other step; rescaled by the two
 * packets' steps, the error stays near that of any lost reference
 * (measured: worst rmse/diag 0.015 of the diagonal; without the rescale
 * 0.107). */
static void check_step_change(const mw_anim *a)
{
    mw_encoder_settings s;
    mw_encoder_default_settings(&s);
    s.packet_bytes = 300;
    s.rmse = 5e-4;
    pktlist pk = {0};
    CHECK(encode_anim(&s, a, &pk) == 0);
    size_t n = (size_t)a->num_vertices * 3 * a->num_frames;
    float *out = malloc(n * sizeof(float));
    size_t change = 0;
    float prev = 0;
    for (size_t i = 0; i < pk.n && !change; i++) {
        if (pk.meta[i].type != MW_PACKET_NODES)
            continue;
        const uint8_t *f = nodes_flags(pk.data[i], pk.size[i]);
        float step = 0;
        CHECK(f != NULL);
        if (f)
            memcpy(&step, f - 4, sizeof(step)); /* the step is just before the flags */
        if (prev > 0 && step != prev)
            change = i;
        prev = step;
    }
    CHECKF(change > 0, "no step change in the cloth at rmse 5e-4");
    double worst = 0;
    size_t tried = 0;
    for (size_t lost = change; change && lost < pk.n && lost < change + 6; lost++) {
        if (pk.meta[lost].type != MW_PACKET_NODES)
            continue;
        mw_metrics m = decode_without(&pk, lost, a, out);
        worst = m.rmse_diag > worst || !isfinite(m.rmse_diag) ? m.rmse_diag : worst;
        tried++;
    }
    CHECKF(tried >= 3 && worst < 0.02, "a packet lost at the step change: worst rmse/diag %g over %zu",
           worst, tried);
    printf("one lost packet at the step change (%zu tried): rmse/diag worst %.3g\n", tried, worst);
    free(out);
    pktlist_free(&pk);
}

int main(void)
{
    mw_anim a;
    if (make_cloth(&a, 120, 200) < 0)
        return 1;
    mw_encoder_settings s;
    mw_encoder_default_settings(&s);
    s.packet_bytes = 300; /* many packets, so prefixes are many */
    check_prefixes(&a, &s, "time order");
    s.segment_frames = 40;
    check_prefixes(&a, &s, "time order, segments");
    s.segment_frames = 0;
    s.order = MW_ORDER_PROGRESSIVE;
    check_prefixes(&a, &s, "progressive order");
    mw_encoder_paper_settings(&s);
    s.packet_bytes = 300;
    check_prefixes(&a, &s, "paper profile (velocity)");
    check_reset_and_seek(&a);
    check_chains(&a);
    mw_anim_free(&a);
    if (make_cloth(&a, 400, 0) < 0) /* the whole drape: it settles */
        return 1;
    check_step_change(&a);
    mw_anim_free(&a);
    if (make_cloth(&a, 60, 700) < 0)
        return 1;
    CHECKF(a.num_vertices > 512 && a.num_vertices % 256 != 0, "cloth of %u vertices",
           a.num_vertices);
    mw_encoder_default_settings(&s);
    s.rmse = 2e-5; /* many nonzero blocks */
    check_simd_twin(&a, &s);
    mw_encoder_paper_settings(&s); /* the running sums of a pre-filter too */
    s.prefilter = MW_PREFILTER_ACCELERATION;
    check_simd_twin(&a, &s);
    mw_anim_free(&a);
    return check_done();
}
