/* bench_frames.c - the output part of `ripples bench`: what a frame, the
 * run-wide colour scale and a merge-capture check cost, and the share of a
 * default run they take (contract in bench.h; numbers in docs/frames.md).
 *
 * The lattice is a developed SCA state (150 x 150, 1e6 iterations from seed
 * 1), so the PNG encoder sees real ripples, not noise or a flat field.  Each
 * cost is the median of `repeats` calls timed one by one; frames go to a
 * mkdtemp folder under /tmp that is removed afterwards.
 */
#include "bench.h"
#include "bench_common.h"

#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "capture.h"
#include "config.h"
#include "frames.h"
#include "fsutil.h"
#include "observe.h"
#include "run.h"
#include "scheme.h"
#include "timer.h"

/* The median of v[0..n) (reordered). */
static double median(double *v, int n)
{
    double m;
    bench_median(v, n, &m, NULL, NULL);
    return m;
}

/* Builds the developed 150 x 150 SCA lattice into *p (defaults, frames on at
 * the default zoom, annotated) and dense.  Returns 0 or -1 with err. */
static int developed_lattice(ripples_params *p, double *dense, char *err, size_t n)
{
    params_defaults(p);
    p->iters = 1000000;
    run_resolve(p);
    sim s;
    if (sim_init(&s, p, NULL) != 0 || sim_advance(&s, p->iters, p->iters) != 0) {
        snprintf(err, n, "%s", s.err);
        sim_free(&s);
        return -1;
    }
    lattice_export(&s.L, dense);
    sim_free(&s);
    return 0;
}

/* Times `repeats` frames written through a framer of scale `scale` (the
 * deferred path includes its share of framer_finish).  Returns the median
 * seconds per frame, or -1 with err. */
static double time_frames(ripples_params *p, int scale, const double *dense, const char *dir,
                          int repeats, double *t, char *err, size_t n)
{
    p->frame_scale = scale;
    framer fr;
    if (framer_init(&fr, p, dir, err, n) != 0)
        return -1;
    char name[64];
    for (int k = 0; k < repeats; k++) {
        snprintf(name, sizeof name, "f%03d.png", k);
        const double t0 = wall_seconds();
        if (framer_add(&fr, name, dense, (uint64_t)k, -1, err, n) != 0) {
            framer_free(&fr);
            return -1;
        }
        t[k] = wall_seconds() - t0;
    }
    const double t0 = wall_seconds();
    const int rc = framer_finish(&fr, err, n);
    const double fin = (wall_seconds() - t0) / repeats;
    framer_free(&fr);
    if (rc != 0)
        return -1;
    for (int k = 0; k < repeats; k++)
        t[k] += fin;
    return median(t, repeats);
}

int bench_frames(int repeats, double sca_rate, char *err, size_t n)
{
    ripples_params p;
    const size_t sites = 150 * 150;
    double *dense = malloc(sites * sizeof *dense), *t = malloc((size_t)repeats * sizeof *t);
    char dir[] = "/tmp/ripples_bench_frames_XXXXXX";
    int rc = -1, made = 0;
    if (!dense || !t) {
        snprintf(err, n, "out of memory");
        goto out;
    }
    if (!mkdtemp(dir)) {
        snprintf(err, n, "cannot create a scratch folder under /tmp");
        goto out;
    }
    made = 1;
    if (developed_lattice(&p, dense, err, n) != 0)
        goto out;
    const double f_now = time_frames(&p, FRAME_SCALE_FRAME, dense, dir, repeats, t, err, n);
    const double f_run = f_now >= 0 ? time_frames(&p, FRAME_SCALE_RUN, dense, dir, repeats, t,
                                                  err, n) : -1;
    p.annotate = 0;
    const double f_bare = f_run >= 0 ? time_frames(&p, FRAME_SCALE_FRAME, dense, dir, repeats, t,
                                                   err, n) : -1;
    p.annotate = 1;
    if (f_bare < 0)
        goto out;
    merge_detector md;
    if (merge_detector_init(&md, 150, 150, 16) != 0) {
        snprintf(err, n, "out of memory");
        goto out;
    }
    lattice L;
    observables ob;
    if (lattice_init(&L, 150, 150) != 0) {
        merge_detector_free(&md);
        snprintf(err, n, "out of memory");
        goto out;
    }
    lattice_import(&L, dense);
    observe(&L, &ob);
    lattice_free(&L);
    for (int k = 0; k < repeats; k++) {
        int b, a;
        const double t0 = wall_seconds();
        merge_detector_update(&md, dense, 0.5 * ob.rough, &b, &a);
        t[k] = wall_seconds() - t0;
    }
    merge_detector_free(&md);
    const double cap = median(t, repeats);

    /* the README's scene (data/paper-default.ini): 20 frames over 1e7 iterations */
    const double run_s = 1e7 / sca_rate, frames_s = 20 * f_run;
    printf("=== frames (150x150 developed SCA lattice, zoom %d, shaded; median of %d) ===\n",
           p.zoom, repeats);
    printf("frame, drawn at once (frame_scale=frame)       %7.2f ms\n", 1e3 * f_now);
    printf("frame, run-wide scale (store + draw at end)    %7.2f ms\n", 1e3 * f_run);
    printf("frame, bare map (annotate=0, drawn at once)    %7.2f ms\n", 1e3 * f_bare);
    printf("merge-capture check (crests of all rows)       %7.2f ms\n", 1e3 * cap);
    printf("default run (20 frames, 1e7 SCA iterations at %.3g it/s): frames %.3f s of %.2f s, "
           "%.1f %%\n", sca_rate, frames_s, run_s + frames_s, 100 * frames_s / (run_s + frames_s));
    printf("capture every MCS on that run: %.0f checks, %.2f s, %.1f %%\n", 1e7 / 22500,
           1e7 / 22500 * cap, 100 * (1e7 / 22500 * cap) / (run_s + 1e7 / 22500 * cap));
    rc = 0;
out:
    if (made)
        fs_remove_tree(dir);
    free(dense);
    free(t);
    return rc;
}
