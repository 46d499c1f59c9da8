/* cliopt.c - the command-line layer of every subcommand (cliopt.h), on
 * getopt_long. */
#include "cliopt.h"

#include <getopt.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "config.h"
#include "run.h"

/* getopt_long's value for option k of a table: above every character */
#define LONG_BASE 256

/* The number of options in table t. */
static int count_opts(const cli_opt *t)
{
    int n = 0;
    while (t[n].name)
        n++;
    return n;
}

/* The valid range of number option o as "[1, 64]", "(0, 1000000]",
 * "[0, 2^64)", ">= 0" (max 1e300 or more: no bound), or "" (min -1e300 or
 * less too: any finite number), as config_set's
 * messages write a key's. */
static void range_text(const cli_opt *o, char *buf, size_t n)
{
    if (o->kind == CLI_U64 && o->max >= 1.8e19)
        snprintf(buf, n, "%c%.10g, 2^64)", o->min_open ? '(' : '[', o->min);
    else if (o->max >= 1e300 && o->min <= -1e300)
        snprintf(buf, n, "%s", "");
    else if (o->max >= 1e300) /* no upper bound but the finite numbers */
        snprintf(buf, n, "%s %.10g", o->min_open ? ">" : ">=", o->min);
    else
        snprintf(buf, n, "%c%.10g, %.10g]", o->min_open ? '(' : '[', o->min, o->max);
}

/* Contract in cliopt.h. */
int cli_convert(const cli_opt *o, const char *v, cli_item *it, char *err, size_t n)
{
    char range[96], valid[112] = "";
    range_text(o, range, sizeof range);
    if (range[0])
        snprintf(valid, sizeof valid, "; valid range %s", range);
    double d;
    uint64_t u = 0;
    const int whole = o->kind == CLI_INT || o->kind == CLI_U64;
    const int bad = o->kind == CLI_U64 ? config_parse_u64(v, &u) != 0
                                       : config_parse_number(v, &d) != 0 || (whole && d != floor(d));
    if (bad) {
        snprintf(err, n, "--%s '%s' is not a %s%s", o->name, v,
                 whole ? "whole number" : "finite number", valid);
        return -1;
    }
    if (o->kind == CLI_U64)
        d = (double)u;
    const int low = o->min_open ? !(d > o->min) : !(d >= o->min);
    const int high = o->kind == CLI_U64 && o->max >= 1.8e19 ? 0 : !(d <= o->max);
    if (low || high) {
        snprintf(err, n, "--%s %s is out of range%s", o->name, v, valid);
        return -1;
    }
    it->d = d;
    it->u = u;
    it->i = o->kind == CLI_INT ? (int)d : 0;
    return 0;
}

/* Contract in cliopt.h. */
int cli_parse_size(const char *s, int lo, int hi, int *W, int *H)
{
    char w[64];
    const char *x = strpbrk(s, "xX");
    const size_t len = x ? (size_t)(x - s) : strlen(s);
    if (len == 0 || len >= sizeof w || (x && !x[1]))
        return -1;
    memcpy(w, s, len);
    w[len] = '\0';
    const cli_opt part = {"size", 0, CLI_INT, NULL, lo, hi, 0, NULL};
    cli_item a, b;
    char err[160];
    if (cli_convert(&part, w, &a, err, sizeof err) != 0 ||
        cli_convert(&part, x ? x + 1 : w, &b, err, sizeof err) != 0)
        return -1;
    *W = a.i;
    *H = b.i;
    return 0;
}

/* Prints "CMD: unknown option 'ELEM'" for the argument elem (up to a '='),
 * with the option of s nearest to its name suggested when one is close: a
 * typo, a beginning of the name, or a long name with one dash ("-size"). */
static void unknown_option(const cli_spec *s, const char *elem)
{
    const char *name = elem + strspn(elem, "-");
    const size_t len = strcspn(name, "=");
    char typed[64];
    snprintf(typed, sizeof typed, "%.*s", (int)(len < sizeof typed ? len : sizeof typed - 1), name);
    int best = 3, bi = -1;
    for (int k = 0; s->opts[k].name; k++) {
        int d = config_typo_distance(typed, s->opts[k].name);
        if (len > 0 && strncmp(s->opts[k].name, typed, len) == 0)
            d = 1; /* an abbreviation: only whole names are options */
        if (d < best) {
            best = d;
            bi = k;
        }
    }
    if (bi >= 0)
        fprintf(stderr, "%s: unknown option '%.*s': did you mean '--%s'? (%s --help lists them)\n",
                s->cmd, (int)(name - elem + len), elem, s->opts[bi].name, s->cmd);
    else
        fprintf(stderr, "%s: unknown option '%.*s' (%s --help lists them)\n", s->cmd,
                (int)(name - elem + len), elem, s->cmd);
}

