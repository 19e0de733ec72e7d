/*
 * meshrender pipeline tests: frames are rendered offscreen (appsrc !
 * meshrender ! appsink, DISPLAY unset) and compared with reference PNGs in
 * tests/render/ref by PSNR, never byte for byte, so that another Mesa or CPU
 * may differ by rounding. PSNR_THRESHOLD_DB is the bar.
 *
 *   test_render CASE        runs one case (see the table at the end)
 *   test_render --bench     prints render speed at 640x480 (no pass/fail)
 *   test_render --dump      writes a few 640x480 frames to look at
 *
 * A failed comparison writes NAME-actual.png and NAME-diff.png (differences
 * amplified 4x) into the build directory and prints their paths.
 * Regenerating the references is deliberate:
 *   MESHWAVE_UPDATE_REFERENCES=1 meson test -C build --suite render
 * writes them into the source tree; without the variable the tests only
 * compare. Look at the new PNGs before committing them.
 */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include <gst/gst.h>
#include <gst/app/gstappsink.h>
#include <gst/app/gstappsrc.h>
#include <gst/video/video.h>

#include "gstmeshcommon.h"
#include "meshwave/meshwave.h"
#include "meshwave/meshio.h"
#include "meshwave/simulate.h"

#include "../check.h"

#define PSNR_THRESHOLD_DB 40.0
#define PULL_TIMEOUT (60 * GST_SECOND)
#define SMALL_CAPS "video/x-raw,format=RGBA,width=160,height=120"
/* Tests that count "mesh pixels" use a black background. */
#define BLACK "background-color=0xff000000"

/* ------------------------------------------------------------------------ */
/* Meshes */

typedef struct
{
  guint nv, nt;
  float *xyz;
  guint32 *tri;
} Mesh;

static Mesh
mesh_alloc (guint nv, guint nt)
{
  Mesh m = { nv, nt, g_new0 (float, 3 * (gsize) nv),
    g_new0 (guint32, 3 * (gsize) MAX (nt, 1))
  };
  return m;
}

static void
mesh_free (Mesh * m)
{
  g_free (m->xyz);
  g_free (m->tri);
  memset (m, 0, sizeof (*m));
}

/* A (nu x nv) grid of quads, wrapped in u and/or v, as triangles. */
static void
grid_triangles (Mesh * m, guint nu, guint nv, gboolean wrap_u, gboolean wrap_v)
{
  guint cu = wrap_u ? nu : nu - 1, cv = wrap_v ? nv : nv - 1, i, j, t = 0;

  for (j = 0; j < cv; j++)
    for (i = 0; i < cu; i++) {
      guint a = j * nu + i, b = j * nu + (i + 1) % nu;
      guint c = ((j + 1) % nv) * nu + i, d = ((j + 1) % nv) * nu + (i + 1) % nu;
      guint32 *o = m->tri + 6 * (gsize) t++;
      o[0] = a;
      o[1] = b;
      o[2] = d;
      o[3] = a;
      o[4] = d;
      o[5] = c;
    }
  m->nt = 2 * t;
}

/* A torus around the y axis, tube radius r. */
static Mesh
mesh_torus (guint nu, guint nv, float big, float r)
{
  Mesh m = mesh_alloc (nu * nv, 2 * nu * nv);
  guint i, j;

  for (j = 0; j < nv; j++)
    for (i = 0; i < nu; i++) {
      double u = 2 * G_PI * i / nu, v = 2 * G_PI * j / nv;
      float *p = m.xyz + 3 * (gsize) (j * nu + i);
      p[0] = (float) ((big + r * cos (v)) * cos (u));
      p[1] = (float) (r * sin (v));
      p[2] = (float) ((big + r * cos (v)) * sin (u));
    }
  grid_triangles (&m, nu, nv, TRUE, TRUE);
  return m;
}

/* A UV sphere: slices around y, stacks from pole to pole (poles repeated). */
static Mesh
mesh_sphere (guint slices, guint stacks, float radius)
{
  Mesh m = mesh_alloc (slices * (stacks + 1), 2 * slices * stacks);
  guint i, j;

  for (j = 0; j <= stacks; j++)
    for (i = 0; i < slices; i++) {
      double th = G_PI * j / stacks, ph = 2 * G_PI * i / slices;
      float *p = m.xyz + 3 * (gsize) (j * slices + i);
      p[0] = (float) (radius * sin (th) * cos (ph));
      p[1] = (float) (radius * cos (th));
      p[2] = (float) (radius * sin (th) * sin (ph));
    }
  grid_triangles (&m, slices, stacks + 1, TRUE, FALSE);
  return m;
}

/* An open wavy sheet in the x-z plane, 2 units wide: it has two sides. */
static Mesh
mesh_sheet (guint n)
{
  Mesh m = mesh_alloc (n * n, 2 * (n - 1) * (n - 1));
  guint i, j;

  for (j = 0; j < n; j++)
    for (i = 0; i < n; i++) {
      double x = -1.0 + 2.0 * i / (n - 1), z = -1.0 + 2.0 * j / (n - 1);
      float *p = m.xyz + 3 * (gsize) (j * n + i);
      p[0] = (float) x;
      p[1] = (float) (0.15 * sin (3.0 * x) * cos (2.0 * z));
      p[2] = (float) z;
    }
  grid_triangles (&m, n, n, FALSE, FALSE);
  return m;
}

/* ------------------------------------------------------------------------ */
/* Images: tightly packed, 4 bytes a pixel, in the format of the frame. */

typedef struct
{
  gint w, h;
  GstVideoFormat format;
  guint8 *px;
} Image;

static void
image_free (Image * im)
{
  if (im) {
    g_free (im->px);
    g_free (im);
  }
}

static Image *
image_from_sample (GstSample * sample)
{
  GstVideoInfo info;
  GstVideoFrame frame;
  Image *im;
  gint y;

  if (!sample || !gst_video_info_from_caps (&info, gst_sample_get_caps (sample)))
    return NULL;
  if (!gst_video_frame_map (&frame, &info, gst_sample_get_buffer (sample),
          GST_MAP_READ))
    return NULL;
  im = g_new0 (Image, 1);
  im->w = GST_VIDEO_INFO_WIDTH (&info);
  im->h = GST_VIDEO_INFO_HEIGHT (&info);
  im->format = GST_VIDEO_INFO_FORMAT (&info);
  im->px = g_malloc ((gsize) im->w * im->h * 4);
  for (y = 0; y < im->h; y++)
    memcpy (im->px + (gsize) y * im->w * 4,
        (guint8 *) GST_VIDEO_FRAME_PLANE_DATA (&frame, 0)
        + (gsize) y * GST_VIDEO_FRAME_PLANE_STRIDE (&frame, 0),
        (gsize) im->w * 4);
  gst_video_frame_unmap (&frame);
  return im;
}

static const guint8 *
pixel (const Image * im, gint x, gint y)
{
  return im->px + ((gsize) y * im->w + x) * 4;
}

/* Pixels whose RGB differs from the corner pixel (the background). */
static guint
count_mesh_pixels (const Image * im, double *cx, double *cy)
{
  const guint8 *bg = pixel (im, 0, 0);
  double sx = 0, sy = 0;
  guint n = 0;
  gint x, y;

  for (y = 0; y < im->h; y++)
    for (x = 0; x < im->w; x++) {
      const guint8 *p = pixel (im, x, y);
      if (p[0] == bg[0] && p[1] == bg[1] && p[2] == bg[2])
        continue;
      n++;
      sx += x;
      sy += y;
    }
  if (cx)
    *cx = n ? sx / n : -1;
  if (cy)
    *cy = n ? sy / n : -1;
  return n;
}

