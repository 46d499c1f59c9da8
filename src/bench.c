/* bench.c - `ripples bench`: throughput of sim_advance, in the style of XSBench
 * and STREAM.
 *
 * Method (docs/performance.md says it in prose):
 *   - a *group* is one model on one lattice size; it runs three *cases*: the
 *     serial scheme (1 thread), the coloured scheme on 1 thread and on 2;
 *   - every case of a group starts from a fresh sim with the same seed and the
 *     paper's default parameters, and makes the same sequence of sim_advance
 *     calls: one untimed warm-up advance to t = warm, then R timed advances to
 *     warm + N, warm + 2N, ..., warm + R N, all with t_end = warm + R N (each
 *     timed repeat continues the same sim);
 *   - only sim_advance sits between the two wall_seconds() calls of a repeat;
 *     sim_init (the SCA initial relaxation included) is outside;
 *   - the rate of a repeat is the iterations it actually did (the coloured
 *     scheme runs whole phases, so a repeat may overshoot its target by less
 *     than a phase) over its wall time; the table gives the median, min and max
 *     over the R repeats, and topples per iteration over the timed region;
 *   - verification: the coloured 1- and 2-thread cases of a group made the same
 *     calls from the same seed, so their final lattice_checksum must be equal.
 * All state lives in the bench_opts / bench_case values owned by bench_main:
 * no mutable globals.
 */
#include "bench.h"
#include "model.h"

#include <errno.h>
#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>
#include <unistd.h>

#ifdef _OPENMP
#include <omp.h>
#endif

#include "config.h"
#include "fsutil.h"
#include "lattice.h"
#include "params.h"
#include "run.h"
#include "scheme.h"
#include "timer.h"
#include "version.h"

#define BENCH_MAX_SIZES 16
#define BENCH_CASES 3          /* per group: serial 1 thread, coloured 1, coloured 2 */
#define BENCH_MAX_REPEATS 1000
#define BENCH_MAX_SETS 16

/* Iterations per timed repeat at --iters-scale 1, before rounding to whole
 * coloured phases: about 0.3-0.5 s on one thread of the 2-core AMD EPYC
 * development machine (NO ~2e7 it/s, SCA ~1.4e6 it/s at 150 x 150). */
#define BENCH_BASE_ITERS_NO 8000000.0
#define BENCH_BASE_ITERS_SCA 600000.0

/* Defaults of the full and the --quick mode. */
#define BENCH_FULL_REPEATS 9
#define BENCH_QUICK_REPEATS 3

typedef struct {
    int repeats;
    int nsizes;
    int W[BENCH_MAX_SIZES], H[BENCH_MAX_SIZES];
    int nmodels;
    model_kind models[2];
    double iters_scale;        /* multiplies the base iterations per repeat */
    double warmup;             /* warm-up length in repeats (N iterations each) */
    uint64_t seed;
    int quick;
    int nsets;                 /* --set KEY=VALUE pairs, applied to every case */
    const char *sets[BENCH_MAX_SETS];
    char csv[RIPPLES_PATH_MAX];
    char cmdline[1024];        /* "ripples bench ARGS", for the record */
} bench_opts;

typedef struct {
    /* what to run */
    model_kind model;
    int W, H;
    scheme_kind scheme;
    int threads;               /* requested (1 or 2) */
    uint64_t n_repeat;         /* target iterations per timed repeat */
    uint64_t warm;             /* warm-up iterations (the first advance's target) */
    uint64_t t_end;            /* warm + repeats * n_repeat */
    /* what happened */
    int threads_used;          /* after run_resolve (1 without OpenMP) */
    double med, min, max;      /* iterations per second over the repeats */
    double timed_s;            /* wall seconds of all timed repeats */
    double topples_per_it;     /* over the timed region */
    uint64_t checksum;         /* lattice_checksum at t_end */
    /* derived in the same run (NAN where not applicable) */
    double vs_col1, vs_serial, cost_vs_150;
    int verified;              /* coloured rows: 1 valid, 0 INVALID; -1 n/a */
} bench_case;

/* Prints the usage of `ripples bench` to f. */
static void usage_bench(FILE *f)
{
    fprintf(f,
            "usage: ripples bench [OPTIONS]\n"
            "\n"
            "Measures iterations (site updates) per second of sim_advance for the NO and SCA\n"
            "models at the paper's default parameters, for the serial scheme and the coloured\n"
            "scheme on 1 and 2 threads, and checks that the coloured 1- and 2-thread runs end\n"
            "on the same lattice checksum.  Prints a table and writes it as CSV.\n"
            "\n"
            "options:\n"
            "  --quick            150x150 and 512x512 only, %d repeats (under a minute)\n"
            "  --repeats N        timed repeats per case, 1..%d (default %d; --quick %d)\n"
            "  --sizes LIST       lattice sizes, comma-separated N (N x N) or WxH\n"
            "                     (default 150,512,2048; --quick 150,512)\n"
            "  --models LIST      no, sca or no,sca (default no,sca)\n"
            "  --iters-scale X    multiply the iterations per repeat by X > 0 (default 1;\n"
            "                     rounded up to at least two whole coloured phases)\n"
            "  --warmup X         untimed warm-up of X repeats' iterations, X >= 0 (default 1)\n"
            "  --seed S           random seed of every run (default 1)\n"
            "  --set KEY=VALUE    change a model or scheme key in every case, e.g. tanh=fast,\n"
            "                     phase_len=5000 (repeatable, at most %d; not the keys the\n"
            "                     bench sets itself: model W H scheme threads seed iters\n"
            "                     init)\n"
            "  --csv FILE         where to write the CSV (default bench/results.csv)\n"
            "  --accuracy         speed against accuracy instead (ripples bench --accuracy --help)\n"
            "  -h, --help         this text\n"
            "\n"
            "exit status: 0 all verifications valid, 1 a run failed or a verification is\n"
            "INVALID, 2 bad options.\n",
            BENCH_QUICK_REPEATS, BENCH_MAX_REPEATS, BENCH_FULL_REPEATS, BENCH_QUICK_REPEATS,
            BENCH_MAX_SETS);
}

