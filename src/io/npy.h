/* npy.h - NumPy .npy files holding one 2-D float64 height field.
 *
 * The format is the one numpy.save writes (NEP 1, "npy-format"): magic
 * "\x93NUMPY", a version, a Python-literal header dict and the raw array.
 * Arrays are row-major: element (y, x) of shape (H, W) is data[y * W + x],
 * the same layout as the lattice, so np.load(...)[y, x] is row y, column x.
 */
#ifndef RIPPLES_NPY_H
#define RIPPLES_NPY_H

#include <stddef.h>

/* Writes data (H*W doubles, row-major) as a version 1.0 '<f8' C-order array
 * of shape (H, W); the header is padded so the data starts at a multiple of
 * 64 bytes.  The file appears atomically (fsutil.h afile): on failure no
 * file exists under path.  H, W >= 1.  Returns 0, or -1 with a message in
 * err (which names the path). */
int npy_write(const char *path, const double *data, int H, int W, char *err, size_t errlen);

/* Writes into hdr (cap bytes) the version 1.0 header of a '<f8' C-order
 * array of the given shape, a Python tuple written out ("(3, 4)", "(N, H,
 * W)"), padded with spaces so that the data start at a multiple of 64 bytes.
 * Returns the header's length, or 0 when it does not fit in cap. */
size_t npy_write_header(unsigned char *hdr, size_t cap, const char *shape);

/* Reads a version 1.0/2.0 .npy file holding a C-order 2-D array of '<f8' or
 * '<f4' (converted to double) with H and W each in [3, 65535] and only
 * finite values.  On success returns 0, sets *H and *W and a malloc'd
 * row-major array in *data that the caller frees with free().  On any
 * problem returns -1 with a message in err, leaves *data NULL and never
 * reads past the file's end. */
int npy_read(const char *path, double **data, int *H, int *W, char *err, size_t errlen);

#endif
