/**
 * SECTION:element-meshwavedec
 * @title: meshwavedec
 * @see_also: meshwaveenc, meshwaveparse, meshrender
 *
 * meshwavedec turns meshwave packets (`model/x-meshwave`, one packet a
 * buffer, bare or as a `.mwv` record) back into raw frames
 * (`model/x-raw-mesh`, one frame of 3 × vertices float32 a buffer). Before
 * the first frame it sends the caps (vertices, triangles and frame rate from
 * the stream header) and the sticky `meshwave-topology` event. Frame n has
 * PTS n × fps_d / fps_n seconds, shifted like the packets' timestamps (a
 * stream that starts at time t has frame 0 at t), and lasts one frame.
 *
 * The two strategies of the codec's streaming design are offered:
 *
 * * `wait` (the default) pushes each frame as soon as every packet it
 *   depends on has arrived. When data was lost (a DISCONT buffer, a GAP
 *   event, a corrupt packet) it does not stall: frames that can no longer
 *   complete, because later frames or a later segment are already arriving,
 *   are pushed as they are (missing coefficients count as zero).
 * * `play` keeps the display rate. An output thread of its own pushes
 *   every frame on time against the pipeline clock (at its running time,
 *   plus the latency in a live pipeline), rebuilt from whatever has
 *   arrived: a frame whose packets are all there goes out at once, the
 *   others at the last moment, coarse but on time, and the frames after
 *   them sharpen as their packets arrive. When nothing at all is known of a
 *   frame of a live stream yet, the previous frame is repeated: over a link
 *   slower than the stream's own rate, every frame's data comes after its
 *   time, so the picture stays on the last frame that came in time (a
 *   stream of lower rate is the remedy: encode for the link, or serve
 *   segment files at several rates). Live, the
 *   latency it adds is one frame, and its maximum is unbounded: packets wait
 *   inside as long as the delay takes. Not live (a file, progressive HTTP
 *   over a slow link), the pipeline prerolls on the first complete frame,
 *   the decoder holds at most two seconds of complete frames ahead of the
 *   display before it stops taking input, the frames of a segment with a
 *   lost packet go out best effort once the next segment arrives (as in
 *   wait mode), and at EOS every frame left is pushed at once, best effort.
 *
 * What was lost is concealed when its frames are due, never frozen: a
 * segment whose KEY is missing starts from the frames before it with
 * their motion carried on, missing scaling (coarse-motion) nodes are
 * predicted from those held beside them, and the frames of a segment of
 * which nothing came carry the last motion on. The read-only
 * #GstMeshwaveDec:concealed-keys, #GstMeshwaveDec:concealed-nodes and
 * #GstMeshwaveDec:concealed-frames count them, and each increase posts an
 * element message `meshwave-concealed` (fields `frame`, `keys`, `nodes`,
 * `frames`, guint64).
 *
 * Damaged input never stops the decoder: a corrupt packet is dropped with a
 * warning and the frames it belonged to come out coarser; a stream in
 * which no header ever arrives is an error, and so are more than
 * #GstMeshwaveDec:max-errors (default 10, as GstVideoDecoder's) packets
 * dropped in a row, so that garbage fails soon instead of posting a
 * warning a packet. After a flushing seek the
 * decoder drops everything but the header and starts again at the next
 * sync point; frames before the segment start are not pushed.
 *
 * With #GstMeshwaveDec:threads above 1 (0: one per core), the packets that
 * arrive before the next frame is asked for are decoded side by side: in
 * play mode, those between two frame times; in wait mode a frame is asked
 * for after every packet, so there is little to share. The frames are the
 * same at every thread count; a packet found corrupt is reported with a
 * later one.
 *
 * ## Example launch line
 * |[
 * gst-launch-1.0 filesrc location=cloth.mwv ! meshwaveparse ! meshwavedec ! \
 *     meshcacheenc ! filesink location=cloth.pc2
 * ]| Decodes a .mwv file into a PC2 point cache, frame for frame what
 * `meshwave decode` writes.
 * |[
 * gst-launch-1.0 udpsrc port=5004 caps="application/x-rtp, media=application, \
 *     clock-rate=90000, encoding-name=X-MESHWAVE, payload=96" ! \
 *     rtpjitterbuffer ! rtpmeshwavedepay ! meshwavedec strategy=play ! \
 *     meshrender ! videoconvert ! autovideosink
 * ]| Plays a live stream at its frame rate, details arriving as they can.
 */
#ifdef HAVE_CONFIG_H
#include "config.h"
#endif

#include <string.h>

#include <gst/gst.h>

#include "meshwave/meshwave.h"

#include "gstmeshcommon.h"
#include "gstmeshelements.h"

GST_DEBUG_CATEGORY_STATIC (gst_meshwave_dec_debug);
#define GST_CAT_DEFAULT gst_meshwave_dec_debug

/**
 * GstMeshwaveDecStrategy:
 * @GST_MESHWAVE_DEC_STRATEGY_WAIT: push a frame once it is complete
 * @GST_MESHWAVE_DEC_STRATEGY_PLAY: keep the frame rate; push frames on time,
 *   best effort
 *
 * What the decoder does when the stream is slower than playback.
 */
typedef enum
{
  GST_MESHWAVE_DEC_STRATEGY_WAIT,
  GST_MESHWAVE_DEC_STRATEGY_PLAY
} GstMeshwaveDecStrategy;

#define GST_TYPE_MESHWAVE_DEC_STRATEGY (gst_meshwave_dec_strategy_get_type ())

static GType
gst_meshwave_dec_strategy_get_type (void)
{
  static GType type = 0;
  static const GEnumValue values[] = {
    {GST_MESHWAVE_DEC_STRATEGY_WAIT,
        "Wait: push each frame once it is complete", "wait"},
    {GST_MESHWAVE_DEC_STRATEGY_PLAY,
        "Play: push every frame on time, from what has arrived", "play"},
    {0, NULL, NULL}
  };

  if (g_once_init_enter (&type)) {
    GType t = g_enum_register_static ("GstMeshwaveDecStrategy", values);
    g_once_init_leave (&type, t);
  }
  return type;
}

#define DEFAULT_STRATEGY GST_MESHWAVE_DEC_STRATEGY_WAIT
#define DEFAULT_MAX_MEMORY (G_GUINT64_CONSTANT (1) << 30)
/* As GstVideoDecoder's: a garbage stream fails soon instead of posting a
 * warning for every packet until EOS. */
#define DEFAULT_MAX_ERRORS 10

enum
{
  PROP_0,
  PROP_STRATEGY,
  PROP_MAX_MEMORY,
  PROP_MAX_ERRORS,
  PROP_THREADS,
  PROP_CONCEALED_KEYS,
  PROP_CONCEALED_NODES,
  PROP_CONCEALED_FRAMES
};

/*
 * A GstElement: frames are not one per packet, and in play mode they leave
 * on a thread of their own, timed by the clock rather than by the input.
 * GstVideoDecoder would fit the first half only, and it is tied to video
 * caps and buffers.
 */
#define GST_TYPE_MESHWAVE_DEC (gst_meshwave_dec_get_type ())
G_DECLARE_FINAL_TYPE (GstMeshwaveDec, gst_meshwave_dec, GST, MESHWAVE_DEC,
    GstElement)

typedef enum
{
  NOTE_NONE,
  NOTE_CORRUPT,
  NOTE_LIMIT,
  NOTE_VERSION
} Note;

