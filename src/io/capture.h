/* capture.h - merge capture: watch the ripple count of row bands and keep a
 * ring of recent snapshots, so that a burst of frames around a merge can be
 * written without storing the whole run (docs/frames.md, "Merge capture").
 *
 * A merge is seen as a drop of a band's ripple count between two checks.  The
 * count of a band is the median over its rows of the crests per row
 * (analysis_crests_row with the caller's prominence): the median ignores a
 * row or two where noise splits or hides a crest, so a drop means a crest has
 * gone from most of the band's rows.
 */
#ifndef RIPPLES_CAPTURE_H
#define RIPPLES_CAPTURE_H

#include <stddef.h>
#include <stdint.h>

#include "tracker.h"

typedef struct {
    int W, H, rows, nbands;
    int *count;  /* [nbands] counts at the last check; -1 before the first */
    int *rowc;   /* [rows + 1] per-row counts of one band (scratch) */
} merge_detector;

/* A detector for W x H lattices (W >= 3) in bands of `rows` rows (1..H; the
 * last band takes the remainder, so nbands = H / rows).  Returns 0 or -1
 * (bad sizes, no memory). */
int merge_detector_init(merge_detector *d, int W, int H, int rows);

/* Counts the ripples of every band of h (W*H, row-major) with crests of at
 * least `prominence`.  Returns the band with the largest drop since the last
 * call (the lowest index on ties), with *before and *after its two counts, or
 * -1 when no band's count dropped (always on the first call) or on no memory.
 * Band b spans rows [b*rows, b*rows + rows) (the last one up to H). */
int merge_detector_update(merge_detector *d, const double *h, double prominence, int *before,
                          int *after);

void merge_detector_free(merge_detector *d);

/* The defect trigger of merge capture: a tracker (tracker.h) fed at every
 * check, which reports defects that disappear after living at least
 * `min_life` time units, so that the noise's flickering defects (most live
 * one check: docs/observables.md) do not trigger bursts.  Manifest: was
 * holds cap bytes, the alive flags of the tracks before an update. */
typedef struct {
    defect_tracker tr;
    double min_life;
    unsigned char *was;
    int cap;
    crests_scratch *cs; /* the crest lines' memory, kept from check to check */
} defect_watch;

/* Returns 0 or -1 (bad sizes or grace, no memory). */
int defect_watch_init(defect_watch *w, int W, int H, int grace, double min_life);

/* Measures the defects of h (crests_measure with `prominence`, < 0: its
 * default) at time t (increasing), moving the match window by `drift` cells
 * per time unit, and returns how many tracks died at this update having
 * lived >= min_life; for the first of them (*kind, *y) are its kind and the
 * row where it was last seen.  Returns -1 on no memory. */
int defect_watch_update(defect_watch *w, const double *h, double prominence, double t,
                        double drift, int *kind, int *y);

void defect_watch_free(defect_watch *w);

/* A ring of the last `cap` snapshots of `sites` heights each, with times. */
typedef struct {
    int cap, n, head;   /* head: slot of the oldest */
    size_t sites;
    double *data;
    uint64_t *t;
} snap_ring;

/* Returns 0 or -1 (no memory).  cap may be 0 (the ring then holds nothing). */
int snap_ring_init(snap_ring *r, int cap, size_t sites);

/* Copies h in as the newest snapshot, dropping the oldest if full. */
void snap_ring_push(snap_ring *r, const double *h, uint64_t t);

/* Snapshot k, 0 = oldest .. r->n - 1 = newest; *t gets its time. */
const double *snap_ring_get(const snap_ring *r, int k, uint64_t *t);

/* Empties the ring (after its snapshots went into a burst). */
void snap_ring_clear(snap_ring *r);

void snap_ring_free(snap_ring *r);

#endif
