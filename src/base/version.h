/* version.h - what produced a result: version, compiler and flags, commit. */
#ifndef RIPPLES_VERSION_H
#define RIPPLES_VERSION_H

#define RIPPLES_VERSION "0.3.0"

/* "compiler version; flags; commit", fixed at build time by the Makefile. */
const char *ripples_build(void);

#endif
