/**
 * SECTION:element-meshwaveenc
 * @title: meshwaveenc
 * @see_also: meshwavedec, meshwaveparse, meshtestsrc
 *
 * meshwaveenc compresses raw animated-mesh frames (`model/x-raw-mesh`, one
 * frame a buffer) into meshwave packets (`model/x-meshwave`, one packet a
 * buffer) with the meshwave library's wavelet codec. The properties are
 * those of `meshwave encode`.
 *
 * The topology comes from the sticky `meshwave-topology` event, which must
 * arrive before the first frame and match the caps' vertex count. When
 * upstream answers a duration query, the frame count goes into the header.
 *
 * With #GstMeshwaveEnc:segment at 0 the animation is one wavelet tree: the
 * header goes out with the first frame and everything else at EOS. With a
 * segment length, each segment's packets go out as soon as its last frame is
 * in, and the latency query reports the segment's duration on top of
 * upstream's, so that a live pipeline can play the result. Live input with
 * segment 0 would wait for the end of the stream: the encoder warns once,
 * with the latency that gives, and asks for a segment length.
 *
 * Each buffer is one packet. PTS is the time of the packet's first frame
 * and DURATION reaches the end of its last one (0 for the header and the
 * end packet). The header and the segment KEY packets are sync points; the
 * coefficient packets and the end packet are flagged DELTA_UNIT, and the
 * header is flagged HEADER too. The buffer holds either the bare packet
 * (`stream-format=packet`) or the whole `.mwv` record (`stream-format=mwv`),
 * so that `meshwaveenc ! filesink` writes a `.mwv` file: whenever downstream
 * accepts records (a filesink, a tee, a decoder) the encoder writes them,
 * and bare packets only go to a peer that takes nothing else (an RTP
 * payloader). A file written through a tee is thus always valid.
 * Once the header is coded it also goes into the caps as `streamheader`
 * (at most 64 KiB), so that `multifilesink next-file=key-frame` writes
 * segment files that each decode alone and tcpserversink starts every
 * client with it (doc/media.md).
 *
 * A flushing seek upstream (FLUSH_STOP) ends the current stream: the next
 * frame starts a new one, with a new header.
 *
 * With #GstMeshwaveEnc:threads above 1 (0: one per core), segments are
 * coded side by side: a full segment goes to a worker thread and the next
 * one's frames keep coming in meanwhile; its packets are pushed with a
 * later buffer once it is coded, and the rest at EOS. The stream is the
 * same at every thread count.
 *
 * ## Example launch line
 * |[
 * gst-launch-1.0 meshtestsrc pattern=cloth num-buffers=400 ! meshwaveenc ! \
 *     filesink location=cloth.mwv
 * ]| Encodes 16 s of the cloth test scene as one tree into a .mwv file.
 * |[
 * gst-launch-1.0 meshtestsrc is-live=true ! meshwaveenc segment=25 ! \
 *     meshwavedec strategy=play ! meshrender ! videoconvert ! autovideosink
 * ]| Encodes a live simulation in one-second segments and plays it back.
 */
#ifdef HAVE_CONFIG_H
#include "config.h"
#endif

#include <string.h>

#include <gst/gst.h>

#include "meshwave/meshwave.h"

#include "gstmeshcommon.h"
#include "gstmeshelements.h"

GST_DEBUG_CATEGORY_STATIC (gst_meshwave_enc_debug);
#define GST_CAT_DEFAULT gst_meshwave_enc_debug

/* The longest tree the format allows (2^16 + 3 frames): whole-animation
 * mode cuts there, so it bounds the latency of segment=0. */
#define MAX_TREE_FRAMES 65539

/**
 * GstMeshwaveEncProfile:
 * @GST_MESHWAVE_ENC_PROFILE_DEFAULT: range coding with prediction, rate
 *   controlled by #GstMeshwaveEnc:rmse or #GstMeshwaveEnc:bpfv
 * @GST_MESHWAVE_ENC_PROFILE_PAPER: the published chain: threshold, uniform
 *   quantiser, Huffman coding
 */
typedef enum
{
  GST_MESHWAVE_ENC_PROFILE_DEFAULT = MW_PROFILE_DEFAULT,
  GST_MESHWAVE_ENC_PROFILE_PAPER = MW_PROFILE_PAPER
} GstMeshwaveEncProfile;

/**
 * GstMeshwaveEncPrefilter:
 * @GST_MESHWAVE_ENC_PREFILTER_AUTO: the profile's own (default: position,
 *   paper: velocity)
 * @GST_MESHWAVE_ENC_PREFILTER_POSITION: the positions themselves
 * @GST_MESHWAVE_ENC_PREFILTER_VELOCITY: p(k) - p(k-1)
 * @GST_MESHWAVE_ENC_PREFILTER_ACCELERATION: p(k) - 2 p(k-1) + p(k-2)
 */
typedef enum
{
  GST_MESHWAVE_ENC_PREFILTER_AUTO = -1,
  GST_MESHWAVE_ENC_PREFILTER_POSITION = MW_PREFILTER_POSITION,
  GST_MESHWAVE_ENC_PREFILTER_VELOCITY = MW_PREFILTER_VELOCITY,
  GST_MESHWAVE_ENC_PREFILTER_ACCELERATION = MW_PREFILTER_ACCELERATION
} GstMeshwaveEncPrefilter;

/**
 * GstMeshwaveEncOrder:
 * @GST_MESHWAVE_ENC_ORDER_TIME: nodes sorted by first frame, so that frames
 *   complete in order
 * @GST_MESHWAVE_ENC_ORDER_DEPTH_FIRST: the paper's order, depth first over
 *   the tree
 * @GST_MESHWAVE_ENC_ORDER_PROGRESSIVE: coarse to fine over each segment
 */
typedef enum
{
  GST_MESHWAVE_ENC_ORDER_TIME = MW_ORDER_TIME,
  GST_MESHWAVE_ENC_ORDER_DEPTH_FIRST = MW_ORDER_DEPTH_FIRST,
  GST_MESHWAVE_ENC_ORDER_PROGRESSIVE = MW_ORDER_PROGRESSIVE
} GstMeshwaveEncOrder;

