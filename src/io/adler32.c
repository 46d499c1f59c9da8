/* adler32.c - Adler-32 (RFC 1950, 8.2), bytes summed 16 at a time.
 * Contract in adler32.h. */
#include "adler32.h"

#ifdef __SSE2__
#include <emmintrin.h>
#endif

#define ADLER_MOD 65521u
/* the most bytes whose sums cannot overflow 32 bits before the modulo
 * (zlib's NMAX): 255 n (n + 1) / 2 + (n + 1) (ADLER_MOD - 1) < 2^32 */
#define ADLER_NMAX 5552

/* Sums a run of n bytes, n <= ADLER_NMAX, into *s1 and *s2 (both reduced
 * modulo ADLER_MOD on entry and on return). */
static void adler_run(uint32_t *s1, uint32_t *s2, const unsigned char *p, size_t n)
{
    uint32_t a = *s1, b = *s2;
#ifdef __SSE2__
    /* per block of 16 bytes: a grows by their sum, b by 16 times the a
     * before the block plus the bytes weighted 16, 15, ..., 1.  The lanes
     * keep the sums of the blocks (sa), of the a-before-each-block terms
     * (sp) and of the weighted bytes (sb); each stays below 2^32 for
     * ADLER_NMAX / 16 blocks. */
    const size_t blocks = n / 16;
    if (blocks > 0) {
        const __m128i zero = _mm_setzero_si128();
        const __m128i w_lo = _mm_setr_epi16(16, 15, 14, 13, 12, 11, 10, 9);
        const __m128i w_hi = _mm_setr_epi16(8, 7, 6, 5, 4, 3, 2, 1);
        __m128i sa = zero, sp = zero, sb = zero;
        for (size_t k = 0; k < blocks; k++) {
            const __m128i v = _mm_loadu_si128((const __m128i *)(const void *)(p + 16 * k));
            sp = _mm_add_epi32(sp, sa);
            sa = _mm_add_epi32(sa, _mm_sad_epu8(v, zero));
            sb = _mm_add_epi32(sb, _mm_madd_epi16(_mm_unpacklo_epi8(v, zero), w_lo));
            sb = _mm_add_epi32(sb, _mm_madd_epi16(_mm_unpackhi_epi8(v, zero), w_hi));
        }
        uint32_t la[4], lp[4], lb[4];
        _mm_storeu_si128((__m128i *)(void *)la, sa);
        _mm_storeu_si128((__m128i *)(void *)lp, sp);
        _mm_storeu_si128((__m128i *)(void *)lb, sb);
        /* sad leaves its sums in lanes 0 and 2 */
        const uint64_t bytes = (uint64_t)la[0] + la[2];
        const uint64_t before = (uint64_t)lp[0] + lp[2];
        const uint64_t weighted = (uint64_t)lb[0] + lb[1] + lb[2] + lb[3];
        const uint64_t b64 = b + (uint64_t)a * (16 * blocks) + 16 * before + weighted;
        a = (uint32_t)((a + bytes) % ADLER_MOD);
        b = (uint32_t)(b64 % ADLER_MOD);
        p += 16 * blocks;
        n -= 16 * blocks;
    }
#endif
    for (size_t i = 0; i < n; i++) {
        a += p[i];
        b += a;
    }
    *s1 = a % ADLER_MOD;
    *s2 = b % ADLER_MOD;
}

uint32_t adler32_update(uint32_t adler, const unsigned char *p, size_t n)
{
    uint32_t s1 = adler & 0xFFFFu, s2 = adler >> 16;
    while (n > 0) {
        const size_t k = n < ADLER_NMAX ? n : ADLER_NMAX;
        adler_run(&s1, &s2, p, k);
        p += k;
        n -= k;
    }
    return s2 << 16 | s1;
}
