/* scheme_coloured.c - the coloured (two-colour row band) parallel scheme.
 *
 * Geometry (docs/parallel.md has the reasoning):
 *   - the H rows are cut into `nb` bands (nb even, sizes differing by at most
 *     one row); band b has colour b % 2, so around the periodic y direction the
 *     colours alternate and every active band is flanked by two idle ones;
 *   - an active band draws its sites only from its own rows, but may write up to
 *     `margin` rows into each idle neighbour (creep reaches 1 row, avalanches
 *     further); margin = floor(min band rows / 2), so the write windows of two
 *     active bands never share a row and no locks or atomics are needed;
 *   - a cascade that would check a bond leaving the window is deferred (see
 *     cascade.h) and completed serially, in band order, after the phase;
 *   - a phase updates every band of one colour for its share of iterations;
 *     phases alternate colours; each pair of phases (a sweep) may shift the
 *     band origin by a random number of rows (`shift`), so that no row stays a
 *     band boundary (Kelling et al. found fixed tilings bias sensitive models).
 * Band b in phase p draws from the stream keyed (seed, p, b) and touches only
 * its window, so the lattice after each phase is a function of the seed and
 * the geometry alone: identical for any number of threads.
 */
#include "scheme.h"

#include <limits.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "lanes.h"

#ifdef _OPENMP
#include <omp.h>
#endif

__extension__ typedef unsigned __int128 u128;

/* A per-thread worklist on cache lines of its own: head and count change at
 * every push and pop, and two threads' worklists sharing a line halved the
 * 2-thread rate (measured: 1.2e6 against 2.4e6 it/s, depending on where the
 * heap happened to place the array). */
typedef union {
    worklist w;
    unsigned char pad[128];
} padded_worklist;
_Static_assert(sizeof(worklist) <= 128, "padded_worklist must hold a worklist");

struct coloured {
    int nb, margin;
    int lanes;               /* bands one thread advances at once (lanes.h): 1, 4 or 8 */
    int stream_next;         /* 1: a band asks for its successor's rows (next_band_rows) */
    int *lo, *rows;          /* [nb] first row (before the shift) and row count */
    uint64_t *len;           /* [nb] iterations per full phase */
    uint64_t plen[2];        /* iterations of a full phase of each colour */
    uint64_t *budget;        /* [nb] iterations of the current phase */
    uint32_t **defer;        /* [nb] deferred sites of each band */
    size_t *ndefer;          /* [nb] */
    uint64_t *topples;       /* [nb] topples of the current phase */
    aval_stats *aval;        /* [nb] cascades of the current phase */
    int *failed;             /* [nb] the band's loop outcome if not 0 (sca_updates_k) */
    padded_worklist *twl;    /* [s->nthreads * lanes] worklists: thread t's lane l at t lanes + l */
};

int coloured_geometry(const ripples_params *p, int *bands, int *margin, uint64_t *phase_len)
{
    /* The automatic geometry differs by model (docs/parallel.md, "Phase
     * length" and "NO's geometry").  NO writes one row past the updated site
     * and has no cascade, so its bands can be as thin as 4 rows (margin 2)
     * and a phase a whole sweep of its band: the statistics stay those of
     * the serial scheme, and a multiple of 16 bands gives each of 2 threads
     * one full 8-lane group of each colour.  SCA's cascades need room: ~8-row
     * bands (a multiple of 4: an even share on 2 threads), and a quarter
     * sweep, because a whole one biased its topples. */
    const int no = p->model == MODEL_NO;
    int nb = p->bands;
    if (nb == 0) {
        if (no && p->H >= 64)
            nb = 16 * (p->H / 64);
        else if (no && p->H >= 16)
            nb = 4 * (p->H / 16);
        else
            nb = 4 * (p->H / 32);
        if (nb < 2)
            nb = 2 * (p->H / 8) >= 2 ? 2 * (p->H / 8) : 2;
    }
    if (nb < 2 || nb % 2 != 0 || p->H / nb < 2)
        return -1;
    *bands = nb;
    *margin = (p->H / nb) / 2;
    uint64_t pl = p->phase_len;
    if (pl == 0) {
        pl = (uint64_t)(p->H / nb) * (uint64_t)p->W / (no ? 1 : 4);
        if (pl < 16)
            pl = 16;
    }
    *phase_len = pl;
    return 0;
}

