/* fsutil.c - atomic output files and small directory helpers (fsutil.h). */

/* nftw() is an XSI interface: _POSIX_C_SOURCE alone does not declare it. */
#ifndef _XOPEN_SOURCE
#define _XOPEN_SOURCE 700
#endif

#include "fsutil.h"

#include <errno.h>
#include <ftw.h>
#include <stdarg.h>
#include <stdio.h>
#include <fcntl.h>
#include <stdlib.h>
#include <string.h>
#include <sys/file.h>
#include <sys/stat.h>
#include <sys/types.h>
#include <time.h>
#include <unistd.h>

void fs_set_err(char *err, size_t errlen, const char *fmt, ...)
{
    if (!err || errlen == 0)
        return;
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(err, errlen, fmt, ap);
    va_end(ap);
}

/* The text for an errno captured at the failure (0 means the C library did
 * not say why, which fwrite is allowed to do). */
static const char *why(int e)
{
    return e ? strerror(e) : "I/O error";
}

/* Contract in fsutil.h.  On failure a->f is NULL and a->tmp empty, so a
 * following afile_abort() is a harmless no-op.  A path that does not fit
 * RIPPLES_PATH_MAX is refused rather than silently truncated, since a
 * truncated name would commit to the wrong file. */
int afile_open(afile *a, const char *path, char *err, size_t errlen)
{
    a->f = NULL;
    a->path[0] = a->tmp[0] = '\0';
    size_t len = strlen(path);
    if (len == 0 || len >= sizeof a->path) {
        fs_set_err(err, errlen, "cannot write %s: %s", path, strerror(ENAMETOOLONG));
        return -1;
    }
    /* the rename at the commit replaces whatever has the name: a device or a
     * pipe (--out /dev/null, run as root) would be replaced by a file */
    struct stat st;
    if (stat(path, &st) == 0 && !S_ISREG(st.st_mode)) {
        fs_set_err(err, errlen, "cannot write %s: it exists and is not a regular file (a folder, "
                   "device or pipe); name a file", path);
        return -1;
    }
    memcpy(a->path, path, len + 1);
    memcpy(a->tmp, path, len);
    memcpy(a->tmp + len, ".part", sizeof ".part"); /* fits: tmp has 8 spare bytes */

    errno = 0;
    a->f = fopen(a->tmp, "wb");
    if (!a->f) {
        fs_set_err(err, errlen, "cannot create %s: %s", a->tmp, why(errno));
        a->tmp[0] = '\0';
        return -1;
    }
    return 0;
}

/* Contract in fsutil.h.  The stream stays open on failure: the caller decides
 * between afile_abort() (usual) and carrying on; afile_commit() would refuse
 * anyway because ferror() is then set. */
int afile_write(afile *a, const void *buf, size_t n, char *err, size_t errlen)
{
    if (!a->f) {
        fs_set_err(err, errlen, "cannot write %s: file is not open", a->path);
        return -1;
    }
    errno = 0;
    if (n && fwrite(buf, 1, n, a->f) != n) {
        fs_set_err(err, errlen, "cannot write %s: %s", a->tmp, why(errno));
        return -1;
    }
    return 0;
}

/* Contract in fsutil.h.  Each step is checked separately because a full disk
 * usually surfaces only at fflush/fclose (stdio buffers the writes), and
 * ferror catches a failed write the caller ignored.  fclose is always called
 * so the descriptor is never leaked, even after an earlier failure. */
