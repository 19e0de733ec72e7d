/*
 * Scenes through Assimp: one animation clip of an FBX, glTF, Collada, .x,
 * MD2... baked to per-frame vertex positions of one fixed topology. Each
 * frame evaluates the node hierarchy at the clip's time, then morph-target
 * weights, then linear blend skinning; MD2 vertex animation is imported one
 * keyframe at a time, since Assimp reads only one. Assimp parses untrusted
 * files in C++: every index and count it hands back is checked here before
 * use, and its C API turns its exceptions into a NULL scene.
 */
#define _POSIX_C_SOURCE 200809L

#include <assimp/cimport.h>
#include <assimp/config.h>
#include <assimp/postprocess.h>
#include <assimp/scene.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "cli.h"
#include "import.h"

#define MAX_NODES (1u << 20)
#define MAX_DEPTH 1024u
#define MAX_FRAMES (1u << 20)
#define MAX_VERTICES (1u << 24)
#define MAX_BAKED_BYTES (4ull << 30)
/* Quake 2 steps its models at 10 Hz; an MD2 does not say. */
#define MD2_FPS 10.0
/* Assimp's documented default when a file gives no tick rate. */
#define DEFAULT_TICKS 25.0

static const unsigned import_flags =
    aiProcess_Triangulate | aiProcess_ValidateDataStructure;

typedef struct mat4 {
    double m[4][4]; /* row-major, column vectors: translation in m[i][3] */
} mat4;

typedef struct flat_node {
    const struct aiNode *node;
    int parent; /* -1 for the root */
    const struct aiNodeAnim *chan;
    const struct aiMeshMorphAnim *morph;
} flat_node;

typedef struct instance {
    unsigned node;   /* flat index */
    unsigned mesh;
    uint32_t first;  /* first vertex in the merged topology */
    int *bone_node;  /* flat node of each bone */
} instance;

typedef struct baker {
    const char *name;
    const struct aiScene *sc;
    const struct aiAnimation *anim;
    flat_node *nodes;
    unsigned num_nodes;
    instance *inst;
    unsigned num_inst;
    uint32_t num_vertices, num_triangles;
    mat4 *global;
    double *acc;   /* 3 * max mesh vertices: skinned sum */
    double *wsum;
    float *morphed;
} baker;

/* ---- small math ---- */

static mat4 mat_mul(const mat4 *a, const mat4 *b)
{
    mat4 r;
    for (int i = 0; i < 4; i++)
        for (int j = 0; j < 4; j++) {
            double s = 0.0;
            for (int k = 0; k < 4; k++)
                s += a->m[i][k] * b->m[k][j];
            r.m[i][j] = s;
        }
    return r;
}

static mat4 mat_from_ai(const struct aiMatrix4x4 *t)
{
    const float v[16] = {t->a1, t->a2, t->a3, t->a4, t->b1, t->b2, t->b3, t->b4,
                         t->c1, t->c2, t->c3, t->c4, t->d1, t->d2, t->d3, t->d4};
    mat4 r;
    for (int i = 0; i < 16; i++)
        r.m[i / 4][i % 4] = v[i];
    return r;
}

static void mat_apply(const mat4 *a, const double p[3], double out[3])
{
    for (int i = 0; i < 3; i++)
        out[i] = a->m[i][0] * p[0] + a->m[i][1] * p[1] + a->m[i][2] * p[2] + a->m[i][3];
}

/* T * R * S from a translation, a unit quaternion (w, x, y, z) and a scale. */
static mat4 mat_trs(const double t[3], const double q[4], const double s[3])
{
    double w = q[0], x = q[1], y = q[2], z = q[3];
    double n = sqrt(w * w + x * x + y * y + z * z);
    if (n > 0) {
        w /= n; x /= n; y /= n; z /= n;
    } else {
        w = 1.0;
    }
    const double r[3][3] = {
        {1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)},
        {2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)},
        {2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)},
    };
    mat4 m;
    memset(&m, 0, sizeof m);
    for (int i = 0; i < 3; i++) {
        for (int j = 0; j < 3; j++)
            m.m[i][j] = r[i][j] * s[j];
        m.m[i][3] = t[i];
    }
    m.m[3][3] = 1.0;
    return m;
}

/* The pair of keys around time t and the blend between them; keys are
 * sorted by time (ValidateDataStructure warns otherwise; a reversed pair
 * just takes the earlier key). */
