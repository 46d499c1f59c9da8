/* crests.h - crest lines and their defects (kinks, antikinks) in one
 * snapshot (analysis library, part 2; tracking over time: tracker.h; the
 * pattern's drift: drift.h).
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
 *   bridge      a free end links to the nearest free start 1 to bridge + 1
 *               rows further on within join_gate (a line broken for a row
 *               or two), default 2; 0 switches it off
 *   min_branch  branches with a free end, isolated lines, and bubbles (a
 *               branch between two junctions that reconnect without it)
 *               shorter than this many rows are pruned as noise, default 5
 *   ysmooth     passes of the periodic [1 2 1] / 4 kernel along y before
 *               the crests of each row are found, default 2 */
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

/* The memory a measurement works in (a lattice-sized smoothing buffer, the
 * crest graph's arrays), kept from one crests_measure_scratch to the next:
 * a caller that measures many snapshots of one size works in pages it has
 * faulted in once, not in fresh ones each time.  One thread at a time;
 * crests_scratch_new (NULL when out of memory), crests_scratch_free (NULL
 * is a no-op). */
typedef struct crests_scratch crests_scratch;
crests_scratch *crests_scratch_new(void);
void crests_scratch_free(crests_scratch *s);

/* About the most bytes a scratch holds once it has measured W x H lattices:
 * the smoothing buffer (8 per cell) and a crest graph of up to a node every
 * eighth cell (8 per cell), for memory estimates. */
double crests_scratch_bytes(int W, int H);

/* crests_measure_opts working in s (NULL: in memory of its own, freed
 * before it returns, as crests_measure_opts): the same results. */
int crests_measure_scratch(const double *h, int W, int H, const crests_opts *o,
                           crests_scratch *s, crests_result *r);

/* crests_measure_opts with the defaults and the given prominence (< 0: half
 * the rms roughness). */
int crests_measure(const double *h, int W, int H, double prominence, crests_result *r);

/* crests_measure working in s (NULL: in memory of its own), as
 * crests_measure_scratch: the defaults, the given prominence, the same
 * results. */
int crests_measure_in(const double *h, int W, int H, double prominence, crests_scratch *s,
                      crests_result *r);

/* Frees r->defects and zeroes *r; r may be NULL, a zeroed result is fine. */
void crests_result_free(crests_result *r);

#endif
