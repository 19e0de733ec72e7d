/**
 * SECTION:element-rtpmeshwavepay
 * @title: rtpmeshwavepay
 * @see_also: rtpmeshwavedepay, meshwaveenc, rtpbin
 *
 * rtpmeshwavepay puts meshwave packets (`model/x-meshwave`,
 * `stream-format=packet`, one packet a buffer) into RTP packets as
 * doc/rtp.md specifies: `application/x-rtp, media=application,
 * clock-rate=90000, encoding-name=X-MESHWAVE`, a dynamic payload type.
 *
 * Every RTP packet starts with an 8-byte payload header: the 24-bit
 * identifier of the stream header the packet belongs to, fragment bits,
 * the meshwave packet type and the fragment's byte offset. A meshwave packet
 * that fits in #GstRTPBasePayload:mtu travels whole in one RTP packet; a
 * larger one is cut into fragments, and the receiver rebuilds it or, when a
 * fragment is lost, drops that one meshwave packet. An RTP packet never
 * carries more than one meshwave packet, so a lost RTP packet costs at most
 * one meshwave packet. Set meshwaveenc's `packet-size` below the MTU (1000
 * for the default MTU of 1400) so that coefficient packets travel whole.
 *
 * The RTP timestamp is the time of the meshwave packet's first frame at
 * 90 kHz, and the marker bit is set on the last RTP packet of every meshwave
 * packet.
 *
 * The stream header (topology, first positions, parameters) is kept and
 * sent again in-band: every #GstRtpMeshwavePay:config-interval seconds
 * before the next packet a receiver can start from (a segment's KEY, or any
 * packet of the first segment, whose key the header carries), and before
 * the next packet after a force-key-unit event from downstream (a
 * depayloader or an RTCP PLI through rtpbin) or from upstream. With
 * #GstRtpMeshwavePay:config-in-caps the header also goes into the caps as
 * base64 (`config`), for SDP; it is off by default because a header can be
 * megabytes.
 *
 * ## Example launch line
 * |[
 * gst-launch-1.0 meshtestsrc pattern=cloth is-live=true ! \
 *     meshwaveenc segment=25 packet-size=1000 ! rtpmeshwavepay ! \
 *     udpsink host=127.0.0.1 port=5000
 * ]| Sends the live cloth, one-second segments, headers every second.
 */
#ifdef HAVE_CONFIG_H
#include "config.h"
#endif

#include <string.h>

#include <gst/gst.h>
#include <gst/rtp/gstrtpbasepayload.h>
#include <gst/rtp/gstrtpbuffer.h>
#include <gst/video/video-event.h>

#include "meshwave/meshwave.h"

#include "gstmeshcommon.h"
#include "gstmeshelements.h"
#include "gstrtpmeshwavepayload.h"

GST_DEBUG_CATEGORY_STATIC (gst_rtp_meshwave_pay_debug);
#define GST_CAT_DEFAULT gst_rtp_meshwave_pay_debug

#define DEFAULT_CONFIG_INTERVAL 1
#define DEFAULT_CONFIG_IN_CAPS FALSE

enum
{
  PROP_0,
  PROP_CONFIG_INTERVAL,
  PROP_CONFIG_IN_CAPS,
  PROP_STATS
};

#define GST_TYPE_RTP_MESHWAVE_PAY (gst_rtp_meshwave_pay_get_type ())
G_DECLARE_FINAL_TYPE (GstRtpMeshwavePay, gst_rtp_meshwave_pay, GST,
    RTP_MESHWAVE_PAY, GstRTPBasePayload)

struct _GstRtpMeshwavePay
{
  GstRTPBasePayload parent;

  /* properties, with the object lock */
  gint config_interval;
  gboolean config_in_caps;

  /* with the object lock: set by events from any thread */
  gboolean force_header;

  /* with the stream lock */
  GstBuffer *header;            /* the last header packet */
  guint32 ident;                /* its identifier */
  GstClockTime last_header_rt;  /* running time it was last sent at */
  gchar *caps_config;           /* the config now in the caps, or NULL */