#define KEY_SPAN(keys, n, t, i0, i1, f)                                       \
    do {                                                                      \
        i0 = i1 = 0;                                                          \
        f = 0.0;                                                              \
        if ((t) <= (keys)[0].mTime || (n) == 1)                               \
            break;                                                            \
        if ((t) >= (keys)[(n)-1].mTime) {                                     \
            i0 = i1 = (n)-1;                                                  \
            break;                                                            \
        }                                                                     \
        unsigned lo_ = 0, hi_ = (n)-1;                                        \
        while (hi_ - lo_ > 1) {                                               \
            unsigned mid_ = lo_ + (hi_ - lo_) / 2;                            \
            if ((keys)[mid_].mTime <= (t))                                    \
                lo_ = mid_;                                                   \
            else                                                              \
                hi_ = mid_;                                                   \
        }                                                                     \
        i0 = lo_;                                                             \
        i1 = hi_;                                                             \
        double d_ = (keys)[hi_].mTime - (keys)[lo_].mTime;                    \
        f = d_ > 0 ? ((t) - (keys)[lo_].mTime) / d_ : 0.0;                    \
    } while (0)

static void vec_key(const struct aiVectorKey *k, unsigned n, double t, double out[3])
{
    unsigned i0, i1;
    double f;
    KEY_SPAN(k, n, t, i0, i1, f);
    const struct aiVector3D *a = &k[i0].mValue, *b = &k[i1].mValue;
    out[0] = a->x + f * (b->x - a->x);
    out[1] = a->y + f * (b->y - a->y);
    out[2] = a->z + f * (b->z - a->z);
}

static void quat_key(const struct aiQuatKey *k, unsigned n, double t, double out[4])
{
    unsigned i0, i1;
    double f;
    KEY_SPAN(k, n, t, i0, i1, f);
    const struct aiQuaternion *a = &k[i0].mValue, *b = &k[i1].mValue;
    double qa[4] = {a->w, a->x, a->y, a->z}, qb[4] = {b->w, b->x, b->y, b->z};
    double dot = qa[0] * qb[0] + qa[1] * qb[1] + qa[2] * qb[2] + qa[3] * qb[3];
    if (dot < 0) { /* the shorter way round */
        dot = -dot;
        for (int i = 0; i < 4; i++)
            qb[i] = -qb[i];
    }
    double wa = 1.0 - f, wb = f;
    if (dot < 0.9995) { /* slerp; nearly parallel keys blend linearly */
        double th = acos(dot > 1 ? 1 : dot), s = sin(th);
        wa = sin((1.0 - f) * th) / s;
        wb = sin(f * th) / s;
    }
    for (int i = 0; i < 4; i++)
        out[i] = wa * qa[i] + wb * qb[i];
}

/* ---- the scene ---- */

static int name_eq(const struct aiString *a, const struct aiString *b)
{
    return a->length == b->length && a->length < MAXLEN &&
           memcmp(a->data, b->data, a->length) == 0;
}

static const char *ai_name(const struct aiString *s)
{
    return s->length > 0 && s->length < MAXLEN && memchr(s->data, '\0', MAXLEN) ? s->data : "";
}

/* A morph target whose vertex count differs from its mesh's is only a
 * warning to Assimp's glTF reader, which then keeps the mesh's own
 * positions for it: the clip would bake without moving. The warning is the
 * only trace, so load() listens for it. The CLI imports one file at a
 * time. */
static char target_mismatch[256];

static void on_assimp_log(const char *message, char *user)
{
    (void)user;
    if (!target_mismatch[0] && strstr(message, "does not match the vertex count")) {
        const char *m = strstr(message, "Positions");
        if (!m)
            m = strstr(message, "Normals");
        snprintf(target_mismatch, sizeof target_mismatch, "%s", m ? m : message);
        target_mismatch[strcspn(target_mismatch, "\r\n")] = '\0';
    }
}

static const struct aiScene *load(const char *path, int md2_frame)
{
    struct aiPropertyStore *props = aiCreatePropertyStore();
    if (!props)
        return NULL;
    if (md2_frame >= 0)
        aiSetImportPropertyInteger(props, AI_CONFIG_IMPORT_MD2_KEYFRAME, md2_frame);
    struct aiLogStream log = { on_assimp_log, NULL };
    target_mismatch[0] = '\0';
    aiAttachLogStream(&log);
    const struct aiScene *sc = aiImportFileExWithProperties(path, import_flags, NULL, props);
    aiDetachLogStream(&log);
    aiReleasePropertyStore(props);
    return sc;
}

static const char *ai_error(void)
{
    const char *e = aiGetErrorString();
    return e && *e ? e : "unknown error";
}

/* The keyframe count of an MD2 (its header's num_frames at byte 40), or 0
 * when the file is not one. */
static uint32_t md2_frames(const char *path)
{
    FILE *f = fopen(path, "rb");
    if (!f)
        return 0;
    uint8_t h[44];
    size_t n = fread(h, 1, sizeof h, f);
    fclose(f);
    if (n != sizeof h || memcmp(h, "IDP2", 4) != 0)
        return 0;
    return (uint32_t)h[40] | (uint32_t)h[41] << 8 | (uint32_t)h[42] << 16 | (uint32_t)h[43] << 24;
}

