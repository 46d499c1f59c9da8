/* run_driver.c - the run driver of `ripples run`: folder, phases of a run,
 * outputs, time breakdown.  A client of the public API (ripples.h) alone for
 * the simulation: it includes no engine header (tools/check-layers.sh), and
 * the outputs are drawn and measured from the heights the API exports. */
#include "run_driver.h"

#include <errno.h>
#include <math.h>
#include <signal.h>
#include <stdatomic.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "ripples.h"

#include "analyze.h"
#include "capture.h"
#include "config.h"
#include "frames.h"
#include "fsutil.h"
#include "npy.h"
#include "run.h"
#include "sampler.h"
#include "snapshots.h"
#include "timer.h"

__extension__ typedef unsigned __int128 u128;

/* The only mutable file-scope state: the handle that the SIGINT/SIGTERM
 * handler asks to stop (ripples_stop is async-signal-safe; a handler can
 * reach nothing else), set while a run holds it and NULL otherwise.  A
 * lock-free atomic, which a handler may read (C11 7.14.1.1). */
static _Atomic(ripples_sim *) running = NULL;
_Static_assert(ATOMIC_POINTER_LOCK_FREE == 2,
               "the handle must be lock-free to be read in a handler");

/* The first Ctrl-C asks for a clean stop; the handler then steps aside, so a
 * second one kills the process as usual. */
static void on_signal(int sig)
{
    ripples_sim *h = atomic_load(&running);
    if (h)
        ripples_stop(h);
    signal(sig, SIG_DFL);
}

/* State of one run's outputs. */
typedef struct {
    const ripples_params *p;
    ripples_sim *h;                    /* the simulation */
    char stage[RIPPLES_PATH_MAX + 8];  /* "<out>.part" */
    afile series;
    double *dense;                     /* W*H: the heights at this stop (dense_now) */
    int dense_ok;                      /* dense holds the current state */
    ripples_stats ob;                  /* the lattice's measures at this stop (ob_now) */
    int ob_ok;
    int frame_index;
    framer fr;
    sampler sm;                        /* observables.csv, tracking */
    snap_writer snaps;                 /* snapshots.npy */
    /* merge capture */
    merge_detector md;
    defect_watch dw;                   /* capture_defects */
    snap_ring ring;
    afile merges;                      /* merges.csv */
    npy_stack burst_npy;               /* the burst's frames as numbers (snapshots.h) */
    afile burst_csv;                   /* their t */
    int bursts;                        /* bursts begun */
    int burst_left;                    /* frames still to write after the merge; 0: no burst */
    int burst_frames, burst_band, burst_before, burst_after;
    const char *burst_trigger;         /* "merge", "kink" or "antikink" */
    uint64_t burst_t;                  /* iteration at which the merge was seen */
    uint64_t last_topples, last_t;
    char err[4 * RIPPLES_PATH_MAX];    /* the outputs' failure */
    char why[2048];                    /* the simulation's: a blow-up, a stop */
} outputs;

/* Frees what the outputs hold.  CSV files still open (a run that did not
 * finish) are closed and left as NAME.part: readable, visibly unfinished. */
static void free_outputs(outputs *o)
{
    if (o->series.f)
        fclose(o->series.f);
    if (o->merges.f)
        fclose(o->merges.f);
    o->series.f = o->merges.f = NULL;
    npy_stack_close(&o->burst_npy);
    if (o->burst_csv.f)
        fclose(o->burst_csv.f);
    o->burst_csv.f = NULL;
    free(o->dense);
    framer_free(&o->fr);
    sampler_free(&o->sm);
    snap_free(&o->snaps);
    merge_detector_free(&o->md);
    defect_watch_free(&o->dw);
    snap_ring_free(&o->ring);
}

/* The heights of the current state as dense doubles, exported once per stop
 * for every output that wants them (frames, capture, sampler, .npy). */
static const double *dense_now(outputs *o)
{
    if (!o->dense_ok)
        ripples_copy_heights(o->h, o->dense);
    o->dense_ok = 1;
    return o->dense;
}

/* The whole-lattice observables of the current state, measured once per stop. */
static const ripples_stats *ob_now(outputs *o)
{
    if (!o->ob_ok)
        ripples_lattice_stats(o->h, &o->ob);
    o->ob_ok = 1;
    return &o->ob;
}

static int join(char *buf, size_t n, const char *dir, const char *name)
{
    int len = snprintf(buf, n, "%s/%s", dir, name);
    return len < 0 || (size_t)len >= n ? -1 : 0;
}

/* Prepares "<out>.part": refuses an existing run folder unless forced, and an
 * existing staging folder (an interrupted run) unless forced. */
static int open_stage(outputs *o, const run_opts *ro)
{
    if (fs_exists(ro->out) && !ro->force) {
        snprintf(o->err, sizeof o->err,
                 "output folder %s exists; choose another --out, or pass --force to replace it "
                 "(the old folder is kept until the new run has finished)", ro->out);
        return -1;
    }
    snprintf(o->stage, sizeof o->stage, "%s.part", ro->out);
    if (fs_exists(o->stage)) {
        if (!ro->force) {
            snprintf(o->err, sizeof o->err,
                     "%s exists (an interrupted run?); remove it or pass --force", o->stage);
            return -1;
        }
        if (fs_remove_tree(o->stage) != 0) {
            snprintf(o->err, sizeof o->err, "cannot remove %s: %s", o->stage, strerror(errno));
            return -1;
        }
    }
    if (fs_mkdir_parents(o->stage, o->err, sizeof o->err) != 0 ||
        fs_mkdir(o->stage, o->err, sizeof o->err) != 0)
        return -1;
    char sub[RIPPLES_PATH_MAX + 16];
    if (o->p->frames > 0 && (join(sub, sizeof sub, o->stage, "frames") != 0 ||
                             fs_mkdir(sub, o->err, sizeof o->err) != 0))
        return -1;
    if (o->p->capture > 0 && (join(sub, sizeof sub, o->stage, "merges") != 0 ||
                              fs_mkdir(sub, o->err, sizeof o->err) != 0))
        return -1;
    return 0;
}

