/*
 * mw_encoder_settings_check: each bound of meshwave.h, on both sides, names
 * the right field, and mw_encoder_open accepts exactly the settings the
 * check accepts.
 */
#include <float.h>
#include <math.h>
#include <stdint.h>
#include <string.h>

#include "check.h"
#include "meshwave/meshwave.h"

/* Sets the field of s by its name; values are exact in a double. */
static void set_field(mw_encoder_settings *s, const char *name, double v)
{
    if (!strcmp(name, "rmse")) s->rmse = v;
    else if (!strcmp(name, "bpfv")) s->bpfv = v;
    else if (!strcmp(name, "tolerance")) s->tolerance = v;
    else if (!strcmp(name, "keep")) s->keep = v;
    else if (!strcmp(name, "step")) s->step = v;
    else if (!strcmp(name, "segment_frames")) s->segment_frames = (uint32_t)v;
    else if (!strcmp(name, "total_frames")) s->total_frames = (uint64_t)v;
    else if (!strcmp(name, "fps_num")) s->fps_num = (uint32_t)v;
    else if (!strcmp(name, "fps_den")) s->fps_den = (uint32_t)v;
    else if (!strcmp(name, "effort")) s->effort = (uint32_t)v;
    else if (!strcmp(name, "levels")) s->levels = (uint32_t)v;
    else if (!strcmp(name, "uniform_steps")) s->uniform_steps = (uint32_t)v;
    else if (!strcmp(name, "threads")) s->threads = (uint32_t)v;
    else if (!strcmp(name, "profile")) s->profile = (mw_profile)v;
    else if (!strcmp(name, "prefilter")) s->prefilter = (mw_prefilter)v;
    else if (!strcmp(name, "order")) s->order = (mw_order)v;
    else CHECKF(0, "unknown field %s", name);
}

/* field = value (and field2 = value2), and the field the check must name
 * (NULL: valid). */
typedef struct tcase {
    const char *field;
    double value;
    const char *field2;
    double value2;
    const char *bad;
} tcase;

static const tcase cases[] = {
    {"rmse", 1e-4, NULL, 0, NULL},
    {"rmse", MW_RMSE_MAX, NULL, 0, "rmse"},
    {"rmse", MW_RMSE_MAX * (1 - DBL_EPSILON), NULL, 0, NULL},
    {"rmse", -1e-9, NULL, 0, "rmse"},
    {"rmse", NAN, NULL, 0, "rmse"},
    {"rmse", 0, NULL, 0, "rmse"}, /* no target: fine for the paper profile */
    {"rmse", 0, "bpfv", 1, NULL},
    {"bpfv", MW_BPFV_MAX, NULL, 0, "bpfv"},
    {"bpfv", MW_BPFV_MAX * (1 - DBL_EPSILON), NULL, 0, NULL},
    {"bpfv", -1, NULL, 0, "bpfv"},
    {"tolerance", INFINITY, NULL, 0, "tolerance"},
    {"tolerance", -5, NULL, 0, NULL},
    {"keep", MW_KEEP_MAX, NULL, 0, NULL},
    {"keep", MW_KEEP_MAX * (1 + DBL_EPSILON), NULL, 0, "keep"},
    {"keep", NAN, NULL, 0, "keep"},
    {"step", INFINITY, NULL, 0, "step"},
    {"step", -1, NULL, 0, "step"},
    {"segment_frames", MW_SEGMENT_FRAMES_MAX, NULL, 0, NULL},
    {"segment_frames", MW_SEGMENT_FRAMES_MAX + 1.0, NULL, 0, "segment_frames"},
    {"segment_frames", UINT32_MAX, NULL, 0, "segment_frames"},
    {"total_frames", (double)MW_TOTAL_FRAMES_MAX, NULL, 0, NULL},
    {"total_frames", (double)MW_TOTAL_FRAMES_MAX + 1, NULL, 0, "total_frames"},
    {"fps_num", 0, NULL, 0, "fps_num"},
    {"fps_den", 0, NULL, 0, "fps_den"},
    {"effort", MW_EFFORT_MAX, NULL, 0, NULL},
    {"effort", MW_EFFORT_MAX + 1, NULL, 0, "effort"},
    {"levels", MW_MAX_LEVELS, NULL, 0, NULL},
    {"levels", MW_MAX_LEVELS + 1, NULL, 0, "levels"},
    {"uniform_steps", 2, NULL, 0, "uniform_steps"},
    {"threads", 0, NULL, 0, NULL},
    {"threads", MW_THREADS_MAX, NULL, 0, NULL},
    {"threads", MW_THREADS_MAX + 1, NULL, 0, "threads"},
    {"profile", 2, NULL, 0, "profile"},
    {"prefilter", 3, NULL, 0, "prefilter"},
    {"order", 3, NULL, 0, "order"},
};

static void run_case(const tcase *c, int paper)
{
    mw_encoder_settings s;
    if (paper)
        mw_encoder_paper_settings(&s);
    else
        mw_encoder_default_settings(&s);
    set_field(&s, c->field, c->value);
    if (c->field2)
        set_field(&s, c->field2, c->value2);
    const char *want = c->bad;
    /* The paper profile needs no target: rmse 0 is fine there. */
    if (paper && !strcmp(c->field, "rmse") && c->value == 0)
        want = NULL;
    const char *what = paper ? "paper" : "default";
    const char *field = "untouched";
    int r = mw_encoder_settings_check(&s, &field);
    CHECKF(r == (want ? MW_EINVAL : MW_OK), "%s = %g (%s): returned %d", c->field, c->value,
           what, r);
    CHECKF(want ? field && strcmp(field, want) == 0 : field == NULL,
           "%s = %g (%s): bad field %s, expected %s", c->field, c->value, what,
           field ? field : "NULL", want ? want : "NULL");
    CHECK(mw_encoder_settings_check(&s, NULL) == r);

    mw_encoder *enc = NULL;
    int o = mw_encoder_open(&enc, &s, 3, NULL, 0);
    CHECKF((o == MW_EINVAL) == (r == MW_EINVAL), "%s = %g (%s): check %d, mw_encoder_open %d",
           c->field, c->value, what, r, o);
    mw_encoder_close(&enc);
}

int main(void)
{
    for (size_t i = 0; i < sizeof cases / sizeof cases[0]; i++) {
        run_case(&cases[i], 0);
        run_case(&cases[i], 1);
    }
    const char *field = NULL;
    CHECK(mw_encoder_settings_check(NULL, &field) == MW_EINVAL);
    CHECK(field && strcmp(field, "settings") == 0);
    return check_done();
}
