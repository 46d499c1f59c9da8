/* sweep.c - `ripples sweep`: options, the sweep folder, the closing report
 * and results (sweep.h, docs/sweeps.md).  The scheduler of child runs,
 * progress and Ctrl-C are sweep_sched.c, the job lists for GNU parallel and
 * Slurm sweep_jobs.c (sweep_sched.h).
 *
 * Each run is a child process executing this same binary as `ripples run`:
 * a crash or a blow-up stays inside its run, --jobs parallelism needs no
 * threads in the sweep itself, and a run under the sweep is exactly the run a
 * person would start by hand from the run's params.ini.
 */

/* realpath() is an XSI interface: _POSIX_C_SOURCE alone does not declare it. */
#ifndef _XOPEN_SOURCE
#define _XOPEN_SOURCE 700
#endif

#include "sweep.h"
#include "sweep_sched.h"

#include <errno.h>
#include <stdlib.h>
#include <string.h>
#include <sys/types.h>
#include <sys/wait.h>
#include <time.h>
#include <unistd.h>
#include <dirent.h>

#include "cliopt.h"
#include "config.h"
#include "fsutil.h"
#include "run.h"
#include "timer.h"



static const cli_opt SWEEP_OPTS[] = {
    {"out", 0, CLI_STR, "DIR", 0, 0, 0, "the sweep folder"},
    {"config", 0, CLI_STR, "FILE", 0, 0, 0, "base parameters (as for ripples run); repeatable"},
    {"set", 0, CLI_STR, "KEY=VALUE", 0, 0, 0,
     "a base parameter, overriding the files; repeatable.  The\n"
     "sweep's base has frames = 0 unless set; threads is\n"
     "ignored"},
    {"grid", 0, CLI_STR, "KEY=SPEC", 0, 0, 0,
     "an axis; repeatable (first axis outermost).  SPEC:\n"
     "  a,b,c           a list\n"
     "  lo:hi:step      lo, lo+step, ... up to hi (included)\n"
     "  lin:lo:hi:N     N evenly spaced values from lo to hi\n"
     "  log:lo:hi:N     N log-spaced values (lo, hi > 0)\n"
     "ranges are rounded for integer keys (duplicates dropped)"},
    {"seeds", 0, CLI_INT, "N", 1, SWEEP_MAX_VALUES, 0,
     "seeds s, s+1, ..., s+N-1 where s is the base seed\n"
     "(default 1)"},
    {"seed-list", 0, CLI_STR, "a,b,c", 0, 0, 0, "these seeds"},
    {"jobs", 'j', CLI_INT, "N", 1, 4096, 0, "runs at once (default: see below)"},
    {"threads-per-run", 0, CLI_INT, "N", 1, 4096, 0,
     "threads of each run's coloured scheme (default: below)"},
    {"force", 0, CLI_FLAG, NULL, 0, 0, 0,
     "a different definition into DIR: move the old sweep's\n"
     "files into DIR/old-YYYYmmdd-HHMMSS first (nothing is\n"
     "deleted); with --job-index: redo the run even if it\n"
     "finished"},
    {"quiet", 'q', CLI_FLAG, NULL, 0, 0, 0,
     "no progress and no summary (failures are still reported)"},
    {"emit-jobs", 0, CLI_STR, "FILE", 0, 0, 0,
     "define the sweep in DIR and write one command line per\n"
     "unfinished run to FILE (for GNU parallel, Slurm arrays)"},
    {"job-index", 0, CLI_INT, "I", 0, SWEEP_MAX_RUNS - 1, 0,
     "run exactly run I of DIR/sweep.ini (exit status: the\n"
     "run's)"},
    {"collect", 0, CLI_OPTSTR, "[DIR]", 0, 0, 0,
     "rebuild DIR/results.csv from the run folders, run nothing"},
    {"plot", 0, CLI_STR, "Y:X[:LINE]", 0, 0, 0,
     "DIR/plot-Y-vs-X[-by-LINE].png: results column Y against\n"
     "X, mean and standard error over the rows sharing X (and\n"
     "LINE); the columns are checked before the first run"},
    {"help", 'h', CLI_FLAG, NULL, 0, 0, 0, "this text"},
    {NULL, 0, 0, NULL, 0, 0, 0, NULL},
};

