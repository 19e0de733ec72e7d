/* Helpers of the RTP tests (suite "rtp"): the cloth as the reference the
 * decoded frames are measured against, meshwave packets made with the
 * library, the payload header, a seeded packet dropper, and a bus wait
 * that cannot hang. */
#ifndef RTP_TEST_H
#define RTP_TEST_H

#include <math.h>
#include <string.h>

#include <gst/gst.h>
#include <gst/check/gstcheck.h>
#include <gst/check/gstharness.h>
#include <gst/rtp/gstrtpbuffer.h>

#include "meshwave/meshio.h"
#include "meshwave/meshwave.h"
#include "meshwave/simulate.h"

#define CLOTH_FPS 25
#define FRAME_NS (GST_SECOND / CLOTH_FPS)

/* ---- the reference: the cloth as meshtestsrc pattern=cloth makes it ---- */

typedef struct
{
  guint num_vertices, num_triangles;
  guint num_frames;
  gfloat *xyz;                  /* num_frames * 3 * num_vertices */
  guint32 *triangles;
} Cloth;

static inline void
cloth_make (Cloth * c, guint frames)
{
  mw_sim *sim = NULL;
  guint i;

  fail_unless (mw_sim_open (&sim, MW_PATTERN_CLOTH, 0, CLOTH_FPS) == MW_OK);
  c->num_vertices = mw_sim_num_vertices (sim);
  c->num_triangles = mw_sim_num_triangles (sim);
  c->num_frames = frames;
  c->triangles = g_memdup2 (mw_sim_triangles (sim),
      (gsize) c->num_triangles * 3 * sizeof (guint32));
  c->xyz = g_new (gfloat, (gsize) frames * 3 * c->num_vertices);
  for (i = 0; i < frames; i++)
    mw_sim_next_frame (sim, c->xyz + (gsize) i * 3 * c->num_vertices);
  mw_sim_close (&sim);
}

static inline void
cloth_clear (Cloth * c)
{
  g_free (c->xyz);
  g_free (c->triangles);
  memset (c, 0, sizeof (*c));
}

static inline const gfloat *
cloth_frame (const Cloth * c, guint64 n)
{
  return c->xyz + (gsize) n * 3 * c->num_vertices;
}

/* ---- meshwave packets from the library, as meshwaveenc pushes them ---- */

/* Encodes the cloth (segments of segment frames, packets of about
 * packet_bytes) into buffers with the encoder element's timestamps and
 * flags. */
static inline GPtrArray *
cloth_encode (const Cloth * c, guint segment, guint packet_bytes)
{
  GPtrArray *out = g_ptr_array_new_with_free_func ((GDestroyNotify)
      gst_buffer_unref);
  mw_encoder_settings s;
  mw_encoder *enc = NULL;
  mw_packet pkt;
  guint i;
  int err;

  mw_encoder_default_settings (&s);
  s.segment_frames = segment;
  s.packet_bytes = packet_bytes;
  s.total_frames = c->num_frames;
  fail_unless (mw_encoder_open (&enc, &s, c->num_vertices, c->triangles,
          c->num_triangles) == MW_OK);
  for (i = 0; i <= c->num_frames; i++) {
    if (i < c->num_frames)
      fail_unless (mw_encoder_send_frame (enc, cloth_frame (c, i)) == MW_OK);
    else
      fail_unless (mw_encoder_finish (enc) == MW_OK);
    while ((err = mw_encoder_get_packet (enc, &pkt)) == MW_OK) {
      GstBuffer *b = gst_buffer_new_memdup (pkt.data, pkt.size);

      GST_BUFFER_PTS (b) = pkt.first_frame * FRAME_NS;
      if (pkt.type == MW_PACKET_HEADER)
        GST_BUFFER_FLAG_SET (b, GST_BUFFER_FLAG_HEADER);
      if (!pkt.sync)
        GST_BUFFER_FLAG_SET (b, GST_BUFFER_FLAG_DELTA_UNIT);
      g_ptr_array_add (out, b);
    }
    fail_unless (err == MW_EAGAIN || err == MW_EEOF);
  }
  mw_encoder_close (&enc);
  return out;
}

