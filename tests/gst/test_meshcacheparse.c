/* meshcacheparse: the cow from ../shared/data (skipped when absent) frame for
 * frame against the file's own floats, in pull and push mode; truncated
 * files, garbage, a topology of the wrong size, seeking, and MDD. The
 * expected values are read from the files here, not through the library. */
#include "gstmesh_test.h"

typedef struct
{
  gchar *pc2, *obj;             /* paths */
  guint8 *bytes;                /* the PC2 file */
  gsize size;
  guint nv, nf;
  guint32 *faces;               /* from the OBJ's f lines, 0-based */
  guint nt;
} Cow;

static gboolean
cow_load (Cow * c)
{
  gchar *text = NULL;
  gchar **lines;
  GArray *faces;
  guint i;

  memset (c, 0, sizeof (*c));
  c->pc2 = data_file ("cow.pc2");
  c->obj = data_file ("cow.obj");
  if (c->pc2 == NULL || c->obj == NULL)
    return FALSE;
  fail_unless (g_file_get_contents (c->pc2, (gchar **) & c->bytes, &c->size,
          NULL));
  fail_unless (c->size >= 32 && memcmp (c->bytes, "POINTCACHE2", 12) == 0);
  c->nv = GST_READ_UINT32_LE (c->bytes + 16);
  c->nf = GST_READ_UINT32_LE (c->bytes + 28);
  fail_unless_equals_int (c->nv, 2904);
  fail_unless_equals_int (c->nf, 204);
  fail_unless_equals_uint64 (c->size, 32 + (guint64) c->nv * c->nf * 12);

  fail_unless (g_file_get_contents (c->obj, &text, NULL, NULL));
  lines = g_strsplit (text, "\n", -1);
  faces = g_array_new (FALSE, FALSE, sizeof (guint32));
  for (i = 0; lines[i]; i++) {
    guint a, b, d;

    if (sscanf (lines[i], "f %u %u %u", &a, &b, &d) == 3) {
      guint32 t[3] = { a - 1, b - 1, d - 1 };
      g_array_append_vals (faces, t, 3);
    }
  }
  c->nt = faces->len / 3;
  c->faces = (guint32 *) g_array_free (faces, FALSE);
  g_strfreev (lines);
  g_free (text);
  fail_unless_equals_int (c->nt, 5804);
  return TRUE;
}

static void
cow_clear (Cow * c)
{
  g_free (c->pc2);
  g_free (c->obj);
  g_free (c->bytes);
  g_free (c->faces);
}

static const guint8 *
cow_frame (Cow * c, guint i)
{
  return c->bytes + 32 + (gsize) i * c->nv * 12;
}

static void
check_frames (RunResult * r, Cow * c, guint first, guint count, gint fps_n)
{
  guint i;

  fail_unless_equals_int (r->buffers->len, count);
  for (i = 0; i < count; i++) {
    GstBuffer *buf = g_ptr_array_index (r->buffers, i);
    guint f = first + i;

    fail_unless_equals_uint64 (GST_BUFFER_PTS (buf),
        gst_util_uint64_scale (f, GST_SECOND, fps_n));
    fail_unless_equals_uint64 (GST_BUFFER_DURATION (buf),
        gst_util_uint64_scale (f + 1, GST_SECOND, fps_n) -
        gst_util_uint64_scale (f, GST_SECOND, fps_n));
    fail_unless_equals_uint64 (GST_BUFFER_OFFSET (buf), f);
    fail_unless (buffer_equals (buf, cow_frame (c, f), (gsize) c->nv * 12),
        "frame %u differs from the file", f);
  }
}

static void
check_topology (RunResult * r, Cow * c)
{
  guint nv, nt;
  GstBuffer *tri;
  guint cv, ct;
  gint n, d;

  fail_unless (r->caps != NULL);
  fail_unless (gst_mesh_caps_parse (r->caps, &cv, &ct, &n, &d));
  fail_unless_equals_int (cv, c->nv);
  fail_unless_equals_int (ct, c->nt);
  fail_unless_equals_int (n, 25);
  fail_unless_equals_int (d, 1);

  fail_unless (r->topology != NULL, "no topology event");
  fail_unless (r->topology_after_caps, "topology before caps");
  fail_unless (r->topology_before_buffer, "topology after the first frame");
  fail_unless (gst_mesh_topology_event_parse (r->topology, &nv, &nt, &tri));
  fail_unless_equals_int (nv, c->nv);
  fail_unless_equals_int (nt, c->nt);
  fail_unless (buffer_equals (tri, (const guint8 *) c->faces,
          (gsize) c->nt * 12), "topology differs from the OBJ's faces");
  gst_buffer_unref (tri);
}

