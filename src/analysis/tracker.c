/* tracker.c - defects followed from snapshot to snapshot: births, deaths
 * and lives (contracts in tracker.h; definitions in
 * docs/observables.md). */
#include "tracker.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "periodic.h"

/* ---- defect tracking ------------------------------------------------------ */

tracker_opts tracker_opts_default(void)
{
    return (tracker_opts){3.0, 3.0, 3.0, 0.0, 0};
}

int tracker_init(defect_tracker *t, int W, int H, const tracker_opts *o)
{
    if (!t)
        return -1;
    memset(t, 0, sizeof *t);
    const tracker_opts op = o ? *o : tracker_opts_default();
    if (W < 1 || H < 1 || !(op.ahead >= 0) || !(op.back >= 0) || !(op.side >= 0) ||
        !isfinite(op.drift) || op.grace < 0)
        return -1;
    t->W = W, t->H = H, t->opts = op;
    return 0;
}

/* A candidate match: track index (into active), defect index, squared distance. */
typedef struct {
    int a, d;
    double d2;
} match;

static int match_cmp(const void *pa, const void *pb)
{
    const match *a = pa, *b = pb;
    if (a->d2 != b->d2)
        return a->d2 < b->d2 ? -1 : 1;
    if (a->a != b->a)
        return a->a < b->a ? -1 : 1;
    return (a->d > b->d) - (a->d < b->d);
}

int tracker_update(defect_tracker *t, const crests_result *r, double time)
{
    if (!t || !r || r->W != t->W || r->H != t->H || r->ndefects < 0 ||
        (r->ndefects > 0 && !r->defects) || !isfinite(time) || (t->nsnap > 0 && !(time > t->t_last)))
        return -1;
    const int na = t->nactive, nd = r->ndefects;
    /* every allocation first, so that a failure leaves the tracker as it was */
    size_t npairs = 0;
    for (int i = 0; i < na; i++)
        for (int j = 0; j < nd; j++)
            npairs += t->tracks[t->active[i]].kind == r->defects[j].kind;
    match *m = malloc((npairs + 1) * sizeof *m);
    int *dtrack = malloc(((size_t)nd + 1) * sizeof *dtrack);
    char *amatched = calloc((size_t)na + 1, 1);
    int rc = -1;
    if (!m || !dtrack || !amatched)
        goto done;
    if (t->ntracks + nd > t->cap_tracks) {
        int cap = 2 * (t->ntracks + nd) + 16;
        defect_track *p = realloc(t->tracks, (size_t)cap * sizeof *p);
        if (!p)
            goto done;
        t->tracks = p, t->cap_tracks = cap;
    }
    if (nd + na > t->cap_active) { /* the defects of now, plus tracks in their grace */
        int *p = realloc(t->active, (size_t)(nd + na) * 2 * sizeof *p);
        if (!p)
            goto done;
        t->active = p, t->cap_active = 2 * (nd + na);
    }
    size_t np = 0;
    for (int i = 0; i < na; i++) {
        const defect_track *k = &t->tracks[t->active[i]];
        const double pred = t->opts.drift * (time - k->t_seen);
        for (int j = 0; j < nd; j++) {
            const crest_defect *d = &r->defects[j];
            if (d->kind != k->kind)
                continue;
            const int dy = mimg(d->y - k->y, t->H);
            const double dx = mimg(d->x - k->x, t->W) - pred;
            if (dx >= -t->opts.back && dx <= t->opts.ahead && abs(dy) <= t->opts.side)
                m[np++] = (match){i, j, dx * dx + (double)dy * dy};
        }
    }
    qsort(m, np, sizeof *m, match_cmp);
    for (int j = 0; j < nd; j++)
        dtrack[j] = -1;
    for (size_t q = 0; q < np; q++)
        if (!amatched[m[q].a] && dtrack[m[q].d] < 0)
            amatched[m[q].a] = 1, dtrack[m[q].d] = t->active[m[q].a];
    /* unmatched tracks: into (or on in) their grace, or dead at their first miss;
     * those kept are collected at the front of active, in their old order */
    int kept = 0;
    for (int i = 0; i < na; i++)
        if (!amatched[i]) {
            defect_track *k = &t->tracks[t->active[i]];
            if (k->missed++ == 0)
                k->t_miss = time;
            if (k->missed > t->opts.grace)
                k->alive = 0, k->t_death = k->t_miss;
            else
                t->active[kept++] = t->active[i];
        }
    for (int j = 0; j < nd; j++) {
        const crest_defect *d = &r->defects[j];
        if (dtrack[j] < 0) {
            dtrack[j] = t->ntracks++;
            t->tracks[dtrack[j]] = (defect_track){d->kind, time, NAN, d->x, d->y, d->branch,
                                                  d->x, d->y, t->nsnap > 0, 1, 0, 0.0, time};
        }
        defect_track *k = &t->tracks[dtrack[j]];
        k->x = d->x, k->y = d->y, k->missed = 0, k->t_seen = time;
        t->active[kept + j] = dtrack[j];
    }
    t->nactive = kept + nd;
    t->nsnap++;
    t->t_last = time;
    rc = 0;
done:
    free(m);
    free(dtrack);
    free(amatched);
    return rc;
}

int tracker_report(const defect_tracker *t, tracker_stats *s)
{
    if (!t || !s)
        return -1;
    memset(s, 0, sizeof *s);
    s->snapshots = t->nsnap, s->tracks = t->ntracks, s->alive = t->nactive;
    double sum = 0;
    for (int i = 0; i < t->ntracks; i++) {
        const defect_track *k = &t->tracks[i];
        s->births += k->born_seen;
        s->deaths += !k->alive;
        if (k->born_seen && !k->alive) {
            const double life = k->t_death - k->t_birth;
            s->complete++, sum += life;
            s->max_life = life > s->max_life ? life : s->max_life;
        }
    }
    s->mean_life = s->complete ? sum / s->complete : 0.0;
    return 0;
}

int tracker_life_histogram(const defect_tracker *t, double bin, int *counts, int nbins)
{
    if (!t || !counts || !(bin > 0) || nbins < 1)
        return -1;
    memset(counts, 0, (size_t)nbins * sizeof *counts);
    int n = 0;
    for (int i = 0; i < t->ntracks; i++) {
        const defect_track *k = &t->tracks[i];
        if (!k->born_seen || k->alive)
            continue;
        const double b = floor((k->t_death - k->t_birth) / bin);
        counts[b >= nbins - 1 ? nbins - 1 : (int)b]++;
        n++;
    }
    return n;
}

void tracker_free(defect_tracker *t)
{
    if (!t)
        return;
    free(t->tracks);
    free(t->active);
    memset(t, 0, sizeof *t);
}
