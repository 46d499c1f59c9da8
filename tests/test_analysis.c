/* test_analysis.c - the analysis library on surfaces with known answers. */
#include "analysis.h"
#include "harness.h"
#include "sampler.h"

#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>
#include <unistd.h>
#ifdef _OPENMP
#include <omp.h>
#endif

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

/* The crest finder as it was before its prominence walks stopped early:
 * each local maximum's walks run to the first higher cell (or round the
 * row) and the prominence is computed whole.  The optimised finder must
 * return the same crests (test_crests_early_exit). */
static int crests_full_walk(const double *row, int W, double min_prom, int *xs)
{
    double *s = malloc((size_t)W * sizeof *s);
    int n = 0;
#define DEC(i) ((i) == 0 ? W - 1 : (i) - 1)
#define INC(i) ((i) == W - 1 ? 0 : (i) + 1)
    for (int x = 0; x < W; x++)
        s[x] = 0.25 * (row[DEC(x)] + 2.0 * row[x] + row[INC(x)]);
    for (int x = 0; x < W; x++) {
        if (!(s[x] > s[DEC(x)]))
            continue;
        int j = x, len = 1;
        while (len < W && s[INC(j)] == s[j]) {
            j = INC(j);
            len++;
        }
        if (!(s[INC(j)] < s[j]))
            continue;
        const double pk = s[x];
        double minl = pk, minr = pk;
        for (int i = DEC(x), step = 0; step < W - len && !(s[i] > pk); i = DEC(i), step++)
            minl = s[i] < minl ? s[i] : minl;
        for (int i = INC(j), step = 0; step < W - len && !(s[i] > pk); i = INC(i), step++)
            minr = s[i] < minr ? s[i] : minr;
        if (!(pk - (minl > minr ? minl : minr) >= min_prom))
            continue;
        int mid = (x + (len - 1) / 2) % W, best = mid;
        for (int d = -1; d <= 1; d++) {
            int c = (mid + d + W) % W;
            if (row[c] > row[best])
                best = c;
        }
        xs[n++] = best;
    }
#undef DEC
#undef INC
    for (int i = 1; i < n; i++) /* sorted, duplicates dropped */
        for (int k = i; k > 0 && xs[k - 1] > xs[k]; k--) {
            int v = xs[k];
            xs[k] = xs[k - 1];
            xs[k - 1] = v;
        }
    int m = 0;
    for (int i = 0; i < n; i++)
        if (m == 0 || xs[i] != xs[m - 1])
            xs[m++] = xs[i];
    free(s);
    return m;
}

/* The early-stopping prominence walks find exactly the crests of the full
 * walks: rows of noise, of ripples under noise, of quantised heights (long
 * plateaus) and with a NaN, widths 3 to 160, prominences from 0 to above
 * the relief.  And the sampler's one-pass sigma and density give the bits
 * of analysis_sigma and analysis_crest_density. */
