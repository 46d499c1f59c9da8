/* render.c - shaded, zoomed, cropped RGB frames with a profile panel (and its
 * height axis) and an annotation strip, in the chart module's font (plot.h);
 * render_png writes them with their colour range in text chunks through
 * png_write_rgb_file (png_out.h).  Contract in render.h; picture in
 * docs/frames.md. */
#include "render.h"

#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "colormap.h"
#include "fsutil.h"
#include "periodic.h"
#include "plot.h"

#define RENDER_MAX_SIDE 1000000 /* libpng's default reader limit */
#define PI 3.14159265358979323846

/* Blend: colour * (SHADE_AMBIENT + (1 - SHADE_AMBIENT) * shade). */
#define SHADE_AMBIENT 0.35

static const unsigned char PROFILE_INK[3] = {24, 24, 24};
static const unsigned char MARKER_INK[3] = {230, 30, 30};
static const unsigned char WHITE_INK[3] = {255, 255, 255};
static const unsigned char TEXT_INK[3] = {34, 34, 34};
static const unsigned char AXIS_INK[3] = {90, 90, 90};
static const unsigned char GRID_INK[3] = {225, 225, 225};

#define PROFILE_AXIS_MIN_W 64  /* narrower or lower panels stay bare: no room for labels */
#define PROFILE_AXIS_MIN_H 24
#define STRIP_CAPTION_LINES 3  /* lines the wrapped caption may take */

void render_opts_default(render_opts *o)
{
    o->vmin = 0.0;
    o->vmax = 0.0;
    o->zoom = 1;
    o->shade = 1;
    o->sun_azimuth_deg = 270.0;
    o->sun_altitude_deg = 45.0;
    o->z_factor = 2.5;
    o->crop_x = o->crop_y = o->crop_w = o->crop_h = 0;
    o->profile_row = -1;
    o->profile_height = 96;
    o->annotate = 0;
    o->caption[0] = o->caption[1] = NULL;
}

/* Hillshade of cell (x, y), GDAL's Horn gradient on the periodic lattice,
 * cell size 1, from rows y - 1, y, y + 1 (up, mid, dn) and the columns
 * x - 1, x, x + 1 (xl, x, xr), wrapped by the caller.
 * Window  a b c / d e f / g h i  with row y-1 on top:
 *   hx = ((c + 2f + i) - (a + 2d + g)) / 8,  hy = ((g + 2h + i) - (a + 2b + c)) / 8
 * (hy along +y, i.e. down the image).  With p = z hx, q = z hy:
 *   slope  = atan(sqrt(p^2 + q^2)),  aspect = atan2(-p, q)  (compass direction
 *   the face looks towards, clockwise from up), and
 *   shade  = cos(zen) cos(slope) + sin(zen) sin(slope) cos(az - aspect).
 * Evaluated without trig per cell through the identity
 *   shade = (cos(zen) + sin(zen) (q cos(az) - p sin(az))) / sqrt(1 + p^2 + q^2),
 * clamped at 0.  Non-finite neighbourhoods give 1 (unshaded). */
static double hillshade(const double *up, const double *mid, const double *dn, int xl, int x,
                        int xr, double z, double cz, double sz, double ca, double sa)
{
    double a = up[xl], b = up[x], c = up[xr], d = mid[xl], f = mid[xr], g = dn[xl], hh = dn[x],
           i = dn[xr];
    double p = z * ((c + 2 * f + i) - (a + 2 * d + g)) / 8;
    double q = z * ((g + 2 * hh + i) - (a + 2 * b + c)) / 8;
    double s = (cz + sz * (q * ca - p * sa)) / sqrt(1 + p * p + q * q);
    if (!isfinite(s))
        return 1.0;
    return s > 0 ? s : 0;
}

static void put(unsigned char *img, int iw, int ih, int x, int y, const unsigned char *ink)
{
    if (x >= 0 && x < iw && y >= 0 && y < ih)
        memcpy(img + ((size_t)y * iw + x) * 3, ink, 3);
}

