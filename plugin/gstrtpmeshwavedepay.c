/**
 * SECTION:element-rtpmeshwavedepay
 * @title: rtpmeshwavedepay
 * @see_also: rtpmeshwavepay, meshwavedec, rtpbin
 *
 * rtpmeshwavedepay takes RTP packets of the X-MESHWAVE payload format
 * (doc/rtp.md) and pushes the meshwave packets they carry, one a buffer
 * (`model/x-meshwave, stream-format=packet`), ready for meshwavedec.
 * Fragmented packets are put back together; when a fragment is missing,
 * that one meshwave packet is dropped and the next buffer is flagged
 * DISCONT, as after any gap in the sequence numbers, so that the decoder
 * does not wait for it. Packet loss reported by a jitterbuffer (`do-lost`)
 * becomes a GAP event.
 *
 * Nothing is pushed before a stream header: from the caps (`config`, e.g.
 * an SDP fmtp) or in-band. The caps (vertex and triangle counts, frame
 * rate) come from that header. Every RTP packet names its header by a
 * 24-bit identifier. When packets arrive for a header the depayloader does
 * not hold (a receiver that joined late, a header that was lost, a new
 * stream), they wait for it (up to 1024 packets, the oldest go first)
 * and, with #GstRtpMeshwaveDepay:request-header, an upstream
 * force-key-unit event asks for the header, at most once every
 * #GstRtpMeshwaveDepay:request-interval. When it comes, it goes out first,
 * then the packets that waited for it. rtpmeshwavepay answers it by
 * sending the header again; through rtpbin, with `rtcp-fb-nack-pli` in the
 * caps, the request crosses the network as an RTCP PLI.
 *
 * What one sender can make the element hold, the packet being rebuilt
 * from fragments and the packets waiting for their header together, is
 * bounded by #GstRtpMeshwaveDepay:max-reassembly-bytes (4 MiB by default):
 * over it the oldest waiting packets go first, then the packet being
 * rebuilt. The memory is given back as soon as a packet is complete or
 * dropped.
 *
 * ## Example launch line
 * |[
 * gst-launch-1.0 udpsrc port=5000 caps="application/x-rtp, media=application, \
 *     clock-rate=90000, encoding-name=X-MESHWAVE, payload=96" ! \
 *     rtpjitterbuffer ! rtpmeshwavedepay ! meshwavedec ! meshrender ! \
 *     videoconvert ! autovideosink
 * ]| Receives and shows the stream of the rtpmeshwavepay example.
 */
#ifdef HAVE_CONFIG_H
#include "config.h"
#endif

#include <string.h>

#include <gst/gst.h>
#include <gst/rtp/gstrtpbasedepayload.h>
#include <gst/rtp/gstrtpbuffer.h>
#include <gst/video/video-event.h>

#include "meshwave/meshwave.h"

#include "gstmeshcommon.h"
#include "gstmeshelements.h"
#include "gstrtpmeshwavepayload.h"

GST_DEBUG_CATEGORY_STATIC (gst_rtp_meshwave_depay_debug);
#define GST_CAT_DEFAULT gst_rtp_meshwave_depay_debug

/* Packets that arrive before their header wait for it, at most this many;
 * their bytes count in max-reassembly-bytes. */
#define HOLD_MAX_PACKETS 1024

#define DEFAULT_REQUEST_HEADER TRUE
#define DEFAULT_REQUEST_INTERVAL (500 * GST_MSECOND)
/* What one sender can make us hold: the header of a mesh of about 900,000
 * triangles fits (doc/rtp.md §5), and a hostile sender pins no more. */
#define DEFAULT_MAX_REASSEMBLY_BYTES (4u << 20)
#define MIN_MAX_REASSEMBLY_BYTES (64u << 10)

enum
{
  PROP_0,
  PROP_REQUEST_HEADER,
  PROP_REQUEST_INTERVAL,
  PROP_MAX_REASSEMBLY_BYTES,
  PROP_STATS
};

#define GST_TYPE_RTP_MESHWAVE_DEPAY (gst_rtp_meshwave_depay_get_type ())
G_DECLARE_FINAL_TYPE (GstRtpMeshwaveDepay, gst_rtp_meshwave_depay, GST,
    RTP_MESHWAVE_DEPAY, GstRTPBaseDepayload)

