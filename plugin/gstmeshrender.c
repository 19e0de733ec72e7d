/**
 * SECTION:element-meshrender
 * @title: meshrender
 *
 * Renders raw mesh frames (model/x-raw-mesh) into video frames through
 * OSMesa, Mesa's off-screen software renderer (llvmpipe). It needs no GPU,
 * no X11 and no EGL, and works with DISPLAY unset.
 *
 * The triangles come from the sticky "meshwave-topology" event (see
 * gstmeshcommon.h). Until a topology that matches the caps' vertex count has
 * arrived, the vertices are drawn as points (a point cache without an OBJ is
 * still visible); a warning says so once.
 *
 * The camera looks at the centre of the mesh's bounding box from the
 * direction given by #GstMeshRender:azimuth and #GstMeshRender:elevation, just
 * far enough for the box's eight corners to fit the view. With the default
 * #GstMeshRender:camera=follow the view keeps the size of the first frame's
 * box for the whole stream, so the mesh keeps one scale on screen, and its
 * centre follows the mesh's: a smoothed average (about ten frames), moved
 * no less than keeps the mesh's box inside the view's on each axis, so a
 * character that walks out of its first box stays in view. With
 * `grid=cylinder` the scene is the subject, and follow keeps the first
 * frame's view. first-frame keeps the first frame's box, centre included,
 * so motion across the scene is visible (and may leave the view);
 * per-frame refits every frame (the zoom then pumps with the mesh's
 * extent); fixed fits the box given in #GstMeshRender:view-box instead of the
 * mesh's, so that every clip rendered with the same settings gets the same
 * view (a renderfarm's shots, a test's reference pictures). The y axis is
 * up (like the cloth pattern and the OBJ files).
 *
 * ![cow carried five body lengths along x, default settings](images/follow-moving.png)
 * The cow (cow.pc2, 204 frames) carried five body lengths along x over its
 * frames, at the default settings, frames 0, 40, 80, 120, 160 and 203: in
 * view at one scale in every frame (where the cow stretches beyond its
 * first box, frame 40, the view centres it). tests/render (`render-follow`)
 * checks this on cow and on the moved cow, every 20th frame, and writes the
 * frames it samples into its build directory. The montage: the moved cow
 * written as moving.pc2 (cow.obj copied to moving.obj), rendered by
 * `filesrc location=moving.pc2 ! meshcacheparse ! meshrender width=320
 * height=240 ! videoconvert ! pngenc ! multifilesink location=f%03d.png`,
 * and ImageMagick's `montage -tile 3x2` of those six frames.
 *
 * Shading: smooth vertex normals, recomputed every frame from the topology
 * (area-weighted face normals), one directional light fixed to the camera
 * and two-sided lighting, so both sides of an open surface are lit.
 *
 * Robustness: vertices with NaN or infinite coordinates are left out (with
 * the triangles that use them); a frame with no usable vertex, or one whose
 * box has no size, gets a default box; a buffer of the wrong size is an
 * error message, never a crash. A change of vertex count re-initialises
 * the renderer and refits the camera; a change of output size re-creates
 * the context and keeps the view.
 *
 * Output: RGBA, RGBx or BGRA, as negotiated; width and height come from
 * downstream caps where they are fixed there, else from the properties.
 * The framerate is the input's, one video frame per mesh frame: downstream
 * can ask for another only where the source can produce it (meshtestsrc
 * can); behind a file, put `videorate` after meshrender
 * (`meshrender ! videorate ! video/x-raw,framerate=50/1`).
 * Rendering is deterministic: the same input gives the same pixels on the
 * same Mesa.
 *
 * Autoplugging: decodebin, playbin and gst-discoverer expose only audio,
 * video and text as raw, so a raw mesh must become video inside them. Like
 * rsvgdec, which turns a vector picture into pixels, meshrender is
 * classified as a video decoder ("Codec/Decoder/Video/Converter") and
 * registered at rank marginal, the lowest rank autoplugging uses: so
 * `gst-play-1.0 cow.mwv` and `playbin` play a stream with the default view,
 * and any real video decoder for raw meshes would be preferred. A
 * hand-written `decodebin ! meshrender` keeps the meshes by asking for
 * them: `decodebin caps=model/x-raw-mesh`. playbin3 links only audio,
 * video and text streams, so the parsers announce theirs as video, and
 * its decodebin3 plugs one decoder per stream: meshrender for raw meshes,
 * meshwavevideodec (meshwavedec ! meshrender in a bin) for meshwave.
 *
 * ## Properties
 * - `width`, `height` (1 to 16384, default 640 and 480): the output size
 *   where downstream caps leave it open.
 * - `camera` (`follow`, default, `first-frame`, `per-frame` or `fixed`):
 *   follow the mesh at the first frame's scale, keep the view fitted to the
 *   first frame, refit every frame, or fit `view-box`.
 * - `view-box` (six numbers, `<min x, min y, min z, max x, max y, max z>`,
 *   default empty): the box `camera=fixed` fits. Without a usable one (six
 *   finite numbers, min ≤ max, some extent) `fixed` warns once and fits the
 *   first frame.
 * - `azimuth` (-360 to 360 degrees, default 30): view direction around the
 *   y axis; 0 looks from +z, 90 from +x.
 * - `elevation` (-90 to 90 degrees, default 20): view angle above the
 *   horizontal; negative looks from below.
 * - `distance` (0.05 to 100, default 1): camera distance as a multiple of
 *   the distance at which the bounding box just fits the view.
 * - `fov` (1 to 170 degrees, default 40): vertical field of view.
 * - `wireframe` (default false): draw the triangle edges over the surface.
 * - `background-color` (default 0xff202428), `foreground-color`, the
 *   surface (default 0xffd8a860), `wire-color` (default 0xff101010),
 *   `grid-color` (default 0xff686c70): colours as 0xAARRGGBB, named and
 *   written as videotestsrc's. The background's alpha reaches the alpha
 *   channel of RGBA and BGRA. `background` and `color`, their old names,
 *   still work.
 * - `grid` (`none`, default, `ground` or `cylinder`): guides drawn with the
 *   mesh. `ground` is a 10 by 10 grid just under the fitted bounding box,
 *   1.5 times as wide; `cylinder` is the cloth pattern's scene: that grid on
 *   y = 0 around the origin and the outline of the cylinder (radius 0.09 m,
 *   from y = 0 to 0.20 m) that the cloth drapes over; the view then fits
 *   the mesh's box and the cylinder together.
 *
 * ## Example launch line
 * |[
 * gst-launch-1.0 meshtestsrc pattern=cloth num-buffers=100 ! \
 *     meshrender width=640 height=480 grid=cylinder ! videoconvert ! \
 *     pngenc ! multifilesink location=frame%04d.png
 * ]| renders the cloth drape into one PNG per frame.
 * |[
 * gst-launch-1.0 meshtestsrc pattern=cloth num-buffers=400 ! \
 *     meshrender wireframe=true ! videoconvert ! vp8enc ! webmmux ! \
 *     filesink location=cloth.webm
 * ]| makes a video of it, with the triangle edges drawn.
 * |[
 * gst-play-1.0 cow.mwv
 * ]| plays a stream with the default view (decodebin plugs meshrender).
 */

/*
 * Why GstBaseTransform and not a GstElement: one mesh frame gives exactly
 * one video frame, which is the base class's model. It gives us caps
 * negotiation between two unrelated media types through transform_caps and
 * fixate_caps, output buffers from a negotiated pool, timestamps and metas
 * copied from input to output, and QoS (late frames are dropped before the
 * expensive render). The topology event is intercepted in sink_event.
 *
 * OSMesa and threads: the context is created lazily in transform(), i.e. in
 * the streaming thread, and it is made current only for the duration of one
 * render and released again afterwards. A streaming thread can change
 * (a GstTask thread comes from a pool, and restarts after a flush or a state
 * change), and a context must never stay current in a thread after it is
 * destroyed: releasing it each frame makes stop() safe from any thread.
 *
 * The GL entry points are looked up with OSMesaGetProcAddress instead of
 * being linked by name: if the application has libGL in its global symbol
 * scope (plugins are loaded with local binding, which still prefers global
 * symbols), a plain glClear would resolve to libGL and draw nothing.
 */
#ifdef HAVE_CONFIG_H
#include "config.h"
#endif

#include <math.h>
#include <string.h>

#include <gst/gst.h>
#include <gst/base/gstbasetransform.h>
#include <gst/video/video.h>

#include <GL/osmesa.h>
#include <GL/gl.h>

#include "meshwave/simulate.h"

#include "gstmeshcommon.h"
#include "gstmeshelements.h"

GST_DEBUG_CATEGORY_STATIC (gst_mesh_render_debug);
#define GST_CAT_DEFAULT gst_mesh_render_debug

/* OSMesa's (llvmpipe's) largest framebuffer. */
#define MAX_SIZE 16384

#define VIDEO_CAPS                                                      \
  "video/x-raw, format = (string) { RGBA, RGBx, BGRA }, "               \
  "width = (int) [ 1, 16384 ], height = (int) [ 1, 16384 ], "           \
  "framerate = (fraction) [ 0/1, MAX ], pixel-aspect-ratio = (fraction) 1/1"


#define GRID_CELLS 10
#define CYL_SEGMENTS 48
#define CYL_VERTICALS 12

