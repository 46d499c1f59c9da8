/* bench_accuracy.c - `ripples bench --accuracy`: every scheme and numerical
 * setting against an ensemble of serial-reference runs, on one chart of speed
 * against accuracy.
 *
 * Method (docs/speed-vs-accuracy.md says it in prose):
 *   - a *method* is a set of --set pairs (scheme, phase_len, bands, tau, tanh)
 *     applied over the paper's default parameters; the reference is the serial
 *     scheme with the defaults;
 *   - each method runs an ensemble of S members (seeds B0 + i), the reference
 *     S members with other seeds (A0 + i), so the two are independent and
 *     z = (mean_m - mean_ref) / sqrt(se_m^2 + se_ref^2) is N(0, 1) when the
 *     method changes nothing (ensemble.h); the "serial other seeds" method is
 *     that null case, measured: its |z| shows the noise floor;
 *   - observables (ensemble.h): relief and hmax at 4 times and averaged over
 *     them, the final wavelength and sigma, topples per iteration (SCA), the
 *     final defect density (crests.h: kinks + antikinks per cell), and the L1
 *     distance between the mean normalised final spectra;
 *   - the headline deviation is max |z| over relief_avg, hmax_avg, defects,
 *     wavelength, sigma and topples/iter (SCA), with an error bar of 1 (z has
 *     unit variance); the null method gives the multiple-comparison floor;
 *   - throughput: iterations per second of the sim_advance calls of each
 *     member (2 threads for coloured and sync; serial is 1 thread by design),
 *     median, min and max over the S members.
 * Writes a CSV and a PNG chart (throughput, log x, against the deviation).
 *
 * --compare REF.csv METHOD.csv runs nothing: it takes the means and standard
 * errors the two CSVs hold (e.g. the double binary's and ripples-float's, same
 * options) and scores every row of METHOD.csv against the serial-reference row
 * of REF.csv, then writes the table, CSV and chart as above (the per-time z
 * columns and spectrum_l1 stay empty: the CSV keeps neither series nor spectra).
 */
#include "bench.h"
#include "bench_common.h"

#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "cliopt.h"
#include "config.h"
#include "crests.h"
#include "ensemble.h"
#include "fsutil.h"
#include "plot.h"
#include "run.h"
#include "scheme.h"
#include "timer.h"
#include "version.h"

#define ACC_MAX_SEEDS 1000
#define ACC_SEED_REF 1000   /* reference seeds ACC_SEED_REF + i */
#define ACC_SEED_OTHER 2000 /* every other method's seeds */

/* A method: --set pairs over the defaults, with size-dependent coloured
 * geometry expressed as factors. */
typedef struct {
    const char *name;
    const char *set;      /* space-separated KEY=VALUE pairs */
    double phase_mult;    /* > 0: phase_len = auto * phase_mult */
    int two_row_bands;    /* 1: bands = H/2 rounded down to even (2-row bands) */
    int sca_only;         /* the setting means nothing for NO */
} acc_method;

/* Every method but the tanh ones pins tanh = exact, the reference's own, so
 * that each differs from the reference in the one setting its name gives. */
static const acc_method METHODS[] = {
    {"serial (reference)", "scheme=serial tanh=exact", 0, 0, 0},
    {"serial other seeds", "scheme=serial tanh=exact", 0, 0, 0},
    {"coloured", "scheme=coloured tanh=exact", 0, 0, 0},
    {"coloured phase x4", "scheme=coloured tanh=exact", 4, 0, 0},
    {"coloured phase /4", "scheme=coloured tanh=exact", 0.25, 0, 0},
    {"coloured bands=2", "scheme=coloured bands=2 tanh=exact", 0, 0, 0},
    {"coloured 2-row bands", "scheme=coloured tanh=exact", 0, 1, 0},
    {"tau=1e-12", "scheme=serial tau=1e-12 tanh=exact", 0, 0, 1},
    {"tau=1e-6", "scheme=serial tau=1e-6 tanh=exact", 0, 0, 1},
    {"tau=1e-3", "scheme=serial tau=1e-3 tanh=exact", 0, 0, 1},
    {"order=lifo", "scheme=serial order=lifo tanh=exact", 0, 0, 1},
    {"tanh=fast", "scheme=serial tanh=fast", 0, 0, 0},
    {"coloured tanh=fast", "scheme=coloured tanh=fast", 0, 0, 0},
    {"sync", "scheme=sync tanh=exact", 0, 0, 0},
    {"sync tanh=fast", "scheme=sync tanh=fast", 0, 0, 0},
};
#define NMETHODS ((int)(sizeof METHODS / sizeof METHODS[0]))

/* Headline observables and CSV z columns. */
enum { Z_RELIEF_T = 0, Z_HMAX_T = Z_RELIEF_T + ENS_NTIME, Z_RELIEF_AVG = Z_HMAX_T + ENS_NTIME,
       Z_HMAX_AVG, Z_WAVELENGTH, Z_SIGMA, Z_TOPPLES, Z_DEFECTS, NZ };

