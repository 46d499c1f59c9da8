/* cascade.h - the worklist-driven avalanche cascade of the SCA model.
 *
 * Rule (MODEL.md step 4): the bond between 4-neighbours i, j is unstable when
 * |h_i - h_j| > tan(theta_r) + tau; toppling moves (|h_i - h_j| - tan(theta_r))/2
 * from the higher to the lower site, leaving the bond at the angle of repose.
 *
 * Serving order (documented because topples do not commute): the worklist is a
 * FIFO ring with at most one entry per site (flag bit 0 marks a queued site).
 * A served site checks its 4 bonds in the fixed order +x, -x, +y, -y, each with
 * the heights as they are at that moment; after each topple both of its sites
 * are queued (if not queued already), the served site included, since a topple
 * on a later bond can destabilise an earlier one.  FIFO serves the oldest
 * disturbance first, and needs fewer topples than LIFO (docs/model.md).
 * (`order = lifo` serves the newest entry first instead, on the same ring,
 * as a charted alternative: docs/speed-vs-accuracy.md.)
 *
 * Windowed mode (the coloured scheme): the cascade may only touch the rows of
 * the running band's window.  The scheme marks the window's first row with
 * LAT_EDGE_YM and its last with LAT_EDGE_YP (lattice.h); a served site whose
 * +y or -y bond carries the mark is not checked on that bond but deferred: it
 * goes (once, flag bit 1) on the deferred list, which the scheme completes
 * after the phase.  Every served site lies in the window (the update touches
 * its row +-1 and a topple inside the window reaches no further than the
 * marks), so the marks are exactly "the neighbour is outside".  Only
 * geometry decides a deferral, so the result stays deterministic.
 */
#ifndef RIPPLES_CASCADE_H
#define RIPPLES_CASCADE_H

#include <stddef.h>
#include <math.h>
#include <stdint.h>

#include "lattice.h"
#include "model.h"

enum { FLAG_QUEUED = 1, FLAG_DEFERRED = 2 };

/* Worklist manifest:
 *   ring  [cap] ring entries (below), cap a power of two >= the sites the
 *         cascade may touch, so a FIFO with one entry per site never
 *         overflows;
 *   defer [defer_cap] uint32 flat site indices, each site at most once: not
 *         allocated here; the coloured scheme attaches its band's list while
 *         the band runs (nothing else sets window marks, so nothing else
 *         defers). */
typedef struct {
    uint64_t *ring;
    size_t cap, head, count;
    uint32_t *defer;
    size_t ndefer, defer_cap;
    double moved;          /* sand moved by the last cascade_run (summed over its topples) */
    uint64_t poll_next;    /* the running cascade's topples at its next poll (cascade.c) */
    double poll_t0;        /* the wall time of its first poll */
} worklist;

/* Outcomes of cascade_run other than 0 (the worklist emptied).  The first
 * two are blow-ups (exit 3); the third is a stop asked for from outside (a
 * signal): the lattice is then a valid state to save, but some bonds may
 * still be unstable. */
enum {
    CASCADE_TOPPLES = -1, /* more than c->max_topples topples */
    CASCADE_SECONDS = -2, /* running for longer than c->max_seconds */
    CASCADE_STOPPED = -3  /* *c->stop was found set */
};

/* Topples of one cascade between two looks at c->stop and the clock: both
 * are polled, and max_topples checked, on the one compare of the topple
 * count that the loop made anyway, so the reference loop does no more work
 * per serve.  A serve that topples nothing pops an entry that an earlier
 * topple pushed (at most two a topple) or one the cascade began with; a
 * cascade that begins with more than this many entries (a whole-lattice
 * relaxation) also counts its serves.  Many cascades of fewer topples each
 * are the scheme loops' to poll between (scheme.h, SCHEME_POLL_SCA). */
#define CASCADE_POLL 16384

/* A ring entry is a site's flat index (y * stride + x) in its low 32 bits
 * and the site's flag byte, as it was when the site was queued, in bits
 * 32-39.  The serve then finds where the site lies (its LAT_X_LAST ...
 * LAT_EDGE_YM bits) in the entry it pops instead of loading flags[i]: one
 * dependent load less on the path from a pop to its first topple test,
 * which is where a serve waits (docs/performance.md).  The bits it reads do
 * not change while the site is queued: the position bits never do, and the
 * window marks are set and cleared only while the ring is empty. */