/* ------------------------------------------------------------------------ */
/* GL entry points, resolved once through OSMesa (see the comment above). */

#define MESH_GL_FUNCS(F)                                                \
  F (void, Viewport, (GLint, GLint, GLsizei, GLsizei))                  \
  F (void, ClearColor, (GLclampf, GLclampf, GLclampf, GLclampf))        \
  F (void, Clear, (GLbitfield))                                         \
  F (void, Enable, (GLenum))                                            \
  F (void, Disable, (GLenum))                                           \
  F (void, DepthFunc, (GLenum))                                         \
  F (void, ShadeModel, (GLenum))                                        \
  F (void, MatrixMode, (GLenum))                                        \
  F (void, LoadIdentity, (void))                                        \
  F (void, LoadMatrixd, (const GLdouble *))                             \
  F (void, Lightfv, (GLenum, GLenum, const GLfloat *))                  \
  F (void, LightModeli, (GLenum, GLint))                                \
  F (void, LightModelfv, (GLenum, const GLfloat *))                     \
  F (void, Materialfv, (GLenum, GLenum, const GLfloat *))               \
  F (void, Materialf, (GLenum, GLenum, GLfloat))                        \
  F (void, ColorMaterial, (GLenum, GLenum))                             \
  F (void, Color4ub, (GLubyte, GLubyte, GLubyte, GLubyte))              \
  F (void, EnableClientState, (GLenum))                                 \
  F (void, DisableClientState, (GLenum))                                \
  F (void, VertexPointer, (GLint, GLenum, GLsizei, const GLvoid *))     \
  F (void, NormalPointer, (GLenum, GLsizei, const GLvoid *))            \
  F (void, DrawElements, (GLenum, GLsizei, GLenum, const GLvoid *))     \
  F (void, DrawArrays, (GLenum, GLint, GLsizei))                        \
  F (void, PolygonMode, (GLenum, GLenum))                               \
  F (void, PolygonOffset, (GLfloat, GLfloat))                           \
  F (void, PointSize, (GLfloat))                                        \
  F (void, LineWidth, (GLfloat))                                        \
  F (void, Begin, (GLenum))                                             \
  F (void, End, (void))                                                 \
  F (void, Vertex3d, (GLdouble, GLdouble, GLdouble))                    \
  F (void, Finish, (void))                                              \
  F (GLenum, GetError, (void))                                          \
  F (const GLubyte *, GetString, (GLenum))

typedef struct
{
#define F(ret, name, args) ret (GLAPIENTRY * name) args;
  MESH_GL_FUNCS (F)
#undef F
} MeshGL;

static MeshGL mgl;

