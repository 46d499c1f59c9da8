/* lanes_avx512.c - the lane kernel (lanes_kernel.h) in 8 lanes of AVX-512F.
 *
 * Compiled into every x86-64 double build with the target attribute, not a
 * build flag, so that the rest of the binary stays baseline x86-64; called
 * only when the CPU has AVX-512F (lanes.c).  Only AVX-512F instructions are
 * used (no DQ or VL), with mask registers for the lanes that are on. */
/* before any code, model.h's inline rule included: clang's avx512f target
 * implies FMA, and clang contracts a * b + c within an expression by
 * default, which would change the rule's bits (gcc's -std=c11 contracts
 * nothing) */
#ifdef __clang__
#pragma STDC FP_CONTRACT OFF
#endif
#include "lanes.h"

#if defined(__x86_64__) && (defined(__GNUC__) || defined(__clang__)) && !defined(RIPPLES_FLOAT)
#include <immintrin.h>

#define LANES_W 8
#define LANES_OP static inline __attribute__((always_inline, target("avx512f")))
#define LANES_FN __attribute__((target("avx512f")))
#define LANES_ENTRY lanes_run_avx512
#define LANES_SCATTER 1 /* the kernel stores with vscatterqpd */

typedef __m512d vd;
typedef __m512i vi;
typedef __mmask8 vm;

LANES_OP vd vd_set(double a) { return _mm512_set1_pd(a); }
LANES_OP vd vd_add(vd a, vd b) { return _mm512_add_pd(a, b); }
LANES_OP vd vd_sub(vd a, vd b) { return _mm512_sub_pd(a, b); }
LANES_OP vd vd_mul(vd a, vd b) { return _mm512_mul_pd(a, b); }
LANES_OP vd vd_div(vd a, vd b) { return _mm512_div_pd(a, b); }
LANES_OP vd vd_max(vd a, vd b) { return _mm512_max_pd(a, b); }
LANES_OP vd vd_min(vd a, vd b) { return _mm512_min_pd(a, b); }
LANES_OP vd vd_load(const double *p) { return _mm512_loadu_pd(p); }
LANES_OP void vd_store(double *p, vd a) { _mm512_storeu_pd(p, a); }
LANES_OP vm vd_ge(vd a, vd b) { return _mm512_cmp_pd_mask(a, b, _CMP_GE_OQ); }
LANES_OP vd vd_sel(vm m, vd a, vd b) { return _mm512_mask_blend_pd(m, b, a); }
LANES_OP vd vd_gather(const double *base, vi idx, vm m)
{
    return _mm512_mask_i64gather_pd(_mm512_setzero_pd(), m, idx, base, 8);
}
LANES_OP void vd_scatter(double *base, vi idx, vd v, vm m)
{
    _mm512_mask_i64scatter_pd(base, m, idx, v, 8);
}
/* 2^52 + i has i in its low mantissa bits; subtracting 2^52 is exact */
LANES_OP vd vd_of_small(vi i)
{
    const vd magic = _mm512_set1_pd(0x1p52);
    return _mm512_sub_pd(_mm512_castsi512_pd(_mm512_or_si512(i, _mm512_castpd_si512(magic))), magic);
}
LANES_OP vi vi_trunc(vd v) { return _mm512_cvtepi32_epi64(_mm512_cvttpd_epi32(v)); }

LANES_OP vi vi_set(int64_t a) { return _mm512_set1_epi64(a); }
LANES_OP vi vi_add(vi a, vi b) { return _mm512_add_epi64(a, b); }
LANES_OP vi vi_sub(vi a, vi b) { return _mm512_sub_epi64(a, b); }
LANES_OP vi vi_xor(vi a, vi b) { return _mm512_xor_si512(a, b); }
LANES_OP vi vi_load(const int64_t *p) { return _mm512_loadu_si512((const void *)p); }
LANES_OP void vi_store(int64_t *p, vi a) { _mm512_storeu_si512((void *)p, a); }
#define VI_SHL(a, k) _mm512_slli_epi64((a), (k))
#define VI_SHR(a, k) _mm512_srli_epi64((a), (k))
#define VI_ROTL(a, k) _mm512_rol_epi64((a), (k))
LANES_OP vi vi_mulu32(vi a, vi b) { return _mm512_mul_epu32(a, b); }
LANES_OP vm vi_eq(vi a, vi b) { return _mm512_cmpeq_epi64_mask(a, b); }
LANES_OP vm vi_gt(vi a, vi b) { return _mm512_cmpgt_epi64_mask(a, b); }
LANES_OP vi vi_sel(vm m, vi a, vi b) { return _mm512_mask_blend_epi64(m, b, a); }
LANES_OP vm vm_and(vm a, vm b) { return (vm)(a & b); }
LANES_OP unsigned vm_bits(vm m) { return (unsigned)m; }

#include "lanes_kernel.h"
#endif