/* The parameters every case starts from: the paper's defaults (params_defaults)
 * with the --set pairs applied in order.  The pairs were checked when the
 * options were read. */
static void bench_params(const bench_opts *o, ripples_params *p)
{
    char err[512];
    params_defaults(p);
    for (int k = 0; k < o->nsets; k++)
        (void)config_set_pair(p, o->sets[k], err, sizeof err);
}

/* Checks one --set pair: a known key with a valid value, and not one of the
 * keys each case sets itself.  Returns 0, or -1 with a message in err. */
static int check_set(const char *pair, char *err, size_t n)
{
    static const char *const reserved[] = {"model", "W", "H", "scheme", "threads", "seed",
                                           "iters", "init"};
    const char *eq = strchr(pair, '=');
    char key[64]; /* the key as config_set_pair reads it */
    config_trim_copy(key, sizeof key, pair, eq ? (size_t)(eq - pair) : strlen(pair));
    for (size_t k = 0; k < sizeof reserved / sizeof *reserved; k++)
        if (strcmp(key, reserved[k]) == 0) {
            snprintf(err, n, "--set %s: the bench sets '%s' for each case itself (use --models, "
                     "--sizes, --seed or --iters-scale; every case starts from the seed's "
                     "noise)", pair, reserved[k]);
            return -1;
        }
    ripples_params p;
    params_defaults(&p);
    char why[512];
    if (config_set_pair(&p, pair, why, sizeof why) != 0) {
        snprintf(err, n, "--set: %s", why);
        return -1;
    }
    return 0;
}

/* Parses a whole decimal integer in [lo, hi] into *v.  Returns 0 or -1. */
static int parse_int(const char *s, long lo, long hi, long *v)
{
    char *end;
    errno = 0;
    long x = strtol(s, &end, 10);
    if (errno || end == s || *end || x < lo || x > hi)
        return -1;
    *v = x;
    return 0;
}

/* Parses a finite number in [lo, hi] into *v.  Returns 0 or -1. */
static int parse_double(const char *s, double lo, double hi, double *v)
{
    char *end;
    errno = 0;
    double x = strtod(s, &end);
    if (errno || end == s || *end || !isfinite(x) || x < lo || x > hi)
        return -1;
    *v = x;
    return 0;
}

/* Parses "N" (N x N) or "WxH" into *W, *H, each in [3, 65535], and checks that
 * the coloured scheme's automatic geometry fits.  Returns 0, or -1 with a
 * message in err. */
static int parse_size(const char *tok, int *W, int *H, char *err, size_t n)
{
    char buf[64];
    if (strlen(tok) >= sizeof buf) {
        snprintf(err, n, "--sizes: '%s' is not a size", tok);
        return -1;
    }
    strcpy(buf, tok);
    char *x = strpbrk(buf, "xX");
    long w, h;
    if (x)
        *x = '\0';
    if (parse_int(buf, 3, 65535, &w) != 0 || parse_int(x ? x + 1 : buf, 3, 65535, &h) != 0) {
        snprintf(err, n, "--sizes: '%s' is not a size (N or WxH, each 3..65535)", tok);
        return -1;
    }
    ripples_params p;
    params_defaults(&p);
    p.W = (int)w;
    p.H = (int)h;
    char why[512];
    if (params_validate(&p, why, sizeof why) != 0) {
        snprintf(err, n, "--sizes: %s does not suit the coloured scheme: %s", tok, why);
        return -1;
    }
    *W = (int)w;
    *H = (int)h;
    return 0;
}

/* Parses the comma-separated --sizes list into o.  Returns 0 or -1 + message. */
static int parse_sizes(bench_opts *o, const char *list, char *err, size_t n)
{
    char buf[1024];
    if (strlen(list) >= sizeof buf || !list[0]) {
        snprintf(err, n, "--sizes: '%s' is not a list of sizes", list);
        return -1;
    }
    strcpy(buf, list);
    o->nsizes = 0;
    for (char *save = NULL, *tok = strtok_r(buf, ",", &save); tok; tok = strtok_r(NULL, ",", &save)) {
        if (o->nsizes == BENCH_MAX_SIZES) {
            snprintf(err, n, "--sizes: at most %d sizes", BENCH_MAX_SIZES);
            return -1;
        }
        if (parse_size(tok, &o->W[o->nsizes], &o->H[o->nsizes], err, n) != 0)
            return -1;
        o->nsizes++;
    }
    if (o->nsizes == 0) {
        snprintf(err, n, "--sizes: '%s' names no size", list);
        return -1;
    }
    return 0;
}

/* Parses the comma-separated --models list (no, sca; each at most once) into o.
 * Returns 0 or -1 + message. */