/* Bresenham line from (x0, y0) to (x1, y1), clipped by put. */
static void line(unsigned char *img, int iw, int ih, int x0, int y0, int x1, int y1,
                 const unsigned char *ink)
{
    int dx = abs(x1 - x0), sx = x0 < x1 ? 1 : -1;
    int dy = -abs(y1 - y0), sy = y0 < y1 ? 1 : -1;
    int e = dx + dy;
    for (;;) {
        put(img, iw, ih, x0, y0, ink);
        if (x0 == x1 && y0 == y1)
            break;
        int e2 = 2 * e;
        if (e2 >= dy) {
            e += dy;
            x0 += sx;
        }
        if (e2 <= dx) {
            e += dx;
            y0 += sy;
        }
    }
}

/* Text scale of the annotations of an image iw pixels wide (the charts'
 * rule, on the width): 1 below 500 px, 2 up to 1199, ... */
static int text_scale(int iw)
{
    return plot_auto_scale(iw, iw);
}

/* Ticks of lo..hi (lo < hi) whose labels, at scale sc, keep apart along a
 * length of len pixels (horizontal: their widths; vertical: gap rows of
 * text); labels into lab[k] (32 bytes each).  Returns the count (>= 0). */
static int fit_ticks(double lo, double hi, int len, int sc, int vertical, double *t, char lab[][32])
{
    for (int max = 8; max >= 2; max--) {
        const int n = plot_ticks(lo, hi, 0, t, max);
        const double step = n >= 2 ? t[1] - t[0] : hi - lo;
        int ok = n >= 1;
        for (int k = 0; k < n; k++)
            plot_tick_label(t[k], step, lab[k], 32);
        for (int k = 0; ok && k + 1 < n; k++) {
            const double gap = (t[k + 1] - t[k]) / (hi - lo) * len;
            const double need = vertical ? 1.4 * PLOT_FONT_H * sc
                                         : (plot_font_width(lab[k], sc) + plot_font_width(lab[k + 1], sc)) / 2.0 +
                                               3 * 6 * sc;
            ok = gap >= need;
        }
        if (ok)
            return n;
    }
    return 0;
}

/* End of the longest prefix of s[i..] that fits maxw pixels at scale sc
 * and ends before a break: a space after a comma ("D = 0.4, scheme" breaks
 * only after the comma), or, with any_space, any space.  0 if none fits. */
static size_t fit_prefix(const char *s, size_t i, size_t L, int maxw, int sc, int any_space)
{
    char buf[512];
    size_t best = 0;
    for (size_t e = i + 1; e <= L; e++) {
        const int brk = e == L || (s[e] == ' ' && (any_space || s[e - 1] == ','));
        if (!brk)
            continue;
        const size_t k = e - i < sizeof buf - 1 ? e - i : sizeof buf - 1;
        memcpy(buf, s + i, k);
        buf[k] = '\0';
        if (plot_font_width(buf, sc) > maxw)
            break;
        best = e;
    }
    return best;
}

/* Splits s into at most maxl lines of at most maxw pixels at scale sc,
 * breaking after the commas of a "key = value, key = value" list (at any
 * space where one item is longer than a line; a word longer than a line is
 * cut when drawn); line k is s[start[k] .. start[k] + len[k]).  Returns the
 * number of lines. */
static int wrap_words(const char *s, int maxw, int sc, int maxl, int *start, int *len)
{
    int n = 0;
    size_t i = 0, L = s ? strlen(s) : 0;
    while (n < maxl && i < L) {
        while (i < L && s[i] == ' ')
            i++;
        if (i >= L)
            break;
        size_t e = fit_prefix(s, i, L, maxw, sc, 0);
        if (e == 0)
            e = fit_prefix(s, i, L, maxw, sc, 1);
        if (e == 0) { /* one word wider than the line: it alone, cut */
            e = i;
            while (e < L && s[e] != ' ')
                e++;
        }
        start[n] = (int)i;
        len[n] = (int)(e - i);
        n++;
        i = e;
    }
    return n;
}

