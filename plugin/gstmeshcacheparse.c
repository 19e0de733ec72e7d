/**
 * SECTION:element-meshcacheparse
 * @title: meshcacheparse
 * @see_also: meshcacheenc, objparse, meshtestsrc
 *
 * meshcacheparse reads a point cache, PC2 (POINTCACHE2, as Blender and 3ds
 * Max write it) or MDD, and outputs one raw frame (`model/x-raw-mesh`) per
 * cached sample. Point caches hold only positions, so the triangles come
 * from an OBJ named by #GstMeshCacheParse:topology, whose vertex count must
 * match the cache. Without the property, the parser reads `NAME.obj` beside
 * `NAME.pc2` (or `NAME.mdd`) as the CLI does, when upstream answers the URI
 * query with a local file (filesrc does); with no such file, a WARNING says
 * that the frames have no triangles (a point cloud). The topology goes
 * downstream as the sticky `meshwave-topology` event, after the caps and
 * before the first frame.
 *
 * The format is detected from the header: the PC2 magic, otherwise an MDD
 * header whose counts are consistent with the file. Typefinders register
 * `application/x-pc2` (the magic "POINTCACHE2\0", version 1) and
 * `application/x-mdd`; MDD has no magic, so that one is at rank marginal and
 * says only "likely", for a file whose length is exactly what its two counts
 * announce, with finite, non-decreasing times. The parser is at rank
 * primary, so decodebin and gst-play-1.0 play a point cache.
 * A seek with a negative rate is refused (reverse playback is not
 * supported). Every frame is a sync point: a KEY_UNIT seek starts the
 * segment at the start of the frame that holds the target (SNAP_AFTER: the
 * next frame, SNAP_NEAREST: the nearer).
 * #GstMeshCacheParse:format forces one. The frame rate comes from the MDD
 * sample times when they are uniform, else from #GstMeshCacheParse:framerate;
 * PC2 files do not record one. Timestamps are frame number times frame
 * duration, counted from the first sample.
 *
 * A file that ends within a frame loses that frame, with a WARNING message;
 * a header that is neither format is an ERROR.
 *
 * ## Example launch line
 * |[
 * gst-launch-1.0 filesrc location=cow.pc2 ! meshcacheparse topology-location=cow.obj ! \
 *     meshrender ! videoconvert ! autovideosink
 * ]| Plays the cow animation.
 * |[
 * gst-play-1.0 cow.pc2
 * ]| Plays it too, with cow.obj beside cow.pc2.
 * |[
 * gst-launch-1.0 filesrc location=walk.mdd ! meshcacheparse ! \
 *     meshcacheenc format=pc2 ! filesink location=walk.pc2
 * ]| Converts an MDD cache to PC2.
 */

/* Why GstBaseParse: a point cache is a fixed-size header followed by frames
 * of one fixed size, which is exactly what GstBaseParse frames well. It
 * works in pull and push mode and gives seeking, duration and position
 * queries and segment clipping once we supply an exact convert()
 * (bytes <-> frames <-> time is plain arithmetic here). A GstElement in pull
 * mode would have to redo all of that, and would not work behind a
 * non-seekable source. Timestamps are derived from each frame's byte offset,
 * so they stay exact wherever a seek lands. */
#ifdef HAVE_CONFIG_H
#include "config.h"
#endif

#include <math.h>
#include <string.h>

#include <gst/gst.h>
#include <gst/base/gstbaseparse.h>

#include "meshwave/meshwave.h"
#include "meshwave/meshio.h"

#include "gstmeshcommon.h"
#include "gstmeshelements.h"

GST_DEBUG_CATEGORY_STATIC (gst_mesh_cache_parse_debug);
#define GST_CAT_DEFAULT gst_mesh_cache_parse_debug

/**
 * GstMeshCacheParseFormat:
 * @GST_MESH_CACHE_PARSE_AUTO: detect from the header
 * @GST_MESH_CACHE_PARSE_PC2: POINTCACHE2 (little-endian)
 * @GST_MESH_CACHE_PARSE_MDD: MDD (big-endian)
 *
 * The point-cache format meshcacheparse reads.
 */
typedef enum
{
  GST_MESH_CACHE_PARSE_AUTO,
  GST_MESH_CACHE_PARSE_PC2,
  GST_MESH_CACHE_PARSE_MDD
} GstMeshCacheParseFormat;

#define GST_TYPE_MESH_CACHE_PARSE_FORMAT (gst_mesh_cache_parse_format_get_type ())
static GType gst_mesh_cache_parse_format_get_type (void);

static GType
gst_mesh_cache_parse_format_get_type (void)
{
  static GType type = 0;
  static const GEnumValue values[] = {
    {GST_MESH_CACHE_PARSE_AUTO, "Detect from the header", "auto"},
    {GST_MESH_CACHE_PARSE_PC2, "PC2 (POINTCACHE2)", "pc2"},
    {GST_MESH_CACHE_PARSE_MDD, "MDD", "mdd"},
    {0, NULL, NULL}
  };

  if (g_once_init_enter (&type)) {
    GType t = g_enum_register_static ("GstMeshCacheParseFormat", values);
    g_once_init_leave (&type, t);
  }
  return type;
}

#define DEFAULT_FORMAT GST_MESH_CACHE_PARSE_AUTO
#define DEFAULT_FPS_N 25
#define DEFAULT_FPS_D 1

#define PC2_MAGIC "POINTCACHE2"
#define PC2_HEADER_BYTES 32
#define MDD_MIN_HEADER_BYTES 8
/* An MDD header holds one float per frame; cap it so that a hostile header
 * cannot make us wait for (or buffer) gigabytes before the first frame. */
