/* sweep.h - `ripples sweep`: the Cartesian product of parameter axes and seeds,
 * run as child processes into one sweep folder, resumable, and collected into
 * one results.csv (docs/sweeps.md).
 *
 * The module is split by role: sweep_axes.c parses axes and formats values,
 * sweep_def.c owns the definition (sweep.ini, base.ini, manifest.csv) and the
 * results table, sweep.c the command line, the sweep folder and the closing
 * report, sweep_sched.c the scheduler and the children, sweep_jobs.c the job
 * lists (the two declared in sweep_sched.h), sweep_plot.c the charts.
 *
 * Layout of a sweep folder DIR:
 *   sweep.ini      the definition: resolved base parameters, axes, seeds
 *   base.ini       the base parameters as a config file for `ripples run`
 *   manifest.csv   run index -> folder -> swept parameters and seed
 *   runs/NNNN/     the run folder (exists only once the run finished)
 *   runs/NNNN.part the folder of an unfinished run (redone on resume)
 *   runs/NNNN.log  the run's stdout and stderr
 *   runs/NNNN.status  exit code and wall time, written when the child ended
 *   results.csv    one row per run, rebuilt from the above every time
 */
#ifndef RIPPLES_SWEEP_H
#define RIPPLES_SWEEP_H

struct cli_spec;

#include <stddef.h>
#include <stdint.h>
#include <stdio.h>

#include "params.h"

#define SWEEP_MAX_AXES 16
#define SWEEP_MAX_RUNS 1000000L
#define SWEEP_MAX_VALUES 100000

/* One axis: a key and its values as canonical text (what config_set reads
 * back to the same field, in the shortest form: "5" not "5.0"). */
typedef struct {
    char key[32];
    int n;
    char **vals;   /* n malloc'd strings */
} sweep_axis;

/* A sweep definition.  Run i has seed index i % nseeds and, for the rest,
 * mixed-radix digits with the first axis outermost, so the seeds of one
 * parameter point are consecutive runs. */
typedef struct {
    ripples_params base;      /* defaults + --config + --set; threads = 0 */
    int naxes;
    sweep_axis axes[SWEEP_MAX_AXES];
    int nseeds;
    uint64_t *seeds;          /* nseeds, malloc'd */
    long nruns;               /* nseeds * product of the axis lengths */
} sweep_def;

/* ---- sweep_axes.c ---- */

/* Parses "KEY=SPEC" (as given to --grid) into *ax.  SPEC is a list "a,b,c",
 * a linear range "lo:hi:step" (hi included within 1e-9 steps), "lin:lo:hi:N"
 * (N evenly spaced values) or "log:lo:hi:N" (N log-spaced values, lo > 0;
 * rounded for integer keys, duplicates dropped).  Every value is checked with
 * config_set.  Returns 0, or -1 with a message naming the spec. */
int sweep_axis_parse(sweep_axis *ax, const char *pair, char *err, size_t errlen);

/* Frees the values of *ax (idempotent). */
void sweep_axis_free(sweep_axis *ax);

/* Parses a comma list of seeds ("1,2,7") into a new array *seeds of *n.
 * Returns 0, or -1 with a message. */
int sweep_parse_seeds(const char *list, uint64_t **seeds, int *n, char *err, size_t errlen);

/* Formats key `name` of *p as the shortest text config_set reads back to the
 * same value (doubles: the fewest %g digits that round-trip). */
void sweep_format_key(const ripples_params *p, const char *name, char *buf, size_t n);

/* ---- sweep_def.c ---- */

/* Recomputes d->nruns; -1 with a message when the product exceeds
 * SWEEP_MAX_RUNS or is empty. */
int sweep_def_count(sweep_def *d, char *err, size_t errlen);

/* Frees the axes and seeds of *d. */
void sweep_def_free(sweep_def *d);

/* The parameters of run i: base, then each axis value, then the seed; the
 * index of each axis value goes to digit[] (may be NULL).  Returns 0, or -1
 * with a message (a value that does not apply, which parsing should have
 * caught). */
