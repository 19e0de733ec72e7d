/* The codec elements in whole pipelines (gst_parse_launch, every run with a
 * timeout): encode to a file and decode it to exactly what `meshwave
 * decode` writes; a real animation round trip within the default error; a
 * seek into a segmented file; typefinding and decodebin; a live pipeline
 * whose latency covers the segment; and play against wait when the stream
 * is starved. */
#include "codec_test.h"

#include <gst/base/gstbasesink.h>

#define RUN_TIMEOUT (60 * GST_SECOND)

static gchar *
tool_path (void)
{
  const gchar *build = g_getenv ("MESHWAVE_BUILD");
  gchar *path;

  fail_unless (build != NULL, "MESHWAVE_BUILD is not set");
  path = g_build_filename (build, "tools", "meshwave", NULL);
  fail_unless (g_file_test (path, G_FILE_TEST_IS_EXECUTABLE),
      "no meshwave tool at %s", path);
  return path;
}

/* Runs desc (with an element named sink) to EOS; fails on error or timeout. */
static void
run_ok (const gchar * desc, RunResult * r)
{
  fail_unless (run_pipeline (desc, r), "could not build %s", desc);
  if (r->error) {
    gchar *t = message_text (r->error);

    fail ("%s: %s", desc, t);
    g_free (t);
  }
  fail_unless (r->eos, "%s: no EOS in time", desc);
}

static void
encode_cloth (const gchar * path, guint frames, const gchar * enc_props)
{
  RunResult r;
  gchar *desc = g_strdup_printf ("meshtestsrc pattern=cloth num-buffers=%u ! "
      "meshwaveenc %s ! filesink name=sink location=\"%s\"", frames,
      enc_props ? enc_props : "", path);

  run_result_init (&r);
  run_ok (desc, &r);
  run_result_clear (&r);
  g_free (desc);
}

/* 1. meshtestsrc ! meshwaveenc ! filesink, then filesrc ! meshwaveparse !
 * meshwavedec ! meshcacheenc ! filesink: the frames of `meshwave decode`,
 * byte for byte. */
GST_START_TEST (test_decode_matches_cli)
{
  gchar *dir = make_temp_dir ();
  gchar *a = g_build_filename (dir, "a.mwv", NULL);
  gchar *b = g_build_filename (dir, "b.pc2", NULL);
  gchar *c = g_build_filename (dir, "c.pc2", NULL);
  gchar *tool = tool_path ();
  gchar *desc, *bd = NULL, *cd = NULL, *out = NULL, *err = NULL;
  gsize bs, cs;
  gint status = -1;
  RunResult r;
  gchar *argv[] = { tool, (gchar *) "decode", a, (gchar *) "-o", c, NULL };

  encode_cloth (a, 100, NULL);

  desc = g_strdup_printf ("filesrc location=\"%s\" ! meshwaveparse ! "
      "meshwavedec ! meshcacheenc ! filesink name=sink location=\"%s\"", a, b);
  run_result_init (&r);
  run_ok (desc, &r);
  fail_unless_equals_int (r.warnings->len, 0);
  run_result_clear (&r);
  g_free (desc);

  fail_unless (g_spawn_sync (NULL, argv, NULL, G_SPAWN_DEFAULT, NULL, NULL,
          &out, &err, &status, NULL));
  fail_unless (g_spawn_check_wait_status (status, NULL), "meshwave decode: %s",
      err);
  fail_unless (g_file_get_contents (b, &bd, &bs, NULL));
  fail_unless (g_file_get_contents (c, &cd, &cs, NULL));
  fail_unless (bs > 32 && cs > 32);
  fail_unless_equals_uint64 (bs, cs);
  /* Same vertex and frame counts, then the same frames. */
  fail_unless_equals_int (GST_READ_UINT32_LE (bd + 16),
      GST_READ_UINT32_LE (cd + 16));
  fail_unless_equals_int (GST_READ_UINT32_LE (bd + 28), 100);
  fail_unless_equals_int (GST_READ_UINT32_LE (cd + 28), 100);
  fail_unless (memcmp (bd + 32, cd + 32, bs - 32) == 0,
      "the frames differ from meshwave decode's");

  g_free (bd);
  g_free (cd);
  g_free (out);
  g_free (err);
  g_free (tool);
  g_free (a);
  g_free (b);
  g_free (c);
  remove_temp_dir (dir);
}

