/* meshwaveparse: a .mwv byte stream, cut anywhere, comes out one packet a
 * buffer with the caps, timestamps and flags of the contract; damaged,
 * truncated and random bytes give warnings or an error, never a crash;
 * the typefinder; duration, and a seek that starts at the segment's KEY
 * after the header. */
#include "codec_test.h"

#include <gst/base/gsttypefindhelper.h>

static GstHarness *
parse_harness (const gchar * sink_caps)
{
  GstHarness *h = gst_harness_new ("meshwaveparse");
  GstSegment seg;

  if (sink_caps)
    gst_harness_set_sink_caps_str (h, sink_caps);
  gst_harness_set_src_caps_str (h, GST_MESHWAVE_MEDIA_TYPE);
  /* Bytes, as from filesrc: the parser makes the times. */
  gst_segment_init (&seg, GST_FORMAT_BYTES);
  fail_unless (gst_harness_push_event (h, gst_event_new_segment (&seg)));
  return h;
}

/* Pushes data[from, to) in chunks of chunk bytes. */
static void
push_bytes (GstHarness * h, const guint8 * data, gsize from, gsize to,
    gsize chunk)
{
  gsize off;

  for (off = from; off < to; off += chunk) {
    gsize n = MIN (chunk, to - off);

    fail_unless_equals_int (gst_harness_push (h,
            gst_buffer_new_memdup (data + off, n)), GST_FLOW_OK);
  }
}

static void
check_parsed (GstBuffer * buf, TestStream * ts, guint i, gboolean record)
{
  const mw_packet *m = test_stream_meta (ts, i);
  gsize size;
  const guint8 *d = g_bytes_get_data (g_ptr_array_index (ts->packets, i),
      &size);

  if (record) {
    GBytes *r = record_bytes (d, size);
    gsize rs;
    const guint8 *rd = g_bytes_get_data (r, &rs);

    fail_unless (buffer_equals (buf, rd, rs), "record %u differs", i);
    g_bytes_unref (r);
  } else {
    fail_unless (buffer_equals (buf, d, size), "packet %u differs", i);
  }
  fail_unless_equals_uint64 (GST_BUFFER_PTS (buf), m->first_frame * FRAME_NS);
  if (m->type == MW_PACKET_KEY || m->type == MW_PACKET_NODES) {
    fail_unless_equals_uint64 (GST_BUFFER_DURATION (buf),
        (m->last_frame + 1 - m->first_frame) * FRAME_NS);
  }
  fail_unless_equals_int (GST_BUFFER_FLAG_IS_SET (buf,
          GST_BUFFER_FLAG_HEADER), m->type == MW_PACKET_HEADER);
  fail_unless_equals_int (GST_BUFFER_FLAG_IS_SET (buf,
          GST_BUFFER_FLAG_DELTA_UNIT), !m->sync);
}

