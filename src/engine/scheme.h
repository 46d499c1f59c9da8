/* scheme.h - the simulation state and the schemes that advance it.
 *
 * A scheme decides which sites are updated in which order, on which thread,
 * with which random stream; the rules themselves come from model.h and
 * cascade.h, shared by all schemes.
 *   serial   - the reference: one uniformly random site per iteration
 *              (random sequential update), one stream, one thread.
 *   coloured - row bands in two colours; bands of one colour are updated at the
 *              same time, each with its own stream keyed by (seed, phase, band),
 *              so that the result does not depend on the thread count
 *              (docs/parallel.md explains the geometry).
 *   sync     - synchronous (coupled-map-lattice) update: one step saltates and
 *              creeps every site at once from the same old state, then (SCA)
 *              relaxes the whole lattice; a different dynamics, counted as W*H
 *              iterations a step (docs/speed-vs-accuracy.md).
 */
#ifndef RIPPLES_SCHEME_H
#define RIPPLES_SCHEME_H

#include <stddef.h>
#include <stdint.h>

#include "cascade.h"
#include "lattice.h"
#include "model.h"
#include "observe.h"
#include "params.h"
#include "rng.h"

struct coloured;
struct sync_state;

typedef struct {
    const ripples_params *p;
    lattice L;
    model_coeffs c;
    worklist wl;           /* serial cascades; completion of deferred topples */
    rng_t rng;             /* the serial scheme's stream */
    struct coloured *col;  /* coloured scheme state; NULL for serial */
    struct sync_state *syn;/* sync scheme state; NULL otherwise */
    double relief0;        /* relief of the initial state (after SCA's relaxation) */
    uint64_t t;            /* iterations done */
    uint64_t topples;      /* topples done, the initial relaxation excluded */
    uint64_t relax_topples;/* topples of the initial relaxation */
    uint64_t deferred;     /* coloured: deferred sites completed after phases */
    uint64_t phase;        /* coloured: phases done */
    aval_stats aval;       /* SCA: the cascades of the iterations (cascade.h) */
    int unstable;          /* 1: a stop cut a cascade (or a sync step) half-way: the state
                            * is a valid lattice, but bonds may be unstable */
    int nthreads;          /* coloured and sync: the threads of their parallel regions
                            * (p->threads, or OpenMP's count); serial: 1 */
    int active_threads;    /* coloured and sync: threads an advance may use (< 1: all) */
    char err[256];         /* the reason of the last failure */
} sim;

/* sim_advance's return when c.stop was found set: the advance ended early
 * (s->t counts what was begun), s->unstable says whether a cascade was cut. */
#define SIM_STOPPED 1
/* sim_init_stop's return when the initial relaxation blew up (reason in
 * s->err; a run's exit 3), where -1 is any other failure. */
#define SIM_BLOWUP (-2)

/* Iterations between two looks at c->stop in the serial scheme's NO loop,
 * and in its SCA loop, whose cascades poll on their own every CASCADE_POLL
 * topples (the coloured scheme looks between phases only): the
 * SCA loop's bound keeps many cascades just under that from adding up
 * (to at most 64 x 16384 topples between looks) at one test an iteration. */
#define SCHEME_POLL 4096
#define SCHEME_POLL_SCA 64

/* 1 if the stop flag of *c is set. */
static inline int scheme_stopping(const model_coeffs *c)
{
    return c->stop && atomic_load_explicit(c->stop, memory_order_relaxed);
}

/* Stream keys (rng_derive's `a`); coloured phases use a = phase index. */
#define STREAM_SERIAL UINT64_MAX
#define STREAM_INIT (UINT64_MAX - 1)
#define STREAM_SHIFT (UINT64_MAX - 2)

/* Builds the initial state: `init` (W*H heights, row-major) if non-NULL, else
 * h0 + noise * u(x, y) with u from the seed's init stream; SCA then relaxes it.
 * *p must outlive the sim.  Returns 0, or -1 with the reason in s->err. */
int sim_init(sim *s, const ripples_params *p, const double *init);

/* sim_init with a stop flag (NULL: none) that this sim's loops poll, the
 * initial relaxation's included (model.h, c.stop).  A stop during the
 * relaxation still returns 0, with s->unstable = 1; a stop before the
 * initial heights are complete returns SIM_STOPPED, a relaxation past
 * max_topples or max_iter_seconds SIM_BLOWUP (nothing to free after
 * either, as after -1). */
