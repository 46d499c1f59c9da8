/* manpage.h - `ripples man`: the manual page ripples.1, in roff, generated
 * from the key table (config.h) and the commands' option tables (cliopt.h)
 * so that it lists exactly the keys, defaults, ranges and options of the
 * commands' --help; make install installs it. */
#ifndef RIPPLES_MANPAGE_H
#define RIPPLES_MANPAGE_H

#include <stdio.h>

/* Writes the page to f. */
void manpage_write(FILE *f);

#endif
