/* reproduce.c - `ripples reproduce`: the claims of Caps & Vandewalle (2001),
 * each run as a sweep of its scene and judged by its stated rule
 * (reproduce.h, docs/reproduction.md).
 *
 * A claim is data (its scene, axes, seeds, the paper's figure and the rule's
 * text) plus one judging function that reads the claim's results.csv, and
 * for the time-series claims the runs' series.csv, observables.csv and
 * defects.csv.  Every judging function applies exactly the rule printed
 * beside it: each sub-test is recorded with its measured value and its
 * outcome, and the verdict is "reproduced" when all pass, "partly" when some
 * do, "not reproduced" when none does.  The sweeps are run in-process by
 * sweep_main, so resuming, parallel child runs and results.csv are the sweep
 * command's own.
 */
#include "reproduce.h"

#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "cliopt.h"
#include "config.h"
#include "fit.h"
#include "fsutil.h"
#include "plot.h"
#include "sweep.h"
#include "timer.h"

/* A surface carries ripples when its cross-wind coherence (analysis.h, at
 * lag 8 rows) is at least this, averaged over the seeds of a point. */
#define COH_RIPPLES 0.4
/* A surface without ripples is flat (rather than irregular) when its rms
 * roughness is below this fraction of the roughness at the scan's base point
 * (the paper's defaults), in the same sweep. */
#define FLAT_FRACTION 0.25
#define MAX_POINTS 64
#define MAX_SETS 64

typedef enum { V_NONE = 0, V_NO, V_PARTLY, V_YES } verdict;

static const char *verdict_name(verdict v)
{
    return v == V_YES ? "reproduced" : v == V_PARTLY ? "partly" : v == V_NO ? "not reproduced"
                                                                         : "no data";
}

/* What a judging function sees and fills. */
typedef struct {
    const char *dir;          /* the claim's sweep folder */
    const char *png;          /* the figure's path (figures only) */
    const sweep_table *t;     /* its results */
    int pass, total;          /* sub-tests passed / run */
    char measured[2048];      /* "what: value (test: yes|no); ..." */
    int missing;              /* a needed value was absent (failed runs, unreadable file) */
} claim_ctx;

typedef void (*claim_judge)(claim_ctx *cx);

typedef struct {
    int id;
    const char *scene;        /* file under the scenes folder */
    const char *claim;        /* the paper's statement, short */
    const char *paper;        /* the paper's numbers */
    const char *rule;         /* the verdict rule, as judge() applies it */
    const char *grid[2], *grid_quick[2]; /* --grid specs (NULL: none) */
    int seeds, seeds_quick;
    const char *quick;        /* --set pairs of the quick table, comma-separated */
    claim_judge judge;
    claim_judge figure;       /* draws the claim's figure into DIR (NULL: none) */
} claim;

/* ---- reading the results ---- */

static double cell_num(const sweep_table *t, long r, int c)
{
    if (c < 0 || !t->rows[r][c][0])
        return NAN;
    char *end;
    const double v = strtod(t->rows[r][c], &end);
    return *end ? NAN : v;
}

/* The value of column col in row r, or of a derived column: "count" is the
 * number of ripples a row holds by the spectrum, W / wavelength, and
 * "sdensity" the ripples per cell, 1 / wavelength (both NaN on a flat
 * surface).  The table counts ripples by the spectral wavelength rather than
 * by crest-finding, which cell-scale roughness inflates. */
static double row_value(const sweep_table *t, long r, const char *col)
{
    if (strcmp(col, "count") == 0 || strcmp(col, "sdensity") == 0) {
        const double lam = cell_num(t, r, sweep_table_col(t, "wavelength"));
        const double W = col[0] == 'c' ? cell_num(t, r, sweep_table_col(t, "W")) : 1.0;
        return lam > 0 ? W / lam : NAN;
    }
    return cell_num(t, r, sweep_table_col(t, col));
}

static int same_value(double a, double b)
{
    return fabs(a - b) <= 1e-9 * (fabs(a) + fabs(b)) + 1e-12;
}

/* One point of a scan: the axis value and the mean, standard error and
 * count of a measurement over the seeds (NaN values skipped). */
typedef struct {
    double x, mean, se;
    int n;
} point;

/* The points of column `col` against column `key` (each distinct value of
 * key among the ok rows, ascending), over the rows whose column `fkey`
 * equals fval (fkey NULL: every row); key NULL gives one point of all rows.
 * Returns the number of points. */
static int points_where(claim_ctx *cx, const char *col, const char *key, const char *fkey,
                        double fval, point *out, int max)
{
    const sweep_table *t = cx->t;
    const int k = key ? sweep_table_col(t, key) : -1;
    const int f = fkey ? sweep_table_col(t, fkey) : -1;
    int np = 0;
    double sum[MAX_POINTS], sq[MAX_POINTS];
    if ((key && k < 0) || (fkey && f < 0))
        return 0;
    for (long r = 0; r < t->nrows; r++) {
        if (t->status[r] != RS_OK || (fkey && !same_value(cell_num(t, r, f), fval)))
            continue;
        const double x = key ? cell_num(t, r, k) : 0.0, v = row_value(t, r, col);
        int i = 0;
        while (i < np && !same_value(out[i].x, x))
            i++;
        if (i == np) {
            if (np == max)
                continue;
            /* insert in ascending x */
            while (i > 0 && out[i - 1].x > x) {
                out[i] = out[i - 1];
                sum[i] = sum[i - 1];
                sq[i] = sq[i - 1];
                i--;
            }
            out[i] = (point){x, 0, 0, 0};
            sum[i] = sq[i] = 0;
            np++;
        }
        if (isfinite(v)) {
            out[i].n++;
            sum[i] += v;
            sq[i] += v * v;
        }
    }
    for (int i = 0; i < np; i++) {
        const int n = out[i].n;
        out[i].mean = n ? sum[i] / n : NAN;
        const double var = n > 1 ? (sq[i] - sum[i] * sum[i] / n) / (n - 1) : NAN;
        out[i].se = n > 1 ? sqrt(var > 0 ? var / n : 0) : NAN;
    }
    return np;
}

static int points(claim_ctx *cx, const char *col, const char *key, point *out, int max)
{
    return points_where(cx, col, key, NULL, 0, out, max);
}

/* The point of `pts` at x (NULL when the scan has none there). */
static const point *point_at(const point *pts, int n, double x)
{
    for (int i = 0; i < n; i++)
        if (same_value(pts[i].x, x) && pts[i].n > 0)
            return &pts[i];
    return NULL;
}

/* ---- recording sub-tests ---- */

static void note(claim_ctx *cx, const char *fmt, ...)
{
    size_t len = strlen(cx->measured);
    if (len + 3 >= sizeof cx->measured)
        return;
    if (len)
        len += (size_t)snprintf(cx->measured + len, sizeof cx->measured - len, "; ");
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(cx->measured + len, sizeof cx->measured - len, fmt, ap);
    va_end(ap);
}

/* Records a sub-test: its text (the measured values) and its outcome. */
static void check(claim_ctx *cx, int ok, const char *fmt, ...)
{
    char buf[512];
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(buf, sizeof buf, fmt, ap);
    va_end(ap);
    note(cx, "%s [%s]", buf, ok ? "yes" : "no");
    cx->total++;
    cx->pass += ok != 0;
}

/* A needed point is absent: the sub-test cannot be judged. */
static void lack(claim_ctx *cx, const char *what)
{
    note(cx, "%s: no data", what);
    cx->missing = 1;
}

static const char *pm(char *buf, size_t n, const point *p)
{
    if (!p || p->n == 0)
        snprintf(buf, n, "-");
    else if (p->n > 1 && isfinite(p->se))
        snprintf(buf, n, "%.3g±%.2g", p->mean, p->se);
    else
        snprintf(buf, n, "%.3g", p->mean);
    return buf;
}

/* "x: value, x: value, ..." of a scan, for the measured column. */
static void note_scan(claim_ctx *cx, const char *what, const char *key, const point *p, int n)
{
    char buf[1024] = "", v[48];
    size_t len = 0;
    for (int i = 0; i < n && len + 64 < sizeof buf; i++)
        len += (size_t)snprintf(buf + len, sizeof buf - len, "%s%s %g: %s", i ? ", " : "", key,
                                p[i].x, pm(v, sizeof v, &p[i]));
    note(cx, "%s: %s", what, buf);
}

/* Sub-test: every point of p with lo <= x <= hi has ripples (want = 1) or
 * has none (want = 0), by COH_RIPPLES on the coherence. */
