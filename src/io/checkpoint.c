/* checkpoint.c - save, read, check and restore a simulation's state
 * (contracts and file layout in checkpoint.h). */
#include "checkpoint.h"

#include <errno.h>
#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>

#include "config.h"
#include "fsutil.h"
#include "version.h"

#if defined(__BYTE_ORDER__) && __BYTE_ORDER__ != __ORDER_LITTLE_ENDIAN__
#error "checkpoints store little-endian float64 heights: a big-endian build needs byte swaps"
#endif

#define MAGIC "RIPPLES-CHECKPOINT\n"
#define HEADER_MAX 65536 /* the header is ~3 KB; anything longer is not ours */

static const char *const STATE_NAMES[] = {"running", "interrupted", "blowup", "finished"};

uint64_t ckpt_fnv(uint64_t h, const void *buf, size_t n)
{
    const unsigned char *b = buf;
    for (size_t i = 0; i < n; i++) {
        h ^= b[i];
        h *= UINT64_C(0x100000001b3);
    }
    return h;
}

/* The keys whose change leaves the next state of the simulation as it is:
 * the run's length and thread count (results do not depend on it), the
 * blow-up guard, where the run starts from (the checkpoint replaces it), and
 * every output.  A key added later is not here, so it must match: safe. */
int ckpt_key_free(const char *name)
{
    static const char *const FREE[] = {
        "iters", "threads", "max_topples", "init", "series_every", "frames", "frame_every",
        "frame_log", "frame_scale", "vmin", "vmax", "zoom", "shade", "observe_every",
        "speed_lag", "track_every", "track_grace", "capture", "capture_defects",
        "capture_every", "capture_from", "capture_before", "capture_after", "capture_rows",
        "checkpoint_every", "snapshots", "snapshot_log",
    };
    for (size_t i = 0; i < sizeof FREE / sizeof FREE[0]; i++)
        if (strcmp(FREE[i], name) == 0)
            return 1;
    return 0;
}

/* FNV-1a of the formatted values of the keys that must match: a one-line
 * fingerprint of the simulation's definition, stored in the header. */
static uint64_t params_hash(const ripples_params *p)
{
    int n;
    const config_key *k = config_keys(&n);
    uint64_t h = CKPT_FNV_INIT;
    char buf[RIPPLES_PATH_MAX + 32];
    for (int i = 0; i < n; i++) {
        if (ckpt_key_free(k[i].name))
            continue;
        config_format(p, &k[i], buf, sizeof buf);
        h = ckpt_fnv(h, k[i].name, strlen(k[i].name) + 1);
        h = ckpt_fnv(h, buf, strlen(buf) + 1);
    }
    return h;
}

/* Writes "name = v0 v1 ...": n integers on one header line. */
static void print_u64s(FILE *f, const char *name, const uint64_t *v, int n)
{
    fprintf(f, "%s =", name);
    for (int i = 0; i < n; i++)
        fprintf(f, " %llu", (unsigned long long)v[i]);
    fputc('\n', f);
}

int ckpt_save(const sim *s, int state, const char *path, char *err, size_t errlen)
{
    const size_t n = (size_t)s->L.W * (size_t)s->L.H;
    double *h = malloc(n * sizeof *h);
    char *hdr = NULL;
    size_t hlen = 0;
    FILE *m = h ? open_memstream(&hdr, &hlen) : NULL;
    if (!m) {
        free(h);
        fs_set_err(err, errlen, "out of memory writing checkpoint %s", path);
        return -1;
    }
    lattice_export(&s->L, h);
    fprintf(m, MAGIC "format = %d\nversion = %s\nbuild = %s\nprecision = %s\nstate = %s\n",
            CKPT_FORMAT, RIPPLES_VERSION, ripples_build(), RIPPLES_PRECISION_NAME,
            STATE_NAMES[state]);
    fprintf(m, "t = %llu\nphase = %llu\ntopples = %llu\nrelax_topples = %llu\ndeferred = %llu\n",
            (unsigned long long)s->t, (unsigned long long)s->phase,
            (unsigned long long)s->topples, (unsigned long long)s->relax_topples,
            (unsigned long long)s->deferred);
    fprintf(m, "relief0 = %a\n", s->relief0);
    print_u64s(m, "rng", s->rng.s, 4);
    print_u64s(m, "aval_size", s->aval.size, AVAL_BINS);
    print_u64s(m, "aval_sand", s->aval.sand, AVAL_BINS);
    const uint64_t counts[4] = {s->aval.quiet, s->aval.cascades, s->aval.sum_size,
                                s->aval.max_size};
    print_u64s(m, "aval_counts", counts, 4);
    fprintf(m, "aval_sum_sand = %a\n", s->aval.sum_sand);
    fprintf(m, "params_hash = %016llx\n[params]\n", (unsigned long long)params_hash(s->p));
    config_write(m, s->p);
    fprintf(m, "[data]\nbytes = %zu\ndata_fnv = %016llx\n", n * sizeof *h,
            (unsigned long long)ckpt_fnv(CKPT_FNV_INIT, h, n * sizeof *h));
    fflush(m);
    fprintf(m, "header_fnv = %016llx\nend\n", (unsigned long long)ckpt_fnv(CKPT_FNV_INIT, hdr, hlen));
    if (fclose(m) != 0) {
        free(hdr);
        free(h);
        fs_set_err(err, errlen, "out of memory writing checkpoint %s", path);
        return -1;
    }
    afile a;
    int rc = afile_open(&a, path, err, errlen);
    if (rc == 0 && (afile_write(&a, hdr, hlen, err, errlen) != 0 ||
                    afile_write(&a, h, n * sizeof *h, err, errlen) != 0)) {
        afile_abort(&a);
        rc = -1;
    } else if (rc == 0) {
        rc = afile_commit(&a, err, errlen);
    }
    free(hdr);
    free(h);
    return rc;
}