static gboolean
mesh_gl_load (void)
{
  static gsize once = 0;
  static gboolean ok = FALSE;

  if (g_once_init_enter (&once)) {
    ok = TRUE;
#define F(ret, name, args)                                              \
    mgl.name = (ret (GLAPIENTRY *) args) (void (*) (void))               \
        OSMesaGetProcAddress ("gl" #name);                              \
    ok = ok && mgl.name != NULL;
    MESH_GL_FUNCS (F)
#undef F
    g_once_init_leave (&once, 1);
  }
  return ok;
}

/* ------------------------------------------------------------------------ */
/* Enums */

typedef enum
{
  GST_MESH_RENDER_CAMERA_FIRST_FRAME,
  GST_MESH_RENDER_CAMERA_PER_FRAME,
  GST_MESH_RENDER_CAMERA_FIXED,
  GST_MESH_RENDER_CAMERA_FOLLOW
} GstMeshRenderCamera;

typedef enum
{
  GST_MESH_RENDER_GRID_NONE,
  GST_MESH_RENDER_GRID_GROUND,
  GST_MESH_RENDER_GRID_CYLINDER
} GstMeshRenderGrid;

#define GST_TYPE_MESH_RENDER_CAMERA (gst_mesh_render_camera_get_type ())
static GType
gst_mesh_render_camera_get_type (void)
{
  static gsize id = 0;
  static const GEnumValue values[] = {
    {GST_MESH_RENDER_CAMERA_FIRST_FRAME,
        "Fit the first frame and keep that view", "first-frame"},
    {GST_MESH_RENDER_CAMERA_PER_FRAME, "Refit every frame", "per-frame"},
    {GST_MESH_RENDER_CAMERA_FIXED, "Fit the view-box property's box",
        "fixed"},
    {GST_MESH_RENDER_CAMERA_FOLLOW,
        "Keep the first frame's scale and follow the mesh", "follow"},
    {0, NULL, NULL}
  };

  if (g_once_init_enter (&id))
    g_once_init_leave (&id, g_enum_register_static ("GstMeshRenderCamera",
            values));
  return (GType) id;
}

#define GST_TYPE_MESH_RENDER_GRID (gst_mesh_render_grid_get_type ())
static GType
gst_mesh_render_grid_get_type (void)
{
  static gsize id = 0;
  static const GEnumValue values[] = {
    {GST_MESH_RENDER_GRID_NONE, "No guides", "none"},
    {GST_MESH_RENDER_GRID_GROUND,
        "A ground grid under the bounding box", "ground"},
    {GST_MESH_RENDER_GRID_CYLINDER,
          "The cloth pattern's scene: a ground grid at y = 0 and the outline "
          "of the 0.18 m cylinder", "cylinder"},
    {0, NULL, NULL}
  };

  if (g_once_init_enter (&id))
    g_once_init_leave (&id, g_enum_register_static ("GstMeshRenderGrid",
            values));
  return (GType) id;
}

/* ------------------------------------------------------------------------ */
/* The element */

#define DEFAULT_WIDTH 640
#define DEFAULT_HEIGHT 480
#define DEFAULT_CAMERA GST_MESH_RENDER_CAMERA_FOLLOW
#define DEFAULT_AZIMUTH 30.0
#define DEFAULT_ELEVATION 20.0
#define DEFAULT_DISTANCE 1.0
#define DEFAULT_FOV 40.0
#define DEFAULT_WIREFRAME FALSE
#define DEFAULT_BACKGROUND 0xff202428
#define DEFAULT_COLOR 0xffd8a860
#define DEFAULT_WIRE_COLOR 0xff101010
#define DEFAULT_GRID GST_MESH_RENDER_GRID_NONE
#define DEFAULT_GRID_COLOR 0xff686c70

enum
{
  PROP_0,
  PROP_WIDTH,
  PROP_HEIGHT,
  PROP_CAMERA,
  PROP_AZIMUTH,
  PROP_ELEVATION,
  PROP_DISTANCE,
  PROP_FOV,
  PROP_WIREFRAME,
  PROP_BACKGROUND,
  PROP_COLOR,
  PROP_WIRE_COLOR,
  PROP_GRID,
  PROP_GRID_COLOR,
  PROP_VIEW_BOX,
  PROP_BACKGROUND_COLOR,
  PROP_FOREGROUND_COLOR
};

/* An axis-aligned box, as centre and half extents. */
typedef struct
{
  double center[3];
  double half[3];
} MeshBox;

/* What one frame is drawn with: the properties, read once per frame. */
typedef struct
{
  GstMeshRenderCamera camera;
  double azimuth, elevation, distance, fov;
  gboolean wireframe;
  guint background, color, wire_color, grid_color;
  GstMeshRenderGrid grid;
  gboolean have_view_box;       /* view_box holds six numbers */
  double view_box[6];           /* min x y z, max x y z, for camera=fixed */
} MeshRenderSettings;

#define GST_TYPE_MESH_RENDER (gst_mesh_render_get_type ())
G_DECLARE_FINAL_TYPE (GstMeshRender, gst_mesh_render, GST, MESH_RENDER,
    GstBaseTransform)

struct _GstMeshRender
{
  GstBaseTransform parent;

  /* Properties, under the object lock. */
  gint width, height;
  MeshRenderSettings props;

  /* Everything below belongs to the streaming thread (set_caps, sink_event,
   * transform), and to start/stop when it is not running. */
  guint num_vertices;           /* from the caps, 0 = not negotiated */
  GstVideoInfo vinfo;
  gboolean reinit;              /* new mesh: new context on the next frame */

  guint32 *topology;            /* valid triangles, 3 indices each */
  guint topology_triangles;
  guint topology_vertices;      /* the vertex count the event declared */
  gboolean have_topology;
  gboolean warned_points;

  /* Per-frame work arrays, sized for num_vertices and the topology. */
  float *xyz;                   /* sanitised copy of the frame */
  float *normals;
  guint8 *bad;                  /* 1 = vertex had a non-finite coordinate */
  guint32 *indices;             /* triangles or points actually drawn */
  gsize xyz_cap, indices_cap;

  MeshBox fit;                  /* the box the camera is fitted to */
  gboolean fitted;
  gboolean warned_view_box;     /* camera=fixed without a usable view-box */

  OSMesaContext ctx;
  guint8 *pixels;               /* what OSMesa renders into, bottom-up RGBA */
  gint ctx_width, ctx_height;
};

#define gst_mesh_render_parent_class parent_class
static const GstMeshField fields[] = {
  {PROP_WIDTH, G_STRUCT_OFFSET (GstMeshRender, width)},
  {PROP_HEIGHT, G_STRUCT_OFFSET (GstMeshRender, height)},
  {PROP_CAMERA, G_STRUCT_OFFSET (GstMeshRender, props.camera)},
  {PROP_AZIMUTH, G_STRUCT_OFFSET (GstMeshRender, props.azimuth)},
  {PROP_ELEVATION, G_STRUCT_OFFSET (GstMeshRender, props.elevation)},
  {PROP_DISTANCE, G_STRUCT_OFFSET (GstMeshRender, props.distance)},
  {PROP_FOV, G_STRUCT_OFFSET (GstMeshRender, props.fov)},
  {PROP_WIREFRAME, G_STRUCT_OFFSET (GstMeshRender, props.wireframe)},
  {PROP_BACKGROUND_COLOR, G_STRUCT_OFFSET (GstMeshRender, props.background)},
  {PROP_FOREGROUND_COLOR, G_STRUCT_OFFSET (GstMeshRender, props.color)},
  {PROP_BACKGROUND, G_STRUCT_OFFSET (GstMeshRender, props.background)},
  {PROP_COLOR, G_STRUCT_OFFSET (GstMeshRender, props.color)},
  {PROP_WIRE_COLOR, G_STRUCT_OFFSET (GstMeshRender, props.wire_color)},
  {PROP_GRID, G_STRUCT_OFFSET (GstMeshRender, props.grid)},
  {PROP_GRID_COLOR, G_STRUCT_OFFSET (GstMeshRender, props.grid_color)},
  {0}
};

G_DEFINE_TYPE (GstMeshRender, gst_mesh_render, GST_TYPE_BASE_TRANSFORM)
GST_ELEMENT_REGISTER_DEFINE (meshrender, "meshrender", GST_RANK_MARGINAL,
    GST_TYPE_MESH_RENDER)

static GstStaticPadTemplate sink_template = GST_STATIC_PAD_TEMPLATE ("sink",
    GST_PAD_SINK, GST_PAD_ALWAYS, GST_STATIC_CAPS (GST_MESH_RAW_CAPS));

static GstStaticPadTemplate src_template = GST_STATIC_PAD_TEMPLATE ("src",
    GST_PAD_SRC, GST_PAD_ALWAYS, GST_STATIC_CAPS (VIDEO_CAPS));

/* ------------------------------------------------------------------------ */
/* Context and buffers */

static void
gst_mesh_render_free_context (GstMeshRender * self)
{
  /* Never current anywhere here: render_frame releases it every frame. */
  if (self->ctx)
    OSMesaDestroyContext (self->ctx);
  self->ctx = NULL;
  g_clear_pointer (&self->pixels, g_free);
  self->ctx_width = self->ctx_height = 0;
}

static void
gst_mesh_render_free_arrays (GstMeshRender * self)
{
  g_clear_pointer (&self->xyz, g_free);
  g_clear_pointer (&self->normals, g_free);
  g_clear_pointer (&self->bad, g_free);
  g_clear_pointer (&self->indices, g_free);
  self->xyz_cap = self->indices_cap = 0;
}

static void
gst_mesh_render_clear_topology (GstMeshRender * self)
{
  g_clear_pointer (&self->topology, g_free);
  self->topology_triangles = self->topology_vertices = 0;
  self->have_topology = FALSE;
}

static gboolean
gst_mesh_render_ensure_context (GstMeshRender * self, gint width, gint height)
{
  static const int attribs[] = {
    OSMESA_FORMAT, OSMESA_RGBA,
    OSMESA_DEPTH_BITS, 24,
    OSMESA_STENCIL_BITS, 0,
    OSMESA_ACCUM_BITS, 0,
    OSMESA_PROFILE, OSMESA_COMPAT_PROFILE,
    OSMESA_CONTEXT_MAJOR_VERSION, 2,
    OSMESA_CONTEXT_MINOR_VERSION, 1,
    0
  };

  /* A new vertex count or a new size: start afresh. */
  if (self->ctx && !self->reinit && self->ctx_width == width
      && self->ctx_height == height)
    return TRUE;

  gst_mesh_render_free_context (self);
  self->reinit = FALSE;

  if (!mesh_gl_load ()) {
    GST_ELEMENT_ERROR (self, LIBRARY, INIT, ("OSMesa lacks OpenGL 1.x"),
        ("OSMesaGetProcAddress did not find every entry point"));
    return FALSE;
  }
  self->ctx = OSMesaCreateContextAttribs (attribs, NULL);
  if (!self->ctx) {
    GST_ELEMENT_ERROR (self, LIBRARY, INIT,
        ("Could not create an OSMesa context"),
        ("OSMesaCreateContextAttribs (RGBA, depth 24, GL 2.1 compat) failed"));
    return FALSE;
  }
  self->pixels = g_try_malloc ((gsize) width * height * 4);
  if (!self->pixels) {
    GST_ELEMENT_ERROR (self, RESOURCE, NO_SPACE_LEFT, (NULL),
        ("no memory for a %dx%d framebuffer", width, height));
    gst_mesh_render_free_context (self);
    return FALSE;
  }
  self->ctx_width = width;
  self->ctx_height = height;
  GST_INFO_OBJECT (self, "new OSMesa context %dx%d", width, height);
  return TRUE;
}

static gboolean
gst_mesh_render_ensure_arrays (GstMeshRender * self, guint nv, gsize ni)
{
  if (self->xyz_cap < nv) {
    gst_mesh_render_free_arrays (self);
    self->xyz = g_try_new (float, (gsize) nv * 3);
    self->normals = g_try_new (float, (gsize) nv * 3);
    self->bad = g_try_new (guint8, nv);
    if (!self->xyz || !self->normals || !self->bad) {
      gst_mesh_render_free_arrays (self);
      return FALSE;
    }
    self->xyz_cap = nv;
  }
  if (self->indices_cap < ni) {
    g_free (self->indices);
    self->indices = g_try_new (guint32, ni);
    self->indices_cap = self->indices ? ni : 0;
    if (!self->indices)
      return FALSE;
  }
  return TRUE;
}

/* ------------------------------------------------------------------------ */
/* Geometry */

/* Copies the frame into self->xyz, marks non-finite vertices in self->bad and
 * replaces them by the box centre (so every array entry is finite). Returns
 * the number of finite vertices; *box is their bounding box. */
static guint
gst_mesh_render_load (GstMeshRender * self, const guint8 * data, guint nv,
    MeshBox * box)
{
  double lo[3] = { G_MAXDOUBLE, G_MAXDOUBLE, G_MAXDOUBLE };
  double hi[3] = { -G_MAXDOUBLE, -G_MAXDOUBLE, -G_MAXDOUBLE };
  guint i, k, good = 0;

  for (i = 0; i < nv; i++) {
    float *p = self->xyz + 3 * (gsize) i;
    gboolean finite = TRUE;

    for (k = 0; k < 3; k++) {
      guint32 bits;
      memcpy (&bits, data + 12 * (gsize) i + 4 * k, 4);
      bits = GUINT32_FROM_LE (bits);
      memcpy (&p[k], &bits, 4);
      finite = finite && isfinite (p[k]);
    }
    self->bad[i] = !finite;
    if (!finite)
      continue;
    good++;
    for (k = 0; k < 3; k++) {
      lo[k] = MIN (lo[k], p[k]);
      hi[k] = MAX (hi[k], p[k]);
    }
  }

  for (k = 0; k < 3; k++) {
    box->center[k] = good ? 0.5 * lo[k] + 0.5 * hi[k] : 0.0;
    box->half[k] = good ? 0.5 * hi[k] - 0.5 * lo[k] : 0.0;
  }
  if (good < nv) {
    for (i = 0; i < nv; i++) {
      if (!self->bad[i])
        continue;
      for (k = 0; k < 3; k++)
        self->xyz[3 * (gsize) i + k] = (float) box->center[k];
    }
  }
  return good;
}

static double
box_radius (const MeshBox * b)
{
  return sqrt (b->half[0] * b->half[0] + b->half[1] * b->half[1]
      + b->half[2] * b->half[2]);
}

/* A box the camera can be fitted to: finite, with a size that floats can
 * resolve around its centre. */
static gboolean
box_usable (const MeshBox * b)
{
  double r = box_radius (b), c = 0.0;
  int k;

  for (k = 0; k < 3; k++)
    c = MAX (c, fabs (b->center[k]));
  return isfinite (r) && r > 1e-30 && r > 1e-6 * c;
}

/* camera=follow: how far the view's centre moves each frame towards the
 * mesh's (an exponential average over about ten frames, so that a wing
 * flap does not shake the view). */
#define FOLLOW_SMOOTHING 0.1

/* camera=follow: moves fit (the first frame's size) towards box's centre,
 * then as little further as keeps box inside fit on each axis, or centres
 * it where box is the larger: the subject stays in view at one scale. */
static void
box_follow (MeshBox * fit, const MeshBox * box)
{
  int k;

  for (k = 0; k < 3; k++) {
    double c = fit->center[k] + FOLLOW_SMOOTHING *
        (box->center[k] - fit->center[k]);
    double room = fit->half[k] - box->half[k];

    if (room < 0.0)
      c = box->center[k];
    else
      c = CLAMP (c, box->center[k] - room, box->center[k] + room);
    fit->center[k] = c;
  }
}

/* Grows b to hold the cloth scene's cylinder, from the ground up. */
static void
box_add_cloth_scene (MeshBox * b)
{
  const double lo[3] = { -MW_CLOTH_CYL_RADIUS, 0.0, -MW_CLOTH_CYL_RADIUS };
  const double hi[3] = { MW_CLOTH_CYL_RADIUS, MW_CLOTH_CYL_TOP,
    MW_CLOTH_CYL_RADIUS
  };
  int k;

  for (k = 0; k < 3; k++) {
    double l = MIN (b->center[k] - b->half[k], lo[k]);
    double u = MAX (b->center[k] + b->half[k], hi[k]);
    b->center[k] = 0.5 * l + 0.5 * u;
    b->half[k] = 0.5 * u - 0.5 * l;
  }
}

/* Area-weighted vertex normals of the triangles in idx (n_tri of them).
 * Face normals are computed in double and divided by scale^2 (scale: the
 * size of the mesh) so that the float sums neither underflow nor overflow
 * for meshes measured in nanometres or light years. */
static void
compute_normals (const float *xyz, guint nv, const guint32 * idx,
    guint n_tri, double scale, float *normals)
{
  double inv = (scale > 0.0 && isfinite (scale)) ? 1.0 / (scale * scale) : 1.0;
  guint t, i, k;

  memset (normals, 0, sizeof (float) * 3 * (gsize) nv);
  for (t = 0; t < n_tri; t++) {
    const guint32 *v = idx + 3 * (gsize) t;
    const float *a = xyz + 3 * (gsize) v[0];
    const float *b = xyz + 3 * (gsize) v[1];
    const float *c = xyz + 3 * (gsize) v[2];
    double e1[3], e2[3];
    float n[3];

    for (k = 0; k < 3; k++) {
      e1[k] = (double) b[k] - a[k];
      e2[k] = (double) c[k] - a[k];
    }
    /* The cross product's length is twice the area: that is the weight. */
    n[0] = (float) ((e1[1] * e2[2] - e1[2] * e2[1]) * inv);
    n[1] = (float) ((e1[2] * e2[0] - e1[0] * e2[2]) * inv);
    n[2] = (float) ((e1[0] * e2[1] - e1[1] * e2[0]) * inv);
    for (i = 0; i < 3; i++) {
      float *o = normals + 3 * (gsize) v[i];
      o[0] += n[0];
      o[1] += n[1];
      o[2] += n[2];
    }
  }
  for (i = 0; i < nv; i++) {
    float *o = normals + 3 * (gsize) i;
    float len = sqrtf (o[0] * o[0] + o[1] * o[1] + o[2] * o[2]);

    if (len > 0.0f && isfinite (len)) {
      o[0] /= len;
      o[1] /= len;
      o[2] /= len;
    } else {
      o[0] = 0.0f;
      o[1] = 1.0f;
      o[2] = 0.0f;
    }
  }
}

/* ------------------------------------------------------------------------ */
/* Camera */

typedef struct
{
  double proj[16];              /* column-major, as glLoadMatrixd wants */
  double view[16];
} MeshCamera;

static void
vec_normalize (double v[3])
{
  double l = sqrt (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]);

  if (l > 0.0) {
    v[0] /= l;
    v[1] /= l;
    v[2] /= l;
  }
}

