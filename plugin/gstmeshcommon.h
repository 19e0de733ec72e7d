/*
 * What the meshwave elements share: the media types and the way the
 * topology travels.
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

/* Raw mesh caps with these counts and rate. */
GstCaps *gst_mesh_raw_caps_new (guint num_vertices, guint num_triangles,
    gint fps_n, gint fps_d);

/* The stream-format a model/x-meshwave source pad should produce: TRUE for
 * "mwv" when downstream takes anything (a file) or asks for it, FALSE for
 * "packet" when it asks for that or does not say. */
gboolean gst_meshwave_src_wants_mwv (GstPad * srcpad);

/* The identifier RTP gives a stream header (doc/rtp.md §3): the low 24
 * bits of its CRC-32. */
guint32 gst_meshwave_header_ident (GstBuffer * header);

G_END_DECLS

#endif