static int parse_models(bench_opts *o, const char *list, char *err, size_t n)
{
    char buf[256];
    if (strlen(list) >= sizeof buf || !list[0]) {
        snprintf(err, n, "--models: '%s' is not a list of models", list);
        return -1;
    }
    strcpy(buf, list);
    o->nmodels = 0;
    for (char *save = NULL, *tok = strtok_r(buf, ",", &save); tok; tok = strtok_r(NULL, ",", &save)) {
        model_kind m;
        if (strcmp(tok, "no") == 0)
            m = MODEL_NO;
        else if (strcmp(tok, "sca") == 0)
            m = MODEL_SCA;
        else {
            snprintf(err, n, "--models: unknown model '%s' (no, sca)", tok);
            return -1;
        }
        for (int i = 0; i < o->nmodels; i++)
            if (o->models[i] == m) {
                snprintf(err, n, "--models: '%s' given twice", tok);
                return -1;
            }
        o->models[o->nmodels++] = m;
    }
    if (o->nmodels == 0) {
        snprintf(err, n, "--models: '%s' names no model", list);
        return -1;
    }
    return 0;
}

static uint64_t phase_iters(const bench_opts *o, int W, int H);

/* Fills *o from the command line: the full-mode defaults, then --quick's, then
 * the explicit options (which win over --quick whatever their order).  Returns
 * 0 to run, 1 if --help was printed, or 2 (EXIT_USAGE) after printing an error. */
static int parse_options(bench_opts *o, int argc, char **argv)
{
    char err[1024];
    memset(o, 0, sizeof *o);
    o->repeats = BENCH_FULL_REPEATS;
    o->iters_scale = 1.0;
    o->warmup = 1.0;
    o->seed = 1;
    o->nmodels = 2;
    o->models[0] = MODEL_NO;
    o->models[1] = MODEL_SCA;
    snprintf(o->csv, sizeof o->csv, "bench/results.csv");
    size_t len = (size_t)snprintf(o->cmdline, sizeof o->cmdline, "ripples bench");
    for (int i = 0; i < argc && len < sizeof o->cmdline; i++)
        len += (size_t)snprintf(o->cmdline + len, sizeof o->cmdline - len, " %s", argv[i]);

    /* pass 1: flags, and that every option is known and has its value */
    for (int i = 0; i < argc; i++) {
        const char *a = argv[i];
        if (strcmp(a, "-h") == 0 || strcmp(a, "--help") == 0) {
            usage_bench(stdout);
            return 1;
        } else if (strcmp(a, "--quick") == 0) {
            o->quick = 1;
        } else if (strcmp(a, "--repeats") == 0 || strcmp(a, "--sizes") == 0 ||
                   strcmp(a, "--models") == 0 || strcmp(a, "--iters-scale") == 0 ||
                   strcmp(a, "--warmup") == 0 || strcmp(a, "--seed") == 0 ||
                   strcmp(a, "--csv") == 0 || strcmp(a, "--set") == 0) {
            if (i + 1 >= argc) {
                fprintf(stderr, "ripples bench: %s needs a value (ripples bench --help)\n", a);
                return EXIT_USAGE;
            }
            i++;
        } else {
            fprintf(stderr, "ripples bench: unknown option '%s' (ripples bench --help lists them)\n", a);
            return EXIT_USAGE;
        }
    }
    static const int full_sizes[] = {150, 512, 2048}, quick_sizes[] = {150, 512};
    const int *sz = o->quick ? quick_sizes : full_sizes;
    o->nsizes = o->quick ? 2 : 3;
    for (int k = 0; k < o->nsizes; k++)
        o->W[k] = o->H[k] = sz[k];
    if (o->quick)
        o->repeats = BENCH_QUICK_REPEATS;

    /* pass 2: the options with values, in order (a later one wins) */
    for (int i = 0; i < argc; i++) {
        const char *a = argv[i];
        if (strcmp(a, "--quick") == 0)
            continue;
        const char *v = argv[++i];
        int bad = 0;
        long l;
        if (strcmp(a, "--repeats") == 0) {
            bad = parse_int(v, 1, BENCH_MAX_REPEATS, &l);
            if (!bad)
                o->repeats = (int)l;
            else
                snprintf(err, sizeof err, "--repeats '%s': expected an integer 1..%d", v,
                         BENCH_MAX_REPEATS);
        } else if (strcmp(a, "--sizes") == 0) {
            bad = parse_sizes(o, v, err, sizeof err);
        } else if (strcmp(a, "--models") == 0) {
            bad = parse_models(o, v, err, sizeof err);
        } else if (strcmp(a, "--iters-scale") == 0) {
            bad = parse_double(v, 1e-9, 1e6, &o->iters_scale);
            if (bad || o->iters_scale <= 0) {
                bad = -1;
                snprintf(err, sizeof err, "--iters-scale '%s': expected a number > 0 (at most 1e6)", v);
            }
        } else if (strcmp(a, "--warmup") == 0) {
            bad = parse_double(v, 0, 1000, &o->warmup);
            if (bad)
                snprintf(err, sizeof err, "--warmup '%s': expected a number of repeats, 0..1000", v);
        } else if (strcmp(a, "--seed") == 0) {
            char *end;
            errno = 0;
            unsigned long long s = strtoull(v, &end, 10);
            bad = (errno || end == v || *end || v[0] == '-') ? -1 : 0;
            if (!bad)
                o->seed = (uint64_t)s;
            else
                snprintf(err, sizeof err, "--seed '%s': expected an integer 0..2^64-1", v);
        } else if (strcmp(a, "--set") == 0) {
            if (o->nsets >= BENCH_MAX_SETS) {
                bad = -1;
                snprintf(err, sizeof err, "--set: at most %d pairs", BENCH_MAX_SETS);
            } else if ((bad = check_set(v, err, sizeof err)) == 0) {
                o->sets[o->nsets++] = v;
            }
        } else if (strcmp(a, "--csv") == 0) {
            if (!v[0] || strlen(v) >= sizeof o->csv - 16) {
                bad = -1;
                snprintf(err, sizeof err, "--csv: empty or too long a path");
            } else {
                strcpy(o->csv, v);
            }
        }
        if (bad) {
            fprintf(stderr, "ripples bench: %s\n", err);
            return EXIT_USAGE;
        }
    }
    /* the pairs together, at every size (e.g. bands=N must suit each H), and a
     * repeat (at least two whole phases) no longer than 100 base repeats */
    for (int k = 0; k < o->nsizes; k++) {
        const double two = 2.0 * (double)phase_iters(o, o->W[k], o->H[k]);
        if (two > 100.0 * BENCH_BASE_ITERS_NO * o->iters_scale) {
            fprintf(stderr, "ripples bench: size %dx%d with the --set keys: two coloured phases "
                    "are %.3g iterations, more than 100 repeats' worth (%.3g); use a smaller "
                    "phase_len or a larger --iters-scale\n", o->W[k], o->H[k], two,
                    100.0 * BENCH_BASE_ITERS_NO * o->iters_scale);
            return EXIT_USAGE;
        }
        ripples_params p;
        bench_params(o, &p);
        p.W = o->W[k];
        p.H = o->H[k];
        int nb, m;
        uint64_t pl;
        int bad = params_validate(&p, err, sizeof err) != 0;
        if (!bad && coloured_geometry(&p, &nb, &m, &pl) != 0) {
            snprintf(err, sizeof err, "the coloured geometry (bands = %d) does not fit H = %d",
                     p.bands, p.H);
            bad = 1;
        }
        if (bad) {
            fprintf(stderr, "ripples bench: size %dx%d with the --set keys: %s\n", p.W, p.H, err);
            return EXIT_USAGE;
        }
    }
    return 0;
}

