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
 *
 * The measurements are made off the driver's thread where they can be: a
 * step copies the heights into a job, and a worker thread of the lowest
 * scheduling priority (SCHED_IDLE) measures the jobs in order while the
 * simulation goes on, so that they take the time that the simulation's
 * threads leave idle (at the barriers of the coloured scheme) instead of
 * stopping it.  The driver's thread writes every result itself, in the
 * order of the samples, so observables.csv, the tracker and the drift come
 * out the same, byte for byte, as measuring each at its step.  Where it
 * must have a result (the jobs' memory is full, or the run ends) and the
 * worker has not got to it, the driver measures it itself, and it measures
 * again one the worker took but has not finished within a few times the
 * usual time; while it waits for the worker's, it measures the later jobs
 * the worker has not taken.  A worker that gives nothing back for a quarter of a second
 * (other processes hold every core) is stopped, and the driver measures
 * every job from then on.  Where the simulation's threads hold every core
 * (the default: a thread per core) the worker gets no job: those threads
 * leave less idle time than the samples take, so a worker could only take
 * it from them, at a preemption each time, and the simulation's own team,
 * idle between advances, measures each job at once, on every core.  So it
 * does, where the team leaves a core to the worker, with short jobs (small
 * lattices) and with jobs several times longer than the simulation's time
 * between two samples (short runs of large lattices), which no worker
 * could keep up with.
 */
#ifndef RIPPLES_SAMPLER_H
#define RIPPLES_SAMPLER_H

#include <stdint.h>
#include <stdio.h>

#include <gsl/gsl_errno.h>

#include "tracker.h"
#include "fsutil.h"
#include "params.h"

/* The jobs and what the worker shares with the driver: on the heap, freed
 * by whichever of the two lets go of it last, so that the driver never
 * waits for a worker that the system keeps from running (sampler.c). */
typedef struct sampler_queue sampler_queue;

typedef struct {
    const ripples_params *p;
    uint64_t lag;            /* iterations between the drift snapshot and its sample */
    /* the schedule, the driver's alone */
    uint64_t next_obs, next_track;
    double *snap;            /* the drift snapshot of the coming sample, or NULL */
    uint64_t t_snap;
    /* the results, written by the driver in the samples' order */
    afile csv;               /* observables.csv */
    defect_tracker tr;
    int tracking;
    double drift_sum;        /* cells, over the samples with a drift */
    double drift_time;       /* iterations those drifts span */
    int samples;
    int team;                /* threads of the caller's team (sampler_open) */
    int team_all;            /* 1: the team holds every core the process may use */
    double team_limit;       /* TEAM_JOB_SECONDS (sampler.c); 0: no job to the team */
    double t_job_done;       /* when the last step with a job returned (0: none) */
    sampler_queue *q;        /* NULL: not open */
    double *power;           /* W/2+1: the driver's scratch for a spectrum */
    crests_scratch *cs;      /* the driver's (and its team's) for the crest lines */
    gsl_error_handler_t *gsl_old; /* GSL's error handler before sampler_open */
} sampler;

/* The most bytes of height copies that the jobs of a W x H run's sampler
 * hold at once with a worker (0 where it gets none): the run's memory
 * estimate counts them. */
double sampler_copy_bytes(int W, int H);

/* About the most bytes the analyses of a W x H run's samples keep between
 * samples (each measuring thread's crest-line scratch: crests.h), for the
 * run's memory estimate. */
double sampler_scratch_bytes(int W, int H);

/* Opens dir/observables.csv (as .part until committed) and the tracker (p
 * resolved: observe_every >= 1; track_every 0 for none), with a worker
 * thread when `async` (and one can be started, and a sample's two copies
 * of the heights take at most 64 MiB: lattices up to 2048 x 2048; else
 * every job is measured in sampler_step, from the caller's heights).
 * `team`: the threads of an OpenMP team that the caller leaves idle
 * between its calls of sampler_step, such as the simulation's (1: none);
 * where it is 2 or more, a job is measured at once by that team instead
 * of the worker when the team holds every core the process may run on
 * (omp_get_num_procs), or the last job took less than a few milliseconds,
 * or several times longer than the caller spent between the two samples
 * (a worker could not keep up), the results the same.  GSL's error handler
 * stays off until sampler_free, so that no thread sets it while another
 * measures (drift.h).  Returns 0, or -1 with a message in err. */
int sampler_open(sampler *sm, const ripples_params *p, const char *dir, int async, int team,
                 char *err, size_t errlen);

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
 * run's parameters, row-major; copied, not kept), and rough, their rms
 * roughness (observe.h; crests are traced with half of it as prominence;
 * not read, so any value, where sampler_measures gives 0): takes the drift
 * snapshot, or queues the job, and writes the results of earlier jobs that
 * are ready.  Returns 0, or -1 with err (out of memory, a file that cannot
 * be written: the error of this job or of an earlier one). */
int sampler_step(sampler *sm, uint64_t t, const double *h, double rough, char *err,
                 size_t errlen);

/* 1 if the worker has had a job for a while without finishing it, and the
 * jobs are long ones (large lattices): the simulation's threads leave it
 * too little idle time.  The caller may then advance on one thread fewer
 * (ripples_set_active_threads), which leaves the worker a core, until this
 * says 0 again.  0 without a worker. */
int sampler_wants_core(sampler *sm);

/* Writes the results of every job queued so far (measuring those not yet
 * measured).  Returns 0, or -1 with err. */
int sampler_drain(sampler *sm, char *err, size_t errlen);

/* The mean drift of the pattern over every sample so far, in cells per
 * iteration (0 before the first drift): drains first.  Returns 0, or -1
 * with err. */
int sampler_drift(sampler *sm, double *drift, char *err, size_t errlen);

/* After sampler_drain (sampler_commit drains): writes the run's totals as
 * summary.ini lines: ripple_speed (cells per iteration, the mean drift over
 * all lagged pairs), ripple_speed_mcs, the lag actually used (speed_lag_used: speed_lag clamped to observe_every/2), and
 * with tracking the tracker's statistics (defect_*), and the mean life of the
 * complete tracks born with a branch of >= 20 rows (defect_long_*), since
 * the paper finds life-times growing with branch length. */
void sampler_summary(const sampler *sm, FILE *f);

/* Drains, then commits observables.csv and, with tracking, writes
 * dir/defects.csv: one row per track (kind, birth, death, life, where first seen, branch length
 * at birth, where last seen, born_seen, alive).  Returns 0, or -1 with err. */
int sampler_commit(sampler *sm, const char *dir, char *err, size_t errlen);

/* Tests only: the worker sleeps `us` microseconds before each job, so that
 * the driver measures jobs itself. */
void sampler_test_delay(sampler *sm, unsigned us);

/* Tests only: a job is measured at once by the team (sampler_open) when
 * the last one took less than `seconds` (the default is a few
 * milliseconds), or several times longer than the caller spent between
 * the two samples; 0: never.  So that a test can move jobs between the
 * team and the worker. */
void sampler_test_team_limit(sampler *sm, double seconds);

/* Stops the worker (without waiting for it) and frees everything; an uncommitted CSV gets the rows of
 * the jobs still queued (best effort: an error is not reported) and is
 * closed and left as .part. */
void sampler_free(sampler *sm);

#endif
