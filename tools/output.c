/*
 * Outputs that never destroy a user's file: every file a command writes goes
 * to a temporary in the target's directory and is renamed over the target
 * only once the whole command has succeeded (as rsync and compilers do), so
 * that a failure at any point leaves every old target as it was.
 */
#define _DEFAULT_SOURCE /* mkstemps */
#define _FILE_OFFSET_BITS 64

#include <errno.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

#include "cli.h"

/* "DIR/.meshwave-XXXXXX.EXT" beside path: the same directory, so that the
 * rename cannot cross file systems, and the same extension, so that a
 * writer that picks the format from the name picks the target's. */
static char *temp_template(const char *path, size_t *suffix_len)
{
    const char *slash = strrchr(path, '/');
    size_t dir = slash ? (size_t)(slash - path) + 1 : 0;
    const char *dot = strrchr(path + dir, '.');
    const char *ext = dot && dot != path + dir ? dot : "";
    static const char stem[] = ".meshwave-XXXXXX";
    char *t = malloc(dir + sizeof stem + strlen(ext));
    if (!t)
        return NULL;
    memcpy(t, path, dir);
    memcpy(t + dir, stem, sizeof stem - 1);
    strcpy(t + dir + sizeof stem - 1, ext);
    *suffix_len = strlen(ext);
    return t;
}

int cli_outputs_add(cli_outputs *o, const char *path, const char **tmp, FILE **f)
{
    if (o->count == o->cap) {
        size_t cap = o->cap ? o->cap * 2 : 4;
        cli_output_file *n = realloc(o->files, cap * sizeof *n);
        if (!n) {
            cli_error("%s: %s", path, mw_strerror(MW_ENOMEM));
            return CLI_FAIL;
        }
        o->files = n;
        o->cap = cap;
    }
    size_t suffix = 0;
    char *t = temp_template(path, &suffix);
    char *target = strdup(path);
    if (!t || !target) {
        free(t);
        free(target);
        cli_error("%s: %s", path, mw_strerror(MW_ENOMEM));
        return CLI_FAIL;
    }
    int fd = mkstemps(t, (int)suffix);
    if (fd < 0) {
        cli_error("%s: cannot create a file beside it: %s", path, strerror(errno));
        free(t);
        free(target);
        return CLI_FAIL;
    }
    /* mkstemp makes 0600; the output gets what a new file would. */
    mode_t mask = umask(0);
    umask(mask);
    FILE *fp = NULL;
    if (fchmod(fd, 0666 & ~mask) != 0 || (f && !(fp = fdopen(fd, "w+b")))) {
        cli_error("%s: %s", path, strerror(errno));
        close(fd);
        unlink(t);
        free(t);
        free(target);
        return CLI_FAIL;
    }
    if (!f)
        close(fd); /* the caller's writer opens it by name */
    o->files[o->count].path = target;
    o->files[o->count].tmp = t;
    o->count++;
    if (tmp)
        *tmp = t;
    if (f)
        *f = fp;
    return CLI_OK;
}

int cli_outputs_finish(cli_outputs *o, int ok)
{
    int r = ok ? CLI_OK : CLI_FAIL;
    for (size_t i = 0; i < o->count; i++) {
        cli_output_file *x = &o->files[i];
        if (r == CLI_OK && rename(x->tmp, x->path) != 0) {
            cli_error("%s: %s", x->path, strerror(errno));
            r = CLI_FAIL;
        }
        if (r != CLI_OK)
            unlink(x->tmp);
        free(x->tmp);
        free(x->path);
    }
    free(o->files);
    memset(o, 0, sizeof *o);
    return r;
}

int cli_same_file(const char *a, const char *b)
{
    struct stat sa, sb;
    return stat(a, &sa) == 0 && stat(b, &sb) == 0 && sa.st_dev == sb.st_dev &&
           sa.st_ino == sb.st_ino;
}

/* The file a path names: the first file of an OBJ pattern. */
static const char *first_file(const char *path, mw_file_kind kind, char *buf, size_t size)
{
    if (kind != MW_FILE_OBJ_SEQUENCE)
        return path;
    return cli_pattern_format(buf, size, path, CLI_SEQUENCE_FIRST) == 0 ? buf : path;
}

int cli_check_not_input(const char *cmd, const char *input, mw_file_kind in_kind,
                        const char *output, mw_file_kind out_kind)
{
    if (strcmp(input, "-") == 0 || strcmp(output, "-") == 0)
        return CLI_OK;
    char a[4096], b[4096];
    const char *in = first_file(input, in_kind, a, sizeof a);
    const char *out = first_file(output, out_kind, b, sizeof b);
    /* By device and inode: ./a.pc2, a hard link or a symbolic link to the
     * input are the input too. */
    if (strcmp(in, out) == 0 || cli_same_file(in, out))
        return cli_usage_error(cmd, "the output '%s' is the input '%s'; write to another file",
                               output, input);
    return CLI_OK;
}
