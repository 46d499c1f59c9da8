/* test_io.c - unit tests for fsutil (atomic files), npy (NumPy I/O) and
 * png_out (viridis frames).  Every test works in its own mkdtemp directory
 * under /tmp and removes it.  Run: test_io [name-filter]. */
#include <float.h>
#include <math.h>
#include <signal.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include "colormap.h"
#include "fsutil.h"
#include "harness.h"
#include "npy.h"
#include "png_out.h"

/* ---- helpers ------------------------------------------------------------ */

/* Creates a fresh directory /tmp/ripples_io_XXXXXX into dir (>= 32 bytes). */
static int make_tmpdir(test_ctx *t, char *dir)
{
    strcpy(dir, "/tmp/ripples_io_XXXXXX");
    int ok = mkdtemp(dir) != NULL;
    CHECK(t, ok);
    return ok ? 0 : -1;
}

/* dir + "/" + name into out (RIPPLES_PATH_MAX bytes). */
static const char *join(char *out, const char *dir, const char *name)
{
    snprintf(out, RIPPLES_PATH_MAX, "%s/%s", dir, name);
    return out;
}

/* Writes n raw bytes to path; 0 on success. */
static int write_bytes(const char *path, const void *buf, size_t n)
{
    FILE *f = fopen(path, "wb");
    if (!f)
        return -1;
    size_t w = n ? fwrite(buf, 1, n, f) : 0;
    return (fclose(f) == 0 && w == n) ? 0 : -1;
}

/* Reads up to cap bytes of path into buf; returns the count or -1. */
static long read_bytes(const char *path, void *buf, size_t cap)
{
    FILE *f = fopen(path, "rb");
    if (!f)
        return -1;
    size_t n = fread(buf, 1, cap, f);
    fclose(f);
    return (long)n;
}

/* Builds a .npy image in out: version major.0, the given dict padded per
 * the spec, then ndata raw data bytes.  Returns the total length. */
static size_t build_npy(unsigned char *out, int major, const char *dict, const void *data,
                        size_t ndata)
{
    size_t pre = major == 1 ? 10 : 12, dl = strlen(dict);
    size_t total = (pre + dl + 1 + 63) / 64 * 64, hlen = total - pre;
    memcpy(out, "\x93NUMPY", 6);
    out[6] = (unsigned char)major;
    out[7] = 0;
    for (size_t i = 0; i < pre - 8; i++)
        out[8 + i] = (unsigned char)(hlen >> (8 * i));
    memcpy(out + pre, dict, dl);
    memset(out + pre + dl, ' ', total - pre - dl - 1);
    out[total - 1] = '\n';
    if (ndata)
        memcpy(out + total, data, ndata);
    return total + ndata;
}

/* Writes bytes as dir/name and checks that npy_read rejects it with a
 * message containing needle (and leaves *data NULL). */
static void expect_reject(test_ctx *t, const char *dir, const char *name, const void *bytes,
                          size_t n, const char *needle)
{
    char path[RIPPLES_PATH_MAX], err[512] = "";
    join(path, dir, name);
    if (bytes)
        CHECK(t, write_bytes(path, bytes, n) == 0);
    double *d = (double *)&d; /* must be overwritten with NULL */
    int H = -1, W = -1;
    int rc = npy_read(path, &d, &H, &W, err, sizeof err);
    CHECK(t, rc == -1);
    CHECK(t, d == NULL);
    CHECK(t, err[0] != '\0');
    CHECK(t, strstr(err, needle) != NULL);
    if (rc != -1 || !strstr(err, needle))
        fprintf(stderr, "  case %s: rc %d, message \"%s\", wanted \"%s\"\n", name, rc, err, needle);
    if (rc == 0)
        free(d);
}

/* Makes the next writes past `bytes` fail (EFBIG, "File too large"): the
 * closest a test can get to a full disk without a full filesystem.
 * SIGXFSZ would otherwise kill the process. */
static void limit_file_size(struct rlimit *saved, rlim_t bytes)
{
    getrlimit(RLIMIT_FSIZE, saved);
    struct rlimit r = *saved;
    r.rlim_cur = bytes;
    setrlimit(RLIMIT_FSIZE, &r);
    signal(SIGXFSZ, SIG_IGN);
}

static void restore_file_size(const struct rlimit *saved)
{
    setrlimit(RLIMIT_FSIZE, saved);
    signal(SIGXFSZ, SIG_DFL);
}

/* ---- fsutil ------------------------------------------------------------- */

