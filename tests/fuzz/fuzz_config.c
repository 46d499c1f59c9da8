/* fuzz_config.c - libFuzzer target for the configuration parsers (config.h):
 * an INI file (config_load_file), --set pairs (config_set_pair, one per
 * line) and a number (config_parse_number).  Properties, besides no crash
 * and no sanitizer report:
 *   - whatever parameters were accepted format -> parse back bit for bit:
 *     every key's config_format text is taken by config_set and formats to
 *     the same text and the same field bits, and config_write's params.ini
 *     reads back (config_load_file) to the same parameters;
 *   - a number config_parse_number takes is finite, and its %.17g text
 *     parses back to the same double. */
#include <math.h>

#include "config.h"
#include "fuzz_util.h"

/* The format -> parse round trip of *p, key by key and through a file. */
static void round_trip(const ripples_params *p)
{
    int nk;
    const config_key *keys = config_keys(&nk);
    char err[2048], a[RIPPLES_PATH_MAX + 64], b[RIPPLES_PATH_MAX + 64];
    ripples_params q;
    params_defaults(&q);
    for (int i = 0; i < nk; i++) {
        config_format(p, &keys[i], a, sizeof a);
        if (config_set(&q, keys[i].name, a, err, sizeof err) != 0) {
            fprintf(stderr, "key %s: formatted '%s' refused: %s\n", keys[i].name, a, err);
            FUZZ_ASSERT(0, "a formatted value parses");
        }
        config_format(&q, &keys[i], b, sizeof b);
        FUZZ_ASSERT(strcmp(a, b) == 0, "format(parse(format)) == format");
    }
    same_params(p, &q);
    char path[RIPPLES_PATH_MAX];
    fuzz_path(path, sizeof path, "params.ini");
    FILE *f = fopen(path, "w");
    FUZZ_ASSERT(f != NULL, "scratch params.ini opens");
    config_write(f, p);
    FUZZ_ASSERT(fclose(f) == 0, "scratch params.ini written");
    ripples_params r;
    params_defaults(&r);
    if (config_load_file(&r, path, err, sizeof err) != 0) {
        fprintf(stderr, "params.ini refused: %s\n", err);
        FUZZ_ASSERT(0, "config_write's file reads back");
    }
    same_params(p, &r);
}

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    char err[2048], path[RIPPLES_PATH_MAX];
    ripples_params p;

    /* the whole input as an INI file */
    fuzz_path(path, sizeof path, "in.ini");
    fuzz_write_file(path, data, size);
    params_defaults(&p);
    if (config_load_file(&p, path, err, sizeof err) == 0)
        round_trip(&p);

    /* each line as a --set pair, applied in order; the refused ones skipped */
    char *text = fuzz_cstr(data, size);
    params_defaults(&p);
    for (char *l = text, *next; l; l = next) {
        next = strchr(l, '\n');
        if (next)
            *next++ = '\0';
        (void)config_set_pair(&p, l, err, sizeof err);
    }
    round_trip(&p);

    /* the whole input as one number */
    double v;
    if (strlen(text) == size && config_parse_number(text, &v) == 0) {
        FUZZ_ASSERT(isfinite(v), "a parsed number is finite");
        char buf[64];
        double w;
        snprintf(buf, sizeof buf, "%.17g", v);
        FUZZ_ASSERT(config_parse_number(buf, &w) == 0 && memcmp(&v, &w, sizeof v) == 0,
                    "a number's %.17g text parses back to it");
    }
    free(text);
    return 0;
}