static void check_ripples(claim_ctx *cx, const point *coh, int n, double lo, double hi, int want,
                          const char *label)
{
    int ok = 1, any = 0;
    for (int i = 0; i < n; i++) {
        if (coh[i].x < lo || coh[i].x > hi || coh[i].n == 0)
            continue;
        any = 1;
        ok &= (coh[i].mean >= COH_RIPPLES) == want;
    }
    if (!any)
        lack(cx, label);
    else
        check(cx, ok, "%s", label);
}

/* ---- time series of the runs ---- */

/* Reads column `col` of file `name` (series.csv, observables.csv) of result
 * row r.  Returns 0, or -1 (then *n = 0). */
static int run_column(claim_ctx *cx, long r, const char *name, const char *col, double **t,
                      double **y, size_t *n)
{
    const int fc = sweep_table_col(cx->t, "folder");
    char path[2 * RIPPLES_PATH_MAX], err[256];
    *t = *y = NULL;
    *n = 0;
    if (fc < 0)
        return -1;
    snprintf(path, sizeof path, "%s/%s/%s", cx->dir, cx->t->rows[r][fc], name);
    return series_read_column(path, col, t, y, n, err, sizeof err);
}

/* Wavelengths to ripples per row, W / wavelength, in place (NaN where the
 * row is flat). */
static void to_count(double *y, size_t n, double W)
{
    for (size_t i = 0; i < n; i++)
        y[i] = y[i] > 0 ? W / y[i] : NAN;
}

/* The mean of y over the points with t in [t0, t1] (NaN if none). */
static double window_mean(const double *t, const double *y, size_t n, double t0, double t1)
{
    double s = 0;
    int m = 0;
    for (size_t i = 0; i < n; i++)
        if (t[i] >= t0 && t[i] <= t1 && isfinite(y[i])) {
            s += y[i];
            m++;
        }
    return m ? s / m : NAN;
}

/* The value of y at the last t <= when (NaN if none). */
static double value_at(const double *t, const double *y, size_t n, double when)
{
    double v = NAN;
    for (size_t i = 0; i < n && t[i] <= when; i++)
        v = y[i];
    return v;
}

/* Ok rows of the table whose column fkey equals fval (fkey NULL: all). */
static int row_matches(claim_ctx *cx, long r, const char *fkey, double fval)
{
    if (cx->t->status[r] != RS_OK)
        return 0;
    return !fkey || same_value(cell_num(cx->t, r, sweep_table_col(cx->t, fkey)), fval);
}

/* The h_max growth of a run over its second half against its second
 * quarter, per unit time: 1 for linear growth, near 0 for saturation (a run
 * without growth in its second quarter counts 0; each run's ratio is clamped
 * to [-10, 10]).
 * Averaged over the matching rows; also the mean h_max at T/4, T/2 and T. */
static double growth_ratio(claim_ctx *cx, const char *fkey, double fval, double h[3])
{
    double rs = 0;
    int m = 0;
    h[0] = h[1] = h[2] = 0;
    for (long r = 0; r < cx->t->nrows; r++) {
        double *t, *y;
        size_t n;
        if (!row_matches(cx, r, fkey, fval) || run_column(cx, r, "series.csv", "hmax", &t, &y, &n))
            continue;
        if (n >= 8) {
            const double T = t[n - 1];
            const double hq = value_at(t, y, n, T / 4), hm = value_at(t, y, n, T / 2), he = y[n - 1];
            if (isfinite(hq) && isfinite(hm) && isfinite(he)) {
                /* no early growth at all reads as saturated (0); the
                 * ratio is clamped so that one run cannot swamp the mean */
                const double early = fabs(hm - hq);
                const double q = early > 0 ? (he - hm) / (2.0 * early) : 0.0;
                rs += fmax(-10.0, fmin(10.0, q));
                h[0] += hq;
                h[1] += hm;
                h[2] += he;
                m++;
            }
        }
        free(t);
        free(y);
    }
    if (!m)
        return NAN;
    for (int i = 0; i < 3; i++)
        h[i] /= m;
    return rs / m;
}

/* Ripples per row (W / wavelength, observables.csv) of the matching runs at
 * 0.1 T (*early) and over the last tenth of each run (*late), summed over
 * the runs; returns how many runs were read. */
static int early_late_counts(claim_ctx *cx, double *early, double *late)
{
    int m = 0;
    *early = *late = 0;
    for (long r = 0; r < cx->t->nrows; r++) {
        double *t, *y;
        size_t n;
        if (!row_matches(cx, r, NULL, 0) ||
            run_column(cx, r, "observables.csv", "wavelength", &t, &y, &n) != 0)
            continue;
        if (n > 2) {
            to_count(y, n, cell_num(cx->t, r, sweep_table_col(cx->t, "W")));
            *early += value_at(t, y, n, 0.1 * t[n - 1]);
            *late += window_mean(t, y, n, 0.9 * t[n - 1], t[n - 1]);
            m++;
        }
        free(t);
        free(y);
    }
    return m;
}

/* The complete defects (birth seen, death seen) of every ok run's
 * defects.csv: their branch lengths at birth and life-times, in new arrays
 * of *n (the caller frees both); *runs counts the files read.  Returns 0,
 * or -1 when memory runs out (then nothing is returned). */
static int read_defects(claim_ctx *cx, double **branch, double **life, size_t *n, int *runs)
{
    const int fc = sweep_table_col(cx->t, "folder");
    size_t cap = 0;
    *branch = *life = NULL;
    *n = 0;
    *runs = 0;
    for (long r = 0; fc >= 0 && r < cx->t->nrows; r++) {
        char path[2 * RIPPLES_PATH_MAX], line[512];
        if (cx->t->status[r] != RS_OK)
            continue;
        snprintf(path, sizeof path, "%s/%s/defects.csv", cx->dir, cx->t->rows[r][fc]);
        FILE *f = fopen(path, "r");
        if (!f)
            continue;
        (*runs)++;
        /* track,kind,t_birth,t_death,life,x0,y0,branch0,x,y,born_seen,alive */
        while (fgets(line, sizeof line, f)) {
            char kind[16];
            int track, x0, y0, b0, x, y, seen, alive;
            double tb, td, lf;
            if (sscanf(line, "%d,%15[a-z],%lf,%lf,%lf,%d,%d,%d,%d,%d,%d,%d", &track, kind, &tb, &td,
                       &lf, &x0, &y0, &b0, &x, &y, &seen, &alive) != 12 || !seen || alive)
                continue;
            if (*n == cap) {
                cap = cap ? 2 * cap : 1024;
                double *nb = realloc(*branch, cap * sizeof **branch);
                if (nb)
                    *branch = nb;
                double *nl = nb ? realloc(*life, cap * sizeof **life) : NULL;
                if (nl)
                    *life = nl;
                if (!nb || !nl) {
                    fclose(f);
                    free(*branch);
                    free(*life);
                    *branch = *life = NULL;
                    *n = 0;
                    return -1;
                }
            }
            (*branch)[*n] = b0;
            (*life)[(*n)++] = lf;
        }
        fclose(f);
    }
    return 0;
}

/* ---- the claims' judges ---- */

static void judge_no_growth(claim_ctx *cx)
{
    double h[3];
    const double r = growth_ratio(cx, NULL, 0, h);
    if (!isfinite(r)) {
        lack(cx, "h_max(t)");
        return;
    }
    note(cx, "h_max at T/4, T/2, T: %.3g, %.3g, %.3g", h[0], h[1], h[2]);
    check(cx, h[2] >= 1.5 * h[0], "grows: h_max(T) / h_max(T/4) = %.2f >= 1.5", h[2] / h[0]);
    check(cx, r >= 0.5, "no saturation: late/early growth rate %.2f >= 0.5", r);
}

