/* test_render.c - unit tests for render.c: colours, hillshade, zoom, crop,
 * the profile panel, option checks and the RGB PNG writer.  Every test that
 * writes works in its own mkdtemp directory under /tmp and removes it.
 * Run: test_render [name-filter]. */
#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include <zlib.h>

#include "adler32.h"
#include "colormap.h"
#include "fsutil.h"
#include "harness.h"
#include "png_out.h"
#include "render.h"

#define PI 3.14159265358979323846

/* ---- helpers ------------------------------------------------------------ */

static int make_tmpdir(test_ctx *t, char *dir)
{
    strcpy(dir, "/tmp/ripples_render_XXXXXX");
    int ok = mkdtemp(dir) != NULL;
    CHECK(t, ok);
    return ok ? 0 : -1;
}

static const unsigned char *px(const unsigned char *img, int iw, int x, int y)
{
    return img + ((size_t)y * iw + x) * 3;
}

static int same(const unsigned char *a, const unsigned char *b)
{
    return a[0] == b[0] && a[1] == b[1] && a[2] == b[2];
}

/* Renders, writes to dir/f.png, decodes it back; returns the decoded image
 * (caller frees) and checks that it equals the rendered buffer. */
static unsigned char *render_decode(test_ctx *t, const double *h, int W, int H,
                                    const render_opts *o, int *iw, int *ih)
{
    char dir[64], path[128], err[256] = "";
    if (make_tmpdir(t, dir) != 0)
        return NULL;
    snprintf(path, sizeof path, "%s/f.png", dir);
    unsigned char *img = NULL, *dec = NULL;
    int rc = render_rgb(h, W, H, o, &img, iw, ih, err, sizeof err);
    CHECK(t, rc == 0);
    if (rc != 0) {
        fprintf(stderr, "  render_rgb: %s\n", err);
        rmdir(dir);
        return NULL;
    }
    CHECK(t, png_write_rgb_file(path, img, *iw, *ih, 0, NULL, NULL, err, sizeof err) == 0);
    int dw = 0, dh = 0;
    CHECK(t, png_read_rgb(path, &dec, &dw, &dh, err, sizeof err) == 0);
    CHECK(t, dw == *iw && dh == *ih);
    if (dec && dw == *iw && dh == *ih)
        CHECK(t, memcmp(dec, img, (size_t)dw * dh * 3) == 0);
    free(img);
    remove(path);
    rmdir(dir);
    return dec;
}

static unsigned char shaded(unsigned char c, double shade)
{
    return (unsigned char)(c * (0.35 + 0.65 * shade) + 0.5);
}

/* ---- tests -------------------------------------------------------------- */

static void test_unshaded_viridis(test_ctx *t)
{
    const double h[4] = {0, 1, 2, 3}; /* indices 0, 85, 170, 255 */
    const int idx[4] = {0, 85, 170, 255};
    render_opts o;
    render_opts_default(&o);
    o.shade = 0;
    o.vmin = 0;
    o.vmax = 3;
    int iw, ih;
    unsigned char *img = render_decode(t, h, 4, 1, &o, &iw, &ih);
    if (!img)
        return;
    CHECK(t, iw == 4 && ih == 1);
    for (int x = 0; x < 4; x++)
        CHECK(t, same(px(img, iw, x, 0), viridis_rgb[idx[x]]));
    free(img);
    /* autoscale gives the same picture */
    o.vmin = o.vmax = 0;
    img = render_decode(t, h, 4, 1, &o, &iw, &ih);
    if (img)
        for (int x = 0; x < 4; x++)
            CHECK(t, same(px(img, iw, x, 0), viridis_rgb[idx[x]]));
    free(img);
}

static void test_flat_shade(test_ctx *t)
{
    double h[25];
    for (int i = 0; i < 25; i++)
        h[i] = 0.5; /* with vmin 0, vmax 1: index (int)(128.0) = 128 */
    const double alts[3] = {45, 30, 90};
    for (int a = 0; a < 3; a++) {
        render_opts o;
        render_opts_default(&o);
        o.vmin = 0;
        o.vmax = 1;
        o.sun_altitude_deg = alts[a];
        o.sun_azimuth_deg = 123; /* irrelevant on the flat */
        int iw, ih;
        unsigned char *img = render_decode(t, h, 5, 5, &o, &iw, &ih);
        if (!img)
            continue;
        double cz = cos((90 - alts[a]) * PI / 180);
        const unsigned char *c = viridis_rgb[128];
        unsigned char want[3] = {shaded(c[0], cz), shaded(c[1], cz), shaded(c[2], cz)};
        int all = 1;
        for (int y = 0; y < ih; y++)
            for (int x = 0; x < iw; x++)
                all &= same(px(img, iw, x, y), want);
        CHECK(t, all);
        free(img);
    }
}

/* h = sin(2 pi x / 16), constant in y.  Cells x = 2 and x = 6 have the same
 * height; x = 2 rises towards +x, so it faces -x, towards the default sun
 * (azimuth 270) and must be brighter; with the sun at azimuth 90 the
 * reverse. */
static void test_ramp_facing(test_ctx *t)
{
    enum { W = 16, H = 4 };
    double h[W * H];
    for (int y = 0; y < H; y++)
        for (int x = 0; x < W; x++)
            h[y * W + x] = sin(2 * PI * x / W);
    render_opts o;
    render_opts_default(&o);
    o.vmin = -1;
    o.vmax = 1;
    unsigned char *img = NULL;
    int iw, ih;
    char err[256];
    CHECK(t, render_rgb(h, W, H, &o, &img, &iw, &ih, err, sizeof err) == 0);
    if (!img)
        return;
    const unsigned char *toward = px(img, iw, 2, 1), *away = px(img, iw, 6, 1);
    CHECK(t, toward[0] + toward[1] + toward[2] > away[0] + away[1] + away[2] + 30);
    free(img);
    o.sun_azimuth_deg = 90;
    CHECK(t, render_rgb(h, W, H, &o, &img, &iw, &ih, err, sizeof err) == 0);
    if (!img)
        return;
    toward = px(img, iw, 6, 1);
    away = px(img, iw, 2, 1);
    CHECK(t, toward[0] + toward[1] + toward[2] > away[0] + away[1] + away[2] + 30);
    free(img);
}

