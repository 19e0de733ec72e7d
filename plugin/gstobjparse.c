/**
 * SECTION:element-objparse
 * @title: objparse
 * @see_also: meshcacheparse, multifilesrc
 *
 * objparse turns a sequence of Wavefront OBJ files, one file per input
 * buffer, into raw mesh frames (`model/x-raw-mesh`), one frame per OBJ. Such
 * sequences are what many tools export an animation as, and multifilesrc
 * reads them one file a buffer.
 *
 * The first OBJ gives the topology: its faces (polygons are split into
 * fans) are sent downstream as the sticky `meshwave-topology` event after
 * the caps and before the first frame. Every later OBJ must have the same
 * vertex count and the same faces; otherwise objparse posts an ERROR naming
 * the frame. Timestamps count frames at #GstObjParse:framerate from 0;
 * upstream timestamps are ignored.
 *
 * Seeking is not supported: multifilesrc cannot seek either.
 *
 * ## Example launch line
 * |[
 * gst-launch-1.0 multifilesrc location=frames/%04d.obj caps=text/plain ! \
 *     objparse framerate=30/1 ! meshcacheenc ! filesink location=anim.pc2
 * ]| Converts an OBJ sequence to a PC2 point cache (write the topology beside
 * it with meshcacheenc's topology-location).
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

GST_DEBUG_CATEGORY_STATIC (gst_obj_parse_debug);
#define GST_CAT_DEFAULT gst_obj_parse_debug

#define DEFAULT_FPS_N 25
#define DEFAULT_FPS_D 1

enum
{
  PROP_0,
  PROP_FRAMERATE
};

#define GST_TYPE_OBJ_PARSE (gst_obj_parse_get_type ())
G_DECLARE_FINAL_TYPE (GstObjParse, gst_obj_parse, GST, OBJ_PARSE, GstElement)

struct _GstObjParse
{
  GstElement parent;

  GstPad *sinkpad;
  GstPad *srcpad;

  /* property, with the object lock */
  gint prop_fps_n, prop_fps_d;

  /* stream state, with the stream lock */
  gboolean have_topology;
  guint num_vertices;
  guint num_triangles;
  guint32 *triangles;
  gint fps_n, fps_d;
  guint64 frame;                /* number of the next frame */
  gboolean segment_pending;
  guint32 seqnum;
};

static const GstMeshField fields[] = {
  {PROP_FRAMERATE, G_STRUCT_OFFSET (GstObjParse, prop_fps_n)},
  {0}
};

G_DEFINE_TYPE (GstObjParse, gst_obj_parse, GST_TYPE_ELEMENT)
GST_ELEMENT_REGISTER_DEFINE (objparse, "objparse", GST_RANK_NONE,
    GST_TYPE_OBJ_PARSE)

/* multifilesrc sends no caps by default; with caps=text/plain it says so. */
static GstStaticPadTemplate sink_template = GST_STATIC_PAD_TEMPLATE ("sink",
    GST_PAD_SINK,
    GST_PAD_ALWAYS,
    GST_STATIC_CAPS ("text/plain; model/obj; application/octet-stream"));

static GstStaticPadTemplate src_template = GST_STATIC_PAD_TEMPLATE ("src",
    GST_PAD_SRC,
    GST_PAD_ALWAYS,
    GST_STATIC_CAPS (GST_MESH_RAW_CAPS));

static void
gst_obj_parse_reset (GstObjParse * self)
{
  self->have_topology = FALSE;
  self->num_vertices = 0;
  self->num_triangles = 0;
  g_clear_pointer (&self->triangles, g_free);
  self->frame = 0;
  self->segment_pending = TRUE;
  self->seqnum = GST_SEQNUM_INVALID;
}

static GstClockTime
gst_obj_parse_frame_time (GstObjParse * self, guint64 frame)
{
  return gst_mesh_frame_time (self->fps_n, self->fps_d, frame);
}

