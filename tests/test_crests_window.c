/* test_crests_window.c - the crest linker's windowed row scans (crests.c
 * row_window) and the pruner's bounded branch walks (branch_end) against
 * whole-row scans and walks to each branch's end: crests.c compiled a second
 * time here with CRESTS_WHOLE_ROWS = 1 and CRESTS_FULL_WALKS = 1 and its
 * public names renamed is the reference, and both must give the same result
 * to the last field and defect; and a measurement in a scratch an earlier
 * one used against a fresh one. */
#include "crests.h"
#include "harness.h"

#include <math.h>
#include <stdint.h>
#include <stdlib.h>

/* the reference: crests.c with whole-row scans and full walks, under other names (its own
 * #include "crests.h" is skipped by the include guard) */
crests_opts ref_crests_opts_default(void);
int ref_crests_measure_opts(const double *h, int W, int H, const crests_opts *o, crests_result *r);
int ref_crests_measure(const double *h, int W, int H, double prominence, crests_result *r);
int ref_crests_measure_in(const double *h, int W, int H, double prominence, crests_scratch *s,
                          crests_result *r);
void ref_crests_result_free(crests_result *r);
crests_scratch *ref_crests_scratch_new(void);
double ref_crests_scratch_bytes(int W, int H);
void ref_crests_scratch_free(crests_scratch *s);
int ref_crests_measure_scratch(const double *h, int W, int H, const crests_opts *o,
                               crests_scratch *s, crests_result *r);
#define CRESTS_WHOLE_ROWS 1
#define CRESTS_FULL_WALKS 1
#define crests_measure_opts ref_crests_measure_opts
#define crests_measure ref_crests_measure
#define crests_measure_in ref_crests_measure_in
#define crests_result_free ref_crests_result_free
#define crests_opts_default ref_crests_opts_default
#define crests_scratch_new ref_crests_scratch_new
#define crests_scratch_bytes ref_crests_scratch_bytes
#define crests_scratch_free ref_crests_scratch_free
#define crests_measure_scratch ref_crests_measure_scratch
#include "../src/analysis/crests.c"
#undef crests_measure_opts
#undef crests_measure
#undef crests_measure_in
#undef crests_result_free
#undef crests_opts_default
#undef crests_scratch_new
#undef crests_scratch_bytes
#undef crests_scratch_free
#undef crests_measure_scratch

/* Ripples of wavelength lam, bent and broken along y, plus noise of amplitude
 * a: crest lines with kinks and antikinks, and crests at every column,
 * the wrap included. */
static void surface(double *h, int W, int H, double lam, double a, uint64_t *s)
{
    const double bend = test_rand_unif(s) * 0.3, pi = acos(-1.0);
    for (int y = 0; y < H; y++)
        for (int x = 0; x < W; x++) {
            const double ph = 2 * pi * (x + bend * lam * sin(2 * pi * y / H)) / lam;
            h[(size_t)y * W + x] = sin(ph) + 0.4 * sin(3.7 * ph + y * 0.31) + a * (test_rand_unif(s) - 0.5);
        }
}

/* surface() into a new W x H array (the caller frees it); NULL when out of
 * memory. */
static double *new_surface(int W, int H, double lam, double a, uint64_t *s)
{
    double *h = malloc((size_t)W * H * sizeof *h);
    if (h)
        surface(h, W, H, lam, a, s);
    return h;
}

static int same(const crests_result *a, const crests_result *b)
{
    if (a->W != b->W || a->H != b->H || a->ncrests != b->ncrests || a->nlines != b->nlines ||
        a->nbranches != b->nbranches || a->nkinks != b->nkinks ||
        a->nantikinks != b->nantikinks || a->ndefects != b->ndefects)
        return 0;
    const double x[] = {a->prominence, a->mean_length, a->mean_branch, a->orientation,
                        a->orientation_sd, a->defect_density};
    const double y[] = {b->prominence, b->mean_length, b->mean_branch, b->orientation,
                        b->orientation_sd, b->defect_density};
    for (int i = 0; i < 6; i++)
        if (memcmp(&x[i], &y[i], sizeof x[i]) != 0)
            return 0;
    for (int i = 0; i < a->ndefects; i++) {
        const crest_defect *p = &a->defects[i], *q = &b->defects[i];
        if (p->kind != q->kind || p->x != q->x || p->y != q->y || p->branch != q->branch)
            return 0;
    }
    return 1;
}

/* Random surfaces of many widths (3 and up, where the window is the whole
 * row, to 700, where rows hold hundreds of crests), noise from none to
 * dominant, gates from 0 to past W / 2, min_branch from 1 (nothing pruned)
 * to 8 and y smoothing from none to 3 passes. */