int sim_init_stop(sim *s, const ripples_params *p, const double *init,
                  const atomic_int *stop);

/* Advances the simulation to at least t_stop and at most t_end (the run's last
 * iteration).  The serial scheme stops exactly at t_stop.  The coloured scheme
 * runs whole phases until s->t >= t_stop; only a phase that would cross t_end
 * is shortened to end there.  The phase sequence therefore depends on t_end
 * alone, never on where the driver stops to sample or draw: outputs do not
 * change the simulation.  Returns 0, -1 on a blow-up (reason in s->err), or
 * SIM_STOPPED when the stop flag was set (sim_init_stop). */
int sim_advance(sim *s, uint64_t t_stop, uint64_t t_end);

/* The parallel schemes' advances from here on use at most n of their
 * threads (n < 1: all of them).  Every advance ends on the same state
 * whatever the count (the coloured scheme's bands and streams, the sync
 * scheme's rows): only the time changes, so a caller may hand a core to
 * other work for a while.  The serial scheme ignores it. */
void sim_set_threads(sim *s, int n);

/* The team of the scheme's next parallel region: s->nthreads, or fewer
 * where sim_set_threads asks (1 for the serial scheme). */
static inline int sim_team_size(const sim *s)
{
    const int n = s->active_threads;
    return n >= 1 && n < s->nthreads ? n : s->nthreads;
}

/* observe (observe.h) on the sim's lattice with the scheme's team
 * (observe_team): each thread measures the rows its share of the coloured
 * scheme's bands keeps in its own cache, so that a caller between two
 * advances does not pull the other threads' rows across cores (which they
 * would then have to take back).  The same figures, bit for bit, for any
 * team. */
void sim_observe(const sim *s, observables *o);

/* lattice_export of the sim's lattice with the scheme's team, as
 * sim_observe (lattice_export_team). */
void sim_export(const sim *s, double *dense);

void sim_free(sim *s);

/* The scheme's name as the `scheme` key spells it ("serial", "coloured", "sync"). */
const char *sim_scheme_name(scheme_kind k);

/* An upper bound on the relief at iteration t of a run that is not blowing up.
 * Saltation changes sum |h - mean| by at most 2 q0 (2 + eps) per iteration;
 * creep with D <= 1 is a doubly stochastic map of the deviations and a topple
 * levels two sites, so neither increases it; relief <= sum |h - mean|, and the
 * initial sum is at most W*H*relief0.  Hence relief(t) <= W*H*relief0 +
 * 2 q_max t (q_max: the reading's largest lift, model.h) for the serial and
 * coloured schemes at D <= 1; the bound
 * returned is 10 times that (plus 1), a margin for D in (1, 2) and the sync
 * scheme, where the L1 argument does not hold.  A relief above it is a
 * runaway (e.g. the sync scheme's creep past its stability limit). */
double sim_relief_bound(const sim *s, uint64_t t);

/* Draws the next site of stream *r from the rows [y0, y0 + nr) (mod H) of a
 * W-wide lattice: one 64-bit draw, x = the high 32 bits scaled to [0, W),
 * y = y0 + the low 32 bits scaled to [0, nr), wrapped once (y0 < H, nr <= H).
 * The serial scheme draws with y0 = 0, nr = H; a coloured band with its first
 * row and row count.  Every scheme loop draws through this. */
static inline void scheme_draw_site(rng_t *r, uint32_t W, int y0, uint32_t nr, int H, int *x,
                                    int *y)
{
    const uint64_t bits = rng_next(r);
    *x = (int)rng_below32((uint32_t)(bits >> 32), W);
    const int yy = y0 + (int)rng_below32((uint32_t)bits, nr);
    *y = yy >= H ? yy - H : yy;
}

