/* sampler.c - costly observables at their own cadences (contract in sampler.h). */
#include "sampler.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "analysis.h"
#include "drift.h"

int sampler_open(sampler *sm, const ripples_params *p, const char *dir, char *err, size_t errlen)
{
    memset(sm, 0, sizeof *sm);
    sm->p = p;
    const uint64_t mcs = (uint64_t)p->W * (uint64_t)p->H;
    /* a drift over one MCS stays well under half a wavelength at the defaults
     * (docs/observables.md); never more than half the sampling interval */
    sm->lag = p->speed_lag ? p->speed_lag : mcs;
    if (sm->lag > p->observe_every / 2)
        sm->lag = p->observe_every / 2;
    sm->next_track = p->track_every ? 0 : UINT64_MAX;
    const size_t n = (size_t)p->W * (size_t)p->H;
    sm->pre = malloc(n * sizeof *sm->pre);
    sm->power = malloc(((size_t)p->W / 2 + 1) * sizeof *sm->power);
    if (!sm->pre || !sm->power) {
        snprintf(err, errlen, "out of memory for the observables");
        sampler_free(sm);
        return -1;
    }
    tracker_opts to = tracker_opts_default();
    to.grace = p->track_grace;
    if (p->track_every && tracker_init(&sm->tr, p->W, p->H, &to) != 0) {
        snprintf(err, errlen, "cannot start the defect tracker");
        sampler_free(sm);
        return -1;
    }
    sm->tracking = p->track_every != 0;
    char path[RIPPLES_PATH_MAX + 32];
    snprintf(path, sizeof path, "%s/observables.csv", dir);
    if (afile_open(&sm->csv, path, err, errlen) != 0) {
        sampler_free(sm);
        return -1;
    }
    fprintf(sm->csv.f, "t,mcs,prominence,wavelength,density,crests,sigma,crest_lines,crest_length,"
            "orientation,kinks,antikinks,defect_density,drift_from,drift,speed\n");
    return 0;
}

/* Time of the drift snapshot of the sample at `obs` (0: none for t = 0). */
static uint64_t pre_time(const sampler *sm, uint64_t obs)
{
    return obs >= sm->lag && sm->lag > 0 ? obs - sm->lag : UINT64_MAX;
}

uint64_t sampler_next_stop(const sampler *sm, uint64_t t)
{
    uint64_t next = sm->next_obs > t ? sm->next_obs : UINT64_MAX;
    const uint64_t pre = pre_time(sm, sm->next_obs);
    if (!sm->have_pre && pre != UINT64_MAX && pre > t && pre < next)
        next = pre;
    if (sm->next_track > t && sm->next_track < next)
        next = sm->next_track;
    return next;
}

/* Appends one observables.csv row for the heights h at iteration t, crests of at
 * least prominence prom, and leaves the crests measured in *cr (the caller
 * frees them).  With a drift snapshot, the wavelength comes from the row
 * transforms the drift makes of h anyway (pattern_shift_spectrum): the same
 * row as measuring each apart. */
static int sample_row(sampler *sm, uint64_t t, const double *h, double prom,
                      crests_result *cr, char *err, size_t errlen)
{
    const int W = sm->p->W, H = sm->p->H;
    double k = 0, sig = NAN, sd = 0;
    int nrip = 0, rc_drift = -1, have_power = 0;
    double density;
    double drift = NAN, q;
    const int lagged = sm->have_pre && sm->t_pre < t;
    if (lagged)
        rc_drift = pattern_shift_spectrum(sm->pre, h, W, H, &drift, &q, sm->power, &have_power);
    const double lambda = have_power ? analysis_wavelength_of(sm->power, h, W, H, &k)
                        : analysis_wavelength(h, W, H, &k);
    const int rc_sig = analysis_sigma_density(h, W, H, prom, &sig, &sd, &nrip, &density);
    const int rc_cr = crests_measure(h, W, H, prom, cr);
    if (rc_sig != 0)
        sig = NAN;
    if (rc_cr != 0) {
        snprintf(err, errlen, "out of memory measuring crests");
        return -1;
    }
    double speed = NAN;
    uint64_t from = 0;
    if (lagged) {
        if (rc_drift == 0) {
            from = sm->t_pre;
            speed = drift / (double)(t - sm->t_pre);
            sm->drift_sum += drift;
            sm->drift_time += (double)(t - sm->t_pre);
        } else {
            drift = NAN;
        }
    }
    fprintf(sm->csv.f, "%llu,%.6f,%.6g,%.6g,%.6g,%.6g,%.6g,%d,%.6g,%.6g,%d,%d,%.6g,",
            (unsigned long long)t, (double)t / ((double)W * H), prom, lambda, density,
            density * W, sig, cr->nlines, cr->mean_length, cr->orientation, cr->nkinks,
            cr->nantikinks, cr->defect_density);
    if (isnan(drift))
        fprintf(sm->csv.f, ",,\n");
    else
        fprintf(sm->csv.f, "%llu,%.6g,%.6g\n", (unsigned long long)from, drift, speed);
    sm->samples++;
    return afile_flush(&sm->csv, err, errlen);
}

/* What is due at t: a sample row (bit 0), a tracker update (bit 1), the
 * drift snapshot (bit 2). */
