/* Loss through the whole chain, in one process so that it is exact and
 * repeatable:
 *
 *   meshtestsrc ! meshwaveenc ! rtpmeshwavepay ! [drop] ! rtpmeshwavedepay
 *       ! meshwavedec ! fakesink
 *
 * where [drop] loses RTP packets at random (a seeded GRand) or the stream
 * header at the start (a receiver that joins late). Every frame must come
 * out, and the error against the source (the library's metrics) must stay
 * within the bounds doc/rtp.md gives for each loss rate. The figures are
 * printed, for doc/rtp.md. */
#include <glib/gstdio.h>

#include "rtp_test.h"

#define FRAMES 200
#define SEGMENT 25
#define SEEDS 10

static Cloth cloth;

static void
setup (void)
{
  cloth_make (&cloth, FRAMES);
}

static void
teardown (void)
{
  cloth_clear (&cloth);
}

typedef struct
{
  gdouble loss;
  guint32 seed;
  gboolean drop_headers_at_start;
  GstClockTime drop_until;
  gboolean request_header;
  gint config_interval;
  const gchar *strategy;
} Run;

typedef struct
{
  guint frames;
  guint64 first, last;
  gboolean contiguous;
  mw_metrics m;
  guint rtp_dropped, rtp_passed;
  guint lost_by_type[4];
  guint64 requests, incomplete, repeats;
  guint64 concealed_nodes;      /* meshwavedec's property */
  guint64 last_message_nodes;   /* in its last "meshwave-concealed" */
} Result;

static GstBusSyncReply
concealed_message (GstBus * bus, GstMessage * msg, gpointer user_data)
{
  const GstStructure *s = gst_message_get_structure (msg);

  if (GST_MESSAGE_TYPE (msg) == GST_MESSAGE_ELEMENT
      && gst_structure_has_name (s, "meshwave-concealed"))
    gst_structure_get_uint64 (s, "nodes", user_data);
  return GST_BUS_PASS;
}

static void
run_chain (const Run * r, Result * res)
{
  gchar *desc;
  GstElement *p;
  Dropper d;
  FrameCheck fc;

  desc = g_strdup_printf ("meshtestsrc pattern=cloth num-buffers=%d ! "
      "meshwaveenc segment=%d packet-size=1000 ! "
      "rtpmeshwavepay name=pay config-interval=%d ! identity name=net ! "
      "rtpmeshwavedepay name=depay request-header=%s request-interval=0 ! "
      "meshwavedec name=dec strategy=%s ! fakesink name=sink sync=false", FRAMES,
      SEGMENT, r->config_interval, r->request_header ? "true" : "false",
      r->strategy ? r->strategy : "wait");
  p = pipeline_parse (desc);
  g_free (desc);

  dropper_init (&d, r->seed, r->loss);
  d.drop_headers_at_start = r->drop_headers_at_start;
  d.drop_until = r->drop_until;
  frame_check_init (&fc, &cloth);
  attach_probe (p, "net", "src", GST_PAD_PROBE_TYPE_BUFFER, dropper_probe,
      &d);
  attach_probe (p, "sink", "sink", GST_PAD_PROBE_TYPE_BUFFER,
      frame_check_probe, &fc);

  memset (res, 0, sizeof (*res));
  {
    GstBus *bus = gst_element_get_bus (p);

    gst_bus_set_sync_handler (bus, concealed_message,
        &res->last_message_nodes, NULL);
    gst_object_unref (bus);
  }
  fail_unless (gst_element_set_state (p, GST_STATE_PLAYING) !=
      GST_STATE_CHANGE_FAILURE);
  fail_unless (wait_eos (p, 120 * GST_SECOND), "no EOS within 120 s");
  {
    GstElement *dec = gst_bin_get_by_name (GST_BIN (p), "dec");

    g_object_get (dec, "concealed-nodes", &res->concealed_nodes, NULL);
    gst_object_unref (dec);
  }
  res->requests = stats_get (p, "depay", "header-requests");
  res->incomplete = stats_get (p, "depay", "incomplete");
  res->repeats = stats_get (p, "pay", "header-repeats");
  pipeline_stop (p);

  res->frames = fc.frames;
  res->first = fc.first;
  res->last = fc.last;
  res->contiguous = fc.frames > 0 && fc.out_of_range == 0
      && frame_check_contiguous (&fc, fc.first, fc.last);
  mw_metrics_acc_result (fc.acc, &res->m);
  res->rtp_dropped = d.dropped;
  res->rtp_passed = d.passed;
  memcpy (res->lost_by_type, d.dropped_by_type, sizeof (res->lost_by_type));
  frame_check_clear (&fc);
  dropper_clear (&d);
}

