/* fuzz_util.h - helpers shared by the libFuzzer targets of tests/fuzz/
 * (docs/testing.md, "Fuzzing"): scratch files for the parsers that read a
 * path, the property check that aborts (which libFuzzer reports as a crash,
 * with the input saved) and the comparison of two parameter sets. */
#ifndef RIPPLES_FUZZ_UTIL_H
#define RIPPLES_FUZZ_UTIL_H

#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "config.h"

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

/* The bytes of file path in a malloc'd buffer (free it), their count in *n;
 * aborts when it cannot read them. */
static inline unsigned char *fuzz_read_file(const char *path, size_t *n)
{
    FILE *f = fopen(path, "rb");
    FUZZ_ASSERT(f != NULL, "scratch file opens for reading");
    FUZZ_ASSERT(fseek(f, 0, SEEK_END) == 0, "scratch file seeks");
    const long len = ftell(f);
    FUZZ_ASSERT(len >= 0 && fseek(f, 0, SEEK_SET) == 0, "scratch file has a size");
    unsigned char *b = malloc((size_t)len + 1);
    FUZZ_ASSERT(b != NULL, "malloc");
    FUZZ_ASSERT(fread(b, 1, (size_t)len, f) == (size_t)len, "scratch file read");
    fclose(f);
    *n = (size_t)len;
    return b;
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

/* The bytes of key k's field in *p: a string's up to its NUL. */
static inline size_t field_size(const config_key *k, const ripples_params *p)
{
    switch (k->type) {
    case KT_U64:
        return sizeof(uint64_t);
    case KT_DOUBLE:
        return sizeof(double);
    case KT_STR:
        return strlen((const char *)p + k->offset) + 1;
    default:
        return sizeof(int);
    }
}

/* Asserts that *p and *q hold the same value of every key. */
static inline void same_params(const ripples_params *p, const ripples_params *q)
{
    int nk;
    const config_key *keys = config_keys(&nk);
    for (int i = 0; i < nk; i++) {
        const size_t n = field_size(&keys[i], p);
        FUZZ_ASSERT(memcmp((const char *)p + keys[i].offset, (const char *)q + keys[i].offset, n) == 0,
                    keys[i].name);
    }
}

#endif
