/* timer.h - a monotonic wall clock in seconds (STREAM's advice: never
 * gettimeofday). */
#ifndef RIPPLES_TIMER_H
#define RIPPLES_TIMER_H

#include <time.h>

static inline double wall_seconds(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

#endif
