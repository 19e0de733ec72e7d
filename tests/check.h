/*
 * The tests' one helper: CHECK records a failure with its location and goes
 * on, so that one run shows every broken property; check_done() turns the
 * count into the exit code meson reads (77 means skipped).
 */
#ifndef MW_TEST_CHECK_H
#define MW_TEST_CHECK_H

#include <stdio.h>
#include <stdlib.h>

static int check_failures;
static int check_count;

#define CHECK(cond)                                                                    \
    do {                                                                               \
        check_count++;                                                                 \
        if (!(cond)) {                                                                 \
            check_failures++;                                                          \
            fprintf(stderr, "%s:%d: check failed: %s\n", __FILE__, __LINE__, #cond); \
        }                                                                              \
    } while (0)

#define CHECKF(cond, ...)                                                              \
    do {                                                                               \
        check_count++;                                                                 \
        if (!(cond)) {                                                                 \
            check_failures++;                                                          \
            fprintf(stderr, "%s:%d: check failed: %s: ", __FILE__, __LINE__, #cond);  \
            fprintf(stderr, __VA_ARGS__);                                              \
            fputc('\n', stderr);                                                       \
        }                                                                              \
    } while (0)

static inline int check_done(void)
{
    printf("%d checks, %d failed\n", check_count, check_failures);
    return check_failures ? 1 : 0;
}

/* The real test meshes' directory: MESHWAVE_DATA (meson sets it to
 * ../shared/data beside the source tree), or NULL when it is unset or empty,
 * and the caller then skips what needs the meshes. */
static inline const char *check_data_dir(void)
{
    const char *d = getenv("MESHWAVE_DATA");
    return d && *d ? d : NULL;
}

#endif