/* ---- reading ---- */

typedef struct {
    const char *path;
    char *hdr;             /* the header, NUL-terminated lines */
    const char *name[64], *value[64];
    int n;
    char *err;
    size_t errlen;
} reader;

/* Sets the reader's error: "checkpoint PATH: <message>"; returns -1. */
#ifdef __GNUC__
__attribute__((format(printf, 2, 3)))
#endif
static int fail(reader *r, const char *fmt, ...)
{
    char msg[1024];
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(msg, sizeof msg, fmt, ap);
    va_end(ap);
    fs_set_err(r->err, r->errlen, "checkpoint %s: %s", r->path, msg);
    return -1;
}

/* The value of header line `name` (before [params]), or NULL after an error. */
static const char *field(reader *r, const char *name)
{
    for (int i = 0; i < r->n; i++)
        if (strcmp(r->name[i], name) == 0)
            return r->value[i];
    fail(r, "no '%s' line in the header (a damaged file?)", name);
    return NULL;
}

/* Parses n space-separated unsigned integers of line `name` into v. */
static int field_u64s(reader *r, const char *name, uint64_t *v, int n)
{
    const char *s = field(r, name);
    if (!s)
        return -1;
    for (int i = 0; i < n; i++) {
        char *end;
        while (*s == ' ')
            s++;
        if (*s < '0' || *s > '9')
            return fail(r, "'%s' holds fewer than %d integers", name, n);
        errno = 0;
        v[i] = strtoull(s, &end, 10);
        if (errno == ERANGE)
            return fail(r, "'%s': a value out of range", name);
        s = end;
    }
    while (*s == ' ')
        s++;
    return *s ? fail(r, "'%s' holds more than %d integers", name, n) : 0;
}

/* Parses header line `name` as one double (%a hex floats included, so that
 * relief0 and the sand sum come back bit for bit). */
static int field_double(reader *r, const char *name, double *v)
{
    const char *s = field(r, name);
    char *end;
    if (!s)
        return -1;
    *v = strtod(s, &end);
    return end == s || *end ? fail(r, "'%s = %s' is not a number", name, s) : 0;
}

/* Splits the header (magic line excluded, up to the header_fnv line) into
 * top-level fields and applies the [params] lines to *p.  [data] lines go
 * to the top-level table too. */
static int parse_lines(reader *r, char *s, ripples_params *p)
{
    int section = 0; /* 0 top, 1 params, 2 data */
    char msg[1024];
    params_defaults(p);
    for (char *line = s; *line;) {
        char *nl = strchr(line, '\n');
        if (!nl)
            return fail(r, "a header line without its newline");
        *nl = '\0';
        if (strcmp(line, "[params]") == 0) {
            section = 1;
        } else if (strcmp(line, "[data]") == 0) {
            section = 2;
        } else {
            char *eq = strstr(line, " = ");
            if (!eq)
                return fail(r, "header line '%.80s' is not 'name = value'", line);
            *eq = '\0';
            char *value = eq + 3;
            if (section == 1) {
                char key[64];
                config_trim_copy(key, sizeof key, line, strlen(line));
                if (config_set(p, key, value, msg, sizeof msg) != 0)
                    return fail(r, "%s", msg);
            } else {
                if (r->n == 64)
                    return fail(r, "too many header lines");
                r->name[r->n] = line;
                r->value[r->n++] = value;
            }
        }
        line = nl + 1;
    }
    return 0;
}

/* Refuses (returns -1 with the reader's error) a non-finite height,
 * relief0 or sand sum: ripples writes them only at a blow-up, so elsewhere
 * they come from a file edited with its hashes recomputed, and a run
 * continued from it would compute on NaN. */
