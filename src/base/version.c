/* version.c - build identification; the Makefile recompiles it every build so
 * that the commit and flags it reports are the ones that built the binary. */
#include "version.h"

#ifndef RIPPLES_CFLAGS
#define RIPPLES_CFLAGS "unknown"
#endif
#ifndef RIPPLES_COMMIT
#define RIPPLES_COMMIT "unknown"
#endif

#define STR2(x) #x
#define STR(x) STR2(x)

#if defined(__clang__)
#define COMPILER "clang " __clang_version__
#elif defined(__GNUC__)
#define COMPILER "gcc " STR(__GNUC__) "." STR(__GNUC_MINOR__) "." STR(__GNUC_PATCHLEVEL__)
#else
#define COMPILER "unknown compiler"
#endif

#ifdef _OPENMP
#define OMP_NOTE "OpenMP " STR(_OPENMP)
#else
#define OMP_NOTE "no OpenMP"
#endif

/* the height storage leads, so that no float result passes for a double one */
#ifdef RIPPLES_FLOAT
#define PRECISION_NOTE "float heights"
#else
#define PRECISION_NOTE "double heights"
#endif

const char *ripples_build(void)
{
    return PRECISION_NOTE "; " COMPILER "; " OMP_NOTE "; flags: " RIPPLES_CFLAGS "; commit " RIPPLES_COMMIT;
}
