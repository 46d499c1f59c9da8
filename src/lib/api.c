/* api.c - the public C API of libripples (contracts in ripples.h): a handle
 * around the engine's sim, the key table and the checkpoint files. */
#define RIPPLES_BUILDING_LIB 1
#include "ripples.h"

#include <math.h>
#include <stdarg.h>
#include <stdatomic.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "analyze.h"
#include "checkpoint.h"
#include "config.h"
#include "observe.h"
#include "run.h"
#include "scheme.h"
#include "version.h"

struct ripples_sim {
    ripples_params p;  /* the keys; resolved once started (s.p points here) */
    sim s;
    int started, blown;
    double *init;      /* ripples_set_heights' heights (init_W x init_H), or NULL */
    int init_W, init_H;
    /* ripples_stop's request: the flag the engine's loops poll (s.c.stop
     * points here), lock-free so that a signal handler may set it */
    atomic_int stop;
    char err[2048];
};
_Static_assert(ATOMIC_INT_LOCK_FREE == 2, "the stop flag must be lock-free to be set in a handler");
_Static_assert(RIPPLES_AVAL_BINS == AVAL_BINS && RIPPLES_AVAL_SAND_MIN_EXP == AVAL_SAND_MIN_EXP,
               "ripples.h's avalanche bins are the engine's");

/* advance in chunks short enough (~0.1 s) for the progress callback to
 * answer; where a chunk ends does not change the run (sim_advance) */
#define CHUNK (UINT64_C(1) << 18)

/* Sets the handle's error from printf arguments and returns code. */
#ifdef __GNUC__
__attribute__((format(printf, 3, 4)))
#endif
static int fail(ripples_sim *h, int code, const char *fmt, ...)
{
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(h->err, sizeof h->err, fmt, ap);
    va_end(ap);
    return code;
}

/* Copies msg into the caller's err buffer, if it gave one. */
static void copy_err(char *err, size_t errlen, const char *msg)
{
    if (err && errlen)
        snprintf(err, errlen, "%s", msg);
}

int ripples_api_version(void)
{
    return RIPPLES_API_VERSION;
}

const char *ripples_version(void)
{
    return RIPPLES_VERSION;
}

const char *ripples_build_id(void)
{
    return ripples_build();
}

const char *ripples_key_name(int i)
{
    int n;
    const config_key *k = config_keys(&n);
    return i >= 0 && i < n ? k[i].name : NULL;
}

ripples_sim *ripples_new(void)
{
    ripples_sim *h = calloc(1, sizeof *h);
    if (h) {
        params_defaults(&h->p);
        atomic_init(&h->stop, 0);
    }
    return h;
}

int ripples_set(ripples_sim *h, const char *key, const char *value)
{
    h->err[0] = '\0';
    if (h->started)
        return fail(h, RIPPLES_ESTATE, "%s: keys are set before ripples_start, not after", key);
    if (!key || !value)
        return fail(h, RIPPLES_EINVAL, "ripples_set: key and value must not be NULL");
    return config_set(&h->p, key, value, h->err, sizeof h->err) == 0 ? RIPPLES_OK : RIPPLES_EINVAL;
}

/* Applies INI text to *p as config_load_stream reads a file; "line N: ..."
 * messages.  Returns 0, or -1 with err. */
static int apply_ini(ripples_params *p, const char *text, char *err, size_t errlen)
{
    FILE *f = fmemopen((void *)text, strlen(text), "r");
    if (!f) {
        copy_err(err, errlen, "out of memory reading INI text");
        return -1;
    }
    const int rc = config_load_stream(p, f, "INI text", err, errlen);
    fclose(f);
    return rc;
}

int ripples_set_ini(ripples_sim *h, const char *text)
{
    h->err[0] = '\0';
    if (h->started)
        return fail(h, RIPPLES_ESTATE, "keys are set before ripples_start, not after");
    if (!text)
        return fail(h, RIPPLES_EINVAL, "ripples_set_ini: text must not be NULL");
    if (!text[0])
        return RIPPLES_OK; /* fmemopen refuses a zero size */
    return apply_ini(&h->p, text, h->err, sizeof h->err) == 0 ? RIPPLES_OK : RIPPLES_EINVAL;
}