GST_END_TEST;

/* 2. A real animation through encoder and decoder: within the default
 * error (RMSE / bbox diagonal <= 1e-4), every frame. */
GST_START_TEST (test_data_round_trip)
{
  gchar *pc2 = data_file ("cow.pc2");
  gchar *obj = data_file ("cow.obj");
  gchar *dir, *out, *desc;
  mw_anim ref = { 0 }, test = { 0 };
  mw_metrics m;
  RunResult r;

  if (pc2 == NULL || obj == NULL) {
    g_free (pc2);
    g_free (obj);
    SKIP_IF_NULL (NULL, "cow.pc2 / cow.obj in MESHWAVE_DATA");
  }
  dir = make_temp_dir ();
  out = g_build_filename (dir, "rt.pc2", NULL);
  desc = g_strdup_printf ("filesrc location=\"%s\" ! meshcacheparse "
      "topology-location=\"%s\" ! meshwaveenc ! meshwavedec ! meshcacheenc ! "
      "filesink name=sink location=\"%s\"", pc2, obj, out);
  run_result_init (&r);
  run_ok (desc, &r);
  run_result_clear (&r);

  fail_unless_equals_int (mw_anim_read (&ref, pc2, NULL, NULL, NULL), 0);
  fail_unless_equals_int (mw_anim_read (&test, out, NULL, NULL, NULL), 0);
  fail_unless_equals_int (test.num_frames, ref.num_frames);
  fail_unless_equals_int (test.num_vertices, ref.num_vertices);
  fail_unless_equals_int (mw_metrics_compute (&ref, &test, &m), 0);
  GST_INFO ("cow round trip: rmse/diag %g, max/diag %g, KG %g", m.rmse_diag,
      m.max_diag, m.kg);
  fail_unless (m.rmse_diag <= 1e-4, "rmse/diag %g", m.rmse_diag);
  fail_unless (m.rmse_diag > 0, "suspiciously lossless");

  mw_anim_free (&ref);
  mw_anim_free (&test);
  g_free (desc);
  g_free (out);
  g_free (pc2);
  g_free (obj);
  remove_temp_dir (dir);
}

GST_END_TEST;

typedef struct
{
  GMutex lock;
  GPtrArray *bufs;
  GstElement *sink;
  GArray *due;                  /* GstClockTime: running time of each frame */
  GArray *arrived;              /* GstClockTime: when it reached the sink */
} Collect;

static void
collect_init (Collect * c)
{
  memset (c, 0, sizeof (*c));
  g_mutex_init (&c->lock);
  c->bufs = g_ptr_array_new_with_free_func ((GDestroyNotify) gst_buffer_unref);
  c->due = g_array_new (FALSE, FALSE, sizeof (GstClockTime));
  c->arrived = g_array_new (FALSE, FALSE, sizeof (GstClockTime));
}

static void
collect_clear (Collect * c)
{
  g_ptr_array_unref (c->bufs);
  g_array_unref (c->due);
  g_array_unref (c->arrived);
  g_mutex_clear (&c->lock);
}

