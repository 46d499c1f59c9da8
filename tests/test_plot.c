/* test_plot.c - unit tests for plot.c: the tick generator and labels, where
 * markers, bars and lines land in the rendered pixels (linear and log axes),
 * skipped points, automatic ranges, empty charts, text cutting and clipping,
 * and the PNG writer's errors.  Pixels are checked in plot_render's buffer
 * (and once after a PNG round trip), never as file bytes.
 * Run: test_plot [name-filter]. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "harness.h"
#include "bench.h"
#include "plot.h"
#include "png_out.h"

/* The first two palette colours (contract in plot.h) and the white page. */
static const unsigned char BLUE[3] = {0, 114, 178};
static const unsigned char VERMILLION[3] = {213, 94, 0};
static const unsigned char WHITE[3] = {255, 255, 255};

/* ---- helpers ------------------------------------------------------------ */

static const unsigned char *px(const unsigned char *img, int w, int x, int y)
{
    return img + ((size_t)y * w + x) * 3;
}

static int same(const unsigned char *a, const unsigned char *b)
{
    return a[0] == b[0] && a[1] == b[1] && a[2] == b[2];
}

/* Count and centroid of the pixels of exactly colour c in x0..x1 x y0..y1. */
static int blob(const unsigned char *img, int w, int x0, int y0, int x1, int y1,
                const unsigned char *c, double *cx, double *cy)
{
    int n = 0;
    double sx = 0, sy = 0;
    for (int y = y0; y <= y1; y++)
        for (int x = x0; x <= x1; x++)
            if (same(px(img, w, x, y), c)) {
                n++;
                sx += x;
                sy += y;
            }
    if (cx)
        *cx = n ? sx / n : -1;
    if (cy)
        *cy = n ? sy / n : -1;
    return n;
}

/* Pixels in the rectangle that are not white. */
static int inked(const unsigned char *img, int w, int x0, int y0, int x1, int y1)
{
    int n = 0;
    for (int y = y0; y <= y1; y++)
        for (int x = x0; x <= x1; x++)
            n += !same(px(img, w, x, y), WHITE);
    return n;
}

/* The rounded pixel of data (x, y) per plot_area's contract (linear axes). */
static void expect_px(const plot *pl, double x, double y, double *ex, double *ey)
{
    int x0, y0, x1, y1;
    double xr[2], yr[2];
    plot_area(pl, &x0, &y0, &x1, &y1, xr, yr);
    *ex = x0 + (x - xr[0]) / (xr[1] - xr[0]) * (x1 - x0);
    *ey = y1 - (y - yr[0]) / (yr[1] - yr[0]) * (y1 - y0);
}

/* A chart with both ranges fixed (lo == hi leaves an axis automatic), or
 * NULL after a failed CHECK. */
static plot *fixed_plot(test_ctx *t, int w, int h, double xlo, double xhi, double ylo, double yhi)
{
    plot *pl = plot_new(w, h, NULL, NULL, NULL);
    CHECK(t, pl != NULL);
    if (pl && xlo < xhi)
        plot_range_x(pl, xlo, xhi);
    if (pl && ylo < yhi)
        plot_range_y(pl, ylo, yhi);
    return pl;
}

/* ---- ticks -------------------------------------------------------------- */

/* Multiples of s in [lo, hi], counted as plot_ticks does. */
static double multiples(double lo, double hi, double s)
{
    return floor(hi / s + 1e-9) - ceil(lo / s - 1e-9) + 1;
}