/* coloured_geometry and coloured_lanes in one: the geometry in *nb,
 * *margin, *pl and the lane count returned, or -1 with the reason in err. */
static int geometry_and_lanes(const ripples_params *p, int *nb, int *margin, uint64_t *pl,
                              char *err, size_t errlen)
{
    if (coloured_geometry(p, nb, margin, pl) != 0) {
        snprintf(err, errlen,
                 "coloured scheme: bands = %d does not fit H = %d (need an even number of "
                 "bands of at least 2 rows each); use --set bands=N or --scheme serial",
                 p->bands, p->H);
        return -1;
    }
    /* what a band's updates touch, for its largest row count: NO's creep
     * reaches one row past the band and reads heights only; SCA's cascades
     * reach the margins and read the flags too */
    const size_t band_rows = (size_t)((p->H + *nb - 1) / *nb);
    const size_t window = p->model == MODEL_NO
                              ? (band_rows + 2) * (size_t)p->W * sizeof(height_t)
                              : (band_rows + 2 * (size_t)*margin) * (size_t)p->W *
                                    (sizeof(height_t) + 1);
    return lanes_resolve(p, window, err, errlen);
}

int coloured_lanes(const ripples_params *p, char *err, size_t errlen)
{
    int nb, margin;
    uint64_t pl;
    return geometry_and_lanes(p, &nb, &margin, &pl, err, errlen);
}

int coloured_init(sim *s)
{
    const ripples_params *p = s->p;
    int nb, margin;
    uint64_t pl;
    const int lanes = geometry_and_lanes(p, &nb, &margin, &pl, s->err, sizeof s->err);
    if (lanes < 0)
        return -1;
    struct coloured *C = calloc(1, sizeof *C);
    if (!C)
        goto oom;
    s->col = C;
    C->nb = nb;
    C->margin = margin;
    C->lanes = lanes;
    /* a thread's share of the lattice past its L2 cache leaves each band's
     * rows to be fetched again every phase; within it the hints would only
     * cost instructions */
    C->stream_next = (double)p->W * p->H * (sizeof(height_t) + 1) / s->nthreads >
                     (double)cache_l2_bytes();
    C->lo = calloc((size_t)nb, sizeof *C->lo);
    C->rows = calloc((size_t)nb, sizeof *C->rows);
    C->len = calloc((size_t)nb, sizeof *C->len);
    C->budget = calloc((size_t)nb, sizeof *C->budget);
    C->defer = calloc((size_t)nb, sizeof *C->defer);
    C->ndefer = calloc((size_t)nb, sizeof *C->ndefer);
    C->topples = calloc((size_t)nb, sizeof *C->topples);
    C->aval = calloc((size_t)nb, sizeof *C->aval);
    C->failed = calloc((size_t)nb, sizeof *C->failed);
    C->twl = calloc_lines((size_t)s->nthreads * (size_t)C->lanes * sizeof *C->twl);
    if (!C->lo || !C->rows || !C->len || !C->budget || !C->defer || !C->ndefer ||
        !C->topples || !C->aval || !C->failed || !C->twl)
        goto oom;
    const double mean_rows = (double)p->H / nb;
    int max_rows = 0;
    for (int b = 0; b < nb; b++) {
        C->lo[b] = (int)((int64_t)b * p->H / nb);
        C->rows[b] = (int)((int64_t)(b + 1) * p->H / nb) - C->lo[b];
        if (C->rows[b] > max_rows)
            max_rows = C->rows[b];
        C->len[b] = (uint64_t)((double)pl * C->rows[b] / mean_rows + 0.5);
        C->plen[b % 2] += C->len[b];
        C->defer[b] = malloc((size_t)(C->rows[b] + 2 * margin) * (size_t)p->W * sizeof(uint32_t));
        if (!C->defer[b])
            goto oom;
    }
    const size_t window = (size_t)(max_rows + 2 * margin) * (size_t)p->W;
    for (int i = 0; i < s->nthreads * C->lanes; i++) {
        if (worklist_init(&C->twl[i].w, window) != 0)
            goto oom;
    }
    return 0;
oom:
    snprintf(s->err, sizeof s->err, "coloured scheme: out of memory");
    return -1;
}