static void usage_sweep(FILE *f)
{
    fprintf(f,
            "usage: ripples sweep --out DIR [--config F]... [--set K=V]... [--grid K=SPEC]...\n"
            "           [--seeds N | --seed-list a,b,c] [--jobs N] [--threads-per-run N]\n"
            "           [--plot Y:X[:LINE]]... [--force] [--quiet]\n"
            "       ripples sweep --out DIR ... --emit-jobs FILE   define, write a job list\n"
            "       ripples sweep --out DIR --job-index I [--threads-per-run N] [--force]\n"
            "       ripples sweep --collect DIR [--plot Y:X[:LINE]]...\n"
            "\n"
            "Runs the Cartesian product of the axes and the seeds, one `ripples run` child\n"
            "process per run, into DIR/runs/NNNN (DIR/manifest.csv maps index to parameters),\n"
            "and writes DIR/results.csv: one row per run with its parameters, status and\n"
            "end-of-run measurements.  Rerunning the same command resumes: finished runs are\n"
            "skipped, unfinished ones redone.  docs/sweeps.md has the details and recipes.\n"
            "\n"
            "options:\n");
    cli_print_options(f, SWEEP_OPTS, 23);
    fprintf(f,
            "\n"
            "scheduling: with neither --jobs nor --threads-per-run, runs of W*H <= 512*512,\n"
            "or at least as many unfinished runs as cores, go one per core on 1 thread each;\n"
            "otherwise each of the (fewer) runs gets cores/runs threads.  Results do not\n"
            "depend on it (the coloured scheme is thread-count independent).\n"
            "\n"
            "exit status: 0 every run ok; 1 a run failed, blew up or is still missing;\n"
            "2 bad input, or DIR holds a different sweep; 130 interrupted (rerun to resume).\n"
            "A run's own exit code, error line and log are in results.csv and DIR/runs/.\n");
}

/* ---- options ---- */

static int add_item(const char **list, int *n, int max, const char *v, const char *opt)
{
    if (*n >= max) {
        fprintf(stderr, "ripples sweep: at most %d %s options\n", max, opt);
        return -1;
    }
    list[(*n)++] = v;
    return 0;
}

static const cli_spec SWEEP_SPEC = {"ripples sweep", SWEEP_OPTS, 1, "DIR", usage_sweep};

/* Contract in sweep.h. */
const cli_spec *sweep_cli_spec(void)
{
    return &SWEEP_SPEC;
}

