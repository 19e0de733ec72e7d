/* meshwavedec in a GstHarness: caps and topology before the first frame,
 * the library's frames with their timestamps, each as soon as it is
 * complete; corrupt packets, lost packets, gaps and a missing header do not
 * stop it; play mode at EOS and on a live clock; flushing. */
#include "codec_test.h"

#define PKT_CAPS_FMT "model/x-meshwave, vertices=%u, triangles=%u, " \
  "framerate=25/1, stream-format=%s"

static GstHarness *
dec_harness (TestStream * ts, const gchar * props, gboolean records)
{
  gchar *desc = g_strdup_printf ("meshwavedec %s", props ? props : "");
  GstHarness *h = gst_harness_new_parse (desc);
  gchar *caps;

  g_free (desc);
  caps = g_strdup_printf (PKT_CAPS_FMT, ts->nv, ts->nt,
      records ? "mwv" : "packet");
  gst_harness_set_src_caps_str (h, caps);
  g_free (caps);
  return h;
}

/* Pulls every frame in the queue, checking its timestamps against
 * *next (the frame expected) and, when ref is set, its floats. */
static guint
pull_frames (GstHarness * h, TestStream * ts, guint * next,
    const gfloat * ref, guint ref_count)
{
  GstBuffer *buf;
  guint n = 0;

  while ((buf = gst_harness_try_pull (h))) {
    guint f = *next;

    fail_unless_equals_uint64 (GST_BUFFER_OFFSET (buf), f);
    fail_unless_equals_uint64 (GST_BUFFER_PTS (buf), f * FRAME_NS);
    fail_unless_equals_uint64 (GST_BUFFER_DURATION (buf), FRAME_NS);
    fail_unless_equals_uint64 (gst_buffer_get_size (buf), (gsize) ts->nv * 12);
    if (ref && f < ref_count)
      fail_unless (buffer_equals_floats (buf, ref + (gsize) f * ts->nv * 3,
              ts->nv), "frame %u differs from the library's", f);
    gst_buffer_unref (buf);
    (*next)++;
    n++;
  }
  return n;
}

/* Caps, then topology, then frames; each frame as soon as the library
 * says it is complete, equal to the library's decode. */
GST_START_TEST (test_frames_as_complete)
{
  TestStream ts;
  GstHarness *h;
  gfloat *ref;
  guint count, i, next = 0;
  GstCaps *caps;
  GstEvent *topo;
  guint nv, nt;
  GstBuffer *tris;

  test_stream_encode (&ts, 60, 20, MW_ORDER_TIME, 600, 60);
  count = reference_decode (&ts, ts.packets->len, FALSE, &ref);
  fail_unless_equals_int (count, 60);

  h = dec_harness (&ts, NULL, FALSE);
  for (i = 0; i < ts.packets->len; i++) {
    const mw_packet *m = test_stream_meta (&ts, i);

    fail_unless_equals_int (gst_harness_push (h, test_stream_buffer (&ts, i,
                FALSE)), GST_FLOW_OK);
    pull_frames (h, &ts, &next, ref, count);
    if (m->type != MW_PACKET_HEADER)
      fail_unless_equals_uint64 (next, m->frames_complete);
    if (i == 0) {
      /* The caps come from the header. */
      caps = gst_pad_get_current_caps (h->sinkpad);
      fail_unless (caps == NULL, "caps before any frame could be shown");
    }
  }
  fail_unless (gst_harness_push_event (h, gst_event_new_eos ()));
  pull_frames (h, &ts, &next, ref, count);
  fail_unless_equals_int (next, 60);

  caps = gst_pad_get_current_caps (h->sinkpad);
  fail_unless (caps != NULL);
  {
    guint cv, ct;
    gint n, d;

    fail_unless (gst_mesh_caps_parse (caps, &cv, &ct, &n, &d));
    fail_unless_equals_int (cv, ts.nv);
    fail_unless_equals_int (ct, ts.nt);
    fail_unless_equals_int (n, 25);
    fail_unless_equals_int (d, 1);
    fail_unless (gst_structure_has_name (gst_caps_get_structure (caps, 0),
            GST_MESH_RAW_MEDIA_TYPE));
  }
  gst_caps_unref (caps);
  topo = gst_pad_get_sticky_event (h->sinkpad,
      GST_EVENT_CUSTOM_DOWNSTREAM_STICKY, 0);
  fail_unless (topo != NULL, "no topology event");
  fail_unless (gst_mesh_topology_event_parse (topo, &nv, &nt, &tris));
  fail_unless_equals_int (nv, ts.nv);
  fail_unless_equals_int (nt, ts.nt);
  fail_unless (buffer_equals (tris, (const guint8 *) ts.tri,
          (gsize) ts.nt * 12));
  gst_buffer_unref (tris);
  gst_event_unref (topo);

  /* Order on the pad: caps, segment, topology, then the first buffer. */
  {
    GstEvent *ev;
    gint caps_at = -1, seg_at = -1, topo_at = -1, k = 0;

    while ((ev = gst_harness_try_pull_event (h))) {
      if (GST_EVENT_TYPE (ev) == GST_EVENT_CAPS && caps_at < 0)
        caps_at = k;
      else if (GST_EVENT_TYPE (ev) == GST_EVENT_SEGMENT && seg_at < 0)
        seg_at = k;
      else if (gst_mesh_topology_event_parse (ev, NULL, NULL, NULL))
        topo_at = k;
      gst_event_unref (ev);
      k++;
    }
    fail_unless (caps_at >= 0 && seg_at > caps_at && topo_at > seg_at);
  }
  g_free (ref);
  gst_harness_teardown (h);
  test_stream_clear (&ts);
}

