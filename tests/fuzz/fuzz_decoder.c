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

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    mw_decoder_settings s;
    mw_decoder_default_settings(&s);
    /* Small limits keep the fuzzer fast; they are the caller's to set. */
    s.max_vertices = 1u << 16;
    s.max_triangles = 1u << 17;
    s.max_memory = 64u << 20;
    mw_decoder *dec;
    if (mw_decoder_open(&dec, &s) < 0)
        return 0;
    float *frame = NULL;
    uint32_t frame_vertices = 0;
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
        if (frame) {
            uint64_t f;
            int guard = 0;
            while (guard++ < 1000 && mw_decoder_get_frame(dec, MW_FRAME_COMPLETE, frame, &f) == MW_OK)
                ;
        }
    }
    mw_decoder_end(dec);
    if (frame) {
        uint64_t f;
        int guard = 0;
        while (guard++ < 1000 && mw_decoder_get_frame(dec, MW_FRAME_BEST_EFFORT, frame, &f) == MW_OK)
            ;
    }
    free(frame);
    mw_decoder_close(&dec);
    return 0;
}