/* Iterations of one full coloured phase of a W x H lattice at the default
 * geometry (bands * phase_len / 2, up to the rounding of uneven bands), or 1
 * if the geometry does not fit. */
static uint64_t phase_iters(const bench_opts *o, int W, int H)
{
    ripples_params p;
    bench_params(o, &p);
    p.W = W;
    p.H = H;
    int nb, m;
    uint64_t pl;
    if (coloured_geometry(&p, &nb, &m, &pl) != 0)
        return 1;
    return (uint64_t)(nb / 2) * pl;
}

/* Target iterations per timed repeat of a group: the model's base count times
 * the scale, rounded up to a whole number of coloured phases, and at least two
 * phases, so that every repeat of the coloured scheme does at least one whole
 * phase and all repeats do about the same work. */
static uint64_t repeat_iters(const bench_opts *o, model_kind m, int W, int H)
{
    const double base = (m == MODEL_NO ? BENCH_BASE_ITERS_NO : BENCH_BASE_ITERS_SCA) * o->iters_scale;
    const uint64_t ph = phase_iters(o, W, H);
    uint64_t k = (uint64_t)ceil(base / (double)ph);
    if (k < 2)
        k = 2;
    return k * ph;
}

/* Orders doubles ascending, for qsort. */
static int cmp_double(const void *a, const void *b)
{
    const double x = *(const double *)a, y = *(const double *)b;
    return (x > y) - (x < y);
}

/* Contract in bench.h. */
void bench_median(double *v, int n, double *med, double *min, double *max)
{
    qsort(v, (size_t)n, sizeof *v, cmp_double);
    if (min)
        *min = v[0];
    if (max)
        *max = v[n - 1];
    if (med)
        *med = n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}

/* Runs case *c: a fresh sim from the seed at the paper's defaults (with the
 * --set pairs), the untimed
 * warm-up advance to c->warm, then o->repeats timed advances to
 * c->warm + k * c->n_repeat (k = 1..repeats), all with t_end = c->t_end; only
 * sim_advance is timed.  Fills the results of *c.  rates is scratch for
 * o->repeats doubles.  Returns 0, or -1 with the reason in err. */
