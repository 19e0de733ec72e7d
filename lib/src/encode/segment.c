/*
 * One segment, at the levels and error the planner gave it: its key, the
 * pre-filter and the transform along time, the quantiser, the packets.
 */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "common/bigbuf.h"
#include "common/bitio.h"
#include "common/format.h"
#include "common/packet.h"
#include "entropy/keyframe.h"
#include "transform/filter.h"
#include "encode/encoder_internal.h"

/* Channels transformed together: enough for the inner loops to vectorise,
 * few enough that the double scratch (block x 2^J rows) stays in cache. */
#define BLOCK_CHANNELS 64

double mw_enc_box_extent(const float bmin[3], const float bmax[3])
{
    double d2 = 0;
    for (int a = 0; a < 3; a++) {
        double d = (double)bmax[a] - bmin[a];
        d2 += d > 0 ? d * d : 0;
    }
    return sqrt(d2);
}

double mw_enc_box_diag(const float bmin[3], const float bmax[3])
{
    double d = mw_enc_box_extent(bmin, bmax);
    return d > MW_EXTENT_MIN ? d : MW_EXTENT_MIN;
}

double mw_enc_key_step(const mw_encoder_settings *s, double diag, double base_step)
{
    if (s->profile == MW_PROFILE_PAPER)
        return 0.0; /* the paper sends p(0) exactly */
    if (base_step > 0)
        return base_step;
    return s->rmse > 0 ? s->rmse * diag : diag / 4096.0;
}

int mw_enc_key_write(mw_bytes *w, const mw_topology *t, mw_coeftables *tab, const float *frame0,
                     double step, float *decoded)
{
    size_t start = w->size;
    int err = mw_key_write(w, t, tab, frame0, step, decoded);
    if (err == MW_EINVAL) { /* grid too fine for this range: send it exactly */
        w->size = start;
        err = mw_key_write(w, t, tab, frame0, 0.0, decoded);
    }
    return err;
}

int mw_enc_header_write(mw_bytes *w, const mw_encoder_settings *s, const mw_topology *t,
                        mw_coeftables *tab, const mw_bytes *topology, const float *frame0,
                        double diag, float *key)
{
    mw_bytes kb;
    mw_bytes_init(&kb);
    int err = mw_enc_key_write(&kb, t, tab, frame0, mw_enc_key_step(s, diag, 0.0), key);
    mw_header h = {0};
    h.profile = s->profile;
    h.prefilter = s->prefilter;
    h.order = s->order;
    h.levels = s->levels;
    h.nv = t->nv;
    h.nt = t->nt;
    h.total_frames = s->total_frames;
    /* Whole-animation mode still cuts at the longest segment the format
     * allows; the header says so when that can happen. */
    h.segment_frames = s->segment_frames;
    if (!h.segment_frames && (!s->total_frames || s->total_frames > MW_MAX_SEGMENT_FRAMES))
        h.segment_frames = MW_MAX_SEGMENT_FRAMES;
    h.fps_num = s->fps_num;
    h.fps_den = s->fps_den;
    h.topology = topology->buf;
    h.topology_size = topology->size;
    h.key = kb.buf;
    h.key_size = kb.size;
    mw_header_write(w, &h);
    if (err >= 0 && (topology->error || kb.error || w->error))
        err = MW_ENOMEM;
    mw_bytes_free(&kb);
    return err < 0 ? err : MW_OK;
}

/* Transforms the buffered frames in place into coefficient rows, one per
 * node in transmission order. */
static int transform_segment(mw_segenc *sc)
{
    const mw_layout *L = &sc->layout;
    size_t m = mw_bspline_length(L->J);
    double *x = malloc(m * BLOCK_CHANNELS * sizeof(*x));
    double *scratch = malloc(m * BLOCK_CHANNELS * sizeof(*scratch));
    if (!x || !scratch) {
        free(x);
        free(scratch);
        return MW_ENOMEM;
    }
    for (size_t c0 = 0; c0 < sc->nch; c0 += BLOCK_CHANNELS) {
        size_t nb = sc->nch - c0 < BLOCK_CHANNELS ? sc->nch - c0 : BLOCK_CHANNELS;
        mw_prefilter_forward(sc->s.prefilter, sc->buf + c0, sc->nch, sc->key + c0, L->n, m, nb,
                             x, BLOCK_CHANNELS);
        mw_bspline_analyze(sc->bspline, x, nb, BLOCK_CHANNELS, scratch);
        for (uint32_t i = 0; i < L->count; i++) {
            const double *src = x + (size_t)L->nodes[i].row * BLOCK_CHANNELS;
            float *dst = sc->buf + (size_t)i * sc->nch + c0;
            if (nb == BLOCK_CHANNELS) /* a constant trip count: vectorised */
                for (size_t c = 0; c < BLOCK_CHANNELS; c++)
                    dst[c] = (float)src[c];
            else
                for (size_t c = 0; c < nb; c++)
                    dst[c] = (float)src[c];
        }
    }
    free(x);
    free(scratch);
    return MW_OK;
}

