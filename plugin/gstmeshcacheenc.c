/**
 * SECTION:element-meshcacheenc
 * @title: meshcacheenc
 * @see_also: meshcacheparse, filesink
 *
 * meshcacheenc writes raw mesh frames (`model/x-raw-mesh`) as a point cache:
 * PC2 (POINTCACHE2, little-endian, the default) or MDD (big-endian, with a
 * time per frame), for filesink. Point caches hold positions only; set
 * #GstMeshCacheEnc:topology-location to also write the triangles (from the
 * `meshwave-topology` event) and the first frame as an OBJ beside it.
 *
 * The frame count lives in the header, before the frames:
 *
 * - PC2: the header is written first, with the count that the upstream
 *   duration gives (0 when unknown). At EOS, if the count differs, a BYTES
 *   segment event seeks back and the header is written again with the real
 *   count, as wavenc does. A downstream that cannot seek (a pipe, appsink)
 *   keeps the first header: it is right whenever upstream knew its duration
 *   (meshtestsrc num-buffers=N, meshcacheparse), and a WARNING is posted
 *   when it turns out wrong.
 * - MDD: its header grows with the count (one time per frame), so it cannot
 *   be patched in place. When the upstream duration gives the count, frames
 *   stream straight through; otherwise meshcacheenc holds the frames in
 *   memory (12 bytes per vertex per frame) until EOS. A count that turns out
 *   wrong in the first case posts a WARNING.
 *
 * MDD times are frame number over the frame rate, from 0 (from the buffer
 * timestamps when the rate is 0/1). PC2 startFrame and sampleRate come from
 * #GstMeshCacheEnc:start-frame and #GstMeshCacheEnc:sample-rate.
 *
 * A flushing seek upstream starts the file over (filesink truncates it on
 * FLUSH_STOP).
 *
 * ## Example launch line
 * |[
 * gst-launch-1.0 meshtestsrc num-buffers=400 ! meshcacheenc ! filesink location=cloth.pc2
 * ]| Writes 400 frames of the cloth drape as PC2.
 * |[
 * gst-launch-1.0 filesrc location=cow.pc2 ! meshcacheparse topology-location=cow.obj ! \
 *     meshcacheenc format=mdd topology-location=cow-copy.obj ! filesink location=cow.mdd
 * ]| Converts PC2 to MDD and writes the topology beside it.
 */
#ifdef HAVE_CONFIG_H
#include "config.h"
#endif

#include <string.h>

#include <gst/gst.h>

#include "meshwave/meshwave.h"
#include "meshwave/meshio.h"

#include "gstmeshcommon.h"
#include "gstmeshelements.h"

GST_DEBUG_CATEGORY_STATIC (gst_mesh_cache_enc_debug);
#define GST_CAT_DEFAULT gst_mesh_cache_enc_debug

/**
 * GstMeshCacheEncFormat:
 * @GST_MESH_CACHE_ENC_PC2: POINTCACHE2 (little-endian)
 * @GST_MESH_CACHE_ENC_MDD: MDD (big-endian)
 *
 * The point-cache format meshcacheenc writes.
 */
typedef enum
{
  GST_MESH_CACHE_ENC_PC2,
  GST_MESH_CACHE_ENC_MDD
} GstMeshCacheEncFormat;

#define GST_TYPE_MESH_CACHE_ENC_FORMAT (gst_mesh_cache_enc_format_get_type ())
static GType gst_mesh_cache_enc_format_get_type (void);

static GType
gst_mesh_cache_enc_format_get_type (void)
{
  static GType type = 0;
  static const GEnumValue values[] = {
    {GST_MESH_CACHE_ENC_PC2, "PC2 (POINTCACHE2)", "pc2"},
    {GST_MESH_CACHE_ENC_MDD, "MDD", "mdd"},
    {0, NULL, NULL}
  };

  if (g_once_init_enter (&type)) {
    GType t = g_enum_register_static ("GstMeshCacheEncFormat", values);
    g_once_init_leave (&type, t);
  }
  return type;
}

#define DEFAULT_FORMAT GST_MESH_CACHE_ENC_PC2
#define DEFAULT_START_FRAME 0.0f
#define DEFAULT_SAMPLE_RATE 1.0f
#define HEADER_MAX 32

