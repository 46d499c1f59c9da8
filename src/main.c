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
#include "config.h"
#include "npy.h"
#include "render_cmd.h"
#include "reproduce.h"
#include "run.h"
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
            "  bench      benchmark sim_advance: rates, speedups, verification (ripples bench --help)\n"
            "  sweep      run a parameter sweep into one folder, resumable (ripples sweep --help)\n"
            "  reproduce  run and judge every claim of the paper (ripples reproduce --help)\n"
            "  analyze    measure a saved lattice: wavelength, crests, sigma (ripples analyze --help)\n"
            "  render     re-render a saved lattice as a PNG (ripples render --help)\n"
            "  version    print the version and build\n"
            "  help       this text\n");
}

static void usage_run(FILE *f)
{
    fprintf(f,
            "usage: ripples run [OPTIONS]\n"
            "\n"
            "Runs one simulation and writes params.ini, series.csv, frames/frame_NNNNNN.png and\n"
            "final.npy into the run folder.  Time t counts iterations (single-site updates);\n"
            "one Monte Carlo sweep (MCS) is W*H iterations.\n"
            "\n"
            "options:\n"
            "  --config FILE      read KEY = VALUE lines ('#' or ';' comments); repeatable\n"
            "  --set KEY=VALUE    set a key, overriding any config file; repeatable\n"
            "  --model no|sca     --set model=...\n"
            "  --size WxH         --set W=... --set H=...\n"
            "  --iters N          --set iters=N (1e7 and 10000000 both work)\n"
            "  --seed S           --set seed=S\n"
            "  --scheme serial|coloured|sync, --threads N, --frames N, --init FILE.npy: the same keys\n"
            "  --out DIR          run folder (default runs/MODEL-WxH-sSEED)\n"
            "  --force            replace an existing run folder (only once the new run is done)\n"
            "  --quiet            no configuration banner, no progress bar\n"
            "  -h, --help         this text\n"
            "\n"
            "keys:\n");
    config_print_help(f);
    fprintf(f,
            "\n"
            "exit status: 0 done, 1 runtime error, 2 bad input, a folder another process\n"
            "writes (DIR.lock), or a lattice larger than the memory; 3 blow-up (last.npy and\n"
            "last.ini saved); 130 interrupted by Ctrl-C or SIGTERM (partial outputs kept in\n"
            "DIR.part, last.ini says whether a cascade was cut half-way).\n");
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

/* Parses "WxH" into the W and H keys.  Returns 0 or -1 with a message. */
static int set_size(ripples_params *p, const char *v, char *err, size_t n)
{
    const char *x = strchr(v, 'x');
    if (!x)
        x = strchr(v, 'X');
    if (!x || x == v || !x[1]) {
        snprintf(err, n, "--size '%s': expected WxH, e.g. 150x150", v);
        return -1;
    }
    char w[32];
    size_t len = (size_t)(x - v) < sizeof w - 1 ? (size_t)(x - v) : sizeof w - 1;
    memcpy(w, v, len);
    w[len] = '\0';
    if (config_set(p, "W", w, err, n) != 0)
        return -1;
    return config_set(p, "H", x + 1, err, n);
}

/* Loads the --init file into *init and adopts its shape, unless W or H were
 * changed from their defaults to something else (then it is an error). */
static int load_init(ripples_params *p, double **init, char *err, size_t n)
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

static int cmd_run(int argc, char **argv)
{
    ripples_params p;
    run_opts ro;
    char err[2048];
    memset(&ro, 0, sizeof ro);
    params_defaults(&p);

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
                   strcmp(a, "--out") == 0 || strcmp(a, "--size") == 0 || short_form_key(a)) {
            if (i + 1 >= argc) {
                fprintf(stderr, "ripples run: %s needs a value (ripples run --help)\n", a);
                return EXIT_USAGE;
            }
            i++;
            if (strcmp(a, "--config") == 0 && config_load_file(&p, argv[i], err, sizeof err) != 0) {
                fprintf(stderr, "ripples run: %s\n", err);
                return EXIT_USAGE;
            }
            if (strcmp(a, "--out") == 0) {
                if (strlen(argv[i]) >= sizeof ro.out - 16) {
                    fprintf(stderr, "ripples run: --out path too long\n");
                    return EXIT_USAGE;
                }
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
            rc = set_size(&p, argv[++i], err, sizeof err);
        else if (short_form_key(a))
            rc = config_set(&p, short_form_key(a), argv[++i], err, sizeof err);
        else if (strcmp(a, "--config") == 0 || strcmp(a, "--out") == 0)
            i++;
        if (rc != 0) {
            fprintf(stderr, "ripples run: %s\n", err);
            return EXIT_USAGE;
        }
    }

    double *init = NULL;
    if (p.init[0] && load_init(&p, &init, err, sizeof err) != 0) {
        fprintf(stderr, "ripples run: %s\n", err);
        return EXIT_USAGE;
    }
    if (params_validate(&p, err, sizeof err) != 0) {
        fprintf(stderr, "ripples run: %s\n", err);
        free(init);
        return EXIT_USAGE;
    }
    if (!ro.out[0])
        snprintf(ro.out, sizeof ro.out, "runs/%s-%dx%d-s%llu", p.model == MODEL_NO ? "no" : "sca",
                 p.W, p.H, (unsigned long long)p.seed);
    run_resolve(&p);
    int rc = run_simulation(&p, init, &ro);
    free(init);
    return rc;
}

int main(int argc, char **argv)
{
    if (argc < 2) {
        usage_main(stderr);
        return EXIT_USAGE;
    }
    const char *cmd = argv[1];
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
    if (strcmp(cmd, "help") == 0 || strcmp(cmd, "--help") == 0 || strcmp(cmd, "-h") == 0) {
        usage_main(stdout);
        return EXIT_OK;
    }
    fprintf(stderr, "ripples: unknown command '%s'\n\n", cmd);
    usage_main(stderr);
    return EXIT_USAGE;
}