static int unfinite(reader *r, const ckpt_data *d)
{
    if (!isfinite(d->relief0) || !isfinite(d->aval.sum_sand))
        return fail(r, "'%s' is not finite, which only a checkpoint written at a blow-up may "
                    "hold (state = blowup); this one says it is not (an edited file?)",
                    isfinite(d->relief0) ? "aval_sum_sand" : "relief0");
    const size_t n = (size_t)d->p.W * (size_t)d->p.H;
    for (size_t i = 0; i < n; i++)
        if (!isfinite(d->h[i]))
            return fail(r, "its height at (x, y) = (%zu, %zu) is not finite, which only a "
                        "checkpoint written at a blow-up may hold (state = blowup); this one "
                        "says it is not (an edited file?)", i % (size_t)d->p.W, i / (size_t)d->p.W);
    return 0;
}

int ckpt_read(const char *path, ckpt_data *d, char *err, size_t errlen)
{
    memset(d, 0, sizeof *d);
    reader r = {.path = path, .err = err, .errlen = errlen};
    FILE *f = fopen(path, "rb");
    if (!f) {
        fs_set_err(err, errlen, "cannot open checkpoint %s: %s", path, strerror(errno));
        return -1;
    }
    struct stat st;
    int rc = -1;
    char *buf = malloc(HEADER_MAX + 1);
    if (!buf || fstat(fileno(f), &st) != 0) {
        fail(&r, "%s", buf ? strerror(errno) : "out of memory");
        goto done;
    }
    const size_t got = fread(buf, 1, HEADER_MAX, f);
    buf[got] = '\0';
    if (got < strlen(MAGIC) || memcmp(buf, MAGIC, strlen(MAGIC)) != 0) {
        fail(&r, "not a ripples checkpoint (it does not begin with the line "
             "'RIPPLES-CHECKPOINT'; ripples run writes them as checkpoint.ckpt or last.ckpt)");
        goto done;
    }
    char *end = NULL;
    for (size_t i = 0; i + 5 <= got; i++)
        if (memcmp(buf + i, "\nend\n", 5) == 0) {
            end = buf + i + 1;
            break;
        }
    char *fnvline = end ? end - 1 : NULL;
    while (fnvline && fnvline > buf && fnvline[-1] != '\n')
        fnvline--;
    if (!end || strncmp(fnvline, "header_fnv = ", 13) != 0) {
        fail(&r, "its header has no 'header_fnv' and 'end' lines (truncated?)");
        goto done;
    }
    const size_t hlen = (size_t)(end + 4 - buf);
    char *tail;
    const unsigned long long want = strtoull(fnvline + 13, &tail, 16);
    if (*tail != '\n' || want != ckpt_fnv(CKPT_FNV_INIT, buf, (size_t)(fnvline - buf))) {
        fail(&r, "its header is damaged (the hash of its lines does not match header_fnv)");
        goto done;
    }
    *fnvline = '\0';
    if (parse_lines(&r, buf + strlen(MAGIC), &d->p) != 0)
        goto done;
    const char *fmt = field(&r, "format"), *ver = field(&r, "version"),
               *build = field(&r, "build"), *state = field(&r, "state");
    if (!fmt || !ver || !build || !state)
        goto done;
    if (strtol(fmt, NULL, 10) != CKPT_FORMAT) {
        fail(&r, "format %s; this ripples (%s) reads format %d only", fmt, RIPPLES_VERSION,
             CKPT_FORMAT);
        goto done;
    }
    if (strcmp(ver, RIPPLES_VERSION) != 0 || strcmp(build, ripples_build()) != 0) {
        fail(&r, "written by another build: ripples %s (%s); this is ripples %s (%s). A run "
             "continues bit for bit only in the build that began it: restart it with that "
             "binary, or start a new run from its lattice (--init)", ver, build,
             RIPPLES_VERSION, ripples_build());
        goto done;
    }
    d->state = -1;
    for (int i = 0; i < 4; i++)
        if (strcmp(state, STATE_NAMES[i]) == 0)
            d->state = i;
    if (d->state < 0) {
        fail(&r, "unknown state '%s'", state);
        goto done;
    }
    uint64_t v[5], counts[4], bytes, dfnv;
    if (field_u64s(&r, "t", &v[0], 1) || field_u64s(&r, "phase", &v[1], 1) ||
        field_u64s(&r, "topples", &v[2], 1) || field_u64s(&r, "relax_topples", &v[3], 1) ||
        field_u64s(&r, "deferred", &v[4], 1) || field_double(&r, "relief0", &d->relief0) ||
        field_u64s(&r, "rng", d->rng.s, 4) || field_u64s(&r, "aval_size", d->aval.size, AVAL_BINS) ||
        field_u64s(&r, "aval_sand", d->aval.sand, AVAL_BINS) ||
        field_u64s(&r, "aval_counts", counts, 4) ||
        field_double(&r, "aval_sum_sand", &d->aval.sum_sand) || field_u64s(&r, "bytes", &bytes, 1))
        goto done;
    const char *fs = field(&r, "data_fnv");
    if (!fs)
        goto done;
    dfnv = strtoull(fs, NULL, 16);
    d->t = v[0], d->phase = v[1], d->topples = v[2], d->relax_topples = v[3], d->deferred = v[4];
    d->aval.quiet = counts[0], d->aval.cascades = counts[1];
    d->aval.sum_size = counts[2], d->aval.max_size = counts[3];
    const size_t n = (size_t)d->p.W * (size_t)d->p.H;
    if (bytes != n * sizeof(double)) {
        fail(&r, "'bytes = %llu' does not match W x H = %d x %d", (unsigned long long)bytes,
             d->p.W, d->p.H);
        goto done;
    }
    if ((uint64_t)st.st_size != hlen + bytes) {
        fail(&r, "%lld bytes where its header promises %llu (%s)", (long long)st.st_size,
             (unsigned long long)(hlen + bytes),
             (uint64_t)st.st_size < hlen + bytes ? "truncated" : "trailing bytes");
        goto done;
    }
    d->h = malloc(bytes);
    if (!d->h) {
        fail(&r, "out of memory for a %d x %d lattice", d->p.W, d->p.H);
        goto done;
    }
    if (fseek(f, (long)hlen, SEEK_SET) != 0 || fread(d->h, 1, bytes, f) != bytes) {
        fail(&r, "cannot read its heights: %s", ferror(f) ? strerror(errno) : "short read");
        goto done;
    }
    if (ckpt_fnv(CKPT_FNV_INIT, d->h, bytes) != dfnv) {
        fail(&r, "its heights are damaged (their hash does not match data_fnv)");
        goto done;
    }
    if (d->state != CKPT_BLOWUP && unfinite(&r, d))
        goto done;
    rc = 0;
done:
    if (rc != 0)
        ckpt_data_free(d);
    free(buf);
    fclose(f);
    return rc;
}

