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
 * exists yet).  A handle is used by one thread at a time (ripples_stop and
 * ripples_stop_requested excepted: any thread, or a signal handler); the
 * coloured and sync schemes run their own OpenMP threads inside
 * ripples_advance.  Results are bit for bit those of `ripples run` with the
 * same keys and build: `ripples run` is a client of this API.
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

/* The library's RIPPLES_API_VERSION, version ("0.3.0") and build (compiler,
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

/* Gives a configured handle its initial heights: W*H doubles, row-major,
 * copied.  ripples_start then starts from them in place of the file that the
 * key init names (the key keeps its value, to be recorded as it was set) and
 * of the noise, and fails with RIPPLES_EINVAL unless the keys W and H are W
 * and H by then.  h = NULL withdraws them.  Returns 0, RIPPLES_EINVAL (W or H
 * outside [3, 65535]), RIPPLES_ESTATE (started already) or RIPPLES_ENOMEM. */
RIPPLES_API int ripples_set_heights(ripples_sim *s, const double *h, int W, int H);

/* Checks the keys together (as `ripples run` does), reads `init` when it names
 * a .npy file (unless ripples_set_heights gave the heights), resolves the
 * automatic values and builds the initial state:
 * t = 0.  Returns 0, RIPPLES_EINVAL, RIPPLES_EIO (init unreadable),
 * RIPPLES_ENOMEM, RIPPLES_EBLOWUP (SCA: the initial relaxation exceeded
 * max_topples or max_iter_seconds) or RIPPLES_STOPPED (ripples_stop before
 * the initial heights were complete); on failure the handle stays configured
 * and may be fixed and started again.  A stop during SCA's initial
 * relaxation returns 0 with the relaxation cut (ripples_counters: unstable). */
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
 * RIPPLES_STOPPED (the callback or ripples_stop asked), RIPPLES_EINVAL (t > iters),
 * RIPPLES_ESTATE (not started, or blown up before) or RIPPLES_EBLOWUP
 * (the handle is then only good for reading and freeing). */
RIPPLES_API int ripples_advance(ripples_sim *s, uint64_t t, ripples_progress_fn progress,
                                void *user);

/* ripples_advance without its check of the heights after each chunk: the
 * engine's own blow-ups (a cascade past max_topples, an iteration past
 * max_iter_seconds) still end it with RIPPLES_EBLOWUP, but non-finite heights
 * and a runaway relief are found only by ripples_check, which the caller
 * calls where it measures anyway (`ripples run`: at each series.csv row), so
 * that an advance to each output costs no extra pass over the lattice.
 * Same arguments, returns and stops as ripples_advance. */
RIPPLES_API int ripples_advance_unchecked(ripples_sim *s, uint64_t t, ripples_progress_fn progress,
                                          void *user);

/* The advances of a started simulation from here on use at most n of its
 * threads (n < 1: all of them; the serial scheme has one).  The state each
 * advance ends on is the same for any n, as for any `threads`: a caller
 * may hand a core to its own work for a while (`ripples run`: to the
 * thread that measures its samples) and take it back. */
RIPPLES_API void ripples_set_active_threads(ripples_sim *s, int n);

/* Asks a running ripples_start, ripples_restore or ripples_advance to stop
 * as soon as it can: the engine's loops look at the request every few
 * thousand iterations (inside an avalanche every few thousand topples; the
 * coloured scheme between phases), and the call then returns RIPPLES_STOPPED
 * with the state whole, or with a cascade cut half-way (ripples_counters:
 * unstable).  Async-signal-safe, and callable from any thread while the
 * handle lives: a SIGINT handler may call it.  The request stays, and every
 * later advance stops within a poll, until ripples_clear_stop. */
RIPPLES_API void ripples_stop(ripples_sim *s);

/* 1 if a stop was asked for (ripples_stop) and not cleared since, else 0.
 * Async-signal-safe. */
RIPPLES_API int ripples_stop_requested(const ripples_sim *s);

/* Withdraws a stop request, so that the next advance runs. */
RIPPLES_API void ripples_clear_stop(ripples_sim *s);

/* The cheap whole-lattice measures of the live heights (those of each row of
 * `ripples run`'s series.csv). */
typedef struct {
    double hmax, hmin;  /* extreme heights */
    double relief;      /* hmax - hmin */
    double mean;        /* mass / (W*H) */
    double mass;        /* sum of the heights, compensated summation */
    double rough;       /* rms deviation from the mean */
    int finite;         /* 0 if any height is NaN or infinite */
} ripples_stats;

/* Measures *out on the live heights of a started handle.  A handle of the
 * coloured or sync scheme reads them with its threads (an OpenMP region of
 * the team its advances use, each thread the rows it updates), the same
 * figures for any count.  Returns 0 or RIPPLES_ESTATE. */
RIPPLES_API int ripples_lattice_stats(const ripples_sim *s, ripples_stats *out);

