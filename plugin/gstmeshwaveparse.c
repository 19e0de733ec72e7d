/**
 * SECTION:element-meshwaveparse
 * @title: meshwaveparse
 * @see_also: meshwavedec, meshwaveenc
 *
 * meshwaveparse splits a `.mwv` byte stream into its records, one packet a
 * buffer, as `model/x-meshwave, parsed=true`. A `.mwv` file is a sequence of
 * records (`'M' 'W'`, a 32-bit little-endian payload length, the payload, a
 * CRC-32), and the first payload is the header packet: topology, first
 * positions, frame rate and frame count. The parser never decodes
 * coefficients; it reads the header for the caps (vertices, triangles,
 * framerate) and the duration, and each packet's own description
 * (mw_packet_probe()) for its timestamps:
 *
 * * PTS is the time of the first frame the packet contributes to, DURATION
 *   reaches the end of its last frame (0 for the header and the end packet);
 * * the header and the segment KEY packets are sync points; coefficient
 *   packets (NODES) and the END packet are flagged DELTA_UNIT; the header is
 *   also flagged HEADER.
 *
 * On a damaged record (bad length, bad CRC) it posts a warning and skips to
 * the next `'M' 'W'`. Records before the first header are dropped.
 *
 * Seeking: every sync point is indexed with its byte offset as the file is
 * parsed, and time seeks are made accurate, so that a seek to time t starts
 * at the KEY of the segment that contains t (the header for the first
 * segment) while the segment keeps t as its start; meshwavedec drops the
 * frames before it. A KEY_UNIT seek moves t to the start of its segment
 * (SNAP_AFTER: of the next one, SNAP_NEAREST: the nearer), so that nothing
 * is dropped. Because a decoder that was flushed may need it again,
 * the header is pushed again, flagged HEADER and DISCONT, before the first
 * record that follows a jump.
 *
 * The output is one packet a buffer, either as the bare payload
 * (`stream-format=packet`, what gstmeshcommon.h describes) or as the whole
 * record (`stream-format=mwv`, so that the buffers concatenate into a
 * `.mwv` file again). Downstream picks through the caps; whenever it
 * accepts records (a filesink, a tee, a decoder), the parser writes them.
 *
 * The header also goes into the caps as `streamheader` (at most 64 KiB),
 * so that multifilesink and tcpserversink start every file and every
 * client with it (doc/media.md).
 *
 * A seek with a negative rate is refused: reverse playback is not
 * supported.
 *
 * The typefinder for `.mwv` is registered here too: a record whose payload
 * starts with the header type (0) and the magic "meshwave".
 *
 * ## Example launch line
 * |[
 * gst-launch-1.0 filesrc location=cloth.mwv ! meshwaveparse ! meshwavedec ! \
 *     meshcacheenc ! filesink location=cloth.pc2
 * ]| Decodes a .mwv file into a PC2 point cache.
 * |[
 * gst-launch-1.0 filesrc location=cloth.mwv ! decodebin ! videoconvert ! \
 *     autovideosink
 * ]| Lets decodebin find meshwaveparse and meshwavevideodec (meshwavedec !
 * meshrender) through the typefinder.
 * |[
 * gst-launch-1.0 filesrc location=cloth.mwv ! decodebin caps=model/x-raw-mesh ! \
 *     meshrender wireframe=true ! videoconvert ! autovideosink
 * ]| Stops decodebin at the meshes, to render them with other settings.
 */
#ifdef HAVE_CONFIG_H
#include "config.h"
#endif

#include <string.h>

#include <gst/gst.h>
#include <gst/base/gstbaseparse.h>

#include "meshwave/meshwave.h"

#include "gstmeshcommon.h"
#include "gstmeshelements.h"

GST_DEBUG_CATEGORY_STATIC (gst_meshwave_parse_debug);
#define GST_CAT_DEFAULT gst_meshwave_parse_debug

/* The header starts with its type byte and this magic (doc/format.md). */
#define MWV_MAGIC "meshwave"
#define MWV_MAGIC_LEN 8