/* Moves the finished staging folder to its final name, replacing (when forced)
 * an older run only after the new one is complete. */
static int commit_stage(outputs *o, const run_opts *ro)
{
    char old[RIPPLES_PATH_MAX + 32];
    int had_old = fs_exists(ro->out);
    if (had_old) {
        snprintf(old, sizeof old, "%s.old-%ld", ro->out, (long)getpid());
        if (rename(ro->out, old) != 0) {
            snprintf(o->err, sizeof o->err, "cannot move %s aside: %s", ro->out, strerror(errno));
            return -1;
        }
    }
    if (rename(o->stage, ro->out) != 0) {
        snprintf(o->err, sizeof o->err, "cannot rename %s to %s: %s", o->stage, ro->out,
                 strerror(errno));
        if (had_old)
            rename(old, ro->out);
        return -1;
    }
    if (had_old)
        fs_remove_tree(old);
    return 0;
}

/* The run's counters now (a started handle always has them). */
static ripples_counts counts_now(const outputs *o)
{
    ripples_counts c;
    ripples_counters(o->h, &c);
    return c;
}

static int write_params(outputs *o)
{
    char path[RIPPLES_PATH_MAX + 32];
    join(path, sizeof path, o->stage, "params.ini");
    afile a;
    if (afile_open(&a, path, o->err, sizeof o->err) != 0)
        return -1;
    fprintf(a.f, "# ripples %s: the fully resolved parameters of this run.\n", ripples_version());
    fprintf(a.f, "# Rerun bit for bit with: ripples run --config params.ini --out DIR\n");
    fprintf(a.f, "# build: %s\n", ripples_build_id());
    fprintf(a.f, "[params]\n"); /* a section header: Python's configparser reads it */
    config_write(a.f, o->p);
    return afile_commit(&a, o->err, sizeof o->err);
}

static int open_series(outputs *o)
{
    char path[RIPPLES_PATH_MAX + 32];
    join(path, sizeof path, o->stage, "series.csv");
    if (afile_open(&o->series, path, o->err, sizeof o->err) != 0)
        return -1;
    fprintf(o->series.f, "t,mcs,hmax,hmin,relief,mean,mass,rough,topples,topples_per_iter,deferred\n");
    return 0;
}

/* Appends one series.csv row; -1 with o->err when the file cannot be written. */
static int series_row(outputs *o, const ripples_stats *ob)
{
    const ripples_counts c = counts_now(o);
    const double n = (double)o->p->W * (double)o->p->H;
    const uint64_t dt = c.t - o->last_t;
    const double tpi = dt ? (double)(c.topples - o->last_topples) / (double)dt : 0.0;
    fprintf(o->series.f, "%llu,%.6f,%.17g,%.17g,%.17g,%.17g,%.17g,%.17g,%llu,%.6g,%llu\n",
            (unsigned long long)c.t, (double)c.t / n, ob->hmax, ob->hmin, ob->relief, ob->mean,
            ob->mass, ob->rough, (unsigned long long)c.topples, tpi,
            (unsigned long long)c.deferred);
    o->last_t = c.t;
    o->last_topples = c.topples;
    return afile_flush(&o->series, o->err, sizeof o->err);
}

static int write_frame(outputs *o)
{
    char name[64];
    snprintf(name, sizeof name, "frames/frame_%06d.png", o->frame_index);
    if (framer_add(&o->fr, name, dense_now(o), ripples_time(o->h), -1, o->err,
                   sizeof o->err) != 0)
        return -1;
    o->frame_index++;
    return 0;
}

/* ---- merge capture (docs/frames.md): bursts of frames around merges ---- */

static int open_capture(outputs *o)
{
    const ripples_params *p = o->p;
    char path[RIPPLES_PATH_MAX + 32];
    if (p->capture == 0)
        return 0;
    if (merge_detector_init(&o->md, p->W, p->H, p->capture_rows) != 0 ||
        snap_ring_init(&o->ring, p->capture_before, (size_t)p->W * (size_t)p->H) != 0 ||
        (p->capture_defects && defect_watch_init(&o->dw, p->W, p->H, p->track_grace,
                                                 3.0 * (double)p->capture_every) != 0)) {
        snprintf(o->err, sizeof o->err, "out of memory for merge capture (a ring of %d lattices)",
                 p->capture_before);
        return -1;
    }
    join(path, sizeof path, o->stage, "merges.csv");
    if (afile_open(&o->merges, path, o->err, sizeof o->err) != 0)
        return -1;
    fprintf(o->merges.f, "merge,t,trigger,band,row0,row1,count_before,count_after,frames,folder\n");
    return 0;
}

/* One past the last row of the current burst's band (the last band takes
 * the remainder of H). */
static int burst_row1(const outputs *o)
{
    const int r0 = o->burst_band * o->p->capture_rows;
    return o->burst_band == o->md.nbands - 1 ? o->p->H : r0 + o->p->capture_rows;
}