/* The renderer evaluates the hillshade without trig; compare with the
 * literal slope / aspect formula on an irregular periodic surface. */
static void test_matches_gdal_formula(test_ctx *t)
{
    enum { W = 9, H = 7 };
    double h[W * H];
    for (int y = 0; y < H; y++)
        for (int x = 0; x < W; x++)
            h[y * W + x] = sin(1.3 * x + 0.7 * y * y) + 0.4 * cos(2.1 * x * y + 0.3);
    render_opts o;
    render_opts_default(&o);
    o.vmin = -1.5;
    o.vmax = 1.5;
    o.z_factor = 1.7;
    o.sun_azimuth_deg = 300;
    o.sun_altitude_deg = 35;
    unsigned char *img = NULL;
    int iw, ih;
    char err[256];
    CHECK(t, render_rgb(h, W, H, &o, &img, &iw, &ih, err, sizeof err) == 0);
    if (!img)
        return;
    double zen = (90 - o.sun_altitude_deg) * PI / 180, az = o.sun_azimuth_deg * PI / 180;
    int maxdiff = 0;
    for (int y = 0; y < H; y++)
        for (int x = 0; x < W; x++) {
#define AT(dx, dy) h[((y + (dy) + H) % H) * W + (x + (dx) + W) % W]
            double a = AT(-1, -1), b = AT(0, -1), c = AT(1, -1), d = AT(-1, 0), f = AT(1, 0),
                   g = AT(-1, 1), hh = AT(0, 1), i = AT(1, 1);
#undef AT
            double p = o.z_factor * ((c + 2 * f + i) - (a + 2 * d + g)) / 8;
            double q = o.z_factor * ((g + 2 * hh + i) - (a + 2 * b + c)) / 8;
            double slope = atan(sqrt(p * p + q * q)), aspect = atan2(-p, q);
            double s = cos(zen) * cos(slope) + sin(zen) * sin(slope) * cos(az - aspect);
            s = s > 0 ? s : 0;
            int k = (int)((h[y * W + x] - o.vmin) / (o.vmax - o.vmin) * 255 + 0.5);
            for (int m = 0; m < 3; m++) {
                int dlt = abs((int)shaded(viridis_rgb[k][m], s) - (int)px(img, iw, x, y)[m]);
                maxdiff = dlt > maxdiff ? dlt : maxdiff;
            }
        }
    CHECK(t, maxdiff <= 1); /* rounding at a .5 boundary only */
    free(img);
}

static void test_zoom_replication(test_ctx *t)
{
    const double h[6] = {0, 1, 2, 3, 4, 5};
    render_opts o;
    render_opts_default(&o);
    o.shade = 0;
    o.vmin = 0;
    o.vmax = 5;
    o.zoom = 3;
    int iw, ih;
    unsigned char *img = render_decode(t, h, 3, 2, &o, &iw, &ih);
    if (!img)
        return;
    CHECK(t, iw == 9 && ih == 6);
    int all = 1;
    for (int y = 0; y < ih; y++)
        for (int x = 0; x < iw; x++)
            all &= same(px(img, iw, x, y), viridis_rgb[(y / 3) * 3 * 51 + (x / 3) * 51]);
    CHECK(t, all);
    free(img);
}

static void test_crop_wraps(test_ctx *t)
{
    enum { W = 4, H = 3 };
    double h[W * H]; /* cell (x, y) = 4y + x -> index (4y + x) * 23 with vmax 11 */
    for (int i = 0; i < W * H; i++)
        h[i] = i;
    render_opts o;
    render_opts_default(&o);
    o.shade = 0;
    o.vmin = 0;
    o.vmax = 11;
    o.zoom = 2;
    o.crop_x = 3;
    o.crop_y = 2;
    o.crop_w = 2;
    o.crop_h = 2;
    int iw, ih;
    unsigned char *img = render_decode(t, h, W, H, &o, &iw, &ih);
    if (!img)
        return;
    CHECK(t, iw == 4 && ih == 4);
    const int cells[2][2] = {{4 * 2 + 3, 4 * 2 + 0}, {4 * 0 + 3, 4 * 0 + 0}}; /* [j][k] */
    int all = 1;
    for (int y = 0; y < ih; y++)
        for (int x = 0; x < iw; x++)
            all &= same(px(img, iw, x, y), viridis_rgb[cells[y / 2][x / 2] * 255 / 11 +
                                                       ((cells[y / 2][x / 2] * 255 % 11) * 2 >= 11)]);
    CHECK(t, all);
    free(img);
    /* a plain interior window */
    o.crop_x = 1;
    o.crop_y = 1;
    o.crop_w = 1;
    o.crop_h = 1;
    o.zoom = 1;
    img = render_decode(t, h, W, H, &o, &iw, &ih);
    if (img) {
        CHECK(t, iw == 1 && ih == 1);
        CHECK(t, same(px(img, iw, 0, 0), viridis_rgb[(int)(5.0 / 11 * 255 + 0.5)]));
    }
    free(img);
}

static int is_dark(const unsigned char *p)
{
    return p[0] < 64 && p[1] < 64 && p[2] < 64;
}

static int is_white(const unsigned char *p)
{
    return p[0] == 255 && p[1] == 255 && p[2] == 255;
}

