/*
 * Wavefront OBJ, the part a fixed-topology mesh needs: "v x y z" lines give
 * the positions of one frame, "f" lines the faces. Faces take the v, v/vt,
 * v//vn and v/vt/vn forms and negative (relative) indices, and polygons are
 * triangulated as fans. Texture coordinates, normals, groups, materials and
 * the other statements are skipped. Numbers are read and written with '.'
 * whatever the C locale says.
 */
#include <locale.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "io/meshio_internal.h"

typedef struct obj_line {
    const char *p, *end; /* the line without its newline or comment */
} obj_line;

typedef struct obj_reader {
    const char *text, *end, *next;
    unsigned long line_no;
    const char *name;
    mw_io_error *err;
    char point;          /* the locale's decimal point, when it is not '.' */
} obj_reader;

/* The next line, with the comment and trailing \r cut; 0 at the end. */
static int next_line(obj_reader *r, obj_line *l)
{
    if (r->next >= r->end)
        return 0;
    const char *s = r->next;
    const char *nl = memchr(s, '\n', (size_t)(r->end - s));
    const char *e = nl ? nl : r->end;
    r->next = nl ? nl + 1 : r->end;
    r->line_no++;
    const char *hash = memchr(s, '#', (size_t)(e - s));
    if (hash)
        e = hash;
    l->p = s;
    l->end = e;
    return 1;
}

static int is_space(char c)
{
    return c == ' ' || c == '\t' || c == '\r' || c == '\f' || c == '\v';
}

/* The next whitespace-separated token of the line; 0 when there is none. */
static int next_token(obj_line *l, const char **tok, size_t *len)
{
    while (l->p < l->end && is_space(*l->p))
        l->p++;
    if (l->p >= l->end)
        return 0;
    const char *s = l->p;
    while (l->p < l->end && !is_space(*l->p))
        l->p++;
    *tok = s;
    *len = (size_t)(l->p - s);
    return 1;
}

static int token_is(const char *tok, size_t len, const char *word)
{
    return strlen(word) == len && memcmp(tok, word, len) == 0;
}

