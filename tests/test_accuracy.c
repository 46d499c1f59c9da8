/* test_accuracy.c - the speed options against the reference: tanh = exact is
 * bit-identical to the engine before tanh = fast existed, tanh_fast keeps its
 * stated error bound, and the sync scheme is deterministic, thread-count
 * independent, conserves mass, leaves no unstable bond, and is stable exactly
 * up to its derived creep limit D = 3/4.  Run with a substring argument to
 * select tests (e.g. "parallel"). */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "config.h"
#include "harness.h"
#include "model.h"
#include "observe.h"
#include "scheme.h"

/* Sanitizer builds run ~10x slower: long runs are cut by this factor. */
static uint64_t scale(uint64_t n)
{
    return getenv("RIPPLES_SANITIZED") ? n / 10 : n;
}

static ripples_params params(model_kind m, scheme_kind sch, int W, int H, uint64_t iters)
{
    ripples_params p;
    params_defaults(&p);
    p.model = m;
    p.scheme = sch;
    p.W = W;
    p.H = H;
    p.iters = iters;
    p.threads = 2;
    return p;
}

/* The final checksum of a run of *p (0 if it failed). */
static uint64_t run_checksum(const ripples_params *p)
{
    sim s;
    if (sim_init(&s, p, NULL) != 0)
        return 0;
    uint64_t h = 0;
    if (sim_advance(&s, p->iters, p->iters) == 0)
        h = lattice_checksum(&s.L);
    sim_free(&s);
    return h;
}

/* ---------------------------------------------------------------- tanh */

/* A fingerprint of libm's tanh: a hash of the bits of tanh at 100001
 * points of [-4, 4].  glibc 2.36 on x86-64 picks its expm1, on which tanh
 * rests, by CPU: __expm1_fma where the CPU has FMA and AVX2, __expm1_sse2
 * otherwise, and the two round differently (so the reference's results
 * depend on the CPU: docs/model.md). */
static uint64_t tanh_fingerprint(void)
{
    uint64_t h = 1469598103934665603ULL;
    for (int i = 0; i <= 100000; i++) {
        const double v = tanh(-4.0 + 8.0 * i / 100000.0);
        uint64_t u;
        memcpy(&u, &v, sizeof u);
        h = (h ^ u) * 1099511628211ULL;
    }
    return h;
}

/* Golden checksums (48 x 40, seed 7, 2 threads; NO 2e6 and SCA 2e5
 * iterations) at two calibrations, for each libm tanh they were recorded
 * with.  legacy-A (flux A, q0 = 1: data/legacy-A.ini, the defaults until the
 * reproduction table chose others): glibc 2.36's FMA variant with the engine
 * at commit 1889aff, before tanh = fast and the shared saltation helper
 * existed, and its SSE2 variant with the engine at fb08ed2 (forced with
 * GLIBC_TUNABLES=glibc.cpu.hwcaps=-FMA,-AVX2; that engine reproduces the FMA
 * set); the flux readings did not move them.  defaults (flux E, q0 = 0.2,
 * docs/reproduction.md): recorded when they became the defaults, both
 * variants.  tanh = exact must reproduce the set of the libm in use bit for
 * bit; a libm that matches neither fingerprint fails here with its
 * fingerprint, since nothing recorded can say what its results should be.
 * tanh = fast (the default since the SIMD lanes) calls no libm in the
 * updates, so its one set, for both calibrations, holds on every CPU.
 * The NO coloured entries (the second of each set) are of NO's own
 * automatic geometry (docs/parallel.md, "NO's geometry"), recorded under
 * both variants when it became the default; the serial ones did not move.
 * tests/check.sh runs this test under both variants. */
