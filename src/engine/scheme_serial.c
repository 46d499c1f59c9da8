/* scheme_serial.c - the reference scheme: random sequential update.
 *
 * Each iteration draws one site uniformly over the whole lattice from a single
 * stream (x from the high 32 bits of one draw, y from the low 32), applies the
 * model rule and, for SCA, runs the cascade to completion.  It is as fast as
 * the shared rule code allows; it is the yardstick every other scheme is
 * checked against and is never slowed to flatter a ratio.
 */
#include "scheme.h"

#include <stdio.h>

/* The loop of serial_advance for one tanh (`fast`, a constant at both calls:
 * each instantiation's hot loop is branch-free on it). */
RIPPLES_HOT_INLINE int serial_loop(sim *s, uint64_t t_stop, const int fast)
{
    const lattice *L = &s->L;
    const model_coeffs *c = &s->c;
    const uint32_t H = (uint32_t)L->H;
    rng_t r = s->rng;
    uint64_t t = s->t;
    int rc = 0;

    if (!c->sca) {
        const uint64_t done =
            no_updates_k(L, c, &r, t_stop - t, 0, (int)H, fast, NO_BATCH, 1, NULL);
        rc = t + done < t_stop ? SIM_STOPPED : 0;
        t += done;
    } else {
        const uint64_t n = t_stop - t;
        uint64_t done;
        const int outcome = sca_updates_k(L, c, &r, n, 0, (int)H, &s->wl, &s->aval, &s->topples,
                                          &done, fast, 1, NULL);
        t += done;
        rc = sim_outcome(s, outcome, t - 1);
    }
    s->rng = r;
    s->t = t;
    return rc;
}

int serial_advance(sim *s, uint64_t t_stop)
{
    return s->c.fast_tanh ? serial_loop(s, t_stop, 1) : serial_loop(s, t_stop, 0);
}