typedef struct {
    int quick, seeds, W, H, nmodels;
    model_kind models[2];
    double iters_scale;
    char csv[RIPPLES_PATH_MAX], png[RIPPLES_PATH_MAX];
    char replot[RIPPLES_PATH_MAX]; /* non-empty: only redraw the chart of this CSV */
    char cmp_ref[RIPPLES_PATH_MAX], cmp_m[RIPPLES_PATH_MAX]; /* --compare REF METHOD */
    char cmp_builds[2][600];       /* the "# build:" lines of REF and METHOD */
    char cmdline[1024];
} acc_opts;

typedef struct {
    model_kind model;
    const acc_method *m;
    ripples_params p;        /* resolved parameters of seed 0 */
    int failed;
    char why[256];
    double mean[NZ], se[NZ], z[NZ];
    double zmax;             /* headline deviation */
    double spec_l1;          /* L1 distance of mean normalised spectra to the reference */
    double rate_med, rate_min, rate_max;
    double mass_drift;       /* largest over members */
    double *spec;            /* [W/2 + 1] mean normalised spectrum */
} acc_row;

static const cli_opt ACC_OPTS[] = {
    {"accuracy", 0, CLI_FLAG, NULL, 0, 0, 0, NULL},
    {"quick", 0, CLI_FLAG, NULL, 0, 0, 0,
     "32x32, 4 seeds, 60 MCS (SCA) / 600 MCS (NO): a smoke test\n"
     "of the whole pipeline, under a minute on 2 cores"},
    {"seeds", 0, CLI_INT, "N", 2, ACC_MAX_SEEDS, 0,
     "members per ensemble, 2.." CLI_NUM(ACC_MAX_SEEDS) " (default 8; --quick 4)"},
    {"size", 0, CLI_STR, "N|WxH", 0, 0, 0, "lattice (default 48; --quick 32)"},
    {"models", 0, CLI_STR, "LIST", 0, 0, 0, "no, sca or no,sca (default no,sca)"},
    {"iters-scale", 0, CLI_DOUBLE, "X", 0, 1e4, 1,
     "multiply the run length by X > 0 (default 1: SCA 200 MCS,\n"
     "NO 2000 MCS)"},
    {"csv", 0, CLI_STR, "FILE", 0, 0, 0, "default bench/accuracy.csv"},
    {"png", 0, CLI_STR, "FILE", 0, 0, 0, "default bench/accuracy.png"},
    {"replot", 0, CLI_STR, "CSV", 0, 0, 0,
     "run nothing: redraw the chart (--png) from a CSV this\n"
     "command wrote"},
    {"compare", 0, CLI_STR2, "REF.csv METHOD.csv", 0, 0, 0,
     "run nothing: z of every row of METHOD.csv against the\n"
     "serial (reference) row of REF.csv, from their means and\n"
     "standard errors (e.g. ripples-float's CSV against the\n"
     "double build's, same options); writes the table, --csv\n"
     "and --png"},
    {"help", 'h', CLI_FLAG, NULL, 0, 0, 0, "this text"},
    {NULL, 0, 0, NULL, 0, 0, 0, NULL},
};

static void usage_accuracy(FILE *f)
{
    fprintf(f,
            "usage: ripples bench --accuracy [OPTIONS]\n"
            "\n"
            "Runs every scheme and numerical setting (coloured phase length and bands, tau,\n"
            "tanh=fast, sync) as an ensemble against an ensemble of serial-reference runs\n"
            "with other seeds; reports each observable's deviation in combined standard\n"
            "errors, the distance of the final spectra and the throughput; writes a CSV and\n"
            "a PNG chart of throughput against deviation.\n"
            "\n"
            "options:\n");
    cli_print_options(f, ACC_OPTS, 21);
    fprintf(f,
            "\n"
            "exit status: 0 every method ran, 1 a method failed (its row says why), 2 bad\n"
            "options.\n");
}

static const cli_spec ACC_SPEC = {"ripples bench --accuracy", ACC_OPTS, 0, NULL, usage_accuracy};

/* Contract in bench.h. */
const cli_spec *bench_accuracy_cli_spec(void)
{
    return &ACC_SPEC;
}

/* Copies path v of option `opt` into dst (RIPPLES_PATH_MAX).  Returns 0, or
 * -1 after printing a message (empty, or too long). */
static int acc_path(char *dst, const char *opt, const char *v)
{
    if (!v[0] || strlen(v) >= RIPPLES_PATH_MAX - 16) {
        fprintf(stderr, "ripples bench --accuracy: --%s: empty or too long a path\n", opt);
        return -1;
    }
    strcpy(dst, v);
    return 0;
}

/* Applies one option (a, as read) to o.  Returns 0, or -1 after printing a
 * message. */