static void test_ticks_linear_125(test_ctx *t)
{
    double tk[16];
    int n = plot_ticks(0, 1, 0, tk, 8);
    CHECK(t, n == 6);
    for (int i = 0; i < n; i++)
        CHECK_NEAR(t, tk[i], 0.2 * i, 1e-12);
    n = plot_ticks(-3.7, 12.1, 0, tk, 8);
    CHECK(t, n == 8);
    CHECK_NEAR(t, tk[0], -2, 1e-12);
    CHECK_NEAR(t, tk[7], 12, 1e-12);
    n = plot_ticks(0.0013, 0.0061, 0, tk, 8);
    CHECK(t, n == 5);
    CHECK_NEAR(t, tk[0], 0.002, 1e-15);
    CHECK_NEAR(t, tk[4], 0.006, 1e-15);
    n = plot_ticks(-1, 1, 0, tk, 8); /* 0 comes out as exactly 0, not 1e-17 */
    CHECK(t, n == 5);
    CHECK(t, n == 5 && tk[2] == 0.0);
    /* the contract on many ranges: the finest 1-2-5 step with <= max ticks */
    unsigned s = 12345;
    for (int it = 0; it < 2000; it++) {
        /* lo in +-10 scale, span 0.01..20 scale: the step stays far above
         * the rounding of the tick values */
        s = s * 1103515245u + 12345u;
        const double scale = pow(10, (int)((s >> 16) % 25) - 12);
        s = s * 1103515245u + 12345u;
        const double lo = (((s >> 8) % 20001) / 1000.0 - 10) * scale;
        s = s * 1103515245u + 12345u;
        const double hi = lo + (((s >> 8) % 19991) / 1000.0 + 0.01) * scale;
        const int max = 2 + (int)((s >> 4) % 7);
        n = plot_ticks(lo, hi, 0, tk, max);
        CHECK(t, n >= 1 && n <= max);
        if (n < 2)
            continue;
        double step = tk[1] - tk[0];
        double e = floor(log10(step) + 1e-9), m = step / pow(10, e);
        CHECK(t, fabs(m - 1) < 1e-6 || fabs(m - 2) < 1e-6 || fabs(m - 5) < 1e-6);
        CHECK(t, tk[0] >= lo - 1e-9 * step && tk[n - 1] <= hi + 1e-9 * step);
        CHECK(t, tk[0] - step < lo && tk[n - 1] + step > hi); /* all of them */
        double finer = fabs(m - 1) < 1e-6 ? step / 2 : fabs(m - 2) < 1e-6 ? step / 2 : step / 2.5;
        CHECK(t, multiples(lo, hi, finer) > max);
    }
}

static void test_ticks_log(test_ctx *t)
{
    double tk[16];
    int n = plot_ticks(1, 1e6, 1, tk, 8);
    CHECK(t, n == 7);
    for (int i = 0; i < n && i < 7; i++)
        CHECK_NEAR(t, log10(tk[i]), i, 1e-12);
    n = plot_ticks(1.5e-3, 2e12, 1, tk, 8); /* 15 decades: every second one */
    CHECK(t, n == 8);
    for (int i = 0; i < n && i < 8; i++)
        CHECK_NEAR(t, log10(tk[i]), -2 + 2 * i, 1e-12);
    n = plot_ticks(1e-40, 1e40, 1, tk, 8); /* 81 decades: every 20th */
    CHECK(t, n == 5);
    CHECK_NEAR(t, log10(tk[0]), -40, 1e-9);
    CHECK_NEAR(t, log10(tk[4]), 40, 1e-9);
    n = plot_ticks(0.3, 30, 1, tk, 8); /* two powers of ten: 1-2-5 values */
    const double want[6] = {0.5, 1, 2, 5, 10, 20};
    CHECK(t, n == 6);
    for (int i = 0; i < n && i < 6; i++)
        CHECK_NEAR(t, tk[i], want[i], 1e-12);
    n = plot_ticks(3, 8, 1, tk, 8); /* within one decade: linear */
    CHECK(t, n == 6);
    CHECK_NEAR(t, tk[0], 3, 1e-12);
    CHECK_NEAR(t, tk[5], 8, 1e-12);
}

static void test_ticks_bad(test_ctx *t)
{
    double tk[8];
    CHECK(t, plot_ticks(0, 10, 1, tk, 8) == 0);  /* log from 0 */
    CHECK(t, plot_ticks(5, 1, 0, tk, 8) == 0);
    CHECK(t, plot_ticks(1, 1, 0, tk, 8) == 0);
    CHECK(t, plot_ticks(NAN, 1, 0, tk, 8) == 0);
    CHECK(t, plot_ticks(0, INFINITY, 0, tk, 8) == 0);
    CHECK(t, plot_ticks(-1e308, 1e308, 0, tk, 8) == 0); /* span overflows */
    CHECK(t, plot_ticks(0, 1, 0, tk, 0) == 0);
    CHECK(t, plot_ticks(0, 1, 0, NULL, 8) == 0);
}

static void test_tick_labels(test_ctx *t)
{
    char b[32];
    plot_tick_label(1e6, 0, b, sizeof b);
    CHECK(t, strcmp(b, "1e6") == 0);
    plot_tick_label(2.5e-5, 0, b, sizeof b);
    CHECK(t, strcmp(b, "2.5e-5") == 0);
    plot_tick_label(1e-100, 0, b, sizeof b);
    CHECK(t, strcmp(b, "1e-100") == 0);
    plot_tick_label(0.1 + 0.2, 0.1, b, sizeof b);
    CHECK(t, strcmp(b, "0.3") == 0);
    plot_tick_label(1000000.2, 0.2, b, sizeof b); /* enough digits to differ */
    CHECK(t, strcmp(b, "1000000.2") == 0);
    plot_tick_label(-1e-17, 0.1, b, sizeof b);
    CHECK(t, strcmp(b, "0") == 0);
    plot_tick_label(1500, 500, b, sizeof b);
    CHECK(t, strcmp(b, "1500") == 0);
    plot_tick_label(-0.05, 0.05, b, sizeof b);
    CHECK(t, strcmp(b, "-0.05") == 0);
    plot_tick_label(3e7, 1e7, b, sizeof b);
    CHECK(t, strcmp(b, "3e7") == 0);
    plot_tick_label(123456, 0, b, 4); /* cut to the buffer */
    CHECK(t, strlen(b) == 3);
}