#define MDD_MAX_FRAMES (1u << 24)

enum
{
  PROP_0,
  PROP_TOPOLOGY_LOCATION,
  PROP_FORMAT,
  PROP_FRAMERATE,
  PROP_TOPOLOGY
};

#define GST_TYPE_MESH_CACHE_PARSE (gst_mesh_cache_parse_get_type ())
G_DECLARE_FINAL_TYPE (GstMeshCacheParse, gst_mesh_cache_parse, GST,
    MESH_CACHE_PARSE, GstBaseParse)

struct _GstMeshCacheParse
{
  GstBaseParse parent;

  /* properties, with the object lock */
  gchar *topology;
  GstMeshCacheParseFormat format;
  gint prop_fps_n, prop_fps_d;

  /* from the topology OBJ, loaded in start() */
  guint topo_vertices;
  guint topo_triangles;
  guint32 *triangles;

  /* stream state, with the stream lock */
  gboolean have_header;
  gboolean big_endian;          /* MDD */
  guint num_vertices;
  guint64 header_frames;        /* the count the header claims */
  guint64 num_frames;           /* complete frames we will output */
  guint64 header_bytes;
  guint64 frame_bytes;
  gint fps_n, fps_d;
  gboolean warned_truncated;
  guint64 frames_seen;          /* one past the highest frame output */
};

static const GstMeshField fields[] = {
  {PROP_TOPOLOGY_LOCATION, G_STRUCT_OFFSET (GstMeshCacheParse, topology)},
  {PROP_TOPOLOGY, G_STRUCT_OFFSET (GstMeshCacheParse, topology)},
  {PROP_FORMAT, G_STRUCT_OFFSET (GstMeshCacheParse, format)},
  {PROP_FRAMERATE, G_STRUCT_OFFSET (GstMeshCacheParse, prop_fps_n)},
  {0}
};

G_DEFINE_TYPE (GstMeshCacheParse, gst_mesh_cache_parse, GST_TYPE_BASE_PARSE)
/* Primary: the only parser for these types, so decodebin plugs it. */
GST_ELEMENT_REGISTER_DEFINE (meshcacheparse, "meshcacheparse",
    GST_RANK_PRIMARY, GST_TYPE_MESH_CACHE_PARSE)

/* The types meshcacheenc writes and the typefinders below find. A filesrc
 * without caps links too; either way the header decides. */
#define PC2_MEDIA_TYPE "application/x-pc2"
#define MDD_MEDIA_TYPE "application/x-mdd"

static GstStaticPadTemplate sink_template = GST_STATIC_PAD_TEMPLATE ("sink",
    GST_PAD_SINK,
    GST_PAD_ALWAYS,
    GST_STATIC_CAPS (PC2_MEDIA_TYPE "; " MDD_MEDIA_TYPE));

static GstStaticPadTemplate src_template = GST_STATIC_PAD_TEMPLATE ("src",
    GST_PAD_SRC,
    GST_PAD_ALWAYS,
    GST_STATIC_CAPS (GST_MESH_RAW_CAPS));

static void
gst_mesh_cache_parse_reset (GstMeshCacheParse * self)
{
  self->have_header = FALSE;
  self->big_endian = FALSE;
  self->num_vertices = 0;
  self->header_frames = 0;
  self->num_frames = 0;
  self->header_bytes = 0;
  self->frame_bytes = 0;
  self->fps_n = 0;
  self->fps_d = 1;
  self->warned_truncated = FALSE;
  self->frames_seen = 0;
}

/* Reads the triangles from the OBJ at path. A failure is an ERROR message
 * when fatal, else a WARNING (the frames then go out without triangles). */
static gboolean
gst_mesh_cache_parse_load_topology (GstMeshCacheParse * self,
    const gchar * path, gboolean fatal)
{
  mw_anim anim;
  mw_io_error ioerr;
  int err;

  memset (&anim, 0, sizeof (anim));
  memset (&ioerr, 0, sizeof (ioerr));
  err = mw_anim_read (&anim, path, NULL, NULL, &ioerr);
  if (err != MW_OK) {
    if (fatal)
      GST_ELEMENT_ERROR (self, RESOURCE, OPEN_READ,
          ("Could not read the topology \"%s\".", path),
          ("%s (%s)", ioerr.message, mw_strerror (err)));
    else
      GST_ELEMENT_WARNING (self, RESOURCE, OPEN_READ,
          ("Could not read the topology \"%s\" beside the point cache; "
              "the frames have no triangles.", path),
          ("%s (%s)", ioerr.message, mw_strerror (err)));
    mw_anim_free (&anim);
    return FALSE;
  }
  if (anim.num_vertices < 1 || anim.num_vertices > GST_MESH_MAX_VERTICES
      || anim.num_triangles > GST_MESH_MAX_TRIANGLES) {
    if (fatal)
      GST_ELEMENT_ERROR (self, STREAM, FORMAT,
          ("The topology \"%s\" has %u vertices and %u triangles, which is "
              "out of range.", path, anim.num_vertices, anim.num_triangles),
          (NULL));
    else
      GST_ELEMENT_WARNING (self, STREAM, FORMAT,
          ("The topology \"%s\" beside the point cache has %u vertices and "
              "%u triangles, which is out of range; the frames have no "
              "triangles.", path, anim.num_vertices, anim.num_triangles),
          (NULL));
    mw_anim_free (&anim);
    return FALSE;
  }
  self->topo_vertices = anim.num_vertices;
  self->topo_triangles = anim.num_triangles;
  g_clear_pointer (&self->triangles, g_free);
  if (anim.num_triangles > 0)
    self->triangles = g_memdup2 (anim.triangles,
        (gsize) anim.num_triangles * 3 * sizeof (guint32));
  mw_anim_free (&anim);
  GST_DEBUG_OBJECT (self, "topology %s: %u vertices, %u triangles", path,
      self->topo_vertices, self->topo_triangles);
  return TRUE;
}

