/* npy.c - NumPy .npy v1.0 writer and v1.0/v2.0 reader for 2-D float arrays.
 *
 * Byte order: the array bytes are copied to and from memory unchanged, which
 * is only right because the host is little-endian like the '<f8' / '<f4'
 * data; the #error below stops a build on a big-endian machine instead of
 * silently producing byte-swapped heights.
 */
#ifndef _POSIX_C_SOURCE
#define _POSIX_C_SOURCE 200809L /* fileno, fstat */
#endif

#include "npy.h"

#include <errno.h>
#include <math.h>
#include <stdarg.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>

#include "fsutil.h"

#if defined(__BYTE_ORDER__) && __BYTE_ORDER__ != __ORDER_LITTLE_ENDIAN__
#error "npy.c copies array bytes unchanged and so needs a little-endian host"
#endif

/* The lattice sizes the engine accepts: below 3 a periodic nearest-neighbour
 * stencil would see the same site twice; the upper bound keeps H*W < 2^32. */
#define NPY_DIM_MIN 3
#define NPY_DIM_MAX 65535
/* A genuine header for a 2-D array is under 200 bytes; the cap keeps a
 * corrupted v2.0 length (up to 4 GiB) from turning into a huge malloc. */
#define NPY_HEADER_MAX 65536
#define NPY_MAX_NDIM 32 /* numpy's own limit; larger ndim is rejected anyway */

static const unsigned char npy_magic[6] = {0x93, 'N', 'U', 'M', 'P', 'Y'};

/* Contract in npy.h.  The dict is written in the exact form numpy.save uses
 * (key order, trailing ", ") so files are byte-identical to numpy's own,
 * which makes diffs against Python-made reference files meaningful. */
size_t npy_write_header(unsigned char *hdr, size_t cap, const char *shape)
{
    /* magic(6) version(2) length(2) dict, padded with spaces to a multiple
     * of 64 and ended by '\n' */
    if (cap < 10)
        return 0;
    int n = snprintf((char *)hdr + 10, cap - 10,
                     "{'descr': '<f8', 'fortran_order': False, 'shape': %s, }", shape);
    size_t total = ((size_t)10 + (size_t)n + 1 + 63) / 64 * 64;
    if (n < 0 || total > cap || total - 10 > 0xffff)
        return 0;
    memset(hdr + 10 + n, ' ', total - 10 - (size_t)n - 1);
    hdr[total - 1] = '\n';
    memcpy(hdr, npy_magic, sizeof npy_magic);
    hdr[6] = 1; /* version 1.0: a 16-bit header length is plenty */
    hdr[7] = 0;
    hdr[8] = (unsigned char)((total - 10) & 0xff);
    hdr[9] = (unsigned char)((total - 10) >> 8);
    return total;
}

int npy_write(const char *path, const double *data, int H, int W, char *err, size_t errlen)
{
    if (H < 1 || W < 1 || (size_t)H > SIZE_MAX / sizeof(double) / (size_t)W) {
        fs_set_err(err, errlen, "cannot write %s: invalid shape (%d, %d)", path, H, W);
        return -1;
    }
    /* the dict is at most ~85 bytes, so 128 total */
    unsigned char hdr[192];
    char shape[64];
    snprintf(shape, sizeof shape, "(%d, %d)", H, W);
    const size_t total = npy_write_header(hdr, sizeof hdr, shape);
    if (total == 0) { /* cannot happen for int H, W */
        fs_set_err(err, errlen, "cannot write %s: header does not fit", path);
        return -1;
    }

    afile a;
    if (afile_open(&a, path, err, errlen) != 0)
        return -1;
    if (afile_write(&a, hdr, total, err, errlen) != 0 ||
        afile_write(&a, data, (size_t)H * (size_t)W * sizeof(double), err, errlen) != 0) {
        afile_abort(&a);
        return -1;
    }
    return afile_commit(&a, err, errlen);
}

/* ---- header dict parsing ------------------------------------------------
 * The header is a Python literal.  Rather than pattern-match numpy's exact
 * spelling, this is a tiny bounds-checked tokenizer over [p, end): other
 * writers (older numpy, Julia, hand-made files) vary spacing, key order,
 * quotes and the Python 2 "3L" suffix.  The buffer need not be NUL-ended. */

typedef struct {
    const char *p, *end;
} cursor;

