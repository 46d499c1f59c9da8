/* analyze.h - `ripples analyze FILE.npy`: the measurements of analysis.h on a
 * saved lattice, one "name = value" line each. */
#ifndef RIPPLES_ANALYZE_H
#define RIPPLES_ANALYZE_H

/* Runs the subcommand on argv[0..argc) (the words after "analyze").  Returns
 * the exit status: 0, or 2 for bad options or an unreadable/malformed file. */
int analyze_main(int argc, char **argv);

#endif
