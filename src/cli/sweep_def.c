/* sweep_def.c - a sweep's definition (sweep.ini, base.ini, manifest.csv) and
 * its results table, rebuilt from the run folders (contracts in sweep.h). */
#include "sweep.h"

#include <ctype.h>
#include <errno.h>
#include <stdlib.h>
#include <string.h>

#include "config.h"
#include "fsutil.h"
#include "version.h"

/* Parameters that every results row carries, swept or not: the ones that
 * decide what a run simulates (the output keys do not). */
static const char *const PARAM_COLS[] = {
    "model", "W", "H", "iters", "delta", "eps", "D", "theta_r", "flux", "q0", "tau", "h0", "noise",
    "scheme", "tanh", "order", "precision", "bands", "phase_len", "shift", "max_topples", "init"};
/* summary.ini keys copied into results.csv, read by name: a key a run's
 * summary lacks (an older build) gives an empty cell. */
static const char *const MEAS_COLS[] = {
    "relief", "rough", "hmax", "coherence", "wavelength", "density", "crests", "sigma", "kinks", "antikinks", "defect_density",
    "crest_lines", "crest_length", "orientation", "ripple_speed", "mean_avalanche_size", "fit_converged",
    "fit_a", "fit_a_se", "fit_b", "fit_b_se", "fit_c", "fit_c_se", "linear_slope",
    "linear_slope_se", "defect_long_tracks", "defect_long_mean_life", "t", "mcs", "topples_per_iter", "update_seconds", "rate", "checksum"};
#define NPARAM ((int)(sizeof PARAM_COLS / sizeof PARAM_COLS[0]))
#define NMEAS ((int)(sizeof MEAS_COLS / sizeof MEAS_COLS[0]))
_Static_assert(SWEEP_MAX_AXES + NPARAM + NMEAS + 8 <= SWEEP_MAX_COLUMNS, "raise SWEEP_MAX_COLUMNS");

int sweep_def_count(sweep_def *d, char *err, size_t errlen)
{
    long n = d->nseeds;
    for (int a = 0; a < d->naxes && n > 0; a++) {
        if (n > SWEEP_MAX_RUNS / (d->axes[a].n ? d->axes[a].n : 1) + 1)
            n = SWEEP_MAX_RUNS + 1;
        else
            n *= d->axes[a].n;
    }
    if (n <= 0 || n > SWEEP_MAX_RUNS) {
        snprintf(err, errlen, n <= 0 ? "the sweep has no runs" :
                 "the sweep has more than %ld runs; split it", SWEEP_MAX_RUNS);
        return -1;
    }
    d->nruns = n;
    return 0;
}

void sweep_def_free(sweep_def *d)
{
    for (int a = 0; a < d->naxes; a++)
        sweep_axis_free(&d->axes[a]);
    d->naxes = 0;
    free(d->seeds);
    d->seeds = NULL;
    d->nseeds = 0;
}

int sweep_run_params(const sweep_def *d, long i, ripples_params *p, int *digit, char *err,
                     size_t errlen)
{
    *p = d->base;
    long rest = i / d->nseeds;
    for (int a = d->naxes - 1; a >= 0; a--) {
        const int k = (int)(rest % d->axes[a].n);
        rest /= d->axes[a].n;
        if (digit)
            digit[a] = k;
        if (config_set(p, d->axes[a].key, d->axes[a].vals[k], err, errlen) != 0)
            return -1;
    }
    p->seed = d->seeds[i % d->nseeds];
    return 0;
}

void sweep_base_write(FILE *f, const ripples_params *p)
{
    int n;
    const config_key *k = config_keys(&n);
    char buf[RIPPLES_PATH_MAX + 32];
    for (int i = 0; i < n; i++) {
        if (strcmp(k[i].name, "threads") == 0)  /* the scheduler's: --threads-per-run */
            continue;
        sweep_format_key(p, k[i].name, buf, sizeof buf);
        fprintf(f, "%s = %s\n", k[i].name, buf);
    }
}

