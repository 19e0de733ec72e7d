/* What the meshwave elements share: caps helpers, the topology event, the
 * RTP header ident, frame times and the rate fallback, and the tables that
 * stand for set_property / get_property and for stats structures.
 *
 * The topology event is a GST_EVENT_CUSTOM_DOWNSTREAM_STICKY event whose
 * structure is named "meshwave-topology":
 *
 *   vertices  (uint)       vertex count the indices refer to
 *   triangles (uint)       triangle count
 *   indices   (GstBuffer)  3 * triangles guint32 in host byte order
 *
 * Being sticky, it is stored on every pad it passes and re-sent to pads
 * linked later, and a newer one with the same name replaces the older one.
 * The indices stay in a buffer, shared by reference, so that the event is
 * cheap to copy however large the mesh is. */
#ifdef HAVE_CONFIG_H
#include "config.h"
#endif

#include <string.h>

#include "meshwave/meshwave.h"

#include "gstmeshcommon.h"

GstEvent *
gst_mesh_topology_event_new (guint num_vertices, const guint32 * triangles,
    guint num_triangles)
{
  GstBuffer *indices;
  GstStructure *s;
  gsize size;

  g_return_val_if_fail (num_vertices >= 1
      && num_vertices <= GST_MESH_MAX_VERTICES, NULL);
  g_return_val_if_fail (num_triangles <= GST_MESH_MAX_TRIANGLES, NULL);
  g_return_val_if_fail (triangles != NULL || num_triangles == 0, NULL);

  size = (gsize) num_triangles * 3 * sizeof (guint32);
  indices = gst_buffer_new_allocate (NULL, size, NULL);
  if (indices == NULL)
    return NULL;
  if (size > 0)
    gst_buffer_fill (indices, 0, triangles, size);

  s = gst_structure_new (GST_MESH_TOPOLOGY_EVENT_NAME,
      "vertices", G_TYPE_UINT, num_vertices,
      "triangles", G_TYPE_UINT, num_triangles,
      "indices", GST_TYPE_BUFFER, indices, NULL);
  gst_buffer_unref (indices);

  return gst_event_new_custom (GST_EVENT_CUSTOM_DOWNSTREAM_STICKY, s);
}

gboolean
gst_mesh_topology_event_parse (GstEvent * event, guint * num_vertices,
    guint * num_triangles, GstBuffer ** triangles)
{
  const GstStructure *s;
  const GValue *v;
  GstBuffer *indices;
  guint nv, nt;

  g_return_val_if_fail (GST_IS_EVENT (event), FALSE);

  if (GST_EVENT_TYPE (event) != GST_EVENT_CUSTOM_DOWNSTREAM_STICKY)
    return FALSE;
  s = gst_event_get_structure (event);
  if (s == NULL || !gst_structure_has_name (s, GST_MESH_TOPOLOGY_EVENT_NAME))
    return FALSE;
  if (!gst_structure_get_uint (s, "vertices", &nv)
      || !gst_structure_get_uint (s, "triangles", &nt))
    return FALSE;
  v = gst_structure_get_value (s, "indices");
  if (v == NULL || !GST_VALUE_HOLDS_BUFFER (v))
    return FALSE;
  indices = gst_value_get_buffer (v);
  if (indices == NULL || nv < 1 || nv > GST_MESH_MAX_VERTICES
      || nt > GST_MESH_MAX_TRIANGLES
      || gst_buffer_get_size (indices) != (gsize) nt * 3 * sizeof (guint32))
    return FALSE;

  if (num_vertices)
    *num_vertices = nv;
  if (num_triangles)
    *num_triangles = nt;
  if (triangles)
    *triangles = gst_buffer_ref (indices);
  return TRUE;
}

