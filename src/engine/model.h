/* model.h - the rules of one iteration of the NO and SCA models.
 *
 * This is the "app" half of the engine (SPPARKS' split): what one site update
 * does to the lattice, exactly as ../shared/MODEL.md defines it.  Which site is
 * updated, in which order and on which thread is the schemes' business
 * (scheme.h); the avalanche cascade that SCA runs after each update is in
 * cascade.h.  The rule is static inline so that every scheme compiles it into
 * its own hot loop.
 */
#ifndef RIPPLES_MODEL_H
#define RIPPLES_MODEL_H

#include <math.h>
#include <stdatomic.h>
#include <stdint.h>
#include <string.h>

#include "lattice.h"
#include "params.h"

/* The update rule is forced inline into each scheme's loop: gcc -O2 judged
 * it too big and called it, so the constant `fast` and touched == NULL were
 * tested at run time in every iteration and nothing was scheduled across the
 * call (docs/performance.md has the gain). */
#ifdef __GNUC__
#define RIPPLES_HOT_INLINE static inline __attribute__((always_inline))
#else
#define RIPPLES_HOT_INLINE static inline
#endif

/* Coefficients derived once from the parameters. */
typedef struct {
    double delta, eps, D;
    int flux;               /* flux_kind: the reading of Eq. (5) in force */
    double lift;            /* the lift's scale: q0, or q0 delta for reading B */
    double q_max;           /* the largest lift of any slope (a bound for blow-up tests) */
    double c_edge, c_diag;  /* D/6 and D/12: creep weight times D */
    double tan_r;           /* tan(theta_r) */
    double thresh;          /* tan(theta_r) + tau: a bond steeper than this topples */
    int sca;                /* 1: run the avalanche cascade after each update */
    uint64_t max_topples;   /* bound on one cascade (blow-up guard) */
    double max_seconds;     /* wall-time bound on one cascade (blow-up guard); 0: none */
    /* NULL, or a flag (set by a signal handler) that the loops poll at a
     * bounded cost (cascade.h, scheme.h): once it is set they stop at once
     * and the state may be saved, but not advanced further.  Not a model
     * coefficient: the driver's, set after model_coeffs_init (sim_init_stop). */
    const atomic_int *stop;
    int fast_tanh;          /* 1: tanh_fast instead of libm tanh (tanh = fast) */
    int lifo;               /* 1: the cascade serves its newest entry first (order = lifo) */
} model_coeffs;

/* Fills *c from the model parameters of *p. */
void model_coeffs_init(model_coeffs *c, const ripples_params *p);

/* The name of reading `flux` ("A", "B", ...). */
const char *model_flux_name(int flux);

/* Sites an update changed, as flat indices (y * stride + x): the schemes
 * hand them to the cascade.  They are the 3 x 3 block around the updated
 * site (x, y) and the landing sites k0, k0 + 1 (mod W) of row y, in the
 * order of i[]; x, y and k0 say where the block and the landing pair lie
 * (cascade_quiet's interior test reads them). */
typedef struct {
    int n;
    uint32_t i[11];
    int x, y, k0;
} touched_sites;

/* Bound on |tanh_fast(x) - tanh(x)| over all real x, as tests/test_accuracy.c
 * asserts it (measured: 1.01e-8 near |x| = 8.4; 0 at x = 0; odd; |result| <= 1). */
#define TANH_FAST_MAX_ERR 1.1e-8

/* tanh(x) without libm: the [7/6] Pade form of Lambert's continued fraction at
 * x/2 (accurate to ~1e-9 for |x/2| <= 5), then the double-angle formula
 * tanh x = 2t / (1 + t^2), folded into one division.  The argument is clamped
 * to +-10, where tanh differs from +-1 by 4e-9, so every real x is covered.
 * The clamps are written as the comparisons that minsd and maxsd compute
 * (x < b ? x : b, then x > -b ? x : -b), which gcc turns into those or into
 * well-predicted branches; fmin/fmax, whose NaN rule differs, were calls
 * into libm at -O2 (four calls an update; docs/performance.md has the
 * figures).  A NaN argument fails the first comparison and is clamped to
 * -10, as fmax(NaN, -10) did, so tanh_fast(NaN) = tanh_fast(-10), within
 * 4e-9 of -1, bit for bit the value before the rewrite, and the saltation
 * index stays in range: a NaN slope comes from NaN heights, which propagate
 * through the update and stop the run on their own.  Cheaper than glibc's
 * scalar tanh (no call, no table) and vectorisable. */
static inline double clamp_pm(double x, double b)
{
    x = x > -b ? x : -b;
    return x < b ? x : b;
}