GST_END_TEST;

/* .mwv records in, whole-animation stream: the same frames. */
GST_START_TEST (test_records_in)
{
  TestStream ts;
  GstHarness *h;
  gfloat *ref;
  guint count, i, next = 0;

  test_stream_encode (&ts, 33, 0, MW_ORDER_TIME, 0, 0);
  count = reference_decode (&ts, ts.packets->len, FALSE, &ref);
  h = dec_harness (&ts, NULL, TRUE);
  for (i = 0; i < ts.packets->len; i++)
    fail_unless_equals_int (gst_harness_push (h, test_stream_buffer (&ts, i,
                TRUE)), GST_FLOW_OK);
  fail_unless (gst_harness_push_event (h, gst_event_new_eos ()));
  pull_frames (h, &ts, &next, ref, count);
  fail_unless_equals_int (next, 33);
  g_free (ref);
  gst_harness_teardown (h);
  test_stream_clear (&ts);
}

GST_END_TEST;

static gboolean
frames_equal_from (GstHarness * h, TestStream * ts, const gfloat * ref,
    guint from, guint * total)
{
  GstBuffer *buf;
  gboolean ok = TRUE;

  *total = 0;
  while ((buf = gst_harness_try_pull (h))) {
    guint f = (guint) GST_BUFFER_OFFSET (buf);

    fail_unless_equals_int (f, *total);
    fail_unless_equals_uint64 (GST_BUFFER_PTS (buf), f * FRAME_NS);
    if (f >= from && !buffer_equals_floats (buf, ref + (gsize) f * ts->nv * 3,
            ts->nv))
      ok = FALSE;
    gst_buffer_unref (buf);
    (*total)++;
  }
  return ok;
}

/* Damaged packets: each is dropped with a warning, and every frame still
 * comes out; segments after the damage are exact. */