static void test_exact_is_bit_identical(test_ctx *t)
{
    static const struct {
        const char *libm;
        uint64_t fingerprint, legacy[4], defaults[4];
    } gold[] = {
        {"glibc 2.36 __expm1_fma", 0xbea1ce30a65c1eadULL,
         {0x9150883586b9ca2bULL, 0x425ecc2a3f7ea8f9ULL, 0x702c556b37583c11ULL, 0xf16f4cb2eb5c5173ULL},
         {0x05af86b1006f6c0fULL, 0x72980f87ab9a86cfULL, 0xcd723dd2fa5e3d5eULL, 0x0e03a9415756e76bULL}},
        {"glibc 2.36 __expm1_sse2", 0x23af698e7f66d9a1ULL,
         {0xe41f9a49ac088f32ULL, 0x98c45b8e8a23c38bULL, 0x23fd949e27898053ULL, 0xccc97f1048fff98dULL},
         {0x1c4c19ed79d212f2ULL, 0x2a383ac99085be4eULL, 0x5e853b61b3fe57d5ULL, 0x2775db09cdd730afULL}},
    };
    static const uint64_t fast[2][4] = {
        {0xb91c56d0957dd467ULL, 0x736c5af3c63448d9ULL, 0x57b7dad9951efdbcULL, 0xfeba9cb7c60b6906ULL},
        {0x9c85a246d08c1e87ULL, 0xbb1b285c3d6a0c3cULL, 0xdefe1434c75cdc89ULL, 0xc15abf120d9ff36dULL},
    };
    static const struct { model_kind m; scheme_kind s; } cases[4] = {
        {MODEL_NO, SCHEME_SERIAL}, {MODEL_NO, SCHEME_COLOURED},
        {MODEL_SCA, SCHEME_SERIAL}, {MODEL_SCA, SCHEME_COLOURED},
    };
    const uint64_t fp = tanh_fingerprint();
    int g = -1;
    for (int k = 0; k < 2; k++)
        if (fp == gold[k].fingerprint)
            g = k;
    printf("     libm tanh fingerprint %016llx: %s\n", (unsigned long long)fp,
           g >= 0 ? gold[g].libm : "matches no recorded libm");
    CHECK(t, g >= 0);
    /* the defaults set is of flux E at q0 = 0.3: a change of the defaults
     * must record its own set (and say so in docs/reproduction.md) */
    ripples_params d;
    params_defaults(&d);
    CHECK(t, d.flux == FLUX_E && d.q0 == 0.3 && d.tanh_mode == TANH_FAST);
    for (int set = 0; set < 2; set++)
        for (int i = 0; i < 4; i++) {
            ripples_params p = params(cases[i].m, cases[i].s, 48, 40,
                                      cases[i].m == MODEL_NO ? 2000000 : 200000);
            p.seed = 7;
            p.tanh_mode = TANH_EXACT;
            if (set == 0) { /* legacy-A */
                p.flux = FLUX_A;
                p.q0 = 1.0;
            }
            const uint64_t want = g < 0 ? 0 : set == 0 ? gold[g].legacy[i] : gold[g].defaults[i];
            const uint64_t h = run_checksum(&p);
            printf("     %-8s %s %-8s exact %016llx", set == 0 ? "legacy-A" : "defaults",
                   cases[i].m == MODEL_NO ? "no " : "sca", sim_scheme_name(cases[i].s),
                   (unsigned long long)h);
            if (g >= 0)
                printf(" (recorded %016llx)", (unsigned long long)want);
            printf("\n");
            CHECK(t, g >= 0 && h == want);
            /* tanh = fast, the default: no libm call in the updates, so one
             * set for every CPU (recorded when it became the default) */
            p.tanh_mode = TANH_FAST;
            const uint64_t hf = run_checksum(&p);
            printf("     %-8s %s %-8s fast  %016llx (recorded %016llx)\n",
                   set == 0 ? "legacy-A" : "defaults", cases[i].m == MODEL_NO ? "no " : "sca",
                   sim_scheme_name(cases[i].s), (unsigned long long)hf,
                   (unsigned long long)fast[set][i]);
            CHECK(t, hf == fast[set][i] && hf != h);
        }
}

/* |tanh_fast - tanh| <= TANH_FAST_MAX_ERR over [-40, 40] on a 1e-5 grid (the
 * slopes of SCA lie within +-1, NO's grow without bound), oddness, |T| <= 1,
 * and the limits. */
