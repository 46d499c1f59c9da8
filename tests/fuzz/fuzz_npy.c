/* fuzz_npy.c - libFuzzer target for the .npy reader (npy.h).  Properties,
 * besides no crash, no sanitizer report and no read past the file:
 *   - a file npy_read accepts has 3 <= H, W <= 65535 and only finite
 *     values, and npy_write -> npy_read of them gives them back bit for bit;
 *   - write -> read: the input's bytes taken as a small array (shape from
 *     its first two bytes, doubles from the rest) are written by npy_write
 *     and read back by npy_read bit for bit when all are finite, and
 *     refused when one is not. */
#include <math.h>

#include "fuzz_util.h"
#include "npy.h"
#include "params.h"

/* Writes h (H x W) and reads it back; asserts the outcome the values call for. */
static void write_read(const double *h, int H, int W)
{
    char path[RIPPLES_PATH_MAX], err[2048];
    fuzz_path(path, sizeof path, "out.npy");
    FUZZ_ASSERT(npy_write(path, h, H, W, err, sizeof err) == 0, "npy_write succeeds");
    int finite = 1;
    for (size_t i = 0; i < (size_t)H * (size_t)W; i++)
        finite &= isfinite(h[i]) != 0;
    double *g = NULL;
    int gh = 0, gw = 0;
    const int rc = npy_read(path, &g, &gh, &gw, err, sizeof err);
    if (!finite) {
        FUZZ_ASSERT(rc != 0 && g == NULL, "a non-finite array is refused");
        return;
    }
    FUZZ_ASSERT(rc == 0, "a written array reads back");
    FUZZ_ASSERT(gh == H && gw == W, "the shape reads back");
    FUZZ_ASSERT(memcmp(g, h, (size_t)H * (size_t)W * sizeof *h) == 0, "the values read back");
    free(g);
}

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    char path[RIPPLES_PATH_MAX], err[2048];
    fuzz_path(path, sizeof path, "in.npy");
    fuzz_write_file(path, data, size);
    double *h = NULL;
    int H = 0, W = 0;
    if (npy_read(path, &h, &H, &W, err, sizeof err) == 0) {
        FUZZ_ASSERT(h != NULL && H >= 3 && W >= 3 && H <= 65535 && W <= 65535, "shape in range");
        for (size_t i = 0; i < (size_t)H * (size_t)W; i++)
            FUZZ_ASSERT(isfinite(h[i]), "values finite");
        write_read(h, H, W);
        free(h);
    } else {
        FUZZ_ASSERT(h == NULL && err[0] != '\0', "a refusal leaves no array and says why");
    }

    if (size >= 2) {
        const int rh = 3 + data[0] % 6, rw = 3 + data[1] % 6;
        double a[64];
        memset(a, 0, sizeof a);
        memcpy(a, data + 2, size - 2 < sizeof a ? size - 2 : sizeof a);
        write_read(a, rh, rw);
    }
    return 0;
}
