/* crests.h - crest lines, defects (kinks, antikinks), defect tracking over
 * time, and the drift of the ripple pattern (analysis library, part 2).
 *
 * Like analysis.h every function takes dense row-major W x H doubles, row y,
 * column x at h[y * W + x] (final.npy, lattice_export), wind along +x, and
 * the lattice is periodic in x AND y.  Nothing here keeps hidden state or
 * prints; h is never modified.  Definitions, exactly as implemented, and the
 * choice of every default: docs/observables.md ("Crest lines" onwards).
 *
 * Typical use from a run loop:
 *
 *     crests_result r;
 *     defect_tracker tr;
 *     tracker_init(&tr, W, H, NULL);
 *     for each snapshot (time t, lattice h):
 *         crests_measure(h, W, H, -1.0, &r);      // prominence: 0.5 rms
 *         tracker_update(&tr, &r, t);
 *         crests_result_free(&r);
 *     tracker_report(&tr, &stats);
 *     tracker_free(&tr);
 *     pattern_shift(h_then, h_now, W, H, &shift, NULL);  // speed = shift / dt
 */
#ifndef RIPPLES_CRESTS_H
#define RIPPLES_CRESTS_H

typedef enum { DEFECT_KINK = 0, DEFECT_ANTIKINK = 1 } defect_kind;

/* One defect of one snapshot.  (x, y): its crest cell.  branch: the length in
 * rows of the crest branch that ends there (antikink) or the shorter of the
 * branches that join there (kink). */
typedef struct {
    defect_kind kind;
    int x, y;
    int branch;
} crest_defect;

/* Knobs of crests_measure_opts (cells / rows; defaults: crests_opts_default).
 *   prominence  least crest prominence (analysis_crests_row); < 0: half the
 *               rms roughness of h
 *   gate        a crest links to crests of the next row with |dx| <= gate
 *               (nearest first), default 2
 *   join_gate   a free end still links to the nearest crest of the next row
 *               within this distance when the saddle between them is
 *               shallower than the prominence (a shallow Y whose branch
 *               fades out before it touches the trunk), default 6; <= gate
 *               switches it off
 *   bridge      1: a line broken for one row (end in row y, start in row
 *               y + 2 within `gate`) is bridged, default 1
 *   min_branch  branches with a free end, isolated lines, and bubbles (a
 *               branch between two junctions that reconnect without it)
 *               shorter than this many rows are pruned as noise, default 3 */
typedef struct {
    double prominence;
    int gate, join_gate, bridge, min_branch, ysmooth;
} crests_opts;

/* Measurements of one snapshot.  Manifest: defects holds ndefects entries
 * (kinks first, then antikinks, each sorted by y then x), owned by the
 * result: free with crests_result_free.
 *   ncrests        crest cells after pruning (over all rows)
 *   nlines         crest lines: connected crest components; a defect-free
 *                  closed component winding k times round y counts k lines
 *   mean_length    mean line length in rows (crest cells + bridged rows); a
 *                  closed crest has length H
 *   nbranches      branches: pieces of line between defects (or closed loops)
 *   mean_branch    their mean length in rows
 *   orientation    mean angle in degrees of the crests from the y axis
 *                  (0: crest perpendicular to the wind; > 0: x grows with y),
 *                  from a least-squares fit of x vs y along each branch of
 *                  >= 3 rows, weighted by its crest cells
 *   orientation_sd the weighted standard deviation of those angles
 *   nkinks, nantikinks, defect_density = (nkinks + nantikinks) / (W H) per cell
 *   prominence     the prominence used */
typedef struct {
    int W, H;
    double prominence;
    int ncrests, nlines, nbranches;
    double mean_length, mean_branch, orientation, orientation_sd;
    int nkinks, nantikinks;
    double defect_density;
    int ndefects;
    crest_defect *defects;
} crests_result;

/* The defaults listed above (prominence -1: half the rms roughness). */
crests_opts crests_opts_default(void);

/* Traces the crest lines of h with the options o (NULL: defaults) and fills
 * *r (any previous content is overwritten, not freed).  Needs W >= 3, H >= 3,
 * h and r non-NULL, gate >= 0, join_gate >= 0, min_branch >= 1.  Returns 0,
 * or -1 on bad arguments or no memory (r is then zeroed, nothing to free). */
int crests_measure_opts(const double *h, int W, int H, const crests_opts *o, crests_result *r);

/* crests_measure_opts with the defaults and the given prominence (< 0: half
 * the rms roughness). */
int crests_measure(const double *h, int W, int H, double prominence, crests_result *r);

/* Frees r->defects and zeroes *r; r may be NULL, a zeroed result is fine. */
void crests_result_free(crests_result *r);

/* ---- defect tracking (tracker.c) ---------------------------------------- */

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

/* ---- ripple speed (drift.c) ---------------------------------------------- */

/* Drift along x of h2 relative to h1 (> 0: downwind, h2(x) ~ h1(x - shift)).
 * The row-wise circular cross-correlations c(s) = sum_x a(x) b(x + s) of the
 * mean-removed rows are summed over rows (GSL real FFT), and the s of largest
 * sum with |s| <= max_shift (minimum image) is refined to sub-cell by a
 * parabola through it and its neighbours.  A ripple pattern of wavelength
 * lambda correlates almost as well with itself shifted by lambda, so a drift
 * of more than lambda / 2 between snapshots is ambiguous: pattern_shift
 * searches |s| <= lambda / 2 with lambda the dominant wavelength of the
 * summed cross-spectrum (W / k at its largest |C_k|, k >= 1); snapshots must
 * be close enough in time that the pattern drifts less than that.
 * pattern_shift_max takes the window itself (max_shift >= W / 2: the whole
 * row).  *quality (may be NULL) is the peak correlation normalised by the
 * rows' norms, in [-1, 1]: near 1 when h2 is a shifted h1.  Needs W >= 3,
 * H >= 1, max_shift >= 1.  Returns 0, or -1 (bad arguments, a flat input, no
 * memory; *shift is then 0).  Speed = shift / (t2 - t1). */
int pattern_shift(const double *h1, const double *h2, int W, int H, double *shift,
                  double *quality);
int pattern_shift_max(const double *h1, const double *h2, int W, int H, double max_shift,
                      double *shift, double *quality);

/* pattern_shift, and analysis_spectrum_x of h2 (analysis.h) into power
 * (W / 2 + 1 doubles) from the same row transforms, bit for bit, for a
 * caller that wants both (the sampler: the drift and the wavelength).
 * *power_ok: 1 when power is complete (also when the shift fails on a flat
 * input), 0 when it is not (bad arguments, no memory). */
int pattern_shift_spectrum(const double *h1, const double *h2, int W, int H, double *shift,
                           double *quality, double *power, int *power_ok);

#endif
