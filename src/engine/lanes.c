/* lanes.c - which lane width this CPU and build have, and the dispatch to
 * the width's kernel (contracts in lanes.h). */
#include "lanes.h"

#include <stdio.h>

#if defined(__x86_64__) && (defined(__GNUC__) || defined(__clang__)) && !defined(RIPPLES_FLOAT)
#define LANES_X86 1
void lanes_run_avx2(const lattice *L, const model_coeffs *c, lane_band *lb, int n);
void lanes_run_avx512(const lattice *L, const model_coeffs *c, lane_band *lb, int n);
#else
#define LANES_X86 0
#endif

/* The widest lane count this CPU and build can run: 8 (which also needs
 * AVX2: lanes_run gives small groups to the 4-lane kernel), 4 or 1.
 * __builtin_cpu_supports also asks whether the OS saves the registers. */
static int lanes_widest(void)
{
#if LANES_X86
    __builtin_cpu_init();
    if (!__builtin_cpu_supports("avx2"))
        return 1;
    return __builtin_cpu_supports("avx512f") ? 8 : 4;
#endif
    return 1;
}

int lanes_resolve(const ripples_params *p, size_t window_bytes, char *err, size_t errlen)
{
    const int widest = lanes_widest();
    switch (p->simd) {
    case SIMD_OFF:
        return 1;
    case SIMD_AVX2:
    case SIMD_AVX512: {
        const int want = p->simd == SIMD_AVX2 ? 4 : 8;
        if (widest >= want)
            return want;
        snprintf(err, errlen,
                 "simd = %s: %s; use simd=auto (the widest this machine has) or simd=off",
                 want == 4 ? "avx2" : "avx512",
                 LANES_X86 ? (want == 4 ? "this CPU has no AVX2" : "this CPU has no AVX-512F")
                           : "this build has no SIMD lanes (not an x86-64 double build)");
        return -1;
    }
    default: /* auto: where the lanes paid (docs/performance.md) */
        if (p->tanh_mode != TANH_FAST)
            return 1;
        /* SCA only in the 8-lane kernel, which stores in vectors: with the
         * 4-lane one's scalar stores its cascades' loads gained nothing */
        const int w = p->model == MODEL_NO ? widest : widest == 8 ? 8 : 1;
        /* a group keeps w windows in use at once, where the scalar loop
         * works in one: past the L2 cache the lanes lost to it */
        return w > 1 && (size_t)w * window_bytes > cache_l2_bytes() ? 1 : w;
    }
}

void lanes_run(int width, const lattice *L, const model_coeffs *c, lane_band *lb, int n)
{
#if LANES_X86
    /* a group of 4 bands or fewer costs the 8-lane kernel a full step for
     * half its lanes (the 2-thread shares at 150 x 150 are 4 bands): it
     * takes the 4-lane one, whose bits are the same */
    if (width == 8 && n > 4)
        lanes_run_avx512(L, c, lb, n);
    else
        lanes_run_avx2(L, c, lb, n);
#else
    (void)width, (void)L, (void)c, (void)lb, (void)n; /* lanes_resolve gave 1: never called */
#endif
}
