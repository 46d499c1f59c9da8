/* bench.c - `ripples bench`: throughput of sim_advance, in the style of XSBench
 * and STREAM.
 *
 * Method (docs/performance.md says it in prose):
 *   - a *group* is one model on one lattice size; it runs its *cases*: the
 *     naive reference (src/engine/reference.c, 1 thread), the serial scheme (1
 *     thread), the coloured scheme on 1 thread and on 2, and (unless
 *     --no-busy) the coloured scheme on 2 threads again while a load process
 *     spins on one core (the busy row);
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
 *     calls from the same seed, so their final lattice_checksum must be equal;
 *     with tanh = exact the naive reference and the serial scheme must end
 *     on the same lattice too (tests/test_reference.c).
 * All state lives in the bench_opts / bench_case values owned by bench_main:
 * no mutable globals.
 */
#include "bench.h"
#include "bench_common.h"
#include "model.h"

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

#include "cliopt.h"
#include "config.h"
#include "fsutil.h"
#include "lattice.h"
#include "omp_policy.h"
#include "params.h"
#include "reference.h"
#include "run.h"
#include "scheme.h"
#include "timer.h"
#include "version.h"

#define BENCH_MAX_SIZES 16
#define BENCH_MAX_CASES 5      /* per group: naive, serial, coloured 1, coloured 2, busy */
#define BENCH_MAX_REPEATS 1000
#define BENCH_MAX_SETS 16

/* Iterations per timed repeat at --iters-scale 1, before rounding to whole
 * coloured phases: a fraction of a second to a few seconds per repeat on
 * one thread, long against the timer and the phase length, short enough for
 * a full run in minutes. */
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
    int busy;                  /* 1: the busy row in every group (--no-busy: 0) */
    int per_group;             /* cases per group: 5, or 4 without the busy row */
    int nsets;                 /* --set KEY=VALUE pairs, applied to every case */
    const char *sets[BENCH_MAX_SETS];
    char csv[RIPPLES_PATH_MAX];
    char cmdline[1024];        /* "ripples bench ARGS", for the record */
} bench_opts;

typedef struct {
    /* what to run */
    model_kind model;
    int W, H;
    scheme_kind scheme;        /* SCHEME_SERIAL for the naive reference */
    int naive;                 /* 1: the naive reference (reference.h), not the engine */
    int busy;                  /* 1: timed while a load process spins on one core */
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
    double vs_col1, vs_serial, vs_naive, cost_vs_150;
    int verified;              /* coloured 2-thread rows: 1 valid, 0 INVALID; -1 n/a */
    int naive_verified;        /* serial rows: naive == serial, 1 valid, 0 INVALID, -1 n/a */
} bench_case;

