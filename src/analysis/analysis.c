/* analysis.c - ripple observables (see analysis.h, docs/observables.md). */
#include "analysis.h"

#include <math.h>
#include <stdint.h>
#include <stdlib.h>

#include <gsl/gsl_errno.h>
#include <gsl/gsl_fft_real.h>

#include "periodic.h"

/* 1: crests_all tests every cell with the full crest test, and smooths
 * cell by cell, and analysis_sigma_density refines each trough for both of
 * its crests; the reference that tests/test_crests_row.c compiles this file
 * with.  0: the cells that cannot start a crest are skipped by two compares
 * first, the smoothing runs on SSE2 pairs where there is SSE2, and a trough
 * is refined once: the same crests and the same sigma. */
#ifndef ANALYSIS_PLAIN_SCAN
#define ANALYSIS_PLAIN_SCAN 0
#endif
#if !ANALYSIS_PLAIN_SCAN && defined(__SSE2__)
#include <emmintrin.h>
#define ANALYSIS_SSE2 1
#endif

int analysis_spectrum_x(const double *h, int W, int H, double *power)
{
    if (!h || !power || W < 2 || H < 1)
        return -1;
    const int nk = W / 2 + 1;
    double *buf = malloc((size_t)W * sizeof *buf);
    gsl_fft_real_wavetable *wt = gsl_fft_real_wavetable_alloc((size_t)W);
    gsl_fft_real_workspace *ws = gsl_fft_real_workspace_alloc((size_t)W);
    int rc = 0;
    if (!buf || !wt || !ws) {
        rc = -1;
        goto done;
    }
    for (int k = 0; k < nk; k++)
        power[k] = 0.0;
    for (int y = 0; y < H; y++) {
        const double *r = h + (size_t)y * (size_t)W;
        double m = 0.0;
        for (int x = 0; x < W; x++)
            m += r[x];
        m /= W;
        for (int x = 0; x < W; x++)
            buf[x] = r[x] - m;
        if (gsl_fft_real_transform(buf, 1, (size_t)W, wt, ws) != GSL_SUCCESS) {
            rc = -1;
            goto done;
        }
        /* half-complex layout: buf[0] = F_0, buf[2k-1] = Re F_k, buf[2k] = Im F_k,
         * and for even W buf[W-1] = F_{W/2} (real). */
        power[0] += buf[0] * buf[0];
        for (int k = 1; k < nk; k++) {
            if (2 * k == W) {
                power[k] += buf[W - 1] * buf[W - 1];
            } else {
                double re = buf[2 * k - 1], im = buf[2 * k];
                power[k] += re * re + im * im;
            }
        }
    }
    const double norm = 1.0 / ((double)W * (double)W * (double)H);
    for (int k = 0; k < nk; k++)
        power[k] *= norm;
done:
    gsl_fft_real_workspace_free(ws);
    gsl_fft_real_wavetable_free(wt);
    free(buf);
    return rc;
}

/* Contract in analysis.h.  Two passes (mean, then moments) so that a large
 * mean height (h0) costs no precision. */
double analysis_coherence(const double *h, int W, int H, int lag)
{
    if (!h || W < 1 || H < 2 || lag < 1)
        return 0.0;
    const size_t n = (size_t)W * (size_t)H;
    double mean = 0.0;
    for (size_t i = 0; i < n; i++)
        mean += h[i];
    mean /= (double)n;
    double var = 0.0, cov = 0.0;
    for (int y = 0; y < H; y++) {
        const double *a = h + (size_t)y * (size_t)W;
        const double *b = h + (size_t)((y + lag) % H) * (size_t)W;
        for (int x = 0; x < W; x++) {
            const double u = a[x] - mean, v = b[x] - mean;
            var += u * u;
            cov += u * v;
        }
    }
    return var > 0.0 ? cov / var : 0.0;
}

double analysis_wavelength(const double *h, int W, int H, double *kpeak)
{
    if (kpeak)
        *kpeak = 0.0;
    if (!h || W < 2 || H < 1)
        return 0.0;
    const int nk = W / 2 + 1;
    double *p = malloc((size_t)nk * sizeof *p);
    if (!p || analysis_spectrum_x(h, W, H, p) != 0) {
        free(p);
        return 0.0;
    }
    const double lambda = analysis_wavelength_of(p, h, W, H, kpeak);
    free(p);
    return lambda;
}