  /* statistics, with the object lock */
  guint64 packets_in, rtp_packets, fragmented, headers_in, header_repeats,
      header_requests, dropped;
};

static const GstMeshField fields[] = {
  {PROP_CONFIG_INTERVAL, G_STRUCT_OFFSET (GstRtpMeshwavePay, config_interval)},
  {PROP_CONFIG_IN_CAPS, G_STRUCT_OFFSET (GstRtpMeshwavePay, config_in_caps)},
  {0}
};

#define COUNTER(name, field) \
  { name, G_STRUCT_OFFSET (GstRtpMeshwavePay, field) }
static const GstMeshCounter counters[] = {
  COUNTER ("packets-in", packets_in),
  COUNTER ("rtp-packets", rtp_packets),
  COUNTER ("fragmented", fragmented),
  COUNTER ("headers-in", headers_in),
  COUNTER ("header-repeats", header_repeats),
  COUNTER ("header-requests", header_requests),
  COUNTER ("dropped", dropped),
  {NULL}
};
#undef COUNTER

G_DEFINE_TYPE (GstRtpMeshwavePay, gst_rtp_meshwave_pay,
    GST_TYPE_RTP_BASE_PAYLOAD)
GST_ELEMENT_REGISTER_DEFINE (rtpmeshwavepay, "rtpmeshwavepay",
    GST_RANK_SECONDARY, GST_TYPE_RTP_MESHWAVE_PAY)

static GstStaticPadTemplate sink_template = GST_STATIC_PAD_TEMPLATE ("sink",
    GST_PAD_SINK,
    GST_PAD_ALWAYS,
    GST_STATIC_CAPS (GST_MESHWAVE_CAPS ", stream-format = (string) packet"));

static GstStaticPadTemplate src_template = GST_STATIC_PAD_TEMPLATE ("src",
    GST_PAD_SRC,
    GST_PAD_ALWAYS,
    GST_STATIC_CAPS ("application/x-rtp, "
        "media = (string) application, "
        "payload = (int) " GST_RTP_PAYLOAD_DYNAMIC_STRING ", "
        "clock-rate = (int) 90000, "
        "encoding-name = (string) X-MESHWAVE"));

static gboolean
gst_rtp_meshwave_pay_update_caps (GstRtpMeshwavePay * self)
{
  GstRTPBasePayload *base = GST_RTP_BASE_PAYLOAD (self);
  gboolean in_caps;
  gchar *config = NULL;
  gboolean ok;

  GST_OBJECT_LOCK (self);
  in_caps = self->config_in_caps;
  GST_OBJECT_UNLOCK (self);

  if (in_caps && self->header) {
    GstMapInfo map;

    gst_buffer_map (self->header, &map, GST_MAP_READ);
    config = g_base64_encode (map.data, map.size);
    gst_buffer_unmap (self->header, &map);
  }
  if (gst_pad_has_current_caps (GST_RTP_BASE_PAYLOAD_SRCPAD (base))
      && g_strcmp0 (config, self->caps_config) == 0) {
    g_free (config);
    return TRUE;
  }
  if (config)
    ok = gst_rtp_base_payload_set_outcaps (base, "config", G_TYPE_STRING,
        config, NULL);
  else
    ok = gst_rtp_base_payload_set_outcaps (base, NULL);
  g_free (self->caps_config);
  self->caps_config = config;
  return ok;
}

static gboolean
gst_rtp_meshwave_pay_set_caps (GstRTPBasePayload * base, GstCaps * caps)
{
  GstRtpMeshwavePay *self = GST_RTP_MESHWAVE_PAY (base);

  gst_rtp_base_payload_set_options (base, "application", TRUE, "X-MESHWAVE",
      90000);
  g_clear_pointer (&self->caps_config, g_free);
  return gst_rtp_meshwave_pay_update_caps (self);
}

