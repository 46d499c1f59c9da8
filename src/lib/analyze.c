/* analyze.c - the measurements of `ripples analyze` (src/cli/analyze_cmd.c)
 * and of the library: a lattice's ripple measurements (analysis.h, crests.h)
 * and whole-lattice observables (observe.h), and the fits of a series. */
#include "analyze.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "analysis.h"
#include "crests.h"
#include "fit.h"
#include "lattice.h"
#include "npy.h"
#include "observe.h"

/* Contract in analyze.h. */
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

int analyze_measure(const double *h, int W, int H, double prom, crests_scratch *cs,
                    analyze_values *m)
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
    double density;
    /* one scan of the rows' crests for both: analysis_crest_density's and
     * analysis_sigma's values */
    const int sig = analysis_sigma_density(h, W, H, prom, &smean, &ssd, &nrip, &density);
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
    if (crests_measure_in(h, W, H, prom, cs, &cr) != 0)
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

int analyze_write_lattice(FILE *f, const double *h, int W, int H, double prom,
                          crests_scratch *cs)
{
    analyze_values m;
    if (analyze_measure(h, W, H, prom, cs, &m) != 0)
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