/* Pixel rows of the annotation strip of an image iw wide with this caption:
 * padding, colour bar, its ticks and labels, caption line 0, and caption
 * line 1 wrapped to at most STRIP_CAPTION_LINES lines. */
static int strip_height(int iw, const render_opts *o)
{
    const int sc = text_scale(iw), pad = 6 * sc, lh = (PLOT_FONT_H + 3) * sc;
    int start[STRIP_CAPTION_LINES], len[STRIP_CAPTION_LINES];
    int lines = (o->caption[0] && o->caption[0][0]) +
                wrap_words(o->caption[1], iw - 2 * pad, sc, STRIP_CAPTION_LINES, start, len);
    return pad + 10 * sc + 4 * sc + 2 * sc + PLOT_FONT_H * sc + (lines ? pad / 2 + lines * lh : 0) +
           pad;
}

/* Draws the strip (white, rows y0 .. y0 + sh - 1 of the image): a viridis bar
 * from vmin (left) to vmax (right) with its height ticks and labels, then the
 * caption lines. */
static void draw_strip(unsigned char *img, int iw, int ih, int y0, double vmin, double vmax,
                       const render_opts *o)
{
    const int sc = text_scale(iw), pad = 6 * sc, lh = (PLOT_FONT_H + 3) * sc;
    const int sh = ih - y0;
    memset(img + (size_t)y0 * iw * 3, 255, (size_t)sh * iw * 3);
    /* the bar, inset so that the end labels fit the image */
    char lab[8][32];
    double t[8];
    const char *unit = "h";  /* the unit: "height units", in the profile panel and the docs */
    const int uw = plot_font_width(unit, sc) + 3 * sc;
    const int bx0 = pad + uw, bx1 = iw - 1 - pad, by0 = y0 + pad, by1 = by0 + 10 * sc - 1;
    if (bx1 - bx0 < 8)
        return;
    for (int x = bx0; x <= bx1; x++) {
        const int c = (int)((double)(x - bx0) / (bx1 - bx0) * 255 + 0.5);
        for (int y = by0; y <= by1; y++)
            memcpy(img + ((size_t)y * iw + x) * 3, viridis_rgb[c], 3);
    }
    plot_font_draw(img, iw, ih, pad, by0 + (10 * sc - PLOT_FONT_CAP * sc) / 2, unit, uw, sc, TEXT_INK,
                   NULL);
    const int ly = by1 + 1 + 4 * sc + 2 * sc;
    if (vmax > vmin) {
        const int n = fit_ticks(vmin, vmax, bx1 - bx0, sc, 0, t, lab);
        int prev = -1000000;
        for (int k = 0; k < n; k++) {
            const int x = bx0 + (int)((t[k] - vmin) / (vmax - vmin) * (bx1 - bx0) + 0.5);
            for (int y = by1 + 1; y <= by1 + 4 * sc; y++)
                for (int d = 0; d < sc; d++)
                    put(img, iw, ih, x + d, y, AXIS_INK);
            const int w = plot_font_width(lab[k], sc);
            int lx = x - w / 2;
            lx = lx + w > iw - 1 ? iw - 1 - w : lx;
            lx = lx < 0 ? 0 : lx;
            if (lx < prev + 2 * sc)
                continue;
            plot_font_draw(img, iw, ih, lx, ly, lab[k], iw, sc, TEXT_INK, NULL);
            prev = lx + w;
        }
    } else { /* a flat lattice: one colour, one height */
        char b[64];
        snprintf(b, sizeof b, "flat: h = %.6g", vmin);
        plot_font_draw(img, iw, ih, bx0, ly, b, bx1 - bx0 + 1, sc, TEXT_INK, NULL);
    }
    int y = ly + PLOT_FONT_H * sc + pad / 2;
    if (o->caption[0] && o->caption[0][0]) {
        plot_font_draw(img, iw, ih, pad, y, o->caption[0], iw - 2 * pad, sc, TEXT_INK, NULL);
        y += lh;
    }
    int start[STRIP_CAPTION_LINES], len[STRIP_CAPTION_LINES];
    const int nl = wrap_words(o->caption[1], iw - 2 * pad, sc, STRIP_CAPTION_LINES, start, len);
    for (int k = 0; k < nl; k++, y += lh) {
        char b[512];
        const int n = len[k] < (int)sizeof b - 1 ? len[k] : (int)sizeof b - 1;
        memcpy(b, o->caption[1] + start[k], (size_t)n);
        b[n] = '\0';
        plot_font_draw(img, iw, ih, pad, y, b, iw - 2 * pad, sc, TEXT_INK, NULL);
    }
}