static int acc_option(acc_opts *o, const cli_item *a)
{
    const char *v = a->arg;
    if (cli_is(a, "compare")) {
        if (!v[0] || !a->arg2 || !a->arg2[0] || strlen(v) >= RIPPLES_PATH_MAX - 16 ||
            strlen(a->arg2) >= RIPPLES_PATH_MAX - 16) {
            fprintf(stderr, "ripples bench --accuracy: --compare needs two CSV paths, "
                    "REF.csv METHOD.csv\n");
            return -1;
        }
        strcpy(o->cmp_ref, v);
        strcpy(o->cmp_m, a->arg2);
    } else if (cli_is(a, "seeds")) {
        o->seeds = a->i;
    } else if (cli_is(a, "size")) {
        if (cli_parse_size(v, 8, 4096, &o->W, &o->H) != 0) {
            fprintf(stderr, "ripples bench --accuracy: --size '%s': expected N or WxH, "
                    "each 8..4096\n", v);
            return -1;
        }
    } else if (cli_is(a, "models")) {
        if (strcmp(v, "no") == 0 || strcmp(v, "sca") == 0) {
            o->nmodels = 1;
            o->models[0] = strcmp(v, "no") == 0 ? MODEL_NO : MODEL_SCA;
        } else if (strcmp(v, "no,sca") == 0 || strcmp(v, "sca,no") == 0) {
            o->nmodels = 2;
            o->models[0] = MODEL_NO;
            o->models[1] = MODEL_SCA;
        } else {
            fprintf(stderr, "ripples bench --accuracy: --models '%s': expected no, sca or "
                    "no,sca\n", v);
            return -1;
        }
    } else if (cli_is(a, "iters-scale")) {
        o->iters_scale = a->d;
    } else if (cli_is(a, "csv") || cli_is(a, "png") || cli_is(a, "replot")) {
        char *dst = cli_is(a, "csv") ? o->csv : cli_is(a, "png") ? o->png : o->replot;
        return acc_path(dst, a->opt->name, v);
    }
    return 0;
}

/* Parses the options after "bench" (the --accuracy flag among them).  Returns 0
 * to run, CLI_HELP after --help, EXIT_USAGE after the error messages (every
 * bad value). */
static int parse_acc_options(acc_opts *o, int argc, char **argv)
{
    memset(o, 0, sizeof *o);
    o->iters_scale = 1;
    o->nmodels = 2;
    o->models[0] = MODEL_NO;
    o->models[1] = MODEL_SCA;
    snprintf(o->csv, sizeof o->csv, "bench/accuracy.csv");
    snprintf(o->png, sizeof o->png, "bench/accuracy.png");
    size_t len = (size_t)snprintf(o->cmdline, sizeof o->cmdline, "ripples bench");
    for (int i = 0; i < argc && len < sizeof o->cmdline; i++)
        len += (size_t)snprintf(o->cmdline + len, sizeof o->cmdline - len, " %s", argv[i]);
    cli_args args;
    int rc = cli_parse(&ACC_SPEC, argc, argv, &args);
    if (rc == CLI_GO) {
        o->quick = cli_last(&args, "quick") != NULL;
        o->seeds = o->quick ? 4 : 8;
        o->W = o->H = o->quick ? 32 : 48;
        for (int i = 0; i < args.n; i++)
            if (acc_option(o, &args.item[i]) != 0)
                rc = EXIT_USAGE;
    }
    cli_free(&args);
    return rc;
}

/* The parameters of method m for model `model`, seed 0: defaults, the
 * method's pairs, its geometry factors, the run length.  Returns 0, or -1 with
 * a message (a bad pair or a geometry that does not fit). */
static int method_params(const acc_opts *o, model_kind model, const acc_method *m, ripples_params *p,
                         char *err, size_t n)
{
    params_defaults(p);
    p->model = model;
    p->W = o->W;
    p->H = o->H;
    p->threads = 2;
    p->frames = 0;
    const double mcs = (double)o->W * o->H;
    const double len = (model == MODEL_NO ? 2000.0 : 200.0) * (o->quick ? 0.3 : 1.0);
    p->iters = (uint64_t)llround(len * mcs * o->iters_scale);
    if (p->iters < 1)
        p->iters = 1;
    char buf[256];
    snprintf(buf, sizeof buf, "%s", m->set);
    for (char *save = NULL, *tok = strtok_r(buf, " ", &save); tok; tok = strtok_r(NULL, " ", &save))
        if (config_set_pair(p, tok, err, n) != 0)
            return -1;
    if (m->two_row_bands)
        p->bands = (o->H / 2) / 2 * 2;
    if (m->phase_mult > 0) {
        int nb, mg;
        uint64_t pl;
        if (coloured_geometry(p, &nb, &mg, &pl) != 0) {
            snprintf(err, n, "the coloured geometry does not fit %dx%d", o->W, o->H);
            return -1;
        }
        p->phase_len = (uint64_t)llround((double)pl * m->phase_mult);
        if (p->phase_len < 1)
            p->phase_len = 1;
    }
    if (params_validate(p, err, n) != 0)
        return -1;
    run_resolve(p);
    return 0;
}

/* The ens_defect_fn of the accuracy bench: kinks + antikinks per cell of the
 * final lattice (crests_measure, default prominence); NAN if it fails. */
static double defect_density(const double *h, int W, int H, void *ctx)
{
    (void)ctx;
    crests_result r;
    if (crests_measure(h, W, H, -1.0, &r) != 0)
        return NAN;
    const double d = r.defect_density;
    crests_result_free(&r);
    return d;
}

/* Runs the ensemble of row r (seeds seed0 + i) and fills its means, standard
 * errors, rates, mass drift and mean spectrum.  Returns 0, or -1 with r->why. */