/* The getopt_long tables of s: long options (ended by a zeroed entry) and the
 * short-option string, "-:" first (positional arguments in order, ':' for a
 * missing value).  Returns 0 or -1 when out of memory. */
static int build_tables(const cli_spec *s, struct option **lo, char **shorts)
{
    const int n = count_opts(s->opts);
    *lo = calloc((size_t)n + 1, sizeof **lo);
    *shorts = malloc(3 * (size_t)n + 3);
    if (!*lo || !*shorts)
        return -1;
    char *c = *shorts;
    *c++ = '-';
    *c++ = ':';
    for (int k = 0; k < n; k++) {
        const cli_opt *o = &s->opts[k];
        const int has = o->kind == CLI_FLAG ? no_argument
                        : o->kind == CLI_OPTSTR ? optional_argument : required_argument;
        (*lo)[k].name = o->name;
        (*lo)[k].has_arg = has;
        (*lo)[k].flag = NULL;
        (*lo)[k].val = LONG_BASE + k;
        if (o->short_name) {
            *c++ = (char)o->short_name;
            if (has == required_argument)
                *c++ = ':';
        }
    }
    *c = '\0';
    return 0;
}

/* The option of s with short letter ch, or NULL. */
static const cli_opt *short_opt(const cli_spec *s, int ch)
{
    for (int k = 0; s->opts[k].name; k++)
        if (s->opts[k].short_name == ch)
            return &s->opts[k];
    return NULL;
}

/* Runs getopt_long over av[0..ac) (av[0] the command's name) into a's items
 * (room for ac of them).  Returns CLI_GO, CLI_HELP (usage printed) or
 * EXIT_USAGE (message printed). */
static int read_args(const cli_spec *s, int ac, char **av, const struct option *lo,
                     const char *shorts, cli_args *a)
{
    int npos = 0;
    optind = 0; /* glibc: start afresh, for a second command line in one process */
    opterr = 0;
    for (;;) {
        /* no permutation ("-" first): the option getopt_long reads next is in
         * av[optind], or av[1] on the first call (optind 0) */
        const char *elem = av[optind > 0 ? optind : 1];
        const int c = getopt_long(ac, av, shorts, lo, NULL);
        if (c == -1)
            break;
        if (c == 1) { /* a positional argument, in order */
            if (npos >= s->max_pos) {
                if (s->max_pos == 0)
                    fprintf(stderr, "%s: unexpected argument '%s' (%s --help)\n", s->cmd, optarg,
                            s->cmd);
                else
                    fprintf(stderr, "%s: one %s at a time ('%s' is extra)\n", s->cmd, s->pos_name,
                            optarg);
                return EXIT_USAGE;
            }
            npos++;
            a->item[a->n++] = (cli_item){.opt = NULL, .arg = optarg};
            continue;
        }
        if (c == ':' || c == '?') {
            const cli_opt *o = optopt >= LONG_BASE ? &s->opts[optopt - LONG_BASE]
                               : optopt ? short_opt(s, optopt) : NULL;
            if (c == ':' && optopt >= LONG_BASE)
                fprintf(stderr, "%s: --%s needs a value (%s --help)\n", s->cmd, o->name, s->cmd);
            else if (c == ':')
                fprintf(stderr, "%s: -%c needs a value (%s --help)\n", s->cmd, optopt, s->cmd);
            else if (optopt >= LONG_BASE)
                fprintf(stderr, "%s: --%s takes no value ('%s')\n", s->cmd, o->name, av[optind - 1]);
            else if (optopt && elem[1] != '-' && strlen(elem) > 2 && elem[1] == optopt)
                unknown_option(s, elem); /* "-size": a long name with one dash? */
            else if (optopt)
                fprintf(stderr, "%s: unknown option '-%c' (%s --help lists them)\n", s->cmd, optopt,
                        s->cmd);
            else
                unknown_option(s, elem);
            return EXIT_USAGE;
        }
        const cli_opt *o = c >= LONG_BASE ? &s->opts[c - LONG_BASE] : short_opt(s, c);
        if (c >= LONG_BASE) { /* written whole: getopt_long also takes a unique beginning */
            const size_t len = strcspn(elem + 2, "=");
            if (len != strlen(o->name)) {
                unknown_option(s, elem);
                return EXIT_USAGE;
            }
        }
        if (strcmp(o->name, "help") == 0) {
            s->usage(stdout);
            return CLI_HELP;
        }
        cli_item it = {.opt = o, .arg = optarg};
        if (o->kind == CLI_STR2 && optind < ac && av[optind][0] != '-')
            it.arg2 = av[optind++]; /* absent (NULL): the command says what is missing */
        a->item[a->n++] = it;
    }
    for (; optind < ac; optind++) { /* after "--" */
        if (npos++ >= s->max_pos) {
            fprintf(stderr, "%s: unexpected argument '%s' (%s --help)\n", s->cmd, av[optind],
                    s->cmd);
            return EXIT_USAGE;
        }
        a->item[a->n++] = (cli_item){.opt = NULL, .arg = av[optind]};
    }
    return CLI_GO;
}