static void
gst_obj_parse_push_segment (GstObjParse * self)
{
  GstSegment segment;
  GstEvent *ev;

  gst_segment_init (&segment, GST_FORMAT_TIME);
  segment.start = gst_obj_parse_frame_time (self, self->frame);
  segment.time = segment.start;
  segment.position = segment.start;
  ev = gst_event_new_segment (&segment);
  if (self->seqnum != GST_SEQNUM_INVALID)
    gst_event_set_seqnum (ev, self->seqnum);
  gst_pad_push_event (self->srcpad, ev);
  self->segment_pending = FALSE;
}

/* The first frame: caps and topology. */
static gboolean
gst_obj_parse_setup (GstObjParse * self, const mw_anim * a)
{
  GstCaps *caps;
  gboolean ok;

  if (a->num_vertices < 1 || a->num_vertices > GST_MESH_MAX_VERTICES
      || a->num_triangles > GST_MESH_MAX_TRIANGLES) {
    GST_ELEMENT_ERROR (self, STREAM, FORMAT,
        ("OBJ frame 0 has %u vertices and %u triangles, which is out of "
            "range.", a->num_vertices, a->num_triangles), (NULL));
    return FALSE;
  }

  GST_OBJECT_LOCK (self);
  self->fps_n = self->prop_fps_n;
  self->fps_d = self->prop_fps_d;
  GST_OBJECT_UNLOCK (self);

  self->num_vertices = a->num_vertices;
  self->num_triangles = a->num_triangles;
  if (a->num_triangles > 0)
    self->triangles = g_memdup2 (a->triangles,
        (gsize) a->num_triangles * 3 * sizeof (guint32));

  caps = gst_mesh_raw_caps_new (self->num_vertices, self->num_triangles,
      self->fps_n, self->fps_d);
  ok = gst_pad_set_caps (self->srcpad, caps);
  gst_caps_unref (caps);
  if (!ok) {
    GST_ELEMENT_ERROR (self, CORE, NEGOTIATION, (NULL),
        ("downstream refused %u vertices, %u triangles at %d/%d fps",
            self->num_vertices, self->num_triangles, self->fps_n,
            self->fps_d));
    return FALSE;
  }
  gst_pad_push_event (self->srcpad,
      gst_mesh_topology_event_new (self->num_vertices, self->triangles,
          self->num_triangles));
  self->have_topology = TRUE;
  GST_DEBUG_OBJECT (self, "topology: %u vertices, %u triangles",
      self->num_vertices, self->num_triangles);
  return TRUE;
}

