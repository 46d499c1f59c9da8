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

/* Opens <path>.part for writing.  Returns 0, or -1 with a message in err;
 * refuses a path that exists and is not a regular file (a device such as
 * /dev/null, a pipe, a folder), which the commit's rename would replace. */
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

/* One writer per folder: a lock (flock) on the file "<target>.lock" beside
 * the target (trailing slashes of target dropped), held from fs_lock_take to
 * fs_lock_release.  The lock file holds the pid of its taker.  `shared`
 * locks (several readers, or a sweep's --job-index runs) exclude only an
 * exclusive one.  The descriptor is close-on-exec, so child processes do not
 * keep it; the kernel drops the lock when the holder dies (kill -9
 * included), and the next taker reuses the stale file. */
typedef struct {
    int fd;                       /* -1: not held */
    int shared;
    char path[RIPPLES_PATH_MAX + 8];
} fs_lock;

/* Takes the lock of `target` without waiting; creates the missing parent
 * folders of the lock file (a shared lock whose parent folder is missing is
 * taken as held: there is nothing to guard).  Returns 0, or -1 with a message naming the
 * target and the holder's pid when another process holds it (or why the
 * lock file could not be made). */
int fs_lock_take(fs_lock *l, const char *target, int shared, char *err, size_t errlen);

/* Releases the lock and removes the lock file unless another holder of a
 * shared lock still has it.  Idempotent. */
void fs_lock_release(fs_lock *l);

#endif