/* Contract in analysis.h. */
double analysis_wavelength_of(const double *p, const double *h, int W, int H, double *kpeak)
{
    if (kpeak)
        *kpeak = 0.0;
    if (!p || !h || W < 2 || H < 1)
        return 0.0;
    const int nk = W / 2 + 1;
    double msq = 0.0;
    for (size_t i = 0; i < (size_t)W * (size_t)H; i++)
        msq += h[i] * h[i];
    msq /= (double)W * (double)H;
    int k0 = 1;
    for (int k = 2; k < nk; k++)
        if (p[k] > p[k0])
            k0 = k;
    if (nk < 2 || !(p[k0] > 1e-24 * (1.0 + msq)))
        return 0.0;
    double k = k0;
    int km = k0 - 1, kp = k0 + 1;
    if (kp > W / 2)
        kp = W - kp; /* the spectrum of a real row is symmetric: P(k) = P(W - k) */
    if (km >= 1) {
        /* neighbours are floored at 1e-12 of the peak so that round-off
         * power next to an exact bin (a pure integer-k wave) gives d = 0 */
        const double fl = 1e-12 * p[k0];
        double a = log(p[km] > fl ? p[km] : fl), b = log(p[k0]);
        double c = log(p[kp] > fl ? p[kp] : fl);
        double den = a - 2.0 * b + c;
        if (den < 0.0) {
            double d = 0.5 * (a - c) / den;
            d = d > 0.5 ? 0.5 : d < -0.5 ? -0.5 : d;
            k += d;
        }
    }
    if (kpeak)
        *kpeak = k;
    return W / k;
}

/* The periodic neighbours of i in [0, W): a compare, not wrap()'s division,
 * in the crest scans that step through a row one cell at a time. */
static inline int dec(int i, int W)
{
    return i == 0 ? W - 1 : i - 1;
}

static inline int inc(int i, int W)
{
    return i == W - 1 ? 0 : i + 1;
}

/* s[x] = (row[x - 1] + 2 row[x] + row[x + 1]) / 4 for 0 < x < W - 1, the sums
 * in that order (in SSE2 pairs: the same operations on each element). */
static void smooth_inner(const double *row, int W, double *s)
{
    int x = 1;
#ifdef ANALYSIS_SSE2
    const __m128d two = _mm_set1_pd(2.0), quarter = _mm_set1_pd(0.25);
    for (; x + 2 <= W - 1; x += 2) {
        const __m128d l = _mm_loadu_pd(row + x - 1), c = _mm_loadu_pd(row + x);
        const __m128d r = _mm_loadu_pd(row + x + 1);
        _mm_storeu_pd(s + x, _mm_mul_pd(quarter, _mm_add_pd(_mm_add_pd(l, _mm_mul_pd(two, c)), r)));
    }
#endif
    for (; x < W - 1; x++)
        s[x] = 0.25 * (row[x - 1] + 2.0 * row[x] + row[x + 1]);
}

#if !ANALYSIS_PLAIN_SCAN
/* 1 when one side of the peak pk reaches prominence min_prom: walking from
 * cell i in direction dir (+1, -1; periodic) over at most `steps` cells, a
 * cell v with pk - v >= min_prom comes before any cell above pk.  The walk
 * goes in runs that stop at the seam, so that a cell costs no wrap test. */
static int prominent_side(const double *s, int W, double pk, double min_prom, int i, int dir,
                          int steps)
{
    while (steps > 0) {
        /* cells to the seam in this direction, i included */
        const int run = dir > 0 ? W - i : i + 1, n = run < steps ? run : steps;
        for (int k = 0; k < n; k++, i += dir) {
            const double v = s[i];
            if (v > pk)
                return 0;
            if (pk - v >= min_prom)
                return 1;
        }
        steps -= n;
        i = dir > 0 ? 0 : W - 1;
    }
    return 0;
}
#endif

/* The crest test of cell x of the smoothed row s (crests_all): when x starts
 * a maximum (or a plateau that is one) of prominence >= min_prom, appends the
 * raw row's argmax within one cell of its middle to xs[*n]. */