enum
{
  PROP_0,
  PROP_FORMAT,
  PROP_TOPOLOGY_LOCATION,
  PROP_START_FRAME,
  PROP_SAMPLE_RATE
};

#define GST_TYPE_MESH_CACHE_ENC (gst_mesh_cache_enc_get_type ())
G_DECLARE_FINAL_TYPE (GstMeshCacheEnc, gst_mesh_cache_enc, GST,
    MESH_CACHE_ENC, GstElement)

struct _GstMeshCacheEnc
{
  GstElement parent;

  GstPad *sinkpad;
  GstPad *srcpad;

  /* properties, with the object lock */
  GstMeshCacheEncFormat format;
  gchar *topology_location;
  gfloat start_frame;
  gfloat sample_rate;

  /* stream state, with the stream lock */
  gboolean configured;
  GstMeshCacheEncFormat out_format;     /* latched at the first caps */
  guint num_vertices;
  gint fps_n, fps_d;
  guint topo_triangles;
  guint32 *triangles;
  gboolean topology_written;

  gboolean started;             /* segment and first header pushed */
  gboolean buffering;           /* MDD with an unknown count */
  guint64 header_frames;        /* the count in the header written */
  guint64 frames;               /* frames taken */
  guint64 offset;               /* bytes pushed */
  GQueue pending;               /* MDD frames held until EOS */
  GArray *times;                /* their times (gfloat) */
};

static const GstMeshField fields[] = {
  {PROP_FORMAT, G_STRUCT_OFFSET (GstMeshCacheEnc, format)},
  {PROP_TOPOLOGY_LOCATION, G_STRUCT_OFFSET (GstMeshCacheEnc,
          topology_location)},
  {PROP_START_FRAME, G_STRUCT_OFFSET (GstMeshCacheEnc, start_frame)},
  {PROP_SAMPLE_RATE, G_STRUCT_OFFSET (GstMeshCacheEnc, sample_rate)},
  {0}
};

G_DEFINE_TYPE (GstMeshCacheEnc, gst_mesh_cache_enc, GST_TYPE_ELEMENT)
GST_ELEMENT_REGISTER_DEFINE (meshcacheenc, "meshcacheenc", GST_RANK_PRIMARY,
    GST_TYPE_MESH_CACHE_ENC)

static GstStaticPadTemplate sink_template = GST_STATIC_PAD_TEMPLATE ("sink",
    GST_PAD_SINK,
    GST_PAD_ALWAYS,
    GST_STATIC_CAPS (GST_MESH_RAW_CAPS));

static GstStaticPadTemplate src_template = GST_STATIC_PAD_TEMPLATE ("src",
    GST_PAD_SRC,
    GST_PAD_ALWAYS,
    GST_STATIC_CAPS ("application/x-pc2; application/x-mdd"));

static void
gst_mesh_cache_enc_clear_pending (GstMeshCacheEnc * self)
{
  g_queue_clear_full (&self->pending, (GDestroyNotify) gst_buffer_unref);
  if (self->times)
    g_array_set_size (self->times, 0);
}

/* Forgets the file written so far (a new file follows), keeps the caps. */
static void
gst_mesh_cache_enc_restart (GstMeshCacheEnc * self)
{
  gst_mesh_cache_enc_clear_pending (self);
  self->started = FALSE;
  self->buffering = FALSE;
  self->header_frames = 0;
  self->frames = 0;
  self->offset = 0;
  self->topology_written = FALSE;
}

static void
gst_mesh_cache_enc_reset (GstMeshCacheEnc * self)
{
  gst_mesh_cache_enc_restart (self);
  self->configured = FALSE;
  self->num_vertices = 0;
  self->fps_n = 0;
  self->fps_d = 1;
  self->topo_triangles = 0;
  g_clear_pointer (&self->triangles, g_free);
}

static gfloat
gst_mesh_cache_enc_frame_seconds (GstMeshCacheEnc * self, guint64 frame,
    GstClockTime pts)
{
  if (self->fps_n > 0)
    return (gfloat) ((gdouble) frame * self->fps_d / self->fps_n);
  return GST_CLOCK_TIME_IS_VALID (pts) ? (gfloat) ((gdouble) pts / GST_SECOND)
      : 0.0f;
}