static void test_tanh_fast_error(test_ctx *t)
{
    double worst = 0, at = 0;
    int odd = 1, bounded = 1;
    const long n = getenv("RIPPLES_SANITIZED") ? 800000 : 8000000;
    for (long i = 0; i <= n; i++) {
        const double x = -40.0 + 80.0 * (double)i / (double)n;
        const double f = tanh_fast(x);
        const double e = fabs(f - tanh(x));
        if (e > worst) {
            worst = e;
            at = x;
        }
        odd &= tanh_fast(-x) == -f;
        bounded &= fabs(f) <= 1.0;
    }
    printf("     max |tanh_fast - tanh| = %.3g at x = %.5g (bound %.3g)\n", worst, at, TANH_FAST_MAX_ERR);
    CHECK(t, worst <= TANH_FAST_MAX_ERR);
    CHECK(t, worst > 0);  /* it is an approximation, not libm under another name */
    CHECK(t, odd && bounded);
    CHECK(t, tanh_fast(0.0) == 0.0);
    CHECK(t, fabs(tanh_fast(1e300) - 1.0) <= TANH_FAST_MAX_ERR);
    CHECK(t, fabs(tanh_fast(-1e300) + 1.0) <= TANH_FAST_MAX_ERR);
    CHECK(t, fabs(tanh_fast(NAN)) <= 1.0);  /* documented: a value in [-1, 1] */
    CHECK(t, tanh_fast(NAN) == tanh_fast(-10.0)); /* what fmax(NaN, -10) gave before */
    /* near 0 the relative error matters (slopes of a young surface are ~1e-3) */
    for (double x = 1e-6; x < 1.0; x *= 1.1)
        CHECK(t, fabs(tanh_fast(x) - tanh(x)) <= 1e-9 * x);
}

/* ---------------------------------------------------------------- sync */

/* A sync step counts W*H iterations; the step crossing t_end counts as the rest. */
static void test_sync_time(test_ctx *t)
{
    ripples_params p = params(MODEL_NO, SCHEME_SYNC, 30, 20, 1000);
    sim s;
    CHECK(t, sim_init(&s, &p, NULL) == 0);
    CHECK(t, sim_advance(&s, 1, p.iters) == 0 && s.t == 600);
    CHECK(t, sim_advance(&s, 601, p.iters) == 0 && s.t == 1000);
    sim_free(&s);
}

/* Same parameters, same lattice; another seed (another initial noise), another. */
static void test_sync_determinism(test_ctx *t)
{
    for (int m = 0; m < 2; m++) {
        ripples_params p = params((model_kind)m, SCHEME_SYNC, 60, 48, scale(400000));
        const uint64_t a = run_checksum(&p), b = run_checksum(&p);
        p.seed = 2;
        const uint64_t c = run_checksum(&p);
        CHECK(t, a == b && a != 0);
        CHECK(t, a != c);
    }
}

/* 1, 2, 3 and 7 threads give the same lattice (rows are independent). */
static void test_parallel_sync_threads(test_ctx *t)
{
    for (int m = 0; m < 2; m++)
        for (int fast = 0; fast < 2; fast++) {
            ripples_params p = params((model_kind)m, SCHEME_SYNC, 64, 45, scale(600000));
            p.tanh_mode = fast;
            const int counts[] = {1, 2, 3, 7};
            uint64_t ref = 0;
            for (int i = 0; i < 4; i++) {
                p.threads = counts[i];
                const uint64_t h = run_checksum(&p);
                if (i == 0)
                    ref = h;
                CHECK(t, h == ref && h != 0);
            }
            printf("     %s tanh=%s threads 1,2,3,7: %016llx\n", m ? "sca" : "no ", fast ? "fast" : "exact",
                   (unsigned long long)ref);
        }
}

/* Mass is conserved to round-off, and (SCA) after every step no bond is
 * steeper than tan(theta_r) + tau. */
static void test_sync_mass_and_stability(test_ctx *t)
{
    for (int m = 0; m < 2; m++) {
        ripples_params p = params((model_kind)m, SCHEME_SYNC, 50, 40, scale(1500000));
        p.flux = FLUX_A; /* legacy-A (q0 = 1): relief grows and SCA topples within the run */
        p.q0 = 1.0;
        sim s;
        CHECK(t, sim_init(&s, &p, NULL) == 0);
        observables o0, o;
        observe(&s.L, &o0);
        double worst = 0;
        while (s.t < p.iters) {
            CHECK(t, sim_advance(&s, s.t + 1, p.iters) == 0);
            if (m == MODEL_SCA) {
                const double b = max_bond_slope(&s.L);
                worst = b > worst ? b : worst;
            }
        }
        observe(&s.L, &o);
        const double drift = fabs(o.mass - o0.mass) / (double)(p.W * p.H);
        printf("     %s mass drift per site %.3g, relief %.4g, steepest bond %.17g (threshold %.17g)\n",
               m ? "sca" : "no ", drift, o.relief, worst, s.c.thresh);
        CHECK(t, drift <= 1e-12);
        CHECK(t, o.finite && o.relief > o0.relief);  /* something happened */
        if (m == MODEL_SCA) {
            CHECK(t, worst <= s.c.thresh);
            CHECK(t, s.topples > 0);
        }
        sim_free(&s);
    }
}

