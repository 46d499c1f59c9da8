/* sweep_sched.c - the scheduler of `ripples sweep`: each run a child process
 * executing this same binary as `ripples run`, at most --jobs at once, with
 * progress and Ctrl-C (contracts in sweep_sched.h; docs/sweeps.md). */
/* realpath() is an XSI interface: _POSIX_C_SOURCE alone does not declare it. */
#ifndef _XOPEN_SOURCE
#define _XOPEN_SOURCE 700
#endif

#include "sweep_sched.h"

#include <errno.h>
#include <fcntl.h>
#include <signal.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/types.h>
#include <sys/wait.h>
#include <time.h>
#include <unistd.h>
#ifdef __linux__
#include <sys/prctl.h>
#endif
#ifdef _OPENMP
#include <omp.h>
#endif

#include "fsutil.h"
#include "run.h"
#include "timer.h"

/* Set by the SIGINT/SIGTERM handler (the signal number), read by the
 * scheduler loop: the one piece of mutable file-scope state, as in run.c. */
static volatile sig_atomic_t sweep_signal = 0;

/* The first signal asks for a clean stop; the handler then steps aside so a
 * second one kills the sweep (its children get SIGTERM through PDEATHSIG). */
static void on_signal(int sig)
{
    sweep_signal = sig;
    signal(sig, SIG_DFL);
}

/* One child run in flight. */
typedef struct {
    pid_t pid;
    long index;
    double t0;
} child;

/* The binary to execute: /proc/self/exe, else argv0 (searched in PATH when it
 * has no slash). */
void sweep_find_exe(char *buf, size_t n, const char *argv0)
{
    ssize_t len = readlink("/proc/self/exe", buf, n - 1);
    if (len > 0) {
        buf[len] = '\0';
        return;
    }
    if (strchr(argv0, '/') && realpath(argv0, buf))
        return;
    snprintf(buf, n, "%s", argv0);
}

/* Starts run i as `ripples run --config DIR/base.ini --set K=V... --out
 * DIR/runs/NNNN --quiet --force [--threads T]`, output to DIR/runs/NNNN.log,
 * in its own process group (Ctrl-C reaches the sweep only, which forwards it
 * once).  Returns the pid, or -1 with a message. */
static pid_t launch(const launcher *L, long i, char *err, size_t errlen)
{
    enum { MAXARG = 2 * SWEEP_MAX_AXES + 16 };
    char sets[SWEEP_MAX_AXES + 1][RIPPLES_PATH_MAX + 48];
    char base[RIPPLES_PATH_MAX + 16], out[RIPPLES_PATH_MAX + 16], log[RIPPLES_PATH_MAX + 16];
    char status[RIPPLES_PATH_MAX + 16], threads[16];
    const char *args[MAXARG];
    int n = 0, digit[SWEEP_MAX_AXES];
    ripples_params p;
    if (sweep_run_params(L->d, i, &p, digit, err, errlen) != 0)
        return -1;
    snprintf(base, sizeof base, "%s/base.ini", L->dir);
    if (sweep_run_path(out, sizeof out, L->dir, i, NULL) != 0 ||
        sweep_run_path(log, sizeof log, L->dir, i, ".log") != 0 ||
        sweep_run_path(status, sizeof status, L->dir, i, ".status") != 0) {
        snprintf(err, errlen, "path too long under %s", L->dir);
        return -1;
    }
    args[n++] = L->exe;
    args[n++] = "run";
    args[n++] = "--config";
    args[n++] = base;
    for (int a = 0; a < L->d->naxes; a++) {
        snprintf(sets[a], sizeof sets[a], "%s=%s", L->d->axes[a].key, L->d->axes[a].vals[digit[a]]);
        args[n++] = "--set";
        args[n++] = sets[a];
    }
    snprintf(sets[L->d->naxes], sizeof sets[0], "seed=%llu", (unsigned long long)p.seed);
    args[n++] = "--set";
    args[n++] = sets[L->d->naxes];
    args[n++] = "--out";
    args[n++] = out;
    args[n++] = "--quiet";
    args[n++] = "--force";  /* only unfinished runs get here: this clears a stale .part */
    if (L->threads > 0) {
        snprintf(threads, sizeof threads, "%d", L->threads);
        args[n++] = "--threads";
        args[n++] = threads;
    }
    args[n] = NULL;

    remove(status);  /* a status left by an earlier try would describe the wrong run */
    int fd = open(log, O_WRONLY | O_CREAT | O_TRUNC, 0666);
    if (fd < 0) {
        snprintf(err, errlen, "cannot create %s: %s", log, strerror(errno));
        return -1;
    }
    fflush(NULL);
    /* SIGINT/SIGTERM held back across the fork: one arriving in between is
     * neither swallowed by the child's copy of the sweep's handler nor lost
     * (it is delivered, with the default action, once the child unblocks) */
    sigset_t hold, old;
    sigemptyset(&hold);
    sigaddset(&hold, SIGINT);
    sigaddset(&hold, SIGTERM);
    sigprocmask(SIG_BLOCK, &hold, &old);
    const pid_t parent = getpid();
    pid_t pid = fork();
    if (pid < 0) {
        sigprocmask(SIG_SETMASK, &old, NULL);
        snprintf(err, errlen, "cannot start a run: fork: %s", strerror(errno));
        close(fd);
        return -1;
    }
    if (pid == 0) {
        setpgid(0, 0);
#ifdef __linux__
        prctl(PR_SET_PDEATHSIG, SIGTERM);  /* a killed sweep takes its runs along */
        if (getppid() != parent)           /* it died before the line above */
            _exit(130);
#else
        (void)parent;
#endif
        int null = open("/dev/null", O_RDONLY);
        if (null >= 0)
            dup2(null, STDIN_FILENO);
        dup2(fd, STDOUT_FILENO);
        dup2(fd, STDERR_FILENO);
        signal(SIGINT, SIG_DFL);
        signal(SIGTERM, SIG_DFL);
        sigprocmask(SIG_SETMASK, &old, NULL);
        /* the running image itself, not its path: a binary rebuilt or deleted
         * during the sweep must not change or break the remaining runs */
        execv("/proc/self/exe", (char *const *)args);
        if (strchr(L->exe, '/'))
            execv(L->exe, (char *const *)args);
        else
            execvp(L->exe, (char *const *)args);
        dprintf(STDERR_FILENO, "ripples: cannot execute %s: %s\n", L->exe, strerror(errno));
        _exit(127);
    }
    close(fd);
    setpgid(pid, pid);  /* also from here, so a signal right after fork finds the group */
    sigprocmask(SIG_SETMASK, &old, NULL);
    return pid;
}