static double
psnr (const Image * a, const Image * b)
{
  double se = 0;
  gsize i, n;

  if (a->w != b->w || a->h != b->h)
    return 0.0;
  n = (gsize) a->w * a->h * 4;
  for (i = 0; i < n; i++) {
    double d = (double) a->px[i] - b->px[i];
    se += d * d;
  }
  if (se == 0)
    return INFINITY;
  return 10.0 * log10 (255.0 * 255.0 / (se / n));
}

static gboolean
bus_wait (GstElement * pipeline, GstMessageType types, GstMessage ** out)
{
  GstBus *bus = gst_element_get_bus (pipeline);
  GstMessage *m = gst_bus_timed_pop_filtered (bus, PULL_TIMEOUT, types);

  gst_object_unref (bus);
  if (out)
    *out = m;
  else if (m)
    gst_message_unref (m);
  return m != NULL;
}

static void
print_error (GstMessage * m)
{
  GError *err = NULL;
  gchar *dbg = NULL;

  gst_message_parse_error (m, &err, &dbg);
  fprintf (stderr, "  error from %s: %s (%s)\n", GST_OBJECT_NAME (m->src),
      err->message, dbg ? dbg : "");
  g_clear_error (&err);
  g_free (dbg);
}

static gboolean
png_write (const Image * im, const char *path)
{
  gchar *desc = g_strdup_printf ("appsrc name=src ! pngenc ! filesink "
      "location=\"%s\"", path);
  GstElement *p = gst_parse_launch (desc, NULL);
  GstElement *src = gst_bin_get_by_name (GST_BIN (p), "src");
  GstCaps *caps = gst_caps_new_simple ("video/x-raw", "format", G_TYPE_STRING,
      "RGBA", "width", G_TYPE_INT, im->w, "height", G_TYPE_INT, im->h,
      "framerate", GST_TYPE_FRACTION, 0, 1, NULL);
  GstMessage *m = NULL;
  gboolean ok;

  g_free (desc);
  gst_app_src_set_caps (GST_APP_SRC (src), caps);
  gst_caps_unref (caps);
  gst_element_set_state (p, GST_STATE_PLAYING);
  gst_app_src_push_buffer (GST_APP_SRC (src),
      gst_buffer_new_memdup (im->px, (gsize) im->w * im->h * 4));
  gst_app_src_end_of_stream (GST_APP_SRC (src));
  ok = bus_wait (p, GST_MESSAGE_EOS | GST_MESSAGE_ERROR, &m)
      && GST_MESSAGE_TYPE (m) == GST_MESSAGE_EOS;
  if (m && GST_MESSAGE_TYPE (m) == GST_MESSAGE_ERROR)
    print_error (m);
  if (m)
    gst_message_unref (m);
  gst_element_set_state (p, GST_STATE_NULL);
  gst_object_unref (src);
  gst_object_unref (p);
  return ok;
}

/* Decodes a PNG with GStreamer itself, to RGBA. */
static Image *
png_read (const char *path)
{
  gchar *desc;
  GstElement *p, *sink;
  GstSample *s;
  Image *im;

  if (!g_file_test (path, G_FILE_TEST_EXISTS))
    return NULL;
  desc = g_strdup_printf ("filesrc location=\"%s\" ! pngdec ! videoconvert ! "
      "video/x-raw,format=RGBA ! appsink name=sink sync=false", path);
  p = gst_parse_launch (desc, NULL);
  g_free (desc);
  sink = gst_bin_get_by_name (GST_BIN (p), "sink");
  gst_element_set_state (p, GST_STATE_PLAYING);
  s = gst_app_sink_try_pull_sample (GST_APP_SINK (sink), PULL_TIMEOUT);
  im = image_from_sample (s);
  if (s)
    gst_sample_unref (s);
  gst_element_set_state (p, GST_STATE_NULL);
  gst_object_unref (sink);
  gst_object_unref (p);
  return im;
}

static Image *
image_diff (const Image * a, const Image * b)
{
  Image *d = g_new0 (Image, 1);
  gsize i;

  d->w = a->w;
  d->h = a->h;
  d->format = GST_VIDEO_FORMAT_RGBA;
  d->px = g_malloc ((gsize) a->w * a->h * 4);
  for (i = 0; i < (gsize) a->w * a->h; i++) {
    gint k;
    for (k = 0; k < 3; k++) {
      gint v = 4 * abs ((gint) a->px[4 * i + k] - (gint) b->px[4 * i + k]);
      d->px[4 * i + k] = (guint8) MIN (v, 255);
    }
    d->px[4 * i + 3] = 255;
  }
  return d;
}

static gchar *
out_path (const char *name, const char *suffix)
{
  gchar *file = g_strdup_printf ("%s-%s.png", name, suffix);
  gchar *path = g_build_filename (OUT_DIR, file, NULL);
  g_free (file);
  return path;
}

/* Compares im (RGBA) with ref/NAME.png, or writes it there when
 * MESHWAVE_UPDATE_REFERENCES is set. The actual frame also goes to the build
 * directory, so a person can look at what the element draws now. */
static gboolean
compare_ref (const char *name, const Image * im)
{
  gchar *file = g_strdup_printf ("%s.png", name);
  gchar *ref_path = g_build_filename (REF_DIR, file, NULL);
  gchar *actual = out_path (name, "actual");
  Image *ref;
  gboolean ok = FALSE;
  double db = 0.0;

  g_free (file);
  g_assert (im->format == GST_VIDEO_FORMAT_RGBA);
  if (g_getenv ("MESHWAVE_UPDATE_REFERENCES")) {
    g_mkdir_with_parents (REF_DIR, 0755);
    ok = png_write (im, ref_path);
    printf ("%s: %s reference %s\n", name, ok ? "wrote" : "FAILED to write",
        ref_path);
    goto done;
  }

  ref = png_read (ref_path);
  if (!ref) {
    fprintf (stderr, "%s: no reference %s (to create it deliberately: "
        "MESHWAVE_UPDATE_REFERENCES=1 meson test --suite render)\n", name,
        ref_path);
  } else {
    db = psnr (im, ref);
    ok = db >= PSNR_THRESHOLD_DB;
    printf ("%s: PSNR %.2f dB against %s (need >= %.0f)\n", name, db,
        ref_path, PSNR_THRESHOLD_DB);
    if (!ok && ref->w == im->w && ref->h == im->h) {
      Image *d = image_diff (im, ref);
      gchar *diff = out_path (name, "diff");
      png_write (d, diff);
      fprintf (stderr, "%s: difference image %s\n", name, diff);
      g_free (diff);
      image_free (d);
    }
    image_free (ref);
  }
  if (!ok) {
    png_write (im, actual);
    fprintf (stderr, "%s: actual frame %s\n", name, actual);
  }

done:
  g_free (ref_path);
  g_free (actual);
  return ok;
}

/* ------------------------------------------------------------------------ */
/* Pipelines: appsrc ! meshrender PROPS ! CAPS ! appsink */

typedef struct
{
  GstElement *pipeline, *src, *render, *filter, *sink;
  guint64 frame;
} Pipe;

