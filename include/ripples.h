/* ripples.h - the public C API of libripples: one simulation behind an
 * opaque handle (docs/library.md).
 *
 * A handle goes through three stages:
 *   1. configured: ripples_new gives the defaults; ripples_set and
 *      ripples_set_ini change keys, with the same names, ranges and messages
 *      as `ripples run` (one key table: `ripples run --help` lists it);
 *   2. started: ripples_start checks the keys and builds the initial state
 *      (ripples_create, ripples_create_ini and ripples_load do 1 and 2 at once);
 *   3. advanced: ripples_advance runs iterations; the heights, observables and
 *      checkpoints can be read between advances.
 * Errors are returned, never printed, and never end the process: a function
 * that fails returns a negative RIPPLES_E* code (or NULL) and leaves its reason
 * in ripples_error(handle) (or in the caller's err buffer where no handle
 * exists yet).  A handle is used by one thread at a time; the coloured and
 * sync schemes run their own OpenMP threads inside ripples_advance.  Results
 * are bit for bit those of `ripples run` with the same keys and build.
 */
#ifndef RIPPLES_PUBLIC_H
#define RIPPLES_PUBLIC_H

#include <stddef.h>
#include <stdint.h>

#ifdef __cplusplus
extern "C" {
#endif

#if defined(RIPPLES_BUILDING_LIB) && defined(__GNUC__)
#define RIPPLES_API __attribute__((visibility("default")))
#else
#define RIPPLES_API
#endif

/* The API's version: ripples_api_version() of the library must equal it. */
#define RIPPLES_API_VERSION 1

typedef struct ripples_sim ripples_sim;

/* Return codes: 0 success, RIPPLES_STOPPED a stop asked for by the progress
 * callback, negative an error (ripples_error says which). */
enum {
    RIPPLES_OK = 0,
    RIPPLES_STOPPED = 1,
    RIPPLES_EINVAL = -1,  /* a bad key, value or argument */
    RIPPLES_ESTATE = -2,  /* a call out of order (ripples_set after start, ...) */
    RIPPLES_ENOMEM = -3,
    RIPPLES_EIO = -4,     /* a file could not be read or written, or is malformed */
    RIPPLES_EBLOWUP = -5  /* the run blew up: cascade past max_topples, or non-finite heights */
};

/* The library's RIPPLES_API_VERSION, version ("0.1.0") and build (compiler,
 * flags, commit): a checkpoint is read only by the build that wrote it. */
RIPPLES_API int ripples_api_version(void);
RIPPLES_API const char *ripples_version(void);
RIPPLES_API const char *ripples_build_id(void);

/* Name of key i (0 <= i < the number of keys), else NULL: enumerates the
 * keys of the table that ripples_set reads. */
RIPPLES_API const char *ripples_key_name(int i);

/* A new handle holding every key's default, not started.  NULL only when
 * out of memory.  Free with ripples_free. */
RIPPLES_API ripples_sim *ripples_new(void);

/* Sets key `key` to the text `value` ("12.5", "1e7", "sca"), checked as
 * `ripples run --set KEY=VALUE` checks it.  Only before ripples_start.
 * Returns 0, RIPPLES_EINVAL (the message names the key, the value and the
 * valid range) or RIPPLES_ESTATE. */
RIPPLES_API int ripples_set(ripples_sim *s, const char *key, const char *value);

/* Applies INI text: "key = value" lines, '#' or ';' comments, blank lines and
 * [section] headers (ignored), in order, as `ripples run --config` reads a
 * file.  Only before ripples_start.  Returns 0, RIPPLES_EINVAL ("line N: ...")
 * or RIPPLES_ESTATE; the lines before a bad one stay applied. */
RIPPLES_API int ripples_set_ini(ripples_sim *s, const char *text);

/* Writes key `key`'s value as text into buf (n bytes): as set before
 * ripples_start, resolved after (threads, bands, phase_len, ... filled in).
 * Returns 0, or RIPPLES_EINVAL for an unknown key or a buffer too small. */
RIPPLES_API int ripples_get(const ripples_sim *s, const char *key, char *buf, size_t n);

/* Checks the keys together (as `ripples run` does), reads `init` when it names
 * a .npy file, resolves the automatic values and builds the initial state:
 * t = 0.  Returns 0, RIPPLES_EINVAL, RIPPLES_EIO (init unreadable),
 * RIPPLES_ENOMEM or RIPPLES_EBLOWUP (SCA: the initial relaxation exceeded
 * max_topples); on failure the handle stays configured and may be fixed and
 * started again. */
RIPPLES_API int ripples_start(ripples_sim *s);

/* ripples_new, ripples_set of each (keys[i], values[i]) for i < n, then
 * ripples_start.  Returns the started handle, or NULL with the reason in err
 * (errlen bytes; err may be NULL). */
RIPPLES_API ripples_sim *ripples_create(const char *const *keys, const char *const *values,
                                        int n, char *err, size_t errlen);

/* ripples_new, ripples_set_ini(text), ripples_start; NULL with err on failure. */
RIPPLES_API ripples_sim *ripples_create_ini(const char *text, char *err, size_t errlen);

/* The progress callback of ripples_advance: called between chunks of
 * iterations with the current t and the target; returning non-zero stops the
 * advance there (the state stays whole: it may be read, saved or advanced
 * again). */
typedef int (*ripples_progress_fn)(uint64_t t, uint64_t target, void *user);

/* Advances a started simulation to iteration t (t <= the key iters, the
 * run's planned end, which fixes the coloured scheme's last phase).  The
 * serial scheme stops exactly at t; the coloured and sync schemes run whole
 * phases or steps and may pass t by less than one of them (ripples_time says
 * where they stopped), exactly as `ripples run` does, so that where a caller
 * stops never changes the run.  progress may be NULL.  Returns 0,
 * RIPPLES_STOPPED (the callback asked), RIPPLES_EINVAL (t > iters),
 * RIPPLES_ESTATE (not started, or blown up before) or RIPPLES_EBLOWUP
 * (the handle is then only good for reading and freeing). */
RIPPLES_API int ripples_advance(ripples_sim *s, uint64_t t, ripples_progress_fn progress,
                                void *user);

/* Iterations done (0 before start). */
RIPPLES_API uint64_t ripples_time(const ripples_sim *s);

/* FNV-1a hash of the heights: the checksum `ripples run` prints (0 before start). */
RIPPLES_API uint64_t ripples_checksum(const ripples_sim *s);

/* A read-only view of the live heights: height (x, y) is at
 * (const char *)data + (y * stride + x) * elem_size; elem_size is 8 (double)
 * in the double build, 4 (float) in the float build.  Valid until the next
 * ripples_advance, ripples_load or ripples_free; never write through it. */
typedef struct {
    const void *data;
    int W, H;
    ptrdiff_t stride;  /* heights from one row to the next (>= W) */
    int elem_size;
} ripples_view;

/* Fills *v for a started handle.  Returns 0 or RIPPLES_ESTATE. */
RIPPLES_API int ripples_heights(const ripples_sim *s, ripples_view *v);

/* Copies the W*H heights, row-major, as doubles into out.  Returns 0 or
 * RIPPLES_ESTATE. */
RIPPLES_API int ripples_copy_heights(const ripples_sim *s, double *out);

/* The measurements of `ripples analyze` (docs/observables.md), in its order:
 * W, H, wavelength, wavenumber, density, crests, prominence, coherence,
 * sigma, sigma_sd, ripples, relief, hmax, hmin, rough, mass, max_bond_slope,
 * crest_lines, ..., kinks, antikinks, defect_density; nan where one fails. */
#define RIPPLES_MEASURES_MAX 40
typedef struct {
    int n;
    struct {
        char name[24];
        double value;
    } m[RIPPLES_MEASURES_MAX];
} ripples_measures;

/* Measures the live lattice of a started handle into *out (prominence < 0:
 * half the rms roughness, analyze's default).  Returns 0, RIPPLES_ESTATE or
 * RIPPLES_ENOMEM. */
RIPPLES_API int ripples_observe(ripples_sim *s, double prominence, ripples_measures *out);

/* Measures any W x H array: h(x, y) = h[y * stride + x], stride >= W,
 * W and H in [3, 65535].  Returns 0, RIPPLES_EINVAL (bad shape, with err) or
 * RIPPLES_ENOMEM; err (errlen bytes) may be NULL. */
RIPPLES_API int ripples_analyze(const double *h, int W, int H, ptrdiff_t stride,
                                double prominence, ripples_measures *out, char *err,
                                size_t errlen);

/* Writes a checkpoint of the started handle's state to `path`, atomically
 * (path.part, then renamed).  Returns 0, RIPPLES_ESTATE or RIPPLES_EIO. */
RIPPLES_API int ripples_save(ripples_sim *s, const char *path);

/* A started handle in the state of checkpoint `path` (written by ripples_save
 * or `ripples run`), with its keys; `overrides` (INI text, or NULL) may then
 * change iters, threads, max_topples and output keys, no other.  Advancing it
 * continues the saved simulation bit for bit; threads is this machine's
 * default (0: OMP_NUM_THREADS, else all cores) unless overridden.  Returns NULL with the reason in
 * err and *code (code may be NULL) RIPPLES_EIO when the file is missing,
 * malformed, damaged, from another build or written at a blow-up,
 * RIPPLES_EINVAL when an override is bad or refused, RIPPLES_ENOMEM. */
RIPPLES_API ripples_sim *ripples_load(const char *path, const char *overrides, int *code,
                                      char *err, size_t errlen);

/* The reason of the handle's last failure ("" if none).  Valid until the next
 * call on the handle. */
RIPPLES_API const char *ripples_error(const ripples_sim *s);

/* Frees the handle and everything it holds; NULL is allowed. */
RIPPLES_API void ripples_free(ripples_sim *s);

#ifdef __cplusplus
}
#endif

#endif
