/* ensemble.h - statistics over ensembles of runs that differ only in their
 * seed: the comparison behind tests/test_stats.c and `ripples bench --accuracy`.
 *
 * A *member* is one run of a parameter set; it is sampled at ENS_NTIME evenly
 * spaced times and measured at its end.  Two ensembles are compared
 * observable by observable through z = (mean_b - mean_a) / sqrt(se_a^2 + se_b^2),
 * se the standard error of the mean over the members (seeds independent).
 */
#ifndef RIPPLES_ENSEMBLE_H
#define RIPPLES_ENSEMBLE_H

#include "lattice.h"
#include "params.h"

#define ENS_NTIME 4

/* What one member measured.  Observables a run cannot define are NAN (sigma
 * when no ripple is found, defects without a defect counter). */
typedef struct {
    double relief[ENS_NTIME], hmax[ENS_NTIME]; /* at t = iters * (i+1) / ENS_NTIME */
    double topples_per_iter;   /* over the whole run (0 for NO) */
    double wavenumber;         /* ens_mean_wavenumber at the end */
    double wavelength;         /* analysis_wavelength at the end */
    double sigma;              /* analysis_sigma mean at the end, prominence rough/2 */
    double defects;            /* defect density at the end (hook), else NAN */
    double mass_drift;         /* |mass(end) - mass(0)| / (W*H) */
    double seconds;            /* wall time of the sim_advance calls alone */
    double iters_done;         /* iterations the advances did */
} ens_obs;

/* Defect density of a dense row-major W x H height field (kinks and
 * antikinks per cell): the hook for the crests module; ctx is passed through. */
typedef double (*ens_defect_fn)(const double *h, int W, int H, void *ctx);

/* Runs one member of *p (p->iters iterations from the seed's noise) and fills
 * *o.  If `spectrum` is non-NULL it receives the final row-averaged power
 * spectrum normalised to sum 1 over k = 1 .. W/2 (W/2 + 1 doubles, [0] = 0).
 * `defects` may be NULL.  Returns 0, or -1 with the reason in err (a failed
 * init or a blow-up). */
int ens_member(const ripples_params *p, ens_obs *o, double *spectrum, ens_defect_fn defects,
               void *ctx, char *err, size_t errlen);

/* Power-weighted mean wavenumber (cycles per lattice width, k >= 1) of the
 * row-averaged power spectrum along x, by direct DFT: a continuous measure of
 * the ripple wavelength W / k that does not jump between bins. */
double ens_mean_wavenumber(const lattice *L);

/* Mean and standard error of the mean of the finite ones among n values
 * v[0], v[stride], ...; NAN for both when fewer than 2 are finite. */
void ens_mean_se(const double *v, int n, int stride, double *mean, double *se);

/* z of b against a: (mb - ma) / sqrt(sa^2 + sb^2); 0 when both se are 0 and
 * the means agree, NAN when any input is NAN. */
double ens_z(double ma, double sa, double mb, double sb);

#endif
