/* lanes_kernel.h - the lane kernel of lanes.h, written once over the
 * operations of a width.
 *
 * Included only by src/engine/lanes_avx2.c and src/engine/lanes_avx512.c, each of which
 * first defines
 *   LANES_W      the lanes (4, 8);
 *   LANES_OP     the qualifiers of an operation (static, always inline, the
 *                width's target attribute); LANES_FN those of a function
 *                that is not inlined; LANES_ENTRY the entry point's name;
 *   vd, vi, vm   LANES_W doubles, LANES_W 64-bit integers, a lane mask;
 *   vd_set vd_add vd_sub vd_mul vd_div vd_load vd_store
 *   vd_max(a, b) = a > b ? a : b and vd_min(a, b) = a < b ? a : b lane by
 *                lane (the maxpd / minpd rule, which is clamp_pm's);
 *   vd_gather(base, idx, m) base[idx] in the lanes of m, 0 elsewhere;
 *   vi_set vi_add vi_sub vi_xor vi_load vi_store VI_SHL VI_SHR VI_ROTL
 *   vi_mulu32(a, b) the low 32 bits of a times those of b, as 64 bits;
 *   vi_eq vi_gt (signed) vi_sel; vm_bits (bit l: lane l);
 *   LANES_SCATTER, if the unit has a scatter, for the loop that stores in
 *                vectors (otherwise the loop that stores lane by lane),
 *                and the operations that loop needs besides:
 *   vd_ge (ordered: false on NaN) vd_sel(m, a, b) = m ? a : b; vm_and;
 *   vd_scatter(base, idx, v, m) base[idx] = v in the lanes of m, in lane
 *                order (the lanes' indices never coincide here);
 *   vd_of_small(i) (double)i for 0 <= i < 2^52; vi_trunc(v) (int64_t)v for
 *                0 <= v < 2^31.
 * Every double operation is one IEEE operation of the scalar rule in the
 * same order (the build contracts no product and sum: -std=c11 sets
 * -ffp-contract=off in gcc, and the files say so for clang), so each lane
 * computes the bits model_update_k computes.
 */

#include <math.h>
#include <string.h>

/* Four xoshiro256** states, one per lane. */
typedef struct {
    vi s0, s1, s2, s3;
} lanes_rng;

/* rng_next in every lane (64-bit wrapping arithmetic, as the scalar one). */
LANES_OP vi lanes_rng_next(lanes_rng *r)
{
    const vi s1 = r->s1;
    const vi r5 = vi_add(s1, VI_SHL(s1, 2));
    const vi rot = VI_ROTL(r5, 7);
    const vi result = vi_add(rot, VI_SHL(rot, 3));
    const vi t = VI_SHL(s1, 17);
    r->s2 = vi_xor(r->s2, r->s0);
    r->s3 = vi_xor(r->s3, r->s1);
    r->s1 = vi_xor(r->s1, r->s2);
    r->s0 = vi_xor(r->s0, r->s3);
    r->s2 = vi_xor(r->s2, t);
    r->s3 = VI_ROTL(r->s3, 45);
    return result;
}

/* clamp_pm of model.h in every lane. */
LANES_OP vd lanes_clamp(vd x, double b)
{
    return vd_min(vd_max(x, vd_set(-b)), vd_set(b));
}

/* tanh_fast of model.h in every lane, operation for operation. */
LANES_OP vd lanes_tanh_fast(vd x)
{
    const vd c = vd_mul(vd_set(0.5), lanes_clamp(x, 10.0));
    const vd c2 = vd_mul(c, c);
    const vd P = vd_mul(c, vd_add(vd_set(135135.0),
                                  vd_mul(c2, vd_add(vd_set(17325.0),
                                                    vd_mul(c2, vd_add(vd_set(378.0), c2))))));
    const vd Q = vd_add(vd_set(135135.0),
                        vd_mul(c2, vd_add(vd_set(62370.0),
                                          vd_mul(c2, vd_add(vd_set(3150.0),
                                                            vd_mul(vd_set(28.0), c2))))));
    return lanes_clamp(vd_div(vd_mul(vd_mul(vd_set(2.0), P), Q),
                              vd_add(vd_mul(Q, Q), vd_mul(P, P))), 1.0);
}

/* The lanes' state while they run: streams, rows, budgets (inactive lanes
 * have budget 0 and draw from a zero state, whatever it gives). */