static void
run_cow (const gchar * via)
{
  Cow c;
  RunResult r;
  gchar *desc;

  SKIP_IF_NULL (cow_load (&c) ? c.pc2 : NULL, "MESHWAVE_DATA cow.pc2");
  run_result_init (&r);
  desc = g_strdup_printf ("filesrc location=\"%s\" %s ! meshcacheparse "
      "topology-location=\"%s\" ! fakesink name=sink", c.pc2, via, c.obj);
  fail_unless (run_pipeline (desc, &r));
  fail_unless (r.error == NULL, "unexpected error");
  fail_unless (r.eos);
  fail_unless_equals_int (r.warnings->len, 0);
  check_topology (&r, &c);
  check_frames (&r, &c, 0, c.nf, 25);
  fail_unless_equals_int (r.topology_events, 1);
  g_free (desc);
  run_result_clear (&r);
  cow_clear (&c);
}

GST_START_TEST (test_cow_pull)
{
  run_cow ("");
}

GST_END_TEST;

GST_START_TEST (test_cow_push)
{
  run_cow ("! queue");
}

GST_END_TEST;

static gchar *
write_temp (const gchar * dir, const gchar * name, const guint8 * data,
    gsize size)
{
  gchar *path = g_build_filename (dir, name, NULL);

  fail_unless (g_file_set_contents (path, (const gchar *) data, size, NULL));
  return path;
}

static void
run_truncated (gsize extra, const gchar * via)
{
  Cow c;
  RunResult r;
  gchar *dir, *path, *desc;

  SKIP_IF_NULL (cow_load (&c) ? c.pc2 : NULL, "MESHWAVE_DATA cow.pc2");
  dir = make_temp_dir ();
  path = write_temp (dir, "cut.pc2", c.bytes, 32 + (gsize) 100 * c.nv * 12
      + extra);
  run_result_init (&r);
  desc = g_strdup_printf ("filesrc location=\"%s\" %s ! meshcacheparse "
      "topology-location=\"%s\" ! fakesink name=sink", path, via, c.obj);
  fail_unless (run_pipeline (desc, &r));
  fail_unless (r.error == NULL, "a truncated file is not an error");
  fail_unless (r.eos);
  fail_unless_equals_int (r.warnings->len, 1);
  fail_unless (run_result_has_warning (&r, "truncated"));
  check_frames (&r, &c, 0, 100, 25);
  g_free (desc);
  g_free (path);
  run_result_clear (&r);
  remove_temp_dir (dir);
  cow_clear (&c);
}

GST_START_TEST (test_truncated_partial_frame)
{
  run_truncated (5000, "");
  run_truncated (5000, "! queue");
}

GST_END_TEST;

GST_START_TEST (test_truncated_on_frame_boundary)
{
  run_truncated (0, "");
  run_truncated (0, "! queue");
}

GST_END_TEST;

/* Push mode with no known size (appsrc): the cut is found while draining. */
static void
run_appsrc (const guint8 * data, gsize size, const gchar * props,
    RunResult * r)
{
  gchar *desc = g_strdup_printf ("appsrc name=src format=bytes ! "
      "meshcacheparse %s ! fakesink name=sink", props);
  GstElement *pipeline = gst_parse_launch (desc, NULL);
  GstElement *src;
  GstFlowReturn ret;
  gsize off;

  fail_unless (pipeline != NULL);
  run_result_attach (r, pipeline);
  src = gst_bin_get_by_name (GST_BIN (pipeline), "src");
  gst_element_set_state (pipeline, GST_STATE_PLAYING);
  for (off = 0; off < size; off += 10000) {
    gsize n = MIN (10000, size - off);
    GstBuffer *buf = gst_buffer_new_memdup (data + off, n);

    g_signal_emit_by_name (src, "push-buffer", buf, &ret);
    gst_buffer_unref (buf);
    if (ret != GST_FLOW_OK)
      break;
  }
  g_signal_emit_by_name (src, "end-of-stream", &ret);
  run_result_wait (r, pipeline);
  gst_element_set_state (pipeline, GST_STATE_NULL);
  gst_object_unref (src);
  gst_object_unref (pipeline);
  g_free (desc);
}

