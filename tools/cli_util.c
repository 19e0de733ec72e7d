/* Messages, option parsing, strict numbers, progress, paths and JSON output. */
#define _POSIX_C_SOURCE 200809L

#include <ctype.h>
#include <errno.h>
#include <math.h>
#include <stdarg.h>
#include <stdlib.h>
#include <string.h>
#include <strings.h>
#include <sys/stat.h>
#include <time.h>
#include <unistd.h>

#include "cli.h"

static void vmessage(const char *prefix, const char *fmt, va_list ap)
{
    fputs("meshwave: ", stderr);
    if (prefix)
        fputs(prefix, stderr);
    vfprintf(stderr, fmt, ap);
    fputc('\n', stderr);
}

void cli_error(const char *fmt, ...)
{
    va_list ap;
    va_start(ap, fmt);
    vmessage(NULL, fmt, ap);
    va_end(ap);
}

void cli_warn(const char *fmt, ...)
{
    va_list ap;
    va_start(ap, fmt);
    vmessage("warning: ", fmt, ap);
    va_end(ap);
}

int cli_usage_error(const char *cmd, const char *fmt, ...)
{
    va_list ap;
    fputs("meshwave: ", stderr);
    if (cmd)
        fprintf(stderr, "%s: ", cmd);
    va_start(ap, fmt);
    vfprintf(stderr, fmt, ap);
    va_end(ap);
    fprintf(stderr, " (see 'meshwave %s%s--help')\n", cmd ? cmd : "", cmd ? " " : "");
    return CLI_USAGE;
}

void cli_args_init(cli_args *a, int argc, char **argv, const cli_opt *opts, const char *cmd,
                   const char **words, int max_words)
{
    a->argc = argc;
    a->argv = argv;
    a->i = 0;
    a->opts = opts;
    a->cmd = cmd;
    a->positional_only = 0;
    a->words = words;
    a->max_words = max_words;
    a->nwords = 0;
    a->id = -1;
    a->arg = NULL;
    a->bad = 0;
}

enum { ARG_DONE = -1, ARG_POSITIONAL = -2, ARG_BAD = -3 };

/* The next option's index (*arg its value or NULL), ARG_POSITIONAL with
 * *arg the word, ARG_DONE, or ARG_BAD after printing a usage error. */
static int next_word(cli_args *a, const char **arg)
{
    *arg = NULL;
    if (a->i >= a->argc)
        return ARG_DONE;
    const char *w = a->argv[a->i++];
    if (a->positional_only || w[0] != '-' || w[1] == '\0') {
        *arg = w;
        return ARG_POSITIONAL;
    }
    if (strcmp(w, "--") == 0) {
        a->positional_only = 1;
        return next_word(a, arg);
    }
    int found = -1;
    const char *inline_value = NULL;
    if (w[1] == '-') {
        const char *name = w + 2;
        const char *eq = strchr(name, '=');
        size_t len = eq ? (size_t)(eq - name) : strlen(name);
        for (int k = 0; a->opts[k].name; k++) {
            if (a->opts[k].name[0] && strlen(a->opts[k].name) == len && strncmp(a->opts[k].name, name, len) == 0) {
                found = k;
                break;
            }
        }
        if (found >= 0 && eq)
            inline_value = eq + 1;
    } else if (w[2] == '\0') {
        for (int k = 0; a->opts[k].name; k++) {
            if (a->opts[k].short_name && a->opts[k].short_name == w[1]) {
                found = k;
                break;
            }
        }
    }
    if (found < 0) {
        cli_usage_error(a->cmd, "unknown option '%s'", w);
        return ARG_BAD;
    }
    if (!a->opts[found].has_arg) {
        if (inline_value) {
            cli_usage_error(a->cmd, "option '--%s' takes no value", a->opts[found].name);
            return ARG_BAD;
        }
        return found;
    }
    if (inline_value) {
        *arg = inline_value;
        return found;
    }
    if (a->i >= a->argc) {
        cli_usage_error(a->cmd, "option '%s' needs a value", w);
        return ARG_BAD;
    }
    *arg = a->argv[a->i++];
    return found;
}

int cli_next(cli_args *a)
{
    for (;;) {
        int id = next_word(a, &a->arg);
        if (id == ARG_POSITIONAL) {
            if (a->nwords == a->max_words) {
                cli_usage_error(a->cmd, "unexpected argument '%s'", a->arg);
                a->bad = 1;
                return 0;
            }
            a->words[a->nwords++] = a->arg;
            continue;
        }
        a->bad = id == ARG_BAD;
        a->id = id;
        return id >= 0;
    }
}

/* below: max itself is out of range. */
static int parse_double(const char *cmd, const char *flag, const char *s, double min,
                        double max, int below, double *out)
{
    char *end = NULL;
    if (!s || !*s || isspace((unsigned char)s[0]))
        return cli_usage_error(cmd, "%s: '%s' is not a number", flag, s ? s : "");
    errno = 0;
    double v = strtod(s, &end);
    if (*end != '\0' || errno == ERANGE || !isfinite(v))
        return cli_usage_error(cmd, "%s: '%s' is not a number", flag, s);
    if (v < min || v > max || (below && v == max))
        return cli_usage_error(cmd, "%s: %s is out of range [%g, %g%c", flag, s, min, max,
                               below ? ')' : ']');
    *out = v;
    return CLI_OK;
}