void ckpt_data_free(ckpt_data *d)
{
    free(d->h);
    d->h = NULL;
}

int ckpt_check(const ckpt_data *d, const ripples_params *p, const char *path, int to_run,
               char *err, size_t errlen)
{
    if (d->state == CKPT_BLOWUP) {
        fs_set_err(err, errlen, "checkpoint %s was written at a blow-up (t = %llu): its lattice "
                   "is mid-cascade or non-finite and cannot be continued; restart from the last "
                   "periodic checkpoint.ckpt of that run (checkpoint_every) or inspect "
                   "last.npy", path, (unsigned long long)d->t);
        return -1;
    }
    int n;
    const config_key *k = config_keys(&n);
    char a[RIPPLES_PATH_MAX + 32], b[RIPPLES_PATH_MAX + 32];
    for (int i = 0; i < n; i++) {
        if (ckpt_key_free(k[i].name))
            continue;
        config_format(&d->p, &k[i], a, sizeof a);
        config_format(p, &k[i], b, sizeof b);
        if (strcmp(a, b) != 0) {
            fs_set_err(err, errlen, "checkpoint %s was written with %s = %s, this run has %s = "
                       "%s: a restart continues the same simulation, so only iters, threads, "
                       "max_topples and output keys may change; drop that setting, or start a "
                       "new run from the lattice (--init)", path, k[i].name, a, k[i].name, b);
            return -1;
        }
    }
    if (to_run ? d->t >= p->iters : d->t > p->iters) {
        fs_set_err(err, errlen, "checkpoint %s is at t = %llu, which is %s iters = %llu: "
                   "raise iters (--iters N, or the key iters)", path, (unsigned long long)d->t,
                   to_run ? "not before" : "past", (unsigned long long)p->iters);
        return -1;
    }
    return 0;
}

int ckpt_restore(sim *s, const ripples_params *p, const ckpt_data *d, const atomic_int *stop)
{
    /* the SCA relaxation in sim_init finds a checkpoint's lattice stable (every
     * bond is after each iteration and phase) and leaves it as it is */
    const int rc = sim_init_stop(s, p, d->h, stop);
    if (rc != 0)
        return rc;
    s->t = d->t;
    s->phase = d->phase;
    s->topples = d->topples;
    s->relax_topples = d->relax_topples;
    s->deferred = d->deferred;
    s->relief0 = d->relief0;
    s->rng = d->rng;
    s->aval = d->aval;
    return 0;
}
