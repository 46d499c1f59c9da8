/* observe.c - whole-lattice observables (see observe.h). */
#include "observe.h"

#include <math.h>

void observe(const lattice *L, observables *o)
{
    double hmax = -HUGE_VAL, hmin = HUGE_VAL;
    double sum = 0.0, comp = 0.0;  /* Kahan sum over row sums: mass drift is a test */
    int finite = 1;
    for (int y = 0; y < L->H; y++) {
        const height_t *r = lat_at(L, 0, y);
        double rs = 0.0, rmax = -HUGE_VAL, rmin = HUGE_VAL;
        for (int x = 0; x < L->W; x++) {
            rs += r[x];
            rmax = r[x] > rmax ? r[x] : rmax;
            rmin = r[x] < rmin ? r[x] : rmin;
        }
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
    for (int y = 0; y < L->H; y++) {
        const height_t *r = lat_at(L, 0, y);
        double rss = 0.0;
        for (int x = 0; x < L->W; x++)
            rss += (r[x] - mean) * (r[x] - mean);
        ss += rss;
    }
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
