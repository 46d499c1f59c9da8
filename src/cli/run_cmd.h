/* run_cmd.h - `ripples run`: one simulation into a run folder (run.h), its
 * parameters from the defaults, --config files, --set and the short forms. */
#ifndef RIPPLES_RUN_CMD_H
#define RIPPLES_RUN_CMD_H

struct cli_spec;

/* Runs the subcommand on argv[0..argc) (the words after "run").  Returns the
 * run's exit status (run.h's EXIT_*): 2 after naming every bad value. */
int run_main(int argc, char **argv);

/* The options of `ripples run` (cliopt.h), for the man page. */
const struct cli_spec *run_cli_spec(void);

#endif
