/* test_model.c - the model rules against hand-computed values, the invariants
 * of both schemes, and the coloured scheme's thread-count independence.
 * Run with a substring argument to select tests (e.g. "parallel"). */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#ifdef _OPENMP
#include <omp.h>
#endif

#include "cascade.h"
#include "config.h"
#include "harness.h"
#include "lanes.h"
#include "model.h"
#include "observe.h"
#include "run.h"
#include "scheme.h"

/* Sanitizer builds run ~10x slower: long invariant runs are cut by this factor. */
static uint64_t scale(uint64_t n)
{
    return getenv("RIPPLES_SANITIZED") ? n / 10 : n;
}

static ripples_params base_params(model_kind m, int W, int H)
{
    ripples_params p;
    params_defaults(&p);
    p.model = m;
    p.W = W;
    p.H = H;
    p.scheme = SCHEME_SERIAL;
    return p;
}

/* MODEL.md's reading A at q0 = 1 (data/legacy-A.ini): the calibration the
 * hand-computed rule values below were worked out for, and one whose SCA
 * topples at almost every iteration, for the tests that must exercise long
 * cascades (the defaults topple about 0.1 times an iteration). */
static void legacy_a(ripples_params *p)
{
    p->flux = FLUX_A;
    p->q0 = 1.0;
}

static void zero(lattice *L)
{
    for (int y = 0; y < L->H; y++)
        for (int x = 0; x < L->W; x++)
            *lat_at(L, x, y) = 0.0;
}

/* ---------------------------------------------------------------- rules */

/* Flat lattice, D = 0: q = q0 (1 + eps), l = delta; landing split by f. */
static void test_saltation_split(test_ctx *t)
{
    ripples_params p = base_params(MODEL_NO, 10, 3);
    legacy_a(&p);
    p.D = 0.0;
    p.delta = 2.25;
    p.q0 = 1.0;
    p.eps = 0.3;
    lattice L;
    model_coeffs c;
    lattice_init(&L, 10, 3);
    model_coeffs_init(&c, &p);
    model_update(&L, &c, 2, 1, NULL);
    const double q = 1.3;
    CHECK_NEAR(t, *lat_at(&L, 2, 1), -q, 0);
    CHECK_NEAR(t, *lat_at(&L, 4, 1), q * 0.75, 0);
    CHECK_NEAR(t, *lat_at(&L, 5, 1), q * 0.25, 0);
    CHECK_NEAR(t, *lat_at(&L, 3, 1), 0.0, 0);
    CHECK_NEAR(t, *lat_at(&L, 4, 0) + *lat_at(&L, 4, 2), 0.0, 0);
    lattice_free(&L);
}

/* Every reading of the flux law computes the formula docs/model.md gives it,
 * for T over [-1, 1]: lift and jump as written, reading A bit for bit (the
 * expressions MODEL.md writes, in their order of operations), the others
 * within 2 ulps; every lift and jump >= 0; q_max the largest lift. */
static void test_saltation_readings(test_ctx *t)
{
    const double q0 = 0.37, delta = 12.5, eps = 0.3;
    for (int fl = FLUX_A; fl <= FLUX_E; fl++) {
        ripples_params p = base_params(MODEL_NO, 1000, 3);
        p.flux = fl;
        p.q0 = q0;
        p.delta = delta;
        p.eps = eps;
        model_coeffs c;
        model_coeffs_init(&c, &p);
        double qmax = 0;
        for (int i = 0; i <= 2000; i++) {
            const double T = -1.0 + i / 1000.0;
            double q, f, qw, lw;
            const int k = model_saltation_t(&c, p.W, 0, T, &q, &f);
            const double l = k + f; /* x = 0 and l < W: the landing point is l */
            switch (fl) {
            case FLUX_A: qw = q0 * (1.0 + eps - T); lw = delta * (1.0 + T); break;
            case FLUX_B: qw = q0 * delta * (1.0 + eps - T); lw = delta * (1.0 + T); break;
            case FLUX_C: qw = q0; lw = delta * (1.0 + T) * (1.0 + eps - T); break;
            default: qw = q0 * (1.0 + T) * (1.0 + eps - T); lw = delta; break;
            }
            if (fl == FLUX_A) {
                CHECK(t, model_bits(q) == model_bits(qw));
                CHECK(t, model_bits(l) == model_bits(lw) || fabs(l - lw) <= 1e-12 * lw);
            } else {
                CHECK_NEAR(t, q, qw, 4e-16 * fabs(qw));
                CHECK_NEAR(t, l, lw, 1e-12 * (lw + 1));
            }
            CHECK(t, q >= 0 && l >= 0);
            qmax = fmax(qmax, q);
        }
        CHECK(t, c.q_max >= qmax * (1 - 1e-15) && c.q_max <= qmax * (1 + 1e-6));
        CHECK(t, strcmp(model_flux_name(fl), (const char[]){(char)("ABCE"[fl]), 0}) == 0);
    }
}

/* Landing beyond the right edge, with l > W: wraps modulo W. */
static void test_saltation_wrap(test_ctx *t)
{
    ripples_params p = base_params(MODEL_NO, 10, 3);
    legacy_a(&p);
    p.D = 0.0;
    p.delta = 23.5;  /* x + l = 7 + 23.5 = 30.5 -> cells 0 and 1, half each */
    lattice L;
    model_coeffs c;
    lattice_init(&L, 10, 3);
    model_coeffs_init(&c, &p);
    model_update(&L, &c, 7, 0, NULL);
    const double q = 1.3;
    CHECK_NEAR(t, *lat_at(&L, 7, 0), -q, 0);
    CHECK_NEAR(t, *lat_at(&L, 0, 0), q * 0.5, 0);
    CHECK_NEAR(t, *lat_at(&L, 1, 0), q * 0.5, 0);
    /* the landing cell x = W-1 splits onto x = W-1 and x = 0 */
    zero(&L);
    p.delta = 1.75;  /* 7 + 1.75 = 8.75: cells 8 (0.25) and 9 (0.75) */
    model_coeffs_init(&c, &p);
    model_update(&L, &c, 7, 2, NULL);
    CHECK_NEAR(t, *lat_at(&L, 8, 2), q * 0.25, 1e-15);
    CHECK_NEAR(t, *lat_at(&L, 9, 2), q * 0.75, 1e-15);
    zero(&L);
    p.delta = 2.5;  /* 7 + 2.5 = 9.5: cells 9 and 0 */
    model_coeffs_init(&c, &p);
    model_update(&L, &c, 7, 2, NULL);
    CHECK_NEAR(t, *lat_at(&L, 9, 2), q * 0.5, 0);
    CHECK_NEAR(t, *lat_at(&L, 0, 2), q * 0.5, 0);
    lattice_free(&L);
}

/* A NaN tanh (the reference path at a NaN slope: NaN heights) still gives a
 * landing cell in [0, W) through a defined conversion: the sanitizer build
 * (-fsanitize=float-cast-overflow, reports fatal) stops here if it is not. */
static void test_saltation_nan(test_ctx *t)
{
    ripples_params p = base_params(MODEL_NO, 10, 3);
    model_coeffs c;
    model_coeffs_init(&c, &p);
    for (int x = 0; x < 10; x++) {
        double q, f;
        const int k = model_saltation_t(&c, 10, x, NAN, &q, &f);
        CHECK(t, k >= 0 && k < 10);
    }
}

/* A slope s = 0.5 sets T = tanh(0.5) in both q and l. */
static void test_saltation_slope(test_ctx *t)
{
    ripples_params p = base_params(MODEL_NO, 12, 3);
    legacy_a(&p);
    p.D = 0.0;
    p.delta = 2.0;
    p.eps = 0.3;
    p.q0 = 0.5;
    lattice L;
    model_coeffs c;
    lattice_init(&L, 12, 3);
    model_coeffs_init(&c, &p);
    *lat_at(&L, 4, 1) = 1.0;  /* h(x+1) - h(x-1) = 1 at x = 3 */
    model_update(&L, &c, 3, 1, NULL);
    const double T = tanh(0.5), q = 0.5 * (1.3 - T), l = 2.0 * (1.0 + T);
    const double xl = 3.0 + l;
    const int k = (int)floor(xl);
    const double f = xl - k;
    CHECK(t, k == 5);
    CHECK_NEAR(t, *lat_at(&L, 3, 1), -q, 1e-15);
    CHECK_NEAR(t, *lat_at(&L, 5, 1), q * (1 - f), 1e-15);
    CHECK_NEAR(t, *lat_at(&L, 6, 1), q * f, 1e-15);
    CHECK_NEAR(t, *lat_at(&L, 4, 1), 1.0, 0);
    lattice_free(&L);
}