#define GST_TYPE_MESHWAVE_ENC_PROFILE (gst_meshwave_enc_profile_get_type ())
#define GST_TYPE_MESHWAVE_ENC_PREFILTER (gst_meshwave_enc_prefilter_get_type ())
#define GST_TYPE_MESHWAVE_ENC_ORDER (gst_meshwave_enc_order_get_type ())

static GType
gst_meshwave_enc_profile_get_type (void)
{
  static GType type = 0;
  static const GEnumValue values[] = {
    {GST_MESHWAVE_ENC_PROFILE_DEFAULT,
        "Range coding with prediction, rate controlled", "default"},
    {GST_MESHWAVE_ENC_PROFILE_PAPER,
        "The published chain: threshold, uniform quantiser, Huffman", "paper"},
    {0, NULL, NULL}
  };

  if (g_once_init_enter (&type)) {
    GType t = g_enum_register_static ("GstMeshwaveEncProfile", values);
    g_once_init_leave (&type, t);
  }
  return type;
}

static GType
gst_meshwave_enc_prefilter_get_type (void)
{
  static GType type = 0;
  static const GEnumValue values[] = {
    {GST_MESHWAVE_ENC_PREFILTER_AUTO,
        "The profile's own (default: position, paper: velocity)", "auto"},
    {GST_MESHWAVE_ENC_PREFILTER_POSITION, "Positions", "position"},
    {GST_MESHWAVE_ENC_PREFILTER_VELOCITY, "Velocity: p(k) - p(k-1)",
        "velocity"},
    {GST_MESHWAVE_ENC_PREFILTER_ACCELERATION,
        "Acceleration: p(k) - 2 p(k-1) + p(k-2)", "acceleration"},
    {0, NULL, NULL}
  };

  if (g_once_init_enter (&type)) {
    GType t = g_enum_register_static ("GstMeshwaveEncPrefilter", values);
    g_once_init_leave (&type, t);
  }
  return type;
}

static GType
gst_meshwave_enc_order_get_type (void)
{
  static GType type = 0;
  static const GEnumValue values[] = {
    {GST_MESHWAVE_ENC_ORDER_TIME,
        "Time: frames complete in order as packets arrive", "time"},
    {GST_MESHWAVE_ENC_ORDER_DEPTH_FIRST,
        "Depth first over the tree (the paper's)", "depth-first"},
    {GST_MESHWAVE_ENC_ORDER_PROGRESSIVE,
        "Progressive: coarse to fine over each segment", "progressive"},
    {0, NULL, NULL}
  };

  if (g_once_init_enter (&type)) {
    GType t = g_enum_register_static ("GstMeshwaveEncOrder", values);
    g_once_init_leave (&type, t);
  }
  return type;
}

#define DEFAULT_RMSE 1e-4
#define DEFAULT_BPFV 0.0
#define DEFAULT_PROFILE GST_MESHWAVE_ENC_PROFILE_DEFAULT
#define DEFAULT_PREFILTER GST_MESHWAVE_ENC_PREFILTER_AUTO
#define DEFAULT_TOLERANCE -1.0
#define DEFAULT_KEEP 0.0
#define DEFAULT_STEP 0.0
#define DEFAULT_ORDER GST_MESHWAVE_ENC_ORDER_TIME
#define DEFAULT_SEGMENT 0
#define DEFAULT_PACKET_SIZE 0

enum
{
  PROP_0,
  PROP_RMSE,
  PROP_BPFV,
  PROP_PROFILE,
  PROP_PREFILTER,
  PROP_TOLERANCE,
  PROP_KEEP,
  PROP_STEP,
  PROP_ORDER,
  PROP_SEGMENT,
  PROP_PACKET_SIZE,
  PROP_EFFORT,
  PROP_LEVELS,
  PROP_UNIFORM_STEPS,
  PROP_THREADS
};

typedef enum
{
  OUT_PACKET,
  OUT_MWV
} OutFormat;

/*
 * A GstElement rather than a GstBaseTransform: packets are not one per
 * frame (whole-animation mode holds every frame until EOS and then pushes
 * them all), the output caps wait for the topology event, and EOS, flushing
 * and the latency query all need their own handling, so generate_output
 * would leave little of GstBaseTransform in use. GstVideoEncoder is tied to
 * video frames and caps.
 */
#define GST_TYPE_MESHWAVE_ENC (gst_meshwave_enc_get_type ())
G_DECLARE_FINAL_TYPE (GstMeshwaveEnc, gst_meshwave_enc, GST, MESHWAVE_ENC,
    GstElement)

struct _GstMeshwaveEnc
{
  GstElement parent;

  GstPad *sinkpad, *srcpad;

  /* properties, with the object lock */
  gdouble rmse, bpfv, tolerance, keep, step;
  GstMeshwaveEncProfile profile;
  GstMeshwaveEncPrefilter prefilter;
  GstMeshwaveEncOrder order;
  guint segment;
  guint packet_size;
  guint effort;
  guint levels;
  gboolean uniform_steps;
  guint threads;

  /* negotiated input, with the stream lock (object lock for the rate,
   * which the latency query reads) */
  gboolean have_caps;
  guint num_vertices, num_triangles;
  gint fps_n, fps_d;
  GstBuffer *triangles;         /* from the topology event */
  guint topo_vertices, topo_triangles;
  OutFormat out_format;
  gboolean src_caps_pending;
  GstClockTime reported_latency;        /* what the last query added */
  gboolean warned_live_tree;    /* live input coded as one tree: said so */

  /* the stream, with the stream lock */
  mw_encoder *enc;
  guint64 frames_in;
  guint64 total_frames;         /* in the header; 0 = unknown */
  gboolean after_flush;         /* a flushing seek: the duration is stale */
  GstClockTime ts_base;         /* PTS of the stream's frame 0 */
  gboolean discont;
  gboolean warned_extra;
  gfloat *scratch;              /* aligned copy of a frame */
};

