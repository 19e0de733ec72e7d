/*
 * Fuzz target for rtpmeshwavedepay's payload parser and reassembly
 * (plugin/gstrtpmeshwavepayload.c), without GStreamer. The input is a
 * sequence of RTP payloads as one sender would send them:
 *
 *   byte 0                 the bound: max_bytes = 1 KiB << (byte & 7)
 *   then per payload:      flags (bit 0: packets were lost before it),
 *                          length (u16 big-endian), that many bytes
 *                          (fewer at the end of the input)
 *
 * It fails (abort) when the reassembler holds more than its bound or hands
 * out a packet over it. Every whole packet goes to mw_packet_probe.
 * tests/fuzz/make_rtpdepay_corpus.py writes the seeds.
 */
#include <stdint.h>
#include <stdlib.h>
#include <string.h>

#include "meshwave/meshwave.h"
#include "gstrtpmeshwavepayload.h"

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size);

static void check(const GstRtpMeshwaveReasm *r, const GstRtpMeshwaveReasmResult *res,
                  size_t max_bytes)
{
    if (gst_rtp_meshwave_reasm_held(r) > max_bytes)
        abort();
    if (res->packet == NULL)
        return;
    if (res->size == 0 || res->size > max_bytes || res->size > MW_RECORD_MAX_PAYLOAD)
        abort();
    /* What the element does first with a whole packet. */
    mw_packet_info info;
    (void)mw_packet_probe(res->packet, res->size, &info);
}

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    if (size < 1)
        return 0;
    size_t max_bytes = (size_t)1024 << (data[0] & 7);
    GstRtpMeshwaveReasm r;
    GstRtpMeshwaveReasmResult res = { 0 };
    gst_rtp_meshwave_reasm_init(&r, max_bytes);
    size_t pos = 1;
    while (pos + 3 <= size) {
        int discont = data[pos] & 1;
        size_t len = (size_t)data[pos + 1] << 8 | data[pos + 2];
        pos += 3;
        if (len > size - pos)
            len = size - pos;
        gst_rtp_meshwave_reasm_push(&r, data + pos, len, discont, &res);
        pos += len;
        check(&r, &res, max_bytes);
        g_free(res.packet);
    }
    memset(&res, 0, sizeof(res));
    gst_rtp_meshwave_reasm_lost(&r, &res);
    check(&r, &res, max_bytes);
    gst_rtp_meshwave_reasm_clear(&r);
    return 0;
}