GST_START_TEST (test_corrupt_packets)
{
  TestStream ts;
  GstHarness *h;
  GstBus *bus;
  gfloat *ref;
  guint count, i, total, bad = 0, damaged_seg = 1;

  test_stream_encode (&ts, 60, 20, MW_ORDER_TIME, 400, 60);
  count = reference_decode (&ts, ts.packets->len, FALSE, &ref);
  fail_unless_equals_int (count, 60);

  for (int variant = 0; variant < 3; variant++) {
    h = dec_harness (&ts, NULL, variant == 2);
    bus = harness_bus (h);
    bad = 0;
    for (i = 0; i < ts.packets->len; i++) {
      const mw_packet *m = test_stream_meta (&ts, i);
      GstBuffer *buf = test_stream_buffer (&ts, i, variant == 2);

      if (m->type == MW_PACKET_NODES && m->segment == damaged_seg
          && bad < 2) {
        GstMapInfo map;

        buf = gst_buffer_make_writable (buf);
        if (variant == 1) {
          gst_buffer_set_size (buf, 2); /* cut short */
        } else {
          gst_buffer_map (buf, &map, GST_MAP_WRITE);
          if (variant == 0)
            map.data[0] = 0x77; /* no such packet type */
          else
            map.data[map.size / 2] ^= 0x55;     /* the CRC catches it */
          gst_buffer_unmap (buf, &map);
        }
        bad++;
      }
      fail_unless_equals_int (gst_harness_push (h, buf), GST_FLOW_OK);
    }
    fail_unless_equals_int (bad, 2);
    fail_unless (gst_harness_push_event (h, gst_event_new_eos ()));
    fail_unless (bus_count (bus, GST_MESSAGE_WARNING) >= 1,
        "variant %d: no warning", variant);
    fail_unless_equals_int (bus_count (bus, GST_MESSAGE_ERROR), 0);
    fail_unless (frames_equal_from (h, &ts, ref, (damaged_seg + 1) * 20,
            &total), "variant %d: frames after the damage differ", variant);
    fail_unless_equals_int (total, 60);
    gst_element_set_bus (h->element, NULL);
    gst_object_unref (bus);
    gst_harness_teardown (h);
  }
  g_free (ref);
  test_stream_clear (&ts);
}

GST_END_TEST;

/* Garbage: max-errors (default 10) packets dropped in a row, each with a
 * warning, then an ERROR and a flow error, not a warning a packet until
 * EOS; max-errors=-1 never fails. */
GST_START_TEST (test_max_errors)
{
  TestStream ts;
  guint8 junk[100];
  guint i, k;

  test_stream_encode (&ts, 20, 20, MW_ORDER_TIME, 0, 20);
  for (i = 0; i < sizeof (junk); i++)
    junk[i] = (guint8) (0x77 + 13 * i);
  for (k = 0; k < 2; k++) {
    GstHarness *h = dec_harness (&ts, k == 0 ? NULL : "max-errors=-1", FALSE);
    GstBus *bus = harness_bus (h);
    GstFlowReturn ret = GST_FLOW_OK;

    for (i = 0; i < 40 && ret == GST_FLOW_OK; i++)
      ret = gst_harness_push (h, gst_buffer_new_memdup (junk, sizeof (junk)));
    if (k == 0) {
      fail_unless_equals_int (ret, GST_FLOW_ERROR);
      fail_unless_equals_int (i, 11);
      fail_unless_equals_int (bus_count (bus, GST_MESSAGE_ERROR), 1);
    } else {
      /* (bus_count drops the other types: warnings first.) */
      fail_unless_equals_int (ret, GST_FLOW_OK);
      fail_unless_equals_int (bus_count (bus, GST_MESSAGE_WARNING), 40);
      fail_unless_equals_int (bus_count (bus, GST_MESSAGE_ERROR), 0);
    }
    gst_element_set_bus (h->element, NULL);
    gst_object_unref (bus);
    gst_harness_teardown (h);
  }
  test_stream_clear (&ts);
}

GST_END_TEST;

/* Lost packets (DISCONT on the next one): wait does not stall, frames keep
 * coming before the end of the stream. */
GST_START_TEST (test_lost_packets_discont)
{
  TestStream ts;
  GstHarness *h;
  gfloat *ref;
  guint count, i, next = 0, dropped = 0;
  guint64 lost_first = 0;
  gboolean discont = FALSE;

  /* One tree: only the time-order rule can tell frames are stuck. */
  test_stream_encode (&ts, 50, 0, MW_ORDER_TIME, 300, 50);
  count = reference_decode (&ts, ts.packets->len, FALSE, &ref);
  fail_unless_equals_int (count, 50);
  h = dec_harness (&ts, NULL, FALSE);
  for (i = 0; i < ts.packets->len; i++) {
    const mw_packet *m = test_stream_meta (&ts, i);
    GstBuffer *buf;

    if (m->type == MW_PACKET_NODES && m->first_frame >= 10 && dropped < 3) {
      if (dropped == 0)
        lost_first = m->first_frame;
      dropped++;
      discont = TRUE;
      continue;
    }
    buf = test_stream_buffer (&ts, i, FALSE);
    if (discont) {
      GST_BUFFER_FLAG_SET (buf, GST_BUFFER_FLAG_DISCONT);
      discont = FALSE;
    }
    fail_unless_equals_int (gst_harness_push (h, buf), GST_FLOW_OK);
  }
  fail_unless_equals_int (dropped, 3);
  /* Before EOS, frames well past the loss are out already. */
  pull_frames (h, &ts, &next, ref, lost_first);
  fail_unless (next > lost_first + 5, "wait stalled at frame %u", next);
  fail_unless (gst_harness_push_event (h, gst_event_new_eos ()));
  pull_frames (h, &ts, &next, ref, lost_first);
  fail_unless_equals_int (next, 50);
  g_free (ref);
  gst_harness_teardown (h);
  test_stream_clear (&ts);
}