static void test_profile_panel(test_ctx *t)
{
    enum { W = 8, H = 4, PH = 11 };
    double h[W * H];
    for (int y = 0; y < H; y++)
        for (int x = 0; x < W; x++)
            h[y * W + x] = y == 1 ? (x < 4 ? 0.2 : 0.8) : 0.5;
    render_opts o;
    render_opts_default(&o);
    o.shade = 0;
    o.vmin = 0;
    o.vmax = 1;
    o.zoom = 2;
    o.profile_row = 1;
    o.profile_height = PH;
    int iw, ih;
    unsigned char *img = render_decode(t, h, W, H, &o, &iw, &ih);
    if (!img)
        return;
    CHECK(t, iw == W * 2 && ih == H * 2 + PH);
    /* py = 8 + round(10 * (1 - v)): 0.2 -> 16, 0.8 -> 10 */
    for (int x = 0; x < 6; x++) { /* left flat part, k = 0..2 */
        for (int y = H * 2; y < ih; y++)
            CHECK(t, y == 16 ? is_dark(px(img, iw, x, y)) : is_white(px(img, iw, x, y)));
    }
    for (int x = 10; x < iw; x++) { /* right flat part, k = 5..7 */
        for (int y = H * 2; y < ih; y++)
            CHECK(t, y == 10 ? is_dark(px(img, iw, x, y)) : is_white(px(img, iw, x, y)));
    }
    /* the step between k = 3 (x = 7) and k = 4 (x = 9) is joined */
    int joined = 0;
    for (int y = 10; y <= 16; y++)
        joined += is_dark(px(img, iw, 7, y)) || is_dark(px(img, iw, 8, y)) ||
                  is_dark(px(img, iw, 9, y));
    CHECK(t, joined == 7);
    /* red marker: 2 rows from the even row at or above the middle of row
     * 1's block (pixel rows 2..3; the middle is row 3) */
    const unsigned char red[3] = {230, 30, 30};
    for (int x = 0; x < iw; x++) {
        CHECK(t, same(px(img, iw, x, 2), red) && same(px(img, iw, x, 3), red));
        CHECK(t, !same(px(img, iw, x, 1), red) && !same(px(img, iw, x, 4), red));
    }
    free(img);
    /* a crop without that row: no marker, panel still there */
    o.crop_x = 0;
    o.crop_y = 2;
    o.crop_w = W;
    o.crop_h = 2;
    img = render_decode(t, h, W, H, &o, &iw, &ih);
    if (img) {
        CHECK(t, ih == 2 * 2 + PH);
        int reds = 0;
        for (int i = 0; i < iw * 4; i++)
            reds += same(img + (size_t)i * 3, red);
        CHECK(t, reds == 0);
        CHECK(t, is_dark(px(img, iw, 0, 4 + 8)));
    }
    free(img);
}

static void test_bad_options(test_ctx *t)
{
    double h[12] = {0};
    render_opts bad[9];
    for (int i = 0; i < 9; i++)
        render_opts_default(&bad[i]);
    bad[0].zoom = 0;
    bad[1].zoom = 65;
    bad[2].crop_w = 2, bad[2].crop_h = 1, bad[2].crop_x = 4; /* W = 4 */
    bad[3].crop_w = 5, bad[3].crop_h = 1;
    bad[4].crop_w = 1, bad[4].crop_h = 4; /* H = 3 */
    bad[5].profile_row = 3;
    bad[6].profile_row = -2;
    bad[7].profile_row = 0, bad[7].profile_height = 0;
    bad[8].sun_altitude_deg = 0;
    for (int i = 0; i < 9; i++) {
        char err[256] = "";
        unsigned char *img = (unsigned char *)1;
        int iw = -7, ih = -7;
        CHECK(t, render_rgb(h, 4, 3, &bad[i], &img, &iw, &ih, err, sizeof err) == -1);
        CHECK(t, img == NULL);
        CHECK(t, strncmp(err, "render: ", 8) == 0);
        if (i == 0 || i == 1)
            CHECK(t, strstr(err, "zoom") != NULL);
        if (i >= 2 && i <= 4)
            CHECK(t, strstr(err, "crop") != NULL);
        if (i == 5 || i == 6)
            CHECK(t, strstr(err, "profile_row") != NULL);
        if (i == 7)
            CHECK(t, strstr(err, "profile_height") != NULL);
    }
    char err[256] = "";
    unsigned char *img = NULL;
    int iw, ih;
    CHECK(t, render_rgb(h, 0, 3, NULL, &img, &iw, &ih, err, sizeof err) == -1);
    /* NULL options are the defaults */
    CHECK(t, render_rgb(h, 4, 3, NULL, &img, &iw, &ih, err, sizeof err) == 0);
    CHECK(t, iw == 4 && ih == 3);
    free(img);
}

