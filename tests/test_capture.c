/* test_capture.c - merge capture (capture.c) and the run's frame writer
 * (frames.c): the detector on surfaces with known crest counts, the snapshot
 * ring, a real merge on a constructed two-ripple lattice triggering a burst,
 * and the run-wide colour scale.  Runs work in mkdtemp folders under /tmp. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "capture.h"
#include "config.h"
#include "fsutil.h"
#include "harness.h"
#include "png_out.h"
#include "run.h"
#include "run_driver.h"
#include "scheme.h"

static const double PI = 3.14159265358979323846;

/* W x H rows of `n` cosine crests along x, amplitude a, plus an independent
 * uniform noise of amplitude `noise` from a fixed LCG. */
static void waves(double *h, int W, int H, int n, double a, double noise, unsigned seed)
{
    for (int y = 0; y < H; y++)
        for (int x = 0; x < W; x++) {
            seed = seed * 1103515245u + 12345u;
            const double u = (double)(seed >> 8) / 16777216.0;
            h[y * W + x] = a * cos(2 * PI * n * x / W) + noise * (u - 0.5);
        }
}

static void test_detector_counts(test_ctx *t)
{
    enum { W = 60, H = 32 };
    double *h = malloc(sizeof(double) * W * H);
    merge_detector d;
    CHECK(t, merge_detector_init(&d, W, H, 16) == 0);
    CHECK(t, d.nbands == 2);
    int before = -7, after = -7;
    waves(h, W, H, 4, 1.0, 0.2, 1);
    CHECK(t, merge_detector_update(&d, h, 0.3, &before, &after) == -1); /* first call */
    CHECK(t, d.count[0] == 4 && d.count[1] == 4);
    waves(h, W, H, 4, 1.0, 0.2, 2); /* same ripples, other noise: no event */
    CHECK(t, merge_detector_update(&d, h, 0.3, &before, &after) == -1);
    /* band 1 loses a crest: 3 crests in its rows only */
    double *h3 = malloc(sizeof(double) * W * H);
    waves(h3, W, H, 3, 1.0, 0.2, 3);
    memcpy(h + 16 * W, h3 + 16 * W, sizeof(double) * W * 16);
    CHECK(t, merge_detector_update(&d, h, 0.3, &before, &after) == 1);
    CHECK(t, before == 4 && after == 3);
    /* a rise is not a merge */
    waves(h, W, H, 5, 1.0, 0.2, 4);
    CHECK(t, merge_detector_update(&d, h, 0.3, &before, &after) == -1);
    /* two of 16 rows of band 0 lose a crest: the median keeps 5 */
    memcpy(h, h3, sizeof(double) * W * 2);
    CHECK(t, merge_detector_update(&d, h, 0.3, &before, &after) == -1);
    merge_detector_free(&d);
    CHECK(t, merge_detector_init(&d, 2, H, 16) == -1);
    CHECK(t, merge_detector_init(&d, W, H, H + 1) == -1);
    free(h);
    free(h3);
}

/* Cosine crests of wavelength 20 on a 60 x 40 lattice, with (branch = 1) a
 * 20-row crest in the trough at x = 10 over rows 10..29: a line with two
 * free ends, i.e. two antikinks. */
static void branch_lattice(double *h, int branch)
{
    enum { W = 60, H = 40 };
    for (int y = 0; y < H; y++)
        for (int x = 0; x < W; x++) {
            const double dx = x - 10.0;
            h[y * W + x] = cos(2 * PI * x / 20.0) +
                           (branch && y >= 10 && y < 30 ? 1.5 * exp(-dx * dx / 8.0) : 0.0);
        }
}

/* The defect trigger: a crest ending that lived 5 checks and disappears is
 * reported (an antikink, in its rows); one that lived a single check is not. */