static void test_windowed_equals_whole_rows(test_ctx *t)
{
    uint64_t s = 0x9e3779b97f4a7c15u;
    const int widths[] = {3, 4, 5, 7, 12, 13, 31, 64, 150, 257, 700};
    int cases = 0, with_defects = 0;
    for (size_t k = 0; k < sizeof widths / sizeof *widths; k++)
        for (int rep = 0; rep < 6; rep++) {
            const int W = widths[k], H = 3 + (int)(test_rand_next(&s) % 60);
            double *h = new_surface(W, H, 2.5 + test_rand_unif(&s) * 20, rep * 0.6, &s);
            if (!h) {
                CHECK(t, h != NULL);
                return;
            }
            crests_opts o = crests_opts_default();
            o.gate = (int)(test_rand_next(&s) % 4);
            o.join_gate = o.gate + (int)(test_rand_next(&s) % 9) - 1;
            o.bridge = (int)(test_rand_next(&s) % 3);
            o.prominence = rep % 2 ? -1.0 : 0.05 * rep;
            o.min_branch = 1 + (int)(test_rand_next(&s) % 8);
            o.ysmooth = (int)(test_rand_next(&s) % 4);
            if (rep == 5) /* gates past half the row */
                o.gate = W / 2 + 1, o.join_gate = W;
            crests_result a, b;
            const int ra = crests_measure_opts(h, W, H, &o, &a);
            const int rb = ref_crests_measure_opts(h, W, H, &o, &b);
            CHECK(t, ra == rb);
            if (ra == 0 && rb == 0) {
                if (!same(&a, &b))
                    fprintf(stderr, "  W %d H %d gate %d join_gate %d bridge %d min_branch %d "
                            "ysmooth %d: results differ\n", W, H, o.gate, o.join_gate, o.bridge,
                            o.min_branch, o.ysmooth);
                CHECK(t, same(&a, &b));
                with_defects += a.ndefects > 0;
                cases++;
            }
            crests_result_free(&a);
            ref_crests_result_free(&b);
            free(h);
        }
    /* the comparison covered real crest graphs, defects included */
    CHECK(t, cases >= 60);
    CHECK(t, with_defects >= 20);
}

/* One crests_scratch carried through a sequence of measurements (widths
 * and heights up and down, noise from none to dominant, y smoothing 0 to 3
 * passes, min_branch 1 to 6) gives each the result of a fresh
 * crests_measure_opts: nothing a measurement reads depends on what an
 * earlier one left in the scratch's buffers. */
static void test_scratch_equals_fresh(test_ctx *t)
{
    uint64_t s = 0x2545f4914f6cdd1du;
    crests_scratch *sc = crests_scratch_new();
    CHECK(t, sc != NULL);
    const int widths[] = {700, 12, 150, 3, 257, 64, 700, 31, 5, 150};
    int cases = 0, with_defects = 0, same_all = 1;
    for (size_t k = 0; sc && k < sizeof widths / sizeof *widths; k++)
        for (int rep = 0; rep < 4; rep++) {
            const int W = widths[k], H = 3 + (int)(test_rand_next(&s) % 90);
            double *h = new_surface(W, H, 2.5 + test_rand_unif(&s) * 20, (rep + k % 3) * 0.5, &s);
            if (!h) {
                CHECK(t, h != NULL);
                break;
            }
            crests_opts o = crests_opts_default();
            o.ysmooth = (int)(test_rand_next(&s) % 4);
            o.min_branch = 1 + (int)(test_rand_next(&s) % 6);
            o.prominence = rep % 2 ? -1.0 : 0.1 * rep;
            crests_result a, b;
            const int ra = crests_measure_scratch(h, W, H, &o, sc, &a);
            const int rb = crests_measure_opts(h, W, H, &o, &b);
            CHECK(t, ra == rb);
            if (ra == 0 && rb == 0) {
                if (!same(&a, &b))
                    fprintf(stderr, "  W %d H %d ysmooth %d min_branch %d: results differ\n", W, H,
                            o.ysmooth, o.min_branch);
                same_all &= same(&a, &b);
                with_defects += a.ndefects > 0;
                cases++;
            }
            crests_result_free(&a);
            crests_result_free(&b);
            free(h);
        }
    CHECK(t, same_all);
    CHECK(t, cases >= 36);
    CHECK(t, with_defects >= 15);
    crests_result r;
    CHECK(t, crests_measure_scratch(NULL, 8, 8, NULL, sc, &r) == -1);
    crests_scratch_free(sc);
    crests_scratch_free(NULL);
}

static const test_case cases[] = {
    {"windowed_equals_whole_rows", test_windowed_equals_whole_rows},
    {"scratch_equals_fresh", test_scratch_equals_fresh},
};

int main(int argc, char **argv)
{
    return test_run_all(cases, (int)(sizeof cases / sizeof *cases), argc > 1 ? argv[1] : NULL);
}