static inline gchar *
cloth_caps_string (const Cloth * c)
{
  return g_strdup_printf ("model/x-meshwave, vertices=(int)%u, "
      "triangles=(int)%u, framerate=(fraction)%d/1, "
      "stream-format=(string)packet", c->num_vertices, c->num_triangles,
      CLOTH_FPS);
}

static inline int
packet_type (GstBuffer * b)
{
  mw_packet_info info;
  GstMapInfo map;
  int err;

  gst_buffer_map (b, &map, GST_MAP_READ);
  err = mw_packet_probe (map.data, map.size, &info);
  gst_buffer_unmap (b, &map);
  return err == MW_OK ? (int) info.type : -1;
}

/* ---- the payload header (doc/rtp.md §3) ---- */

typedef struct
{
  guint32 ident;
  guint frag;                   /* 0 whole, 1 first, 2 middle, 3 last */
  guint type;                   /* meshwave packet type */
  guint32 offset;
  gboolean marker;
  guint32 timestamp;
  guint16 seq;
  guint payload_len;            /* after the payload header */
} PayHeader;

static inline gboolean
pay_header_parse (GstBuffer * rtpbuf, PayHeader * h)
{
  GstRTPBuffer rtp = GST_RTP_BUFFER_INIT;
  const guint8 *p;
  guint len;

  if (!gst_rtp_buffer_map (rtpbuf, GST_MAP_READ, &rtp))
    return FALSE;
  len = gst_rtp_buffer_get_payload_len (&rtp);
  if (len < 8) {
    gst_rtp_buffer_unmap (&rtp);
    return FALSE;
  }
  p = gst_rtp_buffer_get_payload (&rtp);
  h->ident = ((guint32) p[0] << 16) | ((guint32) p[1] << 8) | p[2];
  h->frag = p[3] >> 6;
  h->type = (p[3] >> 4) & 3;
  h->offset = GST_READ_UINT32_BE (p + 4);
  h->marker = gst_rtp_buffer_get_marker (&rtp);
  h->timestamp = gst_rtp_buffer_get_timestamp (&rtp);
  h->seq = gst_rtp_buffer_get_seq (&rtp);
  h->payload_len = len - 8;
  gst_rtp_buffer_unmap (&rtp);
  return TRUE;
}

/* rtpmeshwavedepay in a harness, fed with caps (a new reference is
 * taken), or without a header in them when NULL. */
static inline GstHarness *
depay_harness (GstCaps * caps)
{
  GstHarness *h = gst_harness_new ("rtpmeshwavedepay");

  if (caps)
    gst_harness_set_src_caps (h, gst_caps_ref (caps));
  else
    gst_harness_set_src_caps_str (h, "application/x-rtp, "
        "media=(string)application, clock-rate=(int)90000, "
        "encoding-name=(string)X-MESHWAVE, payload=(int)96");
  return h;
}

/* ---- a seeded dropper: a probe that loses packets with probability p ---- */

typedef struct
{
  GMutex lock;
  GRand *rand;
  gdouble p;
  gboolean drop_headers_at_start;       /* drop HEADER RTP packets until one
                                         * other packet has passed */
  GstClockTime drop_until;      /* drop everything with PTS before this */
  gboolean seen_data;
  guint passed, dropped, headers_dropped;
  guint dropped_by_type[4];     /* RTP packets lost, by meshwave packet type */
} Dropper;

static inline void
dropper_init (Dropper * d, guint32 seed, gdouble p)
{
  memset (d, 0, sizeof (*d));
  g_mutex_init (&d->lock);
  d->rand = g_rand_new_with_seed (seed);
  d->p = p;
  d->drop_until = GST_CLOCK_TIME_NONE;
}

static inline void
dropper_clear (Dropper * d)
{
  g_rand_free (d->rand);
  g_mutex_clear (&d->lock);
}

