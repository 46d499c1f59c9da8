/* render.h - shaded, zoomed, cropped RGB frames of a height field, with an
 * optional transverse profile panel, and an RGB PNG writer.  Link with
 * -lpng -lz -lm.  docs/frames.md describes the picture. */
#ifndef RIPPLES_RENDER_H
#define RIPPLES_RENDER_H

#include "png_out.h" /* png_write_rgb_file writes what render_rgb draws */

#include <stddef.h>

/* How a frame is drawn (render_opts_default gives every default).
 *   vmin, vmax        heights of colour 0 / 255; vmin >= vmax: autoscale to
 *                     the finite min and max of the whole lattice.
 *   zoom              1..64, integer pixel replication.
 *   shade             1: multiply the colour by a hillshade factor.
 *   sun_azimuth_deg   compass direction the light comes FROM, clockwise
 *                     from "north" = up (-y): 270 = from the left (-x), the
 *                     upwind side (default).
 *   sun_altitude_deg  sun elevation above the horizon, (0, 90]; default 45.
 *   z_factor          heights are multiplied by this for shading only (> 0;
 *                     default 2.5: ripple flanks are gentle, slope <~ 0.6,
 *                     so 1 shades too faintly to read lee faces).
 *   crop_*            window of the lattice: crop_x in [0, W), crop_y in
 *                     [0, H), crop_w in [1, W], crop_h in [1, H]; the window
 *                     wraps periodically past the right / bottom edge.
 *                     crop_w == 0: the whole lattice (crop_x, crop_y, crop_h
 *                     ignored).
 *   profile_row       -1: none; else a lattice row in [0, H): a white panel
 *                     of profile_height (8..4096) pixels below the map shows
 *                     h(x, profile_row) over the crop's columns, and a thin
 *                     red line marks that row on the map if it is inside the
 *                     crop. */
typedef struct {
    double vmin, vmax;
    int zoom;
    int shade;
    double sun_azimuth_deg, sun_altitude_deg;
    double z_factor;
    int crop_x, crop_y, crop_w, crop_h;
    int profile_row;
    int profile_height;
} render_opts;

/* Autoscale, zoom 1, shade on, sun from azimuth 270 at altitude 45,
 * z_factor 2.5, whole lattice, no profile (profile_height 96 if enabled). */
void render_opts_default(render_opts *o);

/* Renders h (H rows of W heights, h[y * W + x], W, H >= 1) to a malloc'd
 * 8-bit RGB buffer *rgb of *img_w x *img_h pixels (row-major, top row
 * first; the caller frees it).  Pixel colour = viridis_rgb[i] with
 * i = (int)((v - vmin) / (vmax - vmin) * 255 + 0.5) clamped to [0, 255]
 * (as png_out.c), times f = 0.35 + 0.65 * shade when shading (each channel
 * rounded: (int)(c * f + 0.5)).  Returns 0, or -1 with a message in err and
 * *rgb NULL for invalid options.  o may be NULL (defaults). */
int render_rgb(const double *h, int W, int H, const render_opts *o, unsigned char **rgb,
               int *img_w, int *img_h, char *err, size_t errlen);

#endif