int cli_parse_double(const char *cmd, const char *flag, const char *s, double min,
                     double max, double *out)
{
    return parse_double(cmd, flag, s, min, max, 0, out);
}

int cli_parse_double_below(const char *cmd, const char *flag, const char *s, double min,
                           double limit, double *out)
{
    return parse_double(cmd, flag, s, min, limit, 1, out);
}

int cli_parse_u64(const char *cmd, const char *flag, const char *s, uint64_t min,
                  uint64_t max, uint64_t *out)
{
    char *end = NULL;
    if (!s || !isdigit((unsigned char)s[0]))
        return cli_usage_error(cmd, "%s: '%s' is not a whole number", flag, s ? s : "");
    errno = 0;
    unsigned long long v = strtoull(s, &end, 10);
    if (*end != '\0')
        return cli_usage_error(cmd, "%s: '%s' is not a whole number", flag, s);
    if (errno == ERANGE || v < min || v > max)
        return cli_usage_error(cmd, "%s: %s is out of range [%llu, %llu]", flag, s,
                               (unsigned long long)min, (unsigned long long)max);
    *out = (uint64_t)v;
    return CLI_OK;
}

int cli_parse_u32(const char *cmd, const char *flag, const char *s, uint32_t min,
                  uint32_t max, uint32_t *out)
{
    uint64_t v = 0; /* set on CLI_OK; the initialiser quiets -Wmaybe-uninitialized */
    int r = cli_parse_u64(cmd, flag, s, min, max, &v);
    if (r == CLI_OK)
        *out = (uint32_t)v;
    return r;
}

static uint64_t gcd_u64(uint64_t a, uint64_t b)
{
    while (b) {
        uint64_t t = a % b;
        a = b;
        b = t;
    }
    return a;
}

int cli_parse_fps(const char *cmd, const char *flag, const char *s, uint32_t *num,
                  uint32_t *den)
{
    const char *slash = strchr(s, '/');
    if (slash) {
        size_t n = (size_t)(slash - s);
        char head[32];
        if (n == 0 || n >= sizeof head)
            return cli_usage_error(cmd, "%s: '%s' is not a frame rate", flag, s);
        memcpy(head, s, n);
        head[n] = '\0';
        uint32_t a, b;
        if (cli_parse_u32(cmd, flag, head, 1, UINT32_MAX, &a) != CLI_OK ||
            cli_parse_u32(cmd, flag, slash + 1, 1, UINT32_MAX, &b) != CLI_OK)
            return CLI_USAGE;
        uint64_t g = gcd_u64(a, b);
        *num = (uint32_t)(a / g);
        *den = (uint32_t)(b / g);
        return CLI_OK;
    }
    double v;
    if (cli_parse_double(cmd, flag, s, MW_FPS_MIN, MW_FPS_MAX, &v) != CLI_OK)
        return CLI_USAGE;
    /* Decimal rates as thousandths: 29.97 = 2997/100. */
    uint64_t a = (uint64_t)llround(v * 1000.0), b = 1000;
    if (a == 0)
        return cli_usage_error(cmd, "%s: %s is too small", flag, s);
    uint64_t g = gcd_u64(a, b);
    *num = (uint32_t)(a / g);
    *den = (uint32_t)(b / g);
    return CLI_OK;
}

double cli_now(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec + (double)ts.tv_nsec * 1e-9;
}

void cli_progress_init(cli_progress *p, const char *what)
{
    p->on = isatty(STDERR_FILENO);
    p->shown = 0;
    p->last = 0.0;
    p->what = what;
}

void cli_progress_update(cli_progress *p, uint64_t n, uint64_t total)
{
    if (!p->on)
        return;
    double t = cli_now();
    if (p->shown && t - p->last < 0.1)
        return;
    p->last = t;
    p->shown = 1;
    if (total)
        fprintf(stderr, "\r%s: frame %llu/%llu", p->what, (unsigned long long)n,
                (unsigned long long)total);
    else
        fprintf(stderr, "\r%s: frame %llu", p->what, (unsigned long long)n);
    fflush(stderr);
}

void cli_progress_done(cli_progress *p)
{
    if (p->on && p->shown) {
        fputs("\r\033[K", stderr);
        fflush(stderr);
    }
    p->shown = 0;
}

char *cli_replace_ext(const char *path, const char *ext)
{
    const char *slash = strrchr(path, '/');
    const char *dot = strrchr(path, '.');
    size_t base = (dot && (!slash || dot > slash) && dot != path && dot[-1] != '/')
                      ? (size_t)(dot - path)
                      : strlen(path);
    char *out = malloc(base + strlen(ext) + 1);
    if (!out)
        return NULL;
    memcpy(out, path, base);
    strcpy(out + base, ext);
    return out;
}