/* Every record comes out, one a buffer, whatever the input chunking. */
GST_START_TEST (test_split_records)
{
  static const gsize chunks[] = { 1, 7, 777, 100000 };
  TestStream ts;
  GBytes *mwv;
  const guint8 *data;
  gsize size;
  guint c, i;

  test_stream_encode (&ts, 30, 10, MW_ORDER_TIME, 500, 30);
  mwv = test_stream_mwv (&ts);
  data = g_bytes_get_data (mwv, &size);

  for (c = 0; c < G_N_ELEMENTS (chunks); c++) {
    GstHarness *h = parse_harness ("model/x-meshwave, stream-format=packet");
    GstCaps *caps;
    GstStructure *s;
    gint v, t, n, d;
    gboolean parsed;

    push_bytes (h, data, 0, size / 2, chunks[c]);
    {
      /* The position: the first frame of the last packet out. */
      gint64 pos = -1;
      guint q = gst_harness_buffers_in_queue (h);
      const mw_packet *m = test_stream_meta (&ts, q - 1);

      fail_unless (q > 2);
      fail_unless (gst_element_query_position (h->element, GST_FORMAT_TIME,
              &pos));
      fail_unless_equals_uint64 (pos, m->first_frame * FRAME_NS);
    }
    push_bytes (h, data, size / 2, size, chunks[c]);
    fail_unless (gst_harness_push_event (h, gst_event_new_eos ()));
    fail_unless_equals_int (gst_harness_buffers_in_queue (h), ts.meta->len);
    for (i = 0; i < ts.meta->len; i++) {
      GstBuffer *buf = gst_harness_pull (h);

      check_parsed (buf, &ts, i, FALSE);
      gst_buffer_unref (buf);
    }
    caps = gst_pad_get_current_caps (h->sinkpad);
    fail_unless (caps != NULL);
    s = gst_caps_get_structure (caps, 0);
    fail_unless (gst_structure_has_name (s, GST_MESHWAVE_MEDIA_TYPE));
    fail_unless (gst_structure_get_int (s, "vertices", &v));
    fail_unless (gst_structure_get_int (s, "triangles", &t));
    fail_unless (gst_structure_get_fraction (s, "framerate", &n, &d));
    fail_unless (gst_structure_get_boolean (s, "parsed", &parsed));
    fail_unless_equals_int (v, ts.nv);
    fail_unless_equals_int (t, ts.nt);
    fail_unless_equals_int (n, 25);
    fail_unless_equals_int (d, 1);
    fail_unless (parsed);
    fail_unless_equals_string (gst_structure_get_string (s, "stream-format"),
        "packet");
    gst_caps_unref (caps);
    gst_harness_teardown (h);
  }
  g_bytes_unref (mwv);
  test_stream_clear (&ts);
}

GST_END_TEST;

/* Downstream that takes anything gets the records themselves. */
GST_START_TEST (test_records_out)
{
  TestStream ts;
  GBytes *mwv;
  const guint8 *data;
  gsize size;
  guint i;
  GstHarness *h;

  test_stream_encode (&ts, 20, 0, MW_ORDER_TIME, 0, 20);
  mwv = test_stream_mwv (&ts);
  data = g_bytes_get_data (mwv, &size);
  h = parse_harness (NULL);
  push_bytes (h, data, 0, size, 4096);
  gst_harness_push_event (h, gst_event_new_eos ());
  fail_unless_equals_int (gst_harness_buffers_in_queue (h), ts.meta->len);
  for (i = 0; i < ts.meta->len; i++) {
    GstBuffer *buf = gst_harness_pull (h);

    check_parsed (buf, &ts, i, TRUE);
    gst_buffer_unref (buf);
  }
  gst_harness_teardown (h);
  g_bytes_unref (mwv);
  test_stream_clear (&ts);
}

GST_END_TEST;

/* Garbage between records: a warning, and every record still comes out. */
GST_START_TEST (test_resync)
{
  TestStream ts;
  GBytes *mwv;
  const guint8 *data;
  gsize size, cut = 0, off = 0;
  guint8 junk[300];
  guint i, k;
  GstHarness *h;
  GstBus *bus;

  test_stream_encode (&ts, 30, 10, MW_ORDER_TIME, 500, 30);
  mwv = test_stream_mwv (&ts);
  data = g_bytes_get_data (mwv, &size);
  /* Cut at the boundary of record 5. */
  for (i = 0; i < 5; i++) {
    gsize ps;

    g_bytes_get_data (g_ptr_array_index (ts.packets, i), &ps);
    off += ps + MW_RECORD_OVERHEAD;
  }
  cut = off;
  for (k = 0; k < sizeof (junk); k++)
    junk[k] = (guint8) (k * 37 + 11);
  junk[40] = 'M';               /* a false sync that fails the CRC */
  junk[41] = 'W';

  h = parse_harness ("model/x-meshwave, stream-format=packet");
  bus = harness_bus (h);
  push_bytes (h, data, 0, cut, 1000);
  push_bytes (h, junk, 0, sizeof (junk), 64);
  push_bytes (h, data, cut, size, 1000);
  gst_harness_push_event (h, gst_event_new_eos ());
  fail_unless (bus_count (bus, GST_MESSAGE_WARNING) >= 1, "no warning");
  fail_unless_equals_int (bus_count (bus, GST_MESSAGE_ERROR), 0);
  fail_unless_equals_int (gst_harness_buffers_in_queue (h), ts.meta->len);
  for (i = 0; i < ts.meta->len; i++) {
    GstBuffer *buf = gst_harness_pull (h);

    check_parsed (buf, &ts, i, FALSE);
    gst_buffer_unref (buf);
  }
  gst_element_set_bus (h->element, NULL);
  gst_object_unref (bus);
  gst_harness_teardown (h);
  g_bytes_unref (mwv);
  test_stream_clear (&ts);
}

