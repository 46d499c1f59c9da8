/* config.c - key registry, parsing and validation (contracts in config.h). */
#include "config.h"

#include <ctype.h>
#include <errno.h>
#include <math.h>
#include <stdarg.h>
#include <stdlib.h>
#include <string.h>

#include "lattice.h"
#include "scheme.h"

/* The float build's default tau is its floor for the default scene
 * (params_tau_floor: 2^-20 = 9.5e-7 for |h| < 8), rounded up; the double
 * build keeps MODEL.md's 1e-9. */
#ifdef RIPPLES_FLOAT
#define TAU_DEFAULT "1e-6"
#define BUILD_PRECISION PRECISION_FLOAT
#else
#define TAU_DEFAULT "1e-9"
#define BUILD_PRECISION PRECISION_DOUBLE
#endif

#define OFF(field) offsetof(ripples_params, field)
#define INF HUGE_VAL

static const config_key KEYS[] = {
    {"model", KT_MODEL, OFF(model), "sca", 0, 0, 0, 0, "no|sca",
     "no: Nishimori-Ouchi (saltation + creep); sca: NO plus avalanches at the angle of repose"},
    {"W", KT_INT, OFF(W), "150", 3, 65535, 0, 0, "cells", "lattice width, along the wind (x)"},
    {"H", KT_INT, OFF(H), "150", 3, 65535, 0, 0, "cells", "lattice height, across the wind (y)"},
    {"iters", KT_U64, OFF(iters), "1e7", 0, 9.2e18, 0, 0, "iterations",
     "iterations (single-site updates) to run; one MCS is W*H iterations"},
    {"delta", KT_DOUBLE, OFF(delta), "12.5", 0, 1e6, 0, 0, "cells",
     "saltation length scale (the jump: flux E delta, A and B delta (1 + tanh(slope)))"},
    {"eps", KT_DOUBLE, OFF(eps), "0.3", 0, 1e6, 0, 0, "",
     "stoss-slope asymmetry of the flux law: the flux tends to 2 eps delta q0 on steep stoss "
     "slopes (reading B: times delta again; see flux)"},
    {"D", KT_DOUBLE, OFF(D), "0.4", 0, 2, 0, 1, "",
     "creep (reptation) coefficient; above 1 a site over-relaxes past its neighbours' mean; "
     "scheme sync is stable only for D <= 3/4 (a warning says so)"},
    {"theta_r", KT_DOUBLE, OFF(theta_r), "37", 0, 90, 1, 1, "degrees", "angle of repose (SCA)"},
    {"flux", KT_ENUM, OFF(flux), "E", 0, 0, 0, 0, "A|B|C|E",
     "reading of the paper's flux law, Eq. (5), with T = tanh(slope): A: lift q0 (1 + eps - T), "
     "jump delta (1 + T) (MODEL.md); B: A with the lift times delta; C: lift q0, jump "
     "delta (1 + T)(1 + eps - T); E: lift q0 (1 + T)(1 + eps - T), jump delta (docs/model.md; "
     "E scores best against the paper: docs/reproduction.md)"},
    {"q0", KT_DOUBLE, OFF(q0), "0.3", 0, 1e6, 0, 0, "height units",
     "scale of the sand lifted per iteration (the paper gives none; 0.3 with flux E scores best "
     "against the paper, docs/reproduction.md; data/legacy-A.ini: flux A, q0 1)"},
    {"tau", KT_DOUBLE, OFF(tau), TAU_DEFAULT, 0, 1e6, 0, 0, "height units",
     "avalanche tolerance: a bond topples when |dh| > tan(theta_r) + tau (float build: "
     "default 1e-6, at least the float resolution of the heights)"},
    {"h0", KT_DOUBLE, OFF(h0), "0", -1e12, 1e12, 0, 0, "height units", "initial mean height"},
    {"noise", KT_DOUBLE, OFF(noise), "0.01", 0, 1e12, 0, 0, "height units",
     "initial noise amplitude a: h = h0 + a u, u uniform on [0,1)"},
    {"seed", KT_U64, OFF(seed), "1", 0, 1.8446744073709552e19, 0, 0, "",
     "random seed (any 64-bit integer); same seed, same lattice"},
    {"scheme", KT_SCHEME, OFF(scheme), "coloured", 0, 0, 0, 0, "serial|coloured|sync",
     "serial: the random-sequential reference; coloured: parallel row bands; sync: every site "
     "at once from the old state (a different dynamics, docs/speed-vs-accuracy.md)"},
    {"order", KT_ENUM, OFF(cascade_order), "fifo", 0, 0, 0, 0, "fifo|lifo",
     "SCA: serving order of the avalanche worklist: fifo (the reference, oldest disturbance "
     "first) or lifo (a stack, newest first: docs/speed-vs-accuracy.md)"},
    {"tanh", KT_ENUM, OFF(tanh_mode), "fast", 0, 0, 0, 0, "exact|fast",
     "fast: a rational form, |error| <= 1.1e-8 (docs/speed-vs-accuracy.md), whose runs match "
     "across CPUs and which the SIMD lanes vectorise (docs/model.md); exact: libm tanh (the "
     "reference; its last bits depend on the CPU)"},
    {"precision", KT_ENUM, OFF(precision), RIPPLES_PRECISION_NAME, 0, 0, 0, 0, "double|float",
     "storage of the heights, fixed when the binary is built: ripples has double, ripples-float "
     "(make float) float; a run must ask for its binary's own (docs/speed-vs-accuracy.md)"},
    {"threads", KT_INT, OFF(threads), "0", 0, 4096, 0, 0, "",
     "threads of the coloured scheme; 0: OMP_NUM_THREADS, else all cores (results do not depend on it)"},
    {"bands", KT_INT, OFF(bands), "0", 0, 65535, 0, 0, "even",
     "coloured: number of row bands, even, >= 2 rows each; 0: auto (NO: 16*floor(H/64), "
     "~4-row bands; SCA: 4*floor(H/32), ~8-row bands; docs/parallel.md)"},
    {"phase_len", KT_U64, OFF(phase_len), "0", 0, 1e12, 0, 0, "iterations",
     "coloured: iterations per band per phase; 0: auto (NO: a band's sites, SCA: a quarter of "
     "them)"},
    {"shift", KT_INT, OFF(shift), "1", 0, 1, 0, 0, "0|1",
     "coloured: move the band origin by a random number of rows every sweep"},
    {"simd", KT_ENUM, OFF(simd), "auto", 0, 0, 0, 0, "auto|off|avx2|avx512",
     "coloured: update several bands at once, one per SIMD lane (docs/parallel.md); auto: the "
     "widest this CPU has for NO with tanh = fast, AVX-512's 8 for SCA with tanh = fast, while "
     "the lanes' band windows fit the L2 cache, else one site at a time (where the lanes paid: "
     "docs/performance.md); off: one site at a time; avx2: 4 lanes; avx512: 8 (results do not "
     "depend on it; `ripples run` "
     "prints the lanes it takes)"},
    {"max_topples", KT_U64, OFF(max_topples), "1e8", 1, 9.2e18, 0, 0, "topples",
     "SCA: a single cascade longer than this stops the run as a blow-up (exit 3); the "
     "default is about 1 s of topples on a 150x150 lattice"},
    {"max_iter_seconds", KT_DOUBLE, OFF(max_iter_seconds), "10", 0, 1e9, 0, 0, "seconds",
     "SCA: a single cascade (one iteration's, or a whole-lattice relaxation) running longer "
     "than this wall time stops the run as a blow-up (exit 3); 0: no bound"},
    {"series_every", KT_U64, OFF(series_every), "0", 0, 9.2e18, 0, 0, "iterations",
     "iterations between rows of series.csv; 0: iters/500"},
    {"frames", KT_INT, OFF(frames), "10", 0, 1000000, 0, 0, "",
     "PNG frames evenly spaced in time, from t = 0 to the end; 0: none"},
    {"frame_every", KT_U64, OFF(frame_every), "0", 0, 9.2e18, 0, 0, "iterations",
     "a frame every this many iterations, from t = 0 (replaces frames); 0: off"},
    {"frame_log", KT_INT, OFF(frame_log), "0", 0, 1, 0, 0, "0|1",
     "1: space the frames logarithmically in time, from 1 MCS to the end (plus t = 0)"},
    {"frame_scale", KT_ENUM, OFF(frame_scale), "run", 0, 0, 0, 0, "run|frame",
     "colour scale of the frames: run: one scale from the lowest to the highest height of all frames "
     "(frames are drawn when the run ends); frame: each frame its own range (drawn at once)"},
    {"vmin", KT_DOUBLE, OFF(vmin), "0", -1e12, 1e12, 0, 0, "height units",
     "vmin < vmax: a fixed colour scale from vmin to vmax for every frame (overrides frame_scale)"},
    {"vmax", KT_DOUBLE, OFF(vmax), "0", -1e12, 1e12, 0, 0, "height units",
     "see vmin"},
    {"zoom", KT_INT, OFF(zoom), "0", 0, 64, 0, 0, "pixels/cell",
     "integer zoom of the frames; 0: auto (about 600 pixels across)"},
    {"shade", KT_INT, OFF(shade), "1", 0, 1, 0, 0, "0|1",
     "hillshade the frames, light from upwind (docs/frames.md); 0: plain colour map"},
    {"annotate", KT_INT, OFF(annotate), "1", 0, 1, 0, 0, "0|1",
     "1: a strip below each frame with the colour bar and its height ticks, t and MCS, and the "
     "model and its parameters; 0: the bare map (for videos and montages)"},
    {"observe_every", KT_U64, OFF(observe_every), "0", 0, 9.2e18, 0, 0, "iterations",
     "iterations between rows of observables.csv (wavelength, crests, sigma, kinks, drift, ...); "
     "0: iters/50"},
    {"speed_lag", KT_U64, OFF(speed_lag), "0", 0, 9.2e18, 0, 0, "iterations",
     "the ripple drift of an observables.csv row is measured from a snapshot this long before "
     "it; 0: 1 MCS (at most half of observe_every)"},
    {"track_every", KT_U64, OFF(track_every), "0", 0, 9.2e18, 0, 0, "iterations",
     "iterations between snapshots of the defect tracker (life-times in summary.ini); 0: off"},
    {"track_grace", KT_INT, OFF(track_grace), "2", 0, 1000, 0, 0, "snapshots",
     "defect tracking: a defect missing from this many snapshots in a row is still the same "
     "defect if it comes back (noise hides defects now and then)"},
    {"capture", KT_INT, OFF(capture), "0", 0, 10000, 0, 0, "bursts",
     "merge capture: up to this many bursts of frames around ripple merges (docs/frames.md); 0: off"},
    {"capture_defects", KT_INT, OFF(capture_defects), "0", 0, 1, 0, 0, "0|1",
     "merge capture: 1: a burst also begins when a kink or antikink that lived 3 checks or more "
     "disappears (costs a crest tracing per check)"},
    {"capture_every", KT_U64, OFF(capture_every), "0", 0, 9.2e18, 0, 0, "iterations",
     "merge capture: iterations between checks of the ripple count, also the frame spacing "
     "of a burst; 0: 1 MCS"},
    {"capture_from", KT_U64, OFF(capture_from), "0", 0, 9.2e18, 0, 0, "iterations",
     "merge capture: no burst begins before this iteration (skip the early coarsening of noise)"},
    {"capture_before", KT_INT, OFF(capture_before), "4", 0, 64, 0, 0, "frames",
     "merge capture: frames kept from before the merge was seen (a ring of snapshots)"},
    {"capture_after", KT_INT, OFF(capture_after), "4", 0, 1000, 0, 0, "frames",
     "merge capture: frames written after the merge was seen"},
    {"capture_rows", KT_INT, OFF(capture_rows), "0", 0, 65535, 0, 0, "rows",
     "merge capture: height of the row bands whose ripple count is watched; 0: 16 (or H if smaller)"},
    {"checkpoint_every", KT_U64, OFF(checkpoint_every), "0", 0, 9.2e18, 0, 0, "iterations",
     "write checkpoint.ckpt (the whole state: ripples run --restart FILE continues it bit for "
     "bit) every this many iterations, replacing the last one; 0: only on Ctrl-C (last.ckpt)"},
    {"snapshots", KT_INT, OFF(snapshots), "0", 0, 100000, 0, 0, "",
     "height snapshots written as numbers into snapshots.npy, shape (N, H, W), evenly spaced "
     "from t = 0 to the end (their t in snapshots.csv); 0: none"},
    {"snapshot_log", KT_INT, OFF(snapshot_log), "0", 0, 1, 0, 0, "0|1",
     "1: space the snapshots logarithmically in time, from 1 MCS to the end (plus t = 0)"},
    {"init", KT_STR, OFF(init), "", 0, 0, 0, 0, "FILE.npy",
     "start from these heights (float64, shape (H, W)) instead of noise; sets W and H"},
};