static void judge_sca_saturation(claim_ctx *cx)
{
    double h[3];
    const double r = growth_ratio(cx, NULL, 0, h);
    double ca = 0, cb = 0, cc = 0, cl, c0, mean = 0;
    int nf = 0;
    for (long i = 0; i < cx->t->nrows; i++) {
        double *t, *y;
        size_t n;
        if (!row_matches(cx, i, NULL, 0))
            continue;
        if (run_column(cx, i, "series.csv", "hmax", &t, &y, &n) == 0) {
            fit_result f;
            if (n > 0 && fit_saturation(t, y, n, 1e7, t[n - 1], &f) == 0 && f.converged) {
                ca += f.a;
                cb += f.b;
                cc += f.c;
                nf++;
            }
            free(t);
            free(y);
        }
        if (run_column(cx, i, "series.csv", "mean", &t, &y, &n) == 0 && n > 0) {
            mean += y[n - 1];
            free(t);
            free(y);
        }
    }
    const int nc = early_late_counts(cx, &c0, &cl);
    if (!isfinite(r) || nc == 0) {
        lack(cx, "h_max(t) and the crest count");
        return;
    }
    note(cx, "h_max at T/4, T/2, T: %.3g, %.3g, %.3g", h[0], h[1], h[2]);
    check(cx, r < 0.5, "saturates: late/early growth rate %.2f < 0.5", r);
    if (nf) {
        ca /= nf;
        cb /= nf;
        cc /= nf;
        mean /= nc;
        check(cx, cc >= 1.33e7 / 3 && cc <= 1.33e7 * 3,
              "fit after t = 1e7: a = %.3g, b = %.3g, c = %.3g within 3x of 1.33e7", ca, cb, cc);
        note(cx, "the paper's a would need h0 = %.3g (a - mean = %.3g); its b is %.3g of these "
             "height units", 230.8 - (ca - mean), ca - mean, cb != 0 ? 377.3 / cb : NAN);
    } else
        check(cx, 0, "fit after t = 1e7: did not converge");
    check(cx, cl / nc <= 1.5, "merges to one ripple: ripples per row %.3g at 0.1 T, %.3g at the end "
          "<= 1.5", c0 / nc, cl / nc);
}

static void judge_sca_delta(claim_ctx *cx)
{
    point coh[MAX_POINTS], den[MAX_POINTS], lam[MAX_POINTS];
    const int n = points(cx, "coherence", "delta", coh, MAX_POINTS);
    points(cx, "sdensity", "delta", den, MAX_POINTS);
    points(cx, "wavelength", "delta", lam, MAX_POINTS);
    note_scan(cx, "coherence", "delta", coh, n);
    note_scan(cx, "density", "delta", den, n);
    check_ripples(cx, coh, n, 0, 6.999, 0, "no ripple below delta 7");
    check_ripples(cx, coh, n, 10, 1e9, 1, "ripples from delta 10");
    const point *d10 = point_at(den, n, 10), *d85 = point_at(den, n, 85);
    if (d10)
        check(cx, d10->mean >= 0.03 && d10->mean <= 0.05, "density at delta 10: %.3g in [0.03, 0.05]",
              d10->mean);
    else
        lack(cx, "density at delta 10");
    if (d85)
        check(cx, d85->mean <= 0.0134, "density at delta 85: %.3g <= 0.0134 (two ripples a row)",
              d85->mean);
    else
        lack(cx, "density at delta 85");
    const point *l10 = point_at(lam, n, 10);
    if (l10 && n > 0 && lam[n - 1].x > 10)
        check(cx, lam[n - 1].mean > l10->mean, "wavelength grows: %.3g at delta 10, %.3g at %g",
              l10->mean, lam[n - 1].mean, lam[n - 1].x);
    else
        lack(cx, "wavelength at delta 10 and above");
}

static void judge_no_delta(claim_ctx *cx)
{
    point den[MAX_POINTS];
    const int n = points(cx, "sdensity", "delta", den, MAX_POINTS);
    note_scan(cx, "density", "delta", den, n);
    if (n < 3) {
        lack(cx, "three delta points");
        return;
    }
    check(cx, den[n - 1].mean > den[0].mean, "density grows with delta: %.3g at %g, %.3g at %g",
          den[0].mean, den[0].x, den[n - 1].mean, den[n - 1].x);
    /* non-linear: the middle point leaves the chord between the ends by more
     * than a fifth of the range */
    const int m = n / 2;
    const double chord = den[0].mean + (den[n - 1].mean - den[0].mean) * (den[m].x - den[0].x) /
                                           (den[n - 1].x - den[0].x);
    double lo = den[0].mean, hi = den[0].mean;
    for (int i = 1; i < n; i++) {
        lo = fmin(lo, den[i].mean);
        hi = fmax(hi, den[i].mean);
    }
    check(cx, fabs(den[m].mean - chord) > 0.2 * (hi - lo),
          "non-linear: delta %g is %.3g off the chord (range %.3g)", den[m].x,
          den[m].mean - chord, hi - lo);
}

static void judge_sca_eps(claim_ctx *cx)
{
    point coh[MAX_POINTS], cr[MAX_POINTS], rel[MAX_POINTS], sg[MAX_POINTS];
    const int n = points(cx, "coherence", "eps", coh, MAX_POINTS);
    points(cx, "count", "eps", cr, MAX_POINTS);
    points(cx, "relief", "eps", rel, MAX_POINTS);
    points(cx, "sigma", "eps", sg, MAX_POINTS);
    note_scan(cx, "coherence", "eps", coh, n);
    note_scan(cx, "ripples per row", "eps", cr, n);
    check_ripples(cx, coh, n, 0, 0, 0, "no ripple at eps 0");
    const point *c01 = point_at(coh, n, 0.1), *r01 = point_at(rel, n, 0.1);
    const point *r05 = point_at(rel, n, 0.5), *n05 = point_at(cr, n, 0.5);
    const point *n18 = point_at(cr, n, 1.8), *s05 = point_at(sg, n, 0.5), *s18 = point_at(sg, n, 1.8);
    if (c01 && r01 && r05)
        check(cx, c01->mean >= 0.5 * COH_RIPPLES && r01->mean < r05->mean,
              "undulations at eps 0.1: coherence %.2f >= %.2f, relief %.3g below %.3g at 0.5",
              c01->mean, 0.5 * COH_RIPPLES, r01->mean, r05->mean);
    else
        lack(cx, "eps 0.1 and 0.5");
    if (n05 && n18) {
        check(cx, n05->mean >= 3.5 && n05->mean <= 6.5, "%.3g ripples at eps 0.5 (5)", n05->mean);
        check(cx, n18->mean >= 9 && n18->mean <= 13, "%.3g ripples at eps 1.8 (11)", n18->mean);
        check(cx, n18->mean > n05->mean, "the count grows from eps 0.5 to 1.8");
    } else
        lack(cx, "crests at eps 0.5 and 1.8");
    if (s05 && s18)
        check(cx, s18->mean > s05->mean, "more asymmetric: sigma %.3g at 0.5, %.3g at 1.8",
              s05->mean, s18->mean);
    else
        lack(cx, "sigma at eps 0.5 and 1.8");
}

static void judge_no_eps(claim_ctx *cx)
{
    point coh[MAX_POINTS], rel[MAX_POINTS], lam[MAX_POINTS];
    const int n = points(cx, "coherence", "eps", coh, MAX_POINTS);
    points(cx, "relief", "eps", rel, MAX_POINTS);
    points(cx, "wavelength", "eps", lam, MAX_POINTS);
    note_scan(cx, "coherence", "eps", coh, n);
    note_scan(cx, "wavelength", "eps", lam, n);
    const point *c0 = point_at(coh, n, 0), *r0 = point_at(rel, n, 0), *r3 = point_at(rel, n, 0.3);
    if (c0 && r0 && r3)
        check(cx, c0->mean >= COH_RIPPLES && r0->mean < r3->mean,
              "small ripples at eps 0: coherence %.2f, relief %.3g below %.3g at 0.3", c0->mean,
              r0->mean, r3->mean);
    else
        lack(cx, "eps 0 and 0.3");
    double lo = INFINITY, hi = 0;
    int m = 0;
    for (int i = 0; i < n; i++)
        if (lam[i].x >= 0.3 && lam[i].n) {
            lo = fmin(lo, lam[i].mean);
            hi = fmax(hi, lam[i].mean);
            m++;
        }
    if (m >= 2)
        check(cx, hi <= 1.25 * lo, "wavelength independent of eps >= 0.3: %.3g to %.3g (<= 1.25x)",
              lo, hi);
    else
        lack(cx, "two eps points >= 0.3");
}

/* The rms roughness of the scan's base point (key = base), for "flat". */
static double base_rough(claim_ctx *cx, const char *key, double base)
{
    point ro[MAX_POINTS];
    const int n = points(cx, "rough", key, ro, MAX_POINTS);
    const point *b = point_at(ro, n, base);
    return b ? b->mean : NAN;
}

/* Sub-test: the points with lo <= x <= hi have no ripple and are flat
 * (want_flat = 1) or irregular (0), by FLAT_FRACTION of the base roughness. */
