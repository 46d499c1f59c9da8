/* bench.h - `ripples bench`: the benchmark harness (in the style of XSBench and
 * STREAM).
 *
 * For each model (NO, SCA) and lattice size it times sim_advance alone for
 * the serial scheme, the coloured scheme on 1 thread and on 2 threads, the
 * coloured scheme on 2 threads again while a load process spins on one core
 * (the busy row), and the naive reference (reference.h) with ref_advance;
 * reports iterations per second (median, min, max of R timed repeats),
 * topples per iteration, every rate's ratio to the naive reference, the
 * speedups and the cost per iteration relative to 150 x 150; checks that the
 * coloured 1- and 2-thread runs end on the same lattice checksum and (tanh =
 * exact) the naive reference and the serial scheme too; prints a table of
 * measurements (the goals they are read against are in
 * docs/performance.md) and writes it as CSV.
 */
#ifndef RIPPLES_BENCH_H
#define RIPPLES_BENCH_H

struct cli_spec;

#include <stddef.h>

/* Runs `ripples bench` with the options after the subcommand (argc/argv exclude
 * "ripples bench").  Prints the banner, table and verification on stdout,
 * errors on stderr, writes the CSV.  Returns 0 when every case ran and every
 * verification passed, 1 on a runtime failure or an INVALID verification, 2 on
 * bad options. */
int bench_main(int argc, char **argv);

/* The options of `ripples bench` (cliopt.h), for the man page. */
const struct cli_spec *bench_cli_spec(void);

/* The output costs (bench_frames.c): a 150 x 150 frame drawn at once and with
 * the run-wide scale, a merge-capture check, and their share of the default
 * run at sca_rate iterations per second.  Prints a block on stdout.  Returns
 * 0, or -1 with a message in err. */
int bench_frames(int repeats, double sca_rate, char *err, size_t n);

/* `ripples bench --accuracy` (src/cli/bench_accuracy.c): every scheme and setting
 * as an ensemble against the serial reference; bench_main hands over when
 * --accuracy is among the options (argv as for bench_main).  Prints the table,
 * writes bench/accuracy.csv and bench/accuracy.png (or --csv, --png).  Returns
 * 0, 1 when a method failed or an output could not be written, 2 on bad options. */
int bench_accuracy_main(int argc, char **argv);

/* The options of `ripples bench --accuracy` (cliopt.h), for the man page. */
const struct cli_spec *bench_accuracy_cli_spec(void);

/* The chart `ripples bench --accuracy` draws, rebuilt from a CSV it wrote
 * (as --replot does): for tests of the chart.  Returns the plot (plot_free
 * it), or NULL with a message in err. */
struct plot;
struct plot *bench_accuracy_chart(const char *csv, char *err, size_t n);

#endif
