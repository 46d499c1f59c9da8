/* png_out.c - viridis PNG frames of a height field, and PNG readers (libpng).
 *
 * libpng reports errors by longjmp.  Each setjmp sits in a small helper
 * (encode, decode_rgb, scan_text) whose caller owns every resource through a
 * struct, so nothing that must be freed is a local of a function that
 * setjmp returns into twice (C11 7.13.2.1 leaves such locals indeterminate).
 */
#include "png_out.h"

#include <errno.h>
#include <math.h>
#include <png.h>
#include <setjmp.h>
#include <stdarg.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <zlib.h>

#ifdef __SSE2__
#include <emmintrin.h>
#endif

#include "adler32.h"
#include "colormap.h"
#include "fsutil.h"

/* libpng's own default limit for readers; frames larger than this could be
 * written but not read back by stock libpng, so they are refused. */
#define PNG_OUT_MAX_SIDE 1000000

/* The zlib stream of an image's IDAT chunks, built in memory: a growing
 * byte buffer and the bit writer of the hand-made deflate blocks. */
typedef struct {
    unsigned char *p;
    size_t n, cap;
    uint64_t bits; /* pending bits, LSB first (RFC 1951, 3.1.1) */
    int nbits;
} zbuf;

/* Per-call state shared with libpng's callbacks (no global state). */
typedef struct {
    afile *a;      /* writer only: where on_write sends the bytes */
    FILE *f;       /* readers only */
    int io_failed; /* msg already holds afile's "cannot write <path>: ..." */
    char msg[256];
    unsigned char *rgb; /* reader buffers, owned here so the caller frees them */
    png_bytep *rows;
    png_bytep scratch;
    int w, h;
    zbuf zb;        /* writer only: the IDAT stream (zlib_rows) */
    unsigned char *line; /* one filtered row */
} png_ctx;

/* libpng error callback: keeps the message and unwinds to the setjmp. */
static void on_error(png_structp png, png_const_charp m)
{
    png_ctx *c = png_get_error_ptr(png);
    if (!c->io_failed)
        snprintf(c->msg, sizeof c->msg, "libpng: %s", m);
    png_longjmp(png, 1);
}

/* libpng warnings (e.g. a bad iCCP profile in someone else's PNG) are not
 * errors for us and must not spam the simulator's stderr. */
static void on_warning(png_structp png, png_const_charp m)
{
    (void)png;
    (void)m;
}

/* Routes libpng's output through afile so a full disk is reported with the
 * path and strerror like every other output file. */
static void on_write(png_structp png, png_bytep buf, size_t n)
{
    png_ctx *c = png_get_io_ptr(png);
    if (afile_write(c->a, buf, n, c->msg, sizeof c->msg) != 0) {
        c->io_failed = 1;
        png_error(png, "write failed");
    }
}

/* afile_commit flushes; flushing mid-stream would only cost time. */
static void on_flush(png_structp png)
{
    (void)png;
}

/* Contract in png_out.h.  Inputs are validated before any file is created,
 * so a bad call never leaves even a .part file. */
