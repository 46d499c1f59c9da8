/* config.h - the registry of configuration keys, INI files and --set.
 *
 * Every parameter of a run is a key registered here once, with its type,
 * default, valid range and help text (ReSCAL's habit): --help, the parser, the
 * range checks and params.ini are all generated from this one table, so they
 * cannot disagree.
 */
#ifndef RIPPLES_CONFIG_H
#define RIPPLES_CONFIG_H

#include <stddef.h>
#include <stdint.h>
#include <stdio.h>

#include "params.h"

/* KT_ENUM: an int field holding the index of one of the '|'-separated names
 * in `unit` ("run|frame": 0 for run, 1 for frame). */
typedef enum { KT_INT, KT_U64, KT_DOUBLE, KT_MODEL, KT_SCHEME, KT_STR, KT_ENUM } key_type;

typedef struct {
    const char *name;
    key_type type;
    size_t offset;       /* into ripples_params */
    const char *def;     /* default, as text */
    double min, max;     /* valid range for numbers */
    int min_open, max_open; /* 1: the bound itself is excluded */
    const char *unit;    /* short range/unit note for --help; KT_ENUM: the choices,
                          * "a|b|c", stored as the int index of the one given */
    const char *help;
} config_key;

/* The key table and its length. */
const config_key *config_keys(int *n);

/* Index of key `name` (exact match), or -1. */
int config_key_index(const char *name);

/* Fills *p with every key's default. */
void params_defaults(ripples_params *p);

/* Sets key `name` to the text `value`, checking type and range.  Numbers accept
 * integer and floating forms ("10000000", "1e7"); integer keys refuse fractions.
 * Returns 0, or -1 with a message naming the key, the value and the valid range. */
int config_set(ripples_params *p, const char *name, const char *value, char *err, size_t errlen);

/* Copies the len characters at s into buf (size n >= 1) without leading and
 * trailing whitespace (isspace), truncated to n - 1 characters: how keys and
 * values are read from "KEY=VALUE" pairs and INI lines. */
void config_trim_copy(char *buf, size_t n, const char *s, size_t len);

/* Applies "KEY=VALUE" (as given to --set), key and value trimmed by
 * config_trim_copy.  Returns 0 or -1 with a message. */
int config_set_pair(ripples_params *p, const char *pair, char *err, size_t errlen);

/* Reads an INI file: "key = value" lines, '#' or ';' comments (whole line, or
 * after whitespace), blank lines, and [section] headers (ignored).  Keys are
 * applied in file order.  Returns 0, or -1 with "FILE:LINE: message", one line
 * for each bad value (reading goes on past a bad value, not past a bad line). */
int config_load_file(ripples_params *p, const char *path, char *err, size_t errlen);

/* config_load_file on an open stream (the INI text of the library's
 * ripples_set_ini); `path` names it in messages.  Leaves f open. */
int config_load_stream(ripples_params *p, FILE *f, const char *path, char *err, size_t errlen);

/* Edit distance between a and b (insertions, deletions, substitutions and
 * swaps of neighbours), capped at 9: enough to spot a typo in a key or a
 * column name and suggest the nearest. */
int config_typo_distance(const char *a, const char *b);

/* Parses a finite number written in decimal, as an integer or in floating
 * notation ("12", "-0.5", "1e7", ".5E-3"), that fills the whole of s; no hex,
 * no inf or nan, no blanks.  Returns 0, or -1 (nothing stored). */
int config_parse_number(const char *s, double *out);

/* Parses an unsigned 64-bit integer: plain digits exactly (all of 0..2^64-1),
 * or a form config_parse_number reads that is an exact integer ("1e7").
 * Returns 0, or -1 (nothing stored). */
int config_parse_u64(const char *s, uint64_t *out);

/* The smallest SCA tau the build can honour: 0 for double heights; for float
 * heights the largest ulp of any |h| <= |h0| + noise + 8, 2^(floor(log2 X) - 23)
 * (9.5e-7 at the defaults).  Below it a bond at tan(theta_r) + (tau, ulp] is
 * unstable but its move m < ulp/2 rounds away on both ends, so the cascade
 * re-topples it until max_topples (docs/speed-vs-accuracy.md, measured).  The
 * "+ 8" bounds the excursion of the heights from their start (the paper's SCA
 * scene: -2.6..3.2 after 1e7 iterations); a longer excursion with tau below
 * its ulp ends at the max_topples guard (exit 3), never a wrong lattice. */
double params_tau_floor(const ripples_params *p);

/* Checks the rules that involve more than one key (the precision must be the
 * build's; float SCA needs tau >= params_tau_floor).  Returns 0 or -1 + message. */
int params_validate(const ripples_params *p, char *err, size_t errlen);

/* params_validate reporting every broken rule, one per line of err, so that a
 * command can show them all at once.  Returns 0 or -1 + message(s). */
int params_validate_all(const ripples_params *p, char *err, size_t errlen);

/* A valid but doubtful combination (sync with D > SYNC_D_MAX: outside the
 * scheme's stable range).  Returns 1 with a message for the user, else 0. */
int params_warning(const ripples_params *p, char *msg, size_t n);

/* Formats key `k` of *p as text that config_set reads back bit for bit. */
void config_format(const ripples_params *p, const config_key *k, char *buf, size_t n);

/* Writes every key as "key = value" lines, one per key. */
void config_write(FILE *f, const ripples_params *p);

/* The valid range of key k as --help prints it ("[0, 2]", "no|sca"). */
void config_range_text(const config_key *k, char *buf, size_t n);

/* Prints the key table for --help: name, default, valid range, meaning. */
void config_print_help(FILE *f);

/* Prints `text` (words separated by spaces) wrapped to lines of at most
 * `width` columns and a newline: the first line goes on after the `col`
 * columns already printed, the next ones start with `indent` spaces; a word
 * longer than the room gets a line of its own.  For help texts. */
void config_print_wrapped(FILE *f, const char *text, int col, int indent, int width);

/* Prints each line of msg (the messages of config_load_file and
 * params_validate_all may hold several) to stderr as "PREFIX: line".
 * Returns the number of lines printed. */
int config_report(const char *prefix, const char *msg);

#endif
