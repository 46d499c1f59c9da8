/* test_lib.c - the public C API (ripples.h) and the checkpoint files behind
 * it: a save and a load in the middle of a run end where the run ends in one
 * go, for both models, every scheme and thread counts; every damaged file is
 * refused with a message; the API's contracts (errors returned with the key's
 * name, stages, the heights view, the observables). */
#include <math.h>
#include <signal.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "checkpoint.h"
#include "harness.h"
#include "ripples.h"

/* A handle from "key", "value", ... pairs (NULL-terminated); NULL on failure
 * with the message printed, so that the failing check says why. */
static ripples_sim *make(const char *const *kv)
{
    const char *keys[32], *values[32];
    int n = 0;
    for (; kv[2 * n]; n++) {
        keys[n] = kv[2 * n];
        values[n] = kv[2 * n + 1];
    }
    char err[512];
    ripples_sim *s = ripples_create(keys, values, n, err, sizeof err);
    if (!s)
        fprintf(stderr, "  ripples_create: %s\n", err);
    return s;
}

static char tmpdir[64];

/* A path in this test's scratch folder (one of 8 buffers used in turn, so
 * that a few may be held at once). */
static const char *scratch(const char *name)
{
    static char paths[8][128];
    static int next;
    char *path = paths[next++ % 8];
    if (!tmpdir[0]) {
        strcpy(tmpdir, "/tmp/ripples-test-lib-XXXXXX");
        if (!mkdtemp(tmpdir))
            abort();
    }
    snprintf(path, sizeof paths[0], "%s/%s", tmpdir, name);
    return path;
}

/* The final checksum of a run of `iters` in one go against one saved at
 * `half`, freed, loaded (with `overrides`) and finished. */
static void restart_case(test_ctx *ctx, const char *model, const char *scheme,
                         const char *threads, const char *overrides)
{
    const char *kv[] = {"model", model, "scheme", scheme, "threads", threads, "W", "40",
                        "H", "24", "iters", "200000", "seed", "5", NULL};
    ripples_sim *a = make(kv), *b = make(kv);
    CHECK(ctx, a && b);
    if (!a || !b)
        return;
    CHECK(ctx, ripples_advance(a, 200000, NULL, NULL) == RIPPLES_OK);
    CHECK(ctx, ripples_advance(b, 100000, NULL, NULL) == RIPPLES_OK);
    const uint64_t tb = ripples_time(b);
    CHECK(ctx, ripples_save(b, scratch("half.ckpt")) == RIPPLES_OK);
    ripples_free(b);
    char err[1024];
    ripples_sim *c = ripples_load(scratch("half.ckpt"), overrides, NULL, err, sizeof err);
    CHECK(ctx, c != NULL);
    if (!c) {
        fprintf(stderr, "  %s\n", err);
        ripples_free(a);
        return;
    }
    CHECK(ctx, ripples_time(c) == tb);
    CHECK(ctx, ripples_advance(c, 200000, NULL, NULL) == RIPPLES_OK);
    if (ripples_checksum(a) != ripples_checksum(c))
        fprintf(stderr, "  %s %s threads %s -> %s: %016llx in one go, %016llx restarted\n",
                model, scheme, threads, overrides ? overrides : "", 
                (unsigned long long)ripples_checksum(a), (unsigned long long)ripples_checksum(c));
    CHECK(ctx, ripples_checksum(a) == ripples_checksum(c));
    CHECK(ctx, ripples_time(a) == 200000 && ripples_time(c) == 200000);
    ripples_free(a);
    ripples_free(c);
}

static void restart_bit_identical(test_ctx *ctx)
{
    const char *models[] = {"no", "sca"};
    for (int m = 0; m < 2; m++) {
        restart_case(ctx, models[m], "serial", "1", NULL);
        restart_case(ctx, models[m], "coloured", "1", "threads = 3");
        restart_case(ctx, models[m], "coloured", "2", "threads = 1");
        restart_case(ctx, models[m], "sync", "2", NULL);
    }
}

/* A stop asked for by the progress callback leaves a whole state: advancing
 * on from there ends where the uninterrupted run ends. */
static int stop_once(uint64_t t, uint64_t target, void *user)
{
    (void)target;
    int *calls = user;
    return ++*calls == 1 && t > 0;
}

