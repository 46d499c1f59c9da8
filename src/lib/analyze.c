/* analyze.c - `ripples analyze`: reads a .npy lattice and prints its ripple
 * measurements (analysis.h) and whole-lattice observables (observe.h). */
#include "analyze.h"

#include <math.h>
#include <stdio.h>
#include <sys/stat.h>
#include <stdlib.h>
#include <string.h>

#include "analysis.h"
#include "crests.h"
#include "fit.h"
#include "lattice.h"
#include "npy.h"
#include "observe.h"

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
            "(default: the whole series); docs/fits.md.\n"
            "  --defects        also list every kink and antikink: 'defect_NNN = KIND X Y\n"
            "                   BRANCH' (crest cell, branch length in rows)\n"
            "  --prominence P   least crest prominence, height units (default: half the\n"
            "                   rms roughness, which ignores cell-scale noise)\n");
}

int analyze_write_fits(FILE *f, const char *series, double t_from, double t_to, char *err,
                       size_t errlen)
{
    double *t = NULL, *y = NULL;
    size_t n = 0;
    if (series_read_column(series, "hmax", &t, &y, &n, err, errlen) != 0)
        return -1;
    fit_result r;
    const int ok = fit_saturation(t, y, n, t_from, t_to, &r) == 0;
    fprintf(f, "fit_window = %.6g %.6g\nfit_points = %zu\nfit_converged = %d\n", t_from,
            t_to < 1e299 ? t_to : (n ? t[n - 1] : 0.0), r.n, ok);
    if (ok)
        fprintf(f, "fit_a = %.6g\nfit_a_se = %.3g\nfit_b = %.6g\nfit_b_se = %.3g\nfit_c = %.6g\n"
                "fit_c_se = %.3g\nfit_rms = %.4g\n", r.a, r.sa, r.b, r.sb, r.c, r.sc, r.rms);
    else
        fprintf(f, "fit_a = nan\nfit_b = nan\nfit_c = nan\n");
    double sl, ic, ssl, sic, rms;
    if (fit_linear(t, y, n, t_from, t_to, &sl, &ic, &ssl, &sic, &rms) == 0)
        fprintf(f, "linear_slope = %.6g\nlinear_slope_se = %.3g\nlinear_intercept = %.6g\n"
                "linear_intercept_se = %.3g\nlinear_rms = %.4g\n", sl, ssl, ic, sic, rms);
    else
        fprintf(f, "linear_slope = nan\n");
    free(t);
    free(y);
    return 0;
}

/* Appends measurement `name` = v, printed as fmt (a MEASURE_* kind). */
static void put(analyze_values *m, const char *name, double v, int fmt)
{
    if (m->n < ANALYZE_VALUES_MAX) {
        m->name[m->n] = name;
        m->value[m->n] = v;
        m->fmt[m->n++] = fmt;
    }
}

int analyze_measure(const double *h, int W, int H, double prom, analyze_values *m)
{
    m->n = 0;
    lattice L;
    if (lattice_init(&L, W, H) != 0)
        return -1;
    lattice_import(&L, h);
    observables o;
    observe(&L, &o);
    if (prom < 0)
        prom = 0.5 * o.rough;
    double k = 0, smean = 0, ssd = 0;
    int nrip = 0;
    const double lambda = analysis_wavelength(h, W, H, &k);
    const double density = analysis_crest_density(h, W, H, prom);
    const int sig = analysis_sigma(h, W, H, prom, &smean, &ssd, &nrip);
    put(m, "W", W, MEASURE_INT);
    put(m, "H", H, MEASURE_INT);
    put(m, "wavelength", lambda, MEASURE_G6);
    put(m, "wavenumber", k, MEASURE_G6);
    put(m, "density", density, MEASURE_G6);
    put(m, "crests", density * W, MEASURE_G6);
    put(m, "prominence", prom, MEASURE_G6);
    put(m, "coherence", analysis_coherence(h, W, H, ANALYSIS_COHERENCE_LAG), MEASURE_G6);
    put(m, "sigma", sig == 0 ? smean : NAN, MEASURE_G6);
    put(m, "sigma_sd", sig == 0 ? ssd : NAN, MEASURE_G6);
    put(m, "ripples", sig == 0 ? nrip : 0, MEASURE_INT);
    put(m, "relief", o.relief, MEASURE_G6);
    put(m, "hmax", o.hmax, MEASURE_G6);
    put(m, "hmin", o.hmin, MEASURE_G6);
    put(m, "rough", o.rough, MEASURE_G6);
    put(m, "mass", o.mass, MEASURE_G17);
    put(m, "max_bond_slope", max_bond_slope(&L), MEASURE_G6);
    lattice_free(&L);
    /* crest lines and defects (crests.h), with the same prominence */
    crests_result cr;
    if (W < 3 || H < 3) { /* too small to trace lines: say so, do not fail */
        static const char *const none[] = {"crest_lines", "crest_length", "orientation",
                                           "kinks", "antikinks", "defect_density"};
        for (int i = 0; i < 6; i++)
            put(m, none[i], NAN, MEASURE_G6);
        return 0;
    }
    if (crests_measure(h, W, H, prom, &cr) != 0)
        return -1;
    put(m, "crest_lines", cr.nlines, MEASURE_INT);
    put(m, "crest_length", cr.mean_length, MEASURE_G6);
    put(m, "crest_branches", cr.nbranches, MEASURE_INT);
    put(m, "branch_length", cr.mean_branch, MEASURE_G6);
    put(m, "orientation", cr.orientation, MEASURE_G6);
    put(m, "orientation_sd", cr.orientation_sd, MEASURE_G6);
    put(m, "kinks", cr.nkinks, MEASURE_INT);
    put(m, "antikinks", cr.nantikinks, MEASURE_INT);
    put(m, "defect_density", cr.defect_density, MEASURE_G6);
    crests_result_free(&cr);
    return 0;
}