#define NKEYS ((int)(sizeof KEYS / sizeof KEYS[0]))

const config_key *config_keys(int *n)
{
    *n = NKEYS;
    return KEYS;
}

int config_key_index(const char *name)
{
    for (int i = 0; i < NKEYS; i++)
        if (strcmp(KEYS[i].name, name) == 0)
            return i;
    return -1;
}

void params_defaults(ripples_params *p)
{
    char err[256];
    memset(p, 0, sizeof *p);
    for (int i = 0; i < NKEYS; i++)
        if (config_set(p, KEYS[i].name, KEYS[i].def, err, sizeof err) != 0)
            abort(); /* a default outside its own range is a bug in KEYS */
}

static void range_text(const config_key *k, char *buf, size_t n)
{
    if (k->type == KT_MODEL || k->type == KT_SCHEME || k->type == KT_STR || k->type == KT_ENUM) {
        snprintf(buf, n, "%s", k->unit);
        return;
    }
    if (k->max >= 1.8e19) {  /* the full 64-bit range reads better as a power */
        snprintf(buf, n, "[0, 2^64)");
        return;
    }
    snprintf(buf, n, "%c%.10g, %.10g%c", k->min_open ? '(' : '[', k->min, k->max,
             k->max_open ? ')' : ']');
}

