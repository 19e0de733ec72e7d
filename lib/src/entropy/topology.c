/*
 * Vertex order and neighbours, and the coding of the triangle list.
 *
 * Coefficients are coded vertex by vertex in a breadth-first traversal of
 * the mesh, so that most vertices have already-decoded neighbours to be
 * predicted from. Both sides derive the traversal from the triangles alone.
 */
#include <stdlib.h>
#include <string.h>

#include "common/bitio.h"
#include "common/intmath.h"
#include "entropy/topology.h"
#include "entropy/rangecoder.h"

/* Neighbours used for prediction: the earliest few are enough and bound
 * the work per coefficient on badly connected meshes. */
#define MW_MAX_PRED_NEIGHBOURS 12

void mw_topology_free(mw_topology *t)
{
    if (!t)
        return;
    free(t->tris);
    free(t->order);
    free(t->rank);
    free(t->nbr_start);
    free(t->nbr);
    memset(t, 0, sizeof(*t));
}

static int cmp_u32(const void *a, const void *b)
{
    uint32_t x = *(const uint32_t *)a, y = *(const uint32_t *)b;
    return x < y ? -1 : x > y;
}

/* Sorts a vertex's list: most hold a handful, where an insertion sort
 * costs a fraction of a qsort call, and building a mesh's topology sorts
 * lists for every vertex (in the decoder too); a long one (a huge fan)
 * still takes qsort. */
static void sort_u32(uint32_t *v, size_t n)
{
    if (n > 32) {
        qsort(v, n, sizeof(*v), cmp_u32);
        return;
    }
    for (size_t i = 1; i < n; i++) {
        uint32_t x = v[i];
        size_t j = i;
        for (; j > 0 && v[j - 1] > x; j--)
            v[j] = v[j - 1];
        v[j] = x;
    }
}

int mw_topology_build(mw_topology *t, uint32_t nv, const uint32_t *tris, uint32_t nt)
{
    memset(t, 0, sizeof(*t));
    if (nv == 0 || (nt && !tris))
        return MW_EINVAL;
    for (size_t i = 0; i < (size_t)nt * 3; i++)
        if (tris[i] >= nv)
            return MW_EINVAL;

    int err = MW_ENOMEM;
    size_t nidx = (size_t)nt * 3;
    uint32_t *adj_start = calloc((size_t)nv + 1, sizeof(*adj_start));
    uint32_t *adj = malloc((nidx * 2 + 1) * sizeof(*adj));
    uint8_t *seen = calloc(nv, 1);
    t->tris = malloc((nidx + 1) * sizeof(*t->tris));
    t->order = malloc((size_t)nv * sizeof(*t->order));
    t->rank = malloc((size_t)nv * sizeof(*t->rank));
    t->nbr_start = calloc((size_t)nv + 1, sizeof(*t->nbr_start));
    if (!adj_start || !adj || !seen || !t->tris || !t->order || !t->rank || !t->nbr_start)
        goto out;
    t->nv = nv;
    t->nt = nt;
    if (nidx)
        memcpy(t->tris, tris, nidx * sizeof(*tris));

    /* Adjacency in CSR form, each list sorted and without repeats. */
    for (size_t i = 0; i < nt; i++)
        for (int c = 0; c < 3; c++) {
            adj_start[tris[3 * i + c] + 1] += 2;
        }
    for (uint32_t v = 0; v < nv; v++)
        adj_start[v + 1] += adj_start[v];
    uint32_t *cur = t->rank; /* borrowed as fill cursors */
    memcpy(cur, adj_start, (size_t)nv * sizeof(*cur));
    for (size_t i = 0; i < nt; i++)
        for (int c = 0; c < 3; c++) {
            uint32_t a = tris[3 * i + c];
            adj[cur[a]++] = tris[3 * i + (c + 1) % 3];
            adj[cur[a]++] = tris[3 * i + (c + 2) % 3];
        }
    uint32_t wpos = 0;
    for (uint32_t v = 0; v < nv; v++) {
        uint32_t b = adj_start[v], e = adj_start[v + 1];
        sort_u32(adj + b, e - b);
        adj_start[v] = wpos;
        for (uint32_t i = b; i < e; i++)
            if ((i == b || adj[i] != adj[i - 1]) && adj[i] != v)
                adj[wpos++] = adj[i];
    }
    adj_start[nv] = wpos;

    /* Breadth first from the lowest unvisited id; t->order is the queue. */
    uint32_t head = 0, tail = 0;
    for (uint32_t root = 0; root < nv; root++) {
        if (seen[root])
            continue;
        seen[root] = 1;
        t->order[tail++] = root;
        while (head < tail) {
            uint32_t v = t->order[head++];
            for (uint32_t i = adj_start[v]; i < adj_start[v + 1]; i++)
                if (!seen[adj[i]]) {
                    seen[adj[i]] = 1;
                    t->order[tail++] = adj[i];
                }
        }
    }
    for (uint32_t r = 0; r < nv; r++)
        t->rank[t->order[r]] = r;

    /* Earlier neighbours, as traversal positions, ascending. */
    for (uint32_t r = 0; r < nv; r++) {
        uint32_t v = t->order[r], k = 0;
        for (uint32_t i = adj_start[v]; i < adj_start[v + 1] && k < MW_MAX_PRED_NEIGHBOURS; i++)
            if (t->rank[adj[i]] < r)
                k++;
        t->nbr_start[r + 1] = t->nbr_start[r] + k;
    }
    t->nbr = malloc(((size_t)t->nbr_start[nv] + 1) * sizeof(*t->nbr));
    if (!t->nbr)
        goto out;
    for (uint32_t r = 0; r < nv; r++) {
        uint32_t v = t->order[r], k = t->nbr_start[r];
        for (uint32_t i = adj_start[v]; i < adj_start[v + 1] && k < t->nbr_start[r + 1]; i++)
            if (t->rank[adj[i]] < r)
                t->nbr[k++] = t->rank[adj[i]];
        sort_u32(t->nbr + t->nbr_start[r], k - t->nbr_start[r]);
    }
    err = MW_OK;
out:
    free(adj_start);
    free(adj);
    free(seen);
    if (err != MW_OK)
        mw_topology_free(t);
    return err;
}