struct _GstRtpMeshwaveDepay
{
  GstRTPBaseDepayload parent;

  /* properties, with the object lock */
  gboolean request_header;
  GstClockTime request_interval;
  guint max_reassembly_bytes;

  /* with the stream lock */
  GstBuffer *header;            /* the header held */
  guint32 ident;
  gboolean header_pending;      /* from the caps: goes before the next packet */
  guint num_vertices, num_triangles;
  gint fps_n, fps_d;
  gboolean have_caps;
  gint64 last_request;          /* monotonic µs; 0 = never */
  GQueue held;                  /* Held: packets waiting for their header */
  gsize held_bytes;
  GstRtpMeshwaveReasm reasm;    /* the packet being rebuilt */

  /* statistics, with the object lock */
  guint64 rtp_packets, packets_out, headers_out, incomplete, no_header,
      bad, requests, over_limit, held_now;
};

typedef struct
{
  GstBuffer *packet;
  guint32 ident;
  guint type;
  GstClockTime pts;
  gboolean discont;
} Held;

static const GstMeshField fields[] = {
  {PROP_REQUEST_HEADER, G_STRUCT_OFFSET (GstRtpMeshwaveDepay, request_header)},
  {PROP_REQUEST_INTERVAL, G_STRUCT_OFFSET (GstRtpMeshwaveDepay,
          request_interval)},
  {PROP_MAX_REASSEMBLY_BYTES, G_STRUCT_OFFSET (GstRtpMeshwaveDepay,
          max_reassembly_bytes)},
  {0}
};

#define COUNTER(name, field) \
  { name, G_STRUCT_OFFSET (GstRtpMeshwaveDepay, field) }
static const GstMeshCounter counters[] = {
  COUNTER ("rtp-packets", rtp_packets),
  COUNTER ("packets-out", packets_out),
  COUNTER ("headers-out", headers_out),
  COUNTER ("incomplete", incomplete),
  COUNTER ("no-header", no_header),
  COUNTER ("bad", bad),
  COUNTER ("header-requests", requests),
  COUNTER ("over-limit", over_limit),
  COUNTER ("held-bytes", held_now),
  {NULL}
};
#undef COUNTER

G_DEFINE_TYPE (GstRtpMeshwaveDepay, gst_rtp_meshwave_depay,
    GST_TYPE_RTP_BASE_DEPAYLOAD)
GST_ELEMENT_REGISTER_DEFINE (rtpmeshwavedepay, "rtpmeshwavedepay",
    GST_RANK_SECONDARY, GST_TYPE_RTP_MESHWAVE_DEPAY)

static GstStaticPadTemplate sink_template = GST_STATIC_PAD_TEMPLATE ("sink",
    GST_PAD_SINK,
    GST_PAD_ALWAYS,
    GST_STATIC_CAPS ("application/x-rtp, "
        "media = (string) application, "
        "clock-rate = (int) 90000, "
        "encoding-name = (string) X-MESHWAVE"));

static GstStaticPadTemplate src_template = GST_STATIC_PAD_TEMPLATE ("src",
    GST_PAD_SRC,
    GST_PAD_ALWAYS,
    GST_STATIC_CAPS (GST_MESHWAVE_CAPS ", stream-format = (string) packet"));

/* Counts a reassembly's drops. */
static void
count_reasm (GstRtpMeshwaveDepay * self, const GstRtpMeshwaveReasmResult * res)
{
  if (res->incomplete)
    GST_DEBUG_OBJECT (self, "a fragment is missing: packet dropped");
  if (res->over_limit)
    GST_WARNING_OBJECT (self, "a packet over max-reassembly-bytes dropped");
  GST_OBJECT_LOCK (self);
  self->incomplete += res->incomplete;
  self->over_limit += res->over_limit;
  if (res->bad)
    self->bad++;
  GST_OBJECT_UNLOCK (self);
}