struct _GstMeshwaveDec
{
  GstElement parent;

  GstPad *sinkpad, *srcpad;

  /* properties, with the object lock */
  GstMeshwaveDecStrategy strategy;
  guint64 max_memory;
  gint max_errors;
  guint threads;
  /* what the decoder predicted for lost data (mw_stream_info), read-only */
  guint64 concealed_keys, concealed_nodes, concealed_frames;

  /* Everything below is under lock. The sink's streaming thread feeds the
   * decoder; frames leave from it too, or, in play mode, from a task on
   * the source pad. */
  GMutex lock;
  GCond cond;
  mw_decoder *dec;
  GstMeshwaveDecStrategy mode;  /* latched when a stream starts */
  gboolean started;
  gboolean use_task;            /* play mode: frames leave on a task */
  gboolean live;                /* upstream is live */

  GstBuffer *header;            /* the last header payload */
  gboolean have_header;
  guint num_vertices, num_triangles;
  gint fps_n, fps_d;
  guint64 total_frames;
  mw_order order;
  GstBuffer *triangles;

  GstCaps *pending_caps;        /* to push before the next frame, in order */
  GstEvent *pending_segment;
  GstEvent *pending_topology;
  GstSegment segment;           /* input and output: same time line */

  gboolean next_known;          /* next_frame is what the decoder gives next */
  guint64 next_frame;
  gboolean have_offset;         /* buffer time = offset + frame time */
  GstClockTimeDiff offset;

  gboolean first_buffer;        /* since start or flush: DISCONT is normal */
  gboolean lost;                /* data went missing in this stream */
  gboolean discont_out;
  gboolean eos;
  guint64 packets_in;
  guint errors_in_a_row;        /* packets dropped since the last good one */
  GstBuffer *last_out;          /* the frame pushed last, to repeat */

  /* play mode: the output task */
  gboolean flushing;
  gboolean playing;
  GstClockID clock_id;
  GstClockTime pipeline_latency;        /* from the LATENCY event */
  GstClockTime upstream_latency;        /* from our query */
  GstFlowReturn task_ret;
  /* Frames before it cannot complete any more: a later segment (in time
   * order, a later frame's packets) has arrived (settled_from). */
  guint64 settled;
};

static const GstMeshField fields[] = {
  {PROP_STRATEGY, G_STRUCT_OFFSET (GstMeshwaveDec, strategy)},
  {PROP_MAX_MEMORY, G_STRUCT_OFFSET (GstMeshwaveDec, max_memory)},
  {PROP_MAX_ERRORS, G_STRUCT_OFFSET (GstMeshwaveDec, max_errors)},
  {PROP_THREADS, G_STRUCT_OFFSET (GstMeshwaveDec, threads)},
  {PROP_CONCEALED_KEYS, G_STRUCT_OFFSET (GstMeshwaveDec, concealed_keys)},
  {PROP_CONCEALED_NODES, G_STRUCT_OFFSET (GstMeshwaveDec, concealed_nodes)},
  {PROP_CONCEALED_FRAMES, G_STRUCT_OFFSET (GstMeshwaveDec, concealed_frames)},
  {0}
};

G_DEFINE_TYPE (GstMeshwaveDec, gst_meshwave_dec, GST_TYPE_ELEMENT)
GST_ELEMENT_REGISTER_DEFINE (meshwavedec, "meshwavedec", GST_RANK_PRIMARY,
    GST_TYPE_MESHWAVE_DEC)

static GstStaticPadTemplate sink_template = GST_STATIC_PAD_TEMPLATE ("sink",
    GST_PAD_SINK,
    GST_PAD_ALWAYS,
    GST_STATIC_CAPS (GST_MESHWAVE_CAPS ", "
        "stream-format = (string) { packet, mwv }"));

static GstStaticPadTemplate src_template = GST_STATIC_PAD_TEMPLATE ("src",
    GST_PAD_SRC,
    GST_PAD_ALWAYS,
    GST_STATIC_CAPS (GST_MESH_RAW_CAPS));

/* The buffer time of frame n in this stream. */
static GstClockTime
frame_pts (GstMeshwaveDec * self, guint64 frame)
{
  GstClockTimeDiff t = (GstClockTimeDiff) gst_mesh_frame_time (self->fps_n,
      self->fps_d, frame);

  if (self->have_offset)
    t += self->offset;
  return t > 0 ? (GstClockTime) t : 0;
}

/* One frame duration at the stream's rate, else the caps', else 25/1:
 * the decoder's own latency in play mode. */
static GstClockTime
frame_duration_guess (GstMeshwaveDec * self)
{
  gint n = GST_MESH_FALLBACK_FPS_N, d = GST_MESH_FALLBACK_FPS_D;

  g_mutex_lock (&self->lock);
  if (self->have_header) {
    n = self->fps_n;
    d = self->fps_d;
  }
  g_mutex_unlock (&self->lock);
  if (n == GST_MESH_FALLBACK_FPS_N && d == GST_MESH_FALLBACK_FPS_D) {
    GstCaps *caps = gst_pad_get_current_caps (self->sinkpad);
    gint cn, cd;

    if (caps && gst_mesh_caps_parse (caps, NULL, NULL, &cn, &cd) && cn > 0) {
      n = cn;
      d = cd;
    }
    if (caps)
      gst_caps_unref (caps);
  }
  return gst_mesh_frame_time (n, d, 1);
}

static GstMeshwaveDecStrategy
get_strategy (GstMeshwaveDec * self)
{
  GstMeshwaveDecStrategy s;

  GST_OBJECT_LOCK (self);
  s = self->strategy;
  GST_OBJECT_UNLOCK (self);
  return s;
}

/* ---- stream state (with the lock) ---- */

static void
reset_stream_locked (GstMeshwaveDec * self)
{
  if (self->dec)
    mw_decoder_reset (self->dec);
  self->next_known = FALSE;
  self->next_frame = 0;
  self->have_offset = FALSE;
  self->offset = 0;
  self->first_buffer = TRUE;
  self->lost = FALSE;
  self->discont_out = TRUE;
  self->eos = FALSE;
  self->task_ret = GST_FLOW_OK;
  self->settled = 0;
  self->errors_in_a_row = 0;
  gst_buffer_replace (&self->last_out, NULL);
}

static void
clear_all_locked (GstMeshwaveDec * self)
{
  reset_stream_locked (self);
  mw_decoder_close (&self->dec);
  gst_buffer_replace (&self->header, NULL);
  gst_buffer_replace (&self->triangles, NULL);
  self->have_header = FALSE;
  self->num_vertices = self->num_triangles = 0;
  self->fps_n = GST_MESH_FALLBACK_FPS_N;
  self->fps_d = GST_MESH_FALLBACK_FPS_D;
  self->total_frames = 0;
  self->order = MW_ORDER_TIME;
  gst_caps_replace (&self->pending_caps, NULL);
  gst_event_replace (&self->pending_segment, NULL);
  gst_event_replace (&self->pending_topology, NULL);
  gst_segment_init (&self->segment, GST_FORMAT_TIME);
  self->started = FALSE;
  self->use_task = FALSE;
  self->packets_in = 0;
  self->upstream_latency = 0;
}