void sweep_def_write(FILE *f, const sweep_def *d)
{
    fprintf(f, "[base]\n");
    sweep_base_write(f, &d->base);
    fprintf(f, "[axes]\n");
    for (int a = 0; a < d->naxes; a++) {
        fprintf(f, "%s = ", d->axes[a].key);
        for (int k = 0; k < d->axes[a].n; k++)
            fprintf(f, "%s%s", k ? "," : "", d->axes[a].vals[k]);
        fputc('\n', f);
    }
    fprintf(f, "seed = ");
    for (int s = 0; s < d->nseeds; s++)
        fprintf(f, "%s%llu", s ? "," : "", (unsigned long long)d->seeds[s]);
    fputc('\n', f);
}

/* Reads a whole (small) text file into a new string; NULL if unreadable. */
static char *slurp(const char *path)
{
    FILE *f = fopen(path, "rb");
    if (!f)
        return NULL;
    size_t cap = 4096, len = 0;
    char *s = malloc(cap);
    while (s) {
        size_t got = fread(s + len, 1, cap - len - 1, f);
        len += got;
        if (len < cap - 1)
            break;
        char *t = realloc(s, cap * 2);
        if (!t) {
            free(s);
            s = NULL;
            break;
        }
        s = t;
        cap *= 2;
    }
    if (s)
        s[len] = '\0';
    fclose(f);
    return s;
}

/* Copies the value of "key = value" in the INI text into buf ("" if absent). */
static void ini_get(const char *text, const char *key, char *buf, size_t n)
{
    const size_t klen = strlen(key);
    buf[0] = '\0';
    for (const char *l = text; l && *l; l = strchr(l, '\n'), l = l ? l + 1 : NULL) {
        if (strncmp(l, key, klen) != 0)
            continue;
        const char *v = l + klen;
        while (*v == ' ' || *v == '\t')
            v++;
        if (*v != '=')
            continue;
        v++;
        config_trim_copy(buf, n, v, strcspn(v, "\r\n"));
        return;
    }
}

int sweep_def_read(sweep_def *d, const char *path, char *err, size_t errlen)
{
    memset(d, 0, sizeof *d);
    params_defaults(&d->base);
    char *text = slurp(path);
    if (!text) {
        snprintf(err, errlen, "cannot read %s: %s (is this a sweep folder?)", path, strerror(errno));
        return -1;
    }
    char msg[1024];
    int section = 0, lineno = 0, rc = 0, have_seeds = 0;
    for (char *l = text; rc == 0 && l && *l;) {
        char *next = strchr(l, '\n');
        if (next)
            *next++ = '\0';
        lineno++;
        size_t len = strlen(l);
        while (len && isspace((unsigned char)l[len - 1]))
            l[--len] = '\0';
        if (l[0] == '#' || l[0] == '\0') {
        } else if (strcmp(l, "[base]") == 0) {
            section = 1;
        } else if (strcmp(l, "[axes]") == 0) {
            section = 2;
        } else if (section == 1) {
            rc = config_set_pair(&d->base, l, msg, sizeof msg);
        } else if (section == 2 && strncmp(l, "seed = ", 7) == 0) {
            rc = sweep_parse_seeds(l + 7, &d->seeds, &d->nseeds, msg, sizeof msg);
            have_seeds = rc == 0;
        } else if (section == 2 && d->naxes < SWEEP_MAX_AXES) {
            /* sized to the line: an axis may hold up to 100000 values */
            char *eq = strstr(l, " = ");
            char *pair = eq ? malloc(strlen(l) + 1) : NULL;
            if (!eq || !pair) {
                snprintf(msg, sizeof msg, eq ? "out of memory" : "expected 'key = a,b,c'");
                rc = -1;
            } else {
                snprintf(pair, strlen(l) + 1, "%.*s=%s", (int)(eq - l), l, eq + 3);
                rc = sweep_axis_parse(&d->axes[d->naxes], pair, msg, sizeof msg);
                d->naxes += rc == 0;
            }
            free(pair);
        } else {
            snprintf(msg, sizeof msg, "unexpected line '%.100s'", l);
            rc = -1;
        }
        if (rc != 0)
            snprintf(err, errlen, "%s:%d: %s", path, lineno, msg);
        l = next;
    }
    free(text);
    if (rc == 0 && !have_seeds) {
        snprintf(err, errlen, "%s: no seed line (not a sweep definition?)", path);
        rc = -1;
    }
    if (rc == 0 && sweep_def_count(d, msg, sizeof msg) != 0) {
        snprintf(err, errlen, "%s: %s", path, msg);
        rc = -1;
    }
    if (rc != 0)
        sweep_def_free(d);
    return rc;
}

