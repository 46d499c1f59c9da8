/* sampler.c - costly observables at their own cadences, measured off the
 * driver's thread (contract in sampler.h).
 *
 * The driver and the worker share no lock: a worker of the lowest priority
 * that held one when it lost its core would stop the driver until the
 * system ran it again, which on a busy machine may take long.  Jobs go to
 * the worker and come back through two single-producer rings, a job's
 * state moves by compare-and-swap (whoever moves it out of JOB_QUEUED or
 * JOB_WORKER first measures it), and the worker only ever waits on a
 * semaphore that the driver posts without waiting.  A job and its heights
 * belong to the driver except between its handing over and its return;
 * the worker gives back every job it takes, and a job handed over is freed
 * only once it is back, so the worker never reads freed memory.  The queue
 * goes with the last of the two to let go of it, with the jobs still on its
 * rings. */
#define _GNU_SOURCE /* SCHED_IDLE, beside the build's _POSIX_C_SOURCE */
#include "sampler.h"

#include <errno.h>
#include <math.h>
#include <pthread.h>
#include <sched.h>
#include <semaphore.h>
#include <stdatomic.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>
#ifdef _OPENMP
#include <omp.h>
#endif

#include "analysis.h"
#include "crests.h"
#include "drift.h"

/* The jobs not yet written (and, at most as many again, those written but
 * still held by a worker that has not got to them) take at most QUEUE_BYTES
 * of heights, and are at most QUEUE_MAX; a lattice whose one job passes
 * QUEUE_BYTES gets no worker. */
#define QUEUE_BYTES ((size_t)64 << 20)
#define QUEUE_MAX 8
/* A ring's slots: more than QUEUE_MAX, a power of two. */
#define RING 16
/* A worker with jobs that gives none back for this long is stopped: the
 * machine leaves it no idle time (on an idle one it gives one back every
 * few sample intervals). */
#define WORKER_STALL_SECONDS 0.25
/* sampler_wants_core: a job the worker has had for this long without
 * finishing it, where the jobs take at least WANT_CORE_JOB_SECONDS, is a
 * sign that the simulation's threads leave it too little idle time.
 * Shorter jobs (small lattices) fit the idle time at the barriers, and
 * taking a thread from the simulation for them cost more than it gave. */
#define WANT_CORE_SECONDS 0.01
#define WANT_CORE_JOB_SECONDS 0.02
/* A job is measured at once by the caller's team (sampler_open) when the
 * team holds every core the process may run on: a worker could then only
 * take its time from the simulation's threads, whose barriers leave less
 * idle time than the samples need, each of its turns costing them a
 * preemption and their caches, and while it falls behind the simulation
 * gives it a core (sampler_wants_core) and runs on the others; the team's
 * sections measure the job on every core and cost less (on small lattices
 * and large ones, short runs and long: docs/performance.md, "Outputs").
 * Where the team leaves a core free, the worker has it: the jobs go there
 * and overlap the simulation, except where the last one took the team less
 * than TEAM_JOB_SECONDS, or more than TEAM_AWAY_RATIO times what the caller
 * spent between the two samples (advancing), where even a worker with a
 * core of its own leaves the samples to dominate. */
#define TEAM_JOB_SECONDS 0.005
#define TEAM_AWAY_RATIO 3.0

/* What measuring a job gives: everything a row and a tracker update need. */
typedef struct {
    int rc_drift, rc_sig, rc_cr, nrip;
    double drift, q, lambda, k, sig, sd, density;
    crests_result cr;
} job_result;

/* A job's state: queued; being measured by the worker; measured by it
 * (its result in wr); taken by the driver (measured or dropped there). */
enum { JOB_QUEUED, JOB_WORKER, JOB_DONE, JOB_DRIVER };