static void test_png_text_and_atomic(test_ctx *t)
{
    char dir[64], path[128], part[140], err[256] = "";
    if (make_tmpdir(t, dir) != 0)
        return;
    snprintf(path, sizeof path, "%s/t.png", dir);
    snprintf(part, sizeof part, "%s.part", path);
    unsigned char rgb[5 * 3 * 3];
    for (size_t i = 0; i < sizeof rgb; i++)
        rgb[i] = (unsigned char)(i * 17);
    const char *keys[] = {"Software", "parameters"};
    const char *vals[] = {"ripples test", "model=sca W=5 H=3 delta=4.5"};
    CHECK(t, png_write_rgb_file(path, rgb, 5, 3, 2, keys, vals, err, sizeof err) == 0);
    CHECK(t, !fs_exists(part));
    char v[128];
    CHECK(t, png_read_text(path, "Software", v, sizeof v) == 0 && strcmp(v, vals[0]) == 0);
    CHECK(t, png_read_text(path, "parameters", v, sizeof v) == 0 && strcmp(v, vals[1]) == 0);
    CHECK(t, png_read_text(path, "absent", v, sizeof v) == -1);
    unsigned char *dec = NULL;
    int w = 0, h = 0;
    CHECK(t, png_read_rgb(path, &dec, &w, &h, err, sizeof err) == 0);
    CHECK(t, w == 5 && h == 3 && dec && memcmp(dec, rgb, sizeof rgb) == 0);
    free(dec);
    remove(path);
    /* bad key: refused before any file exists */
    const char *badk[] = {""};
    CHECK(t, png_write_rgb_file(path, rgb, 5, 3, 1, badk, vals, err, sizeof err) == -1);
    CHECK(t, strstr(err, "text key") != NULL);
    CHECK(t, !fs_exists(path) && !fs_exists(part));
    CHECK(t, png_write_rgb_file(path, rgb, 0, 3, 0, NULL, NULL, err, sizeof err) == -1);
    CHECK(t, !fs_exists(path) && !fs_exists(part));
    /* unwritable directory: -1, message names the path, nothing left */
    char bad[160];
    snprintf(bad, sizeof bad, "%s/no/such/dir/x.png", dir);
    err[0] = '\0';
    CHECK(t, png_write_rgb_file(bad, rgb, 5, 3, 0, NULL, NULL, err, sizeof err) == -1);
    CHECK(t, strstr(err, "no/such/dir") != NULL);
    /* a full disk mid-stream, if /dev/full exists: the afile error surfaces */
    if (fs_exists("/dev/full")) {
        unsigned char *big = malloc(300 * 300 * 3);
        if (big) {
            for (size_t i = 0; i < 300 * 300 * 3; i++)
                big[i] = (unsigned char)(i * 2654435761u >> 13);
            /* afile writes <path>.part; point it at /dev/full via a symlink */
            char lpath[160], lpart[170];
            snprintf(lpath, sizeof lpath, "%s/full.png", dir);
            snprintf(lpart, sizeof lpart, "%s.part", lpath);
            if (symlink("/dev/full", lpart) == 0) {
                err[0] = '\0';
                int rc = png_write_rgb_file(lpath, big, 300, 300, 0, NULL, NULL, err, sizeof err);
                CHECK(t, rc == -1);
                CHECK(t, strstr(err, "No space") != NULL); /* ENOSPC via afile */
                CHECK(t, !fs_exists(lpath));
                remove(lpart);
            }
            free(big);
        }
    }
    rmdir(dir);
}

/* The writer's own deflate coder (runs of a repeated byte, rows equal to the
 * one above as filter UP) on images built to reach each of its paths: a
 * 1-pixel-wide image (a repeated row's zeros: two literals, no run), runs of
 * 1..1000 equal filtered bytes (runs cut at 258 with 0, 1 or 2 bytes left),
 * rows that repeat after a row ending in 2, noise (9-bit literals), 1 x 1.
 * libpng decodes each (checking the Adler-32 and every CRC) to the pixels
 * written. */
static void test_png_encoder_roundtrip(test_ctx *t)
{
    char dir[64], path[128], err[256] = "";
    if (make_tmpdir(t, dir) != 0)
        return;
    snprintf(path, sizeof path, "%s/e.png", dir);
    const int sizes[][2] = {{1, 1}, {1, 7}, {2, 5}, {86, 4}, {87, 6}, {200, 9}, {301, 13},
                            {700, 8}};
    uint32_t r = 12345;
    for (size_t c = 0; c < sizeof sizes / sizeof sizes[0]; c++) {
        for (int kind = 0; kind < 4; kind++) {
            const int w = sizes[c][0], h = sizes[c][1];
            unsigned char *img = malloc((size_t)w * h * 3);
            if (!img) {
                CHECK(t, 0);
                break;
            }
            for (int y = 0; y < h; y++) {
                unsigned char *row = img + (size_t)y * w * 3;
                if (y > 0 && (y % 3 != 0 || kind == 2)) { /* repeats the row above */
                    memcpy(row, row - (size_t)w * 3, (size_t)w * 3);
                    continue;
                }
                /* kind 3: stretches of one pixel repeated 1 + reps[] times
                 * (the coder's matches at distance 3: a few pixels, the
                 * 16-byte scan, 86 pixels = one match of 258 bytes and the
                 * pixels on either side of it), each stretch's colour
                 * random, the last one cut by the row's end */
                if (kind == 3) {
                    static const int reps[] = {0, 1, 2, 3, 4, 5, 6, 85, 86, 87, 88, 172, 173};
                    for (int x = 0, j = (int)(c + (size_t)y) % 13, left = 0; x < w; x++) {
                        if (left == 0 || x == 0) {
                            r = r * 1103515245u + 12345u;
                            for (int k = 0; k < 3; k++)
                                row[3 * x + k] = (unsigned char)(r >> (8 * k + 8));
                            left = reps[j++ % 13] + 1;
                        } else {
                            memcpy(row + 3 * x, row + 3 * x - 3, 3);
                        }
                        left--;
                    }
                    continue;
                }
                /* kind 0: noise; 1 and 2: bytes equal to the byte 3 before
                 * them in runs of the lengths in run[] (0 or more of them 258
                 * long, then 0, 1 or 2 bytes left; runs that start and end
                 * inside a pixel) between bytes 7 more than it */
                static const int run[] = {1, 2, 3, 4, 259, 260, 261, 517, 518, 1000};
                for (int i = 0, j = (int)(c + (size_t)y) % 10, left = 0; i < w * 3; i++) {
                    r = r * 1103515245u + 12345u;
                    int f = (int)(r >> 24);
                    if (kind != 0) {
                        f = left > 0 ? 0 : 7;
                        left = left > 0 ? left - 1 : run[j++ % 10];
                    }
                    row[i] = (unsigned char)(i < 3 ? f : f + row[i - 3]);
                }
                row[w * 3 - 1] = 2; /* the byte before the next row's filter byte */
            }
            const int rc = png_write_rgb_file(path, img, w, h, 0, NULL, NULL, err, sizeof err);
            CHECK(t, rc == 0);
            unsigned char *dec = NULL;
            int dw = 0, dh = 0;
            CHECK(t, rc != 0 || png_read_rgb(path, &dec, &dw, &dh, err, sizeof err) == 0);
            if (!(dec && dw == w && dh == h && memcmp(dec, img, (size_t)w * h * 3) == 0)) {
                CHECK(t, 0);
                fprintf(stderr, "  %d x %d kind %d: %s\n", w, h, kind, err);
            }
            free(dec);
            free(img);
            remove(path);
        }
    }
    rmdir(dir);
}