static GstFlowReturn
gst_mesh_cache_enc_push (GstMeshCacheEnc * self, GstBuffer * buf)
{
  gsize size = gst_buffer_get_size (buf);

  GST_BUFFER_PTS (buf) = GST_CLOCK_TIME_NONE;
  GST_BUFFER_DTS (buf) = GST_CLOCK_TIME_NONE;
  GST_BUFFER_DURATION (buf) = GST_CLOCK_TIME_NONE;
  GST_BUFFER_OFFSET (buf) = self->offset;
  GST_BUFFER_OFFSET_END (buf) = self->offset + size;
  self->offset += size;
  return gst_pad_push (self->srcpad, buf);
}

/* A header for count frames; MDD times are generated for frames 0..count-1
 * unless times (count entries) is given. */
static GstBuffer *
gst_mesh_cache_enc_header (GstMeshCacheEnc * self, guint64 count,
    const gfloat * times)
{
  guint8 head[HEADER_MAX];
  GstBuffer *buf;
  gsize n;

  if (self->out_format == GST_MESH_CACHE_ENC_PC2) {
    gfloat start_frame, sample_rate;

    GST_OBJECT_LOCK (self);
    start_frame = self->start_frame;
    sample_rate = self->sample_rate;
    GST_OBJECT_UNLOCK (self);
    n = mw_pc2_write_header (head, self->num_vertices, (uint32_t) count,
        start_frame, sample_rate);
    return gst_buffer_new_memdup (head, n);
  } else {
    GstMapInfo map;
    guint64 i;

    n = mw_mdd_write_header (head, self->num_vertices, (uint32_t) count);
    buf = gst_buffer_new_allocate (NULL, n + count * 4, NULL);
    gst_buffer_map (buf, &map, GST_MAP_WRITE);
    memcpy (map.data, head, n);
    for (i = 0; i < count; i++) {
      gfloat t = times ? times[i] :
          gst_mesh_cache_enc_frame_seconds (self, i, GST_CLOCK_TIME_NONE);
      GST_WRITE_FLOAT_BE (map.data + n + 4 * i, t);
    }
    gst_buffer_unmap (buf, &map);
    return buf;
  }
}

static gboolean
gst_mesh_cache_enc_downstream_seekable (GstMeshCacheEnc * self)
{
  GstQuery *q = gst_query_new_seeking (GST_FORMAT_BYTES);
  gboolean seekable = FALSE;

  if (gst_pad_peer_query (self->srcpad, q))
    gst_query_parse_seeking (q, NULL, &seekable, NULL, NULL);
  gst_query_unref (q);
  return seekable;
}

static void
gst_mesh_cache_enc_push_segment (GstMeshCacheEnc * self, guint64 start)
{
  GstSegment segment;

  gst_segment_init (&segment, GST_FORMAT_BYTES);
  segment.start = start;
  segment.time = start;
  segment.position = start;
  gst_pad_push_event (self->srcpad, gst_event_new_segment (&segment));
}

/* The frame count upstream expects to send, or -1. */
static gint64
gst_mesh_cache_enc_expected_frames (GstMeshCacheEnc * self)
{
  gint64 dur = -1;

  if (self->fps_n <= 0)
    return -1;
  if (!gst_pad_peer_query_duration (self->sinkpad, GST_FORMAT_TIME, &dur)
      || dur <= 0)
    return -1;
  return gst_mesh_time_frames (self->fps_n, self->fps_d, dur);
}