int png_write_heights(const char *path, const double *dense, int W, int H,
                      const png_frame_opts *o, char *err, size_t errlen)
{
    const png_frame_opts defaults = {0.0, 0.0, 1, 0, NULL, NULL};
    if (!o)
        o = &defaults;
    if (W < 1 || H < 1 || o->zoom < 1 || (long long)W * o->zoom > PNG_OUT_MAX_SIDE ||
        (long long)H * o->zoom > PNG_OUT_MAX_SIDE) {
        fs_set_err(err, errlen, "cannot write %s: invalid frame size %d x %d at zoom %d", path, W, H,
                o->zoom);
        return -1;
    }
    double vmin = o->vmin, vmax = o->vmax;
    colour_range(dense, (size_t)W * (size_t)H, &vmin, &vmax);
    const int iw = W * o->zoom, ih = H * o->zoom;
    unsigned char *rgb = malloc((size_t)iw * (size_t)ih * 3);
    if (!rgb) {
        fs_set_err(err, errlen, "cannot write %s: out of memory", path);
        return -1;
    }
    const double range = vmax - vmin;
    for (int y = 0; y < H; y++) {
        unsigned char *p = rgb + (size_t)y * o->zoom * (size_t)iw * 3;
        for (int x = 0; x < W; x++) {
            const unsigned char *c = viridis_rgb[colour_index(dense[(size_t)y * W + x], vmin, range)];
            for (int z = 0; z < o->zoom; z++, p += 3)
                memcpy(p, c, 3);
        }
        for (int z = 1; z < o->zoom; z++)  /* replicate the row zoom times */
            memcpy(rgb + ((size_t)y * o->zoom + z) * (size_t)iw * 3,
                   rgb + (size_t)y * o->zoom * (size_t)iw * 3, (size_t)iw * 3);
    }
    const int rc = png_write_rgb_file(path, rgb, iw, ih, o->ntext, o->text_keys, o->text_values,
                                      err, errlen);
    free(rgb);
    return rc;
}

/* Opens path and checks the PNG signature, then creates the read structs.
 * Returns 0, or -1 with ctx->msg set (everything it made is released). */
static int open_reader(const char *path, png_ctx *ctx, png_structp *png, png_infop *info)
{
    unsigned char sig[8];
    ctx->f = fopen(path, "rb");
    if (!ctx->f) {
        snprintf(ctx->msg, sizeof ctx->msg, "cannot open %s: %s", path, strerror(errno));
        return -1;
    }
    if (fread(sig, 1, sizeof sig, ctx->f) != sizeof sig || png_sig_cmp(sig, 0, sizeof sig) != 0) {
        snprintf(ctx->msg, sizeof ctx->msg, "cannot read %s: not a PNG file", path);
        fclose(ctx->f);
        return -1;
    }
    *png = png_create_read_struct(PNG_LIBPNG_VER_STRING, ctx, on_error, on_warning);
    *info = *png ? png_create_info_struct(*png) : NULL;
    if (!*png || !*info) {
        png_destroy_read_struct(png, info, NULL);
        snprintf(ctx->msg, sizeof ctx->msg, "cannot read %s: out of memory", path);
        fclose(ctx->f);
        return -1;
    }
    png_init_io(*png, ctx->f);
    png_set_sig_bytes(*png, sizeof sig);
    return 0;
}

/* Decodes the image into ctx->rgb (W*H*3) with ctx->w, ctx->h; returns 0, or
 * -1 after a libpng error.  Buffers live in ctx so the caller frees them
 * whichever way this returns. */
static int decode_rgb(png_structp png, png_infop info, png_ctx *ctx)
{
    if (setjmp(png_jmpbuf(png)))
        return -1;
    png_read_info(png, info);
    /* Normalise every colour type / bit depth to 8-bit RGB. */
    png_set_expand(png);
    png_set_strip_16(png);
    png_set_strip_alpha(png);
    png_set_gray_to_rgb(png);
    png_set_interlace_handling(png);
    png_read_update_info(png, info);
    png_uint_32 w = png_get_image_width(png, info), h = png_get_image_height(png, info);
    if (png_get_rowbytes(png, info) != (size_t)w * 3)
        png_error(png, "unexpected row layout after conversion to RGB");
    if (w == 0 || h == 0 || (size_t)w * 3 > SIZE_MAX / h)
        png_error(png, "image too large");
    ctx->rgb = malloc((size_t)w * h * 3);
    ctx->rows = malloc((size_t)h * sizeof *ctx->rows);
    if (!ctx->rgb || !ctx->rows)
        png_error(png, "out of memory");
    for (png_uint_32 y = 0; y < h; y++)
        ctx->rows[y] = ctx->rgb + (size_t)y * w * 3;
    png_read_image(png, ctx->rows);
    png_read_end(png, NULL);
    ctx->w = (int)w; /* <= libpng's user limit of 1e6, so fits an int */
    ctx->h = (int)h;
    return 0;
}

