/* sweep_jobs.c - `ripples sweep --emit-jobs`: the unfinished runs of a sweep
 * as a job list for GNU parallel or a Slurm array (contract in
 * sweep_sched.h; docs/sweeps.md). */
/* realpath() is an XSI interface: _POSIX_C_SOURCE alone does not declare it. */
#ifndef _XOPEN_SOURCE
#define _XOPEN_SOURCE 700
#endif

#include "sweep_sched.h"

#include <errno.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "fsutil.h"
#include "run.h"

/* Writes the shell-quoted form of s to f ('...' with ' as '\''). */
static void shell_quote(FILE *f, const char *s)
{
    fputc('\'', f);
    for (; *s; s++) {
        if (*s == '\'')
            fputs("'\\''", f);
        else
            fputc(*s, f);
    }
    fputc('\'', f);
}

/* Writes one `ripples sweep --out DIR --job-index I` line per unfinished run
 * to c->emit_jobs (atomically).  Returns an exit status. */
int sweep_emit_jobs(const sweep_cli *c, const launcher *L, const long *todo, long ntodo)
{
    char absdir[RIPPLES_PATH_MAX], err[RIPPLES_PATH_MAX + 128];
    if (!realpath(c->out, absdir)) {
        fprintf(stderr, "ripples sweep: %s: %s\n", c->out, strerror(errno));
        return EXIT_FAIL;
    }
    afile a;
    if (afile_open(&a, c->emit_jobs, err, sizeof err) != 0) {
        fprintf(stderr, "ripples sweep: %s\n", err);
        return EXIT_FAIL;
    }
    for (long k = 0; k < ntodo; k++) {
        shell_quote(a.f, L->exe);
        fputs(" sweep --out ", a.f);
        shell_quote(a.f, absdir);
        fprintf(a.f, " --job-index %ld --threads-per-run %d\n", todo[k], c->threads ? c->threads : 1);
    }
    if (afile_commit(&a, err, sizeof err) != 0) {
        fprintf(stderr, "ripples sweep: %s\n", err);
        return EXIT_FAIL;
    }
    if (!c->quiet)
        printf("sweep: %ld runs defined in %s, %ld unfinished written to %s\n"
               "run them with e.g.  parallel --jobs %d < %s\n"
               "then collect with   ripples sweep --collect %s\n",
               L->d->nruns, c->out, ntodo, c->emit_jobs, sweep_cores(), c->emit_jobs, c->out);
    return EXIT_OK;
}