static void check_surface(claim_ctx *cx, const char *key, double lo, double hi, double rough0,
                          int want_flat, const char *label)
{
    point coh[MAX_POINTS], ro[MAX_POINTS];
    const int n = points(cx, "coherence", key, coh, MAX_POINTS);
    points(cx, "rough", key, ro, MAX_POINTS);
    int ok = 1, any = 0;
    for (int i = 0; i < n; i++) {
        if (coh[i].x < lo || coh[i].x > hi || !coh[i].n)
            continue;
        any = 1;
        const int flat = ro[i].mean < FLAT_FRACTION * rough0;
        ok &= coh[i].mean < COH_RIPPLES && flat == want_flat;
    }
    if (!any || !isfinite(rough0))
        lack(cx, label);
    else
        check(cx, ok, "%s", label);
}

static void judge_sca_D(claim_ctx *cx)
{
    point coh[MAX_POINTS], lam[MAX_POINTS], ro[MAX_POINTS];
    const int n = points(cx, "coherence", "D", coh, MAX_POINTS);
    points(cx, "wavelength", "D", lam, MAX_POINTS);
    points(cx, "rough", "D", ro, MAX_POINTS);
    const double r0 = base_rough(cx, "D", 0.4);
    note_scan(cx, "coherence", "D", coh, n);
    note_scan(cx, "rms roughness", "D", ro, n);
    check_surface(cx, "D", 0, 0.0999, r0, 0, "irregular below D 0.1");
    check_ripples(cx, coh, n, 0.1, 0.5, 1, "ripples for D in [0.1, 0.5]");
    const point *l1 = point_at(lam, n, 0.1), *l5 = point_at(lam, n, 0.5);
    if (!l1)
        l1 = point_at(lam, n, 0.2);
    if (l1 && l5)
        check(cx, l5->mean > l1->mean, "wavelength grows with D: %.3g at %g, %.3g at 0.5", l1->mean,
              l1->x, l5->mean);
    else
        lack(cx, "wavelength at D 0.1-0.2 and 0.5");
    check_surface(cx, "D", 0.5001, 1e9, r0, 1, "flat above D 0.5");
}

static void judge_no_D(claim_ctx *cx)
{
    point coh[MAX_POINTS];
    const int n = points(cx, "coherence", "D", coh, MAX_POINTS);
    note_scan(cx, "coherence", "D", coh, n);
    check_ripples(cx, coh, n, 1.8001, 1e9, 0, "no ripple above D 1.8");
    check_ripples(cx, coh, n, 0, 1.7, 1, "ripples up to D 1.7");
}

static void judge_sca_theta(claim_ctx *cx)
{
    point coh[MAX_POINTS], rel[MAX_POINTS], lam[MAX_POINTS];
    const int n = points(cx, "coherence", "theta_r", coh, MAX_POINTS);
    points(cx, "relief", "theta_r", rel, MAX_POINTS);
    points(cx, "wavelength", "theta_r", lam, MAX_POINTS);
    note_scan(cx, "coherence", "theta_r", coh, n);
    note_scan(cx, "relief", "theta_r", rel, n);
    note_scan(cx, "wavelength", "theta_r", lam, n);
    check_ripples(cx, coh, n, 0, 90, 1, "ripples at every angle");
    if (n < 2) {
        lack(cx, "two angles");
        return;
    }
    const double q = lam[0].mean / lam[n - 1].mean;
    check(cx, q >= 0.8 && q <= 1.25, "equal wavelength: ratio %.2f in [0.8, 1.25]", q);
    check(cx, rel[0].mean < rel[n - 1].mean, "lower at the smaller angle: relief %.3g at %g, %.3g "
          "at %g", rel[0].mean, rel[0].x, rel[n - 1].mean, rel[n - 1].x);
}

/* Sigma(t) of the matching runs: the mean over the last fifth of each run
 * (*late), over its first fifth after t = 0 (*early), and the first t at
 * which it reaches 90 % of its late value (*t90), averaged over the runs.
 * Returns the number of runs read. */
static int sigma_series(claim_ctx *cx, const char *fkey, double fval, double *late, double *early,
                        double *t90)
{
    int m = 0;
    *late = *early = *t90 = 0;
    for (long r = 0; r < cx->t->nrows; r++) {
        double *t, *y;
        size_t n;
        if (!row_matches(cx, r, fkey, fval) || run_column(cx, r, "observables.csv", "sigma", &t, &y, &n))
            continue;
        if (n >= 10) {
            const double T = t[n - 1];
            const double l = window_mean(t, y, n, 0.8 * T, T), e = window_mean(t, y, n, 1e-9, 0.2 * T);
            double tr = T;
            for (size_t i = 1; i < n; i++)
                if (y[i] >= 0.9 * l) {
                    tr = t[i];
                    break;
                }
            if (isfinite(l) && isfinite(e)) {
                *late += l;
                *early += e;
                *t90 += tr;
                m++;
            }
        }
        free(t);
        free(y);
    }
    if (m) {
        *late /= m;
        *early /= m;
        *t90 /= m;
    }
    return m;
}

static void judge_sigma_t(claim_ctx *cx)
{
    const int mc = sweep_table_col(cx->t, "model"), ic = sweep_table_col(cx->t, "index");
    int ns = 0, nn = 0;
    double sl = 0, se = 0, nl = 0;
    if (mc < 0 || ic < 0) {
        lack(cx, "model column");
        return;
    }
    /* one run at a time (sigma_series filters on a numeric column, the model
     * column is text) */
    for (long r = 0; r < cx->t->nrows; r++) {
        double l, e, t90;
        if (cx->t->status[r] != RS_OK ||
            sigma_series(cx, "index", cell_num(cx->t, r, ic), &l, &e, &t90) != 1)
            continue;
        if (strcmp(cx->t->rows[r][mc], "sca") == 0) {
            sl += l;
            se += e;
            ns++;
        } else {
            nl += l;
            nn++;
        }
    }
    if (!ns || !nn) {
        lack(cx, "sigma(t) of both models");
        return;
    }
    sl /= ns;
    se /= ns;
    nl /= nn;
    check(cx, sl >= 1 && sl <= 5, "SCA sigma late %.3g in [1, 5]", sl);
    check(cx, sl > se, "SCA sigma grows: %.3g early, %.3g late", se, sl);
    check(cx, nl >= 0.8 && nl <= 1.25, "NO sigma late %.3g in [0.8, 1.25]", nl);
}

static void judge_sigma_params(claim_ctx *cx)
{
    double l3, e3, t3, l1, e1, t1, la, ea, ta, lb, eb, tb;
    const int a = sigma_series(cx, "eps", 0.3, &l3, &e3, &t3);
    const int b = sigma_series(cx, "eps", 1.0, &l1, &e1, &t1);
    const int c = sigma_series(cx, "theta_r", 30, &la, &ea, &ta);
    const int d = sigma_series(cx, "theta_r", 40, &lb, &eb, &tb);
    if (!a || !b || !c || !d) {
        lack(cx, "sigma(t) at eps 0.3 and 1, theta_r 30 and 40");
        return;
    }
    check(cx, l1 > l3, "larger at eps 1: sigma %.3g at 0.3, %.3g at 1", l3, l1);
    check(cx, t3 < t1, "saturates sooner at eps 0.3: 90 %% reached at t = %.3g, at eps 1 %.3g", t3,
          t1);
    check(cx, fabs(la - lb) <= 0.15 * 0.5 * (la + lb),
          "independent of theta_r: sigma %.3g at 30, %.3g at 40 (within 15 %%)", la, lb);
}

static void judge_kinks(claim_ctx *cx)
{
    double ls = 0, ll = 0, *b0, *life;
    int ns = 0, nl = 0, runs;
    size_t n;
    if (read_defects(cx, &b0, &life, &n, &runs) != 0) {
        lack(cx, "defects.csv (out of memory)");
        return;
    }
    for (size_t i = 0; i < n; i++) {
        if (b0[i] >= 15 && b0[i] <= 35) {
            ls += life[i];
            ns++;
        } else if (b0[i] >= 45 && b0[i] <= 90) {
            ll += life[i];
            nl++;
        }
    }
    free(b0);
    free(life);
    point dd[1];
    const int nd = points(cx, "defect_density", NULL, dd, 1) == 1 && dd[0].n > 0;
    if (!runs || !ns || !nl) {
        note(cx, "%d defects born with a branch of 15-35 cells, %d of 45-90", ns, nl);
        lack(cx, "life-times in both branch classes");
        return;
    }
    ls /= ns;
    ll /= nl;
    note(cx, "%d and %d defects", ns, nl);
    check(cx, ll > ls, "life grows with the branch: %.3g at 15-35 cells, %.3g at 45-90", ls, ll);
    check(cx, ls >= 2.5e5 / 3 && ls <= 2.5e5 * 3, "short branches live %.3g (2.5e5, within 3x)", ls);
    check(cx, ll >= 9.5e5 / 3 && ll <= 9.5e5 * 3, "long branches live %.3g (9.5e5, within 3x)", ll);
    check(cx, nd && dd[0].mean > 0, "defect density at the end %.3g > 0", nd ? dd[0].mean : NAN);
}