static void
pipe_open (Pipe * p, const char *props, const char *caps)
{
  gchar *desc = g_strdup_printf ("appsrc name=src format=time ! "
      "meshrender name=render %s ! capsfilter name=filter caps=\"%s\" ! "
      "appsink name=sink sync=false", props ? props : "",
      caps ? caps : "video/x-raw");
  GError *err = NULL;

  memset (p, 0, sizeof (*p));
  p->pipeline = gst_parse_launch (desc, &err);
  if (!p->pipeline) {
    fprintf (stderr, "cannot build '%s': %s\n", desc, err->message);
    exit (1);
  }
  g_free (desc);
  p->src = gst_bin_get_by_name (GST_BIN (p->pipeline), "src");
  p->render = gst_bin_get_by_name (GST_BIN (p->pipeline), "render");
  p->filter = gst_bin_get_by_name (GST_BIN (p->pipeline), "filter");
  p->sink = gst_bin_get_by_name (GST_BIN (p->pipeline), "sink");
  gst_element_set_state (p->pipeline, GST_STATE_PLAYING);
}

static void
pipe_caps (Pipe * p, guint nv, guint nt, gint fps)
{
  GstCaps *caps = gst_caps_new_simple (GST_MESH_RAW_MEDIA_TYPE,
      "format", G_TYPE_STRING, "F32LE", "vertices", G_TYPE_INT, (gint) nv,
      "triangles", G_TYPE_INT, (gint) nt,
      "framerate", GST_TYPE_FRACTION, fps, 1, NULL);
  gst_app_src_set_caps (GST_APP_SRC (p->src), caps);
  gst_caps_unref (caps);
}

static void
pipe_topology (Pipe * p, guint nv, const guint32 * tri, guint nt)
{
  gst_element_send_event (p->src, gst_mesh_topology_event_new (nv, tri, nt));
}

/* Caps and topology of m. */
static void
pipe_mesh (Pipe * p, const Mesh * m)
{
  pipe_caps (p, m->nv, m->nt, 25);
  pipe_topology (p, m->nv, m->tri, m->nt);
}

static void
pipe_push (Pipe * p, const void *data, gsize bytes)
{
  GstBuffer *b = gst_buffer_new_memdup (data, bytes);

  GST_BUFFER_PTS (b) = p->frame * GST_SECOND / 25;
  GST_BUFFER_DURATION (b) = GST_SECOND / 25;
  p->frame++;
  gst_app_src_push_buffer (GST_APP_SRC (p->src), b);
}

static void
pipe_push_xyz (Pipe * p, const float *xyz, guint nv)
{
  pipe_push (p, xyz, (gsize) nv * 12);
}

/* The next frame, or NULL (and the bus error printed) after an error. */
static Image *
pipe_pull (Pipe * p)
{
  GstSample *s = gst_app_sink_try_pull_sample (GST_APP_SINK (p->sink),
      PULL_TIMEOUT);
  Image *im = image_from_sample (s);
  GstMessage *m = NULL;
  GstBus *bus;

  if (s)
    gst_sample_unref (s);
  if (!im) {
    bus = gst_element_get_bus (p->pipeline);
    m = gst_bus_pop_filtered (bus, GST_MESSAGE_ERROR);
    if (m) {
      print_error (m);
      gst_message_unref (m);
    } else {
      fprintf (stderr, "  no frame and no error\n");
    }
    gst_object_unref (bus);
  }
  return im;
}

static void
pipe_close (Pipe * p)
{
  gst_element_set_state (p->pipeline, GST_STATE_NULL);
  gst_object_unref (p->src);
  gst_object_unref (p->render);
  gst_object_unref (p->filter);
  gst_object_unref (p->sink);
  gst_object_unref (p->pipeline);
  memset (p, 0, sizeof (*p));
}

/* One frame of m (or of xyz, if not NULL) in a fresh pipeline. */
static Image *
render_xyz (const Mesh * m, const float *xyz, const char *props,
    const char *caps)
{
  Pipe p;
  Image *im;

  pipe_open (&p, props, caps ? caps : SMALL_CAPS);
  pipe_mesh (&p, m);
  pipe_push_xyz (&p, xyz ? xyz : m->xyz, m->nv);
  im = pipe_pull (&p);
  pipe_close (&p);
  return im;
}

static Image *
render (const Mesh * m, const char *props)
{
  return render_xyz (m, NULL, props, NULL);
}

/* Pixel luminance spread over mesh pixels: 0 for a flat colour. */
static gint
luma_spread (const Image * im, double *mean)
{
  const guint8 *bg = pixel (im, 0, 0);
  gint lo = 255, hi = 0, x, y;
  double sum = 0;
  guint n = 0;

  for (y = 0; y < im->h; y++)
    for (x = 0; x < im->w; x++) {
      const guint8 *p = pixel (im, x, y);
      gint l;
      if (p[0] == bg[0] && p[1] == bg[1] && p[2] == bg[2])
        continue;
      l = (p[0] * 77 + p[1] * 150 + p[2] * 29) >> 8;
      lo = MIN (lo, l);
      hi = MAX (hi, l);
      sum += l;
      n++;
    }
  if (mean)
    *mean = n ? sum / n : 0;
  return n ? hi - lo : 0;
}

/* ------------------------------------------------------------------------ */
/* Cases */

/* Reference frames: default look, wireframe, an open sheet over a grid. */
static void
test_reference (void)
{
  Mesh torus = mesh_torus (48, 24, 1.0f, 0.4f);
  Mesh sheet = mesh_sheet (40);
  Image *a = render (&torus, NULL);
  Mesh coarse = mesh_torus (24, 12, 1.0f, 0.4f);
  Image *b = render (&coarse, "wireframe=true");
  Image *c = render (&sheet, "grid=ground elevation=35");

  CHECK (a && b && c);
  if (a && b && c) {
    double mean;
    CHECK (compare_ref ("torus", a));
    CHECK (compare_ref ("torus-wire", b));
    CHECK (compare_ref ("sheet-ground", c));
    /* Lit and shaded: the surface is neither flat nor dark. */
    CHECKF (luma_spread (a, &mean) > 80, "spread %d", luma_spread (a, NULL));
    CHECKF (mean > 60, "mean luminance %.1f", mean);
  }
  image_free (a);
  image_free (b);
  image_free (c);
  mesh_free (&torus);
  mesh_free (&coarse);
  mesh_free (&sheet);
}