/* The bounds on RMSE / diagonal and max / diagonal for each loss rate: the
 * worst of the measured seeds with headroom (doc/rtp.md, "Loss"). */
static const struct
{
  gdouble loss;
  gdouble rmse_bound, max_bound;
} bounds[] = {
  {0.00, 2e-4, 2e-3},
  {0.01, 2e-3, 8e-2},
  {0.05, 3e-2, 0.3},
  {0.20, 8e-2, 0.5},
};

GST_START_TEST (test_loss_rates)
{
  gdouble worst_rmse[G_N_ELEMENTS (bounds)] = { 0 };
  gdouble worst_max[G_N_ELEMENTS (bounds)] = { 0 };
  guint b, s, bad_frames = 0;

  g_print ("\n%-6s %-5s %-7s %-9s %-9s %-9s %-8s %-11s %-8s %-8s\n",
      "loss", "seed", "frames", "rmse/d", "max/d", "kg%", "rtp-lost",
      "H/K/N/E", "incompl", "hdr-req");
  for (b = 0; b < G_N_ELEMENTS (bounds); b++) {
    gdouble sum_rmse = 0, sum_max = 0;
    guint seeds = bounds[b].loss > 0 ? SEEDS : 1;

    for (s = 0; s < seeds; s++) {
      Run r = { bounds[b].loss, 1000 + s, FALSE, GST_CLOCK_TIME_NONE, TRUE,
        1, NULL
      };
      Result res;

      run_chain (&r, &res);
      {
        gchar *types = g_strdup_printf ("%u/%u/%u/%u", res.lost_by_type[0],
            res.lost_by_type[1], res.lost_by_type[2], res.lost_by_type[3]);

        g_print ("%-6.2f %-5u %-7u %-9.2e %-9.2e %-9.4f %-8u %-11s %-8"
            G_GUINT64_FORMAT " %-8" G_GUINT64_FORMAT "\n", r.loss, r.seed,
            res.frames, res.m.rmse_diag, res.m.max_diag, res.m.kg,
            res.rtp_dropped, types, res.incomplete, res.requests);
        g_free (types);
      }
      /* Every frame, each once, in order. */
      if (res.frames != FRAMES || !res.contiguous || res.first != 0
          || res.last != FRAMES - 1)
        bad_frames++;
      worst_rmse[b] = MAX (worst_rmse[b], res.m.rmse_diag);
      worst_max[b] = MAX (worst_max[b], res.m.max_diag);
      sum_rmse += res.m.rmse_diag;
      sum_max += res.m.max_diag;
    }
    g_print ("loss %.2f over %u seeds: rmse/diag mean %.2e worst %.2e, "
        "max/diag mean %.2e worst %.2e\n", bounds[b].loss, seeds,
        sum_rmse / seeds, worst_rmse[b], sum_max / seeds, worst_max[b]);
  }
  fail_unless_equals_int (bad_frames, 0);
  for (b = 0; b < G_N_ELEMENTS (bounds); b++) {
    fail_unless (worst_rmse[b] < bounds[b].rmse_bound,
        "loss %.2f: rmse/diag %g over %g", bounds[b].loss, worst_rmse[b],
        bounds[b].rmse_bound);
    fail_unless (worst_max[b] < bounds[b].max_bound,
        "loss %.2f: max/diag %g over %g", bounds[b].loss, worst_max[b],
        bounds[b].max_bound);
  }
}

GST_END_TEST;

/* The same stream through play mode: non-live, so it behaves like wait and
 * pushes everything at the end. */
GST_START_TEST (test_loss_play)
{
  Run r = { 0.05, 1000, FALSE, GST_CLOCK_TIME_NONE, TRUE, 1, "play" };
  Result res;

  run_chain (&r, &res);
  fail_unless_equals_int (res.frames, FRAMES);
  fail_unless (res.contiguous);
  fail_unless (res.m.rmse_diag < 3e-2);
  /* This seed loses scaling nodes: meshwavedec says so. */
  fail_unless (res.concealed_nodes > 0);
  fail_unless_equals_uint64 (res.concealed_nodes, res.last_message_nodes);
}

GST_END_TEST;

/* The header lost at the start, nobody asks for it: the packets of the
 * first segment wait in the depayloader for the next header the payloader
 * repeats (before the KEY of segment 1, 1 s later), and then every frame
 * decodes, whole. */