typedef struct {
    uint64_t t, t_pre;
    int due;          /* bit 0 a sample row, bit 1 a tracker update */
    int lagged;       /* a sample with a drift snapshot taken at t_pre < t */
    double rough;
    const double *h;  /* its heights: own_h, or the caller's (measured in the step) */
    double *own_h, *pre; /* the buffers it owns: its copy of the heights (NULL:
                          * none), its drift snapshot (NULL: none) */
    _Atomic int state;
    job_result wr;    /* the worker's result, once JOB_DONE */
    double wr_seconds;
    job_result dr;    /* the driver's, where it measured */
    /* the driver's alone */
    int handed;       /* went to the worker */
    double t_handed;  /* when */
    int returned;     /* came back from it */
    int written;      /* its results written (or dropped after a failure) */
} sampler_job;

/* A ring of job pointers with one producer and one consumer. */
typedef struct {
    sampler_job *slot[RING];
    _Atomic unsigned head, tail; /* the consumer's and the producer's counts */
} spsc;

struct sampler_queue {
    /* shared with the worker */
    spsc todo;               /* driver -> worker */
    spsc back;               /* worker -> driver: every job it took off todo */
    sem_t todo_sem;          /* posted for each job on todo, and for quit */
    _Atomic int quit;
    _Atomic int refs;        /* the driver's and the worker's */
    _Atomic unsigned delay_us; /* tests only (sampler_test_delay) */
    int W, H;
    size_t n_heights;
    /* the driver's alone */
    sampler_job *fifo[QUEUE_MAX]; /* the jobs not yet written, in order */
    int cap, head, n;
    int out;                 /* jobs handed over and not yet back */
    double *pool[2 * QUEUE_MAX + 2]; /* height buffers for reuse */
    int npool;
    double job_seconds;      /* the last measuring time of a job */
    double progress_t;       /* when the worker last gave a job back, or got
                              * one with none out */
    int async;               /* a worker runs */
    int have_sem;            /* todo_sem was made */
};

static int spsc_push(spsc *r, sampler_job *j)
{
    const unsigned t = atomic_load_explicit(&r->tail, memory_order_relaxed);
    if (t - atomic_load_explicit(&r->head, memory_order_acquire) == RING)
        return 0;
    r->slot[t % RING] = j;
    atomic_store_explicit(&r->tail, t + 1, memory_order_release);
    return 1;
}

static sampler_job *spsc_pop(spsc *r)
{
    const unsigned h = atomic_load_explicit(&r->head, memory_order_relaxed);
    if (h == atomic_load_explicit(&r->tail, memory_order_acquire))
        return NULL;
    sampler_job *j = r->slot[h % RING];
    atomic_store_explicit(&r->head, h + 1, memory_order_release);
    return j;
}