/* Writes frame number burst_frames of the current burst from heights h. */
static int burst_frame(outputs *o, const double *h, uint64_t t)
{
    char name[96];
    const int mid = (o->burst_band * o->p->capture_rows + burst_row1(o)) / 2;
    snprintf(name, sizeof name, "merges/merge_%03d/frame_%03d.png", o->bursts, o->burst_frames);
    if (framer_add(&o->fr, name, h, t, mid, o->err, sizeof o->err) != 0)
        return -1;
    fprintf(o->burst_csv.f, "%d,%llu\n", o->burst_frames, (unsigned long long)t);
    if (npy_stack_append(&o->burst_npy, h, o->err, sizeof o->err) != 0 ||
        afile_flush(&o->burst_csv, o->err, sizeof o->err) != 0)
        return -1;
    o->burst_frames++;
    return 0;
}

/* Logs the finished (or, at the end of the run, cut short) burst.  Returns
 * 0, or -1 with o->err when merges.csv cannot be written. */
static int burst_end(outputs *o)
{
    const int r0 = o->burst_band * o->p->capture_rows;
    const int r1 = burst_row1(o);
    fprintf(o->merges.f, "%d,%llu,%s,%d,%d,%d,%d,%d,%d,merges/merge_%03d\n", o->bursts,
            (unsigned long long)o->burst_t, o->burst_trigger, o->burst_band, r0, r1, o->burst_before,
            o->burst_after, o->burst_frames, o->bursts);
    o->burst_left = 0;
    if (npy_stack_commit(&o->burst_npy, o->err, sizeof o->err) != 0 ||
        afile_commit(&o->burst_csv, o->err, sizeof o->err) != 0)
        return -1;
    return afile_flush(&o->merges, o->err, sizeof o->err);
}

/* One check of the ripple counts at the current state: continues a burst,
 * or begins one on a drop (the ring's snapshots, then this state); every
 * checked state then goes into the ring, burst frames included, so that a
 * burst that begins soon after another still has its capture_before frames
 * (some of them the other's last ones).  Returns 0, or -1 with o->err. */
static int capture_check(outputs *o)
{
    const double *h = dense_now(o);
    const ripples_stats *ob = ob_now(o);
    const uint64_t t = ripples_time(o->h);
    int before = 0, after = 0;
    /* half the rms roughness: analyze's default, above cell-scale noise */
    int band = merge_detector_update(&o->md, h, 0.5 * ob->rough, &before, &after);
    const char *trigger = "merge";
    if (o->p->capture_defects) { /* fed at every check, so that lives are known */
        double drift; /* the samples' so far: they are measured first */
        if (sampler_drift(&o->sm, &drift, o->err, sizeof o->err) != 0)
            return -1;
        int kind = 0, y = 0;
        const int died = defect_watch_update(&o->dw, h, 0.5 * ob->rough, (double)t,
                                             drift, &kind, &y);
        if (died < 0) {
            snprintf(o->err, sizeof o->err, "out of memory tracking defects for merge capture");
            return -1;
        }
        if (band < 0 && died > 0) {
            band = y / o->p->capture_rows < o->md.nbands ? y / o->p->capture_rows : o->md.nbands - 1;
            trigger = kind == DEFECT_KINK ? "kink" : "antikink";
            before = after = o->md.count[band];
        }
    }
    if (o->burst_left > 0) {
        if (burst_frame(o, h, t) != 0)
            return -1;
        snap_ring_push(&o->ring, h, t);
        if (--o->burst_left == 0)
            return burst_end(o);
        return 0;
    }
    if (band < 0 || o->bursts >= o->p->capture || t < o->p->capture_from) {
        snap_ring_push(&o->ring, h, t);
        return 0;
    }
    char dir[RIPPLES_PATH_MAX + 64];
    snprintf(dir, sizeof dir, "%s/merges/merge_%03d", o->stage, o->bursts + 1);
    if (fs_mkdir(dir, o->err, sizeof o->err) != 0)
        return -1;
    char path[RIPPLES_PATH_MAX + 96];
    snprintf(path, sizeof path, "%s/frames.csv", dir);
    if (afile_open(&o->burst_csv, path, o->err, sizeof o->err) != 0)
        return -1;
    fprintf(o->burst_csv.f, "frame,t\n");
    snprintf(path, sizeof path, "%s/frames.npy", dir);
    if (npy_stack_open(&o->burst_npy, path, o->p->H, o->p->W, o->err, sizeof o->err) != 0)
        return -1;
    o->bursts++;
    o->burst_frames = 0;
    o->burst_band = band;
    o->burst_trigger = trigger;
    o->burst_before = before;
    o->burst_after = after;
    o->burst_t = t;
    for (int k = 0; k < o->ring.n; k++) {
        uint64_t tk;
        const double *hk = snap_ring_get(&o->ring, k, &tk);
        if (burst_frame(o, hk, tk) != 0)
            return -1;
    }
    if (burst_frame(o, h, t) != 0)
        return -1;
    snap_ring_push(&o->ring, h, t);
    o->burst_left = o->p->capture_after;
    if (o->burst_left == 0)
        return burst_end(o);
    return 0;
}

/* Writes the checkpoint `name` of the current state into the run folder
 * (atomically; the handle records why: a blow-up, a stop, else a run under
 * way).  Returns 0, or -1 with o->err. */
static int write_checkpoint(outputs *o, const char *name)
{
    char path[RIPPLES_PATH_MAX + 32];
    join(path, sizeof path, o->stage, name);
    if (ripples_save(o->h, path) == RIPPLES_OK)
        return 0;
    snprintf(o->err, sizeof o->err, "%s", ripples_error(o->h));
    return -1;
}

/* Writes the heights now as `name` in the run folder; 0, or -1 with err. */
static int write_npy(outputs *o, const char *name, char *err, size_t errlen)
{
    char path[RIPPLES_PATH_MAX + 32];
    join(path, sizeof path, o->stage, name);
    return npy_write(path, dense_now(o), o->p->H, o->p->W, err, errlen);
}

