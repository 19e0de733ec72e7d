/* rtpmeshwavedepay against a hostile sender: fragments of one packet that
 * never ends, and large packets under an identifier whose header never
 * comes. What the element holds stays within max-reassembly-bytes, the
 * drops are counted, the memory is given back, and a valid stream sent
 * afterwards still decodes, every frame. */
#include "rtp_test.h"

#define FRAMES 50
#define SEGMENT 25
#define FRAGMENT 1400
#define HOSTILE_IDENT 0xabcdef

static Cloth cloth;
static GPtrArray *packets;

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
rtp_reassembly_suite (void)
{
  Suite *s = suite_create ("rtp-reassembly");
  TCase *tc = tcase_create ("general");

  tcase_add_checked_fixture (tc, setup, teardown);
  tcase_add_test (tc, test_hostile_sender_bounded);
  tcase_add_test (tc, test_bound_property);
  suite_add_tcase (s, tc);
  return s;
}

GST_CHECK_MAIN (rtp_reassembly);