/* NAME.obj beside the cache, as the CLI finds it, when upstream tells a
 * file:// location (filesrc answers the URI query); NULL otherwise. */
static gchar *
gst_mesh_cache_parse_beside_obj (GstMeshCacheParse * self)
{
  GstQuery *q = gst_query_new_uri ();
  gchar *uri = NULL, *file = NULL, *obj = NULL;

  if (gst_pad_peer_query (GST_BASE_PARSE_SINK_PAD (self), q))
    gst_query_parse_uri (q, &uri);
  gst_query_unref (q);
  if (uri != NULL && g_str_has_prefix (uri, "file:"))
    file = g_filename_from_uri (uri, NULL, NULL);
  if (file != NULL) {
    gchar *base = g_path_get_basename (file);
    gchar *dot = strrchr (base, '.');
    gchar *dir = g_path_get_dirname (file);
    gchar *name;

    if (dot != NULL && dot != base)
      *dot = '\0';
    name = g_strconcat (base, ".obj", NULL);
    obj = g_build_filename (dir, name, NULL);
    g_free (name);
    g_free (dir);
    g_free (base);
  }
  g_free (file);
  g_free (uri);
  return obj;
}

/* Without the topology property: NAME.obj beside the file, else a warning
 * that the frames are a point cloud. Called once, at the header. */
static void
gst_mesh_cache_parse_find_topology (GstMeshCacheParse * self)
{
  gchar *obj = gst_mesh_cache_parse_beside_obj (self);

  if (obj != NULL && g_file_test (obj, G_FILE_TEST_IS_REGULAR)) {
    if (gst_mesh_cache_parse_load_topology (self, obj, FALSE)
        && self->topo_vertices != self->num_vertices) {
      GST_ELEMENT_WARNING (self, STREAM, FORMAT,
          ("The topology \"%s\" beside the point cache has %u vertices but "
              "the cache has %u; the frames have no triangles.", obj,
              self->topo_vertices, self->num_vertices), (NULL));
      g_clear_pointer (&self->triangles, g_free);
      self->topo_vertices = 0;
      self->topo_triangles = 0;
    } else if (self->topo_vertices > 0) {
      GST_INFO_OBJECT (self, "topology from %s", obj);
    }
  } else {
    GST_ELEMENT_WARNING (self, STREAM, FORMAT,
        ("No topology: the frames have no triangles (a point cloud)."),
        ("set topology-location=NAME.obj%s%s", obj ? "; not found: " : "",
            obj ? obj : ""));
  }
  g_free (obj);
}

static gboolean
gst_mesh_cache_parse_start (GstBaseParse * parse)
{
  GstMeshCacheParse *self = GST_MESH_CACHE_PARSE (parse);
  gchar *path;

  gst_mesh_cache_parse_reset (self);
  g_clear_pointer (&self->triangles, g_free);
  self->topo_vertices = 0;
  self->topo_triangles = 0;

  GST_OBJECT_LOCK (self);
  path = g_strdup (self->topology);
  GST_OBJECT_UNLOCK (self);

  /* Read the OBJ now, so that a missing file fails the state change. */
  if (path != NULL && path[0] != '\0'
      && !gst_mesh_cache_parse_load_topology (self, path, TRUE)) {
    g_free (path);
    return FALSE;
  }
  g_free (path);

  gst_base_parse_set_min_frame_size (parse, PC2_HEADER_BYTES);
  return TRUE;
}

static gboolean
gst_mesh_cache_parse_stop (GstBaseParse * parse)
{
  GstMeshCacheParse *self = GST_MESH_CACHE_PARSE (parse);

  gst_mesh_cache_parse_reset (self);
  g_clear_pointer (&self->triangles, g_free);
  return TRUE;
}

/* The rate of uniform MDD sample times, if they are uniform. Times are
 * float32 seconds, so 1/0.04f is 24.99999...: snap to integer and to
 * NTSC-style N*1000/1001 rates before falling back to a general fraction. */
static gboolean
gst_mesh_cache_parse_mdd_rate (const guint8 * times, guint64 n, gint * fps_n,
    gint * fps_d)
{
  gdouble t0, t1, dt, fps, tol, r;
  guint64 i;

  if (n < 2)
    return FALSE;
  t0 = GST_READ_FLOAT_BE (times);
  t1 = GST_READ_FLOAT_BE (times + 4 * (n - 1));
  dt = (t1 - t0) / (gdouble) (n - 1);
  if (!isfinite (dt) || dt <= 0.0)
    return FALSE;
  tol = MAX (dt * 1e-3, 1e-7);
  for (i = 0; i < n; i++) {
    gdouble t = GST_READ_FLOAT_BE (times + 4 * i);

    if (!(fabs (t - (t0 + dt * (gdouble) i)) <= tol + fabs (t) * 1e-6))
      return FALSE;
  }

  fps = 1.0 / dt;
  if (fps > G_MAXINT || fps < 1.0 / G_MAXINT)
    return FALSE;
  r = floor (fps + 0.5);
  if (r >= 1.0 && fabs (fps - r) <= 1e-4 * r) {
    *fps_n = (gint) r;
    *fps_d = 1;
    return TRUE;
  }
  r = floor (fps * 1.001 + 0.5);
  if (r >= 1.0 && r * 1000.0 <= G_MAXINT && fabs (fps * 1.001 - r) <= 1e-4 * r) {
    *fps_n = (gint) r *1000;
    *fps_d = 1001;
    return TRUE;
  }
  gst_util_double_to_fraction (fps, fps_n, fps_d);
  return *fps_n > 0 && *fps_d > 0;
}