static const GstMeshField fields[] = {
  {PROP_RMSE, G_STRUCT_OFFSET (GstMeshwaveEnc, rmse)},
  {PROP_BPFV, G_STRUCT_OFFSET (GstMeshwaveEnc, bpfv)},
  {PROP_PROFILE, G_STRUCT_OFFSET (GstMeshwaveEnc, profile)},
  {PROP_PREFILTER, G_STRUCT_OFFSET (GstMeshwaveEnc, prefilter)},
  {PROP_TOLERANCE, G_STRUCT_OFFSET (GstMeshwaveEnc, tolerance)},
  {PROP_KEEP, G_STRUCT_OFFSET (GstMeshwaveEnc, keep)},
  {PROP_STEP, G_STRUCT_OFFSET (GstMeshwaveEnc, step)},
  {PROP_ORDER, G_STRUCT_OFFSET (GstMeshwaveEnc, order)},
  {PROP_SEGMENT, G_STRUCT_OFFSET (GstMeshwaveEnc, segment)},
  {PROP_PACKET_SIZE, G_STRUCT_OFFSET (GstMeshwaveEnc, packet_size)},
  {PROP_EFFORT, G_STRUCT_OFFSET (GstMeshwaveEnc, effort)},
  {PROP_LEVELS, G_STRUCT_OFFSET (GstMeshwaveEnc, levels)},
  {PROP_UNIFORM_STEPS, G_STRUCT_OFFSET (GstMeshwaveEnc, uniform_steps)},
  {PROP_THREADS, G_STRUCT_OFFSET (GstMeshwaveEnc, threads)},
  {0}
};

G_DEFINE_TYPE (GstMeshwaveEnc, gst_meshwave_enc, GST_TYPE_ELEMENT)
GST_ELEMENT_REGISTER_DEFINE (meshwaveenc, "meshwaveenc", GST_RANK_PRIMARY,
    GST_TYPE_MESHWAVE_ENC)

static GstStaticPadTemplate sink_template = GST_STATIC_PAD_TEMPLATE ("sink",
    GST_PAD_SINK,
    GST_PAD_ALWAYS,
    GST_STATIC_CAPS (GST_MESH_RAW_CAPS));

static GstStaticPadTemplate src_template = GST_STATIC_PAD_TEMPLATE ("src",
    GST_PAD_SRC,
    GST_PAD_ALWAYS,
    GST_STATIC_CAPS (GST_MESHWAVE_CAPS ", "
        "stream-format = (string) { packet, mwv }"));

/* Frames per tree, for the latency: the segment, or the whole animation. */
static guint64
tree_frames (GstMeshwaveEnc * self, guint segment)
{
  gint64 dur = -1;
  guint64 frames;
  gint fps_n, fps_d;

  if (segment > 0)
    return segment;
  if (self->enc && self->total_frames > 0)
    return MIN (self->total_frames, MAX_TREE_FRAMES);
  GST_OBJECT_LOCK (self);
  fps_n = self->fps_n;
  fps_d = self->fps_d;
  GST_OBJECT_UNLOCK (self);
  if (fps_n > 0 && gst_pad_peer_query_duration (self->sinkpad,
          GST_FORMAT_TIME, &dur) && dur > 0) {
    frames = gst_mesh_time_frames (fps_n, fps_d, dur);
    if (frames > 0)
      return MIN (frames, MAX_TREE_FRAMES);
  }
  return MAX_TREE_FRAMES;
}

/* The frame rate the latency is computed with: the caps', else a fixed
 * rate upstream offers, else 25/1 (a LATENCY message corrects it once the
 * caps are known). */
static void
latency_rate (GstMeshwaveEnc * self, gint * fps_n, gint * fps_d)
{
  GstCaps *caps;

  GST_OBJECT_LOCK (self);
  *fps_n = self->fps_n;
  *fps_d = self->fps_d;
  GST_OBJECT_UNLOCK (self);
  if (*fps_n > 0)
    return;
  gst_mesh_rate_or_fallback (fps_n, fps_d);
  caps = gst_pad_peer_query_caps (self->sinkpad, NULL);
  if (caps && !gst_caps_is_empty (caps) && !gst_caps_is_any (caps)) {
    const GstStructure *s = gst_caps_get_structure (caps, 0);
    const GValue *v = gst_structure_get_value (s, "framerate");

    if (v && GST_VALUE_HOLDS_FRACTION (v)
        && gst_value_get_fraction_numerator (v) > 0) {
      *fps_n = gst_value_get_fraction_numerator (v);
      *fps_d = gst_value_get_fraction_denominator (v);
    }
  }
  if (caps)
    gst_caps_unref (caps);
}

static GstClockTime
own_latency (GstMeshwaveEnc * self)
{
  guint segment;
  gint fps_n, fps_d;

  GST_OBJECT_LOCK (self);
  segment = self->segment;
  GST_OBJECT_UNLOCK (self);
  latency_rate (self, &fps_n, &fps_d);
  return gst_mesh_frame_time (fps_n, fps_d, tree_frames (self, segment));
}

static void
fill_settings (GstMeshwaveEnc * self, mw_encoder_settings * s)
{
  GST_OBJECT_LOCK (self);
  if (self->profile == GST_MESHWAVE_ENC_PROFILE_PAPER)
    mw_encoder_paper_settings (s);
  else
    mw_encoder_default_settings (s);
  if (self->prefilter != GST_MESHWAVE_ENC_PREFILTER_AUTO)
    s->prefilter = (mw_prefilter) self->prefilter;
  s->order = (mw_order) self->order;
  s->rmse = self->rmse;
  s->bpfv = self->bpfv;
  if (self->tolerance >= 0)
    s->tolerance = self->tolerance;
  if (self->keep > 0)
    s->keep = self->keep;
  if (self->step > 0)
    s->step = self->step;
  s->segment_frames = self->segment;
  s->packet_bytes = self->packet_size;
  s->effort = self->effort;
  s->levels = self->levels;
  s->uniform_steps = self->uniform_steps ? 1 : 0;
  s->threads = self->threads;
  GST_OBJECT_UNLOCK (self);
}

static void
gst_meshwave_enc_close_stream (GstMeshwaveEnc * self)
{
  mw_encoder_close (&self->enc);
  self->frames_in = 0;
  self->total_frames = 0;
  self->ts_base = GST_CLOCK_TIME_NONE;
  self->discont = TRUE;
  self->warned_extra = FALSE;
}

