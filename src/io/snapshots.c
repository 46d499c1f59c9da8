/* snapshots.c - the .npy stack of height snapshots (contracts in snapshots.h). */
#include "snapshots.h"

#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <string.h>

#include "npy.h"

__extension__ typedef unsigned __int128 u128;

uint64_t spaced_time(uint64_t iters, uint64_t mcs, int n, int k, int logspaced)
{
    if (n == 1)
        return iters;
    if (logspaced && n >= 3 && k > 0) {
        const double t1 = (double)mcs < (double)iters ? (double)mcs : (double)iters;
        const double t = t1 * pow((double)iters / t1, (double)(k - 1) / (n - 2));
        return k == n - 1 || t >= (double)iters ? iters : (uint64_t)t;
    }
    return (uint64_t)((u128)iters * (unsigned)k / (unsigned)(n - 1));
}

/* Time of snapshot k of the run (spaced_time over its iters). */
static uint64_t snap_time(const snap_writer *w, int k)
{
    const ripples_params *p = w->p;
    return spaced_time(p->iters, (uint64_t)p->W * (uint64_t)p->H, p->snapshots, k,
                       p->snapshot_log);
}

/* Writes the header for st->count lattices at the start of the file and
 * returns to its end. */
static int write_header(npy_stack *st, char *err, size_t errlen)
{
    unsigned char hdr[128];
    char shape[96];
    snprintf(shape, sizeof shape, "(%d, %d, %d)", st->count, st->H, st->W);
    const size_t n = npy_write_header(hdr, sizeof hdr, shape);
    if (n != sizeof hdr) { /* cannot happen: the dict is under 100 bytes */
        fs_set_err(err, errlen, "%s: header does not fit", st->f.tmp);
        return -1;
    }
    if (fseek(st->f.f, 0, SEEK_SET) != 0) {
        fs_set_err(err, errlen, "cannot write %s: %s", st->f.tmp, strerror(errno));
        return -1;
    }
    if (afile_write(&st->f, hdr, n, err, errlen) != 0)
        return -1;
    if (fseek(st->f.f, 0, SEEK_END) != 0) {
        fs_set_err(err, errlen, "cannot write %s: %s", st->f.tmp, strerror(errno));
        return -1;
    }
    return afile_flush(&st->f, err, errlen);
}

int npy_stack_open(npy_stack *st, const char *path, int H, int W, char *err, size_t errlen)
{
    memset(st, 0, sizeof *st);
    st->H = H;
    st->W = W;
    if (afile_open(&st->f, path, err, errlen) != 0)
        return -1;
    return write_header(st, err, errlen);
}

int npy_stack_append(npy_stack *st, const double *h, char *err, size_t errlen)
{
    if (afile_write(&st->f, h, (size_t)st->H * (size_t)st->W * sizeof(double), err, errlen) != 0)
        return -1;
    st->count++;
    return write_header(st, err, errlen);
}

int npy_stack_commit(npy_stack *st, char *err, size_t errlen)
{
    return afile_commit(&st->f, err, errlen);
}

void npy_stack_close(npy_stack *st)
{
    if (st->f.f)
        fclose(st->f.f);
    st->f.f = NULL;
}

int snap_open(snap_writer *w, const ripples_params *p, const char *dir, uint64_t t0, char *err,
              size_t errlen)
{
    memset(w, 0, sizeof *w);
    w->p = p;
    if (p->snapshots <= 0)
        return 0;
    char path[RIPPLES_PATH_MAX + 32];
    snprintf(path, sizeof path, "%s/snapshots.csv", dir);
    if (afile_open(&w->csv, path, err, errlen) != 0)
        return -1;
    fprintf(w->csv.f, "index,t\n");
    while (w->next < p->snapshots && snap_time(w, w->next) < t0)
        w->next++;
    snprintf(path, sizeof path, "%s/snapshots.npy", dir);
    return npy_stack_open(&w->npy, path, p->H, p->W, err, errlen);
}

uint64_t snap_next_time(const snap_writer *w)
{
    return w->p && w->next < w->p->snapshots ? snap_time(w, w->next) : UINT64_MAX;
}

int snap_add(snap_writer *w, const double *h, uint64_t t, char *err, size_t errlen)
{
    while (w->next < w->p->snapshots && snap_time(w, w->next) <= t) {
        fprintf(w->csv.f, "%d,%llu\n", w->npy.count, (unsigned long long)t);
        if (npy_stack_append(&w->npy, h, err, errlen) != 0 || afile_flush(&w->csv, err, errlen) != 0)
            return -1;
        w->next++;
    }
    return 0;
}

int snap_commit(snap_writer *w, char *err, size_t errlen)
{
    if (!w->csv.f)
        return 0;
    if (npy_stack_commit(&w->npy, err, errlen) != 0)
        return -1;
    return afile_commit(&w->csv, err, errlen);
}

void snap_free(snap_writer *w)
{
    npy_stack_close(&w->npy);
    if (w->csv.f)
        fclose(w->csv.f);
    w->csv.f = NULL;
}