/* The options of `ripples bench` (bench_accuracy.c has --accuracy's). */
static const cli_opt BENCH_OPTS[] = {
    {"quick", 0, CLI_FLAG, NULL, 0, 0, 0,
     "150x150 and 512x512 only, " CLI_NUM(BENCH_QUICK_REPEATS) " repeats (a minute or two)"},
    {"repeats", 0, CLI_INT, "N", 1, BENCH_MAX_REPEATS, 0,
     "timed repeats per case, 1.." CLI_NUM(BENCH_MAX_REPEATS) " (default "
     CLI_NUM(BENCH_FULL_REPEATS) "; --quick " CLI_NUM(BENCH_QUICK_REPEATS) ")"},
    {"sizes", 0, CLI_STR, "LIST", 0, 0, 0,
     "lattice sizes, comma-separated N (N x N) or WxH\n"
     "(default 150,512,2048; --quick 150,512)"},
    {"models", 0, CLI_STR, "LIST", 0, 0, 0, "no, sca or no,sca (default no,sca)"},
    {"iters-scale", 0, CLI_DOUBLE, "X", 0, 1e6, 1,
     "multiply the iterations per repeat by X > 0 (default 1;\n"
     "rounded up to at least two whole coloured phases)"},
    {"warmup", 0, CLI_DOUBLE, "X", 0, 1000, 0,
     "untimed warm-up of X repeats' iterations, X >= 0\n"
     "(default 1)"},
    {"seed", 0, CLI_U64, "S", 0, 1.8446744073709552e19, 0,
     "random seed of every run (default 1)"},
    {"no-busy", 0, CLI_FLAG, NULL, 0, 0, 0, "leave out the busy rows (no load process)"},
    {"set", 0, CLI_STR, "KEY=VALUE", 0, 0, 0,
     "change a model or scheme key in every case, e.g. tanh=fast,\n"
     "phase_len=5000 (repeatable, at most " CLI_NUM(BENCH_MAX_SETS) "; not the keys the\n"
     "bench sets itself: model W H scheme threads seed iters\n"
     "init)"},
    {"csv", 0, CLI_STR, "FILE", 0, 0, 0, "where to write the CSV (default bench/results.csv)"},
    {"accuracy", 0, CLI_FLAG, NULL, 0, 0, 0,
     "speed against accuracy instead\n"
     "(ripples bench --accuracy --help)"},
    {"help", 'h', CLI_FLAG, NULL, 0, 0, 0, "this text"},
    {NULL, 0, 0, NULL, 0, 0, 0, NULL},
};

/* Prints the usage of `ripples bench` to f. */
static void usage_bench(FILE *f)
{
    fprintf(f,
            "usage: ripples bench [OPTIONS]\n"
            "\n"
            "Measures iterations (site updates) per second of sim_advance for the NO and SCA\n"
            "models at the default parameters: the naive reference\n"
            "(src/engine/reference.c), the serial scheme, the coloured scheme on 1 and 2\n"
            "threads, and the coloured scheme on 2 threads with a load process spinning on\n"
            "one core (busy).  Every rate is also given as a ratio to the naive reference\n"
            "of the same model and size.\n"
            "Checks that the coloured 1- and 2-thread runs end on the same lattice checksum,\n"
            "and (tanh = exact) the naive reference and the serial scheme too.  Prints a\n"
            "table and writes it as CSV.\n"
            "\n"
            "options:\n");
    cli_print_options(f, BENCH_OPTS, 21);
    fprintf(f,
            "\n"
            "exit status: 0 all verifications valid, 1 a run failed or a verification is\n"
            "INVALID, 2 bad options.\n");
}

static const cli_spec BENCH_SPEC = {"ripples bench", BENCH_OPTS, 0, NULL, usage_bench};