/* Asks upstream (and through rtpbin the sender) for the header. */
static void
request_header (GstRtpMeshwaveDepay * self, const gchar * why)
{
  GstRTPBaseDepayload *base = GST_RTP_BASE_DEPAYLOAD (self);
  gint64 now = g_get_monotonic_time ();
  gboolean enabled;
  GstClockTime interval;

  GST_OBJECT_LOCK (self);
  enabled = self->request_header;
  interval = self->request_interval;
  GST_OBJECT_UNLOCK (self);
  if (!enabled)
    return;
  if (self->last_request != 0
      && (GstClockTime) (now - self->last_request) * GST_USECOND < interval)
    return;
  self->last_request = now;
  GST_INFO_OBJECT (self, "asking for the stream header: %s", why);
  gst_mesh_counter_add (GST_OBJECT (self), &self->requests, 1);
  gst_pad_push_event (base->sinkpad,
      gst_video_event_new_upstream_force_key_unit (GST_CLOCK_TIME_NONE, TRUE,
          0));
}

/*
 * Takes a header packet, checked against its identifier. Sets the source
 * caps when the stream it describes differs. FALSE when it is not a usable
 * header.
 */
static gboolean
take_header (GstRtpMeshwaveDepay * self, GstBuffer * header, guint32 ident)
{
  GstRTPBaseDepayload *base = GST_RTP_BASE_DEPAYLOAD (self);
  mw_decoder_settings ds;
  mw_decoder *dec = NULL;
  mw_stream_info info;
  mw_packet_info pinfo;
  GstMapInfo map;
  guint32 crc = gst_meshwave_header_ident (header);
  int err;

  gst_buffer_map (header, &map, GST_MAP_READ);
  err = mw_packet_probe (map.data, map.size, &pinfo);
  if (err == MW_OK && pinfo.type != MW_PACKET_HEADER)
    err = MW_ECORRUPT;
  if (err == MW_OK && crc != ident) {
    gst_buffer_unmap (header, &map);
    GST_WARNING_OBJECT (self, "header identifier %06x does not match its "
        "packets' %06x: dropped", crc, ident);
    return FALSE;
  }
  if (err == MW_OK && self->header && ident == self->ident
      && gst_buffer_get_size (self->header) == map.size
      && gst_buffer_memcmp (self->header, 0, map.data, map.size) == 0) {
    /* A repeat. */
    gst_buffer_unmap (header, &map);
    return TRUE;
  }

  /* The caps come from what the header says: the library reads it. */
  if (err == MW_OK) {
    mw_decoder_default_settings (&ds);
    ds.max_vertices = GST_MESH_MAX_VERTICES;
    ds.max_triangles = GST_MESH_MAX_TRIANGLES;
    err = mw_decoder_open (&dec, &ds);
  }
  if (err == MW_OK)
    err = mw_decoder_send_packet (dec, map.data, map.size);
  if (err == MW_OK)
    err = mw_decoder_get_info (dec, &info);
  gst_buffer_unmap (header, &map);
  mw_decoder_close (&dec);
  if (err != MW_OK) {
    GST_ELEMENT_WARNING (self, STREAM, DECODE,
        ("Unusable meshwave stream header dropped"), ("%s",
            mw_strerror (err)));
    return FALSE;
  }

  gst_buffer_replace (&self->header, header);
  self->ident = ident;
  GST_INFO_OBJECT (self, "stream header %06x: %u vertices, %u triangles, "
      "%u/%u fps", ident, info.num_vertices, info.num_triangles, info.fps_num,
      info.fps_den);
  if (!self->have_caps || info.num_vertices != self->num_vertices
      || info.num_triangles != self->num_triangles
      || (gint) info.fps_num != self->fps_n
      || (gint) info.fps_den != self->fps_d) {
    GstCaps *caps = gst_caps_new_simple (GST_MESHWAVE_MEDIA_TYPE,
        "vertices", G_TYPE_INT, (gint) info.num_vertices,
        "triangles", G_TYPE_INT, (gint) info.num_triangles,
        "framerate", GST_TYPE_FRACTION, (gint) info.fps_num,
        (gint) info.fps_den,
        "stream-format", G_TYPE_STRING, "packet", NULL);

    self->have_caps = gst_pad_set_caps (base->srcpad, caps);
    gst_caps_unref (caps);
    self->num_vertices = info.num_vertices;
    self->num_triangles = info.num_triangles;
    self->fps_n = (gint) info.fps_num;
    self->fps_d = (gint) info.fps_den;
  }
  return TRUE;
}