static inline double tanh_fast(double x)
{
    const double c = 0.5 * clamp_pm(x, 10.0);
    const double c2 = c * c;
    const double P = c * (135135.0 + c2 * (17325.0 + c2 * (378.0 + c2)));
    const double Q = 135135.0 + c2 * (62370.0 + c2 * (3150.0 + 28.0 * c2));
    /* 2t/(1+t^2) <= 1 exactly, but rounds to 1 + 2^-52 where P/Q is within
     * ulps of 1: the outer clamp keeps |result| <= 1 (q >= 0 at eps = 0) */
    return clamp_pm(2.0 * P * Q / (Q * Q + P * P), 1.0);
}

/* tanh as the coefficients choose it; `fast` is a compile-time constant at
 * every call (the schemes instantiate their loops for both), so the exact
 * path is libm's tanh with no branch, bit for bit the reference. */
static inline double model_tanh(double s, const int fast)
{
    return fast ? tanh_fast(s) : tanh(s);
}

/* Step 2 of MODEL.md, in the reading c->flux, for a site at column x of a
 * row of W cells with T = tanh(slope):
 * sets *q (sand lifted) and *f (the share landing on the second cell) and
 * returns k0, the first landing cell (in [0, W)); the second is k0 + 1 mod W.
 * Shared by the single-site rule and the synchronous scheme's row loop. */
static inline int model_saltation_t(const model_coeffs *c, int W, int x, double T, double *q,
                                    double *f)
{
    /* Each reading is written as docs/model.md gives it, so reading A is
     * MODEL.md's expressions bit for bit.  The switch is on a constant of the
     * run, so its branch is always predicted, and each case keeps the
     * critical path of its own formula, which a generic form shared by all
     * readings lengthened (docs/performance.md). */
    double l;
    switch (c->flux) {
    case FLUX_C: /* a fixed lift; Eq. (5) is the jump */
        *q = c->lift;
        l = c->delta * ((1.0 + T) * (1.0 + c->eps - T));
        break;
    case FLUX_E: /* Eq. (5) is the lift; a fixed jump */
        *q = c->lift * ((1.0 + T) * (1.0 + c->eps - T));
        l = c->delta;
        break;
    default: /* A (MODEL.md) and B (lift scaled by delta: c->lift = q0 delta) */
        *q = c->lift * (1.0 + c->eps - T);
        l = c->delta * (1.0 + T);
        break;
    }
    /* x >= 0 and l >= 0 (every reading's factors are >= 0 for T in
     * [-1, 1]), so xland >= 0 unless it is NaN (NaN
     * heights in the reference path, where tanh(NaN) is NaN): the select
     * sends NaN to 0 so that the conversion below is defined */
    const double xland_ = (double)x + l;
    const double xland = xland_ >= 0.0 ? xland_ : 0.0;
    /* so truncation is floor: one cvttsd2si
     * where floor() is a six-instruction sequence on the update's critical
     * path at -O2 (no SSE4.1 roundsd); same k and f bit for bit */
    int64_t k = (int64_t)xland;
    *f = xland - (double)k;
    if (k >= W) {           /* one subtraction unless the jump exceeds W */
        k -= W;
        if (k >= W)
            k %= W;
    }
    return (int)k;
}

/* model_saltation_t with T = tanh(s) as the coefficients choose it. */
static inline int model_saltation(const model_coeffs *c, int W, int x, double s, double *q,
                                  double *f, const int fast)
{
    return model_saltation_t(c, W, x, model_tanh(s, fast), q, f);
}

/* The bits of a double, for "is this the same slope" (a sign of zero or a
 * NaN compares differently with ==). */
static inline uint64_t model_bits(double v)
{
    uint64_t u;
    memcpy(&u, &v, sizeof u);
    return u;
}

/* Step 1 of MODEL.md: the slope at site (x, y), differenced in double (as
 * model_update_pre_k does), for the loops that take tanh ahead of the update. */
static inline double model_slope(const lattice *L, int x, int y)
{
    const height_t *row = L->h + (ptrdiff_t)y * L->stride;
    return 0.5 * ((double)row[L->xp[x]] - row[L->xm[x]]);
}

/* Applies the stores of step 2 of MODEL.md (lift q from site (x, y), share
 * 1 - f to cell k0 of its row, f to k0 + 1 mod W, as model_saltation_t gave
 * them) and step 3 (creep) at site (x, y).  If `touched` is non-NULL it
 * receives the sites the update changed (the site, its two landing cells,
 * its 8 neighbours), in that order, for the avalanche cascade.  Mass is
 * conserved up to round-off (of the stores: 11 roundings of height_t per
 * update in a float build).  The second half of model_update_pre_k, shared
 * with the SIMD lanes (lanes.h), which compute the first half in vectors. */