/* Where a run's output time goes, the parts of the results' `output`
 * figure: seconds on the driver's thread. */
typedef struct {
    double series;     /* series rows: observe (the blow-up check) and the row */
    double frames;     /* frames drawn, or stored for the run-wide scale, in the run */
    double samples;    /* sample steps: copies, the hand-over, the rows written */
    double other;      /* merge captures, snapshots, checkpoints */
    double end_frames; /* the stored frames drawn at the end, a burst ended */
    double files;      /* the final files (or what a failed run keeps) */
} output_clock;

/* The seconds since *mark, which moves on to now. */
static double lap(double *mark)
{
    const double now = wall_seconds(), d = now - *mark;
    *mark = now;
    return d;
}

/* Writes summary.ini: the run's totals and rate, the end-of-run measurements
 * of the lattice and the fits of the whole h_max series (series.csv must be
 * committed).  Returns 0 or -1 + o->err. */
static int write_summary(outputs *o, double t_update)
{
    const ripples_counts c = counts_now(o);
    char precision[32];
    ripples_get(o->h, "precision", precision, sizeof precision);
    char path[RIPPLES_PATH_MAX + 32], series[RIPPLES_PATH_MAX + 32];
    join(path, sizeof path, o->stage, "summary.ini");
    join(series, sizeof series, o->stage, "series.csv");
    afile a;
    if (afile_open(&a, path, o->err, sizeof o->err) != 0)
        return -1;
    fprintf(a.f, "# ripples %s: end-of-run measurements (docs/observables.md) and fits of\n"
            "# h_max(t) over the whole series (docs/fits.md)\n[summary]\n", ripples_version());
    fprintf(a.f, "t = %llu\nmcs = %.6g\ntopples = %llu\ntopples_per_iter = %.6g\n",
            (unsigned long long)c.t, (double)c.t / ((double)o->p->W * o->p->H),
            (unsigned long long)c.topples, c.t ? (double)c.topples / (double)c.t : 0.0);
    /* precision first: a float run's checksum hashes float bytes (ripples.h) */
    fprintf(a.f, "precision = %s\n", precision);
    fprintf(a.f, "update_seconds = %.6g\nrate = %.6g\nchecksum = %016llx\n", t_update,
            t_update > 0 ? (double)c.t / t_update : 0.0,
            (unsigned long long)ripples_checksum(o->h));
    if (o->p->model == MODEL_SCA)
        fprintf(a.f, "avalanches = %llu\nquiet_iterations = %llu\nmean_avalanche_size = %.6g\n"
                "max_avalanche_size = %llu\nmean_avalanche_sand = %.6g\n",
                (unsigned long long)c.cascades, (unsigned long long)c.quiet,
                c.cascades ? (double)c.sum_size / (double)c.cascades : 0.0,
                (unsigned long long)c.max_size,
                c.cascades ? c.sum_sand / (double)c.cascades : 0.0);
    sampler_summary(&o->sm, a.f);
    /* the crest lines in the sampler's memory: pages its samples faulted in */
    if (analyze_write_lattice(a.f, dense_now(o), o->p->W, o->p->H, -1.0, o->sm.cs) != 0 ||
        analyze_write_fits(a.f, series, 0.0, 1e300, o->err, sizeof o->err) != 0) {
        if (!o->err[0])
            snprintf(o->err, sizeof o->err, "out of memory for the summary");
        afile_abort(&a);
        return -1;
    }
    return afile_commit(&a, o->err, sizeof o->err);
}

/* Writes avalanches.csv (SCA): the avalanche histograms (ripples_counts),
 * one row per power-of-two bin, of cascade sizes in topples and of sand moved. */
static int write_avalanches(outputs *o)
{
    const ripples_counts c = counts_now(o);
    char path[RIPPLES_PATH_MAX + 32];
    join(path, sizeof path, o->stage, "avalanches.csv");
    afile a;
    if (afile_open(&a, path, o->err, sizeof o->err) != 0)
        return -1;
    fprintf(a.f, "bin,topples_from,topples_to,cascades,sand_from,sand_to,cascades_by_sand\n");
    for (int k = 0; k < RIPPLES_AVAL_BINS; k++)
        fprintf(a.f, "%d,%.17g,%.17g,%llu,%.6g,%.6g,%llu\n", k, ldexp(1.0, k),
                k == RIPPLES_AVAL_BINS - 1 ? HUGE_VAL : ldexp(1.0, k + 1),
                (unsigned long long)c.size[k], ldexp(1.0, k + RIPPLES_AVAL_SAND_MIN_EXP),
                ldexp(1.0, k + 1 + RIPPLES_AVAL_SAND_MIN_EXP), (unsigned long long)c.sand[k]);
    return afile_commit(&a, o->err, sizeof o->err);
}

/* The threads that may measure the sampler's short jobs between advances
 * (sampler_open's team): the run's own, where its scheme keeps them all
 * busy while it advances (coloured and sync); 1 for the serial scheme,
 * whose run leaves the other cores to the worker. */
static int sampler_team(const ripples_params *p)
{
    return p->scheme != SCHEME_SERIAL && p->threads > 1 ? p->threads : 1;
}

/* Time of frame k of p->frames (>= 1): every frame_every iterations (capped at
 * the end), else spaced_time's (snapshots.h): log-spaced from 1 MCS to the end
 * after t = 0 (frame_log, with 3 or more frames), else evenly spaced from 0 to
 * the end; one frame is the end. */
static uint64_t frame_time(const ripples_params *p, int k)
{
    const int n = p->frames;
    const uint64_t iters = p->iters;
    if (iters == 0) /* every frame is the start (the log spacing would divide 0 by 0) */
        return 0;
    if (p->frame_every > 0) {
        const u128 t = (u128)p->frame_every * (unsigned)k;
        return t < iters ? (uint64_t)t : iters;
    }
    return spaced_time(iters, (uint64_t)p->W * (uint64_t)p->H, n, k, p->frame_log);
}

