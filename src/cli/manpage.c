/* manpage.c - the roff manual page ripples.1 from the key table (manpage.h). */
#include "manpage.h"

#include "config.h"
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
          ".SH KEYS\n", f);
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
