/* rng.h - random streams for the schemes.
 *
 * Each stream is a xoshiro256** generator (Blackman & Vigna).  Its 256-bit state
 * is derived by splitmix64, a counter-based generator, from a tuple of 64-bit
 * keys: rng_derive(seed, a, b) gives the stream for work item (a, b) of run
 * `seed`.  A stream is therefore a pure function of its key, never of the
 * thread that consumes it; this is what makes the coloured scheme give the same
 * lattice for any thread count (XSBench / SPPARKS color/strict practice).
 * Deriving a stream costs ~4 splitmix64 calls (~2 ns), far less than a jump().
 */
#ifndef RIPPLES_RNG_H
#define RIPPLES_RNG_H

#include <stdint.h>

typedef struct {
    uint64_t s[4];
} rng_t;

/* splitmix64 step: advances *x and returns a well-mixed 64-bit value. */
static inline uint64_t rng_splitmix64(uint64_t *x)
{
    uint64_t z = (*x += UINT64_C(0x9E3779B97F4A7C15));
    z = (z ^ (z >> 30)) * UINT64_C(0xBF58476D1CE4E5B9);
    z = (z ^ (z >> 27)) * UINT64_C(0x94D049BB133111EB);
    return z ^ (z >> 31);
}

static inline uint64_t rng_rotl(uint64_t x, int k)
{
    return (x << k) | (x >> (64 - k));
}

/* Next 64 random bits of the stream. */
static inline uint64_t rng_next(rng_t *r)
{
    uint64_t *s = r->s;
    const uint64_t result = rng_rotl(s[1] * 5, 7) * 9;
    const uint64_t t = s[1] << 17;
    s[2] ^= s[0];
    s[3] ^= s[1];
    s[1] ^= s[2];
    s[0] ^= s[3];
    s[2] ^= t;
    s[3] = rng_rotl(s[3], 45);
    return result;
}

/* A double uniform on [0, 1) with 53 random bits. */
static inline double rng_uniform(rng_t *r)
{
    return (double)(rng_next(r) >> 11) * 0x1.0p-53;
}

/* An integer uniform on [0, n) for n < 2^32, from 32 random bits by Lemire's
 * multiply-shift.  The relative bias is below n / 2^32 (5e-6 at n = 22500),
 * far under any statistical resolution of this project; it avoids a division. */
static inline uint32_t rng_below32(uint32_t bits, uint32_t n)
{
    return (uint32_t)(((uint64_t)bits * n) >> 32);
}

/* Seeds *r as the stream keyed by (seed, a, b).  Distinct keys give
 * statistically independent streams; equal keys give the same stream. */
void rng_derive(rng_t *r, uint64_t seed, uint64_t a, uint64_t b);

#endif
