/* test_crests.c - crest lines, defects, tracking and pattern drift on
 * surfaces with known answers (crests.h). */
#include "crests.h"
#include "drift.h"
#include "tracker.h"
#include "harness.h"

#include <stdint.h>
#include <stdlib.h>

static const double PI = 3.14159265358979323846;

/* uniform in [0, 1) from a Knuth MMIX LCG (a fixed, portable stream) */
static double lcg(uint64_t *st)
{
    *st = *st * 6364136223846793005u + 1442695040888963407u;
    return (double)(*st >> 11) * (1.0 / 9007199254740992.0);
}

/* h = sin(2 pi (x - y tan_t - x0) / lambda) + noise * U[0, 1): straight
 * crests at angle atan(tan_t) from the y axis. */
static double *waves(int W, int H, double lambda, double tan_t, double x0, double noise)
{
    double *h = malloc((size_t)W * (size_t)H * sizeof *h);
    uint64_t st = 777;
    for (int y = 0; y < H; y++)
        for (int x = 0; x < W; x++)
            h[(size_t)y * W + x] =
                sin(2.0 * PI * (x - y * tan_t - x0) / lambda) + noise * lcg(&st);
    return h;
}

/* Distance from (x, y) to the segment (ax, ay)-(bx, by). */
static double seg_dist(double x, double y, double ax, double ay, double bx, double by)
{
    const double vx = bx - ax, vy = by - ay;
    double u = ((x - ax) * vx + (y - ay) * vy) / (vx * vx + vy * vy);
    u = u < 0 ? 0 : u > 1 ? 1 : u;
    return hypot(x - ax - u * vx, y - ay - u * vy);
}

/* Tent-shaped crests along y at x = 7 + 15 i (W = 150: ten of them; slopes
 * 2/7.5 per cell) and one extra, lower (0.9) branch with the same flanks, a
 * ridge from a free end at (59.5, 10) to (52, 40) on crest 3, which it joins
 * there: one kink and one antikink, one branch of about 30 rows.
 * h = max(crests, branch) + noise U[0, 1); the whole pattern moved by xoff. */
static double *y_junction(int W, int H, double noise, double xoff)
{
    double *h = malloc((size_t)W * (size_t)H * sizeof *h);
    uint64_t st = 4242;
    for (int y = 0; y < H; y++)
        for (int x = 0; x < W; x++) {
            double xx = x - xoff; /* the frame moving with the pattern */
            xx -= W * floor(xx / W);
            const double u = fmod(xx - 7.0 + 15.0 * W, 15.0);
            const double base = 1.0 - 2.0 * fabs(u > 7.5 ? u - 15.0 : u) / 7.5;
            const double r = 0.9 - 2.0 * seg_dist(xx, y, 59.5, 10, 52, 40) / 7.5;
            h[(size_t)y * W + x] = (r > base ? r : base) + noise * lcg(&st);
        }
    return h;
}

/* Topological identity: going round y the crest count of a row comes back,
 * so line starts + splits = ends + merges, and kinks + antikinks is even. */
static int even_defects(const crests_result *r)
{
    return (r->nkinks + r->nantikinks) % 2 == 0 && r->ndefects == r->nkinks + r->nantikinks;
}

static void test_sinusoid(test_ctx *t)
{
    const int W = 150, H = 60;
    double *h = waves(W, H, 15.0, 0.0, 0.0, 0.0);
    crests_result r;
    CHECK(t, crests_measure(h, W, H, 0.1, &r) == 0);
    CHECK(t, r.nlines == 10);
    CHECK_NEAR(t, r.mean_length, H, 1e-12); /* closed crests: length H */
    CHECK(t, r.nbranches == 10);
    CHECK_NEAR(t, r.mean_branch, H, 1e-12);
    CHECK(t, r.ncrests == 10 * H);
    CHECK(t, r.nkinks == 0 && r.nantikinks == 0 && r.ndefects == 0);
    CHECK_NEAR(t, r.defect_density, 0.0, 0);
    CHECK_NEAR(t, r.orientation, 0.0, 1e-9);
    CHECK_NEAR(t, r.orientation_sd, 0.0, 1e-6);
    crests_result_free(&r);
    CHECK(t, r.defects == NULL && r.nlines == 0);
    /* default prominence: half the rms roughness (rms of sin = 1/sqrt 2) */
    CHECK(t, crests_measure(h, W, H, -1.0, &r) == 0);
    CHECK_NEAR(t, r.prominence, 0.5 / sqrt(2.0), 1e-3);
    CHECK(t, r.nlines == 10 && r.ndefects == 0);
    crests_result_free(&r);
    free(h);
}