/* Records how run i ended in DIR/runs/NNNN.status.  Returns the exit code
 * (128 + signal for a killed child; 130, interrupted, for a child killed by
 * the SIGINT/SIGTERM the sweep forwarded before its own handler was up). */
static int record_exit(const launcher *L, long i, int wstatus, double wall, int forwarded)
{
    int code = 1, sig = 0;
    if (WIFEXITED(wstatus))
        code = WEXITSTATUS(wstatus);
    else if (WIFSIGNALED(wstatus)) {
        sig = WTERMSIG(wstatus);
        code = forwarded && (sig == SIGINT || sig == SIGTERM) ? EXIT_INTERRUPTED : 128 + sig;
    }
    char path[RIPPLES_PATH_MAX + 16], err[RIPPLES_PATH_MAX + 128];
    afile a;
    sweep_run_path(path, sizeof path, L->dir, i, ".status");
    if (afile_open(&a, path, err, sizeof err) == 0) {
        fprintf(a.f, "[status]\nexit = %d\nsignal = %d\nwall_seconds = %.3f\nthreads = %d\n", code, sig, wall,
                L->threads);
        if (afile_commit(&a, err, sizeof err) != 0)
            fprintf(stderr, "ripples sweep: %s\n", err);
    } else {
        fprintf(stderr, "ripples sweep: %s\n", err);
    }
    return code;
}

static void show_progress(const tally *t, int running, long pending, double t0)
{
    const double el = wall_seconds() - t0;
    const long left = pending - t->done;
    char eta[32] = "--";
    if (t->done > 0 && left > 0) {
        double s = el / (double)t->done * (double)left;
        snprintf(eta, sizeof eta, "%dm%02ds", (int)(s / 60), (int)s % 60);
    } else if (left == 0) {
        snprintf(eta, sizeof eta, "0s");
    }
    fprintf(stderr, "\r[sweep] %ld/%ld done", t->skipped + t->done, t->total);
    if (t->skipped)
        fprintf(stderr, " (%ld before)", t->skipped);
    fprintf(stderr, ", %ld failed, %d running, ETA %s   ", t->failed, running, eta);
    fflush(stderr);
}

/* Runs the runs in todo[0..ntodo) with at most `jobs` at once; stops
 * launching on SIGINT/SIGTERM, forwards it to the children and waits for
 * them.  Failures are reported on stderr as they happen. */