static void test_crests_early_exit(test_ctx *t)
{
    uint64_t st = 99u;
    int mismatches = 0, crests = 0;
    static const int widths[] = {3, 4, 5, 7, 16, 33, 150, 160};
    static const double proms[] = {0.0, 0.01, 0.1, 0.3, 1.0, 5.0};
    for (size_t wi = 0; wi < sizeof widths / sizeof *widths; wi++)
        for (int kind = 0; kind < 4; kind++)
            for (int rep = 0; rep < 20; rep++) {
                const int W = widths[wi];
                double row[160];
                int a[160], b[160];
                for (int x = 0; x < W; x++) {
                    st = st * 6364136223846793005u + 1442695040888963407u;
                    const double u = (double)(st >> 11) * 0x1.0p-53;
                    row[x] = kind == 0 ? u
                           : kind == 1 ? sin(2.0 * PI * x / 23.0) + 0.4 * u
                           : kind == 2 ? floor(4.0 * (sin(2.0 * PI * x / 17.0) + u)) / 4.0
                                       : u + (x == rep % W ? NAN : 0.0);
                }
                for (size_t pi = 0; pi < sizeof proms / sizeof *proms; pi++) {
                    const int n = analysis_crests_row(row, W, proms[pi], a, W);
                    const int m = crests_full_walk(row, W, proms[pi], b);
                    crests += m;
                    if (n != m || memcmp(a, b, (size_t)(n > 0 ? n : 0) * sizeof *a) != 0)
                        mismatches++;
                }
            }
    CHECK(t, mismatches == 0);
    CHECK(t, crests > 1000);
    double *h = sawtooth(150, 40, 30, 8, 2.0, 0.3);
    double m1, sd1, m2, sd2, dens;
    int n1, n2;
    const int r1 = analysis_sigma(h, 150, 40, 0.2, &m1, &sd1, &n1);
    const int r2 = analysis_sigma_density(h, 150, 40, 0.2, &m2, &sd2, &n2, &dens);
    CHECK(t, r1 == 0 && r2 == 0 && n1 == n2 && n1 > 0);
    CHECK(t, memcmp(&m1, &m2, sizeof m1) == 0 && memcmp(&sd1, &sd2, sizeof sd1) == 0);
    const double d1 = analysis_crest_density(h, 150, 40, 0.2);
    CHECK(t, memcmp(&d1, &dens, sizeof d1) == 0 && d1 > 0);
    double *flat = calloc(150 * 4, sizeof *flat); /* no ripple: sigma fails, density is 0 */
    CHECK(t, analysis_sigma_density(flat, 150, 4, 0.1, &m2, &sd2, &n2, &dens) == -1 && dens == 0.0);
    free(flat);
    free(h);
}

/* ---- the sampler: measured off the driver's thread, written the same ---- */

enum { SW = 96, SH = 64, SDT = 500, SSTEPS = 120 };

/* Ripples of wavelength 12 in the lower half and 13.6 in the upper one
 * (their crests meet at kinks) drifting by 0.004 cells per iteration, plus
 * noise: the heights at t = step SDT, and *rough, their rms. */
static void drifting(double *h, int step, double *rough, uint64_t *rs)
{
    double m = 0, ss = 0;
    for (int y = 0; y < SH; y++)
        for (int x = 0; x < SW; x++) {
            const double lam = y < SH / 2 ? 12.0 : 13.6;
            const double v = sin(2.0 * PI * (x - 0.004 * SDT * step) / lam + 0.05 * y) +
                             0.2 * test_rand_unif(rs);
            h[(size_t)y * SW + x] = v;
            m += v;
        }
    m /= (double)SW * SH;
    for (int i = 0; i < SW * SH; i++)
        ss += (h[i] - m) * (h[i] - m);
    *rough = sqrt(ss / ((double)SW * SH));
}

/* Runs the sampler over the drifting ripples as the run driver does (async
 * 0: measured in each step; 1: by the worker; delay_us: the worker slowed,
 * so that the driver measures jobs itself, and again those the worker has
 * taken, or past 0.25 s stops it; step_us: the simulation's time between
 * two steps; team: sampler_open's, where team > 1 the jobs of two steps in
 * three go to the team and the third to the worker), into `dir`; commit 0
 * leaves the files as .part.  Returns 0 when every call succeeded;
 * *summary gets sampler_summary's text. */
static int sampler_pass(const char *dir, int async, unsigned delay_us, unsigned step_us,
                        int team, int commit, char **summary)
{
    ripples_params p;
    memset(&p, 0, sizeof p);
    p.W = SW, p.H = SH;
    p.iters = (uint64_t)SSTEPS * SDT;
    p.observe_every = 2000;
    p.speed_lag = 1000;
    p.track_every = 1500;
    p.track_grace = 2;
    sampler sm;
    char err[512];
    if (sampler_open(&sm, &p, dir, async, team, err, sizeof err) != 0)
        return -1;
    sampler_test_delay(&sm, delay_us);
    double *h = malloc((size_t)SW * SH * sizeof *h);
    uint64_t rs = 7;
    int rc = 0;
    for (int step = 0; step <= SSTEPS && rc == 0; step++) {
        double rough;
        drifting(h, step, &rough, &rs);
        const uint64_t t = (uint64_t)step * SDT;
        if (team > 1)
            sampler_test_team_limit(&sm, step % 3 ? 1.0 : 0.0);
        if (sampler_due(&sm, t))
            rc = sampler_step(&sm, t, h, rough, err, sizeof err);
        if (rc == 0 && step < SSTEPS && sampler_next_stop(&sm, t) < t + SDT)
            rc = -1; /* the schedule wants a stop between the steps */
        const struct timespec d = {0, 1000L * (long)step_us};
        if (step_us)
            nanosleep(&d, NULL);
    }
    free(h);
    if (commit) {
        rc = rc != 0 ? rc : sampler_commit(&sm, dir, err, sizeof err);
        size_t n = 0;
        FILE *f = open_memstream(summary, &n);
        sampler_summary(&sm, f);
        fclose(f);
    }
    sampler_free(&sm);
    return rc;
}