static gint64
gst_mesh_cache_parse_upstream_size (GstMeshCacheParse * self)
{
  gint64 size = -1;

  if (!gst_pad_peer_query_duration (GST_BASE_PARSE_SINK_PAD (self),
          GST_FORMAT_BYTES, &size) || size < 0)
    return -1;
  return size;
}

typedef enum
{
  HEADER_OK,
  HEADER_NEED_MORE,
  HEADER_ERROR                  /* the message is posted */
} HeaderResult;

/* Detects and parses the header in data; on HEADER_NEED_MORE, *need is how
 * many bytes to wait for. */
static HeaderResult
gst_mesh_cache_parse_header (GstMeshCacheParse * self, const guint8 * data,
    gsize size, gboolean draining, guint64 * need)
{
  GstMeshCacheParseFormat format;
  mw_cache_header h;
  gboolean is_pc2;
  gint64 file_size;
  gint prop_n, prop_d;
  int err;

  GST_OBJECT_LOCK (self);
  format = self->format;
  prop_n = self->prop_fps_n;
  prop_d = self->prop_fps_d;
  GST_OBJECT_UNLOCK (self);

  if (size < 12 && !draining) {
    *need = PC2_HEADER_BYTES;
    return HEADER_NEED_MORE;
  }
  is_pc2 = size >= 12 && memcmp (data, PC2_MAGIC, 12) == 0;
  if (format == GST_MESH_CACHE_PARSE_PC2 && !is_pc2) {
    GST_ELEMENT_ERROR (self, STREAM, WRONG_TYPE,
        ("Not a PC2 point cache."),
        ("the file does not start with \"POINTCACHE2\\0\""));
    return HEADER_ERROR;
  }
  if (format == GST_MESH_CACHE_PARSE_MDD)
    is_pc2 = FALSE;

  file_size = gst_mesh_cache_parse_upstream_size (self);
  memset (&h, 0, sizeof (h));

  if (is_pc2) {
    if (size < PC2_HEADER_BYTES) {
      if (draining)
        goto truncated_header;
      *need = PC2_HEADER_BYTES;
      return HEADER_NEED_MORE;
    }
    err = mw_pc2_parse_header (data, size, &h);
    if (err == MW_EAGAIN && !draining) {
      *need = size * 2;
      return HEADER_NEED_MORE;
    }
    if (err != MW_OK) {
      GST_ELEMENT_ERROR (self, STREAM, WRONG_TYPE,
          ("Invalid PC2 header."), ("mw_pc2_parse_header: %s",
              mw_strerror (err)));
      return HEADER_ERROR;
    }
  } else {
    guint32 nf, nv;
    guint64 hb;

    if (size < MDD_MIN_HEADER_BYTES) {
      if (draining)
        goto not_a_cache;
      *need = MDD_MIN_HEADER_BYTES;
      return HEADER_NEED_MORE;
    }
    nf = GST_READ_UINT32_BE (data);
    nv = GST_READ_UINT32_BE (data + 4);
    if (nf < 1 || nf > MDD_MAX_FRAMES || nv < 1 || nv > GST_MESH_MAX_VERTICES)
      goto not_a_cache;
    hb = MDD_MIN_HEADER_BYTES + (guint64) nf * 4;
    /* Consistent sizes: the times and at least one frame are in the file,
     * and no more than the header announces. */
    if (file_size >= 0 && ((guint64) file_size < hb + (guint64) nv * 12
            || (guint64) file_size > hb + (guint64) nf * nv * 12))
      goto not_a_cache;
    if (size < hb) {
      if (draining)
        goto not_a_cache;
      *need = hb;
      return HEADER_NEED_MORE;
    }
    err = mw_mdd_parse_header (data, size, &h);
    if (err == MW_EAGAIN && !draining) {
      *need = size * 2;
      return HEADER_NEED_MORE;
    }
    if (err != MW_OK)
      goto not_a_cache;
    if (h.num_vertices != nv || h.num_frames != nf || h.header_bytes != hb)
      goto not_a_cache;
    /* Times must be finite and non-decreasing; garbage rarely is. */
    {
      gfloat prev = -G_MAXFLOAT;
      guint32 i;

      for (i = 0; i < nf; i++) {
        gfloat t = GST_READ_FLOAT_BE (data + 8 + 4 * i);
        if (!isfinite (t) || t < prev)
          goto not_a_cache;
        prev = t;
      }
    }
  }

  if (h.num_vertices < 1 || h.num_vertices > GST_MESH_MAX_VERTICES
      || h.frame_bytes != (gsize) h.num_vertices * 12
      || h.header_bytes > size) {
    GST_ELEMENT_ERROR (self, STREAM, DECODE, ("Invalid point-cache header."),
        ("%u vertices, %" G_GSIZE_FORMAT " bytes a frame, header of %"
            G_GSIZE_FORMAT " bytes", h.num_vertices, h.frame_bytes,
            h.header_bytes));
    return HEADER_ERROR;
  }

  self->big_endian = !is_pc2;
  self->num_vertices = h.num_vertices;
  self->header_frames = h.num_frames;
  self->header_bytes = h.header_bytes;
  self->frame_bytes = h.frame_bytes;
  self->num_frames = h.num_frames;

  if (file_size >= 0) {
    guint64 avail = (guint64) file_size > self->header_bytes ?
        (guint64) file_size - self->header_bytes : 0;
    guint64 complete = avail / self->frame_bytes;

    if (complete < self->header_frames) {
      self->num_frames = complete;
      self->warned_truncated = TRUE;
      GST_ELEMENT_WARNING (self, STREAM, DECODE,
          ("The point cache is truncated: its header announces %"
              G_GUINT64_FORMAT " frames but the file holds %" G_GUINT64_FORMAT
              " complete frames.", self->header_frames, complete),
          ("%" G_GUINT64_FORMAT " bytes of a partial frame are dropped",
              avail - complete * self->frame_bytes));
    }
  }

  if (!is_pc2 && gst_mesh_cache_parse_mdd_rate (data + 8, h.num_frames,
          &self->fps_n, &self->fps_d)) {
    GST_DEBUG_OBJECT (self, "MDD times give %d/%d fps", self->fps_n,
        self->fps_d);
  } else {
    self->fps_n = prop_n;
    self->fps_d = prop_d;
  }

  GST_INFO_OBJECT (self, "%s: %u vertices, %" G_GUINT64_FORMAT
      " frames, header %" G_GUINT64_FORMAT " bytes, %d/%d fps",
      is_pc2 ? "PC2" : "MDD", self->num_vertices, self->header_frames,
      self->header_bytes, self->fps_n, self->fps_d);
  return HEADER_OK;

truncated_header:
  GST_ELEMENT_ERROR (self, STREAM, WRONG_TYPE,
      ("Not a point cache: the file is too short for a header."),
      ("%" G_GSIZE_FORMAT " bytes", size));
  return HEADER_ERROR;

not_a_cache:
  GST_ELEMENT_ERROR (self, STREAM, WRONG_TYPE,
      ("Not a PC2 or MDD point cache."),
      ("no PC2 magic, and the bytes are not a consistent MDD header"));
  return HEADER_ERROR;
}