void sweep_schedule(const launcher *L, const long *todo, long ntodo, int jobs, int progress,
                     tally *t)
{
    child *slots = calloc((size_t)jobs, sizeof *slots);
    if (!slots) {
        fprintf(stderr, "ripples sweep: out of memory\n");
        t->fatal = 1;
        return;
    }
    struct sigaction sa, old_int, old_term;
    memset(&sa, 0, sizeof sa);
    sa.sa_handler = on_signal;  /* no SA_RESTART: the sleep below wakes up */
    sigaction(SIGINT, &sa, &old_int);
    sigaction(SIGTERM, &sa, &old_term);
    const double t0 = wall_seconds();
    double last_show = 0;
    long next = 0;
    int running = 0, forwarded = 0;
    char err[2048];
    while (running > 0 || (next < ntodo && !sweep_signal && !t->fatal)) {
        if (sweep_signal && !forwarded) {
            for (int s = 0; s < jobs; s++)
                if (slots[s].pid > 0)
                    kill(slots[s].pid, sweep_signal);
            forwarded = 1;
            t->interrupted = 1;
        }
        if (!sweep_signal && !t->fatal && next < ntodo && running < jobs) {
            int s = 0;
            while (slots[s].pid > 0)
                s++;
            pid_t pid = launch(L, todo[next], err, sizeof err);
            if (pid < 0) {
                fprintf(stderr, "%sripples sweep: %s\n", progress ? "\n" : "", err);
                t->fatal = 1;
                continue;
            }
            slots[s] = (child){pid, todo[next], wall_seconds()};
            next++;
            running++;
            continue;
        }
        int ws;
        pid_t pid = waitpid(-1, &ws, WNOHANG);
        if (pid > 0) {
            for (int s = 0; s < jobs; s++) {
                if (slots[s].pid != pid)
                    continue;
                const int code = record_exit(L, slots[s].index, ws, wall_seconds() - slots[s].t0,
                                             forwarded);
                if (code != 0 && code != EXIT_INTERRUPTED) {
                    t->failed++;
                    fprintf(stderr, "%sripples sweep: run %ld %s (exit %d); see %s/runs/%04ld.log\n",
                            progress ? "\r\033[K" : "", slots[s].index,
                            code == EXIT_BLOWUP ? "blew up" : "failed", code, L->dir,
                            slots[s].index);
                }
                t->last_code = code;
                if (code == EXIT_INTERRUPTED)
                    t->interrupted = 1;
                else
                    t->done++;
                slots[s].pid = 0;
                running--;
            }
        } else if (pid < 0 && errno == ECHILD) {
            break;  /* not ours to wait for any more */
        } else {
            struct timespec nap = {0, 20000000};  /* 20 ms; a signal cuts it short */
            nanosleep(&nap, NULL);
        }
        if (progress && wall_seconds() - last_show > 0.25) {
            show_progress(t, running, ntodo, t0);
            last_show = wall_seconds();
        }
    }
    if (sweep_signal) /* a signal after the last child was reaped still stops the sweep */
        t->interrupted = 1;

    if (progress) {
        show_progress(t, running, ntodo, t0);
        fputc('\n', stderr);
    }
    free(slots);
    sigaction(SIGINT, &old_int, NULL);
    sigaction(SIGTERM, &old_term, NULL);
}

/* Contract in sweep_sched.h. */
int sweep_cores(void)
{
#ifdef _OPENMP
    return omp_get_num_procs();
#else
    long n = sysconf(_SC_NPROCESSORS_ONLN);
    return n > 0 ? (int)n : 1;
#endif
}

/* Picks jobs and threads per run (contract in usage_sweep "scheduling"). */
void sweep_pick_schedule(const sweep_cli *c, const sweep_def *d, long pending, int *jobs,
                          int *threads)
{
    const int nc = sweep_cores();
    double biggest = 0;
    int any_coloured = d->base.scheme == SCHEME_COLOURED;
    for (long i = 0; i < d->nruns; i++) {
        ripples_params p;
        char err[256];
        if (sweep_run_params(d, i, &p, NULL, err, sizeof err) == 0) {
            const double a = (double)p.W * (double)p.H;
            biggest = a > biggest ? a : biggest;
            any_coloured |= p.scheme == SCHEME_COLOURED;
        }
    }
    if (c->jobs && c->threads) {
        *jobs = c->jobs;
        *threads = c->threads;
    } else if (c->jobs) {
        *jobs = c->jobs;
        *threads = nc / c->jobs > 1 ? nc / c->jobs : 1;
    } else if (c->threads) {
        *threads = c->threads;
        *jobs = nc / c->threads > 1 ? nc / c->threads : 1;
    } else if (!any_coloured || biggest <= 512.0 * 512.0 || pending >= nc) {
        *jobs = nc;
        *threads = 1;
    } else {
        *jobs = pending > 0 ? (int)pending : 1;
        *threads = nc / *jobs > 1 ? nc / *jobs : 1;
    }
    if (pending > 0 && *jobs > pending)
        *jobs = (int)pending;
    if (*jobs < 1)
        *jobs = 1;
}