typedef enum
{
  OUT_PACKET,
  OUT_MWV
} OutFormat;

#define GST_TYPE_MESHWAVE_PARSE (gst_meshwave_parse_get_type ())
G_DECLARE_FINAL_TYPE (GstMeshwaveParse, gst_meshwave_parse, GST,
    MESHWAVE_PARSE, GstBaseParse)

struct _GstMeshwaveParse
{
  GstBaseParse parent;

  /* All with the sink stream lock (the streaming thread). */
  GstBuffer *header;            /* the last header payload */
  gboolean have_info;
  guint num_vertices, num_triangles;
  gint fps_n, fps_d;
  guint64 total_frames;
  guint segment_frames;
  OutFormat out_format;

  guint64 expected_offset;      /* where the next record should start */
  gboolean offset_valid;
  gboolean resend_header;       /* push the header before this frame */
  gboolean resyncing;           /* skipping damaged bytes (warned once) */
  guint64 resync_start;
  guint64 index_end;            /* sync points before this are indexed */
  GstClockTime position;        /* first frame of the last packet out
                                 * (object lock) */
};

G_DEFINE_TYPE (GstMeshwaveParse, gst_meshwave_parse, GST_TYPE_BASE_PARSE)
/* Above the decoder (PRIMARY), so that decodebin plugs the parser first. */
GST_ELEMENT_REGISTER_DEFINE (meshwaveparse, "meshwaveparse",
    GST_RANK_PRIMARY + 1, GST_TYPE_MESHWAVE_PARSE)

static GstStaticPadTemplate sink_template = GST_STATIC_PAD_TEMPLATE ("sink",
    GST_PAD_SINK,
    GST_PAD_ALWAYS,
    GST_STATIC_CAPS (GST_MESHWAVE_MEDIA_TYPE));

static GstStaticPadTemplate src_template = GST_STATIC_PAD_TEMPLATE ("src",
    GST_PAD_SRC,
    GST_PAD_ALWAYS,
    GST_STATIC_CAPS (GST_MESHWAVE_CAPS ", parsed = (boolean) true, "
        "stream-format = (string) { packet, mwv }"));

static GstClockTime
frame_time (GstMeshwaveParse * self, guint64 frame)
{
  return gst_mesh_frame_time (self->fps_n, self->fps_d, frame);
}

static void
gst_meshwave_parse_reset (GstMeshwaveParse * self)
{
  gst_buffer_replace (&self->header, NULL);
  self->have_info = FALSE;
  self->num_vertices = self->num_triangles = 0;
  self->fps_n = GST_MESH_FALLBACK_FPS_N;
  self->fps_d = GST_MESH_FALLBACK_FPS_D;
  self->total_frames = 0;
  self->segment_frames = 0;
  self->out_format = OUT_PACKET;
  self->expected_offset = 0;
  self->offset_valid = FALSE;
  self->resend_header = FALSE;
  self->resyncing = FALSE;
  self->resync_start = 0;
  self->index_end = 0;
  self->position = GST_CLOCK_TIME_NONE;
}

static gboolean
gst_meshwave_parse_start (GstBaseParse * parse)
{
  GstMeshwaveParse *self = GST_MESHWAVE_PARSE (parse);

  gst_meshwave_parse_reset (self);
  gst_base_parse_set_min_frame_size (parse, MW_RECORD_OVERHEAD);
  /* Packets do carry their times, but "timing info" makes GstBaseParse
   * bisect the file for its duration, feeding handle_frame from the middle
   * of records; the header gives the duration instead. */
  gst_base_parse_set_has_timing_info (parse, FALSE);
  /* Every packet says which frames it belongs to: nothing to guess. */
  gst_base_parse_set_pts_interpolation (parse, FALSE);
  gst_base_parse_set_infer_ts (parse, FALSE);
  gst_base_parse_set_syncable (parse, TRUE);
  return TRUE;
}

static gboolean
gst_meshwave_parse_stop (GstBaseParse * parse)
{
  gst_meshwave_parse_reset (GST_MESHWAVE_PARSE (parse));
  return TRUE;
}

