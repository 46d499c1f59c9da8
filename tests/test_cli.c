/* test_cli.c - unit tests for the command-line layer (src/cli/cliopt.c) and
 * the number parsers it shares with the config keys (config.h).  Messages
 * go to stderr; the tests check the outcome and the values.
 * Run: test_cli [name-filter]. */
#include <stdint.h>
#include <stdio.h>
#include <string.h>

#include "cliopt.h"
#include "config.h"
#include "harness.h"

static void usage_none(FILE *f)
{
    (void)f;
}

static const cli_opt OPTS[] = {
    {"count", 'n', CLI_INT, "N", 1, 100, 0, "a count"},
    {"scale", 0, CLI_DOUBLE, "X", 0, 10, 1, "a scale > 0"},
    {"seed", 0, CLI_U64, "S", 0, 1.8446744073709552e19, 0, "a seed"},
    {"name", 0, CLI_STR, "TEXT", 0, 0, 0, "a name"},
    {"quiet", 'q', CLI_FLAG, NULL, 0, 0, 0, "a flag"},
    {"collect", 0, CLI_OPTSTR, "[DIR]", 0, 0, 0, "an optional value"},
    {"pair", 0, CLI_STR2, "A B", 0, 0, 0, "two values"},
    {"help", 'h', CLI_FLAG, NULL, 0, 0, 0, "this text"},
    {NULL, 0, 0, NULL, 0, 0, 0, NULL},
};
static const cli_spec SPEC = {"test", OPTS, 1, "FILE", usage_none};

/* cli_parse of the n words w (a copy: cli_parse must not change them). */
static int parse(int n, const char *const *w, cli_args *a)
{
    char *argv[16];
    for (int i = 0; i < n; i++)
        argv[i] = (char *)w[i];
    const int rc = cli_parse(&SPEC, n, argv, a);
    for (int i = 0; i < n; i++)
        if (argv[i] != w[i])
            return -99; /* argv permuted */
    return rc;
}

/* Both spellings, short options and clusters, every kind converted, the
 * positional argument in order, and argv left as it was. */
static void test_spellings(test_ctx *t)
{
    const char *w[] = {"--count=7", "file.npy", "--scale", "2.5", "-qn", "9", "--seed=1e3",
                       "--name", "-x", "--collect=d", "--pair", "a.csv", "b.csv"};
    cli_args a;
    CHECK(t, parse(13, w, &a) == CLI_GO);
    CHECK(t, a.n == 9);
    if (a.n == 9) {
        CHECK(t, cli_is(&a.item[0], "count") && a.item[0].i == 7);
        CHECK(t, !a.item[1].opt && strcmp(a.item[1].arg, "file.npy") == 0);
        CHECK(t, cli_is(&a.item[2], "scale") && a.item[2].d == 2.5);
        CHECK(t, cli_is(&a.item[3], "quiet") && !a.item[3].arg);
        CHECK(t, cli_is(&a.item[4], "count") && a.item[4].i == 9);
        CHECK(t, cli_is(&a.item[5], "seed") && a.item[5].u == 1000);
        CHECK(t, cli_is(&a.item[6], "name") && strcmp(a.item[6].arg, "-x") == 0);
        CHECK(t, cli_is(&a.item[7], "collect") && strcmp(a.item[7].arg, "d") == 0);
        CHECK(t, cli_is(&a.item[8], "pair") && strcmp(a.item[8].arg, "a.csv") == 0 &&
                 a.item[8].arg2 && strcmp(a.item[8].arg2, "b.csv") == 0);
    }
    CHECK(t, cli_last(&a, "count") == &a.item[4]);
    CHECK(t, cli_last(&a, "help") == NULL);
    cli_free(&a);
    /* a second command line in the same process starts afresh */
    const char *w2[] = {"--count", "3", "--", "--name"};
    CHECK(t, parse(4, w2, &a) == CLI_GO);
    CHECK(t, a.n == 2 && a.item[0].i == 3 && !a.item[1].opt && strcmp(a.item[1].arg, "--name") == 0);
    cli_free(&a);
    /* the largest seed, in digits */
    const char *w3[] = {"--seed", "18446744073709551615", "--collect", "--pair", "x", "--quiet"};
    CHECK(t, parse(6, w3, &a) == CLI_GO);
    CHECK(t, a.n == 4 && a.item[0].u == UINT64_MAX && !a.item[1].arg && !a.item[2].arg2);
    cli_free(&a);
}

/* Everything refused with EXIT_USAGE (2): bad numbers of each kind, unknown
 * and abbreviated options, a missing value, a value on a flag, an extra
 * positional argument; and --help. */