/* Pushes one packet with the RTP packet's time and only our flags (the
 * base class adds DISCONT after a gap). */
static void
push_out (GstRtpMeshwaveDepay * self, GstBuffer * out, GstClockTime pts,
    GstBufferFlags flags)
{
  out = gst_buffer_make_writable (out);
  GST_BUFFER_PTS (out) = pts;
  GST_BUFFER_DTS (out) = GST_CLOCK_TIME_NONE;
  GST_BUFFER_DURATION (out) = GST_CLOCK_TIME_NONE;
  GST_BUFFER_FLAGS (out) = flags;
  GST_OBJECT_LOCK (self);
  self->packets_out++;
  if (flags & GST_BUFFER_FLAG_HEADER)
    self->headers_out++;
  GST_OBJECT_UNLOCK (self);
  gst_rtp_base_depayload_push (GST_RTP_BASE_DEPAYLOAD (self), out);
}

static void
push_header (GstRtpMeshwaveDepay * self, GstClockTime pts)
{
  push_out (self, gst_buffer_copy (self->header), pts,
      GST_BUFFER_FLAG_HEADER);
}

static gboolean
gst_rtp_meshwave_depay_set_caps (GstRTPBaseDepayload * base, GstCaps * caps)
{
  GstRtpMeshwaveDepay *self = GST_RTP_MESHWAVE_DEPAY (base);
  const GstStructure *s = gst_caps_get_structure (caps, 0);
  const gchar *config;
  gint rate = 90000;

  gst_structure_get_int (s, "clock-rate", &rate);
  base->clock_rate = rate > 0 ? rate : 90000;

  config = gst_structure_get_string (s, "config");
  if (config != NULL) {
    gsize len = 0;
    guchar *bytes = g_base64_decode (config, &len);
    GstBuffer *header;

    if (len == 0) {
      g_free (bytes);
      GST_WARNING_OBJECT (self, "empty or invalid config in the caps");
      return TRUE;
    }
    header = gst_buffer_new_wrapped (bytes, len);
    /* Out of band the header names itself. */
    if (take_header (self, header, gst_meshwave_header_ident (header))) {
      GST_INFO_OBJECT (self, "stream header from the caps");
      self->header_pending = TRUE;
    }
    gst_buffer_unref (header);
  }
  return TRUE;
}

static void
held_free (Held * h)
{
  gst_buffer_unref (h->packet);
  g_free (h);
}

/* Drops the oldest held packet, counted in *counter; FALSE when none. */
static gboolean
drop_oldest (GstRtpMeshwaveDepay * self, guint64 * counter)
{
  Held *h = g_queue_pop_head (&self->held);

  if (h == NULL)
    return FALSE;
  self->held_bytes -= gst_buffer_get_size (h->packet);
  gst_mesh_counter_add (GST_OBJECT (self), counter, 1);
  held_free (h);
  return TRUE;
}

static void
drop_held (GstRtpMeshwaveDepay * self)
{
  while (drop_oldest (self, &self->no_header));
}

/* Keeps a packet whose header has not come (yet), dropping the oldest
 * beyond the bounds. */
static void
hold_packet (GstRtpMeshwaveDepay * self, GstBuffer * packet, guint32 ident,
    guint type, GstClockTime pts, gboolean discont)
{
  Held *h = g_new0 (Held, 1);

  h->packet = packet;
  h->ident = ident;
  h->type = type;
  h->pts = pts;
  h->discont = discont;
  g_queue_push_tail (&self->held, h);
  self->held_bytes += gst_buffer_get_size (packet);
  while (self->held.length > HOLD_MAX_PACKETS)
    drop_oldest (self, &self->no_header);
}

/* Keeps the held packets and the packet being rebuilt within
 * max-reassembly-bytes, the oldest held packets going first (the
 * reassembler bounds its own packet), and publishes what is held. */
