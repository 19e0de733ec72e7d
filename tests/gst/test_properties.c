/* Every element's own read-write properties keep what is set: each is set
 * to a value other than its default (the far end of its range, the other
 * boolean, another enum value), then all are read back. The properties are stored
 * through field tables (gstmeshcommon.c), where a wrong offset or type
 * would show here. */
#include <gst/gst.h>
#include <gst/check/gstcheck.h>

static const gchar *const elements[] = {
  "meshtestsrc", "meshcacheparse", "objparse", "meshcacheenc", "meshwaveenc",
  "meshwavedec", "meshwaveparse", "rtpmeshwavepay", "rtpmeshwavedepay",
  "meshrender",
};

/* A value of pspec's type other than its default, in *v; FALSE when the
 * type is not one to try. */
static gboolean
other_value (GParamSpec * pspec, GValue * v)
{
  GType t = G_PARAM_SPEC_VALUE_TYPE (pspec);

  g_value_init (v, t);
  /* The far end of a numeric range from the default. */
#define FAR_END(P, CAST, set) {                                         \
    P *p = CAST (pspec);                                                \
    set (v, p->default_value == p->maximum ? p->minimum : p->maximum);  \
  }
  if (G_IS_PARAM_SPEC_BOOLEAN (pspec)) {
    g_value_set_boolean (v, !G_PARAM_SPEC_BOOLEAN (pspec)->default_value);
  } else if (G_IS_PARAM_SPEC_INT (pspec)) {
    FAR_END (GParamSpecInt, G_PARAM_SPEC_INT, g_value_set_int);
  } else if (G_IS_PARAM_SPEC_UINT (pspec)) {
    FAR_END (GParamSpecUInt, G_PARAM_SPEC_UINT, g_value_set_uint);
  } else if (G_IS_PARAM_SPEC_UINT64 (pspec)) {
    FAR_END (GParamSpecUInt64, G_PARAM_SPEC_UINT64, g_value_set_uint64);
  } else if (G_IS_PARAM_SPEC_FLOAT (pspec)) {
    FAR_END (GParamSpecFloat, G_PARAM_SPEC_FLOAT, g_value_set_float);
  } else if (G_IS_PARAM_SPEC_DOUBLE (pspec)) {
    FAR_END (GParamSpecDouble, G_PARAM_SPEC_DOUBLE, g_value_set_double);
  } else if (G_IS_PARAM_SPEC_ENUM (pspec)) {
    GParamSpecEnum *p = G_PARAM_SPEC_ENUM (pspec);
    GEnumClass *k = p->enum_class;
    guint i;

    for (i = 0; i < k->n_values; i++)
      if (k->values[i].value != p->default_value)
        break;
    if (i == k->n_values)
      return FALSE;
    g_value_set_enum (v, k->values[i].value);
  } else if (G_IS_PARAM_SPEC_STRING (pspec)) {
    g_value_set_string (v, "other.obj");
  } else if (t == GST_TYPE_FRACTION) {
    gst_value_set_fraction (v, 30000, 1001);
  } else {
    return FALSE;
  }
#undef FAR_END
  return TRUE;
}

GST_START_TEST (test_properties_round_trip)
{
  guint e, tried = 0;

  for (e = 0; e < G_N_ELEMENTS (elements); e++) {
    GstElement *el = gst_element_factory_make (elements[e], NULL);
    GParamSpec **specs;
    GValue *set;
    guint i, n;

    if (el == NULL)             /* not built in this configuration */
      continue;
    specs = g_object_class_list_properties (G_OBJECT_GET_CLASS (el), &n);
    set = g_new0 (GValue, n);
    /* All are set before any is read, so that two properties sharing a
     * field show. */
    for (i = 0; i < n; i++) {
      GParamSpec *p = specs[i];

      /* A deprecated name shares its new name's field (test below). */
      if (p->owner_type != G_OBJECT_TYPE (el)
          || (p->flags & G_PARAM_DEPRECATED)
          || (p->flags & G_PARAM_READWRITE) != G_PARAM_READWRITE
          || !other_value (p, &set[i])) {
        if (G_IS_VALUE (&set[i]))
          g_value_unset (&set[i]);
        continue;
      }
      g_object_set_property (G_OBJECT (el), p->name, &set[i]);
    }
    for (i = 0; i < n; i++) {
      GValue got = G_VALUE_INIT;

      if (!G_IS_VALUE (&set[i]))
        continue;
      g_value_init (&got, G_PARAM_SPEC_VALUE_TYPE (specs[i]));
      g_object_get_property (G_OBJECT (el), specs[i]->name, &got);
      fail_unless (gst_value_compare (&set[i], &got) == GST_VALUE_EQUAL,
          "%s.%s: set %s, read back %s", elements[e], specs[i]->name,
          gst_value_serialize (&set[i]), gst_value_serialize (&got));
      g_value_unset (&set[i]);
      g_value_unset (&got);
      tried++;
    }
    g_free (set);
    g_free (specs);
    gst_object_unref (el);
  }
  /* meshtestsrc, meshcacheparse, objparse and meshcacheenc are always
   * built, with eleven such properties between them. */
  fail_unless (tried >= 11, "only %u properties tried", tried);
}