static int flatten(baker *b, const struct aiNode *n, int parent, unsigned depth)
{
    if (!n || depth > MAX_DEPTH || b->num_nodes >= MAX_NODES) {
        cli_error("%s: the node tree is too deep or too large", b->name);
        return CLI_FAIL;
    }
    if (b->num_nodes % 256 == 0) {
        flat_node *p = realloc(b->nodes, (b->num_nodes + 256) * sizeof *p);
        if (!p) {
            cli_error("%s: %s", b->name, mw_strerror(MW_ENOMEM));
            return CLI_FAIL;
        }
        b->nodes = p;
    }
    unsigned me = b->num_nodes++;
    memset(&b->nodes[me], 0, sizeof b->nodes[me]);
    b->nodes[me].node = n;
    b->nodes[me].parent = parent;
    if (n->mNumChildren && !n->mChildren) {
        cli_error("%s: a node lists children it does not hold", b->name);
        return CLI_FAIL;
    }
    for (unsigned i = 0; i < n->mNumChildren; i++)
        if (flatten(b, n->mChildren[i], (int)me, depth + 1) != CLI_OK)
            return CLI_FAIL;
    return CLI_OK;
}

static int find_node(const baker *b, const struct aiString *name)
{
    for (unsigned i = 0; i < b->num_nodes; i++)
        if (name_eq(&b->nodes[i].node->mName, name))
            return (int)i;
    return -1;
}

/* Picks the clip: by index, by name, or the first. */
static int pick_clip(const struct aiScene *sc, const char *name, const char *want,
                     unsigned *out)
{
    if (!want) {
        *out = 0;
        return CLI_OK;
    }
    for (unsigned i = 0; i < sc->mNumAnimations; i++)
        if (strcmp(ai_name(&sc->mAnimations[i]->mName), want) == 0) {
            *out = i;
            return CLI_OK;
        }
    char *end;
    unsigned long v = strtoul(want, &end, 10);
    if (*want && *end == '\0' && v < sc->mNumAnimations) {
        *out = (unsigned)v;
        return CLI_OK;
    }
    cli_error("%s: no animation '%s' (%u clips; 'meshwave info %s' lists them)", name, want,
              sc->mNumAnimations, name);
    return CLI_FAIL;
}

static int mesh_ok(const baker *b, const struct aiMesh *m)
{
    if (!m || !m->mVertices || m->mNumVertices == 0 || m->mNumVertices > MAX_VERTICES ||
        (m->mNumFaces && !m->mFaces) || (m->mNumBones && !m->mBones) ||
        (m->mNumAnimMeshes && !m->mAnimMeshes)) {
        cli_error("%s: a mesh without vertices or with missing arrays", b->name);
        return CLI_FAIL;
    }
    for (unsigned i = 0; i < m->mNumAnimMeshes; i++) {
        const struct aiAnimMesh *am = m->mAnimMeshes[i];
        if (!am || (am->mVertices && am->mNumVertices != m->mNumVertices)) {
            cli_error("%s: mesh '%s': morph target %u changes the topology (%u vertices, the "
                      "mesh has %u)", b->name, ai_name(&m->mName), i, am ? am->mNumVertices : 0,
                      m->mNumVertices);
            return CLI_FAIL;
        }
    }
    return CLI_OK;
}

static int mesh_matches(const struct aiScene *sc, unsigned mi, const char *want)
{
    if (!want)
        return 1;
    if (strcmp(ai_name(&sc->mMeshes[mi]->mName), want) == 0)
        return 1;
    char *end;
    unsigned long v = strtoul(want, &end, 10);
    return *want && *end == '\0' && v == mi;
}