static void check_y(test_ctx *t, const crests_result *r, int W)
{
    (void)W;
    CHECK(t, r->nkinks == 1);
    CHECK(t, r->nantikinks == 1);
    CHECK(t, even_defects(r));
    CHECK(t, r->nlines == 10); /* the branch belongs to crest 3's line */
    CHECK(t, r->nbranches == 11); /* 9 closed crests; crest 3, a loop through the kink; the branch */
    CHECK_NEAR(t, r->defect_density, 2.0 / (150.0 * 80.0), 1e-15);
    for (int i = 0; i < r->ndefects; i++) {
        const crest_defect *d = &r->defects[i];
        /* the kink: where the saddle between the branch and crest 3 (x = 52)
         * gets shallower than the prominence.  Smoothing takes 0.27 off that
         * saddle's depth 0.133 s - 0.05 at a separation s, so (prominence
         * 0.29, half the rms of the tents) the branch merges at s = 4 to 6
         * cells: rows 16 to 24 (the branch is at x = 59.5 - (y - 10) / 4) */
        if (d->kind == DEFECT_KINK) {
            CHECK(t, abs(d->x - 52) <= 1 && d->y >= 16 && d->y <= 25);
        } else { /* the branch's free end, at (59.5, 10) or a few rows beyond its tip */
            CHECK(t, abs(d->x - 59) <= 2 && d->y >= 4 && d->y <= 11);
        }
        CHECK(t, d->branch >= 7 && d->branch <= 20);
    }
}

static void test_y_junction(test_ctx *t)
{
    const int W = 150, H = 80;
    double *h = y_junction(W, H, 0.0, 0.0);
    crests_result r;
    CHECK(t, crests_measure(h, W, H, -1.0, &r) == 0);
    check_y(t, &r, W);
    crests_result_free(&r);
    /* without the join gate the shallow Y fades out before touching crest 3:
     * the branch's lower end is then free (two antikinks, no kink) */
    crests_opts o = crests_opts_default();
    o.join_gate = 0;
    CHECK(t, crests_measure_opts(h, W, H, &o, &r) == 0);
    CHECK(t, r.nkinks == 0 && r.nantikinks == 2);
    crests_result_free(&r);
    free(h);
}

static void test_y_junction_noise(test_ctx *t)
{
    const int W = 150, H = 80;
    /* noise of 0.5 (uniform, peak to peak) on crests of relief 2: 25% of the
     * relief, more than the SCA lattice's cell-scale roughness (rms 0.3 on a
     * relief of 5.8); the counts also hold at 0.3, 0.8 and 1.0 */
    double *h = y_junction(W, H, 0.5, 0.0);
    crests_result r;
    CHECK(t, crests_measure(h, W, H, -1.0, &r) == 0);
    check_y(t, &r, W);
    crests_result_free(&r);
    /* without the smoothing along y, the bridges and the pruning the same
     * noise does leave spurious defects */
    crests_opts o = crests_opts_default();
    o.min_branch = 1;
    o.bridge = 0;
    o.ysmooth = 0;
    CHECK(t, crests_measure_opts(h, W, H, &o, &r) == 0);
    CHECK(t, r.nkinks + r.nantikinks > 2);
    CHECK(t, even_defects(&r));
    crests_result_free(&r);
    free(h);
}

