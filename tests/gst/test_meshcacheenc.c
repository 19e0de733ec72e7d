/* meshcacheenc: meshtestsrc into PC2 and MDD files checked byte by byte
 * against the library's generator; the header count when it is known up
 * front, when it must be rewritten at EOS, and when downstream cannot seek;
 * the cow round trip through meshcacheparse; the topology OBJ; refused
 * input. */
#include "gstmesh_test.h"

#include "meshwave/meshwave.h"
#include "meshwave/meshio.h"
#include "meshwave/simulate.h"

typedef struct
{
  guint nv, nt;
  guint32 *tri;
  gfloat *xyz;                  /* host floats, nf frames */
  guint nf;
} Ref;

static void
ref_cloth (Ref * r, guint nf)
{
  mw_sim *sim = NULL;
  guint f;

  fail_unless_equals_int (mw_sim_open (&sim, MW_PATTERN_CLOTH, 0, 25.0), 0);
  r->nv = mw_sim_num_vertices (sim);
  r->nt = mw_sim_num_triangles (sim);
  r->tri = g_memdup2 (mw_sim_triangles (sim), (gsize) r->nt * 12);
  r->nf = nf;
  r->xyz = g_new (gfloat, (gsize) r->nv * 3 * nf);
  for (f = 0; f < nf; f++)
    mw_sim_next_frame (sim, r->xyz + (gsize) f * r->nv * 3);
  mw_sim_close (&sim);
}

static void
ref_clear (Ref * r)
{
  g_free (r->tri);
  g_free (r->xyz);
}

/* Checks a PC2 file's bytes: header, count, and the first count frames. */
static void
check_pc2 (const guint8 * d, gsize size, Ref * r, guint count)
{
  guint f, i;

  fail_unless (size >= 32);
  fail_unless (memcmp (d, "POINTCACHE2\0", 12) == 0, "no PC2 magic");
  fail_unless_equals_int (GST_READ_UINT32_LE (d + 12), 1);
  fail_unless_equals_int (GST_READ_UINT32_LE (d + 16), r->nv);
  fail_unless (GST_READ_FLOAT_LE (d + 20) == 0.0f);
  fail_unless (GST_READ_FLOAT_LE (d + 24) == 1.0f);
  fail_unless_equals_int (GST_READ_UINT32_LE (d + 28), count);
  fail_unless_equals_uint64 (size, 32 + (guint64) count * r->nv * 12);
  for (f = 0; f < count; f++)
    for (i = 0; i < r->nv * 3; i++)
      fail_unless (GST_READ_FLOAT_LE (d + 32 + ((gsize) f * r->nv * 3 + i) * 4)
          == r->xyz[(gsize) f * r->nv * 3 + i], "frame %u float %u", f, i);
}

static void
check_mdd (const guint8 * d, gsize size, Ref * r, guint count)
{
  gsize hb = 8 + (gsize) count * 4;
  guint f, i;

  fail_unless (size >= 8);
  fail_unless_equals_int (GST_READ_UINT32_BE (d), count);
  fail_unless_equals_int (GST_READ_UINT32_BE (d + 4), r->nv);
  fail_unless_equals_uint64 (size, hb + (guint64) count * r->nv * 12);
  for (f = 0; f < count; f++)
    fail_unless (GST_READ_FLOAT_BE (d + 8 + 4 * f) == (gfloat) (f / 25.0),
        "time of frame %u", f);
  for (f = 0; f < count; f++)
    for (i = 0; i < r->nv * 3; i++)
      fail_unless (GST_READ_FLOAT_BE (d + hb + ((gsize) f * r->nv * 3 + i) * 4)
          == r->xyz[(gsize) f * r->nv * 3 + i], "frame %u float %u", f, i);
}

/* Runs desc (which names @path in "%s" once) and returns the file. */
static guint8 *
run_to_file (const gchar * desc_fmt, const gchar * path, gsize * size,
    RunResult * r)
{
  gchar *desc = g_strdup_printf (desc_fmt, path);
  gchar *data = NULL;

  fail_unless (run_pipeline (desc, r));
  fail_unless (r->error == NULL, "unexpected error running %s", desc);
  fail_unless (r->eos);
  fail_unless (g_file_get_contents (path, &data, size, NULL));
  g_free (desc);
  return (guint8 *) data;
}

GST_START_TEST (test_pc2_known_count)
{
  gchar *dir = make_temp_dir ();
  gchar *path = g_build_filename (dir, "out.pc2", NULL);
  RunResult r;
  Ref ref;
  guint8 *d;
  gsize size;

  ref_cloth (&ref, 50);
  run_result_init (&r);
  d = run_to_file ("meshtestsrc num-buffers=50 ! meshcacheenc ! "
      "filesink name=sink location=\"%s\"", path, &size, &r);
  check_pc2 (d, size, &ref, 50);
  fail_unless_equals_int (r.warnings->len, 0);
  g_free (d);
  run_result_clear (&r);
  ref_clear (&ref);
  g_free (path);
  remove_temp_dir (dir);
}