/* Fills *c from argv.  Returns 0, 1 for --help (printed), or 2 with a message. */
static int parse_cli(sweep_cli *c, int argc, char **argv)
{
    cli_args a;
    int rc = cli_parse(&SWEEP_SPEC, argc, argv, &a);
    const char *pos = NULL; /* the DIR of "--collect DIR" */
    for (int i = 0; rc == CLI_GO && i < a.n; i++) {
        const cli_item *it = &a.item[i];
        const char *v = it->arg;
        if (!it->opt)
            pos = v;
        else if (cli_is(it, "force"))
            c->force = 1;
        else if (cli_is(it, "quiet"))
            c->quiet = 1;
        else if (cli_is(it, "collect")) {
            c->collect = 1;
            if (v)
                c->out = v;
        } else if (cli_is(it, "out"))
            c->out = v;
        else if (cli_is(it, "config"))
            rc = add_item(c->configs, &c->nconfigs, SWEEP_MAX_LIST, v, "--config") ? 2 : 0;
        else if (cli_is(it, "set"))
            rc = add_item(c->sets, &c->nsets, SWEEP_MAX_LIST, v, "--set") ? 2 : 0;
        else if (cli_is(it, "grid"))
            rc = add_item(c->grids, &c->ngrids, SWEEP_MAX_AXES, v, "--grid") ? 2 : 0;
        else if (cli_is(it, "plot"))
            rc = add_item(c->plots, &c->nplots, SWEEP_MAX_LIST, v, "--plot") ? 2 : 0;
        else if (cli_is(it, "seeds"))
            c->nseeds = it->i;
        else if (cli_is(it, "seed-list"))
            c->seed_list = v;
        else if (cli_is(it, "jobs"))
            c->jobs = it->i;
        else if (cli_is(it, "threads-per-run"))
            c->threads = it->i;
        else if (cli_is(it, "emit-jobs"))
            c->emit_jobs = v;
        else if (cli_is(it, "job-index"))
            c->job_index = it->i;
    }
    cli_free(&a); /* the values point into argv */
    if (rc != CLI_GO)
        return rc;
    if (pos && !c->collect) {
        fprintf(stderr, "ripples sweep: unexpected argument '%s' (a folder is --out DIR, or "
                "--collect DIR)\n", pos);
        return 2;
    }
    if (pos)
        c->out = pos;
    if (!c->out) {
        fprintf(stderr, "ripples sweep: --out DIR is required (ripples sweep --help)\n");
        return 2;
    }
    if (strlen(c->out) > RIPPLES_PATH_MAX - 64) {
        fprintf(stderr, "ripples sweep: --out path too long\n");
        return 2;
    }
    const int defining = c->nconfigs || c->nsets || c->ngrids || c->nseeds || c->seed_list ||
                         c->emit_jobs;
    if ((c->collect || c->job_index >= 0) && defining) {
        fprintf(stderr, "ripples sweep: --%s reads the definition from %s/sweep.ini; drop "
                "--config, --set, --grid, --seeds, --seed-list and --emit-jobs\n",
                c->collect ? "collect" : "job-index", c->out);
        return 2;
    }
    if (c->collect && c->job_index >= 0) {
        fprintf(stderr, "ripples sweep: --collect and --job-index do not go together\n");
        return 2;
    }
    for (int k = 0; k < c->nplots; k++) {
        /* Y:X or Y:X:LINE, column names only (they become part of a file name) */
        const char *q = c->plots[k];
        int parts = 1, len = 0, okay = strlen(q) < 200;
        for (; *q; q++) {
            if (*q == ':') {
                okay &= len > 0;
                parts++;
                len = 0;
            } else {
                okay &= (*q >= 'a' && *q <= 'z') || (*q >= 'A' && *q <= 'Z') ||
                        (*q >= '0' && *q <= '9') || *q == '_';
                len++;
            }
        }
        if (!okay || len == 0 || parts < 2 || parts > 3) {
            fprintf(stderr, "ripples sweep: --plot '%s': expected Y:X or Y:X:LINE with results.csv "
                    "column names, e.g. wavelength:delta:eps\n", c->plots[k]);
            return 2;
        }
    }
    if (c->nseeds && c->seed_list) {
        fprintf(stderr, "ripples sweep: give --seeds N or --seed-list, not both\n");
        return 2;
    }
    return 0;
}

/* Builds the definition from the options and checks every run's parameters
 * with params_validate, before anything is written.  Returns 0 or 2 with a
 * message printed. */
static int build_def(const sweep_cli *c, sweep_def *d)
{
    char err[2048];
    memset(d, 0, sizeof *d);
    params_defaults(&d->base);
    d->base.frames = 0;  /* a sweep is about numbers; --set frames=N brings frames back */
    /* the files, --set and --grid: every bad value reported before giving up */
    int nbad = 0;
    for (int i = 0; i < c->nconfigs; i++)
        if (config_load_file(&d->base, c->configs[i], err, sizeof err) != 0)
            nbad += config_report("ripples sweep", err);
    for (int i = 0; i < c->nsets; i++)
        if (config_set_pair(&d->base, c->sets[i], err, sizeof err) != 0)
            nbad += config_report("ripples sweep", err);
    d->base.threads = 0;
    for (int i = 0; i < c->ngrids; i++) {
        if (sweep_axis_parse(&d->axes[d->naxes], c->grids[i], err, sizeof err) != 0) {
            nbad += config_report("ripples sweep", err);
            continue;
        }
        for (int a = 0; a < d->naxes; a++)
            if (strcmp(d->axes[a].key, d->axes[d->naxes].key) == 0) {
                snprintf(err, sizeof err, "--grid %s: %s is already an axis", c->grids[i],
                         d->axes[a].key);
                d->naxes++;
                goto bad;
            }
        d->naxes++;
    }
    if (nbad > 0) {
        sweep_def_free(d);
        return EXIT_USAGE;
    }
    if (c->seed_list) {
        if (sweep_parse_seeds(c->seed_list, &d->seeds, &d->nseeds, err, sizeof err) != 0)
            goto bad;
    } else {
        d->nseeds = c->nseeds ? (int)c->nseeds : 1;
        d->seeds = malloc((size_t)d->nseeds * sizeof *d->seeds);
        if (!d->seeds) {
            snprintf(err, sizeof err, "out of memory");
            goto bad;
        }
        for (int s = 0; s < d->nseeds; s++)
            d->seeds[s] = d->base.seed + (uint64_t)s;
    }
    if (sweep_def_count(d, err, sizeof err) != 0)
        goto bad;
    for (long i = 0; i < d->nruns; i++) {
        ripples_params p;
        char msg[1536];
        int digit[SWEEP_MAX_AXES];
        if (sweep_run_params(d, i, &p, digit, msg, sizeof msg) != 0 ||
            params_validate(&p, msg, sizeof msg) != 0) {
            char where[512] = "";
            size_t len = 0;
            for (int a = 0; a < d->naxes && len < sizeof where - 64; a++)
                len += (size_t)snprintf(where + len, sizeof where - len, " %s=%s", d->axes[a].key,
                                        d->axes[a].vals[digit[a]]);
            snprintf(err, sizeof err, "run %ld (%s seed=%llu): %s", i, where + (len > 0),
                     (unsigned long long)p.seed, msg);
            goto bad;
        }
    }
    return 0;
bad:
    fprintf(stderr, "ripples sweep: %s\n", err);
    sweep_def_free(d);
    return EXIT_USAGE;
}