static void test_afile_commit(test_ctx *t)
{
    char dir[64], path[RIPPLES_PATH_MAX], part[RIPPLES_PATH_MAX + 8], err[512] = "", buf[16];
    if (make_tmpdir(t, dir))
        return;
    join(path, dir, "out.txt");
    snprintf(part, sizeof part, "%s.part", path);
    afile a;
    CHECK(t, afile_open(&a, path, err, sizeof err) == 0);
    CHECK(t, afile_write(&a, "hello", 5, err, sizeof err) == 0);
    CHECK(t, !fs_exists(path)); /* nothing under the final name until commit */
    CHECK(t, fs_exists(part));
    CHECK(t, afile_commit(&a, err, sizeof err) == 0);
    CHECK(t, fs_exists(path));
    CHECK(t, !fs_exists(part));
    CHECK(t, read_bytes(path, buf, sizeof buf) == 5 && memcmp(buf, "hello", 5) == 0);
    afile_abort(&a); /* after commit: a no-op that must not delete the file */
    CHECK(t, fs_exists(path));
    CHECK(t, fs_remove_tree(dir) == 0);
}

static void test_afile_abort(test_ctx *t)
{
    char dir[64], path[RIPPLES_PATH_MAX], part[RIPPLES_PATH_MAX + 8], err[512] = "";
    if (make_tmpdir(t, dir))
        return;
    join(path, dir, "out.bin");
    snprintf(part, sizeof part, "%s.part", path);
    afile a;
    CHECK(t, afile_open(&a, path, err, sizeof err) == 0);
    CHECK(t, afile_write(&a, "x", 1, err, sizeof err) == 0);
    afile_abort(&a);
    CHECK(t, !fs_exists(path));
    CHECK(t, !fs_exists(part));
    afile_abort(&a); /* idempotent */
    CHECK(t, fs_remove_tree(dir) == 0);
}

static void test_afile_errors(test_ctx *t)
{
    char dir[64], path[RIPPLES_PATH_MAX], err[512] = "";
    if (make_tmpdir(t, dir))
        return;
    afile a;

    /* Parent directory missing: reported with the .part path and strerror. */
    join(path, dir, "nope/x.bin");
    CHECK(t, afile_open(&a, path, err, sizeof err) == -1);
    CHECK(t, strstr(err, "nope/x.bin.part") != NULL);
    CHECK(t, strstr(err, "No such file or directory") != NULL);
    afile_abort(&a); /* safe after a failed open */
    CHECK(t, afile_write(&a, "x", 1, err, sizeof err) == -1);

    /* The same through npy_write and png_write_heights. */
    double h[9] = {0};
    err[0] = '\0';
    CHECK(t, npy_write(path, h, 3, 3, err, sizeof err) == -1);
    CHECK(t, strstr(err, "nope/x.bin") != NULL);
    err[0] = '\0';
    CHECK(t, png_write_heights(path, h, 3, 3, NULL, err, sizeof err) == -1);
    CHECK(t, strstr(err, "nope/x.bin") != NULL);

    /* A target that is a directory (or a device, a pipe) is refused at the
     * open, before anything is written: the rename would replace it. */
    join(path, dir, "target");
    CHECK(t, fs_mkdir(path, err, sizeof err) == 0);
    CHECK(t, afile_open(&a, path, err, sizeof err) == -1);
    CHECK(t, strstr(err, "not a regular file") != NULL);
    join(path, dir, "target.part");
    CHECK(t, !fs_exists(path));

    /* Rename failure (the target became a directory after the open): error,
     * .part removed. */
    join(path, dir, "target2");
    CHECK(t, afile_open(&a, path, err, sizeof err) == 0);
    CHECK(t, afile_write(&a, "x", 1, err, sizeof err) == 0);
    CHECK(t, fs_mkdir(path, err, sizeof err) == 0);
    err[0] = '\0';
    CHECK(t, afile_commit(&a, err, sizeof err) == -1);
    CHECK(t, strstr(err, "cannot rename") != NULL);
    join(path, dir, "target2.part");
    CHECK(t, !fs_exists(path));

    /* A path too long for RIPPLES_PATH_MAX is refused, not truncated. */
    char longp[RIPPLES_PATH_MAX + 10];
    memset(longp, 'a', sizeof longp - 1);
    longp[sizeof longp - 1] = '\0';
    CHECK(t, afile_open(&a, longp, err, sizeof err) == -1);
    CHECK(t, fs_remove_tree(dir) == 0);
}

/* A write that fails mid-file (here EFBIG from RLIMIT_FSIZE, standing in for
 * ENOSPC) must be reported with the path and leave no file at all. */
