/*
 * Keys: the positions a segment starts from. The decoder rebuilds every
 * frame of a segment as key + coefficients, and the encoder codes the
 * coefficients against the key as the decoder will have it (closed loop),
 * so the key's own rounding never accumulates from segment to segment.
 *
 * A key is raw float32 (the paper profile's lossless p(0)) or quantised on
 * a uniform grid and predicted from already-decoded neighbouring vertices.
 * From format version 3 the grid values are coded as one level-0 node of
 * the coefficient coder (coefcode.c): its parallelograms predict a smooth
 * surface much better than the neighbour mean of version 1 and 2 keys (the
 * mean of a vertex's earlier neighbours lies behind it), and its contexts
 * adapt to where the surface is rough, so keys take fewer bytes (doc/codec.md,
 * "Keys and pre-filters", has the figures and how to measure them).
 */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "common/bitio.h"
#include "common/intmath.h"
#include "entropy/coefcode.h"
#include "entropy/keyframe.h"
#include "entropy/topology.h"
#include "quant/quant.h"
#include "entropy/rangecoder.h"

enum { KEY_RAW = 0, KEY_GRID = 1, KEY_NODE = 2 };

/* Grid coordinates stay well inside int32 after prediction differences. */
#define KEY_MAX_Q (1 << 29)

static int64_t key_pred(const mw_topology *t, const int64_t *q, uint32_t r, int axis)
{
    uint32_t b = t->nbr_start[r], e = t->nbr_start[r + 1];
    if (b == e)
        return r ? q[3 * (size_t)(r - 1) + axis] : 0;
    int64_t sum = 0;
    for (uint32_t i = b; i < e; i++)
        sum += q[3 * (size_t)t->nbr[i] + axis];
    return mw_round_mean(sum, e - b);
}

static float grid_value(float origin, float step, int64_t q)
{
    return (float)((double)origin + (double)q * (double)step);
}

/* The grid values q as one node of the coefficient coder, into w. */
static int write_node(mw_bytes *w, const mw_topology *t, mw_coeftables *tab, const int64_t *q)
{
    size_t n = (size_t)t->nv * 3;
    int32_t *v = malloc(n * sizeof(*v));
    if (!v)
        return MW_ENOMEM;
    for (size_t i = 0; i < n; i++)
        v[i] = (int32_t)q[i];
    static const uint8_t level0 = 0;
    mw_coefblock blk = {.q = v, .level = &level0, .count = 1, .r0 = 0, .nvr = t->nv,
                        .stride = n, .version = MW_FORMAT_VERSION};
    mw_bytes body;
    mw_bytes_init(&body);
    int err = mw_coef_write(&body, MW_PROFILE_DEFAULT, t, tab, &blk);
    free(v);
    if (err == MW_OK) {
        mw_bytes_varint(w, body.size);
        mw_bytes_put(w, body.buf, body.size);
        err = w->error ? MW_ENOMEM : MW_OK;
    }
    mw_bytes_free(&body);
    return err;
}

/* The grid values q with the neighbour-mean predictor of version 1 keys. */
static int write_grid(mw_bytes *w, const mw_topology *t, const int64_t *q)
{
    mw_uintmodel *m = malloc(2 * sizeof(*m));
    if (!m)
        return MW_ENOMEM;
    mw_rc_enc rc;
    mw_rc_enc_init(&rc);
    mw_uintmodel_init(&m[0]);
    mw_uintmodel_init(&m[1]);
    for (uint32_t r = 0; r < t->nv; r++) {
        int has_nbr = t->nbr_start[r + 1] > t->nbr_start[r];
        for (int a = 0; a < 3; a++)
            mw_rc_encode_uint(&rc, &m[has_nbr], mw_zigzag(q[3 * (size_t)r + a] - key_pred(t, q, r, a)));
    }
    free(m);
    int err = mw_rc_enc_finish(&rc) < 0 ? MW_ENOMEM : MW_OK;
    mw_bytes_varint(w, rc.size);
    mw_bytes_put(w, rc.buf, rc.size);
    mw_rc_enc_free(&rc);
    return err == MW_OK && w->error ? MW_ENOMEM : err;
}

