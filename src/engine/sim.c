/* sim.c - initial state and dispatch to the chosen scheme. */
#include "scheme.h"

#include <stdio.h>
#include <string.h>
#ifdef _OPENMP
#include <omp.h>
#endif

#include "observe.h"

int sim_init(sim *s, const ripples_params *p, const double *init)
{
    return sim_init_stop(s, p, init, NULL);
}

int sim_outcome(sim *s, int outcome, uint64_t t)
{
    char why[96];
    if (outcome == 0)
        return 0;
    if (outcome == SIM_STOPPED || outcome == CASCADE_STOPPED) {
        s->unstable |= outcome == CASCADE_STOPPED;
        return SIM_STOPPED;
    }
    snprintf(s->err, sizeof s->err, "avalanche cascade at iteration %llu %s",
             (unsigned long long)t, cascade_outcome_text(outcome, &s->c, why, sizeof why));
    return -1;
}

int sim_init_stop(sim *s, const ripples_params *p, const double *init,
                  const atomic_int *stop)
{
    memset(s, 0, sizeof *s);
    s->p = p;
    s->nthreads = 1;
#ifdef _OPENMP
    if (p->scheme != SCHEME_SERIAL)
        s->nthreads = p->threads > 0 ? p->threads : omp_get_max_threads();
#endif
    model_coeffs_init(&s->c, p);
    s->c.stop = stop;
    if (lattice_init(&s->L, p->W, p->H) != 0) {
        snprintf(s->err, sizeof s->err, "cannot allocate a %d x %d lattice", p->W, p->H);
        return -1;
    }
    if (worklist_init(&s->wl, (size_t)p->W * (size_t)p->H) != 0) {
        snprintf(s->err, sizeof s->err, "out of memory for the avalanche worklist");
        sim_free(s);
        return -1;
    }
    if (init) {
        lattice_import(&s->L, init);
    } else {
        rng_t r;
        rng_derive(&r, p->seed, STREAM_INIT, 0);
        for (int y = 0; y < p->H; y++) {
            if (scheme_stopping(&s->c)) { /* a lattice of 10^8 sites takes seconds */
                sim_free(s);
                return SIM_STOPPED;
            }
            for (int x = 0; x < p->W; x++)
                *lat_at(&s->L, x, y) = (height_t)(p->h0 + p->noise * rng_uniform(&r));
        }
    }
    const int relaxed = s->c.sca ? cascade_relax_all(&s->wl, &s->L, &s->c, &s->relax_topples) : 0;
    if (relaxed == CASCADE_STOPPED) {
        s->unstable = 1; /* the driver sees the flag and saves this state */
    } else if (relaxed != 0) {
        char why[96];
        snprintf(s->err, sizeof s->err, "the initial relaxation %s",
                 cascade_outcome_text(relaxed, &s->c, why, sizeof why));
        sim_free(s);
        return SIM_BLOWUP;
    }
    rng_derive(&s->rng, p->seed, STREAM_SERIAL, 0);
    if (p->scheme == SCHEME_COLOURED && coloured_init(s) != 0) {
        sim_free(s);
        return -1;
    }
    if (p->scheme == SCHEME_SYNC && sync_init(s) != 0) {
        sim_free(s);
        return -1;
    }
    observables ob;
    observe(&s->L, &ob);
    s->relief0 = ob.relief;
    return 0;
}

void sim_set_threads(sim *s, int n)
{
    s->active_threads = n;
}

void sim_observe(const sim *s, observables *o)
{
    observe_team(&s->L, sim_team_size(s), o);
}

void sim_export(const sim *s, double *dense)
{
    lattice_export_team(&s->L, dense, sim_team_size(s));
}

int sim_advance(sim *s, uint64_t t_stop, uint64_t t_end)
{
    if (t_stop > t_end)
        t_stop = t_end;
    if (t_stop <= s->t)
        return 0;
    if (s->col)
        return coloured_advance(s, t_stop, t_end);
    if (s->syn)
        return sync_advance(s, t_stop, t_end);
    return serial_advance(s, t_stop);
}

void sim_free(sim *s)
{
    if (s->col)
        coloured_free(s);
    if (s->syn)
        sync_free(s);
    worklist_free(&s->wl);
    lattice_free(&s->L);
}

const char *sim_scheme_name(scheme_kind k)
{
    return k == SCHEME_SERIAL ? "serial" : k == SCHEME_COLOURED ? "coloured" : "sync";
}

double sim_relief_bound(const sim *s, uint64_t t)
{
    const ripples_params *p = s->p;
    const double n = (double)p->W * (double)p->H;
    return 10.0 * (n * s->relief0 + 2.0 * s->c.q_max * (double)t) + 1.0;
}