/* Opens the encoder for the stream that the first frame starts. */
static gboolean
gst_meshwave_enc_open_stream (GstMeshwaveEnc * self)
{
  mw_encoder_settings s;
  GstMapInfo map;
  gint64 dur = -1;
  gint fps_n, fps_d;
  int err;

  fill_settings (self, &s);
  if (s.segment_frames == 1) {
    GST_ELEMENT_ERROR (self, LIBRARY, SETTINGS,
        ("A segment needs at least 2 frames"), ("segment=1"));
    return FALSE;
  }
  fps_n = self->fps_n;
  fps_d = self->fps_d;
  gst_mesh_rate_or_fallback (&fps_n, &fps_d);
  s.fps_num = (uint32_t) fps_n;
  s.fps_den = (uint32_t) fps_d;

  /* The frame count goes into the header when upstream knows it (not
   * after a seek: the stream then starts in the middle). */
  s.total_frames = 0;
  if (!self->after_flush) {
    if (gst_pad_peer_query_duration (self->sinkpad, GST_FORMAT_DEFAULT, &dur)
        && dur > 0) {
      s.total_frames = (uint64_t) dur;
    } else if (self->fps_n > 0 && gst_pad_peer_query_duration (self->sinkpad,
            GST_FORMAT_TIME, &dur) && dur > 0) {
      s.total_frames = gst_mesh_time_frames (fps_n, fps_d, dur);
    }
  }

  gst_buffer_map (self->triangles, &map, GST_MAP_READ);
  err = mw_encoder_open (&self->enc, &s, self->num_vertices,
      (const uint32_t *) map.data, self->topo_triangles);
  gst_buffer_unmap (self->triangles, &map);
  if (err != MW_OK) {
    GST_ELEMENT_ERROR (self, LIBRARY, SETTINGS,
        ("Could not start the meshwave encoder"),
        ("mw_encoder_open (%u vertices, %u triangles): %s",
            self->num_vertices, self->topo_triangles, mw_strerror (err)));
    return FALSE;
  }
  self->total_frames = s.total_frames;
  self->frames_in = 0;
  self->discont = TRUE;
  GST_INFO_OBJECT (self, "new stream: %u vertices, %u triangles, %u/%u fps, "
      "%" G_GUINT64_FORMAT " frames, segment %u", self->num_vertices,
      self->topo_triangles, s.fps_num, s.fps_den, s.total_frames,
      s.segment_frames);
  return TRUE;
}

static gboolean
gst_meshwave_enc_send_src_caps (GstMeshwaveEnc * self)
{
  GstCaps *caps;
  gboolean ok;
  gint fps_n = self->fps_n, fps_d = self->fps_d;

  if (!self->src_caps_pending)
    return TRUE;
  gst_mesh_rate_or_fallback (&fps_n, &fps_d);
  self->out_format =
      gst_meshwave_src_wants_mwv (self->srcpad) ? OUT_MWV : OUT_PACKET;
  caps = gst_caps_new_simple (GST_MESHWAVE_MEDIA_TYPE,
      "vertices", G_TYPE_INT, (gint) self->num_vertices,
      "triangles", G_TYPE_INT, (gint) self->num_triangles,
      "framerate", GST_TYPE_FRACTION, fps_n, fps_d,
      "stream-format", G_TYPE_STRING,
      self->out_format == OUT_MWV ? "mwv" : "packet", NULL);
  GST_DEBUG_OBJECT (self, "src caps %" GST_PTR_FORMAT, (gpointer) caps);
  ok = gst_pad_set_caps (self->srcpad, caps);
  gst_caps_unref (caps);
  if (ok)
    self->src_caps_pending = FALSE;
  return ok;
}

/* The caps again, with the header packet as their streamheader. */
static void
gst_meshwave_enc_set_streamheader (GstMeshwaveEnc * self,
    const mw_packet * pkt)
{
  GstCaps *caps = gst_pad_get_current_caps (self->srcpad);

  if (caps == NULL)
    return;
  caps = gst_caps_make_writable (caps);
  gst_meshwave_caps_set_streamheader (caps, pkt->data, pkt->size,
      self->out_format == OUT_MWV);
  gst_pad_set_caps (self->srcpad, caps);
  gst_caps_unref (caps);
}