static inline GstPadProbeReturn
dropper_probe (GstPad * pad, GstPadProbeInfo * info, gpointer user_data)
{
  Dropper *d = user_data;
  GstBuffer *b = GST_PAD_PROBE_INFO_BUFFER (info);
  PayHeader h;
  gboolean drop = FALSE;

  if (!pay_header_parse (b, &h))
    return GST_PAD_PROBE_OK;
  g_mutex_lock (&d->lock);
  if (d->drop_headers_at_start && !d->seen_data && h.type == 0) {
    drop = TRUE;
    d->headers_dropped++;
  } else if (GST_CLOCK_TIME_IS_VALID (d->drop_until)
      && GST_BUFFER_PTS (b) < d->drop_until) {
    drop = TRUE;
  } else {
    if (h.type != 0)
      d->seen_data = TRUE;
    /* Draw for every packet, so that the pattern does not depend on the
     * options above. */
    drop = g_rand_double (d->rand) < d->p;
  }
  if (drop) {
    d->dropped++;
    d->dropped_by_type[h.type]++;
  } else
    d->passed++;
  g_mutex_unlock (&d->lock);
  return drop ? GST_PAD_PROBE_DROP : GST_PAD_PROBE_OK;
}

/* ---- decoded frames: count, numbers and error against the reference ---- */

typedef struct
{
  GMutex lock;
  const Cloth *ref;
  mw_metrics_acc *acc;
  guint frames;
  guint64 first, last;
  guint64 *seen;                /* how often each frame number came */
  guint out_of_range;
  GstClockTime first_pts;
  gint64 first_wall;            /* monotonic µs of the first frame */
  /* per frame: the RMS error (reference units), for "coarse first" */
  gdouble *frame_rmse;
} FrameCheck;

static inline void
frame_check_init (FrameCheck * f, const Cloth * ref)
{
  memset (f, 0, sizeof (*f));
  g_mutex_init (&f->lock);
  f->ref = ref;
  fail_unless (mw_metrics_acc_open (&f->acc, ref->num_vertices) == MW_OK);
  f->seen = g_new0 (guint64, ref->num_frames);
  f->frame_rmse = g_new0 (gdouble, ref->num_frames);
  f->first = G_MAXUINT64;
  f->first_pts = GST_CLOCK_TIME_NONE;
}

static inline void
frame_check_clear (FrameCheck * f)
{
  mw_metrics_acc_close (&f->acc);
  g_free (f->seen);
  g_free (f->frame_rmse);
  g_mutex_clear (&f->lock);
}

static inline void
frame_check_add (FrameCheck * f, GstBuffer * b)
{
  guint64 n = GST_BUFFER_OFFSET (b);
  GstMapInfo map;

  g_mutex_lock (&f->lock);
  if (f->frames == 0) {
    f->first_pts = GST_BUFFER_PTS (b);
    f->first_wall = g_get_monotonic_time ();
  }
  f->frames++;
  if (n >= f->ref->num_frames
      || gst_buffer_get_size (b) != (gsize) f->ref->num_vertices * 12) {
    f->out_of_range++;
    g_mutex_unlock (&f->lock);
    return;
  }
  f->seen[n]++;
  if (n < f->first)
    f->first = n;
  if (n > f->last || f->frames == 1)
    f->last = n;
  gst_buffer_map (b, &map, GST_MAP_READ);
  {
    const gfloat *r = cloth_frame (f->ref, n), *t = (const gfloat *) map.data;
    gdouble sum = 0;
    guint i;

    mw_metrics_acc_add_frame (f->acc, r, t);
    for (i = 0; i < 3 * f->ref->num_vertices; i++)
      sum += (gdouble) (r[i] - t[i]) * (r[i] - t[i]);
    f->frame_rmse[n] = sqrt (sum / f->ref->num_vertices);
  }
  gst_buffer_unmap (b, &map);
  g_mutex_unlock (&f->lock);
}

static inline GstPadProbeReturn
frame_check_probe (GstPad * pad, GstPadProbeInfo * info, gpointer user_data)
{
  frame_check_add (user_data, GST_PAD_PROBE_INFO_BUFFER (info));
  return GST_PAD_PROBE_OK;
}