RIPPLES_HOT_INLINE void model_apply_k(const lattice *L, const model_coeffs *c, int x, int y,
                                      double q, double f, int k0, touched_sites *touched)
{
    const ptrdiff_t st = L->stride;
    height_t *r = L->h + (ptrdiff_t)y * st;
    height_t *ru = L->h + (ptrdiff_t)L->yp[y] * st;
    height_t *rd = L->h + (ptrdiff_t)L->ym[y] * st;
    const int xl = L->xm[x], xr = L->xp[x];

    /* Every `r[i] -= v` below computes in double (v is double) and rounds
     * once, on the store. */
    const int k1 = k0 + 1 < L->W ? k0 + 1 : 0; /* a compare, not a dependent table load */
    r[x] -= q;
    r[k0] += q * (1.0 - f);
    r[k1] += q * f;

    /* 3. creep: all 8 fluxes from the same hc; neighbours pay what the site gains */
    const double hc = r[x];
    const double ce = c->c_edge, cd = c->c_diag;
    double F, gain = 0.0;
    F = ce * (r[xr] - hc);  r[xr] -= F;  gain += F;
    F = ce * (r[xl] - hc);  r[xl] -= F;  gain += F;
    F = ce * (ru[x] - hc);  ru[x] -= F;  gain += F;
    F = ce * (rd[x] - hc);  rd[x] -= F;  gain += F;
    F = cd * (ru[xr] - hc); ru[xr] -= F; gain += F;
    F = cd * (ru[xl] - hc); ru[xl] -= F; gain += F;
    F = cd * (rd[xr] - hc); rd[xr] -= F; gain += F;
    F = cd * (rd[xl] - hc); rd[xl] -= F; gain += F;
    r[x] = hc + gain;

    if (touched) {
        const uint32_t o = (uint32_t)(r - L->h), ou = (uint32_t)(ru - L->h), od = (uint32_t)(rd - L->h);
        const uint32_t ti[11] = {o + x, o + k0, o + k1, o + xr, o + xl, ou + x, od + x,
                                 ou + xr, ou + xl, od + xr, od + xl};
        for (int i = 0; i < 11; i++)
            touched->i[i] = ti[i];
        touched->n = 11;
        touched->x = x;
        touched->y = y;
        touched->k0 = k0;
    }
}

/* Applies steps 1-3 of MODEL.md (slope, saltation with split landing, creep) at
 * site (x, y), with tanh_fast when `fast` (a constant) is 1.  `s_pre` and
 * `t_pre` are a slope and its tanh computed ahead (the batched NO loop,
 * scheme.h): when the slope at (x, y) now has the same bits as s_pre, t_pre
 * is used, and otherwise tanh is taken here; tanh is a pure function, so the
 * result is bit for bit that of computing it here.  `pre` (a constant) says
 * whether s_pre and t_pre are given at all (model_update_k: no).
 * `touched` as model_apply_k fills it. */
RIPPLES_HOT_INLINE void model_update_pre_k(const lattice *L, const model_coeffs *c, int x, int y,
                                           const int pre, uint64_t s_pre, double t_pre,
                                           touched_sites *touched, const int fast)
{
    const height_t *r = L->h + (ptrdiff_t)y * L->stride;

    /* 1-2. slope and saltation.  The difference is taken in double: with
     * float heights a float subtraction would round before the halving (a
     * no-op cast in the double build). */
    double q, f;
    const double slope = 0.5 * ((double)r[L->xp[x]] - r[L->xm[x]]);
    const double T = pre && model_bits(slope) == s_pre ? t_pre : model_tanh(slope, fast);
    const int k0 = model_saltation_t(c, L->W, x, T, &q, &f);
    model_apply_k(L, c, x, y, q, f, k0, touched);
}

/* model_update_pre_k with nothing computed ahead: the plain update rule. */
RIPPLES_HOT_INLINE void model_update_k(const lattice *L, const model_coeffs *c, int x, int y,
                                       touched_sites *touched, const int fast)
{
    model_update_pre_k(L, c, x, y, 0, 0, 0.0, touched, fast);
}

/* model_update_k with libm's tanh: the reference rule, for tests and callers
 * outside the hot loops. */
static inline void model_update(const lattice *L, const model_coeffs *c, int x, int y,
                                touched_sites *touched)
{
    model_update_k(L, c, x, y, touched, 0);
}

#endif