static void progress_stop(test_ctx *ctx)
{
    const char *kv[] = {"W", "64", "H", "32", "iters", "1e6", "seed", "2", "threads", "2", NULL};
    ripples_sim *a = make(kv), *b = make(kv);
    CHECK(ctx, a && b);
    if (!a || !b)
        return;
    int calls = 0;
    CHECK(ctx, ripples_advance(a, 1000000, stop_once, &calls) == RIPPLES_STOPPED);
    CHECK(ctx, calls == 1 && ripples_time(a) > 0 && ripples_time(a) < 1000000);
    CHECK(ctx, ripples_advance(a, 1000000, stop_once, &calls) == RIPPLES_OK);
    CHECK(ctx, ripples_advance(b, 1000000, NULL, NULL) == RIPPLES_OK);
    CHECK(ctx, ripples_checksum(a) == ripples_checksum(b));
    ripples_free(a);
    ripples_free(b);
}

static void spit(const char *path, const void *b, size_t n)
{
    FILE *f = fopen(path, "wb");
    if (f) {
        fwrite(b, 1, n, f);
        fclose(f);
    }
}

/* Loading `path` fails, and the message contains `want`. */
static void expect_refused(test_ctx *ctx, const char *path, const char *overrides,
                           const char *want)
{
    char err[2048] = "";
    int code = 0;
    ripples_sim *s = ripples_load(path, overrides, &code, err, sizeof err);
    CHECK(ctx, s == NULL);
    /* a refused override is the caller's value, anything else the file's */
    CHECK(ctx, code == (overrides ? RIPPLES_EINVAL : RIPPLES_EIO));
    if (!strstr(err, want))
        fprintf(stderr, "  wanted '%s' in: %s\n", want, err);
    CHECK(ctx, strstr(err, want) != NULL);
    ripples_free(s);
}

/* Rewrites header line `line` (its whole text, "name = value") to `with`
 * and fixes header_fnv, so that only the checks after the hash see it. */
static void rewrite_line(const unsigned char *b, size_t n, const char *line, const char *with,
                         const char *out)
{
    const char *p = strstr((const char *)b, line);
    const char *fnv = strstr((const char *)b, "header_fnv = ");
    if (!p || !fnv)
        return;
    size_t pre = (size_t)(p - (const char *)b), head = (size_t)(fnv - (const char *)b);
    char *o = malloc(n + strlen(with) + 64);
    size_t k = 0;
    memcpy(o, b, pre);
    k = pre;
    memcpy(o + k, with, strlen(with));
    k += strlen(with);
    const size_t rest = head - pre - strlen(line);
    memcpy(o + k, p + strlen(line), rest);
    k += rest;
    k += (size_t)sprintf(o + k, "header_fnv = %016llx\nend\n",
                         (unsigned long long)ckpt_fnv(CKPT_FNV_INIT, o, k));
    const char *data = strstr(fnv, "\nend\n") + 5;
    const size_t dn = n - (size_t)((const unsigned char *)data - b);
    memcpy(o + k, data, dn);
    spit(out, o, k + dn);
    free(o);
}

/* Copies the header line of b that begins with `name` (its newline left
 * out) into out (n bytes); "" when there is none. */
static void header_line(const unsigned char *b, const char *name, char *out, size_t n)
{
    const char *p = strstr((const char *)b, name);
    size_t k = p ? strcspn(p, "\n") : 0;
    k = k < n ? k : n - 1;
    memcpy(out, p ? p : "", k);
    out[k] = '\0';
}