/* RGBA, BGRA and RGBx are the same picture with the channels in order. */
static void
test_formats (void)
{
  Mesh torus = mesh_torus (32, 16, 1.0f, 0.4f);
  const char *props = "background-color=0x80203040";
  Image *rgba = render_xyz (&torus, NULL, props,
      "video/x-raw,format=RGBA,width=160,height=120");
  Image *bgra = render_xyz (&torus, NULL, props,
      "video/x-raw,format=BGRA,width=160,height=120");
  Image *rgbx = render_xyz (&torus, NULL, props,
      "video/x-raw,format=RGBx,width=160,height=120");
  gsize i, bad_bgra = 0, bad_rgbx = 0;

  CHECK (rgba && bgra && rgbx);
  if (rgba && bgra && rgbx) {
    CHECK (rgba->format == GST_VIDEO_FORMAT_RGBA);
    CHECK (bgra->format == GST_VIDEO_FORMAT_BGRA);
    CHECK (rgbx->format == GST_VIDEO_FORMAT_RGBx);
    for (i = 0; i < (gsize) rgba->w * rgba->h; i++) {
      const guint8 *a = rgba->px + 4 * i, *b = bgra->px + 4 * i;
      const guint8 *x = rgbx->px + 4 * i;
      bad_bgra += a[0] != b[2] || a[1] != b[1] || a[2] != b[0] || a[3] != b[3];
      bad_rgbx += a[0] != x[0] || a[1] != x[1] || a[2] != x[2] || x[3] != 255;
    }
    CHECKF (bad_bgra == 0, "%zu BGRA pixels differ", bad_bgra);
    CHECKF (bad_rgbx == 0, "%zu RGBx pixels differ", bad_rgbx);
    /* The background's alpha reaches the alpha channel. */
    CHECK (memcmp (pixel (rgba, 0, 0), "\x20\x30\x40\x80", 4) == 0);
    CHECK (memcmp (pixel (bgra, 0, 0), "\x40\x30\x20\x80", 4) == 0);
    CHECK (count_mesh_pixels (rgba, NULL, NULL) > 1000);
  }
  image_free (rgba);
  image_free (bgra);
  image_free (rgbx);
  mesh_free (&torus);
}

/* Row 0 is the top and x grows to the right: a square at the top left of the
 * box (a lone vertex at the bottom right makes the box) lands in the top
 * left quarter of the frame. */
static void
test_orientation (void)
{
  static const float xyz[] = {
    -1.0f, 0.6f, 0.0f, -0.6f, 0.6f, 0.0f, -0.6f, 1.0f, 0.0f, -1.0f, 1.0f, 0.0f,
    1.0f, -1.0f, 0.0f
  };
  static const guint32 tri[] = { 0, 1, 2, 0, 2, 3 };
  Mesh m = { 5, 2, (float *) xyz, (guint32 *) tri };
  Image *im = render (&m, BLACK " azimuth=0 elevation=0");
  double cx, cy;
  guint n, outside = 0;
  gint x, y;

  CHECK (im != NULL);
  if (!im)
    return;
  n = count_mesh_pixels (im, &cx, &cy);
  for (y = 0; y < im->h; y++)
    for (x = 0; x < im->w; x++) {
      const guint8 *p = pixel (im, x, y);
      if ((p[0] || p[1] || p[2]) && (x >= im->w / 2 || y >= im->h / 2))
        outside++;
    }
  CHECKF (n > 200, "%u mesh pixels", n);
  CHECKF (outside == 0, "%u mesh pixels outside the top-left quarter", outside);
  CHECKF (cx < im->w / 2.0 && cy < im->h / 2.0, "centroid %.1f %.1f", cx, cy);
  image_free (im);
}

/* The wireframe overlay draws the edges in wire-color. */
static void
test_wireframe (void)
{
  Mesh torus = mesh_torus (24, 12, 1.0f, 0.4f);
  Image *plain = render (&torus, BLACK " wire-color=0xffff00ff");
  Image *wire = render (&torus, BLACK " wire-color=0xffff00ff wireframe=1");
  guint magenta_plain = 0, magenta_wire = 0, differ = 0;
  gsize i;

  CHECK (plain && wire);
  if (plain && wire) {
    for (i = 0; i < (gsize) plain->w * plain->h; i++) {
      const guint8 *a = plain->px + 4 * i, *b = wire->px + 4 * i;
      magenta_plain += a[0] == 255 && a[1] == 0 && a[2] == 255;
      magenta_wire += b[0] == 255 && b[1] == 0 && b[2] == 255;
      differ += memcmp (a, b, 4) != 0;
    }
    CHECKF (magenta_plain == 0, "%u", magenta_plain);
    CHECKF (magenta_wire > 500, "%u wire pixels", magenta_wire);
    CHECKF (differ >= magenta_wire, "%u differ", differ);
  }
  image_free (plain);
  image_free (wire);
  mesh_free (&torus);
}

/* Both sides of an open sheet are lit. The light comes from the upper left
 * of the view, so the underside, which faces down in the picture, is a
 * little darker than the top, but far above the ambient level. */
static void
test_two_sided (void)
{
  Mesh sheet = mesh_sheet (32);
  Image *top = render (&sheet, BLACK " elevation=50 foreground-color=0xffffffff");
  Image *bottom = render (&sheet, BLACK " elevation=-50 foreground-color=0xffffffff");
  double mt = 0, mb = 0;

  CHECK (top && bottom);
  if (top && bottom) {
    luma_spread (top, &mt);
    luma_spread (bottom, &mb);
    /* One-sided lighting would leave the bottom at the ambient level, 56. */
    CHECKF (mt > 150 && mb > 110, "mean luminance top %.1f bottom %.1f", mt,
        mb);
    CHECKF (mb > 0.5 * mt, "bottom %.1f vs top %.1f", mb, mt);
  }
  image_free (top);
  image_free (bottom);
  mesh_free (&sheet);
}

/* NaN and infinite positions, empty and zero-size boxes, huge coordinates,
 * bad indices and a buffer of the wrong size: frames or a clean error. */
