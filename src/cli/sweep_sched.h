/* sweep_sched.h - the parts of `ripples sweep` that sweep.c (its command
 * line, the sweep folder, results) hands a defined sweep to: the scheduler of
 * child runs (sweep_sched.c) and the job lists for GNU parallel and Slurm
 * (sweep_jobs.c).  Internal to the cli layer.
 */
#ifndef RIPPLES_SWEEP_SCHED_H
#define RIPPLES_SWEEP_SCHED_H

#include "params.h"
#include "sweep.h"

#define SWEEP_MAX_LIST 64   /* --config, --set, --grid, --plot: each at most this many */

/* The command line of one `ripples sweep`. */
typedef struct {
    const char *out;
    const char *configs[SWEEP_MAX_LIST];
    int nconfigs;
    const char *sets[SWEEP_MAX_LIST];
    int nsets;
    const char *grids[SWEEP_MAX_AXES];
    int ngrids;
    const char *plots[SWEEP_MAX_LIST];
    int nplots;
    long nseeds;              /* --seeds N; 0: not given */
    const char *seed_list;    /* --seed-list; NULL: not given */
    int jobs, threads;        /* 0: automatic */
    int force, quiet, collect;
    const char *emit_jobs;
    long job_index;           /* -1: not given */
    const char *argv0;
} sweep_cli;

/* What the scheduler needs to start runs. */
typedef struct {
    const sweep_def *d;
    const char *dir;
    char exe[RIPPLES_PATH_MAX];
    int threads;              /* passed as --threads; 0: the child's default */
} launcher;

/* Counters of one scheduler pass. */
typedef struct {
    long total, skipped, done, failed;
    int interrupted, fatal;
    int last_code;            /* exit code of the last run that ended */
} tally;

/* The binary to execute: /proc/self/exe, else argv0 (searched in PATH when it
 * has no slash), into buf (n bytes). */
void sweep_find_exe(char *buf, size_t n, const char *argv0);

/* Cores this process may use. */
int sweep_cores(void);

/* Runs the runs in todo[0..ntodo) with at most `jobs` at once (a progress
 * line on stderr when `progress`), counting them in *t; stops launching on
 * SIGINT/SIGTERM, forwards it to the children and waits for them.  Failures
 * are reported on stderr as they happen. */
void sweep_schedule(const launcher *L, const long *todo, long ntodo, int jobs, int progress,
                    tally *t);

/* Picks jobs and threads per run for `pending` unfinished runs of d
 * (contract in sweep.c's usage text, "scheduling"). */
void sweep_pick_schedule(const sweep_cli *c, const sweep_def *d, long pending, int *jobs,
                         int *threads);

/* Writes one `ripples sweep --out DIR --job-index I` line per unfinished run
 * todo[0..ntodo) to c->emit_jobs (atomically).  Returns an exit status. */
int sweep_emit_jobs(const sweep_cli *c, const launcher *L, const long *todo, long ntodo);

#endif
