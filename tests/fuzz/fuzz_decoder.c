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

/* The decoder sums a frame in blocks of this many vertices (MW_DSP_BLOCK in
 * lib/src/dsp/dsp.h), so a frame of 4 vertices costs as much as one of 256. */
#define SYNTH_BLOCK 256

/* Takes frames while the decoder has them and the budget lasts; a frame
 * costs its vertices rounded up to whole blocks. */
static void pull_frames(mw_decoder *dec, mw_frame_mode mode, float *frame, int64_t *budget)
{
    mw_stream_info info;
    uint64_t f;
    while (mw_decoder_get_info(dec, &info) == MW_OK && *budget > 0 &&
           mw_decoder_get_frame(dec, mode, frame, &f) == MW_OK)
        *budget -= ((int64_t)info.num_vertices + SYNTH_BLOCK - 1) / SYNTH_BLOCK * SYNTH_BLOCK;
}

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    mw_decoder_settings s;
    mw_decoder_default_settings(&s);
    /* Bounds on the work per input, as dav1d's fuzzers bound the frame
     * size: a small mesh, little coefficient memory, and a budget of
     * synthesised vertex positions (frames times whole blocks) below. The
     * triangle limit stays high: topology setup is a path of its own, and
     * at 2^17 triangles a step worse than n log n shows as a timeout. */
    s.max_vertices = 1u << 12;
    s.max_triangles = 1u << 17;
    s.max_memory = 8u << 20;
    mw_decoder *dec;
    if (mw_decoder_open(&dec, &s) < 0)
        return 0;
    float *frame = NULL;
    uint32_t frame_vertices = 0;
    /* Vertex positions the target may pull, counted in whole blocks: 150
     * frames of up to 256 vertices (all of every seed but v2-steps, whose
     * 400 frames of 19 vertices are the same path), 10 frames of 4096. */
    int64_t budget = 150 * SYNTH_BLOCK;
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
        mw_decoder_send_packet(dec, payload, n);
        /* A different header starts a new stream, which may have more
         * vertices: the frame buffer follows the stream's size. */
        mw_stream_info info;
        if (mw_decoder_get_info(dec, &info) == MW_OK && info.num_vertices > frame_vertices) {
            free(frame);
            frame = malloc((size_t)info.num_vertices * 3 * sizeof(float));
            frame_vertices = frame ? info.num_vertices : 0;
        }
        if (frame)
            pull_frames(dec, MW_FRAME_COMPLETE, frame, &budget);
    }
    mw_decoder_end(dec);
    if (frame)
        pull_frames(dec, MW_FRAME_BEST_EFFORT, frame, &budget);
    free(frame);
    mw_decoder_close(&dec);
    return 0;
}
