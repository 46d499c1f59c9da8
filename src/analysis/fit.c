/* fit.c - saturation and linear fits, series.csv column reader (see fit.h,
 * docs/fits.md). */
#include "fit.h"
#include "fsutil.h"

#include <errno.h>
#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include <gsl/gsl_blas.h>
#include <gsl/gsl_errno.h>
#include <gsl/gsl_fit.h>
#include <gsl/gsl_matrix.h>
#include <gsl/gsl_multifit_nlinear.h>
#include <gsl/gsl_vector.h>

typedef struct {
    double t, y;
} point;

static int point_cmp(const void *pa, const void *pb)
{
    const point *a = pa, *b = pb;
    return (a->t > b->t) - (a->t < b->t);
}

/* The finite points of the window, sorted by t (stable enough: ties keep
 * whatever order qsort gives, which no result depends on).  Returns a
 * malloc'ed array (NULL when *m == 0 or out of memory; *m = SIZE_MAX then). */
static point *window_points(const double *t, const double *y, size_t n, double t_min,
                            double t_max, size_t *m)
{
    size_t k = 0;
    *m = 0;
    if (!t || !y)
        return NULL;
    for (size_t i = 0; i < n; i++)
        if (isfinite(t[i]) && isfinite(y[i]) && t[i] >= t_min && t[i] <= t_max)
            k++;
    if (k == 0)
        return NULL;
    point *p = malloc(k * sizeof *p);
    if (!p) {
        *m = (size_t)-1;
        return NULL;
    }
    k = 0;
    for (size_t i = 0; i < n; i++)
        if (isfinite(t[i]) && isfinite(y[i]) && t[i] >= t_min && t[i] <= t_max)
            p[k++] = (point){t[i], y[i]};
    qsort(p, k, sizeof *p, point_cmp);
    *m = k;
    return p;
}

/* ---- saturation fit ------------------------------------------------------ */

/* Model in scaled time u = t / T, parameters x = (a, b, p), c = T exp(p):
 * f_i = a - b exp(-u_i / C) - y_i with C = exp(p). */
typedef struct {
    const point *p;
    size_t m;
    double T;
} sat_data;

static int sat_f(const gsl_vector *x, void *data, gsl_vector *f)
{
    const sat_data *d = data;
    double a = gsl_vector_get(x, 0), b = gsl_vector_get(x, 1), C = exp(gsl_vector_get(x, 2));
    for (size_t i = 0; i < d->m; i++) {
        double u = d->p[i].t / d->T;
        gsl_vector_set(f, i, a - b * exp(-u / C) - d->p[i].y);
    }
    return GSL_SUCCESS;
}

static int sat_df(const gsl_vector *x, void *data, gsl_matrix *J)
{
    const sat_data *d = data;
    double b = gsl_vector_get(x, 1), C = exp(gsl_vector_get(x, 2));
    for (size_t i = 0; i < d->m; i++) {
        double u = d->p[i].t / d->T;
        double E = exp(-u / C);
        gsl_matrix_set(J, i, 0, 1.0);
        gsl_matrix_set(J, i, 1, -E);
        gsl_matrix_set(J, i, 2, -b * E * u / C); /* d/dp of -b exp(-u e^-p) */
    }
    return GSL_SUCCESS;
}

/* The profile grid of saturation_unresolved: c = T exp(p) from 1e-3 T to
 * 1e4 T in steps of a factor e^0.5.  Past 1e4 T the curvature the law adds
 * to a straight line over u <= 1 is below 5e-5 of its slope term, and the
 * profile's steps there would meet its round-off. */
#define PROFILE_P_LO (-6.907755278982137) /* log(1e-3) */
#define PROFILE_P_HI 9.210340371976184    /* log(1e4) */
#define PROFILE_STEP 0.5

/* The sum of squared residuals of the law at C = exp(p) with a and b at
 * their least-squares values for that C: the residual of a straight line
 * in E = exp(-u/C), from centred sums (y's mean is ym, its centred sum of
 * squares syy); syy when E is constant over the window.  E (m doubles) is
 * scratch: the centred pass reads the exponentials the mean's pass made. */
static double sat_profile(const sat_data *d, double p, double ym, double syy, double *E)
{
    const double C = exp(p);
    double em = 0.0;
    for (size_t i = 0; i < d->m; i++) {
        E[i] = exp(-(d->p[i].t / d->T) / C);
        em += E[i];
    }
    em /= (double)d->m;
    double see = 0.0, sey = 0.0;
    for (size_t i = 0; i < d->m; i++) {
        const double e = E[i] - em;
        see += e * e;
        sey += e * (d->p[i].y - ym);
    }
    const double rss = see > 0.0 ? syy - sey * sey / see : syy;
    return rss > 0.0 ? rss : 0.0;
}