static void crest_at(const double *row, const double *s, int W, double min_prom, int x,
                     int *xs, int *n)
{
    if (!(s[x] > s[dec(x, W)]))
        return;
    int j = x, len = 1; /* plateau x .. j (periodic) */
    while (len < W && s[inc(j, W)] == s[j]) {
        j = inc(j, W);
        len++;
    }
    if (!(s[inc(j, W)] < s[j]))
        return; /* a step up, not a maximum */
    /* The prominence pk - max(minl, minr) is min(pk - minl, pk - minr)
     * exactly (rounding is monotone), and each side's pk - min only
     * grows along its walk: so a side is settled as soon as it reaches
     * min_prom, and the other side is walked only if the first one
     * reached it.  The same crests as walking both sides to their ends,
     * without the full-row walks of the tallest peaks. */
    const double pk = s[x];
#if ANALYSIS_PLAIN_SCAN
    double minl = pk, minr = pk;
    for (int i = dec(x, W), step = 0;
         !(pk - minl >= min_prom) && step < W - len && !(s[i] > pk); i = dec(i, W), step++)
        minl = s[i] < minl ? s[i] : minl;
    if (!(pk - minl >= min_prom))
        return;
    for (int i = inc(j, W), step = 0;
         !(pk - minr >= min_prom) && step < W - len && !(s[i] > pk); i = inc(i, W), step++)
        minr = s[i] < minr ? s[i] : minr;
    if (!(pk - minr >= min_prom))
        return;
#else
    /* The same walks without their running minimum: pk - min(m, v) is
     * max(pk - m, pk - v) exactly, so a side reaches min_prom at the first
     * cell v with pk - v >= min_prom (a NaN cell is skipped by both), and
     * each cell is tested on its own, with no chain through the minimum. */
    if (!(pk - pk >= min_prom)) {
        if (!prominent_side(s, W, pk, min_prom, dec(x, W), -1, W - len) ||
            !prominent_side(s, W, pk, min_prom, inc(j, W), 1, W - len))
            return;
    }
#endif
    int mid = wrap(x + (len - 1) / 2, W);
    int best = mid;
    for (int d = -1; d <= 1; d++) {
        int c = wrap_near(mid + d, W);
        if (row[c] > row[best])
            best = c;
    }
    xs[(*n)++] = best;
}

/* Crest detection into xs (all of them: xs must hold W/2 + 1), using s (W
 * doubles) as scratch.  Returns the count.  An inner cell x can start a
 * maximum only if s[x] > s[x - 1] and s[x + 1] <= s[x] (it falls or stays
 * level after it): the cells that fail these two compares are the ones
 * crest_at returns from without a crest, so skipping them finds the same
 * crests. */
static int crests_all(const double *row, int W, double min_prom, int *xs, double *s)
{
    /* the seam cells apart, so that the inner loop has no wrap test */
    s[0] = 0.25 * (row[W - 1] + 2.0 * row[0] + row[1]);
    smooth_inner(row, W, s);
    s[W - 1] = 0.25 * (row[W - 2] + 2.0 * row[W - 1] + row[0]);
    int n = 0;
    crest_at(row, s, W, min_prom, 0, xs, &n);
#ifdef ANALYSIS_SSE2
    /* the two compares on SSE2 pairs into a mask of 64 cells, whose set
     * bits are then visited in order: the same cells as the loop below,
     * without a branch per cell that noise makes a coin toss */
    for (int x0 = 1; x0 < W - 1; x0 += 64) {
        const int m = W - 1 - x0 < 64 ? W - 1 - x0 : 64;
        uint64_t bits = 0;
        int k = 0;
        for (; k + 2 <= m; k += 2) {
            const __m128d c = _mm_loadu_pd(s + x0 + k);
            const __m128d up = _mm_cmpgt_pd(c, _mm_loadu_pd(s + x0 + k - 1));
            const __m128d down = _mm_cmple_pd(_mm_loadu_pd(s + x0 + k + 1), c);
            bits |= (uint64_t)_mm_movemask_pd(_mm_and_pd(up, down)) << k;
        }
        for (; k < m; k++) {
            const int x = x0 + k;
            bits |= (uint64_t)(s[x] > s[x - 1] && s[x + 1] <= s[x]) << k;
        }
        for (; bits; bits &= bits - 1)
            crest_at(row, s, W, min_prom, x0 + __builtin_ctzll(bits), xs, &n);
    }
#else
    for (int x = 1; x < W - 1; x++)
        if (ANALYSIS_PLAIN_SCAN || (s[x] > s[x - 1] && s[x + 1] <= s[x]))
            crest_at(row, s, W, min_prom, x, xs, &n);
#endif
    crest_at(row, s, W, min_prom, W - 1, xs, &n);
    /* sort (insertion; n is small) and drop duplicates */
    for (int i = 1; i < n; i++) {
        int v = xs[i], k = i - 1;
        while (k >= 0 && xs[k] > v) {
            xs[k + 1] = xs[k];
            k--;
        }
        xs[k + 1] = v;
    }
    int m = 0;
    for (int i = 0; i < n; i++)
        if (m == 0 || xs[i] != xs[m - 1])
            xs[m++] = xs[i];
    return m;
}