/* Runs n NO updates (steps 1-3, no cascade) at sites drawn from *rs by
 * scheme_draw_site from the rows [y0, y0 + nr).  Both schemes' NO loops are
 * this one function, so they draw and update identically.
 * Updates go in batches of `batch` (a constant at each call, 1 to
 * NO_BATCH_MAX): the batch's sites are drawn and their slopes' tanh taken
 * first, then the updates are applied in order, each using the tanh taken
 * ahead only if its slope still has the same bits (model_update_pre_k): bit
 * for bit the plain loop (the last n % batch updates), with the tanh off
 * the chain from one update to the next, whatever the batch.  A longer
 * batch overlaps more, but each of its updates is more likely to find its
 * slope changed by one before it (a mispredicted check and a second tanh):
 * on the whole lattice that is rare, in a coloured band of a few rows it
 * is not (NO_BATCH and NO_BAND_BATCH; docs/performance.md).
 * The lattice, coefficients and stream are copied into locals and the state
 * is written back at the end: gcc then keeps them in registers (through the
 * pointers it reloaded the fields and spilled the stream state every
 * iteration).
 * With `poll` (a constant at each call) it looks at the stop flag every
 * SCHEME_POLL updates, before their draws, and returns fewer than n (a
 * multiple of the batch: the updates done, the stream just past them) when it
 * was set; else it returns n.  The coloured scheme does not poll here: a
 * band cut short would leave its phase half done, a state no checkpoint can
 * continue, and a phase is short enough to finish.
 * With pf (NULL for none) it takes a row_prefetch_step every
 * ROW_PREFETCH_EVERY updates (lattice.h). */
/* The batches: NO_BATCH for the serial scheme and for a coloured band of
 * NO_BAND_BATCH_CELLS sites or more, NO_BAND_BATCH for a smaller band. */
#define NO_BATCH_MAX 8
#define NO_BATCH 8
#define NO_BAND_BATCH 4
#define NO_BAND_BATCH_CELLS 2048
RIPPLES_HOT_INLINE uint64_t no_updates_k(const lattice *L, const model_coeffs *c, rng_t *rs,
                                         uint64_t n, int y0, int nr, const int fast,
                                         const int batch, const int poll, row_prefetch *pf)
{
    const lattice Lc = *L;
    const model_coeffs cc = *c;
    const uint32_t W = (uint32_t)Lc.W, unr = (uint32_t)nr;
    const int H = Lc.H;
    rng_t r = *rs;
    uint64_t it = 0;
    for (; it + (uint64_t)batch <= n; it += (uint64_t)batch) {
        /* "< batch": once in every SCHEME_POLL updates (and below, once in
         * every ROW_PREFETCH_EVERY) whether or not the batch divides them */
        if (poll && it % SCHEME_POLL < (uint64_t)batch && scheme_stopping(&cc)) {
            *rs = r;
            return it;
        }
        if (pf && it % ROW_PREFETCH_EVERY < (uint64_t)batch)
            row_prefetch_step(pf);
        int xs[NO_BATCH_MAX], ys[NO_BATCH_MAX];
        uint64_t sb[NO_BATCH_MAX];
        double s[NO_BATCH_MAX], tb[NO_BATCH_MAX];
        for (int j = 0; j < batch; j++) {
            scheme_draw_site(&r, W, y0, unr, H, &xs[j], &ys[j]);
            s[j] = model_slope(&Lc, xs[j], ys[j]);
        }
        for (int j = 0; j < batch; j++) {
            tb[j] = model_tanh(s[j], fast);
            sb[j] = model_bits(s[j]);
        }
        for (int j = 0; j < batch; j++)
            model_update_pre_k(&Lc, &cc, xs[j], ys[j], 1, sb[j], tb[j], NULL, fast);
    }
    for (; it < n; it++) {
        int x, y;
        scheme_draw_site(&r, W, y0, unr, H, &x, &y);
        model_update_k(&Lc, &cc, x, y, NULL, fast);
    }
    *rs = r;
    return n;
}

/* Draws a site as scheme_draw_site does and takes its slope and the
 * slope's tanh: what sca_updates_k computes one iteration ahead. */
RIPPLES_HOT_INLINE void sca_draw_ahead(rng_t *r, const lattice *L, int y0, uint32_t nr, int *x,
                                       int *y, double *s, double *T, const int fast)
{
    scheme_draw_site(r, (uint32_t)L->W, y0, nr, L->H, x, y);
    *s = model_slope(L, *x, *y);
    *T = model_tanh(*s, fast);
}

/* Runs up to n SCA iterations (steps 1-4) at sites drawn from *rs by
 * scheme_draw_site from the rows [y0, y0 + nr), each update's cascade run to
 * completion on worklist *w and recorded in *aval, its topples added to
 * *topples, and sets *done to the iterations done.  Returns 0 (*done = n),
 * or iteration k's cascade_run outcome when it was not 0 (a blow-up, or a
 * stop: *done = k + 1, the lattice mid-cascade and, unless k was the last,
 * the stream one draw further on; nothing reads it after a failure), or,
 * with `poll` (a constant at each call), SIM_STOPPED when the stop flag was
 * found set between iterations (every SCHEME_POLL_SCA iterations, before
 * the next draw: *done = the iterations done, all complete, and the stream
 * just past their draws, so that the state is a valid one to continue;
 * the coloured scheme does not poll here, as no_updates_k says).
 * The next site is drawn, and its slope's tanh taken, before this
 * iteration's cascade runs: the draw uses no lattice state, and the tanh is
 * used only if the slope still has the same bits when its update comes
 * (model_update_pre_k), so the result is bit for bit that of the plain loop,
 * with glibc's tanh computed while the cascade's first serves run.  Both
 * schemes' SCA loops are this one function.  With pf (NULL for none) it
 * takes a row_prefetch_step every ROW_PREFETCH_EVERY iterations. */
