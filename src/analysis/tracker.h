/* tracker.h - defects followed from snapshot to snapshot: births, deaths
 * and life-times (analysis library; the defects of one snapshot: crests.h).
 * Conventions as in crests.h; definitions: docs/observables.md ("Crest lines,
 * defects, tracking, drift").
 */
#ifndef RIPPLES_TRACKER_H
#define RIPPLES_TRACKER_H

#include "crests.h"

/* One tracked defect.  t_birth: time of the first snapshot it was seen in;
 * t_death: time of the first snapshot it was missing from (NaN while alive);
 * life = t_death - t_birth.  born_seen = 0 for the defects of the first
 * snapshot (born before tracking began: their life is a lower bound).
 * (x0, y0), branch0: position and branch length when first seen; (x, y):
 * where last seen.  missed: snapshots in a row it has been missing from
 * (kept alive while missed <= grace; t_miss: the first of them). */
typedef struct {
    defect_kind kind;
    double t_birth, t_death;
    int x0, y0, branch0, x, y;
    int born_seen, alive;
    int missed;
    double t_miss;
    double t_seen;   /* time of the last snapshot it was seen in */
} defect_track;

/* Match window of the tracker, cells: a defect at (x, y) seen at time t may
 * become the defect at (x + dx, y + dy) of the next snapshot, at t' (minimum
 * image dx, dy), when -back <= dx - drift (t' - t) <= ahead and |dy| <= side
 * (t: when the track was last seen, earlier than the last snapshot for a
 * track in its grace); the pairs are ranked by (dx - drift (t' - t))^2 + dy^2.  drift is the
 * expected pattern speed in cells per time unit (pattern_shift / dt; the
 * caller may update t->opts.drift between snapshots).  Defaults: ahead 3,
 * back 3, side 3, drift 0 (docs/observables.md: the paper-default SCA
 * pattern drifts about 1.7 cells per 2.5e4 iterations, towards -x).
 * grace: a track missing from a snapshot stays matchable (from where it was
 * last seen) for this many further snapshots, so that a defect the noise
 * hides once is not counted as a death and a birth; if it never comes back
 * it dies at the first snapshot it was missing from.  Default 0. */
typedef struct {
    double ahead, back, side, drift;
    int grace;
} tracker_opts;

/* Tracker state; treat as read-only.  Manifest: tracks holds ntracks
 * entries (every defect ever seen, in order of first sight), active holds
 * nactive indices into tracks (those alive: seen in the last snapshot, or
 * missing for at most grace snapshots). */
typedef struct {
    int W, H;
    tracker_opts opts;
    int nsnap;
    double t_last;
    defect_track *tracks;
    int ntracks, cap_tracks;
    int *active;
    int nactive, cap_active;
} defect_tracker;

/* Summary of a tracker.  births: defects first seen after the first
 * snapshot; deaths: tracks that ended; complete: both seen (their lives are
 * exact up to the snapshot interval); mean_life, max_life: over complete
 * tracks (0 when none); alive: tracks alive at the last snapshot. */
typedef struct {
    int snapshots, tracks, births, deaths, complete, alive;
    double mean_life, max_life;
} tracker_stats;

/* The defaults above. */
tracker_opts tracker_opts_default(void);

/* Starts an empty tracker for a W x H lattice with match window o (NULL:
 * defaults).  Needs W, H >= 1, ahead, back, side >= 0 and drift finite.  Returns 0, or -1
 * (bad arguments; *t is then zeroed and safe to free). */
int tracker_init(defect_tracker *t, int W, int H, const tracker_opts *o);

/* Feeds the defects of the next snapshot, at time `time` (> the previous
 * one).  Each active track is matched to at most one defect of the same kind
 * within the window, globally closest pairs first; unmatched tracks die at
 * `time`, unmatched defects are born at `time`.  r->W, r->H must equal the
 * tracker's.  Returns 0, or -1 (bad arguments, time not increasing, no
 * memory: the tracker is then unchanged). */
int tracker_update(defect_tracker *t, const crests_result *r, double time);

/* Fills *s from the tracks so far.  Returns 0, -1 when t or s is NULL. */
int tracker_report(const defect_tracker *t, tracker_stats *s);

/* Histogram of the lives of complete tracks: counts[i] = number with life in
 * [i * bin, (i + 1) * bin), the last bin also counting longer ones.  Needs
 * bin > 0, nbins >= 1.  Returns the number of complete tracks, -1 on bad
 * arguments. */
int tracker_life_histogram(const defect_tracker *t, double bin, int *counts, int nbins);

/* Frees the tracker's arrays and zeroes *t (NULL is fine). */
void tracker_free(defect_tracker *t);

#endif