static GstFlowReturn
gst_mesh_cache_enc_write_topology (GstMeshCacheEnc * self,
    const guint8 * frame)
{
  mw_io_error ioerr;
  mw_anim a;
  gchar *location;
  int err;

  GST_OBJECT_LOCK (self);
  location = g_strdup (self->topology_location);
  GST_OBJECT_UNLOCK (self);
  self->topology_written = TRUE;
  if (location == NULL || location[0] == '\0') {
    g_free (location);
    return GST_FLOW_OK;
  }

  if (mw_file_kind_from_path (location) != MW_FILE_OBJ) {
    GST_ELEMENT_ERROR (self, RESOURCE, SETTINGS,
        ("The topology location \"%s\" must name an .obj file.", location),
        (NULL));
    g_free (location);
    return GST_FLOW_ERROR;
  }
  memset (&a, 0, sizeof (a));
  memset (&ioerr, 0, sizeof (ioerr));
  err = mw_anim_alloc (&a, self->num_vertices, 1, self->topo_triangles);
  if (err == MW_OK) {
    mw_cache_frame_to_host (frame, a.positions, self->num_vertices, 0);
    if (self->topo_triangles > 0)
      memcpy (a.triangles, self->triangles,
          (gsize) self->topo_triangles * 3 * sizeof (guint32));
    err = mw_anim_write (&a, location, 0, &ioerr);
  } else {
    g_strlcpy (ioerr.message, mw_strerror (err), sizeof (ioerr.message));
  }
  mw_anim_free (&a);
  if (err != MW_OK) {
    GST_ELEMENT_ERROR (self, RESOURCE, OPEN_WRITE,
        ("Could not write the topology to \"%s\".", location),
        ("%s", ioerr.message));
    g_free (location);
    return GST_FLOW_ERROR;
  }
  GST_DEBUG_OBJECT (self, "wrote topology to %s", location);
  g_free (location);
  return GST_FLOW_OK;
}

static GstFlowReturn
gst_mesh_cache_enc_start_file (GstMeshCacheEnc * self)
{
  gint64 expected = gst_mesh_cache_enc_expected_frames (self);

  gst_mesh_cache_enc_push_segment (self, 0);
  self->started = TRUE;
  self->offset = 0;

  /* An MDD header holds a time per frame: do not trust a duration that
   * would make it huge; hold the frames and count them instead. */
  if (expected > G_MAXUINT32 || (self->out_format == GST_MESH_CACHE_ENC_MDD
          && expected > (1 << 24)))
    expected = -1;
  if (self->out_format == GST_MESH_CACHE_ENC_MDD && expected < 0) {
    GST_DEBUG_OBJECT (self, "frame count unknown: holding MDD frames");
    self->buffering = TRUE;
    return GST_FLOW_OK;
  }
  self->header_frames = expected < 0 ? 0 : (guint64) expected;
  GST_DEBUG_OBJECT (self, "header with %" G_GUINT64_FORMAT " frames",
      self->header_frames);
  return gst_mesh_cache_enc_push (self,
      gst_mesh_cache_enc_header (self, self->header_frames, NULL));
}

static GstFlowReturn
gst_mesh_cache_enc_chain (GstPad * pad, GstObject * parent, GstBuffer * buf)
{
  GstMeshCacheEnc *self = GST_MESH_CACHE_ENC (parent);
  GstFlowReturn ret;
  gsize frame_bytes;

  if (!self->configured) {
    gst_buffer_unref (buf);
    GST_ELEMENT_ERROR (self, CORE, NEGOTIATION, (NULL),
        ("frame before caps"));
    return GST_FLOW_NOT_NEGOTIATED;
  }

  frame_bytes = (gsize) self->num_vertices * 12;
  if (gst_buffer_get_size (buf) != frame_bytes) {
    GST_ELEMENT_ERROR (self, STREAM, FORMAT,
        ("Frame %" G_GUINT64_FORMAT " has %" G_GSIZE_FORMAT " bytes, "
            "%u vertices need %" G_GSIZE_FORMAT ".", self->frames,
            gst_buffer_get_size (buf), self->num_vertices, frame_bytes),
        (NULL));
    gst_buffer_unref (buf);
    return GST_FLOW_ERROR;
  }
  if (self->frames >= G_MAXUINT32) {
    gst_buffer_unref (buf);
    GST_ELEMENT_ERROR (self, STREAM, TOO_LAZY, (NULL),
        ("a point cache holds at most 2^32 - 1 frames"));
    return GST_FLOW_ERROR;
  }

  if (!self->started) {
    ret = gst_mesh_cache_enc_start_file (self);
    if (ret != GST_FLOW_OK) {
      gst_buffer_unref (buf);
      return ret;
    }
  }

  if (!self->topology_written) {
    GstMapInfo map;

    gst_buffer_map (buf, &map, GST_MAP_READ);
    ret = gst_mesh_cache_enc_write_topology (self, map.data);
    gst_buffer_unmap (buf, &map);
    if (ret != GST_FLOW_OK) {
      gst_buffer_unref (buf);
      return ret;
    }
  }

  if (self->out_format == GST_MESH_CACHE_ENC_PC2) {
    /* model/x-raw-mesh is F32LE, as PC2 is: the bytes go through. */
    buf = gst_buffer_make_writable (buf);
  } else {
    GstMapInfo in, out;
    GstBuffer *be;
    gsize i;

    be = gst_buffer_new_allocate (NULL, frame_bytes, NULL);
    gst_buffer_map (buf, &in, GST_MAP_READ);
    gst_buffer_map (be, &out, GST_MAP_WRITE);
    for (i = 0; i < frame_bytes; i += 4)
      GST_WRITE_UINT32_BE (out.data + i, GST_READ_UINT32_LE (in.data + i));
    gst_buffer_unmap (be, &out);
    gst_buffer_unmap (buf, &in);

    if (self->buffering) {
      gfloat t = gst_mesh_cache_enc_frame_seconds (self, self->frames,
          GST_BUFFER_PTS (buf));

      g_array_append_val (self->times, t);
      g_queue_push_tail (&self->pending, be);
      gst_buffer_unref (buf);
      self->frames++;
      return GST_FLOW_OK;
    }
    gst_buffer_unref (buf);
    buf = be;
  }

  self->frames++;
  return gst_mesh_cache_enc_push (self, buf);
}