/* Contract in png_out.h. */
int png_read_rgb(const char *path, unsigned char **rgb, int *W, int *H, char *err, size_t errlen)
{
    *rgb = NULL;
    png_ctx ctx = {.a = NULL};
    png_structp png;
    png_infop info;
    if (open_reader(path, &ctx, &png, &info) != 0) {
        fs_set_err(err, errlen, "%s", ctx.msg);
        return -1;
    }
    int rc = decode_rgb(png, info, &ctx);
    png_destroy_read_struct(&png, &info, NULL);
    fclose(ctx.f);
    free(ctx.rows);
    if (rc != 0) {
        free(ctx.rgb);
        fs_set_err(err, errlen, "cannot read %s: %s", path, ctx.msg);
        return -1;
    }
    *rgb = ctx.rgb;
    *W = ctx.w;
    *H = ctx.h;
    return 0;
}

/* Copies the value of text chunk key from info into value; 1 if found. */
static int find_text(png_structp png, png_infop info, const char *key, char *value, size_t n)
{
    png_textp t;
    int num = 0;
    if (png_get_text(png, info, &t, &num) <= 0)
        return 0;
    for (int i = 0; i < num; i++) {
        if (t[i].key && strcmp(t[i].key, key) == 0) {
            if (n > 0) {
                size_t len = t[i].text ? strlen(t[i].text) : 0;
                if (len > n - 1)
                    len = n - 1;
                if (len)
                    memcpy(value, t[i].text, len);
                value[len] = '\0';
            }
            return 1;
        }
    }
    return 0;
}

/* Looks for key before the image data, and only if absent decodes the rows
 * (into one scratch row) to reach text chunks stored after them.  Returns 1
 * found, 0 absent, -1 after a libpng error. */
static int scan_text(png_structp png, png_infop info, png_infop end, png_ctx *ctx,
                     const char *key, char *value, size_t n)
{
    if (setjmp(png_jmpbuf(png)))
        return -1;
    png_read_info(png, info);
    if (find_text(png, info, key, value, n))
        return 1;
    int passes = png_set_interlace_handling(png);
    png_read_update_info(png, info);
    ctx->scratch = malloc(png_get_rowbytes(png, info));
    if (!ctx->scratch)
        png_error(png, "out of memory");
    png_uint_32 h = png_get_image_height(png, info);
    for (int p = 0; p < passes; p++)
        for (png_uint_32 y = 0; y < h; y++)
            png_read_row(png, ctx->scratch, NULL);
    png_read_end(png, end);
    return find_text(png, end, key, value, n);
}

/* Contract in png_out.h. */
int png_read_text(const char *path, const char *key, char *value, size_t n)
{
    if (n > 0)
        value[0] = '\0';
    png_ctx ctx = {.a = NULL};
    png_structp png;
    png_infop info;
    if (open_reader(path, &ctx, &png, &info) != 0)
        return -1;
    png_infop end = png_create_info_struct(png);
    int rc = end ? scan_text(png, info, end, &ctx, key, value, n) : -1;
    png_destroy_read_struct(&png, &info, end ? &end : NULL);
    fclose(ctx.f);
    free(ctx.scratch);
    return rc == 1 ? 0 : -1;
}

/* Makes room for at least need more bytes; 0, or -1 out of memory. */
static int zb_reserve(zbuf *b, size_t need)
{
    if (b->cap - b->n >= need)
        return 0;
    size_t cap = b->cap ? b->cap : 1 << 16;
    while (cap - b->n < need) {
        if (cap > SIZE_MAX / 2)
            return -1;
        cap *= 2;
    }
    unsigned char *q = realloc(b->p, cap);
    if (!q)
        return -1;
    b->p = q;
    b->cap = cap;
    return 0;
}