/* Text scale of the profile's axis: the width's, lowered until four lines
 * of text fit the panel's height. */
static int axis_scale(int mapw, int ph)
{
    int sc = text_scale(mapw);
    while (sc > 1 && ph < 4 * PLOT_FONT_H * sc)
        sc--;
    return sc;
}

/* Width of the gutter that holds the profile's tick labels: room for 5
 * characters, a tick mark and padding, fixed by the scale alone so that
 * every frame of a run has one size (longer labels are cut). */
static int gutter_width(int sc)
{
    return (3 + 5 * (5 + 1) + 3 + 4) * sc;
}

/* The ticks of the profile panel (rows y0 .. y0 + ph - 1, map columns from
 * gx on): heights vmin .. vmax map to rows as the profile does. */
static int profile_ticks(int ph, double vmin, double vmax, int sc, double *t, char lab[][32],
                         int y0, int *rows)
{
    if (!(vmax > vmin))
        return 0;
    const int n = fit_ticks(vmin, vmax, ph - 1, sc, 1, t, lab);
    for (int k = 0; k < n; k++)
        rows[k] = y0 + (int)((ph - 1) * (vmax - t[k]) / (vmax - vmin) + 0.5);
    return n;
}

/* Light grid lines across the panel at the profile's ticks, drawn before
 * the profile so that the curve stays on top. */
static void draw_profile_grid(unsigned char *img, int iw, int ih, int gx, int y0, int ph,
                              double vmin, double vmax, int sc)
{
    double t[8];
    char lab[8][32];
    int rows[8];
    const int n = profile_ticks(ph, vmin, vmax, sc, t, lab, y0, rows);
    for (int k = 0; k < n; k++)
        for (int x = gx; x < iw; x++)
            put(img, iw, ih, x, rows[k], GRID_INK);
}

/* The height axis of the profile panel: an axis line at the gutter's right
 * edge, tick marks and right-aligned labels at round heights in the gutter,
 * and "row Y: h (height units)" at the panel's top right on a white halo. */