/* Sets caps, duration and rate and sends the topology; after the header. */
static gboolean
gst_mesh_cache_parse_configure (GstMeshCacheParse * self)
{
  GstBaseParse *parse = GST_BASE_PARSE (self);
  GstEvent *ev;
  GstCaps *caps;
  gboolean ok, have_prop;

  GST_OBJECT_LOCK (self);
  have_prop = self->topology != NULL && self->topology[0] != '\0';
  GST_OBJECT_UNLOCK (self);
  if (!have_prop && self->topo_vertices == 0)
    gst_mesh_cache_parse_find_topology (self);

  if (self->triangles != NULL || self->topo_vertices > 0) {
    if (self->topo_vertices != self->num_vertices) {
      gchar *path;

      GST_OBJECT_LOCK (self);
      path = g_strdup (self->topology);
      GST_OBJECT_UNLOCK (self);
      GST_ELEMENT_ERROR (self, STREAM, FORMAT,
          ("The topology \"%s\" has %u vertices but the point cache has %u.",
              path, self->topo_vertices, self->num_vertices), (NULL));
      g_free (path);
      return FALSE;
    }
  }

  caps = gst_mesh_raw_caps_new (self->num_vertices, self->topo_triangles,
      self->fps_n, self->fps_d);
  gst_mesh_announce_video_stream (GST_BASE_PARSE_SRC_PAD (self));
  ok = gst_pad_set_caps (GST_BASE_PARSE_SRC_PAD (self), caps);
  gst_caps_unref (caps);
  if (!ok) {
    GST_ELEMENT_ERROR (self, CORE, NEGOTIATION, (NULL),
        ("downstream refused %u vertices, %u triangles at %d/%d fps",
            self->num_vertices, self->topo_triangles, self->fps_n,
            self->fps_d));
    return FALSE;
  }

  ev = gst_mesh_topology_event_new (self->num_vertices, self->triangles,
      self->topo_triangles);
  gst_pad_push_event (GST_BASE_PARSE_SRC_PAD (self), ev);

  gst_base_parse_set_frame_rate (parse, self->fps_n, self->fps_d, 0, 0);
  gst_base_parse_set_duration (parse, GST_FORMAT_TIME,
      gst_util_uint64_scale (self->num_frames,
          (guint64) self->fps_d * GST_SECOND, self->fps_n), 0);
  gst_base_parse_set_min_frame_size (parse, (guint) self->frame_bytes);
  return TRUE;
}

