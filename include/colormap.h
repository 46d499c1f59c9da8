/* colormap.h - perceptually uniform colour maps for height-field frames. */
#ifndef RIPPLES_COLORMAP_H
#define RIPPLES_COLORMAP_H

/* viridis: index 0 is dark purple (low), 255 is yellow (high).  Read-only. */
extern const unsigned char viridis_rgb[256][3];

#endif
