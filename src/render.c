/* render.c - shaded, zoomed, cropped RGB frames with a profile panel, and an
 * images are written by png_write_rgb_file (png_out.h).  Contract in render.h;
 * picture in docs/frames.md. */
#include "render.h"

#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "colormap.h"
#include "fsutil.h"

#define RENDER_MAX_SIDE 1000000 /* libpng's default reader limit */
#define PI 3.14159265358979323846

/* Blend: colour * (SHADE_AMBIENT + (1 - SHADE_AMBIENT) * shade). */
#define SHADE_AMBIENT 0.35

static const unsigned char PROFILE_INK[3] = {24, 24, 24};
static const unsigned char MARKER_INK[3] = {230, 30, 30};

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
}

static int wrap(int i, int n)
{
    i %= n;
    return i < 0 ? i + n : i;
}

/* Hillshade of cell (x, y), GDAL's Horn gradient on the periodic lattice,
 * cell size 1.  Window  a b c / d e f / g h i  with row y-1 on top:
 *   hx = ((c + 2f + i) - (a + 2d + g)) / 8,  hy = ((g + 2h + i) - (a + 2b + c)) / 8
 * (hy along +y, i.e. down the image).  With p = z hx, q = z hy:
 *   slope  = atan(sqrt(p^2 + q^2)),  aspect = atan2(-p, q)  (compass direction
 *   the face looks towards, clockwise from up), and
 *   shade  = cos(zen) cos(slope) + sin(zen) sin(slope) cos(az - aspect).
 * Evaluated without trig per cell through the identity
 *   shade = (cos(zen) + sin(zen) (q cos(az) - p sin(az))) / sqrt(1 + p^2 + q^2),
 * clamped at 0.  Non-finite neighbourhoods give 1 (unshaded). */
static double hillshade(const double *h, int W, int H, int x, int y, double z, double cz,
                        double sz, double ca, double sa)
{
    const double *up = h + (size_t)wrap(y - 1, H) * W, *mid = h + (size_t)y * W,
                 *dn = h + (size_t)wrap(y + 1, H) * W;
    int xl = wrap(x - 1, W), xr = wrap(x + 1, W);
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

int render_rgb(const double *h, int W, int H, const render_opts *o, unsigned char **rgb,
               int *img_w, int *img_h, char *err, size_t errlen)
{
    render_opts def;
    if (!o) {
        render_opts_default(&def);
        o = &def;
    }
    *rgb = NULL;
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
    const long long iwl = (long long)cw * z, ihl = (long long)ch * z + ph;
    if (iwl > RENDER_MAX_SIDE || ihl > RENDER_MAX_SIDE) {
        fs_set_err(err, errlen, "render: image %lld x %lld too large", iwl, ihl);
        return -1;
    }
    const int iw = (int)iwl, ih = (int)ihl;

    double vmin = o->vmin, vmax = o->vmax;  /* autoscale: the whole lattice, even when cropped */
    colour_range(h, (size_t)W * (size_t)H, &vmin, &vmax);
    const double range = vmax - vmin;

    unsigned char *img = malloc((size_t)iw * (size_t)ih * 3);
    if (!img) {
        fs_set_err(err, errlen, "render: out of memory for %d x %d image", iw, ih);
        return -1;
    }

    const double zen = (90.0 - o->sun_altitude_deg) * PI / 180, az = o->sun_azimuth_deg * PI / 180;
    const double czen = cos(zen), szen = sin(zen), caz = cos(az), saz = sin(az);
    const size_t rowbytes = (size_t)iw * 3;
    for (int j = 0; j < ch; j++) {
        int y = wrap(cy + j, H);
        unsigned char *out = img + (size_t)j * z * rowbytes, *p = out;
        for (int k = 0; k < cw; k++) {
            int x = wrap(cx + k, W);
            const unsigned char *c = viridis_rgb[colour_index(h[(size_t)y * W + x], vmin, range)];
            unsigned char px[3] = {c[0], c[1], c[2]};
            if (o->shade) {
                double f = SHADE_AMBIENT +
                           (1 - SHADE_AMBIENT) * hillshade(h, W, H, x, y, o->z_factor, czen, szen,
                                                           caz, saz);
                for (int m = 0; m < 3; m++)
                    px[m] = (unsigned char)(c[m] * f + 0.5);
            }
            for (int r = 0; r < z; r++, p += 3)
                memcpy(p, px, 3);
        }
        for (int r = 1; r < z; r++)
            memcpy(out + (size_t)r * rowbytes, out, rowbytes);
    }

    if (ph > 0) {
        /* Marker: one pixel row through the middle of the row's block. */
        int j = wrap(prow - cy, H);
        if (j < ch)
            for (int x = 0; x < iw; x++)
                put(img, iw, ih, x, j * z + z / 2, MARKER_INK);
        /* Panel: white; v maps to py = (ph - 1) * (vmax - v) / (vmax - vmin)
         * rounded and clamped (vmax at the top row of the panel, vmin at the
         * bottom); point k sits at the centre of column k's pixel block,
         * joined by straight segments, flat out to both panel edges. */
        unsigned char *panel = img + (size_t)ch * z * rowbytes;
        memset(panel, 255, (size_t)ph * rowbytes);
        const int y0 = ch * z;
        int have = 0, lx = 0, ly = 0;
        for (int k = 0; k < cw; k++) {
            double v = h[(size_t)prow * W + wrap(cx + k, W)];
            if (isnan(v)) {
                have = 0;
                continue;
            }
            double t = range > 0 ? (vmax - v) / range : 1.0;
            t = t < 0 ? 0 : (t > 1 ? 1 : t);
            int px = k * z + z / 2, py = y0 + (int)((ph - 1) * t + 0.5);
            if (have)
                line(img, iw, ih, lx, ly, px, py, PROFILE_INK);
            else
                line(img, iw, ih, k == 0 ? 0 : px, py, px, py, PROFILE_INK);
            have = 1;
            lx = px;
            ly = py;
        }
        if (have)
            line(img, iw, ih, lx, ly, iw - 1, ly, PROFILE_INK);
    }

    *rgb = img;
    *img_w = iw;
    *img_h = ih;
    return 0;
}
