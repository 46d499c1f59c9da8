/* lanes.h - SIMD lanes across the bands of one colour (the coloured scheme).
 *
 * The coloured scheme's bands of one colour are independent within a phase:
 * each draws from its own stream keyed (seed, phase, band) and reads and
 * writes only its own window (docs/parallel.md).  So a thread may advance
 * several of its bands at once, one band per SIMD lane: lane l's k-th update
 * is its band's k-th update, computed in the same floating-point operations
 * in the same order as the scalar rule (model.h), on the band's own stream;
 * the lanes' updates touch disjoint rows, so how they interleave changes
 * nothing.  An SCA update's cascade is run per lane, scalar, on the lane's
 * own worklist and deferred list, before that lane's next update, exactly as
 * the scalar band loop runs it.  The lattice after a phase is therefore bit
 * for bit that of the scalar band loop, for any lane width and thread count
 * (tests/test_model.c, parallel_lanes_*).
 *
 * Widths: 4 lanes (AVX2) and 8 lanes (AVX-512F), compiled with function
 * target attributes into the ordinary build and chosen at run time from
 * what the CPU supports (key `simd`), so that one binary runs everywhere and
 * uses the widest unit it finds; a build for another architecture, or the
 * float build (heights stored as float), has the scalar path only.
 */
#ifndef RIPPLES_LANES_H
#define RIPPLES_LANES_H

#include <stddef.h>
#include <stdint.h>

#include "cascade.h"
#include "lattice.h"
#include "model.h"
#include "params.h"
#include "rng.h"

/* The most lanes of any width. */
#define LANES_MAX 8

/* One band advanced in a lane.
 *   in:  rng (the band's stream, consumed), y0 and nr (its rows
 *        [y0, y0 + nr) mod H), budget (updates to run); for SCA w (a
 *        worklist with an empty ring and the band's deferred list attached)
 *        and aval (the band's cascade statistics, added to);
 *   out: for SCA topples (added to), done (updates done) and failed
 *        (cascade_run's outcome when a cascade failed: a bound passed or
 *        the stop flag found set; the band stopped after that update, done
 *        counting it, as sca_updates_k stops). */
typedef struct {
    rng_t rng;
    int y0, nr;
    uint64_t budget;
    worklist *w;
    aval_stats *aval;
    uint64_t topples, done;
    int failed;
} lane_band;

/* The lane count that key `simd` of *p asks for on this CPU and build: 1
 * (the scalar band loop), 4 or 8.  auto gives the widest available for NO
 * with tanh = fast, and 8 for SCA with tanh = fast where there is AVX-512
 * (else 1: its cascades stay scalar, and the 4-lane kernel did not pay
 * for it), but 1 when that many band windows of `window_bytes` each (what
 * a band's updates touch) exceed the per-core L2 cache, and 1 with libm's
 * tanh (called lane by lane): where the lanes did not pay
 * (docs/performance.md).  off gives 1;
 * avx2 or avx512 give 4 or 8, or -1 with the reason in err when this CPU
 * or build lacks it.  No width changes a result. */
int lanes_resolve(const ripples_params *p, size_t window_bytes, char *err, size_t errlen);

/* Advances the n bands lb[0..n) (2 <= n <= width) of one colour by their
 * budgets in lanes of `width` (4 or 8, as lanes_resolve gave it; width 8
 * runs a group of 4 or fewer in 4 lanes), bit for
 * bit as the scalar band loop (no_updates_k / sca_updates_k) would advance
 * each.  Their windows must be disjoint; for SCA their window marks must be
 * set (cascade.h). */
void lanes_run(int width, const lattice *L, const model_coeffs *c, lane_band *lb, int n);

#endif