/* Creep alone (q0 = 0): the site relaxes by D towards the weighted neighbour
 * mean; edge neighbours pay D/6, diagonal ones D/12 of their difference. */
static void test_creep_weights(test_ctx *t)
{
    ripples_params p = base_params(MODEL_NO, 5, 5);
    p.q0 = 0.0;
    p.D = 0.4;
    lattice L;
    model_coeffs c;
    lattice_init(&L, 5, 5);
    model_coeffs_init(&c, &p);
    *lat_at(&L, 2, 2) = 1.0;
    *lat_at(&L, 3, 2) = 0.5;  /* an edge neighbour that is not flat */
    model_update(&L, &c, 2, 2, NULL);
    const double D = 0.4;
    const double gain = D / 6 * (0.5 - 1) + 3 * D / 6 * (0 - 1) + 4 * D / 12 * (0 - 1);
    CHECK_NEAR(t, *lat_at(&L, 2, 2), 1.0 + gain, 1e-15);
    CHECK_NEAR(t, *lat_at(&L, 3, 2), 0.5 - D / 6 * (0.5 - 1), 1e-15);
    CHECK_NEAR(t, *lat_at(&L, 1, 2), D / 6, 1e-15);
    CHECK_NEAR(t, *lat_at(&L, 2, 1), D / 6, 1e-15);
    CHECK_NEAR(t, *lat_at(&L, 2, 3), D / 6, 1e-15);
    CHECK_NEAR(t, *lat_at(&L, 1, 1), D / 12, 1e-15);
    CHECK_NEAR(t, *lat_at(&L, 3, 3), D / 12, 1e-15);
    CHECK_NEAR(t, *lat_at(&L, 1, 3), D / 12, 1e-15);
    CHECK_NEAR(t, *lat_at(&L, 3, 1), D / 12, 1e-15);
    CHECK_NEAR(t, *lat_at(&L, 0, 0), 0.0, 0);
    double sum = 0;
    for (int y = 0; y < 5; y++)
        for (int x = 0; x < 5; x++)
            sum += *lat_at(&L, x, y);
    CHECK_NEAR(t, sum, 1.5, 1e-15);
    /* creep across the periodic corner: site (0, 0) pays (4, 4) */
    zero(&L);
    *lat_at(&L, 4, 4) = 1.0;
    model_update(&L, &c, 0, 0, NULL);
    CHECK_NEAR(t, *lat_at(&L, 0, 0), D / 12, 1e-15);
    CHECK_NEAR(t, *lat_at(&L, 4, 4), 1.0 - D / 12, 1e-15);
    lattice_free(&L);
}

/* ---------------------------------------------------------------- cascade */

static ripples_params sca45(int W, int H)
{
    ripples_params p = base_params(MODEL_SCA, W, H);
    p.theta_r = 45.0;  /* tan = 1 up to round-off */
    p.tau = 1e-9;
    return p;
}

/* A profile with exactly one bond steeper than the angle of repose. */
static void test_one_topple(test_ctx *t)
{
    ripples_params p = sca45(8, 3);
    lattice L;
    model_coeffs c;
    worklist w;
    lattice_init(&L, 8, 3);
    model_coeffs_init(&c, &p);
    worklist_init(&w, 24);
    const double prof[8] = {0, 0.9, 1.8, 2.9, 2.0, 1.1, 0.2, 0};
    for (int y = 0; y < 3; y++)
        for (int x = 0; x < 8; x++)
            *lat_at(&L, x, y) = prof[x];
    worklist_push(&w, &L, 2, 1);
    uint64_t n = 0;
    CHECK(t, cascade_run(&w, &L, &c, &n) == 0);
    CHECK(t, n == 1);
    const double m = 0.5 * (1.1 - c.tan_r);
    CHECK_NEAR(t, *lat_at(&L, 2, 1), 1.8 + m, 1e-15);
    CHECK_NEAR(t, *lat_at(&L, 3, 1), 2.9 - m, 1e-15);
    CHECK_NEAR(t, fabs(*lat_at(&L, 3, 1) - *lat_at(&L, 2, 1)), c.tan_r, 1e-15);
    CHECK_NEAR(t, *lat_at(&L, 3, 0), 2.9, 0);
    worklist_free(&w);
    lattice_free(&L);
}

/* row_prefetch_step walks its rows line by line, per_step lines a step,
 * wrapping from row H - 1 to row 0, and stops once every row is asked for:
 * 4 rows of a 13-column lattice from row 7 of 9 (2 lines of doubles or 1
 * of floats each) take 3 steps of 3 lines (doubles) and end on row 2. */
static void test_row_prefetch(test_ctx *t)
{
    lattice L;
    CHECK(t, lattice_init(&L, 13, 9) == 0);
    row_prefetch pf = {&L, 7, 4, 3, 0};
    int steps = 0;
    while (pf.rows_left > 0 && steps < 100) {
        row_prefetch_step(&pf);
        steps++;
    }
#ifdef __GNUC__
    const int lines = 4 * (int)((13 * sizeof(height_t) + 63) / 64);
    CHECK(t, steps == (lines + 2) / 3 && pf.y == 2 && pf.off == 0);
#else
    CHECK(t, steps == 1);
#endif
    row_prefetch_step(&pf); /* nothing left: no change */
    CHECK(t, pf.rows_left == 0);
    lattice_free(&L);
}

/* Queues the touched sites ts of an update on s's worklist and runs their
 * cascade to the end, which must succeed; its topples in *n. */
static void run_touched(test_ctx *t, sim *s, const touched_sites *ts, uint64_t *n)
{
    *n = 0;
    worklist_push_all(&s->wl, s->L.flags, ts->i, ts->n);
    CHECK(t, cascade_run(&s->wl, &s->L, &s->c, n) == 0);
}

/* cascade_quiet says "nothing to topple" exactly when the cascade from an
 * update's touched sites would topple nothing: after each of 3000 updates
 * on a 13 x 9 lattice (sites on every edge, so every wrap
 * of the bond lookup is used) the cascade is run anyway and must topple nothing and
 * leave the lattice as it was if and only if the test said quiet; both
 * answers must occur.  A touched site on a window edge is never quiet. */
static void test_cascade_quiet(test_ctx *t)
{
    ripples_params p = base_params(MODEL_SCA, 13, 9);
    p.q0 = 1.0; /* reading E at q0 = 1: quiet and toppling updates alike */
    sim s;
    CHECK(t, sim_init(&s, &p, NULL) == 0);
    rng_t r;
    rng_derive(&r, 3, 4, 5);
    int quiet = 0, loud = 0, wrong = 0;
    for (int it = 0; it < 3000; it++) {
        int x, y;
        scheme_draw_site(&r, 13, 0, 9, 9, &x, &y);
        touched_sites ts;
        model_update(&s.L, &s.c, x, y, &ts);
        const int q = cascade_quiet(&s.L, &s.c, &ts);
        const uint64_t c0 = lattice_checksum(&s.L);
        uint64_t n;
        run_touched(t, &s, &ts, &n);
        const int none = n == 0 && lattice_checksum(&s.L) == c0;
        wrong += q != none;
        quiet += q;
        loud += !q;
    }
    CHECK(t, wrong == 0 && quiet > 100 && loud > 100);
    /* a quiet update again, then its site marked as a window edge */
    for (int it = 0; it < 1000; it++) {
        int x, y;
        scheme_draw_site(&r, 13, 0, 9, 9, &x, &y);
        touched_sites ts;
        model_update(&s.L, &s.c, x, y, &ts);
        if (cascade_quiet(&s.L, &s.c, &ts)) {
            s.L.flags[ts.i[0]] |= LAT_EDGE_YP;
            CHECK(t, !cascade_quiet(&s.L, &s.c, &ts));
            s.L.flags[ts.i[0]] &= (uint8_t)~LAT_EDGE_YP;
            break;
        }
        uint64_t n;
        run_touched(t, &s, &ts, &n);
    }
    sim_free(&s);
}

