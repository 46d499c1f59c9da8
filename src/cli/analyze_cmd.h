/* analyze_cmd.h - `ripples analyze FILE.npy|RUNDIR`: the measurements of
 * analyze.h on a saved lattice, and the fits of a run's series. */
#ifndef RIPPLES_ANALYZE_CMD_H
#define RIPPLES_ANALYZE_CMD_H

struct cli_spec;

/* Runs the subcommand on argv[0..argc) (the words after "analyze").  Returns
 * the exit status: 0, or 2 for bad options or an unreadable/malformed file. */
int analyze_main(int argc, char **argv);

/* The options of `ripples analyze` (cliopt.h), for the man page. */
const struct cli_spec *analyze_cli_spec(void);

#endif