int sweep_run_params(const sweep_def *d, long i, ripples_params *p, int *digit, char *err,
                     size_t errlen);

/* Writes the canonical definition text (the body of sweep.ini: [base], [axes]
 * sections) to f.  Two definitions are the same sweep iff these texts match. */
void sweep_def_write(FILE *f, const sweep_def *d);

/* Writes the base parameters as "key = value" lines (base.ini's body). */
void sweep_base_write(FILE *f, const ripples_params *p);

/* Reads DIR/sweep.ini into *d (initialised here).  Returns 0, or -1 with a
 * message ("FILE:LINE: ..." for bad lines). */
int sweep_def_read(sweep_def *d, const char *path, char *err, size_t errlen);

/* Writes DIR/sweep.ini, DIR/base.ini and DIR/manifest.csv atomically and
 * creates DIR/runs.  Returns 0, or -1 with a message. */
int sweep_def_save(const sweep_def *d, const char *dir, char *err, size_t errlen);

/* Paths of run i inside dir: the folder, and the folder with a suffix
 * (".log", ".status", ".part").  Return 0, or -1 when the path is too long. */
int sweep_run_path(char *buf, size_t n, const char *dir, long i, const char *suffix);

/* 1 if run i finished (its folder holds summary.ini), else 0. */
int sweep_run_complete(const char *dir, long i);

/* Status of a run, as results.csv spells it. */
typedef enum { RS_PENDING, RS_OK, RS_FAILED, RS_BLOWUP, RS_INTERRUPTED } run_status;
const char *sweep_status_name(run_status s);

/* The results table: a header of ncols names and nrows rows of ncols cells
 * (malloc'd strings; "" for a missing value). */
typedef struct {
    int ncols;
    long nrows;
    char **head;
    char ***rows;
    run_status *status;
    double *iters_done;   /* summary.ini t of each ok run, else 0 */
} sweep_table;

/* The most columns results.csv can have (sweep_result_columns). */
#define SWEEP_MAX_COLUMNS 128

/* Writes into names[0..n) the column names of the sweep's results.csv, in
 * order (index, folder, the swept keys, seed, the parameters not swept,
 * status, exit_code, error, the measurements, wall_seconds); names must hold
 * SWEEP_MAX_COLUMNS.  Returns n. */
int sweep_result_columns(const sweep_def *d, const char **names);

/* Builds the table from the run folders of dir (one row per run, pending
 * ones included).  Returns 0, or -1 with a message (out of memory). */
int sweep_collect(const sweep_def *d, const char *dir, sweep_table *t, char *err, size_t errlen);

/* Column index of `name` in t, or -1. */
int sweep_table_col(const sweep_table *t, const char *name);

/* Writes t as CSV to path atomically (fsutil afile).  Returns 0 or -1 + message. */
int sweep_table_write(const sweep_table *t, const char *path, char *err, size_t errlen);

void sweep_table_free(sweep_table *t);

/* ---- sweep_plot.c ---- */

/* Draws column Y against column X of t (ok rows only): the mean over the
 * rows sharing an X value (and a LINE value: one line each, when `line` is
 * not NULL) with standard-error bars, into png.  Returns 0, or -1 with a
 * message (unknown column, nothing numeric to plot, write error). */
int sweep_plot(const sweep_table *t, const char *y, const char *x, const char *line,
               const char *png, char *err, size_t errlen);

/* ---- sweep.c ---- */

/* Runs the subcommand on argv[0..argc) (the words after "sweep"); argv0 is
 * the program's own argv[0], the fallback when /proc/self/exe is not there.
 * Returns the exit status (docs/sweeps.md): 0 every run ok, 1 a run failed
 * or is missing, 2 bad input or a refused folder, 130 interrupted. */
int sweep_main(int argc, char **argv, const char *argv0);

/* The options of `ripples sweep` (cliopt.h), for the man page. */
const struct cli_spec *sweep_cli_spec(void);

#endif
