/* frames.h - the frame writer of a run: the regular frame sequence and the
 * merge bursts, all drawn with the same options and colour scale.
 *
 * Colour scale (docs/frames.md):
 *   fixed  (vmin < vmax)        every frame drawn at once with [vmin, vmax];
 *   frame  (frame_scale=frame)  every frame drawn at once with its own range;
 *   run    (frame_scale=run)    the heights of each frame are kept (float32,
 *                               minus the frame's mean, in a scratch file of
 *                               the run folder; kept if drawing fails) and all
 *                               frames are drawn by framer_finish with one
 *                               range: the lowest and highest finite height of
 *                               all frames, so growth and merging stay visible.
 * Frames never touch the simulation: they see a copy of the heights.
 */
#ifndef RIPPLES_FRAMES_H
#define RIPPLES_FRAMES_H

#include <stddef.h>
#include <stdint.h>
#include <stdio.h>

#include "params.h"
#include "render.h"

struct pending_frame;

typedef struct {
    const ripples_params *p;
    char dir[RIPPLES_PATH_MAX + 8]; /* the (staging) run folder paths are relative to */
    render_opts ro;                 /* zoom, shade, fixed scale */
    int deferred;                   /* 1: run-wide scale, frames drawn at the end */
    int W, H;
    char store_path[RIPPLES_PATH_MAX + 32];
    FILE *store;                    /* float32 heights of the deferred frames */
    struct pending_frame *pend;
    size_t npend, cap;
    double lo, hi;                  /* range of the deferred frames so far */
    float *row;                     /* W*H conversion buffer */
    double *back;                   /* W*H heights read back at the end */
    render_buffers rb;              /* the driver's image memory, kept between frames */
    char params[512];               /* the "parameters" text chunk */
    char caption[512];              /* the model line of the annotation strip */
    const char *scale;              /* "fixed", "run" or "frame": the scale text chunk */
    int written;                    /* frames written to disk */
} framer;

/* Prepares a framer for frames of p->W x p->H lattices under folder dir.
 * Returns 0, or -1 with a message in err (no memory, scratch file). */
int framer_init(framer *f, const ripples_params *p, const char *dir, char *err, size_t errlen);

/* Adds a frame of heights h (W*H, row-major) at iteration t, to be written as
 * dir/relpath (its folder must exist).  profile_row: -1, or a row whose
 * profile is drawn under the map (render.h).  Written at once, or stored for
 * framer_finish with a run-wide scale.  Returns 0, or -1 with a message. */
int framer_add(framer *f, const char *relpath, const double *h, uint64_t t, int profile_row,
               char *err, size_t errlen);

/* Draws and writes the stored frames (run-wide scale; nothing to do otherwise)
 * and removes the scratch file.  Called once, also after an interruption or a
 * blow-up, so that no frame taken is lost.  Returns 0, or -1 with a message. */
int framer_finish(framer *f, char *err, size_t errlen);

/* The model line of a frame's annotation strip: model, size, flux, q0,
 * delta, eps, D (SCA: theta_r, tau), scheme and seed, into buf. */
void frames_caption(const ripples_params *p, char *buf, size_t n);

/* Frees the framer and removes the scratch file if still there. */
void framer_free(framer *f);

#endif
