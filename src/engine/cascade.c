/* cascade.c - the avalanche cascade (rules and serving order in cascade.h). */
#include "cascade.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>

#include "timer.h"

int worklist_init(worklist *w, size_t sites)
{
    size_t cap = 16;
    while (cap < sites)
        cap <<= 1;
    w->ring = malloc(cap * sizeof *w->ring);
    w->cap = w->ring ? cap : 0;
    w->head = w->count = w->ndefer = w->defer_cap = 0;
    w->defer = NULL;
    w->moved = 0.0;
    return w->ring ? 0 : -1;
}

void worklist_free(worklist *w)
{
    free(w->ring); /* the deferred list belongs to whoever attached it */
    w->ring = NULL;
    w->defer = NULL;
    w->cap = w->count = w->ndefer = w->defer_cap = 0;
}

/* Drops every queued entry, clearing its flag (after a blow-up). */
static void drain(worklist *w, const lattice *L)
{
    while (w->count) {
        const uint32_t i = ring_entry_site(w->ring[w->head]);
        w->head = (w->head + 1) & (w->cap - 1);
        w->count--;
        L->flags[i] &= (uint8_t)~FLAG_QUEUED;
    }
}

/* The served site's height lives in a register (hv) across its 4 bonds; a
 * topple moves m between hv and the neighbour, then queues the served site (on
 * its first topple) and the neighbour, the same order as cascade.h states.
 * hv, hn and m are doubles whatever height_t is: a float build rounds only
 * when h[j_] and h[i] are stored.  The direction of the move is a sign, not a
 * branch: sm = copysign(m, d), hv - sm and hn + sm are bit for bit the two
 * branches (x - (-m) == x + m in IEEE arithmetic), and d > 0 is a coin toss
 * the predictor cannot learn. */
#define BOND(J)                                                                \
    do {                                                                       \
        const uint32_t j_ = (J);                                               \
        double hn = h[j_];                                                     \
        const double d = hv - hn;                                              \
        const double ad = fabs(d);                                             \
        if (ad > thresh) {                                                     \
            const double m = 0.5 * (ad - tan_r);                               \
            const double sm = copysign(m, d);                                  \
            hv -= sm;                                                          \
            hn += sm;                                                          \
            h[j_] = hn;                                                        \
            moved += m;                                                        \
            if (!requeued) { /* i keeps its queued bit: only the slot */      \
                ring[tail++ & mask] = e_i;                                     \
                requeued = 1;                                                  \
            }                                                                  \
            PUSH(j_);                                                          \
            n++;                                                               \
        }                                                                      \
    } while (0)

/* ring_push on the serve's local copy of the ring's tail. */
#define PUSH(I) ring_push(ring, mask, &tail, flags, (I))

/* Puts the served site on the deferred list (once: flag bit 1). */
static inline void defer_site(worklist *w, uint8_t *flags, uint32_t i)
{
    if (flags[i] & FLAG_DEFERRED)
        return;
    flags[i] |= FLAG_DEFERRED;
    w->defer[w->ndefer++] = i;
}

/* A cascade's queue while it runs (a "lane"): the worklist's ring with its
 * head and tail as locals that gcc keeps in registers, and the cascade's
 * topples and sand moved so far. */
typedef struct {
    worklist *w;
    uint64_t *ring;
    size_t mask, head, tail; /* entries [head, tail) mod cap */
    uint64_t n;
    double moved;
} lane;

/* The constants of a cascade on one lattice. */
typedef struct {
    height_t *h;
    uint8_t *flags;
    uint32_t st, wrap_x, wrap_y; /* stride; x = W-1 <-> 0 and y = H-1 <-> 0 offsets */
    double thresh, tan_r;
} cascade_env;

static inline lane lane_open(worklist *w)
{
    lane q = {w, w->ring, w->cap - 1, w->head, w->head + w->count, 0, 0.0};
    return q;
}

/* Writes the lane back into its worklist.  An emptied ring starts again
 * at slot 0: where the entries sit never changes the serving order, and a
 * ring whose head only moved on would walk its next cascades through the
 * whole of its cap (8 bytes a site) instead of the few lines the last one
 * left in L1. */
static inline void lane_close(lane *q, uint64_t *topples)
{
    q->w->count = q->tail - q->head;
    q->w->head = q->w->count ? q->head & q->mask : 0;
    q->w->moved = q->moved;
    *topples += q->n;
}

static inline cascade_env cascade_env_of(const lattice *L, const model_coeffs *c)
{
    cascade_env e = {L->h, L->flags, (uint32_t)L->stride, (uint32_t)L->W - 1,
                     (uint32_t)(L->H - 1) * (uint32_t)L->stride, c->thresh, c->tan_r};
    return e;
}

/* Serves the next entry of lane *q (which must not be empty): takes it off
 * the ring (the oldest, or with `lifo` the newest), checks and topples its
 * four bonds in the order +x, -x, +y, -y.  The ring holds flat indices and
 * the site's flag byte says where it lies (lattice.h), so its neighbours are
 * four selects on that byte: no decoding, no multiply by the stride, no
 * table loads (docs/performance.md has the before and after). */