/* cascade_quiet's interior test (cascade_quiet_interior: the bonds without
 * wrap lookups) gives the answer of the one-site-at-a-time test
 * (cascade_quiet_sites) on the same touched sites: after each of 20000
 * updates on a 23 x 17 lattice (reading E, q0 = 0.5: quiet and toppling
 * updates alike), with window marks on a random pair of whole rows in a
 * tenth of them and a NaN height in the 5 x 5 block around the site in
 * another tenth.  The interior test must be used in most updates, and give
 * both answers. */
static void test_cascade_quiet_interior(test_ctx *t)
{
    ripples_params p = base_params(MODEL_SCA, 23, 17);
    p.q0 = 0.5;
    sim s;
    CHECK(t, sim_init(&s, &p, NULL) == 0);
    lattice *L = &s.L;
    rng_t r;
    rng_derive(&r, 7, 8, 9);
    int interior = 0, quiet = 0, wrong = 0;
    for (int it = 0; it < 20000; it++) {
        int x, y;
        scheme_draw_site(&r, 23, 0, 17, 17, &x, &y);
        touched_sites ts;
        model_update(L, &s.c, x, y, &ts);
        const uint64_t u = rng_next(&r);
        const int mark = u % 10 == 0, nan = u % 10 == 1;
        const int y1 = (int)((u >> 8) % 17), y2 = (y1 + 1 + (int)((u >> 16) % 8)) % 17;
        uint8_t *f1 = L->flags + (ptrdiff_t)y1 * L->stride, *f2 = L->flags + (ptrdiff_t)y2 * L->stride;
        height_t *hn = lat_at(L, (x + (int)((u >> 24) % 5) - 2 + 23) % 23,
                              (y + (int)((u >> 32) % 5) - 2 + 17) % 17);
        const height_t hsave = *hn;
        for (int i = 0; mark && i < L->W; i++) {
            f1[i] |= LAT_EDGE_YM;
            f2[i] |= LAT_EDGE_YP;
        }
        if (nan)
            *hn = NAN;
        const int a = cascade_quiet(L, &s.c, &ts), b = cascade_quiet_sites(L, &s.c, &ts);
        wrong += a != b;
        interior += touched_interior(L, &ts);
        quiet += a;
        *hn = hsave;
        for (int i = 0; mark && i < L->W; i++) {
            f1[i] &= (uint8_t)~LAT_EDGE_YM;
            f2[i] &= (uint8_t)~LAT_EDGE_YP;
        }
        uint64_t n;
        if (!b) /* relax, so that later updates find quiet neighbourhoods too */
            run_touched(t, &s, &ts, &n);
    }
    CHECK(t, wrong == 0);
    CHECK(t, interior > 8000 && quiet > 2000 && quiet < 18000);
    if (wrong || interior <= 8000 || quiet <= 2000 || quiet >= 18000)
        printf("  wrong %d interior %d quiet %d of 20000\n", wrong, interior, quiet);
    sim_free(&s);
}

/* A single peak: the first served site topples its 4 bonds in the order
 * +x, -x, +y, -y (hand-computed), then the cascade runs to a stable state. */
static void test_cascade(test_ctx *t)
{
    ripples_params p = base_params(MODEL_SCA, 7, 7);
    p.theta_r = 36.869897645844021;  /* tan = 0.75 */
    lattice L;
    model_coeffs c;
    worklist w;
    lattice_init(&L, 7, 7);
    worklist_init(&w, 49);
    p.max_topples = 3;  /* stop after the first served site (4 topples) */
    model_coeffs_init(&c, &p);
    *lat_at(&L, 3, 3) = 2.0;
    worklist_push(&w, &L, 3, 3);
    uint64_t n = 0;
    CHECK(t, cascade_run(&w, &L, &c, &n) == -1);
    CHECK(t, n == 4);
    CHECK_NEAR(t, *lat_at(&L, 3, 3), 0.828125, 1e-12);
    CHECK_NEAR(t, *lat_at(&L, 4, 3), 0.625, 1e-12);
    CHECK_NEAR(t, *lat_at(&L, 2, 3), 0.3125, 1e-12);
    CHECK_NEAR(t, *lat_at(&L, 3, 4), 0.15625, 1e-12);
    CHECK_NEAR(t, *lat_at(&L, 3, 2), 0.078125, 1e-12);
    int clean = 1;
    for (int i = 0; i < 7 * (int)L.stride; i++)
        clean &= (L.flags[i] & (FLAG_QUEUED | FLAG_DEFERRED)) == 0;
    CHECK(t, clean);  /* an aborted cascade leaves no queued flags */

    /* the full cascade from the same peak */
    zero(&L);
    p.max_topples = 1000000;
    model_coeffs_init(&c, &p);
    *lat_at(&L, 3, 3) = 4.0;
    worklist_push(&w, &L, 3, 3);
    n = 0;
    CHECK(t, cascade_run(&w, &L, &c, &n) == 0);
    CHECK(t, n > 4);
    CHECK(t, max_bond_slope(&L) <= c.thresh);
    observables o;
    observe(&L, &o);
    CHECK_NEAR(t, o.mass, 4.0, 1e-13);
    CHECK(t, o.hmax < 4.0 && o.hmin >= 0.0);
    worklist_free(&w);
    lattice_free(&L);
}

/* The cascade finds a corner site's neighbours across both periodic edges:
 * the site bits of the flag bytes (lattice.h) stand in for the wrap.  The
 * first serve of a peak at each corner topples +x, -x, +y, -y in that order
 * with the same values as at the centre (test_cascade). */
static void test_cascade_wraps(test_ctx *t)
{
    ripples_params p = base_params(MODEL_SCA, 7, 5);
    p.theta_r = 36.869897645844021;  /* tan = 0.75 */
    p.max_topples = 3;               /* stop after the first served site */
    lattice L;
    model_coeffs c;
    worklist w;
    lattice_init(&L, 7, 5);
    worklist_init(&w, 35);
    model_coeffs_init(&c, &p);
    const int cx[4] = {0, 6, 0, 6}, cy[4] = {0, 0, 4, 4};
    for (int k = 0; k < 4; k++) {
        zero(&L);
        const int x = cx[k], y = cy[k];
        *lat_at(&L, x, y) = 2.0;
        worklist_push(&w, &L, x, y);
        uint64_t n = 0;
        CHECK(t, cascade_run(&w, &L, &c, &n) == -1 && n == 4);
        CHECK_NEAR(t, *lat_at(&L, x, y), 0.828125, 1e-12);
        CHECK_NEAR(t, *lat_at(&L, (x + 1) % 7, y), 0.625, 1e-12);
        CHECK_NEAR(t, *lat_at(&L, (x + 6) % 7, y), 0.3125, 1e-12);
        CHECK_NEAR(t, *lat_at(&L, x, (y + 1) % 5), 0.15625, 1e-12);
        CHECK_NEAR(t, *lat_at(&L, x, (y + 4) % 5), 0.078125, 1e-12);
    }
    worklist_free(&w);
    lattice_free(&L);
}

/* lattice_init marks each site's position in its flag byte: LAT_X_LAST at
 * x = W-1, LAT_X_FIRST at x = 0, LAT_Y_LAST at y = H-1, LAT_Y_FIRST at y = 0,
 * nothing else (3 x 3: every site is on an edge; 9 x 4: inner ones too). */
static void test_site_bits(test_ctx *t)
{
    const int sizes[2][2] = {{3, 3}, {9, 4}};
    for (int k = 0; k < 2; k++) {
        lattice L;
        const int W = sizes[k][0], H = sizes[k][1];
        CHECK(t, lattice_init(&L, W, H) == 0);
        int good = 1;
        for (int y = 0; y < H; y++)
            for (int x = 0; x < W; x++) {
                const unsigned want = (x == W - 1 ? LAT_X_LAST : 0) | (x == 0 ? LAT_X_FIRST : 0) |
                                      (y == H - 1 ? LAT_Y_LAST : 0) | (y == 0 ? LAT_Y_FIRST : 0);
                good &= L.flags[(ptrdiff_t)y * L.stride + x] == want;
            }
        CHECK(t, good);
        lattice_free(&L);
    }
}

