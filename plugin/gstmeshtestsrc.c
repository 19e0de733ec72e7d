/**
 * SECTION:element-meshtestsrc
 * @title: meshtestsrc
 * @see_also: meshcacheenc, meshrender
 *
 * meshtestsrc produces raw animated-mesh frames (`model/x-raw-mesh`) from the
 * built-in patterns of the meshwave library: `cloth`, a physically based
 * disc of fabric draping over a cylinder (the test scene of the published
 * codec), and `wave`, a travelling sine wave over a square grid. The frames
 * are the same floats that `meshwave` (the command-line tool) and the tests
 * see for the same settings.
 *
 * The frame rate is negotiated through the caps: it is fixated to 25/1 when
 * downstream accepts any rate. The topology (triangle list) is sent once as
 * the sticky `meshwave-topology` event after the caps and before the first
 * frame (see gstmeshcommon.h).
 *
 * Every buffer is one frame: PTS is the frame number times the frame
 * duration, DURATION is set and OFFSET is the frame number. With
 * #GstBaseSrc:num-buffers set, the stream has that many frames and its
 * duration is reported. Flushing seeks in TIME restart the generator and
 * simulate up to the target frame (cheap at the default size). With
 * #GstMeshTestSrc:is-live, frames are pushed in real time against the
 * pipeline clock, as videotestsrc is-live=true does.
 *
 * ## Example launch line
 * |[
 * gst-launch-1.0 -v meshtestsrc num-buffers=400 ! meshcacheenc ! filesink location=cloth.pc2
 * ]| Simulates 16 seconds of the cloth drape at 25 frames per second and
 * stores them as a PC2 point cache.
 * |[
 * gst-launch-1.0 meshtestsrc pattern=wave resolution=4096 is-live=true ! \
 *     model/x-raw-mesh,framerate=60/1 ! meshrender ! videoconvert ! \
 *     autovideosink
 * ]| Shows a live wave of about 4096 vertices at 60 frames per second.
 */
#ifdef HAVE_CONFIG_H
#include "config.h"
#endif

#include <string.h>

#include <gst/gst.h>
#include <gst/base/gstpushsrc.h>

#include "meshwave/meshwave.h"
#include "meshwave/meshio.h"
#include "meshwave/simulate.h"

#include "gstmeshcommon.h"
#include "gstmeshelements.h"

GST_DEBUG_CATEGORY_STATIC (gst_mesh_test_src_debug);
#define GST_CAT_DEFAULT gst_mesh_test_src_debug

/**
 * GstMeshTestSrcPattern:
 * @GST_MESH_TEST_SRC_CLOTH: a 0.36 m disc of fabric draping over a 0.18 m
 *   cylinder (a simulation: frame N depends on all frames before it)
 * @GST_MESH_TEST_SRC_WAVE: a travelling sine wave over a square grid
 *
 * The patterns meshtestsrc can produce.
 */
typedef enum
{
  GST_MESH_TEST_SRC_CLOTH = MW_PATTERN_CLOTH,
  GST_MESH_TEST_SRC_WAVE = MW_PATTERN_WAVE
} GstMeshTestSrcPattern;

#define GST_TYPE_MESH_TEST_SRC_PATTERN (gst_mesh_test_src_pattern_get_type ())
static GType gst_mesh_test_src_pattern_get_type (void);

static GType
gst_mesh_test_src_pattern_get_type (void)
{
  static GType type = 0;
  static const GEnumValue values[] = {
    {GST_MESH_TEST_SRC_CLOTH, "Cloth draping over a cylinder", "cloth"},
    {GST_MESH_TEST_SRC_WAVE, "Travelling sine wave over a grid", "wave"},
    {0, NULL, NULL}
  };

  if (g_once_init_enter (&type)) {
    GType t = g_enum_register_static ("GstMeshTestSrcPattern", values);
    g_once_init_leave (&type, t);
  }
  return type;
}

#define DEFAULT_PATTERN GST_MESH_TEST_SRC_CLOTH
#define DEFAULT_RESOLUTION 0
#define DEFAULT_IS_LIVE FALSE
#define DEFAULT_FPS_N 25
#define DEFAULT_FPS_D 1