/* Reads a header payload (a decoder is the only public way to) and updates
 * caps and duration when it differs from the last one. */
static GstFlowReturn
take_header (GstMeshwaveParse * self, const guint8 * payload, gsize size)
{
  GstBaseParse *parse = GST_BASE_PARSE (self);
  mw_decoder_settings ds;
  mw_decoder *dec = NULL;
  mw_stream_info info;
  GstCaps *caps;
  int err;

  if (self->header && gst_buffer_get_size (self->header) == size
      && gst_buffer_memcmp (self->header, 0, payload, size) == 0)
    return GST_FLOW_OK;

  mw_decoder_default_settings (&ds);
  ds.max_vertices = GST_MESH_MAX_VERTICES;
  ds.max_triangles = GST_MESH_MAX_TRIANGLES;
  err = mw_decoder_open (&dec, &ds);
  if (err == MW_OK)
    err = mw_decoder_send_packet (dec, payload, size);
  if (err == MW_OK)
    err = mw_decoder_get_info (dec, &info);
  mw_decoder_close (&dec);

  if (err == MW_EVERSION) {
    GST_ELEMENT_ERROR (self, STREAM, CODEC_NOT_FOUND,
        ("This meshwave stream uses a format version this library does "
            "not read"), ("mw_decoder_send_packet: %s", mw_strerror (err)));
    return GST_FLOW_NOT_SUPPORTED;
  }
  if (err != MW_OK) {
    GST_ELEMENT_WARNING (self, STREAM, DECODE,
        ("Corrupt meshwave header dropped"), ("%s", mw_strerror (err)));
    return GST_BASE_PARSE_FLOW_DROPPED;
  }
  if (info.num_vertices < 1 || info.num_vertices > GST_MESH_MAX_VERTICES
      || info.num_triangles > GST_MESH_MAX_TRIANGLES
      || info.fps_num > G_MAXINT || info.fps_den > G_MAXINT) {
    GST_ELEMENT_ERROR (self, STREAM, FORMAT,
        ("The meshwave stream is too large for the plugin"),
        ("%u vertices, %u triangles, %u/%u fps", info.num_vertices,
            info.num_triangles, info.fps_num, info.fps_den));
    return GST_FLOW_ERROR;
  }

  gst_buffer_replace (&self->header, NULL);
  self->header = gst_buffer_new_memdup (payload, size);
  self->have_info = TRUE;
  self->num_vertices = info.num_vertices;
  self->num_triangles = info.num_triangles;
  self->fps_n = (gint) info.fps_num;
  self->fps_d = (gint) info.fps_den;
  self->total_frames = info.total_frames;
  self->segment_frames = info.segment_frames;

  self->out_format = gst_meshwave_src_wants_mwv (GST_BASE_PARSE_SRC_PAD (self)) ?
      OUT_MWV : OUT_PACKET;
  caps = gst_caps_new_simple (GST_MESHWAVE_MEDIA_TYPE,
      "vertices", G_TYPE_INT, (gint) self->num_vertices,
      "triangles", G_TYPE_INT, (gint) self->num_triangles,
      "framerate", GST_TYPE_FRACTION, self->fps_n, self->fps_d,
      "parsed", G_TYPE_BOOLEAN, TRUE,
      "stream-format", G_TYPE_STRING,
      self->out_format == OUT_MWV ? "mwv" : "packet", NULL);
  gst_meshwave_caps_set_streamheader (caps, payload, size,
      self->out_format == OUT_MWV);
  GST_DEBUG_OBJECT (self, "header: %" GST_PTR_FORMAT ", %" G_GUINT64_FORMAT
      " frames, segments of %u", (gpointer) caps, self->total_frames,
      self->segment_frames);
  gst_mesh_announce_video_stream (GST_BASE_PARSE_SRC_PAD (self));
  if (!gst_pad_set_caps (GST_BASE_PARSE_SRC_PAD (self), caps)) {
    gst_caps_unref (caps);
    return GST_FLOW_NOT_NEGOTIATED;
  }
  gst_caps_unref (caps);

  if (self->total_frames > 0)
    gst_base_parse_set_duration (parse, GST_FORMAT_TIME,
        frame_time (self, self->total_frames), 0);
  return GST_FLOW_OK;
}