static void draw_profile_labels(unsigned char *img, int iw, int ih, int gx, int y0, int ph,
                                double vmin, double vmax, int prow, int sc)
{
    double t[8];
    char lab[8][32];
    int rows[8];
    const int n = profile_ticks(ph, vmin, vmax, sc, t, lab, y0, rows);
    for (int y = y0; y < y0 + ph; y++)
        for (int d = 1; d <= sc; d++)
            put(img, iw, ih, gx - d, y, AXIS_INK);
    const int room = gx - 3 * sc - 4 * sc - 2 * sc;
    for (int k = 0; k < n; k++) {
        for (int x = gx - sc - 4 * sc; x < gx; x++)
            for (int d = 0; d < sc; d++)
                put(img, iw, ih, x, rows[k] + d, AXIS_INK);
        int ty = rows[k] - PLOT_FONT_CAP * sc / 2;
        ty = ty < y0 ? y0 : ty;
        ty = ty + PLOT_FONT_CAP * sc > y0 + ph - 1 ? y0 + ph - 1 - PLOT_FONT_CAP * sc : ty;
        const int w = plot_font_width(lab[k], sc) < room ? plot_font_width(lab[k], sc) : room;
        plot_font_draw(img, iw, ih, gx - 7 * sc - w, ty, lab[k], room, sc, TEXT_INK, NULL);
    }
    char b[64];
    snprintf(b, sizeof b, "row %d: h (height units)", prow);
    const int w = plot_font_width(b, sc);
    if (w < iw - gx - 6 * sc)
        plot_font_draw(img, iw, ih, iw - 1 - 3 * sc - w, y0 + 2 * sc, b, w, sc, TEXT_INK,
                       WHITE_INK);
}

/* Block p of *cap bytes if it holds `bytes`, else a new block in its place
 * (p freed, its contents not kept: a frame draws every byte anew) and *cap
 * updated; NULL, with *cap 0, when out of memory. */
static void *room_for(void *p, size_t *cap, size_t bytes)
{
    if (*cap >= bytes)
        return p;
    free(p);
    p = malloc(bytes);
    *cap = p ? bytes : 0;
    return p;
}

/* The image of render_rgb as the rows b->rows[y] (iw pixels each) for y <
 * ih, its pixels in b->rgb and the table in b->rows (NULL and 0 at first,
 * replaced by larger ones where the image needs them: the memory stays the
 * caller's whatever the outcome, and every pixel is written, so a frame
 * drawn into the last one's buffer shows nothing of it).  compact (honoured
 * without a profile panel, whose marker draws across the map's rows): the z
 * pixel rows of a lattice row share one row of b->rgb, and the strip's rows
 * follow the map's ch, a zoomed frame's pixels drawn and read once, in a
 * fraction of the memory; else b->rgb is the whole image, contiguous, and
 * rows[y] = b->rgb + y * iw * 3. */
