/* frames.c - the run's frame writer (contract in frames.h). */
#include "frames.h"
#include "model.h"

#include <errno.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>
#include <sys/types.h>
#include <unistd.h>
#ifdef _OPENMP
#include <omp.h>
#endif

#include "scheme.h"
#include "version.h"

struct pending_frame {
    char relpath[96];
    uint64_t t;
    int profile_row;
    double offset;  /* the frame's mean height, subtracted before the float32 store */
};

/* Contract in frames.h. */
void frames_caption(const ripples_params *p, char *buf, size_t n)
{
    char sca[96] = ""; /* the keys that only SCA reads */
    if (p->model == MODEL_SCA)
        snprintf(sca, sizeof sca, ", theta_r = %.6g, tau = %.3g", p->theta_r, p->tau);
    snprintf(buf, n,
             "%s %d x %d, flux %s, q0 = %.6g, delta = %.6g, eps = %.6g, D = %.6g%s, scheme %s, "
             "seed %llu", p->model == MODEL_NO ? "NO" : "SCA", p->W, p->H, model_flux_name(p->flux),
             p->q0, p->delta, p->eps, p->D, sca, sim_scheme_name(p->scheme),
             (unsigned long long)p->seed);
}

int framer_init(framer *f, const ripples_params *p, const char *dir, char *err, size_t errlen)
{
    memset(f, 0, sizeof *f);
    f->p = p;
    f->W = p->W;
    f->H = p->H;
    snprintf(f->dir, sizeof f->dir, "%s", dir);
    render_opts_default(&f->ro);
    f->ro.zoom = p->zoom;
    f->ro.shade = p->shade;
    f->ro.vmin = p->vmin;
    f->ro.vmax = p->vmax;
    f->ro.annotate = p->annotate;
    f->deferred = !(p->vmin < p->vmax) && p->frame_scale == FRAME_SCALE_RUN;
    if (p->zoom < 1 || p->zoom > 64) { /* found now, not after the run */
        snprintf(err, errlen, "zoom = %d is out of range 1..64", p->zoom);
        return -1;
    }
    f->lo = HUGE_VAL;
    f->hi = -HUGE_VAL;
    snprintf(f->params, sizeof f->params,
             "model=%s W=%d H=%d delta=%.6g eps=%.6g D=%.6g theta_r=%.6g flux=%s q0=%.6g tau=%.3g "
             "scheme=%s", p->model == MODEL_NO ? "no" : "sca", p->W, p->H, p->delta, p->eps, p->D,
             p->theta_r, model_flux_name(p->flux), p->q0, p->tau, sim_scheme_name(p->scheme));
    frames_caption(p, f->caption, sizeof f->caption);
    f->scale = p->vmin < p->vmax ? "fixed" : p->frame_scale == FRAME_SCALE_RUN ? "run" : "frame";
    if (!f->deferred)
        return 0;
    const size_t n = (size_t)p->W * (size_t)p->H;
    f->row = malloc(n * sizeof *f->row);
    f->back = malloc(n * sizeof *f->back);
    snprintf(f->store_path, sizeof f->store_path, "%s/.frames.raw", dir);
    f->store = f->row && f->back ? fopen(f->store_path, "w+b") : NULL;
    if (!f->store) {
        snprintf(err, errlen, "%s: %s", f->row && f->back ? f->store_path : "frames",
                 f->row && f->back ? strerror(errno) : "out of memory");
        framer_free(f);
        return -1;
    }
    return 0;
}

/* Renders h with range [vmin, vmax] (vmin >= vmax: the frame's own) and
 * writes it as dir/relpath with the run's text chunks (and render_png's
 * colour range), the strip captioned with t and the model, in the memory
 * of *rb (the calling thread's).  Reads f only, so that framer_finish may
 * draw several frames at once; the caller counts f->written. */