/* Opens path atomically, or fills err; the caller writes and commits. */
static int open_in(afile *a, const char *dir, const char *name, char *err, size_t errlen)
{
    char path[RIPPLES_PATH_MAX];
    if (snprintf(path, sizeof path, "%s/%s", dir, name) >= (int)sizeof path) {
        snprintf(err, errlen, "path too long: %s/%s", dir, name);
        return -1;
    }
    return afile_open(a, path, err, errlen);
}

int sweep_def_save(const sweep_def *d, const char *dir, char *err, size_t errlen)
{
    char runs[RIPPLES_PATH_MAX + 8];
    snprintf(runs, sizeof runs, "%s/runs", dir);
    if (fs_mkdir_parents(runs, err, errlen) != 0 || fs_mkdir(dir, err, errlen) != 0 ||
        fs_mkdir(runs, err, errlen) != 0)
        return -1;
    afile a;
    if (open_in(&a, dir, "base.ini", err, errlen) != 0)
        return -1;
    fprintf(a.f, "# ripples %s sweep: the base parameters of every run (sweep.ini adds the axes)\n",
             RIPPLES_VERSION);
    fprintf(a.f, "[params]\n");
    sweep_base_write(a.f, &d->base);
    if (afile_commit(&a, err, errlen) != 0)
        return -1;

    if (open_in(&a, dir, "manifest.csv", err, errlen) != 0)
        return -1;
    fprintf(a.f, "index,folder");
    for (int ax = 0; ax < d->naxes; ax++)
        fprintf(a.f, ",%s", d->axes[ax].key);
    fprintf(a.f, ",seed\n");
    int digit[SWEEP_MAX_AXES];
    ripples_params p;
    for (long i = 0; i < d->nruns; i++) {
        if (sweep_run_params(d, i, &p, digit, err, errlen) != 0) {
            afile_abort(&a);
            return -1;
        }
        fprintf(a.f, "%ld,runs/%04ld", i, i);
        for (int ax = 0; ax < d->naxes; ax++)
            fprintf(a.f, ",%s", d->axes[ax].vals[digit[ax]]);
        fprintf(a.f, ",%llu\n", (unsigned long long)p.seed);
    }
    if (afile_commit(&a, err, errlen) != 0)
        return -1;

    /* the definition last: a folder with sweep.ini has its other files too */
    if (open_in(&a, dir, "sweep.ini", err, errlen) != 0)
        return -1;
    fprintf(a.f, "# ripples %s sweep definition (%ld runs).  A rerun into this folder must\n"
             "# give the same definition; docs/sweeps.md.  Do not edit.\n",
             RIPPLES_VERSION, d->nruns);
    sweep_def_write(a.f, d);
    return afile_commit(&a, err, errlen);
}

int sweep_run_path(char *buf, size_t n, const char *dir, long i, const char *suffix)
{
    int len = snprintf(buf, n, "%s/runs/%04ld%s", dir, i, suffix ? suffix : "");
    return len < 0 || (size_t)len >= n ? -1 : 0;
}

int sweep_run_complete(const char *dir, long i)
{
    char path[RIPPLES_PATH_MAX + 32];
    if (sweep_run_path(path, sizeof path - 16, dir, i, NULL) != 0)
        return 0;
    strcat(path, "/summary.ini");
    return fs_exists(path);
}

const char *sweep_status_name(run_status s)
{
    static const char *const names[] = {"pending", "ok", "failed", "blowup", "interrupted"};
    return names[s];
}