int mw_key_write(mw_bytes *w, const mw_topology *t, mw_coeftables *tab, const float *pos,
                 double step, float *decoded)
{
    size_t n = (size_t)t->nv * 3;
    if (step <= 0.0) {
        mw_bytes_u8(w, KEY_RAW);
        for (size_t i = 0; i < n; i++)
            mw_bytes_f32le(w, pos[i]);
        memcpy(decoded, pos, n * sizeof(*pos));
        return w->error ? MW_ENOMEM : MW_OK;
    }
    float fstep = (float)step, origin[3] = {INFINITY, INFINITY, INFINITY};
    for (size_t i = 0; i < n; i++)
        if (pos[i] < origin[i % 3])
            origin[i % 3] = pos[i];
    int64_t *q = malloc(n * sizeof(*q));
    if (!q)
        return MW_ENOMEM;
    int err = MW_OK, fits = 1;
    for (size_t i = 0; i < n && err == MW_OK; i++) {
        double g = floor(((double)pos[i] - origin[i % 3]) / fstep + 0.5);
        if (!(g >= 0 && g < KEY_MAX_Q))
            err = MW_EINVAL;
        q[i] = (int64_t)g;
        fits &= q[i] <= MW_COEF_MAX;
        decoded[i] = grid_value(origin[i % 3], fstep, q[i]);
    }
    if (err == MW_OK) {
        /* Values beyond the coefficient coder's range (a grid of over 2^28
         * steps) keep the version 1 coding. */
        int node = fits && tab;
        mw_bytes_u8(w, node ? KEY_NODE : KEY_GRID);
        mw_bytes_f32le(w, fstep);
        for (int a = 0; a < 3; a++)
            mw_bytes_f32le(w, origin[a]);
        err = node ? write_node(w, t, tab, q) : write_grid(w, t, q);
    }
    free(q);
    return err;
}

/* Receives the key's one node from the coefficient coder. */
typedef struct node_sink {
    int64_t *q;
    size_t n;
} node_sink;

static int take_node(void *opaque, uint32_t k, const int32_t *v)
{
    node_sink *s = opaque;
    (void)k;
    for (size_t i = 0; i < s->n; i++) {
        int64_t g = v ? v[i] : 0;
        if (g < 0 || g >= KEY_MAX_Q)
            return MW_ECORRUPT;
        s->q[i] = g;
    }
    return MW_OK;
}

/* The grid values of a version 1 key into q. */
static int read_grid(const uint8_t *data, size_t size, const mw_topology *t, int64_t *q)
{
    mw_uintmodel *m = malloc(2 * sizeof(*m));
    if (!m)
        return MW_ENOMEM;
    int err = MW_OK;
    mw_rc_dec rc;
    mw_rc_dec_init(&rc, data, size);
    mw_uintmodel_init(&m[0]);
    mw_uintmodel_init(&m[1]);
    for (uint32_t v = 0; v < t->nv && err == MW_OK; v++) {
        int has_nbr = t->nbr_start[v + 1] > t->nbr_start[v];
        for (int a = 0; a < 3; a++) {
            int64_t g = key_pred(t, q, v, a) + mw_unzigzag(mw_rc_decode_uint(&rc, &m[has_nbr]));
            if (g < 0 || g >= KEY_MAX_Q) {
                err = MW_ECORRUPT;
                break;
            }
            q[3 * (size_t)v + a] = g;
        }
    }
    if (err == MW_OK && rc.error)
        err = MW_ECORRUPT;
    free(m);
    return err;
}

int mw_key_read(mw_reader *r, const mw_topology *t, mw_coeftables *tab, int version, float *pos)
{
    size_t n = (size_t)t->nv * 3;
    int mode = mw_read_u8(r);
    if (r->error)
        return MW_ECORRUPT;
    if (mode == KEY_RAW) {
        if (mw_reader_left(r) / 4 < n)
            return MW_ECORRUPT;
        for (size_t i = 0; i < n; i++) {
            pos[i] = mw_read_f32le(r);
            if (!isfinite(pos[i]))
                return MW_ECORRUPT;
        }
        return MW_OK;
    }
    if (mode != KEY_GRID && !(mode == KEY_NODE && version >= 3))
        return MW_ECORRUPT;
    float step = mw_read_f32le(r), origin[3];
    for (int a = 0; a < 3; a++)
        origin[a] = mw_read_f32le(r);
    uint64_t size = mw_read_varint(r);
    if (r->error || !(step > 0) || !isfinite(step) || !isfinite(origin[0]) ||
        !isfinite(origin[1]) || !isfinite(origin[2]) || size > mw_reader_left(r))
        return MW_ECORRUPT;
    const uint8_t *data = mw_read_bytes(r, (size_t)size);
    int64_t *q = calloc(n ? n : 1, sizeof(*q)); /* zeros if the coder never hands a node over */
    if (!q)
        return MW_ENOMEM;
    int err;
    if (mode == KEY_NODE) {
        static const uint8_t level0 = 0;
        mw_coefblock blk = {.level = &level0, .count = 1, .r0 = 0, .nvr = t->nv,
                            .stride = n, .version = version};
        node_sink sink = {q, n};
        err = mw_coef_read(data, (size_t)size, MW_PROFILE_DEFAULT, t, tab, &blk, take_node, &sink);
    } else {
        err = read_grid(data, (size_t)size, t, q);
    }
    if (err == MW_OK && r->error)
        err = MW_ECORRUPT;
    for (size_t i = 0; i < n && err == MW_OK; i++)
        pos[i] = grid_value(origin[i % 3], step, q[i]);
    free(q);
    return err;
}