static void judge_merging(claim_ctx *cx)
{
    point sp[1];
    double c0, cl;
    if (points(cx, "ripple_speed", NULL, sp, 1) < 1 || !sp[0].n) {
        lack(cx, "ripple drift");
        return;
    }
    const int nc = early_late_counts(cx, &c0, &cl);
    /* ripple_speed is in cells per iteration: per MCS reads better */
    const long r0 = 0;
    const double mcs = cell_num(cx->t, r0, sweep_table_col(cx->t, "W")) *
                       cell_num(cx->t, r0, sweep_table_col(cx->t, "H"));
    check(cx, sp[0].mean > 0, "downwind: drift %.3g cells per MCS > 0", sp[0].mean * mcs);
    if (nc)
        check(cx, cl / nc < 0.7 * (c0 / nc), "ripples merge: ripples per row %.3g at 0.1 T, %.3g at "
              "the end (< 0.7x)", c0 / nc, cl / nc);
    else
        lack(cx, "crest count over time");
}

/* ---- the figures ---- */

/* Writes pl to cx->png and frees it; a failure is noted, never fatal. */
static void figure_write(claim_ctx *cx, plot *pl)
{
    char err[256];
    if (pl && plot_write_png(pl, cx->png, err, sizeof err) != 0)
        fprintf(stderr, "ripples reproduce: %s\n", err);
    plot_free(pl);
}

/* One line per run of column col of file name against t. */
static void figure_runs(claim_ctx *cx, const char *title, const char *name, const char *col,
                        const char *ylabel, int count)
{
    plot *pl = plot_new(800, 560, title, "t (iterations)", ylabel);
    const int mc = sweep_table_col(cx->t, "model"), sc = sweep_table_col(cx->t, "seed");
    for (long r = 0; pl && r < cx->t->nrows; r++) {
        double *t, *y;
        size_t n;
        if (cx->t->status[r] != RS_OK || run_column(cx, r, name, col, &t, &y, &n) != 0)
            continue;
        if (count)
            to_count(y, n, cell_num(cx->t, r, sweep_table_col(cx->t, "W")));
        char label[64];
        snprintf(label, sizeof label, "%s seed %s", mc >= 0 ? cx->t->rows[r][mc] : "",
                 sc >= 0 ? cx->t->rows[r][sc] : "");
        plot_series(pl, label, t, y, NULL, NULL, (int)n, PLOT_LINES);
        free(t);
        free(y);
    }
    figure_write(cx, pl);
}

/* Column col (times scale) against the scan's axis key: the mean and
 * standard error of each point, as one series of pl. */
static void figure_scan(claim_ctx *cx, plot *pl, const char *key, const char *col, double scale,
                        const char *label)
{
    point p[MAX_POINTS];
    double x[MAX_POINTS], y[MAX_POINTS], e[MAX_POINTS];
    const int n = points(cx, col, key, p, MAX_POINTS);
    for (int i = 0; i < n; i++) {
        x[i] = p[i].x;
        y[i] = scale * p[i].mean;
        e[i] = isfinite(p[i].se) ? scale * p[i].se : 0.0;
    }
    plot_series(pl, label, x, y, NULL, e, n, PLOT_LINES | PLOT_POINTS);
}

/* A figure of up to two scanned columns against key, with an optional
 * dashed line at hline (NaN: none). */
static void figure_scan2(claim_ctx *cx, const char *title, const char *key, const char *ylabel,
                         const char *c1, double s1, const char *l1, const char *c2, double s2,
                         const char *l2, double hline)
{
    plot *pl = plot_new(800, 560, title, key, ylabel);
    if (!pl)
        return;
    figure_scan(cx, pl, key, c1, s1, l1);
    if (c2)
        figure_scan(cx, pl, key, c2, s2, l2);
    if (isfinite(hline))
        plot_hline(pl, hline);
    figure_write(cx, pl);
}

static void fig_hmax(claim_ctx *cx)
{
    figure_runs(cx, "h_max(t)", "series.csv", "hmax", "h_max", 0);
}

/* h_max(t) of each run with its fit a - b exp(-t/c) over t >= 1e7 (the
 * window of the paper's Fig. 4 and of claim 2's rule), dashed by sampling. */
static void fig_saturation(claim_ctx *cx)
{
    plot *pl = plot_new(800, 560, "h_max(t) and a - b exp(-t/c) fitted after t = 1e7",
                        "t (iterations)", "h_max");
    const int sc = sweep_table_col(cx->t, "seed");
    for (long r = 0; pl && r < cx->t->nrows; r++) {
        double *t, *y;
        size_t n;
        if (cx->t->status[r] != RS_OK || run_column(cx, r, "series.csv", "hmax", &t, &y, &n) != 0)
            continue;
        char label[64];
        snprintf(label, sizeof label, "seed %s", sc >= 0 ? cx->t->rows[r][sc] : "");
        plot_series(pl, label, t, y, NULL, NULL, (int)n, PLOT_LINES);
        fit_result f;
        if (n > 0 && fit_saturation(t, y, n, 1e7, t[n - 1], &f) == 0 && f.converged) {
            enum { NF = 60 };
            double ft[NF], fy[NF];
            for (int i = 0; i < NF; i++) {
                ft[i] = 1e7 + (t[n - 1] - 1e7) * i / (NF - 1);
                fy[i] = f.a - f.b * exp(-ft[i] / f.c);
            }
            snprintf(label, sizeof label, "fit: a %.3g, b %.3g, c %.3g", f.a, f.b, f.c);
            plot_series(pl, label, ft, fy, NULL, NULL, NF, PLOT_POINTS);
        }
        free(t);
        free(y);
    }
    figure_write(cx, pl);
}

static void fig_sigma(claim_ctx *cx)
{
    figure_runs(cx, "sigma(t)", "observables.csv", "sigma", "sigma", 0);
}

static void fig_count(claim_ctx *cx)
{
    figure_runs(cx, "ripples per row (W / wavelength)", "observables.csv", "wavelength",
                "ripples per row", 1);
}

static void fig_delta(claim_ctx *cx)
{
    figure_scan2(cx, "SCA: wavelength and 100 x coherence vs delta", "delta", "cells",
                 "wavelength", 1, "wavelength", "coherence", 100, "100 x coherence",
                 100 * COH_RIPPLES);
}

static void fig_no_delta(claim_ctx *cx)
{
    figure_scan2(cx, "NO: ripple density (1 / wavelength) vs delta", "delta", "ripples per cell",
                 "sdensity", 1, "density", NULL, 0, NULL, NAN);
}

static void fig_eps(claim_ctx *cx)
{
    figure_scan2(cx, "SCA: ripples per row (W / wavelength) and 10 x coherence vs eps", "eps",
                 "count", "count", 1, "ripples per row", "coherence", 10, "10 x coherence",
                 10 * COH_RIPPLES);
}

static void fig_D(claim_ctx *cx)
{
    figure_scan2(cx, "SCA: coherence (ripples at >= 0.4) and rms roughness vs D", "D",
                 "coherence; height units", "coherence", 1, "coherence", "rough", 1,
                 "rms roughness", COH_RIPPLES);
}

static void fig_theta(claim_ctx *cx)
{
    figure_scan2(cx, "SCA: relief and wavelength / 10 vs theta_r", "theta_r",
                 "height units; cells / 10", "relief", 1, "relief", "wavelength", 0.1,
                 "wavelength / 10", NAN);
}

/* Every complete defect: life-time against the branch length at birth. */
static void fig_kinks(claim_ctx *cx)
{
    plot *pl = plot_new(800, 560, "defect life-time vs branch length at birth",
                        "branch length at birth (cells)", "life-time (iterations)");
    size_t n = 0;
    int runs;
    double *bx = NULL, *ly = NULL;
    if (pl && read_defects(cx, &bx, &ly, &n, &runs) != 0)
        fprintf(stderr, "ripples reproduce: out of memory reading defects.csv\n");
    if (pl) {
        /* the mean life of each 10-cell class of branch length, over the
         * scatter of every defect */
        enum { NB = 12 };
        double bs[NB] = {0}, bn[NB] = {0}, bxm[NB], bym[NB];
        for (size_t i = 0; i < n; i++) {
            const int b = (int)(bx[i] / 10);
            if (b >= 0 && b < NB) {
                bs[b] += ly[i];
                bn[b]++;
            }
        }
        for (int b = 0; b < NB; b++) {
            bxm[b] = 10 * b + 5;
            bym[b] = bn[b] >= 3 ? bs[b] / bn[b] : NAN;
        }
        const double px[2] = {23, 65}, py[2] = {2.5e5, 9.5e5};
        plot_log_y(pl, 1);
        plot_series(pl, "defects", bx, ly, NULL, NULL, (int)n, PLOT_POINTS);
        plot_series(pl, "mean of a 10-cell class", bxm, bym, NULL, NULL, NB, PLOT_LINES | PLOT_POINTS);
        plot_series(pl, "the paper", px, py, NULL, NULL, 2, PLOT_POINTS);
    }
    free(bx);
    free(ly);
    figure_write(cx, pl);
}