/* Every (node, mesh) pair of the tree, or those of the --mesh one. */
static int collect_instances(baker *b, const char *want)
{
    const struct aiScene *sc = b->sc;
    for (unsigned n = 0; n < b->num_nodes; n++) {
        const struct aiNode *node = b->nodes[n].node;
        if (node->mNumMeshes && !node->mMeshes) {
            cli_error("%s: a node lists meshes it does not hold", b->name);
            return CLI_FAIL;
        }
        for (unsigned k = 0; k < node->mNumMeshes; k++) {
            unsigned mi = node->mMeshes[k];
            if (mi >= sc->mNumMeshes) {
                cli_error("%s: a node names mesh %u of %u", b->name, mi, sc->mNumMeshes);
                return CLI_FAIL;
            }
            if (!mesh_matches(sc, mi, want))
                continue;
            const struct aiMesh *m = sc->mMeshes[mi];
            if (mesh_ok(b, m) != CLI_OK)
                return CLI_FAIL;
            if ((uint64_t)b->num_vertices + m->mNumVertices > MAX_VERTICES) {
                cli_error("%s: more than %u vertices", b->name, MAX_VERTICES);
                return CLI_FAIL;
            }
            instance *p = realloc(b->inst, (b->num_inst + 1) * sizeof *p);
            if (!p) {
                cli_error("%s: %s", b->name, mw_strerror(MW_ENOMEM));
                return CLI_FAIL;
            }
            b->inst = p;
            instance *in = &b->inst[b->num_inst++];
            in->node = n;
            in->mesh = mi;
            in->first = b->num_vertices;
            in->bone_node = NULL;
            b->num_vertices += m->mNumVertices;
            for (unsigned f = 0; f < m->mNumFaces; f++) {
                const struct aiFace *fc = &m->mFaces[f];
                if (fc->mNumIndices != 3)
                    continue; /* points and lines have no surface */
                if (!fc->mIndices || fc->mIndices[0] >= m->mNumVertices ||
                    fc->mIndices[1] >= m->mNumVertices || fc->mIndices[2] >= m->mNumVertices) {
                    cli_error("%s: mesh '%s': face %u names a vertex beyond its %u", b->name,
                              ai_name(&m->mName), f, m->mNumVertices);
                    return CLI_FAIL;
                }
                b->num_triangles++;
            }
            if (m->mNumBones) {
                in->bone_node = malloc(m->mNumBones * sizeof(int));
                if (!in->bone_node) {
                    cli_error("%s: %s", b->name, mw_strerror(MW_ENOMEM));
                    return CLI_FAIL;
                }
                for (unsigned j = 0; j < m->mNumBones; j++) {
                    const struct aiBone *bone = m->mBones[j];
                    int bn = bone ? find_node(b, &bone->mName) : -1;
                    if (bn < 0) {
                        cli_error("%s: mesh '%s': bone %u has no node", b->name,
                                  ai_name(&m->mName), j);
                        return CLI_FAIL;
                    }
                    if (bone->mNumWeights && !bone->mWeights) {
                        cli_error("%s: bone '%s' lists weights it does not hold", b->name,
                                  ai_name(&bone->mName));
                        return CLI_FAIL;
                    }
                    for (unsigned w = 0; w < bone->mNumWeights; w++)
                        if (bone->mWeights[w].mVertexId >= m->mNumVertices) {
                            cli_error("%s: bone '%s' weighs vertex %u of %u", b->name,
                                      ai_name(&bone->mName), bone->mWeights[w].mVertexId,
                                      m->mNumVertices);
                            return CLI_FAIL;
                        }
                    in->bone_node[j] = bn;
                }
            }
        }
    }
    if (b->num_inst == 0) {
        if (want)
            cli_error("%s: no mesh '%s' in the scene ('meshwave info %s' lists them)", b->name,
                      want, b->name);
        else
            cli_error("%s: the scene holds no mesh", b->name);
        return CLI_FAIL;
    }
    return CLI_OK;
}

/* Ties each animated node to its channels in the clip. */
static void bind_channels(baker *b)
{
    const struct aiAnimation *a = b->anim;
    if (!a)
        return;
    for (unsigned c = 0; c < a->mNumChannels && a->mChannels; c++) {
        const struct aiNodeAnim *ch = a->mChannels[c];
        if (!ch || ch->mNumPositionKeys == 0 || !ch->mPositionKeys ||
            ch->mNumRotationKeys == 0 || !ch->mRotationKeys || ch->mNumScalingKeys == 0 ||
            !ch->mScalingKeys)
            continue; /* ValidateDataStructure refuses these; never trust it alone */
        int n = find_node(b, &ch->mNodeName);
        if (n >= 0 && !b->nodes[n].chan)
            b->nodes[n].chan = ch;
    }
    for (unsigned c = 0; c < a->mNumMorphMeshChannels && a->mMorphMeshChannels; c++) {
        const struct aiMeshMorphAnim *ch = a->mMorphMeshChannels[c];
        if (!ch || ch->mNumKeys == 0 || !ch->mKeys)
            continue;
        int n = find_node(b, &ch->mName);
        if (n >= 0 && !b->nodes[n].morph)
            b->nodes[n].morph = ch;
    }
}

static void eval_nodes(baker *b, double t)
{
    for (unsigned i = 0; i < b->num_nodes; i++) {
        const flat_node *fn = &b->nodes[i];
        mat4 local;
        if (fn->chan) {
            double p[3], q[4], s[3];
            vec_key(fn->chan->mPositionKeys, fn->chan->mNumPositionKeys, t, p);
            quat_key(fn->chan->mRotationKeys, fn->chan->mNumRotationKeys, t, q);
            vec_key(fn->chan->mScalingKeys, fn->chan->mNumScalingKeys, t, s);
            local = mat_trs(p, q, s);
        } else {
            local = mat_from_ai(&fn->node->mTransformation);
        }
        /* Parents come first in the flattened order. */
        b->global[i] = fn->parent < 0 ? local : mat_mul(&b->global[fn->parent], &local);
    }
}

/* The morphed positions of a mesh: Assimp stores each target as whole
 * positions (base plus delta), so base + sum w (target - base). */
