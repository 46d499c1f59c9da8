/* fuzz_ckpt.c - libFuzzer target for the checkpoint reader (checkpoint.h).
 * The first byte picks what the rest is:
 *   0  a whole file for ckpt_read;
 *   1  edits (4 bytes each: kind, offset high, offset low, value: xor,
 *      insert, delete, truncate) of a valid checkpoint of an 8 x 6 lattice,
 *      its hashes left as they were: an edited file that ckpt_read accepts
 *      must give exactly the original's state (a change the hashes miss is
 *      garbage accepted silently);
 *   2  the same edits of its header lines, xors or special values (NaN,
 *      infinities, ...) of its heights, then data_fnv and header_fnv
 *      recomputed, so that the parser behind the hashes is reached;
 *   3  a tiny simulation (seed, model, scheme and length from the bytes)
 *      written by ckpt_save and read back: every field bit for bit.
 * Besides: no crash, no leak, no sanitizer report; a refusal has a message
 * and leaves nothing to free; an accepted file (0, 2) has the file's heights,
 * they, relief0 and the sand sum finite unless written at a blow-up, and a
 * state that continues (valid keys, not a blow-up) restores, saves and reads
 * back to itself. */
#include <float.h>
#include <math.h>

#include "checkpoint.h"
#include "fuzz_util.h"
#include "run.h"

#define MAGIC "RIPPLES-CHECKPOINT\n"

/* The state of *s as ckpt_read should give it back. */
static void from_sim(const sim *s, int state, ckpt_data *d)
{
    memset(d, 0, sizeof *d);
    d->p = *s->p;
    d->state = state;
    d->t = s->t, d->phase = s->phase, d->topples = s->topples;
    d->relax_topples = s->relax_topples, d->deferred = s->deferred;
    d->relief0 = s->relief0;
    d->rng = s->rng;
    d->aval = s->aval;
    d->h = malloc((size_t)s->L.W * (size_t)s->L.H * sizeof *d->h);
    FUZZ_ASSERT(d->h != NULL, "malloc");
    lattice_export(&s->L, d->h);
}

/* Asserts that a and b hold the same state, bit for bit. */
static void same_ckpt(const ckpt_data *a, const ckpt_data *b)
{
    same_params(&a->p, &b->p);
    FUZZ_ASSERT(a->state == b->state, "state");
    FUZZ_ASSERT(a->t == b->t && a->phase == b->phase, "t and phase");
    FUZZ_ASSERT(a->topples == b->topples && a->relax_topples == b->relax_topples &&
                    a->deferred == b->deferred, "counters");
    FUZZ_ASSERT(memcmp(&a->relief0, &b->relief0, sizeof a->relief0) == 0, "relief0");
    FUZZ_ASSERT(memcmp(&a->rng, &b->rng, sizeof a->rng) == 0, "rng");
    FUZZ_ASSERT(memcmp(a->aval.size, b->aval.size, sizeof a->aval.size) == 0 &&
                    memcmp(a->aval.sand, b->aval.sand, sizeof a->aval.sand) == 0 &&
                    a->aval.quiet == b->aval.quiet && a->aval.cascades == b->aval.cascades &&
                    a->aval.sum_size == b->aval.sum_size && a->aval.max_size == b->aval.max_size &&
                    memcmp(&a->aval.sum_sand, &b->aval.sum_sand, sizeof a->aval.sum_sand) == 0,
                "avalanche statistics");
    const size_t n = (size_t)a->p.W * (size_t)a->p.H;
    FUZZ_ASSERT(memcmp(a->h, b->h, n * sizeof *a->h) == 0, "heights");
}

/* ckpt_save of *s then ckpt_read: asserts that it gives *s's state back. */
static void save_read(const sim *s, int state)
{
    char path[RIPPLES_PATH_MAX], err[4096];
    fuzz_path(path, sizeof path, "rt.ckpt");
    FUZZ_ASSERT(ckpt_save(s, state, path, err, sizeof err) == 0, "ckpt_save succeeds");
    ckpt_data want, got;
    from_sim(s, state, &want);
    if (ckpt_read(path, &got, err, sizeof err) != 0) {
        fprintf(stderr, "refused: %s\n", err);
        FUZZ_ASSERT(0, "a saved checkpoint reads back");
    }
    same_ckpt(&want, &got);
    ckpt_data_free(&want);
    ckpt_data_free(&got);
}

/* The reference checkpoint (built once): its file and its state. */
typedef struct {
    ripples_params p;
    unsigned char *file;
    size_t len, body, hash_at; /* body: after the magic line; hash_at: the header_fnv line */
    ckpt_data d;
} reference;

