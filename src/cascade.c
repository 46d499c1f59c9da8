/* cascade.c - the avalanche cascade (rules and serving order in cascade.h). */
#include "cascade.h"

#include <math.h>
#include <stdlib.h>

int worklist_init(worklist *w, size_t sites)
{
    size_t cap = 16;
    while (cap < sites)
        cap <<= 1;
    w->ring = malloc(cap * sizeof *w->ring);
    w->defer = malloc(sites * sizeof *w->defer);
    w->cap = cap;
    w->head = w->count = w->ndefer = 0;
    w->defer_cap = sites;
    w->rows_ok = NULL;
    w->moved = 0.0;
    if (!w->ring || !w->defer) {
        worklist_free(w);
        return -1;
    }
    return 0;
}

void worklist_free(worklist *w)
{
    free(w->ring);
    free(w->defer);
    w->ring = w->defer = NULL;
    w->cap = w->count = w->ndefer = w->defer_cap = 0;
}

static void defer_site(worklist *w, uint8_t *flags, ptrdiff_t i, uint32_t code)
{
    if (flags[i] & FLAG_DEFERRED)
        return;
    flags[i] |= FLAG_DEFERRED;
    w->defer[w->ndefer++] = code;
}

/* Drops every queued entry, clearing its flag (after a blow-up). */
static void drain(worklist *w, const lattice *L)
{
    while (w->count) {
        const uint32_t cd = w->ring[w->head];
        w->head = (w->head + 1) & (w->cap - 1);
        w->count--;
        L->flags[(ptrdiff_t)(cd >> 16) * L->stride + (cd & 0xffff)] &= (uint8_t)~FLAG_QUEUED;
    }
}

/* The served site's height lives in a register (hv) across its 4 bonds; a
 * topple moves m between hv and the neighbour, then queues the served site (on
 * its first topple) and the neighbour, the same order as cascade.h states.
 * hv, hn and m are doubles whatever height_t is: a float build rounds only
 * when h[j_] and h[i] are stored. */
#define BOND(J, CODE_J)                                                        \
    do {                                                                       \
        const ptrdiff_t j_ = (J);                                              \
        double hn = h[j_];                                                     \
        const double d = hv - hn;                                              \
        const double ad = fabs(d);                                             \
        if (ad > thresh) {                                                     \
            const double m = 0.5 * (ad - tan_r);                               \
            if (d > 0) {                                                       \
                hv -= m;                                                       \
                hn += m;                                                       \
            } else {                                                           \
                hv += m;                                                       \
                hn -= m;                                                       \
            }                                                                  \
            h[j_] = hn;                                                        \
            moved += m;                                                        \
            if (!requeued) {                                                   \
                worklist_push_code(w, flags, i, code);                                  \
                requeued = 1;                                                  \
            }                                                                  \
            worklist_push_code(w, flags, j_, (CODE_J));                                 \
            n++;                                                               \
        }                                                                      \
    } while (0)

/* The cascade of cascade_run for one serving order (`lifo`, a constant at
 * both calls, so that the reference FIFO loop carries no test of it). */
static inline int cascade_loop(worklist *w, const lattice *L, const model_coeffs *c,
                               uint64_t *topples, const int lifo)
{
    const ptrdiff_t st = L->stride;
    const uint8_t *rows_ok = w->rows_ok;
    const double thresh = c->thresh, tan_r = c->tan_r;
    height_t *const h = L->h;
    uint8_t *const flags = L->flags;
    uint64_t n = 0;
    double moved = 0.0;
    while (w->count) {
        uint32_t code;
        if (lifo) { /* a stack on the same ring: take the newest entry */
            w->count--;
            code = w->ring[(w->head + w->count) & (w->cap - 1)];
        } else {
            code = w->ring[w->head];
            w->head = (w->head + 1) & (w->cap - 1);
            w->count--;
        }
        const uint32_t x = code & 0xffff, y = code >> 16;
        const ptrdiff_t row = (ptrdiff_t)y * st, i = row + x;
        flags[i] &= (uint8_t)~FLAG_QUEUED;

        const uint32_t xr = (uint32_t)L->xp[x], xl = (uint32_t)L->xm[x];
        const uint32_t yu = (uint32_t)L->yp[y], yd = (uint32_t)L->ym[y];
        double hv = h[i];
        int requeued = 0;
        BOND(row + xr, y << 16 | xr);
        BOND(row + xl, y << 16 | xl);
        if (!rows_ok || rows_ok[yu])
            BOND((ptrdiff_t)yu * st + x, yu << 16 | x);
        else
            defer_site(w, flags, i, code);
        if (!rows_ok || rows_ok[yd])
            BOND((ptrdiff_t)yd * st + x, yd << 16 | x);
        else
            defer_site(w, flags, i, code);
        h[i] = hv;

        if (n > c->max_topples) {
            drain(w, L);
            *topples += n;
            w->moved = moved;
            return -1;
        }
    }
    *topples += n;
    w->moved = moved;
    return 0;
}

int cascade_run(worklist *w, const lattice *L, const model_coeffs *c, uint64_t *topples)
{
    return c->lifo ? cascade_loop(w, L, c, topples, 1) : cascade_loop(w, L, c, topples, 0);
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