static int run_row(const acc_opts *o, acc_row *r, uint64_t seed0)
{
    const int S = o->seeds, K = o->W / 2 + 1;
    double *v = calloc((size_t)S * NZ, sizeof *v), *rates = calloc((size_t)S, sizeof *rates);
    double *spec = calloc((size_t)K, sizeof *spec);
    r->spec = calloc((size_t)K, sizeof *r->spec);
    int rc = 0;
    if (!v || !rates || !spec || !r->spec) {
        snprintf(r->why, sizeof r->why, "out of memory");
        rc = -1;
    }
    r->mass_drift = 0;
    for (int i = 0; rc == 0 && i < S; i++) {
        ripples_params p = r->p;
        p.seed = seed0 + (uint64_t)i;
        ens_obs ob;
        if (ens_member(&p, &ob, spec, defect_density, NULL, r->why, sizeof r->why) != 0) {
            rc = -1;
            break;
        }
        double *row = v + (size_t)i * NZ;
        double ra = 0, ha = 0;
        for (int k = 0; k < ENS_NTIME; k++) {
            row[Z_RELIEF_T + k] = ob.relief[k];
            row[Z_HMAX_T + k] = ob.hmax[k];
            ra += ob.relief[k] / ENS_NTIME;
            ha += ob.hmax[k] / ENS_NTIME;
        }
        row[Z_RELIEF_AVG] = ra;
        row[Z_HMAX_AVG] = ha;
        row[Z_WAVELENGTH] = ob.wavelength;
        row[Z_SIGMA] = ob.sigma;
        row[Z_TOPPLES] = r->model == MODEL_SCA ? ob.topples_per_iter : NAN;
        row[Z_DEFECTS] = ob.defects;
        rates[i] = ob.seconds > 0 ? ob.iters_done / ob.seconds : NAN;
        r->mass_drift = ob.mass_drift > r->mass_drift ? ob.mass_drift : r->mass_drift;
        for (int k = 0; k < K; k++)
            r->spec[k] += spec[k] / S;
    }
    if (rc == 0) {
        for (int k = 0; k < NZ; k++)
            ens_mean_se(v + k, S, NZ, &r->mean[k], &r->se[k]);
        bench_median(rates, S, &r->rate_med, &r->rate_min, &r->rate_max);
    }
    free(v);
    free(rates);
    free(spec);
    return rc;
}

/* Fills r's z scores, headline deviation and spectrum distance against ref. */
static void compare_row(const acc_opts *o, const acc_row *ref, acc_row *r)
{
    static const int headline[] = {Z_RELIEF_AVG, Z_HMAX_AVG, Z_WAVELENGTH, Z_SIGMA, Z_TOPPLES,
                                   Z_DEFECTS};
    for (int k = 0; k < NZ; k++)
        r->z[k] = ens_z(ref->mean[k], ref->se[k], r->mean[k], r->se[k]);
    r->zmax = 0;
    for (size_t i = 0; i < sizeof headline / sizeof *headline; i++)
        if (isfinite(r->z[headline[i]]) && fabs(r->z[headline[i]]) > r->zmax)
            r->zmax = fabs(r->z[headline[i]]);
    r->spec_l1 = 0;
    for (int k = 1; k <= o->W / 2; k++)
        r->spec_l1 += fabs(r->spec[k] - ref->spec[k]);
}

static const char *mname(model_kind m) { return m == MODEL_NO ? "no" : "sca"; }

/* The observables whose mean and se the CSV keeps, in column order after the z
 * columns, and their column names (mean; the se column adds "_se"). */
static const int SHOWN[] = {Z_RELIEF_AVG, Z_WAVELENGTH, Z_SIGMA, Z_TOPPLES, Z_HMAX_AVG, Z_DEFECTS};
static const char *const SHOWN_NAME[] = {"relief_avg", "wavelength", "sigma", "topples",
                                         "hmax_avg", "defects"};
#define NSHOWN ((int)(sizeof SHOWN / sizeof SHOWN[0]))

/* Writes x with %.6g, or nothing when it is not finite. */
static void csv_num(FILE *f, double x)
{
    if (isfinite(x))
        fprintf(f, "%.6g", x);
}