GST_START_TEST (test_truncated_unknown_size)
{
  Cow c;
  RunResult r;
  gchar *props;
  gsize sizes[2] = { 0, 777 };
  guint k;

  SKIP_IF_NULL (cow_load (&c) ? c.pc2 : NULL, "MESHWAVE_DATA cow.pc2");
  props = g_strdup_printf ("topology-location=\"%s\"", c.obj);
  for (k = 0; k < 2; k++) {
    run_result_init (&r);
    run_appsrc (c.bytes, 32 + (gsize) 60 * c.nv * 12 + sizes[k], props, &r);
    fail_unless (r.error == NULL);
    fail_unless (r.eos);
    fail_unless (run_result_has_warning (&r, "truncated"),
        "no warning for a cut after %" G_GSIZE_FORMAT " bytes", sizes[k]);
    check_frames (&r, &c, 0, 60, 25);
    run_result_clear (&r);
  }
  /* The whole file that way: no warning. */
  run_result_init (&r);
  run_appsrc (c.bytes, c.size, props, &r);
  fail_unless (r.error == NULL && r.eos);
  fail_unless_equals_int (r.warnings->len, 0);
  check_frames (&r, &c, 0, c.nf, 25);
  check_topology (&r, &c);
  run_result_clear (&r);
  g_free (props);
  cow_clear (&c);
}

GST_END_TEST;

static void
expect_error (const gchar * path, const gchar * props, const gchar * needle,
    const gchar * needle2)
{
  RunResult r;
  gchar *desc = g_strdup_printf ("filesrc location=\"%s\" ! meshcacheparse "
      "%s ! fakesink name=sink", path, props);

  run_result_init (&r);
  fail_unless (run_pipeline (desc, &r));
  fail_unless (r.error != NULL, "no error for %s %s", path, props);
  fail_unless (run_result_error_has (&r, needle), "error lacks \"%s\"",
      needle);
  if (needle2)
    fail_unless (run_result_error_has (&r, needle2), "error lacks \"%s\"",
        needle2);
  fail_unless_equals_int (r.buffers->len, 0);
  run_result_clear (&r);
  g_free (desc);
}

GST_START_TEST (test_garbage)
{
  gchar *dir = make_temp_dir (), *path;
  GRand *rand = g_rand_new_with_seed (1234);
  guint8 junk[20000];
  guint i;

  for (i = 0; i < sizeof (junk); i++)
    junk[i] = g_rand_int_range (rand, 0, 256);
  g_rand_free (rand);

  path = write_temp (dir, "junk.pc2", junk, sizeof (junk));
  expect_error (path, "", "Not a PC2 or MDD", NULL);
  g_free (path);

  path = write_temp (dir, "text.pc2", (const guint8 *)
      "this is not a point cache at all\n", 33);
  expect_error (path, "", "Not a PC2 or MDD", NULL);
  g_free (path);

  path = write_temp (dir, "tiny.pc2", (const guint8 *) "POI", 3);
  expect_error (path, "", "point cache", NULL);
  g_free (path);

  /* The magic, then nonsense: no vertices. */
  memcpy (junk, "POINTCACHE2\0\1\0\0\0\0\0\0\0", 20);
  path = write_temp (dir, "novert.pc2", junk, 32);
  expect_error (path, "", "header", NULL);
  g_free (path);

  /* Forced format that the bytes are not. */
  path = write_temp (dir, "mdd.bin", (const guint8 *)
      "\0\0\0\1\0\0\0\1\0\0\0\0\0\0\0\0\0\0\0\0\0\0\0\0", 24);
  expect_error (path, "format=pc2", "Not a PC2", NULL);
  g_free (path);

  remove_temp_dir (dir);
}

GST_END_TEST;

GST_START_TEST (test_topology_mismatch)
{
  Cow c;
  gchar *dir, *obj, *props;

  SKIP_IF_NULL (cow_load (&c) ? c.pc2 : NULL, "MESHWAVE_DATA cow.pc2");
  dir = make_temp_dir ();
  obj = write_temp (dir, "tri.obj", (const guint8 *)
      "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n", 32);
  props = g_strdup_printf ("topology-location=\"%s\"", obj);
  expect_error (c.pc2, props, "3 vertices", "2904");
  g_free (props);

  props = g_strdup_printf ("topology=\"%s/missing.obj\"", dir);
  expect_error (c.pc2, props, "missing.obj", NULL);
  g_free (props);

  g_free (obj);
  remove_temp_dir (dir);
  cow_clear (&c);
}

