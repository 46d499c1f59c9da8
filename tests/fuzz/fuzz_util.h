/* fuzz_util.h - helpers shared by the libFuzzer targets of tests/fuzz/
 * (docs/testing.md, "Fuzzing"): scratch files for the parsers that read a
 * path, and the property check that aborts (which libFuzzer reports as a
 * crash, with the input saved). */
#ifndef RIPPLES_FUZZ_UTIL_H
#define RIPPLES_FUZZ_UTIL_H

#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

/* Aborts with a message when a property fails. */
#define FUZZ_ASSERT(cond, what)                                                                  \
    do {                                                                                         \
        if (!(cond)) {                                                                           \
            fprintf(stderr, "fuzz property failed: %s (%s:%d)\n", what, __FILE__, __LINE__);      \
            abort();                                                                             \
        }                                                                                        \
    } while (0)

/* The path of this process's scratch file `name` (in $TMPDIR, else /tmp),
 * unique per process so that parallel fuzzers do not share it. */
static inline const char *fuzz_path(char *buf, size_t n, const char *name)
{
    const char *dir = getenv("TMPDIR");
    snprintf(buf, n, "%s/ripples-fuzz-%ld-%s", dir && *dir ? dir : "/tmp", (long)getpid(), name);
    return buf;
}

/* Writes n bytes to path (truncating it); aborts when it cannot. */
static inline void fuzz_write_file(const char *path, const void *data, size_t n)
{
    FILE *f = fopen(path, "wb");
    FUZZ_ASSERT(f != NULL, "scratch file opens");
    FUZZ_ASSERT(fwrite(data, 1, n, f) == n || n == 0, "scratch file written");
    FUZZ_ASSERT(fclose(f) == 0, "scratch file closed");
}

/* A NUL-terminated copy of the n bytes at data (free it). */
static inline char *fuzz_cstr(const uint8_t *data, size_t n)
{
    char *s = malloc(n + 1);
    FUZZ_ASSERT(s != NULL, "malloc");
    memcpy(s, data, n);
    s[n] = '\0';
    return s;
}

#endif
