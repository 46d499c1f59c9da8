/* sampler.h - the costly observables of a run, sampled at cadences of their
 * own (docs/observables.md, "During a run"):
 *
 *   observe_every  ripple measurements into observables.csv: wavelength,
 *                  density, crests, sigma, crest lines, orientation, kinks,
 *                  antikinks, defect density, and the drift of the pattern
 *                  since a snapshot taken `speed_lag` iterations before the
 *                  sample (a short lag, so that the drift stays well under
 *                  half a wavelength: pattern_shift in drift.h);
 *   track_every    defects fed to a tracker (tracker.h) for life-times.
 *
 * The run driver calls sampler_next_stop to know where it must stop, and at
 * every stop where sampler_due says so, sampler_step with the heights it
 * exported for all its outputs; nothing here touches the simulation, so
 * sampling never changes it.  The sampler owns its CSV and the drift snapshot.
 */
#ifndef RIPPLES_SAMPLER_H
#define RIPPLES_SAMPLER_H

#include <stdint.h>
#include <stdio.h>

#include "tracker.h"
#include "fsutil.h"
#include "params.h"

typedef struct {
    const ripples_params *p;
    uint64_t lag;            /* iterations between the drift snapshot and its sample */
    uint64_t next_obs, next_track;
    afile csv;               /* observables.csv */
    double *pre;             /* W*H: the drift snapshot */
    double *power;           /* W/2+1: a sample's spectrum along x (scratch) */
    uint64_t t_pre;
    int have_pre;
    defect_tracker tr;
    int tracking;
    double drift_sum;        /* cells, over the samples with a drift */
    double drift_time;       /* iterations those drifts span */
    int samples;
} sampler;

/* Opens dir/observables.csv (as .part until committed) and the tracker (p resolved: observe_every
 * >= 1; track_every 0 for none).  Returns 0, or -1 with a message in err. */
int sampler_open(sampler *sm, const ripples_params *p, const char *dir, char *err, size_t errlen);

/* The smallest iteration > t at which the sampler needs the driver to stop
 * (UINT64_MAX if none before the end of the run). */
uint64_t sampler_next_stop(const sampler *sm, uint64_t t);

/* 1 if sampler_step has work at iteration t: the drift snapshot, a sample row
 * (always at the run's last iteration) or a tracker update; else 0. */
int sampler_due(const sampler *sm, uint64_t t);

/* 1 if sampler_step at iteration t measures the heights (a sample row or a
 * tracker update) and so reads its rough; 0 when only the drift snapshot, or
 * nothing, is due. */
int sampler_measures(const sampler *sm, uint64_t t);

/* Does whatever is due at iteration t, from h, the heights at t (W*H of the
 * run's parameters, row-major), and rough, their rms roughness (observe.h;
 * crests are traced with half of it as prominence; not read, so any value,
 * where sampler_measures gives 0).  Returns 0, or -1 with err. */
int sampler_step(sampler *sm, uint64_t t, const double *h, double rough, char *err,
                 size_t errlen);

/* Writes the run's totals as summary.ini lines: ripple_speed (cells per
 * iteration, the mean drift over all lagged pairs), ripple_speed_mcs, the
 * lag actually used (speed_lag_used: speed_lag clamped to observe_every/2), and
 * with tracking the tracker's statistics (defect_*), and the mean life of the
 * complete tracks born with a branch of >= 20 rows (defect_long_*), since
 * the paper finds life-times growing with branch length. */
void sampler_summary(const sampler *sm, FILE *f);

/* Commits observables.csv and, with tracking, writes dir/defects.csv: one
 * row per track (kind, birth, death, life, where first seen, branch length
 * at birth, where last seen, born_seen, alive).  Returns 0, or -1 with err. */
int sampler_commit(sampler *sm, const char *dir, char *err, size_t errlen);

/* Frees everything; an uncommitted CSV is closed and left as .part. */
void sampler_free(sampler *sm);

#endif