static int run_case(const bench_opts *o, bench_case *c, double *rates, char *err, size_t n)
{
    ripples_params p;
    bench_params(o, &p);
    p.model = c->model;
    p.W = c->W;
    p.H = c->H;
    p.scheme = c->scheme;
    p.threads = c->threads;
    p.seed = o->seed;
    p.iters = c->t_end;
    if (params_validate(&p, err, n) != 0)
        return -1;
    run_resolve(&p);
    c->threads_used = c->scheme == SCHEME_COLOURED ? p.threads : 1;

    sim s;
    if (sim_init(&s, &p, NULL) != 0) {
        snprintf(err, n, "%s", s.err);
        return -1;
    }
    if (sim_advance(&s, c->warm, c->t_end) != 0) {
        snprintf(err, n, "warm-up: %s", s.err);
        sim_free(&s);
        return -1;
    }
    const uint64_t t_timed0 = s.t, topples0 = s.topples;
    c->timed_s = 0.0;
    for (int r = 0; r < o->repeats; r++) {
        const uint64_t t_before = s.t;
        const uint64_t target = c->warm + (uint64_t)(r + 1) * c->n_repeat;
        const double w0 = wall_seconds();
        const int rc = sim_advance(&s, target, c->t_end);
        const double w1 = wall_seconds();
        if (rc != 0) {
            snprintf(err, n, "repeat %d: %s", r + 1, s.err);
            sim_free(&s);
            return -1;
        }
        const uint64_t did = s.t - t_before;
        if (did == 0 || !(w1 > w0)) {
            snprintf(err, n, "repeat %d did %llu iterations in %.3g s: cannot time it "
                     "(raise --iters-scale)", r + 1, (unsigned long long)did, w1 - w0);
            sim_free(&s);
            return -1;
        }
        rates[r] = (double)did / (w1 - w0);
        c->timed_s += w1 - w0;
    }
    c->topples_per_it = s.t > t_timed0 ? (double)(s.topples - topples0) / (double)(s.t - t_timed0) : 0.0;
    c->checksum = lattice_checksum(&s.L);
    sim_free(&s);
    bench_median(rates, o->repeats, &c->med, &c->min, &c->max);
    return 0;
}

/* Writes the CPU's model name from /proc/cpuinfo into buf ("unknown" if none). */
static void machine_name(char *buf, size_t n)
{
    snprintf(buf, n, "unknown");
    FILE *f = fopen("/proc/cpuinfo", "r");
    if (!f)
        return;
    char line[512];
    while (fgets(line, sizeof line, f)) {
        if (strncmp(line, "model name", 10) != 0)
            continue;
        const char *v = strchr(line, ':');
        if (!v)
            continue;
        v++;
        while (*v == ' ' || *v == '\t')
            v++;
        snprintf(buf, n, "%s", v);
        size_t l = strlen(buf);
        while (l > 0 && (buf[l - 1] == '\n' || buf[l - 1] == ' '))
            buf[--l] = '\0';
        break;
    }
    fclose(f);
}

/* The run's context, printed in the banner and recorded in the CSV header. */
typedef struct {
    char machine[256];
    long nproc;
    int omp_max;
    char date[64];
} bench_env;

/* Fills *e: CPU model name, online CPUs, OpenMP's default thread count, and the
 * current UTC date and time. */
static void bench_env_read(bench_env *e)
{
    machine_name(e->machine, sizeof e->machine);
    e->nproc = sysconf(_SC_NPROCESSORS_ONLN);
#ifdef _OPENMP
    e->omp_max = omp_get_max_threads();
#else
    e->omp_max = 1;
#endif
    time_t now = time(NULL);
    struct tm tm;
    if (gmtime_r(&now, &tm))
        strftime(e->date, sizeof e->date, "%Y-%m-%dT%H:%M:%SZ", &tm);
    else
        snprintf(e->date, sizeof e->date, "unknown");
}

/* Writes the resolved options as one "key=value ..." line (no newline). */
static void print_options(FILE *f, const bench_opts *o)
{
    fprintf(f, "repeats=%d sizes=", o->repeats);
    for (int k = 0; k < o->nsizes; k++)
        fprintf(f, "%s%dx%d", k ? "," : "", o->W[k], o->H[k]);
    fprintf(f, " models=");
    for (int k = 0; k < o->nmodels; k++)
        fprintf(f, "%s%s", k ? "," : "", o->models[k] == MODEL_NO ? "no" : "sca");
    fprintf(f, " iters_scale=%g warmup=%g seed=%llu quick=%d", o->iters_scale, o->warmup,
            (unsigned long long)o->seed, o->quick);
    for (int k = 0; k < o->nsets; k++)
        fprintf(f, " set:%s", o->sets[k]);
}

/* Writes the model parameters every case uses (the paper's defaults, with
 * the --set pairs) as one line (no newline). */
static void print_params(FILE *f, const bench_opts *o)
{
    ripples_params p;
    bench_params(o, &p);
    fprintf(f, "delta=%g eps=%g D=%g theta_r=%g flux=%s q0=%g tau=%g h0=%g noise=%g tanh=%s "
            "order=%s; coloured: bands %d, phase_len %llu (0: auto), shift=%d", p.delta, p.eps, p.D,
            p.theta_r, model_flux_name(p.flux), p.q0, p.tau, p.h0, p.noise,
            p.tanh_mode == TANH_FAST ? "fast" : "exact",
            p.cascade_order == CASCADE_LIFO ? "lifo" : "fifo", p.bands,
            (unsigned long long)p.phase_len, p.shift);
    if (o->nsets > 0)
        fprintf(f, " (changed by --set)");
}

static const char *model_name(model_kind m) { return m == MODEL_NO ? "no" : "sca"; }
static const char *scheme_name(scheme_kind s) { return s == SCHEME_SERIAL ? "serial" : "coloured"; }

/* Phase 1: prints the banner with the resolved configuration and, per group,
 * the iteration counts and the coloured geometry. */