int analysis_crests_row_into(const double *row, int W, double min_prominence, int *xs,
                             double *scratch)
{
    return row && W >= 3 && xs && scratch ? crests_all(row, W, min_prominence, xs, scratch) : -1;
}

int analysis_crests_row(const double *row, int W, double min_prominence, int *xs, int max)
{
    if (!row || W < 3 || max < 0 || (!xs && max > 0))
        return -1;
    int *all = malloc(((size_t)W / 2 + 1) * sizeof *all);
    double *s = malloc((size_t)W * sizeof *s);
    if (!all || !s) {
        free(all);
        free(s);
        return -1;
    }
    int n = crests_all(row, W, min_prominence, all, s);
    for (int i = 0; i < n && i < max; i++)
        xs[i] = all[i];
    free(all);
    free(s);
    return n;
}

/* Sub-cell position of the extremum at cell c of the periodic row
 * (sign = +1: maximum, -1: minimum), as an offset in [-1/2, 1/2] from c.
 * Two local models of g = sign * row are fitted:
 *   parabola through c-1, c, c+1; its misfit is the error of its predictions
 *     at c-2 and c+2;
 *   corner: a line through c-2, c-1 and a line through c+1, c+2; its misfit
 *     is the error of both lines' predictions at c;
 * the vertex of the better-fitting one is used (parabola on ties; W < 5 or a
 * degenerate model: the other one, or 0). */
static double refine(const double *row, int W, int c, double sign)
{
    double a = sign * row[wrap_near(c - 1, W)], b = sign * row[c],
           d = sign * row[wrap_near(c + 1, W)];
    double A = 0.5 * (a + d) - b, B = 0.5 * (d - a); /* parabola b + B t + A t^2 */
    int par_ok = A < 0.0;
    double tp = par_ok ? -B / (2.0 * A) : 0.0;
    if (W < 5)
        return par_ok ? (tp > 0.5 ? 0.5 : tp < -0.5 ? -0.5 : tp) : 0.0;
    double a2 = sign * row[wrap_near(c - 2, W)], d2 = sign * row[wrap_near(c + 2, W)];
    double res_p = par_ok ? fabs(b - 2.0 * B + 4.0 * A - a2) + fabs(b + 2.0 * B + 4.0 * A - d2)
                          : HUGE_VAL;
    double sl = a - a2, sr = d2 - d; /* left and right flank slopes */
    int cor_ok = sl > sr;
    double tc = cor_ok ? (d - a - sr - sl) / (sl - sr) : 0.0;
    double res_c = cor_ok ? fabs(a + sl - b) + fabs(d - sr - b) : HUGE_VAL;
    double t = 0.0;
    if (par_ok && res_p <= res_c)
        t = tp;
    else if (cor_ok)
        t = tc;
    return t > 0.5 ? 0.5 : t < -0.5 ? -0.5 : t;
}

/* argmin of row over the cells strictly between lo and hi going up in x
 * (periodic; hi may be <= lo, then it wraps; lo == hi: all cells but lo).
 * Returns -1 when the range is empty. */
static int argmin_between(const double *row, int W, int lo, int hi)
{
    int span = wrap(hi - lo, W);
    if (span == 0)
        span = W;
    int best = -1;
#if ANALYSIS_PLAIN_SCAN
    for (int i = 1, x = inc(lo, W); i < span; i++, x = inc(x, W))
        if (best < 0 || row[x] < row[best])
            best = x;
#else
    /* the same first minimum, its value kept in a register (not loaded
     * again through the index that the last compare chose), in the two
     * runs on either side of the seam */
    if (span < 2)
        return -1;
    const int first = inc(lo, W), end = first + span - 1; /* cells first .. end - 1, mod W */
    double bv = row[first];
    best = first;
    for (int x = first + 1; x < (end < W ? end : W); x++)
        if (row[x] < bv)
            bv = row[x], best = x;
    for (int x = 0; x < end - W; x++)
        if (row[x] < bv)
            bv = row[x], best = x;
#endif
    return best;
}