/* 1 when the window holds no saturation the law can resolve: the profile
 * (sat_profile) never rises along the grid from 1e-3 T to 1e4 T and ends
 * lower than it starts, so the best c lies past 1e4 T, where a - b exp(-t/c)
 * is a straight line over the window with a and b growing without bound.
 * Growth that does not level off (NO's h_max) is such a window: there the
 * Levenberg-Marquardt driver walks c outwards until its iteration limit and
 * reports no convergence, which this says at the cost of a few dozen
 * passes.  A profile with a minimum inside the grid, one that rises
 * anywhere (noise included) or a flat one (constant data) gives 0, and the
 * driver runs as it would without this test (so it does when there is no
 * memory for the profile's scratch). */
static int saturation_unresolved(const sat_data *d)
{
    double *E = malloc(d->m * sizeof *E);
    if (!E)
        return 0;
    double ym = 0.0, syy = 0.0;
    for (size_t i = 0; i < d->m; i++)
        ym += d->p[i].y;
    ym /= (double)d->m;
    for (size_t i = 0; i < d->m; i++)
        syy += (d->p[i].y - ym) * (d->p[i].y - ym);
    const double first = sat_profile(d, PROFILE_P_LO, ym, syy, E);
    double prev = first;
    int rises = 0;
    for (double p = PROFILE_P_LO + PROFILE_STEP; !rises && p <= PROFILE_P_HI + 1e-9;
         p += PROFILE_STEP) {
        const double v = sat_profile(d, p, ym, syy, E);
        rises = !(v <= prev);
        prev = v;
    }
    free(E);
    return !rises && prev < first;
}

int fit_saturation(const double *t, const double *y, size_t n, double t_min, double t_max,
                   fit_result *r)
{
    if (!r)
        return -1;
    memset(r, 0, sizeof *r);
    size_t m;
    point *p = window_points(t, y, n, t_min, t_max, &m);
    if (m == (size_t)-1)
        return -1;
    r->n = m;
    if (m < 4) {
        free(p);
        return -1;
    }
    const double t1 = p[0].t, tl = p[m - 1].t, span = tl - t1;
    if (!(span > 0)) {
        free(p);
        return -1;
    }

    /* Starting values (docs/fits.md). */
    size_t ntail = m / 10 ? m / 10 : 1;
    double a0 = 0;
    for (size_t i = m - ntail; i < m; i++)
        a0 += p[i].y;
    a0 /= (double)ntail;
    const double d1 = a0 - p[0].y;
    double c0 = span / 3;
    if (d1 != 0) {
        for (size_t i = 1; i < m; i++)
            if ((a0 - p[i].y) / d1 <= exp(-1.0)) {
                if (p[i].t > t1)
                    c0 = p[i].t - t1;
                break;
            }
    }
    double ex = t1 / c0;
    if (ex > 700)
        ex = 700;
    if (ex < -700)
        ex = -700;
    double b0 = d1 * exp(ex);

    /* Scale time by T = max |t| of the window, so u is O(1). */
    double T = fabs(tl) > fabs(t1) ? fabs(tl) : fabs(t1);
    sat_data sd = {p, m, T};

    gsl_error_handler_t *old = gsl_set_error_handler_off();
    int rc = -1;
    gsl_multifit_nlinear_workspace *w = NULL;
    gsl_matrix *cov = gsl_matrix_alloc(3, 3);
    const int unresolved = saturation_unresolved(&sd);
    if (unresolved)
        goto done;
    gsl_multifit_nlinear_parameters prm = gsl_multifit_nlinear_default_parameters();
    prm.trs = gsl_multifit_nlinear_trs_lm;
    gsl_multifit_nlinear_fdf fdf;
    fdf.f = sat_f;
    fdf.df = sat_df;
    fdf.fvv = NULL;
    fdf.n = m;
    fdf.p = 3;
    fdf.params = &sd;
    if (!cov)
        goto done;
    w = gsl_multifit_nlinear_alloc(gsl_multifit_nlinear_trust, &prm, m, 3);
    if (!w)
        goto done;
    double x0d[3] = {a0, b0, log(c0 / T)};
    gsl_vector_view x0 = gsl_vector_view_array(x0d, 3);
    if (gsl_multifit_nlinear_init(&x0.vector, &fdf, w) != GSL_SUCCESS)
        goto done;
    int info;
    int st = gsl_multifit_nlinear_driver(500, 1e-12, 1e-12, 0.0, NULL, NULL, &info, w);
    gsl_vector *x = gsl_multifit_nlinear_position(w);
    gsl_vector *f = gsl_multifit_nlinear_residual(w);
    double chi2;
    gsl_blas_ddot(f, f, &chi2);
    if (st == GSL_ENOPROG) {
        /* No step could lower the cost any more: accept only when that is
         * because the residuals are at round-off level (exact data). */
        double yy = 0;
        for (size_t i = 0; i < m; i++)
            yy += p[i].y * p[i].y;
        if (chi2 <= 1e-24 * yy)
            st = GSL_SUCCESS;
    }
    if (st != GSL_SUCCESS)
        goto done;
    if (gsl_multifit_nlinear_covar(gsl_multifit_nlinear_jac(w), 0.0, cov) != GSL_SUCCESS)
        goto done;
    const double dof = (double)(m - 3), s2 = chi2 / dof;
    const double a = gsl_vector_get(x, 0), b = gsl_vector_get(x, 1);
    const double c = T * exp(gsl_vector_get(x, 2));
    r->a = a;
    r->b = b;
    r->c = c;
    r->sa = sqrt(s2 * gsl_matrix_get(cov, 0, 0));
    r->sb = sqrt(s2 * gsl_matrix_get(cov, 1, 1));
    r->sc = c * sqrt(s2 * gsl_matrix_get(cov, 2, 2));
    r->rms = sqrt(chi2 / (double)m);
    r->chi2_dof = s2;
    if (isfinite(a) && isfinite(b) && isfinite(c) && isfinite(r->sa) && isfinite(r->sb) &&
        isfinite(r->sc)) {
        r->converged = 1;
        rc = 0;
    }
done:
    if (rc != 0) {
        size_t keep = r->n;
        memset(r, 0, sizeof *r);
        r->n = keep;
        r->unresolved = unresolved;
    }
    if (w)
        gsl_multifit_nlinear_free(w);
    gsl_matrix_free(cov);
    free(p);
    gsl_set_error_handler(old);
    return rc;
}