enum
{
  PROP_0,
  PROP_PATTERN,
  PROP_RESOLUTION,
  PROP_IS_LIVE
};

#define GST_TYPE_MESH_TEST_SRC (gst_mesh_test_src_get_type ())
G_DECLARE_FINAL_TYPE (GstMeshTestSrc, gst_mesh_test_src, GST, MESH_TEST_SRC,
    GstPushSrc)

struct _GstMeshTestSrc
{
  GstPushSrc parent;

  /* properties, with the object lock */
  GstMeshTestSrcPattern pattern;
  guint resolution;

  /* counts for the current pattern and resolution, with the object lock;
   * known once a generator has been opened with these settings */
  gboolean counts_known;
  guint num_vertices;
  guint num_triangles;

  /* negotiated rate; 0/1 until caps are set */
  gint fps_n, fps_d;

  /* streaming state, with the stream lock */
  mw_sim *sim;
  gint sim_fps_n, sim_fps_d;    /* the rate sim was opened with */
  guint64 sim_frame;            /* the frame mw_sim_next_frame writes next */
  guint64 next_frame;           /* the frame fill() produces next */
  GstClockTime seek_time;       /* pending seek target, or NONE */
  gint64 num_frames;            /* frames in the stream, -1 for unlimited */
  gboolean topology_pending;
  gfloat *scratch;              /* 3 * num_vertices */
};

static const GstMeshField fields[] = {
  {PROP_PATTERN, G_STRUCT_OFFSET (GstMeshTestSrc, pattern)},
  {PROP_RESOLUTION, G_STRUCT_OFFSET (GstMeshTestSrc, resolution)},
  {0}
};

G_DEFINE_TYPE (GstMeshTestSrc, gst_mesh_test_src, GST_TYPE_PUSH_SRC)
GST_ELEMENT_REGISTER_DEFINE (meshtestsrc, "meshtestsrc", GST_RANK_NONE,
    GST_TYPE_MESH_TEST_SRC)

static GstStaticPadTemplate src_template = GST_STATIC_PAD_TEMPLATE ("src",
    GST_PAD_SRC,
    GST_PAD_ALWAYS,
    GST_STATIC_CAPS (GST_MESH_RAW_CAPS));

static void
gst_mesh_test_src_close_sim (GstMeshTestSrc * src)
{
  mw_sim_close (&src->sim);
  g_free (src->scratch);
  src->scratch = NULL;
  src->sim_frame = 0;
}

/* Opens a generator with the current settings at fps_n/fps_d and, with the
 * object lock, records its counts. Posts no message: callers do. */
static int
gst_mesh_test_src_open_sim (GstMeshTestSrc * src, gint fps_n, gint fps_d,
    mw_sim ** out)
{
  GstMeshTestSrcPattern pattern;
  guint resolution;
  guint nv, nt;
  int err;

  GST_OBJECT_LOCK (src);
  pattern = src->pattern;
  resolution = src->resolution;
  GST_OBJECT_UNLOCK (src);

  err = mw_sim_open (out, (mw_pattern) pattern, resolution,
      (double) fps_n / fps_d);
  if (err != MW_OK)
    return err;

  nv = mw_sim_num_vertices (*out);
  nt = mw_sim_num_triangles (*out);
  if (nv < 1 || nv > GST_MESH_MAX_VERTICES || nt > GST_MESH_MAX_TRIANGLES) {
    mw_sim_close (out);
    return MW_ELIMIT;
  }

  GST_OBJECT_LOCK (src);
  src->num_vertices = nv;
  src->num_triangles = nt;
  src->counts_known = TRUE;
  GST_OBJECT_UNLOCK (src);
  return MW_OK;
}

static gboolean
gst_mesh_test_src_ensure_counts (GstMeshTestSrc * src)
{
  mw_sim *sim = NULL;
  gboolean known;

  GST_OBJECT_LOCK (src);
  known = src->counts_known;
  GST_OBJECT_UNLOCK (src);
  if (known)
    return TRUE;

  if (gst_mesh_test_src_open_sim (src, DEFAULT_FPS_N, DEFAULT_FPS_D,
          &sim) != MW_OK)
    return FALSE;
  mw_sim_close (&sim);
  return TRUE;
}

