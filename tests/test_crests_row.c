/* test_crests_row.c - the per-row crest finder's pre-filter and SSE2
 * smoothing (analysis.c crests_all) against the plain scan: analysis.c
 * compiled a second time here with ANALYSIS_PLAIN_SCAN = 1 and its public
 * names renamed is the reference, which tests every cell with the full crest
 * test and smooths cell by cell.  Crest cells, sigma and density must be the
 * same to the last bit. */
#include "analysis.h"
#include "harness.h"

#include <math.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>

/* the reference: analysis.c with the plain scan, under other names (its own
 * #include "analysis.h" is skipped by the include guard) */
#define ANALYSIS_PLAIN_SCAN 1
#define analysis_spectrum_x ref_analysis_spectrum_x
#define analysis_coherence ref_analysis_coherence
#define analysis_wavelength ref_analysis_wavelength
#define analysis_wavelength_of ref_analysis_wavelength_of
#define analysis_crests_row_into ref_analysis_crests_row_into
#define analysis_crests_row ref_analysis_crests_row
#define analysis_sigma_density ref_analysis_sigma_density
#define analysis_sigma ref_analysis_sigma
#define analysis_crest_density ref_analysis_crest_density
int ref_analysis_spectrum_x(const double *h, int W, int H, double *power);
double ref_analysis_coherence(const double *h, int W, int H, int lag);
double ref_analysis_wavelength(const double *h, int W, int H, double *kpeak);
double ref_analysis_wavelength_of(const double *p, const double *h, int W, int H, double *kpeak);
int ref_analysis_crests_row_into(const double *row, int W, double min_prominence, int *xs,
                                 double *scratch);
int ref_analysis_crests_row(const double *row, int W, double min_prominence, int *xs, int max);
int ref_analysis_sigma_density(const double *h, int W, int H, double min_prominence,
                               double *mean, double *sd, int *nripples, double *density);
int ref_analysis_sigma(const double *h, int W, int H, double min_prominence, double *mean,
                       double *sd, int *nripples);
double ref_analysis_crest_density(const double *h, int W, int H, double min_prominence);
#include "../src/analysis/analysis.c"
#undef analysis_spectrum_x
#undef analysis_coherence
#undef analysis_wavelength
#undef analysis_wavelength_of
#undef analysis_crests_row_into
#undef analysis_crests_row
#undef analysis_sigma_density
#undef analysis_sigma
#undef analysis_crest_density

/* Row y of a surface of kind k: 0 ripples plus noise, 1 the same rounded to
 * a coarse grid (plateaus, level steps, equal neighbours across the seam),
 * 2 white noise, 3 a constant row, 4 ripples with NaN and infinite cells. */
static void fill(double *h, int W, int H, int kind, double lam, double a, uint64_t *s)
{
    const double pi = acos(-1.0);
    for (int y = 0; y < H; y++)
        for (int x = 0; x < W; x++) {
            const double ph = 2 * pi * (x + 0.2 * lam * sin(2 * pi * y / H)) / lam;
            double v = sin(ph) + 0.4 * sin(3.7 * ph + y * 0.31) + a * (test_rand_unif(s) - 0.5);
            if (kind == 1)
                v = floor(v * 4.0) / 4.0;
            else if (kind == 2)
                v = test_rand_unif(s);
            else if (kind == 3)
                v = 1.5;
            else if (kind == 4 && test_rand_next(s) % 23 == 0)
                v = test_rand_next(s) % 3 == 0 ? NAN : test_rand_next(s) % 2 ? HUGE_VAL : -HUGE_VAL;
            h[(size_t)y * W + x] = v;
        }
}

static int same_bits(double a, double b)
{
    return memcmp(&a, &b, sizeof a) == 0;
}

/* Random surfaces from 3 cells wide (no inner cell but one) to 700, every
 * kind above, prominences from 0 to past the relief (on the grid of the
 * coarse rows for kind 1). */