/* ---- linear fit ---------------------------------------------------------- */

int fit_linear(const double *t, const double *y, size_t n, double t_min, double t_max,
               double *slope, double *intercept, double *s_slope, double *s_intercept,
               double *rms)
{
    if (!slope || !intercept)
        return -1;
    size_t m;
    point *p = window_points(t, y, n, t_min, t_max, &m);
    if (m == (size_t)-1 || m < 3 || !(p[m - 1].t > p[0].t)) {
        free(p);
        return -1;
    }
    double *xs = malloc(2 * m * sizeof *xs);
    if (!xs) {
        free(p);
        return -1;
    }
    double *ys = xs + m;
    for (size_t i = 0; i < m; i++) {
        xs[i] = p[i].t;
        ys[i] = p[i].y;
    }
    gsl_error_handler_t *old = gsl_set_error_handler_off();
    double c0, c1, cov00, cov01, cov11, sumsq;
    int st = gsl_fit_linear(xs, 1, ys, 1, m, &c0, &c1, &cov00, &cov01, &cov11, &sumsq);
    gsl_set_error_handler(old);
    free(xs);
    free(p);
    if (st != GSL_SUCCESS || !isfinite(c0) || !isfinite(c1))
        return -1;
    *slope = c1;
    *intercept = c0;
    if (s_slope)
        *s_slope = sqrt(cov11);
    if (s_intercept)
        *s_intercept = sqrt(cov00);
    if (rms)
        *rms = sqrt(sumsq / (double)m);
    return 0;
}

/* ---- CSV column reader --------------------------------------------------- */

/* Strips leading and trailing blanks (and CR/LF) in place. */
static char *trim(char *s)
{
    while (*s == ' ' || *s == '\t')
        s++;
    size_t k = strlen(s);
    while (k > 0 && (s[k - 1] == ' ' || s[k - 1] == '\t' || s[k - 1] == '\r' || s[k - 1] == '\n'))
        s[--k] = '\0';
    return s;
}

/* Splits line at commas in place; fields[i] point into line (trimmed).
 * Returns the number of fields, at most max (extra fields are counted but
 * not stored). */
static size_t split(char *line, char **fields, size_t max)
{
    size_t k = 0;
    char *s = line;
    for (;;) {
        char *c = strchr(s, ',');
        if (c)
            *c = '\0';
        if (k < max)
            fields[k] = trim(s);
        k++;
        if (!c)
            break;
        s = c + 1;
    }
    return k;
}