static void print_banner(const bench_opts *o, const bench_env *e, const bench_case *cases, int ncases)
{
    printf("ripples %s bench  (%s)\n", RIPPLES_VERSION, ripples_build());
    printf("--- resolved configuration ---\n");
    printf("machine   %s; %ld online CPUs; OpenMP default %d threads\n", e->machine, e->nproc,
           e->omp_max);
    printf("date      %s\n", e->date);
    printf("command   %s\n", o->cmdline);
    printf("options   ");
    print_options(stdout, o);
    printf("\nparams    ");
    print_params(stdout, o);
    printf("\ncsv       %s\n", o->csv);
    printf("method    per case: fresh sim, 1 untimed warm-up advance, then %d timed "
           "continuation advances of N iterations; only sim_advance is timed\n", o->repeats);
    for (int i = 0; i < ncases; i += BENCH_CASES) {
        const bench_case *c = &cases[i];
        ripples_params p;
        bench_params(o, &p);
        p.W = c->W;
        p.H = c->H;
        int nb, m;
        uint64_t pl;
        coloured_geometry(&p, &nb, &m, &pl);
        printf("group     %-3s %5dx%-5d N = %.4g iterations/repeat (%.3g MCS), warm-up %.4g, "
               "coloured: %d bands, %llu it/band/phase\n", model_name(c->model), c->W, c->H,
               (double)c->n_repeat, (double)c->n_repeat / ((double)c->W * c->H), (double)c->warm,
               nb, (unsigned long long)pl);
    }
#ifndef _OPENMP
    printf("note      built without OpenMP: the 2-thread cases run on 1 thread\n");
#endif
    if (e->nproc > 0 && e->nproc < 2)
        printf("note      only %ld online CPU: the 2-thread cases are oversubscribed\n", e->nproc);
    printf("------------------------------\n");
    fflush(stdout);
}

/* Finds the case (model, W x H, scheme, threads) among cases; NULL if absent. */
static const bench_case *find_case(const bench_case *cases, int ncases, model_kind m, int W, int H,
                                   scheme_kind s, int threads)
{
    for (int i = 0; i < ncases; i++)
        if (cases[i].model == m && cases[i].W == W && cases[i].H == H && cases[i].scheme == s &&
            cases[i].threads == threads)
            return &cases[i];
    return NULL;
}

/* Fills the ratios of every case: speedup over coloured 1 thread (coloured
 * 2-thread rows), over serial (coloured rows), cost per iteration relative to
 * the same case at 150 x 150 (where that ran), and the verification flags of
 * the coloured rows. */
static void derive(bench_case *cases, int ncases)
{
    for (int i = 0; i < ncases; i++) {
        bench_case *c = &cases[i];
        c->vs_col1 = c->vs_serial = c->cost_vs_150 = NAN;
        c->verified = -1;
        const bench_case *ser = find_case(cases, ncases, c->model, c->W, c->H, SCHEME_SERIAL, 1);
        const bench_case *c1 = find_case(cases, ncases, c->model, c->W, c->H, SCHEME_COLOURED, 1);
        const bench_case *c2 = find_case(cases, ncases, c->model, c->W, c->H, SCHEME_COLOURED, 2);
        const bench_case *small = find_case(cases, ncases, c->model, 150, 150, c->scheme, c->threads);
        if (c->scheme == SCHEME_COLOURED) {
            if (ser)
                c->vs_serial = c->med / ser->med;
            if (c->threads == 2 && c1)
                c->vs_col1 = c->med / c1->med;
            if (c1 && c2)
                c->verified = c1->checksum == c2->checksum;
        }
        if (small)
            c->cost_vs_150 = small->med / c->med;
    }
}

/* Prints x with the given format, or a dash padded to `width` if x is NAN. */
static void print_opt(const char *fmt, int width, double x)
{
    if (isnan(x))
        printf("%*s", width, "-");
    else
        printf(fmt, x);
}

/* Phase 3: prints the results table: one row per case. */
static void print_table(const bench_case *cases, int ncases, int repeats)
{
    printf("=== results (Mit/s = 1e6 iterations per second; median, min, max of %d repeats) ===\n",
           repeats);
    printf("%-5s %-11s %-8s %3s %10s %9s %9s %9s %11s %7s %9s %9s\n", "model", "size", "scheme",
           "thr", "it/repeat", "median", "min", "max", "topples/it", "x col1", "x serial",
           "cost/150");
    for (int i = 0; i < ncases; i++) {
        const bench_case *c = &cases[i];
        char size[32];
        snprintf(size, sizeof size, "%dx%d", c->W, c->H);
        printf("%-5s %-11s %-8s %3d %10.3e %9.3f %9.3f %9.3f ", model_name(c->model), size,
               scheme_name(c->scheme), c->threads_used, (double)c->n_repeat, c->med / 1e6,
               c->min / 1e6, c->max / 1e6);
        if (c->model == MODEL_SCA)
            printf("%11.3f ", c->topples_per_it);
        else
            printf("%11s ", "-");
        print_opt("%7.2f", 7, c->vs_col1);
        printf(" ");
        print_opt("%9.2f", 9, c->vs_serial);
        printf(" ");
        print_opt("%9.2f", 9, c->cost_vs_150);
        printf("\n");
    }
}

/* Prints the performance targets next to what this run measured
 * (information only: they do not change the exit status). */