/*
 * In pull mode, indexes every segment KEY of the file up front, reading
 * only each record's first bytes, so that a seek anywhere lands on the KEY
 * of its segment. A damaged record stops the scan; what lies beyond is
 * indexed as it is parsed. In push mode the index grows as the stream is
 * parsed, and a seek beyond it starts at the last sync point known.
 */
static void
prescan_index (GstMeshwaveParse * self)
{
  GstPad *sinkpad = GST_BASE_PARSE_SINK_PAD (self);
  gint64 total = -1;
  guint64 off = 0;
  guint keys = 0;

  if (GST_PAD_MODE (sinkpad) != GST_PAD_MODE_PULL
      || !gst_pad_peer_query_duration (sinkpad, GST_FORMAT_BYTES, &total)
      || total <= 0)
    return;

  while (off + MW_RECORD_OVERHEAD <= (guint64) total) {
    GstBuffer *buf = NULL;
    GstMapInfo map;
    mw_packet_info info;
    guint32 len;
    gboolean ok;

    if (gst_pad_pull_range (sinkpad, off, 6 + 64, &buf) != GST_FLOW_OK)
      break;
    gst_buffer_map (buf, &map, GST_MAP_READ);
    ok = map.size >= 6 && map.data[0] == 'M' && map.data[1] == 'W';
    len = ok ? GST_READ_UINT32_LE (map.data + 2) : 0;
    ok = ok && len > 0 && len <= MW_RECORD_MAX_PAYLOAD;
    if (ok && map.size > 6 && map.data[6] == MW_PACKET_KEY
        && mw_packet_probe (map.data + 6, MIN (len, map.size - 6),
            &info) == MW_OK && info.type == MW_PACKET_KEY) {
      gst_base_parse_add_index_entry (GST_BASE_PARSE (self), off,
          frame_time (self, info.first_frame), TRUE, TRUE);
      keys++;
    }
    gst_buffer_unmap (buf, &map);
    gst_buffer_unref (buf);
    if (!ok)
      break;
    off += (guint64) len + MW_RECORD_OVERHEAD;
  }
  self->index_end = off;
  GST_DEBUG_OBJECT (self, "indexed %u segment keys in %" G_GUINT64_FORMAT
      " bytes", keys, off);
}

/* The output buffer for a payload: the payload itself, or the whole
 * record. */
static GstBuffer *
make_output (GstMeshwaveParse * self, GstBuffer * record, gsize payload_size)
{
  if (self->out_format == OUT_MWV)
    return NULL;                /* the record as it is */
  return gst_buffer_copy_region (record, GST_BUFFER_COPY_MEMORY, 6,
      payload_size);
}