/* TRUE when frames first..last each came exactly once. */
static inline gboolean
frame_check_contiguous (FrameCheck * f, guint64 first, guint64 last)
{
  guint64 i;

  for (i = first; i <= last; i++)
    if (f->seen[i] != 1)
      return FALSE;
  return TRUE;
}

/* ---- pipelines ---- */

static inline GstElement *
pipeline_parse (const gchar * desc)
{
  GError *err = NULL;
  GstElement *p = gst_parse_launch (desc, &err);

  fail_unless (p != NULL && err == NULL, "could not parse \"%s\": %s", desc,
      err ? err->message : "?");
  return p;
}

static inline void
attach_probe (GstElement * pipeline, const gchar * element, const gchar * pad,
    GstPadProbeType type, GstPadProbeCallback cb, gpointer data)
{
  GstElement *e = gst_bin_get_by_name (GST_BIN (pipeline), element);
  GstPad *p;

  fail_unless (e != NULL, "no element %s", element);
  p = gst_element_get_static_pad (e, pad);
  fail_unless (p != NULL, "no pad %s.%s", element, pad);
  gst_pad_add_probe (p, type, cb, data, NULL);
  gst_object_unref (p);
  gst_object_unref (e);
}

/* Pops messages until EOS, ERROR or the timeout: TRUE on EOS. An error
 * fails the test with its text. */
static inline gboolean
wait_eos (GstElement * pipeline, GstClockTime timeout)
{
  GstBus *bus = gst_element_get_bus (pipeline);
  GstMessage *msg = gst_bus_timed_pop_filtered (bus, timeout,
      GST_MESSAGE_EOS | GST_MESSAGE_ERROR);
  gboolean eos = FALSE;

  if (msg && GST_MESSAGE_TYPE (msg) == GST_MESSAGE_ERROR) {
    GError *e = NULL;
    gchar *dbg = NULL;

    gst_message_parse_error (msg, &e, &dbg);
    fail ("error from %s: %s (%s)", GST_OBJECT_NAME (GST_MESSAGE_SRC (msg)),
        e->message, dbg ? dbg : "");
  }
  eos = msg != NULL;
  if (msg)
    gst_message_unref (msg);
  gst_object_unref (bus);
  return eos;
}

/* Fails the test on an ERROR message, else returns after timeout. */
static inline void
run_for (GstElement * pipeline, GstClockTime timeout)
{
  GstBus *bus = gst_element_get_bus (pipeline);
  GstMessage *msg = gst_bus_timed_pop_filtered (bus, timeout,
      GST_MESSAGE_ERROR);

  if (msg) {
    GError *e = NULL;
    gchar *dbg = NULL;

    gst_message_parse_error (msg, &e, &dbg);
    fail ("error from %s: %s (%s)", GST_OBJECT_NAME (GST_MESSAGE_SRC (msg)),
        e->message, dbg ? dbg : "");
  }
  gst_object_unref (bus);
}

static inline void
pipeline_stop (GstElement * pipeline)
{
  fail_unless (gst_element_set_state (pipeline, GST_STATE_NULL) ==
      GST_STATE_CHANGE_SUCCESS);
  gst_object_unref (pipeline);
}

static inline guint64
stats_get (GstElement * pipeline, const gchar * element, const gchar * field)
{
  GstElement *e = gst_bin_get_by_name (GST_BIN (pipeline), element);
  GstStructure *s = NULL;
  guint64 v = 0;

  fail_unless (e != NULL);
  g_object_get (e, "meshwave-stats", &s, NULL);
  fail_unless (gst_structure_get_uint64 (s, field, &v), "no %s", field);
  gst_structure_free (s);
  gst_object_unref (e);
  return v;
}

/* The port a udpsrc bound (port=0 asks the system for a free one). */
static inline gint
bound_port (GstElement * pipeline, const gchar * udpsrc)
{
  GstElement *e = gst_bin_get_by_name (GST_BIN (pipeline), udpsrc);
  gint port = 0;

  fail_unless (e != NULL, "no %s", udpsrc);
  g_object_get (e, "port", &port, NULL);
  gst_object_unref (e);
  fail_unless (port > 0, "%s did not bind", udpsrc);
  return port;
}

#endif