static int draw(const framer *f, const char *relpath, const double *h, uint64_t t, int profile_row,
                double vmin, double vmax, render_buffers *rb, char *err, size_t errlen)
{
    char path[RIPPLES_PATH_MAX + 128], tbuf[32], mcs[32], seed[32], cap0[96];
    snprintf(path, sizeof path, "%s/%s", f->dir, relpath);
    snprintf(tbuf, sizeof tbuf, "%llu", (unsigned long long)t);
    const double m = (double)t / ((double)f->W * f->H);
    snprintf(mcs, sizeof mcs, "%.3f", m);
    snprintf(seed, sizeof seed, "%llu", (unsigned long long)f->p->seed);
    snprintf(cap0, sizeof cap0, "t = %llu (%.4g MCS), colour scale: %s", (unsigned long long)t,
             m, f->scale);
    const char *model = f->p->model == MODEL_NO ? "no" : "sca";
    const char *keys[] = {"Software", "iteration", "mcs", "seed", "model", "parameters"};
    const char *vals[] = {"ripples " RIPPLES_VERSION, tbuf, mcs, seed, model, f->params};
    render_opts ro = f->ro;
    ro.vmin = vmin;
    ro.vmax = vmax;
    ro.profile_row = profile_row;
    ro.caption[0] = cap0;
    ro.caption[1] = f->caption;
    const int rc = render_png_reuse(path, h, f->W, f->H, &ro, f->scale, 6, keys, vals, rb, NULL,
                                    NULL, err, errlen);
    return rc == 0 ? 0 : -1;
}

int framer_add(framer *f, const char *relpath, const double *h, uint64_t t, int profile_row,
               char *err, size_t errlen)
{
    if (strlen(relpath) >= sizeof f->pend[0].relpath) {
        snprintf(err, errlen, "frame name %s is too long", relpath);
        return -1;
    }
    if (!f->deferred) {
        if (draw(f, relpath, h, t, profile_row, f->ro.vmin, f->ro.vmax, &f->rb, err, errlen) != 0)
            return -1;
        f->written++;
        return 0;
    }
    if (f->npend == f->cap) {
        const size_t cap = f->cap ? 2 * f->cap : 16;
        struct pending_frame *np = realloc(f->pend, cap * sizeof *np);
        if (!np) {
            snprintf(err, errlen, "out of memory for the frame list");
            return -1;
        }
        f->pend = np;
        f->cap = cap;
    }
    /* float32 keeps 24 bits: relative to the frame's mean, that is far finer
     * than a colour level whatever h0 is (stored absolute, h0 = 1e6 would
     * leave steps of 0.06) */
    const size_t n = (size_t)f->W * (size_t)f->H;
    double sum = 0;
    size_t nfin = 0;
    for (size_t i = 0; i < n; i++)
        if (isfinite(h[i])) {
            sum += h[i];
            nfin++;
            f->lo = h[i] < f->lo ? h[i] : f->lo;
            f->hi = h[i] > f->hi ? h[i] : f->hi;
        }
    const double offset = nfin ? sum / (double)nfin : 0.0;
    for (size_t i = 0; i < n; i++)
        f->row[i] = (float)(h[i] - offset);
    if (fwrite(f->row, sizeof *f->row, n, f->store) != n) {
        snprintf(err, errlen, "%s: %s", f->store_path, strerror(errno));
        return -1;
    }
    struct pending_frame *pf = &f->pend[f->npend++];
    snprintf(pf->relpath, sizeof pf->relpath, "%s", relpath);
    pf->t = t;
    pf->profile_row = profile_row;
    pf->offset = offset;
    return 0;
}

/* Threads that draw the stored frames: the run's (p->threads, 0: OpenMP's
 * default), at most one a frame. */
static int finish_threads(const framer *f)
{
    int T = f->p->threads;
#ifdef _OPENMP
    if (T <= 0)
        T = omp_get_max_threads();
#else
    T = 1;
#endif
    T = T < 1 ? 1 : T;
    return (size_t)T > f->npend ? (int)(f->npend > 0 ? f->npend : 1) : T;
}

/* Reads stored frame k (n floats) into r and makes its heights in back.
 * Returns 0, or -1 with a message in err. */
static int read_frame(const framer *f, size_t k, float *r, double *back, char *err, size_t errlen)
{
    const size_t n = (size_t)f->W * (size_t)f->H, bytes = n * sizeof *r;
    const off_t at = (off_t)(k * bytes);
    size_t got = 0;
    while (got < bytes) {
        const ssize_t m = pread(fileno(f->store), (char *)r + got, bytes - got, at + (off_t)got);
        if (m <= 0) {
            snprintf(err, errlen, "%s: short read of frame %zu%s%s", f->store_path, k,
                     m < 0 ? ": " : "", m < 0 ? strerror(errno) : "");
            return -1;
        }
        got += (size_t)m;
    }
    for (size_t i = 0; i < n; i++)
        back[i] = (double)r[i] + f->pend[k].offset;
    return 0;
}