static void
enforce_bound (GstRtpMeshwaveDepay * self)
{
  gsize max, reasm = gst_rtp_meshwave_reasm_held (&self->reasm);

  GST_OBJECT_LOCK (self);
  max = self->max_reassembly_bytes;
  GST_OBJECT_UNLOCK (self);
  while (self->held_bytes + reasm > max
      && drop_oldest (self, &self->over_limit));
  GST_OBJECT_LOCK (self);
  self->held_now = self->held_bytes + reasm;
  GST_OBJECT_UNLOCK (self);
}

static void
push_data (GstRtpMeshwaveDepay * self, GstBuffer * packet, guint type,
    GstClockTime pts, gboolean discont)
{
  GstBufferFlags flags = type == MW_PACKET_KEY ? 0 :
      GST_BUFFER_FLAG_DELTA_UNIT;

  if (discont)
    flags |= GST_BUFFER_FLAG_DISCONT;
  push_out (self, packet, pts, flags);
}

/* A whole meshwave packet has arrived; discont: data was lost before it. */
static void
handle_packet (GstRtpMeshwaveDepay * self, GstBuffer * packet, guint32 ident,
    guint type, GstClockTime pts, gboolean discont)
{
  if (type == MW_PACKET_HEADER) {
    if (take_header (self, packet, ident)) {
      Held *h;

      self->header_pending = FALSE;
      push_header (self, pts);
      /* What came before it, in order; packets of other headers are of no
       * use any more. */
      while ((h = g_queue_pop_head (&self->held))) {
        if (h->ident == ident) {
          push_data (self, h->packet, h->type, h->pts, h->discont);
          g_free (h);
        } else {
          gst_mesh_counter_add (GST_OBJECT (self), &self->no_header, 1);
          held_free (h);
        }
      }
      self->held_bytes = 0;
    } else {
      gst_mesh_counter_add (GST_OBJECT (self), &self->bad, 1);
    }
    gst_buffer_unref (packet);
    return;
  }

  if (self->header == NULL || ident != self->ident) {
    GST_LOG_OBJECT (self, "a packet of header %06x, which we do not hold: "
        "waiting for it", ident);
    hold_packet (self, packet, ident, type, pts, discont);
    request_header (self, self->header ? "a new stream" : "no header yet");
    return;
  }
  if (self->header_pending) {
    self->header_pending = FALSE;
    push_header (self, pts);
  }
  push_data (self, packet, type, pts, discont);
}

static GstBuffer *
gst_rtp_meshwave_depay_process (GstRTPBaseDepayload * base, GstRTPBuffer * rtp)
{
  GstRtpMeshwaveDepay *self = GST_RTP_MESHWAVE_DEPAY (base);
  GstClockTime pts = GST_BUFFER_PTS (rtp->buffer);
  GstRtpMeshwaveReasmResult res;
  guint max;

  GST_OBJECT_LOCK (self);
  self->rtp_packets++;
  max = self->max_reassembly_bytes;
  GST_OBJECT_UNLOCK (self);

  gst_rtp_meshwave_reasm_set_max_bytes (&self->reasm, max);
  gst_rtp_meshwave_reasm_push (&self->reasm,
      gst_rtp_buffer_get_payload (rtp), gst_rtp_buffer_get_payload_len (rtp),
      GST_BUFFER_IS_DISCONT (rtp->buffer), &res);
  count_reasm (self, &res);
  if (res.bad)
    GST_WARNING_OBJECT (self, "malformed RTP payload of %u bytes dropped",
        gst_rtp_buffer_get_payload_len (rtp));
  if (res.header_gap && (self->header == NULL || res.ident != self->ident))
    request_header (self, "a fragment of a header we lack was lost");
  if (res.packet) {
    GST_LOG_OBJECT (self, "header %06x, packet of type %u, %" G_GSIZE_FORMAT
        " bytes", res.ident, res.type, res.size);
    handle_packet (self, gst_buffer_new_wrapped (res.packet, res.size),
        res.ident, res.type, pts, res.lost);
  }
  enforce_bound (self);
  return NULL;
}

