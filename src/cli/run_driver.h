/* run_driver.h - one `ripples run`: from resolved parameters to a finished run
 * folder, driving the simulation through the public API (ripples.h) alone.
 *
 * The folder is built under "<out>.part" and renamed to <out> only when every
 * output is complete, so a folder named <out> is always a finished run and an
 * earlier run is never lost to a failed or interrupted one.
 */
#ifndef RIPPLES_RUN_DRIVER_H
#define RIPPLES_RUN_DRIVER_H

#include "params.h"

typedef struct {
    char out[RIPPLES_PATH_MAX];  /* run folder */
    const char *restart;         /* continue this checkpoint file, or NULL */
    int force;                   /* replace an existing run folder */
    int quiet;                   /* nothing on stdout and no progress bar: errors only */
} run_opts;

/* Runs the simulation of *p (resolved, validated) into ro->out, starting from
 * the checkpoint file ro->restart (its keys checked against *p by the caller,
 * ckpt_check), else from `init` (W*H heights, row-major: those of the file
 * p->init names, or any), else from noise.  Writes
 * checkpoint.ckpt every checkpoint_every iterations and last.ckpt beside
 * last.npy when interrupted or blown up.  Prints the configuration, the time
 * breakdown, the rate and the checksum on stdout, errors on stderr.  Refuses
 * (EXIT_USAGE, nothing written) a run whose ripples_memory_estimate exceeds
 * the memory available, and a folder that another process writes: the run
 * holds the lock "<out>.lock" (fsutil.h fs_lock) from before it looks at
 * <out> until after its final rename.  SIGINT and SIGTERM stop it within a
 * poll of the engine's loops (ripples_stop), keeping <out>.part with last.npy
 * and last.ini.  Returns one of the exit codes of run.h. */
int run_simulation(const ripples_params *p, const double *init, const run_opts *ro);

#endif