/* One creep step on the checkerboard (-1)^(x+y), the most unstable mode: with
 * q0 = 0 it is multiplied by exactly 1 - 8 D / 3 (the derivation of SYNC_D_MAX). */
static void test_sync_checkerboard(test_ctx *t)
{
    ripples_params p = params(MODEL_NO, SCHEME_SYNC, 8, 6, 48);
    p.q0 = 0;
    p.D = 0.6;
    double init[48];
    for (int i = 0; i < 48; i++)
        init[i] = ((i % 8) + (i / 8)) % 2 ? -1.0 : 1.0;
    sim s;
    CHECK(t, sim_init(&s, &p, init) == 0);
    CHECK(t, sim_advance(&s, 48, 48) == 0);
    const double g = 1.0 - 8.0 * p.D / 3.0;
    for (int i = 0; i < 48; i++)
        CHECK_NEAR(t, *lat_at(&s.L, i % 8, i / 8), g * init[i], 1e-14);
    sim_free(&s);
}

/* A pure-creep (q0 = 0) sync run on 40 x 40 from noise: the relief after
 * `steps` steps over the initial relief, and in *rate the growth factor per
 * step over the second half (when the fastest mode dominates). */
static double creep_growth(double D, int steps, double *rate)
{
    ripples_params p = params(MODEL_NO, SCHEME_SYNC, 40, 40, (uint64_t)steps * 1600);
    p.q0 = 0;
    p.D = D;
    sim s;
    if (sim_init(&s, &p, NULL) != 0)
        return NAN;
    observables o;
    observe(&s.L, &o);
    const double r0 = o.relief;
    sim_advance(&s, p.iters / 2, p.iters);
    observe(&s.L, &o);
    const double rh = o.relief;
    sim_advance(&s, p.iters, p.iters);
    observe(&s.L, &o);
    sim_free(&s);
    *rate = pow(o.relief / rh, 2.0 / steps);
    return o.relief / r0;
}

/* The stability limit from both sides.  Pure creep: at D = 0.74 the noise
 * decays, at D = 0.76 it grows at the predicted rate |1 - 8D/3| per step.  The
 * full NO model (q0 = 1): D = 0.70 stays under the runaway bound for 1000 MCS,
 * D = 0.80 crosses it (the driver then stops with exit 3). */
static void test_sync_d_limit(test_ctx *t)
{
    const int steps = 400;
    double rate_below, rate;
    const double below = creep_growth(0.74, steps, &rate_below);
    const double above = creep_growth(0.76, steps, &rate);
    const double predicted = 8.0 * 0.76 / 3.0 - 1.0;
    printf("     pure creep, %d steps: relief x %.3g at D = 0.74, x %.3g at D = 0.76 (%.5f per "
           "step, predicted %.5f)\n", steps, below, above, rate, predicted);
    CHECK(t, below < 1.0);
    CHECK(t, above > 100.0);
    CHECK_NEAR(t, rate, predicted, 1e-3);
    CHECK(t, rate_below < 1.0);

    for (int side = 0; side < 2; side++) {
        ripples_params p = params(MODEL_NO, SCHEME_SYNC, 64, 64, 1000 * 4096);
        p.D = side ? 0.80 : 0.70;
        sim s;
        CHECK(t, sim_init(&s, &p, NULL) == 0);
        int runaway = 0;
        observables o;
        while (s.t < p.iters && !runaway) {
            sim_advance(&s, s.t + 10 * 4096, p.iters);
            observe(&s.L, &o);
            runaway = !o.finite || o.relief > sim_relief_bound(&s, s.t);
        }
        printf("     NO q0 = 1, D = %.2f: %s at t = %llu (relief %.3g, bound %.3g)\n", p.D,
               runaway ? "runaway" : "bounded", (unsigned long long)s.t, o.relief,
               sim_relief_bound(&s, s.t));
        CHECK(t, runaway == side);
        sim_free(&s);
    }
}