/* Index of `value` among the '|'-separated names of `names`, or -1. */
static int enum_index(const char *names, const char *value)
{
    const size_t len = strlen(value);
    int idx = 0;
    for (const char *c = names;; idx++) {
        const char *bar = strchr(c, '|');
        const size_t n = bar ? (size_t)(bar - c) : strlen(c);
        if (n == len && strncmp(c, value, n) == 0)
            return idx;
        if (!bar)
            return -1;
        c = bar + 1;
    }
}

/* Writes name number `idx` of the '|'-separated `names` to buf ("?" if none). */
static void enum_name(const char *names, int idx, char *buf, size_t n)
{
    const char *c = names;
    for (int i = 0; i < idx && c; i++) {
        c = strchr(c, '|');
        c = c ? c + 1 : NULL;
    }
    if (!c) {
        snprintf(buf, n, "?");
        return;
    }
    const char *bar = strchr(c, '|');
    snprintf(buf, n, "%.*s", (int)(bar ? (size_t)(bar - c) : strlen(c)), c);
}

/* 1 if s is a decimal number: [+-] digits [. digits] [e [+-] digits], with
 * digits on at least one side of the point.  strtod also reads hex ("0x10"),
 * "inf", "nan" and leading blanks, which a parameter must not be. */
static int decimal_form(const char *s)
{
    int mant = 0;
    if (*s == '+' || *s == '-')
        s++;
    while (isdigit((unsigned char)*s))
        s++, mant = 1;
    if (*s == '.')
        for (s++; isdigit((unsigned char)*s); s++)
            mant = 1;
    if (!mant)
        return 0;
    if (*s == 'e' || *s == 'E') {
        s++;
        if (*s == '+' || *s == '-')
            s++;
        if (!isdigit((unsigned char)*s))
            return 0;
        while (isdigit((unsigned char)*s))
            s++;
    }
    return *s == '\0';
}