static void malformed_refused(test_ctx *ctx)
{
    const char *kv[] = {"W", "30", "H", "20", "iters", "50000", "model", "sca", NULL};
    ripples_sim *s = make(kv);
    CHECK(ctx, s != NULL);
    if (!s)
        return;
    CHECK(ctx, ripples_advance(s, 20000, NULL, NULL) == RIPPLES_OK);
    const char *good = scratch("good.ckpt"), *bad = scratch("bad.ckpt");
    CHECK(ctx, ripples_save(s, good) == RIPPLES_OK);
    char tline[64];
    snprintf(tline, sizeof tline, "\nt = %llu\n", (unsigned long long)ripples_time(s));
    ripples_free(s);
    size_t n = 0;
    unsigned char *b = (unsigned char *)test_read_file(good, &n);
    CHECK(ctx, b && n > 30 * 20 * 8);
    if (!b)
        return;
    b[n] = '\0';
    const size_t hlen = n - 30 * 20 * 8;
    expect_refused(ctx, scratch("missing.ckpt"), NULL, "cannot open");
    const size_t cuts[] = {0, 5, 40, hlen / 2, hlen - 3, hlen, hlen + 100, n - 1};
    for (size_t i = 0; i < sizeof cuts / sizeof cuts[0]; i++) {
        spit(bad, b, cuts[i]);
        expect_refused(ctx, bad, NULL, cuts[i] < 19 ? "not a ripples checkpoint"
                       : cuts[i] < hlen ? "truncated" : "truncated");
    }
    unsigned char *c = malloc(n + 8);
    memcpy(c, b, n);
    memcpy(c + n, "garbage", 7);
    spit(bad, c, n + 7);
    expect_refused(ctx, bad, NULL, "trailing bytes");
    memcpy(c, b, n);
    c[hlen / 2] ^= 0x20; /* a header byte */
    spit(bad, c, n);
    expect_refused(ctx, bad, NULL, "header is damaged");
    memcpy(c, b, n);
    c[hlen + 123] ^= 0x01; /* a height's last bit */
    spit(bad, c, n);
    expect_refused(ctx, bad, NULL, "heights are damaged");
    spit(bad, "hello world\n", 12);
    expect_refused(ctx, bad, NULL, "not a ripples checkpoint");
    /* non-finite values with their hashes recomputed (an edited file) */
    char old[128], with[128];
    header_line(b, "relief0 = ", old, sizeof old);
    rewrite_line(b, n, old, "relief0 = nan", bad);
    expect_refused(ctx, bad, NULL, "'relief0' is not finite");
    header_line(b, "aval_sum_sand = ", old, sizeof old);
    rewrite_line(b, n, old, "aval_sum_sand = inf", bad);
    expect_refused(ctx, bad, NULL, "'aval_sum_sand' is not finite");
    memcpy(c, b, n);
    c[n] = '\0';
    const double nan_height = NAN;
    memcpy(c + hlen + (30 + 3) * sizeof nan_height, &nan_height, sizeof nan_height);
    header_line(c, "data_fnv = ", old, sizeof old);
    snprintf(with, sizeof with, "data_fnv = %016llx",
             (unsigned long long)ckpt_fnv(CKPT_FNV_INIT, c + hlen, n - hlen));
    rewrite_line(c, n, old, with, bad);
    expect_refused(ctx, bad, NULL, "height at (x, y) = (3, 1) is not finite");
    free(c);
    /* another build, a blow-up, a key that would change the simulation */
    char line[2048];
    snprintf(line, sizeof line, "build = %s", ripples_build_id());
    rewrite_line(b, n, line, "build = gcc 99; commit deadbeef", bad);
    expect_refused(ctx, bad, NULL, "written by another build");
    rewrite_line(b, n, "state = running", "state = blowup", bad);
    expect_refused(ctx, bad, NULL, "written at a blow-up");
    rewrite_line(b, n, "format = 1", "format = 9", bad);
    expect_refused(ctx, bad, NULL, "format 9");
    remove(bad);
    rewrite_line(b, n, tline, "\nt = x\n", bad);
    expect_refused(ctx, bad, NULL, "'t'");
    expect_refused(ctx, good, "delta = 5", "delta = 12.5, this run has delta = 5");
    expect_refused(ctx, good, "iters = 100", "raise iters");
    expect_refused(ctx, good, "no_such_key = 1", "unknown key 'no_such_key'");
    /* the keys that may change do */
    char err[1024];
    ripples_sim *l = ripples_load(good, "iters = 60000\nthreads = 2\nframes = 3", NULL, err, sizeof err);
    CHECK(ctx, l != NULL);
    if (l) {
        char v[64];
        CHECK(ctx, ripples_get(l, "iters", v, sizeof v) == 0 && strcmp(v, "60000") == 0);
        CHECK(ctx, ripples_advance(l, 60000, NULL, NULL) == RIPPLES_OK);
    }
    ripples_free(l);
    free(b);
}