GST_END_TEST;

/* A damaged record is dropped (the CRC), the rest come out; a stream cut
 * inside a record ends with a warning. */
GST_START_TEST (test_damaged_and_truncated)
{
  TestStream ts;
  GBytes *mwv;
  const guint8 *data;
  guint8 *copy;
  gsize size, off = 0;
  guint i;
  GstHarness *h;
  GstBus *bus;

  test_stream_encode (&ts, 30, 10, MW_ORDER_TIME, 500, 30);
  mwv = test_stream_mwv (&ts);
  data = g_bytes_get_data (mwv, &size);
  copy = g_memdup2 (data, size);
  for (i = 0; i < 7; i++) {
    gsize ps;

    g_bytes_get_data (g_ptr_array_index (ts.packets, i), &ps);
    off += ps + MW_RECORD_OVERHEAD;
  }
  copy[off + 8] ^= 0x10;        /* inside record 7's payload */

  h = parse_harness ("model/x-meshwave, stream-format=packet");
  bus = harness_bus (h);
  push_bytes (h, copy, 0, size - 3, 512);       /* and the END cut short */
  gst_harness_push_event (h, gst_event_new_eos ());
  fail_unless (bus_count (bus, GST_MESSAGE_WARNING) >= 1);
  fail_unless_equals_int (bus_count (bus, GST_MESSAGE_ERROR), 0);
  /* All but the damaged record and the truncated END. */
  fail_unless_equals_int (gst_harness_buffers_in_queue (h),
      ts.meta->len - 2);
  for (i = 0; i < ts.meta->len - 1; i++) {
    GstBuffer *buf;

    if (i == 7)
      continue;
    buf = gst_harness_pull (h);
    check_parsed (buf, &ts, i, FALSE);
    gst_buffer_unref (buf);
  }
  gst_element_set_bus (h->element, NULL);
  gst_object_unref (bus);
  gst_harness_teardown (h);
  g_free (copy);
  g_bytes_unref (mwv);
  test_stream_clear (&ts);
}

GST_END_TEST;

/* Random bytes: no packet, a message (warning or error), no crash. */
GST_START_TEST (test_garbage)
{
  GRand *rand = g_rand_new_with_seed (1234);
  guint8 junk[20000];
  guint k, round;

  for (round = 0; round < 4; round++) {
    GstHarness *h = parse_harness (NULL);
    GstBus *bus = harness_bus (h);
    guint msgs;

    for (k = 0; k < sizeof (junk); k++)
      junk[k] = (guint8) g_rand_int (rand);
    if (round == 1)
      for (k = 0; k + 1 < sizeof (junk); k += 97) {
        junk[k] = 'M';          /* many false syncs */
        junk[k + 1] = 'W';
      }
    if (round == 2) {
      /* A record header claiming a huge payload. */
      junk[0] = 'M';
      junk[1] = 'W';
      GST_WRITE_UINT32_LE (junk + 2, MW_RECORD_MAX_PAYLOAD);
    }
    push_bytes (h, junk, 0, round == 3 ? 5 : sizeof (junk), 1000);
    gst_harness_push_event (h, gst_event_new_eos ());
    fail_unless_equals_int (gst_harness_buffers_in_queue (h), 0);
    msgs = bus_count (bus, GST_MESSAGE_WARNING | GST_MESSAGE_ERROR);
    fail_unless (msgs >= 1, "round %u: no message", round);
    gst_element_set_bus (h->element, NULL);
    gst_object_unref (bus);
    gst_harness_teardown (h);
  }
  g_rand_free (rand);
}