static GstFlowReturn
gst_mesh_cache_parse_handle_frame (GstBaseParse * parse,
    GstBaseParseFrame * frame, gint * skipsize)
{
  GstMeshCacheParse *self = GST_MESH_CACHE_PARSE (parse);
  gboolean draining = GST_BASE_PARSE_DRAINING (parse);
  GstMapInfo map;
  guint64 offset = frame->offset, index, rel;
  GstBuffer *out;
  GstClockTime pts;

  if (!gst_buffer_map (frame->buffer, &map, GST_MAP_READ))
    return GST_FLOW_ERROR;

  if (!self->have_header) {
    guint64 need = 0;
    HeaderResult r;

    if (offset != 0) {
      /* Only after a seek before the header was read; start over. */
      gst_buffer_unmap (frame->buffer, &map);
      *skipsize = 0;
      GST_ELEMENT_ERROR (self, STREAM, FAILED, (NULL),
          ("data at offset %" G_GUINT64_FORMAT " before the header",
              offset));
      return GST_FLOW_ERROR;
    }
    r = gst_mesh_cache_parse_header (self, map.data, map.size, draining,
        &need);
    gst_buffer_unmap (frame->buffer, &map);
    if (r == HEADER_ERROR)
      return GST_FLOW_ERROR;
    if (r == HEADER_NEED_MORE) {
      if (need > G_MAXINT) {
        GST_ELEMENT_ERROR (self, STREAM, WRONG_TYPE,
            ("Not a PC2 or MDD point cache."), ("header too large"));
        return GST_FLOW_ERROR;
      }
      gst_base_parse_set_min_frame_size (parse, (guint) need);
      return GST_FLOW_OK;
    }
    if (!gst_mesh_cache_parse_configure (self))
      return GST_FLOW_ERROR;
    self->have_header = TRUE;
    frame->flags |= GST_BASE_PARSE_FRAME_FLAG_DROP;
    return gst_base_parse_finish_frame (parse, frame,
        (gint) self->header_bytes);
  }

  /* Not on a frame boundary: only after a seek to the start (GstBaseParse
   * may restart from byte 0 to be accurate) or to an odd byte. Drop up to
   * the next frame. */
  if (offset < self->header_bytes)
    rel = self->header_bytes - offset;
  else if ((offset - self->header_bytes) % self->frame_bytes != 0)
    rel = self->frame_bytes - (offset - self->header_bytes) % self->frame_bytes;
  else
    rel = 0;
  if (rel > 0) {
    gst_buffer_unmap (frame->buffer, &map);
    if (map.size >= rel) {
      frame->flags |= GST_BASE_PARSE_FRAME_FLAG_DROP;
      return gst_base_parse_finish_frame (parse, frame, (gint) rel);
    }
    if (draining) {
      frame->flags |= GST_BASE_PARSE_FRAME_FLAG_DROP;
      return gst_base_parse_finish_frame (parse, frame, (gint) map.size);
    }
    gst_base_parse_set_min_frame_size (parse, (guint) rel);
    return GST_FLOW_OK;
  }
  gst_base_parse_set_min_frame_size (parse, (guint) self->frame_bytes);

  index = (offset - self->header_bytes) / self->frame_bytes;
  if (index >= self->num_frames) {
    gst_buffer_unmap (frame->buffer, &map);
    if (index >= self->header_frames) {
      GST_DEBUG_OBJECT (self, "%" G_GSIZE_FORMAT " bytes after the last "
          "frame the header announces; ignored", map.size);
      return GST_FLOW_EOS;
    }
    /* Truncated file whose size we knew: the partial frame. */
    frame->flags |= GST_BASE_PARSE_FRAME_FLAG_DROP;
    return gst_base_parse_finish_frame (parse, frame, (gint) map.size);
  }

  if (map.size < self->frame_bytes) {
    gst_buffer_unmap (frame->buffer, &map);
    if (!draining)
      return GST_FLOW_OK;
    if (!self->warned_truncated) {
      self->warned_truncated = TRUE;
      GST_ELEMENT_WARNING (self, STREAM, DECODE,
          ("The point cache is truncated: frame %" G_GUINT64_FORMAT
              " of %" G_GUINT64_FORMAT " is incomplete and dropped.",
              index, self->header_frames),
          ("%" G_GSIZE_FORMAT " of %" G_GUINT64_FORMAT " bytes", map.size,
              self->frame_bytes));
    }
    frame->flags |= GST_BASE_PARSE_FRAME_FLAG_DROP;
    return gst_base_parse_finish_frame (parse, frame, (gint) map.size);
  }

  if (self->big_endian) {
    /* MDD is big-endian, model/x-raw-mesh little-endian: swap each word. */
    GstMapInfo omap;
    const guint8 *in = map.data;
    guint64 i, n = self->frame_bytes / 4;

    out = gst_buffer_new_allocate (NULL, self->frame_bytes, NULL);
    gst_buffer_map (out, &omap, GST_MAP_WRITE);
    for (i = 0; i < n; i++)
      GST_WRITE_UINT32_LE (omap.data + 4 * i, GST_READ_UINT32_BE (in + 4 * i));
    gst_buffer_unmap (out, &omap);
    frame->out_buffer = out;
  } else {
    /* PC2 is little-endian floats already: pass the bytes through. */
    out = frame->buffer;
  }
  gst_buffer_unmap (frame->buffer, &map);

  pts = gst_mesh_frame_time (self->fps_n, self->fps_d, index);
  GST_BUFFER_PTS (out) = pts;
  GST_BUFFER_DTS (out) = GST_CLOCK_TIME_NONE;
  GST_BUFFER_DURATION (out) = gst_mesh_frame_time (self->fps_n, self->fps_d,
      index + 1) - pts;
  GST_BUFFER_OFFSET (out) = index;
  GST_BUFFER_OFFSET_END (out) = index + 1;
  if (index + 1 > self->frames_seen)
    self->frames_seen = index + 1;

  return gst_base_parse_finish_frame (parse, frame,
      (gint) self->frame_bytes);
}

static GstFlowReturn
gst_mesh_cache_parse_pre_push_frame (GstBaseParse * parse,
    GstBaseParseFrame * frame)
{
  GstBuffer *buf = frame->out_buffer ? frame->out_buffer : frame->buffer;

  /* GstBaseParse keeps a frame that ends exactly at the segment start; we
   * drop it, so that a seek to a frame's time starts with that frame. */
  if (GST_BUFFER_PTS_IS_VALID (buf) && GST_BUFFER_DURATION_IS_VALID (buf)
      && parse->segment.format == GST_FORMAT_TIME
      && GST_CLOCK_TIME_IS_VALID (parse->segment.start)
      && GST_BUFFER_PTS (buf) + GST_BUFFER_DURATION (buf) <=
      parse->segment.start)
    return GST_BASE_PARSE_FLOW_DROPPED;

  frame->flags |= GST_BASE_PARSE_FRAME_FLAG_CLIP;
  return GST_FLOW_OK;
}