static int due_mask(const sampler *sm, uint64_t t)
{
    const uint64_t pre = pre_time(sm, sm->next_obs);
    return (t >= sm->next_obs || t == sm->p->iters) | (sm->tracking && t >= sm->next_track) << 1 |
           (!sm->have_pre && pre != UINT64_MAX && t >= pre) << 2;
}

int sampler_due(const sampler *sm, uint64_t t)
{
    return due_mask(sm, t) != 0;
}

int sampler_measures(const sampler *sm, uint64_t t)
{
    return (due_mask(sm, t) & 3) != 0;
}

int sampler_step(sampler *sm, uint64_t t, const double *h, double rough, char *err,
                 size_t errlen)
{
    const ripples_params *p = sm->p;
    const int due = due_mask(sm, t);
    const double prom = 0.5 * rough; /* ripples analyze's default */
    crests_result cr;
    int have_cr = 0; /* the sample's crests, which a tracker update due too reuses */
    if (due & 1) {
        if (sample_row(sm, t, h, prom, &cr, err, errlen) != 0) {
            crests_result_free(&cr);
            return -1;
        }
        have_cr = 1;
        sm->have_pre = 0;
        sm->next_obs = (t / p->observe_every + 1) * p->observe_every;
    } else if (due & 4) {
        memcpy(sm->pre, h, (size_t)p->W * (size_t)p->H * sizeof *sm->pre);
        sm->t_pre = t;
        sm->have_pre = 1;
    }
    if (due & 2) {
        /* the match window moves with the pattern's measured drift (upwind at
         * the defaults: docs/observables.md) */
        if (sm->drift_time > 0)
            sm->tr.opts.drift = sm->drift_sum / sm->drift_time;
        if ((!have_cr && crests_measure(h, p->W, p->H, prom, &cr) != 0) ||
            tracker_update(&sm->tr, &cr, (double)t) != 0) {
            crests_result_free(&cr);
            snprintf(err, errlen, "defect tracking failed at iteration %llu (out of memory?)",
                     (unsigned long long)t);
            return -1;
        }
        have_cr = 1;
        sm->next_track = (t / p->track_every + 1) * p->track_every;
    }
    if (have_cr)
        crests_result_free(&cr);
    return 0;
}

void sampler_summary(const sampler *sm, FILE *f)
{
    const double mcs = (double)sm->p->W * (double)sm->p->H;
    fprintf(f, "speed_lag_used = %llu\n", (unsigned long long)sm->lag); /* after the clamp */
    if (sm->drift_time > 0)
        fprintf(f, "ripple_speed = %.6g\nripple_speed_mcs = %.6g\n",
                sm->drift_sum / sm->drift_time, mcs * sm->drift_sum / sm->drift_time);
    else
        fprintf(f, "ripple_speed = nan\nripple_speed_mcs = nan\n");
    if (!sm->tracking)
        return;
    tracker_stats st;
    tracker_report(&sm->tr, &st);
    fprintf(f, "defect_snapshots = %d\ndefect_tracks = %d\ndefect_births = %d\n"
            "defect_deaths = %d\ndefect_complete = %d\ndefect_alive = %d\n"
            "defect_mean_life = %.6g\ndefect_max_life = %.6g\n", st.snapshots, st.tracks,
            st.births, st.deaths, st.complete, st.alive, st.mean_life, st.max_life);
    int nlong = 0;
    double sum = 0;
    for (int i = 0; i < sm->tr.ntracks; i++) {
        const defect_track *k = &sm->tr.tracks[i];
        if (k->born_seen && !k->alive && k->branch0 >= 20) {
            nlong++;
            sum += k->t_death - k->t_birth;
        }
    }
    fprintf(f, "defect_long_tracks = %d\ndefect_long_mean_life = %.6g\n", nlong,
            nlong ? sum / nlong : 0.0);
}

int sampler_commit(sampler *sm, const char *dir, char *err, size_t errlen)
{
    if (afile_commit(&sm->csv, err, errlen) != 0)
        return -1;
    if (!sm->tracking)
        return 0;
    char path[RIPPLES_PATH_MAX + 32];
    snprintf(path, sizeof path, "%s/defects.csv", dir);
    afile a;
    if (afile_open(&a, path, err, errlen) != 0)
        return -1;
    fprintf(a.f, "track,kind,t_birth,t_death,life,x0,y0,branch0,x,y,born_seen,alive\n");
    for (int i = 0; i < sm->tr.ntracks; i++) {
        const defect_track *k = &sm->tr.tracks[i];
        fprintf(a.f, "%d,%s,%.17g,", i, k->kind == DEFECT_KINK ? "kink" : "antikink", k->t_birth);
        if (k->alive) /* no death, no life yet: two empty fields */
            fprintf(a.f, ",");
        else
            fprintf(a.f, "%.17g,%.17g", k->t_death, k->t_death - k->t_birth);
        fprintf(a.f, ",%d,%d,%d,%d,%d,%d,%d\n", k->x0, k->y0, k->branch0, k->x, k->y,
                k->born_seen, k->alive);
    }
    return afile_commit(&a, err, errlen);
}

void sampler_free(sampler *sm)
{
    if (sm->csv.f)
        fclose(sm->csv.f);
    sm->csv.f = NULL;
    free(sm->pre);
    free(sm->power);
    if (sm->tracking)
        tracker_free(&sm->tr);
    memset(sm, 0, sizeof *sm);
}
