/* render.h - shaded, zoomed, cropped RGB frames of a height field, with an
 * optional transverse profile panel and annotation strip, and a PNG writer
 * that records the colour range.  Link with -lpng -lz -lm.  docs/frames.md
 * describes the picture. */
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
 *                     crop: 2 pixel rows starting at an even row (the even
 *                     row at or above the middle of the row's pixel block),
 *                     so that it keeps its colour through yuv420p chroma
 *                     subsampling.  A panel at least 64 px wide and 24 tall
 *                     has a height axis: grid lines, ticks and labels at
 *                     round heights on its left, "h of row Y" top right.
 *   annotate          1: an annotation strip below the map (and panel), in
 *                     the chart font (plot.h) at plot_auto_scale of the
 *                     width: a viridis colour bar from vmin to vmax with its
 *                     height ticks and labels, then caption[0] on one line
 *                     (cut with ".." when too long) and caption[1] wrapped
 *                     at spaces to at most 3 lines (either may be NULL).
 *                     The strip's height depends only on the image width
 *                     and the captions' line count, so frames of one run
 *                     with captions of one shape have one size.  0: the
 *                     bare map. */
typedef struct {
    double vmin, vmax;
    int zoom;
    int shade;
    double sun_azimuth_deg, sun_altitude_deg;
    double z_factor;
    int crop_x, crop_y, crop_w, crop_h;
    int profile_row;
    int profile_height;
    int annotate;
    const char *caption[2];
} render_opts;

/* Autoscale, zoom 1, shade on, sun from azimuth 270 at altitude 45,
 * z_factor 2.5, whole lattice, no profile (profile_height 96 if enabled),
 * no annotation strip. */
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

/* The colour range render_rgb uses for h with options o (may be NULL):
 * o's vmin, vmax when vmin < vmax, else the finite min and max of the whole
 * lattice (both 0 when there is none). */
void render_range(const double *h, int W, int H, const render_opts *o, double *vmin, double *vmax);

/* Renders h (render_rgb, with the range of render_range fixed) and writes it
 * to path (png_write_rgb_file: atomic) with the ntext (0..12) text chunks
 * keys / vals and four more that make the heights recoverable:
 *   vmin, vmax  the colour range, "%.17g" (exact doubles): colour index i
 *               of viridis stands for heights within (vmax - vmin) / 510 of
 *               vmin + i / 255 * (vmax - vmin);
 *   scale       how the range was chosen, the caller's word (NULL or "":
 *               "lattice", the lattice's own range);
 *   colormap    "viridis" or "viridis, hillshaded" (shading darkens each
 *               colour by up to 0.35..1, so read heights from an unshaded
 *               frame).
 * *img_w, *img_h (may be NULL) get the image size.  Returns 0; -2 with a
 * message in err for invalid options or lattice (render_rgb's checks; nothing
 * written); -1 with a message when the file cannot be written (nothing left
 * behind). */
int render_png(const char *path, const double *h, int W, int H, const render_opts *o,
               const char *scale, int ntext, const char *const *keys, const char *const *vals,
               int *img_w, int *img_h, char *err, size_t errlen);

/* The image and PNG stream memory that render_png_reuse keeps from one
 * frame to the next, so that a sequence of frames draws into pages the
 * first one faulted in rather than new ones each time (new memory costs
 * its page faults, about as much as drawing a frame).  One per thread at
 * a time; start zeroed ({0}), free with render_buffers_free. */
typedef struct {
    unsigned char *rgb;    /* the pixels */
    size_t rgb_cap;        /* bytes */
    const unsigned char **rows; /* the image's rows in rgb (a zoomed map's copies share one) */
    size_t rows_cap;       /* bytes */
    png_buffer png;
} render_buffers;

void render_buffers_free(render_buffers *b);

/* render_png with its memory in *b (grown as needed, kept): the same file. */
int render_png_reuse(const char *path, const double *h, int W, int H, const render_opts *o,
                     const char *scale, int ntext, const char *const *keys,
                     const char *const *vals, render_buffers *b, int *img_w, int *img_h,
                     char *err, size_t errlen);

#endif