/* Pushes one meshwave packet, whole or in fragments, with timestamp pts. */
static GstFlowReturn
gst_rtp_meshwave_pay_send (GstRtpMeshwavePay * self, GstBuffer * packet,
    mw_packet_type type, guint32 ident, GstClockTime pts, gboolean delta)
{
  GstRTPBasePayload *base = GST_RTP_BASE_PAYLOAD (self);
  gsize size = gst_buffer_get_size (packet), off = 0;
  guint max_payload = gst_rtp_buffer_calc_payload_len (GST_RTP_BASE_PAYLOAD_MTU
      (base), 0, 0);
  GstBufferList *list;
  guint n = 0;

  if (max_payload <= GST_RTP_MESHWAVE_PHDR_SIZE) {
    GST_ELEMENT_ERROR (self, RESOURCE, SETTINGS, ("The MTU is too small"),
        ("mtu %u leaves no room for the payload",
            GST_RTP_BASE_PAYLOAD_MTU (base)));
    return GST_FLOW_ERROR;
  }
  max_payload -= GST_RTP_MESHWAVE_PHDR_SIZE;

  list = gst_buffer_list_new_sized (size / max_payload + 1);
  while (off < size) {
    gsize len = MIN (size - off, max_payload);
    gboolean first = off == 0, last = off + len == size;
    GstRTPBuffer rtp = GST_RTP_BUFFER_INIT;
    GstRtpMeshwavePhdr ph = { ident, GST_RTP_MESHWAVE_FRAG_CONT, type,
      (guint32) off
    };
    GstBuffer *out;

    if (first && last)
      ph.frag = GST_RTP_MESHWAVE_FRAG_NONE;
    else if (first)
      ph.frag = GST_RTP_MESHWAVE_FRAG_START;
    else if (last)
      ph.frag = GST_RTP_MESHWAVE_FRAG_END;

    out = gst_rtp_base_payload_allocate_output_buffer (base,
        GST_RTP_MESHWAVE_PHDR_SIZE, 0, 0);
    gst_rtp_buffer_map (out, GST_MAP_WRITE, &rtp);
    gst_rtp_meshwave_phdr_write (gst_rtp_buffer_get_payload (&rtp), &ph);
    gst_rtp_buffer_set_marker (&rtp, last);
    gst_rtp_buffer_unmap (&rtp);

    out = gst_buffer_append (out, gst_buffer_copy_region (packet,
            GST_BUFFER_COPY_MEMORY, off, len));
    GST_BUFFER_PTS (out) = pts;
    GST_BUFFER_DTS (out) = GST_CLOCK_TIME_NONE;
    if (type == MW_PACKET_HEADER)
      GST_BUFFER_FLAG_SET (out, GST_BUFFER_FLAG_HEADER);
    if (delta)
      GST_BUFFER_FLAG_SET (out, GST_BUFFER_FLAG_DELTA_UNIT);
    gst_buffer_list_add (list, out);
    off += len;
    n++;
  }

  gst_mesh_counter_add (GST_OBJECT (self), &self->rtp_packets, n);
  gst_mesh_counter_add (GST_OBJECT (self), &self->fragmented, n > 1);
  GST_LOG_OBJECT (self, "packet type %d, %" G_GSIZE_FORMAT " bytes in %u RTP "
      "packets, pts %" GST_TIME_FORMAT, type, size, n, GST_TIME_ARGS (pts));
  return gst_rtp_base_payload_push_list (base, list);
}