static GstCaps *
gst_mesh_test_src_get_caps (GstBaseSrc * bsrc, GstCaps * filter)
{
  GstMeshTestSrc *src = GST_MESH_TEST_SRC (bsrc);
  GstCaps *caps;
  guint nv, nt;

  if (!gst_mesh_test_src_ensure_counts (src))
    return gst_pad_get_pad_template_caps (GST_BASE_SRC_PAD (bsrc));

  GST_OBJECT_LOCK (src);
  nv = src->num_vertices;
  nt = src->num_triangles;
  GST_OBJECT_UNLOCK (src);

  caps = gst_caps_new_simple (GST_MESH_RAW_MEDIA_TYPE,
      "format", G_TYPE_STRING, "F32LE",
      "vertices", G_TYPE_INT, (gint) nv,
      "triangles", G_TYPE_INT, (gint) nt,
      "framerate", GST_TYPE_FRACTION_RANGE, 1, G_MAXINT, G_MAXINT, 1, NULL);

  if (filter) {
    GstCaps *tmp = gst_caps_intersect_full (filter, caps,
        GST_CAPS_INTERSECT_FIRST);
    gst_caps_unref (caps);
    caps = tmp;
  }
  return caps;
}

static GstCaps *
gst_mesh_test_src_fixate (GstBaseSrc * bsrc, GstCaps * caps)
{
  GstStructure *s;

  caps = gst_caps_make_writable (caps);
  caps = gst_caps_truncate (caps);
  s = gst_caps_get_structure (caps, 0);
  gst_structure_fixate_field_nearest_fraction (s, "framerate", DEFAULT_FPS_N,
      DEFAULT_FPS_D);

  return GST_BASE_SRC_CLASS (gst_mesh_test_src_parent_class)->fixate (bsrc,
      caps);
}

static gboolean
gst_mesh_test_src_set_caps (GstBaseSrc * bsrc, GstCaps * caps)
{
  GstMeshTestSrc *src = GST_MESH_TEST_SRC (bsrc);
  guint nv, nt;
  gint fps_n, fps_d;
  gboolean ok;

  if (!gst_mesh_caps_parse (caps, &nv, &nt, &fps_n, &fps_d) || fps_n <= 0) {
    gst_mesh_post_caps_error (GST_ELEMENT (src), caps);
    return FALSE;
  }

  GST_OBJECT_LOCK (src);
  ok = src->counts_known && nv == src->num_vertices
      && nt == src->num_triangles;
  if (ok) {
    src->fps_n = fps_n;
    src->fps_d = fps_d;
  }
  GST_OBJECT_UNLOCK (src);
  if (!ok) {
    gchar *str = gst_caps_to_string (caps);

    GST_ELEMENT_ERROR (src, CORE, NEGOTIATION, (NULL),
        ("caps %s do not match the pattern's counts", str));
    g_free (str);
    return FALSE;
  }

  gst_base_src_set_blocksize (bsrc, nv * 3 * sizeof (gfloat));
  GST_DEBUG_OBJECT (src, "%u vertices, %u triangles at %d/%d fps", nv, nt,
      fps_n, fps_d);
  return TRUE;
}

static gboolean
gst_mesh_test_src_start (GstBaseSrc * bsrc)
{
  GstMeshTestSrc *src = GST_MESH_TEST_SRC (bsrc);
  mw_sim *sim = NULL;
  int err;

  /* Open one now so that bad settings fail the state change with a clear
   * message rather than a negotiation error later. */
  err = gst_mesh_test_src_open_sim (src, DEFAULT_FPS_N, DEFAULT_FPS_D, &sim);
  if (err != MW_OK) {
    GST_ELEMENT_ERROR (src, RESOURCE, SETTINGS,
        ("Could not create the test pattern"),
        ("mw_sim_open (pattern %d, resolution %u): %s", src->pattern,
            src->resolution, mw_strerror (err)));
    return FALSE;
  }
  mw_sim_close (&sim);

  src->fps_n = 0;
  src->fps_d = 1;
  src->next_frame = 0;
  src->seek_time = GST_CLOCK_TIME_NONE;
  src->topology_pending = TRUE;

  /* num-buffers is the length of the stream, so that a seek does not
   * restart GstBaseSrc's countdown: we count frames ourselves. */
  src->num_frames = bsrc->num_buffers > 0 ? bsrc->num_buffers : -1;
  bsrc->num_buffers_left = -1;
  return TRUE;
}