/* ---- the sweep folder ---- */

/* The canonical definition text of d, malloc'd (NULL when out of memory). */
static char *def_text(const sweep_def *d)
{
    char *buf = NULL;
    size_t len = 0;
    FILE *f = open_memstream(&buf, &len);
    if (!f)
        return NULL;
    sweep_def_write(f, d);
    if (fclose(f) != 0) {
        free(buf);
        return NULL;
    }
    return buf;
}

/* Moves the files of an earlier sweep in dir into dir/old-STAMP.  0 or -1. */
static int move_aside(const char *dir, char *err, size_t errlen)
{
    char old[RIPPLES_PATH_MAX], from[RIPPLES_PATH_MAX + 256], to[RIPPLES_PATH_MAX + 256];
    time_t now = time(NULL);
    struct tm tm;
    localtime_r(&now, &tm);
    int len = snprintf(old, sizeof old, "%s/old-", dir);
    len += (int)strftime(old + len, sizeof old - (size_t)len, "%Y%m%d-%H%M%S", &tm);
    /* two --force in one second: old-STAMP-2, -3, ... (never an existing name) */
    for (int k = 2; fs_exists(old) && k < 1000; k++)
        snprintf(old + len, sizeof old - (size_t)len, "-%d", k);
    if (fs_exists(old) || fs_mkdir(old, err, errlen) != 0) {
        if (fs_exists(old))
            snprintf(err, errlen, "%s exists already; retry in a second", old);
        return -1;
    }
    DIR *dh = opendir(dir);
    if (!dh) {
        snprintf(err, errlen, "cannot list %s: %s", dir, strerror(errno));
        return -1;
    }
    struct dirent *e;
    int rc = 0;
    while (rc == 0 && (e = readdir(dh))) {
        const char *n = e->d_name;
        const size_t nl = strlen(n);
        int ours = strcmp(n, "sweep.ini") == 0 || strcmp(n, "base.ini") == 0 ||
                   strcmp(n, "manifest.csv") == 0 || strcmp(n, "results.csv") == 0 ||
                   strcmp(n, "runs") == 0 ||
                   (strncmp(n, "plot-", 5) == 0 && nl > 4 && strcmp(n + nl - 4, ".png") == 0);
        if (!ours)
            continue;
        snprintf(from, sizeof from, "%s/%s", dir, n);
        snprintf(to, sizeof to, "%s/%s", old, n);
        if (rename(from, to) != 0) {
            snprintf(err, errlen, "cannot move %.400s to %.400s: %s", from, to, strerror(errno));
            rc = -1;
        }
    }
    closedir(dh);
    if (rc == 0)
        fprintf(stderr, "ripples sweep: the earlier sweep's files are now in %s\n", old);
    return rc;
}

