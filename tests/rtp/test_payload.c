/* rtpmeshwavepay and rtpmeshwavedepay with GstHarness: the payload header,
 * fragmentation at the MTU and reassembly, a lost fragment, the header
 * repeats (config-interval, force-key-unit both ways), the header in the
 * caps, the depayloader's requests for a missing header, and its memory
 * bound against a hostile sender. */
#include <gst/video/video-event.h>

#include "rtp_test.h"

#define FRAMES 100
#define SEGMENT 25

static Cloth cloth;
static GPtrArray *packets;      /* the encoded cloth, one packet a buffer */

static void
setup (void)
{
  cloth_make (&cloth, FRAMES);
  packets = cloth_encode (&cloth, SEGMENT, 1000);
}

static void
teardown (void)
{
  g_ptr_array_unref (packets);
  cloth_clear (&cloth);
}

/* The payloader with "name=value name=value" properties. */
static GstHarness *
pay_harness (const gchar * props)
{
  GstHarness *h = gst_harness_new ("rtpmeshwavepay");
  gchar **kv = g_strsplit (props ? props : "", " ", -1);
  gchar *caps = cloth_caps_string (&cloth);
  guint i;

  for (i = 0; kv[i]; i++) {
    gchar **p = g_strsplit (kv[i], "=", 2);

    if (p[0] && p[1])
      gst_util_set_object_arg (G_OBJECT (h->element), p[0], p[1]);
    g_strfreev (p);
  }
  g_strfreev (kv);
  gst_harness_set_src_caps_str (h, caps);
  g_free (caps);
  return h;
}

/* Pushes packets [from, to) and pulls every RTP packet that comes out. */
static GPtrArray *
pay_packets (GstHarness * h, guint from, guint to)
{
  GPtrArray *out = g_ptr_array_new_with_free_func ((GDestroyNotify)
      gst_buffer_unref);
  guint i;
  GstBuffer *b;

  for (i = from; i < to; i++) {
    fail_unless_equals_int (gst_harness_push (h,
            gst_buffer_ref (g_ptr_array_index (packets, i))), GST_FLOW_OK);
    while ((b = gst_harness_try_pull (h)))
      g_ptr_array_add (out, b);
  }
  return out;
}

static guint
count_headers (GPtrArray * rtp)
{
  guint i, n = 0;

  for (i = 0; i < rtp->len; i++) {
    PayHeader ph = { 0 };

    fail_unless (pay_header_parse (g_ptr_array_index (rtp, i), &ph));
    if (ph.type == MW_PACKET_HEADER && (ph.frag == 0 || ph.frag == 1))
      n++;
  }
  return n;
}

static GPtrArray *
depay_all (GstHarness * h, GPtrArray * rtp, gint skip)
{
  GPtrArray *out = g_ptr_array_new_with_free_func ((GDestroyNotify)
      gst_buffer_unref);
  guint i;
  GstBuffer *b;

  for (i = 0; i < rtp->len; i++) {
    if ((gint) i == skip)
      continue;
    fail_unless_equals_int (gst_harness_push (h,
            gst_buffer_ref (g_ptr_array_index (rtp, i))), GST_FLOW_OK);
    while ((b = gst_harness_try_pull (h)))
      g_ptr_array_add (out, b);
  }
  return out;
}

/* Every packet fits in the MTU; the payload header describes it; the
 * depayloader gives back the very bytes. */