typedef struct {
    lanes_rng rng;
    vi y0, nr, budget;
    int64_t bud[LANES_W];  /* budget, lane by lane */
} lanes_state;

LANES_OP void lanes_open(lanes_state *st, const lane_band *lb, int n)
{
    int64_t y0s[LANES_W], nrs[LANES_W], r[4][LANES_W];
    for (int l = 0; l < LANES_W; l++) {
        const int on = l < n;
        y0s[l] = on ? lb[l].y0 : 0;
        nrs[l] = on ? lb[l].nr : 1;
        st->bud[l] = on ? (int64_t)lb[l].budget : 0;
        for (int k = 0; k < 4; k++)
            r[k][l] = on ? (int64_t)lb[l].rng.s[k] : 0;
    }
    st->rng.s0 = vi_load(r[0]);
    st->rng.s1 = vi_load(r[1]);
    st->rng.s2 = vi_load(r[2]);
    st->rng.s3 = vi_load(r[3]);
    st->y0 = vi_load(y0s);
    st->nr = vi_load(nrs);
    st->budget = vi_load(st->bud);
}

/* A site in every lane, as scheme_draw_site draws it (x from the high 32
 * bits, y from the low 32), with x's periodic neighbours and y's row
 * offset. */
typedef struct {
    vi x, y, xl, xr, o;
} lanes_site;

LANES_OP lanes_site lanes_draw(lanes_state *st, const lattice *L)
{
    const vi zero = vi_set(0), one = vi_set(1), Wm1 = vi_set(L->W - 1);
    const vi Hm1 = vi_set(L->H - 1);
    lanes_site s;
    const vi r = lanes_rng_next(&st->rng);
    s.x = VI_SHR(vi_mulu32(VI_SHR(r, 32), vi_set(L->W)), 32);
    const vi y = vi_add(st->y0, VI_SHR(vi_mulu32(r, st->nr), 32));
    s.y = vi_sel(vi_gt(y, Hm1), vi_sub(y, vi_set(L->H)), y);
    s.xl = vi_sel(vi_eq(s.x, zero), Wm1, vi_sub(s.x, one));
    s.xr = vi_sel(vi_eq(s.x, Wm1), zero, vi_add(s.x, one));
    s.o = vi_mulu32(s.y, vi_set((int64_t)L->stride));
    return s;
}

/* tanh of the slopes in the lanes of `bits`, as model_tanh takes it. */
LANES_OP vd lanes_tanh(vd slope, unsigned bits, const int fast)
{
    if (fast)
        return lanes_tanh_fast(slope);
    double sl[LANES_W], tl[LANES_W];
    vd_store(sl, slope);
    for (int l = 0; l < LANES_W; l++)
        tl[l] = bits >> l & 1u ? tanh(sl[l]) : 0.0;
    return vd_load(tl);
}

/* Lane l's SCA cascade after its update at step `step` touched *ts, as
 * sca_updates_k runs it (skipped when cascade_quiet says it would topple
 * nothing); a cascade that fails (a blow-up, or the stop flag found set)
 * stops the band after this update. */
LANES_OP void lanes_cascade(const lattice *L, const model_coeffs *c, lane_band *b,
                            lanes_state *st, int l, int64_t step, const touched_sites *ts)
{
    if (cascade_quiet(L, c, ts)) {
        aval_record(b->aval, 0, 0.0);
        return;
    }
    worklist *w = b->w;
    worklist_push_all(w, L->flags, ts->i, ts->n);
    uint64_t tp = b->topples;
    const int failed = cascade_run(w, L, c, &tp);
    aval_record(b->aval, tp - b->topples, w->moved);
    b->topples = tp;
    if (failed) {
        b->failed = failed;
        st->bud[l] = step + 1;
        st->budget = vi_load(st->bud);
    }
}

#ifdef LANES_SCATTER
/* The lane loop with vector stores, for units that scatter (AVX-512), for
 * one model (`sca`) and tanh (`fast`), constants at each call.  A step is
 * one update in every lane whose band has budget left:
 *   1. draw the site, gather its 3 x 3 block and its two landing cells,
 *      all before any store, and apply the rule in registers: the landing
 *      cells lie in row y and may be x - 1, x or x + 1, so each read of a
 *      landing cell takes the register of the column it aliases, as the
 *      scalar rule's sequence of loads and stores would see it;
 *   2. scatter the landing cells first and the block after, so that where
 *      a landing cell is also a block cell the block's final value stays;
 *   3. (SCA) queue each lane's 11 touched sites in the scalar order and run
 *      that lane's cascade to completion.
 * Lanes of different bands touch disjoint rows, so a gather never reads
 * and a scatter never writes a cell of another lane's band this step. */