static void test_prune(test_ctx *t)
{
    const int W = 60, H = 30;
    double *h = waves(W, H, 15.0, 0.0, 0.0, 0.0);
    /* a 2-row bump in the trough at x = 11 (sin trough at 11.25) */
    h[10 * W + 11] = h[11 * W + 11] = 0.8;
    crests_result r;
    CHECK(t, crests_measure(h, W, H, 0.1, &r) == 0);
    CHECK(t, r.ndefects == 0 && r.nlines == 4);
    crests_result_free(&r);
    crests_opts o = crests_opts_default();
    o.prominence = 0.1;
    o.min_branch = 1; /* kept: an isolated line, two free ends */
    CHECK(t, crests_measure_opts(h, W, H, &o, &r) == 0);
    CHECK(t, r.nantikinks == 2 && r.nkinks == 0 && r.nlines == 5);
    CHECK(t, r.ndefects == 2 && r.defects[0].x == 11 && r.defects[0].branch == 2);
    crests_result_free(&r);
    /* a crest missing from one row is bridged: no defect */
    for (int x = 0; x < W; x++)
        h[20 * W + x] = 0.0;
    CHECK(t, crests_measure(h, W, H, 0.1, &r) == 0);
    CHECK(t, r.ndefects == 0 && r.nlines == 4);
    CHECK_NEAR(t, r.mean_length, H, 1e-12); /* a bridged row still counts */
    crests_result_free(&r);
    o.min_branch = 3;
    o.ysmooth = 0;
    o.bridge = 0; /* not bridged: each crest opens at row 20, 4 x 2 free ends */
    CHECK(t, crests_measure_opts(h, W, H, &o, &r) == 0);
    CHECK(t, r.nantikinks == 8 && r.nkinks == 0 && r.nlines == 4);
    CHECK_NEAR(t, r.mean_length, H - 1, 1e-12);
    crests_result_free(&r);
    free(h);
}

static void test_rotated(test_ctx *t)
{
    /* periodic in y: H tan(theta) a whole number of wavelengths */
    const struct {
        int H, m;
    } c[] = {{85, 1}, {78, 3}, {85, -1}, {78, -3}};
    for (int i = 0; i < 4; i++) {
        const int W = 150, H = c[i].H;
        const double tn = 15.0 * c[i].m / H, want = atan(tn) * 180.0 / PI;
        for (int noisy = 0; noisy < 2; noisy++) {
            double *h = waves(W, H, 15.0, tn, 0.0, noisy ? 0.3 : 0.0);
            crests_result r;
            CHECK(t, crests_measure(h, W, H, -1.0, &r) == 0);
            CHECK_NEAR(t, r.orientation, want, noisy ? 1.0 : 0.3);
            CHECK(t, r.ndefects == 0);
            CHECK(t, r.nlines == 10); /* one helix on the torus, counted by winding */
            CHECK_NEAR(t, r.mean_length, H, 1e-12);
            crests_result_free(&r);
            free(h);
        }
    }
}

static void test_bad_args(test_ctx *t)
{
    double h[16] = {0};
    crests_result r;
    CHECK(t, crests_measure(NULL, 4, 4, 0.1, &r) == -1 && r.defects == NULL);
    CHECK(t, crests_measure(h, 2, 4, 0.1, &r) == -1);
    CHECK(t, crests_measure(h, 4, 2, 0.1, &r) == -1);
    CHECK(t, crests_measure(h, 4, 4, 0.1, NULL) == -1);
    crests_opts o = crests_opts_default();
    o.min_branch = 0;
    CHECK(t, crests_measure_opts(h, 4, 4, &o, &r) == -1);
    /* a flat surface: no crests, nothing */
    CHECK(t, crests_measure(h, 4, 4, -1.0, &r) == 0 && r.ncrests == 0 && r.nlines == 0);
    crests_result_free(&r);
    crests_result_free(NULL);
    defect_tracker tr;
    tracker_opts to = {-1, 2, 3, 0, 0};
    CHECK(t, tracker_init(&tr, 10, 10, &to) == -1);
    tracker_free(&tr);
    double shift = 1;
    CHECK(t, pattern_shift(h, h, 4, 4, &shift, NULL) == -1 && shift == 0);
    CHECK(t, pattern_shift(h, NULL, 4, 4, &shift, NULL) == -1);
}

/* A hand-made snapshot of ndef defects. */
static crests_result snapshot(int W, int H, crest_defect *d, int n)
{
    crests_result r = {0};
    r.W = W, r.H = H, r.defects = d, r.ndefects = n;
    return r;
}