/* The first error line of a run's log: the first line starting "ripples: "
 * or "ripples run: " (run.c and main.c print these), warnings skipped (a
 * warning at the start is not why a run failed). */
static void first_error(const char *log, char *buf, size_t n)
{
    buf[0] = '\0';
    for (const char *l = log; l && *l; l = strchr(l, '\n'), l = l ? l + 1 : NULL) {
        if ((strncmp(l, "ripples: ", 9) != 0 && strncmp(l, "ripples run: ", 13) != 0) ||
            strncmp(l, "ripples run: warning: ", 22) == 0)
            continue;
        size_t len = strcspn(l, "\r\n");
        if (len >= n)
            len = n - 1;
        memcpy(buf, l, len);
        buf[len] = '\0';
        return;
    }
}

static char *dup_str(const char *s)
{
    char *d = malloc(strlen(s) + 1);
    if (d)
        strcpy(d, s);
    return d;
}

int sweep_table_col(const sweep_table *t, const char *name)
{
    for (int c = 0; c < t->ncols; c++)
        if (strcmp(t->head[c], name) == 0)
            return c;
    return -1;
}

/* Fills row i of t (cells already allocated as NULLs).  Returns 0 or -1. */
static int collect_row(const sweep_def *d, const char *dir, long i, sweep_table *t, char *err,
                       size_t errlen)
{
    char **row = t->rows[i];
    char cell[RIPPLES_PATH_MAX + 64], path[RIPPLES_PATH_MAX + 64];
    int c = 0;
    ripples_params p;
    if (sweep_run_params(d, i, &p, NULL, err, errlen) != 0)
        return -1;
    snprintf(cell, sizeof cell, "%ld", i);
    row[c++] = dup_str(cell);
    snprintf(cell, sizeof cell, "runs/%04ld", i);
    row[c++] = dup_str(cell);
    for (; c < t->ncols && strcmp(t->head[c], "status") != 0; c++) {
        sweep_format_key(&p, t->head[c], cell, sizeof cell);
        row[c] = dup_str(cell);
    }
    char *summary = NULL, *status = NULL, *log = NULL;
    int code = -1;
    char error[512] = "";
    if (sweep_run_complete(dir, i)) {
        sweep_run_path(path, sizeof path - 16, dir, i, NULL);
        strcat(path, "/summary.ini");
        summary = slurp(path);
        t->status[i] = RS_OK;
        code = 0;
    }
    sweep_run_path(path, sizeof path, dir, i, ".status");
    status = slurp(path);
    if (!summary && status) {
        ini_get(status, "exit", cell, sizeof cell);
        code = atoi(cell);
        t->status[i] = code == 3 ? RS_BLOWUP : code == 130 ? RS_INTERRUPTED : RS_FAILED;

        sweep_run_path(path, sizeof path, dir, i, ".log");
        log = slurp(path);
        if (log)
            first_error(log, error, sizeof error);
        ini_get(status, "signal", cell, sizeof cell);
        if (!error[0] && atoi(cell) > 0)
            snprintf(error, sizeof error, "killed by signal %.32s", cell);
        if (code == 0) { /* it finished once, but its folder is gone (deleted by hand) */
            t->status[i] = RS_PENDING;
            code = -1;
            snprintf(error, sizeof error, "run folder missing; rerun the sweep to redo it");
        }
    }
    row[c++] = dup_str(sweep_status_name(t->status[i]));
    if (code >= 0)
        snprintf(cell, sizeof cell, "%d", code);
    else
        cell[0] = '\0';
    row[c++] = dup_str(cell);
    row[c++] = dup_str(error);
    for (int m = 0; m < NMEAS; m++) {
        if (summary)
            ini_get(summary, MEAS_COLS[m], cell, sizeof cell);
        else
            cell[0] = '\0';
        row[c++] = dup_str(cell);
    }
    if (status)
        ini_get(status, "wall_seconds", cell, sizeof cell);
    else
        cell[0] = '\0';
    row[c++] = dup_str(cell);
    if (summary) {
        ini_get(summary, "t", cell, sizeof cell);
        t->iters_done[i] = atof(cell);
    }
    free(summary);
    free(status);
    free(log);
    for (int k = 0; k < t->ncols; k++)
        if (!row[k]) {
            snprintf(err, errlen, "out of memory for results.csv");
            return -1;
        }
    return 0;
}