GST_START_TEST (test_roundtrip_fragments)
{
  const guint mtu = 400;
  gchar *props = g_strdup_printf ("mtu=%u config-interval=0", mtu);
  GstHarness *pay = pay_harness (props);
  GstHarness *depay;
  GPtrArray *rtp, *out;
  guint i, whole = 0, fragmented = 0, k;
  guint32 ident = 0;
  GstCaps *caps;

  g_free (props);
  rtp = pay_packets (pay, 0, packets->len);
  fail_unless (rtp->len > packets->len, "nothing was fragmented");

  /* The header, RTP by RTP packet. */
  k = 0;
  for (i = 0; i < rtp->len; i++) {
    GstBuffer *b = g_ptr_array_index (rtp, i);
    GstBuffer *src = g_ptr_array_index (packets, k);
    PayHeader ph = { 0 };

    fail_unless (gst_buffer_get_size (b) <= mtu, "RTP packet of %"
        G_GSIZE_FORMAT " bytes over the MTU", gst_buffer_get_size (b));
    fail_unless (pay_header_parse (b, &ph));
    if (i == 0)
      ident = ph.ident;
    fail_unless_equals_int (ph.ident, ident);
    fail_unless_equals_int (ph.type, packet_type (src));
    /* the marker ends a meshwave packet */
    fail_unless_equals_int (ph.marker, ph.frag == 0 || ph.frag == 3);
    /* 90 kHz time of the packet's first frame */
    fail_unless_equals_uint64 (GST_BUFFER_PTS (b), GST_BUFFER_PTS (src));
    if (ph.frag == 0 || ph.frag == 1)
      fail_unless_equals_int (ph.offset, 0);
    if (ph.frag == 0)
      whole++;
    if (ph.frag == 1)
      fragmented++;
    if (ph.frag == 0 || ph.frag == 3) {
      fail_unless_equals_int (ph.offset + ph.payload_len,
          gst_buffer_get_size (src));
      k++;
    }
  }
  fail_unless_equals_int (k, packets->len);
  fail_unless (whole > 0 && fragmented > 0);
  {
    PayHeader a = { 0 }, b = { 0 };

    /* RTP timestamps follow the packets' times at 90 kHz. */
    pay_header_parse (g_ptr_array_index (rtp, 0), &a);
    pay_header_parse (g_ptr_array_index (rtp, rtp->len - 1), &b);
    fail_unless_equals_uint64 ((guint32) (b.timestamp - a.timestamp),
        gst_util_uint64_scale (GST_BUFFER_PTS (g_ptr_array_index (packets,
                    packets->len - 1)), 90000, GST_SECOND));
  }

  caps = gst_pad_get_current_caps (pay->sinkpad);
  {
    GstStructure *s = gst_caps_get_structure (caps, 0);
    gint rate = 0;

    fail_unless_equals_string (gst_structure_get_string (s, "media"),
        "application");
    fail_unless_equals_string (gst_structure_get_string (s,
            "encoding-name"), "X-MESHWAVE");
    fail_unless (gst_structure_get_int (s, "clock-rate", &rate));
    fail_unless_equals_int (rate, 90000);
    /* No header in the caps unless asked. */
    fail_if (gst_structure_has_field (s, "config"));
  }

  depay = depay_harness (caps);
  out = depay_all (depay, rtp, -1);
  fail_unless_equals_int (out->len, packets->len);
  for (i = 0; i < out->len; i++) {
    GstBuffer *o = g_ptr_array_index (out, i);
    GstBuffer *src = g_ptr_array_index (packets, i);
    GstMapInfo map;
    int t = packet_type (src);

    gst_buffer_map (src, &map, GST_MAP_READ);
    fail_unless (gst_buffer_get_size (o) == map.size
        && gst_buffer_memcmp (o, 0, map.data, map.size) == 0,
        "packet %u differs", i);
    gst_buffer_unmap (src, &map);
    fail_unless_equals_int (GST_BUFFER_FLAG_IS_SET (o,
            GST_BUFFER_FLAG_HEADER), t == MW_PACKET_HEADER);
    fail_unless_equals_int (GST_BUFFER_FLAG_IS_SET (o,
            GST_BUFFER_FLAG_DELTA_UNIT), t == MW_PACKET_NODES
        || t == MW_PACKET_END);
  }
  /* Caps from the header. */
  gst_caps_unref (caps);
  caps = gst_pad_get_current_caps (depay->sinkpad);
  {
    GstStructure *s = gst_caps_get_structure (caps, 0);
    gint v = 0, t = 0, n = 0, d = 0;

    fail_unless (gst_structure_has_name (s, "model/x-meshwave"));
    fail_unless (gst_structure_get_int (s, "vertices", &v));
    fail_unless (gst_structure_get_int (s, "triangles", &t));
    fail_unless (gst_structure_get_fraction (s, "framerate", &n, &d));
    fail_unless_equals_int (v, cloth.num_vertices);
    fail_unless_equals_int (t, cloth.num_triangles);
    fail_unless_equals_int (n, CLOTH_FPS);
    fail_unless_equals_int (d, 1);
  }
  gst_caps_unref (caps);

  g_ptr_array_unref (out);
  g_ptr_array_unref (rtp);
  gst_harness_teardown (depay);
  gst_harness_teardown (pay);
}