RIPPLES_HOT_INLINE void serve(lane *q, const cascade_env *e, const int lifo)
{
    height_t *const h = e->h;
    uint8_t *const flags = e->flags;
    const double thresh = e->thresh, tan_r = e->tan_r;
    uint64_t *const ring = q->ring;
    const size_t mask = q->mask;
    size_t tail = q->tail;
    uint64_t n = q->n;
    double moved = q->moved;
    uint64_t e_i;
    if (lifo) /* a stack on the same ring: take the newest entry */
        e_i = ring[--tail & mask];
    else
        e_i = ring[q->head++ & mask];
    /* the served site keeps its queued bit while it is served (no push
     * tests it: a topple queues only the other end), and loses it at the
     * end unless a topple queued it again, with the same entry */
    const uint32_t i = ring_entry_site(e_i);
    const unsigned f = ring_entry_flags(e_i);

    double hv = h[i];
    int requeued = 0;
    BOND(f & LAT_X_LAST ? i - e->wrap_x : i + 1);
    BOND(f & LAT_X_FIRST ? i + e->wrap_x : i - 1);
    if (!(f & LAT_EDGE_YP))
        BOND(f & LAT_Y_LAST ? i - e->wrap_y : i + e->st);
    else
        defer_site(q->w, flags, i);
    if (!(f & LAT_EDGE_YM))
        BOND(f & LAT_Y_FIRST ? i + e->wrap_y : i - e->st);
    else
        defer_site(q->w, flags, i);
    if (requeued) /* a topple moved hv */
        h[i] = hv;
    else
        flags[i] &= (uint8_t)~FLAG_QUEUED;
    q->tail = tail;
    q->n = n;
    q->moved = moved;
}

static uint64_t min_u64(uint64_t a, uint64_t b)
{
    return a < b ? a : b;
}

/* The slow path of the loop, entered when the topples n pass the loop's
 * limit (the smaller of max_topples and w->poll_next, the count of the next
 * poll) or a counted cascade's serves pass theirs: a blow-up past
 * max_topples, else a look at the stop flag and the clock (w->poll_t0: the
 * time of the cascade's first poll).  Moves w->poll_next on; returns 0 or a
 * CASCADE_* outcome.  An uncounted cascade comes here first at n in
 * (CASCADE_POLL, CASCADE_POLL + 4] (a serve topples at most 4 bonds), and
 * later only past 2 CASCADE_POLL: that is how it knows its first poll, so
 * that its loop sets up nothing for the polls (each cascade of an
 * iteration is short: set-up work is paid by every iteration;
 * docs/performance.md). */
#ifdef __GNUC__
__attribute__((noinline, cold))
#endif
static int poll_slow(worklist *w, const model_coeffs *c, uint64_t n, int first)
{
    if (n > c->max_topples)
        return CASCADE_TOPPLES;
    if (c->stop && atomic_load_explicit(c->stop, memory_order_relaxed))
        return CASCADE_STOPPED;
    const double now = c->max_seconds > 0 ? wall_seconds() : 0.0;
    if (first)
        w->poll_t0 = now;
    else if (c->max_seconds > 0 && now - w->poll_t0 > c->max_seconds)
        return CASCADE_SECONDS;
    if (first || n >= w->poll_next)
        w->poll_next = n + CASCADE_POLL;
    return 0;
}

/* The cascade of cascade_run for one serving order (`lifo`) and polling
 * mode (`counted`: serves are counted too), both constants at every call,
 * so that the reference FIFO loop carries no test of either. */
RIPPLES_HOT_INLINE int cascade_loop(worklist *w, const lattice *L, const model_coeffs *c,
                                    uint64_t *topples, const int lifo, const int counted)
{
    const cascade_env e = cascade_env_of(L, c);
    lane q = lane_open(w);
    uint64_t limit = min_u64(c->max_topples, CASCADE_POLL), serves = 0, work_limit = CASCADE_POLL;
    int rc = 0, polled = 0;
    while (q.tail != q.head) {
        serve(&q, &e, lifo);
        if (counted)
            serves++;
        if (q.n > limit || (counted && serves > work_limit)) {
            rc = poll_slow(w, c, q.n, counted ? !polled : q.n <= CASCADE_POLL + 4);
            if (rc != 0)
                break;
            polled = 1;
            limit = min_u64(c->max_topples, w->poll_next);
            work_limit = serves + CASCADE_POLL;
        }
    }
    lane_close(&q, topples);
    if (rc != 0)
        drain(w, L);
    return rc;
}

int cascade_run(worklist *w, const lattice *L, const model_coeffs *c, uint64_t *topples)
{
    if (w->count > CASCADE_POLL)
        return c->lifo ? cascade_loop(w, L, c, topples, 1, 1) : cascade_loop(w, L, c, topples, 0, 1);
    return c->lifo ? cascade_loop(w, L, c, topples, 1, 0) : cascade_loop(w, L, c, topples, 0, 0);
}

const char *cascade_outcome_text(int outcome, const model_coeffs *c, char *buf, size_t n)
{
    if (outcome == CASCADE_TOPPLES)
        snprintf(buf, n, "exceeded max_topples = %llu", (unsigned long long)c->max_topples);
    else if (outcome == CASCADE_SECONDS)
        snprintf(buf, n, "ran longer than max_iter_seconds = %g s", c->max_seconds);
    else if (outcome == CASCADE_STOPPED)
        snprintf(buf, n, "was stopped half-way (interrupted)");
    else
        snprintf(buf, n, "ended");
    return buf;
}

void aval_add(aval_stats *a, const aval_stats *b)
{
    for (int k = 0; k < AVAL_BINS; k++) {
        a->size[k] += b->size[k];
        a->sand[k] += b->sand[k];
    }
    a->quiet += b->quiet;
    a->cascades += b->cascades;
    a->sum_size += b->sum_size;
    a->max_size = b->max_size > a->max_size ? b->max_size : a->max_size;
    a->sum_sand += b->sum_sand;
}

int cascade_relax_all(worklist *w, const lattice *L, const model_coeffs *c, uint64_t *topples)
{
    for (int y = 0; y < L->H; y++)
        for (int x = 0; x < L->W; x++)
            worklist_push(w, L, x, y);
    return cascade_run(w, L, c, topples);
}