/* The camera looks at the box centre from (azimuth, elevation), at the
 * distance where the box's eight corners just fit the view (5% margin), but
 * never inside the box's bounding sphere; that times the distance property.
 * scene_radius bounds everything drawn (mesh and guides) around the centre:
 * it sets the clipping planes, not the framing. */
static void
camera_setup (MeshCamera * cam, const MeshBox * box, double scene_radius,
    const MeshRenderSettings * s, double aspect)
{
  double r = box_radius (box);
  double half_v = s->fov * G_PI / 360.0;
  double tan_v = tan (half_v), tan_h = tan_v * aspect;
  double az = s->azimuth * G_PI / 180.0, el = s->elevation * G_PI / 180.0;
  /* Direction from the centre to the eye; up is its derivative in
   * elevation, so it stays perpendicular to the view even at +-90 degrees. */
  double dir[3] = { cos (el) * sin (az), sin (el), cos (el) * cos (az) };
  double up[3] = { -sin (el) * sin (az), cos (el), -sin (el) * cos (az) };
  double side[3], eye[3], fit = 1.1 * r, dist, znear, zfar;
  int k, c;

  side[0] = up[1] * dir[2] - up[2] * dir[1];
  side[1] = up[2] * dir[0] - up[0] * dir[2];
  side[2] = up[0] * dir[1] - up[1] * dir[0];
  vec_normalize (side);

  for (c = 0; c < 8; c++) {
    double rel[3], x = 0, y = 0, z = 0;
    for (k = 0; k < 3; k++) {
      rel[k] = (c >> k & 1) ? box->half[k] : -box->half[k];
      x += rel[k] * side[k];
      y += rel[k] * up[k];
      z += rel[k] * dir[k];
    }
    fit = MAX (fit, 1.05 * (z + fabs (x) / tan_h));
    fit = MAX (fit, 1.05 * (z + fabs (y) / tan_v));
  }
  dist = s->distance * fit;
  for (k = 0; k < 3; k++)
    eye[k] = box->center[k] + dist * dir[k];

  /* Rows of the view rotation: side, up, dir (the camera looks along -dir). */
  memset (cam->view, 0, sizeof (cam->view));
  for (k = 0; k < 3; k++) {
    cam->view[4 * k + 0] = side[k];
    cam->view[4 * k + 1] = up[k];
    cam->view[4 * k + 2] = dir[k];
  }
  cam->view[12] = -(side[0] * eye[0] + side[1] * eye[1] + side[2] * eye[2]);
  cam->view[13] = -(up[0] * eye[0] + up[1] * eye[1] + up[2] * eye[2]);
  cam->view[14] = -(dir[0] * eye[0] + dir[1] * eye[1] + dir[2] * eye[2]);
  cam->view[15] = 1.0;

  scene_radius = MAX (scene_radius, r) * 1.01;
  zfar = dist + scene_radius;
  znear = MAX (dist - scene_radius, zfar * 1e-4);
  memset (cam->proj, 0, sizeof (cam->proj));
  cam->proj[0] = 1.0 / tan_h;
  cam->proj[5] = 1.0 / tan_v;
  cam->proj[10] = (zfar + znear) / (znear - zfar);
  cam->proj[11] = -1.0;
  cam->proj[14] = 2.0 * zfar * znear / (znear - zfar);
}

/* ------------------------------------------------------------------------ */
/* Drawing */

static void
set_color (guint argb)
{
  mgl.Color4ub ((argb >> 16) & 0xff, (argb >> 8) & 0xff, argb & 0xff,
      argb >> 24);
}

/* Where the ground grid goes: its height, centre (x, z) and half width. For
 * grid=cylinder the box already holds the cylinder (box_add_cloth_scene).
 * Returns how far from the box centre the guides reach, for the clipping
 * planes; 0 without guides. */
static double
guides_place (const MeshBox * box, GstMeshRenderGrid grid, double *ground,
    double gc[2], double *half)
{
  double h = MAX (box->half[0], box->half[2]), dx, dy, dz;

  if (grid == GST_MESH_RENDER_GRID_NONE)
    return 0.0;
  if (grid == GST_MESH_RENDER_GRID_CYLINDER) {
    /* The scene's ground, around the cylinder's axis. */
    *ground = 0.0;
    gc[0] = gc[1] = 0.0;
    h += MAX (fabs (box->center[0]), fabs (box->center[2]));
  } else {
    /* A little below the box, so a mesh lying on it does not touch it. */
    *ground = box->center[1] - box->half[1] - 0.01 * box_radius (box);
    gc[0] = box->center[0];
    gc[1] = box->center[2];
    if (!(h > 0.0))
      h = box_radius (box);
  }
  *half = 1.5 * h;
  dx = fabs (gc[0] - box->center[0]) + *half;
  dz = fabs (gc[1] - box->center[2]) + *half;
  dy = fabs (box->center[1] - *ground);
  return sqrt (dx * dx + dy * dy + dz * dz);
}

static void
draw_guides (GstMeshRenderGrid grid, double ground, const double gc[2],
    double half, guint color)
{
  int i;

  set_color (color);
  mgl.Begin (GL_LINES);
  for (i = 0; i <= GRID_CELLS; i++) {
    double t = -half + 2.0 * half * i / GRID_CELLS;
    mgl.Vertex3d (gc[0] + t, ground, gc[1] - half);
    mgl.Vertex3d (gc[0] + t, ground, gc[1] + half);
    mgl.Vertex3d (gc[0] - half, ground, gc[1] + t);
    mgl.Vertex3d (gc[0] + half, ground, gc[1] + t);
  }
  if (grid == GST_MESH_RENDER_GRID_CYLINDER) {
    for (i = 0; i < CYL_SEGMENTS; i++) {
      double a0 = 2.0 * G_PI * i / CYL_SEGMENTS;
      double a1 = 2.0 * G_PI * (i + 1) / CYL_SEGMENTS;
      /* Drawn 3% inside the real one: the cloth's flat triangles cut the
       * corner of the rim, and the outline must not show through them. */
      double r = 0.97 * MW_CLOTH_CYL_RADIUS, top = 0.97 * MW_CLOTH_CYL_TOP;
      mgl.Vertex3d (r * cos (a0), 0.0, r * sin (a0));
      mgl.Vertex3d (r * cos (a1), 0.0, r * sin (a1));
      mgl.Vertex3d (r * cos (a0), top, r * sin (a0));
      mgl.Vertex3d (r * cos (a1), top, r * sin (a1));
      if (i % (CYL_SEGMENTS / CYL_VERTICALS) == 0) {
        mgl.Vertex3d (r * cos (a0), 0.0, r * sin (a0));
        mgl.Vertex3d (r * cos (a0), top, r * sin (a0));
      }
    }
  }
  mgl.End ();
}

