/* reproduce.h - `ripples reproduce`: every claim of Caps & Vandewalle (2001)
 * as a scene (data/paper/NN-*.ini) run through the sweep machinery, measured
 * with the project's observables and judged by a rule stated beside the
 * claim before any run (docs/reproduction.md).
 *
 * Layout of the output folder DIR:
 *   cNN/              the sweep folder of claim NN (sweep.h's layout: resumable)
 *   reproduction.md   the table, the rules and the score
 *   reproduction.csv  one row per claim: id, verdict, score, measured
 */
#ifndef RIPPLES_REPRODUCE_H
#define RIPPLES_REPRODUCE_H

struct cli_spec;

/* Runs the subcommand on argv[0..argc) (the words after "reproduce"); argv0
 * as for sweep_main.  Returns 0 when every selected claim was measured
 * (whatever its verdict), 1 when a claim's runs failed or are missing, 2 on
 * bad input, 130 when interrupted (rerun the same command to resume). */
int reproduce_main(int argc, char **argv, const char *argv0);

/* The options of `ripples reproduce` (cliopt.h), for the man page. */
const struct cli_spec *reproduce_cli_spec(void);

#endif