static void test_afile_full_disk(test_ctx *t)
{
    char dir[64], path[RIPPLES_PATH_MAX], part[RIPPLES_PATH_MAX + 8], err[512] = "";
    if (make_tmpdir(t, dir))
        return;
    enum { N = 64 };
    double *h = calloc(N * N, sizeof *h);
    CHECK(t, h != NULL);
    if (!h)
        return;
    struct rlimit saved;

    join(path, dir, "final.npy");
    snprintf(part, sizeof part, "%s.part", path);
    limit_file_size(&saved, 4096);
    int rc = npy_write(path, h, N, N, err, sizeof err);
    restore_file_size(&saved);
    CHECK(t, rc == -1);
    CHECK(t, strstr(err, "final.npy.part: File too large") != NULL);
    CHECK(t, !fs_exists(path));
    CHECK(t, !fs_exists(part));

    for (int i = 0; i < N * N; i++) /* noise so the PNG does not compress away */
        h[i] = (double)((i * 2654435761u) % 1000u);
    join(path, dir, "frame.png");
    snprintf(part, sizeof part, "%s.part", path);
    png_frame_opts o = {0, 0, 8, 0, NULL, NULL};
    err[0] = '\0';
    limit_file_size(&saved, 4096);
    rc = png_write_heights(path, h, N, N, &o, err, sizeof err);
    restore_file_size(&saved);
    CHECK(t, rc == -1);
    CHECK(t, strstr(err, "frame.png.part: File too large") != NULL);
    CHECK(t, !fs_exists(path));
    CHECK(t, !fs_exists(part));
    free(h);
    CHECK(t, fs_remove_tree(dir) == 0);
}

static void test_fs_dirs(test_ctx *t)
{
    char dir[64], p[RIPPLES_PATH_MAX], err[512] = "";
    if (make_tmpdir(t, dir))
        return;
    join(p, dir, "a");
    CHECK(t, fs_mkdir(p, err, sizeof err) == 0);
    CHECK(t, fs_exists(p));
    CHECK(t, fs_mkdir(p, err, sizeof err) == 0); /* existing directory: fine */
    join(p, dir, "a/b");
    CHECK(t, fs_mkdir(p, err, sizeof err) == 0);
    join(p, dir, "a/b/f.txt");
    CHECK(t, write_bytes(p, "x", 1) == 0);
    err[0] = '\0';
    CHECK(t, fs_mkdir(p, err, sizeof err) == -1); /* exists, not a directory */
    CHECK(t, strstr(err, "f.txt") != NULL);
    join(p, dir, "no/such/dir");
    CHECK(t, fs_mkdir(p, err, sizeof err) == -1);
    CHECK(t, strstr(err, "No such file") != NULL);
    join(p, dir, "a");
    CHECK(t, fs_remove_tree(p) == 0);
    CHECK(t, !fs_exists(p));
    CHECK(t, fs_remove_tree(p) == -1);
    CHECK(t, fs_remove_tree(dir) == 0);
    CHECK(t, !fs_exists(dir));
}

/* ---- npy ---------------------------------------------------------------- */

static void test_npy_roundtrip(test_ctx *t)
{
    char dir[64], path[RIPPLES_PATH_MAX], err[512] = "";
    if (make_tmpdir(t, dir))
        return;
    enum { H = 5, W = 7 };
    double a[H * W];
    for (int i = 0; i < H * W; i++)
        a[i] = sin(i * 0.37) * 1e3 + i / 3.0;
    a[0] = -0.0;
    a[1] = DBL_TRUE_MIN;
    a[2] = DBL_MAX;
    a[3] = -DBL_MAX;
    a[4] = 1.0 / 3.0;
    join(path, dir, "a.npy");
    CHECK(t, npy_write(path, a, H, W, err, sizeof err) == 0);
    double *b = NULL;
    int h = 0, w = 0;
    CHECK(t, npy_read(path, &b, &h, &w, err, sizeof err) == 0);
    CHECK(t, h == H && w == W);
    CHECK(t, b && memcmp(a, b, sizeof a) == 0); /* bit-identical, -0.0 included */
    free(b);
    char part[RIPPLES_PATH_MAX + 8];
    snprintf(part, sizeof part, "%s.part", path);
    CHECK(t, !fs_exists(part));
    CHECK(t, fs_remove_tree(dir) == 0);
}

/* The header is numpy's: magic, v1.0, 64-byte aligned data, '\n' ending. */
static void test_npy_header_layout(test_ctx *t)
{
    char dir[64], path[RIPPLES_PATH_MAX], err[512] = "";
    if (make_tmpdir(t, dir))
        return;
    const int shapes[][2] = {{3, 3}, {5, 7}, {1000, 3}, {3, 65535}};
    for (size_t s = 0; s < sizeof shapes / sizeof *shapes; s++) {
        int H = shapes[s][0], W = shapes[s][1];
        double *a = calloc((size_t)H * (size_t)W, sizeof *a);
        CHECK(t, a != NULL);
        if (!a)
            continue;
        join(path, dir, "h.npy");
        CHECK(t, npy_write(path, a, H, W, err, sizeof err) == 0);
        free(a);
        unsigned char buf[256];
        long n = read_bytes(path, buf, sizeof buf);
        CHECK(t, n >= 64);
        if (n < 64)
            continue;
        CHECK(t, memcmp(buf, "\x93NUMPY\x01\x00", 8) == 0);
        size_t hlen = buf[8] | (size_t)buf[9] << 8;
        CHECK(t, (10 + hlen) % 64 == 0);
        CHECK(t, 10 + hlen <= (size_t)n && buf[10 + hlen - 1] == '\n');
        char want[96];
        snprintf(want, sizeof want,
                 "{'descr': '<f8', 'fortran_order': False, 'shape': (%d, %d), }", H, W);
        CHECK(t, memcmp(buf + 10, want, strlen(want)) == 0);
        FILE *f = fopen(path, "rb");
        CHECK(t, f && fseek(f, 0, SEEK_END) == 0 &&
                     ftell(f) == (long)(10 + hlen + (size_t)H * (size_t)W * 8));
        if (f)
            fclose(f);
    }
    CHECK(t, fs_remove_tree(dir) == 0);
}