/* Contract in bench.h. */
const cli_spec *bench_cli_spec(void)
{
    return &BENCH_SPEC;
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
    int w, h;
    if (cli_parse_size(buf, 3, 65535, &w, &h) != 0) {
        snprintf(err, n, "--sizes: '%s' is not a size (N or WxH, each 3..65535)", tok);
        return -1;
    }
    ripples_params p;
    params_defaults(&p);
    p.W = w;
    p.H = h;
    char why[512];
    if (params_validate(&p, why, sizeof why) != 0) {
        snprintf(err, n, "--sizes: %s does not suit the coloured scheme: %s", tok, why);
        return -1;
    }
    *W = w;
    *H = h;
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

static uint64_t phase_iters(const bench_opts *o, model_kind m, int W, int H);

static const char *model_name(model_kind m) { return m == MODEL_NO ? "no" : "sca"; }

/* Applies one option with a value (a, as read) to o.  Returns 0, or -1 with
 * a message in err. */
static int apply_option(bench_opts *o, const cli_item *a, char *err, size_t n)
{
    if (cli_is(a, "repeats"))
        o->repeats = a->i;
    else if (cli_is(a, "sizes"))
        return parse_sizes(o, a->arg, err, n);
    else if (cli_is(a, "models"))
        return parse_models(o, a->arg, err, n);
    else if (cli_is(a, "iters-scale"))
        o->iters_scale = a->d;
    else if (cli_is(a, "warmup"))
        o->warmup = a->d;
    else if (cli_is(a, "seed"))
        o->seed = a->u;
    else if (cli_is(a, "set")) {
        if (o->nsets >= BENCH_MAX_SETS) {
            snprintf(err, n, "--set: at most %d pairs", BENCH_MAX_SETS);
            return -1;
        }
        if (check_set(a->arg, err, n) != 0)
            return -1;
        o->sets[o->nsets++] = a->arg;
    } else if (cli_is(a, "csv")) {
        if (!a->arg[0] || strlen(a->arg) >= sizeof o->csv - 16) {
            snprintf(err, n, "--csv: empty or too long a path");
            return -1;
        }
        strcpy(o->csv, a->arg);
    }
    return 0;
}

/* Fills *o from the command line (args, as read; argv for the record): the
 * full-mode defaults, then --quick's, then the explicit options (which win
 * over --quick whatever their order).  Returns 0 to run, or 2 (EXIT_USAGE)
 * after printing every bad value. */
static int parse_options(bench_opts *o, const cli_args *args, int argc, char **argv)
{
    char err[1024];
    memset(o, 0, sizeof *o);
    o->repeats = BENCH_FULL_REPEATS;
    o->iters_scale = 1.0;
    o->warmup = 1.0;
    o->seed = 1;
    o->busy = 1;
    o->nmodels = 2;
    o->models[0] = MODEL_NO;
    o->models[1] = MODEL_SCA;
    snprintf(o->csv, sizeof o->csv, "bench/results.csv");
    size_t len = (size_t)snprintf(o->cmdline, sizeof o->cmdline, "ripples bench");
    for (int i = 0; i < argc && len < sizeof o->cmdline; i++)
        len += (size_t)snprintf(o->cmdline + len, sizeof o->cmdline - len, " %s", argv[i]);

    /* pass 1: the flags */
    o->quick = cli_last(args, "quick") != NULL;
    o->busy = cli_last(args, "no-busy") == NULL;
    static const int full_sizes[] = {150, 512, 2048}, quick_sizes[] = {150, 512};
    const int *sz = o->quick ? quick_sizes : full_sizes;
    o->nsizes = o->quick ? 2 : 3;
    for (int k = 0; k < o->nsizes; k++)
        o->W[k] = o->H[k] = sz[k];
    if (o->quick)
        o->repeats = BENCH_QUICK_REPEATS;
    o->per_group = o->busy ? BENCH_MAX_CASES : BENCH_MAX_CASES - 1;

    /* pass 2: the options with values, in order (a later one wins), every
     * bad one reported */
    int bad = 0;
    for (int i = 0; i < args->n; i++)
        if (apply_option(o, &args->item[i], err, sizeof err) != 0) {
            fprintf(stderr, "ripples bench: %s\n", err);
            bad = 1;
        }
    if (bad)
        return EXIT_USAGE;
    /* the pairs together, at every size (e.g. bands=N must suit each H), and a
     * repeat (at least two whole phases) no longer than 100 base repeats */
    for (int k = 0; k < o->nsizes; k++)
        for (int j = 0; j < o->nmodels; j++) {
            const double two = 2.0 * (double)phase_iters(o, o->models[j], o->W[k], o->H[k]);
            if (two > 100.0 * BENCH_BASE_ITERS_NO * o->iters_scale) {
                fprintf(stderr, "ripples bench: size %dx%d with the --set keys: two coloured "
                        "phases are %.3g iterations (%s), more than 100 repeats' worth (%.3g); "
                        "use a smaller phase_len or a larger --iters-scale\n", o->W[k], o->H[k],
                        two, model_name(o->models[j]),
                        100.0 * BENCH_BASE_ITERS_NO * o->iters_scale);
                return EXIT_USAGE;
            }
            ripples_params p;
            bench_params(o, &p);
            p.model = o->models[j];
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
                fprintf(stderr, "ripples bench: size %dx%d with the --set keys: %s\n", p.W, p.H,
                        err);
                return EXIT_USAGE;
            }
        }
    return 0;
}