/* Makes dir hold definition d: a new folder is created; an existing sweep
 * with the same definition is resumed; a different one is refused, or moved
 * aside with --force; a folder that is not a sweep is refused.  Returns 0 or
 * 2 with a message printed. */
static int prepare_dir(const sweep_cli *c, const sweep_def *d)
{
    char path[RIPPLES_PATH_MAX + 16], err[2048];
    snprintf(path, sizeof path, "%s/sweep.ini", c->out);
    if (fs_exists(path)) {
        sweep_def old;
        if (sweep_def_read(&old, path, err, sizeof err) != 0) {
            fprintf(stderr, "ripples sweep: %s\n", err);
            return EXIT_USAGE;
        }
        char *a = def_text(&old), *b = def_text(d);
        sweep_def_free(&old);
        if (!a || !b) {
            free(a);
            free(b);
            fprintf(stderr, "ripples sweep: out of memory\n");
            return EXIT_FAIL;
        }
        int same = strcmp(a, b) == 0;
        if (!same) {
            /* name the first line that differs */
            const char *pa = a, *pb = b;
            while (*pa && *pa == *pb) {
                pa++;
                pb++;
            }
            while (pa > a && pa[-1] != '\n') {
                pa--;
                pb--;
            }
            int la = (int)strcspn(pa, "\n"), lb = (int)strcspn(pb, "\n");
            if (!c->force)
                fprintf(stderr, "ripples sweep: %s holds a different sweep (its sweep.ini has "
                        "'%.*s', this command gives '%.*s'); use another --out, or --force to "
                        "move the earlier sweep's files into %s/old-DATE first\n", c->out, la, pa,
                        lb, pb, c->out);
        }
        free(a);
        free(b);
        if (!same && !c->force)
            return EXIT_USAGE;
        if (!same && move_aside(c->out, err, sizeof err) != 0) {
            fprintf(stderr, "ripples sweep: %s\n", err);
            return EXIT_FAIL;
        }
        if (same)
            return 0;  /* the definition files are there and identical */
    } else if (fs_exists(c->out)) {
        DIR *dh = opendir(c->out);
        struct dirent *e;
        int empty = dh != NULL;
        while (dh && (e = readdir(dh)))
            if (strcmp(e->d_name, ".") != 0 && strcmp(e->d_name, "..") != 0)
                empty = 0;
        if (dh)
            closedir(dh);
        if (!empty) {
            fprintf(stderr, "ripples sweep: %s exists and is not a sweep folder (no sweep.ini); "
                    "choose another --out\n", c->out);
            return EXIT_USAGE;
        }
    }
    if (sweep_def_save(d, c->out, err, sizeof err) != 0) {
        fprintf(stderr, "ripples sweep: %s\n", err);
        return EXIT_FAIL;
    }
    return 0;
}

/* Checks that every column the --plot specs name is one of the sweep's
 * results.csv, before any run starts (a typo found after the runs would turn
 * a good sweep into a failed one).  Reports each unknown name, with the
 * closest column when one is near; returns 0 or 2. */
static int check_plots(const sweep_cli *c, const sweep_def *d)
{
    const char *names[SWEEP_MAX_COLUMNS];
    const int n = sweep_result_columns(d, names);
    int bad = 0;
    for (int k = 0; k < c->nplots; k++) {
        char spec[256];
        snprintf(spec, sizeof spec, "%s", c->plots[k]);
        for (char *w = strtok(spec, ":"); w; w = strtok(NULL, ":")) {
            int found = 0, best = 9, bi = -1;
            for (int j = 0; j < n && !found; j++) {
                found = strcmp(w, names[j]) == 0;
                const int dist = config_typo_distance(w, names[j]);
                if (dist < best) {
                    best = dist;
                    bi = j;
                }
            }
            if (found)
                continue;
            fprintf(stderr, "ripples sweep: --plot %s: no column '%s' in results.csv", c->plots[k], w);
            if (bi >= 0 && best <= 2)
                fprintf(stderr, " (did you mean '%s'?)", names[bi]);
            fprintf(stderr, "; the columns are listed in docs/sweeps.md (results.csv)\n");
            bad = 1;
        }
    }
    if (bad)
        fprintf(stderr, "ripples sweep: nothing was run or written\n");
    return bad ? EXIT_USAGE : 0;
}