static void morph(baker *b, const struct aiMesh *m, const struct aiMeshMorphAnim *ch, double t)
{
    for (unsigned v = 0; v < m->mNumVertices; v++) {
        b->morphed[3 * v] = m->mVertices[v].x;
        b->morphed[3 * v + 1] = m->mVertices[v].y;
        b->morphed[3 * v + 2] = m->mVertices[v].z;
    }
    if (!ch)
        return;
    unsigned i0, i1;
    double f;
    KEY_SPAN(ch->mKeys, ch->mNumKeys, t, i0, i1, f);
    for (int side = 0; side < 2; side++) {
        const struct aiMeshMorphKey *k = &ch->mKeys[side ? i1 : i0];
        double kw = side ? f : 1.0 - f;
        if (kw == 0.0 || !k->mValues || !k->mWeights)
            continue;
        for (unsigned j = 0; j < k->mNumValuesAndWeights; j++) {
            unsigned target = k->mValues[j];
            if (target >= m->mNumAnimMeshes || !m->mAnimMeshes[target]->mVertices)
                continue;
            double w = kw * k->mWeights[j];
            const struct aiVector3D *tv = m->mAnimMeshes[target]->mVertices;
            for (unsigned v = 0; v < m->mNumVertices; v++) {
                b->morphed[3 * v] += (float)(w * (tv[v].x - m->mVertices[v].x));
                b->morphed[3 * v + 1] += (float)(w * (tv[v].y - m->mVertices[v].y));
                b->morphed[3 * v + 2] += (float)(w * (tv[v].z - m->mVertices[v].z));
            }
        }
    }
}

static void bake_instance(baker *b, const instance *in, double t, float *out)
{
    const struct aiMesh *m = b->sc->mMeshes[in->mesh];
    morph(b, m, b->nodes[in->node].morph, t);
    const mat4 *node = &b->global[in->node];
    if (m->mNumBones) {
        memset(b->acc, 0, (size_t)m->mNumVertices * 3 * sizeof(double));
        memset(b->wsum, 0, (size_t)m->mNumVertices * sizeof(double));
        for (unsigned j = 0; j < m->mNumBones; j++) {
            const struct aiBone *bone = m->mBones[j];
            mat4 off = mat_from_ai(&bone->mOffsetMatrix);
            mat4 skin = mat_mul(&b->global[in->bone_node[j]], &off);
            for (unsigned k = 0; k < bone->mNumWeights; k++) {
                unsigned v = bone->mWeights[k].mVertexId;
                double w = bone->mWeights[k].mWeight, p[3], q[3];
                for (int c = 0; c < 3; c++)
                    p[c] = b->morphed[3 * v + c];
                mat_apply(&skin, p, q);
                for (int c = 0; c < 3; c++)
                    b->acc[3 * v + c] += w * q[c];
                b->wsum[v] += w;
            }
        }
    }
    for (unsigned v = 0; v < m->mNumVertices; v++) {
        double p[3], q[3];
        if (m->mNumBones && b->wsum[v] > 0) {
            /* Weights that do not sum to 1 are normalised, as viewers do. */
            for (int c = 0; c < 3; c++)
                q[c] = b->acc[3 * v + c] / b->wsum[v];
        } else {
            for (int c = 0; c < 3; c++)
                p[c] = b->morphed[3 * v + c];
            mat_apply(node, p, q);
        }
        float *o = out + 3 * ((size_t)in->first + v);
        for (int c = 0; c < 3; c++)
            o[c] = (float)q[c];
    }
}

static void fill_triangles(const baker *b, uint32_t *tri)
{
    size_t t = 0;
    for (unsigned i = 0; i < b->num_inst; i++) {
        const struct aiMesh *m = b->sc->mMeshes[b->inst[i].mesh];
        for (unsigned f = 0; f < m->mNumFaces; f++) {
            const struct aiFace *fc = &m->mFaces[f];
            if (fc->mNumIndices != 3)
                continue; /* as counted, and checked, by collect_instances */
            for (int c = 0; c < 3; c++)
                tri[t++] = b->inst[i].first + fc->mIndices[c];
        }
    }
}