/* The same files, byte for byte, whichever thread measured each job: in
 * each step; by a worker that keeps up; by a slow one whose jobs the
 * driver takes; by a stalled one that the driver stops; by a team of two
 * in each step; by a team and a slow worker in turn. */
static void test_sampler_async_identical(test_ctx *t)
{
    enum { PASSES = 6 };
    char dirs[PASSES][64];
    char *obs[PASSES], *def[PASSES], *sum[PASSES];
    const int async[PASSES] = {0, 1, 1, 1, 0, 1}, team[PASSES] = {1, 1, 1, 1, 2, 2};
    const unsigned delay[PASSES] = {0, 0, 4000, 400000, 0, 4000};
    const unsigned step[PASSES] = {0, 1000, 0, 3000, 0, 0};
    for (int i = 0; i < PASSES; i++) {
        snprintf(dirs[i], sizeof dirs[i], "/tmp/ripples-sampler-XXXXXX");
        CHECK(t, mkdtemp(dirs[i]) != NULL);
        sum[i] = NULL;
        CHECK(t, sampler_pass(dirs[i], async[i], delay[i], step[i], team[i], 1, &sum[i]) == 0);
        char path[128];
        snprintf(path, sizeof path, "%s/observables.csv", dirs[i]);
        obs[i] = test_read_file(path, NULL);
        remove(path);
        snprintf(path, sizeof path, "%s/defects.csv", dirs[i]);
        def[i] = test_read_file(path, NULL);
        remove(path);
        rmdir(dirs[i]);
        CHECK(t, obs[i] && def[i] && sum[i]);
    }
    if (!obs[0] || !def[0] || !sum[0])
        return;
    /* something was measured: 31 rows, drifts, defects tracked */
    int rows = 0;
    for (const char *c = obs[0]; *c; c++)
        rows += *c == '\n';
    CHECK(t, rows == 1 + SSTEPS * SDT / 2000 + 1);
    /* every sample after the first has its drift from a snapshot one lag
     * earlier, also where a tracker update falls on the snapshot's time */
    int lagged = 0, wrong = 0;
    for (const char *c = strchr(obs[0], '\n'); c && c[1]; c = strchr(c + 1, '\n')) {
        const unsigned long long row_t = strtoull(c + 1, NULL, 10);
        const char *f = c + 1;
        for (int k = 0; k < 13 && f; k++)
            f = strchr(f, ',') ? strchr(f, ',') + 1 : NULL;
        if (f && *f != ',') {
            lagged++;
            wrong += row_t - strtoull(f, NULL, 10) != 1000;
        }
    }
    CHECK(t, lagged == SSTEPS * SDT / 2000 && wrong == 0);
    CHECK(t, strstr(sum[0], "ripple_speed = nan") == NULL);
    CHECK(t, strstr(def[0], "\n0,") != NULL);
    for (int i = 1; i < PASSES; i++) {
        CHECK(t, obs[i] && strcmp(obs[0], obs[i]) == 0);
        CHECK(t, def[i] && strcmp(def[0], def[i]) == 0);
        CHECK(t, sum[i] && strcmp(sum[0], sum[i]) == 0);
    }
    for (int i = 0; i < PASSES; i++) {
        free(obs[i]);
        free(def[i]);
        free(sum[i]);
    }
}

/* A run that stops before its end keeps every row queued so far in its
 * .part: the same rows as a finished run's file. */
