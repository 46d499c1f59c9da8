/* fsutil.h - files that are either complete or absent.
 *
 * An afile writes to "<path>.part" and renames it to <path> only when every
 * write, the flush and the close succeeded, so an interrupted or failed run
 * never leaves a half-written file under the final name.  Every error (a full
 * disk included) is reported with the path and strerror text.
 */
#ifndef RIPPLES_FSUTIL_H
#define RIPPLES_FSUTIL_H

#include <stddef.h>
#include <stdio.h>

#include "params.h"

typedef struct {
    FILE *f;
    char path[RIPPLES_PATH_MAX];
    char tmp[RIPPLES_PATH_MAX + 8];
} afile;

/* printf into err if the caller gave a buffer; err may be NULL or errlen 0
 * for callers that only want the return code. */
#ifdef __GNUC__
__attribute__((format(printf, 3, 4)))
#endif
void fs_set_err(char *err, size_t errlen, const char *fmt, ...);

/* Opens <path>.part for writing.  Returns 0, or -1 with a message in err. */
int afile_open(afile *a, const char *path, char *err, size_t errlen);

/* Writes n bytes; returns 0, or -1 with a message in err. */
int afile_write(afile *a, const void *buf, size_t n, char *err, size_t errlen);

/* Flushes what was written so far and checks the stream for an earlier
 * write error, so that a full disk is reported at once, not at the commit.
 * Returns 0, or -1 with a message in err (the file stays open). */
int afile_flush(afile *a, char *err, size_t errlen);

/* Flushes, closes and renames to the final path.  On any failure removes the
 * .part file and returns -1 with a message in err; returns 0 on success. */
int afile_commit(afile *a, char *err, size_t errlen);

/* Closes and removes the .part file (after an error elsewhere). */
void afile_abort(afile *a);

/* Creates directory `path` (one level).  Returns 0, or -1 with a message. */
int fs_mkdir(const char *path, char *err, size_t errlen);

/* Creates every missing parent directory of `path` (not `path` itself).
 * Returns 0, or -1 with a message in err. */
int fs_mkdir_parents(const char *path, char *err, size_t errlen);

/* 1 if path exists (any type), else 0. */
int fs_exists(const char *path);

/* Removes a directory tree (files and subdirectories).  Returns 0 or -1. */
int fs_remove_tree(const char *path);

#endif