static void
test_robustness (void)
{
  Mesh torus = mesh_torus (32, 16, 1.0f, 0.4f);
  float *xyz = g_memdup2 (torus.xyz, 12 * (gsize) torus.nv);
  Image *clean = render (&torus, BLACK), *im;
  guint n_clean = clean ? count_mesh_pixels (clean, NULL, NULL) : 0, n, i;
  Pipe p;
  GstMessage *m = NULL;

  CHECK (n_clean > 1000);

  /* Some vertices NaN or infinite: the rest is drawn. */
  for (i = 0; i < torus.nv; i += 7)
    xyz[3 * i + i % 3] = i % 2 ? NAN : (i % 3 ? INFINITY : -INFINITY);
  im = render_xyz (&torus, xyz, BLACK, NULL);
  n = im ? count_mesh_pixels (im, NULL, NULL) : 0;
  CHECKF (im && n > n_clean / 4 && n <= n_clean, "%u of %u pixels", n,
      n_clean);
  image_free (im);

  /* Every vertex NaN: background only. */
  for (i = 0; i < 3 * torus.nv; i++)
    xyz[i] = NAN;
  im = render_xyz (&torus, xyz, BLACK, NULL);
  CHECK (im && count_mesh_pixels (im, NULL, NULL) == 0);
  image_free (im);

  /* One point: a zero-size box, with the ground grid around it. */
  for (i = 0; i < 3 * torus.nv; i++)
    xyz[i] = 5.0f;
  im = render_xyz (&torus, xyz, BLACK " grid=ground", NULL);
  CHECK (im != NULL);
  image_free (im);

  /* Huge and tiny coordinates: the camera fits, the picture stays. */
  for (i = 0; i < 3 * torus.nv; i++)
    xyz[i] = torus.xyz[i] * 1e30f;
  im = render_xyz (&torus, xyz, BLACK, NULL);
  CHECKF (im && clean && psnr (im, clean) >= PSNR_THRESHOLD_DB, "1e30: %.1f",
      im && clean ? psnr (im, clean) : 0.0);
  image_free (im);
  for (i = 0; i < 3 * torus.nv; i++)
    xyz[i] = torus.xyz[i] * 1e-20f;
  im = render_xyz (&torus, xyz, BLACK, NULL);
  CHECKF (im && clean && psnr (im, clean) >= PSNR_THRESHOLD_DB, "1e-20: %.1f",
      im && clean ? psnr (im, clean) : 0.0);
  image_free (im);

  /* First frame all NaN, then a good one: the camera fits the good one. */
  pipe_open (&p, BLACK, SMALL_CAPS);
  pipe_mesh (&p, &torus);
  for (i = 0; i < 3 * torus.nv; i++)
    xyz[i] = NAN;
  pipe_push_xyz (&p, xyz, torus.nv);
  pipe_push_xyz (&p, torus.xyz, torus.nv);
  image_free (pipe_pull (&p));
  im = pipe_pull (&p);
  CHECKF (im && clean && psnr (im, clean) >= PSNR_THRESHOLD_DB,
      "after a NaN frame: %.1f dB", im && clean ? psnr (im, clean) : 0.0);
  image_free (im);
  pipe_close (&p);

  /* Indices out of range are dropped with their triangles. */
  pipe_open (&p, BLACK, SMALL_CAPS);
  pipe_caps (&p, torus.nv, torus.nt, 25);
  for (i = 0; i < 3 * torus.nt; i += 5)
    torus.tri[i] += torus.nv;
  pipe_topology (&p, torus.nv, torus.tri, torus.nt);
  pipe_push_xyz (&p, torus.xyz, torus.nv);
  im = pipe_pull (&p);
  n = im ? count_mesh_pixels (im, NULL, NULL) : 0;
  CHECKF (im && n > 0 && n < n_clean, "bad indices: %u of %u", n, n_clean);
  image_free (im);
  pipe_close (&p);

  /* A buffer of the wrong size is an error message, not a crash. */
  pipe_open (&p, NULL, SMALL_CAPS);
  pipe_mesh (&p, &torus);
  pipe_push (&p, torus.xyz, 12 * (gsize) torus.nv - 4);
  CHECK (bus_wait (p.pipeline, GST_MESSAGE_ERROR | GST_MESSAGE_EOS, &m));
  CHECK (m && GST_MESSAGE_TYPE (m) == GST_MESSAGE_ERROR);
  if (m && GST_MESSAGE_TYPE (m) == GST_MESSAGE_ERROR) {
    GError *err = NULL;
    gst_message_parse_error (m, &err, NULL);
    CHECK (GST_MESSAGE_SRC (m) == GST_OBJECT (p.render));
    CHECK (g_error_matches (err, GST_STREAM_ERROR, GST_STREAM_ERROR_FORMAT));
    printf ("wrong size: %s\n", err->message);
    g_clear_error (&err);
  }
  if (m)
    gst_message_unref (m);
  pipe_close (&p);

  image_free (clean);
  g_free (xyz);
  mesh_free (&torus);
}

/* Create, render a frame and destroy, 20 times; then one element through
 * NULL -> PLAYING twice (stop frees the context, the next frame makes one). */
static void
test_lifecycle (void)
{
  Mesh torus = mesh_torus (32, 16, 1.0f, 0.4f);
  Image *first = NULL, *im;
  Pipe p;
  gint i;

  for (i = 0; i < 20; i++) {
    im = render (&torus, NULL);
    CHECKF (im != NULL, "iteration %d", i);
    if (!im)
      break;
    if (!first)
      first = im;
    else {
      CHECKF (psnr (im, first) >= PSNR_THRESHOLD_DB, "iteration %d", i);
      image_free (im);
    }
  }

  /* Never a buffer: nothing to free but the element. */
  for (i = 0; i < 3; i++) {
    pipe_open (&p, NULL, SMALL_CAPS);
    pipe_close (&p);
  }

  pipe_open (&p, NULL, SMALL_CAPS);
  for (i = 0; i < 2; i++) {
    if (i) {
      gst_element_set_state (p.pipeline, GST_STATE_NULL);
      gst_element_set_state (p.pipeline, GST_STATE_PLAYING);
    }
    pipe_mesh (&p, &torus);
    pipe_push_xyz (&p, torus.xyz, torus.nv);
    im = pipe_pull (&p);
    CHECKF (im && first && psnr (im, first) >= PSNR_THRESHOLD_DB, "restart %d",
        i);
    image_free (im);
  }
  pipe_close (&p);
  image_free (first);
  mesh_free (&torus);
}

/* Two renderers at once, each in its own streaming thread with its own
 * context: neither disturbs the other. */
static void
test_parallel (void)
{
  Mesh torus = mesh_torus (32, 16, 1.0f, 0.4f);
  Mesh sphere = mesh_sphere (24, 12, 0.3f);
  Image *t_ref = render (&torus, NULL), *s_ref = render (&sphere, NULL);
  Pipe a, b;
  guint f, bad_a = 0, bad_b = 0;

  pipe_open (&a, NULL, SMALL_CAPS);
  pipe_open (&b, NULL, SMALL_CAPS);
  pipe_mesh (&a, &torus);
  pipe_mesh (&b, &sphere);
  for (f = 0; f < 30; f++) {
    pipe_push_xyz (&a, torus.xyz, torus.nv);
    pipe_push_xyz (&b, sphere.xyz, sphere.nv);
  }
  for (f = 0; f < 30; f++) {
    Image *ia = pipe_pull (&a), *ib = pipe_pull (&b);
    bad_a += !ia || !t_ref || psnr (ia, t_ref) < PSNR_THRESHOLD_DB;
    bad_b += !ib || !s_ref || psnr (ib, s_ref) < PSNR_THRESHOLD_DB;
    image_free (ia);
    image_free (ib);
  }
  CHECKF (bad_a == 0 && bad_b == 0, "%u and %u frames differ", bad_a, bad_b);
  pipe_close (&a);
  pipe_close (&b);
  image_free (t_ref);
  image_free (s_ref);
  mesh_free (&torus);
  mesh_free (&sphere);
}

/* Mid-stream changes: another vertex count re-initialises (camera refitted,
 * new topology), another output size too; each frame looks as it would in a
 * fresh pipeline. Also the size and rate negotiation. */
