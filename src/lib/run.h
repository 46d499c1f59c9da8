/* run.h - one simulation run from resolved parameters to a finished run folder.
 *
 * The folder is built under "<out>.part" and renamed to <out> only when every
 * output is complete, so a folder named <out> is always a finished run and an
 * earlier run is never lost to a failed or interrupted one.
 */
#ifndef RIPPLES_RUN_H
#define RIPPLES_RUN_H

#include <stddef.h>

#include "params.h"

struct ckpt_data;

typedef struct {
    char out[RIPPLES_PATH_MAX];  /* run folder */
    const struct ckpt_data *restart; /* continue this checkpoint (checkpoint.h), or NULL */
    int force;                   /* replace an existing run folder */
    int quiet;                   /* nothing on stdout and no progress bar: errors only */
} run_opts;

/* Exit codes of a run. */
enum { EXIT_OK = 0, EXIT_FAIL = 1, EXIT_USAGE = 2, EXIT_BLOWUP = 3, EXIT_INTERRUPTED = 130 };

/* Resolves the automatic values of *p (threads, bands, phase_len, series_every,
 * zoom) in place, so that params.ini records what actually ran. */
void run_resolve(ripples_params *p);

/* Reads the .npy file named by p->init into *init (malloc'd, W*H heights)
 * and adopts its shape, unless W or H were changed from their defaults to
 * something else (then it is an error).  Returns 0, or -1 with a message. */
int run_load_init(ripples_params *p, double **init, char *err, size_t n);

/* Runs the simulation of *p (resolved, validated) into o->out, starting from
 * o->restart's state (ckpt_check'ed against *p), else from `init` (W*H
 * heights), else from noise.  Writes checkpoint.ckpt every checkpoint_every
 * iterations and last.ckpt beside last.npy when interrupted or blown up.  Prints the configuration, the
 * time breakdown, the rate and the checksum on stdout, errors on stderr.
 * Refuses (EXIT_USAGE, nothing written) a run whose run_memory_estimate
 * exceeds the memory available, and a folder that another process writes:
 * the run holds the lock "<out>.lock" (fsutil.h fs_lock) from before it
 * looks at <out> until after its final rename.  SIGINT and SIGTERM stop it
 * within a poll of the engine's loops (scheme.h), keeping <out>.part with
 * last.npy and last.ini.  Returns one of the exit codes above. */
int run_simulation(const ripples_params *p, const double *init, const run_opts *o);

/* The bytes a run of *p (resolved) allocates, estimated from the lattice
 * size, scheme and outputs: heights and flags, worklists, the dense export,
 * the analyses' buffers, frame images and the capture ring. */
double run_memory_estimate(const ripples_params *p);

#endif