static GstFlowReturn
gst_meshwave_parse_handle_frame (GstBaseParse * parse,
    GstBaseParseFrame * frame, gint * skipsize)
{
  GstMeshwaveParse *self = GST_MESHWAVE_PARSE (parse);
  GstMapInfo map;
  const guint8 *payload = NULL;
  size_t psize = 0, consumed = 0;
  mw_packet_info info;
  GstBuffer *out, *meta;
  GstClockTime pts, dur;
  GstFlowReturn ret;
  int err;

  if (!gst_buffer_map (frame->buffer, &map, GST_MAP_READ))
    return GST_FLOW_ERROR;

  err = mw_record_parse (map.data, map.size, &payload, &psize, &consumed);

  if (err == MW_EAGAIN && !GST_BASE_PARSE_DRAINING (parse)) {
    /* Ask for the whole record at once rather than in small steps. */
    if (consumed > map.size && consumed <= G_MAXUINT)
      gst_base_parse_set_min_frame_size (parse, (guint) consumed);
    gst_buffer_unmap (frame->buffer, &map);
    *skipsize = 0;
    return GST_FLOW_OK;
  }
  gst_base_parse_set_min_frame_size (parse, MW_RECORD_OVERHEAD);

  if (err != MW_OK) {
    /* Damaged or cut short: skip to the next 'M' 'W'. */
    gsize i, skip = map.size;

    for (i = 1; i + 1 < map.size; i++) {
      if (map.data[i] == 'M' && map.data[i + 1] == 'W')
        break;
    }
    if (i + 1 < map.size)
      skip = i;
    else if (map.size > 1 && map.data[map.size - 1] == 'M'
        && !GST_BASE_PARSE_DRAINING (parse))
      skip = map.size - 1;
    gst_buffer_unmap (frame->buffer, &map);

    if (!self->resyncing) {
      self->resyncing = TRUE;
      self->resync_start = frame->offset;
      if (err == MW_EAGAIN) {
        GST_ELEMENT_WARNING (self, STREAM, DECODE,
            ("The meshwave stream ends inside a record"),
            ("%" G_GSIZE_FORMAT " bytes at offset %" G_GUINT64_FORMAT
                " dropped", map.size, frame->offset));
      } else {
        GST_ELEMENT_WARNING (self, STREAM, DECODE,
            ("Damaged data in the meshwave stream"),
            ("no valid record at offset %" G_GUINT64_FORMAT
                " (%s); skipping to the next sync bytes", frame->offset,
                mw_strerror (err)));
      }
    }
    GST_LOG_OBJECT (self, "skipping %" G_GSIZE_FORMAT " bytes", skip);
    self->expected_offset = frame->offset + skip;
    *skipsize = (gint) MIN (skip, (gsize) G_MAXINT);
    return GST_FLOW_OK;
  }

  if (self->resyncing) {
    GST_INFO_OBJECT (self, "back in sync at offset %" G_GUINT64_FORMAT
        " after %" G_GUINT64_FORMAT " bytes", frame->offset,
        frame->offset - self->resync_start);
    self->resyncing = FALSE;
  }

  if (mw_packet_probe (payload, psize, &info) != MW_OK) {
    gst_buffer_unmap (frame->buffer, &map);
    GST_ELEMENT_WARNING (self, STREAM, DECODE,
        ("Unknown meshwave packet dropped"),
        ("record at offset %" G_GUINT64_FORMAT " holds no packet this "
            "library knows", frame->offset));
    self->expected_offset = frame->offset + consumed;
    frame->flags |= GST_BASE_PARSE_FRAME_FLAG_DROP;
    return gst_base_parse_finish_frame (parse, frame, (gint) consumed);
  }

  if (info.type == MW_PACKET_HEADER) {
    ret = take_header (self, payload, psize);
    if (ret == GST_BASE_PARSE_FLOW_DROPPED) {
      gst_buffer_unmap (frame->buffer, &map);
      self->expected_offset = frame->offset + consumed;
      frame->flags |= GST_BASE_PARSE_FRAME_FLAG_DROP;
      return gst_base_parse_finish_frame (parse, frame, (gint) consumed);
    }
    if (ret != GST_FLOW_OK) {
      gst_buffer_unmap (frame->buffer, &map);
      return ret;
    }
  }
  gst_buffer_unmap (frame->buffer, &map);

  if (!self->have_info) {
    GST_DEBUG_OBJECT (self, "dropping a record before the header");
    self->expected_offset = frame->offset + consumed;
    frame->flags |= GST_BASE_PARSE_FRAME_FLAG_DROP;
    return gst_base_parse_finish_frame (parse, frame, (gint) consumed);
  }

  /* After a jump (a seek) the decoder may need the header again. */
  if (self->offset_valid && frame->offset != self->expected_offset
      && info.type != MW_PACKET_HEADER)
    self->resend_header = TRUE;
  self->offset_valid = TRUE;
  self->expected_offset = frame->offset + consumed;

  pts = frame_time (self, info.first_frame);
  if (info.type == MW_PACKET_KEY || info.type == MW_PACKET_NODES)
    dur = frame_time (self, info.last_frame + 1) - pts;
  else
    dur = 0;

  out = make_output (self, frame->buffer, psize);
  meta = out ? out : frame->buffer;
  GST_BUFFER_PTS (meta) = pts;
  GST_BUFFER_DTS (meta) = GST_CLOCK_TIME_NONE;
  GST_BUFFER_DURATION (meta) = dur;
  GST_BUFFER_OFFSET (meta) = info.first_frame;
  GST_BUFFER_OFFSET_END (meta) =
      info.type == MW_PACKET_KEY
      || info.type == MW_PACKET_NODES ? info.last_frame + 1 : info.first_frame;
  if (info.type == MW_PACKET_HEADER)
    GST_BUFFER_FLAG_SET (meta, GST_BUFFER_FLAG_HEADER);
  else
    GST_BUFFER_FLAG_UNSET (meta, GST_BUFFER_FLAG_HEADER);
  if (info.sync)
    GST_BUFFER_FLAG_UNSET (meta, GST_BUFFER_FLAG_DELTA_UNIT);
  else
    GST_BUFFER_FLAG_SET (meta, GST_BUFFER_FLAG_DELTA_UNIT);
  if (out) {
    if (GST_BUFFER_FLAG_IS_SET (frame->buffer, GST_BUFFER_FLAG_DISCONT))
      GST_BUFFER_FLAG_SET (out, GST_BUFFER_FLAG_DISCONT);
    frame->out_buffer = out;
  }

  /* Sync points, with their byte offsets, for seeking. Only the first
   * header starts the stream; a repeated one is not a place to seek to. */
  if (frame->offset >= self->index_end && ((info.type == MW_PACKET_HEADER
              && frame->offset == 0) || info.type == MW_PACKET_KEY)) {
    gst_base_parse_add_index_entry (parse, frame->offset, pts, TRUE, TRUE);
    self->index_end = frame->offset + 1;
  }
  if (info.type == MW_PACKET_HEADER && frame->offset == 0
      && self->index_end <= 1)
    prescan_index (self);

  GST_LOG_OBJECT (self, "record at %" G_GUINT64_FORMAT ": type %d, segment "
      "%u, frames %" G_GUINT64_FORMAT "-%" G_GUINT64_FORMAT, frame->offset,
      info.type, info.segment, info.first_frame, info.last_frame);

  return gst_base_parse_finish_frame (parse, frame, (gint) consumed);
}