/* At EOS: make the header tell the truth. */
static void
gst_mesh_cache_enc_finish (GstMeshCacheEnc * self)
{
  GstFlowReturn ret = GST_FLOW_OK;
  GstBuffer *buf;

  if (!self->configured)
    return;
  if (!self->started) {
    /* No frame at all: still a valid, empty PC2. */
    gst_mesh_cache_enc_push_segment (self, 0);
    self->started = TRUE;
    if (self->out_format == GST_MESH_CACHE_ENC_MDD)
      self->buffering = TRUE;
    else
      ret = gst_mesh_cache_enc_push (self, gst_mesh_cache_enc_header (self, 0,
              NULL));
  }

  if (self->buffering) {
    ret = gst_mesh_cache_enc_push (self, gst_mesh_cache_enc_header (self,
            self->frames, (const gfloat *) self->times->data));
    while (ret == GST_FLOW_OK && (buf = g_queue_pop_head (&self->pending)))
      ret = gst_mesh_cache_enc_push (self, buf);
    gst_mesh_cache_enc_clear_pending (self);
    self->header_frames = self->frames;
    self->buffering = FALSE;
  }
  if (ret != GST_FLOW_OK) {
    GST_DEBUG_OBJECT (self, "push at EOS: %s", gst_flow_get_name (ret));
    return;
  }
  if (self->header_frames == self->frames)
    return;

  if (self->out_format == GST_MESH_CACHE_ENC_PC2
      && gst_mesh_cache_enc_downstream_seekable (self)) {
    GST_DEBUG_OBJECT (self, "rewriting the header: %" G_GUINT64_FORMAT
        " frames", self->frames);
    gst_mesh_cache_enc_push_segment (self, 0);
    self->offset = 0;
    ret = gst_mesh_cache_enc_push (self,
        gst_mesh_cache_enc_header (self, self->frames, NULL));
    if (ret == GST_FLOW_OK) {
      self->header_frames = self->frames;
      return;
    }
  }
  GST_ELEMENT_WARNING (self, STREAM, MUX,
      ("The point-cache header announces %" G_GUINT64_FORMAT " frames but %"
          G_GUINT64_FORMAT " were written.", self->header_frames,
          self->frames),
      ("%s", self->out_format == GST_MESH_CACHE_ENC_PC2 ?
          "downstream cannot seek back to rewrite the header" :
          "an MDD header cannot be rewritten in place; the upstream "
          "duration was wrong"));
}