/* ---- placement ---------------------------------------------------------- */

static void test_marker_position(test_ctx *t)
{
    plot *pl = plot_new(400, 300, "marker", "x", "y");
    CHECK(t, pl != NULL);
    if (!pl)
        return;
    plot_range_x(pl, 0, 10);
    plot_range_y(pl, 0, 10);
    const double x = 2.5, y = 7.5;
    CHECK(t, plot_series(pl, NULL, &x, &y, NULL, NULL, 1, PLOT_POINTS) == 0);
    int x0, y0, x1, y1;
    double xr[2], yr[2];
    CHECK(t, plot_area(pl, &x0, &y0, &x1, &y1, xr, yr) == 0);
    CHECK(t, xr[0] == 0 && xr[1] == 10 && yr[0] == 0 && yr[1] == 10);
    CHECK(t, x0 > 0 && x1 < 399 && y0 > 0 && y1 < 299 && x1 - x0 > 200 && y1 - y0 > 150);
    unsigned char *img = plot_render(pl);
    CHECK(t, img != NULL);
    if (img) {
        double ex, ey, cx, cy;
        expect_px(pl, x, y, &ex, &ey);
        int n = blob(img, 400, 0, 0, 399, 299, BLUE, &cx, &cy);
        CHECK(t, n >= 15 && n <= 80); /* one marker of radius 3.5 */
        CHECK_NEAR(t, cx, ex, 0.6);
        CHECK_NEAR(t, cy, ey, 0.6);
        CHECK(t, same(px(img, 400, (int)lround(ex), (int)lround(ey)), BLUE));
        /* the frame lies on the area's edges, and the page outside is white */
        const unsigned char *f = px(img, 400, x0, (y0 + y1) / 2);
        CHECK(t, f[0] < 128 && f[0] == f[1] && f[1] == f[2]);
        CHECK(t, px(img, 400, x1, (y0 + y1) / 2)[0] < 128);
        CHECK(t, px(img, 400, (x0 + x1) / 2, y0)[0] < 128);
        CHECK(t, same(px(img, 400, x1 + 2, (y0 + y1) / 2), WHITE));
    }
    free(img);
    /* at scale 2 the marker has about 4 times the pixels, at the same place */
    plot_scale(pl, 2);
    img = plot_render(pl);
    CHECK(t, img != NULL);
    if (img) {
        double ex, ey, cx, cy;
        expect_px(pl, x, y, &ex, &ey);
        int n = blob(img, 400, 0, 0, 399, 299, BLUE, &cx, &cy);
        CHECK(t, n >= 80 && n <= 320);
        CHECK_NEAR(t, cx, ex, 0.6);
        CHECK_NEAR(t, cy, ey, 0.6);
        int ax0, ay0, ax1, ay1;
        plot_area(pl, &ax0, &ay0, &ax1, &ay1, NULL, NULL);
        CHECK(t, ax0 > x0 && ay1 < y1); /* wider margins for bigger text */
    }
    free(img);
    plot_free(pl);
}

static void test_log_axis_placement(test_ctx *t)
{
    plot *pl = fixed_plot(t, 500, 300, 0, 0, 0, 1);
    if (!pl)
        return;
    plot_log_x(pl, 1);
    plot_range_x(pl, 1, 1e4);
    const double xa[3] = {100, -5, 0}, ya[3] = {0.5, 0.5, 0.5}; /* -5 and 0 are skipped */
    const double xb = 1000, yb = 0.25;
    CHECK(t, plot_series(pl, NULL, xa, ya, NULL, NULL, 3, PLOT_POINTS) == 0);
    CHECK(t, plot_series(pl, NULL, &xb, &yb, NULL, NULL, 1, PLOT_POINTS) == 0);
    int x0, y0, x1, y1;
    plot_area(pl, &x0, &y0, &x1, &y1, NULL, NULL);
    unsigned char *img = plot_render(pl);
    if (img) {
        double cx, cy;
        int n = blob(img, 500, 0, 0, 499, 299, BLUE, &cx, &cy);
        CHECK(t, n >= 15 && n <= 80); /* a single marker: the others were skipped */
        CHECK_NEAR(t, cx, x0 + 0.5 * (x1 - x0), 0.6);
        CHECK_NEAR(t, cy, y1 - 0.5 * (y1 - y0), 0.6);
        n = blob(img, 500, 0, 0, 499, 299, VERMILLION, &cx, &cy);
        CHECK(t, n >= 15);
        CHECK_NEAR(t, cx, x0 + 0.75 * (x1 - x0), 0.6);
        CHECK_NEAR(t, cy, y1 - 0.25 * (y1 - y0), 0.8);
    }
    CHECK(t, img != NULL);
    free(img);
    plot_free(pl);
}

