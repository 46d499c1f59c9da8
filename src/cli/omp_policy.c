/* omp_policy.c - the engine's default OpenMP wait policy (contract in
 * omp_policy.h). */
#include "omp_policy.h"

#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

/* Set beside GOMP_SPINCOUNT when the engine chose it, so that the program
 * can tell its own default from a user's setting after the exec. */
#define MARK "RIPPLES_OMP_DEFAULT"

void omp_policy_default(char **argv)
{
#ifdef _OPENMP
    if (getenv("OMP_WAIT_POLICY") || getenv("GOMP_SPINCOUNT"))
        return;
    const char *pre = getenv("LD_PRELOAD");
    if (pre && strstr(pre, "vgpreload"))
        return;
    if (setenv("GOMP_SPINCOUNT", OMP_SPIN_DEFAULT, 1) != 0 || setenv(MARK, OMP_SPIN_DEFAULT, 1) != 0)
        return;
    execv("/proc/self/exe", argv);
    /* no exec: the runtime keeps the default it read at load time; children
     * (ripples sweep's runs) inherit the variable and take the bounded spin */
#else
    (void)argv;
#endif
}

void omp_policy_describe(char *buf, size_t n)
{
#ifdef _OPENMP
    const char *wp = getenv("OMP_WAIT_POLICY"), *sc = getenv("GOMP_SPINCOUNT");
    const char *mark = getenv(MARK);
    if (!wp && sc && mark && strcmp(sc, mark) == 0)
        snprintf(buf, n, "GOMP_SPINCOUNT=%s (the engine's default)", sc);
    else if (wp || sc)
        snprintf(buf, n, "%s%s%s%s%s (set by the user)", wp ? "OMP_WAIT_POLICY=" : "", wp ? wp : "",
                 wp && sc ? " " : "", sc ? "GOMP_SPINCOUNT=" : "", sc ? sc : "");
    else
        snprintf(buf, n, "the OpenMP runtime's default (no re-exec: under valgrind, or it failed)");
#else
    snprintf(buf, n, "none (built without OpenMP)");
#endif
}