GST_END_TEST;

static GstSample *
pull_preroll (GstElement * sink)
{
  GstSample *s = NULL;

  g_signal_emit_by_name (sink, "pull-preroll", &s);
  return s;
}

/* The first frame that reaches the sink pad after a flush, before
 * basesink's own clipping could hide an extra one. */
typedef struct
{
  GMutex lock;
  gboolean waiting;
  GstClockTime first_pts;
} FirstAfterFlush;

static GstPadProbeReturn
first_after_flush_probe (GstPad * pad, GstPadProbeInfo * info, gpointer data)
{
  FirstAfterFlush *f = data;

  g_mutex_lock (&f->lock);
  if (info->type & GST_PAD_PROBE_TYPE_BUFFER) {
    if (f->waiting) {
      f->first_pts = GST_BUFFER_PTS (GST_PAD_PROBE_INFO_BUFFER (info));
      f->waiting = FALSE;
    }
  } else if (GST_EVENT_TYPE (GST_PAD_PROBE_INFO_EVENT (info)) ==
      GST_EVENT_FLUSH_STOP) {
    f->waiting = TRUE;
    f->first_pts = GST_CLOCK_TIME_NONE;
  }
  g_mutex_unlock (&f->lock);
  return GST_PAD_PROBE_OK;
}

static void
seek_and_check (GstElement * pipeline, GstElement * sink, Cow * c,
    GstSeekFlags flags, GstClockTime target, guint frame)
{
  static FirstAfterFlush faf;
  static GstElement *probed;
  GstSample *s;
  GstBuffer *buf;
  gint64 pos = -1;

  if (probed != sink) {
    GstPad *pad = gst_element_get_static_pad (sink, "sink");

    if (probed == NULL)
      g_mutex_init (&faf.lock);
    gst_pad_add_probe (pad, GST_PAD_PROBE_TYPE_BUFFER |
        GST_PAD_PROBE_TYPE_EVENT_FLUSH, first_after_flush_probe, &faf,
        NULL);
    gst_object_unref (pad);
    probed = sink;
  }

  fail_unless (gst_element_seek_simple (pipeline, GST_FORMAT_TIME,
          GST_SEEK_FLAG_FLUSH | flags, target));
  fail_unless_equals_int (gst_element_get_state (pipeline, NULL, NULL, -1),
      GST_STATE_CHANGE_SUCCESS);
  s = pull_preroll (sink);
  fail_unless (s != NULL);
  buf = gst_sample_get_buffer (s);
  fail_unless_equals_uint64 (GST_BUFFER_PTS (buf), frame * 40 * GST_MSECOND);
  fail_unless (buffer_equals (buf, cow_frame (c, frame), (gsize) c->nv * 12),
      "seek to %" GST_TIME_FORMAT " gave the wrong frame",
      GST_TIME_ARGS (target));
  g_mutex_lock (&faf.lock);
  fail_unless_equals_uint64 (faf.first_pts, frame * 40 * GST_MSECOND);
  g_mutex_unlock (&faf.lock);
  fail_unless (gst_element_query_position (pipeline, GST_FORMAT_TIME, &pos));
  fail_unless (pos >= (gint64) (frame * 40 * GST_MSECOND)
      && pos <= (gint64) (target + 40 * GST_MSECOND),
      "position %" GST_TIME_FORMAT, GST_TIME_ARGS (pos));
  gst_sample_unref (s);
}

/* desc, paused and prerolled; *sink its appsink "sink" (a reference). */
static GstElement *
paused_pipeline (const gchar * desc, GstElement ** sink)
{
  GstElement *pipeline = gst_parse_launch (desc, NULL);

  fail_unless (pipeline != NULL);
  *sink = gst_bin_get_by_name (GST_BIN (pipeline), "sink");
  gst_element_set_state (pipeline, GST_STATE_PAUSED);
  fail_unless_equals_int (gst_element_get_state (pipeline, NULL, NULL, -1),
      GST_STATE_CHANGE_SUCCESS);
  return pipeline;
}

