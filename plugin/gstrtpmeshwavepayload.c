/* The X-MESHWAVE payload header and the reassembly of fragments (see the
 * header). A piece is appended only when it continues the packet being
 * rebuilt exactly (same identifier and type, the next offset); anything
 * else drops that packet and skips its remaining pieces, counted once. */
#include <string.h>

#include "meshwave/meshwave.h"

#include "gstrtpmeshwavepayload.h"

void
gst_rtp_meshwave_phdr_write (guint8 * h, const GstRtpMeshwavePhdr * ph)
{
  h[0] = (ph->ident >> 16) & 0xff;
  h[1] = (ph->ident >> 8) & 0xff;
  h[2] = ph->ident & 0xff;
  h[3] = (guint8) (((guint) ph->frag << 6) | ((ph->type & 3) << 4));
  h[4] = (ph->offset >> 24) & 0xff;
  h[5] = (ph->offset >> 16) & 0xff;
  h[6] = (ph->offset >> 8) & 0xff;
  h[7] = ph->offset & 0xff;
}

void
gst_rtp_meshwave_phdr_read (const guint8 * h, GstRtpMeshwavePhdr * ph)
{
  ph->ident = ((guint32) h[0] << 16) | ((guint32) h[1] << 8) | h[2];
  ph->frag = (GstRtpMeshwaveFrag) (h[3] >> 6);
  ph->type = (h[3] >> 4) & 3;
  ph->offset = ((guint32) h[4] << 24) | ((guint32) h[5] << 16)
      | ((guint32) h[6] << 8) | h[7];
}

void
gst_rtp_meshwave_reasm_init (GstRtpMeshwaveReasm * r, gsize max_bytes)
{
  memset (r, 0, sizeof (*r));
  r->max_bytes = max_bytes;
}

static void
free_data (GstRtpMeshwaveReasm * r)
{
  g_free (r->data);
  r->data = NULL;
  r->len = r->cap = 0;
  r->in_packet = FALSE;
}

void
gst_rtp_meshwave_reasm_clear (GstRtpMeshwaveReasm * r)
{
  g_free (r->data);
  gst_rtp_meshwave_reasm_init (r, r->max_bytes);
}

void
gst_rtp_meshwave_reasm_set_max_bytes (GstRtpMeshwaveReasm * r,
    gsize max_bytes)
{
  r->max_bytes = max_bytes;
}

/* Forgets the packet being rebuilt; it is counted when it was broken off
 * by a loss. */
static void
reset (GstRtpMeshwaveReasm * r, gboolean lost, GstRtpMeshwaveReasmResult * res)
{
  gboolean broken = r->in_packet && lost;

  if (broken)
    res->incomplete++;
  /* A broken packet's remaining pieces are skipped without counting. */
  r->skipping = broken;
  if (broken)
    r->lost = TRUE;
  free_data (r);
}

void
gst_rtp_meshwave_reasm_lost (GstRtpMeshwaveReasm * r,
    GstRtpMeshwaveReasmResult * res)
{
  reset (r, TRUE, res);
  r->lost = TRUE;
}

/* Gives up the packet being rebuilt because it would pass the bound. */
static void
drop_over_limit (GstRtpMeshwaveReasm * r, GstRtpMeshwaveReasmResult * res)
{
  free_data (r);
  r->skipping = TRUE;
  r->lost = TRUE;
  res->over_limit++;
}

/* Appends n bytes, growing by doubling but never past max_bytes. FALSE
 * (nothing appended) when the packet would not fit. */
static gboolean
append (GstRtpMeshwaveReasm * r, const guint8 * p, gsize n)
{
  gsize need = r->len + n;

  if (need > r->max_bytes)
    return FALSE;
  if (need > r->cap) {
    gsize cap = MIN (MAX (need, r->cap * 2), r->max_bytes);

    r->data = g_realloc (r->data, cap);
    r->cap = cap;
  }
  memcpy (r->data + r->len, p, n);
  r->len = need;
  return TRUE;
}

/* Hands out the packet in r->data; the memory goes with it. */
static void
take_packet (GstRtpMeshwaveReasm * r, GstRtpMeshwaveReasmResult * res)
{
  res->packet = g_realloc (r->data, MAX (r->len, 1));
  res->size = r->len;
  res->ident = r->ident;
  res->type = r->type;
  res->lost = r->lost;
  r->data = NULL;
  r->len = r->cap = 0;
  r->in_packet = FALSE;
  r->lost = FALSE;
}

void
gst_rtp_meshwave_reasm_push (GstRtpMeshwaveReasm * r, const guint8 * payload,
    gsize len, gboolean discont, GstRtpMeshwaveReasmResult * res)
{
  GstRtpMeshwavePhdr ph;
  const guint8 *body;
  gsize n;

  memset (res, 0, sizeof (*res));
  if (discont)
    gst_rtp_meshwave_reasm_lost (r, res);
  if (len < GST_RTP_MESHWAVE_PHDR_SIZE + 1) {
    res->bad = TRUE;
    return;
  }
  gst_rtp_meshwave_phdr_read (payload, &ph);
  body = payload + GST_RTP_MESHWAVE_PHDR_SIZE;
  n = len - GST_RTP_MESHWAVE_PHDR_SIZE;

  if (ph.frag == GST_RTP_MESHWAVE_FRAG_NONE
      || ph.frag == GST_RTP_MESHWAVE_FRAG_START) {
    reset (r, TRUE, res);
    r->skipping = FALSE;
    if (ph.offset != 0) {
      res->bad = TRUE;
      return;
    }
    r->ident = ph.ident;
    r->type = ph.type;
    r->in_packet = TRUE;
  } else if (!r->in_packet || ph.ident != r->ident || ph.type != r->type
      || ph.offset != r->len || r->len + n > MW_RECORD_MAX_PAYLOAD) {
    /* The start or a piece of this packet is missing: skip the rest of it,
     * counted once. */
    if (r->in_packet)
      reset (r, TRUE, res);
    else if (!r->skipping)
      res->incomplete++;
    r->skipping = TRUE;
    res->header_gap = ph.type == MW_PACKET_HEADER;
    res->ident = ph.ident;
    return;
  }

  if (!append (r, body, n)) {
    drop_over_limit (r, res);
    return;
  }
  if (ph.frag == GST_RTP_MESHWAVE_FRAG_NONE
      || ph.frag == GST_RTP_MESHWAVE_FRAG_END)
    take_packet (r, res);
}

gsize
gst_rtp_meshwave_reasm_held (const GstRtpMeshwaveReasm * r)
{
  return r->cap;
}
