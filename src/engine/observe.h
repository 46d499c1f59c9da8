/* observe.h - cheap whole-lattice observables sampled into series.csv.
 *
 * These scan the lattice row by row (contiguous, vectorisable loops) and are
 * called between scheme advances, never inside the timed update loop.
 */
#ifndef RIPPLES_OBSERVE_H
#define RIPPLES_OBSERVE_H

#include "lattice.h"

typedef struct {
    double hmax, hmin;   /* extreme heights */
    double relief;       /* hmax - hmin */
    double mean;         /* mass / (W*H) */
    double mass;         /* sum of heights, compensated summation */
    double rough;        /* rms deviation from the mean */
    int finite;          /* 0 if any height is NaN or infinite */
} observables;

/* Measures *o on lattice L. */
void observe(const lattice *L, observables *o);

/* observe with an OpenMP team of `threads` (1: the caller's thread alone):
 * thread t of T measures rows lat_team_rows(t, T) (lattice.h), and the
 * rows' sums, extremes and squared deviations are combined in row order,
 * as observe combines them, so *o is observe's, bit for bit, for any team.
 * Where the memory for the rows' figures cannot be had it is observe. */
void observe_team(const lattice *L, int threads, observables *o);

/* Largest |h_i - h_j| over all 4-neighbour bonds: after an SCA cascade it is
 * at most tan(theta_r) + tau. */
double max_bond_slope(const lattice *L);

#endif