GST_END_TEST;

/* The count is not known until EOS: the header is rewritten by seeking
 * back. identity eos-after=N+1 ends after N frames a stream that announced
 * no duration, or a different one. */
GST_START_TEST (test_pc2_rewrite_header)
{
  gchar *dir = make_temp_dir ();
  gchar *path = g_build_filename (dir, "out.pc2", NULL);
  RunResult r;
  Ref ref;
  guint8 *d;
  gsize size;

  ref_cloth (&ref, 50);
  run_result_init (&r);
  d = run_to_file ("meshtestsrc ! identity eos-after=21 ! meshcacheenc ! "
      "filesink name=sink location=\"%s\"", path, &size, &r);
  check_pc2 (d, size, &ref, 20);
  fail_unless_equals_int (r.warnings->len, 0);
  g_free (d);
  run_result_clear (&r);

  run_result_init (&r);
  d = run_to_file ("meshtestsrc num-buffers=50 ! identity eos-after=31 ! "
      "meshcacheenc ! filesink name=sink location=\"%s\"", path, &size, &r);
  check_pc2 (d, size, &ref, 30);
  g_free (d);
  run_result_clear (&r);

  ref_clear (&ref);
  g_free (path);
  remove_temp_dir (dir);
}

GST_END_TEST;

/* Concatenates what reached a non-seekable sink, placing each buffer at
 * its offset (a rewrite would land at offset 0). */
static GByteArray *
assemble (RunResult * r)
{
  GByteArray *out = g_byte_array_new ();
  guint i;

  for (i = 0; i < r->buffers->len; i++) {
    GstBuffer *b = g_ptr_array_index (r->buffers, i);
    GstMapInfo map;
    guint64 off = GST_BUFFER_OFFSET (b);

    fail_unless (off != GST_BUFFER_OFFSET_NONE);
    gst_buffer_map (b, &map, GST_MAP_READ);
    if (out->len < off + map.size)
      g_byte_array_set_size (out, off + map.size);
    memcpy (out->data + off, map.data, map.size);
    gst_buffer_unmap (b, &map);
  }
  return out;
}

/* Downstream cannot seek: the first header must already be right when
 * upstream knows its length, and a wrong one is reported. */
GST_START_TEST (test_pc2_not_seekable)
{
  RunResult r;
  GByteArray *bytes;
  Ref ref;

  ref_cloth (&ref, 50);
  run_result_init (&r);
  fail_unless (run_pipeline ("meshtestsrc num-buffers=50 ! meshcacheenc ! "
          "fakesink name=sink", &r));
  fail_unless (r.error == NULL && r.eos);
  fail_unless_equals_int (r.warnings->len, 0);
  fail_unless_equals_int (r.buffers->len, 51);
  bytes = assemble (&r);
  check_pc2 (bytes->data, bytes->len, &ref, 50);
  g_byte_array_unref (bytes);
  run_result_clear (&r);

  run_result_init (&r);
  fail_unless (run_pipeline ("meshtestsrc ! identity eos-after=11 ! "
          "meshcacheenc ! fakesink name=sink", &r));
  fail_unless (r.error == NULL && r.eos);
  fail_unless (run_result_has_warning (&r, "10 were written"),
      "no warning for a header that could not be fixed");
  run_result_clear (&r);
  ref_clear (&ref);
}

GST_END_TEST;

GST_START_TEST (test_mdd)
{
  gchar *dir = make_temp_dir ();
  gchar *path = g_build_filename (dir, "out.mdd", NULL);
  RunResult r;
  GByteArray *bytes;
  Ref ref;
  guint8 *d;
  gsize size;

  ref_cloth (&ref, 50);
  /* Count known from the duration: streamed. */
  run_result_init (&r);
  d = run_to_file ("meshtestsrc num-buffers=50 ! meshcacheenc format=mdd ! "
      "filesink name=sink location=\"%s\"", path, &size, &r);
  check_mdd (d, size, &ref, 50);
  fail_unless_equals_int (r.warnings->len, 0);
  g_free (d);
  run_result_clear (&r);

  /* Unknown count: held until EOS, even without a seekable sink. */
  run_result_init (&r);
  fail_unless (run_pipeline ("meshtestsrc ! identity eos-after=21 ! "
          "meshcacheenc format=mdd ! fakesink name=sink", &r));
  fail_unless (r.error == NULL && r.eos);
  fail_unless_equals_int (r.warnings->len, 0);
  bytes = assemble (&r);
  check_mdd (bytes->data, bytes->len, &ref, 20);
  g_byte_array_unref (bytes);
  run_result_clear (&r);

  ref_clear (&ref);
  g_free (path);
  remove_temp_dir (dir);
}