static void
run_seek (const gchar * via)
{
  Cow c;
  GstElement *pipeline, *sink;
  gchar *desc;
  gint64 dur = -1;

  SKIP_IF_NULL (cow_load (&c) ? c.pc2 : NULL, "MESHWAVE_DATA cow.pc2");
  desc = g_strdup_printf ("filesrc location=\"%s\" %s ! meshcacheparse "
      "topology-location=\"%s\" ! appsink name=sink sync=false", c.pc2, via, c.obj);
  pipeline = paused_pipeline (desc, &sink);

  fail_unless (gst_element_query_duration (pipeline, GST_FORMAT_TIME, &dur));
  fail_unless_equals_int64 (dur, 204 * 40 * GST_MSECOND);

  /* Reverse playback is refused, not played forwards. */
  fail_if (gst_element_seek (pipeline, -1.0, GST_FORMAT_TIME,
          GST_SEEK_FLAG_FLUSH, GST_SEEK_TYPE_SET, 0, GST_SEEK_TYPE_SET,
          4 * GST_SECOND), "a seek at rate -1 was accepted");

  seek_and_check (pipeline, sink, &c, GST_SEEK_FLAG_ACCURATE,
      4 * GST_SECOND, 100);
  seek_and_check (pipeline, sink, &c, 0, 6 * GST_SECOND + 20 * GST_MSECOND,
      150);
  seek_and_check (pipeline, sink, &c, GST_SEEK_FLAG_ACCURATE,
      40 * GST_MSECOND, 1);
  seek_and_check (pipeline, sink, &c, 0, 0, 0);
  seek_and_check (pipeline, sink, &c, GST_SEEK_FLAG_ACCURATE,
      203 * 40 * GST_MSECOND, 203);
  /* Every frame is a sync point: KEY_UNIT snaps to a frame's start. */
  seek_and_check (pipeline, sink, &c, GST_SEEK_FLAG_KEY_UNIT,
      6 * GST_SECOND + 20 * GST_MSECOND, 150);
  seek_and_check (pipeline, sink, &c, GST_SEEK_FLAG_KEY_UNIT |
      GST_SEEK_FLAG_SNAP_AFTER, 6 * GST_SECOND + 10 * GST_MSECOND, 151);
  seek_and_check (pipeline, sink, &c, GST_SEEK_FLAG_KEY_UNIT |
      GST_SEEK_FLAG_SNAP_NEAREST, 6 * GST_SECOND + 30 * GST_MSECOND, 151);

  gst_element_set_state (pipeline, GST_STATE_NULL);
  gst_object_unref (sink);
  gst_object_unref (pipeline);
  g_free (desc);
  cow_clear (&c);
}

GST_START_TEST (test_seek_pull)
{
  run_seek ("");
}

GST_END_TEST;

GST_START_TEST (test_seek_push)
{
  run_seek ("! queue");
}

GST_END_TEST;

/* An MDD made here from the cow's first frames: big-endian floats, a time
 * per frame. Uniform times give the rate; irregular ones leave it to the
 * framerate property. */
static guint8 *
make_mdd (Cow * c, guint nf, gdouble fps, gboolean irregular, gsize * size)
{
  gsize hb = 8 + (gsize) nf * 4, fb = (gsize) c->nv * 12, i;
  guint8 *m = g_malloc (hb + nf * fb);
  guint f;

  GST_WRITE_UINT32_BE (m, nf);
  GST_WRITE_UINT32_BE (m + 4, c->nv);
  for (f = 0; f < nf; f++) {
    gdouble t = f / fps;

    if (irregular && f % 3 == 1)
      t += 0.3 / fps;
    GST_WRITE_FLOAT_BE (m + 8 + 4 * f, (gfloat) t);
  }
  for (f = 0; f < nf; f++)
    for (i = 0; i < fb; i += 4)
      GST_WRITE_UINT32_BE (m + hb + f * fb + i,
          GST_READ_UINT32_LE (cow_frame (c, f) + i));
  *size = hb + nf * fb;
  return m;
}