RIPPLES_HOT_INLINE int sca_updates_k(const lattice *L, const model_coeffs *c, rng_t *rs,
                                     uint64_t n, int y0, int nr, worklist *w, aval_stats *aval,
                                     uint64_t *topples, uint64_t *done, const int fast,
                                     const int poll, row_prefetch *pf)
{
    rng_t r = *rs;
    uint64_t it = 0, tp = *topples;
    int rc = 0, x = 0, y = 0;
    double s = 0.0, T = 0.0;
    touched_sites ts;
    if (n > 0)
        sca_draw_ahead(&r, L, y0, (uint32_t)nr, &x, &y, &s, &T, fast);
    while (it < n) {
        if (pf && it % ROW_PREFETCH_EVERY == 0)
            row_prefetch_step(pf);
        model_update_pre_k(L, c, x, y, 1, model_bits(s), T, &ts, fast);
        /* the stop is looked for before the next draw, so a stop leaves the
         * stream just past the draws of the iterations done */
        const int stop = poll && (it + 1) % SCHEME_POLL_SCA == 0 && scheme_stopping(c);
        /* quiet: nothing to topple, cascade_run would change nothing */
        const int quiet = cascade_quiet(L, c, &ts);
        if (!quiet)
            worklist_push_all(w, L->flags, ts.i, ts.n);
        if (++it < n && !stop)
            sca_draw_ahead(&r, L, y0, (uint32_t)nr, &x, &y, &s, &T, fast);
        if (quiet) {
            aval_record(aval, 0, 0.0);
        } else {
            const uint64_t n0 = tp;
            const int outcome = cascade_run(w, L, c, &tp);
            aval_record(aval, tp - n0, w->moved);
            if (outcome != 0) {
                rc = outcome;
                break;
            }
        }
        if (stop && it < n) {
            rc = SIM_STOPPED;
            break;
        }
    }
    *rs = r;
    *topples = tp;
    *done = it;
    return rc;
}

/* Turns a cascade or scheme loop outcome of the iteration at t into
 * sim_advance's return: 0; SIM_STOPPED (s->unstable set when a cascade
 * was cut); or -1 with the blow-up's reason in s->err. */
int sim_outcome(sim *s, int outcome, uint64_t t);

/* Scheme internals, called by sim.c only. */
int serial_advance(sim *s, uint64_t t_stop);
int coloured_init(sim *s);
int coloured_advance(sim *s, uint64_t t_stop, uint64_t t_end);
void coloured_free(sim *s);

int sync_init(sim *s);
int sync_advance(sim *s, uint64_t t_stop, uint64_t t_end);
void sync_free(sim *s);

/* The sync scheme's explicit creep is stable for D <= SYNC_D_MAX: one step
 * applies h += 2 D (K h - h), K the creep kernel (edge 1/6, diagonal 1/12),
 * whose symbol (cos kx + cos ky + cos kx cos ky) / 3 is -1/3 at its minimum
 * (k = (pi, 0), (0, pi), (pi, pi)); the amplification 1 - 8 D / 3 leaves
 * [-1, 1] above D = 3/4 (derivation: docs/speed-vs-accuracy.md). */
#define SYNC_D_MAX 0.75

/* Resolved coloured-scheme geometry, for printing: bands, margin rows, and
 * iterations per band per phase.  Returns 0, or -1 if H is too small. */
int coloured_geometry(const ripples_params *p, int *bands, int *margin, uint64_t *phase_len);

/* The SIMD lanes (lanes.h: 1, 4 or 8) the coloured scheme of *p advances
 * its bands in on this CPU, as coloured_init resolves key simd for the
 * geometry's band windows.  Returns -1 with the reason in err when the
 * geometry does not fit H or simd forces a width this CPU lacks. */
int coloured_lanes(const ripples_params *p, char *err, size_t errlen);

#endif
