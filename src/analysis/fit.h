/* fit.h - least-squares fits of time series (h_max(t) saturation, lines) and
 * a reader for the columns of series.csv.
 *
 * Every fit uses only the points with t_min <= t <= t_max whose t and y are
 * both finite (others are skipped, not an error); the inputs are never
 * modified.  No function keeps state between calls, prints, or aborts: GSL's
 * error handler is switched off for the duration of a call and the caller's
 * handler restored before returning.  Definitions, starting values and error
 * estimates: docs/fits.md.  Link with -lgsl -lgslcblas -lm.
 */
#ifndef RIPPLES_FIT_H
#define RIPPLES_FIT_H

#include <stddef.h>

/* Result of fit_saturation.  a, b, c: the fitted y = a - b exp(-t / c);
 * sa, sb, sc: their standard errors (sqrt of the covariance diagonal scaled
 * by chi2_dof); rms = sqrt(chi2 / n); chi2_dof = chi2 / (n - 3) with chi2 the
 * sum of squared residuals (unweighted); n: points used; converged: 1 when
 * the fit converged; unresolved: 1 when it did not because the window holds
 * no saturation the law can resolve (the best c lies past 1e4 times the
 * window's last t: growth that does not level off, docs/fits.md). */
typedef struct {
    double a, b, c, sa, sb, sc, rms, chi2_dof;
    size_t n;
    int converged, unresolved;
} fit_result;

/* Fits y = a - b exp(-t / c) (the paper's Eq. 9 for h_max(t)), c > 0, to the
 * points of (t[i], y[i]), i < n, in the window t_min <= t <= t_max, by
 * gsl_multifit_nlinear (trust region, Levenberg-Marquardt, analytic
 * Jacobian).  Internally t is measured in units of the window's span and c
 * is fitted as ln(c / span), which keeps c positive; the reported c, sc are
 * transformed back exactly (sc = c * s_ln c, the same Jacobian).  Starting
 * values (docs/fits.md): a0 = mean of the last 10% (at least one) of the
 * window's points, c0 = time from the first point until a0 - y first drops
 * below (a0 - y_first) / e (else span / 3), b0 = (a0 - y_first) exp(t_first / c0).
 * r must be non-NULL; t and y may be NULL only when n == 0.
 * Returns 0 with r filled and r->converged = 1, or -1 with r->converged = 0
 * (r->n still says how many points were in the window) when fewer than 4
 * points are in the window, the window's t are all equal, memory runs out,
 * the window is unresolved (r->unresolved = 1: decided before the solver
 * runs, where it would walk c outwards until its limit) or the solver fails
 * or does not converge in 500 iterations. */
int fit_saturation(const double *t, const double *y, size_t n, double t_min, double t_max,
                   fit_result *r);

/* Straight line y = intercept + slope * t through the points in the window
 * t_min <= t <= t_max, by gsl_fit_linear (ordinary least squares).  The
 * standard errors are GSL's, estimated from the residual variance
 * sumsq / (m - 2) for m points; *rms = sqrt(sumsq / m).  slope and intercept
 * must be non-NULL; s_slope, s_intercept and rms may be NULL.  Returns 0, or
 * -1 (outputs untouched) when fewer than 3 points are in the window, all
 * their t are equal, arguments are bad or memory runs out. */
int fit_linear(const double *t, const double *y, size_t n, double t_min, double t_max,
               double *slope, double *intercept, double *s_slope, double *s_intercept,
               double *rms);

/* Reads the CSV file path: one header line of comma-separated column names,
 * then rows of numbers (strtod syntax, so nan/inf are accepted; surrounding
 * blanks and a trailing CR are ignored; blank lines are skipped; no quoting).
 * Returns in *t the column named "t" and in *y the column named column, both
 * freshly malloc'ed arrays of *n values that the caller frees (with n == 0
 * they may be NULL).  Returns 0, or -1 with *t = *y = NULL, *n = 0 and a
 * one-line message in err (truncated to errlen, always NUL-terminated; err may
 * be NULL when errlen is 0) naming the file and, for a bad row, its 1-based
 * line number: cannot open / read error, empty file, no column "t" or no
 * column `column`, too few fields on a line, malformed number, out of memory. */
int series_read_column(const char *path, const char *column, double **t, double **y,
                       size_t *n, char *err, size_t errlen);

#endif