static void api_contracts(test_ctx *ctx)
{
    ripples_sim *s = ripples_new();
    CHECK(ctx, s != NULL);
    if (!s)
        return;
    CHECK(ctx, ripples_api_version() == RIPPLES_API_VERSION);
    CHECK(ctx, ripples_key_name(0) && strcmp(ripples_key_name(0), "model") == 0);
    CHECK(ctx, ripples_key_name(100000) == NULL);
    CHECK(ctx, ripples_set(s, "delat", "3") == RIPPLES_EINVAL);
    CHECK(ctx, strstr(ripples_error(s), "delat") != NULL);
    CHECK(ctx, ripples_set(s, "D", "7") == RIPPLES_EINVAL);
    CHECK(ctx, strstr(ripples_error(s), "D = 7 is out of range") != NULL);
    CHECK(ctx, ripples_set_ini(s, "[run]\nW = 48 # wide\n; note\nH = 36\n") == RIPPLES_OK);
    CHECK(ctx, ripples_set_ini(s, "W = 40\nbogus\n") == RIPPLES_EINVAL);
    CHECK(ctx, strstr(ripples_error(s), "INI text:2:") != NULL);
    CHECK(ctx, ripples_advance(s, 10, NULL, NULL) == RIPPLES_ESTATE);
    CHECK(ctx, ripples_set(s, "iters", "1e5") == RIPPLES_OK);
    CHECK(ctx, ripples_start(s) == RIPPLES_OK);
    CHECK(ctx, ripples_set(s, "W", "10") == RIPPLES_ESTATE);
    CHECK(ctx, ripples_advance(s, 200000, NULL, NULL) == RIPPLES_EINVAL);
    CHECK(ctx, strstr(ripples_error(s), "past iters") != NULL);
    char v[64];
    CHECK(ctx, ripples_get(s, "W", v, sizeof v) == 0 && strcmp(v, "40") == 0);
    CHECK(ctx, ripples_get(s, "bands", v, sizeof v) == 0 && strcmp(v, "0") != 0); /* resolved */
    CHECK(ctx, ripples_get(s, "nope", v, sizeof v) == RIPPLES_EINVAL);
    CHECK(ctx, ripples_advance(s, 50000, NULL, NULL) == RIPPLES_OK);
    /* the view is the live lattice, row stride and all */
    ripples_view view;
    CHECK(ctx, ripples_heights(s, &view) == RIPPLES_OK);
    CHECK(ctx, view.W == 40 && view.H == 36 && view.stride >= 40);
    double *dense = malloc(40 * 36 * sizeof *dense);
    CHECK(ctx, ripples_copy_heights(s, dense) == RIPPLES_OK);
    int same = view.elem_size == (int)sizeof(double);
    for (int y = 0; same && y < 36; y++)
        for (int x = 0; x < 40; x++)
            if (((const double *)view.data)[y * view.stride + x] != dense[y * 40 + x])
                same = 0;
    CHECK(ctx, same);
    /* observables of the live lattice = those of the same array with a stride */
    ripples_measures live, arr;
    CHECK(ctx, ripples_observe(s, -1, &live) == RIPPLES_OK);
    CHECK(ctx, ripples_analyze((const double *)view.data, 40, 36, view.stride, -1, &arr, NULL, 0)
                   == RIPPLES_OK);
    CHECK(ctx, live.n == arr.n && live.n > 20);
    int wl = -1;
    for (int i = 0; i < live.n && i < arr.n; i++) {
        CHECK(ctx, strcmp(live.m[i].name, arr.m[i].name) == 0);
        CHECK(ctx, live.m[i].value == arr.m[i].value ||
                       (live.m[i].value != live.m[i].value && arr.m[i].value != arr.m[i].value));
        if (strcmp(live.m[i].name, "wavelength") == 0)
            wl = i;
    }
    CHECK(ctx, wl >= 0 && live.m[wl].value > 0);
    char err[256];
    CHECK(ctx, ripples_analyze(dense, 2, 36, 2, -1, &arr, err, sizeof err) == RIPPLES_EINVAL);
    CHECK(ctx, strstr(err, "W = 2") != NULL);
    free(dense);
    ripples_free(s);
    /* creation failures come back as text, with the key */
    const char *k[] = {"model"}, *val[] = {"granite"};
    CHECK(ctx, ripples_create(k, val, 1, err, sizeof err) == NULL);
    CHECK(ctx, strstr(err, "model = 'granite' is not one of no|sca") != NULL);
    CHECK(ctx, ripples_create_ini("init = /nonexistent.npy\n", err, sizeof err) == NULL);
    CHECK(ctx, strstr(err, "/nonexistent.npy") != NULL);
    ripples_free(NULL);
}

/* A blow-up is returned, not printed and not fatal; the handle then refuses
 * to advance but can still be read. */
