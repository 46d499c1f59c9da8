/* reference.c - the naive serial implementation of MODEL.md (contract in
 * reference.h).  Every rule is written as the contract states it, for
 * reading, not for speed: the engine's versions are src/engine/model.h and
 * src/engine/cascade.c. */
#include "reference.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "scheme.h" /* the stream keys STREAM_INIT and STREAM_SERIAL */

/* pi to double precision (M_PI is not ISO C); theta_r is converted as
 * model.c does, theta_r * (pi / 180), so that tan(theta_r) has its bits. */
static const double PI = 3.14159265358979323846;

/* Height of site (x, y), 0 <= x < W, 0 <= y < H. */
static double *at(const ref_sim *r, int x, int y)
{
    return &r->h[(size_t)y * (size_t)r->W + (size_t)x];
}

/* Puts (x, y) on the worklist unless it is there already. */
static void push(ref_sim *r, int x, int y)
{
    const size_t i = (size_t)y * (size_t)r->W + (size_t)x;
    if (r->inq[i])
        return;
    r->inq[i] = 1;
    const size_t cap = (size_t)r->W * (size_t)r->H, tail = (r->head + r->count) % cap;
    r->qx[tail] = x;
    r->qy[tail] = y;
    r->count++;
}

/* Takes the oldest entry (FIFO) or the newest (LIFO) off the worklist. */
static void pop(ref_sim *r, int *x, int *y)
{
    const size_t cap = (size_t)r->W * (size_t)r->H;
    size_t k;
    if (r->lifo) {
        k = (r->head + r->count - 1) % cap;
    } else {
        k = r->head;
        r->head = (r->head + 1) % cap;
    }
    r->count--;
    *x = r->qx[k];
    *y = r->qy[k];
    r->inq[(size_t)*y * (size_t)r->W + (size_t)*x] = 0;
}

/* MODEL.md step 4 on one bond, (x, y) to (xj, yj): if it is steeper than
 * tan(theta_r) + tau, moves (|dh| - tan(theta_r)) / 2 from the higher site
 * to the lower and queues both, (x, y) first.  Returns 1 if it toppled. */
static int bond(ref_sim *r, int x, int y, int xj, int yj)
{
    double *hi = at(r, x, y), *hj = at(r, xj, yj);
    const double d = fabs(*hi - *hj);
    if (!(d > r->tan_r + r->tau))
        return 0;
    const double m = (d - r->tan_r) / 2;
    if (*hi > *hj) {
        *hi -= m;
        *hj += m;
    } else {
        *hi += m;
        *hj -= m;
    }
    push(r, x, y);
    push(r, xj, yj);
    return 1;
}

/* Serves the worklist until it is empty: each site taken off it checks its
 * bonds in the order +x, -x, +y, -y.  Adds the topples to *topples.
 * Returns 0, or -1 (the worklist emptied) when they exceed max_topples. */
static int cascade(ref_sim *r, uint64_t *topples)
{
    const int W = r->W, H = r->H;
    uint64_t n = 0;
    while (r->count > 0) {
        int x, y;
        pop(r, &x, &y);
        n += (uint64_t)bond(r, x, y, (x + 1) % W, y);
        n += (uint64_t)bond(r, x, y, (x - 1 + W) % W, y);
        n += (uint64_t)bond(r, x, y, x, (y + 1) % H);
        n += (uint64_t)bond(r, x, y, x, (y - 1 + H) % H);
        if (n > r->max_topples) {
            while (r->count > 0)
                pop(r, &x, &y);
            *topples += n;
            return -1;
        }
    }
    *topples += n;
    return 0;
}

/* The 8 creep neighbours in docs/model.md's order: +x, -x, +y, -y, (+x,+y),
 * (-x,+y), (+x,-y), (-x,-y), with the divisor of D (6 edge, 12 diagonal). */
static const int creep_nb[8][3] = {{1, 0, 6},  {-1, 0, 6}, {0, 1, 6},   {0, -1, 6},
                                   {1, 1, 12}, {-1, 1, 12}, {1, -1, 12}, {-1, -1, 12}};

/* MODEL.md steps 1-3 at site (x, y), then (SCA) the 11 sites they changed
 * queued: the site, the two landing cells, the 8 neighbours. */
