/* main.c - the `ripples` command: subcommand dispatch and the `run` options.
 *
 * `ripples run` reads its parameters in three layers, each overriding the one
 * before: the key defaults, --config files (in order), then --set and the short
 * forms (in command-line order), so a --set always beats a file whatever the
 * order of the flags.
 */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "bench.h"
#include "analyze.h"
#include "checkpoint.h"
#include "config.h"
#include "manpage.h"
#include "omp_policy.h"
#include "render_cmd.h"
#include "reproduce.h"
#include "run.h"
#include "run_driver.h"
#include "sweep.h"
#include "version.h"

static void usage_main(FILE *f)
{
    fprintf(f,
            "usage: ripples COMMAND [OPTIONS]\n"
            "\n"
            "Wind-blown sand ripples: the Nishimori-Ouchi (NO) and Saltation-Creep-Avalanche\n"
            "(SCA) models of Caps & Vandewalle, Phys. Rev. E 64, 041302 (2001).\n"
            "\n"
            "commands:\n"
            "  run        run one simulation into a run folder (ripples run --help)\n"
            "  bench      benchmark sim_advance: rates, speedups, verification\n"
            "             (ripples bench --help)\n"
            "  sweep      run a parameter sweep into one folder, resumable\n"
            "             (ripples sweep --help)\n"
            "  reproduce  run and judge every claim of the paper (ripples reproduce --help)\n"
            "  analyze    measure a saved lattice: wavelength, crests, sigma\n"
            "             (ripples analyze --help)\n"
            "  render     re-render a saved lattice as a PNG (ripples render --help)\n"
            "  version    print the version and build\n"
            "  man        print the manual page ripples.1 (roff; make install installs it)\n"
            "  help [CMD] this text, or the help of CMD (ripples help run)\n");
}

static void usage_run(FILE *f)
{
    fprintf(f,
            "usage: ripples run [OPTIONS]\n"
            "\n"
            "Runs one simulation and writes params.ini, series.csv, summary.ini,\n"
            "frames/frame_NNNNNN.png and final.npy into the run folder.  Time t counts\n"
            "iterations (single-site updates); one Monte Carlo sweep (MCS) is W*H\n"
            "iterations.\n"
            "\n"
            "options:\n"
            "  --config FILE      read KEY = VALUE lines ('#' or ';' comments); repeatable\n"
            "  --set KEY=VALUE    set a key, overriding any config file; repeatable\n"
            "  --model no|sca     --set model=...\n"
            "  --size WxH         --set W=... --set H=...\n"
            "  --iters N          --set iters=N (1e7 and 10000000 both work)\n"
            "  --seed S           --set seed=S\n"
            "  --scheme serial|coloured|sync, --threads N, --frames N, --init FILE.npy:\n"
            "                     the same keys\n"
            "  --restart FILE     continue the run saved in checkpoint FILE\n"
            "                     (checkpoint.ckpt, last.ckpt) bit for bit: its keys are\n"
            "                     the base; only iters, threads, max_topples and the\n"
            "                     output keys may be changed\n"
            "  --out DIR          run folder (default runs/MODEL-WxH-sSEED)\n"
            "  --force            replace an existing run folder (only once the new run is\n"
            "                     done)\n"
            "  --quiet            print nothing but errors and warnings (the results are in\n"
            "                     DIR/summary.ini)\n"
            "  -h, --help         this text\n"
            "\n"
            "keys:\n");
    config_print_help(f);
    fprintf(f,
            "\n"
            "exit status: 0 done, 1 runtime error, 2 bad input (every bad value is named),\n"
            "a folder another process writes (DIR.lock), or a lattice larger than the\n"
            "memory; 3 blow-up (last.npy, last.ckpt and last.ini saved); 130 interrupted by\n"
            "Ctrl-C or SIGTERM (partial outputs kept in DIR.part, last.ini says whether a\n"
            "cascade was cut half-way).\n");
}

/* Maps a short form to its key; NULL if `opt` is not one. */
static const char *short_form_key(const char *opt)
{
    static const char *const map[][2] = {
        {"--model", "model"},   {"--iters", "iters"},   {"--seed", "seed"},
        {"--scheme", "scheme"}, {"--threads", "threads"}, {"--frames", "frames"},
        {"--init", "init"},
    };
    for (size_t i = 0; i < sizeof map / sizeof map[0]; i++)
        if (strcmp(opt, map[i][0]) == 0)
            return map[i][1];
    return NULL;
}

/* The errors of one command: each is printed as it is found, and the command
 * exits once all its values were read, so that one try shows every bad value. */
typedef struct {
    const char *cmd; /* "ripples run" */
    int n;           /* errors reported */
} err_list;