GST_END_TEST;

/* A lost fragment loses its meshwave packet, and only that one. */
GST_START_TEST (test_lost_fragment)
{
  GstHarness *pay = pay_harness ("mtu=400 config-interval=0");
  GstHarness *depay;
  GPtrArray *rtp, *out;
  gint lost = -1, lost_packet = -1;
  guint i, k = 0;
  GstStructure *stats;
  guint64 incomplete = 0;

  rtp = pay_packets (pay, 0, packets->len);
  /* A middle fragment of a NODES packet after the first segment. */
  for (i = 0; i < rtp->len && lost < 0; i++) {
    PayHeader ph = { 0 };

    pay_header_parse (g_ptr_array_index (rtp, i), &ph);
    if (ph.type == MW_PACKET_NODES && ph.frag == 2
        && GST_BUFFER_PTS (g_ptr_array_index (rtp, i)) > GST_SECOND) {
      lost = i;
      lost_packet = k;
    }
    if (ph.frag == 0 || ph.frag == 3)
      k++;
  }
  fail_unless (lost >= 0);

  depay = depay_harness (NULL);
  out = depay_all (depay, rtp, lost);
  fail_unless_equals_int (out->len, packets->len - 1);
  for (i = 0, k = 0; i < out->len; i++, k++) {
    GstBuffer *o = g_ptr_array_index (out, i);
    GstMapInfo map;

    if ((gint) k == lost_packet)
      k++;
    gst_buffer_map (g_ptr_array_index (packets, k), &map, GST_MAP_READ);
    fail_unless (gst_buffer_memcmp (o, 0, map.data, map.size) == 0);
    gst_buffer_unmap (g_ptr_array_index (packets, k), &map);
    /* The gap shows on the first buffer after it. */
    fail_unless_equals_int (GST_BUFFER_IS_DISCONT (o), (gint) k ==
        lost_packet + 1);
  }
  g_object_get (depay->element, "meshwave-stats", &stats, NULL);
  gst_structure_get_uint64 (stats, "incomplete", &incomplete);
  gst_structure_free (stats);
  fail_unless_equals_uint64 (incomplete, 1);

  g_ptr_array_unref (out);
  g_ptr_array_unref (rtp);
  gst_harness_teardown (depay);
  gst_harness_teardown (pay);
}

GST_END_TEST;

/* The header goes again before a segment start every config-interval
 * seconds: the cloth has segments at 0, 1, 2 and 3 s. */
GST_START_TEST (test_config_interval)
{
  struct
  {
    const gchar *props;
    guint headers;
  } cases[] = {
    {"config-interval=0", 1},
    {"config-interval=1", 4},
    {"config-interval=2", 2},
    {"config-interval=-1", 4},
    {"", 4},                    /* the default: 1 s */
  };
  guint c;

  for (c = 0; c < G_N_ELEMENTS (cases); c++) {
    GstHarness *pay = pay_harness (cases[c].props);
    GPtrArray *rtp = pay_packets (pay, 0, packets->len);
    guint i;

    fail_unless_equals_int (count_headers (rtp), cases[c].headers);
    /* A repeat goes right before a KEY, with its timestamp. */
    for (i = 1; i < rtp->len; i++) {
      PayHeader ph = { 0 }, next = { 0 };
      guint j;

      pay_header_parse (g_ptr_array_index (rtp, i), &ph);
      if (ph.type != MW_PACKET_HEADER || ph.frag > 1)
        continue;
      for (j = i + 1; j < rtp->len; j++) {
        pay_header_parse (g_ptr_array_index (rtp, j), &next);
        if (next.type != MW_PACKET_HEADER)
          break;
      }
      fail_unless_equals_int (next.type, MW_PACKET_KEY);
      fail_unless_equals_int (next.timestamp, ph.timestamp);
    }
    g_ptr_array_unref (rtp);
    gst_harness_teardown (pay);
  }
}

GST_END_TEST;

/* A force-key-unit event from downstream (a depayloader, an RTCP PLI) or
 * upstream brings the header before the next packet, whatever it is. */