GST_END_TEST;

/* A GAP over lost packets: the frames of its time range come out at once,
 * best effort. */
GST_START_TEST (test_gap)
{
  TestStream ts;
  GstHarness *h;
  guint i, next = 0, skip_from = 0;
  gboolean skipping = FALSE;

  test_stream_encode (&ts, 40, 20, MW_ORDER_TIME, 0, 40);
  h = dec_harness (&ts, NULL, FALSE);
  /* Everything up to segment 1, which never comes. */
  for (i = 0; i < ts.packets->len; i++) {
    const mw_packet *m = test_stream_meta (&ts, i);

    if (m->segment == 1 || m->type == MW_PACKET_END) {
      skipping = TRUE;
      skip_from = i;
      break;
    }
    fail_unless_equals_int (gst_harness_push (h, test_stream_buffer (&ts, i,
                FALSE)), GST_FLOW_OK);
  }
  fail_unless (skipping);
  fail_unless (skip_from > 0);
  pull_frames (h, &ts, &next, NULL, 0);
  fail_unless_equals_int (next, 20);
  fail_unless (gst_harness_push_event (h, gst_event_new_gap (20 * FRAME_NS,
              10 * FRAME_NS)));
  pull_frames (h, &ts, &next, NULL, 0);
  fail_unless_equals_int (next, 30);
  gst_harness_teardown (h);
  test_stream_clear (&ts);
}

GST_END_TEST;

/* No header at all: an error at EOS, not a crash. Garbage likewise. */
GST_START_TEST (test_no_header)
{
  TestStream ts;
  GstHarness *h;
  GstBus *bus;
  guint i;

  test_stream_encode (&ts, 20, 0, MW_ORDER_TIME, 0, 0);
  h = dec_harness (&ts, NULL, FALSE);
  bus = harness_bus (h);
  for (i = 1; i < ts.packets->len; i++)
    gst_harness_push (h, test_stream_buffer (&ts, i, FALSE));
  for (i = 0; i < 20; i++) {
    guint8 junk[64];
    guint k;

    for (k = 0; k < sizeof (junk); k++)
      junk[k] = (guint8) g_random_int ();
    gst_harness_push (h, gst_buffer_new_memdup (junk, 1 + i * 3));
  }
  fail_unless_equals_int (gst_harness_buffers_in_queue (h), 0);
  gst_harness_push_event (h, gst_event_new_eos ());
  fail_unless (bus_count (bus, GST_MESSAGE_ERROR) >= 1);
  gst_element_set_bus (h->element, NULL);
  gst_object_unref (bus);
  gst_harness_teardown (h);
  test_stream_clear (&ts);
}

GST_END_TEST;

/* The stream stops half way: wait pushes the complete frames, play all of
 * them (best effort) at EOS. */