int sweep_result_columns(const sweep_def *d, const char **names)
{
    int n = 0;
    names[n++] = "index";
    names[n++] = "folder";
    for (int a = 0; a < d->naxes; a++)
        names[n++] = d->axes[a].key;
    names[n++] = "seed";
    for (int k = 0; k < NPARAM; k++) {
        int swept = 0;
        for (int a = 0; a < d->naxes; a++)
            swept |= strcmp(d->axes[a].key, PARAM_COLS[k]) == 0;
        if (!swept)
            names[n++] = PARAM_COLS[k];
    }
    names[n++] = "status";
    names[n++] = "exit_code";
    names[n++] = "error";
    for (int m = 0; m < NMEAS; m++)
        names[n++] = MEAS_COLS[m];
    names[n++] = "wall_seconds";
    return n;
}

int sweep_collect(const sweep_def *d, const char *dir, sweep_table *t, char *err, size_t errlen)
{
    memset(t, 0, sizeof *t);
    const char *names[SWEEP_MAX_COLUMNS];
    const int n = sweep_result_columns(d, names);
    t->ncols = n;
    t->head = calloc((size_t)n, sizeof *t->head);
    t->rows = calloc((size_t)d->nruns, sizeof *t->rows);
    t->status = calloc((size_t)d->nruns, sizeof *t->status);
    t->iters_done = calloc((size_t)d->nruns, sizeof *t->iters_done);
    int rc = t->head && t->rows && t->status && t->iters_done ? 0 : -1;
    for (int c = 0; rc == 0 && c < n; c++)
        rc = (t->head[c] = dup_str(names[c])) ? 0 : -1;
    if (rc != 0)
        snprintf(err, errlen, "out of memory for results.csv");
    for (long i = 0; rc == 0 && i < d->nruns; i++) {
        t->nrows = i + 1;
        t->rows[i] = calloc((size_t)n, sizeof **t->rows);
        if (!t->rows[i]) {
            snprintf(err, errlen, "out of memory for results.csv");
            rc = -1;
        } else {
            rc = collect_row(d, dir, i, t, err, errlen);
        }
    }
    if (rc != 0)
        sweep_table_free(t);
    return rc;
}

/* Writes one CSV cell, quoted when it holds a comma, a quote or a line break. */
static void csv_cell(FILE *f, const char *s)
{
    if (!strpbrk(s, ",\"\r\n")) {
        fputs(s, f);
        return;
    }
    fputc('"', f);
    for (; *s; s++) {
        if (*s == '"')
            fputc('"', f);
        fputc(*s == '\r' || *s == '\n' ? ' ' : *s, f);
    }
    fputc('"', f);
}

int sweep_table_write(const sweep_table *t, const char *path, char *err, size_t errlen)
{
    afile a;
    if (afile_open(&a, path, err, errlen) != 0)
        return -1;
    for (int c = 0; c < t->ncols; c++) {
        if (c)
            fputc(',', a.f);
        csv_cell(a.f, t->head[c]);
    }
    fputc('\n', a.f);
    for (long i = 0; i < t->nrows; i++) {
        for (int c = 0; c < t->ncols; c++) {
            if (c)
                fputc(',', a.f);
            csv_cell(a.f, t->rows[i][c]);
        }
        fputc('\n', a.f);
    }
    return afile_commit(&a, err, errlen);
}

void sweep_table_free(sweep_table *t)
{
    for (long i = 0; t->rows && i < t->nrows; i++) {
        for (int c = 0; t->rows[i] && c < t->ncols; c++)
            free(t->rows[i][c]);
        free(t->rows[i]);
    }
    for (int c = 0; t->head && c < t->ncols; c++)
        free(t->head[c]);
    free(t->rows);
    free(t->head);
    free(t->status);
    free(t->iters_done);
    memset(t, 0, sizeof *t);
}