GST_END_TEST;

GST_START_TEST (test_typefind)
{
  TestStream ts;
  GBytes *mwv;
  const guint8 *data;
  gsize size, hs;
  GstCaps *caps;
  GstTypeFindProbability prob = 0;
  guint8 junk[4096];
  guint k;

  test_stream_encode (&ts, 10, 0, MW_ORDER_TIME, 0, 10);
  mwv = test_stream_mwv (&ts);
  data = g_bytes_get_data (mwv, &size);
  caps = gst_type_find_helper_for_data (NULL, data, size, &prob);
  fail_unless (caps != NULL, "a .mwv was not recognised");
  fail_unless (gst_structure_has_name (gst_caps_get_structure (caps, 0),
          GST_MESHWAVE_MEDIA_TYPE));
  fail_unless_equals_int (prob, GST_TYPE_FIND_MAXIMUM);
  gst_caps_unref (caps);

  /* A stream that does not start with the header is not a .mwv file. */
  g_bytes_get_data (g_ptr_array_index (ts.packets, 0), &hs);
  caps = gst_type_find_helper_for_data (NULL, data + hs + MW_RECORD_OVERHEAD,
      size - hs - MW_RECORD_OVERHEAD, &prob);
  fail_unless (caps == NULL || !gst_structure_has_name
      (gst_caps_get_structure (caps, 0), GST_MESHWAVE_MEDIA_TYPE));
  if (caps)
    gst_caps_unref (caps);

  for (k = 0; k < sizeof (junk); k++)
    junk[k] = (guint8) (k * 13 + 5);
  junk[0] = 'M';
  junk[1] = 'W';
  caps = gst_type_find_helper_for_data (NULL, junk, sizeof (junk), &prob);
  fail_unless (caps == NULL || !gst_structure_has_name
      (gst_caps_get_structure (caps, 0), GST_MESHWAVE_MEDIA_TYPE));
  if (caps)
    gst_caps_unref (caps);
  g_bytes_unref (mwv);
  test_stream_clear (&ts);
}

GST_END_TEST;

typedef struct
{
  GMutex lock;
  GPtrArray *bufs;
  gint64 segment_start;         /* of the last SEGMENT event */
} Collect;

static GstPadProbeReturn
collect_probe (GstPad * pad, GstPadProbeInfo * info, gpointer user_data)
{
  Collect *c = user_data;

  g_mutex_lock (&c->lock);
  if (info->type & GST_PAD_PROBE_TYPE_BUFFER)
    g_ptr_array_add (c->bufs, gst_buffer_ref (GST_PAD_PROBE_INFO_BUFFER
            (info)));
  else if (GST_EVENT_TYPE (GST_PAD_PROBE_INFO_EVENT (info)) ==
      GST_EVENT_FLUSH_STOP)
    g_ptr_array_set_size (c->bufs, 0);
  else if (GST_EVENT_TYPE (GST_PAD_PROBE_INFO_EVENT (info)) ==
      GST_EVENT_SEGMENT) {
    const GstSegment *seg;

    gst_event_parse_segment (GST_PAD_PROBE_INFO_EVENT (info), &seg);
    c->segment_start = (gint64) seg->start;
  }
  g_mutex_unlock (&c->lock);
  return GST_PAD_PROBE_OK;
}

