/*
 * What the meshwave elements share: the media types and the way the
 * topology travels, and small helpers each element would otherwise write
 * again (frame times, the rate fallback, the RTP header ident, properties
 * and counters kept in fields).
 *
 * Raw frames are model/x-raw-mesh: one buffer is one frame of 3 * vertices
 * float32 (x, y, z per vertex, little-endian). The topology (3 * triangles
 * guint32 indices) can be megabytes, so it never goes into caps, which
 * gst-launch-1.0 -v prints. It travels as a sticky custom downstream event,
 * "meshwave-topology", sent after CAPS and before the first buffer, and again
 * whenever it changes. Caps carry the counts, so negotiation can still refuse
 * a mismatch, and the event carries the indices.
 *
 * Compressed data is model/x-meshwave: one buffer is one packet; the header
 * packet, in-band, carries the topology. The field stream-format says how:
 * "packet" is the bare packet (what RTP carries), "mwv" the whole .mwv
 * record around it (sync, length, CRC), so that buffers concatenated by a
 * filesink make a valid file.
 */
#ifndef GST_MESH_COMMON_H
#define GST_MESH_COMMON_H

#include <gst/gst.h>

G_BEGIN_DECLS

#define GST_MESH_MAX_VERTICES (1 << 24)
#define GST_MESH_MAX_TRIANGLES (1 << 25)

#define GST_MESH_RAW_MEDIA_TYPE "model/x-raw-mesh"
#define GST_MESHWAVE_MEDIA_TYPE "model/x-meshwave"

#define GST_MESH_RAW_CAPS                                   \
  GST_MESH_RAW_MEDIA_TYPE ", format = (string) F32LE, "     \
  "vertices = (int) [ 1, 16777216 ], "                      \
  "triangles = (int) [ 0, 33554432 ], "                     \
  "framerate = (fraction) [ 0/1, MAX ]"

#define GST_MESHWAVE_CAPS                                   \
  GST_MESHWAVE_MEDIA_TYPE ", "                              \
  "vertices = (int) [ 1, 16777216 ], "                      \
  "triangles = (int) [ 0, 33554432 ], "                     \
  "framerate = (fraction) [ 0/1, MAX ]"

#define GST_MESH_TOPOLOGY_EVENT_NAME "meshwave-topology"

/* A frame rate of 0/1 (unknown or variable) stands for this one wherever a
 * time must be computed or a stream header written. */
#define GST_MESH_FALLBACK_FPS_N 25
#define GST_MESH_FALLBACK_FPS_D 1

/* Replaces a rate whose *fps_n is not positive by the fallback. */
void gst_mesh_rate_or_fallback (gint * fps_n, gint * fps_d);

/* The time of frame (counted from 0) at fps_n / fps_d; fps_n > 0. */
GstClockTime gst_mesh_frame_time (gint fps_n, gint fps_d, guint64 frame);

/* The frames that duration covers at fps_n / fps_d, rounded; fps_n > 0. */
guint64 gst_mesh_time_frames (gint fps_n, gint fps_d, GstClockTime duration);

/* A sticky event carrying the triangle list; triangles is copied. */
GstEvent *gst_mesh_topology_event_new (guint num_vertices,
    const guint32 * triangles, guint num_triangles);

/* TRUE if event is a topology event; then *num_vertices, *num_triangles and
 * *triangles (a new reference to a buffer of 3 * num_triangles guint32) are set. */
gboolean gst_mesh_topology_event_parse (GstEvent * event, guint * num_vertices,
    guint * num_triangles, GstBuffer ** triangles);

/* Reads vertices, triangles and framerate from raw or compressed caps. */
gboolean gst_mesh_caps_parse (const GstCaps * caps, guint * num_vertices,
    guint * num_triangles, gint * fps_n, gint * fps_d);

/* Posts a NEGOTIATION error from element that names caps it cannot use. */
void gst_mesh_post_caps_error (GstElement * element, const GstCaps * caps);

/* Raw mesh caps with these counts and rate. */
GstCaps *gst_mesh_raw_caps_new (guint num_vertices, guint num_triangles,
    gint fps_n, gint fps_d);

/* The stream-format a model/x-meshwave source pad should produce: TRUE for
 * "mwv" whenever downstream accepts it (a file, a tee, a decoder), FALSE for
 * "packet" only when downstream refuses "mwv". Stored output is thus always a
 * valid .mwv stream. */