/* Whether the held header goes out again before this packet. */
static gboolean
header_due (GstRtpMeshwavePay * self, const mw_packet_info * info,
    GstClockTime rt, gboolean * forced)
{
  gint interval;
  gboolean force, entry;

  GST_OBJECT_LOCK (self);
  interval = self->config_interval;
  force = self->force_header;
  self->force_header = FALSE;
  GST_OBJECT_UNLOCK (self);

  *forced = force;
  if (self->header == NULL)
    return FALSE;
  if (force)
    return TRUE;
  /* A receiver can start at a KEY, or anywhere in the first segment, whose
   * key the header carries. */
  entry = info->type == MW_PACKET_KEY
      || (info->type == MW_PACKET_NODES && info->segment == 0);
  if (!entry || interval == 0)
    return FALSE;
  if (interval < 0 && info->type == MW_PACKET_KEY)
    return TRUE;
  if (interval < 0)
    return FALSE;
  if (!GST_CLOCK_TIME_IS_VALID (rt)
      || !GST_CLOCK_TIME_IS_VALID (self->last_header_rt))
    return info->type == MW_PACKET_KEY;
  return rt >= self->last_header_rt + (GstClockTime) interval * GST_SECOND;
}

static GstFlowReturn
gst_rtp_meshwave_pay_handle_buffer (GstRTPBasePayload * base,
    GstBuffer * buffer)
{
  GstRtpMeshwavePay *self = GST_RTP_MESHWAVE_PAY (base);
  GstFlowReturn ret = GST_FLOW_OK;
  mw_packet_info info;
  GstMapInfo map;
  GstClockTime pts = GST_BUFFER_PTS (buffer), rt = GST_CLOCK_TIME_NONE;
  gboolean forced;
  int err;

  gst_mesh_counter_add (GST_OBJECT (self), &self->packets_in, 1);

  if (!gst_buffer_map (buffer, &map, GST_MAP_READ)) {
    gst_buffer_unref (buffer);
    return GST_FLOW_ERROR;
  }
  err = mw_packet_probe (map.data, map.size, &info);
  gst_buffer_unmap (buffer, &map);
  if (err != MW_OK) {
    GST_ELEMENT_WARNING (self, STREAM, FORMAT,
        ("Not a meshwave packet: dropped"), ("mw_packet_probe: %s, %"
            G_GSIZE_FORMAT " bytes", mw_strerror (err),
            gst_buffer_get_size (buffer)));
    goto drop;
  }
  if (GST_CLOCK_TIME_IS_VALID (pts))
    rt = gst_segment_to_running_time (&base->segment, GST_FORMAT_TIME, pts);

  if (info.type == MW_PACKET_HEADER) {
    gboolean same = FALSE;

    if (self->header != NULL && gst_buffer_get_size (self->header) ==
        gst_buffer_get_size (buffer)) {
      GstMapInfo m2;

      gst_buffer_map (buffer, &m2, GST_MAP_READ);
      same = gst_buffer_memcmp (self->header, 0, m2.data, m2.size) == 0;
      gst_buffer_unmap (buffer, &m2);
    }
    if (!same) {
      /* Keep a copy: the input buffer may be reused upstream. */
      gst_buffer_replace (&self->header, NULL);
      self->header = gst_buffer_copy_deep (buffer);
      self->ident = gst_meshwave_header_ident (self->header);
      GST_INFO_OBJECT (self, "new stream header: %" G_GSIZE_FORMAT " bytes, "
          "ident %06x", gst_buffer_get_size (self->header), self->ident);
      if (!gst_rtp_meshwave_pay_update_caps (self)) {
        gst_buffer_unref (buffer);
        return GST_FLOW_NOT_NEGOTIATED;
      }
    }
    GST_OBJECT_LOCK (self);
    self->headers_in++;
    self->force_header = FALSE;
    GST_OBJECT_UNLOCK (self);
    self->last_header_rt = rt;
    ret = gst_rtp_meshwave_pay_send (self, self->header, MW_PACKET_HEADER,
        self->ident, pts, FALSE);
    gst_buffer_unref (buffer);
    return ret;
  }

  if (self->header == NULL) {
    /* Without its header no receiver can use the packet. */
    GST_DEBUG_OBJECT (self, "packet before any stream header: dropped");
    goto drop;
  }

  if (header_due (self, &info, rt, &forced)) {
    GST_DEBUG_OBJECT (self, "header again (%s) before a packet of segment %u",
        forced ? "requested" : "interval", info.segment);
    gst_mesh_counter_add (GST_OBJECT (self), &self->header_repeats, 1);
    self->last_header_rt = rt;
    ret = gst_rtp_meshwave_pay_send (self, self->header, MW_PACKET_HEADER,
        self->ident, pts, FALSE);
    if (ret != GST_FLOW_OK) {
      gst_buffer_unref (buffer);
      return ret;
    }
  }

  ret = gst_rtp_meshwave_pay_send (self, buffer, info.type, self->ident, pts,
      !info.sync);
  gst_buffer_unref (buffer);
  return ret;

drop:
  gst_mesh_counter_add (GST_OBJECT (self), &self->dropped, 1);
  gst_buffer_unref (buffer);
  return GST_FLOW_OK;
}

