/* periodic.h - index arithmetic on the periodic lattice, shared by the row
 * scans, the crest graph, the defect tracker, the pattern drift and the
 * frames' renderer (analysis layer, internal). */
#ifndef RIPPLES_PERIODIC_H
#define RIPPLES_PERIODIC_H

/* x reduced into [0, n) for any int x. */
static inline int wrap(int x, int n)
{
    x %= n;
    return x < 0 ? x + n : x;
}

/* wrap(x, n) for -n <= x < 2n (a cell's near neighbour, or an offset cell
 * x + k with both below n), without the division. */
static inline int wrap_near(int x, int n)
{
    return x < 0 ? x + n : x >= n ? x - n : x;
}

/* The minimum image of a periodic difference d, in (-n/2, n/2]. */
static inline int mimg(int d, int n)
{
    d = wrap(d, n);
    return 2 * d > n ? d - n : d;
}

#endif