static int render_rows(const double *h, int W, int H, const render_opts *o, int compact,
                       render_buffers *b, int *img_w, int *img_h, char *err, size_t errlen)
{
    render_opts def;
    if (!o) {
        render_opts_default(&def);
        o = &def;
    }
    if (!h || W < 1 || H < 1) {
        fs_set_err(err, errlen, "render: invalid lattice %d x %d", W, H);
        return -1;
    }
    if (o->zoom < 1 || o->zoom > 64) {
        fs_set_err(err, errlen, "render: zoom %d out of range 1..64", o->zoom);
        return -1;
    }
    int cx = 0, cy = 0, cw = W, ch = H;
    if (o->crop_w != 0) {
        if (o->crop_x < 0 || o->crop_x >= W || o->crop_y < 0 || o->crop_y >= H || o->crop_w < 1 ||
            o->crop_w > W || o->crop_h < 1 || o->crop_h > H) {
            fs_set_err(err, errlen,
                       "render: crop %d,%d %dx%d not inside the %d x %d lattice (need 0 <= x < W, "
                       "0 <= y < H, 1 <= w <= W, 1 <= h <= H)",
                       o->crop_x, o->crop_y, o->crop_w, o->crop_h, W, H);
            return -1;
        }
        cx = o->crop_x;
        cy = o->crop_y;
        cw = o->crop_w;
        ch = o->crop_h;
    }
    int prow = o->profile_row, ph = 0;
    if (prow != -1) {
        if (prow < 0 || prow >= H) {
            fs_set_err(err, errlen, "render: profile_row %d out of range -1 or 0..%d", prow, H - 1);
            return -1;
        }
        if (o->profile_height < 8 || o->profile_height > 4096) {
            fs_set_err(err, errlen, "render: profile_height %d out of range 8..4096",
                       o->profile_height);
            return -1;
        }
        ph = o->profile_height;
    }
    if (o->shade) {
        if (!(o->sun_altitude_deg > 0 && o->sun_altitude_deg <= 90) ||
            !isfinite(o->sun_azimuth_deg) || !(o->z_factor > 0) || !isfinite(o->z_factor)) {
            fs_set_err(err, errlen,
                       "render: shading needs sun_altitude_deg in (0, 90], a finite "
                       "sun_azimuth_deg and a finite z_factor > 0");
            return -1;
        }
    }
    const int z = o->zoom;
    /* the profile's height axis: labels in a gutter left of map and panel */
    const int axis = ph > 0 && (long long)cw * z >= PROFILE_AXIS_MIN_W && ph >= PROFILE_AXIS_MIN_H;
    const int asc = axis ? axis_scale(cw * z, ph) : 0, gx = axis ? gutter_width(asc) : 0;
    const int sh = o->annotate ? strip_height(cw * z + gx, o) : 0;
    const long long iwl = (long long)cw * z + gx, ihl = (long long)ch * z + ph + sh;
    if (iwl > RENDER_MAX_SIDE || ihl > RENDER_MAX_SIDE) {
        fs_set_err(err, errlen, "render: image %lld x %lld too large", iwl, ihl);
        return -1;
    }
    const int iw = (int)iwl, ih = (int)ihl;
    compact = compact && ph == 0;

    double vmin = o->vmin, vmax = o->vmax;  /* autoscale: the whole lattice, even when cropped */
    colour_range(h, (size_t)W * (size_t)H, &vmin, &vmax);
    const double range = vmax - vmin;

    const size_t rowbytes = (size_t)iw * 3;
    const size_t mapbytes = (size_t)cw * z * 3;
    const int zr = compact ? 1 : z; /* rows of storage a lattice row takes */
    const size_t need = (size_t)iw * (size_t)(compact ? ch + sh : ih) * 3;
    b->rgb = room_for(b->rgb, &b->rgb_cap, need);
    b->rows = room_for(b->rows, &b->rows_cap, (size_t)ih * sizeof *b->rows);
    unsigned char *const img = b->rgb;
    /* the map's columns, wrapped once for the frame: pixel block k shows
     * column cols[k], beside cols[cw + k] (left) and cols[2 cw + k] (right) */
    int *cols = malloc((size_t)cw * 3 * sizeof *cols);
    /* one pixel row of the map, stored a pixel at a time 4 bytes wide (the
     * fourth byte is rewritten by the next pixel, or is the spare one) */
    unsigned char *pixrow = malloc(mapbytes + 1);
    if (!img || !b->rows || !cols || !pixrow) {
        free(cols);
        free(pixrow);
        fs_set_err(err, errlen, "render: out of memory for %d x %d image", iw, ih);
        return -1;
    }
    for (int k = 0; k < cw; k++) {
        const int x = wrap_near(cx + k, W);
        cols[k] = x;
        cols[cw + k] = wrap_near(x - 1, W);
        cols[2 * cw + k] = wrap_near(x + 1, W);
    }

    const double zen = (90.0 - o->sun_altitude_deg) * PI / 180, az = o->sun_azimuth_deg * PI / 180;
    const double czen = cos(zen), szen = sin(zen), caz = cos(az), saz = sin(az);
    for (int j = 0; j < ch; j++) {
        int y = wrap_near(cy + j, H);
        unsigned char *out = img + (size_t)j * zr * rowbytes + (size_t)gx * 3, *p = pixrow;
        for (int r = 0; r < z && gx > 0; r++)
            memset(out - (size_t)gx * 3 + (size_t)r * rowbytes, 255, (size_t)gx * 3);
        const double *up = h + (size_t)wrap_near(y - 1, H) * W, *mid = h + (size_t)y * W,
                     *dn = h + (size_t)wrap_near(y + 1, H) * W;
        for (int k = 0; k < cw; k++) {
            const int x = cols[k];
            const unsigned char *c = viridis_rgb[colour_index(mid[x], vmin, range)];
            uint32_t pr = c[0], pg = c[1], pb = c[2];
            if (o->shade) {
                double f = SHADE_AMBIENT +
                           (1 - SHADE_AMBIENT) * hillshade(up, mid, dn, cols[cw + k], x,
                                                           cols[2 * cw + k], o->z_factor, czen,
                                                           szen, caz, saz);
                pr = (uint32_t)(c[0] * f + 0.5);
                pg = (uint32_t)(c[1] * f + 0.5);
                pb = (uint32_t)(c[2] * f + 0.5);
            }
            /* the pixel as one word in memory order, so that each of its z
             * copies is a single store */
#if defined(__BYTE_ORDER__) && __BYTE_ORDER__ == __ORDER_BIG_ENDIAN__
            const uint32_t word = pr << 24 | pg << 16 | pb << 8;
#else
            const uint32_t word = pr | pg << 8 | pb << 16;
#endif
            for (int r = 0; r < z; r++, p += 3)
                memcpy(p, &word, 4);
        }
        for (int r = 0; r < zr; r++)
            memcpy(out + (size_t)r * rowbytes, pixrow, mapbytes);
        for (int r = 0; r < z; r++)
            b->rows[j * z + r] = img + (size_t)(j * zr + (compact ? 0 : r)) * rowbytes;
    }
    free(cols);
    free(pixrow);
    for (int y = ch * z; y < ih; y++) /* the panel and the strip: rows of their own */
        b->rows[y] = img + (size_t)(compact ? ch + (y - ch * z) : y) * rowbytes;

    if (ph > 0) {
        /* Marker: two pixel rows from the even row at or above the middle of
         * the row's block, so that both chroma rows of a yuv420p 2 x 2 block
         * are red and the line stays red in an H.264 video; it runs
         * through the gutter too, a mark beside the map. */
        int j = wrap(prow - cy, H);
        if (j < ch)
            for (int r = 0; r < 2; r++)
                for (int x = 0; x < iw; x++)
                    put(img, iw, ih, x, ((j * z + z / 2) & ~1) + r, MARKER_INK);
        /* Panel: white; v maps to py = (ph - 1) * (vmax - v) / (vmax - vmin)
         * rounded and clamped (vmax at the top row of the panel, vmin at the
         * bottom); point k sits at the centre of column k's pixel block,
         * joined by straight segments, flat out to both panel edges. */
        unsigned char *panel = img + (size_t)ch * z * rowbytes;
        memset(panel, 255, (size_t)ph * rowbytes);
        const int y0 = ch * z;
        if (axis)
            draw_profile_grid(img, iw, ih, gx, y0, ph, vmin, vmax, asc);
        int have = 0, lx = 0, ly = 0;
        for (int k = 0; k < cw; k++) {
            double v = h[(size_t)prow * W + wrap(cx + k, W)];
            if (isnan(v)) {
                have = 0;
                continue;
            }
            double t = range > 0 ? (vmax - v) / range : 1.0;
            t = t < 0 ? 0 : (t > 1 ? 1 : t);
            int px = gx + k * z + z / 2, py = y0 + (int)((ph - 1) * t + 0.5);
            if (have)
                line(img, iw, ih, lx, ly, px, py, PROFILE_INK);
            else
                line(img, iw, ih, k == 0 ? gx : px, py, px, py, PROFILE_INK);
            have = 1;
            lx = px;
            ly = py;
        }
        if (have)
            line(img, iw, ih, lx, ly, iw - 1, ly, PROFILE_INK);
        if (axis)
            draw_profile_labels(img, iw, ih, gx, y0, ph, vmin, vmax, prow, asc);
    }
    if (sh > 0 && compact) /* its rows alone: drawn within them, the same pixels */
        draw_strip(img + (size_t)ch * rowbytes, iw, sh, 0, vmin, vmax, o);
    else if (sh > 0)
        draw_strip(img, iw, ih, ch * z + ph, vmin, vmax, o);

    *img_w = iw;
    *img_h = ih;
    return 0;
}

