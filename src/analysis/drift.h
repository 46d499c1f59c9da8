/* drift.h - the drift of the ripple pattern between two snapshots, from
 * their cross-correlation (analysis library).  Conventions as in crests.h:
 * dense row-major W x H doubles, wind along +x, periodic in x and y.
 */
#ifndef RIPPLES_DRIFT_H
#define RIPPLES_DRIFT_H

/* Drift along x of h2 relative to h1 (> 0: downwind, h2(x) ~ h1(x - shift)).
 * The row-wise circular cross-correlations c(s) = sum_x a(x) b(x + s) of the
 * mean-removed rows are summed over rows (GSL real FFT), and the s of largest
 * sum with |s| <= max_shift (minimum image) is refined to sub-cell by a
 * parabola through it and its neighbours.  A ripple pattern of wavelength
 * lambda correlates almost as well with itself shifted by lambda, so a drift
 * of more than lambda / 2 between snapshots is ambiguous: pattern_shift
 * searches |s| <= lambda / 2 with lambda the dominant wavelength of the
 * summed cross-spectrum (W / k at its largest |C_k|, k >= 1); snapshots must
 * be close enough in time that the pattern drifts less than that.
 * pattern_shift_max takes the window itself (max_shift >= W / 2: the whole
 * row).  *quality (may be NULL) is the peak correlation normalised by the
 * rows' norms, in [-1, 1]: near 1 when h2 is a shifted h1.  Needs W >= 3,
 * H >= 1, max_shift >= 1.  Returns 0, or -1 (bad arguments, a flat input, no
 * memory; *shift is then 0).  Speed = shift / (t2 - t1). */
int pattern_shift(const double *h1, const double *h2, int W, int H, double *shift,
                  double *quality);
int pattern_shift_max(const double *h1, const double *h2, int W, int H, double max_shift,
                      double *shift, double *quality);

/* pattern_shift, and analysis_spectrum_x of h2 (analysis.h) into power
 * (W / 2 + 1 doubles) from the same row transforms, bit for bit, for a
 * caller that wants both (the sampler: the drift and the wavelength).
 * *power_ok: 1 when power is complete (also when the shift fails on a flat
 * input), 0 when it is not (bad arguments, no memory).  Unlike the two
 * above it leaves GSL's error handler alone, so that threads may call it at
 * once: the caller keeps the handler off (gsl_set_error_handler_off; the
 * sampler does, for the run). */
int pattern_shift_spectrum(const double *h1, const double *h2, int W, int H, double *shift,
                           double *quality, double *power, int *power_ok);

#endif