static void test_defect_watch(test_ctx *t)
{
    double *h = malloc(sizeof(double) * 60 * 40);
    defect_watch w;
    CHECK(t, defect_watch_init(&w, 60, 40, 0, 3.0) == 0);
    int kind = -1, y = -1, died = 0, late = 0;
    for (int k = 0; k < 9; k++) {
        branch_lattice(h, k < 5 || k == 6); /* there at 0..4, gone, back at 6 only */
        const int n = defect_watch_update(&w, h, -1.0, (double)k, 0.0, &kind, &y);
        CHECK(t, n >= 0);
        if (k == 5)
            died = n;
        else if (n > 0 && k > 5)
            late += n;
        if (k == 5)
            CHECK(t, n > 0 && kind == DEFECT_ANTIKINK && y >= 8 && y <= 31);
        if (k == 0)
            CHECK(t, w.tr.nactive >= 2);
    }
    CHECK(t, died >= 1 && late == 0);
    defect_watch_free(&w);
    CHECK(t, defect_watch_init(&w, 60, 40, -1, 3.0) == -1);
    free(h);
}

static void test_ring(test_ctx *t)
{
    snap_ring r;
    CHECK(t, snap_ring_init(&r, 3, 2) == 0);
    double v[2];
    for (int k = 0; k < 5; k++) {
        v[0] = k;
        v[1] = -k;
        snap_ring_push(&r, v, (uint64_t)(10 * k));
    }
    CHECK(t, r.n == 3);
    for (int k = 0; k < 3; k++) { /* oldest first: 2, 3, 4 */
        uint64_t tt = 0;
        const double *s = snap_ring_get(&r, k, &tt);
        CHECK(t, s[0] == k + 2 && s[1] == -(k + 2) && tt == (uint64_t)(10 * (k + 2)));
    }
    snap_ring_clear(&r);
    CHECK(t, r.n == 0);
    snap_ring_free(&r);
    CHECK(t, snap_ring_init(&r, 0, 4) == 0); /* an empty ring takes pushes */
    snap_ring_push(&r, v, 1);
    CHECK(t, r.n == 0);
    snap_ring_free(&r);
}

/* Runs the parameters p (resolved and validated here) into dir/name. */
static int run_into(test_ctx *t, ripples_params *p, const double *init, const char *dir,
                    const char *name)
{
    char err[512];
    run_resolve(p);
    if (params_validate(p, err, sizeof err) != 0) {
        fprintf(stderr, "  %s\n", err);
        CHECK(t, 0);
        return -1;
    }
    run_opts ro;
    memset(&ro, 0, sizeof ro);
    snprintf(ro.out, sizeof ro.out, "%s/%s", dir, name);
    ro.quiet = 1;
    const int rc = run_simulation(p, init, &ro);
    CHECK(t, rc == EXIT_OK);
    return rc;
}

/* Runs *p twice into dir: as given into dir/run (frame_scale = run, the
 * default) and with frame_scale = frame into dir/frame.  0 or -1. */
static int run_both_scales(test_ctx *t, ripples_params *p, const char *dir)
{
    ripples_params q = *p;
    q.frame_scale = FRAME_SCALE_FRAME;
    return run_into(t, p, NULL, dir, "run") == 0 && run_into(t, &q, NULL, dir, "frame") == 0 ? 0
                                                                                           : -1;
}

/* Reads "checksum = X" from dir/name/summary.ini into buf (17 bytes). */
static void summary_checksum(const char *dir, const char *name, char *buf)
{
    char path[RIPPLES_PATH_MAX], line[256];
    snprintf(path, sizeof path, "%s/%s/summary.ini", dir, name);
    buf[0] = '\0';
    FILE *f = fopen(path, "r");
    while (f && fgets(line, sizeof line, f))
        if (sscanf(line, "checksum = %16s", buf) == 1)
            break;
    if (f)
        fclose(f);
}