LANES_OP void lanes_loop(const lattice *L, const model_coeffs *c, lane_band *lb, int n,
                         const int sca, const int fast)
{
    height_t *const h = L->h;
    const int64_t W = L->W;
    lanes_state st;
    lanes_open(&st, lb, n);
    const vi zero = vi_set(0), one = vi_set(1), Wv = vi_set(W), Wm1 = vi_set(W - 1);
    const vd dzero = vd_set(0.0), done_ = vd_set(1.0), half = vd_set(0.5);
    const vd lift = vd_set(c->lift), delta = vd_set(c->delta), onee = vd_set(1.0 + c->eps);
    const vd ce = vd_set(c->c_edge), cd = vd_set(c->c_diag), two_w = vd_set(2.0 * (double)W);
    const vi stv = vi_set((int64_t)L->stride);
    const vi Hm1 = vi_set(L->H - 1);
    const int flux = c->flux;

    for (int64_t step = 0;; step++) {
        const vm act = vi_gt(st.budget, vi_set(step));
        const unsigned bits = vm_bits(act);
        if (!bits)
            break;
        const lanes_site s = lanes_draw(&st, L);
        const vi x = s.x, xl = s.xl, xr = s.xr, o = s.o;
        const vi yu = vi_sel(vi_eq(s.y, Hm1), zero, vi_add(s.y, one));
        const vi yd = vi_sel(vi_eq(s.y, zero), Hm1, vi_sub(s.y, one));
        const vi ou = vi_mulu32(yu, stv), od = vi_mulu32(yd, stv);
        const vi ix = vi_add(o, x), ixl = vi_add(o, xl), ixr = vi_add(o, xr);

        /* slope, tanh, saltation (model_saltation_t) */
        vd vxr = vd_gather(h, ixr, act), vxl = vd_gather(h, ixl, act);
        const vd T = lanes_tanh(vd_mul(half, vd_sub(vxr, vxl)), bits, fast);
        vd q, len;
        switch (flux) {
        case FLUX_C:
            q = lift;
            len = vd_mul(delta, vd_mul(vd_add(done_, T), vd_sub(onee, T)));
            break;
        case FLUX_E:
            q = vd_mul(lift, vd_mul(vd_add(done_, T), vd_sub(onee, T)));
            len = delta;
            break;
        default:
            q = vd_mul(lift, vd_sub(onee, T));
            len = vd_mul(delta, vd_add(done_, T));
            break;
        }
        const vd xland_ = vd_add(vd_of_small(x), len);
        const vd xland = vd_sel(vd_ge(xland_, dzero), xland_, dzero);
        /* one wrap at most here; a lane whose jump wraps more takes the
         * scalar rule's own k and f (xland is clamped before the
         * conversion so that every lane's is defined) */
        const vi kt = vi_trunc(vd_min(xland, two_w));
        vd f = vd_sub(xland, vd_of_small(kt));
        vi k0 = vi_sel(vi_gt(kt, Wm1), vi_sub(kt, Wv), kt);
        const unsigned big = vm_bits(vm_and(vd_ge(xland, two_w), act));
        if (big) {
            int64_t xs[LANES_W], ks[LANES_W];
            double ts[LANES_W], fs[LANES_W];
            vi_store(xs, x);
            vi_store(ks, k0);
            vd_store(ts, T);
            vd_store(fs, f);
            for (int l = 0; l < LANES_W; l++) {
                if (big >> l & 1u) {
                    double qq;
                    ks[l] = model_saltation_t(c, (int)W, (int)xs[l], ts[l], &qq, &fs[l]);
                }
            }
            k0 = vi_load(ks);
            f = vd_load(fs);
        }
        const vi k1 = vi_sel(vi_eq(k0, Wm1), zero, vi_add(k0, one));
        const vi ik0 = vi_add(o, k0), ik1 = vi_add(o, k1);
        const vi iux = vi_add(ou, x), iuxl = vi_add(ou, xl), iuxr = vi_add(ou, xr);
        const vi idx = vi_add(od, x), idxl = vi_add(od, xl), idxr = vi_add(od, xr);
        vd vx = vd_gather(h, ix, act);
        const vd g0 = vd_gather(h, ik0, act), g1 = vd_gather(h, ik1, act);
        vd vux = vd_gather(h, iux, act), vuxl = vd_gather(h, iuxl, act);
        vd vuxr = vd_gather(h, iuxr, act), vdx = vd_gather(h, idx, act);
        vd vdxl = vd_gather(h, idxl, act), vdxr = vd_gather(h, idxr, act);

        /* r[x] -= q; r[k0] += q (1 - f); r[k1] += q f, each read seeing the
         * writes before it */
        vx = vd_sub(vx, q);
        const vm e0x = vi_eq(k0, x), e0l = vi_eq(k0, xl), e0r = vi_eq(k0, xr);
        const vd n0 = vd_add(vd_sel(e0x, vx, vd_sel(e0l, vxl, vd_sel(e0r, vxr, g0))),
                             vd_mul(q, vd_sub(done_, f)));
        vx = vd_sel(e0x, n0, vx);
        vxl = vd_sel(e0l, n0, vxl);
        vxr = vd_sel(e0r, n0, vxr);
        const vm e1x = vi_eq(k1, x), e1l = vi_eq(k1, xl), e1r = vi_eq(k1, xr);
        const vd n1 = vd_add(vd_sel(e1x, vx, vd_sel(e1l, vxl, vd_sel(e1r, vxr, g1))),
                             vd_mul(q, f));
        vx = vd_sel(e1x, n1, vx);
        vxl = vd_sel(e1l, n1, vxl);
        vxr = vd_sel(e1r, n1, vxr);

        /* creep: all 8 fluxes from the same hc, in the scalar order */
        const vd hc = vx;
        vd F, gain = dzero;
        F = vd_mul(ce, vd_sub(vxr, hc));  vxr = vd_sub(vxr, F);   gain = vd_add(gain, F);
        F = vd_mul(ce, vd_sub(vxl, hc));  vxl = vd_sub(vxl, F);   gain = vd_add(gain, F);
        F = vd_mul(ce, vd_sub(vux, hc));  vux = vd_sub(vux, F);   gain = vd_add(gain, F);
        F = vd_mul(ce, vd_sub(vdx, hc));  vdx = vd_sub(vdx, F);   gain = vd_add(gain, F);
        F = vd_mul(cd, vd_sub(vuxr, hc)); vuxr = vd_sub(vuxr, F); gain = vd_add(gain, F);
        F = vd_mul(cd, vd_sub(vuxl, hc)); vuxl = vd_sub(vuxl, F); gain = vd_add(gain, F);
        F = vd_mul(cd, vd_sub(vdxr, hc)); vdxr = vd_sub(vdxr, F); gain = vd_add(gain, F);
        F = vd_mul(cd, vd_sub(vdxl, hc)); vdxl = vd_sub(vdxl, F); gain = vd_add(gain, F);
        vx = vd_add(hc, gain);

        vd_scatter(h, ik0, n0, act);
        vd_scatter(h, ik1, n1, act);
        vd_scatter(h, ix, vx, act);
        vd_scatter(h, ixl, vxl, act);
        vd_scatter(h, ixr, vxr, act);
        vd_scatter(h, iux, vux, act);
        vd_scatter(h, iuxl, vuxl, act);
        vd_scatter(h, iuxr, vuxr, act);
        vd_scatter(h, idx, vdx, act);
        vd_scatter(h, idxl, vdxl, act);
        vd_scatter(h, idxr, vdxr, act);

        if (sca) { /* the touched sites in model_apply_k's order */
            int64_t ti[11][LANES_W], xs[LANES_W], ys[LANES_W], ks[LANES_W];
            const vi order[11] = {ix, ik0, ik1, ixr, ixl, iux, idx, iuxr, iuxl, idxr, idxl};
            for (int k = 0; k < 11; k++)
                vi_store(ti[k], order[k]);
            vi_store(xs, x);
            vi_store(ys, s.y);
            vi_store(ks, k0);
            for (int l = 0; l < LANES_W; l++) {
                if (!(bits >> l & 1u))
                    continue;
                touched_sites ts;
                for (int k = 0; k < 11; k++)
                    ts.i[k] = (uint32_t)ti[k][l];
                ts.n = 11;
                ts.x = (int)xs[l];
                ts.y = (int)ys[l];
                ts.k0 = (int)ks[l];
                lanes_cascade(L, c, &lb[l], &st, l, step, &ts);
            }
        }
    }
    for (int l = 0; l < n; l++)
        lb[l].done = (uint64_t)st.bud[l];
}
#else
/* Steps a batch draws and takes tanh for ahead of its updates. */
#define LANES_BATCH 4