/* Appends the n low bits of v (n <= 32), LSB first; the caller reserved
 * room.  Huffman codes go in bit-reversed (huff_rev).  Whole 32-bit words
 * leave the buffer; zb_align writes the rest. */
static inline void zb_bits(zbuf *b, uint32_t v, int n)
{
    b->bits |= (uint64_t)v << b->nbits;
    b->nbits += n;
    if (b->nbits >= 32) {
#if defined(__BYTE_ORDER__) && __BYTE_ORDER__ == __ORDER_LITTLE_ENDIAN__
        const uint32_t w = (uint32_t)b->bits; /* its bytes low first, as below */
        memcpy(b->p + b->n, &w, 4);
        b->n += 4;
#else
        for (int i = 0; i < 4; i++)
            b->p[b->n++] = (unsigned char)(b->bits >> (8 * i));
#endif
        b->bits >>= 32;
        b->nbits -= 32;
    }
}

/* Pads the pending bits to a whole byte and writes them out. */
static void zb_align(zbuf *b)
{
    for (; b->nbits > 0; b->nbits -= b->nbits < 8 ? b->nbits : 8) {
        b->p[b->n++] = (unsigned char)b->bits;
        b->bits >>= 8;
    }
    b->bits = 0;
    b->nbits = 0;
}

/* code's n bits in reverse order: deflate sends Huffman codes MSB first. */
static uint32_t huff_rev(uint32_t code, int n)
{
    uint32_t r = 0;
    for (int i = 0; i < n; i++)
        r |= ((code >> i) & 1u) << (n - 1 - i);
    return r;
}

/* The fixed Huffman code of RFC 1951, 3.2.6, bit-reversed for zb_bits: the
 * literal/length symbols 0..285, and for each match length 3..258 the whole
 * of it (length code, extra bits, distance code) at distance 1 (run: the
 * byte before, repeated) and at distance 3 (rep: the pixel before). */
typedef struct {
    uint16_t code[286];
    uint8_t len[286];
    uint32_t run[259], rep[259];
    uint8_t run_len[259], rep_len[259];
} fixed_code;

static void fixed_code_init(fixed_code *fc)
{
    static const int base[29] = {3,  4,  5,  6,  7,  8,  9,  10, 11,  13,  15,  17,  19,  23, 27,
                                 31, 35, 43, 51, 59, 67, 83, 99, 115, 131, 163, 195, 227, 258};
    static const int extra[29] = {0, 0, 0, 0, 0, 0, 0, 0, 1, 1, 1, 1, 2, 2, 2,
                                  2, 3, 3, 3, 3, 4, 4, 4, 4, 5, 5, 5, 5, 0};
    for (int s = 0; s < 286; s++) {
        const int n = s < 144 ? 8 : s < 256 ? 9 : s < 280 ? 7 : 8;
        const uint32_t c = s < 144   ? 0x30u + (uint32_t)s
                           : s < 256 ? 0x190u + (uint32_t)(s - 144)
                           : s < 280 ? (uint32_t)(s - 256)
                                     : 0xC0u + (uint32_t)(s - 280);
        fc->code[s] = (uint16_t)huff_rev(c, n);
        fc->len[s] = (uint8_t)n;
    }
    for (int len = 3, i = 0; len <= 258; len++) {
        while (i < 28 && base[i + 1] <= len)
            i++;
        const int n = fc->len[257 + i];
        fc->run[len] = fc->code[257 + i] | (uint32_t)(len - base[i]) << n; /* then 5 zero bits */
        fc->run_len[len] = (uint8_t)(n + extra[i] + 5);
        /* distance code 2 (distance 3, no extra bits) */
        fc->rep[len] = fc->run[len] | huff_rev(2, 5) << (n + extra[i]);
        fc->rep_len[len] = fc->run_len[len];
    }
}