static GstFlowReturn
gst_meshwave_parse_pre_push_frame (GstBaseParse * parse,
    GstBaseParseFrame * frame)
{
  GstMeshwaveParse *self = GST_MESHWAVE_PARSE (parse);
  GstBuffer *hdr;
  gboolean jumped = self->resend_header;

  /* The position is where the packets have got to, not where the long
   * supports of their coefficients reach (PTS + DURATION). */
  if (!GST_BUFFER_FLAG_IS_SET (frame->buffer, GST_BUFFER_FLAG_HEADER)
      && GST_BUFFER_PTS_IS_VALID (frame->buffer)) {
    GST_OBJECT_LOCK (self);
    if (jumped || !GST_CLOCK_TIME_IS_VALID (self->position)
        || GST_BUFFER_PTS (frame->buffer) > self->position)
      self->position = GST_BUFFER_PTS (frame->buffer);
    GST_OBJECT_UNLOCK (self);
  }

  if (!self->resend_header || self->header == NULL)
    return GST_FLOW_OK;
  self->resend_header = FALSE;

  /* Pending events (the new segment) are out by now: the header goes
   * right before this frame. */
  if (self->out_format == OUT_MWV) {
    gsize size = gst_buffer_get_size (self->header);
    GstMapInfo in, map;

    hdr = gst_buffer_new_allocate (NULL, size + MW_RECORD_OVERHEAD, NULL);
    gst_buffer_map (self->header, &in, GST_MAP_READ);
    gst_buffer_map (hdr, &map, GST_MAP_WRITE);
    mw_record_write (map.data, in.data, size);
    gst_buffer_unmap (hdr, &map);
    gst_buffer_unmap (self->header, &in);
  } else {
    hdr = gst_buffer_copy (self->header);
  }
  GST_BUFFER_PTS (hdr) = GST_BUFFER_PTS (frame->buffer);
  GST_BUFFER_DURATION (hdr) = 0;
  GST_BUFFER_OFFSET (hdr) = 0;
  GST_BUFFER_OFFSET_END (hdr) = 0;
  GST_BUFFER_FLAG_SET (hdr, GST_BUFFER_FLAG_HEADER | GST_BUFFER_FLAG_DISCONT);
  if (frame->buffer && gst_buffer_is_writable (frame->buffer))
    GST_BUFFER_FLAG_UNSET (frame->buffer, GST_BUFFER_FLAG_DISCONT);
  GST_DEBUG_OBJECT (self, "pushing the header again before %" GST_TIME_FORMAT,
      GST_TIME_ARGS (GST_BUFFER_PTS (hdr)));
  return gst_pad_push (GST_BASE_PARSE_SRC_PAD (self), hdr);
}