static void
request_header (GstRtpMeshwavePay * self, const gchar * from)
{
  GST_INFO_OBJECT (self, "force-key-unit from %s: the header goes again",
      from);
  GST_OBJECT_LOCK (self);
  self->force_header = TRUE;
  self->header_requests++;
  GST_OBJECT_UNLOCK (self);
}

static gboolean
gst_rtp_meshwave_pay_sink_event (GstRTPBasePayload * base, GstEvent * event)
{
  GstRtpMeshwavePay *self = GST_RTP_MESHWAVE_PAY (base);

  switch (GST_EVENT_TYPE (event)) {
    case GST_EVENT_CUSTOM_DOWNSTREAM:
      if (gst_video_event_is_force_key_unit (event))
        request_header (self, "upstream");
      break;
    case GST_EVENT_STREAM_START:
      /* A new stream brings its own header. */
      gst_buffer_replace (&self->header, NULL);
      self->last_header_rt = GST_CLOCK_TIME_NONE;
      break;
    default:
      break;
  }
  return GST_RTP_BASE_PAYLOAD_CLASS (gst_rtp_meshwave_pay_parent_class)
      ->sink_event (base, event);
}

static gboolean
gst_rtp_meshwave_pay_src_event (GstRTPBasePayload * base, GstEvent * event)
{
  GstRtpMeshwavePay *self = GST_RTP_MESHWAVE_PAY (base);

  /* The encoder cannot start a segment on demand; the header is what a
   * receiver that lost track needs, so answer every request with it. The
   * event still goes upstream. */
  if (GST_EVENT_TYPE (event) == GST_EVENT_CUSTOM_UPSTREAM
      && gst_video_event_is_force_key_unit (event))
    request_header (self, "downstream");
  return GST_RTP_BASE_PAYLOAD_CLASS (gst_rtp_meshwave_pay_parent_class)
      ->src_event (base, event);
}

static GstStateChangeReturn
gst_rtp_meshwave_pay_change_state (GstElement * element,
    GstStateChange transition)
{
  GstRtpMeshwavePay *self = GST_RTP_MESHWAVE_PAY (element);
  GstStateChangeReturn ret;

  if (transition == GST_STATE_CHANGE_READY_TO_PAUSED) {
    gst_buffer_replace (&self->header, NULL);
    self->last_header_rt = GST_CLOCK_TIME_NONE;
    g_clear_pointer (&self->caps_config, g_free);
    GST_OBJECT_LOCK (self);
    self->force_header = FALSE;
    GST_OBJECT_UNLOCK (self);
    gst_mesh_counters_reset (GST_OBJECT (self));
  }
  ret = GST_ELEMENT_CLASS (gst_rtp_meshwave_pay_parent_class)->change_state
      (element, transition);
  if (transition == GST_STATE_CHANGE_PAUSED_TO_READY) {
    gst_buffer_replace (&self->header, NULL);
    g_clear_pointer (&self->caps_config, g_free);
  }
  return ret;
}

static void
gst_rtp_meshwave_pay_finalize (GObject * object)
{
  GstRtpMeshwavePay *self = GST_RTP_MESHWAVE_PAY (object);

  gst_buffer_replace (&self->header, NULL);
  g_free (self->caps_config);
  G_OBJECT_CLASS (gst_rtp_meshwave_pay_parent_class)->finalize (object);
}

