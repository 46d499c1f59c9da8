/* sweep_axes.c - the axes of a sweep: --grid specs, seed lists, canonical
 * value text (contracts in sweep.h). */
#include "sweep.h"

#include <ctype.h>
#include <math.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>

#include "config.h"

void sweep_format_key(const ripples_params *p, const char *name, char *buf, size_t n)
{
    int n_keys;
    const config_key *keys = config_keys(&n_keys);
    int i = config_key_index(name);
    if (i < 0 || n == 0) {
        if (n)
            buf[0] = '\0';
        return;
    }
    if (keys[i].type != KT_DOUBLE) {
        config_format(p, &keys[i], buf, n);
        return;
    }
    /* the fewest digits that read back to the same double, so that a sweep's
     * files say "0.3" where params.ini says 0.29999999999999999; "10", not
     * "1e+01", between 1e-4 and 1e15 */
    const double v = *(const double *)((const char *)p + keys[i].offset);
    const int plain = fabs(v) >= 1e-4 && fabs(v) < 1e15;
    for (int prec = 1; prec <= 17; prec++) {
        snprintf(buf, n, "%.*g", prec, v);
        if (strtod(buf, NULL) == v && !(plain && strchr(buf, 'e')))
            return;
    }
}

void sweep_axis_free(sweep_axis *ax)
{
    for (int i = 0; i < ax->n; i++)
        free(ax->vals[i]);
    free(ax->vals);
    ax->vals = NULL;
    ax->n = 0;
}

/* The values of an axis being built, as a set for the duplicate test: an
 * open-addressing table of indices into ax->vals, kept at most half full,
 * so that an axis of SWEEP_MAX_VALUES values is built in linear time (the
 * pairwise test took ~15 s there). */
typedef struct {
    int *slot; /* cap entries: an index into ax->vals, or -1 */
    size_t cap;
    size_t vcap;               /* room in ax->vals (grown by doubling) */
    ripples_params defaults;   /* copied for each value's check: parsing the
                                * defaults anew for each value made a long
                                * axis cost a full parse per value */
} value_set;

static uint64_t value_hash(const char *v)
{
    uint64_t h = 1469598103934665603ULL; /* FNV-1a */
    for (; *v; v++)
        h = (h ^ (unsigned char)*v) * 1099511628211ULL;
    return h;
}

static void value_set_free(value_set *set)
{
    free(set->slot);
    set->slot = NULL;
    set->cap = 0;
}

/* The slot of value v among ax's values in *set: where it is, or the empty
 * slot where it would go. */
static size_t value_set_find(const value_set *set, const sweep_axis *ax, const char *v)
{
    size_t i = (size_t)value_hash(v) & (set->cap - 1);
    while (set->slot[i] >= 0 && strcmp(ax->vals[set->slot[i]], v) != 0)
        i = (i + 1) & (set->cap - 1);
    return i;
}

/* Makes room for one more value (the table at most half full).  Returns 0,
 * or -1 when out of memory. */
static int value_set_reserve(value_set *set, const sweep_axis *ax)
{
    if (2 * ((size_t)ax->n + 1) <= set->cap)
        return 0;
    size_t cap = set->cap ? 2 * set->cap : 64;
    int *slot = malloc(cap * sizeof *slot);
    if (!slot)
        return -1;
    for (size_t i = 0; i < cap; i++)
        slot[i] = -1;
    value_set_free(set);
    set->slot = slot;
    set->cap = cap;
    for (int k = 0; k < ax->n; k++)
        set->slot[value_set_find(set, ax, ax->vals[k])] = k;
    return 0;
}

/* Appends the canonical form of `text` as a value of ax's key; a value already
 * there is refused (dup_ok = 0) or dropped (dup_ok = 1, rounded ranges).
 * *set indexes ax's values.  Returns 0 or -1 with a message. */
