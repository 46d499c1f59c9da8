/* harness.h - a tiny assert harness: CHECK records a failure and goes on,
 * TEST_MAIN runs the registered tests and ends with "N passed, N failed". */
#ifndef RIPPLES_HARNESS_H
#define RIPPLES_HARNESS_H

#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

typedef struct {
    int checks_failed;
} test_ctx;

#define CHECK(ctx, cond)                                                          \
    do {                                                                          \
        if (!(cond)) {                                                            \
            fprintf(stderr, "  %s:%d: CHECK failed: %s\n", __FILE__, __LINE__, #cond); \
            (ctx)->checks_failed++;                                               \
        }                                                                         \
    } while (0)

/* |a - b| <= tol, printing both values on failure. */
#define CHECK_NEAR(ctx, a, b, tol)                                                \
    do {                                                                          \
        double a_ = (a), b_ = (b);                                                \
        if (!(fabs(a_ - b_) <= (tol))) {                                          \
            fprintf(stderr, "  %s:%d: CHECK_NEAR failed: %s = %.17g, %s = %.17g, tol %g\n", \
                    __FILE__, __LINE__, #a, a_, #b, b_, (double)(tol));           \
            (ctx)->checks_failed++;                                               \
        }                                                                         \
    } while (0)

typedef struct {
    const char *name;
    void (*fn)(test_ctx *);
} test_case;

/* A fixed, portable xorshift64 stream for test data: the next word of *s
 * (s must not start at 0), and a uniform double in [0, 1) from it. */
static inline uint64_t test_rand_next(uint64_t *s)
{
    *s ^= *s << 13, *s ^= *s >> 7, *s ^= *s << 17;
    return *s;
}

static inline double test_rand_unif(uint64_t *s)
{
    return (double)(test_rand_next(s) >> 11) * 0x1.0p-53;
}

/* The bytes of file `path` in a malloc'd buffer with a NUL after them
 * (so that a text file is a string), *n (may be NULL) their count; NULL
 * when the file cannot be opened or read, or memory runs out. */
static inline char *test_read_file(const char *path, size_t *n)
{
    FILE *f = fopen(path, "rb");
    if (!f)
        return NULL;
    char *buf = NULL;
    size_t len = 0, cap = 0, got;
    char chunk[4096];
    while ((got = fread(chunk, 1, sizeof chunk, f)) > 0) {
        if (len + got + 1 > cap) {
            cap = 2 * (len + got + 1);
            char *nb = realloc(buf, cap);
            if (!nb) {
                free(buf);
                fclose(f);
                return NULL;
            }
            buf = nb;
        }
        memcpy(buf + len, chunk, got);
        len += got;
    }
    const int failed = ferror(f);
    fclose(f);
    if (!buf && !failed)
        buf = calloc(1, 1); /* an empty file: an empty string */
    if (failed || !buf) {
        free(buf);
        return NULL;
    }
    buf[len] = 0;
    if (n)
        *n = len;
    return buf;
}

/* 1 when files a and b can both be read and hold the same bytes, else 0. */
static inline int test_same_file(const char *a, const char *b)
{
    size_t na = 0, nb = 0;
    char *x = test_read_file(a, &na), *y = test_read_file(b, &nb);
    const int same = x && y && na == nb && memcmp(x, y, na) == 0;
    free(x);
    free(y);
    return same;
}

/* Runs every case, prints one line per case and the summary; returns the exit code. */
static inline int test_run_all(const test_case *cases, int n, const char *filter)
{
    int passed = 0, failed = 0;
    for (int i = 0; i < n; i++) {
        if (filter && !strstr(cases[i].name, filter))
            continue;
        test_ctx ctx = {0};
        cases[i].fn(&ctx);
        if (ctx.checks_failed) {
            printf("FAIL %s\n", cases[i].name);
            failed++;
        } else {
            printf("ok   %s\n", cases[i].name);
            passed++;
        }
        fflush(stdout);
    }
    printf("%d passed, %d failed\n", passed, failed);
    return failed ? 1 : 0;
}

#endif