void coloured_free(sim *s)
{
    struct coloured *C = s->col;
    if (!C)
        return;
    for (int b = 0; C->defer && b < C->nb; b++)
        free(C->defer[b]);
    for (int i = 0; C->twl && i < s->nthreads * C->lanes; i++)
        worklist_free(&C->twl[i].w);
    free(C->lo);
    free(C->rows);
    free(C->len);
    free(C->budget);
    free(C->defer);
    free(C->ndefer);
    free(C->topples);
    free(C->aval);
    free(C->failed);
    free(C->twl);
    free(C);
    s->col = NULL;
}

/* Sets (on = 1) or clears (on = 0) the window marks of the band whose window
 * starts at row `first` and has `rows` rows: LAT_EDGE_YM on its first row,
 * LAT_EDGE_YP on its last (cascade.h).  A window as tall as the lattice
 * (2 bands of H/2 rows) has no edges.  The rows belong to this band alone
 * while it runs (the windows of one colour never share a row). */
static void mark_window(const lattice *L, int first, int rows, int on)
{
    if (rows >= L->H)
        return;
    const int last = (first + rows - 1) % L->H;
    uint8_t *f0 = L->flags + (ptrdiff_t)first * L->stride;
    uint8_t *f1 = L->flags + (ptrdiff_t)last * L->stride;
    for (int x = 0; x < L->W; x++) {
        if (on) {
            f0[x] |= LAT_EDGE_YM;
            f1[x] |= LAT_EDGE_YP;
        } else {
            f0[x] &= (uint8_t)~LAT_EDGE_YM;
            f1[x] &= (uint8_t)~LAT_EDGE_YP;
        }
    }
}

/* Asks for the `rows` rows from row `first` (mod H) to be brought into the
 * cache, one prefetch per line.  A band's updates hit its rows at random,
 * which the hardware prefetcher cannot follow: on a lattice that does not
 * fit the caches each band started with a cache miss per line it touched
 * (docs/performance.md). */
static void prefetch_rows(const lattice *L, int first, int rows)
{
    row_prefetch pf = {L, first < 0 ? first + L->H : first >= L->H ? first - L->H : first, rows,
                       INT_MAX, 0};
    row_prefetch_step(&pf); /* every line in one step */
}

/* Where band b lies in a phase whose band origin is shifted by `off` rows:
 * its first row y0, and the first row and row count of its window. */
typedef struct {
    int y0, wfirst, wrows;
} band_place;

static band_place band_place_of(const struct coloured *C, int H, int b, int off)
{
    band_place bp;
    bp.y0 = C->lo[b] + off >= H ? C->lo[b] + off - H : C->lo[b] + off;
    bp.wfirst = bp.y0 - C->margin < 0 ? bp.y0 - C->margin + H : bp.y0 - C->margin;
    bp.wrows = C->rows[b] + 2 * C->margin;
    return bp;
}

/* Readies SCA band b, placed at *bp, to run its cascades on worklist w:
 * marks its window and attaches its deferred list (empty) to w. */
static void band_sca_open(const lattice *L, struct coloured *C, int b, const band_place *bp,
                          worklist *w)
{
    mark_window(L, bp->wfirst, bp->wrows, 1);
    w->defer = C->defer[b];
    w->defer_cap = (size_t)bp->wrows * (size_t)L->W;
    w->ndefer = 0;
}

/* Ends what band_sca_open began: records the band's topples, failure and
 * deferred sites in its slots, detaches its list from w, clears the marks. */
static void band_sca_close(const lattice *L, struct coloured *C, int b, const band_place *bp,
                           worklist *w, uint64_t topples, int failed)
{
    if (failed) /* the band's outcome: sca_updates_k's or the lane's cascade's */
        C->failed[b] = failed;
    C->topples[b] = topples;
    C->ndefer[b] = w->ndefer;
    w->defer = NULL;
    w->defer_cap = 0;
    w->ndefer = 0;
    mark_window(L, bp->wfirst, bp->wrows, 0);
}

/* The rows of band `next` (its rows and one on each side, placed with the
 * shift off) to be asked for over the n iterations of the band that runs
 * before it on the same thread, so that they are in the cache when it
 * starts: prefetch_rows asks for them all at once, and past the L2 cache
 * that many misses at once were not taken in time (docs/performance.md).
 * rows_left is 0 when there is no next band or too few iterations to
 * spread them over.  Only the scalar band loop takes them: lanes overlap
 * their bands' misses, and the hints cost them more than they saved. */
