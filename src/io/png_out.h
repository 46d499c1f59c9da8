/* png_out.h - PNG frames of a height field (viridis), and PNG readers for
 * tests and tools.  Link with -lpng -lz -lm. */
#ifndef RIPPLES_PNG_OUT_H
#define RIPPLES_PNG_OUT_H

#include <stddef.h>

/* How a frame is drawn.
 *   vmin, vmax   heights mapped to the first / last colour; vmin >= vmax
 *                means autoscale to the frame's own finite min and max
 *                (fixed limits make a series of frames comparable).
 *   zoom         integer pixel replication, >= 1 (no smoothing, so single
 *                sites stay visible).
 *   ntext        number of tEXt chunks; text_keys[i] (1..79 Latin-1 chars)
 *                and text_values[i] are borrowed, not copied. */
typedef struct {
    double vmin, vmax;
    int zoom;
    int ntext;
    const char *const *text_keys;
    const char *const *text_values;
} png_frame_opts;

/* Writes dense (H rows of W heights, row-major: dense[y * W + x]) as an 8-bit
 * RGB PNG of W*zoom x H*zoom pixels: row y = 0 at the top, x to the right
 * (the wind blows towards +x, i.e. to the right).  Colour index
 * i = (int)((v - vmin) / (vmax - vmin) * 255 + 0.5) clamped to [0, 255]
 * (NaN and -Inf draw as 0, +Inf as 255; if vmin == vmax after autoscaling,
 * every pixel is index 0).  The file appears atomically via <path>.part and
 * rename; on any error (libpng's included) nothing is left behind and -1 is
 * returned with a message in err.  Returns 0 on success.  o may be NULL
 * (autoscale, zoom 1, no text). */
int png_write_heights(const char *path, const double *dense, int W, int H,
                      const png_frame_opts *o, char *err, size_t errlen);

/* Decodes any PNG (palette, grey, 16-bit, alpha, interlaced) to 8-bit RGB,
 * alpha dropped.  On success returns 0 with *rgb a malloc'd W*H*3 buffer
 * (row-major, top row first) that the caller frees; on error returns -1,
 * *rgb NULL, message in err. */
int png_read_rgb(const char *path, unsigned char **rgb, int *W, int *H, char *err, size_t errlen);

/* Looks up the text chunk (tEXt, zTXt or iTXt) named key, before or after
 * the image data.  Returns 0 and copies its value into value (truncated to
 * n - 1 bytes, always NUL-ended when n > 0) if found; -1 if the key is
 * absent or the file cannot be read. */
int png_read_text(const char *path, const char *key, char *value, size_t n);

/* Writes an 8-bit RGB image (w x h, row-major, top row first) as a PNG with
 * ntext tEXt chunks (keys 1..79 chars; keys/values borrowed), compressed
 * for speed: one fixed-Huffman deflate block whose only matches are at
 * distance 1 and 3, filter UP for a row equal to the one above and NONE for
 * the others, where a pixel equal to its left neighbour is part of a match
 * (a few operations a byte, no LZ77 search).  The file appears atomically
 * via <path>.part and rename; on any error (libpng's included) nothing is
 * left behind and -1 is returned with a message in err.  Returns 0 on
 * success. */
int png_write_rgb_file(const char *path, const unsigned char *rgb, int w, int h, int ntext,
                       const char *const *keys, const char *const *values, char *err,
                       size_t errlen);

/* The memory of a file's compressed stream, which png_write_rgb_reuse
 * keeps for the next call (a sequence of frames writes into memory the
 * first one faulted in, not new pages each time).  One per thread at a
 * time; start zeroed, free with png_buffer_free. */
typedef struct {
    unsigned char *p;
    size_t cap;
} png_buffer;

void png_buffer_free(png_buffer *b);

/* png_write_rgb_file with the stream in *b (grown as needed, kept). */
int png_write_rgb_reuse(const char *path, const unsigned char *rgb, int w, int h, int ntext,
                        const char *const *keys, const char *const *values, png_buffer *b,
                        char *err, size_t errlen);

/* png_write_rgb_reuse of the image whose row y (w pixels, 3 bytes each) is
 * rows[y], for y < h: a zoomed image may give the same pointer to rows
 * that are the same, which are then coded as repeats without being
 * compared.  The same file as the contiguous image of those rows. */
int png_write_rows_reuse(const char *path, const unsigned char *const *rows, int w, int h,
                         int ntext, const char *const *keys, const char *const *values,
                         png_buffer *b, char *err, size_t errlen);

#endif