/* Time seeks go to the sync point before the target, and keep the target
 * as the segment start: an accurate seek through the index. */
static gboolean
gst_meshwave_parse_src_event (GstBaseParse * parse, GstEvent * event)
{
  GstMeshwaveParse *self = GST_MESHWAVE_PARSE (parse);

  if (gst_mesh_refuse_reverse_seek (GST_OBJECT (parse), event))
    return FALSE;
  /* KEY_UNIT: the segment starts at a segment's KEY. */
  if (self->have_info)
    event = gst_mesh_snap_seek (event, self->fps_n, self->fps_d,
        self->segment_frames);
  if (GST_EVENT_TYPE (event) == GST_EVENT_SEEK) {
    gdouble rate;
    GstFormat format;
    GstSeekFlags flags;
    GstSeekType start_type, stop_type;
    gint64 start, stop;

    gst_event_parse_seek (event, &rate, &format, &flags, &start_type, &start,
        &stop_type, &stop);
    if ((format == GST_FORMAT_TIME || format == GST_FORMAT_DEFAULT)
        && !(flags & GST_SEEK_FLAG_ACCURATE))
      event = gst_mesh_seek_with (event, flags | GST_SEEK_FLAG_ACCURATE, start);
  }
  return GST_BASE_PARSE_CLASS (gst_meshwave_parse_parent_class)->src_event
      (parse, event);
}

static gboolean
gst_meshwave_parse_src_query (GstBaseParse * parse, GstQuery * query)
{
  GstMeshwaveParse *self = GST_MESHWAVE_PARSE (parse);

  if (GST_QUERY_TYPE (query) == GST_QUERY_POSITION) {
    GstFormat fmt;
    GstClockTime pos;

    gst_query_parse_position (query, &fmt, NULL);
    GST_OBJECT_LOCK (self);
    pos = self->position;
    if (GST_CLOCK_TIME_IS_VALID (pos))
      pos = gst_segment_to_stream_time (&parse->segment, GST_FORMAT_TIME, pos);
    GST_OBJECT_UNLOCK (self);
    if (fmt == GST_FORMAT_TIME && GST_CLOCK_TIME_IS_VALID (pos)) {
      /* An upstream that talks time knows better. */
      if (gst_pad_peer_query (GST_BASE_PARSE_SINK_PAD (parse), query))
        return TRUE;
      gst_query_set_position (query, fmt, pos);
      return TRUE;
    }
  }
  return GST_BASE_PARSE_CLASS (gst_meshwave_parse_parent_class)->src_query
      (parse, query);
}