static int is_alpha(char c)
{
    return (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || c == '_';
}

static int is_digit(char c)
{
    return c >= '0' && c <= '9';
}

static int fail_line(obj_reader *r, int code, const char *what, const char *tok, size_t len)
{
    if (len > 40)
        len = 40;
    return mw_io_fail(r->err, code, "%s: line %lu: %s '%.*s'", r->name, r->line_no, what,
                      (int)len, tok);
}

/* A float token, strictly: the whole token must be a finite number. */
static int parse_float(obj_reader *r, const char *tok, size_t len, float *out)
{
    char buf[128];
    if (len == 0 || len >= sizeof buf)
        return fail_line(r, MW_EFORMAT, "bad number", tok, len);
    memcpy(buf, tok, len);
    buf[len] = 0;
    if (r->point) {
        /* strtof follows LC_NUMERIC: the file's '.' becomes the locale's. */
        for (size_t i = 0; i < len; i++) {
            if (buf[i] == r->point)
                return fail_line(r, MW_EFORMAT, "bad number", tok, len);
            if (buf[i] == '.')
                buf[i] = r->point;
        }
    }
    char *endp;
    float v = strtof(buf, &endp);
    if (endp != buf + len || !isfinite(v))
        return fail_line(r, MW_EFORMAT, "bad number", tok, len);
    *out = v;
    return MW_OK;
}

/* An optionally negative decimal integer filling [tok, tok + len). */
static int parse_int(const char *tok, size_t len, long long *out)
{
    size_t i = 0;
    int neg = 0;
    if (i < len && (tok[i] == '-' || tok[i] == '+'))
        neg = tok[i++] == '-';
    if (i == len)
        return 0;
    long long v = 0;
    for (; i < len; i++) {
        if (!is_digit(tok[i]))
            return 0;
        if (v > (1LL << 40))
            return 0; /* far beyond any index */
        v = v * 10 + (tok[i] - '0');
    }
    *out = neg ? -v : v;
    return 1;
}

/* A face corner, v[/[vt][/vn]]: returns the 0-based vertex index. */
static int parse_corner(obj_reader *r, const char *tok, size_t len, uint64_t seen,
                        uint64_t total, uint32_t *out)
{
    const char *slash = memchr(tok, '/', len);
    size_t vlen = slash ? (size_t)(slash - tok) : len;
    long long v;
    if (!parse_int(tok, vlen, &v))
        return fail_line(r, MW_EFORMAT, "bad face corner", tok, len);
    if (slash) {
        /* vt may be empty (v//vn); vn, when its slash is there, may not. */
        const char *s = slash + 1, *e = tok + len;
        const char *slash2 = memchr(s, '/', (size_t)(e - s));
        long long dummy;
        size_t tlen = slash2 ? (size_t)(slash2 - s) : (size_t)(e - s);
        if ((tlen || !slash2) && !parse_int(s, tlen, &dummy))
            return fail_line(r, MW_EFORMAT, "bad face corner", tok, len);
        if (slash2 && !parse_int(slash2 + 1, (size_t)(e - slash2 - 1), &dummy))
            return fail_line(r, MW_EFORMAT, "bad face corner", tok, len);
    }
    long long idx;
    if (v > 0)
        idx = v - 1;                /* 1-based, over the whole file */
    else if (v < 0)
        idx = (long long)seen + v;  /* relative to the vertices so far */
    else
        idx = -1;
    if (idx < 0 || (uint64_t)idx >= total) {
        if (len > 40)
            len = 40;
        return mw_io_fail(r->err, MW_EFORMAT,
                          "%s: line %lu: face index '%.*s' out of range (%llu vertices)",
                          r->name, r->line_no, (int)len, tok,
                          (unsigned long long)(v < 0 ? seen : total));
    }
    *out = (uint32_t)idx;
    return MW_OK;
}

static void reader_reset(obj_reader *r)
{
    r->next = r->text;
    r->line_no = 0;
}

/* Pass 1: count vertices and fan triangles, check the statements' shape. */
static int obj_count(obj_reader *r, uint64_t *nv, uint64_t *nt)
{
    obj_line l;
    *nv = *nt = 0;
    while (next_line(r, &l)) {
        if (memchr(l.p, 0, (size_t)(l.end - l.p)))
            return mw_io_fail(r->err, MW_EFORMAT, "%s: line %lu: NUL byte (not an OBJ text)",
                              r->name, r->line_no);
        const char *tok;
        size_t len;
        if (!next_token(&l, &tok, &len))
            continue;
        if (!is_alpha(tok[0]))
            return fail_line(r, MW_EFORMAT, "not an OBJ statement", tok, len);
        for (size_t i = 1; i < len; i++)
            if (!is_alpha(tok[i]) && !is_digit(tok[i]))
                return fail_line(r, MW_EFORMAT, "not an OBJ statement", tok, len);
        if (token_is(tok, len, "v")) {
            (*nv)++;
        } else if (token_is(tok, len, "f")) {
            uint64_t corners = 0;
            const char *c;
            size_t clen;
            while (next_token(&l, &c, &clen))
                corners++;
            if (corners < 3)
                return mw_io_fail(r->err, MW_EFORMAT,
                                  "%s: line %lu: a face needs 3 or more corners, not %llu",
                                  r->name, r->line_no, (unsigned long long)corners);
            *nt += corners - 2;
        }
    }
    return MW_OK;
}

/* Pass 2: the numbers and indices. */
static int obj_fill(obj_reader *r, mw_anim *a)
{
    obj_line l;
    uint64_t nv = 0, nt = 0;
    while (next_line(r, &l)) {
        const char *tok;
        size_t len;
        if (!next_token(&l, &tok, &len))
            continue;
        if (token_is(tok, len, "v")) {
            float *xyz = a->positions + nv * 3;
            int k = 0;
            while (next_token(&l, &tok, &len)) {
                float x = 0;
                int e = parse_float(r, tok, len, &x);
                if (e < 0)
                    return e;
                if (k < 3)
                    xyz[k] = x; /* a w or vertex colours may follow: checked, dropped */
                k++;
            }
            if (k < 3)
                return mw_io_fail(r->err, MW_EFORMAT,
                                  "%s: line %lu: a vertex needs 3 coordinates, not %d", r->name,
                                  r->line_no, k);
            nv++;
        } else if (token_is(tok, len, "f")) {
            uint32_t first = 0, prev = 0;
            int k = 0;
            while (next_token(&l, &tok, &len)) {
                uint32_t idx = 0;
                int e = parse_corner(r, tok, len, nv, a->num_vertices, &idx);
                if (e < 0)
                    return e;
                if (k == 0) {
                    first = idx;
                } else if (k >= 2) {
                    uint32_t *t = a->triangles + nt * 3;
                    t[0] = first;
                    t[1] = prev;
                    t[2] = idx;
                    nt++;
                }
                prev = idx;
                k++;
            }
        }
    }
    return MW_OK;
}

int mw_obj_read_memory(mw_anim *a, const char *text, size_t size,
                       const mw_io_limits *limits, const char *name, mw_io_error *err)
{
    if (err)
        err->message[0] = 0;
    name = mw_io_name(name);
    if (!a || (!text && size))
        return mw_io_fail(err, MW_EINVAL, "%s: no animation or text", name);
    memset(a, 0, sizeof *a);
    mw_io_limits l;
    mw_io_limits_resolve(limits, &l);
    obj_reader r = {0};
    r.text = text ? text : "";
    r.end = r.text + size;
    if (size >= 3 && memcmp(r.text, "\xef\xbb\xbf", 3) == 0)
        r.text += 3; /* a UTF-8 byte order mark, as some Windows tools write */
    r.name = name;
    r.err = err;
    const char *dp = localeconv()->decimal_point;
    r.point = dp && dp[0] && dp[0] != '.' && !dp[1] ? dp[0] : 0;
    reader_reset(&r);
    uint64_t nv, nt;
    int e = obj_count(&r, &nv, &nt);
    if (e < 0)
        return e;
    if (nv == 0)
        return mw_io_fail(err, MW_EFORMAT, "%s: no vertices", name);
    e = mw_io_check_counts(&l, nv, 1, nt, name, err);
    if (e < 0)
        return e;
    e = mw_anim_alloc(a, (uint32_t)nv, 1, (uint32_t)nt);
    if (e < 0)
        return mw_io_fail(err, e, "%s: out of memory", name);
    reader_reset(&r);
    e = obj_fill(&r, a);
    if (e < 0)
        mw_anim_free(a);
    return e;
}

/* %.9g, which gives every float back exactly, always with a '.'. */
static void format_float(char *buf, size_t cap, float v, const char *locale_point)
{
    snprintf(buf, cap, "%.9g", (double)v);
    if (locale_point) {
        size_t pl = strlen(locale_point);
        char *p = strstr(buf, locale_point);
        if (p) {
            *p = '.';
            memmove(p + 1, p + pl, strlen(p + pl) + 1);
        }
    }
}

int mw_obj_write_file(const mw_anim *a, uint32_t frame, const char *path, mw_io_error *err)
{
    if (!a || !a->positions || frame >= a->num_frames)
        return mw_io_fail(err, MW_EINVAL, "%s: no frame %lu to write", path,
                          (unsigned long)frame);
    const char *dp = localeconv()->decimal_point;
    const char *locale_point = dp && dp[0] && strcmp(dp, ".") != 0 ? dp : NULL;
    FILE *f;
    int r = mw_io_open_write(&f, path, err);
    if (r < 0)
        return r;
    const float *xyz = a->positions + (size_t)frame * a->num_vertices * 3;
    char line[160];
    int n = snprintf(line, sizeof line, "# meshwave: %lu vertices, %lu triangles\n",
                     (unsigned long)a->num_vertices, (unsigned long)a->num_triangles);
    r = mw_io_write(f, line, (size_t)n, path, err);
    for (uint32_t v = 0; v < a->num_vertices && r == MW_OK; v++) {
        char c[3][40];
        for (int k = 0; k < 3; k++)
            format_float(c[k], sizeof c[k], xyz[(size_t)v * 3 + k], locale_point);
        n = snprintf(line, sizeof line, "v %s %s %s\n", c[0], c[1], c[2]);
        r = mw_io_write(f, line, (size_t)n, path, err);
    }
    for (uint32_t t = 0; t < a->num_triangles && r == MW_OK; t++) {
        const uint32_t *tri = a->triangles + (size_t)t * 3;
        n = snprintf(line, sizeof line, "f %lu %lu %lu\n", (unsigned long)tri[0] + 1,
                     (unsigned long)tri[1] + 1, (unsigned long)tri[2] + 1);
        r = mw_io_write(f, line, (size_t)n, path, err);
    }
    if (r < 0) {
        fclose(f);
        return r;
    }
    return mw_io_close_written(f, path, err);
}