static GstPadProbeReturn
collect_probe (GstPad * pad, GstPadProbeInfo * info, gpointer user_data)
{
  Collect *c = user_data;

  g_mutex_lock (&c->lock);
  if (info->type & GST_PAD_PROBE_TYPE_BUFFER) {
    GstBuffer *buf = GST_PAD_PROBE_INFO_BUFFER (info);

    g_ptr_array_add (c->bufs, gst_buffer_ref (buf));
    if (c->sink) {
      /* When it reaches the sink, and its running time. */
      GstClock *clock = gst_element_get_clock (c->sink);
      GstEvent *ev = gst_pad_get_sticky_event (pad, GST_EVENT_SEGMENT, 0);
      GstClockTime now = GST_CLOCK_TIME_NONE, rt = GST_CLOCK_TIME_NONE;

      if (clock)
        now = gst_clock_get_time (clock) -
            gst_element_get_base_time (c->sink);
      if (ev) {
        const GstSegment *seg;

        gst_event_parse_segment (ev, &seg);
        rt = gst_segment_to_running_time (seg, GST_FORMAT_TIME,
            GST_BUFFER_PTS (buf));
        gst_event_unref (ev);
      }
      g_array_append_val (c->due, rt);
      g_array_append_val (c->arrived, now);
      if (clock)
        gst_object_unref (clock);
    }
  } else if (GST_EVENT_TYPE (GST_PAD_PROBE_INFO_EVENT (info)) ==
      GST_EVENT_FLUSH_STOP) {
    g_ptr_array_set_size (c->bufs, 0);
  }
  g_mutex_unlock (&c->lock);
  return GST_PAD_PROBE_OK;
}

static void
collect_attach (Collect * c, GstElement * p)
{
  GstElement *sink = gst_bin_get_by_name (GST_BIN (p), "sink");
  GstPad *pad;

  fail_unless (sink != NULL);
  pad = gst_element_get_static_pad (sink, "sink");
  gst_pad_add_probe (pad, GST_PAD_PROBE_TYPE_BUFFER |
      GST_PAD_PROBE_TYPE_EVENT_FLUSH, collect_probe, c, NULL);
  gst_object_unref (pad);
  c->sink = sink;
  gst_object_unref (sink);      /* the pipeline keeps it */
}

static void
wait_eos (GstElement * p)
{
  GstBus *bus = gst_element_get_bus (p);
  GstMessage *msg = gst_bus_timed_pop_filtered (bus, RUN_TIMEOUT,
      GST_MESSAGE_EOS | GST_MESSAGE_ERROR);

  fail_unless (msg != NULL, "no EOS in time");
  if (GST_MESSAGE_TYPE (msg) == GST_MESSAGE_ERROR) {
    gchar *t = message_text (msg);

    fail ("error: %s", t);
    g_free (t);
  }
  gst_message_unref (msg);
  gst_object_unref (bus);
}

/* 3. A seek into the middle of a segment of a file in segments of 25: the
 * frames from the target on, each exactly the frame of a full decode; with
 * the parser pulling from filesrc (its index then holds every KEY) and
 * pushed to through a queue (it holds what was parsed before the seek). */
GST_START_TEST (test_seek_segmented)
{
  gchar *dir = make_temp_dir ();
  gchar *a = g_build_filename (dir, "s.mwv", NULL);
  gchar *desc;
  RunResult full;
  guint i, mode;
  const guint target = 60;

  encode_cloth (a, 100, "segment=25");
  desc = g_strdup_printf ("filesrc location=\"%s\" ! meshwaveparse ! "
      "meshwavedec ! fakesink name=sink sync=false", a);
  run_result_init (&full);
  run_ok (desc, &full);
  fail_unless_equals_int (full.buffers->len, 100);
  g_free (desc);

  for (mode = 0; mode < 2; mode++) {
    Collect c;
    GstElement *p;

    desc = g_strdup_printf ("filesrc location=\"%s\" %s ! meshwaveparse ! "
        "meshwavedec ! fakesink name=sink sync=false", a,
        mode == 0 ? "" : "! queue");
    p = gst_parse_launch (desc, NULL);
    g_free (desc);
    fail_unless (p != NULL);
    collect_init (&c);
    collect_attach (&c, p);
    fail_unless (gst_element_set_state (p, GST_STATE_PAUSED) !=
        GST_STATE_CHANGE_FAILURE);
    fail_unless_equals_int (gst_element_get_state (p, NULL, NULL,
            RUN_TIMEOUT), GST_STATE_CHANGE_SUCCESS);
    fail_unless (gst_element_seek_simple (p, GST_FORMAT_TIME,
            GST_SEEK_FLAG_FLUSH, target * FRAME_NS));
    fail_unless_equals_int (gst_element_get_state (p, NULL, NULL,
            RUN_TIMEOUT), GST_STATE_CHANGE_SUCCESS);
    gst_element_set_state (p, GST_STATE_PLAYING);
    wait_eos (p);
    gst_element_set_state (p, GST_STATE_NULL);

    g_mutex_lock (&c.lock);
    fail_unless_equals_int (c.bufs->len, 100 - target);
    for (i = 0; i < c.bufs->len; i++) {
      GstBuffer *buf = g_ptr_array_index (c.bufs, i);
      guint f = (guint) GST_BUFFER_OFFSET (buf);
      GstMapInfo map;

      fail_unless_equals_int (f, target + i);
      fail_unless_equals_uint64 (GST_BUFFER_PTS (buf), f * FRAME_NS);
      gst_buffer_map (buf, &map, GST_MAP_READ);
      fail_unless (buffer_equals (g_ptr_array_index (full.buffers, f),
              map.data, map.size), "mode %u: frame %u differs from the full "
          "decode", mode, f);
      gst_buffer_unmap (buf, &map);
    }
    g_mutex_unlock (&c.lock);
    gst_object_unref (p);
    collect_clear (&c);
  }

  run_result_clear (&full);
  g_free (a);
  remove_temp_dir (dir);
}

