/* cliopt.h - the command-line layer of every subcommand.
 *
 * A subcommand declares a table of its options (long name, short letter,
 * kind, valid range, help text) and cli_parse reads argv with getopt_long:
 * "--opt value" and "--opt=value" alike, values converted with the number
 * syntax of the config keys (config_parse_number, config_parse_u64), every
 * bad value reported at once.  The options part of --help is printed from the
 * same table (cli_print_options), so the parser and the help cannot disagree.
 */
#ifndef RIPPLES_CLIOPT_H
#define RIPPLES_CLIOPT_H

#include <stddef.h>
#include <stdint.h>
#include <stdio.h>

/* A macro's value as a string literal, for help texts: CLI_NUM(BENCH_MAX_SETS). */
#define CLI_NUM_(x) #x
#define CLI_NUM(x) CLI_NUM_(x)

/* CLI_FLAG: no value.  CLI_STR: a text value, checked by the command.
 * CLI_INT, CLI_U64, CLI_DOUBLE: a number in [min, max] (min excluded when
 * min_open), converted by the layer.  CLI_OPTSTR: an optional text value,
 * given only as "--opt=value".  CLI_STR2: two text values ("--opt A B"). */
typedef enum { CLI_FLAG, CLI_STR, CLI_INT, CLI_U64, CLI_DOUBLE, CLI_OPTSTR, CLI_STR2 } cli_kind;

typedef struct {
    const char *name;   /* long name without "--"; NULL ends a table */
    int short_name;     /* 'h', or 0 for none */
    cli_kind kind;
    const char *arg;    /* the value's name in the help ("N", "FILE"); NULL for a flag */
    double min, max;    /* the valid range of a number (max >= 1e300: none above) */
    int min_open;       /* 1: a number must be above min */
    const char *help;   /* the help: lines ended by '\n' (each at most 80 columns
                         * with the help column), printed as they are; NULL:
                         * not listed */
} cli_opt;

/* One subcommand: its name in messages, its options, how many positional
 * arguments it takes and their name, and its --help. */
typedef struct cli_spec {
    const char *cmd;          /* "ripples bench" */
    const cli_opt *opts;      /* an option named "help" prints usage and stops */
    int max_pos;              /* positional arguments allowed */
    const char *pos_name;     /* their name in messages ("FILE.npy") */
    void (*usage)(FILE *f);   /* the whole help text (cli_print_options inside) */
} cli_spec;

/* One argument as read: an option with its value (converted for the number
 * kinds), or a positional argument (opt NULL, its text in arg). */
typedef struct {
    const cli_opt *opt;
    const char *arg;     /* the value's text; NULL for a flag or an absent CLI_OPTSTR */
    const char *arg2;    /* CLI_STR2: the second value (the next argument unless
                          * it starts with '-'); NULL when absent */
    int i;               /* CLI_INT */
    uint64_t u;          /* CLI_U64 */
    double d;            /* CLI_INT, CLI_U64 and CLI_DOUBLE: the value */
} cli_item;

/* The arguments of one command line, in command-line order. */
typedef struct {
    int n;
    cli_item *item;      /* malloc'd; cli_free */
} cli_args;

/* cli_parse's outcomes besides EXIT_USAGE (2). */
enum { CLI_GO = 0, CLI_HELP = 1 };

/* Reads argv[0..argc) (the words after the subcommand; argv is not changed)
 * against s->opts into *a.  An option must be written whole (no
 * abbreviations).  Returns CLI_GO; CLI_HELP after printing s->usage to stdout
 * (--help anywhere); or EXIT_USAGE after printing to stderr "CMD: message"
 * lines: an unknown option (with the nearest known one suggested), a missing
 * value, a value given to a flag, an extra positional argument, and every
 * number that does not parse or is out of range.  *a is empty unless CLI_GO;
 * cli_free it in every case. */
int cli_parse(const cli_spec *s, int argc, char **argv, cli_args *a);

/* Frees a's items (idempotent). */
void cli_free(cli_args *a);

/* 1 if item it is option `name` (not a positional argument), else 0. */
int cli_is(const cli_item *it, const char *name);

/* The last item of option `name` in a, or NULL when it was not given. */
const cli_item *cli_last(const cli_args *a, const char *name);

/* Prints the options of table t that have help, one entry each: "  -h, --help"
 * or "  --name ARG" padded to column col (0-based), then the help's lines (the
 * first on the next line when the name does not fit), the next lines indented
 * to the column. */
void cli_print_options(FILE *f, const cli_opt *t, int col);

/* Converts text v as a number of option o's kind and range into *it (i, u,
 * d).  Returns 0, or -1 with a message in err naming "--NAME", the value and
 * the valid range, in the style of config_set's: "--zoom 'x' is not a whole
 * number; valid range [1, 64]", "--zoom 99 is out of range; valid range
 * [1, 64]".  Also for the elements of a list option (o a pseudo option of
 * the element's kind and range). */
int cli_convert(const cli_opt *o, const char *v, cli_item *it, char *err, size_t n);

/* Parses "N" (N x N) or "WxH" ('x' or 'X') into *W, *H, each a whole number
 * in [lo, hi] in the config keys' syntax.  Returns 0 or -1. */
int cli_parse_size(const char *s, int lo, int hi, int *W, int *H);

#endif
