/* The meshwave plugin: registers every element (one per gst<name>.c). */
#ifdef HAVE_CONFIG_H
#include "config.h"
#endif

#include <gst/gst.h>

#include "gstmeshelements.h"

static gboolean
plugin_init (GstPlugin * plugin)
{
  gboolean ok = FALSE;

  ok |= GST_ELEMENT_REGISTER (meshtestsrc, plugin);
  ok |= GST_ELEMENT_REGISTER (meshcacheparse, plugin);
  ok |= GST_TYPE_FIND_REGISTER (pc2, plugin);
  ok |= GST_TYPE_FIND_REGISTER (mdd, plugin);
  ok |= GST_ELEMENT_REGISTER (objparse, plugin);
  ok |= GST_ELEMENT_REGISTER (meshcacheenc, plugin);
#ifdef HAVE_MESHWAVE_CODEC_ELEMENTS
  ok |= GST_ELEMENT_REGISTER (meshwaveenc, plugin);
  ok |= GST_ELEMENT_REGISTER (meshwavedec, plugin);
  ok |= GST_ELEMENT_REGISTER (meshwaveparse, plugin);
  ok |= GST_TYPE_FIND_REGISTER (meshwave, plugin);
#endif
#ifdef HAVE_MESHWAVE_RTP
  ok |= GST_ELEMENT_REGISTER (rtpmeshwavepay, plugin);
  ok |= GST_ELEMENT_REGISTER (rtpmeshwavedepay, plugin);
#endif
#ifdef HAVE_MESHRENDER
  ok |= GST_ELEMENT_REGISTER (meshrender, plugin);
#ifdef HAVE_MESHWAVE_CODEC_ELEMENTS
  ok |= GST_ELEMENT_REGISTER (meshwavevideodec, plugin);
#endif
#endif

  return ok;
}

GST_PLUGIN_DEFINE (GST_VERSION_MAJOR, GST_VERSION_MINOR, meshwave,
    "Streaming wavelet compression of animated meshes",
    plugin_init, PACKAGE_VERSION, "BSD", "meshwave", "https://meshwave.invalid")