/* A match of len (3..258) bytes at distance 1: the byte before, repeated. */
static inline void fixed_run(zbuf *b, const fixed_code *fc, int len)
{
    zb_bits(b, fc->run[len], fc->run_len[len]);
}

/* The length of the run from i (3 <= i <= n) of bytes equal to the byte 3
 * before them, i.e. of pixels that repeat the pixel to their left (0 if
 * r[i] differs from r[i - 3] or i == n; at most n - i). */
static size_t pixel_repeat(const unsigned char *r, size_t i, size_t n)
{
    size_t k = 0;
#ifdef __SSE2__
    while (i + k + 16 <= n) {
        const __m128i a = _mm_loadu_si128((const __m128i *)(const void *)(r + i + k));
        const __m128i b = _mm_loadu_si128((const __m128i *)(const void *)(r + i + k - 3));
        const int ne = ~_mm_movemask_epi8(_mm_cmpeq_epi8(a, b)) & 0xFFFF;
        if (ne)
            return k + (size_t)__builtin_ctz((unsigned)ne);
        k += 16;
    }
#endif
    while (i + k < n && r[i + k] == r[i + k - 3])
        k++;
    return k;
}

/* Codes the n bytes (n a multiple of 3) of an unfiltered RGB row pixel by
 * pixel: a pixel unlike its left neighbour as its 3 literals, and a stretch
 * of pixels each equal to its left neighbour as matches at distance 3.  A
 * zoomed map's cell is then 3 literals and one match, and a blank stretch a
 * few matches.  The caller reserved n * 9 / 8 + 8 bytes. */
static void fixed_pixels(zbuf *zb, const fixed_code *fc, const unsigned char *r, size_t n)
{
    /* the writer in a local copy, whose fields the compiler keeps in
     * registers: through zb, every byte stored to zb->p might have changed
     * them, so each symbol would reload and store them */
    zbuf w = *zb, *b = &w;
    size_t i = 0;
    while (i < n) {
        if (i >= 3 && r[i] == r[i - 3] && r[i + 1] == r[i - 2] && r[i + 2] == r[i - 1]) {
            size_t k = pixel_repeat(r, i + 3, n) + 3; /* bytes, then whole pixels */
            k -= k % 3;
            i += k;
            /* chunks of at most 258 = 86 pixels: every chunk is whole pixels */
            for (; k > 0; k -= k < 258 ? k : 258)
                zb_bits(b, fc->rep[k < 258 ? k : 258], fc->rep_len[k < 258 ? k : 258]);
            continue;
        }
        /* the three literals in one call: at most 27 bits */
        const unsigned char c0 = r[i], c1 = r[i + 1], c2 = r[i + 2];
        const int l0 = fc->len[c0], l1 = fc->len[c1];
        zb_bits(b, fc->code[c0] | (uint32_t)fc->code[c1] << l0 | (uint32_t)fc->code[c2] << (l0 + l1),
                l0 + l1 + fc->len[c2]);
        i += 3;
    }
    *zb = w;
}

/* Appends to ctx->zb the zlib stream (RFC 1950) of the image's filtered rows,
 * one deflate block in the fixed Huffman code whose only matches are at
 * distance 1 and 3.  A row that repeats the one above (a zoomed map, blank
 * strip rows) is filter UP, all zeros, a few runs at distance 1; any other
 * row is filter NONE, where a pixel equal to its left neighbour (a zoomed
 * pixel, a blank stretch) is a match at distance 3.  No LZ77 search: a
 * frame costs a few operations a byte, and decodes to the same pixels
 * whatever filters are chosen.  0, or -1 out of memory. */