/* BT.601 full-range RGB -> Y, Cb, Cr and back, as ffmpeg's yuv420p does
 * it, to check what survives chroma subsampling. */
static void to_ycc(const unsigned char *p, double *y, double *cb, double *cr)
{
    *y = 0.299 * p[0] + 0.587 * p[1] + 0.114 * p[2];
    *cb = 128 - 0.168736 * p[0] - 0.331264 * p[1] + 0.5 * p[2];
    *cr = 128 + 0.5 * p[0] - 0.418688 * p[1] - 0.081312 * p[2];
}

/* The row marker is 2 pixels tall from an even row at every zoom and row, so
 * each 2 x 2 chroma block it touches is all red: after yuv420p subsampling
 * (chroma averaged over 2 x 2 blocks, each pixel keeping its own luma) the
 * line is still red (R well above G and B), where a 1-pixel line mixed with
 * the map's greens (the old marker) goes grey. */
static void test_marker_survives_yuv420p(test_ctx *t)
{
    enum { W = 40, H = 30 };
    double h[W * H];
    for (int i = 0; i < W * H; i++)
        h[i] = (i % W) * 0.1 + (i / W) * 0.05; /* mid-map greens and blues */
    const unsigned char red[3] = {230, 30, 30};
    int bad = 0, checked = 0;
    for (int z = 1; z <= 5; z++)
        for (int row = 0; row < H; row += 7) {
            render_opts o;
            render_opts_default(&o);
            o.zoom = z;
            o.profile_row = row;
            o.profile_height = 16;
            unsigned char *img = NULL;
            int iw, ih;
            char err[256];
            if (render_rgb(h, W, H, &o, &img, &iw, &ih, err, sizeof err) != 0) {
                CHECK(t, 0);
                continue;
            }
            int first = -1, rows = 0;
            for (int y = 0; y < H * z; y++)
                if (same(px(img, iw, iw / 2, y), red)) {
                    first = first < 0 ? y : first;
                    rows++;
                }
            CHECK(t, rows == 2 && first % 2 == 0 && first / z <= row && (first + 1) / z >= row);
            for (int y = first & ~1; first >= 0 && y < first + 2; y++)
                for (int x = 0; x + 1 < iw; x += 2) {
                    double cb = 0, cr = 0, yy, b, r;
                    for (int k = 0; k < 4; k++) {
                        to_ycc(px(img, iw, x + (k & 1), (y & ~1) + (k >> 1)), &yy, &b, &r);
                        cb += b / 4;
                        cr += r / 4;
                    }
                    to_ycc(px(img, iw, x, y), &yy, &b, &r);
                    const double R = yy + 1.402 * (cr - 128);
                    const double G = yy - 0.344136 * (cb - 128) - 0.714136 * (cr - 128);
                    const double B = yy + 1.772 * (cb - 128);
                    bad += !(R > G + 120 && R > B + 120);
                    checked++;
                }
            free(img);
        }
    printf("     %d marker pixels after 4:2:0 subsampling, %d not red\n", checked, bad);
    CHECK(t, checked > 0 && bad == 0);
}

/* render_png_reuse draws into memory a different frame used before (a
 * larger one, and one of the same size with a profile panel, an axis and
 * another caption) and writes the file render_png writes: no byte of an
 * earlier frame shows through. */
static void test_png_reuse_same_file(test_ctx *t)
{
    enum { W = 40, H = 30 };
    double a[W * H], b[2 * W * 2 * H];
    for (int i = 0; i < W * H; i++)
        a[i] = sin(i * 0.37) + 0.2 * cos(i * 1.9);
    for (int i = 0; i < 4 * W * H; i++)
        b[i] = 5.0 * cos(i * 0.11) - 2.0;
    char dir[64], p1[128], p2[128], err[256];
    if (make_tmpdir(t, dir) != 0)
        return;
    snprintf(p1, sizeof p1, "%s/fresh.png", dir);
    snprintf(p2, sizeof p2, "%s/reused.png", dir);
    render_opts o, other;
    render_opts_default(&o);
    o.zoom = 4;
    o.annotate = 1;
    o.caption[0] = "t = 1";
    other = o;
    other.profile_row = 7;
    other.profile_height = 64;
    other.caption[0] = "t = 123456789, a longer caption than the other";
    render_buffers rb = {0};
    int same = 1;
    for (int k = 0; k < 3; k++) {
        const double *before = k == 0 ? b : a;
        const int bw = k == 0 ? 2 * W : W, bh = k == 0 ? 2 * H : H;
        CHECK(t, render_png_reuse(p2, before, bw, bh, k == 1 ? &other : &o, NULL, 0, NULL, NULL,
                                  &rb, NULL, NULL, err, sizeof err) == 0);
        const render_opts *want = k == 2 ? &other : &o;
        CHECK(t, render_png(p1, a, W, H, want, NULL, 0, NULL, NULL, NULL, NULL, err,
                            sizeof err) == 0);
        CHECK(t, render_png_reuse(p2, a, W, H, want, NULL, 0, NULL, NULL, &rb, NULL, NULL, err,
                                  sizeof err) == 0);
        same &= test_same_file(p1, p2);
    }
    CHECK(t, same && rb.rgb && rb.png.p);
    render_buffers_free(&rb);
    remove(p1);
    remove(p2);
    rmdir(dir);
}