GST_START_TEST (test_header_lost_no_request)
{
  Run r = { 0, 1, TRUE, GST_CLOCK_TIME_NONE, FALSE, 1, NULL };
  Result res;

  run_chain (&r, &res);
  g_print ("header lost, no request: frames %u (%" G_GUINT64_FORMAT "..%"
      G_GUINT64_FORMAT "), rmse/diag %.2e\n", res.frames, res.first, res.last,
      res.m.rmse_diag);
  fail_unless_equals_int (res.requests, 0);
  fail_unless_equals_int (res.frames, FRAMES);
  fail_unless (res.contiguous && res.first == 0);
  fail_unless (res.m.rmse_diag < 2e-4);
}

GST_END_TEST;

/* Without config-interval and without requests, a receiver that lost the
 * header gets nothing: the case the repeats and requests are for. */
GST_START_TEST (test_header_lost_for_good)
{
  Run r = { 0, 1, TRUE, GST_CLOCK_TIME_NONE, FALSE, 0, NULL };
  gchar *desc;
  GstElement *p;
  Dropper d;
  GstBus *bus;
  GstMessage *msg;

  desc = g_strdup_printf ("meshtestsrc pattern=cloth num-buffers=%d ! "
      "meshwaveenc segment=%d packet-size=1000 ! "
      "rtpmeshwavepay config-interval=0 ! identity name=net ! "
      "rtpmeshwavedepay request-header=false ! meshwavedec ! fakesink",
      FRAMES, SEGMENT);
  p = pipeline_parse (desc);
  g_free (desc);
  dropper_init (&d, r.seed, 0);
  d.drop_headers_at_start = TRUE;
  attach_probe (p, "net", "src", GST_PAD_PROBE_TYPE_BUFFER, dropper_probe,
      &d);
  gst_element_set_state (p, GST_STATE_PLAYING);
  bus = gst_element_get_bus (p);
  msg = gst_bus_timed_pop_filtered (bus, 60 * GST_SECOND,
      GST_MESSAGE_EOS | GST_MESSAGE_ERROR);
  /* meshwavedec: no header before the end of the stream */
  fail_unless (msg && GST_MESSAGE_TYPE (msg) == GST_MESSAGE_ERROR);
  gst_message_unref (msg);
  gst_object_unref (bus);
  pipeline_stop (p);
  dropper_clear (&d);
}

GST_END_TEST;

/* The header lost at the start, the depayloader asks for it (upstream
 * force-key-unit): the payloader sends it before the next packet, the one
 * packet that came before it waited, and every frame decodes, whole. */
GST_START_TEST (test_header_lost_request)
{
  Run r = { 0, 1, TRUE, GST_CLOCK_TIME_NONE, TRUE, 0, NULL };
  Result res;

  run_chain (&r, &res);
  g_print ("header lost, requested: frames %u (%" G_GUINT64_FORMAT "..%"
      G_GUINT64_FORMAT "), rmse/diag %.2e, %" G_GUINT64_FORMAT " requests, %"
      G_GUINT64_FORMAT " repeats\n", res.frames, res.first, res.last,
      res.m.rmse_diag, res.requests, res.repeats);
  fail_unless (res.requests >= 1);
  fail_unless (res.repeats >= 1);
  fail_unless_equals_int (res.frames, FRAMES);
  fail_unless (res.contiguous && res.first == 0);
  fail_unless (res.m.rmse_diag < 2e-4);
}

GST_END_TEST;

/* A receiver that joins 2.5 s in: it starts at the next sync point (the
 * KEY of segment 3, at 3 s), with the header repeated in-band (no request)
 * or sent on request. */
GST_START_TEST (test_late_joiner)
{
  gint req;

  for (req = 0; req < 2; req++) {
    Run r = { 0, 1, FALSE, 2500 * GST_MSECOND, req, 1, NULL };
    Result res;

    run_chain (&r, &res);
    g_print ("late joiner (request %d): frames %u (%" G_GUINT64_FORMAT "..%"
        G_GUINT64_FORMAT "), rmse/diag %.2e\n", req, res.frames, res.first,
        res.last, res.m.rmse_diag);
    fail_unless_equals_uint64 (res.first, 3 * SEGMENT);
    fail_unless_equals_uint64 (res.last, FRAMES - 1);
    fail_unless (res.contiguous);
    fail_unless (res.m.rmse_diag < 2e-4);
  }
}

GST_END_TEST;

/* ---- moving sequences: cow, crane, and cow walking across the scene ----
 *
 * The cloth lies still after its first second; these move throughout. The
 * sender runs once per sequence (meshcacheparse ! meshwaveenc !
 * rtpmeshwavepay, the settings doc/rtp.md recommends for lossy links) and
 * its RTP packets are kept; each run replays them through a loss pattern
 * into rtpmeshwavedepay ! meshwavedec, one way, without feedback: the
 * same packets every run, so that the figures are exact and repeatable. */