/* Iterations of one full coloured phase of model m on a W x H lattice at
 * the geometry the --set keys give (bands * phase_len / 2, up to the
 * rounding of uneven bands), or 1 if the geometry does not fit. */
static uint64_t phase_iters(const bench_opts *o, model_kind model, int W, int H)
{
    ripples_params p;
    bench_params(o, &p);
    p.model = model;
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
    const uint64_t ph = phase_iters(o, m, W, H);
    uint64_t k = (uint64_t)ceil(base / (double)ph);
    if (k < 2)
        k = 2;
    return k * ph;
}

/* One case's simulation: the engine's sim, or the naive reference. */
typedef struct {
    int naive;
    sim s;
    ref_sim r;
} bench_sim;

/* Starts *b for *p (the naive reference when `naive`).  Returns 0, or -1
 * with the reason in err. */
static int bench_sim_init(bench_sim *b, const ripples_params *p, int naive, char *err, size_t n)
{
    b->naive = naive;
    if (naive)
        return ref_init(&b->r, p, NULL, err, n);
    if (sim_init(&b->s, p, NULL) != 0) {
        snprintf(err, n, "%s", b->s.err);
        return -1;
    }
    return 0;
}

/* Advances *b to at least `target` (sim_advance's contract; the reference
 * stops exactly there).  Returns 0, or -1 with the reason in err. */
static int bench_sim_advance(bench_sim *b, uint64_t target, uint64_t t_end, char *err, size_t n)
{
    if (b->naive) {
        if (ref_advance(&b->r, target - b->r.t) == 0)
            return 0;
        snprintf(err, n, "the naive reference's cascade at iteration %llu exceeded max_topples",
                 (unsigned long long)b->r.t - 1);
        return -1;
    }
    if (sim_advance(&b->s, target, t_end) == 0)
        return 0;
    snprintf(err, n, "%s", b->s.err);
    return -1;
}

static uint64_t bench_sim_t(const bench_sim *b) { return b->naive ? b->r.t : b->s.t; }
static uint64_t bench_sim_topples(const bench_sim *b) { return b->naive ? b->r.topples : b->s.topples; }

/* lattice_checksum of *b's heights (the reference's through a lattice of
 * the build's height type, so that equal heights give equal checksums in
 * the double build); 0 when out of memory. */
static uint64_t bench_sim_checksum(const bench_sim *b)
{
    if (!b->naive)
        return lattice_checksum(&b->s.L);
    lattice L;
    if (lattice_init(&L, b->r.W, b->r.H) != 0)
        return 0;
    lattice_import(&L, b->r.h);
    const uint64_t c = lattice_checksum(&L);
    lattice_free(&L);
    return c;
}

static void bench_sim_free(bench_sim *b)
{
    if (b->naive)
        ref_free(&b->r);
    else
        sim_free(&b->s);
}

/* The CPU the busy rows' load spins on: the last online one. */
static int load_cpu(void)
{
    const long n = sysconf(_SC_NPROCESSORS_ONLN);
    return n > 1 ? (int)(n - 1) : 0;
}