/* Renders one frame into self->pixels. The context is current only inside. */
static gboolean
gst_mesh_render_draw (GstMeshRender * self, const MeshRenderSettings * s,
    const MeshBox * box, guint n_tri, guint n_points)
{
  static const GLfloat light_dir[4] = { -0.3f, 0.3f, 1.0f, 0.0f };
  static const GLfloat light_ambient[4] = { 0.22f, 0.22f, 0.22f, 1.0f };
  static const GLfloat light_diffuse[4] = { 0.85f, 0.85f, 0.85f, 1.0f };
  static const GLfloat light_specular[4] = { 0.35f, 0.35f, 0.35f, 1.0f };
  static const GLfloat mat_specular[4] = { 0.3f, 0.3f, 0.3f, 1.0f };
  static const GLfloat no_ambient[4] = { 0.0f, 0.0f, 0.0f, 1.0f };
  gint w = self->ctx_width, h = self->ctx_height;
  guint bg = s->background;
  MeshCamera cam;
  double ground = 0.0, gc[2] = { 0.0, 0.0 }, ghalf = 0.0, reach;
  GLenum err;

  if (!OSMesaMakeCurrent (self->ctx, self->pixels, GL_UNSIGNED_BYTE, w, h)) {
    GST_ELEMENT_ERROR (self, LIBRARY, FAILED, (NULL),
        ("OSMesaMakeCurrent %dx%d failed", w, h));
    return FALSE;
  }

  reach = guides_place (box, s->grid, &ground, gc, &ghalf);
  camera_setup (&cam, box, reach, s, (double) w / h);

  mgl.Viewport (0, 0, w, h);
  mgl.ClearColor (((bg >> 16) & 0xff) / 255.0f, ((bg >> 8) & 0xff) / 255.0f,
      (bg & 0xff) / 255.0f, (bg >> 24) / 255.0f);
  mgl.Clear (GL_COLOR_BUFFER_BIT | GL_DEPTH_BUFFER_BIT);
  mgl.Enable (GL_DEPTH_TEST);
  mgl.DepthFunc (GL_LEQUAL);
  mgl.Disable (GL_CULL_FACE);
  mgl.Disable (GL_BLEND);
  mgl.Disable (GL_DITHER);
  mgl.ShadeModel (GL_SMOOTH);

  mgl.MatrixMode (GL_PROJECTION);
  mgl.LoadMatrixd (cam.proj);
  mgl.MatrixMode (GL_MODELVIEW);
  /* The light is given in eye space: it moves with the camera. */
  mgl.LoadIdentity ();
  mgl.Lightfv (GL_LIGHT0, GL_POSITION, light_dir);
  mgl.Lightfv (GL_LIGHT0, GL_AMBIENT, light_ambient);
  mgl.Lightfv (GL_LIGHT0, GL_DIFFUSE, light_diffuse);
  mgl.Lightfv (GL_LIGHT0, GL_SPECULAR, light_specular);
  mgl.LightModelfv (GL_LIGHT_MODEL_AMBIENT, no_ambient);
  mgl.LightModeli (GL_LIGHT_MODEL_TWO_SIDE, GL_TRUE);
  mgl.Materialfv (GL_FRONT_AND_BACK, GL_SPECULAR, mat_specular);
  mgl.Materialf (GL_FRONT_AND_BACK, GL_SHININESS, 24.0f);
  mgl.ColorMaterial (GL_FRONT_AND_BACK, GL_AMBIENT_AND_DIFFUSE);
  mgl.LoadMatrixd (cam.view);

  if (s->grid != GST_MESH_RENDER_GRID_NONE)
    draw_guides (s->grid, ground, gc, ghalf, s->grid_color);

  mgl.EnableClientState (GL_VERTEX_ARRAY);
  mgl.VertexPointer (3, GL_FLOAT, 0, self->xyz);
  if (n_tri > 0) {
    mgl.EnableClientState (GL_NORMAL_ARRAY);
    mgl.NormalPointer (GL_FLOAT, 0, self->normals);
    mgl.Enable (GL_LIGHTING);
    mgl.Enable (GL_LIGHT0);
    mgl.Enable (GL_COLOR_MATERIAL);
    set_color (s->color);
    mgl.DrawElements (GL_TRIANGLES, (GLsizei) (3 * n_tri), GL_UNSIGNED_INT,
        self->indices);
    mgl.Disable (GL_COLOR_MATERIAL);
    mgl.Disable (GL_LIGHTING);
    mgl.DisableClientState (GL_NORMAL_ARRAY);
    if (s->wireframe) {
      /* Pull the edges towards the camera so they win the depth test over
       * their own triangles (the grid, plain lines, is not moved). */
      mgl.Enable (GL_POLYGON_OFFSET_LINE);
      mgl.PolygonOffset (-1.0f, -1.0f);
      mgl.PolygonMode (GL_FRONT_AND_BACK, GL_LINE);
      mgl.LineWidth (1.0f);
      set_color (s->wire_color);
      mgl.DrawElements (GL_TRIANGLES, (GLsizei) (3 * n_tri), GL_UNSIGNED_INT,
          self->indices);
      mgl.PolygonMode (GL_FRONT_AND_BACK, GL_FILL);
      mgl.Disable (GL_POLYGON_OFFSET_LINE);
    }
  } else if (n_points > 0) {
    mgl.PointSize (MAX (2.0f, MIN (w, h) / 160.0f));
    set_color (s->color);
    mgl.DrawElements (GL_POINTS, (GLsizei) n_points, GL_UNSIGNED_INT,
        self->indices);
  }
  mgl.DisableClientState (GL_VERTEX_ARRAY);

  /* OSMesa copies the image into self->pixels on glFinish. */
  mgl.Finish ();
  err = mgl.GetError ();
  if (err != GL_NO_ERROR)
    GST_WARNING_OBJECT (self, "GL error 0x%x", err);

  OSMesaMakeCurrent (NULL, NULL, GL_UNSIGNED_BYTE, 0, 0);
  return TRUE;
}

/* Copies the bottom-up RGBA render into the frame, top row first, in the
 * negotiated channel order. */
static void
write_frame (GstVideoFrame * frame, const guint8 * rgba, gint w, gint h)
{
  GstVideoFormat fmt = GST_VIDEO_FRAME_FORMAT (frame);
  gint stride = GST_VIDEO_FRAME_PLANE_STRIDE (frame, 0);
  guint8 *dst = GST_VIDEO_FRAME_PLANE_DATA (frame, 0);
  gint x, y;

  for (y = 0; y < h; y++) {
    const guint8 *s = rgba + (gsize) (h - 1 - y) * w * 4;
    guint8 *d = dst + (gsize) y * stride;

    switch (fmt) {
      case GST_VIDEO_FORMAT_RGBA:
        memcpy (d, s, (gsize) w * 4);
        break;
      case GST_VIDEO_FORMAT_RGBx:
        for (x = 0; x < w; x++, s += 4, d += 4) {
          d[0] = s[0];
          d[1] = s[1];
          d[2] = s[2];
          d[3] = 0xff;
        }
        break;
      case GST_VIDEO_FORMAT_BGRA:
        for (x = 0; x < w; x++, s += 4, d += 4) {
          d[0] = s[2];
          d[1] = s[1];
          d[2] = s[0];
          d[3] = s[3];
        }
        break;
      default:
        g_assert_not_reached ();
    }
  }
}

/* ------------------------------------------------------------------------ */
/* GstBaseTransform */

