/* test_analysis.c - the analysis library on surfaces with known answers. */
#include "analysis.h"
#include "harness.h"

#include <stdint.h>
#include <stdlib.h>

static const double PI = 3.14159265358979323846;

/* h(x, y) = A sin(2 pi x / lambda) */
static double *sinusoid(int W, int H, double lambda, double A)
{
    double *h = malloc((size_t)W * (size_t)H * sizeof *h);
    for (int y = 0; y < H; y++)
        for (int x = 0; x < W; x++)
            h[(size_t)y * W + x] = A * sin(2.0 * PI * x / lambda);
    return h;
}

/* periodic sawtooth of amplitude A: rises linearly over `up` cells from a
 * trough at phase 0 to a crest at phase up, falls over `down` cells; plus
 * uniform noise in [0, noise) from a fixed-seed LCG. */
static double *sawtooth(int W, int H, int up, int down, double A, double noise)
{
    double *h = malloc((size_t)W * (size_t)H * sizeof *h);
    uint64_t st = 12345u;
    for (int y = 0; y < H; y++)
        for (int x = 0; x < W; x++) {
            int p = x % (up + down);
            double v = p <= up ? A * p / up : A * (up + down - p) / down;
            st = st * 6364136223846793005u + 1442695040888963407u; /* Knuth MMIX LCG */
            double u = (double)(st >> 11) * (1.0 / 9007199254740992.0);
            h[(size_t)y * W + x] = v + noise * u;
        }
    return h;
}

static void test_sinusoid(test_ctx *t)
{
    const int W = 150, H = 20;
    double *h = sinusoid(W, H, 15.0, 1.0);
    double k = 0;
    CHECK_NEAR(t, analysis_wavelength(h, W, H, &k), 15.0, 0.1);
    CHECK_NEAR(t, k, 10.0, 1e-6);
    int xs[100];
    for (int y = 0; y < H; y++)
        CHECK(t, analysis_crests_row(h + (size_t)y * W, W, 0.1, xs, 100) == 10);
    int n = analysis_crests_row(h, W, 0.1, xs, 100);
    for (int i = 0; i < n && i < 100; i++)
        CHECK(t, xs[i] == 15 * i + 4); /* sin peaks at 3.75 + 15 i; nearest cell */
    CHECK_NEAR(t, analysis_crest_density(h, W, H, 0.1), 10.0 / 150.0, 1e-12);
    double m, sd;
    int nr;
    CHECK(t, analysis_sigma(h, W, H, 0.1, &m, &sd, &nr) == 0);
    CHECK_NEAR(t, m, 1.0, 0.05);
    CHECK(t, nr == 10 * H);
    free(h);
}

static void test_spectrum(test_ctx *t)
{
    const int W = 150, H = 3;
    double *h = sinusoid(W, H, 15.0, 2.0);
    double p[76];
    CHECK(t, analysis_spectrum_x(h, W, H, p) == 0);
    CHECK_NEAR(t, p[10], 1.0, 1e-9); /* A^2 / 4 */
    CHECK_NEAR(t, p[0], 0.0, 1e-20);
    double rest = 0;
    for (int k = 0; k <= W / 2; k++)
        if (k != 10)
            rest += p[k];
    CHECK_NEAR(t, rest, 0.0, 1e-20);
    CHECK(t, analysis_spectrum_x(h, 1, H, p) == -1);
    CHECK(t, analysis_spectrum_x(NULL, W, H, p) == -1);
    /* odd, non-power-of-two W: mixed radix */
    double *g = sinusoid(99, 2, 99.0 / 7.0, 1.0);
    double q[50];
    CHECK(t, analysis_spectrum_x(g, 99, 2, q) == 0);
    CHECK_NEAR(t, q[7], 0.25, 1e-9);
    double kk;
    CHECK_NEAR(t, analysis_wavelength(g, 99, 2, &kk), 99.0 / 7.0, 1e-9);
    free(g);
    free(h);
}

static void test_noninteger_k(test_ctx *t)
{
    const int W = 128, H = 4;
    double k;
    double *h = sinusoid(W, H, 12.8, 1.0);
    analysis_wavelength(h, W, H, &k);
    CHECK_NEAR(t, k, 10.0, 0.15);
    free(h);
    h = sinusoid(W, H, 13.3, 1.0);
    double lam = analysis_wavelength(h, W, H, &k);
    fprintf(stderr, "  lambda 13.3: k = %.4f (true %.4f), wavelength %.3f\n", k, 128.0 / 13.3, lam);
    CHECK_NEAR(t, k, 128.0 / 13.3, 0.15);
    free(h);
}

