/* render_cmd.h - `ripples render`: a saved lattice to a PNG (render.h). */
#ifndef RIPPLES_RENDER_CMD_H
#define RIPPLES_RENDER_CMD_H

struct cli_spec;

/* Runs the subcommand on argv[0..argc) (the words after "render").  Returns
 * the exit status: 0, 1 if the image cannot be written, 2 for bad input. */
int render_main(int argc, char **argv);

/* The options of `ripples render` (cliopt.h), for the man page. */
const struct cli_spec *render_cli_spec(void);

#endif