/* Writes the rows as CSV (atomically).  Returns 0, or -1 with a message. */
static int write_acc_csv(const acc_opts *o, const acc_row *rows, int n, char *err, size_t en)
{
    if (fs_mkdir_parents(o->csv, err, en) != 0)
        return -1;
    afile a;
    if (afile_open(&a, o->csv, err, en) != 0)
        return -1;
    FILE *f = a.f;
    fprintf(f, "# ripples %s bench --accuracy: every method against the serial reference\n",
            RIPPLES_VERSION);
    fprintf(f, "# build: %s\n# command: %s\n", ripples_build(), o->cmdline);
    if (o->cmp_ref[0])
        fprintf(f, "# compare: every row of %s against the serial (reference) row of %s, from "
                "their means and se (per-time z and spectrum_l1 not available)\n"
                "# reference %s\n# methods   %s\n", o->cmp_m, o->cmp_ref, o->cmp_builds[0],
                o->cmp_builds[1]);
    fprintf(f, "# ensembles: %d seeds per method (reference seeds %d+i, others %d+i), %dx%d, "
            "paper defaults; z = (mean - mean_ref) / sqrt(se^2 + se_ref^2); max_abs_z over "
            "relief_avg, hmax_avg, wavelength, sigma, topples (SCA); spectrum_l1 = L1 distance "
            "of the mean normalised final spectra; rates = iterations/s of sim_advance per member "
            "(2 threads for coloured and sync), median/min/max over members\n",
            o->seeds, ACC_SEED_REF, ACC_SEED_OTHER, o->W, o->H);
    fprintf(f, "model,method,settings,scheme,threads,bands,phase_len,tau,tanh,seeds,W,H,iters,"
            "status,median_it_s,min_it_s,max_it_s,max_abs_z,spectrum_l1,mass_drift_per_site");
    for (int k = 0; k < ENS_NTIME; k++)
        fprintf(f, ",z_relief_t%d", k + 1);
    for (int k = 0; k < ENS_NTIME; k++)
        fprintf(f, ",z_hmax_t%d", k + 1);
    fprintf(f, ",z_relief_avg,z_hmax_avg,z_wavelength,z_sigma,z_topples,z_defects,"
            "relief_avg,relief_avg_se,wavelength,wavelength_se,sigma,sigma_se,topples,topples_se,"
            "hmax_avg,hmax_avg_se,defects,defects_se\n");
    for (int i = 0; i < n; i++) {
        const acc_row *r = &rows[i];
        const ripples_params *p = &r->p;
        fprintf(f, "%s,%s,%s,%s,%d,%d,%llu,%g,%s,%d,%d,%d,%llu,%s,", mname(r->model), r->m->name,
                r->m->set, sim_scheme_name(p->scheme), p->scheme == SCHEME_SERIAL ? 1 : p->threads,
                p->scheme == SCHEME_COLOURED ? p->bands : 0,
                (unsigned long long)(p->scheme == SCHEME_COLOURED ? p->phase_len : 0), p->tau,
                p->tanh_mode == TANH_FAST ? "fast" : "exact", o->seeds, p->W, p->H,
                (unsigned long long)p->iters, r->failed ? "failed" : "ok");
        if (r->failed) {
            fprintf(f, ",,,,,");  /* with the loop: the NZ + 18 fields after status */
            for (int k = 0; k < NZ + 2 * NSHOWN; k++)
                fputc(',', f);
            fputc('\n', f);
            continue;
        }
        csv_num(f, r->rate_med);
        fputc(',', f);
        csv_num(f, r->rate_min);
        fputc(',', f);
        csv_num(f, r->rate_max);
        fputc(',', f);
        csv_num(f, r->zmax);
        fputc(',', f);
        csv_num(f, r->spec_l1);
        fputc(',', f);
        csv_num(f, r->mass_drift);
        for (int k = 0; k < NZ; k++) {
            fputc(',', f);
            csv_num(f, r->z[k]);
        }
        for (int k = 0; k < NSHOWN; k++) {
            fputc(',', f);
            csv_num(f, r->mean[SHOWN[k]]);
            fputc(',', f);
            csv_num(f, r->se[SHOWN[k]]);
        }
        fputc('\n', f);
    }
    return afile_commit(&a, err, en);
}

/* The chart: throughput (log x) against max |z| (log y, so that the 1..4
 * band of the good methods is not squashed by a z of 100; floored at 0.3;
 * error bar 1, dropped where it would reach 0), one series per model, each
 * point labelled.  Returns the plot, or NULL when out of memory. */
static plot *acc_chart(const acc_opts *o, const acc_row *rows, int n)
{
    char title[160];
    snprintf(title, sizeof title, "speed vs accuracy, %dx%d, %d+%d seeds, against serial", o->W,
             o->H, o->seeds, o->seeds);
    plot *pl = plot_new(1100, 720, title, "iterations per second (log)",
                        "max |z| over observables (standard errors, log)");
    if (!pl)
        return NULL;
    plot_log_x(pl, 1);
    plot_log_y(pl, 1);
    int rc = 0;
    double *x = calloc((size_t)n + 1, sizeof *x), *y = calloc((size_t)n + 1, sizeof *y);
    double *xe = calloc((size_t)n + 1, sizeof *xe), *ye = calloc((size_t)n + 1, sizeof *ye);
    if (!x || !y || !xe || !ye)
        rc = -1;
    for (int mi = 0; rc == 0 && mi < o->nmodels; mi++) {
        int k = 0;
        for (int i = 0; i < n; i++) {
            const acc_row *r = &rows[i];
            if (r->model != o->models[mi] || r->failed || r->m == &METHODS[0])
                continue;
            x[k] = r->rate_med;
            y[k] = r->zmax > 0.3 ? r->zmax : 0.3;
            xe[k] = 0.5 * (r->rate_max - r->rate_min);
            ye[k] = y[k] > 1.5 ? 1.0 : 0.0;
            if (plot_text(pl, x[k], y[k], r->m->name) != 0)
                rc = -1;
            k++;
        }
        if (rc == 0 && plot_series(pl, o->models[mi] == MODEL_NO ? "NO" : "SCA", x, y, xe, ye, k,
                                   PLOT_POINTS) != 0)
            rc = -1;
    }
    if (rc == 0 && plot_hline(pl, 4.0) != 0)
        rc = -1;
    free(x);
    free(y);
    free(xe);
    free(ye);
    if (rc != 0) {
        plot_free(pl);
        return NULL;
    }
    return pl;
}