static gboolean
open_decoder_locked (GstMeshwaveDec * self)
{
  mw_decoder_settings ds;

  if (self->dec)
    return TRUE;
  mw_decoder_default_settings (&ds);
  ds.max_vertices = GST_MESH_MAX_VERTICES;
  ds.max_triangles = GST_MESH_MAX_TRIANGLES;
  GST_OBJECT_LOCK (self);
  ds.max_memory = self->max_memory;
  ds.threads = self->threads;
  GST_OBJECT_UNLOCK (self);
  return mw_decoder_open (&self->dec, &ds) == MW_OK;
}

/* After a header was accepted: a new stream when the bytes differ, new
 * caps and topology when what they describe differs. */
static void
take_header_locked (GstMeshwaveDec * self, const guint8 * payload, gsize size)
{
  mw_stream_info info;
  gsize tri_bytes;
  gboolean same_mesh;
  guint32 fps_n, fps_d;

  if (self->header && gst_buffer_get_size (self->header) == size
      && gst_buffer_memcmp (self->header, 0, payload, size) == 0)
    return;
  if (mw_decoder_get_info (self->dec, &info) != MW_OK)
    return;
  /* Caps fractions are gint: keep the rate, close enough, if it is not. */
  fps_n = info.fps_num;
  fps_d = info.fps_den;
  while (fps_n > G_MAXINT || fps_d > G_MAXINT) {
    fps_n = MAX (fps_n >> 1, 1);
    fps_d = MAX (fps_d >> 1, 1);
  }
  info.fps_num = fps_n;
  info.fps_den = fps_d;

  if (self->header) {
    /* The library dropped the old stream: so do we. */
    GST_INFO_OBJECT (self, "a new header: a new stream");
    self->next_known = FALSE;
    self->have_offset = FALSE;
    self->lost = FALSE;
    self->discont_out = TRUE;
  }
  gst_buffer_replace (&self->header, NULL);
  self->header = gst_buffer_new_memdup (payload, size);

  tri_bytes = (gsize) info.num_triangles * 3 * sizeof (guint32);
  same_mesh = self->have_header && self->triangles
      && info.num_vertices == self->num_vertices
      && info.num_triangles == self->num_triangles
      && gst_buffer_memcmp (self->triangles, 0, info.triangles,
      tri_bytes) == 0;
  if (!same_mesh || (gint) info.fps_num != self->fps_n
      || (gint) info.fps_den != self->fps_d) {
    gst_buffer_replace (&self->triangles, NULL);
    self->triangles = gst_buffer_new_memdup (info.triangles, tri_bytes);
    gst_caps_replace (&self->pending_caps, NULL);
    self->pending_caps = gst_mesh_raw_caps_new (info.num_vertices,
        info.num_triangles, (gint) info.fps_num, (gint) info.fps_den);
    gst_event_replace (&self->pending_topology, NULL);
    self->pending_topology = gst_mesh_topology_event_new (info.num_vertices,
        info.triangles, info.num_triangles);
  }
  self->have_header = TRUE;
  self->num_vertices = info.num_vertices;
  self->num_triangles = info.num_triangles;
  self->fps_n = (gint) info.fps_num;
  self->fps_d = (gint) info.fps_den;
  self->total_frames = info.total_frames;
  self->order = info.order;
  GST_DEBUG_OBJECT (self, "header: %u vertices, %u triangles, %d/%d fps, %"
      G_GUINT64_FORMAT " frames, segments of %u, order %d", info.num_vertices,
      info.num_triangles, self->fps_n, self->fps_d, info.total_frames,
      info.segment_frames, info.order);
}

/* When the decoder has predicted more for lost data, updates the
 * concealed-* properties and posts a "meshwave-concealed" element message
 * with the totals and the frame that needed it. */
static void
report_concealment_locked (GstMeshwaveDec * self, guint64 frame)
{
  mw_stream_info info;
  gboolean more;

  if (mw_decoder_get_info (self->dec, &info) != MW_OK)
    return;
  GST_OBJECT_LOCK (self);
  more = info.concealed_keys != self->concealed_keys
      || info.concealed_nodes != self->concealed_nodes
      || info.concealed_frames != self->concealed_frames;
  self->concealed_keys = info.concealed_keys;
  self->concealed_nodes = info.concealed_nodes;
  self->concealed_frames = info.concealed_frames;
  GST_OBJECT_UNLOCK (self);
  if (!more)
    return;
  GST_DEBUG_OBJECT (self, "frame %" G_GUINT64_FORMAT ": concealed keys %u, "
      "nodes %u, frames %u", frame, info.concealed_keys, info.concealed_nodes,
      info.concealed_frames);
  gst_element_post_message (GST_ELEMENT (self),
      gst_message_new_element (GST_OBJECT (self),
          gst_structure_new ("meshwave-concealed", "frame", G_TYPE_UINT64,
              frame, "keys", G_TYPE_UINT64, (guint64) info.concealed_keys,
              "nodes", G_TYPE_UINT64, (guint64) info.concealed_nodes,
              "frames", G_TYPE_UINT64, (guint64) info.concealed_frames,
              NULL)));
}

/* The next frame in display order, complete or best effort, into a new
 * buffer. */
static int
take_frame_locked (GstMeshwaveDec * self, mw_frame_mode mode,
    GstBuffer ** out)
{
  gsize bytes = (gsize) self->num_vertices * 3 * sizeof (gfloat);
  GstBuffer *buf;
  GstMapInfo map;
  uint64_t frame = 0;
  GstClockTime pts;
  int err;

  *out = NULL;
  if (!self->have_header || !self->next_known)
    return MW_EAGAIN;
  buf = gst_buffer_new_allocate (NULL, bytes, NULL);
  if (buf == NULL)
    return MW_ENOMEM;
  gst_buffer_map (buf, &map, GST_MAP_WRITE);
  err = mw_decoder_get_frame (self->dec, mode, (float *) map.data, &frame);
  gst_buffer_unmap (buf, &map);
  if (err != MW_OK) {
    gst_buffer_unref (buf);
    return err;
  }
  self->next_frame = frame + 1;
  if (mode == MW_FRAME_BEST_EFFORT)
    report_concealment_locked (self, frame);
  pts = frame_pts (self, frame);
  GST_BUFFER_PTS (buf) = pts;
  GST_BUFFER_DTS (buf) = GST_CLOCK_TIME_NONE;
  GST_BUFFER_DURATION (buf) = frame_pts (self, frame + 1) - pts;
  GST_BUFFER_OFFSET (buf) = frame;
  GST_BUFFER_OFFSET_END (buf) = frame + 1;
  if (self->discont_out) {
    GST_BUFFER_FLAG_SET (buf, GST_BUFFER_FLAG_DISCONT);
    self->discont_out = FALSE;
  }
  gst_buffer_replace (&self->last_out, buf);
  GST_LOG_OBJECT (self, "frame %" G_GUINT64_FORMAT " (%s) at %"
      GST_TIME_FORMAT, (guint64) frame,
      mode == MW_FRAME_COMPLETE ? "complete" : "best effort",
      GST_TIME_ARGS (pts));
  *out = buf;
  return MW_OK;
}

/* TRUE if the frame falls outside the segment and is not pushed. */
static gboolean
clipped (GstMeshwaveDec * self, GstBuffer * buf)
{
  GstClockTime start = GST_BUFFER_PTS (buf);
  GstClockTime stop = start + GST_BUFFER_DURATION (buf);

  return !gst_segment_clip (&self->segment, GST_FORMAT_TIME, start, stop,
      NULL, NULL);
}

