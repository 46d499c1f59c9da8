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

/* Checks the bond from site a to site b and topples it if unstable; returns 1
 * after a topple (both sites are then queued), else 0. */
static inline int bond(worklist *w, const lattice *L, const model_coeffs *c,
                       double *ha, double *hb, int xb, int yb, int xa, int ya)
{
    const double d = *ha - *hb;
    const double ad = fabs(d);
    if (!(ad > c->thresh))
        return 0;
    const double m = 0.5 * (ad - c->tan_r);
    if (d > 0) {
        *ha -= m;
        *hb += m;
    } else {
        *ha += m;
        *hb -= m;
    }
    worklist_push(w, L, xa, ya);
    worklist_push(w, L, xb, yb);
    return 1;
}

static void defer_site(worklist *w, const lattice *L, int x, int y)
{
    uint8_t *f = &L->flags[(ptrdiff_t)y * L->stride + x];
    if (*f & FLAG_DEFERRED)
        return;
    *f |= FLAG_DEFERRED;
    w->defer[w->ndefer++] = (uint32_t)y << 16 | (uint32_t)x;
}

int cascade_run(worklist *w, const lattice *L, const model_coeffs *c, uint64_t *topples)
{
    const ptrdiff_t st = L->stride;
    const uint8_t *rows_ok = w->rows_ok;
    uint64_t n = 0;
    while (w->count) {
        const uint32_t code = w->ring[w->head];
        w->head = (w->head + 1) & (w->cap - 1);
        w->count--;
        const int x = (int)(code & 0xffff), y = (int)(code >> 16);
        L->flags[(ptrdiff_t)y * st + x] &= (uint8_t)~FLAG_QUEUED;

        double *row = L->h + (ptrdiff_t)y * st;
        double *hi = row + x;
        const int xr = L->xp[x], xl = L->xm[x], yu = L->yp[y], yd = L->ym[y];
        n += (uint64_t)bond(w, L, c, hi, row + xr, xr, y, x, y);
        n += (uint64_t)bond(w, L, c, hi, row + xl, xl, y, x, y);
        if (!rows_ok || rows_ok[yu])
            n += (uint64_t)bond(w, L, c, hi, L->h + (ptrdiff_t)yu * st + x, x, yu, x, y);
        else
            defer_site(w, L, x, y);
        if (!rows_ok || rows_ok[yd])
            n += (uint64_t)bond(w, L, c, hi, L->h + (ptrdiff_t)yd * st + x, x, yd, x, y);
        else
            defer_site(w, L, x, y);

        if (n > c->max_topples) {
            while (w->count) {  /* leave the flags clean for the caller */
                const uint32_t cd = w->ring[w->head];
                w->head = (w->head + 1) & (w->cap - 1);
                w->count--;
                L->flags[(ptrdiff_t)(cd >> 16) * st + (cd & 0xffff)] &= (uint8_t)~FLAG_QUEUED;
            }
            *topples += n;
            return -1;
        }
    }
    *topples += n;
    return 0;
}

int cascade_relax_all(worklist *w, const lattice *L, const model_coeffs *c, uint64_t *topples)
{
    for (int y = 0; y < L->H; y++)
        for (int x = 0; x < L->W; x++)
            worklist_push(w, L, x, y);
    return cascade_run(w, L, c, topples);
}