/* ---- the table ---- */

static const claim CLAIMS[] = {
    {1, "01-no-growth.ini", "NO: h_max grows without saturating (Fig. 2)",
     "linear growth, no saturation",
     "grows: h_max(T) >= 1.5 h_max(T/4); no saturation: the growth rate over (T/2, T) is at "
     "least half that over (T/4, T/2)",
     {NULL, NULL}, {NULL, NULL}, 2, 1, "iters=1e7", judge_no_growth, fig_hmax},
    {2, "02-sca-saturation.ini", "SCA: merging to one ripple, h_max saturates (Fig. 4)",
     "a = 230.8, b = 377.3, c = 1.33e7",
     "saturates: late/early growth rate (rule 1) < 0.5; a - b exp(-t/c) fitted after t = 1e7 has "
     "c within 3x of 1.33e7; one ripple left: <= 1.5 ripples per row (W / wavelength) over the "
     "last tenth",
     {NULL, NULL}, {NULL, NULL}, 2, 1, "iters=2e7", judge_sca_saturation, fig_saturation},
    {3, "03-sca-delta.ini", "SCA delta scan: threshold 7, density falls with delta",
     "none < 7; 0.04 at 10; 0.006 at 85",
     "no ripple (coherence < 0.4) below delta 7, ripples from 10; density (1 / wavelength) at "
     "10 in [0.03, 0.05]; "
     "at 85 <= 0.0134; wavelength at the largest delta above that at 10",
     {"delta=1,3,5,7,10,15,25,50,85,100", NULL}, {"delta=3,5,10,25,85", NULL}, 3, 1, NULL,
     judge_sca_delta, fig_delta},
    {4, "04-no-delta.ini", "NO delta scan: density grows non-linearly with delta",
     "grows, non-linearly",
     "density (1 / wavelength) at the largest delta above that at the smallest; the middle point "
     "off the chord "
     "between the ends by more than 1/5 of the range",
     {"delta=5,10,15,25,50,85", NULL}, {"delta=5,10,25,50", NULL}, 2, 1, NULL, judge_no_delta, fig_no_delta},
    {5, "05-sca-eps.ini", "SCA eps scan: none at 0, undulations < 0.2, count grows",
     "5 ripples at 0.5, 11 at 1.8",
     "no ripple at eps 0; at 0.1 coherence >= 0.2 and relief below that at 0.5; 3.5-6.5 "
     "ripples a row (W / wavelength) at 0.5, 9-13 at 1.8, more at 1.8; sigma larger at 1.8 "
     "than at 0.5",
     {"eps=0,0.1,0.2,0.3,0.5,1,1.5,1.8,2", NULL}, {"eps=0,0.1,0.5,1.8", NULL}, 3, 1, NULL,
     judge_sca_eps, fig_eps},
    {6, "06-no-eps.ini", "NO eps scan: small ripples at 0, wavelength flat above 0.2",
     "small at 0; larger above 0.2",
     "ripples (coherence >= 0.4) at eps 0 with a relief below that at 0.3; wavelengths at "
     "eps >= 0.3 within a factor 1.25",
     {"eps=0,0.1,0.2,0.3,0.5,1,2", NULL}, {"eps=0,0.3,1", NULL}, 2, 1, NULL, judge_no_eps, NULL},
    {7, "07-sca-D.ini", "SCA D scan: irregular < 0.1, ripples 0.1-0.5, flat > 0.5",
     "wavelength grows with D",
     "below D 0.1 no ripple and roughness >= 1/4 of that at D 0.4; ripples for D in [0.1, 0.5]; "
     "wavelength at 0.5 above that at 0.1 (0.2 if 0.1 is not scanned); above 0.5 no ripple and "
     "roughness < 1/4 of that at 0.4",
     {"D=0.02,0.05,0.1,0.2,0.3,0.4,0.5,0.6,0.8,1", NULL}, {"D=0.05,0.2,0.4,0.5,0.8", NULL}, 3, 1,
     NULL, judge_sca_D, fig_D},
    {8, "08-no-D.ini", "NO: no ripple for D > 1.8", "threshold D = 1.8",
     "no ripple (coherence < 0.4) at the points above D 1.8, ripples at those up to 1.7",
     {"D=0.4,1,1.4,1.6,1.7,1.9,1.99", NULL}, {"D=1,1.6,1.9", NULL}, 2, 1, NULL, judge_no_D, NULL},
    {9, "09-sca-theta.ini", "SCA theta_r 20-40: ripples at all, lower at small angles",
     "h_max/lambda set by theta_r",
     "ripples at every angle; wavelengths at the ends within [0.8, 1.25] of each other; relief "
     "at the smallest angle below that at the largest",
     {"theta_r=20,25,30,35,40", NULL}, {"theta_r=20,30,40", NULL}, 3, 1, NULL, judge_sca_theta, fig_theta},
    {10, "10-sigma-t.ini", "sigma(t): 1 to 5 and growing in SCA, about 1 in NO (Fig. 8)",
     "SCA 1-5; NO ~1",
     "SCA: mean sigma over the last fifth in [1, 5] and above that over the first fifth; NO: "
     "last fifth in [0.8, 1.25]",
     {"model=sca,no", NULL}, {"model=sca,no", NULL}, 2, 1, "iters=1e7", judge_sigma_t, fig_sigma},
    {11, "11-sigma-params.ini", "sigma larger at eps 1 than 0.3, sooner saturated at 0.3, "
     "independent of theta_r", "Fig. 9",
     "late sigma (last fifth) larger at eps 1; sigma reaches 90 % of its late value earlier at "
     "eps 0.3; late sigma at theta_r 30 and 40 within 15 %",
     {"eps=0.3,1", "theta_r=30,40"}, {"eps=0.3,1", "theta_r=30,40"}, 2, 1, "iters=1e7",
     judge_sigma_params, fig_sigma},
    {12, "12-kinks.ini", "kink life-time grows with the branch length at birth",
     "2.5e5 at 23 cells, 9.5e5 at 65",
     "mean life of defects born with a branch of 45-90 cells above that of 15-35; each within 3x "
     "of the paper's; defect density at the end > 0",
     {NULL, NULL}, {NULL, NULL}, 2, 1, "iters=4e6", judge_kinks, fig_kinks},
    {13, "13-merging.ini", "ripples migrate downwind and merge (Figs. 4, 6)",
     "small ripples catch up and merge",
     "mean drift > 0 (downwind); ripples per row (W / wavelength) over the last tenth below 0.7 "
     "of the count at "
     "0.1 T (which ripple is faster is not measured)",
     {NULL, NULL}, {NULL, NULL}, 2, 1, "iters=1e7", judge_merging, fig_count},
};
#define NCLAIMS ((int)(sizeof CLAIMS / sizeof CLAIMS[0]))

/* ---- the command ---- */

typedef struct {
    const char *out;
    const char *scenes;
    const char *sets[MAX_SETS];
    int nsets;
    int quick, force, jobs, seeds, verbose;
    int only[NCLAIMS + 1]; /* only[id] = 1: selected */
    int any_only;
    const char *argv0;
} repro_cli;

