/* plot.h - small 2-D charts written as PNG, with no dependency beyond libpng.
 *
 * For the sweep plots (`ripples sweep --plot`) and the speed-vs-accuracy chart
 * (`ripples bench --accuracy`): axes with "nice" ticks and numeric labels,
 * optional log axes, series drawn as lines and/or markers with optional x and
 * y error bars, per-point text labels, and a legend.  Text uses an embedded
 * bitmap font (ASCII 32..126).  Ranges are taken from the data (error bars
 * included) unless set.  A plot only holds copies of what it is given.
 */
#ifndef RIPPLES_PLOT_H
#define RIPPLES_PLOT_H

#include <stddef.h>

typedef struct plot plot;

enum { PLOT_LINES = 1, PLOT_POINTS = 2 }; /* series style: a bit mask */

/* A new chart of width x height pixels (each >= 200) with a title and axis
 * labels (any may be NULL or ""). Returns NULL when out of memory or on bad sizes. */
plot *plot_new(int width, int height, const char *title, const char *xlabel, const char *ylabel);

/* Log-scaled axes (base 10); points with a non-positive coordinate on a log
 * axis are skipped. */
void plot_log_x(plot *pl, int on);
void plot_log_y(plot *pl, int on);

/* Scale of text, line widths and markers: 1 (5 x 7 pixel capitals, 2 px
 * lines), 2, 3 or 4; 0 (the default) picks plot_auto_scale(width, height).
 * Other values are ignored. */
void plot_scale(plot *pl, int scale);

/* The automatic scale of a chart (or any figure) of width x height pixels,
 * by its shorter side m: 1 below 500 px, 2 below 1200, 3 below 1800, else 4,
 * so that text keeps about the same share of the figure. */
int plot_auto_scale(int width, int height);

/* Fixes an axis range (lo < hi); otherwise it is taken from the data, padded by 5 %.
 * A range that is not finite with lo < hi is ignored, and so is one with lo <= 0
 * on a log axis (the data decide then). */
void plot_range_x(plot *pl, double lo, double hi);
void plot_range_y(plot *pl, double lo, double hi);

/* Adds a series of n points (copied).  xerr / yerr (may be NULL) are symmetric
 * half-widths of error bars.  style is PLOT_LINES, PLOT_POINTS or both.  The
 * label (may be NULL) goes in the legend.  Non-finite points are skipped (and
 * break a line).  Colours follow a fixed colour-blind-safe palette in the order
 * series are added (Okabe-Ito: blue 0,114,178; vermillion 213,94,0; green
 * 0,158,115; purple 204,121,167; sky blue 86,180,233; orange 230,159,0;
 * black; yellow 240,228,66; then again), markers cycle circle, square,
 * diamond, triangle.  Returns 0, or -1 when out of memory or for bad
 * arguments (NULL pl, n < 0, NULL x or y with n > 0). */
int plot_series(plot *pl, const char *label, const double *x, const double *y,
                const double *xerr, const double *yerr, int n, int style);

/* Writes a short text next to the data point (x, y), e.g. a method's name.
 * Labels are placed so that none meets another, a marker or the legend
 * where the data area has room (plot_note_boxes), the far ones with a grey
 * leader line to their point. */
int plot_text(plot *pl, double x, double y, const char *text);

/* A horizontal reference line at y (e.g. "0 standard errors"), dashed grey. */
int plot_hline(plot *pl, double y);

/* Renders and writes the chart as an RGB PNG (atomically: a temporary file
 * renamed into place).  Returns 0, or -1 with a message in err. */
int plot_write_png(const plot *pl, const char *path, char *err, size_t errlen);

/* Renders into a new malloc'd RGB buffer of width*height*3 bytes (for tests). */
unsigned char *plot_render(const plot *pl);

/* Tick positions for an axis from lo to hi (finite, lo < hi, and lo > 0 when
 * log), written ascending into ticks[0 .. max-1]; returns how many (0 for bad
 * arguments or max < 1).
 *   linear: the multiples of the finest step 1, 2 or 5 x 10^k that gives at
 *           most max ticks inside [lo, hi];
 *   log:    powers of ten, every m-th decade (m = 1, 2, 5, 10, ...) so that
 *           at most max fit; when fewer than 3 powers of ten lie inside, the
 *           values 1, 2, 5 x 10^k if at least 3 of them fit, and failing
 *           that the linear ticks. */
int plot_ticks(double lo, double hi, int log, double *ticks, int max);

/* A compact tick label for v into buf (at most n - 1 characters).  With a
 * step > 0 (linear ticks): 1e-4 <= |v| < 1e6 in plain decimals, as many as
 * the step needs, trailing zeros dropped ("0.3", "1500"); otherwise %g with
 * just enough significant digits to tell apart values step apart.  With
 * step <= 0 (log ticks): plain for 1e-4 <= |v| < 1e5, else 3 significant
 * digits.  Exponents lose '+' and leading zeros ("1e6", "2.5e-5"); values
 * within 1e-9 step of zero read "0". */
void plot_tick_label(double v, double step, char *buf, size_t n);

/* Where plot_render puts the data area: columns *x0..*x1 and rows *y0..*y1
 * (inclusive; the frame is drawn on them).  Data x = xr[0] maps to column
 * x0 and xr[1] to x1, y = yr[0] to row y1 and yr[1] to y0, linearly (in
 * log10 on a log axis); a marker's centre pixel is the rounded mapping.
 * xr, yr (may be NULL) receive the ranges used, in data units.  Returns 0,
 * or -1 when pl is NULL. */
int plot_area(const plot *pl, int *x0, int *y0, int *x1, int *y1, double xr[2], double yr[2]);

/* The boxes plot_render gives the point labels, in the order plot_text
 * added them: boxes[4i .. 4i+3] = left, top, right, bottom column / row,
 * inclusive, the white halo included; a label that is not drawn (empty, or
 * its point not on the axes) gets right < left.  Fills at most max labels;
 * returns how many it filled, or -1 when pl is NULL or out of memory. */
int plot_note_boxes(const plot *pl, int *boxes, int max);

/* The chart font for other figures (the annotation strip of frames).  Rows
 * of a line at scale 1: PLOT_FONT_H (descenders included); capitals
 * PLOT_FONT_CAP of them. */
#define PLOT_FONT_H 9
#define PLOT_FONT_CAP 7

/* Width in pixels of s at scale sc (>= 1); 0 for NULL. */
int plot_font_width(const char *s, int sc);

/* Draws s at scale sc into the RGB image rgb (w x h, row-major, top row
 * first), top left of the text at (x, y), clipped to the image and cut with
 * ".." to maxw pixels; halo (may be NULL): a one-pixel (times sc) outline of
 * that colour under the text.  Returns the width drawn. */
int plot_font_draw(unsigned char *rgb, int w, int h, int x, int y, const char *s, int maxw, int sc,
                   const unsigned char ink[3], const unsigned char *halo);

/* Frees the plot and its copies; NULL is a no-op. */
void plot_free(plot *pl);

#endif