static void
gst_rtp_meshwave_pay_class_init (GstRtpMeshwavePayClass * klass)
{
  GObjectClass *gobject_class = G_OBJECT_CLASS (klass);
  GstElementClass *element_class = GST_ELEMENT_CLASS (klass);
  GstRTPBasePayloadClass *base_class = GST_RTP_BASE_PAYLOAD_CLASS (klass);

  GST_DEBUG_CATEGORY_INIT (gst_rtp_meshwave_pay_debug, "rtpmeshwavepay", 0,
      "meshwave RTP payloader");

  gst_mesh_class_install_fields (gobject_class, fields);
  gobject_class->finalize = gst_rtp_meshwave_pay_finalize;
  element_class->change_state =
      GST_DEBUG_FUNCPTR (gst_rtp_meshwave_pay_change_state);
  base_class->set_caps = GST_DEBUG_FUNCPTR (gst_rtp_meshwave_pay_set_caps);
  base_class->handle_buffer =
      GST_DEBUG_FUNCPTR (gst_rtp_meshwave_pay_handle_buffer);
  base_class->sink_event = GST_DEBUG_FUNCPTR (gst_rtp_meshwave_pay_sink_event);
  base_class->src_event = GST_DEBUG_FUNCPTR (gst_rtp_meshwave_pay_src_event);

  /**
   * GstRtpMeshwavePay:config-interval:
   *
   * Seconds between in-band repeats of the stream header, which go out
   * before the next packet a receiver can start from. 0 sends it only at
   * the start (and on request), -1 before every segment's KEY.
   */
  g_object_class_install_property (gobject_class, PROP_CONFIG_INTERVAL,
      g_param_spec_int ("config-interval", "Config interval",
          "Resend the stream header in-band every this many seconds, before "
          "a sync point (0 = only at the start and on request, "
          "-1 = before every sync point)", -1, 3600, DEFAULT_CONFIG_INTERVAL,
          G_PARAM_READWRITE | G_PARAM_STATIC_STRINGS |
          GST_PARAM_MUTABLE_PLAYING));
  /**
   * GstRtpMeshwavePay:config-in-caps:
   *
   * Also put the stream header, base64, into the caps as `config` (and so
   * into an SDP). Off by default: the topology can be megabytes.
   */
  g_object_class_install_property (gobject_class, PROP_CONFIG_IN_CAPS,
      g_param_spec_boolean ("config-in-caps", "Config in caps",
          "Put the stream header (base64) into the caps as \"config\", for "
          "SDP (it can be large)", DEFAULT_CONFIG_IN_CAPS,
          G_PARAM_READWRITE | G_PARAM_STATIC_STRINGS |
          GST_PARAM_MUTABLE_READY));
  /**
   * GstRtpMeshwavePay:meshwave-stats:
   *
   * Counters: packets-in, rtp-packets, fragmented (meshwave packets cut in
   * several), headers-in (from upstream), header-repeats, header-requests
   * (force-key-unit events) and dropped. (GstRTPBasePayload has its own
   * "stats".)
   */
  gst_mesh_class_install_counters (gobject_class, PROP_STATS,
      "application/x-rtp-meshwave-pay-stats", "Payloader counters", counters);

  gst_element_class_add_static_pad_template (element_class, &sink_template);
  gst_element_class_add_static_pad_template (element_class, &src_template);
  gst_element_class_set_static_metadata (element_class,
      "RTP meshwave payloader", "Codec/Payloader/Network/RTP",
      "Payloads meshwave animated-mesh packets into RTP packets "
      "(X-MESHWAVE, doc/rtp.md)", "meshwave developers");
}

static void
gst_rtp_meshwave_pay_init (GstRtpMeshwavePay * self)
{
  self->config_interval = DEFAULT_CONFIG_INTERVAL;
  self->config_in_caps = DEFAULT_CONFIG_IN_CAPS;
  self->last_header_rt = GST_CLOCK_TIME_NONE;
}