/* Runs case *c: a fresh sim (or naive reference) from the seed at the
 * defaults (with the --set pairs), the untimed warm-up advance to c->warm,
 * then o->repeats timed advances to c->warm + k * c->n_repeat
 * (k = 1..repeats), all with t_end = c->t_end; only the advance is timed.
 * A busy case has its load process spinning from before the warm-up to
 * after the last repeat.  Fills the results of *c.  rates is scratch for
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

    bench_sim b;
    if (bench_sim_init(&b, &p, c->naive, err, n) != 0)
        return -1;
    const long load = c->busy ? bench_load_start(load_cpu()) : 0;
    int rc = 0;
    if (load < 0) {
        snprintf(err, n, "cannot start the busy rows' load process");
        rc = -1;
    }
    if (rc == 0 && bench_sim_advance(&b, c->warm, c->t_end, err, n) != 0)
        rc = -1;
    const uint64_t t_timed0 = bench_sim_t(&b), topples0 = bench_sim_topples(&b);
    c->timed_s = 0.0;
    for (int r = 0; rc == 0 && r < o->repeats; r++) {
        const uint64_t t_before = bench_sim_t(&b);
        const uint64_t target = c->warm + (uint64_t)(r + 1) * c->n_repeat;
        const double w0 = wall_seconds();
        const int arc = bench_sim_advance(&b, target, c->t_end, err, n);
        const double w1 = wall_seconds();
        const uint64_t did = bench_sim_t(&b) - t_before;
        if (arc != 0) {
            rc = -1;
        } else if (did == 0 || !(w1 > w0)) {
            snprintf(err, n, "repeat %d did %llu iterations in %.3g s: cannot time it "
                     "(raise --iters-scale)", r + 1, (unsigned long long)did, w1 - w0);
            rc = -1;
        } else {
            rates[r] = (double)did / (w1 - w0);
            c->timed_s += w1 - w0;
        }
    }
    bench_load_stop(load);
    if (rc == 0) {
        const uint64_t t = bench_sim_t(&b);
        c->topples_per_it = t > t_timed0 ? (double)(bench_sim_topples(&b) - topples0) /
                                               (double)(t - t_timed0) : 0.0;
        c->checksum = bench_sim_checksum(&b);
        bench_median(rates, o->repeats, &c->med, &c->min, &c->max);
    }
    bench_sim_free(&b);
    return rc;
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

/* The case's scheme column: "naive" for the reference, else the scheme. */
static const char *case_scheme(const bench_case *c)
{
    return c->naive ? "naive" : c->scheme == SCHEME_SERIAL ? "serial" : "coloured";
}

static const char *case_load(const bench_case *c) { return c->busy ? "busy" : "idle"; }

/* 1 if the naive reference must end on the serial scheme's lattice: tanh =
 * exact (both libm's) and double heights (the reference stores doubles). */
static int naive_comparable(const bench_opts *o)
{
    ripples_params p;
    bench_params(o, &p);
#ifdef RIPPLES_FLOAT
    (void)p;
    return 0;
#else
    return p.tanh_mode == TANH_EXACT;
#endif
}

/* Phase 1: prints the banner with the resolved configuration and, per group,
 * the iteration counts and the coloured geometry. */
static void print_banner(const bench_opts *o, const bench_env *e, const bench_case *cases, int ncases)
{
    printf("ripples %s bench  (%s)\n", RIPPLES_VERSION, ripples_build());
    printf("--- resolved configuration ---\n");
    printf("machine   %s; %ld online CPUs; OpenMP default %d threads\n", e->machine, e->nproc,
           e->omp_max);
    char wait[256];
    omp_policy_describe(wait, sizeof wait);
    printf("wait      %s\n", wait);
    printf("date      %s\n", e->date);
    printf("command   %s\n", o->cmdline);
    printf("options   ");
    print_options(stdout, o);
    printf("\nparams    ");
    print_params(stdout, o);
    printf("\ncsv       %s\n", o->csv);
    printf("method    per case: fresh sim, 1 untimed warm-up advance, then %d timed "
           "continuation advances of N iterations; only the advance is timed\n", o->repeats);
    printf("naive     src/engine/reference.c: %% wraps, floor, libm tanh whatever the tanh key, an "
           "(x, y) worklist served in the order key's order\n");
    if (o->busy)
        printf("busy      coloured 2 threads again while a child process spins on CPU %d\n",
               load_cpu());
    for (int i = 0; i < ncases; i += o->per_group) {
        const bench_case *c = &cases[i];
        ripples_params p;
        bench_params(o, &p);
        p.W = c->W;
        p.H = c->H;
        p.model = c->model;
        int nb, m;
        uint64_t pl;
        coloured_geometry(&p, &nb, &m, &pl);
        char err[256];
        printf("group     %-3s %5dx%-5d N = %.4g iterations/repeat (%.3g MCS), warm-up %.4g, "
               "coloured: %d bands, %llu it/band/phase, SIMD lanes %d\n", model_name(c->model),
               c->W, c->H, (double)c->n_repeat, (double)c->n_repeat / ((double)c->W * c->H),
               (double)c->warm, nb, (unsigned long long)pl, coloured_lanes(&p, err, sizeof err));
    }
#ifndef _OPENMP
    printf("note      built without OpenMP: the 2-thread cases run on 1 thread\n");
#endif
    if (e->nproc > 0 && e->nproc < 2)
        printf("note      only %ld online CPU: the 2-thread cases are oversubscribed\n", e->nproc);
    printf("------------------------------\n");
    fflush(stdout);
}