gboolean
gst_mesh_caps_parse (const GstCaps * caps, guint * num_vertices,
    guint * num_triangles, gint * fps_n, gint * fps_d)
{
  const GstStructure *s;
  gint nv, nt, n, d;

  g_return_val_if_fail (GST_IS_CAPS (caps), FALSE);

  if (gst_caps_get_size (caps) != 1)
    return FALSE;
  s = gst_caps_get_structure (caps, 0);
  if (!gst_structure_has_name (s, GST_MESH_RAW_MEDIA_TYPE)
      && !gst_structure_has_name (s, GST_MESHWAVE_MEDIA_TYPE))
    return FALSE;
  if (gst_structure_has_name (s, GST_MESH_RAW_MEDIA_TYPE)) {
    const gchar *format = gst_structure_get_string (s, "format");

    if (format == NULL || strcmp (format, "F32LE") != 0)
      return FALSE;
  }
  if (!gst_structure_get_int (s, "vertices", &nv)
      || !gst_structure_get_int (s, "triangles", &nt)
      || !gst_structure_get_fraction (s, "framerate", &n, &d))
    return FALSE;
  if (nv < 1 || nv > GST_MESH_MAX_VERTICES || nt < 0
      || nt > GST_MESH_MAX_TRIANGLES || n < 0 || d <= 0)
    return FALSE;

  if (num_vertices)
    *num_vertices = nv;
  if (num_triangles)
    *num_triangles = nt;
  if (fps_n)
    *fps_n = n;
  if (fps_d)
    *fps_d = d;
  return TRUE;
}

void
gst_mesh_post_caps_error (GstElement * element, const GstCaps * caps)
{
  gchar *str = gst_caps_to_string (caps);

  GST_ELEMENT_ERROR (element, CORE, NEGOTIATION, (NULL),
      ("unusable caps %s", str));
  g_free (str);
}

GstCaps *
gst_mesh_raw_caps_new (guint num_vertices, guint num_triangles, gint fps_n,
    gint fps_d)
{
  g_return_val_if_fail (num_vertices >= 1
      && num_vertices <= GST_MESH_MAX_VERTICES, NULL);
  g_return_val_if_fail (num_triangles <= GST_MESH_MAX_TRIANGLES, NULL);
  g_return_val_if_fail (fps_n >= 0 && fps_d > 0, NULL);

  return gst_caps_new_simple (GST_MESH_RAW_MEDIA_TYPE,
      "format", G_TYPE_STRING, "F32LE",
      "vertices", G_TYPE_INT, (gint) num_vertices,
      "triangles", G_TYPE_INT, (gint) num_triangles,
      "framerate", GST_TYPE_FRACTION, fps_n, fps_d, NULL);
}

gboolean
gst_meshwave_src_wants_mwv (GstPad * srcpad)
{
  GstCaps *peer = gst_pad_peer_query_caps (srcpad, NULL);
  GstCaps *mwv;
  gboolean res;

  /* Whatever may end in a file gets the framed format: a tee to a filesink
   * and a decoder answers the decoder's caps, which take both formats, and
   * only a peer that refuses "mwv" (an RTP payloader) gets bare packets. */
  if (peer == NULL)
    return TRUE;
  mwv = gst_caps_new_simple (GST_MESHWAVE_MEDIA_TYPE,
      "stream-format", G_TYPE_STRING, "mwv", NULL);
  res = gst_caps_can_intersect (peer, mwv);
  gst_caps_unref (mwv);
  gst_caps_unref (peer);
  return res;
}

gboolean
gst_mesh_refuse_reverse_seek (GstObject * parser, GstEvent * event)
{
  gdouble rate;

  if (GST_EVENT_TYPE (event) != GST_EVENT_SEEK)
    return FALSE;
  gst_event_parse_seek (event, &rate, NULL, NULL, NULL, NULL, NULL, NULL);
  if (rate >= 0.0)
    return FALSE;
  GST_WARNING_OBJECT (parser, "refusing a seek at rate %g: reverse playback "
      "is not supported", rate);
  gst_event_unref (event);
  return TRUE;
}

guint32
gst_meshwave_header_ident (GstBuffer * header)
{
  GstMapInfo map;
  guint32 crc;

  if (!gst_buffer_map (header, &map, GST_MAP_READ))
    return 0;
  crc = mw_crc32 (map.data, map.size);
  gst_buffer_unmap (header, &map);
  return crc & 0xffffff;
}

void
gst_mesh_rate_or_fallback (gint * fps_n, gint * fps_d)
{
  if (*fps_n > 0)
    return;
  *fps_n = GST_MESH_FALLBACK_FPS_N;
  *fps_d = GST_MESH_FALLBACK_FPS_D;
}