/* The constructed scene: two triangular ripples (crests 1.0 at x = 12 and 0.5
 * at x = 4, stoss slope 0.25, lee slope 0.7) on a 16 x 8 lattice, whose
 * period is about the natural wavelength of one ripple at q0 = 0.1: the pair
 * merges within ~400 iterations and stays one ripple (checked by hand with
 * `ripples analyze` at 1e3 .. 2.6e5 iterations). */
static void two_ripples(double *h, int W, int H)
{
    const double x0[2] = {12, 4}, a[2] = {1.0, 0.5};
    for (int x = 0; x < W; x++) {
        double z = 0;
        for (int k = 0; k < 2; k++) {
            double d = fmod(x - x0[k] + 1.5 * W, (double)W) - 0.5 * W;
            double v = d < 0 ? a[k] + 0.25 * d : a[k] - 0.7 * d;
            z = v > z ? v : z;
        }
        for (int y = 0; y < H; y++)
            h[y * W + x] = z;
    }
}

static void test_merge_burst(test_ctx *t)
{
    enum { W = 16, H = 8 };
    char dir[] = "/tmp/ripples_capture_XXXXXX";
    CHECK(t, mkdtemp(dir) != NULL);
    double h[W * H];
    two_ripples(h, W, H);
    ripples_params p;
    params_defaults(&p);
    p.W = W;
    p.H = H;
    p.q0 = 0.1;
    p.iters = 20000;
    p.frames = 0;
    p.capture = 2;
    p.capture_rows = 8;
    p.capture_before = 3;
    p.capture_after = 3;
    p.threads = 2;
    if (run_into(t, &p, h, dir, "cap") != 0)
        return;
    char path[RIPPLES_PATH_MAX + 64], line[256];
    snprintf(path, sizeof path, "%s/cap/merges.csv", dir);
    FILE *f = fopen(path, "r");
    CHECK(t, f != NULL);
    int rows = 0, ev = 0, band = -1, r0 = -1, r1 = -1, before = -1, after = -1, nframes = -1;
    unsigned long long tm = 0;
    char trigger[16] = "";
    while (f && fgets(line, sizeof line, f))
        if (rows++ == 1)
            ev = sscanf(line, "%*d,%llu,%15[^,],%d,%d,%d,%d,%d,%d", &tm, trigger, &band, &r0,
                        &r1, &before, &after, &nframes);
    if (f)
        fclose(f);
    CHECK(t, rows >= 2 && ev == 8 && strcmp(trigger, "merge") == 0);
    CHECK(t, before == 2 && after == 1 && band == 0 && r0 == 0 && r1 == 8);
    /* the ring's 3 snapshots, the state where the drop was seen, 3 after */
    CHECK(t, tm > 0 && tm <= 2000 && nframes == 7);
    for (int k = 0; k < 8; k++) {
        snprintf(path, sizeof path, "%s/cap/merges/merge_001/frame_%03d.png", dir, k);
        unsigned char *rgb = NULL;
        int w = 0, hh = 0;
        char err[256], it[32] = "";
        const int ok = png_read_rgb(path, &rgb, &w, &hh, err, sizeof err) == 0;
        CHECK(t, ok == (k < nframes));
        if (ok)
            CHECK(t, png_read_text(path, "iteration", it, sizeof it) == 0 && it[0]);
        free(rgb);
    }
    /* the burst's frames as numbers beside the PNGs: a (frames, H, W) stack
     * that ends on the lattice of the last PNG's iteration */
    snprintf(path, sizeof path, "%s/cap/merges/merge_001/frames.npy", dir);
    FILE *nf = fopen(path, "rb");
    char hdr[129] = "", want[64];
    long size = -1;
    if (nf) {
        if (fread(hdr, 1, 128, nf) != 128)
            hdr[0] = '\0';
        fseek(nf, 0, SEEK_END);
        size = ftell(nf);
        fclose(nf);
    }
    snprintf(want, sizeof want, "'shape': (%d, %d, %d)", nframes, H, W);
    /* the dict starts after magic, version (with a NUL) and length */
    if (!strstr(hdr + 10, want))
        fprintf(stderr, "  frames.npy header '%.100s', size %ld; want %s\n", hdr + 10, size, want);
    CHECK(t, strstr(hdr + 10, want) != NULL);
    CHECK(t, size == 128 + (long)nframes * H * W * 8);
    snprintf(path, sizeof path, "%s/cap/merges/merge_001/frames.csv", dir);
    f = fopen(path, "r");
    rows = 0;
    while (f && fgets(line, sizeof line, f))
        rows++;
    if (f)
        fclose(f);
    CHECK(t, rows == nframes + 1);
    /* watching for merges does not change the simulation */
    p.capture = 0;
    if (run_into(t, &p, h, dir, "nocap") == 0) {
        char a[32], b[32];
        summary_checksum(dir, "cap", a);
        summary_checksum(dir, "nocap", b);
        CHECK(t, a[0] && strcmp(a, b) == 0);
    }
    fs_remove_tree(dir);
}