GST_START_TEST (test_force_key_unit)
{
  gint dir;

  for (dir = 0; dir < 2; dir++) {
    GstHarness *pay = pay_harness ("config-interval=0");
    GPtrArray *a, *b;
    PayHeader ph = { 0 };
    GstStructure *stats;
    guint64 req = 0;

    a = pay_packets (pay, 0, 5);
    fail_unless_equals_int (count_headers (a), 1);
    if (dir == 0)
      fail_unless (gst_harness_push_upstream_event (pay,
              gst_video_event_new_upstream_force_key_unit
              (GST_CLOCK_TIME_NONE, TRUE, 1)));
    else
      fail_unless (gst_harness_push_event (pay,
              gst_video_event_new_downstream_force_key_unit
              (GST_CLOCK_TIME_NONE, GST_CLOCK_TIME_NONE, GST_CLOCK_TIME_NONE,
                  TRUE, 1)));
    b = pay_packets (pay, 5, 8);
    fail_unless_equals_int (count_headers (b), 1);
    pay_header_parse (g_ptr_array_index (b, 0), &ph);
    fail_unless_equals_int (ph.type, MW_PACKET_HEADER);
    /* only once */
    g_ptr_array_unref (b);
    b = pay_packets (pay, 8, 20);
    fail_unless_equals_int (count_headers (b), 0);

    g_object_get (pay->element, "meshwave-stats", &stats, NULL);
    gst_structure_get_uint64 (stats, "header-requests", &req);
    gst_structure_free (stats);
    fail_unless_equals_uint64 (req, 1);
    g_ptr_array_unref (a);
    g_ptr_array_unref (b);
    gst_harness_teardown (pay);
  }
}

GST_END_TEST;

/* config-in-caps: the header as base64 in the caps; a depayloader given
 * those caps needs no in-band header. */
GST_START_TEST (test_config_in_caps)
{
  GstHarness *pay = pay_harness ("config-in-caps=true config-interval=0");
  GstHarness *depay;
  GPtrArray *rtp, *out, *data_only;
  GstCaps *caps;
  const gchar *config;
  guchar *bytes;
  gsize len;
  GstMapInfo map;
  guint i;
  mw_decoder *dec = NULL;
  guint64 frames;

  rtp = pay_packets (pay, 0, packets->len);
  caps = gst_pad_get_current_caps (pay->sinkpad);
  config = gst_structure_get_string (gst_caps_get_structure (caps, 0),
      "config");
  fail_unless (config != NULL);
  bytes = g_base64_decode (config, &len);
  gst_buffer_map (g_ptr_array_index (packets, 0), &map, GST_MAP_READ);
  fail_unless (len == map.size && memcmp (bytes, map.data, len) == 0);
  gst_buffer_unmap (g_ptr_array_index (packets, 0), &map);
  g_free (bytes);

  /* Without the in-band header. */
  data_only = g_ptr_array_new_with_free_func ((GDestroyNotify)
      gst_buffer_unref);
  for (i = 0; i < rtp->len; i++) {
    PayHeader ph = { 0 };

    pay_header_parse (g_ptr_array_index (rtp, i), &ph);
    if (ph.type != MW_PACKET_HEADER)
      g_ptr_array_add (data_only, gst_buffer_ref (g_ptr_array_index (rtp,
                  i)));
  }
  depay = depay_harness (caps);
  out = depay_all (depay, data_only, -1);
  fail_unless_equals_int (out->len, packets->len);
  fail_unless (GST_BUFFER_FLAG_IS_SET (g_ptr_array_index (out, 0),
          GST_BUFFER_FLAG_HEADER));

  /* It all decodes. */
  fail_unless (mw_decoder_open (&dec, NULL) == MW_OK);
  for (i = 0; i < out->len; i++) {
    gst_buffer_map (g_ptr_array_index (out, i), &map, GST_MAP_READ);
    fail_unless_equals_int (mw_decoder_send_packet (dec, map.data, map.size),
        MW_OK);
    gst_buffer_unmap (g_ptr_array_index (out, i), &map);
  }
  frames = mw_decoder_frames_complete (dec);
  fail_unless_equals_uint64 (frames, FRAMES);
  mw_decoder_close (&dec);

  gst_caps_unref (caps);
  g_ptr_array_unref (out);
  g_ptr_array_unref (data_only);
  g_ptr_array_unref (rtp);
  gst_harness_teardown (depay);
  gst_harness_teardown (pay);
}