/* Checks the live heights for a blow-up that the engine's loops do not see:
 * non-finite heights, or a relief past the bound that no run short of a
 * blow-up reaches (the sync scheme's creep past D = 3/4, say).  Fills *out
 * (may be NULL) with ripples_lattice_stats' measures.  Returns 0,
 * RIPPLES_ESTATE (not started), or RIPPLES_EBLOWUP with the reason, after
 * which the handle is blown up as after a failed ripples_advance. */
RIPPLES_API int ripples_check(ripples_sim *s, ripples_stats *out);

/* The avalanche histograms' bins: size[k] counts cascades of n topples with
 * 2^k <= n < 2^(k+1), sand[k] those that moved m height units with
 * 2^(k + RIPPLES_AVAL_SAND_MIN_EXP) <= m < 2^(k + 1 + RIPPLES_AVAL_SAND_MIN_EXP);
 * the first and last bins also count what lies beyond them. */
#define RIPPLES_AVAL_BINS 40
#define RIPPLES_AVAL_SAND_MIN_EXP (-20)

/* The counters a run accumulates, all carried by a checkpoint. */
typedef struct {
    uint64_t t;              /* iterations done */
    uint64_t topples;        /* topples done, the initial relaxation excluded */
    uint64_t relax_topples;  /* topples of SCA's initial relaxation */
    uint64_t deferred;       /* coloured: sites completed serially after their phase */
    uint64_t phase;          /* coloured: phases done */
    int unstable;            /* 1: a stop cut a cascade (or a sync step) half-way:
                              * bonds may be steeper than the angle of repose allows,
                              * a state no run passes through, so that continuing it
                              * (or a checkpoint of it) is no run bit for bit */
    int blown;               /* 1: the run blew up (ripples_advance, ripples_check) */
    /* SCA: one record per iteration's cascade (docs/observables.md) */
    uint64_t quiet;          /* iterations whose cascade toppled nothing */
    uint64_t cascades;       /* iterations with at least one topple */
    uint64_t sum_size, max_size;  /* topples over those cascades: sum, largest */
    double sum_sand;         /* height units they moved */
    uint64_t size[RIPPLES_AVAL_BINS], sand[RIPPLES_AVAL_BINS];
} ripples_counts;

/* Fills *out for a started handle.  Returns 0 or RIPPLES_ESTATE. */
RIPPLES_API int ripples_counters(const ripples_sim *s, ripples_counts *out);

/* The coloured scheme's geometry for the handle's keys, resolved as
 * ripples_start resolves them (configured or started): row bands, the
 * margin rows around each, and the iterations per band per phase.  Returns
 * 0, or RIPPLES_EINVAL when the scheme is not coloured or H is too small. */
RIPPLES_API int ripples_geometry(const ripples_sim *s, int *bands, int *margin,
                                 uint64_t *phase_len);

/* The SIMD lanes the coloured scheme advances its bands in, key simd
 * resolved as ripples_start resolves it (configured or started) for this
 * CPU, the lattice and the model: 1 (one band at a time), 4 or 8.  No
 * width changes a result.  Returns the count, or RIPPLES_EINVAL when the
 * scheme is not coloured, H is too small, or simd asks for a width this
 * CPU lacks (ripples_error says which). */
RIPPLES_API int ripples_simd_lanes(ripples_sim *s);

/* The bytes a run of the handle's keys (resolved as ripples_start resolves
 * them) allocates, `ripples run`'s outputs included: heights and flags,
 * worklists, a dense export, the analyses' buffers, frame images and the
 * capture ring.  An estimate, to refuse a run that cannot fit before
 * ripples_start allocates it. */
RIPPLES_API double ripples_memory_estimate(const ripples_sim *s);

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

/* Copies the W*H heights, row-major, as doubles into out (with the
 * handle's threads, as ripples_lattice_stats).  Returns 0 or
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
 * (path.part, then renamed).  The file records why it was written: a blow-up
 * (ripples_load and ripples_restore refuse it), a stop request (ripples_stop),
 * the end (t = iters), else a run under way.  Returns 0, RIPPLES_ESTATE or
 * RIPPLES_EIO. */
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

/* Starts a configured handle in the state of checkpoint `path` (as
 * ripples_load does, but with the handle's own keys, which must continue the
 * checkpoint: every key but iters, threads, max_topples and the output keys
 * equal to the checkpoint's, and its t at most iters).  A handle made with
 * ripples_new first can take a ripples_stop while the file is read.  Returns
 * 0; RIPPLES_EIO (the file missing, malformed, damaged, from another build or
 * written at a blow-up), RIPPLES_EINVAL (a key does not continue it: the
 * message names the first and both values), RIPPLES_ESTATE (started
 * already), RIPPLES_ENOMEM, or RIPPLES_STOPPED; on failure the handle stays
 * configured. */
RIPPLES_API int ripples_restore(ripples_sim *s, const char *path);

/* The reason of the handle's last failure ("" if none).  Valid until the next
 * call on the handle. */
RIPPLES_API const char *ripples_error(const ripples_sim *s);

/* Frees the handle and everything it holds; NULL is allowed. */
RIPPLES_API void ripples_free(ripples_sim *s);

#ifdef __cplusplus
}
#endif

#endif