static void test_sampler_async_part(test_ctx *t)
{
    char full[64] = "/tmp/ripples-sampler-XXXXXX", part[64] = "/tmp/ripples-sampler-XXXXXX";
    CHECK(t, mkdtemp(full) != NULL && mkdtemp(part) != NULL);
    char *sum = NULL;
    CHECK(t, sampler_pass(full, 0, 0, 0, 1, 1, &sum) == 0);
    CHECK(t, sampler_pass(part, 1, 2000, 0, 1, 0, NULL) == 0);
    char a[128], b[128];
    snprintf(a, sizeof a, "%s/observables.csv", full);
    snprintf(b, sizeof b, "%s/observables.csv.part", part);
    char *x = test_read_file(a, NULL), *y = test_read_file(b, NULL);
    CHECK(t, x && y && strcmp(x, y) == 0);
    remove(a);
    remove(b);
    snprintf(a, sizeof a, "%s/defects.csv", full);
    remove(a);
    rmdir(full);
    rmdir(part);
    free(x);
    free(y);
    free(sum);
}

/* The copies a sampler's jobs may hold, which the memory estimate counts:
 * jobs of two lattice copies each, as many as fit 64 MiB (at most 8), and
 * as many again held by the worker; none above 2048 x 2048, where there is
 * no worker. */
static void test_sampler_copy_bytes(test_ctx *t)
{
    const double l150 = 150.0 * 150 * 8, l1024 = 1024.0 * 1024 * 8, l2048 = 2048.0 * 2048 * 8;
    printf("     150^2 %.3g, 1024^2 %.3g, 2048^2 %.3g, 2049x2048 %.3g bytes\n",
           sampler_copy_bytes(150, 150), sampler_copy_bytes(1024, 1024),
           sampler_copy_bytes(2048, 2048), sampler_copy_bytes(2049, 2048));
    CHECK(t, sampler_copy_bytes(150, 150) == 2 * 8 * 2 * l150);
    CHECK(t, sampler_copy_bytes(1024, 1024) == 2 * 4 * 2 * l1024);
    CHECK(t, sampler_copy_bytes(2048, 2048) == 2 * 1 * 2 * l2048);
    CHECK(t, sampler_copy_bytes(2049, 2048) == 0);
}

/* sampler_open gives every job to the caller's team where the team is as
 * large as the cores the process may run on (omp_get_num_procs), and not
 * where the team is a single thread or leaves a core free. */
static void test_sampler_team_holds_cores(test_ctx *t)
{
    char dir[64] = "/tmp/ripples-sampler-XXXXXX";
    CHECK(t, mkdtemp(dir) != NULL);
    ripples_params p;
    memset(&p, 0, sizeof p);
    p.W = SW, p.H = SH;
    p.iters = (uint64_t)SSTEPS * SDT;
    p.observe_every = 2000;
#ifdef _OPENMP
    const int procs = omp_get_num_procs();
#else
    const int procs = 1;
#endif
    const int teams[] = {1, 2, procs - 1, procs, procs + 1};
    for (size_t k = 0; k < sizeof teams / sizeof *teams; k++) {
        const int team = teams[k];
        if (team < 1)
            continue;
        sampler sm;
        char err[512];
        CHECK(t, sampler_open(&sm, &p, dir, 1, team, err, sizeof err) == 0);
#ifdef _OPENMP
        CHECK(t, sm.team_all == (team > 1 && team >= procs));
#else
        CHECK(t, sm.team_all == 0);
#endif
        sampler_free(&sm);
    }
    char a[128];
    snprintf(a, sizeof a, "%s/observables.csv.part", dir);
    remove(a);
    rmdir(dir);
}

static const test_case cases[] = {
    {"spectrum", test_spectrum},
    {"sinusoid", test_sinusoid},
    {"noninteger_k", test_noninteger_k},
    {"sawtooth", test_sawtooth},
    {"sawtooth_noise", test_sawtooth_noise},
    {"flat", test_flat},
    {"crests_edge", test_crests_edge},
    {"crests_early_exit", test_crests_early_exit},
    {"sampler_async_identical", test_sampler_async_identical},
    {"sampler_async_part", test_sampler_async_part},
    {"sampler_copy_bytes", test_sampler_copy_bytes},
    {"sampler_team_holds_cores", test_sampler_team_holds_cores},
};

int main(int argc, char **argv)
{
    return test_run_all(cases, (int)(sizeof cases / sizeof *cases), argc > 1 ? argv[1] : NULL);
}