static void blowup_returned(test_ctx *ctx)
{
    const char *kv[] = {"scheme", "sync", "D", "1.5", "model", "no", "W", "16", "H", "16",
                        "iters", "1e7", NULL};
    ripples_sim *s = make(kv);
    CHECK(ctx, s != NULL);
    if (!s)
        return;
    CHECK(ctx, ripples_advance(s, 10000000, NULL, NULL) == RIPPLES_EBLOWUP);
    CHECK(ctx, strstr(ripples_error(s), "blow-up") != NULL);
    CHECK(ctx, ripples_advance(s, 10000000, NULL, NULL) == RIPPLES_ESTATE);
    CHECK(ctx, ripples_save(s, scratch("blown.ckpt")) == RIPPLES_OK);
    expect_refused(ctx, scratch("blown.ckpt"), NULL, "blow-up");
    ripples_free(s);
}

/* The handle the SIGUSR1 handler of stop_request stops: a test's global,
 * as a command's signal handler needs one. */
static ripples_sim *volatile signalled;

static void on_usr1(int sig)
{
    (void)sig;
    ripples_stop(signalled);
}

/* The progress callback of stop_request: raises SIGUSR1 at its first call,
 * whose handler asks for the stop; it never asks itself. */
static int raise_once(uint64_t t, uint64_t target, void *user)
{
    (void)t;
    (void)target;
    int *calls = user;
    if (++*calls == 1)
        raise(SIGUSR1);
    return 0;
}

/* A stop asked for by ripples_stop from a signal handler: the advance returns
 * RIPPLES_STOPPED within a poll, the request stays until cleared, a
 * checkpoint says "interrupted", and once cleared the run goes on to where
 * the uninterrupted run ends (NO: a stop never cuts a cascade). */
static void stop_request(test_ctx *ctx)
{
    const char *schemes[] = {"serial", "coloured"};
    for (int k = 0; k < 2; k++) {
        const char *kv[] = {"model", "no", "scheme", schemes[k], "W", "48", "H", "32",
                            "iters", "3e6", "seed", "4", "threads", "2", NULL};
        ripples_sim *a = make(kv), *b = make(kv);
        CHECK(ctx, a && b);
        if (!a || !b)
            return;
        signalled = a;
        signal(SIGUSR1, on_usr1);
        int calls = 0;
        CHECK(ctx, !ripples_stop_requested(a));
        CHECK(ctx, ripples_advance(a, 3000000, raise_once, &calls) == RIPPLES_STOPPED);
        CHECK(ctx, ripples_stop_requested(a));
        /* the callback comes after the first chunk, the stop within the next */
        CHECK(ctx, calls == 1 && ripples_time(a) > 0 && ripples_time(a) < 3000000);
        CHECK(ctx, strstr(ripples_error(a), "stopped at iteration") != NULL);
        const uint64_t t1 = ripples_time(a);
        CHECK(ctx, ripples_advance(a, 3000000, NULL, NULL) == RIPPLES_STOPPED); /* it stays */
        ripples_counts c;
        CHECK(ctx, ripples_counters(a, &c) == RIPPLES_OK && !c.unstable && !c.blown);
        CHECK(ctx, ripples_save(a, scratch("stopped.ckpt")) == RIPPLES_OK);
        char err[512];
        ckpt_data d;
        CHECK(ctx, ckpt_read(scratch("stopped.ckpt"), &d, err, sizeof err) == 0);
        CHECK(ctx, d.state == CKPT_INTERRUPTED && d.t >= t1);
        ckpt_data_free(&d);
        ripples_clear_stop(a);
        CHECK(ctx, !ripples_stop_requested(a));
        CHECK(ctx, ripples_advance(a, 3000000, NULL, NULL) == RIPPLES_OK);
        CHECK(ctx, ripples_advance(b, 3000000, NULL, NULL) == RIPPLES_OK);
        CHECK(ctx, ripples_checksum(a) == ripples_checksum(b));
        signal(SIGUSR1, SIG_DFL);
        ripples_free(a);
        ripples_free(b);
    }
    /* a stop before the initial heights are complete leaves the handle
     * configured: cleared, it starts */
    ripples_sim *s = ripples_new();
    CHECK(ctx, s != NULL);
    if (!s)
        return;
    ripples_stop(s);
    CHECK(ctx, ripples_start(s) == RIPPLES_STOPPED);
    CHECK(ctx, ripples_time(s) == 0 && ripples_checksum(s) == 0);
    ripples_clear_stop(s);
    CHECK(ctx, ripples_start(s) == RIPPLES_OK);
    ripples_free(s);
}