GstClockTime
gst_mesh_frame_time (gint fps_n, gint fps_d, guint64 frame)
{
  return gst_util_uint64_scale (frame, GST_SECOND * (guint64) fps_d, fps_n);
}

guint64
gst_mesh_time_frames (gint fps_n, gint fps_d, GstClockTime duration)
{
  return gst_util_uint64_scale_round (duration, fps_n,
      GST_SECOND * (guint64) fps_d);
}

/* ---- properties stored in fields, and counters ---- */

/* What a class registered, on its GType. */
typedef struct
{
  const GstMeshField *fields;
  guint counters_prop;
  const gchar *counters_name;
  const GstMeshCounter *counters;
} FieldTable;

static GQuark
field_table_quark (void)
{
  return g_quark_from_static_string ("gst-mesh-field-table");
}

static FieldTable *
field_table (GType type)
{
  return g_type_get_qdata (type, field_table_quark ());
}

void
gst_mesh_class_install_fields (GObjectClass * klass,
    const GstMeshField * fields)
{
  /* One per class, for the life of the process, as the class itself. */
  FieldTable *t = g_new0 (FieldTable, 1);

  t->fields = fields;
  g_type_set_qdata (G_OBJECT_CLASS_TYPE (klass), field_table_quark (), t);
  klass->set_property = gst_mesh_field_set_property;
  klass->get_property = gst_mesh_field_get_property;
}

void
gst_mesh_class_install_counters (GObjectClass * klass, guint prop_id,
    const gchar * name, const gchar * blurb, const GstMeshCounter * counters)
{
  FieldTable *t = field_table (G_OBJECT_CLASS_TYPE (klass));

  g_return_if_fail (t != NULL);
  t->counters_prop = prop_id;
  t->counters_name = name;
  t->counters = counters;
  g_object_class_install_property (klass, prop_id,
      g_param_spec_boxed ("meshwave-stats", "meshwave statistics", blurb,
          GST_TYPE_STRUCTURE, G_PARAM_READABLE | G_PARAM_STATIC_STRINGS));
}

/* The field behind pspec in object, or NULL: the table is the one of the
 * class that installed the property. */
static gpointer
field_of (GObject * object, guint prop_id, GParamSpec * pspec)
{
  const FieldTable *t = field_table (pspec->owner_type);
  const GstMeshField *f;

  for (f = t ? t->fields : NULL; f && f->prop_id != 0; f++)
    if (f->prop_id == prop_id)
      return G_STRUCT_MEMBER_P (object, f->offset);
  return NULL;
}

/* Copies between a field and a GValue of the field's type: into the field
 * when store, else out of it. */
static void
field_copy (gpointer f, GValue * value, gboolean store)
{
#define COPY(ctype, get, set)                   \
  if (store)                                    \
    *(ctype *) f = get (value);                 \
  else                                          \
    set (value, *(ctype *) f);                  \
  break

  switch (G_TYPE_FUNDAMENTAL (G_VALUE_TYPE (value))) {
    case G_TYPE_BOOLEAN:
      COPY (gboolean, g_value_get_boolean, g_value_set_boolean);
    case G_TYPE_INT:
      COPY (gint, g_value_get_int, g_value_set_int);
    case G_TYPE_UINT:
      COPY (guint, g_value_get_uint, g_value_set_uint);
    case G_TYPE_UINT64:
      COPY (guint64, g_value_get_uint64, g_value_set_uint64);
    case G_TYPE_FLOAT:
      COPY (gfloat, g_value_get_float, g_value_set_float);
    case G_TYPE_DOUBLE:
      COPY (gdouble, g_value_get_double, g_value_set_double);
    case G_TYPE_ENUM:
      COPY (gint, g_value_get_enum, g_value_set_enum);
    case G_TYPE_STRING:
      if (store)
        g_free (*(gchar **) f);
      COPY (gchar *, g_value_dup_string, g_value_set_string);
    default:
      g_assert (G_VALUE_TYPE (value) == GST_TYPE_FRACTION);
      if (store) {
        ((gint *) f)[0] = gst_value_get_fraction_numerator (value);
        ((gint *) f)[1] = gst_value_get_fraction_denominator (value);
      } else {
        gst_value_set_fraction (value, ((gint *) f)[0], ((gint *) f)[1]);
      }
      break;
  }
#undef COPY
}