static void
test_caps_change (void)
{
  Mesh torus = mesh_torus (32, 16, 1.0f, 0.4f);
  Mesh sphere = mesh_sphere (24, 12, 0.3f);
  Image *t_ref = render (&torus, NULL), *s_ref = render (&sphere, NULL);
  Image *s_small = render_xyz (&sphere, NULL, NULL,
      "video/x-raw,format=RGBA,width=96,height=72");
  Image *im;
  GstCaps *caps;
  GstSample *sample;
  GstStructure *st;
  gint w = 0, h = 0, fn = 0, fd = 0;
  Pipe p;

  CHECK (t_ref && s_ref && s_small);
  pipe_open (&p, NULL, SMALL_CAPS);
  pipe_mesh (&p, &torus);
  pipe_push_xyz (&p, torus.xyz, torus.nv);
  im = pipe_pull (&p);
  CHECK (im && t_ref && psnr (im, t_ref) >= PSNR_THRESHOLD_DB);
  image_free (im);

  pipe_mesh (&p, &sphere);
  pipe_push_xyz (&p, sphere.xyz, sphere.nv);
  im = pipe_pull (&p);
  CHECKF (im && s_ref && psnr (im, s_ref) >= PSNR_THRESHOLD_DB,
      "after the vertex count change: %.1f dB", im && s_ref ? psnr (im,
          s_ref) : 0.0);
  image_free (im);

  caps = gst_caps_from_string ("video/x-raw,format=RGBA,width=96,height=72");
  g_object_set (p.filter, "caps", caps, NULL);
  gst_caps_unref (caps);
  pipe_push_xyz (&p, sphere.xyz, sphere.nv);
  im = pipe_pull (&p);
  CHECKF (im && im->w == 96 && im->h == 72, "size %dx%d", im ? im->w : 0,
      im ? im->h : 0);
  CHECK (im && s_small && psnr (im, s_small) >= PSNR_THRESHOLD_DB);
  image_free (im);
  pipe_close (&p);

  /* Open downstream caps: the width and height properties, the input rate. */
  pipe_open (&p, "width=96 height=64", "video/x-raw");
  pipe_caps (&p, torus.nv, torus.nt, 30);
  pipe_topology (&p, torus.nv, torus.tri, torus.nt);
  pipe_push_xyz (&p, torus.xyz, torus.nv);
  sample = gst_app_sink_try_pull_sample (GST_APP_SINK (p.sink), PULL_TIMEOUT);
  CHECK (sample != NULL);
  if (sample) {
    st = gst_caps_get_structure (gst_sample_get_caps (sample), 0);
    gst_structure_get_int (st, "width", &w);
    gst_structure_get_int (st, "height", &h);
    gst_structure_get_fraction (st, "framerate", &fn, &fd);
    CHECKF (w == 96 && h == 64, "%dx%d", w, h);
    CHECKF (fn == 30 && fd == 1, "%d/%d", fn, fd);
    CHECK (g_strcmp0 (gst_structure_get_string (st, "format"), "RGBA") == 0);
    gst_sample_unref (sample);
  }
  pipe_close (&p);

  /* Downstream fixes what it wants; the properties fill in the rest. */
  pipe_open (&p, "width=96 height=64", "video/x-raw,format=BGRA,width=200");
  pipe_mesh (&p, &torus);
  pipe_push_xyz (&p, torus.xyz, torus.nv);
  im = pipe_pull (&p);
  CHECKF (im && im->w == 200 && im->h == 64
      && im->format == GST_VIDEO_FORMAT_BGRA, "%dx%d", im ? im->w : 0,
      im ? im->h : 0);
  image_free (im);
  pipe_close (&p);

  image_free (t_ref);
  image_free (s_ref);
  image_free (s_small);
  mesh_free (&torus);
  mesh_free (&sphere);
}

/* first-frame keeps the view, so motion shows; per-frame refits; fixed
 * fits view-box (the mesh's own box gives the first-frame picture, one
 * twice as big a smaller mesh). distance and azimuth move the camera. */
static void
test_camera (void)
{
  Mesh torus = mesh_torus (32, 16, 1.0f, 0.4f);
  float *moved = g_memdup2 (torus.xyz, 12 * (gsize) torus.nv);
  const char *modes[] = { BLACK " camera=first-frame", BLACK " camera=per-frame" };
  Image *a[2], *b[2], *far, *side, *own, *big, *nobox;
  double ax, ay, bx, by;
  guint i, na, nf;

  for (i = 0; i < torus.nv; i++)
    moved[3 * i] += 0.7f;
  for (i = 0; i < 2; i++) {
    Pipe p;
    pipe_open (&p, modes[i], SMALL_CAPS);
    pipe_mesh (&p, &torus);
    pipe_push_xyz (&p, torus.xyz, torus.nv);
    pipe_push_xyz (&p, moved, torus.nv);
    a[i] = pipe_pull (&p);
    b[i] = pipe_pull (&p);
    pipe_close (&p);
    CHECK (a[i] && b[i]);
  }
  if (a[0] && b[0] && a[1] && b[1]) {
    count_mesh_pixels (a[0], &ax, &ay);
    count_mesh_pixels (b[0], &bx, &by);
    CHECKF (bx > ax + 10, "first-frame: centroid x %.1f -> %.1f", ax, bx);
    CHECKF (psnr (a[1], b[1]) >= PSNR_THRESHOLD_DB, "per-frame: %.1f dB",
        psnr (a[1], b[1]));
  }

  far = render (&torus, BLACK " distance=2");
  side = render (&torus, BLACK " azimuth=90");
  own = render (&torus, BLACK " camera=fixed view-box=<-1.4,-0.4,-1.4,1.4,0.4,1.4>");
  big = render (&torus, BLACK " camera=fixed view-box=<-2.8,-0.8,-2.8,2.8,0.8,2.8>");
  nobox = render (&torus, BLACK " camera=fixed"); /* warns, fits the first frame */
  CHECK (far && side && a[0] && own && big && nobox);
  if (far && side && a[0] && own && big && nobox) {
    guint nb;

    na = count_mesh_pixels (a[0], NULL, NULL);
    nf = count_mesh_pixels (far, NULL, NULL);
    nb = count_mesh_pixels (big, NULL, NULL);
    CHECKF (nf < na / 2 && nf > na / 8, "distance=2: %u vs %u pixels", nf, na);
    CHECKF (psnr (side, a[0]) < 30.0, "azimuth=90 looks like 30");
    CHECKF (psnr (own, a[0]) >= PSNR_THRESHOLD_DB, "fixed on the mesh's box: %.1f dB",
        psnr (own, a[0]));
    CHECKF (nb < na / 2 && nb > na / 8, "fixed on a box twice as big: %u vs %u pixels",
        nb, na);
    CHECKF (psnr (nobox, a[0]) >= PSNR_THRESHOLD_DB, "fixed without a box: %.1f dB",
        psnr (nobox, a[0]));
  }
  image_free (own);
  image_free (big);
  image_free (nobox);
  for (i = 0; i < 2; i++) {
    image_free (a[i]);
    image_free (b[i]);
  }
  image_free (far);
  image_free (side);
  g_free (moved);
  mesh_free (&torus);
}

/* The larger side of the bounding box of the mesh's pixels (those unlike
 * the corner pixel), 0 for none. */
static gint
mesh_pixel_extent (const Image * im)
{
  const guint8 *bg = pixel (im, 0, 0);
  gint x, y, x0 = im->w, x1 = -1, y0 = im->h, y1 = -1;

  for (y = 0; y < im->h; y++)
    for (x = 0; x < im->w; x++) {
      const guint8 *p = pixel (im, x, y);
      if (p[0] == bg[0] && p[1] == bg[1] && p[2] == bg[2])
        continue;
      x0 = MIN (x0, x);
      x1 = MAX (x1, x);
      y0 = MIN (y0, y);
      y1 = MAX (y1, y);
    }
  return x1 < 0 ? 0 : MAX (x1 - x0 + 1, y1 - y0 + 1);
}

/* Renders every frame of a (cow) at the default settings and checks every
 * 20th and the last: the mesh is drawn, with at least a third of the first
 * frame's pixels, and the larger side of its pixels' box stays within a
 * factor 1.5 of the others'. The sampled frames go to NAME-NNN.png in the
 * build directory (doc/images/follow-moving.png is their montage). */