/* frame_scale=run draws t = 0 (noise of 0.01) with the range of the grown
 * ripples: a near-uniform mid-scale frame; frame_scale=frame stretches the
 * noise over the whole colour map.  The scratch file is gone afterwards. */
static void test_run_scale(test_ctx *t)
{
    char dir[] = "/tmp/ripples_capture_XXXXXX";
    CHECK(t, mkdtemp(dir) != NULL);
    ripples_params p;
    params_defaults(&p);
    p.W = 32;
    p.H = 32;
    p.iters = 200000;
    p.frames = 3;
    p.shade = 0;
    p.annotate = 0; /* the bare map: its pixels are what is measured */
    p.threads = 1;
    if (run_both_scales(t, &p, dir) != 0)
        return;
    char path[RIPPLES_PATH_MAX + 64];
    snprintf(path, sizeof path, "%s/run/.frames.raw", dir);
    CHECK(t, access(path, F_OK) != 0);
    for (int k = 0; k < 3; k++) {
        snprintf(path, sizeof path, "%s/run/frames/frame_%06d.png", dir, k);
        CHECK(t, access(path, F_OK) == 0);
    }
    /* per-pixel spread of the first frame: tiny under the run's scale */
    char err[256];
    unsigned char *a = NULL, *b = NULL;
    int w, h, w2, h2;
    snprintf(path, sizeof path, "%s/run/frames/frame_000000.png", dir);
    const int oka = png_read_rgb(path, &a, &w, &h, err, sizeof err) == 0;
    snprintf(path, sizeof path, "%s/frame/frames/frame_000000.png", dir);
    const int okb = png_read_rgb(path, &b, &w2, &h2, err, sizeof err) == 0;
    CHECK(t, oka && okb);
    if (oka && okb) {
        int lo_a = 255, hi_a = 0, lo_b = 255, hi_b = 0;
        for (long i = 0; i < (long)w * h; i++) {
            lo_a = a[3 * i + 1] < lo_a ? a[3 * i + 1] : lo_a;
            hi_a = a[3 * i + 1] > hi_a ? a[3 * i + 1] : hi_a;
        }
        for (long i = 0; i < (long)w2 * h2; i++) {
            lo_b = b[3 * i + 1] < lo_b ? b[3 * i + 1] : lo_b;
            hi_b = b[3 * i + 1] > hi_b ? b[3 * i + 1] : hi_b;
        }
        CHECK(t, hi_a - lo_a <= 6);   /* 0.01 of noise in a relief of several units */
        CHECK(t, hi_b - lo_b >= 150); /* viridis green spans 0 .. 231 */
    }
    free(a);
    free(b);
    fs_remove_tree(dir);
}