static gboolean
gst_rtp_meshwave_depay_packet_lost (GstRTPBaseDepayload * base,
    GstEvent * event)
{
  GstRtpMeshwaveDepay *self = GST_RTP_MESHWAVE_DEPAY (base);

  GstRtpMeshwaveReasmResult res = { 0 };

  gst_rtp_meshwave_reasm_lost (&self->reasm, &res);
  count_reasm (self, &res);
  /* A GAP before the caps would be out of order; before a header there is
   * nothing downstream to tell. */
  if (!self->have_caps)
    return TRUE;
  return GST_RTP_BASE_DEPAYLOAD_CLASS (gst_rtp_meshwave_depay_parent_class)
      ->packet_lost (base, event);
}

static gboolean
gst_rtp_meshwave_depay_handle_event (GstRTPBaseDepayload * base,
    GstEvent * event)
{
  GstRtpMeshwaveDepay *self = GST_RTP_MESHWAVE_DEPAY (base);

  switch (GST_EVENT_TYPE (event)) {
    case GST_EVENT_FLUSH_STOP:
      gst_rtp_meshwave_reasm_clear (&self->reasm);
      drop_held (self);
      enforce_bound (self);
      /* The decoder keeps the header over a flush, but a header from the
       * caps that never went out still has to. */
      break;
    case GST_EVENT_GAP:
      if (!self->have_caps) {
        gst_event_unref (event);
        return TRUE;
      }
      break;
    default:
      break;
  }
  return GST_RTP_BASE_DEPAYLOAD_CLASS (gst_rtp_meshwave_depay_parent_class)
      ->handle_event (base, event);
}

static void
clear_state (GstRtpMeshwaveDepay * self)
{
  gst_rtp_meshwave_reasm_clear (&self->reasm);
  g_queue_clear_full (&self->held, (GDestroyNotify) held_free);
  self->held_bytes = 0;
  gst_buffer_replace (&self->header, NULL);
  self->ident = 0;
  self->header_pending = FALSE;
  self->have_caps = FALSE;
  self->num_vertices = self->num_triangles = 0;
  self->fps_n = 0;
  self->fps_d = 1;
  self->last_request = 0;
  enforce_bound (self);
}

static GstStateChangeReturn
gst_rtp_meshwave_depay_change_state (GstElement * element,
    GstStateChange transition)
{
  GstRtpMeshwaveDepay *self = GST_RTP_MESHWAVE_DEPAY (element);
  GstStateChangeReturn ret;

  if (transition == GST_STATE_CHANGE_READY_TO_PAUSED) {
    clear_state (self);
    gst_mesh_counters_reset (GST_OBJECT (self));
  }
  ret = GST_ELEMENT_CLASS (gst_rtp_meshwave_depay_parent_class)->change_state
      (element, transition);
  if (transition == GST_STATE_CHANGE_PAUSED_TO_READY)
    clear_state (self);
  return ret;
}

static void
gst_rtp_meshwave_depay_finalize (GObject * object)
{
  GstRtpMeshwaveDepay *self = GST_RTP_MESHWAVE_DEPAY (object);

  gst_buffer_replace (&self->header, NULL);
  g_queue_clear_full (&self->held, (GDestroyNotify) held_free);
  gst_rtp_meshwave_reasm_clear (&self->reasm);
  G_OBJECT_CLASS (gst_rtp_meshwave_depay_parent_class)->finalize (object);
}

