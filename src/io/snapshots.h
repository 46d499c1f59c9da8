/* snapshots.h - height snapshots of a run as numbers: one .npy stack.
 *
 * `snapshots = N` writes N lattices, evenly spaced in time from t = 0 to the
 * end (log-spaced with `snapshot_log`), into snapshots.npy, a float64 array of
 * shape (K, H, W) that numpy.load(..., mmap_mode="r") maps, and their t into
 * snapshots.csv.  Each snapshot is appended as the run reaches it, then the
 * header is rewritten in place with K = the snapshots written so far (the
 * header has a fixed 128-byte length, whatever K), so at every moment the file
 * is a valid .npy of the snapshots taken: a run that stops early leaves
 * snapshots.npy.part holding exactly those.  A crash in the middle of an
 * append leaves at most one partial snapshot after the K the header counts,
 * which numpy ignores.  The merge capture stores each burst the same way,
 * beside its PNGs (merges/merge_NNN/frames.npy and frames.csv).
 */
#ifndef RIPPLES_SNAPSHOTS_H
#define RIPPLES_SNAPSHOTS_H

#include <stddef.h>
#include <stdint.h>

#include "fsutil.h"
#include "params.h"

/* A .npy stack (K, H, W) of float64 lattices written one at a time, its
 * header rewritten after each so that the file is always valid (above). */
typedef struct {
    afile f;
    int H, W;
    int count;     /* lattices in the file */
} npy_stack;

/* Opens path (as path.part until committed) for a stack of H x W lattices.
 * Returns 0, or -1 with err. */
int npy_stack_open(npy_stack *st, const char *path, int H, int W, char *err, size_t errlen);

/* Appends the lattice h (H*W, row-major) and counts it in the header.
 * Returns 0, or -1 with err. */
int npy_stack_append(npy_stack *st, const double *h, char *err, size_t errlen);

/* Renames the finished stack to its path.  Returns 0, or -1 with err. */
int npy_stack_commit(npy_stack *st, char *err, size_t errlen);

/* Closes an unfinished stack (left as path.part, valid); no-op if closed. */
void npy_stack_close(npy_stack *st);

typedef struct {
    const ripples_params *p;
    npy_stack npy;
    afile csv;
    int next;      /* index of the next snapshot to take */
} snap_writer;

/* Time of item k of n items spaced over [0, iters]: one item is the end;
 * log-spaced (logspaced, n >= 3) puts item 0 at t = 0 and the others from
 * t1 = min(mcs, iters) to iters geometrically; else evenly from 0 to iters.
 * The frames and the snapshots are both placed by it. */
uint64_t spaced_time(uint64_t iters, uint64_t mcs, int n, int k, int logspaced);

/* Opens dir/snapshots.npy and dir/snapshots.csv (as .part until committed)
 * when p->snapshots > 0, skipping the snapshots due before t0 (a restarted
 * run).  Returns 0 (nothing opened when p->snapshots is 0), or -1 with err. */
int snap_open(snap_writer *w, const ripples_params *p, const char *dir, uint64_t t0, char *err,
              size_t errlen);

/* The time of the next snapshot, UINT64_MAX when none is left. */
uint64_t snap_next_time(const snap_writer *w);

/* Appends the snapshot h (W*H, row-major) taken at t, with every snapshot due
 * at or before t (a coarse stop may pass several), and updates the header.
 * Returns 0, or -1 with err. */
int snap_add(snap_writer *w, const double *h, uint64_t t, char *err, size_t errlen);

/* Commits both files.  Returns 0, or -1 with err. */
int snap_commit(snap_writer *w, char *err, size_t errlen);

/* Closes whatever is open; uncommitted files stay as .part (valid, shorter). */
void snap_free(snap_writer *w);

#endif