/* The runaway bound is not reached by the reference schemes in ordinary
 * runs, NO at D = 1.8 (over-relaxation, where the L1 argument fails) included. */
static void test_relief_bound_quiet(test_ctx *t)
{
    const double Ds[] = {0.4, 1.8};
    for (int i = 0; i < 2; i++)
        for (int sch = 0; sch < 2; sch++) {
            ripples_params p = params(MODEL_NO, (scheme_kind)sch, 48, 48, scale(1000000));
            p.D = Ds[i];
            sim s;
            CHECK(t, sim_init(&s, &p, NULL) == 0);
            double worst = 0;
            while (s.t < p.iters) {
                CHECK(t, sim_advance(&s, s.t + p.iters / 20, p.iters) == 0);
                observables o;
                observe(&s.L, &o);
                const double r = o.relief / sim_relief_bound(&s, s.t);
                worst = r > worst ? r : worst;
            }
            printf("     %-8s D = %.1f: largest relief / bound %.3g\n", sim_scheme_name((scheme_kind)sch),
                   p.D, worst);
            CHECK(t, worst < 0.1);  /* 10x below even the unmargined bound */
            sim_free(&s);
        }
}

/* order = lifo: a valid deterministic serving order, so it must end every
 * cascade stable, conserve mass, differ from FIFO, and (HPC-NOTES) topple
 * several times more; the coloured scheme stays thread-count independent. */
static void test_order_lifo(test_ctx *t)
{
    uint64_t topples[2], sums[2];
    for (int lifo = 0; lifo < 2; lifo++) {
        ripples_params p = params(MODEL_SCA, SCHEME_SERIAL, 48, 40, scale(200000));
        p.cascade_order = lifo ? CASCADE_LIFO : CASCADE_FIFO;
        p.flux = FLUX_A; /* legacy-A (q0 = 1): long cascades, where the order matters */
        p.q0 = 1.0;
        sim s;
        CHECK(t, sim_init(&s, &p, NULL) == 0);
        observables o0, o1;
        observe(&s.L, &o0);
        const uint64_t step = p.iters / 50;
        double worst = 0;
        while (s.t < p.iters) {
            CHECK(t, sim_advance(&s, s.t + step, p.iters) == 0);
            const double b = max_bond_slope(&s.L);
            worst = b > worst ? b : worst;
        }
        observe(&s.L, &o1);
        CHECK(t, worst <= s.c.thresh);
        CHECK(t, fabs(o1.mass - o0.mass) <= 1e-10 * (1 + o1.relief) * 48 * 40);
        topples[lifo] = s.topples;
        sums[lifo] = lattice_checksum(&s.L);
        sim_free(&s);
    }
    CHECK(t, sums[0] != sums[1]);
    CHECK(t, topples[1] > 2 * topples[0]);
    printf("     topples per iteration: fifo %.2f, lifo %.2f\n",
           (double)topples[0] / scale(200000), (double)topples[1] / scale(200000));
    uint64_t c[2];
    for (int k = 0; k < 2; k++) {
        ripples_params p = params(MODEL_SCA, SCHEME_COLOURED, 48, 40, scale(100000));
        p.cascade_order = CASCADE_LIFO;
        p.threads = k + 1;
        c[k] = run_checksum(&p);
    }
    CHECK(t, c[0] == c[1] && c[0] != 0);
}

static const test_case cases[] = {
    {"order_lifo", test_order_lifo},
    {"tanh_exact_bit_identical", test_exact_is_bit_identical},
    {"tanh_fast_error", test_tanh_fast_error},
    {"sync_time", test_sync_time},
    {"sync_determinism", test_sync_determinism},
    {"parallel_sync_threads", test_parallel_sync_threads},
    {"sync_mass_and_stability", test_sync_mass_and_stability},
    {"sync_checkerboard", test_sync_checkerboard},
    {"sync_d_limit", test_sync_d_limit},
    {"relief_bound_quiet", test_relief_bound_quiet},
};

int main(int argc, char **argv)
{
    return test_run_all(cases, (int)(sizeof cases / sizeof *cases), argc > 1 ? argv[1] : NULL);
}