static void
queue_frame_locked (GstMeshwaveDec * self, GQueue * q, GstBuffer * buf)
{
  if (clipped (self, buf)) {
    GST_LOG_OBJECT (self, "frame %" G_GUINT64_FORMAT " outside the segment",
        GST_BUFFER_OFFSET (buf));
    if (GST_BUFFER_FLAG_IS_SET (buf, GST_BUFFER_FLAG_DISCONT))
      self->discont_out = TRUE;
    gst_buffer_unref (buf);
    return;
  }
  g_queue_push_tail (q, buf);
}

/* Best effort up to (not including) frame end. */
static void
flush_until_locked (GstMeshwaveDec * self, guint64 end, GQueue * q)
{
  while (self->next_known && self->next_frame < end) {
    GstBuffer *buf;

    if (take_frame_locked (self, MW_FRAME_BEST_EFFORT, &buf) != MW_OK)
      break;
    queue_frame_locked (self, q, buf);
  }
}

static void
complete_frames_locked (GstMeshwaveDec * self, GQueue * q)
{
  GstBuffer *buf;

  while (take_frame_locked (self, MW_FRAME_COMPLETE, &buf) == MW_OK)
    queue_frame_locked (self, q, buf);
}

/*
 * The frames that can go out after a packet: the complete ones, then the
 * ones that cannot complete any more (wait mode never stalls on lost
 * data). Packets come in order, so a packet of a later segment means the
 * earlier segments have had all they will get; in time order a packet whose
 * first frame is f means every frame before f has, too.
 */
/* The frames before which packet info shows nothing more will come: its
 * segment's start, and in time order a NODES packet's first frame (packets
 * leave in the order frames complete). 0 for other packets. */
static guint64
settled_from (GstMeshwaveDec * self, const mw_packet_info * info)
{
  guint64 target;

  if (info->type != MW_PACKET_KEY && info->type != MW_PACKET_NODES)
    return 0;
  target = info->segment_start;
  if (self->order == MW_ORDER_TIME && info->type == MW_PACKET_NODES
      && info->first_frame > target)
    target = info->first_frame;
  return target;
}

static void
collect_frames_locked (GstMeshwaveDec * self, const mw_packet_info * info,
    GQueue * q)
{
  guint64 target;

  complete_frames_locked (self, q);
  if (info == NULL || !self->next_known)
    return;
  target = settled_from (self, info);
  if (target > self->next_frame) {
    GST_DEBUG_OBJECT (self, "frames %" G_GUINT64_FORMAT " to %"
        G_GUINT64_FORMAT " cannot complete: best effort", self->next_frame,
        target - 1);
    flush_until_locked (self, target, q);
    complete_frames_locked (self, q);
  }
}

/* Takes the events that must precede the next frame, in order. */
static void
take_pending_events_locked (GstMeshwaveDec * self, GQueue * events)
{
  if (self->pending_caps) {
    g_queue_push_tail (events, gst_event_new_caps (self->pending_caps));
    gst_caps_replace (&self->pending_caps, NULL);
  }
  if (self->pending_segment) {
    g_queue_push_tail (events, self->pending_segment);
    self->pending_segment = NULL;
  }
  if (self->pending_topology) {
    g_queue_push_tail (events, self->pending_topology);
    self->pending_topology = NULL;
  }
}

static void
push_events (GstMeshwaveDec * self, GQueue * events)
{
  GstEvent *ev;

  while ((ev = g_queue_pop_head (events)))
    gst_pad_push_event (self->srcpad, ev);
}

/* Pushes the pending events and the frames (without the lock). */
static GstFlowReturn
push_frames (GstMeshwaveDec * self, GQueue * events, GQueue * frames)
{
  GstFlowReturn ret = GST_FLOW_OK;
  GstBuffer *buf;

  push_events (self, events);
  while ((buf = g_queue_pop_head (frames))) {
    if (ret != GST_FLOW_OK) {
      gst_buffer_unref (buf);
      continue;
    }
    ret = gst_pad_push (self->srcpad, buf);
  }
  return ret;
}

/* ---- the output task (play mode) ---- */

/* Non-live play: the frames the decoder may hold ahead of the display,
 * two seconds' worth, before the streaming thread waits: complete ones, or
 * settled ones (after a loss the frames behind it never complete, and
 * would otherwise let the whole file in). A live source cannot be held
 * back, and a slow one never gets this far ahead. Not once the task has
 * stopped on a flow error or EOS: nothing would wake this thread. */
static gboolean
too_far_ahead_locked (GstMeshwaveDec * self)
{
  guint64 ahead = 2 * (guint64) self->fps_n / (guint64) self->fps_d + 1;

  return !self->live && !self->flushing && self->dec && self->next_known
      && self->task_ret == GST_FLOW_OK
      && MAX (mw_decoder_frames_complete (self->dec),
      self->settled) > self->next_frame + ahead;
}