static gboolean
gst_mesh_cache_enc_set_caps (GstMeshCacheEnc * self, GstCaps * caps)
{
  GstCaps *out;
  guint nv, nt;
  gint fps_n, fps_d;
  gboolean ok;

  if (!gst_mesh_caps_parse (caps, &nv, &nt, &fps_n, &fps_d)) {
    gst_mesh_post_caps_error (GST_ELEMENT (self), caps);
    return FALSE;
  }
  if (self->configured) {
    if (nv != self->num_vertices) {
      GST_ELEMENT_ERROR (self, CORE, NEGOTIATION,
          ("The vertex count changed from %u to %u within the stream.",
              self->num_vertices, nv), (NULL));
      return FALSE;
    }
    self->fps_n = fps_n;
    self->fps_d = fps_d;
    return TRUE;
  }

  GST_OBJECT_LOCK (self);
  self->out_format = self->format;
  GST_OBJECT_UNLOCK (self);
  self->num_vertices = nv;
  self->fps_n = fps_n;
  self->fps_d = fps_d;

  out = gst_caps_new_empty_simple (self->out_format == GST_MESH_CACHE_ENC_PC2 ?
      "application/x-pc2" : "application/x-mdd");
  ok = gst_pad_set_caps (self->srcpad, out);
  gst_caps_unref (out);
  if (!ok)
    return FALSE;
  self->configured = TRUE;
  return TRUE;
}

static gboolean
gst_mesh_cache_enc_sink_event (GstPad * pad, GstObject * parent,
    GstEvent * event)
{
  GstMeshCacheEnc *self = GST_MESH_CACHE_ENC (parent);
  GstBuffer *tri;
  guint nv, nt;

  switch (GST_EVENT_TYPE (event)) {
    case GST_EVENT_CAPS:{
      GstCaps *caps;
      gboolean ok;

      gst_event_parse_caps (event, &caps);
      ok = gst_mesh_cache_enc_set_caps (self, caps);
      gst_event_unref (event);
      return ok;
    }
    case GST_EVENT_SEGMENT:
      /* We send BYTES segments of our own. */
      gst_event_unref (event);
      return TRUE;
    case GST_EVENT_CUSTOM_DOWNSTREAM_STICKY:
      if (gst_mesh_topology_event_parse (event, &nv, &nt, &tri)) {
        /* Nothing goes into a point cache; kept for topology-location. */
        g_free (self->triangles);
        self->triangles = NULL;
        self->topo_triangles = nt;
        if (nt > 0) {
          self->triangles = g_new (guint32, (gsize) nt * 3);
          gst_buffer_extract (tri, 0, self->triangles,
              (gsize) nt * 3 * sizeof (guint32));
        }
        gst_buffer_unref (tri);
        gst_event_unref (event);
        return TRUE;
      }
      break;
    case GST_EVENT_FLUSH_STOP:
      gst_mesh_cache_enc_restart (self);
      break;
    case GST_EVENT_EOS:
      gst_mesh_cache_enc_finish (self);
      break;
    default:
      break;
  }
  return gst_pad_event_default (pad, parent, event);
}

static GstStateChangeReturn
gst_mesh_cache_enc_change_state (GstElement * element,
    GstStateChange transition)
{
  GstMeshCacheEnc *self = GST_MESH_CACHE_ENC (element);
  GstStateChangeReturn ret;

  if (transition == GST_STATE_CHANGE_READY_TO_PAUSED)
    gst_mesh_cache_enc_reset (self);

  ret = GST_ELEMENT_CLASS (gst_mesh_cache_enc_parent_class)->change_state
      (element, transition);

  if (transition == GST_STATE_CHANGE_PAUSED_TO_READY)
    gst_mesh_cache_enc_reset (self);
  return ret;
}

static void
gst_mesh_cache_enc_finalize (GObject * object)
{
  GstMeshCacheEnc *self = GST_MESH_CACHE_ENC (object);

  gst_mesh_cache_enc_reset (self);
  g_array_unref (self->times);
  g_free (self->topology_location);
  G_OBJECT_CLASS (gst_mesh_cache_enc_parent_class)->finalize (object);
}

