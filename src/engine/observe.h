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

/* Largest |h_i - h_j| over all 4-neighbour bonds: after an SCA cascade it is
 * at most tan(theta_r) + tau. */
double max_bond_slope(const lattice *L);

#endif