static void
gst_meshwave_dec_task (GstPad * pad)
{
  GstMeshwaveDec *self = GST_MESHWAVE_DEC (GST_PAD_PARENT (pad));
  GQueue events = G_QUEUE_INIT;
  GstBuffer *buf = NULL;
  gboolean send_eos = FALSE, drop = FALSE;
  GstFlowReturn ret;
  GstClockTime own = frame_duration_guess (self);

  g_mutex_lock (&self->lock);
  for (;;) {
    GstClock *clock;
    GstClockTime pts, rt, deadline, base, latency;
    int err;

    if (self->flushing)
      goto paused;
    if (self->eos && (!self->have_header || !self->next_known)) {
      send_eos = TRUE;
      break;
    }
    /* A live sink waits for PLAYING; a non-live one prerolls on the
     * complete frames first. */
    if (!self->have_header || !self->next_known
        || (self->live && !self->playing)) {
      g_cond_wait (&self->cond, &self->lock);
      continue;
    }
    if (take_frame_locked (self, MW_FRAME_COMPLETE, &buf) == MW_OK)
      break;
    /* Lost for good (a later segment is here): out now, paused or not, as
     * in wait mode; waiting for its time would stall preroll. */
    if (!self->live && self->next_frame < self->settled
        && take_frame_locked (self, MW_FRAME_BEST_EFFORT, &buf) == MW_OK)
      break;
    if (self->eos
        && self->next_frame >= mw_decoder_frames_known (self->dec)) {
      send_eos = TRUE;
      break;
    }
    if (self->eos && !self->live) {
      /* A file that ended: what will never complete goes out now, as it
       * does in wait mode after a loss. */
      err = take_frame_locked (self, MW_FRAME_BEST_EFFORT, &buf);
      if (err == MW_OK)
        break;
      send_eos = TRUE;
      break;
    }
    if (!self->playing) {
      g_cond_wait (&self->cond, &self->lock);
      continue;
    }

    pts = frame_pts (self, self->next_frame);
    rt = gst_segment_to_running_time (&self->segment, GST_FORMAT_TIME, pts);
    if (!GST_CLOCK_TIME_IS_VALID (rt)) {
      /* Outside the segment: not shown, no reason to wait for it. */
      err = take_frame_locked (self, MW_FRAME_BEST_EFFORT, &buf);
      if (err == MW_OK) {
        drop = TRUE;
        break;
      }
      if (err == MW_EEOF) {
        send_eos = TRUE;
        break;
      }
    } else {
      GST_OBJECT_LOCK (self);
      clock = GST_ELEMENT_CLOCK (self) ? gst_object_ref (GST_ELEMENT_CLOCK
          (self)) : NULL;
      base = GST_ELEMENT_CAST (self)->base_time;
      GST_OBJECT_UNLOCK (self);
      if (clock == NULL) {
        g_cond_wait (&self->cond, &self->lock);
        continue;
      }
      /* The sink shows the frame at base + rt + pipeline latency; ours is
       * the frame duration of slack we asked for, the rest is the time the
       * stream needs to arrive: the frame leaves at the last moment. */
      latency = self->upstream_latency + own;
      /* A live sink that has not prerolled yet makes the pipeline
       * configure 0 at first: never less than what we reported. */
      if (GST_CLOCK_TIME_IS_VALID (self->pipeline_latency)
          && self->pipeline_latency > latency)
        latency = self->pipeline_latency;
      latency -= own;
      deadline = base + rt + latency;
      if (gst_clock_get_time (clock) < deadline) {
        GstClockID id = gst_clock_new_single_shot_id (clock, deadline);

        self->clock_id = id;
        g_mutex_unlock (&self->lock);
        gst_clock_id_wait (id, NULL);
        g_mutex_lock (&self->lock);
        self->clock_id = NULL;
        gst_clock_id_unref (id);
        gst_object_unref (clock);
        /* Woken by a packet, a flush or the deadline: look again. */
        continue;
      }
      gst_object_unref (clock);

      err = take_frame_locked (self, MW_FRAME_BEST_EFFORT, &buf);
      if (err == MW_OK)
        break;
      if (err == MW_EEOF) {
        send_eos = TRUE;
        break;
      }
    }
    /* Nothing is known of this frame yet. A live stream of unknown length
     * goes on: repeat the last frame and move past this one. */
    if (!self->eos && self->total_frames == 0 && self->last_out) {
      buf = gst_buffer_copy (self->last_out);
      pts = frame_pts (self, self->next_frame);
      GST_BUFFER_PTS (buf) = pts;
      GST_BUFFER_DURATION (buf) = frame_pts (self, self->next_frame + 1) - pts;
      GST_BUFFER_OFFSET (buf) = self->next_frame;
      GST_BUFFER_OFFSET_END (buf) = self->next_frame + 1;
      GST_BUFFER_FLAG_UNSET (buf, GST_BUFFER_FLAG_DISCONT);
      GST_DEBUG_OBJECT (self, "frame %" G_GUINT64_FORMAT " not known at its "
          "deadline: repeating the last one", self->next_frame);
      self->next_frame++;
      mw_decoder_seek (self->dec, self->next_frame);
      break;
    }
    if (self->eos) {
      send_eos = TRUE;
      break;
    }
    g_cond_wait (&self->cond, &self->lock);
  }
  if (buf && !drop && clipped (self, buf))
    drop = TRUE;
  if (buf)
    g_cond_broadcast (&self->cond);    /* a streaming thread held back */
  take_pending_events_locked (self, &events);
  g_mutex_unlock (&self->lock);

  push_events (self, &events);
  if (send_eos) {
    GST_DEBUG_OBJECT (self, "end of stream");
    gst_pad_push_event (self->srcpad, gst_event_new_eos ());
    gst_pad_pause_task (pad);
    return;
  }
  if (buf == NULL)
    return;
  if (drop) {
    gst_buffer_unref (buf);
    return;
  }
  ret = gst_pad_push (self->srcpad, buf);
  if (ret != GST_FLOW_OK) {
    g_mutex_lock (&self->lock);
    self->task_ret = ret;
    g_cond_broadcast (&self->cond);     /* a chain waiting to read on */
    g_mutex_unlock (&self->lock);
    if (ret == GST_FLOW_FLUSHING) {
      gst_pad_pause_task (pad);
    } else if (ret == GST_FLOW_EOS) {
      gst_pad_push_event (self->srcpad, gst_event_new_eos ());
      gst_pad_pause_task (pad);
    } else if (ret != GST_FLOW_NOT_LINKED) {
      GST_ELEMENT_FLOW_ERROR (self, ret);
      gst_pad_push_event (self->srcpad, gst_event_new_eos ());
      gst_pad_pause_task (pad);
    }
  }
  return;

paused:
  g_mutex_unlock (&self->lock);
  gst_pad_pause_task (pad);
}

/* Wakes the task: new data, a flush, a state change. */
static void
wake_locked (GstMeshwaveDec * self)
{
  if (self->clock_id)
    gst_clock_id_unschedule (self->clock_id);
  g_cond_broadcast (&self->cond);
}

/* Decides, at the first buffer, whether frames leave on a task. */
static void
start_stream (GstMeshwaveDec * self)
{
  GstQuery *q = gst_query_new_latency ();
  gboolean live = FALSE;
  GstClockTime min = 0, max;
  GstMeshwaveDecStrategy mode = get_strategy (self);

  if (gst_pad_peer_query (self->sinkpad, q))
    gst_query_parse_latency (q, &live, &min, &max);
  gst_query_unref (q);

  g_mutex_lock (&self->lock);
  self->mode = mode;
  self->use_task = mode == GST_MESHWAVE_DEC_STRATEGY_PLAY;
  self->live = live;
  self->upstream_latency = GST_CLOCK_TIME_IS_VALID (min) ? min : 0;
  self->started = TRUE;
  g_mutex_unlock (&self->lock);
  GST_INFO_OBJECT (self, "strategy %s, %slive, upstream latency %"
      GST_TIME_FORMAT, mode == GST_MESHWAVE_DEC_STRATEGY_PLAY ? "play" :
      "wait", live ? "" : "not ", GST_TIME_ARGS (min));
}

/* ---- input ---- */

/* What a packet the decoder rejected with err is reported as. */
static Note
note_of (int err)
{
  return err == MW_ELIMIT || err == MW_ENOMEM ? NOTE_LIMIT :
      err == MW_EVERSION ? NOTE_VERSION : NOTE_CORRUPT;
}

static void
post_note (GstMeshwaveDec * self, Note note, int err)
{
  switch (note) {
    case NOTE_CORRUPT:
      GST_ELEMENT_WARNING (self, STREAM, DECODE,
          ("Corrupt meshwave packet dropped"), ("%s", mw_strerror (err)));
      break;
    case NOTE_LIMIT:
      GST_ELEMENT_WARNING (self, STREAM, DECODE,
          ("A meshwave packet exceeds the decoder's limits and was dropped"),
          ("%s (see max-memory)", mw_strerror (err)));
      break;
    case NOTE_VERSION:
      GST_ELEMENT_WARNING (self, STREAM, CODEC_NOT_FOUND,
          ("A meshwave packet of an unsupported format version was dropped"),
          ("%s", mw_strerror (err)));
      break;
    default:
      break;
  }
}