GST_END_TEST;

static void
have_type (GstElement * tf, guint prob, GstCaps * caps, gpointer user_data)
{
  GstCaps **out = user_data;

  gst_caps_replace (out, caps);
}

/* 4. typefind says model/x-meshwave, and decodebin builds meshwaveparse !
 * meshwavedec by itself. */
GST_START_TEST (test_typefind_decodebin)
{
  gchar *dir = make_temp_dir ();
  gchar *a = g_build_filename (dir, "t.mwv", NULL);
  gchar *desc;
  GstElement *p, *tf;
  GstCaps *found = NULL;
  GstElementFactory *f;

  encode_cloth (a, 30, "segment=10");

  desc = g_strdup_printf ("filesrc location=\"%s\" ! typefind name=tf ! "
      "fakesink", a);
  p = gst_parse_launch (desc, NULL);
  g_free (desc);
  fail_unless (p != NULL);
  tf = gst_bin_get_by_name (GST_BIN (p), "tf");
  g_signal_connect (tf, "have-type", G_CALLBACK (have_type), &found);
  gst_element_set_state (p, GST_STATE_PAUSED);
  gst_element_get_state (p, NULL, NULL, RUN_TIMEOUT);
  gst_element_set_state (p, GST_STATE_NULL);
  fail_unless (found != NULL, "typefind found nothing");
  fail_unless (gst_structure_has_name (gst_caps_get_structure (found, 0),
          GST_MESHWAVE_MEDIA_TYPE));
  gst_caps_unref (found);
  gst_object_unref (tf);
  gst_object_unref (p);

  f = gst_element_factory_find ("decodebin");
  if (f) {
    RunResult r;
    guint nv;

    gst_object_unref (f);
    desc = g_strdup_printf ("filesrc location=\"%s\" ! decodebin "
        "caps=" GST_MESH_RAW_MEDIA_TYPE " ! fakesink name=sink", a);
    run_result_init (&r);
    run_ok (desc, &r);
    fail_unless_equals_int (r.buffers->len, 30);
    fail_unless (r.caps != NULL);
    fail_unless (gst_mesh_caps_parse (r.caps, &nv, NULL, NULL, NULL));
    fail_unless (gst_structure_has_name (gst_caps_get_structure (r.caps, 0),
            GST_MESH_RAW_MEDIA_TYPE));
    fail_unless (r.topology != NULL && r.topology_before_buffer);
    run_result_clear (&r);
    g_free (desc);
  } else {
    g_print ("SKIP: decodebin not installed\n");
  }
  g_free (a);
  remove_temp_dir (dir);
}

GST_END_TEST;

/* 5. Live: segments of 10 frames; it runs, and the latency the sink sees
 * covers the segment (10 / 25 s), for wait and play; the maximum is no
 * less than the minimum (play buffers as long as it takes). */