static void test_error_bars(test_ctx *t)
{
    plot *pl = fixed_plot(t, 400, 400, 0, 10, 0, 10);
    if (!pl)
        return;
    const double x = 5, y = 5, ye = 2, xe = 1;
    plot_series(pl, NULL, &x, &y, &xe, &ye, 1, PLOT_POINTS);
    unsigned char *img = plot_render(pl);
    if (img) {
        double ex, ey, ex2, top, bot;
        expect_px(pl, 5, 5, &ex, &ey);
        expect_px(pl, 6, 7, &ex2, &top);
        expect_px(pl, 5, 3, &ex, &bot);
        const int cx = (int)lround(ex), t7 = (int)lround(top), b3 = (int)lround(bot);
        CHECK(t, same(px(img, 400, cx, t7), BLUE));     /* bar ends */
        CHECK(t, same(px(img, 400, cx, b3), BLUE));
        CHECK(t, same(px(img, 400, cx + 3, t7), BLUE)); /* caps */
        CHECK(t, same(px(img, 400, cx - 3, b3), BLUE));
        CHECK(t, !same(px(img, 400, cx + 3, (t7 + (int)lround(ey)) / 2), BLUE)); /* a bar, not a box */
        CHECK(t, !same(px(img, 400, cx, t7 - 2), BLUE)); /* ends at y + e */
        CHECK(t, same(px(img, 400, (int)lround(ex2), (int)lround(ey) + 3), BLUE)); /* x cap */
    }
    CHECK(t, img != NULL);
    free(img);
    plot_free(pl);
}

static void test_nan_skipped(test_ctx *t)
{
    const double x[3] = {1, 2, 3}, ybad[3] = {1, NAN, 3}, ygood[3] = {1, 2, 3};
    const double xm[3] = {NAN, 2, 5}, ym[3] = {1, INFINITY, 5};
    int counts[2] = {0, 0};
    for (int k = 0; k < 2; k++) {
        plot *pl = fixed_plot(t, 300, 300, 0, 6, 0, 6);
        if (!pl)
            return;
        /* lines only: one NaN leaves no pair of neighbours to join */
        CHECK(t, plot_series(pl, NULL, x, k ? ygood : ybad, NULL, NULL, 3, PLOT_LINES) == 0);
        CHECK(t, plot_series(pl, NULL, xm, ym, NULL, NULL, 3, PLOT_POINTS) == 0);
        unsigned char *img = plot_render(pl);
        if (img) {
            counts[k] = blob(img, 300, 0, 0, 299, 299, BLUE, NULL, NULL);
            double ex, ey, cx, cy;
            expect_px(pl, 5, 5, &ex, &ey);
            int n = blob(img, 300, 0, 0, 299, 299, VERMILLION, &cx, &cy);
            CHECK(t, n >= 15 && n <= 80); /* only (5, 5) drawn */
            CHECK_NEAR(t, cx, ex, 0.6);
            CHECK_NEAR(t, cy, ey, 0.6);
        }
        CHECK(t, img != NULL);
        free(img);
        plot_free(pl);
    }
    CHECK(t, counts[0] == 0);
    CHECK(t, counts[1] > 100); /* the same line without the NaN is drawn */
}