/* 1 if the text survives config_write -> config_load_file unchanged: no
 * control character, no blank at either end, no '#' or ';' at the start or
 * after a blank (config_load_file's comments). */
static int ini_safe(const char *v)
{
    if (v[0] == '\0')
        return 1;
    if (v[0] == '#' || v[0] == ';' || isspace((unsigned char)v[0]))
        return 0;
    for (const char *c = v; *c; c++) { /* c > v at a '#' or ';' */
        if (iscntrl((unsigned char)*c))
            return 0;
        if ((*c == '#' || *c == ';') && isspace((unsigned char)c[-1]))
            return 0;
    }
    return !isspace((unsigned char)v[strlen(v) - 1]);
}

/* Contract in config.h. */
int config_parse_number(const char *s, double *out)
{
    char *end;
    if (!decimal_form(s))
        return -1;
    errno = 0;
    double v = strtod(s, &end);
    if (end == s || *end != '\0' || errno == ERANGE || !isfinite(v))
        return -1;
    *out = v;
    return 0;
}

/* Contract in config.h. */
int config_parse_u64(const char *s, uint64_t *out)
{
    int digits = *s != '\0';
    for (const char *c = s; *c; c++)
        if (!isdigit((unsigned char)*c))
            digits = 0;
    if (digits) {
        errno = 0;
        unsigned long long v = strtoull(s, NULL, 10);
        if (errno == ERANGE)
            return -1;
        *out = v;
        return 0;
    }
    double v;
    if (config_parse_number(s, &v) != 0 || v < 0 || v != floor(v) || v >= 1.8446744073709552e19)
        return -1;
    *out = (uint64_t)v;
    return 0;
}