void
gst_mesh_field_set_property (GObject * object, guint prop_id,
    const GValue * value, GParamSpec * pspec)
{
  gpointer f = field_of (object, prop_id, pspec);

  if (f == NULL) {
    G_OBJECT_WARN_INVALID_PROPERTY_ID (object, prop_id, pspec);
    return;
  }
  GST_OBJECT_LOCK (object);
  field_copy (f, (GValue *) value, TRUE);
  GST_OBJECT_UNLOCK (object);
}

static GstStructure *
counters_structure (GObject * object, const FieldTable * t)
{
  GstStructure *s = gst_structure_new_empty (t->counters_name);
  const GstMeshCounter *c;

  GST_OBJECT_LOCK (object);
  for (c = t->counters; c->name; c++)
    gst_structure_set (s, c->name, G_TYPE_UINT64,
        G_STRUCT_MEMBER (guint64, object, c->offset), NULL);
  GST_OBJECT_UNLOCK (object);
  return s;
}

void
gst_mesh_field_get_property (GObject * object, guint prop_id,
    GValue * value, GParamSpec * pspec)
{
  const FieldTable *t = field_table (pspec->owner_type);
  gpointer f;

  if (t && t->counters && prop_id == t->counters_prop) {
    g_value_take_boxed (value, counters_structure (object, t));
    return;
  }
  f = field_of (object, prop_id, pspec);
  if (f == NULL) {
    G_OBJECT_WARN_INVALID_PROPERTY_ID (object, prop_id, pspec);
    return;
  }
  GST_OBJECT_LOCK (object);
  field_copy (f, value, FALSE);
  GST_OBJECT_UNLOCK (object);
}

void
gst_mesh_counters_reset (GstObject * object)
{
  const FieldTable *t = field_table (G_OBJECT_TYPE (object));
  const GstMeshCounter *c;

  g_return_if_fail (t != NULL && t->counters != NULL);
  GST_OBJECT_LOCK (object);
  for (c = t->counters; c->name; c++)
    G_STRUCT_MEMBER (guint64, object, c->offset) = 0;
  GST_OBJECT_UNLOCK (object);
}

void
gst_mesh_counter_add (GstObject * object, guint64 * counter, guint64 n)
{
  GST_OBJECT_LOCK (object);
  *counter += n;
  GST_OBJECT_UNLOCK (object);
}

void
gst_mesh_announce_video_stream (GstPad * srcpad)
{
  GstEvent *start, *out;
  GstStream *stream = NULL;
  GstStreamCollection *streams;
  const gchar *stream_id;
  GstStreamFlags flags;
  guint group_id;

  start = gst_pad_get_sticky_event (srcpad, GST_EVENT_STREAM_START, 0);
  if (start == NULL)
    return;
  gst_event_parse_stream (start, &stream);
  if (stream != NULL
      && gst_stream_get_stream_type (stream) != GST_STREAM_TYPE_UNKNOWN) {
    gst_object_unref (stream);
    gst_event_unref (start);
    return;
  }
  gst_clear_object (&stream);
  gst_event_parse_stream_start (start, &stream_id);
  gst_event_parse_stream_flags (start, &flags);
  out = gst_event_new_stream_start (stream_id);
  gst_event_set_stream_flags (out, flags);
  if (gst_event_parse_group_id (start, &group_id))
    gst_event_set_group_id (out, group_id);
  stream = gst_stream_new (stream_id, NULL, GST_STREAM_TYPE_VIDEO, flags);
  gst_event_set_stream (out, stream);
  streams = gst_stream_collection_new (NULL);
  gst_stream_collection_add_stream (streams, stream);
  gst_event_unref (start);
  gst_pad_push_event (srcpad, out);
  gst_pad_push_event (srcpad, gst_event_new_stream_collection (streams));
  gst_object_unref (streams);
}