/* Pushes every packet the encoder has ready. */
static GstFlowReturn
gst_meshwave_enc_push_packets (GstMeshwaveEnc * self)
{
  GstFlowReturn ret = GST_FLOW_OK;
  mw_packet pkt;
  int err;

  if (self->enc == NULL)
    return GST_FLOW_OK;

  while ((err = mw_encoder_get_packet (self->enc, &pkt)) == MW_OK) {
    GstBuffer *buf;
    GstMapInfo map;
    GstClockTime pts, end;
    gint fps_n = self->fps_n, fps_d = self->fps_d;
    GstFlowReturn r;

    gst_mesh_rate_or_fallback (&fps_n, &fps_d);

    if (pkt.size > MW_RECORD_MAX_PAYLOAD) {
      GST_ELEMENT_ERROR (self, STREAM, ENCODE, (NULL),
          ("a packet of %" G_GSIZE_FORMAT " bytes is too large", pkt.size));
      return GST_FLOW_ERROR;
    }
    if (self->out_format == OUT_MWV) {
      buf = gst_buffer_new_allocate (NULL, pkt.size + MW_RECORD_OVERHEAD,
          NULL);
      gst_buffer_map (buf, &map, GST_MAP_WRITE);
      mw_record_write (map.data, pkt.data, pkt.size);
      gst_buffer_unmap (buf, &map);
    } else {
      buf = gst_buffer_new_memdup (pkt.data, pkt.size);
    }

    pts = self->ts_base + gst_mesh_frame_time (fps_n, fps_d, pkt.first_frame);
    if (pkt.type == MW_PACKET_KEY || pkt.type == MW_PACKET_NODES)
      end = self->ts_base + gst_mesh_frame_time (fps_n, fps_d,
          pkt.last_frame + 1);
    else
      end = pts;
    GST_BUFFER_PTS (buf) = pts;
    GST_BUFFER_DTS (buf) = pts;
    GST_BUFFER_DURATION (buf) = end - pts;
    GST_BUFFER_OFFSET (buf) = pkt.first_frame;
    GST_BUFFER_OFFSET_END (buf) = pkt.type == MW_PACKET_KEY
        || pkt.type == MW_PACKET_NODES ? pkt.last_frame + 1 : pkt.first_frame;
    if (pkt.type == MW_PACKET_HEADER) {
      GST_BUFFER_FLAG_SET (buf, GST_BUFFER_FLAG_HEADER);
      gst_meshwave_enc_set_streamheader (self, &pkt);
    }
    if (!pkt.sync)
      GST_BUFFER_FLAG_SET (buf, GST_BUFFER_FLAG_DELTA_UNIT);
    if (self->discont) {
      GST_BUFFER_FLAG_SET (buf, GST_BUFFER_FLAG_DISCONT);
      self->discont = FALSE;
    }
    GST_LOG_OBJECT (self, "packet type %d, segment %u, frames %"
        G_GUINT64_FORMAT "-%" G_GUINT64_FORMAT ", %" G_GSIZE_FORMAT " bytes",
        pkt.type, pkt.segment, pkt.first_frame, pkt.last_frame, pkt.size);

    /* Keep draining the encoder even when downstream refuses: its queue
     * would otherwise only grow. */
    r = gst_pad_push (self->srcpad, buf);
    if (ret == GST_FLOW_OK)
      ret = r;
  }
  if (err != MW_EAGAIN && err != MW_EEOF) {
    GST_ELEMENT_ERROR (self, STREAM, ENCODE, (NULL),
        ("mw_encoder_get_packet: %s", mw_strerror (err)));
    return GST_FLOW_ERROR;
  }
  return ret;
}

/* Ends the current stream: the last segment is coded and pushed. */
static GstFlowReturn
gst_meshwave_enc_drain (GstMeshwaveEnc * self)
{
  GstFlowReturn ret;
  int err;

  if (self->enc == NULL)
    return GST_FLOW_OK;
  err = mw_encoder_finish (self->enc);
  if (err != MW_OK) {
    if (self->total_frames && self->frames_in != self->total_frames)
      GST_ELEMENT_ERROR (self, STREAM, ENCODE,
          ("The stream ended after %" G_GUINT64_FORMAT " frames, but upstream "
              "announced %" G_GUINT64_FORMAT, self->frames_in,
              self->total_frames), ("mw_encoder_finish: %s",
              mw_strerror (err)));
    else
      GST_ELEMENT_ERROR (self, STREAM, ENCODE,
          ("Could not finish the meshwave stream after %" G_GUINT64_FORMAT
              " frames", self->frames_in),
          ("mw_encoder_finish: %s", mw_strerror (err)));
    gst_meshwave_enc_close_stream (self);
    return GST_FLOW_ERROR;
  }
  ret = gst_meshwave_enc_push_packets (self);
  gst_meshwave_enc_close_stream (self);
  return ret;
}

static GstFlowReturn
gst_meshwave_enc_chain (GstPad * pad, GstObject * parent, GstBuffer * buf)
{
  GstMeshwaveEnc *self = GST_MESHWAVE_ENC (parent);
  GstMapInfo map;
  const gfloat *xyz;
  gsize frame_bytes;
  int err;

  if (!self->have_caps) {
    gst_buffer_unref (buf);
    GST_ELEMENT_ERROR (self, CORE, NEGOTIATION, (NULL),
        ("a frame came before the caps"));
    return GST_FLOW_NOT_NEGOTIATED;
  }
  if (self->triangles == NULL) {
    gst_buffer_unref (buf);
    GST_ELEMENT_ERROR (self, STREAM, FORMAT,
        ("No topology before the first frame"),
        ("a \"" GST_MESH_TOPOLOGY_EVENT_NAME "\" event must come before the "
            "first buffer"));
    return GST_FLOW_ERROR;
  }
  if (self->topo_vertices != self->num_vertices
      || self->topo_triangles != self->num_triangles) {
    gst_buffer_unref (buf);
    GST_ELEMENT_ERROR (self, STREAM, FORMAT,
        ("The topology does not match the caps"),
        ("topology: %u vertices, %u triangles; caps: %u vertices, %u "
            "triangles", self->topo_vertices, self->topo_triangles,
            self->num_vertices, self->num_triangles));
    return GST_FLOW_ERROR;
  }

  frame_bytes = (gsize) self->num_vertices * 3 * sizeof (gfloat);
  if (gst_buffer_get_size (buf) != frame_bytes) {
    GST_ELEMENT_ERROR (self, STREAM, FORMAT, (NULL),
        ("a frame of %" G_GSIZE_FORMAT " bytes, expected %" G_GSIZE_FORMAT,
            gst_buffer_get_size (buf), frame_bytes));
    gst_buffer_unref (buf);
    return GST_FLOW_ERROR;
  }

  if (self->enc == NULL) {
    if (!gst_meshwave_enc_send_src_caps (self)) {
      gst_buffer_unref (buf);
      return GST_FLOW_NOT_NEGOTIATED;
    }
    if (!gst_meshwave_enc_open_stream (self)) {
      gst_buffer_unref (buf);
      return GST_FLOW_ERROR;
    }
    self->ts_base = GST_BUFFER_PTS_IS_VALID (buf) ? GST_BUFFER_PTS (buf) : 0;
  }

  if (self->total_frames && self->frames_in >= self->total_frames) {
    if (!self->warned_extra) {
      GST_ELEMENT_WARNING (self, STREAM, ENCODE,
          ("More frames than upstream announced"),
          ("the header says %" G_GUINT64_FORMAT " frames; dropping the rest",
              self->total_frames));
      self->warned_extra = TRUE;
    }
    gst_buffer_unref (buf);
    return GST_FLOW_OK;
  }

  if (!gst_buffer_map (buf, &map, GST_MAP_READ)) {
    gst_buffer_unref (buf);
    return GST_FLOW_ERROR;
  }
  xyz = (const gfloat *) map.data;
  if (((guintptr) map.data) % G_ALIGNOF (gfloat) != 0) {
    if (self->scratch == NULL)
      self->scratch = g_malloc (frame_bytes);
    memcpy (self->scratch, map.data, frame_bytes);
    xyz = self->scratch;
  }
  err = mw_encoder_send_frame (self->enc, xyz);
  gst_buffer_unmap (buf, &map);
  gst_buffer_unref (buf);
  if (err != MW_OK) {
    GST_ELEMENT_ERROR (self, STREAM, ENCODE,
        ("Could not encode frame %" G_GUINT64_FORMAT, self->frames_in),
        ("mw_encoder_send_frame: %s%s", mw_strerror (err),
            err == MW_EINVAL ? " (a coordinate is NaN or infinite)" : ""));
    return GST_FLOW_ERROR;
  }
  self->frames_in++;

  return gst_meshwave_enc_push_packets (self);
}