typedef struct
{
  const gchar *name;
  Cloth ref;                    /* the source frames */
  GPtrArray *rtp;               /* the RTP packets on the link, in order */
  guint64 rtp_bytes;            /* with IP/UDP (28) and RTP headers */
  gchar *config;                /* the header, base64, as the SDP gives it */
  gdouble diag;
} Moving;

/* The sender settings the runs use (doc/rtp.md §9.2). */
#define MOVING_SEGMENT 25
#define MOVING_PACKET 1000
#define MOVING_MTU 1400

/* How far the walking cow travels over its frames, in body lengths. */
#define WALK_LENGTHS 6.0

static GstPadProbeReturn
keep_rtp_probe (GstPad * pad, GstPadProbeInfo * info, gpointer user_data)
{
  Moving *m = user_data;
  GstBufferList *list = NULL;
  guint i, n = 1;

  /* The payloader pushes lists of a packet's fragments. */
  if (info->type & GST_PAD_PROBE_TYPE_BUFFER_LIST) {
    list = GST_PAD_PROBE_INFO_BUFFER_LIST (info);
    n = gst_buffer_list_length (list);
  }
  for (i = 0; i < n; i++) {
    GstBuffer *b = list ? gst_buffer_list_get (list, i)
        : GST_PAD_PROBE_INFO_BUFFER (info);

    g_ptr_array_add (m->rtp, gst_buffer_ref (b));
    m->rtp_bytes += gst_buffer_get_size (b) + 28;
  }
  return GST_PAD_PROBE_OK;
}

/* Loads sequence name from MESHWAVE_DATA (FALSE if it is not there); with
 * walk, translates it along x by WALK_LENGTHS of its own length over its
 * frames, written as a .pc2 in a temporary directory. Then sends it. */
static gboolean
moving_load (Moving * m, const gchar * name, const gchar * label,
    gboolean walk)
{
  const gchar *dir = g_getenv ("MESHWAVE_DATA");
  gchar *pc2, *obj, *tmp = NULL, *desc;
  mw_anim a = { 0 };
  mw_io_error ioerr;
  GstElement *p;
  GstPad *pad;
  GstCaps *caps;
  guint f, v;

  memset (m, 0, sizeof (*m));
  m->name = label;
  if (dir == NULL)
    return FALSE;
  pc2 = g_strdup_printf ("%s/%s.pc2", dir, name);
  obj = g_strdup_printf ("%s/%s.obj", dir, name);
  if (!g_file_test (pc2, G_FILE_TEST_EXISTS)
      || !g_file_test (obj, G_FILE_TEST_EXISTS)) {
    g_free (pc2);
    g_free (obj);
    return FALSE;
  }
  fail_unless (mw_anim_read (&a, pc2, obj, NULL, &ioerr) == MW_OK, "%s",
      ioerr.message);
  if (walk) {
    gfloat lo = G_MAXFLOAT, hi = -G_MAXFLOAT, len;

    for (v = 0; v < a.num_vertices; v++) {
      lo = MIN (lo, a.positions[3 * v]);
      hi = MAX (hi, a.positions[3 * v]);
    }
    len = hi - lo;
    for (f = 0; f < a.num_frames; f++)
      for (v = 0; v < a.num_vertices; v++)
        a.positions[((gsize) f * a.num_vertices + v) * 3] +=
            (gfloat) (WALK_LENGTHS * len * f / (a.num_frames - 1));
    tmp = g_dir_make_tmp ("meshwave-loss-XXXXXX", NULL);
    fail_unless (tmp != NULL);
    g_free (pc2);
    g_free (obj);
    pc2 = g_build_filename (tmp, "walk.pc2", NULL);
    obj = g_build_filename (tmp, "walk.obj", NULL);
    fail_unless (mw_anim_write (&a, pc2, 1, &ioerr) == MW_OK, "%s",
        ioerr.message);
  }
  m->ref.num_vertices = a.num_vertices;
  m->ref.num_triangles = a.num_triangles;
  m->ref.num_frames = a.num_frames;
  m->ref.xyz = g_memdup2 (a.positions,
      (gsize) a.num_frames * a.num_vertices * 3 * sizeof (gfloat));
  m->ref.triangles = g_memdup2 (a.triangles,
      (gsize) a.num_triangles * 3 * sizeof (guint32));
  mw_anim_free (&a);

  m->rtp = g_ptr_array_new_with_free_func ((GDestroyNotify) gst_buffer_unref);
  desc = g_strdup_printf ("filesrc location=\"%s\" ! meshcacheparse "
      "topology-location=\"%s\" ! meshwaveenc segment=%d packet-size=%d ! "
      "rtpmeshwavepay mtu=%d config-interval=1 config-in-caps=true ! "
      "fakesink name=sink", pc2, obj, MOVING_SEGMENT, MOVING_PACKET,
      MOVING_MTU);
  p = pipeline_parse (desc);
  g_free (desc);
  attach_probe (p, "sink", "sink", GST_PAD_PROBE_TYPE_BUFFER |
      GST_PAD_PROBE_TYPE_BUFFER_LIST, keep_rtp_probe, m);
  fail_unless (gst_element_set_state (p, GST_STATE_PLAYING) !=
      GST_STATE_CHANGE_FAILURE);
  fail_unless (wait_eos (p, 120 * GST_SECOND), "no EOS within 120 s");
  {
    GstElement *sink = gst_bin_get_by_name (GST_BIN (p), "sink");

    pad = gst_element_get_static_pad (sink, "sink");
    caps = gst_pad_get_current_caps (pad);
    fail_unless (caps != NULL);
    m->config = g_strdup (gst_structure_get_string (gst_caps_get_structure
            (caps, 0), "config"));
    fail_unless (m->config != NULL, "no config in %" GST_PTR_FORMAT, caps);
    gst_caps_unref (caps);
    gst_object_unref (pad);
    gst_object_unref (sink);
  }
  pipeline_stop (p);
  if (tmp) {
    g_unlink (pc2);
    g_unlink (obj);
    g_rmdir (tmp);
    g_free (tmp);
  }
  g_free (pc2);
  g_free (obj);
  {
    gfloat lo[3] = { G_MAXFLOAT, G_MAXFLOAT, G_MAXFLOAT };
    gfloat hi[3] = { -G_MAXFLOAT, -G_MAXFLOAT, -G_MAXFLOAT };
    gsize i, n = (gsize) m->ref.num_frames * m->ref.num_vertices;

    for (i = 0; i < n; i++)
      for (v = 0; v < 3; v++) {
        lo[v] = MIN (lo[v], m->ref.xyz[3 * i + v]);
        hi[v] = MAX (hi[v], m->ref.xyz[3 * i + v]);
      }
    m->diag = sqrt ((hi[0] - lo[0]) * (hi[0] - lo[0]) + (hi[1] - lo[1])
        * (hi[1] - lo[1]) + (hi[2] - lo[2]) * (hi[2] - lo[2]));
  }
  return TRUE;
}