static GstFlowReturn
gst_mesh_render_transform (GstBaseTransform * trans, GstBuffer * inbuf,
    GstBuffer * outbuf)
{
  GstMeshRender *self = GST_MESH_RENDER (trans);
  guint nv = self->num_vertices;
  gsize expected = (gsize) nv * 3 * sizeof (float);
  MeshRenderSettings s;
  MeshBox box;
  GstMapInfo map;
  GstVideoFrame frame;
  gboolean triangles;
  guint good, n_tri = 0, n_points = 0, t, i;
  gsize ni;

  if (nv == 0 || GST_VIDEO_INFO_FORMAT (&self->vinfo) ==
      GST_VIDEO_FORMAT_UNKNOWN) {
    GST_ELEMENT_ERROR (self, CORE, NEGOTIATION, (NULL), ("no caps yet"));
    return GST_FLOW_NOT_NEGOTIATED;
  }
  if (gst_buffer_get_size (inbuf) != expected) {
    GST_ELEMENT_ERROR (self, STREAM, FORMAT,
        ("Mesh frame of the wrong size"),
        ("buffer has %" G_GSIZE_FORMAT " bytes, the caps' %u vertices need %"
            G_GSIZE_FORMAT, gst_buffer_get_size (inbuf), nv, expected));
    return GST_FLOW_ERROR;
  }

  GST_OBJECT_LOCK (self);
  s = self->props;
  GST_OBJECT_UNLOCK (self);

  triangles = self->have_topology && self->topology_vertices == nv
      && self->topology_triangles > 0;
  if (!triangles && !self->warned_points) {
    GST_ELEMENT_WARNING (self, STREAM, FORMAT,
        ("No topology for %u vertices: drawing points", nv),
        ("no meshwave-topology event with this vertex count before the "
            "buffer"));
    self->warned_points = TRUE;
  }
  ni = triangles ? 3 * (gsize) self->topology_triangles : nv;
  if (!gst_mesh_render_ensure_arrays (self, nv, ni)) {
    GST_ELEMENT_ERROR (self, RESOURCE, NO_SPACE_LEFT, (NULL),
        ("no memory for %u vertices", nv));
    return GST_FLOW_ERROR;
  }

  if (!gst_buffer_map (inbuf, &map, GST_MAP_READ)) {
    GST_ELEMENT_ERROR (self, RESOURCE, READ, (NULL), ("cannot map input"));
    return GST_FLOW_ERROR;
  }
  good = gst_mesh_render_load (self, map.data, nv, &box);
  gst_buffer_unmap (inbuf, &map);

  /* The camera: the given box, or refit per frame, or once from the first
   * frame whose box is usable; until then (and for unusable boxes) a unit
   * box. */
  if (s.camera == GST_MESH_RENDER_CAMERA_FIXED) {
    MeshBox given;
    gboolean ok = s.have_view_box;

    for (i = 0; ok && i < 3; i++) {
      given.center[i] = 0.5 * s.view_box[i] + 0.5 * s.view_box[i + 3];
      given.half[i] = 0.5 * s.view_box[i + 3] - 0.5 * s.view_box[i];
      ok = given.half[i] >= 0.0;
    }
    if (ok && box_usable (&given)) {
      self->fit = given;
      self->fitted = TRUE;
    } else if (!self->warned_view_box) {
      self->warned_view_box = TRUE;
      GST_ELEMENT_WARNING (self, RESOURCE, SETTINGS, (NULL),
          ("camera=fixed needs a view-box of six finite numbers, min <= max, "
              "with some extent: fitting the first frame instead"));
    }
  }
  if (box_usable (&box) && (!self->fitted
          || s.camera == GST_MESH_RENDER_CAMERA_PER_FRAME)) {
    self->fit = box;
    self->fitted = TRUE;
  } else if (box_usable (&box) && s.camera == GST_MESH_RENDER_CAMERA_FOLLOW
      && s.grid != GST_MESH_RENDER_GRID_CYLINDER) {
    /* (With the cloth scene drawn, the scene is the subject: keep still.) */
    box_follow (&self->fit, &box);
  }
  if (!self->fitted) {
    for (i = 0; i < 3; i++)
      box.half[i] = 1.0 / sqrt (3.0);
  } else {
    box = self->fit;
  }
  if (s.grid == GST_MESH_RENDER_GRID_CYLINDER)
    box_add_cloth_scene (&box);

  /* What to draw: triangles (or points) whose vertices are all finite. */
  if (triangles) {
    const guint32 *tri = self->topology;
    for (t = 0; t < self->topology_triangles; t++, tri += 3) {
      if (self->bad[tri[0]] || self->bad[tri[1]] || self->bad[tri[2]])
        continue;
      memcpy (self->indices + 3 * (gsize) n_tri, tri, 3 * sizeof (guint32));
      n_tri++;
    }
    compute_normals (self->xyz, nv, self->indices, n_tri, box_radius (&box),
        self->normals);
  } else {
    for (i = 0; i < nv; i++)
      if (!self->bad[i])
        self->indices[n_points++] = i;
  }
  if (good < nv)
    GST_LOG_OBJECT (self, "%u of %u vertices not finite, skipped", nv - good,
        nv);

  if (!gst_mesh_render_ensure_context (self, GST_VIDEO_INFO_WIDTH
          (&self->vinfo), GST_VIDEO_INFO_HEIGHT (&self->vinfo)))
    return GST_FLOW_ERROR;
  if (!gst_mesh_render_draw (self, &s, &box, n_tri, n_points))
    return GST_FLOW_ERROR;

  if (!gst_video_frame_map (&frame, &self->vinfo, outbuf, GST_MAP_WRITE)) {
    GST_ELEMENT_ERROR (self, RESOURCE, WRITE, (NULL), ("cannot map output"));
    return GST_FLOW_ERROR;
  }
  write_frame (&frame, self->pixels, self->ctx_width, self->ctx_height);
  gst_video_frame_unmap (&frame);
  return GST_FLOW_OK;
}

/* Mesh caps to video caps and back: the framerate carries over, the rest
 * comes from the other side's template. */
static GstCaps *
gst_mesh_render_transform_caps (GstBaseTransform * trans,
    GstPadDirection direction, GstCaps * caps, GstCaps * filter)
{
  GstPad *other = direction == GST_PAD_SINK ? trans->srcpad : trans->sinkpad;
  GstCaps *templ = gst_pad_get_pad_template_caps (other);
  GstCaps *res = gst_caps_new_empty ();
  guint i;

  for (i = 0; i < gst_caps_get_size (caps); i++) {
    const GValue *fr =
        gst_structure_get_value (gst_caps_get_structure (caps, i),
        "framerate");
    GstCaps *one = gst_caps_copy (templ);

    if (fr)
      gst_caps_set_value (one, "framerate", fr);
    res = gst_caps_merge (res, one);
  }
  gst_caps_unref (templ);

  if (filter) {
    GstCaps *tmp = gst_caps_intersect_full (filter, res,
        GST_CAPS_INTERSECT_FIRST);
    gst_caps_unref (res);
    res = tmp;
  }
  GST_DEBUG_OBJECT (trans, "%s %" GST_PTR_FORMAT " -> %" GST_PTR_FORMAT,
      direction == GST_PAD_SINK ? "sink" : "src", (gpointer) caps,
      (gpointer) res);
  return res;
}

static GstCaps *
gst_mesh_render_fixate_caps (GstBaseTransform * trans,
    GstPadDirection direction, GstCaps * caps, GstCaps * othercaps)
{
  GstMeshRender *self = GST_MESH_RENDER (trans);

  othercaps = gst_caps_truncate (othercaps);
  if (direction == GST_PAD_SINK) {
    GstStructure *s;
    gint w, h;

    othercaps = gst_caps_make_writable (othercaps);
    s = gst_caps_get_structure (othercaps, 0);
    GST_OBJECT_LOCK (self);
    w = self->width;
    h = self->height;
    GST_OBJECT_UNLOCK (self);
    gst_structure_fixate_field_nearest_int (s, "width", w);
    gst_structure_fixate_field_nearest_int (s, "height", h);
    gst_structure_fixate_field_string (s, "format", "RGBA");
    gst_structure_fixate_field_nearest_fraction (s, "pixel-aspect-ratio", 1,
        1);
    /* No input framerate: variable (0/1). */
    gst_structure_fixate_field_nearest_fraction (s, "framerate", 0, 1);
  }
  return gst_caps_fixate (othercaps);
}

static gboolean
gst_mesh_render_set_caps (GstBaseTransform * trans, GstCaps * incaps,
    GstCaps * outcaps)
{
  GstMeshRender *self = GST_MESH_RENDER (trans);
  guint nv, nt;
  gint fps_n, fps_d;
  GstVideoInfo info;

  if (!gst_mesh_caps_parse (incaps, &nv, &nt, &fps_n, &fps_d) || nv == 0) {
    GST_WARNING_OBJECT (self, "bad mesh caps %" GST_PTR_FORMAT,
        (gpointer) incaps);
    return FALSE;
  }
  if (!gst_video_info_from_caps (&info, outcaps)) {
    GST_WARNING_OBJECT (self, "bad video caps %" GST_PTR_FORMAT,
        (gpointer) outcaps);
    return FALSE;
  }

  if (nv != self->num_vertices) {
    /* Another mesh: fit the camera again, warn again if it has no topology. */
    self->fitted = FALSE;
    self->warned_points = FALSE;
    self->reinit = TRUE;
  }
  self->num_vertices = nv;
  self->vinfo = info;
  GST_INFO_OBJECT (self, "%u vertices (%u triangles in caps) -> %dx%d %s",
      nv, nt, GST_VIDEO_INFO_WIDTH (&info), GST_VIDEO_INFO_HEIGHT (&info),
      gst_video_format_to_string (GST_VIDEO_INFO_FORMAT (&info)));
  return TRUE;
}

static gboolean
gst_mesh_render_transform_size (GstBaseTransform * trans,
    GstPadDirection direction, GstCaps * caps, gsize size, GstCaps * othercaps,
    gsize * othersize)
{
  if (direction == GST_PAD_SINK) {
    GstVideoInfo info;

    if (!gst_video_info_from_caps (&info, othercaps))
      return FALSE;
    *othersize = GST_VIDEO_INFO_SIZE (&info);
  } else {
    guint nv, nt;
    gint n, d;

    if (!gst_mesh_caps_parse (othercaps, &nv, &nt, &n, &d))
      return FALSE;
    *othersize = (gsize) nv * 3 * sizeof (float);
  }
  return TRUE;
}

