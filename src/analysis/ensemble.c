/* ensemble.c - ensemble members and their statistics (contracts in ensemble.h). */
#include "ensemble.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>

#include "analysis.h"
#include "observe.h"
#include "scheme.h"
#include "timer.h"

double ens_mean_wavenumber(const lattice *L)
{
    const int W = L->W, K = W / 2;
    double num = 0, den = 0;
    for (int k = 1; k <= K; k++) {
        double pk = 0;
        for (int y = 0; y < L->H; y++) {
            const height_t *r = lat_at(L, 0, y);
            double re = 0, im = 0;
            for (int x = 0; x < W; x++) {
                const double a = 2 * 3.14159265358979323846 * k * x / W;
                re += r[x] * cos(a);
                im -= r[x] * sin(a);
            }
            pk += re * re + im * im;
        }
        num += k * pk;
        den += pk;
    }
    return den > 0 ? num / den : 0;
}

void ens_mean_se(const double *v, int n, int stride, double *mean, double *se)
{
    double m = 0, ss = 0;
    int k = 0;
    for (int i = 0; i < n; i++)
        if (isfinite(v[(size_t)i * (size_t)stride])) {
            m += v[(size_t)i * (size_t)stride];
            k++;
        }
    if (k < 2) {
        *mean = *se = NAN;
        return;
    }
    m /= k;
    for (int i = 0; i < n; i++) {
        const double x = v[(size_t)i * (size_t)stride];
        if (isfinite(x))
            ss += (x - m) * (x - m);
    }
    *mean = m;
    *se = sqrt(ss / (k - 1) / k);
}

double ens_z(double ma, double sa, double mb, double sb)
{
    if (isnan(ma) || isnan(sa) || isnan(mb) || isnan(sb))
        return NAN;
    const double se = sqrt(sa * sa + sb * sb);
    if (se > 0)
        return (mb - ma) / se;
    return mb == ma ? 0.0 : (mb > ma ? INFINITY : -INFINITY);
}

/* The end-of-run measurements that need the dense heights. */
static int measure_end(const sim *s, ens_obs *o, double *spectrum, ens_defect_fn defects, void *ctx)
{
    const int W = s->L.W, H = s->L.H;
    double *h = malloc((size_t)W * (size_t)H * sizeof *h);
    if (!h)
        return -1;
    lattice_export(&s->L, h);
    observables ob;
    observe(&s->L, &ob);
    o->wavenumber = ens_mean_wavenumber(&s->L);
    o->wavelength = analysis_wavelength(h, W, H, NULL);
    double sm = NAN;
    if (analysis_sigma(h, W, H, 0.5 * ob.rough, &sm, NULL, NULL) != 0)
        sm = NAN;
    o->sigma = sm;
    o->defects = defects ? defects(h, W, H, ctx) : NAN;
    int rc = 0;
    if (spectrum) {
        rc = analysis_spectrum_x(h, W, H, spectrum);
        double sum = 0;
        spectrum[0] = 0;
        for (int k = 1; k <= W / 2; k++)
            sum += spectrum[k];
        for (int k = 1; k <= W / 2; k++)
            spectrum[k] = sum > 0 ? spectrum[k] / sum : 0;
    }
    free(h);
    return rc;
}

int ens_member(const ripples_params *p, ens_obs *o, double *spectrum, ens_defect_fn defects,
               void *ctx, char *err, size_t errlen)
{
    sim s;
    if (sim_init(&s, p, NULL) != 0) {
        snprintf(err, errlen, "%s", s.err);
        return -1;
    }
    observables ob;
    observe(&s.L, &ob);
    const double mass0 = ob.mass;
    o->seconds = 0;
    for (int i = 0; i < ENS_NTIME; i++) {
        const double w0 = wall_seconds();
        const int rc = sim_advance(&s, p->iters * (uint64_t)(i + 1) / ENS_NTIME, p->iters);
        o->seconds += wall_seconds() - w0;
        observe(&s.L, &ob);
        if (rc != 0 || !ob.finite) {
            snprintf(err, errlen, "%s", rc ? s.err : "non-finite heights");
            sim_free(&s);
            return -1;
        }
        o->relief[i] = ob.relief;
        o->hmax[i] = ob.hmax;
    }
    o->iters_done = (double)s.t;
    o->topples_per_iter = s.t ? (double)s.topples / (double)s.t : 0;
    o->mass_drift = fabs(ob.mass - mass0) / ((double)p->W * p->H);
    const int rc = measure_end(&s, o, spectrum, defects, ctx);
    sim_free(&s);
    if (rc != 0)
        snprintf(err, errlen, "out of memory measuring the final lattice");
    return rc;
}