static void
moving_clear (Moving * m)
{
  if (m->rtp)
    g_ptr_array_unref (m->rtp);
  g_free (m->config);
  cloth_clear (&m->ref);
}

typedef enum
{
  LOSS_RANDOM,
  LOSS_BURST
} LossModel;

/* Mean length of a burst, in packets (Gilbert's two-state model: every
 * packet of the bad state is lost, none of the good one). */
#define BURST_MEAN 4.0

/* Which of n packets are lost: independently with probability rate, or in
 * bursts whose long-run share is rate. */
static gboolean *
loss_pattern (guint n, gdouble rate, LossModel model, guint32 seed)
{
  gboolean *lost = g_new0 (gboolean, n);
  GRand *rnd = g_rand_new_with_seed (seed);
  gdouble leave_bad = 1.0 / BURST_MEAN;
  gdouble enter_bad = rate < 1 ? rate * leave_bad / (1 - rate) : 1;
  gboolean bad = FALSE;
  guint i;

  for (i = 0; i < n; i++) {
    gdouble u = g_rand_double (rnd);

    if (model == LOSS_RANDOM)
      lost[i] = u < rate;
    else {
      bad = bad ? u >= leave_bad : u < enter_bad;
      lost[i] = bad;
    }
  }
  g_rand_free (rnd);
  return lost;
}

typedef struct
{
  guint frames;                 /* frames out */
  guint64 first;                /* the first frame out */
  gboolean every_frame;         /* each frame of the source, once, in order */
  guint frozen;                 /* frames that stood still while the source
                                 * moved */
  guint lost;                   /* RTP packets lost */
  mw_metrics m;
  guint64 concealed_keys, concealed_nodes;
} MovingResult;

static gdouble
frame_motion (const gfloat * a, const gfloat * b, guint nv)
{
  gdouble sum = 0;
  guint i;

  for (i = 0; i < 3 * nv; i++)
    sum += (gdouble) (a[i] - b[i]) * (a[i] - b[i]);
  return sqrt (sum / nv);
}

