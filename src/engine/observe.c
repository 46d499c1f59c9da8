/* observe.c - whole-lattice observables (see observe.h). */
#include "observe.h"

#include <math.h>

/* The row scans keep OBS_LANES partial sums (and minima, maxima) side by
 * side: element x goes to lane x % OBS_LANES, the lanes are combined in
 * lane order, the last W % OBS_LANES elements are added after.  The order of
 * the additions is then fixed by this source, not by the compiler, so the
 * result is the same in every build (SSE2, AVX, any -O), and the lane loop
 * is one that gcc -O2 vectorises as it stands, where a single running sum
 * is a chain of dependent adds that no compiler may reorder without
 * -ffast-math. */
#define OBS_LANES 8

/* Sum, maximum and minimum of r[0..n-1], in the fixed order above. */
static void row_stats(const height_t *r, int n, double *sum, double *rmax, double *rmin)
{
    double s[OBS_LANES], mx[OBS_LANES], mn[OBS_LANES];
    for (int k = 0; k < OBS_LANES; k++) {
        s[k] = 0.0;
        mx[k] = -HUGE_VAL;
        mn[k] = HUGE_VAL;
    }
    int x = 0;
    for (; x + OBS_LANES <= n; x += OBS_LANES)
        for (int k = 0; k < OBS_LANES; k++) {
            const double v = r[x + k];
            s[k] += v;
            mx[k] = v > mx[k] ? v : mx[k];
            mn[k] = v < mn[k] ? v : mn[k];
        }
    double t = 0.0, hi = -HUGE_VAL, lo = HUGE_VAL;
    for (int k = 0; k < OBS_LANES; k++) {
        t += s[k];
        hi = mx[k] > hi ? mx[k] : hi;
        lo = mn[k] < lo ? mn[k] : lo;
    }
    for (; x < n; x++) {
        const double v = r[x];
        t += v;
        hi = v > hi ? v : hi;
        lo = v < lo ? v : lo;
    }
    *sum = t;
    *rmax = hi;
    *rmin = lo;
}

/* Sum of (r[x] - mean)^2 over x < n, in the same fixed order. */
static double row_sq_dev(const height_t *r, int n, double mean)
{
    double s[OBS_LANES];
    for (int k = 0; k < OBS_LANES; k++)
        s[k] = 0.0;
    int x = 0;
    for (; x + OBS_LANES <= n; x += OBS_LANES)
        for (int k = 0; k < OBS_LANES; k++) {
            const double d = r[x + k] - mean;
            s[k] += d * d;
        }
    double t = 0.0;
    for (int k = 0; k < OBS_LANES; k++)
        t += s[k];
    for (; x < n; x++) {
        const double d = r[x] - mean;
        t += d * d;
    }
    return t;
}

void observe(const lattice *L, observables *o)
{
    double hmax = -HUGE_VAL, hmin = HUGE_VAL;
    double sum = 0.0, comp = 0.0;  /* Kahan sum over row sums: mass drift is a test */
    int finite = 1;
    for (int y = 0; y < L->H; y++) {
        double rs, rmax, rmin;
        row_stats(lat_at(L, 0, y), L->W, &rs, &rmax, &rmin);
        if (!isfinite(rs))
            finite = 0;
        double yk = rs - comp;
        double tk = sum + yk;
        comp = (tk - sum) - yk;
        sum = tk;
        hmax = rmax > hmax ? rmax : hmax;
        hmin = rmin < hmin ? rmin : hmin;
    }
    const double n = (double)L->W * (double)L->H;
    const double mean = sum / n;
    double ss = 0.0;
    for (int y = 0; y < L->H; y++)
        ss += row_sq_dev(lat_at(L, 0, y), L->W, mean);
    o->hmax = hmax;
    o->hmin = hmin;
    o->relief = hmax - hmin;
    o->mass = sum;
    o->mean = mean;
    o->rough = sqrt(ss / n);
    o->finite = finite && isfinite(hmax) && isfinite(hmin);
}

double max_bond_slope(const lattice *L)
{
    double m = 0.0;
    for (int y = 0; y < L->H; y++) {
        const height_t *r = lat_at(L, 0, y);
        const height_t *u = lat_at(L, 0, L->yp[y]);
        for (int x = 0; x < L->W; x++) {
            /* differences in double: exact for float heights, which a float
             * subtraction would not always be */
            double dx = fabs((double)r[L->xp[x]] - r[x]);
            double dy = fabs((double)u[x] - r[x]);
            m = dx > m ? dx : m;
            m = dy > m ? dy : m;
        }
    }
    return m;
}