GST_START_TEST (test_truncated_wait_and_play)
{
  TestStream ts;
  guint half, wait_frames, play_frames, ref_wait, ref_play, i, next;
  gfloat *ref_w, *ref_p;
  GstHarness *h;

  test_stream_encode (&ts, 50, 0, MW_ORDER_TIME, 300, 50);
  half = ts.packets->len / 2;
  ref_wait = reference_decode (&ts, half, FALSE, &ref_w);
  ref_play = reference_decode (&ts, half, TRUE, &ref_p);
  fail_unless (ref_wait < 50);
  fail_unless_equals_int (ref_play, 50);

  h = dec_harness (&ts, "strategy=wait", FALSE);
  for (i = 0; i < half; i++)
    gst_harness_push (h, test_stream_buffer (&ts, i, FALSE));
  gst_harness_push_event (h, gst_event_new_eos ());
  next = 0;
  wait_frames = pull_frames (h, &ts, &next, ref_w, ref_wait);
  fail_unless_equals_int (wait_frames, ref_wait);
  gst_harness_teardown (h);

  /* The harness claims to be live: play then works on the clock, so make
   * it not live for the non-live behaviour. */
  h = gst_harness_new_parse ("meshwavedec strategy=play");
  {
    gchar *caps = g_strdup_printf (PKT_CAPS_FMT, ts.nv, ts.nt, "packet");

    gst_harness_set_src_caps_str (h, caps);
    g_free (caps);
  }
  gst_harness_set_live (h, FALSE);
  /* Paused, as a non-live pipeline is while it prerolls: in PLAYING on
   * the harness's clock, which starts at 0, frame 0 would be due at once
   * and leave with what had arrived when the task looked (as it does in a
   * slow build). */
  gst_element_set_state (h->element, GST_STATE_PAUSED);
  for (i = 0; i < half; i++)
    gst_harness_push (h, test_stream_buffer (&ts, i, FALSE));
  /* The complete frames leave from the task at once; the clock is never
   * advanced, so the others wait for their time, or for EOS. */
  for (next = 0; next < ref_wait; next++) {
    GstBuffer *buf = gst_harness_pull (h);

    fail_unless (buf != NULL);
    fail_unless_equals_uint64 (GST_BUFFER_OFFSET (buf), next);
    fail_unless (buffer_equals_floats (buf, ref_p + (gsize) next * ts.nv * 3,
            ts.nv), "frame %u", next);
    gst_buffer_unref (buf);
  }
  gst_harness_push_event (h, gst_event_new_eos ());
  /* Then, from the task too, every frame left. */
  for (; next < ref_play; next++) {
    GstBuffer *buf = gst_harness_pull (h);

    fail_unless (buf != NULL, "frame %u missing after EOS", next);
    fail_unless_equals_uint64 (GST_BUFFER_OFFSET (buf), next);
    fail_unless (buffer_equals_floats (buf, ref_p + (gsize) next * ts.nv * 3,
            ts.nv), "frame %u", next);
    gst_buffer_unref (buf);
  }
  play_frames = next;
  fail_unless_equals_int (play_frames, 50);
  gst_harness_teardown (h);
  g_free (ref_w);
  g_free (ref_p);
  test_stream_clear (&ts);
}

GST_END_TEST;

/* Play on the clock: with only the header and a few packets in, each clock
 * tick still gets its frame; packets that arrive later make the frames
 * after them complete. Live, and not live (a file over a slow link). */
static void
play_on_clock (gboolean live)
{
  TestStream ts;
  GstHarness *h;
  GstBuffer *buf;
  guint i, f;
  gfloat *ref;
  guint count;

  test_stream_encode (&ts, 20, 0, MW_ORDER_TIME, 300, 20);
  count = reference_decode (&ts, ts.packets->len, FALSE, &ref);
  fail_unless_equals_int (count, 20);
  h = dec_harness (&ts, "strategy=play", FALSE);
  gst_harness_use_testclock (h);
  if (live)
    gst_harness_set_upstream_latency (h, 0);
  else
    gst_harness_set_live (h, FALSE);
  /* The header and the first NODES packet only. */
  gst_harness_push (h, test_stream_buffer (&ts, 0, FALSE));
  gst_harness_push (h, test_stream_buffer (&ts, 1, FALSE));
  for (f = 0; f < 5; f++) {
    /* Once the task waits for a deadline, every frame due is out. */
    fail_unless (gst_harness_wait_for_clock_id_waits (h, 1, 10),
        "frame %u is not waited for on the clock", f);
    if (gst_harness_buffers_in_queue (h) == 0)
      fail_unless (gst_harness_crank_single_clock_wait (h));
    buf = gst_harness_pull (h);
    fail_unless_equals_uint64 (GST_BUFFER_OFFSET (buf), f);
    fail_unless_equals_uint64 (GST_BUFFER_PTS (buf), f * FRAME_NS);
    gst_buffer_unref (buf);
  }
  /* Now the rest: the remaining frames are complete and leave at once. */
  for (i = 2; i < ts.packets->len; i++)
    gst_harness_push (h, test_stream_buffer (&ts, i, FALSE));
  for (f = 5; f < 20; f++) {
    buf = gst_harness_pull (h);
    fail_unless_equals_uint64 (GST_BUFFER_OFFSET (buf), f);
    fail_unless (buffer_equals_floats (buf, ref + (gsize) f * ts.nv * 3,
            ts.nv), "frame %u", f);
    gst_buffer_unref (buf);
  }
  gst_harness_push_event (h, gst_event_new_eos ());
  {
    GstEvent *ev;
    gboolean eos = FALSE;

    while (!eos && (ev = gst_harness_pull_event (h))) {
      eos = GST_EVENT_TYPE (ev) == GST_EVENT_EOS;
      gst_event_unref (ev);
    }
    fail_unless (eos);
  }
  g_free (ref);
  gst_harness_teardown (h);
  test_stream_clear (&ts);
}