/* In a file: the duration from the header, and a seek in the middle of
 * a segment restarts at that segment's KEY, after the header again. */
GST_START_TEST (test_duration_and_seek)
{
  TestStream ts;
  GBytes *mwv;
  gchar *dir = make_temp_dir ();
  gchar *path = g_build_filename (dir, "s.mwv", NULL);
  gchar *desc;
  const guint8 *data;
  gsize size;
  GstElement *p, *sink;
  GstPad *pad;
  gint64 dur = -1;
  Collect c;
  GstMessage *msg;
  GstBus *bus;
  guint i, key = 0;

  test_stream_encode (&ts, 50, 10, MW_ORDER_TIME, 0, 50);
  mwv = test_stream_mwv (&ts);
  data = g_bytes_get_data (mwv, &size);
  fail_unless (g_file_set_contents (path, (const gchar *) data, size, NULL));

  desc = g_strdup_printf ("filesrc location=\"%s\" ! meshwaveparse name=parse "
      "! fakesink name=sink sync=false", path);
  p = gst_parse_launch (desc, NULL);
  g_free (desc);
  fail_unless (p != NULL);
  g_mutex_init (&c.lock);
  c.bufs = g_ptr_array_new_with_free_func ((GDestroyNotify) gst_buffer_unref);
  sink = gst_bin_get_by_name (GST_BIN (p), "sink");
  pad = gst_element_get_static_pad (sink, "sink");
  gst_pad_add_probe (pad, GST_PAD_PROBE_TYPE_BUFFER |
      GST_PAD_PROBE_TYPE_EVENT_FLUSH | GST_PAD_PROBE_TYPE_EVENT_DOWNSTREAM,
      collect_probe, &c, NULL);
  gst_object_unref (pad);

  fail_unless (gst_element_set_state (p, GST_STATE_PAUSED) !=
      GST_STATE_CHANGE_FAILURE);
  fail_unless_equals_int (gst_element_get_state (p, NULL, NULL,
          30 * GST_SECOND), GST_STATE_CHANGE_SUCCESS);
  fail_unless (gst_element_query_duration (p, GST_FORMAT_TIME, &dur));
  fail_unless_equals_uint64 (dur, 50 * FRAME_NS);

  /* Reverse playback is refused, not answered by an EOS with no frame. */
  fail_if (gst_element_seek (p, -1.0, GST_FORMAT_TIME, GST_SEEK_FLAG_FLUSH,
          GST_SEEK_TYPE_SET, 0, GST_SEEK_TYPE_SET, 40 * FRAME_NS),
      "a seek at rate -1 was accepted");

  /* Frame 35: in segment 3 (frames 30-39). */
  fail_unless (gst_element_seek_simple (p, GST_FORMAT_TIME,
          GST_SEEK_FLAG_FLUSH, 35 * FRAME_NS));
  fail_unless_equals_int (gst_element_get_state (p, NULL, NULL,
          30 * GST_SECOND), GST_STATE_CHANGE_SUCCESS);
  fail_unless (gst_element_set_state (p, GST_STATE_PLAYING) !=
      GST_STATE_CHANGE_FAILURE);
  bus = gst_element_get_bus (p);
  msg = gst_bus_timed_pop_filtered (bus, 30 * GST_SECOND,
      GST_MESSAGE_EOS | GST_MESSAGE_ERROR);
  fail_unless (msg != NULL, "timeout");
  fail_unless_equals_int (GST_MESSAGE_TYPE (msg), GST_MESSAGE_EOS);
  gst_message_unref (msg);
  gst_object_unref (bus);

  for (i = 0; i < ts.meta->len; i++) {
    const mw_packet *m = test_stream_meta (&ts, i);

    if (m->type == MW_PACKET_KEY && m->segment == 3)
      key = i;
  }
  fail_unless (key > 0);
  g_mutex_lock (&c.lock);
  /* The header again, then segment 3 from its KEY to the end. */
  fail_unless_equals_int (c.bufs->len, 1 + ts.meta->len - key);
  {
    GstBuffer *hdr = g_ptr_array_index (c.bufs, 0);
    GstBuffer *k = g_ptr_array_index (c.bufs, 1);
    GBytes *r;
    gsize rs;
    const guint8 *rd;
    gsize ps;
    const guint8 *pd = g_bytes_get_data (g_ptr_array_index (ts.packets, 0),
        &ps);

    fail_unless (GST_BUFFER_FLAG_IS_SET (hdr, GST_BUFFER_FLAG_HEADER));
    fail_unless (GST_BUFFER_FLAG_IS_SET (hdr, GST_BUFFER_FLAG_DISCONT));
    r = record_bytes (pd, ps);
    rd = g_bytes_get_data (r, &rs);
    fail_unless (buffer_equals (hdr, rd, rs), "not the header");
    g_bytes_unref (r);
    fail_unless_equals_uint64 (GST_BUFFER_PTS (k), 30 * FRAME_NS);
    fail_unless (!GST_BUFFER_FLAG_IS_SET (k, GST_BUFFER_FLAG_DELTA_UNIT));
    for (i = 1; i < c.bufs->len; i++)
      check_parsed (g_ptr_array_index (c.bufs, i), &ts, key + i - 1, TRUE);
  }
  g_mutex_unlock (&c.lock);

  /* KEY_UNIT: the segment starts at a KEY (segments of 10 frames), before
   * the target, after it, or the nearer. */
  {
    const struct
    {
      guint target;
      GstSeekFlags snap;
      guint start;
    } keys[] = {
      {35, 0, 30}, {35, GST_SEEK_FLAG_SNAP_BEFORE, 30},
      {35, GST_SEEK_FLAG_SNAP_AFTER, 40}, {36, GST_SEEK_FLAG_SNAP_NEAREST, 40},
      {34, GST_SEEK_FLAG_SNAP_NEAREST, 30}, {20, GST_SEEK_FLAG_SNAP_AFTER, 20},
    };

    fail_unless (gst_element_set_state (p, GST_STATE_PAUSED) !=
        GST_STATE_CHANGE_FAILURE);
    for (i = 0; i < G_N_ELEMENTS (keys); i++) {
      fail_unless (gst_element_seek_simple (p, GST_FORMAT_TIME,
              GST_SEEK_FLAG_FLUSH | GST_SEEK_FLAG_KEY_UNIT | keys[i].snap,
              keys[i].target * FRAME_NS));
      fail_unless_equals_int (gst_element_get_state (p, NULL, NULL,
              30 * GST_SECOND), GST_STATE_CHANGE_SUCCESS);
      g_mutex_lock (&c.lock);
      fail_unless_equals_int64 (c.segment_start, keys[i].start * FRAME_NS);
      g_mutex_unlock (&c.lock);
    }
  }

  gst_element_set_state (p, GST_STATE_NULL);
  gst_object_unref (sink);
  gst_object_unref (p);
  g_ptr_array_unref (c.bufs);
  g_mutex_clear (&c.lock);
  g_unlink (path);
  g_free (path);
  remove_temp_dir (dir);
  g_bytes_unref (mwv);
  test_stream_clear (&ts);
}

GST_END_TEST;

static Suite *
meshwaveparse_suite (void)
{
  Suite *s = suite_create ("meshwaveparse");
  TCase *tc = tcase_create ("general");

  tcase_set_timeout (tc, 120);
  suite_add_tcase (s, tc);
  tcase_add_test (tc, test_split_records);
  tcase_add_test (tc, test_records_out);
  tcase_add_test (tc, test_resync);
  tcase_add_test (tc, test_damaged_and_truncated);
  tcase_add_test (tc, test_garbage);
  tcase_add_test (tc, test_typefind);
  tcase_add_test (tc, test_duration_and_seek);
  return s;
}

GST_CHECK_MAIN (meshwaveparse);