static gboolean
gst_mesh_test_src_stop (GstBaseSrc * bsrc)
{
  GstMeshTestSrc *src = GST_MESH_TEST_SRC (bsrc);

  gst_mesh_test_src_close_sim (src);
  return TRUE;
}

static gboolean
gst_mesh_test_src_is_seekable (GstBaseSrc * bsrc)
{
  return !gst_base_src_is_live (bsrc);
}

static gboolean
gst_mesh_test_src_do_seek (GstBaseSrc * bsrc, GstSegment * segment)
{
  GstMeshTestSrc *src = GST_MESH_TEST_SRC (bsrc);

  if (segment->format != GST_FORMAT_TIME || segment->rate < 0.0) {
    GST_DEBUG_OBJECT (src, "only forward seeks in TIME are supported");
    return FALSE;
  }
  segment->time = segment->start;
  /* Resolved to a frame in fill(), where the rate is known. */
  src->seek_time = segment->position;
  GST_DEBUG_OBJECT (src, "seek to %" GST_TIME_FORMAT,
      GST_TIME_ARGS (segment->position));
  return TRUE;
}

static GstClockTime
gst_mesh_test_src_frame_time (GstMeshTestSrc * src, guint64 frame)
{
  return gst_mesh_frame_time (src->fps_n, src->fps_d, frame);
}

static void
gst_mesh_test_src_get_times (GstBaseSrc * bsrc, GstBuffer * buffer,
    GstClockTime * start, GstClockTime * end)
{
  /* Live: let GstBaseSrc wait for the clock to reach each frame's time. */
  if (gst_base_src_is_live (bsrc)) {
    GstClockTime ts = GST_BUFFER_PTS (buffer);

    if (GST_CLOCK_TIME_IS_VALID (ts)) {
      *start = ts;
      if (GST_BUFFER_DURATION_IS_VALID (buffer))
        *end = ts + GST_BUFFER_DURATION (buffer);
    }
  } else {
    *start = GST_CLOCK_TIME_NONE;
    *end = GST_CLOCK_TIME_NONE;
  }
}

static gboolean
gst_mesh_test_src_query (GstBaseSrc * bsrc, GstQuery * query)
{
  GstMeshTestSrc *src = GST_MESH_TEST_SRC (bsrc);
  gint fps_n, fps_d;
  gint64 num_frames;

  GST_OBJECT_LOCK (src);
  fps_n = src->fps_n;
  fps_d = src->fps_d;
  num_frames = src->num_frames;
  GST_OBJECT_UNLOCK (src);
  if (!GST_OBJECT_FLAG_IS_SET (src, GST_BASE_SRC_FLAG_STARTED))
    num_frames = bsrc->num_buffers > 0 ? bsrc->num_buffers : -1;

  switch (GST_QUERY_TYPE (query)) {
    case GST_QUERY_DURATION:{
      GstFormat format;

      gst_query_parse_duration (query, &format, NULL);
      if (num_frames < 0)
        break;
      if (format == GST_FORMAT_DEFAULT) {
        gst_query_set_duration (query, format, num_frames);
        return TRUE;
      }
      if (format == GST_FORMAT_TIME && fps_n > 0) {
        gst_query_set_duration (query, format,
            gst_util_uint64_scale (num_frames, (guint64) fps_d * GST_SECOND,
                fps_n));
        return TRUE;
      }
      break;
    }
    case GST_QUERY_CONVERT:{
      GstFormat sf, df;
      gint64 sv, dv;

      gst_query_parse_convert (query, &sf, &sv, &df, NULL);
      if (sf == df) {
        dv = sv;
      } else if (fps_n <= 0 || sv < 0) {
        break;
      } else if (sf == GST_FORMAT_DEFAULT && df == GST_FORMAT_TIME) {
        dv = gst_util_uint64_scale (sv, (guint64) fps_d * GST_SECOND, fps_n);
      } else if (sf == GST_FORMAT_TIME && df == GST_FORMAT_DEFAULT) {
        dv = gst_util_uint64_scale (sv, fps_n, (guint64) fps_d * GST_SECOND);
      } else {
        break;
      }
      gst_query_set_convert (query, sf, sv, df, dv);
      return TRUE;
    }
    case GST_QUERY_LATENCY:
      if (fps_n > 0) {
        GstClockTime latency = gst_util_uint64_scale (GST_SECOND, fps_d,
            fps_n);

        gst_query_set_latency (query, gst_base_src_is_live (bsrc), latency,
            GST_CLOCK_TIME_NONE);
        return TRUE;
      }
      break;
    default:
      break;
  }
  return GST_BASE_SRC_CLASS (gst_mesh_test_src_parent_class)->query (bsrc,
      query);
}