GST_END_TEST;

/* Renamed properties: the old name still sets what the new name reads,
 * and is marked deprecated. */
GST_START_TEST (test_deprecated_aliases)
{
  static const struct
  {
    const gchar *element, *old_name, *new_name;
  } aliases[] = {
    {"meshcacheparse", "topology", "topology-location"},
    {"meshrender", "background", "background-color"},
    {"meshrender", "color", "foreground-color"},
  };
  guint i;

  for (i = 0; i < G_N_ELEMENTS (aliases); i++) {
    GstElement *el = gst_element_factory_make (aliases[i].element, NULL);
    GParamSpec *old_spec;
    GValue set = G_VALUE_INIT, got = G_VALUE_INIT;

    if (el == NULL)             /* meshrender needs OSMesa */
      continue;
    old_spec = g_object_class_find_property (G_OBJECT_GET_CLASS (el),
        aliases[i].old_name);
    fail_unless (old_spec != NULL, "%s has no %s", aliases[i].element,
        aliases[i].old_name);
    fail_unless (old_spec->flags & G_PARAM_DEPRECATED, "%s.%s",
        aliases[i].element, aliases[i].old_name);
    fail_unless (other_value (old_spec, &set));
    g_object_set_property (G_OBJECT (el), aliases[i].old_name, &set);
    g_value_init (&got, G_PARAM_SPEC_VALUE_TYPE (old_spec));
    g_object_get_property (G_OBJECT (el), aliases[i].new_name, &got);
    fail_unless (gst_value_compare (&set, &got) == GST_VALUE_EQUAL,
        "%s.%s does not set %s", aliases[i].element, aliases[i].old_name,
        aliases[i].new_name);
    g_value_unset (&set);
    g_value_unset (&got);
    gst_object_unref (el);
  }
}

GST_END_TEST;

/* encodebin looks for encoders and muxers among the factories of rank
 * marginal and above (gst_element_factory_list_get_elements), filtered by
 * caps: ours must be among them. */
GST_START_TEST (test_encoders_found_by_rank)
{
  static const struct
  {
    GstElementFactoryListType type;
    const gchar *caps, *name;
    GstPadDirection dir;
  } wanted[] = {
    {GST_ELEMENT_FACTORY_TYPE_ENCODER, "model/x-meshwave", "meshwaveenc",
        GST_PAD_SRC},
    {GST_ELEMENT_FACTORY_TYPE_MUXER, "application/x-pc2", "meshcacheenc",
        GST_PAD_SRC},
  };
  guint i;

  for (i = 0; i < G_N_ELEMENTS (wanted); i++) {
    GstPluginFeature *f = gst_registry_lookup_feature (gst_registry_get (),
        wanted[i].name);
    GList *all, *fit, *l;
    GstCaps *caps;
    gboolean found = FALSE;

    if (f == NULL)              /* not built in this configuration */
      continue;
    gst_object_unref (f);
    all = gst_element_factory_list_get_elements (wanted[i].type,
        GST_RANK_MARGINAL);
    caps = gst_caps_from_string (wanted[i].caps);
    fit = gst_element_factory_list_filter (all, caps, wanted[i].dir, FALSE);
    for (l = fit; l; l = l->next)
      found |= g_str_equal (GST_OBJECT_NAME (l->data), wanted[i].name);
    fail_unless (found, "%s is not found for %s", wanted[i].name,
        wanted[i].caps);
    gst_caps_unref (caps);
    gst_plugin_feature_list_free (fit);
    gst_plugin_feature_list_free (all);
  }
}

GST_END_TEST;

static Suite *
properties_suite (void)
{
  Suite *s = suite_create ("properties");
  TCase *tc = tcase_create ("general");

  tcase_add_test (tc, test_properties_round_trip);
  tcase_add_test (tc, test_deprecated_aliases);
  tcase_add_test (tc, test_encoders_found_by_rank);
  suite_add_tcase (s, tc);
  return s;
}

GST_CHECK_MAIN (properties);
