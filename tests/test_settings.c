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

typedef struct tcase {
    const char *what;
    void (*set)(mw_encoder_settings *s);
    const char *field; /* NULL: valid */
} tcase;

#define SET(name, stmt) \
    static void name(mw_encoder_settings *s) { stmt; }

SET(nothing, (void)s)
SET(rmse_at_max, s->rmse = MW_RMSE_MAX)
SET(rmse_below_max, s->rmse = nextafter(MW_RMSE_MAX, 0.0))
SET(rmse_negative, s->rmse = -1e-9)
SET(rmse_nan, s->rmse = NAN)
SET(rmse_zero, s->rmse = 0.0)
SET(rmse_zero_bpfv, (s->rmse = 0.0, s->bpfv = 1.0))
SET(bpfv_at_max, s->bpfv = MW_BPFV_MAX)
SET(bpfv_below_max, s->bpfv = nextafter(MW_BPFV_MAX, 0.0))
SET(bpfv_negative, s->bpfv = -1.0)
SET(tolerance_inf, s->tolerance = INFINITY)
SET(tolerance_negative, s->tolerance = -5.0)
SET(keep_at_max, s->keep = MW_KEEP_MAX)
SET(keep_above_max, s->keep = nextafter(MW_KEEP_MAX, 2.0))
SET(keep_nan, s->keep = NAN)
SET(step_inf, s->step = INFINITY)
SET(step_negative, s->step = -1.0)
SET(segment_at_max, s->segment_frames = MW_SEGMENT_FRAMES_MAX)
SET(segment_above_max, s->segment_frames = MW_SEGMENT_FRAMES_MAX + 1)
SET(segment_u32_max, s->segment_frames = UINT32_MAX)
SET(total_at_max, s->total_frames = MW_TOTAL_FRAMES_MAX)
SET(total_above_max, s->total_frames = MW_TOTAL_FRAMES_MAX + 1)
SET(fps_num_zero, s->fps_num = 0)
SET(fps_den_zero, s->fps_den = 0)
SET(effort_at_max, s->effort = MW_EFFORT_MAX)
SET(effort_above_max, s->effort = MW_EFFORT_MAX + 1)
SET(levels_at_max, s->levels = MW_MAX_LEVELS)
SET(levels_above_max, s->levels = MW_MAX_LEVELS + 1)
SET(uniform_two, s->uniform_steps = 2)
SET(profile_bad, s->profile = (mw_profile)2)
SET(prefilter_bad, s->prefilter = (mw_prefilter)3)
SET(order_bad, s->order = (mw_order)3)

static const tcase cases[] = {
    {"defaults", nothing, NULL},
    {"rmse = MW_RMSE_MAX", rmse_at_max, "rmse"},
    {"rmse just below MW_RMSE_MAX", rmse_below_max, NULL},
    {"rmse < 0", rmse_negative, "rmse"},
    {"rmse NaN", rmse_nan, "rmse"},
    {"rmse 0 without bpfv", rmse_zero, "rmse"},
    {"rmse 0 with bpfv", rmse_zero_bpfv, NULL},
    {"bpfv = MW_BPFV_MAX", bpfv_at_max, "bpfv"},
    {"bpfv just below MW_BPFV_MAX", bpfv_below_max, NULL},
    {"bpfv < 0", bpfv_negative, "bpfv"},
    {"tolerance inf", tolerance_inf, "tolerance"},
    {"tolerance < 0 (not set)", tolerance_negative, NULL},
    {"keep = MW_KEEP_MAX", keep_at_max, NULL},
    {"keep above MW_KEEP_MAX", keep_above_max, "keep"},
    {"keep NaN", keep_nan, "keep"},
    {"step inf", step_inf, "step"},
    {"step < 0", step_negative, "step"},
    {"segment = MW_SEGMENT_FRAMES_MAX", segment_at_max, NULL},
    {"segment above MW_SEGMENT_FRAMES_MAX", segment_above_max, "segment_frames"},
    {"segment UINT32_MAX", segment_u32_max, "segment_frames"},
    {"total = MW_TOTAL_FRAMES_MAX", total_at_max, NULL},
    {"total above MW_TOTAL_FRAMES_MAX", total_above_max, "total_frames"},
    {"fps_num 0", fps_num_zero, "fps_num"},
    {"fps_den 0", fps_den_zero, "fps_den"},
    {"effort = MW_EFFORT_MAX", effort_at_max, NULL},
    {"effort above MW_EFFORT_MAX", effort_above_max, "effort"},
    {"levels = MW_MAX_LEVELS", levels_at_max, NULL},
    {"levels above MW_MAX_LEVELS", levels_above_max, "levels"},
    {"uniform_steps 2", uniform_two, "uniform_steps"},
    {"profile 2", profile_bad, "profile"},
    {"prefilter 3", prefilter_bad, "prefilter"},
    {"order 3", order_bad, "order"},
};

static void run_case(const tcase *c, int paper)
{
    mw_encoder_settings s;
    if (paper)
        mw_encoder_paper_settings(&s);
    else
        mw_encoder_default_settings(&s);
    c->set(&s);
    const char *want = c->field;
    /* The paper profile needs no target: rmse 0 is fine there. */
    if (paper && c->set == rmse_zero)
        want = NULL;
    const char *field = "untouched";
    int r = mw_encoder_settings_check(&s, &field);
    CHECKF(r == (want ? MW_EINVAL : MW_OK), "%s (%s): returned %d", c->what,
           paper ? "paper" : "default", r);
    CHECKF(want ? field && strcmp(field, want) == 0 : field == NULL,
           "%s (%s): bad field %s, expected %s", c->what, paper ? "paper" : "default",
           field ? field : "NULL", want ? want : "NULL");
    CHECK(mw_encoder_settings_check(&s, NULL) == r);

    mw_encoder *enc = NULL;
    int o = mw_encoder_open(&enc, &s, 3, NULL, 0);
    CHECKF((o == MW_EINVAL) == (r == MW_EINVAL), "%s (%s): check %d, mw_encoder_open %d",
           c->what, paper ? "paper" : "default", r, o);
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
