/*
 * The X-MESHWAVE RTP payload (doc/rtp.md §3): its 8-byte header, and the
 * reassembly of fragmented meshwave packets, bounded in memory.
 *
 * Plain C on GLib, without GStreamer, so that the depayloader and the fuzz
 * target (tests/fuzz/fuzz_rtpdepay.c) run the same code. Every payload is
 * untrusted: whatever bytes come, the reassembler holds at most max_bytes.
 */
#ifndef GST_RTP_MESHWAVE_PAYLOAD_H
#define GST_RTP_MESHWAVE_PAYLOAD_H

#include <glib.h>

G_BEGIN_DECLS

#define GST_RTP_MESHWAVE_PHDR_SIZE 8

/* The fragment bits: a whole packet, or its first, a middle or its last
 * piece. */
typedef enum
{
  GST_RTP_MESHWAVE_FRAG_NONE = 0,
  GST_RTP_MESHWAVE_FRAG_START = 1,
  GST_RTP_MESHWAVE_FRAG_CONT = 2,
  GST_RTP_MESHWAVE_FRAG_END = 3
} GstRtpMeshwaveFrag;

typedef struct
{
  guint32 ident;                /* low 24 bits of the header's CRC-32 */
  GstRtpMeshwaveFrag frag;
  guint type;                   /* meshwave packet type, 0..3 */
  guint32 offset;               /* byte offset of this piece in its packet */
} GstRtpMeshwavePhdr;

/* Writes the payload header into h (GST_RTP_MESHWAVE_PHDR_SIZE bytes). */
void gst_rtp_meshwave_phdr_write (guint8 * h, const GstRtpMeshwavePhdr * ph);

/* Reads the payload header from the first GST_RTP_MESHWAVE_PHDR_SIZE bytes
 * of h. */
void gst_rtp_meshwave_phdr_read (const guint8 * h, GstRtpMeshwavePhdr * ph);

/* The reassembly state of one sender. Fields are private. */
typedef struct
{
  gsize max_bytes;
  guint8 *data;                 /* the packet being rebuilt, g_malloc'd */
  gsize len, cap;
  gboolean in_packet;
  gboolean skipping;            /* dropping the rest of a broken packet */
  gboolean lost;                /* data lost since the last whole packet */
  guint32 ident;
  guint type;
} GstRtpMeshwaveReasm;

/* What one payload gave. */
typedef struct
{
  gboolean bad;                 /* malformed payload, dropped */
  guint8 *packet;               /* a whole packet (g_free it), or NULL */
  gsize size;
  guint32 ident;                /* with packet or header_gap: the header's
                                 * identifier */
  guint type;
  gboolean lost;                /* with packet: data was lost before it */
  guint incomplete;             /* packets dropped for a missing fragment */
  guint over_limit;             /* packets dropped for going over max_bytes */
  gboolean header_gap;          /* the broken packet was a header, of ident */
} GstRtpMeshwaveReasmResult;

/* Starts empty; at most max_bytes of packet are held at any time. */
void gst_rtp_meshwave_reasm_init (GstRtpMeshwaveReasm * r, gsize max_bytes);

/* Frees what is held and starts over, keeping the bound. */
void gst_rtp_meshwave_reasm_clear (GstRtpMeshwaveReasm * r);

/* A new bound, applied from the next fragment on. */
void gst_rtp_meshwave_reasm_set_max_bytes (GstRtpMeshwaveReasm * r,
    gsize max_bytes);

/* RTP packets were lost: the packet being rebuilt is dropped (added to
 * res->incomplete, which the caller zeroes) and the next whole packet is
 * marked lost. */
void gst_rtp_meshwave_reasm_lost (GstRtpMeshwaveReasm * r,
    GstRtpMeshwaveReasmResult * res);

/* Takes one RTP payload (len bytes at payload, any content); discont: RTP
 * packets were lost just before it. Fills *res (zeroed first); a whole
 * packet in res->packet belongs to the caller. */
void gst_rtp_meshwave_reasm_push (GstRtpMeshwaveReasm * r,
    const guint8 * payload, gsize len, gboolean discont,
    GstRtpMeshwaveReasmResult * res);

/* Bytes of memory the packet being rebuilt holds now. */
gsize gst_rtp_meshwave_reasm_held (const GstRtpMeshwaveReasm * r);

G_END_DECLS

#endif