/* Two sims of *p (which must outlive them) and two copies of one stream,
 * for the tests that run a scheme loop against its plain form. */
static void twin_sims(test_ctx *t, const ripples_params *p, sim *a, sim *b, rng_t *ra, rng_t *rb)
{
    CHECK(t, sim_init(a, p, NULL) == 0 && sim_init(b, p, NULL) == 0);
    rng_derive(ra, 7, 1, 2);
    *rb = *ra;
}

/* The batched NO loop (no_updates_k: tanh of a batch of slopes taken
 * ahead, each slope's bits checked again before use) ends bit for bit where
 * the plain loop of model_update_k with the same draws ends, for both tanh
 * forms and the serial scheme's, the bands' and an odd batch.  On a 5 x 3
 * lattice nearly every batch changes a later slope (the recheck path); on
 * 40 x 30 few do; n = 100003 leaves a partial batch for each. */
static void test_no_batch_identical(test_ctx *t)
{
    const int sizes[2][2] = {{5, 3}, {40, 30}};
    const int batches[] = {NO_BATCH, NO_BAND_BATCH, 3};
    for (int k = 0; k < 2; k++)
        for (int v = 0; v < 6; v++) { /* (tanh form, batch) */
            const int fast = v / 3, batch = batches[v % 3];
            ripples_params p = base_params(MODEL_NO, sizes[k][0], sizes[k][1]);
            p.tanh_mode = fast ? TANH_FAST : TANH_EXACT;
            sim a, b;
            rng_t ra, rb;
            twin_sims(t, &p, &a, &b, &ra, &rb);
            const uint64_t n = 100003;
            row_prefetch pf = {&a.L, 1, p.H, 2, 0}; /* a hint: changes nothing */
            no_updates_k(&a.L, &a.c, &ra, n, 0, p.H, fast, batch, 1, &pf);
            for (uint64_t i = 0; i < n; i++) {
                int x, y;
                scheme_draw_site(&rb, (uint32_t)p.W, 0, (uint32_t)p.H, p.H, &x, &y);
                model_update_k(&b.L, &b.c, x, y, NULL, fast);
            }
            CHECK(t, lattice_checksum(&a.L) == lattice_checksum(&b.L));
            CHECK(t, memcmp(&ra, &rb, sizeof ra) == 0);
            sim_free(&a);
            sim_free(&b);
        }
}

/* observe() keeps partial sums, minima and maxima in lanes (observe.c)
 * against one plain scan: the same hmax and hmin (exact: order does not
 * matter to them), mass and roughness within 1e-12 relative, for widths
 * below, at and around the lane count (the tail after the last whole lane
 * group) with the extremes placed in the tail and in the lanes; and a NaN
 * anywhere makes the state not finite. */
static void test_observe_lanes(test_ctx *t)
{
    const int widths[] = {3, 7, 8, 9, 15, 16, 17, 150, 157};
    uint64_t st = 12345;
    for (size_t k = 0; k < sizeof widths / sizeof widths[0]; k++) {
        const int W = widths[k], H = 5;
        lattice L;
        CHECK(t, lattice_init(&L, W, H) == 0);
        for (int y = 0; y < H; y++)
            for (int x = 0; x < W; x++) {
                st = st * 6364136223846793005ULL + 1442695040888963407ULL;
                *lat_at(&L, x, y) = (height_t)((double)(st >> 11) * 0x1p-53 - 0.5 + 3.0 * y);
            }
        *lat_at(&L, W - 1, 1) = 40.0;        /* maximum in the tail (or last lane) */
        *lat_at(&L, W / 2, 3) = -40.0;       /* minimum inside a lane group */
        double hmax = -HUGE_VAL, hmin = HUGE_VAL, sum = 0.0;
        for (int y = 0; y < H; y++)
            for (int x = 0; x < W; x++) {
                const double v = *lat_at(&L, x, y);
                hmax = v > hmax ? v : hmax;
                hmin = v < hmin ? v : hmin;
                sum += v;
            }
        const double mean = sum / (W * H);
        double ss = 0.0;
        for (int y = 0; y < H; y++)
            for (int x = 0; x < W; x++)
                ss += (*lat_at(&L, x, y) - mean) * (*lat_at(&L, x, y) - mean);
        observables o;
        observe(&L, &o);
        CHECK(t, o.hmax == 40.0 && o.hmax == hmax && o.hmin == -40.0 && o.hmin == hmin);
        CHECK(t, fabs(o.mass - sum) <= 1e-12 * fabs(sum) + 1e-12);
        CHECK(t, fabs(o.rough - sqrt(ss / (W * H))) <= 1e-12 * o.rough);
        CHECK(t, o.finite);
        *lat_at(&L, W - 1, H - 1) = (height_t)NAN;
        observe(&L, &o);
        CHECK(t, !o.finite);
        lattice_free(&L);
    }
}

/* The plain SCA loop sca_updates_k stands for: draw, update, queue the
 * touched sites, cascade, record; stops after the first failed cascade.
 * Returns 0 or -1, with the iterations done in *done. */
static int sca_plain(sim *b, rng_t *rb, uint64_t n, aval_stats *aval, uint64_t *topples,
                     uint64_t *done, int fast)
{
    touched_sites ts;
    for (uint64_t i = 0; i < n; i++) {
        int x, y;
        scheme_draw_site(rb, (uint32_t)b->L.W, 0, (uint32_t)b->L.H, b->L.H, &x, &y);
        model_update_k(&b->L, &b->c, x, y, &ts, fast);
        worklist_push_all(&b->wl, b->L.flags, ts.i, ts.n);
        const uint64_t n0 = *topples;
        const int failed = cascade_run(&b->wl, &b->L, &b->c, topples) != 0;
        aval_record(aval, *topples - n0, b->wl.moved);
        if (failed) {
            *done = i + 1;
            return -1;
        }
    }
    *done = n;
    return 0;
}

/* sca_updates_k, which takes the next site's tanh before the cascade runs
 * and uses it only if the slope kept its bits, against the plain loop: same
 * lattice, topples, avalanche records and stream, on 5x3 (where a cascade
 * almost always changes the next slope) and 40x30, both tanh forms; and with
 * max_topples = 20 the same failing iteration and the same lattice. */
static void test_sca_lookahead_identical(test_ctx *t)
{
    const int sizes[2][2] = {{5, 3}, {40, 30}};
    for (int k = 0; k < 2; k++)
        for (int fast = 0; fast < 2; fast++)
            for (int fail = 0; fail < 2; fail++) {
                ripples_params p = base_params(MODEL_SCA, sizes[k][0], sizes[k][1]);
                legacy_a(&p);
                p.tanh_mode = fast ? TANH_FAST : TANH_EXACT;
                sim a, b;
                rng_t ra, rb;
                twin_sims(t, &p, &a, &b, &ra, &rb);
                if (fail)
                    a.c.max_topples = b.c.max_topples = 20;
                const uint64_t n = 20011;
                aval_stats va = {0}, vb = {0};
                uint64_t ta = 0, tb = 0, da = 0, db = 0;
                row_prefetch pf = {&a.L, 1, p.H, 2, 0};
                const int rca = sca_updates_k(&a.L, &a.c, &ra, n, 0, p.H, &a.wl, &va, &ta, &da, fast,
                                              1, &pf);
                const int rcb = sca_plain(&b, &rb, n, &vb, &tb, &db, fast);
                CHECK(t, rca == rcb && rca == (fail ? -1 : 0));
                CHECK(t, da == db && (fail ? da < n : da == n));
                CHECK(t, ta == tb && ta > 0);
                CHECK(t, memcmp(&va, &vb, sizeof va) == 0);
                CHECK(t, lattice_checksum(&a.L) == lattice_checksum(&b.L));
                if (!fail) /* on a failure sca_updates_k may have drawn the next site */
                    CHECK(t, memcmp(&ra, &rb, sizeof ra) == 0);
                CHECK(t, a.wl.count == 0 && b.wl.count == 0);
                sim_free(&a);
                sim_free(&b);
            }
}

