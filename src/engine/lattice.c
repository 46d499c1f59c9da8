/* lattice.c - allocation, dense copies and the checksum of the height field. */
#include "lattice.h"

#include <stdlib.h>
#include <string.h>
#include <unistd.h>
#ifdef _OPENMP
#include <omp.h>
#endif

void *calloc_lines(size_t bytes)
{
    size_t rounded = (bytes + 63) / 64 * 64;
    void *p = aligned_alloc(64, rounded ? rounded : 64);
    if (p)
        memset(p, 0, rounded ? rounded : 64);
    return p;
}

int lattice_init(lattice *L, int W, int H)
{
    memset(L, 0, sizeof *L);
    if (W < 3 || H < 3 || W > 65535 || H > 65535)
        return -1;
    L->W = W;
    L->H = H;
    L->stride = ((ptrdiff_t)W + LAT_ROW_ALIGN - 1) / LAT_ROW_ALIGN * LAT_ROW_ALIGN;
    size_t n = (size_t)L->stride * (size_t)H;
    L->h = calloc_lines(n * sizeof(height_t));
    L->flags = calloc_lines(n);
    L->xp = calloc_lines((size_t)W * sizeof(int32_t));
    L->xm = calloc_lines((size_t)W * sizeof(int32_t));
    L->yp = calloc_lines((size_t)H * sizeof(int32_t));
    L->ym = calloc_lines((size_t)H * sizeof(int32_t));
    if (!L->h || !L->flags || !L->xp || !L->xm || !L->yp || !L->ym) {
        lattice_free(L);
        return -1;
    }
    for (int x = 0; x < W; x++) {
        L->xp[x] = x + 1 < W ? x + 1 : 0;
        L->xm[x] = x > 0 ? x - 1 : W - 1;
    }
    for (int y = 0; y < H; y++) {
        L->yp[y] = y + 1 < H ? y + 1 : 0;
        L->ym[y] = y > 0 ? y - 1 : H - 1;
    }
    for (int y = 0; y < H; y++) {
        uint8_t *f = L->flags + (ptrdiff_t)y * L->stride;
        const uint8_t row = (uint8_t)((y == H - 1 ? LAT_Y_LAST : 0) | (y == 0 ? LAT_Y_FIRST : 0));
        for (int x = 0; x < W; x++)
            f[x] = row;
        f[0] |= LAT_X_FIRST;
        f[W - 1] |= LAT_X_LAST;
    }
    return 0;
}

void lattice_free(lattice *L)
{
    free(L->h);
    free(L->flags);
    free(L->xp);
    free(L->xm);
    free(L->yp);
    free(L->ym);
    memset(L, 0, sizeof *L);
}

/* lattice_export of rows [y0, y1). */
static void export_rows(const lattice *L, double *dense, int y0, int y1)
{
    for (int y = y0; y < y1; y++) {
#ifdef RIPPLES_FLOAT
        const height_t *r = lat_at(L, 0, y);
        double *d = dense + (size_t)y * L->W;
        for (int x = 0; x < L->W; x++)
            d[x] = r[x];
#else
        /* double storage: the rows are the dense rows, byte for byte */
        memcpy(dense + (size_t)y * L->W, lat_at(L, 0, y), (size_t)L->W * sizeof(double));
#endif
    }
}

void lattice_export(const lattice *L, double *dense)
{
    export_rows(L, dense, 0, L->H);
}

void lattice_export_team(const lattice *L, double *dense, int threads)
{
#ifdef _OPENMP
#pragma omp parallel num_threads(threads) if (threads > 1)
    {
        int y0, y1;
        lat_team_rows(omp_get_thread_num(), omp_get_num_threads(), L->H, &y0, &y1);
        export_rows(L, dense, y0, y1);
    }
#else
    (void)threads;
    lattice_export(L, dense);
#endif
}

#ifdef RIPPLES_FLOAT
void lattice_import(lattice *L, const double *dense)
{
    for (int y = 0; y < L->H; y++) {
        height_t *r = lat_at(L, 0, y);
        const double *d = dense + (size_t)y * L->W;
        for (int x = 0; x < L->W; x++)
            r[x] = (height_t)d[x];
    }
}
#else
void lattice_import(lattice *L, const double *dense)
{
    for (int y = 0; y < L->H; y++)
        memcpy(lat_at(L, 0, y), dense + (size_t)y * L->W, (size_t)L->W * sizeof(double));
}
#endif

uint64_t lattice_checksum(const lattice *L)
{
    uint64_t hash = UINT64_C(0xcbf29ce484222325);
    for (int y = 0; y < L->H; y++) {
        const unsigned char *p = (const unsigned char *)lat_at(L, 0, y);
        size_t n = (size_t)L->W * sizeof(height_t);
        for (size_t i = 0; i < n; i++) {
            hash ^= p[i];
            hash *= UINT64_C(0x100000001b3);
        }
    }
    return hash;
}

size_t cache_l2_bytes(void)
{
#ifdef _SC_LEVEL2_CACHE_SIZE
    const long l2 = sysconf(_SC_LEVEL2_CACHE_SIZE);
    if (l2 > 0)
        return (size_t)l2;
#endif
    return (size_t)512 << 10;
}
