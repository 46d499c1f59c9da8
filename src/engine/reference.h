/* reference.h - a naive serial implementation of ../shared/MODEL.md, the
 * yardstick of the optimised engine (as HPCG pairs its reference and
 * optimised kernels).
 *
 * It is written straight from the contract and docs/model.md, with none of
 * the engine's devices: a dense W x H array of doubles, wraps by `%`,
 * `floor`, libm's `tanh`, a branch for every case, and an avalanche worklist
 * of (x, y) pairs served FIFO (or LIFO with `order = lifo`).  It runs the
 * serial random-site scheme only, and draws from the same stream in the same
 * way as src/engine/scheme_serial.c (one 64-bit draw per iteration from the stream
 * keyed (seed, STREAM_SERIAL), x from its high 32 bits, y from its low 32),
 * so that with `tanh = exact` it ends on the serial scheme's lattice bit for
 * bit (tests/test_reference.c).  Where the contract leaves the rounding open
 * it follows docs/model.md's choices (D/6 as the edge weight times D, the
 * creep gains summed before they are added to the site, each flux reading
 * grouped as its formula in the table), since those decide the bits.
 *
 * `ripples bench` runs it as the "naive" case: the rates' `x naive` column
 * is measured against it.  It is never used to produce results.
 */
#ifndef RIPPLES_REFERENCE_H
#define RIPPLES_REFERENCE_H

#include <stddef.h>
#include <stdint.h>

#include "params.h"
#include "rng.h"

typedef struct {
    int W, H;
    int sca;               /* 1: run the avalanche cascade (MODEL.md step 4) */
    int flux;              /* flux_kind: the reading of Eq. (5) */
    int lifo;              /* 1: the worklist is served newest-first */
    double q0, delta, eps, D, tan_r, tau;
    uint64_t max_topples;  /* bound on one cascade (a blow-up beyond it) */
    double *h;             /* [W * H] heights, h[y * W + x] */
    int *qx, *qy;          /* [W * H] the worklist: (x, y) of each entry */
    unsigned char *inq;    /* [W * H] 1 while the site is on the worklist */
    size_t head, count;    /* entries qx/qy[(head + k) % (W * H)], k < count */
    rng_t rng;             /* the serial scheme's stream */
    uint64_t t;            /* iterations done */
    uint64_t topples;      /* topples of the iterations (the initial relaxation excluded) */
    uint64_t relax_topples;/* topples of the initial relaxation */
} ref_sim;

/* Builds the initial state as sim_init does for the serial scheme: `init`
 * (W*H heights, row-major) if non-NULL, else h0 + noise * u(x, y) from the
 * seed's init stream; SCA then relaxes it (every site queued in raster
 * order).  Only the model keys of *p are read (W, H, model, flux, q0, delta,
 * eps, D, theta_r, tau, max_topples, cascade_order, seed, h0, noise); the
 * reference has one scheme and libm's tanh whatever p->scheme and
 * p->tanh_mode say.  Returns 0, or -1 with the reason in err (out of memory,
 * or the relaxation exceeded max_topples). */
int ref_init(ref_sim *r, const ripples_params *p, const double *init, char *err, size_t n);

/* Runs n iterations (MODEL.md steps 1-3, and 4 for SCA).  Returns 0, or -1
 * when a cascade exceeded max_topples (r->t then counts the iteration whose
 * cascade failed). */
int ref_advance(ref_sim *r, uint64_t n);

/* Frees the arrays of *r and zeroes it. */
void ref_free(ref_sim *r);

#endif