GST_START_TEST (test_live_latency)
{
  static const gchar *strategies[] = { "wait", "play" };
  guint k;

  for (k = 0; k < G_N_ELEMENTS (strategies); k++) {
    GstElement *p;
    GstQuery *q;
    gboolean live = FALSE;
    GstClockTime min = 0, max = 0;
    Collect c;
    gchar *desc = g_strdup_printf ("meshtestsrc is-live=true num-buffers=60 "
        "! meshwaveenc segment=10 ! meshwavedec strategy=%s ! "
        "fakesink name=sink sync=true", strategies[k]);

    p = gst_parse_launch (desc, NULL);
    g_free (desc);
    fail_unless (p != NULL);
    collect_init (&c);
    collect_attach (&c, p);
    fail_unless (gst_element_set_state (p, GST_STATE_PLAYING) !=
        GST_STATE_CHANGE_FAILURE);
    fail_unless (gst_element_get_state (p, NULL, NULL, RUN_TIMEOUT) !=
        GST_STATE_CHANGE_FAILURE);
    q = gst_query_new_latency ();
    fail_unless (gst_element_query (c.sink, q));
    gst_query_parse_latency (q, &live, &min, &max);
    gst_query_unref (q);
    GST_INFO ("latency: live %d, min %" GST_TIME_FORMAT ", max %"
        GST_TIME_FORMAT, live, GST_TIME_ARGS (min), GST_TIME_ARGS (max));
    fail_unless (live);
    fail_unless (min >= 10 * FRAME_NS, "%s: latency %" GST_TIME_FORMAT,
        strategies[k], GST_TIME_ARGS (min));
    fail_unless (!GST_CLOCK_TIME_IS_VALID (max) || max >= min,
        "%s: max latency %" GST_TIME_FORMAT " < min %" GST_TIME_FORMAT,
        strategies[k], GST_TIME_ARGS (max), GST_TIME_ARGS (min));
    wait_eos (p);
    gst_element_set_state (p, GST_STATE_NULL);
    g_mutex_lock (&c.lock);
    fail_unless_equals_int (c.bufs->len, 60);
    g_mutex_unlock (&c.lock);
    gst_object_unref (p);
    collect_clear (&c);
  }
}

GST_END_TEST;

/* A live source whose latency range is one point (max = min): play mode
 * holds packets as long as the delay takes, so what it reports downstream
 * must leave room (max unbounded), else the sink's own deadline makes
 * min > max and the pipeline refuses its latency. */
GST_START_TEST (test_play_latency_range)
{
  GstElement *p, *dec;
  GstPad *pad;
  GstQuery *q;
  gboolean live = FALSE;
  GstClockTime min = 0, max = 0;

  p = gst_parse_launch ("appsrc is-live=true format=time "
      "min-latency=40000000 max-latency=40000000 caps=\"model/x-meshwave, "
      "vertices=4, triangles=2, framerate=25/1, stream-format=packet\" ! "
      "meshwavedec name=dec strategy=play ! fakesink", NULL);
  fail_unless (p != NULL);
  fail_unless (gst_element_set_state (p, GST_STATE_PAUSED) !=
      GST_STATE_CHANGE_FAILURE);
  dec = gst_bin_get_by_name (GST_BIN (p), "dec");
  pad = gst_element_get_static_pad (dec, "src");
  q = gst_query_new_latency ();
  fail_unless (gst_pad_query (pad, q));
  gst_query_parse_latency (q, &live, &min, &max);
  gst_query_unref (q);
  fail_unless (live);
  fail_unless (min >= 80 * GST_MSECOND, "min %" GST_TIME_FORMAT,
      GST_TIME_ARGS (min));
  fail_unless (!GST_CLOCK_TIME_IS_VALID (max) || max > min, "max %"
      GST_TIME_FORMAT " for min %" GST_TIME_FORMAT, GST_TIME_ARGS (max),
      GST_TIME_ARGS (min));
  gst_element_set_state (p, GST_STATE_NULL);
  gst_object_unref (pad);
  gst_object_unref (dec);
  gst_object_unref (p);
}