/* Makes src->sim ready to write frame src->next_frame. */
static GstFlowReturn
gst_mesh_test_src_prepare_sim (GstMeshTestSrc * src)
{
  guint nv_before = src->num_vertices, nt_before = src->num_triangles;
  guint nv;
  int err;

  if (src->sim && (src->sim_fps_n != src->fps_n
          || src->sim_fps_d != src->fps_d || src->sim_frame > src->next_frame))
    gst_mesh_test_src_close_sim (src);

  if (src->sim == NULL) {
    err = gst_mesh_test_src_open_sim (src, src->fps_n, src->fps_d, &src->sim);
    if (err != MW_OK) {
      GST_ELEMENT_ERROR (src, RESOURCE, SETTINGS,
          ("Could not create the test pattern"),
          ("mw_sim_open: %s", mw_strerror (err)));
      return GST_FLOW_ERROR;
    }
    nv = mw_sim_num_vertices (src->sim);
    if (nv != nv_before || mw_sim_num_triangles (src->sim) != nt_before) {
      /* Cannot happen unless the library changes counts with the rate. */
      GST_ELEMENT_ERROR (src, CORE, NEGOTIATION, (NULL),
          ("the pattern's counts changed with the frame rate"));
      return GST_FLOW_NOT_NEGOTIATED;
    }
    src->scratch = g_new (gfloat, (gsize) nv * 3);
    src->sim_fps_n = src->fps_n;
    src->sim_fps_d = src->fps_d;
    src->sim_frame = 0;
  }

  /* The cloth is a simulation: the only way to frame N is through 0..N-1. */
  while (src->sim_frame < src->next_frame) {
    mw_sim_next_frame (src->sim, src->scratch);
    src->sim_frame++;
  }
  return GST_FLOW_OK;
}

