/* run_cmd.c - `ripples run`: its options and the parameters of one run.
 *
 * `ripples run` reads its parameters in three layers, each overriding the one
 * before: the key defaults, --config files (in order), then --set and the short
 * forms (in command-line order), so a --set always beats a file whatever the
 * order of the flags.
 */
#include "run_cmd.h"

#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "cliopt.h"
#include "config.h"
#include "run.h"
#include "run_driver.h"

/* The options of `ripples run`.  The short forms (--model ... --init) are
 * named after their keys and set them through config_set. */
static const cli_opt RUN_OPTS[] = {
    {"config", 0, CLI_STR, "FILE", 0, 0, 0,
     "read KEY = VALUE lines ('#' or ';' comments); repeatable"},
    {"set", 0, CLI_STR, "KEY=VALUE", 0, 0, 0,
     "set a key, overriding any config file; repeatable"},
    {"model", 0, CLI_STR, "no|sca", 0, 0, 0, "--set model=..."},
    {"size", 0, CLI_STR, "WxH", 0, 0, 0, "--set W=... --set H=..."},
    {"iters", 0, CLI_STR, "N", 0, 0, 0, "--set iters=N (1e7 and 10000000 both work)"},
    {"seed", 0, CLI_STR, "S", 0, 0, 0, "--set seed=S"},
    {"scheme", 0, CLI_STR, "serial|coloured|sync", 0, 0, 0, "--set scheme=..."},
    {"threads", 0, CLI_STR, "N", 0, 0, 0, "--set threads=N"},
    {"frames", 0, CLI_STR, "N", 0, 0, 0, "--set frames=N"},
    {"init", 0, CLI_STR, "FILE.npy", 0, 0, 0, "--set init=FILE.npy"},
    {"restart", 0, CLI_STR, "FILE", 0, 0, 0,
     "continue the run saved in checkpoint FILE\n"
     "(checkpoint.ckpt, last.ckpt) bit for bit: its keys are\n"
     "the base; only iters, threads, max_topples and the\n"
     "output keys may be changed"},
    {"out", 0, CLI_STR, "DIR", 0, 0, 0, "run folder (default runs/MODEL-WxH-sSEED)"},
    {"force", 0, CLI_FLAG, NULL, 0, 0, 0,
     "replace an existing run folder (only once the new run is\n"
     "done)"},
    {"quiet", 'q', CLI_FLAG, NULL, 0, 0, 0,
     "print nothing but errors and warnings (the results are\n"
     "in DIR/summary.ini)"},
    {"help", 'h', CLI_FLAG, NULL, 0, 0, 0, "this text"},
    {NULL, 0, 0, NULL, 0, 0, 0, NULL},
};