int analyze_write_lattice(FILE *f, const double *h, int W, int H, double prom)
{
    analyze_values m;
    if (analyze_measure(h, W, H, prom, &m) != 0)
        return -1;
    for (int i = 0; i < m.n; i++) {
        if (m.fmt[i] == MEASURE_INT)
            fprintf(f, "%s = %d\n", m.name[i], (int)m.value[i]);
        else
            fprintf(f, m.fmt[i] == MEASURE_G17 ? "%s = %.17g\n" : "%s = %.6g\n", m.name[i],
                    m.value[i]);
    }
    return 0;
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

int analyze_main(int argc, char **argv)
{
    const char *path = NULL;
    double prom = -1.0, t_from = 0.0, t_to = 1e300;
    int list_defects = 0;
    for (int i = 0; i < argc; i++) {
        if (strcmp(argv[i], "-h") == 0 || strcmp(argv[i], "--help") == 0) {
            usage(stdout);
            return 0;
        } else if (strcmp(argv[i], "--defects") == 0) {
            list_defects = 1;
        } else if (strcmp(argv[i], "--prominence") == 0 && i + 1 < argc) {
            char *end;
            prom = strtod(argv[++i], &end);
            if (*end != '\0' || !(prom >= 0)) {
                fprintf(stderr, "ripples analyze: --prominence '%s' is not a number >= 0\n", argv[i]);
                return 2;
            }
        } else if ((strcmp(argv[i], "--fit-from") == 0 || strcmp(argv[i], "--fit-to") == 0) &&
                   i + 1 < argc) {
            char *end;
            const double v = strtod(argv[i + 1], &end);
            if (*end != '\0' || !(v >= 0)) {
                fprintf(stderr, "ripples analyze: %s '%s' is not a time >= 0\n", argv[i], argv[i + 1]);
                return 2;
            }
            *(strcmp(argv[i], "--fit-from") == 0 ? &t_from : &t_to) = v;
            i++;
        } else if (argv[i][0] == '-') {
            fprintf(stderr, "ripples analyze: unknown option '%s' (ripples analyze --help)\n", argv[i]);
            return 2;
        } else if (!path) {
            path = argv[i];
        } else {
            fprintf(stderr, "ripples analyze: one FILE.npy at a time ('%s' is extra)\n", argv[i]);
            return 2;
        }
    }
    if (!path) {
        usage(stderr);
        return 2;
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
        return 2;
    }
    printf("file = %s\n", npy);
    int rc = 0;
    if (analyze_write_lattice(stdout, h, W, H, prom) != 0) {
        fprintf(stderr, "ripples analyze: out of memory for a %d x %d lattice\n", W, H);
        rc = 2;
    } else if (is_dir && analyze_write_fits(stdout, series, t_from, t_to, err, sizeof err) != 0) {
        fprintf(stderr, "ripples analyze: %s\n", err);
        rc = 2;
    } else if (list_defects && write_defects(stdout, h, W, H, prom) != 0) {
        fprintf(stderr, "ripples analyze: cannot trace the crests of a %d x %d lattice\n", W, H);
        rc = 2;
    }
    free(h);
    return rc;
}