static GstFlowReturn
gst_obj_parse_chain (GstPad * pad, GstObject * parent, GstBuffer * inbuf)
{
  GstObjParse *self = GST_OBJ_PARSE (parent);
  GstFlowReturn ret = GST_FLOW_OK;
  GstBuffer *out = NULL;
  GstMapInfo map, omap;
  mw_io_error ioerr;
  mw_anim a;
  gchar name[64];
  int err;

  memset (&a, 0, sizeof (a));
  memset (&ioerr, 0, sizeof (ioerr));
  g_snprintf (name, sizeof (name), "OBJ frame %" G_GUINT64_FORMAT,
      self->frame);

  if (!gst_buffer_map (inbuf, &map, GST_MAP_READ)) {
    gst_buffer_unref (inbuf);
    GST_ELEMENT_ERROR (self, RESOURCE, READ, (NULL), ("could not map"));
    return GST_FLOW_ERROR;
  }
  err = mw_obj_read_memory (&a, (const char *) map.data, map.size, NULL, name,
      &ioerr);
  gst_buffer_unmap (inbuf, &map);
  gst_buffer_unref (inbuf);
  if (err != MW_OK) {
    GST_ELEMENT_ERROR (self, STREAM, DECODE,
        ("Could not parse OBJ frame %" G_GUINT64_FORMAT ".", self->frame),
        ("%s (%s)", ioerr.message, mw_strerror (err)));
    ret = GST_FLOW_ERROR;
    goto done;
  }

  if (!self->have_topology) {
    if (!gst_obj_parse_setup (self, &a)) {
      ret = GST_FLOW_ERROR;
      goto done;
    }
  } else if (a.num_vertices != self->num_vertices) {
    GST_ELEMENT_ERROR (self, STREAM, FORMAT,
        ("OBJ frame %" G_GUINT64_FORMAT " has %u vertices but the first "
            "frame has %u.", self->frame, a.num_vertices, self->num_vertices),
        (NULL));
    ret = GST_FLOW_ERROR;
    goto done;
  } else if (a.num_triangles != self->num_triangles
      || (a.num_triangles > 0 && memcmp (a.triangles, self->triangles,
              (gsize) a.num_triangles * 3 * sizeof (guint32)) != 0)) {
    GST_ELEMENT_ERROR (self, STREAM, FORMAT,
        ("OBJ frame %" G_GUINT64_FORMAT " has different faces from the "
            "first frame (%u triangles, the first has %u).", self->frame,
            a.num_triangles, self->num_triangles), (NULL));
    ret = GST_FLOW_ERROR;
    goto done;
  }

  if (self->segment_pending)
    gst_obj_parse_push_segment (self);

  out = gst_buffer_new_allocate (NULL, (gsize) a.num_vertices * 12, NULL);
  if (out == NULL || !gst_buffer_map (out, &omap, GST_MAP_WRITE)) {
    GST_ELEMENT_ERROR (self, RESOURCE, FAILED, (NULL),
        ("could not allocate a frame"));
    ret = GST_FLOW_ERROR;
    goto done;
  }
  mw_cache_frame_from_host (a.positions, omap.data, a.num_vertices, 0);
  gst_buffer_unmap (out, &omap);

  GST_BUFFER_PTS (out) = gst_obj_parse_frame_time (self, self->frame);
  GST_BUFFER_DURATION (out) = gst_obj_parse_frame_time (self,
      self->frame + 1) - GST_BUFFER_PTS (out);
  GST_BUFFER_OFFSET (out) = self->frame;
  GST_BUFFER_OFFSET_END (out) = self->frame + 1;
  if (self->frame == 0)
    GST_BUFFER_FLAG_SET (out, GST_BUFFER_FLAG_DISCONT);
  self->frame++;

  ret = gst_pad_push (self->srcpad, out);
  out = NULL;

done:
  if (out)
    gst_buffer_unref (out);
  mw_anim_free (&a);
  return ret;
}

static gboolean
gst_obj_parse_sink_event (GstPad * pad, GstObject * parent, GstEvent * event)
{
  GstObjParse *self = GST_OBJ_PARSE (parent);

  switch (GST_EVENT_TYPE (event)) {
    case GST_EVENT_CAPS:
      /* Our caps come from the first OBJ. */
      gst_event_unref (event);
      return TRUE;
    case GST_EVENT_SEGMENT:
      /* Upstream talks in bytes or files; we send a TIME segment of our own
       * before the next frame. */
      self->seqnum = gst_event_get_seqnum (event);
      self->segment_pending = TRUE;
      gst_event_unref (event);
      return TRUE;
    case GST_EVENT_FLUSH_STOP:
      self->segment_pending = TRUE;
      break;
    case GST_EVENT_EOS:
      if (!self->have_topology) {
        GST_ELEMENT_ERROR (self, STREAM, WRONG_TYPE,
            ("No OBJ frame before the end of the stream."), (NULL));
      } else if (self->segment_pending) {
        gst_obj_parse_push_segment (self);
      }
      break;
    default:
      break;
  }
  return gst_pad_event_default (pad, parent, event);
}

static gboolean
gst_obj_parse_src_event (GstPad * pad, GstObject * parent, GstEvent * event)
{
  if (GST_EVENT_TYPE (event) == GST_EVENT_SEEK) {
    GST_DEBUG_OBJECT (parent, "seeking is not supported");
    gst_event_unref (event);
    return FALSE;
  }
  return gst_pad_event_default (pad, parent, event);
}

static gboolean
gst_obj_parse_src_query (GstPad * pad, GstObject * parent, GstQuery * query)
{
  GstObjParse *self = GST_OBJ_PARSE (parent);

  switch (GST_QUERY_TYPE (query)) {
    case GST_QUERY_POSITION:{
      GstFormat format;

      gst_query_parse_position (query, &format, NULL);
      if (!self->have_topology)
        return FALSE;
      if (format == GST_FORMAT_TIME) {
        gst_query_set_position (query, format,
            gst_obj_parse_frame_time (self, self->frame));
        return TRUE;
      }
      if (format == GST_FORMAT_DEFAULT) {
        gst_query_set_position (query, format, self->frame);
        return TRUE;
      }
      return FALSE;
    }
    case GST_QUERY_SEEKING:{
      GstFormat format;

      gst_query_parse_seeking (query, &format, NULL, NULL, NULL);
      gst_query_set_seeking (query, format, FALSE, -1, -1);
      return TRUE;
    }
    default:
      return gst_pad_query_default (pad, parent, query);
  }
}

