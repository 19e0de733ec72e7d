/*
 * Fuzz target for the decoder: the input is a .mwv file image. It is split
 * into records, every packet goes to the decoder, and frames are pulled in
 * both modes. Built with libFuzzer when -Dfuzzing=true (clang), and always
 * as part of the replay driver (replay.c), which runs the stored corpus and
 * every past crash as a test.
 */
#include <stdint.h>
#include <stdlib.h>

#include "meshwave/meshwave.h"

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size);

/* Bounds on the work per input, as dav1d's fuzzers bound the frame size.
 * A stream may have at most MAX_VERTICES vertices, so that a frame is one
 * of the decoder's 256-vertex synthesis blocks (MW_DSP_BLOCK in
 * lib/src/dsp/dsp.h) and a node's values a few kB; every seed has at
 * most 100. Packets of a segment longer than MAX_SEGMENT frames are not
 * sent, as dav1d's fuzzers go on past frames over their size limit: the
 * rest of the input still decodes, and the layout of the longest segments
 * is tests/test_layout.c's. At most FRAME_BUDGET frames are pulled (all of
 * every seed's but v2-steps', whose 400 frames are the same path). */
#define MAX_VERTICES 256
#define MAX_SEGMENT 1024
#define FRAME_BUDGET 150

/* Takes frames while the decoder has them and the budget lasts. */
static void pull_frames(mw_decoder *dec, mw_frame_mode mode, float *frame, int *budget)
{
    uint64_t f;
    while (*budget > 0 && mw_decoder_get_frame(dec, mode, frame, &f) == MW_OK)
        --*budget;
}

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    mw_decoder_settings s;
    mw_decoder_default_settings(&s);
    /* The triangle limit stays high: topology setup is a path of its own,
     * and at 2^17 triangles a step worse than n log n shows as a timeout. */
    s.max_vertices = MAX_VERTICES;
    s.max_triangles = 1u << 17;
    s.max_memory = 8u << 20;
    mw_decoder *dec;
    if (mw_decoder_open(&dec, &s) < 0)
        return 0;
    float *frame = malloc((size_t)MAX_VERTICES * 3 * sizeof(float));
    if (!frame) {
        mw_decoder_close(&dec);
        return 0;
    }
    int budget = FRAME_BUDGET;
    size_t pos = 0;
    while (pos < size) {
        const uint8_t *payload;
        size_t n, used;
        int r = mw_record_parse(data + pos, size - pos, &payload, &n, &used);
        if (r == MW_EAGAIN)
            break;
        if (r < 0 && size - pos >= MW_RECORD_OVERHEAD && data[pos] == 'M' && data[pos + 1] == 'W') {
            /* A record whose CRC does not match: its packet goes to the
             * decoder anyway, so that mutations reach the packet parsers
             * rather than stopping at the file's checksum. */
            uint32_t len = (uint32_t)data[pos + 2] | (uint32_t)data[pos + 3] << 8 |
                           (uint32_t)data[pos + 4] << 16 | (uint32_t)data[pos + 5] << 24;
            if (len >= 1 && len <= size - pos - MW_RECORD_OVERHEAD) {
                payload = data + pos + 6;
                n = len;
                used = (size_t)len + MW_RECORD_OVERHEAD;
                r = MW_OK;
            }
        }
        if (r < 0) {
            pos++;
            continue;
        }
        pos += used;
        mw_packet_info pi;
        if (mw_packet_probe(payload, n, &pi) == MW_OK && pi.segment_frames > MAX_SEGMENT)
            continue;
        mw_decoder_send_packet(dec, payload, n);
        pull_frames(dec, MW_FRAME_COMPLETE, frame, &budget);
    }
    mw_decoder_end(dec);
    pull_frames(dec, MW_FRAME_BEST_EFFORT, frame, &budget);
    free(frame);
    mw_decoder_close(&dec);
    return 0;
}