static void test_auto_range(test_ctx *t)
{
    plot *pl = fixed_plot(t, 300, 200, 0, 0, 0, 0); /* automatic ranges */
    if (!pl)
        return;
    double xr[2], yr[2];
    plot_area(pl, NULL, NULL, NULL, NULL, xr, yr); /* no data at all */
    CHECK(t, xr[0] == 0 && xr[1] == 1 && yr[0] == 0 && yr[1] == 1);
    plot_log_y(pl, 1);
    plot_area(pl, NULL, NULL, NULL, NULL, xr, yr);
    CHECK_NEAR(t, yr[0], 1, 1e-12);
    CHECK_NEAR(t, yr[1], 10, 1e-12);
    plot_log_y(pl, 0);
    const double x[3] = {1, 2, 3}, y[3] = {3, 3, 3}, ye[3] = {0, 0.5, NAN};
    plot_series(pl, "flat", x, y, NULL, NULL, 3, PLOT_LINES);
    plot_area(pl, NULL, NULL, NULL, NULL, xr, yr);
    CHECK_NEAR(t, xr[0], 0.9, 1e-12); /* 5 % of the span each side */
    CHECK_NEAR(t, xr[1], 3.1, 1e-12);
    CHECK(t, yr[0] < 3 && yr[1] > 3 && yr[1] - yr[0] > 0.1 && isfinite(yr[0]));
    plot_series(pl, NULL, x, y, NULL, ye, 3, PLOT_POINTS); /* error bars count */
    plot_area(pl, NULL, NULL, NULL, NULL, xr, yr);
    CHECK_NEAR(t, yr[0], 2.5 - 0.05, 1e-12);
    CHECK_NEAR(t, yr[1], 3.5 + 0.05, 1e-12);
    plot_hline(pl, 10); /* reference lines count on y */
    plot_area(pl, NULL, NULL, NULL, NULL, xr, yr);
    CHECK(t, yr[1] > 10);
    plot_range_x(pl, 5, 5); /* not a range: ignored */
    plot_range_x(pl, NAN, 5);
    plot_area(pl, NULL, NULL, NULL, NULL, xr, yr);
    CHECK_NEAR(t, xr[0], 0.9, 1e-12);
    free(plot_render(pl));
    plot_free(pl);
}

/* ---- whole charts ------------------------------------------------------- */

static void test_empty_plot(test_ctx *t)
{
    plot *pl = plot_new(320, 240, "nothing yet", "x", "y");
    if (!pl) {
        CHECK(t, pl != NULL);
        return;
    }
    int x0, y0, x1, y1;
    plot_area(pl, &x0, &y0, &x1, &y1, NULL, NULL);
    unsigned char *img = plot_render(pl);
    CHECK(t, img != NULL);
    if (img) {
        CHECK(t, px(img, 320, x0, (y0 + y1) / 2)[0] < 128); /* frame */
        CHECK(t, inked(img, 320, 0, y0, x0 - 6, y1) > 20);  /* y tick labels, y label */
        CHECK(t, inked(img, 320, x0, y1 + 6, x1, 239) > 20); /* x tick labels, x label */
        CHECK(t, inked(img, 320, 0, 0, 319, y0 - 2) > 20);   /* title */
    }
    /* written and read back, the pixels are the same */
    char dir[] = "/tmp/ripples_plot_XXXXXX", path[64], err[256] = "";
    CHECK(t, mkdtemp(dir) != NULL);
    snprintf(path, sizeof path, "%s/empty.png", dir);
    CHECK(t, plot_write_png(pl, path, err, sizeof err) == 0);
    unsigned char *dec = NULL;
    int w = 0, h = 0;
    CHECK(t, png_read_rgb(path, &dec, &w, &h, err, sizeof err) == 0);
    CHECK(t, w == 320 && h == 240);
    if (dec && img && w == 320 && h == 240)
        CHECK(t, memcmp(dec, img, (size_t)w * h * 3) == 0);
    char title[64] = "";
    CHECK(t, png_read_text(path, "Title", title, sizeof title) == 0);
    CHECK(t, strcmp(title, "nothing yet") == 0);
    free(dec);
    free(img);
    remove(path);
    rmdir(dir);
    plot_free(pl);
}

static void test_write_errors(test_ctx *t)
{
    plot *pl = fixed_plot(t, 200, 200, 0, 0, 0, 0); /* automatic ranges */
    if (!pl)
        return;
    char err[256] = "";
    const char *bad = "/nonexistent_ripples_dir/sub/p.png";
    CHECK(t, plot_write_png(pl, bad, err, sizeof err) == -1);
    CHECK(t, strstr(err, bad) != NULL);
    CHECK(t, access(bad, F_OK) != 0);
    err[0] = '\0';
    CHECK(t, plot_write_png(pl, NULL, err, sizeof err) == -1);
    CHECK(t, err[0] != '\0');
    err[0] = '\0';
    CHECK(t, plot_write_png(NULL, "/tmp/x.png", err, sizeof err) == -1);
    CHECK(t, err[0] != '\0');
    CHECK(t, plot_write_png(pl, bad, NULL, 0) == -1); /* no buffer: still fails cleanly */
    plot_free(pl);
}