static void update(ref_sim *r, int x, int y)
{
    const int W = r->W, H = r->H;
    /* 1. slope */
    const double s = (*at(r, (x + 1) % W, y) - *at(r, (x - 1 + W) % W, y)) / 2;
    /* 2. saltation, in the reading r->flux (docs/model.md's table) */
    const double T = tanh(s);
    double q, l;
    switch (r->flux) {
    case FLUX_B:
        q = r->q0 * r->delta * (1 + r->eps - T);
        l = r->delta * (1 + T);
        break;
    case FLUX_C:
        q = r->q0;
        l = r->delta * ((1 + T) * (1 + r->eps - T));
        break;
    case FLUX_E:
        q = r->q0 * ((1 + T) * (1 + r->eps - T));
        l = r->delta;
        break;
    default: /* FLUX_A, MODEL.md's */
        q = r->q0 * (1 + r->eps - T);
        l = r->delta * (1 + T);
        break;
    }
    double xl = x + l;
    if (!(xl >= 0)) /* NaN heights: land on cell 0, as docs/model.md fixes it */
        xl = 0;
    const double k = floor(xl), f = xl - k;
    const int k0 = (int)((long long)k % W), k1 = (k0 + 1) % W;
    *at(r, x, y) -= q;
    *at(r, k0, y) += q * (1 - f);
    *at(r, k1, y) += q * f;
    /* 3. creep: all 8 fluxes from the same hc; the gains summed, then added */
    const double hc = *at(r, x, y);
    double gain = 0;
    for (int j = 0; j < 8; j++) {
        double *hj = at(r, (x + creep_nb[j][0] + W) % W, (y + creep_nb[j][1] + H) % H);
        const double F = r->D / creep_nb[j][2] * (*hj - hc);
        *hj -= F;
        gain += F;
    }
    *at(r, x, y) = hc + gain;
    if (r->sca) {
        push(r, x, y);
        push(r, k0, y);
        push(r, k1, y);
        for (int j = 0; j < 8; j++)
            push(r, (x + creep_nb[j][0] + W) % W, (y + creep_nb[j][1] + H) % H);
    }
}

int ref_init(ref_sim *r, const ripples_params *p, const double *init, char *err, size_t n)
{
    memset(r, 0, sizeof *r);
    r->W = p->W;
    r->H = p->H;
    r->sca = p->model == MODEL_SCA;
    r->flux = p->flux;
    r->lifo = p->cascade_order == CASCADE_LIFO;
    r->q0 = p->q0;
    r->delta = p->delta;
    r->eps = p->eps;
    r->D = p->D;
    r->tan_r = tan(p->theta_r * (PI / 180));
    r->tau = p->tau;
    r->max_topples = p->max_topples;
    const size_t sites = (size_t)p->W * (size_t)p->H;
    r->h = malloc(sites * sizeof *r->h);
    r->qx = malloc(sites * sizeof *r->qx);
    r->qy = malloc(sites * sizeof *r->qy);
    r->inq = calloc(sites, 1);
    if (!r->h || !r->qx || !r->qy || !r->inq) {
        snprintf(err, n, "out of memory for the naive reference (%d x %d)", p->W, p->H);
        ref_free(r);
        return -1;
    }
    if (init) {
        memcpy(r->h, init, sites * sizeof *r->h);
    } else {
        rng_t g;
        rng_derive(&g, p->seed, STREAM_INIT, 0);
        for (int y = 0; y < p->H; y++)
            for (int x = 0; x < p->W; x++)
                *at(r, x, y) = p->h0 + p->noise * rng_uniform(&g);
    }
    if (r->sca) {
        for (int y = 0; y < p->H; y++)
            for (int x = 0; x < p->W; x++)
                push(r, x, y);
        if (cascade(r, &r->relax_topples) != 0) {
            snprintf(err, n, "the naive reference's initial relaxation exceeded max_topples = %llu",
                     (unsigned long long)p->max_topples);
            ref_free(r);
            return -1;
        }
    }
    rng_derive(&r->rng, p->seed, STREAM_SERIAL, 0);
    return 0;
}

int ref_advance(ref_sim *r, uint64_t n)
{
    for (uint64_t it = 0; it < n; it++) {
        /* a site uniform over the lattice: x from the high 32 bits of one
         * draw, y from the low 32, each scaled by multiply-shift (docs/model.md,
         * "Random sites") */
        const uint64_t bits = rng_next(&r->rng);
        const int x = (int)(((bits >> 32) * (uint64_t)r->W) >> 32);
        const int y = (int)(((bits & 0xffffffffu) * (uint64_t)r->H) >> 32);
        update(r, x, y);
        r->t++;
        if (r->sca && cascade(r, &r->topples) != 0)
            return -1;
    }
    return 0;
}

void ref_free(ref_sim *r)
{
    free(r->h);
    free(r->qx);
    free(r->qy);
    free(r->inq);
    memset(r, 0, sizeof *r);
}