static void
gst_mesh_cache_enc_class_init (GstMeshCacheEncClass * klass)
{
  GObjectClass *gobject_class = G_OBJECT_CLASS (klass);
  GstElementClass *element_class = GST_ELEMENT_CLASS (klass);

  GST_DEBUG_CATEGORY_INIT (gst_mesh_cache_enc_debug, "meshcacheenc", 0,
      "PC2 / MDD point-cache writer");

  gst_mesh_class_install_fields (gobject_class, fields);
  gobject_class->finalize = gst_mesh_cache_enc_finalize;

  /**
   * GstMeshCacheEnc:format:
   *
   * The point-cache format to write.
   */
  g_object_class_install_property (gobject_class, PROP_FORMAT,
      g_param_spec_enum ("format", "Format", "Point-cache format to write",
          GST_TYPE_MESH_CACHE_ENC_FORMAT, DEFAULT_FORMAT,
          G_PARAM_READWRITE | G_PARAM_STATIC_STRINGS |
          GST_PARAM_MUTABLE_READY));
  /**
   * GstMeshCacheEnc:topology-location:
   *
   * Where to write the topology and the first frame as an OBJ (the name
   * must end in .obj). Unset: no OBJ is written.
   */
  g_object_class_install_property (gobject_class, PROP_TOPOLOGY_LOCATION,
      g_param_spec_string ("topology-location", "Topology location",
          "OBJ file to write the topology and first frame to (unset: none)",
          NULL,
          G_PARAM_READWRITE | G_PARAM_STATIC_STRINGS |
          GST_PARAM_MUTABLE_READY));
  /**
   * GstMeshCacheEnc:start-frame:
   *
   * The PC2 header's startFrame field.
   */
  g_object_class_install_property (gobject_class, PROP_START_FRAME,
      g_param_spec_float ("start-frame", "Start frame",
          "PC2 header startFrame", -G_MAXFLOAT, G_MAXFLOAT,
          DEFAULT_START_FRAME,
          G_PARAM_READWRITE | G_PARAM_STATIC_STRINGS |
          GST_PARAM_MUTABLE_READY));
  /**
   * GstMeshCacheEnc:sample-rate:
   *
   * The PC2 header's sampleRate field: the step between samples, in
   * frames (1 for every frame).
   */
  g_object_class_install_property (gobject_class, PROP_SAMPLE_RATE,
      g_param_spec_float ("sample-rate", "Sample rate",
          "PC2 header sampleRate (frames between samples)", 0.0f, G_MAXFLOAT,
          DEFAULT_SAMPLE_RATE,
          G_PARAM_READWRITE | G_PARAM_STATIC_STRINGS |
          GST_PARAM_MUTABLE_READY));

  gst_element_class_set_static_metadata (element_class,
      "Point-cache writer", "Codec/Muxer/Mesh",
      "Writes mesh frames as a PC2 or MDD point cache",
      "meshwave developers");
  gst_element_class_add_static_pad_template (element_class, &sink_template);
  gst_element_class_add_static_pad_template (element_class, &src_template);

  element_class->change_state =
      GST_DEBUG_FUNCPTR (gst_mesh_cache_enc_change_state);

  gst_type_mark_as_plugin_api (GST_TYPE_MESH_CACHE_ENC_FORMAT, 0);
}

static void
gst_mesh_cache_enc_init (GstMeshCacheEnc * self)
{
  self->sinkpad = gst_pad_new_from_static_template (&sink_template, "sink");
  gst_pad_set_chain_function (self->sinkpad,
      GST_DEBUG_FUNCPTR (gst_mesh_cache_enc_chain));
  gst_pad_set_event_function (self->sinkpad,
      GST_DEBUG_FUNCPTR (gst_mesh_cache_enc_sink_event));
  gst_element_add_pad (GST_ELEMENT (self), self->sinkpad);

  self->srcpad = gst_pad_new_from_static_template (&src_template, "src");
  gst_pad_use_fixed_caps (self->srcpad);
  gst_element_add_pad (GST_ELEMENT (self), self->srcpad);

  self->format = DEFAULT_FORMAT;
  self->start_frame = DEFAULT_START_FRAME;
  self->sample_rate = DEFAULT_SAMPLE_RATE;
  g_queue_init (&self->pending);
  self->times = g_array_new (FALSE, FALSE, sizeof (gfloat));
  self->fps_d = 1;
}