int afile_commit(afile *a, char *err, size_t errlen)
{
    if (!a->f) {
        fs_set_err(err, errlen, "cannot write %s: file is not open", a->path);
        return -1;
    }
    int rc = 0;
    errno = 0;
    if (fflush(a->f) != 0) {
        fs_set_err(err, errlen, "cannot write %s: %s", a->tmp, why(errno));
        rc = -1;
    } else if (ferror(a->f)) {
        fs_set_err(err, errlen, "cannot write %s: an earlier write failed", a->tmp);
        rc = -1;
    }
    errno = 0;
    if (fclose(a->f) != 0 && rc == 0) {
        fs_set_err(err, errlen, "cannot close %s: %s", a->tmp, why(errno));
        rc = -1;
    }
    a->f = NULL;
    errno = 0;
    if (rc == 0 && rename(a->tmp, a->path) != 0) {
        fs_set_err(err, errlen, "cannot rename %s to %s: %s", a->tmp, a->path, why(errno));
        rc = -1;
    }
    if (rc != 0)
        remove(a->tmp);
    a->tmp[0] = '\0'; /* committed or removed: nothing left for afile_abort */
    return rc;
}

int afile_flush(afile *a, char *err, size_t errlen)
{
    errno = 0;
    if (!a->f || fflush(a->f) != 0 || ferror(a->f)) {
        fs_set_err(err, errlen, "cannot write %s: %s", a->tmp, why(errno));
        return -1;
    }
    return 0;
}

/* Contract in fsutil.h.  Idempotent, and safe after a failed afile_open or
 * after afile_commit, so error paths can call it unconditionally. */
void afile_abort(afile *a)
{
    if (a->f)
        fclose(a->f);
    a->f = NULL;
    if (a->tmp[0])
        remove(a->tmp);
    a->tmp[0] = '\0';
}

/* Contract in fsutil.h.  An already existing directory counts as success so
 * callers can "make sure it exists" without a racy fs_exists() first; an
 * existing non-directory is an error. */
int fs_mkdir(const char *path, char *err, size_t errlen)
{
    errno = 0;
    if (mkdir(path, 0777) == 0)
        return 0;
    int e = errno;
    struct stat st;
    if (e == EEXIST && stat(path, &st) == 0 && S_ISDIR(st.st_mode))
        return 0;
    fs_set_err(err, errlen, "cannot create directory %s: %s", path, why(e));
    return -1;
}

/* Contract in fsutil.h.  lstat, so a dangling symlink also "exists". */
int fs_exists(const char *path)
{
    struct stat st;
    return lstat(path, &st) == 0;
}

/* nftw callback: with FTW_DEPTH children come before their directory, so
 * remove() (unlink or rmdir) always meets an already emptied directory. */
static int remove_entry(const char *fpath, const struct stat *sb, int flag, struct FTW *ftw)
{
    (void)sb;
    (void)flag;
    (void)ftw;
    return remove(fpath) != 0 ? -1 : 0;
}

/* Contract in fsutil.h.  FTW_PHYS: symlinks are removed, never followed, so a
 * link inside a run directory cannot delete files elsewhere.  Returns -1 with
 * errno set (ENOENT if path does not exist) and stops at the first failure. */
int fs_remove_tree(const char *path)
{
    return nftw(path, remove_entry, 16, FTW_DEPTH | FTW_PHYS) == 0 ? 0 : -1;
}

int fs_mkdir_parents(const char *path, char *err, size_t errlen)
{
    char buf[RIPPLES_PATH_MAX + 16];
    if (strlen(path) >= sizeof buf) {
        snprintf(err, errlen, "path too long: %.64s...", path);
        return -1;
    }
    strcpy(buf, path);
    for (char *s = buf + 1; *s; s++) {
        if (*s != '/')
            continue;
        *s = '\0';
        if (!fs_exists(buf) && fs_mkdir(buf, err, errlen) != 0)
            return -1;
        *s = '/';
    }
    return 0;
}

/* The pid written in an open lock file, or 0 when it has none yet (its taker
 * is between its flock and its write: looked at again for up to 50 ms). */
static long lock_holder(int fd)
{
    for (int tries = 0; tries < 10; tries++) {
        char buf[32];
        const ssize_t n = pread(fd, buf, sizeof buf - 1, 0);
        if (n > 0) {
            buf[n] = '\0';
            const long pid = strtol(buf, NULL, 10);
            if (pid > 0)
                return pid;
        }
        struct timespec nap = {0, 5000000};
        nanosleep(&nap, NULL);
    }
    return 0;
}