static void test_sawtooth(test_ctx *t)
{
    const int W = 160, H = 10;
    double *h = sawtooth(W, H, 15, 5, 1.0, 0.0);
    double m, sd, k;
    int nr;
    CHECK(t, analysis_sigma(h, W, H, 0.1, &m, &sd, &nr) == 0);
    fprintf(stderr, "  sawtooth: sigma %.4f sd %.4f n %d\n", m, sd, nr);
    CHECK_NEAR(t, m, 3.0, 0.25);
    CHECK(t, nr == 8 * H);
    CHECK_NEAR(t, analysis_wavelength(h, W, H, &k), 20.0, 0.1);
    CHECK_NEAR(t, analysis_crest_density(h, W, H, 0.1), 8.0 / 160.0, 1e-12);
    free(h);
}

static void test_sawtooth_noise(test_ctx *t)
{
    const int W = 160, H = 10;
    const double A = 1.0;
    double *h = sawtooth(W, H, 15, 5, A, 0.02 * A);
    int xs[100];
    for (int y = 0; y < H; y++)
        CHECK(t, analysis_crests_row(h + (size_t)y * W, W, 0.1 * A, xs, 100) == 8);
    double m, sd;
    int nr;
    CHECK(t, analysis_sigma(h, W, H, 0.1 * A, &m, &sd, &nr) == 0);
    fprintf(stderr, "  noisy sawtooth: sigma %.4f sd %.4f n %d\n", m, sd, nr);
    CHECK_NEAR(t, m, 3.0, 0.4);
    CHECK(t, nr == 8 * H);
    free(h);
}

static void test_flat(test_ctx *t)
{
    const int W = 64, H = 8;
    double *h = malloc((size_t)W * H * sizeof *h);
    for (int i = 0; i < W * H; i++)
        h[i] = 3.7;
    double k = 5, m = 5, sd = 5;
    int nr = 5, xs[4];
    CHECK(t, analysis_wavelength(h, W, H, &k) == 0.0);
    CHECK(t, k == 0.0);
    CHECK(t, analysis_sigma(h, W, H, 0.0, &m, &sd, &nr) == -1);
    CHECK(t, nr == 0 && m == 0.0 && sd == 0.0);
    CHECK(t, analysis_crests_row(h, W, 0.0, xs, 4) == 0);
    CHECK(t, analysis_crest_density(h, W, H, 0.0) == 0.0);
    free(h);
}

static void test_crests_edge(test_ctx *t)
{
    /* one bump that straddles the seam; a small bump rejected by prominence */
    double r[12] = {5, 3, 1, 0, 0, 1.2, 1.0, 1.2, 0, 0, 1, 3};
    int xs[4];
    int n = analysis_crests_row(r, 12, 0.5, xs, 4);
    CHECK(t, n == 2);
    CHECK(t, xs[0] == 0);
    n = analysis_crests_row(r, 12, 3.0, xs, 4);
    CHECK(t, n == 1 && xs[0] == 0);
    /* snprintf-like: the count even when max is smaller */
    CHECK(t, analysis_crests_row(r, 12, 0.5, xs, 1) == 2);
    CHECK(t, analysis_crests_row(r, 12, 0.5, NULL, 0) == 2);
    CHECK(t, analysis_crests_row(r, 2, 0.5, xs, 4) == -1);
    /* one crest per row: both troughs are the row minimum */
    double m, sd;
    int nr;
    double s[20];
    for (int x = 0; x < 20; x++)
        s[x] = x <= 15 ? x / 15.0 : (20 - x) / 5.0;
    CHECK(t, analysis_sigma(s, 20, 1, 0.1, &m, &sd, &nr) == 0);
    CHECK(t, nr == 1);
    CHECK_NEAR(t, m, 3.0, 1e-9);
}

static const test_case cases[] = {
    {"spectrum", test_spectrum},
    {"sinusoid", test_sinusoid},
    {"noninteger_k", test_noninteger_k},
    {"sawtooth", test_sawtooth},
    {"sawtooth_noise", test_sawtooth_noise},
    {"flat", test_flat},
    {"crests_edge", test_crests_edge},
};

int main(int argc, char **argv)
{
    return test_run_all(cases, (int)(sizeof cases / sizeof *cases), argc > 1 ? argv[1] : NULL);
}