static void progress(double t0, uint64_t t, uint64_t total, int done)
{
    const double el = wall_seconds() - t0;
    const double frac = total ? (double)t / (double)total : 1.0;
    const double rate = el > 0 ? (double)t / el : 0.0;
    const double eta = rate > 0 ? (double)(total - t) / rate : 0.0;
    char bar[31];
    int fill = (int)(frac * 30);
    for (int i = 0; i < 30; i++)
        bar[i] = i < fill ? '#' : '.';
    bar[30] = '\0';
    fprintf(stderr, "\r[%s] %5.1f%%  t=%.3e  %.3g Mit/s  ETA %.1fs   %s", bar, 100 * frac, (double)t,
            rate / 1e6, eta, done ? "\n" : "");
    fflush(stderr);
}

static void print_banner(const ripples_params *p, ripples_sim *h, const run_opts *ro)
{
    printf("ripples %s  (%s)\n", ripples_version(), ripples_build_id());
    printf("run folder: %s\n", ro->out);
    printf("--- resolved configuration ---\n");
    config_write(stdout, p);
    if (p->scheme == SCHEME_COLOURED) {
        int nb, m;
        uint64_t pl;
        ripples_geometry(h, &nb, &m, &pl);
        printf("coloured geometry: %d bands of %d-%d rows, margin %d rows, %llu iterations per "
               "band per phase, %d threads", nb, p->H / nb, (p->H + nb - 1) / nb, m,
               (unsigned long long)pl, p->threads);
        const int lanes = ripples_simd_lanes(h); /* < 0: the start says why */
        if (lanes > 0)
            printf(", SIMD lanes %d", lanes);
        printf("\n");
    }
    printf("------------------------------\n");
    fflush(stdout);
}

/* Writes last.ini beside last.npy: what the saved state is (the iteration,
 * why the run ended, whether its bonds are all stable).  A note for a person
 * or a script; the .npy header itself can carry no extra key (numpy's loader
 * refuses one).  Returns 0, or -1 with err. */
static int write_last_ini(outputs *o, int rc, char *err, size_t errlen)
{
    const ripples_counts c = counts_now(o);
    char path[RIPPLES_PATH_MAX + 32];
    join(path, sizeof path, o->stage, "last.ini");
    afile a;
    if (afile_open(&a, path, err, errlen) != 0)
        return -1;
    fprintf(a.f, "# ripples %s: the state in last.npy, saved by a run that did not finish\n",
            ripples_version());
    fprintf(a.f, "t = %llu\nreason = %s\n", (unsigned long long)c.t,
            rc == EXIT_INTERRUPTED ? "interrupted" : rc == EXIT_BLOWUP ? "blowup" : "failed");
    if (o->p->model == MODEL_SCA) {
        const int stable = !c.unstable && rc != EXIT_BLOWUP;
        fprintf(a.f, "# 0: a cascade was cut half-way (a stop or a blow-up), so some bonds may be\n"
                "# steeper than tan(theta_r) + tau; 1: every cascade had ended\n"
                "bonds_stable = %d\n", stable);
    }
    return afile_commit(&a, err, errlen);
}

/* Saves the state of a run that did not finish: last.npy, then last.ini.
 * Returns 0 when last.npy is written (a failure of last.ini is printed), or
 * -1 with err; o->err, the run's own failure, is left as it is. */
static int save_last(outputs *o, int rc, char *err, size_t errlen)
{
    if (write_npy(o, "last.npy", err, errlen) != 0)
        return -1;
    char ierr[4 * RIPPLES_PATH_MAX];
    if (write_last_ini(o, rc, ierr, sizeof ierr) != 0)
        fprintf(stderr, "ripples: %s\n", ierr);
    return 0;
}

/* The body of run_simulation, under the folder's lock. */
/* The body of run_simulation, under the folder's lock, with the handle h
 * configured with *p: started (or restored) here, advanced, measured. */