static int axis_add(sweep_axis *ax, value_set *set, const char *text, int dup_ok, char *err,
                    size_t errlen)
{
    ripples_params p = set->defaults;
    char msg[512], canon[RIPPLES_PATH_MAX + 32];
    if (config_set(&p, ax->key, text, msg, sizeof msg) != 0) {
        snprintf(err, errlen, "%s", msg);
        return -1;
    }
    sweep_format_key(&p, ax->key, canon, sizeof canon);
    if (value_set_reserve(set, ax) != 0) {
        snprintf(err, errlen, "out of memory");
        return -1;
    }
    const size_t at = value_set_find(set, ax, canon);
    if (set->slot[at] >= 0) {
        if (dup_ok)
            return 0;
        snprintf(err, errlen, "value %.200s appears twice", canon);
        return -1;
    }
    if (ax->n >= SWEEP_MAX_VALUES) {
        snprintf(err, errlen, "more than %d values", SWEEP_MAX_VALUES);
        return -1;
    }
    char **v = ax->vals;
    if ((size_t)ax->n == set->vcap) {
        const size_t cap = set->vcap ? 2 * set->vcap : 16;
        v = realloc(ax->vals, cap * sizeof *v);
        if (!v) {
            snprintf(err, errlen, "out of memory");
            return -1;
        }
        ax->vals = v;
        set->vcap = cap;
    }
    if (!(v[ax->n] = malloc(strlen(canon) + 1))) {
        snprintf(err, errlen, "out of memory");
        return -1;
    }
    strcpy(v[ax->n], canon);
    set->slot[at] = ax->n++;
    return 0;
}

/* Splits s at ':' into at most `max` fields (in place).  Returns the count. */
static int split_colon(char *s, char **f, int max)
{
    int n = 0;
    f[n++] = s;
    for (char *c = s; *c; c++)
        if (*c == ':') {
            if (n == max)
                return max + 1;
            *c = '\0';
            f[n++] = c + 1;
        }
    return n;
}

/* Generates the values of a range spec ("lo:hi:step", "lin:lo:hi:N",
 * "log:lo:hi:N") into ax.  Values go through %.12g, which removes the
 * round-off of lo + k step (0.30000000000000004 becomes 0.3), and are rounded
 * for integer keys.  Returns 0 or -1 with a message. */
static int axis_range(sweep_axis *ax, value_set *set, char *spec, int integer, char *err,
                      size_t errlen)
{
    char *f[5];
    int nf = split_colon(spec, f, 4);
    int kind = 0; /* 0 step, 1 lin, 2 log */
    if (nf == 4 && strcmp(f[0], "lin") == 0)
        kind = 1;
    else if (nf == 4 && strcmp(f[0], "log") == 0)
        kind = 2;
    else if (nf != 3) {
        snprintf(err, errlen, "expected lo:hi:step, lin:lo:hi:N or log:lo:hi:N");
        return -1;
    }
    char **g = kind ? f + 1 : f;
    double lo, hi, c;
    if (config_parse_number(g[0], &lo) != 0 || config_parse_number(g[1], &hi) != 0 ||
        config_parse_number(g[2], &c) != 0) {
        snprintf(err, errlen, "'%s', '%s' and '%s' must be numbers", g[0], g[1], g[2]);
        return -1;
    }
    long n;
    if (kind == 0) {
        if (c == 0 || (hi - lo) / c < 0) {
            snprintf(err, errlen, "step %g does not lead from %g to %g", c, lo, hi);
            return -1;
        }
        double span = floor((hi - lo) / c + 1e-9);
        if (span >= SWEEP_MAX_VALUES) {
            snprintf(err, errlen, "more than %d values", SWEEP_MAX_VALUES);
            return -1;
        }
        n = (long)span + 1;
    } else {
        if (c != floor(c) || c < 1 || c > SWEEP_MAX_VALUES) {
            snprintf(err, errlen, "N = '%s' must be an integer from 1 to %d", g[2], SWEEP_MAX_VALUES);
            return -1;
        }
        n = (long)c;
        if (kind == 2 && !(lo > 0 && hi > 0)) {
            snprintf(err, errlen, "log-spaced values need lo > 0 and hi > 0");
            return -1;
        }
    }
    for (long k = 0; k < n; k++) {
        double v;
        if (kind == 0)
            v = k == n - 1 && fabs(lo + (double)k * c - hi) <= 1e-9 * fabs(c) ? hi : lo + (double)k * c;
        else if (n == 1 || k == n - 1)
            v = k == 0 ? lo : hi;
        else if (kind == 1)
            v = lo + (hi - lo) * (double)k / (double)(n - 1);
        else
            v = lo * pow(hi / lo, (double)k / (double)(n - 1));
        if (integer)
            v = floor(v + 0.5);
        char text[64];
        if (integer) /* every digit: %.12g would merge integers above 1e12 */
            snprintf(text, sizeof text, "%.0f", v);
        else
            snprintf(text, sizeof text, "%.12g", v);
        if (axis_add(ax, set, text, integer, err, errlen) != 0)
            return -1;
    }
    return 0;
}