static GstFlowReturn
gst_mesh_test_src_fill (GstPushSrc * psrc, GstBuffer * buffer)
{
  GstMeshTestSrc *src = GST_MESH_TEST_SRC (psrc);
  GstBaseSrc *bsrc = GST_BASE_SRC (psrc);
  GstClockTime pts, next_pts;
  GstFlowReturn ret;
  GstMapInfo map;
  gsize frame_bytes;
  guint nv;

  if (src->fps_n <= 0)
    return GST_FLOW_NOT_NEGOTIATED;

  if (GST_CLOCK_TIME_IS_VALID (src->seek_time)) {
    src->next_frame = gst_util_uint64_scale (src->seek_time, src->fps_n,
        (guint64) src->fps_d * GST_SECOND);
    src->seek_time = GST_CLOCK_TIME_NONE;
  }

  if (src->num_frames >= 0 && src->next_frame >= (guint64) src->num_frames)
    return GST_FLOW_EOS;
  pts = gst_mesh_test_src_frame_time (src, src->next_frame);
  next_pts = gst_mesh_test_src_frame_time (src, src->next_frame + 1);
  if (GST_CLOCK_TIME_IS_VALID (bsrc->segment.stop)
      && pts >= bsrc->segment.stop)
    return GST_FLOW_EOS;

  ret = gst_mesh_test_src_prepare_sim (src);
  if (ret != GST_FLOW_OK)
    return ret;

  if (src->topology_pending) {
    GstEvent *ev = gst_mesh_topology_event_new (src->num_vertices,
        mw_sim_triangles (src->sim), src->num_triangles);

    GST_DEBUG_OBJECT (src, "sending topology: %u triangles",
        src->num_triangles);
    gst_pad_push_event (GST_BASE_SRC_PAD (src), ev);
    src->topology_pending = FALSE;
  }

  nv = src->num_vertices;
  frame_bytes = (gsize) nv * 3 * sizeof (gfloat);
  if (gst_buffer_get_size (buffer) != frame_bytes) {
    gsize offset, maxsize;

    gst_buffer_get_sizes (buffer, &offset, &maxsize);
    if (maxsize - offset < frame_bytes) {
      GST_ELEMENT_ERROR (src, RESOURCE, FAILED, (NULL),
          ("buffer of %" G_GSIZE_FORMAT " bytes for a frame of %"
              G_GSIZE_FORMAT, gst_buffer_get_size (buffer), frame_bytes));
      return GST_FLOW_ERROR;
    }
    gst_buffer_set_size (buffer, frame_bytes);
  }

  if (!gst_buffer_map (buffer, &map, GST_MAP_WRITE)) {
    GST_ELEMENT_ERROR (src, RESOURCE, WRITE, (NULL), ("could not map buffer"));
    return GST_FLOW_ERROR;
  }
  /* model/x-raw-mesh is little-endian whatever the host. */
  mw_sim_next_frame (src->sim, src->scratch);
  mw_cache_frame_from_host (src->scratch, map.data, nv, 0);
  gst_buffer_unmap (buffer, &map);
  src->sim_frame++;

  GST_BUFFER_PTS (buffer) = pts;
  GST_BUFFER_DTS (buffer) = GST_CLOCK_TIME_NONE;
  GST_BUFFER_DURATION (buffer) = next_pts - pts;
  GST_BUFFER_OFFSET (buffer) = src->next_frame;
  GST_BUFFER_OFFSET_END (buffer) = src->next_frame + 1;
  src->next_frame++;

  return GST_FLOW_OK;
}

static void
gst_mesh_test_src_set_property (GObject * object, guint prop_id,
    const GValue * value, GParamSpec * pspec)
{
  GstMeshTestSrc *src = GST_MESH_TEST_SRC (object);

  if (prop_id == PROP_IS_LIVE) {
    gst_base_src_set_live (GST_BASE_SRC (src), g_value_get_boolean (value));
    return;
  }
  gst_mesh_field_set_property (object, prop_id, value, pspec);
  /* The pattern and resolution make the counts. */
  GST_OBJECT_LOCK (src);
  src->counts_known = FALSE;
  GST_OBJECT_UNLOCK (src);
}

static void
gst_mesh_test_src_get_property (GObject * object, guint prop_id,
    GValue * value, GParamSpec * pspec)
{
  if (prop_id == PROP_IS_LIVE)
    g_value_set_boolean (value, gst_base_src_is_live (GST_BASE_SRC (object)));
  else
    gst_mesh_field_get_property (object, prop_id, value, pspec);
}

static void
gst_mesh_test_src_finalize (GObject * object)
{
  GstMeshTestSrc *src = GST_MESH_TEST_SRC (object);

  gst_mesh_test_src_close_sim (src);
  G_OBJECT_CLASS (gst_mesh_test_src_parent_class)->finalize (object);
}

