/* bench_common.h - what the parts of `ripples bench` share: the summary of
 * repeated timings (bench_common.c) and the busy rows' load (bench_load.c).
 * bench.c calls the parts (bench_frames, bench_accuracy_main, bench.h); the
 * parts call only what this header declares, never bench.c, so that the
 * harness's files call one another in one direction.
 */
#ifndef RIPPLES_BENCH_COMMON_H
#define RIPPLES_BENCH_COMMON_H

/* Sorts v[0..n) ascending (n >= 1) and sets its median (the mean of the two
 * middle values for even n), min and max; any out-pointer may be NULL.  The
 * one summary of repeated timings that every part of the harness uses. */
void bench_median(double *v, int n, double *med, double *min, double *max);

/* The busy rows' load (bench_load.c): starts a child process that spins on
 * CPU `cpu` (pinned there where the machine allows it) until
 * bench_load_stop, as a `stress` job or another user's process would hold a
 * core.  Returns the child's pid, or -1 when it cannot be started. */
long bench_load_start(int cpu);

/* Kills the load of bench_load_start and reaps it (nothing for pid <= 0). */
void bench_load_stop(long pid);

#endif
