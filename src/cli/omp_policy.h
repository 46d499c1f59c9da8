/* omp_policy.h - the OpenMP wait policy the engine runs under by default.
 *
 * libgomp's threads spin at a barrier before they sleep; by default they
 * spin long (GOMP_SPINCOUNT 300000), which is right on idle cores and ruins
 * the coloured scheme's short phases when other processes hold the cores
 * (the spinning thread takes the core from the thread it waits for).
 * `OMP_WAIT_POLICY=passive` is the opposite trade.  The engine's default is
 * a bounded spin, OMP_SPIN_DEFAULT iterations of libgomp's spin loop: long
 * enough to cover a phase's imbalance on idle cores, short enough that a
 * waiting thread soon gives a busy core back (docs/performance.md has the
 * idle and busy rows that chose it).  A user's own OMP_WAIT_POLICY or
 * GOMP_SPINCOUNT always wins.
 */
#ifndef RIPPLES_OMP_POLICY_H
#define RIPPLES_OMP_POLICY_H

#include <stddef.h>

#define OMP_SPIN_DEFAULT "300"

/* Called first in main with main's argv: when neither OMP_WAIT_POLICY nor
 * GOMP_SPINCOUNT is set, sets GOMP_SPINCOUNT = OMP_SPIN_DEFAULT and
 * re-executes the program (/proc/self/exe, the same argv), because libgomp
 * reads its environment once, when it is loaded, before main runs; the new
 * process finds the variable set and goes on.  It does nothing in a build
 * without OpenMP, or under valgrind (an exec would leave the tool).  If the
 * exec fails the program goes on under the runtime's own default. */
void omp_policy_default(char **argv);

/* Writes the wait policy in force into buf as one phrase, e.g.
 * "GOMP_SPINCOUNT=300 (the engine's default)" or
 * "OMP_WAIT_POLICY=passive (set by the user)". */
void omp_policy_describe(char *buf, size_t n);

#endif