static void test_bad_arguments(test_ctx *t)
{
    CHECK(t, plot_new(199, 300, NULL, NULL, NULL) == NULL);
    CHECK(t, plot_new(300, 100, NULL, NULL, NULL) == NULL);
    CHECK(t, plot_new(1 << 20, 300, NULL, NULL, NULL) == NULL);
    plot *pl = fixed_plot(t, 200, 200, 0, 0, 0, 0); /* automatic ranges */
    if (!pl)
        return;
    const double v = 1;
    CHECK(t, plot_series(pl, "x", NULL, &v, NULL, NULL, 1, PLOT_POINTS) == -1);
    CHECK(t, plot_series(pl, "x", &v, &v, NULL, NULL, -1, PLOT_POINTS) == -1);
    CHECK(t, plot_series(NULL, "x", &v, &v, NULL, NULL, 1, PLOT_POINTS) == -1);
    CHECK(t, plot_series(pl, "empty", NULL, NULL, NULL, NULL, 0, PLOT_LINES) == 0);
    CHECK(t, plot_text(NULL, 1, 1, "a") == -1);
    CHECK(t, plot_hline(NULL, 1) == -1);
    CHECK(t, plot_render(NULL) == NULL);
    CHECK(t, plot_area(NULL, NULL, NULL, NULL, NULL, NULL, NULL) == -1);
    plot_free(NULL);
    plot_free(pl);
}

/* A string of n copies of c (caller frees). */
static char *repeat(char c, size_t n)
{
    char *s = malloc(n + 1);
    if (s) {
        memset(s, c, n);
        s[n] = '\0';
    }
    return s;
}

static void test_text_clipped(test_ctx *t)
{
    char *huge = repeat('W', 5000);
    if (!huge) {
        CHECK(t, huge != NULL);
        return;
    }
    plot *pl = plot_new(200, 200, huge, huge, huge);
    if (!pl) {
        CHECK(t, pl != NULL);
        free(huge);
        return;
    }
    plot_range_x(pl, 0, 10);
    plot_range_y(pl, 0, 10);
    const double x[2] = {9.9, 1}, y[2] = {5, 1};
    plot_series(pl, huge, x, y, NULL, NULL, 2, PLOT_LINES | PLOT_POINTS);
    plot_series(pl, "", x, y, NULL, NULL, 2, PLOT_POINTS);
    plot_text(pl, 9.9, 5, huge);
    plot_text(pl, 1e300, -1e300, huge); /* far off the area */
    plot_text(pl, 5, 5, "\x01\xff\t non-ASCII");
    int x0, y0, x1, y1;
    plot_area(pl, &x0, &y0, &x1, &y1, NULL, NULL);
    CHECK(t, x1 - x0 >= 100 && y1 - y0 >= 100); /* labels do not eat the area */
    unsigned char *img = plot_render(pl);
    CHECK(t, img != NULL);
    if (img) {
        /* the title is cut with a margin, not run off the page */
        CHECK(t, inked(img, 200, 10, 0, 189, y0 - 2) > 50);
        CHECK(t, inked(img, 200, 0, 0, 3, y0 - 2) == 0);
        CHECK(t, inked(img, 200, 196, 0, 199, y0 - 2) == 0);
        /* so is the x label (centred under the area, not the page) */
        CHECK(t, inked(img, 200, 10, y1 + 20, 189, 199) > 50);
        CHECK(t, inked(img, 200, 196, y1 + 1, 199, 199) == 0);
        CHECK(t, inked(img, 200, 0, 0, 3, 199) == 0);
        /* the point label and the legend stay inside the data area */
        CHECK(t, inked(img, 200, x1 + 1, y0, 199, y1) == 0);
    }
    free(img);
    plot_free(pl);
    free(huge);
}

static void test_far_points(test_ctx *t)
{
    /* a fixed range far from the data: nothing drawn, nothing written out of
     * bounds (ASan), the lines' clipping keeps the visible part straight */
    plot *pl = fixed_plot(t, 300, 300, 0, 1, 0, 1);
    if (!pl)
        return;
    const double x[4] = {-1e200, 0.5, 1e200, 1e299}, y[4] = {-1e200, 0.5, 1e200, -1e299};
    const double e[4] = {1e250, 1e250, 1e250, 1e250};
    plot_series(pl, NULL, x, y, e, e, 4, PLOT_LINES | PLOT_POINTS);
    unsigned char *img = plot_render(pl);
    CHECK(t, img != NULL);
    if (img) {
        double ex, ey;
        expect_px(pl, 0.25, 0.25, &ex, &ey); /* on the diagonal through (0.5, 0.5) */
        CHECK(t, same(px(img, 300, (int)lround(ex), (int)lround(ey)), BLUE));
    }
    free(img);
    plot_free(pl);
}

