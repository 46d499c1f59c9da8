/* scheme_sync.c - the synchronous (coupled-map-lattice) scheme.
 *
 * One step, as the numpy peers update their lattices:
 *   1. saltation of every site at once from the old heights h: each row y is
 *      copied to the scratch lattice g, then every site x of the row (in
 *      increasing x) lifts q(s) off g(x) and lands it on g(k0), g(k0+1),
 *      its slope s taken from the old row of h.  Saltation never leaves its
 *      row, so rows are independent: OpenMP over rows, no races;
 *   2. creep of every site at once from the post-saltation heights g:
 *      h = g + 2 D (K g - g), K the NO-weighted mean of the 8 neighbours.  The
 *      factor 2: each site's own rule moves D w (g_j - g_i) across each of its
 *      8 bonds, and each bond is acted on from both ends in one step, just as a
 *      sequential MCS relaxes each bond twice on average.  Contiguous row loops
 *      (the periodic ends apart) that the compiler vectorises;
 *   3. SCA: the whole lattice is relaxed by the cascade (cascade_relax_all:
 *      every site queued in raster order, FIFO), so no bond is unstable after a
 *      step.
 * A step counts W*H iterations (1 MCS).  Every row's result depends on the old
 * state alone and each row is written by one thread in a fixed order, so the
 * lattice is identical for any thread count; no random numbers are drawn.
 * The explicit creep is unstable above D = 3/4 (SYNC_D_MAX in scheme.h).
 */
#include "scheme.h"

#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#ifdef _OPENMP
#include <omp.h>
#endif

/* Manifest: g [H * stride] double, the post-saltation heights of a step
 * (double even in a float build: the step computes in double and rounds to
 * height_t once, when creep stores the new heights). */
struct sync_state {
    double *g;
};

int sync_init(sim *s)
{
    struct sync_state *S = calloc(1, sizeof *S);
    if (!S) {
        snprintf(s->err, sizeof s->err, "sync scheme: out of memory");
        return -1;
    }
    s->syn = S;
    S->g = calloc_lines((size_t)s->L.stride * (size_t)s->L.H * sizeof(double));
    if (!S->g) {
        snprintf(s->err, sizeof s->err, "sync scheme: out of memory");
        return -1;
    }
    return 0;
}

void sync_free(sim *s)
{
    if (!s->syn)
        return;
    free(s->syn->g);
    free(s->syn);
    s->syn = NULL;
}

/* Step 1 on row y: g row = h row after every site of it saltated from h. */
static inline void salt_row(const lattice *L, const model_coeffs *c, double *g, int y,
                            const int fast)
{
    const int W = L->W;
    const height_t *h = L->h + (ptrdiff_t)y * L->stride;
    double *o = g + (ptrdiff_t)y * L->stride;
    for (int x = 0; x < W; x++)  /* widening copy (a memcpy for double heights) */
        o[x] = h[x];
    for (int x = 0; x < W; x++) {
        double q, f;
        const int k0 = model_saltation(c, W, x, 0.5 * ((double)h[L->xp[x]] - h[L->xm[x]]), &q,
                                       &f, fast);
        o[x] -= q;
        o[k0] += q * (1.0 - f);
        o[L->xp[k0]] += q * f;
    }
}

/* The creep update of site x from rows r (its own), u (y+1) and d (y-1) of g,
 * with left and right columns xl, xr: g + 2 (D/6 edges + D/12 diagonals - D g),
 * i.e. g + 2 D (K g - g).  e = D/6, di = D/12 (model_coeffs). */
static inline double creep_site(const double *r, const double *u, const double *d, int x,
                                int xl, int xr, double e, double di, double D)
{
    const double edge = r[xl] + r[xr] + u[x] + d[x];
    const double diag = u[xl] + u[xr] + d[xl] + d[xr];
    return r[x] + 2.0 * (e * edge + di * diag - D * r[x]);
}

/* Step 2 on row y: h row = g + 2 D (K g - g); the periodic ends apart, a
 * contiguous loop that vectorises; the store rounds to height_t. */
static void creep_row(const lattice *L, const model_coeffs *c, const double *g, int y)
{
    const int W = L->W;
    const ptrdiff_t st = L->stride;
    const double *r = g + (ptrdiff_t)y * st;
    const double *u = g + (ptrdiff_t)L->yp[y] * st;
    const double *d = g + (ptrdiff_t)L->ym[y] * st;
    height_t *h = L->h + (ptrdiff_t)y * st;
    const double e = c->c_edge, di = c->c_diag, D = c->D;
    h[0] = creep_site(r, u, d, 0, W - 1, 1, e, di, D);
    for (int x = 1; x < W - 1; x++)
        h[x] = creep_site(r, u, d, x, x - 1, x + 1, e, di, D);
    h[W - 1] = creep_site(r, u, d, W - 1, W - 2, 0, e, di, D);
}

/* Steps 1 and 2 over the whole lattice for one tanh.  The saltation rows
 * poll the stop flag; a stop seen there skips the rest of the step, creep
 * included, so the heights stay those before the step (saltation writes g
 * only).  Returns 0, or SIM_STOPPED. */
RIPPLES_HOT_INLINE int sync_step_k(sim *s, const int fast)
{
    const lattice *L = &s->L;
    const model_coeffs *c = &s->c;
    double *g = s->syn->g;
    const int H = L->H;
    int cut = 0;
#ifdef _OPENMP
#pragma omp parallel num_threads(sim_team_size(s))
#endif
    {
#ifdef _OPENMP
#pragma omp for schedule(static)
#endif
        for (int y = 0; y < H; y++) {
            if (scheme_stopping(c)) {
#ifdef _OPENMP
#pragma omp atomic write
#endif
                cut = 1;
                continue;
            }
            salt_row(L, c, g, y, fast);
        }
        /* the implicit barrier of the omp for: creep reads rows y +- 1 of g,
         * and every thread reads the same `cut` */
        int skip;
#ifdef _OPENMP
#pragma omp atomic read
#endif
        skip = cut;
        if (!skip) {
#ifdef _OPENMP
#pragma omp for schedule(static)
#endif
            for (int y = 0; y < H; y++)
                creep_row(L, c, g, y);
        }
    }
    return cut ? SIM_STOPPED : 0;
}

int sync_advance(sim *s, uint64_t t_stop, uint64_t t_end)
{
    const uint64_t mcs = (uint64_t)s->L.W * (uint64_t)s->L.H;
    while (s->t < t_stop) {
        if ((s->c.fast_tanh ? sync_step_k(s, 1) : sync_step_k(s, 0)) != 0)
            return SIM_STOPPED; /* the step undone: s->t stays */
        const int relaxed = s->c.sca ? cascade_relax_all(&s->wl, &s->L, &s->c, &s->topples) : 0;
        if (relaxed == CASCADE_STOPPED) {
            s->t = t_end - s->t < mcs ? t_end : s->t + mcs;
            return sim_outcome(s, relaxed, s->t);
        } else if (relaxed != 0) {
            char why[96];
            snprintf(s->err, sizeof s->err,
                     "avalanche relaxation after the sync step at iteration %llu %s",
                     (unsigned long long)s->t, cascade_outcome_text(relaxed, &s->c, why, sizeof why));
            s->t = t_end - s->t < mcs ? t_end : s->t + mcs;
            return -1;
        }
        /* the step that would cross t_end counts as the iterations left */
        s->t = t_end - s->t < mcs ? t_end : s->t + mcs;
    }
    return 0;
}
