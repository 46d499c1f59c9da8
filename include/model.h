/* model.h - the rules of one iteration of the NO and SCA models.
 *
 * This is the "app" half of the engine (SPPARKS' split): what one site update
 * does to the lattice, exactly as ../shared/MODEL.md defines it.  Which site is
 * updated, in which order and on which thread is the schemes' business
 * (scheme.h); the avalanche cascade that SCA runs after each update is in
 * cascade.h.  The rule is static inline so that every scheme compiles it into
 * its own hot loop.
 */
#ifndef RIPPLES_MODEL_H
#define RIPPLES_MODEL_H

#include <math.h>
#include <stdint.h>

#include "lattice.h"
#include "params.h"

/* Coefficients derived once from the parameters. */
typedef struct {
    double delta, eps, q0;
    double c_edge, c_diag;  /* D/6 and D/12: creep weight times D */
    double tan_r;           /* tan(theta_r) */
    double thresh;          /* tan(theta_r) + tau: a bond steeper than this topples */
    int sca;                /* 1: run the avalanche cascade after each update */
    uint64_t max_topples;   /* bound on one cascade (blow-up guard) */
} model_coeffs;

/* Fills *c from the model parameters of *p. */
void model_coeffs_init(model_coeffs *c, const ripples_params *p);

/* Sites an update changed: the schemes hand them to the cascade. */
typedef struct {
    int n;
    int32_t x[11], y[11];
} touched_sites;

/* Applies steps 1-3 of MODEL.md (slope, saltation with split landing, creep) at
 * site (x, y).  If `touched` is non-NULL it receives the sites the update
 * changed (the site, its two landing cells, its 8 neighbours), in that order,
 * for the avalanche cascade.  Mass is conserved up to round-off. */
static inline void model_update(const lattice *L, const model_coeffs *c, int x, int y,
                                touched_sites *touched)
{
    const ptrdiff_t st = L->stride;
    double *r = L->h + (ptrdiff_t)y * st;
    double *ru = L->h + (ptrdiff_t)L->yp[y] * st;
    double *rd = L->h + (ptrdiff_t)L->ym[y] * st;
    const int xl = L->xm[x], xr = L->xp[x];

    /* 1-2. slope and saltation */
    const double s = 0.5 * (r[xr] - r[xl]);
    const double T = tanh(s);
    const double q = c->q0 * (1.0 + c->eps - T);
    const double l = c->delta * (1.0 + T);
    const double xland = (double)x + l;
    const double kf = floor(xland);
    const double f = xland - kf;
    int64_t k = (int64_t)kf;
    if (k >= L->W) {        /* one subtraction unless the jump exceeds W */
        k -= L->W;
        if (k >= L->W)
            k %= L->W;
    }
    const int k0 = (int)k, k1 = L->xp[k0];
    r[x] -= q;
    r[k0] += q * (1.0 - f);
    r[k1] += q * f;

    /* 3. creep: all 8 fluxes from the same hc; neighbours pay what the site gains */
    const double hc = r[x];
    const double ce = c->c_edge, cd = c->c_diag;
    double F, gain = 0.0;
    F = ce * (r[xr] - hc);  r[xr] -= F;  gain += F;
    F = ce * (r[xl] - hc);  r[xl] -= F;  gain += F;
    F = ce * (ru[x] - hc);  ru[x] -= F;  gain += F;
    F = ce * (rd[x] - hc);  rd[x] -= F;  gain += F;
    F = cd * (ru[xr] - hc); ru[xr] -= F; gain += F;
    F = cd * (ru[xl] - hc); ru[xl] -= F; gain += F;
    F = cd * (rd[xr] - hc); rd[xr] -= F; gain += F;
    F = cd * (rd[xl] - hc); rd[xl] -= F; gain += F;
    r[x] = hc + gain;

    if (touched) {
        const int yu = L->yp[y], yd = L->ym[y];
        const int32_t tx[11] = {x, k0, k1, xr, xl, x, x, xr, xl, xr, xl};
        const int32_t ty[11] = {y, y, y, y, y, yu, yd, yu, yu, yd, yd};
        for (int i = 0; i < 11; i++) {
            touched->x[i] = tx[i];
            touched->y[i] = ty[i];
        }
        touched->n = 11;
    }
}

#endif