static void
run_mdd (Cow * c, gdouble fps, gboolean irregular, const gchar * props,
    gint want_fps)
{
  RunResult r;
  gchar *dir = make_temp_dir (), *path, *desc;
  gsize size;
  guint8 *m = make_mdd (c, 30, fps, irregular, &size);
  guint nv, nt;
  gint n, d;

  path = write_temp (dir, "cow.mdd", m, size);
  desc = g_strdup_printf ("filesrc location=\"%s\" ! meshcacheparse %s ! "
      "fakesink name=sink", path, props);
  run_result_init (&r);
  fail_unless (run_pipeline (desc, &r));
  fail_unless (r.error == NULL && r.eos);
  /* No topology and no cow.obj beside it: one warning says so. */
  fail_unless_equals_int (r.warnings->len, 1);
  fail_unless (run_result_has_warning (&r, "No topology"));
  fail_unless (gst_mesh_caps_parse (r.caps, &nv, &nt, &n, &d));
  fail_unless_equals_int (nv, c->nv);
  fail_unless_equals_int (nt, 0);
  fail_unless_equals_int (n, want_fps);
  fail_unless_equals_int (d, 1);
  fail_unless (r.topology != NULL && r.topology_before_buffer);
  check_frames (&r, c, 0, 30, want_fps);
  run_result_clear (&r);
  g_free (desc);
  g_free (path);
  g_free (m);
  remove_temp_dir (dir);
}

GST_START_TEST (test_mdd)
{
  Cow c;

  SKIP_IF_NULL (cow_load (&c) ? c.pc2 : NULL, "MESHWAVE_DATA cow.pc2");
  run_mdd (&c, 25.0, FALSE, "", 25);
  run_mdd (&c, 30.0, FALSE, "", 30);
  run_mdd (&c, 30.0, FALSE, "format=mdd framerate=12/1", 30);
  run_mdd (&c, 25.0, TRUE, "framerate=12/1", 12);
  cow_clear (&c);
}

GST_END_TEST;

/* At 30 fps frame times are not whole nanoseconds: a KEY_UNIT seek to
 * frame 25's own (rounded down) time starts at frame 25, not at 24. */
GST_START_TEST (test_key_unit_seek_30fps)
{
  Cow c;
  gchar *dir, *path, *desc;
  gsize size;
  guint8 *m;
  GstElement *pipeline, *sink;
  GstSample *s;
  GstClockTime t25 = gst_util_uint64_scale (25, GST_SECOND, 30);

  SKIP_IF_NULL (cow_load (&c) ? c.pc2 : NULL, "MESHWAVE_DATA cow.pc2");
  dir = make_temp_dir ();
  m = make_mdd (&c, 30, 30.0, FALSE, &size);
  path = write_temp (dir, "cow.mdd", m, size);
  desc = g_strdup_printf ("filesrc location=\"%s\" ! meshcacheparse ! "
      "appsink name=sink sync=false", path);
  pipeline = paused_pipeline (desc, &sink);
  fail_unless (gst_element_seek_simple (pipeline, GST_FORMAT_TIME,
          GST_SEEK_FLAG_FLUSH | GST_SEEK_FLAG_KEY_UNIT, t25));
  fail_unless_equals_int (gst_element_get_state (pipeline, NULL, NULL, -1),
      GST_STATE_CHANGE_SUCCESS);
  s = pull_preroll (sink);
  fail_unless (s != NULL);
  fail_unless_equals_uint64 (GST_BUFFER_PTS (gst_sample_get_buffer (s)), t25);
  gst_sample_unref (s);
  gst_element_set_state (pipeline, GST_STATE_NULL);
  gst_object_unref (sink);
  gst_object_unref (pipeline);
  g_free (desc);
  g_free (path);
  g_free (m);
  remove_temp_dir (dir);
  cow_clear (&c);
}

GST_END_TEST;

static Suite *
meshcacheparse_suite (void)
{
  Suite *s = suite_create ("meshcacheparse");
  TCase *tc = tcase_create ("general");

  tcase_set_timeout (tc, 120);
  suite_add_tcase (s, tc);
  tcase_add_test (tc, test_cow_pull);
  tcase_add_test (tc, test_cow_push);
  tcase_add_test (tc, test_truncated_partial_frame);
  tcase_add_test (tc, test_truncated_on_frame_boundary);
  tcase_add_test (tc, test_truncated_unknown_size);
  tcase_add_test (tc, test_garbage);
  tcase_add_test (tc, test_topology_mismatch);
  tcase_add_test (tc, test_seek_pull);
  tcase_add_test (tc, test_seek_push);
  tcase_add_test (tc, test_mdd);
  tcase_add_test (tc, test_key_unit_seek_30fps);
  return s;
}

GST_CHECK_MAIN (meshcacheparse);