/* A frame is frozen when the source moved by more than 1e-4 of the
 * diagonal since the frame before and the output by less than a tenth of
 * that: a held frame moves by exactly nothing. */
#define FREEZE_MOTION 1e-4
#define FREEZE_SHARE 0.1

/* Replays m's packets without those lost (skip_until: also every packet
 * before that index, a receiver that joins late; with_config: the header
 * from the caps) into depayloader and decoder, and measures what comes
 * out against the source from frame first on. */
static void
moving_run (const Moving * m, const gboolean * lost, guint skip_until,
    gboolean with_config, guint64 first, MovingResult * res)
{
  GstHarness *h = gst_harness_new_parse ("rtpmeshwavedepay "
      "request-header=false ! meshwavedec name=dec");
  GstCaps *caps;
  FrameCheck fc;
  GstBuffer *b;
  gfloat *prev = g_new0 (gfloat, 3 * m->ref.num_vertices);
  guint64 prev_n = G_MAXUINT64;
  guint i;

  memset (res, 0, sizeof (*res));
  caps = gst_caps_new_simple ("application/x-rtp", "media", G_TYPE_STRING,
      "application", "clock-rate", G_TYPE_INT, 90000, "encoding-name",
      G_TYPE_STRING, "X-MESHWAVE", "payload", G_TYPE_INT, 96, NULL);
  if (with_config)
    gst_caps_set_simple (caps, "config", G_TYPE_STRING, m->config, NULL);
  gst_harness_set_src_caps (h, caps);
  frame_check_init (&fc, &m->ref);
  for (i = 0; i < m->rtp->len; i++) {
    if (i < skip_until || (lost && lost[i])) {
      res->lost++;
      continue;
    }
    fail_unless_equals_int (gst_harness_push (h,
            gst_buffer_ref (g_ptr_array_index (m->rtp, i))), GST_FLOW_OK);
    while ((b = gst_harness_try_pull (h))) {
      GstMapInfo map;
      guint64 n = GST_BUFFER_OFFSET (b);

      frame_check_add (&fc, b);
      gst_buffer_map (b, &map, GST_MAP_READ);
      if (n > 0 && n < m->ref.num_frames && prev_n + 1 == n) {
        gdouble src = frame_motion (cloth_frame (&m->ref, n),
            cloth_frame (&m->ref, n - 1), m->ref.num_vertices);
        gdouble out = frame_motion ((const gfloat *) map.data, prev,
            m->ref.num_vertices);

        if (src > FREEZE_MOTION * m->diag && out < FREEZE_SHARE * src)
          res->frozen++;
      }
      if (map.size == (gsize) m->ref.num_vertices * 12)
        memcpy (prev, map.data, map.size);
      prev_n = n;
      gst_buffer_unmap (b, &map);
      gst_buffer_unref (b);
    }
  }
  fail_unless (gst_harness_push_event (h, gst_event_new_eos ()));
  while ((b = gst_harness_try_pull (h))) {
    frame_check_add (&fc, b);
    gst_buffer_unref (b);
  }
  {
    GstElement *dec = gst_harness_find_element (h, "meshwavedec");

    g_object_get (dec, "concealed-keys", &res->concealed_keys,
        "concealed-nodes", &res->concealed_nodes, NULL);
    gst_object_unref (dec);
  }
  res->frames = fc.frames;
  res->first = fc.first;
  if (first == G_MAXUINT64)     /* from wherever it started */
    first = fc.first;
  res->every_frame = fc.frames == m->ref.num_frames - first
      && fc.out_of_range == 0 && fc.first == first
      && frame_check_contiguous (&fc, first, m->ref.num_frames - 1);
  mw_metrics_acc_result (fc.acc, &res->m);
  frame_check_clear (&fc);
  g_free (prev);
  gst_harness_teardown (h);
}

static const gdouble moving_rates[] = { 0, 0.01, 0.05, 0.20 };

typedef struct
{
  gdouble kg_mean, kg_worst;
  guint missing_runs, frozen;
  guint64 keys, nodes;          /* concealed, over the seeds */
} MovingRow;