/* Prints each line of msg as an error of e's command and counts it. */
static void report(err_list *e, const char *msg)
{
    e->n += config_report(e->cmd, msg);
}

/* Parses "WxH" into the W and H keys, reporting a bad W and a bad H both. */
static void set_size(ripples_params *p, const char *v, err_list *e)
{
    char err[512];
    const char *x = strchr(v, 'x');
    if (!x)
        x = strchr(v, 'X');
    if (!x || x == v || !x[1]) {
        snprintf(err, sizeof err, "--size '%s': expected WxH, e.g. 150x150", v);
        report(e, err);
        return;
    }
    char w[32];
    size_t len = (size_t)(x - v) < sizeof w - 1 ? (size_t)(x - v) : sizeof w - 1;
    memcpy(w, v, len);
    w[len] = '\0';
    if (config_set(p, "W", w, err, sizeof err) != 0)
        report(e, err);
    if (config_set(p, "H", x + 1, err, sizeof err) != 0)
        report(e, err);
}

/* The keys and options of `ripples run` on top of *p (the defaults, or a
 * checkpoint's keys when ck is not NULL), then the run. */
static int cmd_run_keys(int argc, char **argv, ripples_params *pp, run_opts *rop,
                        const ckpt_data *ck, const char *ck_path)
{
    ripples_params p = *pp;
    run_opts ro = *rop;
    char err[4096];
    err_list e = {"ripples run", 0};

    /* pass 1: options without a key, and the config files in order */
    for (int i = 0; i < argc; i++) {
        const char *a = argv[i];
        if (strcmp(a, "-h") == 0 || strcmp(a, "--help") == 0) {
            usage_run(stdout);
            return EXIT_OK;
        } else if (strcmp(a, "--force") == 0) {
            ro.force = 1;
        } else if (strcmp(a, "--quiet") == 0 || strcmp(a, "-q") == 0) {
            ro.quiet = 1;
        } else if (strcmp(a, "--config") == 0 || strcmp(a, "--set") == 0 ||
                   strcmp(a, "--out") == 0 || strcmp(a, "--size") == 0 ||
                   strcmp(a, "--restart") == 0 || short_form_key(a)) {
            if (i + 1 >= argc) {
                fprintf(stderr, "ripples run: %s needs a value (ripples run --help)\n", a);
                return EXIT_USAGE;
            }
            i++;
            if (strcmp(a, "--config") == 0 && config_load_file(&p, argv[i], err, sizeof err) != 0)
                report(&e, err);
            if (strcmp(a, "--out") == 0) {
                if (strlen(argv[i]) >= sizeof ro.out - 16)
                    report(&e, "--out path too long");
                else
                    strcpy(ro.out, argv[i]);
            }
        } else {
            fprintf(stderr, "ripples run: unknown option '%s' (ripples run --help lists them)\n", a);
            return EXIT_USAGE;
        }
    }
    /* pass 2: --set and the short forms, in order */
    for (int i = 0; i < argc; i++) {
        const char *a = argv[i];
        int rc = 0;
        if (strcmp(a, "--set") == 0)
            rc = config_set_pair(&p, argv[++i], err, sizeof err);
        else if (strcmp(a, "--size") == 0)
            set_size(&p, argv[++i], &e);
        else if (short_form_key(a))
            rc = config_set(&p, short_form_key(a), argv[++i], err, sizeof err);
        else if (strcmp(a, "--config") == 0 || strcmp(a, "--out") == 0 ||
                 strcmp(a, "--restart") == 0)
            i++;
        if (rc != 0)
            report(&e, err);
    }
    if (e.n > 0) /* the rules between keys would only repeat what is wrong */
        return EXIT_USAGE;

    if (ck && strcmp(p.init, ck->p.init) != 0) {
        fprintf(stderr, "ripples run: --restart continues the lattice of %s; --init %s would be "
                "ignored: drop one of the two\n", ck_path, p.init);
        return EXIT_USAGE;
    }
    double *init = NULL;
    if (!ck && p.init[0] && run_load_init(&p, &init, err, sizeof err) != 0)
        report(&e, err);
    if (params_validate_all(&p, err, sizeof err) != 0)
        report(&e, err);
    if (e.n > 0) {
        free(init);
        return EXIT_USAGE;
    }
    if (params_warning(&p, err, sizeof err))  /* also with --quiet: it is about the results */
        fprintf(stderr, "ripples run: warning: %s\n", err);
    if (!ro.out[0])
        snprintf(ro.out, sizeof ro.out, "runs/%s-%dx%d-s%llu", p.model == MODEL_NO ? "no" : "sca",
                 p.W, p.H, (unsigned long long)p.seed);
    run_resolve(&p);
    if (ck && ckpt_check(ck, &p, ck_path, 1, err, sizeof err) != 0) {
        fprintf(stderr, "ripples run: %s\n", err);
        free(init);
        return EXIT_USAGE;
    }
    ro.restart = ck ? ck_path : NULL;
    int rc = run_simulation(&p, init, &ro);
    free(init);
    return rc;
}

