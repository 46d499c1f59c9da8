/* lattice.h - the height field and its periodic neighbour tables.
 *
 * Data structure manifest (one lattice):
 *   h      [H * stride] double, 64-byte aligned.  Row y is h[y*stride .. y*stride+W);
 *          stride is W rounded up to 8 doubles so that every row starts on a cache
 *          line and row loops vectorise; the pad entries stay 0 and no rule reads them.
 *   flags  [H * stride] uint8: worklist bookkeeping of the avalanche cascade
 *          (bit 0: queued, bit 1: deferred); all 0 between iterations.
 *   xp, xm [W] int32: x+1 and x-1 wrapped periodically,
 *   yp, ym [H] int32: y+1 and y-1 wrapped periodically, so that the hot loops do
 *          no modulo arithmetic (one load replaces a compare-and-wrap).
 * Rows are contiguous because saltation moves sand only along x: a band of rows
 * is at once the parallel decomposition and a cache block.
 */
#ifndef RIPPLES_LATTICE_H
#define RIPPLES_LATTICE_H

#include <stddef.h>
#include <stdint.h>

typedef struct {
    int W, H;
    ptrdiff_t stride;
    double *h;
    uint8_t *flags;
    int32_t *xp, *xm, *yp, *ym;
} lattice;

/* Allocates a zeroed W x H lattice (W, H >= 3, W, H <= 65535).
 * Returns 0, or -1 with *L zeroed when out of memory.  Free with lattice_free. */
int lattice_init(lattice *L, int W, int H);
void lattice_free(lattice *L);

/* Zeroed memory on whole 64-byte cache lines (aligned, size rounded up), so
 * that data written by one thread never shares a line with another's; NULL
 * when out of memory; free with free(). */
void *calloc_lines(size_t bytes);

/* Pointer to h(x, y), 0 <= x < W, 0 <= y < H. */
static inline double *lat_at(const lattice *L, int x, int y)
{
    return L->h + (ptrdiff_t)y * L->stride + x;
}

/* Copies the W x H heights out to / in from a dense row-major array. */
void lattice_export(const lattice *L, double *dense);
void lattice_import(lattice *L, const double *dense);

/* FNV-1a 64-bit hash of the heights' bytes in row-major order (padding excluded):
 * equal lattices, equal checksum, whatever the stride. */
uint64_t lattice_checksum(const lattice *L);

#endif
