/* fuzz_sweep.c - libFuzzer target for the sweep parsers (sweep.h): the
 * first byte picks one, the rest is its input:
 *   0  a --grid pair "KEY=SPEC" (sweep_axis_parse): an axis it accepts has
 *      1 to SWEEP_MAX_VALUES values, each taken by config_set for its key;
 *   1  a --seed-list (sweep_parse_seeds): 1 or more seeds, each of whose
 *      decimal text parses to it again;
 *   2  a sweep.ini (sweep_def_read): a definition it accepts writes
 *      (sweep_def_write) a text that reads back to the same text.
 * Besides: no crash, no leak, no sanitizer report. */
#include "config.h"
#include "fuzz_util.h"
#include "sweep.h"

/* sweep_def_write of d as a malloc'd string. */
static char *def_text(const sweep_def *d)
{
    char *buf = NULL;
    size_t n = 0;
    FILE *f = open_memstream(&buf, &n);
    FUZZ_ASSERT(f != NULL, "open_memstream");
    sweep_def_write(f, d);
    FUZZ_ASSERT(fclose(f) == 0, "memstream closed");
    return buf;
}

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    if (size < 1)
        return 0;
    char *s = fuzz_cstr(data + 1, size - 1);
    char err[4096];
    switch (data[0] % 3) {
    case 0: {
        sweep_axis ax;
        memset(&ax, 0, sizeof ax);
        if (sweep_axis_parse(&ax, s, err, sizeof err) == 0) {
            FUZZ_ASSERT(ax.n >= 1 && ax.n <= SWEEP_MAX_VALUES, "axis length");
            ripples_params p;
            params_defaults(&p);
            for (int i = 0; i < ax.n; i++)
                FUZZ_ASSERT(config_set(&p, ax.key, ax.vals[i], err, sizeof err) == 0,
                            "an axis value is a valid value of its key");
        }
        sweep_axis_free(&ax);
        break;
    }
    case 1: {
        uint64_t *seeds = NULL;
        int n = 0;
        if (sweep_parse_seeds(s, &seeds, &n, err, sizeof err) == 0) {
            FUZZ_ASSERT(n >= 1 && seeds != NULL, "at least one seed");
            for (int i = 0; i < n; i++) {
                char buf[32];
                uint64_t *again = NULL;
                int m = 0;
                snprintf(buf, sizeof buf, "%llu", (unsigned long long)seeds[i]);
                FUZZ_ASSERT(sweep_parse_seeds(buf, &again, &m, err, sizeof err) == 0 && m == 1 &&
                                again[0] == seeds[i], "a seed's text parses back to it");
                free(again);
            }
        }
        free(seeds);
        break;
    }
    default: {
        char path[RIPPLES_PATH_MAX];
        fuzz_path(path, sizeof path, "sweep.ini");
        fuzz_write_file(path, data + 1, size - 1);
        sweep_def d;
        if (sweep_def_read(&d, path, err, sizeof err) == 0) {
            char *a = def_text(&d);
            sweep_def_free(&d);
            fuzz_write_file(path, a, strlen(a));
            sweep_def e;
            if (sweep_def_read(&e, path, err, sizeof err) != 0) {
                fprintf(stderr, "written definition refused: %s\n", err);
                FUZZ_ASSERT(0, "a written definition reads back");
            }
            char *b = def_text(&e);
            sweep_def_free(&e);
            FUZZ_ASSERT(strcmp(a, b) == 0, "write(read(write)) == write");
            free(a);
            free(b);
        }
        break;
    }
    }
    free(s);
    return 0;
}
