/* lanes_avx2.c - the lane kernel (lanes_kernel.h) in 4 lanes of AVX2.
 *
 * Compiled into every x86-64 double build with the target attribute, not a
 * build flag, so that the rest of the binary stays baseline x86-64; called
 * only when the CPU has AVX2 (lanes.c).  AVX2 has gathers but no scatter,
 * so this width runs the kernel that stores lane by lane and needs only the
 * operations below. */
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

#define LANES_W 4
#define LANES_OP static inline __attribute__((always_inline, target("avx2")))
#define LANES_FN __attribute__((target("avx2")))
#define LANES_ENTRY lanes_run_avx2

typedef __m256d vd;
typedef __m256i vi;
typedef __m256i vm; /* all ones in a lane that is on */

LANES_OP vd vd_set(double a) { return _mm256_set1_pd(a); }
LANES_OP vd vd_add(vd a, vd b) { return _mm256_add_pd(a, b); }
LANES_OP vd vd_sub(vd a, vd b) { return _mm256_sub_pd(a, b); }
LANES_OP vd vd_mul(vd a, vd b) { return _mm256_mul_pd(a, b); }
LANES_OP vd vd_div(vd a, vd b) { return _mm256_div_pd(a, b); }
LANES_OP vd vd_max(vd a, vd b) { return _mm256_max_pd(a, b); }
LANES_OP vd vd_min(vd a, vd b) { return _mm256_min_pd(a, b); }
LANES_OP vd vd_load(const double *p) { return _mm256_loadu_pd(p); }
LANES_OP void vd_store(double *p, vd a) { _mm256_storeu_pd(p, a); }
LANES_OP vd vd_gather(const double *base, vi idx, vm m)
{
    return _mm256_mask_i64gather_pd(_mm256_setzero_pd(), base, idx, _mm256_castsi256_pd(m), 8);
}

LANES_OP vi vi_set(int64_t a) { return _mm256_set1_epi64x(a); }
LANES_OP vi vi_add(vi a, vi b) { return _mm256_add_epi64(a, b); }
LANES_OP vi vi_sub(vi a, vi b) { return _mm256_sub_epi64(a, b); }
LANES_OP vi vi_xor(vi a, vi b) { return _mm256_xor_si256(a, b); }
LANES_OP vi vi_load(const int64_t *p) { return _mm256_loadu_si256((const __m256i *)p); }
LANES_OP void vi_store(int64_t *p, vi a) { _mm256_storeu_si256((__m256i *)p, a); }
#define VI_SHL(a, k) _mm256_slli_epi64((a), (k))
#define VI_SHR(a, k) _mm256_srli_epi64((a), (k))
#define VI_ROTL(a, k) _mm256_or_si256(VI_SHL((a), (k)), VI_SHR((a), 64 - (k)))
LANES_OP vi vi_mulu32(vi a, vi b) { return _mm256_mul_epu32(a, b); }
LANES_OP vm vi_eq(vi a, vi b) { return _mm256_cmpeq_epi64(a, b); }
LANES_OP vm vi_gt(vi a, vi b) { return _mm256_cmpgt_epi64(a, b); }
LANES_OP vi vi_sel(vm m, vi a, vi b)
{
    return _mm256_castpd_si256(_mm256_blendv_pd(_mm256_castsi256_pd(b), _mm256_castsi256_pd(a),
                                                 _mm256_castsi256_pd(m)));
}
LANES_OP unsigned vm_bits(vm m) { return (unsigned)_mm256_movemask_pd(_mm256_castsi256_pd(m)); }

#include "lanes_kernel.h"
#endif