/* Writes acc_chart as o->png.  Returns 0, or -1 with a message. */
static int write_acc_png(const acc_opts *o, const acc_row *rows, int n, char *err, size_t en)
{
    if (fs_mkdir_parents(o->png, err, en) != 0)
        return -1;
    plot *pl = acc_chart(o, rows, n);
    if (!pl) {
        snprintf(err, en, "out of memory for the chart");
        return -1;
    }
    const int rc = plot_write_png(pl, o->png, err, en);
    plot_free(pl);
    return rc;
}

/* Splits line at commas in place, keeping empty fields and dropping the
 * newline; returns the number of fields (at most max). */
static int split_csv(char *line, char **fld, int max)
{
    line[strcspn(line, "\r\n")] = '\0';
    int k = 0;
    for (char *c = line; k < max;) {
        fld[k++] = c;
        char *comma = strchr(c, ',');
        if (!comma)
            break;
        *comma = '\0';
        c = comma + 1;
    }
    return k;
}

/* A number of a CSV field; NAN when empty (csv_num writes nothing for it). */
static double fld_num(const char *s) { return s[0] ? atof(s) : NAN; }

/* Reads the rows of a CSV written by write_acc_csv back into rows: model,
 * method, settings (into r->p), status, rates, max_abs_z, mass drift and the
 * means and se of the SHOWN columns the header names (NAN where a column is
 * missing, as in CSVs from before hmax_avg and defects were kept); o's size
 * and seeds and models; the "# build:" line into build.  rows holds
 * 2 * NMETHODS.  Returns the number of rows, or -1 with a message. */
static int read_acc_csv(const char *path, acc_opts *o, acc_row *rows, char *build, size_t bn,
                        char *err, size_t en)
{
    FILE *f = fopen(path, "r");
    if (!f) {
        snprintf(err, en, "cannot read %.300s: %s", path, strerror(errno));
        return -1;
    }
    char line[4096];
    char *fld[64];
    int n = 0, col[NSHOWN];
    for (int j = 0; j < NSHOWN; j++)
        col[j] = -1;
    snprintf(build, bn, "build: unknown");
    while (n < 2 * NMETHODS && fgets(line, sizeof line, f)) {
        if (strncmp(line, "# build: ", 9) == 0) {
            line[strcspn(line, "\r\n")] = '\0';
            snprintf(build, bn, "%.590s", line + 2);
            continue;
        }
        if (strncmp(line, "model,", 6) == 0) {
            const int k = split_csv(line, fld, 64);
            for (int j = 0; j < NSHOWN; j++)
                for (int i = 0; i < k; i++)
                    if (strcmp(fld[i], SHOWN_NAME[j]) == 0 && i + 1 < k)
                        col[j] = i;
            continue;
        }
        if (strncmp(line, "no,", 3) != 0 && strncmp(line, "sca,", 4) != 0)
            continue;
        const int k = split_csv(line, fld, 64);
        if (k < 20)
            continue;
        acc_row *r = &rows[n];
        memset(r, 0, sizeof *r);
        r->model = strcmp(fld[0], "no") == 0 ? MODEL_NO : MODEL_SCA;
        for (int j = 0; j < NMETHODS; j++)
            if (strcmp(METHODS[j].name, fld[1]) == 0)
                r->m = &METHODS[j];
        if (!r->m)
            continue;
        ripples_params *p = &r->p;
        params_defaults(p);
        p->model = r->model;
        p->scheme = strcmp(fld[3], "coloured") == 0 ? SCHEME_COLOURED
                    : strcmp(fld[3], "sync") == 0   ? SCHEME_SYNC
                                                    : SCHEME_SERIAL;
        p->threads = atoi(fld[4]);
        p->bands = atoi(fld[5]);
        p->phase_len = strtoull(fld[6], NULL, 10);
        p->tau = atof(fld[7]);
        p->tanh_mode = strcmp(fld[8], "fast") == 0 ? TANH_FAST : TANH_EXACT;
        o->seeds = atoi(fld[9]);
        o->W = p->W = atoi(fld[10]);
        o->H = p->H = atoi(fld[11]);
        p->iters = strtoull(fld[12], NULL, 10);
        r->failed = strcmp(fld[13], "ok") != 0;
        r->rate_med = atof(fld[14]);
        r->rate_min = atof(fld[15]);
        r->rate_max = atof(fld[16]);
        r->zmax = atof(fld[17]);
        r->spec_l1 = fld_num(fld[18]);
        r->mass_drift = fld_num(fld[19]);
        for (int j = 0; j < NZ; j++)
            r->mean[j] = r->se[j] = r->z[j] = NAN;
        for (int j = 0; j < NSHOWN; j++)
            if (col[j] >= 0 && col[j] + 1 < k) {
                r->mean[SHOWN[j]] = fld_num(fld[col[j]]);
                r->se[SHOWN[j]] = fld_num(fld[col[j] + 1]);
            }
        n++;
    }
    fclose(f);
    if (n == 0) {
        snprintf(err, en, "%s holds no rows of ripples bench --accuracy", path);
        return -1;
    }
    o->nmodels = 0;
    for (int i = 0; i < n; i++)
        if (o->nmodels == 0 || o->models[o->nmodels - 1] != rows[i].model)
            o->models[o->nmodels++] = rows[i].model;
    return n;
}