/* Rebuilds DIR/results.csv, draws the plots and prints the summary; returns
 * the exit status for the counts found (0 all ok, 1 otherwise). */
static int finish(const sweep_cli *c, const sweep_def *d, const tally *t, double wall, int jobs,
                  int threads, const long *todo, long ntodo)
{
    sweep_table tab;
    char err[2048], path[RIPPLES_PATH_MAX + 64];
    if (sweep_collect(d, c->out, &tab, err, sizeof err) != 0) {
        fprintf(stderr, "ripples sweep: %s\n", err);
        return EXIT_FAIL;
    }
    snprintf(path, sizeof path, "%s/results.csv", c->out);
    int rc = sweep_table_write(&tab, path, err, sizeof err) == 0 ? EXIT_OK : EXIT_FAIL;
    if (rc != EXIT_OK)
        fprintf(stderr, "ripples sweep: %s\n", err);
    long count[RS_INTERRUPTED + 1] = {0};
    double iters = 0;
    for (long i = 0; i < tab.nrows; i++)
        count[tab.status[i]]++;
    for (long k = 0; k < ntodo; k++) /* this invocation's runs only, not the resumed ones */
        if (todo[k] >= 0 && todo[k] < tab.nrows)
            iters += tab.iters_done[todo[k]];
    for (int k = 0; k < c->nplots; k++) {
        char spec[256], *y = spec, *x, *line;  /* the syntax was checked in parse_cli */
        snprintf(spec, sizeof spec, "%s", c->plots[k]);
        x = strchr(y, ':');
        *x++ = '\0';
        line = strchr(x, ':');
        if (line)
            *line++ = '\0';
        snprintf(path, sizeof path, "%s/plot-%s-vs-%s%s%s.png", c->out, y, x, line ? "-by-" : "",
                 line ? line : "");
        if (sweep_plot(&tab, y, x, line, path, err, sizeof err) != 0) {
            fprintf(stderr, "ripples sweep: --plot %s: %s\n", c->plots[k], err);
            rc = EXIT_FAIL;
        } else if (!c->quiet) {
            printf("plot: %s\n", path);
        }
    }
    sweep_table_free(&tab);
    if (!c->quiet) {
        printf("sweep: %ld runs: %ld ok, %ld failed, %ld blowup, %ld interrupted, %ld pending",
               d->nruns, count[RS_OK], count[RS_FAILED], count[RS_BLOWUP], count[RS_INTERRUPTED],
               count[RS_PENDING]);
        if (!c->collect)
            printf(" (%ld ran now, %ld had finished before)", t->done, t->skipped);
        printf("\n");
        if (ntodo > 0 && wall > 0)
            printf("throughput: %ld runs in %.2f s on %d job%s x %d thread%s: %.1f runs/min, "
                   "%.4g iterations/s summed over runs\n", t->done, wall, jobs, jobs == 1 ? "" : "s",
                   threads, threads == 1 ? "" : "s", 60.0 * (double)t->done / wall,
                   iters / wall);
        printf("results: %s/results.csv\n", c->out);
    }
    if (rc == EXIT_OK && count[RS_OK] != d->nruns)
        rc = EXIT_FAIL;
    return rc;
}

static int sweep_locked(sweep_cli *cp, const char *argv0);

int sweep_main(int argc, char **argv, const char *argv0)
{
    /* ---- input ---- */
    sweep_cli c;
    memset(&c, 0, sizeof c);
    c.job_index = -1;
    c.argv0 = argv0;
    int rc = parse_cli(&c, argc, argv);
    if (rc != 0)
        return rc == 1 ? EXIT_OK : EXIT_USAGE;
    /* one writer per sweep folder: a sweep, or a definition for a job list,
     * holds DIR.lock alone; --job-index runs (many at once under GNU
     * parallel) and --collect share it.  The children's own locks are
     * DIR/runs/NNNN.lock: no order between the two, so no deadlock. */
    fs_lock lock;
    char err[2 * RIPPLES_PATH_MAX + 256];
    if (fs_lock_take(&lock, c.out, c.collect || c.job_index >= 0, err, sizeof err) != 0) {
        fprintf(stderr, "ripples sweep: %s\n", err);
        return EXIT_USAGE;
    }
    rc = sweep_locked(&c, argv0);
    fs_lock_release(&lock);
    return rc;
}