GST_END_TEST;

/* Packets for a header it does not hold: the depayloader keeps them and
 * asks upstream for the header; the payloader answers with the header
 * before its next packet, and the depayloader pushes the header, then what
 * had waited, then the rest. */
GST_START_TEST (test_depay_requests_header)
{
  GstHarness *pay = pay_harness ("config-interval=0");
  GstHarness *depay = depay_harness (NULL);
  GPtrArray *out = g_ptr_array_new_with_free_func ((GDestroyNotify)
      gst_buffer_unref);
  guint i, requests = 0, data_in = 0, headers_in = 0;
  gboolean joined = FALSE;

  for (i = 0; i < packets->len; i++) {
    GstBuffer *b;
    GstEvent *ev;

    gst_harness_push (pay, gst_buffer_ref (g_ptr_array_index (packets, i)));
    while ((b = gst_harness_try_pull (pay))) {
      PayHeader ph = { 0 };

      pay_header_parse (b, &ph);
      /* The first header is lost: a late joiner. */
      if (ph.type == MW_PACKET_HEADER && !joined) {
        gst_buffer_unref (b);
        continue;
      }
      joined = TRUE;
      if (ph.type == MW_PACKET_HEADER) {
        if (ph.frag <= 1)
          headers_in++;
      } else if (ph.frag == 0 || ph.frag == 3)
        data_in++;
      fail_unless_equals_int (gst_harness_push (depay, b), GST_FLOW_OK);
    }
    while ((b = gst_harness_try_pull (depay)))
      g_ptr_array_add (out, b);
    /* Requests go back to the payloader. */
    while ((ev = gst_harness_try_pull_upstream_event (depay))) {
      gboolean all_headers = FALSE;

      if (!gst_video_event_is_force_key_unit (ev)) {
        gst_event_unref (ev);
        continue;
      }
      fail_unless (gst_video_event_parse_upstream_force_key_unit (ev, NULL,
              &all_headers, NULL));
      fail_unless (all_headers);
      requests++;
      fail_unless (gst_harness_push_upstream_event (pay, ev));
    }
    if (i == 1)
      /* Nothing goes out before the header. */
      fail_unless_equals_int (out->len, 0);
  }
  fail_unless_equals_int (requests, 1);
  fail_unless_equals_int (headers_in, 1);
  /* The header, then every packet that came, including those before it. */
  fail_unless_equals_int (out->len, 1 + data_in);
  fail_unless (GST_BUFFER_FLAG_IS_SET (g_ptr_array_index (out, 0),
          GST_BUFFER_FLAG_HEADER));
  for (i = 1; i < out->len; i++) {
    GstBuffer *o = g_ptr_array_index (out, i);
    GstMapInfo map;

    gst_buffer_map (g_ptr_array_index (packets, i), &map, GST_MAP_READ);
    fail_unless (gst_buffer_memcmp (o, 0, map.data, map.size) == 0,
        "packet %u differs", i);
    gst_buffer_unmap (g_ptr_array_index (packets, i), &map);
  }

  g_ptr_array_unref (out);
  gst_harness_teardown (depay);
  gst_harness_teardown (pay);
}

GST_END_TEST;

/* A packet naming another header (a new stream whose header was lost) is
 * not handed to the decoder with the wrong header: it waits, and the
 * header is asked for. */
GST_START_TEST (test_depay_wrong_ident)
{
  GstHarness *pay = pay_harness ("config-interval=0");
  GstHarness *depay;
  GPtrArray *rtp, *out;
  GstBuffer *b;
  GstRTPBuffer r = GST_RTP_BUFFER_INIT;
  guint8 *p;
  GstStructure *stats;
  guint64 requests = 0;

  rtp = pay_packets (pay, 0, 6);
  /* Corrupt the identifier of the last one. */
  b = gst_buffer_copy_deep (g_ptr_array_index (rtp, rtp->len - 1));
  gst_rtp_buffer_map (b, GST_MAP_WRITE, &r);
  p = gst_rtp_buffer_get_payload (&r);
  p[0] ^= 0x5a;
  gst_rtp_buffer_unmap (&r);
  g_ptr_array_index (rtp, rtp->len - 1) = b;

  depay = depay_harness (NULL);
  out = depay_all (depay, rtp, -1);
  fail_unless_equals_int (out->len, 5);
  g_object_get (depay->element, "meshwave-stats", &stats, NULL);
  gst_structure_get_uint64 (stats, "header-requests", &requests);
  gst_structure_free (stats);
  fail_unless_equals_uint64 (requests, 1);

  g_ptr_array_unref (out);
  g_ptr_array_unref (rtp);
  gst_harness_teardown (depay);
  gst_harness_teardown (pay);
}