int render_rgb(const double *h, int W, int H, const render_opts *o, unsigned char **rgb,
               int *img_w, int *img_h, char *err, size_t errlen)
{
    render_buffers b = {0};
    const int rc = render_rows(h, W, H, o, 0, &b, img_w, img_h, err, errlen);
    *rgb = rc == 0 ? b.rgb : NULL;
    if (rc != 0)
        free(b.rgb);
    free(b.rows);
    return rc;
}

void render_buffers_free(render_buffers *b)
{
    free(b->rgb);
    b->rgb = NULL;
    b->rgb_cap = 0;
    free(b->rows);
    b->rows = NULL;
    b->rows_cap = 0;
    png_buffer_free(&b->png);
}

/* Contract in render.h. */
void render_range(const double *h, int W, int H, const render_opts *o, double *vmin, double *vmax)
{
    *vmin = o ? o->vmin : 0.0;
    *vmax = o ? o->vmax : 0.0;
    colour_range(h, (size_t)W * (size_t)H, vmin, vmax);
}

/* Contract in render.h. */
int render_png(const char *path, const double *h, int W, int H, const render_opts *o,
               const char *scale, int ntext, const char *const *keys, const char *const *vals,
               int *img_w, int *img_h, char *err, size_t errlen)
{
    render_buffers b = {0};
    const int rc = render_png_reuse(path, h, W, H, o, scale, ntext, keys, vals, &b, img_w, img_h,
                                    err, errlen);
    render_buffers_free(&b);
    return rc;
}