/* Headers written by other tools: spacing, key order, quotes, v2.0, '<f4',
 * Python 2 "L" suffixes, no padding. */
static void test_npy_read_variants(test_ctx *t)
{
    char dir[64], path[RIPPLES_PATH_MAX], err[512] = "";
    if (make_tmpdir(t, dir))
        return;
    double d[12];
    float f4[12];
    for (int i = 0; i < 12; i++) {
        d[i] = i * 0.5 - 2.75;
        f4[i] = (float)d[i]; /* exact in binary32 */
    }
    static const struct {
        int major;
        const char *dict;
        int f32;
    } v[] = {
        {1, "{ 'shape' : ( 3 , 4 ) ,'fortran_order':False,  \"descr\" :'<f8' }", 0},
        {2, "{'descr': '<f8', 'fortran_order': False, 'shape': (3, 4), }", 0},
        {1, "{'descr': '<f4', 'fortran_order': False, 'shape': (3, 4), }", 1},
        {1, "{'descr':'<f8','fortran_order':False,'shape':(3L, 4L)}", 0},
        {2, "{\n'fortran_order': False,\n'descr': '<f4',\n'shape': (3,4,)\n}", 1},
    };
    unsigned char buf[512];
    for (size_t i = 0; i < sizeof v / sizeof *v; i++) {
        size_t n = build_npy(buf, v[i].major, v[i].dict, v[i].f32 ? (const void *)f4 : (const void *)d,
                             v[i].f32 ? sizeof f4 : sizeof d);
        join(path, dir, "v.npy");
        CHECK(t, write_bytes(path, buf, n) == 0);
        double *out = NULL;
        int H = 0, W = 0;
        err[0] = '\0';
        int rc = npy_read(path, &out, &H, &W, err, sizeof err);
        CHECK(t, rc == 0);
        if (rc != 0)
            fprintf(stderr, "  variant %zu: %s\n", i, err);
        CHECK(t, H == 3 && W == 4);
        CHECK(t, out && memcmp(out, d, sizeof d) == 0);
        free(out);
    }
    /* An unpadded header (numpy does not require the padding on read). */
    const char *dict = "{'descr': '<f8', 'fortran_order': False, 'shape': (3, 4)}";
    size_t dl = strlen(dict);
    memcpy(buf, "\x93NUMPY\x01\x00", 8);
    buf[8] = (unsigned char)dl;
    buf[9] = 0;
    memcpy(buf + 10, dict, dl);
    memcpy(buf + 10 + dl, d, sizeof d);
    CHECK(t, write_bytes(path, buf, 10 + dl + sizeof d) == 0);
    double *out = NULL;
    int H = 0, W = 0;
    CHECK(t, npy_read(path, &out, &H, &W, err, sizeof err) == 0);
    CHECK(t, out && H == 3 && W == 4 && memcmp(out, d, sizeof d) == 0);
    free(out);
    CHECK(t, fs_remove_tree(dir) == 0);
}