static void print_targets(const bench_case *cases, int ncases, const bench_opts *o)
{
    printf("=== targets (the performance issue's goals; information only) ===\n");
    if (o->nsets > 0) {
        printf("(measured with");
        for (int k = 0; k < o->nsets; k++)
            printf(" --set %s", o->sets[k]);
        printf(", not the defaults)\n");
    }
    static const struct { model_kind m; double rate; } abs_goal[] = {{MODEL_NO, 1e8}, {MODEL_SCA, 5e6}};
    for (size_t k = 0; k < sizeof abs_goal / sizeof abs_goal[0]; k++) {
        const bench_case *c = find_case(cases, ncases, abs_goal[k].m, 150, 150, SCHEME_COLOURED, 2);
        printf("%-3s 150x150 coloured 2 threads >= %.0e it/s: ", model_name(abs_goal[k].m),
               abs_goal[k].rate);
        if (c)
            printf("%.3g it/s, %s\n", c->med, c->med >= abs_goal[k].rate ? "met" : "NOT met");
        else
            printf("not measured\n");
    }
    for (int mi = 0; mi < o->nmodels; mi++)
        for (int k = 0; k < o->nsizes; k++) {
            const bench_case *c = find_case(cases, ncases, o->models[mi], o->W[k], o->H[k],
                                            SCHEME_COLOURED, 2);
            if (c && !isnan(c->vs_serial))
                printf("%-3s %dx%d coloured 2 threads >= 1.8x serial: %.2fx, %s\n",
                       model_name(c->model), c->W, c->H, c->vs_serial,
                       c->vs_serial >= 1.8 ? "met" : "NOT met");
        }
    for (int mi = 0; mi < o->nmodels; mi++) {
        const bench_case *c = find_case(cases, ncases, o->models[mi], 2048, 2048, SCHEME_COLOURED, 2);
        printf("%-3s cost per iteration 2048^2 <= 1.5x 150^2 (coloured 2 threads): ",
               model_name(o->models[mi]));
        if (c && !isnan(c->cost_vs_150))
            printf("%.2fx, %s\n", c->cost_vs_150, c->cost_vs_150 <= 1.5 ? "met" : "NOT met");
        else
            printf("not measured\n");
    }
}

/* Phase 4: prints one verification line per group (coloured 1 vs 2 threads).
 * Returns the number of INVALID groups. */
static int print_verification(const bench_case *cases, int ncases)
{
    int invalid = 0;
    printf("=== verification (coloured 1 thread vs 2 threads, same seed and advances) ===\n");
    for (int i = 0; i < ncases; i++) {
        const bench_case *c2 = &cases[i];
        if (c2->scheme != SCHEME_COLOURED || c2->threads != 2 || c2->verified < 0)
            continue;
        const bench_case *c1 = find_case(cases, ncases, c2->model, c2->W, c2->H, SCHEME_COLOURED, 1);
        if (c2->verified)
            printf("Verification: checksum %016llx (valid)    %s %dx%d, t = %llu\n",
                   (unsigned long long)c2->checksum, model_name(c2->model), c2->W, c2->H,
                   (unsigned long long)c2->t_end);
        else {
            printf("Verification: checksum %016llx (INVALID)  %s %dx%d, t = %llu: 1 thread gave "
                   "%016llx\n", (unsigned long long)c2->checksum, model_name(c2->model), c2->W,
                   c2->H, (unsigned long long)c2->t_end, (unsigned long long)c1->checksum);
            invalid++;
        }
    }
    return invalid;
}

/* Writes the CSV field x with %.6g, or nothing if x is NAN. */
static void csv_opt(FILE *f, double x)
{
    if (!isnan(x))
        fprintf(f, "%.6g", x);
}

/* Writes the results as CSV to o->csv, atomically (afile): a '#' comment block
 * recording machine, build, date, command and options, then a header line and
 * one row per case.  Returns 0, or -1 with a message in err. */
static int write_csv(const bench_opts *o, const bench_env *e, const bench_case *cases, int ncases,
                     char *err, size_t n)
{
    if (fs_mkdir_parents(o->csv, err, n) != 0)
        return -1;
    afile a;
    if (afile_open(&a, o->csv, err, n) != 0)
        return -1;
    FILE *f = a.f;
    fprintf(f, "# ripples %s bench: iterations per second of sim_advance\n", RIPPLES_VERSION);
    fprintf(f, "# machine: %s; nproc %ld; OpenMP default threads %d\n", e->machine, e->nproc,
            e->omp_max);
    fprintf(f, "# build: %s\n", ripples_build());
    fprintf(f, "# date: %s\n", e->date);
    fprintf(f, "# command: %s\n", o->cmdline);
    fprintf(f, "# options: ");
    print_options(f, o);
    fprintf(f, "\n# params: ");
    print_params(f, o);
    fprintf(f, "\n# method: per case a fresh sim (seed %llu), one untimed warm-up advance to "
            "warmup_iters, then %d timed continuation advances of iters_per_repeat each "
            "(t_end = warmup_iters + repeats*iters_per_repeat); only sim_advance timed\n",
            (unsigned long long)o->seed, o->repeats);
    fprintf(f, "# columns: rates in iterations/s over the repeats; topples_per_iter over the timed "
            "region (SCA); speedup_vs_coloured1 and speedup_vs_serial = median ratios in this "
            "run; cost_vs_150 = cost per iteration relative to the same case at 150x150; "
            "verification = coloured 1 vs 2 threads final checksum\n");
    fprintf(f, "model,W,H,scheme,threads,iters_per_repeat,warmup_iters,repeats,median_it_s,"
            "min_it_s,max_it_s,topples_per_iter,speedup_vs_coloured1,speedup_vs_serial,"
            "cost_vs_150,checksum,verification\n");
    for (int i = 0; i < ncases; i++) {
        const bench_case *c = &cases[i];
        fprintf(f, "%s,%d,%d,%s,%d,%llu,%llu,%d,%.6g,%.6g,%.6g,", model_name(c->model), c->W,
                c->H, scheme_name(c->scheme), c->threads_used, (unsigned long long)c->n_repeat,
                (unsigned long long)c->warm, o->repeats, c->med, c->min, c->max);
        if (c->model == MODEL_SCA)
            fprintf(f, "%.6g", c->topples_per_it);
        fputc(',', f);
        csv_opt(f, c->vs_col1);
        fputc(',', f);
        csv_opt(f, c->vs_serial);
        fputc(',', f);
        csv_opt(f, c->cost_vs_150);
        fprintf(f, ",%016llx,%s\n", (unsigned long long)c->checksum,
                c->verified < 0 ? "" : (c->verified ? "valid" : "INVALID"));
    }
    return afile_commit(&a, err, n);
}