static void
gst_mesh_test_src_class_init (GstMeshTestSrcClass * klass)
{
  GObjectClass *gobject_class = G_OBJECT_CLASS (klass);
  GstElementClass *element_class = GST_ELEMENT_CLASS (klass);
  GstBaseSrcClass *bsrc_class = GST_BASE_SRC_CLASS (klass);
  GstPushSrcClass *psrc_class = GST_PUSH_SRC_CLASS (klass);

  GST_DEBUG_CATEGORY_INIT (gst_mesh_test_src_debug, "meshtestsrc", 0,
      "meshwave test source");

  gst_mesh_class_install_fields (gobject_class, fields);
  gobject_class->set_property = gst_mesh_test_src_set_property;
  gobject_class->get_property = gst_mesh_test_src_get_property;
  gobject_class->finalize = gst_mesh_test_src_finalize;

  /**
   * GstMeshTestSrc:pattern:
   *
   * The animation to produce.
   */
  g_object_class_install_property (gobject_class, PROP_PATTERN,
      g_param_spec_enum ("pattern", "Pattern", "The animation to produce",
          GST_TYPE_MESH_TEST_SRC_PATTERN, DEFAULT_PATTERN,
          G_PARAM_READWRITE | G_PARAM_STATIC_STRINGS |
          GST_PARAM_MUTABLE_READY));
  /**
   * GstMeshTestSrc:resolution:
   *
   * The approximate vertex count; the pattern rounds it to what its grid
   * can make. 0 takes the pattern's default (about 441 vertices and 800
   * triangles for the cloth).
   */
  g_object_class_install_property (gobject_class, PROP_RESOLUTION,
      g_param_spec_uint ("resolution", "Resolution",
          "Approximate vertex count (0 = the pattern's default)",
          0, GST_MESH_MAX_VERTICES, DEFAULT_RESOLUTION,
          G_PARAM_READWRITE | G_PARAM_STATIC_STRINGS |
          GST_PARAM_MUTABLE_READY));
  /**
   * GstMeshTestSrc:is-live:
   *
   * Produce frames in real time against the pipeline clock, as a live
   * source (a simulation running now) does.
   */
  g_object_class_install_property (gobject_class, PROP_IS_LIVE,
      g_param_spec_boolean ("is-live", "Is Live",
          "Produce frames in real time against the clock", DEFAULT_IS_LIVE,
          G_PARAM_READWRITE | G_PARAM_STATIC_STRINGS |
          GST_PARAM_MUTABLE_READY));

  gst_element_class_set_static_metadata (element_class,
      "Mesh animation test source", "Source/Mesh",
      "Produces animated mesh frames from built-in patterns (cloth, wave)",
      "meshwave developers");
  gst_element_class_add_static_pad_template (element_class, &src_template);

  bsrc_class->get_caps = GST_DEBUG_FUNCPTR (gst_mesh_test_src_get_caps);
  bsrc_class->fixate = GST_DEBUG_FUNCPTR (gst_mesh_test_src_fixate);
  bsrc_class->set_caps = GST_DEBUG_FUNCPTR (gst_mesh_test_src_set_caps);
  bsrc_class->start = GST_DEBUG_FUNCPTR (gst_mesh_test_src_start);
  bsrc_class->stop = GST_DEBUG_FUNCPTR (gst_mesh_test_src_stop);
  bsrc_class->is_seekable = GST_DEBUG_FUNCPTR (gst_mesh_test_src_is_seekable);
  bsrc_class->do_seek = GST_DEBUG_FUNCPTR (gst_mesh_test_src_do_seek);
  bsrc_class->get_times = GST_DEBUG_FUNCPTR (gst_mesh_test_src_get_times);
  bsrc_class->query = GST_DEBUG_FUNCPTR (gst_mesh_test_src_query);
  psrc_class->fill = GST_DEBUG_FUNCPTR (gst_mesh_test_src_fill);

  gst_type_mark_as_plugin_api (GST_TYPE_MESH_TEST_SRC_PATTERN, 0);
}

static void
gst_mesh_test_src_init (GstMeshTestSrc * src)
{
  src->pattern = DEFAULT_PATTERN;
  src->resolution = DEFAULT_RESOLUTION;
  src->fps_n = 0;
  src->fps_d = 1;
  src->seek_time = GST_CLOCK_TIME_NONE;
  src->num_frames = -1;

  gst_base_src_set_format (GST_BASE_SRC (src), GST_FORMAT_TIME);
  gst_base_src_set_live (GST_BASE_SRC (src), DEFAULT_IS_LIVE);
}
