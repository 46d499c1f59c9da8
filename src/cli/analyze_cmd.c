/* analyze_cmd.c - `ripples analyze`: reads a .npy lattice (or a run folder's
 * final.npy and series.csv) and prints its measurements (analyze.h). */
#include "analyze_cmd.h"

#include <stdio.h>
#include <stdlib.h>
#include <sys/stat.h>

#include "analyze.h"
#include "cliopt.h"
#include "crests.h"
#include "npy.h"
#include "run.h"

static const cli_opt ANALYZE_OPTS[] = {
    {"defects", 0, CLI_FLAG, NULL, 0, 0, 0,
     "also list every kink and antikink: 'defect_NNN = KIND X Y\n"
     "BRANCH' (crest cell, branch length in rows)"},
    {"prominence", 0, CLI_DOUBLE, "P", 0, 1e300, 0,
     "least crest prominence, height units (default: half the\n"
     "rms roughness, which ignores cell-scale noise)"},
    {"fit-from", 0, CLI_DOUBLE, "T", 0, 1e300, 0, "start of the fit window (default 0)"},
    {"fit-to", 0, CLI_DOUBLE, "T", 0, 1e300, 0, "end of the fit window (default: the last t)"},
    {"help", 'h', CLI_FLAG, NULL, 0, 0, 0, "this text"},
    {NULL, 0, 0, NULL, 0, 0, 0, NULL},
};

static void usage(FILE *f)
{
    fprintf(f,
            "usage: ripples analyze FILE.npy|RUNDIR [--prominence P] [--fit-from T]\n"
            "                       [--fit-to T] [--defects]\n"
            "\n"
            "Prints one 'name = value' line per measurement of the lattice in FILE.npy\n"
            "(float64, shape (H, W), e.g. a run's final.npy); definitions in\n"
            "docs/observables.md.  Given a run folder, measures RUNDIR/final.npy and fits\n"
            "RUNDIR/series.csv: h_max(t) = a - b exp(-t/c) (the paper's Eq. 9) and a\n"
            "straight line h_max = slope t + intercept, over t in [T_from, T_to]\n"
            "(default: the whole series); docs/fits.md.\n");
    cli_print_options(f, ANALYZE_OPTS, 19);
}

static const cli_spec ANALYZE_SPEC = {"ripples analyze", ANALYZE_OPTS, 1, "FILE.npy", usage};

/* Contract in analyze_cmd.h. */
const cli_spec *analyze_cli_spec(void)
{
    return &ANALYZE_SPEC;
}

/* Lists the defects of h as "defect_NNN = kink|antikink X Y BRANCH" lines
 * (prominence < 0: crests_measure's default, half the rms roughness, the
 * same as analyze_write_lattice's).  Returns 0, or -1 (lattice too small,
 * no memory). */
static int write_defects(FILE *f, const double *h, int W, int H, double prom)
{
    crests_result cr;
    if (W < 3 || H < 3 || crests_measure(h, W, H, prom, &cr) != 0)
        return -1;
    for (int i = 0; i < cr.ndefects; i++) {
        const crest_defect *d = &cr.defects[i];
        fprintf(f, "defect_%03d = %s %d %d %d\n", i + 1,
                d->kind == DEFECT_KINK ? "kink" : "antikink", d->x, d->y, d->branch);
    }
    crests_result_free(&cr);
    return 0;
}

/* Contract in analyze_cmd.h. */
int analyze_main(int argc, char **argv)
{
    cli_args a;
    const int prc = cli_parse(&ANALYZE_SPEC, argc, argv, &a);
    if (prc != CLI_GO) {
        cli_free(&a);
        return prc == CLI_HELP ? EXIT_OK : EXIT_USAGE;
    }
    const char *path = NULL;
    double prom = -1.0, t_from = 0.0, t_to = 1e300;
    int list_defects = 0;
    for (int i = 0; i < a.n; i++) {
        const cli_item *it = &a.item[i];
        if (!it->opt)
            path = it->arg;
        else if (cli_is(it, "defects"))
            list_defects = 1;
        else if (cli_is(it, "prominence"))
            prom = it->d;
        else if (cli_is(it, "fit-from"))
            t_from = it->d;
        else if (cli_is(it, "fit-to"))
            t_to = it->d;
    }
    cli_free(&a);
    if (!path) {
        usage(stderr);
        return EXIT_USAGE;
    }
    char npy[4200], series[4200];
    struct stat st;
    const int is_dir = stat(path, &st) == 0 && S_ISDIR(st.st_mode);
    snprintf(npy, sizeof npy, is_dir ? "%s/final.npy" : "%s", path);
    snprintf(series, sizeof series, "%s/series.csv", path);
    double *h = NULL;
    int H, W;
    char err[2048];
    if (npy_read(npy, &h, &H, &W, err, sizeof err) != 0) {
        fprintf(stderr, "ripples analyze: %s\n", err);
        return EXIT_USAGE;
    }
    printf("file = %s\n", npy);
    int rc = 0;
    if (analyze_write_lattice(stdout, h, W, H, prom, NULL) != 0) {
        fprintf(stderr, "ripples analyze: out of memory for a %d x %d lattice\n", W, H);
        rc = EXIT_USAGE;
    } else if (is_dir && analyze_write_fits(stdout, series, t_from, t_to, err, sizeof err) != 0) {
        fprintf(stderr, "ripples analyze: %s\n", err);
        rc = EXIT_USAGE;
    } else if (list_defects && write_defects(stdout, h, W, H, prom) != 0) {
        fprintf(stderr, "ripples analyze: cannot trace the crests of a %d x %d lattice\n", W, H);
        rc = EXIT_USAGE;
    }
    free(h);
    return rc;
}
