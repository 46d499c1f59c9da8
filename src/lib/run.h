/* run.h - what a run needs below the public API (ripples.h): the exit codes of
 * `ripples run`, the automatic values of the keys, the --init heights and the
 * memory estimate.  The run driver is src/cli/run_driver.h.
 */
#ifndef RIPPLES_RUN_H
#define RIPPLES_RUN_H

#include <stddef.h>

#include "params.h"

/* Exit codes of a run. */
enum { EXIT_OK = 0, EXIT_FAIL = 1, EXIT_USAGE = 2, EXIT_BLOWUP = 3, EXIT_INTERRUPTED = 130 };

/* Resolves the automatic values of *p (threads, bands, phase_len, series_every,
 * zoom) in place, so that params.ini records what actually ran. */
void run_resolve(ripples_params *p);

/* Reads the .npy file named by p->init into *init (malloc'd, W*H heights)
 * and adopts its shape, unless W or H were changed from their defaults to
 * something else (then it is an error).  Returns 0, or -1 with a message. */
int run_load_init(ripples_params *p, double **init, char *err, size_t n);

/* A checkpoint read for a restart's command line (checkpoint.h's ckpt_data,
 * opaque here so that the command line reaches no engine header). */
struct ckpt_data;

/* Reads checkpoint `path` and gives its keys in *keys, for the command line
 * to change.  Returns the file's contents for run_restart_check (free with
 * run_restart_free), or NULL with a message naming the file and what is
 * wrong. */
struct ckpt_data *run_restart_read(const char *path, ripples_params *keys, char *err, size_t n);

/* Whether the resolved keys *p may continue checkpoint d (read from `path`)
 * as a run (ckpt_check with to_run = 1: only iters, threads, max_topples and
 * the output keys may differ, and the run must advance).  Returns 0, or -1
 * with a message naming the first key that differs and how to proceed. */
int run_restart_check(const struct ckpt_data *d, const ripples_params *p, const char *path,
                      char *err, size_t n);

/* Frees what run_restart_read returned (NULL is fine). */
void run_restart_free(struct ckpt_data *d);

/* The bytes a run of *p (resolved) allocates, estimated from the lattice
 * size, scheme and outputs: heights and flags, worklists, the dense export,
 * the analyses' buffers, frame images and the capture ring. */
double run_memory_estimate(const ripples_params *p);

#endif
