/* rng.c - derivation of keyed random streams (see rng.h). */
#include "rng.h"

/* The key tuple is folded through splitmix64 one word at a time, so that
 * (seed, a, b) and any permutation or shift of it land on unrelated states;
 * four further outputs fill the xoshiro state, which can never be all zero
 * in practice (splitmix64 is a bijection of its counter). */
void rng_derive(rng_t *r, uint64_t seed, uint64_t a, uint64_t b)
{
    uint64_t x = seed;
    uint64_t k = rng_splitmix64(&x);
    x = k ^ a;
    k = rng_splitmix64(&x);
    x = k ^ (b * UINT64_C(0xD1B54A32D192ED03) + UINT64_C(0x8CB92BA72F3D8DD7));
    for (int i = 0; i < 4; i++)
        r->s[i] = rng_splitmix64(&x);
    if ((r->s[0] | r->s[1] | r->s[2] | r->s[3]) == 0)
        r->s[0] = 1;
}