GST_START_TEST (test_play_live_clock)
{
  play_on_clock (TRUE);
}

GST_END_TEST;

GST_START_TEST (test_play_clock_not_live)
{
  play_on_clock (FALSE);
}

GST_END_TEST;

/* Non-live play after a loss: once the next segment's KEY is in, the
 * frames of the damaged segment can no longer complete and go out at once,
 * paused as in preroll, as wait mode sends them; they used to wait for
 * their time, and the input ran ahead of the display unbounded. */
static void
push_with_a_hole (GstHarness * h, TestStream * ts, guint drop, guint until)
{
  guint i;

  for (i = 0; i <= until; i++)
    if (i != drop)
      gst_harness_push (h, test_stream_buffer (ts, i, FALSE));
}

GST_START_TEST (test_play_after_loss_not_live)
{
  TestStream ts;
  GstHarness *hw, *hp;
  guint i, drop = 0, key1 = 0, f;
  GstBuffer *bw, *bp;

  test_stream_encode (&ts, 40, 20, MW_ORDER_TIME, 300, 40);
  for (i = 1; i < ts.packets->len && !key1; i++) {
    const mw_packet *m = test_stream_meta (&ts, i);

    if (m->type == MW_PACKET_NODES && m->segment == 0)
      drop = i;
    if (m->type == MW_PACKET_KEY && m->segment == 1)
      key1 = i;
  }
  fail_unless (drop > 0 && key1 > drop);

  hw = dec_harness (&ts, "strategy=wait", FALSE);
  push_with_a_hole (hw, &ts, drop, key1);
  hp = dec_harness (&ts, "strategy=play", FALSE);
  gst_harness_set_live (hp, FALSE);
  gst_element_set_state (hp->element, GST_STATE_PAUSED);
  push_with_a_hole (hp, &ts, drop, key1);
  for (f = 0; f < 20; f++) {
    bw = gst_harness_pull (hw);
    /* the task's: a pull that times out (60 s) fails the test */
    bp = gst_harness_pull (hp);
    fail_unless (bw != NULL && bp != NULL, "frame %u missing", f);
    fail_unless_equals_uint64 (GST_BUFFER_OFFSET (bp), f);
    fail_unless_equals_uint64 (gst_buffer_get_size (bp),
        gst_buffer_get_size (bw));
    {
      GstMapInfo mw;

      fail_unless (gst_buffer_map (bw, &mw, GST_MAP_READ));
      fail_unless (gst_buffer_memcmp (bp, 0, mw.data, mw.size) == 0,
          "frame %u differs from wait mode's", f);
      gst_buffer_unmap (bw, &mw);
    }
    gst_buffer_unref (bw);
    gst_buffer_unref (bp);
  }
  gst_harness_teardown (hw);
  gst_harness_teardown (hp);
  test_stream_clear (&ts);
}

GST_END_TEST;

/* A flushing seek: the decoder starts again at the KEY it is given,
 * frames before the segment start are not pushed, the rest are exact. */