gboolean gst_meshwave_src_wants_mwv (GstPad * srcpad);

/* TRUE, and event unreffed, when event is a seek with a negative rate: the
 * parsers cannot play backwards (frames depend on those before them in a
 * segment), and refusing says so instead of an EOS with no frame. */
gboolean gst_mesh_refuse_reverse_seek (GstObject * parser, GstEvent * event);

/* Before a parser's first caps on srcpad: when the stream-start there has
 * no stream or one of unknown type, pushes it again with a stream of type
 * VIDEO, and a stream collection of that stream. decodebin3 (and so
 * playbin3) exposes only the audio, video and text streams it selects, and
 * parsebin types a stream from its caps' name: model/ would be unknown,
 * never selected. Meshes are meant to be seen, through meshrender, so the
 * parsers announce them as video, as a demuxer announces its streams. */
void gst_mesh_announce_video_stream (GstPad * srcpad);

/* seek again (seek unreffed), with flags and start in place of its own,
 * and its seqnum: the seek an element passes on for one it was given. */
GstEvent *gst_mesh_seek_with (GstEvent * seek, GstSeekFlags flags,
    gint64 start);

/* event itself, or, for a KEY_UNIT seek in TIME or DEFAULT format, a
 * copy (event unreffed) whose start is the sync point before it (or after
 * it with SNAP_AFTER, the nearest with SNAP_NEAREST; GstSeekFlags), the
 * stream having one every unit_frames frames at fps_n / fps_d, and which is
 * ACCURATE, so that the segment starts there. */
GstEvent *gst_mesh_snap_seek (GstEvent * event, gint fps_n, gint fps_d,
    guint64 unit_frames);

/* The largest header packet put into caps as streamheader: caps are
 * printed (gst-launch-1.0 -v) and copied, and a header carries the
 * topology, which can be megabytes. 64 KiB holds the header of a mesh of
 * some 16 000 triangles (the cow's, 5804 triangles, is 22 833 bytes). */
#define GST_MESHWAVE_MAX_STREAMHEADER (64 * 1024)

/* Sets "streamheader" in caps (writable) to the header packet, as the
 * Vorbis, Theora and FLAC elements do, so that multifilesink starts every
 * file and tcpserversink every client with it: payload of size bytes,
 * wrapped in its record when records is TRUE (stream-format=mwv). Does
 * nothing when the packet is larger than GST_MESHWAVE_MAX_STREAMHEADER. */
void gst_meshwave_caps_set_streamheader (GstCaps * caps,
    const guint8 * payload, gsize size, gboolean records);

/* The identifier RTP gives a stream header (doc/rtp.md §3): the low 24
 * bits of its CRC-32. */
guint32 gst_meshwave_header_ident (GstBuffer * header);

/* A property that only stores a field of the instance, read and written
 * under the object lock; its GValue type says the field's C type (boolean,
 * int, uint, uint64, float, double, enum as gint, string as gchar *, a
 * fraction as two gints, numerator first). */
typedef struct
{
  guint prop_id;
  gsize offset;
} GstMeshField;

/* Makes klass's set_property and get_property serve fields (static
 * storage, ended by { 0 }). An element with other properties sets its own
 * functions after this and calls the two below for the rest. */
void gst_mesh_class_install_fields (GObjectClass * klass,
    const GstMeshField * fields);
void gst_mesh_field_set_property (GObject * object, guint prop_id,
    const GValue * value, GParamSpec * pspec);
void gst_mesh_field_get_property (GObject * object, guint prop_id,
    GValue * value, GParamSpec * pspec);

/* A guint64 counter of the instance, kept under the object lock. */
typedef struct
{
  const gchar *name;
  gsize offset;
} GstMeshCounter;

/* Installs the read-only property "meshwave-stats" as prop_id: the
 * counters (static storage, ended by { NULL }) in a structure called
 * name. Needs gst_mesh_class_install_fields first (with the fields, or
 * none); blurb describes the property. */
void gst_mesh_class_install_counters (GObjectClass * klass, guint prop_id,
    const gchar * name, const gchar * blurb, const GstMeshCounter * counters);

/* Sets every counter of object to 0. */
void gst_mesh_counters_reset (GstObject * object);

/* Adds n to the counter at *counter, a field of object. */
void gst_mesh_counter_add (GstObject * object, guint64 * counter, guint64 n);

G_END_DECLS

#endif