static GstStateChangeReturn
gst_obj_parse_change_state (GstElement * element, GstStateChange transition)
{
  GstObjParse *self = GST_OBJ_PARSE (element);
  GstStateChangeReturn ret;

  if (transition == GST_STATE_CHANGE_READY_TO_PAUSED)
    gst_obj_parse_reset (self);

  ret = GST_ELEMENT_CLASS (gst_obj_parse_parent_class)->change_state (element,
      transition);

  if (transition == GST_STATE_CHANGE_PAUSED_TO_READY)
    gst_obj_parse_reset (self);
  return ret;
}

static void
gst_obj_parse_finalize (GObject * object)
{
  GstObjParse *self = GST_OBJ_PARSE (object);

  g_free (self->triangles);
  G_OBJECT_CLASS (gst_obj_parse_parent_class)->finalize (object);
}

static void
gst_obj_parse_class_init (GstObjParseClass * klass)
{
  GObjectClass *gobject_class = G_OBJECT_CLASS (klass);
  GstElementClass *element_class = GST_ELEMENT_CLASS (klass);

  GST_DEBUG_CATEGORY_INIT (gst_obj_parse_debug, "objparse", 0,
      "OBJ sequence parser");

  gst_mesh_class_install_fields (gobject_class, fields);
  gobject_class->finalize = gst_obj_parse_finalize;

  /**
   * GstObjParse:framerate:
   *
   * The rate the OBJ files were sampled at; timestamps are frame number
   * over this rate.
   */
  g_object_class_install_property (gobject_class, PROP_FRAMERATE,
      gst_param_spec_fraction ("framerate", "Frame rate",
          "Frame rate of the OBJ sequence", 1, G_MAXINT, G_MAXINT, 1,
          DEFAULT_FPS_N, DEFAULT_FPS_D,
          G_PARAM_READWRITE | G_PARAM_STATIC_STRINGS |
          GST_PARAM_MUTABLE_READY));

  gst_element_class_set_static_metadata (element_class,
      "OBJ sequence parser", "Codec/Parser/Mesh",
      "Parses one Wavefront OBJ per buffer into a mesh frame",
      "meshwave developers");
  gst_element_class_add_static_pad_template (element_class, &sink_template);
  gst_element_class_add_static_pad_template (element_class, &src_template);

  element_class->change_state = GST_DEBUG_FUNCPTR (gst_obj_parse_change_state);
}

static void
gst_obj_parse_init (GstObjParse * self)
{
  self->sinkpad = gst_pad_new_from_static_template (&sink_template, "sink");
  gst_pad_set_chain_function (self->sinkpad,
      GST_DEBUG_FUNCPTR (gst_obj_parse_chain));
  gst_pad_set_event_function (self->sinkpad,
      GST_DEBUG_FUNCPTR (gst_obj_parse_sink_event));
  gst_element_add_pad (GST_ELEMENT (self), self->sinkpad);

  self->srcpad = gst_pad_new_from_static_template (&src_template, "src");
  gst_pad_set_event_function (self->srcpad,
      GST_DEBUG_FUNCPTR (gst_obj_parse_src_event));
  gst_pad_set_query_function (self->srcpad,
      GST_DEBUG_FUNCPTR (gst_obj_parse_src_query));
  gst_pad_use_fixed_caps (self->srcpad);
  gst_element_add_pad (GST_ELEMENT (self), self->srcpad);

  self->prop_fps_n = DEFAULT_FPS_N;
  self->prop_fps_d = DEFAULT_FPS_D;
  self->fps_n = DEFAULT_FPS_N;
  self->fps_d = DEFAULT_FPS_D;
  self->segment_pending = TRUE;
  self->seqnum = GST_SEQNUM_INVALID;
}