static void usage_run(FILE *f)
{
    fprintf(f,
            "usage: ripples run [OPTIONS]\n"
            "\n"
            "Runs one simulation and writes params.ini, series.csv, summary.ini,\n"
            "frames/frame_NNNNNN.png and final.npy into the run folder.  Time t counts\n"
            "iterations (single-site updates); one Monte Carlo sweep (MCS) is W*H\n"
            "iterations.  Every option takes --opt value or --opt=value.\n"
            "\n"
            "options:\n");
    cli_print_options(f, RUN_OPTS, 21);
    fprintf(f,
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

static const cli_spec RUN_SPEC = {"ripples run", RUN_OPTS, 0, NULL, usage_run};

/* Contract in run_cmd.h. */
const cli_spec *run_cli_spec(void)
{
    return &RUN_SPEC;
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

/* The keys and options of `ripples run` (the arguments a, as read) on top of
 * *p (the defaults, or the keys of checkpoint *ck when ck is not NULL, read
 * from ck_path: ck_keys), then the run.  Frees *ck once checked, before the
 * run.  Returns the run's exit status, or EXIT_USAGE after naming every bad
 * value. */
static int cmd_run_keys(const cli_args *a, ripples_params *pp, run_opts *rop,
                        struct ckpt_data **ck, const ripples_params *ck_keys, const char *ck_path)
{
    ripples_params p = *pp;
    run_opts ro = *rop;
    char err[4096];
    err_list e = {"ripples run", 0};

    /* pass 1: options without a key, and the config files in order */
    for (int i = 0; i < a->n; i++) {
        const cli_item *it = &a->item[i];
        if (cli_is(it, "force"))
            ro.force = 1;
        else if (cli_is(it, "quiet"))
            ro.quiet = 1;
        else if (cli_is(it, "config") && config_load_file(&p, it->arg, err, sizeof err) != 0)
            report(&e, err);
        else if (cli_is(it, "out")) {
            if (strlen(it->arg) >= sizeof ro.out - 16)
                report(&e, "--out path too long");
            else
                strcpy(ro.out, it->arg);
        }
    }
    /* pass 2: --set and the short forms, in order */
    for (int i = 0; i < a->n; i++) {
        const cli_item *it = &a->item[i];
        int rc = 0;
        if (cli_is(it, "set"))
            rc = config_set_pair(&p, it->arg, err, sizeof err);
        else if (cli_is(it, "size"))
            set_size(&p, it->arg, &e);
        else if (it->opt && config_key_index(it->opt->name) >= 0) /* --model ... --init */
            rc = config_set(&p, it->opt->name, it->arg, err, sizeof err);
        if (rc != 0)
            report(&e, err);
    }
    if (e.n > 0) /* the rules between keys would only repeat what is wrong */
        return EXIT_USAGE;

    if (*ck && strcmp(p.init, ck_keys->init) != 0) {
        fprintf(stderr, "ripples run: --restart continues the lattice of %s; --init %s would be "
                "ignored: drop one of the two\n", ck_path, p.init);
        return EXIT_USAGE;
    }
    double *init = NULL;
    if (!*ck && p.init[0] && run_load_init(&p, &init, err, sizeof err) != 0)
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
    if (*ck && run_restart_check(*ck, &p, ck_path, err, sizeof err) != 0) {
        fprintf(stderr, "ripples run: %s\n", err);
        free(init);
        return EXIT_USAGE;
    }
    ro.restart = *ck ? ck_path : NULL;
    run_restart_free(*ck); /* the driver reads the file itself (ripples_restore) */
    *ck = NULL;
    int rc = run_simulation(&p, init, &ro);
    free(init);
    return rc;
}

/* Contract in run_cmd.h: reads the command line, takes the defaults (or,
 * with --restart, the checkpoint's keys; the last --restart wins) as the
 * base, then cmd_run_keys. */
int run_main(int argc, char **argv)
{
    cli_args a;
    int rc = cli_parse(&RUN_SPEC, argc, argv, &a);
    if (rc != CLI_GO) {
        cli_free(&a);
        return rc == CLI_HELP ? EXIT_OK : rc;
    }
    ripples_params p;
    run_opts ro;
    char err[2048];
    memset(&ro, 0, sizeof ro);
    params_defaults(&p);
    /* a restart's base is the checkpoint's keys, not the defaults */
    const cli_item *restart = cli_last(&a, "restart");
    const char *ck_path = restart ? restart->arg : NULL;
    ripples_params ck_keys;
    struct ckpt_data *ck = NULL;
    if (ck_path) {
        if (!(ck = run_restart_read(ck_path, &ck_keys, err, sizeof err))) {
            fprintf(stderr, "ripples run: %s\n", err);
            cli_free(&a);
            return EXIT_USAGE;
        }
        p = ck_keys;
        p.threads = 0; /* this machine's cores, unless set again: results do not depend on it */
    }
    rc = cmd_run_keys(&a, &p, &ro, &ck, &ck_keys, ck_path);
    run_restart_free(ck); /* still held when a bad option ended it early */
    cli_free(&a);
    return rc;
}