/* The lane loop with scalar stores, for units without a scatter (AVX2), for
 * one model (`sca`) and tanh (`fast`), constants at each call.  It goes in
 * batches of LANES_BATCH steps; a step is one update in every lane whose
 * band has budget left.  A batch
 *   1. draws each step's site in every lane, gathers the two slope cells
 *      and takes the slope and its tanh, in vectors, for all its steps;
 *   2. applies the updates step by step, lane after lane, with the scalar
 *      rule given the slope and tanh taken ahead (model_update_pre_k: used
 *      only if the slope still has the same bits, else taken again), and
 *      (SCA) runs each update's cascade to completion on its lane's
 *      worklist before that lane's next update.
 * So each lane applies its band's updates in order, bit for bit as the
 * scalar band loop (no_updates_k's batches work the same way), and lanes
 * touch disjoint rows, so their order within a step changes nothing.  The
 * updates that follow each other in 2 are of different bands, hence
 * independent, and the processor overlaps them.  A scatter emulated with
 * four scalar stores, in the loop above, ran slower than these (AVX2 on
 * the development machine: docs/performance.md). */
LANES_OP void lanes_loop(const lattice *L, const model_coeffs *c, lane_band *lb, int n,
                         const int sca, const int fast)
{
    const lattice Lc = *L;
    const model_coeffs cc = *c;
    lanes_state st;
    lanes_open(&st, lb, n);
    const vd half = vd_set(0.5);

    for (int64_t step0 = 0;; step0 += LANES_BATCH) {
        unsigned bits[LANES_BATCH];
        int64_t xs[LANES_BATCH][LANES_W], ys[LANES_BATCH][LANES_W];
        double ss[LANES_BATCH][LANES_W], ts[LANES_BATCH][LANES_W];
        for (int j = 0; j < LANES_BATCH; j++) {
            const vm act = vi_gt(st.budget, vi_set(step0 + j));
            bits[j] = vm_bits(act);
            const lanes_site s = lanes_draw(&st, &Lc);
            const vd vxr = vd_gather(Lc.h, vi_add(s.o, s.xr), act);
            const vd vxl = vd_gather(Lc.h, vi_add(s.o, s.xl), act);
            const vd slope = vd_mul(half, vd_sub(vxr, vxl));
            vi_store(xs[j], s.x);
            vi_store(ys[j], s.y);
            vd_store(ss[j], slope);
            vd_store(ts[j], lanes_tanh(slope, bits[j], fast));
        }
        if (!bits[0])
            break;
        for (int j = 0; j < LANES_BATCH; j++) {
            for (int l = 0; l < LANES_W; l++) {
                /* a band that stopped on a blow-up has budget step + 1 */
                if (!(bits[j] >> l & 1u) || st.bud[l] <= step0 + j)
                    continue;
                const uint64_t sb = model_bits(ss[j][l]);
                const int x = (int)xs[j][l], y = (int)ys[j][l];
                if (!sca) {
                    model_update_pre_k(&Lc, &cc, x, y, 1, sb, ts[j][l], NULL, fast);
                    continue;
                }
                touched_sites tsd;
                model_update_pre_k(&Lc, &cc, x, y, 1, sb, ts[j][l], &tsd, fast);
                lanes_cascade(L, c, &lb[l], &st, l, step0 + j, &tsd);
            }
        }
    }
    for (int l = 0; l < n; l++)
        lb[l].done = (uint64_t)st.bud[l];
}
#endif

/* lanes_run for this width: the loop instantiated for each model and tanh. */
LANES_FN void LANES_ENTRY(const lattice *L, const model_coeffs *c, lane_band *lb, int n)
{
    if (c->sca) {
        if (c->fast_tanh)
            lanes_loop(L, c, lb, n, 1, 1);
        else
            lanes_loop(L, c, lb, n, 1, 0);
    } else {
        if (c->fast_tanh)
            lanes_loop(L, c, lb, n, 0, 1);
        else
            lanes_loop(L, c, lb, n, 0, 0);
    }
}