static inline uint64_t ring_entry(uint32_t i, unsigned flags)
{
    return (uint64_t)i | (uint64_t)flags << 32;
}

static inline uint32_t ring_entry_site(uint64_t e)
{
    return (uint32_t)e;
}

static inline unsigned ring_entry_flags(uint64_t e)
{
    return (unsigned)(e >> 32) & 0xffu;
}

/* Avalanche statistics: one record per iteration's cascade (docs/observables.md).
 *   size[k]   cascades of n topples with 2^k <= n < 2^(k+1) (k = 0 .. AVAL_BINS-1,
 *             the last bin also counting larger ones);
 *   sand[k]   cascades that moved m height units with
 *             2^(k + AVAL_SAND_MIN_EXP) <= m < 2^(k + 1 + AVAL_SAND_MIN_EXP) (ends clamped);
 *   quiet     iterations whose cascade toppled nothing;
 *   cascades  iterations with at least one topple; sum_size, max_size, sum_sand
 *             over them (the coloured scheme records the part of a cascade
 *             done inside its band; what a deferral hands to the serial
 *             completion after the phase is in no record).
 * Counts add up exactly whatever the order of the records, so the coloured
 * scheme's per-band statistics sum to a thread-count independent total. */
#define AVAL_BINS 40
#define AVAL_SAND_MIN_EXP (-20)
typedef struct {
    uint64_t size[AVAL_BINS], sand[AVAL_BINS];
    uint64_t quiet, cascades, sum_size, max_size;
    double sum_sand;
} aval_stats;

/* Records one cascade of n topples that moved `sand` height units. */
static inline void aval_record(aval_stats *a, uint64_t n, double sand)
{
    if (n == 0) {
        a->quiet++;
        return;
    }
#ifdef __GNUC__
    int k = 63 - __builtin_clzll(n);
    k = k < AVAL_BINS ? k : AVAL_BINS - 1;
#else
    int k = 0;
    while (k < AVAL_BINS - 1 && (n >> (k + 1)) != 0)
        k++;
#endif
    a->size[k]++;
    int e;
    (void)frexp(sand, &e); /* sand = f 2^e, 1/2 <= f < 1: sand in [2^(e-1), 2^e) */
    int ks = sand > 0 ? e - 1 - AVAL_SAND_MIN_EXP : 0;
    ks = ks < 0 ? 0 : (ks >= AVAL_BINS ? AVAL_BINS - 1 : ks);
    a->sand[ks]++;
    a->cascades++;
    a->sum_size += n;
    a->max_size = n > a->max_size ? n : a->max_size;
    a->sum_sand += sand;
}

/* Adds the counts of b to a. */
void aval_add(aval_stats *a, const aval_stats *b);

/* Allocates a worklist (its ring) for cascades over at most `sites` sites,
 * with no deferred list.  Returns 0, or -1 when out of memory. */
int worklist_init(worklist *w, size_t sites);
void worklist_free(worklist *w);

/* The one queuing rule: puts site i's entry at ring slot *tail & mask and
 * advances *tail, unless the site is queued already (flag bit 0).  Callers
 * that push many keep *tail in a local: flag bytes may alias anything, so a
 * tail read through a worklist would be reloaded at every push. */
static inline void ring_push(uint64_t *ring, size_t mask, size_t *tail, uint8_t *flags, uint32_t i)
{
    const unsigned f = flags[i];
    if (f & FLAG_QUEUED)
        return;
    flags[i] = (uint8_t)(f | FLAG_QUEUED);
    ring[*tail & mask] = ring_entry(i, f);
    ++*tail;
}

/* Queues the site with flat index i (y * stride + x) unless it is queued
 * already. */
static inline void worklist_push_index(worklist *w, uint8_t *flags, uint32_t i)
{
    size_t tail = w->head + w->count;
    ring_push(w->ring, w->cap - 1, &tail, flags, i);
    w->count = tail - w->head;
}

/* Queues the n sites of flat indices idx[0..n-1] in that order, each unless
 * it is queued already. */