typedef struct {
    char descr[32];
    int fortran_order;
    int ndim;
    long long dims[NPY_MAX_NDIM];
} npy_header;

/* Skips Python whitespace. */
static void skip_ws(cursor *c)
{
    while (c->p < c->end && (*c->p == ' ' || *c->p == '\t' || *c->p == '\n' || *c->p == '\r'))
        c->p++;
}

/* Consumes ch after optional whitespace; 1 if it was there, else 0. */
static int eat(cursor *c, char ch)
{
    skip_ws(c);
    if (c->p < c->end && *c->p == ch) {
        c->p++;
        return 1;
    }
    return 0;
}

/* Consumes the identifier w (True, False) if it is next and whole. */
static int eat_word(cursor *c, const char *w)
{
    skip_ws(c);
    size_t n = strlen(w);
    if ((size_t)(c->end - c->p) < n || memcmp(c->p, w, n) != 0)
        return 0;
    const char *q = c->p + n;
    if (q < c->end && (*q == '_' || (*q >= 'a' && *q <= 'z') || (*q >= 'A' && *q <= 'Z') ||
                       (*q >= '0' && *q <= '9')))
        return 0;
    c->p = q;
    return 1;
}

/* Reads a '...' or "..." string into out (NUL-ended).  Returns 0, or -1 if
 * it is missing, unterminated, has escapes (never needed for these keys or
 * dtypes) or does not fit out. */
static int parse_str(cursor *c, char *out, size_t n)
{
    skip_ws(c);
    if (c->p >= c->end || (*c->p != '\'' && *c->p != '"'))
        return -1;
    char q = *c->p++;
    size_t k = 0;
    while (c->p < c->end && *c->p != q) {
        if (*c->p == '\\' || k + 1 >= n)
            return -1;
        out[k++] = *c->p++;
    }
    if (c->p >= c->end)
        return -1;
    c->p++;
    out[k] = '\0';
    return 0;
}

/* Reads a tuple of non-negative integers such as "(3, 4)", "(3,4,)", "()",
 * "(5,)" or "(3L, 4L)".  Stores up to NPY_MAX_NDIM dims but counts them all,
 * so a 40-D shape is reported as 40-D.  Values saturate instead of
 * overflowing; the caller's range check then rejects them. */
static int parse_shape(cursor *c, npy_header *h)
{
    if (!eat(c, '('))
        return -1;
    int nd = 0;
    while (!eat(c, ')')) {
        skip_ws(c);
        if (c->p >= c->end || *c->p < '0' || *c->p > '9')
            return -1;
        long long v = 0;
        while (c->p < c->end && *c->p >= '0' && *c->p <= '9') {
            if (v < 1000000000000LL)
                v = v * 10 + (*c->p - '0');
            c->p++;
        }
        if (c->p < c->end && (*c->p == 'L' || *c->p == 'l'))
            c->p++;
        if (nd < NPY_MAX_NDIM)
            h->dims[nd] = v;
        if (nd < 1000000)
            nd++;
        if (!eat(c, ',')) {
            if (!eat(c, ')'))
                return -1;
            break;
        }
    }
    h->ndim = nd;
    return 0;
}

/* Parses the header dict text [s, s+n) into h.  Returns 0, or -1 with a
 * short reason in msg.  Unknown keys are refused, as numpy itself does,
 * because they mean a format this reader does not understand. */