static void test_refusals(test_ctx *t)
{
    static const char *const bad[][2] = {
        {"--count=0x10", NULL}, {"--count", "nan"},  {"--count", "7x"},  {"--count", "2.5"},
        {"--count", "101"},     {"--count", "0"},    {"--scale", "0"},   {"--scale", "inf"},
        {"--scale", "1e400"},   {"--scale", " 1"},   {"--seed", "-1"},   {"--seed", "1e20"},
        {"--seed", "18446744073709551616"},          {"--cout", "3"},    {"--coun", "3"},
        {"--quiet=1", NULL},    {"--count", NULL},   {"-x", NULL},       {"a", "b"},
        {"--bogus", NULL},      {"-n", NULL},        {"--seed", ""},
    };
    for (size_t k = 0; k < sizeof bad / sizeof bad[0]; k++) {
        cli_args a;
        const int n = bad[k][1] ? 2 : 1;
        const int rc = parse(n, bad[k], &a);
        if (rc != 2)
            fprintf(stderr, "  accepted: %s %s\n", bad[k][0], bad[k][1] ? bad[k][1] : "");
        CHECK(t, rc == 2 && a.n == 0);
        cli_free(&a);
    }
    const char *w[] = {"--count", "x", "--scale=-1", "--seed", "y"}; /* all three reported */
    cli_args a;
    CHECK(t, parse(5, w, &a) == 2);
    cli_free(&a);
    const char *h[] = {"--count", "3", "-h"};
    CHECK(t, parse(3, h, &a) == CLI_HELP);
    cli_free(&a);
}

/* cli_convert's messages name the option, the value and the range; the
 * number syntax is config_parse_number's, sizes are cli_parse_size's. */
static void test_convert(test_ctx *t)
{
    char err[256];
    cli_item it;
    CHECK(t, cli_convert(&OPTS[0], "0x10", &it, err, sizeof err) == -1);
    CHECK(t, strcmp(err, "--count '0x10' is not a whole number; valid range [1, 100]") == 0);
    CHECK(t, cli_convert(&OPTS[0], "1e2", &it, err, sizeof err) == 0 && it.i == 100);
    CHECK(t, cli_convert(&OPTS[1], "10.5", &it, err, sizeof err) == -1);
    CHECK(t, strcmp(err, "--scale 10.5 is out of range; valid range (0, 10]") == 0);
    CHECK(t, cli_convert(&OPTS[2], "x", &it, err, sizeof err) == -1);
    CHECK(t, strcmp(err, "--seed 'x' is not a whole number; valid range [0, 2^64)") == 0);
    int W = 0, H = 0;
    CHECK(t, cli_parse_size("150", 3, 65535, &W, &H) == 0 && W == 150 && H == 150);
    CHECK(t, cli_parse_size("40x24", 3, 65535, &W, &H) == 0 && W == 40 && H == 24);
    CHECK(t, cli_parse_size("4e1X2", 1, 65535, &W, &H) == 0 && W == 40 && H == 2);
    static const char *const bad_sizes[] = {"", "x", "40x", "x24", "0x10", "40x24x3", "2",
                                            "1e9", "40 ", "-5"};
    for (size_t k = 0; k < sizeof bad_sizes / sizeof *bad_sizes; k++)
        CHECK(t, cli_parse_size(bad_sizes[k], 3, 65535, &W, &H) == -1);
    uint64_t u;
    CHECK(t, config_parse_u64("18446744073709551615", &u) == 0 && u == UINT64_MAX);
    CHECK(t, config_parse_u64("1e7", &u) == 0 && u == 10000000);
    CHECK(t, config_parse_u64("18446744073709551616", &u) == -1);
    CHECK(t, config_parse_u64("0x10", &u) == -1 && config_parse_u64("-1", &u) == -1 &&
             config_parse_u64("1.5", &u) == -1 && config_parse_u64("", &u) == -1);
}

/* The help's option list: the short letter, the value's name, the column,
 * and a name too long for the column puts its help on the next line. */
static void test_help(test_ctx *t)
{
    char buf[4096];
    FILE *f = fmemopen(buf, sizeof buf, "w");
    CHECK(t, f != NULL);
    if (!f)
        return;
    cli_print_options(f, OPTS, 14);
    fclose(f);
    CHECK(t, strstr(buf, "  -n, --count N\n              a count\n") != NULL);
    CHECK(t, strstr(buf, "  --scale X   a scale > 0\n") != NULL);
    CHECK(t, strstr(buf, "  -q, --quiet a flag\n") != NULL);
    CHECK(t, strstr(buf, "  -h, --help  this text\n") != NULL);
    CHECK(t, strstr(buf, "  --pair A B  two values\n") != NULL);
}

static const test_case cases[] = {
    {"cli_spellings", test_spellings},
    {"cli_refusals", test_refusals},
    {"cli_convert", test_convert},
    {"cli_help", test_help},
};

int main(int argc, char **argv)
{
    return test_run_all(cases, sizeof cases / sizeof *cases, argc > 1 ? argv[1] : NULL);
}
