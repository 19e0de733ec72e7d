/*
 * Packet syntax: the fields that open every packet, so that each one can be
 * placed on its own (segment, frames it touches, nodes and vertices it
 * holds) without decoding the coefficients. doc/format.md specifies them.
 */
#include <math.h>
#include <string.h>

#include "common/bitio.h"
#include "common/format.h"
#include "common/packet.h"

void mw_header_write(mw_bytes *w, const mw_header *h)
{
    mw_bytes_u8(w, MW_PACKET_HEADER);
    mw_bytes_put(w, MW_MAGIC, MW_MAGIC_LEN);
    mw_bytes_u8(w, MW_FORMAT_VERSION);
    mw_bytes_u8(w, (uint8_t)h->profile);
    mw_bytes_u8(w, (uint8_t)h->prefilter);
    mw_bytes_u8(w, (uint8_t)h->order);
    mw_bytes_u8(w, (uint8_t)h->levels);
    mw_bytes_varint(w, h->nv);
    mw_bytes_varint(w, h->nt);
    mw_bytes_varint(w, h->total_frames);
    mw_bytes_varint(w, h->segment_frames);
    mw_bytes_varint(w, h->fps_num);
    mw_bytes_varint(w, h->fps_den);
    mw_bytes_varint(w, h->topology_size);
    mw_bytes_put(w, h->topology, h->topology_size);
    mw_bytes_varint(w, h->key_size);
    mw_bytes_put(w, h->key, h->key_size);
}

int mw_header_read(const uint8_t *data, size_t size, mw_header *h)
{
    mw_reader r;
    memset(h, 0, sizeof(*h));
    mw_reader_init(&r, data, size);
    if (mw_read_u8(&r) != MW_PACKET_HEADER)
        return MW_ECORRUPT;
    const uint8_t *magic = mw_read_bytes(&r, MW_MAGIC_LEN);
    if (!magic || memcmp(magic, MW_MAGIC, MW_MAGIC_LEN) != 0)
        return MW_ECORRUPT;
    h->version = mw_read_u8(&r);
    if (r.error)
        return MW_ECORRUPT;
    if (h->version < MW_FORMAT_VERSION_OLDEST || h->version > MW_FORMAT_VERSION)
        return MW_EVERSION;
    unsigned profile = mw_read_u8(&r), pf = mw_read_u8(&r), order = mw_read_u8(&r);
    /* Version 1 always analysed down to level 0. */
    unsigned levels = h->version >= 2 ? mw_read_u8(&r) : MW_MAX_LEVELS;
    uint64_t nv = mw_read_varint(&r), nt = mw_read_varint(&r);
    uint64_t total = mw_read_varint(&r), seg = mw_read_varint(&r);
    uint64_t fn = mw_read_varint(&r), fd = mw_read_varint(&r);
    uint64_t tsize = mw_read_varint(&r);
    if (r.error || profile > MW_PROFILE_PAPER || pf > MW_PREFILTER_ACCELERATION ||
        order > MW_ORDER_PROGRESSIVE || levels < 1 || levels > MW_MAX_LEVELS ||
        nv == 0 || nv > UINT32_MAX || nt > UINT32_MAX ||
        total > MW_MAX_TOTAL_FRAMES || seg > MW_MAX_SEGMENT_FRAMES ||
        fn == 0 || fd == 0 || fn > UINT32_MAX || fd > UINT32_MAX || tsize > mw_reader_left(&r))
        return MW_ECORRUPT;
    h->profile = (mw_profile)profile;
    h->prefilter = (mw_prefilter)pf;
    h->order = (mw_order)order;
    h->levels = levels;
    h->nv = (uint32_t)nv;
    h->nt = (uint32_t)nt;
    h->total_frames = total;
    h->segment_frames = (uint32_t)seg;
    h->fps_num = (uint32_t)fn;
    h->fps_den = (uint32_t)fd;
    h->topology_size = (size_t)tsize;
    h->topology = mw_read_bytes(&r, h->topology_size);
    uint64_t ksize = mw_read_varint(&r);
    if (r.error || ksize > mw_reader_left(&r))
        return MW_ECORRUPT;
    h->key_size = (size_t)ksize;
    h->key = mw_read_bytes(&r, h->key_size);
    return r.error ? MW_ECORRUPT : MW_OK;
}

void mw_packet_head_write(mw_bytes *w, const mw_packet_head *p)
{
    mw_bytes_u8(w, (uint8_t)p->type);
    mw_bytes_varint(w, p->segment);
    mw_bytes_varint(w, p->seg_start);
    mw_bytes_varint(w, p->seg_frames);
    if (p->type == MW_PACKET_NODES) {
        mw_bytes_varint(w, p->first_off);
        mw_bytes_varint(w, p->last_off);
        mw_bytes_varint(w, p->node_first);
        mw_bytes_varint(w, p->node_count);
        mw_bytes_varint(w, p->vtx_first);
        mw_bytes_varint(w, p->vtx_count);
        mw_bytes_f32le(w, p->step);
        mw_bytes_u8(w, p->flags); /* written as version 2 */
    }
    mw_bytes_u8(w, p->levels); /* written as version 3 */
}