static void
check_follow (const char *name, const mw_anim * a, const float *pos)
{
  Pipe p;
  guint f, n0 = 0;
  gint emin = G_MAXINT, emax = 0;

  pipe_open (&p, BLACK, SMALL_CAPS);
  pipe_caps (&p, a->num_vertices, a->num_triangles, 25);
  pipe_topology (&p, a->num_vertices, a->triangles, a->num_triangles);
  for (f = 0; f < a->num_frames; f++) {
    Image *im;

    pipe_push_xyz (&p, pos + 3 * (gsize) a->num_vertices * f, a->num_vertices);
    im = pipe_pull (&p);
    CHECKF (im != NULL, "%s: no frame %u", name, f);
    if (!im)
      break;
    if (f % 20 == 0 || f + 1 == a->num_frames) {
      guint n = count_mesh_pixels (im, NULL, NULL);
      gint e = mesh_pixel_extent (im);
      gchar *path, *suffix = g_strdup_printf ("%03u", f);

      if (f == 0)
        n0 = n;
      CHECKF (n > 0 && 3 * n >= n0, "%s: frame %u has %u mesh pixels, the "
          "first %u", name, f, n, n0);
      emin = MIN (emin, e);
      emax = MAX (emax, e);
      path = out_path (name, suffix);
      png_write (im, path);
      g_free (path);
      g_free (suffix);
    }
    image_free (im);
  }
  pipe_close (&p);
  CHECKF (emin > 0 && emax <= 1.5 * emin, "%s: on-screen size from %d to %d "
      "pixels", name, emin, emax);
}

/* The default camera on cow, and on cow carried five body lengths along x
 * over its frames: a subject that walks away stays in view at one scale. */
static void
test_follow (void)
{
  const char *data = g_getenv ("MESHWAVE_DATA");
  gchar *pc2, *obj;
  mw_anim a;
  mw_io_error err;
  float *moved, lo = G_MAXFLOAT, hi = -G_MAXFLOAT, length;
  guint i, f, nv;

  CHECKF (data != NULL, "MESHWAVE_DATA is not set");
  if (!data)
    return;
  pc2 = g_build_filename (data, "cow.pc2", NULL);
  obj = g_build_filename (data, "cow.obj", NULL);
  memset (&a, 0, sizeof (a));
  CHECKF (mw_anim_read (&a, pc2, obj, NULL, &err) == MW_OK, "%s: %s", pc2,
      err.message);
  g_free (pc2);
  g_free (obj);
  if (a.num_frames == 0) {
    mw_anim_free (&a);
    return;
  }
  check_follow ("follow-cow", &a, a.positions);

  nv = a.num_vertices;
  for (i = 0; i < nv; i++) {
    lo = MIN (lo, a.positions[3 * i]);
    hi = MAX (hi, a.positions[3 * i]);
  }
  length = hi - lo;
  moved = g_memdup2 (a.positions, 12 * (gsize) nv * a.num_frames);
  for (f = 0; f < a.num_frames; f++)
    for (i = 0; i < nv; i++)
      moved[3 * ((gsize) nv * f + i)] +=
          5.0f * length * (float) f / (float) MAX (a.num_frames - 1, 1);
  check_follow ("follow-moving", &a, moved);
  g_free (moved);
  mw_anim_free (&a);
}

/* No topology yet: points and a warning; the triangles once it arrives. */
static void
test_no_topology (void)
{
  Mesh torus = mesh_torus (32, 16, 1.0f, 0.4f);
  Image *pts, *tri;
  GstMessage *m = NULL;
  guint np = 0, nt = 0;
  Pipe p;

  pipe_open (&p, BLACK, SMALL_CAPS);
  pipe_caps (&p, torus.nv, torus.nt, 25);
  pipe_push_xyz (&p, torus.xyz, torus.nv);
  pts = pipe_pull (&p);
  pipe_topology (&p, torus.nv, torus.tri, torus.nt);
  pipe_push_xyz (&p, torus.xyz, torus.nv);
  tri = pipe_pull (&p);
  CHECK (bus_wait (p.pipeline, GST_MESSAGE_WARNING, &m));
  if (m)
    gst_message_unref (m);
  pipe_close (&p);

  CHECK (pts && tri);
  if (pts && tri) {
    np = count_mesh_pixels (pts, NULL, NULL);
    nt = count_mesh_pixels (tri, NULL, NULL);
    CHECKF (np > 100 && nt > np, "points %u, triangles %u pixels", np, nt);
  }
  image_free (pts);
  image_free (tri);
  mesh_free (&torus);
}

/* No display is needed, whatever DISPLAY says. */
static void
test_display (void)
{
  Mesh torus = mesh_torus (32, 16, 1.0f, 0.4f);
  Image *a, *b;

  CHECK (g_getenv ("DISPLAY") == NULL);
  a = render (&torus, NULL);
  g_setenv ("DISPLAY", ":4242", TRUE);
  g_setenv ("WAYLAND_DISPLAY", "meshwave-no-such-display", TRUE);
  b = render (&torus, NULL);
  g_unsetenv ("DISPLAY");
  g_unsetenv ("WAYLAND_DISPLAY");
  CHECK (a && b && psnr (a, b) >= PSNR_THRESHOLD_DB);
  CHECK (a && count_mesh_pixels (a, NULL, NULL) > 1000);
  image_free (a);
  image_free (b);
  mesh_free (&torus);
}

/* The cloth drape from the library, over the cylinder guide. */
static void
test_cloth (void)
{
  static const guint frames[] = { 0, 90 };
  mw_sim *sim = NULL;
  float *xyz;
  guint nv, nt, f, k = 0;
  Pipe p;

  CHECK (mw_sim_open (&sim, MW_PATTERN_CLOTH, 0, 25.0) == 0 && sim);
  if (!sim)
    return;
  nv = mw_sim_num_vertices (sim);
  nt = mw_sim_num_triangles (sim);
  xyz = g_new (float, 3 * (gsize) nv);
  pipe_open (&p, "grid=cylinder", SMALL_CAPS);
  pipe_caps (&p, nv, nt, 25);
  pipe_topology (&p, nv, mw_sim_triangles (sim), nt);
  for (f = 0; f <= frames[G_N_ELEMENTS (frames) - 1]; f++) {
    mw_sim_next_frame (sim, xyz);
    pipe_push_xyz (&p, xyz, nv);
    Image *im = pipe_pull (&p);
    CHECKF (im != NULL, "frame %u", f);
    if (im && f == frames[k]) {
      gchar *name = g_strdup_printf ("cloth-%03u", f);
      CHECK (compare_ref (name, im));
      g_free (name);
      k++;
    }
    image_free (im);
  }
  pipe_close (&p);
  g_free (xyz);
  mw_sim_close (&sim);
}

/* The real source: meshtestsrc's cloth through meshrender gives the frames
 * that the same library frames pushed through appsrc give, and EOS. */