/* The clip's own rate: its smallest step between keys, in [10, 120] fps. */
static double clip_rate(const struct aiAnimation *a)
{
    double tps = a->mTicksPerSecond > 0 ? a->mTicksPerSecond : DEFAULT_TICKS;
    double gap = INFINITY;
#define GAPS(keys, n)                                                         \
    for (unsigned k_ = 1; (keys) && k_ < (n); k_++) {                         \
        double d_ = (keys)[k_].mTime - (keys)[k_ - 1].mTime;                  \
        if (d_ > 1e-9 && d_ < gap)                                            \
            gap = d_;                                                         \
    }
    for (unsigned c = 0; c < a->mNumChannels && a->mChannels; c++) {
        const struct aiNodeAnim *ch = a->mChannels[c];
        if (!ch)
            continue;
        GAPS(ch->mPositionKeys, ch->mNumPositionKeys);
        GAPS(ch->mRotationKeys, ch->mNumRotationKeys);
        GAPS(ch->mScalingKeys, ch->mNumScalingKeys);
    }
    for (unsigned c = 0; c < a->mNumMorphMeshChannels && a->mMorphMeshChannels; c++)
        if (a->mMorphMeshChannels[c])
            GAPS(a->mMorphMeshChannels[c]->mKeys, a->mMorphMeshChannels[c]->mNumKeys);
#undef GAPS
    if (!isfinite(gap))
        return 30.0;
    double r = tps / gap;
    if (fabs(r - round(r)) < 1e-3 * r)
        r = round(r);
    return r < 10.0 ? 10.0 : r > 120.0 ? 120.0 : r;
}

/* Frames from 0 to seconds, both included; a duration a float rounding short
 * of a whole frame (4.19999 s at 30 fps, from keys in float milliseconds)
 * still gets its last frame. */
static uint64_t frames_for(double seconds, double fps)
{
    double n = floor(seconds * fps + 1e-3) + 1.0;
    return n > (double)MAX_FRAMES ? (uint64_t)MAX_FRAMES + 1 : (uint64_t)n;
}

static int alloc_frames(const char *name, mw_anim *a, uint32_t vertices, uint64_t frames,
                        uint32_t triangles)
{
    if (frames > MAX_FRAMES ||
        (uint64_t)vertices * 12 * frames > MAX_BAKED_BYTES) {
        cli_error("%s: %llu frames of %u vertices are too many to bake (at most %u frames, "
                  "%llu MiB; --fps lowers the rate)", name, (unsigned long long)frames, vertices,
                  MAX_FRAMES, MAX_BAKED_BYTES >> 20);
        return CLI_FAIL;
    }
    if (mw_anim_alloc(a, vertices, (uint32_t)frames, triangles) != MW_OK) {
        cli_error("%s: %s", name, mw_strerror(MW_ENOMEM));
        return CLI_FAIL;
    }
    return CLI_OK;
}

static void baker_free(baker *b)
{
    for (unsigned i = 0; i < b->num_inst; i++)
        free(b->inst[i].bone_node);
    free(b->inst);
    free(b->nodes);
    free(b->global);
    free(b->acc);
    free(b->wsum);
    free(b->morphed);
    memset(b, 0, sizeof *b);
}

/* Fills the baker for sc, with the clip anim (may be NULL: the static pose). */
static int baker_init(baker *b, const char *name, const struct aiScene *sc,
                      const struct aiAnimation *anim, const char *mesh)
{
    memset(b, 0, sizeof *b);
    b->name = name;
    b->sc = sc;
    b->anim = anim;
    if (!sc->mRootNode || (sc->mNumMeshes && !sc->mMeshes)) {
        cli_error("%s: the scene has no node tree", name);
        return CLI_FAIL;
    }
    if (flatten(b, sc->mRootNode, -1, 0) != CLI_OK || collect_instances(b, mesh) != CLI_OK)
        return CLI_FAIL;
    bind_channels(b);
    unsigned most = 0;
    for (unsigned i = 0; i < b->num_inst; i++)
        if (sc->mMeshes[b->inst[i].mesh]->mNumVertices > most)
            most = sc->mMeshes[b->inst[i].mesh]->mNumVertices;
    b->global = malloc(b->num_nodes * sizeof *b->global);
    b->acc = malloc((size_t)most * 3 * sizeof(double));
    b->wsum = malloc((size_t)most * sizeof(double));
    b->morphed = malloc((size_t)most * 3 * sizeof(float));
    if (!b->global || !b->acc || !b->wsum || !b->morphed) {
        cli_error("%s: %s", name, mw_strerror(MW_ENOMEM));
        return CLI_FAIL;
    }
    return CLI_OK;
}

static void bake_frame(baker *b, double ticks, float *out)
{
    eval_nodes(b, ticks);
    for (unsigned i = 0; i < b->num_inst; i++)
        bake_instance(b, &b->inst[i], ticks, out);
}

/* ---- MD2: one import per keyframe ---- */

static int same_topology(const baker *b, const mw_anim *a)
{
    if (b->num_vertices != a->num_vertices || b->num_triangles != a->num_triangles)
        return 0;
    uint32_t *tri = malloc((size_t)a->num_triangles * 3 * sizeof *tri + 1);
    if (!tri)
        return 0;
    fill_triangles(b, tri);
    int same = memcmp(tri, a->triangles, (size_t)a->num_triangles * 3 * sizeof *tri) == 0;
    free(tri);
    return same;
}