/* Contract in bench.h. */
plot *bench_accuracy_chart(const char *csv, char *err, size_t en)
{
    acc_opts o;
    memset(&o, 0, sizeof o);
    acc_row *rows = calloc((size_t)(2 * NMETHODS), sizeof *rows);
    char build[600];
    if (!rows) {
        snprintf(err, en, "out of memory");
        return NULL;
    }
    const int n = read_acc_csv(csv, &o, rows, build, sizeof build, err, en);
    plot *pl = n > 0 ? acc_chart(&o, rows, n) : NULL;
    if (n > 0 && !pl)
        snprintf(err, en, "out of memory for the chart");
    free(rows);
    return pl;
}

/* Prints the table of deviations of rows[0..n) (z columns, spectrum L1). */
static void print_acc_table(const acc_row *rows, int n)
{
    printf("%-3s %-22s %11s %7s %8s %8s %8s %8s %8s %8s %8s\n", "mdl", "method", "it/s", "max|z|",
           "z_relief", "z_hmax", "z_lambda", "z_sigma", "z_topp", "z_defect", "spec_L1");
    for (int i = 0; i < n; i++) {
        const acc_row *r = &rows[i];
        if (r->failed) {
            printf("%-3s %-22s FAILED: %s\n", mname(r->model), r->m->name, r->why);
            continue;
        }
        printf("%-3s %-22s %11.4g %7.2f %8.2f %8.2f %8.2f %8.2f %8.2f %8.2f %8.4f\n",
               mname(r->model), r->m->name, r->rate_med, r->zmax, r->z[Z_RELIEF_AVG],
               r->z[Z_HMAX_AVG], r->z[Z_WAVELENGTH], r->z[Z_SIGMA], r->z[Z_TOPPLES],
               r->z[Z_DEFECTS], r->spec_l1);
    }
}

/* --compare: every row of o->cmp_m scored against the serial (reference) row
 * of o->cmp_ref of the same model; table, CSV and chart.  The METHOD CSV's own
 * reference row shares the reference seeds (1000 + i): it is listed, but the
 * independent test of the two builds is its "serial other seeds" row.
 * Returns an exit status. */
static int compare_main(acc_opts *o)
{
    acc_row *ref = calloc((size_t)(2 * NMETHODS), sizeof *ref);
    acc_row *rows = calloc((size_t)(2 * NMETHODS), sizeof *rows);
    char err[1400];
    int rc = EXIT_OK;
    if (!ref || !rows) {
        fprintf(stderr, "ripples bench --accuracy: out of memory\n");
        free(ref);
        free(rows);
        return EXIT_FAIL;
    }
    acc_opts ro = *o;
    const int nref = read_acc_csv(o->cmp_ref, &ro, ref, o->cmp_builds[0], sizeof o->cmp_builds[0],
                                  err, sizeof err);
    const int n = nref < 0 ? -1
                           : read_acc_csv(o->cmp_m, o, rows, o->cmp_builds[1],
                                          sizeof o->cmp_builds[1], err, sizeof err);
    if (n < 0) {
        fprintf(stderr, "ripples bench --accuracy: %s\n", err);
        free(ref);
        free(rows);
        return EXIT_FAIL;
    }
    if (ro.W != o->W || ro.H != o->H || ro.seeds != o->seeds)
        printf("warning: %s is %dx%d with %d seeds, %s %dx%d with %d: the z scores compare "
               "different ensembles\n", o->cmp_ref, ro.W, ro.H, ro.seeds, o->cmp_m, o->W, o->H,
               o->seeds);
    printf("ripples %s bench --accuracy --compare\nreference %s (%s)\nmethods   %s (%s)\n",
           RIPPLES_VERSION, o->cmp_ref, o->cmp_builds[0], o->cmp_m, o->cmp_builds[1]);
    for (int i = 0; i < n; i++) {
        acc_row *r = &rows[i];
        const acc_row *rr = NULL;
        for (int j = 0; j < nref; j++)
            if (ref[j].model == r->model && ref[j].m == &METHODS[0] && !ref[j].failed)
                rr = &ref[j];
        if (r->failed) {
            snprintf(r->why, sizeof r->why, "failed in %.200s", o->cmp_m);
            rc = EXIT_FAIL;
            continue;
        }
        if (!rr) {
            r->failed = 1;
            snprintf(r->why, sizeof r->why, "%.200s has no %s reference row", o->cmp_ref,
                     mname(r->model));
            rc = EXIT_FAIL;
            continue;
        }
        for (int k = 0; k < NZ; k++)
            r->z[k] = ens_z(rr->mean[k], rr->se[k], r->mean[k], r->se[k]);
        r->zmax = 0;
        static const int headline[] = {Z_RELIEF_AVG, Z_HMAX_AVG, Z_WAVELENGTH, Z_SIGMA,
                                       Z_TOPPLES, Z_DEFECTS};
        for (size_t k = 0; k < sizeof headline / sizeof *headline; k++)
            if (isfinite(r->z[headline[k]]) && fabs(r->z[headline[k]]) > r->zmax)
                r->zmax = fabs(r->z[headline[k]]);
        r->spec_l1 = NAN;  /* a CSV keeps no spectra */
    }
    printf("=== %s against the serial reference of %s (z in combined standard errors; "
           "the reference row shares its seeds) ===\n", o->cmp_m, o->cmp_ref);
    print_acc_table(rows, n);
    if (write_acc_csv(o, rows, n, err, sizeof err) != 0) {
        fprintf(stderr, "ripples bench --accuracy: %s\n", err);
        rc = EXIT_FAIL;
    } else {
        printf("csv       %s\n", o->csv);
    }
    if (write_acc_png(o, rows, n, err, sizeof err) != 0) {
        fprintf(stderr, "ripples bench --accuracy: %s\n", err);
        rc = EXIT_FAIL;
    } else {
        printf("chart     %s\n", o->png);
    }
    free(ref);
    free(rows);
    return rc;
}