/* ripples_advance_unchecked leaves the heights' blow-up to ripples_check,
 * which finds it, blows the handle up and fills the measures; on a healthy
 * run both advances end alike and ripples_check measures what
 * ripples_lattice_stats does. */
static void check_separate(test_ctx *ctx)
{
    const char *kv[] = {"scheme", "sync", "D", "1.5", "model", "no", "W", "16", "H", "16",
                        "iters", "2e6", NULL};
    ripples_sim *s = make(kv);
    CHECK(ctx, s != NULL);
    if (!s)
        return;
    ripples_stats st;
    CHECK(ctx, ripples_check(s, &st) == RIPPLES_OK && st.finite);
    CHECK(ctx, ripples_advance_unchecked(s, 2000000, NULL, NULL) == RIPPLES_OK);
    CHECK(ctx, ripples_time(s) == 2000000);
    CHECK(ctx, ripples_check(s, &st) == RIPPLES_EBLOWUP);
    CHECK(ctx, strstr(ripples_error(s), "blow-up") != NULL);
    CHECK(ctx, !st.finite || st.relief > 1e6);
    ripples_counts c;
    CHECK(ctx, ripples_counters(s, &c) == RIPPLES_OK && c.blown);
    CHECK(ctx, ripples_advance(s, 2000000, NULL, NULL) == RIPPLES_ESTATE);
    ripples_free(s);

    const char *ok[] = {"W", "40", "H", "30", "iters", "4e5", "seed", "6", NULL};
    ripples_sim *a = make(ok), *b = make(ok);
    CHECK(ctx, a && b);
    if (!a || !b)
        return;
    CHECK(ctx, ripples_advance(a, 400000, NULL, NULL) == RIPPLES_OK);
    CHECK(ctx, ripples_advance_unchecked(b, 400000, NULL, NULL) == RIPPLES_OK);
    CHECK(ctx, ripples_checksum(a) == ripples_checksum(b));
    ripples_stats s1, s2;
    CHECK(ctx, ripples_lattice_stats(b, &s1) == RIPPLES_OK);
    CHECK(ctx, ripples_check(b, &s2) == RIPPLES_OK && ripples_check(b, NULL) == RIPPLES_OK);
    CHECK(ctx, memcmp(&s1, &s2, sizeof s1) == 0);
    CHECK(ctx, s1.finite && s1.hmax >= s1.hmin && s1.relief == s1.hmax - s1.hmin);
    CHECK(ctx, s1.rough >= 0 && fabs(s1.mean * 40 * 30 - s1.mass) < 1e-6 * (1 + fabs(s1.mass)));
    ripples_free(a);
    ripples_free(b);
    ripples_sim *n = ripples_new();
    CHECK(ctx, n && ripples_lattice_stats(n, &s1) == RIPPLES_ESTATE &&
                   ripples_check(n, NULL) == RIPPLES_ESTATE);
    ripples_free(n);
}

/* The counters: one avalanche record per serial iteration, the histograms
 * summing to the cascades, the topples those of the cascades, all carried
 * across a checkpoint. */
static void counters_kept(test_ctx *ctx)
{
    const char *kv[] = {"scheme", "serial", "W", "40", "H", "24", "iters", "3e5", "seed", "7",
                        NULL};
    ripples_sim *s = make(kv);
    CHECK(ctx, s != NULL);
    if (!s)
        return;
    ripples_counts c, l;
    CHECK(ctx, ripples_advance(s, 300000, NULL, NULL) == RIPPLES_OK);
    CHECK(ctx, ripples_counters(s, &c) == RIPPLES_OK);
    CHECK(ctx, c.t == 300000 && c.quiet + c.cascades == c.t && c.cascades > 0);
    uint64_t by_size = 0, by_sand = 0;
    for (int k = 0; k < RIPPLES_AVAL_BINS; k++) {
        by_size += c.size[k];
        by_sand += c.sand[k];
    }
    CHECK(ctx, by_size == c.cascades && by_sand == c.cascades);
    CHECK(ctx, c.topples == c.sum_size && c.max_size >= 1 && c.sum_sand > 0);
    CHECK(ctx, !c.unstable && !c.blown && c.deferred == 0 && c.phase == 0);
    CHECK(ctx, ripples_save(s, scratch("counts.ckpt")) == RIPPLES_OK);
    char err[1024];
    ripples_sim *r = ripples_load(scratch("counts.ckpt"), NULL, NULL, err, sizeof err);
    CHECK(ctx, r != NULL);
    if (r) {
        CHECK(ctx, ripples_counters(r, &l) == RIPPLES_OK);
        CHECK(ctx, memcmp(&c, &l, sizeof c) == 0);
    }
    ripples_free(r);
    ripples_free(s);
    ripples_sim *n = ripples_new();
    CHECK(ctx, n && ripples_counters(n, &c) == RIPPLES_ESTATE);
    ripples_free(n);
}