/* Contract in render.h. */
int render_png_reuse(const char *path, const double *h, int W, int H, const render_opts *o,
                     const char *scale, int ntext, const char *const *keys,
                     const char *const *vals, render_buffers *b, int *img_w, int *img_h,
                     char *err, size_t errlen)
{
    enum { EXTRA = 4, MAXTEXT = 16 };
    if (ntext < 0 || ntext > MAXTEXT - EXTRA || (ntext > 0 && (!keys || !vals))) {
        fs_set_err(err, errlen, "render: invalid text chunk list");
        return -2;
    }
    if (!h || W < 1 || H < 1) {
        fs_set_err(err, errlen, "render: invalid lattice %d x %d", W, H);
        return -2;
    }
    render_opts ro;
    if (o)
        ro = *o;
    else
        render_opts_default(&ro);
    render_range(h, W, H, &ro, &ro.vmin, &ro.vmax);
    char lo[40], hi[40];
    snprintf(lo, sizeof lo, "%.17g", ro.vmin);
    snprintf(hi, sizeof hi, "%.17g", ro.vmax);
    const char *k[MAXTEXT], *v[MAXTEXT];
    for (int i = 0; i < ntext; i++) {
        k[i] = keys[i];
        v[i] = vals[i];
    }
    const char *ek[EXTRA] = {"vmin", "vmax", "scale", "colormap"};
    const char *ev[EXTRA] = {lo, hi, scale && scale[0] ? scale : "lattice",
                             ro.shade ? "viridis, hillshaded" : "viridis"};
    for (int i = 0; i < EXTRA; i++) {
        k[ntext + i] = ek[i];
        v[ntext + i] = ev[i];
    }
    int iw, ih;
    if (render_rows(h, W, H, &ro, 1, b, &iw, &ih, err, errlen) != 0)
        return -2;
    const int rc = png_write_rows_reuse(path, b->rows, iw, ih, ntext + EXTRA, k, v, &b->png, err,
                                        errlen);
    if (rc == 0 && img_w)
        *img_w = iw;
    if (rc == 0 && img_h)
        *img_h = ih;
    return rc;
}