GST_END_TEST;

/* PC2 -> frames -> PC2 gives the same bytes. The header floats startFrame
 * and sampleRate are not carried through the frames: the defaults (0, 1)
 * are cow.pc2's; another file needs start-frame/sample-rate set. */
GST_START_TEST (test_cow_round_trip)
{
  gchar *pc2 = data_file ("cow.pc2"), *obj = data_file ("cow.obj");
  gchar *dir, *path, *desc, *orig = NULL;
  gsize osize;
  guint8 *d;
  gsize size;
  RunResult r;
  const gchar *via[2] = { "", "! queue" };
  guint k;

  SKIP_IF_NULL (pc2, "MESHWAVE_DATA cow.pc2");
  SKIP_IF_NULL (obj, "MESHWAVE_DATA cow.obj");
  fail_unless (g_file_get_contents (pc2, &orig, &osize, NULL));
  dir = make_temp_dir ();
  path = g_build_filename (dir, "copy.pc2", NULL);
  for (k = 0; k < 2; k++) {
    desc = g_strdup_printf ("filesrc location=\"%s\" %s ! meshcacheparse "
        "topology-location=\"%s\" ! meshcacheenc ! filesink name=sink "
        "location=\"%%s\"", pc2, via[k], obj);
    run_result_init (&r);
    d = run_to_file (desc, path, &size, &r);
    fail_unless_equals_uint64 (size, osize);
    fail_unless (memcmp (d, orig, size) == 0, "the copy differs");
    fail_unless_equals_int (r.warnings->len, 0);
    run_result_clear (&r);
    g_free (d);
    g_free (desc);
  }
  g_free (orig);
  g_free (path);
  remove_temp_dir (dir);
  g_free (pc2);
  g_free (obj);
}

GST_END_TEST;

/* The topology and first frame, written beside the cache, read back. */
GST_START_TEST (test_topology_location)
{
  gchar *dir = make_temp_dir ();
  gchar *path = g_build_filename (dir, "out.pc2", NULL);
  gchar *objpath = g_build_filename (dir, "out.obj", NULL);
  gchar *desc;
  RunResult r;
  Ref ref;
  mw_anim a;
  mw_io_error err;
  guint8 *d;
  gsize size;
  guint i;

  ref_cloth (&ref, 5);
  desc = g_strdup_printf ("meshtestsrc num-buffers=5 ! meshcacheenc "
      "topology-location=\"%s\" ! filesink name=sink location=\"%%s\"",
      objpath);
  run_result_init (&r);
  d = run_to_file (desc, path, &size, &r);
  check_pc2 (d, size, &ref, 5);
  g_free (d);
  run_result_clear (&r);

  memset (&a, 0, sizeof (a));
  fail_unless_equals_int (mw_anim_read (&a, objpath, NULL, NULL, &err), 0);
  fail_unless_equals_int (a.num_vertices, ref.nv);
  fail_unless_equals_int (a.num_triangles, ref.nt);
  fail_unless (memcmp (a.triangles, ref.tri, (gsize) ref.nt * 12) == 0);
  for (i = 0; i < ref.nv * 3; i++)
    fail_unless (G_APPROX_VALUE (a.positions[i], ref.xyz[i], 1e-5f));
  mw_anim_free (&a);

  ref_clear (&ref);
  g_free (desc);
  g_free (objpath);
  g_free (path);
  remove_temp_dir (dir);
}

GST_END_TEST;

/* Input that is not raw mesh frames does not link. */
GST_START_TEST (test_refuses_other_media)
{
  GError *err = NULL;
  GstElement *p = gst_parse_launch ("audiotestsrc ! meshcacheenc ! fakesink",
      &err);

  fail_unless (err != NULL, "audio linked into meshcacheenc");
  g_clear_error (&err);
  if (p)
    gst_object_unref (p);
}

GST_END_TEST;

static Suite *
meshcacheenc_suite (void)
{
  Suite *s = suite_create ("meshcacheenc");
  TCase *tc = tcase_create ("general");

  tcase_set_timeout (tc, 120);
  suite_add_tcase (s, tc);
  tcase_add_test (tc, test_pc2_known_count);
  tcase_add_test (tc, test_pc2_rewrite_header);
  tcase_add_test (tc, test_pc2_not_seekable);
  tcase_add_test (tc, test_mdd);
  tcase_add_test (tc, test_cow_round_trip);
  tcase_add_test (tc, test_topology_location);
  tcase_add_test (tc, test_refuses_other_media);
  return s;
}

GST_CHECK_MAIN (meshcacheenc);