static const cli_opt REPRO_OPTS[] = {
    {"quick", 0, CLI_FLAG, NULL, 0, 0, 0,
     "a reduced table: fewer scan points, one seed, shorter runs"},
    {"only", 0, CLI_STR, "ID,...", 0, 0, 0, "only these claims (the ids listed below)"},
    {"jobs", 0, CLI_INT, "N", 1, 4096, 0, "child runs at once (default: one per core)"},
    {"seeds", 0, CLI_INT, "N", 1, 1000, 0,
     "seeds per scan point, for every claim (default: each\n"
     "claim's)"},
    {"out", 0, CLI_STR, "DIR", 0, 0, 0,
     "output folder (default runs/reproduce, runs/reproduce-quick)"},
    {"set", 0, CLI_STR, "KEY=VALUE", 0, 0, 0,
     "a model key for every scene (e.g. flux=A, q0=1): scores a\n"
     "calibration; applied after the scene's own keys; repeatable"},
    {"scenes", 0, CLI_STR, "DIR", 0, 0, 0,
     "the scene files (default data/paper, else beside the binary)"},
    {"force", 0, CLI_FLAG, NULL, 0, 0, 0,
     "a different table into DIR: each claim's old sweep is moved\n"
     "aside (ripples sweep --force), nothing is deleted"},
    {"verbose", 0, CLI_FLAG, NULL, 0, 0, 0, "the sweeps' own progress lines"},
    {"help", 'h', CLI_FLAG, NULL, 0, 0, 0, "this text"},
    {NULL, 0, 0, NULL, 0, 0, 0, NULL},
};

static void usage_reproduce(FILE *f)
{
    fprintf(f,
            "usage: ripples reproduce [--quick] [--only ID,...] [--jobs N] [--seeds N]\n"
            "                         [--out DIR] [--set KEY=VALUE]... [--scenes DIR]\n"
            "                         [--force] [--verbose]\n"
            "\n"
            "Runs a scene for each claim of Caps & Vandewalle (2001) through the sweep\n"
            "machinery (parallel child runs, resumable, results.csv), measures it with the\n"
            "project's observables and judges it by the rule written beside the claim:\n"
            "reproduced (every sub-test holds), partly (some do) or not reproduced.  Prints\n"
            "the table and writes DIR/reproduction.md and DIR/reproduction.csv.  Rerunning\n"
            "the same command resumes; the claims already run are judged again from their\n"
            "runs.\n"
            "\n"
            "options:\n");
    cli_print_options(f, REPRO_OPTS, 19);
    fprintf(f,
            "\n"
            "claims:\n");
    for (int i = 0; i < NCLAIMS; i++)
        config_print_wrapped(f, CLAIMS[i].claim, fprintf(f, "  %2d  ", CLAIMS[i].id), 6, 80);
    fprintf(f,
            "\n"
            "exit status: 0 every selected claim measured, 1 a claim's runs failed or are\n"
            "missing, 2 bad input, 130 interrupted (rerun to resume).\n");
}

static const cli_spec REPRO_SPEC = {"ripples reproduce", REPRO_OPTS, 0, NULL, usage_reproduce};

/* Contract in reproduce.h. */
const cli_spec *reproduce_cli_spec(void)
{
    return &REPRO_SPEC;
}

/* Marks the claims of the comma-separated list (ids 1..NCLAIMS) in c.
 * Returns 0, or -1 after printing a message. */
static int parse_only(repro_cli *c, const char *list)
{
    static const cli_opt id = {"only", 0, CLI_INT, NULL, 1, NCLAIMS, 0, NULL};
    char buf[256], err[160];
    snprintf(buf, sizeof buf, "%s", list);
    for (char *tok = strtok(buf, ","); tok; tok = strtok(NULL, ",")) {
        cli_item it;
        if (cli_convert(&id, tok, &it, err, sizeof err) != 0) {
            fprintf(stderr, "ripples reproduce: --only: '%s' is not a claim id (1-%d)\n", tok,
                    NCLAIMS);
            return -1;
        }
        c->only[it.i] = 1;
        c->any_only = 1;
    }
    return 0;
}

/* Checks one --set pair: KEY=VALUE with a known key and a valid value.
 * Returns 0, or -1 after printing a message. */
static int check_set(const char *kv)
{
    const char *eq = strchr(kv, '=');
    char key[64];
    ripples_params p;
    char err[256];
    if (!eq || (size_t)(eq - kv) >= sizeof key) {
        fprintf(stderr, "ripples reproduce: --set '%s': expected KEY=VALUE\n", kv);
        return -1;
    }
    snprintf(key, sizeof key, "%.*s", (int)(eq - kv), kv);
    params_defaults(&p);
    if (config_set(&p, key, eq + 1, err, sizeof err) != 0) {
        fprintf(stderr, "ripples reproduce: --set %s: %s\n", kv, err);
        return -1;
    }
    return 0;
}

/* Parses argv into *c; returns 0, 1 for --help (printed), -1 on bad input
 * (reported: every bad value). */
static int parse_cli(repro_cli *c, int argc, char **argv)
{
    cli_args a;
    int rc = cli_parse(&REPRO_SPEC, argc, argv, &a);
    int bad = rc != CLI_GO;
    for (int i = 0; rc == CLI_GO && i < a.n; i++) {
        const cli_item *it = &a.item[i];
        if (cli_is(it, "quick"))
            c->quick = 1;
        else if (cli_is(it, "force"))
            c->force = 1;
        else if (cli_is(it, "verbose"))
            c->verbose = 1;
        else if (cli_is(it, "only"))
            bad |= parse_only(c, it->arg) != 0;
        else if (cli_is(it, "jobs"))
            c->jobs = it->i;
        else if (cli_is(it, "seeds"))
            c->seeds = it->i;
        else if (cli_is(it, "out"))
            c->out = it->arg;
        else if (cli_is(it, "scenes"))
            c->scenes = it->arg;
        else if (cli_is(it, "set")) {
            if (check_set(it->arg) != 0)
                bad = 1;
            else if (c->nsets == MAX_SETS) {
                fprintf(stderr, "ripples reproduce: at most %d --set\n", MAX_SETS);
                bad = 1;
            } else
                c->sets[c->nsets++] = it->arg;
        }
    }
    cli_free(&a); /* the values point into argv */
    return rc == CLI_HELP ? 1 : bad ? -1 : 0;
}

/* The scenes folder: --scenes, else data/paper under the working directory,
 * else data/paper beside the binary (its folder, or its parent's). */
static int find_scenes(const repro_cli *c, char *buf, size_t n)
{
    char probe[2 * RIPPLES_PATH_MAX];
    if (c->scenes) {
        snprintf(buf, n, "%s", c->scenes);
        snprintf(probe, sizeof probe, "%s/%s", buf, CLAIMS[0].scene);
        return fs_exists(probe) ? 0 : -1;
    }
    snprintf(buf, n, "data/paper");
    snprintf(probe, sizeof probe, "%s/%s", buf, CLAIMS[0].scene);
    if (fs_exists(probe))
        return 0;
    char exe[RIPPLES_PATH_MAX / 2];
    const ssize_t len = readlink("/proc/self/exe", exe, sizeof exe - 1);
    if (len <= 0)
        return -1;
    exe[len] = '\0';
    for (int up = 0; up < 2; up++) {
        char *slash = strrchr(exe, '/');
        if (!slash)
            return -1;
        *slash = '\0';
        snprintf(buf, n, "%s/data/paper", exe);
        snprintf(probe, sizeof probe, "%s/%s", buf, CLAIMS[0].scene);
        if (fs_exists(probe))
            return 0;
    }
    return -1;
}

/* Runs claim k's sweep into dir (resuming it).  Returns sweep_main's status. */
static int run_claim(const repro_cli *c, const claim *k, const char *scenes, const char *dir)
{
    const char *args[2 * MAX_SETS + 40];
    char scene[2 * RIPPLES_PATH_MAX], seeds[16], jobs[16];
    char quick[256];
    int n = 0;
    snprintf(scene, sizeof scene, "%s/%s", scenes, k->scene);
    args[n++] = "--out";
    args[n++] = dir;
    args[n++] = "--config";
    args[n++] = scene;
    char *qs = NULL;
    if (c->quick && k->quick) { /* the quick table's own keys, before the user's */
        snprintf(quick, sizeof quick, "%s", k->quick);
        for (char *tok = strtok_r(quick, ",", &qs); tok; tok = strtok_r(NULL, ",", &qs)) {
            args[n++] = "--set";
            args[n++] = tok;
        }
    }
    for (int i = 0; i < c->nsets; i++) {
        args[n++] = "--set";
        args[n++] = c->sets[i];
    }
    const char *const *grid = c->quick ? k->grid_quick : k->grid;
    for (int g = 0; g < 2; g++)
        if (grid[g]) {
            args[n++] = "--grid";
            args[n++] = grid[g];
        }
    snprintf(seeds, sizeof seeds, "%d", c->seeds ? c->seeds : c->quick ? k->seeds_quick : k->seeds);
    args[n++] = "--seeds";
    args[n++] = seeds;
    if (c->jobs) {
        snprintf(jobs, sizeof jobs, "%d", c->jobs);
        args[n++] = "--jobs";
        args[n++] = jobs;
        args[n++] = "--threads-per-run";
        args[n++] = "1";
    }
    if (c->force)
        args[n++] = "--force";
    if (!c->verbose)
        args[n++] = "--quiet";
    args[n] = NULL;
    return sweep_main(n, (char **)args, c->argv0);
}