static gboolean
gst_meshwave_enc_set_caps (GstMeshwaveEnc * self, GstCaps * caps)
{
  guint nv, nt;
  gint fps_n, fps_d, old_n, old_d;

  if (!gst_mesh_caps_parse (caps, &nv, &nt, &fps_n, &fps_d)) {
    gst_mesh_post_caps_error (GST_ELEMENT (self), caps);
    return FALSE;
  }
  if (self->have_caps && (nv != self->num_vertices
          || nt != self->num_triangles || fps_n != self->fps_n
          || fps_d != self->fps_d)) {
    /* A different mesh or rate is a different stream. */
    gst_meshwave_enc_drain (self);
  }
  GST_OBJECT_LOCK (self);
  old_n = self->fps_n;
  old_d = self->fps_d;
  self->num_vertices = nv;
  self->num_triangles = nt;
  self->fps_n = fps_n;
  self->fps_d = fps_d;
  GST_OBJECT_UNLOCK (self);
  self->have_caps = TRUE;
  self->src_caps_pending = TRUE;

  /* The latency depends on the rate: let the pipeline ask again. */
  if (old_n != fps_n || old_d != fps_d)
    gst_element_post_message (GST_ELEMENT (self),
        gst_message_new_latency (GST_OBJECT (self)));
  return gst_meshwave_enc_send_src_caps (self);
}

static gboolean
gst_meshwave_enc_sink_event (GstPad * pad, GstObject * parent,
    GstEvent * event)
{
  GstMeshwaveEnc *self = GST_MESHWAVE_ENC (parent);
  guint nv, nt;
  GstBuffer *tris = NULL;

  switch (GST_EVENT_TYPE (event)) {
    case GST_EVENT_CAPS:{
      GstCaps *caps;
      gboolean ok;

      gst_event_parse_caps (event, &caps);
      ok = gst_meshwave_enc_set_caps (self, caps);
      gst_event_unref (event);
      return ok;
    }
    case GST_EVENT_CUSTOM_DOWNSTREAM_STICKY:
      if (gst_mesh_topology_event_parse (event, &nv, &nt, &tris)) {
        gboolean same = self->triangles != NULL && nv == self->topo_vertices
            && nt == self->topo_triangles
            && gst_buffer_get_size (tris) ==
            gst_buffer_get_size (self->triangles);

        if (same) {
          GstMapInfo map;

          gst_buffer_map (tris, &map, GST_MAP_READ);
          same = gst_buffer_memcmp (self->triangles, 0, map.data,
              map.size) == 0;
          gst_buffer_unmap (tris, &map);
        }
        if (!same) {
          /* A new topology starts a new stream. */
          gst_meshwave_enc_drain (self);
          gst_buffer_replace (&self->triangles, tris);
          self->topo_vertices = nv;
          self->topo_triangles = nt;
        }
        gst_buffer_unref (tris);
        /* The compressed stream carries the topology in its header. */
        gst_event_unref (event);
        return TRUE;
      }
      break;
    case GST_EVENT_EOS:
      gst_meshwave_enc_drain (self);
      break;
    case GST_EVENT_FLUSH_STOP:
      /* Whatever comes next is a new stream, with a new header. */
      gst_meshwave_enc_close_stream (self);
      self->after_flush = TRUE;
      break;
    default:
      break;
  }
  return gst_pad_event_default (pad, parent, event);
}

/* segment=0 on live input: one tree, pushed at the end, so the latency is
 * the longest tree (minutes). Say so once, with the fix. */
static void
gst_meshwave_enc_check_live_tree (GstMeshwaveEnc * self, gboolean live,
    GstClockTime ours)
{
  guint segment;

  GST_OBJECT_LOCK (self);
  segment = self->segment;
  GST_OBJECT_UNLOCK (self);
  if (!live || segment != 0 || self->warned_live_tree)
    return;
  self->warned_live_tree = TRUE;
  GST_ELEMENT_WARNING (self, STREAM, ENCODE,
      ("Live input with segment=0 is coded as one tree, pushed only at the "
          "end: the latency is %" GST_TIME_FORMAT ". Set a segment length "
          "(segment=25 is one second at 25 fps).", GST_TIME_ARGS (ours)),
      (NULL));
}

static gboolean
gst_meshwave_enc_src_query (GstPad * pad, GstObject * parent, GstQuery * query)
{
  GstMeshwaveEnc *self = GST_MESHWAVE_ENC (parent);

  if (GST_QUERY_TYPE (query) == GST_QUERY_LATENCY) {
    gboolean live;
    GstClockTime min, max, ours;

    if (!gst_pad_peer_query (self->sinkpad, query))
      return FALSE;
    gst_query_parse_latency (query, &live, &min, &max);
    ours = own_latency (self);
    gst_meshwave_enc_check_live_tree (self, live, ours);
    GST_DEBUG_OBJECT (self, "upstream latency %" GST_TIME_FORMAT " (live %d),"
        " ours %" GST_TIME_FORMAT, GST_TIME_ARGS (min), live,
        GST_TIME_ARGS (ours));
    min += ours;
    if (GST_CLOCK_TIME_IS_VALID (max))
      max += ours;
    gst_query_set_latency (query, live, min, max);
    self->reported_latency = ours;
    return TRUE;
  }
  return gst_pad_query_default (pad, parent, query);
}