static int run_locked(const ripples_params *p, ripples_sim *h, const run_opts *ro)
{
    /* ---- phase 1: run folder ---- */
    outputs o;
    memset(&o, 0, sizeof o);
    o.p = p;
    o.h = h;
    if (open_stage(&o, ro) != 0) {
        fprintf(stderr, "ripples: %s\n", o.err);
        return EXIT_USAGE;
    }
    if (!ro->quiet)
        print_banner(p, h, ro);

    /* the handler is up before the initial state is built: the engine's
     * loops and the initial relaxation heed ripples_stop too */
    struct sigaction sa;
    memset(&sa, 0, sizeof sa);
    sa.sa_handler = on_signal;
    sigaction(SIGINT, &sa, NULL);
    sigaction(SIGTERM, &sa, NULL);

    /* ---- phase 2: initialise ---- */
    const double t_init0 = wall_seconds();
    const int init_rc = ro->restart ? ripples_restore(h, ro->restart) : ripples_start(h);
    if (init_rc == RIPPLES_STOPPED) {
        fs_remove_tree(o.stage);
        fprintf(stderr, "ripples: interrupted while the initial state was built; nothing to keep "
                "(%s removed)\n", o.stage);
        return EXIT_INTERRUPTED;
    }
    if (init_rc != RIPPLES_OK) { /* nothing is in the staging folder yet */
        fs_remove_tree(o.stage);
        fprintf(stderr, "ripples: %s\n", ripples_error(h));
        return init_rc == RIPPLES_EBLOWUP ? EXIT_BLOWUP : EXIT_FAIL;
    }
    o.dense = malloc((size_t)p->W * (size_t)p->H * sizeof(double));
    if (!o.dense || write_params(&o) != 0 || open_series(&o) != 0 ||
        framer_init(&o.fr, p, o.stage, o.err, sizeof o.err) != 0 || open_capture(&o) != 0 ||
        sampler_open(&o.sm, p, o.stage, 1, sampler_team(p), o.err, sizeof o.err) != 0 ||
        snap_open(&o.snaps, p, o.stage, ripples_time(h), o.err, sizeof o.err) != 0) {
        fprintf(stderr, "ripples: %s\n", o.dense ? o.err : "out of memory");
        free_outputs(&o);
        return EXIT_FAIL;
    }
    const double t_init = wall_seconds() - t_init0;

    /* ---- phase 3: the timed loop; outputs between advances only ---- */
    const int show = !ro->quiet && isatty(STDERR_FILENO);
    const uint64_t iters = p->iters, every = p->series_every;
    /* advance in chunks short enough (~0.1 s) to show progress; where the
     * driver stops does not change the simulation (ripples_advance) */
    const uint64_t chunk = UINT64_C(1) << 18;
    uint64_t t = ripples_time(h);
    double t_update = 0.0, t_output = 0.0, last_show = 0.0;
    output_clock oc = {0};
    const double t_run0 = wall_seconds();
    uint64_t next_sample = 0, next_frame = p->frames > 0 ? frame_time(p, 0) : UINT64_MAX;
    uint64_t next_capture = p->capture > 0 ? 0 : UINT64_MAX;
    int rc = EXIT_OK, frames_left = p->frames;
    /* a restarted run writes the outputs due from its checkpoint's t on,
     * numbered as the run it continues numbered them */
    while (frames_left > 0 && next_frame < t) {
        o.frame_index++;
        frames_left--;
        next_frame = frames_left > 0 ? frame_time(p, p->frames - frames_left) : UINT64_MAX;
    }
    o.last_t = t;
    o.last_topples = counts_now(&o).topples;
    const uint64_t ck_every = p->checkpoint_every;
    uint64_t next_ckpt = ck_every ? (t / ck_every + 1) * ck_every : UINT64_MAX;
    const ripples_stats *ob = NULL;
    for (;;) {
        const double to0 = wall_seconds();
        double mark = to0;
        if (t >= next_sample || t == iters) {
            /* the heights are measured for the row and checked for a blow-up
             * that the engine's loops do not see (non-finite, runaway relief) */
            const int check = ripples_check(h, &o.ob);
            if (check == RIPPLES_EBLOWUP)
                snprintf(o.why, sizeof o.why, "%s", ripples_error(h));
            o.ob_ok = 1;
            ob = &o.ob;
            if (series_row(&o, ob) != 0)
                rc = EXIT_FAIL;
            next_sample = (t / every + 1) * every;
            if (check == RIPPLES_EBLOWUP)
                rc = EXIT_BLOWUP;
        }
        oc.series += lap(&mark);
        /* after a stop only the series row: a frame of a big lattice takes seconds */
        while (rc == EXIT_OK && !ripples_stop_requested(h) && frames_left > 0 && t >= next_frame) {
            if (write_frame(&o) != 0) {
                rc = EXIT_FAIL;
                break;
            }
            frames_left--;
            next_frame = frames_left > 0 ? frame_time(p, p->frames - frames_left) : UINT64_MAX;
        }
        oc.frames += lap(&mark);
        /* a drift snapshot alone needs the heights, not their observables */
        if (rc == EXIT_OK && !ripples_stop_requested(h) && sampler_due(&o.sm, t) &&
            sampler_step(&o.sm, t, dense_now(&o),
                         sampler_measures(&o.sm, t) ? ob_now(&o)->rough : 0.0, o.err,
                         sizeof o.err) != 0)
            rc = EXIT_FAIL;
        oc.samples += lap(&mark);
        if (rc == EXIT_OK && !ripples_stop_requested(h) && t >= next_capture) {
            if (capture_check(&o) != 0)
                rc = EXIT_FAIL;
            next_capture = (t / p->capture_every + 1) * p->capture_every;
        }
        if (rc == EXIT_OK && t >= snap_next_time(&o.snaps) &&
            snap_add(&o.snaps, dense_now(&o), t, o.err, sizeof o.err) != 0)
            rc = EXIT_FAIL;
        if (rc == EXIT_OK && t >= next_ckpt) {
            if (t < iters && write_checkpoint(&o, "checkpoint.ckpt") != 0)
                rc = EXIT_FAIL;
            next_ckpt = (t / ck_every + 1) * ck_every;
        }
        oc.other += lap(&mark);
        t_output += mark - to0;
        if (show && (wall_seconds() - last_show > 0.2 || t == iters)) {
            progress(t_run0, t, iters, t == iters);
            last_show = wall_seconds();
        }
        if (rc != EXIT_OK || t >= iters)
            break;
        if (ripples_stop_requested(h)) {
            rc = EXIT_INTERRUPTED;
            snprintf(o.why, sizeof o.why, "interrupted at iteration %llu", (unsigned long long)t);
            break;
        }
        uint64_t stop = t + chunk;
        stop = stop < next_sample ? stop : next_sample;
        stop = stop < next_frame ? stop : next_frame;
        stop = stop < next_capture ? stop : next_capture;
        stop = stop < next_ckpt ? stop : next_ckpt;
        const uint64_t next_snap = snap_next_time(&o.snaps);
        stop = stop < next_snap ? stop : next_snap;
        const uint64_t next_obs = sampler_next_stop(&o.sm, t);
        stop = stop < next_obs ? stop : next_obs;
        stop = stop < iters ? stop : iters; /* the engine would stop there anyway */
        /* one thread fewer while the sampler's worker has fallen behind:
         * the core is its, and the state reached is the same (the serial
         * scheme has one thread whatever it is told) */
        if (p->threads > 1)
            ripples_set_active_threads(h, sampler_wants_core(&o.sm) ? p->threads - 1 : 0);
        const double tu0 = wall_seconds();
        /* unchecked: the heights are checked at the series rows above */
        const int adv = ripples_advance_unchecked(h, stop, NULL, NULL);
        t = ripples_time(h);
        if (adv == RIPPLES_STOPPED) {
            rc = EXIT_INTERRUPTED;
            snprintf(o.why, sizeof o.why, "interrupted at iteration %llu%s",
                     (unsigned long long)t, counts_now(&o).unstable ? ", inside an avalanche" : "");
        } else if (adv != RIPPLES_OK) {
            rc = EXIT_BLOWUP;
            snprintf(o.why, sizeof o.why, "%s", ripples_error(h));
        }
        o.dense_ok = o.ob_ok = 0; /* a new state */
        t_update += wall_seconds() - tu0;
        if (rc != EXIT_OK) {
            series_row(&o, ob_now(&o)); /* best effort: the stop is the error */
            break;
        }
    }
    if (show && rc != EXIT_OK)
        fputc('\n', stderr);

    /* ---- phase 4: results ---- */
    const double to0 = wall_seconds();
    double mark = to0;
    /* a run that did not finish saves its state first: the frames below may
     * take a while to draw */
    char lerr[4 * RIPPLES_PATH_MAX] = "";
    const int saved = rc != EXIT_OK && save_last(&o, rc, lerr, sizeof lerr) == 0;
    /* stored frames are drawn whatever happened: no frame taken is lost.  A
     * failure here is reported at once and turns a finished run into a
     * failed one, but never hides an earlier error nor the last.npy that a
     * blow-up or an interruption keeps. */
    char ferr[4 * RIPPLES_PATH_MAX];
    if (o.burst_left > 0 && burst_end(&o) != 0 && rc == EXIT_OK) /* cut short by the end */
        rc = EXIT_FAIL;
    if (framer_finish(&o.fr, ferr, sizeof ferr) != 0) {
        fprintf(stderr, "ripples: %s\n", ferr);
        if (rc == EXIT_OK) {
            rc = EXIT_FAIL;
            snprintf(o.err, sizeof o.err, "the frames could not be drawn (above)");
        }
    }
    oc.end_frames = lap(&mark);
    if (rc == EXIT_OK) {
        if (write_npy(&o, "final.npy", o.err, sizeof o.err) != 0 || afile_commit(&o.series, o.err, sizeof o.err) != 0 ||
            (p->capture > 0 && afile_commit(&o.merges, o.err, sizeof o.err) != 0) ||
            snap_commit(&o.snaps, o.err, sizeof o.err) != 0 ||
            sampler_commit(&o.sm, o.stage, o.err, sizeof o.err) != 0 ||
            (p->model == MODEL_SCA && write_avalanches(&o) != 0) ||
            write_summary(&o, t_update) != 0 || commit_stage(&o, ro) != 0) {
            fprintf(stderr, "ripples: %s\n", o.err);
            rc = EXIT_FAIL;
        }
    } else {
        /* keep what there is, under names that do not look finished */
        fprintf(stderr, "ripples: %s\n", rc == EXIT_FAIL ? o.err : o.why);
        const int unstable = counts_now(&o).unstable;
        int have = saved; /* not yet when the frames failed above */
        if (!have && !lerr[0])
            have = save_last(&o, rc, lerr, sizeof lerr) == 0;
        if (!have) /* after the run's own failure, which it may explain */
            fprintf(stderr, "ripples: the lattice could not be saved either: %s\n", lerr);
        if (have) /* also after an I/O error: it may fit */
            fprintf(stderr, "ripples: the lattice at iteration %llu is in %s/last.npy (%s), the "
                    "series so far in %s/series.csv.part\n", (unsigned long long)t, o.stage,
                    p->model == MODEL_SCA && (unstable || rc == EXIT_BLOWUP)
                        ? "a cascade was cut: bonds may be unstable, last.ini"
                        : "last.ini says how it ended", o.stage);
        /* a stop inside a cascade leaves a state no run passes through: a
         * checkpoint of it could not continue the run bit for bit */
        if (have && rc == EXIT_INTERRUPTED && unstable)
            fprintf(stderr, "ripples: the stop came inside an avalanche, so there is no "
                    "last.ckpt to continue from (rerun, or --init %s/last.npy for a new run)\n",
                    o.stage);
        else if (have && rc != EXIT_FAIL && write_checkpoint(&o, "last.ckpt") == 0 &&
                 rc == EXIT_INTERRUPTED)
            fprintf(stderr, "ripples: continue it with: ripples run --restart %s/last.ckpt "
                    "--out DIR\n", o.stage);
    }
    oc.files = lap(&mark);
    t_output += mark - to0;

    if (rc == EXIT_OK && !ro->quiet) { /* quiet: the results are in summary.ini */
        const ripples_counts c = counts_now(&o);
        const int parallel = p->scheme != SCHEME_SERIAL; /* coloured and sync: threads */
        const double total = t_init + t_update + t_output;
        printf("=== results ===\n");
        printf("iterations      %llu (%.1f MCS), topples %llu (%.3f per iteration)\n",
               (unsigned long long)c.t, (double)c.t / ((double)p->W * p->H),
               (unsigned long long)c.topples, c.t ? (double)c.topples / (double)c.t : 0.0);
        if (p->scheme == SCHEME_COLOURED)
            printf("deferred sites  %llu, completed serially after their phase\n",
                   (unsigned long long)c.deferred);
        printf("time            init %.3f s, update %.3f s (%.1f%%), output %.3f s (%.1f%%)\n",
               t_init, t_update, total > 0 ? 100 * t_update / total : 0.0, t_output,
               total > 0 ? 100 * t_output / total : 0.0);
        printf("output          series %.3f, frames %.3f + %.3f at the end, samples %.3f, "
               "files %.3f, other %.3f s\n",
               oc.series, oc.frames, oc.end_frames, oc.samples, oc.files, oc.other);
        printf("rate            %.4g iterations/s on %d thread%s\n",
               t_update > 0 ? (double)c.t / t_update : 0.0, parallel ? p->threads : 1,
               (parallel ? p->threads : 1) == 1 ? "" : "s");
        double user, sys;
        process_cpu_seconds(&user, &sys);
        printf("cpu             %.3f s of the process (user %.3f, system %.3f), %.2f cores "
               "busy on average\n",
               user + sys, user, sys, total > 0 ? (user + sys) / total : 0.0);
        ob = ob_now(&o);
        printf("relief          %.6g (hmax %.6g, hmin %.6g), mass %.17g\n", ob->relief, ob->hmax,
               ob->hmin, ob->mass);
        printf("checksum        %016llx\n", (unsigned long long)ripples_checksum(h));
        printf("outputs         %s/{params.ini,series.csv,observables.csv,summary.ini,final.npy%s%s%s%s}\n",
               ro->out, p->model == MODEL_SCA ? ",avalanches.csv" : "",
               p->track_every > 0 ? ",defects.csv" : "", p->frames > 0 ? ",frames/" : "",
               p->capture > 0 ? ",merges.csv,merges/" : "");
        if (p->capture > 0)
            printf("merge capture   %d burst%s of frames (at most %d) in %s/merges/\n", o.bursts,
                   o.bursts == 1 ? "" : "s", p->capture, ro->out);
    }
    free_outputs(&o);
    return rc;
}