static void test_hline_and_legend(test_ctx *t)
{
    plot *pl = fixed_plot(t, 400, 300, 0, 10, -5, 5);
    if (!pl)
        return;
    plot_hline(pl, 0);
    int x0, y0, x1, y1;
    plot_area(pl, &x0, &y0, &x1, &y1, NULL, NULL);
    unsigned char *img = plot_render(pl);
    double ex, ey;
    expect_px(pl, 0, 0, &ex, &ey);
    const unsigned char grey[3] = {120, 120, 120};
    if (img) {
        int n = blob(img, 400, x0, (int)lround(ey), x1, (int)lround(ey), grey, NULL, NULL);
        CHECK(t, n > (x1 - x0) * 4 / 10 && n < (x1 - x0) * 8 / 10); /* dashed */
        CHECK(t, inked(img, 400, x0 + 1, y0 + 1, x1 - 1, y0 + 40) <= 2 * (x1 - x0)); /* no legend */
    }
    free(img);
    /* data in the top right: the labelled legend goes to the top left */
    const double x[3] = {8, 9, 9.5}, y[3] = {4, 4.5, 3.5};
    plot_series(pl, "series one", x, y, NULL, NULL, 3, PLOT_POINTS);
    img = plot_render(pl);
    if (img) {
        const unsigned char edge[3] = {190, 190, 190};
        int nl = blob(img, 400, x0, y0, (x0 + x1) / 2, (y0 + y1) / 2, edge, NULL, NULL);
        int nr = blob(img, 400, (x0 + x1) / 2, y0, x1, (y0 + y1) / 2, edge, NULL, NULL);
        CHECK(t, nl > 100 && nr == 0);
        CHECK(t, blob(img, 400, x0, y0, (x0 + x1) / 2, (y0 + y1) / 2, BLUE, NULL, NULL) > 10);
    }
    CHECK(t, img != NULL);
    free(img);
    plot_free(pl);
}

/* The two demo charts of docs/plots.md, built as ripples sweep --plot and
 * ripples bench --accuracy will build them (made-up numbers).  Checked for
 * every series colour and for text; written to $PLOT_DEMO_DIR when set:
 *   PLOT_DEMO_DIR=/tmp/plot-demo build/test_plot demo */
static plot *demo_sweep(void)
{
    plot *pl = plot_new(800, 500, "SCA wavelength vs saltation length", "delta (sites)",
                        "wavelength (sites)");
    const char *lab[3] = {"beta = 0.05", "beta = 0.10", "beta = 0.20"};
    for (int k = 0; pl && k < 3; k++) {
        double x[8], y[8], e[8];
        for (int i = 0; i < 8; i++) {
            x[i] = 1 + i;
            y[i] = 4.0 + 2.1 * x[i] * (1 + 0.15 * k) + 0.6 * sin(i * 1.7 + k);
            e[i] = 0.4 + 0.1 * i;
        }
        plot_series(pl, lab[k], x, y, NULL, e, 8, PLOT_LINES | PLOT_POINTS);
    }
    return pl;
}

static plot *demo_accuracy(void)
{
    plot *pl = plot_new(800, 500, "Speed vs accuracy (SCA, 256 x 256)", "throughput (site updates / s)",
                        "deviation from reference (standard errors)");
    if (!pl)
        return NULL;
    plot_log_x(pl, 1);
    const char *m[5] = {"serial", "coloured-2", "coloured-4", "checkerboard", "approx"};
    const double tp[5] = {2.1e6, 3.8e6, 7.2e6, 1.3e7, 6.5e7}, dv[5] = {0.2, -0.6, 0.9, 1.4, -3.8};
    for (int i = 0; i < 5; i++) {
        const double xe = 0.08 * tp[i], ye = 1.0;
        plot_series(pl, m[i], &tp[i], &dv[i], &xe, &ye, 1, PLOT_POINTS);
        plot_text(pl, tp[i], dv[i], m[i]);
    }
    plot_hline(pl, 0);
    return pl;
}