/* Each malformed input fails with -1 and a message that says why. */
static void test_npy_rejects(test_ctx *t)
{
    char dir[64];
    if (make_tmpdir(t, dir))
        return;
    double d[16];
    float f4[16];
    for (int i = 0; i < 16; i++)
        d[i] = f4[i] = (float)i;
    unsigned char buf[1024];
    size_t n;
    const char *ok = "{'descr': '<f8', 'fortran_order': False, 'shape': (3, 4), }";

    expect_reject(t, dir, "missing.npy", NULL, 0, "cannot open");
    expect_reject(t, dir, "empty.npy", "", 0, "not a .npy file");
    expect_reject(t, dir, "text.npy", "hello, world", 12, "not a .npy file");
    expect_reject(t, dir, "magic_only.npy", "\x93NUMPY", 6, "truncated");
    expect_reject(t, dir, "short_pre.npy", "\x93NUMPY\x01\x00\x10", 9, "truncated");

    /* Header length beyond the end of the file, v1 and v2 (4 GiB). */
    n = build_npy(buf, 1, ok, d, 12 * 8);
    buf[8] = 0xff;
    buf[9] = 0xff;
    expect_reject(t, dir, "hlen_v1.npy", buf, 100, "truncated");
    n = build_npy(buf, 2, ok, d, 12 * 8);
    memset(buf + 8, 0xff, 4);
    expect_reject(t, dir, "hlen_v2.npy", buf, n, "truncated");
    n = build_npy(buf, 1, ok, d, 12 * 8);
    expect_reject(t, dir, "cut_header.npy", buf, 40, "truncated");

    n = build_npy(buf, 1, ok, d, 12 * 8);
    buf[6] = 3;
    expect_reject(t, dir, "version.npy", buf, n, "version 3.0");

    /* dtypes: the message names the dtype found and asks for float64. */
    n = build_npy(buf, 1, "{'descr': '<i8', 'fortran_order': False, 'shape': (3, 4), }", d, 96);
    expect_reject(t, dir, "i8.npy", buf, n, "unsupported dtype '<i8'; need float64");
    n = build_npy(buf, 1, "{'descr': '>f8', 'fortran_order': False, 'shape': (3, 4), }", d, 96);
    expect_reject(t, dir, "be.npy", buf, n, "'>f8'");
    n = build_npy(buf, 1, "{'descr': '<f2', 'fortran_order': False, 'shape': (3, 4), }", d, 24);
    expect_reject(t, dir, "f2.npy", buf, n, "'<f2'");
    n = build_npy(buf, 1, "{'descr': [('a', '<f8')], 'fortran_order': False, 'shape': (3, 4), }", d, 96);
    expect_reject(t, dir, "record.npy", buf, n, "structured");

    n = build_npy(buf, 1, "{'descr': '<f8', 'fortran_order': True, 'shape': (3, 4), }", d, 96);
    expect_reject(t, dir, "fortran.npy", buf, n, "Fortran");

    /* ndim and shape range. */
    n = build_npy(buf, 1, "{'descr': '<f8', 'fortran_order': False, 'shape': (12,), }", d, 96);
    expect_reject(t, dir, "1d.npy", buf, n, "found a 1-D array");
    n = build_npy(buf, 1, "{'descr': '<f8', 'fortran_order': False, 'shape': (), }", d, 8);
    expect_reject(t, dir, "0d.npy", buf, n, "found a 0-D array");
    n = build_npy(buf, 1, "{'descr': '<f8', 'fortran_order': False, 'shape': (3, 3, 3), }", d, 0);
    expect_reject(t, dir, "3d.npy", buf, n, "found a 3-D array");
    n = build_npy(buf, 1, "{'descr': '<f8', 'fortran_order': False, 'shape': (2, 6), }", d, 96);
    expect_reject(t, dir, "small.npy", buf, n, "out of range");
    n = build_npy(buf, 1, "{'descr': '<f8', 'fortran_order': False, 'shape': (3, 65536), }", d, 96);
    expect_reject(t, dir, "wide.npy", buf, n, "out of range");
    n = build_npy(buf, 1,
                  "{'descr': '<f8', 'fortran_order': False, 'shape': (99999999999999999999999, 4), }",
                  d, 96);
    expect_reject(t, dir, "huge.npy", buf, n, "out of range");

    /* File size against shape. */
    n = build_npy(buf, 1, ok, d, 11 * 8);
    expect_reject(t, dir, "short_data.npy", buf, n, "truncated");
    n = build_npy(buf, 1, ok, d, 12 * 8 - 3);
    expect_reject(t, dir, "ragged.npy", buf, n, "truncated");
    n = build_npy(buf, 1, ok, d, 13 * 8);
    expect_reject(t, dir, "long_data.npy", buf, n, "does not match shape (3, 4)");
    n = build_npy(buf, 1, "{'descr': '<f4', 'fortran_order': False, 'shape': (3, 4), }", d, 12 * 8);
    expect_reject(t, dir, "f4_size.npy", buf, n, "does not match");

    /* Non-finite values, named by row and column. */
    double bad[12];
    memcpy(bad, d, sizeof bad);
    bad[1 * 4 + 2] = NAN;
    n = build_npy(buf, 1, ok, bad, sizeof bad);
    expect_reject(t, dir, "nan.npy", buf, n, "non-finite value (nan) at row 1, column 2");
    memcpy(bad, d, sizeof bad);
    bad[2 * 4 + 3] = -INFINITY;
    n = build_npy(buf, 1, ok, bad, sizeof bad);
    expect_reject(t, dir, "inf.npy", buf, n, "non-finite value (-inf) at row 2, column 3");
    float badf[12];
    memcpy(badf, f4, sizeof badf);
    badf[1] = INFINITY;
    n = build_npy(buf, 1, "{'descr': '<f4', 'fortran_order': False, 'shape': (3, 4), }", badf,
                  sizeof badf);
    expect_reject(t, dir, "inf_f4.npy", buf, n, "at row 0, column 1");

    /* Malformed dicts. */
    static const struct {
        const char *name, *dict, *needle;
    } m[] = {
        {"list.npy", "[1, 2, 3]", "not a dict"},
        {"no_shape.npy", "{'descr': '<f8', 'fortran_order': False}", "lacks the 'shape'"},
        {"no_descr.npy", "{'fortran_order': False, 'shape': (3, 4)}", "lacks the 'descr'"},
        {"empty_dict.npy", "{}", "lacks"},
        {"unterminated.npy", "{'descr': '<f8", "malformed"},
        {"unquoted.npy", "{descr: '<f8', 'fortran_order': False, 'shape': (3, 4)}", "quoted key"},
        {"extra_key.npy", "{'descr': '<f8', 'fortran_order': False, 'shape': (3, 4), 'x': 1}",
         "unexpected key 'x'"},
        {"bad_bool.npy", "{'descr': '<f8', 'fortran_order': Falsey, 'shape': (3, 4)}",
         "fortran_order"},
        {"bad_shape.npy", "{'descr': '<f8', 'fortran_order': False, 'shape': (3, x)}", "'shape'"},
        {"open_shape.npy", "{'descr': '<f8', 'fortran_order': False, 'shape': (3, 4", "'shape'"},
        {"neg_shape.npy", "{'descr': '<f8', 'fortran_order': False, 'shape': (-3, 4)}", "'shape'"},
        {"no_brace.npy", "{'descr': '<f8', 'fortran_order': False, 'shape': (3, 4)", "malformed"},
        {"no_colon.npy", "{'descr' '<f8', 'fortran_order': False, 'shape': (3, 4)}", "':'"},
        {"escape.npy", "{'descr': '<f\\8', 'fortran_order': False, 'shape': (3, 4)}", "descr"},
        {"long_descr.npy", "{'descr': '<f8xxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxx', "
                           "'fortran_order': False, 'shape': (3, 4)}", "descr"},
    };
    for (size_t i = 0; i < sizeof m / sizeof *m; i++) {
        n = build_npy(buf, 1, m[i].dict, d, 96);
        expect_reject(t, dir, m[i].name, buf, n, m[i].needle);
    }
    /* A NUL inside the header must not end parsing early or be skipped. */
    n = build_npy(buf, 1, ok, d, 96);
    buf[10 + 12] = '\0'; /* inside '<f8' */
    expect_reject(t, dir, "nul.npy", buf, n, "");
    CHECK(t, fs_remove_tree(dir) == 0);
}