static void test_tracker(test_ctx *t)
{
    const int W = 50, H = 40;
    defect_tracker tr;
    CHECK(t, tracker_init(&tr, W, H, NULL) == 0);
    /* snapshot s at time 10 s: a static antikink (all along); a kink moving
     * +1 cell per snapshot, across the x seam, seen in snapshots 1..5; an
     * antikink that appears at s = 2 and jumps 7 cells at s = 4 (beyond the
     * gate: it dies and a new one is born) */
    for (int s = 0; s < 8; s++) {
        crest_defect d[4];
        int n = 0;
        d[n++] = (crest_defect){DEFECT_ANTIKINK, 20, 5, 10};
        if (s >= 1 && s <= 5)
            d[n++] = (crest_defect){DEFECT_KINK, (47 + s) % W, 30, 40 - s};
        if (s >= 2)
            d[n++] = (crest_defect){DEFECT_ANTIKINK, s >= 4 ? 37 : 30, 20, 8};
        crests_result r = snapshot(W, H, d, n);
        CHECK(t, tracker_update(&tr, &r, 10.0 * s) == 0);
    }
    crests_result r0 = snapshot(W, H, NULL, 0);
    CHECK(t, tracker_update(&tr, &r0, 70.0) == -1); /* time must increase */
    CHECK(t, tracker_update(&tr, &r0, 70.0 + 1e-9) == 0); /* everything dies */
    tracker_stats st;
    CHECK(t, tracker_report(&tr, &st) == 0);
    CHECK(t, st.snapshots == 9);
    CHECK(t, st.tracks == 4);
    CHECK(t, st.births == 3 && st.deaths == 4 && st.alive == 0);
    CHECK(t, st.complete == 3);
    CHECK(t, tr.tracks[0].born_seen == 0 && tr.tracks[0].kind == DEFECT_ANTIKINK);
    const defect_track *k = &tr.tracks[1];
    CHECK(t, k->kind == DEFECT_KINK && k->branch0 == 39 && k->x0 == 48 && k->x == 2);
    CHECK_NEAR(t, k->t_death - k->t_birth, 50.0, 1e-12); /* seen at 10..50, gone at 60 */
    CHECK_NEAR(t, tr.tracks[2].t_death - tr.tracks[2].t_birth, 20.0, 1e-12);
    CHECK_NEAR(t, tr.tracks[3].t_birth, 40.0, 0);
    CHECK_NEAR(t, st.max_life, 50.0, 1e-12);
    CHECK_NEAR(t, st.mean_life, (50.0 + 20.0 + (70.0 + 1e-9 - 40.0)) / 3.0, 1e-9);
    int hist[3];
    CHECK(t, tracker_life_histogram(&tr, 25.0, hist, 3) == 3);
    CHECK(t, hist[0] == 1 && hist[1] == 1 && hist[2] == 1);
    tracker_free(&tr);
    CHECK(t, tr.tracks == NULL && tr.ntracks == 0);
    /* a kink moving 5 cells upwind per snapshot: lost by the default window
     * (5 births), followed when the window moves with drift -0.5 per time */
    for (int pass = 0; pass < 2; pass++) {
        tracker_opts op = tracker_opts_default();
        op.drift = pass ? -0.5 : 0.0;
        CHECK(t, tracker_init(&tr, W, H, &op) == 0);
        for (int s = 0; s < 5; s++) {
            crest_defect d = {DEFECT_KINK, (40 - 5 * s + W) % W, 12 + s % 2, 9};
            crests_result r = snapshot(W, H, &d, 1);
            CHECK(t, tracker_update(&tr, &r, 10.0 * s) == 0);
        }
        CHECK(t, tr.ntracks == (pass ? 1 : 5));
        tracker_free(&tr);
    }
}

/* grace: a defect hidden in one snapshot is one track with grace 1 and two
 * (a death and a birth) with grace 0; one that never comes back dies at its
 * first miss whatever the grace. */
static void test_tracker_grace(test_ctx *t)
{
    const int W = 40, H = 30;
    for (int grace = 0; grace <= 1; grace++) {
        defect_tracker tr;
        tracker_opts op = tracker_opts_default();
        op.grace = grace;
        CHECK(t, tracker_init(&tr, W, H, &op) == 0);
        for (int s = 0; s < 7; s++) {
            crest_defect d[2];
            int n = 0;
            if (s != 2) /* hidden at s = 2 */
                d[n++] = (crest_defect){DEFECT_KINK, 10 + s, 8, 12};
            if (s <= 3) /* gone for good from s = 4 */
                d[n++] = (crest_defect){DEFECT_ANTIKINK, 30, 20, 6};
            crests_result r = snapshot(W, H, d, n);
            CHECK(t, tracker_update(&tr, &r, 100.0 * s) == 0);
        }
        tracker_stats st;
        tracker_report(&tr, &st);
        CHECK(t, st.tracks == (grace ? 2 : 3));
        const defect_track *ak = NULL;
        for (int i = 0; i < tr.ntracks; i++)
            if (tr.tracks[i].kind == DEFECT_ANTIKINK)
                ak = &tr.tracks[i];
        CHECK(t, ak && !ak->alive && ak->t_death == 400.0);
        CHECK(t, tr.tracks[0].kind == DEFECT_KINK && tr.tracks[0].alive == grace);
        tracker_free(&tr);
    }
    tracker_opts bad = tracker_opts_default();
    bad.grace = -1;
    defect_tracker tr;
    CHECK(t, tracker_init(&tr, W, H, &bad) == -1);
}