/* Corner 0 of each triangle is coded against corner 0 of the previous one,
 * corners 1 and 2 against corner 0 of their own: index lists of real meshes
 * are local, so the differences are small. */
int mw_topology_write(mw_bytes *w, uint32_t nv, const uint32_t *tris, uint32_t nt)
{
    mw_rc_enc rc;
    mw_uintmodel *m = malloc(3 * sizeof(*m));
    if (!m)
        return MW_ENOMEM;
    for (int c = 0; c < 3; c++)
        mw_uintmodel_init(&m[c]);
    mw_rc_enc_init(&rc);
    int64_t prev = 0;
    for (uint32_t i = 0; i < nt; i++) {
        int64_t a = tris[3 * i];
        mw_rc_encode_uint(&rc, &m[0], mw_zigzag(a - prev));
        mw_rc_encode_uint(&rc, &m[1], mw_zigzag((int64_t)tris[3 * i + 1] - a));
        mw_rc_encode_uint(&rc, &m[2], mw_zigzag((int64_t)tris[3 * i + 2] - a));
        prev = a;
    }
    int err = mw_rc_enc_finish(&rc) < 0 ? MW_ENOMEM : MW_OK;
    if (err == MW_OK)
        mw_bytes_put(w, rc.buf, rc.size);
    mw_rc_enc_free(&rc);
    free(m);
    return err;
}

int mw_topology_read(const uint8_t *data, size_t size, uint32_t nv, uint32_t nt, uint32_t *tris)
{
    mw_rc_dec rc_init;
    mw_uintmodel *m = malloc(3 * sizeof(*m));
    if (!m)
        return MW_ENOMEM;
    for (int c = 0; c < 3; c++)
        mw_uintmodel_init(&m[c]);
    mw_rc_dec_init(&rc_init, data, size);
    /* A copy no out-of-line call sees, kept in registers (coefcode.c). */
    mw_rc_dec rc = rc_init;
    int64_t prev = 0;
    int err = MW_OK;
    for (uint32_t i = 0; i < nt && err == MW_OK; i++) {
        /* The deltas of a triangle's corners keep about the same bit
         * lengths from triangle to triangle. */
        int64_t a = prev + mw_unzigzag(mw_rc_decode_skewed_uint(&rc, &m[0]));
        int64_t b = a + mw_unzigzag(mw_rc_decode_skewed_uint(&rc, &m[1]));
        int64_t c = a + mw_unzigzag(mw_rc_decode_skewed_uint(&rc, &m[2]));
        if (rc.error || a < 0 || b < 0 || c < 0 || a >= nv || b >= nv || c >= nv) {
            err = MW_ECORRUPT;
            break;
        }
        tris[3 * i] = (uint32_t)a;
        tris[3 * i + 1] = (uint32_t)b;
        tris[3 * i + 2] = (uint32_t)c;
        prev = a;
    }
    free(m);
    return err;
}
