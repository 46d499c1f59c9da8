/* lattice.h - the height field and its periodic neighbour tables.
 *
 * Data structure manifest (one lattice):
 *   h      [H * stride] height_t (double, or float in a -DRIPPLES_FLOAT build),
 *          64-byte aligned.  Row y is h[y*stride .. y*stride+W); stride is W
 *          rounded up to LAT_ROW_ALIGN heights (8 doubles or 16 floats: 64 bytes)
 *          so that every row starts on a cache line and row loops vectorise; the
 *          pad entries stay 0 and no rule reads them.
 *   flags  [H * stride] uint8, one byte per site that the avalanche cascade
 *          reads with every serve: bits 0-1 its worklist bookkeeping (queued,
 *          deferred: cascade.h), 0 between iterations; bits 2-5 where the
 *          site lies (LAT_X_LAST ... LAT_Y_FIRST below), set by lattice_init
 *          and never changed, so that the cascade finds a neighbour by one
 *          compare-and-select on bits it has loaded anyway; bits 6-7 the
 *          edges of a coloured band's window (LAT_EDGE_*), set on whole
 *          rows and only while the band runs.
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

/* The stored height type, fixed at compile time.  Only the storage changes:
 * every rule loads heights into doubles, computes in double and rounds to
 * height_t on the store, so a float build differs from the double one by the
 * store roundings alone (docs/speed-vs-accuracy.md, "Single precision").
 * Everything outside the core sees dense double arrays (lattice_export). */
#ifdef RIPPLES_FLOAT
typedef float height_t;
#define RIPPLES_PRECISION_NAME "float"
#else
typedef double height_t;
#define RIPPLES_PRECISION_NAME "double"
#endif

/* Heights per 64-byte cache line: the row stride is a multiple of it. */
#define LAT_ROW_ALIGN ((ptrdiff_t)(64 / sizeof(height_t)))

/* Site bits of lattice.flags (bits 0-1 belong to the cascade's worklist). */
enum {
    LAT_X_LAST = 1 << 2,  /* x == W - 1: the +x neighbour is x = 0 */
    LAT_X_FIRST = 1 << 3, /* x == 0: the -x neighbour is x = W - 1 */
    LAT_Y_LAST = 1 << 4,  /* y == H - 1 */
    LAT_Y_FIRST = 1 << 5, /* y == 0 */
    LAT_EDGE_YP = 1 << 6, /* the +y bond leaves the running band's window */
    LAT_EDGE_YM = 1 << 7  /* the -y bond leaves the running band's window */
};

/* The rows [*y0, *y1) of thread t of a team of T that works on whole
 * rows of an H-row lattice: about the contiguous share that the coloured
 * scheme's thread t updates (scheme_coloured.c, run_phase_share), so that
 * a pass over the lattice between two advances finds most rows in the
 * cache of the core that wrote them. */
static inline void lat_team_rows(int t, int T, int H, int *y0, int *y1)
{
    *y0 = (int)((int64_t)t * H / T);
    *y1 = (int)((int64_t)(t + 1) * H / T);
}

typedef struct {
    int W, H;
    ptrdiff_t stride;
    height_t *h;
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
static inline height_t *lat_at(const lattice *L, int x, int y)
{
    return L->h + (ptrdiff_t)y * L->stride + x;
}

/* Copies the W x H heights out to / in from a dense row-major double array
 * (the float build widens on export, exactly, and rounds to nearest on import). */
void lattice_export(const lattice *L, double *dense);
void lattice_import(lattice *L, const double *dense);

/* lattice_export by an OpenMP team of `threads` (1: the caller's thread
 * alone), thread t copying rows lat_team_rows(t, T): the same copy. */
void lattice_export_team(const lattice *L, double *dense, int threads);

/* FNV-1a 64-bit hash of the stored heights' bytes in row-major order (padding
 * excluded): equal lattices, equal checksum, whatever the stride.  The bytes
 * are those of height_t, so a float build hashes 4 bytes per site and its
 * checksums are never comparable with a double build's (nor meant to be). */
uint64_t lattice_checksum(const lattice *L);

/* The per-core L2 cache in bytes as the C library reports it, or 512 KiB
 * (a small one) when it does not say: what the schemes size their working
 * sets against (lanes.c, scheme_coloured.c). */
size_t cache_l2_bytes(void);

/* Rows to be brought into the cache a few lines at a time while a band
 * runs (the coloured scheme's next band: scheme_coloured.c): rows
 * [y, y + rows_left) (mod H) of L's heights, per_step lines a step.  The
 * scalar band loops (scheme.h) take a step every ROW_PREFETCH_EVERY
 * updates of the band. */
#define ROW_PREFETCH_EVERY 8
typedef struct {
    const lattice *L;
    int y, rows_left, per_step;
    size_t off; /* bytes of row y asked for so far */
} row_prefetch;

/* Asks for the next pf->per_step lines of *pf's rows (nothing once all
 * are asked for).  Only a hint: it changes no result. */
static inline void row_prefetch_step(row_prefetch *pf)
{
#ifdef __GNUC__
    const size_t row_bytes = (size_t)pf->L->W * sizeof(height_t);
    for (int k = 0; k < pf->per_step && pf->rows_left > 0; k++) {
        const char *row = (const char *)(pf->L->h + (ptrdiff_t)pf->y * pf->L->stride);
        __builtin_prefetch(row + pf->off, 1, 3);
        pf->off += 64;
        if (pf->off >= row_bytes) {
            pf->off = 0;
            pf->y = pf->y + 1 < pf->L->H ? pf->y + 1 : 0;
            pf->rows_left--;
        }
    }
#else
    pf->rows_left = 0;
#endif
}

#endif