static GstFlowReturn
gst_meshwave_dec_chain (GstPad * pad, GstObject * parent, GstBuffer * buf)
{
  GstMeshwaveDec *self = GST_MESHWAVE_DEC (parent);
  GQueue events = G_QUEUE_INIT, frames = G_QUEUE_INIT;
  const guint8 *payload = NULL;
  size_t psize = 0, consumed;
  mw_packet_info info;
  gboolean info_ok = FALSE, use_task;
  GstMapInfo map;
  Note note = NOTE_NONE;
  int err = MW_OK;
  GstFlowReturn ret;
  guint errors_in_a_row = 0;
  gint max_errors;

  if (!self->started)
    start_stream (self);

  if (!gst_buffer_map (buf, &map, GST_MAP_READ)) {
    gst_buffer_unref (buf);
    return GST_FLOW_ERROR;
  }

  /* A .mwv record or a bare packet (whose first byte, its type, is never
   * 'M'). */
  if (map.size > 0 && map.data[0] == 'M') {
    err = mw_record_parse (map.data, map.size, &payload, &psize, &consumed);
    if (err == MW_OK && consumed != map.size)
      err = MW_ECORRUPT;
  } else {
    payload = map.data;
    psize = map.size;
  }
  if (err == MW_OK)
    err = mw_packet_probe (payload, psize, &info);
  if (err != MW_OK)
    err = MW_ECORRUPT;
  info_ok = err == MW_OK;

  g_mutex_lock (&self->lock);
  self->packets_in++;
  if (self->first_buffer)
    self->first_buffer = FALSE;
  else if (GST_BUFFER_IS_DISCONT (buf)) {
    GST_DEBUG_OBJECT (self, "DISCONT: data was lost");
    self->lost = TRUE;
    self->discont_out = TRUE;
  }
  if (!open_decoder_locked (self)) {
    g_mutex_unlock (&self->lock);
    gst_buffer_unmap (buf, &map);
    gst_buffer_unref (buf);
    GST_ELEMENT_ERROR (self, LIBRARY, INIT, (NULL), ("mw_decoder_open"));
    return GST_FLOW_ERROR;
  }

  if (info_ok && !self->next_known && info.type == MW_PACKET_NODES
      && info.segment > 0) {
    /* Joining in the middle of a segment: wait for its sync point. */
    GST_LOG_OBJECT (self, "waiting for a sync point");
  } else if (info_ok) {
    err = mw_decoder_send_packet (self->dec, payload, psize);
    if (err == MW_OK && info.type == MW_PACKET_HEADER)
      take_header_locked (self, payload, psize);
    if (err == MW_OK && self->have_header && !self->next_known
        && (info.type == MW_PACKET_KEY || info.type == MW_PACKET_NODES)) {
      self->next_known = TRUE;
      self->next_frame = info.segment_start;
      mw_decoder_seek (self->dec, self->next_frame);
    }
    if (err == MW_OK && !self->have_offset && GST_BUFFER_PTS_IS_VALID (buf)
        && self->have_header && info.type != MW_PACKET_HEADER
        && info.type != MW_PACKET_END) {
      self->offset = (GstClockTimeDiff) GST_BUFFER_PTS (buf) -
          (GstClockTimeDiff) gst_mesh_frame_time (self->fps_n, self->fps_d,
          info.first_frame);
      self->have_offset = TRUE;
    }
  }
  if (err == MW_EAGAIN) {
    GST_LOG_OBJECT (self, "packet before any header dropped");
    err = MW_OK;
  } else if (err != MW_OK) {
    note = note_of (err);
    self->lost = TRUE;
    self->discont_out = TRUE;
  }
  if (note != NOTE_NONE)
    errors_in_a_row = ++self->errors_in_a_row;
  else if (info_ok)
    self->errors_in_a_row = 0;
  gst_buffer_unmap (buf, &map);
  gst_buffer_unref (buf);

  use_task = self->use_task;
  if (use_task) {
    if (info_ok && self->next_known)
      self->settled = MAX (self->settled, settled_from (self, &info));
    wake_locked (self);
    /* The task holds the frames now: this thread must not run away from
     * the display with a whole file. */
    if (gst_pad_get_task_state (self->srcpad) == GST_TASK_STARTED)
      while (too_far_ahead_locked (self))
        g_cond_wait (&self->cond, &self->lock);
    ret = self->task_ret;
    if (ret == GST_FLOW_NOT_LINKED)
      ret = GST_FLOW_OK;
  } else {
    collect_frames_locked (self, info_ok ? &info : NULL, &frames);
    if (!g_queue_is_empty (&frames))
      take_pending_events_locked (self, &events);
  }
  g_mutex_unlock (&self->lock);

  post_note (self, note, err);
  GST_OBJECT_LOCK (self);
  max_errors = self->max_errors;
  GST_OBJECT_UNLOCK (self);
  if (max_errors >= 0 && errors_in_a_row > (guint) max_errors) {
    GST_ELEMENT_ERROR (self, STREAM, DECODE,
        ("Not a meshwave stream, or a badly damaged one: %u packets in a row "
            "were dropped.", errors_in_a_row),
        ("max-errors is %d (-1 never fails)", max_errors));
    return GST_FLOW_ERROR;
  }
  if (use_task) {
    if (gst_pad_get_task_state (self->srcpad) != GST_TASK_STARTED
        && ret == GST_FLOW_OK)
      gst_pad_start_task (self->srcpad,
          (GstTaskFunction) gst_meshwave_dec_task, self->srcpad, NULL);
    return ret;
  }
  return push_frames (self, &events, &frames);
}

/* Frames of a GAP's time range will not complete: push them as they are. */
static void
handle_gap_locked (GstMeshwaveDec * self, GstEvent * event, GQueue * q)
{
  GstClockTime ts, dur;
  GstClockTimeDiff rel;
  guint64 end;

  gst_event_parse_gap (event, &ts, &dur);
  if (!GST_CLOCK_TIME_IS_VALID (ts) || !self->next_known)
    return;
  self->lost = TRUE;
  if (GST_CLOCK_TIME_IS_VALID (dur))
    ts += dur;
  rel = (GstClockTimeDiff) ts - (self->have_offset ? self->offset : 0);
  if (rel <= 0)
    return;
  /* The first frame that starts at or after the gap's end. */
  end = gst_util_uint64_scale_ceil (rel, self->fps_n,
      GST_SECOND * (guint64) self->fps_d);
  GST_DEBUG_OBJECT (self, "gap up to frame %" G_GUINT64_FORMAT, end);
  flush_until_locked (self, end, q);
  complete_frames_locked (self, q);
}