static GstStateChangeReturn
gst_meshwave_enc_change_state (GstElement * element,
    GstStateChange transition)
{
  GstMeshwaveEnc *self = GST_MESHWAVE_ENC (element);
  GstStateChangeReturn ret;

  if (transition == GST_STATE_CHANGE_READY_TO_PAUSED) {
    gst_meshwave_enc_close_stream (self);
    self->after_flush = FALSE;
  }

  ret = GST_ELEMENT_CLASS (gst_meshwave_enc_parent_class)->change_state
      (element, transition);

  if (transition == GST_STATE_CHANGE_PAUSED_TO_READY) {
    gst_meshwave_enc_close_stream (self);
    gst_buffer_replace (&self->triangles, NULL);
    self->have_caps = FALSE;
    GST_OBJECT_LOCK (self);
    self->fps_n = 0;
    self->fps_d = 1;
    GST_OBJECT_UNLOCK (self);
    g_free (self->scratch);
    self->scratch = NULL;
  }
  return ret;
}

static void
gst_meshwave_enc_finalize (GObject * object)
{
  GstMeshwaveEnc *self = GST_MESHWAVE_ENC (object);

  mw_encoder_close (&self->enc);
  gst_buffer_replace (&self->triangles, NULL);
  g_free (self->scratch);
  G_OBJECT_CLASS (gst_meshwave_enc_parent_class)->finalize (object);
}

static void
gst_meshwave_enc_class_init (GstMeshwaveEncClass * klass)
{
  GObjectClass *gobject_class = G_OBJECT_CLASS (klass);
  GstElementClass *element_class = GST_ELEMENT_CLASS (klass);
  const GParamFlags flags = G_PARAM_READWRITE | G_PARAM_STATIC_STRINGS |
      GST_PARAM_MUTABLE_READY;

  GST_DEBUG_CATEGORY_INIT (gst_meshwave_enc_debug, "meshwaveenc", 0,
      "meshwave encoder");

  gst_mesh_class_install_fields (gobject_class, fields);
  gobject_class->finalize = gst_meshwave_enc_finalize;
  element_class->change_state =
      GST_DEBUG_FUNCPTR (gst_meshwave_enc_change_state);

  /**
   * GstMeshwaveEnc:rmse:
   *
   * Target RMS vertex error divided by the bounding-box diagonal (default
   * profile), when #GstMeshwaveEnc:bpfv is 0.
   */
  g_object_class_install_property (gobject_class, PROP_RMSE,
      g_param_spec_double ("rmse", "RMSE",
          "Target RMS error / bounding-box diagonal (default profile)",
          1e-12, MW_RMSE_MAX * (1.0 - DBL_EPSILON), DEFAULT_RMSE, flags));
  /**
   * GstMeshwaveEnc:bpfv:
   *
   * Target bits per vertex per frame instead of #GstMeshwaveEnc:rmse; 0 is
   * off.
   */
  g_object_class_install_property (gobject_class, PROP_BPFV,
      g_param_spec_double ("bpfv", "Bits per vertex-frame",
          "Target bits per vertex per frame instead of rmse (0 = off)",
          0.0, 1024.0, DEFAULT_BPFV, flags));
  /**
   * GstMeshwaveEnc:profile:
   *
   * The coding chain; the other properties default to its settings.
   */
  g_object_class_install_property (gobject_class, PROP_PROFILE,
      g_param_spec_enum ("profile", "Profile", "Coding chain",
          GST_TYPE_MESHWAVE_ENC_PROFILE, DEFAULT_PROFILE, flags));
  /**
   * GstMeshwaveEnc:prefilter:
   *
   * The signal the wavelets transform.
   */
  g_object_class_install_property (gobject_class, PROP_PREFILTER,
      g_param_spec_enum ("prefilter", "Pre-filter",
          "Signal transformed along time", GST_TYPE_MESHWAVE_ENC_PREFILTER,
          DEFAULT_PREFILTER, flags));
  /**
   * GstMeshwaveEnc:tolerance:
   *
   * Paper profile: drop coefficients with |c| below this; negative is not
   * set.
   */
  g_object_class_install_property (gobject_class, PROP_TOLERANCE,
      g_param_spec_double ("tolerance", "Tolerance",
          "Paper profile: drop coefficients with |c| < tolerance "
          "(negative = not set)", -1.0, 1e30, DEFAULT_TOLERANCE, flags));
  /**
   * GstMeshwaveEnc:keep:
   *
   * Paper profile: the fraction of coefficients kept; 0 is the profile's
   * (10 %).
   */
  g_object_class_install_property (gobject_class, PROP_KEEP,
      g_param_spec_double ("keep", "Keep",
          "Paper profile: fraction of coefficients kept (0 = the profile's)",
          0.0, MW_KEEP_MAX, DEFAULT_KEEP, flags));
  /**
   * GstMeshwaveEnc:step:
   *
   * Paper profile: the quantiser step; 0 derives it from the threshold.
   */
  g_object_class_install_property (gobject_class, PROP_STEP,
      g_param_spec_double ("step", "Step",
          "Paper profile: quantiser step (0 = from the threshold)",
          0.0, 1e30, DEFAULT_STEP, flags));
  /**
   * GstMeshwaveEnc:order:
   *
   * The order the wavelet nodes are sent in.
   */
  g_object_class_install_property (gobject_class, PROP_ORDER,
      g_param_spec_enum ("order", "Order", "Order of the nodes in the stream",
          GST_TYPE_MESHWAVE_ENC_ORDER, DEFAULT_ORDER, flags));
  /**
   * GstMeshwaveEnc:segment:
   *
   * Frames per independent tree (a sync point for seeking and recovery);
   * 0 codes the whole animation as one tree, pushed at EOS. 1 is not
   * valid. With #GstMeshwaveEnc:levels 0 and the default profile the
   * encoder may also cut a tree where the motion comes to rest, which
   * codes it smaller (doc/codec.md): this is then the longest a tree is.
   */
  g_object_class_install_property (gobject_class, PROP_SEGMENT,
      g_param_spec_uint ("segment", "Segment",
          "Frames per independent tree (0 = the whole animation, pushed at "
          "EOS; at least 2 otherwise)", 0, MW_SEGMENT_FRAMES_MAX,
          DEFAULT_SEGMENT, flags));
  /**
   * GstMeshwaveEnc:packet-size:
   *
   * The packet size the encoder aims for, in bytes; 0 is the library's
   * default: about 16 packets a segment, between 1400 bytes and 64 KiB
   * (rtpmeshwavepay asks upstream for MTU-sized ones).
   */
  g_object_class_install_property (gobject_class, PROP_PACKET_SIZE,
      g_param_spec_uint ("packet-size", "Packet size",
          "Aim for packets of about this many bytes (0 = about 16 a segment, "
          "1400 B to 64 KiB)", 0,
          MW_RECORD_MAX_PAYLOAD, DEFAULT_PACKET_SIZE, flags));
  /**
   * GstMeshwaveEnc:effort:
   *
   * How hard the default profile works for size at the error asked: 0
   * rounds every coefficient to nearest (fastest); 1 rounds a value toward
   * the coder's prediction where that saves more bits than it costs error,
   * about 5% smaller at the same rmse for about half the encoding speed.
   */
  g_object_class_install_property (gobject_class, PROP_EFFORT,
      g_param_spec_uint ("effort", "Effort",
          "0: round coefficients to nearest (fastest); 1: trade error for "
          "bits value by value (about 5% smaller, half the speed)", 0,
          MW_EFFORT_MAX, 0, flags));
  /**
   * GstMeshwaveEnc:levels:
   *
   * Wavelet levels of each segment's transform. A node's support spans
   * about 2^(levels + 2) frames, and a frame is complete once every node
   * reaching it has arrived, so fewer levels let a receiver play sooner
   * after the bytes arrive. 0 takes the profile's: the default profile
   * measures each segment and picks 1 to 3, whichever codes it smallest
   * (deep for motion smooth over long spans, shallow for captured motion;
   * 3 with a bpfv target), the paper profile all 16, as published.
   */
  g_object_class_install_property (gobject_class, PROP_LEVELS,
      g_param_spec_uint ("levels", "Levels",
          "Wavelet levels per segment (0 = the profile's: default chosen "
          "per segment, 1 to 3; paper 16, all); fewer make frames complete "
          "sooner", 0, MW_MAX_LEVELS, 0,
          flags));
  /**
   * GstMeshwaveEnc:uniform-steps:
   *
   * Keep one quantiser step for a whole segment. By default (time order,
   * rmse mode) the step varies along time: coarser where the motion is
   * busy, finer where the surface is calm, which reaches the same overall
   * error in fewer bytes when the motion comes and goes (a cloth that
   * falls and settles: 14% fewer at rmse 5e-4) and leaves it alone when it
   * does not. One step gives every stretch of time the same error.
   */
  g_object_class_install_property (gobject_class, PROP_UNIFORM_STEPS,
      g_param_spec_boolean ("uniform-steps", "Uniform steps",
          "One quantiser step a segment instead of coarser where the motion "
          "is busy and finer where it is calm", FALSE, flags));
  /**
   * GstMeshwaveEnc:threads:
   *
   * Threads coding segments side by side: 0 takes one per core, 1 codes
   * each segment in the streaming thread when its last frame arrives. The
   * stream is the same at every count. With more than one, a segment is
   * coded while the next one's frames come in, and its packets are pushed
   * with a later buffer once it is coded (all of them at EOS); with
   * segment 0 there is one segment, coded by one thread.
   */
  g_object_class_install_property (gobject_class, PROP_THREADS,
      g_param_spec_uint ("threads", "Threads",
          "Threads coding segments side by side (0 = one per core); the "
          "stream is the same at every count", 0, MW_THREADS_MAX, 1, flags));

  gst_element_class_add_static_pad_template (element_class, &sink_template);
  gst_element_class_add_static_pad_template (element_class, &src_template);
  gst_element_class_set_static_metadata (element_class,
      "meshwave encoder", "Codec/Encoder/Mesh",
      "Compresses animated meshes with the meshwave streaming wavelet codec",
      "meshwave developers");

  gst_type_mark_as_plugin_api (GST_TYPE_MESHWAVE_ENC_PROFILE, 0);
  gst_type_mark_as_plugin_api (GST_TYPE_MESHWAVE_ENC_PREFILTER, 0);
  gst_type_mark_as_plugin_api (GST_TYPE_MESHWAVE_ENC_ORDER, 0);
}