int analysis_sigma_density(const double *h, int W, int H, double min_prominence, double *mean,
                           double *sd, int *nripples, double *density)
{
    if (density)
        *density = -1.0;
    if (mean)
        *mean = 0.0;
    if (sd)
        *sd = 0.0;
    if (nripples)
        *nripples = 0;
    if (!h || W < 3 || H < 1)
        return -1;
    int *xs = malloc(((size_t)W / 2 + 1) * sizeof *xs);
    int *tr = malloc(((size_t)W / 2 + 1) * sizeof *tr);
    double *pt = malloc(((size_t)W / 2 + 1) * sizeof *pt);
    double *s = malloc((size_t)W * sizeof *s);
    if (!xs || !tr || !pt || !s) {
        free(xs);
        free(tr);
        free(pt);
        free(s);
        return -1;
    }
    long n = 0;
    double m = 0.0, m2 = 0.0; /* Welford */
    double total = 0.0;       /* crests, summed as analysis_crest_density sums them */
    for (int y = 0; y < H; y++) {
        const double *r = h + (size_t)y * (size_t)W;
        int nc = crests_all(r, W, min_prominence, xs, s);
        total += nc;
        /* tr[i]: the trough between crests i and i + 1, the downwind trough
         * of crest i and the upwind one of crest i + 1 (one search each) */
        /* pt[i]: its refined position, shared by both crests (the plain
         * scan refines it for each, the same value) */
        for (int i = 0; i < nc; i++) {
            tr[i] = argmin_between(r, W, xs[i], xs[(i + 1) % nc]);
            if (!ANALYSIS_PLAIN_SCAN && tr[i] >= 0)
                pt[i] = tr[i] + refine(r, W, tr[i], -1.0);
        }
        for (int i = 0; i < nc; i++) {
            int c = xs[i];
            const int iu = (i + nc - 1) % nc;
            int tu = tr[iu];
            int td = tr[i];
            if (tu < 0 || td < 0)
                continue;
            double pc = c + refine(r, W, c, 1.0);
            double pu = ANALYSIS_PLAIN_SCAN ? tu + refine(r, W, tu, -1.0) : pt[iu];
            double pd = ANALYSIS_PLAIN_SCAN ? td + refine(r, W, td, -1.0) : pt[i];
            double xsd = pc - pu, xld = pd - pc;
            if (tu > c)
                xsd += W; /* the upwind trough lies across the periodic seam */
            if (td < c)
                xld += W;
            if (!(xsd > 0.0) || !(xld > 0.0))
                continue;
            double v = xsd / xld;
            n++;
            double dm = v - m;
            m += dm / (double)n;
            m2 += dm * (v - m);
        }
    }
    free(xs);
    free(tr);
    free(pt);
    free(s);
    if (density)
        *density = total / ((double)H * (double)W);
    if (n == 0)
        return -1;
    if (mean)
        *mean = m;
    if (sd)
        *sd = n > 1 ? sqrt(m2 / (double)(n - 1)) : 0.0;
    if (nripples)
        *nripples = n > 2147483647L ? 2147483647 : (int)n;
    return 0;
}

int analysis_sigma(const double *h, int W, int H, double min_prominence,
                   double *mean, double *sd, int *nripples)
{
    return analysis_sigma_density(h, W, H, min_prominence, mean, sd, nripples, NULL);
}

double analysis_crest_density(const double *h, int W, int H, double min_prominence)
{
    if (!h || W < 3 || H < 1)
        return -1.0;
    int *xs = malloc(((size_t)W / 2 + 1) * sizeof *xs);
    double *s = malloc((size_t)W * sizeof *s);
    if (!xs || !s) {
        free(xs);
        free(s);
        return -1.0;
    }
    double total = 0.0;
    for (int y = 0; y < H; y++)
        total += crests_all(h + (size_t)y * (size_t)W, W, min_prominence, xs, s);
    free(xs);
    free(s);
    return total / ((double)H * (double)W);
}