/* Looks a taker may give a refused lock (fs_lock_take), a millisecond
 * apart: far longer than a release's exclusive moment, far shorter than a
 * run that holds the folder. */
#define FS_LOCK_BUSY_TRIES 50

int fs_lock_take(fs_lock *l, const char *target, int shared, char *err, size_t errlen)
{
    l->fd = -1;
    l->shared = shared;
    size_t len = strlen(target);
    while (len > 1 && target[len - 1] == '/')
        len--;
    if (len + 6 > sizeof l->path) {
        fs_set_err(err, errlen, "path too long: %.64s...", target);
        return -1;
    }
    snprintf(l->path, sizeof l->path, "%.*s.lock", (int)len, target);
    char parent[sizeof l->path];
    snprintf(parent, sizeof parent, "%s", l->path);
    char *slash = strrchr(parent, '/');
    if (slash && slash != parent) {
        *slash = '\0';
        if (shared && !fs_exists(parent))
            return 0; /* a reader of a folder that cannot exist: nothing to guard, nothing made */
    }
    if (fs_mkdir_parents(l->path, err, errlen) != 0)
        return -1;
    /* a holder that releases unlinks the file while it still holds it: a
     * taker that opened the old file then finds another inode under the
     * name, or none, and tries again on the new one.  A sole shared holder
     * that releases takes the lock exclusive for that moment
     * (fs_lock_release), so a taker refused then, another shared one
     * included, looks again a few times, a millisecond apart, before it
     * calls the folder in use. */
    int busy = 0;
    for (int tries = 0; tries < 100; tries++) {
        const int fd = open(l->path, O_RDWR | O_CREAT | O_CLOEXEC, 0666);
        if (fd < 0) {
            fs_set_err(err, errlen, "cannot create the lock file %s: %s", l->path, strerror(errno));
            return -1;
        }
        if (flock(fd, (shared ? LOCK_SH : LOCK_EX) | LOCK_NB) != 0) {
            const int e = errno;
            if (e == EWOULDBLOCK && busy < FS_LOCK_BUSY_TRIES) {
                busy++;
                close(fd);
                const struct timespec ms = {0, 1000000};
                nanosleep(&ms, NULL);
                continue;
            }
            const long pid = e == EWOULDBLOCK ? lock_holder(fd) : 0;
            close(fd);
            if (e != EWOULDBLOCK)
                fs_set_err(err, errlen, "cannot lock %s: %s", l->path, strerror(e));
            else if (pid > 0)
                fs_set_err(err, errlen, "%.*s is in use by another ripples process (pid %ld, lock "
                           "file %s): one writer per folder; wait for it to end, or stop it",
                           (int)len, target, pid, l->path);
            else
                fs_set_err(err, errlen, "%.*s is in use by another ripples process (lock file "
                           "%s): one writer per folder; wait for it to end, or stop it",
                           (int)len, target, l->path);
            return -1;
        }
        struct stat a, b;
        if (fstat(fd, &a) != 0 || stat(l->path, &b) != 0 || a.st_ino != b.st_ino ||
            a.st_dev != b.st_dev) {
            close(fd); /* the file we locked was released and removed meanwhile */
            continue;
        }
        char pid[32];
        const int n = snprintf(pid, sizeof pid, "%ld\n", (long)getpid());
        if (ftruncate(fd, 0) != 0 || pwrite(fd, pid, (size_t)n, 0) != n) {
            fs_set_err(err, errlen, "cannot write the lock file %s: %s", l->path, strerror(errno));
            close(fd);
            return -1;
        }
        l->fd = fd;
        return 0;
    }
    fs_set_err(err, errlen, "cannot lock %s: it keeps being replaced", l->path);
    return -1;
}

void fs_lock_release(fs_lock *l)
{
    if (l->fd < 0)
        return;
    /* the file is removed only by a sole holder, while it holds the lock */
    if (!l->shared || flock(l->fd, LOCK_EX | LOCK_NB) == 0)
        unlink(l->path);
    close(l->fd);
    l->fd = -1;
}