/* Lays out the cases: for each model, for each size, serial 1 thread, coloured
 * 1 and 2 threads, with the group's iteration counts.  cases holds
 * nmodels * nsizes * BENCH_CASES entries.  Returns the number of cases. */
static int plan_cases(const bench_opts *o, bench_case *cases)
{
    static const struct { scheme_kind s; int threads; } kinds[BENCH_CASES] = {
        {SCHEME_SERIAL, 1}, {SCHEME_COLOURED, 1}, {SCHEME_COLOURED, 2}};
    int n = 0;
    for (int mi = 0; mi < o->nmodels; mi++)
        for (int k = 0; k < o->nsizes; k++) {
            const uint64_t N = repeat_iters(o, o->models[mi], o->W[k], o->H[k]);
            const uint64_t warm = (uint64_t)llround(o->warmup * (double)N);
            for (int j = 0; j < BENCH_CASES; j++) {
                bench_case *c = &cases[n++];
                memset(c, 0, sizeof *c);
                c->model = o->models[mi];
                c->W = o->W[k];
                c->H = o->H[k];
                c->scheme = kinds[j].s;
                c->threads = kinds[j].threads;
                c->n_repeat = N;
                c->warm = warm;
                c->t_end = warm + (uint64_t)o->repeats * N;
            }
        }
    return n;
}

int bench_main(int argc, char **argv)
{
    for (int i = 0; i < argc; i++)
        if (strcmp(argv[i], "--accuracy") == 0)
            return bench_accuracy_main(argc, argv);
    bench_opts o;
    const int prc = parse_options(&o, argc, argv);
    if (prc == 1)
        return EXIT_OK;
    if (prc != 0)
        return prc;

    bench_case *cases = calloc((size_t)(o.nmodels * o.nsizes * BENCH_CASES), sizeof *cases);
    double *rates = calloc((size_t)o.repeats, sizeof *rates);
    if (!cases || !rates) {
        fprintf(stderr, "ripples bench: out of memory\n");
        free(cases);
        free(rates);
        return EXIT_FAIL;
    }
    const int ncases = plan_cases(&o, cases);
    bench_env env;
    bench_env_read(&env);

    /* ---- phase 1: banner ---- */
    print_banner(&o, &env, cases, ncases);

    /* ---- phase 2: the timed kernel, case by case ---- */
    const double t0 = wall_seconds();
    char err[1024];
    int rc = EXIT_OK;
    for (int i = 0; i < ncases; i++) {
        bench_case *c = &cases[i];
        printf("running   %-3s %5dx%-5d %-8s %d thread%s ... ", model_name(c->model), c->W, c->H,
               scheme_name(c->scheme), c->threads, c->threads == 1 ? " " : "s");
        fflush(stdout);
        const double c0 = wall_seconds();
        if (run_case(&o, c, rates, err, sizeof err) != 0) {
            printf("FAILED\n");
            fprintf(stderr, "ripples bench: %s %dx%d %s %d threads: %s\n", model_name(c->model),
                    c->W, c->H, scheme_name(c->scheme), c->threads, err);
            rc = EXIT_FAIL;
            break;
        }
        printf("%.3f Mit/s median, %.2f s timed, %.2f s total\n", c->med / 1e6, c->timed_s,
               wall_seconds() - c0);
        fflush(stdout);
    }
    if (rc != EXIT_OK) {
        free(cases);
        free(rates);
        return rc;
    }
    const double elapsed = wall_seconds() - t0;

    /* ---- phase 3: results ---- */
    derive(cases, ncases);
    print_table(cases, ncases, o.repeats);
    print_targets(cases, ncases, &o);

    /* ---- phase 4: verification ---- */
    const int invalid = print_verification(cases, ncases);

    /* ---- phase 5: what frames cost against the SCA update rate ---- */
    const bench_case *sca = find_case(cases, ncases, MODEL_SCA, 150, 150, SCHEME_COLOURED, 2);
    if (!sca)
        printf("=== frames: not measured (needs the SCA 150x150 case) ===\n");
    else if (bench_frames(20, sca->med, err, sizeof err) != 0) {
        fprintf(stderr, "ripples bench: frames: %s\n", err);
        rc = EXIT_FAIL;
    }

    if (write_csv(&o, &env, cases, ncases, err, sizeof err) != 0) {
        fprintf(stderr, "ripples bench: %s\n", err);
        rc = EXIT_FAIL;
    } else {
        printf("csv       %s\n", o.csv);
    }
    printf("elapsed   %.1f s\n", elapsed);

    /* ---- phase 5: exit code ---- */
    if (invalid > 0) {
        fprintf(stderr, "ripples bench: %d verification%s INVALID\n", invalid, invalid == 1 ? "" : "s");
        rc = EXIT_FAIL;
    }
    free(cases);
    free(rates);
    return rc;
}