/* Frame f as a position in format (TIME or DEFAULT). */
static gint64
frame_position (GstFormat format, gint fps_n, gint fps_d, guint64 f)
{
  return format == GST_FORMAT_TIME ?
      (gint64) gst_mesh_frame_time (fps_n, fps_d, f) : (gint64) f;
}

GstEvent *
gst_mesh_seek_with (GstEvent * seek, GstSeekFlags flags, gint64 start)
{
  gdouble rate;
  GstFormat format;
  GstSeekFlags old_flags;
  GstSeekType start_type, stop_type;
  gint64 old_start, stop;
  GstEvent *out;

  gst_event_parse_seek (seek, &rate, &format, &old_flags, &start_type,
      &old_start, &stop_type, &stop);
  out = gst_event_new_seek (rate, format, flags, start_type, start, stop_type,
      stop);
  gst_event_set_seqnum (out, gst_event_get_seqnum (seek));
  gst_event_unref (seek);
  return out;
}

GstEvent *
gst_mesh_snap_seek (GstEvent * event, gint fps_n, gint fps_d,
    guint64 unit_frames)
{
  gdouble rate;
  GstFormat format;
  GstSeekFlags flags;
  GstSeekType start_type, stop_type;
  gint64 start, stop, before, after;
  guint64 frame, key;

  if (GST_EVENT_TYPE (event) != GST_EVENT_SEEK || fps_n <= 0 || fps_d <= 0
      || unit_frames == 0)
    return event;
  gst_event_parse_seek (event, &rate, &format, &flags, &start_type, &start,
      &stop_type, &stop);
  if (!(flags & GST_SEEK_FLAG_KEY_UNIT) || start_type != GST_SEEK_TYPE_SET
      || start < 0 || (format != GST_FORMAT_TIME
          && format != GST_FORMAT_DEFAULT))
    return event;
  frame = format == GST_FORMAT_TIME ? gst_util_uint64_scale (start, fps_n,
      (guint64) fps_d * GST_SECOND) : (guint64) start;
  /* Frame times are rounded down too: frame f's own time can map back to
   * f - 1 (at 30 fps, say), and a seek to a key's time would land a whole
   * unit early. */
  if (frame_position (format, fps_n, fps_d, frame + 1) <= start)
    frame++;
  key = frame / unit_frames * unit_frames;
  before = frame_position (format, fps_n, fps_d, key);
  after = before == start ? before :
      frame_position (format, fps_n, fps_d, key + unit_frames);
  if ((flags & GST_SEEK_FLAG_SNAP_NEAREST) == GST_SEEK_FLAG_SNAP_NEAREST)
    start = start - before <= after - start ? before : after;
  else if (flags & GST_SEEK_FLAG_SNAP_AFTER)
    start = after;
  else
    start = before;
  flags &= ~(GST_SEEK_FLAG_KEY_UNIT | GST_SEEK_FLAG_SNAP_NEAREST);
  return gst_mesh_seek_with (event, flags | GST_SEEK_FLAG_ACCURATE, start);
}

void
gst_meshwave_caps_set_streamheader (GstCaps * caps, const guint8 * payload,
    gsize size, gboolean records)
{
  GValue array = G_VALUE_INIT, value = G_VALUE_INIT;
  GstBuffer *buf;

  if (size > GST_MESHWAVE_MAX_STREAMHEADER)
    return;
  if (records) {
    GstMapInfo map;

    buf = gst_buffer_new_allocate (NULL, size + MW_RECORD_OVERHEAD, NULL);
    gst_buffer_map (buf, &map, GST_MAP_WRITE);
    mw_record_write (map.data, payload, size);
    gst_buffer_unmap (buf, &map);
  } else {
    buf = gst_buffer_new_memdup (payload, size);
  }
  GST_BUFFER_FLAG_SET (buf, GST_BUFFER_FLAG_HEADER);
  g_value_init (&array, GST_TYPE_ARRAY);
  g_value_init (&value, GST_TYPE_BUFFER);
  gst_value_take_buffer (&value, buf);
  gst_value_array_append_and_take_value (&array, &value);
  gst_structure_take_value (gst_caps_get_structure (caps, 0), "streamheader",
      &array);
}