static double now_seconds(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

/* A copy of the queue's n_heights heights h (the driver's), in a buffer of
 * the pool when there is one (a fresh buffer of this size costs page
 * faults); NULL when out of memory. */
static double *buf_new(sampler_queue *q, const double *h)
{
    double *b = q->npool > 0 ? q->pool[--q->npool] : malloc(q->n_heights * sizeof *b);
    if (b)
        memcpy(b, h, q->n_heights * sizeof *b);
    return b;
}

/* Gives buffer b (NULL: none) back to the pool (the driver's). */
static void buf_drop(sampler_queue *q, double *b)
{
    if (b && q->npool < (int)(sizeof q->pool / sizeof *q->pool))
        q->pool[q->npool++] = b;
    else
        free(b);
}

/* Frees job j from whichever thread holds it last (pool: the driver's
 * pool, NULL from the worker): its heights, and the worker's result when
 * nobody took it. */
static void job_free(sampler_queue *pool, sampler_job *j)
{
    if (!j->written && atomic_load(&j->state) == JOB_DONE)
        crests_result_free(&j->wr.cr);
    if (pool) {
        buf_drop(pool, j->own_h);
        buf_drop(pool, j->pre);
    } else {
        free(j->own_h);
        free(j->pre);
    }
    free(j);
}

/* Frees the queue and every job still on its rings (its last reference
 * gone: no thread uses it). */
static void queue_free(sampler_queue *q)
{
    sampler_job *j;
    while ((j = spsc_pop(&q->todo)) != NULL)
        job_free(NULL, j);
    while ((j = spsc_pop(&q->back)) != NULL)
        job_free(NULL, j);
    for (int i = 0; i < q->npool; i++)
        free(q->pool[i]);
    if (q->have_sem)
        sem_destroy(&q->todo_sem);
    free(q);
}

/* Lets go of q, freeing it with the last reference. */
static void queue_release(sampler_queue *q)
{
    if (atomic_fetch_sub(&q->refs, 1) == 1)
        queue_free(q);
}

/* Measures job j into *r from its heights alone, with `power` (W/2+1) and
 * cs (the crest lines' memory) as scratch: a function of the job only, so
 * that the worker and the driver may measure two jobs at once, and either
 * of them any job.  With a drift snapshot the wavelength comes from the row
 * transforms the drift makes of h anyway (pattern_shift_spectrum): the same
 * value as measuring each apart.  Its three independent parts (sigma and
 * the crest density, the crest lines, the drift and the wavelength) are
 * sections of a team of `threads` (1: the caller's thread alone, in that
 * order); each is the same call on the same inputs, so the results do not
 * depend on the team. */
static void measure(int W, int H, const sampler_job *j, double *power, crests_scratch *cs,
                    job_result *r, int threads)
{
    const double *h = j->h, prom = 0.5 * j->rough; /* ripples analyze's default */
    memset(r, 0, sizeof *r);
    r->rc_drift = -1;
    r->drift = NAN;
    r->sig = NAN;
#pragma omp parallel sections num_threads(threads) if (threads > 1)
    {
#pragma omp section
        if (j->due & 1)
            r->rc_sig = analysis_sigma_density(h, W, H, prom, &r->sig, &r->sd, &r->nrip,
                                               &r->density);
#pragma omp section
        if (j->due & 3) /* in the caller's memory */
            r->rc_cr = crests_measure_in(h, W, H, prom, cs, &r->cr);
#pragma omp section
        if (j->due & 1) {
            int have_power = 0;
            if (j->lagged)
                r->rc_drift = pattern_shift_spectrum(j->pre, h, W, H, &r->drift, &r->q, power,
                                                     &have_power);
            r->lambda = have_power ? analysis_wavelength_of(power, h, W, H, &r->k)
                                   : analysis_wavelength(h, W, H, &r->k);
        }
    }
}

/* Writes job j's results *r: its observables.csv row, its drift into the
 * run's mean, its crests into the tracker.  Frees *r's crests.  Returns 0,
 * or -1 with err. */
static int write_results(sampler *sm, const sampler_job *j, job_result *r, char *err,
                         size_t errlen)
{
    const int W = sm->p->W, H = sm->p->H;
    int rc = 0;
    if (j->due & 1) {
        if (r->rc_cr != 0) {
            snprintf(err, errlen, "out of memory measuring crests");
            rc = -1;
            goto out;
        }
        const crests_result *cr = &r->cr;
        double drift = NAN, speed = NAN;
        uint64_t from = 0;
        if (j->lagged && r->rc_drift == 0) {
            drift = r->drift;
            from = j->t_pre;
            speed = drift / (double)(j->t - j->t_pre);
            sm->drift_sum += drift;
            sm->drift_time += (double)(j->t - j->t_pre);
        }
        const double sig = r->rc_sig != 0 ? NAN : r->sig;
        fprintf(sm->csv.f, "%llu,%.6f,%.6g,%.6g,%.6g,%.6g,%.6g,%d,%.6g,%.6g,%d,%d,%.6g,",
                (unsigned long long)j->t, (double)j->t / ((double)W * H), 0.5 * j->rough,
                r->lambda, r->density, r->density * W, sig, cr->nlines, cr->mean_length,
                cr->orientation, cr->nkinks, cr->nantikinks, cr->defect_density);
        if (isnan(drift))
            fprintf(sm->csv.f, ",,\n");
        else
            fprintf(sm->csv.f, "%llu,%.6g,%.6g\n", (unsigned long long)from, drift, speed);
        sm->samples++;
        if (afile_flush(&sm->csv, err, errlen) != 0) {
            rc = -1;
            goto out;
        }
    }
    if (j->due & 2) {
        /* the match window moves with the pattern's measured drift (upwind at
         * the defaults: docs/observables.md) */
        if (sm->drift_time > 0)
            sm->tr.opts.drift = sm->drift_sum / sm->drift_time;
        if (r->rc_cr != 0 || tracker_update(&sm->tr, &r->cr, (double)j->t) != 0) {
            snprintf(err, errlen, "defect tracking failed at iteration %llu (out of memory?)",
                     (unsigned long long)j->t);
            rc = -1;
        }
    }
out:
    crests_result_free(&r->cr);
    return rc;
}

/* The worker: takes each job off todo, measures it unless the driver has
 * taken it (or quit is set), and gives it back, until quit with todo
 * empty.  Every job goes back, so that only the driver (or the last to let
 * go of the queue) frees a job. */
static void *worker_main(void *arg)
{
    sampler_queue *q = arg;
#ifdef SCHED_IDLE
    /* best effort: at the normal priority it measured in the simulation's
     * time instead of in its idle time, and nice 19 still slowed it */
    const struct sched_param sp = {0};
    pthread_setschedparam(pthread_self(), SCHED_IDLE, &sp);
#endif
    double *power = malloc(((size_t)q->W / 2 + 1) * sizeof *power);
    crests_scratch *cs = crests_scratch_new();
    for (;;) {
        while (sem_wait(&q->todo_sem) != 0 && errno == EINTR)
            ;
        sampler_job *j = spsc_pop(&q->todo);
        const int quit = atomic_load(&q->quit);
        if (!j && quit)
            break;
        if (!j)
            continue;
        int expect = JOB_QUEUED;
        if (power && cs && !quit &&
            atomic_compare_exchange_strong(&j->state, &expect, JOB_WORKER)) {
            const unsigned delay = atomic_load(&q->delay_us);
            if (delay) {
                const struct timespec d = {(time_t)(delay / 1000000u),
                                           1000L * (long)(delay % 1000000u)};
                nanosleep(&d, NULL);
            }
            const double t0 = now_seconds();
            measure(q->W, q->H, j, power, cs, &j->wr, 1);
            j->wr_seconds = now_seconds() - t0;
            expect = JOB_WORKER;
            if (!atomic_compare_exchange_strong(&j->state, &expect, JOB_DONE))
                crests_result_free(&j->wr.cr); /* the driver measured it meanwhile */
        }
        spsc_push(&q->back, j); /* room: at most cap < RING jobs are out */
    }
    free(power);
    crests_scratch_free(cs);
    queue_release(q);
    return NULL;
}

/* Takes back the jobs the worker has finished with: each is freed if
 * already written (the driver's). */
static void take_back(sampler_queue *q)
{
    sampler_job *j;
    while ((j = spsc_pop(&q->back)) != NULL) {
        q->out--;
        q->progress_t = now_seconds();
        j->returned = 1;
        if (j->written)
            job_free(q, j);
    }
}

/* Measures job j (moved to JOB_DRIVER by the caller) on the driver's
 * thread, or its team of `threads`, into its dr, timing it for the waits
 * and for TEAM_JOB_SECONDS; returns its dr. */
static job_result *measure_here(sampler *sm, sampler_job *j, int threads)
{
    sampler_queue *q = sm->q;
    const double t0 = now_seconds();
    measure(q->W, q->H, j, sm->power, sm->cs, &j->dr, threads);
    q->job_seconds = now_seconds() - t0;
    return &j->dr;
}

/* How long the driver waits, from now, for a job the worker is measuring
 * before it measures the job itself: a few times the last job's time. */
static double wait_until(const sampler_queue *q)
{
    return now_seconds() + 3.0 * q->job_seconds + 1e-3;
}

/* Measures here the oldest job after the head that nobody has taken yet
 * (the driver waits on the head meanwhile, and the worker's core is not
 * the one the driver runs on); 1 if there was one. */
static int help(sampler *sm)
{
    sampler_queue *q = sm->q;
    for (int k = 1; k < q->n; k++) {
        sampler_job *l = q->fifo[(q->head + k) % q->cap];
        int expect = JOB_QUEUED;
        if (atomic_compare_exchange_strong(&l->state, &expect, JOB_DRIVER)) {
            measure_here(sm, l, 1);
            return 1;
        }
    }
    return 0;
}

/* Makes job j (the head) ready for writing and returns its results: the
 * worker's, or the driver's own where it measures j here: when the worker
 * has not taken it, or has taken it but not finished within a few times
 * the last job's time (other processes may be keeping it off the cores).
 * While the worker is on j, the driver measures the later jobs nobody has
 * taken (help), rather than wait with a core left idle. */
static job_result *need(sampler *sm, sampler_job *j)
{
    sampler_queue *q = sm->q;
    double until = wait_until(q);
    for (;;) {
        int s = atomic_load(&j->state);
        if (s == JOB_DONE) {
            q->job_seconds = j->wr_seconds;
            return &j->wr;
        }
        if (s == JOB_DRIVER)
            return &j->dr;
        if ((s == JOB_QUEUED || now_seconds() >= until) &&
            atomic_compare_exchange_strong(&j->state, &s, JOB_DRIVER))
            return measure_here(sm, j, 1);
        if (s == JOB_WORKER && atomic_load(&j->state) == JOB_WORKER) {
            if (help(sm)) { /* the wait starts again from here */
                until = wait_until(q);
                continue;
            }
            const struct timespec d = {0, 50000}; /* the worker is on it: look again soon */
            nanosleep(&d, NULL);
        }
    }
}

/* Ends the oldest job: written (or dropped), off the fifo, freed unless the
 * worker still has it. */
static void retire_head(sampler_queue *q)
{
    sampler_job *j = q->fifo[q->head];
    j->written = 1;
    q->head = (q->head + 1) % q->cap;
    q->n--;
    if (!j->handed || j->returned)
        job_free(q, j);
}

/* Drops the jobs not yet written, after a failed write: takes each from
 * the worker and frees its result (the worker's, or the driver's where it
 * measured one while waiting: help; a job's dr is zero until measured). */
static void drop_all(sampler_queue *q)
{
    while (q->n > 0) {
        sampler_job *j = q->fifo[q->head];
        int s = atomic_load(&j->state);
        while ((s == JOB_QUEUED || s == JOB_WORKER) &&
               !atomic_compare_exchange_strong(&j->state, &s, JOB_DRIVER))
            ;
        if (s == JOB_DONE)
            crests_result_free(&j->wr.cr);
        crests_result_free(&j->dr.cr);
        retire_head(q);
    }
}

/* Writes the oldest job's results, measuring it first if need be. */
static int write_head(sampler *sm, char *err, size_t errlen)
{
    sampler_job *j = sm->q->fifo[sm->q->head];
    const int rc = write_results(sm, j, need(sm, j), err, errlen);
    retire_head(sm->q);
    take_back(sm->q);
    return rc;
}

/* Writes the results of the oldest jobs: of all of them with `all`, else
 * of those ready, in order.  Returns 0, or -1 with err (the jobs after a
 * failed one are dropped unwritten). */
static int write_ready(sampler *sm, int all, char *err, size_t errlen)
{
    sampler_queue *q = sm->q;
    take_back(q);
    while (q->n > 0 && (all || atomic_load(&q->fifo[q->head]->state) == JOB_DONE)) {
        if (write_head(sm, err, errlen) != 0) {
            drop_all(q);
            return -1;
        }
    }
    return 0;
}

/* The jobs of n heights each (a copy and a drift snapshot) that fit
 * QUEUE_BYTES, 1 to QUEUE_MAX. */
static int queue_cap(size_t n)
{
    const size_t fit = QUEUE_BYTES / (2 * n * sizeof(double));
    return fit < 1 ? 1 : fit > QUEUE_MAX ? QUEUE_MAX : (int)fit;
}

/* 1 if W x H samples get a worker: one job fits QUEUE_BYTES. */
static int worker_size(int W, int H)
{
    return 2 * (size_t)W * (size_t)H * sizeof(double) <= QUEUE_BYTES;
}

/* Contract in sampler.h. */
double sampler_copy_bytes(int W, int H)
{
    const size_t n = (size_t)W * (size_t)H;
    return worker_size(W, H) ? 2.0 * queue_cap(n) * 2.0 * (double)n * sizeof(double) : 0.0;
}

/* Contract in sampler.h: the driver's and, where there is one, the
 * worker's. */
double sampler_scratch_bytes(int W, int H)
{
    return (worker_size(W, H) ? 2.0 : 1.0) * crests_scratch_bytes(W, H);
}

/* A queue for W x H heights with the driver's reference; NULL when out of
 * memory. */
static sampler_queue *queue_new(int W, int H)
{
    sampler_queue *q = calloc(1, sizeof *q);
    if (!q)
        return NULL;
    q->W = W, q->H = H;
    q->n_heights = (size_t)W * (size_t)H;
    q->cap = queue_cap(q->n_heights);
    atomic_init(&q->refs, 1);
    atomic_init(&q->quit, 0);
    atomic_init(&q->delay_us, 0);
    atomic_init(&q->todo.head, 0);
    atomic_init(&q->todo.tail, 0);
    atomic_init(&q->back.head, 0);
    atomic_init(&q->back.tail, 0);
    return q;
}

int sampler_open(sampler *sm, const ripples_params *p, const char *dir, int async, int team,
                 char *err, size_t errlen)
{
    memset(sm, 0, sizeof *sm);
    sm->p = p;
    sm->team = team;
    sm->team_limit = TEAM_JOB_SECONDS;
#ifdef _OPENMP
    sm->team_all = team > 1 && team >= omp_get_num_procs();
#endif
    const uint64_t mcs = (uint64_t)p->W * (uint64_t)p->H;
    /* a drift over one MCS stays well under half a wavelength at the defaults
     * (docs/observables.md); never more than half the sampling interval */
    sm->lag = p->speed_lag ? p->speed_lag : mcs;
    if (sm->lag > p->observe_every / 2)
        sm->lag = p->observe_every / 2;
    sm->next_track = p->track_every ? 0 : UINT64_MAX;
    sm->power = malloc(((size_t)p->W / 2 + 1) * sizeof *sm->power);
    sm->cs = crests_scratch_new();
    sm->q = sm->power && sm->cs ? queue_new(p->W, p->H) : NULL;
    if (!sm->q) {
        free(sm->power);
        crests_scratch_free(sm->cs);
        memset(sm, 0, sizeof *sm);
        snprintf(err, errlen, "out of memory for the observables");
        return -1;
    }
    sm->gsl_old = gsl_set_error_handler_off();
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
    /* without a thread every job is measured where it is queued: where one
     * job's heights and snapshot pass QUEUE_BYTES (a thread could not keep
     * up with samples that large, and the copies would only add memory),
     * or without a semaphore (macOS).  The thread is never waited for
     * (sampler_free), so detached. */
    const int small = worker_size(p->W, p->H);
    if (async && small && sem_init(&sm->q->todo_sem, 0, 0) == 0) {
        pthread_t th;
        sm->q->have_sem = 1;
        atomic_fetch_add(&sm->q->refs, 1);
        if (pthread_create(&th, NULL, worker_main, sm->q) == 0) {
            pthread_detach(th);
            sm->q->async = 1;
        } else {
            atomic_fetch_sub(&sm->q->refs, 1);
        }
    }
    return 0;
}

static uint64_t pre_time(const sampler *sm, uint64_t obs)
{
    return obs >= sm->lag && sm->lag > 0 ? obs - sm->lag : UINT64_MAX;
}

uint64_t sampler_next_stop(const sampler *sm, uint64_t t)
{
    uint64_t next = sm->next_obs > t ? sm->next_obs : UINT64_MAX;
    const uint64_t pre = pre_time(sm, sm->next_obs);
    if (!sm->snap && pre != UINT64_MAX && pre > t && pre < next)
        next = pre;
    if (sm->next_track > t && sm->next_track < next)
        next = sm->next_track;
    return next;
}

/* What is due at t: a sample row (bit 0), a tracker update (bit 1), the
 * drift snapshot (bit 2). */
static int due_mask(const sampler *sm, uint64_t t)
{
    const uint64_t pre = pre_time(sm, sm->next_obs);
    return (t >= sm->next_obs || t == sm->p->iters) | (sm->tracking && t >= sm->next_track) << 1 |
           (!sm->snap && pre != UINT64_MAX && t >= pre) << 2;
}

int sampler_due(const sampler *sm, uint64_t t)
{
    return due_mask(sm, t) != 0;
}

int sampler_measures(const sampler *sm, uint64_t t)
{
    return (due_mask(sm, t) & 3) != 0;
}


/* Whether the worker has jobs but has given none back for
 * WORKER_STALL_SECONDS: other processes keep it off every core. */
static int stalled(const sampler_queue *q)
{
    return q->out > 0 && now_seconds() - q->progress_t > WORKER_STALL_SECONDS;
}

/* Tells the worker to end (it gives back what it holds); the driver
 * measures every job from here on.  A thread of the lowest priority left
 * on a busy machine would also hold up the process's exit, which waits
 * for every thread to be run once more. */
static void stop_worker(sampler_queue *q)
{
    q->async = 0;
    atomic_store(&q->quit, 1);
    sem_post(&q->todo_sem);
}

int sampler_step(sampler *sm, uint64_t t, const double *h, double rough, char *err,
                 size_t errlen)
{
    const ripples_params *p = sm->p;
    sampler_queue *q = sm->q;
    const int due = due_mask(sm, t);
    if ((due & 5) == 4) { /* the snapshot of a sample not due now */
        sm->snap = buf_new(q, h);
        sm->t_snap = t;
        if (!sm->snap) {
            snprintf(err, errlen, "out of memory for the drift snapshot");
            return -1;
        }
    }
    if (!(due & 3))
        return write_ready(sm, 0, err, errlen);
    /* full: the oldest job's results first */
    if (write_ready(sm, 0, err, errlen) != 0)
        return -1;
    if (q->n == q->cap && write_head(sm, err, errlen) != 0) {
        drop_all(q);
        return -1;
    }
    /* a job not handed to the worker is measured before this returns: it
     * reads the caller's heights.  One for the team (TEAM_JOB_SECONDS) is
     * measured after the earlier jobs (their results are written in order). */
    const double away = sm->t_job_done > 0 ? now_seconds() - sm->t_job_done : HUGE_VAL;
    const int at_once = sm->team > 1 && sm->team_limit > 0 &&
                        (sm->team_all || q->job_seconds < sm->team_limit ||
                         q->job_seconds > TEAM_AWAY_RATIO * away);
    const int hand = q->async && !at_once;
    if (at_once && write_ready(sm, 1, err, errlen) != 0)
        return -1;
    sampler_job *j = calloc(1, sizeof *j);
    double *c = j && hand ? buf_new(q, h) : NULL;
    if (!j || (hand && !c)) {
        free(j);
        snprintf(err, errlen, "out of memory for the observables");
        return -1;
    }
    j->t = t;
    j->due = due & 3;
    j->rough = rough;
    j->own_h = c;
    j->h = c ? c : h;
    atomic_init(&j->state, JOB_QUEUED);
    if (due & 1) { /* the sample takes the snapshot, used or not */
        j->lagged = sm->snap && sm->t_snap < t;
        j->t_pre = sm->t_snap;
        j->pre = j->lagged ? sm->snap : NULL;
        if (!j->lagged)
            buf_drop(q, sm->snap);
        sm->snap = NULL;
        sm->next_obs = (t / p->observe_every + 1) * p->observe_every;
    }
    if (due & 2)
        sm->next_track = (t / p->track_every + 1) * p->track_every;
    q->fifo[(q->head + q->n) % q->cap] = j;
    q->n++;
    if (at_once) {
        atomic_store(&j->state, JOB_DRIVER);
        measure_here(sm, j, sm->team);
    }
    if (q->async && stalled(q))
        stop_worker(q);
    /* to the worker while it holds fewer than cap: what a starved one holds
     * stays bounded */
    if (hand && q->out < q->cap && spsc_push(&q->todo, j)) {
        j->handed = 1;
        j->t_handed = now_seconds();
        if (q->out++ == 0) /* the worker's clock starts with its first job */
            q->progress_t = now_seconds();
        sem_post(&q->todo_sem);
    }
    const int rc = write_ready(sm, !hand, err, errlen);
    sm->t_job_done = now_seconds();
    return rc;
}

/* Contract in sampler.h. */
int sampler_wants_core(sampler *sm)
{
    sampler_queue *q = sm->q;
    if (!q || !q->async || q->job_seconds < WANT_CORE_JOB_SECONDS)
        return 0;
    take_back(q);
    const double now = now_seconds();
    for (int k = 0; k < q->n; k++) {
        const sampler_job *j = q->fifo[(q->head + k) % q->cap];
        const int s = atomic_load(&j->state);
        if (j->handed && !j->returned && (s == JOB_QUEUED || s == JOB_WORKER) &&
            now - j->t_handed > WANT_CORE_SECONDS)
            return 1;
    }
    return 0;
}

int sampler_drain(sampler *sm, char *err, size_t errlen)
{
    return sm->q ? write_ready(sm, 1, err, errlen) : 0;
}

void sampler_test_delay(sampler *sm, unsigned us)
{
    atomic_store(&sm->q->delay_us, us);
}

void sampler_test_team_limit(sampler *sm, double seconds)
{
    sm->team_limit = seconds;
}

int sampler_drift(sampler *sm, double *drift, char *err, size_t errlen)
{
    *drift = 0.0;
    if (sampler_drain(sm, err, errlen) != 0)
        return -1;
    if (sm->drift_time > 0)
        *drift = sm->drift_sum / sm->drift_time;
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
    if (sampler_drain(sm, err, errlen) != 0 || afile_commit(&sm->csv, err, errlen) != 0)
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
    if (!sm->q) /* never opened, or freed already */
        return;
    char err[256];
    if (sm->csv.f) /* a run that did not finish keeps every row measured so far */
        sampler_drain(sm, err, sizeof err);
    sampler_queue *q = sm->q;
    drop_all(q); /* after a failed drain */
    take_back(q);
    buf_drop(q, sm->snap);
    if (q->async)
        stop_worker(q);
    queue_release(q); /* the worker frees it if it has not yet seen quit */
    if (sm->csv.f)
        fclose(sm->csv.f);
    sm->csv.f = NULL;
    if (sm->tracking)
        tracker_free(&sm->tr);
    gsl_set_error_handler(sm->gsl_old);
    free(sm->power);
    crests_scratch_free(sm->cs);
    memset(sm, 0, sizeof *sm);
}