static const reference *ref_get(void)
{
    static reference r;
    static int done;
    if (done)
        return &r;
    done = 1;
    params_defaults(&r.p);
    r.p.W = 8, r.p.H = 6, r.p.iters = 2000, r.p.threads = 1;
    sim s;
    FUZZ_ASSERT(sim_init(&s, &r.p, NULL) == 0, "the reference sim starts");
    FUZZ_ASSERT(sim_advance(&s, 700, r.p.iters) == 0, "the reference sim advances");
    char path[RIPPLES_PATH_MAX], err[4096];
    fuzz_path(path, sizeof path, "ref.ckpt");
    FUZZ_ASSERT(ckpt_save(&s, CKPT_RUNNING, path, err, sizeof err) == 0, "reference saved");
    r.file = fuzz_read_file(path, &r.len);
    from_sim(&s, CKPT_RUNNING, &r.d);
    sim_free(&s);
    r.body = strlen(MAGIC);
    const char *at = strstr((const char *)r.file, "\nheader_fnv = ");
    FUZZ_ASSERT(at != NULL, "the reference has a header_fnv line");
    r.hash_at = (size_t)(at + 1 - (const char *)r.file);
    return &r;
}

/* Applies the edits in ops (4 bytes each: kind, offset high and low, value)
 * to the bytes b[lo, n) of b (capacity cap) and returns the new n. */
static size_t apply_edits(unsigned char *b, size_t lo, size_t n, size_t cap, const uint8_t *ops,
                          size_t nops)
{
    for (size_t i = 0; i + 4 <= nops; i += 4) {
        const size_t span = n - lo;
        const size_t at = lo + (span ? ((size_t)ops[i + 1] << 8 | ops[i + 2]) % span : 0);
        const uint8_t v = ops[i + 3];
        switch (ops[i] % 4) {
        case 0:
            if (span)
                b[at] ^= v ? v : 1;
            break;
        case 1:
            if (n < cap) {
                memmove(b + at + 1, b + at, n - at);
                b[at] = v;
                n++;
            }
            break;
        case 2:
            if (span) {
                memmove(b + at, b + at + 1, n - at - 1);
                n--;
            }
            break;
        default:
            n = at;
            break;
        }
    }
    return n;
}

/* Writes the n bytes of a candidate file, reads it with ckpt_read and
 * asserts what a refusal or an acceptance must look like; returns 1 with *d
 * filled when it was accepted. */
static int read_candidate(const unsigned char *file, size_t n, ckpt_data *d)
{
    char path[RIPPLES_PATH_MAX], err[4096];
    fuzz_path(path, sizeof path, "in.ckpt");
    fuzz_write_file(path, file, n);
    err[0] = '\0';
    if (ckpt_read(path, d, err, sizeof err) != 0) {
        FUZZ_ASSERT(d->h == NULL && err[0] != '\0', "a refusal leaves nothing and says why");
        return 0;
    }
    FUZZ_ASSERT(d->h != NULL && d->state >= 0 && d->state <= CKPT_FINISHED, "accepted state");
    const size_t bytes = (size_t)d->p.W * (size_t)d->p.H * sizeof *d->h;
    FUZZ_ASSERT(bytes <= n && memcmp(d->h, file + n - bytes, bytes) == 0,
                "the heights are the file's last W x H x 8 bytes");
    FUZZ_ASSERT(d->state == CKPT_BLOWUP || (isfinite(d->relief0) && isfinite(d->aval.sum_sand)),
                "relief0 and the sand sum finite unless written at a blow-up");
    if (d->state != CKPT_BLOWUP)
        for (size_t i = 0; i < bytes / sizeof *d->h; i++)
            FUZZ_ASSERT(isfinite(d->h[i]), "heights finite unless written at a blow-up");
    return 1;
}

/* An accepted state that a run could continue: restored, saved and read
 * back, it must give itself (the restored sim's state) again.  The guard
 * against a runaway relaxation is lowered (a key a restart may change). */
static void continue_accepted(const ckpt_data *d)
{
    ripples_params q = d->p;
    char err[4096];
    q.threads = 1;
    q.max_topples = 20000;
    if (d->state == CKPT_BLOWUP || params_validate(&q, err, sizeof err) != 0)
        return;
    run_resolve(&q);
    if (ckpt_check(d, &q, "fuzz", 0, err, sizeof err) != 0)
        return;
    sim s;
    if (ckpt_restore(&s, &q, d, NULL) != 0)
        return;
    save_read(&s, d->state);
    sim_free(&s);
}