static int is_blank(const char *s)
{
    for (; *s; s++)
        if (*s != ' ' && *s != '\t' && *s != '\r' && *s != '\n')
            return 0;
    return 1;
}

int series_read_column(const char *path, const char *column, double **t, double **y,
                       size_t *n, char *err, size_t errlen)
{
    if (err && errlen)
        err[0] = '\0';
    if (t)
        *t = NULL;
    if (y)
        *y = NULL;
    if (n)
        *n = 0;
    if (!path || !column || !t || !y || !n) {
        fs_set_err(err, errlen, "series_read_column: NULL argument");
        return -1;
    }
    FILE *fp = fopen(path, "r");
    if (!fp) {
        fs_set_err(err, errlen, "%s: cannot open: %s", path, strerror(errno));
        return -1;
    }
    int rc = -1;
    char *line = NULL, **fields = NULL;
    size_t cap = 0, nf = 0, lineno = 0, len = 0, alloc = 0;
    double *ta = NULL, *ya = NULL;
    size_t it = (size_t)-1, iy = (size_t)-1;
    ssize_t got;

    /* Header: the first non-blank line. */
    while ((got = getline(&line, &cap, fp)) >= 0) {
        lineno++;
        if (!is_blank(line))
            break;
    }
    if (got < 0) {
        if (ferror(fp))
            fs_set_err(err, errlen, "%s: read error: %s", path, strerror(errno));
        else
            fs_set_err(err, errlen, "%s: empty file (no header line)", path);
        goto done;
    }
    for (char *s = line; *s; s++)
        if (*s == ',')
            nf++;
    nf++;
    fields = malloc(nf * sizeof *fields);
    if (!fields) {
        fs_set_err(err, errlen, "%s: out of memory", path);
        goto done;
    }
    split(line, fields, nf);
    for (size_t i = 0; i < nf; i++) {
        if (it == (size_t)-1 && strcmp(fields[i], "t") == 0)
            it = i;
        if (iy == (size_t)-1 && strcmp(fields[i], column) == 0)
            iy = i;
    }
    if (it == (size_t)-1) {
        fs_set_err(err, errlen, "%s: no column \"t\" in the header (line %zu)", path, lineno);
        goto done;
    }
    if (iy == (size_t)-1) {
        fs_set_err(err, errlen, "%s: no column \"%s\" in the header (line %zu)", path, column,
                lineno);
        goto done;
    }
    const size_t need = (it > iy ? it : iy) + 1;

    while ((got = getline(&line, &cap, fp)) >= 0) {
        lineno++;
        if (is_blank(line))
            continue;
        size_t k = split(line, fields, nf);
        if (k < need) {
            fs_set_err(err, errlen, "%s:%zu: %zu field%s, column \"%s\" needs %zu", path, lineno,
                    k, k == 1 ? "" : "s", k < it + 1 ? "t" : column, need);
            goto done;
        }
        double v[2];
        const size_t idx[2] = {it, iy};
        const char *names[2] = {"t", column};
        for (int j = 0; j < 2; j++) {
            const char *s = fields[idx[j]];
            char *end;
            errno = 0;
            v[j] = strtod(s, &end);
            /* ERANGE underflow (denormal or 0) is accepted; overflow is not. */
            if (*s == '\0' || *end != '\0' || (errno == ERANGE && fabs(v[j]) > 1.0)) {
                fs_set_err(err, errlen, "%s:%zu: column \"%s\": malformed number \"%s\"", path,
                        lineno, names[j], s);
                goto done;
            }
        }
        if (len == alloc) {
            size_t na = alloc ? 2 * alloc : 256;
            double *nt = realloc(ta, na * sizeof *nt);
            if (!nt) {
                fs_set_err(err, errlen, "%s: out of memory", path);
                goto done;
            }
            ta = nt;
            double *ny = realloc(ya, na * sizeof *ny);
            if (!ny) {
                fs_set_err(err, errlen, "%s: out of memory", path);
                goto done;
            }
            ya = ny;
            alloc = na;
        }
        ta[len] = v[0];
        ya[len] = v[1];
        len++;
    }
    if (ferror(fp)) {
        fs_set_err(err, errlen, "%s: read error after line %zu: %s", path, lineno, strerror(errno));
        goto done;
    }
    rc = 0;
done:
    free(line);
    free(fields);
    fclose(fp);
    if (rc == 0) {
        *t = ta;
        *y = ya;
        *n = len;
    } else {
        free(ta);
        free(ya);
    }
    return rc;
}