/* A video buffer pool when downstream offers none, so frames are recycled. */
static gboolean
gst_mesh_render_decide_allocation (GstBaseTransform * trans, GstQuery * query)
{
  GstCaps *caps;
  GstVideoInfo info;
  GstBufferPool *pool = NULL;
  guint size = 0, min = 0, max = 0;
  GstStructure *config;

  gst_query_parse_allocation (query, &caps, NULL);
  if (!caps || !gst_video_info_from_caps (&info, caps))
    return FALSE;

  if (gst_query_get_n_allocation_pools (query) > 0)
    gst_query_parse_nth_allocation_pool (query, 0, &pool, &size, &min, &max);
  if (!pool) {
    pool = gst_video_buffer_pool_new ();
    size = GST_VIDEO_INFO_SIZE (&info);
    config = gst_buffer_pool_get_config (pool);
    gst_buffer_pool_config_set_params (config, caps, size, min, max);
    if (gst_query_find_allocation_meta (query, GST_VIDEO_META_API_TYPE, NULL))
      gst_buffer_pool_config_add_option (config,
          GST_BUFFER_POOL_OPTION_VIDEO_META);
    gst_buffer_pool_set_config (pool, config);
    if (gst_query_get_n_allocation_pools (query) > 0)
      gst_query_set_nth_allocation_pool (query, 0, pool, size, min, max);
    else
      gst_query_add_allocation_pool (query, pool, size, min, max);
  }
  gst_object_unref (pool);

  return GST_BASE_TRANSFORM_CLASS (parent_class)->decide_allocation (trans,
      query);
}

/* Keeps the triangles whose three indices are below num_vertices. */
static void
gst_mesh_render_set_topology (GstMeshRender * self, guint num_vertices,
    guint num_triangles, GstBuffer * buf)
{
  GstMapInfo map;
  guint t, kept = 0, n;

  gst_mesh_render_clear_topology (self);
  if (!gst_buffer_map (buf, &map, GST_MAP_READ))
    return;
  n = MIN (num_triangles, map.size / 12);
  if (n < num_triangles)
    GST_WARNING_OBJECT (self, "topology event: %u triangles announced, %u "
        "present", num_triangles, n);
  self->topology = g_try_new (guint32, 3 * (gsize) MAX (n, 1));
  if (self->topology) {
    for (t = 0; t < n; t++) {
      guint32 v[3];
      memcpy (v, map.data + 12 * (gsize) t, 12);
      if (v[0] >= num_vertices || v[1] >= num_vertices
          || v[2] >= num_vertices)
        continue;
      memcpy (self->topology + 3 * (gsize) kept++, v, 12);
    }
    if (kept < n)
      GST_WARNING_OBJECT (self, "topology event: dropped %u triangles with "
          "indices >= %u", n - kept, num_vertices);
    self->topology_triangles = kept;
    self->topology_vertices = num_vertices;
    self->have_topology = TRUE;
    self->warned_points = FALSE;
  }
  gst_buffer_unmap (buf, &map);
  GST_DEBUG_OBJECT (self, "topology: %u vertices, %u triangles", num_vertices,
      kept);
}

static gboolean
gst_mesh_render_sink_event (GstBaseTransform * trans, GstEvent * event)
{
  GstMeshRender *self = GST_MESH_RENDER (trans);
  guint nv = 0, nt = 0;
  GstBuffer *tri = NULL;

  if (GST_EVENT_TYPE (event) == GST_EVENT_CUSTOM_DOWNSTREAM_STICKY
      && gst_mesh_topology_event_parse (event, &nv, &nt, &tri)) {
    if (tri) {
      gst_mesh_render_set_topology (self, nv, nt, tri);
      gst_buffer_unref (tri);
    }
    /* Video downstream has no use for it. */
    gst_event_unref (event);
    return TRUE;
  }
  return GST_BASE_TRANSFORM_CLASS (parent_class)->sink_event (trans, event);
}

static gboolean
gst_mesh_render_start (GstBaseTransform * trans)
{
  GstMeshRender *self = GST_MESH_RENDER (trans);

  self->num_vertices = 0;
  gst_video_info_init (&self->vinfo);
  self->fitted = FALSE;
  self->warned_points = FALSE;
  self->warned_view_box = FALSE;
  self->reinit = TRUE;
  return TRUE;
}

static gboolean
gst_mesh_render_stop (GstBaseTransform * trans)
{
  GstMeshRender *self = GST_MESH_RENDER (trans);

  gst_mesh_render_free_context (self);
  gst_mesh_render_free_arrays (self);
  gst_mesh_render_clear_topology (self);
  self->num_vertices = 0;
  self->fitted = FALSE;
  return TRUE;
}

/* ------------------------------------------------------------------------ */
/* GObject */

static void
gst_mesh_render_set_property (GObject * object, guint prop_id,
    const GValue * value, GParamSpec * pspec)
{
  GstMeshRender *self = GST_MESH_RENDER (object);
  gboolean resize = FALSE;

  if (prop_id != PROP_WIDTH && prop_id != PROP_HEIGHT
      && prop_id != PROP_VIEW_BOX) {
    gst_mesh_field_set_property (object, prop_id, value, pspec);
    return;
  }
  GST_OBJECT_LOCK (self);
  switch (prop_id) {
    case PROP_WIDTH:
      resize = self->width != g_value_get_int (value);
      self->width = g_value_get_int (value);
      break;
    case PROP_HEIGHT:
      resize = self->height != g_value_get_int (value);
      self->height = g_value_get_int (value);
      break;
    case PROP_VIEW_BOX:{
      guint n = gst_value_array_get_size (value), k;

      /* Six finite numbers, else none (camera=fixed then says so). */
      self->props.have_view_box = n == 6;
      for (k = 0; k < n && self->props.have_view_box; k++) {
        const GValue *v = gst_value_array_get_value (value, k);
        double d = G_VALUE_HOLDS_DOUBLE (v) ? g_value_get_double (v)
            : G_VALUE_HOLDS_INT (v) ? (double) g_value_get_int (v) : NAN;

        self->props.have_view_box = isfinite (d);
        self->props.view_box[k] = d;
      }
      if (n && !self->props.have_view_box)
        GST_WARNING_OBJECT (self, "view-box needs six finite numbers");
      break;
    }
    default:
      break;
  }
  GST_OBJECT_UNLOCK (self);

  if (resize)
    gst_base_transform_reconfigure_src (GST_BASE_TRANSFORM (self));
}

static void
gst_mesh_render_get_property (GObject * object, guint prop_id,
    GValue * value, GParamSpec * pspec)
{
  GstMeshRender *self = GST_MESH_RENDER (object);
  guint k;

  if (prop_id != PROP_VIEW_BOX) {
    gst_mesh_field_get_property (object, prop_id, value, pspec);
    return;
  }
  GST_OBJECT_LOCK (self);
  for (k = 0; self->props.have_view_box && k < 6; k++) {
    GValue v = G_VALUE_INIT;

    g_value_init (&v, G_TYPE_DOUBLE);
    g_value_set_double (&v, self->props.view_box[k]);
    gst_value_array_append_value (value, &v);
    g_value_unset (&v);
  }
  GST_OBJECT_UNLOCK (self);
}

static void
gst_mesh_render_finalize (GObject * object)
{
  GstMeshRender *self = GST_MESH_RENDER (object);

  /* stop() has normally done this already. */
  gst_mesh_render_free_context (self);
  gst_mesh_render_free_arrays (self);
  gst_mesh_render_clear_topology (self);
  G_OBJECT_CLASS (parent_class)->finalize (object);
}