/* The hint that fits an integer key: counts of iterations (and topples) are
 * often written 1e7, other integers (a seed, a size, a count of frames) are
 * plain whole numbers. */
static const char *count_hint(const config_key *k)
{
    if (strcmp(k->unit, "iterations") == 0 || strcmp(k->unit, "topples") == 0)
        return " (forms like 10000000 or 1e7 are fine)";
    if (strcmp(k->name, "seed") == 0)
        return " (a seed is a whole number from 0 to 2^64 - 1, e.g. 42)";
    return " (a whole number, e.g. 100)";
}

static int out_of_range(const config_key *k, double v)
{
    if (k->min_open ? !(v > k->min) : !(v >= k->min))
        return 1;
    if (k->max_open ? !(v < k->max) : !(v <= k->max))
        return 1;
    return 0;
}

int config_typo_distance(const char *a, const char *b)
{
    const int na = (int)strlen(a), nb = (int)strlen(b);
    if (na > 40 || nb > 40 || abs(na - nb) > 8)
        return 9;
    int d[41][41];
    for (int i = 0; i <= na; i++)
        for (int j = 0; j <= nb; j++) {
            if (i == 0 || j == 0) {
                d[i][j] = i + j;
                continue;
            }
            int v = d[i - 1][j - 1] + (a[i - 1] != b[j - 1]);
            v = d[i - 1][j] + 1 < v ? d[i - 1][j] + 1 : v;
            v = d[i][j - 1] + 1 < v ? d[i][j - 1] + 1 : v;
            if (i > 1 && j > 1 && a[i - 1] == b[j - 2] && a[i - 2] == b[j - 1] && d[i - 2][j - 2] + 1 < v)
                v = d[i - 2][j - 2] + 1;
            d[i][j] = v;
        }
    return d[na][nb] < 9 ? d[na][nb] : 9;
}