static int zlib_rows(png_ctx *ctx, const unsigned char *rgb, const unsigned char *const *rows,
                     int w, int h)
{
    const size_t rb = (size_t)w * 3;
    zbuf *b = &ctx->zb;
    fixed_code fc;
    fixed_code_init(&fc);
    ctx->line = malloc(rb + 1);
    if (!ctx->line || zb_reserve(b, 3) != 0)
        return -1;
    b->p[b->n++] = 0x78; /* CMF: deflate, 32K window; FLG: fastest, check bits */
    b->p[b->n++] = 0x01;
    zb_bits(b, 3, 3); /* BFINAL 1, BTYPE 01 (fixed Huffman): the only block */
    uint32_t adler = 1, adler_rep = 1; /* the Adler-32 of no bytes */
    unsigned char *f = ctx->line;
    f[0] = 2;
    memset(f + 1, 0, rb);
    adler_rep = adler32_update(adler_rep, f, rb + 1); /* of one repeated row */
    const unsigned char none = 0;
    const size_t reserve = (rb + 1) / 8 * 9 + 16;
    const unsigned char *prev = NULL;
    for (int y = 0; y < h; y++) {
        const unsigned char *row = rows ? rows[y] : rgb + (size_t)y * rb;
        if (zb_reserve(b, reserve) != 0)
            return -1;
        const int repeat = y > 0 && (row == prev || memcmp(row, prev, rb) == 0);
        prev = row;
        if (repeat) {
            /* 2 and rb zeros: 2 and the first 0 literals, the other zeros
             * runs of the byte before */
            zb_bits(b, fc.code[2], fc.len[2]);
            zb_bits(b, fc.code[0], fc.len[0]);
            size_t k = rb - 1;
            for (; k >= 3; k -= k < 258 ? k : 258)
                fixed_run(b, &fc, k < 258 ? (int)k : 258);
            for (; k > 0; k--)
                zb_bits(b, fc.code[0], fc.len[0]);
            adler = (uint32_t)adler32_combine(adler, adler_rep, (z_off_t)(rb + 1));
            continue;
        }
        zb_bits(b, fc.code[0], fc.len[0]); /* NONE: the bytes as they are */
        adler = adler32_update(adler32_update(adler, &none, 1), row, rb);
        fixed_pixels(b, &fc, row, rb);
    }
    if (zb_reserve(b, 8) != 0)
        return -1;
    zb_bits(b, fc.code[256], fc.len[256]); /* end of block */
    zb_align(b);
    for (int i = 3; i >= 0; i--)
        b->p[b->n++] = (unsigned char)(adler >> (8 * i));
    return 0;
}

/* Encodes an 8-bit RGB image into ctx's afile: IHDR and text chunks by
 * libpng, the IDAT chunks from zlib_rows; the setjmp lives here so the caller
 * owns every resource. */
static int encode_rgb(png_structp png, png_infop info, png_ctx *ctx, const unsigned char *rgb,
                      const unsigned char *const *rows, int w, int h, png_textp text, int ntext)
{
    if (setjmp(png_jmpbuf(png)))
        return -1;
    png_set_write_fn(png, ctx, on_write, on_flush);
    png_set_IHDR(png, info, (png_uint_32)w, (png_uint_32)h, 8, PNG_COLOR_TYPE_RGB,
                 PNG_INTERLACE_NONE, PNG_COMPRESSION_TYPE_DEFAULT, PNG_FILTER_TYPE_DEFAULT);
    if (ntext > 0)
        png_set_text(png, info, text, ntext);
    png_write_info(png, info);
    if (zlib_rows(ctx, rgb, rows, w, h) != 0)
        png_error(png, "out of memory compressing the image");
    const size_t chunk = (size_t)1 << 20;
    for (size_t off = 0; off < ctx->zb.n; off += chunk)
        png_write_chunk(png, (png_const_bytep) "IDAT", ctx->zb.p + off,
                        ctx->zb.n - off < chunk ? ctx->zb.n - off : chunk);
    png_write_chunk(png, (png_const_bytep) "IEND", NULL, 0);
    return 0;
}

void png_buffer_free(png_buffer *b)
{
    free(b->p);
    b->p = NULL;
    b->cap = 0;
}