int ripples_get(const ripples_sim *h, const char *key, char *buf, size_t n)
{
    const int i = key ? config_key_index(key) : -1;
    if (i < 0 || !buf || n == 0)
        return RIPPLES_EINVAL;
    int nk;
    char tmp[RIPPLES_PATH_MAX + 32];
    config_format(&h->p, &config_keys(&nk)[i], tmp, sizeof tmp);
    if (strlen(tmp) >= n)
        return RIPPLES_EINVAL;
    memcpy(buf, tmp, strlen(tmp) + 1);
    return RIPPLES_OK;
}

int ripples_set_heights(ripples_sim *h, const double *heights, int W, int H)
{
    h->err[0] = '\0';
    if (h->started)
        return fail(h, RIPPLES_ESTATE, "ripples_set_heights: before ripples_start, not after");
    if (heights && (W < 3 || H < 3 || W > 65535 || H > 65535))
        return fail(h, RIPPLES_EINVAL, "ripples_set_heights: W and H must be in [3, 65535] "
                    "(got W = %d, H = %d)", W, H);
    double *copy = NULL;
    if (heights) {
        const size_t n = (size_t)W * (size_t)H;
        copy = malloc(n * sizeof *copy);
        if (!copy)
            return fail(h, RIPPLES_ENOMEM, "out of memory for %d x %d heights", W, H);
        memcpy(copy, heights, n * sizeof *copy);
    }
    free(h->init);
    h->init = copy;
    h->init_W = W;
    h->init_H = H;
    return RIPPLES_OK;
}

int ripples_start(ripples_sim *h)
{
    h->err[0] = '\0';
    if (h->started)
        return fail(h, RIPPLES_ESTATE, "ripples_start: already started");
    ripples_params p = h->p; /* a failed start leaves the keys as they were set */
    double *loaded = NULL;
    if (h->init && (p.W != h->init_W || p.H != h->init_H))
        return fail(h, RIPPLES_EINVAL, "the initial heights (ripples_set_heights) are %d x %d, "
                    "but W = %d, H = %d", h->init_W, h->init_H, p.W, p.H);
    if (!h->init && p.init[0] && run_load_init(&p, &loaded, h->err, sizeof h->err) != 0)
        return RIPPLES_EIO;
    if (params_validate(&p, h->err, sizeof h->err) != 0) {
        free(loaded);
        return RIPPLES_EINVAL;
    }
    run_resolve(&p);
    const ripples_params keep = h->p;
    h->p = p;
    const int rc = sim_init_stop(&h->s, &h->p, h->init ? h->init : loaded, &h->stop);
    free(loaded);
    if (rc == 0) { /* the lattice has them now */
        free(h->init);
        h->init = NULL;
    }
    if (rc != 0) {
        h->p = keep;
        if (rc == SIM_STOPPED)
            return fail(h, RIPPLES_STOPPED, "stopped while the initial state was built");
        snprintf(h->err, sizeof h->err, "%s", h->s.err);
        return rc == SIM_BLOWUP ? RIPPLES_EBLOWUP : RIPPLES_ENOMEM;
    }
    h->started = 1;
    return RIPPLES_OK;
}

/* The handle of ripples_create*: configured by `configure`, then started;
 * NULL with err on failure. */
static ripples_sim *create_with(int (*configure)(ripples_sim *, const void *), const void *arg,
                                char *err, size_t errlen)
{
    ripples_sim *h = ripples_new();
    if (!h) {
        copy_err(err, errlen, "out of memory");
        return NULL;
    }
    if (configure(h, arg) != RIPPLES_OK || ripples_start(h) != RIPPLES_OK) {
        copy_err(err, errlen, h->err);
        ripples_free(h);
        return NULL;
    }
    return h;
}