static void test_demo_charts(test_ctx *t)
{
    static const unsigned char pal[5][3] = {
        {0, 114, 178}, {213, 94, 0}, {0, 158, 115}, {204, 121, 167}, {86, 180, 233}};
    const char *dir = getenv("PLOT_DEMO_DIR");
    for (int d = 0; d < 2; d++) {
        plot *pl = d ? demo_accuracy() : demo_sweep();
        CHECK(t, pl != NULL);
        if (!pl)
            continue;
        int x0, y0, x1, y1;
        plot_area(pl, &x0, &y0, &x1, &y1, NULL, NULL);
        unsigned char *img = plot_render(pl);
        CHECK(t, img != NULL);
        for (int k = 0; img && k < (d ? 5 : 3); k++)
            CHECK(t, blob(img, 800, x0, y0, x1, y1, pal[k], NULL, NULL) > 20);
        if (img) {
            CHECK(t, inked(img, 800, 0, 0, 799, y0 - 2) > 100); /* title */
            CHECK(t, inked(img, 800, 0, y0, x0 - 6, y1) > 100); /* y labels */
        }
        free(img);
        if (dir) {
            char path[512], err[256];
            snprintf(path, sizeof path, "%s/%s", dir, d ? "accuracy.png" : "sweep.png");
            CHECK(t, plot_write_png(pl, path, err, sizeof err) == 0);
        }
        plot_free(pl);
    }
}

/* The charts `ripples bench --accuracy` draws (rebuilt, as --replot does,
 * from the rows of docs/speed-vs-accuracy.md's two tables, where "sync" and
 * "sync tanh=fast", "coloured" and "coloured bands=2" sit close): no two
 * point labels meet, none leaves the data area, and every label is drawn.
 * Written to $PLOT_DEMO_DIR when set, to be looked at. */
static void test_accuracy_labels(test_ctx *t)
{
    const char *csv[2] = {"tests/data/accuracy-defaults.csv", "tests/data/accuracy-legacy-a.csv"};
    const char *dir = getenv("PLOT_DEMO_DIR");
    for (int c = 0; c < 2; c++) {
        char err[512] = "";
        plot *pl = bench_accuracy_chart(csv[c], err, sizeof err);
        CHECK(t, pl != NULL);
        if (!pl) {
            printf("     %s\n", err);
            continue;
        }
        int box[4 * 64], x0, y0, x1, y1;
        const int n = plot_note_boxes(pl, box, 64);
        plot_area(pl, &x0, &y0, &x1, &y1, NULL, NULL);
        CHECK(t, n == 24); /* 10 NO and 14 SCA methods besides the reference */
        int meet = 0, out = 0, hidden = 0;
        for (int i = 0; i < n; i++) {
            const int *a = box + 4 * i;
            hidden += a[2] < a[0];
            out += a[0] < x0 || a[1] < y0 || a[2] > x1 || a[3] > y1;
            for (int j = 0; j < i; j++) {
                const int *b = box + 4 * j;
                meet += a[0] <= b[2] && b[0] <= a[2] && a[1] <= b[3] && b[1] <= a[3];
            }
        }
        printf("     %s: %d labels, %d pairs meet, %d outside, %d not drawn\n", csv[c], n, meet,
               out, hidden);
        CHECK(t, meet == 0 && out == 0 && hidden == 0);
        if (dir) {
            char path[512];
            snprintf(path, sizeof path, "%s/bench-accuracy-%d.png", dir, c);
            CHECK(t, plot_write_png(pl, path, err, sizeof err) == 0);
        }
        plot_free(pl);
    }
}

/* Text grows with the figure: the sweep and reproduce charts (800 x 560)
 * get scale 2, small ones 1, and the labels of a chart there are twice as
 * tall as at scale 1. */
static void test_auto_scale(test_ctx *t)
{
    CHECK(t, plot_auto_scale(800, 560) == 2 && plot_auto_scale(1100, 720) == 2);
    CHECK(t, plot_auto_scale(400, 300) == 1 && plot_auto_scale(200, 499) == 1);
    CHECK(t, plot_auto_scale(1600, 1200) == 3 && plot_auto_scale(4000, 3000) == 4);
    CHECK(t, plot_font_width("x=1", 2) == 2 * plot_font_width("x=1", 1));
}

static const test_case cases[] = {
    {"ticks_linear_125", test_ticks_linear_125},
    {"ticks_log", test_ticks_log},
    {"ticks_bad", test_ticks_bad},
    {"tick_labels", test_tick_labels},
    {"marker_position", test_marker_position},
    {"log_axis_placement", test_log_axis_placement},
    {"error_bars", test_error_bars},
    {"nan_skipped", test_nan_skipped},
    {"auto_range", test_auto_range},
    {"empty_plot", test_empty_plot},
    {"write_errors", test_write_errors},
    {"bad_arguments", test_bad_arguments},
    {"text_clipped", test_text_clipped},
    {"far_points", test_far_points},
    {"hline_and_legend", test_hline_and_legend},
    {"demo_charts", test_demo_charts},
    {"accuracy_labels", test_accuracy_labels},
    {"auto_scale", test_auto_scale},
};

int main(int argc, char **argv)
{
    return test_run_all(cases, (int)(sizeof cases / sizeof *cases), argc > 1 ? argv[1] : NULL);
}
