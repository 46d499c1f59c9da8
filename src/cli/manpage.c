/* manpage.c - the roff manual page ripples.1 from the key table (manpage.h). */
#include "manpage.h"

#include <string.h>

#include "analyze_cmd.h"
#include "bench.h"
#include "cliopt.h"
#include "config.h"
#include "render_cmd.h"
#include "reproduce.h"
#include "run_cmd.h"
#include "sweep.h"
#include "version.h"

/* Writes s with roff's special characters escaped: backslashes, hyphens
 * (which roff would set as typographic hyphens, breaking copied commands)
 * and a leading '.' or '\'' (a request). */
static void roff(FILE *f, const char *s)
{
    if (*s == '.' || *s == '\'')
        fputs("\\&", f);
    for (; *s; s++) {
        if (*s == '\\')
            fputs("\\e", f);
        else if (*s == '-')
            fputs("\\-", f);
        else
            fputc(*s, f);
    }
}

/* Writes the options of command s (its cliopt table, the one its --help and
 * its parser use) as a subsection: a .TP entry per option with help, the
 * help's lines as they are (a line that starts with a blank starts a new
 * output line in roff too, which keeps --grid's table; the line after such
 * lines gets a break of its own). */
static void write_options(FILE *f, const cli_spec *s)
{
    fputs(".SS ", f);
    roff(f, s->cmd);
    fputc('\n', f);
    for (const cli_opt *o = s->opts; o->name; o++) {
        if (!o->help)
            continue;
        fputs(".TP\n", f);
        if (o->short_name)
            fprintf(f, "\\fB\\-%c\\fR, ", o->short_name);
        fputs("\\fB\\-\\-", f);
        roff(f, o->name);
        fputs("\\fR", f);
        if (o->arg) {
            fputs(" \\fI", f);
            roff(f, o->arg);
            fputs("\\fR", f);
        }
        fputc('\n', f);
        int indented = 0; /* the line before started with a blank */
        for (const char *line = o->help; *line;) {
            char buf[256];
            const size_t len = strcspn(line, "\n");
            snprintf(buf, sizeof buf, "%.*s", (int)len, line);
            if (indented && buf[0] != ' ')
                fputs(".br\n", f); /* the text after a table starts a line */
            indented = buf[0] == ' ';
            roff(f, buf);
            fputc('\n', f);
            line += len + (line[len] == '\n');
        }
    }
}

void manpage_write(FILE *f)
{
    fprintf(f, ".TH RIPPLES 1 \"\" \"ripples %s\" \"User Commands\"\n", RIPPLES_VERSION);
    fputs(".SH NAME\nripples \\- wind\\-blown sand ripples: the Nishimori\\-Ouchi and "
          "Saltation\\-Creep\\-Avalanche lattice models\n"
          ".SH SYNOPSIS\n.B ripples run\n[\\fB\\-\\-config\\fR \\fIFILE\\fR] "
          "[\\fB\\-\\-set\\fR \\fIKEY\\fR=\\fIVALUE\\fR] [\\fB\\-\\-restart\\fR \\fIFILE\\fR] "
          "[\\fB\\-\\-out\\fR \\fIDIR\\fR] [\\fB\\-\\-force\\fR] [\\fB\\-\\-quiet\\fR]\n.br\n"
          ".B ripples\n\\fBsweep\\fR | \\fBreproduce\\fR | \\fBanalyze\\fR | \\fBrender\\fR | "
          "\\fBbench\\fR | \\fBversion\\fR | \\fBhelp\\fR ...\n"
          ".SH DESCRIPTION\n"
          "\\fBripples run\\fR runs one simulation into a run folder (params.ini, series.csv, "
          "observables.csv, summary.ini, final.npy, frames/).  Time t counts iterations "
          "(single\\-site updates); one Monte Carlo sweep is W*H iterations.  Parameters come "
          "from the defaults, then \\fB\\-\\-config\\fR files (INI \\fIkey = value\\fR lines), "
          "then \\fB\\-\\-set\\fR and the short forms.  \\fB\\-\\-restart\\fR \\fIFILE\\fR "
          "continues the run saved in a checkpoint bit for bit.  Each command has "
          "\\fB\\-\\-help\\fR (\\fBripples help\\fR \\fICMD\\fR is the same); every "
          "option takes \\fB\\-\\-opt\\fR \\fIvalue\\fR or \\fB\\-\\-opt\\fR=\\fIvalue\\fR, "
          "written whole, and numbers take the syntax of the keys.  The same engine is a C library (ripples.h, "
          "\\fBpkg\\-config \\-\\-cflags \\-\\-libs ripples\\fR).\n"
          ".SH OPTIONS\n", f);
    const cli_spec *cmds[] = {run_cli_spec(),       bench_cli_spec(),   bench_accuracy_cli_spec(),
                              sweep_cli_spec(),     reproduce_cli_spec(), analyze_cli_spec(),
                              render_cli_spec()};
    for (size_t i = 0; i < sizeof cmds / sizeof cmds[0]; i++)
        write_options(f, cmds[i]);
    fputs(".SH KEYS\n", f);
    int n;
    const config_key *k = config_keys(&n);
    char range[96];
    for (int i = 0; i < n; i++) {
        config_range_text(&k[i], range, sizeof range);
        fputs(".TP\n\\fB", f);
        roff(f, k[i].name);
        fputs("\\fR = ", f);
        roff(f, k[i].def[0] ? k[i].def : "\"\"");
        fputs("  (", f);
        roff(f, range);
        if (k[i].unit[0] && k[i].type != KT_ENUM && k[i].type != KT_MODEL &&
            k[i].type != KT_SCHEME && k[i].type != KT_STR) {
            fputc(' ', f);
            roff(f, k[i].unit);
        }
        fputs(")\n", f);
        roff(f, k[i].help);
        fputc('\n', f);
    }
    fputs(".SH EXIT STATUS\n0 done, 1 runtime error, 2 bad input, 3 blow\\-up (last.npy and "
          "last.ckpt saved), 130 interrupted (partial outputs and last.ckpt kept in DIR.part).\n"
          ".SH SEE ALSO\nREADME.md and docs/ of the source tree; docs/library.md for the C "
          "API and the Python module.\n", f);
}