/* The memory this process may still allocate, in bytes: MemAvailable of
 * /proc/meminfo (what Linux can give without swapping), else free pages as
 * sysconf counts them; RIPPLES_MEM_AVAILABLE_MB overrides both (the tests'
 * stand-in for a small machine).  *src names the source; 0 if unknown. */
static double memory_available(const char **src)
{
    const char *env = getenv("RIPPLES_MEM_AVAILABLE_MB");
    if (env && *env) {
        *src = "RIPPLES_MEM_AVAILABLE_MB";
        return atof(env) * 1048576.0;
    }
    FILE *f = fopen("/proc/meminfo", "r");
    if (f) {
        char line[256];
        double kb = -1;
        while (fgets(line, sizeof line, f))
            if (sscanf(line, "MemAvailable: %lf kB", &kb) == 1)
                break;
        fclose(f);
        if (kb >= 0) {
            *src = "MemAvailable in /proc/meminfo";
            return kb * 1024.0;
        }
    }
#ifdef _SC_AVPHYS_PAGES
    const long pages = sysconf(_SC_AVPHYS_PAGES), size = sysconf(_SC_PAGESIZE);
    if (pages > 0 && size > 0) {
        *src = "free physical pages";
        return (double)pages * (double)size;
    }
#endif
    *src = NULL;
    return 0;
}

