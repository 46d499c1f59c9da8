/* timer.h - a monotonic wall clock in seconds (STREAM's advice: never
 * gettimeofday), and the process's CPU time. */
#ifndef RIPPLES_TIMER_H
#define RIPPLES_TIMER_H

#include <sys/resource.h>
#include <time.h>

static inline double wall_seconds(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

/* The CPU time of the whole process so far, every thread's, in seconds:
 * user in *user, system in *sys (either may be NULL); both 0 when the
 * system does not say. */
static inline void process_cpu_seconds(double *user, double *sys)
{
    struct rusage ru;
    const int ok = getrusage(RUSAGE_SELF, &ru) == 0;
    if (user)
        *user = ok ? (double)ru.ru_utime.tv_sec + 1e-6 * (double)ru.ru_utime.tv_usec : 0.0;
    if (sys)
        *sys = ok ? (double)ru.ru_stime.tv_sec + 1e-6 * (double)ru.ru_stime.tv_usec : 0.0;
}

#endif