/* Linear resampling of keyframes at rate from to rate to. */
static int resample(const char *name, mw_anim *a, double to)
{
    double from = a->fps;
    uint64_t frames = frames_for((a->num_frames - 1) / from, to);
    mw_anim r;
    memset(&r, 0, sizeof r);
    if (alloc_frames(name, &r, a->num_vertices, frames, a->num_triangles) != CLI_OK)
        return CLI_FAIL;
    size_t n = (size_t)a->num_vertices * 3;
    for (uint64_t f = 0; f < frames; f++) {
        double k = (double)f / to * from;
        uint32_t k0 = (uint32_t)k;
        if (k0 >= a->num_frames - 1)
            k0 = a->num_frames - 1;
        uint32_t k1 = k0 + 1 < a->num_frames ? k0 + 1 : k0;
        double w = k - k0;
        const float *p0 = a->positions + k0 * n, *p1 = a->positions + k1 * n;
        for (size_t i = 0; i < n; i++)
            r.positions[f * n + i] = (float)(p0[i] + w * (p1[i] - p0[i]));
    }
    if (a->num_triangles)
        memcpy(r.triangles, a->triangles, (size_t)a->num_triangles * 3 * sizeof *r.triangles);
    r.fps = to;
    mw_anim_free(a);
    *a = r;
    return CLI_OK;
}

static int bake_md2(mw_anim *a, const char *path, const char *name, uint32_t frames,
                    const import_opts *o)
{
    if (frames > MAX_FRAMES) {
        cli_error("%s: %u keyframes is more than %u", name, frames, MAX_FRAMES);
        return CLI_FAIL;
    }
    int ok = CLI_OK;
    for (uint32_t k = 0; k < frames && ok == CLI_OK; k++) {
        const struct aiScene *sc = load(path, (int)k);
        if (!sc) {
            cli_error("%s: keyframe %u: %s", name, k, ai_error());
            return CLI_FAIL;
        }
        baker b;
        ok = baker_init(&b, name, sc, NULL, o->mesh);
        if (ok == CLI_OK && k == 0) {
            ok = alloc_frames(name, a, b.num_vertices, frames, b.num_triangles);
            if (ok == CLI_OK)
                fill_triangles(&b, a->triangles);
        } else if (ok == CLI_OK && !same_topology(&b, a)) {
            cli_error("%s: keyframe %u changes the topology (%u vertices, %u triangles; "
                      "keyframe 0 has %u, %u)", name, k, b.num_vertices, b.num_triangles,
                      a->num_vertices, a->num_triangles);
            ok = CLI_FAIL;
        }
        if (ok == CLI_OK)
            bake_frame(&b, 0.0, a->positions + (size_t)k * a->num_vertices * 3);
        baker_free(&b);
        aiReleaseImport(sc);
    }
    if (ok != CLI_OK)
        return CLI_FAIL;
    a->fps = MD2_FPS;
    if (o->fps > 0 && o->fps != MD2_FPS && frames > 1)
        return resample(name, a, o->fps);
    return CLI_OK;
}

/* ---- the interface ---- */

int import_available(void)
{
    return 1;
}

int import_claims(const char *path)
{
    const char *dot = strrchr(path, '.');
    if (!dot || strchr(dot, '/'))
        return 0;
    /* Our own readers keep OBJ; Assimp's would lose the vertex order. */
    if (strcmp(dot, ".obj") == 0 || strcmp(dot, ".OBJ") == 0)
        return 0;
    return aiIsExtensionSupported(dot) == AI_TRUE;
}

int import_bake(mw_anim *a, const char *path, const import_opts *o)
{
    const char *name = cli_display_name(path, 0);
    memset(a, 0, sizeof *a);
    uint32_t md2 = md2_frames(path);
    if (md2 > 0) {
        if (o->animation)
            cli_warn("%s: an MD2 holds one clip of %u keyframes; --animation is ignored",
                     name, md2);
        return bake_md2(a, path, name, md2, o);
    }
    const struct aiScene *sc = load(path, -1);
    if (!sc) {
        cli_error("%s: %s", name, ai_error());
        return CLI_FAIL;
    }
    int ok = CLI_FAIL;
    baker b;
    memset(&b, 0, sizeof b);
    unsigned clip = 0;
    if (target_mismatch[0]) {
        cli_error("%s: a morph target changes the topology (%s)", name, target_mismatch);
        goto done;
    }
    if (sc->mNumAnimations == 0 || !sc->mAnimations) {
        cli_error("%s: no animation in the file (%u meshes, static)", name, sc->mNumMeshes);
        goto done;
    }
    if (pick_clip(sc, name, o->animation, &clip) != CLI_OK)
        goto done;
    const struct aiAnimation *an = sc->mAnimations[clip];
    if (!an || !(an->mDuration >= 0) || !isfinite(an->mDuration)) {
        cli_error("%s: animation %u has no valid duration", name, clip);
        goto done;
    }
    if (baker_init(&b, name, sc, an, o->mesh) != CLI_OK)
        goto done;
    double tps = an->mTicksPerSecond > 0 ? an->mTicksPerSecond : DEFAULT_TICKS;
    double fps = o->fps > 0 ? o->fps : clip_rate(an);
    uint64_t frames = frames_for(an->mDuration / tps, fps);
    if (alloc_frames(name, a, b.num_vertices, frames, b.num_triangles) != CLI_OK)
        goto done;
    fill_triangles(&b, a->triangles);
    for (uint64_t f = 0; f < frames; f++)
        bake_frame(&b, (double)f / fps * tps, a->positions + f * b.num_vertices * 3);
    a->fps = fps;
    ok = CLI_OK;
done:
    baker_free(&b);
    aiReleaseImport(sc);
    if (ok != CLI_OK)
        mw_anim_free(a);
    return ok;
}

