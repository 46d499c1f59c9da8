/* fuzz_snap.c - libFuzzer target for the snapshot stack (snapshots.h).
 * src/ has no reader of a (K, H, W) stack (numpy reads it; npy_read takes
 * 2-D arrays only), so this target fuzzes the writer and checks its file
 * from the bytes: the input's first bytes pick H and W (1 to 8), K (0 to 15)
 * and whether the stack is committed, the rest are the lattices' doubles (any
 * bits: NaN and infinity included).  Properties, besides no crash, no leak
 * and no sanitizer report:
 *   - after every append, <path>.part is a whole .npy of the lattices so
 *     far: its 128-byte header is npy_write_header's for (k, H, W), and the
 *     k lattices follow bit for bit, nothing after them;
 *   - npy_read refuses the stack (a 3-D array) with a message, never takes
 *     it for a 2-D lattice;
 *   - a committed stack lies under its path, an unfinished one stays whole
 *     as <path>.part. */
#include "fuzz_util.h"
#include "npy.h"
#include "snapshots.h"

/* Asserts that file path holds exactly the stack of the k lattices in h. */
static void check_stack(const char *path, const double *h, int k, int H, int W)
{
    unsigned char want[128];
    char shape[96];
    snprintf(shape, sizeof shape, "(%d, %d, %d)", k, H, W);
    FUZZ_ASSERT(npy_write_header(want, sizeof want, shape) == sizeof want, "a 128-byte header");
    size_t n;
    unsigned char *got = fuzz_read_file(path, &n);
    const size_t bytes = (size_t)k * (size_t)H * (size_t)W * sizeof *h;
    FUZZ_ASSERT(n == sizeof want + bytes, "the file holds the header and the k lattices");
    FUZZ_ASSERT(memcmp(got, want, sizeof want) == 0, "the header counts the k lattices");
    FUZZ_ASSERT(memcmp(got + sizeof want, h, bytes) == 0, "the lattices read back bit for bit");
    free(got);
    double *d = NULL;
    int rh = 0, rw = 0;
    char err[2048] = "";
    FUZZ_ASSERT(npy_read(path, &d, &rh, &rw, err, sizeof err) != 0 && d == NULL && err[0],
                "npy_read refuses a stack with a message");
}

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    if (size < 3)
        return 0;
    const int H = 1 + data[0] % 8, W = 1 + data[1] % 8, K = data[2] % 16;
    const int commit = data[2] & 16;
    const size_t cells = (size_t)H * (size_t)W;
    double *h = calloc((size_t)K * cells + 1, sizeof *h);
    FUZZ_ASSERT(h != NULL, "calloc");
    unsigned char *raw = (unsigned char *)h;
    for (size_t i = 0; size > 3 && i < (size_t)K * cells * sizeof *h; i++)
        raw[i] = data[3 + i % (size - 3)];

    char path[RIPPLES_PATH_MAX], err[2048];
    fuzz_path(path, sizeof path, "snapshots.npy");
    npy_stack st;
    FUZZ_ASSERT(npy_stack_open(&st, path, H, W, err, sizeof err) == 0, "npy_stack_open");
    check_stack(st.f.tmp, h, 0, H, W);
    for (int k = 0; k < K; k++) {
        FUZZ_ASSERT(npy_stack_append(&st, h + (size_t)k * cells, err, sizeof err) == 0,
                    "npy_stack_append");
        FUZZ_ASSERT(st.count == k + 1, "the stack counts its lattices");
        check_stack(st.f.tmp, h, k + 1, H, W);
    }
    char tmp[sizeof st.f.tmp];
    memcpy(tmp, st.f.tmp, sizeof tmp);
    if (commit) {
        FUZZ_ASSERT(npy_stack_commit(&st, err, sizeof err) == 0, "npy_stack_commit");
        FUZZ_ASSERT(access(tmp, F_OK) != 0, "no .part left after the commit");
        check_stack(path, h, K, H, W);
        unlink(path);
    } else {
        npy_stack_close(&st);
        FUZZ_ASSERT(access(path, F_OK) != 0, "an unfinished stack is not under its path");
        check_stack(tmp, h, K, H, W);
        unlink(tmp);
    }
    free(h);
    return 0;
}