int mw_packet_head_read(const uint8_t *data, size_t size, int version, mw_packet_head *p)
{
    mw_reader r;
    memset(p, 0, sizeof(*p));
    mw_reader_init(&r, data, size);
    unsigned type = mw_read_u8(&r);
    if (r.error || (type != MW_PACKET_KEY && type != MW_PACKET_NODES))
        return MW_ECORRUPT;
    p->type = (mw_packet_type)type;
    uint64_t seg = mw_read_varint(&r), start = mw_read_varint(&r), n = mw_read_varint(&r);
    if (r.error || seg > UINT32_MAX || start > MW_MAX_TOTAL_FRAMES || n < 1 ||
        n > MW_MAX_SEGMENT_FRAMES)
        return MW_ECORRUPT;
    p->segment = (uint32_t)seg;
    p->seg_start = start;
    p->seg_frames = (uint32_t)n;
    if (p->type == MW_PACKET_NODES) {
        uint64_t f = mw_read_varint(&r), l = mw_read_varint(&r);
        uint64_t nf = mw_read_varint(&r), nc = mw_read_varint(&r);
        uint64_t vf = mw_read_varint(&r), vc = mw_read_varint(&r);
        p->step = mw_read_f32le(&r);
        if (r.error || f > l || l >= n || nc == 0 || nf > UINT32_MAX || nc > UINT32_MAX ||
            vc == 0 || vf > UINT32_MAX || vc > UINT32_MAX || !(p->step > 0) || !isfinite(p->step))
            return MW_ECORRUPT;
        p->first_off = (uint32_t)f;
        p->last_off = (uint32_t)l;
        p->node_first = (uint32_t)nf;
        p->node_count = (uint32_t)nc;
        p->vtx_first = (uint32_t)vf;
        p->vtx_count = (uint32_t)vc;
        if (version >= 2) {
            unsigned flags = mw_read_u8(&r);
            if (r.error || (flags & ~(unsigned)MW_NODES_CHAINED))
                return MW_ECORRUPT;
            p->flags = (uint8_t)flags;
        }
    }
    if (version >= 3) {
        unsigned levels = mw_read_u8(&r);
        if (r.error || levels < 1 || levels > MW_MAX_LEVELS)
            return MW_ECORRUPT;
        p->levels = (uint8_t)levels;
    }
    p->body = r.p;
    p->body_size = mw_reader_left(&r);
    return MW_OK;
}

void mw_end_write(mw_bytes *w, uint64_t total_frames)
{
    mw_bytes_u8(w, MW_PACKET_END);
    mw_bytes_varint(w, total_frames);
}

int mw_end_read(const uint8_t *data, size_t size, uint64_t *total_frames)
{
    mw_reader r;
    mw_reader_init(&r, data, size);
    if (mw_read_u8(&r) != MW_PACKET_END)
        return MW_ECORRUPT;
    *total_frames = mw_read_varint(&r);
    return r.error || *total_frames > MW_MAX_TOTAL_FRAMES ? MW_ECORRUPT : MW_OK;
}

int mw_packet_probe(const uint8_t *data, size_t size, mw_packet_info *info)
{
    memset(info, 0, sizeof(*info));
    if (!data || size == 0)
        return MW_ECORRUPT;
    switch (data[0]) {
    case MW_PACKET_HEADER: {
        mw_header h;
        int err = mw_header_read(data, size, &h);
        if (err < 0)
            return err;
        info->type = MW_PACKET_HEADER;
        info->last_frame = h.total_frames ? h.total_frames - 1 : 0;
        info->sync = 1;
        return MW_OK;
    }
    case MW_PACKET_END: {
        uint64_t total;
        if (mw_end_read(data, size, &total) < 0)
            return MW_ECORRUPT;
        info->type = MW_PACKET_END;
        /* It closes the stream: it "touches" the last frame. */
        info->first_frame = info->last_frame = total ? total - 1 : 0;
        return MW_OK;
    }
    default: {
        /* The fields placing a packet are the same in every version; what
         * follows them is not looked at. */
        mw_packet_head p;
        if (mw_packet_head_read(data, size, 0, &p) < 0)
            return MW_ECORRUPT;
        info->type = p.type;
        info->segment = p.segment;
        info->segment_start = p.seg_start;
        info->segment_frames = p.seg_frames;
        if (p.type == MW_PACKET_KEY) {
            info->first_frame = p.seg_start;
            info->last_frame = p.seg_start + p.seg_frames - 1;
            info->sync = 1;
        } else {
            info->first_frame = p.seg_start + p.first_off;
            info->last_frame = p.seg_start + p.last_off;
        }
        return MW_OK;
    }
    }
}
