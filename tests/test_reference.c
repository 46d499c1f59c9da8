/* test_reference.c - the naive reference (src/engine/reference.c) against the
 * optimised serial scheme: the same lattice bit for bit, the same topples,
 * for both models, every reading of the flux law and both serving orders,
 * with tanh = exact (both call libm's tanh; docs/performance.md, "The naive
 * reference", says where else bits could part).  Run with a substring
 * argument to select tests. */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "config.h"
#include "harness.h"
#include "reference.h"
#include "rng.h"
#include "scheme.h"

/* Sanitizer builds run ~10x slower: the runs are cut by this factor. */
static uint64_t scale(uint64_t n)
{
    return getenv("RIPPLES_SANITIZED") ? n / 10 : n;
}

/* A W x H lattice of heights uniform on [0, amp), from its own stream. */
static double *random_lattice(int W, int H, double amp, uint64_t seed)
{
    double *h = malloc((size_t)W * (size_t)H * sizeof *h);
    rng_t r;
    rng_derive(&r, seed, 99, 0);
    for (size_t i = 0; h && i < (size_t)W * (size_t)H; i++)
        h[i] = amp * rng_uniform(&r);
    return h;
}

/* 1 if the sim's heights are the reference's bit for bit. */
static int same_heights(const sim *s, const ref_sim *r)
{
    const size_t n = (size_t)r->W * (size_t)r->H;
    double *d = malloc(n * sizeof *d);
    if (!d)
        return 0;
    lattice_export(&s->L, d);
    const int same = memcmp(d, r->h, n * sizeof *d) == 0;
    free(d);
    return same;
}

/* Runs the optimised serial scheme and the reference from the same start
 * (init, or the seed's noise when NULL) for `chunks` advances of n
 * iterations each and checks, after the start and after each advance, the
 * same heights, iteration count and topples.  Returns 1 if the lattice
 * changed from its start (so that the comparison is not vacuous). */
static int compare(test_ctx *t, const ripples_params *p, const double *init, int chunks, uint64_t n)
{
    sim s;
    ref_sim r;
    char err[256];
    if (sim_init(&s, p, init) != 0) {
        CHECK(t, !"sim_init");
        return 0;
    }
    if (ref_init(&r, p, init, err, sizeof err) != 0) {
        fprintf(stderr, "  ref_init: %s\n", err);
        CHECK(t, !"ref_init");
        sim_free(&s);
        return 0;
    }
    const uint64_t c0 = lattice_checksum(&s.L);
    CHECK(t, same_heights(&s, &r));
    CHECK(t, s.relax_topples == r.relax_topples);
    int ok = 1;
    for (int k = 1; k <= chunks && ok; k++) {
        CHECK(t, sim_advance(&s, (uint64_t)k * n, (uint64_t)chunks * n) == 0);
        CHECK(t, ref_advance(&r, n) == 0);
        ok = same_heights(&s, &r) && s.t == r.t && s.topples == r.topples;
        if (!ok)
            fprintf(stderr, "  model %d flux %s order %d: differs after %llu iterations "
                    "(topples %llu vs %llu)\n", p->model, model_flux_name(p->flux),
                    p->cascade_order, (unsigned long long)r.t, (unsigned long long)s.topples,
                    (unsigned long long)r.topples);
        CHECK(t, ok);
    }
    const int changed = lattice_checksum(&s.L) != c0;
    sim_free(&s);
    ref_free(&r);
    return changed;
}

/* The model keys every comparison starts from: the defaults, the serial
 * scheme, tanh = exact, a W != H lattice (an x/y swap would show). */
static ripples_params params_for(model_kind m, int flux, int W, int H)
{
    ripples_params p;
    params_defaults(&p);
    p.model = m;
    p.flux = flux;
    p.W = W;
    p.H = H;
    p.scheme = SCHEME_SERIAL;
    p.tanh_mode = TANH_EXACT;
    return p;
}

/* NO, every reading, from a random lattice of relief 2 (slopes where tanh
 * is far from linear), at q0 = 1 and delta 12.5 on 37 x 23. */
static void test_no_readings(test_ctx *t)
{
    double *h0 = random_lattice(37, 23, 2.0, 5);
    for (int flux = FLUX_A; flux <= FLUX_E; flux++) {
        ripples_params p = params_for(MODEL_NO, flux, 37, 23);
        p.q0 = flux == FLUX_B ? 1.0 / p.delta : 1.0; /* B's lift is q0 delta */
        CHECK(t, compare(t, &p, h0, 3, scale(20000)));
    }
    free(h0);
}

/* SCA, every reading, from a random lattice of relief 3 (bonds far past
 * tan 37 deg, so the initial relaxation is a long cascade) at q0 = 1
 * (cascades at most iterations), FIFO and LIFO; topples must happen. */
