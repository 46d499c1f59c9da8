/* test_stats.c - the coloured scheme against the serial reference, statistically.
 *
 * The coloured scheme changes only the order of updates, so over an ensemble of
 * seeds its observables must agree with the serial scheme's within their
 * standard errors.  Ensemble: NSEED = 8 seeds per scheme (seeds 101..108 serial,
 * 201..208 coloured), SCA at the paper's defaults on 64 x 64, 1.2e6 iterations
 * (293 MCS, ripples formed and merging), sampled at 4 times.  Observables:
 * relief(t) and hmax(t) at the 4 times, topples per iteration over the run, and
 * the mean wavenumber of the row-averaged power spectrum along x at the end.
 * Tolerance: |mean_c - mean_s| <= 4 * sqrt(se_c^2 + se_s^2) for every
 * observable.  The same comparison runs for NO, over 1.2e7 iterations.  All runs are deterministic, so the verdict is reproducible.
 * A control checks the test has power: a serial ensemble at eps = 0.45 instead
 * of 0.3 must differ from the reference by more than 4 standard errors in at
 * least one observable.
 */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "config.h"
#include "ensemble.h"
#include "harness.h"
#include "observe.h"
#include "scheme.h"

#define NSEED 8
#define NTIME ENS_NTIME
#define NOBS (2 * NTIME + 2)
#define ZMAX 4.0

static const char *obs_name(int k, char *buf, size_t n)
{
    if (k < NTIME)
        snprintf(buf, n, "relief(t%d)", k + 1);
    else if (k < 2 * NTIME)
        snprintf(buf, n, "hmax(t%d)", k - NTIME + 1);
    else
        snprintf(buf, n, k == 2 * NTIME ? "topples/iter" : "wavenumber");
    return buf;
}

/* Runs one member and fills its NOBS observables. */
static int member(model_kind model, scheme_kind sch, uint64_t seed, double eps, double *obs)
{
    ripples_params p;
    params_defaults(&p);
    p.model = model;
    p.W = p.H = 64;
    p.iters = model == MODEL_NO ? 12000000 : 1200000;  /* NO is ~15x cheaper, grows slower */
    p.scheme = sch;
    p.threads = 2;
    p.seed = seed;
    p.eps = eps;
    ens_obs o;
    char err[256];
    if (ens_member(&p, &o, NULL, NULL, NULL, err, sizeof err) != 0) {
        fprintf(stderr, "  member seed %llu: %s\n", (unsigned long long)seed, err);
        return -1;
    }
    for (int i = 0; i < NTIME; i++) {
        obs[i] = o.relief[i];
        obs[NTIME + i] = o.hmax[i];
    }
    obs[2 * NTIME] = o.topples_per_iter;
    obs[2 * NTIME + 1] = o.wavenumber;
    return 0;
}

typedef struct {
    double mean[NOBS], se[NOBS];
} ensemble;

static int run_ensemble(model_kind model, scheme_kind sch, uint64_t seed0, double eps, ensemble *e)
{
    double v[NSEED][NOBS];
    for (int i = 0; i < NSEED; i++)
        if (member(model, sch, seed0 + (uint64_t)i, eps, v[i]) != 0)
            return -1;
    for (int k = 0; k < NOBS; k++)
        ens_mean_se(&v[0][k], NSEED, NOBS, &e->mean[k], &e->se[k]);
    return 0;
}

/* Largest |z| over the observables, printing the table. */
static double compare(const char *label, const ensemble *ref, const ensemble *e)
{
    double zmax = 0;
    char name[32];
    printf("     %-14s %12s %10s %12s %10s %7s\n", label, "serial", "se", "other", "se", "z");
    for (int k = 0; k < NOBS; k++) {
        const double z = ens_z(ref->mean[k], ref->se[k], e->mean[k], e->se[k]);
        printf("     %-14s %12.5g %10.3g %12.5g %10.3g %7.2f\n", obs_name(k, name, sizeof name),
               ref->mean[k], ref->se[k], e->mean[k], e->se[k], z);
        zmax = fabs(z) > zmax ? fabs(z) : zmax;
    }
    return zmax;
}

static ensemble reference;
static int have_reference;

static const ensemble *get_reference(test_ctx *t)
{
    if (!have_reference) {
        CHECK(t, run_ensemble(MODEL_SCA, SCHEME_SERIAL, 101, 0.3, &reference) == 0);
        have_reference = 1;
    }
    return &reference;
}

static void test_coloured_matches_serial(test_ctx *t)
{
    const ensemble *ref = get_reference(t);
    ensemble col;
    CHECK(t, run_ensemble(MODEL_SCA, SCHEME_COLOURED, 201, 0.3, &col) == 0);
    const double z = compare("coloured", ref, &col);
    printf("     largest |z| = %.2f (tolerance %.1f)\n", z, ZMAX);
    CHECK(t, z <= ZMAX);
}

static void test_control_has_power(test_ctx *t)
{
    const ensemble *ref = get_reference(t);
    ensemble other;
    CHECK(t, run_ensemble(MODEL_SCA, SCHEME_SERIAL, 301, 0.45, &other) == 0);
    const double z = compare("eps=0.45", ref, &other);
    printf("     largest |z| = %.2f (must exceed %.1f)\n", z, ZMAX);
    CHECK(t, z > ZMAX);
}

/* The same comparison for NO (no avalanches: topples/iter is 0 on both sides). */
static void test_no_coloured_matches_serial(test_ctx *t)
{
    ensemble ser, col;
    CHECK(t, run_ensemble(MODEL_NO, SCHEME_SERIAL, 101, 0.3, &ser) == 0);
    CHECK(t, run_ensemble(MODEL_NO, SCHEME_COLOURED, 201, 0.3, &col) == 0);
    const double z = compare("NO coloured", &ser, &col);
    printf("     largest |z| = %.2f (tolerance %.1f)\n", z, ZMAX);
    CHECK(t, z <= ZMAX);
}

static const test_case cases[] = {
    {"stats_no_coloured_matches_serial", test_no_coloured_matches_serial},
    {"stats_coloured_matches_serial", test_coloured_matches_serial},
    {"stats_control_has_power", test_control_has_power},
};

int main(int argc, char **argv)
{
    if (getenv("RIPPLES_SANITIZED")) {
        /* statistics need the full-length runs, which sanitizers make 10x slower;
         * the sanitizer pass covers the same code paths in test_model */
        printf("skipped under sanitizers\n0 passed, 0 failed\n");
        return 0;
    }
    return test_run_all(cases, (int)(sizeof cases / sizeof *cases), argc > 1 ? argv[1] : NULL);
}