static int parse_header(const char *s, size_t n, npy_header *h, char *msg, size_t msglen)
{
    cursor c = {s, s + n};
    int have_descr = 0, have_fortran = 0, have_shape = 0;
    if (!eat(&c, '{')) {
        fs_set_err(msg, msglen, "header is not a dict");
        return -1;
    }
    while (!eat(&c, '}')) {
        char key[32];
        if (parse_str(&c, key, sizeof key) != 0) {
            fs_set_err(msg, msglen, "expected a quoted key or '}' at header offset %td", c.p - s);
            return -1;
        }
        if (!eat(&c, ':')) {
            fs_set_err(msg, msglen, "expected ':' after key '%s'", key);
            return -1;
        }
        if (strcmp(key, "descr") == 0) {
            skip_ws(&c);
            if (c.p < c.end && *c.p == '[') {
                fs_set_err(msg, msglen, "unsupported dtype: a structured (record) dtype; need float64 '<f8'");
                return -1;
            }
            if (parse_str(&c, h->descr, sizeof h->descr) != 0) {
                fs_set_err(msg, msglen, "bad 'descr' value");
                return -1;
            }
            have_descr = 1;
        } else if (strcmp(key, "fortran_order") == 0) {
            if (eat_word(&c, "True"))
                h->fortran_order = 1;
            else if (eat_word(&c, "False"))
                h->fortran_order = 0;
            else {
                fs_set_err(msg, msglen, "'fortran_order' is neither True nor False");
                return -1;
            }
            have_fortran = 1;
        } else if (strcmp(key, "shape") == 0) {
            if (parse_shape(&c, h) != 0) {
                fs_set_err(msg, msglen, "'shape' is not a tuple of integers");
                return -1;
            }
            have_shape = 1;
        } else {
            fs_set_err(msg, msglen, "unexpected key '%s'", key);
            return -1;
        }
        if (!eat(&c, ',')) {
            if (!eat(&c, '}')) {
                fs_set_err(msg, msglen, "expected ',' or '}' at header offset %td", c.p - s);
                return -1;
            }
            break;
        }
    }
    if (!have_descr || !have_fortran || !have_shape) {
        fs_set_err(msg, msglen, "header lacks the '%s' key",
                !have_descr ? "descr" : !have_fortran ? "fortran_order" : "shape");
        return -1;
    }
    return 0;
}

/* Contract in npy.h.  Every length taken from the file is checked against
 * the real file size (fstat) before it is used, and the array is read with
 * fread counts checked, so a lying header can only produce an error. */