static void
gst_meshwave_enc_init (GstMeshwaveEnc * self)
{
  self->sinkpad = gst_pad_new_from_static_template (&sink_template, "sink");
  gst_pad_set_chain_function (self->sinkpad,
      GST_DEBUG_FUNCPTR (gst_meshwave_enc_chain));
  gst_pad_set_event_function (self->sinkpad,
      GST_DEBUG_FUNCPTR (gst_meshwave_enc_sink_event));
  gst_element_add_pad (GST_ELEMENT (self), self->sinkpad);

  self->srcpad = gst_pad_new_from_static_template (&src_template, "src");
  gst_pad_set_query_function (self->srcpad,
      GST_DEBUG_FUNCPTR (gst_meshwave_enc_src_query));
  gst_pad_use_fixed_caps (self->srcpad);
  gst_element_add_pad (GST_ELEMENT (self), self->srcpad);

  self->rmse = DEFAULT_RMSE;
  self->bpfv = DEFAULT_BPFV;
  self->profile = DEFAULT_PROFILE;
  self->prefilter = DEFAULT_PREFILTER;
  self->tolerance = DEFAULT_TOLERANCE;
  self->keep = DEFAULT_KEEP;
  self->step = DEFAULT_STEP;
  self->order = DEFAULT_ORDER;
  self->segment = DEFAULT_SEGMENT;
  self->packet_size = DEFAULT_PACKET_SIZE;
  self->threads = 1;
  self->fps_n = 0;
  self->fps_d = 1;
  self->ts_base = GST_CLOCK_TIME_NONE;
  self->discont = TRUE;
  self->reported_latency = 0;
}
