/* analyze.h - the measurements of analysis.h on a lattice, one "name = value"
 * line each (`ripples analyze`, src/cli/analyze_cmd.c; the library). */
#ifndef RIPPLES_ANALYZE_H
#define RIPPLES_ANALYZE_H

#include <stdio.h>

#include "crests.h"

/* The measurements of one lattice, in the order `ripples analyze` prints
 * them: name, value, and how it is printed (an integer, %.6g or %.17g). */
#define ANALYZE_VALUES_MAX 40
enum { MEASURE_G6 = 0, MEASURE_INT = 1, MEASURE_G17 = 2 };
typedef struct {
    int n;
    const char *name[ANALYZE_VALUES_MAX];  /* static strings */
    double value[ANALYZE_VALUES_MAX];      /* nan where a measurement failed */
    int fmt[ANALYZE_VALUES_MAX];
} analyze_values;

/* Measures the W x H lattice h (row-major, W, H >= 1) into *m: wavelength,
 * density, crests, sigma, relief, crest lines, kinks, ... (docs/observables.md).
 * prominence < 0 picks half the rms roughness.  cs: the crest lines'
 * memory (crests_measure_scratch's s; NULL: their own).  Returns 0, or -1 when
 * out of memory. */
int analyze_measure(const double *h, int W, int H, double prominence, crests_scratch *cs,
                    analyze_values *m);

/* Writes the measurements of the W x H lattice h (row-major) to f as
 * "name = value" lines: wavelength, density, crests, sigma, relief, ...
 * (docs/observables.md).  prominence < 0 picks half the rms roughness; cs
 * as analyze_measure's.  Returns 0, or -1 when out of memory. */
int analyze_write_lattice(FILE *f, const double *h, int W, int H, double prominence,
                          crests_scratch *cs);

/* Fits the hmax column of the series CSV at `series` over t in [t_from, t_to]
 * with a - b exp(-t/c) and a straight line (fit.h) and writes the results to
 * f as "name = value" lines (nan when a fit fails).  Returns 0, or -1 with a
 * message in err when the series cannot be read. */
int analyze_write_fits(FILE *f, const char *series, double t_from, double t_to, char *err,
                       size_t errlen);

#endif
