/* sweep_plot.c - a results column against a swept parameter, one line per
 * value of another, mean and standard error over the rest (sweep.h). */
#include "sweep.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "plot.h"

/* Parses a whole cell as a finite number; NAN when it is not one. */
static double cell_number(const char *s)
{
    char *end;
    double v = strtod(s, &end);
    return end != s && *end == '\0' && isfinite(v) ? v : NAN;
}

/* The distinct values of column col over the ok rows, sorted ascending
 * (numbers) into a new array; *n gets the count.  NULL when out of memory. */
static double *distinct(const sweep_table *t, int col, int *n)
{
    double *v = malloc((size_t)(t->nrows + 1) * sizeof *v);
    *n = 0;
    if (!v)
        return NULL;
    for (long i = 0; i < t->nrows; i++) {
        if (t->status[i] != RS_OK)
            continue;
        const double x = cell_number(t->rows[i][col]);
        int seen = !isfinite(x);
        for (int k = 0; k < *n && !seen; k++)
            seen = v[k] == x;
        if (!seen)
            v[(*n)++] = x;
    }
    for (int a = 1; a < *n; a++)  /* insertion sort: a handful of values */
        for (int b = a; b > 0 && v[b - 1] > v[b]; b--) {
            const double s = v[b];
            v[b] = v[b - 1];
            v[b - 1] = s;
        }
    return v;
}

/* Mean and standard error of column yc over the ok rows whose column xc is x
 * and (lc >= 0) column lc is l.  The error is 0 for a single row, NAN for none. */
static void group_stats(const sweep_table *t, int yc, int xc, double x, int lc, double l,
                        double *mean, double *se)
{
    double s = 0, s2 = 0;
    long n = 0;
    for (long i = 0; i < t->nrows; i++) {
        if (t->status[i] != RS_OK || cell_number(t->rows[i][xc]) != x ||
            (lc >= 0 && cell_number(t->rows[i][lc]) != l))
            continue;
        const double y = cell_number(t->rows[i][yc]);
        if (!isfinite(y))
            continue;
        s += y;
        s2 += y * y;
        n++;
    }
    *mean = n ? s / (double)n : NAN;
    const double var = n > 1 ? (s2 - s * s / (double)n) / (double)(n - 1) : 0.0;
    *se = n ? sqrt(var > 0 ? var : 0.0) / sqrt((double)n) : NAN;
}

int sweep_plot(const sweep_table *t, const char *y, const char *x, const char *line,
               const char *png, char *err, size_t errlen)
{
    const int yc = sweep_table_col(t, y), xc = sweep_table_col(t, x);
    const int lc = line ? sweep_table_col(t, line) : -1;
    if (yc < 0 || xc < 0 || (line && lc < 0)) {
        snprintf(err, errlen, "no column '%s' in results.csv",
                 yc < 0 ? y : xc < 0 ? x : line);
        return -1;
    }
    int nx, nl = 1;
    double *xs = distinct(t, xc, &nx);
    double *ls = lc >= 0 ? distinct(t, lc, &nl) : NULL;
    char title[256], label[64];
    snprintf(title, sizeof title, "%s against %s: mean and standard error of the runs at each point",
             y, x);
    plot *pl = plot_new(800, 560, title, x, y);
    double *my = malloc((size_t)(nx + 1) * sizeof *my), *ey = malloc((size_t)(nx + 1) * sizeof *ey);
    int rc = 0, points = 0;
    if (!xs || (lc >= 0 && !ls) || !pl || !my || !ey) {
        snprintf(err, errlen, "out of memory");
        rc = -1;
    } else if (nx == 0) {
        snprintf(err, errlen, "no finished run has a number in column '%s'", x);
        rc = -1;
    }
    for (int k = 0; rc == 0 && k < nl; k++) {
        for (int j = 0; j < nx; j++) {
            group_stats(t, yc, xc, xs[j], lc, lc >= 0 ? ls[k] : 0, &my[j], &ey[j]);
            points += isfinite(my[j]);
        }
        if (lc >= 0)
            snprintf(label, sizeof label, "%s = %g", line, ls[k]);
        if (plot_series(pl, lc >= 0 ? label : NULL, xs, my, NULL, ey, nx,
                        PLOT_LINES | PLOT_POINTS) != 0) {
            snprintf(err, errlen, "out of memory");
            rc = -1;
        }
    }
    if (rc == 0 && points == 0) {
        snprintf(err, errlen, "no finished run has a number in column '%s'", y);
        rc = -1;
    }
    if (rc == 0)
        rc = plot_write_png(pl, png, err, errlen);
    if (pl)
        plot_free(pl);
    free(xs);
    free(ls);
    free(my);
    free(ey);
    return rc;
}