static void test_aval_bins(test_ctx *t)
{
    aval_stats a;
    memset(&a, 0, sizeof a);
    aval_record(&a, 0, 0.0);
    aval_record(&a, 1, 0.75);    /* size bin 0; sand in [2^-1, 2^0): bin 19 */
    aval_record(&a, 3, 1.0);     /* bin 1; sand in [1, 2): bin 20 */
    aval_record(&a, 1024, 1e-9); /* bin 10; sand below 2^-20: clamped to bin 0 */
    CHECK(t, a.quiet == 1 && a.cascades == 3 && a.sum_size == 1028 && a.max_size == 1024);
    CHECK(t, a.size[0] == 1 && a.size[1] == 1 && a.size[10] == 1);
    CHECK(t, a.sand[19] == 1 && a.sand[20] == 1 && a.sand[0] == 1);
    CHECK_NEAR(t, a.sum_sand, 1.75 + 1e-9, 1e-15);
    aval_stats b = a;
    aval_add(&b, &a);
    CHECK(t, b.cascades == 6 && b.size[10] == 2 && b.max_size == 1024);
}

/* Runs SCA on 48 x 48 for n iterations with the given scheme and threads and
 * returns its avalanche statistics and topples. */
static int sca_aval(scheme_kind scheme, int threads, uint64_t n, aval_stats *a, uint64_t *topples)
{
    ripples_params p;
    params_defaults(&p);
    p.W = p.H = 48;
    p.scheme = scheme;
    p.threads = threads;
    p.iters = n;
    p.flux = FLUX_A; /* legacy-A (q0 = 1): a cascade at almost every iteration */
    p.q0 = 1.0;
    run_resolve(&p);
    sim s;
    if (sim_init(&s, &p, NULL) != 0)
        return -1;
    const int rc = sim_advance(&s, n, n);
    *a = s.aval;
    *topples = s.topples;
    sim_free(&s);
    return rc;
}

/* Every iteration gives one record; serially the records hold every topple;
 * the coloured scheme's totals do not depend on the thread count. */
static void test_aval_run(test_ctx *t)
{
    const uint64_t n = 100000;
    aval_stats a, b, c;
    uint64_t ta, tb, tc;
    CHECK(t, sca_aval(SCHEME_SERIAL, 1, n, &a, &ta) == 0);
    CHECK(t, a.quiet + a.cascades == n && a.sum_size == ta && a.cascades > n / 2);
    CHECK(t, sca_aval(SCHEME_COLOURED, 1, n, &b, &tb) == 0);
    CHECK(t, sca_aval(SCHEME_COLOURED, 2, n, &c, &tc) == 0);
    CHECK(t, b.quiet + b.cascades == n && b.sum_size <= tb && tb == tc);
    CHECK(t, memcmp(b.size, c.size, sizeof b.size) == 0 && memcmp(b.sand, c.sand, sizeof b.sand) == 0);
    CHECK(t, b.sum_sand == c.sum_sand && b.max_size == c.max_size);
}

/* Number of distinct RGB colours of a PNG (-1 if unreadable). */
static int distinct_colours(const char *path)
{
    unsigned char *rgb = NULL;
    int w = 0, h = 0;
    char err[256];
    if (png_read_rgb(path, &rgb, &w, &h, err, sizeof err) != 0)
        return -1;
    unsigned char *seen = calloc(1 << 24, 1);
    int n = 0;
    for (long i = 0; seen && i < (long)w * h; i++) {
        const long c = (long)rgb[3 * i] << 16 | (long)rgb[3 * i + 1] << 8 | rgb[3 * i + 2];
        n += !seen[c];
        seen[c] = 1;
    }
    free(seen);
    free(rgb);
    return n;
}

/* The float32 store of the run-wide scale is relative to each frame's mean:
 * at h0 = 1e6 (float32 steps of 0.06 in absolute heights) the last frame
 * keeps as many colours as the same frame drawn at once in double. */