int bench_accuracy_main(int argc, char **argv)
{
    acc_opts o;
    const int prc = parse_acc_options(&o, argc, argv);
    if (prc == CLI_HELP)
        return EXIT_OK;
    if (prc != 0)
        return prc;

    /* ---- phase 1: plan and banner ---- */
    acc_row *rows = calloc((size_t)(2 * NMETHODS), sizeof *rows);
    if (!rows) {
        fprintf(stderr, "ripples bench --accuracy: out of memory\n");
        return EXIT_FAIL;
    }
    int n = 0;
    char err[1400];
    if (o.cmp_ref[0]) {
        free(rows);
        return compare_main(&o);
    }
    if (o.replot[0]) {
        char build[600];
        n = read_acc_csv(o.replot, &o, rows, build, sizeof build, err, sizeof err);
        const int rc = n < 0 || write_acc_png(&o, rows, n, err, sizeof err) != 0;
        if (rc)
            fprintf(stderr, "ripples bench --accuracy: %s\n", err);
        else
            printf("chart     %s (from %s)\n", o.png, o.replot);
        free(rows);
        return rc ? EXIT_FAIL : EXIT_OK;
    }
    for (int mi = 0; mi < o.nmodels; mi++)
        for (int j = 0; j < NMETHODS; j++) {
            if (METHODS[j].sca_only && o.models[mi] != MODEL_SCA)
                continue;
            acc_row *r = &rows[n++];
            r->model = o.models[mi];
            r->m = &METHODS[j];
            const int mrc = method_params(&o, r->model, r->m, &r->p, err, sizeof err);
            if (mrc != 0 && r->model == MODEL_SCA && r->p.tau < params_tau_floor(&r->p)) {
                /* float heights: a tau the build cannot honour (config.h) is left out */
                printf("skipped   %-3s %-22s tau = %g is below this build's floor %.3g\n",
                       mname(r->model), r->m->name, r->p.tau, params_tau_floor(&r->p));
                memset(r, 0, sizeof *r);
                n--;
                continue;
            }
            if (mrc != 0) {
                fprintf(stderr, "ripples bench --accuracy: %s %s: %s\n", mname(r->model),
                        r->m->name, err);
                free(rows);
                return EXIT_USAGE;
            }
        }
    printf("ripples %s bench --accuracy  (%s)\n", RIPPLES_VERSION, ripples_build());
    printf("ensembles %d seeds per method, %dx%d, %d methods; reference: serial, seeds %d+i; "
           "others seeds %d+i\n", o.seeds, o.W, o.H, n, ACC_SEED_REF, ACC_SEED_OTHER);

    /* ---- phase 2: the ensembles ---- */
    const double t0 = wall_seconds();
    int rc = EXIT_OK;
    const acc_row *ref = NULL;
    for (int i = 0; i < n; i++) {
        acc_row *r = &rows[i];
        if (r->m == &METHODS[0])
            ref = r;
        printf("running   %-3s %-22s %llu iterations x %d ... ", mname(r->model), r->m->name,
               (unsigned long long)r->p.iters, o.seeds);
        fflush(stdout);
        const double c0 = wall_seconds();
        if (run_row(&o, r, r->m == &METHODS[0] ? ACC_SEED_REF : ACC_SEED_OTHER) != 0) {
            r->failed = 1;
            printf("FAILED: %s\n", r->why);
            rc = EXIT_FAIL;
            if (r->m == &METHODS[0]) {  /* nothing to compare against */
                for (int j = i + 1; j < n; j++) {
                    rows[j].failed = 1;
                    snprintf(rows[j].why, sizeof rows[j].why, "the reference ensemble failed");
                }
                break;
            }
            continue;
        }
        compare_row(&o, ref, r);
        printf("%.3g it/s, max|z| %.2f, %.1f s\n", r->rate_med, r->zmax, wall_seconds() - c0);
        fflush(stdout);
    }

    /* ---- phase 3: results ---- */
    printf("=== deviation from the serial reference (z in combined standard errors) ===\n");
    print_acc_table(rows, n);
    if (write_acc_csv(&o, rows, n, err, sizeof err) != 0) {
        fprintf(stderr, "ripples bench --accuracy: %s\n", err);
        rc = EXIT_FAIL;
    } else {
        printf("csv       %s\n", o.csv);
    }
    if (write_acc_png(&o, rows, n, err, sizeof err) != 0) {
        fprintf(stderr, "ripples bench --accuracy: %s\n", err);
        rc = EXIT_FAIL;
    } else {
        printf("chart     %s\n", o.png);
    }
    printf("elapsed   %.1f s\n", wall_seconds() - t0);
    for (int i = 0; i < n; i++)
        free(rows[i].spec);
    free(rows);
    return rc;
}