static void
gst_rtp_meshwave_depay_class_init (GstRtpMeshwaveDepayClass * klass)
{
  GObjectClass *gobject_class = G_OBJECT_CLASS (klass);
  GstElementClass *element_class = GST_ELEMENT_CLASS (klass);
  GstRTPBaseDepayloadClass *base_class = GST_RTP_BASE_DEPAYLOAD_CLASS (klass);

  GST_DEBUG_CATEGORY_INIT (gst_rtp_meshwave_depay_debug, "rtpmeshwavedepay",
      0, "meshwave RTP depayloader");

  gst_mesh_class_install_fields (gobject_class, fields);
  gobject_class->finalize = gst_rtp_meshwave_depay_finalize;
  element_class->change_state =
      GST_DEBUG_FUNCPTR (gst_rtp_meshwave_depay_change_state);
  base_class->set_caps = GST_DEBUG_FUNCPTR (gst_rtp_meshwave_depay_set_caps);
  base_class->process_rtp_packet =
      GST_DEBUG_FUNCPTR (gst_rtp_meshwave_depay_process);
  base_class->packet_lost =
      GST_DEBUG_FUNCPTR (gst_rtp_meshwave_depay_packet_lost);
  base_class->handle_event =
      GST_DEBUG_FUNCPTR (gst_rtp_meshwave_depay_handle_event);

  /**
   * GstRtpMeshwaveDepay:request-header:
   *
   * Send an upstream force-key-unit event when packets arrive for a stream
   * header that is not held (rtpbin turns it into an RTCP PLI when the caps
   * have `rtcp-fb-nack-pli`).
   */
  g_object_class_install_property (gobject_class, PROP_REQUEST_HEADER,
      g_param_spec_boolean ("request-header", "Request header",
          "Ask upstream for the stream header (force-key-unit) when it is "
          "missing", DEFAULT_REQUEST_HEADER,
          G_PARAM_READWRITE | G_PARAM_STATIC_STRINGS |
          GST_PARAM_MUTABLE_PLAYING));
  /**
   * GstRtpMeshwaveDepay:request-interval:
   *
   * The shortest time between two requests for the header, in nanoseconds
   * of wall-clock time.
   */
  g_object_class_install_property (gobject_class, PROP_REQUEST_INTERVAL,
      g_param_spec_uint64 ("request-interval", "Request interval",
          "Shortest time between two requests for the header (ns)", 0,
          G_MAXUINT64, DEFAULT_REQUEST_INTERVAL,
          G_PARAM_READWRITE | G_PARAM_STATIC_STRINGS |
          GST_PARAM_MUTABLE_PLAYING));
  /**
   * GstRtpMeshwaveDepay:max-reassembly-bytes:
   *
   * The most memory, in bytes, that the packet being rebuilt from fragments
   * and the packets waiting for their header may hold together. Over it,
   * the oldest waiting packets are dropped first, then the packet being
   * rebuilt (and the rest of its fragments); both count in over-limit. A
   * stream header larger than this cannot be received.
   */
  g_object_class_install_property (gobject_class, PROP_MAX_REASSEMBLY_BYTES,
      g_param_spec_uint ("max-reassembly-bytes", "Max reassembly bytes",
          "Most bytes held for fragments being rebuilt and packets waiting "
          "for their header; over it the oldest are dropped",
          MIN_MAX_REASSEMBLY_BYTES, G_MAXUINT, DEFAULT_MAX_REASSEMBLY_BYTES,
          G_PARAM_READWRITE | G_PARAM_STATIC_STRINGS |
          GST_PARAM_MUTABLE_PLAYING));
  /**
   * GstRtpMeshwaveDepay:meshwave-stats:
   *
   * Counters: rtp-packets, packets-out, headers-out, incomplete (meshwave
   * packets dropped for a missing fragment), no-header (packets dropped
   * because their header never came), bad (malformed payloads),
   * header-requests and over-limit (packets dropped to stay within
   * #GstRtpMeshwaveDepay:max-reassembly-bytes); and held-bytes, the bytes
   * held now. (GstRTPBaseDepayload has its own "stats".)
   */
  gst_mesh_class_install_counters (gobject_class, PROP_STATS,
      "application/x-rtp-meshwave-depay-stats", "Depayloader counters",
      counters);

  gst_element_class_add_static_pad_template (element_class, &sink_template);
  gst_element_class_add_static_pad_template (element_class, &src_template);
  gst_element_class_set_static_metadata (element_class,
      "RTP meshwave depayloader", "Codec/Depayloader/Network/RTP",
      "Extracts meshwave animated-mesh packets from RTP packets "
      "(X-MESHWAVE, doc/rtp.md)", "meshwave developers");
}

static void
gst_rtp_meshwave_depay_init (GstRtpMeshwaveDepay * self)
{
  g_queue_init (&self->held);
  gst_rtp_meshwave_reasm_init (&self->reasm, DEFAULT_MAX_REASSEMBLY_BYTES);
  self->max_reassembly_bytes = DEFAULT_MAX_REASSEMBLY_BYTES;
  self->request_header = DEFAULT_REQUEST_HEADER;
  self->request_interval = DEFAULT_REQUEST_INTERVAL;
  self->fps_d = 1;
}