int npy_read(const char *path, double **data, int *H, int *W, char *err, size_t errlen)
{
    *data = NULL;
    char *hdr = NULL;
    double *d = NULL;
    char msg[160];

    errno = 0;
    FILE *f = fopen(path, "rb");
    if (!f) {
        fs_set_err(err, errlen, "cannot open %s: %s", path, errno ? strerror(errno) : "unknown error");
        return -1;
    }
    struct stat st;
    if (fstat(fileno(f), &st) != 0 || !S_ISREG(st.st_mode)) {
        fs_set_err(err, errlen, "cannot read %s: not a regular file", path);
        goto fail;
    }
    uint64_t fsize = (uint64_t)st.st_size;

    /* Preamble: magic, version, then a 2-byte (v1) or 4-byte (v2) LE length. */
    unsigned char pre[12];
    size_t got = fread(pre, 1, sizeof pre, f);
    if (got < sizeof npy_magic || memcmp(pre, npy_magic, sizeof npy_magic) != 0) {
        fs_set_err(err, errlen, "cannot read %s: not a .npy file (missing \\x93NUMPY magic)", path);
        goto fail;
    }
    size_t hstart;
    uint64_t hlen;
    if (got >= 8 && pre[6] == 1) {
        hstart = 10;
        hlen = (uint64_t)pre[8] | (uint64_t)pre[9] << 8;
    } else if (got >= 8 && pre[6] == 2) {
        hstart = 12;
        hlen = (uint64_t)pre[8] | (uint64_t)pre[9] << 8 | (uint64_t)pre[10] << 16 |
               (uint64_t)pre[11] << 24;
    } else if (got >= 8) {
        fs_set_err(err, errlen, "cannot read %s: unsupported .npy version %d.%d (need 1.0 or 2.0)",
                path, pre[6], pre[7]);
        goto fail;
    } else {
        hstart = 8;
        hlen = 0;
    }
    if (got < hstart) {
        fs_set_err(err, errlen, "cannot read %s: truncated file (%zu bytes, no complete .npy preamble)",
                path, got);
        goto fail;
    }
    if (hlen > fsize - hstart) { /* fsize >= got >= hstart: no wrap-around */
        fs_set_err(err, errlen,
                "cannot read %s: truncated file (header length %llu but only %llu bytes follow)",
                path, (unsigned long long)hlen, (unsigned long long)(fsize - hstart));
        goto fail;
    }
    if (hlen > NPY_HEADER_MAX) {
        fs_set_err(err, errlen, "cannot read %s: .npy header of %llu bytes is implausibly long",
                path, (unsigned long long)hlen);
        goto fail;
    }
    hdr = malloc((size_t)hlen + 1);
    if (!hdr || fseek(f, (long)hstart, SEEK_SET) != 0 || fread(hdr, 1, (size_t)hlen, f) != hlen) {
        fs_set_err(err, errlen, "cannot read %s: %s", path, hdr ? "truncated file" : "out of memory");
        goto fail;
    }
    npy_header h = {.ndim = 0};
    if (parse_header(hdr, (size_t)hlen, &h, msg, sizeof msg) != 0) {
        fs_set_err(err, errlen, "cannot read %s: malformed .npy header: %s", path, msg);
        goto fail;
    }

    size_t itemsize = strcmp(h.descr, "<f8") == 0 ? 8 : strcmp(h.descr, "<f4") == 0 ? 4 : 0;
    if (!itemsize) {
        fs_set_err(err, errlen,
                "cannot read %s: unsupported dtype '%s'; need float64 ('<f8', or '<f4' which is "
                "converted); use a.astype('<f8')", path, h.descr);
        goto fail;
    }
    if (h.fortran_order) {
        fs_set_err(err, errlen,
                "cannot read %s: Fortran-order arrays are not supported; save "
                "np.ascontiguousarray(a) instead", path);
        goto fail;
    }
    if (h.ndim != 2) {
        fs_set_err(err, errlen, "cannot read %s: expected a 2-D array (H, W), found a %d-D array",
                path, h.ndim);
        goto fail;
    }
    if (h.dims[0] < NPY_DIM_MIN || h.dims[0] > NPY_DIM_MAX || h.dims[1] < NPY_DIM_MIN ||
        h.dims[1] > NPY_DIM_MAX) {
        fs_set_err(err, errlen, "cannot read %s: shape (%lld, %lld) out of range; H and W must be in [%d, %d]",
                path, h.dims[0], h.dims[1], NPY_DIM_MIN, NPY_DIM_MAX);
        goto fail;
    }
    int hh = (int)h.dims[0], ww = (int)h.dims[1];
    uint64_t count = (uint64_t)hh * (uint64_t)ww; /* < 2^32: no overflow below */
    uint64_t need = hstart + hlen + count * itemsize;
    if (fsize < need) {
        fs_set_err(err, errlen,
                "cannot read %s: truncated file (shape (%d, %d) needs %llu data bytes, %llu present)",
                path, hh, ww, (unsigned long long)(count * itemsize),
                (unsigned long long)(fsize - hstart - hlen));
        goto fail;
    }
    if (fsize > need) {
        fs_set_err(err, errlen,
                "cannot read %s: file size %llu does not match shape (%d, %d) of '%s' (expected %llu bytes)",
                path, (unsigned long long)fsize, hh, ww, h.descr, (unsigned long long)need);
        goto fail;
    }
    if (count > SIZE_MAX / sizeof(double) || !(d = malloc((size_t)count * sizeof(double)))) {
        fs_set_err(err, errlen, "cannot read %s: out of memory for shape (%d, %d)", path, hh, ww);
        goto fail;
    }

    /* fread counts are checked again: the file may shrink while we read. */
    if (itemsize == 8) {
        if (fread(d, sizeof(double), (size_t)count, f) != count) {
            fs_set_err(err, errlen, "cannot read %s: truncated file", path);
            goto fail;
        }
    } else {
        float buf[4096]; /* '<f4' is IEEE binary32 LE, i.e. this host's float */
        for (size_t i = 0; i < count;) {
            size_t k = count - i < 4096 ? (size_t)(count - i) : 4096;
            if (fread(buf, sizeof(float), k, f) != k) {
                fs_set_err(err, errlen, "cannot read %s: truncated file", path);
                goto fail;
            }
            for (size_t j = 0; j < k; j++)
                d[i + j] = buf[j];
            i += k;
        }
    }
    /* NaN/Inf would poison every later slope and flux, so refuse them here
     * where the position can still be named. */
    for (size_t i = 0; i < count; i++) {
        if (!isfinite(d[i])) {
            fs_set_err(err, errlen, "cannot read %s: contains non-finite value (%g) at row %zu, column %zu",
                    path, d[i], i / (size_t)ww, i % (size_t)ww);
            goto fail;
        }
    }
    free(hdr);
    fclose(f);
    *data = d;
    *H = hh;
    *W = ww;
    return 0;

fail:
    free(hdr);
    free(d);
    fclose(f);
    return -1;
}