static inline void worklist_push_all(worklist *w, uint8_t *flags, const uint32_t *idx, int n)
{
    size_t tail = w->head + w->count;
    for (int k = 0; k < n; k++)
        ring_push(w->ring, w->cap - 1, &tail, flags, idx[k]);
    w->count = tail - w->head;
}

/* Queues site (x, y) unless it is queued already. */
static inline void worklist_push(worklist *w, const lattice *L, int x, int y)
{
    worklist_push_index(w, L->flags, (uint32_t)((ptrdiff_t)y * L->stride + x));
}

/* cascade_quiet on any touched sites: one pass over their 44 bond ends,
 * each found through the site's position bits (the wraps included).  A
 * site's window marks are looked at before its neighbours' heights: a
 * neighbour across a mark lies outside the band's window, where another
 * band may be writing. */
RIPPLES_HOT_INLINE int cascade_quiet_sites(const lattice *L, const model_coeffs *c,
                                           const touched_sites *ts)
{
    const height_t *const h = L->h;
    const uint8_t *const flags = L->flags;
    const uint32_t st = (uint32_t)L->stride, wrap_x = (uint32_t)L->W - 1,
                   wrap_y = (uint32_t)(L->H - 1) * (uint32_t)L->stride;
    const double thresh = c->thresh;
    for (int k = 0; k < ts->n; k++) {
        const uint32_t i = ts->i[k];
        const unsigned f = flags[i];
        if (f & (LAT_EDGE_YP | LAT_EDGE_YM))
            return 0;
        const double hi = h[i];
        const uint32_t jxp = f & LAT_X_LAST ? i - wrap_x : i + 1;
        const uint32_t jxm = f & LAT_X_FIRST ? i + wrap_x : i - 1;
        const uint32_t jyp = f & LAT_Y_LAST ? i - wrap_y : i + st;
        const uint32_t jym = f & LAT_Y_FIRST ? i + wrap_y : i - st;
        const int steep = (fabs(hi - h[jxp]) > thresh) | (fabs(hi - h[jxm]) > thresh) |
                          (fabs(hi - h[jyp]) > thresh) | (fabs(hi - h[jym]) > thresh);
        if (steep)
            return 0;
    }
    return 1;
}

/* 1 if none of the bonds of ts's update wraps and its 5 x 5 neighbourhood
 * lies in the lattice's rows: 2 <= x <= W - 3, 2 <= y <= H - 3 and
 * 1 <= k0 <= W - 3, where cascade_quiet_interior may test them. */
static inline int touched_interior(const lattice *L, const touched_sites *ts)
{
    return ts->x >= 2 && ts->x <= L->W - 3 && ts->y >= 2 && ts->y <= L->H - 3 && ts->k0 >= 1 &&
           ts->k0 <= L->W - 3;
}

#if defined(__SSE2__) && !defined(RIPPLES_FLOAT)
#include <emmintrin.h>
#define CASCADE_QUIET_VECTOR 1

/* All ones in the lanes k with |a[k] - b[k]| > t (t: the threshold in both
 * lanes): the serve's comparison on the same doubles, two at a time, |d|
 * being d with its sign bit cleared (NaN compares false either way). */
static inline __m128d cq_steep2(const double *a, const double *b, __m128d t)
{
    const __m128d d = _mm_sub_pd(_mm_loadu_pd(a), _mm_loadu_pd(b));
    return _mm_cmpgt_pd(_mm_andnot_pd(_mm_set1_pd(-0.0), d), t);
}

/* cascade_quiet_sites on an update's touched sites (model_apply_k's 3 x 3
 * block and landing pair) when none of the bonds involved wraps: the block's
 * 24 bonds and the pair's 7, two at a time (where three neighbouring
 * bonds are wanted, two overlapping pairs cover them, so that no bond
 * outside the set is tested).  Needs touched_interior, so that every load
 * stays in the lattice's rows.  The window marks are set on whole rows
 * (lattice.h), so the block's middle column stands for rows y - 1 .. y + 1,
 * and they are looked at first: with none on those rows, rows y - 2 .. y + 2
 * lie in the band's window. */