int cli_file_exists(const char *path)
{
    struct stat st;
    return stat(path, &st) == 0 && S_ISREG(st.st_mode);
}

/* Walks a pattern; returns the number of conversions, or -1 for a bad one. */
static int pattern_scan(const char *p, char *out, size_t size, uint64_t index, int *overflow)
{
    int conversions = 0;
    size_t n = 0;
    *overflow = 0;
    for (; *p; p++) {
        if (*p != '%') {
            if (out) {
                if (n + 1 >= size) {
                    *overflow = 1;
                    return -1;
                }
                out[n++] = *p;
            }
            continue;
        }
        p++;
        if (*p == '%') {
            if (out) {
                if (n + 1 >= size) {
                    *overflow = 1;
                    return -1;
                }
                out[n++] = '%';
            }
            continue;
        }
        int zero = 0;
        unsigned width = 0;
        if (*p == '0') {
            zero = 1;
            p++;
        }
        while (isdigit((unsigned char)*p)) {
            width = width * 10 + (unsigned)(*p - '0');
            if (width > 32)
                return -1;
            p++;
        }
        if (*p != 'd' && *p != 'u' && *p != 'i')
            return -1;
        conversions++;
        if (out) {
            char num[64];
            int len = snprintf(num, sizeof num, zero ? "%0*llu" : "%*llu", (int)width,
                               (unsigned long long)index);
            if (len < 0 || n + (size_t)len + 1 > size) {
                *overflow = 1;
                return -1;
            }
            memcpy(out + n, num, (size_t)len);
            n += (size_t)len;
        }
    }
    if (out)
        out[n] = '\0';
    return conversions;
}

int cli_pattern_valid(const char *pattern)
{
    int overflow;
    return pattern_scan(pattern, NULL, 0, 0, &overflow) == 1;
}

int cli_pattern_format(char *out, size_t size, const char *pattern, uint64_t index)
{
    int overflow;
    return pattern_scan(pattern, out, size, index, &overflow) == 1 ? 0 : -1;
}

mw_file_kind cli_kind(const char *path, const char *hint)
{
    if (hint) {
        if (strcmp(hint, "pc2") == 0)
            return MW_FILE_PC2;
        if (strcmp(hint, "mdd") == 0)
            return MW_FILE_MDD;
        if (strcmp(hint, "obj") == 0)
            return MW_FILE_OBJ;
        if (strcmp(hint, "mwv") == 0)
            return MW_FILE_MWV;
        return MW_FILE_UNKNOWN;
    }
    if (strcmp(path, "-") == 0)
        return MW_FILE_MWV;
    mw_file_kind k = mw_file_kind_from_path(path);
    if (k != MW_FILE_UNKNOWN)
        return k;
    const char *dot = strrchr(path, '.');
    if (dot && (strcasecmp(dot, ".glb") == 0 || strcasecmp(dot, ".gltf") == 0))
        return CLI_FILE_GLTF;
    return import_claims(path) ? CLI_FILE_SCENE : MW_FILE_UNKNOWN;
}

int cli_kind_is_scene(mw_file_kind kind)
{
    return kind == CLI_FILE_SCENE || kind == CLI_FILE_GLTF;
}

const char *cli_kind_name(mw_file_kind kind)
{
    if (kind == CLI_FILE_SCENE)
        return "scene";
    if (kind == CLI_FILE_GLTF)
        return "gltf";
    switch (kind) {
    case MW_FILE_PC2: return "pc2";
    case MW_FILE_MDD: return "mdd";
    case MW_FILE_OBJ: return "obj";
    case MW_FILE_OBJ_SEQUENCE: return "obj sequence";
    case MW_FILE_MWV: return "mwv";
    default: return "unknown";
    }
}

const char *cli_display_name(const char *path, int output)
{
    if (strcmp(path, "-") == 0)
        return output ? "stdout" : "stdin";
    return path;
}

void cli_json_string(FILE *f, const char *s)
{
    fputc('"', f);
    for (const unsigned char *p = (const unsigned char *)s; *p; p++) {
        switch (*p) {
        case '"': fputs("\\\"", f); break;
        case '\\': fputs("\\\\", f); break;
        case '\n': fputs("\\n", f); break;
        case '\r': fputs("\\r", f); break;
        case '\t': fputs("\\t", f); break;
        default:
            if (*p < 0x20)
                fprintf(f, "\\u%04x", *p);
            else
                fputc(*p, f);
        }
    }
    fputc('"', f);
}

void cli_json_double(FILE *f, double v)
{
    if (isfinite(v))
        fprintf(f, "%.9g", v);
    else
        fputs("null", f);
}

int cli_parse_scene_fps(const char *cmd, const char *s, import_opts *o)
{
    uint32_t num, den;
    if (cli_parse_fps(cmd, "--fps", s, &num, &den) != CLI_OK)
        return CLI_USAGE;
    o->fps = (double)num / den;
    return CLI_OK;
}