/* The path given to --restart in argv, or NULL (the last one wins). */
static const char *restart_arg(int argc, char **argv)
{
    const char *path = NULL;
    for (int i = 0; i + 1 < argc; i++)
        if (strcmp(argv[i], "--restart") == 0)
            path = argv[++i];
    return path;
}

/* ripples run: the defaults (or, with --restart, the checkpoint's keys) as
 * the base, then cmd_run_keys; returns the run's exit status. */
static int cmd_run(int argc, char **argv)
{
    ripples_params p;
    run_opts ro;
    char err[2048];
    memset(&ro, 0, sizeof ro);
    params_defaults(&p);
    /* a restart's base is the checkpoint's keys, not the defaults */
    const char *ck_path = restart_arg(argc, argv);
    ckpt_data ck;
    if (ck_path) {
        if (ckpt_read(ck_path, &ck, err, sizeof err) != 0) {
            fprintf(stderr, "ripples run: %s\n", err);
            return EXIT_USAGE;
        }
        p = ck.p;
        p.threads = 0; /* this machine's cores, unless set again: results do not depend on it */
    }
    const int rc = cmd_run_keys(argc, argv, &p, &ro, ck_path ? &ck : NULL, ck_path);
    if (ck_path)
        ckpt_data_free(&ck);
    return rc;
}

/* Runs the command argv[1] with the arguments after it; `ripples help CMD`
 * is `ripples CMD --help`. */
static int dispatch(int argc, char **argv)
{
    if (argc < 2) {
        usage_main(stderr);
        return EXIT_USAGE;
    }
    const char *cmd = argv[1];
    if (strcmp(cmd, "help") == 0 && argc >= 3 && strcmp(argv[2], "help") != 0) {
        char *sub[] = {argv[0], argv[2], "--help", NULL};
        return dispatch(3, sub);
    }
    if (strcmp(cmd, "run") == 0)
        return cmd_run(argc - 2, argv + 2);
    if (strcmp(cmd, "bench") == 0)
        return bench_main(argc - 2, argv + 2);
    if (strcmp(cmd, "render") == 0)
        return render_main(argc - 2, argv + 2);
    if (strcmp(cmd, "sweep") == 0)
        return sweep_main(argc - 2, argv + 2, argv[0]);
    if (strcmp(cmd, "reproduce") == 0)
        return reproduce_main(argc - 2, argv + 2, argv[0]);
    if (strcmp(cmd, "analyze") == 0 || strcmp(cmd, "analyse") == 0)
        return analyze_main(argc - 2, argv + 2);
    if (strcmp(cmd, "version") == 0 || strcmp(cmd, "--version") == 0 || strcmp(cmd, "-V") == 0) {
        printf("ripples %s\n%s\n", RIPPLES_VERSION, ripples_build());
        return EXIT_OK;
    }
    if (strcmp(cmd, "man") == 0) { /* make install's ripples.1 */
        manpage_write(stdout);
        return EXIT_OK;
    }
    if (strcmp(cmd, "help") == 0 || strcmp(cmd, "--help") == 0 || strcmp(cmd, "-h") == 0) {
        usage_main(stdout);
        return EXIT_OK;
    }
    fprintf(stderr, "ripples: unknown command '%s'\n\n", cmd);
    usage_main(stderr);
    return EXIT_USAGE;
}

/* Splits every "--name=value" of argv[1..argc) into "--name" and "value"
 * (getopt_long's two spellings), writing the arguments to out (room for
 * 2 argc + 1 pointers, NULL-terminated); the strings are argv's own, cut at
 * the '='.  Arguments without a leading "--" (values, KEY=VALUE pairs) stay
 * as they are.  Returns the new count. */
static int split_long_options(int argc, char **argv, char **out)
{
    int n = 0;
    for (int i = 0; i < argc; i++) {
        char *eq = i > 0 && strncmp(argv[i], "--", 2) == 0 ? strchr(argv[i], '=') : NULL;
        out[n++] = argv[i];
        if (eq && eq > argv[i] + 2) {
            *eq = '\0';
            out[n++] = eq + 1;
        }
    }
    out[n] = NULL;
    return n;
}

int main(int argc, char **argv)
{
    omp_policy_default(argv); /* before any parallel region: may re-execute */
    char **args = malloc((2 * (size_t)argc + 1) * sizeof *args);
    if (!args) {
        fprintf(stderr, "ripples: out of memory\n");
        return EXIT_FAIL;
    }
    const int rc = dispatch(split_long_options(argc, argv, args), args);
    free(args);
    return rc;
}