RIPPLES_HOT_INLINE int cascade_quiet_interior(const lattice *L, const model_coeffs *c,
                                              const touched_sites *ts)
{
    const ptrdiff_t st = L->stride;
    const double *const r = L->h + (ptrdiff_t)ts->y * st; /* row y */
    const uint8_t *const fr = L->flags + (ptrdiff_t)ts->y * st + ts->x;
    if ((fr[-st] | fr[0] | fr[st]) & (LAT_EDGE_YP | LAT_EDGE_YM))
        return 0;
    const __m128d t = _mm_set1_pd(c->thresh);
    const double *const b = r + ts->x - 1; /* column x - 1 of row y */
    /* first the bonds an update steepens most (the landing pair's and
     * those of row y), so that a toppling update is told after a third of
     * the tests: the landing pair's k0-1|k0, k0|k1, k1|k1+1 and y+-1 at k0,
     * k1, and row y's x-2|x-1 .. x+1|x+2 */
    const double *const k = r + ts->k0;
    __m128d m = _mm_or_pd(_mm_or_pd(cq_steep2(k - 1, k, t), cq_steep2(k, k + 1, t)),
                          _mm_or_pd(cq_steep2(k, k - st, t), cq_steep2(k, k + st, t)));
    m = _mm_or_pd(m, _mm_or_pd(cq_steep2(b - 1, b, t), cq_steep2(b + 1, b + 2, t)));
    if (_mm_movemask_pd(m) != 0)
        return 0;
    for (int dy = -1; dy <= 1; dy += 2) { /* +-x bonds of rows y-1, y+1 */
        const double *const row = b + dy * st;
        m = _mm_or_pd(m, _mm_or_pd(cq_steep2(row - 1, row, t), cq_steep2(row + 1, row + 2, t)));
    }
    for (int dy = -2; dy <= 1; dy++) { /* +-y bonds of the block's columns x-1 .. x+1 */
        const double *const row = b + dy * st;
        m = _mm_or_pd(m, _mm_or_pd(cq_steep2(row, row + st, t), cq_steep2(row + 1, row + 1 + st, t)));
    }
    return _mm_movemask_pd(m) == 0;
}
#endif

/* 1 if a cascade from the sites of ts (an update's touched sites, with the
 * worklist empty) would topple nothing: none of their 4-neighbour bonds is
 * steeper than c->thresh and none of them lies on a coloured band's window
 * edge (whose serve defers it).  cascade_run on them would then only queue
 * and serve them and change nothing, so skipping it gives the same lattice,
 * topples and statistics (a quiet cascade, aval_record(.., 0, 0)).  The
 * test is the serve's own, |h_i - h_j| > thresh on the same doubles; a bond
 * is symmetric, so it does not matter from which end it is tested.  At the
 * calibrated defaults most iterations topple nothing (docs/performance.md),
 * and testing their bonds costs less than serving 11 sites.  Away from the
 * lattice's edges the bonds are tested without wrap lookups, each once
 * (cascade_quiet_interior); the answer is the same either way. */
RIPPLES_HOT_INLINE int cascade_quiet(const lattice *L, const model_coeffs *c,
                                     const touched_sites *ts)
{
#ifdef CASCADE_QUIET_VECTOR
    if (touched_interior(L, ts))
        return cascade_quiet_interior(L, c, ts);
#endif
    return cascade_quiet_sites(L, c, ts);
}

/* Runs the cascade until the worklist is empty.  Adds the number of topples to
 * *topples.  Returns 0, or CASCADE_TOPPLES when the cascade exceeded
 * c->max_topples, CASCADE_SECONDS when it ran longer than c->max_seconds
 * (measured from its first poll, at most CASCADE_POLL topples after it
 * began), or CASCADE_STOPPED when *c->stop was set (non-NULL): the lattice is
 * then left mid-cascade and the worklist emptied, its flags cleared.  Where
 * the polls fall never changes the lattice; only a stop or the clock can. */
int cascade_run(worklist *w, const lattice *L, const model_coeffs *c, uint64_t *topples);

/* The reason for a non-zero cascade_run outcome, as a phrase that follows
 * "avalanche cascade ...": "exceeded max_topples = N", ... */
const char *cascade_outcome_text(int outcome, const model_coeffs *c, char *buf, size_t n);

/* Relaxes a whole lattice: queues every site in raster order and runs the
 * cascade (used on the initial state and after deferred topples are queued). */
int cascade_relax_all(worklist *w, const lattice *L, const model_coeffs *c, uint64_t *topples);

#endif