/* ---- png ---------------------------------------------------------------- */

/* 1 if decoded pixel (x, y) of a w-wide RGB image equals viridis[idx]. */
static int pixel_is(const unsigned char *rgb, int w, int x, int y, int idx)
{
    return memcmp(rgb + ((size_t)y * (size_t)w + (size_t)x) * 3, viridis_rgb[idx], 3) == 0;
}

/* Known heights -> known colour indices, zoom replication and orientation
 * (row y = 0 at the top, x to the right). */
static void test_png_known_pixels(test_ctx *t)
{
    char dir[64], path[RIPPLES_PATH_MAX], err[512] = "";
    if (make_tmpdir(t, dir))
        return;
    enum { W = 4, H = 3, Z = 2 };
    /* vmin 1, vmax 3: index = (int)((v - 1) / 2 * 255 + 0.5), clamped. */
    const double h[H * W] = {
        1.0, 1.5, 2.0, 3.0,    /* 0, 63.75+.5, 127.5+.5, 255+.5 */
        0.0, 9.0, 1.4, 2.2,    /* clamped low, clamped high, 51.0+.5, 153.0+.5 */
        NAN, 1.1, 2.9, 1.02,   /* NaN, 12.75+.5, 242.25+.5, 2.55+.5 */
    };
    const int idx[H * W] = {0, 64, 128, 255, 0, 255, 51, 153, 0, 13, 242, 3};
    png_frame_opts o = {1.0, 3.0, Z, 0, NULL, NULL};
    join(path, dir, "known.png");
    CHECK(t, png_write_heights(path, h, W, H, &o, err, sizeof err) == 0);
    unsigned char *rgb = NULL;
    int w = 0, hh = 0;
    CHECK(t, png_read_rgb(path, &rgb, &w, &hh, err, sizeof err) == 0);
    CHECK(t, w == W * Z && hh == H * Z);
    if (rgb && w == W * Z && hh == H * Z) {
        int bad = 0;
        for (int py = 0; py < hh; py++)
            for (int px = 0; px < w; px++)
                bad += !pixel_is(rgb, w, px, py, idx[(py / Z) * W + px / Z]);
        CHECK(t, bad == 0);
        CHECK(t, pixel_is(rgb, w, 0, 0, 0));       /* h(x=0, y=0) top left */
        CHECK(t, pixel_is(rgb, w, w - 1, 0, 255)); /* h(x=3, y=0) top right */
        CHECK(t, pixel_is(rgb, w, 2, hh - 1, 13)); /* h(x=1, y=2) bottom */
    }
    free(rgb);
    CHECK(t, fs_remove_tree(dir) == 0);
}

