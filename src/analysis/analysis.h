/* analysis.h - ripple observables of a height field (first part).
 *
 * Every function takes a dense row-major array h of W x H doubles: row y,
 * column x is h[y * W + x] (the layout of final.npy and lattice_export), wind
 * along +x, periodic in x.  Rows are analysed independently and the results
 * averaged over rows.  No function keeps state between calls; none modifies h.
 * Definitions, exactly as implemented: docs/observables.md.
 */
#ifndef RIPPLES_ANALYSIS_H
#define RIPPLES_ANALYSIS_H

/* Row-averaged power spectrum along x.  For each row the mean is removed and
 * F_k = sum_x h(x) exp(-2 pi i k x / W) is computed with GSL's mixed-radix real
 * FFT (any W); power[k] = mean over rows of |F_k|^2 / W^2 for k = 0 .. W/2
 * (so power[0] is 0 up to round-off, and A cos(2 pi k x / W) gives A^2/4 at k).
 * power must hold W/2 + 1 doubles.  Needs W >= 2, H >= 1, h and power non-NULL.
 * Returns 0, or -1 (bad arguments or out of memory; power is then unspecified). */
int analysis_spectrum_x(const double *h, int W, int H, double *power);

/* Dominant wavelength along x: k0 = argmax of analysis_spectrum_x over
 * k = 1 .. W/2, refined to sub-bin precision by the vertex of the parabola
 * through (k0 - 1, k0, k0 + 1) of log(power) (bins above W/2 mirrored,
 * neighbour powers floored at 1e-12 of the peak, delta clamped to
 * [-1/2, 1/2]; no refinement when k0 = 1, whose neighbour is bin 0).  Sets *kpeak = k (cycles per W; kpeak may be NULL) and
 * returns W / k.  Returns 0 with *kpeak = 0 for a flat surface (peak power
 * <= 1e-24 (1 + mean h^2)) or on bad arguments (W < 2, H < 1, h NULL, no
 * memory). */
double analysis_wavelength(const double *h, int W, int H, double *kpeak);

/* analysis_wavelength of h from its spectrum p (W / 2 + 1 values, as
 * analysis_spectrum_x gives them), for a caller that has the spectrum
 * already (pattern_shift_spectrum): the same result bit for bit. */
double analysis_wavelength_of(const double *p, const double *h, int W, int H, double *kpeak);

/* Cross-wind coherence: the correlation coefficient of h(x, y) and
 * h(x, y + lag) (periodic in y) over the whole lattice, means removed.
 * Ripples transverse to the wind keep their crest over many rows, so it is
 * near 1 for them; cell-scale noise decorrelates within a few rows, so it is
 * near 0 for a rough surface without ripples.  The reproduction table's
 * "ripples present" rule reads it at lag ANALYSIS_COHERENCE_LAG.  Returns 0
 * for a flat surface (no variance) or bad arguments (h NULL, W < 1, H < 2,
 * lag < 1). */
#define ANALYSIS_COHERENCE_LAG 8
double analysis_coherence(const double *h, int W, int H, int lag);

/* Crests of one periodic row of W heights (W >= 3).  The row is smoothed
 * with the periodic [1 2 1]/4 kernel; a crest is a local maximum (a plateau
 * counts once, at its middle) of the smoothed row whose topographic
 * prominence is >= min_prominence: its height minus the higher of the two
 * minima found walking left and right from it until a strictly higher
 * smoothed point (or all the way round the row).  The crest cell reported is
 * the raw row's argmax within one cell of the smoothed maximum (duplicates
 * removed).  Crest cells are written to xs in increasing x, at most max of
 * them.  Returns the number of crests found (possibly more than max, only the
 * first max stored), or -1 on bad arguments (row NULL, W < 3, max < 0, xs
 * NULL with max > 0) or no memory. */
int analysis_crests_row(const double *row, int W, double min_prominence, int *xs, int max);

/* analysis_crests_row into caller's memory, for a caller that scans many
 * rows: all the crests go to xs, which must hold W / 2 + 1 ints (a row has
 * no more), and scratch holds W doubles.  Returns their number, or -1 on
 * bad arguments (a NULL pointer, W < 3). */
int analysis_crests_row_into(const double *row, int W, double min_prominence, int *xs,
                             double *scratch);

/* Aspect ratio sigma = x_s / x_l of every ripple of every row.  For each
 * crest c (analysis_crests_row) the upwind trough is the raw argmin strictly
 * between the previous crest (smaller x, periodic) and c, the downwind trough
 * the raw argmin strictly between c and the next crest (with one crest in the
 * row both are the row's argmin).  Crest and trough positions are refined to
 * sub-cell precision (docs/observables.md: parabola or corner, whichever fits
 * the 5 surrounding cells better); x_s = crest - upwind trough, x_l =
 * downwind trough - crest (periodic distances); ripples with x_s or x_l <= 0
 * are skipped.  *mean and *sd are the mean and sample standard deviation
 * (0 for one ripple) of x_s / x_l; *nripples is how many ripples entered
 * (any of the three out-pointers may be NULL).  Needs W >= 3, H >= 1.
 * Returns 0, or -1 when no ripple was found (outputs then 0) or on bad
 * arguments / no memory. */
int analysis_sigma(const double *h, int W, int H, double min_prominence,
                   double *mean, double *sd, int *nripples);

/* Crest density along x: the mean over rows of the number of crests
 * (analysis_crests_row with min_prominence) divided by W, in ripples per cell.
 * 0 for a flat surface; -1 on bad arguments (W < 3, H < 1, h NULL) or no memory. */
double analysis_crest_density(const double *h, int W, int H, double min_prominence);

/* analysis_sigma and analysis_crest_density in one pass over the rows, for
 * callers that want both (the sampler): the crests of each row are found
 * once.  Sets *density (not NULL) to analysis_crest_density's value, bit for
 * bit, also when no ripple enters sigma; returns analysis_sigma's value. */
int analysis_sigma_density(const double *h, int W, int H, double min_prominence, double *mean,
                           double *sd, int *nripples, double *density);

#endif