static void test_tracker_lattice(test_ctx *t)
{
    /* the Y-junction pattern drifting +1 cell per snapshot; the branch is
     * there in snapshots 1..4 only: one kink and one antikink, each living 4
     * snapshots, with the branch length at birth */
    const int W = 150, H = 80;
    defect_tracker tr;
    CHECK(t, tracker_init(&tr, W, H, NULL) == 0);
    for (int s = 0; s < 6; s++) {
        double *h = s >= 1 && s <= 4 ? y_junction(W, H, 0.3, s) : waves(W, H, 15.0, 0.0, 3.25 + s, 0.0);
        crests_result r;
        CHECK(t, crests_measure(h, W, H, -1.0, &r) == 0);
        CHECK(t, r.ndefects == (s >= 1 && s <= 4 ? 2 : 0));
        CHECK(t, tracker_update(&tr, &r, 1000.0 * s) == 0);
        crests_result_free(&r);
        free(h);
    }
    tracker_stats st;
    tracker_report(&tr, &st);
    CHECK(t, st.tracks == 2 && st.complete == 2 && st.births == 2);
    CHECK_NEAR(t, st.mean_life, 4000.0, 1e-9);
    for (int i = 0; i < tr.ntracks; i++)
        CHECK(t, tr.tracks[i].branch0 >= 7 && tr.tracks[i].branch0 <= 20);
    tracker_free(&tr);
}

static void test_shift(test_ctx *t)
{
    const int W = 150, H = 20;
    const double s0[] = {2.3, -1.7, 0.5, 7.0};
    for (int i = 0; i < 4; i++) {
        double *a = waves(W, H, 15.0, 0.0, 0.0, 0.0), *b = waves(W, H, 15.0, 0.0, s0[i], 0.0);
        double s, q;
        CHECK(t, pattern_shift(a, b, W, H, &s, &q) == 0);
        CHECK_NEAR(t, s, s0[i], 0.05);
        CHECK(t, q > 0.99);
        free(a);
        free(b);
    }
    /* a random surface rolled by 5 cells downwind (and -3 upwind): exact
     * integer peak, right sign, far beyond what one wavelength allows */
    double *a = waves(W, H, 15.0, 0.0, 0.0, 0.0), *b = malloc((size_t)W * H * sizeof *b);
    uint64_t st = 99;
    for (int i = 0; i < W * H; i++)
        a[i] = lcg(&st);
    const int rolls[] = {5, -3, 40};
    for (int k = 0; k < 3; k++) { /* no wavelength here: the whole row */
        for (int y = 0; y < H; y++)
            for (int x = 0; x < W; x++)
                b[y * W + (x + rolls[k] + W) % W] = a[y * W + x];
        double s, q;
        CHECK(t, pattern_shift_max(a, b, W, H, W / 2, &s, &q) == 0);
        CHECK_NEAR(t, s, rolls[k], 0.01);
        CHECK_NEAR(t, q, 1.0, 1e-9);
    }
    free(a);
    free(b);
}

static const test_case cases[] = {
    {"sinusoid", test_sinusoid},
    {"y_junction", test_y_junction},
    {"y_junction_noise", test_y_junction_noise},
    {"prune", test_prune},
    {"rotated", test_rotated},
    {"bad_args", test_bad_args},
    {"tracker", test_tracker},
    {"tracker_grace", test_tracker_grace},
    {"tracker_lattice", test_tracker_lattice},
    {"shift", test_shift},
};

int main(int argc, char **argv)
{
    return test_run_all(cases, (int)(sizeof cases / sizeof *cases), argc > 1 ? argv[1] : NULL);
}