GST_START_TEST (test_flush_and_key)
{
  TestStream ts;
  GstHarness *h;
  gfloat *ref;
  guint count, i, key = 0, f;
  GstSegment seg;
  GstBuffer *buf;

  test_stream_encode (&ts, 60, 20, MW_ORDER_TIME, 0, 60);
  count = reference_decode (&ts, ts.packets->len, FALSE, &ref);
  h = dec_harness (&ts, NULL, FALSE);
  for (i = 0; i < 6; i++)
    gst_harness_push (h, test_stream_buffer (&ts, i, FALSE));
  while ((buf = gst_harness_try_pull (h)))
    gst_buffer_unref (buf);

  fail_unless (gst_harness_push_event (h, gst_event_new_flush_start ()));
  fail_unless (gst_harness_push_event (h, gst_event_new_flush_stop (TRUE)));
  gst_segment_init (&seg, GST_FORMAT_TIME);
  seg.start = 25 * FRAME_NS;
  seg.time = seg.start;
  fail_unless (gst_harness_push_event (h, gst_event_new_segment (&seg)));
  /* The header again, then segment 1 from its KEY. */
  gst_harness_push (h, test_stream_buffer (&ts, 0, FALSE));
  for (i = 0; i < ts.packets->len; i++)
    if (test_stream_meta (&ts, i)->type == MW_PACKET_KEY) {
      key = i;
      break;
    }
  fail_unless (key > 0);
  for (i = key; i < ts.packets->len; i++)
    gst_harness_push (h, test_stream_buffer (&ts, i, FALSE));
  gst_harness_push_event (h, gst_event_new_eos ());
  for (f = 25; f < 60; f++) {
    buf = gst_harness_pull (h);
    fail_unless_equals_uint64 (GST_BUFFER_OFFSET (buf), f);
    fail_unless_equals_uint64 (GST_BUFFER_PTS (buf), f * FRAME_NS);
    fail_unless (buffer_equals_floats (buf, ref + (gsize) f * ts.nv * 3,
            ts.nv), "frame %u", f);
    if (f == 25)
      fail_unless (GST_BUFFER_FLAG_IS_SET (buf, GST_BUFFER_FLAG_DISCONT));
    gst_buffer_unref (buf);
  }
  fail_unless_equals_int (gst_harness_buffers_in_queue (h), 0);
  fail_unless_equals_int (count, 60);
  g_free (ref);
  gst_harness_teardown (h);
  test_stream_clear (&ts);
}

GST_END_TEST;

/* A stream that starts at time t (a live source) keeps t: frame n at
 * t + n frames. */
GST_START_TEST (test_timestamp_offset)
{
  TestStream ts;
  GstHarness *h;
  guint i;
  GstBuffer *buf;
  const GstClockTime t0 = 7 * GST_SECOND;

  test_stream_encode (&ts, 10, 0, MW_ORDER_TIME, 0, 0);
  h = dec_harness (&ts, NULL, FALSE);
  for (i = 0; i < ts.packets->len; i++) {
    buf = test_stream_buffer (&ts, i, FALSE);
    GST_BUFFER_PTS (buf) += t0;
    gst_harness_push (h, buf);
  }
  gst_harness_push_event (h, gst_event_new_eos ());
  for (i = 0; i < 10; i++) {
    buf = gst_harness_pull (h);
    fail_unless_equals_uint64 (GST_BUFFER_PTS (buf), t0 + i * FRAME_NS);
    gst_buffer_unref (buf);
  }
  gst_harness_teardown (h);
  test_stream_clear (&ts);
}

GST_END_TEST;

static Suite *
meshwavedec_suite (void)
{
  Suite *s = suite_create ("meshwavedec");
  TCase *tc = tcase_create ("general");

  tcase_set_timeout (tc, 120);
  suite_add_tcase (s, tc);
  tcase_add_test (tc, test_frames_as_complete);
  tcase_add_test (tc, test_records_in);
  tcase_add_test (tc, test_corrupt_packets);
  tcase_add_test (tc, test_max_errors);
  tcase_add_test (tc, test_lost_packets_discont);
  tcase_add_test (tc, test_gap);
  tcase_add_test (tc, test_no_header);
  tcase_add_test (tc, test_truncated_wait_and_play);
  tcase_add_test (tc, test_play_live_clock);
  tcase_add_test (tc, test_play_clock_not_live);
  tcase_add_test (tc, test_play_after_loss_not_live);
  tcase_add_test (tc, test_flush_and_key);
  tcase_add_test (tc, test_timestamp_offset);
  return s;
}

GST_CHECK_MAIN (meshwavedec);