/* Frames (DEFAULT) and time convert through the frame rate. */
static gboolean
gst_meshwave_parse_convert (GstBaseParse * parse, GstFormat src_format,
    gint64 src_value, GstFormat dest_format, gint64 * dest_value)
{
  GstMeshwaveParse *self = GST_MESHWAVE_PARSE (parse);

  if (self->have_info && src_value >= 0) {
    if (src_format == GST_FORMAT_DEFAULT && dest_format == GST_FORMAT_TIME) {
      *dest_value = frame_time (self, src_value);
      return TRUE;
    }
    if (src_format == GST_FORMAT_TIME && dest_format == GST_FORMAT_DEFAULT) {
      *dest_value = gst_util_uint64_scale (src_value, self->fps_n,
          GST_SECOND * (guint64) self->fps_d);
      return TRUE;
    }
  }
  return gst_base_parse_convert_default (parse, src_format, src_value,
      dest_format, dest_value);
}

static void
gst_meshwave_parse_finalize (GObject * object)
{
  GstMeshwaveParse *self = GST_MESHWAVE_PARSE (object);

  gst_buffer_replace (&self->header, NULL);
  G_OBJECT_CLASS (gst_meshwave_parse_parent_class)->finalize (object);
}

static void
gst_meshwave_parse_class_init (GstMeshwaveParseClass * klass)
{
  GObjectClass *gobject_class = G_OBJECT_CLASS (klass);
  GstElementClass *element_class = GST_ELEMENT_CLASS (klass);
  GstBaseParseClass *parse_class = GST_BASE_PARSE_CLASS (klass);

  GST_DEBUG_CATEGORY_INIT (gst_meshwave_parse_debug, "meshwaveparse", 0,
      "meshwave stream parser");

  gobject_class->finalize = gst_meshwave_parse_finalize;

  parse_class->start = GST_DEBUG_FUNCPTR (gst_meshwave_parse_start);
  parse_class->stop = GST_DEBUG_FUNCPTR (gst_meshwave_parse_stop);
  parse_class->handle_frame =
      GST_DEBUG_FUNCPTR (gst_meshwave_parse_handle_frame);
  parse_class->pre_push_frame =
      GST_DEBUG_FUNCPTR (gst_meshwave_parse_pre_push_frame);
  parse_class->src_event = GST_DEBUG_FUNCPTR (gst_meshwave_parse_src_event);
  parse_class->src_query = GST_DEBUG_FUNCPTR (gst_meshwave_parse_src_query);
  parse_class->convert = GST_DEBUG_FUNCPTR (gst_meshwave_parse_convert);

  gst_element_class_add_static_pad_template (element_class, &sink_template);
  gst_element_class_add_static_pad_template (element_class, &src_template);
  gst_element_class_set_static_metadata (element_class,
      "meshwave stream parser", "Codec/Parser/Mesh",
      "Splits a .mwv stream into meshwave packets, with timestamps and "
      "sync points", "meshwave developers");
}

static void
gst_meshwave_parse_init (GstMeshwaveParse * self)
{
  gst_meshwave_parse_reset (self);
}

/* ---- typefinder ---- */

static void
meshwave_type_find (GstTypeFind * tf, gpointer unused)
{
  /* 'M' 'W', length, then the header type (0) and the magic. */
  const guint8 *d = gst_type_find_peek (tf, 0, 6 + 1 + MWV_MAGIC_LEN);
  guint32 len;

  if (d == NULL || d[0] != 'M' || d[1] != 'W' || d[6] != MW_PACKET_HEADER
      || memcmp (d + 7, MWV_MAGIC, MWV_MAGIC_LEN) != 0)
    return;
  len = GST_READ_UINT32_LE (d + 2);
  if (len < 1 + MWV_MAGIC_LEN || len > MW_RECORD_MAX_PAYLOAD)
    return;
  gst_type_find_suggest_empty_simple (tf, GST_TYPE_FIND_MAXIMUM,
      GST_MESHWAVE_MEDIA_TYPE);
}

static GstStaticCaps meshwave_caps = GST_STATIC_CAPS (GST_MESHWAVE_MEDIA_TYPE);

GST_TYPE_FIND_REGISTER_DEFINE (meshwave, GST_MESHWAVE_MEDIA_TYPE,
    GST_RANK_PRIMARY, meshwave_type_find, "mwv",
    gst_static_caps_get (&meshwave_caps), NULL, NULL)