/* Mode 2: edits of the reference's header lines (op kinds 0-3) or heights
 * (kinds 4-6: xor a byte; 7: set a height to NaN, an infinity, -0, the
 * largest or the smallest double), then both hashes recomputed. */
static void edit_rehashed(const uint8_t *ops, size_t nops)
{
    const reference *r = ref_get();
    const size_t dlen = r->len - r->hash_at - strlen("header_fnv = 0123456789abcdef\nend\n");
    const size_t cap = r->hash_at + nops / 4 + 64 + dlen;
    unsigned char *b = malloc(cap), *data = malloc(dlen);
    FUZZ_ASSERT(b && data, "malloc");
    memcpy(b, r->file, r->hash_at);
    memcpy(data, r->file + r->len - dlen, dlen);
    size_t n = r->hash_at;
    int data_edited = 0;
    static const double special[] = {NAN, INFINITY, -INFINITY, -0.0, DBL_MAX, DBL_TRUE_MIN};
    for (size_t i = 0; i + 4 <= nops; i += 4) {
        const size_t at = ((size_t)ops[i + 1] << 8 | ops[i + 2]) % dlen;
        if (ops[i] % 8 == 7) {
            const double v = special[ops[i + 3] % (sizeof special / sizeof special[0])];
            memcpy(data + at / sizeof v * sizeof v, &v, sizeof v);
            data_edited = 1;
        } else if (ops[i] % 8 >= 4) {
            data[at] ^= ops[i + 3] ? ops[i + 3] : 1;
            data_edited = 1;
        } else {
            n = apply_edits(b, r->body, n, cap - dlen - 64, ops + i, 4);
        }
    }
    char hex[17];
    if (data_edited) {
        snprintf(hex, sizeof hex, "%016llx", (unsigned long long)ckpt_fnv(CKPT_FNV_INIT, data, dlen));
        for (size_t i = 0; i + 12 + 16 <= n; i++)
            if ((i == 0 || b[i - 1] == '\n') && memcmp(b + i, "data_fnv = ", 11) == 0) {
                memcpy(b + i + 11, hex, 16);
                break;
            }
    }
    n += (size_t)snprintf((char *)b + n, 64, "header_fnv = %016llx\nend\n",
                          (unsigned long long)ckpt_fnv(CKPT_FNV_INIT, b, n));
    memcpy(b + n, data, dlen);
    n += dlen;
    ckpt_data d;
    if (read_candidate(b, n, &d)) {
        continue_accepted(&d);
        ckpt_data_free(&d);
    }
    free(data);
    free(b);
}

/* Mode 3: a tiny simulation chosen by the bytes, saved and read back. */
static void round_trip(const uint8_t *data, size_t size)
{
    ripples_params p;
    params_defaults(&p);
    p.W = 8, p.H = 6, p.threads = 1, p.iters = 400;
    uint8_t b[10] = {0};
    memcpy(b, data, size < sizeof b ? size : sizeof b);
    memcpy(&p.seed, b, sizeof p.seed);
    p.model = b[8] & 1 ? MODEL_SCA : MODEL_NO;
    p.scheme = (b[8] >> 1) % 3;
    char err[4096];
    FUZZ_ASSERT(params_validate(&p, err, sizeof err) == 0, "the tiny run's parameters are valid");
    run_resolve(&p);
    sim s;
    FUZZ_ASSERT(sim_init(&s, &p, NULL) == 0, "the tiny sim starts");
    FUZZ_ASSERT(sim_advance(&s, b[9] + 1u, p.iters) == 0, "the tiny sim advances");
    save_read(&s, s.t >= p.iters ? CKPT_FINISHED : CKPT_RUNNING);
    sim_free(&s);
}

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    if (size < 1)
        return 0;
    const uint8_t *rest = data + 1;
    const size_t nrest = size - 1;
    ckpt_data d;
    switch (data[0] % 4) {
    case 0:
        if (read_candidate(rest, nrest, &d)) {
            continue_accepted(&d);
            ckpt_data_free(&d);
        }
        break;
    case 1: {
        const reference *r = ref_get();
        const size_t cap = r->len + nrest / 4;
        unsigned char *b = malloc(cap);
        FUZZ_ASSERT(b != NULL, "malloc");
        memcpy(b, r->file, r->len);
        const size_t n = apply_edits(b, 0, r->len, cap, rest, nrest);
        if (read_candidate(b, n, &d)) {
            same_ckpt(&r->d, &d);
            ckpt_data_free(&d);
        }
        free(b);
        break;
    }
    case 2:
        edit_rehashed(rest, nrest);
        break;
    default:
        round_trip(rest, nrest);
        break;
    }
    return 0;
}
