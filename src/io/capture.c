/* capture.c - merge detector and snapshot ring (contracts in capture.h). */
#include "capture.h"

#include <stdlib.h>
#include <string.h>

#include "analysis.h"

int merge_detector_init(merge_detector *d, int W, int H, int rows)
{
    memset(d, 0, sizeof *d);
    if (W < 3 || H < 1 || rows < 1 || rows > H)
        return -1;
    d->W = W;
    d->H = H;
    d->rows = rows;
    d->nbands = H / rows;
    d->count = malloc((size_t)d->nbands * sizeof *d->count);
    d->rowc = malloc((size_t)(2 * rows) * sizeof *d->rowc);
    if (!d->count || !d->rowc) {
        merge_detector_free(d);
        return -1;
    }
    for (int b = 0; b < d->nbands; b++)
        d->count[b] = -1;
    return 0;
}

static int cmp_int(const void *a, const void *b)
{
    const int x = *(const int *)a, y = *(const int *)b;
    return (x > y) - (x < y);
}

int merge_detector_update(merge_detector *d, const double *h, double prominence, int *before,
                          int *after)
{
    int best = -1, best_drop = 0;
    for (int b = 0; b < d->nbands; b++) {
        const int y0 = b * d->rows;
        const int y1 = b == d->nbands - 1 ? d->H : y0 + d->rows;
        for (int y = y0; y < y1; y++) {
            const int c = analysis_crests_row(h + (size_t)y * d->W, d->W, prominence, NULL, 0);
            if (c < 0)
                return -1;
            d->rowc[y - y0] = c;
        }
        qsort(d->rowc, (size_t)(y1 - y0), sizeof *d->rowc, cmp_int);
        const int median = d->rowc[(y1 - y0) / 2];
        const int drop = d->count[b] >= 0 ? d->count[b] - median : 0;
        if (drop > best_drop) {
            best_drop = drop;
            best = b;
            *before = d->count[b];
            *after = median;
        }
        d->count[b] = median;
    }
    return best;
}

void merge_detector_free(merge_detector *d)
{
    free(d->count);
    free(d->rowc);
    memset(d, 0, sizeof *d);
}

int defect_watch_init(defect_watch *w, int W, int H, int grace, double min_life)
{
    memset(w, 0, sizeof *w);
    tracker_opts o = tracker_opts_default();
    o.grace = grace;
    w->min_life = min_life;
    w->cs = crests_scratch_new();
    if (!w->cs)
        return -1;
    if (tracker_init(&w->tr, W, H, &o) != 0) {
        crests_scratch_free(w->cs);
        w->cs = NULL;
        return -1;
    }
    return 0;
}

int defect_watch_update(defect_watch *w, const double *h, double prominence, double t,
                        double drift, int *kind, int *y)
{
    crests_result r;
    if (crests_measure_in(h, w->tr.W, w->tr.H, prominence, w->cs, &r) != 0)
        return -1;
    const int before = w->tr.ntracks;
    if (before > w->cap) {
        const int cap = 2 * before + 16;
        unsigned char *p = realloc(w->was, (size_t)cap);
        if (!p) {
            crests_result_free(&r);
            return -1;
        }
        w->was = p;
        w->cap = cap;
    }
    for (int i = 0; i < before; i++)
        w->was[i] = (unsigned char)w->tr.tracks[i].alive;
    w->tr.opts.drift = drift;
    const int rc = tracker_update(&w->tr, &r, t);
    crests_result_free(&r);
    if (rc != 0)
        return -1;
    int deaths = 0;
    for (int i = 0; i < before; i++) {
        const defect_track *k = &w->tr.tracks[i];
        if (w->was[i] && !k->alive && k->t_death - k->t_birth >= w->min_life) {
            if (deaths++ == 0) {
                *kind = (int)k->kind;
                *y = k->y;
            }
        }
    }
    return deaths;
}

void defect_watch_free(defect_watch *w)
{
    tracker_free(&w->tr);
    free(w->was);
    crests_scratch_free(w->cs);
    memset(w, 0, sizeof *w);
}

int snap_ring_init(snap_ring *r, int cap, size_t sites)
{
    memset(r, 0, sizeof *r);
    r->cap = cap;
    r->sites = sites;
    if (cap <= 0)
        return 0;
    r->data = malloc((size_t)cap * sites * sizeof *r->data);
    r->t = malloc((size_t)cap * sizeof *r->t);
    if (!r->data || !r->t) {
        snap_ring_free(r);
        return -1;
    }
    return 0;
}

void snap_ring_push(snap_ring *r, const double *h, uint64_t t)
{
    if (r->cap <= 0)
        return;
    int slot;
    if (r->n < r->cap) {
        slot = (r->head + r->n) % r->cap;
        r->n++;
    } else {
        slot = r->head;
        r->head = (r->head + 1) % r->cap;
    }
    memcpy(r->data + (size_t)slot * r->sites, h, r->sites * sizeof *h);
    r->t[slot] = t;
}

const double *snap_ring_get(const snap_ring *r, int k, uint64_t *t)
{
    const int slot = (r->head + k) % r->cap;
    *t = r->t[slot];
    return r->data + (size_t)slot * r->sites;
}

void snap_ring_clear(snap_ring *r)
{
    r->n = 0;
    r->head = 0;
}

void snap_ring_free(snap_ring *r)
{
    free(r->data);
    free(r->t);
    memset(r, 0, sizeof *r);
}