/* ripples_restore continues a checkpoint with the handle's own keys, bit for
 * bit, and refuses a key that does not continue it, a started handle and a
 * missing file, leaving the handle configured. */
static void restore_into(test_ctx *ctx)
{
    const char *kv[] = {"model", "sca", "scheme", "coloured", "W", "40", "H", "32",
                        "iters", "4e5", "seed", "8", "threads", "2", NULL};
    ripples_sim *a = make(kv), *b = make(kv);
    CHECK(ctx, a && b);
    if (!a || !b)
        return;
    CHECK(ctx, ripples_advance(a, 400000, NULL, NULL) == RIPPLES_OK);
    CHECK(ctx, ripples_advance(b, 150000, NULL, NULL) == RIPPLES_OK);
    CHECK(ctx, ripples_save(b, scratch("restore.ckpt")) == RIPPLES_OK);
    CHECK(ctx, ripples_restore(b, scratch("restore.ckpt")) == RIPPLES_ESTATE);
    const uint64_t tb = ripples_time(b);
    ripples_free(b);
    ripples_sim *c = ripples_new();
    CHECK(ctx, c != NULL);
    if (!c) {
        ripples_free(a);
        return;
    }
    CHECK(ctx, ripples_set_ini(c, "model = sca\nscheme = coloured\nW = 40\nH = 32\n"
                                  "iters = 4e5\nthreads = 1\nseed = 9\n") == RIPPLES_OK);
    CHECK(ctx, ripples_restore(c, scratch("restore.ckpt")) == RIPPLES_EINVAL);
    CHECK(ctx, strstr(ripples_error(c), "seed = 8") && strstr(ripples_error(c), "seed = 9"));
    CHECK(ctx, ripples_restore(c, scratch("missing.ckpt")) == RIPPLES_EIO);
    CHECK(ctx, ripples_time(c) == 0 && ripples_set(c, "seed", "8") == RIPPLES_OK);
    CHECK(ctx, ripples_restore(c, scratch("restore.ckpt")) == RIPPLES_OK);
    CHECK(ctx, ripples_time(c) == tb);
    CHECK(ctx, ripples_advance(c, 400000, NULL, NULL) == RIPPLES_OK);
    CHECK(ctx, ripples_checksum(a) == ripples_checksum(c));
    ripples_free(a);
    ripples_free(c);
}

/* The geometry of the coloured scheme, its SIMD lanes and the memory
 * estimate are there before ripples_start and agree with the started
 * handle; simd = off is one lane, and a serial handle has none. */
static void geometry_and_memory(test_ctx *ctx)
{
    ripples_sim *s = ripples_new();
    CHECK(ctx, s && ripples_set_ini(s, "W = 64\nH = 96\nscheme = coloured\nframes = 0\n") == RIPPLES_OK);
    if (!s)
        return;
    int nb = 0, m = 0, nb2 = 0, m2 = 0;
    uint64_t pl = 0, pl2 = 0;
    CHECK(ctx, ripples_geometry(s, &nb, &m, &pl) == RIPPLES_OK && nb >= 2 && m >= 1 && pl > 0);
    const int lanes = ripples_simd_lanes(s);
    CHECK(ctx, lanes == 1 || lanes == 4 || lanes == 8);
    const double before = ripples_memory_estimate(s);
    CHECK(ctx, before > 64.0 * 96 * 8);
    CHECK(ctx, ripples_start(s) == RIPPLES_OK);
    CHECK(ctx, ripples_geometry(s, &nb2, &m2, &pl2) == RIPPLES_OK);
    CHECK(ctx, nb == nb2 && m == m2 && pl == pl2 && ripples_simd_lanes(s) == lanes);
    char buf[32];
    CHECK(ctx, ripples_get(s, "bands", buf, sizeof buf) == RIPPLES_OK && atoi(buf) == nb);
    CHECK(ctx, ripples_memory_estimate(s) == before);
    ripples_free(s);
    ripples_sim *big = ripples_new(), *ser = ripples_new();
    CHECK(ctx, big && ser);
    if (big && ser) {
        CHECK(ctx, ripples_set_ini(big, "W = 640\nH = 960\nframes = 0\n") == RIPPLES_OK);
        CHECK(ctx, ripples_memory_estimate(big) > 50 * before);
        CHECK(ctx, ripples_set(ser, "scheme", "serial") == RIPPLES_OK);
        CHECK(ctx, ripples_geometry(ser, &nb, &m, &pl) == RIPPLES_EINVAL);
        CHECK(ctx, ripples_simd_lanes(ser) == RIPPLES_EINVAL && strstr(ripples_error(ser), "serial"));
        CHECK(ctx, ripples_set(big, "simd", "off") == RIPPLES_OK && ripples_simd_lanes(big) == 1);
    }
    ripples_free(big);
    ripples_free(ser);
}

