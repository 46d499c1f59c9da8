/* adler32.h - the Adler-32 checksum of RFC 1950, as zlib's adler32() computes
 * it, 16 bytes at a time where SSE2 is there (every x86-64 CPU): the PNG
 * writer sums every filtered row of every frame. */
#ifndef RIPPLES_ADLER32_H
#define RIPPLES_ADLER32_H

#include <stddef.h>
#include <stdint.h>

/* The Adler-32 of the bytes already summed into adler (1 for none), followed
 * by p[0..n-1]: equal to zlib's adler32(adler, p, n) for every input. */
uint32_t adler32_update(uint32_t adler, const unsigned char *p, size_t n);

#endif