GST_END_TEST;

/* Loss a jitterbuffer reports (do-lost) becomes a GAP for the decoder,
 * once there is a stream to tell; before the header there is none. */
GST_START_TEST (test_depay_packet_lost_gap)
{
  GstHarness *pay = pay_harness ("config-interval=0");
  GstHarness *depay = depay_harness (NULL);
  GPtrArray *rtp = pay_packets (pay, 0, 6);
  GstEvent *ev;
  guint i, gaps = 0;

  /* Before anything: no GAP. */
  gst_harness_push_event (depay, gst_event_new_custom
      (GST_EVENT_CUSTOM_DOWNSTREAM, gst_structure_new ("GstRTPPacketLost",
              "timestamp", G_TYPE_UINT64, (guint64) 0, "duration",
              G_TYPE_UINT64, (guint64) FRAME_NS, NULL)));
  while ((ev = gst_harness_try_pull_event (depay))) {
    fail_if (GST_EVENT_TYPE (ev) == GST_EVENT_GAP);
    gst_event_unref (ev);
  }
  for (i = 0; i < rtp->len; i++)
    gst_harness_push (depay, gst_buffer_ref (g_ptr_array_index (rtp, i)));
  gst_harness_push_event (depay, gst_event_new_custom
      (GST_EVENT_CUSTOM_DOWNSTREAM, gst_structure_new ("GstRTPPacketLost",
              "timestamp", G_TYPE_UINT64, (guint64) 2 * FRAME_NS, "duration",
              G_TYPE_UINT64, (guint64) FRAME_NS, NULL)));
  while ((ev = gst_harness_try_pull_event (depay))) {
    if (GST_EVENT_TYPE (ev) == GST_EVENT_GAP) {
      GstClockTime ts, dur;

      gst_event_parse_gap (ev, &ts, &dur);
      fail_unless_equals_uint64 (ts, 2 * FRAME_NS);
      fail_unless_equals_uint64 (dur, FRAME_NS);
      gaps++;
    }
    gst_event_unref (ev);
  }
  fail_unless_equals_int (gaps, 1);

  g_ptr_array_unref (rtp);
  gst_harness_teardown (depay);
  gst_harness_teardown (pay);
}

GST_END_TEST;

/* Truncated and garbage payloads are dropped, never crash. */
GST_START_TEST (test_depay_garbage)
{
  GstHarness *depay = depay_harness (NULL);
  GRand *rand = g_rand_new_with_seed (7);
  guint i;

  for (i = 0; i < 2000; i++) {
    guint len = g_rand_int_range (rand, 0, 64);
    GstBuffer *b = gst_rtp_buffer_new_allocate (len, 0, 0);
    GstRTPBuffer r = GST_RTP_BUFFER_INIT;
    guint8 *p;
    guint j;

    gst_rtp_buffer_map (b, GST_MAP_WRITE, &r);
    gst_rtp_buffer_set_payload_type (&r, 96);
    gst_rtp_buffer_set_seq (&r, (guint16) i);
    gst_rtp_buffer_set_timestamp (&r, i * 3600);
    p = gst_rtp_buffer_get_payload (&r);
    for (j = 0; j < len; j++)
      p[j] = (guint8) g_rand_int (rand);
    gst_rtp_buffer_unmap (&r);
    GST_BUFFER_PTS (b) = i * FRAME_NS;
    fail_unless_equals_int (gst_harness_push (depay, b), GST_FLOW_OK);
  }
  fail_unless_equals_int (gst_harness_buffers_received (depay), 0);
  g_rand_free (rand);
  gst_harness_teardown (depay);
}