/* Runs SEEDS seeds (one at no loss) of one sequence, loss model and rate. */
static void
moving_row (const Moving * m, LossModel model, gdouble rate, MovingRow * row)
{
  guint s, seeds = rate > 0 ? SEEDS : 1;
  guint lost = 0;

  memset (row, 0, sizeof (*row));
  for (s = 0; s < seeds; s++) {
    gboolean *pat = loss_pattern (m->rtp->len, rate, model, 2000 + s);
    MovingResult res;

    moving_run (m, pat, 0, TRUE, 0, &res);
    g_free (pat);
    row->kg_mean += res.m.kg / seeds;
    row->kg_worst = MAX (row->kg_worst, res.m.kg);
    row->missing_runs += !res.every_frame;
    row->frozen += res.frozen;
    row->keys += res.concealed_keys;
    row->nodes += res.concealed_nodes;
    lost += res.lost;
  }
  g_print ("%-6s %-6s %-5.0f %-9.1f %-9.3f %-9.3f %-8u %-8u %-6"
      G_GUINT64_FORMAT " %-6" G_GUINT64_FORMAT "\n", m->name,
      model == LOSS_RANDOM ? "random" : "burst", rate * 100,
      100.0 * lost / ((gdouble) seeds * m->rtp->len), row->kg_mean,
      row->kg_worst, row->missing_runs, row->frozen, row->keys, row->nodes);
}


GST_START_TEST (test_loss_moving)
{
  static const struct
  {
    const gchar *file, *label;
    gboolean walk;
  } seqs[] = {
    {"cow", "cow", FALSE},
    {"crane", "crane", FALSE},
    {"cow", "walk", TRUE},
  };
  guint q, r, missing = 0, frozen = 0;
  gint model;

  g_print ("\n%-6s %-6s %-5s %-9s %-9s %-9s %-8s %-8s %-6s %-6s\n", "seq",
      "loss", "rate%", "lost%", "kg-mean", "kg-worst", "missing", "frozen",
      "keys", "nodes");
  for (q = 0; q < G_N_ELEMENTS (seqs); q++) {
    Moving m;

    if (!moving_load (&m, seqs[q].file, seqs[q].label, seqs[q].walk)) {
      g_print ("%s: not in MESHWAVE_DATA, skipped\n", seqs[q].file);
      continue;
    }
    g_print ("%s: %u vertices, %u frames, %u RTP packets, %.1f kB on the "
        "link\n", m.name, m.ref.num_vertices, m.ref.num_frames, m.rtp->len,
        m.rtp_bytes / 1e3);
    for (model = LOSS_RANDOM; model <= LOSS_BURST; model++)
      for (r = 0; r < G_N_ELEMENTS (moving_rates); r++) {
        MovingRow row;

        if (model == LOSS_BURST && moving_rates[r] == 0)
          continue;
        moving_row (&m, model, moving_rates[r], &row);
        if (moving_rates[r] == 0) {
          /* Without loss: every frame, as exact as the codec makes it. */
          fail_unless_equals_int (row.missing_runs, 0);
          fail_unless_equals_int (row.frozen, 0);
          fail_unless (row.kg_worst < 0.5, "%s: KG %g without loss", m.name,
              row.kg_worst);
        }
        missing += row.missing_runs;
        frozen += row.frozen;
      }
    moving_clear (&m);
  }
  g_print ("runs with frames missing %u, frozen frames %u\n", missing,
      frozen);
  /* Met: every frame of the source at every rate up to 20 %, random or in
   * bursts, in every run, with the header from the caps (the SDP). Not met
   * yet, printed above: KG within 1%, 3% and 10% at 1, 5 and 20% loss, and a few
   * frames of a burst still move less than a tenth of the source. */
  fail_unless_equals_int (missing, 0);
}

GST_END_TEST;

/* Protection measured: the KEY packets sent twice (a KEY is then lost only
 * when both copies are), against the stream as it is, at 1 and 5 %
 * random loss. Prints the overhead (the KEYs' share of the bytes) and KG;
 * asserts that the second copy saves KEYs. */