/* ---------------------------------------------------------------- invariants */

/* Mass is conserved to round-off over 1e7 iterations (both models).  Bound:
 * an SCA iteration does ~100 additions (11 sites, ~40 topples of 2 sites) of
 * magnitude <= relief, each rounded by <= 2^-53 relative; 1e9 such errors in a
 * random walk sum to ~sqrt(1e9) * 1.1e-16 * relief = 3.5e-12 * relief (measured:
 * 2.5e-12 * relief).  The tolerance 1e-10 * relief leaves a factor 30 and still
 * fails for any real leak (one lost landing is ~1 height unit).
 *
 * Float heights (-DRIPPLES_FLOAT) round every store instead: an error of at
 * most half an ulp, <= 2^-24 max|h|, std <= 2^-24 max|h| / sqrt(3).  A store
 * count of 11 per update + 2 per topple gives a random walk of
 * sqrt(stores) * 2^-24 max|h| / sqrt(3); the tolerance is 8 sqrt(stores)
 * 2^-24 max|h| (~14 sigma: the roundings are not quite unbiased, measured
 * drift at 1e7 iterations is 2-12x below it), ~0.05 here: still 20x under
 * one lost landing (q0 = 1). */
static double mass_tol(const sim *s, const observables *o1)
{
#ifdef RIPPLES_FLOAT
    const double stores = 11.0 * (double)s->t + 2.0 * (double)(s->topples + s->relax_topples);
    return 8.0 * sqrt(stores) * ldexp(fmax(fabs(o1->hmax), fabs(o1->hmin)), -24);
#else
    (void)s;
    return 1e-10 * o1->relief;
#endif
}

/* The rounding slack of a stored bond over the cascade's threshold: 0 for
 * double heights.  Float: the cascade tests a served site's bonds with its
 * height in a double register and stores it once, after its 4 bonds, so a bond
 * it left at <= thresh may read up to half an ulp steeper, <= 2^-24 max|h|. */
static double bond_slack(const lattice *L)
{
#ifdef RIPPLES_FLOAT
    observables o;
    observe(L, &o);
    return ldexp(fmax(fabs(o.hmax), fabs(o.hmin)), -24);
#else
    (void)L;
    return 0.0;
#endif
}

/* Runs *p from its initial state: mass conserved within mass_tol, and the
 * relief grew tenfold (something happened). */
static void check_mass_p(test_ctx *t, ripples_params p)
{
    const model_kind m = p.model;
    const scheme_kind sch = p.scheme;
    sim s;
    CHECK(t, sim_init(&s, &p, NULL) == 0);
    observables o0, o1;
    observe(&s.L, &o0);
    CHECK(t, sim_advance(&s, p.iters, p.iters) == 0);
    CHECK(t, s.t == p.iters);
    observe(&s.L, &o1);
    const double tol = mass_tol(&s, &o1);
    printf("     mass %s/%s: %.17g -> %.17g (drift %.3g, tol %.3g, relief %.4g)\n",
           m == MODEL_NO ? "no" : "sca", sch == SCHEME_SERIAL ? "serial" : "coloured", o0.mass,
           o1.mass, o1.mass - o0.mass, tol, o1.relief);
    CHECK_NEAR(t, o1.mass, o0.mass, tol);
    CHECK(t, o1.relief > 10 * o0.relief);  /* something happened: ripples grew */
    sim_free(&s);
}

static void check_mass(test_ctx *t, model_kind m, scheme_kind sch, uint64_t iters)
{
    ripples_params p = base_params(m, 150, 150);
    p.scheme = sch;
    p.threads = 2;
    p.iters = iters;
    check_mass_p(t, p);
}

static void test_mass_no(test_ctx *t) { check_mass(t, MODEL_NO, SCHEME_SERIAL, scale(10000000)); }
static void test_mass_sca(test_ctx *t) { check_mass(t, MODEL_SCA, SCHEME_SERIAL, scale(10000000)); }
static void test_mass_coloured(test_ctx *t)
{
    check_mass(t, MODEL_SCA, SCHEME_COLOURED, scale(10000000));
}

/* After every SCA iteration (serial) no bond exceeds tan(theta_r) + tau. */
static void test_stable_every_iteration(test_ctx *t)
{
    ripples_params p = base_params(MODEL_SCA, 40, 32);
    legacy_a(&p);
    p.iters = scale(200000);
    sim s;
    CHECK(t, sim_init(&s, &p, NULL) == 0);
    double worst = 0;
    for (uint64_t i = 1; i <= p.iters; i++) {
        sim_advance(&s, i, p.iters);
        double m = max_bond_slope(&s.L) - bond_slack(&s.L);
        worst = m > worst ? m : worst;
    }
    printf("     steepest bond (less rounding slack) %.17g, threshold %.17g, %llu topples\n",
           worst, s.c.thresh, (unsigned long long)s.topples);
    CHECK(t, worst <= s.c.thresh);
    CHECK(t, worst > s.c.tan_r - 1e-6);  /* bonds do reach the angle of repose */
    CHECK(t, s.topples > p.iters);
    sim_free(&s);
}

/* After every coloured phase no bond anywhere exceeds the threshold. */
static void test_stable_every_phase(test_ctx *t)
{
    ripples_params p = base_params(MODEL_SCA, 48, 40);
    p.scheme = SCHEME_COLOURED;
    p.threads = 2;
    p.bands = 8;  /* 5-row bands, margin 2: deferrals happen */
    p.iters = scale(400000);
    sim s;
    CHECK(t, sim_init(&s, &p, NULL) == 0);
    double worst = 0;
    uint64_t phases = 0;
    int marks_clean = 1;
    while (s.t < p.iters) {
        sim_advance(&s, s.t + 1, p.iters);  /* one phase */
        double m = max_bond_slope(&s.L) - bond_slack(&s.L);
        worst = m > worst ? m : worst;
        phases++;
        /* no queued, deferred or window bit is left between phases */
        for (int y = 0; y < s.L.H; y++)
            for (int x = 0; x < s.L.W; x++)
                marks_clean &= (s.L.flags[(ptrdiff_t)y * s.L.stride + x] &
                                (FLAG_QUEUED | FLAG_DEFERRED | LAT_EDGE_YP | LAT_EDGE_YM)) == 0;
    }
    CHECK(t, marks_clean);
    printf("     %llu phases, steepest bond %.17g, threshold %.17g, %llu deferred\n",
           (unsigned long long)phases, worst, s.c.thresh, (unsigned long long)s.deferred);
    CHECK(t, worst <= s.c.thresh);
    CHECK(t, s.deferred > 0);  /* the deferral path was exercised */
    CHECK(t, s.t == p.iters);
    sim_free(&s);
}

static uint64_t run_checksum(ripples_params p)
{
    sim s;
    if (sim_init(&s, &p, NULL) != 0)
        return 0;
    sim_advance(&s, p.iters, p.iters);
    uint64_t h = lattice_checksum(&s.L);
    sim_free(&s);
    return h;
}

/* Same seed, same lattice; another seed, another lattice (both schemes). */
static void test_determinism(test_ctx *t)
{
    for (int sch = 0; sch < 2; sch++) {
        ripples_params p = base_params(MODEL_SCA, 60, 48);
        p.scheme = (scheme_kind)sch;
        p.iters = 300000;
        p.threads = 2;
        uint64_t a = run_checksum(p), b = run_checksum(p);
        p.seed = 2;
        uint64_t c = run_checksum(p);
        CHECK(t, a == b);
        CHECK(t, a != c);
        CHECK(t, a != 0);
    }
}

/* Sampling does not change the run: advancing in many small steps ends on the
 * same lattice as one call (serial and coloured, SCA and NO; for coloured NO
 * the steps mix the one-region path of full phases with the general loop). */
static void test_sampling_invariance(test_ctx *t)
{
    for (int k = 0; k < 4; k++) {
        const int sch = k % 2;
        ripples_params p = base_params(k < 2 ? MODEL_SCA : MODEL_NO, 50, 40);
        p.scheme = (scheme_kind)sch;
        p.iters = 200017;  /* not a multiple of the phase: the last phase is partial */
        p.threads = 2;
        uint64_t one = run_checksum(p);
        sim s;
        CHECK(t, sim_init(&s, &p, NULL) == 0);
        for (uint64_t stop = 777; s.t < p.iters; stop += 777)
            sim_advance(&s, stop, p.iters);
        CHECK(t, s.t == p.iters);
        CHECK(t, lattice_checksum(&s.L) == one);
        sim_free(&s);
    }
}