static gboolean
gst_mesh_cache_parse_convert (GstBaseParse * parse, GstFormat src_format,
    gint64 src_value, GstFormat dest_format, gint64 * dest_value)
{
  GstMeshCacheParse *self = GST_MESH_CACHE_PARSE (parse);
  guint64 frame;

  if (src_format == dest_format) {
    *dest_value = src_value;
    return TRUE;
  }
  if (src_value == -1 || src_value == 0) {
    /* Also before the header: GstBaseParse converts the first BYTES
     * segment (start 0) before any data. */
    *dest_value = src_value;
    return TRUE;
  }
  if (!self->have_header || src_value < 0 || self->fps_n <= 0)
    return FALSE;

  switch (src_format) {
    case GST_FORMAT_BYTES:
      frame = (guint64) src_value <= self->header_bytes ? 0 :
          ((guint64) src_value - self->header_bytes) / self->frame_bytes;
      break;
    case GST_FORMAT_TIME:
      frame = gst_util_uint64_scale (src_value, self->fps_n,
          (guint64) self->fps_d * GST_SECOND);
      break;
    case GST_FORMAT_DEFAULT:
      frame = src_value;
      break;
    default:
      return FALSE;
  }

  switch (dest_format) {
    case GST_FORMAT_BYTES:
      if (frame > (G_MAXINT64 - self->header_bytes) / self->frame_bytes)
        return FALSE;
      *dest_value = self->header_bytes + frame * self->frame_bytes;
      return TRUE;
    case GST_FORMAT_TIME:
      *dest_value = gst_util_uint64_scale (frame,
          (guint64) self->fps_d * GST_SECOND, self->fps_n);
      return TRUE;
    case GST_FORMAT_DEFAULT:
      *dest_value = frame;
      return TRUE;
    default:
      return FALSE;
  }
}

static gboolean
gst_mesh_cache_parse_sink_event (GstBaseParse * parse, GstEvent * event)
{
  GstMeshCacheParse *self = GST_MESH_CACHE_PARSE (parse);

  /* Push mode without a known size: the end of the stream is the first
   * sign of missing frames. Complete frames have all been parsed by now
   * (at most a partial one waits to be drained), and the message must be
   * posted before EOS goes downstream. */
  if (GST_EVENT_TYPE (event) == GST_EVENT_EOS && self->have_header
      && !self->warned_truncated && self->frames_seen > 0
      && self->frames_seen < self->header_frames
      && !GST_CLOCK_TIME_IS_VALID (parse->segment.stop)) {
    self->warned_truncated = TRUE;
    GST_ELEMENT_WARNING (self, STREAM, DECODE,
        ("The point cache is truncated: its header announces %"
            G_GUINT64_FORMAT " frames but the stream ended after %"
            G_GUINT64_FORMAT " complete frames.", self->header_frames,
            self->frames_seen), (NULL));
  }
  return GST_BASE_PARSE_CLASS (gst_mesh_cache_parse_parent_class)->sink_event
      (parse, event);
}

static gboolean
gst_mesh_cache_parse_src_event (GstBaseParse * parse, GstEvent * event)
{
  GstMeshCacheParse *self = GST_MESH_CACHE_PARSE (parse);

  if (gst_mesh_refuse_reverse_seek (GST_OBJECT (parse), event))
    return FALSE;
  /* Every frame is a sync point: KEY_UNIT starts the segment at one. */
  event = gst_mesh_snap_seek (event, self->fps_n, self->fps_d, 1);
  return GST_BASE_PARSE_CLASS (gst_mesh_cache_parse_parent_class)->src_event
      (parse, event);
}

static void
gst_mesh_cache_parse_finalize (GObject * object)
{
  GstMeshCacheParse *self = GST_MESH_CACHE_PARSE (object);

  g_free (self->topology);
  g_free (self->triangles);
  G_OBJECT_CLASS (gst_mesh_cache_parse_parent_class)->finalize (object);
}