static void test_run_scale_far_from_zero(test_ctx *t)
{
    char dir[] = "/tmp/ripples_capture_XXXXXX";
    CHECK(t, mkdtemp(dir) != NULL);
    ripples_params p;
    params_defaults(&p);
    p.model = MODEL_NO;
    p.W = p.H = 48;
    p.iters = 1000000;
    p.h0 = 1e6;
    p.frames = 2;
    p.shade = 0;
    p.annotate = 0;
    p.threads = 1;
    if (run_both_scales(t, &p, dir) != 0)
        return;
    char a[RIPPLES_PATH_MAX + 64], b[RIPPLES_PATH_MAX + 64];
    snprintf(a, sizeof a, "%s/run/frames/frame_000001.png", dir);
    snprintf(b, sizeof b, "%s/frame/frames/frame_000001.png", dir);
    const int na = distinct_colours(a), nb = distinct_colours(b);
    printf("     h0 = 1e6: %d colours (run-wide scale) against %d (its own)\n", na, nb);
    CHECK(t, nb > 100 && na >= 0.9 * nb);
    fs_remove_tree(dir);
}

/* The colour range of a frame as its text chunks give it ("vmin", "vmax"
 * parsed, "scale" copied); 0, or -1 when a chunk is missing. */
static int frame_range(const char *path, double *lo, double *hi, char *scale, size_t n)
{
    char v[64];
    if (png_read_text(path, "vmin", v, sizeof v) != 0)
        return -1;
    *lo = strtod(v, NULL);
    if (png_read_text(path, "vmax", v, sizeof v) != 0)
        return -1;
    *hi = strtod(v, NULL);
    return png_read_text(path, "scale", scale, n);
}

/* Every frame names its colour range: under the run-wide scale all frames
 * one range (the grown ripples' span, far more than the t = 0 noise), each
 * its own under frame_scale = frame (the t = 0 frame: the noise of 0.01),
 * and the fixed vmin / vmax when set.  Annotated frames of one run share one
 * size, taller than the bare map. */
static void test_frame_range_chunks(test_ctx *t)
{
    char dir[] = "/tmp/ripples_capture_XXXXXX";
    CHECK(t, mkdtemp(dir) != NULL);
    ripples_params p;
    params_defaults(&p);
    p.W = p.H = 32;
    p.iters = 200000;
    p.frames = 3;
    p.threads = 1;
    if (run_both_scales(t, &p, dir) != 0)
        return;
    ripples_params q = p;
    q.vmin = -2;
    q.vmax = 2.5;
    if (run_into(t, &q, NULL, dir, "fixed") != 0)
        return;
    const char *sub[3] = {"run", "frame", "fixed"};
    for (int s = 0; s < 3; s++) {
        double lo0 = 0, hi0 = 0;
        int w0 = 0, h0 = 0;
        for (int k = 0; k < 3; k++) {
            char path[RIPPLES_PATH_MAX + 64], scale[16] = "", err[256];
            snprintf(path, sizeof path, "%s/%s/frames/frame_%06d.png", dir, sub[s], k);
            double lo = NAN, hi = NAN;
            CHECK(t, frame_range(path, &lo, &hi, scale, sizeof scale) == 0);
            CHECK(t, strcmp(scale, sub[s]) == 0 && lo < hi);
            unsigned char *rgb = NULL;
            int w = 0, h = 0;
            CHECK(t, png_read_rgb(path, &rgb, &w, &h, err, sizeof err) == 0);
            free(rgb);
            if (k == 0) {
                lo0 = lo;
                hi0 = hi;
                w0 = w;
                h0 = h;
                CHECK(t, h > w + 40); /* square map plus the strip */
                if (s == 1)
                    CHECK(t, hi - lo < 0.05); /* t = 0: the initial noise */
                if (s == 0)
                    CHECK(t, hi - lo > 0.5);
                if (s == 2)
                    CHECK(t, lo == -2 && hi == 2.5);
            } else {
                CHECK(t, w == w0 && h == h0);
                if (s != 1)
                    CHECK(t, lo == lo0 && hi == hi0);
                else
                    CHECK(t, hi - lo > 10 * (hi0 - lo0));
            }
        }
    }
    fs_remove_tree(dir);
}