/* The frames' path draws a zoomed map's rows once and hands the encoder a
 * table of rows, those of one lattice row the same pointer
 * (png_write_rows_reuse): the pixels are render_rgb's contiguous image's,
 * with and without the strip, zoomed or not, cropped, and with a profile
 * (which takes the contiguous path); and the encoder writes the same bytes
 * from a table with shared rows as from the image they expand to. */
static void test_rows_same_pixels(test_ctx *t)
{
    enum { W = 37, H = 23 };
    double a[W * H];
    for (int i = 0; i < W * H; i++)
        a[i] = sin(i * 0.29) + 0.3 * cos(i * 2.3);
    char dir[64], path[128], p2[128], err[256] = "";
    if (make_tmpdir(t, dir) != 0)
        return;
    snprintf(path, sizeof path, "%s/rows.png", dir);
    snprintf(p2, sizeof p2, "%s/flat.png", dir);
    render_opts o[6];
    for (int k = 0; k < 6; k++) {
        render_opts_default(&o[k]);
        o[k].caption[0] = "t = 12";
        o[k].caption[1] = "a caption long enough to wrap onto a second line of the strip";
    }
    o[0].zoom = 4, o[0].annotate = 1;
    o[1].zoom = 1, o[1].annotate = 1;
    o[2].zoom = 3, o[2].annotate = 0;
    o[3].zoom = 5, o[3].annotate = 1, o[3].crop_x = 30, o[3].crop_y = 20, o[3].crop_w = 12,
    o[3].crop_h = 9;
    o[4].zoom = 4, o[4].annotate = 1, o[4].profile_row = 5, o[4].profile_height = 64;
    o[5].zoom = 2, o[5].annotate = 1, o[5].shade = 0, o[5].vmin = -0.5, o[5].vmax = 0.5;
    render_buffers rb = {0};
    int pixels = 1, bytes = 1;
    for (int k = 0; k < 6; k++) {
        unsigned char *img = NULL, *dec = NULL;
        int iw = 0, ih = 0, dw = 0, dh = 0;
        CHECK(t, render_rgb(a, W, H, &o[k], &img, &iw, &ih, err, sizeof err) == 0);
        CHECK(t, render_png_reuse(path, a, W, H, &o[k], NULL, 0, NULL, NULL, &rb, NULL, NULL, err,
                                  sizeof err) == 0);
        CHECK(t, png_read_rgb(path, &dec, &dw, &dh, err, sizeof err) == 0);
        pixels &= img && dec && dw == iw && dh == ih &&
                   memcmp(dec, img, (size_t)iw * (size_t)ih * 3) == 0;
        /* the encoder alone: rows y and y + 1 of every pair that are equal
         * given as one pointer, against the contiguous image */
        const unsigned char **rows = img ? malloc((size_t)ih * sizeof *rows) : NULL;
        if (rows) {
            const size_t rbytes = (size_t)iw * 3;
            for (int y = 0; y < ih; y++)
                rows[y] = y > 0 && memcmp(img + y * rbytes, rows[y - 1], rbytes) == 0
                              ? rows[y - 1]
                              : img + y * rbytes;
            const char *key[] = {"k"}, *val[] = {"v"};
            png_buffer pb = {0};
            CHECK(t, png_write_rows_reuse(path, rows, iw, ih, 1, key, val, &pb, err,
                                          sizeof err) == 0);
            CHECK(t, png_write_rgb_file(p2, img, iw, ih, 1, key, val, err, sizeof err) == 0);
            png_buffer_free(&pb);
            bytes &= test_same_file(path, p2);
        }
        CHECK(t, rows != NULL);
        free(rows);
        free(img);
        free(dec);
    }
    CHECK(t, pixels);
    CHECK(t, bytes);
    render_buffers_free(&rb);
    remove(path);
    remove(p2);
    rmdir(dir);
}

/* render_png's text chunks give back the colour range exactly: the lattice's
 * own min and max, or the fixed vmin / vmax, with the caller's scale word;
 * bad options write nothing and return -2. */