typedef struct {
    const char *const *keys, *const *values;
    int n;
} kv_list;

/* create_with's configure steps: the pairs of a kv_list, or INI text. */
static int set_pairs(ripples_sim *h, const void *arg)
{
    const kv_list *kv = arg;
    for (int i = 0; i < kv->n; i++) {
        const int rc = ripples_set(h, kv->keys[i], kv->values[i]);
        if (rc != RIPPLES_OK)
            return rc;
    }
    return RIPPLES_OK;
}

static int set_text(ripples_sim *h, const void *arg)
{
    return ripples_set_ini(h, arg);
}

ripples_sim *ripples_create(const char *const *keys, const char *const *values, int n,
                            char *err, size_t errlen)
{
    if (n < 0 || (n > 0 && (!keys || !values))) {
        copy_err(err, errlen, "ripples_create: n keys and values, n >= 0");
        return NULL;
    }
    const kv_list kv = {keys, values, n};
    return create_with(set_pairs, &kv, err, errlen);
}

ripples_sim *ripples_create_ini(const char *text, char *err, size_t errlen)
{
    return create_with(set_text, text ? text : "", err, errlen);
}

/* A blow-up that sim_advance does not see itself, in the observables ob of
 * the live heights: non-finite heights, or a relief past sim_relief_bound.
 * Returns 0, or -1 with h->err. */
static int check_heights(ripples_sim *h, const observables *o)
{
    const observables ob = *o;
    if (!ob.finite)
        return fail(h, -1, "non-finite heights at iteration %llu (a blow-up)",
                    (unsigned long long)h->s.t);
    if (ob.relief > sim_relief_bound(&h->s, h->s.t))
        return fail(h, -1, "runaway relief %.3g > bound %.3g at iteration %llu (a blow-up; "
                    "scheme=sync needs D <= %g)", ob.relief, sim_relief_bound(&h->s, h->s.t),
                    (unsigned long long)h->s.t, SYNC_D_MAX);
    return 0;
}

/* Measures the live heights into *ob and checks them (check_heights); a
 * blow-up blows the handle up.  Returns RIPPLES_OK or RIPPLES_EBLOWUP. */
static int check_live(ripples_sim *h, observables *ob)
{
    sim_observe(&h->s, ob);
    if (check_heights(h, ob) != 0) {
        h->blown = 1;
        return RIPPLES_EBLOWUP;
    }
    return RIPPLES_OK;
}

/* ripples_advance (check = 1: the heights checked after each chunk) and
 * ripples_advance_unchecked (check = 0). */
static int advance(ripples_sim *h, uint64_t t, ripples_progress_fn progress, void *user,
                   int check)
{
    h->err[0] = '\0';
    if (!h->started)
        return fail(h, RIPPLES_ESTATE, "ripples_advance: call ripples_start first");
    if (h->blown)
        return fail(h, RIPPLES_ESTATE, "ripples_advance: the run blew up before; read or free it");
    if (t > h->p.iters)
        return fail(h, RIPPLES_EINVAL, "advance to t = %llu is past iters = %llu, the run's "
                    "planned end: set iters to at least %llu when creating it",
                    (unsigned long long)t, (unsigned long long)h->p.iters,
                    (unsigned long long)t);
    while (h->s.t < t) {
        const uint64_t stop = t - h->s.t > CHUNK ? h->s.t + CHUNK : t;
        const int rc = sim_advance(&h->s, stop, h->p.iters);
        if (rc == SIM_STOPPED)
            return fail(h, RIPPLES_STOPPED, "stopped at iteration %llu%s",
                        (unsigned long long)h->s.t, h->s.unstable ? ", inside an avalanche" : "");
        if (rc != 0) {
            h->blown = 1;
            snprintf(h->err, sizeof h->err, "%s", h->s.err);
            return RIPPLES_EBLOWUP;
        }
        observables ob;
        if (check && check_live(h, &ob) != RIPPLES_OK)
            return RIPPLES_EBLOWUP;
        if (progress && progress(h->s.t, t, user) != 0 && h->s.t < t)
            return RIPPLES_STOPPED;
    }
    return RIPPLES_OK;
}