/* A new handle configured with every key of *p, as `--config params.ini`
 * would set them; NULL with a message in err. */
static ripples_sim *configure(const ripples_params *p, char *err, size_t errlen)
{
    char *text = NULL;
    size_t len = 0;
    FILE *f = open_memstream(&text, &len);
    ripples_sim *h = f ? ripples_new() : NULL;
    if (f) {
        config_write(f, p);
        fclose(f);
    }
    if (!h || !text) {
        snprintf(err, errlen, "out of memory");
        ripples_free(h);
        free(text);
        return NULL;
    }
    if (ripples_set_ini(h, text) != RIPPLES_OK) {
        snprintf(err, errlen, "%s", ripples_error(h));
        ripples_free(h);
        h = NULL;
    }
    free(text);
    return h;
}

int run_simulation(const ripples_params *p, const double *init, const run_opts *ro)
{
    char err[2 * RIPPLES_PATH_MAX + 256];
    ripples_sim *h = configure(p, err, sizeof err);
    if (h && init && ripples_set_heights(h, init, p->W, p->H) != RIPPLES_OK) {
        snprintf(err, sizeof err, "%s", ripples_error(h));
        ripples_free(h);
        h = NULL;
    }
    if (!h) {
        fprintf(stderr, "ripples: %s\n", err);
        return EXIT_FAIL;
    }
    const char *src;
    const double need = ripples_memory_estimate(h), avail = memory_available(&src);
    if (src && need > avail) {
        fprintf(stderr, "ripples: a %d x %d run needs about %.3g GB of memory, but %.3g GB is "
                "available (%s); choose a smaller --size%s, or free memory\n", p->W, p->H,
                need / 1e9, avail / 1e9, src,
                p->capture > 0 ? " or fewer capture_before frames" : "");
        ripples_free(h);
        return EXIT_USAGE;
    }
    fs_lock lock;
    if (fs_lock_take(&lock, ro->out, 0, err, sizeof err) != 0) {
        fprintf(stderr, "ripples: %s\n", err);
        ripples_free(h);
        return EXIT_USAGE;
    }
    atomic_store(&running, h); /* the signal handler's, from before the handler is up */
    const int rc = run_locked(p, h, ro);
    atomic_store(&running, NULL); /* before the handle goes */
    fs_lock_release(&lock);
    ripples_free(h);
    return rc;
}