static gboolean
gst_meshwave_dec_sink_event (GstPad * pad, GstObject * parent,
    GstEvent * event)
{
  GstMeshwaveDec *self = GST_MESHWAVE_DEC (parent);
  GQueue events = G_QUEUE_INIT, frames = G_QUEUE_INIT;

  switch (GST_EVENT_TYPE (event)) {
    case GST_EVENT_CAPS:
      /* Our caps come from the stream header. */
      gst_event_unref (event);
      return TRUE;

    case GST_EVENT_SEGMENT:{
      GstSegment seg;
      gboolean forward;

      gst_event_copy_segment (event, &seg);
      if (seg.format != GST_FORMAT_TIME) {
        GST_DEBUG_OBJECT (self, "%s segment: using an open TIME segment",
            gst_format_get_name (seg.format));
        gst_segment_init (&seg, GST_FORMAT_TIME);
        gst_event_unref (event);
        event = gst_event_new_segment (&seg);
      }
      g_mutex_lock (&self->lock);
      self->segment = seg;
      /* After the caps, and in play mode in the task's order. */
      forward = !self->use_task && self->pending_caps == NULL
          && gst_pad_has_current_caps (self->srcpad);
      if (!forward)
        gst_event_replace (&self->pending_segment, event);
      g_mutex_unlock (&self->lock);
      if (forward)
        return gst_pad_push_event (self->srcpad, event);
      gst_event_unref (event);
      return TRUE;
    }

    case GST_EVENT_GAP:{
      gboolean has_caps;
      gboolean use_task;

      g_mutex_lock (&self->lock);
      use_task = self->use_task;
      if (use_task) {
        /* Frames go out on time anyway. */
        self->lost = TRUE;
      } else {
        handle_gap_locked (self, event, &frames);
        take_pending_events_locked (self, &events);
      }
      g_mutex_unlock (&self->lock);
      if (use_task) {
        gst_event_unref (event);
        return TRUE;
      }
      push_frames (self, &events, &frames);
      has_caps = gst_pad_has_current_caps (self->srcpad);
      if (has_caps)
        return gst_pad_push_event (self->srcpad, event);
      gst_event_unref (event);
      return TRUE;
    }

    case GST_EVENT_EOS:{
      gboolean no_header;
      gboolean use_task;
      int late = MW_OK, e;

      g_mutex_lock (&self->lock);
      if (self->dec) {
        mw_decoder_end (self->dec);
        /* With threads: the last packets' errors, not reported yet. */
        while ((e = mw_decoder_flush (self->dec)) < 0) {
          late = e;
          self->lost = TRUE;
        }
      }
      self->eos = TRUE;
      no_header = !self->have_header;
      use_task = self->use_task;
      if (use_task) {
        wake_locked (self);
      } else if (!no_header) {
        complete_frames_locked (self, &frames);
        if (self->mode == GST_MESHWAVE_DEC_STRATEGY_PLAY || self->lost)
          flush_until_locked (self, G_MAXUINT64, &frames);
        take_pending_events_locked (self, &events);
      }
      g_mutex_unlock (&self->lock);

      if (late < 0)
        post_note (self, note_of (late), late);
      if (no_header)
        GST_ELEMENT_ERROR (self, STREAM, DECODE,
            ("No meshwave stream header before the end of the stream"),
            ("nothing decodable in %" G_GUINT64_FORMAT " packets",
                self->packets_in));
      if (use_task && !no_header) {
        /* The task pushes EOS after the last frame, on time. */
        gst_event_unref (event);
        if (gst_pad_get_task_state (self->srcpad) != GST_TASK_STARTED)
          gst_pad_start_task (self->srcpad,
              (GstTaskFunction) gst_meshwave_dec_task, self->srcpad, NULL);
        return TRUE;
      }
      push_frames (self, &events, &frames);
      return gst_pad_push_event (self->srcpad, event);
    }

    case GST_EVENT_FLUSH_START:{
      gboolean ret = gst_pad_push_event (self->srcpad, event);

      g_mutex_lock (&self->lock);
      self->flushing = TRUE;
      wake_locked (self);
      g_mutex_unlock (&self->lock);
      gst_pad_pause_task (self->srcpad);
      return ret;
    }

    case GST_EVENT_FLUSH_STOP:
      g_mutex_lock (&self->lock);
      reset_stream_locked (self);
      gst_event_replace (&self->pending_segment, NULL);
      self->flushing = FALSE;
      g_mutex_unlock (&self->lock);
      return gst_pad_push_event (self->srcpad, event);

    default:
      break;
  }
  return gst_pad_event_default (pad, parent, event);
}

static gboolean
gst_meshwave_dec_src_event (GstPad * pad, GstObject * parent,
    GstEvent * event)
{
  GstMeshwaveDec *self = GST_MESHWAVE_DEC (parent);

  if (GST_EVENT_TYPE (event) == GST_EVENT_LATENCY) {
    GstClockTime latency;

    gst_event_parse_latency (event, &latency);
    g_mutex_lock (&self->lock);
    self->pipeline_latency = latency;
    wake_locked (self);
    g_mutex_unlock (&self->lock);
    GST_DEBUG_OBJECT (self, "pipeline latency %" GST_TIME_FORMAT,
        GST_TIME_ARGS (latency));
  }
  return gst_pad_event_default (pad, parent, event);
}

static gboolean
gst_meshwave_dec_src_query (GstPad * pad, GstObject * parent, GstQuery * query)
{
  GstMeshwaveDec *self = GST_MESHWAVE_DEC (parent);

  if (GST_QUERY_TYPE (query) == GST_QUERY_LATENCY) {
    gboolean live;
    GstClockTime min, max, ours = 0;

    if (!gst_pad_peer_query (self->sinkpad, query))
      return FALSE;
    gst_query_parse_latency (query, &live, &min, &max);
    /* In play mode a frame leaves one frame duration before the sink
     * shows it: time to rebuild it from what has arrived. Until then the
     * packets wait here, as many as the delay takes, like in a queue
     * without limits: the maximum is unbounded. */
    if (live && get_strategy (self) == GST_MESHWAVE_DEC_STRATEGY_PLAY) {
      ours = frame_duration_guess (self);
      max = GST_CLOCK_TIME_NONE;
    }
    min += ours;
    if (GST_CLOCK_TIME_IS_VALID (max))
      max += ours;
    gst_query_set_latency (query, live, min, max);
    return TRUE;
  }
  return gst_pad_query_default (pad, parent, query);
}

static gboolean
gst_meshwave_dec_src_activate_mode (GstPad * pad, GstObject * parent,
    GstPadMode mode, gboolean active)
{
  GstMeshwaveDec *self = GST_MESHWAVE_DEC (parent);

  if (mode != GST_PAD_MODE_PUSH)
    return FALSE;
  g_mutex_lock (&self->lock);
  self->flushing = !active;
  wake_locked (self);
  g_mutex_unlock (&self->lock);
  if (!active)
    return gst_pad_stop_task (pad);
  return TRUE;
}

static GstStateChangeReturn
gst_meshwave_dec_change_state (GstElement * element,
    GstStateChange transition)
{
  GstMeshwaveDec *self = GST_MESHWAVE_DEC (element);
  GstStateChangeReturn ret;

  switch (transition) {
    case GST_STATE_CHANGE_READY_TO_PAUSED:
      g_mutex_lock (&self->lock);
      clear_all_locked (self);
      self->pipeline_latency = GST_CLOCK_TIME_NONE;
      g_mutex_unlock (&self->lock);
      break;
    case GST_STATE_CHANGE_PAUSED_TO_PLAYING:
      g_mutex_lock (&self->lock);
      self->playing = TRUE;
      wake_locked (self);
      g_mutex_unlock (&self->lock);
      break;
    case GST_STATE_CHANGE_PLAYING_TO_PAUSED:
      g_mutex_lock (&self->lock);
      self->playing = FALSE;
      wake_locked (self);
      g_mutex_unlock (&self->lock);
      break;
    default:
      break;
  }

  ret = GST_ELEMENT_CLASS (gst_meshwave_dec_parent_class)->change_state
      (element, transition);

  if (transition == GST_STATE_CHANGE_PAUSED_TO_READY) {
    g_mutex_lock (&self->lock);
    clear_all_locked (self);
    g_mutex_unlock (&self->lock);
  }
  return ret;
}