static row_prefetch next_band_rows(const struct coloured *C, const lattice *L, int next, int off,
                                   uint64_t n)
{
    row_prefetch pf = {L, 0, 0, 0, 0};
    if (next < 0 || n < 2 * ROW_PREFETCH_EVERY)
        return pf;
    const band_place nx = band_place_of(C, L->H, next, off);
    pf.y = nx.y0 > 0 ? nx.y0 - 1 : L->H - 1;
    pf.rows_left = C->rows[next] + 2;
    const uint64_t lines = (uint64_t)pf.rows_left * (((uint64_t)L->W * sizeof(height_t) + 63) / 64);
    pf.per_step = (int)(lines / (n / ROW_PREFETCH_EVERY)) + 1; /* all asked for within the band */
    return pf;
}

/* Runs band b for C->budget[b] iterations of phase `phase` with its rows
 * starting at lo + off (mod H), using the calling thread's worklist, while
 * asking for the rows of band `next` (the one this thread runs after it;
 * -1: none).  Touches only the band's window; records deferred sites,
 * topples and failure in the band's own slots. */
RIPPLES_HOT_INLINE void run_band_k(const sim *s, struct coloured *C, int b, uint64_t phase, int off,
                                   worklist *w, int next, const int fast)
{
    const lattice *L = &s->L;
    const model_coeffs *c = &s->c;
    const int nr = C->rows[b];
    const band_place bp = band_place_of(C, L->H, b, off);
    rng_t r;
    rng_derive(&r, s->p->seed, phase, (uint64_t)b);
    const uint64_t n = C->budget[b];
    prefetch_rows(L, bp.y0 - 1, nr + 2);
    row_prefetch pf = next_band_rows(C, L, next, off, n);
    row_prefetch *const ppf = pf.rows_left > 0 ? &pf : NULL;
    if (!c->sca) { /* C->topples[b] and C->ndefer[b] stay 0; no poll: all n run */
        if ((int64_t)nr * L->W < NO_BAND_BATCH_CELLS) /* the batch's reason: no_updates_k */
            no_updates_k(L, c, &r, n, bp.y0, nr, fast, NO_BAND_BATCH, 0, ppf);
        else
            no_updates_k(L, c, &r, n, bp.y0, nr, fast, NO_BATCH, 0, ppf);
        return;
    }
    band_sca_open(L, C, b, &bp, w);
    uint64_t topples = 0, done;
    const int failed = sca_updates_k(L, c, &r, n, bp.y0, nr, w, &C->aval[b], &topples, &done, fast,
                                     0, ppf);
    band_sca_close(L, C, b, &bp, w, topples, failed);
}

/* run_band_k for the coefficients' tanh, each instantiation branch-free on it. */
static void run_band(const sim *s, struct coloured *C, int b, uint64_t phase, int off,
                     worklist *w, int next)
{
    if (s->c.fast_tanh)
        run_band_k(s, C, b, phase, off, w, next, 1);
    else
        run_band_k(s, C, b, phase, off, w, next, 0);
}

/* Runs the n bands bands[0..n) of phase `phase` (2 <= n <= C->lanes) at
 * once, one per SIMD lane (lanes.h), band i's cascades on worklist tw[i].w:
 * the lattice and every band slot end as run_band on each band in turn
 * would leave them, since the bands' windows are disjoint. */
static void run_bands_in_lanes(const sim *s, struct coloured *C, const int *bands, int n,
                               uint64_t phase, int off, padded_worklist *tw)
{
    const lattice *L = &s->L;
    lane_band lb[LANES_MAX];
    band_place bp[LANES_MAX];
    for (int i = 0; i < n; i++) {
        const int b = bands[i];
        bp[i] = band_place_of(C, L->H, b, off);
        memset(&lb[i], 0, sizeof lb[i]);
        rng_derive(&lb[i].rng, s->p->seed, phase, (uint64_t)b);
        lb[i].y0 = bp[i].y0;
        lb[i].nr = C->rows[b];
        lb[i].budget = C->budget[b];
        prefetch_rows(L, bp[i].y0 - 1, C->rows[b] + 2);
        if (s->c.sca) {
            band_sca_open(L, C, b, &bp[i], &tw[i].w);
            lb[i].w = &tw[i].w;
            lb[i].aval = &C->aval[b];
        }
    }
    lanes_run(C->lanes, L, &s->c, lb, n);
    for (int i = 0; s->c.sca && i < n; i++)
        band_sca_close(L, C, bands[i], &bp[i], &tw[i].w, lb[i].topples, lb[i].failed);
}