/* ---------------------------------------------------------------- parallel */

/* The coloured scheme ends on the same lattice for 1, 2, 3 and 16 threads. */
static void check_threads(test_ctx *t, model_kind m, int shift)
{
    ripples_params p = base_params(m, 96, 64);
    p.scheme = SCHEME_COLOURED;
    p.shift = shift;
    p.iters = scale(2000000) + 13;
    const int counts[] = {1, 2, 3, 16};
    uint64_t ref = 0;
    for (int i = 0; i < 4; i++) {
        p.threads = counts[i];
        uint64_t h = run_checksum(p);
        printf("     %s shift=%d threads=%2d checksum %016llx\n", m == MODEL_NO ? "no " : "sca",
               shift, counts[i], (unsigned long long)h);
        if (i == 0)
            ref = h;
        CHECK(t, h == ref);
    }
}

static void test_parallel_threads_sca(test_ctx *t) { check_threads(t, MODEL_SCA, 1); }

/* Every reading of the flux law (the other tests run the default one): the
 * coloured scheme is thread-count independent, and the serial reference
 * conserves mass (SCA, 64 x 48). */
static void test_parallel_threads_readings(test_ctx *t)
{
    for (int fl = FLUX_A; fl <= FLUX_E; fl++) {
        ripples_params p = base_params(MODEL_SCA, 64, 48);
        p.flux = fl;
        p.q0 = 0.3;
        p.scheme = SCHEME_COLOURED;
        p.iters = scale(400000) + 7;
        p.threads = 1;
        const uint64_t h1 = run_checksum(p);
        p.threads = 3;
        const uint64_t h3 = run_checksum(p);
        printf("     flux %s threads 1, 3: %016llx %016llx\n", model_flux_name(fl),
               (unsigned long long)h1, (unsigned long long)h3);
        CHECK(t, h1 == h3);
        p.scheme = SCHEME_SERIAL;
        check_mass_p(t, p);
    }
}
static void test_parallel_threads_no(test_ctx *t) { check_threads(t, MODEL_NO, 0); }
static void test_parallel_threads_no_shift(test_ctx *t) { check_threads(t, MODEL_NO, 1); }

/* sim_set_threads between advances (`ripples run` hands a core to its
 * sampler's worker for a while): the coloured scheme (NO and SCA) and the
 * sync one, created with 3 threads and advanced in steps on 1, 2, 3 and
 * all of them in turn, end on the lattice of one advance on 3. */
static void test_parallel_active_threads(test_ctx *t)
{
    for (int k = 0; k < 3; k++) {
        ripples_params p = base_params(k == 1 ? MODEL_NO : MODEL_SCA, 96, 64);
        p.scheme = k == 2 ? SCHEME_SYNC : SCHEME_COLOURED;
        p.iters = scale(k == 2 ? 200000 : 1000000) + 13;
        p.threads = 3;
        const uint64_t one = run_checksum(p);
        sim s;
        CHECK(t, sim_init(&s, &p, NULL) == 0);
        const uint64_t step = p.iters / 7 + 1;
        for (int i = 0; s.t < p.iters; i++) {
            sim_set_threads(&s, i % 4);
            const uint64_t stop = s.t + step < p.iters ? s.t + step : p.iters;
            CHECK(t, sim_advance(&s, stop, p.iters) == 0);
        }
        const uint64_t h = lattice_checksum(&s.L);
        printf("     %s %s: one advance %016llx, threads varied %016llx\n",
               k == 1 ? "no " : "sca", k == 2 ? "sync" : "coloured", (unsigned long long)one,
               (unsigned long long)h);
        CHECK(t, h == one && one != 0);
        sim_free(&s);
    }
}

/* observe_team and lattice_export_team give observe's figures and
 * lattice_export's copy, bit for bit, for teams of 1 to 8 (more threads
 * than rows included), on random lattices and on ones holding a NaN or an
 * infinity; sim_observe and sim_export on a coloured run the same. */
static void test_parallel_observe_team(test_ctx *t)
{
    const int shapes[][2] = {{3, 3}, {17, 5}, {150, 150}, {97, 61}, {8, 200}};
    uint64_t r = 12345;
    for (size_t k = 0; k < sizeof shapes / sizeof *shapes; k++) {
        for (int special = 0; special < 3; special++) {
            const int W = shapes[k][0], H = shapes[k][1];
            lattice L;
            CHECK(t, lattice_init(&L, W, H) == 0);
            for (int y = 0; y < H; y++)
                for (int x = 0; x < W; x++) {
                    r = r * 6364136223846793005ULL + 1442695040888963407ULL;
                    *lat_at(&L, x, y) = (height_t)((double)(r >> 11) * 0x1p-53 * 10.0 - 3.0);
                }
            if (special)
                *lat_at(&L, W / 2, H - 1) = special == 1 ? (height_t)NAN : (height_t)INFINITY;
            observables a, b;
            observe(&L, &a);
            double *d1 = malloc((size_t)W * H * sizeof *d1), *d2 = malloc((size_t)W * H * sizeof *d2);
            lattice_export(&L, d1);
            int same = 1, copied = 1;
            for (int T = 1; T <= 8; T++) {
                memset(&b, 0x55, sizeof b);
                observe_team(&L, T, &b);
                same &= memcmp(&a.hmax, &b.hmax, sizeof a.hmax) == 0 &&
                        memcmp(&a.hmin, &b.hmin, sizeof a.hmin) == 0 &&
                        memcmp(&a.relief, &b.relief, sizeof a.relief) == 0 &&
                        memcmp(&a.mean, &b.mean, sizeof a.mean) == 0 &&
                        memcmp(&a.mass, &b.mass, sizeof a.mass) == 0 &&
                        memcmp(&a.rough, &b.rough, sizeof a.rough) == 0 && a.finite == b.finite;
                memset(d2, 0, (size_t)W * H * sizeof *d2);
                lattice_export_team(&L, d2, T);
                copied &= memcmp(d1, d2, (size_t)W * H * sizeof *d1) == 0;
            }
            CHECK(t, same && copied && a.finite == !special);
            free(d1);
            free(d2);
            lattice_free(&L);
        }
    }
    ripples_params p = base_params(MODEL_SCA, 96, 64);
    p.scheme = SCHEME_COLOURED;
    p.threads = 3;
    p.iters = scale(300000);
    sim s;
    CHECK(t, sim_init(&s, &p, NULL) == 0);
    CHECK(t, sim_advance(&s, p.iters, p.iters) == 0);
    observables a, b;
    observe(&s.L, &a);
    sim_observe(&s, &b);
    CHECK(t, s.nthreads == 3 && memcmp(&a.mass, &b.mass, sizeof a.mass) == 0 &&
                 memcmp(&a.rough, &b.rough, sizeof a.rough) == 0 && a.hmax == b.hmax);
    double *d1 = malloc(96 * 64 * sizeof *d1), *d2 = malloc(96 * 64 * sizeof *d2);
    lattice_export(&s.L, d1);
    sim_export(&s, d2);
    CHECK(t, memcmp(d1, d2, 96 * 64 * sizeof *d1) == 0);
    free(d1);
    free(d2);
    sim_free(&s);
}