int config_set(ripples_params *p, const char *name, const char *value, char *err, size_t errlen)
{
    int i = config_key_index(name);
    if (i < 0) {
        int best = 9, bi = -1;
        for (int j = 0; j < (int)NKEYS; j++) {
            const int d = config_typo_distance(name, KEYS[j].name);
            if (d < best) {
                best = d;
                bi = j;
            }
        }
        if (bi >= 0 && best <= 2)
            snprintf(err, errlen, "unknown key '%s': did you mean '%s'? (ripples run --help lists "
                     "the keys)", name, KEYS[bi].name);
        else
            snprintf(err, errlen, "unknown key '%s' (ripples run --help lists the keys)", name);
        return -1;
    }
    const config_key *k = &KEYS[i];
    char *field = (char *)p + k->offset;
    char range[96];
    range_text(k, range, sizeof range);
    switch (k->type) {
    case KT_MODEL:
        if (strcmp(value, "no") == 0 || strcmp(value, "NO") == 0)
            *(model_kind *)field = MODEL_NO;
        else if (strcmp(value, "sca") == 0 || strcmp(value, "SCA") == 0)
            *(model_kind *)field = MODEL_SCA;
        else
            goto bad_choice;
        return 0;
    case KT_SCHEME:
        if (strcmp(value, "serial") == 0)
            *(scheme_kind *)field = SCHEME_SERIAL;
        else if (strcmp(value, "coloured") == 0 || strcmp(value, "colored") == 0)
            *(scheme_kind *)field = SCHEME_COLOURED;
        else if (strcmp(value, "sync") == 0)
            *(scheme_kind *)field = SCHEME_SYNC;
        else
            goto bad_choice;
        return 0;
    case KT_ENUM: {
        const int idx = enum_index(k->unit, value);
        if (idx < 0)
            goto bad_choice;
        *(int *)field = idx;
        return 0;
    }
    case KT_STR:
        if (strlen(value) >= RIPPLES_PATH_MAX) {
            snprintf(err, errlen, "%s: value is longer than %d characters", name, RIPPLES_PATH_MAX - 1);
            return -1;
        }
        if (!ini_safe(value)) {
            snprintf(err, errlen, "%s = '%s' cannot be written to params.ini and read back (a "
                     "line break, a blank at either end, or a '#' or ';' at the start or after "
                     "a blank, which start a comment); rename the file", name, value);
            return -1;
        }
        strcpy(field, value);
        return 0;
    case KT_INT:
    case KT_U64: {
        uint64_t v;
        if (config_parse_u64(value, &v) != 0) {
            snprintf(err, errlen, "%s = '%s' is not a non-negative integer%s; valid range %s", name,
                     value, count_hint(k), range);
            return -1;
        }
        if (out_of_range(k, (double)v) || (k->type == KT_INT && v > 2147483647u)) {
            snprintf(err, errlen, "%s = %s is out of range; valid range %s", name, value, range);
            return -1;
        }
        if (k->type == KT_INT)
            *(int *)field = (int)v;
        else
            *(uint64_t *)field = v;
        return 0;
    }
    case KT_DOUBLE: {
        double v;
        if (config_parse_number(value, &v) != 0) {
            snprintf(err, errlen, "%s = '%s' is not a finite number; valid range %s", name, value, range);
            return -1;
        }
        if (out_of_range(k, v)) {
            snprintf(err, errlen, "%s = %s is out of range; valid range %s", name, value, range);
            return -1;
        }
        *(double *)field = v;
        return 0;
    }
    }
    return -1;
bad_choice:
    snprintf(err, errlen, "%s = '%s' is not one of %s", name, value, k->unit);
    return -1;
}

/* Contract in config.h. */
void config_trim_copy(char *buf, size_t n, const char *s, size_t len)
{
    while (len && isspace((unsigned char)*s)) {
        s++;
        len--;
    }
    while (len && isspace((unsigned char)s[len - 1]))
        len--;
    if (len >= n)
        len = n - 1;
    memcpy(buf, s, len);
    buf[len] = '\0';
}

int config_set_pair(ripples_params *p, const char *pair, char *err, size_t errlen)
{
    const char *eq = strchr(pair, '=');
    if (!eq) {
        snprintf(err, errlen, "--set '%s': expected KEY=VALUE", pair);
        return -1;
    }
    char key[64], value[RIPPLES_PATH_MAX + 1];
    config_trim_copy(key, sizeof key, pair, (size_t)(eq - pair));
    config_trim_copy(value, sizeof value, eq + 1, strlen(eq + 1));
    return config_set(p, key, value, err, errlen);
}

/* Writes a formatted message into err, replacing it when `first`, else on a
 * new line after what err holds (cut at errlen). */
static void append_line(char *err, size_t errlen, int first, const char *fmt, ...)
{
    size_t used = first ? 0 : strlen(err);
    if (!first && used + 1 < errlen)
        err[used++] = '\n';
    if (used >= errlen)
        return;
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(err + used, errlen - used, fmt, ap);
    va_end(ap);
}

int config_load_file(ripples_params *p, const char *path, char *err, size_t errlen)
{
    FILE *f = fopen(path, "r");
    if (!f) {
        snprintf(err, errlen, "cannot read config %s: %s", path, strerror(errno));
        return -1;
    }
    const int rc = config_load_stream(p, f, path, err, errlen);
    fclose(f);
    return rc;
}