int ripples_advance(ripples_sim *h, uint64_t t, ripples_progress_fn progress, void *user)
{
    return advance(h, t, progress, user, 1);
}

int ripples_advance_unchecked(ripples_sim *h, uint64_t t, ripples_progress_fn progress,
                              void *user)
{
    return advance(h, t, progress, user, 0);
}

void ripples_set_active_threads(ripples_sim *h, int n)
{
    if (h && h->started)
        sim_set_threads(&h->s, n);
}

void ripples_stop(ripples_sim *h)
{
    atomic_store_explicit(&h->stop, 1, memory_order_relaxed);
}

int ripples_stop_requested(const ripples_sim *h)
{
    return atomic_load_explicit(&((ripples_sim *)h)->stop, memory_order_relaxed);
}

void ripples_clear_stop(ripples_sim *h)
{
    atomic_store_explicit(&h->stop, 0, memory_order_relaxed);
}

/* Copies observe's measures into the public struct. */
static void copy_stats(const observables *ob, ripples_stats *out)
{
    out->hmax = ob->hmax;
    out->hmin = ob->hmin;
    out->relief = ob->relief;
    out->mean = ob->mean;
    out->mass = ob->mass;
    out->rough = ob->rough;
    out->finite = ob->finite;
}

int ripples_lattice_stats(const ripples_sim *h, ripples_stats *out)
{
    if (!h->started)
        return RIPPLES_ESTATE;
    observables ob;
    sim_observe(&h->s, &ob);
    copy_stats(&ob, out);
    return RIPPLES_OK;
}

int ripples_check(ripples_sim *h, ripples_stats *out)
{
    h->err[0] = '\0';
    if (!h->started)
        return fail(h, RIPPLES_ESTATE, "ripples_check: call ripples_start first");
    observables ob;
    const int rc = check_live(h, &ob);
    if (out)
        copy_stats(&ob, out);
    return rc;
}

int ripples_counters(const ripples_sim *h, ripples_counts *out)
{
    if (!h->started)
        return RIPPLES_ESTATE;
    const sim *s = &h->s;
    memset(out, 0, sizeof *out);
    out->t = s->t;
    out->topples = s->topples;
    out->relax_topples = s->relax_topples;
    out->deferred = s->deferred;
    out->phase = s->phase;
    out->unstable = s->unstable;
    out->blown = h->blown;
    out->quiet = s->aval.quiet;
    out->cascades = s->aval.cascades;
    out->sum_size = s->aval.sum_size;
    out->max_size = s->aval.max_size;
    out->sum_sand = s->aval.sum_sand;
    memcpy(out->size, s->aval.size, sizeof out->size);
    memcpy(out->sand, s->aval.sand, sizeof out->sand);
    return RIPPLES_OK;
}

/* The handle's keys resolved as ripples_start resolves them (a started
 * handle's are already). */
static ripples_params resolved(const ripples_sim *h)
{
    ripples_params p = h->p;
    if (!h->started)
        run_resolve(&p);
    return p;
}

int ripples_geometry(const ripples_sim *h, int *bands, int *margin, uint64_t *phase_len)
{
    const ripples_params p = resolved(h);
    if (p.scheme != SCHEME_COLOURED)
        return RIPPLES_EINVAL;
    return coloured_geometry(&p, bands, margin, phase_len) == 0 ? RIPPLES_OK : RIPPLES_EINVAL;
}

int ripples_simd_lanes(ripples_sim *h)
{
    const ripples_params p = resolved(h);
    if (p.scheme != SCHEME_COLOURED)
        return fail(h, RIPPLES_EINVAL, "the scheme is %s: only the coloured scheme has lanes",
                    sim_scheme_name(p.scheme));
    char err[256];
    const int lanes = coloured_lanes(&p, err, sizeof err);
    return lanes > 0 ? lanes : fail(h, RIPPLES_EINVAL, "%s", err);
}