static void
gst_meshwave_dec_finalize (GObject * object)
{
  GstMeshwaveDec *self = GST_MESHWAVE_DEC (object);

  clear_all_locked (self);
  g_mutex_clear (&self->lock);
  g_cond_clear (&self->cond);
  G_OBJECT_CLASS (gst_meshwave_dec_parent_class)->finalize (object);
}

static void
gst_meshwave_dec_class_init (GstMeshwaveDecClass * klass)
{
  GObjectClass *gobject_class = G_OBJECT_CLASS (klass);
  GstElementClass *element_class = GST_ELEMENT_CLASS (klass);

  GST_DEBUG_CATEGORY_INIT (gst_meshwave_dec_debug, "meshwavedec", 0,
      "meshwave decoder");

  gst_mesh_class_install_fields (gobject_class, fields);
  gobject_class->finalize = gst_meshwave_dec_finalize;
  element_class->change_state =
      GST_DEBUG_FUNCPTR (gst_meshwave_dec_change_state);

  /**
   * GstMeshwaveDec:strategy:
   *
   * What to do when the stream is slower than playback: wait for complete
   * frames, or play every frame on time from what has arrived. Read when a
   * stream starts.
   */
  g_object_class_install_property (gobject_class, PROP_STRATEGY,
      g_param_spec_enum ("strategy", "Strategy",
          "When the stream is slower than playback: wait for complete "
          "frames, or play on time, best effort",
          GST_TYPE_MESHWAVE_DEC_STRATEGY, DEFAULT_STRATEGY,
          G_PARAM_READWRITE | G_PARAM_STATIC_STRINGS |
          GST_PARAM_MUTABLE_READY));
  /**
   * GstMeshwaveDec:max-memory:
   *
   * Bytes of wavelet coefficients the decoder may hold at once; a packet
   * that would need more is dropped with a warning.
   */
  g_object_class_install_property (gobject_class, PROP_MAX_MEMORY,
      g_param_spec_uint64 ("max-memory", "Maximum memory",
          "Bytes of coefficients held at once (packets beyond are dropped)",
          1024, G_MAXUINT64, DEFAULT_MAX_MEMORY,
          G_PARAM_READWRITE | G_PARAM_STATIC_STRINGS |
          GST_PARAM_MUTABLE_READY));

  /**
   * GstMeshwaveDec:max-errors:
   *
   * How many packets in a row may be dropped (corrupt, beyond the limits,
   * of an unknown version), each with a warning, before the decoder fails
   * with an error; -1 never fails. A good packet starts the count again.
   */
  g_object_class_install_property (gobject_class, PROP_MAX_ERRORS,
      g_param_spec_int ("max-errors", "Maximum errors",
          "Packets dropped in a row before an error (-1: never fail)",
          -1, G_MAXINT, DEFAULT_MAX_ERRORS,
          G_PARAM_READWRITE | G_PARAM_STATIC_STRINGS |
          GST_PARAM_MUTABLE_PLAYING));
  /**
   * GstMeshwaveDec:threads:
   *
   * Threads decoding packets: 0 takes one per core, 1 decodes each packet
   * in the streaming thread as it arrives. The frames are the same at
   * every count. With more than one, packets that arrive before the next
   * frame is asked for (in play mode, between two frame times) are
   * decoded side by side; a packet found corrupt is then
   * reported with a later one.
   */
  g_object_class_install_property (gobject_class, PROP_THREADS,
      g_param_spec_uint ("threads", "Threads",
          "Threads decoding packets (0 = one per core); the frames are the "
          "same at every count", 0, MW_THREADS_MAX, 1,
          G_PARAM_READWRITE | G_PARAM_STATIC_STRINGS |
          GST_PARAM_MUTABLE_READY));

  /**
   * GstMeshwaveDec:concealed-keys:
   *
   * Segments whose KEY was missing when their first frame was due, started
   * from the frames before them with their motion carried on. With
   * #GstMeshwaveDec:concealed-nodes and #GstMeshwaveDec:concealed-frames,
   * counted since the decoder started; each increase also posts an element
   * message "meshwave-concealed" (frame, keys, nodes, frames).
   */
  g_object_class_install_property (gobject_class, PROP_CONCEALED_KEYS,
      g_param_spec_uint64 ("concealed-keys", "Concealed keys",
          "Lost KEYs predicted from the frames before them", 0,
          G_MAXUINT64, 0, G_PARAM_READABLE | G_PARAM_STATIC_STRINGS));
  /**
   * GstMeshwaveDec:concealed-nodes:
   *
   * Scaling (coarse-motion) nodes missing when a frame was due, predicted
   * from the ones held beside them.
   */
  g_object_class_install_property (gobject_class, PROP_CONCEALED_NODES,
      g_param_spec_uint64 ("concealed-nodes", "Concealed nodes",
          "Lost scaling nodes predicted from those held", 0,
          G_MAXUINT64, 0, G_PARAM_READABLE | G_PARAM_STATIC_STRINGS));
  /**
   * GstMeshwaveDec:concealed-frames:
   *
   * Frames of a segment of which nothing had arrived, carried on from the
   * motion of the frames before.
   */
  g_object_class_install_property (gobject_class, PROP_CONCEALED_FRAMES,
      g_param_spec_uint64 ("concealed-frames", "Concealed frames",
          "Frames of a lost segment, carried on from the last motion", 0,
          G_MAXUINT64, 0, G_PARAM_READABLE | G_PARAM_STATIC_STRINGS));

  gst_element_class_add_static_pad_template (element_class, &sink_template);
  gst_element_class_add_static_pad_template (element_class, &src_template);
  gst_element_class_set_static_metadata (element_class,
      "meshwave decoder", "Codec/Decoder/Mesh",
      "Decodes meshwave streams into animated-mesh frames, waiting for "
      "complete frames or playing on time", "meshwave developers");

  gst_type_mark_as_plugin_api (GST_TYPE_MESHWAVE_DEC_STRATEGY, 0);
}

static void
gst_meshwave_dec_init (GstMeshwaveDec * self)
{
  self->sinkpad = gst_pad_new_from_static_template (&sink_template, "sink");
  gst_pad_set_chain_function (self->sinkpad,
      GST_DEBUG_FUNCPTR (gst_meshwave_dec_chain));
  gst_pad_set_event_function (self->sinkpad,
      GST_DEBUG_FUNCPTR (gst_meshwave_dec_sink_event));
  gst_element_add_pad (GST_ELEMENT (self), self->sinkpad);

  self->srcpad = gst_pad_new_from_static_template (&src_template, "src");
  gst_pad_set_event_function (self->srcpad,
      GST_DEBUG_FUNCPTR (gst_meshwave_dec_src_event));
  gst_pad_set_query_function (self->srcpad,
      GST_DEBUG_FUNCPTR (gst_meshwave_dec_src_query));
  gst_pad_set_activatemode_function (self->srcpad,
      GST_DEBUG_FUNCPTR (gst_meshwave_dec_src_activate_mode));
  gst_pad_use_fixed_caps (self->srcpad);
  gst_element_add_pad (GST_ELEMENT (self), self->srcpad);

  g_mutex_init (&self->lock);
  g_cond_init (&self->cond);
  self->strategy = DEFAULT_STRATEGY;
  self->max_memory = DEFAULT_MAX_MEMORY;
  self->max_errors = DEFAULT_MAX_ERRORS;
  self->threads = 1;
  self->pipeline_latency = GST_CLOCK_TIME_NONE;
  clear_all_locked (self);
}