GST_END_TEST;

/* Live input with the default segment=0 (one tree, pushed at EOS): a
 * WARNING says that the latency is that long and how to shorten it. */
GST_START_TEST (test_live_whole_tree_warns)
{
  RunResult r;

  run_result_init (&r);
  fail_unless (run_pipeline ("meshtestsrc is-live=true num-buffers=10 ! "
          "meshwaveenc ! fakesink name=sink sync=false", &r));
  fail_unless (r.error == NULL);
  fail_unless (run_result_has_warning (&r, "segment length"),
      "no warning for a live stream coded as one tree");
  run_result_clear (&r);
}

GST_END_TEST;

typedef struct
{
  GstElement *src;
  TestStream *ts;
  GstClockTime spread;          /* feed the packets over this long */
  volatile gint stop;
} Feeder;

static gpointer
feed_thread (gpointer data)
{
  Feeder *fd = data;
  guint i, n = fd->ts->packets->len;
  gint64 t0 = g_get_monotonic_time ();
  GstFlowReturn ret;

  for (i = 0; i < n && !g_atomic_int_get (&fd->stop); i++) {
    /* The header at once, the rest evenly over the spread. */
    gint64 at = t0 + (gint64) (fd->spread / GST_USECOND) * i / n;
    GstBuffer *buf = test_stream_buffer (fd->ts, i, FALSE);
    gint64 now = g_get_monotonic_time ();

    if (at > now)
      g_usleep (at - now);
    g_signal_emit_by_name (fd->src, "push-buffer", buf, &ret);
    gst_buffer_unref (buf);
    if (ret != GST_FLOW_OK)
      break;
  }
  g_signal_emit_by_name (fd->src, "end-of-stream", &ret);
  return NULL;
}

/* Runs appsrc (live, packets fed over spread) ! meshwavedec strategy !
 * fakesink sync=true; returns how many frames reached the sink after the
 * time it shows them (running time + the pipeline's latency), with 20 ms
 * of slack. */
static guint
run_starved (TestStream * ts, const gchar * strategy, GstClockTime spread,
    guint * frames, GstClockTimeDiff * worst)
{
  gchar *desc = g_strdup_printf ("appsrc name=src is-live=true format=time "
      "min-latency=200000000 caps=\"model/x-meshwave, vertices=%u, "
      "triangles=%u, framerate=25/1, stream-format=packet\" ! "
      "meshwavedec strategy=%s ! fakesink name=sink sync=true", ts->nv,
      ts->nt, strategy);
  GstElement *p = gst_parse_launch (desc, NULL);
  Feeder fd = { 0 };
  GThread *th;
  Collect c;
  GstClockTime latency;
  guint late = 0, i;

  g_free (desc);
  fail_unless (p != NULL);
  collect_init (&c);
  collect_attach (&c, p);
  fd.src = gst_bin_get_by_name (GST_BIN (p), "src");
  fd.ts = ts;
  fd.spread = spread;
  fail_unless (gst_element_set_state (p, GST_STATE_PLAYING) !=
      GST_STATE_CHANGE_FAILURE);
  /* A live sink prerolls on the first frame: feed first. */
  th = g_thread_new ("feeder", feed_thread, &fd);
  wait_eos (p);
  g_atomic_int_set (&fd.stop, 1);
  g_thread_join (th);
  latency = gst_base_sink_get_latency (GST_BASE_SINK (c.sink));
  GST_INFO ("%s: pipeline latency %" GST_TIME_FORMAT, strategy,
      GST_TIME_ARGS (latency));
  fail_unless (latency >= 200 * GST_MSECOND);
  gst_element_set_state (p, GST_STATE_NULL);

  g_mutex_lock (&c.lock);
  *frames = c.bufs->len;
  *worst = G_MININT64;
  for (i = 0; i < c.due->len; i++) {
    GstClockTime due = g_array_index (c.due, GstClockTime, i);
    GstClockTime arrived = g_array_index (c.arrived, GstClockTime, i);
    GstClockTimeDiff d;

    fail_unless (GST_CLOCK_TIME_IS_VALID (due)
        && GST_CLOCK_TIME_IS_VALID (arrived));
    d = GST_CLOCK_DIFF (due + latency, arrived);
    if (d > *worst)
      *worst = d;
    if (d > 20 * GST_MSECOND)
      late++;
  }
  g_mutex_unlock (&c.lock);
  gst_object_unref (fd.src);
  gst_object_unref (p);
  collect_clear (&c);
  return late;
}

