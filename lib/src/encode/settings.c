/*
 * The bounds of mw_encoder_settings, checked field by field so that a caller
 * can name the bad one. The bounds are the public MW_*_MAX macros; the
 * format's own limits must agree with them.
 */
#include <math.h>
#include <stddef.h>

#include "meshwave/meshwave.h"

#include "common/format.h"

_Static_assert(MW_SEGMENT_FRAMES_MAX == MW_MAX_SEGMENT_FRAMES,
               "the public segment bound is the format's");
_Static_assert(MW_TOTAL_FRAMES_MAX == MW_MAX_TOTAL_FRAMES,
               "the public frame-count bound is the format's");
_Static_assert(MW_MAX_LEVELS == MW_MAX_LEVEL, "the public level bound is the format's");

/* Written as "inside" tests so that NaN falls outside every range. */
static const char *bad_field(const mw_encoder_settings *s)
{
    if ((unsigned)s->profile > MW_PROFILE_PAPER)
        return "profile";
    if ((unsigned)s->prefilter > MW_PREFILTER_ACCELERATION)
        return "prefilter";
    if ((unsigned)s->order > MW_ORDER_PROGRESSIVE)
        return "order";
    if (s->segment_frames > MW_SEGMENT_FRAMES_MAX)
        return "segment_frames";
    if (s->total_frames > MW_TOTAL_FRAMES_MAX)
        return "total_frames";
    if (!s->fps_num)
        return "fps_num";
    if (!s->fps_den)
        return "fps_den";
    if (!(s->rmse >= 0 && s->rmse < MW_RMSE_MAX))
        return "rmse";
    if (!(s->bpfv >= 0 && s->bpfv < MW_BPFV_MAX))
        return "bpfv";
    if (!isfinite(s->tolerance))
        return "tolerance";
    if (!(s->keep >= 0 && s->keep <= MW_KEEP_MAX))
        return "keep";
    if (!(s->step >= 0 && isfinite(s->step)))
        return "step";
    /* The default profile needs a target: an error or a rate. */
    if (s->profile == MW_PROFILE_DEFAULT && s->rmse == 0 && s->bpfv == 0)
        return "rmse";
    if (s->effort > MW_EFFORT_MAX)
        return "effort";
    if (s->levels > MW_MAX_LEVELS)
        return "levels";
    if (s->uniform_steps > 1)
        return "uniform_steps";
    if (s->threads > MW_THREADS_MAX)
        return "threads";
    return NULL;
}

int mw_encoder_settings_check(const mw_encoder_settings *s, const char **field)
{
    const char *bad = s ? bad_field(s) : "settings";
    if (field)
        *field = bad;
    return bad ? MW_EINVAL : MW_OK;
}