static void test_png_text(test_ctx *t)
{
    char dir[64], path[RIPPLES_PATH_MAX], err[512] = "", v[128];
    if (make_tmpdir(t, dir))
        return;
    const char *keys[] = {"Software", "ripples.iter", "Comment"};
    const char *vals[] = {"ripples", "123456789", "a longer value, with spaces = and; punctuation"};
    double h[9] = {1, 2, 3, 4, 5, 6, 7, 8, 9};
    png_frame_opts o = {0, 0, 1, 3, keys, vals};
    join(path, dir, "text.png");
    CHECK(t, png_write_heights(path, h, 3, 3, &o, err, sizeof err) == 0);
    for (int i = 0; i < 3; i++) {
        CHECK(t, png_read_text(path, keys[i], v, sizeof v) == 0);
        CHECK(t, strcmp(v, vals[i]) == 0);
    }
    CHECK(t, png_read_text(path, "missing", v, sizeof v) == -1);
    CHECK(t, v[0] == '\0');
    CHECK(t, png_read_text(path, "Software", v, 4) == 0 && strcmp(v, "rip") == 0);
    join(path, dir, "nofile.png");
    CHECK(t, png_read_text(path, "Software", v, sizeof v) == -1);

    /* Invalid keys are refused up front and leave no file. */
    const char *badkeys[] = {""};
    png_frame_opts ob = {0, 0, 1, 1, badkeys, vals};
    join(path, dir, "badkey.png");
    CHECK(t, png_write_heights(path, h, 3, 3, &ob, err, sizeof err) == -1);
    CHECK(t, !fs_exists(path));
    CHECK(t, fs_remove_tree(dir) == 0);
}

/* vmin >= vmax: the frame's own finite min draws as viridis[0], max as [255]. */
static void test_png_autoscale(test_ctx *t)
{
    char dir[64], path[RIPPLES_PATH_MAX], err[512] = "";
    if (make_tmpdir(t, dir))
        return;
    enum { W = 5, H = 4 };
    double h[W * H];
    for (int i = 0; i < W * H; i++)
        h[i] = -2.0 + 7.0 * ((i * 7) % (W * H)) / (W * H - 1); /* -2 .. 5, shuffled */
    int imin = 0, imax = 0;
    for (int i = 0; i < W * H; i++) {
        imin = h[i] < h[imin] ? i : imin;
        imax = h[i] > h[imax] ? i : imax;
    }
    const png_frame_opts opts[] = {{0, 0, 1, 0, NULL, NULL}, {4, -4, 3, 0, NULL, NULL}};
    for (int k = 0; k < 2; k++) {
        join(path, dir, "auto.png");
        CHECK(t, png_write_heights(path, h, W, H, &opts[k], err, sizeof err) == 0);
        unsigned char *rgb = NULL;
        int w = 0, hh = 0, z = opts[k].zoom;
        CHECK(t, png_read_rgb(path, &rgb, &w, &hh, err, sizeof err) == 0);
        CHECK(t, rgb && w == W * z && hh == H * z);
        if (rgb && w == W * z) {
            CHECK(t, pixel_is(rgb, w, (imin % W) * z, (imin / W) * z, 0));
            CHECK(t, pixel_is(rgb, w, (imax % W) * z + z - 1, (imax / W) * z + z - 1, 255));
        }
        free(rgb);
    }

    /* Non-finite values do not stretch the scale; a flat field is index 0. */
    h[3] = INFINITY;
    h[4] = NAN;
    join(path, dir, "auto2.png");
    CHECK(t, png_write_heights(path, h, W, H, NULL, err, sizeof err) == 0);
    unsigned char *rgb = NULL;
    int w = 0, hh = 0;
    CHECK(t, png_read_rgb(path, &rgb, &w, &hh, err, sizeof err) == 0);
    if (rgb) {
        CHECK(t, pixel_is(rgb, w, 3, 0, 255)); /* +Inf */
        CHECK(t, pixel_is(rgb, w, 4, 0, 0));   /* NaN */
        if (imin != 3 && imin != 4)
            CHECK(t, pixel_is(rgb, w, imin % W, imin / W, 0));
    }
    free(rgb);
    for (int i = 0; i < W * H; i++)
        h[i] = 0.25;
    CHECK(t, png_write_heights(path, h, W, H, NULL, err, sizeof err) == 0);
    rgb = NULL;
    CHECK(t, png_read_rgb(path, &rgb, &w, &hh, err, sizeof err) == 0);
    if (rgb) {
        int bad = 0;
        for (int i = 0; i < w * hh; i++)
            bad += !pixel_is(rgb, w, i % w, i / w, 0);
        CHECK(t, bad == 0);
    }
    free(rgb);
    CHECK(t, fs_remove_tree(dir) == 0);
}