double ripples_memory_estimate(const ripples_sim *h)
{
    const ripples_params p = resolved(h);
    return run_memory_estimate(&p);
}

uint64_t ripples_time(const ripples_sim *h)
{
    return h->started ? h->s.t : 0;
}

uint64_t ripples_checksum(const ripples_sim *h)
{
    return h->started ? lattice_checksum(&h->s.L) : 0;
}

int ripples_heights(const ripples_sim *h, ripples_view *v)
{
    if (!h->started)
        return RIPPLES_ESTATE;
    v->data = h->s.L.h;
    v->W = h->s.L.W;
    v->H = h->s.L.H;
    v->stride = h->s.L.stride;
    v->elem_size = (int)sizeof(height_t);
    return RIPPLES_OK;
}

int ripples_copy_heights(const ripples_sim *h, double *out)
{
    if (!h->started)
        return RIPPLES_ESTATE;
    sim_export(&h->s, out);
    return RIPPLES_OK;
}

/* Copies analyze_measure's list into the public struct. */
static void copy_measures(const analyze_values *m, ripples_measures *out)
{
    out->n = m->n < RIPPLES_MEASURES_MAX ? m->n : RIPPLES_MEASURES_MAX;
    for (int i = 0; i < out->n; i++) {
        snprintf(out->m[i].name, sizeof out->m[i].name, "%s", m->name[i]);
        out->m[i].value = m->value[i];
    }
}

int ripples_analyze(const double *h, int W, int H, ptrdiff_t stride, double prominence,
                    ripples_measures *out, char *err, size_t errlen)
{
    if (!h || !out || W < 3 || H < 3 || W > 65535 || H > 65535 || stride < W) {
        if (err && errlen)
            snprintf(err, errlen, "ripples_analyze: need W, H in [3, 65535] and stride >= W "
                     "(got W = %d, H = %d, stride = %td)", W, H, stride);
        return RIPPLES_EINVAL;
    }
    double *dense = (double *)h;
    if (stride != W) {
        dense = malloc((size_t)W * (size_t)H * sizeof *dense);
        if (!dense) {
            copy_err(err, errlen, "out of memory");
            return RIPPLES_ENOMEM;
        }
        for (int y = 0; y < H; y++)
            memcpy(dense + (size_t)y * W, h + (ptrdiff_t)y * stride, (size_t)W * sizeof *dense);
    }
    analyze_values m;
    const int rc = analyze_measure(dense, W, H, prominence, NULL, &m);
    if (dense != h)
        free(dense);
    if (rc != 0) {
        copy_err(err, errlen, "out of memory");
        return RIPPLES_ENOMEM;
    }
    copy_measures(&m, out);
    return RIPPLES_OK;
}

int ripples_observe(ripples_sim *h, double prominence, ripples_measures *out)
{
    h->err[0] = '\0';
    if (!h->started)
        return fail(h, RIPPLES_ESTATE, "ripples_observe: call ripples_start first");
    const size_t n = (size_t)h->s.L.W * (size_t)h->s.L.H;
    double *dense = malloc(n * sizeof *dense);
    if (!dense)
        return fail(h, RIPPLES_ENOMEM, "out of memory");
    sim_export(&h->s, dense);
    const int rc = ripples_analyze(dense, h->s.L.W, h->s.L.H, h->s.L.W, prominence, out, h->err,
                                   sizeof h->err);
    free(dense);
    return rc;
}

int ripples_save(ripples_sim *h, const char *path)
{
    h->err[0] = '\0';
    if (!h->started)
        return fail(h, RIPPLES_ESTATE, "ripples_save: call ripples_start first");
    const int state = h->blown                    ? CKPT_BLOWUP
                      : ripples_stop_requested(h) ? CKPT_INTERRUPTED
                      : h->s.t >= h->p.iters      ? CKPT_FINISHED
                                                  : CKPT_RUNNING;
    return ckpt_save(&h->s, state, path, h->err, sizeof h->err) == 0 ? RIPPLES_OK : RIPPLES_EIO;
}