static void json_key(FILE *f, const char *key, int first)
{
    fputs(first ? "" : ", ", f);
    cli_json_string(f, key);
    fputs(": ", f);
}

int import_info(const char *path, int json)
{
    const char *name = cli_display_name(path, 0);
    uint32_t md2 = md2_frames(path);
    const struct aiScene *sc = load(path, md2 ? 0 : -1);
    if (!sc) {
        cli_error("%s: %s", name, ai_error());
        return CLI_FAIL;
    }
    if (json) {
        fputs("{", stdout);
        json_key(stdout, "file", 1);
        cli_json_string(stdout, name);
        json_key(stdout, "clips", 0);
        fputs("[", stdout);
    } else {
        printf("%s: a scene read through Assimp\n", name);
        printf("clips: %u\n", md2 ? 1u : sc->mNumAnimations);
    }
    if (md2) {
        if (json)
            printf("{\"index\": 0, \"name\": \"\", \"keyframes\": %u, \"duration\": ", md2);
        else
            printf("  0: vertex animation, %u keyframes, %g s at %g fps\n", md2,
                   (md2 - 1) / MD2_FPS, MD2_FPS);
        if (json) {
            cli_json_double(stdout, (md2 - 1) / MD2_FPS);
            printf(", \"fps\": %g}", MD2_FPS);
        }
    }
    for (unsigned i = 0; !md2 && sc->mAnimations && i < sc->mNumAnimations; i++) {
        const struct aiAnimation *an = sc->mAnimations[i];
        if (!an)
            continue;
        double tps = an->mTicksPerSecond > 0 ? an->mTicksPerSecond : DEFAULT_TICKS;
        double secs = an->mDuration / tps, fps = clip_rate(an);
        if (json) {
            printf("%s{\"index\": %u, \"name\": ", i ? ", " : "", i);
            cli_json_string(stdout, ai_name(&an->mName));
            printf(", \"duration\": ");
            cli_json_double(stdout, secs);
            printf(", \"fps\": ");
            cli_json_double(stdout, fps);
            printf(", \"frames\": %llu, \"node_channels\": %u, \"morph_channels\": %u}",
                   (unsigned long long)frames_for(secs, fps), an->mNumChannels,
                   an->mNumMorphMeshChannels);
        } else {
            printf("  %u: '%s', %g s, %llu frames at %g fps, %u node channels, %u morph "
                   "channels\n", i, ai_name(&an->mName), secs,
                   (unsigned long long)frames_for(secs, fps), fps, an->mNumChannels,
                   an->mNumMorphMeshChannels);
        }
    }
    if (json) {
        fputs("]", stdout);
        json_key(stdout, "meshes", 0);
        fputs("[", stdout);
    } else {
        printf("meshes: %u\n", sc->mNumMeshes);
    }
    uint64_t total = 0;
    for (unsigned i = 0; sc->mMeshes && i < sc->mNumMeshes; i++) {
        const struct aiMesh *m = sc->mMeshes[i];
        if (!m)
            continue;
        unsigned tris = 0;
        for (unsigned f = 0; m->mFaces && f < m->mNumFaces; f++)
            tris += m->mFaces[f].mNumIndices == 3;
        total += m->mNumVertices;
        if (json) {
            printf("%s{\"index\": %u, \"name\": ", i ? ", " : "", i);
            cli_json_string(stdout, ai_name(&m->mName));
            printf(", \"vertices\": %u, \"triangles\": %u, \"bones\": %u, \"morph_targets\": %u}",
                   m->mNumVertices, tris, m->mNumBones, m->mNumAnimMeshes);
        } else {
            printf("  %u: '%s', %u vertices, %u triangles, %u bones, %u morph targets\n", i,
                   ai_name(&m->mName), m->mNumVertices, tris, m->mNumBones, m->mNumAnimMeshes);
        }
    }
    if (json)
        printf("], \"vertices\": %llu}\n", (unsigned long long)total);
    else
        printf("vertices: %llu in all meshes (baking merges every use of a mesh in the node "
               "tree)\n", (unsigned long long)total);
    aiReleaseImport(sc);
    return CLI_OK;
}
