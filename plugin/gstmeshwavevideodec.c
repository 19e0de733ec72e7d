/**
 * SECTION:element-meshwavevideodec
 * @title: meshwavevideodec
 * @see_also: meshwavedec, meshrender, meshwaveparse
 *
 * meshwavevideodec is meshwavedec followed by meshrender in one bin: it
 * takes a meshwave stream and gives video. It exists for decodebin3, and
 * so for playbin3, which plug a single decoder per stream and expose what
 * it gives: meshwavedec alone would hand raw meshes to the video sink.
 * Its rank is above meshwavedec's, so decodebin and playbin plug it too;
 * inside a decodebin whose `caps` exclude video (`decodebin
 * caps=model/x-raw-mesh`) it refuses to start, so that decodebin plugs
 * meshwavedec and stops at the meshes. Pipelines that set the decoder's or the renderer's
 * properties use the two elements.
 *
 * ## Example launch line
 * |[
 * gst-launch-1.0 filesrc location=cloth.mwv ! meshwaveparse ! \
 *     meshwavevideodec ! videoconvert ! autovideosink
 * ]| Plays a .mwv file with the renderer's default camera.
 */
#ifdef HAVE_CONFIG_H
#include "config.h"
#endif

#include <gst/gst.h>

#include "gstmeshcommon.h"
#include "gstmeshelements.h"

GST_DEBUG_CATEGORY_STATIC (gst_meshwave_video_dec_debug);
#define GST_CAT_DEFAULT gst_meshwave_video_dec_debug

#define GST_TYPE_MESHWAVE_VIDEO_DEC (gst_meshwave_video_dec_get_type ())
G_DECLARE_FINAL_TYPE (GstMeshwaveVideoDec, gst_meshwave_video_dec, GST,
    MESHWAVE_VIDEO_DEC, GstBin)

struct _GstMeshwaveVideoDec
{
  GstBin parent;
};

G_DEFINE_TYPE (GstMeshwaveVideoDec, gst_meshwave_video_dec, GST_TYPE_BIN)
/* Above meshwavedec (PRIMARY): decodebin3 takes the first decoder by rank. */
GST_ELEMENT_REGISTER_DEFINE (meshwavevideodec, "meshwavevideodec",
    GST_RANK_PRIMARY + 1, GST_TYPE_MESHWAVE_VIDEO_DEC)

static GstStaticPadTemplate sink_template = GST_STATIC_PAD_TEMPLATE ("sink",
    GST_PAD_SINK, GST_PAD_ALWAYS, GST_STATIC_CAPS (GST_MESHWAVE_CAPS));

static GstStaticPadTemplate src_template = GST_STATIC_PAD_TEMPLATE ("src",
    GST_PAD_SRC, GST_PAD_ALWAYS, GST_STATIC_CAPS ("video/x-raw"));

/* Adds factory's element to self and ghosts its pad called name; NULL when
 * the element is missing (the plugin was built without it). */
static GstElement *
add_child (GstMeshwaveVideoDec * self, const gchar * factory,
    const gchar * pad_name, GstStaticPadTemplate * templ)
{
  GstElement *child = gst_element_factory_make (factory, NULL);
  GstPad *pad, *ghost;

  if (child == NULL)
    return NULL;
  gst_bin_add (GST_BIN (self), child);
  pad = gst_element_get_static_pad (child, pad_name);
  ghost = gst_ghost_pad_new_from_template (pad_name, pad,
      gst_static_pad_template_get (templ));
  gst_object_unref (pad);
  gst_element_add_pad (GST_ELEMENT (self), ghost);
  return child;
}

static void
gst_meshwave_video_dec_init (GstMeshwaveVideoDec * self)
{
  GstElement *dec = add_child (self, "meshwavedec", "sink", &sink_template);
  GstElement *render = add_child (self, "meshrender", "src", &src_template);

  if (dec == NULL || render == NULL || !gst_element_link (dec, render))
    GST_ERROR_OBJECT (self, "cannot build meshwavedec ! meshrender");
}

/* TRUE when an enclosing decodebin was asked for caps that video cannot
 * meet (caps=model/x-raw-mesh): then decodebin must plug meshwavedec. */
static gboolean
ancestor_refuses_video (GstElement * element)
{
  GstObject *parent = gst_object_get_parent (GST_OBJECT (element));
  GstCaps *video = gst_caps_new_empty_simple ("video/x-raw");
  gboolean refuses = FALSE;

  while (parent != NULL && !refuses) {
    GParamSpec *spec = g_object_class_find_property
        (G_OBJECT_GET_CLASS (parent), "caps");
    GstObject *next;

    if (spec != NULL && spec->value_type == GST_TYPE_CAPS) {
      GstCaps *wanted = NULL;

      g_object_get (parent, "caps", &wanted, NULL);
      refuses = wanted != NULL && !gst_caps_can_intersect (wanted, video);
      gst_clear_caps (&wanted);
    }
    next = gst_object_get_parent (parent);
    gst_object_unref (parent);
    parent = next;
  }
  gst_clear_object (&parent);
  gst_caps_unref (video);
  return refuses;
}

static GstStateChangeReturn
gst_meshwave_video_dec_change_state (GstElement * element,
    GstStateChange transition)
{
  /* decodebin tries the next factory when one fails to reach READY. */
  if (transition == GST_STATE_CHANGE_NULL_TO_READY
      && ancestor_refuses_video (element)) {
    GST_DEBUG_OBJECT (element, "the decodebin above wants no video");
    return GST_STATE_CHANGE_FAILURE;
  }
  return GST_ELEMENT_CLASS (gst_meshwave_video_dec_parent_class)->change_state
      (element, transition);
}

static void
gst_meshwave_video_dec_class_init (GstMeshwaveVideoDecClass * klass)
{
  GstElementClass *element_class = GST_ELEMENT_CLASS (klass);

  GST_DEBUG_CATEGORY_INIT (gst_meshwave_video_dec_debug, "meshwavevideodec",
      0, "meshwave to video decoder bin");
  element_class->change_state =
      GST_DEBUG_FUNCPTR (gst_meshwave_video_dec_change_state);
  gst_element_class_add_static_pad_template (element_class, &sink_template);
  gst_element_class_add_static_pad_template (element_class, &src_template);
  gst_element_class_set_static_metadata (element_class,
      "meshwave to video decoder", "Codec/Decoder/Video",
      "Decodes a meshwave stream and renders it to video "
      "(meshwavedec ! meshrender)", "meshwave developers");
}