ripples_sim *ripples_load(const char *path, const char *overrides, int *code, char *err,
                          size_t errlen)
{
    int dummy;
    code = code ? code : &dummy;
    *code = RIPPLES_ENOMEM;
    ripples_sim *h = ripples_new();
    if (!h) {
        copy_err(err, errlen, "out of memory");
        return NULL;
    }
    ckpt_data d;
    *code = RIPPLES_EIO;
    if (ckpt_read(path, &d, h->err, sizeof h->err) != 0) {
        copy_err(err, errlen, h->err);
        ripples_free(h);
        return NULL;
    }
    h->p = d.p;
    h->p.threads = 0; /* this machine's cores, unless overridden: results do not depend on it */
    int rc = d.state == CKPT_BLOWUP ? ckpt_check(&d, &h->p, path, 0, h->err, sizeof h->err) : 0;
    if (rc == 0) {
        *code = RIPPLES_EINVAL;
        rc = overrides && overrides[0] ? apply_ini(&h->p, overrides, h->err, sizeof h->err) : 0;
    }
    if (rc == 0)
        rc = params_validate(&h->p, h->err, sizeof h->err);
    if (rc == 0) {
        run_resolve(&h->p);
        /* a finished run's checkpoint loads at t = iters: to be read, or
         * advanced once an override raised iters */
        rc = ckpt_check(&d, &h->p, path, 0, h->err, sizeof h->err);
    }
    if (rc == 0) {
        rc = ckpt_restore(&h->s, &h->p, &d, &h->stop);
        if (rc != 0) {
            *code = RIPPLES_ENOMEM;
            snprintf(h->err, sizeof h->err, "%s", h->s.err);
        }
    }
    ckpt_data_free(&d);
    if (rc != 0) {
        copy_err(err, errlen, h->err);
        ripples_free(h);
        return NULL;
    }
    *code = RIPPLES_OK;
    h->started = 1;
    return h;
}

int ripples_restore(ripples_sim *h, const char *path)
{
    h->err[0] = '\0';
    if (h->started)
        return fail(h, RIPPLES_ESTATE, "ripples_restore: already started");
    if (!path)
        return fail(h, RIPPLES_EINVAL, "ripples_restore: path must not be NULL");
    ripples_params p = h->p; /* a failed restore leaves the keys as they were set */
    if (params_validate(&p, h->err, sizeof h->err) != 0)
        return RIPPLES_EINVAL;
    run_resolve(&p);
    ckpt_data d;
    if (ckpt_read(path, &d, h->err, sizeof h->err) != 0)
        return RIPPLES_EIO;
    int code = RIPPLES_OK;
    if (ckpt_check(&d, &p, path, 0, h->err, sizeof h->err) != 0)
        code = d.state == CKPT_BLOWUP ? RIPPLES_EIO : RIPPLES_EINVAL;
    if (code == RIPPLES_OK) {
        const ripples_params keep = h->p;
        h->p = p;
        const int rc = ckpt_restore(&h->s, &h->p, &d, &h->stop);
        if (rc == 0) {
            h->started = 1;
        } else {
            h->p = keep;
            snprintf(h->err, sizeof h->err, "%s", h->s.err);
            code = rc == SIM_STOPPED ? RIPPLES_STOPPED
                   : rc == SIM_BLOWUP ? RIPPLES_EBLOWUP : RIPPLES_ENOMEM;
        }
    }
    ckpt_data_free(&d);
    return code;
}

const char *ripples_error(const ripples_sim *h)
{
    return h->err;
}

void ripples_free(ripples_sim *h)
{
    if (!h)
        return;
    if (h->started)
        sim_free(&h->s);
    free(h->init);
    free(h);
}