/* The coloured geometry: even band counts, >= 2 rows, else refused. */
static void test_parallel_geometry(test_ctx *t)
{
    ripples_params p = base_params(MODEL_SCA, 150, 150);
    int nb, m;
    uint64_t pl;
    CHECK(t, coloured_geometry(&p, &nb, &m, &pl) == 0);
    CHECK(t, nb % 2 == 0 && 150 / nb >= 2 && m >= 1 && 2 * m <= 150 / nb);
    p.bands = 7;
    CHECK(t, coloured_geometry(&p, &nb, &m, &pl) != 0);
    p.bands = 76;  /* 150 / 76 = 1 row */
    CHECK(t, coloured_geometry(&p, &nb, &m, &pl) != 0);
    p.bands = 0;
    p.H = 3;
    CHECK(t, coloured_geometry(&p, &nb, &m, &pl) != 0);
    p.H = 4;
    CHECK(t, coloured_geometry(&p, &nb, &m, &pl) == 0 && nb == 2 && m == 1);

    /* the automatic geometry by model (docs/parallel.md, "NO's geometry"):
     * SCA ~8-row bands and a quarter sweep a phase; NO ~4-row bands, a
     * multiple of 16 from H = 64, and a whole sweep a phase */
    p.H = 150;
    CHECK(t, coloured_geometry(&p, &nb, &m, &pl) == 0 && nb == 16 && m == 4 && pl == 9 * 150 / 4);
    p.model = MODEL_NO;
    CHECK(t, coloured_geometry(&p, &nb, &m, &pl) == 0 && nb == 32 && m == 2 && pl == 4 * 150);
    const int no_h[] = {16, 48, 63, 64, 100, 128, 512, 2048}, no_nb[] = {4, 12, 12, 16, 16, 32, 128, 512};
    for (int i = 0; i < 8; i++) {
        p.H = no_h[i];
        CHECK(t, coloured_geometry(&p, &nb, &m, &pl) == 0 && nb == no_nb[i] &&
                     pl == (uint64_t)(no_h[i] / nb) * 150 && m >= 2);
    }
    p.H = 8; /* below 16: the rule of both models' small lattices */
    CHECK(t, coloured_geometry(&p, &nb, &m, &pl) == 0 && nb == 2 && m == 2);
    p.H = 150;
    p.bands = 16; /* bands given: NO's phase is still a whole sweep of them */
    CHECK(t, coloured_geometry(&p, &nb, &m, &pl) == 0 && nb == 16 && pl == 9 * 150);
}

/* ---------------------------------------------------------------- lanes */

/* What a run ends with, for comparing two runs field by field. */
typedef struct {
    int rc;
    uint64_t checksum, t, topples, deferred, quiet, cascades, sum_size, max_size, sum_sand_bits;
} run_end;

static run_end run_to_end(ripples_params p)
{
    run_end e;
    memset(&e, 0, sizeof e);
    sim s;
    if (sim_init(&s, &p, NULL) != 0) {
        e.rc = -2;
        return e;
    }
    e.rc = sim_advance(&s, p.iters, p.iters);
    e.checksum = lattice_checksum(&s.L);
    e.t = s.t;
    e.topples = s.topples;
    e.deferred = s.deferred;
    e.quiet = s.aval.quiet;
    e.cascades = s.aval.cascades;
    e.sum_size = s.aval.sum_size;
    e.max_size = s.aval.max_size;
    e.sum_sand_bits = model_bits(s.aval.sum_sand);
    sim_free(&s);
    return e;
}

/* The coloured scheme in SIMD lanes ends as the scalar band loop does:
 * the same lattice bits, iterations, topples, deferred sites and cascade
 * statistics, at every lane width this CPU has, on 1 and 2 threads (the
 * thread count changes how a thread's bands fall into lane groups).
 * Returns the lane runs compared. */
static int check_lanes(test_ctx *t, ripples_params p, const char *what)
{
    p.scheme = SCHEME_COLOURED;
    p.simd = SIMD_OFF;
    p.threads = 1;
    const run_end ref = run_to_end(p);
    CHECK(t, ref.rc != -2);
    static const int widths[] = {SIMD_AVX2, SIMD_AVX512};
    char err[256];
    int compared = 0;
    for (int w = 0; w < 2; w++) {
        p.simd = widths[w];
        if (lanes_resolve(&p, 0, err, sizeof err) < 0)
            continue;
        for (int th = 1; th <= 2; th++) {
            p.simd = widths[w];
            p.threads = th;
            const run_end e = run_to_end(p);
            CHECK(t, memcmp(&e, &ref, sizeof e) == 0);
            if (memcmp(&e, &ref, sizeof e) != 0)
                printf("     %s: %s on %d threads ends at %016llx, scalar at %016llx\n", what,
                       widths[w] == SIMD_AVX2 ? "avx2" : "avx512", th,
                       (unsigned long long)e.checksum, (unsigned long long)ref.checksum);
            compared++;
        }
    }
    printf("     %-34s %016llx rc %d, %llu topples: %d lane runs compared\n", what,
           (unsigned long long)ref.checksum, ref.rc, (unsigned long long)ref.topples, compared);
    return compared;
}

/* check_lanes on lattices whose colours have 2, 4, 8 and 12 bands (lane
 * groups full and partial at 4 and 8 lanes, and runs of one band on 2
 * threads), with both tanh, a partial last phase, for one model. */
static void check_lanes_sizes(test_ctx *t, model_kind m)
{
    static const int sizes[][2] = {{50, 40}, {64, 64}, {150, 150}, {40, 200}};
    for (int i = 0; i < 4; i++) {
        for (int fast = 0; fast <= 1; fast++) {
            ripples_params p = base_params(m, sizes[i][0], sizes[i][1]);
            legacy_a(&p); /* SCA topples at almost every update: cascades and deferrals */
            p.tanh_mode = fast ? TANH_FAST : TANH_EXACT;
            p.iters = scale(2 * (uint64_t)p.W * (uint64_t)p.H) + 13;
            char what[64];
            snprintf(what, sizeof what, "%s %dx%d tanh %s", m == MODEL_NO ? "no" : "sca", p.W,
                     p.H, fast ? "fast" : "exact");
            check_lanes(t, p, what);
        }
    }
}

static void test_parallel_lanes_no(test_ctx *t) { check_lanes_sizes(t, MODEL_NO); }
static void test_parallel_lanes_sca(test_ctx *t) { check_lanes_sizes(t, MODEL_SCA); }

/* check_lanes for every reading of the flux law, both models and tanh. */
static void test_parallel_lanes_readings(test_ctx *t)
{
    for (int fl = FLUX_A; fl <= FLUX_E; fl++) {
        for (int k = 0; k < 4; k++) {
            ripples_params p = base_params(k < 2 ? MODEL_NO : MODEL_SCA, 64, 48);
            p.flux = fl;
            p.tanh_mode = k % 2 ? TANH_FAST : TANH_EXACT;
            p.iters = scale(100000) + 7;
            char what[64];
            snprintf(what, sizeof what, "%s flux %s tanh %s", k < 2 ? "no" : "sca",
                     model_flux_name(fl), k % 2 ? "fast" : "exact");
            check_lanes(t, p, what);
        }
    }
}

/* Jumps that land on x - 1, x or x + 1 and wrap the row more than once
 * (W = 5 and 7 at delta 12.5; delta 300 on 64 columns), where a lane reads
 * its landing cells from its own registers and takes the scalar rule's
 * wrap; and a cascade blow-up (max_topples 3), where the failing band
 * stops after its update and the others run on. */
static void test_parallel_lanes_edges(test_ctx *t)
{
    for (int k = 0; k < 6; k++) {
        /* 128 rows: 8 bands a colour, one group of 8 lanes on 1 thread, of 4 on 2 */
        ripples_params p = base_params(k % 2 ? MODEL_SCA : MODEL_NO, k < 2 ? 5 : 7, 128);
        legacy_a(&p);
        if (k >= 4) {
            p.W = 64;
            p.delta = 300.0;
        }
        p.iters = scale(100000) + 3;
        char what[64];
        snprintf(what, sizeof what, "%s %dx%d delta %g", k % 2 ? "sca" : "no", p.W, p.H, p.delta);
        check_lanes(t, p, what);
    }
    ripples_params p = base_params(MODEL_SCA, 64, 64);
    legacy_a(&p);
    p.max_topples = 3;
    p.iters = 100000;
    const int n = check_lanes(t, p, "sca 64x64 max_topples 3");
    p.scheme = SCHEME_COLOURED;
    CHECK(t, n == 0 || run_to_end(p).rc == -1); /* the blow-up did happen */
}

/* The lane count of simd = k for model m and tanh `fast`, with band
 * windows of `window` bytes. */
static int lanes_of_window(int k, model_kind m, int fast, size_t window, char *err, size_t n)
{
    ripples_params p = base_params(m, 64, 64);
    p.simd = k;
    p.tanh_mode = fast ? TANH_FAST : TANH_EXACT;
    return lanes_resolve(&p, window, err, n);
}