/* ripples_set_heights: a handle started from another's heights has that
 * lattice (SCA: a relaxed one stays as it is); a shape that differs from
 * the keys is refused at start, withdrawn heights give the noise again. */
static void heights_given(test_ctx *ctx)
{
    const char *kv[] = {"W", "40", "H", "30", "iters", "1e5", "seed", "3", NULL};
    ripples_sim *a = make(kv), *n = make(kv);
    CHECK(ctx, a && n);
    if (!a || !n)
        return;
    CHECK(ctx, ripples_advance(a, 100000, NULL, NULL) == RIPPLES_OK);
    double *h = malloc(40 * 30 * sizeof *h);
    ripples_sim *b = ripples_new();
    CHECK(ctx, h && b);
    if (h && b) {
        CHECK(ctx, ripples_copy_heights(a, h) == RIPPLES_OK);
        CHECK(ctx, ripples_set_ini(b, "W = 40\nH = 30\niters = 1e5\n") == RIPPLES_OK);
        CHECK(ctx, ripples_set_heights(b, h, 2, 30) == RIPPLES_EINVAL);
        CHECK(ctx, ripples_set_heights(b, h, 30, 40) == RIPPLES_OK);
        CHECK(ctx, ripples_start(b) == RIPPLES_EINVAL);
        CHECK(ctx, strstr(ripples_error(b), "30 x 40") && strstr(ripples_error(b), "W = 40"));
        CHECK(ctx, ripples_set_heights(b, h, 40, 30) == RIPPLES_OK);
        h[0] = -1; /* copied: the caller's array is its own again */
        CHECK(ctx, ripples_start(b) == RIPPLES_OK);
        CHECK(ctx, ripples_checksum(b) == ripples_checksum(a) && ripples_time(b) == 0);
        CHECK(ctx, ripples_set_heights(b, h, 40, 30) == RIPPLES_ESTATE);
    }
    ripples_free(b);
    ripples_sim *c = ripples_new();
    CHECK(ctx, c != NULL);
    if (c && h) {
        CHECK(ctx, ripples_set_ini(c, "W = 40\nH = 30\niters = 1e5\nseed = 3\n") == RIPPLES_OK);
        CHECK(ctx, ripples_set_heights(c, h, 40, 30) == RIPPLES_OK);
        CHECK(ctx, ripples_set_heights(c, NULL, 0, 0) == RIPPLES_OK);
        CHECK(ctx, ripples_start(c) == RIPPLES_OK && ripples_checksum(c) == ripples_checksum(n));
    }
    free(h);
    ripples_free(c);
    ripples_free(a);
    ripples_free(n);
}

int main(int argc, char **argv)
{
    static const test_case cases[] = {
        {"restart_bit_identical", restart_bit_identical},
        {"progress_stop", progress_stop},
        {"malformed_refused", malformed_refused},
        {"api_contracts", api_contracts},
        {"blowup_returned", blowup_returned},
        {"stop_request", stop_request},
        {"check_separate", check_separate},
        {"counters_kept", counters_kept},
        {"restore_into", restore_into},
        {"geometry_and_memory", geometry_and_memory},
        {"heights_given", heights_given},
    };
    const int rc = test_run_all(cases, (int)(sizeof cases / sizeof cases[0]),
                                argc > 1 ? argv[1] : NULL);
    if (tmpdir[0]) {
        char cmd[128];
        snprintf(cmd, sizeof cmd, "rm -rf '%s'", tmpdir);
        if (system(cmd) != 0)
            fprintf(stderr, "could not remove %s\n", tmpdir);
    }
    return rc;
}