int sweep_axis_parse(sweep_axis *ax, const char *pair, char *err, size_t errlen)
{
    memset(ax, 0, sizeof *ax);
    char msg[768];
    const char *eq = strchr(pair, '=');
    size_t klen = eq ? (size_t)(eq - pair) : 0;
    if (!eq || klen == 0 || klen >= sizeof ax->key || eq[1] == '\0') {
        snprintf(err, errlen, "--grid '%s': expected KEY=SPEC, e.g. delta=5:50:5 or eps=0,0.3,1", pair);
        return -1;
    }
    memcpy(ax->key, pair, klen);
    ax->key[klen] = '\0';
    int idx = config_key_index(ax->key);
    if (idx < 0) {
        snprintf(err, errlen, "--grid '%s': unknown key '%s' (ripples run --help lists the keys)",
                 pair, ax->key);
        return -1;
    }
    if (strcmp(ax->key, "seed") == 0 || strcmp(ax->key, "threads") == 0) {
        snprintf(err, errlen, "--grid '%s': %s is not an axis; use %s", pair, ax->key,
                 ax->key[0] == 's' ? "--seeds N or --seed-list a,b,c" : "--threads-per-run N");
        return -1;
    }
    int n_keys;
    const key_type type = config_keys(&n_keys)[idx].type;
    const int numeric = type == KT_INT || type == KT_U64 || type == KT_DOUBLE;
    char *spec = malloc(strlen(eq + 1) + 1);
    if (!spec) {
        snprintf(err, errlen, "out of memory");
        return -1;
    }
    strcpy(spec, eq + 1);
    int rc = 0;
    value_set set = {NULL, 0, 0, {0}};
    params_defaults(&set.defaults);
    if (numeric && strchr(spec, ':')) {
        rc = axis_range(ax, &set, spec, type != KT_DOUBLE, msg, sizeof msg);
    } else {
        char *save = spec;
        for (;;) {
            char *comma = strchr(save, ',');
            if (comma)
                *comma = '\0';
            while (isspace((unsigned char)*save))
                save++;
            size_t len = strlen(save);
            while (len && isspace((unsigned char)save[len - 1]))
                save[--len] = '\0';
            if (len == 0) {
                snprintf(msg, sizeof msg, "empty value in the list");
                rc = -1;
            } else {
                rc = axis_add(ax, &set, save, 0, msg, sizeof msg);
            }
            if (rc != 0 || !comma)
                break;
            save = comma + 1;
        }
    }
    free(spec);
    value_set_free(&set);
    if (rc != 0) {
        snprintf(err, errlen, "--grid '%s': %s", pair, msg);
        sweep_axis_free(ax);
        return -1;
    }
    return 0;
}

int sweep_parse_seeds(const char *list, uint64_t **seeds, int *n, char *err, size_t errlen)
{
    sweep_axis ax;
    memset(&ax, 0, sizeof ax);
    strcpy(ax.key, "seed");
    /* each seed goes through the seed key's own parser (range, integer forms) */
    char msg[768];
    int rc = 0;
    value_set set = {NULL, 0, 0, {0}};
    params_defaults(&set.defaults);
    const char *s = list;
    while (rc == 0) {
        const char *comma = strchr(s, ',');
        size_t len = comma ? (size_t)(comma - s) : strlen(s);
        char v[64];
        if (len == 0 || len >= sizeof v) {
            snprintf(msg, sizeof msg, "'%.*s' is not a seed", (int)(len < 40 ? len : 40), s);
            rc = -1;
            break;
        }
        memcpy(v, s, len);
        v[len] = '\0';
        rc = axis_add(&ax, &set, v, 0, msg, sizeof msg);
        if (!comma)
            break;
        s = comma + 1;
    }
    value_set_free(&set);
    if (rc != 0) {
        snprintf(err, errlen, "--seed-list '%s': %s", list, msg);
        sweep_axis_free(&ax);
        return -1;
    }
    *seeds = malloc((size_t)ax.n * sizeof **seeds);
    if (!*seeds) {
        sweep_axis_free(&ax);
        snprintf(err, errlen, "out of memory");
        return -1;
    }
    for (int i = 0; i < ax.n; i++) /* canonical digits (sweep_format_key), read as config does */
        (void)config_parse_u64(ax.vals[i], &(*seeds)[i]);
    *n = ax.n;
    sweep_axis_free(&ax);
    return 0;
}