static void
test_testsrc (void)
{
  GstElement *pipeline, *sink;
  mw_sim *sim = NULL;
  Mesh cloth;
  Image *mine = NULL, *im = NULL;
  GstMessage *m = NULL;
  guint f, n = 0;

  if (mw_sim_open (&sim, MW_PATTERN_CLOTH, 0, 25.0) != 0 || !sim) {
    CHECK (sim != NULL);
    return;
  }
  cloth.nv = mw_sim_num_vertices (sim);
  cloth.nt = mw_sim_num_triangles (sim);
  cloth.tri = (guint32 *) mw_sim_triangles (sim);
  cloth.xyz = g_new (float, 3 * (gsize) cloth.nv);
  {
    /* All 40 frames: the camera fits the first. */
    Pipe p;
    pipe_open (&p, "grid=cylinder", SMALL_CAPS);
    pipe_mesh (&p, &cloth);
    for (f = 0; f < 40; f++) {
      mw_sim_next_frame (sim, cloth.xyz);
      pipe_push_xyz (&p, cloth.xyz, cloth.nv);
      image_free (mine);
      mine = pipe_pull (&p);
    }
    pipe_close (&p);
  }

  pipeline = gst_parse_launch ("meshtestsrc pattern=cloth num-buffers=40 ! "
      "meshrender grid=cylinder ! " SMALL_CAPS " ! appsink name=sink "
      "sync=false", NULL);
  CHECK (pipeline != NULL);
  if (pipeline) {
    sink = gst_bin_get_by_name (GST_BIN (pipeline), "sink");
    gst_element_set_state (pipeline, GST_STATE_PLAYING);
    for (;;) {
      GstSample *s = gst_app_sink_try_pull_sample (GST_APP_SINK (sink),
          PULL_TIMEOUT);
      if (!s)
        break;
      image_free (im);
      im = image_from_sample (s);
      gst_sample_unref (s);
      n++;
    }
    CHECKF (n == 40, "%u frames", n);
    CHECK (bus_wait (pipeline, GST_MESSAGE_EOS | GST_MESSAGE_ERROR, &m));
    CHECK (m && GST_MESSAGE_TYPE (m) == GST_MESSAGE_EOS);
    if (m && GST_MESSAGE_TYPE (m) == GST_MESSAGE_ERROR)
      print_error (m);
    if (m)
      gst_message_unref (m);
    CHECKF (im && mine && psnr (im, mine) >= PSNR_THRESHOLD_DB,
        "last frame %.1f dB", im && mine ? psnr (im, mine) : 0.0);
    gst_element_set_state (pipeline, GST_STATE_NULL);
    gst_object_unref (sink);
    gst_object_unref (pipeline);
  }
  image_free (im);
  image_free (mine);
  g_free (cloth.xyz);
  mw_sim_close (&sim);
}

/* ------------------------------------------------------------------------ */
/* Speed: frames per second at 640x480 (first frame, which compiles the
 * shaders, excluded). */

static void
bench_one (guint slices, guint stacks, guint frames)
{
  Mesh s = mesh_sphere (slices, stacks, 1.0f);
  float *wobble = g_memdup2 (s.xyz, 12 * (gsize) s.nv);
  gint64 t0 = 0;
  guint f, i;
  Pipe p;

  for (i = 0; i < s.nv; i++)
    wobble[3 * i + 1] *= 1.1f;
  pipe_open (&p, "wireframe=false", "video/x-raw,format=RGBA,width=640,height=480");
  pipe_mesh (&p, &s);
  for (f = 0; f <= frames; f++) {
    Image *im;
    pipe_push_xyz (&p, f % 2 ? wobble : s.xyz, s.nv);
    im = pipe_pull (&p);
    if (!im)
      break;
    image_free (im);
    if (f == 0)
      t0 = g_get_monotonic_time ();
  }
  printf ("%u triangles, %u vertices, 640x480: %.1f frames/s\n", s.nt, s.nv,
      frames * 1e6 / (g_get_monotonic_time () - t0));
  pipe_close (&p);
  g_free (wobble);
  mesh_free (&s);
}

static void
bench (void)
{
  bench_one (25, 20, 100);      /* 1000 triangles */
  bench_one (320, 313, 30);     /* 200 320 triangles */
}

/* Frames for a person to look at, in the build directory. */
static void
dump (void)
{
  static const char *caps = "video/x-raw,format=RGBA,width=640,height=480";
  Mesh torus = mesh_torus (48, 24, 1.0f, 0.4f);
  Mesh sheet = mesh_sheet (40);
  struct
  {
    const char *name, *props;
    const Mesh *mesh;
  } views[] = {
    {"torus", "", &torus},
    {"torus-wire", "wireframe=true", &torus},
    {"sheet-above", "grid=ground elevation=35", &sheet},
    {"sheet-below", "grid=ground elevation=-35", &sheet},
  };
  guint i;

  for (i = 0; i < G_N_ELEMENTS (views); i++) {
    Image *im = render_xyz (views[i].mesh, NULL, views[i].props, caps);
    gchar *path = out_path (views[i].name, "640x480");
    if (im && png_write (im, path))
      printf ("wrote %s\n", path);
    image_free (im);
    g_free (path);
  }
  {
    /* The cloth at a few frames, as meshtestsrc would send it. */
    mw_sim *sim = NULL;
    Mesh cloth;
    Pipe p;
    guint f;

    if (mw_sim_open (&sim, MW_PATTERN_CLOTH, 0, 25.0) != 0)
      goto done;
    cloth.nv = mw_sim_num_vertices (sim);
    cloth.nt = mw_sim_num_triangles (sim);
    cloth.tri = (guint32 *) mw_sim_triangles (sim);
    cloth.xyz = g_new (float, 3 * (gsize) cloth.nv);
    pipe_open (&p, "grid=cylinder wireframe=true", caps);
    pipe_mesh (&p, &cloth);
    for (f = 0; f <= 200; f++) {
      Image *im;
      mw_sim_next_frame (sim, cloth.xyz);
      pipe_push_xyz (&p, cloth.xyz, cloth.nv);
      im = pipe_pull (&p);
      if (im && f % 50 == 0) {
        gchar *name = g_strdup_printf ("cloth-%03u", f);
        gchar *path = out_path (name, "640x480");
        if (png_write (im, path))
          printf ("wrote %s\n", path);
        g_free (path);
        g_free (name);
      }
      image_free (im);
    }
    pipe_close (&p);
    g_free (cloth.xyz);
    mw_sim_close (&sim);
  }
done:
  mesh_free (&torus);
  mesh_free (&sheet);
}

/* ------------------------------------------------------------------------ */

static const struct
{
  const char *name;
  void (*run) (void);
} cases[] = {
  {"reference", test_reference},
  {"formats", test_formats},
  {"orientation", test_orientation},
  {"wireframe", test_wireframe},
  {"two-sided", test_two_sided},
  {"robustness", test_robustness},
  {"lifecycle", test_lifecycle},
  {"parallel", test_parallel},
  {"caps-change", test_caps_change},
  {"camera", test_camera},
  {"follow", test_follow},
  {"no-topology", test_no_topology},
  {"display", test_display},
  {"cloth", test_cloth},
  {"testsrc", test_testsrc},
};

int
main (int argc, char **argv)
{
  GstElementFactory *factory;
  gboolean found = FALSE;
  guint i;

  /* Rendering must not need a display: run without one. */
  g_unsetenv ("DISPLAY");
  g_unsetenv ("WAYLAND_DISPLAY");
  gst_init (&argc, &argv);
  factory = gst_element_factory_find ("meshrender");
  if (!factory) {
    fprintf (stderr, "meshrender not found (GST_PLUGIN_PATH=%s)\n",
        g_getenv ("GST_PLUGIN_PATH"));
    return 1;
  }
  gst_object_unref (factory);

  if (argc > 1 && strcmp (argv[1], "--bench") == 0) {
    bench ();
    return 0;
  }
  if (argc > 1 && strcmp (argv[1], "--dump") == 0) {
    dump ();
    return 0;
  }
  for (i = 0; i < G_N_ELEMENTS (cases); i++) {
    if (argc > 1 && strcmp (argv[1], cases[i].name) != 0)
      continue;
    printf ("== %s\n", cases[i].name);
    cases[i].run ();
    found = TRUE;
  }
  if (!found) {
    fprintf (stderr, "unknown case %s\n", argv[1]);
    return 1;
  }
  return check_done ();
}