int png_write_rgb_file(const char *path, const unsigned char *rgb, int w, int h, int ntext,
                       const char *const *keys, const char *const *values, char *err,
                       size_t errlen)
{
    png_buffer b = {NULL, 0};
    const int rc = png_write_rgb_reuse(path, rgb, w, h, ntext, keys, values, &b, err, errlen);
    png_buffer_free(&b);
    return rc;
}

/* png_write_rgb_reuse of the image rgb or, when rgb is NULL, of the rows
 * rows[0..h-1]. */
static int write_rgb(const char *path, const unsigned char *rgb, const unsigned char *const *rows,
                     int w, int h, int ntext, const char *const *keys, const char *const *values,
                     png_buffer *b, char *err, size_t errlen)
{
    if ((!rgb && !rows) || w < 1 || h < 1 || w > PNG_OUT_MAX_SIDE || h > PNG_OUT_MAX_SIDE) {
        fs_set_err(err, errlen, "cannot write %s: invalid image size %d x %d", path, w, h);
        return -1;
    }
    if (ntext < 0 || (ntext > 0 && (!keys || !values))) {
        fs_set_err(err, errlen, "cannot write %s: invalid text chunk list", path);
        return -1;
    }
    for (int i = 0; i < ntext; i++) {
        size_t k = keys[i] ? strlen(keys[i]) : 0;
        if (k < 1 || k > 79 || !values[i]) {
            fs_set_err(err, errlen,
                       "cannot write %s: text key %d must have 1 to 79 characters and a value",
                       path, i);
            return -1;
        }
    }
    png_textp text = ntext > 0 ? calloc((size_t)ntext, sizeof *text) : NULL;
    if (ntext > 0 && !text) {
        fs_set_err(err, errlen, "cannot write %s: out of memory", path);
        return -1;
    }
    for (int i = 0; i < ntext; i++) {
        text[i].compression = PNG_TEXT_COMPRESSION_NONE;
        text[i].key = (png_charp)keys[i]; /* libpng copies; casts for its API */
        text[i].text = (png_charp)values[i];
        text[i].text_length = strlen(values[i]);
    }
    afile a;
    if (afile_open(&a, path, err, errlen) != 0) {
        free(text);
        return -1;
    }
    png_ctx ctx = {.a = &a, .zb = {.p = b->p, .cap = b->cap}};
    png_structp png = png_create_write_struct(PNG_LIBPNG_VER_STRING, &ctx, on_error, on_warning);
    png_infop info = png ? png_create_info_struct(png) : NULL;
    int rc = -1;
    if (!png || !info)
        snprintf(ctx.msg, sizeof ctx.msg, "libpng: out of memory");
    else
        rc = encode_rgb(png, info, &ctx, rgb, rows, w, h, text, ntext);
    png_destroy_write_struct(&png, &info);
    free(text);
    b->p = ctx.zb.p; /* grown or not, it is the caller's again */
    b->cap = ctx.zb.cap;
    free(ctx.line);
    if (rc != 0) {
        if (ctx.io_failed)
            fs_set_err(err, errlen, "%s", ctx.msg);
        else
            fs_set_err(err, errlen, "cannot write %s: %s", path, ctx.msg);
        afile_abort(&a);
        return -1;
    }
    return afile_commit(&a, err, errlen);
}

int png_write_rgb_reuse(const char *path, const unsigned char *rgb, int w, int h, int ntext,
                        const char *const *keys, const char *const *values, png_buffer *b,
                        char *err, size_t errlen)
{
    return write_rgb(path, rgb, NULL, w, h, ntext, keys, values, b, err, errlen);
}

int png_write_rows_reuse(const char *path, const unsigned char *const *rows, int w, int h,
                         int ntext, const char *const *keys, const char *const *values,
                         png_buffer *b, char *err, size_t errlen)
{
    return write_rgb(path, NULL, rows, w, h, ntext, keys, values, b, err, errlen);
}