int config_load_stream(ripples_params *p, FILE *f, const char *path, char *err, size_t errlen)
{
    char line[4096], msg[512];
    int lineno = 0, rc = 0;
    while (fgets(line, sizeof line, f)) {
        lineno++;
        size_t len = strlen(line);
        if (len == sizeof line - 1 && line[len - 1] != '\n') {
            snprintf(err, errlen, "%s:%d: line longer than %zu characters", path, lineno, sizeof line - 2);
            rc = -1;
            break;
        }
        /* strip comments: at line start, or after whitespace */
        for (size_t i = 0; i < len; i++)
            if ((line[i] == '#' || line[i] == ';') && (i == 0 || isspace((unsigned char)line[i - 1]))) {
                line[i] = '\0';
                len = i;
                break;
            }
        char t[4096];
        config_trim_copy(t, sizeof t, line, len);
        if (t[0] == '\0' || t[0] == '[')
            continue;
        const char *eq = strchr(t, '=');
        if (!eq) {
            snprintf(err, errlen, "%s:%d: expected 'key = value', got '%.200s'", path, lineno, t);
            rc = -1;
            break;
        }
        if (config_set_pair(p, t, msg, sizeof msg) != 0) {
            /* a bad value: note it and read on, so that one try shows every one */
            append_line(err, errlen, rc == 0, "%s:%d: %s", path, lineno, msg);
            rc = -1;
        }
    }
    if (rc == 0 && ferror(f)) {
        snprintf(err, errlen, "cannot read config %s: %s", path, strerror(errno));
        rc = -1;
    }
    return rc;
}

double params_tau_floor(const ripples_params *p)
{
#ifdef RIPPLES_FLOAT
    int e;
    frexp(fabs(p->h0) + p->noise + 8.0, &e);  /* X = f 2^e, f in [0.5, 1) */
    return ldexp(1.0, e - 24);                /* 2^(floor(log2 X) - 23) */
#else
    (void)p;
    return 0.0;
#endif
}

/* The checks of params_validate; with `all`, every broken rule is reported
 * (one per line of err), else the first only.  Returns 0 or -1. */
static int validate(const ripples_params *p, int all, char *err, size_t errlen)
{
    int bad = 0;
    if (p->precision != BUILD_PRECISION) {
        append_line(err, errlen, !bad, "precision = %s, but this binary stores heights as %s: use %s",
                 p->precision == PRECISION_FLOAT ? "float" : "double", RIPPLES_PRECISION_NAME,
                 p->precision == PRECISION_FLOAT ? "ripples-float (make float)" : "ripples (make)");
        if (!all)
            return -1;
        bad = 1;
    }
    if (p->model == MODEL_SCA && p->tau < params_tau_floor(p)) {
        append_line(err, errlen, !bad, "tau = %g is below the float resolution of the heights: with float "
                 "heights a bond left at tan(theta_r) + one ulp re-topples forever (the move "
                 "rounds to nothing) where |h| 2^-23 > tau; this build needs tau >= %.3g "
                 "(safe while |h| < |h0| + noise + 8) or the double build", p->tau,
                 params_tau_floor(p));
        if (!all)
            return -1;
        bad = 1;
    }
    if (p->capture > 0 && p->capture_rows > p->H) {
        append_line(err, errlen, !bad, "capture_rows = %d is more than the lattice's H = %d rows; "
                 "use capture_rows <= %d (0: automatic)", p->capture_rows, p->H, p->H);
        if (!all)
            return -1;
        bad = 1;
    }
    if (p->frame_every > 0 && p->iters / p->frame_every >= 100000) {
        append_line(err, errlen, !bad, "frame_every = %llu would write %llu frames over %llu iterations; "
                 "the limit is 100000 (raise frame_every)", (unsigned long long)p->frame_every,
                 (unsigned long long)(p->iters / p->frame_every + 1), (unsigned long long)p->iters);
        if (!all)
            return -1;
        bad = 1;
    }
    if (p->scheme == SCHEME_COLOURED) {
        int nb, m;
        uint64_t pl;
        if (p->H < 4) {
            append_line(err, errlen, !bad, "the coloured scheme needs H >= 4 (two bands of two rows); "
                     "H = %d: use --scheme serial", p->H);
            if (!all)
                return -1;
            bad = 1;
        } else if (coloured_geometry(p, &nb, &m, &pl) != 0) {
            append_line(err, errlen, !bad,
                     "bands = %d does not fit H = %d: the coloured scheme needs an even number "
                     "of bands with at least 2 rows each (H >= 4); set bands=0 (auto), another "
                     "even number, or scheme=serial", p->bands, p->H);
            if (!all)
                return -1;
            bad = 1;
        }
    }
    return bad ? -1 : 0;
}