static void test_filtered_equals_plain_scan(test_ctx *t)
{
    uint64_t s = 0x2545f4914f6cdd1du;
    const int widths[] = {3, 4, 5, 6, 7, 8, 9, 12, 13, 31, 64, 150, 151, 257, 700};
    int rows = 0, with_crests = 0, sigmas = 0;
    for (size_t k = 0; k < sizeof widths / sizeof *widths; k++)
        for (int rep = 0; rep < 15; rep++) {
            const int W = widths[k], H = 1 + (int)(test_rand_next(&s) % 40), kind = rep % 5;
            double *h = malloc((size_t)W * H * sizeof *h);
            int *xa = malloc(((size_t)W / 2 + 1) * sizeof *xa);
            int *xb = malloc(((size_t)W / 2 + 1) * sizeof *xb);
            double *sc = malloc((size_t)W * sizeof *sc);
            if (!h || !xa || !xb || !sc) {
                CHECK(t, h && xa && xb && sc);
                free(h), free(xa), free(xb), free(sc);
                return;
            }
            fill(h, W, H, kind, 2.5 + test_rand_unif(&s) * 30, (rep / 5) * 0.5, &s);
            /* kind 1's smoothed rows lie on a grid of 1/16, and so do these
             * prominences: peaks exactly min_prom above a cell, the ties
             * where > and >= part */
            const double prom = rep % 3 == 0 ? 0.0
                                : kind == 1  ? (double)(1 + test_rand_next(&s) % 24) / 16.0
                                             : test_rand_unif(&s) * 2.5;
            for (int y = 0; y < H; y++) {
                const double *row = h + (size_t)y * W;
                const int na = analysis_crests_row_into(row, W, prom, xa, sc);
                const int nb = ref_analysis_crests_row_into(row, W, prom, xb, sc);
                CHECK(t, na == nb);
                if (na == nb && na > 0) {
                    CHECK(t, memcmp(xa, xb, (size_t)na * sizeof *xa) == 0);
                    with_crests++;
                }
                rows++;
            }
            double ma, sa, da, mb, sb, db;
            int ra_n, rb_n;
            const int ra = analysis_sigma_density(h, W, H, prom, &ma, &sa, &ra_n, &da);
            const int rb = ref_analysis_sigma_density(h, W, H, prom, &mb, &sb, &rb_n, &db);
            CHECK(t, ra == rb && ra_n == rb_n);
            CHECK(t, same_bits(ma, mb) && same_bits(sa, sb) && same_bits(da, db));
            sigmas += ra == 0;
            CHECK(t, same_bits(analysis_crest_density(h, W, H, prom),
                               ref_analysis_crest_density(h, W, H, prom)));
            free(h), free(xa), free(xb), free(sc);
        }
    /* the comparison covered rows with crests, and sigmas of real ripples */
    CHECK(t, rows > 2000);
    CHECK(t, with_crests > 500);
    CHECK(t, sigmas > 50);
}

/* Bad arguments: -1, as analysis_crests_row. */
static void test_into_bad_arguments(test_ctx *t)
{
    double row[3] = {0, 1, 0}, sc[3];
    int xs[2];
    CHECK(t, analysis_crests_row_into(row, 3, 0.1, xs, sc) == 1 && xs[0] == 1);
    CHECK(t, analysis_crests_row_into(NULL, 3, 0.1, xs, sc) == -1);
    CHECK(t, analysis_crests_row_into(row, 2, 0.1, xs, sc) == -1);
    CHECK(t, analysis_crests_row_into(row, 3, 0.1, NULL, sc) == -1);
    CHECK(t, analysis_crests_row_into(row, 3, 0.1, xs, NULL) == -1);
}

static const test_case cases[] = {
    {"filtered_equals_plain_scan", test_filtered_equals_plain_scan},
    {"into_bad_arguments", test_into_bad_arguments},
};

int main(int argc, char **argv)
{
    return test_run_all(cases, (int)(sizeof cases / sizeof *cases), argc > 1 ? argv[1] : NULL);
}
