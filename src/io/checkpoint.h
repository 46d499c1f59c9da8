/* checkpoint.h - the whole state of a simulation in one file, to continue it
 * bit for bit (`ripples run --restart FILE`, ripples_save / ripples_load).
 *
 * What a state is: the lattice, t, the serial stream's 256 bits, the phase
 * counter (the coloured scheme derives every band's stream from (seed, phase,
 * band) and the band shift from (seed, phase / 2), so the counter is all of
 * their state), and the counters that outputs accumulate over a run (topples,
 * deferred sites, the avalanche histograms, the initial relief that bounds a
 * runaway).  Between two advances nothing else is live: the worklists are
 * empty and the flag bytes hold only their fixed site bits.
 *
 * File layout (docs/library.md): a text header of "name = value" lines, so
 * that `head FILE` shows what it is, then the heights as W*H little-endian
 * float64, row-major:
 *   RIPPLES-CHECKPOINT            magic line
 *   format, version, build        refused unless all three are this binary's
 *   state, t, phase, topples, ... the scheme's state
 *   [params] ... [data]           every key (config_write), then the data size
 *                                 and its FNV-1a hash
 *   header_fnv = HASH             FNV-1a of every byte before this line
 *   end                           the binary heights follow
 * A truncated, padded or altered file fails one of the size or hash checks
 * with a message that says which.
 */
#ifndef RIPPLES_CHECKPOINT_H
#define RIPPLES_CHECKPOINT_H

#include <stddef.h>
#include <stdint.h>

#include "params.h"
#include "scheme.h"

#define CKPT_FORMAT 1

/* Why the checkpoint was written. */
typedef enum { CKPT_RUNNING = 0, CKPT_INTERRUPTED = 1, CKPT_BLOWUP = 2, CKPT_FINISHED = 3 } ckpt_state;

/* A checkpoint read back: the parameters it was written with and the state. */
typedef struct ckpt_data {
    ripples_params p;
    int state;            /* ckpt_state */
    uint64_t t, phase, topples, relax_topples, deferred;
    double relief0;
    rng_t rng;
    aval_stats aval;
    double *h;            /* W*H heights, row-major (malloc'd) */
} ckpt_data;

/* Writes the state of *s (between two advances) to `path`, atomically: into
 * "<path>.part", renamed over `path` only once complete, so an existing
 * checkpoint is replaced only by a whole one.  Returns 0, or -1 with a
 * message naming the path in err. */
int ckpt_save(const sim *s, int state, const char *path, char *err, size_t errlen);

/* Reads and checks a checkpoint: the magic line, the format, version and
 * build (each must be this binary's), the header's and the data's hashes and
 * sizes, every key, and (unless written at a blow-up) that the heights,
 * relief0 and aval_sum_sand are finite.  On success returns 0 with *d filled (free with
 * ckpt_data_free); on any problem returns -1 with a message naming the file
 * and what is wrong, *d holding nothing to free.  Never reads past the end. */
int ckpt_read(const char *path, ckpt_data *d, char *err, size_t errlen);

void ckpt_data_free(ckpt_data *d);

/* 1 if key `name` may differ between a checkpoint and the run that continues
 * it (iters, threads, max_topples and the output keys: none of them changes
 * the simulation's next state), else 0. */
int ckpt_key_free(const char *name);

/* Checks that *p continues the simulation of checkpoint *d: every key that is
 * not ckpt_key_free equal, the checkpoint not written at a blow-up, and its t
 * below p->iters (to_run = 1: a run that must advance) or at most p->iters
 * (to_run = 0).  Returns 0, or -1 with a message naming the first key that
 * differs (both values) and how to proceed.  `path` names the file. */
int ckpt_check(const ckpt_data *d, const ripples_params *p, const char *path, int to_run,
               char *err, size_t errlen);

/* Builds *s as sim_init_stop does (stop: the flag its loops poll, or NULL),
 * but in the state of *d, under the parameters *p (ckpt_check'ed; *p must
 * outlive s).  Returns 0, or sim_init_stop's failure with s->err. */
int ckpt_restore(sim *s, const ripples_params *p, const ckpt_data *d, const atomic_int *stop);

/* FNV-1a 64 of n bytes, continuing from hash h (start: CKPT_FNV_INIT). */
#define CKPT_FNV_INIT UINT64_C(0xcbf29ce484222325)
uint64_t ckpt_fnv(uint64_t h, const void *buf, size_t n);

#endif