/* Contract in cliopt.h. */
int cli_parse(const cli_spec *s, int argc, char **argv, cli_args *a)
{
    a->n = 0;
    a->item = calloc((size_t)argc + 1, sizeof *a->item);
    char **av = malloc(((size_t)argc + 2) * sizeof *av);
    struct option *lo = NULL;
    char *shorts = NULL;
    int rc = EXIT_USAGE;
    if (!a->item || !av || build_tables(s, &lo, &shorts) != 0) {
        fprintf(stderr, "%s: out of memory\n", s->cmd);
        goto done;
    }
    av[0] = (char *)s->cmd; /* getopt_long permutes nothing here ("-" first) */
    for (int i = 0; i < argc; i++)
        av[i + 1] = argv[i];
    av[argc + 1] = NULL;
    rc = read_args(s, argc + 1, av, lo, shorts, a);
    if (rc == CLI_GO) { /* the numbers, every bad one reported */
        char err[512];
        for (int i = 0; i < a->n; i++) {
            const cli_opt *o = a->item[i].opt;
            if (o && (o->kind == CLI_INT || o->kind == CLI_U64 || o->kind == CLI_DOUBLE) &&
                cli_convert(o, a->item[i].arg, &a->item[i], err, sizeof err) != 0) {
                fprintf(stderr, "%s: %s\n", s->cmd, err);
                rc = EXIT_USAGE;
            }
        }
    }
done:
    if (rc != CLI_GO)
        a->n = 0;
    free(av);
    free(lo);
    free(shorts);
    return rc;
}

/* Contract in cliopt.h. */
void cli_free(cli_args *a)
{
    free(a->item);
    a->item = NULL;
    a->n = 0;
}

/* Contract in cliopt.h. */
int cli_is(const cli_item *it, const char *name)
{
    return it->opt && strcmp(it->opt->name, name) == 0;
}

/* Contract in cliopt.h. */
const cli_item *cli_last(const cli_args *a, const char *name)
{
    for (int i = a->n - 1; i >= 0; i--)
        if (cli_is(&a->item[i], name))
            return &a->item[i];
    return NULL;
}

/* Contract in cliopt.h. */
void cli_print_options(FILE *f, const cli_opt *t, int hcol)
{
    for (const cli_opt *o = t; o->name; o++) {
        if (!o->help)
            continue;
        int col = o->short_name ? fprintf(f, "  -%c, --%s", o->short_name, o->name)
                                : fprintf(f, "  --%s", o->name);
        if (o->arg)
            col += fprintf(f, " %s", o->arg);
        if (col >= hcol) {
            fputc('\n', f);
            col = 0;
        }
        for (const char *line = o->help; *line;) {
            const size_t len = strcspn(line, "\n");
            fprintf(f, "%*s%.*s\n", hcol - col, "", (int)len, line);
            col = 0;
            line += len + (line[len] == '\n');
        }
    }
}