GST_START_TEST (test_loss_protection)
{
  static const gchar *labels[] = { "cow", "walk" };
  static const gdouble rates[] = { 0.01, 0.05 };
  guint q, r, s, i;

  g_print ("\n%-6s %-5s %-12s %-9s %-9s %-9s %-6s\n", "seq", "rate%",
      "protection", "overhead%", "kg-mean", "kg-worst", "keys");
  for (q = 0; q < G_N_ELEMENTS (labels); q++) {
    Moving m;
    guint64 key_bytes = 0;

    if (!moving_load (&m, "cow", labels[q], q == 1)) {
      g_print ("cow: not in MESHWAVE_DATA, skipped\n");
      return;
    }
    for (i = 0; i < m.rtp->len; i++) {
      GstBuffer *b = g_ptr_array_index (m.rtp, i);
      PayHeader h;

      if (pay_header_parse (b, &h) && h.type == MW_PACKET_KEY)
        key_bytes += gst_buffer_get_size (b) + 28;
    }
    for (r = 0; r < G_N_ELEMENTS (rates); r++) {
      gint twice;
      guint64 keys[2] = { 0, 0 };

      for (twice = 0; twice < 2; twice++) {
        gdouble mean = 0, worst = 0;

        for (s = 0; s < SEEDS; s++) {
          gboolean *pat = loss_pattern (m.rtp->len, rates[r], LOSS_RANDOM,
              2000 + s);
          gboolean *copy = loss_pattern (m.rtp->len, rates[r], LOSS_RANDOM,
              5000 + s);
          MovingResult res;

          for (i = 0; twice && i < m.rtp->len; i++) {
            PayHeader h;

            if (pay_header_parse (g_ptr_array_index (m.rtp, i), &h)
                && h.type == MW_PACKET_KEY)
              pat[i] = pat[i] && copy[i];
          }
          moving_run (&m, pat, 0, TRUE, 0, &res);
          g_free (pat);
          g_free (copy);
          mean += res.m.kg / SEEDS;
          worst = MAX (worst, res.m.kg);
          keys[twice] += res.concealed_keys;
        }
        g_print ("%-6s %-5.0f %-12s %-9.1f %-9.3f %-9.3f %-6" G_GUINT64_FORMAT
            "\n", m.name, rates[r] * 100, twice ? "KEYs twice" : "none",
            twice ? 100.0 * key_bytes / m.rtp_bytes : 0.0, mean, worst,
            keys[twice]);
      }
      fail_unless (keys[1] < keys[0], "%s at %g: %" G_GUINT64_FORMAT
          " KEYs concealed with two copies, %" G_GUINT64_FORMAT " with one",
          m.name, rates[r], keys[1], keys[0]);
    }
    moving_clear (&m);
  }
}

GST_END_TEST;

/* A receiver that joins the walking cow 2.5 s in, at 5 and 20 % loss,
 * with the header from the caps: it starts at a segment whose KEY it got
 * (frame 75 unless that KEY was lost), every frame from there on. At 5 %
 * every run starts; at 20 % some runs lose every KEY whole and produce
 * nothing (doc/rtp.md §9.2). */
GST_START_TEST (test_late_joiner_lossy)
{
  static const gdouble rates[] = { 0.05, 0.20 };
  Moving m;
  guint join, s, r, bad = 0, none = 0;

  if (!moving_load (&m, "cow", "walk", TRUE)) {
    g_print ("cow: not in MESHWAVE_DATA, skipped\n");
    return;
  }
  for (join = 0; join < m.rtp->len; join++)
    if (GST_BUFFER_PTS (g_ptr_array_index (m.rtp, join)) >= 2500 * GST_MSECOND)
      break;
  for (r = 0; r < G_N_ELEMENTS (rates); r++)
    for (s = 0; s < SEEDS; s++) {
      gboolean *pat = loss_pattern (m.rtp->len, rates[r], LOSS_RANDOM,
          3000 + s);
      MovingResult res;

      moving_run (&m, pat, join, TRUE, G_MAXUINT64, &res);
      g_free (pat);
      g_print ("late joiner at %.0f %% loss, seed %u: %u frames from %"
          G_GUINT64_FORMAT ", KG %.2f %%\n", rates[r] * 100, s, res.frames,
          res.first, res.m.kg);
      if (res.frames == 0) {
        none++;
        bad += rates[r] < 0.2;
        continue;
      }
      bad += !res.every_frame || res.first < 3 * MOVING_SEGMENT
          || res.first % MOVING_SEGMENT != 0;
    }
  moving_clear (&m);
  g_print ("late joiner: %u runs without a frame\n", none);
  fail_unless_equals_int (bad, 0);
}

GST_END_TEST;

static Suite *
rtp_loss_suite (void)
{
  Suite *s = suite_create ("rtp-loss");
  TCase *tc = tcase_create ("general");

  /* The moving sequences take about 2 min on the 2-core machine, more
   * under the sanitizers. */
  tcase_set_timeout (tc, 540);
  tcase_add_checked_fixture (tc, setup, teardown);
  tcase_add_test (tc, test_loss_rates);
  tcase_add_test (tc, test_loss_play);
  tcase_add_test (tc, test_header_lost_no_request);
  tcase_add_test (tc, test_header_lost_request);
  tcase_add_test (tc, test_header_lost_for_good);
  tcase_add_test (tc, test_late_joiner);
  tcase_add_test (tc, test_loss_moving);
  tcase_add_test (tc, test_late_joiner_lossy);
  tcase_add_test (tc, test_loss_protection);
  suite_add_tcase (s, tc);
  return s;
}

GST_CHECK_MAIN (rtp_loss);