GST_END_TEST;

/* rtpmeshwavedepay against a hostile sender: fragments of one packet that
 * never ends, and large packets under an identifier whose header never
 * comes. What the element holds stays within max-reassembly-bytes, the
 * drops are counted, the memory is given back, and a valid stream sent
 * afterwards still decodes, every frame. */
#define FRAGMENT 1400
#define HOSTILE_IDENT 0xabcdef

static guint16 seq;

/* One RTP packet of the X-MESHWAVE format, its body FRAGMENT bytes of
 * filler, written by hand as a hostile sender would. */
static GstBuffer *
hostile_rtp (guint32 ident, guint frag, guint type, guint32 offset)
{
  GstBuffer *b = gst_rtp_buffer_new_allocate (8 + FRAGMENT, 0, 0);
  GstRTPBuffer r = GST_RTP_BUFFER_INIT;
  guint8 *p;

  gst_rtp_buffer_map (b, GST_MAP_WRITE, &r);
  gst_rtp_buffer_set_payload_type (&r, 96);
  gst_rtp_buffer_set_seq (&r, seq++);
  gst_rtp_buffer_set_timestamp (&r, 0);
  p = gst_rtp_buffer_get_payload (&r);
  memset (p, 0x5a, 8 + FRAGMENT);
  p[0] = (ident >> 16) & 0xff;
  p[1] = (ident >> 8) & 0xff;
  p[2] = ident & 0xff;
  p[3] = (guint8) ((frag << 6) | (type << 4));
  GST_WRITE_UINT32_BE (p + 4, offset);
  gst_rtp_buffer_unmap (&r);
  GST_BUFFER_PTS (b) = 0;
  return b;
}

static guint64
depay_stat (GstHarness * h, const gchar * name)
{
  GstStructure *s;
  guint64 v = 0;
  gboolean found;

  g_object_get (h->element, "meshwave-stats", &s, NULL);
  found = gst_structure_get_uint64 (s, name, &v);
  gst_structure_free (s);
  fail_unless (found, "no %s in meshwave-stats", name);
  return v;
}

/* Pushes one packet of bytes bytes in fragments (with an END unless
 * open), checking the bound after every fragment. */
static void
push_fragmented (GstHarness * h, guint32 ident, guint type, gsize bytes,
    gboolean open, guint64 bound)
{
  gsize off;

  for (off = 0; off < bytes; off += FRAGMENT) {
    guint frag = off == 0 ? 1 : (off + FRAGMENT >= bytes && !open) ? 3 : 2;
    guint64 held;

    fail_unless_equals_int (gst_harness_push (h, hostile_rtp (ident, frag,
                type, (guint32) off)), GST_FLOW_OK);
    held = depay_stat (h, "held-bytes");
    fail_unless (held <= bound, "holds %" G_GUINT64_FORMAT " bytes after %"
        G_GSIZE_FORMAT " of a hostile packet, over the bound %"
        G_GUINT64_FORMAT, held, off + FRAGMENT, bound);
  }
}