static void test_sca_readings(test_ctx *t)
{
    double *h0 = random_lattice(31, 19, 3.0, 6);
    for (int order = CASCADE_FIFO; order <= CASCADE_LIFO; order++)
        for (int flux = FLUX_A; flux <= FLUX_E; flux++) {
            ripples_params p = params_for(MODEL_SCA, flux, 31, 19);
            p.q0 = flux == FLUX_B ? 1.0 / p.delta : 1.0; /* B's lift is q0 delta */
            p.cascade_order = order;
            CHECK(t, compare(t, &p, h0, 3, scale(6000)));
            sim s;
            if (sim_init(&s, &p, h0) == 0) {
                CHECK(t, s.relax_topples > 0);
                CHECK(t, sim_advance(&s, 2000, 2000) == 0 && s.topples > 0);
                sim_free(&s);
            }
        }
    free(h0);
}

/* The defaults themselves (flux E, q0 0.3) from the seed's noise, both
 * models: the init stream and the draw are the serial scheme's too. */
static void test_defaults_from_seed(test_ctx *t)
{
    for (int m = MODEL_NO; m <= MODEL_SCA; m++) {
        ripples_params p;
        params_defaults(&p);
        p.model = (model_kind)m;
        p.W = 40;
        p.H = 33;
        p.scheme = SCHEME_SERIAL;
        p.tanh_mode = TANH_EXACT;
        p.seed = 12345;
        CHECK(t, compare(t, &p, NULL, 2, scale(m == MODEL_NO ? 50000 : 20000)));
    }
}

/* Jumps longer than the lattice (delta 40 on W = 11: l up to 80, several
 * wraps) and the smallest lattice, 3 x 3 (every neighbour wraps). */
static void test_wraps(test_ctx *t)
{
    const int sizes[2][2] = {{11, 7}, {3, 3}};
    for (int k = 0; k < 2; k++)
        for (int m = MODEL_NO; m <= MODEL_SCA; m++) {
            const int W = sizes[k][0], H = sizes[k][1];
            double *h0 = random_lattice(W, H, 2.0, 7);
            ripples_params p = params_for((model_kind)m, FLUX_A, W, H);
            p.delta = k == 0 ? 40.0 : 12.5;
            p.q0 = 1.0;
            CHECK(t, compare(t, &p, h0, 2, scale(5000)));
            free(h0);
        }
}

/* The comparison can fail: the reference at another reading than the sim
 * ends elsewhere (so equal lattices above mean equal rules). */
static void test_comparison_sensitive(test_ctx *t)
{
    ripples_params p = params_for(MODEL_NO, FLUX_A, 20, 20);
    ripples_params q = p;
    q.flux = FLUX_E;
    sim s;
    ref_sim r;
    char err[256];
    CHECK(t, sim_init(&s, &p, NULL) == 0);
    CHECK(t, ref_init(&r, &q, NULL, err, sizeof err) == 0);
    CHECK(t, sim_advance(&s, 1000, 1000) == 0 && ref_advance(&r, 1000) == 0);
    CHECK(t, !same_heights(&s, &r));
    sim_free(&s);
    ref_free(&r);
}

/* A cascade beyond max_topples fails in both at the same iteration. */
static void test_blowup_same_iteration(test_ctx *t)
{
    double *h0 = random_lattice(16, 16, 0.5, 8); /* no bond past tan 37 deg */
    ripples_params p = params_for(MODEL_SCA, FLUX_A, 16, 16);
    p.q0 = 1.0;
    p.max_topples = 10;
    sim s;
    ref_sim r;
    char err[256];
    CHECK(t, sim_init(&s, &p, h0) == 0);
    CHECK(t, ref_init(&r, &p, h0, err, sizeof err) == 0);
    const int fs = sim_advance(&s, 100000, 100000), fr = ref_advance(&r, 100000);
    CHECK(t, fs != 0 && fr != 0);
    CHECK(t, s.t == r.t && s.t < 100000);
    sim_free(&s);
    ref_free(&r);
    free(h0);
}

static const test_case cases[] = {
    {"reference_no_readings", test_no_readings},
    {"reference_sca_readings", test_sca_readings},
    {"reference_defaults_from_seed", test_defaults_from_seed},
    {"reference_wraps", test_wraps},
    {"reference_comparison_sensitive", test_comparison_sensitive},
    {"reference_blowup_same_iteration", test_blowup_same_iteration},
};

int main(int argc, char **argv)
{
    return test_run_all(cases, (int)(sizeof cases / sizeof *cases), argc > 1 ? argv[1] : NULL);
}
