/* run.c - what a run needs below the public API: the automatic values of the
 * keys, the --init heights and the memory estimate (contracts in run.h); the
 * run driver itself is src/cli/run_driver.c, a client of ripples.h. */
#include "run.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>

#ifdef _OPENMP
#include <omp.h>
#endif

#include "checkpoint.h"
#include "npy.h"
#include "sampler.h"
#include "scheme.h"

/* Contract in run.h. */
void run_resolve(ripples_params *p)
{
#ifdef _OPENMP
    if (p->threads == 0)
        p->threads = omp_get_max_threads();
#else
    p->threads = 1;
#endif
    if (p->scheme == SCHEME_COLOURED) {
        int nb, m;
        uint64_t pl;
        if (coloured_geometry(p, &nb, &m, &pl) == 0) {
            p->bands = nb;
            p->phase_len = pl;
        }
    }
    if (p->series_every == 0)
        p->series_every = p->iters / 500 > 0 ? p->iters / 500 : 1;
    if (p->frame_every > 0)  /* t = 0, every, 2 every, ..., and the end */
        p->frames = (int)(p->iters / p->frame_every + 1 + (p->iters % p->frame_every != 0));
    if (p->observe_every == 0)
        p->observe_every = p->iters / 50 > 0 ? p->iters / 50 : 1;
    if (p->capture_every == 0)
        p->capture_every = (uint64_t)p->W * (uint64_t)p->H;
    if (p->capture_rows == 0)
        p->capture_rows = p->H < 16 ? p->H : 16;
    if (p->zoom == 0) {
        int big = p->W > p->H ? p->W : p->H;
        p->zoom = 600 / big > 1 ? 600 / big : 1;
        p->zoom = p->zoom < 64 ? p->zoom : 64; /* render's limit */
    }
}

/* Contract in run.h. */
int run_load_init(ripples_params *p, double **init, char *err, size_t n)
{
    int H, W;
    if (npy_read(p->init, init, &H, &W, err, n) != 0)
        return -1;
    if ((p->W != 150 && p->W != W) || (p->H != 150 && p->H != H)) {
        snprintf(err, n, "--init %s has shape (H, W) = (%d, %d) but W = %d, H = %d were set; "
                 "drop --size or make it match", p->init, H, W, p->W, p->H);
        free(*init);
        *init = NULL;
        return -1;
    }
    p->W = W;
    p->H = H;
    return 0;
}

/* The smallest power of two >= n (>= 16), as worklist_init rounds a ring. */
static double ring_sites(double n)
{
    double cap = 16;
    while (cap < n)
        cap *= 2;
    return cap;
}

double run_memory_estimate(const ripples_params *p)
{
    const double W = p->W, H = p->H, n = W * H;
    const double stride = ceil(W / (double)LAT_ROW_ALIGN) * (double)LAT_ROW_ALIGN;
    double b = stride * H * (sizeof(height_t) + 1.0) + 8.0 * (W + H);  /* lattice, flags */
    b += 8.0 * ring_sites(n);                   /* the serial worklist */
    b += 8.0 * n * 2;                           /* the dense export, the sampler's snapshot */
    b += sampler_copy_bytes(p->W, p->H);        /* the copies its worker's jobs hold */
    b += sampler_scratch_bytes(p->W, p->H);     /* the analyses' memory, kept between samples */
    if (p->scheme == SCHEME_COLOURED) {
        int nb, m;
        uint64_t pl;
        if (coloured_geometry(p, &nb, &m, &pl) == 0) {
            const double rows = ceil(H / nb) + 2.0 * m;
            const int threads = p->threads > 0 ? p->threads : 1;
            char lerr[256];
            const int lanes = coloured_lanes(p, lerr, sizeof lerr);
            b += 4.0 * W * (H + 2.0 * m * nb);  /* the bands' deferred lists */
            /* a worklist a thread and lane */
            b += 8.0 * ring_sites(rows * W) * threads * (lanes > 1 ? lanes : 1);
        }
    }
    if (p->scheme == SCHEME_SYNC)
        b += 8.0 * stride * H;                  /* the post-saltation heights */
    if (p->frames > 0 || p->capture > 0) {
        /* each thread that draws the run-wide frames at the end holds an
         * image (a pixel row per lattice row, and the strip's), its PNG
         * stream and its read-back rows at once */
        const double zoom = p->zoom > 0 ? p->zoom : 1;
        const double drawers = p->frame_scale == FRAME_SCALE_RUN && p->threads > 1 ? p->threads : 1;
        b += drawers * 2.0 * 3.0 * (W * zoom) * (H + 64.0 * zoom); /* image, PNG */
        if (p->frame_scale == FRAME_SCALE_RUN)
            b += drawers * 8.0 * n * 2;         /* the run-wide scale's read-back rows */
    }
    if (p->capture > 0)
        b += 8.0 * n * (p->capture_before + 1.0);  /* the snapshot ring */
    if (p->capture > 0 && p->capture_defects)
        b += crests_scratch_bytes(p->W, p->H);   /* the defect trigger's crest lines */
    return b;
}

/* Contract in run.h. */
ckpt_data *run_restart_read(const char *path, ripples_params *keys, char *err, size_t n)
{
    ckpt_data *d = malloc(sizeof *d);
    if (!d) {
        snprintf(err, n, "out of memory reading %s", path);
        return NULL;
    }
    if (ckpt_read(path, d, err, n) != 0) {
        free(d);
        return NULL;
    }
    *keys = d->p;
    return d;
}

/* Contract in run.h. */
int run_restart_check(const ckpt_data *d, const ripples_params *p, const char *path, char *err,
                      size_t n)
{
    return ckpt_check(d, p, path, 1, err, n);
}

/* Contract in run.h. */
void run_restart_free(ckpt_data *d)
{
    if (d)
        ckpt_data_free(d);
    free(d);
}