/* lanes_of_window with windows that fit any cache. */
static int lanes_of(int k, model_kind m, int fast, char *err, size_t n)
{
    return lanes_of_window(k, m, fast, 0, err, n);
}

/* lanes_resolve: off is the scalar loop; auto the widest width granted for
 * NO with tanh = fast, 8 lanes for SCA with tanh = fast where AVX-512 is
 * granted, else the scalar loop, and the scalar loop too with windows of 1
 * GiB (past any L2 cache), where a forced width is still granted; a width
 * is granted only with every narrower one, whatever the model and tanh. */
static void test_parallel_lanes_resolve(test_ctx *t)
{
    char err[256] = "";
    const int avx2 = lanes_of(SIMD_AVX2, MODEL_SCA, 0, err, sizeof err);
    const int avx512 = lanes_of(SIMD_AVX512, MODEL_SCA, 0, err, sizeof err);
    const int aut = lanes_of(SIMD_AUTO, MODEL_NO, 1, err, sizeof err);
    printf("     avx2 %d, avx512 %d, auto %d (NO, tanh fast)\n", avx2, avx512, aut);
    CHECK(t, lanes_of(SIMD_OFF, MODEL_NO, 1, err, sizeof err) == 1);
    CHECK(t, lanes_of(SIMD_AUTO, MODEL_NO, 0, err, sizeof err) == 1);
    CHECK(t, lanes_of(SIMD_AUTO, MODEL_SCA, 0, err, sizeof err) == 1);
    CHECK(t, lanes_of(SIMD_AUTO, MODEL_SCA, 1, err, sizeof err) == (avx512 == 8 ? 8 : 1));
    CHECK(t, lanes_of_window(SIMD_AUTO, MODEL_SCA, 1, (size_t)1 << 30, err, sizeof err) == 1);
    CHECK(t, avx2 == 4 || avx2 == -1);
    CHECK(t, avx512 == 8 || avx512 == -1);
    CHECK(t, aut == (avx512 == 8 ? 8 : avx2 == 4 ? 4 : 1));
    const size_t gib = (size_t)1 << 30;
    CHECK(t, lanes_of_window(SIMD_AUTO, MODEL_NO, 1, gib, err, sizeof err) == 1);
    CHECK(t, lanes_of_window(SIMD_AVX2, MODEL_NO, 1, gib, err, sizeof err) == avx2);
    CHECK(t, lanes_of_window(SIMD_AUTO, MODEL_NO, 1, 4096, err, sizeof err) == aut);
    CHECK(t, avx512 == -1 || avx2 == 4);
    if (avx512 < 0)
        CHECK(t, strstr(err, "simd") != NULL);
    ripples_params p;
    params_defaults(&p);
    CHECK(t, p.simd == SIMD_AUTO);
    CHECK(t, config_set(&p, "simd", "avx3", err, sizeof err) != 0 && strstr(err, "avx512"));
}

/* ---------------------------------------------------------------- config */

static void test_config_parse(test_ctx *t)
{
    ripples_params p;
    char err[512];
    params_defaults(&p);
    CHECK(t, p.W == 150 && p.H == 150 && p.iters == 10000000 && p.model == MODEL_SCA);
    CHECK(t, config_set(&p, "iters", "1e7", err, sizeof err) == 0 && p.iters == 10000000);
    CHECK(t, config_set(&p, "iters", "10000000000", err, sizeof err) == 0 && p.iters == 10000000000ull);
    CHECK(t, config_set(&p, "seed", "18446744073709551615", err, sizeof err) == 0 &&
             p.seed == UINT64_MAX);
    CHECK(t, config_set(&p, "iters", "1.5", err, sizeof err) != 0);
    CHECK(t, config_set(&p, "iters", "-3", err, sizeof err) != 0);
    CHECK(t, config_set(&p, "D", "2", err, sizeof err) != 0 && strstr(err, "[0, 2)"));
    CHECK(t, config_set(&p, "D", "1.99", err, sizeof err) == 0);
    CHECK(t, config_set(&p, "theta_r", "0", err, sizeof err) != 0);
    CHECK(t, config_set(&p, "theta_r", "90", err, sizeof err) != 0);
    CHECK(t, config_set(&p, "delta", "abc", err, sizeof err) != 0 && strstr(err, "delta"));
    CHECK(t, config_set(&p, "delta", "nan", err, sizeof err) != 0);
    CHECK(t, config_set(&p, "W", "2", err, sizeof err) != 0);
    CHECK(t, config_set(&p, "bogus", "1", err, sizeof err) != 0 && strstr(err, "unknown key"));
    CHECK(t, config_set(&p, "model", "no", err, sizeof err) == 0 && p.model == MODEL_NO);
    CHECK(t, config_set(&p, "model", "xyz", err, sizeof err) != 0);
    CHECK(t, config_set_pair(&p, " eps = 0.5 ", err, sizeof err) == 0 && p.eps == 0.5);
    CHECK(t, config_set_pair(&p, "eps", err, sizeof err) != 0);
}

/* Every key formats to text that parses back to the identical value. */
static void test_config_roundtrip(test_ctx *t)
{
    ripples_params p, q;
    char err[512], buf[1100];
    params_defaults(&p);
    p.delta = 0.1 + 0.2;  /* not exactly representable in short decimal */
    p.tau = 1.0 / 3.0;
    p.seed = 0xfedcba9876543210ull;
    params_defaults(&q);
    int n;
    const config_key *k = config_keys(&n);
    for (int i = 0; i < n; i++) {
        config_format(&p, &k[i], buf, sizeof buf);
        CHECK(t, config_set(&q, k[i].name, buf, err, sizeof err) == 0);
    }
    CHECK(t, memcmp(&p, &q, sizeof p) == 0);
}

static const test_case cases[] = {
    {"rule_saltation_split", test_saltation_split},
    {"rule_saltation_readings", test_saltation_readings},
    {"rule_saltation_wrap", test_saltation_wrap},
    {"rule_saltation_slope", test_saltation_slope},
    {"rule_saltation_nan", test_saltation_nan},
    {"rule_creep_weights", test_creep_weights},
    {"rule_one_topple", test_one_topple},
    {"rule_cascade", test_cascade},
    {"rule_row_prefetch", test_row_prefetch},
    {"rule_cascade_quiet", test_cascade_quiet},
    {"rule_cascade_quiet_interior", test_cascade_quiet_interior},
    {"rule_cascade_wraps", test_cascade_wraps},
    {"rule_site_bits", test_site_bits},
    {"rule_no_batch_identical", test_no_batch_identical},
    {"rule_sca_lookahead_identical", test_sca_lookahead_identical},
    {"observe_lanes", test_observe_lanes},
    {"config_parse", test_config_parse},
    {"config_roundtrip", test_config_roundtrip},
    {"invariant_mass_no", test_mass_no},
    {"invariant_mass_sca", test_mass_sca},
    {"invariant_mass_coloured", test_mass_coloured},
    {"invariant_stable_every_iteration", test_stable_every_iteration},
    {"invariant_stable_every_phase", test_stable_every_phase},
    {"invariant_determinism", test_determinism},
    {"invariant_sampling", test_sampling_invariance},
    {"parallel_geometry", test_parallel_geometry},
    {"parallel_threads_sca", test_parallel_threads_sca},
    {"parallel_threads_readings", test_parallel_threads_readings},
    {"parallel_threads_no", test_parallel_threads_no},
    {"parallel_threads_no_shift", test_parallel_threads_no_shift},
    {"parallel_active_threads", test_parallel_active_threads},
    {"parallel_observe_team", test_parallel_observe_team},
    {"parallel_lanes_resolve", test_parallel_lanes_resolve},
    {"parallel_lanes_no", test_parallel_lanes_no},
    {"parallel_lanes_sca", test_parallel_lanes_sca},
    {"parallel_lanes_readings", test_parallel_lanes_readings},
    {"parallel_lanes_edges", test_parallel_lanes_edges},
};

int main(int argc, char **argv)
{
    return test_run_all(cases, (int)(sizeof cases / sizeof *cases), argc > 1 ? argv[1] : NULL);
}