/* The README's merge command (NO, legacy-A, 150 x 150, 6e7 iterations,
 * capture = 4 every 1e6 from 1e7; about 3 s): its bursts 3 and 4 begin 2 and
 * 1 checks after the previous burst ended, and had 6 and 5 frames while the
 * ring was emptied by each burst.  Now every burst holds capture_before +
 * 1 + capture_after = 9 frames (the ring keeps the states of the burst
 * before), and merges.csv's frames column says how many are on disk. */
static void test_bursts_full(test_ctx *t)
{
    char dir[] = "/tmp/ripples_capture_XXXXXX";
    CHECK(t, mkdtemp(dir) != NULL);
    ripples_params p;
    params_defaults(&p);
    char err[512];
    CHECK(t, config_load_file(&p, "data/legacy-A.ini", err, sizeof err) == 0);
    p.model = MODEL_NO;
    p.iters = 60000000;
    p.capture = 4;
    p.capture_every = 1000000;
    p.capture_from = 10000000;
    p.frames = 0;
    p.annotate = 0;
    p.threads = 1; /* the coloured scheme's result does not depend on it */
    /* the geometry this scene's close bursts were found with (~8-row bands,
     * a quarter sweep a phase: SCA's automatic one, NO's until it got its
     * own), so that the run stays the one described above */
    p.bands = 4 * (p.H / 32);
    p.phase_len = (uint64_t)(p.H / p.bands) * (uint64_t)p.W / 4;
    if (run_into(t, &p, NULL, dir, "m") != 0)
        return;
    char path[RIPPLES_PATH_MAX + 64], line[256];
    snprintf(path, sizeof path, "%s/m/merges.csv", dir);
    FILE *f = fopen(path, "r");
    CHECK(t, f != NULL);
    int bursts = 0, full = 0, ondisk = 0;
    unsigned long long prev_t = 0, tm;
    int close = 0; /* bursts that begin within capture_before checks of the last one's end */
    while (f && fgets(line, sizeof line, f)) {
        int id, nf;
        if (sscanf(line, "%d,%llu,%*[^,],%*d,%*d,%*d,%*d,%*d,%d", &id, &tm, &nf) != 3)
            continue;
        bursts++;
        full += nf == 9;
        close += prev_t && tm - prev_t <= (4 + 4) * 1000000ull;
        prev_t = tm;
        int n = 0;
        for (int k = 0; k < 12; k++) {
            snprintf(path, sizeof path, "%s/m/merges/merge_%03d/frame_%03d.png", dir, id, k);
            n += access(path, F_OK) == 0;
        }
        ondisk += n == nf;
    }
    if (f)
        fclose(f);
    printf("     %d bursts (%d close to the one before), %d of 9 frames, %d match the disk\n",
           bursts, close, full, ondisk);
    CHECK(t, bursts == 4 && close >= 2 && full == 4 && ondisk == 4);
    fs_remove_tree(dir);
}

static const test_case cases[] = {
    {"run_scale_far_from_zero", test_run_scale_far_from_zero},
    {"aval_bins", test_aval_bins},
    {"aval_run", test_aval_run},
    {"detector_counts", test_detector_counts},
    {"defect_watch", test_defect_watch},
    {"ring", test_ring},
    {"merge_burst", test_merge_burst},
    {"run_scale", test_run_scale},
    {"frame_range_chunks", test_frame_range_chunks},
    {"bursts_full", test_bursts_full},
};

int main(int argc, char **argv)
{
    return test_run_all(cases, sizeof cases / sizeof *cases, argc > 1 ? argv[1] : NULL);
}