/* Sets the iteration budget of each band of `colour` so that they add up to
 * `total`: the full phase lengths, or for a partial phase the same shares
 * scaled down, the rounding remainder going to the first bands. */
static uint64_t set_budgets(struct coloured *C, int colour, uint64_t total)
{
    const uint64_t full = C->plen[colour];
    uint64_t sum = 0;
    for (int b = colour; b < C->nb; b += 2) {
        C->budget[b] = total >= full ? C->len[b] : (uint64_t)((u128)total * C->len[b] / full);
        sum += C->budget[b];
    }
    for (int b = colour; sum < total && b < C->nb; b += 2) {
        C->budget[b]++;
        sum++;
    }
    return sum;
}

/* The index j of the band 2 j + colour whose rows, shifted by off, start
 * nearest after row 0 (the first band met going up from row 0). */
static int first_band_from_row0(const struct coloured *C, int colour, int off, int H)
{
    int best = 0, best_row = H;
    for (int j = 0; 2 * j + colour < C->nb; j++) {
        int row = C->lo[2 * j + colour] + off;
        row -= row >= H ? H : 0;
        if (row < best_row) {
            best_row = row;
            best = j;
        }
    }
    return best;
}

/* The band origin's shift in phase `phase` (0 without `shift`). */
static int phase_shift(const sim *s, uint64_t phase)
{
    if (!s->p->shift)
        return 0;
    rng_t r;
    rng_derive(&r, s->p->seed, STREAM_SHIFT, phase / 2);
    return (int)(rng_next(&r) % (uint64_t)s->L.H);
}

/* Runs the bands of `phase` that fall to thread tid of T: the nbc bands of
 * the phase's colour taken in row order from row 0, thread tid running the
 * contiguous share [tid nbc / T, (tid + 1) nbc / T).  The bands of a phase
 * are independent, so which thread runs which changes nothing in the
 * lattice; in this order thread t always gets about the rows
 * [t H / T, (t + 1) H / T), whatever the shift, and finds them in its own
 * cache.  (In band order every shift moved about half of each thread's rows
 * to the other core: NO on 2 threads ran 25 % slower than with shift = 0.)
 * With C->lanes > 1 the share goes in runs of up to C->lanes consecutive
 * bands, each run in SIMD lanes (a run of one band: the scalar loop). */
static void run_phase_share(const sim *s, struct coloured *C, uint64_t phase, int tid, int T)
{
    const int nbc = C->nb / 2, colour = (int)(phase & 1);
    const int off = phase_shift(s, phase);
    const int j0 = first_band_from_row0(C, colour, off, s->L.H);
    const int u1 = (int)((int64_t)(tid + 1) * nbc / T);
    padded_worklist *tw = &C->twl[(size_t)tid * (size_t)C->lanes];
    for (int u = (int)((int64_t)tid * nbc / T); u < u1; u += C->lanes) {
        const int g = u1 - u < C->lanes ? u1 - u : C->lanes;
        int bands[LANES_MAX + 1];
        for (int i = 0; i <= g; i++) { /* and the band after them */
            const int j = u + i + j0 < nbc ? u + i + j0 : u + i + j0 - nbc;
            bands[i] = 2 * j + colour;
        }
        /* one band; or SCA's bands in 8 lanes as a group the 4-lane kernel
         * would take (lanes_run), whose scalar stores lost to the scalar
         * loop for SCA: each band on its own, the same bits either way */
        if (g == 1 || (s->c.sca && C->lanes == 8 && g <= 4))
            for (int i = 0; i < g; i++)
                run_band(s, C, bands[i], phase, off, &tw[0].w,
                         C->stream_next && u + i + 1 < u1 ? bands[i + 1] : -1);
        else
            run_bands_in_lanes(s, C, bands, g, phase, off, tw);
    }
}