/* Judges claim k from its sweep folder and draws its figure into png; fills
 * cx.  Returns its verdict. */
static verdict judge_claim(const claim *k, const char *dir, const char *png, claim_ctx *cx)
{
    char path[2 * RIPPLES_PATH_MAX], err[512];
    sweep_def d;
    sweep_table t;
    memset(cx, 0, sizeof *cx);
    cx->dir = dir;
    snprintf(path, sizeof path, "%s/sweep.ini", dir);
    if (sweep_def_read(&d, path, err, sizeof err) != 0) {
        snprintf(cx->measured, sizeof cx->measured, "not run (%s)", err);
        return V_NONE;
    }
    if (sweep_collect(&d, dir, &t, err, sizeof err) != 0) {
        snprintf(cx->measured, sizeof cx->measured, "cannot read the results (%s)", err);
        sweep_def_free(&d);
        return V_NONE;
    }
    long ok = 0;
    for (long r = 0; r < t.nrows; r++)
        ok += t.status[r] == RS_OK;
    cx->t = &t;
    if (ok < t.nrows)
        note(cx, "%ld of %ld runs ok", ok, t.nrows);
    if (ok) {
        k->judge(cx);
        if (k->figure) {
            cx->png = png;
            k->figure(cx);
        }
    }
    cx->t = NULL;
    if (ok < t.nrows)
        cx->missing = 1;
    sweep_table_free(&t);
    sweep_def_free(&d);
    if (cx->total == 0)
        return V_NONE;
    return cx->pass == cx->total ? V_YES : cx->pass ? V_PARTLY : V_NO;
}

/* Writes the report files of the judged claims. */
static int write_report(const repro_cli *c, const char *scenes, const int *sel, const verdict *v,
                        claim_ctx *cx, double wall)
{
    char path[RIPPLES_PATH_MAX + 32], err[512];
    afile md, csv;
    snprintf(path, sizeof path, "%s/reproduction.md", c->out);
    if (afile_open(&md, path, err, sizeof err) != 0) {
        fprintf(stderr, "ripples reproduce: %s\n", err);
        return -1;
    }
    snprintf(path, sizeof path, "%s/reproduction.csv", c->out);
    if (afile_open(&csv, path, err, sizeof err) != 0) {
        afile_abort(&md);
        fprintf(stderr, "ripples reproduce: %s\n", err);
        return -1;
    }
    int nyes = 0, npart = 0, nno = 0, nnone = 0, npass = 0, ntests = 0;
    fprintf(md.f, "# Reproduction of Caps & Vandewalle (2001)%s\n\n", c->quick ? ", quick table" : "");
    fprintf(md.f, "Command: `ripples reproduce%s", c->quick ? " --quick" : "");
    for (int i = 0; i < c->nsets; i++)
        fprintf(md.f, " --set %s", c->sets[i]);
    if (c->seeds)
        fprintf(md.f, " --seeds %d", c->seeds);
    fprintf(md.f, "` (scenes in `%s`), %.0f s of wall time in this invocation.\n\n", scenes, wall);
    fprintf(md.f, "| id | claim | paper | measured | verdict |\n|---|---|---|---|---|\n");
    fprintf(csv.f, "id,verdict,score,passed,tests,measured\n");
    for (int i = 0; i < NCLAIMS; i++) {
        if (!sel[i])
            continue;
        const claim *k = &CLAIMS[i];
        nyes += v[i] == V_YES;
        npart += v[i] == V_PARTLY;
        nno += v[i] == V_NO;
        nnone += v[i] == V_NONE;
        npass += cx[i].pass;
        ntests += cx[i].total;
        fprintf(md.f, "| %d | %s | %s | %s | %s |\n", k->id, k->claim, k->paper, cx[i].measured,
                verdict_name(v[i]));
        fprintf(csv.f, "%d,%s,%.1f,%d,%d,\"", k->id, verdict_name(v[i]),
                v[i] == V_YES ? 1.0 : v[i] == V_PARTLY ? 0.5 : 0.0, cx[i].pass, cx[i].total);
        for (const char *s = cx[i].measured; *s; s++)
            fputs(*s == '"' ? "\"\"" : (char[]){*s, 0}, csv.f);
        fprintf(csv.f, "\"\n");
    }
    fprintf(md.f, "\nScore: %d reproduced, %d partly, %d not reproduced, %d without data "
            "(%.1f points, partly = 1/2); %d of %d sub-tests hold.\n\n", nyes, npart, nno, nnone,
            nyes + 0.5 * npart, npass, ntests);
    fprintf(md.f, "## The rules, stated before the runs\n\n"
            "Ripples are present when the cross-wind coherence (the correlation of h(x, y) and "
            "h(x, y + %d), docs/observables.md) averaged over the seeds is at least %.2g; a "
            "surface without ripples is flat when its rms roughness is below %.2g of the scan's "
            "base point.  Each sub-test below is printed with its values and [yes] or [no].\n\n",
            8, COH_RIPPLES, FLAT_FRACTION);
    for (int i = 0; i < NCLAIMS; i++)
        if (sel[i])
            fprintf(md.f, "%d. %s%s\n", CLAIMS[i].id, CLAIMS[i].rule,
                    CLAIMS[i].figure ? " (figure beside this file)" : "");
    if (afile_commit(&md, err, sizeof err) != 0 || afile_commit(&csv, err, sizeof err) != 0) {
        fprintf(stderr, "ripples reproduce: %s\n", err);
        return -1;
    }
    printf("score: %d reproduced, %d partly, %d not reproduced, %d without data; %d of %d "
           "sub-tests hold\n", nyes, npart, nno, nnone, npass, ntests);
    return 0;
}

int reproduce_main(int argc, char **argv, const char *argv0)
{
    repro_cli c;
    memset(&c, 0, sizeof c);
    c.argv0 = argv0;
    const int pr = parse_cli(&c, argc, argv);
    if (pr != 0)
        return pr > 0 ? 0 : 2;
    if (!c.out)
        c.out = c.quick ? "runs/reproduce-quick" : "runs/reproduce";
    char scenes[RIPPLES_PATH_MAX], err[512];
    if (find_scenes(&c, scenes, sizeof scenes) != 0) {
        fprintf(stderr, "ripples reproduce: cannot find the scene files (%s): run from the "
                "source tree or give --scenes DIR\n", c.scenes ? c.scenes : "data/paper");
        return 2;
    }
    if (fs_mkdir_parents(c.out, err, sizeof err) != 0) {
        fprintf(stderr, "ripples reproduce: %s\n", err);
        return 2;
    }
    int sel[NCLAIMS];
    verdict v[NCLAIMS];
    static claim_ctx cx[NCLAIMS];
    int status = 0;
    const double t0 = wall_seconds();
    for (int i = 0; i < NCLAIMS; i++) {
        sel[i] = !c.any_only || c.only[CLAIMS[i].id];
        v[i] = V_NONE;
        memset(&cx[i], 0, sizeof cx[i]);
    }
    for (int i = 0; i < NCLAIMS; i++) {
        if (!sel[i])
            continue;
        const claim *k = &CLAIMS[i];
        char dir[RIPPLES_PATH_MAX + 16];
        snprintf(dir, sizeof dir, "%s/c%02d", c.out, k->id);
        fprintf(stderr, "claim %2d: %s ...\n", k->id, k->claim);
        const int rc = run_claim(&c, k, scenes, dir);
        if (rc == 130)
            return 130;
        if (rc == 2) {
            fprintf(stderr, "ripples reproduce: claim %d: the sweep in %s was refused (see above); "
                    "--force moves an older table aside, or choose another --out\n", k->id, dir);
            return 2;
        }
        if (rc != 0)
            status = 1;
        char png[RIPPLES_PATH_MAX + 32];
        snprintf(png, sizeof png, "%s/fig-%02d.png", c.out, k->id);
        v[i] = judge_claim(k, dir, png, &cx[i]);
        if (cx[i].missing)
            status = 1;
        printf("%2d | %s | %s | %s | %s\n", k->id, k->claim, k->paper, cx[i].measured,
               verdict_name(v[i]));
        fflush(stdout);
    }
    if (write_report(&c, scenes, sel, v, cx, wall_seconds() - t0) != 0)
        return 1;
    printf("report: %s/reproduction.md\n", c.out);
    return status;
}
