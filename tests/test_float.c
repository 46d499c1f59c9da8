/* test_float.c - the single-precision build (-DRIPPLES_FLOAT, make float):
 * the float lattice's layout, dense copies and checksum, the tau floor that
 * float heights need in SCA (and the failure below it), and determinism and
 * thread-count independence with float heights.  Mass conservation and bond
 * stability with their float tolerances are test_model's invariant tests,
 * which the float pass of `make check` runs on this build as well.
 * Built and run only in build-float; in a double build every case fails at once. */
#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <string.h>

#include "config.h"
#include "harness.h"
#include "lattice.h"
#include "observe.h"
#include "scheme.h"

static ripples_params base_params(model_kind m, int W, int H)
{
    ripples_params p;
    params_defaults(&p);
    p.model = m;
    p.W = W;
    p.H = H;
    p.scheme = SCHEME_SERIAL;
    p.threads = 2;
    return p;
}

/* Runs p to its end; *rc gets sim_advance's result.  Returns the checksum (0
 * if sim_init failed). */
static uint64_t run_checksum(ripples_params p, int *rc)
{
    sim s;
    *rc = -2;
    if (sim_init(&s, &p, NULL) != 0)
        return 0;
    *rc = sim_advance(&s, p.iters, p.iters);
    const uint64_t h = lattice_checksum(&s.L);
    sim_free(&s);
    return h;
}

/* Rows of 16 floats on 64-byte lines; import rounds to nearest, export widens
 * exactly; the checksum is FNV-1a of the 4-byte floats, row-major. */
static void test_layout(test_ctx *t)
{
    CHECK(t, sizeof(height_t) == sizeof(float));
    lattice L;
    const int W = 37, H = 5;
    CHECK(t, lattice_init(&L, W, H) == 0);
    CHECK(t, L.stride == 48 && L.stride % 16 == 0);
    for (int y = 0; y < H; y++)
        CHECK(t, (uintptr_t)lat_at(&L, 0, y) % 64 == 0);
    double dense[37 * 5], back[37 * 5];
    for (int i = 0; i < W * H; i++)
        dense[i] = 1.0 / 3.0 + 0.01 * i;  /* not representable in float */
    lattice_import(&L, dense);
    lattice_export(&L, back);
    int exact = 1, near = 1;
    for (int i = 0; i < W * H; i++) {
        exact &= back[i] == (double)(float)dense[i];
        near &= fabs(back[i] - dense[i]) <= ldexp(fabs(dense[i]), -24);
    }
    CHECK(t, exact && near);
    uint64_t hash = UINT64_C(0xcbf29ce484222325);
    for (int i = 0; i < W * H; i++) {
        const float f = (float)dense[i];
        unsigned char b[sizeof f];
        memcpy(b, &f, sizeof f);
        for (size_t k = 0; k < sizeof f; k++) {
            hash ^= b[k];
            hash *= UINT64_C(0x100000001b3);
        }
    }
    CHECK(t, lattice_checksum(&L) == hash);
    lattice_free(&L);
}

/* The build's precision is recorded and enforced; SCA needs tau >= the float
 * resolution of the heights (2^-20 for |h| < 8), NO does not care. */
static void test_validation(test_ctx *t)
{
    char err[512];
    ripples_params p = base_params(MODEL_SCA, 32, 32);
    CHECK(t, p.precision == PRECISION_FLOAT);
    CHECK(t, params_tau_floor(&p) == ldexp(1.0, -20));
    CHECK(t, p.tau >= params_tau_floor(&p));
    CHECK(t, params_validate(&p, err, sizeof err) == 0);
    p.tau = 1e-9;
    CHECK(t, params_validate(&p, err, sizeof err) != 0 && strstr(err, "tau >= 9.54e-07"));
    p.model = MODEL_NO;
    CHECK(t, params_validate(&p, err, sizeof err) == 0);
    p.model = MODEL_SCA;
    p.tau = 1e-6;
    p.h0 = 100;  /* heights up to 108 < 128: ulp 2^-17 */
    CHECK(t, params_tau_floor(&p) == ldexp(1.0, -17));
    CHECK(t, params_validate(&p, err, sizeof err) != 0);
    p.h0 = 0;
    CHECK(t, config_set(&p, "precision", "double", err, sizeof err) == 0);
    CHECK(t, params_validate(&p, err, sizeof err) != 0 && strstr(err, "ripples (make)"));
}

/* Why the floor: the paper's scene (serial, seed 1) at the legacy-A
 * calibration (flux A, q0 = 1: a cascade at every iteration) with MODEL.md's
 * tau = 1e-9 gets a cascade stuck within 2e5 iterations (a bond at
 * tan(theta_r) + one ulp whose move rounds to nothing topples until
 * max_topples), while the same run at the floor completes with every bond
 * within threshold + rounding. */
static void test_tau_floor_needed(test_ctx *t)
{
    ripples_params p = base_params(MODEL_SCA, 150, 150);
    p.flux = FLUX_A;
    p.q0 = 1.0;
    p.iters = 200000;
    p.max_topples = 2000000;  /* a real cascade here is < 1e5 topples */
    p.tau = 1e-9;             /* below the floor: sim_init does not validate */
    int rc;
    run_checksum(p, &rc);
    printf("     tau = 1e-9: sim_advance returned %d (-1: cascade past max_topples)\n", rc);
    CHECK(t, rc == -1);
    p.tau = params_tau_floor(&p);
    sim s;
    CHECK(t, sim_init(&s, &p, NULL) == 0);
    CHECK(t, sim_advance(&s, p.iters, p.iters) == 0);
    observables o;
    observe(&s.L, &o);
    const double slack = ldexp(fmax(fabs(o.hmax), fabs(o.hmin)), -24);
    const double m = max_bond_slope(&s.L);
    printf("     tau = %.3g: steepest bond %.17g, threshold %.17g + slack %.3g\n", p.tau, m,
           s.c.thresh, slack);
    CHECK(t, m <= s.c.thresh + slack);
    CHECK(t, s.topples > p.iters);
    sim_free(&s);
}

/* Float heights keep the engine's determinism: same seed same lattice, and the
 * coloured and sync schemes end identical on 1 and 2 threads (SCA and NO). */
static void test_threads(test_ctx *t)
{
    const scheme_kind schemes[] = {SCHEME_COLOURED, SCHEME_SYNC};
    for (int m = 0; m < 2; m++)
        for (int k = 0; k < 2; k++) {
            ripples_params p = base_params(m ? MODEL_SCA : MODEL_NO, 64, 48);
            p.scheme = schemes[k];
            p.iters = 400013;
            int rc1, rc2, rc3;
            p.threads = 1;
            const uint64_t a = run_checksum(p, &rc1);
            p.threads = 2;
            const uint64_t b = run_checksum(p, &rc2), c = run_checksum(p, &rc3);
            printf("     %s %s: 1 thread %016llx, 2 threads %016llx\n", m ? "sca" : "no ",
                   sim_scheme_name(p.scheme), (unsigned long long)a, (unsigned long long)b);
            CHECK(t, rc1 == 0 && rc2 == 0 && rc3 == 0);
            CHECK(t, a == b && b == c && a != 0);
        }
}

static const test_case cases[] = {
    {"float_layout", test_layout},
    {"float_validation", test_validation},
    {"float_tau_floor_needed", test_tau_floor_needed},
    {"float_threads", test_threads},
};

int main(int argc, char **argv)
{
    return test_run_all(cases, (int)(sizeof cases / sizeof *cases), argc > 1 ? argv[1] : NULL);
}
