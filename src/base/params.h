/* params.h - the resolved parameters of one run.
 *
 * Every field is a key of the configuration (config.h registers each with its
 * help text, default and valid range).  A params struct is filled once by the
 * CLI and then only read: the engine keeps no global state.
 */
#ifndef RIPPLES_PARAMS_H
#define RIPPLES_PARAMS_H

#include <stdint.h>

#define RIPPLES_PATH_MAX 1024

typedef enum { MODEL_NO = 0, MODEL_SCA = 1 } model_kind;
typedef enum { SCHEME_SERIAL = 0, SCHEME_COLOURED = 1, SCHEME_SYNC = 2 } scheme_kind;
typedef enum { TANH_EXACT = 0, TANH_FAST = 1 } tanh_kind;
typedef enum { PRECISION_DOUBLE = 0, PRECISION_FLOAT = 1 } precision_kind;
/* The coloured scheme's SIMD lanes across bands (lanes.h); results never
 * depend on it. */
typedef enum { SIMD_AUTO = 0, SIMD_OFF = 1, SIMD_AVX2 = 2, SIMD_AVX512 = 3 } simd_kind;
enum { FRAME_SCALE_RUN = 0, FRAME_SCALE_FRAME = 1 };
enum { CASCADE_FIFO = 0, CASCADE_LIFO = 1 };
/* Readings of the paper's flux law, Eq. (5) (docs/model.md, "Readings of the
 * flux law"); FLUX_A is MODEL.md's. */
typedef enum { FLUX_A = 0, FLUX_B = 1, FLUX_C = 2, FLUX_E = 3 } flux_kind;

typedef struct {
    /* model (../shared/MODEL.md) */
    model_kind model;
    int W, H;
    uint64_t iters;        /* iterations (site updates) to run */
    double delta, eps, D, theta_r, q0, tau, h0, noise;
    int flux;              /* flux_kind: the reading of Eq. (5) */
    uint64_t seed;
    /* scheme */
    scheme_kind scheme;
    int threads;           /* 0: OMP_NUM_THREADS, else all cores */
    int bands;             /* coloured: number of row bands (even); 0: auto */
    uint64_t phase_len;    /* coloured: iterations per band per phase; 0: auto */
    int shift;             /* coloured: random band origin each sweep (0/1) */
    int simd;              /* coloured: simd_kind, the lane width (results do not depend on it) */
    uint64_t max_topples;  /* SCA: a single cascade longer than this is a blow-up */
    double max_iter_seconds; /* SCA: a single cascade running longer (wall time) is a blow-up */
    int cascade_order;     /* CASCADE_FIFO (the reference) or CASCADE_LIFO */
    int tanh_mode;         /* tanh_kind: libm tanh (the reference) or model.h's tanh_fast */
    int precision;         /* precision_kind of the stored heights: must be the build's
                            * (lattice.h height_t); recorded so that no float result can
                            * pass for a double one or be rerun by the other binary */
    /* outputs */
    uint64_t series_every; /* iterations between series rows; 0: iters/500 */
    int frames;            /* PNG frames evenly spaced in time; 0: none */
    uint64_t frame_every;  /* iterations between frames (overrides frames); 0: off */
    int frame_log;         /* 1: the frames are log-spaced in time */
    int frame_scale;       /* FRAME_SCALE_RUN or FRAME_SCALE_FRAME (vmin < vmax overrides) */
    double vmin, vmax;     /* fixed colour scale of the frames; vmin >= vmax: frame_scale */
    int zoom;              /* integer pixel zoom of frames; 0: auto */
    int shade;             /* hillshade the frames (0/1) */
    int annotate;          /* 1: frames get the annotation strip (colour bar, t, model) */
    /* costly observables (sampler.h) */
    uint64_t observe_every;/* iterations between rows of observables.csv; 0: iters/50 */
    uint64_t speed_lag;    /* drift snapshot this long before a row; 0: 1 MCS */
    uint64_t track_every;  /* defect tracker cadence; 0: off */
    int track_grace;       /* snapshots a missing defect stays matchable */
    /* merge capture (docs/frames.md) */
    int capture;           /* bursts at most; 0: off */
    int capture_defects;   /* 1: a lasting defect's disappearance also begins a burst */
    uint64_t capture_every;/* iterations between checks and between burst frames; 0: 1 MCS */
    uint64_t capture_from; /* no burst begins before this iteration */
    int capture_before, capture_after; /* frames before / after the detected merge */
    int capture_rows;      /* rows per watched band; 0: auto */
    /* restart and numeric snapshots (docs/library.md) */
    uint64_t checkpoint_every; /* iterations between checkpoints; 0: off */
    int snapshots;         /* height snapshots in snapshots.npy; 0: none */
    int snapshot_log;      /* 1: the snapshots are log-spaced in time */
    char init[RIPPLES_PATH_MAX]; /* .npy to start from; "" for noise */
} ripples_params;

#endif
