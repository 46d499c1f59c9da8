/* drift.c - the shift of the ripple pattern between two snapshots, from
 * their cross-correlation along x (contracts in drift.h;
 * definitions in docs/observables.md). */
#include "drift.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

#include <gsl/gsl_errno.h>
#include <gsl/gsl_fft_halfcomplex.h>
#include <gsl/gsl_fft_real.h>

#include "periodic.h"

/* ---- pattern drift -------------------------------------------------------- */

/* Every entry point; max_shift < 0: half the dominant wavelength.  power
 * (W / 2 + 1 doubles, or NULL): gets analysis_spectrum_x of h2 from the same
 * row transforms, *power_ok 1 once it is complete (also when the drift then
 * fails on a flat input).  With own_handler it turns GSL's error handler off
 * for the call (GSL's default aborts), else the caller has. */
static int shift_core(const double *h1, const double *h2, int W, int H, double max_shift,
                      double *shift, double *quality, double *power, int *power_ok,
                      int own_handler)
{
    if (power_ok)
        *power_ok = 0;
    if (shift)
        *shift = 0.0;
    if (quality)
        *quality = 0.0;
    if (!h1 || !h2 || !shift || W < 3 || H < 1 || !(max_shift < 0 || max_shift >= 1))
        return -1;
    double *a = malloc((size_t)W * sizeof *a), *b = malloc((size_t)W * sizeof *b);
    double *c = calloc((size_t)W, sizeof *c);
    gsl_fft_real_wavetable *wt = gsl_fft_real_wavetable_alloc((size_t)W);
    gsl_fft_halfcomplex_wavetable *hwt = gsl_fft_halfcomplex_wavetable_alloc((size_t)W);
    gsl_fft_real_workspace *ws = gsl_fft_real_workspace_alloc((size_t)W);
    gsl_error_handler_t *old = own_handler ? gsl_set_error_handler_off() : NULL;
    int rc = -1;
    double n1 = 0, n2 = 0;
    if (!a || !b || !c || !wt || !hwt || !ws)
        goto done;
    const int nk = W / 2 + 1;
    if (power)
        for (int k = 0; k < nk; k++)
            power[k] = 0.0;
    for (int y = 0; y < H; y++) {
        const double *r1 = h1 + (size_t)y * (size_t)W, *r2 = h2 + (size_t)y * (size_t)W;
        double m1 = 0, m2 = 0;
        for (int x = 0; x < W; x++)
            m1 += r1[x], m2 += r2[x];
        m1 /= W, m2 /= W;
        for (int x = 0; x < W; x++) {
            a[x] = r1[x] - m1, b[x] = r2[x] - m2;
            n1 += a[x] * a[x], n2 += b[x] * b[x];
        }
        if (gsl_fft_real_transform(a, 1, (size_t)W, wt, ws) != GSL_SUCCESS ||
            gsl_fft_real_transform(b, 1, (size_t)W, wt, ws) != GSL_SUCCESS)
            goto done;
        /* conj(A_k) B_k in GSL's half-complex layout (see analysis.c) */
        c[0] += a[0] * b[0];
        for (int k = 1; 2 * k < W; k++) {
            const double ar = a[2 * k - 1], ai = a[2 * k], br = b[2 * k - 1], bi = b[2 * k];
            c[2 * k - 1] += ar * br + ai * bi;
            c[2 * k] += ar * bi - ai * br;
        }
        if (W % 2 == 0)
            c[W - 1] += a[W - 1] * b[W - 1];
        if (power) { /* analysis_spectrum_x's sums: b is its buf, the same row's */
            power[0] += b[0] * b[0];
            for (int k = 1; k < nk; k++) {
                if (2 * k == W) {
                    power[k] += b[W - 1] * b[W - 1];
                } else {
                    const double re = b[2 * k - 1], im = b[2 * k];
                    power[k] += re * re + im * im;
                }
            }
        }
    }
    if (power) {
        const double norm = 1.0 / ((double)W * (double)W * (double)H);
        for (int k = 0; k < nk; k++)
            power[k] *= norm;
        *power_ok = 1;
    }
    if (!(n1 > 1e-300 && n2 > 1e-300))
        goto done;
    if (max_shift < 0) { /* half the wavelength of the largest |C_k| */
        int k0 = 1;
        double p0 = -1;
        for (int k = 1; 2 * k <= W; k++) {
            const double p = 2 * k == W ? fabs(c[W - 1]) : hypot(c[2 * k - 1], c[2 * k]);
            if (p > p0)
                p0 = p, k0 = k;
        }
        max_shift = 0.5 * W / k0;
        max_shift = max_shift < 1 ? 1 : max_shift;
    }
    /* c(s) = sum over rows and x of a(x) b(x + s) (GSL's inverse divides by W) */
    if (gsl_fft_halfcomplex_inverse(c, 1, (size_t)W, hwt, ws) != GSL_SUCCESS)
        goto done;
    int s0 = 0;
    for (int s = 1; s < W; s++)
        if (abs(mimg(s, W)) <= max_shift && c[s] > c[s0])
            s0 = s;
    const double cm = c[wrap(s0 - 1, W)], cc = c[s0], cp = c[wrap(s0 + 1, W)];
    const double den = cm - 2.0 * cc + cp;
    double d = den < 0 ? 0.5 * (cm - cp) / den : 0.0;
    d = d > 0.5 ? 0.5 : d < -0.5 ? -0.5 : d;
    *shift = mimg(s0, W) + d;
    if (quality) { /* the parabola's vertex value */
        const double q = (cc - 0.25 * (cm - cp) * d) / sqrt(n1 * n2);
        *quality = q > 1 ? 1 : q;
    }
    rc = 0;
done:
    if (own_handler)
        gsl_set_error_handler(old);
    gsl_fft_real_workspace_free(ws);
    gsl_fft_halfcomplex_wavetable_free(hwt);
    gsl_fft_real_wavetable_free(wt);
    free(a);
    free(b);
    free(c);
    return rc;
}

int pattern_shift(const double *h1, const double *h2, int W, int H, double *shift,
                  double *quality)
{
    return shift_core(h1, h2, W, H, -1.0, shift, quality, NULL, NULL, 1);
}

int pattern_shift_spectrum(const double *h1, const double *h2, int W, int H, double *shift,
                           double *quality, double *power, int *power_ok)
{
    *power_ok = 0;
    return power ? shift_core(h1, h2, W, H, -1.0, shift, quality, power, power_ok, 0) : -1;
}

int pattern_shift_max(const double *h1, const double *h2, int W, int H, double max_shift,
                      double *shift, double *quality)
{
    return shift_core(h1, h2, W, H, max_shift < 0 ? 0 : max_shift, shift, quality, NULL, NULL,
                      1);
}