/* 6. The stream arrives at half the playback speed: play delivers every
 * frame on time (coarse until the details arrive), wait does not. */
GST_START_TEST (test_play_vs_wait_starved)
{
  TestStream ts;
  guint frames = 0, late_play, late_wait;
  GstClockTimeDiff worst_play, worst_wait;

  /* 50 frames = 2 s of animation, fed over 4 s. */
  test_stream_encode (&ts, 50, 0, MW_ORDER_TIME, 300, 50);
  fail_unless (ts.packets->len > 20);

  late_play = run_starved (&ts, "play", 4 * GST_SECOND, &frames, &worst_play);
  GST_INFO ("play: %u frames, %u late, worst %" GST_STIME_FORMAT, frames,
      late_play, GST_STIME_ARGS (worst_play));
  fail_unless_equals_int (frames, 50);
  fail_unless (late_play <= 2, "play: %u frames late (worst %"
      GST_STIME_FORMAT ")", late_play, GST_STIME_ARGS (worst_play));

  late_wait = run_starved (&ts, "wait", 4 * GST_SECOND, &frames, &worst_wait);
  GST_INFO ("wait: %u frames, %u late, worst %" GST_STIME_FORMAT, frames,
      late_wait, GST_STIME_ARGS (worst_wait));
  fail_unless_equals_int (frames, 50);
  fail_unless (late_wait >= 25, "wait: only %u frames late", late_wait);
  test_stream_clear (&ts);
}

GST_END_TEST;

/* meshwaveenc's uniform-steps reaches the library: on the whole cloth
 * drape, which settles, the default's steps along time make a smaller
 * stream than one step a segment at the same rmse. */
GST_START_TEST (test_uniform_steps)
{
  gchar *dir = make_temp_dir ();
  gchar *a = g_build_filename (dir, "steps.mwv", NULL);
  gchar *b = g_build_filename (dir, "uniform.mwv", NULL);
  gchar *ad = NULL, *bd = NULL;
  gsize as, bs;

  encode_cloth (a, 400, "rmse=5e-4");
  encode_cloth (b, 400, "rmse=5e-4 uniform-steps=true");
  fail_unless (g_file_get_contents (a, &ad, &as, NULL));
  fail_unless (g_file_get_contents (b, &bd, &bs, NULL));
  fail_unless (as > 0 && as < bs, "steps along time: %" G_GSIZE_FORMAT
      " bytes, one step: %" G_GSIZE_FORMAT, as, bs);
  g_free (ad);
  g_free (bd);
  g_free (a);
  g_free (b);
  remove_temp_dir (dir);
}

GST_END_TEST;

static Suite *
codec_pipelines_suite (void)
{
  Suite *s = suite_create ("codec_pipelines");
  TCase *tc = tcase_create ("general");

  tcase_set_timeout (tc, 180);
  suite_add_tcase (s, tc);
  tcase_add_test (tc, test_decode_matches_cli);
  tcase_add_test (tc, test_data_round_trip);
  tcase_add_test (tc, test_seek_segmented);
  tcase_add_test (tc, test_typefind_decodebin);
  tcase_add_test (tc, test_live_latency);
  tcase_add_test (tc, test_live_whole_tree_warns);
  tcase_add_test (tc, test_play_latency_range);
  tcase_add_test (tc, test_play_vs_wait_starved);
  tcase_add_test (tc, test_uniform_steps);
  return s;
}

GST_CHECK_MAIN (codec_pipelines);