int params_validate(const ripples_params *p, char *err, size_t errlen)
{
    return validate(p, 0, err, errlen);
}

int params_validate_all(const ripples_params *p, char *err, size_t errlen)
{
    return validate(p, 1, err, errlen);
}

int params_warning(const ripples_params *p, char *msg, size_t n)
{
    if (p->scheme == SCHEME_SYNC && p->D > SYNC_D_MAX) {
        snprintf(msg, n, "scheme = sync with D = %g is outside its stable range D <= %g: its "
                 "explicit creep step amplifies a checkerboard by 8D/3 - 1 per step, so NO runs "
                 "blow up (exit 3) and SCA runs stay bounded only by their avalanches "
                 "(docs/speed-vs-accuracy.md)", p->D, SYNC_D_MAX);
        return 1;
    }
    return 0;
}

void config_format(const ripples_params *p, const config_key *k, char *buf, size_t n)
{
    const char *field = (const char *)p + k->offset;
    switch (k->type) {
    case KT_MODEL:
        snprintf(buf, n, "%s", *(const model_kind *)field == MODEL_NO ? "no" : "sca");
        break;
    case KT_SCHEME:
        snprintf(buf, n, "%s", sim_scheme_name(*(const scheme_kind *)field));
        break;
    case KT_STR:
        snprintf(buf, n, "%s", field);
        break;
    case KT_ENUM:
        enum_name(k->unit, *(const int *)field, buf, n);
        break;
    case KT_INT:
        snprintf(buf, n, "%d", *(const int *)field);
        break;
    case KT_U64:
        snprintf(buf, n, "%llu", (unsigned long long)*(const uint64_t *)field);
        break;
    case KT_DOUBLE:
        snprintf(buf, n, "%.17g", *(const double *)field);
        break;
    }
}

void config_write(FILE *f, const ripples_params *p)
{
    char buf[RIPPLES_PATH_MAX + 32];
    for (int i = 0; i < NKEYS; i++) {
        config_format(p, &KEYS[i], buf, sizeof buf);
        fprintf(f, "%-12s = %s\n", KEYS[i].name, buf);
    }
}

/* Contract in config.h. */
int config_report(const char *prefix, const char *msg)
{
    int n = 0;
    for (const char *c = msg; *c; n++) {
        const size_t len = strcspn(c, "\n");
        fprintf(stderr, "%s: %.*s\n", prefix, (int)len, c);
        c += len + (c[len] == '\n');
    }
    return n;
}

/* Contract in config.h. */
void config_print_wrapped(FILE *f, const char *text, int col, int indent, int width)
{
    if (col == 0)
        col = fprintf(f, "%*s", indent, "");
    int fresh = 1; /* nothing printed yet on this line after its start */
    for (const char *c = text; *c;) {
        while (*c == ' ')
            c++;
        const int len = (int)strcspn(c, " ");
        if (len == 0)
            break;
        if (!fresh && col + 1 + len > width) {
            col = fprintf(f, "\n%*s", indent, "") - 1;
            fresh = 1;
        }
        if (!fresh)
            col += fprintf(f, " ");
        col += fprintf(f, "%.*s", len, c);
        fresh = 0;
        c += len;
    }
    fputc('\n', f);
}

void config_print_help(FILE *f)
{
    char range[96];
    fprintf(f, "%-15s %-10s %s\n%16s%s\n", "KEY", "DEFAULT", "VALID", "", "MEANING");
    for (int i = 0; i < NKEYS; i++) {
        range_text(&KEYS[i], range, sizeof range);
        fprintf(f, "%-15s %-10s %s\n", KEYS[i].name, KEYS[i].def[0] ? KEYS[i].def : "\"\"", range);
        config_print_wrapped(f, KEYS[i].help, 0, 16, 80);
    }
}

void config_range_text(const config_key *k, char *buf, size_t n)
{
    range_text(k, buf, n);
}
