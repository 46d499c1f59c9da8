/* bench_common.c - the summary of repeated timings that every part of
 * `ripples bench` uses (contract in bench_common.h). */
#include "bench_common.h"

#include <stdlib.h>

/* Orders doubles ascending, for qsort. */
static int cmp_double(const void *a, const void *b)
{
    const double x = *(const double *)a, y = *(const double *)b;
    return (x > y) - (x < y);
}

/* Contract in bench_common.h. */
void bench_median(double *v, int n, double *med, double *min, double *max)
{
    qsort(v, (size_t)n, sizeof *v, cmp_double);
    if (min)
        *min = v[0];
    if (max)
        *max = v[n - 1];
    if (med)
        *med = n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}