static void test_range_chunks(test_ctx *t)
{
    enum { W = 9, H = 7 };
    double h[W * H];
    for (int i = 0; i < W * H; i++)
        h[i] = sin(i * 0.7) * 3.1 + 0.123456789;
    h[5] = NAN; /* skipped by the range, like render_rgb */
    double lo = HUGE_VAL, hi = -HUGE_VAL;
    for (int i = 0; i < W * H; i++)
        if (isfinite(h[i])) {
            lo = h[i] < lo ? h[i] : lo;
            hi = h[i] > hi ? h[i] : hi;
        }
    char dir[64], path[128], err[256], v[64];
    if (make_tmpdir(t, dir) != 0)
        return;
    snprintf(path, sizeof path, "%s/r.png", dir);
    const char *keys[] = {"source"}, *vals[] = {"test"};
    for (int fixed = 0; fixed < 2; fixed++) {
        render_opts o;
        render_opts_default(&o);
        o.annotate = fixed; /* the strip changes the image, not the chunks */
        if (fixed) {
            o.vmin = -1.25;
            o.vmax = 0.1 + 0.2; /* 0.30000000000000004: must come back bit for bit */
        }
        int iw = 0, ih = 0;
        CHECK(t, render_png(path, h, W, H, &o, fixed ? "fixed" : NULL, 1, keys, vals, &iw, &ih,
                            err, sizeof err) == 0);
        CHECK(t, iw == W && (fixed ? ih > H : ih == H));
        double a = NAN, b = NAN;
        CHECK(t, png_read_text(path, "vmin", v, sizeof v) == 0 && (a = strtod(v, NULL), 1));
        CHECK(t, png_read_text(path, "vmax", v, sizeof v) == 0 && (b = strtod(v, NULL), 1));
        CHECK(t, a == (fixed ? -1.25 : lo) && b == (fixed ? 0.1 + 0.2 : hi));
        CHECK(t, png_read_text(path, "scale", v, sizeof v) == 0 &&
                     strcmp(v, fixed ? "fixed" : "lattice") == 0);
        CHECK(t, png_read_text(path, "colormap", v, sizeof v) == 0 &&
                     strcmp(v, "viridis, hillshaded") == 0);
        CHECK(t, png_read_text(path, "source", v, sizeof v) == 0 && strcmp(v, "test") == 0);
        /* the heights come back from an unshaded frame to within half a level */
        o.shade = 0;
        o.annotate = 0;
        CHECK(t, render_png(path, h, W, H, &o, NULL, 0, NULL, NULL, NULL, NULL, err,
                            sizeof err) == 0);
        png_read_text(path, "vmin", v, sizeof v);
        a = strtod(v, NULL);
        png_read_text(path, "vmax", v, sizeof v);
        b = strtod(v, NULL);
        unsigned char *img = NULL;
        int w2, h2;
        double worst = 0;
        if (png_read_rgb(path, &img, &w2, &h2, err, sizeof err) == 0) {
            for (int i = 0; i < W * H; i++) {
                if (!isfinite(h[i]) || h[i] < a || h[i] > b)
                    continue;
                int best = 0, bd = 1 << 30;
                for (int c = 0; c < 256; c++) {
                    int d = 0;
                    for (int m = 0; m < 3; m++)
                        d += abs(viridis_rgb[c][m] - img[3 * i + m]);
                    if (d < bd) {
                        bd = d;
                        best = c;
                    }
                }
                const double e = fabs(a + best / 255.0 * (b - a) - h[i]);
                worst = e > worst ? e : worst;
            }
        }
        CHECK(t, img != NULL && worst <= (b - a) / 510 * 1.000001);
        free(img);
    }
    render_opts bad;
    render_opts_default(&bad);
    bad.zoom = 0;
    remove(path);
    CHECK(t, render_png(path, h, W, H, &bad, NULL, 0, NULL, NULL, NULL, NULL, err, sizeof err) == -2);
    CHECK(t, !fs_exists(path));
    rmdir(dir);
}

/* Number of pixels darker than 100 in every channel inside a rectangle. */
static int dark_pixels(const unsigned char *img, int iw, int x0, int y0, int x1, int y1)
{
    int n = 0;
    for (int y = y0; y <= y1; y++)
        for (int x = x0; x <= x1; x++) {
            const unsigned char *p = px(img, iw, x, y);
            n += p[0] < 100 && p[1] < 100 && p[2] < 100;
        }
    return n;
}

/* The annotation strip: the map above it is the bare render's, pixel for
 * pixel; below it the colour bar runs from viridis 0 (left) to 255 (right);
 * the captions are inked; and the strip's height does not depend on the
 * heights or on the length of caption line 0, so a run's frames (t changes)
 * keep one size. */
static void test_annotation_strip(test_ctx *t)
{
    enum { W = 150, H = 40, Z = 4 };
    static double h[W * H];
    for (int i = 0; i < W * H; i++)
        h[i] = sin((i % W) * 0.2) * 2 + (i / W) * 0.01;
    render_opts o;
    render_opts_default(&o);
    o.zoom = Z;
    unsigned char *bare = NULL, *ann = NULL, *ann2 = NULL;
    int bw, bh, aw, ah, aw2, ah2;
    char err[256];
    CHECK(t, render_rgb(h, W, H, &o, &bare, &bw, &bh, err, sizeof err) == 0);
    o.annotate = 1;
    o.caption[0] = "t = 100 (0.01667 MCS), colour scale: run";
    o.caption[1] = "SCA 150 x 40, flux E, q0 = 0.3, delta = 12.5, eps = 0.3, D = 0.4, theta_r = 37, "
                   "tau = 1e-09, scheme coloured, seed 1";
    CHECK(t, render_rgb(h, W, H, &o, &ann, &aw, &ah, err, sizeof err) == 0);
    double h2[W * H];
    for (int i = 0; i < W * H; i++)
        h2[i] = h[i] * 1000;
    o.caption[0] = "t = 123456789012 (2.058e+07 MCS), colour scale: run";
    CHECK(t, render_rgb(h2, W, H, &o, &ann2, &aw2, &ah2, err, sizeof err) == 0);
    if (bare && ann && ann2) {
        CHECK(t, aw == bw && ah > bh + 40 && aw2 == aw && ah2 == ah);
        CHECK(t, memcmp(bare, ann, (size_t)bw * bh * 3) == 0);
        /* the bar: its first row of colour, found below the map */
        int by = -1;
        for (int y = bh; y < ah && by < 0; y++)
            if (!same(px(ann, aw, aw / 2, y), (const unsigned char[3]){255, 255, 255}))
                by = y;
        CHECK(t, by > bh);
        if (by > bh) {
            int l = 0, r = aw - 1;
            while (l < aw && !same(px(ann, aw, l, by + 2), viridis_rgb[0]))
                l++;
            while (r > 0 && !same(px(ann, aw, r, by + 2), viridis_rgb[255]))
                r--;
            CHECK(t, l < aw / 4 && r > aw * 3 / 4);
            /* text: tick labels and three caption lines below the bar */
            CHECK(t, dark_pixels(ann, aw, 0, by + 12, aw - 1, ah - 1) > 500);
        }
    }
    free(bare);
    free(ann);
    free(ann2);
}