/* The rest of sweep_main, from the parsed command line, under the lock. */
static int sweep_locked(sweep_cli *cp, const char *argv0)
{
    sweep_cli c = *cp;
    int rc;
    sweep_def d;
    char err[2048], path[RIPPLES_PATH_MAX + 16];
    if (c.collect || c.job_index >= 0) {
        snprintf(path, sizeof path, "%s/sweep.ini", c.out);
        if (sweep_def_read(&d, path, err, sizeof err) != 0) {
            fprintf(stderr, "ripples sweep: %s\n", err);
            return EXIT_USAGE;
        }
        if (check_plots(&c, &d) != 0) {
            sweep_def_free(&d);
            return EXIT_USAGE;
        }
        if (c.job_index >= d.nruns) {
            fprintf(stderr, "ripples sweep: --job-index %ld: %s has runs 0 to %ld\n", c.job_index,
                    c.out, d.nruns - 1);
            sweep_def_free(&d);
            return EXIT_USAGE;
        }
    } else {
        if ((rc = build_def(&c, &d)) != 0)
            return rc;
        if ((rc = check_plots(&c, &d)) != 0 || (rc = prepare_dir(&c, &d)) != 0) {
            sweep_def_free(&d);
            return rc;
        }
    }

    /* ---- what is left to run ---- */
    tally t;
    memset(&t, 0, sizeof t);
    t.total = d.nruns;
    long *todo = malloc((size_t)d.nruns * sizeof *todo), ntodo = 0;
    if (!todo) {
        fprintf(stderr, "ripples sweep: out of memory\n");
        sweep_def_free(&d);
        return EXIT_FAIL;
    }
    for (long i = 0; i < d.nruns; i++) {
        if (c.job_index >= 0 && i != c.job_index)
            continue;
        if (sweep_run_complete(c.out, i) && !(c.force && c.job_index >= 0))
            t.skipped++;
        else
            todo[ntodo++] = i;
    }
    launcher L;
    L.d = &d;
    L.dir = c.out;
    sweep_find_exe(L.exe, sizeof L.exe, argv0);

    if (c.collect) {
        rc = finish(&c, &d, &t, 0, 0, 0, NULL, 0);
    } else if (c.emit_jobs) {
        rc = sweep_emit_jobs(&c, &L, todo, ntodo);
    } else if (c.job_index >= 0) {
        /* ---- one run of a defined sweep (a scheduler's array task) ---- */
        L.threads = c.threads;
        if (ntodo == 0) {
            if (!c.quiet)
                printf("sweep: run %ld of %s had finished; nothing to do\n", c.job_index, c.out);
            rc = EXIT_OK;
        } else {
            sweep_schedule(&L, todo, 1, 1, 0, &t);
            /* the run's own code (3 blow-up, 130 interrupted, ...) tells the scheduler */
            rc = t.fatal ? EXIT_FAIL : t.last_code;
            if (!c.quiet && rc == EXIT_OK)
                printf("sweep: run %ld of %s ok\n", c.job_index, c.out);
        }
    } else {
        /* ---- the sweep: runs as child processes ---- */
        int jobs, threads;
        sweep_pick_schedule(&c, &d, ntodo, &jobs, &threads);
        L.threads = threads;
        const int progress = !c.quiet && isatty(STDERR_FILENO);
        if (!c.quiet && ntodo > 0)
            printf("sweep: %ld runs, %ld to run, %d job%s x %d thread%s, into %s\n", d.nruns, ntodo,
                   jobs, jobs == 1 ? "" : "s", threads, threads == 1 ? "" : "s", c.out);
        fflush(stdout);
        const double t0 = wall_seconds();
        sweep_schedule(&L, todo, ntodo, jobs, progress, &t);
        rc = finish(&c, &d, &t, wall_seconds() - t0, jobs, threads, todo, ntodo);
        if (t.interrupted) {
            fprintf(stderr, "ripples sweep: interrupted; rerun the same command to resume\n");
            rc = EXIT_INTERRUPTED;
        } else if (t.fatal) {
            rc = EXIT_FAIL;
        }
    }
    free(todo);
    sweep_def_free(&d);
    return rc;
}