static int prepare_layout(mw_segenc *sc, uint32_t n, uint32_t levels)
{
    if (sc->layout.n == n && sc->layout_levels == levels && sc->layout.nodes)
        return MW_OK;
    mw_layout_free(&sc->layout);
    free(sc->level);
    free(sc->nonzero);
    free(sc->step_class);
    sc->level = sc->nonzero = sc->step_class = NULL;
    int err = mw_layout_build(&sc->layout, n, sc->s.order, sc->s.prefilter, levels);
    if (err < 0)
        return err;
    sc->layout_levels = levels;
    uint32_t cnt = sc->layout.count ? sc->layout.count : 1;
    sc->level = malloc(cnt);
    sc->nonzero = malloc(cnt);
    sc->step_class = malloc(cnt);
    if (!sc->level || !sc->nonzero || !sc->step_class) {
        mw_layout_free(&sc->layout);
        return MW_ENOMEM;
    }
    for (uint32_t i = 0; i < sc->layout.count; i++)
        sc->level[i] = (uint8_t)sc->layout.nodes[i].level;
    memset(sc->step_class, STEP_UNIT, cnt);
    if (!sc->bspline || mw_bspline_levels(sc->bspline) != sc->layout.J ||
        mw_bspline_coarsest(sc->bspline) != sc->layout.j0) {
        mw_bspline_destroy(&sc->bspline);
        if (mw_bspline_create(&sc->bspline, sc->layout.J, sc->layout.j0) < 0)
            return MW_ENOMEM;
    }
    return MW_OK;
}

int mw_segenc_init(mw_segenc *sc, const mw_encoder_settings *s, const mw_topology *t,
                   mw_coeftables *tab)
{
    memset(sc, 0, sizeof(*sc));
    sc->s = *s;
    sc->topo = t;
    sc->ctab = tab;
    sc->nch = (size_t)t->nv * 3;
    return MW_OK;
}

void mw_segenc_free(mw_segenc *sc)
{
    mw_coefquant_destroy(&sc->cq); /* before the tables whose stencils it uses */
    mw_layout_free(&sc->layout);
    free(sc->level);
    free(sc->nonzero);
    free(sc->step_class);
    free(sc->refq);
    mw_bspline_destroy(&sc->bspline);
    memset(sc, 0, sizeof(*sc));
}

int mw_segenc_rows(mw_segenc *sc, uint32_t n, uint32_t levels, size_t *rows)
{
    int err = prepare_layout(sc, n, levels);
    *rows = err < 0 ? 0 : sc->layout.count;
    return err;
}

int mw_segenc_encode(mw_segenc *sc, const mw_segment *seg, float **buf, size_t *rows,
                     float *key, mw_packet_sink sink, void *sink_ctx)
{
    int err = prepare_layout(sc, seg->frames, seg->levels);
    if (err < 0)
        return err;
    memset(sc->step_class, STEP_UNIT, sc->layout.count);
    if (sc->layout.count > *rows) {
        float *nb = mw_bigbuf_realloc(*buf, (size_t)sc->layout.count * sc->nch * sizeof(float));
        if (!nb)
            return MW_ENOMEM;
        *buf = nb;
        *rows = sc->layout.count;
    }
    sc->seg = *seg;
    sc->buf = *buf;
    sc->key = key;
    sc->sink = sink;
    sc->sink_ctx = sink_ctx;
    sc->error = 0;
    sc->quantised = 0;
    /* Segments after the first start from their own key, coded here against
     * nothing, so that decoding can begin at any segment. */
    double base = 0.0, threshold = 0.0;
    if (seg->code_key)
        mw_enc_emit_key(sc, sc->buf);
    if ((err = transform_segment(sc)) < 0)
        return err;
    mw_enc_choose_quantiser(sc, &base, &threshold);
    /* The predictive quantiser leaves the rows quantised; otherwise (the
     * paper profile, or it could not run) they are quantised here. */
    if (!sc->quantised)
        mw_enc_quantize_segment(sc, base, threshold);
    int64_t bytes = mw_enc_packetize(sc, base, threshold, 0);
    sc->quantised = 0;
    sc->buf = NULL;
    sc->key = NULL;
    if (bytes < 0)
        return MW_ENOMEM;
    return sc->error ? MW_ENOMEM : MW_OK;
}