/* A wide panel gets a height axis: a gutter left of map and panel (the map
 * moves right by it, unchanged), tick marks on the axis line at round
 * heights, each with a label in the gutter, and grid lines across. */
static void test_profile_axis(test_ctx *t)
{
    enum { W = 100, H = 10, Z = 2, PH = 96 };
    double h[W * H];
    for (int i = 0; i < W * H; i++)
        h[i] = (i % W) / 9.9; /* 0 .. 10 along x */
    render_opts o;
    render_opts_default(&o);
    o.zoom = Z;
    o.shade = 0;
    o.vmin = 0;
    o.vmax = 10;
    unsigned char *map = NULL, *img = NULL;
    int mw, mh, iw, ih;
    char err[256];
    CHECK(t, render_rgb(h, W, H, &o, &map, &mw, &mh, err, sizeof err) == 0);
    o.profile_row = 3;
    o.profile_height = PH;
    CHECK(t, render_rgb(h, W, H, &o, &img, &iw, &ih, err, sizeof err) == 0);
    if (map && img) {
        const int gx = iw - mw;
        CHECK(t, gx >= 20 && gx <= 60 && ih == mh + PH);
        int same_map = 1;
        for (int y = 0; y < mh; y++)
            if (y / Z != 3)
                same_map &= memcmp(px(img, iw, gx, y), px(map, mw, 0, y), (size_t)mw * 3) == 0;
        CHECK(t, same_map);
        /* ticks at 0, 2, .., 10 or 0, 5, 10: rows y0 + (PH - 1) (10 - v) / 10 */
        int ticks = 0, labelled = 0, grid = 0;
        for (int v = 0; v <= 10; v++) {
            const int y = mh + (int)((PH - 1) * (10 - v) / 10.0 + 0.5);
            const unsigned char *tk = px(img, iw, gx - 3, y);
            if (!(tk[0] < 120 && tk[1] < 120 && tk[2] < 120))
                continue;
            ticks++;
            labelled += dark_pixels(img, iw, 0, y - 6 < mh ? mh : y - 6, gx - 8,
                                    y + 6 >= ih ? ih - 1 : y + 6) > 5;
            grid += same(px(img, iw, gx + 3 * iw / 4 - gx / 2, y), (const unsigned char[3]){225, 225, 225}) ||
                    same(px(img, iw, gx + 10, y), (const unsigned char[3]){225, 225, 225});
        }
        printf("     axis: %d ticks, %d labelled, %d with grid lines\n", ticks, labelled, grid);
        CHECK(t, ticks >= 3 && labelled == ticks && grid >= ticks - 1);
    }
    free(map);
    free(img);
}

/* adler32_update against zlib's adler32, chained from several starting
 * sums: random bytes, all 0xFF (the largest sums, to reach any overflow) and
 * zeros, lengths around the 16-byte blocks and the 5552-byte reduction. */
static void test_adler32_matches_zlib(test_ctx *t)
{
    enum { N = 3 * 5552 + 100 };
    unsigned char *buf = malloc(N);
    CHECK(t, buf != NULL);
    if (!buf)
        return;
    uint64_t x = 0x9E3779B97F4A7C15u;
    const size_t lens[] = {0, 1, 15, 16, 17, 31, 32, 33, 100, 5551, 5552, 5553, 5568, 11104,
                           11105, N};
    int bad = 0, cases = 0;
    for (int fill = 0; fill < 3; fill++) {
        for (size_t i = 0; i < N; i++) {
            x ^= x << 13, x ^= x >> 7, x ^= x << 17;
            buf[i] = fill == 0 ? (unsigned char)(x >> 24) : fill == 1 ? 0xFF : 0;
        }
        for (size_t a = 0; a < sizeof lens / sizeof *lens; a++)
            for (size_t off = 0; off < 3; off++) {
                const size_t n = lens[a] - (lens[a] >= off ? off : 0);
                /* from 1, from a sum near the modulus, and chained */
                const uint32_t starts[] = {1, 65520u << 16 | 65520u,
                                           (uint32_t)adler32(1, buf + N - 777, 777)};
                for (int s = 0; s < 3; s++) {
                    const uint32_t want = (uint32_t)adler32(starts[s], buf + off, (uInt)n);
                    const uint32_t got = adler32_update(starts[s], buf + off, n);
                    bad += want != got;
                    cases++;
                }
            }
    }
    printf("     %d sums, %d differ from zlib's\n", cases, bad);
    CHECK(t, bad == 0);
    free(buf);
}

static const test_case cases[] = {
    {"unshaded_viridis", test_unshaded_viridis},
    {"flat_shade", test_flat_shade},
    {"ramp_facing", test_ramp_facing},
    {"matches_gdal_formula", test_matches_gdal_formula},
    {"zoom_replication", test_zoom_replication},
    {"crop_wraps", test_crop_wraps},
    {"profile_panel", test_profile_panel},
    {"bad_options", test_bad_options},
    {"png_text_and_atomic", test_png_text_and_atomic},
    {"png_encoder_roundtrip", test_png_encoder_roundtrip},
    {"adler32_matches_zlib", test_adler32_matches_zlib},
    {"marker_survives_yuv420p", test_marker_survives_yuv420p},
    {"range_chunks", test_range_chunks},
    {"png_reuse_same_file", test_png_reuse_same_file},
    {"rows_same_pixels", test_rows_same_pixels},
    {"annotation_strip", test_annotation_strip},
    {"profile_axis", test_profile_axis},
};

int main(int argc, char **argv)
{
    return test_run_all(cases, sizeof cases / sizeof *cases, argc > 1 ? argv[1] : NULL);
}
