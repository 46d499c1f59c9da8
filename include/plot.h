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

/* Fixes an axis range (lo < hi); otherwise it is taken from the data, padded by 5 %. */
void plot_range_x(plot *pl, double lo, double hi);
void plot_range_y(plot *pl, double lo, double hi);

/* Adds a series of n points (copied).  xerr / yerr (may be NULL) are symmetric
 * half-widths of error bars.  style is PLOT_LINES, PLOT_POINTS or both.  The
 * label (may be NULL) goes in the legend.  Non-finite points are skipped (and
 * break a line).  Colours follow a fixed colour-blind-safe palette in the order
 * series are added.  Returns 0, or -1 when out of memory. */
int plot_series(plot *pl, const char *label, const double *x, const double *y,
                const double *xerr, const double *yerr, int n, int style);

/* Writes a short text next to the data point (x, y), e.g. a method's name. */
int plot_text(plot *pl, double x, double y, const char *text);

/* A horizontal reference line at y (e.g. "0 standard errors"), dashed grey. */
int plot_hline(plot *pl, double y);

/* Renders and writes the chart as an RGB PNG (atomically: a temporary file
 * renamed into place).  Returns 0, or -1 with a message in err. */
int plot_write_png(const plot *pl, const char *path, char *err, size_t errlen);

/* Renders into a new malloc'd RGB buffer of width*height*3 bytes (for tests). */
unsigned char *plot_render(const plot *pl);

void plot_free(plot *pl);

#endif