/* Finds the engine case (model, W x H, scheme, threads) timed on idle cores
 * among cases, or with `naive` the naive reference of that model and size;
 * NULL if absent. */
static const bench_case *find_case(const bench_case *cases, int ncases, model_kind m, int W, int H,
                                   int naive, scheme_kind s, int threads)
{
    for (int i = 0; i < ncases; i++) {
        const bench_case *c = &cases[i];
        if (c->model != m || c->W != W || c->H != H || c->busy || c->naive != naive)
            continue;
        if (naive || (c->scheme == s && c->threads == threads))
            return c;
    }
    return NULL;
}

/* Fills the ratios of every case: over the naive reference (every row),
 * over coloured 1 thread (coloured 2-thread rows), over serial (coloured
 * rows), cost per iteration relative to the same case at 150 x 150 (where
 * that ran), and the verification flags (coloured 1 vs 2 threads on the
 * coloured 2-thread row, naive vs serial on the serial row). */
static void derive(const bench_opts *o, bench_case *cases, int ncases)
{
    for (int i = 0; i < ncases; i++) {
        bench_case *c = &cases[i];
        c->vs_col1 = c->vs_serial = c->vs_naive = c->cost_vs_150 = NAN;
        c->verified = c->naive_verified = -1;
        const model_kind m = c->model;
        const bench_case *nv = find_case(cases, ncases, m, c->W, c->H, 1, SCHEME_SERIAL, 1);
        const bench_case *ser = find_case(cases, ncases, m, c->W, c->H, 0, SCHEME_SERIAL, 1);
        const bench_case *c1 = find_case(cases, ncases, m, c->W, c->H, 0, SCHEME_COLOURED, 1);
        const bench_case *c2 = find_case(cases, ncases, m, c->W, c->H, 0, SCHEME_COLOURED, 2);
        const bench_case *small = NULL;
        for (int j = 0; j < ncases; j++)
            if (cases[j].model == m && cases[j].W == 150 && cases[j].H == 150 &&
                cases[j].naive == c->naive && cases[j].busy == c->busy &&
                cases[j].scheme == c->scheme && cases[j].threads == c->threads)
                small = &cases[j];
        if (nv)
            c->vs_naive = c->med / nv->med;
        if (c->scheme == SCHEME_COLOURED) {
            if (ser)
                c->vs_serial = c->med / ser->med;
            if (c->threads == 2 && c1)
                c->vs_col1 = c->med / c1->med;
            if (c == c2 && c1)
                c->verified = c1->checksum == c2->checksum;
        }
        if (c == ser && nv && naive_comparable(o))
            c->naive_verified = nv->checksum == ser->checksum;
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
static void print_table(const bench_opts *o, const bench_case *cases, int ncases)
{
    printf("=== results (Mit/s = 1e6 iterations per second; median, min, max of %d repeats) ===\n",
           o->repeats);
    if (o->nsets > 0) {
        printf("(measured with");
        for (int k = 0; k < o->nsets; k++)
            printf(" --set %s", o->sets[k]);
        printf(", not the defaults)\n");
    }
    printf("%-5s %-11s %-8s %3s %-4s %10s %9s %9s %9s %11s %8s %7s %9s %9s\n", "model", "size",
           "scheme", "thr", "load", "it/repeat", "median", "min", "max", "topples/it", "x naive",
           "x col1", "x serial", "cost/150");
    for (int i = 0; i < ncases; i++) {
        const bench_case *c = &cases[i];
        char size[32];
        snprintf(size, sizeof size, "%dx%d", c->W, c->H);
        printf("%-5s %-11s %-8s %3d %-4s %10.3e %9.3f %9.3f %9.3f ", model_name(c->model), size,
               case_scheme(c), c->threads_used, case_load(c), (double)c->n_repeat, c->med / 1e6,
               c->min / 1e6, c->max / 1e6);
        if (c->model == MODEL_SCA)
            printf("%11.3f ", c->topples_per_it);
        else
            printf("%11s ", "-");
        print_opt("%8.2f", 8, c->vs_naive);
        printf(" ");
        print_opt("%7.2f", 7, c->vs_col1);
        printf(" ");
        print_opt("%9.2f", 9, c->vs_serial);
        printf(" ");
        print_opt("%9.2f", 9, c->cost_vs_150);
        printf("\n");
    }
}

/* Phase 4: prints the verification lines: per group coloured 1 vs 2
 * threads, and naive vs serial where they must agree.  Returns the number
 * of INVALID ones. */
static int print_verification(const bench_opts *o, const bench_case *cases, int ncases)
{
    int invalid = 0;
    printf("=== verification (same seed and advances: coloured 1 vs 2 threads; naive vs serial) ===\n");
    for (int i = 0; i < ncases; i++) {
        const bench_case *c = &cases[i];
        const char *what = c->verified >= 0 ? "coloured 1 vs 2 threads"
                           : c->naive_verified >= 0 ? "naive vs serial" : NULL;
        if (!what)
            continue;
        const int ok = c->verified >= 0 ? c->verified : c->naive_verified;
        const bench_case *other = c->verified >= 0
            ? find_case(cases, ncases, c->model, c->W, c->H, 0, SCHEME_COLOURED, 1)
            : find_case(cases, ncases, c->model, c->W, c->H, 1, SCHEME_SERIAL, 1);
        if (ok)
            printf("Verification: checksum %016llx (valid)    %s %dx%d, t = %llu, %s\n",
                   (unsigned long long)c->checksum, model_name(c->model), c->W, c->H,
                   (unsigned long long)c->t_end, what);
        else {
            printf("Verification: checksum %016llx (INVALID)  %s %dx%d, t = %llu, %s: the other "
                   "gave %016llx\n", (unsigned long long)c->checksum, model_name(c->model), c->W,
                   c->H, (unsigned long long)c->t_end, what, (unsigned long long)other->checksum);
            invalid++;
        }
    }
    if (!naive_comparable(o))
        printf("(naive vs serial not compared: %s)\n",
#ifdef RIPPLES_FLOAT
               "float heights"
#else
               "tanh = fast, the reference uses libm's tanh"
#endif
        );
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
            "region (SCA); load = idle, or busy (a process spinning on one core); "
            "speedup_vs_naive, speedup_vs_coloured1 and speedup_vs_serial = median ratios in this "
            "run; cost_vs_150 = cost per iteration relative to the same case at 150x150; "
            "verification = coloured 1 vs 2 threads final checksum (coloured 2-thread rows), "
            "naive vs serial (serial rows, tanh = exact)\n");
    fprintf(f, "model,W,H,scheme,threads,load,iters_per_repeat,warmup_iters,repeats,median_it_s,"
            "min_it_s,max_it_s,topples_per_iter,speedup_vs_naive,speedup_vs_coloured1,"
            "speedup_vs_serial,cost_vs_150,checksum,verification\n");
    for (int i = 0; i < ncases; i++) {
        const bench_case *c = &cases[i];
        fprintf(f, "%s,%d,%d,%s,%d,%s,%llu,%llu,%d,%.6g,%.6g,%.6g,", model_name(c->model), c->W,
                c->H, case_scheme(c), c->threads_used, case_load(c), (unsigned long long)c->n_repeat,
                (unsigned long long)c->warm, o->repeats, c->med, c->min, c->max);
        if (c->model == MODEL_SCA)
            fprintf(f, "%.6g", c->topples_per_it);
        fputc(',', f);
        csv_opt(f, c->vs_naive);
        fputc(',', f);
        csv_opt(f, c->vs_col1);
        fputc(',', f);
        csv_opt(f, c->vs_serial);
        fputc(',', f);
        csv_opt(f, c->cost_vs_150);
        const int v = c->verified >= 0 ? c->verified : c->naive_verified;
        fprintf(f, ",%016llx,%s\n", (unsigned long long)c->checksum,
                v < 0 ? "" : (v ? "valid" : "INVALID"));
    }
    return afile_commit(&a, err, n);
}

/* Lays out the cases: for each model, for each size, the naive reference,
 * serial 1 thread, coloured 1 and 2 threads and (with o->busy) coloured 2
 * threads busy, with the group's iteration counts.  cases holds
 * nmodels * nsizes * o->per_group entries.  Returns the number of cases. */
static int plan_cases(const bench_opts *o, bench_case *cases)
{
    static const struct { int naive; scheme_kind s; int threads, busy; } kinds[BENCH_MAX_CASES] = {
        {1, SCHEME_SERIAL, 1, 0}, {0, SCHEME_SERIAL, 1, 0}, {0, SCHEME_COLOURED, 1, 0},
        {0, SCHEME_COLOURED, 2, 0}, {0, SCHEME_COLOURED, 2, 1}};
    int n = 0;
    for (int mi = 0; mi < o->nmodels; mi++)
        for (int k = 0; k < o->nsizes; k++) {
            const uint64_t N = repeat_iters(o, o->models[mi], o->W[k], o->H[k]);
            const uint64_t warm = (uint64_t)llround(o->warmup * (double)N);
            for (int j = 0; j < o->per_group; j++) {
                bench_case *c = &cases[n++];
                memset(c, 0, sizeof *c);
                c->model = o->models[mi];
                c->W = o->W[k];
                c->H = o->H[k];
                c->naive = kinds[j].naive;
                c->scheme = kinds[j].s;
                c->threads = kinds[j].threads;
                c->busy = kinds[j].busy;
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
    cli_args args;
    int prc = cli_parse(&BENCH_SPEC, argc, argv, &args);
    bench_opts o;
    if (prc == CLI_GO)
        prc = parse_options(&o, &args, argc, argv);
    cli_free(&args); /* o keeps pointers into argv, not into args */
    if (prc == CLI_HELP)
        return EXIT_OK;
    if (prc != 0)
        return prc;

    bench_case *cases = calloc((size_t)(o.nmodels * o.nsizes * o.per_group), sizeof *cases);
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
        printf("running   %-3s %5dx%-5d %-8s %d thread%s %s ... ", model_name(c->model), c->W,
               c->H, case_scheme(c), c->threads, c->threads == 1 ? " " : "s", case_load(c));
        fflush(stdout);
        const double c0 = wall_seconds();
        if (run_case(&o, c, rates, err, sizeof err) != 0) {
            printf("FAILED\n");
            fprintf(stderr, "ripples bench: %s %dx%d %s %d threads %s: %s\n", model_name(c->model),
                    c->W, c->H, case_scheme(c), c->threads, case_load(c), err);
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
    derive(&o, cases, ncases);
    print_table(&o, cases, ncases);

    /* ---- phase 4: verification ---- */
    const int invalid = print_verification(&o, cases, ncases);

    /* ---- phase 5: what frames cost against the SCA update rate ---- */
    const bench_case *sca = find_case(cases, ncases, MODEL_SCA, 150, 150, 0, SCHEME_COLOURED, 2);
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