static void test_png_errors(test_ctx *t)
{
    char dir[64], path[RIPPLES_PATH_MAX], err[512] = "";
    if (make_tmpdir(t, dir))
        return;
    double h[9] = {0, 1, 2, 3, 4, 5, 6, 7, 8};
    png_frame_opts o = {0, 0, 0, 0, NULL, NULL};
    join(path, dir, "zoom0.png");
    CHECK(t, png_write_heights(path, h, 3, 3, &o, err, sizeof err) == -1);
    CHECK(t, err[0] != '\0');
    CHECK(t, !fs_exists(path));

    unsigned char *rgb = (unsigned char *)&rgb;
    int w, hh;
    err[0] = '\0';
    join(path, dir, "missing.png");
    CHECK(t, png_read_rgb(path, &rgb, &w, &hh, err, sizeof err) == -1);
    CHECK(t, rgb == NULL && strstr(err, "cannot open") != NULL);

    join(path, dir, "a.npy");
    CHECK(t, npy_write(path, h, 3, 3, err, sizeof err) == 0);
    err[0] = '\0';
    CHECK(t, png_read_rgb(path, &rgb, &w, &hh, err, sizeof err) == -1);
    CHECK(t, strstr(err, "not a PNG") != NULL);

    /* A truncated PNG: libpng's error comes back as -1, not a crash. */
    double big[64 * 64];
    for (int i = 0; i < 64 * 64; i++)
        big[i] = sin(i * 0.1);
    png_frame_opts oz = {0, 0, 2, 0, NULL, NULL};
    join(path, dir, "full.png");
    CHECK(t, png_write_heights(path, big, 64, 64, &oz, err, sizeof err) == 0);
    unsigned char *bytes = malloc(1 << 16);
    CHECK(t, bytes != NULL);
    if (!bytes)
        return;
    long n = read_bytes(path, bytes, 1 << 16);
    CHECK(t, n > 200);
    join(path, dir, "cut.png");
    CHECK(t, write_bytes(path, bytes, (size_t)(n > 0 ? n / 2 : 0)) == 0);
    free(bytes);
    err[0] = '\0';
    CHECK(t, png_read_rgb(path, &rgb, &w, &hh, err, sizeof err) == -1);
    CHECK(t, rgb == NULL && err[0] != '\0');
    char v[16];
    CHECK(t, png_read_text(path, "x", v, sizeof v) == -1);
    CHECK(t, fs_remove_tree(dir) == 0);
}

/* Shared takers that come and go never refuse each other: 4 processes take
 * and release a shared lock on one folder 3000 times each (a sole holder's
 * release takes the lock exclusive for a moment, which refused a taker in
 * between: GNU parallel's --job-index runs of one sweep failed so under
 * load); and an exclusive holder is still refused to a shared taker. */
static void test_lock_shared_churn(test_ctx *t)
{
    char dir[] = "/tmp/ripples_lock_XXXXXX";
    CHECK(t, mkdtemp(dir) != NULL);
    char target[sizeof dir + 8];
    snprintf(target, sizeof target, "%s/f", dir);
    enum { KIDS = 4, ROUNDS = 3000 };
    pid_t kid[KIDS];
    for (int k = 0; k < KIDS; k++) {
        kid[k] = fork();
        if (kid[k] == 0) {
            int refused = 0;
            for (int i = 0; i < ROUNDS; i++) {
                fs_lock l;
                char err[512];
                if (fs_lock_take(&l, target, 1, err, sizeof err) != 0)
                    refused++;
                else
                    fs_lock_release(&l);
            }
            _exit(refused > 255 ? 255 : refused);
        }
    }
    int refused = 0;
    for (int k = 0; k < KIDS; k++) {
        int st = 0;
        CHECK(t, kid[k] > 0 && waitpid(kid[k], &st, 0) == kid[k] && WIFEXITED(st));
        refused += WEXITSTATUS(st);
    }
    printf("     %d of %d shared takes refused\n", refused, KIDS * ROUNDS);
    CHECK(t, refused == 0);
    fs_lock ex, sh;
    char err[512] = "";
    CHECK(t, fs_lock_take(&ex, target, 0, err, sizeof err) == 0);
    CHECK(t, fs_lock_take(&sh, target, 1, err, sizeof err) == -1 && strstr(err, "in use"));
    fs_lock_release(&ex);
    CHECK(t, fs_remove_tree(dir) == 0);
}

static const test_case cases[] = {
    {"afile_commit", test_afile_commit},
    {"afile_abort", test_afile_abort},
    {"afile_errors", test_afile_errors},
    {"afile_full_disk", test_afile_full_disk},
    {"fs_dirs", test_fs_dirs},
    {"npy_roundtrip", test_npy_roundtrip},
    {"npy_header_layout", test_npy_header_layout},
    {"npy_read_variants", test_npy_read_variants},
    {"npy_rejects", test_npy_rejects},
    {"png_known_pixels", test_png_known_pixels},
    {"png_text", test_png_text},
    {"png_autoscale", test_png_autoscale},
    {"png_errors", test_png_errors},
    {"lock_shared_churn", test_lock_shared_churn},
};

int main(int argc, char **argv)
{
    return test_run_all(cases, sizeof cases / sizeof *cases, argc > 1 ? argv[1] : NULL);
}