/* Contract in frames.h.  The stored frames are independent: each thread
 * takes the next frame not yet taken, reads it from the store and draws it
 * into its own file, so the files are those of drawing them one at a time,
 * and a thread that starts late (a busy machine) leaves its share to the
 * others.  Every frame is tried; a failure reports the first failing frame
 * in frame order. */
int framer_finish(framer *f, char *err, size_t errlen)
{
    if (!f->deferred || !f->store)
        return 0;
    const size_t n = (size_t)f->W * (size_t)f->H;
    int rc = 0;
    if (fflush(f->store) != 0) {
        snprintf(err, errlen, "%s: %s", f->store_path, strerror(errno));
        rc = -1;
    }
    /* a flat run (lo == hi) falls back to render's own range, which copes */
    const double lo = f->lo < f->hi ? f->lo : 0.0, hi = f->lo < f->hi ? f->hi : 0.0;
    int T = finish_threads(f);
    typedef char msg[2 * RIPPLES_PATH_MAX + 256];
    const size_t np = f->npend > 0 ? f->npend : 1; /* malloc(0) may be NULL */
    msg *errs = rc == 0 ? malloc(np * sizeof *errs) : NULL;
    int *rcs = errs ? malloc(np * sizeof *rcs) : NULL;
    /* buffers of threads 1..T-1 (thread 0 has f->row, f->back and f->rb) */
    float *rows = NULL;
    double *backs = NULL;
    render_buffers *rbs = NULL;
    if (T > 1 && n <= SIZE_MAX / sizeof(double) / (size_t)(T - 1)) {
        rows = malloc((size_t)(T - 1) * n * sizeof *rows);
        backs = rows ? malloc((size_t)(T - 1) * n * sizeof *backs) : NULL;
        rbs = backs ? calloc((size_t)(T - 1), sizeof *rbs) : NULL;
    }
    if (!rbs)
        T = 1; /* no memory for more: one thread */
    if (rc == 0 && (!errs || !rcs)) {
        snprintf(err, errlen, "out of memory drawing the frames");
        rc = -1;
    }
    size_t next = 0; /* the next frame to take */
    if (rc == 0) {
#pragma omp parallel num_threads(T) if (T > 1)
        {
            int tid = 0;
#ifdef _OPENMP
            tid = omp_get_thread_num();
#endif
            float *r = tid == 0 ? f->row : rows + (size_t)(tid - 1) * n;
            double *back = tid == 0 ? f->back : backs + (size_t)(tid - 1) * n;
            render_buffers *rb = tid == 0 ? &f->rb : &rbs[tid - 1];
            for (;;) {
                size_t k;
#pragma omp atomic capture
                k = next++;
                if (k >= f->npend)
                    break;
                const struct pending_frame *pf = &f->pend[k];
                rcs[k] = read_frame(f, k, r, back, errs[k], sizeof errs[k]);
                if (rcs[k] == 0)
                    rcs[k] = draw(f, pf->relpath, back, pf->t, pf->profile_row, lo, hi, rb,
                                  errs[k], sizeof errs[k]);
            }
        }
        for (size_t k = 0; k < f->npend; k++) {
            if (rcs[k] == 0) {
                f->written++;
            } else if (rc == 0) {
                snprintf(err, errlen, "%s", errs[k]);
                rc = -1;
            }
        }
    }
    free(errs);
    free(rcs);
    for (int i = 0; rbs && i < T - 1; i++)
        render_buffers_free(&rbs[i]);
    free(rbs);
    free(rows);
    free(backs);
    fclose(f->store);
    f->store = NULL;
    if (rc == 0)
        remove(f->store_path);
    else /* the heights of the frames not drawn stay on disk */
        snprintf(err + strlen(err), errlen > strlen(err) ? errlen - strlen(err) : 0,
                 "; the frames' heights are kept in %s (float32, W*H per frame, minus each "
                 "frame's mean)", f->store_path);
    f->npend = 0;
    return rc;
}

void framer_free(framer *f)
{
    if (f->store) {
        fclose(f->store);
        remove(f->store_path);
    }
    free(f->pend);
    free(f->row);
    free(f->back);
    render_buffers_free(&f->rb);
    memset(f, 0, sizeof *f);
}