/* NO's full phases from s->t on, as many as fit before t_stop (and t_end),
 * in one parallel region with one barrier per phase.  NO has no cascade, so
 * a phase leaves nothing to complete serially: its bands' slots (topples,
 * deferred, failure) stay 0.  The phase sequence and every band's work are
 * those of the general loop; only the fork, join and serial section per
 * phase are saved (NO 150^2 on 2 threads: docs/performance.md). */
static void coloured_no_phases(sim *s, uint64_t t_stop, uint64_t t_end)
{
    struct coloured *C = s->col;
    uint64_t t = s->t, k = 0;
    while (t < t_stop && C->plen[(s->phase + k) & 1] <= t_end - t)
        t += C->plen[(s->phase + k++) & 1];
    if (k < 2) /* not worth a region of its own */
        return;
    for (int b = 0; b < C->nb; b++)
        C->budget[b] = C->len[b];
    const uint64_t phase0 = s->phase;
#ifdef _OPENMP
#pragma omp parallel num_threads(sim_team_size(s))
    {
        const int tid = omp_get_thread_num(), T = omp_get_num_threads();
        for (uint64_t p = phase0; p < phase0 + k; p++) {
            run_phase_share(s, C, p, tid, T);
#pragma omp barrier
        }
    }
#else
    for (uint64_t p = phase0; p < phase0 + k; p++)
        run_phase_share(s, C, p, 0, 1);
#endif
    s->t = t;
    s->phase += k;
}

/* The outcome that decides between two loop outcomes: a blow-up, else a
 * cut cascade, else a stop between iterations, else 0. */
static int worse_outcome(int a, int b)
{
    const int ra = a == 0 ? 0 : a == SIM_STOPPED ? 1 : a == CASCADE_STOPPED ? 2 : 3;
    const int rb = b == 0 ? 0 : b == SIM_STOPPED ? 1 : b == CASCADE_STOPPED ? 2 : 3;
    return rb > ra ? b : a;
}

int coloured_advance(sim *s, uint64_t t_stop, uint64_t t_end)
{
    struct coloured *C = s->col;
    const lattice *L = &s->L;
    if (!s->c.sca)
        coloured_no_phases(s, t_stop, t_end);
    while (s->t < t_stop && !scheme_stopping(&s->c)) {
        const int colour = (int)(s->phase & 1);
        const uint64_t left = t_end - s->t;
        const uint64_t done = set_budgets(C, colour, left < C->plen[colour] ? left : C->plen[colour]);
        const uint64_t phase = s->phase;
#ifdef _OPENMP
#pragma omp parallel num_threads(sim_team_size(s))
        run_phase_share(s, C, phase, omp_get_thread_num(), omp_get_num_threads());
#else
        run_phase_share(s, C, phase, 0, 1);
#endif

        /* Serial completion, in band order: deferred sites, then one cascade. */
        int failed = 0;
        for (int b = colour; b < C->nb; b += 2) {
            s->topples += C->topples[b];
            aval_add(&s->aval, &C->aval[b]);
            memset(&C->aval[b], 0, sizeof C->aval[b]);
            failed = worse_outcome(failed, C->failed[b]);
            C->failed[b] = 0;
            for (size_t i = 0; i < C->ndefer[b]; i++) {
                const uint32_t site = C->defer[b][i];
                L->flags[site] &= (uint8_t)~FLAG_DEFERRED;
                worklist_push_index(&s->wl, L->flags, site);
            }
            s->deferred += C->ndefer[b];
        }
        /* after a stop the completion runs too (it stops at its first poll),
         * so that no deferred or queued bit is left in a flag byte */
        if (failed == 0 || failed == SIM_STOPPED || failed == CASCADE_STOPPED)
            failed = worse_outcome(failed, cascade_run(&s->wl, L, &s->c, &s->topples));
        s->t += done;
        s->phase++;
        if (failed == SIM_STOPPED || failed == CASCADE_STOPPED) {
            return sim_outcome(s, failed, s->t);
        } else if (failed) {
            char why[96];
            snprintf(s->err, sizeof s->err,
                     "avalanche cascade in phase %llu (near iteration %llu) %s",
                     (unsigned long long)phase, (unsigned long long)s->t,
                     cascade_outcome_text(failed, &s->c, why, sizeof why));
            return -1;
        }
    }
    return scheme_stopping(&s->c) ? SIM_STOPPED : 0;
}