static void
gst_mesh_cache_parse_class_init (GstMeshCacheParseClass * klass)
{
  GObjectClass *gobject_class = G_OBJECT_CLASS (klass);
  GstElementClass *element_class = GST_ELEMENT_CLASS (klass);
  GstBaseParseClass *parse_class = GST_BASE_PARSE_CLASS (klass);

  GST_DEBUG_CATEGORY_INIT (gst_mesh_cache_parse_debug, "meshcacheparse", 0,
      "PC2 / MDD point-cache parser");

  gst_mesh_class_install_fields (gobject_class, fields);
  gobject_class->finalize = gst_mesh_cache_parse_finalize;

  /**
   * GstMeshCacheParse:topology-location:
   *
   * An OBJ file whose faces give the triangles. Its vertex count must equal
   * the cache's. Unset: NAME.obj beside the cache when there is one, else
   * frames without triangles (with a warning). Named like
   * #GstMeshCacheEnc:topology-location and filesrc's location.
   */
  g_object_class_install_property (gobject_class, PROP_TOPOLOGY_LOCATION,
      g_param_spec_string ("topology-location", "Topology location",
          "OBJ file whose faces are the triangles (its vertex count must "
          "match the cache)", NULL,
          G_PARAM_READWRITE | G_PARAM_STATIC_STRINGS |
          GST_PARAM_MUTABLE_READY));
  /**
   * GstMeshCacheParse:topology:
   *
   * The old name of #GstMeshCacheParse:topology-location, kept working.
   */
  g_object_class_install_property (gobject_class, PROP_TOPOLOGY,
      g_param_spec_string ("topology", "Topology",
          "Deprecated: use topology-location", NULL,
          G_PARAM_READWRITE | G_PARAM_STATIC_STRINGS | G_PARAM_DEPRECATED |
          GST_PARAM_MUTABLE_READY));
  /**
   * GstMeshCacheParse:format:
   *
   * The point-cache format; auto detects it from the header.
   */
  g_object_class_install_property (gobject_class, PROP_FORMAT,
      g_param_spec_enum ("format", "Format", "Point-cache format",
          GST_TYPE_MESH_CACHE_PARSE_FORMAT, DEFAULT_FORMAT,
          G_PARAM_READWRITE | G_PARAM_STATIC_STRINGS |
          GST_PARAM_MUTABLE_READY));
  /**
   * GstMeshCacheParse:framerate:
   *
   * The frame rate when the file does not give a uniform one: always for
   * PC2, and for MDD files with irregular sample times.
   */
  g_object_class_install_property (gobject_class, PROP_FRAMERATE,
      gst_param_spec_fraction ("framerate", "Frame rate",
          "Frame rate when the file does not give a uniform one",
          1, G_MAXINT, G_MAXINT, 1, DEFAULT_FPS_N, DEFAULT_FPS_D,
          G_PARAM_READWRITE | G_PARAM_STATIC_STRINGS |
          GST_PARAM_MUTABLE_READY));

  gst_element_class_set_static_metadata (element_class,
      "Point-cache parser", "Codec/Parser/Mesh",
      "Parses PC2 and MDD point caches into mesh frames",
      "meshwave developers");
  gst_element_class_add_static_pad_template (element_class, &sink_template);
  gst_element_class_add_static_pad_template (element_class, &src_template);

  parse_class->start = GST_DEBUG_FUNCPTR (gst_mesh_cache_parse_start);
  parse_class->stop = GST_DEBUG_FUNCPTR (gst_mesh_cache_parse_stop);
  parse_class->handle_frame =
      GST_DEBUG_FUNCPTR (gst_mesh_cache_parse_handle_frame);
  parse_class->pre_push_frame =
      GST_DEBUG_FUNCPTR (gst_mesh_cache_parse_pre_push_frame);
  parse_class->convert = GST_DEBUG_FUNCPTR (gst_mesh_cache_parse_convert);
  parse_class->sink_event = GST_DEBUG_FUNCPTR (gst_mesh_cache_parse_sink_event);
  parse_class->src_event = GST_DEBUG_FUNCPTR (gst_mesh_cache_parse_src_event);

  gst_type_mark_as_plugin_api (GST_TYPE_MESH_CACHE_PARSE_FORMAT, 0);
}

static void
gst_mesh_cache_parse_init (GstMeshCacheParse * self)
{
  self->format = DEFAULT_FORMAT;
  self->prop_fps_n = DEFAULT_FPS_N;
  self->prop_fps_d = DEFAULT_FPS_D;
  gst_mesh_cache_parse_reset (self);

  /* Frames follow from offsets, never from upstream timestamps. */
  gst_base_parse_set_pts_interpolation (GST_BASE_PARSE (self), FALSE);
  gst_base_parse_set_infer_ts (GST_BASE_PARSE (self), FALSE);
}

/* PC2: the magic, version 1 and non-zero counts: certain. */
static void
pc2_type_find (GstTypeFind * tf, gpointer unused)
{
  const guint8 *d = gst_type_find_peek (tf, 0, PC2_HEADER_BYTES);

  if (d == NULL || memcmp (d, PC2_MAGIC, 12) != 0
      || GST_READ_UINT32_LE (d + 12) != 1 || GST_READ_UINT32_LE (d + 16) == 0
      || GST_READ_UINT32_LE (d + 28) == 0)
    return;
  gst_type_find_suggest_empty_simple (tf, GST_TYPE_FIND_MAXIMUM,
      PC2_MEDIA_TYPE);
}

/* MDD has no magic, so be conservative: only a file whose length is exactly
 * what its two counts announce (frames, vertices), with finite,
 * non-decreasing sample times, and then only "likely". */
static void
mdd_type_find (GstTypeFind * tf, gpointer unused)
{
  guint64 length = gst_type_find_get_length (tf), nf, nv, i, n;
  const guint8 *d = gst_type_find_peek (tf, 0, MDD_MIN_HEADER_BYTES);
  const guint8 *t;
  gfloat prev = -G_MAXFLOAT;

  if (d == NULL || length == 0)
    return;
  nf = GST_READ_UINT32_BE (d);
  nv = GST_READ_UINT32_BE (d + 4);
  if (nf < 1 || nf > MDD_MAX_FRAMES || nv < 1 || nv > GST_MESH_MAX_VERTICES
      || length != MDD_MIN_HEADER_BYTES + nf * 4 + nf * nv * 12)
    return;
  n = MIN (nf, 256);
  t = gst_type_find_peek (tf, MDD_MIN_HEADER_BYTES, (guint) n * 4);
  if (t == NULL)
    return;
  for (i = 0; i < n; i++) {
    gfloat v = GST_READ_FLOAT_BE (t + 4 * i);

    if (!isfinite (v) || v < prev)
      return;
    prev = v;
  }
  gst_type_find_suggest_empty_simple (tf, GST_TYPE_FIND_LIKELY,
      MDD_MEDIA_TYPE);
}

static GstStaticCaps pc2_caps = GST_STATIC_CAPS (PC2_MEDIA_TYPE);
static GstStaticCaps mdd_caps = GST_STATIC_CAPS (MDD_MEDIA_TYPE);

GST_TYPE_FIND_REGISTER_DEFINE (pc2, PC2_MEDIA_TYPE, GST_RANK_PRIMARY,
    pc2_type_find, "pc2", gst_static_caps_get (&pc2_caps), NULL, NULL)
/* Marginal: any typefinder with a magic number goes first. */
GST_TYPE_FIND_REGISTER_DEFINE (mdd, MDD_MEDIA_TYPE, GST_RANK_MARGINAL,
    mdd_type_find, "mdd", gst_static_caps_get (&mdd_caps), NULL, NULL)