static void
gst_mesh_render_class_init (GstMeshRenderClass * klass)
{
  GObjectClass *gobject_class = G_OBJECT_CLASS (klass);
  GstElementClass *element_class = GST_ELEMENT_CLASS (klass);
  GstBaseTransformClass *trans_class = GST_BASE_TRANSFORM_CLASS (klass);
  const GParamFlags rw = G_PARAM_READWRITE | G_PARAM_STATIC_STRINGS
      | GST_PARAM_MUTABLE_PLAYING;

  GST_DEBUG_CATEGORY_INIT (gst_mesh_render_debug, "meshrender", 0,
      "OSMesa mesh renderer");

  gst_mesh_class_install_fields (gobject_class, fields);
  gobject_class->set_property = gst_mesh_render_set_property;
  gobject_class->get_property = gst_mesh_render_get_property;
  gobject_class->finalize = gst_mesh_render_finalize;

  /**
   * GstMeshRender:width:
   *
   * Output width in pixels when downstream does not fix it.
   */
  g_object_class_install_property (gobject_class, PROP_WIDTH,
      g_param_spec_int ("width", "Width",
          "Output width when downstream caps leave it open",
          1, MAX_SIZE, DEFAULT_WIDTH, rw));
  /**
   * GstMeshRender:height:
   *
   * Output height in pixels when downstream does not fix it.
   */
  g_object_class_install_property (gobject_class, PROP_HEIGHT,
      g_param_spec_int ("height", "Height",
          "Output height when downstream caps leave it open",
          1, MAX_SIZE, DEFAULT_HEIGHT, rw));
  /**
   * GstMeshRender:camera:
   *
   * follow (the default) keeps the size of the first usable frame's box and
   * moves its centre after the mesh's, smoothed, never leaving the mesh's
   * box out where it fits; first-frame fits the view to the first frame
   * with a usable bounding box and keeps it until the vertex count changes
   * or the element stops;
   * per-frame refits every frame (the mesh stays centred, motion is hidden);
   * fixed fits #GstMeshRender:view-box, the same view whatever the mesh.
   */
  g_object_class_install_property (gobject_class, PROP_CAMERA,
      g_param_spec_enum ("camera", "Camera", "How the view follows the mesh",
          GST_TYPE_MESH_RENDER_CAMERA, DEFAULT_CAMERA, rw));
  /**
   * GstMeshRender:azimuth:
   *
   * Camera direction around the vertical (y) axis, in degrees; 0 looks from
   * +z towards -z, 90 from +x.
   */
  g_object_class_install_property (gobject_class, PROP_AZIMUTH,
      g_param_spec_double ("azimuth", "Azimuth",
          "Camera angle around the y axis in degrees (0: from +z)",
          -360.0, 360.0, DEFAULT_AZIMUTH, rw));
  /**
   * GstMeshRender:elevation:
   *
   * Camera angle above the horizontal plane, in degrees; 90 looks straight
   * down, negative values look from below.
   */
  g_object_class_install_property (gobject_class, PROP_ELEVATION,
      g_param_spec_double ("elevation", "Elevation",
          "Camera angle above the horizontal in degrees",
          -90.0, 90.0, DEFAULT_ELEVATION, rw));
  /**
   * GstMeshRender:distance:
   *
   * Camera distance as a multiple of the distance at which the bounding
   * sphere just fills the view: above 1 zooms out, below 1 zooms in.
   */
  g_object_class_install_property (gobject_class, PROP_DISTANCE,
      g_param_spec_double ("distance", "Distance",
          "Camera distance as a multiple of the fitting distance",
          0.05, 100.0, DEFAULT_DISTANCE, rw));
  /**
   * GstMeshRender:fov:
   *
   * Vertical field of view in degrees.
   */
  g_object_class_install_property (gobject_class, PROP_FOV,
      g_param_spec_double ("fov", "Field of view",
          "Vertical field of view in degrees", 1.0, 170.0, DEFAULT_FOV, rw));
  /**
   * GstMeshRender:wireframe:
   *
   * Draw the triangle edges over the shaded surface, in
   * #GstMeshRender:wire-color.
   */
  g_object_class_install_property (gobject_class, PROP_WIREFRAME,
      g_param_spec_boolean ("wireframe", "Wireframe",
          "Draw the triangle edges over the surface", DEFAULT_WIREFRAME, rw));
  /**
   * GstMeshRender:background-color:
   *
   * Background colour as 0xAARRGGBB (named as videotestsrc's); the alpha
   * goes into the alpha channel of RGBA and BGRA output.
   */
  g_object_class_install_property (gobject_class, PROP_BACKGROUND_COLOR,
      g_param_spec_uint ("background-color", "Background Color",
          "Background colour to use (big-endian ARGB)", 0, G_MAXUINT32,
          DEFAULT_BACKGROUND, rw));
  /**
   * GstMeshRender:foreground-color:
   *
   * Surface colour as 0xAARRGGBB, before lighting (both sides), named as
   * videotestsrc's. Points are drawn in it too.
   */
  g_object_class_install_property (gobject_class, PROP_FOREGROUND_COLOR,
      g_param_spec_uint ("foreground-color", "Foreground Color",
          "Surface colour to use (big-endian ARGB)", 0, G_MAXUINT32,
          DEFAULT_COLOR, rw));
  /**
   * GstMeshRender:background:
   *
   * The old name of #GstMeshRender:background-color, kept working.
   */
  g_object_class_install_property (gobject_class, PROP_BACKGROUND,
      g_param_spec_uint ("background", "Background",
          "Deprecated: use background-color", 0, G_MAXUINT32,
          DEFAULT_BACKGROUND, rw | G_PARAM_DEPRECATED));
  /**
   * GstMeshRender:color:
   *
   * The old name of #GstMeshRender:foreground-color, kept working.
   */
  g_object_class_install_property (gobject_class, PROP_COLOR,
      g_param_spec_uint ("color", "Color",
          "Deprecated: use foreground-color", 0, G_MAXUINT32,
          DEFAULT_COLOR, rw | G_PARAM_DEPRECATED));
  /**
   * GstMeshRender:wire-color:
   *
   * Colour of the wireframe overlay as 0xAARRGGBB.
   */
  g_object_class_install_property (gobject_class, PROP_WIRE_COLOR,
      g_param_spec_uint ("wire-color", "Wire color",
          "Wireframe colour to use (big-endian ARGB)", 0, G_MAXUINT32,
          DEFAULT_WIRE_COLOR, rw));
  /**
   * GstMeshRender:grid:
   *
   * Guides drawn with the mesh: none; ground, a 10 by 10 grid in the plane
   * under the camera's bounding box, 1.5 times as wide; cylinder, the cloth
   * pattern's scene: that grid on y = 0 around the origin and the outline of
   * the cylinder (radius 0.09, from y = 0 to 0.20) the cloth drapes over,
   * with the view fitted to the mesh and the cylinder together.
   */
  g_object_class_install_property (gobject_class, PROP_GRID,
      g_param_spec_enum ("grid", "Grid", "Guides to draw with the mesh",
          GST_TYPE_MESH_RENDER_GRID, DEFAULT_GRID, rw));
  /**
   * GstMeshRender:grid-color:
   *
   * Colour of the grid and cylinder lines as 0xAARRGGBB.
   */
  g_object_class_install_property (gobject_class, PROP_GRID_COLOR,
      g_param_spec_uint ("grid-color", "Grid color",
          "Grid colour to use (big-endian ARGB)", 0, G_MAXUINT32,
          DEFAULT_GRID_COLOR, rw));
  /**
   * GstMeshRender:view-box:
   *
   * The box camera=fixed fits, as min x, min y, min z, max x, max y,
   * max z, e.g. `view-box="<-0.2, 0.0, -0.2, 0.2, 0.25, 0.2>"` for the
   * cloth pattern's scene. Azimuth, elevation, distance and fov apply as
   * for a mesh's box. Empty by default.
   */
  g_object_class_install_property (gobject_class, PROP_VIEW_BOX,
      gst_param_spec_array ("view-box", "View box",
          "The box camera=fixed fits: <min x, min y, min z, max x, max y, "
          "max z>", g_param_spec_double ("coordinate", "Coordinate",
              "A coordinate of the box", -G_MAXDOUBLE, G_MAXDOUBLE, 0.0,
              rw), rw));

  gst_element_class_add_static_pad_template (element_class, &sink_template);
  gst_element_class_add_static_pad_template (element_class, &src_template);
  gst_element_class_set_static_metadata (element_class, "Mesh renderer",
      "Codec/Decoder/Video/Converter",
      "Renders raw animated meshes to video offscreen with OSMesa",
      "meshwave developers");

  trans_class->passthrough_on_same_caps = FALSE;
  trans_class->transform_caps =
      GST_DEBUG_FUNCPTR (gst_mesh_render_transform_caps);
  trans_class->fixate_caps = GST_DEBUG_FUNCPTR (gst_mesh_render_fixate_caps);
  trans_class->set_caps = GST_DEBUG_FUNCPTR (gst_mesh_render_set_caps);
  trans_class->transform_size =
      GST_DEBUG_FUNCPTR (gst_mesh_render_transform_size);
  trans_class->decide_allocation =
      GST_DEBUG_FUNCPTR (gst_mesh_render_decide_allocation);
  trans_class->sink_event = GST_DEBUG_FUNCPTR (gst_mesh_render_sink_event);
  trans_class->transform = GST_DEBUG_FUNCPTR (gst_mesh_render_transform);
  trans_class->start = GST_DEBUG_FUNCPTR (gst_mesh_render_start);
  trans_class->stop = GST_DEBUG_FUNCPTR (gst_mesh_render_stop);

  gst_type_mark_as_plugin_api (GST_TYPE_MESH_RENDER_CAMERA, 0);
  gst_type_mark_as_plugin_api (GST_TYPE_MESH_RENDER_GRID, 0);
}

static void
gst_mesh_render_init (GstMeshRender * self)
{
  self->width = DEFAULT_WIDTH;
  self->height = DEFAULT_HEIGHT;
  self->props.camera = DEFAULT_CAMERA;
  self->props.azimuth = DEFAULT_AZIMUTH;
  self->props.elevation = DEFAULT_ELEVATION;
  self->props.distance = DEFAULT_DISTANCE;
  self->props.fov = DEFAULT_FOV;
  self->props.wireframe = DEFAULT_WIREFRAME;
  self->props.background = DEFAULT_BACKGROUND;
  self->props.color = DEFAULT_COLOR;
  self->props.wire_color = DEFAULT_WIRE_COLOR;
  self->props.grid = DEFAULT_GRID;
  self->props.grid_color = DEFAULT_GRID_COLOR;
  gst_video_info_init (&self->vinfo);
  gst_base_transform_set_qos_enabled (GST_BASE_TRANSFORM (self), TRUE);
}