GST_START_TEST (test_hostile_sender_bounded)
{
  GstHarness *depay = depay_harness (NULL);
  GstHarness *pay = gst_harness_new ("rtpmeshwavepay");
  gchar *caps = cloth_caps_string (&cloth);
  mw_decoder_settings ds;
  mw_decoder *dec = NULL;
  gfloat *xyz = g_new (gfloat, 3 * cloth.num_vertices);
  guint bound = 0, i, out = 0, frames = 0;
  guint64 frame;
  GstBuffer *b;

  g_object_get (depay->element, "max-reassembly-bytes", &bound, NULL);
  fail_unless (bound >= (1u << 20) && bound <= (16u << 20),
      "a default bound of %u bytes is not a few MiB", bound);

  /* One packet that never ends, three times the bound long: a sender could
   * go on to 2^28 bytes. */
  push_fragmented (depay, HOSTILE_IDENT, MW_PACKET_NODES, 3 * (gsize) bound,
      TRUE, bound);
  fail_unless (depay_stat (depay, "over-limit") >= 1);
  /* Whole packets of most of the bound each, under an identifier whose
   * header never comes: they wait, and the oldest go to make room. */
  for (i = 0; i < 4; i++)
    push_fragmented (depay, HOSTILE_IDENT, MW_PACKET_NODES,
        bound / 4 * 3, FALSE, bound);
  fail_unless (depay_stat (depay, "held-bytes") > 0);
  fail_unless_equals_int (gst_harness_buffers_received (depay), 0);

  /* A valid stream after it: the packets come out whole, the memory of the
   * attack is given back, and every frame decodes. */
  gst_harness_set_src_caps_str (pay, caps);
  g_object_set (pay->element, "config-interval", 0, NULL);
  mw_decoder_default_settings (&ds);
  fail_unless (mw_decoder_open (&dec, &ds) == MW_OK);
  for (i = 0; i < packets->len; i++) {
    GstBuffer *rtp;

    fail_unless_equals_int (gst_harness_push (pay,
            gst_buffer_ref (g_ptr_array_index (packets, i))), GST_FLOW_OK);
    while ((rtp = gst_harness_try_pull (pay))) {
      /* Sequence numbers go on from the attack's, as from one sender. */
      rtp = gst_buffer_make_writable (rtp);
      {
        GstRTPBuffer r = GST_RTP_BUFFER_INIT;

        gst_rtp_buffer_map (rtp, GST_MAP_WRITE, &r);
        gst_rtp_buffer_set_seq (&r, seq++);
        gst_rtp_buffer_unmap (&r);
      }
      fail_unless_equals_int (gst_harness_push (depay, rtp), GST_FLOW_OK);
    }
    while ((b = gst_harness_try_pull (depay))) {
      GstMapInfo map;

      gst_buffer_map (b, &map, GST_MAP_READ);
      fail_unless (mw_decoder_send_packet (dec, map.data, map.size)
          == MW_OK, "packet %u does not decode", out);
      gst_buffer_unmap (b, &map);
      gst_buffer_unref (b);
      out++;
    }
  }
  fail_unless_equals_int (out, packets->len);
  fail_unless_equals_uint64 (depay_stat (depay, "held-bytes"), 0);
  mw_decoder_end (dec);
  while (mw_decoder_get_frame (dec, MW_FRAME_COMPLETE, xyz, &frame) == MW_OK)
    frames++;
  fail_unless_equals_int (frames, FRAMES);

  mw_decoder_close (&dec);
  g_free (xyz);
  g_free (caps);
  gst_harness_teardown (pay);
  gst_harness_teardown (depay);
}

GST_END_TEST;

/* A smaller bound set as a property holds too, and a packet that fits it
 * still gets through. */
GST_START_TEST (test_bound_property)
{
  GstHarness *depay = depay_harness (NULL);
  const guint bound = 256 << 10;

  g_object_set (depay->element, "max-reassembly-bytes", bound, NULL);
  push_fragmented (depay, HOSTILE_IDENT, MW_PACKET_KEY, 4 * bound, TRUE,
      bound);
  fail_unless (depay_stat (depay, "over-limit") >= 1);
  /* A new packet frees the broken one. */
  push_fragmented (depay, HOSTILE_IDENT, MW_PACKET_KEY, 2 * FRAGMENT, TRUE,
      bound);
  fail_unless (depay_stat (depay, "held-bytes") <= 2 * FRAGMENT);
  gst_harness_teardown (depay);
}

GST_END_TEST;

static Suite *
rtp_payload_suite (void)
{
  Suite *s = suite_create ("rtp-payload");
  TCase *tc = tcase_create ("general");

  tcase_add_checked_fixture (tc, setup, teardown);
  tcase_add_test (tc, test_roundtrip_fragments);
  tcase_add_test (tc, test_lost_fragment);
  tcase_add_test (tc, test_config_interval);
  tcase_add_test (tc, test_force_key_unit);
  tcase_add_test (tc, test_config_in_caps);
  tcase_add_test (tc, test_depay_requests_header);
  tcase_add_test (tc, test_depay_wrong_ident);
  tcase_add_test (tc, test_depay_packet_lost_gap);
  tcase_add_test (tc, test_depay_garbage);
  tcase_add_test (tc, test_hostile_sender_bounded);
  tcase_add_test (tc, test_bound_property);
  suite_add_tcase (s, tc);
  return s;
}

GST_CHECK_MAIN (rtp_payload);
