/* bench_load.c - the busy rows of `ripples bench`: a process that keeps one
 * core busy while a case is timed (contract in bench_common.h). */
#define _GNU_SOURCE /* sched_setaffinity, CPU_SET */
#include "bench_common.h"

#include <errno.h>
#include <sched.h>
#include <signal.h>
#include <sys/prctl.h>
#include <sys/types.h>
#include <sys/wait.h>
#include <unistd.h>

long bench_load_start(int cpu)
{
    const pid_t parent = getpid();
    const pid_t pid = fork();
    if (pid != 0)
        return pid > 0 ? (long)pid : -1;
    /* the child: killed with its parent too (an interrupted bench leaves
     * no spinning process behind), pinned to `cpu` where the machine lets
     * it, it spins until it is killed; it touches nothing of the parent's
     * (a copy of a multi-threaded process may only make plain system
     * calls, and it makes none after the affinity) */
    (void)prctl(PR_SET_PDEATHSIG, SIGKILL);
    if (getppid() != parent) /* the parent died before the line above */
        _exit(0);
    cpu_set_t set;
    CPU_ZERO(&set);
    CPU_SET(cpu, &set);
    (void)sched_setaffinity(0, sizeof set, &set);
    for (volatile unsigned long spin = 0;; spin++)
        ;
}

void bench_load_stop(long pid)
{
    if (pid <= 0)
        return;
    kill((pid_t)pid, SIGKILL);
    while (waitpid((pid_t)pid, NULL, 0) < 0 && errno == EINTR)
        ;
}
