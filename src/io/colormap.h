/* colormap.h - perceptually uniform colour maps for height-field frames. */
#ifndef RIPPLES_COLORMAP_H
#define RIPPLES_COLORMAP_H

/* viridis: index 0 is dark purple (low), 255 is yellow (high).  Read-only. */
extern const unsigned char viridis_rgb[256][3];

#include <stddef.h>

/* The colour scale of a frame: if *vmin < *vmax they are kept (a fixed
 * scale); otherwise they become the min and max of the finite values among
 * the n heights v (both 0 if there are none). */
void colour_range(const double *v, size_t n, double *vmin, double *vmax);

/* The colour map index of height v on the scale vmin .. vmin + range:
 * (v - vmin) / range * 255 + 0.5, clamped to [0, 255]; written with negated
 * comparisons so that NaN (and range <= 0) lands on 0 instead of reaching an
 * undefined (int) conversion.  Inline: a frame takes it for every cell. */
static inline int colour_index(double v, double vmin, double range)
{
    if (!(range > 0))
        return 0;
    double t = (v - vmin) / range * 255 + 0.5;
    if (!(t > 0))
        return 0;
    if (t >= 255)
        return 255;
    return (int)t;
}

#endif
